//! The §4 trends of the paper on real runs of the shipped two-particle scenes.

use std::path::Path;

use gkdem::run::{run_scene, Backend, RunOptions, RunReport, Summary};

fn run(scene: &str, set: &[&str]) -> Summary {
    run_report(scene, set).summary
}

fn run_report(scene: &str, set: &[&str]) -> RunReport {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios/paper/two_particle")
        .join(scene);
    let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    let sc = gkdem::scene::load(&path, &set).expect("shipped scene is valid");
    let dir = tempfile::tempdir().expect("tempdir");
    let opts = RunOptions {
        backend: Backend::Cpu,
        out_dir: Some(dir.path().to_path_buf()),
        quiet: true,
        ..Default::default()
    };
    let report = run_scene(&sc, &opts).expect("run");
    for f in ["stress_strain.csv", "summary.json", "stress_strain.png"] {
        assert!(dir.path().join(f).is_file(), "{f} missing");
    }
    report
}

const VELOCITIES: [&str; 3] = [
    "loading.velocity=2.0e-5 m/s",
    "loading.velocity=4.0e-5 m/s",
    "loading.velocity=8.0e-5 m/s",
];

#[test]
fn gk_brittle_peak_is_the_strength_and_failure_strain_falls_with_velocity() {
    let runs: Vec<Summary> = VELOCITIES
        .iter()
        .map(|v| run("gk_brittle.toml", &[v]))
        .collect();
    for r in &runs {
        assert!(
            (r.peak_stress_pa - 2.0e6).abs() / 2.0e6 < 1e-4,
            "peak {}",
            r.peak_stress_pa
        );
        assert_eq!(r.final_damage, 1.0);
    }
    assert!(
        runs[0].final_strain > runs[1].final_strain && runs[1].final_strain > runs[2].final_strain
    );
}

#[test]
fn gk_bilinear_peak_rises_with_velocity_and_stays_below_the_strength() {
    let runs: Vec<Summary> = VELOCITIES
        .iter()
        .map(|v| run("gk_bilinear.toml", &[v]))
        .collect();
    for r in &runs {
        assert!(r.peak_stress_pa < 2.0e6, "peak {}", r.peak_stress_pa);
    }
    assert!(
        runs[0].peak_stress_pa < runs[1].peak_stress_pa
            && runs[1].peak_stress_pa < runs[2].peak_stress_pa
    );
}

#[test]
fn higher_fracture_energy_gives_higher_peak_and_longer_softening() {
    let g: Vec<Summary> = ["0.033 N/mm", "0.067 N/mm", "0.100 N/mm"]
        .iter()
        .map(|g| {
            let set = format!("contacts.mastic_mastic.fracture_energy_mode_i={g}");
            // Let the softening finish for every G_I: end strain past u_d/L.
            run("gk_bilinear.toml", &[&set, "time.end_strain=0.2"])
        })
        .collect();
    for w in g.windows(2) {
        assert!(w[0].peak_stress_pa < w[1].peak_stress_pa);
        assert!(w[0].final_strain < w[1].final_strain);
        assert_eq!(w[1].final_damage, 1.0);
    }
}

#[test]
fn low_strength_bilinear_peak_is_near_the_strength() {
    let r = run(
        "gk_bilinear.toml",
        &["contacts.mastic_mastic.tensile_strength=1.0 MPa"],
    );
    assert!(
        (r.peak_stress_pa - 1.0e6).abs() / 1.0e6 < 0.05,
        "peak {}",
        r.peak_stress_pa
    );
}

#[test]
fn peak_is_taken_over_every_step_not_only_samples() {
    // With one sample every 10^6 steps the written curve misses the peak;
    // the summary must not.
    let dense = run("gk_bilinear.toml", &[]);
    let sparse = run_report("gk_bilinear.toml", &["output.sample_every=1000000"]);
    let sampled_max = sparse
        .samples
        .iter()
        .map(|s| s.stress_pa)
        .fold(0.0, f64::max);
    assert!(
        sampled_max < 0.99 * sparse.summary.peak_stress_pa,
        "the sparse samples should miss the peak: {sampled_max} vs {}",
        sparse.summary.peak_stress_pa
    );
    assert_eq!(dense.peak_stress_pa, sparse.summary.peak_stress_pa);
    assert_eq!(dense.strain_at_peak, sparse.summary.strain_at_peak);
}
