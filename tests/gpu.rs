//! The GPU path against the CPU reference (issue 5). Without an adapter the
//! tests say so and pass, unless `GKDEM_REQUIRE_GPU=1` (CI sets it, with
//! lavapipe installed), which turns a missing adapter into a failure.
#![allow(clippy::field_reassign_with_default, clippy::needless_range_loop)]

#[path = "common/cli.rs"]
mod common;
use gkdem::gpu::kernel::{step_laws, LawCase};
use gkdem::gpu::{self, Gpu, Precision};
use gkdem::law::{
    step_contact, ContactGeometry, ContactIncrement, ContactLaw, ContactState, Damage,
    FractureEnergy, GkParameters, KelvinUnit, LawKind, Scheme, Strength,
};
use rand::{Rng, SeedableRng};

/// The repository root: `GKDEM_ROOT` when a prebuilt test binary runs
/// elsewhere (scripts/gpu-check.sh), else the crate's directory.
fn root() -> std::path::PathBuf {
    std::env::var_os("GKDEM_ROOT")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")))
}

fn open(precision: Precision) -> Option<Gpu> {
    match gpu::open(precision) {
        Ok(g) => Some(g),
        Err(e) => {
            if std::env::var("GKDEM_REQUIRE_GPU").as_deref() == Ok("1") {
                panic!("GKDEM_REQUIRE_GPU=1 but no usable GPU: {e}");
            }
            eprintln!("skipped: {e}");
            None
        }
    }
}

/// Table 8's GK material.
fn table8() -> GkParameters {
    let k = |e: f64, c: f64| KelvinUnit {
        modulus: e * 1e3,
        viscosity: c * 1e3,
    };
    GkParameters::new(
        3.12e9,
        Some(3.14e8),
        &[k(1.90e5, 6.71e6), k(8.00e5, 4.27e6), k(2.15e7, 8.36e5)],
    )
    .expect("three units")
}

fn law(kind: LawKind, gk: GkParameters, damage: Damage, alpha: f64) -> ContactLaw {
    ContactLaw {
        kind,
        gk: gk.coefficients(3.77e-7, Scheme::Paper),
        shear_ratio: alpha,
        damage,
        friction: 0.5,
        inv_shear_ratio: if alpha > 0.0 { 1.0 / alpha } else { 0.0 },
    }
}

/// Every law of SPEC §4–5, with shear (α = 0.1) and, for GK-Bilinear, without.
fn laws() -> Vec<ContactLaw> {
    let s = Strength {
        tensile: 6.12e6,
        cohesion: 24.48e6,
        friction: 0.5,
    };
    let g = FractureEnergy {
        mode_i: 350.0,
        mode_ii: 56440.0,
    };
    let e = GkParameters::elastic(61e9);
    vec![
        law(LawKind::Gk, table8(), Damage::None, 0.1),
        law(LawKind::GkBrittle, table8(), Damage::Brittle(s), 0.1),
        law(LawKind::GkBilinear, table8(), Damage::Bilinear(s, g), 0.1),
        law(LawKind::GkBilinear, table8(), Damage::Bilinear(s, g), 0.0),
        law(LawKind::Brm, e, Damage::Brittle(s), 0.1),
        law(LawKind::BrmNt, e, Damage::NoCohesion, 0.1),
        law(LawKind::Bsm, e, Damage::Bilinear(s, g), 0.1),
        law(LawKind::Elastic, e, Damage::None, 0.1),
    ]
}

/// Round a value to f32 (the GPU's inputs at f32).
fn r32(v: f64) -> f64 {
    f64::from(v as f32)
}

/// Random but plausible states and increments for `law`: forces of the
/// order of the strength, some contacts softened, some broken.
fn cases(laws: &[ContactLaw], per_law: usize, round: bool) -> Vec<LawCase> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(42);
    let q = |v: f64| if round { r32(v) } else { v };
    let mut out = Vec::new();
    for (li, l) in laws.iter().enumerate() {
        for _ in 0..per_law {
            let area = q(rng.random_range(1.0e-6..4.0e-6));
            let scale = q(1.88 * area / rng.random_range(1.5e-3..2.0e-3));
            let geom = ContactGeometry {
                scale,
                area,
                inv_scale: q(1.0 / scale),
            };
            let k = l.gk.maxwell_stiffness(scale);
            let f_max = 6.12e6 * area;
            let mut st = ContactState::default();
            st.opening = q(rng.random_range(-0.5..1.2) * f_max / k);
            st.normal.force[0] = q(rng.random_range(-0.8..0.95) * f_max);
            for i in 0..l.gk.n_kelvin {
                st.normal.kelvin[i][0] = q(rng.random_range(-1.0..1.0) * 0.2 * f_max / k);
                for d in 0..3 {
                    st.shear.kelvin[i][d] = q(rng.random_range(-1.0..1.0) * 0.5 * f_max / k);
                }
            }
            if l.has_shear() {
                for d in 0..3 {
                    st.shear.force[d] = q(rng.random_range(-1.0..1.0) * 0.3 * f_max);
                    st.shear_displacement[d] = q(rng.random_range(-1.0..1.0) * 3.0 * f_max / k);
                }
            }
            st.max_opening = q(st.opening.max(0.0) * rng.random_range(1.0..1.5));
            let sd = st.shear_displacement;
            st.max_shear = q((sd[0] * sd[0] + sd[1] * sd[1] + sd[2] * sd[2]).sqrt() * 1.2);
            if l.damage_capable() {
                match rng.random_range(0..10) {
                    0 => {
                        st.broken = true;
                        st.damage = 1.0;
                    }
                    1..=3 if matches!(l.damage, Damage::Bilinear(..)) => {
                        st.damage = q(rng.random_range(0.0..0.99));
                    }
                    _ => {}
                }
            }
            let big = rng.random_range(0..8) == 0;
            let span = if big {
                0.3 * f_max / k
            } else {
                2e-3 * f_max / k
            };
            let inc = ContactIncrement {
                normal: q(rng.random_range(-1.0..1.0) * span),
                shear: if l.has_shear() {
                    [0, 1, 2].map(|_| q(rng.random_range(-1.0..1.0) * span))
                } else {
                    [0.0; 3]
                },
            };
            out.push(LawCase {
                law: li,
                geom,
                state: st,
                inc,
            });
        }
    }
    out
}

