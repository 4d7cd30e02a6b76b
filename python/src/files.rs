//! Readers of a run folder's own files for the Python layer: the sample
//! CSVs (`stress_strain.csv`, `load_displacement.csv`, `damage.csv`) and the
//! ASCII VTU snapshots. Numbers are parsed by Rust's correctly rounded
//! parser (the files hold shortest round-trip or fixed-digit text), so a
//! value read here is the value the file holds, bit for bit.
//!
//! Each array is returned as little-endian bytes in a Python `bytes`
//! object; `numpy.frombuffer` makes it an array without copying. The VTU
//! arrays are parsed straight into that object's memory (one pass from the
//! file, no copy after); the CSV columns once through a Rust vector (they
//! are small: one row per sample).

use std::path::{Path, PathBuf};

use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};

use crate::errors::to_py;

fn bad(path: &Path, what: String) -> gkdem::Error {
    gkdem::Error::Output {
        path: path.to_path_buf(),
        message: what,
    }
}

fn read_text(path: &Path) -> gkdem::Result<String> {
    std::fs::read_to_string(path).map_err(|e| gkdem::Error::io(path, e))
}

/// A numeric CSV with a header line: `[(name, dtype, bytes)]` per column.
/// A column whose every entry is an integer is `<i8`, else `<f8` (an empty
/// entry is NaN).
#[pyfunction]
pub fn read_csv<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyList>> {
    let cols = py.detach(|| parse_csv(&path)).map_err(|e| to_py(py, e))?;
    let out = PyList::empty(py);
    for (name, col) in cols {
        let (dtype, bytes) = match col {
            Column::Int(v) => (
                "<i8",
                PyBytes::new(py, &le_bytes(v.iter().map(|x| x.to_le_bytes()))),
            ),
            Column::Float(v) => (
                "<f8",
                PyBytes::new(py, &le_bytes(v.iter().map(|x| x.to_le_bytes()))),
            ),
        };
        out.append((name, dtype, bytes))?;
    }
    Ok(out)
}

fn le_bytes(it: impl Iterator<Item = [u8; 8]>) -> Vec<u8> {
    it.flatten().collect()
}

enum Column {
    Int(Vec<i64>),
    Float(Vec<f64>),
}

fn parse_csv(path: &Path) -> gkdem::Result<Vec<(String, Column)>> {
    let text = read_text(path)?;
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header = lines
        .next()
        .ok_or_else(|| bad(path, "empty file (no header line)".into()))?;
    let names: Vec<String> = header.split(',').map(|s| s.trim().to_string()).collect();
    let mut raw: Vec<Vec<&str>> = vec![Vec::new(); names.len()];
    for (k, line) in lines.enumerate() {
        let fields: Vec<&str> = line.split(',').collect();
        if fields.len() != names.len() {
            return Err(bad(
                path,
                format!(
                    "line {}: {} fields where the header has {} (a truncated or edited file?)",
                    k + 2,
                    fields.len(),
                    names.len()
                ),
            ));
        }
        for (c, f) in fields.into_iter().enumerate() {
            raw[c].push(f.trim());
        }
    }
    let mut out = Vec::with_capacity(names.len());
    for (name, tokens) in names.into_iter().zip(raw) {
        let ints: Option<Vec<i64>> = tokens.iter().map(|t| t.parse::<i64>().ok()).collect();
        let col = match ints {
            Some(v) if !v.is_empty() => Column::Int(v),
            _ => Column::Float(
                tokens
                    .iter()
                    .enumerate()
                    .map(|(k, t)| number(path, &name, k, t))
                    .collect::<gkdem::Result<_>>()?,
            ),
        };
        out.push((name, col));
    }
    Ok(out)
}

fn number(path: &Path, column: &str, row: usize, t: &str) -> gkdem::Result<f64> {
    if t.is_empty() {
        return Ok(f64::NAN);
    }
    t.parse::<f64>().map_err(|_| {
        bad(
            path,
            format!("line {}, column `{column}`: `{t}` is not a number", row + 2),
        )
    })
}

/// One `<DataArray>` of a VTU file.
struct DataArray<'a> {
    section: &'static str,
    name: String,
    vtk_type: String,
    components: usize,
    body: &'a str,
}

/// The sections a DataArray can sit in, as the Python layer names them.
const SECTIONS: [(&str, &str); 5] = [
    ("<FieldData", "field"),
    ("<Points", "points"),
    ("<Cells", "cells"),
    ("<PointData", "point_data"),
    ("<CellData", "cell_data"),
];

fn attribute(tag: &str, key: &str) -> Option<String> {
    let pat = format!(" {key}=\"");
    let start = tag.find(&pat)? + pat.len();
    let len = tag[start..].find('"')?;
    Some(tag[start..start + len].to_string())
}

