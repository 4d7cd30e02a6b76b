//! Material files named by a scene: `material = "file.toml"` in a contact
//! type is replaced by the file's `[material]` table (with `file` set to
//! the path as written), so the resolved scene a run folder keeps holds
//! the material itself and resumes without the file.

use std::path::Path;

use super::toml_file::{read_toml, relative_to};
use crate::error::{Error, Result};

/// Inline every `contacts.<type>.material = "path"` of `value` (a scene
/// read from `path`, named `file` in errors).
pub(super) fn inline_materials(file: &str, path: &Path, value: &mut toml::Value) -> Result<()> {
    let Some(contacts) = value.get_mut("contacts").and_then(|c| c.as_table_mut()) else {
        return Ok(());
    };
    for (ty, model) in contacts.iter_mut() {
        let Some(slot) = model.as_table_mut().and_then(|m| m.get_mut("material")) else {
            continue;
        };
        let key = format!("contacts.{ty}.material");
        let rel = match slot {
            toml::Value::String(s) => s.clone(),
            toml::Value::Table(_) => continue,
            other => {
                return Err(Error::scene(
                    file,
                    &key,
                    format!(
                    "`{other}`: a material is a material file's path (a string) or an inline table"
                ),
                ))
            }
        };
        let material_path = relative_to(path, &rel);
        let doc = read_toml(&material_path)
            .map_err(|e| Error::scene(file, &key, format!("cannot read the material file: {e}")))?;
        let shown = material_path.display().to_string();
        let toml::Value::Table(mut top) = doc else {
            return Err(Error::scene(&shown, "(file)", "not a TOML table"));
        };
        let mut table = match top.remove("material") {
            Some(toml::Value::Table(t)) => t,
            _ => {
                return Err(Error::scene(
                    &shown,
                    "material",
                    "missing: a material file holds one [material] table",
                ))
            }
        };
        if let Some(other) = top.keys().next() {
            return Err(Error::scene(
                &shown,
                other,
                "a material file holds only its [material] table",
            ));
        }
        table
            .entry("file")
            .or_insert_with(|| toml::Value::String(rel.clone()));
        *slot = toml::Value::Table(table);
    }
    Ok(())
}
