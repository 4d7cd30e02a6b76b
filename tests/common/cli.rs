//! Shared pieces of the end-to-end tests that run the `gkdem` binary.
#![allow(dead_code)] // each test binary uses some of these

/// `--set` overrides that shrink a paper mastic scene to a small notched
/// prism (12 × 6.25 × 16 mm, about 600 particles) pulled fast enough to
/// load within a few hundred steps.
pub const SMALL_SPECIMEN: [&str; 6] = [
    "specimen.width=\"12 mm\"",
    "specimen.height=\"16 mm\"",
    "specimen.notch_depth=\"2 mm\"",
    "specimen.notch_height=\"2 mm\"",
    "loading.velocity=\"0.5 m/s\"",
    // A few dozen steps are the point of these quick end-to-end runs.
    "time.min_steps=1",
];

/// `--set` overrides that shrink a paper mixture scene to a small notched
/// prism (20 × 12 × 24 mm: 12 + 60 aggregates in about 1,900 particles)
/// with all three of its contact laws.
pub const SMALL_MIXTURE: [&str; 7] = [
    "specimen.width=\"20 mm\"",
    "specimen.thickness=\"12 mm\"",
    "specimen.height=\"24 mm\"",
    "specimen.notch_depth=\"3 mm\"",
    "specimen.notch_height=\"3 mm\"",
    "specimen.mastic_volume=\"4900 mm^3\"",
    "specimen.aggregate=[{sieve=\"4.75 mm\", count=12, volume=\"500 mm^3\"}, {sieve=\"2.0 mm\", count=60, volume=\"350 mm^3\"}]",
];

/// Each `KEY=VALUE` as `--set KEY=VALUE`.
pub fn sets(v: &[&str]) -> Vec<String> {
    v.iter()
        .flat_map(|s| ["--set".to_string(), s.to_string()])
        .collect()
}

/// `--set` arguments of [`SMALL_SPECIMEN`] followed by `extra`.
pub fn small_specimen(extra: &[&str]) -> Vec<String> {
    let mut v = SMALL_SPECIMEN.to_vec();
    v.extend_from_slice(extra);
    sets(&v)
}

/// The `gkdem` binary under test.
pub fn gkdem() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_gkdem"))
}

/// A finished command's standard error as text.
pub fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// `gkdem resume --quiet --backend cpu DIR` with `more` arguments.
pub fn resume_cpu(dir: &std::path::Path, more: &[&str]) -> std::process::Output {
    gkdem()
        .args(["resume", "--quiet", "--backend", "cpu"])
        .arg(dir)
        .args(more)
        .output()
        .expect("spawn")
}

/// `gkdem run --quiet --backend cpu --checkpoint-every EVERY --cache CACHE
/// --out OUT SCENE`, to which the caller adds its `--set`s.
pub fn checkpointed_cpu_run(
    scene: &std::path::Path,
    out: &std::path::Path,
    cache: &std::path::Path,
    every: u64,
) -> std::process::Command {
    let mut c = gkdem();
    c.args(["run", "--quiet", "--backend", "cpu", "--checkpoint-every"])
        .arg(every.to_string())
        .arg("--cache")
        .arg(cache)
        .arg("--out")
        .arg(out)
        .arg(scene);
    c
}
