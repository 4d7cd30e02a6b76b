//! The contact pass of the CPU stepper, eight contacts at a time.
//!
//! **Storage.** The contact states live in blocks of [`LANES`] contacts
//! ([`super::contact_blocks`]): a field of a block is one vector load.
//!
//! **Arithmetic.** A block gathers its eight contacts' particles into
//! lanes ([`super::lane_math`]: two AVX registers on AVX2 machines, an
//! array of eight f64 in the baseline build), runs the scalar reference's
//! own code on them — the frame ([`super::contact_pass::frame`]), the law's
//! intact step ([`crate::law::intact`]: the GK trial and commit, the
//! brittle break, the softening damage and caps), the force — and
//! scatters the results. Rust never contracts a multiply and an add into
//! an FMA, and packed IEEE add, multiply, divide and square root round
//! exactly as their scalar forms, so every lane's result is bit for bit
//! the scalar reference's; a test (`tests/simd.rs`) pins that on every
//! SIMD level this CPU has, through damage and breakage, and for any
//! thread count. (The first version computed on `[f64; 8]` arrays and
//! left the rest to the auto-vectoriser: its intermediates lived in stack
//! memory and it ran 1.35× slower. A later one re-derived the law on the
//! lanes by hand, a second copy of every law.)
//!
//! **Rare events** — a lane whose contact breaks this step (the brittle
//! strength reached, the bilinear damage reaching 1), is broken and
//! closed (the frictional law), or needs the exact rotation of a shear
//! vector turned by more than ~1e-3 rad — are detected as a lane mask
//! while the block is computed; such lanes are then recomputed by the
//! scalar reference from their unchanged state. A broken contact that is
//! open stays on the lanes (zero forces and history, SPEC §5.4): past a
//! crack most broken contacts are, and each was a scalar redo every step. A
//! block whose contacts mix laws, or whose law has no cohesion or differs
//! from the model in shear, goes through the scalar path whole.
//!
//! **Dispatch.** The block loop is compiled three times: for x86-64-v4
//! (AVX-512), x86-64-v3 (AVX2 + FMA) and the baseline the binary targets;
//! AVX2 is picked at run time where the CPU has it
//! (`is_x86_feature_detected!`; see [`SimdLevel::detect`] in
//! [`super::simd_level`] for why not
//! AVX-512), so a release build still runs on any x86-64. `GKDEM_SIMD=avx512|avx2|baseline|scalar` forces a level
//! (`scalar`: the reference loop, one contact at a time).

use crate::law::lane;
use crate::law::{
    intact, rotate_by_series, ContactLaw, ContactState, Damage, LaneGeometry, LaneState,
};

pub use super::contact_blocks::ContactBlocks;
use super::contact_blocks::{lane_get, lane_put, Fields};
use super::contact_pass::{self, ContactOut};
use super::lane_math::{self, Array, Lanes, Mask, V};
use super::model::Model;
pub use super::simd_level::SimdLevel;

/// Contacts per block.
pub const LANES: usize = lane_math::LANES;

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
        _ => chunk_generic::<SHEAR, ROT, Array>(p, words, out, base),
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
    chunk_generic::<SHEAR, ROT, lane_math::x86::Avx2>(p, words, out, base)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn chunk_avx2<const SHEAR: bool, const ROT: bool>(
    p: &Pass,
    words: &mut [f64],
    out: &mut [ContactOut],
    base: usize,
) {
    chunk_generic::<SHEAR, ROT, lane_math::x86::Avx2>(p, words, out, base)
}

