//! `gkdem check`: every check `run` makes before it steps — the budget and
//! the estimate, the specimen (from the cache, or generated) and the Δt
//! bound, and with `--backend gpu` the adapter and the precision — and
//! nothing written but the specimen cache.

use std::path::Path;

use super::budget::{self, Estimate};
use super::options::Backend;
use crate::error::Result;
use crate::gpu::Precision;
use crate::scene::{Scene, SceneKind};

/// What `gkdem check` found on a valid scene.
#[derive(Clone, Debug)]
pub struct Checked {
    /// The estimate the budget was judged on.
    pub estimate: Estimate,
    /// Specimen scenes: particles, contacts and Δt/Δt_c of the built model.
    pub specimen: Option<(usize, usize, f64)>,
    /// `--backend gpu`: the adapter and the precision a run would get.
    pub gpu: Option<String>,
}

/// Check `scene` as `run` would, without running it. `on_estimate` sees
/// the estimate before the specimen is generated (which can take long).
pub fn check(
    scene: &Scene,
    max_memory_gib: Option<f64>,
    backend: Backend,
    precision: Precision,
    on_estimate: impl FnOnce(&Estimate),
) -> Result<Checked> {
    let estimate = budget::preflight(scene, budget::memory_limit(max_memory_gib))?;
    on_estimate(&estimate);
    let mut specimen = None;
    if let SceneKind::Specimen(spec) = &scene.kind {
        // The specimen (from the cache) and the Δt_c refusal, as `run`.
        let (_, model) = super::specimen::prepare(scene, spec, true)?;
        specimen = Some((
            model.particles(),
            model.contacts(),
            scene.dt / model.dt_critical.0,
        ));
    }
    let mut gpu = None;
    if backend == Backend::Gpu {
        // The same adapter and precision checks as `run --backend gpu`.
        let g = crate::gpu::open(precision)?;
        g.check_precision(precision)?;
        gpu = Some(format!("{} ({})", g.describe(), precision.on(&g).name()));
    }
    Ok(Checked {
        estimate,
        specimen,
        gpu,
    })
}

impl Checked {
    /// The line `gkdem check` prints for the scene file `path`.
    pub fn line(&self, path: &Path, scene: &Scene) -> String {
        let mut extra = String::new();
        if let Some((particles, contacts, ratio)) = self.specimen {
            extra = format!("; {particles} particles, {contacts} contacts, Δt/Δt_c = {ratio:.3}");
        }
        if let Some(g) = &self.gpu {
            extra.push_str(&format!("; GPU {g}"));
        }
        format!(
            "{}: ok ({}; about {:.3e} steps, {:.3} GiB{extra})",
            path.display(),
            scene.name,
            self.estimate.steps,
            self.estimate.memory_bytes / (1u64 << 30) as f64
        )
    }
}
