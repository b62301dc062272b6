//! Fixed-length bit sets over whole machine words.
//!
//! What it is for: states, condition cubes and effects are all sets of
//! variables; every hot operation of the planner, simulator and learners is
//! a handful of word-wide AND/OR/XOR/popcount over these.
//!
//! What it must never do: operate bit by bit in a hot path (bitvec's per-bit
//! operators measure about 50x slower than word loops), or let padding bits
//! beyond `len` become set: every constructor and mutator keeps them zero, so
//! word-wide comparisons and popcounts need no masking.

use bitvec::prelude::*;
use serde::{Serialize, Serializer};
use std::fmt;

/// A set of variable indices `0..len`, stored as `u64` words (bitvec at the
/// API, raw words underneath).
#[derive(PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Bits {
    bits: BitVec<u64, Lsb0>,
}

/// A copy of the words: bitvec's own clone rebuilds the vector through its
/// bit-domain iterator, several times slower than copying the words, and
/// states and cubes are copied on every step (157 words at 10,000
/// variables). Padding bits are copied as they are: zero.
impl Clone for Bits {
    fn clone(&self) -> Bits {
        let mut bits = BitVec::from_vec(self.words().to_vec());
        bits.truncate(self.len());
        Bits { bits }
    }

    fn clone_from(&mut self, source: &Bits) {
        if self.len() == source.len() {
            self.words_mut().copy_from_slice(source.words());
        } else {
            *self = source.clone();
        }
    }
}

impl Bits {
    /// All `len` bits clear.
    pub fn zeros(len: usize) -> Bits {
        Bits {
            bits: bitvec![u64, Lsb0; 0; len],
        }
    }

    /// All `len` bits set (padding stays clear).
    pub fn ones(len: usize) -> Bits {
        Bits {
            bits: bitvec![u64, Lsb0; 1; len],
        }
        .normalized()
    }

    /// From the indices of the set bits. Indices must be `< len`.
    pub fn from_indices(len: usize, indices: impl IntoIterator<Item = usize>) -> Bits {
        let mut b = Bits::zeros(len);
        for i in indices {
            b.set(i, true);
        }
        b
    }

    fn normalized(mut self) -> Bits {
        // BitVec keeps dead bits of the last word unspecified; clear them so
        // word-wide equality and popcount are exact.
        let len = self.bits.len();
        let rem = len % 64;
        if rem != 0 {
            if let Some(last) = self.bits.as_raw_mut_slice().last_mut() {
                *last &= (1u64 << rem) - 1;
            }
        }
        self
    }

    pub fn len(&self) -> usize {
        self.bits.len()
    }

    pub fn is_empty(&self) -> bool {
        self.bits.is_empty()
    }

    pub fn get(&self, i: usize) -> bool {
        self.bits[i]
    }

    pub fn set(&mut self, i: usize, value: bool) {
        self.bits.set(i, value);
    }

    pub fn toggle(&mut self, i: usize) {
        let v = self.bits[i];
        self.bits.set(i, !v);
    }

    /// The raw words; padding bits are zero.
    #[inline]
    pub fn words(&self) -> &[u64] {
        self.bits.as_raw_slice()
    }

    #[inline]
    pub fn words_mut(&mut self) -> &mut [u64] {
        self.bits.as_raw_mut_slice()
    }

    /// Number of set bits.
    #[inline]
    pub fn count(&self) -> usize {
        self.words().iter().map(|w| w.count_ones() as usize).sum()
    }

    #[inline]
    pub fn none(&self) -> bool {
        self.words().iter().all(|&w| w == 0)
    }

    #[inline]
    pub fn any(&self) -> bool {
        !self.none()
    }

