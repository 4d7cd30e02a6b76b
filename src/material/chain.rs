//! The macroscopic generalised Kelvin chain — a Maxwell spring and dashpot
//! in series with N Kelvin units (SPEC §3–4, the paper's eq. 1 before
//! eq. 20 scales it to a contact) — and its response functions: the
//! complex modulus, the creep compliance and the relaxation modulus.
//!
//! The creep compliance is the chain's closed form,
//! `J(t) = 1/E_m + t/C_m + Σ_k (1/E_k)(1 − exp(−t·E_k/C_k))`;
//! the complex compliance its Fourier transform,
//! `J*(ω) = 1/E_m − i/(ω·C_m) + Σ_k 1/(E_k + iω·C_k)`, and `E* = 1/J*`.
//! The relaxation modulus is the exact interconversion of `J`
//! ([`GkChain::relaxation_prony`]): a sum of N + 1 decaying exponentials.

use super::roots::{bracketed_root, interlaced_zeros};
use crate::law::{GkParameters, KelvinUnit, MAX_KELVIN};

/// The macroscopic GK chain: Maxwell pair and Kelvin units.
#[derive(Clone, Debug, PartialEq)]
pub struct GkChain {
    /// The Maxwell spring E_m, Pa.
    pub maxwell_modulus: f64,
    /// The Maxwell dashpot C_m, Pa·s; `None`: no dashpot (a solid).
    pub maxwell_viscosity: Option<f64>,
    /// The Kelvin units (E_k ∥ C_k), in any order.
    pub kelvin: Vec<KelvinUnit>,
}

/// A generalised Maxwell model's relaxation modulus
/// `E(t) = E_∞ + Σ_i E_i·exp(−t/ρ_i)` (a relaxation Prony series).
#[derive(Clone, Debug, PartialEq)]
pub struct RelaxationSeries {
    /// The long-time modulus E_∞, Pa (0 for a fluid).
    pub long_time_modulus: f64,
    /// Per arm (E_i, Pa; ρ_i, s).
    pub arms: Vec<(f64, f64)>,
}

impl RelaxationSeries {
    /// `E(t)`, Pa.
    pub fn at(&self, t: f64) -> f64 {
        self.long_time_modulus
            + self
                .arms
                .iter()
                .map(|&(e, rho)| e * (-t / rho).exp())
                .sum::<f64>()
    }

    /// The complex modulus `(E', E'')` at angular frequency `omega`, Pa:
    /// `E' = E_∞ + Σ E_i ω²ρ_i²/(1 + ω²ρ_i²)`, `E'' = Σ E_i ωρ_i/(1 + ω²ρ_i²)`.
    pub fn complex_modulus(&self, omega: f64) -> (f64, f64) {
        let mut re = self.long_time_modulus;
        let mut im = 0.0;
        for &(e, rho) in &self.arms {
            let wr = omega * rho;
            let d = 1.0 + wr * wr;
            re += e * wr * wr / d;
            im += e * wr / d;
        }
        (re, im)
    }
}

impl GkChain {
    /// The creep compliance J(t), 1/Pa, at time `t` ≥ 0, s.
    pub fn creep_compliance(&self, t: f64) -> f64 {
        let mut j = 1.0 / self.maxwell_modulus + t * self.fluidity();
        for k in &self.kelvin {
            j += (1.0 - (-t / k.retardation_time()).exp()) / k.modulus;
        }
        j
    }

    /// The complex compliance `(J', J'')` at angular frequency `omega`
    /// (rad/s), 1/Pa, with `J* = J' − i·J''` (J'' ≥ 0: the strain lags).
    pub fn complex_compliance(&self, omega: f64) -> (f64, f64) {
        let mut re = 1.0 / self.maxwell_modulus;
        let mut im = self.fluidity() / omega;
        for k in &self.kelvin {
            // 1/(E + iωC) = (E − iωC)/(E² + ω²C²).
            let (e, wc) = (k.modulus, omega * k.viscosity);
            let d = e * e + wc * wc;
            re += e / d;
            im += wc / d;
        }
        (re, im)
    }

    /// The dynamic modulus |E*|, Pa, and the phase angle φ, rad, at
    /// angular frequency `omega`, rad/s.
    pub fn dynamic_modulus(&self, omega: f64) -> (f64, f64) {
        let (re, im) = self.complex_compliance(omega);
        (1.0 / re.hypot(im), im.atan2(re))
    }

    /// The same chain with every time scaled by the shift factor `a_t`
    /// (time–temperature superposition: the moduli stay, the viscosities
    /// and so every relaxation and retardation time are multiplied).
    pub fn shifted(&self, a_t: f64) -> GkChain {
        GkChain {
            maxwell_modulus: self.maxwell_modulus,
            maxwell_viscosity: self.maxwell_viscosity.map(|c| c * a_t),
            kelvin: (self.kelvin.iter())
                .map(|k| KelvinUnit {
                    modulus: k.modulus,
                    viscosity: k.viscosity * a_t,
                })
                .collect(),
        }
    }

