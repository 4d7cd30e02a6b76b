//! One contact step: the GK (or elastic) force law in the normal and shear
//! directions, with the damage law of the contact type and the broken state
//! (SPEC §4–5).
//!
//! Every law of the paper is a GK model plus a damage rule: an elastic law
//! (BRM, BRM-NT, BSM, wall) is a GK model with no dashpot and no Kelvin
//! units, so one code path serves all, and the WGSL port mirrors it.
//!
//! One hop to each law, each with its WGSL twin beside it: the GK history
//! in [`super::gk`] (`gk.wgsl`), the brittle criterion in
//! [`super::brittle`] (`brittle.wgsl`), the softening in
//! [`super::bilinear`] (`bilinear.wgsl`), the intact step on lanes in
//! [`super::intact`] and the scalar step with the break and the frictional
//! law in [`super::step`]; this file's state, rotation, caps and break are
//! `contact.wgsl`, the law table [`super::table`] is `table.wgsl`.

use super::lane::{self, Lane, Mask};
use super::{FractureEnergy, GkCoefficients, GkHistory, Strength, MAX_KELVIN};

/// Which contact model of the paper a law is (for reports and dispatch).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LawKind {
    /// Viscoelastic GK, no damage.
    Gk,
    /// GK with brittle failure (§3.2.1).
    GkBrittle,
    /// GK with bilinear softening (§3.2.2).
    GkBilinear,
    /// Linear elastic, never breaks.
    Elastic,
    /// Linear elastic with brittle failure (aggregate–aggregate, §5.2.2).
    Brm,
    /// Linear elastic without cohesion: compression and friction only.
    BrmNt,
    /// Linear elastic with bilinear softening.
    Bsm,
    /// Glued wall contact: normal spring only, carries tension, never breaks.
    Wall,
}

impl LawKind {
    /// The scene-file name of the law.
    pub fn name(self) -> &'static str {
        match self {
            LawKind::Gk => "gk",
            LawKind::GkBrittle => "gk_brittle",
            LawKind::GkBilinear => "gk_bilinear",
            LawKind::Elastic => "elastic",
            LawKind::Brm => "brm",
            LawKind::BrmNt => "brm_nt",
            LawKind::Bsm => "bsm",
            LawKind::Wall => "wall",
        }
    }

    /// Whether the law is a GK (viscoelastic) one, whose parameters a
    /// material and a temperature can give.
    pub fn is_viscoelastic(self) -> bool {
        matches!(self, LawKind::Gk | LawKind::GkBrittle | LawKind::GkBilinear)
    }
}

/// The damage rule of a law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Damage {
    /// Never damages (GK, elastic, wall).
    None,
    /// Breaks at the strength (§5.1).
    Brittle(Strength),
    /// Bilinear softening (§5.2); `k_d` is the Maxwell (or elastic) spring.
    Bilinear(Strength, FractureEnergy),
    /// No cohesion at all: behaves as a broken contact from the start (with
    /// the law's `friction`), but is not damage-capable (BRM-NT).
    NoCohesion,
}

/// A contact law with its per-material coefficients (made once on the host).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactLaw {
    /// Which model this is.
    pub kind: LawKind,
    /// GK step coefficients in specific form; shared by both directions
    /// because shear stiffness and viscosity are both α × normal (τ_i alike).
    pub gk: GkCoefficients,
    /// Shear-to-normal stiffness ratio α; 0 disables shear.
    pub shear_ratio: f64,
    /// The damage rule.
    pub damage: Damage,
    /// Friction coefficient of the broken (or cohesionless) state.
    pub friction: f64,
    /// `1/α` (0 without shear), kept so the step divides nothing by α.
    pub inv_shear_ratio: f64,
}

impl ContactLaw {
    /// Whether the law has a shear direction.
    pub fn has_shear(&self) -> bool {
        self.shear_ratio > 0.0
    }

    /// The strength of a law that can break or soften.
    pub fn strength(&self) -> Option<Strength> {
        match self.damage {
            Damage::Brittle(s) | Damage::Bilinear(s, _) => Some(s),
            Damage::None | Damage::NoCohesion => None,
        }
    }

    /// Whether a contact of this law counts in the damage measures (SPEC §6).
    pub fn damage_capable(&self) -> bool {
        matches!(self.damage, Damage::Brittle(_) | Damage::Bilinear(..))
    }
}

