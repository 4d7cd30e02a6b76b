//! A strength or fracture energy given at one value or as a table by
//! temperature (`tensile_strength = { "5 °C" = "7.1 MPa", "25 °C" = "4.3 MPa" }`),
//! read at the scene's `loading.temperature`.
//!
//! Strengths and fracture energies do not follow time–temperature
//! superposition (they are not times), so a material's shift law cannot
//! move them: a user who has them at several temperatures gives them as a
//! table. Between the table's temperatures the value is interpolated
//! linearly in T: it never overshoots the measured values and needs no
//! more than two rows. Outside the table nothing is extrapolated — the run
//! is refused with the table's span — because a strength beyond the
//! measured range is a guess the user should make explicitly.

use std::fmt;
use std::marker::PhantomData;

use serde::de::{self, Deserializer, MapAccess, Visitor};
use serde::Deserialize;

use super::context::Ctx;
use crate::error::Result;
use crate::units::{parse_quantity, Dimension, Quantity, Temperature};

/// Two temperatures closer than this (K) are the same row; a table of one
/// row holds at its own temperature within it.
const SAME_TEMPERATURE_K: f64 = 1e-9;

/// One value, or values by temperature (SI), sorted by temperature.
#[derive(Debug, Clone, PartialEq)]
pub enum ByTemperature<D: Dimension> {
    /// The same at every temperature.
    One(Quantity<D>),
    /// (temperature, value) rows, sorted by temperature, at least one.
    Table(Vec<(Temperature, Quantity<D>)>),
}

impl<D: Dimension> ByTemperature<D> {
    /// The value at `temperature` (SI), `key` naming the field in errors.
    /// A table needs a temperature inside its span.
    pub(super) fn at(&self, cx: &Ctx, key: &str, temperature: Option<Temperature>) -> Result<f64> {
        let rows = match self {
            ByTemperature::One(q) => return Ok(q.si),
            ByTemperature::Table(rows) => rows,
        };
        let span = || {
            let (lo, hi) = (rows[0].0, rows[rows.len() - 1].0);
            if rows.len() == 1 {
                format!("the table holds at {lo} only")
            } else {
                format!("the table spans {lo} to {hi}")
            }
        };
        let t = temperature.ok_or_else(|| {
            cx.err(
                key,
                format!(
                    "given by temperature, but the scene has no loading.temperature to read it at \
                     ({}): set loading.temperature, or give one value",
                    span()
                ),
            )
        })?;
        let inside = |a: Temperature, b: Temperature| {
            t.kelvin >= a.kelvin - SAME_TEMPERATURE_K && t.kelvin <= b.kelvin + SAME_TEMPERATURE_K
        };
        if !inside(rows[0].0, rows[rows.len() - 1].0) {
            return Err(cx.err(
                key,
                format!(
                    "loading.temperature = {t} is outside the values given by temperature ({}); \
                     nothing is extrapolated: add a row at {t}",
                    span()
                ),
            ));
        }
        for (row_t, v) in rows {
            cx.positive(&format!("{key}.\"{row_t}\""), v.si)?;
        }
        if rows.len() == 1 {
            return Ok(rows[0].1.si);
        }
        let w = rows
            .windows(2)
            .find(|w| inside(w[0].0, w[1].0))
            .expect("t lies inside the span");
        let ((t0, v0), (t1, v1)) = ((w[0].0.kelvin, w[0].1.si), (w[1].0.kelvin, w[1].1.si));
        let s = ((t.kelvin - t0) / (t1 - t0)).clamp(0.0, 1.0);
        Ok(v0 + s * (v1 - v0))
    }

    /// Whether the value depends on the temperature (a table).
    pub(super) fn is_table(&self) -> bool {
        matches!(self, ByTemperature::Table(_))
    }
}

struct ByTemperatureVisitor<D>(PhantomData<D>);

impl<'de, D: Dimension> Visitor<'de> for ByTemperatureVisitor<D> {
    type Value = ByTemperature<D>;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(
            f,
            "a value of dimension {} (a number in SI units or a string with a unit), or a table \
             of values by temperature such as {{ \"5 °C\" = …, \"25 °C\" = … }}",
            D::DIM
        )
    }
    fn visit_f64<E: de::Error>(self, v: f64) -> std::result::Result<Self::Value, E> {
        if !v.is_finite() {
            return Err(E::custom(format!("{v} is not a finite number")));
        }
        Ok(ByTemperature::One(Quantity::new(v)))
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> std::result::Result<Self::Value, E> {
        Ok(ByTemperature::One(Quantity::new(v as f64)))
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> std::result::Result<Self::Value, E> {
        Ok(ByTemperature::One(Quantity::new(v as f64)))
    }
    fn visit_str<E: de::Error>(self, v: &str) -> std::result::Result<Self::Value, E> {
        parse_quantity(v, D::DIM)
            .map(|si| ByTemperature::One(Quantity::new(si)))
            .map_err(E::custom)
    }
    fn visit_map<A: MapAccess<'de>>(
        self,
        mut map: A,
    ) -> std::result::Result<Self::Value, A::Error> {
        let mut rows: Vec<(Temperature, Quantity<D>)> = Vec::new();
        while let Some(key) = map.next_key::<String>()? {
            let t = Temperature::parse(&key)
                .map_err(|e| de::Error::custom(format!("a row's temperature: {e}")))?;
            let v: Quantity<D> = map.next_value()?;
            if let Some((seen, _)) = rows
                .iter()
                .find(|(s, _)| (s.kelvin - t.kelvin).abs() <= SAME_TEMPERATURE_K)
            {
                return Err(de::Error::custom(format!(
                    "`{key}` and another row are both at {seen}: one value a temperature"
                )));
            }
            rows.push((t, v));
        }
        if rows.is_empty() {
            return Err(de::Error::custom(
                "an empty table by temperature: give at least one row, or one value",
            ));
        }
        rows.sort_by(|a, b| a.0.kelvin.total_cmp(&b.0.kelvin));
        Ok(ByTemperature::Table(rows))
    }
}