/// `L`: the lanes the blocks are computed in ([`lane_math::x86::Avx2`] only
/// where the caller has AVX2 enabled).
#[inline(always)]
fn chunk_generic<const SHEAR: bool, const ROT: bool, L: Wide>(
    p: &Pass,
    words: &mut [f64],
    out: &mut [ContactOut],
    base: usize,
) {
    let f = Fields { k: p.fields_k };
    let bw = f.count() * LANES;
    let (wp, wn) = (words.as_ptr(), words.len());
    for (b, blk) in words.chunks_exact_mut(bw).enumerate() {
        let c0 = base + b * LANES;
        prefetch(wp, wn, (b + PREFETCH_BLOCKS) * bw, bw);
        let g0 = (c0 / LANES + PREFETCH_BLOCKS) * GEOMETRY_WORDS;
        prefetch(p.geometry.as_ptr(), p.geometry.len(), g0, GEOMETRY_WORDS);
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
            0 => block::<SHEAR, ROT, L, 0>(p, f, law, blk, out, c0),
            1 => block::<SHEAR, ROT, L, 1>(p, f, law, blk, out, c0),
            2 => block::<SHEAR, ROT, L, 2>(p, f, law, blk, out, c0),
            3 => block::<SHEAR, ROT, L, 3>(p, f, law, blk, out, c0),
            _ => block::<SHEAR, ROT, L, 4>(p, f, law, blk, out, c0),
        }
    }
}

/// Blocks ahead of the one being computed whose state and geometry are
/// requested from the cache. A block's state is 1.5 KB at three Kelvin
/// units, so the hardware's stream prefetchers, which stop at 4 KB page
/// edges, lose the stream every two or three blocks; asking for the block
/// after next hides that miss. Measured (2026-12-22, `gkdem bench
/// scenarios/paper/mastic/reduced_gk_bilinear.toml`, alternated rounds on
/// a noisy machine): medians of 1.97 → 2.50e7 contact updates/s on one
/// thread (10 rounds; 4 blocks ahead 2.49e7, 8 ahead 2.41e7) and 3.77 →
/// 4.32e7 on two (12 rounds); mixture Case 1 on two threads 2.99 →
/// 3.74e7 (5 rounds). Prefetching the output rows as well gained nothing
/// measurable. A prefetch never changes a result.
const PREFETCH_BLOCKS: usize = 2;

