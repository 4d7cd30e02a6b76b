//! Quantities with units in scene files (SPEC §1).
//!
//! A scene value is either a bare SI number or a string `"<number> <unit>"`,
//! e.g. `"6.12 MPa"`, `"0.35 N/mm"`, `"3.14e5 kPa*s"`, `"1.8 mm"`, `"8e-4 m/s"`,
//! `"2200 kg/m^3"`. Units are products and quotients of the base symbols below,
//! each with an optional SI prefix and an integer power. The parser checks the
//! dimension against the field's expected one, so `"2 MPa"` in a velocity field
//! is an error that names the field (the caller attaches the key path).

use std::fmt;
use std::marker::PhantomData;

use serde::de::{self, Deserializer, Visitor};
use serde::{Deserialize, Serialize, Serializer};

/// Physical dimension as exponents of (mass kg, length m, time s).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Dim {
    /// Exponent of mass.
    pub mass: i8,
    /// Exponent of length.
    pub length: i8,
    /// Exponent of time.
    pub time: i8,
}

impl Dim {
    const fn new(mass: i8, length: i8, time: i8) -> Self {
        Self { mass, length, time }
    }
    fn mul(self, o: Dim, power: i8) -> Dim {
        Dim::new(
            self.mass + o.mass * power,
            self.length + o.length * power,
            self.time + o.time * power,
        )
    }
}

impl fmt::Display for Dim {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // Name the common dimensions; otherwise print the exponents.
        let named = [
            (DIMENSIONLESS, "dimensionless"),
            (LENGTH, "length (m)"),
            (TIME, "time (s)"),
            (VELOCITY, "velocity (m/s)"),
            (PRESSURE, "pressure/stress (Pa)"),
            (VISCOSITY, "viscosity (Pa·s)"),
            (FRACTURE_ENERGY, "energy per area (N/m)"),
            (DENSITY, "density (kg/m^3)"),
            (COMPLIANCE, "compliance (1/Pa)"),
            (FLUIDITY, "fluidity (1/(Pa·s))"),
            (FORCE, "force (N)"),
            (AREA, "area (m^2)"),
            (VOLUME, "volume (m^3)"),
            (MASS, "mass (kg)"),
        ];
        for (d, name) in named {
            if d == *self {
                return f.write_str(name);
            }
        }
        write!(f, "kg^{} m^{} s^{}", self.mass, self.length, self.time)
    }
}

/// Dimensionless.
pub const DIMENSIONLESS: Dim = Dim::new(0, 0, 0);
/// Length, m.
pub const LENGTH: Dim = Dim::new(0, 1, 0);
/// Area, m².
pub const AREA: Dim = Dim::new(0, 2, 0);
/// Time, s.
pub const TIME: Dim = Dim::new(0, 0, 1);
/// Mass, kg.
pub const MASS: Dim = Dim::new(1, 0, 0);
/// Velocity, m/s.
pub const VELOCITY: Dim = Dim::new(0, 1, -1);
/// Force, N.
pub const FORCE: Dim = Dim::new(1, 1, -2);
/// Volume, m³.
pub const VOLUME: Dim = Dim::new(0, 3, 0);
/// Pressure, stress and elastic modulus, Pa.
pub const PRESSURE: Dim = Dim::new(1, -1, -2);
/// Dynamic viscosity, Pa·s.
pub const VISCOSITY: Dim = Dim::new(1, -1, -1);
/// Fracture energy, N/m = J/m².
pub const FRACTURE_ENERGY: Dim = Dim::new(1, 0, -2);
/// Density, kg/m³.
pub const DENSITY: Dim = Dim::new(1, -3, 0);
/// Compliance (creep compliance, 1/modulus), 1/Pa.
pub const COMPLIANCE: Dim = Dim::new(-1, 1, 2);
/// Fluidity (1/viscosity), 1/(Pa·s).
pub const FLUIDITY: Dim = Dim::new(-1, 1, 1);

