//! `calibration.json`, `calibration.md` and the plots, rewritten after
//! every generation (an interrupted calibration leaves its progress).

use std::fmt::Write as _;
use std::path::Path;

use super::file::{Calibration, Parameter};
use super::history::{Evaluation, Generation};
use super::objective::{self, Quantity, Target};
use crate::error::Result;
use crate::output::{self, calibration_plot};

/// The ensemble estimate of the parameters (module docs): weighted mean,
/// standard deviation and correlations, SI.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Spread {
    /// What the spread is.
    pub what: &'static str,
    /// Weighted mean, SI.
    pub mean: Vec<f64>,
    /// Weighted standard deviation, SI.
    pub std: Vec<f64>,
    /// Correlation matrix.
    pub correlation: Vec<Vec<f64>>,
    /// Effective number of runs carrying the weight (1/Σw²).
    pub effective_runs: f64,
    /// The effective measured points n of the likelihood (1/Σω²).
    pub points: f64,
}

pub fn spread(evals: &[Evaluation], targets: &[Target]) -> Option<Spread> {
    let ok: Vec<&Evaluation> = evals.iter().filter(|e| e.objective.is_finite()).collect();
    let j_min = ok.iter().map(|e| e.objective).fold(f64::INFINITY, f64::min);
    if ok.is_empty() {
        return None;
    }
    let n = objective::effective_points(targets);
    let w: Vec<f64> = ok
        .iter()
        .map(|e| {
            if j_min > 0.0 {
                (-n * (e.objective - j_min) / (2.0 * j_min)).exp()
            } else if e.objective == 0.0 {
                1.0
            } else {
                0.0
            }
        })
        .collect();
    let sum: f64 = w.iter().sum();
    let w: Vec<f64> = w.iter().map(|x| x / sum).collect();
    let d = ok[0].parameters.len();
    let mean: Vec<f64> = (0..d)
        .map(|k| ok.iter().zip(&w).map(|(e, wi)| wi * e.parameters[k]).sum())
        .collect();
    let cov = |a: usize, b: usize| -> f64 {
        ok.iter()
            .zip(&w)
            .map(|(e, wi)| wi * (e.parameters[a] - mean[a]) * (e.parameters[b] - mean[b]))
            .sum()
    };
    let std: Vec<f64> = (0..d).map(|k| cov(k, k).max(0.0).sqrt()).collect();
    let correlation = (0..d)
        .map(|a| {
            (0..d)
                .map(|b| {
                    let s = std[a] * std[b];
                    if s > 0.0 {
                        cov(a, b) / s
                    } else if a == b {
                        1.0
                    } else {
                        0.0
                    }
                })
                .collect()
        })
        .collect();
    Some(Spread {
        what: "ensemble estimate: every run weighted by exp(−n·(J − J_min)/(2·J_min)) (Gaussian likelihood, n the effective measured points 1/Σω², noise variance from the best fit); not a sampled posterior",
        mean,
        std,
        correlation,
        effective_runs: 1.0 / w.iter().map(|x| x * x).sum::<f64>(),
        points: n,
    })
}

#[derive(serde::Serialize)]
struct Json<'a> {
    name: &'a str,
    description: &'a str,
    file: String,
    scene: String,
    seed: u64,
    state: &'a str,
    runs: usize,
    failed_runs: usize,
    parameters: &'a [Parameter],
    best: Option<&'a Evaluation>,
    spread: Option<Spread>,
    /// The final search distribution's standard deviation, SI.
    search_std: Vec<f64>,
    /// Whether each parameter's final search spread is under PINNED_UNIT.
    pinned: Vec<bool>,
    generations: &'a [Generation],
    evaluations: &'a [Evaluation],
    gkdem_version: &'static str,
    source_commit: &'static str,
}

/// `v` (SI) in the parameter's unit, to 6 significant digits.
fn shown(p: &Parameter, v: f64) -> String {
    let x = v / p.unit_factor;
    let text = if x == 0.0 {
        "0".to_string()
    } else {
        let digits = (5 - x.abs().log10().floor() as i32).clamp(0, 12) as usize;
        let t = format!("{x:.digits$}");
        if t.contains('.') {
            t.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            t
        }
    };
    format!("{text} {}", p.unit).trim().to_string()
}

/// The search distribution's standard deviation of each parameter, SI
/// (linearised at the mean for a log scale).
fn search_std(cal: &Calibration, g: &Generation) -> Vec<f64> {
    cal.parameters
        .iter()
        .zip(g.spread_unit.iter().zip(&g.mean))
        .map(|(p, (su, m))| {
            if p.log {
                m * (p.upper / p.lower).ln() * su
            } else {
                (p.upper - p.lower) * su
            }
        })
        .collect()
}

