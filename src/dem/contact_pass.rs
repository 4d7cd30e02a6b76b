//! One contact of the contact pass, the scalar reference (SPEC §2, §4–5):
//! the normal and increments from the particles, the shear history
//! rotated, the law stepped, and [`ContactOut`], what the contact hands to
//! the particle gather. The CPU stepper runs it on contacts the SIMD
//! blocks do not take, and the blocks (`super::lanes`) repeat exactly this
//! arithmetic on eight lanes.

use super::model::Model;
use crate::law::lane::{self, Lane};
use crate::law::{step_contact_with, ContactIncrement, ContactState};

/// What a contact hands to the gather: the force on `i` (`j` gets minus
/// it), and with rotation `n × F` and the distances from the centres to
/// the contact point. The torques are `arm_i·(n × F)` on i and
/// `arm_j·(n × F)` on j (only the shear part has a moment about the
/// centres). One cache line: the gather of a contact touches one line.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(64))]
pub struct ContactOut {
    /// Force on particle i, N.
    pub force: [f64; 3],
    /// Distance from i's centre to the contact point along n, m.
    pub arm_i: f64,
    /// `n × F`, N (rotation only).
    pub n_cross_f: [f64; 3],
    /// Distance from j's centre to the contact point, m (rotation only).
    pub arm_j: f64,
}

#[inline(always)]
pub(super) fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline(always)]
pub(super) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline(always)]
pub(super) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

impl ContactOut {
    /// `force` and `arm_i`: the row's first four words.
    #[inline(always)]
    pub(super) fn force_and_arm_i(&self) -> &[f64; 4] {
        &self.words()[0]
    }

    /// `n_cross_f` and `arm_j`: the row's last four words.
    #[inline(always)]
    pub(super) fn n_cross_f_and_arm_j(&self) -> &[f64; 4] {
        &self.words()[1]
    }

    /// `arm_i` (side 0) or `arm_j` (side 1), read without a branch.
    #[inline(always)]
    pub(super) fn arm(&self, side: usize) -> f64 {
        self.words()[side & 1][3]
    }

    /// The row as two halves of four words.
    #[inline(always)]
    fn words(&self) -> &[[f64; 4]; 2] {
        // SAFETY: `ContactOut` is `repr(C)`, eight f64 and no padding (the
        // assertion below), so it is two `[f64; 4]` with a stricter
        // alignment.
        unsafe { &*(self as *const ContactOut).cast::<[[f64; 4]; 2]>() }
    }
}

const _: () = assert!(std::mem::size_of::<ContactOut>() == 64);

/// A contact's frame this step, on lanes: the unit normal, the distances
/// from the centres to the contact point and the displacement increments.
#[derive(Clone, Copy)]
pub(super) struct Frame<L> {
    /// Unit normal from i to j.
    pub n: [L; 3],
    /// Distance from i's centre to the contact point along n, m (rotation only).
    pub a_i: L,
    /// Distance from j's centre to the contact point, m (rotation only).
    pub a_j: L,
    /// Normal increment, m (positive = opening).
    pub inc_n: L,
    /// Shear increment, m (zero without shear).
    pub inc_s: [L; 3],
}

/// The frame of a contact from `d = x_j − x_i`, `v_j − v_i`, the angular
/// velocities and radii (rotation only) and Δt (SPEC §2): the contact
/// point on the radical plane, the relative velocity there, its normal and
/// shear parts times Δt. Written once for the scalar reference and the
/// SIMD blocks.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn frame<L: Lane, const SHEAR: bool, const ROT: bool>(
    d: &[L; 3],
    vrel: &[L; 3],
    w_i: &[L; 3],
    w_j: &[L; 3],
    r_i: L,
    r_j: L,
    dt: L,
) -> Frame<L> {
    let zero = L::splat(0.0);
    let dist2 = lane::norm2(d);
    let dist = dist2.sqrt();
    let inv = L::splat(1.0) / dist;
    let n = [d[0] * inv, d[1] * inv, d[2] * inv];
    let mut vrel = *vrel;
    let (mut a_i, mut a_j) = (zero, zero);
    if ROT {
        a_i = (dist2 + r_i * r_i - r_j * r_j) * L::splat(0.5) * inv;
        a_j = dist - a_i;
        let ci = lane::cross(w_i, &n);
        let cj = lane::cross(w_j, &n);
        for q in 0..3 {
            vrel[q] = vrel[q] + (a_j.neg() * cj[q] - a_i * ci[q]);
        }
    }
    let vn = lane::dot(&vrel, &n);
    let mut inc_s = [zero; 3];
    if SHEAR {
        for q in 0..3 {
            inc_s[q] = (vrel[q] - vn * n[q]) * dt;
        }
    }
    Frame {
        n,
        a_i,
        a_j,
        inc_n: vn * dt,
        inc_s,
    }
}

