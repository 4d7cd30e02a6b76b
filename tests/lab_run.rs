//! A lab scene end to end (issue 37): the tiny SCB between three rollers
//! runs from its scene, writes its record, balances its fixtures' forces,
//! and reports T 393's index.

use std::path::Path;
use std::process::Command;

fn scene() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/verify/scb_tiny_fixtures.toml")
}

/// One row of `load_displacement.csv` (an empty field, CMOD without a
/// gauge, reads NaN).
fn row(line: &str) -> Vec<f64> {
    line.split(',')
        .map(|v| {
            if v.is_empty() {
                f64::NAN
            } else {
                v.parse().expect("number")
            }
        })
        .collect()
}

#[test]
fn the_tiny_scb_runs_balances_and_gives_its_flexibility_index() {
    let out = tempfile::tempdir().expect("tempdir");
    let o = Command::new(env!("CARGO_BIN_EXE_gkdem"))
        .args(["run", "--quiet", "--backend", "cpu", "--out"])
        .arg(out.path())
        .arg(scene())
        .output()
        .expect("spawn");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    let csv = std::fs::read_to_string(out.path().join("load_displacement.csv")).expect("csv");
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("step,time_s,displacement_m,load_n,support_load_n,damage,kinetic_energy_j,fixture_work_j,cmod_m")
    );
    let rows: Vec<Vec<f64>> = lines.map(row).collect();
    assert!(rows.len() > 100, "{} rows", rows.len());
    // Momentum balance: quasi-statically the supports hold what the head
    // pushes. At the peak they agree to 2 % (measured 0.1 % before it).
    let peak = rows
        .iter()
        .max_by(|a, b| a[3].total_cmp(&b[3]))
        .expect("rows");
    assert!(
        (peak[3] - peak[4]).abs() < 0.02 * peak[3],
        "load {} N against support {} N at the peak",
        peak[3],
        peak[4]
    );
    // The fixtures' work is the area under the record, to the sampling's
    // trapezoids (the head does all of it; the supports are still).
    let area: f64 = rows
        .windows(2)
        .map(|w| 0.5 * (w[0][3] + w[1][3]) * (w[1][2] - w[0][2]))
        .sum();
    let work = rows.last().expect("rows")[7];
    assert!(
        (work - area).abs() < 0.02 * work,
        "work {work} J against area {area} J"
    );
    // The clip gauge across the notch mouth opens as the beam bends:
    // positive and growing to the peak, and less than the head's travel
    // (measured 0.36 mm against 0.92 mm at the peak).
    let at_peak = rows.iter().position(|r| r[3] == peak[3]).expect("peak row");
    let cmod: Vec<f64> = rows[..=at_peak].iter().map(|r| r[8]).collect();
    assert!(cmod.iter().all(|c| c.is_finite()), "CMOD on every row");
    let (first, last) = (cmod[cmod.len() / 10], cmod[cmod.len() - 1]);
    assert!(
        0.0 < first && first < last && last < peak[2],
        "CMOD {first} → {last} m, head {} m",
        peak[2]
    );
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.path().join("summary.json")).expect("summary"),
    )
    .expect("json");
    assert_eq!(summary["test"], "scb");
    let index = &summary["index"];
    assert_eq!(index["name"], "flexibility_index", "{index}");
    let fi = index["value"].as_f64().expect("FI defined");
    let gf = index["fracture_energy_j_per_m2"].as_f64().expect("G_f");
    let m = index["post_peak_slope_n_per_m"].as_f64().expect("m");
    assert!(fi.is_finite() && fi > 0.0);
    assert!(
        (fi - 0.01 * gf / (m.abs() / 1e6)).abs() < 1e-9 * fi,
        "FI is T 393's formula of its inputs"
    );
    assert!(out.path().join("load_displacement.png").is_file());
}

