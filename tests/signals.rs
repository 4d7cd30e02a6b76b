//! A signal at any moment of a run's life — parsing, packing, tessellation,
//! building, stepping, writing — ends it with exit 130, leaving either a
//! checkpoint that resumes to the uninterrupted run's curve byte for byte,
//! or (before the folder became the run's) nothing of the run at all. The
//! same for a sweep in progress: the rerun continues it to the same curves.

use std::path::Path;
use std::process::{Child, Command};
use std::time::{Duration, Instant};

#[path = "common/cli.rs"]
mod common;
use common::{checkpointed_cpu_run, gkdem, resume_cpu, sets, stderr};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

const NOTCHED: &str = "scenarios/studies/small_notched_gk_bilinear.toml";

/// Short enough for a test (a few thousand steps), long enough that the
/// stepping is most of the run's life.
const SHORT: [&str; 2] = ["time.end_strain=0.002", "loading.velocity=\"0.2 m/s\""];

/// The run of the trials, into `out` with a cold specimen cache in `cache`
/// (so the set-up includes the packing and the tessellation).
fn spawn_run(out: &Path, cache: &Path) -> Child {
    checkpointed_cpu_run(&root().join(NOTCHED), out, cache, 500)
        .args(sets(&SHORT))
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn")
}

/// Wait until `child` catches SIGTERM (`SigCgt` in /proc): the moment its
/// `main` has installed the handler. A signal before that (the process's
/// first milliseconds: loading, the runtime's start) has the default action
/// and ends it by the signal, before any work of the run has begun.
fn wait_for_handler(child: &Child) {
    let status = format!("/proc/{}/status", child.id());
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(10) {
        let caught = std::fs::read_to_string(&status).ok().and_then(|s| {
            let line = s.lines().find(|l| l.starts_with("SigCgt:"))?.to_string();
            u64::from_str_radix(line.trim_start_matches("SigCgt:").trim(), 16).ok()
        });
        // SIGTERM is signal 15: bit 14 of the mask.
        if caught.is_some_and(|m| m & (1 << 14) != 0) {
            return;
        }
        std::thread::sleep(Duration::from_micros(200));
    }
}

fn term(child: &Child) {
    let st = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(st.success());
}

