//! The stepper behind a specimen run: the CPU reference or the GPU path,
//! behind one interface the run loop drives in chunks between events.

use crate::dem::{CpuStepper, Model, State, WallForces};
use crate::error::Result;
use crate::gpu::{Gpu, GpuStepper, Precision};

/// A stepper the run loop can drive.
pub enum Engine<'g> {
    /// The f64 CPU reference.
    Cpu(Box<CpuStepper>),
    /// The wgpu path; `cache` holds the last state read back.
    Gpu {
        /// The GPU stepper.
        stepper: Box<GpuStepper<'g>>,
        /// The state as last read back, if current.
        cache: Option<State>,
        /// Adapter description.
        adapter: String,
    },
}

impl Engine<'_> {
    /// The fixed model.
    pub fn model(&self) -> &Model {
        match self {
            Engine::Cpu(s) => &s.model,
            Engine::Gpu { stepper, .. } => &stepper.model,
        }
    }

    /// Steps done.
    pub fn step_count(&self) -> u64 {
        match self {
            Engine::Cpu(s) => s.state.step,
            Engine::Gpu { stepper, .. } => stepper.step_count(),
        }
    }

    /// `"cpu"` or `"gpu"`.
    pub fn backend(&self) -> &'static str {
        match self {
            Engine::Cpu(_) => "cpu",
            Engine::Gpu { .. } => "gpu",
        }
    }

    /// State precision.
    pub fn precision(&self) -> &'static str {
        match self {
            Engine::Cpu(_) => "f64",
            Engine::Gpu { stepper, .. } => stepper.precision.name(),
        }
    }

    /// The device.
    pub fn adapter(&self) -> String {
        match self {
            Engine::Cpu(_) => super::cpu_adapter(),
            Engine::Gpu { adapter, .. } => adapter.clone(),
        }
    }

    /// Advance `steps` steps; the wall forces at the start of each.
    pub fn advance(&mut self, steps: u64, forces: &mut Vec<WallForces>) -> Result<()> {
        forces.clear();
        match self {
            Engine::Cpu(s) => {
                for _ in 0..steps {
                    forces.push(s.step());
                }
            }
            Engine::Gpu { stepper, cache, .. } => {
                *cache = None;
                forces.extend(stepper.advance(steps)?);
            }
        }
        Ok(())
    }

    /// The model and the current state (the GPU's is read back once per
    /// chunk, when asked).
    pub fn parts(&mut self) -> Result<(&Model, &State)> {
        match self {
            Engine::Cpu(s) => Ok((&s.model, &s.state)),
            Engine::Gpu { stepper, cache, .. } => {
                if cache.is_none() {
                    *cache = Some(stepper.read_state()?);
                }
                match cache {
                    Some(c) => Ok((&stepper.model, c)),
                    None => unreachable!("filled above"),
                }
            }
        }
    }
}

/// The engine on `gpu` (or the CPU reference when none), starting from
/// `cpu`'s state, so both backends start from the same bits.
pub fn engine(gpu: Option<&Gpu>, cpu: CpuStepper, precision: Precision) -> Result<Engine<'_>> {
    match gpu {
        None => Ok(Engine::Cpu(Box::new(cpu))),
        Some(g) => {
            let CpuStepper { model, state, .. } = cpu;
            Ok(Engine::Gpu {
                stepper: Box::new(GpuStepper::new(g, model, &state, precision)?),
                cache: None,
                adapter: g.describe(),
            })
        }
    }
}
