//! From the file as written to a [`Scene`] of checked SI values.

use std::cell::RefCell;
use std::path::PathBuf;

use super::model::{
    ContactModel, ContactTypes, Dynamics, Scene, SceneKind, TwoParticle, DEFAULT_AGGREGATE_DENSITY,
    DEFAULT_AGGREGATE_OVERLAP, DEFAULT_FRICTION, DEFAULT_MASTIC_DENSITY, DEFAULT_MAX_STEPS,
    DEFAULT_MIN_STEPS, DEFAULT_SHEAR_RATIO, DEFAULT_SPECIMEN_DAMPING, DEFAULT_STOP_BELOW_PEAK,
    DEFAULT_WATCHDOG_EVERY,
};
use super::ranges::{self, AllowList, PlausibleRange};
use super::raw::{RawContactModel, RawLaw, RawScene, RawSpecimen, RawSpringDashpot, SpecimenKind};
use super::SpecimenSpec;
use crate::error::{Error, Result};
use crate::law::{FractureEnergy, GkParameters, KelvinUnit, LawKind, Strength, MAX_KELVIN};
use crate::units::{Dimension, Quantity};

struct Ctx<'a> {
    file: &'a str,
    /// Values outside their plausible range so far: (key, why), judged
    /// once every other check has passed ([`Ctx::out_of_range`]).
    implausible: RefCell<Vec<(String, String)>>,
}

impl Ctx<'_> {
    fn err(&self, key: impl Into<String>, msg: impl Into<String>) -> Error {
        Error::scene(self.file, key, msg)
    }
    /// Note `v` at `key` if it lies outside `range` (`crate::scene::ranges`).
    fn plausible(&self, key: &str, range: &PlausibleRange, v: f64) {
        if !range.contains(v) {
            self.implausible
                .borrow_mut()
                .push((key.to_string(), range.complaint(v)));
        }
    }
    /// [`Ctx::plausible`], where 0 means "none" (no notch, at rest).
    fn plausible_or_zero(&self, key: &str, range: &PlausibleRange, v: f64) {
        if v != 0.0 {
            self.plausible(key, range, v);
        }
    }
    /// The noted out-of-range values: the first one `allow` does not list
    /// is refused; the listed ones come back as warnings.
    fn out_of_range(&self, allow: &AllowList) -> Result<Vec<String>> {
        let mut warnings = Vec::new();
        for (key, why) in self.implausible.take() {
            if allow.allows(&key) {
                warnings.push(format!("{key}: {why}; allowed by scene.allow_out_of_range"));
            } else {
                return Err(self.err(
                    &key,
                    format!(
                        "{why}; if you mean it, allow it: scene.allow_out_of_range = [\"{key}\"] \
                         (or --set 'scene.allow_out_of_range=[\"{key}\"]')"
                    ),
                ));
            }
        }
        Ok(warnings)
    }
    fn positive(&self, key: &str, v: f64) -> Result<f64> {
        if v > 0.0 && v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(key, format!("must be positive, got {v}")))
        }
    }
    /// A positive optional quantity, or its documented default (SI).
    fn positive_or<D: Dimension>(
        &self,
        key: &str,
        q: Option<Quantity<D>>,
        default: f64,
    ) -> Result<f64> {
        self.positive(key, q.map_or(default, |q| q.si))
    }
    /// A non-negative optional quantity, or its documented default (SI).
    fn non_negative_or<D: Dimension>(
        &self,
        key: &str,
        q: Option<Quantity<D>>,
        default: f64,
    ) -> Result<f64> {
        self.non_negative(key, q.map_or(default, |q| q.si))
    }
    fn non_negative(&self, key: &str, v: f64) -> Result<f64> {
        if v >= 0.0 && v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(key, format!("must be zero or positive, got {v}")))
        }
    }
}

/// Names that become output folders: non-empty, at most 100 characters of
/// letters, digits, `_`, `-`, `.`, not starting with `.` (so never `..`, an
/// absolute path or a hidden folder): a name cannot escape `out/`.
pub fn check_folder_name(file: &str, key: &str, name: &str) -> Result<()> {
    let ok = !name.is_empty()
        && name.len() <= 100
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.')
        && !name.starts_with('.');
    if ok {
        Ok(())
    } else {
        Err(Error::scene(
            file,
            key,
            format!("`{name}` must be a folder name of 1 to 100 letters, digits, `_`, `-`, `.`, not starting with `.`"),
        ))
    }
}

