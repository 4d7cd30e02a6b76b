//! The incremental generalised Kelvin (GK) law (SPEC §4, paper eqs. 1–3).
//!
//! Elements in series: a Maxwell spring κ_m, a Maxwell dashpot η_m and N Kelvin
//! units (κ_i ∥ η_i). All contact stiffnesses are a material modulus times a
//! per-contact *stiffness scale* `s` in metres (eq. 20: `s = δ·A_c/L`), so
//! `κ = E·s` and `η = C·s`. The retardation time `τ_i = C_i/E_i` does not depend
//! on the contact, and the step coefficients are computed once per material in
//! "specific" form (compliances in 1/Pa); a contact divides them by its `s`.
//!
//! One step, per direction, with the increment of total displacement `Δu`:
//!
//! ```text
//! ΔF  = [s·(Δu − Σ_i (a_i − 1)·u_i) − F·B_old] / D
//! u_i ← u_i + (a_i − 1)·u_i + (b_old_i·F + b_inc_i·ΔF)/s
//! F   ← F + ΔF
//! ```
//!
//! with `B_old = Σ b_old_i + c_old` and `D = 1/E_m + Σ b_inc_i + c_inc`.
//! The paper's and the exact scheme use the mean force `F̄ = F + ΔF/2`, i.e.
//! `b_inc = b_old/2`; this is SPEC §4's formula written once for all schemes.

use serde::{Deserialize, Serialize};

use super::lane::Lane;

/// The largest number of Kelvin units a material may have (SPEC §4: 0 ≤ N ≤ 4).
pub const MAX_KELVIN: usize = 4;

/// How the Kelvin units and the dashpot are integrated over one step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Scheme {
    /// Eq. 2 as printed: `b_i = Δt·exp(−Δt/(2τ_i))/η_i`. Second order for
    /// Δt ≪ τ_i; drops the unit's compliance when Δt ≳ τ_i. The paper's choice,
    /// hence the default for the paper's scenes.
    #[default]
    Paper,
    /// Exponential integrator with the mean force (SPEC §4):
    /// `b_i = (1 − a_i)/κ_i`. Exact for a force constant over the step and
    /// correct in the stiff limit Δt ≫ τ_i (the unit becomes a spring).
    Exact,
    /// Exponential integrator for a force linear over the step (first-order
    /// hold): `b_old = (1 − a_i)/κ_i`, `b_inc = (1 − τ_i(1 − a_i)/Δt)/κ_i`.
    /// Also exact for a constant force, and additionally exact for a force
    /// ramp, which removes the `ΔF/(2κ_i)` lag the mean-force schemes keep in
    /// a unit with Δt ≫ τ_i. Agrees with the other two to second order.
    ExactLinear,
}

/// One spring–dashpot pair of the model, as macroscopic moduli.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KelvinUnit {
    /// Spring modulus E_i, Pa.
    pub modulus: f64,
    /// Dashpot viscosity C_i, Pa·s.
    pub viscosity: f64,
}

impl KelvinUnit {
    /// Retardation time τ_i = C_i/E_i, s.
    pub fn retardation_time(&self) -> f64 {
        self.viscosity / self.modulus
    }
}

/// Macroscopic parameters of a GK material (moduli in Pa, viscosities in Pa·s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GkParameters {
    /// Maxwell spring modulus E_m, Pa.
    pub maxwell_modulus: f64,
    /// Maxwell dashpot viscosity C_m, Pa·s; `None` = no dashpot (a solid).
    pub maxwell_viscosity: Option<f64>,
    /// Kelvin units in use.
    pub kelvin: [KelvinUnit; MAX_KELVIN],
    /// How many of `kelvin` are used.
    pub n_kelvin: usize,
}

impl GkParameters {
    /// A linear spring: no dashpot, no Kelvin units.
    pub fn elastic(modulus: f64) -> Self {
        Self {
            maxwell_modulus: modulus,
            maxwell_viscosity: None,
            kelvin: [KelvinUnit {
                modulus: 1.0,
                viscosity: 1.0,
            }; MAX_KELVIN],
            n_kelvin: 0,
        }
    }

    /// A GK material from its Maxwell pair and Kelvin units.
    ///
    /// Returns `None` when more than [`MAX_KELVIN`] units are given.
    pub fn new(
        maxwell_modulus: f64,
        maxwell_viscosity: Option<f64>,
        units: &[KelvinUnit],
    ) -> Option<Self> {
        if units.len() > MAX_KELVIN {
            return None;
        }
        let mut kelvin = [KelvinUnit {
            modulus: 1.0,
            viscosity: 1.0,
        }; MAX_KELVIN];
        kelvin[..units.len()].copy_from_slice(units);
        Some(Self {
            maxwell_modulus,
            maxwell_viscosity,
            kelvin,
            n_kelvin: units.len(),
        })
    }

    /// The Kelvin units in use.
    pub fn units(&self) -> &[KelvinUnit] {
        &self.kelvin[..self.n_kelvin]
    }

