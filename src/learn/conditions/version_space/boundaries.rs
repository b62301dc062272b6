//! How one sample moves a primitive skill's version space: the specific
//! boundary `S`, the violation sets of the failures, the general boundary
//! `G` (a minimum-cost hitting set, then pruned of what a flaky skill's
//! failure rate explains) and the choice between the conjunction and the
//! disjunction of variables.
//!
//! What it must never do: look at the domain's true `pre`, use randomness,
//! iterate a hash container, or reorder the floating-point operations of
//! [`VersionSpaceSkill::prune`] (runs must stay byte-identical).

use super::frequency::{literal_set, state_hash, Frequency};
use super::{
    min_hitting_set, tolerated, Mode, VersionSpaceSkill, DISJUNCTION_SUPPORT, FAILURE_COST,
    NEGATIVE_COST, NEGATIVE_SUPPORT, POSITIVE_COST, PRUNE_PRICE, WEAK_EVIDENCE,
};
use crate::ir::{Bits, Cube, CubeWords, State};
use crate::math;
use std::collections::{BTreeMap, BTreeSet};

impl VersionSpaceSkill {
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
        // A success just outside `G` whose missing literal the failures
        // support stands for a second term, not for `S` losing the literal.
        if success && self.take_as_alternative(s) {
            return;
        }
        if success {
            self.count_success(s);
            self.successes.push(s.clone());
            self.maximal_failures = Vec::new();
            self.failure_union = Bits::zeros(0);
        } else {
            if self.fail_counts.is_empty() {
                self.fail_counts = vec![0; self.n];
            }
            for v in s.ones_iter() {
                self.fail_counts[v] += 1;
            }
            self.failures.push(s.clone());
            self.failure_set.insert(s.clone());
            if self.successes.is_empty() && !self.maximal_failures.iter().any(|m| s.is_subset(m)) {
                self.maximal_failures.retain(|m| !m.is_subset(s));
                self.maximal_failures.push(s.clone());
            }
            if self.successes.is_empty() {
                self.failure_union.or_assign(s);
                // A failure where the planned condition held is the one to
                // grow from (it holds that condition and one variable more),
                // whatever its size; otherwise the largest.
                if self.grow
                    && ((!self.grown.is_empty() && self.grown_words.holds(s))
                        || s.count() > self.largest_failure.count())
                {
                    self.largest_failure = s.clone();
                }
            }
        }
        if self.successes.is_empty() {
            return;
        }
        // Recompute only what the sample can change: `S` moves only with a
        // contradicting success (or a new tolerance), and `G` stays a
        // minimum hitting set when the new failure already violates it.
        let (s_pos, s_neg) = self.specific_boundary();
        // A success may end a pair's cover (`violation`): rebuilt then too.
        let paired = success && (self.paired > 0 || self.unexplained > 0);
        if s_pos != self.s_pos || s_neg != self.s_neg || self.successes.len() == 1 || paired {
            self.s_pos = s_pos;
            self.s_neg = s_neg;
            self.rebuild_violations();
            self.solve_conjunction(frequency);
        } else if !success && self.violates_no_literal(s) {
            // A failure where all of `S` held may name another pair for
            // every such failure (`best_pair`): all rebuilt.
            self.rebuild_violations();
            self.solve_conjunction(frequency);
        } else if !success {
            match self.violation(s) {
                None => {
                    self.unexplained += 1;
                    self.set_conj(self.prune(&self.hit));
                }
                Some(v) => {
                    self.paired += usize::from(self.violates_no_literal(s));
                    *self.violations.entry(v).or_insert(0) += 1;
                    // A new set the hitting set misses, or a known one it
                    // missed because its negative literals lacked support
                    // (the count just grew): solve again.
                    if self.hit.holds(s) {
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
        self.update_plausible();
        self.update_widening(s, success);
        self.refresh_alternative(frequency);
    }

    /// Count a success's true variables (for `S`).
    pub(super) fn count_success(&mut self, s: &State) {
        if self.succ_counts.is_empty() {
            self.succ_counts = vec![0; self.n];
        }
        for v in s.ones_iter() {
            self.succ_counts[v] += 1;
        }
    }

    /// Every boundary from the samples recorded (successes returned from
    /// an alternative term).
    pub(super) fn recompute(&mut self, frequency: &Frequency) {
        let (s_pos, s_neg) = self.specific_boundary();
        self.s_pos = s_pos;
        self.s_neg = s_neg;
        self.rebuild_violations();
        self.solve_conjunction(frequency);
        self.choose_mode(frequency);
        self.update_plausible();
        // `refuted_with` for the new `G`, whatever it was built for.
        self.widened_for = Cube::empty(0);
        let none = State::zeros(self.n);
        self.update_widening(&none, true);
    }

    /// `refuted_with` for the current `conj`: rebuilt when `conj` changed,
    /// else grown by the new failure.
    fn update_widening(&mut self, s: &State, success: bool) {
        let lits: Vec<(usize, bool)> = self.conj.literals().collect();
        let others_hold = |f: &State, i: usize| {
            lits.iter()
                .enumerate()
                .all(|(j, &(w, x))| j == i || f.get(w) == x)
        };
        if self.widened_for != self.conj {
            self.refuted_with = (0..lits.len())
                .map(|i| {
                    let mut u = Bits::zeros(self.n);
                    for f in self.failures.iter().filter(|f| others_hold(f, i)) {
                        u.or_assign(f);
                    }
                    u
                })
                .collect();
            self.widened_for = self.conj.clone();
        } else if !success {
            for (i, u) in self.refuted_with.iter_mut().enumerate() {
                if others_hold(s, i) {
                    u.or_assign(s);
                }
            }
        }
    }

    /// Before the first success: the condition to plan with grows from
    /// the largest failure. A failure in `f` says some literal false in
    /// `f` is required; preconditions are mostly positive and, in a
    /// curriculum, made of what earlier goals made true (`achieved`: every
    /// variable some skill's success set). So the agent tries the skill
    /// next where all of the largest failure's achieved variables hold and
    /// something more does ([`Self::fails_in`]): each failure then rules
    /// out every state it holds, where trying the states a step or two
    /// from the start (any one the skill had not failed in, the belief
    /// before) ruled out one state each, and a goal took ~130 failures of
    /// its skill before the first success (issue #21,
    /// docs/performance.md). Returns whether the condition changed.
    pub(super) fn set_achieved(&mut self, achieved: &Bits) -> bool {
        if !self.grow || !self.successes.is_empty() || self.largest_failure.len() != self.n {
            return false;
        }
        if self.largest_failure.any() && self.grown_unchanged(achieved) {
            return false;
        }
        let mut vars = self
            .largest_failure
            .and(achieved)
            .and_not(&self.effect_vars);
        if vars.none() && self.largest_failure.none() {
            // Only the empty state failed: anything else may do.
            if !self.grown.is_empty() {
                self.grown = Cube::empty(self.n);
                self.grown_words = CubeWords::default();
                return true;
            }
            return false;
        }
        // And one achieved variable false in every failure (else false in
        // the largest): the condition is then a cube the search's
        // estimate can pursue, not "anything outside the failures", whose
        // plateau of equally good states spent whole search budgets.
        let open = achieved.and_not(&self.effect_vars);
        let extra = open
            .and_not(&self.failure_union)
            .ones_iter()
            .next()
            .or_else(|| open.and_not(&self.largest_failure).ones_iter().next());
        if let Some(v) = extra {
            vars.set(v, true);
        }
        // Unchanged (the common case: an observation of a skill never seen
        // succeed, every skill on another's first success) without
        // building the cube: its literals are `vars`, all positive.
        if self.grown.mask == vars && self.grown.values == vars {
            return false;
        }
        let grown = Cube::from_literals(self.n, vars.ones_iter().map(|v| (v, true)));
        if grown == self.grown {
            return false;
        }
        self.grown_words = CubeWords::of(&grown);
        self.grown = grown;
        true
    }

    /// Whether [`Self::set_achieved`] would grow the condition it has
    /// (`largest_failure` not empty), on words and without building it:
    /// the achieved variables of the largest failure, not the effect's,
    /// and the extra variable, all positive. Every skill is asked on each
    /// skill's first success (a thousand at 1,000 variables), and most
    /// keep theirs.
    fn grown_unchanged(&self, achieved: &Bits) -> bool {
        let words = self.n.div_ceil(64);
        let open = |i: usize| achieved.word(i) & !self.effect_vars.word(i);
        let first = |other: &Bits| {
            (0..words).find_map(|i| {
                let x = open(i) & !other.word(i);
                (x != 0).then(|| i * 64 + x.trailing_zeros() as usize)
            })
        };
        let extra = first(&self.failure_union).or_else(|| first(&self.largest_failure));
        (0..words).all(|i| {
            let mut v = self.largest_failure.word(i) & open(i);
            if let Some(e) = extra.filter(|&e| e / 64 == i) {
                v |= 1u64 << (e % 64);
            }
            self.grown.mask.word(i) == v && self.grown.values.word(i) == v
        })
    }

    /// `core` and `required`: what every plausible conjunction must hold.
    ///
    /// `G` is one smallest hitting set of the violations; others may
    /// explain the same failures (`pipette_in_rack` or `!holding_pipette`
    /// when the two always went together), and in a flaky skill a literal
    /// whose only support is a failure or two in states where the rest of
    /// `G` held may be the skill's own failure rate. A literal `l` of `G`
    /// is weak when the skill has failed where all of `S` held (it is
    /// flaky) and `rate^f < WEAK_EVIDENCE` does not hold, `f` the failures
    /// where `G` without `l` held, `rate` a pessimistic estimate of the
    /// failure rate. A reliable skill's single refutation stays decisive.
    fn update_plausible(&mut self) {
        let n = self.n;
        let (u, a) = (self.unexplained, self.successes.len());
        let mut core = self.conj.clone();
        if u > 0 && !self.conj.is_empty() {
            let rate = (u + 1) as f64 / (u + a + 2) as f64;
            let lits: Vec<(usize, bool)> = self.conj.literals().collect();
            let weak: Vec<(usize, bool)> = lits
                .iter()
                .copied()
                .filter(|&(v, value)| {
                    let f = self
                        .failures
                        .iter()
                        .filter(|s| {
                            s.get(v) != value && lits.iter().all(|&(w, x)| w == v || s.get(w) == x)
                        })
                        .count();
                    rate.powi(f as i32) >= WEAK_EVIDENCE
                })
                .collect();
            if !weak.is_empty() {
                core = Cube::from_literals(n, lits.iter().copied().filter(|l| !weak.contains(l)));
            }
        }
        let core_lits = literal_set(
            n,
            &Bits::from_indices(n, core.literals().filter(|l| l.1).map(|l| l.0)),
            &Bits::from_indices(n, core.literals().filter(|l| !l.1).map(|l| l.0)),
        );
        self.required = self
            .violations
            .keys()
            .filter(|v| v.intersects(&core_lits))
            .cloned()
            .collect();
        self.required_words = self
            .required
            .iter()
            .map(|v| split_literal_words(n, v, &self.s_pos, &self.s_neg))
            .collect();
        self.core_words = CubeWords::of(&core);
        self.core = core;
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
        // Word by word (asked after every observation once a success is
        // recorded: bit by bit it was 3% of a learning run at 1,000
        // variables, issue #21).
        let (pw, nw) = (s_pos.words_mut(), s_neg.words_mut());
        for i in 0..self.n.div_ceil(64) {
            let (mut p, mut g) = (0u64, 0u64);
            for b in 0..(self.n - 64 * i).min(64) {
                let c = self.succ_true(64 * i + b);
                p |= u64::from(n_s - c <= k_s) << b;
                g |= u64::from(c <= k_s) << b;
            }
            pw[i] = p & !self.effect.set.word(i);
            nw[i] = g & !self.effect.clear.word(i);
        }
        (s_pos, s_neg)
    }

    /// Whether every literal of `S` holds in `f`.
    pub(super) fn violates_no_literal(&self, f: &State) -> bool {
        self.s_pos.is_subset(f) && !self.s_neg.intersects(f)
    }

    /// The literals of `S` a failure violates; where it violates none,
    /// with exact labels, the pair every such failure is read by
    /// ([`Self::best_pair`]) if `f` has neither of its variables. (Each
    /// failure's own first pair where the current `G` held, before session
    /// 14, named incidental pairs, and a `G` that took one of them made
    /// the rest unexplained.) `None`: nothing explains it (a flaky skill,
    /// or a disjunction of more).
    pub(super) fn violation(&self, f: &State) -> Option<Bits> {
        let pos = self.s_pos.and_not(f);
        let neg = self.s_neg.and(f);
        if pos.none() && neg.none() {
            // Exact labels: a failure where all of `S` held, with both
            // variables of the pair false, names it: the condition's
            // disjunction, not a flaky skill.
            return self
                .pair
                .filter(|&(v, w)| !f.get(v) && !f.get(w))
                .map(|(v, w)| {
                    literal_set(
                        self.n,
                        &Bits::from_indices(self.n, [v, w]),
                        &Bits::zeros(self.n),
                    )
                });
        }
        Some(literal_set(self.n, &pos, &neg))
    }

    fn rebuild_violations(&mut self) {
        self.pair = self.best_pair();
        let mut violations = BTreeMap::new();
        let (mut unexplained, mut paired) = (0, 0);
        for f in &self.failures {
            match self.violation(f) {
                None => unexplained += 1,
                Some(v) => {
                    paired += usize::from(self.violates_no_literal(f));
                    *violations.entry(v).or_insert(0) += 1;
                }
            }
        }
        self.violations = violations;
        self.unexplained = unexplained;
        self.paired = paired;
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
        for (v, &failures) in &self.violations {
            for l in v.ones_iter().filter(|&l| l >= n) {
                neg_support[l - n] += failures;
            }
        }
        // With exact outcomes and no failure that nothing explains (no sign
        // of a flaky skill), one failure is proof: a single one suffices.
        let neg_needed = if self.noise == 0.0 && self.unexplained == 0 {
            1
        } else {
            NEGATIVE_SUPPORT
        };
        let mut weak = Bits::zeros(2 * n);
        let mut excluded = Bits::zeros(2 * n);
        for (v, &c) in neg_support.iter().enumerate() {
            if c > 0 && c < DISJUNCTION_SUPPORT {
                weak.set(n + v, true);
            }
            if c > 0 && c < neg_needed {
                excluded.set(n + v, true);
            }
        }
        let mut sets: Vec<Bits> = Vec::with_capacity(self.violations.len());
        let mut unsupported = 0;
        for v in self.violations.keys() {
            if v.and_not(&weak).none() {
                unsupported += 1;
            }
            let kept = v.and_not(&excluded);
            if kept.any() {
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
    pub(super) fn succ_true(&self, v: usize) -> usize {
        self.succ_counts.get(v).map_or(0, |&c| c as usize)
    }

    /// In how many recorded failures `v` was true.
    pub(super) fn fail_true(&self, v: usize) -> usize {
        self.fail_counts.get(v).map_or(0, |&c| c as usize)
    }

    fn set_conj(&mut self, conj: Cube) {
        self.conj_words = CubeWords::of(&conj);
        self.pair_term = self.pair_term_of(&conj);
        self.conj = conj;
    }

    /// `conj` with the pair's variable it holds swapped for the other,
    /// where it holds exactly one of them (`self.pair_term`).
    fn pair_term_of(&self, conj: &Cube) -> Option<Cube> {
        let (v, w) = self.pair?;
        let has = |x: usize| conj.literals().any(|l| l == (x, true));
        let (held, other) = match (has(v), has(w)) {
            (true, false) => (v, w),
            (false, true) => (w, v),
            _ => return None,
        };
        let rest = conj.literals().filter(|&(x, _)| x != held);
        Some(Cube::from_literals(self.n, rest.chain([(other, true)])))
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
        let (in_ok, in_fail) = (math::ln(1.0 - rate), math::ln(rate));
        let (out_ok, out_fail) = (math::ln(eps), math::ln(1.0 - eps));
        // With the pair's second term, where either term holds.
        let score = |c: &Cube| {
            let term = self.pair_term_of(c);
            let holds = |s: &State| c.holds(s) || term.as_ref().is_some_and(|t| t.holds(s));
            let a = self.successes.iter().filter(|s| holds(s)).count() as f64;
            let b = self.failures.iter().filter(|f| holds(f)).count() as f64;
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
        // Errors are not alike. A failure where the condition holds is a
        // flaky skill's failure rate; a success where it does not hold is
        // only label noise, as for `S` (a flaky skill cannot succeed
        // outside its condition). A disjunction leaving more successes
        // uncovered than noise explains is no condition of the skill, however
        // many failures the conjunction leaves unexplained: shed's flaky
        // `cut_wood` (`gloves_on & (have_saw | have_axe)`) became `fire`,
        // true in one success of ten, and the agent looped.
        let k_s = tolerated(self.successes.len(), self.noise);
        if disj_errors < conj_errors && self.disj.any() && uncovered <= k_s {
            self.mode = Mode::Disjunction;
        }
    }
}

/// A literal set over `2n` bits (`v`: the literal `v`, `n + v`: `!v`) as
/// variable words `(word, positive, negative)` with a nonzero part,
/// ascending, each part within `pos` (`neg`).
///
/// Read on whole words (the negative half shifted back by `n` bits): it
/// is asked of every required violation after every observation, and
/// placing each literal by a search in the list was 6% of a learning run
/// at 1,000 variables (issue #21).
fn split_literal_words(n: usize, lits: &Bits, pos: &Bits, neg: &Bits) -> Vec<(u32, u64, u64)> {
    let lw = lits.words();
    let at = |i: usize| lw.get(i).copied().unwrap_or(0);
    let (q, r) = (n / 64, n % 64);
    let mut out: Vec<(u32, u64, u64)> = Vec::new();
    for i in 0..n.div_ceil(64) {
        // Variables 64i.. of either half: bits 64i.. and n + 64i...
        let live = if i == q { (1u64 << r) - 1 } else { u64::MAX };
        let p = at(i) & live;
        let g = if r == 0 {
            at(i + q)
        } else {
            (at(i + q) >> r) | (at(i + q + 1) << (64 - r))
        } & live;
        let e = (i as u32, p & pos.word(i), g & neg.word(i));
        if e.1 | e.2 != 0 {
            out.push(e);
        }
    }
    out
}

/// [`split_literal_words`] literal by literal, as it was (the test's
/// reference).
#[cfg(test)]
fn split_literal_words_reference(
    n: usize,
    lits: &Bits,
    pos: &Bits,
    neg: &Bits,
) -> Vec<(u32, u64, u64)> {
    let mut out: Vec<(u32, u64, u64)> = Vec::new();
    let mut add = |v: usize, positive: bool| {
        let w = (v / 64) as u32;
        let bit = 1u64 << (v % 64);
        let at = match out.binary_search_by_key(&w, |e| e.0) {
            Ok(i) => i,
            Err(i) => {
                out.insert(i, (w, 0, 0));
                i
            }
        };
        if positive {
            out[at].1 |= bit;
        } else {
            out[at].2 |= bit;
        }
    };
    for l in lits.ones_iter() {
        if l < n {
            add(l, true);
        } else {
            add(l - n, false);
        }
    }
    for e in &mut out {
        e.1 &= pos.word(e.0 as usize);
        e.2 &= neg.word(e.0 as usize);
    }
    out.retain(|e| e.1 | e.2 != 0);
    out
}

#[cfg(test)]
mod tests {
    use super::super::{Frequency, Mode, VersionSpaceSkill};
    use crate::ir::{Bits, Condition, Cube, Effect};

    /// The literal sets split on words against the literal-by-literal
    /// split, on random literal sets and boundaries (widths on and off word
    /// boundaries, dense and sparse literal sets).
    #[test]
    fn split_on_words_is_the_literal_by_literal_split() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
        for case in 0..2_000 {
            let n = [1, 7, 63, 64, 65, 127, 128, 129, 300, 1000][case % 10];
            let density = [0.01, 0.1, 0.5, 0.9][case / 10 % 4];
            let mut random =
                |len: usize| Bits::from_indices(len, (0..len).filter(|_| rng.gen_bool(density)));
            let lits = random(2 * n);
            let pos = random(n);
            let neg = random(n);
            let mut lits_sparse = lits.clone();
            lits_sparse.compact();
            for l in [&lits, &lits_sparse] {
                assert_eq!(
                    super::split_literal_words(n, l, &pos, &neg),
                    super::split_literal_words_reference(n, l, &pos, &neg),
                    "case {case}, n {n}"
                );
            }
        }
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
    fn a_negative_literal_is_supported_by_failures_not_by_distinct_sets() {
        // take_axe: pre shed & axe_back & !have_axe, effect have_axe &
        // !axe_back. Two failures in different states (x3 differs) violate
        // the same literal set of `S`, {!have_axe}: two failures support
        // the literal, as two distinct sets would. (Counted as one set, the
        // literal stayed excluded as if one noisy failure had shown it, and
        // the second failure, not a new set, did not even re-solve `G`.)
        // With a label-noise rate one failure may be noise; with exact
        // outcomes and no failure nothing explains, one is proof.
        let (n, shed, axe_back, have_axe, x3) = (5, 0, 1, 2, 3);
        let effect = Effect::from_literals(n, [(have_axe, true), (axe_back, false)]);
        let st = |v: &[usize]| Bits::from_indices(n, v.iter().copied());
        let cube = |l: &[(usize, bool)]| {
            Some(Condition::from_cube(Cube::from_literals(
                n,
                l.iter().copied(),
            )))
        };
        let both = cube(&[(shed, true), (axe_back, true)]);
        let all = cube(&[(shed, true), (axe_back, true), (have_axe, false)]);
        for noise in [0.002, 0.0] {
            let mut k = VersionSpaceSkill::new(n, &effect, noise);
            let freq = Frequency::new(n);
            for s in [
                &[shed, axe_back][..],
                &[shed, axe_back, x3],
                &[shed, axe_back, 4],
            ] {
                k.observe(&st(s), true, &freq);
            }
            k.observe(&st(&[axe_back]), false, &freq);
            k.observe(&st(&[shed]), false, &freq);
            assert_eq!(k.hypothesis(), both);
            k.observe(&st(&[shed, axe_back, have_axe]), false, &freq);
            if noise > 0.0 {
                assert_eq!(k.hypothesis(), both, "one failure: maybe noise");
                k.observe(&st(&[shed, axe_back, have_axe, x3]), false, &freq);
                assert_eq!(k.hypothesis(), all, "two failures: the literal is needed");
            } else {
                assert_eq!(k.hypothesis(), all, "exact outcomes: one failure is proof");
            }
        }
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
    fn a_disjunction_must_cover_the_successes_of_a_flaky_skill() {
        // shed's cut_wood, `gloves_on & (have_saw | have_axe)`, `fail 0.2`:
        // its training samples of seed 2, replayed. The flaky failures left
        // the conjunction more errors than a disjunction of `fire`, true in
        // one success of ten, so `fire` became the condition. A success
        // outside the condition is only label noise: no such disjunction.
        let n = 11;
        let (gloves_on, fire) = (1, 9);
        let effect = Effect::from_literals(n, [(6, true)]);
        let mut k = VersionSpaceSkill::new(n, &effect, 0.002);
        let st = |v: &[usize]| Bits::from_indices(n, v.iter().copied());
        let freq = Frequency::new(n);
        let samples: [(&[usize], bool); 30] = [
            (&[0, 2, 3], false),
            (&[4, 5], false),
            (&[4, 5, 10], false),
            (&[0, 4, 5, 10], false),
            (&[0, 4, 5, 8, 10], false),
            (&[0, 4, 5], false),
            (&[0, 1, 4, 5], false),
            (&[0, 1, 4, 5, 8], false),
            (&[0, 1, 2, 5, 8], true),
            (&[0, 2, 5], false),
            (&[0, 2, 5, 8, 10], false),
            (&[0, 1, 4, 5, 8, 10], false),
            (&[0, 1, 2, 5, 8, 9, 10], true),
            (&[0, 1, 3, 4, 8], true),
            (&[0, 1], false),
            (&[0, 1], false),
            (&[0, 1, 8], false),
            (&[0, 1, 7, 8], false),
            (&[0, 1, 2, 3, 7, 8], true),
            (&[0, 1, 2, 5], true),
            (&[0, 1, 2, 5], true),
            (&[0, 1, 2, 5], false),
            (&[0, 1, 2, 3, 8], true),
            (&[0, 1, 3, 4], true),
            (&[0, 1, 3, 4], false),
            (&[1, 4, 5, 8, 10], false),
            (&[0, 1, 4, 5, 8, 10], false),
            (&[0, 1, 2, 5, 8, 10], false),
            (&[0, 1, 3, 4, 7, 8, 10], false),
            (&[0, 1, 3, 4, 8, 10], true),
        ];
        for (s, ok) in samples {
            k.observe(&st(s), ok, &freq);
        }
        assert_eq!(k.mode(), Mode::Conjunction);
        let c = k.hypothesis().expect("a hypothesis");
        assert!(c.cubes.iter().all(|q| q.value_of(fire).is_none()), "{c:?}");
        assert!(
            c.cubes.iter().all(|q| q.value_of(gloves_on) == Some(true)),
            "{c:?}"
        );
    }
}
