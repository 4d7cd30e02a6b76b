//! `RESULTS.md`: the report `gkdem reproduce` writes from the published
//! cases, one file per section beside this one (the case-by-case tables
//! here; the faster settings, counts, area, thickness, damping and scatter
//! sections and the figure layouts in their files).

pub(crate) mod area;
mod cells;
pub(crate) mod counts;
pub(crate) mod damping;
pub(crate) mod fast;
pub(crate) mod layouts;
pub(crate) mod scatter;
pub(crate) mod thickness;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::error::Result;

use super::case_state::{
    hms, past_its_peak, published_state, study_results, summary_of, CaseState, VariantResult,
};
use super::cases::{cases, Case, Compare, Kind, Metric, PaperValue, Trend};
use area::area_section;
use cells::{metric_value, shown};
use counts::counts_section;
use damping::damping_section;
use fast::fast_section;
use layouts::draw_layouts;
use scatter::scatter_section;
use thickness::thickness_section;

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

pub(crate) fn metric_name(m: &Metric) -> String {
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

/// The paper value, gkdem's, and the difference (with `**` past 10 %).
pub(crate) fn compare_cells(c: &Compare, v: Option<f64>) -> (String, String, String) {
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

pub(crate) fn paper_text(p: &PaperValue) -> String {
    match p {
        PaperValue::Number(x) => shown(*x),
        PaperValue::Range(lo, hi) => format!("{} to {}", shown(*lo), shown(*hi)),
        PaperValue::Figure(f) => f.to_string(),
    }
}

/// Path of `target` relative to the folder `base` (both under one root).
pub(crate) fn rel(base: &Path, target: &Path) -> String {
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
    status_table(&mut md, root);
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
        case_section(&mut md, c, root, base);
    }
    crate::io::write_atomic(report, md.as_bytes())
}

/// The status table: every case with its state, steps, wall time and rate.
fn status_table(md: &mut String, root: &Path) {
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
}

/// A case's section: its title and settings, its comparison (a study's
/// trends or a specimen's figures against the paper's) and its notes.
fn case_section(md: &mut String, c: &Case, root: &Path, base: &Path) {
    let dir = root.join(&c.id);
    let st = published_state(c, &dir);
    if st == CaseState::NotRun || c.group.starts_with("scatter") {
        return;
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
        Kind::Study(trends) => study_table(md, c, trends, &dir, base),
        // A stale case's figures belong to another scene: not compared.
        Kind::Specimen(_) if matches!(st, CaseState::Stale(_)) => {}
        Kind::Specimen(compares) => specimen_table(md, c, compares, &st, root, base),
    }
    if let Ok(notes) = std::fs::read_to_string(dir.join("notes.md")) {
        let _ = writeln!(md, "\n{}", notes.trim_end());
    }
}

/// A study's trends against the paper's, variant by variant.
fn study_table(md: &mut String, c: &Case, trends: &[Trend], dir: &Path, base: &Path) {
    let results = study_results(dir);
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

/// A specimen case's settings line and its figures against the paper's.
fn specimen_table(
    md: &mut String,
    c: &Case,
    compares: &[Compare],
    st: &CaseState,
    root: &Path,
    base: &Path,
) {
    let dir = root.join(&c.id);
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
        let comparable =
            matches!(st, CaseState::Finished { .. }) || (peak_metric && past_its_peak(&dir));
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
