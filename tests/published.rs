//! The published results can be rebuilt from git (issue 40, item 1): a
//! walk over `docs/results/` that fails on a run folder without its
//! `summary.json`, on a summary of uncommitted code, and on a `RESULTS.md`
//! that the published files do not regenerate (so every figure in it comes
//! from a published file, or from the paper's own numbers in the case
//! table); and the guard that makes `--publish` refuse a dirty tree.

use std::path::{Path, PathBuf};
use std::process::Command;

fn gkdem() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gkdem"))
}

use gkdem::study::publish_guard::BUILD_COMMIT;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Published cases still carrying the `-dirty` commit of the runs made
/// before the publish guard existed, to be republished from a clean
/// commit (hours of runs each). The list may only shrink: the walk fails on
/// a dirty case not listed here and on a listed case that is clean now.
const AWAITING_REPUBLICATION: &[&str] = &[
    "case3",
    "full_gk_bilinear_16dt",
    "reduced_gk_bilinear",
    "reduced_gk_bilinear_fast",
];

fn published_folders() -> Vec<PathBuf> {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(root().join("docs/results"))
        .expect("docs/results")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.is_dir())
        .collect();
    dirs.sort();
    dirs
}

#[test]
fn every_published_run_names_the_clean_commit_that_made_it() {
    let mut problems = Vec::new();
    let mut dirty = Vec::new();
    let mut runs = 0;
    for dir in published_folders() {
        let id = dir.file_name().unwrap().to_string_lossy().into_owned();
        if dir.join("sweep.json").exists() {
            // A study publishes its collected table, not its variants.
            if !dir.join("results.csv").exists() {
                problems.push(format!("{id}: a study without results.csv"));
            }
            continue;
        }
        let summary = match std::fs::read_to_string(dir.join("summary.json")) {
            Ok(s) => s,
            Err(_) => {
                problems.push(format!("{id}: no summary.json"));
                continue;
            }
        };
        runs += 1;
        let v: serde_json::Value = match serde_json::from_str(&summary) {
            Ok(v) => v,
            Err(e) => {
                problems.push(format!("{id}: summary.json does not parse: {e}"));
                continue;
            }
        };
        let commit = v["provenance"]["source_commit"]
            .as_str()
            .or_else(|| v["source_commit"].as_str())
            .unwrap_or("");
        if commit.is_empty() || commit == "unknown" {
            problems.push(format!("{id}: no source commit in summary.json"));
        } else if commit.ends_with("-dirty") {
            dirty.push(id.clone());
            if !AWAITING_REPUBLICATION.contains(&id.as_str()) {
                problems.push(format!("{id}: published from uncommitted code ({commit})"));
            }
        }
        for f in ["scene.resolved.toml", "stress_strain.csv"] {
            if !dir.join(f).exists() {
                problems.push(format!("{id}: no {f}"));
            }
        }
    }
    for id in AWAITING_REPUBLICATION {
        if !dirty.iter().any(|d| d == id) {
            problems.push(format!(
                "{id}: republished clean (or gone): take it off AWAITING_REPUBLICATION"
            ));
        }
    }
    assert!(runs > 40, "only {runs} published runs found");
    assert!(
        problems.is_empty(),
        "docs/results:\n  {}",
        problems.join("\n  ")
    );
}