/// Base unit symbols: (symbol, factor to SI, dimension).
const BASE_UNITS: &[(&str, f64, Dim)] = &[
    ("m", 1.0, LENGTH),
    ("g", 1e-3, MASS),
    ("s", 1.0, TIME),
    ("N", 1.0, FORCE),
    ("Pa", 1.0, PRESSURE),
    ("J", 1.0, Dim::new(1, 2, -2)),
    ("min", 60.0, TIME),
    ("h", 3600.0, TIME),
];

const PREFIXES: &[(&str, f64)] = &[
    ("p", 1e-12),
    ("n", 1e-9),
    ("u", 1e-6),
    ("µ", 1e-6),
    ("μ", 1e-6),
    ("m", 1e-3),
    ("c", 1e-2),
    ("k", 1e3),
    ("M", 1e6),
    ("G", 1e9),
];

/// Why a quantity string could not be read.
#[derive(Debug, Clone, PartialEq)]
pub enum UnitError {
    /// The number part is missing or malformed.
    BadNumber(String),
    /// NaN or infinity.
    NotFinite(String),
    /// A unit symbol we do not know.
    UnknownUnit(String),
    /// The unit's dimension differs from the field's.
    WrongDimension {
        /// What the field needs.
        expected: Dim,
        /// What the value has.
        found: Dim,
        /// The value as written.
        text: String,
    },
}

impl fmt::Display for UnitError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            UnitError::BadNumber(t) => write!(f, "`{t}` is not a number with an optional unit (e.g. \"6.12 MPa\")"),
            UnitError::NotFinite(t) => write!(f, "`{t}` is not a finite number"),
            UnitError::UnknownUnit(u) => write!(
                f,
                "unknown unit `{u}` (known: m, g, s, N, Pa, J, min, h with prefixes p n u m c k M G, combined with * / ^)"
            ),
            UnitError::WrongDimension { expected, found, text } => {
                write!(f, "`{text}` has dimension {found}, but this field needs {expected}")
            }
        }
    }
}

impl std::error::Error for UnitError {}

/// Parse one unit symbol with optional prefix, e.g. `kPa`, `mm`, `kg`.
fn parse_symbol(sym: &str) -> Result<(f64, Dim), UnitError> {
    if let Some(&(_, f, d)) = BASE_UNITS.iter().find(|(s, _, _)| *s == sym) {
        return Ok((f, d));
    }
    for (p, pf) in PREFIXES {
        if let Some(rest) = sym.strip_prefix(p) {
            if let Some(&(_, f, d)) = BASE_UNITS.iter().find(|(s, _, _)| *s == rest) {
                return Ok((pf * f, d));
            }
        }
    }
    Err(UnitError::UnknownUnit(sym.to_string()))
}

/// Parse a unit expression such as `kPa*s`, `N/mm`, `kg/m^3`, `m/s^2`.
/// Everything after the first `/` is in the denominator (`kg/m^3/s` = kg·m⁻³·s⁻¹).
pub fn parse_unit(expr: &str) -> Result<(f64, Dim), UnitError> {
    let mut factor = 1.0;
    let mut dim = DIMENSIONLESS;
    let mut sign: i8 = 1;
    let mut token = String::new();
    let flush =
        |token: &mut String, sign: i8, factor: &mut f64, dim: &mut Dim| -> Result<(), UnitError> {
            // `1/MPa`: the 1 is the numerator of a reciprocal, no symbol.
            if token.is_empty() || token == "1" {
                token.clear();
                return Ok(());
            }
            let (sym, power) = match token.split_once('^') {
                Some((s, p)) => (
                    s.to_string(),
                    p.parse::<i8>()
                        .map_err(|_| UnitError::UnknownUnit(token.clone()))?,
                ),
                None => {
                    // Trailing digits are a power too: m3, s2.
                    let digits =
                        token.trim_start_matches(|c: char| !c.is_ascii_digit() && c != '-');
                    if !digits.is_empty() && digits.len() < token.len() {
                        let s = &token[..token.len() - digits.len()];
                        let p = digits
                            .parse::<i8>()
                            .map_err(|_| UnitError::UnknownUnit(token.clone()))?;
                        (s.to_string(), p)
                    } else {
                        (token.clone(), 1)
                    }
                }
            };
            let (f, d) = parse_symbol(&sym)?;
            let p = power * sign;
            *factor *= f.powi(p as i32);
            *dim = dim.mul(d, p);
            token.clear();
            Ok(())
        };
    for c in expr.chars() {
        match c {
            '*' | '·' | '.' | ' ' => flush(&mut token, sign, &mut factor, &mut dim)?,
            '/' => {
                flush(&mut token, sign, &mut factor, &mut dim)?;
                sign = -1;
            }
            _ => token.push(c),
        }
    }
    flush(&mut token, sign, &mut factor, &mut dim)?;
    Ok((factor, dim))
}

