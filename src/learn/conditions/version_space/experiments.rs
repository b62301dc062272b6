//! The version-space learner's experiments (option `--experiments`):
//! states to put the world in, designed by adaptive group testing over the
//! literals of the specific boundary `S` (see [`VersionSpaceSkill::design`]).
//!
//! What it must never do: look at the domain's true `pre`, or use
//! randomness other than the generator it is handed (for the variables no
//! test fixes).

use super::frequency::literal_set;
use super::{Mode, VersionSpaceSkill};
use crate::ir::{Bits, State};
use crate::sim::Rng64;

impl VersionSpaceSkill {
    /// Option `--experiments`: a state to execute the skill in whose
    /// outcome settles part of what the learner is unsure of, or `None`
    /// when it has nothing left to test (or every state it would try was
    /// seen). The simulator is put in that state: the learner chooses the
    /// state, not only the skill (unlike a probe).
    ///
    /// For a conjunction, adaptive group testing over the literals of `S`
    /// (successes are never noisy; a failure may be a `fail` draw):
    /// - first `S` alone: its literals hold and every other variable is
    ///   false. Under a conjunction that must succeed; a failure is
    ///   evidence of a disjunction.
    /// - then a group of unsettled literals is violated and the rest of `S`
    ///   holds (other variables at random). A success settles the group as
    ///   not needed; a failure is a violation set `G` must meet, and the
    ///   next experiment halves the smallest set no needed literal
    ///   explains, down to one literal.
    /// - a single literal is needed when it failed alone with every other
    ///   variable true (so no positive alternative to it exists either).
    /// - a literal `G` keeps although a success violated it (inside the
    ///   noise tolerance) is tested until the two agree: more successes
    ///   drop it from `S`, more failures keep it.
    ///
    /// Disjunctions are the dual: the group's variables are the only ones
    /// true; a failure settles them all as not disjuncts; a success is
    /// halved until one variable alone succeeds.
    pub fn design(&self, rng: &mut Rng64) -> Option<State> {
        let fresh = |x: &State| {
            !self.seen.contains(&(x.clone(), true)) && !self.seen.contains(&(x.clone(), false))
        };
        if self.successes.is_empty() {
            // Preconditions are mostly positive: everything true is the
            // likeliest first success; then random states.
            let mut x = self.with_effect_undone(Bits::from_indices(self.n, 0..self.n));
            for _ in 0..8 {
                if fresh(&x) {
                    return Some(x);
                }
                x = self.with_effect_undone(random_state(self.n, rng));
            }
            return None;
        }
        if self.mode == Mode::Disjunction {
            return Some(self.with_effect_undone(self.disjunction_group()?)).filter(fresh);
        }
        let in_s = self.designable_s();
        let none = Bits::zeros(2 * self.n);
        let base = self.conjunction_state(&in_s, &none, Bits::zeros(self.n));
        if fresh(&base) {
            return Some(base);
        }
        let (group, kept) = match self.conjunction_group()? {
            ConjunctionTest::Group { group, kept } => (group, kept),
            ConjunctionTest::Variant(w) => {
                // A success that violated a literal `G` keeps: the same
                // state with one other variable flipped. If it succeeds
                // again, the literal is one success closer to leaving `S`.
                for _ in 0..8 {
                    use rand::Rng;
                    let mut x = w.clone();
                    let v = rng.gen_range(0..self.n);
                    if !self.effect_vars.get(v) {
                        x.set(v, !x.get(v));
                    }
                    if fresh(&x) {
                        return Some(x);
                    }
                }
                return None;
            }
        };
        let all = Bits::from_indices(self.n, 0..self.n);
        for attempt in 0..8 {
            // A single literal first with every free variable true (the
            // literals a success already violated and `G` does without are
            // free too); then the rest of `S` holds and free variables are
            // drawn at random; when that state was seen (no free variable
            // left), those literals are drawn as well.
            let x = if attempt == 0 && group.count() == 1 {
                self.conjunction_state(&kept, &group, all.clone())
            } else {
                let fixed = if attempt < 4 { &in_s } else { &kept };
                self.conjunction_state(fixed, &group, random_state(self.n, rng))
            };
            if fresh(&x) {
                return Some(x);
            }
        }
        None
    }

    /// The literals of `S` an experiment can vary: not those on the
    /// skill's own effect variables, which every designed state sets
    /// against the effect ([`VersionSpaceSkill::with_effect_undone`]).
    fn designable_s(&self) -> Bits {
        literal_set(
            self.n,
            &self.s_pos.and_not(&self.effect_vars),
            &self.s_neg.and_not(&self.effect_vars),
        )
    }

    /// `fill` with the literals of `fixed` (`2n` bits) holding but those in
    /// `violated`, which are violated, and the effect undone.
    fn conjunction_state(&self, fixed: &Bits, violated: &Bits, fill: State) -> State {
        let n = self.n;
        let mut x = fill;
        for l in fixed.ones_iter() {
            let (v, positive) = if l < n { (l, true) } else { (l - n, false) };
            x.set(v, positive != violated.get(l));
        }
        self.with_effect_undone(x)
    }

