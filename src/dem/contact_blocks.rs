//! The contact states of the CPU stepper in blocks of [`LANES`] contacts
//! (AoSoA): within a block each field is eight consecutive f64, one per
//! contact, so a field of a block is one vector load. A block holds only
//! the scene's Kelvin units (`12 + 4·K` fields: 24 at the paper's three
//! units, 192 bytes a contact against the 224 of the fixed-size struct).

use crate::law::{ContactState, MAX_KELVIN};

use super::lane_math::LANES;

/// Field offsets of a block holding `k` Kelvin units per contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Fields {
    pub(super) k: usize,
}

impl Fields {
    pub(super) const F_N: usize = 0;
    #[inline(always)]
    pub(super) fn kn(self, i: usize) -> usize {
        1 + i
    }
    #[inline(always)]
    pub(super) fn fs(self, q: usize) -> usize {
        1 + self.k + q
    }
    #[inline(always)]
    pub(super) fn ks(self, i: usize, q: usize) -> usize {
        4 + self.k + 3 * i + q
    }
    #[inline(always)]
    pub(super) fn opening(self) -> usize {
        4 + 4 * self.k
    }
    #[inline(always)]
    pub(super) fn sd(self, q: usize) -> usize {
        5 + 4 * self.k + q
    }
    #[inline(always)]
    pub(super) fn max_opening(self) -> usize {
        8 + 4 * self.k
    }
    #[inline(always)]
    pub(super) fn max_shear(self) -> usize {
        9 + 4 * self.k
    }
    #[inline(always)]
    pub(super) fn damage(self) -> usize {
        10 + 4 * self.k
    }
    #[inline(always)]
    pub(super) fn broken(self) -> usize {
        11 + 4 * self.k
    }
    #[inline(always)]
    pub(super) fn count(self) -> usize {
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

pub(super) fn lane_get(blk: &[f64], f: Fields, l: usize) -> ContactState {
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

pub(super) fn lane_put(blk: &mut [f64], f: Fields, l: usize, s: &ContactState) {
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
