//! What a primitive skill's version space answers: the condition to plan
//! with, where it is known to fail, the hypothesis and summary reported,
//! where executing the skill would teach something (the probe's test),
//! the specific boundary as a cube, and whether the states seen settle it.
//!
//! What it must never do: change the learner's state (every function here
//! reads it; the probe's hint of which failure a state was last inside is
//! a cache that changes no answer), look at the domain's true `pre`, or iterate a hash container
//! (the samples are lookups only).

use super::frequency::{literal_set, state_hash};
use super::{Mode, VersionSpaceSkill};
use crate::ir::{Bits, Condition, Cube, State};
use crate::library::{Certainty, ConditionSummary};
use std::collections::BTreeSet;

/// The failures where all of `S` held that [`VersionSpaceSkill::best_pair`]
/// reads (the first ones), and the candidate pairs it weighs at most: it
/// runs after each such failure, so its cost stays bounded whatever the
/// domain's size.
const PAIR_FAILURES: usize = 64;
const PAIR_CANDIDATES: usize = 256;

impl VersionSpaceSkill {
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// The condition to plan with from `s`: the conjunction `G` (its
    /// alternative term where only that holds), or the disjunct closest
    /// to `s` (one variable; the best supported on ties).
    pub fn condition(&self, s: &State) -> Cube {
        if self.successes.is_empty() {
            return Cube::empty(self.n);
        }
        match self.mode {
            Mode::Conjunction => match self.alternative_cube() {
                Some(alt) if !self.conj_words.holds(s) && alt.holds(s) => alt,
                _ => self.conj.clone(),
            },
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

    /// Whether the hypothesis is violated in `s`. With no success yet:
    /// whether `s` itself is a recorded failure, or where the belief grows
    /// (`grow`): whether the condition grown from the largest failure does
    /// not hold there, or every variable true in `s` was true in one
    /// recorded failure (preconditions are mostly positive: see
    /// [`Self::set_achieved`]).
    pub fn fails_in(&self, s: &State) -> bool {
        if s.len() != self.n {
            return false;
        }
        if self.successes.is_empty() {
            // The search asks this of every primitive in every state it
            // expands: the words of the grown condition first, then the
            // union of the failures (a state with a variable no failure
            // had is inside none of them).
            if !self.grown.is_empty() {
                return !self.grown_words.holds(s);
            }
            if self.grow {
                return self.inside_a_failure(s);
            }
            // A state with a variable no failure had is none of them,
            // found without the ordered lookup (whose comparisons were a
            // third of a learning run at 1,000 variables).
            return s.is_subset(&self.failure_union)
                && self.seen_hashes.contains(&state_hash(s))
                && self.failure_set.contains(s);
        }
        match self.mode {
            Mode::Conjunction => !self.conj_words.holds(s) && !self.alternative_holds(s),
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
            Mode::Conjunction => match self.alternative_cube() {
                Some(alt) => Condition {
                    cubes: vec![self.conj.clone(), alt],
                },
                None => Condition::from_cube(self.conj.clone()),
            },
            Mode::Disjunction => Condition {
                cubes: self
                    .disj
                    .ones_iter()
                    .map(|v| Cube::from_literals(self.n, [(v, true)]))
                    .collect(),
            },
        })
    }

    /// The condition the planner's estimate pursues: the hypothesis, or
    /// before the first success the condition grown from the largest
    /// failure ([`Self::set_achieved`]) once there is one.
    pub fn planning_condition(&self) -> Option<Condition> {
        if self.successes.is_empty() && !self.grown.is_empty() {
            return Some(Condition::from_cube(self.grown.clone()));
        }
        self.hypothesis()
    }

    /// Everything [`Self::hypothesis`] is made from, to tell whether an
    /// observation changed it (the search keeps its estimate's view of
    /// every primitive while no summary changes).
    pub(super) fn summary_key(&self) -> (bool, bool, Mode, Cube, Bits, Option<Cube>, Cube) {
        (
            self.seen.is_empty(),
            self.successes.is_empty(),
            self.mode,
            self.conj.clone(),
            self.disj.clone(),
            self.alternative_cube(),
            self.grown.clone(),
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
        self.openness(s, hash) > 0
    }

    /// 0: executing the skill in `s` teaches nothing; 1: it would (see
    /// [`Self::uncertain`]); 2: it would, and `s` is where `G` fails but
    /// another plausible conjunction holds — a state the agent's own
    /// plans rarely reach (it plans with `G`). The probe takes both kinds
    /// alike (`model.rs::probe` says why).
    pub(super) fn openness(&self, s: &State, hash: u64) -> u8 {
        self.openness_in(s, hash, true)
    }

    /// [`Self::openness`]; `maybe_sampled` false: no skill has been
    /// executed in `s` (the model's frequency has never seen it), so `s`
    /// is not looked up among this skill's samples.
    pub(super) fn openness_in(&self, s: &State, hash: u64, maybe_sampled: bool) -> u8 {
        if s.len() != self.n || self.effect_words.holds_in(s) {
            return 0;
        }
        let mut rare = false;
        let open = if self.successes.is_empty() {
            // Preconditions are mostly positive: a state whose true
            // variables all were true in a recorded failure most likely
            // fails too.
            !self.inside_a_failure(s)
        } else {
            match self.mode {
                Mode::Conjunction => {
                    // S does not hold and some plausible conjunction does
                    // (G, another hitting set, or G without a weak literal),
                    // or G with one literal widened to a disjunction does,
                    // or (exact labels) S holds but a disjunction of two
                    // variables the successes could stand for does not.
                    let specific = self.specific_holds(s);
                    (!specific
                        && (self.conj_words.holds(s) || {
                            rare = self.plausible_at(s);
                            rare
                        }))
                        || {
                            rare = self.widening_at(s);
                            rare
                        }
                        || (specific && self.uncovered_pair(s).is_some())
                }
                Mode::Disjunction => self.disj_candidates.intersects(s) && !self.disj.intersects(s),
            }
        };
        if !open || (maybe_sampled && self.seen_hashes.contains(&hash) && self.was_sampled(s)) {
            0
        } else if rare {
            2
        } else {
            1
        }
    }

    /// Whether `G` fails in `s` by one literal `l` only and a variable
    /// true in `s` was never true in a failure where the rest of `G` held:
    /// `G` with `l` widened to `l | v` holds there and explains every
    /// sample (`refuted_with`). On whole words.
    fn widening_at(&self, s: &State) -> bool {
        if self.refuted_with.is_empty() || self.conj_words.distance(s) != 1 {
            return false;
        }
        let Some(i) = self.conj.literals().position(|(v, x)| s.get(v) != x) else {
            return false;
        };
        let (l, _) = self.conj.literals().nth(i).unwrap_or((0, true));
        let refuted = &self.refuted_with[i];
        (0..s.len().div_ceil(64)).any(|w| {
            let mut x = s.word(w) & !refuted.word(w) & !self.effect_vars.word(w);
            if l / 64 == w {
                x &= !(1u64 << (l % 64));
            }
            x != 0
        })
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

    /// With exact labels (no label-noise tolerance): two variables `v`,
    /// `w`, both false in `s`, such that every success so far had `v` or
    /// `w` true, where `G` holds in `s`. `G & (v | w)` then explains every
    /// sample as well as `G` and fails in `s`: a disjunction whose terms
    /// each dropped out of `S` (lab's `heat_tube`, `spun & (burner_on |
    /// hotplate_on)`, learned `spun` when no step ran with neither) is
    /// not settled until the skill runs in such a state. Two variables at
    /// most: the conditions people write, and a cover by many incidental
    /// variables explains nothing. With a tolerance, `S` keeps a literal
    /// few successes contradict, and the boundaries judge that instead.
    pub(super) fn uncovered_pair(&self, s: &State) -> Option<(usize, usize)> {
        if !self.conj_words.holds(s) {
            return None;
        }
        self.covering_pair(s)
    }

    /// Two variables false in `s` such that every success had one of them
    /// true (exact labels only; [`Self::uncovered_pair`] says why), the
    /// first such pair in variable order.
    pub(super) fn covering_pair(&self, s: &State) -> Option<(usize, usize)> {
        if self.noise > 0.0 || self.successes.len() < 2 {
            return None;
        }
        // The variables false in `s` a disjunct may be.
        let open = Bits::ones(self.n)
            .and_not(s)
            .and_not(&self.effect_vars)
            .and_not(&self.s_pos);
        let first = self.successes[0].and(&open);
        for v in first.ones_iter() {
            let mut common: Option<Bits> = None;
            for x in self.successes.iter().filter(|x| !x.get(v)) {
                let c = common.get_or_insert_with(|| open.clone());
                c.and_assign(x);
                if c.none() {
                    break;
                }
            }
            match common {
                // `v` alone covers every success: it would be in `S`.
                None => continue,
                Some(c) => {
                    if let Some(w) = c.ones_iter().next() {
                        return Some((v.min(w), v.max(w)));
                    }
                }
            }
        }
        None
    }

    /// The pair the failures where all of `S` held name: among the
    /// covering pairs of those failures ([`Self::covering_pair`], every
    /// one of them), the pair false in the most of them; ties to the pair
    /// true in fewer failures, then in variable order. One pair for every
    /// such failure, so the hitting set sees one clause (`toaster_plugged
    /// | grill_on`), not a different incidental pair per failure.
    pub(super) fn best_pair(&self) -> Option<(usize, usize)> {
        // Without a variable every success had, the condition may be a
        // disjunction of more than two (the reference random domain's
        // "any parent"), which `Mode::Disjunction` learns.
        if self.noise > 0.0 || self.successes.len() < 2 || self.s_pos.none() {
            return None;
        }
        let unexplained: Vec<&State> = self
            .failures
            .iter()
            .filter(|f| self.violates_no_literal(f))
            .take(PAIR_FAILURES)
            .collect();
        let mut pairs: BTreeSet<(usize, usize)> = BTreeSet::new();
        for f in &unexplained {
            self.covering_pairs(f, &mut pairs);
        }
        pairs.into_iter().max_by_key(|&(v, w)| {
            let named = unexplained
                .iter()
                .filter(|f| !f.get(v) && !f.get(w))
                .count();
            (
                named,
                std::cmp::Reverse(self.fail_true(v) + self.fail_true(w)),
                std::cmp::Reverse((v, w)),
            )
        })
    }

    /// Every pair [`Self::covering_pair`] could answer in `s`.
    fn covering_pairs(&self, s: &State, out: &mut BTreeSet<(usize, usize)>) {
        let open = Bits::ones(self.n)
            .and_not(s)
            .and_not(&self.effect_vars)
            .and_not(&self.s_pos);
        let first = self.successes[0].and(&open);
        for v in first.ones_iter() {
            let mut common: Option<Bits> = None;
            for x in self.successes.iter().filter(|x| !x.get(v)) {
                let c = common.get_or_insert_with(|| open.clone());
                c.and_assign(x);
                if c.none() {
                    break;
                }
            }
            if let Some(c) = common {
                for w in c.ones_iter() {
                    out.insert((v.min(w), v.max(w)));
                    if out.len() >= PAIR_CANDIDATES {
                        return;
                    }
                }
            }
        }
    }

    /// Whether every literal of `S` holds in `s`.
    fn specific_holds(&self, s: &State) -> bool {
        self.s_pos.is_subset(s) && !self.s_neg.intersects(s)
    }

    /// Whether some plausible conjunction within `S` holds in `s`: the
    /// literals of `S` true there hit every violation `core` hits.
    fn plausible_at(&self, s: &State) -> bool {
        self.plausible_among(s, self.required_words.iter().map(Vec::as_slice))
    }

    /// [`Self::plausible_at`] with the required violations `required`:
    /// `required_words` or any part of it that holds, for each violation
    /// left out, one whose literals it holds (hitting that one hits it).
    fn plausible_among<'a>(
        &self,
        s: &State,
        required: impl Iterator<Item = &'a [(u32, u64, u64)]>,
    ) -> bool {
        // `core` is within `S` and hits every required violation.
        self.core_words.holds(s) || hits_each(s, required)
    }

    /// Whether the condition is settled by the states seen (`visited`:
    /// every state any step was executed in), and the candidates when not.
    ///
    /// A conjunction is settled when no visited state (where the effect
    /// did not already hold) tells two plausible conjunctions apart: every
    /// one lies between a hitting set of the violations and `S`, so a state
    /// where `S` fails and the literals of `S` that hold still hit every
    /// required violation is one where executing the skill would teach
    /// something. That covers `G` holding there, another hitting set
    /// holding there (`pipette_in_rack` against `!holding_pipette`), and
    /// `G` without a weak literal of a flaky skill. The candidates run
    /// from `G` to `G` with every literal of `S` such a state could test,
    /// then each other hitting set such states satisfy.
    ///
    /// With `disjunctions`, a state where `G` fails and the skill was never
    /// executed also unsettles it when a variable true there was never true
    /// in a failure: `G | v` explains every sample as well (a disjunctive
    /// truth such as `light_on | safelight_on` looks like `light_on` until
    /// the skill runs with only the other), and is listed last. The report
    /// asks with it; `--advance settled` judges conjunctions only.
    /// A skill never seen succeed, or one planned with a disjunction, is
    /// never settled.
    pub fn certainty(&self, visited: &BTreeSet<State>, disjunctions: bool) -> Certainty {
        self.certainty_with(visited, disjunctions, false)
    }

    /// [`Self::certainty`], and with `skip_sampled` a state where the skill
    /// was already executed does not unsettle it: its outcome there is
    /// recorded, and executing it again would teach nothing the probe would
    /// ask for (`openness` closes such states too). `--advance settled`
    /// judges so: without it, a state where a flaky skill's failure left
    /// `G` standing kept the goal unsettled until the paper's floor, with
    /// no question the agent could ask (README, "`--advance`").
    pub fn certainty_with(
        &self,
        visited: &BTreeSet<State>,
        disjunctions: bool,
        skip_sampled: bool,
    ) -> Certainty {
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
        // Two terms from few successes just outside `G`: not settled.
        if self.alternative_cube().is_some() {
            let both = self
                .hypothesis()
                .unwrap_or_else(|| Condition::always(self.n));
            return unsettled(vec![both, Condition::from_cube(self.conj.clone())]);
        }
        let n = self.n;
        // `testable_pos`, `testable_neg` and `disjuncts` are unions over
        // the states: gathered on words (made sets after the scan).
        let words = n.div_ceil(64);
        let mut testable_pos_w = vec![0u64; words];
        let mut testable_neg_w = vec![0u64; words];
        let mut disjuncts_w = vec![0u64; words];
        let mut others: BTreeSet<Cube> = BTreeSet::new();
        let lits: Vec<(usize, bool)> = self.conj.literals().collect();
        // Per literal `l` of `G`: the variables true in a failure where
        // the rest of `G` held. `G` with `l` widened to `l | v` explains
        // every sample unless `v` is among them.
        let refuted_with: Vec<Bits> = if disjunctions {
            lits.iter()
                .map(|&(v, _)| {
                    let mut u = Bits::zeros(n);
                    for f in &self.failures {
                        if lits.iter().all(|&(w, x)| w == v || f.get(w) == x) {
                            u.or_assign(f);
                        }
                    }
                    u
                })
                .collect()
        } else {
            Vec::new()
        };
        let mut widened: BTreeSet<Cube> = BTreeSet::new();
        let mut pairs: BTreeSet<(usize, usize)> = BTreeSet::new();
        let mut ambiguous = false;
        // The variables a disjunct may be: never true in a failure, not
        // the effect's (a state adds those of them true in it).
        let never_failed = if disjunctions {
            let mut b = Bits::zeros(n);
            for v in 0..n {
                if self.fail_true(v) == 0 && !self.effect_vars.get(v) {
                    b.set(v, true);
                }
            }
            b
        } else {
            Bits::zeros(n)
        };
        // The report asks this of every primitive over every visited state
        // (at 1,000 variables more than the whole training, issue #21): the
        // tests read the words of the effect and of `G` only, and the
        // samples are looked up only where the hash says they may hold `s`.
        let (s_pos_w, s_neg_w) = (self.s_pos.words(), self.s_neg.words());
        let never_failed_w = never_failed.words();
        let sampled = |s: &State| self.seen_hashes.contains(&state_hash(s)) && self.was_sampled(s);
        let required = minimal_word_lists(&self.required_words);
        for s in visited {
            if s.len() != n || self.effect_words.holds_in(s) {
                continue;
            }
            let g = self.conj_words.holds(s);
            if !self.specific_holds(s)
                && (g || self.plausible_among(s, required.iter().copied()))
                && !(skip_sampled && sampled(s))
            {
                ambiguous = true;
                let sw = s.words();
                for (t, (&p, &x)) in testable_pos_w.iter_mut().zip(s_pos_w.iter().zip(&*sw)) {
                    *t |= p & !x;
                }
                for (t, (&q, &x)) in testable_neg_w.iter_mut().zip(s_neg_w.iter().zip(&*sw)) {
                    *t |= q & x;
                }
                if !g && others.len() < 2 {
                    others.insert(self.hitting_set_in(s));
                }
            } else if g && !sampled(s) && pairs.len() < super::DISJUNCT_CANDIDATES && {
                match self.uncovered_pair(s) {
                    Some(p) => pairs.insert(p),
                    None => false,
                }
            } {
                ambiguous = true;
            } else if disjunctions && !g && !sampled(s) {
                let sw = s.words();
                for (d, (&f, &x)) in disjuncts_w.iter_mut().zip(never_failed_w.iter().zip(&*sw)) {
                    *d |= f & x;
                }
                // Exactly one literal of `G` fails in `s` (`G` fails there);
                // a full list of widened candidates takes no more.
                if widened.len() < super::DISJUNCT_CANDIDATES && self.conj_words.distance(s) == 1 {
                    let i = lits
                        .iter()
                        .position(|&(v, x)| s.get(v) != x)
                        .unwrap_or_default();
                    let (l, _) = lits[i];
                    let open = s.and_not(&refuted_with[i]).and_not(&self.effect_vars);
                    for v in open.ones_iter().filter(|&v| v != l) {
                        if widened.len() < super::DISJUNCT_CANDIDATES {
                            let rest = lits.iter().copied().filter(|&(w, _)| w != l);
                            widened.insert(Cube::from_literals(n, rest.chain([(v, true)])));
                        }
                    }
                    // No one variable, but several together (garden's
                    // `holding_can & can_full`): `G` widened to `l | D`
                    // explains every sample when no failure where the rest
                    // of `G` held had all of `D` (the second term of
                    // `alternative.rs`).
                    if !open.ones_iter().any(|v| v != l)
                        && widened.len() < super::DISJUNCT_CANDIDATES
                    {
                        if let Some(d) = self.widened_set(s, i, &lits) {
                            let rest = lits.iter().copied().filter(|&(w, _)| w != l);
                            widened.insert(Cube::from_literals(
                                n,
                                rest.chain(d.ones_iter().map(|v| (v, true))),
                            ));
                        }
                    }
                }
            }
        }
        let as_set = |w: Vec<u64>| Bits::from_words(n, w.into_iter().enumerate());
        let mut testable_pos = as_set(testable_pos_w);
        let mut testable_neg = as_set(testable_neg_w);
        let disjuncts = as_set(disjuncts_w);
        if !ambiguous && disjuncts.none() && widened.is_empty() {
            return Certainty::settled();
        }
        let general = Condition::from_cube(self.conj.clone());
        let mut candidates = vec![general.clone()];
        // Literals of `G` itself failing in a state are no news.
        testable_pos.and_not_assign(&self.conj.values);
        testable_neg.and_not_assign(&self.conj.mask.and_not(&self.conj.values));
        if testable_pos.any() || testable_neg.any() {
            let specific = Cube::from_literals(
                n,
                self.conj
                    .literals()
                    .chain(testable_pos.ones_iter().map(|v| (v, true)))
                    .chain(testable_neg.ones_iter().map(|v| (v, false))),
            );
            candidates.push(Condition::from_cube(specific));
        }
        candidates.extend(
            others
                .into_iter()
                .filter(|c| *c != self.conj)
                .map(Condition::from_cube),
        );
        for (v, w) in pairs {
            let term = |x: usize| Cube::from_literals(n, self.conj.literals().chain([(x, true)]));
            candidates.push(Condition {
                cubes: vec![term(v), term(w)],
            });
        }
        if disjuncts.any() || !widened.is_empty() {
            let mut wider = general;
            let singles = disjuncts
                .ones_iter()
                .map(|v| Cube::from_literals(n, [(v, true)]));
            for cube in widened.into_iter().chain(singles) {
                if wider.cubes.len() > super::DISJUNCT_CANDIDATES {
                    break;
                }
                if !wider.cubes.contains(&cube) {
                    wider.cubes.push(cube);
                }
            }
            candidates.push(wider);
        }
        unsettled(candidates)
    }

    /// A smallest conjunction of the literals of `S` true in `s` that hits
    /// every required violation (a plausible condition holding in `s`).
    fn hitting_set_in(&self, s: &State) -> Cube {
        let n = self.n;
        let held = literal_set(n, &self.s_pos.and(s), &self.s_neg.and_not(s));
        let sets: Vec<Bits> = self.required.iter().map(|v| v.and(&held)).collect();
        let cost = |l: usize| {
            if l < n {
                super::POSITIVE_COST
            } else {
                super::NEGATIVE_COST
            }
        };
        let chosen = super::min_hitting_set(&sets, 2 * n, &cost, &|l| l);
        Cube::from_literals(
            n,
            chosen
                .ones_iter()
                .map(|l| if l < n { (l, true) } else { (l - n, false) }),
        )
    }

    /// Failures that no conjunction within `S` explains.
    pub fn unexplained(&self) -> usize {
        self.unexplained
    }
}

/// Whether `s` holds a literal of each violation (variable word lists,
/// as `required_words`: a violation's literal is held where it is a
/// literal of `S`, which `required_words` keeps only, true in `s`).
fn hits_each<'a>(s: &State, mut required: impl Iterator<Item = &'a [(u32, u64, u64)]>) -> bool {
    required.all(|v| {
        v.iter().any(|&(w, pos, neg)| {
            let x = s.word(w as usize);
            (pos & x) | (neg & !x) != 0
        })
    })
}

/// The lists of `lists` that hold no other one, fewest literals first
/// (the likeliest to be missed by a state, so [`hits_each`] stops early);
/// of equal ones the first. [`hits_each`] gives the same answer on them
/// as on all of `lists` in every state: the report asks it of every
/// visited state for every primitive (issue #21).
fn minimal_word_lists(lists: &[Vec<(u32, u64, u64)>]) -> Vec<&[(u32, u64, u64)]> {
    let size = |v: &[(u32, u64, u64)]| -> u32 {
        v.iter()
            .map(|&(_, p, g)| p.count_ones() + g.count_ones())
            .sum()
    };
    let mut by_size: Vec<&[(u32, u64, u64)]> = lists.iter().map(Vec::as_slice).collect();
    by_size.sort_by_cached_key(|v| size(v));
    let mut kept: Vec<&[(u32, u64, u64)]> = Vec::with_capacity(by_size.len());
    for v in by_size {
        if !kept.iter().any(|k| word_list_within(k, v)) {
            kept.push(v);
        }
    }
    kept
}

/// Whether every literal of `a` is one of `b` (both ascending variable
/// word lists with nonzero parts, as `required_words`).
fn word_list_within(a: &[(u32, u64, u64)], b: &[(u32, u64, u64)]) -> bool {
    let mut j = 0;
    a.iter().all(|&(w, p, g)| {
        while j < b.len() && b[j].0 < w {
            j += 1;
        }
        j < b.len() && b[j].0 == w && p & !b[j].1 == 0 && g & !b[j].2 == 0
    })
}

#[cfg(test)]
mod tests {
    /// The minimal violation lists answer [`super::hits_each`] as all of
    /// them do, on random lists (many nested in others, duplicates, empty
    /// ones) and random states.
    #[test]
    fn the_minimal_violations_are_hit_where_all_are() {
        use crate::ir::Bits;
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(21);
        let mut dropped = 0;
        for case in 0..400 {
            let n: usize = [5, 64, 130, 1000][case % 4];
            let words = n.div_ceil(64);
            let live = |w: usize| {
                if w == n / 64 {
                    (1u64 << (n % 64)) - 1
                } else {
                    u64::MAX
                }
            };
            let sparse = |rng: &mut rand_chacha::ChaCha8Rng| {
                let mut x = u64::MAX;
                for _ in 0..rng.gen_range(1..6) {
                    x &= rng.gen::<u64>();
                }
                x
            };
            let mut lists: Vec<Vec<(u32, u64, u64)>> = Vec::new();
            for _ in 0..rng.gen_range(0..30) {
                let list: Vec<(u32, u64, u64)> = if !lists.is_empty() && rng.gen_bool(0.5) {
                    // A superset (or a copy) of an earlier list.
                    let base = &lists[rng.gen_range(0..lists.len())];
                    base.iter()
                        .map(|&(w, p, g)| {
                            let m = live(w as usize);
                            (w, (p | sparse(&mut rng)) & m, (g | sparse(&mut rng)) & m)
                        })
                        .collect()
                } else if rng.gen_bool(0.03) {
                    Vec::new()
                } else {
                    let mut list = Vec::new();
                    for w in 0..words {
                        if rng.gen_bool(0.4) {
                            let m = live(w);
                            let e = (w as u32, sparse(&mut rng) & m, sparse(&mut rng) & m);
                            if e.1 | e.2 != 0 {
                                list.push(e);
                            }
                        }
                    }
                    list
                };
                lists.push(list);
            }
            let minimal = super::minimal_word_lists(&lists);
            dropped += lists.len() - minimal.len();
            for _ in 0..50 {
                let density = rng.gen_range(0.0..1.0);
                let s = Bits::from_indices(n, (0..n).filter(|_| rng.gen_bool(density)));
                assert_eq!(
                    super::hits_each(&s, minimal.iter().copied()),
                    super::hits_each(&s, lists.iter().map(Vec::as_slice)),
                    "case {case}"
                );
            }
        }
        assert!(dropped > 1_000, "only {dropped} lists dropped");
    }

