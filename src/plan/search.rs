//! A complete heuristic search over primitive skills (`--planner search`):
//! the shortest plan the agent can find, within a budget, from a state to
//! a goal under what it *believes* — the [`ConditionModel`]'s conditions
//! (known: the file's; learning: the current hypothesis) and the known
//! effects, noise and `fail` ignored.
//!
//! What it is for: Algorithm 1 (regression on the closest skill) assumes
//! goals stay achieved. With deletes and negative conditions that is not
//! so, and it loops or takes long detours (issue #17); after a noise flip
//! it replans into take/return oscillations. A search over states does
//! not care: it is A* with the admissible h-max estimate first (optimal
//! plans on small domains), then, if that runs out of its half of the
//! budget, weighted A* with h-add (short plans, found fast, on large
//! ones). Relaxed reachability (the h estimate of the start) proves a
//! goal unreachable under the belief at once in the common case.
//!
//! What it must never do: look at the simulator's truth (applicability is
//! [`ConditionModel::fails_in`], the estimate the model's
//! [`ConditionModel::summary`]), iterate a hash map (the state table is
//! lookups only; the open list is ordered by (f, h, node number), so ties
//! go the same way on every run), or run past its work budget (a
//! 10,000-variable domain gets an answer — possibly "out of budget" — in
//! bounded time; the caller then plans hierarchically).

use crate::ir::{Cube, SkillId, State};
use crate::library::{ConditionModel, SkillLibrary};
use std::cmp::Reverse;

/// Default work budget of one search: units are "one skill looked at"
/// (a successor tried, or one skill's relaxed cost in an estimate). About
/// 20,000 expanded states on a 15-skill domain in A* with h-max; a few
/// hundred milliseconds of a debug build at worst.
pub const DEFAULT_WORK_BUDGET: usize = 3_000_000;

/// Whether a learning search over `steps` primitives and `vars` variables
/// with `budget` defers its estimates (and plans in the goal's cone): one
/// eager expansion estimates every successor at least at one round over
/// every skill; where that is more than A*'s share of the budget, the
/// eager search cannot expand even its start (1,000 variables: ~1.06M
/// units against 300,000). None of the shipped examples.
pub fn defers_estimates(steps: usize, vars: usize, budget: usize) -> bool {
    steps.saturating_mul(vars / 16 + 1 + steps) > budget / OPTIMAL_SHARE
}

/// A* with h-max gets one part in this many of the budget: enough for a
/// shortest plan on every fixture domain (at most 110,000 units, kitchen),
/// while a domain it cannot finish (baking: 1.5 million units without an
/// answer) leaves most of the budget to weighted A*, which finds the
/// optimum there in a few thousand.
const OPTIMAL_SHARE: usize = 10;

/// Why no plan came back.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SearchFailed {
    /// The work budget ran out first.
    Budget,
    /// No plan exists under the agent's belief (every reachable state was
    /// seen, or the relaxed estimate is infinite at the start).
    Unreachable,
}

/// What one search cost.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SearchStats {
    /// States taken off the open list and expanded.
    pub expanded: usize,
    /// Work units spent ([`DEFAULT_WORK_BUDGET`]).
    pub work: usize,
}

use super::nodes::Reached;
use super::relaxed::{Aggregate, Cone, Fact, INF};
use scratch::Scratch;

#[path = "search/scratch.rs"]
mod scratch;

#[path = "search/prepared.rs"]
mod prepared;
use prepared::facts_of;
pub use prepared::Prepared;

/// Which estimate and weight a phase uses.
#[derive(Clone, Copy)]
enum Estimate {
    /// h-max, f = g + h: admissible, so A* returns a shortest plan.
    Max,
    /// h-add, f = g + 2h: not admissible, far better informed.
    Add,
}

impl Estimate {
    fn aggregate(self) -> Aggregate {
        match self {
            Estimate::Max => Aggregate::Max,
            Estimate::Add => Aggregate::Add,
        }
    }
}