impl<'de, D: Dimension> Deserialize<'de> for ByTemperature<D> {
    fn deserialize<De: Deserializer<'de>>(d: De) -> std::result::Result<Self, De::Error> {
        d.deserialize_any(ByTemperatureVisitor(PhantomData))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::units::Pressure;
    use std::cell::RefCell;

    fn cx() -> Ctx<'static> {
        Ctx {
            file: "t.toml",
            implausible: RefCell::new(Vec::new()),
        }
    }

    #[derive(Deserialize)]
    struct Doc {
        v: ByTemperature<Pressure>,
    }

    fn read(text: &str) -> std::result::Result<ByTemperature<Pressure>, String> {
        toml::from_str::<Doc>(text)
            .map(|d| d.v)
            .map_err(|e| e.to_string())
    }

    fn at(text: &str, celsius: Option<f64>) -> std::result::Result<f64, String> {
        let t = celsius.map(|c| Temperature::parse(&format!("{c} °C")).unwrap());
        read(text)?.at(&cx(), "v", t).map_err(|e| e.to_string())
    }

    #[test]
    fn one_value_holds_at_every_temperature() {
        assert_eq!(at(r#"v = "6.12 MPa""#, None).unwrap(), 6.12e6);
        assert_eq!(at(r#"v = "6.12 MPa""#, Some(-20.0)).unwrap(), 6.12e6);
        assert_eq!(at("v = 5e6", Some(40.0)).unwrap(), 5e6);
    }

    #[test]
    fn a_table_is_linear_between_rows_and_exact_at_them() {
        // Rows out of order, in two units: sorted by temperature when read.
        let text = r#"v = { "25 °C" = "4 MPa", "278.15 K" = "8 MPa", "15 C" = "5 MPa" }"#;
        assert_eq!(at(text, Some(5.0)).unwrap(), 8e6);
        assert_eq!(at(text, Some(15.0)).unwrap(), 5e6);
        assert_eq!(at(text, Some(25.0)).unwrap(), 4e6);
        // 10 °C is halfway between 5 and 15 °C: (8 + 5)/2 MPa.
        assert!((at(text, Some(10.0)).unwrap() - 6.5e6).abs() < 1e-6);
        // 22.5 °C is three quarters of the way from 15 to 25 °C.
        assert!((at(text, Some(22.5)).unwrap() - 4.25e6).abs() < 1e-6);
    }

    #[test]
    fn a_table_is_refused_without_a_temperature_or_outside_its_span() {
        let text = r#"v = { "5 °C" = "8 MPa", "25 °C" = "4 MPa" }"#;
        let e = at(text, None).unwrap_err();
        assert!(
            e.contains("no loading.temperature") && e.contains("5.00 °C to 25.00 °C"),
            "{e}"
        );
        for c in [4.0, 25.5, -30.0] {
            let e = at(text, Some(c)).unwrap_err();
            assert!(e.contains("outside") && e.contains("extrapolated"), "{e}");
        }
        let one = r#"v = { "15 °C" = "5 MPa" }"#;
        assert_eq!(at(one, Some(15.0)).unwrap(), 5e6);
        let e = at(one, Some(16.0)).unwrap_err();
        assert!(e.contains("at 15.00 °C only"), "{e}");
    }

    #[test]
    fn bad_tables_are_refused_when_read() {
        for (text, want) in [
            (r#"v = {}"#, "empty table"),
            (
                r#"v = { "15 °C" = "5 MPa", "288.15 K" = "6 MPa" }"#,
                "both at 15.00 °C",
            ),
            (r#"v = { "warm" = "5 MPa" }"#, "not a temperature"),
            (r#"v = { "15 °F" = "5 MPa" }"#, "unknown temperature unit"),
            (r#"v = { "15 °C" = "5 N/m" }"#, "dimension"),
            (r#"v = { "15 °C" = true }"#, "invalid type"),
            (r#"v = [1, 2]"#, "table of values by temperature"),
        ] {
            let e = read(text).unwrap_err();
            assert!(e.contains(want), "{text}: {e}");
        }
    }
}
