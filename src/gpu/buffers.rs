//! The GPU state and model buffers: what `GpuStepper::new` uploads, in the
//! layout the WGSL reads (`src/gpu/layout.rs` packs the words).

use wgpu::util::DeviceExt as _;

use super::layout::{
    damage_words, law_table, tangent_axis, tangent_basis, unit, PackedContact, PairFlags, Params,
    CSR_ARM_RATIO,
};
use super::passes::storage;
use super::{pack, Gpu, Precision};
use crate::dem::model::SIDE_J;
use crate::dem::{Model, State};
use crate::error::{Error, Result};

/// Steps per submit at most (the wall-force ring's length).
pub const MAX_STEPS_PER_SUBMIT: u32 = 2048;

/// vec4 words, one per item, packed at a storage precision (`p.real()` or
/// `p.acc()` of the run's precision `p`).
pub(super) fn vec4s(count: usize, precision: Precision, f: impl Fn(usize) -> [f64; 4]) -> Vec<u8> {
    let mut v = Vec::with_capacity(count * 4);
    for i in 0..count {
        v.extend_from_slice(&f(i));
    }
    pack(&v, precision)
}

/// A contact's reference separation `x_j − x_i`, m.
pub(super) fn reference_separation(model: &Model, c: usize) -> [f64; 3] {
    let [i, j] = model.pair[c];
    let (a, b) = (model.reference[i as usize], model.reference[j as usize]);
    [b[0] - a[0], b[1] - a[1], b[2] - a[2]]
}

/// Whether a contact's torque record is j's: the longer arm (a_j > a_i
/// exactly when r_j > r_i), so the arm ratio a_other/a_base stays below
/// about 1 and never divides by a short arm.
pub(super) fn base_j(model: &Model, c: usize) -> bool {
    let [i, j] = model.pair[c];
    model.radius[j as usize] > model.radius[i as usize]
}

