//! The `gkdem` command line: parse, call the library, print.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[path = "main/calibrate_cmd.rs"]
mod calibrate_cmd;
#[path = "main/material_cmd.rs"]
mod material_cmd;

use gkdem::gpu::Precision;
use gkdem::run::{Backend, RunOptions};

#[derive(Parser)]
#[command(
    name = "gkdem",
    version,
    about = "DEM fracture simulation of asphalt materials (GK viscoelastic damage contacts)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// The specimen cache folder (default: $GKDEM_CACHE, else `cache/`
    /// beside the output folder).
    #[arg(long, global = true, value_name = "DIR")]
    cache: Option<PathBuf>,
    /// Plots as PNG (default), SVG (vector, for papers) or both.
    #[arg(long, global = true, value_enum, default_value_t = gkdem::output::plot::PlotFormat::Png)]
    plot_format: gkdem::output::plot::PlotFormat,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene and write its outputs under out/<scene name>/ (or --out).
    Run(RunArgs),
    /// Continue an interrupted or checkpointed specimen run in DIR.
    Resume(ResumeArgs),
    /// Time the stepper on a specimen scene: prints `contact_updates_per_s: X` last.
    Bench(BenchArgs),
    /// List the GPU adapters with their backends, features and limits.
    Info,
    /// Compare faster settings (2Δt, 4Δt with mass scaling, GPU f32/f64) with
    /// the CPU f64 reference: table and plot of error against run time.
    ErrorVsTime(ErrorVsTimeArgs),
    /// Validate a scene file without running it: the same checks as `run`
    /// (values, step count, memory estimate, the specimen and Δt_c).
    Check(CheckArgs),
    /// Generate (or load from out/cache/) the specimen of a scene and report its statistics.
    Specimen(SpecimenArgs),
    /// Run a study file (a paper figure's variants; the same as `gkdem
    /// sweep` on it) and plot them in the figure's panels.
    Study(SweepArgs),
    /// Run a parameter sweep (a grid, zipped lists, variants) on this
    /// machine; re-running skips finished variants and resumes checkpointed
    /// ones; then collect.
    Sweep(SweepArgs),
    /// Gather a sweep folder's finished variants into results.csv,
    /// results.md and overlay.png.
    Collect(CollectArgs),
    /// Materials: show what a material file's contacts will do at a
    /// temperature (|E*|, φ, creep compliance, relaxation modulus).
    #[command(subcommand)]
    Material(material_cmd::MaterialCommand),
    /// Fit scene parameters to measured curves and values (CMA-ES, each
    /// generation one sweep here or one Slurm job array); resumable.
    Calibrate(calibrate_cmd::CalibrateArgs),
    /// Run the paper's cases to their ends (each resumable, in
    /// out/reproduce/<case>/) and write RESULTS.md beside the paper's numbers.
    Reproduce(ReproduceArgs),
}

/// Arguments of `gkdem reproduce`.
#[derive(clap::Args)]
struct ReproduceArgs {
    /// Cases or groups to run, in the order given (default: all, cheapest
    /// first); see --list.
    pub cases: Vec<String>,
    /// List every case with where it stands and its estimated steps and
    /// contact updates to the end (divide by `gkdem bench`'s rate for a
    /// run time); run nothing.
    #[arg(long)]
    pub list: bool,
    /// The cases' run folders go under this folder.
    #[arg(long, default_value = "out/reproduce")]
    pub out: PathBuf,
    /// Copy each case's small outputs into DIR/results/<case>/ and write
    /// DIR/RESULTS.md from everything published there (`--publish docs`
    /// in the gkdem checkout); else the report is OUT/RESULTS.md.
    #[arg(long, value_name = "DIR")]
    pub publish: Option<PathBuf>,
    /// The scenarios folder (holding paper/).
    #[arg(long, default_value = "scenarios", value_name = "DIR")]
    pub scenarios: PathBuf,
    /// Only publish what the run folders hold and rewrite the report.
    #[arg(long)]
    pub report_only: bool,
    /// Publish even from a binary built from uncommitted code or into a
    /// work tree with uncommitted changes (a scratch publication: its
    /// summaries record the `-dirty` commit). Without it such a --publish
    /// is refused, so docs/results/ can always be rebuilt from git.
    #[arg(long)]
    pub allow_dirty: bool,
    /// Start the chosen cases over from step 0, finished ones too (their run
    /// folders are deleted first); needed for a stale or failed case.
    #[arg(long)]
    pub fresh: bool,
    /// Backend of every run.
    #[arg(long, value_enum, default_value_t = Backend::Auto)]
    pub backend: Backend,
    /// GPU state precision.
    #[arg(long, value_enum, default_value_t = Precision::Auto)]
    pub precision: Precision,
    /// Checkpoint every N steps in specimen cases.
    #[arg(long, value_name = "N", default_value_t = gkdem::study::reproduce::DEFAULT_CHECKPOINT_EVERY,
          value_parser = clap::value_parser!(u64).range(1..))]
    pub checkpoint_every: u64,
    /// No progress bars.
    #[arg(long)]
    pub quiet: bool,
}

