//! The GPU stepper: the CPU reference's step (dem::cpu) as two compute
//! passes per step — contacts (whose workgroup 0 also sums the previous
//! step's wall forces and advances the clock) and particles — plus one
//! wall-sum dispatch per submit, many steps per submit, read back only when
//! the run loop asks, through one reused staging buffer. The buffers
//! (`buffers.rs`) are named as in the WGSL, and each pass binds them by
//! name (`passes::bind_named` checks the names against the shader). The
//! read-back is `readback.rs`, the traffic model and timing `profile.rs`.

use super::buffers::{ModelBuffers, StateBuffers, MAX_STEPS_PER_SUBMIT};
use super::fixtures::{FixtureBuffers, GpuFixtures};
use super::measures::MeasurePasses;
use super::passes::{read_buffer, Pass, WORKGROUP};
use super::{unpack, Gpu, Precision};
use crate::dem::{Model, State, WallForces};
use crate::error::{Error, Result};

/// The two passes of a step, in their order — contacts (`contact.wgsl`,
/// with the previous step's wall sum and the clock in its workgroup 0) and
/// particles (`particle.wgsl`) — and the wall sum of a submit's last step
/// (`wall.wgsl`, one workgroup, once per submit).
pub(super) struct StepPasses {
    contact: Pass,
    /// With fixtures: their contacts (`fixture.wgsl`), between the two.
    fixture: Option<Pass>,
    particle: Pass,
    wall: Pass,
}