pub(super) fn validate(file: &str, source: PathBuf, raw: RawScene) -> Result<Scene> {
    let cx = Ctx {
        file,
        implausible: RefCell::new(Vec::new()),
    };
    let dynamics_given = raw.dynamics_given();
    let name = raw.scene.name.trim().to_string();
    check_folder_name(file, "scene.name", &name)?;
    if let Some(i) = raw
        .scene
        .allow_out_of_range
        .iter()
        .position(|k| k.trim().is_empty())
    {
        return Err(cx.err(
            format!("scene.allow_out_of_range[{i}]"),
            "an empty key would allow every value: name the keys (or a section, e.g. \"contacts.mastic_mastic\")",
        ));
    }
    let allow = AllowList::new(&raw.scene.allow_out_of_range);
    let contact_area = raw
        .specimen
        .as_ref()
        .and_then(|s| s.contact_area)
        .unwrap_or_default();
    let contact_length = raw
        .specimen
        .as_ref()
        .and_then(|s| s.contact_length)
        .unwrap_or_default();
    let kind = test_setup(&cx, raw.two_particle, raw.specimen)?;
    let RunLength {
        dt,
        steps,
        end_strain,
        velocity,
    } = run_length(&cx, &raw.time, &raw.loading, &kind)?;
    let sample_every = step_count(&cx, "output.sample_every", raw.output.sample_every)?;
    let snapshot_every = step_count(&cx, "output.snapshot_every", raw.output.snapshot_every)?;
    let stop_below_peak_fraction = match raw.time.stop_below_peak_fraction {
        None => DEFAULT_STOP_BELOW_PEAK,
        Some(f) if (0.0..1.0).contains(&f.0) => f.0,
        Some(f) => {
            return Err(cx.err(
                "time.stop_below_peak_fraction",
                format!("must be in [0, 1) (0 = never stop early), got {}", f.0),
            ))
        }
    };
    let dynamics = dynamics(&cx, &raw.time, &raw.dynamics, &kind, dt)?;
    if !matches!(kind, SceneKind::Specimen(_)) && dynamics_given {
        return Err(cx.err(
            "dynamics",
            "the two-particle test is kinematic: [dynamics] applies to specimen scenes only",
        ));
    }
    let contacts = contact_types(&cx, raw.contacts, &kind)?;
    // Last: a more specific refusal above (a run of too many steps, say)
    // says more than the range.
    let out_of_range = cx.out_of_range(&allow)?;
    Ok(Scene {
        name,
        description: raw.scene.description,
        document: toml::Value::Table(toml::Table::new()),
        source,
        kind,
        dt,
        end_strain,
        steps,
        stop_below_peak_fraction,
        dynamics,
        snapshot_every,
        allow_unstable_dt: raw.time.allow_unstable_dt,
        velocity,
        sample_every,
        contacts,
        contact_area,
        contact_length,
        out_of_range,
    })
}

/// The test set-up: two particles or a specimen, never both.
fn test_setup(
    cx: &Ctx,
    two_particle: Option<super::raw::RawTwoParticle>,
    specimen: Option<RawSpecimen>,
) -> Result<SceneKind> {
    Ok(match (two_particle, specimen) {
        (Some(tp), None) => {
            let d = cx.positive("two_particle.diameter", tp.diameter.si)?;
            cx.plausible("two_particle.diameter", &ranges::PARTICLE_SIZE, d);
            SceneKind::TwoParticle(TwoParticle {
                radius: 0.5 * d,
                area_model: tp.contact_area,
            })
        }
        (None, Some(sp)) => SceneKind::Specimen(specimen_spec(cx, sp)?),
        (Some(_), Some(_)) => {
            return Err(cx.err(
                "specimen",
                "a scene has one test set-up: [two_particle] or [specimen], not both",
            ))
        }
        (None, None) => {
            return Err(cx.err(
                "two_particle",
                "missing section: a scene needs a test set-up ([two_particle] or [specimen])",
            ))
        }
    })
}

/// How long a run is: Δt, the end (strain or steps), the velocity, and the
/// step count within `time.min_steps`..`time.max_steps`.
struct RunLength {
    dt: f64,
    steps: Option<u64>,
    end_strain: f64,
    velocity: f64,
}

