//! The GPU stepper: the CPU reference's step (dem::cpu) as two compute
//! passes per step — contacts (whose workgroup 0 also sums the previous
//! step's wall forces and advances the clock) and particles — plus one
//! wall-sum dispatch per submit, many steps per submit, read back only when
//! the run loop asks, through one reused staging buffer. The buffers are named as in the WGSL, and each pass
//! binds them by name (`passes::bind_named` checks the names against the shader).

use wgpu::util::DeviceExt as _;

use super::layout::{
    damage_of_words, damage_words, law_table, of_damage_words, tangent_axis, tangent_basis, unit,
    PackedContact, PairFlags, Params, CSR_ARM_RATIO,
};
use super::measures::MeasurePasses;
use super::passes::{map_read, read_buffer, storage, Pass, WORKGROUP};
use super::{pack, unpack, Gpu, Precision};
use crate::dem::model::SIDE_J;
use crate::dem::{Model, State, WallForces};
use crate::error::{Error, Result};

/// Steps per submit at most (the wall-force ring's length).
pub const MAX_STEPS_PER_SUBMIT: u32 = 2048;

/// Steps per submit when the passes are timed (two timestamps a pass;
/// query sets hold at most 4,096).
pub const MAX_TIMED_STEPS: u64 = 512;

/// vec4 words, one per item, packed at a storage precision (`p.real()` or
/// `p.acc()` of the run's precision `p`).
fn vec4s(count: usize, precision: Precision, f: impl Fn(usize) -> [f64; 4]) -> Vec<u8> {
    let mut v = Vec::with_capacity(count * 4);
    for i in 0..count {
        v.extend_from_slice(&f(i));
    }
    pack(&v, precision)
}

/// A contact's reference separation `x_j − x_i`, m.
fn reference_separation(model: &Model, c: usize) -> [f64; 3] {
    let [i, j] = model.pair[c];
    let (a, b) = (model.reference[i as usize], model.reference[j as usize]);
    [b[0] - a[0], b[1] - a[1], b[2] - a[2]]
}

/// Whether a contact's torque record is j's: the longer arm (a_j > a_i
/// exactly when r_j > r_i), so the arm ratio a_other/a_base stays below
/// about 1 and never divides by a short arm.
fn base_j(model: &Model, c: usize) -> bool {
    let [i, j] = model.pair[c];
    model.radius[j as usize] > model.radius[i as usize]
}

/// Per contact the tangent basis its GPU shear history is stored in for
/// `state`: that of the normal the last contact pass used, at the
/// positions before the last particle update (`x − v·Δt`, the pass runs
/// contacts first), so the components are the ones the GPU's next step
/// turns from.
fn plane_bases(model: &Model, x: &[[f64; 3]], v: &[[f64; 3]]) -> Vec<[[f64; 3]; 2]> {
    (0..model.contacts())
        .map(|c| {
            let [i, j] = model.pair[c].map(|p| p as usize);
            let rs = reference_separation(model, c);
            let dt = model.dt;
            let d: [f64; 3] = std::array::from_fn(|q| {
                let ui = x[i][q] - model.reference[i][q] - v[i][q] * dt;
                let uj = x[j][q] - model.reference[j][q] - v[j][q] * dt;
                rs[q] + (uj - ui)
            });
            tangent_basis(unit(d), tangent_axis(rs))
        })
        .collect()
}

