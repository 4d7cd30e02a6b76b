//! The specimen tensile test (§5–6) on either backend: time-step check,
//! the step loop with sampling, snapshots, watchdog, stop criteria,
//! checkpoints and signals, and every output of the run.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::engine::engine;
use super::progress::Progress;
use super::signal;
use super::{scene_warnings, Backend, RunOptions, RunReport, Sample, Summary};
use crate::dem::{self, checkpoint, stability, CpuStepper, DamageMeasures, Model, State};
use crate::error::{Error, Result};
use crate::io::{binary, DirLock};
use crate::output;
pub use crate::record::{SpecimenSample, SpecimenSummary, Table10Row};
use crate::scene::Scene;
use crate::specimen::{ContactType, Specimen, SpecimenSpec};

/// About this many VTK/MCAP snapshots over a run when the scene sets no
/// `output.snapshot_every`: enough to follow the crack, few enough to keep
/// the output folder small.
pub const DEFAULT_SNAPSHOTS: u64 = 20;

/// Wall-clock seconds between rewrites of the CSV during a run, so a crash
/// loses at most this much of the curve.
const FLUSH_EVERY_S: f64 = 60.0;

/// The post-peak stop needs the strain past this multiple of the strain at
/// the peak, so start-up transients cannot end a run.
const POST_PEAK_STRAIN_FACTOR: f64 = 1.2;

/// A wall stress beyond this multiple of the scene's largest contact
/// strength (max of σ_t and τ) stops the run as unstable at once.
const STRESS_FACTOR: f64 = 20.0;

/// Everything the loop carries besides the stepper state (checkpointed).
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Book {
    samples: Vec<SpecimenSample>,
    peak_gross: f64,
    peak_net: f64,
    strain_at_peak: f64,
    peak_step: u64,
    /// Damage of every contact at the sample of the highest stress (maps).
    #[serde(skip)]
    damage_at_peak: Vec<f32>,
    /// The highest sampled gross stress, Pa.
    peak_sample_gross: f64,
    snapshots: Vec<u64>,
    /// Wall-clock seconds spent stepping before this process (resumes).
    wall_s_before: f64,
    steps_before: u64,
}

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

/// The fixed settings of a loop.
struct Plan {
    total_steps: u64,
    sample_every: u64,
    snapshot_every: u64,
    checkpoint_every: Option<u64>,
}

/// Options of a specimen run beyond [`RunOptions`].
#[derive(Clone, Debug, Default)]
pub struct SpecimenOptions {
    /// Write a checkpoint every this many steps.
    pub checkpoint_every: Option<u64>,
    /// The scene after overrides, as TOML text (stored in checkpoints).
    pub scene_toml: String,
    /// Stop after this many steps of this process (tests: checkpoint split).
    pub stop_after: Option<u64>,
}

/// Build the stepper of a scene on its specimen, with the Δt check (SPEC §7).
pub fn prepare(scene: &Scene, spec: &SpecimenSpec, quiet: bool) -> Result<(Specimen, Model)> {
    let (specimen, cached) =
        crate::specimen::load_or_generate(spec, &crate::specimen::cache_dir())?;
    let model = dem::build(scene, &specimen)?;
    let (dtc, p) = model.dt_critical;
    if !quiet {
        eprintln!(
            "{}: {} particles, {} contacts, {} wall contacts ({}); Δt = {:.3e} s, Δt_c = {:.3e} s (particle {p}), Δt/Δt_c = {:.3}",
            scene.name,
            model.particles(),
            model.contacts(),
            specimen.wall_contacts.len(),
            if cached { "specimen from the cache" } else { "specimen generated and cached" },
            scene.dt,
            dtc,
            scene.dt / dtc,
        );
    }
    if scene.dt > dtc && !scene.allow_unstable_dt {
        return Err(Error::scene(
            scene.source.display().to_string(),
            "time.dt",
            format!(
                "Δt = {:.4e} s exceeds the critical step Δt_c = {:.4e} s (set by particle {p}, r = {:.3} mm, m = {:.3e} kg, mass scaling {}): \
                 lower Δt, raise time.mass_scaling, or set time.allow_unstable_dt = true",
                scene.dt,
                dtc,
                model.radius[p as usize] * 1e3,
                model.mass[p as usize],
                model.dynamics.mass_scaling,
            ),
        ));
    }
    Ok((specimen, model))
}

