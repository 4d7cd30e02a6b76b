// The GK history of one direction (SPEC §4): the trial force increment for
// a displacement increment and the commit of the Kelvin displacements and
// the force. Rust twin: src/law/gk.rs (`GkCoefficients::trial_increment`,
// `GkCoefficients::commit`).

// The state is `acc`, the increments `real`: at mixed precision the
// increment is computed in f32 from the state rounded to f32 (its relative
// error is f32's) and only the sums that accumulate are f64. At f32 and f64
// the conversions are identities.

fn trial_increment_normal(law: ContactLaw, st: ContactState, scale: real, du: real) -> real {
    var relax: real = 0.0;
    for (var i = 0u; i < K; i++) {
        relax += law.am1[i] * real(st.k_n[i]);
    }
    return (scale * (du - relax) - real(st.f_n) * law.b_old_sum) * law.inv_den;
}

fn trial_increment_shear(law: ContactLaw, st: ContactState, scale: real, du: vec3<real>) -> vec3<real> {
    var relax = vec3<real>(0.0);
    for (var i = 0u; i < K; i++) {
        relax += law.am1[i] * vec3<real>(st.k_s[i]);
    }
    return (scale * (du - relax) - vec3<real>(st.f_s) * law.b_old_sum) * law.inv_den;
}

fn commit_normal(law: ContactLaw, st: ptr<function, ContactState>, inv_scale: real, df: real) {
    let f = (*st).f_n;
    if (!SINGLE) {
        // f64: the CPU reference's operations, in its order; mixed: the
        // same sums in f64 of f32 terms.
        for (var i = 0u; i < K; i++) {
            let u = (*st).k_n[i];
            (*st).k_n[i] = u + acc(law.am1[i] * real(u))
                + acc((law.b_old[i] * real(f) + law.b_inc[i] * df) * inv_scale);
        }
        (*st).f_n = f + acc(df);
        return;
    }
    for (var i = 0u; i < K; i++) {
        let u = (*st).k_n[i];
        let inc = acc(law.am1[i] * real(u) + (law.b_old[i] * real(f) + law.b_inc[i] * df) * inv_scale);
        let y = inc - (*st).k_n_c[i];
        let t = u + y;
        (*st).k_n_c[i] = (t - u) - y;
        (*st).k_n[i] = t;
    }
    let y = acc(df) - (*st).f_n_c;
    let t = f + y;
    (*st).f_n_c = (t - f) - y;
    (*st).f_n = t;
}

fn commit_shear(law: ContactLaw, st: ptr<function, ContactState>, inv_scale: real, df: vec3<real>) {
    let f = (*st).f_s;
    for (var i = 0u; i < K; i++) {
        let u = (*st).k_s[i];
        (*st).k_s[i] = u + vec3<acc>(law.am1[i] * vec3<real>(u))
            + vec3<acc>((law.b_old[i] * vec3<real>(f) + law.b_inc[i] * df) * inv_scale);
    }
    (*st).f_s = f + vec3<acc>(df);
}

