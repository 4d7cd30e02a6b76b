// One contact step: the state, the dispatch to the damage law, the commit
// of both directions, the break and the broken (frictional) state
// (SPEC §4–5). Rust twin: src/law/contact.rs; the laws' own steps are in
// brittle.wgsl and bilinear.wgsl.

// One contact's state (CPU: ContactState). `broken` is stored as D = 1:
// every path that breaks a contact sets D = 1 and D = 1 breaks it.
// What accumulates step by step is `acc` (f64 at mixed precision); the
// damage is `real`.
struct ContactState {
    f_n: acc,
    // Kahan compensations of f_n and the normal Kelvin displacements, used
    // at f32 only (SINGLE): there ΔF and Δu_i fall far below the ulp of F
    // and u_i at small Δt/τ (Δt/τ_1 = 1e-8 for Table 8), and plain addition
    // stalls the slow units. Callers that persist them keep full creep.
    f_n_c: acc,
    k_n_c: array<acc, 4>,
    k_n: array<acc, 4>,
    f_s: vec3<acc>,
    k_s: array<vec3<acc>, 4>,
    opening: acc,
    sd: vec3<acc>,
    max_opening: acc,
    max_shear: acc,
    damage: real,
    broken: bool,
}

fn len2(v: vec3<real>) -> real {
    return dot(v, v);
}

fn len2_acc(v: vec3<acc>) -> acc {
    return dot(v, v);
}

// Rotate a shear vector into the plane with unit normal n, keeping its
// magnitude (SPEC §2); the same series as the CPU for the tiny turn. In
// `acc`: the turn changes an accumulated vector by far less than f32's ulp.
fn rotate_into_plane(v: vec3<acc>, n: vec3<acc>) -> vec3<acc> {
    let l2 = len2_acc(v);
    if (l2 == 0.0) {
        return v;
    }
    let d = dot(v, n);
    let p = v - d * n;
    let eps = d * d / l2;
    var s: acc;
    if (eps < 1e-6) {
        s = 1.0 + eps * (0.5 + 0.375 * eps);
    } else {
        let p2 = len2_acc(p);
        if (p2 == 0.0) {
            return vec3<acc>(0.0);
        }
        s = sqrt(l2 / p2);
    }
    return p * s;
}

fn rotate_shear(st: ptr<function, ContactState>, n_real: vec3<real>) {
    let n = vec3<acc>(n_real);
    (*st).f_s = rotate_into_plane((*st).f_s, n);
    for (var i = 0u; i < K; i++) {
        (*st).k_s[i] = rotate_into_plane((*st).k_s[i], n);
    }
    (*st).sd = rotate_into_plane((*st).sd, n);
}

fn clear_history(st: ptr<function, ContactState>) {
    (*st).f_n = 0.0;
    (*st).f_n_c = 0.0;
    (*st).k_n_c = array<acc, 4>(0.0, 0.0, 0.0, 0.0);
    (*st).f_s = vec3<acc>(0.0);
    for (var i = 0u; i < 4u; i++) {
        (*st).k_n[i] = 0.0;
        (*st).k_s[i] = vec3<acc>(0.0);
    }
}

fn commit(law: ContactLaw, shear: bool, st: ptr<function, ContactState>, inv_scale: real, df_n: real, df_s: vec3<real>) {
    commit_normal(law, st, inv_scale, df_n);
    if (shear) {
        commit_shear(law, st, inv_scale * law.inv_alpha, df_s);
    }
}

// The shear increment keeping |F_s + ΔF_s| ≤ limit (eq. 17); the trial
// force and the difference in `acc`, so the increment is exact to f32's
// relative precision however small it is against F_s.
fn capped_shear_increment(f_s: vec3<acc>, df_s: vec3<real>, limit_real: real) -> vec3<real> {
    let limit = acc(limit_real);
    let trial = f_s + vec3<acc>(df_s);
    let l2 = len2_acc(trial);
    if (l2 > limit * limit) {
        let l = sqrt(l2);
        var k: acc = 0.0;
        if (l > 0.0) {
            k = limit / l;
        }
        return vec3<real>(trial * k - f_s);
    }
    return df_s;
}

fn shear_strength(law: ContactLaw, area: real, intact: real, f_n: real) -> real {
    return max(intact * law.cohesion * area - law.s_mu * f_n, 0.0);
}

