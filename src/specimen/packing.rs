//! Seeded sphere packings (SPEC §8): aggregates placed largest first without
//! overlap, then mastic spheres at random, relaxed until overlaps are small
//! and uniform. Deterministic for a seed, whatever the thread count.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::progress::Progress;
use crate::error::{Error, Result};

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

/// Whether a candidate at `c` of radius `r` is clear of the sphere at `q`
/// of radius `rq`: the placement test of [`place_aggregates`], one
/// floating-point expression whatever finds the spheres to test.
#[inline]
fn clear_of(c: [f64; 3], r: f64, q: [f64; 3], rq: f64, max_overlap_rel: f64) -> bool {
    let d2 = (0..3).map(|d| (c[d] - q[d]).powi(2)).sum::<f64>();
    d2 >= ((r + rq) * (1.0 - max_overlap_rel)).powi(2)
}

/// Relative widening of the boxes a [`CoverGrid`] bins (rounding of the
/// box edges and of the floor; the tests it stands for compare distances
/// within a few ulps, 1e-16).
const COVER_MARGIN_REL: f64 = 1e-9;

/// The cell index along one axis of a coordinate: the floor, clamped to the
/// grid (monotone in `x`, so a point inside a box has its cell inside the
/// box's cells).
#[inline]
fn axis_cell(x: f64, cell: f64, dim: usize) -> usize {
    ((x / cell).floor().max(0.0) as usize).min(dim - 1)
}

/// A uniform grid over the box `[0, size]` whose cells list the spheres
/// whose widened axis-aligned box `[q − h, q + h]` meets them, each cell's
/// list in insertion order. Every sphere within `h` of a point (along each
/// axis) is then in the list of the point's cell, so a test that can only
/// fail within `h` needs only that list: an exact pruning, whatever the
/// test (points outside the box fall in the border cells).
#[derive(Debug)]
struct CoverGrid {
    cell: f64,
    dims: [usize; 3],
    /// Per cell, the last node of its list (`u32::MAX`: empty).
    head: Vec<u32>,
    /// Per node, the previous node of the same cell, and its sphere.
    next: Vec<u32>,
    item: Vec<u32>,
    /// Absolute widening, m.
    margin: f64,
}

impl CoverGrid {
    /// A grid over `size` with cells of about `cell` (larger where that
    /// would make more than `max_cells` cells).
    fn new(size: [f64; 3], cell: f64, max_cells: usize) -> Self {
        let longest = size[0].max(size[1]).max(size[2]);
        let mut cell = if cell.is_finite() && cell > 0.0 {
            cell
        } else {
            longest
        };
        let dims = loop {
            let dims = [0, 1, 2].map(|d| (size[d] / cell).ceil().max(1.0));
            if dims[0] * dims[1] * dims[2] <= max_cells.max(1) as f64 {
                break dims.map(|n| n as usize);
            }
            cell *= 1.5;
        };
        Self {
            cell,
            dims,
            head: vec![u32::MAX; dims[0] * dims[1] * dims[2]],
            next: Vec::new(),
            item: Vec::new(),
            margin: 1e-12 * longest,
        }
    }

    fn lin(&self, k: [usize; 3]) -> usize {
        (k[2] * self.dims[1] + k[1]) * self.dims[0] + k[0]
    }

    /// The cell of a point.
    fn cell_of(&self, c: [f64; 3]) -> usize {
        self.lin([0, 1, 2].map(|d| axis_cell(c[d], self.cell, self.dims[d])))
    }

    /// Bin sphere `index` at `q` in every cell its box of half-width `h` meets.
    fn insert(&mut self, index: u32, q: [f64; 3], h: f64) {
        let h = h * (1.0 + COVER_MARGIN_REL) + self.margin;
        let lo = [0, 1, 2].map(|d| axis_cell(q[d] - h, self.cell, self.dims[d]));
        let hi = [0, 1, 2].map(|d| axis_cell(q[d] + h, self.cell, self.dims[d]));
        for z in lo[2]..=hi[2] {
            for y in lo[1]..=hi[1] {
                for x in lo[0]..=hi[0] {
                    let k = self.lin([x, y, z]);
                    self.next.push(self.head[k]);
                    self.item.push(index);
                    self.head[k] = (self.item.len() - 1) as u32;
                }
            }
        }
    }

