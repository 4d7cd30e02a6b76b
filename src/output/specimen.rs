//! Outputs of a specimen run: `stress_strain.csv` (stress, damage measures
//! by type and notch zone), `summary.json`, `stress_strain.png` (stress and
//! damage evolution, like Figs. 15 and 20–22), `damage_map.png` (contacts
//! with D > 0.75 at the peak and at the end, like Figs. 16, 19, 23–24),
//! `run.mcap` (Foxglove) and VTK snapshots under `vtk/` (ParaView).
//! Every file is written atomically.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::mcap::CLOUD_STRIDE;
use super::plot::{ensure_font, legend_height, legend_strip, render, LegendStyle, PALETTE};
use super::{create_dir, vtu, write_atomic, write_json};
use crate::dem::{Model, State, SEVERE_DAMAGE};
use crate::error::{Error, Result};
use crate::record::{SpecimenSample, SpecimenSummary};
use crate::scene::Scene;
use crate::specimen::{ContactType, Specimen};

const FONT: &str = "sans-serif";

/// Writes a specimen run's files as the run goes and at its end.
pub struct Writer {
    dir: PathBuf,
    title: String,
    size: [f64; 3],
    notch: [f64; 2],
}

fn out_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Output {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Colour of a damage value: blue (intact) → red (D = 1).
fn damage_colour(d: f64) -> [u8; 3] {
    let d = d.clamp(0.0, 1.0);
    [
        (40.0 + 215.0 * d) as u8,
        (90.0 * (1.0 - d) + 40.0) as u8,
        (200.0 * (1.0 - d) + 30.0) as u8,
    ]
}

/// Mean damage of each particle's damage-capable contacts.
fn particle_damage(m: &Model, damage: &[f64]) -> Vec<f64> {
    let mut sum = vec![0.0; m.particles()];
    let mut cnt = vec![0u32; m.particles()];
    for (c, &d) in damage.iter().enumerate() {
        if !m.damage_capable(c) {
            continue;
        }
        for p in m.pair[c] {
            sum[p as usize] += d;
            cnt[p as usize] += 1;
        }
    }
    sum.iter()
        .zip(&cnt)
        .map(|(s, &c)| if c > 0 { s / c as f64 } else { 0.0 })
        .collect()
}

impl Writer {
    /// A writer into `dir` for `scene` on `specimen`.
    pub fn new(dir: &Path, scene: &Scene, model: &Model, specimen: &Specimen) -> Result<Self> {
        create_dir(dir)?;
        let laws: Vec<&str> = model.laws.iter().flatten().map(|l| l.kind.name()).collect();
        Ok(Self {
            dir: dir.to_path_buf(),
            title: format!("{} — {}", scene.name, laws.join(", ")),
            size: specimen.spec.size,
            notch: [specimen.spec.notch_depth, specimen.spec.notch_height],
        })
    }

    /// Write the snapshot of step `n`: VTK particles and contacts, and the
    /// point cloud that `run.mcap` is built from.
    pub fn snapshot(&mut self, m: &Model, s: &State, n: u64) -> Result<()> {
        let vtk = self.dir.join("vtk");
        create_dir(&vtk)?;
        let damage: Vec<f64> = s.contacts.iter().map(|c| c.damage).collect();
        let pd = particle_damage(m, &damage);
        let np = m.particles();
        let field = [("time_s", n as f64 * m.dt), ("strain", m.strain_at(n))];
        // Particles: current centres, displacement, radius, phase, damage.
        let displacement: Vec<[f64; 3]> =
            s.x.iter()
                .zip(&m.reference)
                .map(|(x, x0)| [x[0] - x0[0], x[1] - x0[1], x[2] - x0[2]])
                .collect();
        let t = vtu::unstructured(
            &s.x,
            &vtu::Cells::Vertices,
            &field,
            &[
                vtu::Array {
                    name: "displacement",
                    values: vtu::Values::Vec3(&displacement),
                },
                vtu::Array {
                    name: "radius",
                    values: vtu::Values::F64(&m.radius),
                },
                vtu::Array {
                    name: "phase",
                    values: vtu::Values::U8(m.phase.iter().map(|p| *p as u8).collect()),
                },
                vtu::Array {
                    name: "damage",
                    values: vtu::Values::F64(&pd),
                },
            ],
            &[],
        );
        write_atomic(&vtk.join(format!("particles_{n:09}.vtu")), t.as_bytes())?;
        // Contacts as lines between the current centres, with D, type and F_n.
        let normal_force: Vec<f64> = s.contacts.iter().map(|c| c.normal.force[0]).collect();
        let t = vtu::unstructured(
            &s.x,
            &vtu::Cells::Lines(&m.pair),
            &field,
            &[],
            &[
                vtu::Array {
                    name: "damage",
                    values: vtu::Values::F64(&damage),
                },
                vtu::Array {
                    name: "type",
                    values: vtu::Values::U8(m.kind.iter().map(|k| *k as u8).collect()),
                },
                vtu::Array {
                    name: "normal_force",
                    values: vtu::Values::F64(&normal_force),
                },
            ],
        );
        write_atomic(&vtk.join(format!("contacts_{n:09}.vtu")), t.as_bytes())?;
        // The Foxglove point cloud, kept as a small binary beside the VTK.
        let mut cloud = Vec::with_capacity(np * CLOUD_STRIDE);
        for (x, d) in s.x.iter().zip(&pd) {
            for c in x {
                cloud.extend_from_slice(&(*c as f32).to_le_bytes());
            }
            cloud.extend_from_slice(&(*d as f32).to_le_bytes());
            let rgb = damage_colour(*d);
            cloud.extend_from_slice(&[rgb[0], rgb[1], rgb[2], 255]);
        }
        write_atomic(&vtk.join(format!("cloud_{n:09}.bin")), &cloud)
    }

    /// Rewrite `stress_strain.csv` from the samples.
    pub fn write_csv(&self, samples: &[SpecimenSample]) -> Result<()> {
        write_atomic(&self.dir.join("stress_strain.csv"), csv(samples).as_bytes())
    }

    /// Write every end-of-run file.
    pub fn finish(
        &mut self,
        summary: &SpecimenSummary,
        samples: &[SpecimenSample],
        model: &Model,
        state: &State,
        damage_at_peak: &[f32],
        peak_step: u64,
    ) -> Result<()> {
        self.write_csv(samples)?;
        write_json(&self.dir.join("summary.json"), summary)?;
        let png = self.dir.join("stress_strain.png");
        curves(&png, &self.title, samples).map_err(|e| out_err(&png, e))?;
        let final_d: Vec<f32> = state.contacts.iter().map(|c| c.damage as f32).collect();
        let map = self.dir.join("damage_map.png");
        let mut states = Vec::new();
        if damage_at_peak.len() == final_d.len() {
            states.push((format!("at the peak (step {peak_step})"), damage_at_peak));
        }
        let last = format!("end (step {})", state.step.saturating_sub(1));
        states.push((last, &final_d[..]));
        damage_map(&map, &self.title, model, &states, self.size, self.notch)
            .map_err(|e| out_err(&map, e))?;
        let end_d: Vec<f64> = state.contacts.iter().map(|c| c.damage).collect();
        write_atomic(
            &self.dir.join("damage.csv"),
            damage_csv(model, damage_at_peak, &end_d).as_bytes(),
        )?;
        write_series(&self.dir.join("vtk"), model)?;
        write_atomic(&self.dir.join("outputs.md"), OUTPUTS_MD.as_bytes())?;
        super::mcap::write_run(&self.dir, samples, model.particles(), model.dt)
    }
}

/// `damage.csv`: one row per contact (the order of `vtk/contacts_*.vtu`'s
/// cells): its particles, type, notch zone, and D at the peak sample and
/// at the end. The peak column is empty where no peak map was kept.
pub fn damage_csv(model: &Model, at_peak: &[f32], at_end: &[f64]) -> String {
    let mut s = String::with_capacity(model.pair.len() * 40 + 100);
    s.push_str("contact,particle_i,particle_j,type,notch_zone,damage_at_peak,damage_final\n");
    let peak_known = at_peak.len() == model.pair.len();
    for (k, p) in model.pair.iter().enumerate() {
        let peak = if peak_known {
            at_peak[k].to_string()
        } else {
            String::new()
        };
        let _ = writeln!(
            s,
            "{k},{},{},{},{},{peak},{}",
            p[0],
            p[1],
            model.kind[k] as u8,
            u8::from(model.notch_zone[k]),
            at_end.get(k).copied().unwrap_or(f64::NAN)
        );
    }
    s
}

/// `particles.vtu.series` and `contacts.vtu.series` (ParaView's file-series
/// JSON): every snapshot in `vtk/` with its simulated time, so the time axis
/// is seconds of the test, not frame numbers.
fn write_series(vtk: &Path, m: &Model) -> Result<()> {
    let Ok(entries) = std::fs::read_dir(vtk) else {
        return Ok(());
    };
    let mut names: Vec<String> = entries
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    for kind in ["particles", "contacts"] {
        let files: Vec<serde_json::Value> = names
            .iter()
            .filter_map(|name| {
                let step: u64 = name
                    .strip_prefix(&format!("{kind}_"))?
                    .strip_suffix(".vtu")?
                    .parse()
                    .ok()?;
                Some(serde_json::json!({ "name": name, "time": step as f64 * m.dt }))
            })
            .collect();
        let series = serde_json::json!({ "file-series-version": "1.0", "files": files });
        write_json(&vtk.join(format!("{kind}.vtu.series")), &series)?;
    }
    Ok(())
}

/// What every file of a specimen run folder holds, with units and signs.
const OUTPUTS_MD: &str = "# The outputs of a gkdem specimen run

Units are SI throughout (m, s, N, Pa, J). Tension is positive: a positive
stress or normal force pulls, a negative one pushes. Axes: x across the
notches, y through the thickness, z along the loading axis (the bottom
wall at z = 0 is fixed, the top wall moves up at the loading velocity).

| file | what |
|---|---|
| `stress_strain.csv` | one row per sample (columns below) |
| `summary.json` | the run: scene, backend, adapter, precision, Δt and Δt_c, peaks, end reason, Table 10 counts, provenance (version, commit, command line, overrides, host, times) |
| `scene.resolved.toml` | the scene as run, every default written out: `gkdem run` on it repeats the run |
| `stress_strain.png` | gross and net stress and damage by contact type against strain |
| `damage_map.png` | contacts with D > 0.75 at the peak sample and at the end (x and z in mm) |
| `run.mcap` | Foxglove: `/stress_strain` and `/damage` (JSON), `/particles` (point cloud coloured by damage) |
| `damage.csv` | one row per contact, in the order of the cells of `vtk/contacts_<step>.vtu`: `contact` (index), `particle_i`, `particle_j`, `type` (0 aggregate–aggregate, 1 aggregate–mastic, 2 mastic–mastic), `notch_zone` (1 if the contact point lies in the notch zone, SPEC §6), `damage_at_peak` (D at the peak sample, the map of `damage_map.png`; empty if none was kept), `damage_final` (D at the end) |
| `vtk/particles_<step>.vtu` | VTK XML unstructured grid (ParaView, the `vtk` package, meshio): particle centres (m) as vertex cells with `displacement` (m), `radius` (m), `phase` (0 mastic, 1 aggregate), `damage` (mean D of its contacts); field data `time_s` (s), `strain` |
| `vtk/contacts_<step>.vtu` | contacts as line cells between the current centres with `damage` (D), `type` (0 aggregate–aggregate, 1 aggregate–mastic, 2 mastic–mastic) and `normal_force` (N, tension positive); the same field data |
| `vtk/particles.vtu.series`, `vtk/contacts.vtu.series` | ParaView file series: open one to get the snapshots on a time axis in seconds of the test |
| `vtk/cloud_<step>.bin` | the point cloud of each snapshot (x, y, z, damage as f32, RGBA as u8), from which `run.mcap` is built at the end of every run and resume |
| `checkpoint.bin` | the state and the damage map at the peak for `gkdem resume` (checksummed; bound to this folder's `scene.resolved.toml` by its SHA-256; only with `--checkpoint-every` or after a signal) |

`stress_strain.csv` columns: `step`; `time_s` (s); `strain` (top-wall
displacement / height); `stress_gross_pa`, `stress_net_pa` (top-wall force
over the gross and the net (ligament) section, Pa); `stress_bottom_pa`
(bottom-wall force over the gross section: equilibrium check);
`damage_aggregate_aggregate`, `damage_aggregate_mastic`,
`damage_mastic_mastic`, `damage_all`, `damage_notch_zone` (ΣD / number of
damage-capable contacts, 0–1; SPEC §6); `damaged_over_075`, `broken`
(contacts with D > 0.75 and D = 1); `kinetic_energy_j` (J); `wall_work_j`
(work of the top wall on the specimen, J).
";

/// The CSV text of the samples.
pub fn csv(samples: &[SpecimenSample]) -> String {
    let mut s = String::with_capacity(samples.len() * 260 + 300);
    s.push_str(
        "step,time_s,strain,stress_gross_pa,stress_net_pa,stress_bottom_pa,damage_aggregate_aggregate,\
         damage_aggregate_mastic,damage_mastic_mastic,damage_all,damage_notch_zone,damaged_over_075,broken,\
         kinetic_energy_j,wall_work_j\n",
    );
    for p in samples {
        let _ = writeln!(
            s,
            "{},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{},{},{:.6e},{:.6e}",
            p.step,
            p.time_s,
            p.strain,
            p.stress_gross_pa,
            p.stress_net_pa,
            p.stress_bottom_pa,
            p.damage[0],
            p.damage[1],
            p.damage[2],
            p.damage[3],
            p.damage_notch_zone,
            p.damaged_over_075,
            p.broken,
            p.kinetic_energy_j,
            p.wall_work_j
        );
    }
    s
}

type DrawResult<DB> =
    std::result::Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// Stress (gross and net, MPa) and damage by type (%) against strain (%).
fn curves(
    path: &Path,
    title: &str,
    samples: &[SpecimenSample],
) -> std::result::Result<(), Box<dyn std::error::Error>> {
    render!(path, (1000, 620), |root| {
        draw_curves(&root, title, samples)?;
    })
}

/// The axis ranges of the curves: strain (%), stress (MPa), damage (%).
struct CurveRanges {
    x_max: f64,
    y_min: f64,
    y_max: f64,
    d_top: f64,
}

impl CurveRanges {
    fn of(samples: &[SpecimenSample]) -> Self {
        let x_max = samples
            .iter()
            .map(|s| s.strain * 100.0)
            .fold(0.0, f64::max)
            .max(1e-9)
            * 1.02;
        let y_max = samples
            .iter()
            .map(|s| s.stress_net_pa.max(s.stress_gross_pa) / 1e6)
            .fold(0.0, f64::max)
            .max(1e-9)
            * 1.1;
        let y_min = samples
            .iter()
            .map(|s| s.stress_gross_pa.min(s.stress_net_pa) / 1e6)
            .fold(0.0, f64::min);
        let d_max = samples
            .iter()
            .flat_map(|s| s.damage.iter().copied().chain([s.damage_notch_zone]))
            .fold(0.0, f64::max);
        let d_top = if d_max > 0.0 {
            (d_max * 100.0 * 1.1).min(105.0)
        } else {
            1.0
        };
        Self {
            x_max,
            y_min,
            y_max,
            d_top,
        }
    }
}

/// A damage curve: palette index, name, (strain %, damage %) points.
type DamageSeries = (usize, &'static str, Vec<(f64, f64)>);

/// The damage curves to draw (%, against strain %): by contact type, all,
/// and the notch zone; types with no damage left out ("all" always drawn).
fn damage_series(samples: &[SpecimenSample]) -> Vec<DamageSeries> {
    let names = [
        "aggregate–aggregate",
        "aggregate–mastic",
        "mastic–mastic",
        "all",
        "notch zone",
    ];
    let mut out = Vec::new();
    for (k, name) in names.iter().enumerate() {
        let series: Vec<(f64, f64)> = samples
            .iter()
            .map(|s| {
                let d = if k < 4 {
                    s.damage[k]
                } else {
                    s.damage_notch_zone
                };
                (s.strain * 100.0, d * 100.0)
            })
            .collect();
        if series.iter().all(|p| p.1 == 0.0) && k != crate::dem::DAMAGE_ALL {
            continue;
        }
        out.push((k, *name, series));
    }
    out
}

fn draw_curves<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    samples: &[SpecimenSample],
) -> DrawResult<DB> {
    let CurveRanges {
        x_max,
        y_min,
        y_max,
        d_top,
    } = CurveRanges::of(samples);
    let series = damage_series(samples);
    // The legend in a strip below the chart: it never covers a curve.
    let cols = 3;
    let h = area.dim_in_pixel().1;
    let strip = legend_height(2 + series.len(), cols).min(h / 2);
    let (area, legend) = area.split_vertically(h - strip);
    let mut entries = Vec::new();
    let mut chart = ChartBuilder::on(&area)
        .caption(title, (FONT, 22))
        .margin(14)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .right_y_label_area_size(65)
        .build_cartesian_2d(0.0..x_max, y_min..y_max)?
        .set_secondary_coord(0.0..x_max, 0.0..d_top);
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
        .y_desc("contact damage (%, dashed)")
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .draw()?;
    let black = RGBColor(20, 20, 20);
    chart.draw_series(LineSeries::new(
        samples
            .iter()
            .map(|s| (s.strain * 100.0, s.stress_gross_pa / 1e6)),
        black.stroke_width(2),
    ))?;
    entries.push((
        "stress, gross section".to_string(),
        LegendStyle {
            colour: black,
            width: 2,
            dashed: false,
            marker: None,
        },
    ));
    let grey = RGBColor(130, 130, 130);
    chart.draw_series(LineSeries::new(
        samples
            .iter()
            .map(|s| (s.strain * 100.0, s.stress_net_pa / 1e6)),
        grey.stroke_width(1),
    ))?;
    entries.push((
        "stress, net section".to_string(),
        LegendStyle {
            colour: grey,
            width: 1,
            dashed: false,
            marker: None,
        },
    ));
    for (k, name, series) in series {
        let colour = PALETTE[k % PALETTE.len()];
        // A dash pattern per series: coinciding damage curves (all and
        // mastic–mastic in a mastic specimen) show both colours.
        let (dash, gap) = [(6, 4), (3, 6), (10, 5), (2, 3), (8, 2)][k % 5];
        chart.draw_secondary_series(DashedLineSeries::new(
            series,
            dash,
            gap,
            colour.stroke_width(2),
        ))?;
        entries.push((
            format!("damage, {name}"),
            LegendStyle {
                colour,
                width: 2,
                dashed: true,
                marker: None,
            },
        ));
    }
    legend_strip(&legend, &entries, cols)?;
    Ok(())
}

/// Cross-sections (x across, z up) of the contacts with D > 0.75, one
/// column per state, one row per layer through the thickness (three for a
/// thick specimen, like Figs. 23–24), coloured by contact type.
fn damage_map(
    path: &Path,
    title: &str,
    m: &Model,
    states: &[(String, &[f32])],
    size: [f64; 3],
    notch: [f64; 2],
) -> std::result::Result<(), Box<dyn std::error::Error>> {
    ensure_font();
    let max_d = m.radius.iter().fold(0.0f64, |a, &r| a.max(2.0 * r));
    let layers = if size[1] > 6.0 * max_d { 3 } else { 1 };
    let cell = (
        420u32,
        (420.0 * size[2] / size[0]).clamp(200.0, 900.0) as u32,
    );
    render!(
        path,
        (cell.0 * states.len() as u32, cell.1 * layers as u32 + 50),
        |root| {
            let root = root.titled(
                &format!("{title}: contacts with D > {SEVERE_DAMAGE}"),
                (FONT, 20),
            )?;
            let rows = root.split_evenly((layers, states.len()));
            for layer in 0..layers {
                let (y0, y1) = (
                    size[1] * layer as f64 / layers as f64,
                    size[1] * (layer + 1) as f64 / layers as f64,
                );
                for (col, (label, d)) in states.iter().enumerate() {
                    let area = &rows[layer * states.len() + col];
                    damage_panel(area, m, label, d, (y0, y1), layers, size, notch)?;
                }
            }
        }
    )
}

/// The colour of a contact type in the damage maps.
fn type_colour(t: ContactType) -> RGBColor {
    match t {
        ContactType::AggregateAggregate => RGBColor(44, 160, 44),
        ContactType::AggregateMastic => RGBColor(255, 127, 14),
        _ => RGBColor(214, 39, 40),
    }
}

/// One panel of a damage map: the contacts with D > 0.75 of the layer
/// `y0 ≤ y < y1` (m) in one state, over the notches, by contact type.
#[allow(clippy::too_many_arguments)]
fn damage_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    m: &Model,
    label: &str,
    d: &[f32],
    (y0, y1): (f64, f64),
    layers: usize,
    size: [f64; 3],
    notch: [f64; 2],
) -> std::result::Result<(), Box<dyn std::error::Error>>
where
    DB::ErrorType: 'static,
{
    let count = d
        .iter()
        .enumerate()
        .filter(|(c, &v)| {
            f64::from(v) > SEVERE_DAMAGE && m.point[*c][1] >= y0 && m.point[*c][1] < y1
        })
        .count();
    let cap = if layers > 1 {
        format!("{label}, y {:.1}–{:.1} mm: {count}", y0 * 1e3, y1 * 1e3)
    } else {
        format!("{label}: {count}")
    };
    let mut chart = ChartBuilder::on(area)
        .caption(cap, (FONT, 15))
        .margin(8)
        .x_label_area_size(40)
        .y_label_area_size(48)
        .build_cartesian_2d(0.0..size[0] * 1e3, 0.0..size[2] * 1e3)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x (mm)")
        .y_desc("z (mm)")
        .label_style((FONT, 12))
        .axis_desc_style((FONT, 13))
        .draw()?;
    // The notches.
    let (nd, nh) = (notch[0] * 1e3, notch[1] * 1e3);
    let zc = size[2] * 0.5e3;
    if nd > 0.0 {
        let g = RGBColor(200, 200, 200).filled();
        chart.draw_series([
            Rectangle::new([(0.0, zc - nh / 2.0), (nd, zc + nh / 2.0)], g),
            Rectangle::new(
                [
                    (size[0] * 1e3 - nd, zc - nh / 2.0),
                    (size[0] * 1e3, zc + nh / 2.0),
                ],
                g,
            ),
        ])?;
    }
    // One series per contact type, so the legend names the colours.
    for (t, name) in [
        (ContactType::AggregateAggregate, "aggregate–aggregate"),
        (ContactType::AggregateMastic, "aggregate–mastic"),
        (ContactType::MasticMastic, "mastic–mastic"),
    ] {
        let dots: Vec<_> = d
            .iter()
            .enumerate()
            .filter_map(|(c, &v)| {
                let p = m.point[c];
                (m.kind[c] == t && f64::from(v) > SEVERE_DAMAGE && p[1] >= y0 && p[1] < y1)
                    .then(|| Circle::new((p[0] * 1e3, p[2] * 1e3), 2, type_colour(t).filled()))
            })
            .collect();
        if dots.is_empty() {
            continue;
        }
        let colour = type_colour(t);
        chart
            .draw_series(dots)?
            .label(name)
            .legend(move |(x, y)| Circle::new((x + 5, y), 4, colour.filled()));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, 12))
        .draw()?;
    Ok(())
}
