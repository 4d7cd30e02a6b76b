//! Laguerre (radical Voronoi) tessellation of weighted points in a box, in
//! pure Rust, parallel over cells (SPEC §8).
//!
//! Each cell starts as the box and is clipped by the radical plane of each
//! neighbour j, `n·(x − x_i) = h_ij` with `n = (x_j − x_i)/d` and
//! `h_ij = (d² + r_i² − r_j²)/(2d)`. Neighbours come from a uniform grid sized
//! by the small particles; the few large ones (aggregates) are in a list that
//! every cell checks, so the grid is not sized by the largest radius.
//!
//! Stopping: a plane can only cut the cell if `h_ij < R`, the largest vertex
//! distance of the current cell. Grid particles not yet visited lie at
//! `d ≥ D`, so their planes are at least `min_{d ≥ D} (d² + r_i² − r_g²)/(2d)`
//! away (r_g = the largest grid radius). That bound is *not* monotone in d
//! when r_i > r_g (it falls until d = √(r_i² − r_g²)), hence the minimum over
//! d ≥ D rather than its value at D.

use rayon::prelude::*;

use super::progress::Progress;
use crate::error::Result;

/// A face of a Laguerre cell.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Face {
    /// The neighbour across the face: a particle index (≥ 0) or a box side
    /// (`-1` x=0, `-2` x=W, `-3` y=0, `-4` y=T, `-5` z=0 (bottom), `-6` z=H (top)).
    pub neighbour: i64,
    /// Face area, m².
    pub area: f64,
    /// Face centroid (absolute), m.
    pub centroid: [f64; 3],
}

/// The tessellation: every cell's faces and volume.
#[derive(Clone, Debug)]
pub struct Tessellation {
    /// Faces of each cell.
    pub faces: Vec<Vec<Face>>,
    /// Volume of each cell, m³.
    pub volumes: Vec<f64>,
}

/// Box side labels.
pub const SIDE_BOTTOM: i64 = -5;
/// Box side labels.
pub const SIDE_TOP: i64 = -6;

#[derive(Clone, Default)]
struct Poly {
    verts: Vec<[f64; 3]>,
    faces: Vec<(i64, Vec<u32>)>,
}