    /// The chain's relaxation modulus as the exact interconversion of its
    /// creep compliance: with `P(s) = s·J̄(s) = 1/E_m + 1/(C_m·s) + Σ_k
    /// (1/E_k)/(1 + λ_k·s)`, `s·Ē(s) = 1/P(s)`; P's N + 1 zeros
    /// `s_i = −1/ρ_i` (one between each pair of its poles 0, −1/λ_k and
    /// one beyond the last) are the relaxation times, and the residues
    /// give `E_i = 1/(s_i·P'(s_i))`. A fluid: E_∞ = 0.
    pub fn relaxation_prony(&self) -> RelaxationSeries {
        // (compliance, λ) per distinct retardation time: units with one
        // time share a pole.
        let mut units: Vec<(f64, f64)> = Vec::new();
        for k in &self.kelvin {
            let (j, l) = (1.0 / k.modulus, k.retardation_time());
            match units.iter_mut().find(|u| (u.1 - l).abs() <= 1e-12 * l) {
                Some(u) => u.0 += j,
                None => units.push((j, l)),
            }
        }
        units.sort_by(|a, b| b.1.total_cmp(&a.1));
        let (j_g, fluidity) = (1.0 / self.maxwell_modulus, self.fluidity());
        let p = |s: f64| {
            let flow = if fluidity > 0.0 { fluidity / s } else { 0.0 };
            j_g + flow + units.iter().map(|&(j, l)| j / (1.0 + l * s)).sum::<f64>()
        };
        let dp = |s: f64| {
            let flow = if fluidity > 0.0 {
                -fluidity / (s * s)
            } else {
                0.0
            };
            flow - units
                .iter()
                .map(|&(j, l)| j * l / ((1.0 + l * s) * (1.0 + l * s)))
                .sum::<f64>()
        };
        // P's poles on the negative axis, nearest to 0 first: 0 (the
        // dashpot's flow), then −1/λ by decreasing λ.
        let mut poles: Vec<f64> = Vec::new();
        if fluidity > 0.0 {
            poles.push(0.0);
        }
        poles.extend(units.iter().map(|&(_, l)| -1.0 / l));
        let arms = interlaced_zeros(&p, &poles)
            .into_iter()
            .map(|s| (1.0 / (s * dp(s)), -1.0 / s))
            .collect();
        RelaxationSeries {
            // A solid's E(∞) = 1/J(∞); a fluid flows to 0.
            long_time_modulus: if fluidity > 0.0 { 0.0 } else { 1.0 / p(0.0) },
            arms,
        }
    }

    /// 1/C_m, 1/(Pa·s) (0 without a dashpot).
    pub fn fluidity(&self) -> f64 {
        self.maxwell_viscosity.map_or(0.0, |c| 1.0 / c)
    }

    /// The chain as the GK law's parameters (macroscopic, before eq. 20
    /// scales them to a contact); an error beyond the law's Kelvin units.
    pub fn parameters(&self) -> Result<GkParameters, String> {
        GkParameters::new(self.maxwell_modulus, self.maxwell_viscosity, &self.kelvin).ok_or_else(
            || {
                format!(
                    "{} Kelvin units: the GK law has at most {MAX_KELVIN}",
                    self.kelvin.len()
                )
            },
        )
    }
}

/// A fluid relaxation Prony series (E_∞ = 0, N arms) as the GK chain of
/// the same material (N − 1 Kelvin units), by the exact interconversion:
/// `Q(s) = s·Ē(s) = Σ_i E_i·ρ_i·s/(1 + ρ_i·s)` has the zero s = 0 (the
/// Maxwell dashpot, `C_m = Σ E_i·ρ_i`) and one zero `s_k = −1/λ_k` between
/// each pair of its poles −1/ρ_i (the Kelvin units' retardation times);
/// `J̄ = 1/(s·Q)` gives `1/E_k = −1/(s_k·Q'(s_k))` and `1/E_m = 1/Σ E_i`.
pub fn chain_of_relaxation(series: &RelaxationSeries) -> Result<GkChain, String> {
    if series.long_time_modulus != 0.0 {
        return Err(format!(
            "a long-time modulus E_inf = {} Pa makes the material a solid; the GK chain's Maxwell dashpot makes it a fluid (E(t) → 0): give long_time_modulus = 0, or the creep compliance form",
            series.long_time_modulus
        ));
    }
    if series.arms.is_empty() {
        return Err("a relaxation series needs at least one arm".into());
    }
    for &(e, rho) in &series.arms {
        if !(e > 0.0 && e.is_finite() && rho > 0.0 && rho.is_finite()) {
            return Err(format!(
                "every arm needs a positive modulus and time, got E = {e} Pa, ρ = {rho} s"
            ));
        }
    }
    let arms = &series.arms;
    let q = |s: f64| {
        arms.iter()
            .map(|&(e, r)| e * r * s / (1.0 + r * s))
            .sum::<f64>()
    };
    let dq = |s: f64| {
        arms.iter()
            .map(|&(e, r)| e * r / ((1.0 + r * s) * (1.0 + r * s)))
            .sum::<f64>()
    };
    let mut rhos: Vec<f64> = arms.iter().map(|&(_, r)| r).collect();
    rhos.sort_by(|a, b| b.total_cmp(a));
    rhos.dedup();
    // Q's poles, nearest to 0 first; one zero strictly between each pair.
    let poles: Vec<f64> = rhos.iter().map(|r| -1.0 / r).collect();
    let mut kelvin = Vec::new();
    for w in poles.windows(2) {
        let s = bracketed_root(&q, w[1], w[0]).ok_or("no zero between two poles")?;
        let lambda = -1.0 / s;
        let modulus = -s * dq(s);
        kelvin.push(KelvinUnit {
            modulus,
            viscosity: modulus * lambda,
        });
    }
    let glassy: f64 = arms.iter().map(|&(e, _)| e).sum();
    let viscosity: f64 = arms.iter().map(|&(e, r)| e * r).sum();
    Ok(GkChain {
        maxwell_modulus: glassy,
        maxwell_viscosity: Some(viscosity),
        kelvin,
    })
}
