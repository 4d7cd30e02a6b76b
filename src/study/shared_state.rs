//! `gkdem error-vs-time RUN_DIR --steps N`: the GPU precisions against the
//! CPU f64 reference from one shared state — a run's checkpoint, so at the
//! run's own loading rate and Δt, and late in the loading, where the
//! accumulated values are large and each step's increments tiny against
//! them (issue 11, item 3: the regime the from-rest cross-checks miss).
//!
//! The CPU reference and each GPU precision (f32, mixed, f64) step N steps
//! from the checkpointed state with the scene's physics (its damping
//! included: damping's sign(v) amplifies any rounding difference, so the
//! GPU f64 row is the floor that amplification sets). Compared: the load
//! cell (top plate force) at every step, the largest top force of the
//! window, every contact's force at the end and the damage at the end.
//! Writes `shared_state.csv`, `shared_state.md`, `shared_state.png` and
//! the per-step differences it plots, `shared_state_trace.csv`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use plotters::prelude::*;
use serde::Serialize;

use crate::dem::{CpuStepper, Model, State};
use crate::error::{Error, Result};
use crate::gpu::{GpuStepper, Precision};
use crate::output::{self, write_atomic};

/// Steps per GPU submit batch between progress lines.
const BATCH: u64 = 2_000;

/// One precision's errors against the CPU reference.
#[derive(Clone, Debug, Serialize)]
pub struct SharedRow {
    /// `cpu_f64` or `gpu_<precision>`.
    pub label: String,
    /// Precision.
    pub precision: String,
    /// Steps from the shared state.
    pub steps: u64,
    /// Wall-clock time of the steps, s.
    pub wall_s: f64,
    /// max over the steps |F_top − F_top,ref| / max |F_top,ref|.
    pub load_cell_error: f64,
    /// |max F_top − max F_top,ref| / max F_top,ref over the window.
    pub window_peak_error: f64,
    /// max over contacts |ΔF| / max |F| at the end (normal and shear
    /// components).
    pub contact_force_error: f64,
    /// Contacts whose broken state differs from the reference's at the end.
    pub broken_differ: usize,
    /// max over contacts |D − D_ref| at the end.
    pub damage_error: f64,
    /// Why the setting did not run, if it did not.
    pub skipped: Option<String>,
}

/// The largest contact-force difference of two states (normal and shear
/// components) and the largest force of `a`, N.
pub fn force_difference(a: &State, b: &State) -> (f64, f64) {
    let (mut diff, mut fmax) = (0.0f64, 0.0f64);
    for (x, y) in a.contacts.iter().zip(&b.contacts) {
        let (fx, fy) = (x.shear_force(), y.shear_force());
        let ax = [x.normal_force(), fx[0], fx[1], fx[2]];
        let ay = [y.normal_force(), fy[0], fy[1], fy[2]];
        for k in 0..4 {
            fmax = fmax.max(ax[k].abs());
            diff = diff.max((ax[k] - ay[k]).abs());
        }
    }
    (diff, fmax)
}

/// Run the comparison from the checkpoint in `run_dir` for `steps` steps.
pub fn run(
    run_dir: &Path,
    steps: u64,
    out: Option<&Path>,
    quiet: bool,
) -> Result<(PathBuf, Vec<SharedRow>)> {
    if steps == 0 {
        return Err(Error::Usage(
            "--steps 0: the comparison needs at least one step".into(),
        ));
    }
    let (scene, model, state) = crate::run::load_checkpoint(run_dir)?;
    crate::run::signal::install();
    let dir = out
        .map(Path::to_path_buf)
        .unwrap_or_else(|| Path::new("out").join(format!("{}_shared_state", scene.name)));
    output::create_dir(&dir)?;
    // One study per output folder at a time (a second is refused, exit 2).
    let _lock = crate::io::DirLock::acquire(&dir)?;
    let start_step = state.step;
    let strain = model.strain_at(start_step.saturating_sub(1));
    if !quiet {
        eprintln!(
            "shared state: {} at step {start_step} (strain {:.4} %), {} particles, {} contacts, Δt = {:.3e} s; {steps} steps each",
            run_dir.display(),
            strain * 100.0,
            model.particles(),
            model.contacts(),
            model.dt
        );
    }
    // The reference.
    let t0 = Instant::now();
    let mut cpu = CpuStepper::new(model.clone());
    cpu.set_state(state.clone());
    let reference: Vec<f64> = (0..steps).map(|_| cpu.step().top).collect();
    let ref_wall = t0.elapsed().as_secs_f64();
    let ref_state = cpu.state().clone();
    if !quiet {
        eprintln!("  cpu_f64: {ref_wall:.1} s");
    }
    let mut rows = vec![SharedRow {
        label: "cpu_f64".into(),
        precision: "f64".into(),
        steps,
        wall_s: ref_wall,
        load_cell_error: 0.0,
        window_peak_error: 0.0,
        contact_force_error: 0.0,
        broken_differ: 0,
        damage_error: 0.0,
        skipped: None,
    }];
    let mut traces: Vec<(String, Vec<f64>)> = Vec::new();
    let require = std::env::var("GKDEM_REQUIRE_GPU").as_deref() == Ok("1");
    let gpu = match crate::gpu::open(Precision::F32) {
        Ok(g) => Some(g),
        Err(e) if !require => {
            for p in [Precision::F32, Precision::Mixed, Precision::F64] {
                rows.push(skipped(p, steps, e.to_string()));
            }
            None
        }
        Err(e) => return Err(e),
    };
    if let Some(g) = &gpu {
        for p in [Precision::F32, Precision::Mixed, Precision::F64] {
            if let Err(why) = g.check_precision(p) {
                rows.push(skipped(p, steps, why.to_string()));
                continue;
            }
            let (tops, end, wall) = gpu_run(g, &model, &state, p, steps, quiet)?;
            let (row, trace) = against_reference(&reference, &ref_state, p, &tops, &end, wall);
            traces.push((row.label.clone(), trace));
            rows.push(row);
        }
    }
    let title = format!(
        "{} from {} at step {start_step} (strain {:.4} %), {steps} steps, Δt = {:.3e} s, {} m/s",
        scene.name,
        run_dir.display(),
        strain * 100.0,
        model.dt,
        model.velocity
    );
    write_tables(&dir, &title, &rows)?;
    write_traces(&dir, &reference, &traces)?;
    let png = dir.join("shared_state.png");
    plot(&png, &title, &traces).map_err(|e| Error::Output {
        path: png.clone(),
        message: e.to_string(),
    })?;
    Ok((dir, rows))
}

