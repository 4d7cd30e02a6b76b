//! `gkdem sweep --slurm` on a real Slurm (issue 12, item 3): a 4-variant
//! two-particle sweep and a 2-variant small-specimen sweep submitted as job
//! arrays equal the local backend's results bit for bit; a task stopped
//! with SIGTERM mid-run resumes on resubmission and ends as the
//! uninterrupted run does; `scancel` leaves nothing half-written.
//!
//! Needs a cluster that answers `sinfo` (CI starts one with
//! `scripts/slurm-local.sh start`). Without one these tests print
//! `skipped`; with `GKDEM_REQUIRE_SLURM=1` (CI) absence is a failure.

#[path = "common/cli.rs"]
mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

fn gkdem() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gkdem"))
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Whether a cluster answers; panics when one is required and absent.
fn cluster(test: &str) -> bool {
    let up = Command::new("sinfo")
        .args(["-h", "-o", "%T"])
        .output()
        .is_ok_and(|o| o.status.success() && !o.stdout.is_empty());
    if !up {
        if std::env::var_os("GKDEM_REQUIRE_SLURM").is_some_and(|v| v == "1") {
            panic!("GKDEM_REQUIRE_SLURM=1 but no Slurm cluster answers `sinfo`");
        }
        eprintln!("{test}: skipped (no Slurm cluster answers `sinfo`)");
    }
    up
}

fn write_sweep(dir: &Path, name: &str, scene: &Path, body: &str) -> PathBuf {
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(
        &path,
        format!(
            "[sweep]\nname = \"{name}\"\nscene = \"{}\"\n{body}",
            scene.display()
        ),
    )
    .expect("write sweep");
    path
}

fn sweep(args: &[&str], sweep: &Path, out: &Path) -> std::process::Output {
    gkdem()
        .arg("sweep")
        .args(args)
        .arg("--out")
        .arg(out)
        .arg(sweep)
        .output()
        .expect("spawn gkdem sweep")
}

fn ok(o: &std::process::Output) -> String {
    assert!(
        o.status.success(),
        "exit {:?}\nstdout: {}\nstderr: {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).to_string()
}

/// results.csv without the columns that differ between two honest runs
/// of the same variant (wall time).
fn results_without_wall_time(dir: &Path) -> Vec<Vec<String>> {
    let mut r = csv::Reader::from_path(dir.join("results.csv")).expect("results.csv");
    let headers = r.headers().expect("header").clone();
    let wall = headers
        .iter()
        .position(|h| h == "wall_s")
        .expect("wall_s column");
    let mut rows: Vec<Vec<String>> = vec![headers
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != wall)
        .map(|(_, h)| h.to_string())
        .collect()];
    for rec in r.records() {
        let rec = rec.expect("row");
        rows.push(
            rec.iter()
                .enumerate()
                .filter(|(i, _)| *i != wall)
                .map(|(_, c)| c.to_string())
                .collect(),
        );
    }
    rows
}

/// Every variant folder's stress_strain.csv is the same bytes in both sweeps.
fn same_curves(a: &Path, b: &Path, variants: usize) {
    let mut n = 0;
    for e in std::fs::read_dir(a).expect("read sweep dir") {
        let p = e.expect("entry").path();
        let csv = p.join("stress_strain.csv");
        if !csv.is_file() {
            continue;
        }
        let name = p.file_name().expect("name");
        let other = b.join(name).join("stress_strain.csv");
        assert!(
            std::fs::read(&csv).expect("read") == std::fs::read(&other).expect("read other"),
            "{} differs from {}",
            csv.display(),
            other.display()
        );
        n += 1;
    }
    assert_eq!(
        n,
        variants,
        "variant folders with a curve in {}",
        a.display()
    );
    assert_eq!(
        results_without_wall_time(a),
        results_without_wall_time(b),
        "results.csv (all but wall_s)"
    );
}

fn submissions(dir: &Path) -> serde_json::Value {
    let t = std::fs::read_to_string(dir.join("slurm/submissions.json")).expect("submissions.json");
    serde_json::from_str(&t).expect("submissions.json parses")
}

