//! `gkdem run` on a lab scene (issue 37): the shaped specimen between its
//! fixtures on either backend, the load fixture driven at `loading.velocity`,
//! sampled into `load_displacement.csv`, ended where the load falls to the
//! cut-off after the peak (or at `test.end_displacement`), and the
//! standard's index computed from the record into `summary.json` and
//! `load_displacement.png`.
//!
//! Checkpoints (`--checkpoint-every`, and always on a signal) and `gkdem
//! resume` are in `lab_checkpoint.rs` and `lab_resume.rs`. Not yet
//! (docs/lab.md): the DCT's CMOD servo, snapshots.

use std::path::PathBuf;
use std::time::{Instant, SystemTime};

use serde::Serialize;

use super::backend::{self, Workload};
use super::checkpoint_meta::LabBook;
use super::options::RunOptions;
use crate::dem::{self, CpuStepper, Model, Stepper};
use crate::error::{Error, Result};
use crate::io::DirLock;
use crate::lab::indices::{self, Curve, IndexError, LabGeometry};
pub use crate::record::LabSample;
use crate::scene::{LabSetup, LabTest, Scene, SpecimenSpec};

/// A fixture in `summary.json`.
#[derive(Clone, Debug, Serialize)]
pub struct FixtureSummary {
    /// Its name.
    pub name: String,
    /// Position at the start (seated), `[x, z]`, m.
    pub start_m: [f64; 2],
    /// Its force on the specimen at the end, `[x, y, z]`, N.
    pub final_force_n: [f64; 3],
}

/// `summary.json` of a lab run.
#[derive(Clone, Debug, Serialize)]
pub struct LabSummary {
    /// Scene name.
    pub scene: String,
    /// Scene file.
    pub scene_file: String,
    /// `scb`, `ideal_ct`, `dct` or `idt`.
    pub test: String,
    /// Backend (`cpu` or `gpu`).
    pub backend: String,
    /// Adapter description.
    pub adapter: String,
    /// State precision (`f64` on the CPU; `f64`, `mixed` or `f32` on the GPU).
    pub precision: String,
    /// Time step, s, and the critical estimate.
    pub dt_s: f64,
    /// Δt_c estimate, s.
    pub dt_critical_s: f64,
    /// Mass scaling factor.
    pub mass_scaling: f64,
    /// Steps done.
    pub steps: u64,
    /// Wall-clock time, s.
    pub wall_s: f64,
    /// Load fixture speed, m/s.
    pub velocity_m_per_s: f64,
    /// Why the run ended.
    pub end_reason: String,
    /// Peak load, N, and the displacement there, m.
    pub peak_load_n: f64,
    /// Displacement at the peak, m.
    pub displacement_at_peak_m: f64,
    /// Last displacement, m.
    pub final_displacement_m: f64,
    /// Damage at the end.
    pub final_damage: f64,
    /// The cut-off load, N.
    pub cutoff_load_n: f64,
    /// The standard's index with its inputs, or why it is undefined.
    pub index: serde_json::Value,
    /// The fixtures.
    pub fixtures: Vec<FixtureSummary>,
    /// Work done by the fixtures, J.
    pub fixture_work_j: f64,
    /// Energy slid away at the fixtures, J.
    pub fixture_slip_j: f64,
    /// Particles and contacts.
    pub particles: usize,
    /// Contacts.
    pub contacts: usize,
    /// Contact updates per second of wall time.
    pub contact_updates_per_s: f64,
    /// gkdem version and commit.
    pub gkdem_version: String,
    /// The build's commit (`-dirty` with uncommitted changes).
    pub source_commit: String,
    /// The command line.
    pub command_line: Vec<String>,
    /// Threads.
    pub threads: usize,
    /// Start and end, UTC.
    pub started_utc: String,
    /// End, UTC.
    pub finished_utc: String,
    /// The test temperature, K (`loading.temperature`; absent: none given).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub temperature_k: Option<f64>,
    /// Per GK contact type given as a material: the material, its
    /// reference temperature, the temperature it ran at and a_T.
    #[serde(skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub materials: std::collections::BTreeMap<String, crate::scene::MaterialAt>,
    /// Per contact type, the strengths and fracture energies given by
    /// temperature, read at `temperature_k` (Pa, N/m).
    #[serde(skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub at_temperature: std::collections::BTreeMap<String, std::collections::BTreeMap<String, f64>>,
}

