//! Where a GPU step's time and memory traffic go: the traffic model per
//! pass and bound buffer, the timed passes (timestamp queries), and the
//! H100 projection the bench prints.

use super::passes::map_read;
use super::stepper::GpuStepper;
use crate::error::Result;

/// Steps per submit when the passes are timed (two timestamps a pass;
/// query sets hold at most 4,096).
pub const MAX_TIMED_STEPS: u64 = 512;

/// How a pass moves a bound buffer in one step (the traffic model of
/// [`GpuStepper::bytes_per_contact_step`]).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Access {
    /// Uniform-like (parameters, the law table, the clock): cached, free.
    Cached,
    /// Read once.
    Read,
    /// Written once.
    Write,
    /// Read and written once.
    ReadWrite,
    /// A per-particle record read at both ends of every contact.
    PerContactEnd,
    /// A per-contact record read from both of its particles' CSR entries.
    PerCsrEntry,
    /// Only the wall particles' records (`n_wall` of `n`).
    WallParticles,
    /// Only the fixture candidates' particles' records.
    FixtureCandidates,
}

/// The access of buffer `name` by pass `pass` (`WallParticles` for the
/// wall pass's per-particle reads). Every buffer a pass binds is listed:
/// [`Pass::bound`] panics in the tests on one missing here.
fn access(pass: &str, name: &str) -> Option<Access> {
    use Access::*;
    Some(match (pass, name) {
        (_, "params" | "laws" | "clock") => Cached,
        ("contact", "contact_pair" | "contact_geometry" | "reference_separation") => Read,
        ("contact", "displacement" | "velocity" | "angular_velocity") => PerContactEnd,
        ("contact", "kelvin_normal" | "shear_history" | "contact_normal" | "contact_damage") => {
            ReadWrite
        }
        ("contact", "contact_force" | "contact_arm_ratio") => Write,
        // The wall sum in the contact pass's workgroup 0 (and the wall pass).
        ("contact" | "wall", "top" | "bottom") => Read,
        ("contact" | "wall", "wall_part") => WallParticles,
        ("contact" | "wall", "wall_force_ring") => Cached,
        ("particle", "csr_start" | "csr" | "particle_springs") => Read,
        // Both sides read the record; the ratio side also its ratio.
        ("particle", "contact_force") => PerCsrEntry,
        ("particle", "contact_arm_ratio") => Read,
        ("particle", "displacement" | "velocity" | "angular_velocity") => ReadWrite,
        ("particle", "wall_part") => WallParticles,
        ("particle", "displacement_c") => ReadWrite,
        ("particle", "displacement_r") => Write,
        // Each particle's fixture slots; a stub without fixtures.
        ("particle", "fixture_start" | "fixture_load") => Read,
        ("fixture", "fixture_table") => Cached,
        ("fixture", "fixture_candidate" | "fixture_anchor") => Read,
        ("fixture", "fixture_shear" | "fixture_energy") => ReadWrite,
        ("fixture", "fixture_load") => Write,
        (
            "fixture",
            "particle_springs" | "displacement" | "displacement_c" | "velocity"
            | "angular_velocity",
        ) => FixtureCandidates,
        _ => return None,
    })
}

