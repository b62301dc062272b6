//! The variable frequencies that break ties between equally good
//! hypotheses ([`Frequency`]), the stable state hash the samples are
//! looked up by, and the literal sets over `2n` bits that `S`'s violations
//! are written in.
//!
//! What it must never do: iterate a hash container or hash with a
//! per-run seed (a state's hash is the same in every run).

use crate::ir::{Bits, State};
use std::collections::BTreeSet;

/// How often each variable was true across the distinct states every
/// skill's learner has seen. Between two hypotheses that explain the data
/// equally well, the one whose literals hold in more states is preferred:
/// in a domain whose conditions form a dependency graph the frequent
/// variable is usually an ancestor implied by the rare one (`coal` implies
/// `stone_pickaxe`), so it is the more general explanation of the same
/// failures. General is what self-corrects: if `stone_pickaxe` is not
/// enough, the planner soon executes the skill with `stone_pickaxe` and
/// without `coal`, fails, and `G` grows; a too specific `coal` for a skill
/// that needs only `stone_pickaxe` would be satisfied every time and never
/// refuted.
#[derive(Debug, Clone, Default)]
pub struct Frequency {
    pub states: usize,
    pub true_count: Vec<usize>,
    pub(super) seen: BTreeSet<State>,
}

impl Frequency {
    pub fn new(n: usize) -> Frequency {
        Frequency {
            states: 0,
            true_count: vec![0; n],
            seen: BTreeSet::new(),
        }
    }

    pub fn add(&mut self, s: &State) {
        if s.len() == self.true_count.len() && self.seen.insert(s.clone()) {
            self.states += 1;
            for v in s.ones_iter() {
                self.true_count[v] += 1;
            }
        }
    }
}

/// A state's hash, the same in every run (lookups only).
pub(super) fn state_hash(s: &State) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = rustc_hash::FxHasher::default();
    s.hash(&mut h);
    h.finish()
}

/// A literal set over `2n` bits: `v` is the literal `v`, `n + v` is `!v`.
///
/// Built on whole words (dense, as bit by bit before): `neg` is shifted
/// by `n` bits into place. Bit by bit it was a fifth of a learning run at
/// 1,000 variables (issue #21).
pub(super) fn literal_set(n: usize, pos: &Bits, neg: &Bits) -> Bits {
    let mut l = Bits::zeros(2 * n);
    let out = l.words_mut();
    let (q, r) = (n / 64, n % 64);
    for (i, w) in pos.nonzero_words() {
        out[i] |= w;
    }
    for (i, w) in neg.nonzero_words() {
        out[i + q] |= w << r;
        if r > 0 && i + q + 1 < out.len() {
            out[i + q + 1] |= w >> (64 - r);
        }
    }
    l
}
