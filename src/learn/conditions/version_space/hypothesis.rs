//! What a primitive skill's version space answers: the condition to plan
//! with, where it is known to fail, the hypothesis and summary reported,
//! where executing the skill would teach something (the probe's test),
//! the specific boundary as a cube, and whether the states seen settle it.
//!
//! What it must never do: change the learner's state (every function here
//! reads it; the probe's hint of which failure a state was last inside is
//! a cache that changes no answer), look at the domain's true `pre`, or iterate a hash container
//! (the samples are lookups only).

use super::frequency::state_hash;
use super::{Mode, VersionSpaceSkill};
use crate::ir::{Bits, Condition, Cube, State};
use crate::library::{Certainty, ConditionSummary};
use std::collections::BTreeSet;

impl VersionSpaceSkill {
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// The condition to plan with from `s`: the conjunction `G`, or the
    /// disjunct closest to `s` (one variable; the best supported on ties).
    pub fn condition(&self, s: &State) -> Cube {
        if self.successes.is_empty() {
            return Cube::empty(self.n);
        }
        match self.mode {
            Mode::Conjunction => self.conj.clone(),
            Mode::Disjunction => {
                let pick = self
                    .disj
                    .ones_iter()
                    .max_by_key(|&v| (s.get(v), self.succ_true(v), std::cmp::Reverse(v)));
                match pick {
                    Some(v) => Cube::from_literals(self.n, [(v, true)]),
                    None => Cube::empty(self.n),
                }
            }
        }
    }

    /// Whether the hypothesis is violated in `s` (with no success yet:
    /// whether `s` itself is a recorded failure).
    pub fn fails_in(&self, s: &State) -> bool {
        if s.len() != self.n {
            return false;
        }
        if self.successes.is_empty() {
            // The search asks this of every primitive in every state it
            // expands: a state with a variable no failure had is none of
            // them, found without the ordered lookup (whose comparisons
            // were a third of a learning run at 1,000 variables).
            return s.is_subset(&self.failure_union)
                && self.seen_hashes.contains(&state_hash(s))
                && self.failure_set.contains(s);
        }
        match self.mode {
            Mode::Conjunction => !self.conj_words.holds(s),
            // Optimistic: any variable not refuted by failures may do.
            Mode::Disjunction => !self.disj_candidates.intersects(s),
        }
    }

    pub fn is_ready(&self) -> bool {
        !self.successes.is_empty()
    }

    /// The current hypothesis as a condition; `None` with no samples.
    pub fn hypothesis(&self) -> Option<Condition> {
        if self.seen.is_empty() {
            return None;
        }
        if self.successes.is_empty() {
            return Some(Condition::always(self.n));
        }
        Some(match self.mode {
            Mode::Conjunction => Condition::from_cube(self.conj.clone()),
            Mode::Disjunction => Condition {
                cubes: self
                    .disj
                    .ones_iter()
                    .map(|v| Cube::from_literals(self.n, [(v, true)]))
                    .collect(),
            },
        })
    }

    /// Everything [`Self::hypothesis`] is made from, to tell whether an
    /// observation changed it (the search keeps its estimate's view of
    /// every primitive while no summary changes).
    pub(super) fn summary_key(&self) -> (bool, bool, Mode, Cube, Bits) {
        (
            self.seen.is_empty(),
            self.successes.is_empty(),
            self.mode,
            self.conj.clone(),
            self.disj.clone(),
        )
    }

    pub fn summary(&self) -> ConditionSummary {
        ConditionSummary {
            condition: self.hypothesis(),
            samples: self.seen.len(),
            successes: self.successes.len(),
            ready: self.is_ready(),
        }
    }

    /// Whether executing the skill in `s` would teach the learner something:
    /// the most general hypothesis it plans with (`G`) says it may succeed
    /// and the most specific one (`S`) does not say it will, so either
    /// outcome moves a boundary (a success shrinks `S`, a failure grows
    /// `G`). A skill never seen succeed is unknown everywhere; a state
    /// already seen for the skill, or where its effect holds, teaches
    /// nothing.
    ///
    /// Every probe asks this of every primitive, so the cheap tests come
    /// first and the lookup of `s` among the samples last (issue #21).
    pub fn uncertain(&self, s: &State) -> bool {
        self.uncertain_hashed(s, state_hash(s))
    }

