//! Scene files: reading, `--set` overrides, validation, defaults with reasons.
//!
//! A scene is read as TOML, overridden key by key from the command line,
//! deserialized with unknown keys rejected (every error carries the key path),
//! then validated into a [`Scene`] of plain SI values, each within the
//! plausible range of its quantity ([`ranges`]) unless the scene says
//! otherwise (`scene.allow_out_of_range`).

mod by_temperature;
mod context;
mod lab;
mod lab_checks;
mod law_checks;
mod material_files;
mod model;
pub mod ranges;
mod raw;
mod resolved;
mod shape;
mod shape_checks;
mod specimen_checks;
mod specimen_spec;
mod toml_file;
pub use toml_file::{parse_toml, read_toml, relative_to};
mod validate;

use std::path::Path;

pub use lab::{FixtureSpec, LabSetup, LabTest};
pub use lab_checks::DEFAULT_FIXTURE_FRICTION;
pub use model::{
    ContactModel, ContactTypes, Dynamics, MaterialAt, Scene, SceneKind, TwoParticle,
    DEFAULT_FRICTION, DEFAULT_SAMPLES, DEFAULT_SHEAR_RATIO,
};
pub use raw::{AreaModel, RawContactModel, RawScene, SpecimenArea, SpecimenLength};
pub use resolved::resolved_toml;
pub use shape::{Cut, Outline, Shape};
pub use specimen_spec::{SpecimenSpec, DEFAULT_RELAX_SWEEPS};
pub use validate::check_folder_name;

use crate::error::{Error, Result};

/// Read, override and validate a scene file.
pub fn load(path: &Path, overrides: &[String]) -> Result<Scene> {
    load_with_toml(path, overrides).map(|(s, _)| s)
}

/// [`load`], also returning the overridden scene as TOML text (what a
/// checkpoint stores, so a resume does not depend on the file any more).
pub fn load_with_toml(path: &Path, overrides: &[String]) -> Result<(Scene, String)> {
    let file = path.display().to_string();
    let mut value = read_toml(path)?;
    for o in overrides {
        apply_override(&file, &mut value, o)?;
    }
    let scene = from_value(path, value)?;
    let text = to_document(&file, &scene.document)?;
    Ok((scene, text))
}

/// The scene `gkdem run` uses when given none: what the tool is for — a
/// small notched GK-Bilinear mastic specimen (about 1,200 particles, Tables
/// 8–9 contacts) pulled until it cracks, in well under a minute on two
/// cores, writing the curve, the damage map, MCAP and VTK. Embedded in the
/// binary.
pub const DEFAULT_SCENE: &str =
    include_str!("../../scenarios/studies/small_notched_gk_bilinear.toml");

/// The name the embedded default scene is reported under.
pub const DEFAULT_SCENE_PATH: &str = "scenarios/studies/small_notched_gk_bilinear.toml (embedded)";

/// Load the embedded default scene, with overrides.
pub fn load_default(overrides: &[String]) -> Result<Scene> {
    load_default_with_toml(overrides).map(|(s, _)| s)
}

/// [`load_default`], also returning the overridden scene as TOML text.
pub fn load_default_with_toml(overrides: &[String]) -> Result<(Scene, String)> {
    let mut value = parse_toml(DEFAULT_SCENE_PATH, DEFAULT_SCENE)?;
    for o in overrides {
        apply_override(DEFAULT_SCENE_PATH, &mut value, o)?;
    }
    let scene = from_value(Path::new(DEFAULT_SCENE_PATH), value)?;
    let text = to_document(DEFAULT_SCENE_PATH, &scene.document)?;
    Ok((scene, text))
}

/// A value tree as a TOML document (checkpoints store the scene this way).
pub fn to_document(file: &str, value: &toml::Value) -> Result<String> {
    toml::to_string(value)
        .map_err(|e| Error::scene(file, "(file)", format!("cannot write back as TOML: {e}")))
}

/// Validate a (possibly overridden) value tree read from `path`.
pub fn from_value(path: &Path, mut value: toml::Value) -> Result<Scene> {
    let file = path.display().to_string();
    material_files::inline_materials(&file, path, &mut value)?;
    let raw: RawScene = deserialize(&file, value.clone())?;
    let mut scene = validate::validate(&file, path.to_path_buf(), raw)?;
    scene.document = value;
    Ok(scene)
}

/// Deserialize a value tree, turning serde's error into one that names the key.
pub fn deserialize<T: serde::de::DeserializeOwned>(file: &str, value: toml::Value) -> Result<T> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let mut key = e.path().to_string();
        let full = e.inner().to_string();
        // toml appends "in `path`"; the key is named already.
        let msg = full
            .split("\nin `")
            .next()
            .unwrap_or(&full)
            .trim()
            .to_string();
        // serde reports an unknown or missing key at its parent: name the key itself.
        for marker in ["unknown field `", "missing field `"] {
            if let Some(rest) = msg.strip_prefix(marker) {
                if let Some(name) = rest.split('`').next() {
                    if key == name || key.ends_with(&format!(".{name}")) {
                        continue;
                    }
                    key = if key == "." || key.is_empty() {
                        name.to_string()
                    } else {
                        format!("{key}.{name}")
                    };
                }
            }
        }
        if key == "." {
            key = "(top level)".into();
        }
        Error::scene(file, key, explain_unknown(&msg))
    })
}