/// The search over one library and model, for one goal.
pub struct Search<'a> {
    model: &'a dyn ConditionModel,
    /// (skill, state) pairs the agent also believes fail: steps it has
    /// seen fail there this episode while its model still says they
    /// succeed (a learner's wrong hypothesis).
    refuted: &'a [(SkillId, State)],
    prepared: &'a mut Prepared,
    goal: Cube,
    goal_facts: Vec<Fact>,
    /// The skills the goal's estimate depends on, when the relaxation is
    /// forward ([`Relaxation::cone`]).
    cone: Option<Cone>,
    /// Successors are estimated when taken off the open list, and an
    /// estimate counts the cone it reads ([`Relaxation::estimate_cone`]):
    /// while conditions are learned, on a domain where one eager expansion
    /// would spend more than A*'s share of the budget (every primitive is
    /// believed to run anywhere before its first success, so every one is
    /// a successor). Elsewhere the eager search is kept as it was: the
    /// same plans on every shipped example.
    deferred: bool,
    /// Only the goal's cone is expanded: per step, whether it is in it. A
    /// step outside the cone makes no fact that the goal or any condition
    /// of the cone reads, so removing it from a plan leaves a plan (one
    /// step shorter): no shortest plan uses one, and none is needed to
    /// reach the goal. With a model whose answers are fixed for the run
    /// the conditions are the stated ones; while conditions are learned,
    /// the believed ones of this view (the model's summaries, which the
    /// estimate reads too), fixed for one search. Every primitive is
    /// believed to run anywhere before its first success, so every one
    /// was a successor of every node, for goals whose cone is a few dozen
    /// skills (issue #21, 1,000 variables). A learner may read more of a
    /// state than its summary says (a skill never seen succeed fails in
    /// the very states it failed in; a refuted step fails in its state):
    /// where a cone step is believed to fail although its summary holds,
    /// a step outside the cone may lead out of that state, so that node
    /// expands every step.
    /// Work is still counted in the reference formulation's units (every
    /// step per expansion, every skill per estimate round), so a search
    /// ends within the budget where it did for the same expansions. At
    /// 100,000 variables an expansion scanned every step and made, hashed
    /// and estimated a successor of each of the ~14,000 applicable at the
    /// start, for goals whose cone is a few dozen skills (issue #21).
    in_cone: Option<Vec<bool>>,
    /// With `in_cone`: the cone's steps, ascending (what an expansion
    /// scans).
    scanned: Option<Vec<u32>>,
    /// Whether the cone is used: with a fixed model, and while conditions
    /// are learned where estimates are deferred (1,000 variables and up).
    /// On the shipped examples (eager estimates) the learning cone changed
    /// which of equally short plans came first, and with it what was
    /// learned: random100-all 10/10 reached → 9/10, garden plan 14.6 →
    /// 15.5 (`--runs 10`, issue #21, seventh pass), so they keep every
    /// step.
    prune: bool,
    budget: usize,
    /// Work is exact until it reaches the whole budget; past that it is a
    /// lower bound (see [`Search::best_first`]).
    pub stats: SearchStats,
    /// Tests: every successor estimated, every estimate over every skill
    /// (the formulation the shortcuts must agree with).
    #[cfg(test)]
    plain: bool,
}

