//! The one backend policy: which device runs a scene, and why when it is
//! not the one asked for.

use super::options::{Backend, RunOptions};
use crate::error::Result;
use crate::gpu::Gpu;

/// What is to be run: the policy for `auto` differs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Workload {
    /// The two-particle test: one contact, kinematic. The CPU reference
    /// runs it in well under a second, so `auto` keeps it there; `gpu` runs
    /// the WGSL law on it (a cross-check of the port).
    TwoParticle,
    /// A specimen: `auto` takes a hardware GPU if there is one (a software
    /// adapter such as lavapipe is slower than the CPU reference).
    Specimen,
}

/// Refuse (exit 2) a request no backend can honour, before any work: a
/// reduced precision on the CPU reference, which steps in f64 only.
pub fn check_request(opts: &RunOptions) -> Result<()> {
    if opts.backend == Backend::Cpu && opts.precision.is_reduced() {
        return Err(crate::error::Error::Usage(format!(
            "--precision {}: the CPU reference runs f64 only; leave --precision out, give `f64`, or use --backend gpu",
            opts.precision.name()
        )));
    }
    Ok(())
}

/// The GPU a run gets (none: the CPU reference) and the reason when the
/// choice differs from what `auto` suggests or from the request.
pub fn choose(opts: &RunOptions, workload: Workload) -> Result<(Option<Gpu>, Option<String>)> {
    // The CPU reference steps in f64 only: a precision it cannot give is
    // refused, never run as f64 without a word.
    check_request(opts)?;
    match (opts.backend, workload) {
        (Backend::Cpu, _) => Ok((None, None)),
        (Backend::Gpu, _) => Ok((Some(crate::gpu::open(opts.precision)?), None)),
        (Backend::Auto, Workload::TwoParticle) => Ok((
            None,
            Some(format!(
                "the two-particle test (one contact, kinematic) runs on the CPU reference{}",
                cpu_precision_note(opts.precision)
            )),
        )),
        (Backend::Auto, Workload::Specimen) => match crate::gpu::open(opts.precision) {
            Ok(g) if g.info.device_type == wgpu::DeviceType::Cpu => Ok((
                None,
                Some(format!(
                    "the only GPU adapter is the software one ({}); ran on the CPU reference (use --backend gpu to force it){}",
                    g.info.name,
                    cpu_precision_note(opts.precision)
                )),
            )),
            Ok(g) => Ok((Some(g), None)),
            Err(e) => Ok((
                None,
                Some(format!(
                    "{e}; ran on the CPU reference{}",
                    cpu_precision_note(opts.precision)
                )),
            )),
        },
    }
}

/// What a run that fell back to the CPU reference says of a reduced
/// `--precision` it could not honour (empty when none was asked for).
fn cpu_precision_note(p: crate::gpu::Precision) -> String {
    if p.is_reduced() {
        format!(" in f64: --precision {} applies to the GPU only", p.name())
    } else {
        String::new()
    }
}