    /// [`Self::uncertain`], given `s`'s [`state_hash`] (a probe hashes the
    /// state once for every primitive).
    pub(super) fn uncertain_hashed(&self, s: &State, hash: u64) -> bool {
        if s.len() != self.n || self.effect_words.holds_in(s) {
            return false;
        }
        let open = if self.successes.is_empty() {
            // Preconditions are mostly positive: a state whose true
            // variables all were true in a recorded failure most likely
            // fails too.
            !self.inside_a_failure(s)
        } else {
            match self.mode {
                Mode::Conjunction => {
                    // G holds and S does not.
                    self.conj_words.holds(s)
                        && (!self.s_pos.is_subset(s) || self.s_neg.intersects(s))
                }
                Mode::Disjunction => self.disj_candidates.intersects(s) && !self.disj.intersects(s),
            }
        };
        open && !(self.seen_hashes.contains(&hash) && self.was_sampled(s))
    }

    fn was_sampled(&self, s: &State) -> bool {
        let mut key = (s.clone(), true);
        self.seen.contains(&key) || {
            key.1 = false;
            self.seen.contains(&key)
        }
    }

    /// Whether every variable true in `s` was true in one recorded
    /// failure (only asked while no success is recorded).
    fn inside_a_failure(&self, s: &State) -> bool {
        if !s.is_subset(&self.failure_union) {
            return false;
        }
        let hint = self.inside_hint.get() as usize;
        if self
            .maximal_failures
            .get(hint)
            .is_some_and(|f| s.is_subset(f))
        {
            return true;
        }
        match self.maximal_failures.iter().position(|f| s.is_subset(f)) {
            Some(i) => {
                self.inside_hint.set(i as u32);
                true
            }
            None => false,
        }
    }

    /// `S` as a cube, while the learner plans with a conjunction and has
    /// seen a success: under the conjunction hypothesis the true condition
    /// lies inside it.
    pub fn specific(&self) -> Option<Cube> {
        if self.successes.is_empty() || self.mode != Mode::Conjunction {
            return None;
        }
        Some(Cube::from_literals(
            self.n,
            self.s_pos
                .ones_iter()
                .map(|v| (v, true))
                .chain(self.s_neg.ones_iter().map(|v| (v, false))),
        ))
    }

    /// Whether the condition is settled by the states seen (`visited`:
    /// every state any step was executed in), and the candidates when not.
    ///
    /// A conjunction is settled when no visited state (where the effect
    /// did not already hold) tells `G` from `S`: in every one where `G`
    /// holds, `S` does too, so executing the skill anywhere the agent has
    /// been would confirm what it believes. Otherwise the candidates run
    /// from `G` to `G` with every literal of `S` some visited state could
    /// test (not the whole of `S`, whose literals no state seen varies are
    /// not identifiable and would only add noise to the report). A skill
    /// never seen succeed, or one planned with a disjunction, is never
    /// settled.
    pub fn certainty(&self, visited: &BTreeSet<State>) -> Certainty {
        let unsettled = |candidates| Certainty {
            settled: false,
            candidates,
        };
        if self.successes.is_empty() {
            return unsettled(Vec::new());
        }
        if self.mode == Mode::Disjunction {
            let conj = Condition::from_cube(self.conj.clone());
            let disj = self
                .hypothesis()
                .unwrap_or_else(|| Condition::always(self.n));
            return unsettled(vec![disj, conj]);
        }
        let mut testable_pos = Bits::zeros(self.n);
        let mut testable_neg = Bits::zeros(self.n);
        for s in visited {
            if s.len() != self.n || self.effect.holds_in(s) || !self.conj.holds(s) {
                continue;
            }
            testable_pos.or_assign(&self.s_pos.and_not(s));
            testable_neg.or_assign(&self.s_neg.and(s));
        }
        if testable_pos.none() && testable_neg.none() {
            return Certainty::settled();
        }
        let specific = Cube::from_literals(
            self.n,
            self.conj
                .literals()
                .chain(testable_pos.ones_iter().map(|v| (v, true)))
                .chain(testable_neg.ones_iter().map(|v| (v, false))),
        );
        unsettled(vec![
            Condition::from_cube(self.conj.clone()),
            Condition::from_cube(specific),
        ])
    }

    /// Failures that no conjunction within `S` explains.
    pub fn unexplained(&self) -> usize {
        self.unexplained
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Frequency, VersionSpaceSkill};
    use crate::ir::{Bits, Condition, Cube, Effect, State};
    use std::collections::BTreeSet;

