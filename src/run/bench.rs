//! `gkdem bench` and `cargo bench --bench step`: time the stepper alone on a
//! specimen scene (no sampling, no outputs) after a short warm-up.

use std::time::Instant;

use serde::Serialize;

use super::engine::engine;
use super::options::{Backend, RunOptions};
use crate::dem::CpuStepper;
use crate::error::{Error, Result};
use crate::gpu::Precision;
use crate::scene::{Scene, SceneKind};

/// Steps run before timing: caches, page faults and rayon's threads settle.
pub const WARM_UP_STEPS: u64 = 50;

/// What a benchmark measured.
#[derive(Clone, Debug, Serialize)]
pub struct BenchResult {
    /// Scene name.
    pub scene: String,
    /// `cpu` or `gpu`.
    pub backend: String,
    /// State precision.
    pub precision: String,
    /// The device.
    pub adapter: String,
    /// Particles.
    pub particles: usize,
    /// Inter-particle contacts.
    pub contacts: usize,
    /// Shear directions present.
    pub shear: bool,
    /// Rotations integrated.
    pub rotation: bool,
    /// Timed steps, all rounds.
    pub steps: u64,
    /// Wall time of the timed steps, all rounds, s.
    pub wall_s: f64,
    /// Contacts × steps / wall time of each round, in the order run.
    pub round_contact_updates_per_s: Vec<f64>,
    /// The median of the rounds (one round: contacts × steps / wall time).
    /// On a shared machine a neighbour's load lowers some rounds: the
    /// median is the typical rate, the best round the quiet machine's.
    pub contact_updates_per_s: f64,
    /// GPU: device-memory bytes a step moves per contact (the traffic
    /// model of the bound buffers).
    pub bytes_per_contact_step: Option<f64>,
    /// GPU: that traffic by pass and buffer, (pass, buffer, bytes per
    /// contact-step), largest first.
    pub traffic_by_buffer: Option<Vec<(String, String, f64)>>,
    /// GPU: dispatches per step.
    pub dispatches_per_step: Option<usize>,
    /// GPU: the rate an H100 (3 TB/s) at 70 % of its bandwidth would reach
    /// at this traffic, contact updates/s.
    pub projected_h100_contact_updates_per_s: Option<f64>,
    /// GPU: the same with the gathered per-particle records read once a
    /// step (an L2 that holds them): bytes per contact-step and the H100
    /// rate — a lower traffic estimate beside the bound above.
    pub particles_cached: Option<(f64, f64)>,
    /// GPU with `GKDEM_GPU_TIMESTAMPS=1` on a device with timestamp
    /// queries: each pass's mean device time per step, s (measured over
    /// [`TIMED_STEPS`] more steps, each dispatch in its own timed pass).
    pub pass_times_s: Option<Vec<(String, f64)>>,
}

impl BenchResult {
    /// The report `gkdem bench` prints (without `--quiet`), its last line
    /// `contact_updates_per_s: X`.
    pub fn report(&self, scene: &str) -> String {
        use std::fmt::Write as _;
        let mut out = String::new();
        // Every line ends in a newline, as `println!` printed them.
        macro_rules! say {
            ($($t:tt)*) => {
                let _ = writeln!(out, $($t)*);
            };
        }
        say!("scene: {}", scene);
        say!("backend: {} ({})", self.backend, self.adapter);
        say!("precision: {}", self.precision);
        say!("particles: {}", self.particles);
        say!("contacts: {}", self.contacts);
        say!("shear: {}, rotation: {}", self.shear, self.rotation);
        say!(
            "steps: {} in {:.3} s ({:.1} steps/s)",
            self.steps,
            self.wall_s,
            self.steps as f64 / self.wall_s
        );
        if let Some(rounds) = self.rounds_text() {
            say!(
                "rounds: {} of {} steps: {rounds} (best {:.4e}; the last line is the median)",
                self.round_contact_updates_per_s.len(),
                self.steps / self.round_contact_updates_per_s.len() as u64,
                self.best_round()
            );
        }
        if let (Some(bytes), Some(projected)) = (
            self.bytes_per_contact_step,
            self.projected_h100_contact_updates_per_s,
        ) {
            // Visible without a GPU: the distance to the bandwidth floor.
            say!(
                "dispatches_per_step: {}",
                self.dispatches_per_step.unwrap_or(0)
            );
            say!("bytes_per_contact_step: {bytes:.0}");
            if let Some(rows) = &self.traffic_by_buffer {
                let each: Vec<String> = rows
                    .iter()
                    .map(|(pass, name, bytes)| format!("{pass}.{name} {bytes:.1}"))
                    .collect();
                say!("traffic_by_buffer: {}", each.join(", "));
            }
            say!(
                "projected_h100_contact_updates_per_s: {projected:.3e} (3 TB/s at 70 % of peak, this traffic)"
            );
            if let Some((bytes, rate)) = self.particles_cached {
                say!(
                    "if_particle_records_stay_in_l2: {bytes:.0} B per contact-step, {rate:.3e} contact updates/s (an estimate, not a bound)"
                );
            }
        }
        match &self.pass_times_s {
            Some(times) => {
                let total: f64 = times.iter().map(|(_, t)| t).sum();
                let each: Vec<String> = times
                    .iter()
                    .map(|(name, t)| format!("{name} {:.2} µs", t * 1e6))
                    .collect();
                say!(
                    "pass_times_per_step: {} (GPU timestamps over {} steps; sum {:.2} µs, wall {:.2} µs a step)",
                    each.join(", "),
                    TIMED_STEPS,
                    total * 1e6,
                    self.wall_s / self.steps as f64 * 1e6
                );
            }
            None if self.backend == "gpu"
                && std::env::var("GKDEM_GPU_TIMESTAMPS").as_deref() == Ok("1") =>
            {
                say!("pass_times_per_step: not measured (the adapter has no TIMESTAMP_QUERY)");
            }
            None => {}
        }
        say!("contact_updates_per_s: {:.4e}", self.contact_updates_per_s);
        out
    }

