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

use crate::ir::hash::FastMap;
use crate::ir::{Condition, Cube, EffectWords, SkillId, State};
use crate::library::{ConditionModel, SkillLibrary, SkillRef};
use std::cmp::Reverse;
use std::collections::{BTreeSet, BinaryHeap};

/// Default work budget of one search: units are "one skill looked at"
/// (a successor tried, or one skill's relaxed cost in an estimate). About
/// 20,000 expanded states on a 15-skill domain in A* with h-max; a few
/// hundred milliseconds of a debug build at worst.
pub const DEFAULT_WORK_BUDGET: usize = 3_000_000;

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

/// A fact is a literal: `2 * variable + value`.
type Fact = u32;

const INF: u32 = u32::MAX;

/// One primitive as the relaxed estimate sees it: its believed condition
/// as alternatives of facts (`None`: no condition, always applicable) and
/// the facts its effect makes true.
struct Relaxed {
    id: SkillId,
    alternatives: Option<Vec<Vec<Fact>>>,
    adds: Vec<Fact>,
    effect: EffectWords,
}

/// Which estimate and weight a phase uses.
#[derive(Clone, Copy)]
enum Estimate {
    /// h-max, f = g + h: admissible, so A* returns a shortest plan.
    Max,
    /// h-add, f = g + 2h: not admissible, far better informed.
    Add,
}

/// The search over one library and model, for one goal.
pub struct Search<'a> {
    model: &'a dyn ConditionModel,
    /// (skill, state) pairs the agent also believes fail: steps it has
    /// seen fail there this episode while its model still says they
    /// succeed (a learner's wrong hypothesis).
    refuted: &'a [(SkillId, State)],
    actions: Vec<Relaxed>,
    goal: Cube,
    goal_facts: Vec<Fact>,
    num_facts: usize,
    budget: usize,
    pub stats: SearchStats,
    /// Scratch costs of the estimate, one per fact.
    cost: Vec<u32>,
    /// The costs of the facts in the state where every variable is false.
    all_false: Vec<u32>,
    /// Per fact, the actions (indices into `actions`, ascending, each once)
    /// whose believed condition reads it: when the fact's cost falls, only
    /// they can change anything.
    readers: Vec<Vec<u32>>,
    /// Scratch of the estimate, one bit per action: whether a fact it reads
    /// got cheaper since it was last evaluated (whole words, so a round
    /// skips 64 clean actions at a time).
    dirty: Vec<u64>,
}

fn facts_of(c: &Cube) -> Vec<Fact> {
    c.literals()
        .map(|(v, val)| (2 * v + usize::from(val)) as Fact)
        .collect()
}

