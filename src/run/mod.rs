//! The driver: backend choice, the run itself, warnings, and its outputs.

pub mod bench;
pub mod budget;
pub mod engine;
mod progress;
pub mod signal;
pub mod specimen;
mod two_particle;

use std::path::{Path, PathBuf};
use std::time::Instant;

pub use crate::record::{Sample, Summary};
pub use progress::Progress;

use crate::error::Result;
use crate::law::Scheme;
use crate::output;
use crate::scene::{Scene, SceneKind};

/// Which backend runs a scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, Default)]
pub enum Backend {
    /// The best available: the GPU when there is one, else the CPU reference.
    #[default]
    Auto,
    /// The f64 CPU reference.
    Cpu,
    /// The wgpu compute path.
    Gpu,
}

/// How to run.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Backend requested.
    pub backend: Backend,
    /// Output folder; default `out/<scene name>/`.
    pub out_dir: Option<PathBuf>,
    /// No progress bar, no log lines.
    pub quiet: bool,
    /// Specimen runs: checkpoint every this many steps.
    pub checkpoint_every: Option<u64>,
    /// The scene after overrides as TOML text (stored in checkpoints).
    pub scene_toml: String,
    /// GPU state precision.
    pub precision: crate::gpu::Precision,
    /// Refuse a run whose estimated memory exceeds this many GiB (default:
    /// the machine's available memory).
    pub max_memory_gib: Option<f64>,
}

/// The result of a two-particle run.
#[derive(Clone, Debug)]
pub struct TwoParticleResult {
    /// Written samples (every `sample_every` steps, the break step and the last).
    pub samples: Vec<Sample>,
    /// Steps run.
    pub steps: u64,
    /// Peak stress over every step (not only the samples), Pa.
    pub peak_stress_pa: f64,
    /// Strain at the peak.
    pub strain_at_peak: f64,
    /// Strain at the end of the run.
    pub final_strain: f64,
    /// Damage at the end of the run.
    pub final_damage: f64,
    /// The step at which the contact broke, if it did.
    pub broken_at_step: Option<u64>,
    /// Sample interval in steps.
    pub sample_every: u64,
    /// A signal stopped the run before its end.
    pub interrupted: bool,
}

/// What a run produced.
#[derive(Clone, Debug)]
pub struct RunReport {
    /// Where the outputs are.
    pub out_dir: PathBuf,
    /// The summary written.
    pub summary: Summary,
    /// The samples written.
    pub samples: Vec<Sample>,
}

/// Warnings a scene deserves before it runs (SPEC §4: the paper scheme at
/// Δt/τ_i ≥ 1 drops the Kelvin unit's compliance).
pub fn scene_warnings(scene: &Scene) -> Vec<String> {
    let mut w = Vec::new();
    let types = [
        ("mastic_mastic", &scene.contacts.mastic_mastic),
        ("aggregate_mastic", &scene.contacts.aggregate_mastic),
        ("aggregate_aggregate", &scene.contacts.aggregate_aggregate),
    ];
    for (name, m) in types {
        let Some(m) = m else { continue };
        if m.scheme != Scheme::Paper {
            continue;
        }
        for (i, ratio) in m.gk.stiff_units(scene.dt, 1.0) {
            w.push(format!(
                "contacts.{name}.kelvin[{i}]: Δt/τ = {ratio:.3} ≥ 1 with the paper scheme: the unit's compliance \
                 is lost (stress errors of several % seen at Δt/τ = 10–100); use scheme = \"exact\" or a smaller Δt"
            ));
        }
    }
    w
}

/// The default output folder of a scene: `out/<name>/`.
pub fn default_out_dir(scene: &Scene) -> PathBuf {
    Path::new("out").join(&scene.name)
}

