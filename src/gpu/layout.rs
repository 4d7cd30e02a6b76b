//! Host mirrors of the WGSL data layouts: the `Params` uniform (checked
//! against naga's layouter in tests/gpu_layout.rs) and the flat law table of
//! `shaders/law/table.wgsl`.

use bytemuck::{Pod, Zeroable};

use super::Precision;
use crate::law::{ContactLaw, Damage, MAX_KELVIN};

/// `Params` with `real = f32`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct ParamsF32 {
    /// Time step, s.
    pub dt: f32,
    /// Local damping α.
    pub damping: f32,
    /// Top-wall velocity, m/s.
    pub velocity: f32,
    /// Unused.
    pub spare: f32,
    /// Contacts.
    pub n_contacts: u32,
    /// Particles.
    pub n_particles: u32,
    /// Particles glued to the top wall.
    pub n_top: u32,
    /// Particles glued to the bottom wall.
    pub n_bottom: u32,
    /// Length of the wall-force ring.
    pub hist_len: u32,
    /// Unused.
    pub spare1: u32,
    /// Unused.
    pub spare2: u32,
    /// Unused.
    pub spare3: u32,
}

/// `Params` with `real = f64`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct ParamsF64 {
    /// Time step, s.
    pub dt: f64,
    /// Local damping α.
    pub damping: f64,
    /// Top-wall velocity, m/s.
    pub velocity: f64,
    /// Unused.
    pub spare: f64,
    /// Contacts.
    pub n_contacts: u32,
    /// Particles.
    pub n_particles: u32,
    /// Particles glued to the top wall.
    pub n_top: u32,
    /// Particles glued to the bottom wall.
    pub n_bottom: u32,
    /// Length of the wall-force ring.
    pub hist_len: u32,
    /// Unused.
    pub spare1: u32,
    /// Unused.
    pub spare2: u32,
    /// Unused.
    pub spare3: u32,
}

/// The run constants of every pass.
#[derive(Clone, Copy, Debug)]
pub struct Params {
    /// Time step, s.
    pub dt: f64,
    /// Local damping α.
    pub damping: f64,
    /// Top-wall velocity, m/s.
    pub velocity: f64,
    /// Contacts.
    pub n_contacts: u32,
    /// Particles.
    pub n_particles: u32,
    /// Top-wall particles.
    pub n_top: u32,
    /// Bottom-wall particles.
    pub n_bottom: u32,
    /// Wall-force ring length.
    pub hist_len: u32,
}

impl Params {
    /// The uniform's bytes at `precision`.
    pub fn bytes(&self, precision: Precision) -> Vec<u8> {
        match precision {
            Precision::F32 => bytemuck::bytes_of(&ParamsF32 {
                dt: self.dt as f32,
                damping: self.damping as f32,
                velocity: self.velocity as f32,
                spare: 0.0,
                n_contacts: self.n_contacts,
                n_particles: self.n_particles,
                n_top: self.n_top,
                n_bottom: self.n_bottom,
                hist_len: self.hist_len,
                spare1: 0,
                spare2: 0,
                spare3: 0,
            })
            .to_vec(),
            Precision::F64 => bytemuck::bytes_of(&ParamsF64 {
                dt: self.dt,
                damping: self.damping,
                velocity: self.velocity,
                spare: 0.0,
                n_contacts: self.n_contacts,
                n_particles: self.n_particles,
                n_top: self.n_top,
                n_bottom: self.n_bottom,
                hist_len: self.hist_len,
                spare1: 0,
                spare2: 0,
                spare3: 0,
            })
            .to_vec(),
        }
    }
}

/// Reals per law in the table (`LAW_STRIDE` in shaders/law/table.wgsl).
pub const LAW_STRIDE: usize = 24;

/// One law as its table row (offsets as in shaders/law/table.wgsl), in f64.
pub fn law_row(law: &ContactLaw) -> [f64; LAW_STRIDE] {
    let mut r = [0.0; LAW_STRIDE];
    let g = &law.gk;
    for i in 0..MAX_KELVIN.min(4) {
        if i < g.n_kelvin {
            r[i] = g.a_minus_1[i];
            r[4 + i] = g.b_old[i];
            r[8 + i] = g.b_inc[i];
        }
    }
    r[12] = g.b_old_sum;
    r[13] = g.inv_denominator;
    r[14] = g.inv_maxwell_modulus;
    r[15] = law.shear_ratio;
    r[16] = law.inv_shear_ratio;
    let (kind, strength, energy) = match law.damage {
        Damage::None => (0.0, None, None),
        Damage::Brittle(s) => (1.0, Some(s), None),
        Damage::Bilinear(s, e) => (2.0, Some(s), Some(e)),
        Damage::NoCohesion => (3.0, None, None),
    };
    if let Some(s) = strength {
        r[17] = s.tensile;
        r[18] = s.cohesion;
        r[19] = s.friction;
    }
    if let Some(e) = energy {
        r[20] = e.mode_i;
        r[21] = e.mode_ii;
    }
    r[22] = law.friction;
    r[23] = kind;
    r
}

/// The law table of a model (three rows: aggregate–aggregate,
/// aggregate–mastic, mastic–mastic; absent laws are zero rows).
pub fn law_table(laws: &[Option<ContactLaw>]) -> Vec<f64> {
    let mut t = Vec::with_capacity(laws.len() * LAW_STRIDE);
    for l in laws {
        match l {
            Some(l) => t.extend_from_slice(&law_row(l)),
            None => t.extend_from_slice(&[0.0; LAW_STRIDE]),
        }
    }
    t
}