fn dot3(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// What the passes read and never write: the model on the GPU.
struct ModelBuffers {
    /// The `Params` uniform.
    params: wgpu::Buffer,
    /// The law table (`LawRow` per law).
    laws: wgpu::Buffer,
    /// Per contact its pair word `(i | law << 26 | flags, j)`
    /// ([`super::layout::pair_word`]).
    contact_pair: wgpu::Buffer,
    /// Per contact `(s, A_c)`.
    contact_geometry: wgpu::Buffer,
    /// Per contact the reference separation `x_j − x_i` (no large
    /// absolute coordinates in f32) and `r_i² − r_j²` in `.w` (the contact
    /// point's term, so the contact pass gathers no radii).
    reference_separation: wgpu::Buffer,
    /// Per particle `(1/m, 1/I, k_bottom, k_top)`.
    particle_springs: wgpu::Buffer,
    /// CSR row starts and entries (`SIDE_J` marks the contact's `j`,
    /// [`CSR_ARM_RATIO`] the side whose torque is the record's times the
    /// arm ratio).
    csr_start: wgpu::Buffer,
    csr: wgpu::Buffer,
    /// Particles glued to the top and to the bottom wall.
    top: wgpu::Buffer,
    bottom: wgpu::Buffer,
}

impl ModelBuffers {
    fn upload(gpu: &Gpu, model: &Model, precision: Precision, hist_len: u32) -> Result<Self> {
        let (n, m) = (model.particles(), model.contacts());
        // The model is `real` throughout; the uniform's reals are `acc`.
        let p = precision.real();
        let mut pair: Vec<u32> = Vec::with_capacity(2 * m);
        for c in 0..m {
            let [a, b] = model.pair[c];
            let flags = PairFlags {
                notch_zone: model.notch_zone[c],
                base_j: base_j(model, c),
                axis: tangent_axis(reference_separation(model, c)),
            };
            let word = super::layout::pair_word(a, b, model.law_of[c], flags)
                .map_err(|e| Error::Usage(format!("{e}; use --backend cpu")))?;
            pair.extend_from_slice(&word);
        }
        if m >= CSR_ARM_RATIO as usize {
            return Err(Error::Usage(format!(
                "{m} contacts: the GPU CSR holds contact indices below {CSR_ARM_RATIO}; use --backend cpu"
            )));
        }
        // The gather's entries, flagged where the side scales the torque
        // record by its arm ratio (the side that is not the record's base).
        let csr: Vec<u32> = model
            .csr
            .iter()
            .map(|&e| {
                let c = (e & !SIDE_J) as usize;
                let side_j = e & SIDE_J != 0;
                if side_j == base_j(model, c) {
                    e
                } else {
                    e | CSR_ARM_RATIO
                }
            })
            .collect();
        let params = Params {
            dt: model.dt,
            damping: model.dynamics.damping,
            velocity: model.velocity,
            n_contacts: m as u32,
            n_particles: n as u32,
            n_top: model.top_particles.len() as u32,
            n_bottom: model.bottom_particles.len() as u32,
            hist_len,
        };
        Ok(Self {
            params: gpu
                .device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("params"),
                    contents: &params.bytes(precision),
                    usage: wgpu::BufferUsages::UNIFORM,
                }),
            laws: storage(gpu, "laws", &pack(&law_table(&model.laws), p)),
            contact_pair: storage(gpu, "contact_pair", bytemuck::cast_slice(&pair)),
            contact_geometry: storage(
                gpu,
                "contact_geometry",
                &pack(
                    &model
                        .geom
                        .iter()
                        .flat_map(|g| [g.scale, g.area])
                        .collect::<Vec<f64>>(),
                    p,
                ),
            ),
            reference_separation: storage(
                gpu,
                "reference_separation",
                &vec4s(m, p, |c| {
                    let [i, j] = model.pair[c].map(|p| p as usize);
                    let rs = reference_separation(model, c);
                    let (ri, rj) = (model.radius[i], model.radius[j]);
                    [rs[0], rs[1], rs[2], ri * ri - rj * rj]
                }),
            ),
            particle_springs: storage(
                gpu,
                "particle_springs",
                &vec4s(n, p, |i| {
                    [
                        model.inv_mass[i],
                        model.inv_inertia[i],
                        model.k_bottom[i],
                        model.k_top[i],
                    ]
                }),
            ),
            csr_start: storage(gpu, "csr_start", bytemuck::cast_slice(&model.csr_start)),
            csr: storage(gpu, "csr", bytemuck::cast_slice(&csr)),
            top: storage(gpu, "top", bytemuck::cast_slice(&model.top_particles)),
            bottom: storage(gpu, "bottom", bytemuck::cast_slice(&model.bottom_particles)),
        })
    }
}

