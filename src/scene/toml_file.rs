//! Scene and material files read as TOML value trees: bounded reads,
//! parse errors with their line, paths relative to the file that names them.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// Read a TOML file into a value tree.
pub fn read_toml(path: &Path) -> Result<toml::Value> {
    let text = read_scene_text(path)?;
    parse_toml(&path.display().to_string(), &text)
}

/// The text of a scene or study file, or a clean refusal (exit 2) that says
/// what the path is instead (a folder, a device, a file over
/// [`crate::io::MAX_TEXT_BYTES`], not UTF-8).
fn read_scene_text(path: &Path) -> Result<String> {
    crate::io::read_text_bounded(path).map_err(|e| match e {
        Error::Usage(m) if m.contains("not UTF-8") => {
            Error::Usage(format!("{m} (a scene file is TOML, which is UTF-8)"))
        }
        e => e,
    })
}

/// Parse TOML text into a value tree, with the parser's line and column.
pub fn parse_toml(file: &str, text: &str) -> Result<toml::Value> {
    text.parse::<toml::Table>()
        .map(toml::Value::Table)
        .map_err(|e| {
            let key = e
                .span()
                .map(|s| {
                    let line = text[..s.start.min(text.len())].matches('\n').count() + 1;
                    format!("line {line}")
                })
                .unwrap_or_else(|| "(file)".into());
            Error::scene(file, key, format!("not valid TOML: {}", e.message()))
        })
}

/// Resolve a path relative to the file that names it.
pub fn relative_to(base_file: &Path, p: &str) -> PathBuf {
    let p = Path::new(p);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        base_file.parent().unwrap_or(Path::new(".")).join(p)
    }
}
