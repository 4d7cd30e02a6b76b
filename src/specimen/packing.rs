//! Seeded sphere packings (SPEC §8): aggregates placed largest first without
//! overlap, then mastic spheres at random, relaxed until overlaps are small
//! and uniform. Deterministic for a seed, whatever the thread count.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// A particle phase.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Phase {
    /// Mastic (filler, fine aggregate < 2 mm and bitumen).
    Mastic = 0,
    /// Coarse aggregate.
    Aggregate = 1,
}

/// A packing before tessellation.
#[derive(Clone, Debug, Default)]
pub struct Packing {
    /// Centres, m.
    pub centres: Vec<[f64; 3]>,
    /// Radii, m.
    pub radii: Vec<f64>,
    /// Phases.
    pub phases: Vec<Phase>,
}

/// Relaxation sweeps over the mastic (the scene's default).
pub const RELAX_SWEEPS: usize = crate::scene::DEFAULT_RELAX_SWEEPS;

/// Centres are kept this far inside the box faces, m.
const INSET: f64 = 1e-9;

/// Place `count` spheres of radius `r` in the box by random sequential
/// addition, overlapping those already placed by at most `max_overlap_rel`
/// of the sum of radii.
pub fn place_aggregates(
    p: &mut Packing,
    rng: &mut ChaCha8Rng,
    size: [f64; 3],
    r: f64,
    count: usize,
    max_tries: usize,
    max_overlap_rel: f64,
) -> Result<(), String> {
    for k in 0..count {
        let mut placed = false;
        for _ in 0..max_tries {
            let c = [0, 1, 2]
                .map(|d| rng.random_range(r.min(size[d] / 2.0)..=(size[d] - r).max(size[d] / 2.0)));
            let free = p.centres.iter().zip(&p.radii).all(|(q, &rq)| {
                let d2 = (0..3).map(|d| (c[d] - q[d]).powi(2)).sum::<f64>();
                d2 >= ((r + rq) * (1.0 - max_overlap_rel)).powi(2)
            });
            if free {
                p.centres.push(c);
                p.radii.push(r);
                p.phases.push(Phase::Aggregate);
                placed = true;
                break;
            }
        }
        if !placed {
            return Err(format!(
                "could not place aggregate {} of {count} (diameter {:.3} mm) with at most {:.0} % overlap after {max_tries} tries: \
                 the aggregate volumes do not fit the box",
                k + 1,
                2e3 * r,
                100.0 * max_overlap_rel
            ));
        }
    }
    Ok(())
}

/// The mastic diameter distribution: Beta(α, β) with α + β = 5 scaled to
/// [d_min, d_max], α = 5·(mean − d_min)/(d_max − d_min) (the paper's
/// means give Beta(3, 2) for 1.8 mm and Beta(2, 3) for 1.7 mm on
/// [1.5, 2.0] mm: standard deviation 0.1 mm). `None` for a single size.
pub fn diameter_shape(d_min: f64, d_max: f64, mean: f64) -> Option<rand_distr::Beta<f64>> {
    if d_max <= d_min {
        return None;
    }
    let alpha = 5.0 * (mean - d_min) / (d_max - d_min);
    rand_distr::Beta::new(alpha, 5.0 - alpha).ok()
}

/// Add mastic spheres with diameters in [d_min, d_max] of mean `mean`
/// ([`diameter_shape`]) until their total volume reaches `volume` (m³);
/// centres at random, outside aggregates.
#[allow(clippy::too_many_arguments)]
pub fn add_mastic(
    p: &mut Packing,
    rng: &mut ChaCha8Rng,
    size: [f64; 3],
    d_min: f64,
    d_max: f64,
    mean: f64,
    volume: f64,
) {
    use rand_distr::Distribution as _;
    let shape = diameter_shape(d_min, d_max, mean);
    let n_agg = p.centres.len();
    let mut v = 0.0;
    while v < volume {
        let d = match &shape {
            Some(b) => d_min + (d_max - d_min) * b.sample(rng),
            None => d_min,
        };
        let vol = std::f64::consts::PI / 6.0 * d * d * d;
        // Stop at the count whose volume is nearest the target.
        if v + vol - volume > volume - v {
            break;
        }
        let r = 0.5 * d;
        let c = loop {
            let c = [0, 1, 2].map(|k| rng.random_range(0.0..size[k]));
            let inside_agg = (0..n_agg).any(|a| {
                let q = p.centres[a];
                let d2 = (0..3).map(|k| (c[k] - q[k]).powi(2)).sum::<f64>();
                d2 < p.radii[a] * p.radii[a]
            });
            if !inside_agg {
                break c;
            }
        };
        p.centres.push(c);
        p.radii.push(r);
        p.phases.push(Phase::Mastic);
        v += vol;
    }
}

