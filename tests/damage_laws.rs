//! Damage laws (SPEC §5): brittle criterion, bilinear softening and its
//! caps, fracture work, broken and cohesionless contacts, walls.

mod common;

use gkdem::law::{
    step_contact, ContactGeometry, ContactIncrement, ContactLaw, ContactState, Damage,
    FractureEnergy, GkParameters, KelvinUnit, LawKind, Scheme, StepEvent, Strength,
};
use proptest::prelude::*;

const AREA: f64 = std::f64::consts::PI * 1e-6; // π r², r = 1 mm
const SCALE: f64 = AREA / 2e-3; // δ·A/L with δ = 1, L = 2 mm
const DT: f64 = 5.69e-7;

fn strength() -> Strength {
    Strength {
        tensile: 2.0e6,
        cohesion: 8.0e6,
        friction: 0.5,
    }
}

fn energy() -> FractureEnergy {
    FractureEnergy {
        mode_i: 67.0,
        mode_ii: 5000.0,
    }
}

fn law(kind: LawKind, gk: GkParameters, damage: Damage, shear_ratio: f64) -> ContactLaw {
    ContactLaw {
        kind,
        gk: gk.coefficients(DT, Scheme::Paper),
        shear_ratio,
        damage,
        friction: 0.5,
        inv_shear_ratio: if shear_ratio > 0.0 {
            1.0 / shear_ratio
        } else {
            0.0
        },
    }
}

fn geom() -> ContactGeometry {
    ContactGeometry::new(SCALE, AREA)
}

fn normal(du: f64) -> ContactIncrement {
    ContactIncrement {
        normal: du,
        shear: [0.0; 3],
    }
}

#[test]
fn brittle_breaks_on_the_first_step_at_the_tensile_strength_and_carries_nothing_after() {
    let l = law(
        LawKind::GkBrittle,
        common::table1(),
        Damage::Brittle(strength()),
        0.0,
    );
    let mut st = ContactState::default();
    let du = 2e-5 * DT;
    let k = l.gk.maxwell_stiffness(SCALE);
    let f_max = 2.0e6 * AREA;
    let mut broke_at = None;
    for step in 1..10_000_000u64 {
        let before = st.normal_force();
        let ev = step_contact(&l, &geom(), &mut st, &normal(du));
        if ev == StepEvent::Broke {
            // The trial force of this step reached F_max; the previous one did not.
            assert!(
                before < f_max,
                "should have broken earlier: {before} ≥ {f_max}"
            );
            assert!(
                before + k * du * 1.001 >= f_max,
                "broke too early: {before} + {} < {f_max}",
                k * du
            );
            broke_at = Some(step);
            break;
        }
    }
    assert!(broke_at.is_some());
    assert!(st.broken && st.damage == 1.0);
    assert_eq!(st.normal_force(), 0.0);
    for _ in 0..1000 {
        step_contact(&l, &geom(), &mut st, &normal(du));
        assert_eq!(st.normal_force(), 0.0);
    }
}

#[test]
fn brittle_shear_criterion_uses_friction_with_compression_raising_the_strength() {
    let elastic = GkParameters::elastic(1e9);
    let l = law(LawKind::Brm, elastic, Damage::Brittle(strength()), 0.1);
    let k_n = 1e9 * SCALE;
    let k_s = 0.1 * k_n;
    let c_max = 8.0e6 * AREA;
    for f_n in [-4.0, 0.0, 2.0] {
        let mut st = ContactState::default();
        // Set the normal force first, then shear at constant opening.
        step_contact(&l, &geom(), &mut st, &normal(f_n / k_n));
        assert!(!st.broken);
        let limit = (c_max - 0.5 * f_n).max(0.0);
        let ds = 1e-4 * limit / k_s;
        let mut last = 0.0;
        loop {
            let ev = step_contact(
                &l,
                &geom(),
                &mut st,
                &ContactIncrement {
                    normal: 0.0,
                    shear: [ds, 0.0, 0.0],
                },
            );
            if ev == StepEvent::Broke {
                break;
            }
            last = st.shear_force()[0];
            assert!(last < limit);
        }
        assert!(
            last + 1.001 * k_s * ds >= limit,
            "F_n = {f_n}: broke at {last} below {limit}"
        );
    }
}

