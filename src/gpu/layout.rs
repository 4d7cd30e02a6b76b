//! Host mirrors of the WGSL data layouts: the `Params` uniform (checked
//! against naga's layouter in tests/gpu_layout.rs) and the flat law table of
//! `src/law/table.wgsl` (with its Rust twin in `src/law/table.rs`).

use bytemuck::{Pod, Zeroable};

use super::Precision;
use crate::law::{ContactLaw, ContactState, Damage, MAX_KELVIN};

/// The `Params` uniform as the WGSL declares it, with its reals of type
/// `R` (`f32`, or `f64` where the run's accumulators are f64): one
/// definition for both precisions ([`ParamsF32`], [`ParamsF64`]).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamsOf<R> {
    /// Time step, s.
    pub dt: R,
    /// Local damping α.
    pub damping: R,
    /// Top-wall velocity, m/s.
    pub velocity: R,
    /// Padding: the uniform is laid out in 16-byte rows.
    pub spare: R,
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
    /// Padding: the uniform is laid out in 16-byte rows.
    pub spare1: u32,
    /// Padding: the uniform is laid out in 16-byte rows.
    pub spare2: u32,
    /// Padding: the uniform is laid out in 16-byte rows.
    pub spare3: u32,
}

/// `Params` with `real = f32`.
pub type ParamsF32 = ParamsOf<f32>;
/// `Params` with `real = f64`.
pub type ParamsF64 = ParamsOf<f64>;

// No padding at either precision (four reals, then eight u32 in 16-byte
// rows), so every bit pattern is a valid value: Pod by hand, as the derive
// does not take generic structs.
const _: () = assert!(std::mem::size_of::<ParamsF32>() == 4 * 4 + 8 * 4);
const _: () = assert!(std::mem::size_of::<ParamsF64>() == 4 * 8 + 8 * 4);
// SAFETY: repr(C), no padding (asserted above), fields all Pod.
unsafe impl Zeroable for ParamsF32 {}
// SAFETY: as above.
unsafe impl Pod for ParamsF32 {}
// SAFETY: repr(C), no padding (asserted above), fields all Pod.
unsafe impl Zeroable for ParamsF64 {}
// SAFETY: as above.
unsafe impl Pod for ParamsF64 {}

/// The bit of a contact's law in its pair word's first half (WGSL twin:
/// `PAIR_LAW_SHIFT` in shaders/common/params.wgsl): particle `i` keeps the
/// 26 bits below it (67 million particles).
pub const PAIR_LAW_SHIFT: u32 = 26;
/// The law's bits (16 laws).
pub const PAIR_LAW_MASK: u32 = 15;
/// The particle index's bits.
pub const PAIR_INDEX_MASK: u32 = (1 << PAIR_LAW_SHIFT) - 1;
/// The pair-word flag of a contact in the notch zone.
pub const PAIR_NOTCH_ZONE: u32 = 1 << 30;
/// The pair-word flag of a contact whose torque record is j's (the longer
/// arm, so the other side's arm ratio stays below about 1; see
/// `contact_force` in shaders/contact.wgsl).
pub const PAIR_BASE_J: u32 = 1 << 31;
/// The bit of the tangent axis in the pair word's second half (particle
/// `j` keeps the 26 bits below it): the world axis the contact's 2-D shear
/// basis is built from ([`tangent_basis`]).
pub const PAIR_AXIS_SHIFT: u32 = 26;
/// The GPU CSR flag of the entry that scales the contact's torque record
/// by its arm ratio (the side that is not the record's base); the host's
/// `dem::model::SIDE_J` is bit 31.
pub const CSR_ARM_RATIO: u32 = 1 << 30;

/// Every pair-word constant the host mirrors of shaders/common/params.wgsl
/// (`tests/gpu_layout.rs` checks them).
pub const PAIR_WGSL_MIRROR: [(&str, u32); 7] = [
    ("PAIR_LAW_SHIFT", PAIR_LAW_SHIFT),
    ("PAIR_LAW_MASK", PAIR_LAW_MASK),
    ("PAIR_INDEX_MASK", PAIR_INDEX_MASK),
    ("PAIR_NOTCH_ZONE", PAIR_NOTCH_ZONE),
    ("PAIR_BASE_J", PAIR_BASE_J),
    ("PAIR_AXIS_SHIFT", PAIR_AXIS_SHIFT),
    ("CSR_ARM_RATIO", CSR_ARM_RATIO),
];

/// A broken contact's mark in its first damage word (WGSL twin:
/// `BROKEN_MARK` in shaders/common/params.wgsl): the word holds
/// `−(max u_n) − BROKEN_MARK`, below zero exactly when broken, as
/// `max u_n ≥ 0` (it starts at 0 and only grows).
pub const BROKEN_MARK: f64 = 1e-30;

