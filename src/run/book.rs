//! The bookkeeping of a specimen run besides the stepper state: the samples,
//! the peak over every step, the post-peak stop and the damage map at the
//! peak sample. Checkpointed with the state, so a resume continues it.

use serde::{Deserialize, Serialize};

use crate::dem::{self, Measures, Model, WallForces};
use crate::record::{Sample, SpecimenSample};

/// The post-peak stop needs the strain past this multiple of the strain at
/// the peak, so start-up transients cannot end a run.
pub const POST_PEAK_STRAIN_FACTOR: f64 = 1.2;

/// A wall stress beyond this multiple of the scene's largest contact
/// strength (max of σ_t and τ) stops the run as unstable at once.
pub const STRESS_FACTOR: f64 = 20.0;

/// Everything the loop carries besides the stepper state (checkpointed).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Book {
    /// Written samples.
    pub samples: Vec<SpecimenSample>,
    /// Peak gross stress over every step, Pa.
    pub peak_gross: f64,
    /// Net stress at that step, Pa.
    pub peak_net: f64,
    /// Strain at the peak.
    pub strain_at_peak: f64,
    /// Step of the peak.
    pub peak_step: u64,
    /// Damage of every contact at the sample of the highest stress (maps).
    #[serde(skip)]
    pub damage_at_peak: Vec<f32>,
    /// The highest sampled gross stress, Pa (−∞ before the first sample:
    /// stored as JSON `null`, which JSON has instead of infinities, and
    /// read back as −∞, so a checkpoint at step 0 resumes).
    #[serde(with = "neg_infinity_as_null")]
    pub peak_sample_gross: f64,
    /// Steps of the snapshots written.
    pub snapshots: Vec<u64>,
    /// Wall-clock seconds spent stepping before this process (resumes).
    pub wall_s_before: f64,
}

impl Book {
    /// The book of a run that has not started.
    pub fn new() -> Self {
        Self {
            peak_sample_gross: f64::NEG_INFINITY,
            ..Self::default()
        }
    }

    /// Track the peak over the wall forces of steps `first..` of a chunk.
    /// `Ok(true)` when the post-peak stop (`frac` of the peak) holds at one
    /// of them; `Err` names the first step whose wall stress is not finite
    /// or beyond `stress_limit`.
    pub fn track(
        &mut self,
        m: &Model,
        first: u64,
        forces: &[WallForces],
        frac: f64,
        stress_limit: Option<f64>,
    ) -> Result<bool, String> {
        let mut post_peak = false;
        for (k, f) in forces.iter().enumerate() {
            let n = first + k as u64;
            let strain = m.strain_at(n);
            let gross = f.top / m.area_gross;
            let bottom = f.bottom / m.area_gross;
            if !(gross.is_finite() && bottom.is_finite())
                || stress_limit.is_some_and(|l| gross.abs() > l || bottom.abs() > l)
            {
                return Err(format!(
                    "step {n}: wall stress {gross:.4e} Pa (top), {bottom:.4e} Pa (bottom), beyond {STRESS_FACTOR}× the largest contact strength \
                     ({:.4e} Pa) or not finite: the integration is unstable; lower time.dt or raise time.mass_scaling",
                    stress_limit.unwrap_or(f64::NAN) / STRESS_FACTOR
                ));
            }
            if gross > self.peak_gross {
                self.peak_gross = gross;
                self.peak_net = f.top / m.area_net;
                self.strain_at_peak = strain;
                self.peak_step = n;
            }
            post_peak |= frac > 0.0
                && self.peak_gross > 0.0
                && gross < frac * self.peak_gross
                && strain > POST_PEAK_STRAIN_FACTOR * self.strain_at_peak;
        }
        Ok(post_peak)
    }

    /// Write a sample of the state whose measures are `ms` (after the step
    /// whose start had wall forces `f`). `true` when it is the highest
    /// sample so far: the caller keeps its damage map in `damage_at_peak`.
    pub fn sample(&mut self, m: &Model, ms: &Measures, f: WallForces) -> bool {
        let s = take_sample(m, ms, f);
        let highest = s.stress_gross_pa > self.peak_sample_gross;
        if highest {
            self.peak_sample_gross = s.stress_gross_pa;
        }
        self.samples.push(s);
        highest
    }

    /// Whether the post-peak stop holds at the last sample: the stress is
    /// below `frac` of the peak past the peak, and the specimen is damaged
    /// (a drop before any contact is damaged is the elastic start-up
    /// oscillation, which a heavy mass scaling makes deep, not a post-peak).
    pub fn post_peak_stop_holds(&self, frac: f64) -> bool {
        self.samples.last().is_some_and(|s| {
            post_peak_stop(
                frac,
                (self.peak_gross, self.strain_at_peak),
                (s.stress_gross_pa, s.strain, s.damage[dem::DAMAGE_ALL]),
            )
        })
    }

