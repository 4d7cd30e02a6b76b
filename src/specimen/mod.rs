//! Specimens (SPEC §8): seeded packings, the Laguerre tessellation, notches,
//! the contact list with areas and contact points, glued wall contacts,
//! statistics, and a cache of generated specimens.
//!
//! Axes: x across the width (50 mm, the notch depth direction), y through the
//! thickness, z along the loading axis (80 mm). The bottom wall is z = 0, the
//! top wall z = H.

pub(crate) mod file;
pub mod laguerre;
pub mod packing;

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};

pub use crate::scene::SpecimenSpec;
pub use file::{read_specimen, write_specimen, FORMAT_VERSION};
pub use packing::Phase;

use crate::error::{Error, Result};

impl SpecimenSpec {
    /// Cache key: a hash of the generation parameters and the format version.
    /// A specimen without aggregates never uses `aggregate_overlap_max`, so
    /// its key is taken with the value the key always had for it (0.2, the
    /// default before mixtures moved to 0.05): its cached specimens and the
    /// checkpoints of its runs stay valid whatever the mixture default is.
    pub fn cache_key(&self) -> String {
        const OVERLAP_IN_KEY_WITHOUT_AGGREGATES: f64 = 0.2;
        let mut keyed = self.clone();
        if keyed.aggregates.is_empty() {
            keyed.aggregate_overlap_max = OVERLAP_IN_KEY_WITHOUT_AGGREGATES;
        }
        keyed.raw_key()
    }

    fn raw_key(&self) -> String {
        use sha2::Digest;
        let text = serde_json::to_string(&(FORMAT_VERSION, self)).unwrap_or_default();
        let h = sha2::Sha256::digest(text.as_bytes());
        h.iter().take(10).map(|b| format!("{b:02x}")).collect()
    }

    /// Whether `key` names this specimen: its [`Self::cache_key`] or, for a
    /// specimen without aggregates, the key it had while the overlap it does
    /// not use was in its key at the mixture default 0.05 (runs checkpointed
    /// in that time).
    pub fn has_key(&self, key: &str) -> bool {
        if key == self.cache_key() {
            return true;
        }
        let mut keyed = self.clone();
        keyed.aggregate_overlap_max = 0.05;
        keyed.aggregates.is_empty() && key == keyed.raw_key()
    }

    /// The notch-zone band: z within the notch height, x between the tips.
    pub fn in_notch_zone(&self, p: [f64; 3]) -> bool {
        let zc = 0.5 * self.size[2];
        (p[2] - zc).abs() <= 0.5 * self.notch_height
            && p[0] >= self.notch_depth
            && p[0] <= self.size[0] - self.notch_depth
    }

    /// Whether a centre lies in one of the two notches.
    pub fn in_notch(&self, p: [f64; 3]) -> bool {
        let zc = 0.5 * self.size[2];
        self.notch_depth > 0.0
            && (p[2] - zc).abs() < 0.5 * self.notch_height
            && (p[0] < self.notch_depth || p[0] > self.size[0] - self.notch_depth)
    }
}

/// Contact types (Table 6).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[repr(u8)]
pub enum ContactType {
    /// Aggregate-to-aggregate.
    AggregateAggregate = 0,
    /// Aggregate-to-mastic.
    AggregateMastic = 1,
    /// Mastic-to-mastic.
    MasticMastic = 2,
    /// Aggregate-to-wall.
    AggregateWall = 3,
    /// Mastic-to-wall.
    MasticWall = 4,
}

impl ContactType {
    /// All types, in Table 6's order.
    pub const ALL: [ContactType; 5] = [
        ContactType::AggregateAggregate,
        ContactType::AggregateMastic,
        ContactType::MasticMastic,
        ContactType::AggregateWall,
        ContactType::MasticWall,
    ];
    /// Snake-case name.
    pub fn name(self) -> &'static str {
        match self {
            ContactType::AggregateAggregate => "aggregate_aggregate",
            ContactType::AggregateMastic => "aggregate_mastic",
            ContactType::MasticMastic => "mastic_mastic",
            ContactType::AggregateWall => "aggregate_wall",
            ContactType::MasticWall => "mastic_wall",
        }
    }
    fn between(a: Phase, b: Phase) -> Self {
        match (a, b) {
            (Phase::Aggregate, Phase::Aggregate) => ContactType::AggregateAggregate,
            (Phase::Mastic, Phase::Mastic) => ContactType::MasticMastic,
            _ => ContactType::AggregateMastic,
        }
    }
    fn wall(a: Phase) -> Self {
        match a {
            Phase::Aggregate => ContactType::AggregateWall,
            Phase::Mastic => ContactType::MasticWall,
        }
    }
}

