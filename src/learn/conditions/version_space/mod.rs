//! The `version-space` condition learner: exact for conjunctions of
//! literals, tolerant of label noise, and able to fall back to a
//! disjunction of variables (the reference random domain's "any parent").
//!
//! What it is for: learning a primitive skill's precondition from its
//! (start state, success) samples with the classic boundaries of a version
//! space for conjunctions. The specific boundary `S` holds the literals
//! that are true in every success (up to a contradiction count a noise rate
//! can explain). Every failure must violate the true conjunction, and the
//! true conjunction lies inside `S`, so each failure names the literals of
//! `S` it violates; the general boundary `G` is a smallest (weighted)
//! hitting set of those. The agent plans with `G`: it is the most general
//! condition consistent with the evidence, so the planner is optimistic,
//! executes the skill where `G` holds, and every failure there forces `G`
//! to grow — whereas planning with `S` would chase literals that merely
//! co-occurred with success (in crafting, `wood` with every stone pickaxe)
//! and never refute them.
//!
//! A failure that violates no literal of `S` cannot be explained by any
//! conjunction: it is noise, or the condition is a disjunction. When such
//! failures are more than the noise rate explains, the learner also fits
//! the dual hypothesis, a disjunction of positive variables: candidates are
//! the variables (almost) never true in a failure and true in some success,
//! and the disjunction is a cheapest subset that covers every success (a
//! variable costs more for each failure it was true in). It switches to
//! the disjunction when that has fewer misclassified samples.
//!
//! With `--experiments` it also designs experiments: states to put the
//! world in and execute a skill, chosen by adaptive group testing so that
//! every outcome settles literals (see [`VersionSpaceSkill::design`]).
//!
//! Steps in states where the skill's effect already held are skipped: the
//! agent knows effects, and there success and failure look the same.
//!
//! A flaky skill (`fail p`) fails sometimes where its condition holds. `G`
//! is therefore pruned ([`VersionSpaceSkill::prune`]): a literal whose
//! failures are as well explained by the skill's own failure rate
//! (estimated from the failures no literal explains) is dropped, so the
//! learned condition keeps few literals that explain the data.
//!
//! What it must never do: look at the domain's true `pre`, use randomness
//! (it is deterministic given its samples), or iterate a hash container
//! (the sample set is lookups only).

use super::LearnerParams;
use crate::ir::hash::FastSet;
use crate::ir::{Bits, Condition, Cube, CubeWords, Domain, Effect, EffectWords, SkillId, State};
use crate::library::{Certainty, ConditionModel, ConditionSummary};
use crate::sim::Rng64;
use std::collections::BTreeSet;

mod experiments;
mod hitting_set;

pub use hitting_set::min_hitting_set;

/// Significance of a contradiction count against the noise rate.
const ALPHA: f64 = 0.01;
/// Cost of a positive and of a negative literal in `G`: preconditions are
/// mostly positive, so one negative literal must explain more than one
/// positive would before it is preferred.
const POSITIVE_COST: u32 = 2;
const NEGATIVE_COST: u32 = 3;
/// Extra cost, per failure it was true in, of a variable in a disjunction.
const FAILURE_COST: u32 = 4;
/// Failures (distinct violation sets) a negative literal must be violated
/// in before it may enter `G`.
const NEGATIVE_SUPPORT: usize = 3;
/// How many log-likelihood units a literal of `G` must explain, per unit
/// of its cost, to stay when `G` is pruned.
const PRUNE_PRICE: f64 = 1.5;
/// Search nodes for one exact hitting set before settling for the best
/// found (the greedy cover at worst).
const SEARCH_BUDGET: usize = 5_000;

/// The smallest `k` with `P[Binomial(n, rate) > k] < ALPHA`: how many
/// contradictions among `n` samples noise alone plausibly produces.
pub fn tolerated(n: usize, rate: f64) -> usize {
    if rate <= 0.0 || n == 0 {
        return 0;
    }
    if rate >= 1.0 {
        return n;
    }
    let mut pmf = (1.0 - rate).powi(n as i32);
    let mut cdf = pmf;
    let mut k = 0;
    while 1.0 - cdf >= ALPHA && k < n {
        pmf *= (n - k) as f64 / (k + 1) as f64 * rate / (1.0 - rate);
        cdf += pmf;
        k += 1;
    }
    k
}

