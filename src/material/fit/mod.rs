//! `gkdem material fit`: from dynamic modulus data (|E*| and φ at
//! frequencies and temperatures, AASHTO T 342 / T 378 or a DSR/DMA sweep)
//! to a material: shift factors and a sigmoidal master curve, then the GK
//! chain (Maxwell + N Kelvin units) with non-negative coefficients.
//!
//! 1. Sigmoid and free shifts: `log|E*| = δ + α/(1 + exp(β + γ·log f_r))`,
//!    `log f_r = log f + s_T`, one free `s_T` per temperature (0 at the
//!    reference), by Levenberg–Marquardt on log|E*|.
//! 2. The shift law (WLF or Arrhenius) fitted to those `s_T`.
//! 3. The chain: its complex compliance `J* = J_0 + 1/(iω·η) + Σ J_k/(1 +
//!    iω·λ_k)` is linear in `(J_0, 1/η, J_k)` for fixed `λ_k`, so those come
//!    from non-negative least squares (no negative modulus or viscosity,
//!    ever) on the data's `J* = e^(−iφ)/|E*|` at `ω = 2π·f·a_T`, weighted to
//!    relative errors; the `λ_k` and the shift law's constants around it by
//!    Levenberg–Marquardt (variable projection), started from step 2 and
//!    from `λ_k` spread over the reduced-frequency range. The shifts are
//!    refined with the chain so the material reproduces the data, not the
//!    sigmoid's approximation of it.
//!
//! Phase angles are required: the chain is fitted to the complex modulus.

mod data;
pub mod solve;

pub use data::{parse_csv as data_from_text, read_csv, DataPoint};

use nalgebra::{DMatrix, DVector};

use super::chain::GkChain;
use super::shift::ShiftLaw;
use crate::law::{KelvinUnit, MAX_KELVIN};
use crate::units::Temperature;
use solve::{levenberg_marquardt, nnls};

/// The shift-factor law the fit produces.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShiftKind {
    /// WLF (C1, C2).
    Wlf,
    /// Arrhenius (E_a).
    Arrhenius,
}

/// What the user chooses.
#[derive(Clone, Debug)]
pub struct FitOptions {
    /// Kelvin units N (1 to 4; the paper uses 3).
    pub units: usize,
    /// The reference temperature (default: the tested one nearest the median).
    pub reference_temperature: Option<Temperature>,
    /// The shift law.
    pub shift: ShiftKind,
    /// The largest acceptable RMS relative error of |E*| over the data
    /// (the fit refuses beyond it unless `accept_poor_fit`).
    pub max_residual: f64,
    /// Keep a fit beyond `max_residual` (flagged in the report).
    pub accept_poor_fit: bool,
}

impl Default for FitOptions {
    fn default() -> Self {
        // 5 %: the repeatability of |E*| between replicate specimens in
        // AASHTO T 342's precision statement is of that order.
        FitOptions {
            units: 3,
            reference_temperature: None,
            shift: ShiftKind::Wlf,
            max_residual: 0.05,
            accept_poor_fit: false,
        }
    }
}

/// The fit's residuals at one temperature.
#[derive(Clone, Debug, serde::Serialize)]
pub struct TemperatureResidual {
    /// The temperature, K.
    pub temperature_k: f64,
    /// Data points there.
    pub points: usize,
    /// RMS relative error of |E*|.
    pub modulus_rms: f64,
    /// Largest relative error of |E*|.
    pub modulus_max: f64,
    /// RMS error of φ, degrees (NaN without measured phase angles).
    pub phase_rms_deg: f64,
    /// log10 a_T of the free shift (step 1) and of the fitted law.
    pub log_shift_free: f64,
    /// log10 a_T of the law.
    pub log_shift_law: f64,
}

/// What the fit found.
#[derive(Clone, Debug)]
pub struct FitResult {
    /// The reference temperature.
    pub reference_temperature: Temperature,
    /// The sigmoid's (δ, α, β, γ), log10 Pa and log10 Hz.
    pub sigmoid: [f64; 4],
    /// The shift law (refined with the chain).
    pub shift: ShiftLaw,
    /// The GK chain at the reference temperature.
    pub chain: GkChain,
    /// Per temperature, coldest first.
    pub residuals: Vec<TemperatureResidual>,
    /// The reduced frequencies the data cover at the reference, Hz.
    pub reduced_range_hz: [f64; 2],
    /// RMS relative error of |E*| over all the data.
    pub modulus_rms: f64,
    /// Whether phase angles were measured (else estimated from the sigmoid).
    pub measured_phase: bool,
    /// Whether the fit is beyond `max_residual` and kept on request.
    pub poor: bool,
}

/// The sigmoid's log10|E*| at log10 reduced frequency `x`.
pub fn sigmoid(p: &[f64], x: f64) -> f64 {
    p[0] + p[1] / (1.0 + (p[2] + p[3] * x).exp())
}

