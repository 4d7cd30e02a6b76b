//! What a checkpoint records besides the state: the run it belongs to (its
//! scene, specimen, counts, Δt, the SHA-256 of the resolved scene beside
//! it), the book and the overrides; and the writing of a checkpoint.

use std::path::Path;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::book::Book;
use super::options::RunOptions;
use crate::dem::{checkpoint, Model, State};
use crate::error::{Error, Result};
use crate::scene::Scene;

/// The checkpoint's description of the run it belongs to.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(super) struct Meta {
    pub(super) scene_file: String,
    /// The scene after `--set` overrides, as TOML text.
    pub(super) scene_toml: String,
    pub(super) specimen_key: String,
    pub(super) particles: usize,
    pub(super) contacts: usize,
    pub(super) dt_s: f64,
    pub(super) checkpoint_every: Option<u64>,
    pub(super) book: Book,
    /// Why the run ended, once it has (a resume without a new end changes nothing).
    #[serde(default)]
    pub(super) finished: Option<String>,
    /// SHA-256 of the `scene.resolved.toml` written beside this checkpoint:
    /// binds the folder's files to the run (a checkpoint copied from
    /// another run, or a hand-edited resolved scene, is refused).
    pub(super) resolved_sha256: String,
    /// The run's `--set` overrides so far (the first run's, then each
    /// resume's), kept in `summary.json` across resumes.
    #[serde(default)]
    pub(super) overrides: Vec<String>,
    /// A lab run's record so far (issue 37); `None` for the tension test,
    /// whose record is the book's.
    #[serde(default)]
    pub(super) lab: Option<LabBook>,
}

/// What a lab run carries besides the state: its record and wall time.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub(super) struct LabBook {
    pub(super) samples: Vec<crate::record::LabSample>,
    /// Wall time of the run's earlier segments, s.
    pub(super) wall_s_before: f64,
}

/// The hex SHA-256 of a resolved scene's text.
pub(super) fn resolved_sha256(text: &str) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(text.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Write the checkpoint of `state` and `book` (its damage map at the peak
/// inside), bound to the `scene.resolved.toml` whose SHA-256 is
/// `resolved_sha256`. The metadata is read back before the file is
/// written: every checkpoint written can be resumed, at any step.
#[allow(clippy::too_many_arguments)]
pub(super) fn write_checkpoint(
    dir: &Path,
    scene: &Scene,
    opts: &RunOptions,
    model: &Model,
    state: &State,
    book: &Book,
    t0: Instant,
    finished: Option<String>,
    resolved_sha256: &str,
) -> Result<()> {
    let crate::scene::SceneKind::Specimen(spec) = &scene.kind else {
        return Ok(());
    };
    let mut b = book.clone();
    b.wall_s_before += t0.elapsed().as_secs_f64();
    b.damage_at_peak.clear();
    let meta = Meta {
        scene_file: scene.source.display().to_string(),
        scene_toml: opts.scene_toml.clone(),
        specimen_key: spec.cache_key(),
        particles: model.particles(),
        contacts: model.contacts(),
        dt_s: model.dt,
        checkpoint_every: opts.checkpoint_every,
        book: b,
        finished,
        resolved_sha256: resolved_sha256.to_string(),
        overrides: opts.overrides.clone(),
        lab: None,
    };
    write_meta(dir, &meta, state, &book.damage_at_peak)
}

/// Write `meta` and `state` as `dir/checkpoint.bin`, once the metadata is
/// known to read back.
pub(super) fn write_meta(
    dir: &Path,
    meta: &Meta,
    state: &State,
    peak_damage: &[f32],
) -> Result<()> {
    let path = dir.join("checkpoint.bin");
    let value = serde_json::to_value(meta).map_err(|e| Error::Output {
        path: path.clone(),
        message: e.to_string(),
    })?;
    // JSON has no infinities or NaN: a value that does not read back would
    // make a checkpoint that `resume` refuses. Found here, not on resume.
    let text = serde_json::to_vec(&value).map_err(|e| Error::Output {
        path: path.clone(),
        message: e.to_string(),
    })?;
    serde_json::from_slice::<Meta>(&text).map_err(|e| Error::Output {
        path: path.clone(),
        message: format!(
            "the checkpoint's metadata would not read back ({e}); no checkpoint written"
        ),
    })?;
    checkpoint::write(&path, &value, state, peak_damage)
}