/// Per-contact geometry the law needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactGeometry {
    /// Stiffness scale s, m: κ = E·s (eq. 20: `δ·A_c/L`; eq. 19: `2·A_c/L`;
    /// walls: `A_face/r_p`).
    pub scale: f64,
    /// Contact area A_c, m².
    pub area: f64,
    /// `1/s`, 1/m (the history update divides by the scale every step).
    pub inv_scale: f64,
}

impl ContactGeometry {
    /// The geometry of a contact of stiffness scale `scale` (m) and area `area` (m²).
    pub fn new(scale: f64, area: f64) -> Self {
        Self {
            scale,
            area,
            inv_scale: 1.0 / scale,
        }
    }
}

/// Displacement increments of one step at the contact point, m.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ContactIncrement {
    /// Normal increment, positive = opening.
    pub normal: f64,
    /// Shear increment vector, in the contact plane.
    pub shear: [f64; 3],
}

/// The state of one contact (all laws).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ContactState {
    /// Normal force and Kelvin displacements.
    pub normal: GkHistory<1>,
    /// Shear force and Kelvin displacement vectors.
    pub shear: GkHistory<3>,
    /// Opening since creation `u_n`, m (positive = tension).
    pub opening: f64,
    /// Shear displacement since creation, m (rotated with the contact plane).
    pub shear_displacement: [f64; 3],
    /// Largest opening reached, m.
    pub max_opening: f64,
    /// Largest |shear displacement| reached, m.
    pub max_shear: f64,
    /// Damage D in [0, 1] (brittle: 0 or 1).
    pub damage: f64,
    /// Broken (D = 1, or a brittle failure).
    pub broken: bool,
}

/// Number of f64 words of a serialised [`ContactState`].
pub const CONTACT_STATE_WORDS: usize = 28;

impl ContactState {
    /// The state as f64 words (checkpoints): exact, fixed order.
    pub fn to_words(&self) -> [f64; CONTACT_STATE_WORDS] {
        let mut w = [0.0; CONTACT_STATE_WORDS];
        w[0] = self.normal.force[0];
        for i in 0..MAX_KELVIN {
            w[1 + i] = self.normal.kelvin[i][0];
        }
        w[5..8].copy_from_slice(&self.shear.force);
        for i in 0..MAX_KELVIN {
            w[8 + 3 * i..11 + 3 * i].copy_from_slice(&self.shear.kelvin[i]);
        }
        w[20] = self.opening;
        w[21..24].copy_from_slice(&self.shear_displacement);
        w[24] = self.max_opening;
        w[25] = self.max_shear;
        w[26] = self.damage;
        w[27] = if self.broken { 1.0 } else { 0.0 };
        w
    }

    /// The inverse of [`Self::to_words`].
    pub fn from_words(w: &[f64; CONTACT_STATE_WORDS]) -> Self {
        let mut s = Self::default();
        s.normal.force[0] = w[0];
        for i in 0..MAX_KELVIN {
            s.normal.kelvin[i][0] = w[1 + i];
        }
        s.shear.force.copy_from_slice(&w[5..8]);
        for i in 0..MAX_KELVIN {
            s.shear.kelvin[i].copy_from_slice(&w[8 + 3 * i..11 + 3 * i]);
        }
        s.opening = w[20];
        s.shear_displacement.copy_from_slice(&w[21..24]);
        s.max_opening = w[24];
        s.max_shear = w[25];
        s.damage = w[26];
        s.broken = w[27] != 0.0;
        s
    }

    /// Normal force, N (positive in tension).
    pub fn normal_force(&self) -> f64 {
        self.normal.force[0]
    }
    /// Shear force vector, N.
    pub fn shear_force(&self) -> [f64; 3] {
        self.shear.force
    }
}

/// What happened in a step, for the caller's bookkeeping.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepEvent {
    /// Nothing notable.
    None,
    /// The contact broke in this step.
    Broke,
}