fn job_state(job: &str) -> String {
    let o = Command::new("squeue")
        .args(["-h", "-j", job, "-o", "%T"])
        .output()
        .expect("squeue");
    String::from_utf8_lossy(&o.stdout).trim().to_string()
}

/// The job id of a sweep folder's first submission.
fn first_job(dir: &Path) -> String {
    submissions(dir)[0]["job_id"]
        .as_str()
        .expect("job id")
        .to_string()
}

/// Wait (bounded) until the job runs, then 3 s more: past the specimen's
/// generation, in the middle of its steps.
fn running_for_a_while(job: &str) {
    let t0 = Instant::now();
    while !job_state(job).contains("RUNNING") {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "job {job} never ran"
        );
        std::thread::sleep(Duration::from_millis(250));
    }
    std::thread::sleep(Duration::from_secs(3));
}

/// Wait until the job has left the queue (bounded).
fn wait_gone(job: &str, limit: Duration) {
    let t0 = Instant::now();
    while !job_state(job).is_empty() {
        assert!(
            t0.elapsed() < limit,
            "job {job} still queued after {limit:?}"
        );
        std::thread::sleep(Duration::from_millis(500));
    }
}

/// No temporary or half-written file anywhere under `dir`: every JSON
/// parses, and no gkdem temporary (`.*.tmp*`) is left.
fn nothing_half_written(dir: &Path) {
    for e in walk(dir) {
        let name = e
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or("")
            .to_string();
        assert!(!name.contains(".tmp"), "temporary left: {}", e.display());
        if name.ends_with(".json") {
            let t = std::fs::read_to_string(&e).expect("read json");
            serde_json::from_str::<serde_json::Value>(&t)
                .unwrap_or_else(|err| panic!("{} does not parse: {err}", e.display()));
        }
    }
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).expect("read dir") {
            let p = e.expect("entry").path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push(p);
            }
        }
    }
    out
}

#[test]
fn two_particle_sweep_on_slurm_equals_the_local_backend() {
    if !cluster("two_particle_sweep_on_slurm_equals_the_local_backend") {
        return;
    }
    let tmp = tempfile::tempdir().expect("tempdir");
    let scene = root().join("scenarios/paper/two_particle/gk_bilinear.toml");
    let file = write_sweep(
        tmp.path(),
        "tp",
        &scene,
        "[sweep.grid]\n\"loading.velocity\" = [\"2e-5 m/s\", \"4e-5 m/s\"]\n\
         \"contacts.mastic_mastic.tensile_strength\" = [\"1.5 MPa\", \"2.0 MPa\"]\n",
    );
    let local = tmp.path().join("local");
    let slurm = tmp.path().join("slurm");
    ok(&sweep(&["--backend", "cpu", "--quiet"], &file, &local));
    let said = ok(&sweep(
        &["--backend", "cpu", "--slurm", "--wait"],
        &file,
        &slurm,
    ));
    assert!(said.contains("4 tasks"), "{said}");
    same_curves(&local, &slurm, 4);
    // A second submission finds everything finished and submits nothing.
    let said = ok(&sweep(
        &["--backend", "cpu", "--slurm", "--wait"],
        &file,
        &slurm,
    ));
    assert!(said.contains("every variant is finished"), "{said}");
    assert_eq!(submissions(&slurm).as_array().map(Vec::len), Some(1));
}

