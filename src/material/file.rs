//! A material as written (a material file's `[material]` table, or the
//! same table inline in a scene's contact type) and as checked.

use serde::Deserialize;

use super::chain::{chain_of_relaxation, GkChain, RelaxationSeries};
use super::shift::ShiftLaw;
use crate::error::{Error, Result};
use crate::law::{KelvinUnit, MAX_KELVIN};
use crate::units::{
    Compliance, Finite, Fluidity, Pressure, Quantity, Temperature, Time, Viscosity,
};

/// The temperatures a material may be referred to, K (−60…+100 °C, the
/// scene's plausible test temperatures; the bound a hair wide so that
/// "-60 °C" itself, 213.149999… K in f64, is in).
pub const TEMPERATURE_RANGE: std::ops::RangeInclusive<f64> = 213.15 - 1e-9..=373.15 + 1e-9;

/// A spring and an optional dashpot as written.
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct RawPair {
    /// Modulus E, Pa.
    pub modulus: Quantity<Pressure>,
    /// Viscosity C, Pa·s.
    pub viscosity: Option<Quantity<Viscosity>>,
}

/// A relaxation Prony series `E(t) = E_∞ + Σ E_i·exp(−t/ρ_i)`.
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct RawRelaxation {
    /// E_∞, Pa (must be 0: the GK chain is a fluid).
    pub long_time_modulus: Option<Quantity<Pressure>>,
    /// E_i, Pa.
    pub moduli: Vec<Quantity<Pressure>>,
    /// ρ_i, s.
    pub times: Vec<Quantity<Time>>,
}

/// A creep Prony series `D(t) = D_0 + t/η_0 + Σ D_i·(1 − exp(−t/λ_i))`:
/// the GK chain itself (E_m = 1/D_0, C_m = η_0, E_i = 1/D_i, C_i = λ_i/D_i).
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct RawCreep {
    /// D_0, 1/Pa.
    pub glassy_compliance: Quantity<Compliance>,
    /// 1/η_0, 1/(Pa·s) (absent or 0: no flow).
    pub fluidity: Option<Quantity<Fluidity>>,
    /// D_i, 1/Pa.
    pub compliances: Vec<Quantity<Compliance>>,
    /// λ_i, s.
    pub times: Vec<Quantity<Time>>,
}

/// The shift-factor law as written.
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct RawShift {
    /// `wlf`, `arrhenius`, `kaelble` or `polynomial`.
    pub law: String,
    /// WLF and Kaelble: C1.
    pub c1: Option<Finite>,
    /// WLF and Kaelble: C2, K.
    pub c2: Option<Finite>,
    /// Arrhenius: E_a, J/mol (a number, or "205 kJ/mol").
    pub activation_energy: Option<toml::Value>,
    /// Kaelble: T_d (default: the reference temperature).
    pub defining_temperature: Option<Temperature>,
    /// Polynomial: a_1, a_2, … of log a_T = Σ a_k (T − T_ref)^k, T in K.
    pub coefficients: Option<Vec<Finite>>,
}

/// A material as written.
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct RawMaterial {
    /// Short name.
    pub name: Option<String>,
    /// What it is.
    pub description: Option<String>,
    /// Where its numbers come from (a citation).
    pub source: Option<String>,
    /// The material file it was read from (set when a scene names a file).
    pub file: Option<String>,
    /// The temperature its chain holds at.
    pub reference_temperature: Temperature,
    /// How its times shift with temperature (absent: it holds at the
    /// reference temperature only).
    pub shift: Option<RawShift>,
    /// The GK chain directly: the Maxwell pair …
    pub maxwell: Option<RawPair>,
    /// … and the Kelvin units.
    #[serde(default)]
    pub kelvin: Vec<RawPair>,
    /// Or a relaxation Prony series.
    pub relaxation: Option<RawRelaxation>,
    /// Or a creep Prony series.
    pub creep: Option<RawCreep>,
}

/// A material as checked: its chain at the reference temperature.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Short name (may be empty).
    pub name: String,
    /// The reference temperature.
    pub reference_temperature: Temperature,
    /// The shift-factor law (`None`: the reference temperature only).
    pub shift: Option<ShiftLaw>,
    /// The macroscopic GK chain at the reference temperature.
    pub chain: GkChain,
    /// How it was given: `gk`, `relaxation` or `creep`.
    pub form: &'static str,
}