fn run_length(
    cx: &Ctx,
    time: &super::raw::RawTime,
    loading: &super::raw::RawLoading,
    kind: &SceneKind,
) -> Result<RunLength> {
    let dt = cx.positive("time.dt", time.dt.si)?;
    cx.plausible("time.dt", &ranges::TIME_STEP, dt);
    let steps = match time.steps {
        None => None,
        Some(n) if n >= 1 => Some(n as u64),
        Some(n) => return Err(cx.err("time.steps", format!("must be at least 1, got {n}"))),
    };
    let is_specimen = matches!(kind, SceneKind::Specimen(_));
    if steps.is_some() && !is_specimen {
        return Err(cx.err(
            "time.steps",
            "only specimen scenes run for a fixed number of steps; the two-particle test ends at time.end_strain",
        ));
    }
    let end_strain = match (time.end_strain, steps) {
        (Some(e), _) if e.0 <= 0.0 => {
            return Err(cx.err(
                "time.end_strain",
                format!("must be positive (the run starts at strain 0), got {}", e.0),
            ))
        }
        (Some(e), _) => e.0,
        (None, Some(_)) => f64::INFINITY,
        (None, None) => {
            return Err(cx.err(
                "time.end_strain",
                "missing: the run needs an end (time.end_strain, or time.steps for a specimen)",
            ))
        }
    };
    // A fixed-length run may hold the walls still (free vibration tests).
    let velocity = if steps.is_some() {
        cx.non_negative("loading.velocity", loading.velocity.si)?
    } else {
        cx.positive("loading.velocity", loading.velocity.si)?
    };
    cx.plausible_or_zero("loading.velocity", &ranges::VELOCITY, velocity);
    let length = match kind {
        SceneKind::TwoParticle(tp) => tp.contact_length(),
        SceneKind::Specimen(s) => s.size[2],
    };
    let bound = |key: &str, v: Option<crate::units::Finite>, default: f64| -> Result<f64> {
        match v {
            None => Ok(default),
            Some(f) if f.0 >= 1.0 => Ok(f.0),
            Some(f) => Err(cx.err(key, format!("must be at least 1 step, got {}", f.0))),
        }
    };
    let max_steps = bound("time.max_steps", time.max_steps, DEFAULT_MAX_STEPS)?;
    let min_steps = bound("time.min_steps", time.min_steps, DEFAULT_MIN_STEPS)?;
    let planned = match steps {
        Some(n) => n as f64,
        None => end_strain * length / (velocity * dt),
    };
    if planned.is_nan() || planned > max_steps {
        return Err(cx.err(
            if steps.is_some() { "time.steps" } else { "time.dt" },
            format!(
                "the run would take {planned:.3e} steps (end strain {end_strain} × {length:.4e} m / ({velocity:.4e} m/s × Δt = {dt:.4e} s)), \
                 more than time.max_steps = {max_steps:.3e}: check time.dt and loading.velocity, or raise time.max_steps"
            ),
        ));
    }
    if steps.is_none() && planned < min_steps {
        return Err(cx.err(
            "time.dt",
            format!(
                "the run would take only {planned:.3e} steps to the end strain {end_strain} (velocity {velocity:.4e} m/s × Δt = {dt:.4e} s \
                 over {length:.4e} m), so one step covers too much of the curve: at least time.min_steps = {min_steps} are needed; \
                 lower time.dt or loading.velocity, or lower time.min_steps"
            ),
        ));
    }
    Ok(RunLength {
        dt,
        steps,
        end_strain,
        velocity,
    })
}

/// A step count ≥ 1, if given.
fn step_count(cx: &Ctx, key: &str, v: Option<i64>) -> Result<Option<u64>> {
    match v {
        None => Ok(None),
        Some(n) if n >= 1 => Ok(Some(n as u64)),
        Some(n) => Err(cx.err(key, format!("must be at least 1 step, got {n}"))),
    }
}

