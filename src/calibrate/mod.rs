//! `gkdem calibrate FILE`: fit scene parameters to measured curves and
//! values with CMA-ES, each generation one sweep (this machine's pool, or
//! one Slurm job array), each evaluation a run folder.
//!
//! Resumable by construction: the optimiser is seeded, so a calibration run
//! again asks for the same points in the same order; a generation's sweep
//! skips its finished runs (the same resolved scene gives the same result,
//! bit for bit) and resumes its checkpointed ones, and the optimiser is
//! told the same values. Nothing but the run folders holds state.
//!
//! The spread reported is an ensemble estimate over every run made: each
//! run weighted by a Gaussian likelihood exp(−n·(J − J_min)/(2·J_min)),
//! with n the effective measured points (1/Σω² of the points' shares of
//! the objective, so a heavily weighted few count as few) and the noise
//! variance taken from the best
//! fit's mean squared residual (J_min) — GrainLearning's weighting of an
//! ensemble. It is an estimate from the points CMA-ES happened to visit,
//! not a sampled posterior; a parameter the targets do not pin shows as a
//! wide spread or a correlation near ±1.

pub mod cmaes;
pub mod file;
mod history;
pub mod objective;
mod report;

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::study::sweep::{self, SweepOptions};
pub use file::{load, Calibration, Parameter};
pub use history::{Evaluation, Generation};

/// How a calibration runs.
#[derive(Debug, Clone, Default)]
pub struct CalibrateOptions {
    /// How each generation's sweep runs (backend, precision, memory).
    pub sweep: SweepOptions,
    /// Output folder (default out/calibrate/<name>/).
    pub out_dir: Option<PathBuf>,
    /// Each generation as one Slurm job array (waits for it).
    pub slurm: Option<crate::study::slurm_settings::SlurmSettings>,
    /// A line per generation on stderr.
    pub verbose: bool,
}

/// What a calibration gives back.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The calibration folder.
    pub dir: PathBuf,
    /// Every evaluation.
    pub evaluations: Vec<Evaluation>,
    /// Every generation.
    pub generations: Vec<Generation>,
    /// Why it stopped.
    pub stop: String,
}

/// The sweep file of one generation: one explicit variant per point.
fn generation_sweep(cal: &Calibration, g: usize, points: &[Vec<f64>]) -> String {
    let mut s = format!(
        "# Generation {g} of calibration `{}` (written by gkdem calibrate).\n[sweep]\nname = \"{}_gen_{g:03}\"\nscene = {}\n",
        cal.name,
        cal.name,
        toml::Value::String(cal.scene.display().to_string())
    );
    for (i, x) in points.iter().enumerate() {
        s.push_str(&format!(
            "\n[[sweep.variant]]\nlabel = \"g{g} #{i}\"\n[sweep.variant.set]\n"
        ));
        for (p, u) in cal.parameters.iter().zip(x) {
            s.push_str(&format!(
                "{} = {}\n",
                toml::Value::String(p.key.clone()),
                file::toml_number(p.from_unit(*u))
            ));
        }
    }
    s
}

fn median(v: &[f64]) -> f64 {
    let mut s: Vec<f64> = v.to_vec();
    s.sort_by(f64::total_cmp);
    if s.is_empty() {
        f64::NAN
    } else {
        s[s.len() / 2]
    }
}

/// Run one generation's points and read back their objectives.
fn evaluate_generation(
    cal: &Calibration,
    dir: &Path,
    g: usize,
    points: &[Vec<f64>],
    opts: &CalibrateOptions,
) -> Result<Vec<Evaluation>> {
    let gdir = dir.join(format!("gen_{g:03}"));
    crate::output::create_dir(&gdir)?;
    let sweep_file = gdir.join("sweep.toml");
    crate::output::write_atomic(&sweep_file, generation_sweep(cal, g, points).as_bytes())?;
    let sw = sweep::load(&sweep_file, &[])?;
    let ran = match &opts.slurm {
        None => sweep::run_local(&sw, Some(&gdir), &opts.sweep).map(|_| ()),
        Some(settings) => {
            crate::study::slurm::submit(&sw, Some(&gdir), &opts.sweep, settings, true)
                .map(|_| ())
                .and_then(|_| sweep::collect(&gdir).map(|_| ()))
        }
    };
    match ran {
        // A failed run is +∞; an interruption stops the calibration (run
        // it again to go on).
        Err(Error::Interrupted(m)) => return Err(Error::Interrupted(m)),
        Err(Error::Run(m)) => eprintln!("calibrate: generation {g}: {m}"),
        Err(e) => return Err(e),
        Ok(()) => {}
    }
    Ok(sw
        .variants
        .iter()
        .zip(points)
        .map(|((v, _), x)| {
            let (objective, misfits) = objective::evaluate(&gdir.join(&v.name), &cal.targets);
            Evaluation {
                generation: g,
                run: format!("gen_{g:03}/{}", v.name),
                parameters: cal
                    .parameters
                    .iter()
                    .zip(x)
                    .map(|(p, u)| p.from_unit(*u))
                    .collect(),
                objective,
                misfits,
            }
        })
        .collect())
}