impl GpuStepper<'_> {
    /// Device-memory bytes one step moves per contact, from the buffers the
    /// passes bind: every stream read or written once at its bound size,
    /// every gathered record counted at each access (no cache reuse: an
    /// upper bound of the DRAM traffic, the reading the issue's "~300 B
    /// floor" and "~720 B" use), uniforms free.
    pub fn bytes_per_contact_step(&self) -> f64 {
        self.traffic_by_buffer().iter().map(|(_, _, b)| b).sum()
    }

    /// [`Self::bytes_per_contact_step`] by pass and bound buffer: (pass,
    /// buffer, bytes per contact-step), in dispatch order — where the
    /// traffic goes, for the bench.
    pub fn traffic_by_buffer(&self) -> Vec<(String, String, f64)> {
        self.traffic(false)
    }

    /// [`Self::bytes_per_contact_step`] if the per-particle records the
    /// contact pass gathers at both ends of every contact came from DRAM
    /// once a step (an L2 holding them: on the full mastic they are
    /// 70,596 × 40 B = 2.8 MB at f32, against an H100's 50 MB L2) — a lower
    /// estimate beside the upper bound, not a measurement.
    pub fn bytes_per_contact_step_particles_cached(&self) -> f64 {
        self.traffic(true).iter().map(|(_, _, b)| b).sum()
    }

    fn traffic(&self, particles_cached: bool) -> Vec<(String, String, f64)> {
        let (n, m) = (self.model.particles(), self.model.contacts());
        let n_wall = self.model.top_particles.len() + self.model.bottom_particles.len();
        let n_fixture = self
            .fixtures
            .as_ref()
            .map_or(0, |f| f.host.candidates.len());
        let mut rows = Vec::new();
        for (entry, pass) in self.passes.named() {
            for (name, size) in &pass.bound {
                let size = *size as f64;
                let per_particle = size / n.max(1) as f64;
                let bytes = match access(entry, name) {
                    Some(Access::Cached) => 0.0,
                    Some(Access::Read | Access::Write) => size,
                    Some(Access::ReadWrite) => 2.0 * size,
                    Some(Access::PerContactEnd) if particles_cached => size,
                    Some(Access::PerContactEnd) => 2.0 * m as f64 * per_particle,
                    Some(Access::PerCsrEntry) => 2.0 * size,
                    Some(Access::WallParticles) => n_wall as f64 * per_particle,
                    Some(Access::FixtureCandidates) => n_fixture as f64 * per_particle,
                    None => {
                        unreachable!("pass {entry} binds {name}, which the traffic model lacks")
                    }
                };
                rows.push((entry.to_string(), name.clone(), bytes / m.max(1) as f64));
            }
        }
        rows
    }

    /// Advance `steps` steps (at most [`MAX_TIMED_STEPS`] a submit) with
    /// each dispatch in its own compute pass between two timestamps; the
    /// mean device time per step of each pass, s. The wall forces are
    /// dropped (the bench's use); the wall work is kept.
    pub fn time_passes(&mut self, steps: u64) -> Result<Vec<(String, f64)>> {
        self.cache = None;
        let names: Vec<&str> = self.passes.named().into_iter().map(|(n, _)| n).collect();
        let per_step = names.len() as u32;
        let mut totals = vec![0.0; names.len()];
        let mut forces = Vec::new();
        let period_ns = f64::from(self.gpu.queue.get_timestamp_period());
        let mut left = steps;
        while left > 0 {
            let mut k = left.min(MAX_TIMED_STEPS);
            if self.fixtures.is_some() {
                // As `advance`: the candidates rebuilt when due, and no
                // submit past the next rebuild.
                self.fixtures_due()?;
                if let Some(f) = &self.fixtures {
                    k = k.min(f.host.next_rebuild.saturating_sub(self.step).max(1));
                }
            }
            let queries = 2 * per_step * k as u32;
            let set = self.gpu.device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("pass_times"),
                ty: wgpu::QueryType::Timestamp,
                count: queries,
            });
            let bytes = u64::from(queries) * 8;
            let resolve = self.gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("pass_times_resolve"),
                size: bytes,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            });
            let read = self.gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("pass_times_read"),
                size: bytes,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let mut enc = self
                .gpu
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("timed steps"),
                });
            let mut q = 0u32;
            for _ in 0..k {
                for (_, pass) in self.passes.named() {
                    let mut cp = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                        label: Some("timed"),
                        timestamp_writes: Some(wgpu::ComputePassTimestampWrites {
                            query_set: &set,
                            beginning_of_pass_write_index: Some(q),
                            end_of_pass_write_index: Some(q + 1),
                        }),
                    });
                    pass.encode(&mut cp);
                    q += 2;
                }
            }
            {
                let mut cp = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("wall sum"),
                    timestamp_writes: None,
                });
                self.passes.encode_submit_end(&mut cp);
            }
            enc.resolve_query_set(&set, 0..queries, &resolve, 0);
            enc.copy_buffer_to_buffer(&resolve, 0, &read, 0, bytes);
            self.gpu.queue.submit([enc.finish()]);
            let ticks: Vec<u64> =
                bytemuck::pod_collect_to_vec(&map_read(self.gpu, &read, bytes, "timestamps")?);
            for (e, pair) in ticks.chunks_exact(2).enumerate() {
                let dt = pair[1].saturating_sub(pair[0]) as f64 * period_ns * 1e-9;
                totals[e % names.len()] += dt;
            }
            // Keep the host's step count and wall work with the device.
            forces.clear();
            self.collect_submit(k, &mut forces)?;
            left -= k;
        }
        Ok(names
            .iter()
            .zip(totals)
            .map(|(n, t)| (n.to_string(), t / steps.max(1) as f64))
            .collect())
    }

    /// Dispatches per step (the wall sum of a submit's last step, one per
    /// up to [`MAX_STEPS_PER_SUBMIT`] steps, not counted).
    pub fn dispatches_per_step(&self) -> usize {
        self.passes.named().len()
    }
}

/// H100 SXM peak memory bandwidth, B/s (the projection's device).
pub const H100_BANDWIDTH: f64 = 3.0e12;
/// The share of peak bandwidth a well-formed streaming kernel reaches.
pub const ACHIEVED_BANDWIDTH: f64 = 0.7;

/// The contact updates/s an H100 at [`ACHIEVED_BANDWIDTH`] of its peak
/// would reach moving `bytes_per_contact_step` a contact update.
pub fn h100_projection(bytes_per_contact_step: f64) -> f64 {
    H100_BANDWIDTH * ACHIEVED_BANDWIDTH / bytes_per_contact_step
}
