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
use std::path::{Path, PathBuf};

use super::case_state::{
    last_strain, load, published_state, same_scene, shorter_end, specimen_state, study_state,
    CaseState, Loaded, SHORT_MARKER, STALE_MARKER,
};
use super::report::write_report;
use super::sweep::{self, Status};
use crate::error::{Error, Result};
use crate::run::{self, Backend, RunOptions};
use crate::scene;

pub use super::cases::{
    case, cases, Case, Compare, Kind, Metric, PaperValue, Quantity, Relation, Trend,
};

/// The checkpoint interval of a case run when none is given, steps: about
/// 2.5 minutes of the reduced mastic on two cores, so an interrupted case
/// loses little and a checkpoint (≈ 10 MB) is not written too often.
pub const DEFAULT_CHECKPOINT_EVERY: u64 = 100_000;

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
    /// Publish from a dirty tree or binary anyway (scratch publications;
    /// see [`super::publish_guard`]).
    pub allow_dirty: bool,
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

/// `gkdem reproduce --list` for the `chosen` cases: one line each with its
/// figures, estimated cost and state (and the published state). A fresh
/// checkout has no run folders but ships the published results, so they
/// are read from the checkout without `--publish` too.
pub fn list_table(chosen: &[&Case], opts: &ReproduceOptions) -> Result<String> {
    let mut out = format!(
        "{:<32} {:<36} {:>22}  status\n",
        "case", "figures", "steps, updates (est.)"
    );
    let mut listed = opts.clone();
    if listed.publish.is_none() {
        listed.publish = checkout_publish_dir(&listed.scenarios);
    }
    for (c, st, published) in list(&listed)? {
        if !chosen.iter().any(|x| x.id == c.id) {
            continue;
        }
        let cost = match cost(c, opts)? {
            Some((steps, updates)) => format!("{steps:.1e}, {updates:.1e}"),
            None => "seconds".into(),
        };
        out.push_str(&format!(
            "{:<32} {:<36} {cost:>22}  {}",
            c.id,
            c.figures,
            st.text()
        ));
        if let Some(p) = published {
            out.push_str(&format!("; published: {}", p.text()));
        }
        out.push('\n');
    }
    Ok(out)
}

/// The error of a `reproduce` whose `failures` (case id, error) are not
/// empty, out of `cases` cases.
pub fn failures_error(failures: &BTreeMap<&str, String>, cases: usize) -> Option<Error> {
    (!failures.is_empty()).then(|| {
        Error::Run(format!(
            "{} of {cases} cases failed:\n  {}",
            failures.len(),
            failures
                .iter()
                .map(|(k, v)| format!("{k}: {v}"))
                .collect::<Vec<_>>()
                .join("\n  ")
        ))
    })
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
    if let Some(p) = &opts.publish {
        super::publish_guard::check(p, opts.allow_dirty)?;
    }
    publish_checked(cases, opts)
}

/// [`refresh_report`] once the publication has passed the guard: [`run`]
/// checks once, before its first case, as its own publications make the
/// tree dirty (they are committed after the run).
fn publish_checked(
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
    // of another scene, a failed case (without --fresh), one running now;
    // and a publication no commit would rebuild.
    if let Some(p) = &opts.publish {
        super::publish_guard::check(p, opts.allow_dirty)?;
    }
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
                for (_, kept) in publish_checked(&[c], opts)?.1 {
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
        for (_, kept) in publish_checked(&[c], opts)?.1 {
            notify(c, Notice::Warning(&kept));
        }
        if run::signal::interrupted() {
            return Err(Error::Interrupted(format!(
                "interrupted after case {}; run `gkdem reproduce` again to go on",
                c.id
            )));
        }
    }
    let (report, _) = publish_checked(&[], opts)?;
    Ok((report, failures))
}

#[cfg(test)]
#[path = "reproduce_tests.rs"]
mod tests;
