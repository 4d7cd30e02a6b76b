//! One contact's step (SPEC §4–5): the GK trial, then the law's damage
//! (brittle, bilinear) or the frictional path of a broken or cohesionless
//! contact. The dispatcher over the laws; the laws and their shared pieces
//! are in the files beside it.

use super::contact::{add3, capped_shear_increment, inv_shear_scale, on_break, scales};
use super::intact;
use super::{
    ContactGeometry, ContactIncrement, ContactLaw, ContactState, Damage, LaneGeometry, LaneState,
    StepEvent,
};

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
///
/// The intact path is [`super::intact`]'s, on one `f64` lane: the same code
/// the SIMD blocks run on eight. A break and the frictional law are here.
#[inline(always)]
pub fn step_with<const SHEAR: bool, const K: usize>(
    law: &ContactLaw,
    geom: &ContactGeometry,
    st: &mut ContactState,
    inc: &ContactIncrement,
) -> StepEvent {
    let old_opening = st.opening;
    if st.broken || matches!(law.damage, Damage::NoCohesion) {
        st.opening += inc.normal;
        if SHEAR {
            st.shear_displacement = add3(st.shear_displacement, inc.shear);
        }
        frictional_step::<SHEAR, K>(law, geom, st, old_opening, inc);
        return StepEvent::None;
    }
    let g = LaneGeometry {
        scale: geom.scale,
        area: geom.area,
        inv_scale: geom.inv_scale,
    };
    let mut ls = LaneState::<f64, K>::of(st);
    intact::add_increments::<f64, SHEAR, K>(&mut ls, inc.normal, &inc.shear);
    let (df_n, df_s) =
        intact::trial_increments::<f64, SHEAR, K>(law, &g, &ls, inc.normal, &inc.shear);
    let t = intact::apply_damage_rule::<f64, SHEAR, K>(law, &g, &mut ls, false, df_n, df_s);
    if t.event {
        // The break takes the trial increments (before any cap).
        ls.store(st);
        st.broken = true;
        st.damage = 1.0;
        on_break::<SHEAR, K>(law, geom, st, df_n, df_s);
        return StepEvent::Broke;
    }
    intact::commit::<f64, SHEAR, K>(law, &g, &mut ls, &t);
    ls.store(st);
    StepEvent::None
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
