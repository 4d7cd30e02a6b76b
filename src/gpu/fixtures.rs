//! Fixtures on the GPU path (issue 37): the fixture pass
//! (`shaders/fixture.wgsl`, the law in `src/law/fixture.wgsl`) between the
//! contact and the particle passes, and the reactions summed on the device
//! (`shaders/fixture_sum.wgsl`).
//!
//! The candidate lists are the CPU's ([`Fixtures::rebuild`], on the host,
//! from positions read back on the same schedule: a submit never runs past
//! the next rebuild). On the device they are ordered by particle, so the
//! particle pass adds each particle's fixture loads in fixture order, as
//! the CPU does. Before a rebuild the device's shear histories come back to
//! the host (the merge carries them) and the energy books are folded into
//! the host's f64 totals, so an f32 book sums at most one rebuild
//! interval (≤ 1,000 steps) of increments.

use super::passes::{read_buffer, storage, Pass};
use super::{pack, unpack, Gpu, Precision};
use crate::dem::fixture::Fixtures;
use crate::dem::{Model, State};
use crate::error::Result;
use crate::law::fixture::FixtureShape;

/// `acc` words of a fixture's row (`FIXTURE_WORDS` in law/fixture.wgsl).
pub const FIXTURE_WORDS: usize = 16;

/// The device's "no candidate here" fixture index (`FIXTURE_NONE`).
const FIXTURE_NONE: u32 = u32::MAX;

/// Every fixture's row: kind, radius, width, direction, E_w, α_f, μ, ζ,
/// start, velocity, ramp, the strip's cos of its half arc, spare.
pub fn table(model: &Model) -> Vec<f64> {
    let mut w = Vec::with_capacity(model.fixtures.len() * FIXTURE_WORDS);
    for f in &model.fixtures {
        let (kind, radius, width, dir, cos_half) = match f.shape {
            FixtureShape::Cylinder { radius } => (0.0, radius, 0.0, [0.0; 2], 0.0),
            FixtureShape::Plane { normal } => (1.0, 0.0, 0.0, normal, 0.0),
            FixtureShape::Strip {
                radius,
                width,
                facing,
            } => {
                // As FixtureShape::gap computes it.
                let c = (1.0 - (0.5 * width / radius).powi(2)).max(0.0).sqrt();
                (2.0, radius, width, facing, c)
            }
        };
        let v = f.velocity();
        let l = f.law;
        w.extend_from_slice(&[
            kind,
            radius,
            width,
            dir[0],
            dir[1],
            l.modulus,
            l.shear_ratio,
            l.friction,
            l.damping_ratio,
            f.start[0],
            f.start[1],
            v[0],
            v[1],
            f.ramp_s,
            cos_half,
            0.0,
        ]);
    }
    w
}

/// The signed gap of a sphere of radius `r` whose centre is `a` (x, z) from
/// the fixture's start, ignoring a strip's arc (the device checks it): the
/// reference the fixture pass adds the displacement's increment to.
fn reference_gap(shape: FixtureShape, a: [f64; 2], r: f64) -> f64 {
    let dist = a[0].hypot(a[1]);
    match shape {
        FixtureShape::Cylinder { radius } => dist - radius - r,
        FixtureShape::Plane { normal } => a[0] * normal[0] + a[1] * normal[1] - r,
        FixtureShape::Strip { radius, .. } => radius - dist - r,
    }
}

/// The fixture buffers, sized for `capacity` candidates.
pub(super) struct FixtureBuffers {
    pub(super) table: wgpu::Buffer,
    /// Per slot (particle, fixture), [`FIXTURE_NONE`] when unused.
    pub(super) candidate: wgpu::Buffer,
    /// Per slot two `acc` vec4: the particle's reference centre less its
    /// fixture's start and its radius; the gap there (f64 on the host: a
    /// small number, where the device would cancel two near-equal
    /// lengths) and the centre's distance from the fixture's axis.
    pub(super) anchor: wgpu::Buffer,
    /// Per slot the carried shear force (`acc` vec4).
    pub(super) shear: wgpu::Buffer,
    /// Per slot the force and torque on its particle (two `real` vec4).
    pub(super) load: wgpu::Buffer,
    /// Per slot (work, slip, dashpot, stored now) since the last fold.
    pub(super) energy: wgpu::Buffer,
    /// Per particle its first slot (n + 1 words).
    pub(super) start: wgpu::Buffer,
    /// Per fixture its force on the specimen (`acc` vec4).
    pub(super) reaction: wgpu::Buffer,
    pub(super) capacity: usize,
}

