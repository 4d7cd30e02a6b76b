//! `gkdem run` on any scene: the warnings a scene deserves, its default
//! folder, and the dispatch to the specimen or two-particle run.

use std::path::{Path, PathBuf};

use super::options::{RunOptions, RunReport};
use super::{backend, budget, signal, specimen, two_particle};
use crate::error::Result;
use crate::scene::{Scene, SceneKind};

/// The default output folder of a scene: `out/<name>/`.
pub fn default_out_dir(scene: &Scene) -> PathBuf {
    Path::new("out").join(&scene.name)
}

/// What every run does first: the output folder, the signal handler, the
/// backend request and the budget, before any allocation.
fn set_up(scene: &Scene, opts: &RunOptions) -> Result<PathBuf> {
    let out_dir = opts
        .out_dir
        .clone()
        .unwrap_or_else(|| default_out_dir(scene));
    signal::install();
    signal::check("set-up (reading the scene)")?;
    backend::check_request(opts)?;
    budget::preflight(scene, budget::memory_limit(opts.max_memory_gib))?;
    Ok(out_dir)
}

/// Run a lab scene (a shaped specimen between fixtures) and write its
/// outputs.
pub fn run_lab_scene(scene: &Scene, opts: &RunOptions) -> Result<super::lab::LabReport> {
    let out_dir = set_up(scene, opts)?;
    match &scene.kind {
        SceneKind::Specimen(spec) => super::lab::run(scene, spec, opts, out_dir),
        SceneKind::TwoParticle(_) => Err(crate::error::Error::Usage("not a lab scene".into())),
    }
}

/// Run a scene and write its outputs.
pub fn run_scene(scene: &Scene, opts: &RunOptions) -> Result<RunReport> {
    let out_dir = set_up(scene, opts)?;
    if scene.lab.is_some() {
        return Err(crate::error::Error::Usage(format!(
            "{}: a lab scene runs with `gkdem run`, `gkdem resume` or `gkdem sweep`; this command does not take lab scenes yet",
            scene.source.display()
        )));
    }
    match &scene.kind {
        SceneKind::Specimen(spec) => specimen::run(scene, spec, opts, out_dir),
        SceneKind::TwoParticle(tp) => two_particle::run_scene(scene, tp, opts, out_dir),
    }
}