/// Arguments of `gkdem sweep`.
#[derive(clap::Args)]
struct SweepArgs {
    /// The sweep file (TOML).
    pub sweep: PathBuf,
    /// Output folder (default out/<sweep name>/).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// List the variants and their folders; run nothing.
    #[arg(long)]
    pub dry_run: bool,
    /// Backend for every variant.
    #[arg(long, value_enum, default_value_t = Backend::Auto)]
    pub backend: Backend,
    /// GPU state precision for every variant.
    #[arg(long, value_enum, default_value_t = Precision::Auto)]
    pub precision: Precision,
    /// Override a scene key of every variant: --set key.path=VALUE, repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Refuse variants estimated to need more memory (GiB).
    #[arg(long, value_name = "GIB", value_parser = positive_gib)]
    pub max_memory: Option<f64>,
    /// No per-variant lines.
    #[arg(long)]
    pub quiet: bool,
    /// Submit the unfinished variants to Slurm as one job array instead of
    /// running them here (`[sweep.slurm]` in the sweep file sets defaults).
    #[arg(long)]
    pub slurm: bool,
    /// Slurm: wait for the array to end (`sbatch --wait`), then collect.
    #[arg(long, requires = "slurm")]
    pub wait: bool,
    /// Slurm: the partition.
    #[arg(long, requires = "slurm")]
    pub partition: Option<String>,
    /// Slurm: each task's time limit (`02:00:00`, `1-00:00:00`).
    #[arg(long, requires = "slurm")]
    pub time: Option<String>,
    /// Slurm: CPUs (and rayon threads) per task (default 1).
    #[arg(long, requires = "slurm", value_parser = clap::value_parser!(u32).range(1..))]
    pub cpus_per_task: Option<u32>,
    /// Slurm: GPUs per task (for --backend gpu).
    #[arg(long, requires = "slurm", value_parser = clap::value_parser!(u32).range(1..))]
    pub gpus_per_task: Option<u32>,
    /// Slurm: memory per task (`4G`).
    #[arg(long, requires = "slurm")]
    pub mem: Option<String>,
    /// Slurm: a further sbatch option, as given (repeatable).
    #[arg(
        long = "sbatch-arg",
        requires = "slurm",
        allow_hyphen_values = true,
        value_name = "OPTION"
    )]
    pub sbatch_args: Vec<String>,
    /// Write a checkpoint every N steps in each variant.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub checkpoint_every: Option<u64>,
}

/// Arguments of `gkdem collect`.
#[derive(clap::Args)]
struct CollectArgs {
    /// The sweep's output folder (holding sweep.json).
    pub dir: PathBuf,
}

/// Arguments of `gkdem run`.
#[derive(clap::Args)]
struct RunArgs {
    /// The scene file (TOML); without one, the embedded default (a small
    /// notched GK-Bilinear mastic specimen pulled until it cracks).
    pub scene: Option<PathBuf>,
    /// Backend: auto (GPU if available, else CPU), cpu or gpu.
    #[arg(long, value_enum, default_value_t = Backend::Auto)]
    pub backend: Backend,
    /// Output folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// No progress bar and no log lines.
    #[arg(long)]
    pub quiet: bool,
    /// Override a scene key: --set key.path=VALUE (TOML syntax), repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// GPU state precision (f64 needs an adapter with SHADER_F64).
    #[arg(long, value_enum, default_value_t = Precision::Auto)]
    pub precision: Precision,
    /// Specimen scenes: write a checkpoint every N steps (SIGINT, SIGTERM
    /// and SIGHUP always write one).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub checkpoint_every: Option<u64>,
    /// Refuse a run estimated to need more memory (GiB; default: what
    /// the machine has available).
    #[arg(long, value_name = "GIB", value_parser = positive_gib)]
    pub max_memory: Option<f64>,
}

