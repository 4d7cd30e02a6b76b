//! Checkpoints of a specimen run (the state plus the run's bookkeeping and
//! the scene it belongs to) and `gkdem resume`.

use std::path::{Path, PathBuf};

use super::backend::{self, Workload};
use super::checkpoint_meta::{resolved_sha256, Meta};
use super::engine::engine;
use super::options::{RunOptions, RunReport};
use super::specimen::{drive, prepare_in, Plan};
use crate::dem::{checkpoint, CpuStepper, Model, State};
use crate::error::{Error, Result};
use crate::io::DirLock;
use crate::record::Summary;
use crate::scene::Scene;

/// Scene keys a resume may change: when and how the run ends and what it
/// writes, never the physics (the state would not belong to the scene).
pub const RESUME_KEYS: [&str; 3] = [
    "time.end_strain",
    "time.stop_below_peak_fraction",
    "output.",
];

/// Continue the run whose checkpoint is in `dir` (`gkdem resume DIR`).
pub fn resume(dir: &Path, opts: &RunOptions, stop_after: Option<u64>) -> Result<RunReport> {
    resume_with(dir, opts, stop_after, &[])
}

/// [`resume`] with `--set` overrides of the [`RESUME_KEYS`] (e.g. a larger
/// `time.end_strain` to continue a finished run, or a smaller one).
///
/// A finished run resumed without a new end changes nothing and says so; an
/// end the run has already passed is refused (exit 2), as is a damaged
/// checkpoint (it is never used).
pub fn resume_with(
    dir: &Path,
    opts: &RunOptions,
    stop_after: Option<u64>,
    overrides: &[String],
) -> Result<RunReport> {
    check_resume_keys(overrides)?;
    backend::check_request(opts)?;
    if !dir.is_dir() {
        return Err(Error::Usage(format!(
            "{}: no such run folder",
            dir.display()
        )));
    }
    let lock = DirLock::acquire(dir)?;
    let Resumed {
        meta,
        state,
        peak_damage,
        scene,
        scene_toml,
    } = open_checkpoint(dir, overrides, opts)?;
    let (specimen, model) = checkpoint_model(dir, &meta, &state, &scene, opts.quiet)?;
    super::signal::check("the resume's set-up (the specimen was ready)")?;
    if let Some(done) = nothing_to_do(dir, &meta, &state, &scene, &model, overrides, opts)? {
        return Ok(done);
    }
    // The run goes on, so the summary of where it last stopped no longer
    // holds: left in place, a kill before this segment writes its own would
    // leave a folder that reads as finished at the old end strain (its
    // scene already saying the new one), and the steps since would never
    // be resumed. Without it the folder reads as a run under way, as in
    // its first segment.
    crate::io::remove_if_present(&dir.join("summary.json"))?;
    let mut cpu = CpuStepper::new(model);
    cpu.set_state(state);
    let mut book = meta.book;
    book.damage_at_peak = peak_damage;
    let (gpu, note) = backend::choose(opts, Workload::Specimen)?;
    super::signal::check("the resume's set-up (opening the backend)")?;
    let stepper = engine(gpu.as_ref(), cpu, opts.precision)?;
    super::signal::check("the resume's set-up (uploading the state)")?;
    let run_opts = RunOptions {
        checkpoint_every: meta.checkpoint_every,
        scene_toml,
        stop_after,
        // The run's overrides, then this resume's.
        overrides: meta
            .overrides
            .iter()
            .chain(&opts.overrides)
            .cloned()
            .collect(),
        ..opts.clone()
    };
    let report = drive(
        &scene,
        &specimen,
        stepper,
        book,
        &run_opts,
        dir.to_path_buf(),
        note,
    );
    drop(lock);
    report
}

