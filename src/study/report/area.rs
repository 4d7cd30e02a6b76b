//! The report's contact-area section: the face and the sphere reading side by side.

use std::path::Path;

use super::super::case_state::summary_of;
use super::super::cases::Metric;
use super::cells::{metric_value, shown, write_table};

/// The two readings of A_c side by side, each pair run to the same end.
pub(crate) struct AreaPair {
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

pub(crate) const AREA_PAIRS: &[AreaPair] = &[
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
pub(crate) fn area_section(md: &mut String, root: &Path) {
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