    use super::super::{Frequency, VersionSpaceSkill};
    use crate::ir::{Bits, Condition, Cube, Effect, State};
    use std::collections::BTreeSet;

    #[test]
    fn a_pair_every_success_had_one_of_is_asked_and_then_learned() {
        // Skill 5 sets x5 and needs x0 & (x1 | x2) (lab's `heat_tube`).
        // Successes in {x0, x1, x3} and {x0, x2, x4}, no failure: with
        // exact outcomes S = x0 and G = none, and a state holding x0 would
        // settle nothing; but every success had x1 or x2, so where both are
        // false the skill is worth running, and the report lists
        // `x1 | x2` (G & (x1 | x2)).
        let n = 6;
        let effect = Effect::from_literals(n, [(5, true)]);
        let st = |v: &[usize]| Bits::from_indices(n, v.iter().copied());
        let mut freq = Frequency::new(n);
        let mut k = VersionSpaceSkill::new(n, &effect, 0.0);
        for s in [st(&[0, 1, 3]), st(&[0, 2, 4])] {
            freq.add(&s);
            k.observe(&s, true, &freq);
        }
        assert_eq!(k.uncovered_pair(&st(&[0])), Some((1, 2)));
        assert_eq!(k.uncovered_pair(&st(&[0, 3])), Some((1, 2)));
        assert_eq!(
            k.uncovered_pair(&st(&[0, 1, 3, 4])),
            None,
            "the first success's variables all hold: no pair is false here"
        );
        assert!(k.uncertain(&st(&[0])));
        let visited: BTreeSet<State> = [st(&[0, 1, 3]), st(&[0, 2, 4]), st(&[0])].into();
        let c = k.certainty(&visited, true);
        assert!(!c.settled);
        let pair = Condition {
            cubes: vec![
                Cube::from_literals(n, [(1, true)]),
                Cube::from_literals(n, [(2, true)]),
            ],
        };
        assert!(c.candidates.contains(&pair), "{:?}", c.candidates);
        // With a label-noise tolerance the pair is not asked: `S` keeps
        // what few successes contradict instead.
        let mut tolerant = VersionSpaceSkill::new(n, &effect, 0.002);
        for s in [st(&[0, 1, 3]), st(&[0, 2, 4])] {
            tolerant.observe(&s, true, &freq);
        }
        assert_eq!(tolerant.uncovered_pair(&st(&[0])), None);
        // A failure where all of S held names the pair: G takes one of
        // its variables, and the planner no longer runs the skill with
        // neither (a flaky skill's failure would name nothing).
        freq.add(&st(&[0]));
        k.observe(&st(&[0]), false, &freq);
        let g = k.hypothesis().expect("a hypothesis");
        assert!(!g.holds(&st(&[0])), "{g:?}");
        assert!(k.fails_in(&st(&[0, 3])));
    }