#[test]
fn results_md_is_what_the_published_files_regenerate() {
    // Regenerated into a copy from the published files alone (no run
    // folders): any figure typed into RESULTS.md by hand, or left from
    // files no longer published, makes the two differ.
    let tmp = tempfile::tempdir().expect("tempdir");
    let copy = tmp.path().join("docs");
    let results = copy.join("results");
    for dir in published_folders() {
        let to = results.join(dir.file_name().unwrap());
        std::fs::create_dir_all(&to).expect("mkdir");
        for e in std::fs::read_dir(&dir).expect("read") {
            let p = e.expect("entry").path();
            if p.is_file() {
                std::fs::copy(&p, to.join(p.file_name().unwrap())).expect("copy");
            }
        }
    }
    let o = gkdem()
        .args([
            "reproduce",
            "--report-only",
            "--quiet",
            "--allow-dirty",
            "--scenarios",
        ])
        .arg(root().join("scenarios"))
        .arg("--out")
        .arg(tmp.path().join("no_runs"))
        .arg("--publish")
        .arg(&copy)
        .output()
        .expect("spawn gkdem");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let committed = std::fs::read_to_string(root().join("docs/RESULTS.md")).expect("RESULTS.md");
    let again = std::fs::read_to_string(copy.join("RESULTS.md")).expect("regenerated");
    if committed != again {
        let first = committed
            .lines()
            .zip(again.lines())
            .enumerate()
            .find(|(_, (a, b))| a != b)
            .map(|(i, (a, b))| format!("line {}:\n  committed:   {a}\n  regenerated: {b}", i + 1))
            .unwrap_or_else(|| "one is longer".into());
        panic!("docs/RESULTS.md is not what docs/results/ regenerates; {first}");
    }
}

/// A temporary git work tree with `docs/RESULTS.md` committed: (its
/// temporary folder, the tree).
fn committed_repo() -> (tempfile::TempDir, PathBuf) {
    let tmp = tempfile::tempdir().expect("tempdir");
    let repo = tmp.path().join("repo");
    std::fs::create_dir_all(repo.join("docs")).expect("mkdir");
    let git = |args: &[&str]| {
        let o = Command::new("git")
            .arg("-C")
            .arg(&repo)
            .args([
                "-c",
                "user.name=t",
                "-c",
                "user.email=t@t",
                "-c",
                "commit.gpgsign=false",
            ])
            .args(args)
            .output()
            .expect("git");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "git {args:?}: {err}");
    };
    git(&["init", "-q"]);
    std::fs::write(repo.join("docs/RESULTS.md"), "before\n").expect("write");
    git(&["add", "."]);
    git(&["commit", "-q", "-m", "start"]);
    (tmp, repo)
}

#[test]
fn publish_refuses_a_work_tree_with_uncommitted_changes() {
    let (tmp, repo) = committed_repo();
    std::fs::write(repo.join("docs/RESULTS.md"), "edited by hand\n").expect("write");
    let o = gkdem()
        .args(["reproduce", "--report-only", "--quiet", "--scenarios"])
        .arg(root().join("scenarios"))
        .arg("--out")
        .arg(tmp.path().join("no_runs"))
        .arg("--publish")
        .arg(repo.join("docs"))
        .output()
        .expect("spawn gkdem");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--publish") && err.contains("uncommitted"),
        "{err}"
    );
    // Nothing was published over the edited file.
    let kept = std::fs::read_to_string(repo.join("docs/RESULTS.md")).expect("read");
    assert_eq!(kept, "edited by hand\n");
}

#[test]
fn a_clean_build_publishes_into_a_clean_tree_and_its_own_publications_do_not_stop_it() {
    // The guard looks once, before the first case: the cases' publications
    // make the tree dirty until they are committed, and a check after each
    // refused the second case and the final report (found in review).
    let (tmp, repo) = committed_repo();
    let o = gkdem()
        .args([
            "reproduce",
            "two_particle",
            "--backend",
            "cpu",
            "--quiet",
            "--scenarios",
        ])
        .arg(root().join("scenarios"))
        .arg("--out")
        .arg(tmp.path().join("runs"))
        .arg("--publish")
        .arg(repo.join("docs"))
        .output()
        .expect("spawn gkdem");
    let err = String::from_utf8_lossy(&o.stderr);
    if BUILD_COMMIT.ends_with("-dirty") {
        // An edited checkout's test build: refused before anything runs.
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains("built from uncommitted code"), "{err}");
        assert!(!repo.join("docs/results").exists());
        return;
    }
    assert!(o.status.success(), "{err}");
    let published: Vec<_> = std::fs::read_dir(repo.join("docs/results"))
        .expect("results")
        .collect();
    assert!(published.len() > 1, "{} cases published", published.len());
    let report = std::fs::read_to_string(repo.join("docs/RESULTS.md")).expect("report");
    assert_ne!(report, "before\n", "the report was not rewritten");
}
