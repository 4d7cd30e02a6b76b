//! `gkdem material show`: what a material's contacts will do at a
//! temperature — |E*| and φ against frequency, the creep compliance and
//! the relaxation modulus against time — as a CSV, a Markdown table and a
//! four-panel plot.

use std::fmt::Write as _;
use std::path::Path;

use plotters::prelude::*;

use super::plot::{render, PALETTE};
use crate::error::{Error, Result};
use crate::material::{GkChain, Material};
use crate::units::Temperature;

/// One curve of a log–log panel.
#[derive(Clone)]
pub(crate) struct Series {
    /// Legend text (empty: no legend entry).
    pub label: String,
    /// The points.
    pub points: Vec<(f64, f64)>,
    /// Index into the palette.
    pub colour: usize,
    /// Markers (measured data) instead of a line (a model).
    pub markers: bool,
}

impl Series {
    pub(crate) fn line(label: &str, points: Vec<(f64, f64)>, colour: usize) -> Self {
        Series {
            label: label.into(),
            points,
            colour,
            markers: false,
        }
    }
}

/// The frequencies (Hz) and times (s) a chain's response is shown over:
/// two decades beyond its shortest and longest times.
pub fn response_ranges(chain: &GkChain) -> ([f64; 2], [f64; 2]) {
    let mut times: Vec<f64> = chain.kelvin.iter().map(|k| k.retardation_time()).collect();
    if let Some(c) = chain.maxwell_viscosity {
        times.push(c / chain.maxwell_modulus);
    }
    let (lo, hi) = times
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &t| (a.min(t), b.max(t)));
    let (lo, hi) = if lo.is_finite() && hi > 0.0 {
        (lo, hi)
    } else {
        (1e-3, 1e3)
    };
    let t = [lo * 1e-2, hi * 1e2];
    let two_pi = 2.0 * std::f64::consts::PI;
    ([1.0 / (two_pi * t[1]), 1.0 / (two_pi * t[0])], t)
}

/// `gkdem material show`: the material file at `path` at each of
/// `temperatures` (none: its reference temperature), written into `out`
/// (default `out/material_<name>/`); the folder and the Markdown report.
pub fn show(
    path: &Path,
    temperatures: &[Temperature],
    out: Option<&Path>,
) -> Result<(std::path::PathBuf, String)> {
    let m = Material::load(path)?;
    let file = path.display().to_string();
    let temps = if temperatures.is_empty() {
        vec![m.reference_temperature]
    } else {
        temperatures.to_vec()
    };
    let mut chains = Vec::new();
    for t in temps {
        if !crate::material::TEMPERATURE_RANGE.contains(&t.kelvin) {
            return Err(Error::Usage(format!(
                "--temperature {t}: outside −60…+100 °C (a bare number is K: write 25C)"
            )));
        }
        let (chain, a_t) = m.at(&file, "--temperature", t)?;
        chains.push((format!("{t} (a_T = {a_t:.4e})"), chain));
    }
    let name = if m.name.is_empty() {
        path.file_stem()
            .map_or("material".into(), |s| s.to_string_lossy().into_owned())
    } else {
        m.name.clone()
    };
    let dir = out.map_or_else(
        || Path::new("out").join(format!("material_{name}")),
        Path::to_path_buf,
    );
    let title = format!(
        "{name}: {} form, reference {}{}",
        m.form,
        m.reference_temperature,
        m.shift
            .as_ref()
            .map_or(", no shift law".to_string(), |s| format!(
                ", {} shift",
                s.name()
            ))
    );
    let md = write(&dir, &title, &chains)?;
    Ok((dir, md))
}

