//! The SIMD contact pass (`src/dem/lanes.rs`) against the scalar reference:
//! bit for bit, on every SIMD level this CPU has, for specimens that damage,
//! soften and break within the steps run (GK-Bilinear mastic with shear and
//! rotation, GK-Brittle, and a mixture with three laws in one model), and
//! for one and several threads.

use std::path::Path;

#[path = "common/cli.rs"]
mod common;

use gkdem::dem::lanes::SimdLevel;
use gkdem::dem::{self, CpuStepper, Model, State};
use gkdem::scene::SceneKind;

/// A small notched specimen pulled fast enough to crack within ~400 steps.
fn model(scene: &str, extra: &[&str]) -> Model {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(scene);
    let mut o: Vec<String> = common::SMALL_SPECIMEN
        .iter()
        .map(|s| s.to_string())
        .collect();
    o.extend(extra.iter().map(|s| s.to_string()));
    let sc = gkdem::scene::load(&path, &o).expect("scene");
    let SceneKind::Specimen(spec) = &sc.kind else {
        panic!("specimen scene")
    };
    let specimen = gkdem::specimen::generate(spec).expect("specimen");
    dem::build(&sc, &specimen).expect("model")
}

fn run(model: &Model, level: SimdLevel, steps: u64) -> State {
    let mut st = CpuStepper::new(model.clone());
    st.set_simd_level(level).expect("supported");
    // Summaries name the loop that really ran.
    let adapter = gkdem::dem::Stepper::adapter(&st);
    assert!(
        adapter.contains(&format!("{} contact lanes", level.name())),
        "{adapter}"
    );
    for _ in 0..steps {
        st.step();
    }
    st.into_state()
}

fn bits(s: &State) -> Vec<u64> {
    let mut v: Vec<u64> = Vec::new();
    for p in s.x.iter().chain(&s.v).chain(&s.w) {
        v.extend(p.iter().map(|x| x.to_bits()));
    }
    for c in &s.contacts {
        v.extend(c.to_words().iter().map(|x| x.to_bits()));
    }
    v.push(s.wall_work.to_bits());
    v
}

/// Softening contacts (0 < D < 1) whose normal force sits at its cap
/// `(1 − D)·σ_t·A_c` and whose shear force sits at eq. 15's limit, within
/// rounding: the capped branches of the lanes' bilinear step.
fn at_caps(model: &Model, s: &State) -> (usize, usize) {
    let near = |a: f64, b: f64| b > 0.0 && (a - b).abs() <= 1e-9 * b;
    let (mut normal, mut shear) = (0, 0);
    for (c, st) in s.contacts.iter().enumerate() {
        let Some(strength) = model.law(c).strength() else {
            continue;
        };
        if st.broken || st.damage <= 0.0 {
            continue;
        }
        let area = model.geom[c].area;
        let intact = 1.0 - st.damage;
        let f_n = st.normal.force[0];
        normal += usize::from(near(f_n, intact * strength.tensile * area));
        let f_s = st.shear.force;
        let len = (f_s[0] * f_s[0] + f_s[1] * f_s[1] + f_s[2] * f_s[2]).sqrt();
        shear += usize::from(near(len, strength.shear_strength(area, intact, f_n)));
    }
    (normal, shear)
}

/// Broken contacts open at the end (`u_n ≥ 0`): the lanes step these
/// themselves (zero forces and history), the closed ones go scalar.
fn open_broken(s: &State) -> usize {
    s.contacts
        .iter()
        .filter(|c| c.broken && c.opening >= 0.0)
        .count()
}

/// The scalar reference's final state, after checking every level against it.
fn same_on_every_level(what: &str, model: &Model, steps: u64, must_break: bool) -> State {
    let reference = run(model, SimdLevel::Scalar, steps);
    if model
        .laws
        .iter()
        .flatten()
        .any(|l| matches!(l.damage, gkdem::law::Damage::Bilinear(..)))
    {
        let (normal, shear) = at_caps(model, &reference);
        eprintln!(
            "{what}: {normal} softening contacts at the normal cap, {shear} at the shear cap"
        );
        assert!(
            normal > 0 && shear > 0,
            "{what}: the capped branches were not reached"
        );
    }
    let damaged = reference.contacts.iter().filter(|c| c.damage > 0.0).count();
    let broken = reference.contacts.iter().filter(|c| c.broken).count();
    let max_d = reference
        .contacts
        .iter()
        .map(|c| c.damage)
        .fold(0.0, f64::max);
    eprintln!(
        "{what}: {} contacts, {damaged} damaged (max D {max_d:.3}), {broken} broken after {steps} steps; levels {:?}",
        model.contacts(),
        SimdLevel::available()
    );
    // The comparison means something only if the rare paths were taken.
    assert!(
        damaged > 0 && (broken > 0 || !must_break),
        "{what}: no damage reached"
    );
    let want = bits(&reference);
    for level in SimdLevel::available() {
        let got = run(model, level, steps);
        let diff = bits(&got).iter().zip(&want).filter(|(a, b)| a != b).count();
        assert_eq!(diff, 0, "{what}: {} words differ at {level:?}", diff);
    }
    reference
}

#[test]
fn bilinear_mastic_with_shear_and_rotation_is_bit_identical_on_every_level() {
    let m = model("scenarios/studies/small_notched_gk_bilinear.toml", &[]);
    assert!(m.shear && m.dynamics.rotation);
    same_on_every_level("GK-Bilinear", &m, 1500, false);
}

#[test]
fn brittle_mastic_is_bit_identical_on_every_level() {
    let m = model("scenarios/paper/mastic/reduced_gk_brittle.toml", &[]);
    let end = same_on_every_level("GK-Brittle", &m, 400, true);
    assert!(open_broken(&end) > 0, "no open broken contact on the lanes");
}

#[test]
fn bilinear_mastic_past_its_breaks_is_bit_identical_on_every_level() {
    // Four times the pull of the test above: contacts reach D = 1, break and
    // open, so the lanes' broken-and-open path of a softening law runs
    // (its largest displacements and damage must stay as they were).
    let m = model(
        "scenarios/studies/small_notched_gk_bilinear.toml",
        &["loading.velocity=\"2.0 m/s\""],
    );
    let end = same_on_every_level("GK-Bilinear, broken", &m, 1500, true);
    assert!(open_broken(&end) > 0, "no open broken contact on the lanes");
}

#[test]
fn mixture_with_three_laws_is_bit_identical_on_every_level() {
    // The small mixture of tests/stability.rs: aggregate–aggregate (BSM),
    // aggregate–mastic and mastic–mastic (GK-Bilinear) laws in one model.
    let mut extra = common::SMALL_MIXTURE.to_vec();
    extra.push("loading.velocity=\"1.0 m/s\"");
    let m = model("scenarios/paper/mixture/case4_gk_bilinear_bsm.toml", &extra);
    same_on_every_level("mixture Case 4", &m, 500, false);
}

#[test]
fn the_simd_pass_does_not_depend_on_the_thread_count() {
    let m = model("scenarios/studies/small_notched_gk_bilinear.toml", &[]);
    let level = *SimdLevel::available().last().expect("a level");
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool")
        .install(|| run(&m, level, 200));
    let three = rayon::ThreadPoolBuilder::new()
        .num_threads(3)
        .build()
        .expect("pool")
        .install(|| run(&m, level, 200));
    assert!(bits(&one) == bits(&three));
}
