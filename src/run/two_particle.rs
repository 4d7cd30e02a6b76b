//! The two-particle tensile test of §4, on the CPU reference (f64) or the
//! GPU (the WGSL law on one invocation).
//!
//! The lower particle is fixed and the upper one moves at the prescribed
//! velocity along the line of centres, so the motion is kinematic: each step
//! the contact opens by `(v_rel·n)·Δt = v·Δt` (SPEC §2) with no shear, and the
//! contact law alone decides the force. Stress = F_n/A_c; strain = opening /
//! initial centre distance.

use std::path::PathBuf;
use std::time::Instant;

use crate::error::{Error, Result};
use crate::law::{step_contact, ContactGeometry, ContactIncrement, ContactState, StepEvent};
use crate::scene::{Scene, TwoParticle};

use super::backend::{self, Workload};
use super::options::{RunOptions, RunReport, TwoParticleResult};
use super::progress::Progress;
use super::summary::{self, Device, Outcome};
use super::warnings::scene_warnings;
use crate::record::Sample;

/// Steps between progress updates (cheap enough to never show in a profile).
const PROGRESS_EVERY: u64 = 1 << 16;

/// What both backends derive from the scene: the law, the contact, the
/// opening per step and the step counts.
struct Setup {
    law: crate::law::ContactLaw,
    geom: ContactGeometry,
    area: f64,
    /// Initial centre distance = L (the particles touch), m.
    d0: f64,
    du: f64,
    dt: f64,
    total_steps: u64,
    sample_every: u64,
}

fn setup(scene: &Scene, tp: &TwoParticle) -> Setup {
    let model = scene
        .contacts
        .mastic_mastic
        .as_ref()
        .expect("validated: a two-particle scene has a mastic–mastic contact");
    let dt = scene.dt;
    let area = tp.contact_area();
    let length = tp.contact_length();
    let du = scene.velocity * dt;
    let total_steps = (scene.end_strain * length / du).ceil() as u64;
    Setup {
        law: model.law(dt),
        geom: ContactGeometry::new(model.adjustment * area / length, area),
        area,
        d0: length,
        du,
        dt,
        total_steps,
        sample_every: scene
            .sample_every
            .unwrap_or_else(|| (total_steps / crate::scene::DEFAULT_SAMPLES).max(1)),
    }
}

/// Run the two-particle test of `scene` into `out_dir` and write its outputs.
pub fn run_scene(
    scene: &Scene,
    tp: &TwoParticle,
    opts: &RunOptions,
    out_dir: PathBuf,
) -> Result<RunReport> {
    let (gpu, note) = backend::choose(opts, Workload::TwoParticle)?;
    let device = Device {
        backend: if gpu.is_some() { "gpu" } else { "cpu" }.into(),
        adapter: gpu
            .as_ref()
            .map_or_else(crate::dem::cpu_adapter, |g| g.describe()),
        precision: gpu
            .as_ref()
            .map_or("f64", |g| opts.precision.on(g).name())
            .into(),
        note,
    };
    let warnings = scene_warnings(scene);
    if !opts.quiet {
        for w in &warnings {
            eprintln!("warning: {w}");
        }
        if let Some(n) = &device.note {
            eprintln!("note: {n}");
        }
    }
    let _lock = crate::io::DirLock::acquire(&out_dir)?;
    let started = std::time::SystemTime::now();
    let t0 = Instant::now();
    let result = match &gpu {
        Some(g) => run_gpu(scene, tp, g, opts.precision)?,
        None => run(scene, tp, opts.quiet)?,
    };
    let wall_s = t0.elapsed().as_secs_f64();
    let law = scene
        .contacts
        .mastic_mastic
        .as_ref()
        .expect("validated: a two-particle scene has a mastic–mastic contact");
    let end_reason = match result.broken_at_step {
        _ if result.interrupted => format!(
            "interrupted by a signal at step {} (a two-particle run is short: run it again)",
            result.steps
        ),
        Some(s) => format!("contact broke at step {s}"),
        None => format!("reached time.end_strain = {}", scene.end_strain),
    };
    let outcome = Outcome {
        dt_critical_s: None,
        mass_scaling: 1.0,
        steps: result.steps,
        wall_s,
        peak_stress_pa: result.peak_stress_pa,
        strain_at_peak: result.strain_at_peak,
        final_strain: result.final_strain,
        final_damage: result.final_damage,
        end_reason,
        laws: vec![law.kind.name().to_string()],
        contact_updates_per_s: result.steps as f64 / wall_s.max(1e-12),
        started,
        overrides: opts.overrides.clone(),
    };
    crate::io::write_atomic(
        &out_dir.join("scene.resolved.toml"),
        crate::scene::resolved_toml(scene, result.sample_every, None).as_bytes(),
    )?;
    let summary = summary::build(scene, device, outcome, warnings);
    crate::output::write_run_outputs(&out_dir, scene, &summary, &result.samples)?;
    if result.interrupted {
        return Err(Error::Interrupted(format!(
            "interrupted at step {}: the outputs so far are in {}",
            result.steps,
            out_dir.display()
        )));
    }
    Ok(RunReport {
        out_dir,
        summary,
        samples: result.samples,
    })
}

