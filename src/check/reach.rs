//! Relaxed reachability: the one answer to "can any sequence of skills
//! reach this goal from the start state?" that `check`
//! (`hpd::unreachable_goal` for curriculum entries and the goal), `run`,
//! `plan` and `explain` (for a `--goal`) all give. Also (backwards) which
//! literals matter to the curriculum, for the warnings.
//!
//! The test, and why it is sound (it never calls a reachable goal
//! unreachable; docs/diagnostics.md says the same for users):
//!
//! 1. *Relaxed forward pass.* A literal `v` is reachable when some
//!    primitive sets it and one cube of its precondition is all reachable;
//!    `!v` likewise, or when `v` starts false. Effects are only ever added
//!    (deletes ignored), so the set of reachable literals contains every
//!    literal that holds in any state a real sequence of steps reaches,
//!    and every primitive that can ever succeed is among the ones that
//!    "fire". `pre ?` counts as always true; composites add nothing (they
//!    only chain primitives); noise and `fail` are ignored, as everywhere
//!    in the checker ("no sequence of skills").
//! 2. *Goal literals that can only be kept, never restored.* A literal `l`
//!    of the goal that holds at the start and that no firing primitive
//!    sets must hold in every state of a plan that reaches the goal: once
//!    lost it could not come back. So no primitive whose effect has `¬l`
//!    can succeed in such a plan; they are left out and the pass runs
//!    again (which may protect more literals). Each round only removes
//!    primitives no goal-reaching plan uses successfully, so the pass
//!    still over-approximates every such plan.
//! 3. A goal literal unreachable in the final pass cannot hold at the end
//!    of any plan: the goal is unreachable, and the explanation follows the
//!    first missing step (the first primitive, in source order, that could
//!    set the literal; its cube with the fewest unreachable literals).
//!
//! This is what makes `ready & !box_open` unreachable when the only way
//! to `ready` sets `box_open` and no skill clears it. The test is not
//! complete (a goal that passes may still be unreachable: ordering
//! constraints beyond step 2 are not looked at); `run` then reports after
//! its episodes.
//!
//! What it must never do: take more than linear time in the size of the
//! domain per round (one counter per cube, one visit per literal reached),
//! or more than [`MAX_ROUNDS`] rounds.

use super::model::{Body, Lit, Model, Precondition, SkillId, VarId};
use crate::ir;

fn fact((v, val): Lit) -> usize {
    2 * v + usize::from(val)
}

/// At most this many rounds of step 2; stopping earlier only makes the
/// test weaker, never wrong.
pub const MAX_ROUNDS: usize = 16;

/// Compressed adjacency: for each key, a list of ids.
struct Csr {
    starts: Vec<usize>,
    items: Vec<usize>,
}

impl Csr {
    fn build(n: usize, pairs: &[(usize, usize)]) -> Csr {
        let mut starts = vec![0usize; n + 1];
        for &(f, _) in pairs {
            starts[f + 1] += 1;
        }
        for i in 0..n {
            starts[i + 1] += starts[i];
        }
        let mut fill = starts.clone();
        let mut items = vec![0; pairs.len()];
        for &(f, x) in pairs {
            items[fill[f]] = x;
            fill[f] += 1;
        }
        Csr { starts, items }
    }

    fn get(&self, f: usize) -> &[usize] {
        &self.items[self.starts[f]..self.starts[f + 1]]
    }

    /// Number of keys.
    fn len(&self) -> usize {
        self.starts.len() - 1
    }
}

/// The noise-free dynamics reachability reads, from a checked [`Model`]
/// or a lowered [`ir::Domain`]: primitives (their preconditions as cubes
/// of literals, or unknown, and their effects) and the start state, in
/// flat arrays, with the first forward pass (nothing left out) done once
/// for every goal asked about.
pub struct Problem {
    n_vars: usize,
    start: Vec<bool>,
    /// Per primitive: the skill id it reports as, in source order.
    skills: Vec<SkillId>,
    /// Per primitive: its effect's facts.
    effects: Csr,
    /// Per primitive: its cubes (ids into `cubes`); `unknown` for `pre ?`.
    prim_cubes: Csr,
    unknown: Vec<bool>,
    /// Per cube: its facts, and the primitive it belongs to.
    cubes: Csr,
    cube_prim: Vec<usize>,
    /// Per fact: the cubes it occurs in.
    occurs: Csr,
    /// Per fact: the primitives whose effect has it, in source order.
    setters: Csr,
    /// The pass with nothing left out.
    first: Reach,
}