/// Stop once the search distribution is narrower than this of every
/// parameter's span: below it the runs differ by less than they are worth.
const TOL_UNIT: f64 = 1e-4;

/// What the runs of a calibration folder were made from: the base scene
/// as loaded (materials inlined) and the backend. A finished run is reused
/// only when this is unchanged — an edited base scene (or another backend)
/// would otherwise be answered with the old runs.
fn run_basis(cal: &Calibration, opts: &CalibrateOptions) -> Result<String> {
    use sha2::{Digest, Sha256};
    let (_, text) = crate::scene::load_with_toml(&cal.scene, &[])?;
    let basis = format!(
        "{text}\nbackend = {:?}\nprecision = {:?}\n",
        opts.sweep.backend, opts.sweep.precision
    );
    Ok(Sha256::digest(basis.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect())
}

/// Refuse a folder whose runs were made from another basis; record it in
/// a fresh one.
fn check_basis(dir: &Path, cal: &Calibration, opts: &CalibrateOptions) -> Result<()> {
    let path = dir.join("runs_basis.sha256");
    let now = run_basis(cal, opts)?;
    match std::fs::read_to_string(&path) {
        Ok(before) if before.trim() != now => Err(Error::Usage(format!(
            "{}: its runs were made from another base scene or backend than {} with --backend {:?} \
             now; reusing them would answer with the old scene. Give another --out, or delete the folder",
            dir.display(),
            cal.scene.display(),
            opts.sweep.backend
        ))),
        Ok(_) => Ok(()),
        Err(_) => crate::output::write_atomic(&path, format!("{now}\n").as_bytes()),
    }
}

/// Run (or go on with) the calibration `cal`.
pub fn run(cal: &Calibration, opts: &CalibrateOptions) -> Result<Outcome> {
    let dir = opts
        .out_dir
        .clone()
        .unwrap_or_else(|| Path::new("out").join("calibrate").join(&cal.name));
    crate::output::create_dir(&dir)?;
    check_basis(&dir, cal, opts)?;
    let start: Vec<f64> = cal.parameters.iter().map(|p| p.to_unit(p.start)).collect();
    let mut es = cmaes::CmaEs::new(&start, cal.sigma0, cal.population, cal.seed);
    let mut evaluations: Vec<Evaluation> = Vec::new();
    let mut generations: Vec<Generation> = Vec::new();
    let mut stop = format!("the budget of {} generations was spent", cal.generations);
    for g in 0..cal.generations {
        let points = es.ask();
        let evals = evaluate_generation(cal, &dir, g, &points, opts)?;
        let values: Vec<f64> = evals.iter().map(|e| e.objective).collect();
        es.tell(&values);
        evaluations.extend(evals);
        let best_so_far = evaluations
            .iter()
            .map(|e| e.objective)
            .fold(f64::INFINITY, f64::min);
        generations.push(Generation {
            generation: g,
            best: values.iter().copied().fold(f64::INFINITY, f64::min),
            median: median(&values),
            best_so_far,
            mean: cal
                .parameters
                .iter()
                .zip(es.mean.iter())
                .map(|(p, u)| p.from_unit(*u))
                .collect(),
            spread_unit: es.spread(),
            correlation: history::correlation(&es.covariance()),
        });
        report::write(cal, &dir, &evaluations, &generations, "running")?;
        if opts.verbose {
            eprintln!(
                "calibrate {}: generation {}/{}, best {:.4e} (this generation {:.4e}), spread {:.2e} of the bounds",
                cal.name,
                g + 1,
                cal.generations,
                best_so_far,
                generations[g].best,
                es.spread().iter().copied().fold(0.0, f64::max)
            );
        }
        if evaluations.iter().all(|e| !e.objective.is_finite()) && g >= 1 {
            return Err(Error::Run(format!(
                "calibrate {}: no run gave a value in two generations; look at {}",
                cal.name,
                dir.join("gen_000").display()
            )));
        }
        if es.spread().iter().all(|s| *s < TOL_UNIT) {
            stop = format!(
                "converged: the search narrowed below {TOL_UNIT:e} of every parameter's bounds"
            );
            break;
        }
    }
    report::write(cal, &dir, &evaluations, &generations, &stop)?;
    Ok(Outcome {
        dir,
        evaluations,
        generations,
        stop,
    })
}
