//! The contact pass of the CPU stepper, eight contacts at a time.
//!
//! **Storage.** The contact state lives in blocks of [`LANES`] contacts
//! (AoSoA): within a block each field is eight consecutive f64, one per
//! contact, so a field of a block is one vector load. A block holds only
//! the scene's Kelvin units (`12 + 4·K` fields: 24 at the paper's three
//! units, 192 bytes a contact against the 224 of the fixed-size struct).
//!
//! **Arithmetic.** The block kernel is the scalar reference
//! ([`super::cpu`]'s `scalar_contact`) written lane by lane on `[f64; 8]`
//! arrays, operation for operation in the same order, which LLVM turns into
//! packed AVX2 (two registers a field) or AVX-512 (one) instructions. Rust
//! never contracts a multiply and an add into an FMA, and packed IEEE add,
//! multiply, divide and square root round exactly as their scalar forms,
//! so every lane's result is bit for bit the scalar reference's; a test
//! (`tests/simd.rs`) pins that on every SIMD level this CPU has, through
//! damage and breakage, and for any thread count.
//!
//! **Rare events** — a lane whose contact is broken, is past its damage
//! onset, hits a strength cap or breaks this step, or needs the exact
//! rotation of a shear vector turned by more than ~1e-3 rad — are
//! detected as a lane mask while the block is computed; such lanes are
//! then recomputed by the scalar reference from their unchanged state. A
//! block whose contacts mix laws, or whose law has no cohesion or differs
//! from the model in shear, goes through the scalar path whole.
//!
//! **Dispatch.** The block loop is compiled three times: for x86-64-v4
//! (AVX-512), x86-64-v3 (AVX2 + FMA) and the baseline the binary targets;
//! AVX2 is picked at run time where the CPU has it
//! (`is_x86_feature_detected!`; see [`SimdLevel::detect`] for why not
//! AVX-512), so a release build still runs on any x86-64. `GKDEM_SIMD=avx512|avx2|baseline|scalar` forces a level
//! (`scalar`: the reference loop, one contact at a time).

use crate::law::{ContactLaw, ContactState, Damage, MAX_KELVIN};

use super::cpu::ContactOut;
use super::model::Model;

/// Contacts per block.
pub const LANES: usize = 8;

type V = [f64; LANES];

/// Field offsets of a block holding `k` Kelvin units per contact.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Fields {
    k: usize,
}

impl Fields {
    const F_N: usize = 0;
    #[inline(always)]
    fn kn(self, i: usize) -> usize {
        1 + i
    }
    #[inline(always)]
    fn fs(self, q: usize) -> usize {
        1 + self.k + q
    }
    #[inline(always)]
    fn ks(self, i: usize, q: usize) -> usize {
        4 + self.k + 3 * i + q
    }
    #[inline(always)]
    fn opening(self) -> usize {
        4 + 4 * self.k
    }
    #[inline(always)]
    fn sd(self, q: usize) -> usize {
        5 + 4 * self.k + q
    }
    #[inline(always)]
    fn max_opening(self) -> usize {
        8 + 4 * self.k
    }
    #[inline(always)]
    fn max_shear(self) -> usize {
        9 + 4 * self.k
    }
    #[inline(always)]
    fn damage(self) -> usize {
        10 + 4 * self.k
    }
    #[inline(always)]
    fn broken(self) -> usize {
        11 + 4 * self.k
    }
    #[inline(always)]
    fn count(self) -> usize {
        12 + 4 * self.k
    }
}

/// The contact states of a model, in blocks of [`LANES`] contacts.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactBlocks {
    fields: Fields,
    len: usize,
    words: Vec<f64>,
}

impl ContactBlocks {
    /// `len` contacts at rest, with room for `kelvin` Kelvin units each.
    pub fn new(len: usize, kelvin: usize) -> Self {
        let fields = Fields {
            k: kelvin.min(MAX_KELVIN),
        };
        Self {
            fields,
            len,
            words: vec![0.0; len.div_ceil(LANES) * fields.count() * LANES],
        }
    }

    /// The blocks of `states` (`kelvin`: the most units any law has).
    pub fn of(states: &[ContactState], kelvin: usize) -> Self {
        let mut b = Self::new(states.len(), kelvin);
        for (c, s) in states.iter().enumerate() {
            b.put(c, s);
        }
        b
    }

    /// Number of contacts.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are no contacts.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// f64 words of one block.
    pub fn block_words(&self) -> usize {
        self.fields.count() * LANES
    }

    /// Bytes of contact state per contact.
    pub fn bytes_per_contact(&self) -> usize {
        self.fields.count() * 8
    }

    /// The state of contact `c`.
    pub fn get(&self, c: usize) -> ContactState {
        let w = self.block_words();
        lane_get(&self.words[c / LANES * w..][..w], self.fields, c % LANES)
    }

    /// Set the state of contact `c`.
    pub fn put(&mut self, c: usize, s: &ContactState) {
        let w = self.block_words();
        let f = self.fields;
        lane_put(&mut self.words[c / LANES * w..][..w], f, c % LANES, s);
    }

    /// Every state, in contact order.
    pub fn to_vec(&self) -> Vec<ContactState> {
        (0..self.len).map(|c| self.get(c)).collect()
    }

    /// The blocks as mutable words (for the parallel pass).
    pub(super) fn words_mut(&mut self) -> &mut [f64] {
        &mut self.words
    }

    /// The Kelvin units each contact has room for.
    pub fn kelvin(&self) -> usize {
        self.fields.k
    }
}

fn lane_get(blk: &[f64], f: Fields, l: usize) -> ContactState {
    let at = |field: usize| blk[field * LANES + l];
    let mut s = ContactState::default();
    s.normal.force[0] = at(Fields::F_N);
    for i in 0..f.k {
        s.normal.kelvin[i][0] = at(f.kn(i));
        for q in 0..3 {
            s.shear.kelvin[i][q] = at(f.ks(i, q));
        }
    }
    for q in 0..3 {
        s.shear.force[q] = at(f.fs(q));
        s.shear_displacement[q] = at(f.sd(q));
    }
    s.opening = at(f.opening());
    s.max_opening = at(f.max_opening());
    s.max_shear = at(f.max_shear());
    s.damage = at(f.damage());
    s.broken = at(f.broken()) != 0.0;
    s
}

