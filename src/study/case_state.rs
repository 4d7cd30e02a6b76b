//! What a case's run folder holds and where it stands: the state machine
//! of `gkdem reproduce` (not run, running, in progress, finished, stale,
//! failed), the scene check that binds a folder to its case, and the
//! readers of a folder's curve, summary and study results.

use std::path::Path;

use crate::error::{Error, Result};
use crate::scene;

use super::cases::{Case, Kind, Metric, Quantity, MPA};
use super::sweep::{self, Status};

/// Where a case's run folder stands.
#[derive(Clone, Debug, PartialEq)]
pub enum CaseState {
    /// Nothing run.
    NotRun,
    /// Started: a checkpoint (or a run in progress) up to this strain.
    InProgress {
        /// Strain of the last written sample.
        strain: f64,
        /// For a study: finished variants of all.
        variants: Option<(usize, usize)>,
        /// A checkpoint is here to resume from.
        resumable: bool,
    },
    /// A run is writing into the folder now (that process's id).
    Running {
        /// Its process id.
        pid: String,
        /// Strain of the last written sample.
        strain: f64,
        /// Its `progress.json`: steps/s in this process and seconds left
        /// at that rate, where it has written one.
        pace: Option<(f64, Option<f64>)>,
    },
    /// Run to its end.
    Finished {
        /// Strain at the end.
        strain: f64,
        /// Why it ended.
        reason: String,
    },
    /// The last run failed (its summary says why); running it again starts over.
    Failed(String),
    /// The folder holds a run of another scene (the file or the overrides
    /// changed since): `--fresh` starts it again.
    Stale(String),
}

impl CaseState {
    /// One line for `--list` and the report.
    pub fn text(&self) -> String {
        match self {
            CaseState::NotRun => "not run".into(),
            CaseState::InProgress {
                variants: Some((k, n)),
                ..
            } => format!("in progress: {k} of {n} variants finished"),
            CaseState::InProgress {
                strain, resumable, ..
            } => format!(
                "in progress: at ε = {:.3} %{}",
                strain * 100.0,
                if *resumable {
                    ", resumable"
                } else {
                    " (no checkpoint in this folder)"
                }
            ),
            CaseState::Running { pid, strain, pace } => {
                let pace = match pace {
                    Some((rate, Some(left))) => {
                        format!(", {rate:.0} steps/s, {} left", hms(*left))
                    }
                    Some((rate, None)) => format!(", {rate:.0} steps/s"),
                    None => String::new(),
                };
                format!(
                    "running now (process {pid}), at ε = {:.3} %{pace}",
                    strain * 100.0
                )
            }
            CaseState::Finished { strain, reason } if strain.is_nan() => {
                format!("finished ({reason})")
            }
            CaseState::Finished { strain, reason } => {
                format!("finished at ε = {:.3} % ({reason})", strain * 100.0)
            }
            CaseState::Failed(why) => format!("failed: {why}"),
            CaseState::Stale(why) => format!("stale: {why}"),
        }
    }
}

/// A case's scenes: one for a specimen, one per variant for a study.
/// Loaded once per case and command, so the sizes do not matter.
#[allow(clippy::large_enum_variant)]
pub(crate) enum Loaded {
    Study(super::sweep::Sweep),
    Specimen(scene::Scene),
}

pub(crate) fn load(case: &Case, scenarios: &Path) -> Result<Loaded> {
    let path = scenarios.join(&case.file);
    if !path.is_file() {
        return Err(Error::Usage(format!(
            "case {}: scene file {} not found (give the scenarios folder with --scenarios DIR)",
            case.id,
            path.display()
        )));
    }
    let set: Vec<String> = case.set.iter().map(|s| s.to_string()).collect();
    Ok(match &case.kind {
        Kind::Study(_) => Loaded::Study(sweep::load(&path, &set)?),
        Kind::Specimen(_) => Loaded::Specimen(scene::load(&path, &set)?),
    })
}

/// Whether every key of `want` is in `have` with the same value (`have`
/// may hold more: the defaults a resolved scene writes out).
pub(crate) fn contained(want: &toml::Value, have: &toml::Value) -> bool {
    match (want, have) {
        (toml::Value::Table(w), toml::Value::Table(h)) => w
            .iter()
            .all(|(k, v)| h.get(k).is_some_and(|hv| contained(v, hv))),
        (toml::Value::Array(w), toml::Value::Array(h)) => {
            w.len() == h.len() && w.iter().zip(h).all(|(a, b)| contained(a, b))
        }
        (a, b) => a == b,
    }
}

