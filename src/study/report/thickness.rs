//! The report's specimen-thickness section.

use std::path::Path;

use super::super::case_state::{read_rows, summary_of, Row};
use super::super::cases::Metric;
use super::super::cases::MPA;
use super::cells::{metric_value, shown, write_table};

/// The GK-Brittle mastic at four thicknesses, the rest of the specimen the
/// same: (thickness in mm, case).
pub(crate) const THICKNESS_SERIES: &[(f64, &str)] = &[
    (6.25, "reduced_gk_brittle"),
    (12.5, "thickness_12_5mm"),
    (25.0, "thickness_25mm"),
    (50.0, "full_gk_brittle_fast"),
];

/// The sample of a curve's highest gross stress (the first of equals).
pub(crate) fn peak_index(rows: &[Row]) -> Option<usize> {
    rows.iter()
        .enumerate()
        .rev()
        .max_by(|a, b| a.1.stress_gross_pa.total_cmp(&b.1.stress_gross_pa))
        .map(|(k, _)| k)
}

/// The crack of a GK-Brittle curve: the largest fall of the stress between
/// two samples after the peak, as (strain after it, stress before, stress
/// after, broken before, broken after).
pub(crate) fn crack_through(rows: &[Row]) -> Option<(f64, f64, f64, u64, u64)> {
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
pub(crate) fn thickness_section(md: &mut String, root: &Path) {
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
