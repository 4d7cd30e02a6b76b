//! Trustworthy runs (issue 9): every defect found by trying gkdem as a
//! hostile user would, as a regression test, and the corruption and signal
//! campaigns. A run that exits 0 must be a valid run of the scene asked for;
//! anything else is a clear refusal (exit 2, naming the file or key) or a
//! stated failure.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output};
use std::time::{Duration, Instant};

#[path = "common/cli.rs"]
mod common;
use common::{gkdem, resume_cpu as resume, sets, small_specimen, stderr};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn scene(rel: &str) -> PathBuf {
    root().join(rel)
}

const BRITTLE: &str = "scenarios/paper/mastic/reduced_gk_brittle.toml";
const NOTCHED: &str = "scenarios/studies/small_notched_gk_bilinear.toml";
const TWO_PARTICLE: &str = "scenarios/paper/two_particle/gk_bilinear.toml";

fn run_small(out: &Path, extra: &[&str], more: &[&str]) -> Output {
    gkdem()
        .args(["run", "--quiet", "--backend", "cpu", "--out"])
        .arg(out)
        .arg(scene(BRITTLE))
        .args(small_specimen(extra))
        .args(more)
        .output()
        .expect("spawn")
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).expect("summary"))
        .expect("json")
}

fn leftover_temporaries(dir: &Path) -> Vec<String> {
    let mut v = Vec::new();
    for e in walk(dir) {
        let n = e
            .file_name()
            .unwrap_or_default()
            .to_string_lossy()
            .to_string();
        if n.contains("tmp") {
            v.push(n);
        }
    }
    v
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    if let Ok(rd) = std::fs::read_dir(dir) {
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                out.extend(walk(&p));
            }
            out.push(p);
        }
    }
    out
}

// ---------------------------------------------------------------- item 1

/// The reproducers: Δt = 5.9e-7 and 5.7e-7 s on the small notched
/// scene and 5.6e-7 s on the paper's reduced mastic were reported as
/// successes with wrong peaks. With the mean-1.8 mm diameters (issue 13)
/// the small notched specimen is stable up to ~6e-7 s, so its reproducers
/// are now 6.2e-7 and 6.5e-7 s, beyond its real limit: the bound refuses
/// them, and with `allow_unstable_dt` the watchdog fails them with
/// `unstable` in the summary.
#[test]
fn an_unstable_time_step_is_refused_or_fails_never_succeeds() {
    for (file, dt, extra) in [
        (NOTCHED, "6.5e-7 s", "time.end_strain=0.002"),
        (NOTCHED, "6.2e-7 s", "time.end_strain=0.002"),
        (
            "scenarios/paper/mastic/reduced_gk_bilinear.toml",
            "5.6e-7 s",
            "time.end_strain=0.00005",
        ),
    ] {
        let dts = format!("time.dt=\"{dt}\"");
        for cmd in ["check", "run"] {
            let out = tempfile::tempdir().expect("tempdir");
            let mut c = gkdem();
            c.arg(cmd);
            if cmd == "run" {
                c.args(["--quiet", "--backend", "cpu", "--out"])
                    .arg(out.path());
            }
            let o = c
                .arg(scene(file))
                .args(sets(&[&dts, extra, "time.min_steps=1"]))
                .output()
                .expect("spawn");
            assert_eq!(
                o.status.code(),
                Some(2),
                "{cmd} {file} {dt}: {}",
                stderr(&o)
            );
            assert!(stderr(&o).contains("time.dt") && stderr(&o).contains("Δt_c"));
        }
    }
    // The small notched specimen's real limit lies between 5.9e-7 and
    // 6.2e-7 s (5.9e-7 runs to its end; measured with the mean-1.8 mm
    // diameters); its bound Δt_c is 5.0e-7 s.
    for dt in ["6.5e-7 s", "6.2e-7 s"] {
        let out = tempfile::tempdir().expect("tempdir");
        let o = gkdem()
            .args(["run", "--quiet", "--backend", "cpu", "--out"])
            .arg(out.path())
            .arg(scene(NOTCHED))
            .args(sets(&[
                &format!("time.dt=\"{dt}\""),
                "time.end_strain=0.002",
                "time.allow_unstable_dt=true",
            ]))
            .output()
            .expect("spawn");
        assert_eq!(o.status.code(), Some(1), "{dt}: {}", stderr(&o));
        let s = summary(out.path());
        let reason = s["end_reason"].as_str().expect("reason");
        assert!(reason.starts_with("unstable: "), "{dt}: {reason}");
        assert_eq!(s["unstable_dt_allowed"], true);
        assert!(
            s["warnings"].to_string().contains("allow_unstable_dt"),
            "{s}"
        );
    }
}

