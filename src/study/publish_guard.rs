//! Published results are rebuildable by construction: `gkdem reproduce
//! --publish` refuses a binary built from uncommitted code and a publish
//! folder inside a work tree with uncommitted changes, so every published
//! `summary.json` names a commit that rebuilds it (issue 40, item 1).

use std::path::Path;
use std::process::Command;

use crate::error::{Error, Result};

/// The commit this binary was built from (`-dirty` with uncommitted
/// changes, `unknown` outside a git checkout), as `build.rs` recorded it.
pub const BUILD_COMMIT: &str = env!("GKDEM_COMMIT");

/// Why a publication from a binary of `commit` into a tree whose
/// `git status --porcelain --untracked-files=no` is `tree_status` (`None`
/// when the publish folder is not inside a git work tree) would not be
/// rebuildable; `None` when it would be.
pub fn refusal(commit: &str, tree_status: Option<&str>) -> Option<String> {
    if commit.ends_with("-dirty") {
        return Some(format!(
            "this gkdem was built from uncommitted code ({commit}): commit, rebuild \
             (`cargo build --release`) and publish with that binary"
        ));
    }
    if commit == "unknown" || commit.is_empty() {
        return Some(
            "this gkdem was not built from a git checkout, so no commit would rebuild what it publishes"
                .into(),
        );
    }
    // Porcelain lines are `XY path`: the paths, a few of them.
    let changed: Vec<&str> = tree_status
        .unwrap_or("")
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.get(3..).unwrap_or(l).trim())
        .collect();
    if changed.is_empty() {
        return None;
    }
    Some(format!(
        "the publish folder's work tree has uncommitted changes ({}{}): commit or stash them first",
        changed[..changed.len().min(5)].join(", "),
        if changed.len() > 5 { ", …" } else { "" }
    ))
}

/// `git status` of the work tree holding `dir` (or its nearest existing
/// parent); `None` outside a work tree or without git.
fn tree_status(dir: &Path) -> Option<String> {
    let mut at = dir;
    while !at.exists() {
        at = at.parent()?;
    }
    let at = if at.as_os_str().is_empty() {
        Path::new(".")
    } else {
        at
    };
    let run = |args: &[&str]| {
        let o = Command::new("git")
            .arg("-C")
            .arg(at)
            .args(args)
            .output()
            .ok()?;
        o.status
            .success()
            .then(|| String::from_utf8_lossy(&o.stdout).into_owned())
    };
    if run(&["rev-parse", "--is-inside-work-tree"])?.trim() != "true" {
        return None;
    }
    run(&["status", "--porcelain", "--untracked-files=no"])
}

/// Refuses (exit 2) a publication into `publish` that no commit would
/// rebuild, unless `allow_dirty` (scratch publications: tests, trials; what
/// they publish records the `-dirty` commit, which the walk test over
/// `docs/results/` refuses).
pub fn check(publish: &Path, allow_dirty: bool) -> Result<()> {
    if allow_dirty {
        return Ok(());
    }
    match refusal(BUILD_COMMIT, tree_status(publish).as_deref()) {
        Some(why) => Err(Error::Usage(format!(
            "--publish {}: {why} (or pass --allow-dirty for a scratch publication)",
            publish.display()
        ))),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::refusal;

    #[test]
    fn a_dirty_binary_or_tree_is_refused_and_a_clean_one_is_not() {
        assert!(refusal("ab185a1c0ffe-dirty", None)
            .unwrap()
            .contains("uncommitted code"));
        assert!(refusal("unknown", Some(""))
            .unwrap()
            .contains("not built from a git"));
        let tree = refusal("ab185a1c0ffe", Some(" M docs/RESULTS.md\n M src/lib.rs\n"));
        assert!(tree.unwrap().contains("docs/RESULTS.md, src/lib.rs"));
        assert_eq!(refusal("ab185a1c0ffe", Some("\n")), None);
        assert_eq!(refusal("ab185a1c0ffe", None), None);
    }
}
