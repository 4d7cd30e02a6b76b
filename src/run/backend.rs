//! The one backend policy: which device runs a scene, and why when it is
//! not the one asked for.

use super::{Backend, RunOptions};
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

/// The GPU a run gets (none: the CPU reference) and the reason when the
/// choice differs from what `auto` suggests or from the request.
pub fn choose(opts: &RunOptions, workload: Workload) -> Result<(Option<Gpu>, Option<String>)> {
    match (opts.backend, workload) {
        (Backend::Cpu, _) => Ok((None, None)),
        (Backend::Gpu, _) => Ok((Some(crate::gpu::open(opts.precision)?), None)),
        (Backend::Auto, Workload::TwoParticle) => Ok((
            None,
            Some("the two-particle test (one contact, kinematic) runs on the CPU reference".into()),
        )),
        (Backend::Auto, Workload::Specimen) => match crate::gpu::open(opts.precision) {
            Ok(g) if g.info.device_type == wgpu::DeviceType::Cpu => Ok((
                None,
                Some(format!(
                    "the only GPU adapter is the software one ({}); ran on the CPU reference (use --backend gpu to force it)",
                    g.info.name
                )),
            )),
            Ok(g) => Ok((Some(g), None)),
            Err(e) => Ok((None, Some(format!("{e}; ran on the CPU reference")))),
        },
    }
}
