//! The specimen tensile test (§5–6) on either backend: the time-step check,
//! the event loop (samples, snapshots, watchdog, stop criteria, checkpoints,
//! signals) and every output of the run. Checkpoints and `gkdem resume`
//! are in [`super::resume`], the bookkeeping in [`super::book`].

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use super::backend::{self, Workload};
use super::book::{Book, STRESS_FACTOR};
use super::checkpoint_meta::{resolved_sha256, write_checkpoint};
use super::engine::engine;
use super::options::{RunOptions, RunReport};
use super::progress::Progress;
use super::summary::{self, Device, Outcome};
use super::warnings::scene_warnings;
use crate::dem::{self, stability, CpuStepper, DamageMeasures, Model, State, Stepper};
use crate::error::{Error, Result};
use crate::io::DirLock;
use crate::output::specimen::Writer;
use crate::record::Summary;
pub use crate::record::{SpecimenSample, SpecimenSummary, Table10Row};
use crate::scene::Scene;
use crate::specimen::{ContactType, Specimen, SpecimenSpec};

/// How the end reason of a run stopped by the post-peak drop starts (the
/// report tells such a run from one that reached its end strain by it).
pub const POST_PEAK_DROP: &str = "stress fell below";

pub use super::budget::DEFAULT_SNAPSHOTS;

/// Wall-clock seconds between rewrites of the CSV during a run, so a crash
/// loses at most this much of the curve.
const FLUSH_EVERY_S: f64 = 60.0;

/// At most this many steps between two looks at the signal flag and the
/// progress bar.
const MAX_CHUNK: u64 = 4096;

/// The fixed settings of a loop.
pub(super) struct Plan {
    pub(super) total_steps: u64,
    sample_every: u64,
    snapshot_every: u64,
    checkpoint_every: Option<u64>,
}

impl Plan {
    /// The plan of `scene` on `model`.
    pub(super) fn of(scene: &Scene, model: &Model, checkpoint_every: Option<u64>) -> Self {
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
}

/// Build the stepper of a scene on its specimen, with the Δt check (SPEC §7).
pub fn prepare(scene: &Scene, spec: &SpecimenSpec, quiet: bool) -> Result<(Specimen, Model)> {
    prepare_in(scene, spec, quiet, &crate::specimen::cache_dir())
}

/// [`prepare`] with the specimen cache in `cache`.
pub fn prepare_in(
    scene: &Scene,
    spec: &SpecimenSpec,
    quiet: bool,
    cache: &Path,
) -> Result<(Specimen, Model)> {
    super::signal::check("set-up (before the specimen)")?;
    let (specimen, cached) = crate::specimen::load_or_generate(spec, cache)?;
    super::signal::check("set-up (the specimen was ready)")?;
    let model = dem::build(scene, &specimen)?;
    super::signal::check("set-up (building the contact model)")?;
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
        let (dt_shown, dtc_shown) = distinct(scene.dt, dtc);
        return Err(Error::scene(
            scene.source.display().to_string(),
            "time.dt",
            format!(
                "Δt = {} s exceeds the critical step Δt_c = {} s (set by particle {p}, r = {:.3} mm, m = {:.3e} kg, mass scaling {}): \
                 lower Δt, raise time.mass_scaling, or set time.allow_unstable_dt = true",
                dt_shown,
                dtc_shown,
                model.radius[p as usize] * 1e3,
                model.mass[p as usize],
                model.dynamics.mass_scaling,
            ),
        ));
    }
    Ok((specimen, model))
}

/// `a` and `b` in scientific notation with the fewest digits (4 at
/// least) that tell them apart, so a refusal never reads "2.2147e-7
/// exceeds 2.2147e-7".
pub fn distinct(a: f64, b: f64) -> (String, String) {
    for digits in 4..=17 {
        let (x, y) = (format!("{a:.digits$e}"), format!("{b:.digits$e}"));
        if x != y || digits == 17 {
            return (x, y);
        }
    }
    unreachable!("the loop returns at 17 digits")
}