/// The specimen and model of a checkpoint's scene, checked against the
/// checkpoint's state (counts and Δt).
pub(super) fn checkpoint_model(
    dir: &Path,
    meta: &Meta,
    state: &State,
    scene: &Scene,
    quiet: bool,
) -> Result<(crate::specimen::Specimen, Model)> {
    let crate::scene::SceneKind::Specimen(spec) = &scene.kind else {
        unreachable!("open_checkpoint returns specimen scenes")
    };
    let cache = crate::specimen::cache_dir_beside(Some(dir));
    let (specimen, model) = prepare_in(scene, spec, quiet, &cache)?;
    let path = dir.join("checkpoint.bin");
    if model.particles() != state.x.len()
        || model.contacts() != state.contacts.len()
        || model.dt != meta.dt_s
        || meta.particles != state.x.len()
        || meta.contacts != state.contacts.len()
    {
        return Err(Error::Usage(format!(
            "{}: checkpoint has {} particles and {} contacts, the specimen {} and {}",
            path.display(),
            state.x.len(),
            state.contacts.len(),
            model.particles(),
            model.contacts()
        )));
    }
    Ok((specimen, model))
}

/// The scene, model and state of the run checkpointed in `dir`, checked as
/// `gkdem resume` checks them (a damaged checkpoint or one of another
/// scene is refused, exit 2); the run itself is left as it is. For studies
/// that start several steppers from one state (`gkdem error-vs-time RUN_DIR`).
pub fn load_checkpoint(dir: &Path) -> Result<(Scene, Model, State)> {
    if !dir.is_dir() {
        return Err(Error::Usage(format!(
            "{}: no such run folder",
            dir.display()
        )));
    }
    let Resumed {
        meta, state, scene, ..
    } = open_checkpoint(dir, &[], &RunOptions::default())?;
    let (_, model) = checkpoint_model(dir, &meta, &state, &scene, true)?;
    Ok((scene, model, state))
}

/// `--set` on resume: only the [`RESUME_KEYS`].
fn check_resume_keys(overrides: &[String]) -> Result<()> {
    for o in overrides {
        let key = o.split('=').next().unwrap_or("").trim();
        if !RESUME_KEYS
            .iter()
            .any(|k| key == *k || (k.ends_with('.') && key.starts_with(k)))
        {
            return Err(Error::Usage(format!(
                "resume --set {key}: only {} can change on resume (the state belongs to the scene's physics)",
                RESUME_KEYS.join(", ")
            )));
        }
    }
    Ok(())
}

/// A checkpoint read back with its scene (overrides applied).
pub(super) struct Resumed {
    pub(super) meta: Meta,
    pub(super) state: State,
    /// The damage map at the highest sample, as checkpointed.
    peak_damage: Vec<f32>,
    pub(super) scene: Scene,
    pub(super) scene_toml: String,
}

/// Read and check the checkpoint in `dir`; refuse (exit 2, naming the
/// file) anything damaged or not belonging to its scene.
pub(super) fn open_checkpoint(
    dir: &Path,
    overrides: &[String],
    opts: &RunOptions,
) -> Result<Resumed> {
    let path = dir.join("checkpoint.bin");
    if !path.is_file() {
        return Err(Error::Usage(format!(
            "{}: no checkpoint.bin here; a run writes one with --checkpoint-every N or when stopped by a signal",
            dir.display()
        )));
    }
    let (meta, state, peak_damage) = checkpoint::read_full(&path)?;
    let refuse = |m: String| Error::Usage(format!("{}: {m}", path.display()));
    if meta.get("resolved_sha256").is_none() {
        return Err(refuse(
            "written by an older gkdem, before checkpoints were bound to their run folder; it is not used: rerun the scene".into(),
        ));
    }
    let meta: Meta =
        serde_json::from_value(meta).map_err(|e| refuse(format!("checkpoint metadata: {e}")))?;
    check_binding(dir, &meta)?;
    let file = PathBuf::from(&meta.scene_file);
    let mut value = crate::scene::parse_toml(&meta.scene_file, &meta.scene_toml)?;
    for o in overrides {
        crate::scene::apply_override(&meta.scene_file, &mut value, o)?;
    }
    let scene_toml = if overrides.is_empty() {
        meta.scene_toml.clone()
    } else {
        toml::to_string(&value).map_err(|e| Error::Run(format!("scene back to TOML: {e}")))?
    };
    let scene = crate::scene::from_value(&file, value)?;
    super::budget::preflight(&scene, super::budget::memory_limit(opts.max_memory_gib))?;
    let crate::scene::SceneKind::Specimen(spec) = &scene.kind else {
        return Err(refuse(
            "the checkpoint's scene is not a specimen scene".into(),
        ));
    };
    if !spec.has_key(&meta.specimen_key) {
        return Err(refuse(format!(
            "the checkpoint's specimen ({}) differs from its scene's ({})",
            meta.specimen_key,
            spec.cache_key()
        )));
    }
    Ok(Resumed {
        meta,
        state,
        peak_damage,
        scene,
        scene_toml,
    })
}