/// Arguments of `gkdem resume`.
#[derive(clap::Args)]
struct ResumeArgs {
    /// The run's output folder (holding checkpoint.bin).
    pub dir: PathBuf,
    /// Backend: auto, cpu or gpu (a checkpoint is f64 and continues on either).
    #[arg(long, value_enum, default_value_t = Backend::Auto)]
    pub backend: Backend,
    /// GPU state precision.
    #[arg(long, value_enum, default_value_t = Precision::Auto)]
    pub precision: Precision,
    /// No progress bar and no log lines.
    #[arg(long)]
    pub quiet: bool,
    /// Change when the run ends or what it writes: time.end_strain,
    /// time.stop_below_peak_fraction, output.* (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Refuse a run estimated to need more memory (GiB).
    #[arg(long, value_name = "GIB", value_parser = positive_gib)]
    pub max_memory: Option<f64>,
}

/// Arguments of `gkdem bench`.
#[derive(clap::Args)]
struct BenchArgs {
    /// The scene file (TOML) with a [specimen] section.
    pub scene: PathBuf,
    /// Backend: auto (hardware GPU if any, else CPU), cpu or gpu.
    #[arg(long, value_enum, default_value_t = Backend::Auto)]
    pub backend: Backend,
    /// GPU state precision.
    #[arg(long, value_enum, default_value_t = Precision::Auto)]
    pub precision: Precision,
    /// Steps to time (after a short warm-up), each round.
    #[arg(long, default_value_t = 2000, value_parser = clap::value_parser!(u64).range(1..))]
    pub steps: u64,
    /// Timed rounds of `--steps` each, one continuing run: each round's
    /// rate is printed and `contact_updates_per_s` is their median (a
    /// shared machine's neighbours slow some rounds down).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub rounds: u32,
    /// Also write bench.json into this folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Override a scene key: --set key.path=VALUE, repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Print only the last line (`contact_updates_per_s: X`).
    #[arg(long)]
    pub quiet: bool,
}

/// Arguments of `gkdem error-vs-time`.
#[derive(clap::Args)]
struct ErrorVsTimeArgs {
    /// The scene file (TOML) — or a run folder with a checkpoint: then the
    /// GPU precisions step `--steps` steps from its state against the CPU
    /// f64 reference (the run's own Δt and loading rate, late in the run).
    pub scene: PathBuf,
    /// Steps from the checkpoint of a run folder (default 20,000: at the
    /// paper's Δt and rate 0.0075 % of strain, long enough for f32's drift
    /// to show, short enough for lavapipe).
    #[arg(long, value_name = "N")]
    pub steps: Option<u64>,
    /// Output folder (default out/<scene name>_error_vs_time/).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Override a scene key: --set key.path=VALUE, repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// No per-setting lines.
    #[arg(long)]
    pub quiet: bool,
}

/// Arguments of `gkdem check`.
#[derive(clap::Args)]
struct CheckArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Override a scene key: --set key.path=VALUE, repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Refuse a run estimated to need more memory (GiB).
    #[arg(long, value_name = "GIB", value_parser = positive_gib)]
    pub max_memory: Option<f64>,
    /// Also check that this backend can run the scene (`gpu`: an adapter,
    /// with SHADER_F64 for `--precision f64`).
    #[arg(long, value_enum, default_value_t = Backend::Auto)]
    pub backend: Backend,
    /// GPU state precision to check for.
    #[arg(long, value_enum, default_value_t = Precision::Auto)]
    pub precision: Precision,
    /// No output but errors (the exit code says ok).
    #[arg(long)]
    pub quiet: bool,
}

/// Arguments of `gkdem specimen`.
#[derive(clap::Args)]
struct SpecimenArgs {
    /// The scene file (TOML) with a [specimen] section.
    pub scene: PathBuf,
    /// Output folder (default out/<scene name>/).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also write particles.vtu and contacts.vtu (VTK XML) for ParaView.
    #[arg(long)]
    pub vtk: bool,
    /// Override a scene key: --set key.path=VALUE, repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Print nothing (the files are written all the same).
    #[arg(long)]
    pub quiet: bool,
}

