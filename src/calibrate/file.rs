//! The calibration file (`gkdem calibrate FILE`): a base scene, the scene
//! keys to fit with their bounds, the measured targets, the optimiser and
//! its budget — all checked before any run starts.
//!
//! ```toml
//! [calibration]
//! name = "mastic_strength"
//! scene = "../studies/small_notched_gk_bilinear.toml"   # relative to this file
//! seed = 1
//!
//! [[calibration.parameter]]
//! key = "contacts.mastic_mastic.tensile_strength"
//! bounds = ["3 MPa", "9 MPa"]
//! start = "4 MPa"            # optional: the middle of the bounds
//! log = false                # search in log(value) (for ranges over decades)
//!
//! [[calibration.target]]
//! curve = "measured.csv"     # header with units: strain,stress [MPa]
//! x = "strain"
//! y = "stress"
//! window = [0.0, 0.004]      # of x, in the CSV's units; optional
//! weights = { pre_peak = 1, peak = 1, post_peak = 1 }
//!
//! [[calibration.target]]
//! field = "peak_stress_pa"   # a summary.json field (dots go into objects)
//! value = "3.6 MPa"
//! weight = 0.5
//!
//! [calibration.optimiser]
//! method = "cmaes"
//! population = 8             # 0: 4 + ⌊3 ln n⌋
//! generations = 15
//! sigma0 = 0.3               # of the unit cube the bounds span
//! ```

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::objective::{Curve, Quantity, Target};
use crate::error::{Error, Result};
use crate::scene;
use crate::units::{parse_any_quantity, Dim, DIMENSIONLESS};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    calibration: RawCalibration,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCalibration {
    name: String,
    #[serde(default)]
    description: String,
    scene: String,
    #[serde(default = "one")]
    seed: u64,
    #[serde(default)]
    parameter: Vec<RawParameter>,
    #[serde(default)]
    target: Vec<RawTarget>,
    #[serde(default)]
    optimiser: RawOptimiser,
}