/// The largest difference of every state field, relative to that field's
/// scale over all cases of the law.
fn compare(laws: &[ContactLaw], cases: &[LawCase], gpu: &[ContactState], tol: f64) -> (f64, usize) {
    let mut worst: f64 = 0.0;
    let mut bad = 0;
    for li in 0..laws.len() {
        let idx: Vec<usize> = (0..cases.len()).filter(|&c| cases[c].law == li).collect();
        let cpu: Vec<ContactState> = idx
            .iter()
            .map(|&c| {
                let mut s = cases[c].state;
                step_contact(&laws[li], &cases[c].geom, &mut s, &cases[c].inc);
                s
            })
            .collect();
        let fields = |s: &ContactState| -> Vec<f64> {
            let mut v = vec![
                s.normal.force[0],
                s.opening,
                s.max_opening,
                s.damage,
                s.max_shear,
            ];
            v.extend(s.normal.kelvin.iter().map(|k| k[0]));
            v.extend_from_slice(&s.shear.force);
            v.extend_from_slice(&s.shear_displacement);
            for k in &s.shear.kelvin {
                v.extend_from_slice(k);
            }
            v
        };
        let nf = fields(&cpu[0]).len();
        let mut scale = vec![0.0f64; nf];
        for s in &cpu {
            for (a, b) in scale.iter_mut().zip(fields(s)) {
                *a = a.max(b.abs());
            }
        }
        for (n, &c) in idx.iter().enumerate() {
            let a = fields(&cpu[n]);
            let b = fields(&gpu[c]);
            let mut case_worst: f64 = 0.0;
            for f in 0..nf {
                if scale[f] > 0.0 {
                    case_worst = case_worst.max((a[f] - b[f]).abs() / scale[f]);
                }
            }
            if cpu[n].broken != gpu[c].broken {
                case_worst = case_worst.max(1.0);
            }
            if case_worst > tol {
                bad += 1;
            }
            worst = worst.max(case_worst);
        }
    }
    (worst, bad)
}

#[test]
fn law_kernel_f64_matches_the_cpu_to_1e_12() {
    let Some(g) = open(Precision::F64) else {
        return;
    };
    if !g.has_f64 {
        eprintln!("skipped: {} has no SHADER_F64", g.info.name);
        return;
    }
    let laws = laws();
    let cases = cases(&laws, 1250, false);
    assert!(cases.len() >= 10_000);
    let out = step_laws(&g, Precision::F64, &laws, &cases).expect("kernel runs");
    let (worst, bad) = compare(&laws, &cases, &out, 1e-12);
    eprintln!(
        "f64 kernel: {} cases, worst relative difference {worst:.3e}",
        cases.len()
    );
    assert_eq!(bad, 0, "{bad} cases beyond 1e-12 (worst {worst:e})");
}

#[test]
fn law_kernel_f32_matches_the_cpu_to_f32_rounding() {
    let Some(g) = open(Precision::F32) else {
        return;
    };
    let laws = laws();
    // Inputs rounded to f32 for both, so only the arithmetic differs.
    let cases = cases(&laws, 1250, true);
    let out = step_laws(&g, Precision::F32, &laws, &cases).expect("kernel runs");
    // A few hundred f32 roundings of O(1) relative error each; decisions
    // taken within f32 rounding of a threshold (break or not, cap or not)
    // may differ: allow them in at most 0.5 % of the cases.
    let (worst, bad) = compare(&laws, &cases, &out, 2e-4);
    eprintln!(
        "f32 kernel: {} cases, {bad} beyond 2e-4 of the field scale, worst {worst:.3e}",
        cases.len()
    );
    assert!(
        bad * 200 <= cases.len(),
        "{bad} of {} cases beyond 2e-4",
        cases.len()
    );
}

