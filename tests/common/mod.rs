//! Shared helpers for the integration tests: closed-form and ODE references.
#![allow(dead_code)]

use gkdem::law::{GkHistory, GkParameters, KelvinUnit, Scheme};
use nalgebra::DMatrix;

/// Table 1 of the paper (moduli and viscosities in SI), as a material.
pub fn table1() -> GkParameters {
    GkParameters::new(
        1.00e9,
        Some(2.02e8),
        &[
            KelvinUnit {
                modulus: 6.70e9,
                viscosity: 1.90e8,
            },
            KelvinUnit {
                modulus: 4.30e9,
                viscosity: 8.00e8,
            },
            KelvinUnit {
                modulus: 8.40e8,
                viscosity: 2.00e10,
            },
        ],
    )
    .unwrap()
}

/// Exact force at time `t` of the series model (stiffness scale `s`) under a
/// constant opening rate `v` from rest, by the matrix exponential of the
/// linear ODE in (F, u_1..u_N, 1).
pub fn exact_force_constant_rate(p: &GkParameters, s: f64, v: f64, t: f64) -> f64 {
    let n = p.n_kelvin;
    let dim = n + 2;
    let km = p.maxwell_modulus * s;
    let mut m = DMatrix::<f64>::zeros(dim, dim);
    // dF/dt = κm (v − F/ηm − Σ (F − κi ui)/ηi)
    let inv_eta_m = p.maxwell_viscosity.map_or(0.0, |c| 1.0 / (c * s));
    m[(0, 0)] = -km * inv_eta_m;
    for (i, k) in p.units().iter().enumerate() {
        let (ki, ei) = (k.modulus * s, k.viscosity * s);
        m[(0, 0)] -= km / ei;
        m[(0, 1 + i)] = km * ki / ei;
        // dui/dt = (F − κi ui)/ηi
        m[(1 + i, 0)] = 1.0 / ei;
        m[(1 + i, 1 + i)] = -ki / ei;
    }
    m[(0, dim - 1)] = km * v;
    let e = (m * t).exp();
    // y0 = (0, …, 0, 1)
    e[(0, dim - 1)]
}

/// Force after `steps` steps of `dt` at opening rate `v` with `scheme`.
pub fn stepped_force_constant_rate(
    p: &GkParameters,
    s: f64,
    v: f64,
    dt: f64,
    steps: usize,
    scheme: Scheme,
) -> f64 {
    let c = p.coefficients(dt, scheme);
    let mut h = GkHistory::<1>::default();
    for _ in 0..steps {
        let df = c.trial_increment(&h, s, [v * dt]);
        c.commit(&mut h, 1.0 / s, df);
    }
    h.force[0]
}
