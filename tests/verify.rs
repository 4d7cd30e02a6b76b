//! The verification scenes of `scenarios/verify/`, checked against closed
//! forms and conservation laws (issue 4, item 7), plus the stepper's
//! determinism across thread counts.
#![allow(clippy::needless_range_loop)] // particle indices across parallel arrays

use std::path::Path;

use gkdem::dem::{self, CpuStepper};
use gkdem::scene::{Scene, SceneKind};

fn load(name: &str, overrides: &[&str]) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios/verify")
        .join(name);
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    gkdem::scene::load(&path, &o).expect("verification scene loads")
}

fn stepper(scene: &Scene) -> CpuStepper {
    let SceneKind::Specimen(spec) = &scene.kind else {
        panic!("a specimen scene")
    };
    let specimen = gkdem::specimen::generate(spec).expect("generates");
    CpuStepper::new(dem::build(scene, &specimen).expect("builds"))
}

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// σ = (k/d)·ε on a bonded simple-cubic lattice under an affine strain, and
/// every particle in equilibrium to round-off.
#[test]
fn lattice_affine_strain_gives_the_exact_stress() {
    let scene = load("lattice_affine.toml", &[]);
    let mut st = stepper(&scene);
    let m = &st.model;
    // 4 × 3 × 6 cells of 2 mm: every contact a 2 mm square face.
    assert_eq!(m.particles(), 4 * 3 * 6);
    assert_eq!(m.contacts(), 3 * 3 * 6 + 4 * 2 * 6 + 4 * 3 * 5);
    let d = 2e-3;
    for g in &m.geom {
        assert!(
            (g.area - d * d).abs() < 1e-12 * d * d,
            "face area {}",
            g.area
        );
    }
    let e_mod = 1e9;
    let k = e_mod * d; // E·A_c/L with A_c = d², L = d
    let height = m.height;
    // One step of the wall velocity V is a strain ε = V·Δt/H; impose the
    // same affine field on the particles: x = x0 + ε·z0, v = ε·z0/Δt.
    let dt = m.dt;
    let eps = m.velocity * dt / height;
    let x: Vec<[f64; 3]> = m
        .reference
        .iter()
        .map(|p| [p[0], p[1], p[2] * (1.0 + eps)])
        .collect();
    let v: Vec<[f64; 3]> = m
        .reference
        .iter()
        .map(|p| [0.0, 0.0, eps * p[2] / dt])
        .collect();
    let mut state = st.state().clone();
    state.step = 1;
    state.x = x.clone();
    state.v = v;
    st.set_state(state);
    let wall = st.wall_displacement();
    assert!((wall - eps * height).abs() < 1e-15 * height);
    let forces = st.step();
    let sigma_exact = k / d * eps;
    let sigma = forces.top / st.model.area_gross;
    let sigma_bottom = forces.bottom / st.model.area_gross;
    // Round-off: the wall spring's stretch w − u_z (1e-6 m) is the
    // difference of absolute f64 positions (1e-2 m, ulp 2e-18 m).
    assert!(
        ((sigma - sigma_exact) / sigma_exact).abs() < 1e-10,
        "σ = {sigma:e} Pa, (k/d)·ε = {sigma_exact:e} Pa"
    );
    assert!(((sigma_bottom - sigma_exact) / sigma_exact).abs() < 1e-10);
    assert!(
        (eps - 1e-3).abs() < 1e-12,
        "the scene imposes ε = 1e-3, got {eps}"
    );
    // Every contact along z carries k·ε·d, the others nothing.
    let f_bond = k * eps * d;
    for (c, o) in st.contact_out().iter().enumerate() {
        let [i, j] = st.model.pair[c];
        let along_z =
            (st.model.reference[j as usize][2] - st.model.reference[i as usize][2]).abs() > 0.5 * d;
        let expect = if along_z { f_bond } else { 0.0 };
        assert!(
            (norm(o.force) - expect).abs() < 1e-12 * f_bond,
            "contact {c}: |F| = {:e}, expected {expect:e}",
            norm(o.force)
        );
    }
    // Net force on every particle (contacts + walls) zero to round-off.
    let net = st.gather_forces(&x, wall);
    let worst = net.iter().map(|f| norm(*f)).fold(0.0, f64::max);
    eprintln!(
        "lattice: σ/(k/d·ε) − 1 = {:.2e}, bottom {:.2e}, largest net force / bond force = {:.2e}",
        sigma / sigma_exact - 1.0,
        sigma_bottom / sigma_exact - 1.0,
        worst / f_bond
    );
    assert!(
        worst < 1e-10 * f_bond,
        "largest net force {worst:e} N vs bond force {f_bond:e} N"
    );
}

/// Total energy of an undamped elastic packing after `steps` steps at the
/// scene's Δt scaled by `dt_factor`: the largest |E − E0|/E0 seen.
fn energy_drift(dt_factor: f64) -> f64 {
    let base = load("elastic_packing.toml", &[]);
    let dt = base.dt * dt_factor;
    let steps = (100_000.0 / dt_factor).round() as u64;
    let dt_set = format!("time.dt={dt:e}");
    let steps_set = format!("time.steps={steps}");
    let scene = load(
        "elastic_packing.toml",
        &[dt_set.as_str(), steps_set.as_str()],
    );
    let mut st = stepper(&scene);
    assert!(st.model.shear && st.model.dynamics.rotation);
    let mut e0 = None;
    let mut worst: f64 = 0.0;
    let mut v_prev = st.velocities().to_vec();
    let mut w_prev = st.angular_velocities().to_vec();
    for _ in 0..steps {
        let x = st.positions().to_vec();
        let wall = st.wall_displacement();
        st.step();
        // Kinetic energy at the full step from the mean of the half steps.
        let m = &st.model;
        let mut ke = 0.0;
        for p in 0..m.particles() {
            for q in 0..3 {
                let v = 0.5 * (v_prev[p][q] + st.velocities()[p][q]);
                let w = 0.5 * (w_prev[p][q] + st.angular_velocities()[p][q]);
                ke += 0.5 * m.mass[p] * v * v + 0.5 * m.inertia[p] * w * w;
            }
        }
        let e = ke + st.elastic_energy(&x, wall);
        let e0 = *e0.get_or_insert(e);
        worst = worst.max(((e - e0) / e0).abs());
        v_prev.copy_from_slice(st.velocities());
        w_prev.copy_from_slice(st.angular_velocities());
    }
    worst
}

