// GK-Bilinear and BSM softening (SPEC §5.2, eqs. 6–17): the damage of one
// direction and the step. Rust twin: src/law/bilinear.rs
// (`SofteningBranch::damage`, `bilinear_step`).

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

// The damage a softening contact's largest displacements reached give
// (eq. 11, both directions summed, not capped; Rust twin:
// law::softening_damage). Both maxima only grow and each branch is
// monotone, so this, capped at 1, is an intact softening contact's D: the
// state stores the maxima and derives D.
fn softening_damage(law: ContactLaw, scale: real, area: real, max_opening: real, max_shear: real, shear: bool) -> real {
    let f_n_max = law.tensile * area;
    let k_n = scale / law.inv_em;
    var d: real = 0.0;
    if (max_opening * k_n >= f_n_max) {
        d = branch_damage(f_n_max, k_n, law.g1, area, max_opening);
    }
    if (shear) {
        let c_max = law.cohesion * area;
        if (c_max > 0.0) {
            let k_s = scale * law.alpha / law.inv_em;
            if (max_shear * k_s >= c_max) {
                d += branch_damage(c_max, k_s, law.g2, area, max_shear);
            }
        }
    }
    return d;
}

// Damage from the largest displacements reached, the force-consistent cap
// (1 − D)·F^max on the normal force, the shear increment capped by eq. 15,
// or the break at D = 1.
fn bilinear_step(law: ContactLaw, shear: bool, st: ptr<function, ContactState>, scale: real, area: real, inv_scale: real, df_n0: real, df_s0: vec3<real>) {
    var df_n = df_n0;
    var df_s = df_s0;
    (*st).max_opening = max((*st).max_opening, (*st).opening);
    let f_n_max = law.tensile * area;
    if (shear) {
        let l2 = len2_acc((*st).sd);
        if (l2 > (*st).max_shear * (*st).max_shear) {
            (*st).max_shear = sqrt(l2);
        }
    }
    let d = softening_damage(law, scale, area, real((*st).max_opening), real((*st).max_shear), shear);
    (*st).damage = max((*st).damage, min(d, 1.0));
    if ((*st).damage >= 1.0) {
        (*st).broken = true;
        (*st).damage = 1.0;
        on_break(law, shear, st, inv_scale, df_n, df_s);
        return;
    }
    let intact = 1.0 - (*st).damage;
    let f_n_cap = intact * f_n_max;
    if ((*st).f_n + acc(df_n) > acc(f_n_cap)) {
        df_n = real(acc(f_n_cap) - (*st).f_n);
    }
    if (shear) {
        let f_s_max = shear_strength(law, area, intact, real((*st).f_n + acc(df_n)));
        df_s = capped_shear_increment((*st).f_s, df_s, f_s_max);
    }
    commit(law, shear, st, inv_scale, df_n, df_s);
}
