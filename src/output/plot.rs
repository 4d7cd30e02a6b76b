//! PNG plots with plotters' bitmap backend. The font is bundled (Ubuntu Light,
//! from `epaint_default_fonts`) so text renders on machines without fonts.

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::error::{Error, Result};
use crate::record::Sample;

const FONT: &str = "sans-serif";

pub(crate) fn ensure_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        for style in [
            FontStyle::Normal,
            FontStyle::Bold,
            FontStyle::Italic,
            FontStyle::Oblique,
        ] {
            // The bytes are a valid TTF shipped by the crate; a failure only loses text.
            let _ = plotters::style::register_font(FONT, style, epaint_default_fonts::UBUNTU_LIGHT);
        }
    });
}

fn err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Output {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// A palette that stays readable for up to ten curves.
pub const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Stress (MPa, left axis) and damage (right axis) against strain (%).
pub fn stress_strain(path: &Path, title: &str, samples: &[Sample]) -> Result<()> {
    let panel = Panel {
        title: title.to_string(),
        curves: vec![Curve {
            label: "stress".into(),
            samples: samples.to_vec(),
        }],
    };
    panels(path, "", &[panel], (900, 600))
}

/// One labelled curve of an overlay.
#[derive(Clone, Debug)]
pub struct Curve {
    /// Legend text.
    pub label: String,
    /// The samples.
    pub samples: Vec<Sample>,
}

/// One sub-plot: curves of stress (solid) and damage (dashed, right axis).
#[derive(Clone, Debug)]
pub struct Panel {
    /// Sub-plot title.
    pub title: String,
    /// Curves.
    pub curves: Vec<Curve>,
}

/// Side-by-side panels of stress and damage against strain, like the paper's
/// figures 6–12: stress solid on the left axis, damage dashed on the right.
pub fn panels(path: &Path, title: &str, panels: &[Panel], size: (u32, u32)) -> Result<()> {
    ensure_font();
    let width = size.0 * panels.len().max(1) as u32;
    let png = crate::io::TempFile::beside(path);
    let png_path = png.path().to_path_buf();
    let root = BitMapBackend::new(&png_path, (width, size.1)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(path, e))?;
    let root = if title.is_empty() {
        root
    } else {
        root.titled(title, (FONT, 26)).map_err(|e| err(path, e))?
    };
    let areas = root.split_evenly((1, panels.len().max(1)));
    for (area, panel) in areas.iter().zip(panels) {
        draw_panel(area, panel).map_err(|e| err(path, e))?;
    }
    root.present().map_err(|e| err(path, e))?;
    png.commit()
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    panel: &Panel,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let mut x_max: f64 = 0.0;
    let mut y_max: f64 = 0.0;
    let mut y_min: f64 = 0.0;
    for c in &panel.curves {
        for s in &c.samples {
            x_max = x_max.max(s.strain * 100.0);
            y_max = y_max.max(s.stress_pa / 1e6);
            y_min = y_min.min(s.stress_pa / 1e6);
        }
    }
    let x_max = if x_max > 0.0 { x_max * 1.02 } else { 1.0 };
    let y_max = if y_max > 0.0 { y_max * 1.08 } else { 1.0 };
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, (FONT, 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .right_y_label_area_size(60)
        .build_cartesian_2d(0.0..x_max, y_min..y_max)?
        .set_secondary_coord(0.0..x_max, 0.0..1.05);
    chart
        .configure_mesh()
        .x_desc("strain (%)")
        .y_desc("stress (MPa)")
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    chart
        .configure_secondary_axes()
        .y_desc("damage (dashed)")
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .draw()?;
    for (i, c) in panel.curves.iter().enumerate() {
        let color = PALETTE[i % PALETTE.len()];
        chart
            .draw_series(LineSeries::new(
                c.samples
                    .iter()
                    .map(|s| (s.strain * 100.0, s.stress_pa / 1e6)),
                color.stroke_width(2),
            ))?
            .label(c.label.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        chart.draw_secondary_series(DashedLineSeries::new(
            c.samples.iter().map(|s| (s.strain * 100.0, s.damage)),
            6,
            4,
            color.stroke_width(1),
        ))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, 14))
        .draw()?;
    Ok(())
}