/// Fit `data`; an error saying what is wrong with the data or the fit.
pub fn fit(data: &[DataPoint], opts: &FitOptions) -> Result<FitResult, String> {
    if !(1..=MAX_KELVIN).contains(&opts.units) {
        return Err(format!(
            "--units {}: the GK law has 1 to {MAX_KELVIN} Kelvin units",
            opts.units
        ));
    }
    let temps = data::temperatures(data);
    if temps.len() < 2 {
        return Err(format!(
            "{} temperature(s) in the data: shift factors need at least two (a master curve spans temperatures)",
            temps.len()
        ));
    }
    let t_ref = match opts.reference_temperature {
        Some(t) => t.kelvin,
        None => temps[temps.len() / 2],
    };
    let (p1, free) = sigmoid_and_free_shifts(data, &temps, t_ref);
    let q2 = law_through(opts.shift, &free, &temps, t_ref);
    let (chain, shift) = chain_and_shift(data, opts, &temps, t_ref, &q2)?;
    let residuals = by_temperature(data, &temps, t_ref, &chain, &shift, &free)?;
    let two_pi = 2.0 * std::f64::consts::PI;
    let all: Vec<f64> = data
        .iter()
        .map(|d| {
            let a_t = shift.shift(d.temperature_k, t_ref).unwrap_or(f64::NAN);
            (chain.dynamic_modulus(two_pi * d.frequency_hz * a_t).0 - d.modulus_pa) / d.modulus_pa
        })
        .collect();
    let reduced =
        |d: &DataPoint| d.frequency_hz * shift.shift(d.temperature_k, t_ref).unwrap_or(f64::NAN);
    let reduced_range_hz = [
        data.iter().map(reduced).fold(f64::INFINITY, f64::min),
        data.iter().map(reduced).fold(0.0, f64::max),
    ];
    let modulus_rms = (all.iter().map(|r| r * r).sum::<f64>() / all.len() as f64).sqrt();
    // A NaN residual is a poor fit too.
    let poor = modulus_rms.is_nan() || modulus_rms > opts.max_residual;
    if poor && !opts.accept_poor_fit {
        return Err(format!(
            "the fit's RMS error of |E*| is {:.1} % (worst temperature {:.1} %), above the {:.1} % allowed: \
             check the data (units, a temperature block), try more Kelvin units (--units, up to {MAX_KELVIN}), \
             or keep it with --accept-poor-fit",
            100.0 * modulus_rms,
            100.0 * residuals.iter().map(|r| r.modulus_rms).fold(0.0, f64::max),
            100.0 * opts.max_residual
        ));
    }
    Ok(FitResult {
        reference_temperature: Temperature { kelvin: t_ref },
        sigmoid: [p1[0], p1[1], p1[2], p1[3]],
        shift,
        chain,
        residuals,
        reduced_range_hz,
        modulus_rms,
        measured_phase: data.iter().all(|d| d.phase_rad.is_some()),
        poor,
    })
}

/// Step 1: the sigmoid's parameters (then one per temperature) and the
/// free log shifts, zero at the tested temperature nearest `t_ref` (one
/// shift must be pinned, or the sigmoid slides along with them).
fn sigmoid_and_free_shifts(data: &[DataPoint], temps: &[f64], t_ref: f64) -> (Vec<f64>, Vec<f64>) {
    let ti = |t: f64| temps.iter().position(|&x| x == t).unwrap_or(0);
    let near = near_of(temps, t_ref);
    let wlf_guess = |t: f64| -19.0 * (t - t_ref) / (92.0 + (t - t_ref).max(-80.0));
    let guess_shift = |t: f64| wlf_guess(t) - wlf_guess(temps[near]);
    let logs: Vec<f64> = data.iter().map(|d| d.modulus_pa.log10()).collect();
    let (lo, hi) = logs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let mean_x = data
        .iter()
        .map(|d| d.frequency_hz.log10() + guess_shift(d.temperature_k))
        .sum::<f64>()
        / data.len() as f64;
    let mut p0 = vec![lo - 0.5, (hi - lo) + 1.0, 0.6 * mean_x, -0.6];
    p0.extend(temps.iter().map(|&t| guess_shift(t)));
    let shift_in = |p: &[f64], i: usize| if i == near { 0.0 } else { p[4 + i] };
    let residual = |p: &[f64]| -> Vec<f64> {
        data.iter()
            .zip(&logs)
            .map(|(d, &y)| {
                sigmoid(p, d.frequency_hz.log10() + shift_in(p, ti(d.temperature_k))) - y
            })
            .collect()
    };
    let (p1, _) = levenberg_marquardt(&residual, &p0, 400);
    let free = (0..temps.len()).map(|i| shift_in(&p1, i)).collect();
    (p1, free)
}

