//! The report's specimen-counts section: particles and contacts against the paper's Table 6.

use super::super::case_state::summary_of;
use super::cells::write_table;
use std::path::Path;

/// The specimens whose counts the paper gives: (specimen, cases run on it
/// with the shipped packing (the first published one is read), particles,
/// inter-particle contacts, Table 6's rows by `contacts_by_type` key).
pub(crate) type SpecimenCounts = (
    &'static str,
    &'static [&'static str],
    f64,
    f64,
    &'static [(&'static str, f64)],
);
pub(crate) const SPECIMEN_COUNTS: &[SpecimenCounts] = &[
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
pub(crate) fn counts_section(md: &mut String, root: &Path) {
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