/// Ask the cache for `len` f64 from `from` of the `n` at `ptr`, one request
/// a line; nothing where that runs past the end.
#[inline(always)]
fn prefetch(ptr: *const f64, n: usize, from: usize, len: usize) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        let end = (from + len).min(n);
        let mut i = from;
        while i < end {
            // SAFETY: `i < n`, inside the slice; a prefetch never faults.
            unsafe { _mm_prefetch::<_MM_HINT_T0>(ptr.add(i) as *const i8) };
            i += 8;
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (ptr, n, from, len);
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
    super::contact_pass::scalar_contact::<SHEAR, ROT>(
        p.m,
        p.x,
        p.v,
        p.w,
        &mut st,
        &mut out[l],
        c0 + l,
    );
    lane_put(blk, f, l, &st);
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

    /// The gather element by element (the baseline build; the AVX2 lanes
    /// do the same with shuffles, `x86::gather`).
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

/// What a lane type needs beyond its arithmetic: the block's two
/// transpositions, particles into lanes and lanes into output rows.
trait Wide: Lanes {
    /// The block's `[x_j − x_i, v_j − v_i, ω_i, ω_j]` as lanes (ω zero
    /// without rotation).
    fn gather<const ROT: bool>(p: &Pass, c0: usize) -> [[Self; 3]; 4];
    /// One [`ContactOut`] row per lane.
    fn write_out(force: &[Self; 3], a_i: Self, nxf: &[Self; 3], a_j: Self, out: &mut [ContactOut]);
}

#[allow(clippy::needless_range_loop)]
impl Wide for Array {
    #[inline(always)]
    fn gather<const ROT: bool>(p: &Pass, c0: usize) -> [[Self; 3]; 4] {
        let g = Gathered::generic::<ROT>(p, c0);
        [g.d, g.vrel, g.wi, g.wj].map(|c| c.map(Array))
    }

    #[inline(always)]
    fn write_out(force: &[Self; 3], a_i: Self, nxf: &[Self; 3], a_j: Self, out: &mut [ContactOut]) {
        for l in 0..LANES {
            out[l] = ContactOut {
                force: [force[0].0[l], force[1].0[l], force[2].0[l]],
                arm_i: a_i.0[l],
                n_cross_f: [nxf[0].0[l], nxf[1].0[l], nxf[2].0[l]],
                arm_j: a_j.0[l],
            };
        }
    }
}

#[cfg(target_arch = "x86_64")]
impl Wide for lane_math::x86::Avx2 {
    #[inline(always)]
    fn gather<const ROT: bool>(p: &Pass, c0: usize) -> [[Self; 3]; 4] {
        // SAFETY: Avx2 values exist only where AVX2 is enabled (lane_math).
        unsafe { x86::gather::<ROT>(p, c0) }
    }

    #[inline(always)]
    fn write_out(force: &[Self; 3], a_i: Self, nxf: &[Self; 3], a_j: Self, out: &mut [ContactOut]) {
        // SAFETY: as above; `out` holds the block's eight contacts.
        unsafe { x86::write_out(force, a_i, nxf, a_j, out) }
    }
}

/// Field `field` of a block as lanes (no closures in the lane code: a
/// closure is compiled without the caller's AVX2 and was left out of line,
/// its intrinsics with it).
///
/// # Safety
/// `blk` holds at least `field + 1` fields.
#[inline(always)]
unsafe fn field_at<L: Lanes>(blk: &[f64], field: usize) -> L {
    debug_assert!((field + 1) * LANES <= blk.len());
    L::read(blk.as_ptr().add(field * LANES))
}

/// Set field `field` of a block.
///
/// # Safety
/// As for [`field_at`].
#[inline(always)]
unsafe fn set_field<L: Lanes>(blk: &mut [f64], field: usize, v: L) {
    debug_assert!((field + 1) * LANES <= blk.len());
    v.write(blk.as_mut_ptr().add(field * LANES))
}

/// A block's state as lane values, sized to the law's `K` Kelvin units:
/// the law's [`LaneState`] and the broken flags (1.0 where broken).
#[derive(Clone, Copy)]
struct Regs<L, const K: usize> {
    law: LaneState<L, K>,
    broken: L,
}

#[allow(clippy::needless_range_loop)]
impl<L: Lanes, const K: usize> Regs<L, K> {
    /// The block's state (the shear fields zero without shear; the largest
    /// displacements and the damage zero without `history`).
    ///
    /// # Safety
    /// `K ≤ f.k` and `blk` holds `f.count()` fields ([`block`] checks it
    /// once for its loads and stores).
    #[inline(always)]
    unsafe fn load<const SHEAR: bool>(blk: &[f64], f: Fields, history: bool) -> Self {
        let z = L::splat(0.0);
        // SAFETY (every `field_at` below): every field named is below
        // `f.count()` when K ≤ f.k, and the caller guarantees both.
        let mut kn = [z; K];
        let mut ks = [[z; 3]; K];
        let mut fs = [z; 3];
        let mut sd = [z; 3];
        for i in 0..K {
            kn[i] = unsafe { field_at::<L>(blk, f.kn(i)) };
        }
        if SHEAR {
            for q in 0..3 {
                fs[q] = unsafe { field_at::<L>(blk, f.fs(q)) };
                sd[q] = unsafe { field_at::<L>(blk, f.sd(q)) };
                for i in 0..K {
                    ks[i][q] = unsafe { field_at::<L>(blk, f.ks(i, q)) };
                }
            }
        }
        unsafe {
            Regs {
                law: LaneState {
                    f_n: field_at::<L>(blk, Fields::F_N),
                    kn,
                    fs,
                    ks,
                    opening: field_at::<L>(blk, f.opening()),
                    sd,
                    max_opening: if history {
                        field_at::<L>(blk, f.max_opening())
                    } else {
                        z
                    },
                    max_shear: if history {
                        field_at::<L>(blk, f.max_shear())
                    } else {
                        z
                    },
                    damage: if history {
                        field_at::<L>(blk, f.damage())
                    } else {
                        z
                    },
                },
                broken: field_at::<L>(blk, f.broken()),
            }
        }
    }

    /// Store the block's state (`broken` is never changed on the lanes; the
    /// largest displacements and the damage only with `history`).
    ///
    /// # Safety
    /// As for [`Self::load`].
    #[inline(always)]
    unsafe fn store<const SHEAR: bool>(&self, blk: &mut [f64], f: Fields, history: bool) {
        let s = &self.law;
        // SAFETY (every `set_field`): as for `load`.
        unsafe {
            set_field(blk, f.opening(), s.opening);
            if history {
                set_field(blk, f.max_opening(), s.max_opening);
                set_field(blk, f.max_shear(), s.max_shear);
                set_field(blk, f.damage(), s.damage);
            }
            for i in 0..K {
                set_field(blk, f.kn(i), s.kn[i]);
            }
            set_field(blk, Fields::F_N, s.f_n);
            if SHEAR {
                for q in 0..3 {
                    set_field(blk, f.sd(q), s.sd[q]);
                    for i in 0..K {
                        set_field(blk, f.ks(i, q), s.ks[i][q]);
                    }
                    set_field(blk, f.fs(q), s.fs[q]);
                }
            }
        }
    }
}

/// One full block of eight contacts of one law with `K` Kelvin units: the
/// frame ([`contact_pass::frame`]), the law's intact step
/// ([`crate::law::intact`]) and the force ([`contact_pass::contact_force`])
/// on eight lanes — the scalar reference's own code — then the lanes that
/// met a rare event recomputed by the scalar reference from their
/// unchanged state.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn block<const SHEAR: bool, const ROT: bool, L: Wide, const K: usize>(
    p: &Pass,
    f: Fields,
    law: &ContactLaw,
    blk: &mut [f64],
    out: &mut [ContactOut],
    c0: usize,
) {
    let c = L::splat;
    let zero = c(0.0);
    // Gather the particles of each lane.
    let [d, vrel, wi, wj] = L::gather::<ROT>(p, c0);
    // The fixed per-contact words as lanes (one vector load each).
    let g = &p.geometry[c0 / LANES * GEOMETRY_WORDS..][..GEOMETRY_WORDS];
    // SAFETY: `g` holds GEOMETRY_WORDS = 5 · LANES words, five fields.
    let geom = unsafe {
        LaneGeometry {
            scale: field_at::<L>(g, 0),
            area: field_at::<L>(g, 1),
            inv_scale: field_at::<L>(g, 2),
        }
    };
    let (ri, rj) = if ROT {
        unsafe { (field_at::<L>(g, 3), field_at::<L>(g, 4)) }
    } else {
        (zero, zero)
    };
    let fr = contact_pass::frame::<L, SHEAR, ROT>(&d, &vrel, &wi, &wj, ri, rj, c(p.m.dt));
    // Every field a block reads or writes is below `f.count()` when K ≤ f.k,
    // so one check covers the block's loads and stores (a checked slice a
    // field cost ~18 instructions a contact in bounds tests and spilled
    // offsets).
    assert!(
        K <= f.k && blk.len() >= f.count() * LANES,
        "a block of {K} units"
    );
    // Only the softening law reads or changes the largest displacements and
    // the damage on the lane path (the others change them, and `broken`,
    // only in the scalar redo of a rare lane): other laws leave those four
    // fields' cache lines unread and unwritten, an eighth of a block's
    // memory traffic on a brittle specimen too large for the cache.
    let history = matches!(law.damage, Damage::Bilinear(..));
    // SAFETY: checked above.
    let mut regs = unsafe { Regs::<L, K>::load::<SHEAR>(blk, f, history) };
    let st = &mut regs.law;
    let broken = regs.broken.ne(zero);
    // Lanes the lane path cannot step: an inexact rotation here, a broken
    // contact that stays closed and the law's rare events below.
    let mut bad = zero.ne(zero);
    if SHEAR {
        // ContactState::rotate_shear.
        bad = bad | rotate_by_series(&mut st.fs, &fr.n);
        for i in 0..K {
            bad = bad | rotate_by_series(&mut st.ks[i], &fr.n);
        }
        bad = bad | rotate_by_series(&mut st.sd, &fr.n);
    }
    intact::add_increments::<L, SHEAR, K>(st, fr.inc_n, &fr.inc_s);
    let (df_n, df_s) = intact::trial_increments::<L, SHEAR, K>(law, &geom, st, fr.inc_n, &fr.inc_s);
    // Any break of an intact lane is a bad lane (a broken lane's trial
    // values are not its forces).
    let t = intact::apply_damage_rule::<L, SHEAR, K>(law, &geom, st, broken, df_n, df_s);
    // A broken contact open after this step's increment carries nothing
    // and keeps no history (SPEC §5.4, `frictional_step`'s open branch):
    // the lane path zeroes its forces and histories below. A closed one
    // runs the frictional law on the scalar path.
    let open = broken & st.opening.ge(zero);
    let bad = bad | (broken & !open) | (t.event & !broken);
    // The rare lanes' unchanged words, read before the block is stored.
    let redo = if bad.any() {
        Some(unchanged_lanes(blk, f, bad.bits()))
    } else {
        None
    };
    intact::commit::<L, SHEAR, K>(law, &geom, st, &t);
    if open.any() {
        intact::clear_open::<L, SHEAR, K>(st, open);
    }
    // SAFETY: the block's check before the load, `blk` and `f` unchanged since.
    unsafe { regs.store::<SHEAR>(blk, f, history) };
    let st = &regs.law;
    // Forces and torques.
    let force = contact_pass::contact_force::<L, SHEAR>(&fr.n, st.f_n, &st.fs);
    let nxf = if ROT {
        lane::cross(&fr.n, &force)
    } else {
        [zero; 3]
    };
    L::write_out(&force, fr.a_i, &nxf, fr.a_j, out);
    if let Some(states) = redo {
        redo_bad_lanes::<SHEAR, ROT>(p, f, blk, out, c0, bad.bits(), states);
    }
}

