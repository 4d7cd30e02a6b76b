// The law table: one row of LAW_STRIDE reals per law, made on the host in
// f64 (SPEC §4) and rounded once to `real`. Rust twin: src/gpu/layout.rs
// (`law_row`), whose offsets tests/gpu_layout.rs checks against these.
//
// The host prepends a prelude that defines `alias real = f32;` (or f64), the
// override constants K (Kelvin units, the largest over the scene's laws;
// laws with fewer have zero coefficients) and SHEAR (any law has a shear
// direction), and SINGLE (f32 state); it concatenates table.wgsl, gk.wgsl,
// contact.wgsl, brittle.wgsl and bilinear.wgsl (src/gpu/mod.rs).

const LAW_STRIDE: u32 = 24u;
const L_AM1: u32 = 0u;        // a_i − 1, 4 values
const L_BOLD: u32 = 4u;       // b_old_i, 4 values
const L_BINC: u32 = 8u;       // b_inc_i, 4 values
const L_BOLD_SUM: u32 = 12u;  // Σ b_old + Δt/C_m
const L_INV_DEN: u32 = 13u;   // 1/(1/E_m + Σ b_inc + Δt/2C_m)
const L_INV_EM: u32 = 14u;    // 1/E_m
const L_ALPHA: u32 = 15u;     // shear ratio α (0: no shear)
const L_INV_ALPHA: u32 = 16u; // 1/α (0 without shear)
const L_TENSILE: u32 = 17u;   // σ_t
const L_COHESION: u32 = 18u;  // τ
const L_S_MU: u32 = 19u;      // the strength's friction (eq. 15)
const L_G1: u32 = 20u;        // G_I
const L_G2: u32 = 21u;        // G_II
const L_MU: u32 = 22u;        // friction of the broken state (eq. 18)
const L_DAMAGE: u32 = 23u;    // 0 none, 1 brittle, 2 bilinear, 3 no cohesion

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
// table as `laws`.
fn load_law(l: u32) -> ContactLaw {
    let b = l * LAW_STRIDE;
    var c: ContactLaw;
    for (var i = 0u; i < 4u; i++) {
        c.am1[i] = laws[b + L_AM1 + i];
        c.b_old[i] = laws[b + L_BOLD + i];
        c.b_inc[i] = laws[b + L_BINC + i];
    }
    c.b_old_sum = laws[b + L_BOLD_SUM];
    c.inv_den = laws[b + L_INV_DEN];
    c.inv_em = laws[b + L_INV_EM];
    c.alpha = laws[b + L_ALPHA];
    c.inv_alpha = laws[b + L_INV_ALPHA];
    c.tensile = laws[b + L_TENSILE];
    c.cohesion = laws[b + L_COHESION];
    c.s_mu = laws[b + L_S_MU];
    c.g1 = laws[b + L_G1];
    c.g2 = laws[b + L_G2];
    c.mu = laws[b + L_MU];
    c.damage = u32(laws[b + L_DAMAGE]);
    return c;
}