/// Whether the run in `dir` ran `sc` (its scene.resolved.toml contains the
/// scene's document), or the reason it did not.
pub(crate) fn same_scene(dir: &Path, sc: &scene::Scene) -> std::result::Result<(), String> {
    let path = dir.join("scene.resolved.toml");
    let Ok(text) = std::fs::read_to_string(&path) else {
        return Ok(());
    };
    let have: toml::Value =
        toml::from_str(&text).map_err(|e| format!("{} is not TOML ({e})", path.display()))?;
    if contained(&sc.document, &have)
        || shorter_end(dir, sc).is_some()
        || ended_short_of_either_end(dir, &have, sc)
    {
        Ok(())
    } else {
        Err(format!(
            "{} ran another scene than {} with the case's overrides",
            dir.display(),
            sc.source.display()
        ))
    }
}

/// `time.end_strain` of a scene document.
pub(crate) fn end_strain_of(doc: &toml::Value) -> Option<f64> {
    let v = doc.get("time")?.get("end_strain")?;
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

/// Whether a run that ended for `reason` stopped before its end strain
/// (interrupted, or a step budget) or at it: such a run goes on when the
/// end is moved; one that ended by the post-peak drop or instability is at
/// its end.
pub(crate) fn ended_at_or_before_its_end_strain(reason: &str) -> bool {
    stopped_early(reason) || reason.starts_with("reached time.end_strain")
}

/// Whether a run that ended for `reason` was stopped before its end.
pub(crate) fn stopped_early(reason: &str) -> bool {
    reason.starts_with("interrupted") || reason.starts_with("stopped after")
}

/// `(ran_to, case_end)`: the end strain the run in `dir` had and the
/// case's, when the run is the case's scene `sc` with a smaller
/// `time.end_strain` (the case's end was raised since): such a run is the
/// case's, not yet at its end, and resumes to the new end.
pub(crate) fn shorter_end(dir: &Path, sc: &scene::Scene) -> Option<(f64, f64)> {
    let text = std::fs::read_to_string(dir.join("scene.resolved.toml")).ok()?;
    let have: toml::Value = toml::from_str(&text).ok()?;
    let (ran_to, case_end) = (end_strain_of(&have)?, end_strain_of(&sc.document)?);
    if ran_to.partial_cmp(&case_end) != Some(std::cmp::Ordering::Less) {
        return None;
    }
    if let Ok(t) = std::fs::read_to_string(dir.join("summary.json")) {
        let summary: serde_json::Value = serde_json::from_str(&t).ok()?;
        if !summary["end_reason"]
            .as_str()
            .is_some_and(ended_at_or_before_its_end_strain)
        {
            return None;
        }
    }
    same_but_end_strain(&have, sc).then_some((ran_to, case_end))
}

/// Whether the resolved scene `have` is the case's scene `sc` but for
/// `time.end_strain`.
pub(crate) fn same_but_end_strain(have: &toml::Value, sc: &scene::Scene) -> bool {
    let mut want = sc.document.clone();
    let (Some(have_end), Some(time)) = (
        have.get("time").and_then(|t| t.get("end_strain")),
        want.get_mut("time").and_then(|t| t.as_table_mut()),
    ) else {
        return false;
    };
    time.insert("end_strain".into(), have_end.clone());
    contained(&want, have)
}

/// Whether the run in `dir` (resolved scene `have`) is the case's scene
/// `sc` but for `time.end_strain`, and ended by the post-peak drop at a
/// strain short of the case's end strain: the end strain never acted, the
/// case would have run the same steps, so the run is the case's and at its
/// end (not stale) whichever way the end strain moved.
pub(crate) fn ended_short_of_either_end(dir: &Path, have: &toml::Value, sc: &scene::Scene) -> bool {
    let Some(case_end) = end_strain_of(&sc.document) else {
        return false;
    };
    let Some(summary) = std::fs::read_to_string(dir.join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
    else {
        return false;
    };
    let dropped = summary["end_reason"]
        .as_str()
        .is_some_and(|r| r.starts_with(crate::run::specimen::POST_PEAK_DROP));
    let short = summary["final_strain"]
        .as_f64()
        .is_some_and(|e| e < case_end);
    dropped && short && same_but_end_strain(have, sc)
}

/// The marker of a published case folder whose run ended at an earlier,
/// smaller end strain than the case's today (its text says both): shown as
/// not finished, its end-of-test figures not compared.
pub(crate) const SHORT_MARKER: &str = "short.txt";

/// The fraction of its peak below which a curve is past its peak (the
/// stop of [`TO_THE_PEAK`]).
pub(crate) const PAST_THE_PEAK: f64 = 0.8;

/// Whether a run folder's curve has fallen below [`PAST_THE_PEAK`] of its
/// highest stress since it (the peak is behind it, though the run may go on).
pub(crate) fn past_its_peak(dir: &Path) -> bool {
    let rows = read_rows(dir);
    let peak = rows.iter().map(|r| r.stress_gross_pa).fold(0.0, f64::max);
    rows.last()
        .is_some_and(|r| peak > 0.0 && r.stress_gross_pa < PAST_THE_PEAK * peak)
}

/// A peak metric of the sampled curve `rows` (the highest gross stress
/// sample; `None` for any other metric or an empty curve).
pub(crate) fn sampled_peak(m: &Metric, rows: &[Row]) -> Option<f64> {
    let peak = rows
        .iter()
        .max_by(|a, b| a.stress_gross_pa.total_cmp(&b.stress_gross_pa))?;
    match m {
        Metric::PeakGross => Some(peak.stress_gross_pa / MPA),
        Metric::PeakNet => Some(peak.stress_net_pa / MPA),
        Metric::StrainAtPeak => Some(peak.strain * 100.0),
        _ => None,
    }
}

/// The last sample's strain in a run folder's stress_strain.csv.
pub(crate) fn last_strain(dir: &Path) -> f64 {
    read_rows(dir).last().map_or(0.0, |r| r.strain)
}

/// Steps/s and seconds left from a running case's `progress.json`.
pub(crate) fn pace_of(dir: &Path) -> Option<(f64, Option<f64>)> {
    let t = std::fs::read_to_string(dir.join(crate::run::PROGRESS_FILE)).ok()?;
    let v: serde_json::Value = serde_json::from_str(&t).ok()?;
    let rate = v["steps_per_s"]
        .as_f64()
        .filter(|r| r.is_finite() && *r > 0.0)?;
    Some((rate, v["seconds_left"].as_f64().filter(|s| s.is_finite())))
}

pub(crate) fn summary_of(dir: &Path) -> Option<serde_json::Value> {
    if marked_stale(dir).is_some() {
        return None;
    }
    let t = std::fs::read_to_string(dir.join("summary.json")).ok()?;
    serde_json::from_str(&t).ok()
}

pub(crate) fn specimen_state(dir: &Path, sc: &scene::Scene) -> CaseState {
    if !dir.join("scene.resolved.toml").is_file() {
        return CaseState::NotRun;
    }
    if let Err(why) = same_scene(dir, sc) {
        return CaseState::Stale(why);
    }
    if let Some(pid) = crate::io::held_by(dir) {
        return CaseState::Running {
            pid,
            strain: last_strain(dir),
            pace: pace_of(dir),
        };
    }
    let summary = summary_of(dir);
    let reason = summary
        .as_ref()
        .and_then(|s| s["end_reason"].as_str().map(str::to_string))
        .unwrap_or_default();
    match sweep::status(dir) {
        Status::Finished if shorter_end(dir, sc).is_some() => CaseState::InProgress {
            strain: last_strain(dir),
            variants: None,
            resumable: dir.join("checkpoint.bin").is_file(),
        },
        Status::Finished => CaseState::Finished {
            strain: summary
                .as_ref()
                .and_then(|s| s["final_strain"].as_f64())
                .unwrap_or_else(|| last_strain(dir)),
            reason,
        },
        Status::Resumable => CaseState::InProgress {
            strain: last_strain(dir),
            variants: None,
            resumable: true,
        },
        Status::Fresh if reason.starts_with("unstable") => CaseState::Failed(reason),
        // Started, no checkpoint yet: running now, or killed before its
        // first one (it starts over).
        Status::Fresh => CaseState::InProgress {
            strain: last_strain(dir),
            variants: None,
            resumable: false,
        },
    }
}

pub(crate) fn study_state(dir: &Path, sw: &super::sweep::Sweep) -> CaseState {
    let mut finished = 0;
    let mut started = false;
    for (v, sc) in &sw.variants {
        let vdir = dir.join(&v.name);
        if let Err(why) = same_scene(&vdir, sc) {
            return CaseState::Stale(why);
        }
        started |= vdir.join("scene.resolved.toml").is_file();
        if sweep::status(&vdir) == Status::Finished {
            finished += 1;
        }
    }
    let n = sw.variants.len();
    if finished == n {
        CaseState::Finished {
            strain: f64::NAN,
            reason: format!("{n} variants"),
        }
    } else if started {
        CaseState::InProgress {
            strain: f64::NAN,
            variants: Some((finished, n)),
            resumable: true,
        }
    } else {
        CaseState::NotRun
    }
}

/// One row of a specimen run's stress_strain.csv (the columns the report uses).
#[derive(Clone, Debug, Default, serde::Deserialize)]
pub(crate) struct Row {
    pub(crate) step: u64,
    pub(crate) strain: f64,
    pub(crate) stress_gross_pa: f64,
    #[serde(default)]
    pub(crate) stress_net_pa: f64,
    #[serde(default)]
    pub(crate) damage_aggregate_aggregate: f64,
    #[serde(default)]
    pub(crate) damage_aggregate_mastic: f64,
    #[serde(default)]
    pub(crate) damage_mastic_mastic: f64,
    #[serde(default)]
    pub(crate) damage_all: f64,
    #[serde(default)]
    pub(crate) damage_notch_zone: f64,
    #[serde(default)]
    pub(crate) damaged_over_075: u64,
    #[serde(default)]
    pub(crate) broken: u64,
}

pub(crate) fn read_rows(dir: &Path) -> Vec<Row> {
    if marked_stale(dir).is_some() {
        return Vec::new();
    }
    let Ok(mut r) = csv::Reader::from_path(dir.join("stress_strain.csv")) else {
        return Vec::new();
    };
    r.deserialize().flatten().collect()
}

/// One two-particle variant's measured quantities.
#[derive(Clone, Debug)]
pub struct VariantResult {
    /// Its label.
    pub label: String,
    /// Its panel.
    pub panel: String,
    /// Peak stress, Pa.
    pub peak: f64,
    /// Strain at the end.
    pub failure_strain: f64,
    /// Strain from the peak to half the peak after it.
    pub softening: f64,
}

impl VariantResult {
    pub(crate) fn get(&self, q: Quantity) -> f64 {
        match q {
            Quantity::Peak => self.peak,
            Quantity::FailureStrain => self.failure_strain,
            Quantity::Softening => self.softening,
        }
    }
}

/// The variants of a published (or run) study folder, in file order, from
/// its `results.csv` (peaks, failure strains and softening strains).
pub fn study_results(dir: &Path) -> Vec<VariantResult> {
    let Ok(mut r) = csv::Reader::from_path(dir.join("results.csv")) else {
        return Vec::new();
    };
    let Ok(h) = r.headers().cloned() else {
        return Vec::new();
    };
    let col = |n: &str| h.iter().position(|x| x == n);
    let (Some(l), Some(pk), Some(fs), Some(so)) = (
        col("label"),
        col("peak_stress_pa"),
        col("final_strain"),
        col("softening_strain"),
    ) else {
        return Vec::new();
    };
    let panel = col("panel");
    let num = |rec: &csv::StringRecord, i: usize| {
        rec.get(i).and_then(|x| x.parse().ok()).unwrap_or(f64::NAN)
    };
    r.records()
        .flatten()
        .map(|rec| VariantResult {
            label: rec.get(l).unwrap_or_default().to_string(),
            panel: panel
                .and_then(|i| rec.get(i))
                .unwrap_or_default()
                .to_string(),
            peak: num(&rec, pk),
            failure_strain: num(&rec, fs),
            softening: num(&rec, so),
        })
        .collect()
}

/// The state of a published case folder (no scene check: the folder is a copy).
pub(crate) fn published_state(case: &Case, dir: &Path) -> CaseState {
    match &case.kind {
        Kind::Study(_) => {
            let results = study_results(dir);
            if results.is_empty() {
                CaseState::NotRun
            } else {
                CaseState::Finished {
                    strain: f64::NAN,
                    reason: format!("{} variants", results.len()),
                }
            }
        }
        Kind::Specimen(_) => match summary_of(dir) {
            // summary_of reads nothing of a stale folder.
            _ if let Some(why) = marked_stale(dir) => CaseState::Stale(why),
            None if dir.join("stress_strain.csv").is_file() => CaseState::InProgress {
                strain: last_strain(dir),
                variants: None,
                resumable: false,
            },
            None => CaseState::NotRun,
            Some(s) => {
                let reason = s["end_reason"].as_str().unwrap_or_default().to_string();
                let strain = s["final_strain"].as_f64().unwrap_or(f64::NAN);
                if stopped_early(&reason) || dir.join(SHORT_MARKER).is_file() {
                    CaseState::InProgress {
                        strain,
                        variants: None,
                        resumable: false,
                    }
                } else if reason.starts_with("unstable") {
                    CaseState::Failed(reason)
                } else {
                    CaseState::Finished { strain, reason }
                }
            }
        },
    }
}

/// The marker of a published case folder that holds a run of another
/// scene than the case's today (its text says why); the report shows such
/// a case as stale and reads none of its figures. A new publish removes it.
pub(crate) const STALE_MARKER: &str = "stale.txt";

/// Whether a published case folder is marked stale.
pub(crate) fn marked_stale(dir: &Path) -> Option<String> {
    std::fs::read_to_string(dir.join(STALE_MARKER)).ok()
}

pub(crate) fn hms(s: f64) -> String {
    let s = s.max(0.0).round() as u64;
    if s >= 3600 {
        format!("{} h {:02} min", s / 3600, (s % 3600) / 60)
    } else if s >= 60 {
        format!("{} min {:02} s", s / 60, s % 60)
    } else {
        format!("{s} s")
    }
}
