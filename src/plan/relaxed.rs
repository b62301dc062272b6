//! The search's relaxed estimate (h-max, h-add): the cost of each fact when
//! nothing is ever deleted, by rounds of relaxation over the skills in
//! skill order until a round improves nothing.
//!
//! What it is for: [`super::search`] computes one estimate per state it
//! generates, and at thousands of variables the estimate was nearly all of
//! a training run (86% at 1,000 variables, 94% at 100,000). A round of the
//! reference formulation evaluates every skill; here a round evaluates only
//! the skills whose condition facts changed since they were last evaluated
//! (in the same round at an earlier position, or in the previous round at a
//! later one), in the same order. A skill whose condition facts did not
//! change computes the same cost as last time, and its effects already
//! cost no more than that, so skipping it changes nothing: every cost, and
//! which rounds changed something, are exactly those of evaluating every
//! skill every round. The work counted (the search's budget) is therefore
//! the same too: `n / 16 + 1` for the reset, plus every skill for each round
//! the reference formulation would run.
//!
//! What it must never do: give a cost, a round count or a work figure
//! different from evaluating every skill every round
//! (`tests::same_costs_rounds_and_work_as_every_skill_every_round`) —
//! except [`Relaxation::estimate_cone`], whose costs are the same but whose
//! work is what it reads (the deferred search while learning).

use crate::ir::State;

/// A fact is a literal: `2 * variable + value`.
pub(super) type Fact = u32;

pub(super) const INF: u32 = u32::MAX;

/// Which aggregate a condition's facts take.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(super) enum Aggregate {
    /// The largest fact cost (h-max).
    Max,
    /// The sum of fact costs, saturating (h-add).
    Add,
}

/// The skills as the estimate sees them, in skill order, flattened into
/// offsets (a skill's condition alternatives, each alternative's facts,
/// its effect's facts), plus for each fact the skills whose condition
/// reads it.
pub(super) struct Relaxation {
    num_vars: usize,
    /// Per skill `i`: its alternatives are `alt_start[i]..alt_start[i + 1]`;
    /// `always[i]`: no condition at all (cost 0, whatever the state).
    alt_start: Vec<u32>,
    always: Vec<bool>,
    /// Per alternative `a`: its facts are `fact_start[a]..fact_start[a + 1]`
    /// of `facts`.
    fact_start: Vec<u32>,
    facts: Vec<Fact>,
    /// Per skill: its effect's facts are `add_start[i]..add_start[i + 1]`.
    add_start: Vec<u32>,
    adds: Vec<Fact>,
    /// Per fact: the skills (positions, ascending, each once) whose
    /// condition contains it.
    watch_start: Vec<u32>,
    watchers: Vec<u32>,
    /// Per fact: the skills whose effect makes it true.
    achiever_start: Vec<u32>,
    achievers: Vec<u32>,
    /// Every skill that makes a fact true comes before every skill whose
    /// condition reads it (the random task graphs, in skill order). Then the
    /// first round computes every cost, and a second round changes nothing
    /// (see [`Relaxation::estimate_in`]).
    forward: bool,
    /// Scratch: the cost of each fact.
    cost: Vec<u32>,
    /// Scratch: the round stamp each skill is scheduled for.
    scheduled: Vec<u32>,
    stamp: u32,
    next: Vec<u32>,
    current: std::collections::BinaryHeap<std::cmp::Reverse<u32>>,
}

/// One skill for [`Relaxation::new`]: its condition as alternatives of
/// facts (`None`: always applicable) and its effect's facts.
pub(super) struct RelaxedSkill {
    pub alternatives: Option<Vec<Vec<Fact>>>,
    pub adds: Vec<Fact>,
}

