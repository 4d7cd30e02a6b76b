//! A contact type's law checked: the GK units (Maxwell and Kelvin),
//! the strengths and the fracture energies, each in its plausible range.

use super::by_temperature::ByTemperature;
use super::context::Ctx;
use super::model::{ContactModel, MaterialAt, DEFAULT_FRICTION, DEFAULT_SHEAR_RATIO};
use super::ranges;
use super::raw::{RawContactModel, RawLaw, RawSpringDashpot};
use crate::error::Result;
use crate::law::{FractureEnergy, GkParameters, KelvinUnit, LawKind, Strength, MAX_KELVIN};
use crate::material::{Material, RawMaterial};
use crate::units::Temperature;

pub(super) fn spring_dashpot(
    cx: &Ctx,
    key: &str,
    sd: &RawSpringDashpot,
    need_viscosity: bool,
) -> Result<(f64, Option<f64>)> {
    let e = cx.positive(&format!("{key}.modulus"), sd.modulus.si)?;
    cx.plausible(&format!("{key}.modulus"), &ranges::MODULUS, e);
    let c = match sd.viscosity {
        Some(v) => {
            let c = cx.positive(&format!("{key}.viscosity"), v.si)?;
            cx.plausible(&format!("{key}.viscosity"), &ranges::VISCOSITY, c);
            Some(c)
        }
        None if need_viscosity => {
            return Err(cx.err(
                format!("{key}.viscosity"),
                "missing: a Kelvin unit needs a viscosity",
            ))
        }
        None => None,
    };
    Ok((e, c))
}

pub(super) fn contact_model(
    cx: &Ctx,
    key: &str,
    m: RawContactModel,
    temperature: Option<Temperature>,
) -> Result<ContactModel> {
    let kind: LawKind = m.law.into();
    let k = |field: &str| format!("{key}.{field}");
    let adjustment = cx.positive(&k("adjustment"), m.adjustment.map_or(1.0, |a| a.0))?;
    cx.plausible(&k("adjustment"), &ranges::ADJUSTMENT, adjustment);
    let default_alpha = if kind == LawKind::Wall {
        0.0
    } else {
        DEFAULT_SHEAR_RATIO
    };
    let shear_ratio = cx.non_negative(
        &k("shear_ratio"),
        m.shear_ratio.map_or(default_alpha, |a| a.0),
    )?;
    if kind == LawKind::Wall && shear_ratio != 0.0 {
        return Err(cx.err(
            k("shear_ratio"),
            "wall contacts have zero shear stiffness (SPEC §5.3): leave it out or set 0",
        ));
    }
    let friction = cx.non_negative(&k("friction"), m.friction.map_or(DEFAULT_FRICTION, |f| f.0))?;
    cx.plausible(&k("shear_ratio"), &ranges::SHEAR_RATIO, shear_ratio);
    cx.plausible(&k("friction"), &ranges::FRICTION, friction);
    let (gk, material) = match &m.material {
        Some(raw) => {
            let (gk, at) = material(cx, key, &m, raw, kind, temperature)?;
            (gk, Some(at))
        }
        None => {
            if let Some(t) = temperature.filter(|_| kind.is_viscoelastic()) {
                return Err(cx.err(
                    k("maxwell"),
                    format!(
                        "GK units given directly hold at one temperature, and the scene runs at \
                         loading.temperature = {t}: give the contact a material (with its \
                         reference_temperature and a shift law), or leave out loading.temperature"
                    ),
                ));
            }
            (viscoelastic(cx, key, &m, kind)?, None)
        }
    };
    let strength = strength(cx, key, &m, kind, shear_ratio, friction, temperature)?;
    let energy = fracture_energy(cx, key, &m, kind, shear_ratio, temperature)?;
    let at_temperature = read_by_temperature(&m, strength.as_ref(), energy.as_ref());
    Ok(ContactModel {
        modulus_is_default: kind == LawKind::Wall && m.modulus.is_none(),
        kind,
        scheme: m.scheme,
        adjustment,
        shear_ratio,
        gk,
        strength,
        energy,
        friction,
        material,
        at_temperature,
    })
}

fn table<D: crate::units::Dimension>(v: &Option<ByTemperature<D>>) -> bool {
    v.as_ref().is_some_and(|v| v.is_table())
}

