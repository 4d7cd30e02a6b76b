// The law table: one LawRow of reals per law, made on the host in
// f64 (SPEC §4) and rounded once to `real`. Rust twin: src/law/table.rs
// (`law_row`), whose offsets tests/gpu_layout.rs checks against these.
//
// The host prepends a prelude that defines `alias real = f32;` (or f64), the
// override constants K (Kelvin units, the largest over the scene's laws;
// laws with fewer have zero coefficients) and SHEAR (any law has a shear
// direction), and SINGLE (f32 state); it concatenates table.wgsl, gk.wgsl,
// contact.wgsl, brittle.wgsl and bilinear.wgsl (src/gpu/mod.rs).

// One law's row (Rust twin: gpu::layout::LawRow, the same members in the
// same order; tests/gpu_layout.rs checks the offsets).
struct LawRow {
    am1: array<real, 4>,           // a_i − 1
    b_old: array<real, 4>,         // b_old_i
    b_inc: array<real, 4>,         // b_inc_i
    b_old_sum: real,               // Σ b_old + Δt/C_m
    inv_denominator: real,         // 1/(1/E_m + Σ b_inc + Δt/2C_m)
    inv_maxwell_modulus: real,     // 1/E_m
    shear_ratio: real,             // α (0: no shear)
    inv_shear_ratio: real,         // 1/α (0 without shear)
    tensile: real,                 // σ_t
    cohesion: real,                // τ
    strength_friction: real,       // the strength's friction (eq. 15)
    mode_i: real,                  // G_I
    mode_ii: real,                 // G_II
    friction: real,                // friction of the broken state (eq. 18)
    damage_kind: real,             // 0 none, 1 brittle, 2 bilinear, 3 no cohesion
}

const DAMAGE_NONE: u32 = 0u;
const DAMAGE_BRITTLE: u32 = 1u;
const DAMAGE_BILINEAR: u32 = 2u;
const DAMAGE_NO_COHESION: u32 = 3u;

// A law's coefficients read from the table.
struct ContactLaw {
    am1: array<real, 4>,
    b_old: array<real, 4>,
    b_inc: array<real, 4>,
    b_old_sum: real,
    inv_den: real,
    inv_em: real,
    alpha: real,
    inv_alpha: real,
    tensile: real,
    cohesion: real,
    s_mu: real,
    g1: real,
    g2: real,
    mu: real,
    damage: u32,
}

// A law from the table; every shader that includes this file binds the
// table as `laws: array<LawRow>`.
fn load_law(l: u32) -> ContactLaw {
    let r = laws[l];
    var c: ContactLaw;
    c.am1 = r.am1;
    c.b_old = r.b_old;
    c.b_inc = r.b_inc;
    c.b_old_sum = r.b_old_sum;
    c.inv_den = r.inv_denominator;
    c.inv_em = r.inv_maxwell_modulus;
    c.alpha = r.shear_ratio;
    c.inv_alpha = r.inv_shear_ratio;
    c.tensile = r.tensile;
    c.cohesion = r.cohesion;
    c.s_mu = r.strength_friction;
    c.g1 = r.mode_i;
    c.g2 = r.mode_ii;
    c.mu = r.friction;
    c.damage = u32(r.damage_kind);
    return c;
}
