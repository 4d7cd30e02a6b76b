//! GK-Brittle and BRM failure criterion (SPEC §5.1, paper eqs. 4–5).

use super::Strength;

/// Whether trial forces break a brittle contact of area `area` (m²):
/// `F_n ≥ σ_t·A_c` (tension positive), or `|F_s| ≥ max(0, τ·A_c − μ·F_n)`.
/// Compression raises the shear strength, tension lowers it; compression
/// alone never breaks a contact.
#[inline(always)]
pub fn breaks(
    strength: &Strength,
    area: f64,
    normal_force: f64,
    shear_force_norm: f64,
    shear: bool,
) -> bool {
    if normal_force >= strength.tensile * area {
        return true;
    }
    shear && shear_force_norm >= strength.shear_strength(area, 1.0, normal_force)
}