/// One temperature's Markdown tables: every tenth frequency's |E*| and
/// φ, every tenth time's J(t) and E(t).
fn tables(
    md: &mut String,
    label: &str,
    freqs: &[f64],
    times: &[f64],
    [e, p, j, r]: [&[(f64, f64)]; 4],
) {
    let _ = writeln!(
        md,
        "## {label}\n\n| frequency (Hz) | \\|E*\\| (MPa) | φ (°) |\n|---:|---:|---:|"
    );
    for i in (0..freqs.len()).step_by(10) {
        let _ = writeln!(
            md,
            "| {:.3e} | {:.4e} | {:.2} |",
            freqs[i],
            e[i].1 / 1e6,
            p[i].1
        );
    }
    let _ = writeln!(
        md,
        "\n| time (s) | J(t) (1/MPa) | E(t) (MPa) |\n|---:|---:|---:|"
    );
    for i in (0..times.len()).step_by(10) {
        let _ = writeln!(
            md,
            "| {:.3e} | {:.4e} | {:.4e} |",
            times[i],
            j[i].1 * 1e6,
            r[i].1 / 1e6
        );
    }
}

/// `n` points spaced evenly in log between `a` and `b`.
fn log_points(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| (a.ln() + (b.ln() - a.ln()) * i as f64 / (n - 1) as f64).exp())
        .collect()
}

/// Write `material.csv`, `material.md` and `material.png` for `chains`
/// (label, chain: one per temperature) into `dir`; the Markdown text.
pub fn write(dir: &Path, title: &str, chains: &[(String, GkChain)]) -> Result<String> {
    crate::io::create_dir(dir)?;
    if chains.is_empty() {
        return Err(Error::Usage("no temperature to show".into()));
    }
    // One range for every temperature: the union of theirs.
    let (mut f_range, mut t_range) = ([f64::INFINITY, 0.0], [f64::INFINITY, 0.0]);
    for (_, ch) in chains {
        let (f, t) = response_ranges(ch);
        f_range = [f_range[0].min(f[0]), f_range[1].max(f[1])];
        t_range = [t_range[0].min(t[0]), t_range[1].max(t[1])];
    }
    let freqs = log_points(f_range[0], f_range[1], 61);
    let times = log_points(t_range[0], t_range[1], 61);
    let two_pi = 2.0 * std::f64::consts::PI;
    let mut csv = String::from("temperature,quantity,x,value\n");
    let mut md = format!("# {title}\n\n");
    let (mut modulus, mut phase, mut creep, mut relax) = (vec![], vec![], vec![], vec![]);
    for (label, ch) in chains {
        let series = ch.relaxation_prony();
        let e: Vec<(f64, f64)> = freqs
            .iter()
            .map(|&f| (f, ch.dynamic_modulus(two_pi * f).0))
            .collect();
        let p: Vec<(f64, f64)> = freqs
            .iter()
            .map(|&f| (f, ch.dynamic_modulus(two_pi * f).1.to_degrees()))
            .collect();
        let j: Vec<(f64, f64)> = times.iter().map(|&t| (t, ch.creep_compliance(t))).collect();
        let r: Vec<(f64, f64)> = times.iter().map(|&t| (t, series.at(t))).collect();
        for (q, pts) in [
            ("dynamic_modulus_pa_at_hz", &e),
            ("phase_angle_deg_at_hz", &p),
            ("creep_compliance_per_pa_at_s", &j),
            ("relaxation_modulus_pa_at_s", &r),
        ] {
            for (x, y) in pts.iter() {
                let _ = writeln!(csv, "{label},{q},{x:.6e},{y:.6e}");
            }
        }
        tables(&mut md, label, &freqs, &times, [&e, &p, &j, &r]);
        let _ = writeln!(md);
        let c = modulus.len();
        modulus.push(Series::line(label, e, c));
        phase.push(Series::line(label, p, c));
        creep.push(Series::line(label, j, c));
        relax.push(Series::line(label, r, c));
    }
    crate::io::write_atomic(&dir.join("material.csv"), csv.as_bytes())?;
    crate::io::write_atomic(&dir.join("material.md"), md.as_bytes())?;
    let png = dir.join("material.png");
    render!(&png, (1400, 1000), |root| {
        let root = root.titled(title, ("sans-serif", 24))?;
        let areas = root.split_evenly((2, 2));
        let panels: [(&str, &str, &str, &[Series], bool); 4] = [
            (
                "dynamic modulus",
                "frequency (Hz)",
                "|E*| (Pa)",
                &modulus,
                true,
            ),
            ("phase angle", "frequency (Hz)", "φ (°)", &phase, false),
            ("creep compliance", "time (s)", "J(t) (1/Pa)", &creep, true),
            ("relaxation modulus", "time (s)", "E(t) (Pa)", &relax, true),
        ];
        for (area, (name, xl, yl, series, log_y)) in areas.iter().zip(panels) {
            log_panel(area, name, xl, yl, series, log_y)?;
        }
    })
    .map_err(|e| Error::Output {
        path: png.clone(),
        message: e.to_string(),
    })?;
    Ok(md)
}

