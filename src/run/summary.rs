//! One `summary.json` builder for both scene kinds: the keys every run
//! reports, from the scene, the device and the outcome.

use std::time::SystemTime;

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
    /// When this process started the run.
    pub started: SystemTime,
    /// The `--set` overrides, as given.
    pub overrides: Vec<String>,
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
        gkdem_version: env!("CARGO_PKG_VERSION").into(),
        source_commit: env!("GKDEM_COMMIT").into(),
        command_line: super::embed::command_line(),
        overrides: outcome.overrides,
        host: host_name(),
        threads: rayon::current_num_threads(),
        started_utc: rfc3339(outcome.started),
        finished_utc: rfc3339(SystemTime::now()),
        temperature_k: scene.temperature_k,
        materials: scene.contacts.materials(),
        at_temperature: scene.contacts.at_temperature(),
    }
}

/// The machine's name (Linux; "unknown" elsewhere).
fn host_name() -> String {
    ["/proc/sys/kernel/hostname", "/etc/hostname"]
        .iter()
        .find_map(|p| std::fs::read_to_string(p).ok())
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "unknown".into())
}

/// `t` as `YYYY-MM-DDTHH:MM:SSZ`.
pub fn rfc3339(t: SystemTime) -> String {
    let secs = t
        .duration_since(SystemTime::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs()) as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        (rem / 60) % 60,
        rem % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn rfc3339_of_known_instants() {
        let at = |s: u64| rfc3339(SystemTime::UNIX_EPOCH + Duration::from_secs(s));
        assert_eq!(at(0), "1970-01-01T00:00:00Z");
        assert_eq!(at(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(at(1_798_761_599), "2026-12-31T23:59:59Z");
    }
}