/// Whether the search pinned a parameter: its final search spread under
/// 2 % of its bounds' span. A parameter the targets leave free keeps a
/// wide spread (CMA-ES stretches its covariance along a flat direction).
pub const PINNED_UNIT: f64 = 0.02;

fn axis(q: Quantity) -> (&'static str, f64) {
    match q {
        Quantity::Strain => ("strain (%)", 100.0),
        Quantity::Stress => ("stress (MPa)", 1e-6),
        Quantity::Displacement => ("displacement (mm)", 1e3),
        Quantity::Load => ("load (kN)", 1e-3),
        Quantity::Cmod => ("CMOD (mm)", 1e3),
    }
}

/// The final search distribution's correlations as a table.
fn correlations(md: &mut String, cal: &Calibration, g: &Generation) {
    md.push_str("\nCorrelations of the final search distribution (CMA-ES learns the objective's valley: near ±1, the targets trade the pair off):\n\n|   | ");
    md.push_str(
        &(0..g.correlation.len())
            .map(|k| format!("{k}"))
            .collect::<Vec<_>>()
            .join(" | "),
    );
    md.push_str(" |\n|---|");
    md.push_str(&"---|".repeat(g.correlation.len()));
    md.push('\n');
    for (a, row) in g.correlation.iter().enumerate() {
        let _ = writeln!(
            md,
            "| {a} `{}` | {} |",
            cal.parameters[a].key,
            row.iter()
                .map(|c| format!("{c:+.3}"))
                .collect::<Vec<_>>()
                .join(" | ")
        );
    }
}

