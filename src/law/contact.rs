//! One contact step: the GK (or elastic) force law in the normal and shear
//! directions, with the damage law of the contact type and the broken state
//! (SPEC §4–5).
//!
//! Every law of the paper is a GK model plus a damage rule: an elastic law
//! (BRM, BRM-NT, BSM, wall) is a GK model with no dashpot and no Kelvin
//! units, so one code path serves all, and the WGSL port mirrors it.
//!
//! One hop to each law: the GK history in [`super::gk`]
//! (`shaders/law/gk.wgsl`), the brittle step in [`super::brittle`]
//! (`shaders/law/brittle.wgsl`), the bilinear step in [`super::bilinear`]
//! (`shaders/law/bilinear.wgsl`); this file's dispatch, commit, break and
//! friction are `shaders/law/contact.wgsl`.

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
pub(super) fn norm3(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

#[inline(always)]
pub(super) fn add3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// Rotate a shear vector into the plane with unit normal `n`: remove the
/// component along `n` and restore the magnitude (SPEC §2).
#[inline(always)]
pub fn rotate_into_plane(v: [f64; 3], n: [f64; 3]) -> [f64; 3] {
    let len2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    if len2 == 0.0 {
        return v;
    }
    let dot = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
    let p = [v[0] - dot * n[0], v[1] - dot * n[1], v[2] - dot * n[2]];
    // |v|/|p| = 1/sqrt(1 − ε) with ε = dot²/|v|². A step turns the normal by
    // a tiny angle, so ε ~ 1e-12: the series 1 + ε/2 + 3ε²/8 is then exact
    // to rounding (next term 5ε³/16 < 4e-19 at the 1e-6 cut), with no
    // square root.
    let eps = dot * dot / len2;
    let s = if eps < 1e-6 {
        1.0 + eps * (0.5 + 0.375 * eps)
    } else {
        let plen2 = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
        if plen2 == 0.0 {
            return [0.0; 3];
        }
        (len2 / plen2).sqrt()
    };
    [p[0] * s, p[1] * s, p[2] * s]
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

/// Advance both directions' histories with the applied increments.
#[inline(always)]
pub(super) fn commit<const SHEAR: bool, const K: usize>(
    law: &ContactLaw,
    geom: &ContactGeometry,
    st: &mut ContactState,
    df_n: f64,
    df_s: [f64; 3],
) {
    law.gk
        .commit_k::<_, K>(&mut st.normal, geom.inv_scale, [df_n]);
    if SHEAR {
        law.gk
            .commit_k::<_, K>(&mut st.shear, inv_shear_scale(law, geom), df_s);
    }
}

/// The shear increment that keeps `|F_s + ΔF_s| ≤ limit` (eq. 17: scale the
/// trial vector to the limit).
#[inline(always)]
pub(super) fn capped_shear_increment(f_s: [f64; 3], df_s: [f64; 3], limit: f64) -> [f64; 3] {
    let trial = add3(f_s, df_s);
    let len2 = trial[0] * trial[0] + trial[1] * trial[1] + trial[2] * trial[2];
    // Compare squares: the square root only when the cap acts.
    if len2 > limit * limit {
        let len = len2.sqrt();
        let k = if len > 0.0 { limit / len } else { 0.0 };
        [
            trial[0] * k - f_s[0],
            trial[1] * k - f_s[1],
            trial[2] * k - f_s[2],
        ]
    } else {
        df_s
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