impl FixtureBuffers {
    fn new(gpu: &Gpu, model: &Model, p: Precision, capacity: usize) -> Self {
        let (a, r) = (p.acc(), p.real());
        let zeros = |words: usize, s: Precision| vec![0u8; words * s.size()];
        FixtureBuffers {
            table: storage(gpu, "fixture_table", &pack(&table(model), a)),
            candidate: storage(gpu, "fixture_candidate", &vec![0u8; capacity * 8]),
            anchor: storage(gpu, "fixture_anchor", &zeros(8 * capacity, a)),
            shear: storage(gpu, "fixture_shear", &zeros(4 * capacity, a)),
            load: storage(gpu, "fixture_load", &zeros(8 * capacity, r)),
            energy: storage(gpu, "fixture_energy", &zeros(4 * capacity, a)),
            start: storage(
                gpu,
                "fixture_start",
                &vec![0u8; (model.particles() + 1) * 4],
            ),
            reaction: storage(gpu, "fixture_reaction", &zeros(4 * model.fixtures.len(), a)),
            capacity,
        }
    }

    /// Stubs for a model without fixtures (the particle pass binds them).
    pub(super) fn stubs(gpu: &Gpu) -> (wgpu::Buffer, wgpu::Buffer) {
        (
            storage(gpu, "fixture_start", &[]),
            storage(gpu, "fixture_load", &[]),
        )
    }
}

/// The fixtures of a GPU run: the host's candidate lists and energy books,
/// the device buffers, the reaction sum.
pub(super) struct GpuFixtures {
    /// Candidates in the CPU's order and the books folded so far.
    pub(super) host: Fixtures,
    /// Device slot `s` holds `host.candidates[slots[s]]`.
    slots: Vec<usize>,
    pub(super) buffers: FixtureBuffers,
    sum: Pass,
    staging: wgpu::Buffer,
}

impl GpuFixtures {
    /// The fixtures of `model` from `state` (its candidates rebuilt when
    /// due, as the CPU's first step would), uploaded.
    pub(super) fn new(gpu: &Gpu, model: &Model, state: &State, p: Precision) -> Result<Self> {
        let mut host = state.fixtures.clone();
        if state.step >= host.next_rebuild {
            host.rebuild(model, &state.x, &state.v, state.step);
        }
        let capacity = (2 * host.candidates.len()).max(64);
        let buffers = FixtureBuffers::new(gpu, model, p, capacity);
        let mut f = GpuFixtures {
            sum: sum_pass(gpu, p, &buffers)?,
            staging: staging(gpu, p, capacity, model.fixtures.len()),
            host,
            slots: Vec::new(),
            buffers,
        };
        f.upload(gpu, model, p);
        Ok(f)
    }

    /// Write the host's candidates to the device (their shear, zero
    /// books); `false` when they no longer fit (the caller grows the
    /// buffers with [`Self::grow`] and calls again).
    pub(super) fn upload(&mut self, gpu: &Gpu, model: &Model, p: Precision) -> bool {
        let c = &self.host.candidates;
        if c.len() > self.buffers.capacity {
            return false;
        }
        let mut slots: Vec<usize> = (0..c.len()).collect();
        slots.sort_by_key(|&k| (c[k].particle, c[k].fixture));
        let cap = self.buffers.capacity;
        let mut pairs = vec![[0u32, FIXTURE_NONE]; cap];
        let mut anchor = vec![0.0; 8 * cap];
        let mut shear = vec![0.0; 4 * cap];
        let mut start = vec![0u32; model.particles() + 1];
        for (s, &k) in slots.iter().enumerate() {
            let (pi, fi) = (c[k].particle as usize, c[k].fixture as usize);
            pairs[s] = [c[k].particle, c[k].fixture];
            let (x0, fx) = (model.reference[pi], &model.fixtures[fi]);
            let r = model.radius[pi];
            let a = [x0[0] - fx.start[0], x0[2] - fx.start[1]];
            anchor[8 * s..8 * s + 8].copy_from_slice(&[
                a[0],
                x0[1],
                a[1],
                r,
                reference_gap(fx.shape, a, r),
                a[0].hypot(a[1]),
                0.0,
                0.0,
            ]);
            shear[4 * s..4 * s + 3].copy_from_slice(&c[k].shear);
            start[pi + 1] += 1;
        }
        for i in 0..model.particles() {
            start[i + 1] += start[i];
        }
        let (a, b) = (p.acc(), &self.buffers);
        let q = &gpu.queue;
        q.write_buffer(&b.candidate, 0, bytemuck::cast_slice(&pairs));
        q.write_buffer(&b.anchor, 0, &pack(&anchor, a));
        q.write_buffer(&b.shear, 0, &pack(&shear, a));
        q.write_buffer(&b.energy, 0, &vec![0u8; 4 * cap * a.size()]);
        q.write_buffer(&b.start, 0, bytemuck::cast_slice(&start));
        self.slots = slots;
        true
    }

