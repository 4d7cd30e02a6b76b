//! Physics checks written once and run on every backend and precision this
//! machine has (the CubeCL habit): the f64 CPU reference always, the GPU at
//! f32 and f64 when an adapter (and SHADER_F64) is there. Each check is a
//! closed form or a conservation law, not another backend's output, and a
//! failure names the backend, the index, what it got, what it wanted and
//! the tolerance.
#![allow(clippy::needless_range_loop)] // particle indices across parallel arrays

use std::path::Path;

use gkdem::dem::{self, CpuStepper, Model, State, Stepper};
use gkdem::gpu::{Gpu, GpuStepper, Precision};
use gkdem::scene::SceneKind;

/// A backend: its name and the tolerance scale of its precision.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Cpu,
    Gpu(Precision),
}

impl Kind {
    fn name(self) -> String {
        match self {
            Kind::Cpu => "cpu f64".into(),
            Kind::Gpu(p) => format!("gpu {}", p.name()),
        }
    }
    /// `(f64 tolerance, f32 tolerance)` → this backend's.
    fn tol(self, f64_tol: f64, f32_tol: f64) -> f64 {
        match self {
            Kind::Gpu(Precision::F32) => f32_tol,
            _ => f64_tol,
        }
    }
}

/// The GPUs of this machine, opened once per check (or none).
fn gpus() -> Vec<(Precision, Gpu)> {
    let require = std::env::var_os("GKDEM_REQUIRE_GPU").is_some();
    let mut out = Vec::new();
    for p in [Precision::F32, Precision::F64] {
        match gkdem::gpu::open(p) {
            Ok(g) if p == Precision::F64 && !g.has_f64 => {
                eprintln!("skipped gpu f64: {} has no SHADER_F64", g.info.name)
            }
            Ok(g) => out.push((p, g)),
            Err(e) if require => panic!("GKDEM_REQUIRE_GPU is set but: {e}"),
            Err(e) => eprintln!("skipped gpu {}: {e}", p.name()),
        }
    }
    out
}

/// Run `check` on a stepper of `model` from `state` on every backend.
fn on_every_backend(model: &Model, state: &State, check: impl Fn(Kind, &mut dyn Stepper)) {
    let mut cpu = CpuStepper::new(model.clone());
    cpu.set_state(state.clone());
    check(Kind::Cpu, &mut cpu);
    for (p, g) in gpus() {
        let mut st = GpuStepper::new(&g, model.clone(), state, p).expect("upload");
        check(Kind::Gpu(p), &mut st);
    }
}

#[track_caller]
fn assert_close(kind: Kind, what: &str, index: usize, got: f64, want: f64, tol: f64, scale: f64) {
    let err = (got - want).abs() / scale;
    assert!(
        err <= tol,
        "{}: {what}[{index}]: got {got:e}, want {want:e}, tolerance {tol:e} of {scale:e} (error {err:e})",
        kind.name()
    );
}

fn verify_model(name: &str, overrides: &[&str]) -> Model {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios/verify")
        .join(name);
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let scene = gkdem::scene::load(&path, &o).expect("verification scene");
    let SceneKind::Specimen(spec) = &scene.kind else {
        panic!("a specimen scene")
    };
    dem::build(&scene, &gkdem::specimen::generate(spec).expect("specimen")).expect("model")
}

