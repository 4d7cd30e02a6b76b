//! One interface for both backends: the run loop and the benchmark drive a
//! `&mut dyn Stepper`, whether the CPU reference (`super::CpuStepper`) or
//! the GPU path (`crate::gpu::GpuStepper`) steps the model.

use super::measures::Measures;
use super::model::Model;
use super::state::{State, WallForces};
use crate::error::Result;

/// A specimen stepper.
pub trait Stepper {
    /// The fixed model.
    fn model(&self) -> &Model;
    /// Steps done.
    fn steps_done(&self) -> u64;
    /// Advance `steps` steps; `forces` gets the wall forces at the start of
    /// each (the load-cell readings of those times).
    fn advance(&mut self, steps: u64, forces: &mut Vec<WallForces>) -> Result<()>;
    /// The model and the current state (a GPU stepper reads its state back
    /// once after each advance, when asked).
    fn parts(&mut self) -> Result<(&Model, &State)>;
    /// The run's measures of the current state (a GPU stepper reduces
    /// them on the device and reads back a few hundred bytes).
    fn measures(&mut self) -> Result<Measures> {
        let (m, s) = self.parts()?;
        Ok(Measures::of(m, s))
    }
    /// The fixtures after the last step: their reactions, energy books and
    /// candidates (a GPU stepper sums the reactions on the device).
    fn fixtures(&mut self) -> Result<super::fixture::Fixtures> {
        let (_, s) = self.parts()?;
        Ok(s.fixtures.clone())
    }
    /// The positions of particles `ids` now, m (a clip gauge's; a GPU
    /// stepper reads the particles back).
    fn positions_of(&mut self, ids: &[usize]) -> Result<Vec<[f64; 3]>> {
        let (_, s) = self.parts()?;
        Ok(ids.iter().map(|&i| s.x[i]).collect())
    }
    /// Every contact's damage D now (the damage map; a GPU stepper reads
    /// only the damage word of each contact).
    fn damage_map(&mut self) -> Result<Vec<f32>> {
        let (_, s) = self.parts()?;
        Ok(s.contacts.iter().map(|c| c.damage as f32).collect())
    }
    /// `"cpu"` or `"gpu"`.
    fn backend(&self) -> &'static str;
    /// State precision: `"f64"` or `"f32"`.
    fn precision(&self) -> &'static str;
    /// The device that steps, in words.
    fn adapter(&self) -> String;
    /// Device-memory bytes a step moves per contact, where the stepper has
    /// a traffic model (the GPU path).
    fn bytes_per_contact_step(&self) -> Option<f64> {
        None
    }
    /// [`Self::bytes_per_contact_step`] by pass and buffer: (pass, buffer,
    /// bytes per contact-step).
    fn traffic_by_buffer(&self) -> Option<Vec<(String, String, f64)>> {
        None
    }
    /// [`Self::bytes_per_contact_step`] with the gathered per-particle
    /// records read from memory once a step (cached), a lower estimate.
    fn bytes_per_contact_step_particles_cached(&self) -> Option<f64> {
        None
    }
    /// Dispatches per step (the GPU path).
    fn dispatches_per_step(&self) -> Option<usize> {
        None
    }
    /// The GPU path on a device with timestamp queries: advance `steps`
    /// steps with every dispatch in its own timed pass and return each
    /// pass's mean device time per step, s, by entry name (`None` where
    /// the stepper cannot time its passes).
    fn pass_times(&mut self, _steps: u64) -> Result<Option<Vec<(String, f64)>>> {
        Ok(None)
    }
}

/// The CPU reference as described in summaries: threads, architecture
/// and the SIMD level of the contact pass.
pub fn cpu_adapter() -> String {
    cpu_adapter_with(super::lanes::SimdLevel::detect().unwrap_or(super::lanes::SimdLevel::Baseline))
}

/// [`cpu_adapter`] for a stepper whose contact loop is `level`.
pub fn cpu_adapter_with(level: super::lanes::SimdLevel) -> String {
    let n = rayon::current_num_threads();
    format!(
        "CPU reference ({n} thread{}, {}, {} contact lanes)",
        if n == 1 { "" } else { "s" },
        std::env::consts::ARCH,
        level.name()
    )
}

impl Stepper for super::CpuStepper {
    fn model(&self) -> &Model {
        &self.model
    }
    fn steps_done(&self) -> u64 {
        self.step_count()
    }
    fn advance(&mut self, steps: u64, forces: &mut Vec<WallForces>) -> Result<()> {
        forces.clear();
        for _ in 0..steps {
            forces.push(self.step());
        }
        Ok(())
    }
    fn parts(&mut self) -> Result<(&Model, &State)> {
        Ok(self.model_and_state())
    }
    fn backend(&self) -> &'static str {
        "cpu"
    }
    fn precision(&self) -> &'static str {
        "f64"
    }
    fn adapter(&self) -> String {
        // The level this stepper really uses (set_simd_level may change it).
        cpu_adapter_with(self.simd_level())
    }
}
