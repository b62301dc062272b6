//! Fixed-length bit sets over whole machine words, dense or sparse.
//!
//! What it is for: states, condition cubes and effects are all sets of
//! variables; every hot operation of the planner, simulator and learners is
//! a handful of word-wide AND/OR/XOR/popcount over these.
//!
//! Two representations behind one type. A *dense* set keeps every word (a
//! state: many variables true, read everywhere). A *sparse* set keeps only
//! its nonzero words, as `(word index, word)` pairs by ascending index (a
//! skill's condition or effect: a handful of literals among all the
//! variables). A domain of `N` variables has about `N` skills, each with a
//! few cubes, so dense cubes cost `N²` words: 1.2 GB per table at 100,000
//! variables. Sparse ones cost what they hold. Which representation a set
//! has never changes an answer, only the cost of getting it: equality,
//! order and hash are of the set, not of its storage.
//!
//! The rules, so that the cost stays predictable:
//! - [`Bits::zeros`], [`Bits::ones`] and [`Bits::from_indices`] are dense
//!   (states); [`Bits::new_sparse`] is sparse (cubes and effects), except on
//!   domains of at most [`ALWAYS_DENSE_WORDS`] words, where everything is
//!   dense and nothing here costs more than a branch.
//! - An operation's result takes the cheaper form its operands allow: a
//!   set ANDed with a sparse set becomes sparse (it is a subset of it); a
//!   sparse set ORed with a dense one becomes dense; a sparse set that grows
//!   past a quarter of its words becomes dense. A dense set never turns
//!   sparse otherwise, so states stay dense, except when asked to
//!   ([`Bits::compact`]: a union of many effects is built on dense words,
//!   then kept sparse).
//!
//! What it must never do: operate bit by bit in a hot path (bitvec's per-bit
//! operators measure about 50x slower than word loops), let padding bits
//! beyond `len` become set, or keep a zero word in a sparse set: every
//! constructor and mutator keeps both invariants, so word-wide comparisons
//! and popcounts need no masking and two equal sparse sets have equal
//! entries.

use bitvec::prelude::*;
use serde::{Serialize, Serializer};
use std::borrow::Cow;
use std::cmp::Ordering;
use std::fmt;
use std::hash::{Hash, Hasher};

/// Sets of at most this many words are always dense: a loop over 16 words
/// costs less than walking a sparse list, and the memory is a few cache
/// lines (every shipped example is far below it).
pub const ALWAYS_DENSE_WORDS: usize = 16;

/// A set of variable indices `0..len`, stored as `u64` words: dense
/// (bitvec at the API, raw words underneath) or sparse (its nonzero words).
pub struct Bits {
    len: usize,
    repr: Repr,
}

enum Repr {
    Dense(BitVec<u64, Lsb0>),
    /// Nonzero words by strictly ascending word index.
    Sparse(Vec<(u32, u64)>),
}

/// A copy of the words: bitvec's own clone rebuilds the vector through its
/// bit-domain iterator, several times slower than copying the words, and
/// states and cubes are copied on every step (157 words at 10,000
/// variables). Padding bits are copied as they are: zero.
impl Clone for Bits {
    fn clone(&self) -> Bits {
        let repr = match &self.repr {
            Repr::Dense(b) => {
                let mut bits = BitVec::from_vec(b.as_raw_slice().to_vec());
                bits.truncate(self.len);
                Repr::Dense(bits)
            }
            Repr::Sparse(e) => Repr::Sparse(e.clone()),
        };
        Bits {
            len: self.len,
            repr,
        }
    }

    fn clone_from(&mut self, source: &Bits) {
        match (&mut self.repr, &source.repr) {
            (Repr::Dense(a), Repr::Dense(b)) if self.len == source.len => {
                a.as_raw_mut_slice().copy_from_slice(b.as_raw_slice());
            }
            (Repr::Sparse(a), Repr::Sparse(b)) if self.len == source.len => {
                a.clone_from(b);
            }
            _ => *self = source.clone(),
        }
    }
}