/// Relax overlaps: each sweep moves every mastic sphere by half the sum of
/// its overlap vectors (a Jacobi step on the overlap energy), keeping centres
/// in the box; aggregates stay fixed. Jacobi, so the result does not depend
/// on the thread count.
pub fn relax(p: &mut Packing, size: [f64; 3], sweeps: usize) {
    let n = p.centres.len();
    if n == 0 {
        return;
    }
    let r_max_mastic = p
        .radii
        .iter()
        .zip(&p.phases)
        .filter(|(_, ph)| **ph == Phase::Mastic)
        .map(|(r, _)| *r)
        .fold(0.0, f64::max);
    let cell = 2.0 * r_max_mastic;
    let dims = [0, 1, 2].map(|d| ((size[d] / cell).ceil() as usize).max(1));
    let aggregates: Vec<usize> = (0..n)
        .filter(|&i| p.phases[i] == Phase::Aggregate)
        .collect();
    for _ in 0..sweeps {
        // Bin the mastic.
        let key = |c: [f64; 3]| -> [usize; 3] {
            [0, 1, 2].map(|d| ((c[d] / cell).floor().max(0.0) as usize).min(dims[d] - 1))
        };
        let n_cells = dims[0] * dims[1] * dims[2];
        let mut start = vec![0u32; n_cells + 1];
        let lin = |k: [usize; 3]| (k[2] * dims[1] + k[1]) * dims[0] + k[0];
        for i in 0..n {
            if p.phases[i] == Phase::Mastic {
                start[lin(key(p.centres[i])) + 1] += 1;
            }
        }
        for i in 0..n_cells {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut items = vec![0u32; start[n_cells] as usize];
        for i in 0..n {
            if p.phases[i] == Phase::Mastic {
                let k = lin(key(p.centres[i]));
                items[fill[k] as usize] = i as u32;
                fill[k] += 1;
            }
        }
        let centres = &p.centres;
        let radii = &p.radii;
        let phases = &p.phases;
        let moves: Vec<[f64; 3]> = (0..n)
            .into_par_iter()
            .map(|i| {
                if phases[i] != Phase::Mastic {
                    return [0.0; 3];
                }
                let c = centres[i];
                let k = key(c);
                let mut m = [0.0; 3];
                let mut push = |j: usize| {
                    if j == i {
                        return;
                    }
                    let dv = [
                        c[0] - centres[j][0],
                        c[1] - centres[j][1],
                        c[2] - centres[j][2],
                    ];
                    let d = (dv[0] * dv[0] + dv[1] * dv[1] + dv[2] * dv[2]).sqrt();
                    let overlap = radii[i] + radii[j] - d;
                    if overlap > 0.0 && d > 0.0 {
                        // Aggregates do not move: the mastic takes all of it.
                        let share = if phases[j] == Phase::Aggregate {
                            1.0
                        } else {
                            0.5
                        };
                        for a in 0..3 {
                            m[a] += share * overlap * dv[a] / d;
                        }
                    }
                };
                for z in k[2].saturating_sub(1)..=(k[2] + 1).min(dims[2] - 1) {
                    for y in k[1].saturating_sub(1)..=(k[1] + 1).min(dims[1] - 1) {
                        for x in k[0].saturating_sub(1)..=(k[0] + 1).min(dims[0] - 1) {
                            let idx = lin([x, y, z]);
                            for &j in &items[start[idx] as usize..start[idx + 1] as usize] {
                                push(j as usize);
                            }
                        }
                    }
                }
                for &a in &aggregates {
                    push(a);
                }
                // Under-relax: many neighbours push at once.
                [0.5 * m[0], 0.5 * m[1], 0.5 * m[2]]
            })
            .collect();
        for (i, mv) in moves.iter().enumerate() {
            for d in 0..3 {
                // Strictly inside: a centre on the boundary is outside for voro++.
                p.centres[i][d] = (p.centres[i][d] + mv[d]).clamp(INSET, size[d] - INSET);
            }
        }
    }
}

/// A seeded random generator.
pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}
