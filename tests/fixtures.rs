//! One sphere against each fixture kind, through the CPU stepper: the
//! force against the overlap, an elastic bounce that gives back its energy,
//! and the friction limit of a sliding contact (issue 37). And the same
//! spheres through the GPU stepper (lavapipe in CI, f64), held to the CPU's
//! trajectory, reactions and energy books.

use gkdem::dem::fixture::{Fixture, Fixtures, Motion};
use gkdem::dem::{CpuStepper, Model, State, Stepper};
use gkdem::gpu::{self, GpuStepper, Precision};
use gkdem::law::fixture::{FixtureLaw, FixtureShape};
use gkdem::scene::Dynamics;
use gkdem::specimen::Phase;

const R: f64 = 1e-3;
const RHO: f64 = 2200.0;

/// A model of one free sphere of radius R at `centre` (no contacts, no
/// walls) and `fixtures`.
fn one_sphere(centre: [f64; 3], fixtures: Vec<Fixture>, damping: f64, rotation: bool) -> Model {
    let mass = RHO * 4.0 / 3.0 * std::f64::consts::PI * R.powi(3);
    let inertia = 0.4 * mass * R * R;
    let mut m = Model {
        reference: vec![centre],
        radius: vec![R],
        phase: vec![Phase::Mastic],
        mass: vec![mass],
        inv_mass: vec![1.0 / mass],
        inertia: vec![inertia],
        inv_inertia: vec![1.0 / inertia],
        pair: vec![],
        geom: vec![],
        law_of: vec![],
        kind: vec![],
        notch_zone: vec![],
        point: vec![],
        laws: [None, None, None],
        csr_start: vec![0, 0],
        csr: vec![],
        k_bottom: vec![0.0],
        k_top: vec![0.0],
        top_particles: vec![],
        bottom_particles: vec![],
        dt: 0.0,
        dt_critical: (0.0, 0),
        dynamics: Dynamics {
            damping,
            rotation,
            mastic_density: RHO,
            aggregate_density: RHO,
            mass_scaling: 1.0,
            initial_speed: 0.0,
            initial_velocity_seed: 0,
            watchdog_every: 1000,
        },
        velocity: 0.0,
        height: 1.0,
        area_gross: 1.0,
        area_net: 1.0,
        shear: false,
        damage: false,
        fixtures,
    };
    m.dt_critical = gkdem::dem::stability::critical_step(&m);
    m.dt = 0.1 * m.dt_critical.0;
    m
}

fn fixture(shape: FixtureShape, at: [f64; 2], motion: Motion, friction: f64) -> Fixture {
    Fixture {
        name: "f".into(),
        shape,
        law: FixtureLaw {
            modulus: 1e9,
            shear_ratio: 0.5,
            friction,
            damping_ratio: 0.0,
        },
        start: at,
        motion,
        approach: [0.0, 1.0],
        ramp_s: 0.0,
    }
}

#[test]
fn the_first_step_pushes_with_k_n_times_the_overlap_on_every_kind() {
    let delta = 1e-7;
    let k_n = std::f64::consts::PI * 1e9 * R;
    // (fixture, sphere centre, unit normal into the sphere)
    let cases = [
        (
            FixtureShape::Plane { normal: [0.0, 1.0] },
            [0.0, 0.0],
            [0.0, 0.0, R - delta],
            [0.0, 1.0],
        ),
        (
            FixtureShape::Cylinder { radius: 5e-3 },
            [0.0, 0.0],
            [0.6 * (6e-3 - delta), 0.0, 0.8 * (6e-3 - delta)],
            [0.6, 0.8],
        ),
        (
            FixtureShape::Strip {
                radius: 20e-3,
                width: 10e-3,
                facing: [0.0, -1.0],
            },
            [0.0, 0.0],
            [0.0, 0.0, -(19e-3 + delta)],
            [0.0, 1.0],
        ),
    ];
    for (shape, at, centre, n) in cases {
        let m = one_sphere(
            centre,
            vec![fixture(shape, at, Motion::Fixed, 0.3)],
            0.0,
            true,
        );
        let (dt, im) = (m.dt, m.inv_mass[0]);
        let mut st = CpuStepper::new(m);
        st.step();
        let f = st.state().fixtures.force_on_specimen[0];
        for (k, nk) in [(0, n[0]), (2, n[1])] {
            assert!(
                (f[k] - k_n * delta * nk).abs() < 1e-9 * k_n * delta,
                "{shape:?}: {f:?}"
            );
        }
        let v = st.velocities()[0];
        assert!((v[2] - k_n * delta * n[1] * im * dt).abs() < 1e-9 * (k_n * delta * im * dt));
    }
}

