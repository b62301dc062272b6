//! A cube's or an effect's nonzero words, for the hot paths that ask one
//! cube about many states.
//!
//! What it is for: states and cubes are bitsets over all variables (157
//! words at 10,000), but a skill's condition or effect and a goal have a
//! handful of literals; the simulator, the executor and the planner's
//! memo ask such a cube about a new state every step. These keep one list
//! of `(word index, word, word)` triples, so each question reads only the
//! cube's own words and the state's words at those indices. (Measured
//! against folding them into the sparse form of [`Bits`]: see
//! ARCHITECTURE.md, "One set type, two representations".)
//!
//! What it must never do: answer differently from the [`Cube`] or
//! [`Effect`] it was made from, or keep a word without a literal (so that
//! `is_empty` and equality stay exact).

use super::{Bits, Cube, Effect, State, VarId};
use smallvec::SmallVec;

/// The `(word index, word, word)` triples of a [`CubeWords`] or an
/// [`EffectWords`], the first one inline: most conditions and effects
/// (every primitive effect of a generated domain) lie in one word, and the
/// simulator and the executor read a different primitive's words each
/// step, so an inline word saves one cache miss per question at 100,000
/// variables (issue #21). Equality is the slices'.
type WordList = SmallVec<[(usize, u64, u64); 1]>;

/// A cube's nonzero words only: `(word index, mask word, values word)`,
/// ascending. States and cubes are bitsets over all variables (157 words at
/// 10,000), but a skill's condition or effect and a goal have a handful of
/// literals: the simulator and the executor ask such a cube about a new
/// state every step, and these words answer [`Cube::holds`] and
/// [`Cube::distance`] without reading the words where the cube has no
/// literal. Built once per cube that is asked repeatedly; same answers as
/// the dense cube it was made from.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct CubeWords {
    pub(super) words: WordList,
}

/// An effect's nonzero words: `(word index, set word, clear word)`,
/// ascending. [`Effect::apply`] and [`Effect::holds_in`] on them cost what
/// the effect touches (a word or two) instead of a pass over every word of
/// the state; same answers as the effect they were made from.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct EffectWords {
    words: WordList,
}

impl EffectWords {
    pub fn of(e: &Effect) -> EffectWords {
        let words = e
            .mask()
            .nonzero_words()
            .map(|(i, _)| (i, e.set.word(i), e.clear.word(i)))
            .collect();
        EffectWords { words }
    }

    /// The nonzero words.
    pub fn words(&self) -> &[(usize, u64, u64)] {
        &self.words
    }

    /// How many variables the effect writes.
    pub fn touched(&self) -> usize {
        self.words
            .iter()
            .map(|&(_, a, b)| (a | b).count_ones() as usize)
            .sum()
    }

    /// [`Effect::apply`]: set, then clear.
    #[inline]
    pub fn apply(&self, s: &mut State) {
        // A state is dense (`words_mut` makes it so, once, if it is not).
        let sw = s.words_mut();
        for &(i, set, clear) in &self.words {
            sw[i] = (sw[i] | set) & !clear;
        }
    }

    /// [`Effect::holds_in`].
    #[inline]
    pub fn holds_in(&self, s: &State) -> bool {
        let Some(sw) = s.dense_words() else {
            return self
                .words
                .iter()
                .all(|&(i, set, clear)| set & !s.word(i) == 0 && clear & s.word(i) == 0);
        };
        self.words
            .iter()
            .all(|&(i, set, clear)| set & !sw[i] == 0 && clear & sw[i] == 0)
    }
}

impl CubeWords {
    pub fn of(c: &Cube) -> CubeWords {
        let words = c
            .mask
            .nonzero_words()
            .map(|(i, m)| (i, m, c.values.word(i)))
            .collect();
        CubeWords { words }
    }