#[inline(always)]
pub(super) fn add3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// Rotate a shear vector into the plane with unit normal `n`: remove the
/// component along `n` and restore the magnitude (SPEC §2).
#[inline(always)]
pub fn rotate_into_plane(v: [f64; 3], n: [f64; 3]) -> [f64; 3] {
    let mut a = v;
    if !rotate_by_series(&mut a, &n) {
        return a;
    }
    // The plane turned by more than ~1e-3 rad (or NaN): the exact rescale.
    let dot = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
    let p = [v[0] - dot * n[0], v[1] - dot * n[1], v[2] - dot * n[2]];
    let len2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    let plen2 = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
    if plen2 == 0.0 {
        return [0.0; 3];
    }
    let s = (len2 / plen2).sqrt();
    [p[0] * s, p[1] * s, p[2] * s]
}

/// [`rotate_into_plane`] on lanes, where the plane turned by a small angle:
/// `a − (a·n)n` rescaled by `|a|/|p| = 1/sqrt(1 − ε)`, ε = (a·n)²/|a|². A
/// step turns the normal by a tiny angle, so ε ~ 1e-12: the series
/// `1 + ε/2 + 3ε²/8` is then exact to rounding (next term 5ε³/16 < 4e-19
/// at the 1e-6 cut), with no square root. A zero vector stays as it is.
/// Returns the lanes that need the exact rescale instead (ε ≥ 1e-6, or
/// NaN); their `a` is not the rotation.
#[inline(always)]
pub fn rotate_by_series<L: Lane>(a: &mut [L; 3], n: &[L; 3]) -> L::M {
    let c = L::splat;
    let len2 = lane::norm2(a);
    let d = lane::dot(a, n);
    let eps = d * d / len2;
    let exact = len2.ne(c(0.0)) & !eps.lt(c(1e-6));
    let s = c(1.0) + eps * (c(0.5) + c(0.375) * eps);
    let zero_len = len2.eq(c(0.0));
    for q in 0..3 {
        a[q] = L::select(zero_len, a[q], (a[q] - d * n[q]) * s);
    }
    exact
}

impl ContactState {
    /// Rotate every shear history vector into the current contact plane.
    #[inline(always)]
    pub fn rotate_shear(&mut self, n: [f64; 3], n_kelvin: usize) {
        self.shear.force = rotate_into_plane(self.shear.force, n);
        for i in 0..n_kelvin {
            self.shear.kelvin[i] = rotate_into_plane(self.shear.kelvin[i], n);
        }
        self.shear_displacement = rotate_into_plane(self.shear_displacement, n);
    }
}

/// `1/s_s` of a contact, 1/m, from the stored inverses (no division).
#[inline(always)]
pub(super) fn inv_shear_scale(law: &ContactLaw, geom: &ContactGeometry) -> f64 {
    geom.inv_scale * law.inv_shear_ratio
}

/// Normal and shear stiffness scales of a contact, m.
#[inline(always)]
pub(super) fn scales(law: &ContactLaw, geom: &ContactGeometry) -> (f64, f64) {
    (geom.scale, geom.scale * law.shear_ratio)
}

/// The shear increment that keeps `|F_s + ΔF_s| ≤ limit` (eq. 17: scale the
/// trial vector to the limit).
#[inline(always)]
pub(super) fn capped_shear_increment(f_s: [f64; 3], df_s: [f64; 3], limit: f64) -> [f64; 3] {
    let mut df = df_s;
    let mut trial = add3(f_s, df_s);
    let len2 = lane::norm2(&trial);
    cap_shear::<f64>(&f_s, &mut df, &mut trial, len2, limit);
    df
}

/// [`capped_shear_increment`] on lanes: `df_s` and the trial force
/// `trial = f_s + df_s` (of squared length `trial_len2`) scaled back where
/// `|trial| > limit`, both updated in place. Squares are compared: the
/// square root only where the cap acts.
#[inline(always)]
pub(super) fn cap_shear<L: Lane>(
    f_s: &[L; 3],
    df_s: &mut [L; 3],
    trial: &mut [L; 3],
    trial_len2: L,
    limit: L,
) {
    let over = trial_len2.gt(limit * limit);
    if !over.any() {
        return;
    }
    let zero = L::splat(0.0);
    let len = trial_len2.sqrt();
    let k = L::select(len.gt(zero), limit / len, zero);
    for q in 0..3 {
        let capped = trial[q] * k - f_s[q];
        df_s[q] = L::select(over, capped, df_s[q]);
        trial[q] = L::select(over, f_s[q] + df_s[q], trial[q]);
    }
}