/// A particle–particle contact: one shared Laguerre face.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// First particle (i < j).
    pub i: u32,
    /// Second particle.
    pub j: u32,
    /// Face area A_c, m².
    pub area: f64,
    /// Face centroid: the contact point, m.
    pub point: [f64; 3],
    /// Unit normal from i to j at creation.
    pub normal: [f64; 3],
    /// L = r_i + r_j, m.
    pub length: f64,
    /// Contact type.
    pub kind: ContactType,
    /// Contact point in the notch-zone band.
    pub notch_zone: bool,
}

/// A glued particle–wall contact: a cell face on the bottom or top plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallContact {
    /// The particle.
    pub particle: u32,
    /// `false` = bottom (z = 0), `true` = top (z = H).
    pub top: bool,
    /// Face area, m².
    pub area: f64,
    /// Face centroid, m.
    pub point: [f64; 3],
    /// Contact type (aggregate or mastic to wall).
    pub kind: ContactType,
}

/// A generated specimen.
#[derive(Clone, Debug)]
pub struct Specimen {
    /// What it was generated from.
    pub spec: SpecimenSpec,
    /// Particle centres, m.
    pub centres: Vec<[f64; 3]>,
    /// Radii, m.
    pub radii: Vec<f64>,
    /// Phases.
    pub phases: Vec<Phase>,
    /// Particle–particle contacts.
    pub contacts: Vec<Contact>,
    /// Wall contacts.
    pub wall_contacts: Vec<WallContact>,
    /// Statistics of the generation.
    pub stats: SpecimenStats,
}

/// `specimen_stats.json`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct SpecimenStats {
    /// Particles (after notch removal).
    pub particles: usize,
    /// Particle–particle contacts.
    pub contacts: usize,
    /// Wall contacts.
    pub wall_contacts: usize,
    /// Contacts by type.
    pub contacts_by_type: std::collections::BTreeMap<String, usize>,
    /// Particles by phase.
    pub particles_by_phase: std::collections::BTreeMap<String, usize>,
    /// 2 × contacts / particles.
    pub mean_contacts_per_particle: f64,
    /// |Σ cell volumes − box volume| / box volume (before notch removal).
    pub cell_volume_rel_error: f64,
    /// Largest |A_ij − A_ji| / max(A) over faces seen from both sides.
    pub face_area_max_rel_asymmetry: f64,
    /// Largest centroid mismatch between the two sides of a face, m.
    pub face_centroid_max_mismatch_m: f64,
    /// Faces seen from one side only (degenerate slivers), and their largest area.
    pub one_sided_faces: usize,
    /// Faces dropped as round-off slivers (area < 1e-9 × the mean face area).
    pub sliver_faces: usize,
    /// Largest area of a one-sided face, m².
    pub one_sided_max_area_m2: f64,
    /// Mean of max(0, r_i + r_j − d)/(r_i + r_j) over contacts.
    pub mean_overlap_rel: f64,
    /// Largest of the same.
    pub max_overlap_rel: f64,
    /// Particles removed by the notches.
    pub removed_by_notches: usize,
    /// Empty Laguerre cells (particles with no cell: left out).
    pub empty_cells: usize,
    /// Wall-clock time of the packing, s.
    pub generation_s: f64,
    /// Wall-clock time of the tessellation, s.
    pub tessellation_s: f64,
}

/// Faces smaller than this fraction of the mean face area are slivers.
pub const SLIVER_REL_AREA: f64 = 1e-9;