    /// Visit the spheres listed in the cell of `c`, the last inserted first;
    /// stop at the first for which `f` is false. Returns whether none was.
    fn all_near(&self, c: [f64; 3], mut f: impl FnMut(usize) -> bool) -> bool {
        let mut node = self.head[self.cell_of(c)];
        while node != u32::MAX {
            if !f(self.item[node as usize] as usize) {
                return false;
            }
            node = self.next[node as usize];
        }
        true
    }

    /// The grid with every cell's list contiguous, in insertion order (for
    /// the queries of a grid that is not added to any more: a walk down a
    /// linked list jumps about memory).
    fn freeze(&self) -> FrozenGrid {
        let n_cells = self.head.len();
        let mut start = Vec::with_capacity(n_cells + 1);
        let mut items = Vec::with_capacity(self.item.len());
        start.push(0u32);
        for k in 0..n_cells {
            let first = items.len();
            let mut node = self.head[k];
            while node != u32::MAX {
                items.push(self.item[node as usize]);
                node = self.next[node as usize];
            }
            items[first..].reverse();
            start.push(items.len() as u32);
        }
        FrozenGrid {
            cell: self.cell,
            dims: self.dims,
            start,
            items,
        }
    }
}

/// A [`CoverGrid`] frozen: each cell's spheres in one slice, in insertion
/// order.
#[derive(Debug)]
struct FrozenGrid {
    cell: f64,
    dims: [usize; 3],
    start: Vec<u32>,
    items: Vec<u32>,
}

impl FrozenGrid {
    /// The spheres listed in the cell of `c`, in insertion order.
    fn near(&self, c: [f64; 3]) -> &[u32] {
        let k = [0, 1, 2].map(|d| axis_cell(c[d], self.cell, self.dims[d]));
        let idx = (k[2] * self.dims[1] + k[1]) * self.dims[0] + k[0];
        &self.items[self.start[idx] as usize..self.start[idx + 1] as usize]
    }
}

/// At most this many grid cells per binned sphere (and a floor), so the
/// grids stay linear in the particle count whatever the radii.
fn max_cells(spheres: usize) -> usize {
    8 * spheres + 4096
}