/// Step 2: the law's parameters through the free shifts (relative to the
/// tested temperature nearest `t_ref`).
fn law_through(kind: ShiftKind, free: &[f64], temps: &[f64], t_ref: f64) -> Vec<f64> {
    let t_near = temps[near_of(temps, t_ref)];
    let q0 = match kind {
        ShiftKind::Wlf => vec![19.0, (92.0f64 - c2_floor(t_ref, temps)).max(1.0).ln()],
        ShiftKind::Arrhenius => vec![1e4],
    };
    let residual = |q: &[f64]| -> Vec<f64> {
        let law = law_of(kind, q, t_ref, temps);
        let at = |t: f64| law.log10_shift(t, t_ref).unwrap_or(1e3);
        temps
            .iter()
            .zip(free)
            .map(|(&t, &s)| at(t) - at(t_near) - s)
            .collect()
    };
    levenberg_marquardt(&residual, &q0, 300).0
}

/// Step 3: the chain and the shift law refined with it, from the law's
/// parameters `q2`.
fn chain_and_shift(
    data: &[DataPoint],
    opts: &FitOptions,
    temps: &[f64],
    t_ref: f64,
    q2: &[f64],
) -> Result<(GkChain, ShiftLaw), String> {
    let law2 = law_of(opts.shift, q2, t_ref, temps);
    let x_all: Vec<f64> = data
        .iter()
        .map(|d| d.frequency_hz.log10() + law2.log10_shift(d.temperature_k, t_ref).unwrap_or(0.0))
        .collect();
    let (xmin, xmax) = x_all
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    // Required by the reader (data::parse_csv).
    let phases: Vec<f64> = data
        .iter()
        .map(|d| d.phase_rad.unwrap_or(f64::NAN))
        .collect();
    let n = opts.units;
    let problem = ChainProblem {
        data,
        phases: &phases,
        n,
        t_ref,
        shift: opts.shift,
        temps,
    };
    // Several starts (the λ_k spread over the reduced range, moved by up to
    // half a spacing either way, and the range narrowed): the best wins.
    let spacing = (xmax - xmin) / n as f64;
    let mut best: Option<(Vec<f64>, f64)> = None;
    for (offset, narrow) in [(0.0, 1.0), (-0.5, 1.0), (0.5, 1.0), (0.0, 0.6), (0.0, 1.4)] {
        let mut theta0: Vec<f64> = (0..n)
            .map(|k| {
                // λ_k = 1/(2π f_k), f_k spread inside the reduced range.
                let mid = 0.5 * (xmin + xmax);
                let x = mid + narrow * (xmin - mid + spacing * (k as f64 + 0.5)) + offset * spacing;
                (1.0 / (2.0 * std::f64::consts::PI * 10f64.powf(x))).ln()
            })
            .collect();
        theta0.extend_from_slice(q2);
        let (theta, cost) =
            levenberg_marquardt(&|th: &[f64]| problem.residuals(th).0, &theta0, 300);
        if best.as_ref().is_none_or(|b| cost < b.1) {
            best = Some((theta, cost));
        }
    }
    let (theta, _) = best.expect("at least one start");
    let (_, x) = problem.residuals(&theta);
    let chain = problem.chain(&theta, &x)?;
    Ok((chain, law_of(opts.shift, &theta[n..], t_ref, temps)))
}

/// The fitted material's residuals at each temperature.
fn by_temperature(
    data: &[DataPoint],
    temps: &[f64],
    t_ref: f64,
    chain: &GkChain,
    shift: &ShiftLaw,
    free: &[f64],
) -> Result<Vec<TemperatureResidual>, String> {
    let two_pi = 2.0 * std::f64::consts::PI;
    let measured_phase = data.iter().all(|d| d.phase_rad.is_some());
    let mut residuals = Vec::new();
    for (i, &t) in temps.iter().enumerate() {
        let a_t = shift
            .shift(t, t_ref)
            .map_err(|e| format!("the fitted shift law: {e}"))?;
        let (mut sq, mut mx, mut ph, mut count) = (0.0, 0.0f64, 0.0, 0usize);
        for d in data.iter().filter(|d| d.temperature_k == t) {
            let (e, p) = chain.dynamic_modulus(two_pi * d.frequency_hz * a_t);
            let r = (e - d.modulus_pa) / d.modulus_pa;
            sq += r * r;
            mx = mx.max(r.abs());
            if let Some(pd) = d.phase_rad {
                ph += (p - pd).to_degrees().powi(2);
            }
            count += 1;
        }
        residuals.push(TemperatureResidual {
            temperature_k: t,
            points: count,
            modulus_rms: (sq / count as f64).sqrt(),
            modulus_max: mx,
            phase_rms_deg: if measured_phase {
                (ph / count as f64).sqrt()
            } else {
                f64::NAN
            },
            log_shift_free: free[i],
            log_shift_law: a_t.log10(),
        });
    }
    Ok(residuals)
}