    #[test]
    fn the_pair_the_most_failures_name_is_every_such_failures_clause() {
        // Skill 7 sets x7 and needs x0 & (x2 | x3) (kitchen's
        // `toast_bread`: toaster or grill). Every success had x0, and x1
        // or x4 by chance, so `S` keeps x0 alone. The failures where `S`
        // held name pairs: the first in variable order for {x0} is
        // (x1, x2), incidental; (x2, x3) is false in all three. With one
        // pair for every such failure, `G` takes one of its variables and
        // the other makes the second term: the truth, where a pair per
        // failure left them unexplained once `G` moved.
        let n = 8;
        let effect = Effect::from_literals(n, [(7, true)]);
        let st = |v: &[usize]| Bits::from_indices(n, v.iter().copied());
        let mut freq = Frequency::new(n);
        let mut k = VersionSpaceSkill::new(n, &effect, 0.0);
        let samples = [
            (st(&[0, 1, 2]), true),
            (st(&[0, 1, 3]), true),
            (st(&[0, 2, 4]), true),
            (st(&[0]), false),
            (st(&[0, 1]), false),
            (st(&[0, 4]), false),
        ];
        for (s, ok) in &samples {
            freq.add(s);
            k.observe(s, *ok, &freq);
        }
        assert_eq!(k.pair, Some((2, 3)));
        let h = k.hypothesis().expect("a hypothesis");
        for (s, ok) in &samples {
            assert_eq!(h.holds(s), *ok, "{s:?} in {h:?}");
            assert_eq!(k.fails_in(s), !*ok, "{s:?}");
        }
        // A failure without x0 adds it to both terms.
        freq.add(&st(&[2]));
        k.observe(&st(&[2]), false, &freq);
        let term = |x: usize| Cube::from_literals(n, [(0, true), (x, true)]);
        let mut cubes = k.hypothesis().expect("a hypothesis").cubes;
        cubes.sort();
        let mut truth = vec![term(2), term(3)];
        truth.sort();
        assert_eq!(cubes, truth);
    }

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
        assert!(
            !k.uncertain(&st(&[1])),
            "G does not hold, and x1 was true in a failure"
        );
        assert!(
            k.uncertain(&st(&[1, 2, 5])),
            "G fails by one literal, and x5 was never true in a failure: x0 | x5 may be it"
        );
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
        assert!(
            !k.certainty(&BTreeSet::new(), true).settled,
            "nothing known"
        );
        k.observe(&st(&[0, 1]), true, &freq);
        k.observe(&st(&[1]), false, &freq);
        // G = x0, S = x0 & x1 & !x2.
        let mut visited: BTreeSet<State> = [st(&[0, 1]), st(&[1])].into();
        assert!(k.certainty(&visited, true).settled);
        // A state seen where x0 holds and x1 does not: `x0` and
        // `x0 & x1` differ there.
        visited.insert(st(&[0]));
        let c = k.certainty(&visited, true);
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
        assert!(k.certainty(&v2, true).settled);
    }