/// Which hypothesis the learner plans with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    Conjunction,
    Disjunction,
}

/// What one primitive skill's learner knows.
#[derive(Debug, Clone)]
pub struct VersionSpaceSkill {
    n: usize,
    /// The skill's own effect variables: never part of its condition.
    effect_vars: Bits,
    effect: Effect,
    /// The effect on whole words: [`VersionSpaceSkill::uncertain`] tests it
    /// for every primitive on every probe.
    effect_words: EffectWords,
    noise: f64,
    /// Every (state, outcome) sampled. Lookups only, never iterated (the
    /// probe asks it of every primitive; a hash is one pass over the state).
    seen: FastSet<(State, bool)>,
    successes: Vec<State>,
    failures: Vec<State>,
    failure_set: BTreeSet<State>,
    /// While no success is recorded: the failures no other failure holds
    /// (a state inside a failure is inside one of these), for
    /// [`VersionSpaceSkill::uncertain`]. States grow along an episode, so
    /// this is far shorter than `failures`.
    maximal_failures: Vec<State>,
    /// While no success is recorded: the variables true in some failure.
    /// A state with a variable outside it is inside no failure.
    failure_union: Bits,
    /// [`state_hash`] of every state in `seen`: a state whose hash is not
    /// here was never sampled, without hashing it again per primitive.
    seen_hashes: FastSet<u64>,
    /// Per variable, in how many successes (failures) it was true; empty
    /// until the first sample that counts (read through
    /// [`Self::succ_true`] / [`Self::fail_true`]): at 10,000 variables
    /// and skills, dense counts for every skill were 1.6 GB before the
    /// first episode (issue #21).
    succ_counts: Vec<u32>,
    fail_counts: Vec<u32>,
    skipped: usize,
    // The hypotheses, recomputed on every informative sample.
    s_pos: Bits,
    s_neg: Bits,
    /// The literal sets of `S` each failure violates (distinct).
    violations: BTreeSet<Bits>,
    /// The minimum hitting set before [`VersionSpaceSkill::prune`].
    hit: Cube,
    conj: Cube,
    /// `conj` on its nonzero words (set with it, by [`Self::set_conj`]).
    conj_words: CubeWords,
    unexplained: usize,
    /// Failures explained only by weakly supported negative literals.
    unsupported: usize,
    disj_candidates: Bits,
    disj: Bits,
    disj_errors: usize,
    mode: Mode,
}

impl VersionSpaceSkill {
    pub fn new(n: usize, effect: &Effect, noise: f64) -> VersionSpaceSkill {
        VersionSpaceSkill {
            n,
            effect_vars: effect.mask(),
            effect: effect.clone(),
            effect_words: EffectWords::of(effect),
            noise,
            seen: FastSet::default(),
            successes: Vec::new(),
            failures: Vec::new(),
            failure_set: BTreeSet::new(),
            maximal_failures: Vec::new(),
            failure_union: Bits::zeros(n),
            seen_hashes: FastSet::default(),
            succ_counts: Vec::new(),
            fail_counts: Vec::new(),
            skipped: 0,
            s_pos: Bits::zeros(n),
            s_neg: Bits::zeros(n),
            violations: BTreeSet::new(),
            hit: Cube::empty(n),
            conj: Cube::empty(n),
            conj_words: CubeWords::default(),
            unexplained: 0,
            unsupported: 0,
            disj_candidates: Bits::zeros(n),
            disj: Bits::zeros(n),
            disj_errors: 0,
            mode: Mode::Conjunction,
        }
    }