fn plan(scene: &Scene, model: &Model, checkpoint_every: Option<u64>) -> Plan {
    let total_steps = match scene.steps {
        Some(n) => n,
        None => (scene.end_strain * model.height / (scene.velocity * scene.dt)).ceil() as u64,
    }
    .max(1);
    Plan {
        total_steps,
        sample_every: scene
            .sample_every
            .unwrap_or_else(|| (total_steps / crate::scene::DEFAULT_SAMPLES).max(1)),
        snapshot_every: scene
            .snapshot_every
            .unwrap_or_else(|| (total_steps / DEFAULT_SNAPSHOTS).max(1)),
        checkpoint_every,
    }
}

/// The files a specimen run writes into its folder: a new run removes any
/// left by an earlier one first, so no stale checkpoint can be resumed over
/// it and no old snapshot mixes with its own.
const RUN_FILES: [&str; 7] = [
    "checkpoint.bin",
    "damage_at_peak.bin",
    "stress_strain.csv",
    "summary.json",
    "stress_strain.png",
    "damage_map.png",
    "run.mcap",
];

/// Remove an earlier run's outputs from `dir` (the caller holds its lock).
pub fn clear_run_folder(dir: &Path) -> Result<()> {
    for f in RUN_FILES {
        let p = dir.join(f);
        match std::fs::remove_file(&p) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(Error::io(&p, e)),
        }
    }
    let vtk_dir = dir.join("vtk");
    if vtk_dir.is_dir() {
        std::fs::remove_dir_all(&vtk_dir).map_err(|e| Error::io(&vtk_dir, e))?;
    }
    crate::io::remove_stale_temporaries(dir);
    Ok(())
}

/// Run a specimen scene from the start.
pub fn run(
    scene: &Scene,
    spec: &SpecimenSpec,
    opts: &RunOptions,
    sopts: &SpecimenOptions,
    out_dir: PathBuf,
) -> Result<RunReport> {
    let lock = DirLock::acquire(&out_dir)?;
    let (specimen, model) = prepare(scene, spec, opts.quiet)?;
    let (gpu, backend_note) = choose_gpu(opts)?;
    let cpu = CpuStepper::new(model);
    let stepper = engine(gpu.as_ref(), cpu, opts.precision)?;
    let book = Book {
        samples: Vec::new(),
        peak_gross: 0.0,
        peak_net: 0.0,
        strain_at_peak: 0.0,
        peak_step: 0,
        damage_at_peak: Vec::new(),
        peak_sample_gross: f64::NEG_INFINITY,
        snapshots: Vec::new(),
        wall_s_before: 0.0,
        steps_before: 0,
    };
    clear_run_folder(&out_dir)?;
    let report = drive(
        scene,
        &specimen,
        stepper,
        book,
        opts,
        sopts,
        out_dir,
        backend_note,
    );
    drop(lock);
    report
}