    #[test]
    fn another_hitting_set_unsettles_and_is_probed() {
        // pre !x1 (x0 = "on the rack", x1 = "held": they went together in
        // every sample). A failure with x1 and without x0 violates both:
        // G picks the positive x0, and `!x1` explains it as well.
        let n = 4;
        let effect = Effect::from_literals(n, [(3, true)]);
        let mut k = VersionSpaceSkill::new(n, &effect, 0.0);
        let st = |v: &[usize]| Bits::from_indices(n, v.iter().copied());
        let freq = Frequency::new(n);
        k.observe(&st(&[0]), true, &freq);
        k.observe(&st(&[0, 2]), true, &freq);
        k.observe(&st(&[1]), false, &freq);
        let cube =
            |l: &[(usize, bool)]| Condition::from_cube(Cube::from_literals(n, l.iter().copied()));
        assert_eq!(k.hypothesis(), Some(cube(&[(0, true)])));
        // Neither x0 nor x1 (a flipped state): G fails, `!x1` holds.
        let odd = st(&[2]);
        assert!(k.uncertain(&odd), "another plausible conjunction holds");
        let visited: BTreeSet<State> = [st(&[0]), st(&[1]), odd.clone()].into();
        let c = k.certainty(&visited, false);
        assert!(!c.settled);
        assert!(
            c.candidates.contains(&cube(&[(1, false)])),
            "{:?}",
            c.candidates
        );
        // Executing it there refutes `x0`.
        k.observe(&odd, true, &Frequency::new(n));
        assert!(k.condition(&odd).holds(&odd));
    }

