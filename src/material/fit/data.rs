//! Dynamic modulus data from a CSV whose header names each column and
//! its unit: `temperature [°C]`, `frequency [Hz]`, `dynamic_modulus
//! [MPa]` and, optionally, `phase_angle [deg]` (units in brackets or
//! parentheses; °C, C, °F, F, K; Hz, rad/s; Pa, kPa, MPa, GPa, psi, ksi;
//! deg, rad).

use std::path::Path;

use crate::units::CELSIUS_ZERO;

/// One measurement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DataPoint {
    /// The test temperature, K.
    pub temperature_k: f64,
    /// The loading frequency, Hz.
    pub frequency_hz: f64,
    /// |E*|, Pa.
    pub modulus_pa: f64,
    /// φ, rad (absent: not measured).
    pub phase_rad: Option<f64>,
}

/// The distinct temperatures of `data`, coldest first.
pub fn temperatures(data: &[DataPoint]) -> Vec<f64> {
    let mut t: Vec<f64> = data.iter().map(|d| d.temperature_k).collect();
    t.sort_by(f64::total_cmp);
    t.dedup();
    t
}

/// A header cell's name and unit: `name [unit]`, `name (unit)`.
fn name_and_unit(cell: &str) -> (String, String) {
    let c = cell.trim();
    for (open, close) in [('[', ']'), ('(', ')')] {
        if let (Some(a), Some(b)) = (c.find(open), c.rfind(close)) {
            if a < b {
                return (c[..a].trim().to_lowercase(), c[a + 1..b].trim().to_string());
            }
        }
    }
    (c.to_lowercase(), String::new())
}

/// The value of `v` in `unit` converted to SI (K, Hz, Pa, rad); `None`
/// for a unit that quantity does not take.
fn to_si(quantity: &str, unit: &str, v: f64) -> Option<f64> {
    let psi = 6_894.757_293_168;
    Some(match (quantity, unit) {
        ("temperature", "°C" | "C" | "degC" | "ºC") => v + CELSIUS_ZERO,
        ("temperature", "°F" | "F" | "degF") => (v - 32.0) * 5.0 / 9.0 + CELSIUS_ZERO,
        ("temperature", "K") => v,
        ("frequency", "Hz") => v,
        ("frequency", "rad/s") => v / (2.0 * std::f64::consts::PI),
        ("dynamic_modulus", "Pa") => v,
        ("dynamic_modulus", "kPa") => v * 1e3,
        ("dynamic_modulus", "MPa") => v * 1e6,
        ("dynamic_modulus", "GPa") => v * 1e9,
        ("dynamic_modulus", "psi") => v * psi,
        ("dynamic_modulus", "ksi") => v * psi * 1e3,
        ("phase_angle", "deg" | "°" | "degree" | "degrees") => v.to_radians(),
        ("phase_angle", "rad") => v,
        _ => return None,
    })
}

/// The quantity a header name stands for.
fn quantity_of(name: &str) -> Option<&'static str> {
    Some(match name {
        "temperature" | "t" | "temp" => "temperature",
        "frequency" | "f" | "freq" => "frequency",
        "dynamic_modulus" | "modulus" | "|e*|" | "e*" | "dynamic modulus" => "dynamic_modulus",
        "phase_angle" | "phase" | "phi" | "φ" | "phase angle" => "phase_angle",
        _ => return None,
    })
}

/// Read and check a dynamic modulus CSV; an error naming the row or
/// column that is wrong.
pub fn read_csv(path: &Path) -> Result<Vec<DataPoint>, String> {
    let text = crate::io::read_text_bounded(path).map_err(|e| e.to_string())?;
    parse_csv(&text)
}

/// [`read_csv`] on the file's text.
pub fn parse_csv(text: &str) -> Result<Vec<DataPoint>, String> {
    // A spreadsheet's byte-order mark is no part of the first column's name.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut rows = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let (_, header) = rows.next().ok_or("empty file: no header")?;
    // Commas, or semicolons where a spreadsheet wrote them (decimal points
    // stay points: "4,5" is two cells).
    let sep = if !header.contains(',') && header.contains(';') {
        ';'
    } else {
        ','
    };
    let columns = header_columns(header, sep)?;
    let find = |q: &str| {
        columns
            .iter()
            .position(|c| c.as_ref().is_some_and(|c| c.0 == q))
    };
    let phase_col = find("phase_angle");
    let mut data = Vec::new();
    for (line, row) in rows {
        let cells: Vec<&str> = row.split(sep).collect();
        let value = |q: &str| -> Result<f64, String> {
            let i = find(q).expect("checked");
            let (_, unit) = columns[i].as_ref().expect("checked");
            let raw = cells.get(i).map(|s| s.trim()).unwrap_or("");
            let v: f64 = raw
                .parse()
                .map_err(|_| format!("line {}: {q} `{raw}` is not a number", line + 1))?;
            if !v.is_finite() {
                return Err(format!("line {}: {q} is not finite", line + 1));
            }
            Ok(to_si(q, unit, v).expect("unit checked"))
        };
        let d = DataPoint {
            temperature_k: value("temperature")?,
            frequency_hz: value("frequency")?,
            modulus_pa: value("dynamic_modulus")?,
            phase_rad: phase_col.map(|_| value("phase_angle")).transpose()?,
        };
        check_row(&d, &data, line + 1)?;
        data.push(d);
    }
    if data.is_empty() {
        return Err("no data rows".into());
    }
    // A master curve needs each temperature's slope, not one point of it.
    for t in temperatures(&data) {
        let n = data.iter().filter(|d| d.temperature_k == t).count();
        if n < 3 {
            return Err(format!(
                "{:.2} °C has {n} frequency(ies): each temperature needs at least 3 to place it on the master curve",
                t - CELSIUS_ZERO
            ));
        }
    }
    Ok(data)
}