    /// Record one sample. `frequency` says, per variable, how often it was
    /// seen true across every skill's samples (it breaks ties between
    /// equally good hypotheses; see [`Frequency`]).
    pub fn observe(&mut self, s: &State, success: bool, frequency: &Frequency) {
        if s.len() != self.n || !self.seen.insert((s.clone(), success)) {
            return;
        }
        self.seen_hashes.insert(state_hash(s));
        // Where the effect already held, success and failure look the same
        // to an agent that only observes states: the step is no evidence.
        // Counting it as a success made skills that delete their own
        // precondition (`cut_plank` deletes `plank`) lose it.
        if self.effect.holds_in(s) {
            self.skipped += 1;
            return;
        }
        let counts = if success {
            &mut self.succ_counts
        } else {
            &mut self.fail_counts
        };
        if counts.is_empty() {
            *counts = vec![0; self.n];
        }
        for v in s.ones_iter() {
            counts[v] += 1;
        }
        if success {
            self.successes.push(s.clone());
            self.maximal_failures = Vec::new();
            self.failure_union = Bits::zeros(0);
        } else {
            self.failures.push(s.clone());
            self.failure_set.insert(s.clone());
            if self.successes.is_empty() && !self.maximal_failures.iter().any(|m| s.is_subset(m)) {
                self.maximal_failures.retain(|m| !m.is_subset(s));
                self.maximal_failures.push(s.clone());
            }
            if self.successes.is_empty() {
                self.failure_union.or_assign(s);
            }
        }
        if self.successes.is_empty() {
            return;
        }
        // Recompute only what the sample can change: `S` moves only with a
        // contradicting success (or a new tolerance), and `G` stays a
        // minimum hitting set when the new failure already violates it.
        let (s_pos, s_neg) = self.specific_boundary();
        if s_pos != self.s_pos || s_neg != self.s_neg || self.successes.len() == 1 {
            self.s_pos = s_pos;
            self.s_neg = s_neg;
            self.rebuild_violations();
            self.solve_conjunction(frequency);
        } else if !success {
            match self.violation(s) {
                None => {
                    self.unexplained += 1;
                    self.set_conj(self.prune(&self.hit));
                }
                Some(v) => {
                    let fresh = self.violations.insert(v);
                    if fresh && self.hit.holds(s) {
                        self.solve_conjunction(frequency);
                    } else if self.conj.holds(s) {
                        self.set_conj(self.prune(&self.hit));
                    }
                }
            }
        } else if self.conj != self.hit {
            // A success inside the pruned region changes the failure rate
            // the pruning estimated.
            self.set_conj(self.prune(&self.hit));
        }
        self.choose_mode(frequency);
    }

    /// `S`: the literals true (false) in all successes but as many as the
    /// noise rate explains; never the skill's own effect literals. The
    /// opposite of an effect literal may be part of a condition: a skill
    /// that deletes `plank` usually needs it (`cut_plank`).
    fn specific_boundary(&self) -> (Bits, Bits) {
        let n_s = self.successes.len();
        let k_s = tolerated(n_s, self.noise);
        let mut s_pos = Bits::zeros(self.n);
        let mut s_neg = Bits::zeros(self.n);
        for v in 0..self.n {
            if n_s - self.succ_true(v) <= k_s && !self.effect.set.get(v) {
                s_pos.set(v, true);
            }
            if self.succ_true(v) <= k_s && !self.effect.clear.get(v) {
                s_neg.set(v, true);
            }
        }
        (s_pos, s_neg)
    }

    /// The literals of `S` a failure violates (`None`: none of them).
    fn violation(&self, f: &State) -> Option<Bits> {
        let pos = self.s_pos.and_not(f);
        let neg = self.s_neg.and(f);
        if pos.none() && neg.none() {
            return None;
        }
        Some(literal_set(self.n, &pos, &neg))
    }

    fn rebuild_violations(&mut self) {
        let mut violations = BTreeSet::new();
        let mut unexplained = 0;
        for f in &self.failures {
            match self.violation(f) {
                None => unexplained += 1,
                Some(v) => {
                    violations.insert(v);
                }
            }
        }
        self.violations = violations;
        self.unexplained = unexplained;
    }

