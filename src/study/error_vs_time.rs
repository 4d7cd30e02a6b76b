//! `gkdem error-vs-time SCENE`: what a faster setting costs in accuracy.
//! The scene runs as the reference (CPU f64 at the scene's Δt, cached), then
//! CPU f64 at 2Δt and 4Δt (mass scaling 4× and 16× keep them stable), GPU
//! f32, GPU mixed and f64 where the adapter has SHADER_F64, and GPU f32 at
//! 2Δt and 4Δt; each
//! is compared with the reference on the peak stress, the strain at the
//! peak, the largest stress difference over the curve (relative to the
//! peak) and the final damage. Writes `errors.csv`, `errors.md` and
//! `error_vs_time.png`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use plotters::prelude::*;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::gpu::Precision;
use crate::output::{self, plot::ensure_font, write_atomic};
use crate::run::{self, Backend, RunOptions, Sample};
use crate::scene::SceneKind;

/// One setting to compare.
#[derive(Clone, Debug)]
pub struct Setting {
    /// Short label.
    pub label: String,
    /// Backend.
    pub backend: Backend,
    /// GPU precision.
    pub precision: Precision,
    /// Δt multiple.
    pub dt_factor: f64,
    /// Mass scaling factor (specimens only).
    pub mass_scaling: f64,
}

/// One row of the table.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    /// Setting label.
    pub label: String,
    /// Backend that ran it.
    pub backend: String,
    /// Precision.
    pub precision: String,
    /// Time step, s.
    pub dt_s: f64,
    /// Mass scaling.
    pub mass_scaling: f64,
    /// Wall-clock time of the run, s.
    pub wall_s: f64,
    /// Peak stress, Pa.
    pub peak_stress_pa: f64,
    /// |Δ peak| / reference peak.
    pub peak_error: f64,
    /// |Δ strain at peak| / reference strain at peak.
    pub strain_at_peak_error: f64,
    /// max |σ − σ_ref| over the common strain range / reference peak.
    pub curve_error: f64,
    /// |final damage − reference final damage|.
    pub final_damage_error: f64,
    /// Why the setting did not run, if it did not.
    pub skipped: Option<String>,
}

/// The default settings (the list).
pub fn settings(specimen: bool) -> Vec<Setting> {
    let s = |label: &str, backend, precision, dt_factor: f64, mass: f64| Setting {
        label: label.to_string(),
        backend,
        precision,
        dt_factor,
        mass_scaling: if specimen { mass } else { 1.0 },
    };
    use Backend::{Cpu, Gpu};
    use Precision::{Mixed, F32, F64};
    if specimen {
        vec![
            s("cpu_f64_dt", Cpu, F64, 1.0, 1.0),
            s("cpu_f64_2dt_mass4", Cpu, F64, 2.0, 4.0),
            s("cpu_f64_4dt_mass16", Cpu, F64, 4.0, 16.0),
            s("gpu_f32_dt", Gpu, F32, 1.0, 1.0),
            s("gpu_mixed_dt", Gpu, Mixed, 1.0, 1.0),
            s("gpu_f64_dt", Gpu, F64, 1.0, 1.0),
            s("gpu_f32_2dt_mass4", Gpu, F32, 2.0, 4.0),
            s("gpu_f32_4dt_mass16", Gpu, F32, 4.0, 16.0),
        ]
    } else {
        // Kinematic: no particle dynamics, so no mass scaling is needed.
        vec![
            s("cpu_f64_dt", Cpu, F64, 1.0, 1.0),
            s("cpu_f64_2dt", Cpu, F64, 2.0, 1.0),
            s("cpu_f64_4dt", Cpu, F64, 4.0, 1.0),
            s("gpu_f32_dt", Gpu, F32, 1.0, 1.0),
            s("gpu_mixed_dt", Gpu, Mixed, 1.0, 1.0),
            s("gpu_f64_dt", Gpu, F64, 1.0, 1.0),
            s("gpu_f32_2dt", Gpu, F32, 2.0, 1.0),
            s("gpu_f32_4dt", Gpu, F32, 4.0, 1.0),
        ]
    }
}