/// A small notched mastic (about 1,300 particles) of `law`, pulled fast.
fn small_model_of(law: &str, extra: &[&str]) -> gkdem::dem::Model {
    let path = root().join(format!("scenarios/paper/mastic/reduced_{law}.toml"));
    let mut o: Vec<String> = [
        "specimen.width=\"20 mm\"",
        "specimen.height=\"30 mm\"",
        "specimen.notch_depth=\"3 mm\"",
        "specimen.notch_height=\"3 mm\"",
        "loading.velocity=\"0.5 m/s\"",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    o.extend(extra.iter().map(|s| s.to_string()));
    let sc = gkdem::scene::load(&path, &o).expect("scene");
    let gkdem::scene::SceneKind::Specimen(spec) = &sc.kind else {
        panic!("specimen")
    };
    let s = gkdem::specimen::generate(spec).expect("specimen");
    gkdem::dem::build(&sc, &s).expect("model")
}

fn small_model(extra: &[&str]) -> gkdem::dem::Model {
    small_model_of("gk_brittle", extra)
}

fn max_force_diff(a: &gkdem::dem::State, b: &gkdem::dem::State) -> (f64, f64) {
    gkdem::study::shared_state::force_difference(a, b)
}

/// The 1- and 100-step force checks of [`specimen_cross_check`] on the
/// small specimen with `extra` overrides: forces compared before anything
/// breaks and without local damping.
fn force_cross_check(g: &Gpu, precision: Precision, extra: &[&str], tol_1: f64, tol_100: f64) {
    // Forces are compared before anything breaks and without local damping:
    // both are discontinuous (a break decided within rounding of the
    // strength; α·|F|·sign(v) jumps by 2α|F| when rounding flips the sign
    // of a velocity near zero), so they amplify rounding differences to
    // O(F) within a few steps. The peak is compared after a full damped run
    // to failure.
    let mut overrides = vec!["loading.velocity=\"0.05 m/s\"", "dynamics.damping=0.0"];
    overrides.extend_from_slice(extra);
    let slow = small_model(&overrides);
    assert!(
        (1000..2000).contains(&slow.particles()),
        "{} particles",
        slow.particles()
    );
    let mut cpu = gkdem::dem::CpuStepper::new(slow.clone());
    // Load it first, so every contact carries force and history.
    for _ in 0..150 {
        cpu.step();
    }
    let start = cpu.state().clone();
    let mut gpu = gkdem::gpu::GpuStepper::new(g, slow, &start, precision).expect("upload");
    cpu.step();
    gpu.advance(1).expect("step");
    let (d1, f1) = max_force_diff(cpu.state(), &gpu.read_state().expect("read"));
    for _ in 0..99 {
        cpu.step();
    }
    gpu.advance(99).expect("steps");
    let (d100, f100) = max_force_diff(cpu.state(), &gpu.read_state().expect("read"));
    eprintln!(
        "{}: after 1 step max |ΔF|/max|F| = {:.2e}, after 100 steps {:.2e}",
        precision.name(),
        d1 / f1,
        d100 / f100
    );
    assert!(
        f1 > 0.0 && d1 <= tol_1 * f1,
        "after one step {d1:e} of {f1:e} N"
    );
    assert!(
        d100 <= tol_100 * f100,
        "after 100 steps {d100:e} of {f100:e} N"
    );
    assert!(
        !cpu.state().contacts.iter().any(|c| c.broken),
        "nothing may break yet"
    );
}

/// GPU against CPU on a small notched specimen: forces after one step and
/// after 100 steps from the same loaded state, and the peak stress of a run.
fn specimen_cross_check(precision: Precision, tol_1: f64, tol_100: f64, tol_peak: f64) {
    let Some(g) = open(Precision::F32) else {
        return;
    };
    if precision.needs_f64() && !g.has_f64 {
        eprintln!("skipped: no SHADER_F64");
        return;
    }
    force_cross_check(&g, precision, &[], tol_1, tol_100);
    // A whole damped run from rest to past the peak. GK-Bilinear: a brittle
    // cascade is chaotic (its peak moves by 1–2 % between any two roundings,
    // f64 included), softening is not.
    let model = small_model_of("gk_bilinear", &["loading.velocity=\"0.1 m/s\""]);
    let steps = 3000;
    let mut cpu = gkdem::dem::CpuStepper::new(model.clone());
    let peak_cpu = (0..steps).map(|_| cpu.step().top).fold(0.0, f64::max);
    let start = gkdem::dem::CpuStepper::new(model.clone()).into_state();
    let mut gpu = gkdem::gpu::GpuStepper::new(&g, model, &start, precision).expect("upload");
    let peak_gpu = gpu
        .advance(steps)
        .expect("run")
        .iter()
        .map(|f| f.top)
        .fold(0.0, f64::max);
    let rel = (peak_gpu - peak_cpu).abs() / peak_cpu;
    eprintln!(
        "{}: peak wall force CPU {peak_cpu:.6e} N, GPU {peak_gpu:.6e} N, rel {rel:.2e}",
        precision.name()
    );
    assert!(rel <= tol_peak, "peak differs by {rel:e}");
    let damaged = cpu
        .state()
        .contacts
        .iter()
        .filter(|c| c.damage > 0.0)
        .count();
    assert!(damaged > 0, "the run should damage contacts by its peak");
}

#[test]
fn small_specimen_gpu_f32_matches_the_cpu() {
    specimen_cross_check(Precision::F32, 1e-5, 1e-4, 1e-2);
}

#[test]
fn small_specimen_gpu_f64_matches_the_cpu() {
    specimen_cross_check(Precision::F64, 1e-12, 1e-9, 1e-2);
}

#[test]
fn small_specimen_gpu_mixed_matches_the_cpu() {
    // Measured on lavapipe: 1.1e-8 after one step, 2.0e-7 after 100, the
    // damped peak 2.7e-5.
    specimen_cross_check(Precision::Mixed, 1e-6, 1e-5, 1e-2);
}

/// Without rotation the gather record is the force alone (3 words a
/// contact) and no arm ratio is bound: the same force checks at every
/// precision.
#[test]
fn small_specimen_without_rotation_matches_the_cpu() {
    let Some(g) = open(Precision::F32) else {
        return;
    };
    for (precision, tol_1, tol_100) in [
        (Precision::F32, 1e-5, 1e-4),
        (Precision::Mixed, 1e-6, 1e-5),
        (Precision::F64, 1e-12, 1e-9),
    ] {
        if precision.needs_f64() && !g.has_f64 {
            eprintln!("skipped {}: no SHADER_F64", precision.name());
            continue;
        }
        force_cross_check(&g, precision, &["dynamics.rotation=false"], tol_1, tol_100);
    }
}

#[test]
fn two_gpu_runs_give_identical_results() {
    let Some(g) = open(Precision::F32) else {
        return;
    };
    let model = small_model(&["dynamics.damping=0.7"]);
    let start = gkdem::dem::CpuStepper::new(model.clone()).into_state();
    let run = || {
        let mut s =
            gkdem::gpu::GpuStepper::new(&g, model.clone(), &start, Precision::F32).expect("upload");
        let f = s.advance(300).expect("run");
        (f, s.read_state().expect("read"))
    };
    let (fa, a) = run();
    let (fb, b) = run();
    assert_eq!(fa, fb);
    assert_eq!(a, b);
}

fn two_particle(
    scene: &str,
    backend: gkdem::run::Backend,
    precision: Precision,
    extra: &[&str],
) -> gkdem::run::Summary {
    let path = root().join("scenarios/paper/two_particle").join(scene);
    let o: Vec<String> = extra.iter().map(|s| s.to_string()).collect();
    let sc = gkdem::scene::load(&path, &o).expect("scene");
    let dir = tempfile::tempdir().expect("tempdir");
    let opts = gkdem::run::RunOptions {
        backend,
        precision,
        quiet: true,
        out_dir: Some(dir.path().to_path_buf()),
        ..Default::default()
    };
    gkdem::run::run_scene(&sc, &opts).expect("runs").summary
}

/// Both two-particle scenes: GPU f64 equals the CPU to 1e-9 (same break
/// step), GPU f32 within 0.1 % of the peak. The GK-Brittle scene at
/// 2e-5 m/s creeps towards a steady stress 1 % above its strength, which
/// f32 cannot resolve (it stays 1.5 % below, never breaking): f32 is checked
/// at Figure 6's 8e-5 m/s instead, and the error-vs-time study reports the
/// slow case.
#[test]
fn two_particle_scenes_on_the_gpu_match_the_cpu() {
    let Some(g) = open(Precision::F32) else {
        return;
    };
    use gkdem::run::Backend::{Cpu, Gpu};
    for (scene, extra) in [("gk_bilinear.toml", &[][..]), ("gk_brittle.toml", &[][..])] {
        let cpu = two_particle(scene, Cpu, Precision::F64, extra);
        if g.has_f64 {
            let gpu = two_particle(scene, Gpu, Precision::F64, extra);
            let rel = (gpu.peak_stress_pa - cpu.peak_stress_pa).abs() / cpu.peak_stress_pa;
            eprintln!(
                "{scene} f64: peak {:.6} vs {:.6} MPa, rel {rel:.1e}",
                gpu.peak_stress_pa / 1e6,
                cpu.peak_stress_pa / 1e6
            );
            assert!(rel < 1e-9, "{scene}: f64 peak off by {rel:e}");
            assert_eq!(gpu.steps, cpu.steps, "{scene}: f64 break step");
        }
    }
    for (scene, extra) in [
        ("gk_bilinear.toml", &[][..]),
        ("gk_brittle.toml", &["loading.velocity=\"8e-5 m/s\""][..]),
    ] {
        let cpu = two_particle(scene, Cpu, Precision::F64, extra);
        let gpu = two_particle(scene, Gpu, Precision::F32, extra);
        let rel = (gpu.peak_stress_pa - cpu.peak_stress_pa).abs() / cpu.peak_stress_pa;
        let rel_strain = (gpu.strain_at_peak - cpu.strain_at_peak).abs() / cpu.strain_at_peak;
        eprintln!(
            "{scene} f32: peak {:.6} vs {:.6} MPa (rel {rel:.1e}), strain at peak rel {rel_strain:.1e}",
            gpu.peak_stress_pa / 1e6,
            cpu.peak_stress_pa / 1e6
        );
        assert!(rel < 1e-3, "{scene}: f32 peak off by {rel:e}");
        assert!(
            rel_strain < 1e-2,
            "{scene}: f32 strain at peak off by {rel_strain:e}"
        );
    }
}

/// Mixed precision resolves what f32 cannot: the GK-Brittle scene at the
/// paper's 2e-5 m/s, whose stress creeps to 1 % above the strength (f32
/// stays 1.5 % below and never breaks), and the GK-Bilinear scene, both
/// against the CPU f64 reference on the peak, its strain and the step the
/// contact breaks.
#[test]
fn two_particle_scenes_at_mixed_precision_match_the_cpu() {
    let Some(g) = open(Precision::F32) else {
        return;
    };
    if !g.has_f64 {
        eprintln!("skipped: no SHADER_F64");
        return;
    }
    use gkdem::run::Backend::{Cpu, Gpu};
    for scene in ["gk_bilinear.toml", "gk_brittle.toml"] {
        let cpu = two_particle(scene, Cpu, Precision::F64, &[]);
        let gpu = two_particle(scene, Gpu, Precision::Mixed, &[]);
        let rel = (gpu.peak_stress_pa - cpu.peak_stress_pa).abs() / cpu.peak_stress_pa;
        let rel_strain = (gpu.strain_at_peak - cpu.strain_at_peak).abs() / cpu.strain_at_peak;
        let rel_steps = (gpu.steps as f64 - cpu.steps as f64).abs() / cpu.steps as f64;
        eprintln!(
            "{scene} mixed: peak {:.7} vs {:.7} MPa (rel {rel:.1e}), strain at peak rel {rel_strain:.1e}, steps {} vs {}",
            gpu.peak_stress_pa / 1e6,
            cpu.peak_stress_pa / 1e6,
            gpu.steps,
            cpu.steps
        );
        assert!(rel < 1e-5, "{scene}: mixed peak off by {rel:e}");
        assert!(
            rel_strain < 1e-4,
            "{scene}: mixed strain at peak off by {rel_strain:e}"
        );
        assert!(
            rel_steps < 1e-4,
            "{scene}: mixed ran {} steps, the CPU {}",
            gpu.steps,
            cpu.steps
        );
    }
}

/// A small mixture (Case 4: GK-Bilinear mastic contacts, BSM between
/// aggregates, elastic walls of two moduli) exercises the law table with
/// three laws: forces after one and 100 undamped steps against the CPU.
#[test]
fn small_mixture_with_three_laws_matches_the_cpu() {
    let path = root().join("scenarios/paper/mixture/case4_gk_bilinear_bsm.toml");
    let o: Vec<String> = common::SMALL_MIXTURE
        .iter()
        .chain(&["loading.velocity=\"0.05 m/s\"", "dynamics.damping=0.0"])
        .map(|s| s.to_string())
        .collect();
    let sc = gkdem::scene::load(&path, &o).expect("scene");
    let gkdem::scene::SceneKind::Specimen(spec) = &sc.kind else {
        panic!("specimen")
    };
    let model =
        gkdem::dem::build(&sc, &gkdem::specimen::generate(spec).expect("specimen")).expect("model");
    assert_eq!(model.laws.iter().flatten().count(), 3, "three contact laws");
    for (precision, tol_1, tol_100) in [(Precision::F32, 1e-5, 1e-4), (Precision::F64, 1e-12, 1e-9)]
    {
        let Some(g) = open(precision) else { return };
        if precision == Precision::F64 && !g.has_f64 {
            continue;
        }
        let mut cpu = gkdem::dem::CpuStepper::new(model.clone());
        for _ in 0..100 {
            cpu.step();
        }
        let mut gpu =
            gkdem::gpu::GpuStepper::new(&g, model.clone(), cpu.state(), precision).expect("upload");
        cpu.step();
        gpu.advance(1).expect("step");
        let (d1, f1) = max_force_diff(cpu.state(), &gpu.read_state().expect("read"));
        for _ in 0..99 {
            cpu.step();
        }
        gpu.advance(99).expect("steps");
        let (d100, f100) = max_force_diff(cpu.state(), &gpu.read_state().expect("read"));
        eprintln!(
            "mixture {}: after 1 step {:.2e}, after 100 steps {:.2e} of max |F|",
            precision.name(),
            d1 / f1,
            d100 / f100
        );
        assert!(d1 <= tol_1 * f1 && d100 <= tol_100 * f100);
    }
}

/// The traffic model behind `gkdem bench --backend gpu`'s
/// `bytes_per_contact_step`: at least every per-contact stream the contact
/// pass reads and writes (a floor computed here by hand from the layout),
/// f64 close to twice f32, and the two dispatches of a step.
#[test]
fn bytes_per_contact_step_follow_the_bound_buffers() {
    let model = small_model_of("gk_bilinear", &[]);
    let start = gkdem::dem::CpuStepper::new(model.clone()).into_state();
    let mut per = Vec::new();
    for p in [Precision::F32, Precision::F64] {
        let Some(g) = open(p) else {
            return;
        };
        if p == Precision::F64 && !g.has_f64 {
            eprintln!("skipped: no SHADER_F64");
            return;
        }
        let s = gkdem::gpu::GpuStepper::new(&g, model.clone(), &start, p).expect("upload");
        let b = s.bytes_per_contact_step();
        // Floor: the contact state (F_n, u_n, max u_n, max |u_s|; K = 3
        // normal Kelvin; F_s, the shear displacement and 3 shear Kelvin
        // vectors, 2 components each in the contact plane) read and
        // written, the gather record (force, one side's torque, the arm
        // ratio) written once and read from both ends (6 + 7 words), two
        // particles' x, v, ω read: in words of this precision.
        let words = 2.0 * (4.0 + 3.0 + 5.0 * 2.0) + (7.0 + 13.0) + 2.0 * 9.0;
        let floor = words * p.size() as f64;
        assert!(b > floor, "{p:?}: {b} B under the floor {floor} B");
        assert!(b < 4.0 * floor, "{p:?}: {b} B implausibly above {floor} B");
        assert_eq!(s.dispatches_per_step(), 2);
        per.push(b);
    }
    let ratio = per[1] / per[0];
    assert!((1.6..=2.05).contains(&ratio), "f64/f32 = {ratio}");
    // Mixed: f64 only where the state accumulates. The contact pass's
    // particle reads and the damage words are f32's; the state words f64's.
    if let Some(g) = open(Precision::Mixed).filter(|g| g.has_f64) {
        let row = |s: &gkdem::gpu::GpuStepper, name: &str| {
            s.traffic_by_buffer()
                .into_iter()
                .find(|(pass, n, _)| pass == "contact" && n == name)
                .map(|r| r.2)
                .expect(name)
        };
        let at = |p| gkdem::gpu::GpuStepper::new(&g, model.clone(), &start, p).expect("upload");
        let (mixed, f32s, f64s) = (at(Precision::Mixed), at(Precision::F32), at(Precision::F64));
        for name in [
            "displacement",
            "velocity",
            "contact_damage",
            "contact_force",
        ] {
            assert_eq!(row(&mixed, name), row(&f32s, name), "{name}");
        }
        for name in ["contact_normal", "kelvin_normal", "shear_history"] {
            assert_eq!(row(&mixed, name), row(&f64s, name), "{name}");
        }
        let b = mixed.bytes_per_contact_step();
        assert!(per[0] < b && b < per[1], "mixed {b} B");
    }
    eprintln!(
        "bytes per contact-step: f32 {:.0}, f64 {:.0}",
        per[0], per[1]
    );
}

/// The wall forces of a step are summed by the next step's contact pass,
/// or by the wall pass after a submit's last step: the same forces and
/// state whatever the submits' lengths, and the CPU's forces to f32
/// rounding.
#[test]
fn wall_forces_do_not_depend_on_where_the_submits_end() {
    // Undamped and slow, as the cross-check above: damping's sign(v) would
    // amplify rounding differences to O(F).
    let model = small_model(&["loading.velocity=\"0.05 m/s\"", "dynamics.damping=0.0"]);
    let start = gkdem::dem::CpuStepper::new(model.clone()).into_state();
    let Some(g) = open(Precision::F32) else {
        return;
    };
    let mut whole =
        gkdem::gpu::GpuStepper::new(&g, model.clone(), &start, Precision::F32).expect("upload");
    let mut split =
        gkdem::gpu::GpuStepper::new(&g, model.clone(), &start, Precision::F32).expect("upload");
    let a = whole.advance(300).expect("steps");
    let mut b = Vec::new();
    for k in [1, 7, 1, 291] {
        b.extend(split.advance(k).expect("steps"));
    }
    assert_eq!(a.len(), 300);
    for (s, (x, y)) in a.iter().zip(&b).enumerate() {
        assert_eq!((x.top, x.bottom), (y.top, y.bottom), "step {s}");
    }
    let (sw, ss) = (
        whole.read_state().expect("read"),
        split.read_state().expect("read"),
    );
    assert_eq!(sw.x, ss.x);
    // Against the CPU reference: the load cell of every step.
    let mut cpu = gkdem::dem::CpuStepper::new(model.clone());
    let mut worst: f64 = 0.0;
    let mut scale: f64 = 0.0;
    for f in &a {
        let c = cpu.wall_forces();
        worst = worst
            .max((c.top - f.top).abs())
            .max((c.bottom - f.bottom).abs());
        scale = scale.max(c.top.abs()).max(c.bottom.abs());
        cpu.step();
    }
    assert!(scale > 0.0, "the plates must pull within 300 steps");
    eprintln!(
        "wall forces: GPU f32 against the CPU {:.2e} of the largest",
        worst / scale
    );
    assert!(
        worst <= 1e-4 * scale,
        "wall forces differ by {worst} of {scale}"
    );
}

/// GPU against the CPU f64 reference at the paper's loading rate (8e-4
/// m/s, Δt = 3.77e-7 s: wall increments ~1e-8 of the height per step),
/// from the same start, undamped (damping's sign(v) would amplify rounding
/// to O(F)): the relative error of the load cell and of the contact forces
/// after `steps`.
fn paper_rate_errors(precision: Precision, steps: u64) -> Option<(f64, f64)> {
    let g = open(Precision::F32)?;
    if precision.needs_f64() && !g.has_f64 {
        return None;
    }
    let model = small_model_of(
        "gk_bilinear",
        &["loading.velocity=\"8.0e-4 m/s\"", "dynamics.damping=0.0"],
    );
    let mut cpu = gkdem::dem::CpuStepper::new(model.clone());
    let start = cpu.state().clone();
    let mut gpu = gkdem::gpu::GpuStepper::new(&g, model, &start, precision).expect("upload");
    let fg = gpu.advance(steps).expect("steps");
    let mut worst_wall: f64 = 0.0;
    let mut scale: f64 = 0.0;
    for f in &fg {
        let c = cpu.step();
        worst_wall = worst_wall.max((c.top - f.top).abs());
        scale = scale.max(c.top.abs());
    }
    let (d, fmax) = max_force_diff(cpu.state(), &gpu.read_state().expect("read"));
    Some((worst_wall / scale, d / fmax))
}

/// At 5,000 steps from rest (20,000 measured 2.3e-5 at f32 and 1.9e-10 at
/// f64 on the load cell, docs/error_vs_time.md).
#[test]
fn gpu_matches_the_cpu_at_the_papers_loading_rate() {
    for (p, tol) in [
        (Precision::F32, 1e-4),
        // Measured on lavapipe at 5,000 steps: f32 1.2e-5 / 1.4e-5, mixed
        // 4.5e-7 / 8.1e-7: mixed's bound is one f32 would not meet.
        (Precision::Mixed, 1e-5),
        (Precision::F64, 1e-8),
    ] {
        let Some((wall, forces)) = paper_rate_errors(p, 5_000) else {
            eprintln!("skipped: no {} adapter", p.name());
            continue;
        };
        eprintln!(
            "paper rate, {}: load cell {wall:.2e}, contact forces {forces:.2e}",
            p.name()
        );
        assert!(
            wall <= tol && forces <= tol,
            "{}: {wall:e}, {forces:e} (tolerance {tol:e})",
            p.name()
        );
    }
}

/// Relative difference, against a scale (absolute below it).
fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / b.abs().max(scale)
}

