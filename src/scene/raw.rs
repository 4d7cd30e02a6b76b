//! The scene file as written (TOML), before validation. Unknown keys are
//! rejected; quantities are SI numbers or unit strings (SPEC §1).

use serde::Deserialize;

use super::by_temperature::ByTemperature;
use crate::law::{LawKind, Scheme};
use crate::units::{
    Density, Finite, FractureEnergy, Length, Pressure, Quantity, Time, Velocity, Volume,
};

/// A whole scene file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawScene {
    /// Name and description.
    pub scene: RawMeta,
    /// The two-particle test of §4 (exactly one of `two_particle`, `specimen`).
    pub two_particle: Option<RawTwoParticle>,
    /// A generated specimen of §5 (mastic or mixture).
    pub specimen: Option<RawSpecimen>,
    /// Time stepping.
    pub time: RawTime,
    /// Loading.
    pub loading: RawLoading,
    /// Outputs.
    #[serde(default)]
    pub output: RawOutput,
    /// Particle dynamics of specimen scenes (damping, rotation, densities).
    #[serde(default)]
    pub dynamics: RawDynamics,
    /// The contact law of each contact type.
    pub contacts: RawContacts,
    /// A lab test on a shaped specimen: which standard's index, its end.
    pub test: Option<RawTest>,
    /// The lab test's rigid fixtures.
    #[serde(default)]
    pub fixture: Vec<RawFixture>,
}

/// `[test]`: the lab test a shaped specimen undergoes.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawTest {
    /// `scb`, `ideal_ct`, `dct` or `idt`.
    pub kind: crate::scene::LabTest,
    /// The run ends at this load-line displacement (or CMOD for DCT) if
    /// the load has not fallen to the cut-off after the peak before.
    pub end_displacement: Quantity<Length>,
    /// The cut-off load (default 0.1 kN × thickness / the standard's).
    pub cutoff_load: Option<Quantity<crate::units::Force>>,
    /// The notch depth a of the index's formula (SCB, DCT), m.
    pub notch_depth: Option<Quantity<Length>>,
    /// DCT's W (load line to the far edge), m.
    pub width_w: Option<Quantity<Length>>,
    /// The load fixture's speed rises to `loading.velocity` over this
    /// travel (default a tenth of `end_displacement`), m.
    pub seating_ramp: Option<Quantity<Length>>,
    /// A clip gauge across the notch mouth: CMOD is the change of the
    /// distance between the particles nearest its two points (DCT's G_f is
    /// the area under load against CMOD).
    pub gauge: Option<RawGauge>,
}

/// `test.gauge`: the clip gauge's two points, `x = [x1, x2]` at height `z`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawGauge {
    /// The two points' x, m (x1 < x2).
    pub x: [Quantity<Length>; 2],
    /// Their z, m.
    pub z: Quantity<Length>,
}

/// `[[fixture]]`: a rigid roller, pin, strip or platen.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawFixture {
    /// Its name in the outputs.
    pub name: String,
    /// `cylinder`, `plane` or `strip`.
    pub kind: RawFixtureKind,
    /// Cylinder or strip radius, m.
    pub radius: Option<Quantity<Length>>,
    /// Strip chord width, m.
    pub width: Option<Quantity<Length>>,
    /// Plane: the face's outward normal `[x, z]`; strip: the unit vector
    /// from its axis to its middle.
    pub normal: Option<[f64; 2]>,
    /// Axis (cylinder, strip) or a point of the face (plane): x, m.
    pub x: Quantity<Length>,
    /// … and z, m.
    pub z: Quantity<Length>,
    /// `fixed` (a support) or `load` (moves at `loading.velocity`).
    pub motion: RawMotion,
    /// The load fixture's direction of motion `[x, z]` (unit after scaling).
    pub direction: Option<[f64; 2]>,
    /// Coulomb friction μ (default 0.5: see `DEFAULT_FIXTURE_FRICTION`).
    pub friction: Option<Finite>,
    /// E_w of `k_n = π·E_w·r_p` (default δ·E_m of the mastic, as the wall).
    pub modulus: Option<Quantity<Pressure>>,
    /// α_f of `k_s = α_f·k_n` (default 1).
    pub shear_ratio: Option<Finite>,
    /// ζ of the normal dashpot `2ζ·√(m_p·k_n)` (default 0: elastic).
    pub damping_ratio: Option<Finite>,
}

