//! `gkdem collect` on a sweep of a lab scene: one row per finished variant
//! with the test's peak, its index and what it was computed from, and the
//! variants' records overlaid (load against load-line displacement, or
//! against CMOD for the DCT).

use std::fmt::Write as _;
use std::path::Path;

use std::collections::BTreeMap;

use super::sweep_status::{finished_summary, md_escape, md_row};
use crate::error::{Error, Result};
use crate::output::{self, lab_plot};
use crate::units::CELSIUS_ZERO;

/// The manifest's parts a lab collect reads.
pub(super) struct Collect<'a> {
    pub name: &'a str,
    pub title: &'a str,
    pub keys: &'a [String],
    pub variants: Vec<LabVariant<'a>>,
}

/// A variant as the manifest lists it.
pub(super) struct LabVariant<'a> {
    pub index: usize,
    pub name: &'a str,
    pub label: &'a str,
    pub params: &'a BTreeMap<String, String>,
}

/// The columns after the swept values: summary fields, then the index's.
const LAB_METRICS: [&str; 14] = [
    "scene",
    "test",
    "backend",
    "temperature_c",
    "peak_load_n",
    "displacement_at_peak_m",
    "index_name",
    "index_value",
    "fracture_energy_j_per_m2",
    "index_flags",
    "final_damage",
    "steps",
    "wall_s",
    "end_reason",
];

fn cell(j: &serde_json::Value, key: &str) -> String {
    let text = |v: &serde_json::Value| match v {
        serde_json::Value::String(s) => s.clone(),
        serde_json::Value::Null => String::new(),
        other => other.to_string(),
    };
    let index = &j["index"];
    match key {
        "temperature_c" => j["temperature_k"]
            .as_f64()
            .map_or(String::new(), |k| format!("{}", k - CELSIUS_ZERO)),
        "index_name" => text(&index["name"]),
        // An undefined index says why in place of a value.
        "index_value" => match index.get("undefined") {
            Some(why) => {
                let why = text(why);
                format!(
                    "undefined: {}",
                    why.strip_prefix("undefined: ").unwrap_or(&why)
                )
            }
            None => text(&index["value"]),
        },
        "fracture_energy_j_per_m2" => text(&index["fracture_energy_j_per_m2"]),
        "index_flags" => index["flags"]
            .as_array()
            .map(|f| f.iter().map(text).collect::<Vec<_>>().join("; "))
            .unwrap_or_default(),
        _ => text(&j[key]),
    }
}

/// A variant's record from its `load_displacement.csv`, in mm and kN,
/// against CMOD for the DCT.
fn record(dir: &Path, dct: bool) -> Vec<(f64, f64)> {
    let Ok(mut r) = csv::Reader::from_path(dir.join("load_displacement.csv")) else {
        return Vec::new();
    };
    let Ok(h) = r.headers().cloned() else {
        return Vec::new();
    };
    let col = |n: &str| h.iter().position(|c| c == n);
    let (Some(x), Some(y)) = (
        col(if dct { "cmod_m" } else { "displacement_m" }),
        col("load_n"),
    ) else {
        return Vec::new();
    };
    r.records()
        .filter_map(|rec| {
            let rec = rec.ok()?;
            let v = |i: usize| rec.get(i)?.parse::<f64>().ok();
            Some((v(x)? * 1e3, v(y)? * 1e-3))
        })
        .collect()
}

/// Write `results.csv`, `results.md` and `overlay.png` from the finished
/// variants; returns how many were collected.
pub(super) fn collect(dir: &Path, m: &Collect) -> Result<usize> {
    let header: Vec<String> = ["index", "label"]
        .iter()
        .map(|s| s.to_string())
        .chain(m.keys.iter().cloned())
        .chain(LAB_METRICS.iter().map(|s| s.to_string()))
        .collect();
    let csv_err = |e: csv::Error| Error::Output {
        path: dir.join("results.csv"),
        message: e.to_string(),
    };
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(&header).map_err(csv_err)?;
    let title = if m.title.is_empty() { m.name } else { m.title };
    let mut md = format!(
        "# {}\n\n| {} |\n|{}|\n",
        md_escape(title),
        header
            .iter()
            .map(|h| md_escape(h))
            .collect::<Vec<_>>()
            .join(" | "),
        header.iter().map(|_| "---").collect::<Vec<_>>().join("|")
    );
    let mut curves = Vec::new();
    let mut dct = false;
    for v in &m.variants {
        let vdir = dir.join(v.name);
        let Some(j) = finished_summary(&vdir) else {
            continue;
        };
        let mut row = vec![v.index.to_string(), v.label.to_string()];
        row.extend(
            m.keys
                .iter()
                .map(|k| v.params.get(k).cloned().unwrap_or_default()),
        );
        row.extend(LAB_METRICS.iter().map(|k| cell(&j, k)));
        w.write_record(&row).map_err(csv_err)?;
        let _ = writeln!(md, "{}", md_row(&row));
        dct = j["test"].as_str() == Some("dct");
        curves.push(lab_plot::LabCurve {
            label: v.label.to_string(),
            points: record(&vdir, dct),
        });
    }
    let bytes = w.into_inner().map_err(|e| Error::Output {
        path: dir.join("results.csv"),
        message: e.to_string(),
    })?;
    output::write_atomic(&dir.join("results.csv"), &bytes)?;
    output::write_atomic(&dir.join("results.md"), md.as_bytes())?;
    if !curves.is_empty() {
        let x = if dct {
            "CMOD (mm)"
        } else {
            "load-line displacement (mm)"
        };
        lab_plot::overlay(&dir.join("overlay.png"), title, x, &curves)?;
    }
    Ok(curves.len())
}