/// The record (load against displacement) and summary of the tiny SCB on
/// `backend` (with `extra` arguments), or `None` when the GPU is absent
/// and not required.
fn run_tiny(backend: &str, extra: &[&str]) -> Option<(Vec<Vec<f64>>, serde_json::Value)> {
    let out = tempfile::tempdir().expect("tempdir");
    let o = Command::new(env!("CARGO_BIN_EXE_gkdem"))
        .args(["run", "--quiet", "--backend", backend])
        .args(extra)
        .arg("--out")
        .arg(out.path())
        .arg(scene())
        .output()
        .expect("spawn");
    let stderr = String::from_utf8_lossy(&o.stderr);
    if backend == "gpu" && !o.status.success() && stderr.contains("no GPU adapter") {
        assert!(
            std::env::var("GKDEM_REQUIRE_GPU").as_deref() != Ok("1"),
            "GKDEM_REQUIRE_GPU=1 but: {stderr}"
        );
        eprintln!("skipped: {stderr}");
        return None;
    }
    assert_eq!(o.status.code(), Some(0), "{backend}: {stderr}");
    let csv = std::fs::read_to_string(out.path().join("load_displacement.csv")).expect("csv");
    let rows = csv.lines().skip(1).map(row).collect();
    let summary = std::fs::read_to_string(out.path().join("summary.json")).expect("summary");
    Some((rows, serde_json::from_str(&summary).expect("json")))
}

#[test]
fn the_tiny_scb_on_the_gpu_follows_the_cpu_record_and_index() {
    // f64 on the device: what differs is the order of the sums (the
    // reactions are summed on the device) and the fixture position's
    // rounding (an overlap is a small difference of large coordinates).
    let Some((gpu, gs)) = run_tiny("gpu", &["--precision", "f64"]) else {
        return;
    };
    let (cpu, cs) = run_tiny("cpu", &[]).expect("cpu run");
    assert_eq!(gs["backend"], "gpu");
    assert_eq!(gs["precision"], "f64");
    let peak = |s: &serde_json::Value| s["peak_load_n"].as_f64().expect("peak");
    let (pg, pc) = (peak(&gs), peak(&cs));
    // Measured on lavapipe: 0.05 % on the peak, 0.1 % on its displacement
    // and 0.12 % on FI; the bounds leave room for another device's order.
    assert!((pg - pc).abs() < 5e-3 * pc, "peak: gpu {pg} N, cpu {pc} N");
    let at = |s: &serde_json::Value| s["displacement_at_peak_m"].as_f64().expect("at peak");
    assert!(
        (at(&gs) - at(&cs)).abs() < 1e-2 * at(&cs),
        "displacement at the peak"
    );
    let fi = |s: &serde_json::Value| s["index"]["value"].as_f64().expect("FI");
    assert!(
        (fi(&gs) - fi(&cs)).abs() < 2e-2 * fi(&cs),
        "FI: gpu {} cpu {}",
        fi(&gs),
        fi(&cs)
    );
    // The rising record sample by sample (same steps on both) while under
    // 1 % of the contacts' damage: measured 8e-7 of the peak before the
    // first damage, 2.3e-4 by 1 %. Past that the crack's staircase of
    // breaks shifts by a few samples between the two (4 % of the peak at
    // one sample just before it), which the peak, FI and work bound.
    let mut compared = 0;
    for (g, c) in gpu.iter().zip(&cpu) {
        assert_eq!(g[0], c[0], "sample steps");
        if c[5] > 0.01 {
            break;
        }
        assert!(
            (g[3] - c[3]).abs() < 1e-3 * pc,
            "step {}: load gpu {} cpu {}",
            c[0],
            g[3],
            c[3]
        );
        // The clip gauge, read back from the device's particles.
        let cmod_ok = (g[8] - c[8]).abs() <= 1e-3 * c[8].abs() + 1e-9;
        assert!(cmod_ok, "step {}: CMOD gpu {} cpu {}", c[0], g[8], c[8]);
        compared += 1;
    }
    assert!(compared > 100, "{compared} samples under 1 % damage");
    let work = |s: &serde_json::Value| s["fixture_work_j"].as_f64().expect("work");
    assert!(
        (work(&gs) - work(&cs)).abs() < 2e-2 * work(&cs),
        "fixture work"
    );
}