fn lane_put(blk: &mut [f64], f: Fields, l: usize, s: &ContactState) {
    let mut set = |field: usize, x: f64| blk[field * LANES + l] = x;
    set(Fields::F_N, s.normal.force[0]);
    for i in 0..f.k {
        set(f.kn(i), s.normal.kelvin[i][0]);
        for q in 0..3 {
            set(f.ks(i, q), s.shear.kelvin[i][q]);
        }
    }
    for q in 0..3 {
        set(f.fs(q), s.shear.force[q]);
        set(f.sd(q), s.shear_displacement[q]);
    }
    set(f.opening(), s.opening);
    set(f.max_opening(), s.max_opening);
    set(f.max_shear(), s.max_shear);
    set(f.damage(), s.damage);
    set(f.broken(), if s.broken { 1.0 } else { 0.0 });
}

/// Which loop steps the contacts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SimdLevel {
    /// The scalar reference, one contact at a time.
    Scalar,
    /// Blocks of eight, compiled for the binary's baseline (SSE2 on x86-64).
    Baseline,
    /// Blocks of eight, compiled for AVX2 + FMA (x86-64-v3).
    Avx2,
    /// Blocks of eight, compiled for AVX-512 F/DQ/VL (x86-64-v4).
    Avx512,
}

impl SimdLevel {
    /// Its name in summaries and `GKDEM_SIMD`.
    pub fn name(self) -> &'static str {
        match self {
            SimdLevel::Scalar => "scalar",
            SimdLevel::Baseline => "baseline",
            SimdLevel::Avx2 => "avx2",
            SimdLevel::Avx512 => "avx512",
        }
    }

    /// Whether this CPU can run the level.
    pub fn supported(self) -> bool {
        match self {
            SimdLevel::Scalar | SimdLevel::Baseline => true,
            #[cfg(target_arch = "x86_64")]
            SimdLevel::Avx2 => {
                std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
            }
            #[cfg(target_arch = "x86_64")]
            SimdLevel::Avx512 => {
                std::arch::is_x86_feature_detected!("avx512f")
                    && std::arch::is_x86_feature_detected!("avx512dq")
                    && std::arch::is_x86_feature_detected!("avx512vl")
            }
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// Every level this CPU runs, widest last.
    pub fn available() -> Vec<SimdLevel> {
        [
            SimdLevel::Scalar,
            SimdLevel::Baseline,
            SimdLevel::Avx2,
            SimdLevel::Avx512,
        ]
        .into_iter()
        .filter(|l| l.supported())
        .collect()
    }

    /// The level to use: `GKDEM_SIMD` if set (and supported), else AVX2
    /// where the CPU has it, else the baseline blocks. AVX2 rather than
    /// AVX-512 by default: on the 2-core Xeon this was built on, the
    /// reduced mastic GK-Bilinear bench ran at 3.1e7 contact updates/s with
    /// AVX2 and 2.6e7 with AVX-512 (the block's working set spills more
    /// from the 512-bit registers, and the core may lower its clock).
    pub fn detect() -> Result<SimdLevel, String> {
        match std::env::var("GKDEM_SIMD") {
            Ok(v) if !v.is_empty() && v != "auto" => {
                let level = [
                    SimdLevel::Scalar,
                    SimdLevel::Baseline,
                    SimdLevel::Avx2,
                    SimdLevel::Avx512,
                ]
                .into_iter()
                .find(|l| l.name() == v)
                .ok_or_else(|| {
                    format!("GKDEM_SIMD={v}: expected auto, scalar, baseline, avx2 or avx512")
                })?;
                if !level.supported() {
                    return Err(format!("GKDEM_SIMD={v}: this CPU does not support it"));
                }
                Ok(level)
            }
            _ => Ok(if SimdLevel::Avx2.supported() {
                SimdLevel::Avx2
            } else {
                SimdLevel::Baseline
            }),
        }
    }
}

/// What a chunk of the contact pass reads.
pub(super) struct Pass<'a> {
    pub m: &'a Model,
    /// [`lane_geometry`] of the model.
    pub geometry: &'a [f64],
    pub x: &'a [[f64; 3]],
    pub v: &'a [[f64; 3]],
    pub w: &'a [[f64; 3]],
    pub fields_k: usize,
}

/// Fixed words per block of [`lane_geometry`]: s, A_c, 1/s and the radii
/// of i and j, each as `LANES` lanes.
pub(super) const GEOMETRY_WORDS: usize = 5 * LANES;

/// The model's fixed per-contact words laid out block by block as lanes
/// (s, A_c, 1/s, r_i, r_j), so the lane pass loads each with one vector
/// load instead of gathering it contact by contact. The last, partial block
/// is padded with zeros (it runs the scalar path).
pub(super) fn lane_geometry(m: &Model) -> Vec<f64> {
    let blocks = m.contacts().div_ceil(LANES);
    let mut g = vec![0.0; blocks * GEOMETRY_WORDS];
    for c in 0..m.contacts() {
        let (b, l) = (c / LANES, c % LANES);
        let [i, j] = m.pair[c];
        let geo = &m.geom[c];
        let words = [
            geo.scale,
            geo.area,
            geo.inv_scale,
            m.radius[i as usize],
            m.radius[j as usize],
        ];
        for (k, w) in words.into_iter().enumerate() {
            g[b * GEOMETRY_WORDS + k * LANES + l] = w;
        }
    }
    g
}