/// Generate a specimen (no cache).
pub fn generate(spec: &SpecimenSpec) -> Result<Specimen> {
    let t0 = Instant::now();
    let mut p = packing::Packing::default();
    if let Some(d) = spec.lattice_spacing {
        // Simple cubic: every cell is a d-cube, every face a d² contact
        // (edge and corner neighbours give zero-area slivers, dropped).
        let n = spec.size.map(|l| (l / d).round() as usize);
        for k in 0..n[2] {
            for j in 0..n[1] {
                for i in 0..n[0] {
                    p.centres.push([i, j, k].map(|c| (c as f64 + 0.5) * d));
                    p.radii.push(0.5 * d);
                    p.phases.push(Phase::Mastic);
                }
            }
        }
        let generation_s = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let tess = laguerre::tessellate(&p.centres, &p.radii, [0.0; 3], spec.size, d);
        return Ok(assemble(
            spec,
            p,
            &tess,
            generation_s,
            t1.elapsed().as_secs_f64(),
        ));
    }
    let mut rng = packing::rng(spec.seed);
    for &(d, n) in &spec.aggregates {
        packing::place_aggregates(
            &mut p,
            &mut rng,
            spec.size,
            0.5 * d,
            n,
            20_000,
            spec.aggregate_overlap_max,
        )
        .map_err(|m| Error::scene("specimen", "specimen.aggregate", m))?;
    }
    packing::add_mastic(
        &mut p,
        &mut rng,
        spec.size,
        spec.mastic_diameter[0],
        spec.mastic_diameter[1],
        spec.mastic_diameter_mean,
        spec.mastic_volume,
    );
    packing::relax(&mut p, spec.size, spec.relax_sweeps);
    let generation_s = t0.elapsed().as_secs_f64();

    let t1 = Instant::now();
    let grid_radius = spec.mastic_diameter[1];
    let tess = laguerre::tessellate(&p.centres, &p.radii, [0.0; 3], spec.size, grid_radius);
    let tessellation_s = t1.elapsed().as_secs_f64();
    Ok(assemble(spec, p, &tess, generation_s, tessellation_s))
}

fn assemble(
    spec: &SpecimenSpec,
    p: packing::Packing,
    tess: &laguerre::Tessellation,
    generation_s: f64,
    tessellation_s: f64,
) -> Specimen {
    let n = p.centres.len();
    let vbox = spec.size[0] * spec.size[1] * spec.size[2];
    let vsum: f64 = tess.volumes.iter().sum();
    let faces = shared_faces(tess);
    let (new_index, keep, empty) = kept_particles(spec, &p, tess);
    let removed = n - keep.len() - empty;
    let (contacts, overlap_sum, overlap_max) = contact_list(spec, &p, &faces.faces, &new_index);
    let walls = wall_contacts(spec, &p, tess, &keep, &new_index);
    let centres: Vec<[f64; 3]> = keep.iter().map(|&i| p.centres[i]).collect();
    let radii: Vec<f64> = keep.iter().map(|&i| p.radii[i]).collect();
    let phases: Vec<Phase> = keep.iter().map(|&i| p.phases[i]).collect();
    let by_type = count_by_type(&contacts, &walls);
    let mut by_phase = std::collections::BTreeMap::new();
    by_phase.insert(
        "mastic".to_string(),
        phases.iter().filter(|p| **p == Phase::Mastic).count(),
    );
    by_phase.insert(
        "aggregate".to_string(),
        phases.iter().filter(|p| **p == Phase::Aggregate).count(),
    );
    let stats = SpecimenStats {
        particles: centres.len(),
        contacts: contacts.len(),
        wall_contacts: walls.len(),
        contacts_by_type: by_type,
        particles_by_phase: by_phase,
        mean_contacts_per_particle: 2.0 * contacts.len() as f64 / centres.len().max(1) as f64,
        cell_volume_rel_error: (vsum - vbox).abs() / vbox,
        face_area_max_rel_asymmetry: faces.asymmetry,
        face_centroid_max_mismatch_m: faces.centroid_mismatch,
        one_sided_faces: faces.one_sided,
        sliver_faces: faces.slivers,
        one_sided_max_area_m2: faces.one_sided_max_area,
        mean_overlap_rel: overlap_sum / contacts.len().max(1) as f64,
        max_overlap_rel: overlap_max,
        removed_by_notches: removed,
        empty_cells: empty,
        generation_s,
        tessellation_s,
    };
    Specimen {
        spec: spec.clone(),
        centres,
        radii,
        phases,
        contacts,
        wall_contacts: walls,
        stats,
    }
}

