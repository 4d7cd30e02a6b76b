//! Parameter sweeps (`gkdem sweep`, `gkdem collect`): a base scene and a
//! grid of values (the cartesian product), lists varied together (`zip`)
//! and explicit variants, each variant a folder named by its index and its
//! values. The local backend runs the variants in parallel on this machine,
//! as many at once as cores and memory allow; re-running a sweep skips the
//! finished variants and resumes the checkpointed ones. `collect` gathers
//! every finished variant into `results.csv`, `results.md` and an overlay
//! plot, one column per swept parameter.
//!
//! ```toml
//! [sweep]
//! name = "notched_strength_energy"
//! scene = "small_notched_gk_bilinear.toml"       # relative to this file
//! [sweep.grid]
//! "contacts.mastic_mastic.tensile_strength" = ["5 MPa", "6.12 MPa", "7 MPa"]
//! "contacts.mastic_mastic.fracture_energy_mode_i" = ["0.2 N/mm", "0.35 N/mm"]
//! ```

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::output::{self, plot};
use crate::record::Sample;
use crate::run::{self, Backend, RunOptions};
use crate::scene;

/// A sweep file as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSweepFile {
    sweep: RawSweep,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSweep {
    name: String,
    #[serde(default)]
    title: String,
    /// The base scene of every variant that names none itself.
    #[serde(default)]
    scene: Option<String>,
    #[serde(default)]
    grid: BTreeMap<String, Vec<toml::Value>>,
    #[serde(default)]
    zip: BTreeMap<String, Vec<toml::Value>>,
    #[serde(default)]
    variant: Vec<RawSweepVariant>,
    #[serde(default)]
    slurm: super::slurm_settings::SlurmSettings,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSweepVariant {
    #[serde(default)]
    label: String,
    /// This variant's base scene (default: the sweep's).
    #[serde(default)]
    scene: Option<String>,
    /// The sub-plot of the overlay it belongs to (a paper figure's panel).
    #[serde(default)]
    panel: String,
    #[serde(default)]
    set: BTreeMap<String, toml::Value>,
}

/// One variant of a sweep.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SweepVariant {
    /// Position in the sweep.
    pub index: usize,
    /// Folder (and scene) name: index and values.
    pub name: String,
    /// Label (explicit variants) or the values joined.
    pub label: String,
    /// Swept key → value as given (TOML text).
    pub params: BTreeMap<String, String>,
    /// The base scene file (absolute where it resolves).
    #[serde(default)]
    pub scene_file: PathBuf,
    /// Overlay panel (empty: one panel for all).
    #[serde(default)]
    pub panel: String,
    /// The variant's assignments as `key=VALUE` in TOML syntax, in the
    /// order they are applied (what a Slurm task passes to `--set`).
    #[serde(default)]
    pub assignments: Vec<String>,
}

/// A validated sweep.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// Output folder name.
    pub name: String,
    /// Plot title.
    pub title: String,
    /// Every swept key, in column order.
    pub keys: Vec<String>,
    /// The variants with their validated scenes.
    pub variants: Vec<(SweepVariant, scene::Scene)>,
    /// The overrides given for every variant (`--set`), applied after the
    /// sweep's own values.
    pub overrides: Vec<String>,
    /// `[sweep.slurm]`: how the Slurm backend submits.
    pub slurm: super::slurm_settings::SlurmSettings,
}

/// What `sweep.json` records for `collect`.
#[derive(Debug, Serialize, Deserialize)]
struct Manifest {
    name: String,
    title: String,
    keys: Vec<String>,
    variants: Vec<SweepVariant>,
    /// A sweep of a lab scene: its variants hold `load_displacement.csv`
    /// and a lab summary (older manifests: false).
    #[serde(default)]
    lab: bool,
}

fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// A scene key and the value a variant gives it.
type Assignment = (String, toml::Value);

/// One variant before validation.
struct Combination {
    /// Label (empty: made from its values).
    label: String,
    /// Its assignments, in order.
    set: Vec<Assignment>,
    /// Its own base scene, if it names one.
    scene: Option<String>,
    /// Its overlay panel.
    panel: String,
}