/// The GPU a run asks for: none for `cpu`; the adapter or an error for
/// `gpu`; for `auto`, a hardware adapter if there is one (a software one
/// such as lavapipe is slower than the CPU reference), with the reason
/// when it falls back to the CPU.
pub fn choose_gpu(opts: &RunOptions) -> Result<(Option<crate::gpu::Gpu>, Option<String>)> {
    match opts.backend {
        Backend::Cpu => Ok((None, None)),
        Backend::Gpu => Ok((Some(crate::gpu::open(opts.precision)?), None)),
        Backend::Auto => match crate::gpu::open(opts.precision) {
            Ok(g) if g.info.device_type == wgpu::DeviceType::Cpu => Ok((
                None,
                Some(format!(
                    "the only GPU adapter is the software one ({}); ran on the CPU reference (use --backend gpu to force it)",
                    g.info.name
                )),
            )),
            Ok(g) => Ok((Some(g), None)),
            Err(e) => Ok((None, Some(format!("{e}; ran on the CPU reference")))),
        },
    }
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
    if !dir.is_dir() {
        return Err(Error::Usage(format!(
            "{}: no such run folder",
            dir.display()
        )));
    }
    let lock = DirLock::acquire(dir)?;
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
    if spec.cache_key() != meta.specimen_key {
        return Err(refuse(format!(
            "the checkpoint's specimen ({}) differs from its scene's ({})",
            meta.specimen_key,
            spec.cache_key()
        )));
    }
    let (specimen, model) = prepare(&scene, spec, opts.quiet)?;
    if model.particles() != state.x.len()
        || model.contacts() != state.contacts.len()
        || model.dt != meta.dt_s
        || meta.particles != state.x.len()
        || meta.contacts != state.contacts.len()
    {
        return Err(refuse(format!(
            "checkpoint has {} particles and {} contacts, the specimen {} and {}",
            state.x.len(),
            state.contacts.len(),
            model.particles(),
            model.contacts()
        )));
    }
    let plan = plan(&scene, &model, meta.checkpoint_every);
    let strain_now = strain_at(&model, state.step.saturating_sub(1));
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
            return Ok(RunReport {
                out_dir: dir.to_path_buf(),
                summary,
                samples: Vec::new(),
            });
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
    if meta.finished.is_some() && post_peak_stop_holds(&scene, &meta.book) {
        return Err(Error::Usage(format!(
            "{}: the run stopped because the stress fell below {} of the peak, which still holds: \
             also pass --set time.stop_below_peak_fraction=0 (never stop early) to continue it",
            dir.display(),
            scene.stop_below_peak_fraction
        )));
    }
    let mut cpu = CpuStepper::new(model);
    cpu.set_state(state);
    let mut book = meta.book;
    book.damage_at_peak = read_peak_damage(dir, cpu.model.contacts())?;
    let (gpu, note) = choose_gpu(opts)?;
    let stepper = engine(gpu.as_ref(), cpu, opts.precision)?;
    let sopts = SpecimenOptions {
        checkpoint_every: meta.checkpoint_every,
        scene_toml,
        stop_after,
    };
    let report = drive(
        &scene,
        &specimen,
        stepper,
        book,
        opts,
        &sopts,
        dir.to_path_buf(),
        note,
    );
    drop(lock);
    report
}

/// Whether the post-peak stop of `scene` holds for the last sample of `book`.
fn post_peak_stop_holds(scene: &Scene, book: &Book) -> bool {
    let frac = scene.stop_below_peak_fraction;
    book.samples.last().is_some_and(|s| {
        frac > 0.0
            && book.peak_gross > 0.0
            && s.stress_gross_pa < frac * book.peak_gross
            && s.strain > POST_PEAK_STRAIN_FACTOR * book.strain_at_peak
    })
}

fn read_summary(dir: &Path) -> Result<Summary> {
    let path = dir.join("summary.json");
    let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
    serde_json::from_str(&text).map_err(|e| Error::Usage(format!("{}: {e}", path.display())))
}

/// The strain at step index `n` (time `n·Δt`): wall displacement over height.
pub fn strain_at(m: &Model, n: u64) -> f64 {
    m.velocity * n as f64 * m.dt / m.height
}

const PEAK_DAMAGE_MAGIC: &[u8; 8] = b"GKDPEAK\0";
const PEAK_DAMAGE_VERSION: u32 = 1;