/// The measures a run reads at samples and watchdog checks, reduced on the
/// GPU (issue 11, item 2), against the CPU's `Measures::of` on the same
/// state read back: the tallies exactly, the sums to rounding; a NaN and a
/// force beyond its strength injected into the state are caught.
#[test]
fn gpu_measures_match_the_cpu_on_the_same_state() {
    let model = small_model_of("gk_bilinear", &["loading.velocity=\"0.1 m/s\""]);
    let mut cpu = gkdem::dem::CpuStepper::new(model.clone());
    for _ in 0..3500 {
        cpu.step();
    }
    let start = cpu.state().clone();
    let want = gkdem::dem::Measures::of(&model, &start);
    let all = gkdem::dem::DAMAGE_ALL;
    // The state must exercise every tally: damage in and out of the notch
    // zone, contacts past D = 0.75.
    assert!(
        want.damage.whole[all].damaged_over_075 > 0,
        "{:?}",
        want.damage.whole[all]
    );
    assert!(want.damage.notch_zone[all].damage_sum > 0.0);
    assert!(want.damage.whole[all].capable > want.damage.notch_zone[all].capable);
    for precision in [Precision::F64, Precision::Mixed, Precision::F32] {
        let Some(g) = open(Precision::F32) else {
            return;
        };
        if precision.needs_f64() && !g.has_f64 {
            eprintln!("skipped {}: no SHADER_F64", precision.name());
            continue;
        }
        // Mixed: the state is f64 but the particle and law records the
        // sums read are f32.
        let tol = if precision == Precision::F64 {
            1e-12
        } else {
            2e-5
        };
        let mut gpu =
            gkdem::gpu::GpuStepper::new(&g, model.clone(), &start, precision).expect("upload");
        use gkdem::dem::Stepper as _;
        let got = gpu.measures().expect("measures");
        let state = gpu.read_state().expect("read");
        let want = gkdem::dem::Measures::of(&model, &state);
        assert_eq!(got.step, want.step);
        for (gt, wt) in got
            .damage
            .whole
            .iter()
            .chain(&got.damage.notch_zone)
            .zip(want.damage.whole.iter().chain(&want.damage.notch_zone))
        {
            assert_eq!(
                (gt.capable, gt.damaged_over_075, gt.broken),
                (wt.capable, wt.damaged_over_075, wt.broken),
                "{}",
                precision.name()
            );
            assert!(
                rel(gt.damage_sum, wt.damage_sum, 1e-30) <= tol,
                "{gt:?} {wt:?}"
            );
        }
        let ke_scale = want.kinetic_energy;
        for (what, a, b, scale, t) in [
            (
                "kinetic",
                got.kinetic_energy,
                want.kinetic_energy,
                ke_scale,
                tol,
            ),
            ("stored", got.stored_energy, want.stored_energy, 0.0, tol),
            (
                "ratio",
                got.max_strength_ratio,
                want.max_strength_ratio,
                0.0,
                tol,
            ),
            ("magnitude", got.magnitude_sum, want.magnitude_sum, 0.0, tol),
            // The pull is a difference of near displacements: at f32 it
            // keeps fewer digits (it only sizes one step of wall work).
            ("top", got.top_force, want.top_force, 0.0, tol * 5.0),
        ] {
            let r = rel(a, b, scale);
            eprintln!(
                "{} {what}: GPU {a:.9e}, CPU {b:.9e}, rel {r:.1e}",
                precision.name()
            );
            assert!(r <= t, "{} {what}: {a:e} vs {b:e}", precision.name());
        }
        assert_eq!(got.wall_work, want.wall_work);
        assert!(gkdem::dem::stability::judge(&model, &got, 0.0).is_ok());
        let map = gpu.damage_map().expect("damage map");
        assert!(map
            .iter()
            .zip(&state.contacts)
            .all(|(d, c)| *d == c.damage as f32));
        // A NaN velocity, a NaN force, a force 1,000× a contact's strength.
        let strong = (0..model.contacts())
            .find(|&c| model.law(c).strength().is_some())
            .expect("a law with a strength");
        for poison in 0..3 {
            let mut bad = start.clone();
            match poison {
                0 => bad.w[5][0] = f64::NAN,
                1 => bad.contacts[9].shear.force[1] = f64::NAN,
                _ => {
                    let s = model.law(strong).strength().expect("strength");
                    bad.contacts[strong].normal.force[0] =
                        1e3 * s.tensile.max(s.cohesion) * model.geom[strong].area;
                }
            }
            let mut gpu =
                gkdem::gpu::GpuStepper::new(&g, model.clone(), &bad, precision).expect("upload");
            let ms = gpu.measures().expect("measures");
            let verdict = gkdem::dem::stability::judge(&model, &ms, 0.0);
            eprintln!("{} poison {poison}: {verdict:?}", precision.name());
            let msg = verdict.expect_err("the watchdog must fail");
            assert!(
                msg.contains(if poison < 2 {
                    "not finite"
                } else {
                    "strength force"
                }),
                "{msg}"
            );
        }
    }
}