/// `[dynamics]` with its defaults (specimen scenes only) and the mass scaling.
fn dynamics(
    cx: &Ctx,
    time: &super::raw::RawTime,
    d: &super::raw::RawDynamics,
    kind: &SceneKind,
    dt: f64,
) -> Result<Dynamics> {
    let is_specimen = matches!(kind, SceneKind::Specimen(_));
    let mass_scaling = match time.mass_scaling {
        None => 1.0,
        Some(f) if f.0 >= 1.0 => f.0,
        Some(f) => {
            return Err(cx.err(
                "time.mass_scaling",
                format!(
                    "must be at least 1 (it scales masses up to allow a larger Δt), got {}",
                    f.0
                ),
            ))
        }
    };
    let damping = match d.damping {
        None if is_specimen => DEFAULT_SPECIMEN_DAMPING,
        None => 0.0,
        Some(a) if (0.0..1.0).contains(&a.0) => a.0,
        Some(a) => {
            return Err(cx.err(
                "dynamics.damping",
                format!("must be in [0, 1), got {}", a.0),
            ))
        }
    };
    let dynamics = Dynamics {
        damping,
        rotation: d.rotation.unwrap_or(true),
        mastic_density: cx.positive_or(
            "dynamics.mastic_density",
            d.mastic_density,
            DEFAULT_MASTIC_DENSITY,
        )?,
        aggregate_density: cx.positive_or(
            "dynamics.aggregate_density",
            d.aggregate_density,
            DEFAULT_AGGREGATE_DENSITY,
        )?,
        mass_scaling,
        initial_speed: cx.non_negative_or("dynamics.initial_speed", d.initial_speed, 0.0)?,
        initial_velocity_seed: match d.initial_velocity_seed {
            None => 1,
            Some(s) if s >= 0 => s as u64,
            Some(s) => {
                return Err(cx.err(
                    "dynamics.initial_velocity_seed",
                    format!("must be zero or positive, got {s}"),
                ))
            }
        },
        watchdog_every: step_count(cx, "dynamics.watchdog_every", d.watchdog_every)?
            .unwrap_or(DEFAULT_WATCHDOG_EVERY),
    };
    cx.plausible("time.mass_scaling", &ranges::MASS_SCALING, mass_scaling);
    cx.plausible(
        "dynamics.mastic_density",
        &ranges::DENSITY,
        dynamics.mastic_density,
    );
    cx.plausible(
        "dynamics.aggregate_density",
        &ranges::DENSITY,
        dynamics.aggregate_density,
    );
    cx.plausible_or_zero(
        "dynamics.initial_speed",
        &ranges::VELOCITY,
        dynamics.initial_speed,
    );
    if let SceneKind::Specimen(sp) = kind {
        // A random start faster than 1 % of the smallest radius per step is
        // a typo, and would blow the packing apart in the first steps.
        let r_min = 0.5 * sp.lattice_spacing.unwrap_or(sp.mastic_diameter[0]);
        if dynamics.initial_speed * dt > 0.01 * r_min {
            return Err(cx.err(
                "dynamics.initial_speed",
                format!(
                    "{:.4e} m/s moves a particle {:.3e} m per step, more than 1 % of the smallest radius ({:.3e} m)",
                    dynamics.initial_speed,
                    dynamics.initial_speed * dt,
                    r_min
                ),
            ));
        }
    }
    Ok(dynamics)
}

/// `[contacts.*]`: every law validated, and every type the set-up has present.
fn contact_types(cx: &Ctx, raw: super::raw::RawContacts, kind: &SceneKind) -> Result<ContactTypes> {
    let model = |key: &str, m: Option<RawContactModel>| -> Result<Option<ContactModel>> {
        m.map(|m| contact_model(cx, key, m)).transpose()
    };
    let contacts = ContactTypes {
        mastic_mastic: model("contacts.mastic_mastic", raw.mastic_mastic)?,
        aggregate_mastic: model("contacts.aggregate_mastic", raw.aggregate_mastic)?,
        aggregate_aggregate: model("contacts.aggregate_aggregate", raw.aggregate_aggregate)?,
        wall: model("contacts.wall", raw.wall)?,
    };
    let required: &[(&str, bool)] = match kind {
        SceneKind::TwoParticle(_) => {
            &[("contacts.mastic_mastic", contacts.mastic_mastic.is_some())]
        }
        SceneKind::Specimen(s) if s.aggregates.is_empty() => &[
            ("contacts.mastic_mastic", contacts.mastic_mastic.is_some()),
            ("contacts.wall", contacts.wall.is_some()),
        ],
        SceneKind::Specimen(_) => &[
            ("contacts.mastic_mastic", contacts.mastic_mastic.is_some()),
            (
                "contacts.aggregate_mastic",
                contacts.aggregate_mastic.is_some(),
            ),
            (
                "contacts.aggregate_aggregate",
                contacts.aggregate_aggregate.is_some(),
            ),
            ("contacts.wall", contacts.wall.is_some()),
        ],
    };
    for (key, present) in required {
        if !present {
            return Err(cx.err(
                *key,
                "missing section: this scene has contacts of this type",
            ));
        }
    }
    Ok(contacts)
}