fn write_peak_damage(dir: &Path, damage: &[f32]) -> Result<()> {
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

/// The wall particle whose glue spring carries the largest force.
fn worst_wall_particle(m: &Model, s: &State) -> u32 {
    let wall = m.velocity * s.step as f64 * m.dt;
    let force = |p: u32| {
        let p = p as usize;
        let uz = s.x[p][2] - m.reference[p][2];
        (m.k_top[p] * (wall - uz))
            .abs()
            .max((m.k_bottom[p] * uz).abs())
    };
    m.top_particles
        .iter()
        .chain(&m.bottom_particles)
        .copied()
        .max_by(|&a, &b| force(a).total_cmp(&force(b)))
        .unwrap_or(0)
}

fn take_sample(m: &Model, state: &State, f: dem::WallForces) -> SpecimenSample {
    let n = state.step - 1;
    let d = DamageMeasures::of(m, &state.contacts);
    SpecimenSample {
        step: n,
        time_s: n as f64 * m.dt,
        strain: strain_at(m, n),
        stress_gross_pa: f.top / m.area_gross,
        stress_net_pa: f.top / m.area_net,
        stress_bottom_pa: f.bottom / m.area_gross,
        damage: [0, 1, 2, 3].map(|t| d.whole[t].measure()),
        damage_notch_zone: d.notch_zone[3].measure(),
        damaged_over_075: d.whole[3].damaged_over_075,
        broken: d.whole[3].broken,
        kinetic_energy_j: dem::kinetic_energy(m, state),
        wall_work_j: state.wall_work,
    }
}

#[allow(clippy::too_many_arguments)]
fn drive(
    scene: &Scene,
    specimen: &Specimen,
    mut st: Box<dyn dem::Stepper + '_>,
    mut book: Book,
    opts: &RunOptions,
    sopts: &SpecimenOptions,
    out_dir: PathBuf,
    backend_note: Option<String>,
) -> Result<RunReport> {
    signal::install();
    signal::reset();
    let plan = plan(scene, st.model(), sopts.checkpoint_every);
    let mut warnings = scene_warnings(scene);
    let dt_ratio = st.model().dt / st.model().dt_critical.0;
    if scene.allow_unstable_dt && dt_ratio > 1.0 {
        warnings.push(format!(
            "time.allow_unstable_dt = true and Δt/Δt_c = {dt_ratio:.3} > 1: this run is outside the stability bound; \
             only the watchdog's checks (non-finite values, energy, forces) stand between it and garbage"
        ));
    }
    // A gross stress beyond this is a blow-up (tension cannot exceed about
    // the strength; compression this large is not a tension test).
    let stress_limit = stability::max_strength(st.model()).map(|s| STRESS_FACTOR * s);
    if !opts.quiet {
        for w in &warnings {
            eprintln!("warning: {w}");
        }
        if let Some(n) = &backend_note {
            eprintln!("note: {n}");
        }
    }
    let mut out = output::specimen::Writer::new(&out_dir, scene, st.model(), specimen)?;
    let ke0 = if st.steps_done() == 0 {
        let (m, s) = st.parts()?;
        dem::kinetic_energy(m, s)
    } else {
        book.samples.first().map_or(0.0, |s| s.kinetic_energy_j)
    };
    let start_step = st.steps_done();
    let mut progress = Progress::new(plan.total_steps, &scene.name, opts.quiet);
    progress.set(start_step);
    let t0 = Instant::now();
    let mut last_flush = Instant::now();
    let frac = scene.stop_below_peak_fraction;
    let mut end_reason = String::new();
    let mut failure: Option<String> = None;
    let mut interrupted = false;
    let watch_every = st.model().dynamics.watchdog_every;
    // Steps are indexed by n, the time t_n = n·Δt whose wall forces a step
    // returns; after it the engine has done n + 1 steps. Events fall on n.
    let event = |n: u64, every: u64| every > 0 && n.is_multiple_of(every);
    let mut forces = Vec::new();
    let mut post_peak = false;
    // The run reached its end (end strain, steps, or the post-peak drop).
    let mut ended = false;
    loop {
        if signal::interrupted() {
            interrupted = true;
            break;
        }
        // Run to the next event: a sample, snapshot, watchdog or checkpoint
        // step, the end, or a progress/interrupt check every 4096 steps.
        let first = st.steps_done();
        let mut last = first;
        loop {
            let n = last;
            let done = n + 1;
            if event(n, plan.sample_every)
                || event(n, plan.snapshot_every)
                || event(n, watch_every)
                || plan
                    .checkpoint_every
                    .is_some_and(|ce| done.is_multiple_of(ce))
                || done >= plan.total_steps
                || sopts.stop_after.is_some_and(|k| done - start_step >= k)
                || done - first >= 4096
            {
                break;
            }
            last += 1;
        }
        st.advance(last - first + 1, &mut forces)?;
        let m = st.model();
        for (k, f) in forces.iter().enumerate() {
            let n = first + k as u64;
            let strain = strain_at(m, n);
            let gross = f.top / m.area_gross;
            let bottom = f.bottom / m.area_gross;
            if !(gross.is_finite() && bottom.is_finite())
                || stress_limit.is_some_and(|l| gross.abs() > l || bottom.abs() > l)
            {
                failure = Some(format!(
                    "step {n}: wall stress {gross:.4e} Pa (top), {bottom:.4e} Pa (bottom), beyond {STRESS_FACTOR}× the largest contact strength \
                     ({:.4e} Pa) or not finite: the integration is unstable; lower time.dt or raise time.mass_scaling",
                    stress_limit.unwrap_or(f64::NAN) / STRESS_FACTOR
                ));
                break;
            }
            if gross > book.peak_gross {
                book.peak_gross = gross;
                book.peak_net = f.top / m.area_net;
                book.strain_at_peak = strain;
                book.peak_step = n;
            }
            post_peak |= frac > 0.0
                && book.peak_gross > 0.0
                && gross < frac * book.peak_gross
                && strain > POST_PEAK_STRAIN_FACTOR * book.strain_at_peak;
        }
        if let Some(msg) = failure.take() {
            // Name the particle: the state check usually finds it; else the
            // wall particle pulling hardest.
            let (m, state) = st.parts()?;
            failure = Some(match stability::check(m, state, ke0) {
                Err(more) => format!("{msg}; at the end of the chunk, {more}"),
                Ok(()) => format!(
                    "{msg} (hardest-pulled wall particle {})",
                    worst_wall_particle(m, state)
                ),
            });
            break;
        }
        let n = last;
        let f = *forces.last().expect("at least one step");
        let at_end = n + 1 >= plan.total_steps;
        let stop_here = sopts.stop_after.is_some_and(|k| n + 1 - start_step >= k);
        if event(n, plan.sample_every) || at_end || post_peak || stop_here {
            let (m, state) = st.parts()?;
            let s = take_sample(m, state, f);
            if s.stress_gross_pa > book.peak_sample_gross {
                book.peak_sample_gross = s.stress_gross_pa;
                book.damage_at_peak.clear();
                book.damage_at_peak
                    .extend(state.contacts.iter().map(|c| c.damage as f32));
            }
            book.samples.push(s);
        }
        if event(n, plan.snapshot_every) || at_end || post_peak {
            let (m, state) = st.parts()?;
            out.snapshot(m, state, n)?;
            book.snapshots.push(n);
        }
        if event(n, watch_every) || at_end || post_peak || stop_here {
            let (m, state) = st.parts()?;
            if let Err(msg) = stability::check(m, state, ke0) {
                failure = Some(msg);
                break;
            }
        }
        if let Some(ce) = plan.checkpoint_every {
            if (n + 1).is_multiple_of(ce) {
                let (m, state) = st.parts()?;
                write_checkpoint(&out_dir, scene, sopts, m, state, &book, t0, None)?;
            }
        }
        progress.set(n + 1);
        if last_flush.elapsed().as_secs_f64() > FLUSH_EVERY_S {
            out.write_csv(&book.samples)?;
            last_flush = Instant::now();
        }
        if post_peak {
            end_reason = format!(
                "stress fell below {frac} of the peak ({:.4} MPa) after the peak",
                book.peak_gross / 1e6
            );
            ended = true;
            break;
        }
        if at_end {
            end_reason = match scene.steps {
                Some(k) => format!("ran time.steps = {k}"),
                None => format!("reached time.end_strain = {}", scene.end_strain),
            };
            ended = true;
            break;
        }
        if stop_here {
            end_reason = "stopped after the requested steps (checkpoint written)".into();
            break;
        }
    }
    progress.finish();
    // No stop reason skips the watchdog: an interrupted run's state is
    // checked before it becomes a checkpoint too.
    if failure.is_none() {
        let (m, state) = st.parts()?;
        if let Err(msg) = stability::check(m, state, ke0) {
            failure = Some(msg);
        }
    }
    let wall_here = t0.elapsed().as_secs_f64();
    let finished = (ended && !interrupted && failure.is_none()).then(|| end_reason.clone());
    // A failed run leaves its last good checkpoint, never the blown-up state.
    if failure.is_none()
        && (interrupted || sopts.stop_after.is_some() || plan.checkpoint_every.is_some())
    {
        let (m, state) = st.parts()?;
        write_checkpoint(&out_dir, scene, sopts, m, state, &book, t0, finished)?;
    }
    let steps_here = st.steps_done() - start_step;
    let wall_s = book.wall_s_before + wall_here;
    let steps_total = st.steps_done();
    let (backend, precision, adapter) = (st.backend(), st.precision(), st.adapter());
    let (m, state) = st.parts()?;
    let measures = DamageMeasures::of(m, &state.contacts);
    let laws: Vec<String> = ["aggregate_aggregate", "aggregate_mastic", "mastic_mastic"]
        .iter()
        .zip(&m.laws)
        .filter_map(|(t, l)| l.map(|l| format!("{t}: {}", l.kind.name())))
        .collect();
    let mm = scene.contacts.mastic_mastic.as_ref();
    let summary = Summary {
        scene: scene.name.clone(),
        scene_file: scene.source.display().to_string(),
        backend: backend.into(),
        adapter,
        precision: precision.into(),
        backend_note,
        dt_s: m.dt,
        dt_critical_s: Some(m.dt_critical.0),
        mass_scaling: m.dynamics.mass_scaling,
        unstable_dt_allowed: scene.allow_unstable_dt,
        steps: steps_total,
        wall_s,
        velocity_m_per_s: m.velocity,
        peak_stress_pa: book.peak_gross,
        strain_at_peak: book.strain_at_peak,
        final_strain: strain_at(m, steps_total.saturating_sub(1)),
        final_damage: measures.whole[3].measure(),
        end_reason: if let Some(msg) = &failure {
            format!("unstable: {msg}")
        } else if interrupted {
            format!(
                "interrupted by a signal at step {steps_total}; resume with `gkdem resume {}`",
                out_dir.display()
            )
        } else {
            end_reason.clone()
        },
        laws,
        scheme: mm.map_or("paper".into(), |m| format!("{:?}", m.scheme).to_lowercase()),
        contact_updates_per_s: (m.contacts() as f64 * steps_here as f64) / wall_here.max(1e-12),
        warnings,
    };
    let full = specimen_summary(
        summary.clone(),
        &book,
        m,
        specimen,
        &measures,
        plan.sample_every,
        plan.snapshot_every,
    );
    out.finish(
        &full,
        &book.samples,
        m,
        state,
        &book.damage_at_peak,
        book.peak_step,
    )?;
    let generic: Vec<Sample> = book
        .samples
        .iter()
        .map(|s| Sample {
            time_s: s.time_s,
            strain: s.strain,
            stress_pa: s.stress_gross_pa,
            damage: s.damage[3],
        })
        .collect();
    if let Some(msg) = failure {
        return Err(Error::Run(format!(
            "watchdog: {msg} (the outputs so far are in {}; summary.json says `unstable`)",
            out_dir.display()
        )));
    }
    if interrupted {
        return Err(Error::Interrupted(format!(
            "interrupted at step {steps_total}: checkpoint and outputs written to {}; continue with `gkdem resume {}`",
            out_dir.display(),
            out_dir.display()
        )));
    }
    Ok(RunReport {
        out_dir,
        summary,
        samples: generic,
    })
}

#[allow(clippy::too_many_arguments)]
fn write_checkpoint(
    dir: &Path,
    scene: &Scene,
    sopts: &SpecimenOptions,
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
        scene_toml: sopts.scene_toml.clone(),
        specimen_key: spec.cache_key(),
        particles: model.particles(),
        contacts: model.contacts(),
        dt_s: model.dt,
        checkpoint_every: sopts.checkpoint_every,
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

/// The specimen summary of a run: the common keys plus the specimen's.
fn specimen_summary(
    base: Summary,
    book: &Book,
    m: &Model,
    specimen: &Specimen,
    d: &DamageMeasures,
    sample_every: u64,
    snapshot_every: u64,
) -> SpecimenSummary {
    let row = |t: &dem::DamageTally| Table10Row {
        contacts: t.capable,
        damaged_over_075: t.damaged_over_075,
        broken: t.broken,
        damage: t.measure(),
    };
    let mut whole = BTreeMap::new();
    let mut notch = BTreeMap::new();
    for (k, name) in dem::TALLY_NAMES.iter().enumerate() {
        whole.insert(name.to_string(), row(&d.whole[k]));
        notch.insert(name.to_string(), row(&d.notch_zone[k]));
    }
    let mut by_type = BTreeMap::new();
    for t in ContactType::ALL {
        by_type.insert(t.name().to_string(), 0usize);
    }
    for t in &m.kind {
        *by_type.entry(t.name().to_string()).or_default() += 1;
    }
    for w in &specimen.wall_contacts {
        *by_type.entry(w.kind.name().to_string()).or_default() += 1;
    }
    SpecimenSummary {
        base,
        peak_stress_net_pa: book.peak_net,
        peak_step: book.peak_step,
        particles: m.particles(),
        contacts_by_type: by_type,
        table10_whole: whole,
        table10_notch_zone: notch,
        damping: m.dynamics.damping,
        rotation: m.dynamics.rotation,
        shear: m.shear,
        section_areas_m2: [m.area_gross, m.area_net],
        sample_every,
        snapshot_every,
        wall_work_j: book.samples.last().map_or(0.0, |s| s.wall_work_j),
    }
}