/// Builds a [`Problem`] primitive by primitive.
struct Builder {
    skills: Vec<SkillId>,
    effects: Vec<(usize, usize)>,
    prim_cubes: Vec<(usize, usize)>,
    unknown: Vec<bool>,
    cube_lits: Vec<(usize, usize)>,
    n_cubes: usize,
}

impl Builder {
    fn new() -> Builder {
        Builder {
            skills: Vec::new(),
            effects: Vec::new(),
            prim_cubes: Vec::new(),
            unknown: Vec::new(),
            cube_lits: Vec::new(),
            n_cubes: 0,
        }
    }

    /// One primitive: `cubes` `None` for `pre ?`.
    fn push<C, L>(&mut self, skill: SkillId, cubes: Option<C>, effect: impl Iterator<Item = Lit>)
    where
        C: Iterator<Item = L>,
        L: Iterator<Item = Lit>,
    {
        let p = self.skills.len();
        self.skills.push(skill);
        self.effects.extend(effect.map(|l| (p, fact(l))));
        self.unknown.push(cubes.is_none());
        for c in cubes.into_iter().flatten() {
            let ci = self.n_cubes;
            self.n_cubes += 1;
            self.prim_cubes.push((p, ci));
            self.cube_lits.extend(c.map(|l| (ci, fact(l))));
        }
    }

    fn finish(self, n_vars: usize, start: Vec<bool>) -> Problem {
        let np = self.skills.len();
        let nf = 2 * n_vars;
        let occurs: Vec<(usize, usize)> = self.cube_lits.iter().map(|&(c, f)| (f, c)).collect();
        let setters: Vec<(usize, usize)> = self.effects.iter().map(|&(p, f)| (f, p)).collect();
        let mut problem = Problem {
            n_vars,
            start,
            skills: self.skills,
            effects: Csr::build(np, &self.effects),
            prim_cubes: Csr::build(np, &self.prim_cubes),
            unknown: self.unknown,
            cubes: Csr::build(self.n_cubes, &self.cube_lits),
            cube_prim: {
                let mut owner = vec![0; self.n_cubes];
                for &(p, c) in &self.prim_cubes {
                    owner[c] = p;
                }
                owner
            },
            occurs: Csr::build(nf, &occurs),
            setters: Csr::build(nf, &setters),
            first: Reach {
                reached: Vec::new(),
                fired: Vec::new(),
            },
        };
        problem.first = problem.forward(&vec![false; np]);
        problem
    }
}

impl Problem {
    /// The primitives of a checked model, with their stated `pre`.
    pub fn from_model(m: &Model) -> Problem {
        let mut b = Builder::new();
        for (id, s) in m.skills.iter().enumerate() {
            let Body::Primitive(prim) = &s.body else {
                continue;
            };
            let cubes = match &prim.pre {
                Precondition::Unknown => None,
                Precondition::Known(d) => Some(d.cubes.iter().map(|c| c.iter().copied())),
            };
            b.push(id, cubes, prim.effect.iter().copied());
        }
        b.finish(m.vars.len(), m.start_values())
    }

    /// The primitives of a lowered domain, with their true preconditions
    /// (what the simulator runs), from the domain's start state.
    pub fn from_domain(d: &ir::Domain) -> Problem {
        let start = (0..d.num_vars()).map(|v| d.start.get(v)).collect();
        let mut b = Builder::new();
        for id in d.primitives() {
            let Some(prim) = d.skills[id].as_primitive() else {
                continue;
            };
            let cubes = match &prim.pre {
                ir::Precondition::Unknown => None,
                ir::Precondition::Known(c) => Some(c.cubes.iter().map(|k| k.literals())),
            };
            b.push(id, cubes, prim.effect.literals());
        }
        b.finish(d.num_vars(), start)
    }