/// The fixture buffers the step passes bind: the model's (with fixtures)
/// or the particle pass's two stubs.
pub(super) enum FixtureBinding<'a> {
    Some(&'a FixtureBuffers),
    Stubs(&'a (wgpu::Buffer, wgpu::Buffer)),
}

impl StepPasses {
    fn new(
        gpu: &Gpu,
        p: Precision,
        constants: &[(&str, f64)],
        model: &ModelBuffers,
        state: &StateBuffers,
        counts: (usize, usize),
        fixtures: FixtureBinding<'_>,
    ) -> Result<Self> {
        let groups = |count: usize| (count as u32).div_ceil(WORKGROUP).max(1);
        let (fixture_start, fixture_load) = match &fixtures {
            FixtureBinding::Some(b) => (&b.start, &b.load),
            FixtureBinding::Stubs(s) => (&s.0, &s.1),
        };
        let (n, m) = counts;
        let make = |entry: &str, workgroups: u32, buffers: &[(&str, &wgpu::Buffer)]| {
            Pass::build(gpu, p, constants, entry, workgroups, buffers)
        };
        let (mb, sb) = (model, state);
        let fixture = match fixtures {
            FixtureBinding::Some(b) => Some(fixture_pass(gpu, p, constants, model, state, b)?),
            FixtureBinding::Stubs(_) => None,
        };
        Ok(Self {
            fixture,
            contact: make(
                "contact",
                groups(m),
                &[
                    ("params", &mb.params),
                    ("laws", &mb.laws),
                    ("contact_pair", &mb.contact_pair),
                    ("contact_geometry", &mb.contact_geometry),
                    ("reference_separation", &mb.reference_separation),
                    ("displacement", sb.contact_displacement(p)),
                    ("velocity", &sb.velocity),
                    ("angular_velocity", &sb.angular_velocity),
                    ("kelvin_normal", &sb.kelvin_normal),
                    ("shear_history", &sb.shear_history),
                    ("contact_normal", &sb.contact_normal),
                    ("contact_damage", &sb.contact_damage),
                    ("contact_force", &sb.contact_force),
                    ("contact_arm_ratio", &sb.contact_arm_ratio),
                    ("clock", &sb.clock),
                    ("top", &mb.top),
                    ("bottom", &mb.bottom),
                    ("wall_part", &sb.wall_part),
                    ("wall_force_ring", &sb.wall_force_ring),
                ],
            )?,
            particle: make(
                "particle",
                groups(n),
                &[
                    ("params", &mb.params),
                    ("clock", &sb.clock),
                    ("csr_start", &mb.csr_start),
                    ("csr", &mb.csr),
                    ("contact_force", &sb.contact_force),
                    ("contact_arm_ratio", &sb.contact_arm_ratio),
                    ("particle_springs", &mb.particle_springs),
                    ("displacement", &sb.displacement),
                    ("velocity", &sb.velocity),
                    ("angular_velocity", &sb.angular_velocity),
                    ("wall_part", &sb.wall_part),
                    ("displacement_c", &sb.displacement_c),
                    ("displacement_r", &sb.displacement_r),
                    ("fixture_start", fixture_start),
                    ("fixture_load", fixture_load),
                ],
            )?,
            wall: make(
                "wall",
                1,
                &[
                    ("params", &mb.params),
                    ("clock", &sb.clock),
                    ("top", &mb.top),
                    ("bottom", &mb.bottom),
                    ("wall_part", &sb.wall_part),
                    ("wall_force_ring", &sb.wall_force_ring),
                ],
            )?,
        })
    }

    /// The passes of one step with their entry names, in step order.
    pub(super) fn named(&self) -> Vec<(&'static str, &Pass)> {
        let mut v = vec![("contact", &self.contact)];
        if let Some(f) = &self.fixture {
            v.push(("fixture", f));
        }
        v.push(("particle", &self.particle));
        v
    }

    fn encode_step(&self, pass: &mut wgpu::ComputePass<'_>) {
        self.contact.encode(pass);
        if let Some(f) = &self.fixture {
            f.encode(pass);
        }
        self.particle.encode(pass);
    }

    /// After a submit's last step: its wall forces into the ring.
    pub(super) fn encode_submit_end(&self, pass: &mut wgpu::ComputePass<'_>) {
        self.wall.encode(pass);
    }
}

/// The fixture pass over `b`'s candidate slots.
fn fixture_pass(
    gpu: &Gpu,
    p: Precision,
    constants: &[(&str, f64)],
    mb: &ModelBuffers,
    sb: &StateBuffers,
    b: &FixtureBuffers,
) -> Result<Pass> {
    Pass::build(
        gpu,
        p,
        constants,
        "fixture",
        (b.capacity as u32).div_ceil(WORKGROUP).max(1),
        &[
            ("params", &mb.params),
            ("clock", &sb.clock),
            ("fixture_table", &b.table),
            ("fixture_candidate", &b.candidate),
            ("fixture_anchor", &b.anchor),
            ("particle_springs", &mb.particle_springs),
            ("displacement", &sb.displacement),
            ("displacement_c", &sb.displacement_c),
            ("velocity", &sb.velocity),
            ("angular_velocity", &sb.angular_velocity),
            ("fixture_shear", &b.shear),
            ("fixture_load", &b.load),
            ("fixture_energy", &b.energy),
        ],
    )
}

/// The passes' override constants for `model` with `k` Kelvin units.
fn step_constants(model: &Model, k: usize) -> Vec<(&'static str, f64)> {
    let b = |v: bool| if v { 1.0 } else { 0.0 };
    vec![
        ("K", k as f64),
        ("SHEAR", b(model.shear)),
        ("ROTATION", b(model.dynamics.rotation)),
        ("DAMPING", b(model.dynamics.damping > 0.0)),
        ("WG", f64::from(WORKGROUP)),
        ("FIXTURES", b(!model.fixtures.is_empty())),
    ]
}

/// The GPU stepper of one model.
pub struct GpuStepper<'g> {
    pub(super) gpu: &'g Gpu,
    /// The fixed model (host copy).
    pub model: Model,
    /// State precision.
    pub precision: Precision,
    /// Kelvin units the passes loop over (the largest of the laws).
    pub k: usize,
    pub(super) step: u64,
    pub(super) wall_work: f64,
    pub(super) passes: StepPasses,
    /// Kept alive for the bind groups.
    pub(super) _model_buffers: ModelBuffers,
    pub(super) state_buffers: StateBuffers,
    pub(super) staging: wgpu::Buffer,
    /// The run's measures, reduced on the device.
    pub(super) measure_passes: MeasurePasses,
    /// The state as last read back, while no step has run since.
    pub(super) cache: Option<State>,
    /// The fixtures (issue 37), when the model has any.
    pub(super) fixtures: Option<GpuFixtures>,
    /// The particle pass's fixture stubs without them.
    _fixture_stubs: (wgpu::Buffer, wgpu::Buffer),
    /// The passes' override constants.
    constants: Vec<(&'static str, f64)>,
}

impl<'g> GpuStepper<'g> {
    /// Upload `model` with its starting `state` (from the CPU reference's
    /// constructor, so both start from the same bits).
    pub fn new(gpu: &'g Gpu, model: Model, state: &State, precision: Precision) -> Result<Self> {
        let precision = precision.on(gpu);
        gpu.check_precision(precision)?;
        // The contact pass binds the most storage buffers.
        const CONTACT_STORAGE_BUFFERS: u32 = 18;
        let have = gpu.device.limits().max_storage_buffers_per_shader_stage;
        if have < CONTACT_STORAGE_BUFFERS {
            return Err(Error::Usage(format!(
                "{}: {have} storage buffers per shader stage, the contact pass needs {CONTACT_STORAGE_BUFFERS}; use --backend cpu",
                gpu.info.name
            )));
        }
        let (n, m) = (model.particles(), model.contacts());
        let k = model.max_kelvin();
        let p = precision;
        let model_buffers = ModelBuffers::upload(gpu, &model, p, MAX_STEPS_PER_SUBMIT)?;
        let state_buffers = StateBuffers::upload(gpu, &model, state, p, k)?;
        let constants = step_constants(&model, k);
        let fixtures = if model.fixtures.is_empty() {
            None
        } else {
            Some(GpuFixtures::new(gpu, &model, state, p)?)
        };
        let fixture_stubs = FixtureBuffers::stubs(gpu);
        let binding = match &fixtures {
            Some(f) => FixtureBinding::Some(&f.buffers),
            None => FixtureBinding::Stubs(&fixture_stubs),
        };
        let passes = StepPasses::new(
            gpu,
            p,
            &constants,
            &model_buffers,
            &state_buffers,
            (n, m),
            binding,
        )?;
        let (mb, sb) = (&model_buffers, &state_buffers);
        let measure_passes = MeasurePasses::new(
            gpu,
            p,
            &constants,
            &mb.params,
            &[
                ("laws", &mb.laws),
                ("contact_pair", &mb.contact_pair),
                ("contact_geometry", &mb.contact_geometry),
                ("contact_normal", &sb.contact_normal),
                ("shear_history", &sb.shear_history),
                ("displacement", &sb.displacement),
                ("displacement_c", &sb.displacement_c),
                ("velocity", &sb.velocity),
                ("angular_velocity", &sb.angular_velocity),
                ("particle_springs", &mb.particle_springs),
                ("clock", &sb.clock),
                ("contact_damage", &sb.contact_damage),
            ],
            (n, m),
        )?;
        // One staging buffer for every read-back: the largest buffer.
        let largest = [
            m * 2 * (k + 2) * p.acc().size(),
            m * 6 * p.real().size(),
            n * 4 * p.real().size(),
            n * 3 * p.acc().size(),
            m * 4 * p.acc().size(),
            MAX_STEPS_PER_SUBMIT as usize * 2 * p.real().size(),
        ]
        .into_iter()
        .max()
        .unwrap_or(16)
        .max(16);
        let staging = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("staging"),
            size: largest as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Ok(Self {
            gpu,
            precision: p,
            k,
            step: state.step,
            wall_work: state.wall_work,
            passes,
            _model_buffers: model_buffers,
            state_buffers,
            staging,
            measure_passes,
            model,
            cache: None,
            fixtures,
            _fixture_stubs: fixture_stubs,
            constants,
        })
    }

    /// Rebuild the fixture candidates when due (positions read back, the
    /// device's shear carried, its books folded), growing the buffers and
    /// the passes that bind them when the candidates no longer fit.
    pub(super) fn fixtures_due(&mut self) -> Result<()> {
        let due = self
            .fixtures
            .as_ref()
            .is_some_and(|f| self.step >= f.host.next_rebuild);
        if !due {
            return Ok(());
        }
        let (x, v, _) = self.read_particles()?;
        let (gpu, p) = (self.gpu, self.precision);
        let Some(f) = self.fixtures.as_mut() else {
            return Ok(());
        };
        f.fold(gpu, p)?;
        f.host.rebuild(&self.model, &x, &v, self.step);
        if !f.upload(gpu, &self.model, p) {
            f.grow(gpu, &self.model, p)?;
            f.upload(gpu, &self.model, p);
            let (n, m) = (self.model.particles(), self.model.contacts());
            self.passes = StepPasses::new(
                gpu,
                p,
                &self.constants,
                &self._model_buffers,
                &self.state_buffers,
                (n, m),
                FixtureBinding::Some(&f.buffers),
            )?;
        }
        Ok(())
    }

    /// The fixtures after the last step (reactions, books, shear), as the
    /// CPU state holds them; empty without fixtures.
    pub fn fixture_state(&self) -> Result<crate::dem::fixture::Fixtures> {
        match &self.fixtures {
            Some(f) => f.view(self.gpu, self.precision, self.model.fixtures.len()),
            None => Ok(Default::default()),
        }
    }

    /// Steps done.
    pub fn step_count(&self) -> u64 {
        self.step
    }

    /// Advance `steps` steps; the wall forces at the start of each step.
    pub fn advance(&mut self, steps: u64) -> Result<Vec<WallForces>> {
        let mut forces = Vec::with_capacity(steps as usize);
        self.advance_into(steps, &mut forces)?;
        Ok(forces)
    }

    /// [`Self::advance`] appending the wall forces to `forces`.
    pub fn advance_into(&mut self, steps: u64, forces: &mut Vec<WallForces>) -> Result<()> {
        self.cache = None;
        let mut left = steps;
        while left > 0 {
            let mut k = left.min(u64::from(MAX_STEPS_PER_SUBMIT));
            if self.fixtures.is_some() {
                // A submit never runs past the next candidate rebuild.
                self.fixtures_due()?;
                if let Some(f) = &self.fixtures {
                    k = k.min(f.host.next_rebuild.saturating_sub(self.step).max(1));
                }
            }
            let mut enc = self
                .gpu
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("steps"),
                });
            {
                let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("steps"),
                    timestamp_writes: None,
                });
                for _ in 0..k {
                    self.passes.encode_step(&mut pass);
                }
                self.passes.encode_submit_end(&mut pass);
            }
            self.gpu.queue.submit([enc.finish()]);
            self.collect_submit(k, forces)?;
            left -= k;
        }
        Ok(())
    }

    /// After a submit of `k` steps: read their wall forces from the ring
    /// (appended to `forces`), add their wall work, count the steps.
    pub(super) fn collect_submit(&mut self, k: u64, forces: &mut Vec<WallForces>) -> Result<()> {
        let real = self.precision.real();
        let size = (MAX_STEPS_PER_SUBMIT as usize * 2 * real.size()) as u64;
        let ring = unpack(
            &read_buffer(
                self.gpu,
                &self.state_buffers.wall_force_ring,
                &self.staging,
                size,
            )?,
            real,
        );
        let len = u64::from(MAX_STEPS_PER_SUBMIT);
        for s in self.step..self.step + k {
            let at = (s % len) as usize;
            let f = WallForces {
                top: ring[2 * at],
                bottom: ring[2 * at + 1],
            };
            self.wall_work += f.top * self.model.velocity * self.model.dt;
            forces.push(f);
        }
        self.step += k;
        Ok(())
    }
}