/// The faces between two cells, each once, with the two-sided checks made
/// before the notches remove anything.
struct SharedFaces {
    /// `(i, j, area, point)` with `i < j`, the two sides averaged.
    faces: Vec<(usize, usize, f64, [f64; 3])>,
    /// Largest relative area difference between a face's two sides.
    asymmetry: f64,
    /// Largest distance between a face's two centroids, m.
    centroid_mismatch: f64,
    /// Faces that only one of their cells has, and the largest of them, m².
    one_sided: usize,
    one_sided_max_area: f64,
    /// Round-off slivers dropped.
    slivers: usize,
}

fn shared_faces(tess: &laguerre::Tessellation) -> SharedFaces {
    // Faces below 1e-9 of the mean face area are round-off slivers (where
    // four or more cells nearly meet): dropped from both sides, counted.
    let (sum_a, count_a) = tess
        .faces
        .iter()
        .flatten()
        .filter(|f| f.neighbour >= 0)
        .fold((0.0, 0usize), |(s, c), f| (s + f.area, c + 1));
    let sliver = SLIVER_REL_AREA * sum_a / count_a.max(1) as f64;
    // One pass over the shared faces, each taken once with both of its
    // sides: two-sided checks (before the notches remove anything), then
    // one (i, j, area, point) per face, the two sides averaged.
    let mut asym: f64 = 0.0;
    let mut mismatch: f64 = 0.0;
    let mut one_sided = 0;
    let mut one_sided_max: f64 = 0.0;
    let mut slivers = 0;
    let mut shared: Vec<(usize, usize, f64, [f64; 3])> = Vec::with_capacity(count_a / 2 + 1);
    for (i, faces) in tess.faces.iter().enumerate() {
        for f in faces.iter().filter(|f| f.neighbour >= 0) {
            let j = f.neighbour as usize;
            let other = tess.faces[j].iter().find(|g| g.neighbour == i as i64);
            if j < i && other.is_some() {
                continue; // taken from the lower index
            }
            if f.area.max(other.map_or(0.0, |g| g.area)) < sliver {
                slivers += 1;
                continue;
            }
            let (area, point) = match other {
                Some(g) => {
                    asym = asym.max((f.area - g.area).abs() / f.area.max(g.area));
                    let d = (0..3)
                        .map(|k| (f.centroid[k] - g.centroid[k]).powi(2))
                        .sum::<f64>()
                        .sqrt();
                    mismatch = mismatch.max(d);
                    (
                        0.5 * (f.area + g.area),
                        [0, 1, 2].map(|k| 0.5 * (f.centroid[k] + g.centroid[k])),
                    )
                }
                None => {
                    one_sided += 1;
                    one_sided_max = one_sided_max.max(f.area);
                    (f.area, f.centroid)
                }
            };
            shared.push((i.min(j), i.max(j), area, point));
        }
    }
    SharedFaces {
        faces: shared,
        asymmetry: asym,
        centroid_mismatch: mismatch,
        one_sided,
        one_sided_max_area: one_sided_max,
        slivers,
    }
}

/// The particles outside the notches with a cell: the new index of every
/// particle (`u32::MAX` when dropped), the kept ones in order, and the
/// empty cells.
fn kept_particles(
    spec: &SpecimenSpec,
    p: &packing::Packing,
    tess: &laguerre::Tessellation,
) -> (Vec<u32>, Vec<usize>, usize) {
    let n = p.centres.len();
    // Notches: remove particles, renumber.
    let mut new_index = vec![u32::MAX; n];
    let mut keep = Vec::with_capacity(n);
    let mut empty = 0;
    #[allow(clippy::needless_range_loop)] // i indexes three parallel arrays
    for i in 0..n {
        if spec.in_notch(p.centres[i]) {
            continue;
        }
        if tess.faces[i].is_empty() {
            empty += 1;
            continue;
        }
        new_index[i] = keep.len() as u32;
        keep.push(i);
    }
    (new_index, keep, empty)
}