    /// The relaxed forward pass over the primitives not `excluded`.
    fn forward(&self, excluded: &[bool]) -> Reach {
        let nf = 2 * self.n_vars;
        let np = self.skills.len();
        let mut missing: Vec<usize> = (0..self.cubes.len())
            .map(|c| self.cubes.get(c).len())
            .collect();
        let mut reached = vec![false; nf];
        let mut fired = vec![false; np];
        let mut queue: Vec<usize> = Vec::new();
        let fire =
            |p: usize, reached: &mut Vec<bool>, queue: &mut Vec<usize>, fired: &mut Vec<bool>| {
                if excluded[p] || std::mem::replace(&mut fired[p], true) {
                    return;
                }
                for &f in self.effects.get(p) {
                    if !reached[f] {
                        reached[f] = true;
                        queue.push(f);
                    }
                }
            };
        for (v, &val) in self.start.iter().enumerate() {
            reached[fact((v, val))] = true;
            queue.push(fact((v, val)));
        }
        for p in 0..np {
            if self.unknown[p] || self.prim_cubes.get(p).iter().any(|&c| missing[c] == 0) {
                fire(p, &mut reached, &mut queue, &mut fired);
            }
        }
        while let Some(f) = queue.pop() {
            for &ci in self.occurs.get(f) {
                missing[ci] -= 1;
                if missing[ci] == 0 {
                    fire(self.cube_prim[ci], &mut reached, &mut queue, &mut fired);
                }
            }
        }
        Reach { reached, fired }
    }

    /// Whether the conjunction `goal` can be reached from the start state
    /// by some sequence of primitives (as far as the test above can tell),
    /// and if not, why.
    pub fn unreachable(&self, goal: &[Lit]) -> Option<Unreachable> {
        let np = self.skills.len();
        // Per primitive, whether it is left out, and the goal literal it
        // would destroy. Both stay empty (every primitive in, no literal)
        // until the first primitive is left out: most goals never leave one
        // out, and filling two per-primitive vectors per curriculum goal was
        // most of this lint at 100,000 variables (issue #21).
        let mut excluded: Vec<bool> = Vec::new();
        let mut breaks: Vec<Option<Lit>> = Vec::new();
        let mut protected: Vec<Lit> = Vec::new();
        let mut later: Option<Reach> = None;
        for _ in 0..MAX_ROUNDS {
            let r = later.as_ref().unwrap_or(&self.first);
            if let Some(first) = goal.iter().position(|&l| !r.reached[fact(l)]) {
                let more = goal[first + 1..]
                    .iter()
                    .filter(|&&l| !r.reached[fact(l)])
                    .count();
                let (steps, end) = self.explain(r, &excluded, &breaks, goal[first]);
                return Some(Unreachable {
                    literal: first,
                    more,
                    steps,
                    end,
                });
            }
            // Goal literals that hold at the start and that nothing that
            // can fire sets again.
            let new: Vec<Lit> = goal
                .iter()
                .copied()
                .filter(|&(v, val)| self.start[v] == val && !protected.contains(&(v, val)))
                .filter(|&l| !self.setters.get(fact(l)).iter().any(|&p| r.fired[p]))
                .collect();
            let mut changed = false;
            for &l in &new {
                protected.push(l);
                let (v, val) = l;
                for &p in self.setters.get(fact((v, !val))) {
                    if excluded.is_empty() {
                        excluded = vec![false; np];
                        breaks = vec![None; np];
                    }
                    if !excluded[p] {
                        excluded[p] = true;
                        breaks[p] = Some(l);
                        changed = true;
                    }
                }
            }
            if !changed {
                return None;
            }
            later = Some(self.forward(&excluded));
        }
        None
    }