impl crate::dem::Stepper for GpuStepper<'_> {
    fn model(&self) -> &Model {
        &self.model
    }
    fn steps_done(&self) -> u64 {
        self.step
    }
    fn advance(&mut self, steps: u64, forces: &mut Vec<WallForces>) -> Result<()> {
        forces.clear();
        self.advance_into(steps, forces)
    }
    fn parts(&mut self) -> Result<(&Model, &State)> {
        if self.cache.is_none() {
            self.cache = Some(self.read_state()?);
        }
        match &self.cache {
            Some(c) => Ok((&self.model, c)),
            None => unreachable!("filled above"),
        }
    }
    fn measures(&mut self) -> Result<crate::dem::Measures> {
        let (reals, counts) = self.measure_passes.read(self.gpu)?;
        Ok(super::measures::decode(
            &reals,
            &counts,
            self.model.damage,
            self.step,
            self.wall_work,
        ))
    }
    fn fixtures(&mut self) -> Result<crate::dem::fixture::Fixtures> {
        self.fixture_state()
    }
    fn positions_of(&mut self, ids: &[usize]) -> Result<Vec<[f64; 3]>> {
        if let Some(s) = &self.cache {
            return Ok(ids.iter().map(|&i| s.x[i]).collect());
        }
        let x = self.read_positions()?;
        Ok(ids.iter().map(|&i| x[i]).collect())
    }
    fn damage_map(&mut self) -> Result<Vec<f32>> {
        if let Some(s) = &self.cache {
            return Ok(s.contacts.iter().map(|c| c.damage as f32).collect());
        }
        let words = self.damage_words()?;
        Ok(words
            .into_iter()
            .enumerate()
            .map(|(c, w)| self.damage_of(c, w) as f32)
            .collect())
    }
    fn backend(&self) -> &'static str {
        "gpu"
    }
    fn precision(&self) -> &'static str {
        self.precision.name()
    }
    fn adapter(&self) -> String {
        self.gpu.describe()
    }
    fn bytes_per_contact_step(&self) -> Option<f64> {
        Some(GpuStepper::bytes_per_contact_step(self))
    }
    fn traffic_by_buffer(&self) -> Option<Vec<(String, String, f64)>> {
        Some(GpuStepper::traffic_by_buffer(self))
    }
    fn bytes_per_contact_step_particles_cached(&self) -> Option<f64> {
        Some(GpuStepper::bytes_per_contact_step_particles_cached(self))
    }
    fn dispatches_per_step(&self) -> Option<usize> {
        Some(GpuStepper::dispatches_per_step(self))
    }
    fn pass_times(&mut self, steps: u64) -> Result<Option<Vec<(String, f64)>>> {
        if !self.gpu.has_timestamps {
            return Ok(None);
        }
        self.time_passes(steps).map(Some)
    }
}