/// The step in which a contact breaks. In tension it lets go at once (forces
/// and history zero). Decision: a contact that breaks while closed and in
/// compression (a shear failure) keeps its compressive normal law and
/// becomes frictional, as the paper says ("under compression … pure
/// friction"); SPEC §5.4 governs every later step.
#[inline(always)]
pub(super) fn on_break<const SHEAR: bool, const K: usize>(
    law: &ContactLaw,
    geom: &ContactGeometry,
    st: &mut ContactState,
    df_n: f64,
    df_s: [f64; 3],
) {
    let f_n = st.normal.force[0] + df_n;
    if st.opening < 0.0 && f_n < 0.0 {
        law.gk
            .commit_k::<_, K>(&mut st.normal, geom.inv_scale, [df_n]);
        if SHEAR {
            let df = capped_shear_increment(st.shear.force, df_s, law.friction * f_n.abs());
            law.gk
                .commit_k::<_, K>(&mut st.shear, inv_shear_scale(law, geom), df);
        }
    } else {
        st.normal.clear();
        st.shear.clear();
    }
}

/// The per-contact geometry the law reads, on lanes ([`super::ContactGeometry`]).
#[derive(Clone, Copy)]
pub struct LaneGeometry<L> {
    /// Stiffness scale s, m.
    pub scale: L,
    /// Contact area A_c, m².
    pub area: L,
    /// `1/s`, 1/m.
    pub inv_scale: L,
}

/// A contact's state on lanes, sized to the law's `K` Kelvin units
/// ([`ContactState`] without `broken`, which the caller keeps as a mask).
#[derive(Clone, Copy)]
pub struct LaneState<L, const K: usize> {
    /// Normal force, N (tension positive).
    pub f_n: L,
    /// Normal Kelvin displacements, m.
    pub kn: [L; K],
    /// Shear force, N.
    pub fs: [L; 3],
    /// Shear Kelvin displacement vectors, m.
    pub ks: [[L; 3]; K],
    /// Opening since creation, m.
    pub opening: L,
    /// Shear displacement since creation, m.
    pub sd: [L; 3],
    /// Largest opening reached, m.
    pub max_opening: L,
    /// Largest |shear displacement| reached, m.
    pub max_shear: L,
    /// Damage D.
    pub damage: L,
}

/// What the damage rule made of this step's trial increments.
#[derive(Clone, Copy)]
pub struct Trial<L: Lane> {
    /// Normal force increment to commit, N (capped where the law caps it).
    pub df_n: L,
    /// The normal force after the step, `F_n + ΔF_n`, N.
    pub f_n: L,
    /// Shear force increment to commit, N.
    pub df_s: [L; 3],
    /// The shear force after the step, `F_s + ΔF_s`, N.
    pub f_s: [L; 3],
    /// Lanes whose contact breaks this step (the brittle strength reached,
    /// the softening damage reaching 1): their increments are not committed
    /// but handed to the break.
    pub event: L::M,
}

impl<L: Lane, const K: usize> LaneState<L, K> {
    /// Component `q` of every shear Kelvin displacement, m.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    pub fn shear_kelvin(&self, q: usize) -> [L; K] {
        let mut u = [L::splat(0.0); K];
        for i in 0..K {
            u[i] = self.ks[i][q];
        }
        u
    }
}

impl<const K: usize> LaneState<f64, K> {
    /// The one-lane state of a contact.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    pub fn of(st: &ContactState) -> Self {
        let mut ks = [[0.0; 3]; K];
        ks.copy_from_slice(&st.shear.kelvin[..K]);
        Self {
            f_n: st.normal.force[0],
            kn: st.normal.component::<K>(0),
            fs: st.shear.force,
            ks,
            opening: st.opening,
            sd: st.shear_displacement,
            max_opening: st.max_opening,
            max_shear: st.max_shear,
            damage: st.damage,
        }
    }

    /// Write the lane back into `st` (`broken` untouched).
    #[inline(always)]
    pub fn store(&self, st: &mut ContactState) {
        st.normal.force[0] = self.f_n;
        for i in 0..K {
            st.normal.kelvin[i][0] = self.kn[i];
            st.shear.kelvin[i] = self.ks[i];
        }
        st.shear.force = self.fs;
        st.opening = self.opening;
        st.shear_displacement = self.sd;
        st.max_opening = self.max_opening;
        st.max_shear = self.max_shear;
        st.damage = self.damage;
    }
}