impl Relaxation {
    pub(super) fn new(num_vars: usize, skills: &[RelaxedSkill]) -> Relaxation {
        let num_facts = 2 * num_vars;
        let mut r = Relaxation {
            num_vars,
            alt_start: vec![0],
            always: Vec::with_capacity(skills.len()),
            fact_start: vec![0],
            facts: Vec::new(),
            add_start: vec![0],
            adds: Vec::new(),
            watch_start: Vec::new(),
            watchers: Vec::new(),
            achiever_start: Vec::new(),
            achievers: Vec::new(),
            forward: true,
            cost: vec![INF; num_facts],
            scheduled: vec![0; skills.len()],
            stamp: 0,
            next: Vec::new(),
            current: std::collections::BinaryHeap::new(),
        };
        let mut count = vec![0u32; num_facts + 1];
        let mut readers: Vec<(Fact, u32)> = Vec::new();
        for (i, k) in skills.iter().enumerate() {
            r.always.push(k.alternatives.is_none());
            let mut read: Vec<Fact> = Vec::new();
            for alt in k.alternatives.iter().flatten() {
                r.facts.extend_from_slice(alt);
                r.fact_start.push(r.facts.len() as u32);
                read.extend_from_slice(alt);
            }
            r.alt_start.push(r.fact_start.len() as u32 - 1);
            r.adds.extend_from_slice(&k.adds);
            r.add_start.push(r.adds.len() as u32);
            read.sort_unstable();
            read.dedup();
            for f in read {
                count[f as usize] += 1;
                readers.push((f, i as u32));
            }
        }
        // Counting sort by fact; skills were visited in order, so each
        // fact's readers stay ascending.
        let mut start = 0u32;
        for c in count.iter_mut() {
            let n = *c;
            *c = start;
            start += n;
        }
        r.watch_start = count.clone();
        r.watchers = vec![0; readers.len()];
        for (f, i) in readers {
            let at = &mut count[f as usize];
            r.watchers[*at as usize] = i;
            *at += 1;
        }
        let (achiever_start, achievers) = by_fact(
            num_facts,
            skills.iter().enumerate().flat_map(|(i, k)| {
                let mut adds = k.adds.clone();
                adds.sort_unstable();
                adds.dedup();
                adds.into_iter().map(move |f| (f, i as u32))
            }),
        );
        r.achiever_start = achiever_start;
        r.achievers = achievers;
        r.forward = (0..num_facts).all(|f| {
            let readers = &r.watchers[r.watch_start[f] as usize..r.watch_start[f + 1] as usize];
            let made = &r.achievers[r.achiever_start[f] as usize..r.achiever_start[f + 1] as usize];
            match (readers.first(), made.last()) {
                (Some(&first_reader), Some(&last_maker)) => last_maker < first_reader,
                _ => true,
            }
        });
        r
    }

    /// What [`Relaxation::estimate_in`] needs for `goal`: `None` unless the
    /// relaxation is forward.
    pub(super) fn cone(&self, goal: &[Fact]) -> Option<Cone> {
        if !self.forward {
            return None;
        }
        Some(self.cone_of(goal))
    }

    /// The facts and skills `goal`'s relaxed cost depends on, forward or
    /// not (for [`Relaxation::estimate_cone`]).
    pub(super) fn cone_of(&self, goal: &[Fact]) -> Cone {
        let mut fact_in = vec![false; self.cost.len()];
        let mut skill_in = vec![false; self.len()];
        // The cone's skills as found; sorted below (a scan of every skill
        // was most of a search's set-up at 100,000 variables).
        let mut skills: Vec<u32> = Vec::new();
        let mut facts: Vec<Fact> = Vec::new();
        let mut todo: Vec<Fact> = Vec::new();
        for &f in goal {
            if !fact_in[f as usize] {
                fact_in[f as usize] = true;
                todo.push(f);
            }
        }
        while let Some(f) = todo.pop() {
            facts.push(f);
            let f = f as usize;
            for e in self.achiever_start[f] as usize..self.achiever_start[f + 1] as usize {
                let i = self.achievers[e] as usize;
                if skill_in[i] {
                    continue;
                }
                skill_in[i] = true;
                skills.push(i as u32);
                let a0 = self.alt_start[i] as usize;
                let a1 = self.alt_start[i + 1] as usize;
                for &c in &self.facts[self.fact_start[a0] as usize..self.fact_start[a1] as usize] {
                    if !fact_in[c as usize] {
                        fact_in[c as usize] = true;
                        todo.push(c);
                    }
                }
            }
        }
        skills.sort_unstable();
        Cone { facts, skills }
    }

