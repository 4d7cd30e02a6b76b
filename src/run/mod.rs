//! The driver: backend choice, the run itself, warnings, and its outputs.

pub mod backend;
pub mod bench;
mod book;
pub use book::post_peak_stop;
pub mod budget;
pub mod engine;
mod progress;
mod resume;
pub mod signal;
pub mod specimen;
mod summary;
pub use summary::rfc3339;
mod two_particle;

use std::path::{Path, PathBuf};

pub use crate::record::{Sample, Summary};
pub use progress::{Progress, PROGRESS_FILE};

use crate::error::Result;
use crate::law::Scheme;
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

impl Backend {
    /// The command-line name (`--backend NAME`).
    pub fn name(self) -> &'static str {
        match self {
            Backend::Auto => "auto",
            Backend::Cpu => "cpu",
            Backend::Gpu => "gpu",
        }
    }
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
    /// Specimen runs: checkpoint every this many steps (SIGINT, SIGTERM
    /// and SIGHUP always write one).
    pub checkpoint_every: Option<u64>,
    /// The scene after overrides as TOML text (stored in checkpoints).
    pub scene_toml: String,
    /// GPU state precision.
    pub precision: crate::gpu::Precision,
    /// The `--set` overrides as given (recorded in summary.json).
    pub overrides: Vec<String>,
    /// Specimen runs: stop after this many steps of this process, with a
    /// checkpoint (tests of the checkpoint split).
    pub stop_after: Option<u64>,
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
    // Values outside their plausible range that the scene allows.
    let mut w = scene.out_of_range.clone();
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
    signal::check("set-up (reading the scene)")?;
    backend::check_request(opts)?;
    budget::preflight(scene, budget::memory_limit(opts.max_memory_gib))?;
    match &scene.kind {
        SceneKind::Specimen(spec) => specimen::run(scene, spec, opts, out_dir),
        SceneKind::TwoParticle(tp) => two_particle::run_scene(scene, tp, opts, out_dir),
    }
}