    /// Specific creep compliance J(t)·s (1/Pa) of the series model:
    /// `1/E_m + t/C_m + Σ (1/E_i)(1 − e^(−t/τ_i))`.
    pub fn creep_compliance(&self, t: f64) -> f64 {
        let mut j = 1.0 / self.maxwell_modulus;
        if let Some(c) = self.maxwell_viscosity {
            j += t / c;
        }
        for k in self.units() {
            j += -(-t / k.retardation_time()).exp_m1() / k.modulus;
        }
        j
    }

    /// Kelvin units whose Δt/τ_i is at least `threshold`: (index, Δt/τ_i).
    /// With [`Scheme::Paper`] such a unit loses its compliance (SPEC §4).
    pub fn stiff_units(&self, dt: f64, threshold: f64) -> Vec<(usize, f64)> {
        self.units()
            .iter()
            .enumerate()
            .map(|(i, k)| (i, dt / k.retardation_time()))
            .filter(|&(_, r)| r >= threshold)
            .collect()
    }

    /// Step coefficients for time step `dt` (s) and `scheme`, in f64.
    pub fn coefficients(&self, dt: f64, scheme: Scheme) -> GkCoefficients {
        let mut c = GkCoefficients {
            n_kelvin: self.n_kelvin,
            a_minus_1: [0.0; MAX_KELVIN],
            b_old: [0.0; MAX_KELVIN],
            b_inc: [0.0; MAX_KELVIN],
            b_old_sum: 0.0,
            inv_denominator: 0.0,
            inv_maxwell_modulus: 1.0 / self.maxwell_modulus,
        };
        let mut inc_sum = 0.0;
        for (i, k) in self.units().iter().enumerate() {
            let x = dt / k.retardation_time();
            // a − 1 via expm1: 1 − e^(−x) loses all digits for x ~ 1e-8 otherwise.
            let am1 = (-x).exp_m1();
            let (b_old, b_inc) = match scheme {
                Scheme::Paper => {
                    let b = dt * (-0.5 * x).exp() / k.viscosity;
                    (b, 0.5 * b)
                }
                Scheme::Exact => {
                    let b = -am1 / k.modulus;
                    (b, 0.5 * b)
                }
                Scheme::ExactLinear => {
                    // 1 − (1 − e^(−x))/x, by its series where it cancels.
                    let w = if x < 1e-3 {
                        x * (0.5 - x * (1.0 / 6.0 - x * (1.0 / 24.0 - x / 120.0)))
                    } else {
                        1.0 + am1 / x
                    };
                    (-am1 / k.modulus, w / k.modulus)
                }
            };
            c.a_minus_1[i] = am1;
            c.b_old[i] = b_old;
            c.b_inc[i] = b_inc;
            c.b_old_sum += b_old;
            inc_sum += b_inc;
        }
        if let Some(visc) = self.maxwell_viscosity {
            // The dashpot rate is F/η_m: the mean force is exact for a linear force.
            let cd = dt / visc;
            c.b_old_sum += cd;
            inc_sum += 0.5 * cd;
        }
        c.inv_denominator = 1.0 / (c.inv_maxwell_modulus + inc_sum);
        c
    }
}

/// Per-material step coefficients in specific form (compliances in 1/Pa),
/// computed on the host in f64 once per material and time step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GkCoefficients {
    /// Kelvin units in use.
    pub n_kelvin: usize,
    /// `a_i − 1 = expm1(−Δt/τ_i)`.
    pub a_minus_1: [f64; MAX_KELVIN],
    /// Specific compliance that multiplies the force at the start of the step, 1/Pa.
    pub b_old: [f64; MAX_KELVIN],
    /// Specific compliance that multiplies the force increment, 1/Pa.
    pub b_inc: [f64; MAX_KELVIN],
    /// `Σ b_old_i + Δt/C_m`, 1/Pa.
    pub b_old_sum: f64,
    /// `1 / (1/E_m + Σ b_inc_i + Δt/(2C_m))`, Pa.
    pub inv_denominator: f64,
    /// `1/E_m`, 1/Pa.
    pub inv_maxwell_modulus: f64,
}

/// The state of one direction of a GK contact: its force and the Kelvin
/// displacements. `D = 1` for the normal direction, `D = 3` for shear vectors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GkHistory<const D: usize> {
    /// Force, N (normal: positive in tension).
    pub force: [f64; D],
    /// Kelvin unit displacements, m.
    pub kelvin: [[f64; D]; MAX_KELVIN],
}

impl<const D: usize> Default for GkHistory<D> {
    fn default() -> Self {
        Self {
            force: [0.0; D],
            kelvin: [[0.0; D]; MAX_KELVIN],
        }
    }
}

impl<const D: usize> GkHistory<D> {
    /// Forget everything: zero force and Kelvin displacements.
    pub fn clear(&mut self) {
        *self = Self::default();
    }

    /// The first `K` Kelvin displacements of component `d`, m.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    pub fn component<const K: usize>(&self, d: usize) -> [f64; K] {
        let mut u = [0.0; K];
        for i in 0..K {
            u[i] = self.kelvin[i][d];
        }
        u
    }
}