/// SIGTERM at moments spread over a whole run's life (set-up included,
/// from the moment the handler is in to past the run's end): every trial ends in exit 130 (or 0 when the
/// run had ended before the signal), with a checkpoint that resumes to the
/// straight run's curve, or with nothing of the run kept.
#[test]
fn a_term_at_any_moment_ends_in_130_with_a_resumable_state_or_nothing_kept() {
    let base = tempfile::tempdir().expect("tempdir");
    let straight_dir = base.path().join("straight");
    let t0 = Instant::now();
    let o = spawn_run(&straight_dir, &base.path().join("cache0"))
        .wait_with_output()
        .expect("wait");
    assert!(o.status.success(), "{}", stderr(&o));
    let life = t0.elapsed().as_secs_f64();
    let straight = std::fs::read(straight_dir.join("stress_strain.csv")).expect("csv");
    // Early moments (parsing, packing, tessellation), then fractions of the
    // run's life to 10 % past it. The life is re-measured by every trial
    // that ends before its signal (a loaded machine makes the first
    // measurement long), so the later signals land in the stepping.
    let early = [0.0, 0.002, 0.01, 0.03, 0.08];
    let n = 9;
    let fractions: Vec<f64> = (0..n).map(|k| 1.1 * (k as f64 + 0.5) / n as f64).collect();
    let (mut nothing_kept, mut resumed, mut ended_first, mut finished_at_signal) = (0, 0, 0, 0);
    let mut life = life;
    let mut trials = 0;
    for k in 0..early.len() + 2 * n {
        let d = match k {
            k if k < early.len() => early[k],
            k => life * fractions[(k - early.len()) % n],
        };
        // Enough trials in the stepping: stop once the plan and 3 resumes are done.
        if k >= early.len() + n && resumed >= 3 {
            break;
        }
        trials += 1;
        let dir = base.path().join(format!("t{k}"));
        let cache = base.path().join(format!("cache{}", k + 1));
        let t = Instant::now();
        let mut child = spawn_run(&dir, &cache);
        wait_for_handler(&child);
        std::thread::sleep(Duration::from_secs_f64(d));
        let before = child.try_wait().expect("try_wait");
        if before.is_none() {
            term(&child);
        }
        let o = child.wait_with_output().expect("wait");
        let what = format!("trial {k} (TERM at {d:.3} s, life {life:.2} s)");
        if before.is_some() {
            assert!(
                o.status.success(),
                "{what}: ended before the signal: {}",
                stderr(&o)
            );
            life = life.min(t.elapsed().as_secs_f64());
            ended_first += 1;
            continue;
        }
        assert_eq!(o.status.code(), Some(130), "{what}: {}", stderr(&o));
        if dir.join("checkpoint.bin").is_file() {
            let r = resume_cpu(&dir, &[]);
            assert!(r.status.success(), "{what}: resume: {}", stderr(&r));
            if stderr(&o).contains("as the command finished") {
                finished_at_signal += 1;
            } else {
                resumed += 1;
            }
            assert_eq!(
                std::fs::read(dir.join("stress_strain.csv")).expect("csv"),
                straight,
                "{what}: the resumed curve differs from the straight run's"
            );
        } else {
            assert!(
                stderr(&o).contains("nothing of this run was kept"),
                "{what}: exit 130 without a checkpoint must say nothing was kept: {}",
                stderr(&o)
            );
            assert!(
                !dir.join("summary.json").exists(),
                "{what}: a summary without a checkpoint"
            );
            nothing_kept += 1;
        }
        assert!(
            !dir.join(".gkdem.lock").exists(),
            "{what}: the lock file stayed"
        );
    }
    eprintln!(
        "{trials} trials over a {life:.2} s run: {nothing_kept} stopped in set-up with nothing kept, \
         {resumed} resumed to the straight curve, {finished_at_signal} finished as the signal came, \
         {ended_first} ended before the signal"
    );
    assert!(
        nothing_kept >= 1 && resumed >= 3,
        "the trials must hit the set-up and the stepping"
    );
}

/// A sweep stopped by TERM ends with exit 130; running it again finishes
/// it, and every variant's curve equals the uninterrupted sweep's.
#[test]
fn an_interrupted_sweep_continues_to_the_same_curves() {
    let base = tempfile::tempdir().expect("tempdir");
    let sweep = base.path().join("sweep.toml");
    std::fs::write(
        &sweep,
        format!(
            "[sweep]\nname = \"sig_sweep\"\nscene = \"{}\"\n\
             [sweep.grid]\n\"contacts.mastic_mastic.tensile_strength\" = [\"5.0 MPa\", \"6.12 MPa\", \"7.0 MPa\", \"8.0 MPa\"]\n",
            root().join(NOTCHED).display()
        ),
    )
    .expect("write");
    let run = |out: &Path| {
        gkdem()
            .args([
                "sweep",
                "--quiet",
                "--backend",
                "cpu",
                "--checkpoint-every",
                "500",
                "--out",
            ])
            .arg(out)
            .arg(&sweep)
            .args(sets(&SHORT))
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("spawn")
    };
    let straight = base.path().join("straight");
    let t0 = Instant::now();
    let o = run(&straight).wait_with_output().expect("wait");
    assert!(o.status.success(), "{}", stderr(&o));
    let life = t0.elapsed().as_secs_f64();
    let cut = base.path().join("cut");
    let child = run(&cut);
    std::thread::sleep(Duration::from_secs_f64(life * 0.4));
    term(&child);
    let o = child.wait_with_output().expect("wait");
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    let o = run(&cut).wait_with_output().expect("wait");
    assert!(o.status.success(), "{}", stderr(&o));
    let mut variants = 0;
    for e in std::fs::read_dir(&straight).expect("dir").flatten() {
        let csv = e.path().join("stress_strain.csv");
        if !csv.is_file() {
            continue;
        }
        let other = cut.join(e.file_name()).join("stress_strain.csv");
        assert_eq!(
            std::fs::read(&csv).expect("csv"),
            std::fs::read(&other).expect("csv of the continued sweep"),
            "{:?}",
            e.file_name()
        );
        variants += 1;
    }
    assert_eq!(variants, 4);
}
