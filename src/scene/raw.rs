//! The scene file as written (TOML), before validation. Unknown keys are
//! rejected; quantities are SI numbers or unit strings (SPEC §1).

use serde::Deserialize;

use crate::law::{LawKind, Scheme};
use crate::units::{Finite, FractureEnergy, Length, Pressure, Quantity, Time, Velocity, Viscosity};

/// A whole scene file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawScene {
    /// Name and description.
    pub scene: RawMeta,
    /// The two-particle test of §4 (exactly one of `two_particle`, `specimen`).
    pub two_particle: Option<RawTwoParticle>,
    /// Time stepping.
    pub time: RawTime,
    /// Loading.
    pub loading: RawLoading,
    /// Outputs.
    #[serde(default)]
    pub output: RawOutput,
    /// The contact law of each contact type.
    pub contacts: RawContacts,
}

/// `[scene]`
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawMeta {
    /// Short name: the output folder `out/<name>/`.
    pub name: String,
    /// What the scene reproduces.
    #[serde(default)]
    pub description: String,
}

/// How the contact area of the two-particle test is taken.
#[derive(Debug, Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum AreaModel {
    /// `π·min(r_i, r_j)²`, the cross-section of the spheres (SPEC §2).
    SphereCrossSection,
}

/// `[two_particle]`
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawTwoParticle {
    /// Particle diameter (both particles), m.
    pub diameter: Quantity<Length>,
    /// How A_c is computed.
    #[serde(default = "default_area")]
    pub contact_area: AreaModel,
}

fn default_area() -> AreaModel {
    AreaModel::SphereCrossSection
}

/// `[time]`
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawTime {
    /// Time step Δt, s.
    pub dt: Quantity<Time>,
    /// The run ends at this strain (if nothing breaks first).
    pub end_strain: Finite,
    /// Run even if Δt exceeds the critical step estimate.
    #[serde(default)]
    pub allow_unstable_dt: bool,
}

/// `[loading]`
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLoading {
    /// Prescribed velocity of the moving particle or wall, m/s.
    pub velocity: Quantity<Velocity>,
}

/// `[output]`
#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RawOutput {
    /// Write a sample every this many steps (default: about 2,000 samples
    /// to the end strain, enough for a smooth curve and a small CSV).
    pub sample_every: Option<i64>,
}

/// `[contacts]`: one law per contact type (Table 7).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawContacts {
    /// Mastic-to-mastic (also the two-particle test's contact).
    pub mastic_mastic: Option<RawContactModel>,
    /// Aggregate-to-mastic.
    pub aggregate_mastic: Option<RawContactModel>,
    /// Aggregate-to-aggregate.
    pub aggregate_aggregate: Option<RawContactModel>,
    /// Particle-to-wall.
    pub wall: Option<RawContactModel>,
}

/// A Maxwell spring–dashpot pair or a Kelvin unit.
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct RawSpringDashpot {
    /// Spring modulus E, Pa.
    pub modulus: Quantity<Pressure>,
    /// Dashpot viscosity C, Pa·s (optional for the Maxwell pair: no dashpot).
    pub viscosity: Option<Quantity<Viscosity>>,
}

/// One contact type's model.
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct RawContactModel {
    /// `gk`, `gk_brittle`, `gk_bilinear`, `elastic`, `brm`, `brm_nt`, `bsm`, `wall`.
    pub law: RawLaw,
    /// GK integration scheme (`paper`, `exact`, `exact_linear`).
    #[serde(default)]
    pub scheme: Scheme,
    /// Adjustment coefficient δ of eq. 20 (κ = E·A_c/L·δ). Eq. 19's factor 2
    /// for aggregate–aggregate contacts is δ = 2.
    pub adjustment: Option<Finite>,
    /// Shear-to-normal ratio α (0 = no shear).
    pub shear_ratio: Option<Finite>,
    /// Maxwell pair of the GK laws.
    pub maxwell: Option<RawSpringDashpot>,
    /// Kelvin units of the GK laws (0 to 4).
    #[serde(default)]
    pub kelvin: Vec<RawSpringDashpot>,
    /// Elastic modulus of the elastic laws (BRM, BRM-NT, BSM, elastic, wall), Pa.
    pub modulus: Option<Quantity<Pressure>>,
    /// Maximum contact tensile stress σ_t, Pa.
    pub tensile_strength: Option<Quantity<Pressure>>,
    /// Maximum contact cohesion stress τ, Pa.
    pub cohesion: Option<Quantity<Pressure>>,
    /// Friction coefficient μ.
    pub friction: Option<Finite>,
    /// Fracture energy in mode I, N/m.
    pub fracture_energy_mode_i: Option<Quantity<FractureEnergy>>,
    /// Fracture energy in mode II, N/m.
    pub fracture_energy_mode_ii: Option<Quantity<FractureEnergy>>,
}

/// The law names of a scene file.
#[derive(Debug, Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum RawLaw {
    /// GK, no damage.
    Gk,
    /// GK-Brittle.
    GkBrittle,
    /// GK-Bilinear.
    GkBilinear,
    /// Linear elastic.
    Elastic,
    /// Elastic with brittle failure.
    Brm,
    /// Elastic without cohesion.
    BrmNt,
    /// Elastic with bilinear softening.
    Bsm,
    /// Glued wall spring.
    Wall,
}

impl From<RawLaw> for LawKind {
    fn from(l: RawLaw) -> Self {
        match l {
            RawLaw::Gk => LawKind::Gk,
            RawLaw::GkBrittle => LawKind::GkBrittle,
            RawLaw::GkBilinear => LawKind::GkBilinear,
            RawLaw::Elastic => LawKind::Elastic,
            RawLaw::Brm => LawKind::Brm,
            RawLaw::BrmNt => LawKind::BrmNt,
            RawLaw::Bsm => LawKind::Bsm,
            RawLaw::Wall => LawKind::Wall,
        }
    }
}