/// The length of the longest prefix of `t` that parses as f64 (so "1e3 K"
/// reads 1e3, not 1), if any.
fn number_prefix(t: &str) -> Option<usize> {
    t.char_indices()
        .map(|(i, _)| i)
        .chain(std::iter::once(t.len()))
        .rfind(|&i| t[..i].trim().parse::<f64>().is_ok())
}

/// Parse `"<number> [unit]"` into an SI value and the unit's dimension
/// (a bare number: SI, of the dimension `bare`).
pub fn parse_any_quantity(text: &str, bare: Dim) -> Result<(f64, Dim), UnitError> {
    let t = text.trim();
    let split = number_prefix(t).ok_or_else(|| UnitError::BadNumber(text.to_string()))?;
    let unit = t[split..].trim();
    let dim = if unit.is_empty() {
        bare
    } else {
        parse_unit(unit)?.1
    };
    Ok((parse_quantity(text, dim)?, dim))
}

/// Parse `"<number> [unit]"` into an SI value of the expected dimension.
/// A bare number in a string is taken as SI.
pub fn parse_quantity(text: &str, expected: Dim) -> Result<f64, UnitError> {
    let t = text.trim();
    let split = number_prefix(t).ok_or_else(|| UnitError::BadNumber(text.to_string()))?;
    let number: f64 = t[..split]
        .trim()
        .parse()
        .map_err(|_| UnitError::BadNumber(text.to_string()))?;
    if !number.is_finite() {
        return Err(UnitError::NotFinite(text.to_string()));
    }
    let unit = t[split..].trim();
    let (factor, dim) = if unit.is_empty() {
        (1.0, expected)
    } else {
        parse_unit(unit)?
    };
    if dim != expected {
        return Err(UnitError::WrongDimension {
            expected,
            found: dim,
            text: text.to_string(),
        });
    }
    let v = number * factor;
    if !v.is_finite() {
        return Err(UnitError::NotFinite(text.to_string()));
    }
    Ok(v)
}

/// A field's expected dimension, as a type so serde knows it while parsing.
pub trait Dimension {
    /// The dimension of this quantity.
    const DIM: Dim;
}

macro_rules! dimension {
    ($(#[$m:meta])* $name:ident, $dim:expr) => {
        $(#[$m])*
        #[derive(Clone, Copy, Debug, PartialEq, Default)]
        pub struct $name;
        impl Dimension for $name {
            const DIM: Dim = $dim;
        }
    };
}

dimension!(/// m
    Length, LENGTH);
dimension!(/// s
    Time, TIME);
dimension!(/// m/s
    Velocity, VELOCITY);
dimension!(/// Pa (stress, strength, modulus)
    Pressure, PRESSURE);
dimension!(/// Pa·s
    Viscosity, VISCOSITY);
dimension!(/// N/m
    FractureEnergy, FRACTURE_ENERGY);
dimension!(/// kg/m³
    Density, DENSITY);
dimension!(/// m³
    Volume, VOLUME);
dimension!(/// N
    Force, FORCE);
dimension!(/// 1/Pa
    Compliance, COMPLIANCE);
dimension!(/// 1/(Pa·s)
    Fluidity, FLUIDITY);

/// An SI value read from a scene file, checked against dimension `D`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quantity<D: Dimension> {
    /// The value in SI units.
    pub si: f64,
    _d: PhantomData<D>,
}

impl<D: Dimension> Quantity<D> {
    /// A quantity from an SI value.
    pub const fn new(si: f64) -> Self {
        Self {
            si,
            _d: PhantomData,
        }
    }
}

impl<D: Dimension> Serialize for Quantity<D> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_f64(self.si)
    }
}

