//! The command line end to end: default run, study outputs, warnings.

use std::path::Path;
use std::process::Command;

#[path = "common/cli.rs"]
mod common;

fn gkdem() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gkdem"))
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// `gkdem run` without a scene runs the embedded small notched specimen
/// (shortened here) and writes every output a specimen run has.
#[test]
fn run_without_a_scene_uses_the_embedded_default_and_writes_all_outputs() {
    let out = tempfile::tempdir().expect("tempdir");
    let o = gkdem()
        .args([
            "run",
            "--quiet",
            "--backend",
            "cpu",
            "--set",
            "time.end_strain=0.002",
            "--out",
        ])
        .arg(out.path())
        .output()
        .expect("spawn");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.path().join("summary.json")).expect("summary"),
    )
    .expect("json");
    for key in [
        "scene",
        "backend",
        "adapter",
        "precision",
        "dt_s",
        "steps",
        "wall_s",
        "peak_stress_pa",
        "strain_at_peak",
        "final_strain",
        "final_damage",
        "table10_whole",
    ] {
        assert!(summary.get(key).is_some(), "summary.json lacks {key}");
    }
    assert_eq!(summary["scene"], "small_notched_gk_bilinear");
    assert_eq!(summary["backend"], "cpu");
    assert_eq!(summary["precision"], "f64");
    let csv = std::fs::read_to_string(out.path().join("stress_strain.csv")).expect("csv");
    assert!(
        csv.starts_with("step,time_s,strain,stress_gross_pa"),
        "{}",
        &csv[..80]
    );
    for f in ["stress_strain.png", "damage_map.png"] {
        let png = std::fs::read(out.path().join(f)).expect("png");
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{f}");
    }
    assert!(out.path().join("run.mcap").is_file());
    assert!(out.path().join("scene.resolved.toml").is_file());
    assert!(
        std::fs::read_dir(out.path().join("vtk"))
            .expect("vtk")
            .count()
            > 0
    );
}

#[test]
fn study_writes_overlay_csv_and_markdown_for_each_variant() {
    let out = tempfile::tempdir().expect("tempdir");
    let o = gkdem()
        .args(["study", "--quiet", "--out"])
        .arg(out.path())
        .arg(root().join("scenarios/paper/two_particle/fig09_fracture_energy.toml"))
        .output()
        .expect("spawn");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.path().join("results.csv")).expect("csv");
    assert_eq!(csv.lines().count(), 4, "{csv}");
    let md = std::fs::read_to_string(out.path().join("results.md")).expect("md");
    assert!(md.contains("GI = 0.100 N/mm"));
    assert!(out.path().join("overlay.png").is_file());
}

#[test]
fn every_shipped_scene_and_study_is_valid() {
    let dirs = [
        "scenarios/paper/two_particle",
        "scenarios/paper/mastic",
        "scenarios/paper/mixture",
    ];
    for e in dirs
        .iter()
        .flat_map(|d| std::fs::read_dir(root().join(d)).expect("dir"))
    {
        let p = e.expect("entry").path();
        let name = p.file_name().expect("name").to_string_lossy().to_string();
        if name.starts_with("fig") {
            // The figure studies are sweeps whose variants name their scenes.
            let sw = gkdem::study::sweep::load(&p, &[]).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert!(
                sw.variants.iter().all(|(v, _)| !v.panel.is_empty()),
                "{name}: panels"
            );
        } else if name.ends_with(".toml") {
            gkdem::scene::load(&p, &[]).unwrap_or_else(|e| panic!("{name}: {e}"));
        }
    }
}

#[test]
fn every_shipped_sweep_is_valid() {
    for e in std::fs::read_dir(root().join("scenarios/sweeps")).expect("sweeps") {
        let p = e.expect("entry").path();
        let sw =
            gkdem::study::sweep::load(&p, &[]).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        assert!(!sw.variants.is_empty());
    }
}

#[test]
fn paper_scheme_with_dt_beyond_a_retardation_time_warns() {
    let scene = root().join("scenarios/paper/two_particle/gk_bilinear.toml");
    let o = gkdem()
        .args(["check", "--set", "time.dt=0.05"])
        .arg(&scene)
        .output()
        .expect("spawn");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success());
    assert!(
        stderr.contains("warning: contacts.mastic_mastic.kelvin[0]"),
        "{stderr}"
    );
    let o = gkdem()
        .args([
            "check",
            "--set",
            "time.dt=0.05",
            "--set",
            "contacts.mastic_mastic.scheme=exact",
        ])
        .arg(&scene)
        .output()
        .expect("spawn");
    assert!(!String::from_utf8_lossy(&o.stderr).contains("warning"));
    // At the paper's Δt there is nothing to warn about.
    let o = gkdem().arg("check").arg(&scene).output().expect("spawn");
    assert!(!String::from_utf8_lossy(&o.stderr).contains("warning"));
}