/// The timed steps of the bench (`GKDEM_GPU_TIMESTAMPS=1`, each dispatch
/// in its own pass between timestamps) step exactly as the untimed ones:
/// the same bits after the same steps, and a positive time for each pass.
#[test]
fn timed_passes_step_as_the_untimed_ones() {
    let Some(g) = open(Precision::F32) else {
        return;
    };
    if !g.has_timestamps {
        eprintln!("skipped: no TIMESTAMP_QUERY");
        return;
    }
    let model = small_model(&[]);
    let start = gkdem::dem::CpuStepper::new(model.clone()).into_state();
    let mut plain =
        gkdem::gpu::GpuStepper::new(&g, model.clone(), &start, Precision::F32).expect("upload");
    let mut timed = gkdem::gpu::GpuStepper::new(&g, model, &start, Precision::F32).expect("upload");
    plain.advance(700).expect("steps");
    // 700 = one full timed submit and a partial one.
    let times = timed.time_passes(700).expect("timed steps");
    let names: Vec<&str> = times.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["contact", "particle"]);
    assert!(
        times.iter().all(|(_, t)| *t > 0.0 && t.is_finite()),
        "{times:?}"
    );
    assert_eq!(timed.step_count(), 700);
    let (a, b) = (
        plain.read_state().expect("read"),
        timed.read_state().expect("read"),
    );
    assert!(a == b, "timed steps differ from untimed ones");
    // And both go on alike.
    assert_eq!(
        plain.advance(3).expect("steps"),
        timed.advance(3).expect("steps")
    );
}