    #[test]
    fn uncertain_where_general_and_specific_boundaries_disagree() {
        // Skill 3 sets x3; it succeeded in {x0, x1, x2} and failed in
        // {x1, x2}: G = x0, S = x0 & x1 & x2 (and the absent x4, x5).
        let n = 6;
        let effect = Effect::from_literals(n, [(3, true)]);
        let mut k = VersionSpaceSkill::new(n, &effect, 0.0);
        let st = |v: &[usize]| Bits::from_indices(n, v.iter().copied());
        assert!(k.uncertain(&st(&[])), "never seen: unknown everywhere");
        let mut freq = Frequency::new(n);
        k.observe(&st(&[1, 2]), false, &freq);
        assert!(!k.uncertain(&st(&[1])), "inside a recorded failure");
        assert!(k.uncertain(&st(&[0])), "not inside a failure");
        freq.add(&st(&[0, 1, 2]));
        k.observe(&st(&[0, 1, 2]), true, &freq);
        assert!(k.uncertain(&st(&[0])), "G holds, S does not");
        assert!(k.uncertain(&st(&[0, 1, 2, 4])), "S needs !x4");
        assert!(!k.uncertain(&st(&[1, 2, 5])), "G does not hold");
        assert!(!k.uncertain(&st(&[0, 1, 2])), "already seen");
        assert!(!k.uncertain(&st(&[0, 3])), "the effect already holds");
        // A success in {x0} shrinks S to G: nothing is left to learn there.
        k.observe(&st(&[0]), true, &freq);
        assert!(!k.uncertain(&st(&[0, 2])));
    }

    #[test]
    fn before_a_success_uncertain_is_outside_every_failure_and_unseen() {
        // The probe's shortcuts (maximal failures, their union, the hash
        // of the samples) against the definition, in every state of six
        // variables, after failures that hold one another and some that
        // do not.
        let n = 6;
        let effect = Effect::from_literals(n, [(5, true)]);
        let mut k = VersionSpaceSkill::new(n, &effect, 0.0);
        let st = |v: &[usize]| Bits::from_indices(n, v.iter().copied());
        let freq = Frequency::new(n);
        let failures = [&[0][..], &[0, 1], &[2], &[0, 1, 3], &[2, 4], &[1, 4]];
        for f in failures {
            k.observe(&st(f), false, &freq);
            for bits in 0u32..(1 << n) {
                let s = st(&(0..n).filter(|&v| bits >> v & 1 == 1).collect::<Vec<_>>());
                let want = !s.get(5)
                    && !k.failures.iter().any(|f| s.is_subset(f))
                    && !k.seen.contains(&(s.clone(), false));
                assert_eq!(k.uncertain(&s), want, "{f:?} {s:?}");
            }
        }
        assert_eq!(k.maximal_failures.len(), 3, "{{0,1,3}}, {{2,4}}, {{1,4}}");
    }

    #[test]
    fn settled_when_no_state_seen_tells_the_candidates_apart() {
        let n = 4;
        let effect = Effect::from_literals(n, [(3, true)]);
        let mut k = VersionSpaceSkill::new(n, &effect, 0.0);
        let st = |v: &[usize]| Bits::from_indices(n, v.iter().copied());
        let freq = Frequency::new(n);
        assert!(!k.certainty(&BTreeSet::new()).settled, "nothing known");
        k.observe(&st(&[0, 1]), true, &freq);
        k.observe(&st(&[1]), false, &freq);
        // G = x0, S = x0 & x1 & !x2.
        let mut visited: BTreeSet<State> = [st(&[0, 1]), st(&[1])].into();
        assert!(k.certainty(&visited).settled);
        // A state seen where x0 holds and x1 does not: `x0` and
        // `x0 & x1` differ there.
        visited.insert(st(&[0]));
        let c = k.certainty(&visited);
        assert!(!c.settled);
        let cube =
            |l: &[(usize, bool)]| Condition::from_cube(Cube::from_literals(n, l.iter().copied()));
        assert_eq!(
            c.candidates,
            vec![cube(&[(0, true)]), cube(&[(0, true), (1, true)])]
        );
        // States where the effect already holds do not count.
        let mut v2: BTreeSet<State> = [st(&[0, 1])].into();
        v2.insert(st(&[0, 3]));
        assert!(k.certainty(&v2).settled);
    }
}