/// The force on i, `F_n·n + F_s`, N.
#[inline(always)]
pub(super) fn contact_force<L: Lane, const SHEAR: bool>(
    n: &[L; 3],
    f_n: L,
    f_s: &[L; 3],
) -> [L; 3] {
    let mut f = [n[0] * f_n, n[1] * f_n, n[2] * f_n];
    if SHEAR {
        for q in 0..3 {
            f[q] = f[q] + f_s[q];
        }
    }
    f
}

/// The scalar reference of one contact `c`: the normal and increments from
/// the particles, the shear history rotated, the law stepped, and the
/// force on `i` (and the torques) written to `o`. The SIMD blocks
/// (`super::lanes`) run the same [`frame`], law and [`contact_force`] on
/// eight lanes.
#[inline(always)]
#[allow(clippy::too_many_arguments)] // the pass's slices, as the WGSL bindings
pub(super) fn scalar_contact<const SHEAR: bool, const ROT: bool>(
    m: &Model,
    x: &[[f64; 3]],
    v: &[[f64; 3]],
    w: &[[f64; 3]],
    st: &mut ContactState,
    o: &mut ContactOut,
    c: usize,
) {
    let [i, j] = m.pair[c];
    let (i, j) = (i as usize, j as usize);
    let d = sub(x[j], x[i]);
    let vrel = sub(v[j], v[i]);
    let (w_i, w_j, r_i, r_j) = if ROT {
        (w[i], w[j], m.radius[i], m.radius[j])
    } else {
        ([0.0; 3], [0.0; 3], 0.0, 0.0)
    };
    let fr = frame::<f64, SHEAR, ROT>(&d, &vrel, &w_i, &w_j, r_i, r_j, m.dt);
    let law = m.law(c);
    // The law's shear and Kelvin count as constants: unrolled GK loops.
    // (A scene may mix laws with and without shear.)
    let g = &m.geom[c];
    match (SHEAR && law.has_shear(), law.gk.n_kelvin) {
        (true, 0) => contact_law::<true, 0>(law, g, st, &fr),
        (true, 1) => contact_law::<true, 1>(law, g, st, &fr),
        (true, 2) => contact_law::<true, 2>(law, g, st, &fr),
        (true, 3) => contact_law::<true, 3>(law, g, st, &fr),
        (true, _) => contact_law::<true, 4>(law, g, st, &fr),
        (false, 0) => contact_law::<false, 0>(law, g, st, &fr),
        (false, 1) => contact_law::<false, 1>(law, g, st, &fr),
        (false, 2) => contact_law::<false, 2>(law, g, st, &fr),
        (false, 3) => contact_law::<false, 3>(law, g, st, &fr),
        (false, _) => contact_law::<false, 4>(law, g, st, &fr),
    }
    let f = contact_force::<f64, SHEAR>(&fr.n, st.normal.force[0], &st.shear.force);
    o.force = f;
    o.arm_i = fr.a_i;
    if ROT {
        o.n_cross_f = cross(fr.n, f);
        o.arm_j = fr.a_j;
    }
}

/// Rotate the shear history, then step the law with this step's increments.
#[inline(always)]
fn contact_law<const SHEAR: bool, const K: usize>(
    law: &crate::law::ContactLaw,
    geom: &crate::law::ContactGeometry,
    st: &mut ContactState,
    fr: &Frame<f64>,
) {
    let mut inc = ContactIncrement {
        normal: fr.inc_n,
        shear: [0.0; 3],
    };
    if SHEAR {
        inc.shear = fr.inc_s;
        st.rotate_shear(fr.n, K);
    }
    step_contact_with::<SHEAR, K>(law, geom, st, &inc);
}