/// One step from an affine strain ε of a bonded simple-cubic lattice: the
/// wall stress is (k/d)·ε at both walls and every bond along z carries
/// k·ε·d, the others nothing (σ = E·ε, exact).
#[test]
fn lattice_under_affine_strain_carries_the_exact_stress_on_every_backend() {
    let m = verify_model("lattice_affine.toml", &[]);
    let (d, e_mod) = (2e-3, 1e9);
    let k = e_mod * d;
    let eps = m.velocity * m.dt / m.height;
    let mut state = CpuStepper::new(m.clone()).into_state();
    state.step = 1;
    state.x = m
        .reference
        .iter()
        .map(|p| [p[0], p[1], p[2] * (1.0 + eps)])
        .collect();
    state.v = m
        .reference
        .iter()
        .map(|p| [0.0, 0.0, eps * p[2] / m.dt])
        .collect();
    let sigma = k / d * eps;
    let f_bond = k * eps * d;
    on_every_backend(&m, &state, |kind, st| {
        let mut forces = Vec::new();
        st.advance(1, &mut forces).expect("step");
        let tol = kind.tol(1e-10, 1e-5);
        let f = forces[0];
        let (top, bottom) = (f.top / m.area_gross, f.bottom / m.area_gross);
        assert_close(kind, "top wall stress", 0, top, sigma, tol, sigma);
        assert_close(kind, "bottom wall stress", 0, bottom, sigma, tol, sigma);
        let (model, after) = st.parts().expect("state");
        for (c, cs) in after.contacts.iter().enumerate() {
            let [i, j] = model.pair[c];
            let dz = model.reference[j as usize][2] - model.reference[i as usize][2];
            let want = if dz.abs() > 0.5 * d { f_bond } else { 0.0 };
            let got = cs.normal.force[0].abs();
            assert_close(kind, "bond force", c, got, want, tol, f_bond);
        }
        eprintln!(
            "{}: lattice σ/(k/d·ε) − 1 = {:.2e}",
            kind.name(),
            top / sigma - 1.0
        );
    });
}

/// An undamped elastic packing (shear and rotation) conserves kinetic plus
/// elastic energy: |E − E0|/E0 stays small over 400 steps.
#[test]
fn undamped_elastic_packing_conserves_energy_on_every_backend() {
    let m = verify_model("elastic_packing.toml", &[]);
    let start = CpuStepper::new(m.clone()).into_state();
    on_every_backend(&m, &start, |kind, st| {
        let mut forces = Vec::new();
        let mut e0 = None;
        let mut worst: f64 = 0.0;
        let (_, s) = st.parts().expect("state");
        let mut v_prev = s.v.clone();
        let mut w_prev = s.w.clone();
        for n in 0..400 {
            let (_, before) = st.parts().expect("state");
            let x_n = before.x.clone();
            st.advance(1, &mut forces).expect("step");
            let (model, s) = st.parts().expect("state");
            // Kinetic energy at the full step: the mean of the half steps;
            // the contact forces a step stores are those of x_n.
            let mut ke = 0.0;
            for p in 0..model.particles() {
                for q in 0..3 {
                    let v = 0.5 * (v_prev[p][q] + s.v[p][q]);
                    let w = 0.5 * (w_prev[p][q] + s.w[p][q]);
                    ke += 0.5 * model.mass[p] * v * v + 0.5 * model.inertia[p] * w * w;
                }
            }
            // The walls are still (velocity 0): the top wall at 0.
            let e = ke + dem::state::elastic_energy(model, &s.contacts, &x_n, 0.0);
            let e0 = *e0.get_or_insert(e);
            worst = worst.max(((e - e0) / e0).abs());
            assert_close(kind, "energy", n, e, e0, kind.tol(1e-4, 1e-3), e0);
            v_prev.clone_from(&s.v);
            w_prev.clone_from(&s.w);
        }
        eprintln!(
            "{}: packing |ΔE|/E ≤ {worst:.2e} over 400 steps",
            kind.name()
        );
    });
}

/// Two runs of the same backend from the same state give the same bits.
#[test]
fn every_backend_is_deterministic() {
    let m = verify_model("elastic_packing.toml", &["dynamics.damping=0.7"]);
    let start = CpuStepper::new(m.clone()).into_state();
    let runs = std::cell::RefCell::new(Vec::<(Kind, State)>::new());
    for _ in 0..2 {
        on_every_backend(&m, &start, |kind, st| {
            let mut forces = Vec::new();
            st.advance(300, &mut forces).expect("steps");
            let (_, s) = st.parts().expect("state");
            runs.borrow_mut().push((kind, s.clone()));
        });
    }
    let runs = runs.into_inner();
    let half = runs.len() / 2;
    for (a, b) in runs[..half].iter().zip(&runs[half..]) {
        assert_eq!(a.0, b.0);
        assert!(a.1 == b.1, "{}: two runs differ", a.0.name());
    }
}