/// What the passes write: the state on the GPU. Buffers a scene does not
/// need (no rotation, no shear, no Kelvin units) are 16-byte stubs.
struct StateBuffers {
    /// Per particle the displacement from the reference centre (3 words).
    displacement: wgpu::Buffer,
    /// f32: per particle the Kahan compensation of the displacement, kept
    /// across steps (the true displacement is `u − c`); a stub at f64.
    displacement_c: wgpu::Buffer,
    /// Mixed: the displacements rounded to f32, which the particle pass
    /// writes and the contact pass reads (its geometry is f32; 12 instead
    /// of 24 bytes at each end of a contact); a stub otherwise,
    /// where the contact pass reads `displacement` itself.
    displacement_r: wgpu::Buffer,
    /// Per particle the half-step velocity and, in `.w`, the angular
    /// velocity's x (a lane that would be unused: 24 bytes a particle at
    /// each end of a contact instead of 32).
    velocity: wgpu::Buffer,
    /// Per particle the half-step angular velocity's y and z.
    angular_velocity: wgpu::Buffer,
    /// Per contact `(F_n, u_n)` (`acc`).
    contact_normal: wgpu::Buffer,
    /// Per contact `(max u_n with the broken mark, max |u_s|)` (`real`:
    /// they bound and read the damage, and accumulate nothing; D is derived
    /// from them, [`super::layout::damage_of_words`]).
    contact_damage: wgpu::Buffer,
    /// Per contact the K normal Kelvin displacements (K reals).
    kelvin_normal: wgpu::Buffer,
    /// Per contact `F_s`, the shear displacement, then the K shear Kelvin
    /// displacements, each as its two components in the contact's tangent
    /// basis ([`super::layout::tangent_basis`]): 2·(K + 2) reals.
    shear_history: wgpu::Buffer,
    /// Per contact the gather's record: the force on i and, with rotation,
    /// the torque on the base side (i, or j with `PAIR_BASE_J`).
    contact_force: wgpu::Buffer,
    /// Per contact the other side's arm over the base side's (its torque
    /// is the record's times this).
    contact_arm_ratio: wgpu::Buffer,
    /// The wall forces of the last `MAX_STEPS_PER_SUBMIT` steps.
    wall_force_ring: wgpu::Buffer,
    /// Per particle the top and bottom plates' spring forces at the last
    /// step's start (written for the wall particles only).
    wall_part: wgpu::Buffer,
    /// One less than the step the next contact pass starts (it advances it
    /// first, in its workgroup 0).
    clock: wgpu::Buffer,
}

impl StateBuffers {
    /// The displacements the contact pass reads at precision `p`: the f32
    /// copy at mixed precision, else the state's own.
    fn contact_displacement(&self, p: Precision) -> &wgpu::Buffer {
        if p.split() {
            &self.displacement_r
        } else {
            &self.displacement
        }
    }