/// The contacts between kept particles, with the overlap sum and maximum.
fn contact_list(
    spec: &SpecimenSpec,
    p: &packing::Packing,
    shared: &[(usize, usize, f64, [f64; 3])],
    new_index: &[u32],
) -> (Vec<Contact>, f64, f64) {
    let mut contacts = Vec::new();
    let mut overlap_sum = 0.0;
    let mut overlap_max: f64 = 0.0;
    for &(i, j, area, point) in shared {
        if new_index[i] == u32::MAX || new_index[j] == u32::MAX {
            continue;
        }
        let dv = [0, 1, 2].map(|k| p.centres[j][k] - p.centres[i][k]);
        let d = (dv[0] * dv[0] + dv[1] * dv[1] + dv[2] * dv[2]).sqrt();
        let length = p.radii[i] + p.radii[j];
        let ov = ((length - d) / length).max(0.0);
        overlap_sum += ov;
        overlap_max = overlap_max.max(ov);
        contacts.push(Contact {
            i: new_index[i],
            j: new_index[j],
            area,
            point,
            normal: [dv[0] / d, dv[1] / d, dv[2] / d],
            length,
            kind: ContactType::between(p.phases[i], p.phases[j]),
            notch_zone: spec.in_notch_zone(point),
        });
    }
    (contacts, overlap_sum, overlap_max)
}

/// The faces of kept particles on the bottom and top planes (glued walls).
fn wall_contacts(
    spec: &SpecimenSpec,
    p: &packing::Packing,
    tess: &laguerre::Tessellation,
    keep: &[usize],
    new_index: &[u32],
) -> Vec<WallContact> {
    let mut walls = Vec::new();
    for &i in keep.iter().filter(|_| spec.walls) {
        for f in &tess.faces[i] {
            if f.neighbour == laguerre::SIDE_BOTTOM || f.neighbour == laguerre::SIDE_TOP {
                walls.push(WallContact {
                    particle: new_index[i],
                    top: f.neighbour == laguerre::SIDE_TOP,
                    area: f.area,
                    point: f.centroid,
                    kind: ContactType::wall(p.phases[i]),
                });
            }
        }
    }
    walls
}

/// Contacts by type (Table 6), walls included, every type listed.
fn count_by_type(
    contacts: &[Contact],
    walls: &[WallContact],
) -> std::collections::BTreeMap<String, usize> {
    let mut by_type = std::collections::BTreeMap::new();
    for t in ContactType::ALL {
        by_type.insert(t.name().to_string(), 0usize);
    }
    for c in contacts {
        *by_type.entry(c.kind.name().to_string()).or_default() += 1;
    }
    for w in walls {
        *by_type.entry(w.kind.name().to_string()).or_default() += 1;
    }
    by_type
}

/// The cache folder chosen with `--cache` (set once by the command line).
static CACHE_OVERRIDE: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();

/// Use `dir` as the specimen cache for the rest of the process (`--cache`).
pub fn set_cache_dir(dir: PathBuf) {
    let _ = CACHE_OVERRIDE.set(dir);
}

/// The specimen cache: `--cache DIR`, else `$GKDEM_CACHE`, else `out/cache/`
/// (git-ignored) beside the default output folders.
pub fn cache_dir() -> PathBuf {
    cache_dir_beside(None)
}

/// The specimen cache for a run writing into `out_dir`: `--cache DIR`,
/// else `$GKDEM_CACHE`, else `cache/` beside the output folder (so a run
/// with `--out` elsewhere needs nothing writable in the working directory).
pub fn cache_dir_beside(out_dir: Option<&Path>) -> PathBuf {
    if let Some(d) = CACHE_OVERRIDE.get() {
        return d.clone();
    }
    if let Some(d) = std::env::var_os("GKDEM_CACHE").filter(|d| !d.is_empty()) {
        return PathBuf::from(d);
    }
    match out_dir.and_then(Path::parent) {
        Some(parent) if !parent.as_os_str().is_empty() => parent.join("cache"),
        _ => Path::new("out").join("cache"),
    }
}

/// Load the specimen from the cache, or generate and cache it. Returns the
/// specimen and whether it came from the cache.
pub fn load_or_generate(spec: &SpecimenSpec, cache: &Path) -> Result<(Specimen, bool)> {
    let path = cache.join(format!("{}.gkspec", spec.cache_key()));
    if path.is_file() {
        match read_specimen(&path) {
            Ok(s) if s.spec == *spec => return Ok((s, true)),
            // A stale or damaged cache entry is regenerated, not trusted.
            _ => {}
        }
    }
    let s = generate(spec)?;
    crate::io::create_dir(cache)?;
    write_specimen(&path, &s)?;
    Ok((s, false))
}
