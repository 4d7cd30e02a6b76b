//! The report's faster-settings section: each faster setting's curve against its reference.

use super::super::case_state::{read_rows, Row};
use super::super::cases::MPA;
use std::fmt::Write as _;
use std::path::Path;

/// The faster settings against the paper's, case by case: (faster case,
/// the paper-settings case).
pub(crate) const FAST_PAIRS: &[(&str, &str)] = &[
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
pub(crate) const STARTUP_FRACTION_OF_PEAK_STRAIN: f64 = 0.25;

/// Stress at `strain` on a curve sampled at rising strains (linear between
/// samples; `None` outside it).
pub(crate) fn stress_at(rows: &[Row], strain: f64) -> Option<f64> {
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
pub(crate) fn fast_section(md: &mut String, root: &Path) {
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
