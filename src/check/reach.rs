//! Relaxed reachability: which literals some sequence of primitive skills
//! could make true from the start state, ignoring that effects also undo
//! things (deletes). Used for `hpd::unreachable_goal` and its explanation,
//! and (backwards) for which skills matter to the curriculum.
//!
//! A literal `v` is reachable when some primitive sets it and one cube of
//! its precondition is reachable; `!v` when `v` starts false or some such
//! primitive clears it. `pre ?` counts as reachable (unknown). Composites
//! add nothing: they only chain primitives.
//!
//! What it must never do: take more than linear time in the size of the
//! domain (one counter per cube, one pass per literal reached).

use super::model::{Body, Lit, Model, Precondition, SkillId, VarId};

fn fact((v, val): Lit) -> usize {
    2 * v + usize::from(val)
}

/// Compressed adjacency: for each fact, a list of ids.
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
}

/// The result of the forward pass.
pub struct Reach {
    reached: Vec<bool>,
    /// For each fact, the primitives whose effect has it, in source order.
    setters: Csr,
}

impl Reach {
    pub fn reachable(&self, l: Lit) -> bool {
        self.reached[fact(l)]
    }

    pub fn setters(&self, l: Lit) -> &[SkillId] {
        self.setters.get(fact(l))
    }
}

pub fn forward(model: &Model) -> Reach {
    let nf = 2 * model.vars.len();
    // Every cube of every primitive gets a counter of unreached literals.
    let mut cube_skill: Vec<SkillId> = Vec::new();
    let mut missing: Vec<usize> = Vec::new();
    let mut occurs: Vec<(usize, usize)> = Vec::new();
    let mut set_pairs: Vec<(usize, usize)> = Vec::new();
    let mut ready: Vec<SkillId> = Vec::new();
    for (id, s) in model.skills.iter().enumerate() {
        let Body::Primitive(p) = &s.body else {
            continue;
        };
        for &l in &p.effect {
            set_pairs.push((fact(l), id));
        }
        match &p.pre {
            Precondition::Unknown => ready.push(id),
            Precondition::Known(d) => {
                for c in &d.cubes {
                    if c.is_empty() {
                        ready.push(id);
                    }
                    let ci = cube_skill.len();
                    cube_skill.push(id);
                    missing.push(c.len());
                    for &l in c {
                        occurs.push((fact(l), ci));
                    }
                }
            }
        }
    }
    let occurs = Csr::build(nf, &occurs);
    let setters = Csr::build(nf, &set_pairs);
    let mut reached = vec![false; nf];
    let mut fired = vec![false; model.skills.len()];
    let mut queue: Vec<usize> = Vec::new();
    for (v, val) in model.start_values().into_iter().enumerate() {
        reached[fact((v, val))] = true;
        queue.push(fact((v, val)));
    }
    let fire =
        |id: SkillId, reached: &mut Vec<bool>, queue: &mut Vec<usize>, fired: &mut Vec<bool>| {
            if fired[id] {
                return;
            }
            fired[id] = true;
            if let Body::Primitive(p) = &model.skills[id].body {
                for &l in &p.effect {
                    if !reached[fact(l)] {
                        reached[fact(l)] = true;
                        queue.push(fact(l));
                    }
                }
            }
        };
    for id in ready {
        fire(id, &mut reached, &mut queue, &mut fired);
    }
    while let Some(f) = queue.pop() {
        for &ci in occurs.get(f) {
            missing[ci] -= 1;
            if missing[ci] == 0 {
                fire(cube_skill[ci], &mut reached, &mut queue, &mut fired);
            }
        }
    }
    Reach { reached, setters }
}

/// One step of an explanation: `lit` needs `skill`, which needs `next`.
pub struct Step {
    pub lit: Lit,
    pub skill: SkillId,
    pub needs: Lit,
}

/// Why `lit` is unreachable: a chain of first missing steps, and how it
/// ends.
pub struct Explanation {
    pub steps: Vec<Step>,
    pub end: End,
}

pub enum End {
    /// No primitive sets (or clears) this literal.
    NoSetter(Lit),
    /// The chain came back to a literal already on it.
    Circular(Lit),
    /// Stopped after this many steps to keep the message short.
    Truncated,
}

const MAX_STEPS: usize = 6;

/// Follow the first missing step: the first primitive (source order) that
/// sets the literal, its cube with the fewest unreachable literals, the
/// first of those.
pub fn explain(model: &Model, reach: &Reach, lit: Lit) -> Explanation {
    let mut steps = Vec::new();
    let mut cur = lit;
    let mut seen: Vec<Lit> = vec![lit];
    loop {
        let Some(&skill) = reach.setters(cur).first() else {
            return Explanation {
                steps,
                end: End::NoSetter(cur),
            };
        };
        let needs = match &model.skills[skill].body {
            Body::Primitive(p) => match &p.pre {
                Precondition::Known(d) => d
                    .cubes
                    .iter()
                    .map(|c| {
                        c.iter()
                            .copied()
                            .filter(|&l| !reach.reachable(l))
                            .collect::<Vec<_>>()
                    })
                    .filter(|m| !m.is_empty())
                    .min_by_key(Vec::len)
                    .and_then(|m| m.first().copied()),
                Precondition::Unknown => None,
            },
            Body::Composite(_) => None,
        };
        // A setter with a reachable precondition would have made `cur`
        // reachable; `None` here cannot happen for an unreachable literal.
        let Some(needs) = needs else {
            return Explanation {
                steps,
                end: End::NoSetter(cur),
            };
        };
        steps.push(Step {
            lit: cur,
            skill,
            needs,
        });
        if seen.contains(&needs) {
            return Explanation {
                steps,
                end: End::Circular(needs),
            };
        }
        if steps.len() >= MAX_STEPS {
            return Explanation {
                steps,
                end: End::Truncated,
            };
        }
        seen.push(needs);
        cur = needs;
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