fn specimen_spec(cx: &Ctx, sp: RawSpecimen) -> Result<SpecimenSpec> {
    let size = [
        cx.positive("specimen.width", sp.width.si)?,
        cx.positive("specimen.thickness", sp.thickness.si)?,
        cx.positive("specimen.height", sp.height.si)?,
    ];
    for (axis, &len) in ["width", "thickness", "height"].iter().zip(&size) {
        cx.plausible(&format!("specimen.{axis}"), &ranges::SPECIMEN_SIZE, len);
    }
    let dmin = cx.positive_or(
        "specimen.mastic_diameter_min",
        sp.mastic_diameter_min,
        1.5e-3,
    )?;
    let dmax = cx.positive_or(
        "specimen.mastic_diameter_max",
        sp.mastic_diameter_max,
        2.0e-3,
    )?;
    if dmin > dmax {
        return Err(cx.err(
            "specimen.mastic_diameter_min",
            format!("{dmin} m is above mastic_diameter_max ({dmax} m)"),
        ));
    }
    // The paper's stated means (§5.2.1, §5.2.2), kept inside the range.
    let paper_mean = match sp.kind {
        SpecimenKind::Mixture => 1.7e-3,
        _ => 1.8e-3,
    };
    let dmean = match sp.mastic_diameter_mean {
        Some(q) => cx.positive("specimen.mastic_diameter_mean", q.si)?,
        None if dmin < paper_mean && paper_mean < dmax => paper_mean,
        None => 0.5 * (dmin + dmax),
    };
    if dmin < dmax && !(dmin < dmean && dmean < dmax) {
        return Err(cx.err(
            "specimen.mastic_diameter_mean",
            format!(
                "{:.4} mm must lie strictly between mastic_diameter_min ({:.4} mm) and mastic_diameter_max ({:.4} mm)",
                dmean * 1e3,
                dmin * 1e3,
                dmax * 1e3
            ),
        ));
    }
    let dmean = if dmin == dmax { dmin } else { dmean };
    for (key, d) in [
        ("specimen.mastic_diameter_min", dmin),
        ("specimen.mastic_diameter_max", dmax),
        ("specimen.mastic_diameter_mean", dmean),
    ] {
        cx.plausible(key, &ranges::PARTICLE_SIZE, d);
    }
    let vbox = size[0] * size[1] * size[2];
    let lattice_spacing = lattice_spacing(cx, &sp, &size)?;
    let mastic_volume = match (sp.kind, sp.mastic_volume) {
        (_, Some(v)) => cx.positive("specimen.mastic_volume", v.si)?,
        (SpecimenKind::Mastic | SpecimenKind::Lattice, None) => vbox,
        (SpecimenKind::Mixture, None) => {
            return Err(cx.err(
                "specimen.mastic_volume",
                "missing: a mixture needs its mastic volume (Table 5)",
            ))
        }
    };
    cx.plausible("specimen.mastic_volume", &ranges::VOLUME, mastic_volume);
    let aggregates = aggregate_classes(cx, &sp)?;
    // A lattice is a verification set-up: no notches unless asked.
    let default_notch = if sp.kind == SpecimenKind::Lattice {
        0.0
    } else {
        8e-3
    };
    let notch_depth = cx.non_negative_or("specimen.notch_depth", sp.notch_depth, default_notch)?;
    let notch_height =
        cx.non_negative_or("specimen.notch_height", sp.notch_height, default_notch)?;
    cx.plausible_or_zero("specimen.notch_depth", &ranges::NOTCH_SIZE, notch_depth);
    if notch_depth > 0.0 {
        // Without a depth the height cuts nothing.
        cx.plausible_or_zero("specimen.notch_height", &ranges::NOTCH_SIZE, notch_height);
    }
    let seed = match sp.seed {
        Some(s) if s >= 0 => s as u64,
        Some(s) => {
            return Err(cx.err(
                "specimen.seed",
                format!("must be zero or positive, got {s}"),
            ))
        }
        None => 1,
    };
    let relax_sweeps = match sp.relax_sweeps {
        Some(s) if s >= 0 => s as usize,
        Some(s) => {
            return Err(cx.err(
                "specimen.relax_sweeps",
                format!("must be zero or positive, got {s}"),
            ))
        }
        None => super::DEFAULT_RELAX_SWEEPS,
    };
    let aggregate_overlap_max = match sp.aggregate_overlap_max {
        None => DEFAULT_AGGREGATE_OVERLAP,
        // It places aggregates: on any other specimen it would do nothing.
        Some(_) if sp.kind != SpecimenKind::Mixture => {
            return Err(cx.err(
                "specimen.aggregate_overlap_max",
                "only a mixture (kind = \"mixture\") places aggregates",
            ))
        }
        Some(v) if (0.0..0.5).contains(&v) => v,
        Some(v) => {
            return Err(cx.err(
                "specimen.aggregate_overlap_max",
                format!("must be in [0, 0.5) (a fraction of the sum of the two radii), got {v}"),
            ))
        }
    };
    let spec = SpecimenSpec {
        kind: match sp.kind {
            SpecimenKind::Mastic => "mastic".into(),
            SpecimenKind::Mixture => "mixture".into(),
            SpecimenKind::Lattice => "lattice".into(),
        },
        lattice_spacing,
        walls: sp.walls.unwrap_or(true),
        size,
        seed,
        mastic_diameter: [dmin, dmax],
        mastic_diameter_mean: dmean,
        mastic_volume,
        aggregates,
        notch_depth,
        notch_height,
        relax_sweeps,
        aggregate_overlap_max,
    };
    spec.check(cx.file, "specimen")?;
    Ok(spec)
}

