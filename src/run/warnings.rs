//! The warnings a scene deserves before it runs, shown by `gkdem check`
//! and kept in `summary.json`.

use crate::law::Scheme;
use crate::scene::Scene;

/// Warnings a scene deserves before it runs (SPEC §4: the paper scheme at
/// Δt/τ_i ≥ 1 drops the Kelvin unit's compliance).
pub fn scene_warnings(scene: &Scene) -> Vec<String> {
    // Values outside their plausible range that the scene allows.
    let mut w = scene.out_of_range.clone();
    let types = [
        ("mastic_mastic", &scene.contacts.mastic_mastic),
        ("aggregate_mastic", &scene.contacts.aggregate_mastic),
        ("aggregate_aggregate", &scene.contacts.aggregate_aggregate),
    ];
    for (name, m) in types {
        let Some(m) = m else { continue };
        if m.scheme != Scheme::Paper {
            continue;
        }
        for (i, ratio) in m.gk.stiff_units(scene.dt, 1.0) {
            w.push(format!(
                "contacts.{name}.kelvin[{i}]: Δt/τ = {ratio:.3} ≥ 1 with the paper scheme: the unit's compliance \
                 is lost (stress errors of several % seen at Δt/τ = 10–100); use scheme = \"exact\" or a smaller Δt"
            ));
        }
    }
    w
}