/// A small notched mastic scene for end-to-end specimen runs.
fn small_specimen_args() -> Vec<String> {
    common::small_specimen(&[])
}

/// `gkdem [global…] run --quiet --backend cpu --out DIR` of the embedded
/// default shrunk to the small specimen; asserts it succeeded.
fn run_small_default(global: &[&str], dir: &Path) {
    let o = gkdem()
        .args(global)
        .args(["run", "--quiet", "--backend", "cpu", "--out"])
        .arg(dir)
        .args(small_specimen_args())
        .output()
        .expect("spawn");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn specimen_run_writes_every_output_and_the_summary_keys() {
    let out = tempfile::tempdir().expect("tempdir");
    let o = gkdem()
        .args(["run", "--quiet", "--backend", "cpu", "--out"])
        .arg(out.path())
        .arg(root().join("scenarios/paper/mastic/reduced_gk_brittle.toml"))
        .args(small_specimen_args())
        .args(["--set", "time.end_strain=0.0005"])
        .output()
        .expect("spawn");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "stress_strain.csv",
        "summary.json",
        "stress_strain.png",
        "damage_map.png",
        "run.mcap",
    ] {
        assert!(out.path().join(f).is_file(), "{f} missing");
    }
    let vtk: Vec<_> = std::fs::read_dir(out.path().join("vtk"))
        .expect("vtk folder")
        .flatten()
        .map(|e| e.file_name().to_string_lossy().to_string())
        .collect();
    assert!(vtk.iter().any(|f| f.starts_with("particles_")));
    assert!(vtk.iter().any(|f| f.starts_with("contacts_")));
    // ParaView's file series: every snapshot, on the simulated time axis.
    for kind in ["particles", "contacts"] {
        let series: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.path().join(format!("vtk/{kind}.vtu.series")))
                .expect("series"),
        )
        .expect("json");
        let files = series["files"].as_array().expect("files");
        let on_disk = vtk
            .iter()
            .filter(|f| f.starts_with(&format!("{kind}_")) && f.ends_with(".vtu"))
            .count();
        assert_eq!(files.len(), on_disk, "{kind}: every snapshot listed");
        let times: Vec<f64> = files
            .iter()
            .map(|f| f["time"].as_f64().expect("time"))
            .collect();
        assert!(
            times.windows(2).all(|w| w[0] < w[1]),
            "{kind}: times ascend: {times:?}"
        );
    }
    let guide = std::fs::read_to_string(out.path().join("outputs.md")).expect("outputs.md");
    assert!(guide.contains("Tension is positive") && guide.contains("stress_gross_pa"));
    let s: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.path().join("summary.json")).expect("summary"),
    )
    .expect("json");
    for key in [
        "peak_stress_pa",
        "peak_stress_net_pa",
        "contacts_by_type",
        "table10_whole",
        "table10_notch_zone",
        "dt_critical_s",
        "mass_scaling",
        "contact_updates_per_s",
    ] {
        assert!(s.get(key).is_some(), "summary.json lacks {key}");
    }
    // Net section = (12 − 2·2) mm of 12 mm: the net stress is 1.5× the gross.
    let ratio = s["peak_stress_net_pa"].as_f64().expect("net")
        / s["peak_stress_pa"].as_f64().expect("gross");
    assert!((ratio - 1.5).abs() < 1e-9, "net/gross {ratio}");
    // The MCAP file starts and ends with its magic.
    let mcap = std::fs::read(out.path().join("run.mcap")).expect("mcap");
    assert!(mcap.starts_with(b"\x89MCAP0\r\n") && mcap.ends_with(b"\x89MCAP0\r\n"));
    let csv = std::fs::read_to_string(out.path().join("stress_strain.csv")).expect("csv");
    let header = csv.lines().next().expect("header");
    for col in [
        "stress_net_pa",
        "damage_mastic_mastic",
        "damage_notch_zone",
        "broken",
    ] {
        assert!(header.contains(col), "CSV lacks {col}");
    }
}

