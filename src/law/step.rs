//! One contact's step (SPEC §4–5): the GK trial, then the law's damage
//! (brittle, bilinear) or the frictional path of a broken or cohesionless
//! contact. The dispatcher over the laws; the laws and their shared pieces
//! are in the files beside it.

use super::contact::{add3, capped_shear_increment, commit, inv_shear_scale, scales};
use super::{ContactGeometry, ContactIncrement, ContactLaw, ContactState, Damage, StepEvent};

/// Advance one contact by one step (SPEC §4–5). `geom` and `law` are fixed
/// for the contact; `inc` are this step's displacement increments.
#[inline(always)]
pub fn step(
    law: &ContactLaw,
    geom: &ContactGeometry,
    st: &mut ContactState,
    inc: &ContactIncrement,
) -> StepEvent {
    match (law.has_shear(), law.gk.n_kelvin) {
        (true, 0) => step_with::<true, 0>(law, geom, st, inc),
        (true, 1) => step_with::<true, 1>(law, geom, st, inc),
        (true, 2) => step_with::<true, 2>(law, geom, st, inc),
        (true, 3) => step_with::<true, 3>(law, geom, st, inc),
        (true, _) => step_with::<true, 4>(law, geom, st, inc),
        (false, 0) => step_with::<false, 0>(law, geom, st, inc),
        (false, 1) => step_with::<false, 1>(law, geom, st, inc),
        (false, 2) => step_with::<false, 2>(law, geom, st, inc),
        (false, 3) => step_with::<false, 3>(law, geom, st, inc),
        (false, _) => step_with::<false, 4>(law, geom, st, inc),
    }
}

/// [`step`] with the shear direction and the number of Kelvin units decided
/// at compile time: `SHEAR` must equal `law.has_shear()` and `K` must equal
/// `law.gk.n_kelvin` (the stepper monomorphises its hot loop on both).
#[inline(always)]
pub fn step_with<const SHEAR: bool, const K: usize>(
    law: &ContactLaw,
    geom: &ContactGeometry,
    st: &mut ContactState,
    inc: &ContactIncrement,
) -> StepEvent {
    let shear = SHEAR;
    let old_opening = st.opening;
    st.opening += inc.normal;
    if shear {
        st.shear_displacement = add3(st.shear_displacement, inc.shear);
    }
    if st.broken || matches!(law.damage, Damage::NoCohesion) {
        frictional_step::<SHEAR, K>(law, geom, st, old_opening, inc);
        return StepEvent::None;
    }
    let (s_n, s_s) = scales(law, geom);
    let df_n = law
        .gk
        .trial_increment_k::<_, K>(&st.normal, s_n, [inc.normal])[0];
    let df_s = if shear {
        law.gk.trial_increment_k::<_, K>(&st.shear, s_s, inc.shear)
    } else {
        [0.0; 3]
    };
    match law.damage {
        // NoCohesion took the frictional path above.
        Damage::None | Damage::NoCohesion => {
            commit::<SHEAR, K>(law, geom, st, df_n, df_s);
            StepEvent::None
        }
        Damage::Brittle(strength) => {
            super::brittle::brittle_step::<SHEAR, K>(law, geom, st, strength, df_n, df_s)
        }
        Damage::Bilinear(strength, energy) => {
            super::bilinear::bilinear_step::<SHEAR, K>(law, geom, st, strength, energy, df_n, df_s)
        }
    }
}

/// A broken or cohesionless contact (SPEC §5.4): while open (`u_n ≥ 0`) it
/// carries nothing and keeps no history; while closed, the normal law runs
/// from zero history on the part of the increment below `u_n = 0`, tension is
/// never carried, and shear is limited to `μ·|F_n|` (eq. 18).
#[inline(always)]
fn frictional_step<const SHEAR: bool, const K: usize>(
    law: &ContactLaw,
    geom: &ContactGeometry,
    st: &mut ContactState,
    old_opening: f64,
    inc: &ContactIncrement,
) {
    if st.opening >= 0.0 {
        st.normal.clear();
        st.shear.clear();
        return;
    }
    let gk = &law.gk;
    let du_n = st.opening - old_opening.min(0.0);
    let df_n = gk.trial_increment_k::<_, K>(&st.normal, geom.scale, [du_n])[0];
    let f_n = st.normal.force[0] + df_n;
    if f_n >= 0.0 {
        // Separating while still geometrically closed: no tension.
        st.normal.clear();
        st.shear.clear();
        return;
    }
    gk.commit_k::<_, K>(&mut st.normal, geom.inv_scale, [df_n]);
    if SHEAR {
        let (_, s_s) = scales(law, geom);
        let df_s = gk.trial_increment_k::<_, K>(&st.shear, s_s, inc.shear);
        let df_s = capped_shear_increment(st.shear.force, df_s, law.friction * f_n.abs());
        gk.commit_k::<_, K>(&mut st.shear, inv_shear_scale(law, geom), df_s);
    }
}
