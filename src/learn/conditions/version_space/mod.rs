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
//!
//! The files: this one holds the per-skill learner's state
//! ([`VersionSpaceSkill`]) and the tolerance of a noise rate;
//! `boundaries.rs` how a sample moves `S` and `G` (observe, solve, prune,
//! the choice of hypothesis); `alternative.rs` the second term a success
//! just outside `G` may stand for (`G | (G without l) & d`); `hypothesis.rs` what the learner answers
//! from them (the condition to plan with, uncertainty, certainty);
//! `frequency.rs` the variable frequencies and literal sets; `model.rs` the
//! [`ConditionModel`](crate::library::ConditionModel) over every
//! primitive; `hitting_set.rs` the hitting set behind `G`;
//! `experiments.rs` the designed experiments.

use crate::ir::hash::FastSet;
use crate::ir::{Bits, Cube, CubeWords, Effect, EffectWords, State};
use std::collections::{BTreeMap, BTreeSet};

mod alternative;
mod boundaries;
mod experiments;
mod frequency;
mod hitting_set;
mod hypothesis;
mod model;

pub use frequency::Frequency;
pub use hitting_set::min_hitting_set;
pub use model::VersionSpace;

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
/// in before it may enter `G`: labels are exact in a simulator whose noise
/// flips state variables (never the executed skill's effect), so one
/// failure is nearly enough, but a single one in a state where some rare
/// variable happened to be true is as often a flaky skill (3 before:
/// measured over seeds 0-9 of the user-style fixtures, 2 gets more of
/// `!holding_x` right without losing a goal). Only while the skill shows
/// it may be flaky (a failure nothing explains) or outcomes may be
/// mislabelled: otherwise one failure is enough (session 14: fixtures
/// right or not identifiable 87.1% -> 89.0% over seeds 0-299, none
/// settled wrong).
const NEGATIVE_SUPPORT: usize = 2;
/// Failures explained only by negative literals violated in fewer than
/// this many are evidence for a disjunction ([`Mode::Disjunction`]): in the
/// reference random domain's "any parent" conditions a conjunction explains
/// such failures with a rare negative literal.
const DISJUNCTION_SUPPORT: usize = 3;
/// How many log-likelihood units a literal of `G` must explain, per unit
/// of its cost, to stay when `G` is pruned.
const PRUNE_PRICE: f64 = 1.5;
/// A literal of `G` whose only support is failures a flaky skill's rate
/// explains with at least this probability is weak: `G` may keep it, but
/// the learner does not claim it as settled.
const WEAK_EVIDENCE: f64 = 0.01;
/// How many disjuncts the report lists for a condition that a disjunction
/// would explain as well as the conjunction.
const DISJUNCT_CANDIDATES: usize = 3;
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
    /// The position in `maximal_failures` of the failure the last state
    /// found inside one was inside: consecutive probes ask about states a
    /// step apart, which are mostly inside the same failure (a hint only:
    /// checked before it is believed, whatever the list became since).
    inside_hint: std::cell::Cell<u32>,
    /// While no success is recorded: the recorded failure with the most
    /// variables true (the first of them on ties).
    largest_failure: State,
    /// While no success is recorded: the condition planned with
    /// ([`Self::planning_condition`]): the variables of `largest_failure`
    /// that some skill's success has made true ([`Self::set_achieved`]).
    /// Empty until a failure with such a variable.
    grown: Cube,
    /// `grown` on its nonzero words (set with it).
    grown_words: CubeWords,
    /// Whether the belief before the first success grows from the largest
    /// failure ([`Self::set_achieved`]) rather than ruling out only the
    /// states that failed: only where the search defers its estimates
    /// (1,000 variables and up, [`crate::plan::search::defers_estimates`]),
    /// so every shipped example keeps the exact-state belief.
    pub(super) grow: bool,
    /// [`frequency::state_hash`] of every state in `seen`: a state whose hash is not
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
    /// The literal sets of `S` the failures violate, each with how many
    /// (distinct) failures violate exactly it: a negative literal's support
    /// counts failures, not distinct sets ([`Self::solve_conjunction`]).
    violations: BTreeMap<Bits, usize>,
    /// The minimum hitting set before [`VersionSpaceSkill::prune`].
    hit: Cube,
    conj: Cube,
    /// `conj` on its nonzero words (set with it, by [`Self::set_conj`]).
    conj_words: CubeWords,
    /// `G` without its weak literals: those a flaky skill's failure rate
    /// explains as well ([`Self::update_plausible`]). Some conjunction
    /// between `core` and `S` holds wherever every violation in
    /// `required` has a literal that holds.
    core: Cube,
    /// The violation sets `core` hits: every plausible conjunction hits
    /// them (the others are explained by noise or a weak literal).
    required: Vec<Bits>,
    /// `core` on its nonzero words (set with it).
    core_words: CubeWords,
    /// `required` on variable words, for the probe's
    /// [`Self::plausible_at`], asked of every primitive on every step:
    /// per violation, its `(word, positive literals, negative literals)`
    /// with a nonzero part, within `S` (set with `required`). Building a
    /// `2n`-bit literal set bit by bit for each question was a quarter of
    /// a learning run at 1,000 variables (issue #21).
    required_words: Vec<Vec<(u32, u64, u64)>>,
    unexplained: usize,
    /// Failures whose violation is a pair of variables outside `S`
    /// ([`Self::best_pair`]): a success may end the pair's cover (or make
    /// one for an unexplained failure), so each success rebuilds the
    /// violations while there are any paired or unexplained failures.
    paired: usize,
    /// The pair of variables outside `S` that every success had one of
    /// and the most failures where all of `S` held had neither of
    /// ([`Self::best_pair`]): the clause those failures name.
    pair: Option<(usize, usize)>,
    /// `G` with the pair's variable it holds swapped for the other (`G`
    /// holds exactly one of them): the condition's second term, `G | that`
    /// being `G without v & (v | w)` ([`Self::alternative_cube`]).
    pair_term: Option<Cube>,
    /// Failures explained only by weakly supported negative literals.
    unsupported: usize,
    disj_candidates: Bits,
    disj: Bits,
    disj_errors: usize,
    /// Per literal of `conj` (in [`Cube::literals`] order): the variables
    /// true in some failure where every other literal of `conj` held. `G`
    /// with that literal widened to `l | v` explains every sample unless
    /// `v` is among them, so a state where only `l` fails and such a `v`
    /// holds is one where the probe learns (a disjunctive truth such as
    /// `spun & (burner_on | hotplate_on)` looks like `spun & hotplate_on`
    /// until the skill runs with only the other). Kept for `widened_for`.
    refuted_with: Vec<Bits>,
    /// The `conj` the `refuted_with` sets are for.
    widened_for: Cube,
    /// Successes where `G` failed by one strongly supported literal only,
    /// kept out of `S` as evidence for a second term (`alternative.rs`).
    alternative: Option<alternative::Alternative>,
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
            inside_hint: std::cell::Cell::new(0),
            largest_failure: Bits::zeros(n),
            grown: Cube::empty(n),
            grown_words: CubeWords::default(),
            grow: false,
            seen_hashes: FastSet::default(),
            succ_counts: Vec::new(),
            fail_counts: Vec::new(),
            skipped: 0,
            s_pos: Bits::zeros(n),
            s_neg: Bits::zeros(n),
            violations: BTreeMap::new(),
            hit: Cube::empty(n),
            conj: Cube::empty(n),
            conj_words: CubeWords::default(),
            core: Cube::empty(n),
            required: Vec::new(),
            core_words: CubeWords::default(),
            required_words: Vec::new(),
            unexplained: 0,
            paired: 0,
            pair: None,
            pair_term: None,
            unsupported: 0,
            disj_candidates: Bits::zeros(n),
            disj: Bits::zeros(n),
            disj_errors: 0,
            refuted_with: Vec::new(),
            widened_for: Cube::empty(n),
            alternative: None,
            mode: Mode::Conjunction,
        }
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
}