#[test]
fn a_time_step_beyond_the_critical_one_is_refused_with_both_numbers() {
    let o = gkdem()
        .args(["run", "--quiet", "--backend", "cpu"])
        .arg(root().join("scenarios/paper/mastic/reduced_gk_brittle.toml"))
        .args(small_specimen_args())
        .args(["--set", "time.dt=\"2e-6 s\""])
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("time.dt") && err.contains("Δt_c") && err.contains("particle"),
        "{err}"
    );
}

#[test]
fn bench_prints_contact_updates_per_second_last() {
    let o = gkdem()
        .args(["bench", "--backend", "cpu", "--steps", "20"])
        .arg(root().join("scenarios/paper/mastic/reduced_gk_brittle.toml"))
        .args(small_specimen_args())
        .output()
        .expect("spawn");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    let last = out.lines().last().expect("output");
    let v: f64 = last
        .strip_prefix("contact_updates_per_s: ")
        .expect("last line")
        .parse()
        .expect("a number");
    assert!(v > 0.0);
}

/// `--rounds 3` prints each round's rate and ends with their median; bench.json
/// holds the rounds too.
#[test]
fn bench_rounds_report_their_median() {
    let out = tempfile::tempdir().expect("tempdir");
    let o = gkdem()
        .args([
            "bench",
            "--backend",
            "cpu",
            "--steps",
            "10",
            "--rounds",
            "3",
            "--out",
        ])
        .arg(out.path())
        .arg(root().join("scenarios/paper/mastic/reduced_gk_brittle.toml"))
        .args(small_specimen_args())
        .output()
        .expect("spawn");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.path().join("bench.json")).unwrap())
            .unwrap();
    let mut rounds: Vec<f64> = json["round_contact_updates_per_s"]
        .as_array()
        .expect("rounds")
        .iter()
        .map(|r| r.as_f64().unwrap())
        .collect();
    assert_eq!(rounds.len(), 3, "{json}");
    assert_eq!(json["steps"], 30, "{json}");
    rounds.sort_by(f64::total_cmp);
    assert_eq!(json["contact_updates_per_s"].as_f64(), Some(rounds[1]));
    assert!(text.contains("rounds: 3 of 10 steps: "), "{text}");
    let last = text.lines().last().expect("output");
    assert_eq!(last, format!("contact_updates_per_s: {:.4e}", rounds[1]));
    let o = gkdem()
        .args(["bench", "--backend", "cpu", "--rounds", "0"])
        .arg(root().join("scenarios/paper/mastic/reduced_gk_brittle.toml"))
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--rounds"));
}

/// Ctrl-C writes a checkpoint and the outputs, exits 130, and `gkdem resume`
/// finishes the run.
#[cfg(unix)]
#[test]
fn interrupt_checkpoints_and_resume_finishes() {
    let out = tempfile::tempdir().expect("tempdir");
    let mut child = gkdem()
        .args(["run", "--quiet", "--backend", "cpu", "--out"])
        .arg(out.path())
        .arg(root().join("scenarios/paper/mastic/reduced_gk_brittle.toml"))
        .args(small_specimen_args())
        // Long enough to still be running when interrupted.
        .args([
            "--set",
            "time.end_strain=0.05",
            "--set",
            "time.stop_below_peak_fraction=0.0",
        ])
        .spawn()
        .expect("spawn");
    // Wait until stepping has begun (the CSV is written within a minute,
    // the VTK folder at the first step).
    let t0 = std::time::Instant::now();
    while !out.path().join("vtk").is_dir() && t0.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    std::thread::sleep(std::time::Duration::from_millis(300));
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(status.success());
    let code = child.wait().expect("wait").code();
    assert_eq!(code, Some(130));
    for f in [
        "checkpoint.bin",
        "stress_strain.csv",
        "summary.json",
        "run.mcap",
    ] {
        assert!(out.path().join(f).is_file(), "{f} missing after Ctrl-C");
    }
    let s: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.path().join("summary.json")).expect("summary"),
    )
    .expect("json");
    assert!(s["end_reason"]
        .as_str()
        .expect("reason")
        .contains("interrupted"));
    let o = gkdem()
        .args(["resume", "--quiet"])
        .arg(out.path())
        .output()
        .expect("spawn");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.path().join("summary.json")).expect("summary"),
    )
    .expect("json");
    assert!(
        s["end_reason"]
            .as_str()
            .expect("reason")
            .contains("end_strain"),
        "{}",
        s["end_reason"]
    );
}