/// The strengths and fracture energies given by temperature, by field,
/// with the value read at the scene's temperature (SI; summary.json).
fn read_by_temperature(
    m: &RawContactModel,
    strength: Option<&Strength>,
    energy: Option<&FractureEnergy>,
) -> std::collections::BTreeMap<String, f64> {
    let mut read = std::collections::BTreeMap::new();
    if let Some(s) = strength {
        for (field, given, v) in [
            ("tensile_strength", table(&m.tensile_strength), s.tensile),
            ("cohesion", table(&m.cohesion), s.cohesion),
        ] {
            if given {
                read.insert(field.to_string(), v);
            }
        }
    }
    if let Some(g) = energy {
        for (field, given, v) in [
            (
                "fracture_energy_mode_i",
                table(&m.fracture_energy_mode_i),
                g.mode_i,
            ),
            (
                "fracture_energy_mode_ii",
                table(&m.fracture_energy_mode_ii),
                g.mode_ii,
            ),
        ] {
            if given {
                read.insert(field.to_string(), v);
            }
        }
    }
    read
}

/// A GK contact's material, shifted to `temperature` (its reference
/// temperature without one): the law's parameters and the record.
fn material(
    cx: &Ctx,
    key: &str,
    m: &RawContactModel,
    raw: &RawMaterial,
    kind: LawKind,
    temperature: Option<Temperature>,
) -> Result<(GkParameters, MaterialAt)> {
    let key_m = format!("{key}.material");
    if !kind.is_viscoelastic() {
        return Err(cx.err(
            &key_m,
            format!(
                "the {} law is elastic: a viscoelastic material applies to gk, gk_brittle and gk_bilinear",
                kind.name()
            ),
        ));
    }
    if m.maxwell.is_some() || !m.kelvin.is_empty() || m.modulus.is_some() {
        return Err(cx.err(
            &key_m,
            "give the GK chain once: either `material` or `maxwell` and `kelvin`",
        ));
    }
    let material = Material::from_raw(cx.file, &key_m, raw)?;
    let t = temperature.unwrap_or(material.reference_temperature);
    let (chain, shift_factor) = material.at(cx.file, &key_m, t)?;
    // What the contacts get, in the ranges the direct form is held to.
    cx.plausible(
        &format!("{key_m}.maxwell.modulus"),
        &ranges::MODULUS,
        chain.maxwell_modulus,
    );
    if let Some(c) = chain.maxwell_viscosity {
        cx.plausible(&format!("{key_m}.maxwell.viscosity"), &ranges::VISCOSITY, c);
    }
    for (i, u) in chain.kelvin.iter().enumerate() {
        cx.plausible(
            &format!("{key_m}.kelvin[{i}].modulus"),
            &ranges::MODULUS,
            u.modulus,
        );
        cx.plausible(
            &format!("{key_m}.kelvin[{i}].viscosity"),
            &ranges::VISCOSITY,
            u.viscosity,
        );
    }
    let gk = chain.parameters().map_err(|e| cx.err(&key_m, e))?;
    let at = MaterialAt {
        name: material.name.clone(),
        file: raw.file.clone(),
        form: material.form.into(),
        reference_temperature_k: material.reference_temperature.kelvin,
        temperature_k: t.kelvin,
        shift_law: material.shift.as_ref().map_or("none", |s| s.name()).into(),
        shift_factor,
    };
    Ok((gk, at))
}

/// The GK parameters of a GK law (`maxwell` and `kelvin`), or the
/// modulus of an elastic one.
pub(super) fn viscoelastic(
    cx: &Ctx,
    key: &str,
    m: &RawContactModel,
    kind: LawKind,
) -> Result<GkParameters> {
    let k = |field: &str| format!("{key}.{field}");
    let is_gk = matches!(m.law, RawLaw::Gk | RawLaw::GkBrittle | RawLaw::GkBilinear);
    Ok(if is_gk {
        if m.modulus.is_some() {
            return Err(cx.err(
                k("modulus"),
                format!(
                    "a {} contact takes `maxwell` and `kelvin`, not `modulus`",
                    kind.name()
                ),
            ));
        }
        let mx = m.maxwell.as_ref().ok_or_else(|| {
            cx.err(
                k("maxwell"),
                format!("missing: the {} law needs a Maxwell pair", kind.name()),
            )
        })?;
        let (em, cm) = spring_dashpot(cx, &k("maxwell"), mx, false)?;
        if m.kelvin.len() > MAX_KELVIN {
            return Err(cx.err(
                k("kelvin"),
                format!("at most {MAX_KELVIN} Kelvin units, got {}", m.kelvin.len()),
            ));
        }
        let mut units = Vec::new();
        for (i, u) in m.kelvin.iter().enumerate() {
            let (e, c) = spring_dashpot(cx, &format!("{key}.kelvin[{i}]"), u, true)?;
            units.push(KelvinUnit {
                modulus: e,
                viscosity: c.expect("checked"),
            });
        }
        GkParameters::new(em, cm, &units).expect("length checked")
    } else {
        if m.maxwell.is_some() || !m.kelvin.is_empty() {
            return Err(cx.err(
                k("maxwell"),
                format!(
                    "the {} law is elastic: give `modulus`, not `maxwell`/`kelvin`",
                    kind.name()
                ),
            ));
        }
        match m.modulus {
            Some(e) => {
                let e = cx.positive(&k("modulus"), e.si)?;
                cx.plausible(&k("modulus"), &ranges::MODULUS, e);
                GkParameters::elastic(e)
            }
            // SPEC §7: E_w defaults to δ·E_m of the touching mastic (E_a for
            // an aggregate), which only the stepper knows per contact.
            None if kind == LawKind::Wall => GkParameters::elastic(f64::NAN),
            None => {
                return Err(cx.err(
                    k("modulus"),
                    format!("missing: the {} law needs an elastic modulus", kind.name()),
                ))
            }
        }
    })
}