fn positive(file: &str, key: &str, v: f64) -> Result<f64> {
    if v > 0.0 && v.is_finite() {
        Ok(v)
    } else {
        Err(Error::scene(
            file,
            key,
            format!("must be positive, got {v}"),
        ))
    }
}

impl Material {
    /// Check `raw` (read from `file`, its table at `key`).
    pub fn from_raw(file: &str, key: &str, raw: &RawMaterial) -> Result<Self> {
        let k = |f: &str| format!("{key}.{f}");
        let forms = [
            raw.maxwell.is_some() || !raw.kelvin.is_empty(),
            raw.relaxation.is_some(),
            raw.creep.is_some(),
        ];
        let (chain, form) = match forms {
            [true, false, false] => (gk_form(file, key, raw)?, "gk"),
            [false, true, false] => (relaxation_form(file, &k("relaxation"), raw)?, "relaxation"),
            [false, false, true] => (creep_form(file, &k("creep"), raw)?, "creep"),
            _ => {
                return Err(Error::scene(
                    file,
                    key,
                    "give exactly one of: `maxwell` with `kelvin` (the GK chain), `relaxation` \
                     (a relaxation Prony series) or `creep` (a creep Prony series)",
                ))
            }
        };
        if chain.kelvin.len() > MAX_KELVIN {
            return Err(Error::scene(
                file,
                key,
                format!(
                    "{} Kelvin units after the conversion; the GK law has at most {MAX_KELVIN}",
                    chain.kelvin.len()
                ),
            ));
        }
        let t_ref = raw.reference_temperature.kelvin;
        if !TEMPERATURE_RANGE.contains(&t_ref) {
            return Err(Error::scene(
                file,
                k("reference_temperature"),
                format!(
                    "{} is outside −60…+100 °C (a bare number is K: write \"15 °C\")",
                    raw.reference_temperature
                ),
            ));
        }
        let shift = raw
            .shift
            .as_ref()
            .map(|s| shift_law(file, &k("shift"), s, raw.reference_temperature))
            .transpose()?;
        Ok(Material {
            name: raw.name.clone().unwrap_or_default(),
            reference_temperature: raw.reference_temperature,
            shift,
            chain,
            form,
        })
    }

    /// Read a material file (its one `[material]` table).
    pub fn load(path: &std::path::Path) -> Result<Self> {
        let file = path.display().to_string();
        let text = crate::io::read_text_bounded(path)?;
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct MaterialFile {
            material: RawMaterial,
        }
        let doc: MaterialFile = toml::from_str(&text).map_err(|e| {
            Error::scene(
                &file,
                "material",
                format!("not a material file: {}", e.message()),
            )
        })?;
        Self::from_raw(&file, "material", &doc.material)
    }

    /// The shift factor a_T at `t` (1 at the reference temperature); an
    /// error naming `key` if the material cannot be moved there.
    pub fn shift_factor(&self, file: &str, key: &str, t: Temperature) -> Result<f64> {
        let t_ref = self.reference_temperature;
        if t.kelvin == t_ref.kelvin {
            return Ok(1.0);
        }
        let Some(law) = &self.shift else {
            return Err(Error::scene(
                file,
                key,
                format!(
                    "the material holds at {t_ref} only (no [shift] law) and the scene runs at {t}: \
                     add a shift law (wlf, arrhenius, kaelble, polynomial) or run at {t_ref}"
                ),
            ));
        };
        let key_s = format!("{key}.shift");
        let log_a = law
            .log10_shift(t.kelvin, t_ref.kelvin)
            .map_err(|e| Error::scene(file, &key_s, e))?;
        // Times shorten as a material warms: a law that lengthens them (a
        // negative C1, a rising polynomial) describes no asphalt.
        if (t.kelvin - t_ref.kelvin) * log_a > 0.0 {
            return Err(Error::scene(
                file,
                &key_s,
                format!(
                    "log10 a_T = {log_a:.3} at {t} against {t_ref}: the law makes the material stiffer as it warms \
                     (times must shorten above the reference temperature and lengthen below it)"
                ),
            ));
        }
        // Beyond 30 decades no test holds, and 10^x overflows past 308.
        if log_a.abs() > 30.0 {
            return Err(Error::scene(
                file,
                &key_s,
                format!(
                    "log10 a_T = {log_a:.3e} at {t}: beyond 30 decades of shift; check the temperature \
                     (a bare number is K) and the shift law"
                ),
            ));
        }
        Ok(10f64.powf(log_a))
    }

