//! The validated scene: what a scene file becomes once read, overridden
//! and checked ([`super::validate`]), in plain SI values, with the defaults
//! a scene may leave out and the reason for each. The rest of gkdem reads
//! this, never the file.

use std::path::PathBuf;

use super::raw::AreaModel;
use super::SpecimenSpec;
use crate::law::{ContactLaw, Damage, FractureEnergy, GkParameters, LawKind, Scheme, Strength};

/// Friction coefficient when a scene gives none. The paper's value is missing
/// from the text; SPEC §5 decides μ = 0.5 (the paper notes the shear
/// strengths barely affect the tensile response).
pub const DEFAULT_FRICTION: f64 = 0.5;

/// Shear-to-normal ratio when a scene gives none: α = 0.10 (§5.3, chosen by
/// the paper for a macroscopic Poisson ratio of about 0.40).
pub const DEFAULT_SHEAR_RATIO: f64 = 0.10;

/// Aggregate overlap allowed at placement, relative to the sum of radii
/// (see [`SpecimenSpec::aggregate_overlap_max`]): 0.05, measured on the
/// mixture (seed 1) against Table 6 — 0.2 left aggregate–mastic −13.9 % and
/// mastic–mastic +16.8 %, 0.05 gives −0.6 % and +2.7 % and still places
/// every aggregate for seeds 1–5; 0 jams (docs/DECISIONS.md).
pub const DEFAULT_AGGREGATE_OVERLAP: f64 = 0.05;

/// About this many samples are written to the end strain when a scene does
/// not set `output.sample_every`: enough for smooth curves, a small CSV.
pub const DEFAULT_SAMPLES: u64 = 2000;

/// Local damping of specimen scenes when the scene gives none: α = 0.7, the
/// usual quasi-static choice (SPEC §7: the GK dashpots are in series with κ_m
/// and do not damp the particles' high-frequency rattle).
pub const DEFAULT_SPECIMEN_DAMPING: f64 = 0.7;

/// Mastic density, kg/m³ (SPEC §7; the paper gives none).
pub const DEFAULT_MASTIC_DENSITY: f64 = 2200.0;

/// Granite aggregate density, kg/m³ (SPEC §7).
pub const DEFAULT_AGGREGATE_DENSITY: f64 = 2650.0;

/// Specimen runs stop once the stress after the peak is below this fraction
/// of the peak: by then the specimen has separated and the curve is complete.
pub const DEFAULT_STOP_BELOW_PEAK: f64 = 0.1;

/// Steps between watchdog checks: rare enough to cost nothing, often enough
/// that a blow-up is caught within microseconds of simulated time.
pub const DEFAULT_WATCHDOG_EVERY: u64 = 1000;

/// Default `time.max_steps`: 1e9 steps is about four months of the full
/// mastic at 100 steps/s, and 20 s of the two-particle test; more is a typo
/// in Δt or the velocity far more often than a plan.
pub const DEFAULT_MAX_STEPS: f64 = 1e9;

/// Default `time.min_steps`: an end-strain run of fewer steps resolves the
/// curve too coarsely to be worth reporting (100 steps = 1 % of the end
/// strain per step).
pub const DEFAULT_MIN_STEPS: f64 = 100.0;

/// Particle dynamics of a specimen scene (SPEC §7).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dynamics {
    /// Local non-viscous damping α in [0, 1).
    pub damping: f64,
    /// Integrate rotations.
    pub rotation: bool,
    /// Mastic density, kg/m³.
    pub mastic_density: f64,
    /// Aggregate density, kg/m³.
    pub aggregate_density: f64,
    /// Mass scaling factor ≥ 1 (masses ×, time untouched).
    pub mass_scaling: f64,
    /// Random initial speed, m/s (0 = at rest).
    pub initial_speed: f64,
    /// Seed of the initial velocities.
    pub initial_velocity_seed: u64,
    /// Steps between watchdog checks.
    pub watchdog_every: u64,
}

