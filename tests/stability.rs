//! The critical time step bound (`gkdem::dem::stability`) against the real
//! stability limit, bisected on small specimens: the reported Δt_c must be
//! at or below the measured limit (docs/DECISIONS.md, "The critical time
//! step"). Each probe starts from random particle velocities (every mode
//! excited, walls still) and counts a Δt as unstable when the kinetic
//! energy ever exceeds 10× its initial value (energy is only removed by
//! the damping; near the limit a stable leapfrog's half-step kinetic energy
//! can overshoot, which only makes the measured limit lower, i.e. the test
//! stricter).

#[path = "common/cli.rs"]
mod common;

use std::path::{Path, PathBuf};

use gkdem::dem::{self, CpuStepper};
use gkdem::scene::SceneKind;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

/// Steps per probe: long enough for a mode growing by 1 % per 100 steps to
/// show, short enough for a few seconds per specimen.
const PROBE_STEPS: usize = 2000;

struct Case {
    name: &'static str,
    scene: &'static str,
    overrides: Vec<String>,
}

fn cases() -> Vec<Case> {
    let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    vec![
        Case {
            name: "small notched mastic (shear, rotation, α = 0.7)",
            scene: "scenarios/studies/small_notched_gk_bilinear.toml",
            overrides: s(&[]),
        },
        Case {
            name: "small notched mastic (no rotation, no damping)",
            scene: "scenarios/studies/small_notched_gk_bilinear.toml",
            overrides: s(&["dynamics.rotation=false", "dynamics.damping=0.0"]),
        },
        Case {
            name: "small mixture, Case 4 laws (shear, rotation, α = 0.7)",
            scene: "scenarios/paper/mixture/case4_gk_bilinear_bsm.toml",
            overrides: s(&common::SMALL_MIXTURE),
        },
    ]
}

/// Initial and largest kinetic energy (sampled every 50 steps) of a probe at `dt`.
fn probe(case: &Case, specimen: &gkdem::specimen::Specimen, dt: f64) -> (f64, f64) {
    let mut value = gkdem::scene::read_toml(&root().join(case.scene)).expect("scene");
    if let Some(t) = value.get_mut("time").and_then(|t| t.as_table_mut()) {
        t.remove("end_strain");
    }
    let mut o = case.overrides.clone();
    o.extend([
        format!("time.dt={dt:e}"),
        "time.allow_unstable_dt=true".into(),
        "time.steps=1000000".into(),
        "loading.velocity=0.0".into(),
        "dynamics.initial_speed=1e-3".into(),
    ]);
    for a in &o {
        gkdem::scene::apply_override(case.scene, &mut value, a).expect("override");
    }
    let scene = gkdem::scene::from_value(&root().join(case.scene), value).expect("valid");
    let mut st = CpuStepper::new(dem::build(&scene, specimen).expect("model"));
    let e0 = st.kinetic_energy();
    let mut max = 0.0f64;
    for k in 0..PROBE_STEPS {
        st.step();
        if k % 50 == 49 {
            let e = st.kinetic_energy();
            if !e.is_finite() {
                return (e0, f64::INFINITY);
            }
            max = max.max(e);
        }
    }
    (e0, max)
}

fn unstable((e0, max): (f64, f64)) -> bool {
    max.is_nan() || max > 10.0 * e0
}

#[test]
fn the_reported_critical_step_is_below_the_measured_limit() {
    for case in cases() {
        let scene = gkdem::scene::load(&root().join(case.scene), &case.overrides).expect("scene");
        let SceneKind::Specimen(spec) = &scene.kind else {
            panic!("specimen")
        };
        let specimen = gkdem::specimen::generate(spec).expect("specimen");
        let model = dem::build(&scene, &specimen).expect("model");
        let bound = model.dt_critical.0;
        let old = dem::stability::single_particle_estimate(&model);
        let (mut lo, mut hi) = (0.5 * bound, 3.0 * bound);
        let at_lo = probe(&case, &specimen, lo);
        assert!(
            !unstable(at_lo),
            "{}: unstable at half the bound: {at_lo:?}",
            case.name
        );
        let at_hi = probe(&case, &specimen, hi);
        assert!(
            unstable(at_hi),
            "{}: stable at 3× the bound: {at_hi:?}",
            case.name
        );
        for _ in 0..7 {
            let mid = 0.5 * (lo + hi);
            let e = probe(&case, &specimen, mid);
            eprintln!(
                "  {:.4e} s: {:?} {}",
                mid,
                e,
                if unstable(e) { "unstable" } else { "stable" }
            );
            if unstable(e) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        eprintln!(
            "{}: {} particles, {} contacts: bound Δt_c = {bound:.4e} s, measured limit {lo:.4e}–{hi:.4e} s \
             (bound/limit = {:.3}); SPEC §7's single-particle estimate {old:.4e} s ({:.3} of the limit)",
            case.name,
            model.particles(),
            model.contacts(),
            bound / lo,
            old / lo
        );
        assert!(
            bound <= lo,
            "{}: reported Δt_c = {bound:e} s above the measured stability limit {lo:e}–{hi:e} s",
            case.name
        );
    }
}