/// The value sets of a sweep: the grid's cartesian product times the zipped
/// rows, then the explicit variants.
fn combinations(file: &str, raw: &RawSweep) -> Result<Vec<Combination>> {
    let mut rows: Vec<Vec<Assignment>> = vec![Vec::new()];
    for (key, values) in &raw.grid {
        if values.is_empty() {
            return Err(Error::scene(
                file,
                format!("sweep.grid.{key}"),
                "an empty list",
            ));
        }
        rows = rows
            .iter()
            .flat_map(|r| {
                values.iter().map(move |v| {
                    let mut r = r.clone();
                    r.push((key.clone(), v.clone()));
                    r
                })
            })
            .collect();
    }
    if let Some((first, values)) = raw.zip.iter().next() {
        let n = values.len();
        for (key, v) in &raw.zip {
            if v.len() != n {
                return Err(Error::scene(
                    file,
                    format!("sweep.zip.{key}"),
                    format!(
                        "{} values, but `{first}` has {n}: zipped lists go together",
                        v.len()
                    ),
                ));
            }
        }
        rows = rows
            .iter()
            .flat_map(|r| {
                (0..n).map(move |i| {
                    let mut r = r.clone();
                    for (key, v) in &raw.zip {
                        r.push((key.clone(), v[i].clone()));
                    }
                    r
                })
            })
            .collect();
    }
    let mut out: Vec<Combination> = Vec::new();
    if !raw.grid.is_empty() || !raw.zip.is_empty() {
        out.extend(rows.into_iter().map(|set| Combination {
            label: String::new(),
            set,
            scene: None,
            panel: String::new(),
        }));
    }
    for v in &raw.variant {
        out.push(Combination {
            label: v.label.clone(),
            set: v.set.iter().map(|(k, x)| (k.clone(), x.clone())).collect(),
            scene: v.scene.clone(),
            panel: v.panel.clone(),
        });
    }
    if out.is_empty() {
        return Err(Error::scene(
            file,
            "sweep",
            "nothing to sweep: give [sweep.grid], [sweep.zip] or [[sweep.variant]]",
        ));
    }
    Ok(out)
}

/// Read and validate a sweep file: every variant's scene is validated, with
/// `overrides` applied to all of them after the sweep's own values.
pub fn load(path: &Path, overrides: &[String]) -> Result<Sweep> {
    let file = path.display().to_string();
    let raw: RawSweepFile =
        scene::deserialize(&file, study_as_sweep(&file, scene::read_toml(path)?)?)?;
    let raw = raw.sweep;
    scene::check_folder_name(&file, "sweep.name", raw.name.trim())?;
    let mut keys: Vec<String> = Vec::new();
    let combos = combinations(&file, &raw)?;
    for c in &combos {
        for (k, _) in &c.set {
            if !keys.contains(k) {
                keys.push(k.clone());
            }
        }
    }
    let width = combos.len().to_string().len().max(3);
    let mut bases: BTreeMap<PathBuf, toml::Value> = BTreeMap::new();
    let mut variants = Vec::new();
    for (index, c) in combos.into_iter().enumerate() {
        let (key, rel) = match (&c.scene, &raw.scene) {
            (Some(s), _) => (format!("sweep.variant[{}].scene", index), s.clone()),
            (None, Some(s)) => ("sweep.scene".to_string(), s.clone()),
            (None, None) => {
                return Err(Error::scene(
                    &file,
                    "sweep.scene",
                    format!(
                        "variant {index} names no scene: give `scene` in [sweep] or in the variant"
                    ),
                ))
            }
        };
        let base_path = scene::relative_to(path, &rel);
        if !bases.contains_key(&base_path) {
            let doc = scene::read_toml(&base_path).map_err(|e| {
                Error::scene(&file, &key, format!("cannot read the base scene: {e}"))
            })?;
            bases.insert(base_path.clone(), doc);
        }
        let variant = variant(
            &file,
            index,
            width,
            c,
            base_path.clone(),
            &bases[&base_path],
            overrides,
        )?;
        variants.push(variant);
    }
    Ok(Sweep {
        name: raw.name.trim().to_string(),
        title: raw.title,
        keys,
        variants,
        overrides: overrides.to_vec(),
        slurm: raw.slurm,
    })
}

