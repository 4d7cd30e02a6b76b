//! `gkdem calibrate FILE`: its arguments and dispatch (the work is in
//! `gkdem::calibrate`).

use std::path::PathBuf;

use gkdem::gpu::Precision;
use gkdem::run::Backend;

/// Arguments of `gkdem calibrate`.
#[derive(clap::Args)]
pub(crate) struct CalibrateArgs {
    /// The calibration file (TOML): base scene, parameters with bounds,
    /// targets, optimiser.
    file: PathBuf,
    /// Output folder (default out/calibrate/<name>/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Check the file (bounds, targets, the base scene at the start and at
    /// both bounds) and run nothing.
    #[arg(long)]
    check: bool,
    /// Backend of every run.
    #[arg(long, value_enum, default_value_t = Backend::Auto)]
    backend: Backend,
    /// GPU state precision of every run.
    #[arg(long, value_enum, default_value_t = Precision::Auto)]
    precision: Precision,
    /// Refuse runs estimated to need more memory (GiB).
    #[arg(long, value_name = "GIB", value_parser = super::positive_gib)]
    max_memory: Option<f64>,
    /// No per-generation lines.
    #[arg(long)]
    pub(crate) quiet: bool,
    /// Each generation as one Slurm job array (waits for it to end).
    #[arg(long)]
    slurm: bool,
    /// Slurm: the partition.
    #[arg(long, requires = "slurm")]
    partition: Option<String>,
    /// Slurm: each task's time limit (`02:00:00`).
    #[arg(long, requires = "slurm")]
    time: Option<String>,
    /// Slurm: CPUs (and rayon threads) per task (default 1).
    #[arg(long, requires = "slurm", value_parser = clap::value_parser!(u32).range(1..))]
    cpus_per_task: Option<u32>,
    /// Write a checkpoint every N steps in each run.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    checkpoint_every: Option<u64>,
}

pub(crate) fn run(args: CalibrateArgs) -> anyhow::Result<()> {
    let cal = gkdem::calibrate::load(&args.file)?;
    if args.check {
        println!(
            "{}: ok ({}: {} parameters, {} targets, base scene {}; at most {} generations)",
            args.file.display(),
            cal.name,
            cal.parameters.len(),
            cal.targets.len(),
            cal.scene.display(),
            cal.generations
        );
        return Ok(());
    }
    let slurm = args.slurm.then(|| gkdem::study::slurm::SlurmSettings {
        partition: args.partition.clone(),
        time: args.time.clone(),
        cpus_per_task: args.cpus_per_task,
        checkpoint_every: args.checkpoint_every,
        ..Default::default()
    });
    let opts = gkdem::calibrate::CalibrateOptions {
        sweep: gkdem::study::sweep::SweepOptions {
            backend: args.backend,
            precision: args.precision,
            quiet: true,
            max_memory_gib: args.max_memory,
            checkpoint_every: args.checkpoint_every,
        },
        out_dir: args.out,
        slurm,
        verbose: !args.quiet,
    };
    let done = gkdem::calibrate::run(&cal, &opts)?;
    let best = done
        .evaluations
        .iter()
        .filter(|e| e.objective.is_finite())
        .min_by(|a, b| a.objective.total_cmp(&b.objective));
    if let Some(b) = best {
        println!(
            "calibrate {}: {} after {} runs; best objective {:.4e} ({})",
            cal.name,
            done.stop,
            done.evaluations.len(),
            b.objective,
            b.run
        );
        for (p, v) in cal.parameters.iter().zip(&b.parameters) {
            println!("  {} = {} {}", p.key, v / p.unit_factor, p.unit);
        }
    }
    println!("report in {}", done.dir.join("calibration.md").display());
    Ok(())
}