/// The files a specimen run writes into its folder: a new run removes any
/// left by an earlier one first, so no stale checkpoint can be resumed over
/// it and no old snapshot mixes with its own.
const RUN_FILES: [&str; 12] = [
    "scene.resolved.toml",
    super::progress::PROGRESS_FILE,
    "outputs.md",
    "checkpoint.bin",
    "damage_at_peak.bin",
    "stress_strain.csv",
    "summary.json",
    "stress_strain.png",
    "damage_map.png",
    "stress_strain.svg",
    "damage_map.svg",
    "run.mcap",
];

/// Remove an earlier run's outputs from `dir` (the caller holds its lock).
pub fn clear_run_folder(dir: &Path) -> Result<()> {
    for f in RUN_FILES {
        crate::io::remove_if_present(&dir.join(f))?;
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
    out_dir: PathBuf,
) -> Result<RunReport> {
    let lock = DirLock::acquire(&out_dir)?;
    let cache = crate::specimen::cache_dir_beside(Some(&out_dir));
    let (specimen, model) = prepare_in(scene, spec, opts.quiet, &cache)?;
    let (gpu, backend_note) = backend::choose(opts, Workload::Specimen)?;
    super::signal::check("set-up (opening the backend)")?;
    let stepper = engine(gpu.as_ref(), CpuStepper::new(model), opts.precision)?;
    // The last moment that keeps nothing: from here on the folder is this
    // run's, and a signal makes a checkpoint at the step reached (step 0
    // included), which `gkdem resume` continues.
    super::signal::check("set-up (uploading the state)")?;
    clear_run_folder(&out_dir)?;
    let report = drive(
        scene,
        &specimen,
        stepper,
        Book::new(),
        opts,
        out_dir,
        backend_note,
    );
    drop(lock);
    report
}

/// What ended the loop.
enum End {
    /// The run's end: end strain, steps, or the post-peak drop.
    Reached(String),
    /// `stop_after` steps of this process (tests of the checkpoint split).
    StoppedAfter,
    /// A signal (SIGINT, SIGTERM, SIGHUP).
    Interrupted,
    /// The watchdog.
    Unstable(String),
}

/// The loop's settings and running state besides the stepper and the book.
struct Loop<'a> {
    scene: &'a Scene,
    opts: &'a RunOptions,
    out_dir: PathBuf,
    plan: Plan,
    out: Writer,
    progress: Progress,
    start_step: u64,
    ke0: f64,
    stress_limit: Option<f64>,
    t0: Instant,
    /// Wall forces of the current chunk (reused: no allocation per chunk).
    forces: Vec<dem::WallForces>,
    started: std::time::SystemTime,
    last_flush: Instant,
    /// SHA-256 of the `scene.resolved.toml` this segment wrote: every
    /// checkpoint it writes is bound to it.
    resolved_sha256: String,
}