/// What a lab run gives back.
#[derive(Debug)]
pub struct LabReport {
    /// Where the outputs are.
    pub out_dir: PathBuf,
    /// The summary written.
    pub summary: LabSummary,
    /// The samples written.
    pub samples: Vec<LabSample>,
}

impl LabReport {
    /// The run in two lines, as `gkdem run` prints it.
    pub fn describe(&self) -> String {
        let s = &self.summary;
        let index = match s.index.get("value").and_then(serde_json::Value::as_f64) {
            Some(v) => format!("{} = {v:.4}", s.index["name"].as_str().unwrap_or("index")),
            None => format!(
                "no index ({})",
                s.index["undefined"].as_str().unwrap_or("?")
            ),
        };
        format!(
            "{}: {} steps on {} (Δt = {:.3e} s) in {:.2} s — peak {:.4} kN at {:.4} mm; {index} ({})\noutputs in {}",
            s.scene,
            s.steps,
            s.backend,
            s.dt_s,
            s.wall_s,
            s.peak_load_n * 1e-3,
            s.displacement_at_peak_m * 1e3,
            s.end_reason,
            self.out_dir.display()
        )
    }
}

/// Run a lab scene from the start.
pub fn run(
    scene: &Scene,
    spec: &SpecimenSpec,
    opts: &RunOptions,
    out_dir: PathBuf,
) -> Result<LabReport> {
    let Some(lab) = scene.lab.as_deref() else {
        return Err(Error::Run("not a lab scene".into()));
    };
    let lock = DirLock::acquire(&out_dir)?;
    let cache = crate::specimen::cache_dir_beside(Some(&out_dir));
    let (specimen, model) = super::specimen::prepare_in(scene, spec, opts.quiet, &cache)?;
    let (gpu, backend_note) = backend::choose(opts, Workload::Specimen)?;
    if let (Some(note), false) = (&backend_note, opts.quiet) {
        eprintln!("note: {note}");
    }
    super::signal::check("set-up (opening the backend)")?;
    let stepper = super::engine::engine(gpu.as_ref(), CpuStepper::new(model), opts.precision)?;
    super::signal::check("set-up (building the stepper)")?;
    super::specimen::clear_run_folder(&out_dir)?;
    let resolved = crate::scene::resolved_toml(scene, sample_every(scene, stepper.model()), None);
    crate::io::write_atomic(&out_dir.join("scene.resolved.toml"), resolved.as_bytes())?;
    let seg = Segment {
        book: LabBook::default(),
        resolved_sha256: super::checkpoint_meta::resolved_sha256(&resolved),
        gauge: gauge_particles(lab, stepper.model())?,
    };
    let report = drive(
        scene,
        lab,
        stepper,
        specimen.contacts.len(),
        opts,
        out_dir,
        seg,
    );
    drop(lock);
    report
}

/// The run stops at the cut-off only after a peak this many times it.
pub const PEAK_OVER_CUTOFF: f64 = 5.0;

/// About 2,000 samples to the end displacement, as the tension test.
fn sample_every(scene: &Scene, m: &Model) -> u64 {
    scene.sample_every.unwrap_or_else(|| {
        let total = scene.end_strain * m.height / (scene.velocity * m.dt);
        ((total / 2000.0).ceil() as u64).max(1)
    })
}

/// Where a run segment starts: the record so far (a resume's) and the
/// SHA-256 of the folder's resolved scene (the checkpoints' binding).
pub(super) struct Segment {
    pub(super) book: LabBook,
    pub(super) resolved_sha256: String,
    /// The clip gauge's particles ([`gauge_particles`]).
    pub(super) gauge: Option<[usize; 2]>,
}

/// The particles nearest the clip gauge's two points (at mid-thickness) in
/// the reference configuration; refused (exit 2) when one particle is
/// nearest both (a gauge shorter than a particle).
pub(super) fn gauge_particles(lab: &LabSetup, m: &Model) -> Result<Option<[usize; 2]>> {
    let Some(points) = lab.gauge else {
        return Ok(None);
    };
    let n = m.reference.len().max(1) as f64;
    let y_mid = m.reference.iter().map(|c| c[1]).sum::<f64>() / n;
    let nearest = |p: [f64; 2]| {
        let d2 =
            |c: &[f64; 3]| (c[0] - p[0]).powi(2) + (c[1] - y_mid).powi(2) + (c[2] - p[1]).powi(2);
        (0..m.reference.len()).min_by(|&a, &b| d2(&m.reference[a]).total_cmp(&d2(&m.reference[b])))
    };
    match (nearest(points[0]), nearest(points[1])) {
        (Some(a), Some(b)) if a != b => Ok(Some([a, b])),
        _ => Err(Error::Usage(format!(
            "test.gauge: its two points ({:.3} and {:.3} mm) have the same nearest particle: a clip gauge spans the notch mouth, wider than a particle",
            points[0][0] * 1e3,
            points[1][0] * 1e3
        ))),
    }
}

