//! Checkpoint and resume: `2N` steps straight equal `N` steps, a
//! checkpoint, a resume and `N` more, bit for bit (issue 4, item 6).

use std::path::Path;

use gkdem::dem::checkpoint;
use gkdem::run::specimen;
use gkdem::run::{Backend, RunOptions};
use gkdem::scene::SceneKind;

/// A small notched GK-Bilinear mastic prism, pulled fast enough that the
/// contacts load within a few hundred steps.
const OVERRIDES: &[&str] = &[
    "specimen.width=\"12 mm\"",
    "specimen.height=\"16 mm\"",
    "specimen.notch_depth=\"2 mm\"",
    "specimen.notch_height=\"2 mm\"",
    "loading.velocity=\"0.5 m/s\"",
    "output.sample_every=50",
    "output.snapshot_every=150",
];

fn scene() -> (gkdem::scene::Scene, String) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios/paper/mastic/reduced_gk_bilinear.toml");
    let o: Vec<String> = OVERRIDES.iter().map(|s| s.to_string()).collect();
    gkdem::scene::load_with_toml(&path, &o).expect("scene loads")
}

fn run_for(dir: &Path, steps: u64) {
    let (sc, toml) = scene();
    let SceneKind::Specimen(spec) = &sc.kind else {
        panic!("specimen scene")
    };
    let opts = RunOptions {
        backend: Backend::Cpu,
        quiet: true,
        scene_toml: toml,
        stop_after: Some(steps),
        ..Default::default()
    };
    specimen::run(&sc, spec, &opts, dir.to_path_buf()).expect("runs");
}

#[test]
fn split_run_equals_straight_run_bit_for_bit() {
    let straight = tempfile::tempdir().expect("tempdir");
    let split = tempfile::tempdir().expect("tempdir");
    run_for(straight.path(), 400);
    run_for(split.path(), 200);
    let (_, half) = checkpoint::read(&split.path().join("checkpoint.bin")).expect("reads");
    assert_eq!(half.step, 200);
    let opts = RunOptions {
        backend: Backend::Cpu,
        quiet: true,
        ..Default::default()
    };
    gkdem::run::resume(split.path(), &opts, Some(200)).expect("resumes");
    let (_, a) = checkpoint::read(&straight.path().join("checkpoint.bin")).expect("reads");
    let (_, b) = checkpoint::read(&split.path().join("checkpoint.bin")).expect("reads");
    assert_eq!(a.step, 400);
    // Something happened: the specimen is loaded.
    assert!(a.contacts.iter().any(|c| c.normal.force[0] > 0.0));
    assert_eq!(a, b, "states differ after the split run");
    // The curves written are the same too, but for the extra sample the
    // first half wrote at its last step (199).
    let csv = |d: &Path| std::fs::read_to_string(d.join("stress_strain.csv")).expect("csv");
    let split_csv: String = csv(split.path())
        .lines()
        .filter(|l| !l.starts_with("199,"))
        .map(|l| format!("{l}\n"))
        .collect();
    assert_eq!(csv(straight.path()), split_csv);
    for f in [
        "summary.json",
        "run.mcap",
        "stress_strain.png",
        "damage_map.png",
    ] {
        assert!(split.path().join(f).is_file(), "{f} missing after resume");
    }
}

#[test]
fn resume_without_a_checkpoint_is_a_clear_error() {
    let dir = tempfile::tempdir().expect("tempdir");
    let opts = RunOptions::default();
    let e = gkdem::run::resume(dir.path(), &opts, None).expect_err("no checkpoint");
    assert!(e.to_string().contains("checkpoint.bin"), "{e}");
    assert_eq!(e.exit_code(), 2);
    // A damaged checkpoint is refused, not trusted.
    std::fs::write(dir.path().join("checkpoint.bin"), b"GKCKPT\0\0garbage").expect("write");
    let e = gkdem::run::resume(dir.path(), &opts, None).expect_err("damaged");
    assert!(e.to_string().contains("not a usable checkpoint"), "{e}");
}