/// An unstable time step, allowed on purpose, is caught by the watchdog:
/// the error names the step and the particle or contact, and the outputs
/// written so far are kept.
#[test]
fn watchdog_stops_an_unstable_run_and_keeps_the_outputs() {
    let out = tempfile::tempdir().expect("tempdir");
    let o = gkdem()
        .args(["run", "--quiet", "--backend", "cpu", "--out"])
        .arg(out.path())
        .arg(root().join("scenarios/paper/mastic/reduced_gk_brittle.toml"))
        .args(small_specimen_args())
        .args([
            "--set",
            "time.dt=\"3e-6 s\"",
            "--set",
            "time.allow_unstable_dt=true",
            "--set",
            "dynamics.watchdog_every=50",
            "--set",
            "dynamics.damping=0.0",
            "--set",
            "time.end_strain=0.5",
            "--set",
            "time.stop_below_peak_fraction=0.0",
        ])
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("watchdog: step"), "{err}");
    let summary = std::fs::read_to_string(out.path().join("summary.json")).expect("summary");
    assert!(
        summary.contains("\"end_reason\": \"unstable: "),
        "{summary}"
    );
    assert!(
        summary.contains("\"unstable_dt_allowed\": true"),
        "{summary}"
    );
    assert!(err.contains("particle") || err.contains("contact"), "{err}");
    for f in ["stress_strain.csv", "summary.json"] {
        assert!(
            out.path().join(f).is_file(),
            "{f} missing after the watchdog"
        );
    }
}

/// Without a terminal (a batch job), a long run logs a progress line every
/// GKDEM_LOG_EVERY seconds: step, strain, stress, damage, steps/s, ETA.
#[test]
fn a_batch_run_logs_progress_lines() {
    let out = tempfile::tempdir().expect("tempdir");
    let o = gkdem()
        .env("GKDEM_LOG_EVERY", "0.2")
        .args(["run", "--backend", "cpu", "--out"])
        .arg(out.path())
        .arg(root().join("scenarios/paper/mastic/reduced_gk_brittle.toml"))
        .args(small_specimen_args())
        .args([
            "--set",
            "time.end_strain=0.15",
            "--set",
            "time.stop_below_peak_fraction=0.0",
            // The log starts after the run's first second (SHOW_AFTER in
            // run/progress.rs): at the small specimen's 0.5 m/s the run was
            // 0.74 s of stepping on a quiet machine and logged nothing;
            // 0.1 m/s makes it 5× longer.
            "--set",
            "loading.velocity=\"0.1 m/s\"",
        ])
        .output()
        .expect("spawn");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| l.contains(": step ") && l.contains(" steps/s, ETA "))
        .collect();
    assert!(!lines.is_empty(), "no progress lines in:\n{err}");
    assert!(
        lines
            .iter()
            .any(|l| l.contains("strain ") && l.contains(" MPa, damage ")),
        "{lines:?}"
    );
    // No terminal control characters in a log.
    assert!(!err.contains('\r') && !err.contains('\u{1b}'), "{err}");
}