    /// Follow the first missing step from `lit`.
    fn explain(
        &self,
        r: &Reach,
        excluded: &[bool],
        breaks: &[Option<Lit>],
        lit: Lit,
    ) -> (Vec<Step>, End) {
        let mut steps = Vec::new();
        let mut cur = lit;
        let mut seen: Vec<Lit> = vec![lit];
        loop {
            let all = self.setters.get(fact(cur));
            // (`excluded` and `breaks` may be empty: nothing left out.)
            let Some(&p) = all
                .iter()
                .find(|&&p| !excluded.get(p).copied().unwrap_or(false))
            else {
                let end = match all.first() {
                    Some(&p) => End::Breaks {
                        lit: cur,
                        skill: self.skills[p],
                        breaks: breaks.get(p).copied().flatten().unwrap_or(cur),
                    },
                    None => End::NoSetter(cur),
                };
                return (steps, end);
            };
            let needs = (!self.unknown[p])
                .then(|| {
                    self.prim_cubes
                        .get(p)
                        .iter()
                        .map(|&c| {
                            self.cubes
                                .get(c)
                                .iter()
                                .copied()
                                .filter(|&f| !r.reached[f])
                                .collect::<Vec<_>>()
                        })
                        .filter(|m| !m.is_empty())
                        .min_by_key(Vec::len)
                        .and_then(|m| m.first().copied())
                })
                .flatten();
            // A setter with a reachable precondition would have made `cur`
            // reachable; `None` here cannot happen for an unreachable literal.
            let Some(needs) = needs else {
                return (steps, End::NoSetter(cur));
            };
            let needs = (needs / 2, needs % 2 == 1);
            steps.push(Step {
                lit: cur,
                skill: self.skills[p],
                needs,
            });
            if seen.contains(&needs) {
                return (steps, End::Circular(needs));
            }
            if steps.len() >= MAX_STEPS {
                return (steps, End::Truncated);
            }
            seen.push(needs);
            cur = needs;
        }
    }
}

/// The result of a forward pass.
struct Reach {
    reached: Vec<bool>,
    fired: Vec<bool>,
}

/// One step of an explanation: `lit` needs `skill`, which needs `needs`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Step {
    pub lit: Lit,
    pub skill: SkillId,
    pub needs: Lit,
}

/// How an explanation ends.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum End {
    /// No primitive sets (or clears) this literal.
    NoSetter(Lit),
    /// Only `skill` could set `lit`, and it would destroy the goal literal
    /// `breaks` for good: that literal holds at the start and nothing
    /// makes it hold again.
    Breaks {
        lit: Lit,
        skill: SkillId,
        breaks: Lit,
    },
    /// The chain came back to a literal already on it.
    Circular(Lit),
    /// Stopped after [`MAX_STEPS`] steps to keep the message short.
    Truncated,
}

const MAX_STEPS: usize = 6;

/// Why a goal cannot be reached: its first unreachable literal (index
/// into the goal's literals), how many more there are, and the chain of
/// first missing steps from it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Unreachable {
    pub literal: usize,
    pub more: usize,
    pub steps: Vec<Step>,
    pub end: End,
}