    /// `G`: a minimum-cost hitting set of the violations.
    fn solve_conjunction(&mut self, frequency: &Frequency) {
        let n = self.n;
        let cost = |lit: usize| {
            if lit < n {
                POSITIVE_COST
            } else {
                NEGATIVE_COST
            }
        };
        // Ties go to the literal that holds in more observed states.
        let rank = |lit: usize| {
            if lit < n {
                frequency.states - frequency.true_count[lit]
            } else {
                frequency.true_count[lit - n]
            }
        };
        // A negative literal must be violated by several failures before it
        // may explain any: one failure in a state where some rare variable
        // happened to be true is more likely label noise (a success the
        // success rule judged a failure) than a precondition `!v`.
        let mut neg_support = vec![0usize; n];
        for v in &self.violations {
            for l in v.ones_iter().filter(|&l| l >= n) {
                neg_support[l - n] += 1;
            }
        }
        let mut weak = Bits::zeros(2 * n);
        for (v, &c) in neg_support.iter().enumerate() {
            if c > 0 && c < NEGATIVE_SUPPORT {
                weak.set(n + v, true);
            }
        }
        let mut sets: Vec<Bits> = Vec::with_capacity(self.violations.len());
        let mut unsupported = 0;
        for v in &self.violations {
            let kept = v.and_not(&weak);
            if kept.none() {
                unsupported += 1;
            } else {
                sets.push(kept);
            }
        }
        self.unsupported = unsupported;
        let chosen = min_hitting_set(&sets, 2 * n, &cost, &rank);
        let lits = chosen
            .ones_iter()
            .map(|l| if l < n { (l, true) } else { (l - n, false) });
        self.hit = Cube::from_literals(n, lits);
        self.set_conj(self.prune(&self.hit));
    }

    /// In how many recorded successes `v` was true.
    fn succ_true(&self, v: usize) -> usize {
        self.succ_counts.get(v).map_or(0, |&c| c as usize)
    }

    /// In how many recorded failures `v` was true.
    fn fail_true(&self, v: usize) -> usize {
        self.fail_counts.get(v).map_or(0, |&c| c as usize)
    }

    fn set_conj(&mut self, conj: Cube) {
        self.conj_words = CubeWords::of(&conj);
        self.conj = conj;
    }

    /// `G` without the literals a flaky skill's failure rate explains as
    /// well: greedily drop the literal whose removal costs least
    /// log-likelihood, while that loss is below the literal's price.
    ///
    /// The skill's failure rate where its condition holds is estimated from
    /// the failures in states where all of `S` held (no conjunction within
    /// `S` explains them: the skill is flaky) against its successes. A skill
    /// never seen fail there is taken to be reliable and nothing is pruned:
    /// every failure is then a refutation, as without pruning. Otherwise a
    /// literal whose failures that rate explains as well as the literal
    /// does (one or two of them) is dropped. Dropping too much is safe: the
    /// planner is then optimistic, executes the skill there, and new
    /// failures restore the literal.
    fn prune(&self, hit: &Cube) -> Cube {
        let (u, a) = (self.unexplained, self.successes.len());
        if hit.is_empty() || u == 0 || a == 0 {
            return hit.clone();
        }
        let rate = (u as f64 / (u + a) as f64).min(0.5);
        let eps = self.noise.max(1e-3);
        // Log-likelihood of a cube: inside it the skill fails at `rate`,
        // outside it succeeds only by noise.
        let (in_ok, in_fail) = ((1.0 - rate).ln(), rate.ln());
        let (out_ok, out_fail) = (eps.ln(), (1.0 - eps).ln());
        let score = |c: &Cube| {
            let a = self.successes.iter().filter(|s| c.holds(s)).count() as f64;
            let b = self.failures.iter().filter(|f| c.holds(f)).count() as f64;
            let d = self.successes.len() as f64 - a;
            let e = self.failures.len() as f64 - b;
            a * in_ok + b * in_fail + d * out_ok + e * out_fail
        };
        let n = self.n;
        let mut cur = hit.clone();
        let mut cur_score = score(&cur);
        loop {
            let mut best: Option<(f64, Cube, f64)> = None;
            for (v, value) in cur.literals() {
                let cost = if value { POSITIVE_COST } else { NEGATIVE_COST };
                let smaller = Cube::from_literals(n, cur.literals().filter(|&(w, _)| w != v));
                let s = score(&smaller);
                let gain = s - cur_score + PRUNE_PRICE * f64::from(cost);
                if gain > 0.0 && best.as_ref().map_or(true, |(g, _, _)| gain > *g) {
                    best = Some((gain, smaller, s));
                }
            }
            match best {
                Some((_, smaller, s)) => {
                    cur = smaller;
                    cur_score = s;
                }
                None => return cur,
            }
        }
    }