/// `steps` steps of the GPU at precision `p` from `state`: the top wall's
/// force at each step, the end state and the wall time, s.
fn gpu_run(
    g: &crate::gpu::Gpu,
    model: &Model,
    state: &State,
    p: Precision,
    steps: u64,
    quiet: bool,
) -> Result<(Vec<f64>, State, f64)> {
    let t0 = Instant::now();
    let mut stepper = GpuStepper::new(g, model.clone(), state, p)?;
    let mut tops = Vec::with_capacity(steps as usize);
    let mut done = 0;
    while done < steps {
        let k = BATCH.min(steps - done);
        tops.extend(stepper.advance(k)?.iter().map(|f| f.top));
        done += k;
        if crate::run::signal::interrupted() {
            return Err(Error::Run(format!(
                "interrupted during gpu_{} at step {done} of {steps}; nothing written",
                p.name()
            )));
        }
        if !quiet {
            eprint!(
                "\r  gpu_{}: {done}/{steps} steps, {:.0} s",
                p.name(),
                t0.elapsed().as_secs_f64()
            );
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    let end = stepper.read_state()?;
    if !quiet {
        eprintln!();
    }
    Ok((tops, end, wall))
}

/// A GPU run at precision `p` (top forces `tops`, end state `end`, wall
/// time `wall`) against the CPU's `reference` forces and `ref_state`: its
/// row and its load-cell error at every step.
fn against_reference(
    reference: &[f64],
    ref_state: &State,
    p: Precision,
    tops: &[f64],
    end: &State,
    wall: f64,
) -> (SharedRow, Vec<f64>) {
    let scale = reference.iter().fold(0.0f64, |m, f| m.max(f.abs()));
    let ref_peak = reference.iter().copied().fold(f64::MIN, f64::max);
    let load = reference
        .iter()
        .zip(tops)
        .map(|(r, g)| (r - g).abs())
        .fold(0.0f64, f64::max)
        / scale.max(f64::MIN_POSITIVE);
    let peak = tops.iter().copied().fold(f64::MIN, f64::max);
    let (df, fmax) = force_difference(ref_state, end);
    let pairs = || ref_state.contacts.iter().zip(&end.contacts);
    let broken_differ = pairs().filter(|(a, b)| a.broken != b.broken).count();
    let damage_error = pairs()
        .map(|(a, b)| (a.damage - b.damage).abs())
        .fold(0.0f64, f64::max);
    let trace = reference
        .iter()
        .zip(tops)
        .map(|(r, g)| (r - g).abs() / scale.max(f64::MIN_POSITIVE))
        .collect();
    let row = SharedRow {
        label: format!("gpu_{}", p.name()),
        precision: p.name().into(),
        steps: tops.len() as u64,
        wall_s: wall,
        load_cell_error: load,
        window_peak_error: (peak - ref_peak).abs() / ref_peak.abs().max(f64::MIN_POSITIVE),
        contact_force_error: df / fmax.max(f64::MIN_POSITIVE),
        broken_differ,
        damage_error,
        skipped: None,
    };
    (row, trace)
}

fn skipped(p: Precision, steps: u64, why: String) -> SharedRow {
    SharedRow {
        label: format!("gpu_{}", p.name()),
        precision: p.name().into(),
        steps,
        wall_s: f64::NAN,
        load_cell_error: f64::NAN,
        window_peak_error: f64::NAN,
        contact_force_error: f64::NAN,
        broken_differ: 0,
        damage_error: f64::NAN,
        skipped: Some(why),
    }
}

fn write_tables(dir: &Path, title: &str, rows: &[SharedRow]) -> Result<()> {
    let mut csv = String::from(
        "label,precision,steps,wall_s,load_cell_error,window_peak_error,contact_force_error,broken_differ,damage_error,skipped\n",
    );
    let mut md = format!(
        "# GPU precisions from one shared state\n\n{title}\n\nReference: `cpu_f64` (the CPU f64 reference from the same state).\n\n\
         | setting | wall (s) | load cell err | window peak err | contact force err | broken differ | max ΔD |\n\
         |---|---:|---:|---:|---:|---:|---:|\n"
    );
    for r in rows {
        let _ = writeln!(
            csv,
            "{},{},{},{:.3},{:.3e},{:.3e},{:.3e},{},{:.3e},{}",
            r.label,
            r.precision,
            r.steps,
            r.wall_s,
            r.load_cell_error,
            r.window_peak_error,
            r.contact_force_error,
            r.broken_differ,
            r.damage_error,
            r.skipped.as_deref().unwrap_or("").replace(',', ";")
        );
        match &r.skipped {
            Some(why) => {
                let _ = writeln!(
                    md,
                    "| {} | — | — | — | — | — | — (not run: {why}) |",
                    r.label
                );
            }
            None => {
                let _ = writeln!(
                    md,
                    "| {} | {:.1} | {:.2e} | {:.2e} | {:.2e} | {} | {:.2e} |",
                    r.label,
                    r.wall_s,
                    r.load_cell_error,
                    r.window_peak_error,
                    r.contact_force_error,
                    r.broken_differ,
                    r.damage_error
                );
            }
        }
    }
    write_atomic(&dir.join("shared_state.csv"), csv.as_bytes())?;
    write_atomic(&dir.join("shared_state.md"), md.as_bytes())
}

/// `shared_state_trace.csv`: per step, the reference's top force and each
/// precision's load-cell difference relative to the largest reference
/// force (the plot's data).
fn write_traces(dir: &Path, reference: &[f64], traces: &[(String, Vec<f64>)]) -> Result<()> {
    let mut csv = String::from("step,reference_top_force_n");
    for (label, _) in traces {
        let _ = write!(csv, ",{label}");
    }
    csv.push('\n');
    for (k, r) in reference.iter().enumerate() {
        let _ = write!(csv, "{},{r:.9e}", k + 1);
        for (_, e) in traces {
            let _ = write!(csv, ",{:.3e}", e.get(k).copied().unwrap_or(f64::NAN));
        }
        csv.push('\n');
    }
    write_atomic(&dir.join("shared_state_trace.csv"), csv.as_bytes())
}

/// The load-cell difference against the step, one line per precision.
fn plot(
    path: &Path,
    title: &str,
    traces: &[(String, Vec<f64>)],
) -> std::result::Result<(), Box<dyn std::error::Error>> {
    let floor = 1e-12;
    let n = traces.iter().map(|t| t.1.len()).max().unwrap_or(1).max(2);
    let top = traces
        .iter()
        .flat_map(|t| t.1.iter().copied())
        .fold(floor * 10.0, f64::max);
    crate::output::plot::render!(path, (900, 580), |root| {
        let (area, footer) = root.split_vertically(555);
        let mut chart = ChartBuilder::on(&area)
            .caption(
                "load cell against the CPU f64 reference, from one shared state",
                ("sans-serif", 20),
            )
            .margin(14)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(0..n as u64, (floor..top * 3.0).log_scale())?;
        chart
            .configure_mesh()
            .x_desc("steps from the shared state")
            .y_desc("|ΔF_top| / max |F_top,ref|")
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .draw()?;
        let colours = [
            RGBColor(214, 39, 40),
            RGBColor(44, 160, 44),
            RGBColor(31, 119, 180),
        ];
        for (k, (label, e)) in traces.iter().enumerate() {
            let c = colours[k % colours.len()];
            // At most ~1,000 points: the largest difference of each stride,
            // so no spike is dropped.
            let stride = (e.len() / 1000).max(1);
            let points: Vec<(u64, f64)> = e
                .chunks(stride)
                .enumerate()
                .map(|(i, w)| ((i * stride) as u64, w.iter().copied().fold(floor, f64::max)))
                .collect();
            chart
                .draw_series(LineSeries::new(points, c.stroke_width(2)))?
                .label(label.clone())
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 18, y)], c.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()?;
        footer.draw(&Text::new(
            title.to_string(),
            (14, 4),
            ("sans-serif", 12).into_font(),
        ))?;
    })
}