/// The spacing of a lattice specimen: whole cells along every side.
fn lattice_spacing(cx: &Ctx, sp: &RawSpecimen, size: &[f64; 3]) -> Result<Option<f64>> {
    Ok(match (sp.kind, sp.lattice_spacing) {
        (SpecimenKind::Lattice, Some(d)) => {
            let d = cx.positive("specimen.lattice_spacing", d.si)?;
            cx.plausible("specimen.lattice_spacing", &ranges::PARTICLE_SIZE, d);
            for (axis, &len) in ["width", "thickness", "height"].iter().zip(size) {
                let n = len / d;
                if n < 0.999 || (n - n.round()).abs() > 1e-6 * n {
                    return Err(cx.err(
                        format!("specimen.{axis}"),
                        format!("{len} m is not a whole number of lattice spacings ({d} m)"),
                    ));
                }
            }
            Some(d)
        }
        (SpecimenKind::Lattice, None) => {
            return Err(cx.err(
                "specimen.lattice_spacing",
                "missing: a lattice specimen needs its spacing",
            ))
        }
        (_, Some(_)) => {
            return Err(cx.err(
                "specimen.lattice_spacing",
                "only a kind = \"lattice\" specimen has a lattice spacing",
            ))
        }
        (_, None) => None,
    })
}

/// Table 5's aggregate classes as (diameter of the class's mean volume, m;
/// count), largest first; a mixture needs them, a mastic has none.
fn aggregate_classes(cx: &Ctx, sp: &RawSpecimen) -> Result<Vec<(f64, usize)>> {
    let mut aggregates = Vec::new();
    for (i, a) in sp.aggregate.iter().enumerate() {
        let key = format!("specimen.aggregate[{i}]");
        if a.count < 1 {
            return Err(cx.err(
                format!("{key}.count"),
                format!("must be at least 1, got {}", a.count),
            ));
        }
        let sieve = cx.positive(&format!("{key}.sieve"), a.sieve.si)?;
        cx.plausible(&format!("{key}.sieve"), &ranges::PARTICLE_SIZE, sieve);
        let total = cx.positive(&format!("{key}.volume"), a.volume.si)?;
        cx.plausible(&format!("{key}.volume"), &ranges::VOLUME, total);
        // The diameter of a sphere of the class's mean volume.
        // As before the ranges: v first, so the diameters (and every cache
        // key and packing) keep their bits.
        let v = total / a.count as f64;
        let d = (6.0 * v / std::f64::consts::PI).cbrt();
        if !ranges::PARTICLE_SIZE.contains(d) {
            cx.implausible.borrow_mut().push((
                format!("{key}.volume"),
                format!(
                    "the class's mean particle (volume / count) is {}",
                    ranges::PARTICLE_SIZE.complaint(d)
                ),
            ));
        }
        aggregates.push((d, a.count as usize));
    }
    if sp.kind == SpecimenKind::Mixture && aggregates.is_empty() {
        return Err(cx.err(
            "specimen.aggregate",
            "missing: a mixture needs [[specimen.aggregate]] classes (Table 5)",
        ));
    }
    if sp.kind == SpecimenKind::Mastic && !aggregates.is_empty() {
        return Err(cx.err(
            "specimen.aggregate",
            "a mastic specimen has no aggregates: use kind = \"mixture\"",
        ));
    }
    aggregates.sort_by(|a, b| b.0.total_cmp(&a.0));
    Ok(aggregates)
}

