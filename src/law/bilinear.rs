//! GK-Bilinear and BSM softening (SPEC §5.2, paper eqs. 6–17): the branch
//! of each direction and the bilinear step. WGSL twin:
//! `shaders/law/bilinear.wgsl` (`branch_damage`, `bilinear_step`).

use super::contact::{capped_shear_increment, commit, on_break, scales};
use super::{ContactGeometry, ContactLaw, ContactState, FractureEnergy, StepEvent, Strength};

/// The three displacements that shape the softening of one direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SofteningBranch {
    /// `u^max = F^max/k`: damage starts here, m.
    pub u_max: f64,
    /// `u^0 = 0.75·G·A_c/F^max + u^max`: D = 0.75 here, m.
    pub u_0: f64,
    /// `u^d = 5.0·G·A_c/F^max + u^max`: D = 1 here, m.
    pub u_d: f64,
}

impl SofteningBranch {
    /// The branch for strength force `f_max` (N), spring stiffness `k` (N/m),
    /// fracture energy `g` (N/m) and contact area `area` (m²).
    #[inline(always)]
    pub fn new(f_max: f64, k: f64, g: f64, area: f64) -> Self {
        let u_max = f_max / k;
        let w = g * area / f_max;
        Self {
            u_max,
            u_0: 0.75 * w + u_max,
            u_d: 5.0 * w + u_max,
        }
    }

    /// Damage of this direction for the largest displacement reached, `u` (eq. 11).
    #[inline(always)]
    pub fn damage(&self, u: f64) -> f64 {
        if u < self.u_max {
            0.0
        } else if u < self.u_0 {
            0.75 * (u - self.u_max) / (self.u_0 - self.u_max)
        } else if u < self.u_d {
            0.75 + 0.25 * (u - self.u_0) / (self.u_d - self.u_0)
        } else {
            1.0
        }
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
    let (s_n, s_s) = scales(law, geom);
    let gk = &law.gk;
    let area = geom.area;
    let f_n_max = strength.tensile * area;
    let k_n = gk.maxwell_stiffness(s_n);
    // Below u^max (= F^max/k) a direction adds no damage: test it with a
    // product, and build the branch (two divisions) only past it.
    let mut d = 0.0;
    if max_opening * k_n >= f_n_max {
        d = SofteningBranch::new(f_n_max, k_n, energy.mode_i, area).damage(max_opening);
    }
    if shear {
        let c_max = strength.cohesion * area;
        if c_max > 0.0 {
            let k_s = gk.maxwell_stiffness(s_s);
            if max_shear * k_s >= c_max {
                d += SofteningBranch::new(c_max, k_s, energy.mode_ii, area).damage(max_shear);
            }
        }
    }
    d
}

/// One step of a softening contact: damage from the largest displacements
/// reached, the force-consistent cap `(1 − D)·F^max` on the normal force,
/// the shear increment capped by eq. 15, or the break at D = 1.
#[inline(always)]
pub(super) fn bilinear_step<const SHEAR: bool, const K: usize>(
    law: &ContactLaw,
    geom: &ContactGeometry,
    st: &mut ContactState,
    strength: Strength,
    energy: FractureEnergy,
    mut df_n: f64,
    mut df_s: [f64; 3],
) -> StepEvent {
    let shear = SHEAR;
    let area = geom.area;
    // Damage from the largest displacement reached in each direction;
    // compression never damages (max_opening starts at 0).
    st.max_opening = st.max_opening.max(st.opening);
    let f_n_max = strength.tensile * area;
    if shear {
        let sd = st.shear_displacement;
        let len2 = sd[0] * sd[0] + sd[1] * sd[1] + sd[2] * sd[2];
        if len2 > st.max_shear * st.max_shear {
            st.max_shear = len2.sqrt();
        }
    }
    let d = softening_damage(
        law,
        geom,
        strength,
        energy,
        st.max_opening,
        st.max_shear,
        shear,
    );
    // D never decreases.
    st.damage = st.damage.max(d.min(1.0));
    if st.damage >= 1.0 {
        st.broken = true;
        st.damage = 1.0;
        on_break::<SHEAR, K>(law, geom, st, df_n, df_s);
        return StepEvent::Broke;
    }
    let intact = 1.0 - st.damage;
    let f_n_cap = intact * f_n_max;
    let f_n_trial = st.normal.force[0] + df_n;
    if f_n_trial > f_n_cap {
        // Force consistency: the units advance with the capped force; the
        // rest of the increment is damage opening.
        df_n = f_n_cap - st.normal.force[0];
    }
    if shear {
        // Eq. 15 with the capped normal force of this step.
        let f_s_max = strength.shear_strength(area, intact, st.normal.force[0] + df_n);
        df_s = capped_shear_increment(st.shear.force, df_s, f_s_max);
    }
    commit::<SHEAR, K>(law, geom, st, df_n, df_s);
    StepEvent::None
}