/// Run a scene and write its outputs.
pub fn run_scene(scene: &Scene, opts: &RunOptions) -> Result<RunReport> {
    let out_dir = opts
        .out_dir
        .clone()
        .unwrap_or_else(|| default_out_dir(scene));
    signal::install();
    signal::reset();
    budget::preflight(scene, budget::memory_limit(opts.max_memory_gib))?;
    if let SceneKind::Specimen(spec) = &scene.kind {
        let sopts = specimen::SpecimenOptions {
            checkpoint_every: opts.checkpoint_every,
            scene_toml: opts.scene_toml.clone(),
            stop_after: None,
        };
        return specimen::run(scene, spec, opts, &sopts, out_dir);
    }
    // The two-particle test is kinematic with a single contact: the CPU
    // reference runs it in well under a second, so `auto` keeps it there;
    // `gpu` runs the WGSL law on it (a cross-check of the port).
    let gpu = match opts.backend {
        Backend::Gpu => Some(crate::gpu::open(opts.precision)?),
        _ => None,
    };
    let (backend_note, adapter) = match (&gpu, opts.backend) {
        (Some(g), _) => (None, g.describe()),
        (None, Backend::Auto) => (
            Some(
                "the two-particle test (one contact, kinematic) runs on the CPU reference"
                    .to_string(),
            ),
            cpu_adapter(),
        ),
        (None, _) => (None, cpu_adapter()),
    };
    let warnings = scene_warnings(scene);
    if !opts.quiet {
        for w in &warnings {
            eprintln!("warning: {w}");
        }
        if let Some(n) = &backend_note {
            eprintln!("note: {n}");
        }
    }
    let _lock = crate::io::DirLock::acquire(&out_dir)?;
    let t0 = Instant::now();
    let result = match &scene.kind {
        SceneKind::TwoParticle(tp) => match &gpu {
            Some(g) => two_particle::run_gpu(scene, tp, g, opts.precision)?,
            None => two_particle::run(scene, tp, opts.quiet)?,
        },
        SceneKind::Specimen(_) => unreachable!("handled above"),
    };
    let wall_s = t0.elapsed().as_secs_f64();
    let model = scene.contacts.mastic_mastic.as_ref().expect("validated");
    let end_reason = match result.broken_at_step {
        _ if result.interrupted => format!(
            "interrupted by a signal at step {} (a two-particle run is short: run it again)",
            result.steps
        ),
        Some(s) => format!("contact broke at step {s}"),
        None => format!("reached time.end_strain = {}", scene.end_strain),
    };
    let summary = Summary {
        scene: scene.name.clone(),
        scene_file: scene.source.display().to_string(),
        backend: if gpu.is_some() { "gpu" } else { "cpu" }.into(),
        adapter,
        precision: if gpu.is_some() {
            opts.precision.name()
        } else {
            "f64"
        }
        .into(),
        backend_note,
        dt_s: scene.dt,
        dt_critical_s: None,
        mass_scaling: 1.0,
        unstable_dt_allowed: false,
        steps: result.steps,
        wall_s,
        velocity_m_per_s: scene.velocity,
        peak_stress_pa: result.peak_stress_pa,
        strain_at_peak: result.strain_at_peak,
        final_strain: result.final_strain,
        final_damage: result.final_damage,
        end_reason,
        laws: vec![model.kind.name().to_string()],
        scheme: format!("{:?}", model.scheme).to_lowercase(),
        contact_updates_per_s: result.steps as f64 / wall_s.max(1e-12),
        warnings,
    };
    output::write_run_outputs(&out_dir, scene, &summary, &result.samples)?;
    if result.interrupted {
        return Err(crate::error::Error::Interrupted(format!(
            "interrupted at step {}: the outputs so far are in {}",
            result.steps,
            out_dir.display()
        )));
    }
    Ok(RunReport {
        out_dir,
        summary,
        samples: result.samples,
    })
}

/// A description of the CPU reference's device.
pub fn cpu_adapter() -> String {
    crate::dem::cpu_adapter()
}