/// The clip gauge's CMOD now, with a gauge.
fn gauge_reading(st: &mut (dyn Stepper + '_), gauge: Option<[usize; 2]>) -> Result<Option<f64>> {
    let Some(ids) = gauge else {
        return Ok(None);
    };
    let now = st.positions_of(&ids)?;
    Ok(Some(cmod(st.model(), ids, &now)))
}

/// CMOD: the gauge's length along its reference direction now, less the
/// reference length, m.
fn cmod(m: &Model, ids: [usize; 2], now: &[[f64; 3]]) -> f64 {
    let (r0, r1) = (m.reference[ids[0]], m.reference[ids[1]]);
    let d0 = [r1[0] - r0[0], r1[1] - r0[1], r1[2] - r0[2]];
    let len = (d0[0] * d0[0] + d0[1] * d0[1] + d0[2] * d0[2]).sqrt();
    let d = [0, 1, 2].map(|k| now[1][k] - now[0][k]);
    (d[0] * d0[0] + d[1] * d0[1] + d[2] * d0[2]) / len - len
}

pub(super) fn drive(
    scene: &Scene,
    lab: &LabSetup,
    mut st: Box<dyn Stepper + '_>,
    contacts: usize,
    opts: &RunOptions,
    out_dir: PathBuf,
    seg: Segment,
) -> Result<LabReport> {
    super::signal::install();
    let started = SystemTime::now();
    let t0 = Instant::now();
    let every = sample_every(scene, st.model());
    // The travel to the end, half the seating ramp's travel lost to it.
    let total = ((lab.end_displacement + 0.5 * lab.seating_ramp) / (scene.velocity * st.model().dt))
        .ceil() as u64;
    let particles = st.model().particles();
    let mut forces = Vec::new();
    let mut progress = super::progress::Progress::new(total, &scene.name, opts.quiet)
        .with_file(out_dir.join(super::progress::PROGRESS_FILE));
    let first = st.steps_done();
    progress.start_at(first);
    let mut unstable = None;
    let wall_before = seg.book.wall_s_before;
    let mut samples: Vec<LabSample> = seg.book.samples;
    let mut peak = highest(&samples);
    let mut last_checkpoint = first;
    let wall = |t0: Instant| wall_before + t0.elapsed().as_secs_f64();
    let end_reason = loop {
        if super::signal::interrupted() {
            break "interrupted by a signal".to_string();
        }
        if opts
            .stop_after
            .is_some_and(|k| st.steps_done() - first >= k)
        {
            break "stopped after the steps asked for".to_string();
        }
        // On to the next sample (or the end).
        let n0 = st.steps_done();
        let next = ((n0 / every + 1) * every).min(total.max(n0 + 1));
        let chunk_started = Instant::now();
        st.advance(next - n0, &mut forces)?;
        let n = st.steps_done();
        if n0 == first && !opts.quiet {
            let rate = (n - n0) as f64 / chunk_started.elapsed().as_secs_f64().max(1e-9);
            announce(&scene.name, st.backend(), total.saturating_sub(n0), rate);
        }
        let fixtures = st.fixtures()?;
        let measures = st.measures()?;
        let row = sample(st.model(), &fixtures, &measures, lab, n);
        let cmod_m = gauge_reading(st.as_mut(), seg.gauge)?;
        let (damage, judged) = judge(st.model(), measures, &fixtures, row.load_n);
        samples.push(LabSample {
            damage,
            cmod_m,
            ..row
        });
        if let Err(msg) = judged {
            unstable = Some(msg.clone());
            break format!("unstable: {msg}");
        }
        if row.load_n > peak.0 {
            peak = (row.load_n, row.displacement_m);
        }
        progress.lab_status(row.displacement_m, row.load_n, damage);
        progress.set(n);
        if let Some(why) = stop_reason(lab, peak, &samples[samples.len() - 1], n, total) {
            break why;
        }
        if opts
            .checkpoint_every
            .is_some_and(|k| n - last_checkpoint >= k)
        {
            let at = (st.as_mut(), samples.as_slice(), wall(t0));
            super::lab_checkpoint::write(&out_dir, scene, opts, at, None, &seg.resolved_sha256)?;
            last_checkpoint = n;
        }
    };
    progress.finish();
    let run = Ended {
        end_reason,
        unstable,
        samples,
        wall_s: wall(t0),
        started,
        counts: (contacts, particles),
    };
    finish(
        scene,
        lab,
        st.as_mut(),
        opts,
        &out_dir,
        &seg.resolved_sha256,
        run,
    )
}

/// Before the run is under way: how long it will take at the first
/// chunk's rate (the progress bar's ETA follows).
fn announce(name: &str, backend: &str, steps: u64, rate: f64) {
    eprintln!(
        "{name}: {steps} steps to go at {rate:.3e} steps/s on {backend}: about {} (less if it reaches the cut-off first)",
        super::progress::hms(steps as f64 / rate)
    );
}

/// The record's highest load and its displacement.
fn highest(samples: &[LabSample]) -> (f64, f64) {
    samples.iter().fold((f64::NEG_INFINITY, 0.0), |b, r| {
        if r.load_n > b.0 {
            (r.load_n, r.displacement_m)
        } else {
            b
        }
    })
}

/// How a segment of a lab run ended.
struct Ended {
    end_reason: String,
    /// The watchdog's message, when it stopped the run.
    unstable: Option<String>,
    samples: Vec<LabSample>,
    /// The run's wall time over all its segments, s.
    wall_s: f64,
    started: SystemTime,
    /// Contacts and particles.
    counts: (usize, usize),
}

/// The end of a segment: its checkpoint where one is due, the outputs,
/// and the error of a run that did not finish (unstable: exit 1;
/// interrupted: exit 130 with the checkpoint to resume).
fn finish(
    scene: &Scene,
    lab: &LabSetup,
    st: &mut (dyn Stepper + '_),
    opts: &RunOptions,
    out_dir: &std::path::Path,
    resolved_sha256: &str,
    run: Ended,
) -> Result<LabReport> {
    let end_reason = &run.end_reason;
    let stopped = end_reason.starts_with("interrupted") || end_reason.starts_with("stopped");
    // The outputs first: a checkpoint that says "finished" is written only
    // once they are (else a failed write would leave a resume with nothing
    // to do and no outputs).
    let report = write_outputs(
        out_dir,
        scene,
        lab,
        st,
        &run.samples,
        end_reason,
        (run.wall_s, run.started),
        run.counts.0,
        run.counts.1,
    )?;
    // A signal (or the steps asked for) leaves a checkpoint to resume; a
    // run that ended (finished or unstable) leaves one that says so when
    // checkpoints were asked for or one is there (a resumed run: resumed
    // again, it is done, and an unstable one is not replayed).
    let had_one = out_dir.join("checkpoint.bin").is_file();
    if stopped || had_one || opts.checkpoint_every.is_some() {
        let finished = (!stopped).then(|| end_reason.clone());
        let at = (&mut *st, run.samples.as_slice(), run.wall_s);
        super::lab_checkpoint::write(out_dir, scene, opts, at, finished, resolved_sha256)?;
    }
    if let Some(msg) = run.unstable {
        return Err(Error::Run(format!(
            "{}: unstable at step {}: {msg}; the outputs so far are in {}",
            scene.name,
            st.steps_done(),
            out_dir.display()
        )));
    }
    if end_reason.starts_with("interrupted") {
        return Err(Error::Interrupted(format!(
            "{}: interrupted at step {}; the outputs so far and a checkpoint are in {} (`gkdem resume {}` continues)",
            scene.name,
            st.steps_done(),
            out_dir.display(),
            out_dir.display()
        )));
    }
    Ok(report)
}

/// Why the run ends after the sample `row` at step `n` (of `total`), with
/// the record's highest load so far `peak` (load, displacement); `None`
/// to go on.
fn stop_reason(
    lab: &LabSetup,
    peak: (f64, f64),
    row: &LabSample,
    n: u64,
    total: u64,
) -> Option<String> {
    // A peak of a few times the cut-off is the first particles seating
    // on the fixtures, not the specimen's: the standards' peaks are 20
    // to 50 times their 0.1 kN.
    // And, as the tension test's stop, only with damage: a load that
    // falls without any is the specimen bouncing off a fixture.
    if peak.0 > PEAK_OVER_CUTOFF * lab.cutoff_load
        && row.displacement_m > peak.1
        && row.load_n <= lab.cutoff_load
        && row.damage > 0.0
    {
        return Some(format!(
            "the load fell to the cut-off {:.4} kN after the peak",
            lab.cutoff_load * 1e-3
        ));
    }
    if n >= total || row.displacement_m >= lab.end_displacement {
        return Some(format!(
            "reached test.end_displacement = {:.4} mm",
            lab.end_displacement * 1e3
        ));
    }
    None
}

/// The damage and the watchdog's verdict on the state (its
/// energy budget: the fixtures' work and the load's step of it; the
/// tension test's wall terms are zero here).
fn judge(
    m: &Model,
    mut ms: dem::Measures,
    fixtures: &dem::fixture::Fixtures,
    load: f64,
) -> (f64, std::result::Result<(), String>) {
    ms.wall_work = fixtures.work;
    ms.top_force = load;
    let damage = ms.damage.whole[dem::DAMAGE_ALL].measure();
    // The run starts at rest: no initial kinetic energy in the budget.
    (damage, dem::stability::judge(m, &ms, 0.0))
}

/// The load-cell and fixture readings after step `n`.
fn sample(
    m: &Model,
    fx: &dem::fixture::Fixtures,
    ms: &dem::Measures,
    lab: &LabSetup,
    n: u64,
) -> LabSample {
    let dir = m.fixtures[lab.load_fixture].approach;
    let along = |f: [f64; 3]| f[0] * dir[0] + f[2] * dir[1];
    let load = fx
        .force_on_specimen
        .get(lab.load_fixture)
        .map_or(0.0, |f| along(*f));
    let support: f64 = (0..m.fixtures.len())
        .filter(|&k| k != lab.load_fixture)
        .filter_map(|k| fx.force_on_specimen.get(k))
        .map(|f| -along(*f))
        .sum();
    LabSample {
        step: n,
        time_s: n as f64 * m.dt,
        displacement_m: m.fixtures[lab.load_fixture].travel(n, m.dt),
        load_n: load,
        support_load_n: support,
        damage: 0.0,
        kinetic_energy_j: ms.kinetic_energy,
        fixture_work_j: fx.work,
        cmod_m: None,
    }
}

/// The index of the record, as JSON: `{name, value, ...inputs}` or
/// `{name, undefined: why}`.
pub fn index_json(lab: &LabSetup, spec: &SpecimenSpec, samples: &[LabSample]) -> serde_json::Value {
    // D7313's record is load against CMOD (the clip gauge, required for
    // DCT); the others' against the load-line displacement.
    let abscissa = |s: &LabSample| match lab.test {
        LabTest::Dct => s.cmod_m.unwrap_or(f64::NAN),
        _ => s.displacement_m,
    };
    let curve = Curve {
        displacement: samples.iter().map(abscissa).collect(),
        load: samples.iter().map(|s| s.load_n).collect(),
    };
    let diameter = spec.shape.as_ref().map_or(spec.size[0], |s| s.diameter);
    let g = LabGeometry {
        diameter,
        thickness: spec.size[1],
        notch_depth: lab.notch_depth,
        width_w: lab.width_w,
    };
    let cut = lab.cutoff_load;
    let (name, result): (&str, std::result::Result<serde_json::Value, IndexError>) = match lab.test
    {
        LabTest::Scb => (
            "flexibility_index",
            valued(indices::flexibility_index(&curve, &g, cut), |r| {
                r.flexibility_index
            }),
        ),
        LabTest::IdealCt => (
            "ct_index",
            valued(indices::ct_index(&curve, &g, cut), |r| r.ct_index),
        ),
        LabTest::Dct => (
            "fracture_energy_j_per_m2",
            valued(indices::dct_fracture_energy(&curve, &g, cut), |r| {
                r.fracture_energy_j_per_m2
            }),
        ),
        LabTest::Idt => (
            "strength_pa",
            indices::idt_strength(&curve, &g)
                .map(|(p, st)| serde_json::json!({"peak_load_n": p, "value": st})),
        ),
    };
    let mut v = match result {
        Ok(v) => v,
        Err(e) => serde_json::json!({ "undefined": e.to_string() }),
    };
    v["name"] = serde_json::Value::from(name);
    v
}

/// An index's result as JSON with its `value` beside its inputs.
fn valued<T: Serialize>(
    r: std::result::Result<T, IndexError>,
    value: impl Fn(&T) -> f64,
) -> std::result::Result<serde_json::Value, IndexError> {
    r.map(|r| {
        let v = value(&r);
        with_value(serde_json::to_value(r), v)
    })
}

fn with_value(v: serde_json::Result<serde_json::Value>, value: f64) -> serde_json::Value {
    let mut v = v.unwrap_or_default();
    v["value"] = serde_json::Value::from(value);
    v
}

/// `load_displacement.csv`: one row a sample, SI units in the names.
fn record_csv(samples: &[LabSample]) -> String {
    let mut csv = String::from(
        "step,time_s,displacement_m,load_n,support_load_n,damage,kinetic_energy_j,fixture_work_j,cmod_m\n",
    );
    for s in samples {
        // CMOD only with a clip gauge (empty otherwise, never a made-up 0).
        let cmod = s.cmod_m.map_or(String::new(), |c| format!("{c:.9e}"));
        csv.push_str(&format!(
            "{},{:.9e},{:.9e},{:.9e},{:.9e},{:.6e},{:.6e},{:.6e},{cmod}\n",
            s.step,
            s.time_s,
            s.displacement_m,
            s.load_n,
            s.support_load_n,
            s.damage,
            s.kinetic_energy_j,
            s.fixture_work_j
        ));
    }
    csv
}

#[allow(clippy::too_many_arguments)]
fn write_outputs(
    out_dir: &std::path::Path,
    scene: &Scene,
    lab: &LabSetup,
    st: &mut (dyn Stepper + '_),
    samples: &[LabSample],
    end_reason: &str,
    (wall_s, started): (f64, SystemTime),
    contacts: usize,
    particles: usize,
) -> Result<LabReport> {
    let steps = st.steps_done();
    let fixtures = st.fixtures()?;
    let (backend, adapter, precision) = (st.backend(), st.adapter(), st.precision());
    let m = st.model();
    let spec = match &scene.kind {
        crate::scene::SceneKind::Specimen(s) => s,
        crate::scene::SceneKind::TwoParticle(_) => {
            return Err(Error::Run("not a lab scene".into()))
        }
    };
    let csv = record_csv(samples);
    crate::io::write_atomic(&out_dir.join("load_displacement.csv"), csv.as_bytes())?;
    let index = index_json(lab, spec, samples);
    let (peak_load_n, displacement_at_peak_m) = highest(samples);
    let summary = LabSummary {
        scene: scene.name.clone(),
        scene_file: scene.source.display().to_string(),
        test: lab.test.name().into(),
        backend: backend.into(),
        adapter,
        precision: precision.into(),
        dt_s: m.dt,
        dt_critical_s: m.dt_critical.0,
        mass_scaling: m.dynamics.mass_scaling,
        steps,
        wall_s,
        velocity_m_per_s: scene.velocity,
        end_reason: end_reason.into(),
        peak_load_n,
        displacement_at_peak_m,
        final_displacement_m: samples.last().map_or(0.0, |s| s.displacement_m),
        final_damage: samples.last().map_or(0.0, |s| s.damage),
        cutoff_load_n: lab.cutoff_load,
        index,
        fixtures: m
            .fixtures
            .iter()
            .enumerate()
            .map(|(k, f)| FixtureSummary {
                name: f.name.clone(),
                start_m: f.start,
                final_force_n: fixtures
                    .force_on_specimen
                    .get(k)
                    .copied()
                    .unwrap_or_default(),
            })
            .collect(),
        fixture_work_j: fixtures.work,
        fixture_slip_j: fixtures.slip,
        particles,
        contacts,
        contact_updates_per_s: contacts as f64 * steps as f64 / wall_s.max(1e-9),
        gkdem_version: env!("CARGO_PKG_VERSION").into(),
        source_commit: env!("GKDEM_COMMIT").into(),
        command_line: super::embed::command_line(),
        threads: rayon::current_num_threads(),
        started_utc: super::summary::rfc3339(started),
        finished_utc: super::summary::rfc3339(SystemTime::now()),
        temperature_k: scene.temperature_k,
        materials: scene.contacts.materials(),
        at_temperature: scene.contacts.at_temperature(),
    };
    let json = serde_json::to_string_pretty(&summary).map_err(|e| Error::Run(e.to_string()))?;
    crate::io::write_atomic(&out_dir.join("summary.json"), json.as_bytes())?;
    crate::output::lab_plot::load_displacement(
        &out_dir.join("load_displacement.png"),
        &scene.name,
        lab,
        samples,
        &summary.index,
    )?;
    Ok(LabReport {
        out_dir: out_dir.to_path_buf(),
        summary,
        samples: samples.to_vec(),
    })
}
