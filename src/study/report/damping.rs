//! The report's local-damping section.

use std::path::Path;

use super::super::case_state::{read_rows, summary_of};
use super::super::cases::Metric;
use super::cells::{metric_value, write_table};

/// Local damping α = 0.7 (the scenes') against 0.2: (specimen, the α = 0.7
/// case, the α = 0.2 case, the paper's count of contacts with D > 0.75 at
/// the end over the damage-capable types).
pub(crate) const DAMPING_PAIRS: &[(&str, &str, &str, f64)] = &[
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
pub(crate) fn damping_section(md: &mut String, root: &Path) {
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
