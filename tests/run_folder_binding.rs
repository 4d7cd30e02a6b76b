//! A run folder's files belong to one run, and hostile input gets a clear
//! refusal (the second round of trying gkdem as a hostile user would):
//! a checkpoint copied from a run with other physics, or a hand-edited
//! resolved scene, is refused; overrides survive a resume; no lock file
//! stays; unbounded reads, endless key paths, a precision the backend cannot
//! give and a watchdog set out of reach are each refused or caught.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

#[path = "common/cli.rs"]
mod common;
use common::{checkpointed_cpu_run, gkdem, resume_cpu, sets, stderr};

fn scene(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

const NOTCHED: &str = "scenarios/studies/small_notched_gk_bilinear.toml";
const TWO_PARTICLE: &str = "scenarios/paper/two_particle/gk_bilinear.toml";

/// A short checkpointed run of the small notched scene with `extra` overrides.
fn run(out: &Path, cache: &Path, extra: &[&str]) -> Output {
    let mut set = vec!["time.end_strain=0.0008", "loading.velocity=\"0.2 m/s\""];
    set.extend_from_slice(extra);
    checkpointed_cpu_run(&scene(NOTCHED), out, cache, 400)
        .args(sets(&set))
        .output()
        .expect("spawn")
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).expect("summary"))
        .expect("json")
}