    /// [`Relaxation::estimate`] of a forward relaxation, through `cone`
    /// ([`Relaxation::cone`] of the same goal): one pass in skill order
    /// over the skills the goal's cost can depend on (the achievers of its
    /// facts, of their condition facts, and so on), which gives those facts
    /// the costs every round of every skill gives them. The work counted is
    /// the same too: one round, and a second one exactly when the first
    /// lowers a cost, that is when some skill whose condition holds in `s`
    /// makes a fact true that is false in `s` (the first lowering can only
    /// come from such a skill, and such a skill always lowers one).
    pub(super) fn estimate_in(
        &mut self,
        cone: &Cone,
        s: &State,
        goal: &[Fact],
        kind: Aggregate,
    ) -> (u32, usize) {
        let words = s.words();
        let holds = |f: Fact| {
            let v = (f / 2) as usize;
            let val = (words.get(v / 64).copied().unwrap_or(0) >> (v % 64)) & 1 == 1;
            val == (f % 2 == 1)
        };
        self.start_cone(cone, s);
        self.cone_pass(cone, kind);
        let lowers = (0..self.len()).any(|i| {
            let applicable = self.always[i]
                || (self.alt_start[i] as usize..self.alt_start[i + 1] as usize).any(|a| {
                    self.facts[self.fact_start[a] as usize..self.fact_start[a + 1] as usize]
                        .iter()
                        .all(|&f| holds(f))
                });
            applicable
                && self.adds[self.add_start[i] as usize..self.add_start[i + 1] as usize]
                    .iter()
                    .any(|&f| !holds(f))
        });
        let rounds = 1 + usize::from(lowers);
        let work = self.num_vars / 16 + 1 + rounds * self.len();
        (aggregate(&self.cost, goal, kind), work)
    }

    /// The estimate of [`Relaxation::estimate`] through `cone`
    /// ([`Relaxation::cone_of`] of the same goal), forward or not, counting
    /// the work it does rather than the reference formulation's: the
    /// cone's facts, and its skills once per pass. The search's deferred mode uses it while
    /// conditions are learned, where a goal's cone is a few dozen skills
    /// of thousands and counting every skill per estimate spent the whole
    /// budget on one or two expansions (issue #21).
    pub(super) fn estimate_cone(
        &mut self,
        cone: &Cone,
        s: &State,
        goal: &[Fact],
        kind: Aggregate,
    ) -> (u32, usize) {
        self.start_cone(cone, s);
        // Passes over the cone in skill order until one lowers nothing
        // (forward: the first pass gives every cost, see `estimate_in`):
        // the costs of the cone's facts depend on the cone's skills only.
        let mut work = cone.facts.len() + 1;
        loop {
            let lowered = self.cone_pass(cone, kind);
            work += cone.skills.len();
            if self.forward || !lowered {
                break;
            }
        }
        (aggregate(&self.cost, goal, kind), work)
    }

    /// Sets the cost of each of the cone's facts to 0 where it holds in `s`
    /// and to infinity elsewhere: where every cone estimate starts.
    fn start_cone(&mut self, cone: &Cone, s: &State) {
        let words = s.words();
        for &f in &cone.facts {
            let v = (f / 2) as usize;
            let val = (words.get(v / 64).copied().unwrap_or(0) >> (v % 64)) & 1 == 1;
            self.cost[f as usize] = if val == (f % 2 == 1) { 0 } else { INF };
        }
    }

    /// One pass over the cone's skills in skill order, each lowering the
    /// costs of its add facts to its own cost plus one; whether any cost
    /// was lowered (the fixpoint's stopping test).
    fn cone_pass(&mut self, cone: &Cone, kind: Aggregate) -> bool {
        let mut lowered = false;
        for &i in &cone.skills {
            let i = i as usize;
            let c = self.skill_cost(i, kind);
            if c == INF {
                continue;
            }
            let next_cost = c.saturating_add(1);
            for e in self.add_start[i] as usize..self.add_start[i + 1] as usize {
                let f = self.adds[e] as usize;
                if next_cost < self.cost[f] {
                    self.cost[f] = next_cost;
                    lowered = true;
                }
            }
        }
        lowered
    }

    fn len(&self) -> usize {
        self.always.len()
    }

    pub(super) fn num_vars(&self) -> usize {
        self.num_vars
    }

    /// Skill `i`'s cost under the current fact costs (`INF`: no
    /// alternative is reachable).
    fn skill_cost(&self, i: usize, kind: Aggregate) -> u32 {
        if self.always[i] {
            return 0;
        }
        let (a0, a1) = (self.alt_start[i] as usize, self.alt_start[i + 1] as usize);
        let mut best = INF;
        for a in a0..a1 {
            let (f0, f1) = (self.fact_start[a] as usize, self.fact_start[a + 1] as usize);
            best = best.min(aggregate(&self.cost, &self.facts[f0..f1], kind));
        }
        best
    }