#[test]
fn specimen_sweep_on_slurm_equals_local_and_resumes_after_sigterm() {
    if !cluster("specimen_sweep_on_slurm_equals_local_and_resumes_after_sigterm") {
        return;
    }
    let tmp = tempfile::tempdir().expect("tempdir");
    let scene = root().join("scenarios/studies/small_notched_gk_bilinear.toml");
    // Two quick variants (a few hundred steps each).
    let sets: Vec<String> = common::SMALL_SPECIMEN
        .iter()
        .map(|s| {
            let (k, v) = s.split_once('=').expect("k=v");
            format!("\"{k}\" = {v}")
        })
        .collect();
    let quick = write_sweep(
        tmp.path(),
        "quick",
        &scene,
        &format!(
            "[[sweep.variant]]\nlabel = \"sigma 5\"\nset = {{ {}, \"contacts.mastic_mastic.tensile_strength\" = \"5 MPa\" }}\n\
             [[sweep.variant]]\nlabel = \"sigma 7\"\nset = {{ {}, \"contacts.mastic_mastic.tensile_strength\" = \"7 MPa\" }}\n",
            sets.join(", "),
            sets.join(", ")
        ),
    );
    let local = tmp.path().join("quick_local");
    let slurm = tmp.path().join("quick_slurm");
    ok(&sweep(&["--backend", "cpu", "--quiet"], &quick, &local));
    ok(&sweep(
        &["--backend", "cpu", "--slurm", "--wait"],
        &quick,
        &slurm,
    ));
    same_curves(&local, &slurm, 2);

    // One longer variant (~10–20 s on one core), stopped mid-run.
    let long = write_sweep(
        tmp.path(),
        "long",
        &scene,
        "[[sweep.variant]]\nlabel = \"to 0.5 %\"\nset = { \"time.end_strain\" = 0.005 }\n",
    );
    let local = tmp.path().join("long_local");
    let slurm = tmp.path().join("long_slurm");
    ok(&sweep(&["--backend", "cpu", "--quiet"], &long, &local));
    ok(&sweep(&["--backend", "cpu", "--slurm"], &long, &slurm));
    let job = first_job(&slurm);
    running_for_a_while(&job);
    let o = Command::new("scancel")
        .args(["--batch", "--signal=TERM", &job])
        .output()
        .expect("scancel");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    wait_gone(&job, Duration::from_secs(90));
    let vdir = walk(&slurm)
        .into_iter()
        .find(|p| p.ends_with("checkpoint.bin"))
        .expect("SIGTERM left a checkpoint");
    let vdir = vdir.parent().expect("variant dir").to_path_buf();
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(vdir.join("summary.json")).expect("interrupted summary"),
    )
    .expect("summary parses");
    let reason = summary["end_reason"].as_str().unwrap_or("");
    assert!(reason.starts_with("interrupted"), "end_reason {reason}");
    nothing_half_written(&slurm);
    // Resubmitted: the variant resumes and ends as the uninterrupted run.
    let said = ok(&sweep(
        &["--backend", "cpu", "--slurm", "--wait"],
        &long,
        &slurm,
    ));
    assert!(said.contains("1 resumed"), "{said}");
    same_curves(&local, &slurm, 1);
}

#[test]
fn scancel_leaves_nothing_half_written() {
    if !cluster("scancel_leaves_nothing_half_written") {
        return;
    }
    let tmp = tempfile::tempdir().expect("tempdir");
    let scene = root().join("scenarios/studies/small_notched_gk_bilinear.toml");
    let file = write_sweep(
        tmp.path(),
        "cancelled",
        &scene,
        "[sweep.zip]\n\"contacts.mastic_mastic.tensile_strength\" = [\"5 MPa\", \"6 MPa\"]\n\
         \"time.end_strain\" = [0.005, 0.005]\n",
    );
    let out = tmp.path().join("out");
    ok(&sweep(&["--backend", "cpu", "--slurm"], &file, &out));
    let job = first_job(&out);
    running_for_a_while(&job);
    // Plain scancel: SIGTERM to every process of the job, SIGKILL after KillWait.
    let o = Command::new("scancel").arg(&job).output().expect("scancel");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    wait_gone(&job, Duration::from_secs(90));
    nothing_half_written(&out);
    let checkpoints = walk(&out)
        .into_iter()
        .filter(|p| p.ends_with("checkpoint.bin"))
        .count();
    assert!(
        checkpoints >= 1,
        "the cancelled runs wrote no checkpoint on SIGTERM"
    );
    // Whatever was left is whole: resubmitted, every variant finishes
    // (a checkpoint is verified by its SHA-256 before it is resumed).
    let said = ok(&sweep(
        &["--backend", "cpu", "--slurm", "--wait"],
        &file,
        &out,
    ));
    assert!(said.contains("2 tasks"), "{said}");
    assert!(said.contains(&format!("{checkpoints} resumed")), "{said}");
    let rows = results_without_wall_time(&out);
    assert_eq!(rows.len(), 3, "header and two finished variants: {rows:?}");
}