fn one() -> u64 {
    1
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawParameter {
    key: String,
    bounds: [toml::Value; 2],
    start: Option<toml::Value>,
    #[serde(default)]
    log: bool,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTarget {
    curve: Option<String>,
    x: Option<String>,
    y: Option<String>,
    window: Option<[f64; 2]>,
    #[serde(default)]
    weights: RawWeights,
    field: Option<String>,
    value: Option<toml::Value>,
    #[serde(default = "unit_weight")]
    weight: f64,
}

fn unit_weight() -> f64 {
    1.0
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWeights {
    #[serde(default = "unit_weight")]
    pre_peak: f64,
    #[serde(default = "unit_weight")]
    peak: f64,
    #[serde(default = "unit_weight")]
    post_peak: f64,
}

impl Default for RawWeights {
    fn default() -> Self {
        Self {
            pre_peak: 1.0,
            peak: 1.0,
            post_peak: 1.0,
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOptimiser {
    #[serde(default = "cmaes")]
    method: String,
    #[serde(default)]
    population: usize,
    #[serde(default = "default_generations")]
    generations: usize,
    #[serde(default = "default_sigma0")]
    sigma0: f64,
}

fn cmaes() -> String {
    "cmaes".into()
}

/// 15 generations of 6–8: ~100 runs for 2–4 parameters, the budget
/// GrainLearning and ACCES report for problems of this size.
fn default_generations() -> usize {
    15
}

/// 0.3 of the bounds' span: the start may be 30–50 % off and still be
/// reached within a few generations.
fn default_sigma0() -> f64 {
    0.3
}

impl Default for RawOptimiser {
    fn default() -> Self {
        Self {
            method: cmaes(),
            population: 0,
            generations: default_generations(),
            sigma0: default_sigma0(),
        }
    }
}

/// One parameter to fit: a scene key, its bounds (SI) and its scale.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Parameter {
    /// The scene key (`contacts.mastic_mastic.tensile_strength`).
    pub key: String,
    /// Lower and upper bound, SI.
    pub lower: f64,
    /// Upper bound, SI.
    pub upper: f64,
    /// The start, SI.
    pub start: f64,
    /// Searched in log(value).
    pub log: bool,
    /// The bounds' unit as written (for the report), e.g. `MPa`.
    pub unit: String,
    /// SI per unit of `unit`.
    pub unit_factor: f64,
}

impl Parameter {
    /// The unit cube's coordinate of SI value `v`.
    pub fn to_unit(&self, v: f64) -> f64 {
        if self.log {
            (v.ln() - self.lower.ln()) / (self.upper.ln() - self.lower.ln())
        } else {
            (v - self.lower) / (self.upper - self.lower)
        }
    }
    /// The SI value at unit-cube coordinate `u`.
    pub fn from_unit(&self, u: f64) -> f64 {
        let u = u.clamp(0.0, 1.0);
        if self.log {
            (self.lower.ln() + u * (self.upper.ln() - self.lower.ln())).exp()
        } else {
            self.lower + u * (self.upper - self.lower)
        }
    }
}

/// A checked calibration file.
#[derive(Debug, Clone)]
pub struct Calibration {
    /// Name (the output folder's).
    pub name: String,
    /// What it calibrates.
    pub description: String,
    /// The base scene (absolute where it resolves).
    pub scene: PathBuf,
    /// The optimiser's seed.
    pub seed: u64,
    /// The parameters, in the order of the search's coordinates.
    pub parameters: Vec<Parameter>,
    /// The targets.
    pub targets: Vec<Target>,
    /// Population size λ (0: default).
    pub population: usize,
    /// Generations at most.
    pub generations: usize,
    /// Initial step, of the unit cube.
    pub sigma0: f64,
    /// The file it was read from.
    pub file: PathBuf,
}

/// A value with a unit: SI, its dimension, and the unit as written.
fn value(file: &str, key: &str, v: &toml::Value) -> Result<(f64, Dim, String, f64)> {
    let text = match v {
        toml::Value::String(s) => s.clone(),
        toml::Value::Float(f) => f.to_string(),
        toml::Value::Integer(i) => i.to_string(),
        other => {
            return Err(Error::scene(
                file,
                key,
                format!("{other}: give a number or a string with a unit (\"3 MPa\")"),
            ))
        }
    };
    let (si, dim) = parse_any_quantity(&text, DIMENSIONLESS)
        .map_err(|e| Error::scene(file, key, e.to_string()))?;
    if !si.is_finite() {
        return Err(Error::scene(file, key, format!("`{text}` is not finite")));
    }
    let trimmed = text.trim();
    let number_len = (0..=trimmed.len())
        .rev()
        .find(|&i| trimmed.is_char_boundary(i) && trimmed[..i].trim().parse::<f64>().is_ok())
        .unwrap_or(0);
    let unit = trimmed[number_len..].trim().to_string();
    let number: f64 = trimmed[..number_len].trim().parse().unwrap_or(si);
    let factor = if number != 0.0 { si / number } else { 1.0 };
    Ok((si, dim, unit, factor))
}

fn parameter(file: &str, i: usize, p: &RawParameter) -> Result<Parameter> {
    let k = |f: &str| format!("calibration.parameter[{i}].{f}");
    if p.key.trim().is_empty() {
        return Err(Error::scene(file, k("key"), "empty: name a scene key"));
    }
    let (lower, d0, unit0, f0) = value(file, &k("bounds"), &p.bounds[0])?;
    let (upper, d1, unit1, f1) = value(file, &k("bounds"), &p.bounds[1])?;
    // A bare number beside a bound with a unit is SI of that unit's
    // dimension (`[0, "4 MPa"]`).
    let (d0, d1) = match (unit0.is_empty(), unit1.is_empty()) {
        (true, false) => (d1, d1),
        (false, true) => (d0, d0),
        _ => (d0, d1),
    };
    let (unit, factor) = if unit0.is_empty() {
        (unit1, f1)
    } else {
        (unit0, f0)
    };
    if d0 != d1 {
        return Err(Error::scene(
            file,
            k("bounds"),
            "the two bounds have different dimensions",
        ));
    }
    if lower >= upper {
        return Err(Error::scene(
            file,
            k("bounds"),
            format!("reversed or empty: the lower bound ({lower:e}) must be below the upper ({upper:e}) in SI"),
        ));
    }
    if p.log && lower <= 0.0 {
        return Err(Error::scene(
            file,
            k("log"),
            "a log scale needs bounds above zero",
        ));
    }
    let start = match &p.start {
        Some(s) => {
            let (v, d, u, _) = value(file, &k("start"), s)?;
            if d != d0 && !u.is_empty() {
                return Err(Error::scene(
                    file,
                    k("start"),
                    "not of the bounds' dimension",
                ));
            }
            if !(lower..=upper).contains(&v) {
                return Err(Error::scene(
                    file,
                    k("start"),
                    format!("{v:e} is outside the bounds"),
                ));
            }
            v
        }
        None if p.log => (lower * upper).sqrt(),
        None => 0.5 * (lower + upper),
    };
    Ok(Parameter {
        key: p.key.trim().to_string(),
        lower,
        upper,
        start,
        log: p.log,
        unit,
        unit_factor: factor,
    })
}

fn target(file: &str, path: &Path, i: usize, t: RawTarget) -> Result<Target> {
    let k = |f: &str| format!("calibration.target[{i}].{f}");
    if !(t.weight > 0.0 && t.weight.is_finite()) {
        return Err(Error::scene(
            file,
            k("weight"),
            format!("must be positive, got {}", t.weight),
        ));
    }
    match (&t.curve, &t.field) {
        (Some(csv), None) => {
            let x = t.x.clone().unwrap_or_else(|| "strain".into());
            let y = t.y.clone().unwrap_or_else(|| "stress".into());
            let (qx, qy) = (
                Quantity::named(file, &k("x"), &x)?,
                Quantity::named(file, &k("y"), &y)?,
            );
            let w = &t.weights;
            for (f, v) in [
                ("pre_peak", w.pre_peak),
                ("peak", w.peak),
                ("post_peak", w.post_peak),
            ] {
                if !(v >= 0.0 && v.is_finite()) {
                    return Err(Error::scene(
                        file,
                        k(&format!("weights.{f}")),
                        format!("must be ≥ 0, got {v}"),
                    ));
                }
            }
            let csv_path = scene::relative_to(path, csv);
            let curve = Curve::read(file, &k("curve"), &csv_path, qx, qy, t.window)?;
            Ok(Target::Curve {
                curve,
                parts: [w.pre_peak, w.peak, w.post_peak],
                weight: t.weight,
            })
        }
        (None, Some(field)) => {
            let v = t.value.as_ref().ok_or_else(|| {
                Error::scene(
                    file,
                    k("value"),
                    "missing: a scalar target needs the measured value",
                )
            })?;
            let (si, _, _, _) = value(file, &k("value"), v)?;
            if si == 0.0 {
                return Err(Error::scene(
                    file,
                    k("value"),
                    "0: the misfit is relative to the target",
                ));
            }
            Ok(Target::Scalar {
                field: field.clone(),
                value: si,
                weight: t.weight,
            })
        }
        (Some(_), Some(_)) => Err(Error::scene(
            file,
            k("field"),
            "give `curve` or `field`, not both",
        )),
        (None, None) => Err(Error::scene(
            file,
            format!("calibration.target[{i}]"),
            "give `curve` (a measured CSV) or `field` (a summary.json value) with `value`",
        )),
    }
}

/// The optimiser's settings in their ranges.
fn check_optimiser(file: &str, o: &RawOptimiser) -> Result<()> {
    if o.method != "cmaes" {
        return Err(Error::scene(
            file,
            "calibration.optimiser.method",
            format!("`{}`: the optimiser is `cmaes`", o.method),
        ));
    }
    if o.generations == 0 || o.generations > 1000 {
        return Err(Error::scene(
            file,
            "calibration.optimiser.generations",
            format!("{}: give 1 to 1000", o.generations),
        ));
    }
    if o.population == 1 || o.population > 1000 {
        return Err(Error::scene(
            file,
            "calibration.optimiser.population",
            format!("{}: give 2 to 1000 (0: the default)", o.population),
        ));
    }
    if !(o.sigma0 > 0.0 && o.sigma0 <= 1.0) {
        return Err(Error::scene(
            file,
            "calibration.optimiser.sigma0",
            format!("{}: give a step in (0, 1] of the bounds' span", o.sigma0),
        ));
    }
    Ok(())
}

/// Read and check a calibration file: the parameters' bounds, the targets'
/// files, and the base scene with every parameter at its start and at
/// both bounds (so an unknown key or an impossible value is refused now,
/// not after a generation).
pub fn load(path: &Path) -> Result<Calibration> {
    let file = path.display().to_string();
    let raw: RawFile = scene::deserialize(&file, scene::read_toml(path)?)?;
    let c = raw.calibration;
    scene::check_folder_name(&file, "calibration.name", c.name.trim())?;
    if c.parameter.is_empty() {
        return Err(Error::scene(
            &file,
            "calibration.parameter",
            "nothing to fit: give at least one [[calibration.parameter]]",
        ));
    }
    if c.target.is_empty() {
        return Err(Error::scene(
            &file,
            "calibration.target",
            "nothing to fit to: give at least one [[calibration.target]]",
        ));
    }
    check_optimiser(&file, &c.optimiser)?;
    let o = &c.optimiser;
    let mut parameters: Vec<Parameter> = Vec::new();
    for (i, p) in c.parameter.iter().enumerate() {
        let p = parameter(&file, i, p)?;
        if parameters.iter().any(|q| q.key == p.key) {
            return Err(Error::scene(
                &file,
                format!("calibration.parameter[{i}].key"),
                format!("`{}` is fitted twice", p.key),
            ));
        }
        parameters.push(p);
    }
    let targets = c
        .target
        .into_iter()
        .enumerate()
        .map(|(i, t)| target(&file, path, i, t))
        .collect::<Result<Vec<_>>>()?;
    let scene_path = scene::relative_to(path, &c.scene);
    let scene_path = std::path::absolute(&scene_path).unwrap_or(scene_path);
    for at in ["start", "lower", "upper"] {
        let sets: Vec<String> = parameters
            .iter()
            .map(|p| {
                let v = match at {
                    "start" => p.start,
                    "lower" => p.lower,
                    _ => p.upper,
                };
                format!("{}={}", p.key, toml_number(v))
            })
            .collect();
        scene::load(&scene_path, &sets).map_err(|e| {
            Error::scene(
                &file,
                "calibration.parameter",
                format!(
                    "the base scene {} with the parameters at their {at}: {e}",
                    scene_path.display()
                ),
            )
        })?;
    }
    Ok(Calibration {
        name: c.name.trim().to_string(),
        description: c.description,
        scene: scene_path,
        seed: c.seed,
        parameters,
        targets,
        population: o.population,
        generations: o.generations,
        sigma0: o.sigma0,
        file: path.to_path_buf(),
    })
}

/// An SI value as TOML text that reads back to the same f64.
pub fn toml_number(v: f64) -> String {
    let s = format!("{v:?}");
    if s.contains(['.', 'e', 'E']) || s.contains("inf") || s.contains("NaN") {
        s
    } else {
        format!("{s}.0")
    }
}
