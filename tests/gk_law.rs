//! The GK law against closed forms (SPEC §4): creep compliance, the exact
//! solution of the series model under a constant opening rate, stiff limits.

mod common;

use common::{exact_force_constant_rate, stepped_force_constant_rate, table1};
use gkdem::law::{GkHistory, GkParameters, KelvinUnit, Scheme};

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

/// A Table 1 material whose first Kelvin unit has Δt/τ_1 = `ratio`.
fn with_first_unit_ratio(dt: f64, ratio: f64) -> GkParameters {
    let mut p = table1();
    let e1 = p.kelvin[0].modulus;
    p.kelvin[0] = KelvinUnit {
        modulus: e1,
        viscosity: e1 * dt / ratio,
    };
    p
}

/// Step at constant force `f0` (applied at t = 0) and return the total
/// displacement after `steps` steps.
fn creep_displacement(
    p: &GkParameters,
    scheme: Scheme,
    s: f64,
    f0: f64,
    dt: f64,
    steps: usize,
) -> f64 {
    let c = p.coefficients(dt, scheme);
    let mut h = GkHistory::<1> {
        force: [f0],
        ..Default::default()
    };
    let mut u = f0 / (p.maxwell_modulus * s);
    for _ in 0..steps {
        let du = c.displacement_for(&h, s, [0.0]);
        // The inverse is consistent: this increment gives no force change.
        let df = c.trial_increment(&h, s, du);
        assert!(
            df[0].abs() <= 1e-9 * f0,
            "inverse not consistent: ΔF = {}",
            df[0]
        );
        c.commit(&mut h, 1.0 / s, [0.0]);
        u += du[0];
    }
    u
}

#[test]
fn exact_schemes_reproduce_creep_compliance_from_dt_over_tau_001_to_100() {
    let s = 1.57e-3; // δ·A_c/L of the two-particle contact, m
    let f0 = 3.0; // N
    for scheme in [Scheme::Exact, Scheme::ExactLinear] {
        for ratio in [0.01, 0.1, 1.0, 10.0, 100.0] {
            let dt = 1e-3;
            let p = with_first_unit_ratio(dt, ratio);
            for steps in [1usize, 10, 200] {
                let u = creep_displacement(&p, scheme, s, f0, dt, steps);
                let t = steps as f64 * dt;
                let expected = f0 * p.creep_compliance(t) / s;
                let e = rel(u, expected);
                assert!(
                    e < 1e-12,
                    "{scheme:?} Δt/τ={ratio} steps={steps}: u={u:e} expected {expected:e} rel {e:e}"
                );
            }
        }
    }
}

#[test]
fn paper_scheme_converges_at_second_order_under_constant_rate() {
    let p = table1();
    let (s, v, t_end) = (1.57e-3, 2e-5, 0.1);
    let exact = exact_force_constant_rate(&p, s, v, t_end);
    let mut errors = Vec::new();
    for k in 0..4 {
        let steps = 20usize << k;
        let f = stepped_force_constant_rate(&p, s, v, t_end / steps as f64, steps, Scheme::Paper);
        errors.push((f - exact).abs());
    }
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!(
            (order - 2.0).abs() <= 0.1,
            "observed order {order} (errors {errors:?})"
        );
    }
}

#[test]
fn at_dt_over_tau_100_the_exponential_scheme_holds_and_the_paper_scheme_does_not() {
    let dt = 1e-4;
    let p = with_first_unit_ratio(dt, 100.0);
    let (s, v) = (1.0, 1e-3);
    let steps = 100;
    let exact = exact_force_constant_rate(&p, s, v, steps as f64 * dt);
    let linear = stepped_force_constant_rate(&p, s, v, dt, steps, Scheme::ExactLinear);
    let paper = stepped_force_constant_rate(&p, s, v, dt, steps, Scheme::Paper);
    let midpoint = stepped_force_constant_rate(&p, s, v, dt, steps, Scheme::Exact);
    assert!(
        rel(linear, exact) < 1e-6,
        "exact_linear: rel {:e}",
        rel(linear, exact)
    );
    assert!(
        rel(paper, exact) > 0.03,
        "paper: rel {:e}",
        rel(paper, exact)
    );
    // SPEC's mean-force exponential scheme keeps a ΔF/(2κ_1) lag in the stiff
    // unit: far better than the paper scheme, but not 1e-6 (docs/DECISIONS.md).
    assert!(rel(midpoint, exact) < 1e-3 && rel(midpoint, exact) < rel(paper, exact) / 100.0);
}

