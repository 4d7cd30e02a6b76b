//! `gkdem material fit`'s outputs: the material file a scene names, the
//! report (`fit.md`: parameters, residuals per temperature, the range the
//! fit holds over) and the plots (master curve with the data by
//! temperature, shift factors, phase angle, creep compliance).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::material_report::{legend, log_panel, Series};
use super::plot::render;
use crate::error::{Error, Result};
use crate::material::fit::{self, DataPoint, FitOptions, FitResult};
use crate::material::ShiftLaw;
use crate::units::CELSIUS_ZERO;

/// Fit the data at `data_path` and write `material.toml`, `fit.md` and
/// `fit.png` into `out` (default `out/material_<name>/`); the folder and
/// the report.
pub fn fit_command(
    data_path: &Path,
    opts: &FitOptions,
    name: Option<&str>,
    out: Option<&Path>,
) -> Result<(PathBuf, String)> {
    let file = data_path.display().to_string();
    let data = fit::read_csv(data_path).map_err(|e| Error::scene(&file, "(data)", e))?;
    let r = fit::fit(&data, opts).map_err(|e| Error::scene(&file, "(fit)", e))?;
    let name = name.map(str::to_string).unwrap_or_else(|| {
        data_path
            .file_stem()
            .map_or("fitted".into(), |s| s.to_string_lossy().into_owned())
    });
    crate::scene::check_folder_name(&file, "--name", &name)?;
    let dir = out.map_or_else(
        || Path::new("out").join(format!("material_{name}")),
        Path::to_path_buf,
    );
    crate::io::create_dir(&dir)?;
    crate::io::write_atomic(
        &dir.join("material.toml"),
        material_toml(&name, &file, opts, &r).as_bytes(),
    )?;
    let md = report(&name, &file, &data, opts, &r);
    crate::io::write_atomic(&dir.join("fit.md"), md.as_bytes())?;
    let png = dir.join("fit.png");
    plots(&png, &name, &data, &r).map_err(|e| Error::Output {
        path: png.clone(),
        message: e.to_string(),
    })?;
    Ok((dir, md))
}

/// The fitted material as a material file.
fn material_toml(name: &str, source: &str, opts: &FitOptions, r: &FitResult) -> String {
    let mut s = format!(
        "# Fitted by `gkdem material fit {source}` ({} Kelvin units asked, {} kept; {} shift); see fit.md beside it.\n\
         # It holds over the data's range only: {:.2} to {:.2} °C, reduced frequencies {:.2e} to {:.2e} Hz at the reference.\n\
         [material]\nname = \"{name}\"\nsource = \"gkdem material fit of {source}\"\nreference_temperature = \"{} K\"\n",
        opts.units,
        r.chain.kelvin.len(),
        r.shift.name(),
        r.residuals.first().map_or(f64::NAN, |t| t.temperature_k - CELSIUS_ZERO),
        r.residuals.last().map_or(f64::NAN, |t| t.temperature_k - CELSIUS_ZERO),
        r.reduced_range_hz[0],
        r.reduced_range_hz[1],
        r.reference_temperature.kelvin
    );
    if r.poor {
        let _ = writeln!(
            s,
            "# POOR FIT, kept with --accept-poor-fit: RMS error of |E*| {:.1} % (limit {:.1} %).",
            100.0 * r.modulus_rms,
            100.0 * opts.max_residual
        );
    }
    match &r.shift {
        ShiftLaw::Wlf { c1, c2 } => {
            let _ = writeln!(s, "shift = {{ law = \"wlf\", c1 = {c1:e}, c2 = {c2:e} }}");
        }
        ShiftLaw::Arrhenius { activation_energy } => {
            let _ = writeln!(
                s,
                "shift = {{ law = \"arrhenius\", activation_energy = {activation_energy:e} }}"
            );
        }
        other => {
            let _ = writeln!(s, "# shift law {} is not written by the fit", other.name());
        }
    }
    let ch = &r.chain;
    let _ = match ch.maxwell_viscosity {
        Some(c) => writeln!(
            s,
            "maxwell = {{ modulus = \"{:e} Pa\", viscosity = \"{c:e} Pa*s\" }}",
            ch.maxwell_modulus
        ),
        None => writeln!(
            s,
            "maxwell = {{ modulus = \"{:e} Pa\" }}",
            ch.maxwell_modulus
        ),
    };
    s.push_str("kelvin = [\n");
    for k in &ch.kelvin {
        let _ = writeln!(
            s,
            "  {{ modulus = \"{:e} Pa\", viscosity = \"{:e} Pa*s\" }},",
            k.modulus, k.viscosity
        );
    }
    s.push_str("]\n");
    s
}