    fn upload(
        gpu: &Gpu,
        model: &Model,
        state: &State,
        precision: Precision,
        k: usize,
    ) -> Result<Self> {
        let (n, m) = (model.particles(), model.contacts());
        // The accumulating state (`acc`) and the rest (`real`).
        let (a, p) = (precision.acc(), precision.real());
        let (shear, rotation) = (model.shear, model.dynamics.rotation);
        let words: Vec<PackedContact> = state.contacts.iter().map(PackedContact::of).collect();
        let stub = |label: &str| storage(gpu, label, &[]);
        let shear_history = if shear {
            // Each shear vector as its components in the contact's tangent
            // basis (contact.wgsl).
            let bases = plane_bases(model, &state.x, &state.v);
            let mut hs = Vec::with_capacity(m * (k + 2) * 2);
            for (w, [t1, t2]) in words.iter().zip(&bases) {
                let vectors = std::iter::once(&w.shear[0])
                    .chain(std::iter::once(&w.shear_displacement))
                    .chain(&w.shear[1..=k]);
                for v in vectors {
                    let v = [v[0], v[1], v[2]];
                    hs.extend_from_slice(&[dot3(v, *t1), dot3(v, *t2)]);
                }
            }
            storage(gpu, "shear_history", &pack(&hs, a))
        } else {
            stub("shear_history")
        };
        // The gather's record: the force, and the base side's torque.
        let force_words = if rotation { 6 } else { 3 };
        let clock = u32::try_from(state.step)
            .map_err(|_| Error::Run("GPU clock: more than 2^32 steps".into()))?
            .wrapping_sub(1);
        let displacement: Vec<f64> = (0..n)
            .flat_map(|i| {
                let (x, x0) = (state.x[i], model.reference[i]);
                [x[0] - x0[0], x[1] - x0[1], x[2] - x0[2]]
            })
            .collect();
        Ok(Self {
            displacement: storage(gpu, "displacement", &pack(&displacement, a)),
            displacement_r: if precision.split() {
                storage(gpu, "displacement_r", &pack(&displacement, p))
            } else {
                stub("displacement_r")
            },
            displacement_c: if precision == Precision::F32 {
                storage(gpu, "displacement_c", &vec![0u8; n * 4 * p.size()])
            } else {
                stub("displacement_c")
            },
            velocity: storage(
                gpu,
                "velocity",
                &vec4s(n, p, |i| {
                    // (v, ω_x): particle.wgsl.
                    let (v, w) = (state.v[i], if rotation { state.w[i][0] } else { 0.0 });
                    [v[0], v[1], v[2], w]
                }),
            ),
            angular_velocity: if rotation {
                storage(
                    gpu,
                    "angular_velocity",
                    // (ω_y, ω_z).
                    &pack(
                        &state
                            .w
                            .iter()
                            .flat_map(|w| [w[1], w[2]])
                            .collect::<Vec<f64>>(),
                        p,
                    ),
                )
            } else {
                stub("angular_velocity")
            },
            contact_normal: storage(
                gpu,
                "contact_normal",
                &pack(
                    &words
                        .iter()
                        .flat_map(|w| [w.normal[0], w.normal[1]])
                        .collect::<Vec<f64>>(),
                    a,
                ),
            ),
            contact_damage: storage(
                gpu,
                "contact_damage",
                &pack(
                    &state
                        .contacts
                        .iter()
                        .flat_map(|c| damage_words(c.max_opening, c.max_shear, c.broken))
                        .collect::<Vec<f64>>(),
                    p,
                ),
            ),
            kelvin_normal: if k > 0 {
                storage(
                    gpu,
                    "kelvin_normal",
                    &pack(
                        &words
                            .iter()
                            .flat_map(|w| w.kelvin_normal[..k].to_vec())
                            .collect::<Vec<f64>>(),
                        a,
                    ),
                )
            } else {
                stub("kelvin_normal")
            },
            shear_history,
            contact_force: storage(gpu, "contact_force", &vec![0u8; m * force_words * p.size()]),
            contact_arm_ratio: if rotation {
                storage(gpu, "contact_arm_ratio", &vec![0u8; m * p.size()])
            } else {
                stub("contact_arm_ratio")
            },
            wall_force_ring: storage(
                gpu,
                "wall_force_ring",
                &vec![0u8; MAX_STEPS_PER_SUBMIT as usize * 2 * p.size()],
            ),
            wall_part: storage(gpu, "wall_part", &vec![0u8; n * 2 * p.size()]),
            clock: storage(gpu, "clock", bytemuck::cast_slice(&[clock, 0, 0, 0])),
        })
    }
}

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
        _ => return None,
    })
}

/// The two passes of a step, in their order — contacts (`contact.wgsl`,
/// with the previous step's wall sum and the clock in its workgroup 0) and
/// particles (`particle.wgsl`) — and the wall sum of a submit's last step
/// (`wall.wgsl`, one workgroup, once per submit).
struct StepPasses {
    contact: Pass,
    particle: Pass,
    wall: Pass,
}

