//! The specimen tensile test (§5–6) on the CPU reference: time-step check,
//! the step loop with sampling, snapshots, watchdog, stop criteria,
//! checkpoints and Ctrl-C, and every output of the run.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::engine::{engine, Engine};
use super::progress::Progress;
use super::{scene_warnings, Backend, RunOptions, RunReport, Sample, Summary};
use crate::dem::{self, checkpoint, CpuStepper, DamageMeasures, Model, State};
use crate::error::{Error, Result};
use crate::output;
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

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Install the Ctrl-C handler once: it only raises a flag; the step loop
/// checkpoints and flushes its outputs, then stops.
pub fn install_interrupt_handler() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // A second handler (tests) or no signal support only loses Ctrl-C saving.
        let _ = ctrlc::set_handler(|| INTERRUPTED.store(true, Ordering::SeqCst));
    });
}

/// Ask a running loop to stop as after Ctrl-C (tests, embedding).
pub fn request_interrupt() {
    INTERRUPTED.store(true, Ordering::SeqCst);
}

/// One written sample of a specimen run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpecimenSample {
    /// Step index.
    pub step: u64,
    /// Time, s.
    pub time_s: f64,
    /// Wall displacement over the height.
    pub strain: f64,
    /// Top-wall force over the gross section, Pa.
    pub stress_gross_pa: f64,
    /// Top-wall force over the net (ligament) section, Pa.
    pub stress_net_pa: f64,
    /// Bottom-wall force over the gross section, Pa (equilibrium check).
    pub stress_bottom_pa: f64,
    /// Damage measure (SPEC §6) of aggregate–aggregate, aggregate–mastic,
    /// mastic–mastic and all damage-capable contacts.
    pub damage: [f64; 4],
    /// Damage measure of the notch zone.
    pub damage_notch_zone: f64,
    /// Contacts with D > 0.75, all types.
    pub damaged_over_075: u64,
    /// Broken contacts, all types.
    pub broken: u64,
    /// Kinetic energy, J.
    pub kinetic_energy_j: f64,
    /// Work done by the top wall, J.
    pub wall_work_j: f64,
}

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

/// Run a specimen scene from the start.
pub fn run(
    scene: &Scene,
    spec: &SpecimenSpec,
    opts: &RunOptions,
    sopts: &SpecimenOptions,
    out_dir: PathBuf,
) -> Result<RunReport> {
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
    output::create_dir(&out_dir)?;
    // A fresh run must not leave snapshots of an older run in the folder.
    let vtk_dir = out_dir.join("vtk");
    if vtk_dir.is_dir() {
        std::fs::remove_dir_all(&vtk_dir).map_err(|e| Error::io(&vtk_dir, e))?;
    }
    drive(
        scene,
        &specimen,
        stepper,
        book,
        opts,
        sopts,
        out_dir,
        backend_note,
    )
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
    let path = dir.join("checkpoint.bin");
    if !path.is_file() {
        return Err(Error::Usage(format!(
            "{}: no checkpoint.bin here; a run writes one with --checkpoint-every N or on Ctrl-C",
            dir.display()
        )));
    }
    let (meta, state) = checkpoint::read(&path)?;
    let meta: Meta = serde_json::from_value(meta)
        .map_err(|e| Error::Run(format!("{}: checkpoint metadata: {e}", path.display())))?;
    let file = PathBuf::from(&meta.scene_file);
    let mut value = match crate::scene::parse_toml(&meta.scene_file, &meta.scene_toml) {
        Ok(v) => v,
        // Checkpoints of the first builds stored the scene as one inline table.
        Err(e) => {
            crate::scene::parse_toml(&meta.scene_file, &format!("root = {}", meta.scene_toml))
                .ok()
                .and_then(|mut v| v.as_table_mut().and_then(|t| t.remove("root")))
                .ok_or(e)?
        }
    };
    for o in overrides {
        crate::scene::apply_override(&meta.scene_file, &mut value, o)?;
    }
    let scene_toml = if overrides.is_empty() {
        meta.scene_toml.clone()
    } else {
        toml::to_string(&value).map_err(|e| Error::Run(format!("scene back to TOML: {e}")))?
    };
    let scene = crate::scene::from_value(&file, value)?;
    let crate::scene::SceneKind::Specimen(spec) = &scene.kind else {
        return Err(Error::Run(format!(
            "{}: the checkpoint's scene is not a specimen scene",
            path.display()
        )));
    };
    if spec.cache_key() != meta.specimen_key {
        return Err(Error::Run(format!(
            "{}: the checkpoint's specimen ({}) differs from its scene's ({})",
            path.display(),
            meta.specimen_key,
            spec.cache_key()
        )));
    }
    let (specimen, model) = prepare(&scene, spec, opts.quiet)?;
    if model.particles() != state.x.len()
        || model.contacts() != state.contacts.len()
        || model.dt != meta.dt_s
    {
        return Err(Error::Run(format!(
            "{}: checkpoint has {} particles and {} contacts, the specimen {} and {}",
            path.display(),
            state.x.len(),
            state.contacts.len(),
            model.particles(),
            model.contacts()
        )));
    }
    let mut cpu = CpuStepper::new(model);
    cpu.set_state(state);
    let mut book = meta.book;
    book.damage_at_peak = read_peak_damage(dir, cpu.model.contacts());
    let (gpu, note) = choose_gpu(opts)?;
    let stepper = engine(gpu.as_ref(), cpu, opts.precision)?;
    let sopts = SpecimenOptions {
        checkpoint_every: meta.checkpoint_every,
        scene_toml,
        stop_after,
    };
    drive(
        &scene,
        &specimen,
        stepper,
        book,
        opts,
        &sopts,
        dir.to_path_buf(),
        note,
    )
}

