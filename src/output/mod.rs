//! Outputs of a run: `stress_strain.csv`, `summary.json`, `stress_strain.png`.
//! Every file is written atomically.

mod atomic;
pub mod mcap;
pub mod plot;
pub mod specimen;

use std::fmt::Write as _;
use std::path::Path;

pub use atomic::{create_dir, write_atomic};

use crate::error::{Error, Result};
use crate::run::{Sample, Summary};
use crate::scene::Scene;

/// Write the standard outputs of a run into `dir`.
pub fn write_run_outputs(
    dir: &Path,
    scene: &Scene,
    summary: &Summary,
    samples: &[Sample],
) -> Result<()> {
    create_dir(dir)?;
    write_atomic(
        &dir.join("stress_strain.csv"),
        stress_strain_csv(samples).as_bytes(),
    )?;
    write_json(&dir.join("summary.json"), summary)?;
    let title = format!("{} — {}", scene.name, summary.laws.join(", "));
    plot::stress_strain(&dir.join("stress_strain.png"), &title, samples)?;
    Ok(())
}

/// The CSV text of the samples: `time_s,strain,stress_pa,damage`.
pub fn stress_strain_csv(samples: &[Sample]) -> String {
    let mut s = String::with_capacity(samples.len() * 64 + 64);
    s.push_str("time_s,strain,stress_pa,damage\n");
    for p in samples {
        let _ = writeln!(
            s,
            "{:.9e},{:.9e},{:.9e},{:.9e}",
            p.time_s, p.strain, p.stress_pa, p.damage
        );
    }
    s
}

/// Write a value as pretty JSON, atomically.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(value).map_err(|e| Error::Output {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    write_atomic(path, text.as_bytes())
}