/// The unchanged states of a block's rare lanes (`bad`, bit `l` for lane
/// `l`), read before the block's results are stored.
#[cold]
#[inline(never)]
fn unchanged_lanes(blk: &[f64], f: Fields, bad: u32) -> [ContactState; LANES] {
    let mut states = [ContactState::default(); LANES];
    for l in (0..LANES).filter(|l| bad >> l & 1 != 0) {
        states[l] = lane_get(blk, f, l);
    }
    states
}

/// The rare lanes of a block: their unchanged `states` stepped by the
/// scalar reference and written over the block's stored lane results,
/// their output rows likewise.
#[cold]
#[inline(never)]
#[allow(clippy::too_many_arguments)]
fn redo_bad_lanes<const SHEAR: bool, const ROT: bool>(
    p: &Pass,
    f: Fields,
    blk: &mut [f64],
    out: &mut [ContactOut],
    c0: usize,
    bad: u32,
    mut states: [ContactState; LANES],
) {
    for l in (0..LANES).filter(|l| bad >> l & 1 != 0) {
        let (st, o) = (&mut states[l], &mut out[l]);
        super::contact_pass::scalar_contact::<SHEAR, ROT>(p.m, p.x, p.v, p.w, st, o, c0 + l);
        lane_put(blk, f, l, st);
    }
}