    #[test]
    fn a_state_only_a_disjunction_explains_is_not_settled() {
        // pre x0 | x1: every success had x0, the failure had neither. A
        // state with only x1 was visited but the skill never ran there.
        let n = 4;
        let effect = Effect::from_literals(n, [(3, true)]);
        let mut k = VersionSpaceSkill::new(n, &effect, 0.0);
        let st = |v: &[usize]| Bits::from_indices(n, v.iter().copied());
        let freq = Frequency::new(n);
        k.observe(&st(&[0]), true, &freq);
        k.observe(&st(&[0, 2]), true, &freq);
        k.observe(&st(&[2]), false, &freq);
        let visited: BTreeSet<State> = [st(&[0]), st(&[2]), st(&[1])].into();
        assert!(k.certainty(&visited, false).settled, "as a conjunction");
        let c = k.certainty(&visited, true);
        assert!(!c.settled);
        let wider = c.candidates.last().expect("candidates");
        assert!(
            wider.holds(&st(&[1])) && !wider.holds(&st(&[2])),
            "{wider:?}"
        );
    }

    #[test]
    fn a_flaky_skills_lone_refutation_is_weak() {
        // pre x0, flaky: it failed once where all of S held, and once in
        // {x0} without x1 (which every success had). G keeps x1, but two
        // failures at the skill's own failure rate explain it: unsettled.
        let n = 6;
        let effect = Effect::from_literals(n, [(5, true)]);
        let mut k = VersionSpaceSkill::new(n, &effect, 0.0);
        let st = |v: &[usize]| Bits::from_indices(n, v.iter().copied());
        let freq = Frequency::new(n);
        let successes = [
            &[0, 1][..],
            &[0, 1, 2],
            &[0, 1, 3],
            &[0, 1, 4],
            &[0, 1, 2, 3],
        ];
        for s in successes.into_iter().chain([&[0, 1, 2, 4][..]]) {
            k.observe(&st(s), true, &freq);
        }
        k.observe(&st(&[1, 2]), false, &freq);
        k.observe(&st(&[1, 3]), false, &freq);
        k.observe(&st(&[0, 1]), false, &freq);
        k.observe(&st(&[0]), false, &freq);
        k.observe(&st(&[0, 2]), false, &freq);
        assert_eq!(k.unexplained(), 1);
        let cube =
            |l: &[(usize, bool)]| Condition::from_cube(Cube::from_literals(n, l.iter().copied()));
        assert_eq!(
            k.hypothesis(),
            Some(cube(&[(0, true), (1, true)])),
            "not pruned"
        );
        let visited: BTreeSet<State> = [st(&[0, 1]), st(&[0]), st(&[0, 3])].into();
        assert!(!k.certainty(&visited, false).settled);
        assert!(k.uncertain(&st(&[0, 3])), "G without the weak x1 holds");
        // Where it already ran, its outcome is recorded and nothing is
        // left to ask there: `--advance settled` judges so.
        let ran: BTreeSet<State> = [st(&[0, 1]), st(&[0])].into();
        assert!(!k.certainty(&ran, false).settled);
        assert!(k.certainty_with(&ran, false, true).settled);
        assert!(
            !k.certainty_with(&visited, false, true).settled,
            "it never ran in {{x0, x3}}"
        );
    }
}
