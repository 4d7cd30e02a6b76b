//! The GPU path through wgpu: device setup, the WGSL passes of `shaders/`
//! specialised per scene with `override` constants, and the stepper that
//! runs many steps per submit and reads back only at sample steps.
//!
//! Precision: `mixed` by default where the adapter has SHADER_F64 (the
//! accumulating state in f64, the rest in f32), else f32; `f64` throughout
//! on request.
//! In the WGSL `real` is the type of geometry, law table, increments,
//! velocities and forces, `acc` the type of the accumulating state (both
//! the same type at f32 and f64). Law coefficients are made on the host in
//! f64 (SPEC §4) and rounded once.
//! Positions are displacements from the reference configuration, and each
//! contact keeps its reference separation, so f32 never subtracts large
//! absolute coordinates.

mod buffers;
mod fixtures;
pub mod kernel;
pub mod layout;
pub mod measures;
pub mod passes;
pub mod profile;
mod readback;
pub mod stepper;
pub mod two_particle;

use serde::Serialize;

use crate::error::{Error, Result};

pub use stepper::GpuStepper;

/// Floating-point precision of the GPU state.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, clap::ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    /// The default: `mixed` where the adapter has SHADER_F64, else `f32`
    /// (mixed is the precision measured valid at the paper's loading rate,
    /// docs/error_vs_time.md). Resolved against the adapter
    /// ([`Precision::on`]) before anything is built.
    #[default]
    Auto,
    /// 32-bit floats (every adapter).
    F32,
    /// 64-bit floats (adapters with SHADER_F64).
    F64,
    /// The accumulating state in f64 — displacements, opening and shear
    /// displacement (and their largest values), F_n and F_s, the Kelvin
    /// displacements — everything else in f32: geometry, law table,
    /// increments, velocities, contact forces (their gather sums in f64)
    /// and damage (adapters with SHADER_F64).
    Mixed,
}

impl Precision {
    /// `"f32"` or `"f64"`.
    pub fn name(self) -> &'static str {
        match self {
            Precision::Auto => "auto",
            Precision::F32 => "f32",
            Precision::F64 => "f64",
            Precision::Mixed => "mixed",
        }
    }
    /// Bytes per real (the storage precision of a buffer: pass
    /// [`Self::real`] or [`Self::acc`] of a run's precision).
    /// (`Auto` unresolved counts as `Mixed` here and in [`Self::real`] and
    /// [`Self::acc`]: built on an adapter without SHADER_F64 it fails to
    /// compile its shaders, with a message, rather than run another
    /// precision than it says.)
    pub fn size(self) -> usize {
        match self {
            Precision::F32 => 4,
            Precision::F64 | Precision::Mixed | Precision::Auto => 8,
        }
    }
    /// The precision of everything but the accumulating state (`real`).
    pub fn real(self) -> Precision {
        match self {
            Precision::F64 => Precision::F64,
            Precision::F32 | Precision::Mixed | Precision::Auto => Precision::F32,
        }
    }
    /// The precision of the accumulating state (`acc`).
    pub fn acc(self) -> Precision {
        match self {
            Precision::F32 => Precision::F32,
            Precision::F64 | Precision::Mixed | Precision::Auto => Precision::F64,
        }
    }
    /// The state and the rest at two precisions (mixed): the particle pass
    /// then keeps an f32 copy of the displacements for the contact pass.
    pub fn split(self) -> bool {
        self.acc() != self.real()
    }
    /// `f32` or `mixed`: a precision below the CPU reference's f64.
    pub fn is_reduced(self) -> bool {
        matches!(self, Precision::F32 | Precision::Mixed)
    }
    /// The adapter must have SHADER_F64 (`Auto` does not: it resolves to
    /// f32 without).
    pub fn needs_f64(self) -> bool {
        self != Precision::Auto && self.acc() == Precision::F64
    }
    /// The precision a run on an adapter with (`has_f64`) or without
    /// SHADER_F64 gets: `Auto` resolved, any other as it is.
    pub fn resolve(self, has_f64: bool) -> Precision {
        match self {
            Precision::Auto if has_f64 => Precision::Mixed,
            Precision::Auto => Precision::F32,
            p => p,
        }
    }
    /// [`Self::resolve`] on `gpu`.
    pub fn on(self, gpu: &Gpu) -> Precision {
        self.resolve(gpu.has_f64)
    }
}

/// The one check of a precision against an adapter's capability: `Err`
/// (exit 2) when `precision` needs SHADER_F64 and the adapter `name` lacks it.
fn check_precision(precision: Precision, has_f64: bool, name: &str) -> Result<()> {
    if precision.needs_f64() && !has_f64 {
        return Err(Error::Usage(format!(
            "--precision {}: the adapter {name} has no SHADER_F64; use --precision f32",
            precision.name()
        )));
    }
    Ok(())
}

impl Gpu {
    /// [`check_precision`] on this adapter: `Err` (exit 2) when `precision`
    /// needs SHADER_F64 and the adapter lacks it.
    pub fn check_precision(&self, precision: Precision) -> Result<()> {
        check_precision(precision, self.has_f64, &self.info.name)
    }
}

