//! Contact laws as pure functions on plain structs: the physics source of truth
//! for the CPU stepper and the WGSL port (SPEC §4–5). No allocation, no heap.

mod bilinear;
mod brittle;
mod contact;
mod gk;
mod step;

pub use bilinear::{softening_damage, SofteningBranch};
pub use brittle::breaks;
pub use contact::{
    rotate_into_plane, ContactGeometry, ContactIncrement, ContactLaw, ContactState, Damage,
    LawKind, StepEvent, CONTACT_STATE_WORDS,
};
pub use gk::{GkCoefficients, GkHistory, GkParameters, KelvinUnit, Scheme, MAX_KELVIN};
pub use step::{step as step_contact, step_with as step_contact_with};

/// Contact strengths (SPEC §5): stresses in Pa, friction dimensionless.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Strength {
    /// Maximum contact tensile stress σ_t, Pa.
    pub tensile: f64,
    /// Maximum contact cohesion stress τ, Pa.
    pub cohesion: f64,
    /// Friction coefficient μ.
    pub friction: f64,
}

impl Strength {
    /// `F_s^max = max(0, (1 − D)·τ·A_c − μ·F_n)` with `F_n` tension-positive;
    /// `intact` = 1 − D.
    #[inline(always)]
    pub fn shear_strength(&self, area: f64, intact: f64, normal_force: f64) -> f64 {
        (intact * self.cohesion * area - self.friction * normal_force).max(0.0)
    }
}

/// Fracture energies of the bilinear softening, N/m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FractureEnergy {
    /// Mode I (normal), G_I.
    pub mode_i: f64,
    /// Mode II (shear), G_II.
    pub mode_ii: f64,
}