/// Variant `index` (named with `width` digits) of sweep file `file`:
/// combination `c` set on its base scene `base` (read from `base_path`),
/// then the command line's `overrides`, validated as a scene.
fn variant(
    file: &str,
    index: usize,
    width: usize,
    c: Combination,
    base_path: PathBuf,
    base: &toml::Value,
    overrides: &[String],
) -> Result<(SweepVariant, scene::Scene)> {
    let set = c.set;
    let params: BTreeMap<String, String> = set
        .iter()
        .map(|(k, v)| (k.clone(), value_text(v)))
        .collect();
    let values: Vec<String> = set
        .iter()
        .map(|(k, v)| {
            let short = k.rsplit('.').next().unwrap_or(k);
            format!("{short}={}", value_text(v))
        })
        .collect();
    let label = if c.label.is_empty() {
        values.join(", ")
    } else {
        c.label
    };
    let name = format!(
        "{index:0width$}_{}",
        super::slug(&values.join("_"), &['.', '-'], 60)
    );
    let scene_file = base_path.display().to_string();
    let mut value = base.clone();
    for (k, v) in &set {
        scene::set_value(&scene_file, &mut value, k, v.clone())?;
    }
    for o in overrides {
        scene::apply_override(&scene_file, &mut value, o)?;
    }
    scene::set_value(
        &scene_file,
        &mut value,
        "scene.name",
        toml::Value::String(name.clone()),
    )?;
    let sc = scene::from_value(&base_path, value)
        .map_err(|e| e.in_context(|f| format!("{file} (variant {index} `{label}`, scene {f})")))?;
    let assignments = set
        .iter()
        .map(|(k, v)| format!("{k}={v}"))
        .chain(overrides.iter().cloned())
        .chain(std::iter::once(format!(
            "scene.name={}",
            toml::Value::String(name.clone())
        )))
        .collect();
    Ok((
        SweepVariant {
            index,
            name,
            label,
            params,
            scene_file: std::path::absolute(&base_path).unwrap_or(base_path),
            panel: c.panel,
            assignments,
        },
        sc,
    ))
}

/// A study file (`[study]` and `[[variant]]`, the format of gkdem before
/// sweeps) as the sweep it is: the same variants, each with its scene and
/// panel. A sweep file passes through unchanged.
fn study_as_sweep(file: &str, doc: toml::Value) -> Result<toml::Value> {
    let toml::Value::Table(mut t) = doc else {
        return Ok(doc);
    };
    let Some(study) = t.remove("study") else {
        return Ok(toml::Value::Table(t));
    };
    let mut sweep = match study {
        toml::Value::Table(s) => s,
        _ => return Err(Error::scene(file, "study", "expected a table")),
    };
    if let Some(name) = sweep.get("name").and_then(|n| n.as_str()) {
        scene::check_folder_name(file, "study.name", name.trim())?;
    }
    if let Some(v) = t.remove("variant") {
        sweep.insert("variant".into(), v);
    }
    if let Some((k, _)) = t.iter().next() {
        return Err(Error::scene(
            file,
            k.as_str(),
            "unknown key in a study file",
        ));
    }
    let mut out = toml::Table::new();
    out.insert("sweep".into(), toml::Value::Table(sweep));
    Ok(toml::Value::Table(out))
}

use super::sweep_status::finished_summary;
pub(super) use super::sweep_status::{md_escape, md_row, status, Status};

/// How a sweep runs.
#[derive(Debug, Clone, Default)]
pub struct SweepOptions {
    /// Backend of every variant.
    pub backend: Backend,
    /// GPU precision of every variant.
    pub precision: crate::gpu::Precision,
    /// No per-variant lines.
    pub quiet: bool,
    /// Memory limit, GiB (default: what the machine has).
    pub max_memory_gib: Option<f64>,
    /// Checkpoint every this many steps (specimen variants).
    pub checkpoint_every: Option<u64>,
}

/// Run every variant that is not finished into `out/<sweep>/` (or `out_dir`)
/// on this machine, then collect. Returns the sweep folder.
pub fn run_local(sweep: &Sweep, out_dir: Option<&Path>, opts: &SweepOptions) -> Result<PathBuf> {
    let dir = out_dir
        .map(Path::to_path_buf)
        .unwrap_or_else(|| Path::new("out").join(&sweep.name));
    output::create_dir(&dir)?;
    write_manifest(sweep, &dir)?;
    // As many at once as memory allows (the rayon pool bounds it by cores).
    let limit = run::budget::memory_limit(opts.max_memory_gib);
    let largest = sweep
        .variants
        .iter()
        .map(|(_, s)| run::budget::estimate(s).memory_bytes)
        .fold(0.0, f64::max);
    let at_once = match limit {
        Some(l) if largest > 0.0 => ((l / largest).floor() as usize).max(1),
        _ => sweep.variants.len().max(1),
    };
    let mut failures = Vec::new();
    for chunk in sweep.variants.chunks(at_once) {
        let results: Vec<(String, Result<()>)> = chunk
            .par_iter()
            .map(|(v, sc)| (v.name.clone(), run_variant(&dir, v, sc, opts)))
            .collect();
        for (name, r) in results {
            if let Err(e) = r {
                failures.push(format!("{name}: {e}"));
            }
        }
        // A signal stops the sweep after the variants under way have
        // checkpointed: running it again skips the finished ones and
        // resumes the rest.
        if run::signal::interrupted() {
            return Err(Error::Interrupted(format!(
                "sweep interrupted by a signal: finished variants are kept and checkpointed ones resume; run the same `gkdem sweep` again to go on ({})",
                dir.display()
            )));
        }
    }
    collect(&dir)?;
    if !failures.is_empty() {
        return Err(Error::Run(format!(
            "{} of {} variants failed (the others are collected in {}):\n  {}",
            failures.len(),
            sweep.variants.len(),
            dir.display(),
            failures.join("\n  ")
        )));
    }
    Ok(dir)
}