#[allow(clippy::needless_range_loop)] // index loops mirror the WGSL and vectorise
impl GkCoefficients {
    /// The force increment of one component for its displacement increment
    /// `du` (m), on a contact of stiffness scale `scale` (m), with the
    /// component's force `force` (N) and Kelvin displacements `kelvin` (m)
    /// at the start of the step. The one GK trial: every other form (the
    /// scalar histories, the SIMD blocks) calls this one.
    #[inline(always)]
    pub fn trial_lane<L: Lane, const K: usize>(
        &self,
        kelvin: &[L; K],
        force: L,
        scale: L,
        du: L,
    ) -> L {
        debug_assert_eq!(K, self.n_kelvin);
        let c = L::splat;
        let mut relax = c(0.0);
        for i in 0..K {
            relax = relax + c(self.a_minus_1[i]) * kelvin[i];
        }
        (scale * (du - relax) - force * c(self.b_old_sum)) * c(self.inv_denominator)
    }

    /// Advance one component's Kelvin displacements with the force
    /// increment `df` actually applied (the trial one, or a capped one:
    /// SPEC §5.2 force consistency); returns the new force `force + df`.
    /// The one GK commit.
    #[inline(always)]
    pub fn advance_lane<L: Lane, const K: usize>(
        &self,
        kelvin: &mut [L; K],
        force: L,
        df: L,
        inv_scale: L,
    ) -> L {
        debug_assert_eq!(K, self.n_kelvin);
        let c = L::splat;
        for i in 0..K {
            let u = kelvin[i];
            kelvin[i] = u
                + c(self.a_minus_1[i]) * u
                + (c(self.b_old[i]) * force + c(self.b_inc[i]) * df) * inv_scale;
        }
        force + df
    }

    /// The force increment for a displacement increment `du` (m), on a contact
    /// of stiffness scale `scale` (m). Does not change the history.
    #[inline(always)]
    pub fn trial_increment<const D: usize>(
        &self,
        h: &GkHistory<D>,
        scale: f64,
        du: [f64; D],
    ) -> [f64; D] {
        match self.n_kelvin {
            0 => self.trial_increment_k::<D, 0>(h, scale, du),
            1 => self.trial_increment_k::<D, 1>(h, scale, du),
            2 => self.trial_increment_k::<D, 2>(h, scale, du),
            3 => self.trial_increment_k::<D, 3>(h, scale, du),
            _ => self.trial_increment_k::<D, 4>(h, scale, du),
        }
    }

    /// [`Self::trial_increment`] with `K = n_kelvin` known at compile time
    /// (unrolled loops in the stepper's hot path).
    #[inline(always)]
    pub fn trial_increment_k<const D: usize, const K: usize>(
        &self,
        h: &GkHistory<D>,
        scale: f64,
        du: [f64; D],
    ) -> [f64; D] {
        let mut df = [0.0; D];
        for d in 0..D {
            df[d] = self.trial_lane::<f64, K>(&h.component::<K>(d), h.force[d], scale, du[d]);
        }
        df
    }

    /// [`Self::commit`] with `K = n_kelvin` known at compile time.
    #[inline(always)]
    pub fn commit_k<const D: usize, const K: usize>(
        &self,
        h: &mut GkHistory<D>,
        inv_scale: f64,
        df: [f64; D],
    ) {
        for d in 0..D {
            let mut kelvin = h.component::<K>(d);
            h.force[d] = self.advance_lane::<f64, K>(&mut kelvin, h.force[d], df[d], inv_scale);
            for i in 0..K {
                h.kelvin[i][d] = kelvin[i];
            }
        }
    }

    /// Advance the history with the force increment `df` actually applied
    /// (the trial one, or a capped one: SPEC §5.2 force consistency).
    #[inline(always)]
    pub fn commit<const D: usize>(&self, h: &mut GkHistory<D>, inv_scale: f64, df: [f64; D]) {
        match self.n_kelvin {
            0 => self.commit_k::<D, 0>(h, inv_scale, df),
            1 => self.commit_k::<D, 1>(h, inv_scale, df),
            2 => self.commit_k::<D, 2>(h, inv_scale, df),
            3 => self.commit_k::<D, 3>(h, inv_scale, df),
            _ => self.commit_k::<D, 4>(h, inv_scale, df),
        }
    }

    /// The displacement increment that produces the force increment `df`:
    /// the inverse of [`Self::trial_increment`], for force-driven tests.
    pub fn displacement_for<const D: usize>(
        &self,
        h: &GkHistory<D>,
        scale: f64,
        df: [f64; D],
    ) -> [f64; D] {
        let mut du = [0.0; D];
        for d in 0..D {
            let mut relax = 0.0;
            for i in 0..self.n_kelvin {
                relax += self.a_minus_1[i] * h.kelvin[i][d];
            }
            du[d] = (df[d] / self.inv_denominator + h.force[d] * self.b_old_sum) / scale + relax;
        }
        du
    }

    /// Instantaneous (Maxwell spring) stiffness of a contact, N/m.
    pub fn maxwell_stiffness(&self, scale: f64) -> f64 {
        scale / self.inv_maxwell_modulus
    }
}
