//! The report's packing-scatter section: the seeds of each scatter group.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::super::case_state::{published_state, read_rows, summary_of, CaseState, Row};
use super::super::cases::{cases, Case, Metric};
use super::cells::{mean_sd, metric_value};

/// The post-peak stop fraction a case runs with (its
/// `time.stop_below_peak_fraction` override), if it sets one.
pub(crate) fn stop_fraction(case: &Case) -> Option<f64> {
    case.set
        .iter()
        .find_map(|kv| kv.strip_prefix("time.stop_below_peak_fraction="))
        .and_then(|v| v.trim().parse().ok())
}

/// Whether a run's curve so far passes the run's own post-peak stop
/// ([`crate::run::post_peak_stop`]) at `fraction` on its last sample.
pub(crate) fn past_peak(rows: &[Row], fraction: f64) -> bool {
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
pub(crate) fn scatter_section(md: &mut String, root: &Path) {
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

/// The scatter groups: (group, the case at the paper's settings that seed 1
/// is checked against). Their runs use 4Δt with 16× mass (Δt/Δt_c as at the
/// paper's Δt) so five seeds fit in a session; seed 1 against the paper
/// settings' run measures what that costs.
pub const SCATTER: &[(&str, &str)] = &[
    ("scatter_brittle", "reduced_gk_brittle"),
    ("scatter_bilinear", "reduced_gk_bilinear"),
    ("scatter_case4", "case4"),
];