/// |ΔE|/E < 1e-4 over 1e5 steps, and second order: about 4× smaller at Δt/2.
#[test]
fn undamped_elastic_packing_conserves_energy_to_second_order() {
    let coarse = energy_drift(1.0);
    let fine = energy_drift(0.5);
    eprintln!(
        "energy: |ΔE|/E = {coarse:.3e} at Δt, {fine:.3e} at Δt/2 (ratio {:.2})",
        coarse / fine
    );
    assert!(coarse < 1e-4, "|ΔE|/E = {coarse:e} over 1e5 steps");
    let ratio = coarse / fine;
    assert!(
        (3.0..5.5).contains(&ratio),
        "error ratio at Δt/2 is {ratio:.2} (coarse {coarse:e}, fine {fine:e}); second order gives 4"
    );
}

/// A brittle bond pulled apart breaks; without damping, the leapfrog
/// energy `H = Σ ½m·v(n−½)·v(n+½) + U(x_n)` (exactly conserved by the
/// scheme for a linear spring) is constant before the break, and after it
/// equals its old value minus the bond's share at the break step.
#[test]
fn brittle_bond_breaks_with_energy_conserved() {
    let scene = load("brittle_bond.toml", &[]);
    let mut st = stepper(&scene);
    assert_eq!((st.model.particles(), st.model.contacts()), (2, 1));
    // Pull the two spheres apart along the bond at ±1 m/s.
    let [i, j] = st.model.pair[0];
    let (i, j) = (i as usize, j as usize);
    let dir = {
        let a = st.model.reference[i];
        let b = st.model.reference[j];
        let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let l = norm(d);
        d.map(|c| c / l)
    };
    let mut state = st.state().clone();
    state.v[i] = dir.map(|c| -c);
    state.v[j] = dir;
    st.set_state(state);
    let k = st.model.law(0).gk.maxwell_stiffness(st.model.geom[0].scale);
    let dt = st.model.dt;
    let mut h0 = None;
    let mut released = 0.0;
    let mut broke_at = None;
    let mut worst_before: f64 = 0.0;
    let mut worst: f64 = 0.0;
    for n in 0..scene.steps.expect("fixed steps") {
        let x = st.positions().to_vec();
        let v_prev = st.velocities().to_vec();
        st.step();
        let m = &st.model;
        let mut h = st.elastic_energy(&x, 0.0);
        for p in 0..2 {
            let vp = v_prev[p];
            let vn = st.velocities()[p];
            h += 0.5 * m.mass[p] * (vp[0] * vn[0] + vp[1] * vn[1] + vp[2] * vn[2]);
        }
        if st.contact(0).broken && broke_at.is_none() {
            broke_at = Some(n);
            // The bond's share of H at the break step: ½k·u² plus the
            // half-step work ½Δt·Σ v·F its dropped force would have done.
            let u = st.contact(0).opening;
            let d = [0, 1, 2].map(|q| x[j][q] - x[i][q]);
            let l = norm(d);
            let nrm = d.map(|c| c / l);
            let v_rel_n: f64 = (0..3).map(|q| (v_prev[j][q] - v_prev[i][q]) * nrm[q]).sum();
            released = 0.5 * k * u * u - 0.5 * dt * (k * u) * v_rel_n;
        }
        let h0 = *h0.get_or_insert(h);
        let err = ((h + released - h0) / h0).abs();
        if broke_at.is_none() {
            worst_before = worst_before.max(err);
        }
        worst = worst.max(err);
    }
    let n = broke_at.expect("the bond breaks");
    let f_max = 1e6 * st.model.geom[0].area;
    // It breaks where the spring force reaches σ_t·A_c: U ≈ F²/(2k).
    assert!(
        ((released - f_max * f_max / (2.0 * k)) / released).abs() < 1e-2,
        "released {released:e} J, F_max²/2k = {:e} J",
        f_max * f_max / (2.0 * k)
    );
    eprintln!("brittle bond: broke at step {n}, released {released:.4e} J, H drift before {worst_before:.2e}, balance {worst:.2e}");
    assert!(n > 100, "broke at step {n}");
    assert!(
        worst_before < 1e-9,
        "H drifts by {worst_before:e} before the break"
    );
    assert!(worst < 1e-6, "energy balance off by {worst:e}");
    // Afterwards the spheres fly apart freely: the bond carries nothing.
    assert_eq!(st.contact(0).normal.force[0], 0.0);
}

/// The stepper gives the same bits on one thread and on several.
#[test]
fn stepper_is_deterministic_across_thread_counts() {
    let scene = load(
        "elastic_packing.toml",
        &[
            "time.steps=300",
            "dynamics.damping=0.7",
            "specimen.width=\"16 mm\"",
            "specimen.thickness=\"16 mm\"",
            "specimen.height=\"16 mm\"",
        ],
    );
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        pool.install(|| {
            let mut st = stepper(&scene);
            for _ in 0..300 {
                st.step();
            }
            st.into_state()
        })
    };
    let one = run(1);
    let three = run(3);
    assert_eq!(one, three);
}
