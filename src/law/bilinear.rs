//! GK-Bilinear and BSM softening (SPEC §5.2, paper eqs. 6–17).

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
