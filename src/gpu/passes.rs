//! The wgpu pieces every GPU pass is built from: a compute pipeline of a
//! WGSL entry point, storage buffers, bind groups checked by name against
//! the shader, read-back through a staging buffer, and [`Pass`] (pipeline,
//! bind group, dispatch size). No stepping here: the stepper, the measures
//! and the kernel tests use these.

use wgpu::util::DeviceExt as _;

use super::{shader_source, Gpu, Precision};
use crate::error::{Error, Result};

/// Workgroup size of the contact and particle passes (and of the wall sum:
/// a power of two within its 256-entry workgroup arrays).
pub const WORKGROUP: u32 = 64;
const _: () = assert!(WORKGROUP.is_power_of_two() && WORKGROUP <= 256);

/// Build a compute pipeline of `entry` specialised by `constants`.
pub fn pipeline(
    gpu: &Gpu,
    precision: Precision,
    entry: &str,
    constants: &[(&str, f64)],
) -> Result<wgpu::ComputePipeline> {
    let src = shader_source(precision, entry);
    let scope = gpu.device.push_error_scope(wgpu::ErrorFilter::Validation);
    let module = gpu
        .device
        .create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(entry),
            source: wgpu::ShaderSource::Wgsl(src.into()),
        });
    let p = gpu
        .device
        .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(entry),
            layout: None,
            module: &module,
            entry_point: Some("main"),
            compilation_options: wgpu::PipelineCompilationOptions {
                constants,
                zero_initialize_workgroup_memory: false,
            },
            cache: None,
        });
    if let Some(e) = pollster::block_on(scope.pop()) {
        return Err(Error::Run(format!("GPU shader {entry}.wgsl: {e}")));
    }
    Ok(p)
}

/// Bytes of a stub buffer: one `vec4<f64>`, the largest element a binding
/// has (a 16-byte stub failed validation for `array<vec4<f64>>`).
const STUB_BYTES: usize = 32;

/// A storage buffer with `bytes` (at least [`STUB_BYTES`]: unused bindings
/// get a stub, so a scene allocates only what it needs).
pub fn storage(gpu: &Gpu, label: &str, bytes: &[u8]) -> wgpu::Buffer {
    let mut b = bytes.to_vec();
    if b.len() < STUB_BYTES {
        b.resize(STUB_BYTES, 0);
    }
    gpu.device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: &b,
            usage: wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_SRC
                | wgpu::BufferUsages::COPY_DST,
        })
}

/// Read a buffer back (blocking) through `staging`, which must be large enough.
pub fn read_buffer(
    gpu: &Gpu,
    src: &wgpu::Buffer,
    staging: &wgpu::Buffer,
    size: u64,
) -> Result<Vec<u8>> {
    let mut enc = gpu
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("readback"),
        });
    enc.copy_buffer_to_buffer(src, 0, staging, 0, size);
    gpu.queue.submit([enc.finish()]);
    map_read(gpu, staging, size, "readback")
}

/// The first `size` bytes of a `MAP_READ` buffer once the submitted work
/// that writes it is done (blocking); `what` names the read in errors.
pub(super) fn map_read(
    gpu: &Gpu,
    staging: &wgpu::Buffer,
    size: u64,
    what: &str,
) -> Result<Vec<u8>> {
    let slice = staging.slice(0..size);
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    gpu.device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| Error::Run(format!("GPU poll: {e}")))?;
    rx.recv()
        .map_err(|e| Error::Run(format!("GPU {what}: {e}")))?
        .map_err(|e| Error::Run(format!("GPU {what}: {e}")))?;
    let data = slice
        .get_mapped_range()
        .map_err(|e| Error::Run(format!("GPU {what}: {e}")))?
        .to_vec();
    staging.unmap();
    Ok(data)
}

/// A bind group of `pipeline` whose bindings are named: `buffers[i]` must
/// be the WGSL variable at `@binding(i)` of `entry` (checked against the
/// shader text, so a binding moved in the WGSL fails at set-up, not as a
/// silently wrong run).
pub(super) fn bind_named(
    gpu: &Gpu,
    pipeline: &wgpu::ComputePipeline,
    precision: Precision,
    entry: &str,
    buffers: &[(&str, &wgpu::Buffer)],
) -> Result<wgpu::BindGroup> {
    let src = shader_source(precision, entry);
    for (i, (name, _)) in buffers.iter().enumerate() {
        let decl = format!("@binding({i}) var");
        let found = src
            .lines()
            .find(|l| l.contains(&decl))
            .and_then(|l| l.split('>').nth(1).or(Some(l)))
            .and_then(|rest| rest.split(':').next())
            .map(|v| v.trim().trim_start_matches("var").trim().to_string());
        if found.as_deref() != Some(*name) {
            return Err(Error::Run(format!(
                "GPU pass {entry}: binding {i} is `{}` in the WGSL, the host binds `{name}`",
                found.unwrap_or_default()
            )));
        }
    }
    let layout = pipeline.get_bind_group_layout(0);
    let entries: Vec<wgpu::BindGroupEntry> = buffers
        .iter()
        .enumerate()
        .map(|(i, (_, b))| wgpu::BindGroupEntry {
            binding: i as u32,
            resource: b.as_entire_binding(),
        })
        .collect();
    Ok(gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(entry),
        layout: &layout,
        entries: &entries,
    }))
}

/// One compute pass: its pipeline, bind group and dispatch size.
pub(super) struct Pass {
    pipeline: wgpu::ComputePipeline,
    bind_group: wgpu::BindGroup,
    workgroups: u32,
    /// The bound buffers' names and sizes (bytes), for the traffic model.
    pub(super) bound: Vec<(String, u64)>,
}

impl Pass {
    /// The pass of `entry` with `buffers` bound by name, dispatched as
    /// `workgroups` workgroups.
    pub(super) fn build(
        gpu: &Gpu,
        p: Precision,
        constants: &[(&str, f64)],
        entry: &str,
        workgroups: u32,
        buffers: &[(&str, &wgpu::Buffer)],
    ) -> Result<Self> {
        let pipeline = pipeline(gpu, p, entry, constants)?;
        let bind_group = bind_named(gpu, &pipeline, p, entry, buffers)?;
        Ok(Pass {
            pipeline,
            bind_group,
            workgroups,
            bound: buffers
                .iter()
                .map(|(name, b)| (name.to_string(), b.size()))
                .collect(),
        })
    }

    pub(super) fn encode(&self, pass: &mut wgpu::ComputePass<'_>) {
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.bind_group, &[]);
        pass.dispatch_workgroups(self.workgroups, 1, 1);
    }
}