struct QuantityVisitor<D>(PhantomData<D>);

impl<D: Dimension> Visitor<'_> for QuantityVisitor<D> {
    type Value = Quantity<D>;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(
            f,
            "a number in SI units or a string with a unit, of dimension {}",
            D::DIM
        )
    }
    fn visit_f64<E: de::Error>(self, v: f64) -> Result<Self::Value, E> {
        if !v.is_finite() {
            return Err(E::custom(UnitError::NotFinite(v.to_string())));
        }
        Ok(Quantity::new(v))
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<Self::Value, E> {
        Ok(Quantity::new(v as f64))
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<Self::Value, E> {
        Ok(Quantity::new(v as f64))
    }
    fn visit_str<E: de::Error>(self, v: &str) -> Result<Self::Value, E> {
        parse_quantity(v, D::DIM)
            .map(Quantity::new)
            .map_err(E::custom)
    }
}

impl<'de, D: Dimension> Deserialize<'de> for Quantity<D> {
    fn deserialize<De: Deserializer<'de>>(d: De) -> Result<Self, De::Error> {
        d.deserialize_any(QuantityVisitor(PhantomData))
    }
}

/// 0 °C in K.
pub const CELSIUS_ZERO: f64 = 273.15;

/// A temperature in a scene or material file: `"25 °C"`, `"25 C"`,
/// `"25 degC"`, `"298.15 K"`, or a bare number in K (SI). Held in K.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(transparent)]
pub struct Temperature {
    /// The temperature, K.
    pub kelvin: f64,
}

impl Temperature {
    /// The temperature in °C.
    pub fn celsius(&self) -> f64 {
        self.kelvin - CELSIUS_ZERO
    }

    /// Read `text` (see the type).
    pub fn parse(text: &str) -> Result<Self, String> {
        let t = text.trim();
        let split = number_prefix(t).unwrap_or(0);
        let (num, unit) = t.split_at(split);
        let value: f64 = num.trim().parse().map_err(|_| {
            format!("`{text}`: not a temperature (write e.g. \"25 °C\" or \"298.15 K\")")
        })?;
        let kelvin = match unit.trim() {
            "" | "K" => value,
            "°C" | "C" | "degC" | "ºC" => value + CELSIUS_ZERO,
            u => {
                return Err(format!(
                    "`{text}`: unknown temperature unit `{u}` (K, °C, C or degC)"
                ))
            }
        };
        if !kelvin.is_finite() || kelvin <= 0.0 {
            return Err(format!("`{text}` is not a temperature above absolute zero"));
        }
        Ok(Temperature { kelvin })
    }
}

impl fmt::Display for Temperature {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:.2} °C", self.celsius())
    }
}

impl<'de> Deserialize<'de> for Temperature {
    fn deserialize<De: Deserializer<'de>>(d: De) -> Result<Self, De::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Temperature;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a temperature: \"25 °C\", \"298.15 K\" or a number in K")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Temperature, E> {
                Temperature::parse(&v.to_string()).map_err(E::custom)
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Temperature, E> {
                Temperature::parse(&v.to_string()).map_err(E::custom)
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Temperature, E> {
                Temperature::parse(&v.to_string()).map_err(E::custom)
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Temperature, E> {
                Temperature::parse(v).map_err(E::custom)
            }
        }
        d.deserialize_any(V)
    }
}

