//! The run's measures reduced on the device: `shaders/measures.wgsl` sums
//! chunks of contacts and particles, `shaders/measures_sum.wgsl` adds the
//! chunks in order, and one record of `MEASURE_REALS` reals and
//! `MEASURE_COUNTS` counts comes back (≤ 200 bytes) instead of the state.
//! The layout is `shaders/common/measures.wgsl`; `tests/gpu.rs` checks the
//! result against [`crate::dem::Measures::of`] on the read-back state.

use super::passes::{map_read, storage, Pass, WORKGROUP};
use super::{unpack, Gpu, Precision};
use crate::dem::{DamageMeasures, DamageTally, Measures};
use crate::error::Result;

/// Contacts (and particles) per chunk record.
pub const MEASURE_CHUNK: usize = 256;
/// Reals per record.
pub const MEASURE_REALS: usize = 13;
/// Counts per record.
pub const MEASURE_COUNTS: usize = 24;
/// Indices of the reals after the eight damage sums.
pub const M_KINETIC: usize = 8;
/// The stored-energy lower bound.
pub const M_STORED: usize = 9;
/// The top plate's pull.
pub const M_TOP: usize = 10;
/// The largest force-to-strength ratio.
pub const M_RATIO: usize = 11;
/// The magnitude sum.
pub const M_MAGNITUDE: usize = 12;

/// Every constant the host mirrors of `shaders/common/measures.wgsl`, by
/// its WGSL name (`tests/gpu_layout.rs` checks them against the shader).
pub const WGSL_MIRROR: [(&str, usize); 8] = [
    ("MEASURE_CHUNK", MEASURE_CHUNK),
    ("MEASURE_REALS", MEASURE_REALS),
    ("MEASURE_COUNTS", MEASURE_COUNTS),
    ("M_KINETIC", M_KINETIC),
    ("M_STORED", M_STORED),
    ("M_TOP", M_TOP),
    ("M_RATIO", M_RATIO),
    ("M_MAGNITUDE", M_MAGNITUDE),
];

/// The two reduction passes, their record buffers and a small staging buffer.
pub(super) struct MeasurePasses {
    chunks: Pass,
    sum: Pass,
    reals: wgpu::Buffer,
    counts: wgpu::Buffer,
    staging: wgpu::Buffer,
    /// The records' storage precision (`acc`: f64 at mixed precision).
    precision: Precision,
}

/// Offset of the counts in the staging buffer (after the reals, 8-aligned).
fn counts_offset(p: Precision) -> u64 {
    ((MEASURE_REALS * p.size()) as u64).next_multiple_of(8)
}

impl MeasurePasses {
    /// The passes over `state_and_model`: the buffers `measures.wgsl` binds
    /// after `params` and before its two record buffers, in binding order.
    pub(super) fn new(
        gpu: &Gpu,
        p: Precision,
        constants: &[(&str, f64)],
        params: &wgpu::Buffer,
        inputs: &[(&str, &wgpu::Buffer)],
        counts: (usize, usize),
    ) -> Result<Self> {
        let chunks = counts.0.max(counts.1).div_ceil(MEASURE_CHUNK).max(1);
        let reals = storage(
            gpu,
            "measure_reals",
            &vec![0u8; (chunks + 1) * MEASURE_REALS * p.acc().size()],
        );
        let counts_buf = storage(
            gpu,
            "measure_counts",
            &vec![0u8; (chunks + 1) * MEASURE_COUNTS * 4],
        );
        let mut bound: Vec<(&str, &wgpu::Buffer)> = vec![("params", params)];
        bound.extend_from_slice(inputs);
        bound.push(("measure_reals", &reals));
        bound.push(("measure_counts", &counts_buf));
        let make = |entry: &str, workgroups: u32, buffers: &[(&str, &wgpu::Buffer)]| {
            Pass::build(gpu, p, constants, entry, workgroups, buffers)
        };
        let chunk_pass = make("measures", (chunks as u32).div_ceil(WORKGROUP), &bound)?;
        let sum = make(
            "measures_sum",
            1,
            &[
                ("params", params),
                ("measure_reals", &reals),
                ("measure_counts", &counts_buf),
            ],
        )?;
        let staging = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("measure_staging"),
            size: counts_offset(p.acc()) + (MEASURE_COUNTS * 4) as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Ok(Self {
            chunks: chunk_pass,
            sum,
            reals,
            counts: counts_buf,
            staging,
            precision: p.acc(),
        })
    }

    /// Reduce the current state and read the total back (blocking).
    pub(super) fn read(&self, gpu: &Gpu) -> Result<(Vec<f64>, Vec<u32>)> {
        let p = self.precision;
        let mut enc = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("measures"),
            });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("measures"),
                timestamp_writes: None,
            });
            self.chunks.encode(&mut pass);
            self.sum.encode(&mut pass);
        }
        let real_bytes = (MEASURE_REALS * p.size()) as u64;
        enc.copy_buffer_to_buffer(&self.reals, 0, &self.staging, 0, real_bytes);
        enc.copy_buffer_to_buffer(
            &self.counts,
            0,
            &self.staging,
            counts_offset(p),
            (MEASURE_COUNTS * 4) as u64,
        );
        gpu.queue.submit([enc.finish()]);
        let data = map_read(gpu, &self.staging, self.staging.size(), "measures")?;
        let reals = unpack(&data[..real_bytes as usize], p);
        let off = counts_offset(p) as usize;
        let counts = bytemuck::pod_collect_to_vec::<u8, u32>(&data[off..off + MEASURE_COUNTS * 4]);
        Ok((reals, counts))
    }
}

/// The measures of a reduced record (`damage`: whether the model has
/// damage-capable laws; without, the tallies stay empty as on the CPU).
pub(super) fn decode(
    reals: &[f64],
    counts: &[u32],
    damage: bool,
    step: u64,
    wall_work: f64,
) -> Measures {
    let mut d = DamageMeasures::default();
    if damage {
        for t in 0..8 {
            let tally = DamageTally {
                capable: u64::from(counts[3 * t]),
                damage_sum: reals[t],
                damaged_over_075: u64::from(counts[3 * t + 1]),
                broken: u64::from(counts[3 * t + 2]),
            };
            if t < 4 {
                d.whole[t] = tally;
            } else {
                d.notch_zone[t - 4] = tally;
            }
        }
    }
    Measures {
        step,
        damage: d,
        kinetic_energy: reals[M_KINETIC],
        stored_energy: reals[M_STORED],
        top_force: reals[M_TOP],
        max_strength_ratio: reals[M_RATIO],
        magnitude_sum: reals[M_MAGNITUDE],
        wall_work,
    }
}
