//! GK-Brittle and BRM failure criterion (SPEC §5.1, paper eqs. 4–5), on
//! lanes ([`super::lane`]): the scalar step and the SIMD blocks both call
//! it through [`super::intact::apply_damage_rule`]. WGSL twin:
//! `brittle.wgsl` beside this file (`breaks`, `brittle_step`).

use super::lane::Lane;

use super::Strength;

/// Whether trial forces break a brittle contact of area `area` (m²):
/// `F_n ≥ σ_t·A_c` (tension positive), or `|F_s| ≥ max(0, τ·A_c − μ·F_n)`.
/// Compression raises the shear strength, tension lowers it; compression
/// alone never breaks a contact.
#[inline(always)]
pub fn breaks<L: Lane>(
    strength: &Strength,
    area: L,
    normal_force: L,
    shear_force_norm: L,
    shear: bool,
) -> L::M {
    let tension = normal_force.ge(L::splat(strength.tensile) * area);
    if !shear {
        return tension;
    }
    let limit = strength.shear_limit::<L>(area, L::splat(1.0), normal_force);
    tension | shear_force_norm.ge(limit)
}