#[test]
fn an_elastic_bounce_on_a_platen_gives_back_the_speed() {
    let u = 0.05;
    let mut m = one_sphere(
        [0.0, 0.0, R + 1e-6],
        vec![fixture(
            FixtureShape::Plane { normal: [0.0, 1.0] },
            [0.0, 0.0],
            Motion::Fixed,
            0.3,
        )],
        0.0,
        true,
    );
    m.dt *= 0.2;
    let mut st = CpuStepper::new(m);
    let mut s = st.state().clone();
    s.v[0] = [0.0, 0.0, -u];
    st.set_state(s);
    let mut touched = false;
    for _ in 0..200_000 {
        st.step();
        let s = st.state();
        touched |= s.fixtures.stored > 0.0;
        if touched && s.fixtures.stored == 0.0 && s.v[0][2] > 0.0 {
            break;
        }
    }
    let s = st.state();
    assert!(touched, "never reached the platen");
    assert!(
        (s.v[0][2] - u).abs() < 2e-3 * u,
        "rebound {} vs {u}",
        s.v[0][2]
    );
    assert!(s.fixtures.work == 0.0, "a fixed platen does no work");
    assert!(s.fixtures.slip == 0.0);
}

/// One sphere between a fixed bottom platen (μ = 0.2) and a top platen
/// (μ = 0.6) pressing down 1 µm and moving sideways at 2 mm/s.
fn dragged_sphere() -> Model {
    let top = Fixture {
        motion: Motion::Velocity([2e-3, 0.0]),
        ..fixture(
            FixtureShape::Plane {
                normal: [0.0, -1.0],
            },
            [0.0, 2.0 * R - 1e-6],
            Motion::Fixed,
            0.6,
        )
    };
    let bottom = fixture(
        FixtureShape::Plane { normal: [0.0, 1.0] },
        [0.0, 0.0],
        Motion::Fixed,
        0.2,
    );
    one_sphere([0.0, 0.0, R], vec![bottom, top], 0.7, false)
}

#[test]
fn a_sphere_dragged_between_two_platens_slides_at_mu_fn_on_the_slippery_one() {
    // Bottom platen (μ = 0.2) fixed; top platen (μ = 0.6) pressing down 1 µm
    // and then moving sideways: the sphere goes with the top and slides on
    // the bottom, whose shear is μ_b·F_n once sliding.
    let m = dragged_sphere();
    let dt = m.dt;
    let mut st = CpuStepper::new(m);
    for _ in 0..40_000 {
        st.step();
    }
    let s = st.state();
    let fb = s.fixtures.force_on_specimen[0];
    let ft = s.fixtures.force_on_specimen[1];
    assert!(fb[2] > 0.0 && ft[2] < 0.0, "{fb:?} {ft:?}");
    let ratio = fb[0].abs() / fb[2];
    assert!((ratio - 0.2).abs() < 1e-6, "bottom shear/normal = {ratio}");
    assert!(ft[0].abs() <= 0.6 * ft[2].abs() * (1.0 + 1e-12));
    assert!(
        s.x[0][0] > 0.5 * 2e-3 * 40_000.0 * dt,
        "the sphere went with the top"
    );
    assert!(s.fixtures.slip > 0.0);
}

/// `m` from `state` run `steps` steps on the GPU at f64, its state and
/// fixtures after them; `None` (the test says so and passes) without an
/// adapter, unless `GKDEM_REQUIRE_GPU=1`.
fn on_gpu(m: &Model, state: &State, steps: u64) -> Option<(State, Fixtures)> {
    on_gpu_at(m, state, steps, Precision::F64)
}

/// [`on_gpu`] at precision `p`.
fn on_gpu_at(m: &Model, state: &State, steps: u64, p: Precision) -> Option<(State, Fixtures)> {
    let g = match gpu::open(p) {
        Ok(g) => g,
        Err(e) if std::env::var("GKDEM_REQUIRE_GPU").as_deref() == Ok("1") => {
            panic!("GKDEM_REQUIRE_GPU=1 but no usable GPU: {e}")
        }
        Err(e) => {
            eprintln!("skipped: {e}");
            return None;
        }
    };
    let mut st = GpuStepper::new(&g, m.clone(), state, p).expect("GPU stepper");
    let mut forces = Vec::new();
    Stepper::advance(&mut st, steps, &mut forces).expect("advance");
    let fx = Stepper::fixtures(&mut st).expect("fixtures");
    let (_, s) = st.parts().expect("read back");
    Some((s.clone(), fx))
}

/// `m` from `state` run `steps` steps on the CPU.
fn on_cpu(m: &Model, state: &State, steps: u64) -> (State, Fixtures) {
    let mut st = CpuStepper::new(m.clone());
    st.set_state(state.clone());
    for _ in 0..steps {
        st.step();
    }
    let s = st.state().clone();
    let fx = s.fixtures.clone();
    (s, fx)
}

fn close(a: f64, b: f64, scale: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * scale
}