/// What an f32 specimen run on the GPU can and cannot resolve (a warning in
/// its summary, a line of `gkdem info`; measured in tests/gpu.rs and
/// docs/error_vs_time.md).
pub const F32_SPECIMEN_LIMITS: &str = "GPU f32 state: the displacements are compensated sums kept \
     across steps, but the compensated sums of F_n and the normal Kelvin displacements last one step, and \
     the openings and the shear history are plain f32 sums, so their increments far below a value's ulp \
     are lost; at the paper's loading rate this was measured within 2.3e-5 of the CPU f64 load cell over \
     20,000 steps from rest, but 20,000 steps from the reduced mastic's state at 0.6 % strain put the \
     window's peak 2.3e-3 and the contact forces 30 % off, with a contact broken that the reference \
     keeps (docs/error_vs_time.md); quote results from --precision mixed (the default where the adapter \
     has SHADER_F64), f64 or the CPU reference";

/// What a mixed-precision run resolves (a line of `gkdem info`; measured in
/// tests/gpu.rs and docs/error_vs_time.md).
pub const MIXED_SPECIMEN_LIMITS: &str = "GPU mixed state: the displacements, openings, shear \
     displacements, F_n, F_s and Kelvin displacements accumulate in f64; each step's increments, the \
     geometry, the law table, velocities, contact forces and damage are f32 (relative error ~6e-8 a \
     step, unbiased). At the paper's loading rate it was measured within 4.0e-7 of the CPU f64 load \
     cell over 5,000 steps from rest (f32: 1.4e-5) and breaks the slow two-particle GK-Brittle \
     contact within 19 of its 4.16e6 steps (f32 never breaks it); from the reduced mastic's state at \
     0.6 % strain, 20,000 steps put the window's peak 1.3e-6 off (f64: 1.4e-6); needs SHADER_F64";

/// An open device.
pub struct Gpu {
    /// The adapter.
    pub adapter: wgpu::Adapter,
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// Adapter name, backend and driver.
    pub info: wgpu::AdapterInfo,
    /// The device has SHADER_F64.
    pub has_f64: bool,
    /// The device has TIMESTAMP_QUERY (per-pass GPU times in the bench).
    pub has_timestamps: bool,
}

impl Gpu {
    /// A one-line description: name, backend, driver.
    pub fn describe(&self) -> String {
        format!(
            "{} ({:?}, {} {})",
            self.info.name, self.info.backend, self.info.driver, self.info.driver_info
        )
    }
}

fn instance() -> wgpu::Instance {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    // WGPU_BACKEND (from_env) may narrow it; otherwise Vulkan/Metal/DX12.
    if desc.backends.is_empty() || desc.backends == wgpu::Backends::all() {
        desc.backends = wgpu::Backends::PRIMARY;
    }
    wgpu::Instance::new(desc)
}

/// Open the best adapter (high performance first) with the features this
/// program uses and the adapter's own limits (lavapipe and real GPUs both
/// exceed WebGPU's default storage-buffer counts).
pub fn open(precision: Precision) -> Result<Gpu> {
    let instance = instance();
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
        power_preference: wgpu::PowerPreference::HighPerformance,
        ..Default::default()
    }))
    .map_err(|e| {
        Error::Run(format!(
            "no GPU adapter ({e}); install a Vulkan driver (e.g. `apt-get install mesa-vulkan-drivers libvulkan1` for lavapipe) or use --backend cpu"
        ))
    })?;
    let info = adapter.get_info();
    let has_f64 = adapter.features().contains(wgpu::Features::SHADER_F64);
    check_precision(precision, has_f64, &info.name)?;
    let mut features = wgpu::Features::empty();
    if has_f64 {
        features |= wgpu::Features::SHADER_F64;
    }
    let has_timestamps = adapter.features().contains(wgpu::Features::TIMESTAMP_QUERY);
    if has_timestamps {
        features |= wgpu::Features::TIMESTAMP_QUERY;
    }
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("gkdem"),
        required_features: features,
        required_limits: adapter.limits(),
        ..Default::default()
    }))
    .map_err(|e| Error::Run(format!("GPU device on {}: {e}", info.name)))?;
    Ok(Gpu {
        adapter,
        device,
        queue,
        info,
        has_f64,
        has_timestamps,
    })
}

/// What `gkdem info` reports for one adapter.
#[derive(Clone, Debug, Serialize)]
pub struct AdapterReport {
    /// Adapter name.
    pub name: String,
    /// Backend (Vulkan, Metal, DX12).
    pub backend: String,
    /// Device type (discrete, integrated, CPU).
    pub device_type: String,
    /// Driver and its version.
    pub driver: String,
    /// SHADER_F64.
    pub f64: bool,
    /// Float atomics on storage buffers.
    pub float_atomics: bool,
    /// Timestamp queries.
    pub timestamp_queries: bool,
    /// Largest storage buffer binding, bytes.
    pub max_storage_buffer_binding_size: u64,
    /// Storage buffers per shader stage.
    pub max_storage_buffers_per_shader_stage: u32,
    /// Largest buffer, bytes.
    pub max_buffer_size: u64,
    /// Workgroups per dispatch dimension.
    pub max_compute_workgroups_per_dimension: u32,
    /// Invocations per workgroup.
    pub max_compute_invocations_per_workgroup: u32,
}