/// serde's "unknown field `x`, expected one of `a`, `b`, …" as a
/// suggestion: the nearest valid key when one is close, else the list. A
/// study or sweep file given as a scene says which command takes it.
fn explain_unknown(msg: &str) -> String {
    let Some(rest) = msg.strip_prefix("unknown field `") else {
        return msg.to_string();
    };
    let Some((field, expected)) = rest.split_once('`') else {
        return msg.to_string();
    };
    if matches!(field, "study" | "variant" | "sweep") {
        return format!(
            "`[{field}]` belongs in a sweep (or study) file, not a scene: run it with \
             `gkdem sweep FILE` (`--slurm` for a cluster) or `gkdem study FILE`"
        );
    }
    let valid: Vec<&str> = expected
        .split('`')
        .skip(1)
        .step_by(2)
        .filter(|k| !k.is_empty())
        .collect();
    let best = valid
        .iter()
        .map(|k| (edit_distance(field, k), *k))
        .min_by_key(|(d, _)| *d);
    match best {
        Some((d, k)) if d <= (field.chars().count() / 3).max(2) => {
            format!("unknown key `{field}`: did you mean `{k}`?")
        }
        _ if valid.is_empty() => format!("unknown key `{field}`"),
        _ => format!(
            "unknown key `{field}`; the keys here are {}",
            valid.join(", ")
        ),
    }
}

/// Levenshtein distance (insertions, deletions, substitutions).
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diag = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let up = row[j + 1];
            row[j + 1] = (up + 1).min(row[j] + 1).min(diag + usize::from(ca != cb));
            diag = up;
        }
    }
    row[b.len()]
}

/// Apply `key.path=VALUE` (VALUE in TOML syntax; a bare word that is not TOML
/// is taken as a string, so `--set loading.velocity=4e-5 m/s` works unquoted).
/// Numeric segments index arrays: `contacts.mastic_mastic.kelvin.0.modulus`.
pub fn apply_override(file: &str, root: &mut toml::Value, assignment: &str) -> Result<()> {
    let (key, text) = assignment
        .split_once('=')
        .ok_or_else(|| Error::Usage(format!("--set `{assignment}`: expected key.path=VALUE")))?;
    set_value(file, root, key.trim(), parse_override_value(text.trim()))
}

/// The deepest key a scene or `--set` may name: the deepest scene key
/// today is 4 (`contacts.mastic_mastic.kelvin.0.modulus` is 5 with the
/// index); 32 leaves room for any nesting a scene will grow.
pub const MAX_KEY_DEPTH: usize = 32;

/// Set the value at dotted `key` (creating tables on the way; numeric
/// segments index arrays). Validation happens afterwards, as for the file.
pub fn set_value(file: &str, root: &mut toml::Value, key: &str, value: toml::Value) -> Result<()> {
    if key.is_empty() {
        return Err(Error::Usage("--set: empty key".into()));
    }
    let segments: Vec<&str> = key.split('.').collect();
    // Deeper trees are no scene's and would exhaust the stack of every
    // recursive walk after this (validation, writing back, dropping).
    if segments.len() > MAX_KEY_DEPTH {
        return Err(Error::scene(
            file,
            "--set",
            format!(
                "`{key}` has {} dotted segments; scene keys are at most {MAX_KEY_DEPTH} deep",
                segments.len()
            ),
        ));
    }
    let mut node = root;
    for (i, seg) in segments.iter().enumerate() {
        let last = i + 1 == segments.len();
        let here = segments[..=i].join(".");
        node = match node {
            toml::Value::Table(t) => {
                if last {
                    t.insert(seg.to_string(), value);
                    return Ok(());
                }
                t.entry(seg.to_string())
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            }
            toml::Value::Array(a) => {
                let idx: usize = seg.parse().map_err(|_| {
                    Error::scene(
                        file,
                        &here,
                        format!("--set: `{seg}` is not an index into an array"),
                    )
                })?;
                let len = a.len();
                let slot = a.get_mut(idx).ok_or_else(|| {
                    Error::scene(
                        file,
                        &here,
                        format!("--set: index {idx} out of range (array has {len})"),
                    )
                })?;
                if last {
                    *slot = value;
                    return Ok(());
                }
                slot
            }
            _ => {
                return Err(Error::scene(
                    file,
                    &here,
                    "--set: this key is a value, not a table or array",
                ))
            }
        };
    }
    Ok(())
}

fn parse_override_value(text: &str) -> toml::Value {
    let doc = format!("v = {text}");
    match doc.parse::<toml::Table>() {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or(toml::Value::String(text.to_string())),
        Err(_) => toml::Value::String(text.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_misspelt_key_gets_the_nearest_valid_one() {
        let m = explain_unknown("unknown field `tensile_strenght`, expected one of `law`, `tensile_strength`, `cohesion`");
        assert_eq!(
            m,
            "unknown key `tensile_strenght`: did you mean `tensile_strength`?"
        );
        let m = explain_unknown("unknown field `zzz`, expected one of `dt`, `steps`");
        assert_eq!(m, "unknown key `zzz`; the keys here are dt, steps");
        assert!(
            explain_unknown("unknown field `study`, expected one of `scene`")
                .contains("gkdem study")
        );
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(explain_unknown("missing field `dt`"), "missing field `dt`");
    }
}