    /// The chain at temperature `t` and its shift factor a_T.
    pub fn at(&self, file: &str, key: &str, t: Temperature) -> Result<(GkChain, f64)> {
        let a_t = self.shift_factor(file, key, t)?;
        Ok((self.chain.shifted(a_t), a_t))
    }
}

fn gk_form(file: &str, key: &str, raw: &RawMaterial) -> Result<GkChain> {
    let mx = raw.maxwell.as_ref().ok_or_else(|| {
        Error::scene(
            file,
            format!("{key}.maxwell"),
            "missing: the GK chain needs its Maxwell pair",
        )
    })?;
    let maxwell_modulus = positive(file, &format!("{key}.maxwell.modulus"), mx.modulus.si)?;
    let maxwell_viscosity = mx
        .viscosity
        .map(|c| positive(file, &format!("{key}.maxwell.viscosity"), c.si))
        .transpose()?;
    let mut kelvin = Vec::new();
    for (i, u) in raw.kelvin.iter().enumerate() {
        let kk = format!("{key}.kelvin[{i}]");
        let modulus = positive(file, &format!("{kk}.modulus"), u.modulus.si)?;
        let c = u.viscosity.ok_or_else(|| {
            Error::scene(
                file,
                format!("{kk}.viscosity"),
                "missing: a Kelvin unit needs a viscosity",
            )
        })?;
        let viscosity = positive(file, &format!("{kk}.viscosity"), c.si)?;
        kelvin.push(KelvinUnit { modulus, viscosity });
    }
    Ok(GkChain {
        maxwell_modulus,
        maxwell_viscosity,
        kelvin,
    })
}

fn relaxation_form(file: &str, key: &str, raw: &RawMaterial) -> Result<GkChain> {
    let r = raw.relaxation.as_ref().expect("the form was matched");
    if r.moduli.len() != r.times.len() || r.moduli.is_empty() {
        return Err(Error::scene(
            file,
            key,
            format!(
                "`moduli` ({}) and `times` ({}) must be lists of one length, at least 1",
                r.moduli.len(),
                r.times.len()
            ),
        ));
    }
    let mut arms = Vec::new();
    for (i, (e, rho)) in r.moduli.iter().zip(&r.times).enumerate() {
        arms.push((
            positive(file, &format!("{key}.moduli[{i}]"), e.si)?,
            positive(file, &format!("{key}.times[{i}]"), rho.si)?,
        ));
    }
    let series = RelaxationSeries {
        long_time_modulus: r.long_time_modulus.map_or(0.0, |e| e.si),
        arms,
    };
    chain_of_relaxation(&series).map_err(|e| Error::scene(file, key, e))
}

fn creep_form(file: &str, key: &str, raw: &RawMaterial) -> Result<GkChain> {
    let c = raw.creep.as_ref().expect("the form was matched");
    if c.compliances.len() != c.times.len() {
        return Err(Error::scene(
            file,
            key,
            format!(
                "`compliances` ({}) and `times` ({}) must be lists of one length",
                c.compliances.len(),
                c.times.len()
            ),
        ));
    }
    let d0 = positive(
        file,
        &format!("{key}.glassy_compliance"),
        c.glassy_compliance.si,
    )?;
    let maxwell_viscosity = match c.fluidity.map(|f| f.si) {
        None | Some(0.0) => None,
        Some(f) => Some(1.0 / positive(file, &format!("{key}.fluidity"), f)?),
    };
    let mut kelvin = Vec::new();
    for (i, (d, l)) in c.compliances.iter().zip(&c.times).enumerate() {
        let d = positive(file, &format!("{key}.compliances[{i}]"), d.si)?;
        let l = positive(file, &format!("{key}.times[{i}]"), l.si)?;
        kelvin.push(KelvinUnit {
            modulus: 1.0 / d,
            viscosity: l / d,
        });
    }
    Ok(GkChain {
        maxwell_modulus: 1.0 / d0,
        maxwell_viscosity,
        kelvin,
    })
}