/// A `gkdem run` on the GPU samples the measures of its own state: the
/// last CSV row (the run's end) against the CPU's `Measures::of` on the
/// state the run checkpointed at that step, for a specimen damaged by then.
#[test]
fn a_gpu_run_samples_the_measures_of_its_state() {
    let Some(_g) = open(Precision::F32) else {
        return;
    };
    let extra = ["loading.velocity=\"0.1 m/s\""];
    let scene = root().join("scenarios/paper/mastic/reduced_gk_bilinear.toml");
    let dir = tempfile::tempdir().expect("tempdir");
    let mut sets: Vec<String> = [
        "specimen.width=\"20 mm\"",
        "specimen.height=\"30 mm\"",
        "specimen.notch_depth=\"3 mm\"",
        "specimen.notch_height=\"3 mm\"",
    ]
    .iter()
    .chain(&extra)
    .map(|s| s.to_string())
    .collect();
    sets.push("time.steps=3500".into());
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_gkdem"))
        .args([
            "run",
            "--quiet",
            "--backend",
            "gpu",
            "--checkpoint-every",
            "3500",
            "--out",
        ])
        .arg(dir.path())
        .arg(&scene)
        .args(common::sets(
            &sets.iter().map(|s| s.as_str()).collect::<Vec<_>>(),
        ))
        .output()
        .expect("spawn gkdem");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (_, state) =
        gkdem::dem::checkpoint::read(&dir.path().join("checkpoint.bin")).expect("checkpoint");
    assert_eq!(state.step, 3500);
    let model = small_model_of("gk_bilinear", &extra);
    let want = gkdem::dem::Measures::of(&model, &state);
    let mut r = csv::Reader::from_path(dir.path().join("stress_strain.csv")).expect("csv");
    let h = r.headers().expect("header").clone();
    let last = r.records().last().expect("a row").expect("row");
    let col = |name: &str| -> f64 {
        let k = h
            .iter()
            .position(|x| x == name)
            .unwrap_or_else(|| panic!("no column {name}"));
        last[k].parse().expect("number")
    };
    assert_eq!(
        col("step") as u64,
        3499,
        "the last sample is the last step's"
    );
    let all = gkdem::dem::DAMAGE_ALL;
    let d = &want.damage;
    assert!(
        d.whole[all].damaged_over_075 > 0,
        "the run should damage contacts: {:?}",
        d.whole[all]
    );
    for (name, v) in [
        ("damage_mastic_mastic", d.whole[2].measure()),
        ("damage_all", d.whole[all].measure()),
        ("damage_notch_zone", d.notch_zone[all].measure()),
        ("kinetic_energy_j", want.kinetic_energy),
    ] {
        let got = col(name);
        assert!(
            rel(got, v, 1e-30) <= 2e-6,
            "{name}: CSV {got:e}, CPU on the state {v:e}"
        );
    }
    assert_eq!(
        col("damaged_over_075") as u64,
        d.whole[all].damaged_over_075
    );
    assert_eq!(col("broken") as u64, d.whole[all].broken);
}