/// A contact's two damage words `(max u_n with the broken mark, max |u_s|)`.
pub fn damage_words(max_opening: f64, max_shear: f64, broken: bool) -> [f64; 2] {
    let w0 = if broken {
        -max_opening - BROKEN_MARK
    } else {
        max_opening
    };
    [w0, max_shear]
}

/// `(max u_n, max |u_s|, broken)` of a contact's damage words.
pub fn of_damage_words(w: [f64; 2]) -> (f64, f64, bool) {
    if w[0] < 0.0 {
        (-w[0] - BROKEN_MARK, w[1], true)
    } else {
        (w[0], w[1], false)
    }
}

/// A contact's D from its damage words, as the GPU derives it: 1 broken,
/// else the softening law's D of the largest displacements (capped at 1;
/// [`crate::law::softening_damage`]) or 0 for every other law.
pub fn damage_of_words(
    law: &ContactLaw,
    geom: &crate::law::ContactGeometry,
    shear: bool,
    w: [f64; 2],
) -> f64 {
    let (max_opening, max_shear, broken) = of_damage_words(w);
    if broken {
        return 1.0;
    }
    match law.damage {
        Damage::Bilinear(s, e) => crate::law::softening_damage(
            law,
            geom,
            s,
            e,
            max_opening,
            max_shear,
            shear && law.has_shear(),
        )
        .min(1.0),
        _ => 0.0,
    }
}

/// What a contact's pair word holds besides its particles and law.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PairFlags {
    /// In the notch zone.
    pub notch_zone: bool,
    /// The torque record is j's ([`PAIR_BASE_J`]).
    pub base_j: bool,
    /// The tangent axis, 0–2 ([`tangent_axis`]).
    pub axis: u32,
}

/// A contact's pair word `(i | law << 26 | flags, j | axis << 26)`, or why
/// the model does not fit it (a particle index beyond 26 bits, a law
/// beyond 4, an axis beyond 2).
pub fn pair_word(i: u32, j: u32, law: u8, flags: PairFlags) -> Result<[u32; 2], String> {
    for p in [i, j] {
        if p > PAIR_INDEX_MASK {
            return Err(format!(
                "particle {p}: the GPU pair word holds particle indices below {}",
                PAIR_INDEX_MASK + 1
            ));
        }
    }
    if u32::from(law) > PAIR_LAW_MASK {
        return Err(format!(
            "law {law}: the GPU pair word holds {} laws",
            PAIR_LAW_MASK + 1
        ));
    }
    if flags.axis > 2 {
        return Err(format!("tangent axis {}: one of 0, 1, 2", flags.axis));
    }
    let mut x = i | u32::from(law) << PAIR_LAW_SHIFT;
    if flags.notch_zone {
        x |= PAIR_NOTCH_ZONE;
    }
    if flags.base_j {
        x |= PAIR_BASE_J;
    }
    Ok([x, j | flags.axis << PAIR_AXIS_SHIFT])
}

/// The world axis a contact's tangent basis is built from: the one least
/// aligned with its reference separation `rs` (ties to the lower axis), so
/// the basis stays well away from degenerate (|e·n| ≤ 1/√3 at the start).
/// Chosen once on the host in f64 and stored in the pair word, so the GPU
/// never re-decides it from rounded geometry.
pub fn tangent_axis(rs: [f64; 3]) -> u32 {
    let a = rs.map(f64::abs);
    if a[0] <= a[1] && a[0] <= a[2] {
        0
    } else if a[1] <= a[2] {
        1
    } else {
        2
    }
}

/// The GPU's tangent basis `(t1, t2)` of the contact plane with unit
/// normal `n`: `t1` the world axis `axis` projected into the plane and
/// normalised, `t2 = n × t1` (WGSL twin: `tangent_basis` in
/// shaders/contact.wgsl). The GPU stores the shear history as its two
/// components in this basis (2 words a vector where 3 took 3): the
/// rotation into the next plane then turns the components by the basis's
/// twist (shaders/contact.wgsl), the same first-order turn as the CPU's
/// `rotate_into_plane`.
pub fn tangent_basis(n: [f64; 3], axis: u32) -> [[f64; 3]; 2] {
    let en = n[axis as usize];
    let inv_c = 1.0 / (1.0 - en * en).sqrt();
    let mut t1 = [-en * n[0] * inv_c, -en * n[1] * inv_c, -en * n[2] * inv_c];
    t1[axis as usize] += inv_c;
    let t2 = [
        n[1] * t1[2] - n[2] * t1[1],
        n[2] * t1[0] - n[0] * t1[2],
        n[0] * t1[1] - n[1] * t1[0],
    ];
    [t1, t2]
}