/// The specimen cache follows `--cache`, else `$GKDEM_CACHE`, else sits
/// beside the output folder: a run with `--out` elsewhere writes nothing
/// into the working directory.
#[test]
fn the_specimen_cache_follows_cache_then_the_environment_then_the_outputs() {
    let cwd = tempfile::tempdir().expect("tempdir");
    let base = tempfile::tempdir().expect("tempdir");
    let entries = |d: &Path| -> usize {
        std::fs::read_dir(d)
            .map(|r| {
                r.flatten()
                    .filter(|e| e.path().extension().is_some_and(|x| x == "gkspec"))
                    .count()
            })
            .unwrap_or(0)
    };
    let run = |name: &str, extra: &[&str], env: Option<&Path>| {
        let mut c = gkdem();
        c.current_dir(cwd.path())
            .args(["run", "--quiet", "--backend", "cpu", "--out"])
            .arg(base.path().join(name).join("run"))
            .arg(root().join("scenarios/paper/mastic/reduced_gk_brittle.toml"))
            .args(small_specimen_args())
            .args(["--set", "time.end_strain=0.0005"])
            .args(extra);
        if let Some(e) = env {
            c.env("GKDEM_CACHE", e);
        } else {
            c.env_remove("GKDEM_CACHE");
        }
        let o = c.output().expect("spawn");
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    run("beside", &[], None);
    assert_eq!(entries(&base.path().join("beside/cache")), 1);
    let env_cache = base.path().join("env_cache");
    run("env", &[], Some(&env_cache));
    assert_eq!(entries(&env_cache), 1);
    assert_eq!(entries(&base.path().join("env/cache")), 0);
    let flag_cache = base.path().join("flag_cache");
    let flag = flag_cache.to_string_lossy().to_string();
    run("flag", &["--cache", &flag], Some(&env_cache));
    assert_eq!(entries(&flag_cache), 1);
    assert_eq!(
        std::fs::read_dir(cwd.path()).expect("cwd").count(),
        0,
        "nothing written into the working directory"
    );
}

/// One grammar: `--quiet` on bench, check and specimen; `--set` and
/// `--precision` on study (applied to every variant).
#[test]
fn every_scene_command_takes_quiet_and_study_takes_set() {
    let notched = root().join("scenarios/studies/small_notched_gk_bilinear.toml");
    let o = gkdem()
        .args(["bench", "--quiet", "--backend", "cpu", "--steps", "5"])
        .arg(&notched)
        .output()
        .expect("spawn");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout).to_string();
    assert_eq!(stdout.lines().count(), 1, "{stdout}");
    assert!(stdout.starts_with("contact_updates_per_s: "), "{stdout}");
    for cmd in [
        vec!["check", "--quiet"],
        vec!["specimen", "--quiet", "--out"],
    ] {
        let out = tempfile::tempdir().expect("tempdir");
        let mut c = gkdem();
        c.args(&cmd);
        if cmd[0] == "specimen" {
            c.arg(out.path());
        }
        let o = c.arg(&notched).output().expect("spawn");
        assert!(
            o.status.success(),
            "{cmd:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(
            o.stdout.is_empty(),
            "{cmd:?}: {}",
            String::from_utf8_lossy(&o.stdout)
        );
    }
    let out = tempfile::tempdir().expect("tempdir");
    let o = gkdem()
        .args([
            "study",
            "--quiet",
            "--precision",
            "f32",
            "--set",
            "loading.velocity=\"4e-5 m/s\"",
            "--out",
        ])
        .arg(out.path())
        .arg(root().join("scenarios/paper/two_particle/fig09_fracture_energy.toml"))
        .output()
        .expect("spawn");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut variants = 0;
    for e in std::fs::read_dir(out.path()).expect("study").flatten() {
        let summary = e.path().join("summary.json");
        if let Ok(text) = std::fs::read_to_string(&summary) {
            let s: serde_json::Value = serde_json::from_str(&text).expect("json");
            assert_eq!(
                s["velocity_m_per_s"].as_f64(),
                Some(4e-5),
                "{}",
                summary.display()
            );
            variants += 1;
        }
    }
    assert_eq!(variants, 3);
}

/// `--plot-format svg|both`: vector plots for papers, beside or instead of
/// the PNGs (a study's overlay and a specimen run's two figures).
#[test]
fn plots_can_be_svg_as_well_as_png() {
    let out = tempfile::tempdir().expect("tempdir");
    let o = gkdem()
        .args(["--plot-format", "svg", "study", "--quiet", "--out"])
        .arg(out.path())
        .arg(root().join("scenarios/paper/two_particle/fig09_fracture_energy.toml"))
        .output()
        .expect("spawn");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let svg = std::fs::read_to_string(out.path().join("overlay.svg")).expect("overlay.svg");
    assert!(svg.contains("<svg") && svg.trim_end().ends_with("</svg>"));
    assert!(svg.contains("GI = 0.100 N/mm"), "legend text is SVG text");
    assert!(!out.path().join("overlay.png").exists(), "svg only");
    let run = tempfile::tempdir().expect("tempdir");
    run_small_default(&["--plot-format", "both"], run.path());
    for f in ["stress_strain", "damage_map"] {
        assert!(run.path().join(format!("{f}.png")).is_file(), "{f}.png");
        let t = std::fs::read_to_string(run.path().join(format!("{f}.svg"))).expect(f);
        assert!(t.contains("<svg"), "{f}.svg");
    }
}