#[test]
fn a_lab_run_stopped_and_resumed_is_the_run_straight_through_bit_for_bit() {
    use gkdem::run::lab_resume::{resume, LabResume};
    use gkdem::run::{run_lab_scene, Backend, RunOptions};
    let (sc, toml) = gkdem::scene::load_with_toml(&scene(), &[]).expect("scene");
    let (full, part) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let opts = |dir: &Path, stop_after: Option<u64>| RunOptions {
        backend: Backend::Cpu,
        out_dir: Some(dir.to_path_buf()),
        quiet: true,
        scene_toml: toml.clone(),
        stop_after,
        ..Default::default()
    };
    let straight = run_lab_scene(&sc, &opts(full.path(), None)).expect("straight run");
    // Stopped a third of the way (after the seating, before the peak), its
    // checkpoint written; then resumed from the folder alone.
    let stopped = run_lab_scene(&sc, &opts(part.path(), Some(20_000))).expect("first segment");
    assert!(
        stopped.summary.end_reason.starts_with("stopped"),
        "{}",
        stopped.summary.end_reason
    );
    assert!(part.path().join("checkpoint.bin").is_file());
    let again = RunOptions {
        backend: Backend::Cpu,
        quiet: true,
        ..Default::default()
    };
    let LabResume::Ran(resumed) = resume(part.path(), &again).expect("resume") else {
        panic!("the stopped run read as finished");
    };
    assert_eq!(resumed.summary.steps, straight.summary.steps);
    assert_eq!(resumed.summary.end_reason, straight.summary.end_reason);
    let csv = |d: &Path| std::fs::read_to_string(d.join("load_displacement.csv")).expect("csv");
    assert_eq!(csv(part.path()), csv(full.path()), "the records differ");
    assert_eq!(
        resumed.summary.fixture_work_j,
        straight.summary.fixture_work_j
    );
    assert_eq!(resumed.summary.index, straight.summary.index);
    // Finished now: a second resume changes nothing and says so.
    match resume(part.path(), &again).expect("second resume") {
        LabResume::Finished(why) => assert_eq!(why, straight.summary.end_reason),
        LabResume::Ran(_) => panic!("a finished run ran again"),
    }
}

/// A sweep of a lab scene: each variant is a lab run (the base value's
/// variant equals a straight `gkdem run` of the scene), `collect` gives
/// one row per variant with the test's peak and index and overlays the
/// records, and a second sweep skips what is finished.
#[test]
fn a_sweep_of_the_tiny_scb_runs_each_variant_and_collects_the_index() {
    let dir = tempfile::tempdir().expect("tempdir");
    let sweep = dir.path().join("sweep.toml");
    std::fs::write(
        &sweep,
        format!(
            "[sweep]\nname = \"scb_sweep\"\nscene = \"{}\"\n[sweep.grid]\n\
             \"contacts.mastic_mastic.tensile_strength\" = [\"6.12 MPa\", \"3 MPa\"]\n",
            scene().display()
        ),
    )
    .expect("write");
    let out = dir.path().join("out");
    let sweep_run = || {
        Command::new(env!("CARGO_BIN_EXE_gkdem"))
            .args(["sweep", "--backend", "cpu", "--out"])
            .arg(&out)
            .arg(&sweep)
            .output()
            .expect("spawn")
    };
    let o = sweep_run();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let csv = std::fs::read_to_string(out.join("results.csv")).expect("results.csv");
    let mut r = csv::Reader::from_reader(csv.as_bytes());
    let header: Vec<String> = r
        .headers()
        .expect("header")
        .iter()
        .map(str::to_string)
        .collect();
    let col = |name: &str| header.iter().position(|h| h == name).expect(name);
    let rows: Vec<Vec<String>> = r
        .records()
        .map(|rec| rec.expect("row").iter().map(str::to_string).collect())
        .collect();
    assert_eq!(rows.len(), 2, "{csv}");
    let num = |r: &Vec<String>, c: &str| -> f64 { r[col(c)].parse().expect(c) };
    for r in &rows {
        assert_eq!(r[col("test")], "scb");
        assert_eq!(r[col("index_name")], "flexibility_index");
    }
    assert!(num(&rows[0], "index_value") > 0.0 && num(&rows[0], "fracture_energy_j_per_m2") > 0.0);
    // At 3 MPa the tiny disc's load has not fallen to the cut-off by its
    // end displacement: the row says the index is undefined and why,
    // rather than a number from an incomplete record.
    assert!(
        rows[1][col("index_value")].starts_with("undefined: the load never fell to the cut-off"),
        "{csv}"
    );
    assert_ne!(num(&rows[1], "peak_load_n"), num(&rows[0], "peak_load_n"));
    assert!(out.join("overlay.png").is_file() && out.join("results.md").is_file());
    // The 6.12 MPa variant is the scene itself: the same peak as a run.
    let (_, straight) = run_tiny("cpu", &[]).expect("cpu run");
    assert_eq!(
        num(&rows[0], "peak_load_n"),
        straight["peak_load_n"].as_f64().expect("peak")
    );
    let again = sweep_run();
    assert_eq!(again.status.code(), Some(0));
    assert_eq!(
        String::from_utf8_lossy(&again.stderr)
            .matches("finished: skipped")
            .count(),
        2,
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
}