/// Word lookups at ascending indices: direct on a dense set, a moving
/// position on a sparse one, so a pass over another set's words costs
/// `O(words + entries)`, not a search per word.
pub struct Cursor<'a> {
    repr: &'a Repr,
    pos: usize,
}

impl Cursor<'_> {
    /// Word `i`; each call's `i` must be at least the previous call's.
    #[inline]
    pub fn at(&mut self, i: usize) -> u64 {
        match self.repr {
            Repr::Dense(b) => b.as_raw_slice().get(i).copied().unwrap_or(0),
            Repr::Sparse(e) => {
                while self.pos < e.len() && (e[self.pos].0 as usize) < i {
                    self.pos += 1;
                }
                match e.get(self.pos) {
                    Some(&(j, w)) if j as usize == i => w,
                    _ => 0,
                }
            }
        }
    }
}

/// The words a set may have nonzero, ascending: every word of a dense set,
/// the entries of a sparse one.
pub struct Support<'a> {
    inner: SupportInner<'a>,
}

enum SupportInner<'a> {
    Dense(std::iter::Enumerate<std::slice::Iter<'a, u64>>),
    Sparse(std::slice::Iter<'a, (u32, u64)>),
}

impl Iterator for Support<'_> {
    type Item = (usize, u64);

    #[inline]
    fn next(&mut self) -> Option<(usize, u64)> {
        match &mut self.inner {
            SupportInner::Dense(it) => it.next().map(|(i, &w)| (i, w)),
            SupportInner::Sparse(it) => it.next().map(|&(i, w)| (i as usize, w)),
        }
    }
}

fn word_count(len: usize) -> usize {
    len.div_ceil(64)
}

/// `a[i] = f(a[i], b[i])` on a dense `a`, over `b`'s words: all of a
/// dense `b`'s, a sparse one's entries (so `f(x, 0)` must be `x`).
#[inline]
fn apply_dense(a: &mut BitVec<u64, Lsb0>, b: &Repr, f: impl Fn(u64, u64) -> u64) {
    let a = a.as_raw_mut_slice();
    match b {
        Repr::Dense(b) => {
            for (x, &w) in a.iter_mut().zip(b.as_raw_slice()) {
                *x = f(*x, w);
            }
        }
        Repr::Sparse(b) => {
            for &(i, w) in b {
                if let Some(x) = a.get_mut(i as usize) {
                    *x = f(*x, w);
                }
            }
        }
    }
}

/// The union of two ascending entry lists' indices, ascending, with each
/// list's word there (zero where it has none).
fn merged<'a>(
    a: &'a [(u32, u64)],
    b: &'a [(u32, u64)],
) -> impl Iterator<Item = (u32, u64, u64)> + 'a {
    let (mut i, mut j) = (0, 0);
    std::iter::from_fn(move || {
        let next = match (a.get(i), b.get(j)) {
            (Some(&(ka, x)), Some(&(kb, y))) if ka == kb => {
                i += 1;
                j += 1;
                (ka, x, y)
            }
            (Some(&(ka, x)), Some(&(kb, _))) if ka < kb => {
                i += 1;
                (ka, x, 0)
            }
            (Some(&(ka, x)), None) => {
                i += 1;
                (ka, x, 0)
            }
            (_, Some(&(kb, y))) => {
                j += 1;
                (kb, 0, y)
            }
            (None, None) => return None,
        };
        Some(next)
    })
}

/// Merge two ascending entry lists with `f` on each index either has;
/// zero results are dropped.
fn merge(a: &[(u32, u64)], b: &[(u32, u64)], f: impl Fn(u64, u64) -> u64) -> Vec<(u32, u64)> {
    let mut out = Vec::with_capacity(a.len() + b.len());
    for (k, x, y) in merged(a, b) {
        let w = f(x, y);
        if w != 0 {
            out.push((k, w));
        }
    }
    out
}