/// A finite dimensionless number (rejects NaN and infinity at parse time).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(transparent)]
pub struct Finite(pub f64);

impl<'de> Deserialize<'de> for Finite {
    fn deserialize<De: Deserializer<'de>>(d: De) -> Result<Self, De::Error> {
        let q: Quantity<Dimensionless> = Quantity::deserialize(d)?;
        Ok(Finite(q.si))
    }
}

dimension!(/// dimensionless
    Dimensionless, DIMENSIONLESS);

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * b.abs().max(1e-300)
    }

    #[test]
    fn temperatures_in_celsius_and_kelvin_and_compliances() {
        for (text, k) in [
            ("25 °C", 298.15),
            ("25C", 298.15),
            ("-10 degC", 263.15),
            ("298.15 K", 298.15),
            ("1e2 K", 100.0),
            ("300", 300.0),
        ] {
            assert!(close(Temperature::parse(text).unwrap().kelvin, k), "{text}");
        }
        for bad in ["25 F", "hot", "-300 °C", "0 K", "nan °C"] {
            assert!(Temperature::parse(bad).is_err(), "{bad}");
        }
        assert!(close(parse_quantity("2 1/MPa", COMPLIANCE).unwrap(), 2e-6));
        assert!(close(parse_quantity("2 MPa^-1", COMPLIANCE).unwrap(), 2e-6));
        assert!(close(
            parse_quantity("3 1/(kPa*s)", FLUIDITY).is_err() as u8 as f64,
            1.0
        ));
        assert!(close(parse_quantity("3 1/kPa/s", FLUIDITY).unwrap(), 3e-3));
    }

    #[test]
    fn parses_the_spec_examples() {
        assert!(close(parse_quantity("6.12 MPa", PRESSURE).unwrap(), 6.12e6));
        assert!(close(
            parse_quantity("0.35 N/mm", FRACTURE_ENERGY).unwrap(),
            350.0
        ));
        assert!(close(
            parse_quantity("3.14e5 kPa*s", VISCOSITY).unwrap(),
            3.14e8
        ));
        assert!(close(
            parse_quantity("3.14e5 kPa·s", VISCOSITY).unwrap(),
            3.14e8
        ));
        assert!(close(parse_quantity("1.8 mm", LENGTH).unwrap(), 1.8e-3));
        assert!(close(parse_quantity("8e-4 m/s", VELOCITY).unwrap(), 8e-4));
        assert!(close(
            parse_quantity("2200 kg/m^3", DENSITY).unwrap(),
            2200.0
        ));
        assert!(close(
            parse_quantity("2.65 g/cm^3", DENSITY).unwrap(),
            2650.0
        ));
        assert!(close(parse_quantity("61 GPa", PRESSURE).unwrap(), 61e9));
        assert!(close(parse_quantity("5.69e-7", TIME).unwrap(), 5.69e-7));
        assert!(close(parse_quantity("5.69e-7 s", TIME).unwrap(), 5.69e-7));
        assert!(close(parse_quantity("1 N/m^2", PRESSURE).unwrap(), 1.0));
    }

    #[test]
    fn rejects_wrong_dimension_unknown_unit_and_nan() {
        assert!(matches!(
            parse_quantity("2 MPa", VELOCITY),
            Err(UnitError::WrongDimension { .. })
        ));
        assert!(matches!(
            parse_quantity("2 furlong", LENGTH),
            Err(UnitError::UnknownUnit(_))
        ));
        assert!(matches!(
            parse_quantity("NaN MPa", PRESSURE),
            Err(UnitError::NotFinite(_))
        ));
        assert!(matches!(
            parse_quantity("inf", PRESSURE),
            Err(UnitError::NotFinite(_))
        ));
        assert!(matches!(
            parse_quantity("MPa", PRESSURE),
            Err(UnitError::BadNumber(_))
        ));
        assert!(matches!(
            parse_quantity("", PRESSURE),
            Err(UnitError::BadNumber(_))
        ));
    }
}