/// The post-peak stop cannot skip the watchdog: a run stopped early by the
/// stress drop still passes the stability check first (here the drop comes
/// from the blow-up itself, within the first watchdog interval).
#[test]
fn the_post_peak_stop_passes_the_watchdog_first() {
    let out = tempfile::tempdir().expect("tempdir");
    let o = gkdem()
        .args(["run", "--quiet", "--backend", "cpu", "--out"])
        .arg(out.path())
        .arg(scene(NOTCHED))
        .args(sets(&[
            "time.dt=\"6.5e-7 s\"",
            "time.end_strain=0.002",
            "time.allow_unstable_dt=true",
            "dynamics.watchdog_every=100000",
        ]))
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(summary(out.path())["end_reason"]
        .as_str()
        .expect("reason")
        .starts_with("unstable"));
}

// ---------------------------------------------------------------- item 2

/// Make a checkpointed small run in `dir` (interrupted by its step limit).
fn checkpointed(dir: &Path) {
    let o = run_small(
        dir,
        &["time.end_strain=0.01", "time.stop_below_peak_fraction=0.0"],
        &["--checkpoint-every", "300"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
}

/// Truncations, bit flips at several offsets and trailing bytes of a
/// checkpoint (which holds the damage map at the peak too since version
/// 3): every one refused with exit 2 naming the file, and nothing of the
/// run folder changed.
#[test]
fn a_damaged_checkpoint_is_refused_never_used() {
    let base = tempfile::tempdir().expect("tempdir");
    checkpointed(base.path());
    for file in ["checkpoint.bin"] {
        let good = std::fs::read(base.path().join(file)).expect("read");
        let n = good.len();
        let mut damages: Vec<(String, Vec<u8>)> = Vec::new();
        for at in [0, 9, 13, 25, n / 3, n / 2, n - 40, n - 1] {
            let mut b = good.clone();
            b[at] ^= 0x10;
            damages.push((format!("bit flip at byte {at}"), b));
        }
        for cut in [0, 7, 20, n / 2, n - 1] {
            damages.push((format!("truncated to {cut} bytes"), good[..cut].to_vec()));
        }
        let mut longer = good.clone();
        longer.extend_from_slice(b"\0\0\0\0");
        damages.push(("4 trailing bytes".into(), longer));
        let mut tried = 0;
        for (what, bytes) in damages {
            let dir = tempfile::tempdir().expect("tempdir");
            for e in std::fs::read_dir(base.path()).expect("dir").flatten() {
                if e.path().is_file() {
                    std::fs::copy(e.path(), dir.path().join(e.file_name())).expect("copy");
                }
            }
            std::fs::write(dir.path().join(file), &bytes).expect("write");
            let before = std::fs::read(dir.path().join("stress_strain.csv")).expect("csv");
            // A new end, so the (finished) run really reads both files.
            let o = resume(dir.path(), &["--set", "time.end_strain=0.02"]);
            assert_eq!(o.status.code(), Some(2), "{file}, {what}: {}", stderr(&o));
            assert!(stderr(&o).contains(file), "{file}, {what}: {}", stderr(&o));
            assert_eq!(
                std::fs::read(dir.path().join("stress_strain.csv")).expect("csv"),
                before,
                "{file}, {what}: outputs changed"
            );
            tried += 1;
        }
        eprintln!("{file}: {tried} corruptions, all refused with exit 2");
    }
}

/// A damaged specimen cache entry (a wall-contact count flipped, as in the
/// issue; truncations; trailing bytes) is regenerated: the run equals one
/// from a fresh cache, bit for bit, and the entry is whole again.
#[test]
fn a_damaged_specimen_cache_is_regenerated() {
    let work = tempfile::tempdir().expect("tempdir");
    let run = |out: &str| {
        let o = gkdem()
            .current_dir(work.path())
            .args(["run", "--quiet", "--backend", "cpu", "--out", out])
            .arg(scene(BRITTLE))
            .args(small_specimen(&["time.end_strain=0.002"]))
            .output()
            .expect("spawn");
        assert!(o.status.success(), "{}", stderr(&o));
        std::fs::read(work.path().join(out).join("stress_strain.csv")).expect("csv")
    };
    let fresh = run("fresh");
    let cache = work.path().join("out/cache");
    let entry = std::fs::read_dir(&cache)
        .expect("cache")
        .flatten()
        .map(|e| e.path())
        .find(|p| p.extension().is_some_and(|x| x == "gkspec"))
        .expect("a cache entry");
    let good = std::fs::read(&entry).expect("read");
    let n = good.len();
    let mut cases: Vec<(String, Vec<u8>)> = Vec::new();
    for at in [12, 30, n / 2, n - 60, n - 1] {
        let mut b = good.clone();
        b[at] ^= 0x02;
        cases.push((format!("bit flip at {at}"), b));
    }
    cases.push(("truncated".into(), good[..n / 2].to_vec()));
    let mut longer = good.clone();
    longer.push(7);
    cases.push(("trailing byte".into(), longer));
    for (k, (what, bytes)) in cases.into_iter().enumerate() {
        std::fs::write(&entry, &bytes).expect("damage");
        let again = run(&format!("after_{k}"));
        assert_eq!(again, fresh, "{what}: the run differs from a fresh cache");
        // The entry is whole again: the next run takes it from the cache.
        let o = gkdem()
            .current_dir(work.path())
            .args(["specimen", "--out", "check"])
            .arg(scene(BRITTLE))
            .args(small_specimen(&[]))
            .output()
            .expect("spawn");
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(
            String::from_utf8_lossy(&o.stdout).contains("from the cache"),
            "{what}: the regenerated entry was not reused"
        );
    }
}

// ---------------------------------------------------------------- item 3

/// Run A checkpointed into DIR, then run B (another velocity) into DIR
/// without checkpoints: A's checkpoint and snapshots are gone, so a resume
/// cannot replace B's outputs with A continued.
#[test]
fn a_new_run_removes_an_older_runs_checkpoint_and_snapshots() {
    let dir = tempfile::tempdir().expect("tempdir");
    checkpointed(dir.path());
    assert!(dir.path().join("checkpoint.bin").is_file());
    let o = run_small(
        dir.path(),
        &["time.end_strain=0.002", "loading.velocity=\"0.4 m/s\""],
        &[],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!dir.path().join("checkpoint.bin").exists());
    let b_csv = std::fs::read(dir.path().join("stress_strain.csv")).expect("csv");
    let o = resume(dir.path(), &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("no checkpoint.bin"), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(dir.path().join("stress_strain.csv")).expect("csv"),
        b_csv
    );
    // B's snapshots only: every snapshot step is one of B's.
    let s = summary(dir.path());
    assert!((s["velocity_m_per_s"].as_f64().expect("v") - 0.4).abs() < 1e-12);
    let vtk: Vec<PathBuf> = walk(&dir.path().join("vtk"));
    let b_steps = s["steps"].as_u64().expect("steps");
    for p in vtk
        .iter()
        .filter(|p| !p.to_string_lossy().ends_with(".series"))
    {
        let name = p.file_stem().expect("stem").to_string_lossy().to_string();
        let step: u64 = name
            .rsplit('_')
            .next()
            .expect("step")
            .parse()
            .expect("number");
        assert!(
            step < b_steps,
            "{name} is not a snapshot of run B ({b_steps} steps)"
        );
    }
}

// ---------------------------------------------------------------- item 4

/// A finished run resumed without a new end changes nothing; an end already
/// passed is refused with exit 2.
#[test]
fn resuming_a_finished_run_is_a_no_op_and_a_passed_end_is_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let o = run_small(
        dir.path(),
        &["time.end_strain=0.003", "time.stop_below_peak_fraction=0.0"],
        &["--checkpoint-every", "100000"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let snapshot = |d: &Path| -> Vec<(String, Vec<u8>)> {
        let mut v: Vec<_> = walk(d)
            .into_iter()
            .filter(|p| p.is_file() && !p.ends_with(".gkdem.lock"))
            .map(|p| (p.display().to_string(), std::fs::read(&p).expect("read")))
            .collect();
        v.sort();
        v
    };
    let before = snapshot(dir.path());
    for _ in 0..2 {
        let o = gkdem()
            .args(["resume", "--backend", "cpu"])
            .arg(dir.path())
            .output()
            .expect("spawn");
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(stderr(&o).contains("nothing changed"), "{}", stderr(&o));
        assert_eq!(snapshot(dir.path()), before, "a no-op resume changed files");
    }
    let o = resume(dir.path(), &["--set", "time.end_strain=0.001"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("past the requested end"),
        "{}",
        stderr(&o)
    );
    assert_eq!(snapshot(dir.path()), before);
    // A later end continues the run.
    let o = resume(dir.path(), &["--set", "time.end_strain=0.004"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = summary(dir.path());
    // The last step's strain is within one step (1.2e-5) of the end.
    assert!(
        s["final_strain"].as_f64().expect("strain") >= 0.004 - 2e-5,
        "{s}"
    );
}

// ---------------------------------------------------------------- item 5

/// A run leaves no temporary files, and every PNG is whole.
#[test]
fn a_run_leaves_no_temporaries_and_whole_pngs() {
    let dir = tempfile::tempdir().expect("tempdir");
    // Leftovers of a killed process are cleared by the next run.
    std::fs::write(
        dir.path().join(".stress_strain.csv.99999.0.gkdem-tmp"),
        b"x",
    )
    .expect("w");
    std::fs::write(dir.path().join("stress_strain.csv.tmp"), b"x").expect("w");
    // A user's own file is not gkdem's temporary.
    std::fs::write(dir.path().join("notes.tmp"), b"mine").expect("w");
    let o = run_small(dir.path(), &["time.end_strain=0.002"], &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::remove_file(dir.path().join("notes.tmp")).expect("a user's file is kept");
    assert!(
        leftover_temporaries(dir.path()).is_empty(),
        "{:?}",
        leftover_temporaries(dir.path())
    );
    for png in ["stress_strain.png", "damage_map.png"] {
        let b = std::fs::read(dir.path().join(png)).expect("png");
        assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n", "{png}");
        assert_eq!(&b[b.len() - 8..b.len() - 4], b"IEND", "{png} is truncated");
    }
}

/// A write that fails (here the PNG's name is taken by a folder, so its
/// rename fails: the same path as a full disk's failed write) fails the run
/// naming the file, and leaves no temporary behind.
#[test]
fn a_failed_write_names_the_file_and_leaves_no_temporary() {
    let dir = tempfile::tempdir().expect("tempdir");
    let blocker = dir.path().join("stress_strain.png");
    std::fs::create_dir(&blocker).expect("mkdir");
    std::fs::write(blocker.join("keep"), b"x").expect("write");
    let o = gkdem()
        .args(["run", "--quiet", "--out"])
        .arg(dir.path())
        .arg(scene(TWO_PARTICLE))
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("stress_strain.png"), "{}", stderr(&o));
    assert!(
        leftover_temporaries(dir.path()).is_empty(),
        "{:?}",
        leftover_temporaries(dir.path())
    );
}

// ---------------------------------------------------------------- item 6

fn spawn_small(out: &Path, extra: &[&str]) -> Child {
    gkdem()
        .args(["run", "--quiet", "--backend", "cpu", "--out"])
        .arg(out)
        .arg(scene(BRITTLE))
        .args(small_specimen(extra))
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn")
}

/// A second run into a folder in use is refused with exit 2 and the process
/// that holds it; the first run finishes untouched.
#[test]
fn a_second_run_into_a_busy_folder_is_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let first = spawn_small(
        dir.path(),
        &["time.end_strain=0.2", "time.stop_below_peak_fraction=0.0"],
    );
    let lock = dir.path().join(".gkdem.lock");
    let t0 = Instant::now();
    while std::fs::read_to_string(&lock).map_or(true, |s| s.is_empty())
        && t0.elapsed() < Duration::from_secs(30)
    {
        std::thread::sleep(Duration::from_millis(20));
    }
    let o = run_small(dir.path(), &["time.end_strain=0.002"], &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(&format!("process {}", first.id())),
        "{}",
        stderr(&o)
    );
    let o = first.wait_with_output().expect("wait");
    assert!(o.status.success(), "{}", stderr(&o));
    assert!((summary(dir.path())["final_strain"].as_f64().expect("e") - 0.2).abs() < 1e-3);
}

/// Two processes generating the same specimen into an empty cache both
/// succeed with the same result (unique temporaries, then a rename).
#[test]
fn concurrent_cache_generation_is_safe() {
    for trial in 0..6 {
        let work = tempfile::tempdir().expect("tempdir");
        let children: Vec<Child> = (0..2)
            .map(|k| {
                gkdem()
                    .current_dir(work.path())
                    .args(["specimen", "--out", &format!("s{k}")])
                    .arg(scene(NOTCHED))
                    .stderr(std::process::Stdio::piped())
                    .stdout(std::process::Stdio::piped())
                    .spawn()
                    .expect("spawn")
            })
            .collect();
        let mut stats = Vec::new();
        for (k, c) in children.into_iter().enumerate() {
            let o = c.wait_with_output().expect("wait");
            assert!(o.status.success(), "trial {trial}: {}", stderr(&o));
            let mut v: serde_json::Value = serde_json::from_str(
                &std::fs::read_to_string(work.path().join(format!("s{k}/specimen_stats.json")))
                    .expect("stats"),
            )
            .expect("json");
            for t in ["generation_s", "tessellation_s", "from_cache"] {
                if let Some(o) = v.as_object_mut() {
                    o.remove(t);
                }
            }
            stats.push(v);
        }
        assert_eq!(stats[0], stats[1], "trial {trial}");
        assert!(leftover_temporaries(&work.path().join("out/cache")).is_empty());
    }
}

// ---------------------------------------------------------------- item 7

#[test]
fn study_names_cannot_escape_the_output_folder() {
    let work = tempfile::tempdir().expect("tempdir");
    let study = std::fs::read_to_string(scene(
        "scenarios/paper/two_particle/fig09_fracture_energy.toml",
    ))
    .expect("study");
    let line = study
        .lines()
        .find(|l| l.trim_start().starts_with("name"))
        .expect("a name line")
        .to_string();
    for bad in ["../../escape", "/tmp/abs_study", "", "a/b", ".hidden", "  "] {
        let text = study.replacen(&line, &format!("name = {bad:?}"), 1);
        let path = work.path().join("study.toml");
        // The variants name their scenes relative to the study file.
        let text = text.replace(
            "scene = \"",
            &format!(
                "scene = \"{}/",
                scene("scenarios/paper/two_particle").display()
            ),
        );
        std::fs::write(&path, text).expect("write");
        let o = gkdem()
            .current_dir(work.path())
            .args(["study", "--quiet"])
            .arg(&path)
            .output()
            .expect("spawn");
        assert_eq!(o.status.code(), Some(2), "{bad:?}: {}", stderr(&o));
        assert!(stderr(&o).contains("sweep.name"), "{bad:?}: {}", stderr(&o));
    }
    assert!(!Path::new("/tmp/abs_study").exists());
    assert_eq!(
        walk(work.path()).len(),
        1,
        "only the study file: {:?}",
        walk(work.path())
    );
}

// ---------------------------------------------------------------- item 8

fn signal(child: &Child, sig: &str) {
    let st = Command::new("kill")
        .args([&format!("-{sig}"), &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(st.success());
}

/// SIGINT, SIGTERM and SIGHUP each stop a specimen run with a checkpoint
/// and every output (exit 130); the resumed run's CSV equals a straight
/// run's, byte for byte.
#[test]
fn every_signal_checkpoints_and_the_resume_equals_a_straight_run() {
    let extra = ["time.end_strain=0.15", "time.stop_below_peak_fraction=0.0"];
    let straight = tempfile::tempdir().expect("tempdir");
    let o = run_small(straight.path(), &extra, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let want = std::fs::read(straight.path().join("stress_strain.csv")).expect("csv");
    for sig in ["INT", "TERM", "HUP"] {
        let dir = tempfile::tempdir().expect("tempdir");
        let child = spawn_small(dir.path(), &extra);
        let t0 = Instant::now();
        while !dir.path().join("vtk").is_dir() && t0.elapsed() < Duration::from_secs(60) {
            std::thread::sleep(Duration::from_millis(20));
        }
        std::thread::sleep(Duration::from_millis(300));
        signal(&child, sig);
        let o = child.wait_with_output().expect("wait");
        assert_eq!(o.status.code(), Some(130), "SIG{sig}: {}", stderr(&o));
        for f in [
            "checkpoint.bin",
            "stress_strain.csv",
            "summary.json",
            "run.mcap",
        ] {
            assert!(dir.path().join(f).is_file(), "SIG{sig}: {f} missing");
        }
        assert!(summary(dir.path())["end_reason"]
            .as_str()
            .expect("reason")
            .contains("interrupted"));
        let o = resume(dir.path(), &[]);
        assert!(o.status.success(), "SIG{sig}: {}", stderr(&o));
        let got = std::fs::read(dir.path().join("stress_strain.csv")).expect("csv");
        assert!(
            got == want,
            "SIG{sig}: the resumed CSV differs from the straight run's"
        );
    }
}

/// A two-particle run stopped by a signal writes its outputs so far, on
/// the CPU and (where an adapter is) on the GPU.
#[test]
fn a_signal_stops_a_two_particle_run_with_its_outputs() {
    let mut backends = vec!["cpu"];
    if gkdem::gpu::open(gkdem::gpu::Precision::F32).is_ok() {
        backends.push("gpu");
    } else if std::env::var_os("GKDEM_REQUIRE_GPU").is_some() {
        panic!("GKDEM_REQUIRE_GPU is set but there is no GPU adapter");
    }
    for (backend, sig) in backends
        .iter()
        .flat_map(|b| ["INT", "TERM", "HUP"].map(|s| (*b, s)))
    {
        let dir = tempfile::tempdir().expect("tempdir");
        // 4.5e8 steps: seconds of work, so the signal lands mid-run.
        let child = gkdem()
            .args(["run", "--quiet", "--backend", backend, "--out"])
            .arg(dir.path())
            .arg(scene(TWO_PARTICLE))
            .args(sets(&["time.dt=\"2e-8 s\""]))
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("spawn");
        // The GPU needs its adapter (and the handler) up first.
        let settle = if backend == "gpu" { 2500 } else { 600 };
        std::thread::sleep(Duration::from_millis(settle));
        signal(&child, sig);
        let o = child.wait_with_output().expect("wait");
        assert_eq!(
            o.status.code(),
            Some(130),
            "{backend} SIG{sig}: {}",
            stderr(&o)
        );
        let csv = std::fs::read_to_string(dir.path().join("stress_strain.csv")).expect("csv");
        assert!(csv.lines().count() > 2, "{backend} SIG{sig}: {csv}");
        assert!(summary(dir.path())["end_reason"]
            .as_str()
            .expect("reason")
            .contains("interrupted"));
    }
}

// ---------------------------------------------------------------- items 9–11

fn check(file: &Path, set: &[&str]) -> Output {
    gkdem()
        .arg("check")
        .arg(file)
        .args(sets(set))
        .output()
        .expect("spawn")
}

/// Resource bombs and values that never finish: refused by `check` and by
/// `run` alike, with exit 2 and the key named.
#[test]
fn resource_bombs_and_endless_runs_are_refused_by_check_and_run() {
    let tp = scene(TWO_PARTICLE);
    let cases: Vec<(PathBuf, Vec<&str>, &str)> = vec![
        (
            tp.clone(),
            vec!["time.end_strain=1e6", "output.sample_every=1"],
            "time.dt",
        ),
        (
            tp.clone(),
            vec![
                "time.end_strain=100",
                "output.sample_every=1",
                "time.max_steps=1e12",
            ],
            "output.sample_every",
        ),
        (
            scene(BRITTLE),
            vec![
                "specimen.width=\"1.6 m\"",
                "specimen.height=\"1.6 m\"",
                "specimen.thickness=\"1.6 m\"",
            ],
            "specimen",
        ),
        // 2e-33 m is no particle size (the plausible ranges refuse it at
        // its key); 2 µm is one, but 7e10 of them do not fit.
        (
            scene("scenarios/verify/lattice_affine.toml"),
            vec!["specimen.lattice_spacing=\"2e-30 mm\""],
            "specimen.lattice_spacing",
        ),
        (
            scene("scenarios/verify/lattice_affine.toml"),
            vec!["specimen.lattice_spacing=\"2e-3 mm\""],
            "specimen",
        ),
        (tp.clone(), vec!["time.dt=\"5.69e-300 s\""], "time.dt"),
        (
            tp.clone(),
            vec!["loading.velocity=\"2e-300 m/s\""],
            "time.dt",
        ),
        (tp.clone(), vec!["time.dt=5e-324"], "time.dt"),
        (tp.clone(), vec!["loading.velocity=4.5e101"], "time.dt"),
        (tp.clone(), vec!["time.dt=\"1 s\""], "time.dt"),
        (
            scene(NOTCHED),
            vec!["output.snapshot_every=1", "time.end_strain=1.0"],
            "output.snapshot_every",
        ),
        (scene(BRITTLE), vec!["time.dt=\"1e-6 s\""], "time.dt"),
    ];
    for (file, set, key) in cases {
        let o = check(&file, &set);
        assert_eq!(o.status.code(), Some(2), "check {set:?}: {}", stderr(&o));
        assert!(
            stderr(&o).contains(&format!("`{key}`")),
            "check {set:?}: {}",
            stderr(&o)
        );
        let out = tempfile::tempdir().expect("tempdir");
        let o = gkdem()
            .args(["run", "--quiet", "--backend", "cpu", "--out"])
            .arg(out.path())
            .arg(&file)
            .args(sets(&set))
            .output()
            .expect("spawn");
        assert_eq!(o.status.code(), Some(2), "run {set:?}: {}", stderr(&o));
        assert!(
            stderr(&o).contains(&format!("`{key}`")),
            "run {set:?}: {}",
            stderr(&o)
        );
    }
    // --max-memory lowers the limit below a scene that fits the machine.
    let o = gkdem()
        .args(["check", "--max-memory", "0.001"])
        .arg(scene(BRITTLE))
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("GiB"), "{}", stderr(&o));
    for threads in ["5000", "lots", "-1"] {
        let o = gkdem()
            .env("RAYON_NUM_THREADS", threads)
            .arg("check")
            .arg(&tp)
            .output()
            .expect("spawn");
        assert_eq!(o.status.code(), Some(2), "{threads}: {}", stderr(&o));
        assert!(stderr(&o).contains("RAYON_NUM_THREADS"));
    }
}

/// Missing files, folders and non-UTF-8 files exit 2 with one clean line;
/// a very long value is shown shortened.
#[test]
fn bad_paths_and_long_values_give_one_clean_message() {
    let work = tempfile::tempdir().expect("tempdir");
    let binary = work.path().join("binary.toml");
    std::fs::write(&binary, b"[scene]\nname = \"\xff\xfe\"\n").expect("write");
    for (path, want) in [
        (work.path().join("missing.toml"), "no such file"),
        (work.path().to_path_buf(), "is a folder"),
        (binary, "not UTF-8"),
    ] {
        for cmd in [
            vec!["check"],
            vec!["run", "--quiet"],
            vec!["specimen"],
            vec!["study"],
        ] {
            let o = gkdem().args(&cmd).arg(&path).output().expect("spawn");
            let err = stderr(&o);
            assert_eq!(
                o.status.code(),
                Some(2),
                "{cmd:?} {}: {err}",
                path.display()
            );
            assert!(err.contains(want), "{cmd:?}: {err}");
            assert_eq!(err.trim_end().lines().count(), 1, "{cmd:?}: {err}");
            assert!(!err.contains("os error"), "{cmd:?}: {err}");
        }
    }
    let long = "x".repeat(5000);
    let o = check(
        &scene(TWO_PARTICLE),
        &[&format!("loading.velocity=\"{long} m/s\"")],
    );
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert!(err.len() < 1000, "{} characters: {err}", err.len());
    assert!(err.contains("characters"), "{err}");
}

/// On a really full disk (a small tmpfs, where this machine allows mounting
/// one): whatever fails, nothing is left half-written or behind.
#[test]
fn a_full_disk_leaves_no_truncated_outputs_or_temporaries() {
    let mnt = tempfile::tempdir().expect("tempdir");
    for size in ["60k", "140k", "200k", "260k", "400k"] {
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(mnt.path())
            .stderr(std::process::Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        if !ok {
            eprintln!("skipped: cannot mount a tmpfs here");
            return;
        }
        let out = mnt.path().join("run");
        let o = gkdem()
            .args(["run", "--quiet", "--out"])
            .arg(&out)
            .arg(scene(TWO_PARTICLE))
            .output()
            .expect("spawn");
        let left = leftover_temporaries(&out);
        let pngs: Vec<Vec<u8>> = ["stress_strain.png"]
            .iter()
            .filter_map(|p| std::fs::read(out.join(p)).ok())
            .collect();
        let csv = std::fs::read_to_string(out.join("stress_strain.csv")).ok();
        let _ = Command::new("umount").arg(mnt.path()).status();
        eprintln!(
            "disk {size}: exit {:?}: {}",
            o.status.code(),
            stderr(&o).trim()
        );
        assert!(left.is_empty(), "{size}: {left:?}");
        for b in pngs {
            assert_eq!(
                &b[b.len() - 8..b.len() - 4],
                b"IEND",
                "{size}: truncated PNG"
            );
        }
        if let Some(csv) = csv {
            assert!(csv.ends_with('\n'), "{size}: truncated CSV");
        }
        if o.status.success() {
            assert!(stderr(&o).is_empty());
        } else {
            assert!(
                stderr(&o).contains("No space left"),
                "{size}: {}",
                stderr(&o)
            );
        }
    }
}