pub(super) fn write_manifest(sweep: &Sweep, dir: &Path) -> Result<()> {
    let manifest = Manifest {
        name: sweep.name.clone(),
        title: sweep.title.clone(),
        keys: sweep.keys.clone(),
        variants: sweep.variants.iter().map(|(v, _)| v.clone()).collect(),
        lab: sweep.variants.iter().any(|(_, sc)| sc.lab.is_some()),
    };
    output::write_json(&dir.join("sweep.json"), &manifest)
}

fn run_variant(dir: &Path, v: &SweepVariant, sc: &scene::Scene, opts: &SweepOptions) -> Result<()> {
    let vdir = dir.join(&v.name);
    let ropts = RunOptions {
        backend: opts.backend,
        precision: opts.precision,
        out_dir: Some(vdir.clone()),
        quiet: true,
        max_memory_gib: opts.max_memory_gib,
        checkpoint_every: opts.checkpoint_every,
        scene_toml: scene::to_document(&sc.source.display().to_string(), &sc.document)?,
        overrides: v.params.iter().map(|(k, x)| format!("{k}={x}")).collect(),
        ..Default::default()
    };
    let st = status(&vdir);
    let what = match st {
        Status::Finished => "finished: skipped",
        Status::Resumable => "resumed",
        Status::Fresh => "ran",
    };
    match (st, sc.lab.is_some()) {
        (Status::Finished, _) => {}
        (Status::Resumable, false) => {
            run::resume(&vdir, &ropts, None)?;
        }
        (Status::Resumable, true) => {
            run::lab_resume::resume(&vdir, &ropts)?;
        }
        (Status::Fresh, false) => {
            run::run_scene(sc, &ropts)?;
        }
        (Status::Fresh, true) => {
            run::run_lab_scene(sc, &ropts)?;
        }
    }
    if !opts.quiet {
        eprintln!("  {:<40} {what}", v.name);
    }
    Ok(())
}

/// Post-peak ductility of a curve: the strain from its peak until the
/// stress first falls below half the peak after it (to the curve's end if
/// it never does); NaN for an empty curve. A `results.csv` column.
pub fn softening_strain(curve: &[Sample]) -> f64 {
    let Some((ip, p)) = curve
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.stress_pa.total_cmp(&b.1.stress_pa))
    else {
        return f64::NAN;
    };
    let end = curve[ip..]
        .iter()
        .find(|s| s.stress_pa < 0.5 * p.stress_pa)
        .or(curve.last())
        .map_or(p.strain, |s| s.strain);
    end - p.strain
}

/// The (strain, stress, damage) curve of a run folder's stress_strain.csv.
fn read_curve(dir: &Path) -> Vec<Sample> {
    let Ok(mut r) = csv::Reader::from_path(dir.join("stress_strain.csv")) else {
        return Vec::new();
    };
    let Ok(headers) = r.headers().cloned() else {
        return Vec::new();
    };
    let col = |names: &[&str]| {
        names
            .iter()
            .find_map(|n| headers.iter().position(|h| h == *n))
    };
    let (Some(t), Some(e), Some(s), Some(d)) = (
        col(&["time_s"]),
        col(&["strain"]),
        col(&["stress_gross_pa", "stress_pa"]),
        col(&["damage_all", "damage"]),
    ) else {
        return Vec::new();
    };
    r.records()
        .flatten()
        .filter_map(|rec| {
            let f = |i: usize| rec.get(i).and_then(|x| x.parse::<f64>().ok());
            Some(Sample {
                time_s: f(t)?,
                strain: f(e)?,
                stress_pa: f(s)?,
                damage: f(d)?,
            })
        })
        .collect()
}

/// The summary keys `collect` reports after the swept parameters
/// (`damaged_over_075` and `broken` from Table 10's whole-specimen row).
const METRICS: [&str; 12] = [
    "scene",
    "backend",
    "peak_stress_pa",
    "peak_stress_net_pa",
    "strain_at_peak",
    "final_strain",
    "final_damage",
    "damaged_over_075",
    "broken",
    "steps",
    "wall_s",
    "end_reason",
];