fn data_arrays<'a>(path: &Path, text: &'a str) -> gkdem::Result<Vec<DataArray<'a>>> {
    if !text.contains("<VTKFile") {
        return Err(bad(path, "not a VTK XML file (no <VTKFile>)".into()));
    }
    // Every section tag's position, once: an array sits in the last one
    // opened before it (a backward search per array would rescan the file
    // for every tag a file lacks).
    let mut sections: Vec<(usize, &'static str)> = SECTIONS
        .iter()
        .flat_map(|(tag, name)| text.match_indices(tag).map(move |(i, _)| (i, *name)))
        .collect();
    sections.sort_unstable();
    let mut out = Vec::new();
    let mut at = 0;
    while let Some(rel) = text[at..].find("<DataArray") {
        let open = at + rel;
        let k = sections.partition_point(|(i, _)| *i < open);
        let section = if k == 0 { "unknown" } else { sections[k - 1].1 };
        let tag_end = open
            + text[open..]
                .find('>')
                .ok_or_else(|| bad(path, "a <DataArray> tag is not closed".into()))?;
        let tag = &text[open..tag_end];
        let close = tag_end
            + text[tag_end..].find("</DataArray>").ok_or_else(|| {
                bad(
                    path,
                    "a <DataArray> has no </DataArray> (truncated?)".into(),
                )
            })?;
        let name = attribute(tag, "Name").unwrap_or_default();
        if attribute(tag, "format").as_deref() != Some("ascii") {
            return Err(bad(
                path,
                format!("array `{name}`: only format=\"ascii\" (what gkdem writes) is read"),
            ));
        }
        let components = attribute(tag, "NumberOfComponents")
            .map_or(Ok(1), |c| c.parse::<usize>())
            .map_err(|_| bad(path, format!("array `{name}`: bad NumberOfComponents")))?;
        out.push(DataArray {
            section,
            name,
            vtk_type: attribute(tag, "type").unwrap_or_default(),
            components: components.max(1),
            body: &text[tag_end + 1..close],
        });
        at = close + "</DataArray>".len();
    }
    Ok(out)
}

/// The NumPy dtype and byte width of a VTK type.
fn dtype(vtk: &str) -> Option<(&'static str, usize)> {
    Some(match vtk {
        "Float64" => ("<f8", 8),
        "Float32" => ("<f4", 4),
        "Int64" => ("<i8", 8),
        "Int32" => ("<i4", 4),
        "UInt64" => ("<u8", 8),
        "UInt32" => ("<u4", 4),
        "UInt8" => ("|u1", 1),
        "Int8" => ("|i1", 1),
        _ => return None,
    })
}

/// Parse `body`'s tokens into `buf` as `vtk` values, little-endian.
fn fill(vtk: &str, body: &str, buf: &mut [u8]) -> Result<(), String> {
    macro_rules! put {
        ($t:ty, $w:expr) => {
            for (tok, out) in body.split_ascii_whitespace().zip(buf.chunks_exact_mut($w)) {
                let v: $t = tok.parse().map_err(|_| format!("`{tok}` is not a {vtk}"))?;
                out.copy_from_slice(&v.to_le_bytes());
            }
        };
    }
    match vtk {
        "Float64" => put!(f64, 8),
        "Float32" => put!(f32, 4),
        "Int64" => put!(i64, 8),
        "Int32" => put!(i32, 4),
        "UInt64" => put!(u64, 8),
        "UInt32" => put!(u32, 4),
        "UInt8" => put!(u8, 1),
        "Int8" => put!(i8, 1),
        _ => return Err(format!("type `{vtk}` is not read")),
    }
    Ok(())
}

/// A VTU file's arrays: `{section: {name: (dtype, components, bytes)}}`
/// with sections `field`, `points`, `cells`, `point_data`, `cell_data`.
#[pyfunction]
pub fn read_vtu<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let text = py.detach(|| read_text(&path)).map_err(|e| to_py(py, e))?;
    let arrays = data_arrays(&path, &text).map_err(|e| to_py(py, e))?;
    let out = PyDict::new(py);
    for a in arrays {
        let (dt, width) = dtype(&a.vtk_type).ok_or_else(|| {
            to_py(
                py,
                bad(
                    &path,
                    format!("array `{}`: type `{}` is not read", a.name, a.vtk_type),
                ),
            )
        })?;
        let n = a.body.split_ascii_whitespace().count();
        if n % a.components != 0 {
            return Err(to_py(
                py,
                bad(
                    &path,
                    format!(
                        "array `{}`: {n} values for {} components",
                        a.name, a.components
                    ),
                ),
            ));
        }
        let mut failed = None;
        let bytes = PyBytes::new_with(py, n * width, |buf| {
            failed = fill(&a.vtk_type, a.body, buf).err();
            Ok(())
        })?;
        if let Some(why) = failed {
            return Err(to_py(py, bad(&path, format!("array `{}`: {why}", a.name))));
        }
        let section = match out.get_item(a.section)? {
            Some(d) => d.cast_into::<PyDict>()?,
            None => {
                let d = PyDict::new(py);
                out.set_item(a.section, &d)?;
                d
            }
        };
        section.set_item(a.name, (dt, a.components, bytes))?;
    }
    Ok(out)
}