    /// Each round's rate, `a, b, c` (None for a single round).
    pub fn rounds_text(&self) -> Option<String> {
        let r = &self.round_contact_updates_per_s;
        (r.len() > 1).then(|| {
            r.iter()
                .map(|x| format!("{x:.4e}"))
                .collect::<Vec<_>>()
                .join(", ")
        })
    }

    /// The fastest round's rate.
    pub fn best_round(&self) -> f64 {
        self.round_contact_updates_per_s
            .iter()
            .fold(0.0_f64, |a, &r| a.max(r))
    }
}

/// Steps whose passes are timed with GPU timestamps.
pub const TIMED_STEPS: u64 = 200;

/// Whether the bench reads per-pass GPU timestamps (`GKDEM_GPU_TIMESTAMPS=1`).
fn timestamps_asked() -> bool {
    std::env::var("GKDEM_GPU_TIMESTAMPS").as_deref() == Ok("1")
}

/// Benchmark `rounds` rounds of `steps` steps each of a specimen scene on
/// `backend` (the rounds continue one run).
pub fn run(
    scene: &Scene,
    steps: u64,
    rounds: u32,
    backend: Backend,
    precision: Precision,
) -> Result<BenchResult> {
    if steps == 0 || rounds == 0 {
        return Err(Error::Usage(format!(
            "bench: steps ({steps}) and rounds ({rounds}) must be at least 1"
        )));
    }
    let SceneKind::Specimen(spec) = &scene.kind else {
        return Err(Error::Usage(format!(
            "bench: {} is a two-particle scene; benchmarks time specimen scenes",
            scene.name
        )));
    };
    super::budget::preflight(scene, super::budget::memory_limit(None))?;
    let (_, model) = super::specimen::prepare(scene, spec, true)?;
    let opts = RunOptions {
        backend,
        precision,
        ..Default::default()
    };
    let (gpu, _) = super::backend::choose(&opts, super::backend::Workload::Specimen)?;
    let mut forces = Vec::new();
    let mut st = engine(gpu.as_ref(), CpuStepper::new(model), precision)?;
    st.advance(WARM_UP_STEPS, &mut forces)?;
    let contacts = st.model().contacts() as f64;
    let mut wall_s = 0.0;
    let mut rates = Vec::with_capacity(rounds as usize);
    for _ in 0..rounds {
        let t0 = Instant::now();
        st.advance(steps, &mut forces)?;
        let round_s = t0.elapsed().as_secs_f64();
        wall_s += round_s;
        rates.push(contacts * steps as f64 / round_s.max(1e-12));
    }
    let pass_times_s = if timestamps_asked() {
        st.pass_times(TIMED_STEPS)?
    } else {
        None
    };
    let m = st.model();
    Ok(BenchResult {
        scene: scene.name.clone(),
        backend: st.backend().to_string(),
        precision: st.precision().to_string(),
        adapter: st.adapter(),
        particles: m.particles(),
        contacts: m.contacts(),
        shear: m.shear,
        rotation: m.dynamics.rotation,
        steps: steps * u64::from(rounds),
        wall_s,
        contact_updates_per_s: median(&rates),
        round_contact_updates_per_s: rates,
        bytes_per_contact_step: st.bytes_per_contact_step(),
        traffic_by_buffer: st.traffic_by_buffer().map(|mut rows| {
            rows.retain(|r| r.2 > 0.0);
            rows.sort_by(|a, b| b.2.total_cmp(&a.2));
            rows
        }),
        dispatches_per_step: st.dispatches_per_step(),
        projected_h100_contact_updates_per_s: st
            .bytes_per_contact_step()
            .map(crate::gpu::profile::h100_projection),
        particles_cached: st
            .bytes_per_contact_step_particles_cached()
            .map(|b| (b, crate::gpu::profile::h100_projection(b))),
        pass_times_s,
    })
}

/// The median of `x` (the mean of the middle two for an even count).
fn median(x: &[f64]) -> f64 {
    let mut v = x.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

#[cfg(test)]
mod tests {
    use super::median;

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
        assert_eq!(median(&[5.0]), 5.0);
    }
}
