//! GK-Brittle and BRM failure criterion and step (SPEC §5.1, paper eqs.
//! 4–5). WGSL twin: `shaders/law/brittle.wgsl` (`breaks`, `brittle_step`).

use super::contact::{add3, commit, norm3, on_break};
use super::{ContactGeometry, ContactLaw, ContactState, StepEvent, Strength};

/// Whether trial forces break a brittle contact of area `area` (m²):
/// `F_n ≥ σ_t·A_c` (tension positive), or `|F_s| ≥ max(0, τ·A_c − μ·F_n)`.
/// Compression raises the shear strength, tension lowers it; compression
/// alone never breaks a contact.
#[inline(always)]
pub fn breaks(
    strength: &Strength,
    area: f64,
    normal_force: f64,
    shear_force_norm: f64,
    shear: bool,
) -> bool {
    if normal_force >= strength.tensile * area {
        return true;
    }
    shear && shear_force_norm >= strength.shear_strength(area, 1.0, normal_force)
}

/// One step of a brittle contact: the trial forces either break it (it
/// lets go, or turns frictional if closed in compression) or are committed.
#[inline(always)]
pub(super) fn brittle_step<const SHEAR: bool, const K: usize>(
    law: &ContactLaw,
    geom: &ContactGeometry,
    st: &mut ContactState,
    strength: Strength,
    df_n: f64,
    df_s: [f64; 3],
) -> StepEvent {
    let f_n = st.normal.force[0] + df_n;
    let f_s = add3(st.shear.force, df_s);
    if breaks(&strength, geom.area, f_n, norm3(f_s), SHEAR) {
        st.broken = true;
        st.damage = 1.0;
        on_break::<SHEAR, K>(law, geom, st, df_n, df_s);
        StepEvent::Broke
    } else {
        commit::<SHEAR, K>(law, geom, st, df_n, df_s);
        StepEvent::None
    }
}