    /// The samples as the scene-independent curve (gross stress, all damage).
    pub fn curve(&self) -> Vec<Sample> {
        self.samples
            .iter()
            .map(|s| Sample {
                time_s: s.time_s,
                strain: s.strain,
                stress_pa: s.stress_gross_pa,
                damage: s.damage[dem::DAMAGE_ALL],
            })
            .collect()
    }
}

/// The post-peak stop rule on one sample `(gross stress Pa, strain, damage
/// of all contacts)` against the `(peak gross stress Pa, strain at it)` so
/// far: below `frac` of the peak, past [`POST_PEAK_STRAIN_FACTOR`] × the
/// peak's strain, and damaged (the report applies the same rule to a run
/// in progress, `gkdem reproduce`).
pub fn post_peak_stop(
    frac: f64,
    (peak, strain_at_peak): (f64, f64),
    sample: (f64, f64, f64),
) -> bool {
    let (stress, strain, damage) = sample;
    frac > 0.0
        && peak > 0.0
        && stress < frac * peak
        && strain > POST_PEAK_STRAIN_FACTOR * strain_at_peak
        && damage > 0.0
}

fn take_sample(m: &Model, ms: &Measures, f: WallForces) -> SpecimenSample {
    let n = ms.step - 1;
    let d = &ms.damage;
    let all = dem::DAMAGE_ALL;
    SpecimenSample {
        step: n,
        time_s: n as f64 * m.dt,
        strain: m.strain_at(n),
        stress_gross_pa: f.top / m.area_gross,
        stress_net_pa: f.top / m.area_net,
        stress_bottom_pa: f.bottom / m.area_gross,
        damage: [0, 1, 2, all].map(|t| d.whole[t].measure()),
        damage_notch_zone: d.notch_zone[all].measure(),
        damaged_over_075: d.whole[all].damaged_over_075,
        broken: d.whole[all].broken,
        kinetic_energy_j: ms.kinetic_energy,
        wall_work_j: ms.wall_work,
    }
}

/// An f64 that may be −∞ in JSON: `null` for any non-finite value, read
/// back as −∞ (the only non-finite value the book holds).
mod neg_infinity_as_null {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_f64(*v)
        } else {
            s.serialize_none()
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NEG_INFINITY))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(strain: f64, stress: f64, damage: f64) -> SpecimenSample {
        SpecimenSample {
            step: 0,
            time_s: 0.0,
            strain,
            stress_gross_pa: stress,
            stress_net_pa: stress,
            stress_bottom_pa: stress,
            damage: [0.0, 0.0, damage, damage],
            damage_notch_zone: damage,
            damaged_over_075: 0,
            broken: 0,
            kinetic_energy_j: 0.0,
            wall_work_j: 0.0,
        }
    }

    /// The book of a run stopped at step 0 (no sample yet, the highest
    /// sample −∞) goes through the checkpoint's JSON and back unchanged.
    #[test]
    fn a_book_before_its_first_sample_reads_back() {
        let b = Book::new();
        let text = serde_json::to_string(&b).unwrap();
        assert!(text.contains("\"peak_sample_gross\":null"), "{text}");
        let back: Book = serde_json::from_str(&text).unwrap();
        assert_eq!(back.peak_sample_gross, f64::NEG_INFINITY);
        let mut c = b.clone();
        c.peak_sample_gross = 2.5e6;
        let back: Book = serde_json::from_str(&serde_json::to_string(&c).unwrap()).unwrap();
        assert_eq!(back.peak_sample_gross, 2.5e6);
    }

    #[test]
    fn the_post_peak_stop_needs_the_drop_past_the_peak_and_damage() {
        let mut b = Book::new();
        b.peak_gross = 1.0e6;
        b.strain_at_peak = 1e-5;
        // A start-up oscillation: deep below the peak, nothing damaged.
        b.samples.push(sample(1e-4, 0.1e6, 0.0));
        assert!(!b.post_peak_stop_holds(0.8));
        // The same drop with damage is a post-peak.
        b.samples.push(sample(1e-4, 0.1e6, 0.01));
        assert!(b.post_peak_stop_holds(0.8));
        assert!(!b.post_peak_stop_holds(0.0), "0 turns the stop off");
        // Too close to the peak's strain (a transient at the peak).
        b.samples.push(sample(1.1e-5, 0.1e6, 0.01));
        assert!(!b.post_peak_stop_holds(0.8));
        // Above the fraction.
        b.samples.push(sample(1e-4, 0.9e6, 0.01));
        assert!(!b.post_peak_stop_holds(0.8));
    }
}
