//! The evolving state of a specimen run and the wall forces a step
//! returns: what both steppers (CPU and GPU) advance, checkpoints hold and
//! the outputs read.

use super::model::Model;
use crate::law::ContactState;

/// The evolving state of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// Steps done; the positions are at time `step·Δt`.
    pub step: u64,
    /// Centres, m.
    pub x: Vec<[f64; 3]>,
    /// Velocities at the half step before `x`, m/s.
    pub v: Vec<[f64; 3]>,
    /// Angular velocities at the half step, rad/s.
    pub w: Vec<[f64; 3]>,
    /// Contact states.
    pub contacts: Vec<ContactState>,
    /// Work done on the specimen by the top wall, J.
    pub wall_work: f64,
}

/// The forces at the wall plates at one time, N (tension positive).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WallForces {
    /// The pull of the top plate on the specimen (the load cell), N.
    pub top: f64,
    /// The pull of the bottom plate, N (downwards positive).
    pub bottom: f64,
}

/// Kinetic energy (translation and rotation) of `state` with the half-step
/// velocities, J.
pub fn kinetic_energy(m: &Model, s: &State) -> f64 {
    let mut e = 0.0;
    for p in 0..m.particles() {
        e += 0.5 * m.mass[p] * dot(s.v[p], s.v[p]);
        e += 0.5 * m.inertia[p] * dot(s.w[p], s.w[p]);
    }
    e
}

#[inline(always)]
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