/// A validated scene.
#[derive(Debug, Clone)]
pub struct Scene {
    /// Scene name (output folder).
    pub name: String,
    /// What it reproduces.
    pub description: String,
    /// The file it came from.
    pub source: PathBuf,
    /// The scene file's tree after its `--set` overrides (what
    /// `scene.resolved.toml` is made from).
    pub document: toml::Value,
    /// The test set-up.
    pub kind: SceneKind,
    /// Time step Δt, s.
    pub dt: f64,
    /// The run ends at this strain (infinite when the scene gives `time.steps`).
    pub end_strain: f64,
    /// The run ends after this many steps, if the scene says so.
    pub steps: Option<u64>,
    /// Specimen runs stop once post-peak stress < this fraction of the peak (0 = never).
    pub stop_below_peak_fraction: f64,
    /// Particle dynamics (specimen scenes).
    pub dynamics: Dynamics,
    /// Snapshot interval in steps, if the scene sets one.
    pub snapshot_every: Option<u64>,
    /// Run even if Δt exceeds the critical step.
    pub allow_unstable_dt: bool,
    /// Prescribed velocity, m/s.
    pub velocity: f64,
    /// Sample interval in steps, if the scene sets one.
    pub sample_every: Option<u64>,
    /// Contact models by type.
    pub contacts: ContactTypes,
    /// Specimen scenes: how contact areas are taken.
    pub contact_area: super::raw::SpecimenArea,
    /// Specimen scenes: how contact lengths are taken.
    pub contact_length: super::raw::SpecimenLength,
    /// Values outside their plausible range that `scene.allow_out_of_range`
    /// lets through, as warnings (`key: value is not a plausible …`), for
    /// `gkdem check` and `summary.json` (`crate::run::scene_warnings`).
    pub out_of_range: Vec<String>,
    /// The test temperature, K (`loading.temperature`).
    pub temperature_k: Option<f64>,
    /// A lab test's set-up (shaped specimens; `None` for the tension test).
    pub lab: Option<Box<super::LabSetup>>,
}

/// The test set-ups.
#[derive(Debug, Clone)]
pub enum SceneKind {
    /// Two touching spheres, the upper one pulled along the line of centres (§4).
    TwoParticle(TwoParticle),
    /// A notched prism between two glued walls (§5).
    Specimen(SpecimenSpec),
}

/// The two-particle test (§4).
#[derive(Debug, Clone, Copy)]
pub struct TwoParticle {
    /// Radius of both particles, m.
    pub radius: f64,
    /// How A_c is taken.
    pub area_model: AreaModel,
}

impl TwoParticle {
    /// Contact area A_c, m².
    pub fn contact_area(&self) -> f64 {
        match self.area_model {
            AreaModel::SphereCrossSection => std::f64::consts::PI * self.radius * self.radius,
        }
    }
    /// Contact length L = r_i + r_j, m (also the initial centre distance).
    pub fn contact_length(&self) -> f64 {
        2.0 * self.radius
    }
}

/// The contact model of each type.
#[derive(Debug, Clone, Default)]
pub struct ContactTypes {
    /// Mastic-to-mastic.
    pub mastic_mastic: Option<ContactModel>,
    /// Aggregate-to-mastic.
    pub aggregate_mastic: Option<ContactModel>,
    /// Aggregate-to-aggregate.
    pub aggregate_aggregate: Option<ContactModel>,
    /// Particle-to-wall.
    pub wall: Option<ContactModel>,
}

