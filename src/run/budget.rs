//! What a run will cost, estimated from the scene alone before anything is
//! allocated: particles, contacts, steps, samples, snapshots, memory and
//! disk. A run (and `gkdem check`) that would exceed the machine is refused
//! with the estimate (exit 2) instead of aborting half way.

use crate::error::{Error, Result};
use crate::scene::{Scene, SceneKind};

/// Resident bytes per particle of a specimen run (packing, tessellation
/// and model), twice the ~4.5 kB/particle measured on the full mastic
/// (67,509 particles, 454,310 contacts, 300 MB peak) so the estimate errs
/// on the safe side.
const BYTES_PER_PARTICLE: f64 = 9_000.0;
/// Bytes per written sample (the row, its CSV text and its MCAP message).
const BYTES_PER_SPECIMEN_SAMPLE: f64 = 1_500.0;
/// Bytes per two-particle sample (the row and its CSV text).
const BYTES_PER_TWO_PARTICLE_SAMPLE: f64 = 200.0;
/// Disk bytes per particle of one snapshot (VTK particles and contacts,
/// the MCAP point cloud).
const SNAPSHOT_BYTES_PER_PARTICLE: f64 = 1_500.0;
/// Snapshots beyond this many bytes on disk in all are refused.
pub const MAX_SNAPSHOT_BYTES: f64 = 50e9;

/// The estimate of one run.
#[derive(Clone, Debug, PartialEq)]
pub struct Estimate {
    /// Particles (an upper estimate for random packings).
    pub particles: f64,
    /// Inter-particle contacts.
    pub contacts: f64,
    /// Steps to the end.
    pub steps: f64,
    /// Written samples.
    pub samples: f64,
    /// Snapshots (VTK/MCAP).
    pub snapshots: f64,
    /// Resident memory, bytes.
    pub memory_bytes: f64,
    /// Disk for the snapshots, bytes.
    pub snapshot_bytes: f64,
}

/// Estimate the cost of `scene`.
pub fn estimate(scene: &Scene) -> Estimate {
    let (particles, contacts, length) = match &scene.kind {
        SceneKind::TwoParticle(tp) => (2.0, 1.0, tp.contact_length()),
        SceneKind::Specimen(s) => {
            let [w, t, h] = s.size;
            let (n, per) = match s.lattice_spacing {
                Some(d) => ((w / d + 1.0) * (t / d + 1.0) * (h / d + 1.0), 3.0),
                None => {
                    let dm = 0.5 * (s.mastic_diameter[0] + s.mastic_diameter[1]);
                    let sphere = |d: f64| std::f64::consts::PI / 6.0 * d * d * d;
                    let v_agg: f64 = s
                        .aggregates
                        .iter()
                        .map(|&(d, k)| k as f64 * sphere(d))
                        .sum();
                    let n_agg: f64 = s.aggregates.iter().map(|&(_, k)| k as f64).sum();
                    (((w * t * h - v_agg).max(0.0)) / sphere(dm) + n_agg, 7.0)
                }
            };
            (n, per * n, h)
        }
    };
    let steps = match scene.steps {
        Some(k) => k as f64,
        None => scene.end_strain * length / (scene.velocity * scene.dt),
    };
    let every = |given: Option<u64>, default_count: u64| {
        given
            .map(|e| e as f64)
            .unwrap_or_else(|| (steps / default_count as f64).floor().max(1.0))
    };
    let samples = steps / every(scene.sample_every, crate::scene::DEFAULT_SAMPLES) + 2.0;
    let is_specimen = matches!(scene.kind, SceneKind::Specimen(_));
    let (snapshots, memory_bytes, snapshot_bytes) = if is_specimen {
        let snaps = steps / every(scene.snapshot_every, super::specimen::DEFAULT_SNAPSHOTS) + 2.0;
        (
            snaps,
            BYTES_PER_PARTICLE * particles + BYTES_PER_SPECIMEN_SAMPLE * samples,
            SNAPSHOT_BYTES_PER_PARTICLE * particles * snaps,
        )
    } else {
        (0.0, BYTES_PER_TWO_PARTICLE_SAMPLE * samples, 0.0)
    };
    Estimate {
        particles,
        contacts,
        steps,
        samples,
        snapshots,
        memory_bytes,
        snapshot_bytes,
    }
}

/// Memory this process may use, bytes: `--max-memory` if given, else the
/// machine's available memory (Linux `MemAvailable`), else no limit.
pub fn memory_limit(max_memory_gib: Option<f64>) -> Option<f64> {
    if let Some(g) = max_memory_gib {
        return Some(g * (1u64 << 30) as f64);
    }
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

/// `value > limit`, or not a number (an estimate of NaN is refused too).
fn not_within(value: f64, limit: f64) -> bool {
    !matches!(
        value.partial_cmp(&limit),
        Some(std::cmp::Ordering::Less | std::cmp::Ordering::Equal)
    )
}

fn gib(b: f64) -> String {
    let g = b / (1u64 << 30) as f64;
    if g < 1e5 {
        format!("{g:.2} GiB")
    } else {
        format!("{g:.3e} GiB")
    }
}

/// Refuse (exit 2, naming the file and the key to change) a scene whose
/// estimate exceeds `limit` bytes of memory or the snapshot disk cap.
pub fn preflight(scene: &Scene, limit: Option<f64>) -> Result<Estimate> {
    let e = estimate(scene);
    let file = scene.source.display().to_string();
    if let Some(limit) = limit {
        if not_within(e.memory_bytes, limit) {
            let key = if matches!(scene.kind, SceneKind::Specimen(_))
                && BYTES_PER_PARTICLE * e.particles > 0.5 * e.memory_bytes
            {
                "specimen"
            } else {
                "output.sample_every"
            };
            return Err(Error::scene(
                file,
                key,
                format!(
                    "the run needs about {} of memory ({:.3e} particles, {:.3e} contacts, {:.3e} samples over {:.3e} steps), \
                     more than the {} available (--max-memory sets the limit): make the specimen smaller or sample less often",
                    gib(e.memory_bytes),
                    e.particles,
                    e.contacts,
                    e.samples,
                    e.steps,
                    gib(limit)
                ),
            ));
        }
    }
    if not_within(e.snapshot_bytes, MAX_SNAPSHOT_BYTES) {
        return Err(Error::scene(
            file,
            "output.snapshot_every",
            format!(
                "{:.3e} snapshots of {:.3e} particles would write about {} of VTK and MCAP (at most {}): snapshot less often",
                e.snapshots,
                e.particles,
                gib(e.snapshot_bytes),
                gib(MAX_SNAPSHOT_BYTES)
            ),
        ));
    }
    Ok(e)
}
