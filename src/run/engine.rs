//! The stepper behind a specimen run or benchmark: the CPU reference or
//! the GPU path, as one `Box<dyn Stepper>`.

use crate::dem::{CpuStepper, Stepper};
use crate::error::Result;
use crate::gpu::{Gpu, GpuStepper, Precision};

/// The stepper on `gpu` (or the CPU reference when none), starting from
/// `cpu`'s state, so both backends start from the same bits.
pub fn engine(
    gpu: Option<&Gpu>,
    cpu: CpuStepper,
    precision: Precision,
) -> Result<Box<dyn Stepper + '_>> {
    match gpu {
        None => Ok(Box::new(cpu)),
        Some(g) => {
            let (model, state) = cpu.into_parts();
            Ok(Box::new(GpuStepper::new(g, model, &state, precision)?))
        }
    }
}
