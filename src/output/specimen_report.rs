//! `gkdem specimen`: statistics, VTK XML files (`.vtu`) for ParaView, a cross-section PNG.

use std::path::Path;

use plotters::prelude::*;

use super::vtu;
use crate::error::{Error, Result};
use crate::io::{self as output, write_atomic};
use crate::specimen::{Phase, Specimen};

/// Write `specimen_stats.json` (with `from_cache`) and `cross_section.png`
/// into `dir`, and the VTK files when `vtk` is set.
pub fn write_report(dir: &Path, s: &Specimen, from_cache: bool, vtk: bool) -> Result<()> {
    output::create_dir(dir)?;
    let mut stats = serde_json::to_value(&s.stats).map_err(|e| Error::Output {
        path: dir.join("specimen_stats.json"),
        message: e.to_string(),
    })?;
    if let Some(m) = stats.as_object_mut() {
        m.insert("from_cache".into(), from_cache.into());
        m.insert(
            "spec".into(),
            serde_json::to_value(&s.spec).unwrap_or_default(),
        );
    }
    output::write_json(&dir.join("specimen_stats.json"), &stats)?;
    cross_section(&dir.join("cross_section.png"), s)?;
    if vtk {
        write_atomic(&dir.join("particles.vtu"), particles_vtu(s).as_bytes())?;
        write_atomic(&dir.join("contacts.vtu"), contacts_vtu(s).as_bytes())?;
    }
    Ok(())
}

fn particles_vtu(s: &Specimen) -> String {
    vtu::unstructured(
        &s.centres,
        &vtu::Cells::Vertices,
        &[],
        &[
            vtu::Array {
                name: "radius",
                values: vtu::Values::F64(&s.radii),
            },
            vtu::Array {
                name: "phase",
                values: vtu::Values::U8(s.phases.iter().map(|p| *p as u8).collect()),
            },
        ],
        &[],
    )
}

fn contacts_vtu(s: &Specimen) -> String {
    let pairs: Vec<[u32; 2]> = s.contacts.iter().map(|c| [c.i, c.j]).collect();
    let area: Vec<f64> = s.contacts.iter().map(|c| c.area).collect();
    vtu::unstructured(
        &s.centres,
        &vtu::Cells::Lines(&pairs),
        &[],
        &[],
        &[
            vtu::Array {
                name: "area",
                values: vtu::Values::F64(&area),
            },
            vtu::Array {
                name: "type",
                values: vtu::Values::U8(s.contacts.iter().map(|c| c.kind as u8).collect()),
            },
            vtu::Array {
                name: "notch_zone",
                values: vtu::Values::U8(s.contacts.iter().map(|c| c.notch_zone as u8).collect()),
            },
        ],
    )
}

/// The mid-thickness cross-section (plane y = T/2), spheres cut by it drawn
/// as discs coloured by phase.
/// Pixels around the cross-section's plot area: margin, axis labels and
/// titles, caption. The plot area itself is `px_per_m` in both directions,
/// so the section is drawn to scale (equal aspect ratio).
const CS_MARGIN: u32 = 10;
const CS_X_LABELS: u32 = 45;
const CS_Y_LABELS: u32 = 55;
const CS_CAPTION: u32 = 30;

fn cross_section(path: &Path, s: &Specimen) -> Result<()> {
    let [w, t, h] = s.spec.size;
    let px_per_m = 560.0 / h;
    let (plot_w, plot_h) = ((w * px_per_m).round() as u32, (h * px_per_m).round() as u32);
    let (wp, hp) = (
        plot_w + CS_Y_LABELS + 2 * CS_MARGIN,
        plot_h + CS_X_LABELS + CS_CAPTION + 2 * CS_MARGIN,
    );
    super::plot::render!(path, (wp, hp), |root| {
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!(
                    "{} specimen, section at y = {:.2} mm",
                    s.spec.kind,
                    t * 500.0
                ),
                ("sans-serif", 16),
            )
            .margin(CS_MARGIN)
            .x_label_area_size(CS_X_LABELS)
            .y_label_area_size(CS_Y_LABELS)
            .build_cartesian_2d(0.0..w * 1e3, 0.0..h * 1e3)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x (mm)")
            .y_desc("z (mm), loading axis")
            .label_style(("sans-serif", 12))
            .axis_desc_style(("sans-serif", 13))
            .draw()?;
        let y0 = 0.5 * t;
        for (phase, name, colour) in [
            (Phase::Mastic, "mastic", RGBColor(205, 170, 110)),
            (Phase::Aggregate, "aggregate", RGBColor(110, 110, 120)),
        ] {
            let discs: Vec<_> = s
                .centres
                .iter()
                .zip(&s.radii)
                .zip(&s.phases)
                .filter(|(_, ph)| **ph == phase)
                .filter_map(|((c, &r), _)| {
                    let dy = c[1] - y0;
                    (dy.abs() < r).then(|| {
                        let rr = (r * r - dy * dy).sqrt();
                        Circle::new(
                            (c[0] * 1e3, c[2] * 1e3),
                            ((rr * px_per_m).max(1.0)) as i32,
                            colour.filled(),
                        )
                    })
                })
                .collect();
            if discs.is_empty() {
                continue;
            }
            chart
                .draw_series(discs)?
                .label(name)
                .legend(move |(x, y)| Circle::new((x + 6, y), 5, colour.filled()));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 12))
            .draw()?;
    })
    .map_err(|e| Error::Output {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}