/// An activation energy: a number in J/mol or a string "<number> J/mol"
/// or "<number> kJ/mol".
fn activation_energy(file: &str, key: &str, v: &toml::Value) -> Result<f64> {
    let bad = || {
        Error::scene(
            file,
            key,
            format!("`{v}`: an activation energy is a number in J/mol or \"<number> kJ/mol\""),
        )
    };
    let e = match v {
        toml::Value::Float(x) => *x,
        toml::Value::Integer(i) => *i as f64,
        toml::Value::String(s) => {
            let s = s.trim();
            let (num, factor) = if let Some(n) = s.strip_suffix("kJ/mol") {
                (n, 1e3)
            } else if let Some(n) = s.strip_suffix("J/mol") {
                (n, 1.0)
            } else {
                (s, 1.0)
            };
            num.trim().parse::<f64>().map_err(|_| bad())? * factor
        }
        _ => return Err(bad()),
    };
    positive(file, key, e)
}

fn shift_law(file: &str, key: &str, s: &RawShift, t_ref: Temperature) -> Result<ShiftLaw> {
    let need = |v: Option<Finite>, f: &str| {
        v.map(|x| x.0).ok_or_else(|| {
            Error::scene(
                file,
                format!("{key}.{f}"),
                format!("missing: the {} law needs {f}", s.law),
            )
        })
    };
    let law = match s.law.as_str() {
        "wlf" => ShiftLaw::Wlf {
            c1: positive(file, &format!("{key}.c1"), need(s.c1, "c1")?)?,
            c2: positive(file, &format!("{key}.c2"), need(s.c2, "c2")?)?,
        },
        "arrhenius" => {
            let v = s.activation_energy.as_ref().ok_or_else(|| {
                Error::scene(
                    file,
                    format!("{key}.activation_energy"),
                    "missing: the arrhenius law needs activation_energy (J/mol)",
                )
            })?;
            ShiftLaw::Arrhenius {
                activation_energy: activation_energy(file, &format!("{key}.activation_energy"), v)?,
            }
        }
        "kaelble" => ShiftLaw::Kaelble {
            c1: positive(file, &format!("{key}.c1"), need(s.c1, "c1")?)?,
            c2: positive(file, &format!("{key}.c2"), need(s.c2, "c2")?)?,
            defining_temperature: s.defining_temperature.unwrap_or(t_ref).kelvin,
        },
        "polynomial" => ShiftLaw::Polynomial {
            coefficients: s
                .coefficients
                .as_ref()
                .filter(|c| !c.is_empty())
                .ok_or_else(|| {
                    Error::scene(
                        file,
                        format!("{key}.coefficients"),
                        "missing: the polynomial law needs coefficients [a1, a2, …]",
                    )
                })?
                .iter()
                .map(|c| c.0)
                .collect(),
        },
        other => {
            return Err(Error::scene(
                file,
                format!("{key}.law"),
                format!("`{other}`: the shift laws are wlf, arrhenius, kaelble and polynomial"),
            ))
        }
    };
    // Each law's own fields only: a stray one would be silently unused.
    let stray: Vec<&str> = [
        (
            "c1",
            s.c1.is_some() && !matches!(law, ShiftLaw::Wlf { .. } | ShiftLaw::Kaelble { .. }),
        ),
        (
            "c2",
            s.c2.is_some() && !matches!(law, ShiftLaw::Wlf { .. } | ShiftLaw::Kaelble { .. }),
        ),
        (
            "activation_energy",
            s.activation_energy.is_some() && !matches!(law, ShiftLaw::Arrhenius { .. }),
        ),
        (
            "defining_temperature",
            s.defining_temperature.is_some() && !matches!(law, ShiftLaw::Kaelble { .. }),
        ),
        (
            "coefficients",
            s.coefficients.is_some() && !matches!(law, ShiftLaw::Polynomial { .. }),
        ),
    ]
    .into_iter()
    .filter_map(|(f, bad)| bad.then_some(f))
    .collect();
    if let Some(f) = stray.first() {
        return Err(Error::scene(
            file,
            format!("{key}.{f}"),
            format!("the {} law does not take {f}", s.law),
        ));
    }
    Ok(law)
}