fn on_break(law: ContactLaw, shear: bool, st: ptr<function, ContactState>, inv_scale: real, df_n: real, df_s: vec3<real>) {
    let f_n = (*st).f_n + acc(df_n);
    if ((*st).opening < 0.0 && f_n < 0.0) {
        commit_normal(law, st, inv_scale, df_n);
        if (shear) {
            let df = capped_shear_increment((*st).f_s, df_s, law.mu * abs(real(f_n)));
            commit_shear(law, st, inv_scale * law.inv_alpha, df);
        }
    } else {
        clear_history(st);
    }
}

fn frictional_step(law: ContactLaw, shear: bool, st: ptr<function, ContactState>, scale: real, inv_scale: real, old_opening: acc, du_s: vec3<real>) {
    if ((*st).opening >= 0.0) {
        clear_history(st);
        return;
    }
    let du_n = real((*st).opening - min(old_opening, 0.0));
    let df_n = trial_increment_normal(law, *st, scale, du_n);
    let f_n = (*st).f_n + acc(df_n);
    if (f_n >= 0.0) {
        clear_history(st);
        return;
    }
    commit_normal(law, st, inv_scale, df_n);
    if (shear) {
        let s_s = scale * law.alpha;
        let trial = trial_increment_shear(law, *st, s_s, du_s);
        let df_s = capped_shear_increment((*st).f_s, trial, law.mu * abs(real(f_n)));
        commit_shear(law, st, inv_scale * law.inv_alpha, df_s);
    }
}

// One step of one contact (CPU: law::step_contact).
fn step_contact(law: ContactLaw, st: ptr<function, ContactState>, scale: real, area: real, inv_scale: real, du_n: real, du_s: vec3<real>) {
    let shear = SHEAR && law.alpha > 0.0;
    let old_opening = (*st).opening;
    (*st).opening += acc(du_n);
    if (shear) {
        (*st).sd += vec3<acc>(du_s);
    }
    if ((*st).broken || law.damage == DAMAGE_NO_COHESION) {
        frictional_step(law, shear, st, scale, inv_scale, old_opening, du_s);
        return;
    }
    let s_s = scale * law.alpha;
    let df_n0 = trial_increment_normal(law, *st, scale, du_n);
    var df_s0 = vec3<real>(0.0);
    if (shear) {
        df_s0 = trial_increment_shear(law, *st, s_s, du_s);
    }
    if (law.damage == DAMAGE_BRITTLE) {
        brittle_step(law, shear, st, area, inv_scale, df_n0, df_s0);
        return;
    }
    if (law.damage == DAMAGE_BILINEAR) {
        bilinear_step(law, shear, st, scale, area, inv_scale, df_n0, df_s0);
        return;
    }
    commit(law, shear, st, inv_scale, df_n0, df_s0);
}

// A contact's state as vec4 words (Rust twin: gpu::layout::PackedContact,
// offsets checked by tests/gpu_layout.rs).
struct PackedContact {
    normal: vec4<acc>,                   // F_n, u_n, max u_n, D
    kelvin_normal: vec4<acc>,            // normal Kelvin displacements
    shear_displacement: vec4<acc>,       // shear displacement, its largest magnitude
    shear: array<vec4<acc>, 5>,          // F_s, then the shear Kelvin displacements
}

// The packed words of a contact's state, as the buffers hold them:
// aux = (F_n, u_n, max u_n, D) and the normal Kelvin displacements. Rust
// twin: src/gpu/layout.rs (`packed_contact_state`).
// (D is computed in `real`, so its `acc` word holds it exactly.)
fn unpack_contact_state(aux: vec4<acc>, kelvin_n: vec4<acc>) -> ContactState {
    var st: ContactState;
    st.f_n = aux.x;
    st.opening = aux.y;
    st.max_opening = aux.z;
    st.damage = real(aux.w);
    st.broken = aux.w >= 1.0;
    st.k_n = array<acc, 4>(kelvin_n.x, kelvin_n.y, kelvin_n.z, kelvin_n.w);
    return st;
}

fn packed_aux(st: ContactState) -> vec4<acc> {
    return vec4<acc>(st.f_n, st.opening, st.max_opening, acc(st.damage));
}

fn packed_kelvin_n(st: ContactState) -> vec4<acc> {
    return vec4<acc>(st.k_n[0], st.k_n[1], st.k_n[2], st.k_n[3]);
}
