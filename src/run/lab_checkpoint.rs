//! A lab run's checkpoint (issue 37): the state with its fixtures and the
//! record so far, in the tension test's checkpoint file (`lab_resume.rs`
//! reads it back).

use std::path::Path;

use super::book::Book;
use super::checkpoint_meta::{write_meta, LabBook, Meta};
use super::options::RunOptions;
use crate::dem::Stepper;
use crate::error::Result;
use crate::record::LabSample;
use crate::scene::Scene;

/// Write the checkpoint of the lab run `at` = (stepper, record, wall time
/// so far) into `dir`; `finished` is why it ended, once it has.
pub(super) fn write(
    dir: &Path,
    scene: &Scene,
    opts: &RunOptions,
    at: (&mut (dyn Stepper + '_), &[LabSample], f64),
    finished: Option<String>,
    resolved_sha256: &str,
) -> Result<()> {
    let crate::scene::SceneKind::Specimen(spec) = &scene.kind else {
        return Ok(());
    };
    let (st, samples, wall_s) = at;
    let (m, state) = st.parts()?;
    let meta = Meta {
        scene_file: scene.source.display().to_string(),
        scene_toml: opts.scene_toml.clone(),
        specimen_key: spec.cache_key(),
        particles: m.particles(),
        contacts: m.contacts(),
        dt_s: m.dt,
        checkpoint_every: opts.checkpoint_every,
        book: Book::default(),
        finished,
        resolved_sha256: resolved_sha256.to_string(),
        overrides: opts.overrides.clone(),
        lab: Some(LabBook {
            samples: samples.to_vec(),
            wall_s_before: wall_s,
        }),
    };
    write_meta(dir, &meta, state, &[])
}