impl<'a> Search<'a> {
    /// A search towards `goal` over `library`'s primitives (every
    /// primitive with an effect: the ones in its index), with `budget`
    /// work units.
    pub fn new(
        library: &SkillLibrary,
        model: &'a dyn ConditionModel,
        goal: &Cube,
        budget: usize,
        refuted: &'a [(SkillId, State)],
    ) -> Search<'a> {
        // Ascending ids: successors, and therefore ties, in skill order.
        let ids: BTreeSet<SkillId> = library
            .index()
            .values()
            .flatten()
            .filter_map(|r| match r {
                SkillRef::Primitive(id) => Some(*id),
                SkillRef::Composite(_) => None,
            })
            .collect();
        let actions: Vec<Relaxed> = ids
            .into_iter()
            .map(|id| {
                let alternatives = model
                    .summary(id)
                    .condition
                    .filter(|c: &Condition| !c.is_always())
                    .map(|c| c.cubes.iter().map(facts_of).collect());
                let effect_cube = library.effect(SkillRef::Primitive(id));
                Relaxed {
                    id,
                    alternatives,
                    adds: facts_of(effect_cube),
                    effect: library.primitive_effect_change(id).clone(),
                }
            })
            .collect();
        let num_facts = 2 * library.num_vars();
        let mut readers: Vec<Vec<u32>> = vec![Vec::new(); num_facts];
        for (i, a) in actions.iter().enumerate() {
            for &f in a.alternatives.iter().flatten().flatten() {
                let r = &mut readers[f as usize];
                if r.last() != Some(&(i as u32)) {
                    r.push(i as u32);
                }
            }
        }
        let dirty = vec![0u64; actions.len().div_ceil(64)];
        Search {
            model,
            refuted,
            actions,
            goal: goal.clone(),
            goal_facts: facts_of(goal),
            num_facts,
            budget,
            stats: SearchStats::default(),
            cost: vec![INF; num_facts],
            all_false: (0..num_facts)
                .map(|f| if f % 2 == 0 { 0 } else { INF })
                .collect(),
            readers,
            dirty,
        }
    }

    /// The relaxed estimate of `s` (`INF`: the goal is unreachable even
    /// when nothing is ever deleted, so it is unreachable).
    fn estimate(&mut self, s: &State, kind: Estimate) -> u32 {
        let n = self.num_facts / 2;
        // Every variable false, then the true ones: a copy and a pass over
        // the state's ones instead of a pass over every variable.
        self.cost.copy_from_slice(&self.all_false);
        for v in s.ones_iter() {
            self.cost[2 * v] = INF;
            self.cost[2 * v + 1] = 0;
        }
        self.stats.work += n / 16 + 1;
        let agg = |cost: &[u32], facts: &[Fact]| -> u32 {
            let mut acc = 0u32;
            for &f in facts {
                let c = cost[f as usize];
                if c == INF {
                    return INF;
                }
                acc = match kind {
                    Estimate::Max => acc.max(c),
                    Estimate::Add => acc.saturating_add(c),
                };
            }
            acc
        };
        // Rounds of relaxation in skill order until nothing improves
        // (Bellman-Ford on the fact graph; in order, most costs settle in
        // the first rounds). An action none of whose facts got cheaper
        // since it was last evaluated would compute the same cost and
        // improve nothing, so only dirty actions are evaluated: the costs
        // after every action, the rounds and the work counted are those of
        // evaluating every action in every round (a search's result
        // depends on the work, through its budget), at the cost of what
        // changes (issue #21: at 300 variables three quarters of a run was
        // this loop).
        let len = self.actions.len();
        self.dirty.fill(!0);
        if len % 64 != 0 {
            if let Some(last) = self.dirty.last_mut() {
                *last = (1u64 << (len % 64)) - 1;
            }
        }
        loop {
            let mut changed = false;
            let mut from = 0;
            // In skill order: an action dirtied by an earlier one in this
            // round is evaluated in this round, one before it in the next.
            while let Some(i) = next_dirty(&self.dirty, from) {
                from = i + 1;
                self.dirty[i / 64] &= !(1u64 << (i % 64));
                let a = &self.actions[i];
                let c = match &a.alternatives {
                    None => 0,
                    Some(alts) => alts
                        .iter()
                        .map(|cube| agg(&self.cost, cube))
                        .min()
                        .unwrap_or(INF),
                };
                if c == INF {
                    continue;
                }
                let next = c.saturating_add(1);
                for &f in &a.adds {
                    if next < self.cost[f as usize] {
                        self.cost[f as usize] = next;
                        changed = true;
                        for &r in &self.readers[f as usize] {
                            self.dirty[r as usize / 64] |= 1u64 << (r % 64);
                        }
                    }
                }
            }
            self.stats.work += self.actions.len();
            if !changed {
                break;
            }
        }
        agg(&self.cost, &self.goal_facts)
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
        // Node table: state, parent node, the skill that led here, g.
        let mut states: Vec<State> = vec![start.clone()];
        let mut parent: Vec<(u32, SkillId)> = vec![(u32::MAX, 0)];
        let mut g: Vec<u32> = vec![0];
        // Lookups only (never iterated): state → node number.
        let mut seen: FastMap<State, u32> = FastMap::default();
        seen.insert(start.clone(), 0);
        let h0 = self.estimate(start, kind);
        if h0 == INF {
            return Err(SearchFailed::Unreachable);
        }
        // The estimate of each node, computed once.
        let mut hs: Vec<u32> = vec![h0];
        // (f, h, node number): the smallest first, so ties go to the
        // estimate closest to the goal, then to the node made first.
        let mut open: BinaryHeap<Reverse<(u64, u32, u32, u32)>> = BinaryHeap::new();
        open.push(Reverse((weight * u64::from(h0), h0, 0, 0)));
        while let Some(Reverse((_, _, node, g_then))) = open.pop() {
            let node = node as usize;
            if g_then != g[node] {
                continue; // a better path reached it since
            }
            if self.goal.holds(&states[node]) {
                let mut plan = Vec::new();
                let mut at = node;
                while parent[at].0 != u32::MAX {
                    plan.push(parent[at].1);
                    at = parent[at].0 as usize;
                }
                plan.reverse();
                return Ok(plan);
            }
            if self.stats.work >= limit {
                return Err(SearchFailed::Budget);
            }
            self.stats.expanded += 1;
            self.stats.work += self.actions.len();
            let g_next = g[node] + 1;
            let successors: Vec<(SkillId, State)> = {
                let s = &states[node];
                self.actions
                    .iter()
                    // A step that changes nothing is never part of a
                    // shortest plan; one the agent believes fails is not
                    // applicable.
                    .filter(|a| {
                        !a.effect.holds_in(s)
                            && !self.model.fails_in(a.id, s)
                            && !self.refuted.iter().any(|(k, at)| *k == a.id && at == s)
                    })
                    .map(|a| {
                        let mut next = s.clone();
                        a.effect.apply(&mut next);
                        (a.id, next)
                    })
                    .collect()
            };
            for (id, next) in successors {
                let idx = match seen.get(&next).copied() {
                    Some(k) if g[k as usize] <= g_next => continue,
                    Some(k) => {
                        g[k as usize] = g_next;
                        parent[k as usize] = (node as u32, id);
                        k
                    }
                    None => {
                        let k = states.len() as u32;
                        seen.insert(next.clone(), k);
                        states.push(next);
                        parent.push((node as u32, id));
                        g.push(g_next);
                        k
                    }
                };
                if hs.len() <= idx as usize {
                    let h = self.estimate(&states[idx as usize], kind);
                    hs.push(h);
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

/// The first set bit at or after `from` in `words`.
fn next_dirty(words: &[u64], from: usize) -> Option<usize> {
    let mut w = from / 64;
    let mut bits = words.get(w)? & (!0u64 << (from % 64));
    loop {
        if bits != 0 {
            return Some(w * 64 + bits.trailing_zeros() as usize);
        }
        w += 1;
        bits = *words.get(w)?;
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
    let mut search = Search::new(library, model, goal, budget, refuted);
    let r = search.run(s);
    (r, search.stats)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ir::SkillId;
    use crate::library::KnownConditions;
    use crate::sim::{rng_for, Simulator};

    /// The estimate as first written: every action in every round.
    fn every_action_every_round(search: &mut Search, s: &State, kind: Estimate) -> u32 {
        let n = search.num_facts / 2;
        let mut cost = vec![INF; search.num_facts];
        for v in 0..n {
            cost[2 * v + usize::from(s.get(v))] = 0;
        }
        search.stats.work += n / 16 + 1;
        let agg = |cost: &[u32], facts: &[Fact]| -> u32 {
            let mut acc = 0u32;
            for &f in facts {
                let c = cost[f as usize];
                if c == INF {
                    return INF;
                }
                acc = match kind {
                    Estimate::Max => acc.max(c),
                    Estimate::Add => acc.saturating_add(c),
                };
            }
            acc
        };
        loop {
            let mut changed = false;
            for a in &search.actions {
                let c = match &a.alternatives {
                    None => 0,
                    Some(alts) => alts.iter().map(|c| agg(&cost, c)).min().unwrap_or(INF),
                };
                if c == INF {
                    continue;
                }
                for &f in &a.adds {
                    if c + 1 < cost[f as usize] {
                        cost[f as usize] = c + 1;
                        changed = true;
                    }
                }
            }
            search.stats.work += search.actions.len();
            if !changed {
                break;
            }
        }
        agg(&cost, &search.goal_facts)
    }

    #[test]
    fn the_estimate_and_its_work_are_those_of_evaluating_every_action() {
        // Skills listed in every order relative to what they need (the
        // kitchen's deletes and negative conditions, random100-all's
        // chains), estimates from the states of noisy random walks: the
        // dirty-action estimate must give the same value and count the
        // same work, since the search's budget depends on it.
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        for file in [
            "tests/fixtures/domains/kitchen.hpd",
            "examples/random100-all.hpd",
        ] {
            let d = crate::lower::load(&root.join(file), &[])
                .expect("loads")
                .domain;
            let library = SkillLibrary::primitives_only(&d);
            let model = KnownConditions { domain: &d };
            for goal in d.curriculum.iter().chain(d.goal.as_ref()) {
                let mut a = Search::new(&library, &model, goal, DEFAULT_WORK_BUDGET, &[]);
                let mut b = Search::new(&library, &model, goal, DEFAULT_WORK_BUDGET, &[]);
                let mut sim = Simulator::new(&d, 7);
                sim.set_state(&d.start);
                let mut rng = rng_for(7, 1);
                let prims: Vec<SkillId> = d.primitives().collect();
                for step in 0..60 {
                    use rand::Rng;
                    let k = prims[rng.gen_range(0..prims.len())];
                    let s = sim.step_in_place(k).expect("a primitive").clone();
                    let kind = if step % 2 == 0 {
                        Estimate::Max
                    } else {
                        Estimate::Add
                    };
                    let want = every_action_every_round(&mut b, &s, kind);
                    assert_eq!(a.estimate(&s, kind), want, "{file}");
                    assert_eq!(a.stats.work, b.stats.work, "{file}");
                }
            }
        }
    }
}
