//! One contact of the contact pass, the scalar reference (SPEC §2, §4–5):
//! the normal and increments from the particles, the shear history
//! rotated, the law stepped, and [`ContactOut`], what the contact hands to
//! the particle gather. The CPU stepper runs it on contacts the SIMD
//! blocks do not take, and the blocks (`super::lanes`) repeat exactly this
//! arithmetic on eight lanes.

use super::model::Model;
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

/// The scalar reference of one contact `c`: the normal and increments from
/// the particles, the shear history rotated, the law stepped, and the
/// force on `i` (and the torques) written to `o`. The SIMD blocks
/// (`super::lanes`) repeat exactly this arithmetic.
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
    let dt = m.dt;
    let [i, j] = m.pair[c];
    let (i, j) = (i as usize, j as usize);
    let d = sub(x[j], x[i]);
    let dist2 = dot(d, d);
    let dist = dist2.sqrt();
    let inv = 1.0 / dist;
    let n = [d[0] * inv, d[1] * inv, d[2] * inv];
    let mut vrel = sub(v[j], v[i]);
    let (mut a_i, mut a_j) = (0.0, 0.0);
    if ROT {
        // Contact point on the radical plane (SPEC §2).
        let (ri, rj) = (m.radius[i], m.radius[j]);
        a_i = (dist2 + ri * ri - rj * rj) * 0.5 * inv;
        a_j = dist - a_i;
        let wi = cross(w[i], n);
        let wj = cross(w[j], n);
        for q in 0..3 {
            vrel[q] += -a_j * wj[q] - a_i * wi[q];
        }
    }
    let vn = dot(vrel, n);
    let law = m.law(c);
    // The law's shear and Kelvin count as constants: unrolled GK loops.
    // (A scene may mix laws with and without shear.)
    let g = &m.geom[c];
    match (SHEAR && law.has_shear(), law.gk.n_kelvin) {
        (true, 0) => contact_law::<true, 0>(law, g, st, n, vrel, vn, dt),
        (true, 1) => contact_law::<true, 1>(law, g, st, n, vrel, vn, dt),
        (true, 2) => contact_law::<true, 2>(law, g, st, n, vrel, vn, dt),
        (true, 3) => contact_law::<true, 3>(law, g, st, n, vrel, vn, dt),
        (true, _) => contact_law::<true, 4>(law, g, st, n, vrel, vn, dt),
        (false, 0) => contact_law::<false, 0>(law, g, st, n, vrel, vn, dt),
        (false, 1) => contact_law::<false, 1>(law, g, st, n, vrel, vn, dt),
        (false, 2) => contact_law::<false, 2>(law, g, st, n, vrel, vn, dt),
        (false, 3) => contact_law::<false, 3>(law, g, st, n, vrel, vn, dt),
        (false, _) => contact_law::<false, 4>(law, g, st, n, vrel, vn, dt),
    }
    let f_n = st.normal.force[0];
    let mut f = [n[0] * f_n, n[1] * f_n, n[2] * f_n];
    if SHEAR {
        let fs = st.shear.force;
        f = [f[0] + fs[0], f[1] + fs[1], f[2] + fs[2]];
    }
    o.force = f;
    o.arm_i = a_i;
    if ROT {
        o.n_cross_f = cross(n, f);
        o.arm_j = a_j;
    }
}

/// Rotate the shear history, then step the law with this step's increments.
#[inline(always)]
fn contact_law<const SHEAR: bool, const K: usize>(
    law: &crate::law::ContactLaw,
    geom: &crate::law::ContactGeometry,
    st: &mut ContactState,
    n: [f64; 3],
    vrel: [f64; 3],
    vn: f64,
    dt: f64,
) {
    let mut inc = ContactIncrement {
        normal: vn * dt,
        shear: [0.0; 3],
    };
    if SHEAR {
        inc.shear = [
            (vrel[0] - vn * n[0]) * dt,
            (vrel[1] - vn * n[1]) * dt,
            (vrel[2] - vn * n[2]) * dt,
        ];
        st.rotate_shear(n, K);
    }
    step_contact_with::<SHEAR, K>(law, geom, st, &inc);
}