/// Stress of `samples` at `strain` by linear interpolation (None outside).
fn stress_at(samples: &[Sample], strain: f64) -> Option<f64> {
    let k = samples.partition_point(|s| s.strain < strain);
    if k == 0 {
        return (samples.first()?.strain == strain).then(|| samples[0].stress_pa);
    }
    let b = samples.get(k)?;
    let a = &samples[k - 1];
    let t = if b.strain > a.strain {
        (strain - a.strain) / (b.strain - a.strain)
    } else {
        0.0
    };
    Some(a.stress_pa + t * (b.stress_pa - a.stress_pa))
}

/// The largest stress difference over the common strain range, over the peak.
pub fn curve_error(reference: &[Sample], other: &[Sample], peak: f64) -> f64 {
    reference
        .iter()
        .filter_map(|r| stress_at(other, r.strain).map(|s| (s - r.stress_pa).abs()))
        .fold(0.0, f64::max)
        / peak.abs().max(f64::MIN_POSITIVE)
}

/// Run the comparison for the scene at `path` (with `overrides`).
pub fn run(
    path: &Path,
    overrides: &[String],
    out: Option<&Path>,
    quiet: bool,
) -> Result<(PathBuf, Vec<Row>)> {
    let (base, _) = crate::scene::load_with_toml(path, overrides)?;
    let specimen = matches!(base.kind, SceneKind::Specimen(_));
    let dir = out
        .map(Path::to_path_buf)
        .unwrap_or_else(|| Path::new("out").join(format!("{}_error_vs_time", base.name)));
    output::create_dir(&dir)?;
    // One study per output folder at a time (a second is refused, exit 2);
    // each setting's run locks its own subfolder as well.
    let _lock = crate::io::DirLock::acquire(&dir)?;
    let mut rows = Vec::new();
    let mut reference: Option<Cached> = None;
    for s in settings(specimen) {
        let mut o = overrides.to_vec();
        o.push(format!("time.dt={:e}", base.dt * s.dt_factor));
        if specimen {
            o.push(format!("time.mass_scaling={}", s.mass_scaling));
            // The same number of snapshots, kept small.
            o.push("output.snapshot_every=100000000".into());
        }
        let (sc, toml) = crate::scene::load_with_toml(path, &o)?;
        let opts = RunOptions {
            backend: s.backend,
            precision: s.precision,
            quiet: true,
            out_dir: Some(dir.join(&s.label)),
            scene_toml: toml,
            ..Default::default()
        };
        if !quiet {
            eprintln!("  {:<22} ...", s.label);
        }
        // The reference is cached by the scene it ran (after overrides).
        let cache = reference_cache(&opts.scene_toml);
        if reference.is_none() {
            if let Some(c) = read_cached(&cache) {
                rows.push(row(
                    &s, "cpu", "f64", sc.dt, c.wall_s, c.peak, 0.0, 0.0, 0.0, 0.0,
                ));
                reference = Some(c);
                continue;
            }
        }
        let report = match run::run_scene(&sc, &opts) {
            Ok(r) => r,
            Err(e) if s.backend == Backend::Gpu => {
                if std::env::var("GKDEM_REQUIRE_GPU").as_deref() == Ok("1") {
                    return Err(e);
                }
                rows.push(skipped_row(&s, sc.dt, e.to_string()));
                continue;
            }
            Err(e) => return Err(e),
        };
        let reference = match &reference {
            Some(r) => r,
            None => {
                let c = Cached::of(&report);
                if let Ok(text) = serde_json::to_vec(&c) {
                    let _ = output::create_dir(&crate::specimen::cache_dir());
                    let _ = write_atomic(&cache, &text);
                }
                reference.insert(c)
            }
        };
        rows.push(measured_row(&s, &report, reference));
    }
    write_tables(&dir, &base.name, &rows)?;
    let png = dir.join("error_vs_time.png");
    plot(&png, &base.name, &rows).map_err(|e| Error::Output {
        path: png.clone(),
        message: e.to_string(),
    })?;
    Ok((dir, rows))
}

