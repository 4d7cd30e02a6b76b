//! The plots of `gkdem calibrate`: the objective per generation, the
//! parameters tried per generation, and the best run's curve over the
//! measured one.

use std::path::Path;

use plotters::prelude::*;

use super::plot::{render, FONT, PALETTE};
use crate::error::{Error, Result};

fn out_err(path: &Path, e: Box<dyn std::error::Error>) -> Error {
    Error::Output {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// log10 of a positive objective, floored so an exact fit stays on the chart.
fn lg(v: f64) -> f64 {
    v.max(1e-16).log10()
}

/// Best, median and best-so-far objective per generation (log scale);
/// `all` holds every run's (generation, objective).
pub fn convergence(
    path: &Path,
    title: &str,
    gens: &[(usize, f64, f64, f64)],
    all: &[(usize, f64)],
) -> Result<()> {
    let finite: Vec<(usize, f64)> = all.iter().copied().filter(|p| p.1.is_finite()).collect();
    let y_lo = finite
        .iter()
        .map(|p| lg(p.1))
        .fold(f64::INFINITY, f64::min)
        .min(0.0)
        - 0.5;
    let y_hi = finite
        .iter()
        .map(|p| lg(p.1))
        .fold(f64::NEG_INFINITY, f64::max)
        .max(y_lo + 1.0)
        + 0.5;
    let x_hi = gens.len().max(2) as f64 - 0.5;
    render!(path, (900, 560), |root| {
        let mut c = ChartBuilder::on(&root)
            .caption(title, (FONT, 22))
            .margin(14)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(-0.5..x_hi, y_lo..y_hi)?;
        c.configure_mesh()
            .x_desc("generation")
            .y_desc("log10 objective")
            .label_style((FONT, 14))
            .draw()?;
        c.draw_series(
            finite
                .iter()
                .map(|&(g, v)| Circle::new((g as f64, lg(v)), 3, PALETTE[7].filled())),
        )?
        .label("each run")
        .legend(|(x, y)| Circle::new((x + 10, y), 3, PALETTE[7].filled()));
        for (k, (name, pick)) in [
            ("generation median", 2usize),
            ("generation best", 1),
            ("best so far", 3),
        ]
        .into_iter()
        .enumerate()
        {
            let color = PALETTE[k % PALETTE.len()];
            let pts: Vec<(f64, f64)> = gens
                .iter()
                .map(|g| {
                    (
                        g.0 as f64,
                        match pick {
                            1 => g.1,
                            2 => g.2,
                            _ => g.3,
                        },
                    )
                })
                .filter(|p| p.1.is_finite())
                .map(|p| (p.0, lg(p.1)))
                .collect();
            c.draw_series(LineSeries::new(pts, color.stroke_width(2)))?
                .label(name)
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 20, y)], color.stroke_width(2))
                });
        }
        c.configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT, 14))
            .draw()?;
    })
    .map_err(|e| out_err(path, e))
}

/// One panel per parameter: every run's value (in the parameter's unit)
/// against its generation, the search mean as a line, the best as a star.
pub fn parameters(
    path: &Path,
    title: &str,
    names: &[String],
    runs: &[(usize, Vec<f64>)],
    means: &[Vec<f64>],
    best: &[f64],
) -> Result<()> {
    let n = names.len().max(1);
    render!(path, (520 * n as u32, 480), |root| {
        let root = root.titled(title, (FONT, 22))?;
        let areas = root.split_evenly((1, n));
        for (k, area) in areas.iter().enumerate() {
            let vals: Vec<f64> = runs.iter().map(|r| r.1[k]).collect();
            let lo = vals.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let pad = ((hi - lo) * 0.08).max(hi.abs() * 1e-6).max(1e-300);
            let gens = means.len().max(2) as f64 - 0.5;
            let mut c = ChartBuilder::on(area)
                .margin(12)
                .x_label_area_size(36)
                .y_label_area_size(70)
                .build_cartesian_2d(-0.5..gens, (lo - pad)..(hi + pad))?;
            c.configure_mesh()
                .x_desc("generation")
                .y_desc(names[k].as_str())
                .label_style((FONT, 13))
                .draw()?;
            c.draw_series(
                runs.iter()
                    .map(|r| Circle::new((r.0 as f64, r.1[k]), 3, PALETTE[7].filled())),
            )?;
            c.draw_series(LineSeries::new(
                means.iter().enumerate().map(|(g, m)| (g as f64, m[k])),
                PALETTE[0].stroke_width(2),
            ))?;
            if let Some(&b) = best.get(k) {
                c.draw_series(std::iter::once(Cross::new(
                    (gens - 0.5, b),
                    7,
                    PALETTE[1].stroke_width(3),
                )))?;
            }
        }
    })
    .map_err(|e| out_err(path, e))
}

/// The measured curve (points) and the best run's (line), in display units.
pub fn best_fit(
    path: &Path,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    measured: &[(f64, f64)],
    best: &[(f64, f64)],
) -> Result<()> {
    let all = || measured.iter().chain(best.iter());
    let x_hi = all().map(|p| p.0).fold(1e-300, f64::max) * 1.02;
    let x_lo = all().map(|p| p.0).fold(0.0, f64::min);
    let y_hi = all().map(|p| p.1).fold(1e-300, f64::max) * 1.1;
    let y_lo = all().map(|p| p.1).fold(0.0, f64::min);
    render!(path, (900, 600), |root| {
        let mut c = ChartBuilder::on(&root)
            .caption(title, (FONT, 22))
            .margin(14)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(x_lo..x_hi, y_lo..y_hi)?;
        c.configure_mesh()
            .x_desc(x_desc)
            .y_desc(y_desc)
            .label_style((FONT, 14))
            .draw()?;
        c.draw_series(
            measured
                .iter()
                .map(|&p| Circle::new(p, 3, PALETTE[7].filled())),
        )?
        .label("measured")
        .legend(|(x, y)| Circle::new((x + 10, y), 3, PALETTE[7].filled()));
        c.draw_series(LineSeries::new(
            best.iter().copied(),
            PALETTE[0].stroke_width(2),
        ))?
        .label("best run")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], PALETTE[0].stroke_width(2)));
        c.configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT, 14))
            .draw()?;
    })
    .map_err(|e| out_err(path, e))
}