/// Place `count` spheres of radius `r` in the box by random sequential
/// addition, overlapping those already placed by at most `max_overlap_rel`
/// of the sum of radii.
///
/// A candidate is tested only against the spheres a [`CoverGrid`] lists in
/// its cell (each sphere binned within the largest distance at which the
/// test can fail), so a placement costs about the number of tries, not
/// tries × spheres placed; the draws and the test are those of the plain
/// all-pairs loop, so the packing is the same bit for bit (tests/specimen_estimate.rs
/// compares the two). `progress` is ticked once per sphere placed (the
/// signal check; a line every few seconds).
#[allow(clippy::too_many_arguments)]
pub fn place_aggregates(
    p: &mut Packing,
    rng: &mut ChaCha8Rng,
    size: [f64; 3],
    r: f64,
    count: usize,
    max_tries: usize,
    max_overlap_rel: f64,
    progress: &Progress,
) -> Result<()> {
    // The test fails only where d < (r + r_q)·|1 − o|: that is how far
    // each sphere is binned. A non-finite reach (never from a valid scene)
    // falls back to testing every sphere.
    let shrink = (1.0 - max_overlap_rel).abs();
    let reach = |rq: f64| (r + rq) * shrink;
    let finite = reach(0.0).is_finite() && p.radii.iter().all(|&rq| reach(rq).is_finite());
    let mut grid = CoverGrid::new(size, 2.0 * reach(r), max_cells(p.centres.len() + count));
    if finite {
        for (i, (&q, &rq)) in p.centres.iter().zip(&p.radii).enumerate() {
            grid.insert(i as u32, q, reach(rq));
        }
    }
    let stage = format!("placing aggregates of {:.2} mm", 2e3 * r);
    for k in 0..count {
        progress.tick(&stage, k, count)?;
        let mut placed = false;
        for _ in 0..max_tries {
            let c = [0, 1, 2]
                .map(|d| rng.random_range(r.min(size[d] / 2.0)..=(size[d] - r).max(size[d] / 2.0)));
            let free = if finite {
                grid.all_near(c, |j| {
                    clear_of(c, r, p.centres[j], p.radii[j], max_overlap_rel)
                })
            } else {
                p.centres
                    .iter()
                    .zip(&p.radii)
                    .all(|(&q, &rq)| clear_of(c, r, q, rq, max_overlap_rel))
            };
            if free {
                if finite {
                    grid.insert(p.centres.len() as u32, c, reach(r));
                }
                p.centres.push(c);
                p.radii.push(r);
                p.phases.push(Phase::Aggregate);
                placed = true;
                break;
            }
        }
        if !placed {
            return Err(Error::scene(
                "specimen",
                "specimen.aggregate",
                format!(
                    "could not place aggregate {} of {count} (diameter {:.3} mm) with at most {:.0} % overlap after {max_tries} tries: \
                     the aggregate volumes do not fit the box",
                    k + 1,
                    2e3 * r,
                    100.0 * max_overlap_rel
                ),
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
/// centres at random, outside aggregates (the spheres already in `p`).
///
/// A centre is tested only against the spheres whose box of half-width
/// their radius holds it (a [`CoverGrid`]), not against every one: the same
/// draws and the same test, so the same packing bit for bit. `progress` is
/// ticked every 1,024 spheres (and every 65,536 rejected centres).
#[allow(clippy::too_many_arguments)]
pub fn add_mastic(
    p: &mut Packing,
    rng: &mut ChaCha8Rng,
    size: [f64; 3],
    d_min: f64,
    d_max: f64,
    mean: f64,
    volume: f64,
    progress: &Progress,
) -> Result<()> {
    use rand_distr::Distribution as _;
    const STAGE: &str = "adding mastic (mm³ of the mastic volume)";
    let shape = diameter_shape(d_min, d_max, mean);
    let n_agg = p.centres.len();
    // Inside a sphere only where d² < r²: each binned within its radius.
    let finite = p.radii.iter().all(|r| r.is_finite());
    let smallest = p.radii.iter().copied().fold(f64::INFINITY, f64::min);
    let mut grid = CoverGrid::new(size, 2.0 * smallest, max_cells(n_agg));
    if finite {
        for a in 0..n_agg {
            grid.insert(a as u32, p.centres[a], p.radii[a]);
        }
    }
    let grid = grid.freeze();
    let inside = |c: [f64; 3], a: usize| {
        let q = p.centres[a];
        let d2 = (0..3).map(|k| (c[k] - q[k]).powi(2)).sum::<f64>();
        d2 < p.radii[a] * p.radii[a]
    };
    let mut v = 0.0;
    let mut added = 0usize;
    let mut rejected = 0usize;
    let mut centres = Vec::new();
    let mut radii = Vec::new();
    while v < volume {
        if added.is_multiple_of(1024) {
            progress.tick(STAGE, (v * 1e9) as usize, (volume * 1e9) as usize)?;
        }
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
            let inside_agg = if finite {
                grid.near(c).iter().any(|&a| inside(c, a as usize))
            } else {
                (0..n_agg).any(|a| inside(c, a))
            };
            if !inside_agg {
                break c;
            }
            rejected += 1;
            if rejected.is_multiple_of(65_536) {
                progress.tick(STAGE, (v * 1e9) as usize, (volume * 1e9) as usize)?;
            }
        };
        centres.push(c);
        radii.push(r);
        added += 1;
        v += vol;
    }
    p.centres.extend(centres);
    p.radii.extend(radii);
    p.phases.extend(std::iter::repeat_n(Phase::Mastic, added));
    Ok(())
}

/// Relax overlaps: each sweep moves every mastic sphere by half the sum of
/// its overlap vectors (a Jacobi step on the overlap energy), keeping centres
/// in the box; aggregates stay fixed. Jacobi, so the result does not depend
/// on the thread count.
///
/// Mastic neighbours come from a grid of the mastic; aggregates from a
/// [`CoverGrid`] that lists, per cell, the aggregates within reach of a
/// mastic sphere there (radius + the largest mastic radius), in index
/// order: those farther away add nothing, so the sums are the same, term
/// for term and in the same order, as over every aggregate. `progress` is
/// ticked once per sweep.
pub fn relax(p: &mut Packing, size: [f64; 3], sweeps: usize, progress: &Progress) -> Result<()> {
    let n = p.centres.len();
    if n == 0 {
        return Ok(());
    }
    let r_max_mastic = p
        .radii
        .iter()
        .zip(&p.phases)
        .filter(|(_, ph)| **ph == Phase::Mastic)
        .map(|(r, _)| *r)
        .fold(0.0, f64::max);
    let aggregates: Vec<u32> = (0..n as u32)
        .filter(|&i| p.phases[i as usize] == Phase::Aggregate)
        .collect();
    let agg_grid = aggregate_grid(p, size, &aggregates, r_max_mastic);
    for sweep in 0..sweeps {
        progress.tick("relaxing the mastic (sweeps)", sweep, sweeps)?;
        let bins = MasticBins::new(p, size, 2.0 * r_max_mastic);
        let (centres, radii, phases) = (&p.centres, &p.radii, &p.phases);
        let (aggregates, agg_grid, bins) = (&aggregates, &agg_grid, &bins);
        let moves: Vec<[f64; 3]> = (0..n)
            .into_par_iter()
            .map(|i| {
                if phases[i] != Phase::Mastic {
                    return [0.0; 3];
                }
                let c = centres[i];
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
                bins.for_each_near(c, &mut push);
                let near = match agg_grid {
                    Some(g) => g.near(c),
                    None => &aggregates[..],
                };
                for &a in near {
                    push(a as usize);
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
    Ok(())
}

/// The aggregates binned by where a mastic sphere could overlap them
/// (d < r_i + r_a, so each is inserted with its radius plus the largest
/// mastic radius); `None` without aggregates or with a non-finite radius,
/// where every aggregate is looked at.
fn aggregate_grid(
    p: &Packing,
    size: [f64; 3],
    aggregates: &[u32],
    r_max_mastic: f64,
) -> Option<FrozenGrid> {
    let finite = !aggregates.is_empty()
        && r_max_mastic.is_finite()
        && aggregates.iter().all(|&a| p.radii[a as usize].is_finite());
    if !finite {
        return None;
    }
    let smallest = aggregates
        .iter()
        .map(|&a| p.radii[a as usize])
        .fold(f64::INFINITY, f64::min);
    let mut grid = CoverGrid::new(
        size,
        2.0 * (smallest + r_max_mastic),
        max_cells(aggregates.len()),
    );
    for &a in aggregates {
        let i = a as usize;
        grid.insert(a, p.centres[i], p.radii[i] + r_max_mastic);
    }
    Some(grid.freeze())
}

/// The mastic spheres binned on a grid of cells of one largest diameter,
/// each cell's spheres in index order (one relaxation sweep's neighbours).
struct MasticBins {
    cell: f64,
    dims: [usize; 3],
    start: Vec<u32>,
    items: Vec<u32>,
}

impl MasticBins {
    fn new(p: &Packing, size: [f64; 3], cell: f64) -> Self {
        let dims = [0, 1, 2].map(|d| ((size[d] / cell).ceil() as usize).max(1));
        let mut bins = MasticBins {
            cell,
            dims,
            start: Vec::new(),
            items: Vec::new(),
        };
        let n_cells = dims[0] * dims[1] * dims[2];
        let mut start = vec![0u32; n_cells + 1];
        let mastic = || (0..p.centres.len()).filter(|&i| p.phases[i] == Phase::Mastic);
        for i in mastic() {
            start[bins.lin(bins.key(p.centres[i])) + 1] += 1;
        }
        for i in 0..n_cells {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut items = vec![0u32; start[n_cells] as usize];
        for i in mastic() {
            let k = bins.lin(bins.key(p.centres[i]));
            items[fill[k] as usize] = i as u32;
            fill[k] += 1;
        }
        bins.start = start;
        bins.items = items;
        bins
    }

    fn key(&self, c: [f64; 3]) -> [usize; 3] {
        [0, 1, 2].map(|d| ((c[d] / self.cell).floor().max(0.0) as usize).min(self.dims[d] - 1))
    }

    fn lin(&self, k: [usize; 3]) -> usize {
        (k[2] * self.dims[1] + k[1]) * self.dims[0] + k[0]
    }

    /// `f` of every mastic sphere in the 27 cells around `c`, cell by cell
    /// (x fastest), each cell in index order.
    fn for_each_near(&self, c: [f64; 3], f: &mut impl FnMut(usize)) {
        let (k, dims) = (self.key(c), self.dims);
        for z in k[2].saturating_sub(1)..=(k[2] + 1).min(dims[2] - 1) {
            for y in k[1].saturating_sub(1)..=(k[1] + 1).min(dims[1] - 1) {
                for x in k[0].saturating_sub(1)..=(k[0] + 1).min(dims[0] - 1) {
                    let idx = self.lin([x, y, z]);
                    for &j in &self.items[self.start[idx] as usize..self.start[idx + 1] as usize] {
                        f(j as usize);
                    }
                }
            }
        }
    }
}

/// A seeded random generator.
pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cover_grid_lists_every_sphere_within_its_reach_in_order() {
        let size = [10.0, 7.0, 13.0];
        let mut rng = rng(3);
        // Some centres outside the box: they fall in the border cells.
        let spheres: Vec<([f64; 3], f64)> = (0..300)
            .map(|_| {
                (
                    [0, 1, 2].map(|d| rng.random_range(-1.0..size[d] + 1.0)),
                    rng.random_range(0.05..2.0),
                )
            })
            .collect();
        let mut grid = CoverGrid::new(size, 0.7, max_cells(spheres.len()));
        for (i, &(q, h)) in spheres.iter().enumerate() {
            grid.insert(i as u32, q, h);
        }
        let frozen = grid.freeze();
        for _ in 0..5000 {
            let c = [0, 1, 2].map(|d| rng.random_range(-0.5..size[d] + 0.5));
            let listed = frozen.near(c);
            let mut walked = Vec::new();
            assert!(grid.all_near(c, |j| {
                walked.push(j as u32);
                true
            }));
            walked.reverse();
            assert_eq!(listed, &walked[..]);
            assert!(listed.windows(2).all(|w| w[0] < w[1]), "insertion order");
            for (i, &(q, h)) in spheres.iter().enumerate() {
                if (0..3).all(|d| (c[d] - q[d]).abs() <= h) {
                    assert!(listed.contains(&(i as u32)), "sphere {i} missed at {c:?}");
                }
            }
        }
    }

    #[test]
    fn a_cover_grid_never_has_more_cells_than_allowed() {
        let g = CoverGrid::new([1.0, 1e-3, 1.0], 1e-6, 1000);
        assert!(g.head.len() <= 1000, "{}", g.head.len());
        let g = CoverGrid::new([1.0, 1.0, 1.0], f64::INFINITY, 1000);
        assert_eq!(g.head.len(), 1);
        let g = CoverGrid::new([1.0, 2.0, 3.0], 0.0, 1000);
        assert!(g.head.len() <= 6);
    }
}
