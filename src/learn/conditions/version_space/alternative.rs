//! The second term of a condition `G | (G without l) & d`: what a success
//! where `G` fails by one strongly supported literal `l` means.
//!
//! A success in a state where every literal of `G` but `l` held says one
//! of two things. Either `l` is not needed (a conjunction learner drops it
//! from `S`, and `G` with it), or it has an alternative: the truth is
//! `C & (l | d)` (garden's `planted & (… | hose_on)`, kitchen's
//! `toast_bread`). Dropping `l` is right only when no failure says
//! otherwise. When failures where the rest of `G` held and `l` failed
//! already support `l` beyond what a flaky skill's failure rate explains
//! (it is in `core`), dropping it makes those failures unexplained. Then
//! they read as the skill's own failure rate, `G` is pruned to `C`, and
//! the agent plans the skill wherever `C` holds; or a single variable that
//! happened to hold in every success becomes a disjunction. The
//! widened-disjunct probe asks exactly such states, so it made this
//! collapse frequent. Symmetric to how a failure `S` does not explain is
//! only noise up to the rate noise explains, a success is taken as
//! erasing a literal of `S` only when the failures do not support that
//! literal.
//!
//! So the success is kept aside as evidence for an alternative term: `G`
//! without `l`, with a smallest set `d` of variables true in every such
//! success such that no failure where the rest of `G` held had all of them
//! (one variable mostly; garden's `holding_can & can_full` needs two). The
//! condition planned with is `G` or that term, whichever holds. A failure
//! that refutes every candidate `d`, or `G` changing so that `l` is no
//! longer a strongly supported literal of it, returns the successes to
//! `S` as ordinary ones.
//!
//! What it must never do: look at the domain's true `pre`, use randomness
//! or iterate a hash container; or keep a success aside that no
//! `d` explains.

use super::frequency::Frequency;
use super::{min_hitting_set, Mode, VersionSpaceSkill, POSITIVE_COST};
use crate::ir::{Bits, Cube, State};

/// The successes kept aside for one literal of `G` and the variables that
/// stand in for it there.
#[derive(Debug, Clone)]
pub(super) struct Alternative {
    /// The literal of `G` that failed in every success here.
    pub lit: (usize, bool),
    pub successes: Vec<State>,
    /// The variables planned with instead of `lit` (`D`).
    pub disjunct: Bits,
}

impl VersionSpaceSkill {
    /// The variables that stand in for literal `i` of `G` given the
    /// successes `ss` (each must fail `G` at `i` only): a smallest set `D`
    /// of variables true in all of them (not effect variables, not the
    /// literal's own) such that every failure where the rest of `G` held
    /// lacks one of `D` — the second term's own specific and general
    /// boundaries. `None` when no such set exists, or when one made of
    /// literals of `S` does (then a single conjunction explains every
    /// success and `l` merely co-occurred).
    fn disjunct_for(&self, i: usize, lit: (usize, bool), ss: &[&State]) -> Option<Bits> {
        if self.mode != Mode::Conjunction
            || self.widened_for != self.conj
            || i >= self.refuted_with.len()
            || !self.core.literals().any(|l| l == lit)
        {
            return None;
        }
        let mut cand = Bits::ones(self.n);
        for s in ss {
            if self.conj_words.distance(s) != 1 || s.get(lit.0) == lit.1 {
                return None;
            }
            cand.and_assign(s);
        }
        cand.and_not_assign(&self.effect_vars);
        cand.set(lit.0, false);
        let lits: Vec<(usize, bool)> = self.conj.literals().collect();
        let rest_held = |f: &State| {
            lits.iter()
                .enumerate()
                .all(|(j, &(w, x))| j == i || f.get(w) == x)
        };
        let sets: Vec<Bits> = self
            .failures
            .iter()
            .filter(|f| rest_held(f))
            .map(|f| cand.and_not(f))
            .collect();
        if sets.is_empty() || sets.iter().any(|d| d.none()) {
            return None;
        }
        let within_s = cand.and(&self.s_pos);
        if sets.iter().all(|d| d.intersects(&within_s)) {
            return None;
        }
        let fail_true = |v: usize| self.fail_true(v);
        let d = min_hitting_set(&sets, self.n, &|_| POSITIVE_COST, &fail_true);
        d.any().then_some(d)
    }

