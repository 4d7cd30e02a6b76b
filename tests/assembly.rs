//! The assembly against its material (issue 38): an un-notched mastic
//! specimen without damage (law `gk`), Table 8 as a material with a WLF
//! law, pulled at a constant strain rate at 5 °C and at 25 °C, against the
//! macroscopic GK chain's closed-form response to the same rate at the same
//! temperature (integrated here, independently of gkdem's material code).
//!
//! Between the two temperatures the material's stress at the same strain
//! differs 39-fold (a_T = 207 against 0.0137); the assembly must follow
//! it. What is measured (small specimen, 10 × 6.25 × 16 mm, 325 particles):
//! σ_assembly/σ_macro = 0.991 at 5 °C and 1.093 at 25 °C; on the reduced
//! mastic (50 × 6.25 × 80 mm, USER_GUIDE §14) 0.984 at 15 °C and 0.999 at
//! 25 °C. The bounds below hold both sizes with room, and fail by far if
//! the contacts were not shifted (measured: the assembly's 15 °C stress
//! against the material's 25 °C one gives a mean ratio of 23).
//!
//! Why the small specimen's ratio moves with temperature is not fully
//! explained: its walls are elastic springs at E_m (SPEC §7), stiff
//! against a warm mastic, but walls 100× stiffer give 1.093 and 1.137, so
//! the walls are not all of it.

#[path = "common/cli.rs"]
mod common;

use std::path::Path;

use common::{gkdem, stderr};

/// Table 8's chain at the reference temperature: Maxwell (E, C), Kelvin (E, C).
const MAXWELL: (f64, f64) = (3.12e9, 3.14e8);
const KELVIN: [(f64, f64); 3] = [(1.90e8, 6.71e9), (8.00e8, 4.27e9), (2.15e10, 8.36e8)];

/// The chain's stress at times `ts` under a constant strain rate from
/// rest, every viscosity times `a_t`: RK4 on dσ/dt = E_m(ε̇ − σ/C_m − Σ ε̇_k),
/// C_k ε̇_k = σ − E_k ε_k, in steps of 1/50 of the shortest time.
fn chain_stress(a_t: f64, rate: f64, ts: &[f64]) -> Vec<f64> {
    let (em, cm) = (MAXWELL.0, MAXWELL.1 * a_t);
    let k: Vec<(f64, f64)> = KELVIN.iter().map(|&(e, c)| (e, c * a_t)).collect();
    let deriv = |s: f64, eps: &[f64; 3]| {
        let mut d = [0.0; 3];
        for i in 0..3 {
            d[i] = (s - k[i].0 * eps[i]) / k[i].1;
        }
        (em * (rate - s / cm - d.iter().sum::<f64>()), d)
    };
    let shortest = k
        .iter()
        .chain([(em, cm)].iter())
        .map(|&(e, c)| c / e)
        .fold(f64::INFINITY, f64::min);
    let (mut s, mut eps, mut t) = (0.0, [0.0; 3], 0.0);
    let mut out = Vec::with_capacity(ts.len());
    for &target in ts {
        while t < target {
            let h = (shortest / 50.0).min(target - t);
            let add = |e: &[f64; 3], d: &[f64; 3], f: f64| {
                [e[0] + f * d[0], e[1] + f * d[1], e[2] + f * d[2]]
            };
            let (k1, d1) = deriv(s, &eps);
            let (k2, d2) = deriv(s + h / 2.0 * k1, &add(&eps, &d1, h / 2.0));
            let (k3, d3) = deriv(s + h / 2.0 * k2, &add(&eps, &d2, h / 2.0));
            let (k4, d4) = deriv(s + h * k3, &add(&eps, &d3, h));
            s += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            for i in 0..3 {
                eps[i] += h / 6.0 * (d1[i] + 2.0 * d2[i] + 2.0 * d3[i] + d4[i]);
            }
            t += h;
        }
        out.push(s);
    }
    out
}

/// The mean σ_assembly/σ_macro over the second half of a run at `celsius`,
/// and the shift factor it ran with.
fn assembly_ratio(out: &Path, celsius: f64) -> (f64, f64) {
    let scene =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/verify/assembly_table8_wlf.toml");
    let height = 0.016;
    let velocity = 1.6e-4; // ε̇ = 0.01 /s, the paper's rate on the reduced mastic
    let o = gkdem()
        .args(["run", "--quiet", "--backend", "cpu", "--out"])
        .arg(out)
        .arg(&scene)
        .args([
            "--set",
            "specimen.width=\"10 mm\"",
            "--set",
            "specimen.height=\"16 mm\"",
        ])
        .args(["--set", &format!("loading.velocity=\"{velocity} m/s\"")])
        .args(["--set", &format!("loading.temperature=\"{celsius} °C\"")])
        .output()
        .expect("spawn");
    assert!(o.status.success(), "{celsius} °C: {}", stderr(&o));
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let a_t = s["materials"]["mastic_mastic"]["shift_factor"]
        .as_f64()
        .unwrap();
    // The shift law's own formula: log a_T = −19 (T − 15)/(92 + T − 15).
    let dt = celsius - 15.0;
    assert!((a_t / 10f64.powf(-19.0 * dt / (92.0 + dt)) - 1.0).abs() < 1e-12);
    let mut r = csv::Reader::from_path(out.join("stress_strain.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let col = |n: &str| {
        h.iter()
            .position(|c| c == n)
            .unwrap_or_else(|| panic!("{n}"))
    };
    let (ct, ce, cs) = (col("time_s"), col("strain"), col("stress_gross_pa"));
    let rows: Vec<(f64, f64, f64)> = r
        .records()
        .map(|x| {
            let x = x.unwrap();
            let v = |i: usize| x[i].parse::<f64>().unwrap();
            (v(ct), v(ce), v(cs))
        })
        .filter(|&(_, e, _)| e > 0.0)
        .collect();
    let end = rows.last().expect("rows").1;
    let half: Vec<&(f64, f64, f64)> = rows.iter().filter(|r| r.1 >= 0.5 * end).collect();
    let ts: Vec<f64> = half.iter().map(|r| r.0).collect();
    let macro_stress = chain_stress(a_t, velocity / height, &ts);
    let ratio = half
        .iter()
        .zip(&macro_stress)
        .map(|(r, m)| r.2 / m)
        .sum::<f64>()
        / half.len() as f64;
    (ratio, a_t)
}

#[test]
fn the_assembly_follows_its_material_at_two_temperatures() {
    let dir = tempfile::tempdir().unwrap();
    let (cold, a_cold) = assembly_ratio(&dir.path().join("t5"), 5.0);
    let (warm, a_warm) = assembly_ratio(&dir.path().join("t25"), 25.0);
    eprintln!("σ_assembly/σ_macro: {cold:.4} at 5 °C (a_T {a_cold:.4e}), {warm:.4} at 25 °C (a_T {a_warm:.4e})");
    for (t, r) in [(5, cold), (25, warm)] {
        assert!((0.9..1.2).contains(&r), "{t} °C: σ_assembly/σ_macro = {r}");
    }
    // The material's stress changes 39-fold between the two; the ratio
    // moves by 10 % on this small specimen (see the head of the file).
    assert!((warm / cold - 1.0).abs() < 0.15, "{warm} against {cold}");
}
