//! The law table: each contact law as one row of reals, the form the GPU
//! reads (WGSL twin: `table.wgsl` beside this file; `tests/gpu_layout.rs`
//! checks the layout against naga's at both precisions).

use bytemuck::{Pod, Zeroable};

use super::{ContactLaw, Damage};

/// One law's row of the law table, in the GPU's real type `R` (f32 or
/// f64). WGSL twin: `LawRow` in `table.wgsl` beside this file; tests/gpu_layout.rs
/// checks every member's offset against naga's layout at both precisions.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LawRow<R> {
    /// `a_i − 1` per Kelvin unit.
    pub am1: [R; 4],
    /// `b_old_i`, 1/Pa.
    pub b_old: [R; 4],
    /// `b_inc_i`, 1/Pa.
    pub b_inc: [R; 4],
    /// `Σ b_old + Δt/C_m`, 1/Pa.
    pub b_old_sum: R,
    /// `1/(1/E_m + Σ b_inc + Δt/2C_m)`, Pa.
    pub inv_denominator: R,
    /// `1/E_m`, 1/Pa.
    pub inv_maxwell_modulus: R,
    /// Shear ratio α (0: no shear).
    pub shear_ratio: R,
    /// `1/α` (0 without shear).
    pub inv_shear_ratio: R,
    /// σ_t, Pa.
    pub tensile: R,
    /// τ, Pa.
    pub cohesion: R,
    /// The strength's friction μ (eq. 15).
    pub strength_friction: R,
    /// G_I, N/m.
    pub mode_i: R,
    /// G_II, N/m.
    pub mode_ii: R,
    /// Friction of the broken state (eq. 18).
    pub friction: R,
    /// 0 none, 1 brittle, 2 bilinear, 3 no cohesion (`DAMAGE_*` in WGSL).
    pub damage_kind: R,
}

/// Reals per law in the table.
pub const LAW_STRIDE: usize = std::mem::size_of::<LawRow<f64>>() / 8;

// SAFETY: `LawRow<f64>` is `repr(C)` with only f64 members (no padding,
// every bit pattern valid), so it is plain old data like `[f64; 24]`.
unsafe impl Zeroable for LawRow<f64> {}
unsafe impl Pod for LawRow<f64> {}

/// One law as its table row, in f64.
pub fn law_row(law: &ContactLaw) -> LawRow<f64> {
    let g = &law.gk;
    let mut r = LawRow::<f64> {
        b_old_sum: g.b_old_sum,
        inv_denominator: g.inv_denominator,
        inv_maxwell_modulus: g.inv_maxwell_modulus,
        shear_ratio: law.shear_ratio,
        inv_shear_ratio: law.inv_shear_ratio,
        friction: law.friction,
        ..Default::default()
    };
    for i in 0..g.n_kelvin.min(4) {
        r.am1[i] = g.a_minus_1[i];
        r.b_old[i] = g.b_old[i];
        r.b_inc[i] = g.b_inc[i];
    }
    let (kind, strength, energy) = match law.damage {
        Damage::None => (0.0, None, None),
        Damage::Brittle(s) => (1.0, Some(s), None),
        Damage::Bilinear(s, e) => (2.0, Some(s), Some(e)),
        Damage::NoCohesion => (3.0, None, None),
    };
    if let Some(s) = strength {
        r.tensile = s.tensile;
        r.cohesion = s.cohesion;
        r.strength_friction = s.friction;
    }
    if let Some(e) = energy {
        r.mode_i = e.mode_i;
        r.mode_ii = e.mode_ii;
    }
    r.damage_kind = kind;
    r
}

/// The law table of a model (three rows: aggregate–aggregate,
/// aggregate–mastic, mastic–mastic; absent laws are zero rows).
pub fn law_table(laws: &[Option<ContactLaw>]) -> Vec<f64> {
    let mut t = Vec::with_capacity(laws.len() * LAW_STRIDE);
    for l in laws {
        match l {
            Some(l) => t.extend_from_slice(bytemuck::cast_slice(&[law_row(l)])),
            None => t.extend_from_slice(&[0.0; LAW_STRIDE]),
        }
    }
    t
}