/// The folder's `scene.resolved.toml` is the one the checkpoint was
/// written beside: else the folder mixes two runs (a checkpoint copied in
/// from another) or its scene was edited by hand, and resuming would
/// relabel one run's snapshots with another's physics. Refused, naming both.
fn check_binding(dir: &Path, meta: &Meta) -> Result<()> {
    let path = dir.join("scene.resolved.toml");
    let text = crate::io::read_text_bounded(&path).map_err(|e| {
        Error::Usage(format!(
            "{e}; the checkpoint needs the resolved scene it was written beside"
        ))
    })?;
    let here = resolved_sha256(&text);
    if here != meta.resolved_sha256 {
        return Err(Error::Usage(format!(
            "{}: not the scene checkpoint.bin was written with (sha256 {} here, {} in the checkpoint of `{}`): \
             the folder holds files of two runs, or the resolved scene was edited by hand. Nothing was changed. \
             A resume continues the checkpoint's own scene and may change only {} (with --set); to run other physics, run the scene into a new folder",
            path.display(),
            &here[..16],
            meta.resolved_sha256.chars().take(16).collect::<String>(),
            meta.scene_file,
            RESUME_KEYS.join(", ")
        )));
    }
    Ok(())
}

/// A finished run resumed without a new end: its report, unchanged
/// (`Some`). An end already passed, or a post-peak stop that still holds,
/// is refused. `None`: there is stepping to do.
fn nothing_to_do(
    dir: &Path,
    meta: &Meta,
    state: &State,
    scene: &Scene,
    model: &Model,
    overrides: &[String],
    opts: &RunOptions,
) -> Result<Option<RunReport>> {
    let plan = Plan::of(scene, model, meta.checkpoint_every);
    let strain_now = model.strain_at(state.step.saturating_sub(1));
    if let Some(reason) = &meta.finished {
        if overrides.is_empty() {
            let summary = read_summary(dir)?;
            if !opts.quiet {
                eprintln!(
                    "{}: the run is finished ({reason}) at step {} (strain {strain_now:.5}); nothing changed. \
                     To continue it, resume with --set time.end_strain=<a larger strain>",
                    dir.display(),
                    state.step
                );
            }
            return Ok(Some(RunReport {
                out_dir: dir.to_path_buf(),
                summary,
                samples: Vec::new(),
            }));
        }
    }
    if state.step >= plan.total_steps {
        return Err(Error::Usage(format!(
            "{}: the run is already at step {} (strain {strain_now:.5}), past the requested end ({}, step {}); nothing changed",
            dir.display(),
            state.step,
            match scene.steps {
                Some(k) => format!("time.steps = {k}"),
                None => format!("time.end_strain = {}", scene.end_strain),
            },
            plan.total_steps
        )));
    }
    if meta.finished.is_some()
        && meta
            .book
            .post_peak_stop_holds(scene.stop_below_peak_fraction)
    {
        return Err(Error::Usage(format!(
            "{}: the run stopped because the stress fell below {} of the peak, which still holds: \
             also pass --set time.stop_below_peak_fraction=0 (never stop early) to continue it",
            dir.display(),
            scene.stop_below_peak_fraction
        )));
    }
    Ok(None)
}

fn read_summary(dir: &Path) -> Result<Summary> {
    let path = dir.join("summary.json");
    let text = crate::io::read_text_bounded(&path)
        .map_err(|e| Error::Usage(format!("{e}; the run folder is incomplete")))?;
    serde_json::from_str(&text).map_err(|e| Error::Usage(format!("{}: {e}", path.display())))
}