fn report(
    name: &str,
    source: &str,
    data: &[DataPoint],
    opts: &FitOptions,
    r: &FitResult,
) -> String {
    let mut md = format!(
        "# Material fit: {name}\n\nData: `{source}`, {} points at {} temperatures. Reference temperature {}. \
         {} Kelvin units asked, {} kept; {} shift law.\n\n",
        data.len(),
        r.residuals.len(),
        crate::units::Temperature { kelvin: r.reference_temperature.kelvin },
        opts.units,
        r.chain.kelvin.len(),
        r.shift.name()
    );
    if r.poor {
        let _ = writeln!(
            md,
            "**Poor fit kept on request (--accept-poor-fit): RMS |E*| error {:.1} % > {:.1} %.**\n",
            100.0 * r.modulus_rms,
            100.0 * opts.max_residual
        );
    }
    let _ = writeln!(
        md,
        "The fit holds over the data's temperatures ({:.2} to {:.2} °C) and reduced frequencies {:.3e} to {:.3e} Hz \
         at the reference; outside them the chain extrapolates.\n",
        r.residuals.first().map_or(f64::NAN, |t| t.temperature_k - CELSIUS_ZERO),
        r.residuals.last().map_or(f64::NAN, |t| t.temperature_k - CELSIUS_ZERO),
        r.reduced_range_hz[0],
        r.reduced_range_hz[1]
    );
    let [d, a, b, g] = r.sigmoid;
    let _ = writeln!(md, "## Master curve (step 1)\n\nlog|E*| = δ + α/(1 + exp(β + γ·log f_r)), |E*| in Pa, f_r in Hz: δ = {d:.4}, α = {a:.4}, β = {b:.4}, γ = {g:.4}.\n");
    let _ = writeln!(
        md,
        "## Shift law\n\n{}\n",
        match &r.shift {
            ShiftLaw::Wlf { c1, c2 } => format!("WLF: C1 = {c1:.4}, C2 = {c2:.3} K"),
            ShiftLaw::Arrhenius { activation_energy } =>
                format!("Arrhenius: E_a = {:.2} kJ/mol", activation_energy / 1e3),
            other => other.name().to_string(),
        }
    );
    let _ = writeln!(md, "## Residuals by temperature\n\n| T (°C) | points | \\|E*\\| RMS | \\|E*\\| max | φ RMS (°) | log a_T free (step 1) | log a_T law |\n|---:|---:|---:|---:|---:|---:|---:|");
    for t in &r.residuals {
        let _ = writeln!(
            md,
            "| {:.2} | {} | {:.2} % | {:.2} % | {} | {:.3} | {:.3} |",
            t.temperature_k - CELSIUS_ZERO,
            t.points,
            100.0 * t.modulus_rms,
            100.0 * t.modulus_max,
            if t.phase_rms_deg.is_nan() {
                "—".into()
            } else {
                format!("{:.2}", t.phase_rms_deg)
            },
            t.log_shift_free,
            t.log_shift_law
        );
    }
    let _ = writeln!(
        md,
        "\nOverall RMS error of |E*|: {:.2} %.\n",
        100.0 * r.modulus_rms
    );
    let ch = &r.chain;
    let _ = writeln!(md, "## The GK chain at the reference temperature\n\n| element | E (Pa) | C (Pa·s) | time C/E (s) |\n|---|---:|---:|---:|");
    let _ = writeln!(
        md,
        "| Maxwell | {:.4e} | {} | {} |",
        ch.maxwell_modulus,
        ch.maxwell_viscosity
            .map_or("∞ (no dashpot)".into(), |c| format!("{c:.4e}")),
        ch.maxwell_viscosity
            .map_or("—".into(), |c| format!("{:.3e}", c / ch.maxwell_modulus))
    );
    for (i, k) in ch.kelvin.iter().enumerate() {
        let _ = writeln!(
            md,
            "| Kelvin {} | {:.4e} | {:.4e} | {:.3e} |",
            i + 1,
            k.modulus,
            k.viscosity,
            k.retardation_time()
        );
    }
    md.push_str("\n![fit](fit.png)\n");
    md
}

fn plots(
    png: &Path,
    name: &str,
    data: &[DataPoint],
    r: &FitResult,
) -> std::result::Result<(), Box<dyn std::error::Error>> {
    let [modulus, phase, shifts, creep] = fit_series(data, r);
    let t_ref = r.reference_temperature.kelvin;
    render!(png, (1400, 1000), |root| {
        let root = root.titled(
            &format!("{name}: material fit at {:.2} °C", t_ref - CELSIUS_ZERO),
            ("sans-serif", 24),
        )?;
        let areas = root.split_evenly((2, 2));
        log_panel(
            &areas[0],
            "master curve: data shifted, the chain, the sigmoid",
            "reduced frequency (Hz)",
            "|E*| (Pa)",
            &modulus,
            true,
        )?;
        log_panel(
            &areas[1],
            "phase angle",
            "reduced frequency (Hz)",
            "φ (°)",
            &phase,
            false,
        )?;
        shift_panel(&areas[2], &shifts)?;
        log_panel(
            &areas[3],
            "creep compliance of the fitted chain",
            "time (s)",
            "J(t) (1/Pa)",
            &creep,
            true,
        )?;
    })
}