/// Per contact the tangent basis its GPU shear history is stored in for
/// `state`: that of the normal the last contact pass used, at the
/// positions before the last particle update (`x − v·Δt`, the pass runs
/// contacts first), so the components are the ones the GPU's next step
/// turns from.
pub(super) fn plane_bases(model: &Model, x: &[[f64; 3]], v: &[[f64; 3]]) -> Vec<[[f64; 3]; 2]> {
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

/// Per contact its F_s, shear displacement and `k` shear Kelvin vectors,
/// each as its two components in the contact's tangent basis
/// (contact.wgsl): 2·(k + 2) reals a contact.
fn shear_history_words(
    model: &Model,
    state: &State,
    words: &[PackedContact],
    k: usize,
) -> Vec<f64> {
    let bases = plane_bases(model, &state.x, &state.v);
    let mut hs = Vec::with_capacity(words.len() * (k + 2) * 2);
    for (w, [t1, t2]) in words.iter().zip(&bases) {
        let vectors = std::iter::once(&w.shear[0])
            .chain(std::iter::once(&w.shear_displacement))
            .chain(&w.shear[1..=k]);
        for v in vectors {
            let v = [v[0], v[1], v[2]];
            hs.extend_from_slice(&[dot3(v, *t1), dot3(v, *t2)]);
        }
    }
    hs
}

/// Per particle its displacement from the reference centre, m (3 reals).
fn displacements(model: &Model, state: &State) -> Vec<f64> {
    flat((0..model.particles()).map(|i| {
        let (x, x0) = (state.x[i], model.reference[i]);
        [x[0] - x0[0], x[1] - x0[1], x[2] - x0[2]]
    }))
}

/// Per contact its pair word `(i | law << 26 | flags, j)`.
fn pair_words(model: &Model) -> Result<Vec<u32>> {
    let m = model.contacts();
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
    Ok(pair)
}

/// The gather's CSR entries, flagged where the side scales the torque
/// record by its arm ratio (the side that is not the record's base).
fn csr_entries(model: &Model) -> Result<Vec<u32>> {
    let m = model.contacts();
    if m >= CSR_ARM_RATIO as usize {
        return Err(Error::Usage(format!(
            "{m} contacts: the GPU CSR holds contact indices below {CSR_ARM_RATIO}; use --backend cpu"
        )));
    }
    Ok(model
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
        .collect())
}

/// Fixed-size records laid end to end.
fn flat<const N: usize>(records: impl Iterator<Item = [f64; N]>) -> Vec<f64> {
    records.flatten().collect()
}

fn dot3(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// What the passes read and never write: the model on the GPU.
pub(super) struct ModelBuffers {
    /// The `Params` uniform.
    pub(super) params: wgpu::Buffer,
    /// The law table (`LawRow` per law).
    pub(super) laws: wgpu::Buffer,
    /// Per contact its pair word `(i | law << 26 | flags, j)`
    /// ([`super::layout::pair_word`]).
    pub(super) contact_pair: wgpu::Buffer,
    /// Per contact `(s, A_c)`.
    pub(super) contact_geometry: wgpu::Buffer,
    /// Per contact the reference separation `x_j − x_i` (no large
    /// absolute coordinates in f32) and `r_i² − r_j²` in `.w` (the contact
    /// point's term, so the contact pass gathers no radii).
    pub(super) reference_separation: wgpu::Buffer,
    /// Per particle `(1/m, 1/I, k_bottom, k_top)`.
    pub(super) particle_springs: wgpu::Buffer,
    /// CSR row starts and entries (`SIDE_J` marks the contact's `j`,
    /// [`CSR_ARM_RATIO`] the side whose torque is the record's times the
    /// arm ratio).
    pub(super) csr_start: wgpu::Buffer,
    pub(super) csr: wgpu::Buffer,
    /// Particles glued to the top and to the bottom wall.
    pub(super) top: wgpu::Buffer,
    pub(super) bottom: wgpu::Buffer,
}

impl ModelBuffers {
    pub(super) fn upload(
        gpu: &Gpu,
        model: &Model,
        precision: Precision,
        hist_len: u32,
    ) -> Result<Self> {
        let (n, m) = (model.particles(), model.contacts());
        // The model is `real` throughout; the uniform's reals are `acc`.
        let p = precision.real();
        let pair = pair_words(model)?;
        let csr = csr_entries(model)?;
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
pub(super) struct StateBuffers {
    /// Per particle the displacement from the reference centre (3 words).
    pub(super) displacement: wgpu::Buffer,
    /// f32: per particle the Kahan compensation of the displacement, kept
    /// across steps (the true displacement is `u − c`); a stub at f64.
    pub(super) displacement_c: wgpu::Buffer,
    /// Mixed: the displacements rounded to f32, which the particle pass
    /// writes and the contact pass reads (its geometry is f32; 12 instead
    /// of 24 bytes at each end of a contact); a stub otherwise,
    /// where the contact pass reads `displacement` itself.
    pub(super) displacement_r: wgpu::Buffer,
    /// Per particle the half-step velocity and, in `.w`, the angular
    /// velocity's x (a lane that would be unused: 24 bytes a particle at
    /// each end of a contact instead of 32).
    pub(super) velocity: wgpu::Buffer,
    /// Per particle the half-step angular velocity's y and z.
    pub(super) angular_velocity: wgpu::Buffer,
    /// Per contact `(F_n, u_n)` (`acc`).
    pub(super) contact_normal: wgpu::Buffer,
    /// Per contact `(max u_n with the broken mark, max |u_s|)` (`real`:
    /// they bound and read the damage, and accumulate nothing; D is derived
    /// from them, [`super::layout::damage_of_words`]).
    pub(super) contact_damage: wgpu::Buffer,
    /// Per contact the K normal Kelvin displacements (K reals).
    pub(super) kelvin_normal: wgpu::Buffer,
    /// Per contact `F_s`, the shear displacement, then the K shear Kelvin
    /// displacements, each as its two components in the contact's tangent
    /// basis ([`super::layout::tangent_basis`]): 2·(K + 2) reals.
    pub(super) shear_history: wgpu::Buffer,
    /// Per contact the gather's record: the force on i and, with rotation,
    /// the torque on the base side (i, or j with `PAIR_BASE_J`).
    pub(super) contact_force: wgpu::Buffer,
    /// Per contact the other side's arm over the base side's (its torque
    /// is the record's times this).
    pub(super) contact_arm_ratio: wgpu::Buffer,
    /// The wall forces of the last `MAX_STEPS_PER_SUBMIT` steps.
    pub(super) wall_force_ring: wgpu::Buffer,
    /// Per particle the top and bottom plates' spring forces at the last
    /// step's start (written for the wall particles only).
    pub(super) wall_part: wgpu::Buffer,
    /// One less than the step the next contact pass starts (it advances it
    /// first, in its workgroup 0).
    pub(super) clock: wgpu::Buffer,
}

impl StateBuffers {
    /// The displacements the contact pass reads at precision `p`: the f32
    /// copy at mixed precision, else the state's own.
    pub(super) fn contact_displacement(&self, p: Precision) -> &wgpu::Buffer {
        if p.split() {
            &self.displacement_r
        } else {
            &self.displacement
        }
    }

    pub(super) fn upload(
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
        // A buffer the scene needs, else a 16-byte stub.
        let only = |needed: bool, label: &str, bytes: &dyn Fn() -> Vec<u8>| {
            storage(gpu, label, &if needed { bytes() } else { Vec::new() })
        };
        // The gather's record: the force, and the base side's torque.
        let force_words = if rotation { 6 } else { 3 };
        let clock = u32::try_from(state.step)
            .map_err(|_| Error::Run("GPU clock: more than 2^32 steps".into()))?
            .wrapping_sub(1);
        let displacement = displacements(model, state);
        let damage = flat(
            state
                .contacts
                .iter()
                .map(|c| damage_words(c.max_opening, c.max_shear, c.broken)),
        );
        Ok(Self {
            displacement: storage(gpu, "displacement", &pack(&displacement, a)),
            displacement_r: only(precision.split(), "displacement_r", &|| {
                pack(&displacement, p)
            }),
            displacement_c: only(precision == Precision::F32, "displacement_c", &|| {
                vec![0u8; n * 4 * p.size()]
            }),
            velocity: storage(
                gpu,
                "velocity",
                &vec4s(n, p, |i| {
                    // (v, ω_x): particle.wgsl.
                    let (v, w) = (state.v[i], if rotation { state.w[i][0] } else { 0.0 });
                    [v[0], v[1], v[2], w]
                }),
            ),
            // (ω_y, ω_z).
            angular_velocity: only(rotation, "angular_velocity", &|| {
                pack(&flat(state.w.iter().map(|w| [w[1], w[2]])), p)
            }),
            contact_normal: storage(
                gpu,
                "contact_normal",
                &pack(&flat(words.iter().map(|w| [w.normal[0], w.normal[1]])), a),
            ),
            contact_damage: storage(gpu, "contact_damage", &pack(&damage, p)),
            kelvin_normal: only(k > 0, "kelvin_normal", &|| {
                let units = words.iter().flat_map(|w| w.kelvin_normal[..k].iter());
                pack(&units.copied().collect::<Vec<f64>>(), a)
            }),
            shear_history: only(shear, "shear_history", &|| {
                pack(&shear_history_words(model, state, &words, k), a)
            }),
            contact_force: storage(gpu, "contact_force", &vec![0u8; m * force_words * p.size()]),
            contact_arm_ratio: only(rotation, "contact_arm_ratio", &|| vec![0u8; m * p.size()]),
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
