//! `gkdem info`: the CPU reference and every GPU adapter with what it can
//! do (f64, float atomics, timestamps, limits) and the precision it runs.

use std::fmt::Write as _;

use crate::gpu::{self, Precision};

/// The machine as `gkdem info` prints it.
pub fn describe_machine() -> String {
    let mut s = format!(
        "gkdem {} — CPU reference: {}\n",
        env!("CARGO_PKG_VERSION"),
        crate::dem::cpu_adapter()
    );
    let adapters = gpu::adapters();
    if adapters.is_empty() {
        s.push_str("no GPU adapter found (Vulkan/Metal/DX12); install a driver, e.g. `apt-get install mesa-vulkan-drivers libvulkan1` for lavapipe\n");
    }
    for a in adapters {
        let _ = writeln!(
            s,
            "{} — {} {} ({})",
            a.name, a.backend, a.device_type, a.driver
        );
        let _ = writeln!(
            s,
            "  f64: {}  float atomics: {}  timestamp queries: {}  default precision: {}",
            a.f64,
            a.float_atomics,
            a.timestamp_queries,
            Precision::Auto.resolve(a.f64).name()
        );
        let _ = writeln!(
            s,
            "  max storage binding {} MiB, {} storage buffers per stage, max buffer {} MiB, {} workgroups per dimension, {} invocations per workgroup",
            a.max_storage_buffer_binding_size >> 20,
            a.max_storage_buffers_per_shader_stage,
            a.max_buffer_size >> 20,
            a.max_compute_workgroups_per_dimension,
            a.max_compute_invocations_per_workgroup
        );
    }
    let _ = writeln!(
        s,
        "precision mixed on a GPU: {}",
        gpu::MIXED_SPECIMEN_LIMITS
    );
    let _ = writeln!(s, "precision f32 on a GPU: {}", gpu::F32_SPECIMEN_LIMITS);
    s
}
