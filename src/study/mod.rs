//! Parameter studies: one file per paper figure, listing variants of base
//! scenes (`--set`-style overrides). Variants run in parallel over the cores;
//! the study writes an overlay plot like the paper's figure, a CSV and a
//! markdown table of peak stress, strain at peak and final strain.

pub mod error_vs_time;
pub mod slurm;
pub mod sweep;

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::output::{self, plot};
use crate::run::{self, Backend, RunOptions, Sample};
use crate::scene;

/// A study file as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStudy {
    study: RawStudyMeta,
    #[serde(rename = "variant")]
    variants: Vec<RawVariant>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStudyMeta {
    name: String,
    #[serde(default)]
    title: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawVariant {
    label: String,
    scene: String,
    #[serde(default)]
    panel: String,
    #[serde(default)]
    set: BTreeMap<String, toml::Value>,
}

/// A validated study.
#[derive(Debug, Clone)]
pub struct Study {
    /// Output folder name.
    pub name: String,
    /// Plot title.
    pub title: String,
    /// The variants, in file order.
    pub variants: Vec<Variant>,
}

/// One variant of a study: a base scene with overrides.
#[derive(Debug, Clone)]
pub struct Variant {
    /// Legend label.
    pub label: String,
    /// Sub-plot it belongs to.
    pub panel: String,
    /// The validated scene, overrides applied, named `<study>_<index>`.
    pub scene: scene::Scene,
}

/// The result of one variant.
#[derive(Debug, Clone, Serialize)]
pub struct VariantResult {
    /// Legend label.
    pub label: String,
    /// Sub-plot.
    pub panel: String,
    /// Peak stress over every step, Pa.
    pub peak_stress_pa: f64,
    /// Strain at the peak.
    pub strain_at_peak: f64,
    /// Final strain.
    pub final_strain: f64,
    /// Final damage.
    pub final_damage: f64,
    /// Run time, s.
    pub wall_s: f64,
    /// The variant's output folder.
    pub out_dir: String,
    #[serde(skip)]
    samples: Vec<Sample>,
}

/// Read and validate a study file (every variant's scene is validated too).
pub fn load(path: &Path) -> Result<Study> {
    load_with(path, &[])
}

/// [`load`] with `--set` overrides applied to every variant after its own.
pub fn load_with(path: &Path, overrides: &[String]) -> Result<Study> {
    let file = path.display().to_string();
    let raw: RawStudy = scene::deserialize(&file, scene::read_toml(path)?)?;
    scene::check_folder_name(&file, "study.name", raw.study.name.trim())?;
    if raw.variants.is_empty() {
        return Err(Error::scene(
            &file,
            "variant",
            "a study needs at least one [[variant]]",
        ));
    }
    let mut variants = Vec::new();
    for (i, v) in raw.variants.into_iter().enumerate() {
        let scene_path = scene::relative_to(path, &v.scene);
        let mut value = scene::read_toml(&scene_path).map_err(|e| match e {
            Error::Io { path: p, cause } => Error::scene(
                &file,
                format!("variant[{i}].scene"),
                format!("cannot read {}: {cause}", p.display()),
            ),
            other => other,
        })?;
        let scene_file = scene_path.display().to_string();
        for (k, val) in v.set {
            scene::set_value(&scene_file, &mut value, &k, val)?;
        }
        for o in overrides {
            scene::apply_override(&scene_file, &mut value, o)?;
        }
        scene::set_value(
            &scene_file,
            &mut value,
            "scene.name",
            toml::Value::String(format!("{:02}_{}", i, slug(&v.label, &[], 40))),
        )?;
        let sc = scene::from_value(&scene_path, value).map_err(|e| {
            e.in_context(|f| format!("{file} (variant[{i}] `{}`, scene {f})", v.label))
        })?;
        variants.push(Variant {
            label: v.label,
            panel: v.panel,
            scene: sc,
        });
    }
    Ok(Study {
        name: raw.study.name.trim().to_string(),
        title: raw.study.title,
        variants,
    })
}

/// A folder-name fragment of `text`: lowercase ASCII letters and digits
/// (and the characters in `keep`), every other run of characters one `_`,
/// at most `max` characters.
pub(crate) fn slug(text: &str, keep: &[char], max: usize) -> String {
    let mut s: String = text
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || keep.contains(&c) {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect();
    while s.contains("__") {
        s = s.replace("__", "_");
    }
    s.trim_matches('_').chars().take(max).collect()
}

/// Run every variant (in parallel) and write the study outputs into `out_dir`
/// (default `out/<study name>/`).
pub fn run(
    study: &Study,
    out_dir: Option<&Path>,
    backend: Backend,
    precision: crate::gpu::Precision,
    quiet: bool,
) -> Result<(PathBuf, Vec<VariantResult>)> {
    let dir = out_dir
        .map(Path::to_path_buf)
        .unwrap_or_else(|| Path::new("out").join(&study.name));
    output::create_dir(&dir)?;
    let results: Vec<Result<VariantResult>> = study
        .variants
        .par_iter()
        .map(|v| {
            let opts = RunOptions {
                backend,
                precision,
                out_dir: Some(dir.join(&v.scene.name)),
                quiet: true,
                ..Default::default()
            };
            let report = run::run_scene(&v.scene, &opts)?;
            if !quiet {
                eprintln!(
                    "  {:<32} peak {:.4} MPa at strain {:.5}, final strain {:.5}  ({:.2} s)",
                    v.label,
                    report.summary.peak_stress_pa / 1e6,
                    report.summary.strain_at_peak,
                    report.summary.final_strain,
                    report.summary.wall_s
                );
            }
            Ok(VariantResult {
                label: v.label.clone(),
                panel: v.panel.clone(),
                peak_stress_pa: report.summary.peak_stress_pa,
                strain_at_peak: report.summary.strain_at_peak,
                final_strain: report.summary.final_strain,
                final_damage: report.summary.final_damage,
                wall_s: report.summary.wall_s,
                out_dir: report.out_dir.display().to_string(),
                samples: report.samples,
            })
        })
        .collect();
    let results = results.into_iter().collect::<Result<Vec<_>>>()?;
    write_outputs(study, &dir, &results)?;
    Ok((dir, results))
}

fn write_outputs(study: &Study, dir: &Path, results: &[VariantResult]) -> Result<()> {
    let mut csv = String::from(
        "panel,label,peak_stress_pa,strain_at_peak,final_strain,final_damage,wall_s\n",
    );
    let mut md = format!(
        "# {}\n\n| panel | variant | peak stress (MPa) | strain at peak | final strain | final damage |\n|---|---|---:|---:|---:|---:|\n",
        if study.title.is_empty() { &study.name } else { &study.title }
    );
    for r in results {
        let _ = writeln!(
            csv,
            "\"{}\",\"{}\",{:.9e},{:.9e},{:.9e},{:.6},{:.4}",
            r.panel,
            r.label,
            r.peak_stress_pa,
            r.strain_at_peak,
            r.final_strain,
            r.final_damage,
            r.wall_s
        );
        let _ = writeln!(
            md,
            "| {} | {} | {:.4} | {:.5} | {:.5} | {:.3} |",
            r.panel,
            r.label,
            r.peak_stress_pa / 1e6,
            r.strain_at_peak,
            r.final_strain,
            r.final_damage
        );
    }
    output::write_atomic(&dir.join("results.csv"), csv.as_bytes())?;
    output::write_atomic(&dir.join("results.md"), md.as_bytes())?;
    output::write_json(&dir.join("results.json"), &results)?;
    let mut panels: Vec<plot::Panel> = Vec::new();
    for r in results {
        let curve = plot::Curve {
            label: r.label.clone(),
            samples: r.samples.clone(),
        };
        match panels.iter_mut().find(|p| p.title == r.panel) {
            Some(p) => p.curves.push(curve),
            None => panels.push(plot::Panel {
                title: r.panel.clone(),
                curves: vec![curve],
            }),
        }
    }
    plot::panels(&dir.join("overlay.png"), &study.title, &panels, (800, 560))
}