/// The unit normal of a contact whose separation is `d`.
pub fn unit(d: [f64; 3]) -> [f64; 3] {
    let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    [d[0] / l, d[1] / l, d[2] / l]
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
    /// The uniform's bytes at `precision` (its reals are `acc`: f64 at
    /// mixed, so the wall's displacement `v·n·Δt` keeps f64's Δt).
    pub fn bytes(&self, precision: Precision) -> Vec<u8> {
        match precision.acc() {
            Precision::F32 => bytemuck::bytes_of(&self.of(|x| x as f32)).to_vec(),
            _ => bytemuck::bytes_of(&self.of(|x| x)).to_vec(),
        }
    }

    /// The uniform with its reals converted by `real`.
    fn of<R: Copy + Default>(&self, real: impl Fn(f64) -> R) -> ParamsOf<R> {
        ParamsOf {
            dt: real(self.dt),
            damping: real(self.damping),
            velocity: real(self.velocity),
            spare: R::default(),
            n_contacts: self.n_contacts,
            n_particles: self.n_particles,
            n_top: self.n_top,
            n_bottom: self.n_bottom,
            hist_len: self.hist_len,
            spare1: 0,
            spare2: 0,
            spare3: 0,
        }
    }
}

pub use crate::law::table::{law_row, law_table, LawRow, LAW_STRIDE};

/// A contact's state in the GPU's vec4 words. WGSL twin: `PackedContact`
/// in src/law/contact.wgsl (the law kernel's case layout; offsets
/// checked by tests/gpu_layout.rs) with `unpack_contact_state`,
/// `packed_aux` and `packed_kelvin_n`, and the host's staging form of a
/// contact; the stepper keeps its own layout (`contact_normal`,
/// `kelvin_normal`, the 2-D `shear_history` in the tangent basis, the
/// damage words with D derived: [`damage_words`], [`tangent_basis`]).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PackedContact {
    /// `(F_n, u_n, max u_n, D)` (`contact_normal`).
    pub normal: [f64; 4],
    /// The normal Kelvin displacements (`kelvin_normal`).
    pub kelvin_normal: [f64; 4],
    /// `(shear displacement, max |shear displacement|)`.
    pub shear_displacement: [f64; 4],
    /// `F_s`, then the shear Kelvin displacements, `(x, y, z, 0)` each.
    pub shear: [[f64; 4]; 1 + MAX_KELVIN],
}

impl PackedContact {
    /// The words of `s`.
    pub fn of(s: &ContactState) -> Self {
        let kn = &s.normal.kelvin;
        let sd = s.shear_displacement;
        let f = s.shear.force;
        let mut shear = [[0.0; 4]; 1 + MAX_KELVIN];
        shear[0] = [f[0], f[1], f[2], 0.0];
        for (w, u) in shear[1..].iter_mut().zip(&s.shear.kelvin) {
            *w = [u[0], u[1], u[2], 0.0];
        }
        Self {
            normal: [s.normal.force[0], s.opening, s.max_opening, s.damage],
            kelvin_normal: [kn[0][0], kn[1][0], kn[2][0], kn[3][0]],
            shear_displacement: [sd[0], sd[1], sd[2], s.max_shear],
            shear,
        }
    }

    /// The state back; the shear words and `shear_units` shear Kelvin
    /// displacements only with `shear` (broken is D = 1).
    pub fn state(&self, shear: bool, shear_units: usize) -> ContactState {
        let mut s = ContactState::default();
        let a = self.normal;
        s.normal.force[0] = a[0];
        s.opening = a[1];
        s.max_opening = a[2];
        s.damage = a[3];
        s.broken = a[3] >= 1.0;
        for i in 0..4 {
            s.normal.kelvin[i][0] = self.kelvin_normal[i];
        }
        if shear {
            let h = &self.shear;
            s.shear.force = [h[0][0], h[0][1], h[0][2]];
            for i in 0..shear_units {
                s.shear.kelvin[i] = [h[1 + i][0], h[1 + i][1], h[1 + i][2]];
            }
            let d = self.shear_displacement;
            s.shear_displacement = [d[0], d[1], d[2]];
            s.max_shear = d[3];
        }
        s
    }
}

// SAFETY: `PackedContact` is `repr(C)` with only f64 arrays (no padding,
// every bit pattern valid).
unsafe impl Zeroable for PackedContact {}
unsafe impl Pod for PackedContact {}

/// vec4 words in a [`PackedContact`].
pub const PACKED_CONTACT_WORDS: usize = std::mem::size_of::<PackedContact>() / 32;