fn markdown(
    cal: &Calibration,
    best: Option<&Evaluation>,
    spread: Option<&Spread>,
    gens: &[Generation],
    runs: usize,
    failed: usize,
    state: &str,
) -> String {
    let mut md = format!("# Calibration `{}`\n\n{}\n\n", cal.name, cal.description);
    let _ = writeln!(md, "Base scene `{}`, CMA-ES seed {}, {runs} runs ({failed} failed) over {} generations; {state}.\n", cal.scene.display(), cal.seed, gens.len());
    md.push_str("| parameter | bounds | start | best | ensemble mean ± std | search std (of the bounds) | pinned |\n|---|---|---|---|---|---|---|\n");
    let last = gens.last();
    let sstd = last.map(|g| search_std(cal, g));
    for (k, p) in cal.parameters.iter().enumerate() {
        let b = best.map_or("—".into(), |e| shown(p, e.parameters[k]));
        // One run carrying all the weight (a fit far better than the
        // runs around it, as on noise-free synthetic data) gives no spread.
        let s = match spread {
            Some(s) if s.effective_runs >= 2.0 => {
                format!("{} ± {}", shown(p, s.mean[k]), shown(p, s.std[k]))
            }
            Some(_) => "— (one run carries the weight)".into(),
            None => "—".into(),
        };
        let (ss, pinned) = match (&sstd, last) {
            (Some(v), Some(g)) => (
                format!("{} ({:.2} %)", shown(p, v[k]), 100.0 * g.spread_unit[k]),
                if g.spread_unit[k] < PINNED_UNIT {
                    "yes"
                } else {
                    "**no**: the targets leave it free, or the search needs more generations"
                },
            ),
            _ => ("—".into(), "—"),
        };
        let _ = writeln!(
            md,
            "| `{}`{} | {} … {} | {} | {b} | {s} | {ss} | {pinned} |",
            p.key,
            if p.log { " (log)" } else { "" },
            shown(p, p.lower),
            shown(p, p.upper),
            shown(p, p.start)
        );
    }
    if let Some(e) = best {
        let _ = writeln!(
            md,
            "\nBest objective {:.4e} (run `{}`); misfit per target: {}.",
            e.objective,
            e.run,
            e.misfits
                .iter()
                .map(|m| format!("{m:.3e}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    if let Some(s) = spread {
        let _ = writeln!(md, "\nThe ensemble spread is an {} ({:.1} effective measured points; {:.1} runs carry the weight). The search std is the final CMA-ES distribution's, linearised at its mean for a log scale: how far apart the last generation still looked, which shrinks as the targets pin a parameter.", s.what, s.points, s.effective_runs);
    }
    if let (Some(g), true) = (last, cal.parameters.len() > 1) {
        correlations(&mut md, cal, g);
    }
    md.push_str("\n| generation | best | median | best so far |\n|---|---|---|---|\n");
    for g in gens {
        let _ = writeln!(
            md,
            "| {} | {:.4e} | {:.4e} | {:.4e} |",
            g.generation, g.best, g.median, g.best_so_far
        );
    }
    md.push_str("\n![convergence](convergence.png)\n\n![parameters](parameters.png)\n");
    if cal
        .targets
        .iter()
        .any(|t| matches!(t, Target::Curve { .. }))
    {
        md.push_str("\n![best fit](best_fit.png)\n");
    }
    md
}

/// Write the report of the calibration so far into `dir`.
pub fn write(
    cal: &Calibration,
    dir: &Path,
    evals: &[Evaluation],
    gens: &[Generation],
    state: &str,
) -> Result<()> {
    let best = evals
        .iter()
        .filter(|e| e.objective.is_finite())
        .min_by(|a, b| a.objective.total_cmp(&b.objective));
    let spread = spread(evals, &cal.targets);
    let failed = evals.iter().filter(|e| !e.objective.is_finite()).count();
    let json = Json {
        name: &cal.name,
        description: &cal.description,
        file: cal.file.display().to_string(),
        scene: cal.scene.display().to_string(),
        seed: cal.seed,
        state,
        runs: evals.len(),
        failed_runs: failed,
        parameters: &cal.parameters,
        best,
        spread: spread.clone(),
        search_std: gens.last().map_or(Vec::new(), |g| search_std(cal, g)),
        pinned: gens.last().map_or(Vec::new(), |g| {
            g.spread_unit.iter().map(|s| *s < PINNED_UNIT).collect()
        }),
        generations: gens,
        evaluations: evals,
        gkdem_version: env!("CARGO_PKG_VERSION"),
        source_commit: env!("GKDEM_COMMIT"),
    };
    output::write_json(&dir.join("calibration.json"), &json)?;
    let md = markdown(cal, best, spread.as_ref(), gens, evals.len(), failed, state);
    output::write_atomic(&dir.join("calibration.md"), md.as_bytes())?;
    plots(cal, dir, evals, gens, best)
}

/// convergence.png, parameters.png and (with a curve target) best_fit.png.
fn plots(
    cal: &Calibration,
    dir: &Path,
    evals: &[Evaluation],
    gens: &[Generation],
    best: Option<&Evaluation>,
) -> Result<()> {
    let title = format!("calibration {}", cal.name);
    let g: Vec<(usize, f64, f64, f64)> = gens
        .iter()
        .map(|g| (g.generation, g.best, g.median, g.best_so_far))
        .collect();
    let all: Vec<(usize, f64)> = evals.iter().map(|e| (e.generation, e.objective)).collect();
    calibration_plot::convergence(&dir.join("convergence.png"), &title, &g, &all)?;
    let names: Vec<String> = cal
        .parameters
        .iter()
        .map(|p| {
            format!(
                "{}{}",
                p.key.rsplit('.').next().unwrap_or(&p.key),
                if p.unit.is_empty() {
                    String::new()
                } else {
                    format!(" ({})", p.unit)
                }
            )
        })
        .collect();
    let scale = |k: usize, v: f64| v / cal.parameters[k].unit_factor;
    let runs: Vec<(usize, Vec<f64>)> = evals
        .iter()
        .map(|e| {
            (
                e.generation,
                e.parameters
                    .iter()
                    .enumerate()
                    .map(|(k, v)| scale(k, *v))
                    .collect(),
            )
        })
        .collect();
    let means: Vec<Vec<f64>> = gens
        .iter()
        .map(|g| {
            g.mean
                .iter()
                .enumerate()
                .map(|(k, v)| scale(k, *v))
                .collect()
        })
        .collect();
    let best_shown: Vec<f64> = best.map_or(Vec::new(), |e| {
        e.parameters
            .iter()
            .enumerate()
            .map(|(k, v)| scale(k, *v))
            .collect()
    });
    calibration_plot::parameters(
        &dir.join("parameters.png"),
        &title,
        &names,
        &runs,
        &means,
        &best_shown,
    )?;
    if let (Some(e), Some(Target::Curve { curve, .. })) = (
        best,
        cal.targets
            .iter()
            .find(|t| matches!(t, Target::Curve { .. })),
    ) {
        let (xd, fx) = axis(curve.x);
        let (yd, fy) = axis(curve.y);
        let sim: Vec<(f64, f64)> = objective::run_curve(&dir.join(&e.run), curve.x, curve.y)
            .iter()
            .map(|p| (p.0 * fx, p.1 * fy))
            .collect();
        let meas: Vec<(f64, f64)> = curve.points.iter().map(|p| (p.0 * fx, p.1 * fy)).collect();
        calibration_plot::best_fit(&dir.join("best_fit.png"), &title, xd, yd, &meas, &sim)?;
    }
    Ok(())
}