/// A contact type's law with its macroscopic parameters, in SI.
#[derive(Debug, Clone)]
pub struct ContactModel {
    /// Which law.
    pub kind: LawKind,
    /// GK integration scheme.
    pub scheme: Scheme,
    /// Adjustment coefficient δ (κ = E·A_c/L·δ).
    pub adjustment: f64,
    /// Shear ratio α.
    pub shear_ratio: f64,
    /// The viscoelastic (or elastic) parameters.
    pub gk: GkParameters,
    /// Strengths, for the damaging laws.
    pub strength: Option<Strength>,
    /// Fracture energies, for the softening laws.
    pub energy: Option<FractureEnergy>,
    /// Friction coefficient μ.
    pub friction: f64,
    /// Wall law without a `modulus`: SPEC §7's default, δ·E_m of the touching
    /// mastic (E_a for an aggregate), resolved per contact by the stepper;
    /// `gk` then holds no usable modulus.
    pub modulus_is_default: bool,
    /// The material `gk` comes from and the temperature it was shifted to
    /// (`None`: GK units given directly).
    pub material: Option<MaterialAt>,
    /// The strengths and fracture energies given as tables by temperature,
    /// by field (`tensile_strength`, …), with the value read at
    /// `loading.temperature` (Pa or N/m); empty when none is.
    pub at_temperature: std::collections::BTreeMap<String, f64>,
}

/// A contact type's material at the scene's temperature (summary.json).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MaterialAt {
    /// The material's name (may be empty).
    pub name: String,
    /// The file it was read from, as the scene names it.
    pub file: Option<String>,
    /// How it was given: `gk`, `relaxation` or `creep`.
    pub form: String,
    /// The reference temperature, K.
    pub reference_temperature_k: f64,
    /// The temperature it runs at, K.
    pub temperature_k: f64,
    /// The shift law's name (`none`: the reference temperature only).
    pub shift_law: String,
    /// The shift factor a_T: every time is the reference's times a_T.
    pub shift_factor: f64,
}

impl ContactTypes {
    /// The contact types given as materials, by their scene key
    /// (`mastic_mastic`, …), with the temperature each ran at.
    pub fn materials(&self) -> std::collections::BTreeMap<String, MaterialAt> {
        [
            ("mastic_mastic", &self.mastic_mastic),
            ("aggregate_mastic", &self.aggregate_mastic),
            ("aggregate_aggregate", &self.aggregate_aggregate),
            ("wall", &self.wall),
        ]
        .into_iter()
        .filter_map(|(k, m)| Some((k.to_string(), m.as_ref()?.material.clone()?)))
        .collect()
    }
}

impl ContactTypes {
    /// The strengths and fracture energies read from tables by temperature,
    /// by contact type and field (summary.json); types with none left out.
    pub fn at_temperature(
        &self,
    ) -> std::collections::BTreeMap<String, std::collections::BTreeMap<String, f64>> {
        [
            ("mastic_mastic", &self.mastic_mastic),
            ("aggregate_mastic", &self.aggregate_mastic),
            ("aggregate_aggregate", &self.aggregate_aggregate),
            ("wall", &self.wall),
        ]
        .into_iter()
        .filter_map(|(k, m)| {
            let read = &m.as_ref()?.at_temperature;
            (!read.is_empty()).then(|| (k.to_string(), read.clone()))
        })
        .collect()
    }
}

impl ContactModel {
    /// The law's step coefficients for time step `dt`, made on the host in f64.
    pub fn law(&self, dt: f64) -> ContactLaw {
        let damage = match self.kind {
            LawKind::Gk | LawKind::Elastic | LawKind::Wall => Damage::None,
            LawKind::GkBrittle | LawKind::Brm => Damage::Brittle(self.strength.expect("validated")),
            LawKind::GkBilinear | LawKind::Bsm => Damage::Bilinear(
                self.strength.expect("validated"),
                self.energy.expect("validated"),
            ),
            LawKind::BrmNt => Damage::NoCohesion,
        };
        ContactLaw {
            kind: self.kind,
            gk: self.gk.coefficients(dt, self.scheme),
            shear_ratio: self.shear_ratio,
            damage,
            friction: self.friction,
            inv_shear_ratio: if self.shear_ratio > 0.0 {
                1.0 / self.shear_ratio
            } else {
                0.0
            },
        }
    }
}