    /// `x` with every literal of the skill's effect false, so that the
    /// effect does not already hold.
    fn with_effect_undone(&self, mut x: State) -> State {
        for (v, val) in self.effect.literals() {
            x.set(v, !val);
        }
        x
    }

    /// The literals (`2n` bits) of `S` to violate next, for a conjunction,
    /// and the literals of `S` an experiment keeps (the rest were violated
    /// by a success and `G` does without them: free).
    fn conjunction_group(&self) -> Option<ConjunctionTest> {
        let n = self.n;
        let n_s = self.successes.len();
        let in_s = self.designable_s();
        let all = Bits::from_indices(n, 0..n);
        // Per literal: the failures that violated it alone (distinct
        // states), and the successes that violated it.
        let mut alone = vec![0usize; 2 * n];
        for f in &self.failures {
            if let Some(v) = self.violation(f) {
                if v.count() == 1 {
                    if let Some(l) = v.ones_iter().next() {
                        alone[l] += 1;
                    }
                }
            }
        }
        let in_g = |l: usize| {
            if l < n {
                self.conj.value_of(l) == Some(true)
            } else {
                self.conj.value_of(l - n) == Some(false)
            }
        };
        let contradicted = |l: usize| {
            if l < n {
                n_s - self.succ_true(l)
            } else {
                self.succ_true(l - n)
            }
        };
        let mut kept = Bits::zeros(2 * n);
        for l in in_s.ones_iter() {
            if contradicted(l) == 0 || in_g(l) {
                kept.set(l, true);
            }
        }
        let mut needed = Bits::zeros(2 * n);
        let mut open = Bits::zeros(2 * n);
        for l in kept.ones_iter() {
            let contradicted = contradicted(l);
            // Tested alone with every free variable true: a failure there
            // settles it as needed. A literal a success violated is tested
            // on (at random) after that state succeeded, until `S` drops it
            // or failures outnumber what the noise tolerance explains.
            let mut only = Bits::zeros(2 * n);
            only.set(l, true);
            let strong = self.conjunction_state(&kept, &only, all.clone());
            let strong_failed = self.seen.contains(&(strong.clone(), false));
            let strong_succeeded = self.seen.contains(&(strong, true));
            let settled = strong_failed
                || (contradicted > 0 && strong_succeeded && alone[l] >= 2 + 2 * contradicted);
            if contradicted > 0 && !settled && strong_succeeded {
                let violates = |w: &&State| if l < n { !w.get(l) } else { w.get(l - n) };
                if let Some(w) = self.successes.iter().find(violates) {
                    return Some(ConjunctionTest::Variant(w.clone()));
                }
            }
            if settled {
                needed.set(l, true);
            } else {
                open.set(l, true);
            }
        }
        // A failure no needed literal explains, narrowed to what is open:
        // the smallest is halved (one literal: tested alone).
        let unexplained = self
            .violations
            .keys()
            .filter(|v| !v.intersects(&needed))
            .map(|v| v.and(&open))
            .filter(|v| v.any())
            .min_by_key(|v| v.count());
        match unexplained {
            Some(v) => Some(ConjunctionTest::Group {
                group: first_half(&v),
                kept,
            }),
            None if open.any() => Some(ConjunctionTest::Group { group: open, kept }),
            None => None,
        }
    }

    /// The variables to set alone next, for a disjunction: among those
    /// never true in a failure (any could be a disjunct, seen in a success
    /// or not).
    fn disjunction_group(&self) -> Option<Bits> {
        let mut possible = Bits::zeros(self.n);
        for v in 0..self.n {
            if self.fail_true(v) == 0 && !self.effect_vars.get(v) {
                possible.set(v, true);
            }
        }
        let mut proven = Bits::zeros(self.n);
        for s in &self.successes {
            let c = possible.and(s);
            if c.count() == 1 {
                proven = proven.or(&c);
            }
        }
        let open = possible.and_not(&proven);
        let unexplained = self
            .successes
            .iter()
            .map(|s| possible.and(s))
            .filter(|c| !c.intersects(&proven) && c.count() >= 2)
            .min_by_key(|c| c.count());
        match unexplained {
            Some(c) => Some(first_half(&c)),
            None if open.any() => Some(open),
            None => None,
        }
    }
}

/// What a conjunction experiment tests next.
pub(super) enum ConjunctionTest {
    /// Violate `group` (literals, `2n` bits), keep the other literals of
    /// `kept`.
    Group { group: Bits, kept: Bits },
    /// A variant of this success state.
    Variant(State),
}

/// Every variable true or false with probability 1/2.
fn random_state(n: usize, rng: &mut Rng64) -> State {
    use rand::Rng;
    let mut x = Bits::zeros(n);
    for v in 0..n {
        if rng.gen_bool(0.5) {
            x.set(v, true);
        }
    }
    x
}

/// The lower half of `set`'s members (at least one).
fn first_half(set: &Bits) -> Bits {
    let members: Vec<usize> = set.ones_iter().collect();
    let take = (members.len() / 2).max(1);
    Bits::from_indices(set.len(), members[..take].iter().copied())
}
