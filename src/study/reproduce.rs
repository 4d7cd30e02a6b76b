//! `gkdem reproduce`: the paper's cases (Câmara et al. 2024) run to their
//! ends, each in its own folder `<out>/<case>/` (a long case resumes from
//! its last checkpoint), and then `RESULTS.md`: for every case the paper's
//! figure or number next to gkdem's, with the plots, the settings and the
//! run time.
//!
//! A case is a shipped scene (or a figure study) with fixed overrides: the
//! two-particle figures 6–12, the reduced and full mastic, the mixture
//! Cases 1–4 and the fine-tuned 1a/4a/4b, the other area reading (issue 13,
//! item 4) and the packing scatter (item 6). `--publish DIR` copies each
//! case's small outputs (summary, curve, plots) into `DIR/results/<case>/`
//! and writes `DIR/RESULTS.md` from everything published there, so results
//! gathered over several sessions add up; a hand-written `notes.md` beside
//! them (the measured explanation of a difference) is put into the report
//! and never overwritten.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::sweep::{self, Status};
use crate::error::{Error, Result};
use crate::output::plot::{self, Curve, Panel};
use crate::run::{self, Backend, RunOptions, Sample};
use crate::scene;

const MPA: f64 = 1e6;

pub use super::cases::{
    case, cases, Case, Compare, Kind, Metric, PaperValue, Quantity, Relation, Trend,
};

/// The checkpoint interval of a case run when none is given, steps: about
/// 2.5 minutes of the reduced mastic on two cores, so an interrupted case
/// loses little and a checkpoint (≈ 10 MB) is not written too often.
pub const DEFAULT_CHECKPOINT_EVERY: u64 = 100_000;

/// The scatter groups: (group, the case at the paper's settings that seed 1
/// is checked against). Their runs use 4Δt with 16× mass (Δt/Δt_c as at the
/// paper's Δt) so five seeds fit in a session; seed 1 against the paper
/// settings' run measures what that costs.
pub const SCATTER: &[(&str, &str)] = &[
    ("scatter_brittle", "reduced_gk_brittle"),
    ("scatter_bilinear", "reduced_gk_bilinear"),
    ("scatter_case4", "case4"),
];

/// Look up cases by id or group name (`all` for every case): in the order
/// given, a group's cases in registry order, each case once; none given is
/// every case in registry order. An unknown name is a usage error listing
/// the names.
pub fn select(names: &[String]) -> Result<Vec<&'static Case>> {
    if names.is_empty() {
        return Ok(cases().iter().collect());
    }
    let mut chosen: Vec<&'static Case> = Vec::new();
    for n in names {
        let matching: Vec<&'static Case> = cases()
            .iter()
            .filter(|c| n == "all" || c.id == *n || c.group == *n)
            .collect();
        if matching.is_empty() {
            let mut groups: Vec<&str> = cases().iter().map(|c| c.group.as_str()).collect();
            groups.dedup();
            return Err(Error::Usage(format!(
                "unknown case `{n}`: the cases are {}; the groups {} and `all` (see `gkdem reproduce --list`)",
                cases().iter().map(|c| c.id.as_str()).collect::<Vec<_>>().join(", "),
                groups.join(", ")
            )));
        }
        for c in matching {
            if !chosen.iter().any(|x| x.id == c.id) {
                chosen.push(c);
            }
        }
    }
    Ok(chosen)
}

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

/// How `gkdem reproduce` runs.
#[derive(Clone, Debug)]
pub struct ReproduceOptions {
    /// The scenarios folder (holding `paper/`).
    pub scenarios: PathBuf,
    /// The run folders' parent (`out/reproduce` by default).
    pub out: PathBuf,
    /// Where to publish the report and the cases' small outputs.
    pub publish: Option<PathBuf>,
    /// Backend of every run.
    pub backend: Backend,
    /// GPU precision.
    pub precision: crate::gpu::Precision,
    /// Checkpoint interval of specimen runs, steps.
    pub checkpoint_every: u64,
    /// Start the chosen cases over, whatever their state (their run
    /// folders are deleted first); without it a stale or failed case is refused.
    pub fresh: bool,
    /// No progress bars.
    pub quiet: bool,
}

/// A case's scenes: one for a specimen, one per variant for a study.
/// Loaded once per case and command, so the sizes do not matter.
#[allow(clippy::large_enum_variant)]
enum Loaded {
    Study(super::sweep::Sweep),
    Specimen(scene::Scene),
}