impl<'a> Search<'a> {
    /// A search towards `goal` over `prepared`'s primitives (made from the
    /// same `model`), with `budget` work units.
    pub fn new(
        prepared: &'a mut Prepared,
        model: &'a dyn ConditionModel,
        goal: &Cube,
        budget: usize,
        refuted: &'a [(SkillId, State)],
    ) -> Search<'a> {
        let goal_facts = facts_of(goal);
        let prepared_fixed = prepared.fixed.is_some();
        let deferred = prepared.fixed.is_none()
            && defers_estimates(prepared.steps.len(), prepared.relaxation.num_vars(), budget);
        // Deferred, every estimate goes through the goal's cone, forward
        // or not.
        let cone = if deferred {
            Some(prepared.relaxation.cone_of(&goal_facts))
        } else {
            prepared.relaxation.cone(&goal_facts)
        };
        // While conditions are learned and every successor is estimated,
        // the next search over this view (the next failed step's) is
        // mostly towards the same goal from nearby states: its estimates
        // are kept. Deferred estimates read a cone of a few dozen skills,
        // cheaper than a lookup; a fixed model's view lives for a run of
        // many goals.
        if prepared.fixed.is_none() && !deferred {
            prepared.scratch.memo.keep_for(&goal_facts);
        } else {
            prepared.scratch.memo.off();
        }
        // Learning too (the cone of the believed conditions of this view):
        // see `in_cone`.
        let (in_cone, scanned) = {
            let of_goal;
            let c = match &cone {
                Some(c) => c,
                None => {
                    of_goal = prepared.relaxation.cone_of(&goal_facts);
                    &of_goal
                }
            };
            let mut mark = vec![false; prepared.steps.len()];
            for &i in c.skills() {
                mark[i as usize] = true;
            }
            (Some(mark), Some(c.skills().to_vec()))
        };
        Search {
            model,
            refuted,
            prepared,
            goal: goal.clone(),
            goal_facts,
            cone,
            deferred,
            in_cone,
            scanned,
            prune: prepared_fixed || deferred,
            budget,
            stats: SearchStats::default(),
            #[cfg(test)]
            plain: false,
        }
    }

    /// The shortest plan found from `start`: A* with h-max on a tenth of
    /// the budget, then weighted A* with h-add on what is left. `Ok(vec![])`
    /// when the goal holds in `start`.
    pub fn run(&mut self, start: &State) -> Result<Vec<SkillId>, SearchFailed> {
        if self.goal.holds(start) {
            return Ok(Vec::new());
        }
        let total = self.budget;
        match self.best_first(start, Estimate::Max, total / OPTIMAL_SHARE) {
            Err(SearchFailed::Budget) => {}
            done => return done,
        }
        let left = total.saturating_sub(self.stats.work);
        self.best_first(start, Estimate::Add, self.stats.work + left)
    }

    /// One best-first search until `limit` total work units.
    ///
    /// The budget is checked when a node is taken off the open list, so the
    /// expansion that crosses it still estimates every new successor, and
    /// on a domain of 100,000 variables one expansion has thousands (each
    /// estimate reads every skill). Past the whole budget, though, the
    /// next node taken off is the last: a goal gives its plan, anything else
    /// "out of budget". So once the work reaches both `limit` and the whole
    /// budget, a new successor that is not a goal (estimate 0 exactly when
    /// the goal holds) goes on the open list *pending*, at the smallest key
    /// its estimate could give (1); a pending node reaching the top of the
    /// list is estimated then, and only when it could come before the best
    /// goal node on the list. The node taken off last, and so the result,
    /// is the same as estimating every successor; the work counted is then
    /// a lower bound of what that would count.
    fn best_first(
        &mut self,
        start: &State,
        kind: Estimate,
        limit: usize,
    ) -> Result<Vec<SkillId>, SearchFailed> {
        let weight = match kind {
            Estimate::Max => 1u64,
            Estimate::Add => 2,
        };
        let agg = kind.aggregate();
        #[cfg(test)]
        if self.plain {
            self.cone = None;
        }
        #[cfg(test)]
        let plain = self.plain;
        #[cfg(not(test))]
        let plain = false;
        if !self.prune || plain {
            self.in_cone = None;
            self.scanned = None;
        }
        let Search {
            model,
            refuted,
            prepared,
            goal,
            goal_facts,
            cone,
            deferred,
            in_cone,
            scanned,
            budget,
            stats,
            ..
        } = self;
        let Prepared {
            steps,
            effects,
            relaxation,
            fixed,
            believed,
            readers,
            one_word,
            scratch,
            ..
        } = &mut **prepared;
        let believed = &believed[..];
        let Scratch {
            nodes,
            hs,
            pending,
            open,
            applicable,
            applicable_at,
            memo,
        } = scratch;
        // (Tests: the plain formulation computes every estimate.)
        let remember = memo.is_on() && !plain;
        let max = matches!(kind, Estimate::Max);
        let (fixed, readers, one_word) = (&*fixed, &*readers, &one_word[..]);
        let mut refuted_here: Vec<SkillId> = Vec::new();
        let effects = &effects[..];
        let goal_words: Vec<(usize, u64, u64)> = goal
            .mask
            .nonzero_words()
            .map(|(i, m)| (i, m, goal.values.word(i)))
            .collect();
        let lazy = !plain && *deferred;
        let in_cone = in_cone.as_deref();
        // The steps an expansion looks at: the goal's cone when pruned.
        let every: Vec<u32>;
        let scanned: &[u32] = match scanned {
            Some(list) => list,
            None => {
                every = (0..steps.len() as u32).collect();
                &every
            }
        };
        let mut estimate = |s: &State, stats: &mut SearchStats| -> u32 {
            let remembered = if remember { memo.get(max, s) } else { None };
            let (h, work) = remembered.unwrap_or_else(|| {
                let fresh = match cone {
                    Some(cone) if lazy => relaxation.estimate_cone(cone, s, goal_facts, agg),
                    Some(cone) => relaxation.estimate_in(cone, s, goal_facts, agg),
                    None => relaxation.estimate(s, goal_facts, agg),
                };
                if remember {
                    memo.put(max, s, fresh);
                }
                fresh
            });
            stats.work += work;
            h
        };
        let nodes = scratch_nodes(nodes, start);
        let h0 = estimate(start, stats);
        if h0 == INF {
            return Err(SearchFailed::Unreachable);
        }
        // The estimate of each node, computed once; `pending`: not yet
        // (see above), `hs` holds 1 until it is.
        hs.clear();
        hs.push(h0);
        pending.clear();
        pending.push(false);
        // (f, h, node number): the smallest first, so ties go to the
        // estimate closest to the goal, then to the node made first.
        open.clear();
        open.push(Reverse((weight * u64::from(h0), h0, 0, 0)));
        // The smallest key of a goal node on the open list, once pending
        // nodes exist (then no node is expanded again).
        let mut best_goal: Option<Option<(u64, u32, u32, u32)>> = None;
        applicable.clear();
        // The applicable steps of each expanded node (lookups only).
        applicable_at.clear();
        while let Some(Reverse(key)) = open.pop() {
            let (_, _, node, g_then) = key;
            let node = node as usize;
            if g_then != nodes.g[node] {
                continue; // a better path reached it since
            }
            if pending[node] {
                // Listed unestimated at the smallest key it could have:
                // deferred (`lazy`), or past the whole budget. Estimated
                // now that it is the smallest key.
                let goal_key = if lazy {
                    if stats.work >= limit {
                        return Err(SearchFailed::Budget);
                    }
                    None
                } else {
                    *best_goal.get_or_insert_with(|| {
                        open.iter()
                            .map(|Reverse(k)| *k)
                            .filter(|&(_, h, k, gt)| {
                                h == 0 && !pending[k as usize] && gt == nodes.g[k as usize]
                            })
                            .min()
                    })
                };
                pending[node] = false;
                let h = estimate(nodes.state(node, effects), stats);
                hs[node] = h;
                if h == INF {
                    continue; // a dead end under the belief
                }
                let exact = (
                    u64::from(g_then) + weight * u64::from(h),
                    h,
                    node as u32,
                    g_then,
                );
                if lazy {
                    // Expanded now if the estimate is the bound it was
                    // listed at, else listed again at its exact key.
                    if exact != key {
                        open.push(Reverse(exact));
                        continue;
                    }
                } else {
                    match goal_key {
                        // It comes off after the best goal, which ends the search.
                        Some(best) if exact > best => continue,
                        // A node that is not a goal comes off next (this one,
                        // or one before it): past the budget.
                        _ => return Err(SearchFailed::Budget),
                    }
                }
            }
            if goal.holds(nodes.state(node, effects)) {
                let mut plan = Vec::new();
                let mut at = node;
                while nodes.parent[at].0 != u32::MAX {
                    plan.push(nodes.parent[at].1);
                    at = nodes.parent[at].0 as usize;
                }
                plan.reverse();
                return Ok(plan);
            }
            if stats.work >= limit {
                return Err(SearchFailed::Budget);
            }
            stats.expanded += 1;
            // The reference formulation's units (every step), pruned or
            // not: the budget ends a search after the expansions it did.
            stats.work += steps.len();
            let g_next = nodes.g[node] + 1;
            applicable.clear();
            // With a fixed model a step's applicability reads only the
            // variables of its condition and effect: a node's applicable
            // steps are its parent's, asked again only for the steps that
            // read a variable the last step wrote (`readers`), in the same
            // (step) order. Expanding every step was most of a search at
            // 100,000 variables.
            let derived = match (fixed, nodes.parent[node].0) {
                (Some(known), p) if p != u32::MAX && refuted.is_empty() => {
                    let via = nodes.via(node);
                    let parent_list = applicable_at.get(&p).cloned();
                    parent_list.map(|before| {
                        let s = nodes.state(node, effects);
                        let ask = |i: usize| {
                            !effects[i].holds_in(s)
                                && !known[i]
                                    .as_ref()
                                    .is_some_and(|cubes| !cubes.iter().any(|c| c.holds(s)))
                        };
                        let mut again: Vec<u32> = Vec::new();
                        for &(w, set, clear) in effects[via].words() {
                            let mut bits = set | clear;
                            while bits != 0 {
                                let v = w * 64 + bits.trailing_zeros() as usize;
                                bits &= bits - 1;
                                match in_cone {
                                    Some(mark) => again.extend(
                                        readers.of(v).iter().filter(|&&i| mark[i as usize]),
                                    ),
                                    None => again.extend_from_slice(readers.of(v)),
                                }
                            }
                        }
                        again.sort_unstable();
                        again.dedup();
                        let mut out = Vec::with_capacity(before.len() + again.len());
                        let (mut a, mut b) = (0, 0);
                        while a < before.len() || b < again.len() {
                            let x = before.get(a).copied().unwrap_or(u32::MAX);
                            let y = again.get(b).copied().unwrap_or(u32::MAX);
                            if x < y {
                                out.push(x);
                                a += 1;
                            } else {
                                if ask(y as usize) {
                                    out.push(y);
                                }
                                b += 1;
                                a += usize::from(x == y);
                            }
                        }
                        out
                    })
                }
                _ => None,
            };
            match derived {
                Some(list) => applicable.extend(list.iter().map(|&i| i as usize)),
                None => {
                    let s = nodes.state(node, effects);
                    // The steps refuted in this very state, found once per
                    // expansion rather than per step (up to 64 state
                    // comparisons for each of thousands of steps).
                    refuted_here.clear();
                    refuted_here.extend(refuted.iter().filter(|(_, at)| at == s).map(|p| p.0));
                    let dense = s.dense_words();
                    // Whether step `i` is applicable in `s`, and whether it
                    // is believed to fail there although its believed
                    // condition holds (learning; see `Search::in_cone`).
                    // A step that changes nothing is never part of a
                    // shortest plan; one the agent believes fails is not
                    // applicable.
                    let test = |i: usize| -> (bool, bool) {
                        let a = &steps[i];
                        let done = match (one_word[i], dense) {
                            ((w, set, clear), Some(sw)) if w != u32::MAX => {
                                let x = sw[w as usize];
                                set & !x == 0 && clear & x == 0
                            }
                            _ => effects[i].holds_in(s),
                        };
                        if done {
                            return (false, false);
                        }
                        let fails = match fixed {
                            Some(known) => known[i]
                                .as_ref()
                                .is_some_and(|cubes| !cubes.iter().any(|c| c.holds(s))),
                            None => model.fails_in(a.id, s),
                        } || refuted_here.contains(&a.id);
                        let beyond = fails
                            && fixed.is_none()
                            && believed.get(i).is_some_and(|b| match b {
                                None => true,
                                Some(cubes) => cubes.iter().any(|c| c.holds(s)),
                            });
                        (!fails, beyond)
                    };
                    let mut beyond = false;
                    for &i in scanned {
                        let (ok, past) = test(i as usize);
                        beyond |= past;
                        if ok {
                            applicable.push(i as usize);
                        }
                    }
                    if beyond && in_cone.is_some() {
                        // A cone step the learner refutes here beyond what
                        // its summary says: a step outside the cone may be
                        // the way on, so every step is looked at.
                        applicable.clear();
                        applicable.extend((0..steps.len()).filter(|&i| test(i).0));
                    }
                }
            }
            if fixed.is_some() && refuted.is_empty() {
                applicable_at.insert(node as u32, applicable.iter().map(|&i| i as u32).collect());
            }
            for &step in applicable.iter() {
                let id = steps[step].id;
                let idx = match nodes.reach(node, effects, step, id, g_next) {
                    Reached::Seen(k) if nodes.g[k as usize] <= g_next => continue,
                    Reached::Seen(k) => {
                        nodes.improve(k as usize, node, step, id, g_next);
                        k
                    }
                    Reached::New(k) => k,
                };
                if hs.len() <= idx as usize && lazy {
                    // Listed at the smallest estimate a state where the
                    // goal does not hold can have (1), estimated when
                    // taken off (deferred, see `best_first`); a goal's is 0.
                    let at_goal = nodes.holds_after(node, effects, step, &goal_words);
                    hs.push(u32::from(!at_goal));
                    pending.push(!at_goal);
                } else if hs.len() <= idx as usize {
                    let past_budget = !plain && stats.work >= limit && stats.work >= *budget;
                    if past_budget && !nodes.holds_after(node, effects, step, &goal_words) {
                        hs.push(1);
                        pending.push(true);
                    } else {
                        let h = estimate(nodes.state(idx as usize, effects), stats);
                        hs.push(h);
                        pending.push(false);
                    }
                }
                let h = hs[idx as usize];
                if h == INF {
                    continue; // a dead end under the belief
                }
                let f = u64::from(g_next) + weight * u64::from(h);
                open.push(Reverse((f, h, idx, g_next)));
            }
        }
        Err(SearchFailed::Unreachable)
    }
}