/// The block's two transpositions with AVX2 shuffles: the particles' rows
/// into lanes (loads and subtractions as the generic loop's, so the same
/// bits) and the lanes back into one [`ContactOut`] row per contact. The
/// generic loops move element by element (`benches/instructions.sh`: about
/// 40 instructions a contact for the gather alone).
#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::lane_math::x86::Avx2;
    use super::{ContactOut, Pass, LANES};

    // `write_out` stores each row as two aligned 32-byte halves.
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

    /// The block's particles as AVX2 lanes: four particle rows a half
    /// block, one packed subtraction a row, transposed into the lanes.
    #[inline(always)]
    pub(super) unsafe fn gather<const ROT: bool>(p: &Pass, c0: usize) -> [[Avx2; 3]; 4] {
        let (d0, v0, wi0, wj0) = half::<ROT>(p, c0, 0);
        let (d1, v1, wi1, wj1) = half::<ROT>(p, c0, 1);
        [join(d0, d1), join(v0, v1), join(wi0, wi1), join(wj0, wj1)]
    }

    /// Three columns of each half as three lane values.
    #[inline(always)]
    fn join(lo: [__m256d; 3], hi: [__m256d; 3]) -> [Avx2; 3] {
        [
            Avx2([lo[0], hi[0]]),
            Avx2([lo[1], hi[1]]),
            Avx2([lo[2], hi[2]]),
        ]
    }

    /// Half `h` of a block (contacts `4h..4h + 4`) as columns: the
    /// relative position and velocity and, with rotation, both angular
    /// velocities (zero without).
    #[inline(always)]
    #[allow(clippy::type_complexity)]
    unsafe fn half<const ROT: bool>(
        p: &Pass,
        c0: usize,
        h: usize,
    ) -> ([__m256d; 3], [__m256d; 3], [__m256d; 3], [__m256d; 3]) {
        let zero = _mm256_setzero_pd();
        let (mut rd, mut rv, mut rwi, mut rwj) = ([zero; 4], [zero; 4], [zero; 4], [zero; 4]);
        // One bounds check a contact instead of one a particle row (six):
        // the three particle arrays have one length (checked once a half).
        let pairs: &[[u32; 2]; 4] = p.m.pair[c0 + 4 * h..][..4].try_into().expect("four");
        let n = p.x.len();
        assert!(p.v.len() == n && (!ROT || p.w.len() == n));
        for k in 0..4 {
            let [i, j] = pairs[k];
            let (i, j) = (i as usize, j as usize);
            assert!(i.max(j) < n, "particle index out of range");
            // SAFETY (the unchecked reads): i, j < n, the length of x, v
            // and, with rotation, w.
            rd[k] = _mm256_sub_pd(row(p.x.get_unchecked(j)), row(p.x.get_unchecked(i)));
            rv[k] = _mm256_sub_pd(row(p.v.get_unchecked(j)), row(p.v.get_unchecked(i)));
            if ROT {
                rwi[k] = row(p.w.get_unchecked(i));
                rwj[k] = row(p.w.get_unchecked(j));
            }
        }
        if ROT {
            (columns(rd), columns(rv), columns(rwi), columns(rwj))
        } else {
            (columns(rd), columns(rv), [zero; 3], [zero; 3])
        }
    }

    /// `block`'s output rows with AVX2: the lanes transposed into one
    /// [`ContactOut`] row per contact, two aligned 32-byte stores each.
    #[inline(always)]
    pub(super) unsafe fn write_out(
        force: &[Avx2; 3],
        a_i: Avx2,
        nxf: &[Avx2; 3],
        a_j: Avx2,
        out: &mut [ContactOut],
    ) {
        assert!(out.len() >= LANES);
        for half in 0..LANES / 4 {
            let first = transpose([
                force[0].0[half],
                force[1].0[half],
                force[2].0[half],
                a_i.0[half],
            ]);
            let second = transpose([nxf[0].0[half], nxf[1].0[half], nxf[2].0[half], a_j.0[half]]);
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
