//! The step of a contact that is intact (not broken, with cohesion), on
//! lanes: the GK trial, the damage rule of its law, and the commit
//! (SPEC §4–5). Written once over [`Lane`]: the scalar reference
//! ([`super::step`]) runs it on one `f64` lane, the CPU's SIMD blocks on
//! eight.
//!
//! What is not here is rare and runs on the scalar reference only: a
//! contact breaking this step ([`super::contact::on_break`]) and a broken or
//! cohesionless contact closed in compression (the frictional law). A lane
//! that meets one is reported in [`Trial::event`] (the break) or, for a
//! broken contact, known before the step; the SIMD blocks step such lanes
//! again with the scalar reference from their unchanged state.

// Index loops over lanes, as the WGSL twin and the block layout read.
#![allow(clippy::needless_range_loop)]

use super::lane::{self, Lane};
use super::{ContactLaw, Damage, LaneGeometry, LaneState, Trial};

/// This step's displacement increments added to the opening and the shear
/// displacement (normal `inc_n`, shear `inc_s`, m).
#[inline(always)]
pub fn add_increments<L: Lane, const SHEAR: bool, const K: usize>(
    st: &mut LaneState<L, K>,
    inc_n: L,
    inc_s: &[L; 3],
) {
    st.opening = st.opening + inc_n;
    if SHEAR {
        for q in 0..3 {
            st.sd[q] = st.sd[q] + inc_s[q];
        }
    }
}

/// The GK trial force increments of both directions for the increments
/// `inc_n`, `inc_s` (m): `(ΔF_n, ΔF_s)`, N. The history is not changed.
#[inline(always)]
pub fn trial_increments<L: Lane, const SHEAR: bool, const K: usize>(
    law: &ContactLaw,
    g: &LaneGeometry<L>,
    st: &LaneState<L, K>,
    inc_n: L,
    inc_s: &[L; 3],
) -> (L, [L; 3]) {
    let gk = &law.gk;
    let df_n = gk.trial_lane::<L, K>(&st.kn, st.f_n, g.scale, inc_n);
    let mut df_s = [L::splat(0.0); 3];
    if SHEAR {
        let s_s = g.scale * L::splat(law.shear_ratio);
        for q in 0..3 {
            df_s[q] = gk.trial_lane::<L, K>(&st.shear_kelvin(q), st.fs[q], s_s, inc_s[q]);
        }
    }
    (df_n, df_s)
}

/// The damage rule of `law` on the trial increments `df_n`, `df_s` (N):
/// which lanes break, and the increments the others commit (the softening
/// caps applied). A softening law updates the largest displacements and
/// the damage in `st`, except on the `broken` lanes (SPEC §5.4: a broken
/// contact's maxima and damage stay as they are).
#[inline(always)]
pub fn apply_damage_rule<L: Lane, const SHEAR: bool, const K: usize>(
    law: &ContactLaw,
    g: &LaneGeometry<L>,
    st: &mut LaneState<L, K>,
    broken: L::M,
    df_n: L,
    df_s: [L; 3],
) -> Trial<L> {
    let f_s = [st.fs[0] + df_s[0], st.fs[1] + df_s[1], st.fs[2] + df_s[2]];
    let mut t = Trial {
        df_n,
        f_n: st.f_n + df_n,
        df_s,
        f_s,
        event: broken & !broken,
    };
    match law.damage {
        Damage::None | Damage::NoCohesion => {}
        Damage::Brittle(strength) => {
            let norm = lane::norm2(&t.f_s).sqrt();
            t.event = super::brittle::breaks::<L>(&strength, g.area, t.f_n, norm, SHEAR);
        }
        Damage::Bilinear(strength, energy) => {
            super::bilinear::soften::<L, SHEAR, K>(law, g, st, broken, strength, energy, &mut t);
        }
    }
    t
}

/// Advance both directions' histories with the increments of `t` (the
/// forces become `t.f_n` and `t.f_s`).
#[inline(always)]
pub fn commit<L: Lane, const SHEAR: bool, const K: usize>(
    law: &ContactLaw,
    g: &LaneGeometry<L>,
    st: &mut LaneState<L, K>,
    t: &Trial<L>,
) {
    let gk = &law.gk;
    gk.advance_lane::<L, K>(&mut st.kn, st.f_n, t.df_n, g.inv_scale);
    st.f_n = t.f_n;
    if SHEAR {
        let inv_s = g.inv_scale * L::splat(law.inv_shear_ratio);
        for q in 0..3 {
            let mut ks = st.shear_kelvin(q);
            gk.advance_lane::<L, K>(&mut ks, st.fs[q], t.df_s[q], inv_s);
            for i in 0..K {
                st.ks[i][q] = ks[i];
            }
            st.fs[q] = t.f_s[q];
        }
    }
}

/// Past a crack (SPEC §5.4, the frictional law's open branch): the `open`
/// broken lanes carry nothing and keep no history — their forces and
/// Kelvin histories to +0, as `ContactState::clear` leaves them, so the
/// forces built from them have the scalar reference's bits (`n·0 + 0`).
#[inline(always)]
pub fn clear_open<L: Lane, const SHEAR: bool, const K: usize>(
    st: &mut LaneState<L, K>,
    open: L::M,
) {
    let zero = L::splat(0.0);
    st.f_n = L::select(open, zero, st.f_n);
    for i in 0..K {
        st.kn[i] = L::select(open, zero, st.kn[i]);
    }
    if SHEAR {
        for q in 0..3 {
            st.fs[q] = L::select(open, zero, st.fs[q]);
            for i in 0..K {
                st.ks[i][q] = L::select(open, zero, st.ks[i][q]);
            }
        }
    }
}
