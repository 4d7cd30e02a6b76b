//! Checkpoints of a specimen run (the state plus the run's bookkeeping and
//! the scene it belongs to) and `gkdem resume`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::backend::{self, Workload};
use super::book::Book;
use super::engine::engine;
use super::specimen::{drive, prepare_in, Plan};
use super::{RunOptions, RunReport, Summary};
use crate::dem::{checkpoint, CpuStepper, Model, State};
use crate::error::{Error, Result};
use crate::io::{binary, DirLock};
use crate::scene::Scene;

/// The checkpoint's description of the run it belongs to.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Meta {
    scene_file: String,
    /// The scene after `--set` overrides, as TOML text.
    scene_toml: String,
    specimen_key: String,
    particles: usize,
    contacts: usize,
    dt_s: f64,
    checkpoint_every: Option<u64>,
    book: Book,
    /// Why the run ended, once it has (a resume without a new end changes nothing).
    #[serde(default)]
    finished: Option<String>,
}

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
        scene,
        scene_toml,
    } = open_checkpoint(dir, overrides, opts)?;
    let (specimen, model) = checkpoint_model(dir, &meta, &state, &scene, opts.quiet)?;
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
    book.damage_at_peak = read_peak_damage(dir, cpu.model.contacts())?;
    let (gpu, note) = backend::choose(opts, Workload::Specimen)?;
    let stepper = engine(gpu.as_ref(), cpu, opts.precision)?;
    let run_opts = RunOptions {
        checkpoint_every: meta.checkpoint_every,
        scene_toml,
        stop_after,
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
fn checkpoint_model(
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
struct Resumed {
    meta: Meta,
    state: State,
    scene: Scene,
    scene_toml: String,
}

/// Read and check the checkpoint in `dir`; refuse (exit 2, naming the
/// file) anything damaged or not belonging to its scene.
fn open_checkpoint(dir: &Path, overrides: &[String], opts: &RunOptions) -> Result<Resumed> {
    let path = dir.join("checkpoint.bin");
    if !path.is_file() {
        return Err(Error::Usage(format!(
            "{}: no checkpoint.bin here; a run writes one with --checkpoint-every N or when stopped by a signal",
            dir.display()
        )));
    }
    let (meta, state) = checkpoint::read(&path)?;
    let refuse = |m: String| Error::Usage(format!("{}: {m}", path.display()));
    let meta: Meta =
        serde_json::from_value(meta).map_err(|e| refuse(format!("checkpoint metadata: {e}")))?;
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
        scene,
        scene_toml,
    })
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
    let text = std::fs::read_to_string(&path).map_err(|e| {
        Error::Usage(format!(
            "{}: {}; the run folder is incomplete",
            path.display(),
            crate::error::describe_io(&e)
        ))
    })?;
    serde_json::from_str(&text).map_err(|e| Error::Usage(format!("{}: {e}", path.display())))
}

const PEAK_DAMAGE_MAGIC: &[u8; 8] = b"GKDPEAK\0";
const PEAK_DAMAGE_VERSION: u32 = 1;

pub(super) fn write_peak_damage(dir: &Path, damage: &[f32]) -> Result<()> {
    let mut w = binary::W::default();
    w.u64(damage.len() as u64);
    for &d in damage {
        w.f32(d);
    }
    crate::io::write_atomic(
        &dir.join("damage_at_peak.bin"),
        &binary::frame(PEAK_DAMAGE_MAGIC, PEAK_DAMAGE_VERSION, &w.0),
    )
}

/// The damage of every contact at the peak sample, written beside every
/// checkpoint; a damaged or mismatched file refuses the resume.
fn read_peak_damage(dir: &Path, contacts: usize) -> Result<Vec<f32>> {
    let path = dir.join("damage_at_peak.bin");
    let bytes = std::fs::read(&path).map_err(|e| {
        Error::Usage(format!(
            "{}: {e}; it is written with every checkpoint and the resume needs it",
            path.display()
        ))
    })?;
    let parse = || -> std::result::Result<Vec<f32>, String> {
        let payload = binary::unframe(&bytes, PEAK_DAMAGE_MAGIC, PEAK_DAMAGE_VERSION)
            .map_err(|e| e.to_string())?;
        let mut r = binary::R::new(payload);
        let n = r.count(4)?;
        if n != 0 && n != contacts {
            return Err(format!("{n} contacts, the specimen has {contacts}"));
        }
        let d = (0..n)
            .map(|_| r.f32())
            .collect::<std::result::Result<Vec<_>, _>>()?;
        r.finish()?;
        Ok(d)
    };
    parse().map_err(|m| {
        Error::Usage(format!(
            "{}: not usable ({m}); it is not used: rerun the scene",
            path.display()
        ))
    })
}

/// Write the checkpoint of `state` and `book` (and `damage_at_peak.bin`).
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
    };
    let value = serde_json::to_value(&meta).map_err(|e| Error::Output {
        path: dir.join("checkpoint.bin"),
        message: e.to_string(),
    })?;
    write_peak_damage(dir, &book.damage_at_peak)?;
    checkpoint::write(&dir.join("checkpoint.bin"), &value, state)
}
