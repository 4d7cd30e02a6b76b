//! `gkdem check`: every check `run` makes before it steps — the budget and
//! the estimate, the specimen (from the cache, or generated) and the Δt
//! bound, and with `--backend gpu` the adapter and the precision — with the
//! stepping rate timed for half a second on the backend a run would get, and so
//! the expected wall time; nothing written but the specimen cache.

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
    /// Specimen scenes: the stepping rate measured on the backend a run
    /// would get ([`Rate`]), and so the expected wall time.
    pub rate: Option<Rate>,
}

/// A stepping rate measured on a scene's model.
#[derive(Clone, Debug)]
pub struct Rate {
    /// Steps per second.
    pub steps_per_s: f64,
    /// Steps timed.
    pub steps: u64,
    /// `cpu` or `gpu`.
    pub backend: &'static str,
}

/// Step `st` for about `budget_s` seconds (a few warm-up steps first: a
/// GPU compiles its pipelines on the first submit) and return its rate.
/// Steps from the model's start, so its cost is the run's early cost.
pub fn measure_rate(st: &mut dyn crate::dem::Stepper, budget_s: f64) -> Result<Rate> {
    let mut forces = Vec::new();
    st.advance(5, &mut forces)?;
    let mut chunk = 20u64;
    let (mut steps, mut spent) = (0u64, 0.0);
    while spent < budget_s && steps < 1_000_000 {
        let t = std::time::Instant::now();
        st.advance(chunk, &mut forces)?;
        // A GPU submit returns before its work is done: reading a measure
        // back waits for it.
        let _ = st.measures()?;
        spent += t.elapsed().as_secs_f64();
        steps += chunk;
        chunk *= 2;
    }
    Ok(Rate {
        steps_per_s: steps as f64 / spent.max(1e-9),
        steps,
        backend: st.backend(),
    })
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
    let mut rate = None;
    if let SceneKind::Specimen(spec) = &scene.kind {
        // The specimen (from the cache) and the Δt_c refusal, as `run`.
        let (_, model) = super::specimen::prepare(scene, spec, true)?;
        specimen = Some((
            model.particles(),
            model.contacts(),
            scene.dt / model.dt_critical.0,
        ));
        // The rate on the backend `run` would choose, timed for about half
        // a second: with the step count, the expected wall time.
        let opts = super::options::RunOptions {
            backend,
            precision,
            ..Default::default()
        };
        let (g, _) = super::backend::choose(&opts, super::backend::Workload::Specimen)?;
        let cpu = crate::dem::CpuStepper::new(model);
        let mut st = super::engine::engine(g.as_ref(), cpu, precision)?;
        rate = Some(measure_rate(st.as_mut(), 0.5)?);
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
        rate,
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
        if let Some(r) = &self.rate {
            extra.push_str(&format!(
                "; expected wall time {} on {} ({:.3e} steps/s over {} steps here; an upper bound where the run stops after its peak)",
                super::progress::hms(self.estimate.steps / r.steps_per_s),
                r.backend,
                r.steps_per_s,
                r.steps
            ));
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