    /// [`Cube::literals`]: by ascending variable, reading only the
    /// cube's own words.
    pub fn literals(&self) -> impl Iterator<Item = (VarId, bool)> + '_ {
        self.words.iter().flat_map(|&(i, m, v)| {
            let mut rest = m;
            std::iter::from_fn(move || {
                if rest == 0 {
                    return None;
                }
                let b = rest.trailing_zeros() as usize;
                rest &= rest - 1;
                Some((64 * i + b, (v >> b) & 1 == 1))
            })
        })
    }

    /// [`Cube::holds`].
    #[inline]
    pub fn holds(&self, s: &State) -> bool {
        let Some(sw) = s.dense_words() else {
            return self.words.iter().all(|&(i, m, v)| (s.word(i) ^ v) & m == 0);
        };
        self.words.iter().all(|&(i, m, v)| (sw[i] ^ v) & m == 0)
    }

    /// [`Cube::distance`].
    #[inline]
    pub fn distance(&self, s: &State) -> usize {
        let Some(sw) = s.dense_words() else {
            return self
                .words
                .iter()
                .map(|&(i, m, v)| ((s.word(i) ^ v) & m).count_ones() as usize)
                .sum();
        };
        self.words
            .iter()
            .map(|&(i, m, v)| ((sw[i] ^ v) & m).count_ones() as usize)
            .sum()
    }

    /// Number of literals ([`Cube::len`]).
    pub fn len(&self) -> usize {
        self.words.iter().map(|w| w.1.count_ones() as usize).sum()
    }

    /// Whether it has no literal ([`Cube::is_empty`]).
    pub fn is_empty(&self) -> bool {
        self.words.is_empty()
    }

    /// [`Cube::remove_matching`], on the words both have.
    pub fn remove_matching(&mut self, other: &CubeWords) {
        let mut j = 0;
        for w in &mut self.words {
            while j < other.words.len() && other.words[j].0 < w.0 {
                j += 1;
            }
            if let Some(&(oi, om, ov)) = other.words.get(j) {
                if oi == w.0 {
                    let same = w.1 & om & !(w.2 ^ ov);
                    w.1 &= !same;
                    w.2 &= !same;
                }
            }
        }
        // No word without a literal: `is_empty` and equality stay exact.
        self.words.retain(|w| w.1 != 0);
    }

    /// [`Cube::union_assign`] (on a conflict `self`'s value wins): a merge
    /// of the two ascending word lists.
    pub fn union_assign(&mut self, other: &CubeWords) {
        if other.words.is_empty() {
            return;
        }
        let mut out = WordList::with_capacity(self.words.len() + other.words.len());
        let (mut i, mut j) = (0, 0);
        while i < self.words.len() || j < other.words.len() {
            let a = self.words.get(i);
            let b = other.words.get(j);
            match (a, b) {
                (Some(&(ai, m, v)), Some(&(bi, om, ov))) if ai == bi => {
                    out.push((ai, m | om, v | (ov & om & !m)));
                    i += 1;
                    j += 1;
                }
                (Some(&a), Some(&(bi, _, _))) if a.0 < bi => {
                    out.push(a);
                    i += 1;
                }
                (Some(&a), None) => {
                    out.push(a);
                    i += 1;
                }
                (_, Some(&(bi, om, ov))) => {
                    out.push((bi, om, ov & om));
                    j += 1;
                }
                (None, None) => break,
            }
        }
        self.words = out;
    }

    /// The cube over `n` variables (sparse unless small or full).
    pub fn to_cube(&self, n: usize) -> Cube {
        Cube {
            mask: Bits::from_words(n, self.words.iter().map(|&(i, m, _)| (i, m))),
            values: Bits::from_words(n, self.words.iter().map(|&(i, _, v)| (i, v))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn effect_words_agree_with_the_effect() {
        // Over three words, with a variable both set and cleared.
        let n = 130;
        let mut e = Effect::empty(n);
        for v in [1, 64, 129] {
            e.set.set(v, true);
        }
        for v in [2, 64, 100] {
            e.clear.set(v, true);
        }
        let w = EffectWords::of(&e);
        assert_eq!(w.touched(), 5);
        for seed in 0..64u64 {
            let s = Bits::from_indices(n, (0..n).filter(|&v| (v as u64 * 7 + seed) % 5 < 2));
            assert_eq!(w.holds_in(&s), e.holds_in(&s));
            let (mut a, mut b) = (s.clone(), s.clone());
            w.apply(&mut a);
            e.apply(&mut b);
            assert_eq!(a, b);
            assert!(EffectWords::of(&Effect::empty(n)).holds_in(&s));
        }
        let mut h = Effect::empty(n);
        h.set.set(3, true);
        let hw = EffectWords::of(&h);
        assert!(hw.holds_in(&Bits::from_indices(n, [3])));
        assert!(!hw.holds_in(&Bits::from_indices(n, [4])));
    }

    #[test]
    fn cube_words_answer_as_the_dense_cube() {
        let n = 200;
        let a = Cube::from_literals(n, [(1, true), (70, false), (130, true), (199, false)]);
        let b = Cube::from_literals(n, [(1, false), (5, true), (130, true), (150, true)]);
        let e = Cube::from_literals(n, [(70, false), (130, true), (131, true)]);
        let s = Bits::from_indices(n, [1, 5, 131, 150]);
        for c in [&a, &b, &e, &Cube::empty(n)] {
            let w = CubeWords::of(c);
            assert_eq!(w.holds(&s), c.holds(&s));
            assert_eq!(w.distance(&s), c.distance(&s));
            assert_eq!((w.len(), w.is_empty()), (c.len(), c.is_empty()));
            assert_eq!(&w.to_cube(n), c);
            assert!(w.literals().eq(c.literals()));
        }
        let mut dense = a.clone();
        dense.remove_matching(&e);
        dense.union_assign(&b);
        let mut words = CubeWords::of(&a);
        words.remove_matching(&CubeWords::of(&e));
        words.union_assign(&CubeWords::of(&b));
        assert_eq!(words.to_cube(n), dense);
        assert_eq!(words, CubeWords::of(&dense));
    }
}