    /// Conjunction unless its unexplained failures are more than noise and
    /// a disjunction of variables misclassifies fewer samples.
    fn choose_mode(&mut self, frequency: &Frequency) {
        let n = self.n;
        let k_f = tolerated(self.failures.len(), self.noise);
        self.mode = Mode::Conjunction;
        if self.unexplained + self.unsupported <= k_f {
            return;
        }
        let mut cand = Bits::zeros(n);
        for v in 0..n {
            if !self.effect.set.get(v) && self.succ_true(v) > 0 && self.fail_true(v) <= k_f {
                cand.set(v, true);
            }
        }
        let mut covers: BTreeSet<Bits> = BTreeSet::new();
        let mut uncovered = 0;
        for s in &self.successes {
            let c = cand.and(s);
            if c.none() {
                uncovered += 1;
            } else {
                covers.insert(c);
            }
        }
        let sets: Vec<Bits> = covers.into_iter().collect();
        // A candidate true in a failure misclassifies it if chosen: it
        // costs that much more, so a variable never seen in a failure
        // covers the same successes first.
        let fail_true = |v: usize| self.fail_true(v);
        let disj = min_hitting_set(
            &sets,
            n,
            &|v| POSITIVE_COST + FAILURE_COST * fail_true(v) as u32,
            &|v| frequency.states - frequency.true_count[v],
        );
        let false_hits = self.failures.iter().filter(|f| f.intersects(&disj)).count();
        // The conjunction misclassifies its unexplained failures and the
        // successes its literals tolerate as noise.
        let conj_success_errors: usize = self
            .successes
            .iter()
            .filter(|s| !self.conj.holds(s))
            .count();
        let conj_errors = self.unexplained + self.unsupported + conj_success_errors;
        let disj_errors = uncovered + false_hits;
        self.disj_candidates = cand;
        self.disj = disj;
        self.disj_errors = disj_errors;
        if disj_errors < conj_errors && self.disj.any() {
            self.mode = Mode::Disjunction;
        }
    }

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
            return self.failure_set.contains(s);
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
    fn uncertain_hashed(&self, s: &State, hash: u64) -> bool {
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
        s.is_subset(&self.failure_union) && self.maximal_failures.iter().any(|f| s.is_subset(f))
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
    seen: BTreeSet<State>,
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
fn state_hash(s: &State) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = rustc_hash::FxHasher::default();
    s.hash(&mut h);
    h.finish()
}

/// A literal set over `2n` bits: `v` is the literal `v`, `n + v` is `!v`.
fn literal_set(n: usize, pos: &Bits, neg: &Bits) -> Bits {
    let mut l = Bits::zeros(2 * n);
    for v in pos.ones_iter() {
        l.set(v, true);
    }
    for v in neg.ones_iter() {
        l.set(n + v, true);
    }
    l
}

/// `version-space` over every primitive of a domain.
pub struct VersionSpace {
    n: usize,
    skills: Vec<Option<VersionSpaceSkill>>,
    frequency: Frequency,
    probe_fewest: bool,
}

impl VersionSpace {
    pub fn new(domain: &Domain, params: &LearnerParams) -> VersionSpace {
        let n = domain.num_vars();
        let skills = domain
            .skills
            .iter()
            .map(|s| {
                s.as_primitive()
                    .map(|p| VersionSpaceSkill::new(n, &p.effect, params.noise_rate))
            })
            .collect();
        VersionSpace {
            n,
            skills,
            frequency: Frequency::new(n),
            probe_fewest: params.probe_fewest,
        }
    }