    /// New buffers for the host's candidates (twice their count).
    pub(super) fn grow(&mut self, gpu: &Gpu, model: &Model, p: Precision) -> Result<()> {
        let capacity = 2 * self.host.candidates.len();
        self.buffers = FixtureBuffers::new(gpu, model, p, capacity);
        self.sum = sum_pass(gpu, p, &self.buffers)?;
        self.staging = staging(gpu, p, capacity, model.fixtures.len());
        Ok(())
    }

    /// The device's shear histories and books per slot in use: (shear,
    /// (work, slip, dashpot, stored)).
    #[allow(clippy::type_complexity)]
    fn read_slots(&self, gpu: &Gpu, p: Precision) -> Result<(Vec<[f64; 4]>, Vec<[f64; 4]>)> {
        let (a, n) = (p.acc(), self.slots.len());
        let bytes = ((4 * n * a.size()) as u64).max(16);
        let read = |b: &wgpu::Buffer| -> Result<Vec<[f64; 4]>> {
            let v = unpack(&read_buffer(gpu, b, &self.staging, bytes)?, a);
            Ok(v.chunks_exact(4)
                .take(n)
                .map(|c| [c[0], c[1], c[2], c[3]])
                .collect())
        };
        Ok((read(&self.buffers.shear)?, read(&self.buffers.energy)?))
    }

    /// Bring the device's shear histories into the host's candidates and
    /// add its books to the host's totals (the device's are zeroed by the
    /// next [`Self::upload`]): before a rebuild.
    pub(super) fn fold(&mut self, gpu: &Gpu, p: Precision) -> Result<()> {
        let (shear, energy) = self.read_slots(gpu, p)?;
        for (s, &k) in self.slots.iter().enumerate() {
            let c = &mut self.host.candidates[k];
            c.shear = [shear[s][0], shear[s][1], shear[s][2]];
            self.host.work += energy[s][0];
            self.host.slip += energy[s][1];
            self.host.damped += energy[s][2];
        }
        Ok(())
    }

    /// The fixtures as the CPU's state holds them after the last step: the
    /// reactions summed on the device, the books with the device's part,
    /// the current shear histories.
    pub(super) fn view(&self, gpu: &Gpu, p: Precision, fixtures: usize) -> Result<Fixtures> {
        let mut enc = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("fixture_sum"),
            });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("fixture_sum"),
                timestamp_writes: None,
            });
            self.sum.encode(&mut pass);
        }
        gpu.queue.submit([enc.finish()]);
        let a = p.acc();
        let bytes = ((4 * fixtures * a.size()) as u64).max(16);
        let r = unpack(
            &read_buffer(gpu, &self.buffers.reaction, &self.staging, bytes)?,
            a,
        );
        let mut out = self.host.clone();
        out.force_on_specimen = (0..fixtures)
            .map(|f| [r[4 * f], r[4 * f + 1], r[4 * f + 2]])
            .collect();
        let (shear, energy) = self.read_slots(gpu, p)?;
        out.stored = 0.0;
        for (s, &k) in self.slots.iter().enumerate() {
            out.candidates[k].shear = [shear[s][0], shear[s][1], shear[s][2]];
            out.work += energy[s][0];
            out.slip += energy[s][1];
            out.damped += energy[s][2];
            out.stored += energy[s][3];
        }
        Ok(out)
    }
}

fn sum_pass(gpu: &Gpu, p: Precision, b: &FixtureBuffers) -> Result<Pass> {
    Pass::build(
        gpu,
        p,
        &[],
        "fixture_sum",
        1,
        &[
            ("fixture_candidate", &b.candidate),
            ("fixture_load", &b.load),
            ("fixture_reaction", &b.reaction),
        ],
    )
}

/// A staging buffer for the largest fixture read-back.
fn staging(gpu: &Gpu, p: Precision, capacity: usize, fixtures: usize) -> wgpu::Buffer {
    let size = (4 * capacity.max(fixtures) * p.acc().size()).max(16);
    gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("fixture staging"),
        size: size as u64,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}