/// The index of the tested temperature nearest `t_ref`.
fn near_of(temps: &[f64], t_ref: f64) -> usize {
    (0..temps.len())
        .min_by(|&a, &b| {
            (temps[a] - t_ref)
                .abs()
                .total_cmp(&(temps[b] - t_ref).abs())
        })
        .unwrap_or(0)
}

/// WLF's C2 must exceed `T_ref − T` at every data temperature.
fn c2_floor(t_ref: f64, temps: &[f64]) -> f64 {
    temps.iter().map(|&t| t_ref - t).fold(0.0, f64::max)
}

/// The law from its fitted parameters: WLF `(C1, ln(C2 − floor))`,
/// Arrhenius `(E_a/(R ln 10), K)`.
fn law_of(kind: ShiftKind, q: &[f64], t_ref: f64, temps: &[f64]) -> ShiftLaw {
    match kind {
        ShiftKind::Wlf => ShiftLaw::Wlf {
            c1: q[0],
            c2: c2_floor(t_ref, temps) + q[1].exp(),
        },
        ShiftKind::Arrhenius => ShiftLaw::Arrhenius {
            activation_energy: q[0] * super::shift::GAS_CONSTANT * std::f64::consts::LN_10,
        },
    }
}

/// Step 3's variable projection: θ = (ln λ_1..N, the shift law's
/// constants); the compliances by NNLS inside.
struct ChainProblem<'a> {
    data: &'a [DataPoint],
    phases: &'a [f64],
    n: usize,
    t_ref: f64,
    shift: ShiftKind,
    temps: &'a [f64],
}

impl ChainProblem<'_> {
    /// The weighted residuals and the NNLS solution (J_0, 1/η, J_1..N).
    fn residuals(&self, theta: &[f64]) -> (Vec<f64>, DVector<f64>) {
        let n = self.n;
        let law = law_of(self.shift, &theta[n..], self.t_ref, self.temps);
        let lambdas: Vec<f64> = theta[..n].iter().map(|v| v.exp()).collect();
        let rows = 2 * self.data.len();
        let mut a = DMatrix::zeros(rows, n + 2);
        let mut b = DVector::zeros(rows);
        for (i, (d, &phi)) in self.data.iter().zip(self.phases).enumerate() {
            let a_t = law.shift(d.temperature_k, self.t_ref).unwrap_or(f64::NAN);
            let w = 2.0 * std::f64::consts::PI * d.frequency_hz * a_t;
            // Weights 1/|J*| = |E*|: relative errors of both parts.
            let weight = d.modulus_pa;
            let (re, im) = (phi.cos() / d.modulus_pa, phi.sin() / d.modulus_pa);
            a[(2 * i, 0)] = weight;
            a[(2 * i + 1, 1)] = weight / w;
            for (k, &l) in lambdas.iter().enumerate() {
                let wl = w * l;
                let den = 1.0 + wl * wl;
                a[(2 * i, 2 + k)] = weight / den;
                a[(2 * i + 1, 2 + k)] = weight * wl / den;
            }
            b[2 * i] = weight * re;
            b[2 * i + 1] = weight * im;
        }
        if !a.iter().all(|v| v.is_finite()) {
            return (vec![1e3; rows], DVector::zeros(n + 2));
        }
        // Columns scaled to unit norm: the compliances span many decades.
        let scales: Vec<f64> = (0..n + 2)
            .map(|c| a.column(c).norm().max(f64::MIN_POSITIVE))
            .collect();
        let scaled = DMatrix::from_fn(rows, n + 2, |r, c| a[(r, c)] / scales[c]);
        let y = nnls(&scaled, &b);
        let x = DVector::from_fn(n + 2, |c, _| y[c] / scales[c]);
        let r = &a * &x - &b;
        (r.iter().copied().collect(), x)
    }

    fn chain(&self, theta: &[f64], x: &DVector<f64>) -> Result<GkChain, String> {
        if x[0].is_nan() || x[0] <= 0.0 {
            return Err("the fit found no glassy compliance (J_0 = 0): the data do not reach a glassy modulus; check the units".into());
        }
        let mut kelvin = Vec::new();
        for k in 0..self.n {
            if x[2 + k] > 0.0 {
                let modulus = 1.0 / x[2 + k];
                kelvin.push(KelvinUnit {
                    modulus,
                    viscosity: modulus * theta[k].exp(),
                });
            }
        }
        Ok(GkChain {
            maxwell_modulus: 1.0 / x[0],
            maxwell_viscosity: (x[1] > 0.0).then(|| 1.0 / x[1]),
            kelvin,
        })
    }
}