#[test]
fn vanishing_kelvin_viscosity_is_a_plain_spring_in_series() {
    let dt = 1e-4;
    let e1 = 6.7e9;
    let p = GkParameters::new(
        1e9,
        Some(2.02e8),
        &[KelvinUnit {
            modulus: e1,
            viscosity: e1 * dt * 1e-12,
        }],
    )
    .unwrap();
    let e_series = 1.0 / (1.0 / 1e9 + 1.0 / e1);
    let spring = GkParameters::new(e_series, Some(2.02e8), &[]).unwrap();
    for steps in [1usize, 10, 1000] {
        let a = stepped_force_constant_rate(&p, 1.0, 1e-3, dt, steps, Scheme::ExactLinear);
        let b = stepped_force_constant_rate(&spring, 1.0, 1e-3, dt, steps, Scheme::ExactLinear);
        assert!(rel(a, b) < 1e-10, "steps {steps}: {a:e} vs {b:e}");
    }
}

#[test]
fn infinite_kelvin_viscosity_removes_the_unit() {
    let base = table1();
    let mut with_frozen = base;
    with_frozen.kelvin[1].viscosity = 1e40;
    let without = GkParameters::new(
        base.maxwell_modulus,
        base.maxwell_viscosity,
        &[base.kelvin[0], base.kelvin[2]],
    )
    .unwrap();
    for scheme in [Scheme::Paper, Scheme::Exact, Scheme::ExactLinear] {
        let a = stepped_force_constant_rate(&with_frozen, 1.57e-3, 2e-5, 1e-4, 2000, scheme);
        let b = stepped_force_constant_rate(&without, 1.57e-3, 2e-5, 1e-4, 2000, scheme);
        assert!(rel(a, b) < 1e-12, "{scheme:?}: {a:e} vs {b:e}");
    }
}

#[test]
fn infinite_maxwell_viscosity_gives_the_creep_plateau() {
    let mut p = table1();
    p.maxwell_viscosity = Some(1e40);
    let tau_max = p
        .units()
        .iter()
        .map(|k| k.retardation_time())
        .fold(0.0, f64::max);
    let (s, f0) = (1.57e-3, 2.0);
    let dt = tau_max / 20.0;
    let u = creep_displacement(&p, Scheme::Exact, s, f0, dt, 20 * 60);
    let plateau =
        f0 / s * (1.0 / p.maxwell_modulus + p.units().iter().map(|k| 1.0 / k.modulus).sum::<f64>());
    assert!(rel(u, plateau) < 1e-12, "u = {u:e}, plateau {plateau:e}");
}

#[test]
fn shear_vectors_follow_the_scalar_law_componentwise() {
    let p = table1();
    let c = p.coefficients(5.69e-7, Scheme::Paper);
    let mut scalar = GkHistory::<1>::default();
    let mut vector = GkHistory::<3>::default();
    let s = 1.57e-4;
    let dir = [0.6, -0.8, 0.0];
    for i in 0..5000 {
        let du = 1e-11 * (1.0 + (i as f64 * 0.01).sin());
        let dfs = c.trial_increment(&scalar, s, [du]);
        c.commit(&mut scalar, 1.0 / s, dfs);
        let dfv = c.trial_increment(&vector, s, [du * dir[0], du * dir[1], du * dir[2]]);
        c.commit(&mut vector, 1.0 / s, dfv);
    }
    for (d, component) in dir.iter().enumerate() {
        let expected = scalar.force[0] * component;
        assert!(
            (vector.force[d] - expected).abs() <= 1e-12 * scalar.force[0].abs(),
            "component {d}"
        );
    }
}
