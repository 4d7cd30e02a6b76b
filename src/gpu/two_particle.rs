//! The two-particle test (§4) on the GPU (`shaders/two_particle.wgsl`).

use super::layout::law_table;
use super::passes::{bind_named, pipeline, read_buffer, storage};
use super::{pack, unpack, Gpu, Precision};
use crate::error::{Error, Result};
use crate::law::{ContactGeometry, ContactLaw};

/// Steps per dispatch: long enough to amortise a submit, short enough to
/// stay far from a driver's watchdog.
pub const CHUNK: u32 = 65_536;

/// What the GPU run returns: the peak over every step and the samples.
#[derive(Clone, Debug)]
pub struct GpuTwoParticle {
    /// Steps run.
    pub steps: u64,
    /// Break step, if it broke.
    pub broken_at: Option<u64>,
    /// Peak stress, Pa, and its step.
    pub peak: (f64, u64),
    /// (step, stress Pa, damage) every `sample_every` steps.
    pub samples: Vec<(u64, f64, f64)>,
    /// Stress and damage at the last step.
    pub last: (f64, f64),
    /// `stop` asked the run to end before its last step.
    pub interrupted: bool,
}

/// The buffers of the two-particle pass, named as in two_particle.wgsl.
struct Buffers {
    laws: wgpu::Buffer,
    /// `(s, A_c, 1/s, 0)` and `(Δu, 0, 0, 0)`.
    contact_setup: wgpu::Buffer,
    /// The contact's packed state and its f32 compensations.
    state: wgpu::Buffer,
    /// Total steps, sample interval, steps done, break step, peak step.
    control: wgpu::Buffer,
    peak: wgpu::Buffer,
    samples: wgpu::Buffer,
}

impl Buffers {
    fn upload(
        gpu: &Gpu,
        p: Precision,
        law: &ContactLaw,
        geom: &ContactGeometry,
        du: f64,
        [total32, every]: [u32; 2],
        n_samples: usize,
    ) -> Self {
        Buffers {
            laws: storage(gpu, "laws", &pack(&law_table(&[Some(*law)]), p.real())),
            contact_setup: storage(
                gpu,
                "contact_setup",
                &pack(
                    &[
                        geom.scale,
                        geom.area,
                        geom.inv_scale,
                        0.0,
                        du,
                        0.0,
                        0.0,
                        0.0,
                    ],
                    p.real(),
                ),
            ),
            // The accumulating state: `acc`.
            state: storage(gpu, "state", &pack(&[0.0; 16], p.acc())),
            control: storage(
                gpu,
                "control",
                bytemuck::cast_slice(&[total32, every, 0, u32::MAX, 0, 0, 0, 0]),
            ),
            peak: storage(gpu, "peak", &pack(&[0.0; 4], p.real())),
            samples: storage(gpu, "samples", &pack(&vec![0.0; 2 * n_samples], p.real())),
        }
    }
}

/// Run `total` steps of opening `du` (m) on one contact of `law`, looking
/// at `stop` between submits (a signal: the CPU path does the same).
#[allow(clippy::too_many_arguments)]
pub fn run(
    gpu: &Gpu,
    precision: Precision,
    law: &ContactLaw,
    geom: &ContactGeometry,
    du: f64,
    total: u64,
    sample_every: u64,
    stop: &dyn Fn() -> bool,
) -> Result<GpuTwoParticle> {
    let total32 = u32::try_from(total)
        .map_err(|_| Error::Run("two-particle GPU run: more than 2^32 steps".into()))?;
    let every = u32::try_from(sample_every.max(1)).unwrap_or(u32::MAX);
    let p = precision.on(gpu);
    let constants = [
        ("K", law.gk.n_kelvin as f64),
        ("SHEAR", 0.0),
        ("CHUNK", f64::from(CHUNK)),
    ];
    let pl = pipeline(gpu, p, "two_particle", &constants)?;
    let n_samples = (total / sample_every.max(1) + 2) as usize;
    let b = Buffers::upload(gpu, p, law, geom, du, [total32, every], n_samples);
    let group = bind_named(
        gpu,
        &pl,
        p,
        "two_particle",
        &[
            ("laws", &b.laws),
            ("contact_setup", &b.contact_setup),
            ("state", &b.state),
            ("control", &b.control),
            ("peak", &b.peak),
            ("samples", &b.samples),
        ],
    )?;
    let staging = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("two_particle staging"),
        size: (2 * n_samples * p.real().size()).max(64 * 2) as u64,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let read_control = || -> Result<Vec<u32>> {
        let bytes = read_buffer(gpu, &b.control, &staging, 32)?;
        Ok(bytemuck::cast_slice::<u8, u32>(&bytes).to_vec())
    };
    // Dispatch in batches; check the counters (and `stop`) between them.
    let mut interrupted = false;
    loop {
        dispatch(gpu, &pl, &group, 16);
        let c = read_control()?;
        if c[2] >= total32 || c[3] != u32::MAX {
            break;
        }
        if stop() {
            interrupted = true;
            break;
        }
    }
    let c = read_control()?;
    // `storage`: the buffer's precision (`p.real()` or `p.acc()`).
    let read = |buf: &wgpu::Buffer, reals: usize, storage: Precision| -> Result<Vec<f64>> {
        Ok(unpack(
            &read_buffer(gpu, buf, &staging, (reals * storage.size()) as u64)?,
            storage,
        ))
    };
    let pk = read(&b.peak, 4, p.real())?;
    let st = read(&b.state, 8, p.acc())?;
    let sm = read(&b.samples, 2 * n_samples, p.real())?;
    let steps = u64::from(c[2]);
    let samples = (1..=steps / sample_every.max(1))
        .map(|k| {
            let s = k * sample_every.max(1);
            (s, sm[2 * k as usize], sm[2 * k as usize + 1])
        })
        .collect();
    Ok(GpuTwoParticle {
        steps,
        broken_at: (c[3] != u32::MAX).then_some(u64::from(c[3])),
        peak: (pk[0], u64::from(c[4])),
        samples,
        last: (st[0] / geom.area, st[3]),
        interrupted,
    })
}

/// `dispatches` dispatches of the one-invocation pass in one submit.
fn dispatch(gpu: &Gpu, pl: &wgpu::ComputePipeline, group: &wgpu::BindGroup, dispatches: u32) {
    let mut enc = gpu
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("two_particle"),
        });
    {
        let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("two_particle"),
            timestamp_writes: None,
        });
        pass.set_pipeline(pl);
        pass.set_bind_group(0, group, &[]);
        for _ in 0..dispatches {
            pass.dispatch_workgroups(1, 1, 1);
        }
    }
    gpu.queue.submit([enc.finish()]);
}