/// Step the contacts of one chunk of blocks (`words`, first contact `base`)
/// at `level` (not [`SimdLevel::Scalar`]).
pub(super) fn chunk<const SHEAR: bool, const ROT: bool>(
    level: SimdLevel,
    p: &Pass,
    words: &mut [f64],
    out: &mut [ContactOut],
    base: usize,
) {
    match level {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the level was checked against the CPU's features.
        SimdLevel::Avx512 => unsafe { chunk_avx512::<SHEAR, ROT>(p, words, out, base) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as above.
        SimdLevel::Avx2 => unsafe { chunk_avx2::<SHEAR, ROT>(p, words, out, base) },
        _ => chunk_generic::<SHEAR, ROT, false>(p, words, out, base),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2,fma")]
unsafe fn chunk_avx512<const SHEAR: bool, const ROT: bool>(
    p: &Pass,
    words: &mut [f64],
    out: &mut [ContactOut],
    base: usize,
) {
    chunk_generic::<SHEAR, ROT, true>(p, words, out, base)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn chunk_avx2<const SHEAR: bool, const ROT: bool>(
    p: &Pass,
    words: &mut [f64],
    out: &mut [ContactOut],
    base: usize,
) {
    chunk_generic::<SHEAR, ROT, true>(p, words, out, base)
}

/// `WIDE`: the caller has AVX2 enabled, so the block's two transpositions
/// may use the AVX2 shuffles of [`x86`].
#[inline(always)]
fn chunk_generic<const SHEAR: bool, const ROT: bool, const WIDE: bool>(
    p: &Pass,
    words: &mut [f64],
    out: &mut [ContactOut],
    base: usize,
) {
    let f = Fields { k: p.fields_k };
    let bw = f.count() * LANES;
    for (b, blk) in words.chunks_exact_mut(bw).enumerate() {
        let c0 = base + b * LANES;
        let lanes = (p.m.contacts() - c0.min(p.m.contacts())).min(LANES);
        let out = &mut out[b * LANES..b * LANES + lanes];
        if lanes < LANES || !uniform_law(p.m, c0) {
            scalar_block::<SHEAR, ROT>(p, f, blk, out, c0, lanes);
            continue;
        }
        let law = p.m.law(c0);
        let law_shear = SHEAR && law.has_shear();
        if law_shear != SHEAR || matches!(law.damage, Damage::NoCohesion) {
            scalar_block::<SHEAR, ROT>(p, f, blk, out, c0, lanes);
            continue;
        }
        match law.gk.n_kelvin {
            0 => block::<SHEAR, ROT, WIDE, 0>(p, f, law, blk, out, c0),
            1 => block::<SHEAR, ROT, WIDE, 1>(p, f, law, blk, out, c0),
            2 => block::<SHEAR, ROT, WIDE, 2>(p, f, law, blk, out, c0),
            3 => block::<SHEAR, ROT, WIDE, 3>(p, f, law, blk, out, c0),
            _ => block::<SHEAR, ROT, WIDE, 4>(p, f, law, blk, out, c0),
        }
    }
}

/// The scalar reference over a chunk of blocks (`GKDEM_SIMD=scalar`).
pub(super) fn scalar_chunk<const SHEAR: bool, const ROT: bool>(
    p: &Pass,
    words: &mut [f64],
    out: &mut [ContactOut],
    base: usize,
) {
    let f = Fields { k: p.fields_k };
    let bw = f.count() * LANES;
    for (b, blk) in words.chunks_exact_mut(bw).enumerate() {
        let c0 = base + b * LANES;
        let lanes = (p.m.contacts() - c0.min(p.m.contacts())).min(LANES);
        let out = &mut out[b * LANES..b * LANES + lanes];
        scalar_block::<SHEAR, ROT>(p, f, blk, out, c0, lanes);
    }
}

/// Whether the eight contacts from `c0` share one law.
#[inline(always)]
fn uniform_law(m: &Model, c0: usize) -> bool {
    let l = m.law_of[c0];
    m.law_of[c0..c0 + LANES].iter().all(|&x| x == l)
}

/// The scalar reference on the first `lanes` contacts of a block.
#[inline(never)]
fn scalar_block<const SHEAR: bool, const ROT: bool>(
    p: &Pass,
    f: Fields,
    blk: &mut [f64],
    out: &mut [ContactOut],
    c0: usize,
    lanes: usize,
) {
    for l in 0..lanes {
        scalar_lane::<SHEAR, ROT>(p, f, blk, out, c0, l);
    }
}

#[inline(always)]
fn scalar_lane<const SHEAR: bool, const ROT: bool>(
    p: &Pass,
    f: Fields,
    blk: &mut [f64],
    out: &mut [ContactOut],
    c0: usize,
    l: usize,
) {
    let mut st = lane_get(blk, f, l);
    super::cpu::scalar_contact::<SHEAR, ROT>(p.m, p.x, p.v, p.w, &mut st, &mut out[l], c0 + l);
    lane_put(blk, f, l, &st);
}

#[inline(always)]
/// Field `field` of a block, unchecked.
///
/// # Safety
/// `blk` holds at least `field + 1` fields ([`LaneState::load`] checks its
/// block once: a checked slice a field cost ~30 instructions a contact in
/// bounds tests and spilled offsets).
unsafe fn load(blk: &[f64], field: usize) -> V {
    debug_assert!((field + 1) * LANES <= blk.len());
    blk.as_ptr().add(field * LANES).cast::<V>().read()
}

#[inline(always)]
/// Set field `field` of a block, unchecked.
///
/// # Safety
/// As for [`load`].
unsafe fn store(blk: &mut [f64], field: usize, v: &V) {
    debug_assert!((field + 1) * LANES <= blk.len());
    blk.as_mut_ptr().add(field * LANES).cast::<V>().write(*v);
}

/// The state of a block's eight contacts, field by field, sized to the
/// law's `K` Kelvin units (a `MAX_KELVIN`-sized copy zeroed and moved
/// 768 bytes a block that the law never reads).
#[derive(Clone, Copy)]
struct LaneState<const K: usize> {
    f_n: V,
    kn: [V; K],
    fs: [V; 3],
    ks: [[V; 3]; K],
    opening: V,
    sd: [V; 3],
    max_opening: V,
    max_shear: V,
    damage: V,
    broken: V,
}

impl<const K: usize> LaneState<K> {
    #[inline(always)]
    fn load<'s, const SHEAR: bool>(
        slot: &'s mut std::mem::MaybeUninit<Self>,
        blk: &[f64],
        f: Fields,
    ) -> &'s mut Self {
        // Each field loaded into the caller's slot where it lives: a zeroed
        // struct filled in afterwards cost a memcpy of the shear Kelvin
        // vectors a block (~11 instructions a contact), a returned one a
        // memcpy of all of it, and `array::from_fn` was not inlined.
        // Every field named below is below `f.count()` when K ≤ f.k.
        assert!(
            K <= f.k && blk.len() >= f.count() * LANES,
            "a block of {K} units"
        );
        let z = [0.0; LANES];
        // SAFETY: checked above.
        let shear = |field: usize| {
            if SHEAR {
                unsafe { load(blk, field) }
            } else {
                z
            }
        };
        let p = slot.as_mut_ptr();
        // SAFETY: every field, and every element of the array fields, is
        // written below before `assume_init`; all are plain f64 arrays.
        unsafe {
            std::ptr::addr_of_mut!((*p).f_n).write(load(blk, Fields::F_N));
            for i in 0..K {
                std::ptr::addr_of_mut!((*p).kn[i]).write(load(blk, f.kn(i)));
                for q in 0..3 {
                    std::ptr::addr_of_mut!((*p).ks[i][q]).write(shear(f.ks(i, q)));
                }
            }
            for q in 0..3 {
                std::ptr::addr_of_mut!((*p).fs[q]).write(shear(f.fs(q)));
                std::ptr::addr_of_mut!((*p).sd[q]).write(shear(f.sd(q)));
            }
            std::ptr::addr_of_mut!((*p).opening).write(load(blk, f.opening()));
            std::ptr::addr_of_mut!((*p).max_opening).write(load(blk, f.max_opening()));
            std::ptr::addr_of_mut!((*p).max_shear).write(load(blk, f.max_shear()));
            std::ptr::addr_of_mut!((*p).damage).write(load(blk, f.damage()));
            std::ptr::addr_of_mut!((*p).broken).write(load(blk, f.broken()));
            slot.assume_init_mut()
        }
    }

    #[inline(always)]
    fn store<const SHEAR: bool>(&self, blk: &mut [f64], f: Fields) {
        // As in `load`: every field named below is then in the block.
        assert!(
            K <= f.k && blk.len() >= f.count() * LANES,
            "a block of {K} units"
        );
        // SAFETY: checked above.
        unsafe { self.store_unchecked::<SHEAR>(blk, f) }
    }

    /// # Safety
    /// `K ≤ f.k` and `blk` holds `f.count()` fields.
    #[inline(always)]
    unsafe fn store_unchecked<const SHEAR: bool>(&self, blk: &mut [f64], f: Fields) {
        store(blk, Fields::F_N, &self.f_n);
        for i in 0..K {
            store(blk, f.kn(i), &self.kn[i]);
        }
        if SHEAR {
            for q in 0..3 {
                store(blk, f.fs(q), &self.fs[q]);
                store(blk, f.sd(q), &self.sd[q]);
                for i in 0..K {
                    store(blk, f.ks(i, q), &self.ks[i][q]);
                }
            }
        }
        store(blk, f.opening(), &self.opening);
        store(blk, f.max_opening(), &self.max_opening);
        store(blk, f.max_shear(), &self.max_shear);
        store(blk, f.damage(), &self.damage);
        store(blk, f.broken(), &self.broken);
    }

    /// Lane `l` set to `s` (a lane the scalar reference computed).
    #[inline(always)]
    fn patch(&mut self, l: usize, s: &ContactState) {
        self.f_n[l] = s.normal.force[0];
        for i in 0..K {
            self.kn[i][l] = s.normal.kelvin[i][0];
            for q in 0..3 {
                self.ks[i][q][l] = s.shear.kelvin[i][q];
            }
        }
        for q in 0..3 {
            self.fs[q][l] = s.shear.force[q];
            self.sd[q][l] = s.shear_displacement[q];
        }
        self.opening[l] = s.opening;
        self.max_opening[l] = s.max_opening;
        self.max_shear[l] = s.max_shear;
        self.damage[l] = s.damage;
        self.broken[l] = if s.broken { 1.0 } else { 0.0 };
    }
}

/// Lane-by-lane operations on [`V`], each the scalar operation per lane.
macro_rules! lanes {
    (|$l:ident| $e:expr) => {{
        let mut r = [0.0; LANES];
        for $l in 0..LANES {
            r[$l] = $e;
        }
        r
    }};
}

/// Three lane vectors, one per component `q`.
macro_rules! comps {
    (|$q:ident, $l:ident| $e:expr) => {{
        let mut r = [[0.0; LANES]; 3];
        for $q in 0..3 {
            for $l in 0..LANES {
                r[$q][$l] = $e;
            }
        }
        r
    }};
}

/// Whether the block may use [`x86`]'s AVX2 transpositions.
#[inline(always)]
const fn wide<const WIDE: bool>() -> bool {
    cfg!(target_arch = "x86_64") && WIDE
}

/// The particles of a block's eight contacts as lanes: `x_j − x_i`,
/// `v_j − v_i` and, with rotation, both angular velocities (zero without).
#[derive(Clone, Copy)]
struct Gathered {
    d: [V; 3],
    vrel: [V; 3],
    wi: [V; 3],
    wj: [V; 3],
}

impl Gathered {
    const ZERO: Gathered = Gathered {
        d: [[0.0; LANES]; 3],
        vrel: [[0.0; LANES]; 3],
        wi: [[0.0; LANES]; 3],
        wj: [[0.0; LANES]; 3],
    };

    /// The gather element by element (the baseline build; [`x86::gather`]
    /// is the same with AVX2 shuffles).
    #[inline(always)]
    fn generic<const ROT: bool>(p: &Pass, c0: usize) -> Self {
        let mut g = Gathered::ZERO;
        for l in 0..LANES {
            let [i, j] = p.m.pair[c0 + l];
            let (i, j) = (i as usize, j as usize);
            let (xi, xj) = (p.x[i], p.x[j]);
            let (vi, vj) = (p.v[i], p.v[j]);
            for q in 0..3 {
                g.d[q][l] = xj[q] - xi[q];
                g.vrel[q][l] = vj[q] - vi[q];
            }
            if ROT {
                let (a, b) = (p.w[i], p.w[j]);
                for q in 0..3 {
                    g.wi[q][l] = a[q];
                    g.wj[q][l] = b[q];
                }
            }
        }
        g
    }
}

/// [`Gathered`] by the AVX2 shuffles where the caller has AVX2 (`WIDE`),
/// else element by element.
#[inline(always)]
fn gather<const ROT: bool, const WIDE: bool>(p: &Pass, c0: usize) -> Gathered {
    #[cfg(target_arch = "x86_64")]
    if WIDE {
        // SAFETY: WIDE is set only by the callers compiled with AVX2.
        return unsafe { x86::gather::<ROT>(p, c0) };
    }
    Gathered::generic::<ROT>(p, c0)
}

/// One full block of eight contacts of one law with `K` Kelvin units: the
/// scalar reference's arithmetic on every lane, then the lanes that met a
/// rare event recomputed by the scalar reference from their unchanged state.
#[inline(always)]
#[allow(clippy::needless_range_loop, clippy::too_many_arguments)]
fn block<const SHEAR: bool, const ROT: bool, const WIDE: bool, const K: usize>(
    p: &Pass,
    f: Fields,
    law: &ContactLaw,
    blk: &mut [f64],
    out: &mut [ContactOut],
    c0: usize,
) {
    let m = p.m;
    let dt = m.dt;
    // Gather the particles of each lane.
    let Gathered {
        d,
        mut vrel,
        wi,
        wj,
    } = gather::<ROT, WIDE>(p, c0);
    let mut ri = [0.0; LANES];
    let mut rj = [0.0; LANES];
    // The fixed per-contact words as lanes (one vector load each).
    let g = &p.geometry[c0 / LANES * GEOMETRY_WORDS..][..GEOMETRY_WORDS];
    let lane = |k: usize| -> V { g[k * LANES..(k + 1) * LANES].try_into().expect("lanes") };
    let (scale, area, inv_scale) = (lane(0), lane(1), lane(2));
    if ROT {
        ri = lane(3);
        rj = lane(4);
    }
    // Normal, relative velocity at the contact point, increments.
    let dist2 = lanes!(|l| d[0][l] * d[0][l] + d[1][l] * d[1][l] + d[2][l] * d[2][l]);
    let dist = lanes!(|l| dist2[l].sqrt());
    let inv = lanes!(|l| 1.0 / dist[l]);
    let n = comps!(|q, l| d[q][l] * inv[l]);
    let mut a_i = [0.0; LANES];
    let mut a_j = [0.0; LANES];
    if ROT {
        a_i = lanes!(|l| (dist2[l] + ri[l] * ri[l] - rj[l] * rj[l]) * 0.5 * inv[l]);
        a_j = lanes!(|l| dist[l] - a_i[l]);
        let ci = cross_lanes(&wi, &n);
        let cj = cross_lanes(&wj, &n);
        for q in 0..3 {
            vrel[q] = lanes!(|l| vrel[q][l] + (-a_j[l] * cj[q][l] - a_i[l] * ci[q][l]));
        }
    }
    let vn = lanes!(|l| vrel[0][l] * n[0][l] + vrel[1][l] * n[1][l] + vrel[2][l] * n[2][l]);
    let inc_n = lanes!(|l| vn[l] * dt);
    let mut inc_s = [[0.0; LANES]; 3];
    if SHEAR {
        for q in 0..3 {
            inc_s[q] = lanes!(|l| (vrel[q][l] - vn[l] * n[q][l]) * dt);
        }
    }
    // The state, the shear history rotated into the new plane.
    let mut slot = std::mem::MaybeUninit::<LaneState<K>>::uninit();
    let st = LaneState::<K>::load::<SHEAR>(&mut slot, blk, f);
    let mut bad = [false; LANES];
    for l in 0..LANES {
        bad[l] |= st.broken[l] != 0.0;
    }
    if SHEAR {
        rotate_lanes::<K>(st, &n, &mut bad);
    }
    st.opening = lanes!(|l| st.opening[l] + inc_n[l]);
    if SHEAR {
        for q in 0..3 {
            st.sd[q] = lanes!(|l| st.sd[q][l] + inc_s[q][l]);
        }
    }
    // Trial increments (GkCoefficients::trial_increment_k).
    let gk = &law.gk;
    let mut df_n = {
        let mut relax = [0.0; LANES];
        for i in 0..K {
            relax = lanes!(|l| relax[l] + gk.a_minus_1[i] * st.kn[i][l]);
        }
        lanes!(
            |l| (scale[l] * (inc_n[l] - relax[l]) - st.f_n[l] * gk.b_old_sum) * gk.inv_denominator
        )
    };
    let s_s = lanes!(|l| scale[l] * law.shear_ratio);
    let mut df_s = [[0.0; LANES]; 3];
    if SHEAR {
        for q in 0..3 {
            let mut relax = [0.0; LANES];
            for i in 0..K {
                relax = lanes!(|l| relax[l] + gk.a_minus_1[i] * st.ks[i][q][l]);
            }
            df_s[q] = lanes!(
                |l| (s_s[l] * (inc_s[q][l] - relax[l]) - st.fs[q][l] * gk.b_old_sum)
                    * gk.inv_denominator
            );
        }
    }
    let mut fnt = lanes!(|l| st.f_n[l] + df_n[l]);
    let mut trial_s = comps!(|q, l| st.fs[q][l] + df_s[q][l]);
    let trial_len2 = lanes!(|l| trial_s[0][l] * trial_s[0][l]
        + trial_s[1][l] * trial_s[1][l]
        + trial_s[2][l] * trial_s[2][l]);
    // The damage rule on the intact path: any event is a bad lane.
    match law.damage {
        Damage::None | Damage::NoCohesion => {}
        Damage::Brittle(strength) => {
            for l in 0..LANES {
                bad[l] |= fnt[l] >= strength.tensile * area[l];
                if SHEAR {
                    let norm = trial_len2[l].sqrt();
                    bad[l] |= norm >= strength.shear_strength(area[l], 1.0, fnt[l]);
                }
            }
        }
        Damage::Bilinear(strength, energy) => {
            // bilinear::bilinear_step lane by lane, the same expressions in
            // the same order: damage from the largest displacements, the
            // force-consistent cap on F_n and eq. 15's cap on F_s. Only a
            // break (D reaching 1) goes to the scalar path: a softening
            // specimen past its peak has thousands of damaged contacts.
            // Every branch of the scalar step is a per-lane select here
            // (both sides computed, one kept: the same bits, no branches
            // for the predictor, packed instructions throughout).
            st.max_opening = lanes!(|l| st.max_opening[l].max(st.opening[l]));
            if SHEAR {
                let len2 = lanes!(|l| st.sd[0][l] * st.sd[0][l]
                    + st.sd[1][l] * st.sd[1][l]
                    + st.sd[2][l] * st.sd[2][l]);
                let len = lanes!(|l| len2[l].sqrt());
                st.max_shear = lanes!(|l| if len2[l] > st.max_shear[l] * st.max_shear[l] {
                    len[l]
                } else {
                    st.max_shear[l]
                });
            }
            let f_n_max = lanes!(|l| strength.tensile * area[l]);
            let k_n = lanes!(|l| gk.maxwell_stiffness(scale[l]));
            // A branch's damage is computed only where some lane is past
            // its onset: before the peak almost no block is, and the eight
            // divisions of `branch_damage` are the costliest arithmetic of
            // the block. A lane below the onset takes 0 either way, so the
            // bits are the scalar step's.
            let onset_n = lanes!(|l| if st.max_opening[l] * k_n[l] >= f_n_max[l] {
                1.0
            } else {
                0.0
            });
            let mut d = [0.0; LANES];
            if onset_n.iter().any(|&o| o != 0.0) {
                let d_n = branch_damage(&f_n_max, &k_n, energy.mode_i, &area, &st.max_opening);
                d = lanes!(|l| if onset_n[l] != 0.0 { d_n[l] } else { 0.0 });
            }
            if SHEAR {
                let c_max = lanes!(|l| strength.cohesion * area[l]);
                let k_s = lanes!(|l| gk.maxwell_stiffness(s_s[l]));
                let onset_s = lanes!(|l| if (c_max[l] > 0.0)
                    & (st.max_shear[l] * k_s[l] >= c_max[l])
                {
                    1.0
                } else {
                    0.0
                });
                if onset_s.iter().any(|&o| o != 0.0) {
                    let d_s = branch_damage(&c_max, &k_s, energy.mode_ii, &area, &st.max_shear);
                    // `d + 0.0` is `d` (d ≥ +0): the scalar step's skipped `+=`.
                    d = lanes!(|l| d[l] + if onset_s[l] != 0.0 { d_s[l] } else { 0.0 });
                }
            }
            st.damage = lanes!(|l| st.damage[l].max(d[l].min(1.0)));
            for l in 0..LANES {
                bad[l] |= st.damage[l] >= 1.0;
            }
            let intact = lanes!(|l| 1.0 - st.damage[l]);
            let f_n_cap = lanes!(|l| intact[l] * f_n_max[l]);
            let capped = lanes!(|l| f_n_cap[l] - st.f_n[l]);
            df_n = lanes!(|l| if fnt[l] > f_n_cap[l] {
                capped[l]
            } else {
                df_n[l]
            });
            fnt = lanes!(|l| if fnt[l] > f_n_cap[l] {
                st.f_n[l] + df_n[l]
            } else {
                fnt[l]
            });
            if SHEAR {
                // contact::capped_shear_increment.
                let limit = lanes!(|l| strength.shear_strength(area[l], intact[l], fnt[l]));
                let over = lanes!(|l| if trial_len2[l] > limit[l] * limit[l] {
                    1.0
                } else {
                    0.0
                });
                let len = lanes!(|l| trial_len2[l].sqrt());
                let k = lanes!(|l| if len[l] > 0.0 { limit[l] / len[l] } else { 0.0 });
                for q in 0..3 {
                    let capped = lanes!(|l| trial_s[q][l] * k[l] - st.fs[q][l]);
                    df_s[q] = lanes!(|l| if over[l] != 0.0 {
                        capped[l]
                    } else {
                        df_s[q][l]
                    });
                    trial_s[q] = lanes!(|l| if over[l] != 0.0 {
                        st.fs[q][l] + df_s[q][l]
                    } else {
                        trial_s[q][l]
                    });
                }
            }
        }
    }
    // Commit both directions (GkCoefficients::commit_k).
    for i in 0..K {
        st.kn[i] = lanes!(|l| st.kn[i][l]
            + gk.a_minus_1[i] * st.kn[i][l]
            + (gk.b_old[i] * st.f_n[l] + gk.b_inc[i] * df_n[l]) * inv_scale[l]);
    }
    st.f_n = fnt;
    if SHEAR {
        let inv_s = lanes!(|l| inv_scale[l] * law.inv_shear_ratio);
        for q in 0..3 {
            for i in 0..K {
                st.ks[i][q] = lanes!(|l| st.ks[i][q][l]
                    + gk.a_minus_1[i] * st.ks[i][q][l]
                    + (gk.b_old[i] * st.fs[q][l] + gk.b_inc[i] * df_s[q][l]) * inv_s[l]);
            }
            st.fs[q] = trial_s[q];
        }
    }
    // Forces and torques.
    let mut force = comps!(|q, l| n[q][l] * st.f_n[l]);
    if SHEAR {
        for q in 0..3 {
            force[q] = lanes!(|l| force[q][l] + st.fs[q][l]);
        }
    }
    let nxf = if ROT {
        cross_lanes(&n, &force)
    } else {
        [[0.0; LANES]; 3]
    };
    if wide::<WIDE>() {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as for the gather; `out` holds the block's eight contacts.
        unsafe {
            x86::scatter_out(&force, &a_i, &nxf, &a_j, out)
        };
    } else {
        for l in 0..LANES {
            out[l] = ContactOut {
                force: [force[0][l], force[1][l], force[2][l]],
                arm_i: a_i[l],
                n_cross_f: [nxf[0][l], nxf[1][l], nxf[2][l]],
                arm_j: a_j[l],
            };
        }
    }
    if bad.iter().any(|&b| b) {
        redo_bad_lanes::<SHEAR, ROT, K>(p, f, blk, out, c0, &bad, st);
    }
    st.store::<SHEAR>(blk, f);
}

/// The rare lanes of a block: the scalar reference from the unchanged
/// block, its results patched into `st` (stored by the caller) and `out`.
#[cold]
#[inline(never)]
#[allow(clippy::too_many_arguments)]
fn redo_bad_lanes<const SHEAR: bool, const ROT: bool, const K: usize>(
    p: &Pass,
    f: Fields,
    blk: &[f64],
    out: &mut [ContactOut],
    c0: usize,
    bad: &[bool; LANES],
    st: &mut LaneState<K>,
) {
    for l in 0..LANES {
        if !bad[l] {
            continue;
        }
        let mut s = lane_get(blk, f, l);
        super::cpu::scalar_contact::<SHEAR, ROT>(p.m, p.x, p.v, p.w, &mut s, &mut out[l], c0 + l);
        st.patch(l, &s);
    }
}

/// `SofteningBranch::new(f_max, k, g, area).damage(u)` on every lane, the
/// branches of eq. 11 as selects.
#[inline(always)]
fn branch_damage(f_max: &V, k: &V, g: f64, area: &V, u: &V) -> V {
    let u_max = lanes!(|l| f_max[l] / k[l]);
    let w = lanes!(|l| g * area[l] / f_max[l]);
    let u_0 = lanes!(|l| 0.75 * w[l] + u_max[l]);
    let u_d = lanes!(|l| 5.0 * w[l] + u_max[l]);
    let rising = lanes!(|l| 0.75 * (u[l] - u_max[l]) / (u_0[l] - u_max[l]));
    let falling = lanes!(|l| 0.75 + 0.25 * (u[l] - u_0[l]) / (u_d[l] - u_0[l]));
    lanes!(|l| if u[l] < u_max[l] {
        0.0
    } else if u[l] < u_0[l] {
        rising[l]
    } else if u[l] < u_d[l] {
        falling[l]
    } else {
        1.0
    })
}

#[inline(always)]
fn cross_lanes(a: &[V; 3], b: &[V; 3]) -> [V; 3] {
    [
        lanes!(|l| a[1][l] * b[2][l] - a[2][l] * b[1][l]),
        lanes!(|l| a[2][l] * b[0][l] - a[0][l] * b[2][l]),
        lanes!(|l| a[0][l] * b[1][l] - a[1][l] * b[0][l]),
    ]
}

/// `ContactState::rotate_shear` on every lane: the shear force, the Kelvin
/// shear vectors and the shear displacement rotated into the plane of `n`
/// (`rotate_into_plane`, the GPU's algorithm too). A lane needing the
/// exact rotation (ε ≥ 1e-6: the plane turned by more than ~1e-3 rad in a
/// step) is marked bad.
#[inline(always)]
fn rotate_lanes<const K: usize>(st: &mut LaneState<K>, n: &[V; 3], bad: &mut [bool; LANES]) {
    rotate_vector(&mut st.fs, n, bad);
    for i in 0..K {
        rotate_vector(&mut st.ks[i], n, bad);
    }
    rotate_vector(&mut st.sd, n, bad);
}

/// `rotate_into_plane` of one lane vector; a zero vector stays as it is.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn rotate_vector(a: &mut [V; 3], n: &[V; 3], bad: &mut [bool; LANES]) {
    let len2 = lanes!(|l| a[0][l] * a[0][l] + a[1][l] * a[1][l] + a[2][l] * a[2][l]);
    let d = lanes!(|l| a[0][l] * n[0][l] + a[1][l] * n[1][l] + a[2][l] * n[2][l]);
    let eps = lanes!(|l| d[l] * d[l] / len2[l]);
    for l in 0..LANES {
        // NaN counts as bad too (`>=` would let it through); a plain `<`
        // compiles to one packed compare, `partial_cmp` did not.
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        let not_small = !(eps[l] < 1e-6);
        bad[l] |= len2[l] != 0.0 && not_small;
    }
    let s = lanes!(|l| 1.0 + eps[l] * (0.5 + 0.375 * eps[l]));
    for q in 0..3 {
        a[q] = lanes!(|l| if len2[l] == 0.0 {
            a[q][l]
        } else {
            (a[q][l] - d[l] * n[q][l]) * s[l]
        });
    }
}

/// The block's two transpositions with AVX2 shuffles: the particles' rows
/// into lanes (loads and subtractions as the generic loop's, so the same
/// bits) and the lanes back into one [`ContactOut`] row per contact. The
/// generic loops move element by element (`benches/instructions.sh`: about
/// 40 instructions a contact for the gather alone).
#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::{ContactOut, Gathered, Pass, LANES, V};

    // `scatter_out` stores each row as two aligned 32-byte halves.
    const _: () = assert!(
        std::mem::size_of::<ContactOut>() == 64 && std::mem::align_of::<ContactOut>() == 64
    );
    use std::arch::x86_64::*;

    /// A particle's three components as four lanes, the fourth zero: a
    /// 16-byte and an 8-byte load, never touching the next particle's words
    /// (or past the end of the slice for the last one). (A masked load,
    /// `vmaskmovpd`, ran the pass 2× slower on the AMD EPYC this was
    /// measured on.)
    #[inline(always)]
    unsafe fn row(p: &[f64; 3]) -> __m256d {
        let xy = _mm_loadu_pd(p.as_ptr());
        let z = _mm_load_sd(p.as_ptr().add(2));
        _mm256_set_m128d(z, xy)
    }

    /// The 4×4 transpose: four rows of four lanes to four columns (rows
    /// `(x, y, z, _)` of four particles to their x, y, z and unused
    /// columns; four columns of four contacts to one row per contact).
    #[inline(always)]
    unsafe fn transpose(r: [__m256d; 4]) -> [__m256d; 4] {
        let t0 = _mm256_unpacklo_pd(r[0], r[1]); // a0 b0 a2 b2
        let t1 = _mm256_unpackhi_pd(r[0], r[1]); // a1 b1 a3 b3
        let t2 = _mm256_unpacklo_pd(r[2], r[3]); // c0 e0 c2 e2
        let t3 = _mm256_unpackhi_pd(r[2], r[3]); // c1 e1 c3 e3
        [
            _mm256_permute2f128_pd(t0, t2, 0x20),
            _mm256_permute2f128_pd(t1, t3, 0x20),
            _mm256_permute2f128_pd(t0, t2, 0x31),
            _mm256_permute2f128_pd(t1, t3, 0x31),
        ]
    }

    /// The x, y and z columns of four particle rows.
    #[inline(always)]
    unsafe fn columns(r: [__m256d; 4]) -> [__m256d; 3] {
        let [x, y, z, _] = transpose(r);
        [x, y, z]
    }

    /// Columns `cols` as lanes `4·half..4·half + 4` of `dst`.
    #[inline(always)]
    unsafe fn put(dst: *mut [V; 3], half: usize, cols: [__m256d; 3]) {
        for (q, c) in cols.into_iter().enumerate() {
            _mm256_storeu_pd(dst.cast::<f64>().add(q * LANES + 4 * half), c);
        }
    }

    /// [`Gathered::generic`] with AVX2: four particle rows a half block,
    /// one packed subtraction a row, transposed into the lanes, stored
    /// straight into the result (zeroing it first cost a 768-byte memset,
    /// ~7 instructions a contact).
    #[inline(always)]
    pub(super) unsafe fn gather<const ROT: bool>(p: &Pass, c0: usize) -> Gathered {
        let mut g = std::mem::MaybeUninit::<Gathered>::uninit();
        let gp = g.as_mut_ptr();
        let zero = _mm256_setzero_pd();
        for half in 0..LANES / 4 {
            let (mut rd, mut rv, mut rwi, mut rwj) = ([zero; 4], [zero; 4], [zero; 4], [zero; 4]);
            for k in 0..4 {
                let [i, j] = p.m.pair[c0 + 4 * half + k];
                let (i, j) = (i as usize, j as usize);
                rd[k] = _mm256_sub_pd(row(&p.x[j]), row(&p.x[i]));
                rv[k] = _mm256_sub_pd(row(&p.v[j]), row(&p.v[i]));
                if ROT {
                    rwi[k] = row(&p.w[i]);
                    rwj[k] = row(&p.w[j]);
                }
            }
            // Every lane of all four fields is written (zeros without
            // rotation), so `g` is initialised below.
            put(std::ptr::addr_of_mut!((*gp).d), half, columns(rd));
            put(std::ptr::addr_of_mut!((*gp).vrel), half, columns(rv));
            let (wi, wj) = if ROT {
                (columns(rwi), columns(rwj))
            } else {
                ([zero; 3], [zero; 3])
            };
            put(std::ptr::addr_of_mut!((*gp).wi), half, wi);
            put(std::ptr::addr_of_mut!((*gp).wj), half, wj);
        }
        g.assume_init()
    }

    /// `block`'s output loop with AVX2: the lanes transposed into one
    /// [`ContactOut`] row per contact, two aligned 32-byte stores each.
    #[inline(always)]
    pub(super) unsafe fn scatter_out(
        force: &[V; 3],
        a_i: &V,
        nxf: &[V; 3],
        a_j: &V,
        out: &mut [ContactOut],
    ) {
        assert!(out.len() >= LANES);
        let at = |v: &V, half: usize| _mm256_loadu_pd(v[4 * half..].as_ptr());
        for half in 0..LANES / 4 {
            let first = transpose([
                at(&force[0], half),
                at(&force[1], half),
                at(&force[2], half),
                at(a_i, half),
            ]);
            let second = transpose([
                at(&nxf[0], half),
                at(&nxf[1], half),
                at(&nxf[2], half),
                at(a_j, half),
            ]);
            for k in 0..4 {
                // ContactOut is `repr(C, align(64))`: force, arm_i, n × F,
                // arm_j, eight f64 in one aligned line.
                let o = (&mut out[4 * half + k] as *mut ContactOut).cast::<f64>();
                _mm256_store_pd(o, first[k]);
                _mm256_store_pd(o.add(4), second[k]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_state_survives_the_blocks_for_every_kelvin_count() {
        for k in 0..=MAX_KELVIN {
            let mut s = ContactState::default();
            s.normal.force[0] = -1.5;
            for i in 0..k {
                s.normal.kelvin[i][0] = 0.1 * (i + 1) as f64;
                s.shear.kelvin[i] = [1.0 + i as f64, -2.0, 3e-9];
            }
            s.shear.force = [4.0, 5.0, -6.0];
            s.opening = 1e-7;
            s.shear_displacement = [7e-8, -8e-8, 9e-8];
            s.max_opening = 2e-7;
            s.max_shear = 3e-7;
            s.damage = 0.25;
            s.broken = true;
            let mut states = vec![ContactState::default(); 19];
            states[11] = s;
            let b = ContactBlocks::of(&states, k);
            assert_eq!(b.len(), 19);
            assert_eq!(b.to_vec(), states, "k = {k}");
            assert_eq!(b.bytes_per_contact(), (12 + 4 * k) * 8);
        }
    }
}