impl Bits {
    /// All `len` bits clear, dense: a state.
    pub fn zeros(len: usize) -> Bits {
        Bits {
            len,
            repr: Repr::Dense(bitvec![u64, Lsb0; 0; len]),
        }
    }

    /// All `len` bits clear, sparse unless the set is small: a cube's mask
    /// or an effect's, which will hold a few variables of many.
    pub fn new_sparse(len: usize) -> Bits {
        if word_count(len) <= ALWAYS_DENSE_WORDS {
            Bits::zeros(len)
        } else {
            Bits {
                len,
                repr: Repr::Sparse(Vec::new()),
            }
        }
    }

    /// All `len` bits set (padding stays clear).
    pub fn ones(len: usize) -> Bits {
        Bits {
            len,
            repr: Repr::Dense(bitvec![u64, Lsb0; 1; len]),
        }
        .normalized()
    }

    /// From the indices of the set bits, dense. Indices must be `< len`.
    pub fn from_indices(len: usize, indices: impl IntoIterator<Item = usize>) -> Bits {
        let mut b = Bits::zeros(len);
        for i in indices {
            b.set(i, true);
        }
        b
    }

    /// From `(word index, word)` pairs by ascending index, sparse unless the
    /// set is small or the words fill it. Bits at or past `len` are dropped.
    pub fn from_words(len: usize, words: impl IntoIterator<Item = (usize, u64)>) -> Bits {
        let mut b = Bits::new_sparse(len);
        let n = word_count(len);
        let mut entries = Vec::new();
        for (i, w) in words {
            if i >= n {
                continue;
            }
            let w = w & Bits::word_mask(len, i);
            if w == 0 {
                continue;
            }
            match &mut b.repr {
                Repr::Dense(d) => d.as_raw_mut_slice()[i] |= w,
                Repr::Sparse(_) => {
                    debug_assert!(
                        entries.last().map_or(true, |&(j, _)| (j as usize) < i),
                        "from_words: word indices must ascend"
                    );
                    entries.push((i as u32, w))
                }
            }
        }
        if let Repr::Sparse(e) = &mut b.repr {
            *e = entries;
            b.settle();
        }
        b
    }

    /// The bits of word `i` that lie below `len`.
    fn word_mask(len: usize, i: usize) -> u64 {
        let rem = len % 64;
        if rem != 0 && i + 1 == word_count(len) {
            (1u64 << rem) - 1
        } else {
            u64::MAX
        }
    }

    fn normalized(mut self) -> Bits {
        // BitVec keeps dead bits of the last word unspecified; clear them so
        // word-wide equality and popcount are exact.
        let len = self.len;
        if let Repr::Dense(b) = &mut self.repr {
            if let Some(last) = b.as_raw_mut_slice().last_mut() {
                *last &= Bits::word_mask(len, word_count(len) - 1);
            }
        }
        self
    }

    /// A sparse set that has grown past a quarter of its words becomes
    /// dense: it is no longer few, and dense words are cheaper to ask.
    fn settle(&mut self) {
        if let Repr::Sparse(e) = &self.repr {
            let n = word_count(self.len);
            if n <= ALWAYS_DENSE_WORDS || 4 * e.len() > n {
                self.make_dense();
            }
        }
    }

    /// A dense set that holds few words becomes sparse: for a set built
    /// densely (a union of many effects, cheaper on words) and then kept.
    pub fn compact(&mut self) {
        if let Repr::Dense(d) = &self.repr {
            let n = word_count(self.len);
            let raw = d.as_raw_slice();
            if n > ALWAYS_DENSE_WORDS && 4 * raw.iter().filter(|&&w| w != 0).count() <= n {
                let entries = raw
                    .iter()
                    .enumerate()
                    .filter(|&(_, &w)| w != 0)
                    .map(|(i, &w)| (i as u32, w))
                    .collect();
                self.repr = Repr::Sparse(entries);
            }
        }
    }