#[inline]
fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline]
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline]
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The face a cut along the plane of normal `n` leaves: the cut points
/// `cap` (indices into `verts`) in angular order around `n`, counter-
/// clockwise seen from +n (outside); `None` below three points.
fn cap_face(n: [f64; 3], cap: &[u32], verts: &[[f64; 3]]) -> Option<Vec<u32>> {
    if cap.len() < 3 {
        return None;
    }
    let mut c = [0.0; 3];
    for &i in cap.iter() {
        let p = verts[i as usize];
        c = [c[0] + p[0], c[1] + p[1], c[2] + p[2]];
    }
    let k = 1.0 / cap.len() as f64;
    c = [c[0] * k, c[1] * k, c[2] * k];
    let a = if n[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let e1 = cross(n, a);
    let e2 = cross(n, e1);
    let mut ang: Vec<(f64, u32)> = cap
        .iter()
        .map(|&i| {
            let d = sub(verts[i as usize], c);
            (dot(d, e2).atan2(dot(d, e1)), i)
        })
        .collect();
    ang.sort_by(|x, y| x.0.total_cmp(&y.0));
    // e1 × e2 = n·|…|: increasing angle is counter-clockwise seen from +n (outside).
    Some(ang.into_iter().map(|(_, i)| i).collect())
}

impl Poly {
    /// The box [lo, hi] relative to origin `o`, faces counter-clockwise seen from outside.
    fn boxed(lo: [f64; 3], hi: [f64; 3], o: [f64; 3]) -> Self {
        let (l, h) = (sub(lo, o), sub(hi, o));
        let v = |x: bool, y: bool, z: bool| {
            [
                if x { h[0] } else { l[0] },
                if y { h[1] } else { l[1] },
                if z { h[2] } else { l[2] },
            ]
        };
        let verts = vec![
            v(false, false, false),
            v(true, false, false),
            v(true, true, false),
            v(false, true, false),
            v(false, false, true),
            v(true, false, true),
            v(true, true, true),
            v(false, true, true),
        ];
        let faces = vec![
            (-1, vec![0, 4, 7, 3]),
            (-2, vec![1, 2, 6, 5]),
            (-3, vec![0, 1, 5, 4]),
            (-4, vec![3, 7, 6, 2]),
            (-5, vec![0, 3, 2, 1]),
            (-6, vec![4, 5, 6, 7]),
        ];
        Self { verts, faces }
    }

    fn max_radius_sq(&self) -> f64 {
        self.verts.iter().map(|v| dot(*v, *v)).fold(0.0, f64::max)
    }

    /// Keep `n·x ≤ h`; the new face is labelled `label`. Returns whether it cut.
    fn clip(&mut self, n: [f64; 3], h: f64, label: i64, eps: f64, scratch: &mut Scratch) -> bool {
        let s = &mut scratch.dist;
        s.clear();
        s.extend(self.verts.iter().map(|v| dot(n, *v) - h));
        if s.iter().all(|&d| d <= eps) {
            return false;
        }
        if s.iter().all(|&d| d > -eps) {
            // Nothing of the cell is strictly inside: it vanishes.
            self.verts.clear();
            self.faces.clear();
            return true;
        }
        let map = &mut scratch.map;
        map.clear();
        let mut new_verts: Vec<[f64; 3]> = Vec::with_capacity(self.verts.len() + 8);
        for (i, v) in self.verts.iter().enumerate() {
            if s[i] <= eps {
                map.push(new_verts.len() as u32);
                new_verts.push(*v);
            } else {
                map.push(u32::MAX);
            }
        }
        let edges = &mut scratch.edges;
        edges.clear();
        let cap = &mut scratch.cap;
        cap.clear();
        let mut faces = Vec::with_capacity(self.faces.len() + 1);
        for (label_f, idx) in self.faces.drain(..) {
            let mut out: Vec<u32> = Vec::with_capacity(idx.len() + 2);
            let m = idx.len();
            for k in 0..m {
                let a = idx[k] as usize;
                let b = idx[(k + 1) % m] as usize;
                let (ia, ib) = (s[a] <= eps, s[b] <= eps);
                if ia {
                    out.push(map[a]);
                    if s[a] > -eps {
                        cap.push(map[a]);
                    }
                }
                if ia != ib {
                    let key = (a.min(b) as u32, a.max(b) as u32);
                    let id = match edges.iter().find(|e| e.0 == key) {
                        Some(e) => e.1,
                        None => {
                            let (va, vb) = (self.verts[a], self.verts[b]);
                            let t = (s[a] / (s[a] - s[b])).clamp(0.0, 1.0);
                            let p = [
                                va[0] + t * (vb[0] - va[0]),
                                va[1] + t * (vb[1] - va[1]),
                                va[2] + t * (vb[2] - va[2]),
                            ];
                            let id = new_verts.len() as u32;
                            new_verts.push(p);
                            edges.push((key, id));
                            cap.push(id);
                            id
                        }
                    };
                    out.push(id);
                }
            }
            out.dedup();
            if out.len() > 1 && out.first() == out.last() {
                out.pop();
            }
            if out.len() >= 3 {
                faces.push((label_f, out));
            }
        }
        // The new face: the points on the plane, in angular order around n.
        cap.sort_unstable();
        cap.dedup();
        if let Some(face) = cap_face(n, cap, &new_verts) {
            faces.push((label, face));
        }
        self.verts = new_verts;
        self.faces = faces;
        true
    }

    /// Volume (origin-based tetrahedra) and per-face (label, area, centroid relative).
    fn measure(&self) -> (f64, Vec<(i64, f64, [f64; 3])>) {
        let mut vol = 0.0;
        let mut out = Vec::with_capacity(self.faces.len());
        for (label, idx) in &self.faces {
            let v0 = self.verts[idx[0] as usize];
            let mut cen = [0.0; 3];
            let mut area = 0.0;
            for k in 1..idx.len() - 1 {
                let va = self.verts[idx[k] as usize];
                let vb = self.verts[idx[k + 1] as usize];
                let cr = cross(sub(va, v0), sub(vb, v0));
                let a = 0.5 * dot(cr, cr).sqrt();
                area += a;
                for d in 0..3 {
                    cen[d] += a * (v0[d] + va[d] + vb[d]) / 3.0;
                }
                vol += dot(v0, cross(va, vb)) / 6.0;
            }
            if area > 0.0 {
                cen = [cen[0] / area, cen[1] / area, cen[2] / area];
            }
            out.push((*label, area, cen));
        }
        (vol, out)
    }
}

#[derive(Default)]
struct Scratch {
    dist: Vec<f64>,
    map: Vec<u32>,
    edges: Vec<((u32, u32), u32)>,
    cap: Vec<u32>,
    cand: Vec<(f64, u32, [f64; 3])>,
}

/// A uniform grid over the small particles.
struct Grid {
    lo: [f64; 3],
    cell: f64,
    dims: [usize; 3],
    start: Vec<u32>,
    items: Vec<u32>,
}

impl Grid {
    fn new(lo: [f64; 3], hi: [f64; 3], cell: f64, centres: &[[f64; 3]], members: &[u32]) -> Self {
        let dims = [0, 1, 2].map(|d| (((hi[d] - lo[d]) / cell).ceil() as usize).max(1));
        let n_cells = dims[0] * dims[1] * dims[2];
        let mut count = vec![0u32; n_cells + 1];
        let key = |p: [f64; 3]| -> usize {
            let c = [0, 1, 2]
                .map(|d| (((p[d] - lo[d]) / cell).floor().max(0.0) as usize).min(dims[d] - 1));
            (c[2] * dims[1] + c[1]) * dims[0] + c[0]
        };
        for &m in members {
            count[key(centres[m as usize]) + 1] += 1;
        }
        for i in 0..n_cells {
            count[i + 1] += count[i];
        }
        let mut fill = count.clone();
        let mut items = vec![0u32; members.len()];
        for &m in members {
            let k = key(centres[m as usize]);
            items[fill[k] as usize] = m;
            fill[k] += 1;
        }
        Self {
            lo,
            cell,
            dims,
            start: count,
            items,
        }
    }

    fn coord(&self, p: [f64; 3]) -> [i64; 3] {
        [0, 1, 2].map(|d| {
            (((p[d] - self.lo[d]) / self.cell).floor() as i64).clamp(0, self.dims[d] as i64 - 1)
        })
    }

    /// Visit the particles of the cells at Chebyshev distance exactly `k` from `c`.
    fn shell(&self, c: [i64; 3], k: i64, mut f: impl FnMut(u32)) {
        for z in c[2] - k..=c[2] + k {
            if z < 0 || z >= self.dims[2] as i64 {
                continue;
            }
            for y in c[1] - k..=c[1] + k {
                if y < 0 || y >= self.dims[1] as i64 {
                    continue;
                }
                let edge_yz = (z - c[2]).abs() == k || (y - c[1]).abs() == k;
                let mut x = c[0] - k;
                while x <= c[0] + k {
                    if x >= 0 && x < self.dims[0] as i64 {
                        let idx =
                            ((z as usize) * self.dims[1] + y as usize) * self.dims[0] + x as usize;
                        for &m in
                            &self.items[self.start[idx] as usize..self.start[idx + 1] as usize]
                        {
                            f(m);
                        }
                    }
                    // Inside rows only the two end cells belong to the shell.
                    x += if edge_yz || x == c[0] + k { 1 } else { 2 * k };
                }
            }
        }
    }
}

/// Cells computed between two looks at the signal flag and the progress.
const TESSELLATION_BLOCK: usize = 16_384;

/// Tessellate `centres` with weights `radii` in the box [lo, hi]. Particles
/// with radius above `grid_radius` go in the list every cell checks. The
/// cells are computed in blocks of [`TESSELLATION_BLOCK`] (each cell on its
/// own, so the blocks change nothing), `progress` ticked between blocks:
/// `Err(Interrupted)` once a signal has arrived.
pub fn tessellate(
    centres: &[[f64; 3]],
    radii: &[f64],
    lo: [f64; 3],
    hi: [f64; 3],
    grid_radius: f64,
    progress: &Progress,
) -> Result<Tessellation> {
    let n = centres.len();
    let (small, big): (Vec<u32>, Vec<u32>) =
        (0..n as u32).partition(|&i| radii[i as usize] <= grid_radius);
    let r_grid = small.iter().map(|&i| radii[i as usize]).fold(0.0, f64::max);
    let size = [0, 1, 2].map(|d| hi[d] - lo[d]);
    // With no small particles the grid is one cell (everything is in `big`).
    let cell = if small.is_empty() {
        size[0].max(size[1]).max(size[2]).max(f64::MIN_POSITIVE)
    } else {
        2.0 * grid_radius
    };
    let grid = Grid::new(lo, hi, cell, centres, &small);
    let eps = 1e-13 * size[0].max(size[1]).max(size[2]);
    let mut results: Vec<(f64, Vec<Face>)> = Vec::with_capacity(n);
    let mut done = 0;
    while done < n {
        progress.tick("tessellating (cells)", done, n)?;
        let end = (done + TESSELLATION_BLOCK).min(n);
        results.par_extend(
            (done..end)
                .into_par_iter()
                .map_init(Scratch::default, |scratch, i| {
                    cell_of(i, centres, radii, lo, hi, &grid, &big, r_grid, eps, scratch)
                }),
        );
        done = end;
    }
    let (volumes, faces) = results.into_iter().unzip();
    Ok(Tessellation { faces, volumes })
}

#[allow(clippy::too_many_arguments)]
fn cell_of(
    i: usize,
    centres: &[[f64; 3]],
    radii: &[f64],
    lo: [f64; 3],
    hi: [f64; 3],
    grid: &Grid,
    big: &[u32],
    r_grid: f64,
    eps: f64,
    scratch: &mut Scratch,
) -> (f64, Vec<Face>) {
    let xi = centres[i];
    let ri2 = radii[i] * radii[i];
    let mut poly = Poly::boxed(lo, hi, xi);
    let plane = |j: u32| -> Option<(f64, u32, [f64; 3])> {
        if j as usize == i {
            return None;
        }
        let dv = sub(centres[j as usize], xi);
        let d2 = dot(dv, dv);
        if d2 == 0.0 {
            return None;
        }
        let d = d2.sqrt();
        let rj = radii[j as usize];
        let h = (d2 + ri2 - rj * rj) / (2.0 * d);
        Some((h, j, [dv[0] / d, dv[1] / d, dv[2] / d]))
    };
    let mut cand = std::mem::take(&mut scratch.cand);
    cand.clear();
    cand.extend(big.iter().filter_map(|&j| plane(j)));
    let c = grid.coord(xi);
    let max_k = grid.dims.iter().copied().max().unwrap_or(1) as i64;
    let mut k = 0;
    // Largest vertex distance², updated only when a plane cuts.
    let mut r2 = poly.max_radius_sq();
    loop {
        grid.shell(c, k, |j| {
            if let Some(p) = plane(j) {
                cand.push(p);
            }
        });
        cand.sort_by(|a, b| a.0.total_cmp(&b.0));
        for &(h, j, n) in cand.iter() {
            if poly.faces.is_empty() {
                break;
            }
            if h > 0.0 && h * h >= r2 {
                break;
            }
            if poly.clip(n, h, j as i64, eps, scratch) {
                r2 = poly.max_radius_sq();
            }
        }
        cand.clear();
        if poly.faces.is_empty() || k >= max_k {
            break;
        }
        // Unvisited grid particles are at d ≥ D = k·cell (x_i is in the centre cell).
        let dmin = k as f64 * grid.cell;
        let c0 = ri2 - r_grid * r_grid;
        let bound = if c0 > 0.0 && dmin * dmin < c0 {
            c0.sqrt()
        } else if dmin > 0.0 {
            (dmin * dmin + c0) / (2.0 * dmin)
        } else {
            f64::NEG_INFINITY
        };
        if bound > 0.0 && bound * bound >= r2 {
            break;
        }
        k += 1;
    }
    scratch.cand = cand;
    let (vol, measured) = poly.measure();
    let faces = measured
        .into_iter()
        .filter(|f| f.1 > 0.0)
        .map(|(nb, area, cen)| Face {
            neighbour: nb,
            area,
            centroid: [cen[0] + xi[0], cen[1] + xi[1], cen[2] + xi[2]],
        })
        .collect();
    (vol, faces)
}