/// `fixture.kind`.
#[derive(Debug, Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum RawFixtureKind {
    /// Roller, pin, loading head.
    Cylinder,
    /// Flat platen.
    Plane,
    /// Curved loading strip.
    Strip,
}

/// `fixture.motion`.
#[derive(Debug, Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum RawMotion {
    /// Held still.
    Fixed,
    /// Moves at `loading.velocity` along `direction`.
    Load,
}

impl RawScene {
    /// Whether the file has a non-empty `[dynamics]` section.
    pub fn dynamics_given(&self) -> bool {
        let d = &self.dynamics;
        d.damping.is_some()
            || d.rotation.is_some()
            || d.mastic_density.is_some()
            || d.aggregate_density.is_some()
            || d.initial_speed.is_some()
            || d.initial_velocity_seed.is_some()
            || d.watchdog_every.is_some()
    }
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
    /// Keys (or key prefixes, e.g. `contacts.mastic_mastic`) whose values
    /// may lie outside their plausible range (`crate::scene::ranges`):
    /// such a value is then a warning, not a refusal.
    #[serde(default)]
    pub allow_out_of_range: Vec<String>,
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

/// How a specimen contact's area A_c is taken (eqs. 19–20 and the
/// strength forces `σ·A_c`).
#[derive(Debug, Deserialize, Clone, Copy, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum SpecimenArea {
    /// The Laguerre face shared by the two cells (§5.2.1; default).
    #[default]
    Face,
    /// `π·min(r_i, r_j)²`, "the cross-sectional area of the spheres" of
    /// eqs. 19–20 (about 2.7× a face on the mastic specimens).
    SphereCrossSection,
}

impl SpecimenArea {
    /// The scene-file name.
    pub fn name(self) -> &'static str {
        match self {
            SpecimenArea::Face => "face",
            SpecimenArea::SphereCrossSection => "sphere_cross_section",
        }
    }
}

/// How a specimen contact's length L is taken (eq. 20: `κ = E·A_c/L·δ`).
#[derive(Debug, Deserialize, Clone, Copy, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum SpecimenLength {
    /// `r_i + r_j`, "the sum of the radii" of eq. 20 (default; SPEC §2).
    #[default]
    SumOfRadii,
    /// The centres' distance in the reference configuration. Not the
    /// paper's: a what-if for Laguerre neighbours that do not touch
    /// (d > r_i + r_j), which with the sum of the radii are as stiff as a
    /// touching contact of length r_i + r_j while they open over d.
    CentreDistance,
}

impl SpecimenLength {
    /// The scene-file name.
    pub fn name(self) -> &'static str {
        match self {
            SpecimenLength::SumOfRadii => "sum_of_radii",
            SpecimenLength::CentreDistance => "centre_distance",
        }
    }
}

fn default_area() -> AreaModel {
    AreaModel::SphereCrossSection
}

/// Specimen material.
#[derive(Debug, Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum SpecimenKind {
    /// Mastic only: space-filling spheres.
    Mastic,
    /// Asphalt mixture: aggregates largest first, then mastic (Table 5).
    Mixture,
    /// A simple-cubic bonded lattice of equal spheres (verification scenes).
    Lattice,
}