fn spring_dashpot(
    cx: &Ctx,
    key: &str,
    sd: &RawSpringDashpot,
    need_viscosity: bool,
) -> Result<(f64, Option<f64>)> {
    let e = cx.positive(&format!("{key}.modulus"), sd.modulus.si)?;
    cx.plausible(&format!("{key}.modulus"), &ranges::MODULUS, e);
    let c = match sd.viscosity {
        Some(v) => {
            let c = cx.positive(&format!("{key}.viscosity"), v.si)?;
            cx.plausible(&format!("{key}.viscosity"), &ranges::VISCOSITY, c);
            Some(c)
        }
        None if need_viscosity => {
            return Err(cx.err(
                format!("{key}.viscosity"),
                "missing: a Kelvin unit needs a viscosity",
            ))
        }
        None => None,
    };
    Ok((e, c))
}

fn contact_model(cx: &Ctx, key: &str, m: RawContactModel) -> Result<ContactModel> {
    let kind: LawKind = m.law.into();
    let k = |field: &str| format!("{key}.{field}");
    let adjustment = cx.positive(&k("adjustment"), m.adjustment.map_or(1.0, |a| a.0))?;
    cx.plausible(&k("adjustment"), &ranges::ADJUSTMENT, adjustment);
    let default_alpha = if kind == LawKind::Wall {
        0.0
    } else {
        DEFAULT_SHEAR_RATIO
    };
    let shear_ratio = cx.non_negative(
        &k("shear_ratio"),
        m.shear_ratio.map_or(default_alpha, |a| a.0),
    )?;
    if kind == LawKind::Wall && shear_ratio != 0.0 {
        return Err(cx.err(
            k("shear_ratio"),
            "wall contacts have zero shear stiffness (SPEC §5.3): leave it out or set 0",
        ));
    }
    let friction = cx.non_negative(&k("friction"), m.friction.map_or(DEFAULT_FRICTION, |f| f.0))?;
    cx.plausible(&k("shear_ratio"), &ranges::SHEAR_RATIO, shear_ratio);
    cx.plausible(&k("friction"), &ranges::FRICTION, friction);
    let gk = viscoelastic(cx, key, &m, kind)?;
    let strength = strength(cx, key, &m, kind, shear_ratio, friction)?;
    let energy = fracture_energy(cx, key, &m, kind, shear_ratio)?;
    Ok(ContactModel {
        modulus_is_default: kind == LawKind::Wall && m.modulus.is_none(),
        kind,
        scheme: m.scheme,
        adjustment,
        shear_ratio,
        gk,
        strength,
        energy,
        friction,
    })
}

/// The GK parameters of a GK law (`maxwell` and `kelvin`), or the
/// modulus of an elastic one.
fn viscoelastic(cx: &Ctx, key: &str, m: &RawContactModel, kind: LawKind) -> Result<GkParameters> {
    let k = |field: &str| format!("{key}.{field}");
    let is_gk = matches!(m.law, RawLaw::Gk | RawLaw::GkBrittle | RawLaw::GkBilinear);
    Ok(if is_gk {
        if m.modulus.is_some() {
            return Err(cx.err(
                k("modulus"),
                format!(
                    "a {} contact takes `maxwell` and `kelvin`, not `modulus`",
                    kind.name()
                ),
            ));
        }
        let mx = m.maxwell.as_ref().ok_or_else(|| {
            cx.err(
                k("maxwell"),
                format!("missing: the {} law needs a Maxwell pair", kind.name()),
            )
        })?;
        let (em, cm) = spring_dashpot(cx, &k("maxwell"), mx, false)?;
        if m.kelvin.len() > MAX_KELVIN {
            return Err(cx.err(
                k("kelvin"),
                format!("at most {MAX_KELVIN} Kelvin units, got {}", m.kelvin.len()),
            ));
        }
        let mut units = Vec::new();
        for (i, u) in m.kelvin.iter().enumerate() {
            let (e, c) = spring_dashpot(cx, &format!("{key}.kelvin[{i}]"), u, true)?;
            units.push(KelvinUnit {
                modulus: e,
                viscosity: c.expect("checked"),
            });
        }
        GkParameters::new(em, cm, &units).expect("length checked")
    } else {
        if m.maxwell.is_some() || !m.kelvin.is_empty() {
            return Err(cx.err(
                k("maxwell"),
                format!(
                    "the {} law is elastic: give `modulus`, not `maxwell`/`kelvin`",
                    kind.name()
                ),
            ));
        }
        match m.modulus {
            Some(e) => {
                let e = cx.positive(&k("modulus"), e.si)?;
                cx.plausible(&k("modulus"), &ranges::MODULUS, e);
                GkParameters::elastic(e)
            }
            // SPEC §7: E_w defaults to δ·E_m of the touching mastic (E_a for
            // an aggregate), which only the stepper knows per contact.
            None if kind == LawKind::Wall => GkParameters::elastic(f64::NAN),
            None => {
                return Err(cx.err(
                    k("modulus"),
                    format!("missing: the {} law needs an elastic modulus", kind.name()),
                ))
            }
        }
    })
}