    pub fn skill(&self, skill: SkillId) -> Option<&VersionSpaceSkill> {
        self.skills.get(skill).and_then(Option::as_ref)
    }
}

impl ConditionModel for VersionSpace {
    fn condition(&self, skill: SkillId, s: &State, _rng: &mut Rng64) -> Cube {
        self.skill(skill)
            .map_or_else(|| Cube::empty(self.n), |k| k.condition(s))
    }

    fn fails_in(&self, skill: SkillId, s: &State) -> bool {
        self.skill(skill).is_some_and(|k| k.fails_in(s))
    }

    fn is_ready(&self, skill: SkillId) -> bool {
        self.skill(skill).is_some_and(VersionSpaceSkill::is_ready)
    }

    fn observe(&mut self, skill: SkillId, s: &State, success: bool) {
        if let Some(Some(k)) = self.skills.get_mut(skill) {
            self.frequency.add(s);
            k.observe(s, success, &self.frequency);
        }
    }

    fn probe(&self, s: &State, rng: &mut Rng64) -> Option<SkillId> {
        use rand::Rng;
        let hash = state_hash(s);
        let mut open: Vec<SkillId> = (0..self.skills.len())
            .filter(|&k| self.skill(k).is_some_and(|l| l.uncertain_hashed(s, hash)))
            .collect();
        if open.is_empty() {
            return None;
        }
        if self.probe_fewest {
            // The least known skills first: what they learn from a probe
            // is most, and skills no goal needs get their turn.
            let fewest = open
                .iter()
                .filter_map(|&k| self.skill(k).map(|l| l.successes.len()))
                .min()
                .unwrap_or(0);
            open.retain(|&k| self.skill(k).is_some_and(|l| l.successes.len() == fewest));
        }
        Some(open[rng.gen_range(0..open.len())])
    }

    fn may_need(&self, skill: SkillId) -> Option<Cube> {
        self.skill(skill)?.specific()
    }

    fn experiment(&self, rng: &mut Rng64) -> Option<(SkillId, State)> {
        use rand::Rng;
        // A skill in turn at random among those with something to test.
        let mut open: Vec<SkillId> = (0..self.skills.len())
            .filter(|&k| self.skill(k).is_some())
            .collect();
        while !open.is_empty() {
            let k = open.swap_remove(rng.gen_range(0..open.len()));
            if let Some(x) = self.skill(k).and_then(|l| l.design(rng)) {
                return Some((k, x));
            }
        }
        None
    }

    fn certainty(&self, skill: SkillId) -> Option<Certainty> {
        self.skill(skill).map(|k| k.certainty(&self.frequency.seen))
    }

    fn certainty_on(&self, skill: SkillId, states: &BTreeSet<State>) -> Option<Certainty> {
        self.skill(skill).map(|k| k.certainty(states))
    }

    fn visited(&self) -> Option<&BTreeSet<State>> {
        Some(&self.frequency.seen)
    }