/// The node table of `slot` for a search from `start`, emptied (made the
/// first time).
fn scratch_nodes<'n>(
    slot: &'n mut Option<super::nodes::Nodes>,
    start: &State,
) -> &'n mut super::nodes::Nodes {
    match slot {
        Some(n) => {
            n.reset(start);
            n
        }
        slot => slot.insert(super::nodes::Nodes::new(start)),
    }
}

/// The shortest plan the agent can find from `s` to `goal` under `model`
/// (see [`Search`]), and what it cost.
pub fn search(
    library: &SkillLibrary,
    model: &dyn ConditionModel,
    s: &State,
    goal: &Cube,
    budget: usize,
) -> (Result<Vec<SkillId>, SearchFailed>, SearchStats) {
    search_refuted(library, model, s, goal, budget, &[])
}

/// [`search`], with `refuted` (skill, state) pairs believed to fail too.
pub fn search_refuted(
    library: &SkillLibrary,
    model: &dyn ConditionModel,
    s: &State,
    goal: &Cube,
    budget: usize,
    refuted: &[(SkillId, State)],
) -> (Result<Vec<SkillId>, SearchFailed>, SearchStats) {
    let mut prepared = Prepared::new(library, model);
    search_prepared(&mut prepared, model, s, goal, budget, refuted)
}

/// [`search_refuted`] over primitives prepared beforehand (from the same
/// library and model: [`Prepared::new`]).
pub fn search_prepared(
    prepared: &mut Prepared,
    model: &dyn ConditionModel,
    s: &State,
    goal: &Cube,
    budget: usize,
    refuted: &[(SkillId, State)],
) -> (Result<Vec<SkillId>, SearchFailed>, SearchStats) {
    let mut search = Search::new(prepared, model, goal, budget, refuted);
    let r = search.run(s);
    (r, search.stats)
}

#[cfg(test)]
#[path = "search/tests.rs"]
mod tests;
