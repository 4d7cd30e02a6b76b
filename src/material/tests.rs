//! The material's closed forms against independent evaluations.

use super::chain::{chain_of_relaxation, GkChain, RelaxationSeries};
use super::shift::ShiftLaw;
use crate::law::KelvinUnit;

/// The paper's Table 8 mastic as printed (SPEC §3): E_m = 3.12e6 kPa,
/// C_m = 3.14e5 kPa·s, E_1..3 = 1.90e5, 8.00e5, 2.15e7 kPa, C_1..3 =
/// 6.71e6, 4.27e6, 8.36e5 kPa·s.
fn table8() -> GkChain {
    let unit = |e: f64, c: f64| KelvinUnit {
        modulus: e * 1e3,
        viscosity: c * 1e3,
    };
    GkChain {
        maxwell_modulus: 3.12e9,
        maxwell_viscosity: Some(3.14e8),
        kelvin: vec![
            unit(1.90e5, 6.71e6),
            unit(8.00e5, 4.27e6),
            unit(2.15e7, 8.36e5),
        ],
    }
}

/// A complex number, written out here so the test does not use the
/// real-arithmetic form under test.
#[derive(Clone, Copy)]
struct C(f64, f64);
impl C {
    fn add(self, o: C) -> C {
        C(self.0 + o.0, self.1 + o.1)
    }
    fn inv(self) -> C {
        let d = self.0 * self.0 + self.1 * self.1;
        C(self.0 / d, -self.1 / d)
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
}

/// `E*(ω)` of the chain with complex arithmetic: the elements in series
/// add their compliances 1/E_m, 1/(iωC_m), 1/(E_k + iωC_k).
fn complex_modulus_by_complex_arithmetic(ch: &GkChain, w: f64) -> C {
    let mut j = C(1.0 / ch.maxwell_modulus, 0.0);
    if let Some(c) = ch.maxwell_viscosity {
        j = j.add(C(0.0, w * c).inv());
    }
    for k in &ch.kelvin {
        j = j.add(C(k.modulus, w * k.viscosity).inv());
    }
    j.inv()
}

#[test]
fn the_chains_dynamic_modulus_is_its_complex_arithmetic() {
    let ch = table8();
    for i in -40..=40 {
        let w = 10f64.powf(i as f64 / 5.0);
        let e = complex_modulus_by_complex_arithmetic(&ch, w);
        let (abs, phi) = ch.dynamic_modulus(w);
        assert!(rel(abs, e.0.hypot(e.1)) < 1e-12, "ω = {w}");
        assert!((phi - e.1.atan2(e.0)).abs() < 1e-12, "ω = {w}");
        // A fluid: φ → 90° at low frequency, → 0 at high frequency.
        assert!(phi > 0.0 && phi < std::f64::consts::FRAC_PI_2);
    }
    let (e_hi, _) = ch.dynamic_modulus(1e12);
    assert!(rel(e_hi, 3.12e9) < 1e-3, "glassy modulus {e_hi}");
}

#[test]
fn the_relaxation_interconversion_has_the_chains_complex_modulus() {
    for ch in [table8(), table8().shifted(37.0)] {
        let r = ch.relaxation_prony();
        assert_eq!(r.arms.len(), ch.kelvin.len() + 1);
        assert_eq!(r.long_time_modulus, 0.0);
        // E(0) = 1/J(0) = E_m.
        assert!(rel(r.at(0.0), ch.maxwell_modulus) < 1e-10);
        for i in -40..=40 {
            let w = 10f64.powf(i as f64 / 5.0);
            let (re, im) = r.complex_modulus(w);
            let e = complex_modulus_by_complex_arithmetic(&ch, w);
            assert!(
                rel(re, e.0) < 1e-9 && rel(im, e.1) < 1e-9,
                "ω = {w}: {re} {im} vs {} {}",
                e.0,
                e.1
            );
        }
        // And back: the chain of its relaxation series is the chain.
        let back = chain_of_relaxation(&r).expect("a fluid series");
        assert!(rel(back.maxwell_modulus, ch.maxwell_modulus) < 1e-10);
        assert!(
            rel(
                back.maxwell_viscosity.unwrap(),
                ch.maxwell_viscosity.unwrap()
            ) < 1e-9
        );
        let mut a: Vec<_> = ch
            .kelvin
            .iter()
            .map(|k| (k.retardation_time(), k.modulus))
            .collect();
        let mut b: Vec<_> = back
            .kelvin
            .iter()
            .map(|k| (k.retardation_time(), k.modulus))
            .collect();
        a.sort_by(|x, y| x.0.total_cmp(&y.0));
        b.sort_by(|x, y| x.0.total_cmp(&y.0));
        for (x, y) in a.iter().zip(&b) {
            assert!(
                rel(y.0, x.0) < 1e-8 && rel(y.1, x.1) < 1e-8,
                "{x:?} vs {y:?}"
            );
        }
    }
}

/// The Boltzmann superposition of a relaxation series and a creep
/// compliance that are one material: `∫₀ᵗ E(t − τ)·J'(τ) dτ + E(t)·J(0) = 1`
/// (the strain history of a unit creep test, fed through the relaxation
/// modulus, gives back the unit stress), by quadrature.
#[test]
fn a_relaxation_series_and_its_chains_creep_compliance_are_one_material() {
    let series = RelaxationSeries {
        long_time_modulus: 0.0,
        arms: vec![(2.0e9, 1e-3), (6.0e8, 0.05), (1.5e8, 2.0), (2.0e7, 80.0)],
    };
    let ch = chain_of_relaxation(&series).expect("fluid");
    assert_eq!(ch.kelvin.len(), 3);
    for &t in &[1e-3f64, 0.1, 3.0, 100.0] {
        // Trapezoids on log grids: in τ near 0 (J' varies there) and in
        // t − τ near t (E(t − τ) varies there), split at t/2.
        let dj = |tau: f64| {
            let h = tau * 1e-6;
            (ch.creep_compliance(tau + h) - ch.creep_compliance(tau - h)) / (2.0 * h)
        };
        let n = 100_000;
        let log_grid = |from: f64, to: f64| {
            (0..=n).map(move |i| (from.ln() + (to.ln() - from.ln()) * i as f64 / n as f64).exp())
        };
        let trapezoids = |points: Vec<f64>| {
            points
                .windows(2)
                .map(|w| {
                    let f = |tau: f64| series.at(t - tau) * dj(tau);
                    0.5 * (f(w[0]) + f(w[1])) * (w[1] - w[0])
                })
                .sum::<f64>()
        };
        let near_zero: Vec<f64> = log_grid(t * 1e-14, 0.5 * t).collect();
        let mut near_t: Vec<f64> = log_grid(t * 1e-14, 0.5 * t).map(|u| t - u).collect();
        near_t.reverse();
        let integral = trapezoids(near_zero) + trapezoids(near_t);
        let total = integral + series.at(t) * ch.creep_compliance(0.0);
        assert!((total - 1.0).abs() < 2e-3, "t = {t}: {total}");
    }
}

#[test]
fn a_solid_relaxation_series_is_refused_and_a_solid_chain_relaxes_to_its_long_time_modulus() {
    let solid = RelaxationSeries {
        long_time_modulus: 1e6,
        arms: vec![(1e9, 1.0)],
    };
    let e = chain_of_relaxation(&solid).unwrap_err();
    assert!(e.contains("solid"), "{e}");
    let mut ch = table8();
    ch.maxwell_viscosity = None;
    let r = ch.relaxation_prony();
    let j_inf = 1.0 / ch.maxwell_modulus + ch.kelvin.iter().map(|k| 1.0 / k.modulus).sum::<f64>();
    assert!(rel(r.long_time_modulus, 1.0 / j_inf) < 1e-12);
    assert_eq!(r.arms.len(), 3);
    assert!(rel(r.at(0.0), ch.maxwell_modulus) < 1e-10);
}

#[test]
fn the_creep_compliance_is_the_chains_closed_form() {
    let ch = table8();
    // J(0) = 1/E_m; the slope at long times is 1/C_m.
    assert!(rel(ch.creep_compliance(0.0), 1.0 / 3.12e9) < 1e-15);
    let t = 1e4;
    let slope = (ch.creep_compliance(t + 1.0) - ch.creep_compliance(t)) / 1.0;
    assert!(rel(slope, 1.0 / 3.14e8) < 1e-6);
    // One Kelvin unit alone at its retardation time: (1 − 1/e)/E_k.
    let one = GkChain {
        maxwell_modulus: f64::INFINITY,
        maxwell_viscosity: None,
        kelvin: vec![KelvinUnit {
            modulus: 2e8,
            viscosity: 4e8,
        }],
    };
    assert!(rel(one.creep_compliance(2.0), (1.0 - (-1f64).exp()) / 2e8) < 1e-14);
}

#[test]
fn the_shift_laws_are_their_formulas() {
    let (t, t_ref) = (298.15, 288.15);
    // Hand-computed: −19·10/(92 + 10).
    let wlf = ShiftLaw::Wlf { c1: 19.0, c2: 92.0 };
    assert!((wlf.log10_shift(t, t_ref).unwrap() - (-1.862_745_098_039_215_7)).abs() < 1e-14);
    assert_eq!(wlf.log10_shift(t_ref, t_ref).unwrap(), 0.0);
    // Below T_ref − C2 WLF has no value.
    assert!(wlf.log10_shift(t_ref - 95.0, t_ref).is_err());
    // Hand-computed: 2e5/(R ln 10)·(1/298.15 − 1/288.15).
    let arr = ShiftLaw::Arrhenius {
        activation_energy: 2.0e5,
    };
    assert!((arr.log10_shift(t, t_ref).unwrap() - (-1.215_980_706_787_87)).abs() < 1e-9);
    // Colder: longer times.
    assert!(arr.shift(268.15, t_ref).unwrap() > 1.0);
    let k = ShiftLaw::Kaelble {
        c1: 10.0,
        c2: 100.0,
        defining_temperature: t_ref,
    };
    assert!((k.log10_shift(t, t_ref).unwrap() - (-0.909_090_909_090_909_1)).abs() < 1e-14);
    assert!((k.log10_shift(268.15, t_ref).unwrap() - 1.666_666_666_666_666_7).abs() < 1e-14);
    let p = ShiftLaw::Polynomial {
        coefficients: vec![-0.1, 1e-3],
    };
    assert!((p.log10_shift(t, t_ref).unwrap() - (-1.0 + 0.1)).abs() < 1e-14);
}

#[test]
fn a_shifted_chain_is_the_reduced_frequency() {
    // |E*(ω) at T| = |E*(ω·a_T) at T_ref|: the shift moves the curve along
    // the frequency axis only.
    let ch = table8();
    let a_t = 0.0123;
    let warm = ch.shifted(a_t);
    for i in -20..=20 {
        let w = 10f64.powf(i as f64 / 4.0);
        let (e1, p1) = warm.dynamic_modulus(w);
        let (e2, p2) = ch.dynamic_modulus(w * a_t);
        assert!(rel(e1, e2) < 1e-12 && (p1 - p2).abs() < 1e-12);
    }
}

/// A mixture-like chain at 21 °C: glassy 30 GPa, Kelvin units at 1 ms,
/// 0.1 s and 10 s, a Maxwell dashpot of 2e9 Pa·s.
fn mixture_like() -> GkChain {
    let unit = |j: f64, l: f64| KelvinUnit {
        modulus: 1.0 / j,
        viscosity: l / j,
    };
    GkChain {
        maxwell_modulus: 30e9,
        maxwell_viscosity: Some(2e9),
        kelvin: vec![
            unit(1.0 / 8e9, 1e-3),
            unit(1.0 / 2e9, 0.1),
            unit(1.0 / 0.3e9, 10.0),
        ],
    }
}

/// |E*| and φ of `chain` under WLF (19, 92 K) about 21 °C at AASHTO
/// T 342's five temperatures and six frequencies, |E*| times
/// `1 + noise·u` with u a fixed sequence in [−1, 1].
fn synthetic_data(chain: &GkChain, noise: f64) -> Vec<super::fit::DataPoint> {
    let wlf = ShiftLaw::Wlf { c1: 19.0, c2: 92.0 };
    let t_ref = 294.15;
    let mut out = Vec::new();
    let mut u: u64 = 12345;
    for t_c in [-10.0, 4.4, 21.1, 37.8, 54.4] {
        let t = t_c + 273.15;
        let a_t = wlf.shift(t, t_ref).unwrap();
        for f in [25.0, 10.0, 5.0, 1.0, 0.5, 0.1] {
            let (e, phi) = chain.dynamic_modulus(2.0 * std::f64::consts::PI * f * a_t);
            u = u
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let r = ((u >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0;
            out.push(super::fit::DataPoint {
                temperature_k: t,
                frequency_hz: f,
                modulus_pa: e * (1.0 + noise * r),
                phase_rad: Some(phi),
            });
        }
    }
    out
}

#[test]
fn the_fit_recovers_a_known_chain_and_shift() {
    use super::fit::{fit, FitOptions};
    let truth = mixture_like();
    let t_ref = 294.15;
    let wlf = ShiftLaw::Wlf { c1: 19.0, c2: 92.0 };
    for (noise, tol_e, tol_shift) in [(0.0, 0.01, 0.05), (0.02, 0.02, 0.15)] {
        let data = synthetic_data(&truth, noise);
        let opts = FitOptions {
            reference_temperature: Some(crate::units::Temperature { kelvin: t_ref }),
            ..FitOptions::default()
        };
        let r = fit(&data, &opts).unwrap_or_else(|e| panic!("noise {noise}: {e}"));
        // |E*| of the fitted material against the true one at every data
        // point's frequency and temperature (not against the noisy data).
        let mut worst = 0.0f64;
        for d in &data {
            let w = 2.0 * std::f64::consts::PI * d.frequency_hz;
            let e_true = truth
                .dynamic_modulus(w * wlf.shift(d.temperature_k, t_ref).unwrap())
                .0;
            let a_fit = r.shift.shift(d.temperature_k, t_ref).unwrap();
            let e_fit = r.chain.dynamic_modulus(w * a_fit).0;
            worst = worst.max(rel(e_fit, e_true));
        }
        assert!(worst < tol_e, "noise {noise}: worst |E*| error {worst}");
        for res in &r.residuals {
            let truth_log = wlf.log10_shift(res.temperature_k, t_ref).unwrap();
            assert!(
                (res.log_shift_law - truth_log).abs() < tol_shift,
                "noise {noise}: log a_T at {} K: {} vs {truth_log}",
                res.temperature_k,
                res.log_shift_law
            );
        }
        assert!(r
            .chain
            .kelvin
            .iter()
            .all(|k| k.modulus > 0.0 && k.viscosity > 0.0));
    }
}

#[test]
fn bad_dynamic_modulus_data_is_refused_with_what_is_wrong() {
    use super::fit::{data_from_text, fit, FitOptions};
    let good = "temperature [°C],frequency [Hz],dynamic_modulus [MPa],phase_angle [deg]\n";
    for (text, says) in [
        (
            "temp,frequency [Hz],dynamic_modulus [MPa],phase_angle [deg]\n4,1,100,20\n",
            "unit",
        ),
        (
            "frequency [Hz],dynamic_modulus [MPa]\n1,100\n",
            "missing column(s) temperature",
        ),
        (
            "temperature [°C],frequency [Hz],dynamic_modulus [bar],phase_angle [deg]\n4,1,100,20\n",
            "unit `bar`",
        ),
        (&format!("{good}4,1,-100,20\n"), "must be positive"),
        (&format!("{good}4,1,100,120\n"), "outside 0–90°"),
        (
            &format!("{good}4,1,100,20\n4,10,200,18\n4,5,150,19\n"),
            "not monotonic",
        ),
        (
            &format!("{good}4,1,100,20\n21,1,50,30\n4,10,200,18\n"),
            "two separate blocks",
        ),
        (&format!("{good}4,1,abc,20\n"), "not a number"),
    ] {
        let e = data_from_text(text).unwrap_err();
        assert!(e.contains(says), "{text:?}: {e}");
    }
    // A spreadsheet's byte-order mark and semicolons are read.
    let bom = format!(
        "\u{feff}{}4;1;100;20\n4;5;150;18\n4;10;200;15\n",
        good.replace(',', ";")
    );
    assert_eq!(data_from_text(&bom).unwrap().len(), 3);
    // Two columns of one quantity, one frequency a temperature, no phase.
    for (text, says) in [
        (
            format!(
                "{},dynamic_modulus [MPa]\n4,1,100,20,300\n",
                good.trim_end()
            ),
            "two dynamic_modulus columns",
        ),
        (format!("{good}4,1,100,20\n21,1,50,30\n"), "at least 3"),
        (
            "temperature [°C],frequency [Hz],dynamic_modulus [MPa]\n4,1,100\n".to_string(),
            "missing column(s) phase_angle",
        ),
    ] {
        let e = data_from_text(&text).unwrap_err();
        assert!(e.contains(says), "{text:?}: {e}");
    }
    // A single temperature: no shift factors.
    let one = data_from_text(&format!("{good}4,1,100,20\n4,10,200,18\n4,25,240,15\n")).unwrap();
    assert!(fit(&one, &FitOptions::default())
        .unwrap_err()
        .contains("at least two"));
    // Data no chain fits (|E*| falling with frequency): refused, with the
    // residual, unless accepted.
    let mut falling = String::from(good);
    for t in [4, 21, 37] {
        for (i, f) in [25.0, 10.0, 1.0, 0.1].iter().enumerate() {
            falling.push_str(&format!(
                "{t},{f},{},{}\n",
                100.0 * (1 + i) as f64 / (1 + t) as f64,
                30
            ));
        }
    }
    let d = data_from_text(&falling).unwrap();
    let e = fit(&d, &FitOptions::default()).unwrap_err();
    assert!(
        e.contains("RMS error of |E*|") || e.contains("no glassy compliance"),
        "{e}"
    );
    let kept = fit(
        &d,
        &FitOptions {
            accept_poor_fit: true,
            ..FitOptions::default()
        },
    );
    assert!(kept.map(|r| r.poor).unwrap_or(true));
}