/// Step the two-particle test of `scene` with set-up `tp` on the CPU.
pub fn run(scene: &Scene, tp: &TwoParticle, quiet: bool) -> Result<TwoParticleResult> {
    let Setup {
        law,
        geom,
        area,
        d0,
        du,
        dt,
        total_steps,
        sample_every,
    } = setup(scene, tp);

    let mut st = ContactState::default();
    let inc = ContactIncrement {
        normal: du,
        shear: [0.0; 3],
    };
    let mut samples = Vec::with_capacity((total_steps / sample_every + 2) as usize);
    samples.push(Sample {
        time_s: 0.0,
        strain: 0.0,
        stress_pa: 0.0,
        damage: 0.0,
    });
    let mut peak = (0.0f64, 0.0f64);
    let mut progress = Progress::new(total_steps, &scene.name, quiet);
    let mut broke_at = None;
    let mut steps = 0;
    let mut interrupted = false;
    for step in 1..=total_steps {
        let event = step_contact(&law, &geom, &mut st, &inc);
        steps = step;
        let stress = st.normal_force() / area;
        if stress > peak.0 {
            peak = (stress, step as f64 * du / d0);
        }
        let broke = event == StepEvent::Broke;
        if broke || step % sample_every == 0 || step == total_steps {
            samples.push(Sample {
                time_s: step as f64 * dt,
                strain: step as f64 * du / d0,
                stress_pa: stress,
                damage: st.damage,
            });
        }
        if broke {
            broke_at = Some(step);
            break;
        }
        if step % PROGRESS_EVERY == 0 {
            progress.set(step);
            if super::signal::interrupted() {
                interrupted = true;
                break;
            }
        }
    }
    progress.finish();
    Ok(TwoParticleResult {
        samples,
        steps,
        peak_stress_pa: peak.0,
        strain_at_peak: peak.1,
        final_strain: steps as f64 * du / d0,
        final_damage: st.damage,
        broken_at_step: broke_at,
        sample_every,
        interrupted,
    })
}

/// The same test on the GPU: one invocation steps the contact (the law is
/// the WGSL port), with the peak over every step as on the CPU.
pub fn run_gpu(
    scene: &Scene,
    tp: &TwoParticle,
    gpu: &crate::gpu::Gpu,
    precision: crate::gpu::Precision,
) -> Result<TwoParticleResult> {
    let Setup {
        law,
        geom,
        d0,
        du,
        dt,
        total_steps,
        sample_every,
        ..
    } = setup(scene, tp);
    let r = crate::gpu::two_particle::run(
        gpu,
        precision,
        &law,
        &geom,
        du,
        total_steps,
        sample_every,
        &super::signal::interrupted,
    )?;
    let strain = |s: u64| s as f64 * du / d0;
    let mut samples = vec![Sample {
        time_s: 0.0,
        strain: 0.0,
        stress_pa: 0.0,
        damage: 0.0,
    }];
    samples.extend(r.samples.iter().map(|&(s, stress, damage)| Sample {
        time_s: s as f64 * dt,
        strain: strain(s),
        stress_pa: stress,
        damage,
    }));
    if r.steps % sample_every != 0 {
        samples.push(Sample {
            time_s: r.steps as f64 * dt,
            strain: strain(r.steps),
            stress_pa: r.last.0,
            damage: r.last.1,
        });
    }
    Ok(TwoParticleResult {
        samples,
        steps: r.steps,
        peak_stress_pa: r.peak.0,
        strain_at_peak: strain(r.peak.1),
        final_strain: strain(r.steps),
        final_damage: r.last.1,
        broken_at_step: r.broken_at,
        sample_every,
        interrupted: r.interrupted,
    })
}
