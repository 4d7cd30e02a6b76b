//! One `summary.json` builder for both scene kinds: the keys every run
//! reports, from the scene, the device and the outcome.

use crate::record::Summary;
use crate::scene::Scene;

/// The device that ran.
#[derive(Clone, Debug)]
pub struct Device {
    /// `"cpu"` or `"gpu"`.
    pub backend: String,
    /// The adapter in words.
    pub adapter: String,
    /// State precision.
    pub precision: String,
    /// Why the backend differs from the one requested, if it does.
    pub note: Option<String>,
}

/// What the run produced.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// Critical step bound, s (none for a kinematic test).
    pub dt_critical_s: Option<f64>,
    /// Mass scaling factor.
    pub mass_scaling: f64,
    /// Steps run in all.
    pub steps: u64,
    /// Wall-clock seconds of stepping in all.
    pub wall_s: f64,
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
    /// The laws of the tested contact types.
    pub laws: Vec<String>,
    /// Contact updates per second of this process's stepping.
    pub contact_updates_per_s: f64,
}

/// The summary of a run of `scene`.
pub fn build(scene: &Scene, device: Device, outcome: Outcome, warnings: Vec<String>) -> Summary {
    let mm = scene.contacts.mastic_mastic.as_ref();
    Summary {
        scene: scene.name.clone(),
        scene_file: scene.source.display().to_string(),
        backend: device.backend,
        adapter: device.adapter,
        precision: device.precision,
        backend_note: device.note,
        dt_s: scene.dt,
        dt_critical_s: outcome.dt_critical_s,
        mass_scaling: outcome.mass_scaling,
        unstable_dt_allowed: scene.allow_unstable_dt,
        steps: outcome.steps,
        wall_s: outcome.wall_s,
        velocity_m_per_s: scene.velocity,
        peak_stress_pa: outcome.peak_stress_pa,
        strain_at_peak: outcome.strain_at_peak,
        final_strain: outcome.final_strain,
        final_damage: outcome.final_damage,
        end_reason: outcome.end_reason,
        laws: outcome.laws,
        scheme: mm.map_or("paper".into(), |m| format!("{:?}", m.scheme).to_lowercase()),
        contact_updates_per_s: outcome.contact_updates_per_s,
        warnings,
    }
}