    fn make_dense(&mut self) {
        if let Repr::Sparse(e) = &self.repr {
            let mut d = bitvec![u64, Lsb0; 0; self.len];
            let raw = d.as_raw_mut_slice();
            for &(i, w) in e {
                raw[i as usize] = w;
            }
            self.repr = Repr::Dense(d);
        }
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Whether the set keeps only its nonzero words.
    pub fn is_sparse(&self) -> bool {
        matches!(self.repr, Repr::Sparse(_))
    }

    /// Word `i` (zero past the end).
    #[inline]
    pub fn word(&self, i: usize) -> u64 {
        match &self.repr {
            Repr::Dense(b) => b.as_raw_slice().get(i).copied().unwrap_or(0),
            Repr::Sparse(e) => match e.binary_search_by_key(&(i as u32), |&(j, _)| j) {
                Ok(k) => e[k].1,
                Err(_) => 0,
            },
        }
    }

    pub fn get(&self, i: usize) -> bool {
        (self.word(i / 64) >> (i % 64)) & 1 == 1
    }

    pub fn set(&mut self, i: usize, value: bool) {
        assert!(i < self.len, "bit {i} out of range 0..{}", self.len);
        let bit = 1u64 << (i % 64);
        match &mut self.repr {
            Repr::Dense(b) => b.set(i, value),
            Repr::Sparse(e) => {
                let wi = (i / 64) as u32;
                match e.binary_search_by_key(&wi, |&(j, _)| j) {
                    Ok(k) => {
                        if value {
                            e[k].1 |= bit;
                        } else {
                            e[k].1 &= !bit;
                            if e[k].1 == 0 {
                                e.remove(k);
                            }
                        }
                    }
                    Err(k) => {
                        if value {
                            e.insert(k, (wi, bit));
                            self.settle();
                        }
                    }
                }
            }
        }
    }

    pub fn toggle(&mut self, i: usize) {
        let v = self.get(i);
        self.set(i, !v);
    }

    /// The dense words, when the set is dense.
    #[inline]
    pub fn dense_words(&self) -> Option<&[u64]> {
        match &self.repr {
            Repr::Dense(b) => Some(b.as_raw_slice()),
            Repr::Sparse(_) => None,
        }
    }

    /// Every word, padding bits zero: borrowed from a dense set (a state,
    /// the common case), built for a sparse one.
    #[inline]
    pub fn words(&self) -> Cow<'_, [u64]> {
        match &self.repr {
            Repr::Dense(b) => Cow::Borrowed(b.as_raw_slice()),
            Repr::Sparse(e) => {
                let mut w = vec![0; word_count(self.len)];
                for &(i, x) in e {
                    w[i as usize] = x;
                }
                Cow::Owned(w)
            }
        }
    }

    /// Every word, for writing: the set becomes dense first (a state is
    /// already). Callers must keep padding bits zero.
    #[inline]
    pub fn words_mut(&mut self) -> &mut [u64] {
        self.make_dense();
        match &mut self.repr {
            Repr::Dense(b) => b.as_raw_mut_slice(),
            Repr::Sparse(_) => unreachable!("made dense above"),
        }
    }

