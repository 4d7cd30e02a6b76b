//! `load_displacement.png` of a lab run, like a standard's report: the
//! record, the work of fracture shaded to the cut-off, the peak, the
//! cut-off load, the index's slope (SCB's inflection tangent, IDEAL-CT's
//! m75 through l75) and the numbers.

use std::path::Path;

use plotters::prelude::*;

use super::plot::{render, FONT, PALETTE};
use crate::error::{Error, Result};
use crate::record::LabSample;
use crate::scene::{LabSetup, LabTest};

/// Draw the record and the index (`index`: the summary's `index` object).
pub fn load_displacement(
    path: &Path,
    title: &str,
    lab: &LabSetup,
    samples: &[LabSample],
    index: &serde_json::Value,
) -> Result<()> {
    let pts: Vec<(f64, f64)> = samples
        .iter()
        .map(|s| (s.displacement_m * 1e3, s.load_n * 1e-3))
        .collect();
    let x_max = pts.iter().map(|p| p.0).fold(1e-6, f64::max);
    let y_max = pts.iter().map(|p| p.1).fold(1e-6, f64::max) * 1.15;
    let y_min = pts.iter().map(|p| p.1).fold(0.0, f64::min);
    let end = index
        .get("work_of_fracture_j")
        .or(index.get("work_of_failure_j"))
        .or(index.get("area_j"))
        .is_some();
    let cutoff = lab.cutoff_load * 1e-3;
    let caption = caption(lab.test, index);
    render!(path, (1000, 650), |root| {
        let mut chart = ChartBuilder::on(&root)
            .caption(format!("{title} — {caption}"), (FONT, 20))
            .margin(16)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..x_max, y_min..y_max)?;
        chart
            .configure_mesh()
            .x_desc(match lab.test {
                LabTest::Dct => "CMOD (mm)",
                _ => "load-line displacement (mm)",
            })
            .y_desc("load (kN)")
            .label_style((FONT, 15))
            .draw()?;
        if end {
            // The work to the cut-off: the area under the record up to the
            // first post-peak crossing of the cut-off.
            let peak = pts
                .iter()
                .enumerate()
                .fold(
                    (0, f64::NEG_INFINITY),
                    |b, (i, p)| if p.1 > b.1 { (i, p.1) } else { b },
                )
                .0;
            let stop = (peak..pts.len())
                .find(|&i| pts[i].1 <= cutoff)
                .unwrap_or(pts.len() - 1);
            let mut poly: Vec<(f64, f64)> = pts[..=stop].to_vec();
            poly.push((pts[stop].0, 0.0));
            poly.push((0.0, 0.0));
            chart.draw_series(std::iter::once(Polygon::new(
                poly,
                PALETTE[0].mix(0.18).filled(),
            )))?;
        }
        chart.draw_series(LineSeries::new(
            pts.iter().copied(),
            PALETTE[0].stroke_width(2),
        ))?;
        chart.draw_series(LineSeries::new(
            [(0.0, cutoff), (x_max, cutoff)],
            PALETTE[7].stroke_width(1),
        ))?;
        if let Some((x0, y0, slope)) = tangent(lab.test, index) {
            // The slope's line over the load range it stands for.
            let x1 = x0 - y0 / slope;
            let xa = x0 + (y_max - y0) / slope;
            chart.draw_series(LineSeries::new(
                [
                    (xa.max(0.0), y0 + slope * (xa.max(0.0) - x0)),
                    (x1.min(x_max), y0 + slope * (x1.min(x_max) - x0)),
                ],
                PALETTE[1].stroke_width(2),
            ))?;
            chart.draw_series(std::iter::once(Circle::new(
                (x0, y0),
                5,
                PALETTE[1].filled(),
            )))?;
        }
    })
    .map_err(|e| Error::Output {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

/// The tangent to draw, in mm and kN: (x, y, slope kN/mm).
fn tangent(test: LabTest, index: &serde_json::Value) -> Option<(f64, f64, f64)> {
    let f = |k: &str| index.get(k).and_then(serde_json::Value::as_f64);
    match test {
        LabTest::Scb => Some((
            f("inflection_displacement_m")? * 1e3,
            f("inflection_load_n")? * 1e-3,
            f("post_peak_slope_n_per_m")? * 1e-6,
        )),
        LabTest::IdealCt => Some((
            f("l75_m")? * 1e3,
            0.75 * f("peak_load_n")? * 1e-3,
            -f("m75_n_per_m")? * 1e-6,
        )),
        _ => None,
    }
}

/// The numbers under the title.
fn caption(test: LabTest, index: &serde_json::Value) -> String {
    let f = |k: &str| {
        index
            .get(k)
            .and_then(serde_json::Value::as_f64)
            .unwrap_or(f64::NAN)
    };
    if let Some(why) = index.get("undefined").and_then(serde_json::Value::as_str) {
        return format!("index undefined ({})", why.split(':').next().unwrap_or(why));
    }
    match test {
        LabTest::Scb => format!(
            "FI = {:.2} (G_f = {:.0} J/m², |m| = {:.3} kN/mm)",
            f("value"),
            f("fracture_energy_j_per_m2"),
            f("post_peak_slope_n_per_m").abs() * 1e-6
        ),
        LabTest::IdealCt => format!(
            "CTindex = {:.1} (G_f = {:.0} J/m², l75 = {:.3} mm, |m75| = {:.3} kN/mm)",
            f("value"),
            f("fracture_energy_j_per_m2"),
            f("l75_m") * 1e3,
            f("m75_n_per_m") * 1e-6
        ),
        LabTest::Dct => format!("G_f = {:.0} J/m²", f("value")),
        LabTest::Idt => format!("S_t = {:.3} MPa", f("value") * 1e-6),
    }
}

/// One variant's record for [`overlay`]: legend text and (x, load) points
/// in mm and kN.
pub struct LabCurve {
    /// Legend text.
    pub label: String,
    /// (displacement or CMOD in mm, load in kN).
    pub points: Vec<(f64, f64)>,
}

/// The records of a lab sweep's variants on one chart (`overlay.png` of
/// `gkdem collect`), load against `x_desc` (load-line displacement, or CMOD
/// for the DCT).
pub fn overlay(path: &Path, title: &str, x_desc: &str, curves: &[LabCurve]) -> Result<()> {
    let all = || curves.iter().flat_map(|c| c.points.iter());
    let x_max = all().map(|p| p.0).fold(1e-6, f64::max);
    let y_max = all().map(|p| p.1).fold(1e-6, f64::max) * 1.15;
    let y_min = all().map(|p| p.1).fold(0.0, f64::min);
    render!(path, (1000, 650), |root| {
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (FONT, 22))
            .margin(16)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..x_max, y_min..y_max)?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc("load (kN)")
            .label_style((FONT, 15))
            .draw()?;
        for (i, c) in curves.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            chart
                .draw_series(LineSeries::new(
                    c.points.iter().copied(),
                    color.stroke_width(2),
                ))?
                .label(c.label.clone())
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 20, y)], color.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT, 15))
            .draw()?;
    })
    .map_err(|e| Error::Output {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}