/// Drive `st` from its state to the scene's end, then write every output.
pub(super) fn drive(
    scene: &Scene,
    specimen: &Specimen,
    mut st: Box<dyn Stepper + '_>,
    mut book: Book,
    opts: &RunOptions,
    out_dir: PathBuf,
    backend_note: Option<String>,
) -> Result<RunReport> {
    super::signal::install();
    let mut warnings = run_warnings(scene, st.model());
    if st.backend() == "gpu" && st.precision() == "f32" {
        warnings.push(crate::gpu::F32_SPECIMEN_LIMITS.to_string());
    }
    if st.backend() == "cpu" && opts.precision.is_reduced() {
        warnings.push(format!(
            "--precision {} was asked for, but the run fell back to the CPU reference, which runs f64",
            opts.precision.name()
        ));
    }
    if !opts.quiet {
        for w in &warnings {
            eprintln!("warning: {w}");
        }
        if let Some(n) = &backend_note {
            eprintln!("note: {n}");
        }
    }
    let plan = Plan::of(scene, st.model(), opts.checkpoint_every);
    let resolved = crate::scene::resolved_toml(scene, plan.sample_every, Some(plan.snapshot_every));
    crate::io::write_atomic(&out_dir.join("scene.resolved.toml"), resolved.as_bytes())?;
    let resolved_sha256 = resolved_sha256(&resolved);
    let ke0 = if st.steps_done() == 0 {
        let (m, s) = st.parts()?;
        dem::kinetic_energy(m, s)
    } else {
        book.samples.first().map_or(0.0, |s| s.kinetic_energy_j)
    };
    let start_step = st.steps_done();
    let mut progress = Progress::new(plan.total_steps, &scene.name, opts.quiet)
        .with_file(out_dir.join(super::progress::PROGRESS_FILE));
    progress.start_at(start_step);
    if let Some(last) = book.samples.last() {
        progress.status(
            last.strain,
            last.stress_gross_pa,
            last.damage[dem::DAMAGE_ALL],
        );
    }
    let mut lp = Loop {
        scene,
        opts,
        out: Writer::new(&out_dir, scene, st.model(), specimen)?,
        out_dir,
        plan,
        progress,
        start_step,
        ke0,
        // A gross stress beyond this is a blow-up (tension cannot exceed
        // about the strength; compression this large is no tension test).
        stress_limit: stability::max_strength(st.model()).map(|s| STRESS_FACTOR * s),
        t0: Instant::now(),
        forces: Vec::with_capacity(MAX_CHUNK as usize),
        started: std::time::SystemTime::now(),
        last_flush: Instant::now(),
        resolved_sha256,
    };
    let mut end = loop {
        if super::signal::interrupted() {
            break End::Interrupted;
        }
        if let Some(end) = lp.chunk(st.as_mut(), &mut book)? {
            break end;
        }
    };
    lp.progress.finish();
    // No stop reason skips the watchdog: an interrupted run's state is
    // checked before it becomes a checkpoint too.
    if !matches!(end, End::Unstable(_)) {
        let (m, state) = st.parts()?;
        if let Err(msg) = stability::check(m, state, lp.ke0) {
            end = End::Unstable(msg);
        }
    }
    lp.finish(st.as_mut(), &book, specimen, end, warnings, backend_note)
}

/// The scene's warnings, and the flag of a run allowed past the Δt bound.
fn run_warnings(scene: &Scene, m: &Model) -> Vec<String> {
    let mut warnings = scene_warnings(scene);
    let dt_ratio = m.dt / m.dt_critical.0;
    if scene.allow_unstable_dt && dt_ratio > 1.0 {
        warnings.push(format!(
            "time.allow_unstable_dt = true and Δt/Δt_c = {dt_ratio:.3} > 1: this run is outside the stability bound; \
             only the watchdog's checks (non-finite values, energy, forces) stand between it and garbage"
        ));
    }
    warnings
}