/// Every adapter wgpu finds.
pub fn adapters() -> Vec<AdapterReport> {
    let instance = instance();
    pollster::block_on(instance.enumerate_adapters(wgpu::Backends::PRIMARY))
        .into_iter()
        .map(|a| {
            let i = a.get_info();
            let f = a.features();
            let l = a.limits();
            AdapterReport {
                name: i.name,
                backend: format!("{:?}", i.backend),
                device_type: format!("{:?}", i.device_type),
                driver: format!("{} {}", i.driver, i.driver_info),
                f64: f.contains(wgpu::Features::SHADER_F64),
                float_atomics: f.contains(wgpu::Features::SHADER_FLOAT32_ATOMIC),
                timestamp_queries: f.contains(wgpu::Features::TIMESTAMP_QUERY),
                max_storage_buffer_binding_size: l.max_storage_buffer_binding_size,
                max_storage_buffers_per_shader_stage: l.max_storage_buffers_per_shader_stage,
                max_buffer_size: l.max_buffer_size,
                max_compute_workgroups_per_dimension: l.max_compute_workgroups_per_dimension,
                max_compute_invocations_per_workgroup: l.max_compute_invocations_per_workgroup,
            }
        })
        .collect()
}

/// The WGSL source of a pass: the prelude (`real`, override constants),
/// the shared files, then the entry file.
pub fn shader_source(precision: Precision, entry: &str) -> String {
    let real = precision.real().name();
    let acc = precision.acc().name();
    let mut s = format!(
        "// gkdem: generated prelude\nalias real = {real};\nalias acc = {acc};\n\
         override K: u32 = 3u;\noverride SHEAR: bool = true;\noverride ROTATION: bool = true;\n\
         override DAMPING: bool = true;\noverride WG: u32 = 64u;\n\
         override FIXTURES: bool = false;\n\n\
         // f32 state: compensated sums where they matter (law/gk.wgsl).\n\
         const SINGLE: bool = {single};\n\
         // f64 state, f32 rest: the particle pass keeps an f32 copy of the\n\
         // displacements for the contact pass.\n\
         const MIXED: bool = {mixed};\n\n",
        single = precision == Precision::F32,
        mixed = precision.split()
    );
    s.push_str(include_str!("../../shaders/common/params.wgsl"));
    if matches!(entry, "contact" | "wall") {
        s.push_str(include_str!("../../shaders/common/wall_sum.wgsl"));
    }
    if matches!(entry, "measures" | "measures_sum") {
        s.push_str(include_str!("../../shaders/common/measures.wgsl"));
    }
    if matches!(entry, "fixture" | "fixture_test") {
        s.push_str(include_str!("../law/fixture.wgsl"));
    }
    // The measures derive D with the softening law's own function.
    if matches!(entry, "contact" | "law_test" | "two_particle" | "measures") {
        // The laws in the order of src/law/: table, GK, contact, brittle, bilinear.
        for part in [
            include_str!("../law/table.wgsl"),
            include_str!("../law/gk.wgsl"),
            include_str!("../law/contact.wgsl"),
            include_str!("../law/brittle.wgsl"),
            include_str!("../law/bilinear.wgsl"),
        ] {
            s.push_str(part);
        }
    }
    s.push_str(match entry {
        "contact" => include_str!("../../shaders/contact.wgsl"),
        "particle" => include_str!("../../shaders/particle.wgsl"),
        "wall" => include_str!("../../shaders/wall.wgsl"),
        "measures" => include_str!("../../shaders/measures.wgsl"),
        "measures_sum" => include_str!("../../shaders/measures_sum.wgsl"),
        "law_test" => include_str!("../../shaders/law_test.wgsl"),
        "two_particle" => include_str!("../../shaders/two_particle.wgsl"),
        "fixture" => include_str!("../../shaders/fixture.wgsl"),
        "fixture_sum" => include_str!("../../shaders/fixture_sum.wgsl"),
        other => unreachable!("no shader {other}"),
    });
    s
}

/// Round f64 values to a storage precision (F32 or F64; Mixed stores as
/// F64), as bytes.
pub fn pack(values: &[f64], precision: Precision) -> Vec<u8> {
    match precision {
        Precision::F32 => values
            .iter()
            .flat_map(|v| (*v as f32).to_le_bytes())
            .collect(),
        _ => values.iter().flat_map(|v| v.to_le_bytes()).collect(),
    }
}

/// The inverse of [`pack`].
pub fn unpack(bytes: &[u8], precision: Precision) -> Vec<f64> {
    match precision {
        Precision::F32 => bytes
            .chunks_exact(4)
            .map(|c| f64::from(f32::from_le_bytes([c[0], c[1], c[2], c[3]])))
            .collect(),
        _ => bytes
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]))
            .collect(),
    }
}
