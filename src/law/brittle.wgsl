// GK-Brittle and BRM (SPEC §5.1, eqs. 4–5): the failure criterion and the
// step. Rust twin: src/law/brittle.rs (`breaks`; the step is in intact.rs and step.rs).

// Whether trial forces break a brittle contact: F_n ≥ σ_t·A_c, or, with
// shear, |F_s| ≥ max(0, τ·A_c − μ·F_n).
fn breaks(law: ContactLaw, area: real, f_n: real, f_s: vec3<real>, shear: bool) -> bool {
    var broke = f_n >= law.tensile * area;
    if (!broke && shear) {
        broke = sqrt(len2(f_s)) >= shear_strength(law, area, 1.0, f_n);
    }
    return broke;
}

// The trial forces either break the contact (it lets go, or turns
// frictional if closed in compression) or are committed.
fn brittle_step(law: ContactLaw, shear: bool, st: ptr<function, ContactState>, area: real, inv_scale: real, df_n: real, df_s: vec3<real>) {
    // The trial forces in `acc`, compared in `real`.
    let f_n = real((*st).f_n + acc(df_n));
    let f_s = vec3<real>((*st).f_s + vec3<acc>(df_s));
    if (breaks(law, area, f_n, f_s, shear)) {
        (*st).broken = true;
        (*st).damage = 1.0;
        on_break(law, shear, st, inv_scale, df_n, df_s);
    } else {
        commit(law, shear, st, inv_scale, df_n, df_s);
    }
}
