//! Time–temperature superposition: the shift factor a_T(T) by which every
//! relaxation and retardation time at temperature T is the reference
//! temperature's times a_T (reduced frequency f_r = f·a_T).
//!
//! The laws, with temperatures in K and log = log10:
//! - WLF (Williams, Landel and Ferry 1955): `log a_T = −C1·(T − T_ref)/(C2 + T − T_ref)`;
//! - Arrhenius: `log a_T = E_a/(R·ln 10)·(1/T − 1/T_ref)`;
//! - Kaelble (1985): `log a_T = g(T) − g(T_ref)`, `g(T) = −C1·(T − T_d)/(C2 + |T − T_d|)`
//!   with T_d the defining temperature (the reference's by default);
//! - polynomial: `log a_T = Σ_k a_k·(T − T_ref)^k`, k = 1, 2, … (so a_T(T_ref) = 1).

/// The gas constant R, J/(mol·K).
pub const GAS_CONSTANT: f64 = 8.314_462_618;

use crate::units::CELSIUS_ZERO;

/// A shift-factor law.
#[derive(Clone, Debug, PartialEq)]
pub enum ShiftLaw {
    /// WLF with its constants C1 (–) and C2 (K).
    Wlf {
        /// C1.
        c1: f64,
        /// C2, K.
        c2: f64,
    },
    /// Arrhenius with the activation energy E_a, J/mol.
    Arrhenius {
        /// E_a, J/mol.
        activation_energy: f64,
    },
    /// Kaelble with C1, C2 (K) and the defining temperature T_d (K).
    Kaelble {
        /// C1.
        c1: f64,
        /// C2, K.
        c2: f64,
        /// T_d, K.
        defining_temperature: f64,
    },
    /// A polynomial in T − T_ref: coefficients of degree 1, 2, … (1/K^k).
    Polynomial {
        /// a_1, a_2, …
        coefficients: Vec<f64>,
    },
}

impl ShiftLaw {
    /// The law's name in a material file.
    pub fn name(&self) -> &'static str {
        match self {
            ShiftLaw::Wlf { .. } => "wlf",
            ShiftLaw::Arrhenius { .. } => "arrhenius",
            ShiftLaw::Kaelble { .. } => "kaelble",
            ShiftLaw::Polynomial { .. } => "polynomial",
        }
    }

    /// log10 a_T at `t` (K) for the reference temperature `t_ref` (K);
    /// an error where the law has no value (WLF at or below T_ref − C2,
    /// a temperature at or below 0 K).
    pub fn log10_shift(&self, t: f64, t_ref: f64) -> Result<f64, String> {
        if !(t > 0.0 && t_ref > 0.0) {
            return Err(format!(
                "temperatures must be above 0 K, got {t} K and {t_ref} K"
            ));
        }
        let dt = t - t_ref;
        let v = match self {
            ShiftLaw::Wlf { c1, c2 } => {
                if c2 + dt <= 0.0 {
                    return Err(format!(
                        "WLF has no value at {:.2} °C: C2 + T − T_ref = {:.3} K ≤ 0 (C2 = {c2} K, T_ref = {:.2} °C)",
                        t - CELSIUS_ZERO,
                        c2 + dt,
                        t_ref - CELSIUS_ZERO
                    ));
                }
                -c1 * dt / (c2 + dt)
            }
            ShiftLaw::Arrhenius { activation_energy } => {
                activation_energy / (GAS_CONSTANT * std::f64::consts::LN_10)
                    * (1.0 / t - 1.0 / t_ref)
            }
            ShiftLaw::Kaelble {
                c1,
                c2,
                defining_temperature,
            } => {
                let g = |t: f64| {
                    let d = t - defining_temperature;
                    -c1 * d / (c2 + d.abs())
                };
                g(t) - g(t_ref)
            }
            ShiftLaw::Polynomial { coefficients } => coefficients
                .iter()
                .enumerate()
                .map(|(k, a)| a * dt.powi(k as i32 + 1))
                .sum(),
        };
        if v.is_finite() {
            Ok(v)
        } else {
            Err(format!("log10 a_T = {v} at {t} K"))
        }
    }

    /// a_T at `t` for `t_ref` (K).
    pub fn shift(&self, t: f64, t_ref: f64) -> Result<f64, String> {
        Ok(10f64.powf(self.log10_shift(t, t_ref)?))
    }
}