    /// Evaluate skill `i` (at position `i` of round `stamp`): lower the
    /// costs of its effects, and schedule the skills that read a lowered
    /// fact for their next evaluation. Whether anything was lowered.
    fn evaluate(&mut self, i: usize, kind: Aggregate, first_round: bool) -> bool {
        let c = self.skill_cost(i, kind);
        if c == INF {
            return false;
        }
        let next_cost = c.saturating_add(1);
        let mut changed = false;
        for e in self.add_start[i] as usize..self.add_start[i + 1] as usize {
            let f = self.adds[e] as usize;
            if next_cost >= self.cost[f] {
                continue;
            }
            self.cost[f] = next_cost;
            changed = true;
            for w in self.watch_start[f] as usize..self.watch_start[f + 1] as usize {
                let q = self.watchers[w];
                if (q as usize) > i {
                    // Later in this round: the first round evaluates every
                    // skill anyway, and the rest of the list is later too
                    // (ascending).
                    if first_round {
                        break;
                    }
                    if self.scheduled[q as usize] != self.stamp {
                        self.scheduled[q as usize] = self.stamp;
                        self.current.push(std::cmp::Reverse(q));
                    }
                } else if self.scheduled[q as usize] != self.stamp + 1 {
                    self.scheduled[q as usize] = self.stamp + 1;
                    self.next.push(q);
                }
            }
        }
        changed
    }

    /// The estimate of `goal` from `s`, and the work units the reference
    /// formulation counts for it.
    pub(super) fn estimate(&mut self, s: &State, goal: &[Fact], kind: Aggregate) -> (u32, usize) {
        let n = self.num_vars;
        let words = s.words();
        for v in 0..n {
            let val = (words.get(v / 64).copied().unwrap_or(0) >> (v % 64)) & 1 == 1;
            self.cost[2 * v + usize::from(val)] = 0;
            self.cost[2 * v + usize::from(!val)] = INF;
        }
        let mut work = n / 16 + 1;
        // Each round's stamp must be new: start afresh (and clear the
        // marks) long before the counter could wrap.
        if self.stamp > u32::MAX / 2 {
            self.stamp = 0;
            self.scheduled.iter_mut().for_each(|x| *x = 0);
        }
        self.next.clear();
        self.current.clear();
        self.stamp += 1;
        let mut changed = false;
        for i in 0..self.len() {
            changed |= self.evaluate(i, kind, true);
        }
        work += self.len();
        while changed {
            // The next round: what the last one scheduled, in order.
            self.stamp += 1;
            changed = false;
            let mut due = std::mem::take(&mut self.next);
            self.current.extend(due.drain(..).map(std::cmp::Reverse));
            self.next = due;
            while let Some(std::cmp::Reverse(i)) = self.current.pop() {
                changed |= self.evaluate(i as usize, kind, false);
            }
            work += self.len();
        }
        (aggregate(&self.cost, goal, kind), work)
    }
}

/// The facts and skills (ascending) a goal's relaxed cost depends on.
pub(super) struct Cone {
    facts: Vec<Fact>,
    skills: Vec<u32>,
}

impl Cone {
    /// The skills (positions, ascending) whose effects the goal's cost can
    /// depend on: the only ones a plan towards the goal needs (a step
    /// outside makes no fact any step of the cone or the goal reads).
    pub(super) fn skills(&self) -> &[u32] {
        &self.skills
    }
}

/// `(fact, skill)` pairs, skills ascending, as offsets per fact.
fn by_fact(num_facts: usize, pairs: impl Iterator<Item = (Fact, u32)>) -> (Vec<u32>, Vec<u32>) {
    let pairs: Vec<(Fact, u32)> = pairs.collect();
    let mut start = vec![0u32; num_facts + 1];
    for &(f, _) in &pairs {
        start[f as usize + 1] += 1;
    }
    for f in 0..num_facts {
        start[f + 1] += start[f];
    }
    let mut at = start.clone();
    let mut out = vec![0u32; pairs.len()];
    for (f, i) in pairs {
        out[at[f as usize] as usize] = i;
        at[f as usize] += 1;
    }
    (start, out)
}

