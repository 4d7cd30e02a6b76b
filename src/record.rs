//! The plain result types of a run — samples, summaries, Table 10 rows —
//! that the driver fills and the outputs write. They depend on nothing but
//! serde, so `output` never has to reach up into `run`.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// One written sample of a run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct Sample {
    /// Time, s.
    pub time_s: f64,
    /// Strain (opening over initial centre distance, or wall displacement over height).
    pub strain: f64,
    /// Stress, Pa.
    pub stress_pa: f64,
    /// Damage measure (SPEC §6).
    pub damage: f64,
}

/// `summary.json`.
#[derive(Clone, Debug, Serialize, serde::Deserialize)]
pub struct Summary {
    /// Scene name.
    pub scene: String,
    /// Scene file.
    pub scene_file: String,
    /// `"cpu"` or `"gpu"`.
    pub backend: String,
    /// The device that ran it.
    pub adapter: String,
    /// Floating-point precision of the state.
    pub precision: String,
    /// Why the backend differs from the one requested, if it does.
    pub backend_note: Option<String>,
    /// Time step, s.
    pub dt_s: f64,
    /// Critical time step estimate, s (none for a kinematically driven test).
    pub dt_critical_s: Option<f64>,
    /// Mass (density) scaling factor.
    pub mass_scaling: f64,
    /// `time.allow_unstable_dt` was set: the run may exceed the stability
    /// bound and is only as good as the watchdog's checks.
    #[serde(default)]
    pub unstable_dt_allowed: bool,
    /// Steps run.
    pub steps: u64,
    /// Wall-clock run time of the stepping, s.
    pub wall_s: f64,
    /// Loading velocity, m/s.
    pub velocity_m_per_s: f64,
    /// Peak stress over every step, Pa.
    pub peak_stress_pa: f64,
    /// Strain at the peak.
    pub strain_at_peak: f64,
    /// Strain at the end.
    pub final_strain: f64,
    /// Damage measure at the end.
    pub final_damage: f64,
    /// Why the run ended.
    pub end_reason: String,
    /// Contact law of the tested contact type(s).
    pub laws: Vec<String>,
    /// GK scheme.
    pub scheme: String,
    /// Contact updates per second of wall time.
    pub contact_updates_per_s: f64,
    /// Warnings raised for this scene.
    pub warnings: Vec<String>,
    /// gkdem's version.
    #[serde(default)]
    pub gkdem_version: String,
    /// The source commit it was built from ("unknown" outside git; a
    /// `-dirty` suffix for uncommitted changes).
    #[serde(default)]
    pub source_commit: String,
    /// The command line, as given.
    #[serde(default)]
    pub command_line: Vec<String>,
    /// Every `--set` override, as given.
    #[serde(default)]
    pub overrides: Vec<String>,
    /// The machine.
    #[serde(default)]
    pub host: String,
    /// Worker threads of the CPU pool.
    #[serde(default)]
    pub threads: usize,
    /// When this process started the run, UTC (RFC 3339).
    #[serde(default)]
    pub started_utc: String,
    /// When it ended, UTC (RFC 3339).
    #[serde(default)]
    pub finished_utc: String,
    /// The test temperature, K (`loading.temperature`; absent: none given,
    /// each material at its reference temperature).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub temperature_k: Option<f64>,
    /// Per GK contact type given as a material: the material, its
    /// reference temperature, the temperature it ran at and a_T.
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub materials: std::collections::BTreeMap<String, crate::scene::MaterialAt>,
    /// Per contact type, the strengths and fracture energies given as
    /// tables by temperature, read at `temperature_k` (Pa, N/m).
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub at_temperature: std::collections::BTreeMap<String, std::collections::BTreeMap<String, f64>>,
}

/// One written sample of a specimen run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpecimenSample {
    /// Step index.
    pub step: u64,
    /// Time, s.
    pub time_s: f64,
    /// Wall displacement over the height.
    pub strain: f64,
    /// Top-wall force over the gross section, Pa.
    pub stress_gross_pa: f64,
    /// Top-wall force over the net (ligament) section, Pa.
    pub stress_net_pa: f64,
    /// Bottom-wall force over the gross section, Pa (equilibrium check).
    pub stress_bottom_pa: f64,
    /// Damage measure (SPEC §6) of aggregate–aggregate, aggregate–mastic,
    /// mastic–mastic and all damage-capable contacts.
    pub damage: [f64; 4],
    /// Damage measure of the notch zone.
    pub damage_notch_zone: f64,
    /// Contacts with D > 0.75, all types.
    pub damaged_over_075: u64,
    /// Broken contacts, all types.
    pub broken: u64,
    /// Kinetic energy, J.
    pub kinetic_energy_j: f64,
    /// Work done by the top wall, J.
    pub wall_work_j: f64,
}

/// Table 10 counts of one set of contacts.
#[derive(Clone, Debug, Serialize)]
pub struct Table10Row {
    /// Damage-capable contacts.
    pub contacts: u64,
    /// Contacts with D > 0.75.
    pub damaged_over_075: u64,
    /// Broken contacts (D = 1).
    pub broken: u64,
    /// Damage measure ΣD / contacts.
    pub damage: f64,
}

/// `summary.json` of a specimen run: the common keys plus the specimen's.
#[derive(Clone, Debug, Serialize)]
pub struct SpecimenSummary {
    /// The keys every run reports.
    #[serde(flatten)]
    pub base: Summary,
    /// Peak stress on the net (ligament) section, Pa.
    pub peak_stress_net_pa: f64,
    /// Step of the peak.
    pub peak_step: u64,
    /// Particles.
    pub particles: usize,
    /// Contacts by type (Table 6), walls included.
    pub contacts_by_type: BTreeMap<String, usize>,
    /// Table 10: counts per type, whole specimen.
    pub table10_whole: BTreeMap<String, Table10Row>,
    /// Table 10: counts per type, notch zone.
    pub table10_notch_zone: BTreeMap<String, Table10Row>,
    /// Local damping α.
    pub damping: f64,
    /// Rotations integrated.
    pub rotation: bool,
    /// Shear directions present.
    pub shear: bool,
    /// Gross and net section areas, m².
    pub section_areas_m2: [f64; 2],
    /// Sample interval, steps.
    pub sample_every: u64,
    /// Snapshot interval, steps.
    pub snapshot_every: u64,
    /// Energy put in by the top wall, J.
    pub wall_work_j: f64,
}

/// One row of `load_displacement.csv`.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
pub struct LabSample {
    /// Steps done.
    pub step: u64,
    /// Time, s.
    pub time_s: f64,
    /// Load-line displacement of the load fixture along its direction, m.
    pub displacement_m: f64,
    /// Load: the load fixture's force on the specimen along its direction, N.
    pub load_n: f64,
    /// Reaction of the supports along the load's direction (the load's
    /// opposite at equilibrium), N.
    pub support_load_n: f64,
    /// Damage over every damage-capable contact (SPEC §6).
    pub damage: f64,
    /// Kinetic energy, J.
    pub kinetic_energy_j: f64,
    /// Work done on the specimen by the fixtures so far, J.
    pub fixture_work_j: f64,
    /// Crack mouth opening: the change of the clip gauge's length (with
    /// `test.gauge`), m.
    #[serde(default)]
    pub cmod_m: Option<f64>,
}