/// One row of `results.csv`: index, label, the swept values, the metrics
/// of the variant's `summary.json` (`j`).
fn result_row(
    v: &SweepVariant,
    with_panel: bool,
    keys: &[String],
    metrics: &[&str],
    j: &serde_json::Value,
) -> Vec<String> {
    let field = |k: &str| -> String {
        match k {
            "damaged_over_075" | "broken" => match &j["table10_whole"]["all"][k] {
                serde_json::Value::Null => String::new(),
                other => other.to_string(),
            },
            _ => match &j[k] {
                serde_json::Value::String(s) => s.clone(),
                serde_json::Value::Null => String::new(),
                other => other.to_string(),
            },
        }
    };
    let mut row = vec![v.index.to_string(), v.label.clone()];
    if with_panel {
        row.push(v.panel.clone());
    }
    row.extend(
        keys.iter()
            .map(|k| v.params.get(k).cloned().unwrap_or_default()),
    );
    row.extend(metrics.iter().map(|k| field(k)));
    row
}

/// `collect` of a lab scene's sweep (`super::sweep_lab`).
fn collect_lab(dir: &Path, m: &Manifest) -> Result<usize> {
    let lab = super::sweep_lab::Collect {
        name: &m.name,
        title: &m.title,
        keys: &m.keys,
        variants: m
            .variants
            .iter()
            .map(|v| super::sweep_lab::LabVariant {
                index: v.index,
                name: &v.name,
                label: &v.label,
                params: &v.params,
            })
            .collect(),
    };
    super::sweep_lab::collect(dir, &lab)
}

/// Gather every finished variant of the sweep in `dir` into `results.csv`,
/// `results.md` and `overlay.png`.
pub fn collect(dir: &Path) -> Result<usize> {
    let path = dir.join("sweep.json");
    let text = crate::io::read_text_bounded(&path)
        .map_err(|e| Error::Usage(format!("{e}; `gkdem collect` takes a sweep's folder")))?;
    let m: Manifest = serde_json::from_str(&text)
        .map_err(|e| Error::Usage(format!("{}: {e}", path.display())))?;
    if m.lab {
        return collect_lab(dir, &m);
    }
    let mut w = csv::Writer::from_writer(Vec::new());
    let with_panel = m.variants.iter().any(|v| !v.panel.is_empty());
    let header: Vec<String> = ["index", "label"]
        .iter()
        .map(|s| s.to_string())
        .chain(with_panel.then(|| "panel".to_string()))
        .chain(m.keys.iter().cloned())
        .chain(METRICS.iter().map(|s| s.to_string()))
        .chain(std::iter::once("softening_strain".to_string()))
        .collect();
    let csv_err = |e: csv::Error| Error::Output {
        path: dir.join("results.csv"),
        message: e.to_string(),
    };
    w.write_record(&header).map_err(csv_err)?;
    let mut md = format!(
        "# {}\n\n| {} |\n|{}|\n",
        md_escape(if m.title.is_empty() {
            &m.name
        } else {
            &m.title
        }),
        header
            .iter()
            .map(|h| md_escape(h))
            .collect::<Vec<_>>()
            .join(" | "),
        header.iter().map(|_| "---").collect::<Vec<_>>().join("|")
    );
    let mut panels: Vec<plot::Panel> = Vec::new();
    let mut collected = 0;
    for v in &m.variants {
        let vdir = dir.join(&v.name);
        let Some(j) = finished_summary(&vdir) else {
            continue;
        };
        let samples = read_curve(&vdir);
        let mut row = result_row(v, with_panel, &m.keys, &METRICS, &j);
        row.push(format!("{}", softening_strain(&samples)));
        w.write_record(&row).map_err(csv_err)?;
        let _ = writeln!(md, "{}", md_row(&row));
        let curve = plot::Curve {
            label: v.label.clone(),
            samples,
        };
        // One sub-plot per panel, in the order they first appear.
        match panels.iter_mut().find(|p| p.title == v.panel) {
            Some(p) => p.curves.push(curve),
            None => panels.push(plot::Panel {
                title: v.panel.clone(),
                curves: vec![curve],
            }),
        }
        collected += 1;
    }
    let bytes = w.into_inner().map_err(|e| Error::Output {
        path: dir.join("results.csv"),
        message: e.to_string(),
    })?;
    output::write_atomic(&dir.join("results.csv"), &bytes)?;
    output::write_atomic(&dir.join("results.md"), md.as_bytes())?;
    if !panels.is_empty() {
        let size = if panels.len() > 1 {
            (800, 560)
        } else {
            (900, 600)
        };
        plot::panels(&dir.join("overlay.png"), &m.title, &panels, size)?;
    }
    Ok(collected)
}