    /// Indices of the set bits, ascending.
    pub fn ones_iter(&self) -> impl Iterator<Item = usize> + '_ {
        self.words().iter().enumerate().flat_map(|(wi, &w)| {
            let mut w = w;
            std::iter::from_fn(move || {
                if w == 0 {
                    None
                } else {
                    let t = w.trailing_zeros() as usize;
                    w &= w - 1;
                    Some(wi * 64 + t)
                }
            })
        })
    }

    /// `self ⊆ other`.
    #[inline]
    pub fn is_subset(&self, other: &Bits) -> bool {
        self.words()
            .iter()
            .zip(other.words())
            .all(|(a, b)| a & !b == 0)
    }

    /// `|self ∩ other|`.
    #[inline]
    pub fn and_count(&self, other: &Bits) -> usize {
        self.words()
            .iter()
            .zip(other.words())
            .map(|(a, b)| (a & b).count_ones() as usize)
            .sum()
    }

    /// Whether the two sets intersect.
    #[inline]
    pub fn intersects(&self, other: &Bits) -> bool {
        self.words()
            .iter()
            .zip(other.words())
            .any(|(a, b)| a & b != 0)
    }

    #[inline]
    pub fn and_assign(&mut self, other: &Bits) {
        for (a, b) in self.words_mut().iter_mut().zip(other.words()) {
            *a &= b;
        }
    }

    #[inline]
    pub fn or_assign(&mut self, other: &Bits) {
        for (a, b) in self.words_mut().iter_mut().zip(other.words()) {
            *a |= b;
        }
    }

    #[inline]
    pub fn xor_assign(&mut self, other: &Bits) {
        for (a, b) in self.words_mut().iter_mut().zip(other.words()) {
            *a ^= b;
        }
    }

    /// `self &= !other`.
    #[inline]
    pub fn and_not_assign(&mut self, other: &Bits) {
        for (a, b) in self.words_mut().iter_mut().zip(other.words()) {
            *a &= !b;
        }
    }

    pub fn and(&self, other: &Bits) -> Bits {
        let mut r = self.clone();
        r.and_assign(other);
        r
    }

    pub fn or(&self, other: &Bits) -> Bits {
        let mut r = self.clone();
        r.or_assign(other);
        r
    }

    pub fn xor(&self, other: &Bits) -> Bits {
        let mut r = self.clone();
        r.xor_assign(other);
        r
    }

    pub fn and_not(&self, other: &Bits) -> Bits {
        let mut r = self.clone();
        r.and_not_assign(other);
        r
    }

    /// `|(self ^ other) & mask|`: how many positions of `mask` differ.
    #[inline]
    pub fn diff_count_masked(&self, other: &Bits, mask: &Bits) -> usize {
        self.words()
            .iter()
            .zip(other.words())
            .zip(mask.words())
            .map(|((a, b), m)| ((a ^ b) & m).count_ones() as usize)
            .sum()
    }

    /// Whether `self` and `other` agree on every position of `mask`.
    #[inline]
    pub fn eq_masked(&self, other: &Bits, mask: &Bits) -> bool {
        self.words()
            .iter()
            .zip(other.words())
            .zip(mask.words())
            .all(|((a, b), m)| (a ^ b) & m == 0)
    }

    pub fn as_bitslice(&self) -> &BitSlice<u64, Lsb0> {
        &self.bits
    }
}

impl fmt::Debug for Bits {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Bits{{")?;
        for (n, i) in self.ones_iter().enumerate() {
            if n > 0 {
                write!(f, ",")?;
            }
            write!(f, "{i}")?;
        }
        write!(f, "}}/{}", self.len())
    }
}

/// Serialised as the sorted list of set indices: readable and stable.
impl Serialize for Bits {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(self.ones_iter())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clone_copies_bits_and_length() {
        for len in [0, 1, 63, 64, 65, 130] {
            let b = Bits::from_indices(len, (0..len).filter(|i| i % 3 == 0));
            let c = b.clone();
            assert_eq!(c, b);
            assert_eq!(c.len(), len);
            assert_eq!(c.words(), b.words());
            let mut d = Bits::ones(len);
            d.clone_from(&b);
            assert_eq!(d, b);
            let mut e = Bits::zeros(len + 7);
            e.clone_from(&b);
            assert_eq!((e.len(), e.count()), (len, b.count()));
        }
    }

    #[test]
    fn ones_keeps_padding_clear() {
        let b = Bits::ones(70);
        assert_eq!(b.count(), 70);
        assert_eq!(b.words()[1], (1u64 << 6) - 1);
    }

    #[test]
    fn word_ops_match_set_semantics() {
        let a = Bits::from_indices(130, [0, 5, 64, 129]);
        let b = Bits::from_indices(130, [5, 64, 100]);
        assert_eq!(a.and_count(&b), 2);
        assert!(!a.is_subset(&b));
        assert!(a.and(&b).is_subset(&a));
        assert_eq!(a.and_not(&b).ones_iter().collect::<Vec<_>>(), vec![0, 129]);
        assert_eq!(a.xor(&b).count(), 3);
        let mask = Bits::from_indices(130, [0, 100]);
        assert_eq!(a.diff_count_masked(&b, &mask), 2);
        assert!(a.eq_masked(&b, &Bits::from_indices(130, [5, 64])));
    }
}
