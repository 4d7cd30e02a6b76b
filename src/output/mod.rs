//! Outputs of a run: `stress_strain.csv`, `summary.json`, `stress_strain.png`.
//! Every file is written atomically.

pub mod calibration_plot;
pub mod lab_plot;
pub mod material_fit;
pub mod material_report;
pub mod mcap;
pub mod plot;
pub mod specimen;
pub mod specimen_report;
pub mod vtu;

use std::fmt::Write as _;
use std::path::Path;

pub use crate::io::{create_dir, write_atomic, write_json};

use crate::error::Result;
use crate::record::{Sample, Summary};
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