#[derive(Serialize, serde::Deserialize)]
struct Cached {
    samples: Vec<Sample>,
    peak: f64,
    strain_at_peak: f64,
    final_damage: f64,
    wall_s: f64,
}

impl Cached {
    /// The reference's figures from its run.
    fn of(report: &run::RunReport) -> Self {
        let sm = &report.summary;
        Cached {
            samples: report.samples.clone(),
            peak: sm.peak_stress_pa,
            strain_at_peak: sm.strain_at_peak,
            final_damage: sm.final_damage,
            wall_s: sm.wall_s,
        }
    }
}

/// A setting the machine cannot run (no GPU, no f64 shaders): `why`.
fn skipped_row(s: &Setting, dt: f64, why: String) -> Row {
    Row {
        label: s.label.clone(),
        backend: "gpu".into(),
        precision: s.precision.name().into(),
        dt_s: dt,
        mass_scaling: s.mass_scaling,
        wall_s: f64::NAN,
        peak_stress_pa: f64::NAN,
        peak_error: f64::NAN,
        strain_at_peak_error: f64::NAN,
        curve_error: f64::NAN,
        final_damage_error: f64::NAN,
        skipped: Some(why),
    }
}

/// Setting `s`'s run against the reference's.
fn measured_row(s: &Setting, report: &run::RunReport, reference: &Cached) -> Row {
    let sm = &report.summary;
    let (ref_peak, ref_strain) = (reference.peak, reference.strain_at_peak);
    Row {
        label: s.label.clone(),
        backend: sm.backend.clone(),
        precision: sm.precision.clone(),
        dt_s: sm.dt_s,
        mass_scaling: sm.mass_scaling,
        wall_s: sm.wall_s,
        peak_stress_pa: sm.peak_stress_pa,
        peak_error: (sm.peak_stress_pa - ref_peak).abs() / ref_peak.abs(),
        strain_at_peak_error: (sm.strain_at_peak - ref_strain).abs()
            / ref_strain.abs().max(f64::MIN_POSITIVE),
        curve_error: curve_error(&reference.samples, &report.samples, ref_peak),
        final_damage_error: (sm.final_damage - reference.final_damage).abs(),
        skipped: None,
    }
}

fn reference_cache(scene_toml: &str) -> PathBuf {
    use sha2::Digest;
    let h = sha2::Sha256::digest(format!("{}\n{scene_toml}", env!("CARGO_PKG_VERSION")).as_bytes());
    let key: String = h.iter().take(10).map(|b| format!("{b:02x}")).collect();
    crate::specimen::cache_dir().join(format!("reference_{key}.json"))
}

fn read_cached(path: &Path) -> Option<Cached> {
    serde_json::from_slice(&std::fs::read(path).ok()?).ok()
}

#[allow(clippy::too_many_arguments)]
fn row(
    s: &Setting,
    backend: &str,
    precision: &str,
    dt: f64,
    wall_s: f64,
    peak: f64,
    peak_error: f64,
    strain_at_peak_error: f64,
    curve_error: f64,
    final_damage_error: f64,
) -> Row {
    Row {
        label: s.label.clone(),
        backend: backend.into(),
        precision: precision.into(),
        dt_s: dt,
        mass_scaling: s.mass_scaling,
        wall_s,
        peak_stress_pa: peak,
        peak_error,
        strain_at_peak_error,
        curve_error,
        final_damage_error,
        skipped: None,
    }
}

