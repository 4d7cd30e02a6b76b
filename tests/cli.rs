//! The command line end to end: default run, study outputs, warnings.

use std::path::Path;
use std::process::Command;

fn gkdem() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gkdem"))
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn run_without_a_scene_uses_the_embedded_default_and_writes_all_outputs() {
    let out = tempfile::tempdir().expect("tempdir");
    let o = gkdem()
        .args(["run", "--quiet", "--out"])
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
    ] {
        assert!(summary.get(key).is_some(), "summary.json lacks {key}");
    }
    assert_eq!(summary["backend"], "cpu");
    assert_eq!(summary["precision"], "f64");
    let csv = std::fs::read_to_string(out.path().join("stress_strain.csv")).expect("csv");
    assert!(csv.starts_with("time_s,strain,stress_pa,damage\n"));
    assert!(csv.lines().count() > 1000);
    let png = std::fs::read(out.path().join("stress_strain.png")).expect("png");
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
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
            gkdem::study::load(&p).unwrap_or_else(|e| panic!("{name}: {e}"));
        } else if name.ends_with(".toml") {
            gkdem::scene::load(&p, &[]).unwrap_or_else(|e| panic!("{name}: {e}"));
        }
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