    /// For the report: a smallest set `D` of variables true in `s` (not
    /// effect variables, not literal `i`'s own) such that no failure where
    /// the rest of `G` (`lits`) held had all of `D`; `None` if none is.
    pub(super) fn widened_set(&self, s: &State, i: usize, lits: &[(usize, bool)]) -> Option<Bits> {
        let mut own = s.and_not(&self.effect_vars);
        own.set(lits[i].0, false);
        let sets: Vec<Bits> = self
            .failures
            .iter()
            .filter(|f| {
                lits.iter()
                    .enumerate()
                    .all(|(j, &(w, x))| j == i || f.get(w) == x)
            })
            .map(|f| own.and_not(f))
            .collect();
        if sets.is_empty() || sets.iter().any(|d| d.none()) {
            return None;
        }
        let fail_true = |v: usize| self.fail_true(v);
        let d = min_hitting_set(&sets, self.n, &|_| POSITIVE_COST, &fail_true);
        d.any().then_some(d)
    }

    /// Whether success `s` is kept aside as evidence for an alternative
    /// term (then `S` and `G` do not move).
    pub(super) fn take_as_alternative(&mut self, s: &State) -> bool {
        if self.successes.is_empty() || self.conj_words.distance(s) != 1 {
            return false;
        }
        let lits: Vec<(usize, bool)> = self.conj.literals().collect();
        // With `G` one literal the second term is a disjunction on its
        // own, which `Mode::Disjunction` already learns (the reference
        // random domain's "any parent"): only a conjunction `C` left
        // beside `l` needs the term.
        if lits.len() < 2 {
            return false;
        }
        let Some(i) = lits.iter().position(|&(v, x)| s.get(v) != x) else {
            return false;
        };
        let lit = lits[i];
        if self.alternative.as_ref().is_some_and(|a| a.lit != lit) {
            return false;
        }
        let mut ss: Vec<&State> = self
            .alternative
            .as_ref()
            .map_or_else(Vec::new, |a| a.successes.iter().collect());
        ss.push(s);
        let Some(d) = self.disjunct_for(i, lit, &ss) else {
            return false;
        };
        let alt = self.alternative.get_or_insert_with(|| Alternative {
            lit,
            successes: Vec::new(),
            disjunct: Bits::zeros(0),
        });
        alt.successes.push(s.clone());
        alt.disjunct = d;
        true
    }

    /// After `G` moved: the alternative term for its literal again, or its
    /// successes back to `S` when no candidate explains them any more.
    pub(super) fn refresh_alternative(&mut self, frequency: &Frequency) {
        let Some(alt) = self.alternative.as_ref() else {
            return;
        };
        let lit = alt.lit;
        let i = self.conj.literals().position(|l| l == lit);
        let ss: Vec<&State> = alt.successes.iter().collect();
        let d = i.and_then(|i| self.disjunct_for(i, lit, &ss));
        match d {
            Some(d) => {
                if let Some(a) = self.alternative.as_mut() {
                    a.disjunct = d;
                }
            }
            None => self.return_alternative(frequency),
        }
    }

    /// The kept-aside successes become ordinary ones; every boundary is
    /// recomputed.
    fn return_alternative(&mut self, frequency: &Frequency) {
        let Some(alt) = self.alternative.take() else {
            return;
        };
        for s in alt.successes {
            self.count_success(&s);
            self.successes.push(s);
        }
        self.recompute(frequency);
    }

    /// The alternative term as a cube: `G` without its literal, and the
    /// disjunct.
    pub(super) fn alternative_cube(&self) -> Option<Cube> {
        if self.mode != Mode::Conjunction {
            return None;
        }
        let Some(alt) = self.alternative.as_ref() else {
            return self.pair_term.clone();
        };
        // Successes outside `G` are label noise up to what the noise rate
        // explains (as for `S`): the term counts only beyond that.
        let all = self.successes.len() + alt.successes.len();
        if alt.successes.len() <= super::tolerated(all, self.noise) {
            return None;
        }
        Some(Cube::from_literals(
            self.n,
            self.conj
                .literals()
                .filter(|&l| l != alt.lit)
                .chain(alt.disjunct.ones_iter().map(|v| (v, true))),
        ))
    }

    /// Whether the alternative term holds in `s`.
    pub(super) fn alternative_holds(&self, s: &State) -> bool {
        self.alternative_cube().is_some_and(|c| c.holds(s))
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Frequency, Mode, VersionSpaceSkill};
    use crate::ir::{Bits, Condition, Cube, Effect};