/// σ_t and τ of a law that can break, refused on one that cannot.
pub(super) fn strength(
    cx: &Ctx,
    key: &str,
    m: &RawContactModel,
    kind: LawKind,
    shear_ratio: f64,
    friction: f64,
    temperature: Option<Temperature>,
) -> Result<Option<Strength>> {
    let k = |field: &str| format!("{key}.{field}");
    let damaging = matches!(
        kind,
        LawKind::GkBrittle | LawKind::GkBilinear | LawKind::Brm | LawKind::Bsm
    );
    Ok(if damaging {
        let t = m.tensile_strength.as_ref().ok_or_else(|| {
            cx.err(
                k("tensile_strength"),
                format!("missing: the {} law needs σ_t", kind.name()),
            )
        })?;
        let t = t.at(cx, &k("tensile_strength"), temperature)?;
        let t = cx.positive(&k("tensile_strength"), t)?;
        cx.plausible(&k("tensile_strength"), &ranges::STRENGTH, t);
        let c = match &m.cohesion {
            Some(c) => {
                let c = c.at(cx, &k("cohesion"), temperature)?;
                let c = cx.positive(&k("cohesion"), c)?;
                cx.plausible(&k("cohesion"), &ranges::STRENGTH, c);
                c
            }
            None if shear_ratio > 0.0 => {
                return Err(cx.err(
                    k("cohesion"),
                    format!(
                        "missing: a {} contact with shear (shear_ratio > 0) needs a cohesion τ",
                        kind.name()
                    ),
                ))
            }
            None => 0.0,
        };
        Some(Strength {
            tensile: t,
            cohesion: c,
            friction,
        })
    } else {
        for (field, present) in [
            ("tensile_strength", m.tensile_strength.is_some()),
            ("cohesion", m.cohesion.is_some()),
        ] {
            if present {
                return Err(cx.err(
                    k(field),
                    format!("the {} law has no strength: remove it", kind.name()),
                ));
            }
        }
        None
    })
}

/// G_I and G_II of a softening law, refused on one that does not soften.
pub(super) fn fracture_energy(
    cx: &Ctx,
    key: &str,
    m: &RawContactModel,
    kind: LawKind,
    shear_ratio: f64,
    temperature: Option<Temperature>,
) -> Result<Option<FractureEnergy>> {
    let k = |field: &str| format!("{key}.{field}");
    let softening = matches!(kind, LawKind::GkBilinear | LawKind::Bsm);
    Ok(if softening {
        let gi = m.fracture_energy_mode_i.as_ref().ok_or_else(|| {
            cx.err(
                k("fracture_energy_mode_i"),
                format!("missing: the {} law needs G_I", kind.name()),
            )
        })?;
        let gi = gi.at(cx, &k("fracture_energy_mode_i"), temperature)?;
        let gi = cx.positive(&k("fracture_energy_mode_i"), gi)?;
        cx.plausible(&k("fracture_energy_mode_i"), &ranges::FRACTURE_ENERGY, gi);
        let gii = match &m.fracture_energy_mode_ii {
            Some(g) => {
                let g = g.at(cx, &k("fracture_energy_mode_ii"), temperature)?;
                let g = cx.positive(&k("fracture_energy_mode_ii"), g)?;
                cx.plausible(&k("fracture_energy_mode_ii"), &ranges::FRACTURE_ENERGY, g);
                g
            }
            None if shear_ratio > 0.0 => {
                return Err(cx.err(
                    k("fracture_energy_mode_ii"),
                    format!("missing: a {} contact with shear needs G_II", kind.name()),
                ))
            }
            None => 0.0,
        };
        Some(FractureEnergy {
            mode_i: gi,
            mode_ii: gii,
        })
    } else {
        for (field, present) in [
            ("fracture_energy_mode_i", m.fracture_energy_mode_i.is_some()),
            (
                "fracture_energy_mode_ii",
                m.fracture_energy_mode_ii.is_some(),
            ),
        ] {
            if present {
                return Err(cx.err(
                    k(field),
                    format!("the {} law has no softening: remove it", kind.name()),
                ));
            }
        }
        None
    })
}