fn aggregate(cost: &[u32], facts: &[Fact], kind: Aggregate) -> u32 {
    let mut acc = 0u32;
    for &f in facts {
        let c = cost[f as usize];
        if c == INF {
            return INF;
        }
        acc = match kind {
            Aggregate::Max => acc.max(c),
            Aggregate::Add => acc.saturating_add(c),
        };
    }
    acc
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::rng_for;
    use rand::Rng;

    /// The reference formulation: every skill, every round, until a round
    /// changes nothing.
    fn every_round(
        n: usize,
        skills: &[RelaxedSkill],
        s: &State,
        goal: &[Fact],
        kind: Aggregate,
    ) -> (u32, usize, Vec<u32>) {
        let mut cost = vec![INF; 2 * n];
        for v in 0..n {
            let val = s.get(v);
            cost[2 * v + usize::from(val)] = 0;
            cost[2 * v + usize::from(!val)] = INF;
        }
        let mut work = n / 16 + 1;
        loop {
            let mut changed = false;
            for k in skills {
                let c = match &k.alternatives {
                    None => 0,
                    Some(alts) => alts
                        .iter()
                        .map(|a| aggregate(&cost, a, kind))
                        .min()
                        .unwrap_or(INF),
                };
                if c == INF {
                    continue;
                }
                for &f in &k.adds {
                    if c.saturating_add(1) < cost[f as usize] {
                        cost[f as usize] = c + 1;
                        changed = true;
                    }
                }
            }
            work += skills.len();
            if !changed {
                break;
            }
        }
        (aggregate(&cost, goal, kind), work, cost)
    }

    impl Relaxation {
        fn cost_of(&self, cone: &Cone) -> Vec<u32> {
            cone.facts.iter().map(|&f| self.cost[f as usize]).collect()
        }
    }

    fn cone_costs(cost: &[u32], cone: &Cone) -> Vec<u32> {
        cone.facts.iter().map(|&f| cost[f as usize]).collect()
    }

    /// Drop every condition fact made by the same or a later skill.
    fn forward_only(skills: Vec<RelaxedSkill>) -> Vec<RelaxedSkill> {
        let made: Vec<Vec<Fact>> = skills.iter().map(|k| k.adds.clone()).collect();
        skills
            .into_iter()
            .enumerate()
            .map(|(i, k)| RelaxedSkill {
                alternatives: k.alternatives.map(|alts| {
                    alts.into_iter()
                        .map(|alt| {
                            alt.into_iter()
                                .filter(|f| made[i..].iter().all(|m| !m.contains(f)))
                                .collect()
                        })
                        .collect()
                }),
                adds: k.adds,
            })
            .collect()
    }

    #[test]
    fn same_costs_rounds_and_work_as_every_skill_every_round() {
        let mut rng = rng_for(7, 0);
        let mut forward = 0;
        for case in 0..300 {
            let n = rng.gen_range(1..40);
            let facts = 2 * n as u32;
            let m = rng.gen_range(0..30);
            let skills: Vec<RelaxedSkill> = (0..m)
                .map(|_| RelaxedSkill {
                    alternatives: (!rng.gen_bool(0.1)).then(|| {
                        (0..rng.gen_range(0..3))
                            .map(|_| {
                                (0..rng.gen_range(0..4))
                                    .map(|_| rng.gen_range(0..facts))
                                    .collect()
                            })
                            .collect()
                    }),
                    adds: (0..rng.gen_range(0..3))
                        .map(|_| rng.gen_range(0..facts))
                        .collect(),
                })
                .collect();
            // Half the cases forward, as the random task graphs are: skill
            // `i` makes facts only skills after it read.
            let skills: Vec<RelaxedSkill> = if case % 2 == 0 {
                skills
            } else {
                forward_only(skills)
            };
            let mut relaxed = Relaxation::new(n, &skills);
            // Several states through the same scratch, as the search uses it.
            for _ in 0..4 {
                let s = State::from_indices(n, (0..n).filter(|_| rng.gen_bool(0.3)));
                let goal: Vec<Fact> = (0..rng.gen_range(0..4))
                    .map(|_| rng.gen_range(0..facts))
                    .collect();
                for kind in [Aggregate::Max, Aggregate::Add] {
                    let (h, work, cost) = every_round(n, &skills, &s, &goal, kind);
                    assert_eq!(relaxed.estimate(&s, &goal, kind), (h, work), "case {case}");
                    assert_eq!(relaxed.cost, cost, "case {case}");
                    let any = relaxed.cone_of(&goal);
                    let (h_any, _) = relaxed.estimate_cone(&any, &s, &goal, kind);
                    assert_eq!(h_any, h, "case {case} (cone of any relaxation)");
                    assert_eq!(
                        relaxed.cost_of(&any),
                        cone_costs(&cost, &any),
                        "case {case}"
                    );
                    if let Some(cone) = relaxed.cone(&goal) {
                        forward += 1;
                        let got = relaxed.estimate_in(&cone, &s, &goal, kind);
                        assert_eq!(got, (h, work), "case {case} (forward)");
                        let (h_cone, _) = relaxed.estimate_cone(&cone, &s, &goal, kind);
                        assert_eq!(h_cone, h, "case {case} (cone)");
                        assert_eq!(relaxed.cost_of(&cone), cone_costs(&cost, &cone));
                    }
                }
            }
        }
        assert!(forward > 300, "forward cases: {forward}");
    }
}