/// More threads than this from RAYON_NUM_THREADS is a typo, not a machine.
const MAX_THREADS: usize = 1024;

fn positive_gib(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v > 0.0 && v.is_finite() => Ok(v),
        _ => Err(format!("`{s}` is not a positive number of GiB")),
    }
}

/// Size the thread pool from RAYON_NUM_THREADS (or the cores), refusing a
/// value that is not a count or is beyond any machine.
fn thread_pool() -> Result<(), String> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Ok(v) = std::env::var("RAYON_NUM_THREADS") {
        match v.trim().parse::<usize>() {
            Ok(n) if n <= MAX_THREADS => b = b.num_threads(n),
            _ => {
                return Err(format!(
                    "RAYON_NUM_THREADS=`{}`: must be a thread count from 0 (all cores) to {MAX_THREADS}",
                    gkdem::error::shorten_values(&v)
                ))
            }
        }
    }
    b.build_global()
        .map_err(|e| format!("cannot start the thread pool: {e}"))
}

fn main() -> ExitCode {
    // Rust ignores SIGPIPE, so a print into a closed pipe (`gkdem … | head`)
    // would panic; the default action ends the process quietly instead.
    #[cfg(unix)]
    // SAFETY: setting a signal's disposition to the default before any
    // thread starts has no preconditions.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    // First thing: a signal at any later moment (parsing, packing,
    // tessellation, upload, stepping, writing) is seen and ends the
    // command with exit 130, never lost to the default action or a reset.
    gkdem::io::signal::install();
    let cli = Cli::parse();
    if let Err(m) = thread_pool() {
        eprintln!("error: {m}");
        return ExitCode::from(2);
    }
    match run(cli) {
        // A signal that came too late to stop the work (while the last
        // outputs were written) still ends in 130: the scheduler asked the
        // job to stop, and the outputs on disk are complete.
        Ok(()) if gkdem::io::signal::interrupted() => {
            eprintln!("interrupted by a signal as the command finished; its outputs are complete");
            ExitCode::from(130)
        }
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let code = e
                .downcast_ref::<gkdem::Error>()
                .map(gkdem::Error::exit_code)
                .unwrap_or(1);
            eprintln!("error: {e:#}");
            ExitCode::from(code as u8)
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    gkdem::output::plot::set_format(cli.plot_format);
    // A bad GKDEM_SIMD is refused before anything runs.
    gkdem::dem::lanes::SimdLevel::detect().map_err(gkdem::error::Error::Usage)?;
    if let Some(dir) = cli.cache {
        gkdem::specimen::set_cache_dir(dir);
    }
    // Specimen generation prints progress on stderr after 2 s unless --quiet.
    gkdem::specimen::set_quiet(match &cli.command {
        Command::Run(a) => a.quiet,
        Command::Resume(a) => a.quiet,
        Command::Bench(a) => a.quiet,
        Command::ErrorVsTime(a) => a.quiet,
        Command::Check(a) => a.quiet,
        Command::Specimen(a) => a.quiet,
        Command::Study(a) | Command::Sweep(a) => a.quiet,
        Command::Reproduce(a) => a.quiet,
        Command::Material(c) => c.quiet(),
        Command::Calibrate(a) => a.quiet,
        Command::Info | Command::Collect(_) => false,
    });
    match cli.command {
        Command::Run(args) => cmd_run(args),
        Command::Resume(args) => cmd_resume(args),
        Command::Bench(args) => cmd_bench(args),
        Command::ErrorVsTime(args) => cmd_error_vs_time(args),
        Command::Info => cmd_info(),
        Command::Check(args) => cmd_check(args),
        Command::Specimen(args) => cmd_specimen(args),
        // A study file is a sweep whose variants name their scenes and panels.
        Command::Study(args) => cmd_sweep(args),
        Command::Sweep(args) => cmd_sweep(args),
        Command::Collect(args) => cmd_collect(args),
        Command::Reproduce(args) => cmd_reproduce(args),
        Command::Material(c) => c.run(),
        Command::Calibrate(a) => calibrate_cmd::run(a),
    }
}

fn cmd_run(args: RunArgs) -> anyhow::Result<()> {
    let RunArgs {
        scene,
        backend,
        out,
        quiet,
        set,
        precision,
        checkpoint_every,
        max_memory,
    } = args;
    let (sc, scene_toml) = match &scene {
        Some(path) => gkdem::scene::load_with_toml(path, &set)?,
        None => gkdem::scene::load_default_with_toml(&set)?,
    };
    let opts = RunOptions {
        backend,
        out_dir: out,
        quiet,
        checkpoint_every,
        scene_toml,
        precision,
        max_memory_gib: max_memory,
        stop_after: None,
        overrides: set.clone(),
    };
    if sc.lab.is_some() {
        let report = gkdem::run::run_lab_scene(&sc, &opts)?;
        println!("{}", report.describe());
        return Ok(());
    }
    let report = gkdem::run::run_scene(&sc, &opts)?;
    print_report(&report, quiet);
    Ok(())
}

fn cmd_resume(args: ResumeArgs) -> anyhow::Result<()> {
    let ResumeArgs {
        dir,
        backend,
        precision,
        quiet,
        set,
        max_memory,
    } = args;
    let opts = RunOptions {
        backend,
        quiet,
        precision,
        max_memory_gib: max_memory,
        overrides: set.clone(),
        ..Default::default()
    };
    if gkdem::run::lab_resume::is_lab_run(&dir) {
        use gkdem::run::lab_resume::{resume, LabResume};
        match resume(&dir, &opts)? {
            LabResume::Ran(report) => println!("{}", report.describe()),
            LabResume::Finished(why) => {
                println!("{}: finished before ({why}); nothing to do", dir.display())
            }
        }
        return Ok(());
    }
    let report = gkdem::run::resume_with(&dir, &opts, None, &set)?;
    print_report(&report, quiet);
    Ok(())
}

fn cmd_bench(args: BenchArgs) -> anyhow::Result<()> {
    let BenchArgs {
        scene,
        backend,
        precision,
        steps,
        rounds,
        out,
        set,
        quiet,
    } = args;
    let sc = gkdem::scene::load(&scene, &set)?;
    let b = gkdem::run::bench::run(&sc, steps, rounds, backend, precision)?;
    if let Some(dir) = out {
        gkdem::output::create_dir(&dir)?;
        gkdem::output::write_json(&dir.join("bench.json"), &b)?;
    }
    if quiet {
        println!("contact_updates_per_s: {:.4e}", b.contact_updates_per_s);
        return Ok(());
    }
    print!("{}", b.report(&sc.name));
    Ok(())
}

fn cmd_error_vs_time(args: ErrorVsTimeArgs) -> anyhow::Result<()> {
    let ErrorVsTimeArgs {
        scene,
        steps,
        out,
        set,
        quiet,
    } = args;
    let (dir, md) = gkdem::study::errors::run(&scene, steps, &set, out.as_deref(), quiet)?;
    if !quiet {
        println!("{md}");
        println!("outputs in {}", dir.display());
    }
    Ok(())
}

fn cmd_info() -> anyhow::Result<()> {
    print!("{}", gkdem::run::info::describe_machine());
    Ok(())
}

fn cmd_check(args: CheckArgs) -> anyhow::Result<()> {
    let CheckArgs {
        scene,
        set,
        max_memory,
        backend,
        precision,
        quiet,
    } = args;
    let sc = gkdem::scene::load(&scene, &set)?;
    if !quiet {
        for w in gkdem::run::scene_warnings(&sc) {
            eprintln!("warning: {w}");
        }
    }
    let checked = gkdem::run::check::check(&sc, max_memory, backend, precision, |est| {
        // The estimate before the (possibly long) specimen generation.
        if let Some(s) = est.specimen_summary().filter(|_| !quiet) {
            eprintln!("{}: {s}", scene.display());
        }
    })?;
    if !quiet {
        println!("{}", checked.line(&scene, &sc));
    }
    Ok(())
}

fn cmd_specimen(args: SpecimenArgs) -> anyhow::Result<()> {
    let SpecimenArgs {
        scene,
        out,
        vtk,
        set,
        quiet,
    } = args;
    let sc = gkdem::scene::load(&scene, &set)?;
    let (dir, text) = gkdem::run::packing_report::write_specimen_report(&sc, out, vtk)?;
    if !quiet {
        print!("{text}");
        println!("outputs in {}", dir.display());
    }
    Ok(())
}

fn cmd_sweep(args: SweepArgs) -> anyhow::Result<()> {
    let SweepArgs {
        sweep,
        out,
        dry_run,
        backend,
        precision,
        set,
        max_memory,
        quiet,
        slurm,
        wait,
        partition,
        time,
        cpus_per_task,
        gpus_per_task,
        mem,
        sbatch_args,
        checkpoint_every,
    } = args;
    let sw = gkdem::study::sweep::load(&sweep, &set)?;
    let slurm_settings = sw.slurm.overridden_by(&gkdem::study::slurm::SlurmSettings {
        partition,
        time,
        cpus_per_task,
        gpus_per_task,
        mem,
        checkpoint_every,
        sbatch_args,
    });
    let dir = out
        .clone()
        .unwrap_or_else(|| std::path::Path::new("out").join(&sw.name));
    if dry_run {
        let slurm_script = slurm.then_some((backend, precision, &slurm_settings));
        print!("{}", gkdem::study::slurm::dry_run(&sw, &dir, slurm_script));
        return Ok(());
    }
    let opts = gkdem::study::sweep::SweepOptions {
        backend,
        precision,
        quiet,
        max_memory_gib: max_memory,
        checkpoint_every,
    };
    if slurm {
        let done = gkdem::study::slurm::submit(&sw, out.as_deref(), &opts, &slurm_settings, wait)?;
        print!("{}", done.describe(&sw.name, wait));
        return Ok(());
    }
    if !quiet {
        eprintln!(
            "sweep {}: {} variants on {} threads",
            sw.name,
            sw.variants.len(),
            rayon::current_num_threads()
        );
    }
    let dir = gkdem::study::sweep::run_local(&sw, out.as_deref(), &opts)?;
    if !quiet {
        println!(
            "{}",
            std::fs::read_to_string(dir.join("results.md")).unwrap_or_default()
        );
        println!("outputs in {}", dir.display());
    }
    Ok(())
}

fn cmd_collect(args: CollectArgs) -> anyhow::Result<()> {
    let n = gkdem::study::sweep::collect(&args.dir)?;
    println!(
        "{}: {n} finished variants in results.csv, results.md, overlay.png",
        args.dir.display()
    );
    Ok(())
}

fn cmd_reproduce(args: ReproduceArgs) -> anyhow::Result<()> {
    use gkdem::study::reproduce as rp;
    let ReproduceArgs {
        cases,
        list,
        out,
        publish,
        scenarios,
        report_only,
        allow_dirty,
        fresh,
        backend,
        precision,
        checkpoint_every,
        quiet,
    } = args;
    if !scenarios.join("paper").is_dir() {
        return Err(gkdem::Error::Usage(format!(
            "--scenarios {}: no paper/ folder there (run from the gkdem checkout, or give the scenarios folder)",
            scenarios.display()
        ))
        .into());
    }
    let opts = rp::ReproduceOptions {
        scenarios,
        out,
        publish,
        backend,
        precision,
        checkpoint_every,
        fresh,
        quiet,
        allow_dirty,
    };
    let chosen = rp::select(&cases)?;
    if list {
        print!("{}", rp::list_table(&chosen, &opts)?);
        return Ok(());
    }
    if report_only {
        let (report, kept) = rp::refresh_report(&chosen, &opts)?;
        for (id, why) in kept {
            eprintln!("{id:<32} {why}");
        }
        println!("report: {}", report.display());
        return Ok(());
    }
    let (report, failures) = rp::run(&chosen, &opts, |c, notice| match notice {
        rp::Notice::Progress(what) if !quiet => eprintln!("{:<32} {what}", c.id),
        rp::Notice::Progress(_) => {}
        rp::Notice::Warning(what) => eprintln!("{:<32} {what}", c.id),
    })?;
    println!("report: {}", report.display());
    if let Some(e) = rp::failures_error(&failures, chosen.len()) {
        return Err(e.into());
    }
    Ok(())
}

/// A report (unless `quiet`) and where the outputs are.
pub(crate) fn print_outputs(md: &str, dir: &std::path::Path, quiet: bool) {
    if !quiet {
        println!("{md}");
    }
    println!("outputs in {}", dir.display());
}

fn print_report(report: &gkdem::run::RunReport, quiet: bool) {
    if !quiet {
        println!("{}", report.describe());
    }
}