/// Options sbatch refuses (an unknown partition, a bad time limit) are exit
/// 2 with sbatch's own message, and nothing is recorded as submitted.
#[test]
fn refused_submissions_are_usage_errors() {
    if !cluster("refused_submissions_are_usage_errors") {
        return;
    }
    let tmp = tempfile::tempdir().expect("tempdir");
    let scene = root().join("scenarios/paper/two_particle/gk_bilinear.toml");
    let file = write_sweep(
        tmp.path(),
        "refused",
        &scene,
        "[sweep.grid]\n\"loading.velocity\" = [\"2e-5 m/s\"]\n",
    );
    for (flag, value, words) in [
        ("--partition", "no_such_partition", "partition"),
        ("--time", "banana", "time"),
    ] {
        let out = tmp.path().join(format!("out_{words}"));
        let o = sweep(&["--slurm", flag, value], &file, &out);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{flag} {value}: {err}");
        assert!(
            err.contains("sbatch refused") && err.contains(words),
            "{err}"
        );
        assert!(!out.join("slurm/submissions.json").exists());
    }
}

/// `gkdem calibrate --slurm` (issue 39): each generation one job array,
/// waited for; the same file and seed give the same evaluations as on
/// this machine, value for value.
#[test]
fn a_calibration_on_slurm_equals_the_local_one() {
    if !cluster("a_calibration_on_slurm_equals_the_local_one") {
        return;
    }
    let dir = tempfile::tempdir().expect("tempdir");
    let scene = dir.path().join("scene.toml");
    let text =
        std::fs::read_to_string(root().join("scenarios/paper/two_particle/gk_bilinear.toml"))
            .expect("scene")
            .replace("velocity = \"2.0e-5 m/s\"", "velocity = \"2.0e-4 m/s\"");
    std::fs::write(&scene, text).expect("write");
    // The target: the scene itself at 2.4 MPa.
    let truth = dir.path().join("truth");
    ok(&gkdem()
        .args(["run", "--quiet", "--backend", "cpu", "--set"])
        .arg("contacts.mastic_mastic.tensile_strength=\"2.4 MPa\"")
        .arg("--out")
        .arg(&truth)
        .arg(&scene)
        .output()
        .expect("run"));
    let mut csv = String::from("strain,stress [Pa]\n");
    for line in std::fs::read_to_string(truth.join("stress_strain.csv"))
        .expect("csv")
        .lines()
        .skip(1)
        .step_by(10)
    {
        let f: Vec<&str> = line.split(',').collect();
        csv.push_str(&format!("{},{}\n", f[1], f[2]));
    }
    std::fs::write(dir.path().join("target.csv"), csv).expect("write");
    let file = dir.path().join("cal.toml");
    std::fs::write(
        &file,
        format!(
            "[calibration]\nname = \"slurm_cal\"\nscene = \"{}\"\n\
             [[calibration.parameter]]\nkey = \"contacts.mastic_mastic.tensile_strength\"\nbounds = [\"1 MPa\", \"4 MPa\"]\n\
             [[calibration.target]]\ncurve = \"target.csv\"\n\
             [calibration.optimiser]\npopulation = 4\ngenerations = 3\n",
            scene.display()
        ),
    )
    .expect("write");
    let run = |extra: &[&str], out: &Path| -> serde_json::Value {
        ok(&gkdem()
            .args(["calibrate", "--quiet", "--backend", "cpu"])
            .args(extra)
            .arg("--out")
            .arg(out)
            .arg(&file)
            .output()
            .expect("calibrate"));
        serde_json::from_slice(&std::fs::read(out.join("calibration.json")).expect("json"))
            .expect("json")
    };
    let local = run(&[], &dir.path().join("local"));
    let slurm = run(&["--slurm"], &dir.path().join("slurm"));
    assert_eq!(local["runs"].as_u64(), Some(12));
    assert_eq!(local["evaluations"], slurm["evaluations"]);
    // Each generation went through Slurm: its folder holds the array's logs.
    for g in 0..3 {
        assert!(
            dir.path().join(format!("slurm/gen_{g:03}/slurm")).is_dir(),
            "generation {g}"
        );
    }
}