/// The reproducers: a checkpoint of the same specimen with other
/// physics (σ_t = 5 MPa; Δt = 3e-7 s) copied into another run's folder, and
/// a hand-edited `scene.resolved.toml`, are refused with exit 2 naming the
/// file, and nothing in the folder changes. A finished run's overrides are
/// kept in `summary.json` across a resume, with the resume's added, and no
/// `.gkdem.lock` stays behind.
#[test]
fn a_checkpoint_resumes_only_in_its_own_run_folder() {
    let base = tempfile::tempdir().expect("tempdir");
    let cache = base.path().join("cache");
    let a = base.path().join("a");
    let o = run(&a, &cache, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        !a.join(".gkdem.lock").exists(),
        "a finished run leaves no lock file"
    );
    for (name, other) in [
        ("sigma", "contacts.mastic_mastic.tensile_strength=\"5 MPa\""),
        ("dt", "time.dt=\"3e-7 s\""),
    ] {
        let b = base.path().join(name);
        let o = run(&b, &cache, &[other]);
        assert!(o.status.success(), "{}", stderr(&o));
        let target = base.path().join(format!("a_with_{name}"));
        std::fs::create_dir_all(&target).expect("mkdir");
        for e in std::fs::read_dir(&a).expect("dir").flatten() {
            if e.path().is_file() {
                std::fs::copy(e.path(), target.join(e.file_name())).expect("copy");
            }
        }
        std::fs::copy(b.join("checkpoint.bin"), target.join("checkpoint.bin")).expect("copy");
        let before = std::fs::read(target.join("summary.json")).expect("summary");
        let o = resume_cpu(&target, &["--set", "time.end_strain=0.0012"]);
        assert_eq!(o.status.code(), Some(2), "{name}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("scene.resolved.toml") && stderr(&o).contains("two runs"),
            "{name}: {}",
            stderr(&o)
        );
        assert_eq!(
            std::fs::read(target.join("summary.json")).expect("summary"),
            before
        );
    }
    // A hand edit of the resolved scene: refused, the folder untouched.
    let edited = base.path().join("edited");
    let o = run(&edited, &cache, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let path = edited.join("scene.resolved.toml");
    let text = std::fs::read_to_string(&path).expect("resolved");
    assert!(text.contains("tensile_strength"), "{text}");
    std::fs::write(
        &path,
        text.replacen("tensile_strength", "tensile_strength ", 1),
    )
    .expect("w");
    let o = resume_cpu(&edited, &["--set", "time.end_strain=0.0012"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("edited by hand"), "{}", stderr(&o));
    // Its own checkpoint resumes; the overrides of both segments are kept.
    let o = resume_cpu(&a, &["--set", "time.end_strain=0.0012"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let overrides: Vec<String> = summary(&a)["overrides"]
        .as_array()
        .expect("overrides")
        .iter()
        .map(|v| v.as_str().expect("text").to_string())
        .collect();
    assert_eq!(
        overrides,
        [
            "time.end_strain=0.0008",
            "loading.velocity=\"0.2 m/s\"",
            "time.end_strain=0.0012"
        ],
        "the run's overrides, then the resume's"
    );
    assert!(!a.join(".gkdem.lock").exists());
    assert!(
        !a.join("damage_at_peak.bin").exists(),
        "the map is inside the checkpoint"
    );
}

/// `gkdem check /dev/zero` and a FIFO are refused at once with exit 2 (the
/// first grew to 6 GB in 5 s, the second would wait for a writer forever).
#[test]
fn devices_and_fifos_are_refused_unread() {
    let o = gkdem()
        .args(["check", "/dev/zero"])
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("not a regular file"), "{}", stderr(&o));
    let dir = tempfile::tempdir().expect("tempdir");
    let fifo = dir.path().join("scene.toml");
    let st = Command::new("mkfifo").arg(&fifo).status().expect("mkfifo");
    assert!(st.success());
    let o = gkdem().arg("check").arg(&fifo).output().expect("spawn");
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("not a regular file"), "{}", stderr(&o));
}

/// A 10,000-segment `--set` key overflowed the stack (exit 134) in `check`
/// and `run`; so would the same key, a 10,000-deep array or inline table
/// in a scene file. Each is refused with exit 2.
#[test]
fn endless_key_paths_and_nesting_are_refused() {
    let deep = vec!["a"; 10_000].join(".");
    for cmd in ["check", "run"] {
        let o = gkdem()
            .arg(cmd)
            .arg(scene(TWO_PARTICLE))
            .args(["--set", &format!("{deep}=1")])
            .output()
            .expect("spawn");
        assert_eq!(o.status.code(), Some(2), "{cmd}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("at most 32 deep"),
            "{cmd}: {}",
            stderr(&o)
        );
        assert!(
            stderr(&o).len() < 2000,
            "the key is shortened in the message"
        );
    }
    let dir = tempfile::tempdir().expect("tempdir");
    for (name, text) in [
        ("dotted", format!("{deep} = 1\n")),
        ("header", format!("[{deep}]\n")),
        (
            "array",
            format!("x = {}{}\n", "[".repeat(10_000), "]".repeat(10_000)),
        ),
        (
            "inline",
            format!("x = {}1{}\n", "{a = ".repeat(10_000), "}".repeat(10_000)),
        ),
    ] {
        let p = dir.path().join(format!("{name}.toml"));
        std::fs::write(&p, text).expect("write");
        let o = gkdem().arg("check").arg(&p).output().expect("spawn");
        assert_eq!(o.status.code(), Some(2), "{name}: {}", stderr(&o));
    }
}

/// `--backend cpu --precision f32` (or `mixed`) ran f64 without a word:
/// refused with exit 2 before any work, by `run` and by `resume`.
#[test]
fn a_precision_the_cpu_cannot_give_is_refused() {
    for p in ["f32", "mixed"] {
        let dir = tempfile::tempdir().expect("tempdir");
        let o = gkdem()
            .args([
                "run",
                "--quiet",
                "--backend",
                "cpu",
                "--precision",
                p,
                "--out",
            ])
            .arg(dir.path())
            .arg(scene(NOTCHED))
            .output()
            .expect("spawn");
        assert_eq!(o.status.code(), Some(2), "{p}: {}", stderr(&o));
        assert!(stderr(&o).contains("runs f64 only"), "{p}: {}", stderr(&o));
        assert!(
            !dir.path().join("scene.resolved.toml").exists(),
            "{p}: nothing written"
        );
    }
}

/// With the Δt bound lifted and the watchdog set beyond the run, a run at
/// 1.23 Δt_c exited 0 with a blown-up peak; every sample is judged too, so
/// it fails as unstable (exit 1, `unstable` in the summary).
#[test]
fn a_watchdog_set_out_of_reach_still_catches_a_blow_up() {
    let dir = tempfile::tempdir().expect("tempdir");
    // Δt_c of the small notched specimen is 5.016e-7 s.
    let o = gkdem()
        .args(["run", "--quiet", "--backend", "cpu", "--out"])
        .arg(dir.path())
        .arg(scene(NOTCHED))
        .args(sets(&[
            "time.dt=\"6.17e-7 s\"",
            "time.allow_unstable_dt=true",
            "dynamics.watchdog_every=1000000",
            "time.end_strain=0.008",
        ]))
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let reason = summary(dir.path())["end_reason"]
        .as_str()
        .expect("reason")
        .to_string();
    assert!(reason.starts_with("unstable"), "{reason}");
}

/// "Δt = 2.2147e-7 s exceeds Δt_c = 2.2147e-7 s": the refusal prints as
/// many digits as it takes to tell the two apart.
#[test]
fn a_refusal_prints_the_digits_that_tell_its_numbers_apart() {
    use gkdem::run::specimen::distinct;
    let (a, b) = distinct(2.214_700_1e-7, 2.214_7e-7);
    assert_ne!(a, b);
    assert_eq!((a.as_str(), b.as_str()), ("2.2147001e-7", "2.2147000e-7"));
    assert_eq!(distinct(6.2e-7, 5.016e-7).0, "6.2000e-7");
}

/// `gkdem specimen` wrote its report into a folder a run holds: refused
/// with exit 2 and the process that holds it.
#[test]
fn the_specimen_report_waits_for_no_run_and_refuses_a_busy_folder() {
    let dir = tempfile::tempdir().expect("tempdir");
    let lock = gkdem::io::DirLock::acquire(dir.path()).expect("lock");
    let o = gkdem()
        .args(["specimen", "--quiet", "--out"])
        .arg(dir.path())
        .arg(scene(NOTCHED))
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("another gkdem run"), "{}", stderr(&o));
    drop(lock);
    assert!(!dir.path().join(".gkdem.lock").exists());
}
