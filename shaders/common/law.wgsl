// The contact laws of SPEC §4–5, a line-for-line port of src/law/contact.rs.
//
// The host prepends a prelude that defines `alias real = f32;` (or f64) and
// the override constants K (Kelvin units, the largest over the scene's
// laws; laws with fewer have zero coefficients) and SHEAR (any law has a
// shear direction). Laws are a flat table of LAW_STRIDE reals per law, made
// on the host in f64 (SPEC §4) and rounded once to `real`.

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

// A law from the table; every shader that includes this file binds the
// table as `laws`.
fn load_law(l: u32) -> LawC {
    let b = l * LAW_STRIDE;
    var c: LawC;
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

// One contact's state (CPU: ContactState). `broken` is stored as D = 1:
// every path that breaks a contact sets D = 1 and D = 1 breaks it.
struct CState {
    f_n: real,
    // Kahan compensations of f_n and the normal Kelvin displacements, used
    // at f32 only (SINGLE): there ΔF and Δu_i fall far below the ulp of F
    // and u_i at small Δt/τ (Δt/τ_1 = 1e-8 for Table 8), and plain addition
    // stalls the slow units. Callers that persist them keep full creep.
    f_n_c: real,
    k_n_c: array<real, 4>,
    k_n: array<real, 4>,
    f_s: vec3<real>,
    k_s: array<vec3<real>, 4>,
    opening: real,
    sd: vec3<real>,
    max_opening: real,
    max_shear: real,
    damage: real,
    broken: bool,
}

// A law's coefficients read from the table.
struct LawC {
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

fn len2(v: vec3<real>) -> real {
    return dot(v, v);
}

// Rotate a shear vector into the plane with unit normal n, keeping its
// magnitude (SPEC §2); the same series as the CPU for the tiny turn.
fn rotate_into_plane(v: vec3<real>, n: vec3<real>) -> vec3<real> {
    let l2 = len2(v);
    if (l2 == 0.0) {
        return v;
    }
    let d = dot(v, n);
    let p = v - d * n;
    let eps = d * d / l2;
    var s: real;
    if (eps < 1e-6) {
        s = 1.0 + eps * (0.5 + 0.375 * eps);
    } else {
        let p2 = len2(p);
        if (p2 == 0.0) {
            return vec3<real>(0.0);
        }
        s = sqrt(l2 / p2);
    }
    return p * s;
}

fn rotate_shear(st: ptr<function, CState>, n: vec3<real>) {
    (*st).f_s = rotate_into_plane((*st).f_s, n);
    for (var i = 0u; i < K; i++) {
        (*st).k_s[i] = rotate_into_plane((*st).k_s[i], n);
    }
    (*st).sd = rotate_into_plane((*st).sd, n);
}

fn trial_n(law: LawC, st: CState, scale: real, du: real) -> real {
    var relax: real = 0.0;
    for (var i = 0u; i < K; i++) {
        relax += law.am1[i] * st.k_n[i];
    }
    return (scale * (du - relax) - st.f_n * law.b_old_sum) * law.inv_den;
}

fn trial_s(law: LawC, st: CState, scale: real, du: vec3<real>) -> vec3<real> {
    var relax = vec3<real>(0.0);
    for (var i = 0u; i < K; i++) {
        relax += law.am1[i] * st.k_s[i];
    }
    return (scale * (du - relax) - st.f_s * law.b_old_sum) * law.inv_den;
}

fn commit_n(law: LawC, st: ptr<function, CState>, inv_scale: real, df: real) {
    let f = (*st).f_n;
    if (!SINGLE) {
        // f64: the CPU reference's operations, in its order.
        for (var i = 0u; i < K; i++) {
            let u = (*st).k_n[i];
            (*st).k_n[i] = u + law.am1[i] * u + (law.b_old[i] * f + law.b_inc[i] * df) * inv_scale;
        }
        (*st).f_n = f + df;
        return;
    }
    for (var i = 0u; i < K; i++) {
        let u = (*st).k_n[i];
        let inc = law.am1[i] * u + (law.b_old[i] * f + law.b_inc[i] * df) * inv_scale;
        let y = inc - (*st).k_n_c[i];
        let t = u + y;
        (*st).k_n_c[i] = (t - u) - y;
        (*st).k_n[i] = t;
    }
    let y = df - (*st).f_n_c;
    let t = f + y;
    (*st).f_n_c = (t - f) - y;
    (*st).f_n = t;
}

fn commit_s(law: LawC, st: ptr<function, CState>, inv_scale: real, df: vec3<real>) {
    let f = (*st).f_s;
    for (var i = 0u; i < K; i++) {
        let u = (*st).k_s[i];
        (*st).k_s[i] = u + law.am1[i] * u + (law.b_old[i] * f + law.b_inc[i] * df) * inv_scale;
    }
    (*st).f_s = f + df;
}

fn clear_history(st: ptr<function, CState>) {
    (*st).f_n = 0.0;
    (*st).f_n_c = 0.0;
    (*st).k_n_c = array<real, 4>(0.0, 0.0, 0.0, 0.0);
    (*st).f_s = vec3<real>(0.0);
    for (var i = 0u; i < 4u; i++) {
        (*st).k_n[i] = 0.0;
        (*st).k_s[i] = vec3<real>(0.0);
    }
}

fn commit_both(law: LawC, shear: bool, st: ptr<function, CState>, inv_scale: real, df_n: real, df_s: vec3<real>) {
    commit_n(law, st, inv_scale, df_n);
    if (shear) {
        commit_s(law, st, inv_scale * law.inv_alpha, df_s);
    }
}

// The shear increment keeping |F_s + ΔF_s| ≤ limit (eq. 17).
fn capped_shear(f_s: vec3<real>, df_s: vec3<real>, limit: real) -> vec3<real> {
    let trial = f_s + df_s;
    let l2 = len2(trial);
    if (l2 > limit * limit) {
        let l = sqrt(l2);
        var k: real = 0.0;
        if (l > 0.0) {
            k = limit / l;
        }
        return trial * k - f_s;
    }
    return df_s;
}

fn shear_strength(law: LawC, area: real, intact: real, f_n: real) -> real {
    return max(intact * law.cohesion * area - law.s_mu * f_n, 0.0);
}

// Damage of one softening direction (eq. 11) for the largest displacement u.
fn branch_damage(f_max: real, k: real, g: real, area: real, u: real) -> real {
    let u_max = f_max / k;
    let w = g * area / f_max;
    let u_0 = 0.75 * w + u_max;
    let u_d = 5.0 * w + u_max;
    if (u < u_max) {
        return 0.0;
    } else if (u < u_0) {
        return 0.75 * (u - u_max) / (u_0 - u_max);
    } else if (u < u_d) {
        return 0.75 + 0.25 * (u - u_0) / (u_d - u_0);
    }
    return 1.0;
}

fn on_break(law: LawC, shear: bool, st: ptr<function, CState>, inv_scale: real, df_n: real, df_s: vec3<real>) {
    let f_n = (*st).f_n + df_n;
    if ((*st).opening < 0.0 && f_n < 0.0) {
        commit_n(law, st, inv_scale, df_n);
        if (shear) {
            let df = capped_shear((*st).f_s, df_s, law.mu * abs(f_n));
            commit_s(law, st, inv_scale * law.inv_alpha, df);
        }
    } else {
        clear_history(st);
    }
}

fn frictional_step(law: LawC, shear: bool, st: ptr<function, CState>, scale: real, inv_scale: real, old_opening: real, du_s: vec3<real>) {
    if ((*st).opening >= 0.0) {
        clear_history(st);
        return;
    }
    let du_n = (*st).opening - min(old_opening, 0.0);
    let df_n = trial_n(law, *st, scale, du_n);
    let f_n = (*st).f_n + df_n;
    if (f_n >= 0.0) {
        clear_history(st);
        return;
    }
    commit_n(law, st, inv_scale, df_n);
    if (shear) {
        let s_s = scale * law.alpha;
        let trial = trial_s(law, *st, s_s, du_s);
        let df_s = capped_shear((*st).f_s, trial, law.mu * abs(f_n));
        commit_s(law, st, inv_scale * law.inv_alpha, df_s);
    }
}

// One step of one contact (CPU: law::step_contact).
fn step_contact(law: LawC, st: ptr<function, CState>, scale: real, area: real, inv_scale: real, du_n: real, du_s: vec3<real>) {
    let shear = SHEAR && law.alpha > 0.0;
    let old_opening = (*st).opening;
    (*st).opening += du_n;
    if (shear) {
        (*st).sd += du_s;
    }
    if ((*st).broken || law.damage == DAMAGE_NO_COHESION) {
        frictional_step(law, shear, st, scale, inv_scale, old_opening, du_s);
        return;
    }
    let s_s = scale * law.alpha;
    let df_n0 = trial_n(law, *st, scale, du_n);
    var df_s0 = vec3<real>(0.0);
    if (shear) {
        df_s0 = trial_s(law, *st, s_s, du_s);
    }
    if (law.damage == DAMAGE_BRITTLE) {
        let f_n = (*st).f_n + df_n0;
        let f_s = (*st).f_s + df_s0;
        var broke = f_n >= law.tensile * area;
        if (!broke && shear) {
            broke = sqrt(len2(f_s)) >= shear_strength(law, area, 1.0, f_n);
        }
        if (broke) {
            (*st).broken = true;
            (*st).damage = 1.0;
            on_break(law, shear, st, inv_scale, df_n0, df_s0);
        } else {
            commit_both(law, shear, st, inv_scale, df_n0, df_s0);
        }
        return;
    }
    if (law.damage == DAMAGE_BILINEAR) {
        var df_n = df_n0;
        var df_s = df_s0;
        (*st).max_opening = max((*st).max_opening, (*st).opening);
        let f_n_max = law.tensile * area;
        let k_n = scale / law.inv_em;
        var d: real = 0.0;
        if ((*st).max_opening * k_n >= f_n_max) {
            d = branch_damage(f_n_max, k_n, law.g1, area, (*st).max_opening);
        }
        if (shear) {
            let l2 = len2((*st).sd);
            if (l2 > (*st).max_shear * (*st).max_shear) {
                (*st).max_shear = sqrt(l2);
            }
            let c_max = law.cohesion * area;
            if (c_max > 0.0) {
                let k_s = s_s / law.inv_em;
                if ((*st).max_shear * k_s >= c_max) {
                    d += branch_damage(c_max, k_s, law.g2, area, (*st).max_shear);
                }
            }
        }
        (*st).damage = max((*st).damage, min(d, 1.0));
        if ((*st).damage >= 1.0) {
            (*st).broken = true;
            (*st).damage = 1.0;
            on_break(law, shear, st, inv_scale, df_n, df_s);
            return;
        }
        let intact = 1.0 - (*st).damage;
        let f_n_cap = intact * f_n_max;
        if ((*st).f_n + df_n > f_n_cap) {
            df_n = f_n_cap - (*st).f_n;
        }
        if (shear) {
            let f_s_max = shear_strength(law, area, intact, (*st).f_n + df_n);
            df_s = capped_shear((*st).f_s, df_s, f_s_max);
        }
        commit_both(law, shear, st, inv_scale, df_n, df_s);
        return;
    }
    commit_both(law, shear, st, inv_scale, df_n0, df_s0);
}