/// σ_t and τ of a law that can break, refused on one that cannot.
fn strength(
    cx: &Ctx,
    key: &str,
    m: &RawContactModel,
    kind: LawKind,
    shear_ratio: f64,
    friction: f64,
) -> Result<Option<Strength>> {
    let k = |field: &str| format!("{key}.{field}");
    let damaging = matches!(
        kind,
        LawKind::GkBrittle | LawKind::GkBilinear | LawKind::Brm | LawKind::Bsm
    );
    Ok(if damaging {
        let t = m.tensile_strength.ok_or_else(|| {
            cx.err(
                k("tensile_strength"),
                format!("missing: the {} law needs σ_t", kind.name()),
            )
        })?;
        let t = cx.positive(&k("tensile_strength"), t.si)?;
        cx.plausible(&k("tensile_strength"), &ranges::STRENGTH, t);
        let c = match m.cohesion {
            Some(c) => {
                let c = cx.positive(&k("cohesion"), c.si)?;
                cx.plausible(&k("cohesion"), &ranges::STRENGTH, c);
                c
            }
            None if shear_ratio > 0.0 => {
                return Err(cx.err(
                    k("cohesion"),
                    format!(
                        "missing: a {} contact with shear (shear_ratio > 0) needs a cohesion τ",
                        kind.name()
                    ),
                ))
            }
            None => 0.0,
        };
        Some(Strength {
            tensile: t,
            cohesion: c,
            friction,
        })
    } else {
        for (field, present) in [
            ("tensile_strength", m.tensile_strength.is_some()),
            ("cohesion", m.cohesion.is_some()),
        ] {
            if present {
                return Err(cx.err(
                    k(field),
                    format!("the {} law has no strength: remove it", kind.name()),
                ));
            }
        }
        None
    })
}

/// G_I and G_II of a softening law, refused on one that does not soften.
fn fracture_energy(
    cx: &Ctx,
    key: &str,
    m: &RawContactModel,
    kind: LawKind,
    shear_ratio: f64,
) -> Result<Option<FractureEnergy>> {
    let k = |field: &str| format!("{key}.{field}");
    let softening = matches!(kind, LawKind::GkBilinear | LawKind::Bsm);
    Ok(if softening {
        let gi = m.fracture_energy_mode_i.ok_or_else(|| {
            cx.err(
                k("fracture_energy_mode_i"),
                format!("missing: the {} law needs G_I", kind.name()),
            )
        })?;
        let gi = cx.positive(&k("fracture_energy_mode_i"), gi.si)?;
        cx.plausible(&k("fracture_energy_mode_i"), &ranges::FRACTURE_ENERGY, gi);
        let gii = match m.fracture_energy_mode_ii {
            Some(g) => {
                let g = cx.positive(&k("fracture_energy_mode_ii"), g.si)?;
                cx.plausible(&k("fracture_energy_mode_ii"), &ranges::FRACTURE_ENERGY, g);
                g
            }
            None if shear_ratio > 0.0 => {
                return Err(cx.err(
                    k("fracture_energy_mode_ii"),
                    format!("missing: a {} contact with shear needs G_II", kind.name()),
                ))
            }
            None => 0.0,
        };
        Some(FractureEnergy {
            mode_i: gi,
            mode_ii: gii,
        })
    } else {
        for (field, present) in [
            ("fracture_energy_mode_i", m.fracture_energy_mode_i.is_some()),
            (
                "fracture_energy_mode_ii",
                m.fracture_energy_mode_ii.is_some(),
            ),
        ] {
            if present {
                return Err(cx.err(
                    k(field),
                    format!("the {} law has no softening: remove it", kind.name()),
                ));
            }
        }
        None
    })
}
