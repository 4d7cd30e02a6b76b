//! `gkdem error-vs-time`: the study from a scene file (every setting from
//! rest, [`super::error_vs_time`]) or from a run folder (every setting from
//! the run's latest checkpoint, [`super::shared_state`]).

use std::path::{Path, PathBuf};

use super::{error_vs_time, shared_state};
use crate::error::{Error, Result};

/// Steps each setting runs from a shared state when `--steps` is not given.
pub const DEFAULT_SHARED_STATE_STEPS: u64 = 20_000;

/// Run the study on `scene` (a scene file, with overrides `set`, or a run
/// folder, with `steps` from its checkpoint); its output folder and its
/// report (Markdown).
pub fn run(
    scene: &Path,
    steps: Option<u64>,
    set: &[String],
    out: Option<&Path>,
    quiet: bool,
) -> Result<(PathBuf, String)> {
    let (dir, report) = if scene.is_dir() {
        if !set.is_empty() {
            return Err(Error::Usage(format!(
                "--set with a run folder ({}): the shared state belongs to the run's scene, which cannot change",
                scene.display()
            )));
        }
        let steps = steps.unwrap_or(DEFAULT_SHARED_STATE_STEPS);
        let (dir, _) = shared_state::run(scene, steps, out, quiet)?;
        (dir, "shared_state.md")
    } else {
        if let Some(n) = steps {
            return Err(Error::Usage(format!(
                "--steps {n}: only with a run folder (a checkpoint to start from); {} is a scene file",
                scene.display()
            )));
        }
        let (dir, _) = error_vs_time::run(scene, set, out, quiet)?;
        (dir, "errors.md")
    };
    let md = std::fs::read_to_string(dir.join(report)).unwrap_or_default();
    Ok((dir, md))
}
