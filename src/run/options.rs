//! What a run is asked for and what it produced: the backend choice, the
//! run options, and the reports of a specimen or two-particle run.

use std::path::PathBuf;

use crate::record::{Sample, Summary};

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

impl RunReport {
    /// The run in two lines, as `gkdem run` prints it: the summary's
    /// figures and where the outputs are.
    pub fn describe(&self) -> String {
        let s = &self.summary;
        format!(
            "{}: {} steps on {} ({}, Δt = {:.3e} s) in {:.2} s — peak {:.4} MPa at strain {:.5}, final strain {:.5}, damage {:.3} ({})\noutputs in {}",
            s.scene,
            s.steps,
            s.backend,
            s.precision,
            s.dt_s,
            s.wall_s,
            s.peak_stress_pa / 1e6,
            s.strain_at_peak,
            s.final_strain,
            s.final_damage,
            s.end_reason,
            self.out_dir.display()
        )
    }
}