/// `[specimen]`
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSpecimen {
    /// `mastic`, `mixture` or `lattice`.
    pub kind: SpecimenKind,
    /// How contact areas are taken: `face` (default) or `sphere_cross_section`.
    pub contact_area: Option<SpecimenArea>,
    /// The contact length L of eq. 20: `sum_of_radii` (default) or
    /// `centre_distance`.
    pub contact_length: Option<SpecimenLength>,
    /// Lattice spacing (= particle diameter) of a `lattice` specimen, m.
    pub lattice_spacing: Option<Quantity<Length>>,
    /// Glue the bottom and top layers to the walls (default true).
    pub walls: Option<bool>,
    /// The outline: `box` (default: the paper's prism, `width` × `height`),
    /// `disc` or `half_disc` (lab specimens: give `diameter`, not width and
    /// height).
    pub shape: Option<RawShape>,
    /// Diameter of a `disc` or `half_disc` specimen, m.
    pub diameter: Option<Quantity<Length>>,
    /// Regions cut away through the thickness (notches, flats, holes) of a
    /// `disc` or `half_disc`, in specimen coordinates (x across, z up, the
    /// bounding box from 0).
    #[serde(default)]
    pub cut: Vec<RawCut>,
    /// The crack band of a shaped specimen: contacts whose point lies in it
    /// are the "notch zone" of the damage measures.
    pub crack_band: Option<RawBand>,
    /// Size across the notches (x) of a box, m.
    pub width: Option<Quantity<Length>>,
    /// Size through the thickness (y), m.
    pub thickness: Quantity<Length>,
    /// Size along the loading axis (z) of a box, m.
    pub height: Option<Quantity<Length>>,
    /// Random seed of the packing.
    pub seed: Option<i64>,
    /// Smallest mastic diameter (default 1.5 mm, §5.2.1).
    pub mastic_diameter_min: Option<Quantity<Length>>,
    /// Largest mastic diameter (default 2.0 mm).
    pub mastic_diameter_max: Option<Quantity<Length>>,
    /// Mean mastic diameter (default: the paper's 1.8 mm in a mastic
    /// specimen, 1.7 mm in a mixture).
    pub mastic_diameter_mean: Option<Quantity<Length>>,
    /// Total mastic sphere volume (default: the box volume for a mastic; required for a mixture).
    pub mastic_volume: Option<Quantity<Volume>>,
    /// Notch depth from each side (default 8.0 mm; 0 = no notches).
    pub notch_depth: Option<Quantity<Length>>,
    /// Notch height (default 8.0 mm).
    pub notch_height: Option<Quantity<Length>>,
    /// Overlap relaxation sweeps.
    pub relax_sweeps: Option<i64>,
    /// Mixtures: the largest overlap of two aggregates at placement, as a
    /// fraction of the sum of their radii (default 0.05).
    pub aggregate_overlap_max: Option<f64>,
    /// Aggregate classes, largest first (Table 5).
    #[serde(default)]
    pub aggregate: Vec<RawAggregate>,
}

/// `specimen.shape`.
#[derive(Debug, Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum RawShape {
    /// The paper's prism.
    Box,
    /// A full disc (cylinder along y).
    Disc,
    /// The upper half of a disc, flat face on z = 0.
    HalfDisc,
}

/// An x–z rectangle: `x = ["a mm", "b mm"]`, `z = [..]`.
#[derive(Debug, Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
pub struct RawBand {
    /// `[x0, x1]`, m.
    pub x: [Quantity<Length>; 2],
    /// `[z0, z1]`, m.
    pub z: [Quantity<Length>; 2],
}

/// A hole through the thickness.
#[derive(Debug, Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
pub struct RawHole {
    /// Centre x, m.
    pub x: Quantity<Length>,
    /// Centre z, m.
    pub z: Quantity<Length>,
    /// Diameter, m.
    pub diameter: Quantity<Length>,
}

/// One `[[specimen.cut]]`: exactly one of `slot` and `hole`.
#[derive(Debug, Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
pub struct RawCut {
    /// A rectangle (a notch or a flat).
    pub slot: Option<RawBand>,
    /// A circular hole.
    pub hole: Option<RawHole>,
}

/// One aggregate class of Table 5.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawAggregate {
    /// Sieve size (a label: the diameter comes from volume/count).
    pub sieve: Quantity<Length>,
    /// Number of particles.
    pub count: i64,
    /// Their total volume, m³.
    pub volume: Quantity<Volume>,
}

