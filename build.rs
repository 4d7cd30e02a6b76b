//! Records the source commit at build time (`GKDEM_COMMIT`, "unknown" when
//! not built from a git checkout) for every run's summary.json.

use std::path::Path;
use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let o = Command::new("git").args(args).output().ok()?;
    o.status
        .success()
        .then(|| String::from_utf8_lossy(&o.stdout).trim().to_string())
}

/// What the binary is built from (watched, and checked for untracked
/// files): the crate's sources, the shaders and the scenario files that
/// `include_str!` embeds.
const SOURCES: [&str; 6] = [
    "build.rs",
    "src",
    "shaders",
    "scenarios/paper",
    "scenarios/studies",
    "Cargo.toml",
];

fn main() {
    // The sources too: an edit after a clean build must make the next build
    // `-dirty` (a directory is scanned whole), or a binary of uncommitted
    // code would claim a clean commit.
    for f in SOURCES.iter().chain(["Cargo.lock"].iter()) {
        println!("cargo:rerun-if-changed={f}");
    }
    for f in [".git/HEAD", ".git/index"] {
        if Path::new(f).exists() {
            println!("cargo:rerun-if-changed={f}");
        }
    }
    let commit = match git(&["rev-parse", "--short=12", "HEAD"]) {
        Some(c) if !c.is_empty() => {
            // Tracked changes anywhere, or an untracked file among the sources
            // (a new module is compiled in before it is committed).
            let tracked = git(&["status", "--porcelain", "--untracked-files=no"]);
            let mut args = vec!["status", "--porcelain", "--"];
            args.extend(SOURCES);
            let sources = git(&args);
            let dirty = [tracked, sources]
                .iter()
                .any(|s| s.as_ref().is_some_and(|s| !s.is_empty()));
            if dirty {
                format!("{c}-dirty")
            } else {
                c
            }
        }
        _ => "unknown".to_string(),
    };
    println!("cargo:rustc-env=GKDEM_COMMIT={commit}");
}