/// The CPU law's D of a softening contact with largest displacements
/// `max_opening` and `max_shear` (0 for any other law).
fn softening_d(model: &gkdem::dem::Model, c: usize, max_opening: f64, max_shear: f64) -> f64 {
    let law = model.law(c);
    match law.damage {
        Damage::Bilinear(s, e) => gkdem::law::softening_damage(
            law,
            &model.geom[c],
            s,
            e,
            max_opening,
            max_shear,
            model.shear && law.has_shear(),
        )
        .min(1.0),
        _ => 0.0,
    }
}

/// A state uploaded and read straight back is the state: every word at
/// f64, at mixed the accumulating words exact and the rest (velocities,
/// spins, the largest opening and shear displacement, D) rounded once to
/// f32, at f32 everything rounded once. The shear vectors, which the GPU
/// keeps as two components in a tangent basis of the plane they lie in,
/// come back to the rounding of that change of basis (`acc`'s precision).
/// Each field gets a distinct value, so a word stored in the wrong slot of
/// the packed layout shows.
#[test]
fn a_state_survives_upload_and_read_back_at_every_precision() {
    let model = small_model_of("gk_bilinear", &[]);
    let mut state = gkdem::dem::CpuStepper::new(model.clone()).into_state();
    let k = model.max_kelvin();
    assert!(model.shear && model.dynamics.rotation && k == 3);
    // Values of the right size for each field, distinct per particle,
    // contact and slot (none exactly representable in f32).
    let val =
        |base: f64, c: usize, slot: usize| base * (1.0 + 0.1 * slot as f64 + 1e-3 * c as f64 / 7.0);
    for (i, (v, w)) in state.v.iter_mut().zip(state.w.iter_mut()).enumerate() {
        for q in 0..3 {
            v[q] = val(1e-4, i, q);
            w[q] = val(1e-2, i, 3 + q);
        }
    }
    for (i, x) in state.x.iter_mut().enumerate() {
        for q in 0..3 {
            x[q] += val(1e-6, i, 6 + q);
        }
    }
    let state_xv = state.clone();
    for (c, s) in state.contacts.iter_mut().enumerate() {
        let state = &state_xv;
        s.normal.force[0] = val(1.0, c, 0);
        for u in 0..k {
            s.normal.kelvin[u][0] = val(1e-7, c, 1 + u);
        }
        for q in 0..3 {
            s.shear.force[q] = val(0.5, c, 5 + q);
            s.shear_displacement[q] = val(1e-6, c, 8 + q);
            for u in 0..k {
                s.shear.kelvin[u][q] = val(1e-8, c, 11 + 3 * u + q);
            }
        }
        // The shear vectors lie in the contact plane of the last contact
        // pass: the normal at x − v·Δt (the pass runs before the update).
        let [i, j] = model.pair[c].map(|p| p as usize);
        let before = |p: usize, q: usize| state.x[p][q] - state.v[p][q] * model.dt;
        let d: [f64; 3] = std::array::from_fn(|q| before(j, q) - before(i, q));
        let n = gkdem::gpu::layout::unit(d);
        let in_plane = |v: &mut [f64; 3]| {
            let dn = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
            for q in 0..3 {
                v[q] -= dn * n[q];
            }
        };
        in_plane(&mut s.shear.force);
        in_plane(&mut s.shear_displacement);
        for u in 0..k {
            in_plane(&mut s.shear.kelvin[u]);
        }
        s.opening = val(2e-6, c, 20);
        s.max_opening = val(3e-6, c, 21);
        s.max_shear = val(4e-6, c, 22);
        s.broken = c % 5 == 0;
        s.damage = if s.broken {
            1.0
        } else {
            softening_d(&model, c, s.max_opening, s.max_shear)
        };
    }
    // The maxima must reach into the softening branches, so D (which the
    // GPU derives from them) is exercised between 0 and 1.
    let softening = state
        .contacts
        .iter()
        .filter(|s| !s.broken && s.damage > 0.0 && s.damage < 1.0)
        .count();
    assert!(softening > 100, "{softening} contacts with 0 < D < 1");
    let f32r = |x: f64| x as f32 as f64;
    for p in [Precision::F64, Precision::Mixed, Precision::F32] {
        let Some(g) = open(p) else {
            return;
        };
        if p != Precision::F32 && !g.has_f64 {
            eprintln!("skipped {}: no SHADER_F64", p.name());
            continue;
        }
        let got = gkdem::gpu::GpuStepper::new(&g, model.clone(), &state, p)
            .expect("upload")
            .read_state()
            .expect("read");
        // The accumulating words and the rest, as this precision stores them.
        let acc = |x: f64| if p == Precision::F32 { f32r(x) } else { x };
        let real = |x: f64| if p == Precision::F64 { x } else { f32r(x) };
        for (i, (a, b)) in got.v.iter().zip(&state.v).enumerate() {
            for q in 0..3 {
                assert_eq!(a[q], real(b[q]), "{p:?} v[{i}][{q}]");
                assert_eq!(got.w[i][q], real(state.w[i][q]), "{p:?} w[{i}][{q}]");
                // x = x0 + u: the displacement is stored, so compare u (to
                // the rounding of the f64 sum x0 + u on the way back).
                let (x0, u) = (model.reference[i][q], state.x[i][q] - model.reference[i][q]);
                let du = (got.x[i][q] - x0 - acc(u)).abs();
                assert!(
                    du <= 4.0 * f64::EPSILON * x0.abs(),
                    "{p:?} x[{i}][{q}]: {du:e}"
                );
            }
        }
        for (c, (a, b)) in got.contacts.iter().zip(&state.contacts).enumerate() {
            let exact = [
                (a.normal.force[0], b.normal.force[0]),
                (a.opening, b.opening),
            ]
            .into_iter()
            .chain((0..k).map(|u| (a.normal.kelvin[u][0], b.normal.kelvin[u][0])));
            for (slot, (x, y)) in exact.enumerate() {
                assert_eq!(x, acc(y), "{p:?} contact {c}, accumulating word {slot}");
            }
            // Through the tangent basis: within a few ulps of `acc` of the
            // vector's length, each vector in its own slot (at f64 the
            // normal itself, from absolute coordinates ~1e-2 m apart by
            // ~2e-3 m, is good to ~1e-15: the part of the vector out of
            // the host's plane is lost).
            let ulp = if p == Precision::F32 {
                4.0 * f64::from(f32::EPSILON)
            } else {
                64.0 * f64::EPSILON
            };
            let vectors = [
                (a.shear.force, b.shear.force),
                (a.shear_displacement, b.shear_displacement),
            ]
            .into_iter()
            .chain((0..k).map(|u| (a.shear.kelvin[u], b.shear.kelvin[u])));
            for (slot, (x, y)) in vectors.enumerate() {
                let len = (y[0] * y[0] + y[1] * y[1] + y[2] * y[2]).sqrt();
                for q in 0..3 {
                    assert!(
                        (x[q] - y[q]).abs() <= ulp * len,
                        "{p:?} contact {c}, shear vector {slot}[{q}]: {} vs {}",
                        x[q],
                        y[q]
                    );
                }
            }
            assert_eq!(
                a.max_opening,
                real(b.max_opening),
                "{p:?} contact {c} max u_n"
            );
            assert_eq!(
                a.max_shear,
                real(b.max_shear),
                "{p:?} contact {c} max |u_s|"
            );
            // D: the softening law's of the maxima as stored.
            let d = if b.broken {
                1.0
            } else {
                softening_d(&model, c, real(b.max_opening), real(b.max_shear))
            };
            assert_eq!(a.damage, d, "{p:?} contact {c} D");
            assert_eq!(a.broken, b.broken, "{p:?} contact {c} broken");
        }
    }
}