fn load(case: &Case, scenarios: &Path) -> Result<Loaded> {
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
fn contained(want: &toml::Value, have: &toml::Value) -> bool {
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
fn same_scene(dir: &Path, sc: &scene::Scene) -> std::result::Result<(), String> {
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
fn end_strain_of(doc: &toml::Value) -> Option<f64> {
    let v = doc.get("time")?.get("end_strain")?;
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

/// Whether a run that ended for `reason` stopped before its end strain
/// (interrupted, or a step budget) or at it: such a run goes on when the
/// end is moved; one that ended by the post-peak drop or instability is at
/// its end.
fn ended_at_or_before_its_end_strain(reason: &str) -> bool {
    stopped_early(reason) || reason.starts_with("reached time.end_strain")
}

/// Whether a run that ended for `reason` was stopped before its end.
fn stopped_early(reason: &str) -> bool {
    reason.starts_with("interrupted") || reason.starts_with("stopped after")
}

/// `(ran_to, case_end)`: the end strain the run in `dir` had and the
/// case's, when the run is the case's scene `sc` with a smaller
/// `time.end_strain` (the case's end was raised since): such a run is the
/// case's, not yet at its end, and resumes to the new end.
fn shorter_end(dir: &Path, sc: &scene::Scene) -> Option<(f64, f64)> {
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
fn same_but_end_strain(have: &toml::Value, sc: &scene::Scene) -> bool {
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
fn ended_short_of_either_end(dir: &Path, have: &toml::Value, sc: &scene::Scene) -> bool {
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
const SHORT_MARKER: &str = "short.txt";

/// The fraction of its peak below which a curve is past its peak (the
/// stop of [`TO_THE_PEAK`]).
const PAST_THE_PEAK: f64 = 0.8;

/// Whether a run folder's curve has fallen below [`PAST_THE_PEAK`] of its
/// highest stress since it (the peak is behind it, though the run may go on).
fn past_its_peak(dir: &Path) -> bool {
    let rows = read_rows(dir);
    let peak = rows.iter().map(|r| r.stress_gross_pa).fold(0.0, f64::max);
    rows.last()
        .is_some_and(|r| peak > 0.0 && r.stress_gross_pa < PAST_THE_PEAK * peak)
}

/// A peak metric of the sampled curve `rows` (the highest gross stress
/// sample; `None` for any other metric or an empty curve).
fn sampled_peak(m: &Metric, rows: &[Row]) -> Option<f64> {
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
fn last_strain(dir: &Path) -> f64 {
    read_rows(dir).last().map_or(0.0, |r| r.strain)
}

/// Steps/s and seconds left from a running case's `progress.json`.
fn pace_of(dir: &Path) -> Option<(f64, Option<f64>)> {
    let t = std::fs::read_to_string(dir.join(crate::run::PROGRESS_FILE)).ok()?;
    let v: serde_json::Value = serde_json::from_str(&t).ok()?;
    let rate = v["steps_per_s"]
        .as_f64()
        .filter(|r| r.is_finite() && *r > 0.0)?;
    Some((rate, v["seconds_left"].as_f64().filter(|s| s.is_finite())))
}

fn summary_of(dir: &Path) -> Option<serde_json::Value> {
    if marked_stale(dir).is_some() {
        return None;
    }
    let t = std::fs::read_to_string(dir.join("summary.json")).ok()?;
    serde_json::from_str(&t).ok()
}

fn specimen_state(dir: &Path, sc: &scene::Scene) -> CaseState {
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

fn study_state(dir: &Path, sw: &super::sweep::Sweep) -> CaseState {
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

/// Where `case` stands in `out/<case>/`.
pub fn state(case: &Case, opts: &ReproduceOptions) -> Result<CaseState> {
    let dir = opts.out.join(&case.id);
    Ok(match load(case, &opts.scenarios)? {
        Loaded::Study(sw) => study_state(&dir, &sw),
        Loaded::Specimen(sc) => specimen_state(&dir, &sc),
    })
}

/// The estimated steps to a specimen case's end strain and its contact
/// updates (an upper bound: the post-peak stop may end it sooner); `None`
/// for a study (seconds).
pub fn cost(case: &Case, opts: &ReproduceOptions) -> Result<Option<(f64, f64)>> {
    Ok(match load(case, &opts.scenarios)? {
        Loaded::Study(_) => None,
        Loaded::Specimen(sc) => {
            let e = run::budget::estimate(&sc);
            Some((e.steps, e.steps * e.contacts))
        }
    })
}

/// Run (or resume, or skip when finished) one case into `out/<case>/`.
/// Returns what was done.
pub fn run_case(case: &Case, opts: &ReproduceOptions) -> Result<&'static str> {
    let dir = opts.out.join(&case.id);
    let loaded = load(case, &opts.scenarios)?;
    let st = match &loaded {
        Loaded::Study(sw) => study_state(&dir, sw),
        Loaded::Specimen(sc) => specimen_state(&dir, sc),
    };
    let restart = match &st {
        CaseState::NotRun => false,
        _ if opts.fresh && !matches!(st, CaseState::Running { .. }) => true,
        CaseState::Finished { .. } => {
            // A study's table is re-collected: cheap, and current.
            if matches!(loaded, Loaded::Study(_)) {
                sweep::collect(&dir)?;
            }
            return Ok("finished before: skipped");
        }
        CaseState::Running { pid, .. } => {
            return Err(Error::Usage(format!(
                "case {}: process {pid} is running it now in {}",
                case.id,
                dir.display()
            )))
        }
        CaseState::Stale(why) | CaseState::Failed(why) if !opts.fresh => {
            return Err(Error::Usage(format!(
                "case {}: {why}; run it again from the start with `gkdem reproduce {} --fresh`",
                case.id, case.id
            )))
        }
        _ => false,
    };
    if restart {
        std::fs::remove_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
    }
    match loaded {
        Loaded::Study(sw) => {
            let sopts = sweep::SweepOptions {
                backend: opts.backend,
                precision: opts.precision,
                quiet: true,
                ..Default::default()
            };
            sweep::run_local(&sw, Some(&dir), &sopts)?;
            Ok("ran")
        }
        Loaded::Specimen(sc) => {
            let ropts = RunOptions {
                backend: opts.backend,
                precision: opts.precision,
                out_dir: Some(dir.clone()),
                quiet: opts.quiet,
                checkpoint_every: Some(opts.checkpoint_every),
                scene_toml: scene::to_document(&sc.source.display().to_string(), &sc.document)?,
                overrides: case.set.iter().map(|s| s.to_string()).collect(),
                ..Default::default()
            };
            if let Some((_, case_end)) = shorter_end(&dir, &sc) {
                // Finished at an earlier end strain: on to the case's end.
                let set = [format!("time.end_strain={case_end}")];
                run::resume_with(&dir, &ropts, None, &set)?;
                Ok("resumed to the case's new end strain")
            } else if sweep::status(&dir) == Status::Resumable {
                run::resume(&dir, &ropts, None)?;
                Ok("resumed")
            } else {
                run::run_scene(&sc, &ropts)?;
                Ok("ran")
            }
        }
    }
}

/// The files of a case folder worth publishing (small; the checkpoint,
/// VTK and MCAP stay in the run folder).
const PUBLISHED: [&str; 9] = [
    "summary.json",
    "stress_strain.csv",
    "stress_strain.png",
    "damage_map.png",
    "scene.resolved.toml",
    "results.csv",
    "sweep.json",
    "overlay.png",
    "results.md",
];

/// A study publishes its collected table and overlay, not its variants'
/// folders (results.csv carries every measure the report uses).
fn copy_published(from: &Path, to: &Path) -> Result<()> {
    crate::io::create_dir(to)?;
    let marker = to.join(STALE_MARKER);
    if marker.is_file() {
        std::fs::remove_file(&marker).map_err(|e| Error::io(&marker, e))?;
    }
    for f in PUBLISHED {
        let (src, dst) = (from.join(f), to.join(f));
        if src.is_file() {
            let bytes = std::fs::read(&src).map_err(|e| Error::io(&src, e))?;
            crate::io::write_atomic(&dst, &bytes)?;
        } else if dst.is_file() {
            // An output of an earlier run that this one has not written
            // (a rerun in progress has no summary yet): never mix the two.
            std::fs::remove_file(&dst).map_err(|e| Error::io(&dst, e))?;
        }
    }
    Ok(())
}

/// Whether the published run in `to` is further along than the unfinished
/// run in `from` (`here` its state): a rerun of a case started over (its
/// checkpoint lost, or `--fresh`) must not replace a result that reached
/// further until it has passed it. A finished run here always replaces; a
/// stale published run never holds its place. Both are measured by the
/// last sample of their curves (a summary's final strain is a few steps
/// past it, so the same run would read as further along).
fn published_is_further(
    here: &CaseState,
    there: &CaseState,
    from: &Path,
    to: &Path,
) -> Option<(f64, f64)> {
    let unfinished_here = matches!(
        here,
        CaseState::InProgress { .. } | CaseState::Running { .. }
    );
    let counts_there = matches!(
        there,
        CaseState::InProgress { .. } | CaseState::Finished { .. }
    );
    if !unfinished_here || !counts_there {
        return None;
    }
    let (at_here, at_there) = (last_strain(from), last_strain(to));
    (at_there.is_finite() && at_there > at_here).then_some((at_here, at_there))
}

/// Copy `case`'s small outputs from its run folder into
/// `publish/results/<case>/`, unless the published run is further along
/// than an unfinished one here ([`published_is_further`]); then it returns
/// why it kept that one.
pub fn publish_case(
    case: &Case,
    opts: &ReproduceOptions,
    publish: &Path,
) -> Result<Option<String>> {
    let from = opts.out.join(&case.id);
    if !from.join("scene.resolved.toml").is_file() && !from.join("sweep.json").is_file() {
        return Ok(None);
    }
    // A run of another scene is never published as this case.
    let here = state(case, opts)?;
    if matches!(here, CaseState::Stale(_)) {
        return Ok(None);
    }
    let to = publish.join("results").join(&case.id);
    let further = match &case.kind {
        Kind::Specimen(_) => published_is_further(&here, &published_state(case, &to), &from, &to),
        Kind::Study(_) => None,
    };
    if let Some((at_here, at_there)) = further {
        return Ok(Some(format!(
            "kept the published run (at ε = {:.3} %): the run here is at ε = {:.3} % and unfinished; \
             it replaces the published one once it has passed it (or remove {} to publish it now)",
            at_there * 100.0,
            at_here * 100.0,
            to.display()
        )));
    }
    copy_published(&from, &to)?;
    Ok(None)
}

/// One row of a specimen run's stress_strain.csv (the columns the report uses).
#[derive(Clone, Debug, Default, serde::Deserialize)]
struct Row {
    step: u64,
    strain: f64,
    stress_gross_pa: f64,
    #[serde(default)]
    stress_net_pa: f64,
    #[serde(default)]
    damage_aggregate_aggregate: f64,
    #[serde(default)]
    damage_aggregate_mastic: f64,
    #[serde(default)]
    damage_mastic_mastic: f64,
    #[serde(default)]
    damage_all: f64,
    #[serde(default)]
    damage_notch_zone: f64,
    #[serde(default)]
    damaged_over_075: u64,
    #[serde(default)]
    broken: u64,
}

fn read_rows(dir: &Path) -> Vec<Row> {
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
    fn get(&self, q: Quantity) -> f64 {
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

/// A trend's values across its panel and whether it holds.
pub fn trend_result(t: &Trend, results: &[VariantResult]) -> (Vec<f64>, bool) {
    let values: Vec<f64> = results
        .iter()
        .filter(|r| {
            r.panel == t.panel && (t.only.is_empty() || t.only.iter().any(|o| o == &r.label))
        })
        .map(|r| r.get(t.quantity))
        .collect();
    let holds = t.relation.holds(&values);
    (values, holds)
}

/// A metric of a published specimen case, in its unit; `root` holds the
/// other cases (for [`Metric::PeakAgainst`]).
fn metric_value(m: &Metric, dir: &Path, root: &Path) -> Option<f64> {
    let m = m.clone();
    let rows = read_rows(dir);
    let Some(s) = summary_of(dir) else {
        // A run under way writes its summary at its end: until then its
        // peak is the sampled curve's (compared once past it).
        return sampled_peak(&m, &rows);
    };
    let last = rows.last();
    let tally = |ty: usize| crate::dem::TALLY_NAMES[ty];
    Some(match m {
        Metric::PeakGross => s["peak_stress_pa"].as_f64()? / MPA,
        Metric::PeakNet => s["peak_stress_net_pa"].as_f64()? / MPA,
        Metric::StrainAtPeak => s["strain_at_peak"].as_f64()? * 100.0,
        Metric::BrokenAtEnd => last?.broken as f64,
        Metric::Over075AtEnd => last?.damaged_over_075 as f64,
        Metric::Over075AtEndPct => {
            let capable = s["table10_whole"]["all"]["contacts"].as_f64()?;
            100.0 * last?.damaged_over_075 as f64 / capable
        }
        Metric::Over075AtPeakPct => {
            let peak_step = s["peak_step"].as_u64()?;
            let near = rows.iter().min_by_key(|r| r.step.abs_diff(peak_step))?;
            let capable = s["table10_whole"]["all"]["contacts"].as_f64()?;
            100.0 * near.damaged_over_075 as f64 / capable
        }
        Metric::DamageAtEndPct(ty) => {
            let r = last?;
            100.0
                * match ty {
                    0 => r.damage_aggregate_aggregate,
                    1 => r.damage_aggregate_mastic,
                    2 => r.damage_mastic_mastic,
                    _ => r.damage_all,
                }
        }
        Metric::NotchZoneDamageAtEndPct => 100.0 * last?.damage_notch_zone,
        Metric::Table10 { ty, notch, broken } => {
            let table = if notch {
                "table10_notch_zone"
            } else {
                "table10_whole"
            };
            let key = if broken { "broken" } else { "damaged_over_075" };
            s[table][tally(ty)][key].as_f64()?
        }
        Metric::PeakAgainst(other) => {
            let o = summary_of(&root.join(other))?;
            let mine = s["peak_stress_pa"].as_f64()?;
            let theirs = o["peak_stress_pa"].as_f64()?;
            100.0 * (mine - theirs) / theirs
        }
    })
}

fn metric_name(m: &Metric) -> String {
    let m = m.clone();
    let ty = |t: usize| crate::dem::TALLY_NAMES[t].replace('_', "–");
    match m {
        Metric::PeakGross => "peak stress, gross section (MPa)".into(),
        Metric::PeakNet => "peak stress, net section (MPa)".into(),
        Metric::StrainAtPeak => "strain at the peak (%)".into(),
        Metric::BrokenAtEnd => "broken contacts at the end".into(),
        Metric::Over075AtEnd => "contacts with D > 0.75 at the end".into(),
        Metric::Over075AtPeakPct => "contacts with D > 0.75 at the peak (%)".into(),
        Metric::Over075AtEndPct => "contacts with D > 0.75 at the end (%)".into(),
        Metric::DamageAtEndPct(t) => format!("{} damage at the end (%)", ty(t)),
        Metric::NotchZoneDamageAtEndPct => "notch-zone damage at the end (%)".into(),
        Metric::Table10 {
            ty: t,
            notch,
            broken,
        } => format!(
            "{} contacts {}, {}",
            ty(t),
            if broken {
                "with D = 1"
            } else {
                "with D > 0.75"
            },
            if notch {
                "notch zone"
            } else {
                "whole specimen"
            }
        ),
        Metric::PeakAgainst(o) => format!("gross peak against {o} (%)"),
    }
}

impl Metric {
    /// A value of this metric as a table shows it: a count as a whole
    /// number at any size ("4", not "4.000"), anything else by [`shown`].
    fn shown(&self, v: f64) -> String {
        let count = matches!(
            self,
            Metric::BrokenAtEnd | Metric::Over075AtEnd | Metric::Table10 { .. }
        );
        if count && v.fract() == 0.0 {
            format!("{v:.0}")
        } else {
            shown(v)
        }
    }
}

fn shown(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() >= 10.0 {
        format!("{v:.0}")
    } else {
        format!("{v:.3}")
    }
}

/// The paper value, gkdem's, and the difference (with `**` past 10 %).
fn compare_cells(c: &Compare, v: Option<f64>) -> (String, String, String) {
    let Some(v) = v else {
        return (paper_text(&c.paper), "—".into(), String::new());
    };
    let diff = match c.paper {
        PaperValue::Number(p) if p != 0.0 => {
            let d = 100.0 * (v - p) / p;
            let s = format!("{d:+.1} %");
            if d.abs() > 10.0 {
                format!("**{s}**")
            } else {
                s
            }
        }
        PaperValue::Range(lo, hi) => {
            if (lo..=hi).contains(&v) {
                "inside".into()
            } else {
                let d = if v < lo { v - lo } else { v - hi };
                format!("**{d:+.3} outside**")
            }
        }
        _ => "read from the figure".into(),
    };
    (paper_text(&c.paper), c.metric.shown(v), diff)
}

fn paper_text(p: &PaperValue) -> String {
    match p {
        PaperValue::Number(x) => shown(*x),
        PaperValue::Range(lo, hi) => format!("{} to {}", shown(*lo), shown(*hi)),
        PaperValue::Figure(f) => f.to_string(),
    }
}

/// Path of `target` relative to the folder `base` (both under one root).
fn rel(base: &Path, target: &Path) -> String {
    let b: Vec<_> = base.components().collect();
    let t: Vec<_> = target.components().collect();
    let common = b.iter().zip(&t).take_while(|(x, y)| x == y).count();
    let mut p = PathBuf::new();
    for _ in common..b.len() {
        p.push("..");
    }
    for c in &t[common..] {
        p.push(c);
    }
    p.display().to_string()
}

fn hms(s: f64) -> String {
    let s = s.max(0.0).round() as u64;
    if s >= 3600 {
        format!("{} h {:02} min", s / 3600, (s % 3600) / 60)
    } else if s >= 60 {
        format!("{} min {:02} s", s / 60, s % 60)
    } else {
        format!("{s} s")
    }
}

/// The state of a published case folder (no scene check: the folder is a copy).
fn published_state(case: &Case, dir: &Path) -> CaseState {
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

/// Figures drawn from several cases, in the paper's layout: (file stem,
/// title, panels of (panel title, cases)).
type Layout = (
    &'static str,
    &'static str,
    &'static [(&'static str, &'static [&'static str])],
);

const LAYOUTS: &[Layout] = &[
    (
        "fig15",
        "Figure 15: reduced mastic, stress (solid) and damage (dashed)",
        &[
            ("(a) GK-Brittle", &["reduced_gk_brittle"]),
            (
                "(b) GK-Bilinear",
                &["reduced_gk_bilinear", "reduced_gk_bilinear_fast"],
            ),
        ],
    ),
    (
        "fig18",
        "Figure 18: full against reduced mastic",
        &[
            (
                "(a) GK-Brittle",
                &[
                    "reduced_gk_brittle",
                    "full_gk_brittle",
                    "full_gk_brittle_fast",
                ],
            ),
            (
                "(b) GK-Bilinear",
                &[
                    "reduced_gk_bilinear",
                    "full_gk_bilinear",
                    "full_gk_bilinear_16dt",
                ],
            ),
        ],
    ),
    (
        "fig20",
        "Figure 20: asphalt mixture",
        &[
            ("(a) GK-Brittle", &["case1", "case1_fast", "case2"]),
            (
                "(b) GK-Bilinear",
                &["case3", "case4", "case4_fast", "case4_8dt"],
            ),
        ],
    ),
    (
        "fig25",
        "Figure 25: fine-tuned mixture",
        &[
            (
                "(a) GK-Brittle",
                &["case1", "case1_fast", "case1a", "case1a_8dt"],
            ),
            (
                "(b) GK-Bilinear",
                &["case4", "case4_fast", "case4_8dt", "case4a", "case4b"],
            ),
        ],
    ),
];

/// Draw the layouts whose cases have curves; returns the files drawn.
fn draw_layouts(root: &Path, img: &Path) -> Result<Vec<(String, PathBuf)>> {
    let mut drawn = Vec::new();
    for (stem, title, panels) in LAYOUTS {
        let mut ps = Vec::new();
        let mut any = false;
        for (ptitle, ids) in *panels {
            let mut curves = Vec::new();
            for id in *ids {
                let rows = read_rows(&root.join(id));
                if rows.is_empty() {
                    continue;
                }
                any = true;
                curves.push(Curve {
                    label: id.to_string(),
                    samples: rows
                        .iter()
                        .map(|r| Sample {
                            time_s: 0.0,
                            strain: r.strain,
                            stress_pa: r.stress_gross_pa,
                            damage: r.damage_all,
                        })
                        .collect(),
                });
            }
            ps.push(Panel {
                title: ptitle.to_string(),
                curves,
            });
        }
        if any {
            crate::io::create_dir(img)?;
            let path = img.join(format!("{stem}.png"));
            plot::panels(&path, title, &ps, (700, 520))?;
            drawn.push((title.to_string(), path));
        }
    }
    Ok(drawn)
}

/// Write the report `report` from the case folders under `root` (a run
/// folder or a publish folder's `results/`); images go to `report`'s
/// folder's `img/`.
pub fn write_report(root: &Path, report: &Path) -> Result<()> {
    let base = report.parent().unwrap_or(Path::new("."));
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# The paper's cases reproduced\n\n\
         Câmara et al., Infrastructures 2024, 9, 118, against gkdem. **This file is written by \
         `gkdem reproduce`** from the case folders in `{}`; a case's `notes.md` there (the \
         measured explanation of a difference) is set under its table. Run a case with \
         `gkdem reproduce CASE` (resumable; `--list` shows where each stands). Differences \
         beyond 10 % are in bold. Wall times and throughputs are as the runs went, with \
         whatever else the machine was doing; `gkdem bench` gives an idle machine's rate.\n",
        rel(base, root)
    );
    let _ = writeln!(
        md,
        "## Status\n\n| case | figures | status | steps | wall time | contact updates/s | paper's run time |\n|---|---|---|---:|---:|---:|---|"
    );
    for c in cases() {
        let dir = root.join(&c.id);
        let st = published_state(c, &dir);
        let s = summary_of(&dir);
        let num = |k: &str| s.as_ref().and_then(|s| s[k].as_f64());
        let _ = writeln!(
            md,
            "| [{}](#{}) {} | {} | {} | {} | {} | {} | {} |",
            c.id,
            c.id,
            c.title,
            c.figures,
            st.text(),
            num("steps").map_or(String::new(), |x| format!("{x:.0}")),
            num("wall_s").map_or(String::new(), hms),
            num("contact_updates_per_s").map_or(String::new(), |x| format!("{x:.2e}")),
            c.paper_run_time.as_deref().unwrap_or("")
        );
    }
    let layouts = draw_layouts(root, &base.join("img"))?;
    if !layouts.is_empty() {
        let _ = writeln!(md, "\n## Figures in the paper's layout\n");
        for (title, p) in &layouts {
            let _ = writeln!(md, "![{title}]({})\n", rel(base, p));
        }
    }
    counts_section(&mut md, root);
    fast_section(&mut md, root);
    area_section(&mut md, root);
    damping_section(&mut md, root);
    thickness_section(&mut md, root);
    scatter_section(&mut md, root);
    for c in cases() {
        let dir = root.join(&c.id);
        let st = published_state(c, &dir);
        if st == CaseState::NotRun || c.group.starts_with("scatter") {
            continue;
        }
        let _ = writeln!(
            md,
            "\n## {}\n\n{} — {} (`scenarios/{}`{}). Status: {}.\n",
            c.id,
            c.title,
            c.figures,
            c.file,
            if c.set.is_empty() {
                String::new()
            } else {
                format!(", with `{}`", c.set.join("`, `"))
            },
            st.text()
        );
        match &c.kind {
            Kind::Study(trends) => {
                let results = study_results(&dir);
                let _ = writeln!(
                    md,
                    "| panel | quantity | the paper says | gkdem, variant by variant | holds |\n|---|---|---|---|---|"
                );
                for t in trends {
                    let (values, holds) = trend_result(t, &results);
                    let _ = writeln!(
                        md,
                        "| {}{} | {} {} | {} | {} | {} |",
                        t.panel,
                        if t.only.is_empty() {
                            String::new()
                        } else {
                            format!(" ({})", t.only.join(", "))
                        },
                        t.quantity.name(),
                        t.relation.text(),
                        t.paper,
                        values
                            .iter()
                            .map(|v| t.quantity.shown(*v))
                            .collect::<Vec<_>>()
                            .join(", "),
                        if holds { "yes" } else { "**no**" }
                    );
                }
                if dir.join("overlay.png").is_file() {
                    let _ = writeln!(md, "\n![{}]({})", c.id, rel(base, &dir.join("overlay.png")));
                }
            }
            // A stale case's figures belong to another scene: not compared.
            Kind::Specimen(_) if matches!(st, CaseState::Stale(_)) => {}
            Kind::Specimen(compares) => {
                if let Some(s) = summary_of(&dir) {
                    let by_type = s["contacts_by_type"]
                        .as_object()
                        .map(|m| {
                            m.iter()
                                .filter(|(_, v)| v.as_u64().unwrap_or(0) > 0)
                                .map(|(k, v)| format!("{} {}", k.replace('_', "–"), v))
                                .collect::<Vec<_>>()
                                .join(", ")
                        })
                        .unwrap_or_default();
                    let dt = s["dt_s"].as_f64().unwrap_or(f64::NAN);
                    let dtc = s["dt_critical_s"].as_f64().unwrap_or(f64::NAN);
                    let _ = writeln!(
                        md,
                        "Settings: {}, {}, Δt = {:.3e} s (Δt/Δt_c = {:.3}), mass scaling {}, \
                         damping α = {}, {} particles; contacts {}. Ended: {}.\n",
                        s["adapter"].as_str().unwrap_or_default(),
                        s["precision"].as_str().unwrap_or_default(),
                        dt,
                        dt / dtc,
                        s["mass_scaling"].as_f64().unwrap_or(1.0),
                        s["damping"].as_f64().unwrap_or(f64::NAN),
                        s["particles"].as_u64().unwrap_or(0),
                        by_type,
                        s["end_reason"].as_str().unwrap_or_default(),
                    );
                }
                let _ = writeln!(
                    md,
                    "| | gkdem | paper | difference | source |\n|---|---:|---:|---|---|"
                );
                for cmp in compares {
                    let v = metric_value(&cmp.metric, &dir, root);
                    let (p, g, mut d) = compare_cells(cmp, v);
                    // A run not at its end has no "end" and maybe no peak
                    // yet; its peak counts once the stress has fallen below
                    // 80 % of it (the "to the peak" stop).
                    let peak_metric = matches!(
                        cmp.metric,
                        Metric::PeakGross | Metric::PeakNet | Metric::StrainAtPeak
                    );
                    let comparable = matches!(st, CaseState::Finished { .. })
                        || (peak_metric && past_its_peak(&dir));
                    if !comparable {
                        d = "run not finished: not compared".into();
                    }
                    let _ = writeln!(
                        md,
                        "| {} | {g} | {p} | {d} | {} |",
                        metric_name(&cmp.metric),
                        cmp.source
                    );
                }
                for (f, what) in [
                    (
                        "stress_strain.png",
                        "stress–strain and damage by contact type",
                    ),
                    (
                        "damage_map.png",
                        "contacts with D > 0.75 at the peak and at the end",
                    ),
                ] {
                    if dir.join(f).is_file() {
                        let _ = writeln!(md, "\n![{} — {what}]({})", c.id, rel(base, &dir.join(f)));
                    }
                }
            }
        }
        if let Ok(notes) = std::fs::read_to_string(dir.join("notes.md")) {
            let _ = writeln!(md, "\n{}", notes.trim_end());
        }
    }
    crate::io::write_atomic(report, md.as_bytes())
}

/// The faster settings against the paper's, case by case: (faster case,
/// the paper-settings case).
const FAST_PAIRS: &[(&str, &str)] = &[
    ("scatter_brittle_seed1", "reduced_gk_brittle"),
    ("reduced_gk_bilinear_fast", "reduced_gk_bilinear"),
    ("reduced_gk_bilinear_8dt", "reduced_gk_bilinear_fast"),
    ("reduced_gk_bilinear_16dt", "reduced_gk_bilinear_8dt"),
    ("case1_fast", "case1"),
    ("case4_fast", "case4"),
    ("case4_8dt", "case4_fast"),
    ("case4_16dt", "case4_8dt"),
    ("case4a", "case4a_8dt"),
    ("case1a_8dt", "case1a"),
];

/// Where the start-up ends, as a fraction of the reference run's strain at
/// its peak (see [`fast_section`]).
const STARTUP_FRACTION_OF_PEAK_STRAIN: f64 = 0.25;

/// Stress at `strain` on a curve sampled at rising strains (linear between
/// samples; `None` outside it).
fn stress_at(rows: &[Row], strain: f64) -> Option<f64> {
    let k = rows.iter().position(|r| r.strain >= strain)?;
    if k == 0 {
        return (rows[0].strain == strain).then_some(rows[0].stress_gross_pa);
    }
    let (a, b) = (&rows[k - 1], &rows[k]);
    let t = (strain - a.strain) / (b.strain - a.strain);
    Some(a.stress_gross_pa + t * (b.stress_gross_pa - a.stress_gross_pa))
}

/// What a faster setting costs, measured where both runs have curves: the
/// largest stress difference over the common strain range (of the
/// paper-settings run's peak there), and both peaks in that range.
fn fast_section(md: &mut String, root: &Path) {
    let mut lines = Vec::new();
    for (fast, paper) in FAST_PAIRS {
        let (f, p) = (read_rows(&root.join(fast)), read_rows(&root.join(paper)));
        if f.is_empty() {
            continue;
        }
        let (Some(f_end), Some(p_end)) = (f.last().map(|r| r.strain), p.last().map(|r| r.strain))
        else {
            lines.push(format!("| `{fast}` | `{paper}` not run yet | | | | | |"));
            continue;
        };
        let upto = f_end.min(p_end);
        let common: Vec<&Row> = p.iter().filter(|r| r.strain <= upto).collect();
        let peak = |rows: &[&Row]| {
            rows.iter()
                .map(|r| r.stress_gross_pa)
                .fold(f64::NEG_INFINITY, f64::max)
        };
        let p_peak = peak(&common);
        let f_common: Vec<&Row> = f.iter().filter(|r| r.strain <= upto).collect();
        let f_peak = peak(&f_common);
        // Up to the paper-settings run's highest stress (the rising curve),
        // and over the whole common range (a crack a step earlier or later
        // makes the difference there as large as the drop).
        let p_peak_strain = common
            .iter()
            .find(|r| r.stress_gross_pa == p_peak)
            .map_or(upto, |r| r.strain);
        let err_between = |from: f64, to: f64| {
            common
                .iter()
                .filter(|r| r.strain >= from && r.strain <= to)
                .filter_map(|r| stress_at(&f, r.strain).map(|s| (s - r.stress_gross_pa).abs()))
                .fold(0.0, f64::max)
                / p_peak
        };
        // The start-up: the wall starts at full speed, so the first samples
        // carry an inertial transient that grows with the mass scaling and
        // dies out long before the peak; a quarter of the reference run's
        // strain at its peak leaves it out on every pair measured.
        let startup = STARTUP_FRACTION_OF_PEAK_STRAIN * p_peak_strain;
        lines.push(format!(
            "| `{fast}` | `{paper}` | 0–{:.3} % | {:.2e} | {:.2e} | {:.2e} | {:.4} / {:.4} MPa ({:+.2} %) |",
            100.0 * upto,
            err_between(0.0, p_peak_strain),
            err_between(0.0, upto),
            err_between(startup, upto),
            f_peak / MPA,
            p_peak / MPA,
            100.0 * (f_peak - p_peak) / p_peak
        ));
    }
    if lines.is_empty() {
        return;
    }
    let _ = writeln!(
        md,
        "\n## What the faster settings cost\n\n\
         Cases run at 4Δt with 16× mass (the same Δt/Δt_c) next to the same case at the paper's \
         Δt, and each further doubling of Δt with 4× the mass (8Δt with 64×, 16Δt with 256×) next to the \
         setting before it, compared on their sampled curves over the strain \
         both have reached: the largest stress difference (of the reference run's highest stress \
         there) and the highest stress of each in that range (the peaks once both have passed \
         theirs). The start-up (the first quarter of the reference run's strain at its peak) \
         holds an inertial transient of the wall starting at full speed, larger with more mass; \
         the column beyond it is the difference in the curve a reader compares.\n\n\
         | faster | reference (slower setting) | strains compared | max \\|Δσ\\| / σ_max to the peak | over the range | over the range beyond the start-up | highest stress, faster / reference |\n\
         |---|---|---|---:|---:|---:|---|"
    );
    for l in lines {
        let _ = writeln!(md, "{l}");
    }
}

/// The specimens whose counts the paper gives: (specimen, cases run on it
/// with the shipped packing (the first published one is read), particles,
/// inter-particle contacts, Table 6's rows by `contacts_by_type` key).
type SpecimenCounts = (
    &'static str,
    &'static [&'static str],
    f64,
    f64,
    &'static [(&'static str, f64)],
);
const SPECIMEN_COUNTS: &[SpecimenCounts] = &[
    (
        "reduced mastic (§5.2.1)",
        &[
            "reduced_gk_brittle",
            "reduced_gk_bilinear",
            "reduced_gk_bilinear_fast",
        ],
        8189.0,
        48081.0,
        &[],
    ),
    (
        "full mastic (§5.2.1)",
        &[
            "full_gk_brittle",
            "full_gk_bilinear",
            "full_gk_brittle_fast_peak",
            "full_gk_brittle_fast",
            "full_gk_bilinear_16dt",
        ],
        70596.0,
        447670.0,
        &[],
    ),
    (
        "mixture (§5.2.2, Tables 5–6)",
        &[
            "case1",
            "case1_fast",
            "case2",
            "case3",
            "case4",
            "case4_fast",
            "case1a",
            "case1a_8dt",
            "case4a",
            "case4b",
            "case1_face_peak",
        ],
        26203.0,
        149950.0,
        &[
            ("aggregate_aggregate", 5414.0),
            ("aggregate_mastic", 57723.0),
            ("mastic_mastic", 86813.0),
            ("aggregate_wall", 97.0),
            ("mastic_wall", 1794.0),
        ],
    ),
];

/// Issue 13's targets: particles within 3 %, contacts within 5 %, each
/// Table 6 row within 10 %.
fn counts_section(md: &mut String, root: &Path) {
    let mut rows = Vec::new();
    for (what, cases, particles, contacts, table6) in SPECIMEN_COUNTS {
        let found = cases
            .iter()
            .find_map(|c| summary_of(&root.join(c)).map(|s| (*c, s)));
        let Some((case, s)) = found else {
            rows.push(format!(
                "| {what} | particles | — (no case run yet) | {particles:.0} | | |"
            ));
            continue;
        };
        let by = &s["contacts_by_type"];
        let n = |k: &str| by[k].as_f64().unwrap_or(0.0);
        let inter = n("aggregate_aggregate") + n("aggregate_mastic") + n("mastic_mastic");
        let mut line = |label: String, got: f64, paper: f64, target: f64| {
            let d = (got - paper) / paper;
            let diff = format!("{:+.1} %", 100.0 * d);
            let diff = if d.abs() > target {
                format!("**{diff}**")
            } else {
                diff
            };
            rows.push(format!(
                "| {what} (from `{case}`) | {label} | {got:.0} | {paper:.0} | {diff} | {:.0} % |",
                100.0 * target
            ));
        };
        if let Some(p) = s["particles"].as_f64() {
            line("particles".into(), p, *particles, 0.03);
        }
        line("inter-particle contacts".into(), inter, *contacts, 0.05);
        for (key, paper) in table6.iter() {
            line(
                format!("Table 6: {}", key.replace('_', "–")),
                n(key),
                *paper,
                0.10,
            );
        }
    }
    write_table(
        md,
        "\n## The specimens against the paper's counts\n\n\
         Particles and contacts of the packings the cases ran on (seed 1), against §5.2 and \
         Table 6; beyond the target in bold. Why the particle counts and the aggregate rows \
         differ, measured: docs/DECISIONS.md, \"Specimen counts against the paper\".\n\n\
         | specimen | count | gkdem | paper | difference | target |\n|---|---|---:|---:|---:|---:|",
        &rows,
    );
}

/// A report section: its heading, text and table head, then the rows;
/// nothing at all without rows.
fn write_table(md: &mut String, head: &str, rows: &[String]) {
    if rows.is_empty() {
        return;
    }
    let _ = writeln!(md, "{head}");
    for r in rows {
        let _ = writeln!(md, "{r}");
    }
}

/// The two readings of A_c side by side, each pair run to the same end.
struct AreaPair {
    /// The specimen and the settings of the two runs.
    what: &'static str,
    face: &'static str,
    sphere: &'static str,
    /// The paper's peak, MPa, where it states one.
    paper_peak: Option<f64>,
    /// The paper's contacts with D > 0.75 at the end (Table 10, every
    /// type) for a pair run to its end, not only to the peak.
    paper_over_075: Option<f64>,
}

const AREA_PAIRS: &[AreaPair] = &[
    AreaPair {
        what: "reduced mastic GK-Brittle (the paper's Δt; 2× mass for the sphere reading)",
        face: "reduced_gk_brittle",
        sphere: "reduced_gk_brittle_sphere_area",
        paper_peak: None,
        paper_over_075: None,
    },
    AreaPair {
        what: "mixture Case 1 (4Δt; 16× mass for the face, 32× for the sphere reading)",
        face: "case1_face_peak",
        sphere: "case1_sphere_area",
        paper_peak: Some(2.41),
        paper_over_075: None,
    },
    AreaPair {
        what:
            "mixture Case 1 to ε = 0.4 % (4Δt; 16× mass for the face, 32× for the sphere reading)",
        face: "case1_fast",
        sphere: "case1_sphere_area_end",
        paper_peak: Some(2.41),
        // Table 10, whole specimen, D = 1: 1,559 + 1,534 + 1,293.
        paper_over_075: Some(4386.0),
    },
    AreaPair {
        what:
            "mixture Case 4 to its end (16Δt; 256× mass for the face, 512× for the sphere reading)",
        face: "case4_16dt",
        sphere: "case4_sphere_area",
        paper_peak: None,
        // Table 10, whole specimen: 390 + 2,169 + 2,317.
        paper_over_075: Some(4876.0),
    },
];

/// Eqs. 19–20's "cross-sectional area of the spheres" against §5.2.1's
/// Laguerre contact areas, on the cases run both ways.
fn area_section(md: &mut String, root: &Path) {
    let mut rows = Vec::new();
    for pair in AREA_PAIRS {
        let (f, sp) = (root.join(pair.face), root.join(pair.sphere));
        if summary_of(&f).is_none() && summary_of(&sp).is_none() {
            continue;
        }
        let mut metrics = vec![
            (Metric::PeakGross, "peak, gross (MPa)", pair.paper_peak),
            (Metric::PeakNet, "peak, net (MPa)", pair.paper_peak),
            (Metric::StrainAtPeak, "strain at peak (%)", None),
        ];
        if let Some(n) = pair.paper_over_075 {
            metrics.push((
                Metric::Over075AtEnd,
                "contacts with D > 0.75 at the end",
                Some(n),
            ));
        }
        for (m, unit, paper) in metrics {
            // Finished runs only (a run's summary is written at its end).
            let cell = |d: &Path| {
                summary_of(d)
                    .and(metric_value(&m, d, root))
                    .map_or("—".into(), |v| m.shown(v))
            };
            let p = paper.map_or("figure only".to_string(), shown);
            rows.push(format!(
                "| {} | {unit} | {} | {} | {p} |",
                pair.what,
                cell(&f),
                cell(&sp)
            ));
        }
    }
    write_table(
        md,
        "\n## What the contact-area reading does\n\n\
         A_c enters every contact's stiffness and strength (eqs. 19–20). The paper's equations \
         say \"the cross-sectional area of the spheres\" (π·min(r_i, r_j)²), §5.2.1 the Laguerre \
         contact areas (this code's default; about 2.7× smaller on these packings). Each \
         specimen run both ways, to the peak (Case 1 also to its end strain, Case 4 to its \
         end; for a GK-Brittle case the contacts with D > 0.75 are the broken ones, Table 10's \
         D = 1):\n\n\
         | specimen | | A_c = Laguerre face | A_c = sphere cross-section | paper |\n|---|---|---:|---:|---:|",
        &rows,
    );
}

/// The GK-Brittle mastic at four thicknesses, the rest of the specimen the
/// same: (thickness in mm, case).
const THICKNESS_SERIES: &[(f64, &str)] = &[
    (6.25, "reduced_gk_brittle"),
    (12.5, "thickness_12_5mm"),
    (25.0, "thickness_25mm"),
    (50.0, "full_gk_brittle_fast"),
];

/// The sample of a curve's highest gross stress (the first of equals).
fn peak_index(rows: &[Row]) -> Option<usize> {
    rows.iter()
        .enumerate()
        .rev()
        .max_by(|a, b| a.1.stress_gross_pa.total_cmp(&b.1.stress_gross_pa))
        .map(|(k, _)| k)
}

/// The crack of a GK-Brittle curve: the largest fall of the stress between
/// two samples after the peak, as (strain after it, stress before, stress
/// after, broken before, broken after).
fn crack_through(rows: &[Row]) -> Option<(f64, f64, f64, u64, u64)> {
    let peak_at = peak_index(rows)?;
    rows.windows(2)
        .skip(peak_at)
        .max_by(|a, b| {
            (a[0].stress_gross_pa - a[1].stress_gross_pa)
                .total_cmp(&(b[0].stress_gross_pa - b[1].stress_gross_pa))
        })
        .map(|w| {
            (
                w[1].strain,
                w[0].stress_gross_pa,
                w[1].stress_gross_pa,
                w[0].broken,
                w[1].broken,
            )
        })
}

/// §6.2's full against reduced mastic with the thicknesses between: the
/// peak, and where and how the notch-to-notch crack goes through.
fn thickness_section(md: &mut String, root: &Path) {
    let mut rows = Vec::new();
    let mut run = 0;
    for (mm, case) in THICKNESS_SERIES {
        let dir = root.join(case);
        let curve = read_rows(&dir);
        if curve.is_empty() {
            rows.push(format!("| {mm} | `{case}` | not run | | | | | | |"));
            continue;
        }
        run += 1;
        let contacts = summary_of(&dir)
            .and_then(|s| s["table10_whole"]["all"]["contacts"].as_f64())
            .map_or("—".into(), shown);
        let m = |m: Metric| metric_value(&m, &dir, root).map_or("—".into(), |v| m.shown(v));
        let crack = crack_through(&curve).map_or("—".into(), |(e, a, b, na, nb)| {
            format!(
                "{:.3} % ({:.3} → {:.3} MPa, {na} → {nb} broken)",
                100.0 * e,
                a / MPA,
                b / MPA
            )
        });
        // Where the stress is first below half the peak after it: the
        // crack through, however many sample intervals it takes.
        let half = peak_index(&curve)
            .and_then(|k| {
                let top = curve[k].stress_gross_pa;
                curve[k..].iter().find(|r| r.stress_gross_pa < 0.5 * top)
            })
            .map_or("—".into(), |r| format!("{:.3}", 100.0 * r.strain));
        let state = if summary_of(&dir).is_some() {
            String::new()
        } else {
            " (in progress)".into()
        };
        rows.push(format!(
            "| {mm} | `{case}`{state} | {contacts} | {} | {} | {half} | {crack} | {:.3} |",
            m(Metric::PeakGross),
            m(Metric::StrainAtPeak),
            100.0 * curve.last().map_or(0.0, |r| r.strain)
        ));
    }
    if run < 2 {
        return;
    }
    write_table(
        md,
        "\n## What the specimen's thickness does (GK-Brittle)\n\n\
         §6.2 runs the mastic at its full 50 mm thickness against the reduced 6.25 mm and finds \
         the peak less than 2 % lower and a slightly larger deformation in GK-Brittle. The same \
         scene at the thicknesses between (one packing each, seed 1): where the stress is first \
         below half the peak after it (the crack through), and the largest fall of the stress \
         between two samples after the peak. The reduced one runs at the \
         paper's Δt, the others at 4Δt with 16× mass (on the reduced mastic 4Δt moves the peak \
         by 0.36 %):\n\n\
         | thickness (mm) | case | contacts | peak, gross (MPa) | strain at peak (%) | below half the peak at (%) | the largest fall: strain after it | last strain (%) |\n\
         |---:|---|---:|---:|---:|---:|---|---:|",
        &rows,
    );
}

/// Local damping α = 0.7 (the scenes') against 0.2: (specimen, the α = 0.7
/// case, the α = 0.2 case, the paper's count of contacts with D > 0.75 at
/// the end over the damage-capable types).
const DAMPING_PAIRS: &[(&str, &str, &str, f64)] = &[
    (
        "reduced mastic GK-Bilinear (α = 0.7 at 4Δt, 16× mass; α = 0.2 at 16Δt, 256× mass)",
        "reduced_gk_bilinear_fast",
        "reduced_gk_bilinear_damping",
        2655.0,
    ),
    (
        "mixture Case 4 (16Δt, 256× mass)",
        "case4_16dt",
        "case4_damping",
        // Table 10, whole specimen: 390 + 2,169 + 2,317.
        4876.0,
    ),
];

/// What SPEC §7's damping choice does to the peak and to the counts the
/// paper gives, on the cases run at both values.
fn damping_section(md: &mut String, root: &Path) {
    let mut rows = Vec::new();
    for (what, high, low, paper_over) in DAMPING_PAIRS {
        let (h, l) = (root.join(high), root.join(low));
        if summary_of(&l).is_none() && read_rows(&l).is_empty() {
            continue;
        }
        let status = |d: &Path| {
            if summary_of(d).is_some() {
                String::new()
            } else {
                read_rows(d).last().map_or(" (not run)".into(), |r| {
                    format!(" (in progress, at ε = {:.3} %)", 100.0 * r.strain)
                })
            }
        };
        let end = |d: &Path| {
            read_rows(d)
                .last()
                .map_or("—".into(), |r| format!("{:.3}", 100.0 * r.strain))
        };
        rows.push(format!(
            "| {what} | end strain (%) | {}{} | {}{} | |",
            end(&h),
            status(&h),
            end(&l),
            status(&l)
        ));
        for (m, unit, paper) in [
            (
                Metric::PeakGross,
                "peak, gross (MPa)",
                "figure only".to_string(),
            ),
            (
                Metric::StrainAtPeak,
                "strain at peak (%)",
                "figure only".to_string(),
            ),
            (
                Metric::Over075AtEnd,
                "contacts with D > 0.75 at the end",
                format!("{paper_over:.0}"),
            ),
            (
                Metric::NotchZoneDamageAtEndPct,
                "notch-zone damage at the end (%)",
                String::new(),
            ),
        ] {
            let cell = |d: &Path| metric_value(&m, d, root).map_or("—".into(), |v| m.shown(v));
            rows.push(format!(
                "| {what} | {unit} | {} | {} | {paper} |",
                cell(&h),
                cell(&l)
            ));
        }
    }
    write_table(
        md,
        "\n## What the local damping does\n\n\
         The paper states no damping; the scenes use Cundall's local damping α = 0.7 (SPEC §7's \
         choice). The same cases at α = 0.2 (Yade's default), each read at its own end (a run \
         under way: its last sample); on the reduced mastic the two settings differ in Δt and \
         mass as well, which moves none of these counts (the 4Δt, 8Δt and 16Δt runs have the \
         same contacts with D > 0.75 at 0.8, 1.0 and 1.2 %):\n\n\
         | specimen | | α = 0.7 | α = 0.2 | paper |\n|---|---|---:|---:|---:|",
        &rows,
    );
}

/// Mean and sample standard deviation.
fn mean_sd(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = if x.len() > 1 {
        x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        f64::NAN
    };
    (mean, var.sqrt())
}

/// The post-peak stop fraction a case runs with (its
/// `time.stop_below_peak_fraction` override), if it sets one.
fn stop_fraction(case: &Case) -> Option<f64> {
    case.set
        .iter()
        .find_map(|kv| kv.strip_prefix("time.stop_below_peak_fraction="))
        .and_then(|v| v.trim().parse().ok())
}

/// Whether a run's curve so far passes the run's own post-peak stop
/// ([`crate::run::post_peak_stop`]) at `fraction` on its last sample.
fn past_peak(rows: &[Row], fraction: f64) -> bool {
    let Some(last) = rows.last() else {
        return false;
    };
    let top = rows
        .iter()
        .fold(None::<&Row>, |best, r| match best {
            Some(b) if b.stress_gross_pa >= r.stress_gross_pa => Some(b),
            _ => Some(r),
        })
        .expect("rows is not empty");
    crate::run::post_peak_stop(
        fraction,
        (top.stress_gross_pa, top.strain),
        (last.stress_gross_pa, last.strain, last.damage_all),
    )
}

/// The packing-scatter table: mean ± standard deviation over the seeds
/// run, and seed 1 at the faster setting against the paper-settings run.
fn scatter_section(md: &mut String, root: &Path) {
    let mut lines = Vec::new();
    for (group, reference) in SCATTER {
        let dirs: Vec<PathBuf> = cases()
            .iter()
            .filter(|c| c.group == *group)
            .filter(|c| {
                matches!(
                    published_state(c, &root.join(&c.id)),
                    CaseState::Finished { .. }
                )
            })
            .map(|c| root.join(&c.id))
            .collect();
        if dirs.is_empty() {
            continue;
        }
        let get = |m: Metric| -> Vec<f64> {
            dirs.iter()
                .filter_map(|d| metric_value(&m, d, root))
                .collect()
        };
        let cell = |v: Vec<f64>| {
            let (m, sd) = mean_sd(&v);
            if v.len() > 1 {
                format!("{m:.3} ± {sd:.3}")
            } else {
                format!("{m:.3} (one seed)")
            }
        };
        // A finished paper-settings run has its peak in its summary; a run
        // in progress has the highest stress so far, which is its peak once
        // its curve passes the stop the group's seed-1 run stopped at (the
        // same rule and fraction, so the two peaks compared are found alike).
        let seed1 = format!("{group}_seed1");
        let fraction = cases()
            .iter()
            .find(|c| c.id == seed1)
            .and_then(stop_fraction);
        let reference_done = cases()
            .iter()
            .find(|c| c.id == *reference)
            .is_some_and(|c| {
                let dir = root.join(reference);
                match (published_state(c, &dir), fraction) {
                    (CaseState::Finished { .. }, _) => true,
                    (CaseState::InProgress { .. }, Some(f)) => past_peak(&read_rows(&dir), f),
                    _ => false,
                }
            });
        let check = match (
            summary_of(&root.join(format!("{group}_seed1"))),
            summary_of(&root.join(reference)).filter(|_| reference_done),
        ) {
            (Some(fast), Some(paper)) => {
                let rel = |k: &str| {
                    let (f, p) = (
                        fast[k].as_f64().unwrap_or(f64::NAN),
                        paper[k].as_f64().unwrap_or(f64::NAN),
                    );
                    100.0 * (f - p) / p
                };
                format!(
                    "peak {:+.2} %, strain at peak {:+.2} %",
                    rel("peak_stress_pa"),
                    rel("strain_at_peak")
                )
            }
            _ => format!("not yet ({reference} at the paper's settings not finished)"),
        };
        lines.push(format!(
            "| {group} | {} | {} | {} | {} | {check} |",
            dirs.len(),
            cell(get(Metric::PeakGross)),
            cell(get(Metric::PeakNet)),
            cell(get(Metric::StrainAtPeak)),
        ));
    }
    if lines.is_empty() {
        return;
    }
    let _ = writeln!(
        md,
        "\n## Scatter over packings\n\n\
         The paper used one packing per specimen. These runs repeat a case on other packing \
         seeds, to the peak, at 4Δt with 16× mass (the same Δt/Δt_c); the last column is \
         what that faster setting costs, seed 1 against the run at the paper's settings.\n\n\
         | group | seeds | peak, gross (MPa) | peak, net (MPa) | strain at peak (%) | seed 1, 4Δt against Δt |\n\
         |---|---:|---:|---:|---:|---|"
    );
    for l in lines {
        let _ = writeln!(md, "{l}");
    }
}

/// Per-case lines of `--list`: id, figures, state (and the published one).
pub fn list(opts: &ReproduceOptions) -> Result<Vec<(&'static Case, CaseState, Option<CaseState>)>> {
    let mut out = Vec::new();
    for c in cases() {
        let st = state(c, opts)?;
        let published = opts
            .publish
            .as_ref()
            .map(|p| published_state(c, &p.join("results").join(&c.id)));
        out.push((c, st, published));
    }
    Ok(out)
}

/// The checkout's publish folder (`docs/` beside the scenarios folder),
/// when it holds published results; `--list` reads it without `--publish`.
pub fn checkout_publish_dir(scenarios: &Path) -> Option<PathBuf> {
    let root = scenarios.parent().unwrap_or(Path::new("."));
    let root = if root.as_os_str().is_empty() {
        Path::new(".")
    } else {
        root
    };
    let docs = root.join("docs");
    docs.join("results").is_dir().then_some(docs)
}

/// The report's path and the folder its cases are read from.
pub fn report_paths(opts: &ReproduceOptions) -> (PathBuf, PathBuf) {
    match &opts.publish {
        Some(p) => (p.join("results"), p.join("RESULTS.md")),
        None => (opts.out.clone(), opts.out.join("RESULTS.md")),
    }
}

/// The marker of a published case folder that holds a run of another
/// scene than the case's today (its text says why); the report shows such
/// a case as stale and reads none of its figures. A new publish removes it.
const STALE_MARKER: &str = "stale.txt";

/// Whether a published case folder is marked stale.
fn marked_stale(dir: &Path) -> Option<String> {
    std::fs::read_to_string(dir.join(STALE_MARKER)).ok()
}

/// Mark (or unmark) every published specimen case whose folder ran another
/// scene than the case's current file and overrides.
fn mark_stale_published(opts: &ReproduceOptions, publish: &Path) -> Result<()> {
    for c in cases() {
        let dir = publish.join("results").join(&c.id);
        if !dir.join("scene.resolved.toml").is_file() {
            continue;
        }
        let Ok(Loaded::Specimen(sc)) = load(c, &opts.scenarios) else {
            continue;
        };
        let short = dir.join(SHORT_MARKER);
        match shorter_end(&dir, &sc) {
            Some((ran_to, case_end)) => crate::io::write_atomic(
                &short,
                format!("ran to time.end_strain = {ran_to}; the case now ends at {case_end}")
                    .as_bytes(),
            )?,
            None if short.is_file() => {
                std::fs::remove_file(&short).map_err(|e| Error::io(&short, e))?
            }
            None => {}
        }
        let marker = dir.join(STALE_MARKER);
        match same_scene(&dir, &sc) {
            Err(why) => crate::io::write_atomic(
                &marker,
                format!("{why}; rerun the case with --fresh and publish it").as_bytes(),
            )?,
            Ok(()) if marker.is_file() => {
                std::fs::remove_file(&marker).map_err(|e| Error::io(&marker, e))?
            }
            Ok(()) => {}
        }
    }
    Ok(())
}

/// Publish (when asked) and rewrite the report. Returns the report's path
/// and, for each case whose published run was kept, why.
pub fn refresh_report(
    cases: &[&'static Case],
    opts: &ReproduceOptions,
) -> Result<(PathBuf, Vec<(&'static str, String)>)> {
    let mut kept = Vec::new();
    if let Some(p) = &opts.publish {
        for c in cases {
            if let Some(why) = publish_case(c, opts, p)? {
                kept.push((c.id.as_str(), why));
            }
        }
        mark_stale_published(opts, p)?;
    }
    let (root, report) = report_paths(opts);
    crate::io::create_dir(&root)?;
    write_report(&root, &report)?;
    Ok((report, kept))
}

/// What [`run`] tells its caller as it goes.
#[derive(Clone, Copy, Debug)]
pub enum Notice<'a> {
    /// Where a case stands (`--quiet` hides these).
    Progress(&'a str),
    /// What the user must read even with `--quiet`: a case failed, or its
    /// published run was kept in place of the run here.
    Warning(&'a str),
}

/// Run `cases` in order (each resumed or skipped as its folder says),
/// refreshing the report after each; stops at the first interrupted case.
/// Returns the report's path and the failures (case id, error); `notify`
/// hears each case's progress and warnings as they happen.
pub fn run(
    cases: &[&'static Case],
    opts: &ReproduceOptions,
    mut notify: impl FnMut(&Case, Notice),
) -> Result<(PathBuf, BTreeMap<&'static str, String>)> {
    // Refuse up front what would stop half-way: a missing scene, a folder
    // of another scene, a failed case (without --fresh), one running now.
    let mut refused = Vec::new();
    for c in cases {
        match state(c, opts)? {
            CaseState::Stale(why) | CaseState::Failed(why) if !opts.fresh => {
                refused.push(format!("{}: {why}", c.id))
            }
            CaseState::Running { pid, .. } => {
                refused.push(format!("{}: process {pid} is running it now", c.id))
            }
            _ => {}
        }
    }
    if !refused.is_empty() {
        return Err(Error::Usage(format!(
            "nothing run:\n  {}\n(start a stale or failed case over with `gkdem reproduce CASE --fresh`)",
            refused.join("\n  ")
        )));
    }
    crate::io::create_dir(&opts.out)?;
    let mut failures = BTreeMap::new();
    for c in cases {
        if matches!(c.kind, Kind::Specimen(_)) {
            notify(
                c,
                Notice::Progress("running (Ctrl-C writes a checkpoint; run again to go on)"),
            );
        }
        match run_case(c, opts) {
            Ok(what) => notify(c, Notice::Progress(what)),
            Err(Error::Interrupted(why)) => {
                for (_, kept) in refresh_report(&[c], opts)?.1 {
                    notify(c, Notice::Warning(&kept));
                }
                return Err(Error::Interrupted(format!(
                    "case {}: {why}; `gkdem reproduce` with the same cases goes on from there",
                    c.id
                )));
            }
            Err(e) => {
                notify(c, Notice::Warning(&format!("failed: {e}")));
                failures.insert(c.id.as_str(), e.to_string());
            }
        }
        for (_, kept) in refresh_report(&[c], opts)?.1 {
            notify(c, Notice::Warning(&kept));
        }
        if run::signal::interrupted() {
            return Err(Error::Interrupted(format!(
                "interrupted after case {}; run `gkdem reproduce` again to go on",
                c.id
            )));
        }
    }
    let (report, _) = refresh_report(&[], opts)?;
    Ok((report, failures))
}

#[cfg(test)]
mod tests {

    /// A sampled curve of (strain, gross stress) points, the net stress
    /// 1.5× the gross.
    fn rows(points: &[(f64, f64)]) -> Vec<Row> {
        points
            .iter()
            .map(|&(strain, stress_gross_pa)| Row {
                strain,
                stress_gross_pa,
                stress_net_pa: 1.5 * stress_gross_pa,
                ..Row::default()
            })
            .collect()
    }

    /// The cases that stop at 0.4 % run a faster setting (a Δt and a
    /// mass scaling) and that end strain.
    #[test]
    fn the_cases_to_0_4_are_a_faster_setting_and_the_end_strain() {
        for id in ["case1a", "case4_fast", "case4a_8dt"] {
            let case = case(id).expect(id);
            assert!(
                case.set.iter().any(|s| s == "time.end_strain=0.004"),
                "{id}"
            );
            assert!(case.set.iter().any(|s| s.starts_with("time.dt=")), "{id}");
            assert!(
                case.set.iter().any(|s| s.starts_with("time.mass_scaling=")),
                "{id}"
            );
        }
    }

    /// A running case's line gives its pace and time left from its
    /// `progress.json`, and says nothing of them when the file is absent
    /// or unreadable.
    #[test]
    fn a_running_case_shows_its_pace_from_its_progress_file() {
        let dir = tempfile::tempdir().unwrap();
        assert_eq!(pace_of(dir.path()), None);
        let file = dir.path().join(crate::run::PROGRESS_FILE);
        std::fs::write(&file, "{not json").unwrap();
        assert_eq!(pace_of(dir.path()), None);
        std::fs::write(&file, r#"{"steps_per_s": 770.4, "seconds_left": 3725.0}"#).unwrap();
        let pace = pace_of(dir.path());
        assert_eq!(pace, Some((770.4, Some(3725.0))));
        let running = |pace| CaseState::Running {
            pid: "42".into(),
            strain: 0.0132,
            pace,
        };
        assert_eq!(
            running(pace).text(),
            "running now (process 42), at ε = 1.320 %, 770 steps/s, 1 h 02 min left"
        );
        std::fs::write(&file, r#"{"steps_per_s": 0.0}"#).unwrap();
        assert_eq!(pace_of(dir.path()), None);
        assert_eq!(
            running(None).text(),
            "running now (process 42), at ε = 1.320 %"
        );
    }

    fn cell(ty: usize, notch: bool, broken: bool, paper: f64) -> Compare {
        Compare {
            metric: Metric::Table10 { ty, notch, broken },
            paper: PaperValue::Number(paper),
            source: "Table 10".into(),
        }
    }

    #[test]
    fn contact_counts_read_as_whole_numbers_and_percentages_keep_decimals() {
        let (_, g, d) = compare_cells(&cell(2, true, false, 2297.0), Some(4.0));
        assert_eq!(g, "4");
        assert_eq!(d, "**-99.8 %**");
        let (_, g, _) = compare_cells(&cell(2, false, false, 2317.0), Some(1205.0));
        assert_eq!(g, "1205");
        let pct = Compare {
            metric: Metric::NotchZoneDamageAtEndPct,
            paper: PaperValue::Number(22.5),
            source: String::new(),
        };
        assert_eq!(compare_cells(&pct, Some(6.0)).1, "6.000");
        // The same rule in the tables that show a metric without a paper
        // value (contact-area and damping sections).
        assert_eq!(Metric::Over075AtEnd.shown(4.0), "4");
        assert_eq!(Metric::PeakGross.shown(1.5), "1.500");
    }

    /// A run in progress counts as past its peak only once its last sample
    /// is below the fraction of the highest one.
    #[test]
    fn past_peak_needs_the_stress_to_fall_below_the_fraction() {
        // Strain rising by 1 a sample, every sample damaged.
        let rows = |s: &[f64]| -> Vec<Row> {
            s.iter()
                .enumerate()
                .map(|(k, &x)| Row {
                    stress_gross_pa: x,
                    strain: k as f64,
                    damage_all: 0.1,
                    ..Row::default()
                })
                .collect()
        };
        assert!(!past_peak(&rows(&[]), 0.99));
        assert!(!past_peak(&rows(&[1.0, 2.0, 3.0]), 0.99), "still rising");
        assert!(
            !past_peak(&rows(&[1.0, 3.0, 2.98]), 0.99),
            "within 1 % of the peak"
        );
        assert!(past_peak(&rows(&[1.0, 3.0, 2.9]), 0.99));
        assert!(!past_peak(&rows(&[0.0, 0.0]), 0.99), "no load");
        let mut undamaged = rows(&[1.0, 3.0, 2.9]);
        undamaged.iter_mut().for_each(|r| r.damage_all = 0.0);
        assert!(!past_peak(&undamaged, 0.99), "a drop without damage");
        assert!(
            !past_peak(
                &rows(&[1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 3.0, 2.9]),
                0.99
            ),
            "within 1.2 × the peak's strain"
        );
        let seed1 = cases()
            .iter()
            .find(|c| c.id == "scatter_bilinear_seed1")
            .unwrap();
        assert_eq!(stop_fraction(seed1), Some(0.99));
    }

    #[test]
    fn stress_at_interpolates_on_the_curve_and_not_beyond_it() {
        let rows = rows(&[(0.0, 0.0), (1.0, 10.0), (2.0, 5.0)]);
        assert_eq!(stress_at(&rows, 0.0), Some(0.0));
        assert_eq!(stress_at(&rows, 0.5), Some(5.0));
        assert_eq!(stress_at(&rows, 1.5), Some(7.5));
        assert_eq!(stress_at(&rows, 2.0), Some(5.0));
        assert_eq!(stress_at(&rows, 2.5), None);
        assert_eq!(stress_at(&rows, -1.0), None);
    }

    /// The faster-settings table gives the gap with and without the
    /// start-up: a transient in the first samples shows in the whole-range
    /// columns and not in the one beyond the start-up.
    #[test]
    fn the_faster_settings_table_leaves_the_start_up_out_of_its_last_gap() {
        let tmp = tempfile::tempdir().expect("temp dir");
        let root = tmp.path();
        let write = |case: &str, points: &[(f64, f64)]| {
            let dir = root.join(case);
            std::fs::create_dir_all(&dir).expect("dir");
            let mut csv = String::from("step,strain,stress_gross_pa\n");
            for (k, (e, s)) in points.iter().enumerate() {
                csv.push_str(&format!("{k},{e},{s}\n"));
            }
            std::fs::write(dir.join("stress_strain.csv"), csv).expect("csv");
        };
        // The reference rises to 10 Pa at ε = 1.0 and falls to 0 at 2.0.
        let reference: Vec<(f64, f64)> = (0..=20)
            .map(|k| (0.1 * k as f64, if k <= 10 { k } else { 20 - k } as f64))
            .collect();
        let mut faster = reference.clone();
        faster[1].1 += 0.5; // the start-up (ε = 0.1 < 0.25 × 1.0)
        faster[15].1 += 0.01; // past the peak
        write("case4_fast", &reference);
        write("case4_8dt", &faster);
        let mut md = String::new();
        fast_section(&mut md, root);
        let line = md
            .lines()
            .find(|l| l.starts_with("| `case4_8dt`"))
            .unwrap_or_else(|| panic!("no case4_8dt line in {md}"));
        assert!(
            line.contains("| 0–200.000 % | 5.00e-2 | 5.00e-2 | 1.00e-3 |"),
            "{line}"
        );
        assert!(md.contains("beyond the start-up"), "{md}");
    }

    /// Seed 1 of a scatter group is compared with the paper-settings run
    /// only once that run has finished: while it is under way its summary
    /// holds the highest stress so far, which is not a peak.
    #[test]
    fn the_scatter_check_waits_for_a_finished_reference() {
        let tmp = tempfile::tempdir().expect("temp dir");
        let root = tmp.path();
        let write = |case: &str, reason: &str, peak: f64, at: f64| {
            let dir = root.join(case);
            std::fs::create_dir_all(&dir).expect("dir");
            let summary = serde_json::json!({
                "end_reason": reason,
                "final_strain": 0.01,
                "peak_stress_pa": peak,
                "peak_stress_net_pa": 1.47 * peak,
                "strain_at_peak": at,
            });
            std::fs::write(dir.join("summary.json"), summary.to_string()).expect("summary");
        };
        let seed = "stress fell below 0.99 of the peak (2.2347 MPa) after the peak";
        write("scatter_bilinear_seed1", seed, 2.2347e6, 0.00489);
        write(
            "reduced_gk_bilinear",
            "interrupted by a signal at step 200000",
            1.2361e6,
            0.00075,
        );
        let mut md = String::new();
        scatter_section(&mut md, root);
        assert!(md.contains("(one seed)"), "{md}");
        assert!(md.contains("not yet (reduced_gk_bilinear"), "{md}");
        write(
            "reduced_gk_bilinear",
            "reached time.end_strain = 0.024",
            2.2e6,
            0.0049,
        );
        let mut md = String::new();
        scatter_section(&mut md, root);
        assert!(md.contains("peak +1.58 %"), "{md}");
    }

    /// The crack is the largest fall after the peak, not a larger wobble
    /// before it, and is read with the broken counts on both sides.
    #[test]
    fn the_crack_is_the_largest_fall_after_the_peak() {
        let mut r = rows(&[
            (0.1, 1.0e6),
            (0.2, 0.2e6), // a fall before the peak: not the crack
            (0.3, 1.6e6),
            (0.4, 1.5e6),
            (0.5, 0.6e6),
            (0.6, 0.5e6),
        ]);
        for (k, row) in r.iter_mut().enumerate() {
            row.broken = 10 * k as u64;
        }
        assert_eq!(crack_through(&r), Some((0.5, 1.5e6, 0.6e6, 30, 40)));
        assert_eq!(crack_through(&r[..3]), None, "nothing after the peak");
        assert_eq!(crack_through(&[]), None);
    }

    /// The damping table appears once an α = 0.2 case has a curve, reads
    /// each run at its own last sample, and gives an end count only for a
    /// finished run (a run under way is marked as such, with no count).
    #[test]
    fn the_damping_table_gives_end_counts_of_finished_runs_only() {
        let tmp = tempfile::tempdir().expect("temp dir");
        let root = tmp.path();
        let write = |case: &str, over: u32, finished: bool| {
            let dir = root.join(case);
            std::fs::create_dir_all(&dir).expect("dir");
            let csv = format!(
                "step,strain,stress_gross_pa,damaged_over_075,damage_notch_zone\n\
                 0,0.0,0.0,0,0.0\n1,0.005,2.2e6,0,0.04\n2,0.012,2.0e6,{over},0.14\n"
            );
            std::fs::write(dir.join("stress_strain.csv"), csv).expect("csv");
            if finished {
                let summary = serde_json::json!({
                    "end_reason": "reached time.end_strain = 0.012",
                    "final_strain": 0.012,
                    "peak_stress_pa": 2.2e6,
                    "peak_stress_net_pa": 3.3e6,
                    "strain_at_peak": 0.005,
                });
                std::fs::write(dir.join("summary.json"), summary.to_string()).expect("summary");
            }
        };
        write("reduced_gk_bilinear_fast", 100, true);
        let mut md = String::new();
        damping_section(&mut md, root);
        assert!(md.is_empty(), "no α = 0.2 run yet: {md}");
        write("reduced_gk_bilinear_damping", 90, false);
        damping_section(&mut md, root);
        let row = |md: &str, what: &str| {
            md.lines()
                .find(|l| l.starts_with("| reduced mastic") && l.contains(what))
                .unwrap_or_else(|| panic!("no {what} row in {md}"))
                .to_string()
        };
        assert!(
            row(&md, "end strain").contains("| 1.200 | 1.200 (in progress, at ε = 1.200 %) |"),
            "{md}"
        );
        assert!(row(&md, "D > 0.75").contains("| 100 | — | 2655 |"), "{md}");
        write("reduced_gk_bilinear_damping", 90, true);
        let mut md = String::new();
        damping_section(&mut md, root);
        assert!(row(&md, "D > 0.75").contains("| 100 | 90 | 2655 |"), "{md}");
        assert!(
            row(&md, "notch-zone").contains("| 14.000 | 14.000 |"),
            "{md}"
        );
        assert!(
            !md.contains("mixture Case 4"),
            "Case 4 at α = 0.2 not run: {md}"
        );
    }

    #[test]
    fn the_area_table_gives_an_end_count_only_for_the_pair_run_to_its_end() {
        let tmp = tempfile::tempdir().expect("temp dir");
        let root = tmp.path();
        let write = |case: &str, over: u32, peak: f64| {
            let dir = root.join(case);
            std::fs::create_dir_all(&dir).expect("dir");
            let csv = format!(
                "step,strain,stress_gross_pa,damaged_over_075,damage_notch_zone\n\
                 0,0.0,0.0,0,0.0\n1,0.0025,{peak},0,0.04\n2,0.0147,{},{over},0.40\n",
                peak * 0.1
            );
            std::fs::write(dir.join("stress_strain.csv"), csv).expect("csv");
            let summary = serde_json::json!({
                "end_reason": "stress fell below 0.1 of the peak",
                "final_strain": 0.0147,
                "peak_stress_pa": peak,
                "peak_stress_net_pa": 1.47 * peak,
                "strain_at_peak": 0.0025,
            });
            std::fs::write(dir.join("summary.json"), summary.to_string()).expect("summary");
        };
        write("case4_16dt", 4041, 3.546e6);
        write("case1_face_peak", 12, 1.618e6);
        let mut md = String::new();
        area_section(&mut md, root);
        let rows = |md: &str, what: &str| -> Vec<String> {
            md.lines()
                .filter(|l| l.starts_with(what))
                .map(str::to_string)
                .collect()
        };
        let case4 = rows(&md, "| mixture Case 4");
        assert_eq!(case4.len(), 4, "{md}");
        assert!(case4[0].contains("| 3.546 | — | figure only |"), "{md}");
        assert!(
            case4[3].contains("D > 0.75 at the end | 4041 | — | 4876 |"),
            "{md}"
        );
        // A pair run to the peak has no end count: its end is a peak stop.
        let case1 = rows(&md, "| mixture Case 1");
        assert_eq!(case1.len(), 3, "{md}");
        assert!(!case1.iter().any(|r| r.contains("D > 0.75")), "{md}");
        write("case4_sphere_area", 4500, 5.1e6);
        let mut md = String::new();
        area_section(&mut md, root);
        assert!(
            rows(&md, "| mixture Case 4")[3].contains("| 4041 | 4500 | 4876 |"),
            "{md}"
        );
    }

    /// A case that stops at its peak (the stress 20 % or 1 % below it)
    /// compares nothing of the test's end: an end-of-test comparison in
    /// such a case would read a run that never got there.
    #[test]
    fn the_to_the_peak_comparisons_are_peak_comparisons() {
        let to_the_peak = |c: &Case| {
            c.set.iter().any(|s| {
                s == "time.stop_below_peak_fraction=0.8"
                    || s == "time.stop_below_peak_fraction=0.99"
            })
        };
        let mut n = 0;
        for list in cases()
            .iter()
            .filter(|c| to_the_peak(c))
            .filter_map(|c| match &c.kind {
                Kind::Specimen(l) => Some(l),
                Kind::Study(_) => None,
            })
        {
            n += 1;
            for c in list {
                assert!(
                    matches!(
                        c.metric,
                        Metric::PeakGross
                            | Metric::PeakNet
                            | Metric::StrainAtPeak
                            | Metric::Over075AtPeakPct
                            | Metric::PeakAgainst(_)
                    ),
                    "{}",
                    c.source
                );
            }
        }
        assert!(n > 5, "{n} cases run to their peak");
    }

    #[test]
    fn a_run_without_a_summary_has_the_sampled_curves_peak_and_nothing_else() {
        let rows = rows(&[(0.001, 1.0e6), (0.002, 3.0e6), (0.003, 2.0e6)]);
        assert_eq!(sampled_peak(&Metric::PeakGross, &rows), Some(3.0));
        assert_eq!(sampled_peak(&Metric::PeakNet, &rows), Some(4.5));
        let at = sampled_peak(&Metric::StrainAtPeak, &rows).expect("strain");
        assert!((at - 0.2).abs() < 1e-12, "{at}");
        assert_eq!(sampled_peak(&Metric::BrokenAtEnd, &rows), None);
        assert_eq!(sampled_peak(&Metric::PeakGross, &[]), None);
    }

    use super::*;

    fn curve(points: &[(f64, f64)]) -> Vec<Sample> {
        points
            .iter()
            .map(|&(strain, stress_pa)| Sample {
                time_s: 0.0,
                strain,
                stress_pa,
                damage: 0.0,
            })
            .collect()
    }

    #[test]
    fn relations_judge_sequences() {
        assert!(Relation::Rises.holds(&[1.0, 2.0, 3.0]));
        assert!(!Relation::Rises.holds(&[1.0, 3.0, 2.0]));
        assert!(Relation::Falls.holds(&[3.0, 2.0]));
        assert!(Relation::SameAsFirst(0.1).holds(&[1.0, 1.05, 0.95]));
        assert!(!Relation::SameAsFirst(0.1).holds(&[1.0, 1.2]));
        assert!(Relation::NotAboveFirst.holds(&[2.0, 1.0, 2.0]));
        assert!(!Relation::NotAboveFirst.holds(&[2.0, 2.1]));
        assert!(Relation::Equals(vec![1e6, 2e6]).holds(&[1.0000005e6, 1.9999e6]));
        assert!(!Relation::Equals(vec![1e6, 2e6]).holds(&[1e6]));
        assert!(Relation::Below(2e6).holds(&[1.9e6]));
        assert!(!Relation::Below(2e6).holds(&[2e6]));
        assert!(!Relation::Rises.holds(&[]), "no variants is not a trend");
        assert!(!Relation::Rises.holds(&[1.0, f64::NAN]));
    }

    #[test]
    fn softening_runs_from_the_peak_to_half_of_it() {
        use super::sweep::softening_strain;
        let c = curve(&[(0.0, 0.0), (1.0, 10.0), (2.0, 8.0), (3.0, 4.0), (4.0, 0.0)]);
        assert_eq!(softening_strain(&c), 2.0);
        // Never below half: to the end.
        let c = curve(&[(0.0, 0.0), (1.0, 10.0), (5.0, 6.0)]);
        assert_eq!(softening_strain(&c), 4.0);
        assert!(softening_strain(&[]).is_nan());
    }

    #[test]
    fn selection_by_id_group_and_all() {
        let ids = |v: Vec<&Case>| v.iter().map(|c| c.id.clone()).collect::<Vec<_>>();
        assert_eq!(ids(select(&["fig07".into()]).unwrap()), ["fig07"]);
        let tp = ids(select(&["two_particle".into()]).unwrap());
        assert_eq!(tp.len(), 7);
        // In the order given, each once.
        let both = ids(select(&["fig07".into(), "two_particle".into()]).unwrap());
        assert_eq!(both[0], "fig07");
        assert_eq!(both.len(), 7);
        let mut sorted = both.clone();
        sorted.sort();
        let mut tp_sorted = tp.clone();
        tp_sorted.sort();
        assert_eq!(sorted, tp_sorted);
        let two = ids(select(&["case1".into(), "fig06".into()]).unwrap());
        assert_eq!(two, ["case1", "fig06"]);
        assert_eq!(select(&["all".into()]).unwrap().len(), cases().len());
        let e = select(&["fig99".into()]).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("fig99") && e.to_string().contains("reduced_gk_brittle"));
    }

    #[test]
    fn case_ids_are_unique_and_folder_safe() {
        let mut ids: Vec<&str> = cases().iter().map(|c| c.id.as_str()).collect();
        ids.sort();
        ids.dedup();
        assert_eq!(ids.len(), cases().len());
        for c in cases() {
            assert!(c
                .id
                .chars()
                .all(|ch| ch.is_ascii_lowercase() || ch.is_ascii_digit() || ch == '_'));
            // A group name never shadows a case id.
            assert!(!cases().iter().any(|o| o.id == c.group), "{}", c.group);
        }
    }

    #[test]
    fn containment_allows_filled_defaults_only() {
        let want: toml::Value = toml::from_str("a = 1\n[b]\nc = \"x\"\n").unwrap();
        let more: toml::Value = toml::from_str("a = 1\nz = 2\n[b]\nc = \"x\"\nd = 3\n").unwrap();
        let other: toml::Value = toml::from_str("a = 2\n[b]\nc = \"x\"\n").unwrap();
        assert!(contained(&want, &more));
        assert!(!contained(&want, &other));
        assert!(!contained(&more, &want));
    }

    #[test]
    fn relative_paths_between_report_and_images() {
        assert_eq!(
            rel(Path::new("docs"), Path::new("docs/results/x/a.png")),
            "results/x/a.png"
        );
        assert_eq!(
            rel(Path::new("out/r"), Path::new("out/img/a.png")),
            "../img/a.png"
        );
    }
}