/// A row's values and its place among the rows before it (`line`, 1-based).
fn check_row(d: &DataPoint, data: &[DataPoint], line: usize) -> Result<(), String> {
    if d.temperature_k <= 0.0 {
        return Err(format!(
            "line {}: a temperature at or below absolute zero",
            line
        ));
    }
    if d.frequency_hz <= 0.0 {
        return Err(format!("line {}: the frequency must be positive", line));
    }
    if d.modulus_pa <= 0.0 {
        return Err(format!(
            "line {}: |E*| must be positive, got {} Pa",
            line, d.modulus_pa
        ));
    }
    if let Some(p) = d.phase_rad {
        if !(0.0..=std::f64::consts::FRAC_PI_2).contains(&p) {
            return Err(format!(
                "line {}: a phase angle of {:.2}° is outside 0–90° (a viscoelastic solid or fluid lags by 0 to 90°)",
                line,
                p.to_degrees()
            ));
        }
    }
    // Within a temperature's block the frequencies run one way.
    let block: Vec<&DataPoint> = data
        .iter()
        .rev()
        .take_while(|p: &&DataPoint| p.temperature_k == d.temperature_k)
        .collect();
    if block.iter().any(|p| p.frequency_hz == d.frequency_hz) {
        return Err(format!(
            "line {}: frequency {} Hz at this temperature is listed twice",
            line, d.frequency_hz
        ));
    }
    if block.len() >= 2 {
        let rising = block[0].frequency_hz > block[1].frequency_hz;
        if (d.frequency_hz > block[0].frequency_hz) != rising {
            return Err(format!(
                "line {}: the frequencies at {:.2} °C are not monotonic ({} Hz after {} Hz)",
                line,
                d.temperature_k - CELSIUS_ZERO,
                d.frequency_hz,
                block[0].frequency_hz
            ));
        }
    }
    if data
        .iter()
        .any(|p: &DataPoint| p.temperature_k == d.temperature_k)
        && data
            .last()
            .is_some_and(|p| p.temperature_k != d.temperature_k)
    {
        return Err(format!(
            "line {}: temperature {:.2} °C appears in two separate blocks; list each temperature's rows together",
            line,
            d.temperature_k - CELSIUS_ZERO
        ));
    }
    Ok(())
}

/// The quantity and unit of each header cell (`None`: a column not read).
#[allow(clippy::type_complexity)]
fn header_columns(header: &str, sep: char) -> Result<Vec<Option<(&'static str, String)>>, String> {
    let mut columns: Vec<Option<(&'static str, String)>> = Vec::new();
    for cell in header.split(sep) {
        let (name, unit) = name_and_unit(cell);
        columns.push(quantity_of(&name).map(|q| (q, unit)));
    }
    let find = |q: &str| {
        columns
            .iter()
            .position(|c| c.as_ref().is_some_and(|c| c.0 == q))
    };
    // The chain is fitted to the complex modulus: φ is needed too.
    let need = ["temperature", "frequency", "dynamic_modulus", "phase_angle"];
    for q in need {
        if columns.iter().flatten().filter(|c| c.0 == q).count() > 1 {
            return Err(format!(
                "header `{}`: two {q} columns; keep one",
                header.trim()
            ));
        }
    }
    let missing: Vec<&str> = need.iter().copied().filter(|q| find(q).is_none()).collect();
    if !missing.is_empty() {
        return Err(format!(
            "header `{}`: missing column(s) {} (expected e.g. `temperature [°C], frequency [Hz], dynamic_modulus [MPa], phase_angle [deg]`)",
            header.trim(),
            missing.join(", ")
        ));
    }
    for c in columns.iter().flatten() {
        if to_si(c.0, &c.1, 1.0).is_none() {
            return Err(format!(
                "column {}: unit `{}` unknown or missing (give it in brackets, e.g. `{} [{}]`)",
                c.0,
                c.1,
                c.0,
                match c.0 {
                    "temperature" => "°C",
                    "frequency" => "Hz",
                    "dynamic_modulus" => "MPa",
                    _ => "deg",
                }
            ));
        }
    }
    Ok(columns)
}
