//! GK-Bilinear and BSM softening (SPEC §5.2, paper eqs. 6–17), on lanes
//! ([`super::lane`]): the branch of each direction, the damage the largest
//! displacements give, and the softening rule of one step (the caps). The
//! scalar step and the SIMD blocks both call [`soften`] through
//! [`super::intact::apply_damage_rule`]. WGSL twin: `bilinear.wgsl` beside
//! this file (`branch_damage`, `bilinear_step`).

use super::lane::{self, Lane, Mask};
use super::{
    ContactGeometry, ContactLaw, FractureEnergy, LaneGeometry, LaneState, Strength, Trial,
};

/// The three displacements that shape the softening of one direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SofteningBranch<L = f64> {
    /// `u^max = F^max/k`: damage starts here, m.
    pub u_max: L,
    /// `u^0 = 0.75·G·A_c/F^max + u^max`: D = 0.75 here, m.
    pub u_0: L,
    /// `u^d = 5.0·G·A_c/F^max + u^max`: D = 1 here, m.
    pub u_d: L,
}

impl<L: Lane> SofteningBranch<L> {
    /// The branch for strength force `f_max` (N), spring stiffness `k` (N/m),
    /// fracture energy `g` (N/m) and contact area `area` (m²).
    #[inline(always)]
    pub fn new(f_max: L, k: L, g: f64, area: L) -> Self {
        let c = L::splat;
        let u_max = f_max / k;
        let w = c(g) * area / f_max;
        Self {
            u_max,
            u_0: c(0.75) * w + u_max,
            u_d: c(5.0) * w + u_max,
        }
    }

    /// Damage of this direction for the largest displacement reached, `u`
    /// (eq. 11; its branches as selects).
    #[inline(always)]
    pub fn damage(&self, u: L) -> L {
        let c = L::splat;
        let rising = c(0.75) * (u - self.u_max) / (self.u_0 - self.u_max);
        let falling = c(0.75) + c(0.25) * (u - self.u_0) / (self.u_d - self.u_0);
        L::select(
            u.lt(self.u_max),
            c(0.0),
            L::select(
                u.lt(self.u_0),
                rising,
                L::select(u.lt(self.u_d), falling, c(1.0)),
            ),
        )
    }
}

/// The damage a softening contact's largest displacements reached give
/// (eq. 11, both directions summed, not yet capped at 1): `shear` with the
/// shear direction. D is this, capped, for every intact softening contact
/// (both maxima only grow and each branch is monotone, so the largest D
/// reached is the current one); the GPU stores the maxima and derives D.
#[inline(always)]
pub fn softening_damage(
    law: &ContactLaw,
    geom: &ContactGeometry,
    strength: Strength,
    energy: FractureEnergy,
    max_opening: f64,
    max_shear: f64,
    shear: bool,
) -> f64 {
    softening_damage_lanes::<f64>(
        law,
        geom.scale,
        geom.area,
        strength,
        energy,
        max_opening,
        max_shear,
        shear,
    )
}

/// [`softening_damage`] on lanes, for stiffness scale `scale` (m) and area
/// `area` (m²). A branch is built only where some lane is past its onset
/// (`u^max = F^max/k`, tested as a product): before the peak almost no
/// contact is, and a branch's divisions are the costliest arithmetic of
/// the step. A lane below the onset adds 0 either way.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn softening_damage_lanes<L: Lane>(
    law: &ContactLaw,
    scale: L,
    area: L,
    strength: Strength,
    energy: FractureEnergy,
    max_opening: L,
    max_shear: L,
    shear: bool,
) -> L {
    let c = L::splat;
    let zero = c(0.0);
    let gk = &law.gk;
    let f_n_max = c(strength.tensile) * area;
    // GkCoefficients::maxwell_stiffness.
    let k_n = scale / c(gk.inv_maxwell_modulus);
    let onset_n = (max_opening * k_n).ge(f_n_max);
    let mut d = zero;
    if onset_n.any() {
        let d_n = SofteningBranch::new(f_n_max, k_n, energy.mode_i, area).damage(max_opening);
        d = L::select(onset_n, d_n, zero);
    }
    if shear {
        let c_max = c(strength.cohesion) * area;
        let k_s = scale * c(law.shear_ratio) / c(gk.inv_maxwell_modulus);
        let onset_s = c_max.gt(zero) & (max_shear * k_s).ge(c_max);
        if onset_s.any() {
            let d_s = SofteningBranch::new(c_max, k_s, energy.mode_ii, area).damage(max_shear);
            // `d + 0.0` is `d` (d ≥ +0): a lane below the onset adds nothing.
            d = d + L::select(onset_s, d_s, zero);
        }
    }
    d
}

/// One step of the softening rule on the trial `t`: the largest
/// displacements and the damage they give (D never decreases), the break
/// where D reaches 1 (`t.event`), the force-consistent cap `(1 − D)·F^max`
/// on the normal force and eq. 15's cap on the shear force. A `broken`
/// lane's maxima and damage stay as they are (SPEC §5.4).
#[inline(always)]
pub(super) fn soften<L: Lane, const SHEAR: bool, const K: usize>(
    law: &ContactLaw,
    g: &LaneGeometry<L>,
    st: &mut LaneState<L, K>,
    broken: L::M,
    strength: Strength,
    energy: FractureEnergy,
    t: &mut Trial<L>,
) {
    let c = L::splat;
    let area = g.area;
    // Compression never damages (max_opening starts at 0).
    st.max_opening = L::select(broken, st.max_opening, st.max_opening.max(st.opening));
    if SHEAR {
        let len2 = lane::norm2(&st.sd);
        let past = len2.gt(st.max_shear * st.max_shear) & !broken;
        if past.any() {
            st.max_shear = L::select(past, len2.sqrt(), st.max_shear);
        }
    }
    let d = softening_damage_lanes::<L>(
        law,
        g.scale,
        area,
        strength,
        energy,
        st.max_opening,
        st.max_shear,
        SHEAR,
    );
    st.damage = L::select(broken, st.damage, st.damage.max(d.min(c(1.0))));
    t.event = t.event | st.damage.ge(c(1.0));
    let intact = c(1.0) - st.damage;
    let f_n_max = c(strength.tensile) * area;
    let f_n_cap = intact * f_n_max;
    // Force consistency: the units advance with the capped force; the rest
    // of the increment is damage opening.
    let over_n = t.f_n.gt(f_n_cap);
    t.df_n = L::select(over_n, f_n_cap - st.f_n, t.df_n);
    t.f_n = L::select(over_n, st.f_n + t.df_n, t.f_n);
    if SHEAR {
        // Eq. 15 with the capped normal force of this step.
        let limit = strength.shear_limit::<L>(area, intact, t.f_n);
        let len2 = lane::norm2(&t.f_s);
        super::contact::cap_shear::<L>(&st.fs, &mut t.df_s, &mut t.f_s, len2, limit);
    }
}