/// The four panels' series: the master curve (data shifted by
/// temperature, the chain, the sigmoid), the phase angle, the shift
/// factors (free and the law) and the chain's creep compliance.
fn fit_series(data: &[DataPoint], r: &FitResult) -> [Vec<Series>; 4] {
    let two_pi = 2.0 * std::f64::consts::PI;
    let t_ref = r.reference_temperature.kelvin;
    let temps: Vec<f64> = r.residuals.iter().map(|t| t.temperature_k).collect();
    let (mut modulus, mut phase) = (Vec::new(), Vec::new());
    for (c, &t) in temps.iter().enumerate() {
        let a_t = r.shift.shift(t, t_ref).unwrap_or(f64::NAN);
        let here: Vec<&DataPoint> = data.iter().filter(|d| d.temperature_k == t).collect();
        let label = format!("{:.1} °C", t - CELSIUS_ZERO);
        modulus.push(Series {
            label: label.clone(),
            points: here
                .iter()
                .map(|d| (d.frequency_hz * a_t, d.modulus_pa))
                .collect(),
            colour: c,
            markers: true,
        });
        if r.measured_phase {
            phase.push(Series {
                label,
                points: here
                    .iter()
                    .filter_map(|d| Some((d.frequency_hz * a_t, d.phase_rad?.to_degrees())))
                    .collect(),
                colour: c,
                markers: true,
            });
        }
    }
    let (f0, f1) = (r.reduced_range_hz[0] / 10.0, r.reduced_range_hz[1] * 10.0);
    let freqs: Vec<f64> = (0..=80)
        .map(|i| f0 * (f1 / f0).powf(i as f64 / 80.0))
        .collect();
    let black = 7; // grey in the palette
    modulus.push(Series::line(
        "GK chain",
        freqs
            .iter()
            .map(|&f| (f, r.chain.dynamic_modulus(two_pi * f).0))
            .collect(),
        black,
    ));
    modulus.push(Series::line(
        "sigmoid",
        freqs
            .iter()
            .map(|&f| (f, 10f64.powf(fit::sigmoid(&r.sigmoid, f.log10()))))
            .collect(),
        9,
    ));
    phase.push(Series::line(
        "GK chain",
        freqs
            .iter()
            .map(|&f| (f, r.chain.dynamic_modulus(two_pi * f).1.to_degrees()))
            .collect(),
        black,
    ));
    let shifts = vec![
        Series {
            label: "free (step 1)".into(),
            points: r
                .residuals
                .iter()
                .map(|t| (t.temperature_k - CELSIUS_ZERO, 10f64.powf(t.log_shift_free)))
                .collect(),
            colour: 0,
            markers: true,
        },
        Series::line(
            r.shift.name(),
            (0..=40)
                .map(|i| {
                    let t = temps[0] + (temps[temps.len() - 1] - temps[0]) * i as f64 / 40.0;
                    (
                        t - CELSIUS_ZERO,
                        r.shift.shift(t, t_ref).unwrap_or(f64::NAN),
                    )
                })
                .collect(),
            1,
        ),
    ];
    let times: Vec<f64> = (0..=80)
        .map(|i| (1.0 / (two_pi * f1)) * (f1 / f0).powf(i as f64 / 80.0))
        .collect();
    let creep = vec![Series::line(
        "J(t) of the chain",
        times
            .iter()
            .map(|&t| (t, r.chain.creep_compliance(t)))
            .collect(),
        0,
    )];
    [modulus, phase, shifts, creep]
}

/// a_T against temperature (°C, linear axis; a_T on a log axis).
fn shift_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    series: &[Series],
) -> std::result::Result<(), Box<dyn std::error::Error>>
where
    DB::ErrorType: 'static,
{
    let pts = || {
        series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|p| p.1.is_finite() && p.1 > 0.0)
    };
    let (x0, x1) = pts().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
        (a.min(p.0), b.max(p.0))
    });
    let (y0, y1) = pts().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
        (a.min(p.1), b.max(p.1))
    });
    let mut chart = ChartBuilder::on(area)
        .caption("shift factors", ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(x0 - 2.0..x1 + 2.0, (y0 * 0.5..y1 * 2.0).log_scale())?;
    chart
        .configure_mesh()
        .x_desc("temperature (°C)")
        .y_desc("a_T")
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .label_style(("sans-serif", 13))
        .draw()?;
    for s in series {
        let colour = super::plot::PALETTE[s.colour % super::plot::PALETTE.len()];
        if s.markers {
            chart
                .draw_series(s.points.iter().map(|&p| Circle::new(p, 5, colour.filled())))?
                .label(s.label.clone())
                .legend(move |(x, y)| Circle::new((x + 9, y), 4, colour.filled()));
        } else {
            chart
                .draw_series(LineSeries::new(
                    s.points.iter().copied(),
                    colour.stroke_width(2),
                ))?
                .label(s.label.clone())
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 18, y)], colour.stroke_width(2))
                });
        }
    }
    legend(&mut chart)?;
    Ok(())
}