fn write_tables(dir: &Path, name: &str, rows: &[Row]) -> Result<()> {
    let mut csv = String::from(
        "label,backend,precision,dt_s,mass_scaling,wall_s,peak_stress_pa,peak_error,strain_at_peak_error,curve_error,final_damage_error,skipped\n",
    );
    let mut md = format!(
        "# Error against run time: {name}\n\nReference: `cpu_f64_dt` (the scene's Δt on the f64 CPU reference).\n\n\
         | setting | backend | precision | Δt (s) | mass × | wall (s) | peak (MPa) | peak err | strain@peak err | curve err | final D err |\n\
         |---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n"
    );
    for r in rows {
        let _ = writeln!(
            csv,
            "{},{},{},{:e},{},{:.4},{:.6e},{:.3e},{:.3e},{:.3e},{:.3e},{}",
            r.label,
            r.backend,
            r.precision,
            r.dt_s,
            r.mass_scaling,
            r.wall_s,
            r.peak_stress_pa,
            r.peak_error,
            r.strain_at_peak_error,
            r.curve_error,
            r.final_damage_error,
            r.skipped.as_deref().unwrap_or("").replace(',', ";")
        );
        match &r.skipped {
            Some(why) => {
                let _ = writeln!(
                    md,
                    "| {} | {} | {} | {:.3e} | {} | — | — | — | — | — | — (not run: {why}) |",
                    r.label, r.backend, r.precision, r.dt_s, r.mass_scaling
                );
            }
            None => {
                let _ = writeln!(
                    md,
                    "| {} | {} | {} | {:.3e} | {} | {:.2} | {:.4} | {:.2e} | {:.2e} | {:.2e} | {:.2e} |",
                    r.label,
                    r.backend,
                    r.precision,
                    r.dt_s,
                    r.mass_scaling,
                    r.wall_s,
                    r.peak_stress_pa / 1e6,
                    r.peak_error,
                    r.strain_at_peak_error,
                    r.curve_error,
                    r.final_damage_error
                );
            }
        }
    }
    write_atomic(&dir.join("errors.csv"), csv.as_bytes())?;
    write_atomic(&dir.join("errors.md"), md.as_bytes())?;
    output::write_json(&dir.join("errors.json"), &rows)
}

fn plot(
    path: &Path,
    name: &str,
    rows: &[Row],
) -> std::result::Result<(), Box<dyn std::error::Error>> {
    ensure_font();
    let ran: Vec<&Row> = rows
        .iter()
        .filter(|r| r.skipped.is_none() && r.label != "cpu_f64_dt")
        .collect();
    crate::output::plot::render!(path, (900, 600), |root| {
        // Errors on a log axis; an exact match (GPU f64 on the two-particle
        // test) is drawn at the floor.
        let floor = 1e-12;
        let t_min = rows
            .iter()
            .filter(|r| r.wall_s.is_finite())
            .map(|r| r.wall_s)
            .fold(f64::INFINITY, f64::min)
            .max(1e-3);
        let t_max = rows
            .iter()
            .filter(|r| r.wall_s.is_finite())
            .map(|r| r.wall_s)
            .fold(0.0, f64::max)
            .max(t_min * 2.0);
        let e_max = ran
            .iter()
            .map(|r| r.curve_error.max(r.peak_error))
            .fold(floor * 10.0, f64::max);
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("{name}: error against run time (reference: CPU f64 at Δt)"),
                ("sans-serif", 20),
            )
            .margin(14)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(
                (t_min * 0.7..t_max * 1.4).log_scale(),
                (floor..e_max * 3.0).log_scale(),
            )?;
        chart
            .configure_mesh()
            .x_desc("wall time (s)")
            .y_desc("error (relative to the reference peak)")
            .x_label_formatter(&|v| format!("{v:.2}"))
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .draw()?;
        let colour = |r: &Row| {
            if r.backend == "gpu" {
                RGBColor(214, 39, 40)
            } else {
                RGBColor(31, 119, 180)
            }
        };
        chart
            .draw_series(
                ran.iter().map(|r| {
                    Circle::new((r.wall_s, r.curve_error.max(floor)), 6, colour(r).filled())
                }),
            )?
            .label("largest stress difference over the curve")
            .legend(|(x, y)| Circle::new((x + 10, y), 5, BLACK.filled()));
        chart
            .draw_series(
                ran.iter().map(|r| {
                    TriangleMarker::new((r.wall_s, r.peak_error.max(floor)), 6, colour(r))
                }),
            )?
            .label("peak stress")
            .legend(|(x, y)| TriangleMarker::new((x + 10, y), 5, BLACK));
        chart.draw_series(ran.iter().map(|r| {
            Text::new(
                r.label.clone(),
                (r.wall_s, r.curve_error.max(floor) * 1.6),
                ("sans-serif", 13),
            )
        }))?;
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()?;
    })
}