    #[test]
    fn a_success_by_the_other_disjunct_keeps_the_supported_literal() {
        // pre x0 & (x1 | x2), effect x5. The failures support x1 (the rest
        // of `G = x0 & x1` held in them); then the skill succeeds with x2
        // instead of x1. Dropping x1 from `S` (the old rule) left those
        // failures unexplained: read as a flaky skill's failure rate, they
        // pruned `G` to `none` (measured: 2 unexplained, condition `none`).
        let n = 6;
        let effect = Effect::from_literals(n, [(5, true)]);
        let mut k = VersionSpaceSkill::new(n, &effect, 0.002);
        let st = |v: &[usize]| Bits::from_indices(n, v.iter().copied());
        let freq = Frequency::new(n);
        k.observe(&st(&[0, 1]), true, &freq);
        k.observe(&st(&[0, 1, 3]), true, &freq);
        k.observe(&st(&[1]), false, &freq);
        k.observe(&st(&[0]), false, &freq);
        k.observe(&st(&[0, 3]), false, &freq);
        let cube = |l: &[(usize, bool)]| Cube::from_literals(n, l.iter().copied());
        assert_eq!(
            k.hypothesis(),
            Some(Condition::from_cube(cube(&[(0, true), (1, true)])))
        );
        k.observe(&st(&[0, 2]), true, &freq);
        assert_eq!(k.mode(), Mode::Conjunction);
        assert_eq!(k.unexplained(), 0, "the failures stay explained");
        assert!(
            k.specific().is_some_and(|s| s.value_of(1) == Some(true)),
            "S keeps x1"
        );
        assert_eq!(
            k.hypothesis(),
            Some(Condition {
                cubes: vec![cube(&[(0, true), (1, true)]), cube(&[(0, true), (2, true)])]
            })
        );
        assert_eq!(k.condition(&st(&[0, 2, 4])), cube(&[(0, true), (2, true)]));
        assert_eq!(k.condition(&st(&[0])), cube(&[(0, true), (1, true)]));
        assert!(k.fails_in(&st(&[1, 2])) && k.fails_in(&st(&[0, 3])));
        assert!(!k.fails_in(&st(&[0, 2, 3])));
        // A failure with x0 and x2 refutes the disjunct: the success is an
        // ordinary one again, and `S` loses x1.
        k.observe(&st(&[0, 2, 4]), false, &freq);
        assert!(k.alternative.is_none());
        assert!(k.specific().is_some_and(|s| s.value_of(1).is_none()));
    }

    #[test]
    fn a_success_a_literal_of_s_explains_is_ordinary() {
        // pre x0 & x2; x1 held in the first successes and the failure
        // without it put it in `G`. A success without x1 has x2, true in
        // every success: `x0 & x2` explains them all, so x1 leaves `S`.
        let n = 6;
        let effect = Effect::from_literals(n, [(5, true)]);
        let mut k = VersionSpaceSkill::new(n, &effect, 0.002);
        let st = |v: &[usize]| Bits::from_indices(n, v.iter().copied());
        let freq = Frequency::new(n);
        k.observe(&st(&[0, 1, 2]), true, &freq);
        k.observe(&st(&[0, 1, 2, 3]), true, &freq);
        k.observe(&st(&[1, 2]), false, &freq);
        k.observe(&st(&[0, 4]), false, &freq);
        k.observe(&st(&[0, 2, 4]), true, &freq);
        assert!(k.alternative.is_none());
        assert!(k.specific().is_some_and(|s| s.value_of(1).is_none()));
        let c = k.hypothesis().expect("a hypothesis");
        assert_eq!(c.cubes.len(), 1);
        assert!(c.cubes[0].value_of(1).is_none());
    }

    #[test]
    fn a_state_only_a_pair_of_variables_explains_is_not_settled() {
        // pre x0 & (x1 | x2 & x3): each of x2 and x3 alone is refuted by a
        // failure where x0 held, so no single variable widens `G = x0 & x1`
        // in `{x0, x2, x3}`, but the pair does: not settled, and offered.
        let n = 6;
        let effect = Effect::from_literals(n, [(5, true)]);
        let mut k = VersionSpaceSkill::new(n, &effect, 0.002);
        let st = |v: &[usize]| Bits::from_indices(n, v.iter().copied());
        let freq = Frequency::new(n);
        k.observe(&st(&[0, 1]), true, &freq);
        k.observe(&st(&[0, 1, 4]), true, &freq);
        for f in [&[1][..], &[0], &[0, 2], &[0, 3]] {
            k.observe(&st(f), false, &freq);
        }
        let cube = |l: &[(usize, bool)]| Cube::from_literals(n, l.iter().copied());
        assert_eq!(
            k.hypothesis(),
            Some(Condition::from_cube(cube(&[(0, true), (1, true)])))
        );
        let seen: std::collections::BTreeSet<_> = [st(&[0, 1]), st(&[0, 2]), st(&[0, 3])].into();
        assert!(k.certainty_with(&seen, true, true).settled);
        let mut more = seen.clone();
        more.insert(st(&[0, 2, 3]));
        let c = k.certainty_with(&more, true, true);
        assert!(!c.settled);
        let pair = cube(&[(0, true), (2, true), (3, true)]);
        assert!(
            c.candidates.iter().any(|d| d.cubes.contains(&pair)),
            "{:?}",
            c.candidates
        );
    }
}