impl Loop<'_> {
    /// Steps are indexed by n, the time t_n = n·Δt whose wall forces a step
    /// returns; after it the stepper has done n + 1 steps. Events fall on n.
    fn event(n: u64, every: u64) -> bool {
        every > 0 && n.is_multiple_of(every)
    }

    /// The last step of the chunk that starts at `first`: the next sample,
    /// snapshot, watchdog or checkpoint step, the end, or `MAX_CHUNK`.
    fn chunk_end(&self, first: u64, watch_every: u64) -> u64 {
        let p = &self.plan;
        let mut n = first;
        loop {
            let done = n + 1;
            if Self::event(n, p.sample_every)
                || Self::event(n, p.snapshot_every)
                || Self::event(n, watch_every)
                || p.checkpoint_every.is_some_and(|ce| done.is_multiple_of(ce))
                || done >= p.total_steps
                || self
                    .opts
                    .stop_after
                    .is_some_and(|k| done - self.start_step >= k)
                || done - first >= MAX_CHUNK
            {
                return n;
            }
            n += 1;
        }
    }

    /// Step one chunk and handle the events at its end; `Some` once the
    /// loop ends.
    fn chunk(&mut self, st: &mut dyn Stepper, book: &mut Book) -> Result<Option<End>> {
        let watch_every = st.model().dynamics.watchdog_every;
        let first = st.steps_done();
        let n = self.chunk_end(first, watch_every);
        // The chunk's wall forces, in a buffer kept across chunks.
        let mut forces = std::mem::take(&mut self.forces);
        st.advance(n - first + 1, &mut forces)?;
        let frac = self.scene.stop_below_peak_fraction;
        let tracked = book.track(st.model(), first, &forces, frac, self.stress_limit);
        let last_forces = forces.last().copied();
        self.forces = forces;
        // A step past the peak below the fraction makes a sample; the stop
        // holds if that sample says so too (it also needs damage).
        let post_peak_candidate = match tracked {
            Ok(p) => p,
            Err(msg) => return Ok(Some(End::Unstable(self.name_the_blow_up(st, msg)?))),
        };
        let f = last_forces.expect("at least one step");
        let at_end = n + 1 >= self.plan.total_steps;
        let stop_here = self
            .opts
            .stop_after
            .is_some_and(|k| n + 1 - self.start_step >= k);
        // The measures of the state after step n, reduced once (on the GPU
        // a few hundred bytes; the whole state is read back only for
        // snapshots, checkpoints, the end and a failed check).
        let mut measures: Option<dem::Measures> = None;
        if Self::event(n, self.plan.sample_every) || at_end || post_peak_candidate || stop_here {
            let ms = *measures.insert(st.measures()?);
            if book.sample(st.model(), &ms, f) {
                book.damage_at_peak = st.damage_map()?;
            }
            if let Some(s) = book.samples.last() {
                self.progress
                    .status(s.strain, s.stress_gross_pa, s.damage[dem::DAMAGE_ALL]);
            }
        }
        let post_peak = post_peak_candidate && book.post_peak_stop_holds(frac);
        if Self::event(n, self.plan.snapshot_every) || at_end || post_peak {
            let (m, state) = st.parts()?;
            self.out.snapshot(m, state, n)?;
            book.snapshots.push(n);
        }
        // Every sample is judged too (its measures are already reduced), so
        // a `watchdog_every` longer than the run cannot let a blow-up that
        // calmed down again (every contact broken) pass as a valid run.
        if Self::event(n, watch_every) || at_end || post_peak || stop_here || measures.is_some() {
            let ms = match measures {
                Some(ms) => ms,
                None => st.measures()?,
            };
            if let Err(msg) = stability::judge(st.model(), &ms, self.ke0) {
                // Read the state to name the particle or contact.
                let (m, state) = st.parts()?;
                let named = stability::check(m, state, self.ke0).err();
                return Ok(Some(End::Unstable(named.unwrap_or(msg))));
            }
        }
        if self
            .plan
            .checkpoint_every
            .is_some_and(|ce| (n + 1).is_multiple_of(ce))
        {
            self.checkpoint(st, book, None)?;
        }
        self.progress.set(n + 1);
        if self.last_flush.elapsed().as_secs_f64() > FLUSH_EVERY_S {
            self.out.write_csv(&book.samples)?;
            self.last_flush = Instant::now();
        }
        Ok(if post_peak {
            Some(End::Reached(format!(
                "{POST_PEAK_DROP} {frac} of the peak ({:.4} MPa) after the peak",
                book.peak_gross / 1e6
            )))
        } else if at_end {
            Some(End::Reached(match self.scene.steps {
                Some(k) => format!("ran time.steps = {k}"),
                None => format!("reached time.end_strain = {}", self.scene.end_strain),
            }))
        } else if stop_here {
            Some(End::StoppedAfter)
        } else {
            None
        })
    }

    /// Write the checkpoint of the stepper's state and `book`.
    fn checkpoint(
        &self,
        st: &mut dyn Stepper,
        book: &Book,
        finished: Option<String>,
    ) -> Result<()> {
        let (m, state) = st.parts()?;
        write_checkpoint(
            &self.out_dir,
            self.scene,
            self.opts,
            m,
            state,
            book,
            self.t0,
            finished,
            &self.resolved_sha256,
        )
    }

    /// A wall-stress blow-up with the particle named: the state check
    /// usually finds it; else the wall particle pulling hardest.
    fn name_the_blow_up(&self, st: &mut dyn Stepper, msg: String) -> Result<String> {
        let (m, state) = st.parts()?;
        Ok(match stability::check(m, state, self.ke0) {
            Err(more) => format!("{msg}; at the end of the chunk, {more}"),
            Ok(()) => format!(
                "{msg} (hardest-pulled wall particle {})",
                worst_wall_particle(m, state)
            ),
        })
    }

    /// The checkpoint (unless the run failed), the summary and every output,
    /// then the run's result.
    fn finish(
        mut self,
        st: &mut dyn Stepper,
        book: &Book,
        specimen: &Specimen,
        end: End,
        warnings: Vec<String>,
        backend_note: Option<String>,
    ) -> Result<RunReport> {
        let wall_here = self.t0.elapsed().as_secs_f64();
        let steps_total = st.steps_done();
        let dir = self.out_dir.display().to_string();
        let (end_reason, finished) = match &end {
            End::Reached(r) => (r.clone(), Some(r.clone())),
            End::StoppedAfter => ("stopped after the requested steps (checkpoint written)".into(), None),
            End::Interrupted => (
                format!("interrupted by a signal at step {steps_total}; resume with `gkdem resume {dir}`"),
                None,
            ),
            End::Unstable(msg) => (format!("unstable: {msg}"), None),
        };
        // A failed run leaves its last good checkpoint, never the blown-up state.
        let unstable = matches!(end, End::Unstable(_));
        let interrupted = matches!(end, End::Interrupted);
        if !unstable
            && (interrupted
                || self.opts.stop_after.is_some()
                || self.plan.checkpoint_every.is_some())
        {
            self.checkpoint(st, book, finished)?;
        }
        let device = Device {
            backend: st.backend().into(),
            adapter: st.adapter(),
            precision: st.precision().into(),
            note: backend_note,
        };
        let (m, state) = st.parts()?;
        let measures = DamageMeasures::of(m, &state.contacts);
        let outcome = Outcome {
            dt_critical_s: Some(m.dt_critical.0),
            mass_scaling: m.dynamics.mass_scaling,
            steps: steps_total,
            wall_s: book.wall_s_before + wall_here,
            peak_stress_pa: book.peak_gross,
            strain_at_peak: book.strain_at_peak,
            final_strain: m.strain_at(steps_total.saturating_sub(1)),
            final_damage: measures.whole[dem::DAMAGE_ALL].measure(),
            end_reason,
            laws: law_names(m),
            contact_updates_per_s: (m.contacts() as f64 * (steps_total - self.start_step) as f64)
                / wall_here.max(1e-12),
            started: self.started,
            overrides: self.opts.overrides.clone(),
        };
        let summary = summary::build(self.scene, device, outcome, warnings);
        let full = specimen_summary(summary.clone(), book, m, specimen, &measures, &self.plan);
        self.out.finish(
            &full,
            &book.samples,
            m,
            state,
            &book.damage_at_peak,
            book.peak_step,
        )?;
        match end {
            End::Unstable(msg) => Err(Error::Run(format!(
                "watchdog: {msg} (the outputs so far are in {dir}; summary.json says `unstable`)"
            ))),
            End::Interrupted => Err(Error::Interrupted(format!(
                "interrupted at step {steps_total}: checkpoint and outputs written to {dir}; continue with `gkdem resume {dir}`"
            ))),
            _ => Ok(RunReport {
                out_dir: self.out_dir,
                summary,
                samples: book.curve(),
            }),
        }
    }
}

/// `type: law` for every contact type the model has.
fn law_names(m: &Model) -> Vec<String> {
    ["aggregate_aggregate", "aggregate_mastic", "mastic_mastic"]
        .iter()
        .zip(&m.laws)
        .filter_map(|(t, l)| l.map(|l| format!("{t}: {}", l.kind.name())))
        .collect()
}

/// The wall particle whose glue spring carries the largest force.
fn worst_wall_particle(m: &Model, s: &State) -> u32 {
    let wall = m.wall_displacement(s.step);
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

/// The specimen summary of a run: the common keys plus the specimen's.
fn specimen_summary(
    base: Summary,
    book: &Book,
    m: &Model,
    specimen: &Specimen,
    d: &DamageMeasures,
    plan: &Plan,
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
        sample_every: plan.sample_every,
        snapshot_every: plan.snapshot_every,
        wall_work_j: book.samples.last().map_or(0.0, |s| s.wall_work_j),
    }
}