    fn summary(&self, skill: SkillId) -> ConditionSummary {
        self.skill(skill).map_or(
            ConditionSummary {
                condition: None,
                samples: 0,
                successes: 0,
                ready: false,
            },
            VersionSpaceSkill::summary,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tolerance_grows_with_samples_and_noise() {
        assert_eq!(tolerated(100, 0.0), 0);
        assert_eq!(tolerated(5, 0.002), 0);
        assert_eq!(tolerated(50, 0.002), 1);
        assert!(tolerated(1000, 0.002) >= 3);
        assert!(tolerated(100, 0.2) > 20);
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
    fn a_skill_that_deletes_its_precondition_keeps_it() {
        // cut_plank: pre plank & saw, effect boards & !plank. `plank`
        // is an effect variable, and its opposite may still be needed: a
        // failure without plank (and without boards) refutes `saw` alone.
        let (n, plank, saw, boards) = (4, 0, 1, 2);
        let effect = Effect::from_literals(n, [(boards, true), (plank, false)]);
        let mut k = VersionSpaceSkill::new(n, &effect, 0.0);
        let st = |v: &[usize]| Bits::from_indices(n, v.iter().copied());
        let freq = Frequency::new(n);
        k.observe(&st(&[plank, saw]), true, &freq);
        k.observe(&st(&[plank, saw, boards]), true, &freq);
        k.observe(&st(&[saw]), false, &freq);
        k.observe(&st(&[plank]), false, &freq);
        // A second cut (boards, no plank): the effect already holds, so
        // it is no evidence either way.
        k.observe(&st(&[saw, boards]), false, &freq);
        assert_eq!(k.failures.len(), 2);
        let want = Cube::from_literals(n, [(plank, true), (saw, true)]);
        assert_eq!(k.hypothesis(), Some(Condition::from_cube(want)));
        // Nor is a "success" there.
        k.observe(&st(&[boards, 3]), true, &freq);
        assert_eq!(k.successes.len(), 2);
    }

    #[test]
    fn a_flaky_skill_keeps_only_what_explains_its_failures() {
        // pre x0; x1 happened to hold in every success. A failure without
        // x1 puts it in `G`, as a refutation of a reliable skill must.
        // A failure where every literal of `S` held shows the skill is
        // flaky, and the failure rate then explains the one without x1.
        let n = 6;
        let effect = Effect::from_literals(n, [(5, true)]);
        let mut k = VersionSpaceSkill::new(n, &effect, 0.0);
        let st = |v: &[usize]| Bits::from_indices(n, v.iter().copied());
        let freq = Frequency::new(n);
        for s in [&[0, 1][..], &[0, 1, 2], &[0, 1, 3], &[0, 1, 2, 3]] {
            k.observe(&st(s), true, &freq);
        }
        for s in [&[1][..], &[1, 2], &[1, 3], &[1, 2, 3]] {
            k.observe(&st(s), false, &freq);
        }
        let cube = |l: &[(usize, bool)]| {
            Some(Condition::from_cube(Cube::from_literals(
                n,
                l.iter().copied(),
            )))
        };
        assert_eq!(k.hypothesis(), cube(&[(0, true)]));
        k.observe(&st(&[0, 2]), false, &freq);
        assert_eq!(
            k.hypothesis(),
            cube(&[(0, true), (1, true)]),
            "reliable so far"
        );
        k.observe(&st(&[0, 1, 2]), false, &freq);
        assert_eq!(k.unexplained(), 1);
        assert_eq!(k.hypothesis(), cube(&[(0, true)]), "flaky: x1 is pruned");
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

    #[test]
    fn hitting_set_is_minimum_not_greedy() {
        // After dropping the superset {0,1,3}, greedy takes 0 (ties go
        // low) and then needs 1 and 2; {1, 2} alone meets every set.
        let n = 6;
        let sets: Vec<Bits> = [
            vec![0, 1],
            vec![0, 2],
            vec![0, 3, 1],
            vec![1, 4],
            vec![2, 5],
        ]
        .iter()
        .map(|v| Bits::from_indices(n, v.iter().copied()))
        .collect();
        let h = min_hitting_set(&sets, n, &|_| 1, &|_| 0);
        assert_eq!(h.ones_iter().collect::<Vec<_>>(), vec![1, 2]);
        assert!(min_hitting_set(&[], n, &|_| 1, &|_| 0).none());
        // Equal covers: the lower rank wins.
        let sets = vec![Bits::from_indices(n, [0, 3])];
        let h = min_hitting_set(&sets, n, &|_| 1, &|e| if e == 3 { 0 } else { 5 });
        assert_eq!(h.ones_iter().collect::<Vec<_>>(), vec![3]);
    }
}