/// `[time]`
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawTime {
    /// Time step Δt, s.
    pub dt: Quantity<Time>,
    /// The run ends at this strain (if nothing breaks first).
    pub end_strain: Option<Finite>,
    /// Or after exactly this many steps (verification scenes).
    pub steps: Option<i64>,
    /// Specimen runs also stop once the stress after the peak falls below
    /// this fraction of the peak.
    pub stop_below_peak_fraction: Option<Finite>,
    /// Mass (density) scaling factor ≥ 1 (SPEC §7).
    pub mass_scaling: Option<Finite>,
    /// Run even if Δt exceeds the critical step estimate.
    #[serde(default)]
    pub allow_unstable_dt: bool,
    /// Refuse a run of more steps than this (a typo in Δt or the velocity).
    pub max_steps: Option<Finite>,
    /// Refuse an end-strain run of fewer steps than this (one step would
    /// cover too much of the curve).
    pub min_steps: Option<Finite>,
}

/// `[dynamics]`
#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RawDynamics {
    /// Local non-viscous damping coefficient α in [0, 1).
    pub damping: Option<Finite>,
    /// Integrate particle rotations (default true).
    pub rotation: Option<bool>,
    /// Mastic density, kg/m³.
    pub mastic_density: Option<Quantity<Density>>,
    /// Aggregate density, kg/m³.
    pub aggregate_density: Option<Quantity<Density>>,
    /// Random initial particle speed (zero net momentum), m/s.
    pub initial_speed: Option<Quantity<Velocity>>,
    /// Seed of the initial velocities.
    pub initial_velocity_seed: Option<i64>,
    /// Steps between watchdog checks.
    pub watchdog_every: Option<i64>,
}

/// `[loading]`
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLoading {
    /// Prescribed velocity of the moving particle or wall, m/s.
    pub velocity: Quantity<Velocity>,
    /// The test temperature (`"25 °C"`, `"298.15 K"`); the GK contacts'
    /// materials are shifted to it. Absent: each material's reference.
    pub temperature: Option<crate::units::Temperature>,
}

/// `[output]`
#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RawOutput {
    /// Write a sample every this many steps (default: about 2,000 samples
    /// to the end strain, enough for a smooth curve and a small CSV).
    pub sample_every: Option<i64>,
    /// Write a particle/contact snapshot (VTK + MCAP) every this many steps
    /// (default: about 20 over the run).
    pub snapshot_every: Option<i64>,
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

/// A Maxwell spring–dashpot pair or a Kelvin unit (the material tables'
/// pair: `modulus`, Pa, and `viscosity`, Pa·s, optional for the Maxwell
/// pair — no dashpot).
pub type RawSpringDashpot = crate::material::RawPair;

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
    /// Or the GK chain as a material (a file's `[material]` table, inlined
    /// by the loader, or written inline), shifted to `loading.temperature`.
    pub material: Option<crate::material::RawMaterial>,
    /// Elastic modulus of the elastic laws (BRM, BRM-NT, BSM, elastic, wall), Pa.
    pub modulus: Option<Quantity<Pressure>>,
    /// Maximum contact tensile stress σ_t, Pa (one value, or a table by
    /// temperature read at `loading.temperature`).
    pub tensile_strength: Option<ByTemperature<Pressure>>,
    /// Maximum contact cohesion stress τ, Pa (one value or by temperature).
    pub cohesion: Option<ByTemperature<Pressure>>,
    /// Friction coefficient μ.
    pub friction: Option<Finite>,
    /// Fracture energy in mode I, N/m (one value or by temperature).
    pub fracture_energy_mode_i: Option<ByTemperature<FractureEnergy>>,
    /// Fracture energy in mode II, N/m (one value or by temperature).
    pub fracture_energy_mode_ii: Option<ByTemperature<FractureEnergy>>,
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