/// One panel, x on a log axis, y on a log axis (or linear): a curve per
/// series with its legend.
pub(crate) fn log_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    log_y: bool,
) -> std::result::Result<(), Box<dyn std::error::Error>>
where
    DB::ErrorType: 'static,
{
    let pts = || series.iter().flat_map(|s| s.points.iter());
    let (x0, x1) = pts().fold((f64::INFINITY, 0.0f64), |(a, b), p| {
        (a.min(p.0), b.max(p.0))
    });
    let y1 = pts()
        .map(|p| p.1)
        .filter(|y| y.is_finite())
        .fold(f64::NEG_INFINITY, f64::max);
    // A log axis shows ten decades below the largest value: a relaxation
    // modulus decays to nothing (to 0 in f64) at long times.
    let floor = y1 * 1e-10;
    let y0 = pts()
        .map(|p| p.1)
        .filter(|&y| y.is_finite() && (!log_y || y >= floor))
        .fold(f64::INFINITY, f64::min);
    let series: Vec<Series> = series
        .iter()
        .map(|s| Series {
            points: (s.points.iter().copied())
                .filter(|&(_, y)| !log_y || y >= floor)
                .collect(),
            ..s.clone()
        })
        .collect();
    let series = &series[..];
    let mut b = ChartBuilder::on(area);
    b.caption(title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70);
    macro_rules! body {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc(x_label)
                .y_desc(y_label)
                .x_label_formatter(&|v| format!("{v:.0e}"))
                .y_label_formatter(&|v| {
                    if log_y {
                        format!("{v:.0e}")
                    } else {
                        format!("{v:.0}")
                    }
                })
                .label_style(("sans-serif", 13))
                .draw()?;
            for s in series.iter() {
                let colour = PALETTE[s.colour % PALETTE.len()];
                let drawn = if s.markers {
                    let dots = s.points.iter().map(|&p| Circle::new(p, 4, colour.filled()));
                    chart.draw_series(dots)?
                } else {
                    chart.draw_series(LineSeries::new(
                        s.points.iter().copied(),
                        colour.stroke_width(2),
                    ))?
                };
                if !s.label.is_empty() {
                    let markers = s.markers;
                    drawn.label(s.label.clone()).legend(
                        move |(x, y)| -> DynElement<'static, _, _> {
                            if markers {
                                Circle::new((x + 9, y), 4, colour.filled()).into_dyn()
                            } else {
                                PathElement::new([(x, y), (x + 18, y)], colour.stroke_width(2))
                                    .into_dyn()
                            }
                        },
                    );
                }
            }
            legend(&mut chart)?;
        }};
    }
    if log_y {
        body!(b.build_cartesian_2d((x0..x1).log_scale(), (y0 * 0.8..y1 * 1.25).log_scale())?);
    } else {
        body!(b.build_cartesian_2d((x0..x1).log_scale(), y0.min(0.0)..y1.max(90.0))?);
    }
    Ok(())
}

/// The legend of a chart's labelled series, in its corner.
pub(crate) fn legend<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()
}