    /// The words that may be nonzero, ascending (all of a dense set's).
    #[inline]
    pub fn support(&self) -> Support<'_> {
        Support {
            inner: match &self.repr {
                Repr::Dense(b) => SupportInner::Dense(b.as_raw_slice().iter().enumerate()),
                Repr::Sparse(e) => SupportInner::Sparse(e.iter()),
            },
        }
    }

    /// The nonzero words, ascending.
    #[inline]
    pub fn nonzero_words(&self) -> impl Iterator<Item = (usize, u64)> + '_ {
        self.support().filter(|&(_, w)| w != 0)
    }

    /// Lookups of this set's words at ascending indices.
    #[inline]
    pub fn cursor(&self) -> Cursor<'_> {
        Cursor {
            repr: &self.repr,
            pos: 0,
        }
    }

    /// Number of set bits.
    #[inline]
    pub fn count(&self) -> usize {
        self.support().map(|(_, w)| w.count_ones() as usize).sum()
    }

    #[inline]
    pub fn none(&self) -> bool {
        match &self.repr {
            Repr::Dense(b) => b.as_raw_slice().iter().all(|&w| w == 0),
            Repr::Sparse(e) => e.is_empty(),
        }
    }

    #[inline]
    pub fn any(&self) -> bool {
        !self.none()
    }

    /// Indices of the set bits, ascending.
    pub fn ones_iter(&self) -> impl Iterator<Item = usize> + '_ {
        self.nonzero_words().flat_map(|(wi, w)| {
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

    /// `(self, other)` words over the words where both may be nonzero: the
    /// sparser side's support, looked up in the other.
    #[inline]
    fn both(&self, other: &Bits, mut f: impl FnMut(u64, u64) -> bool) -> bool {
        if other.is_sparse() && !self.is_sparse() {
            let mut c = self.cursor();
            other.support().all(|(i, b)| f(c.at(i), b))
        } else {
            let mut c = other.cursor();
            self.support().all(|(i, a)| f(a, c.at(i)))
        }
    }

    /// `self ⊆ other`.
    #[inline]
    pub fn is_subset(&self, other: &Bits) -> bool {
        if let (Some(a), Some(b)) = (self.dense_words(), other.dense_words()) {
            return a.iter().zip(b).all(|(a, b)| a & !b == 0);
        }
        let mut c = other.cursor();
        self.support().all(|(i, a)| a & !c.at(i) == 0)
    }

    /// `|self ∩ other|`.
    #[inline]
    pub fn and_count(&self, other: &Bits) -> usize {
        if let (Some(a), Some(b)) = (self.dense_words(), other.dense_words()) {
            return a
                .iter()
                .zip(b)
                .map(|(a, b)| (a & b).count_ones() as usize)
                .sum();
        }
        let mut n = 0;
        self.both(other, |a, b| {
            n += (a & b).count_ones() as usize;
            true
        });
        n
    }

    /// Whether the two sets intersect.
    #[inline]
    pub fn intersects(&self, other: &Bits) -> bool {
        if let (Some(a), Some(b)) = (self.dense_words(), other.dense_words()) {
            return a.iter().zip(b).any(|(a, b)| a & b != 0);
        }
        !self.both(other, |a, b| a & b == 0)
    }

    #[inline]
    pub fn and_assign(&mut self, other: &Bits) {
        match (&mut self.repr, &other.repr) {
            (Repr::Dense(a), Repr::Dense(b)) => {
                for (a, b) in a.as_raw_mut_slice().iter_mut().zip(b.as_raw_slice()) {
                    *a &= b;
                }
            }
            // A subset of a sparse set: sparse.
            (Repr::Dense(a), Repr::Sparse(b)) => {
                let a = a.as_raw_slice();
                let entries = b
                    .iter()
                    .filter_map(|&(i, w)| {
                        let x = w & a.get(i as usize).copied().unwrap_or(0);
                        (x != 0).then_some((i, x))
                    })
                    .collect();
                self.repr = Repr::Sparse(entries);
            }
            (Repr::Sparse(a), _) => {
                let mut c = other.cursor();
                a.retain_mut(|(i, w)| {
                    *w &= c.at(*i as usize);
                    *w != 0
                });
            }
        }
    }

    #[inline]
    pub fn or_assign(&mut self, other: &Bits) {
        self.or_like(other, |a, b| a | b);
    }

    #[inline]
    pub fn xor_assign(&mut self, other: &Bits) {
        self.or_like(other, |a, b| a ^ b);
    }

    /// An operation with `f(0, 0) = 0` that can grow the set (OR, XOR).
    #[inline]
    fn or_like(&mut self, other: &Bits, f: impl Fn(u64, u64) -> u64) {
        match (&mut self.repr, &other.repr) {
            (Repr::Dense(a), b) => apply_dense(a, b, f),
            (Repr::Sparse(_), Repr::Dense(_)) => {
                self.make_dense();
                self.or_like(other, f);
            }
            (Repr::Sparse(a), Repr::Sparse(b)) => {
                *a = merge(a, b, f);
                self.settle();
            }
        }
    }

    /// `self &= !other`.
    #[inline]
    pub fn and_not_assign(&mut self, other: &Bits) {
        match (&mut self.repr, &other.repr) {
            (Repr::Dense(a), b) => apply_dense(a, b, |x, w| x & !w),
            (Repr::Sparse(a), _) => {
                let mut c = other.cursor();
                a.retain_mut(|(i, w)| {
                    *w &= !c.at(*i as usize);
                    *w != 0
                });
            }
        }
    }

    pub fn and(&self, other: &Bits) -> Bits {
        // A dense set ANDed with a sparse one: built from the sparse side,
        // without copying the dense words first.
        if !self.is_sparse() && other.is_sparse() {
            let mut r = other.clone();
            r.and_assign(self);
            return r;
        }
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
        if let (Some(a), Some(b), Some(m)) =
            (self.dense_words(), other.dense_words(), mask.dense_words())
        {
            return a
                .iter()
                .zip(b)
                .zip(m)
                .map(|((a, b), m)| ((a ^ b) & m).count_ones() as usize)
                .sum();
        }
        let (mut ca, mut cb) = (self.cursor(), other.cursor());
        mask.support()
            .map(|(i, m)| ((ca.at(i) ^ cb.at(i)) & m).count_ones() as usize)
            .sum()
    }

    /// Whether `self` and `other` agree on every position of `mask`.
    #[inline]
    pub fn eq_masked(&self, other: &Bits, mask: &Bits) -> bool {
        if let (Some(a), Some(b), Some(m)) =
            (self.dense_words(), other.dense_words(), mask.dense_words())
        {
            return a.iter().zip(b).zip(m).all(|((a, b), m)| (a ^ b) & m == 0);
        }
        let (mut ca, mut cb) = (self.cursor(), other.cursor());
        mask.support().all(|(i, m)| (ca.at(i) ^ cb.at(i)) & m == 0)
    }

    /// The first word index, below `words`, where the two sets differ, with
    /// both words there: over every word if either is dense, else a merge
    /// of the two entry lists.
    fn first_difference(&self, other: &Bits, words: usize) -> Option<(usize, u64, u64)> {
        if let (Repr::Sparse(a), Repr::Sparse(b)) = (&self.repr, &other.repr) {
            return merged(a, b)
                .map(|(k, x, y)| (k as usize, x, y))
                .take_while(|&(k, _, _)| k < words)
                .find(|&(_, x, y)| x != y);
        }
        let (mut ca, mut cb) = (self.cursor(), other.cursor());
        (0..words)
            .map(|i| (i, ca.at(i), cb.at(i)))
            .find(|&(_, x, y)| x != y)
    }
}

impl PartialEq for Bits {
    fn eq(&self, other: &Bits) -> bool {
        if self.len != other.len {
            return false;
        }
        match (&self.repr, &other.repr) {
            (Repr::Dense(a), Repr::Dense(b)) => a.as_raw_slice() == b.as_raw_slice(),
            // Sparse entries are canonical: no zero word, ascending.
            (Repr::Sparse(a), Repr::Sparse(b)) => a == b,
            _ => self.first_difference(other, word_count(self.len)).is_none(),
        }
    }
}

impl Eq for Bits {}

/// bitvec's order, which the derived orders of cubes and effects were
/// built on: the first index where the two differ decides, a set bit
/// greater; then the shorter set is less.
impl Ord for Bits {
    fn cmp(&self, other: &Bits) -> Ordering {
        let common = self.len.min(other.len);
        let words = word_count(common);
        if let Some((i, x, y)) = self.first_difference(other, words) {
            let d = (x ^ y) & Bits::word_mask(common, i);
            if d != 0 {
                let t = d.trailing_zeros();
                return if (x >> t) & 1 == 1 {
                    Ordering::Greater
                } else {
                    Ordering::Less
                };
            }
        }
        self.len.cmp(&other.len)
    }
}

impl PartialOrd for Bits {
    fn partial_cmp(&self, other: &Bits) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// The length and the nonzero words: the same for both representations
/// of one set.
impl Hash for Bits {
    fn hash<H: Hasher>(&self, h: &mut H) {
        self.len.hash(h);
        for (i, w) in self.nonzero_words() {
            i.hash(h);
            w.hash(h);
        }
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

    /// The representation invariants: a dense set has its words and no
    /// padding bit; a sparse set has ascending, nonzero, in-range words.
    fn check_invariants(b: &Bits) {
        let n = word_count(b.len);
        match &b.repr {
            Repr::Dense(d) => {
                assert_eq!(d.len(), b.len);
                assert_eq!(d.as_raw_slice().len(), n);
                if let Some(&last) = d.as_raw_slice().last() {
                    assert_eq!(last & !Bits::word_mask(b.len, n - 1), 0, "padding");
                }
            }
            Repr::Sparse(e) => {
                assert!(n > ALWAYS_DENSE_WORDS, "sparse below the dense size");
                assert!(e.windows(2).all(|w| w[0].0 < w[1].0), "ascending");
                for &(i, w) in e {
                    assert!(w != 0, "zero word kept");
                    assert!((i as usize) < n);
                    assert_eq!(w & !Bits::word_mask(b.len, i as usize), 0, "padding");
                }
            }
        }
    }

    /// A set of `len` bits from a bool per index, in the representation
    /// asked for when the size allows it.
    fn build(bits: &[bool], sparse: bool) -> Bits {
        let mut b = if sparse {
            Bits::new_sparse(bits.len())
        } else {
            Bits::zeros(bits.len())
        };
        for (i, &x) in bits.iter().enumerate() {
            if x {
                b.set(i, true);
            }
        }
        check_invariants(&b);
        b
    }

    fn model(b: &Bits) -> Vec<bool> {
        (0..b.len()).map(|i| b.get(i)).collect()
    }

    /// Lengths on both sides of the always-dense size, and a density that
    /// ranges from a few bits (sparse stays sparse) to many (it turns dense).
    fn arb_bits(len: usize) -> impl Strategy<Value = Operand> {
        (0u32..=100, any::<bool>(), any::<u64>()).prop_map(move |(density, sparse, seed)| {
            // Few bits most of the time: `density` percent of one in 64.
            let mut x = seed | 1;
            let bits = (0..len)
                .map(|_| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    x % 6400 < u64::from(density) * if density > 90 { 64 } else { 1 }
                })
                .collect();
            (bits, sparse)
        })
    }

    /// A set's bits and whether to build it sparse.
    type Operand = (Vec<bool>, bool);

    fn arb_pair() -> impl Strategy<Value = (Operand, Operand, Operand)> {
        prop_oneof![Just(70usize), Just(1088), Just(2000), Just(4097)]
            .prop_flat_map(|len| (arb_bits(len), arb_bits(len), arb_bits(len)))
    }

    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]

        /// Every operation answers as the set it stands for, whatever the
        /// representations of its operands, and leaves the invariants.
        #[test]
        fn both_representations_answer_as_the_set((a, b, m) in arb_pair()) {
            let (x, y, z) = (build(&a.0, a.1), build(&b.0, b.1), build(&m.0, m.1));
            let (a, b, m) = (&a.0, &b.0, &m.0);
            let zip = |f: fn(bool, bool) -> bool| -> Vec<bool> {
                a.iter().zip(b).map(|(&p, &q)| f(p, q)).collect()
            };
            let count = |v: &[bool]| v.iter().filter(|&&p| p).count();
            for (got, want) in [
                (x.and(&y), zip(|p, q| p & q)),
                (x.or(&y), zip(|p, q| p | q)),
                (x.xor(&y), zip(|p, q| p ^ q)),
                (x.and_not(&y), zip(|p, q| p & !q)),
            ] {
                check_invariants(&got);
                prop_assert_eq!(model(&got), want.clone());
                // Equality, order and hash are of the set.
                let same = build(&want, !got.is_sparse());
                prop_assert_eq!(&got, &same);
                prop_assert_eq!(got.cmp(&same), Ordering::Equal);
                let hash = |b: &Bits| {
                    let mut h = std::collections::hash_map::DefaultHasher::new();
                    b.hash(&mut h);
                    h.finish()
                };
                prop_assert_eq!(hash(&got), hash(&same));
            }
            prop_assert_eq!(x.count(), count(a));
            prop_assert_eq!(x.none(), count(a) == 0);
            prop_assert_eq!(x.and_count(&y), count(&zip(|p, q| p & q)));
            prop_assert_eq!(x.intersects(&y), zip(|p, q| p & q).contains(&true));
            prop_assert_eq!(x.is_subset(&y), a.iter().zip(b).all(|(&p, &q)| !p || q));
            let differ = a.iter().zip(b).zip(m).filter(|((&p, &q), &k)| k && p != q).count();
            prop_assert_eq!(x.diff_count_masked(&y, &z), differ);
            prop_assert_eq!(x.eq_masked(&y, &z), differ == 0);
            prop_assert_eq!(x == y, a == b);
            // bitvec's order: `Vec<bool>`'s lexicographic order.
            prop_assert_eq!(x.cmp(&y), a.cmp(b));
            prop_assert_eq!(
                x.ones_iter().collect::<Vec<_>>(),
                (0..a.len()).filter(|&i| a[i]).collect::<Vec<_>>()
            );
            let dense = build(a, false);
            prop_assert_eq!(&*x.words(), &*dense.words());
            let rebuilt = Bits::from_words(x.len(), x.nonzero_words());
            check_invariants(&rebuilt);
            prop_assert_eq!(&rebuilt, &x);
            let mut c = x.clone();
            c.clone_from(&y);
            check_invariants(&c);
            prop_assert_eq!(&c, &y);
            let mut t = x.clone();
            t.toggle(0);
            check_invariants(&t);
            prop_assert_eq!(t.get(0), !a[0]);
        }

        /// Orders across lengths: a prefix is less.
        #[test]
        fn order_across_lengths_is_bitvecs((a, b, _) in arb_pair(), cut in 0usize..70) {
            let short = &a.0[..a.0.len() - cut];
            let (x, y) = (build(short, a.1), build(&b.0, b.1));
            prop_assert_eq!(x.cmp(&y), short.cmp(&b.0[..]));
            prop_assert_eq!(y.cmp(&x), b.0[..].cmp(short));
        }
    }

    #[test]
    fn sparse_sets_stay_sparse_until_they_fill() {
        let n = 64 * 100;
        let mut b = Bits::new_sparse(n);
        assert!(b.is_sparse());
        for w in 0..25 {
            b.set(64 * w + 3, true);
        }
        assert!(b.is_sparse(), "25 of 100 words: still sparse");
        b.set(64 * 30, true);
        assert!(!b.is_sparse(), "26 of 100 words: dense");
        // A dense state ANDed with a sparse cube is a subset of the cube.
        let cube = Bits::from_words(n, [(7, 1)]);
        let mut s = Bits::ones(n);
        s.and_assign(&cube);
        assert!(s.is_sparse());
        assert_eq!(s.ones_iter().collect::<Vec<_>>(), vec![7 * 64]);
        // Small sets are always dense.
        assert!(!Bits::new_sparse(64 * ALWAYS_DENSE_WORDS).is_sparse());
    }
}