fn read_peak_damage(dir: &Path, n: usize) -> Vec<f32> {
    match std::fs::read(dir.join("damage_at_peak.bin")) {
        Ok(b) if b.len() == 4 * n => b
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect(),
        _ => Vec::new(),
    }
}

fn take_sample(m: &Model, state: &State, f: dem::WallForces) -> SpecimenSample {
    let n = state.step - 1;
    let d = DamageMeasures::of(m, &state.contacts);
    SpecimenSample {
        step: n,
        time_s: n as f64 * m.dt,
        strain: m.velocity * n as f64 * m.dt / m.height,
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

/// Non-finite values or kinetic energy beyond what the walls put in.
fn watchdog(model: &Model, s: &State, ke0: f64) -> std::result::Result<(), String> {
    let step = s.step;
    for (p, ((x, v), w)) in s.x.iter().zip(&s.v).zip(&s.w).enumerate() {
        if !(x.iter().chain(v).chain(w).all(|c| c.is_finite())) {
            return Err(format!(
                "watchdog at step {step}: particle {p} is not finite (x = {x:?} m, v = {v:?} m/s, ω = {w:?} rad/s)"
            ));
        }
    }
    for (c, cs) in s.contacts.iter().enumerate() {
        let f = cs.normal.force[0];
        let fs = cs.shear.force;
        if !(f.is_finite() && fs.iter().all(|c| c.is_finite())) {
            let [i, j] = model.pair[c];
            return Err(format!(
                "watchdog at step {step}: contact {c} ({i}–{j}) force is not finite (F_n = {f} N, F_s = {fs:?} N)"
            ));
        }
    }
    let ke = dem::kinetic_energy(model, s);
    let budget = s.wall_work.abs() + ke0;
    if ke > 2.0 * budget + 1e-18 {
        let (p, e) = (0..model.particles())
            .map(|p| {
                (
                    p,
                    0.5 * model.mass[p] * s.v[p].iter().map(|c| c * c).sum::<f64>(),
                )
            })
            .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
        return Err(format!(
            "watchdog at step {step}: kinetic energy {ke:.4e} J exceeds twice the energy put in ({budget:.4e} J): \
             the integration is unstable (fastest particle {p}, {e:.3e} J); lower time.dt or raise time.mass_scaling"
        ));
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn drive(
    scene: &Scene,
    specimen: &Specimen,
    mut st: Engine,
    mut book: Book,
    opts: &RunOptions,
    sopts: &SpecimenOptions,
    out_dir: PathBuf,
    backend_note: Option<String>,
) -> Result<RunReport> {
    install_interrupt_handler();
    INTERRUPTED.store(false, Ordering::SeqCst);
    let plan = plan(scene, st.model(), sopts.checkpoint_every);
    let warnings = scene_warnings(scene);
    if !opts.quiet {
        for w in &warnings {
            eprintln!("warning: {w}");
        }
        if let Some(n) = &backend_note {
            eprintln!("note: {n}");
        }
    }
    let mut out = output::specimen::Writer::new(&out_dir, scene, st.model(), specimen)?;
    let ke0 = if st.step_count() == 0 {
        let (m, s) = st.parts()?;
        dem::kinetic_energy(m, s)
    } else {
        book.samples.first().map_or(0.0, |s| s.kinetic_energy_j)
    };
    let start_step = st.step_count();
    let mut progress = Progress::new(plan.total_steps, &scene.name, opts.quiet);
    progress.set(start_step);
    let t0 = Instant::now();
    let mut last_flush = Instant::now();
    let frac = scene.stop_below_peak_fraction;
    let mut end_reason = String::new();
    let mut failure: Option<Error> = None;
    let mut interrupted = false;
    let watch_every = st.model().dynamics.watchdog_every;
    // Steps are indexed by n, the time t_n = n·Δt whose wall forces a step
    // returns; after it the engine has done n + 1 steps. Events fall on n.
    let event = |n: u64, every: u64| every > 0 && n % every == 0;
    let mut forces = Vec::new();
    let mut post_peak = false;
    loop {
        if INTERRUPTED.load(Ordering::Relaxed) {
            interrupted = true;
            break;
        }
        // Run to the next event: a sample, snapshot, watchdog or checkpoint
        // step, the end, or a progress/interrupt check every 4096 steps.
        let first = st.step_count();
        let mut last = first;
        loop {
            let n = last;
            let done = n + 1;
            if event(n, plan.sample_every)
                || event(n, plan.snapshot_every)
                || event(n, watch_every)
                || plan.checkpoint_every.is_some_and(|ce| done % ce == 0)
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
            let strain = m.velocity * n as f64 * m.dt / m.height;
            let gross = f.top / m.area_gross;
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
        if event(n, watch_every) || at_end {
            let (m, state) = st.parts()?;
            if let Err(msg) = watchdog(m, state, ke0) {
                failure = Some(Error::Run(msg));
                end_reason = "watchdog".into();
                break;
            }
        }
        if let Some(ce) = plan.checkpoint_every {
            if (n + 1) % ce == 0 {
                let (m, state) = st.parts()?;
                write_checkpoint(&out_dir, scene, sopts, m, state, &book, t0)?;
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
            break;
        }
        if at_end {
            end_reason = match scene.steps {
                Some(k) => format!("ran time.steps = {k}"),
                None => format!("reached time.end_strain = {}", scene.end_strain),
            };
            break;
        }
        if stop_here {
            end_reason = "stopped after the requested steps (checkpoint written)".into();
            break;
        }
    }
    progress.finish();
    let wall_here = t0.elapsed().as_secs_f64();
    if interrupted || sopts.stop_after.is_some() || plan.checkpoint_every.is_some() {
        let (m, state) = st.parts()?;
        write_checkpoint(&out_dir, scene, sopts, m, state, &book, t0)?;
    }
    let steps_here = st.step_count() - start_step;
    let wall_s = book.wall_s_before + wall_here;
    let steps_total = st.step_count();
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
        steps: steps_total,
        wall_s,
        velocity_m_per_s: m.velocity,
        peak_stress_pa: book.peak_gross,
        strain_at_peak: book.strain_at_peak,
        final_strain: m.velocity * (steps_total.saturating_sub(1)) as f64 * m.dt / m.height,
        final_damage: measures.whole[3].measure(),
        end_reason: if interrupted {
            format!(
                "interrupted (Ctrl-C) at step {steps_total}; resume with `gkdem resume {}`",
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
    let full = SpecimenSummary::new(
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
    if let Some(e) = failure {
        return Err(Error::Run(format!(
            "{e} (outputs so far are in {})",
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

fn write_checkpoint(
    dir: &Path,
    scene: &Scene,
    sopts: &SpecimenOptions,
    model: &Model,
    state: &State,
    book: &Book,
    t0: Instant,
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
    };
    let value = serde_json::to_value(&meta).map_err(|e| Error::Output {
        path: dir.join("checkpoint.bin"),
        message: e.to_string(),
    })?;
    let bytes: Vec<u8> = book
        .damage_at_peak
        .iter()
        .flat_map(|d| d.to_le_bytes())
        .collect();
    output::write_atomic(&dir.join("damage_at_peak.bin"), &bytes)?;
    checkpoint::write(&dir.join("checkpoint.bin"), &value, state)
}

/// Table 10 counts of one set of contacts.
#[derive(Clone, Debug, Serialize)]
pub struct Table10Row {
    /// Damage-capable contacts.
    pub contacts: u64,
    /// Contacts with D > 0.75.
    pub damaged_over_075: u64,
    /// Broken contacts (D = 1).
    pub broken: u64,
    /// Damage measure ΣD / contacts.
    pub damage: f64,
}

/// `summary.json` of a specimen run: the common keys plus the specimen's.
#[derive(Clone, Debug, Serialize)]
pub struct SpecimenSummary {
    /// The keys every run reports.
    #[serde(flatten)]
    pub base: Summary,
    /// Peak stress on the net (ligament) section, Pa.
    pub peak_stress_net_pa: f64,
    /// Step of the peak.
    pub peak_step: u64,
    /// Particles.
    pub particles: usize,
    /// Contacts by type (Table 6), walls included.
    pub contacts_by_type: BTreeMap<String, usize>,
    /// Table 10: counts per type, whole specimen.
    pub table10_whole: BTreeMap<String, Table10Row>,
    /// Table 10: counts per type, notch zone.
    pub table10_notch_zone: BTreeMap<String, Table10Row>,
    /// Local damping α.
    pub damping: f64,
    /// Rotations integrated.
    pub rotation: bool,
    /// Shear directions present.
    pub shear: bool,
    /// Gross and net section areas, m².
    pub section_areas_m2: [f64; 2],
    /// Sample interval, steps.
    pub sample_every: u64,
    /// Snapshot interval, steps.
    pub snapshot_every: u64,
    /// Energy put in by the top wall, J.
    pub wall_work_j: f64,
}

impl SpecimenSummary {
    fn new(
        base: Summary,
        book: &Book,
        m: &Model,
        specimen: &Specimen,
        d: &DamageMeasures,
        sample_every: u64,
        snapshot_every: u64,
    ) -> Self {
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
        Self {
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
}