impl StepPasses {
    fn new(
        gpu: &Gpu,
        p: Precision,
        constants: &[(&str, f64)],
        model: &ModelBuffers,
        state: &StateBuffers,
        counts: (usize, usize),
    ) -> Result<Self> {
        let groups = |count: usize| (count as u32).div_ceil(WORKGROUP).max(1);
        let (n, m) = counts;
        let make = |entry: &str, workgroups: u32, buffers: &[(&str, &wgpu::Buffer)]| {
            Pass::build(gpu, p, constants, entry, workgroups, buffers)
        };
        let (mb, sb) = (model, state);
        Ok(Self {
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
    fn named(&self) -> [(&'static str, &Pass); 2] {
        [("contact", &self.contact), ("particle", &self.particle)]
    }

    fn encode_step(&self, pass: &mut wgpu::ComputePass<'_>) {
        self.contact.encode(pass);
        self.particle.encode(pass);
    }

    /// After a submit's last step: its wall forces into the ring.
    fn encode_submit_end(&self, pass: &mut wgpu::ComputePass<'_>) {
        self.wall.encode(pass);
    }
}

/// The GPU stepper of one model.
pub struct GpuStepper<'g> {
    gpu: &'g Gpu,
    /// The fixed model (host copy).
    pub model: Model,
    /// State precision.
    pub precision: Precision,
    /// Kelvin units the passes loop over (the largest of the laws).
    pub k: usize,
    step: u64,
    wall_work: f64,
    passes: StepPasses,
    /// Kept alive for the bind groups.
    _model_buffers: ModelBuffers,
    state_buffers: StateBuffers,
    staging: wgpu::Buffer,
    /// The run's measures, reduced on the device.
    measure_passes: MeasurePasses,
    /// The state as last read back, while no step has run since.
    cache: Option<State>,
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
        let b = |v: bool| if v { 1.0 } else { 0.0 };
        let constants = [
            ("K", k as f64),
            ("SHEAR", b(model.shear)),
            ("ROTATION", b(model.dynamics.rotation)),
            ("DAMPING", b(model.dynamics.damping > 0.0)),
            ("WG", f64::from(WORKGROUP)),
        ];
        let passes = StepPasses::new(gpu, p, &constants, &model_buffers, &state_buffers, (n, m))?;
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
        })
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
            let k = left.min(u64::from(MAX_STEPS_PER_SUBMIT));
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
    fn collect_submit(&mut self, k: u64, forces: &mut Vec<WallForces>) -> Result<()> {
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

    /// `count` reals of `b`, stored at `storage` (`real()` or `acc()`).
    fn read_reals(&self, b: &wgpu::Buffer, count: usize, storage: Precision) -> Result<Vec<f64>> {
        let size = (count * storage.size()).max(16) as u64;
        let mut v = unpack(&read_buffer(self.gpu, b, &self.staging, size)?, storage);
        v.truncate(count);
        Ok(v)
    }

    /// `count` vec4 words of `b`, stored at `storage`.
    fn read_vec4(
        &self,
        b: &wgpu::Buffer,
        count: usize,
        storage: Precision,
    ) -> Result<Vec<[f64; 4]>> {
        let size = (count * 4 * storage.size()).max(16) as u64;
        let v = unpack(&read_buffer(self.gpu, b, &self.staging, size)?, storage);
        Ok(v.chunks_exact(4)
            .take(count)
            .map(|c| [c[0], c[1], c[2], c[3]])
            .collect())
    }

    /// Every contact's damage words `(max u_n with the broken mark,
    /// max |u_s|)`.
    fn damage_words(&self) -> Result<Vec<[f64; 2]>> {
        let m = self.model.contacts();
        let w = self.read_reals(
            &self.state_buffers.contact_damage,
            2 * m,
            self.precision.real(),
        )?;
        Ok(w.chunks_exact(2).map(|w| [w[0], w[1]]).collect())
    }

    /// Contact `c`'s D from its damage words (as the GPU derives it).
    fn damage_of(&self, c: usize, words: [f64; 2]) -> f64 {
        damage_of_words(
            self.model.law(c),
            &self.model.geom[c],
            self.model.shear,
            words,
        )
    }

    /// The whole state, in the CPU reference's form.
    pub fn read_state(&self) -> Result<State> {
        let n = self.model.particles();
        let m = self.model.contacts();
        let (shear, rotation, k) = (self.model.shear, self.model.dynamics.rotation, self.k);
        let sb = &self.state_buffers;
        let (a, r) = (self.precision.acc(), self.precision.real());
        let mut displacement: Vec<[f64; 3]> = self
            .read_reals(&sb.displacement, 3 * n, a)?
            .chunks_exact(3)
            .map(|u| [u[0], u[1], u[2]])
            .collect();
        if self.precision == Precision::F32 {
            // The compensated sum is u − c.
            let c = self.read_vec4(&sb.displacement_c, n, r)?;
            for (u, c) in displacement.iter_mut().zip(&c) {
                for q in 0..3 {
                    u[q] -= c[q];
                }
            }
        }
        let velocity = self.read_vec4(&sb.velocity, n, r)?;
        // (v, ω_x) and (ω_y, ω_z).
        let angular_velocity: Vec<[f64; 3]> = if rotation {
            let yz = self.read_reals(&sb.angular_velocity, 2 * n, r)?;
            velocity
                .iter()
                .zip(yz.chunks_exact(2))
                .map(|(v, w)| [v[3], w[0], w[1]])
                .collect()
        } else {
            vec![[0.0; 3]; n]
        };
        let normal = self.read_reals(&sb.contact_normal, 2 * m, a)?;
        let damage = self.damage_words()?;
        let kelvin_normal: Vec<[f64; 4]> = if k > 0 {
            let flat = self.read_reals(&sb.kelvin_normal, m * k, a)?;
            flat.chunks_exact(k)
                .map(|u| {
                    let mut w = [0.0; 4];
                    w[..k].copy_from_slice(u);
                    w
                })
                .collect()
        } else {
            vec![[0.0; 4]; m]
        };
        let x: Vec<[f64; 3]> = (0..n)
            .map(|i| {
                let (x0, u) = (self.model.reference[i], displacement[i]);
                [x0[0] + u[0], x0[1] + u[1], x0[2] + u[2]]
            })
            .collect();
        let v: Vec<[f64; 3]> = velocity.iter().map(|v| [v[0], v[1], v[2]]).collect();
        let shear_history = if shear {
            // Back from each contact's tangent basis (the one `upload` and
            // the contact pass use).
            let bases = plane_bases(&self.model, &x, &v);
            self.read_reals(&sb.shear_history, m * 2 * (k + 2), a)?
                .chunks_exact(2 * (k + 2))
                .zip(&bases)
                .flat_map(|(h, [t1, t2])| {
                    h.chunks_exact(2)
                        .map(|ab| {
                            let w: [f64; 3] =
                                std::array::from_fn(|q| ab[0] * t1[q] + ab[1] * t2[q]);
                            [w[0], w[1], w[2], 0.0]
                        })
                        .collect::<Vec<_>>()
                })
                .collect::<Vec<[f64; 4]>>()
        } else {
            Vec::new()
        };
        let contacts = (0..m)
            .map(|c| {
                let f = &normal[2 * c..2 * c + 2];
                let (max_opening, max_shear, _) = of_damage_words(damage[c]);
                let d = self.damage_of(c, damage[c]);
                let mut w = PackedContact {
                    normal: [f[0], f[1], max_opening, d],
                    kelvin_normal: kelvin_normal[c],
                    shear_displacement: [0.0, 0.0, 0.0, max_shear],
                    ..Default::default()
                };
                if shear {
                    // F_s, the shear displacement, the shear Kelvin units.
                    let h = &shear_history[c * (k + 2)..(c + 1) * (k + 2)];
                    w.shear[0] = h[0];
                    w.shear[1..=k].copy_from_slice(&h[2..]);
                    w.shear_displacement[..3].copy_from_slice(&h[1][..3]);
                }
                w.state(shear, k)
            })
            .collect();
        Ok(State {
            step: self.step,
            x,
            v,
            w: angular_velocity,
            contacts,
            wall_work: self.wall_work,
        })
    }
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
        let names = self.passes.named().map(|(n, _)| n);
        let per_step = names.len() as u32;
        let mut totals = vec![0.0; names.len()];
        let mut forces = Vec::new();
        let period_ns = f64::from(self.gpu.queue.get_timestamp_period());
        let mut left = steps;
        while left > 0 {
            let k = left.min(MAX_TIMED_STEPS);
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