#[test]
fn the_gpu_steps_each_kind_as_the_cpu_does_pushing_rolling_and_sliding() {
    // A spinning sphere thrown sideways at each kind, a moving fixture
    // pressing into it (ramped): normal spring, shear history, friction
    // cap, torque, the ramp and the energy books all take part.
    let delta = 2e-7;
    let cases = [
        (FixtureShape::Plane { normal: [0.0, 1.0] }, [0.0, R - delta]),
        (
            FixtureShape::Cylinder { radius: 5e-3 },
            [0.6 * (6e-3 - delta), 0.8 * (6e-3 - delta)],
        ),
        (
            FixtureShape::Strip {
                radius: 20e-3,
                width: 10e-3,
                facing: [0.0, -1.0],
            },
            [0.0, -(19e-3 + delta)],
        ),
    ];
    for (shape, c) in cases {
        let mut fx = fixture(shape, [0.0, 0.0], Motion::Velocity([0.0, 0.02]), 0.3);
        fx.ramp_s = 1e-6;
        fx.law.damping_ratio = 0.1;
        let m = one_sphere([c[0], 0.0, c[1]], vec![fx], 0.0, true);
        let mut state = CpuStepper::new(m.clone()).state().clone();
        state.v[0] = [0.03, 0.01, 0.0];
        state.w[0] = [5.0, -20.0, 10.0];
        let steps = 3000;
        let (cs, cf) = on_cpu(&m, &state, steps);
        let Some((gs, gf)) = on_gpu(&m, &state, steps) else {
            return;
        };
        let f_scale = cf.force_on_specimen[0]
            .iter()
            .map(|x| x.abs())
            .fold(1e-9, f64::max);
        for k in 0..3 {
            assert!(
                close(gs.x[0][k], cs.x[0][k], R, 1e-9),
                "{shape:?} x[{k}]: gpu {} cpu {}",
                gs.x[0][k],
                cs.x[0][k]
            );
            assert!(
                close(gs.v[0][k], cs.v[0][k], 0.05, 1e-7),
                "{shape:?} v[{k}]"
            );
            assert!(
                close(gs.w[0][k], cs.w[0][k], 20.0, 1e-7),
                "{shape:?} w[{k}]"
            );
            assert!(
                close(
                    gf.force_on_specimen[0][k],
                    cf.force_on_specimen[0][k],
                    f_scale,
                    1e-6
                ),
                "{shape:?} force[{k}]: gpu {:?} cpu {:?}",
                gf.force_on_specimen[0],
                cf.force_on_specimen[0]
            );
        }
        // The contact took place, pushed and slid (the sphere may have
        // been knocked off by the end).
        assert!(
            cf.work > 0.0 && cf.slip > 0.0 && cf.damped > 0.0,
            "{shape:?}: no contact? {cf:?}"
        );
        for (name, g, c) in [
            ("work", gf.work, cf.work),
            ("slip", gf.slip, cf.slip),
            ("dashpot", gf.damped, cf.damped),
            ("stored", gf.stored, cf.stored),
        ] {
            assert!(
                close(g, c, c.abs().max(1e-15), 1e-6),
                "{shape:?} {name}: gpu {g} cpu {c}"
            );
        }
    }
}

#[test]
fn on_the_gpu_a_dragged_sphere_slides_at_mu_fn_on_the_slippery_platen() {
    let m = dragged_sphere();
    let state = CpuStepper::new(m.clone()).state().clone();
    // Past a candidate rebuild (every 1,000 steps at most): the shear
    // history must come back from the device and go up again.
    let Some((_, fx)) = on_gpu(&m, &state, 40_000) else {
        return;
    };
    let (fb, ft) = (fx.force_on_specimen[0], fx.force_on_specimen[1]);
    assert!(fb[2] > 0.0 && ft[2] < 0.0, "{fb:?} {ft:?}");
    let ratio = fb[0].abs() / fb[2];
    assert!((ratio - 0.2).abs() < 1e-6, "bottom shear/normal = {ratio}");
    let (_, cf) = on_cpu(&m, &state, 40_000);
    assert!(
        close(fx.slip, cf.slip, cf.slip, 1e-6),
        "slip gpu {} cpu {}",
        fx.slip,
        cf.slip
    );
}

#[test]
fn at_f32_the_gpu_pushes_with_k_n_times_the_overlap_on_a_wide_strip() {
    // A 0.1 µm overlap on a Ø150 mm strip: computed as the distance from
    // the axis less the radius, f32 would cancel to ulp(0.075 m) = 7.5 nm
    // (7 % of the overlap); from the host's reference gap it is exact to
    // f32 rounding of the overlap itself.
    let delta = 1e-7;
    let (radius, c) = (0.075, [0.0, 0.0, -(0.075 - R + delta)]);
    let shape = FixtureShape::Strip {
        radius,
        width: 0.019,
        facing: [0.0, -1.0],
    };
    let m = one_sphere(
        c,
        vec![fixture(shape, [0.0, 0.0], Motion::Fixed, 0.3)],
        0.0,
        false,
    );
    let state = CpuStepper::new(m.clone()).state().clone();
    let Some((_, fx)) = on_gpu_at(&m, &state, 1, Precision::F32) else {
        return;
    };
    let k_n = std::f64::consts::PI * 1e9 * R;
    let f = fx.force_on_specimen[0][2];
    assert!(
        (f / (k_n * delta) - 1.0).abs() < 1e-4,
        "{f} N against k_n·δ = {} N",
        k_n * delta
    );
}