#[test]
fn compression_never_breaks_a_brittle_contact() {
    let l = law(
        LawKind::GkBrittle,
        common::table1(),
        Damage::Brittle(strength()),
        0.1,
    );
    let mut st = ContactState::default();
    for _ in 0..100_000 {
        assert_eq!(
            step_contact(&l, &geom(), &mut st, &normal(-1e-9)),
            StepEvent::None
        );
    }
    assert!(
        st.normal_force() < -5.0 * 2.0e6 * AREA,
        "compression {}",
        st.normal_force()
    );
    assert!(!st.broken);
}

/// Work done on a contact pulled open until it breaks: Σ F̄·Δu.
fn work_to_failure(l: &ContactLaw, du: f64) -> (f64, f64) {
    let mut st = ContactState::default();
    let mut work = 0.0;
    let mut peak: f64 = 0.0;
    loop {
        let f0 = st.normal_force();
        let ev = step_contact(l, &geom(), &mut st, &normal(du));
        work += 0.5 * (f0 + st.normal_force()) * du;
        peak = peak.max(st.normal_force());
        if ev == StepEvent::Broke {
            return (work, peak);
        }
    }
}

#[test]
fn softening_work_equals_fracture_energy_times_area() {
    let s = strength();
    let g = energy();
    let f_max = s.tensile * AREA;
    // BSM: elastic spring with bilinear softening.
    let e = 1e9;
    let bsm = law(
        LawKind::Bsm,
        GkParameters::elastic(e),
        Damage::Bilinear(s, g),
        0.0,
    );
    let k = e * SCALE;
    let du = (f_max / k) / 20_000.0;
    let (w, peak) = work_to_failure(&bsm, du);
    let expected = 0.5 * f_max * f_max / k + g.mode_i * AREA;
    assert!(
        ((w - expected) / expected).abs() < 1e-6,
        "BSM work {w:e} expected {expected:e}"
    );
    assert!((peak - f_max).abs() / f_max < 1e-3);
    // GK-Bilinear, quasi-static with respect to inertia, with stiff Kelvin
    // springs and a slow dashpot so the force stays on the cap: the
    // softening branch still dissipates exactly G_I·A_c.
    let gk = GkParameters::new(
        e,
        Some(1e25),
        &[KelvinUnit {
            modulus: 1e16,
            viscosity: 1e14,
        }],
    )
    .unwrap();
    let gkb = law(LawKind::GkBilinear, gk, Damage::Bilinear(s, g), 0.0);
    let (w, _) = work_to_failure(&gkb, du);
    let k_total = 1.0 / (1.0 / k + 1.0 / (1e16 * SCALE));
    let elastic = 0.5 * f_max * f_max / k_total;
    let softening = w - elastic;
    let expected = g.mode_i * AREA;
    assert!(
        ((softening - expected) / expected).abs() < 1e-6,
        "GK-Bilinear softening work {softening:e} expected {expected:e}"
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn bilinear_damage_never_decreases_and_forces_respect_the_caps(
        incs in prop::collection::vec((-3.0f64..4.0, -3.0f64..3.0, -3.0f64..3.0), 50..400)
    ) {
        let s = strength();
        let l = law(LawKind::GkBilinear, common::table1(), Damage::Bilinear(s, energy()), 0.1);
        let mut st = ContactState::default();
        let unit = 2e-6; // m: u_max ≈ σ_t·L/E_m = 4e-6 m
        let mut last_d = 0.0;
        for (n, sx, sy) in incs {
            let inc = ContactIncrement { normal: n * unit, shear: [sx * unit, sy * unit, 0.0] };
            step_contact(&l, &geom(), &mut st, &inc);
            prop_assert!(st.damage >= last_d, "D decreased: {} -> {}", last_d, st.damage);
            prop_assert!(st.damage <= 1.0);
            last_d = st.damage;
            let f_n = st.normal_force();
            let fs = st.shear_force();
            let fs = (fs[0] * fs[0] + fs[1] * fs[1] + fs[2] * fs[2]).sqrt();
            let tol = 1e-9 * s.tensile * AREA;
            if !st.broken {
                prop_assert!(f_n <= (1.0 - st.damage) * s.tensile * AREA + tol, "F_n {} above cap", f_n);
                let fs_max = ((1.0 - st.damage) * s.cohesion * AREA - s.friction * f_n).max(0.0);
                prop_assert!(fs <= fs_max + tol, "F_s {} above {}", fs, fs_max);
            } else {
                prop_assert!(f_n <= 0.0, "broken contact in tension: {}", f_n);
                prop_assert!(fs <= s.friction * f_n.abs() + tol, "broken: F_s {} above μ|F_n|", fs);
            }
        }
    }
}

#[test]
fn bilinear_damage_follows_eq_11_in_pure_tension() {
    let s = strength();
    let g = energy();
    let e = 1e9;
    let bsm = law(
        LawKind::Bsm,
        GkParameters::elastic(e),
        Damage::Bilinear(s, g),
        0.0,
    );
    let k = e * SCALE;
    let f_max = s.tensile * AREA;
    let u_max = f_max / k;
    let u_0 = 0.75 * g.mode_i * AREA / f_max + u_max;
    let u_d = 5.0 * g.mode_i * AREA / f_max + u_max;
    let mut st = ContactState::default();
    let du = u_max / 1000.0;
    while !st.broken {
        step_contact(&bsm, &geom(), &mut st, &normal(du));
        let u = st.opening;
        let expected = if u < u_max {
            0.0
        } else if u < u_0 {
            0.75 * (u - u_max) / (u_0 - u_max)
        } else if u < u_d {
            0.75 + 0.25 * (u - u_0) / (u_d - u_0)
        } else {
            1.0
        };
        assert!(
            (st.damage - expected).abs() < 1e-12,
            "u = {u:e}: D = {} expected {expected}",
            st.damage
        );
        if !st.broken && u > u_max {
            // On the softening branch the force is the cap.
            let cap = (1.0 - st.damage) * f_max;
            assert!((st.normal_force() - cap).abs() < 1e-9 * f_max);
        }
    }
    assert!((st.opening - u_d).abs() <= du);
}

#[test]
fn broken_contact_carries_compression_from_zero_history_and_friction_only() {
    let l = law(
        LawKind::GkBrittle,
        GkParameters::elastic(1e9),
        Damage::Brittle(strength()),
        0.1,
    );
    let k = 1e9 * SCALE;
    let mut st = ContactState::default();
    // Break it in tension.
    let du = 1e-3 * 2.0e6 * AREA / k;
    while step_contact(&l, &geom(), &mut st, &normal(du)) != StepEvent::Broke {}
    let opening = st.opening;
    // Close it: nothing until u_n < 0, then compression from zero.
    step_contact(&l, &geom(), &mut st, &normal(-opening + 0.25 * du));
    assert_eq!(st.normal_force(), 0.0);
    step_contact(&l, &geom(), &mut st, &normal(-du));
    let expected = -k * 0.75 * du;
    assert!(
        (st.normal_force() - expected).abs() < 1e-9 * expected.abs(),
        "{} vs {expected}",
        st.normal_force()
    );
    // Shear is limited to μ|F_n|.
    for _ in 0..100 {
        step_contact(
            &l,
            &geom(),
            &mut st,
            &ContactIncrement {
                normal: 0.0,
                shear: [du, 0.0, 0.0],
            },
        );
    }
    let fs = st.shear_force()[0];
    assert!(
        (fs - 0.5 * st.normal_force().abs()).abs() < 1e-12 * fs.abs(),
        "friction {fs} vs {}",
        0.5 * st.normal_force().abs()
    );
    // Opening again: nothing, and no history kept.
    step_contact(&l, &geom(), &mut st, &normal(2.0 * du));
    assert_eq!(st.normal_force(), 0.0);
    assert_eq!(st.shear_force(), [0.0; 3]);
}

#[test]
fn brm_nt_carries_no_tension_and_is_elastic_in_compression() {
    let l = law(
        LawKind::BrmNt,
        GkParameters::elastic(61e9),
        Damage::NoCohesion,
        0.1,
    );
    let k = 61e9 * SCALE;
    let mut st = ContactState::default();
    step_contact(&l, &geom(), &mut st, &normal(1e-7));
    assert_eq!(st.normal_force(), 0.0);
    step_contact(&l, &geom(), &mut st, &normal(-3e-7));
    assert!((st.normal_force() + 2e-7 * k).abs() < 1e-9 * 2e-7 * k);
    assert!(!st.broken, "BRM-NT is not a damage-capable contact");
    assert!(!l.damage_capable());
}

#[test]
fn wall_contacts_carry_tension_and_never_break() {
    let l = law(LawKind::Wall, GkParameters::elastic(3e9), Damage::None, 0.0);
    let k = 3e9 * SCALE;
    let mut st = ContactState::default();
    for _ in 0..1000 {
        step_contact(&l, &geom(), &mut st, &normal(1e-6));
    }
    assert!((st.normal_force() - k * 1e-3).abs() < 1e-9 * k * 1e-3);
    assert!(!st.broken);
}