/// The VTK snapshots are well-formed VTK XML unstructured grids whose
/// arrays have one tuple per point or cell (what ParaView, `vtk` and meshio
/// check when they read them; all three were tried on these files).
#[test]
fn vtk_snapshots_are_consistent_vtu_files() {
    let run = tempfile::tempdir().expect("tempdir");
    run_small_default(&[], run.path());
    let mut seen = 0;
    for e in std::fs::read_dir(run.path().join("vtk"))
        .expect("vtk")
        .flatten()
    {
        let p = e.path();
        if p.extension().is_none_or(|x| x != "vtu") {
            continue;
        }
        let text = std::fs::read_to_string(&p).expect("read");
        let doc =
            roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        let piece = doc
            .descendants()
            .find(|n| n.has_tag_name("Piece"))
            .expect("Piece");
        let np: usize = piece
            .attribute("NumberOfPoints")
            .expect("np")
            .parse()
            .expect("np");
        let nc: usize = piece
            .attribute("NumberOfCells")
            .expect("nc")
            .parse()
            .expect("nc");
        let count = |n: roxmltree::Node| n.text().unwrap_or("").split_whitespace().count();
        for arr in piece.descendants().filter(|n| n.has_tag_name("DataArray")) {
            let parent = arr.parent_element().expect("parent").tag_name().name();
            let comps: usize = arr
                .attribute("NumberOfComponents")
                .unwrap_or("1")
                .parse()
                .expect("c");
            let name = arr.attribute("Name").unwrap_or("");
            let expected = match (parent, name) {
                ("Points", _) => 3 * np,
                ("PointData", _) => comps * np,
                ("CellData", _) => comps * nc,
                ("Cells", "connectivity") => {
                    if p.to_string_lossy().contains("contacts_") {
                        2 * nc
                    } else {
                        nc
                    }
                }
                ("Cells", _) => nc,
                _ => continue,
            };
            assert_eq!(count(arr), expected, "{} {parent}/{name}", p.display());
        }
        let field: Vec<&str> = doc
            .descendants()
            .filter(|n| n.has_tag_name("FieldData"))
            .flat_map(|f| f.children().filter_map(|c| c.attribute("Name")))
            .collect();
        assert_eq!(field, ["time_s", "strain"], "{}", p.display());
        seen += 1;
    }
    assert!(seen >= 4, "particle and contact snapshots: {seen}");
}

/// `gkdem error-vs-time RUN_DIR --steps N` starts every precision from the
/// run's checkpoint: a table with the CPU reference and the three GPU
/// precisions (run where there is an adapter, else marked not run); the
/// GPU f64 row at the reference's rounding. Misuse is exit 2.
#[test]
fn error_vs_time_from_a_checkpoint_compares_every_precision() {
    let run = tempfile::tempdir().expect("tempdir");
    let o = gkdem()
        .args(["run", "--quiet", "--backend", "cpu", "--out"])
        .arg(run.path())
        .arg(root().join("scenarios/paper/mastic/reduced_gk_bilinear.toml"))
        .args(small_specimen_args())
        .args([
            "--set",
            "time.end_strain=2e-4",
            "--checkpoint-every",
            "1000000",
        ])
        .output()
        .expect("spawn");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // A run with --checkpoint-every leaves one at its end.
    assert!(run.path().join("checkpoint.bin").is_file());
    let out = tempfile::tempdir().expect("tempdir");
    let o = gkdem()
        .args(["error-vs-time", "--quiet", "--steps", "40", "--out"])
        .arg(out.path())
        .arg(run.path())
        .output()
        .expect("spawn");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.path().join("shared_state.csv")).expect("csv");
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    let labels: Vec<&str> = rows.iter().map(|r| r[0]).collect();
    assert_eq!(labels, ["cpu_f64", "gpu_f32", "gpu_mixed", "gpu_f64"]);
    assert!(rows.iter().all(|r| r[2] == "40"));
    let f64_row = &rows[3];
    if f64_row[9].is_empty() {
        let load: f64 = f64_row[4].parse().expect("number");
        assert!(load <= 1e-9, "GPU f64 load cell {load:e}");
    }
    assert!(out.path().join("shared_state.png").is_file());
    for (args, what) in [
        (vec!["--steps", "0"], "--steps 0"),
        (
            vec!["--set", "dynamics.damping=0"],
            "--set with a run folder",
        ),
    ] {
        let o = gkdem()
            .arg("error-vs-time")
            .args(&args)
            .arg(run.path())
            .output()
            .expect("spawn");
        assert_eq!(o.status.code(), Some(2), "{what}");
    }
    let scene = root().join("scenarios/paper/two_particle/gk_bilinear.toml");
    let o = gkdem()
        .args(["error-vs-time", "--steps", "10"])
        .arg(&scene)
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(2), "--steps with a scene file");
    let empty = tempfile::tempdir().expect("tempdir");
    let o = gkdem()
        .arg("error-vs-time")
        .arg(empty.path())
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(2), "a folder without a checkpoint");
    assert!(String::from_utf8_lossy(&o.stderr).contains("checkpoint.bin"));
}
