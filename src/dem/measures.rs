//! What a run needs of a state at every sample and watchdog check, in a
//! few hundred bytes: the damage tallies (SPEC §6, Table 10), the kinetic
//! and stored energy, the top plate's pull, the largest force-to-strength
//! ratio and a finiteness probe. The CPU computes them here from the state;
//! the GPU path reduces the same sums on the device (shaders/measures.wgsl),
//! so a run reads back the whole state only for snapshots, checkpoints and
//! its end (issue 11, item 2).

use serde::{Deserialize, Serialize};

use super::model::Model;
use super::state::{elastic_energy, kinetic_energy, wall_forces, State};
use super::DamageMeasures;

/// The measures of one state.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Measures {
    /// Steps done (the state's `step`).
    pub step: u64,
    /// The damage tallies by contact type, whole specimen and notch zone.
    pub damage: DamageMeasures,
    /// Kinetic energy with the half-step velocities, J.
    pub kinetic_energy: f64,
    /// A lower bound of the energy stored in contacts and wall springs, J
    /// ([`super::state::elastic_energy`]).
    pub stored_energy: f64,
    /// The top plate's pull on the specimen at the state's positions, N.
    pub top_force: f64,
    /// The largest `|F| / (max(σ_t, τ)·A_c)` over the contacts whose law
    /// has a strength (0 if none).
    pub max_strength_ratio: f64,
    /// Σ of the magnitudes of every displacement, velocity and angular
    /// velocity component, every normal force and every shear force's
    /// length (the GPU stores F_s in a basis of its own, and the length is
    /// the same in any): finite exactly when each of them is, shear forces
    /// below 1e154 N (a sum, so no compiler's finite-math assumption can
    /// drop it).
    pub magnitude_sum: f64,
    /// Work done by the top wall, J.
    pub wall_work: f64,
}

impl Measures {
    /// The measures of `s`, on the CPU.
    pub fn of(m: &Model, s: &State) -> Self {
        let mut max_ratio: f64 = 0.0;
        let mut sum = 0.0;
        for (c, cs) in s.contacts.iter().enumerate() {
            let f = cs.normal.force[0];
            let fs = cs.shear.force;
            let fs2 = fs[0] * fs[0] + fs[1] * fs[1] + fs[2] * fs[2];
            sum += f.abs() + fs2.sqrt();
            if let Some(st) = m.law(c).strength() {
                let fmag = (f * f + fs2).sqrt();
                max_ratio = max_ratio.max(fmag / (st.tensile.max(st.cohesion) * m.geom[c].area));
            }
        }
        for p in 0..m.particles() {
            for q in 0..3 {
                sum += (s.x[p][q] - m.reference[p][q]).abs() + s.v[p][q].abs() + s.w[p][q].abs();
            }
        }
        Self {
            step: s.step,
            damage: DamageMeasures::of(m, &s.contacts),
            kinetic_energy: kinetic_energy(m, s),
            stored_energy: elastic_energy(m, &s.contacts, &s.x, m.wall_displacement(s.step)),
            top_force: wall_forces(m, s).top,
            max_strength_ratio: max_ratio,
            magnitude_sum: sum,
            wall_work: s.wall_work,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_non_finite_value_anywhere_makes_the_magnitude_sum_non_finite() {
        let sc = crate::scene::load_default(&[]).expect("default scene");
        let crate::scene::SceneKind::Specimen(spec) = &sc.kind else {
            panic!("the default scene is a specimen")
        };
        let sp = crate::specimen::generate(spec).expect("specimen");
        let m = crate::dem::build(&sc, &sp).expect("model");
        let mut cpu = crate::dem::CpuStepper::new(m.clone());
        for _ in 0..20 {
            cpu.step();
        }
        let s = cpu.state().clone();
        let ok = Measures::of(&m, &s);
        assert!(ok.magnitude_sum.is_finite() && ok.magnitude_sum > 0.0);
        assert!(ok.kinetic_energy > 0.0 && ok.stored_energy > 0.0);
        for bad in [f64::NAN, f64::INFINITY] {
            let mut t = s.clone();
            t.w[3][1] = bad;
            assert!(!Measures::of(&m, &t).magnitude_sum.is_finite());
            let mut t = s.clone();
            t.contacts[7].shear.force[2] = bad;
            assert!(!Measures::of(&m, &t).magnitude_sum.is_finite());
        }
    }
}
