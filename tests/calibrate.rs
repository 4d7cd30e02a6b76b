//! `gkdem calibrate` on the two-particle test (issue 39): synthetic truth
//! (a target curve made by gkdem at known parameters, every parameter
//! started 30–50 % off) recovered within 2 % noise-free and within twice
//! the reported spread with 3 % noise; GK-Brittle, whose post-peak is a
//! drop; a pair the target cannot tell apart reported as not pinned; a
//! calibration run on from where it stopped; bad files refused before any
//! run.
//!
//! The base scenes are the paper's two-particle tests at 10× their
//! velocity (2e-4 m/s): 1.5e6 steps, a few hundredths of a second a run.

#[path = "common/cli.rs"]
mod common;

use std::path::{Path, PathBuf};

use common::{gkdem, stderr};

fn paper(law: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenarios/paper/two_particle/{law}.toml"))
}

/// The base scene: the paper's `law` two-particle test at 2e-4 m/s.
fn base_scene(dir: &Path, law: &str) -> PathBuf {
    let text = std::fs::read_to_string(paper(law))
        .unwrap()
        .replace("velocity = \"2.0e-5 m/s\"", "velocity = \"2.0e-4 m/s\"");
    assert!(text.contains("2.0e-4 m/s"));
    let p = dir.join(format!("{law}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

/// Run `scene` with `sets` and write its curve as a measured CSV (strain,
/// stress in MPa), every `every`-th row, plus Gaussian noise of `noise`
/// of the peak (seeded).
fn target_curve(dir: &Path, scene: &Path, sets: &[&str], noise: f64) -> PathBuf {
    let out = dir.join("truth");
    let mut cmd = gkdem();
    cmd.args(["run", "--quiet", "--backend", "cpu", "--out"])
        .arg(&out)
        .arg(scene);
    for s in sets {
        cmd.args(["--set", s]);
    }
    let o = cmd.output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let mut r = csv::Reader::from_path(out.join("stress_strain.csv")).unwrap();
    let rows: Vec<(f64, f64)> = r
        .records()
        .map(|x| {
            let x = x.unwrap();
            (x[1].parse().unwrap(), x[2].parse().unwrap())
        })
        .collect();
    let every = (rows.len() / 120).max(1);
    let peak = rows.iter().map(|r| r.1).fold(0.0, f64::max);
    // A small LCG and Box–Muller: the noise is the test's, not gkdem's.
    let mut state: u64 = 0x2545_f491_4f6c_dd1d;
    let mut uniform = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    let mut text = String::from("strain,stress [MPa]\n");
    for &(e, s) in rows.iter().step_by(every) {
        let g = (-2.0 * uniform().ln()).sqrt() * (2.0 * std::f64::consts::PI * uniform()).cos();
        text.push_str(&format!("{e},{}\n", (s + noise * peak * g) / 1e6));
    }
    let p = dir.join(if noise > 0.0 {
        "noisy.csv"
    } else {
        "measured.csv"
    });
    std::fs::write(&p, text).unwrap();
    p
}

fn calibration_file(dir: &Path, name: &str, scene: &Path, body: &str) -> PathBuf {
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(
        &p,
        format!(
            "[calibration]\nname = \"{name}\"\nscene = \"{}\"\nseed = 1\n{body}",
            scene.display()
        ),
    )
    .unwrap();
    p
}

fn calibrate(file: &Path, out: &Path) -> serde_json::Value {
    let o = gkdem()
        .args(["calibrate", "--quiet", "--backend", "cpu", "--out"])
        .arg(out)
        .arg(file)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    serde_json::from_slice(&std::fs::read(out.join("calibration.json")).unwrap()).unwrap()
}

fn best(j: &serde_json::Value, k: usize) -> f64 {
    j["best"]["parameters"][k].as_f64().unwrap()
}

const BILINEAR_PARAMETERS: &str = r#"
[[calibration.parameter]]
key = "contacts.mastic_mastic.tensile_strength"
bounds = ["1 MPa", "4 MPa"]
start = "2.8 MPa"     # 40 % high

[[calibration.parameter]]
key = "contacts.mastic_mastic.fracture_energy_mode_i"
bounds = ["0.02 N/mm", "0.2 N/mm"]
start = "0.04 N/mm"   # 40 % low
log = true

[calibration.optimiser]
population = 6
generations = 20
"#;

#[test]
fn synthetic_truth_gk_bilinear_is_recovered_and_noise_stays_within_the_spread() {
    let dir = tempfile::tempdir().unwrap();
    let scene = base_scene(dir.path(), "gk_bilinear");
    let truth = [2.0e6, 67.0];
    let clean = target_curve(dir.path(), &scene, &[], 0.0);
    let noisy = target_curve(dir.path(), &scene, &[], 0.03);
    for (csv, name) in [(&clean, "clean"), (&noisy, "noisy")] {
        let body = format!(
            "{BILINEAR_PARAMETERS}\n[[calibration.target]]\ncurve = \"{}\"\nx = \"strain\"\ny = \"stress\"\n",
            csv.display()
        );
        let file = calibration_file(dir.path(), name, &scene, &body);
        let j = calibrate(&file, &dir.path().join(format!("out_{name}")));
        assert_eq!(j["runs"].as_u64(), Some(120));
        for k in 0..2 {
            let (b, t) = (best(&j, k), truth[k]);
            let std = j["spread"]["std"][k].as_f64().unwrap();
            let mean = j["spread"]["mean"][k].as_f64().unwrap();
            eprintln!("{name} {k}: best {b:.6e}, ensemble {mean:.6e} ± {std:.3e}, truth {t:e}");
            if name == "clean" {
                assert!(
                    (b / t - 1.0).abs() < 0.02,
                    "{name} parameter {k}: {b} against {t}"
                );
            } else {
                assert!(
                    (b - t).abs() < 2.0 * std,
                    "{name} parameter {k}: {b} ± {std} against {t}"
                );
                assert!(
                    (mean - t).abs() < 2.0 * std,
                    "{name} parameter {k}: mean {mean} ± {std} against {t}"
                );
            }
            assert_eq!(j["pinned"][k], true);
        }
    }
}

#[test]
fn synthetic_truth_gk_brittle_strength_and_adjustment_from_a_curve_that_drops() {
    let dir = tempfile::tempdir().unwrap();
    let scene = base_scene(dir.path(), "gk_brittle");
    let csv = target_curve(dir.path(), &scene, &[], 0.0);
    let body = format!(
        r#"
[[calibration.parameter]]
key = "contacts.mastic_mastic.tensile_strength"
bounds = ["1 MPa", "4 MPa"]
start = "1.2 MPa"     # 40 % low

[[calibration.parameter]]
key = "contacts.mastic_mastic.adjustment"
bounds = [0.3, 3.0]
start = 1.5           # 50 % high
log = true

[[calibration.target]]
curve = "{}"

[calibration.optimiser]
population = 6
generations = 20
"#,
        csv.display()
    );
    let file = calibration_file(dir.path(), "brittle", &scene, &body);
    let j = calibrate(&file, &dir.path().join("out"));
    for (k, t) in [(0, 2.0e6), (1, 1.0)] {
        let b = best(&j, k);
        assert!((b / t - 1.0).abs() < 0.02, "parameter {k}: {b} against {t}");
    }
}

#[test]
fn a_pair_the_target_cannot_tell_apart_is_reported_as_not_pinned() {
    // Against the peak alone, σ_t sets it and δ barely moves it (only
    // through the creep before u_max): δ must not come back as an answer.
    let dir = tempfile::tempdir().unwrap();
    let scene = base_scene(dir.path(), "gk_brittle");
    let body = r#"
[[calibration.parameter]]
key = "contacts.mastic_mastic.tensile_strength"
bounds = ["1 MPa", "4 MPa"]
start = "1.2 MPa"

[[calibration.parameter]]
key = "contacts.mastic_mastic.adjustment"
bounds = [0.3, 3.0]
start = 1.5
log = true

[[calibration.target]]
field = "peak_stress_pa"
value = "1.65 MPa"

[calibration.optimiser]
population = 6
generations = 12
"#;
    let file = calibration_file(dir.path(), "peak_only", &scene, body);
    let out = dir.path().join("out");
    let j = calibrate(&file, &out);
    assert!(
        j["best"]["objective"].as_f64().unwrap() < 1e-6,
        "{}",
        j["best"]
    );
    let spread: Vec<f64> = j["generations"].as_array().unwrap().last().unwrap()["spread_unit"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    eprintln!("final search spread (of the bounds): {spread:?}");
    assert_eq!(j["pinned"][1], false, "{spread:?}");
    assert!(spread[1] > 2.0 * spread[0], "{spread:?}");
    let md = std::fs::read_to_string(out.join("calibration.md")).unwrap();
    assert!(md.contains("**no**: the targets leave it free"), "{md}");
}

#[test]
fn a_calibration_goes_on_from_where_it_stopped_with_the_same_result() {
    let dir = tempfile::tempdir().unwrap();
    let scene = base_scene(dir.path(), "gk_bilinear");
    let csv = target_curve(dir.path(), &scene, &[], 0.0);
    let body = |gens: usize| {
        format!(
            "{}\n[[calibration.target]]\ncurve = \"{}\"\n",
            BILINEAR_PARAMETERS.replace("generations = 20", &format!("generations = {gens}")),
            csv.display()
        )
    };
    // Stopped after 2 generations, then asked for 4 …
    let out = dir.path().join("resumed");
    calibrate(&calibration_file(dir.path(), "c", &scene, &body(2)), &out);
    // The summaries of generation 1's runs: rewritten only by a run.
    let stamp = |p: &Path| -> Vec<std::time::SystemTime> {
        let mut v: Vec<_> = std::fs::read_dir(p.join("gen_001"))
            .unwrap()
            .filter_map(|e| std::fs::metadata(e.unwrap().path().join("summary.json")).ok())
            .map(|m| m.modified().unwrap())
            .collect();
        v.sort();
        assert_eq!(v.len(), 6);
        v
    };
    let before = std::fs::read_dir(out.join("gen_001")).unwrap().count();
    let t0 = stamp(&out);
    let resumed = calibrate(&calibration_file(dir.path(), "c", &scene, &body(4)), &out);
    assert_eq!(
        std::fs::read_dir(out.join("gen_001")).unwrap().count(),
        before
    );
    assert_eq!(stamp(&out), t0, "generation 1 was run again");
    // … equals 4 generations straight, evaluation for evaluation.
    let straight = calibrate(
        &calibration_file(dir.path(), "c", &scene, &body(4)),
        &dir.path().join("straight"),
    );
    assert_eq!(resumed["evaluations"], straight["evaluations"]);
    assert_eq!(resumed["runs"].as_u64(), Some(24));
    // An edited base scene is not answered with the old runs.
    let edited = std::fs::read_to_string(&scene)
        .unwrap()
        .replace("adjustment = 1.0", "adjustment = 1.1");
    std::fs::write(&scene, edited).unwrap();
    let o = gkdem()
        .args(["calibrate", "--quiet", "--backend", "cpu", "--out"])
        .arg(&out)
        .arg(calibration_file(dir.path(), "c", &scene, &body(4)))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("another base scene or backend"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn bad_calibration_files_exit_2_naming_the_key_before_any_run() {
    let dir = tempfile::tempdir().unwrap();
    let scene = base_scene(dir.path(), "gk_bilinear");
    let good_csv = dir.path().join("m.csv");
    std::fs::write(
        &good_csv,
        "strain,stress [MPa]\n0,0\n0.001,1\n0.002,1.5\n0.003,0.5\n",
    )
    .unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let no_units = write("no_units.csv", "strain,stress\n0,0\n0.001,1\n0.002,2\n");
    let wrong_cols = write("cols.csv", "time [s],force [N]\n0,0\n1,1\n2,2\n");
    let wrong_unit = write("unit.csv", "strain,stress [mm]\n0,0\n0.001,1\n0.002,2\n");
    let param = |key: &str, bounds: &str| {
        format!("[[calibration.parameter]]\nkey = \"{key}\"\nbounds = {bounds}\n")
    };
    let curve = |csv: &Path, extra: &str| {
        format!(
            "[[calibration.target]]\ncurve = \"{}\"\n{extra}",
            csv.display()
        )
    };
    let strength = "contacts.mastic_mastic.tensile_strength";
    for (name, body, key) in [
        (
            "reversed",
            param(strength, r#"["4 MPa", "1 MPa"]"#) + &curve(&good_csv, ""),
            "calibration.parameter[0].bounds",
        ),
        (
            "unknown_key",
            param(
                "contacts.mastic_mastic.tensile_strenght",
                r#"["1 MPa", "4 MPa"]"#,
            ) + &curve(&good_csv, ""),
            "calibration.parameter",
        ),
        (
            "no_units",
            param(strength, r#"["1 MPa", "4 MPa"]"#) + &curve(&no_units, ""),
            "calibration.target[0].curve",
        ),
        (
            "wrong_columns",
            param(strength, r#"["1 MPa", "4 MPa"]"#) + &curve(&wrong_cols, ""),
            "calibration.target[0].curve",
        ),
        (
            "wrong_unit",
            param(strength, r#"["1 MPa", "4 MPa"]"#) + &curve(&wrong_unit, ""),
            "calibration.target[0].curve",
        ),
        (
            "window_outside",
            param(strength, r#"["1 MPa", "4 MPa"]"#) + &curve(&good_csv, "window = [0.01, 0.02]\n"),
            "calibration.target[0].window",
        ),
        (
            "no_target",
            param(strength, r#"["1 MPa", "4 MPa"]"#),
            "calibration.target",
        ),
        (
            "start_outside",
            param(strength, r#"["1 MPa", "4 MPa"]"#)
                + "start = \"5 MPa\"\n"
                + &curve(&good_csv, ""),
            "calibration.parameter[0].start",
        ),
        (
            "log_of_zero",
            param(strength, r#"[0, "4 MPa"]"#) + "log = true\n" + &curve(&good_csv, ""),
            "calibration.parameter[0].log",
        ),
    ] {
        let file = calibration_file(dir.path(), name, &scene, &body);
        let out = dir.path().join(format!("out_{name}"));
        let o = gkdem()
            .args(["calibrate", "--backend", "cpu", "--out"])
            .arg(&out)
            .arg(&file)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{name}: {}", stderr(&o));
        assert!(
            stderr(&o).contains(key),
            "{name}: want {key} in: {}",
            stderr(&o)
        );
        assert!(!out.join("gen_000").exists(), "{name}: a run started");
    }
}