impl Unreachable {
    /// The reason in words ("`necklace` needs `make_necklace`, which needs
    /// `diamond`; no skill sets `diamond`") and the help, given how to
    /// name literals, variables and skills.
    pub fn describe(
        &self,
        lit: &dyn Fn(Lit) -> String,
        var: &dyn Fn(VarId) -> String,
        skill: &dyn Fn(SkillId) -> String,
    ) -> (String, String) {
        let mut parts: Vec<String> = self
            .steps
            .iter()
            .map(|s| {
                format!(
                    "`{}` needs `{}`, which needs `{}`",
                    lit(s.lit),
                    skill(s.skill),
                    lit(s.needs)
                )
            })
            .collect();
        let (end, help) = match &self.end {
            End::NoSetter((v, true)) => (
                format!("no skill sets `{}`", var(*v)),
                format!(
                    "add a skill whose effect sets `{0}`, or put `{0}` in `start`",
                    var(*v)
                ),
            ),
            End::NoSetter((v, false)) => (
                format!("`{}` starts true and no skill clears it", var(*v)),
                format!(
                    "add a skill with `effect !{0}`, or take `{0}` out of `start`",
                    var(*v)
                ),
            ),
            End::Breaks {
                lit: l,
                skill: s,
                breaks: (bv, bval),
            } => {
                let (does, undo) = if *bval {
                    ("clears", "sets")
                } else {
                    ("sets", "clears")
                };
                let broken = lit((*bv, *bval));
                let by = if *l == (*bv, !*bval) {
                    format!("`{}` is set only by `{}`", lit(*l), skill(*s))
                } else {
                    format!(
                        "`{}` is set only by `{}`, which also {does} `{}`",
                        lit(*l),
                        skill(*s),
                        var(*bv)
                    )
                };
                let help = match self.steps.last() {
                    Some(step) => format!(
                        "add a skill with `effect {broken}` (so that it can hold again), or a way to `{}` that does not need `{}`",
                        lit(step.lit),
                        lit(*l)
                    ),
                    None => format!(
                        "add a skill with `effect {broken}` (so that it can hold again), or another way to `{}`",
                        lit(*l)
                    ),
                };
                (
                    format!(
                        "{by}, and then `{broken}` never holds again: no skill {undo} `{}`",
                        var(*bv)
                    ),
                    help,
                )
            }
            End::Circular(l) => (
                format!("`{}` is only reachable through itself", lit(*l)),
                format!(
                    "give one skill on this chain a way to run without `{}`, or set it in `start`",
                    lit(*l)
                ),
            ),
            End::Truncated => (
                "…".to_string(),
                "follow the chain: each step needs the next".to_string(),
            ),
        };
        parts.push(end);
        (parts.join("; "), help)
    }

    /// The skills the explanation names, with what each needs (for
    /// secondary labels).
    pub fn named_skills(&self) -> Vec<(SkillId, Lit)> {
        let mut out: Vec<(SkillId, Lit)> = self.steps.iter().map(|s| (s.skill, s.needs)).collect();
        if let End::Breaks { lit, skill, .. } = &self.end {
            out.push((*skill, *lit));
        }
        out
    }
}

/// Backwards relevance: the literals some curriculum entry or the goal
/// needs, directly or as a precondition of a skill that sets a needed
/// literal. Returns one flag per fact (see [`is_relevant`]).
pub fn relevant(model: &Model) -> Vec<bool> {
    let nf = 2 * model.vars.len();
    let mut set_pairs = Vec::new();
    for (id, s) in model.skills.iter().enumerate() {
        for &l in s.intended_effect() {
            set_pairs.push((fact(l), id));
        }
    }
    let setters = Csr::build(nf, &set_pairs);
    let mut rel = vec![false; nf];
    let mut expanded = vec![false; model.skills.len()];
    let mut queue: Vec<usize> = Vec::new();
    let goals = model.curriculum.iter().chain(model.goal.iter());
    for g in goals {
        for &l in &g.lits {
            if !rel[fact(l)] {
                rel[fact(l)] = true;
                queue.push(fact(l));
            }
        }
    }
    while let Some(f) = queue.pop() {
        for &id in setters.get(f) {
            if std::mem::replace(&mut expanded[id], true) {
                continue;
            }
            let pres: Vec<Lit> = match &model.skills[id].body {
                Body::Primitive(p) => match &p.pre {
                    Precondition::Known(d) => d.cubes.iter().flatten().copied().collect(),
                    Precondition::Unknown => Vec::new(),
                },
                Body::Composite(c) => c
                    .derived
                    .as_ref()
                    .map(|d| d.pre.clone())
                    .unwrap_or_default(),
            };
            for l in pres {
                if !rel[fact(l)] {
                    rel[fact(l)] = true;
                    queue.push(fact(l));
                }
            }
        }
    }
    rel
}

pub fn is_relevant(rel: &[bool], l: Lit) -> bool {
    rel[fact(l)]
}

/// Variables no primitive's effect touches.
pub fn constant_vars(model: &Model) -> Vec<VarId> {
    let mut touched = vec![false; model.vars.len()];
    for s in &model.skills {
        if let Body::Primitive(p) = &s.body {
            for &(v, _) in &p.effect {
                touched[v] = true;
            }
        }
    }
    (0..model.vars.len()).filter(|&v| !touched[v]).collect()
}
