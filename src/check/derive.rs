//! Composites: plan cycles, a valid order, and what a plan derives.
//!
//! The derivation follows the paper (Skill learning) and the reference's
//! `Skill.get_condition`: walking the plan backwards from the last step's
//! condition, what each earlier step achieves is removed and that step's
//! own condition is added (on a conflict the later requirement wins). The
//! derived effect is the sequential composition of the steps' effects
//! (later writes win); side effects are the derived effect minus the
//! intended (stated) effect.
//!
//! A step's condition is: a primitive's `pre` (`pre ?` contributes
//! nothing; a belief is not the truth and is not used), a composite's
//! derived condition. A step's effect is what it actually does: a
//! primitive's effect, a composite's derived effect. When a primitive's
//! `pre` has alternatives (`|`), the step uses the cube closest to the
//! state the plan has produced so far, starting from the domain's start
//! state (fewest unsatisfied literals, ties to the first written) — the
//! same choice the planner makes (`ir::Condition::closest_cube`).
//!
//! What it must never do: recurse along plans (an iterative order is
//! computed once), or derive anything for a skill in a cycle.

use super::model::{
    remove_matching, then, union_first_wins, Body, Cube, Derived, Lit, Model, Precondition, SkillId,
};
use std::collections::HashMap;

/// A plan cycle: the skills on it, starting and ending at the same one,
/// with, for each step, the index in the previous skill's plan.
pub struct Cycle {
    pub skills: Vec<SkillId>,
    /// `steps[i]` is the position in `skills[i]`'s plan of `skills[i + 1]`.
    pub steps: Vec<usize>,
}

/// Find plan cycles (each strongly connected group reported once, by the
/// first back edge a depth-first walk in source order meets) and return
/// them with the topological order of the skills not on any cycle path.
pub fn order(model: &Model) -> (Vec<SkillId>, Vec<Cycle>) {
    let n = model.skills.len();
    let plan = |id: SkillId| -> &[SkillId] {
        match &model.skills[id].body {
            Body::Composite(c) => &c.plan,
            Body::Primitive(_) => &[],
        }
    };
    // Iterative DFS: 0 unseen, 1 on stack, 2 done.
    let mut colour = vec![0u8; n];
    let mut cycles: Vec<Cycle> = Vec::new();
    let mut in_cycle = vec![false; n];
    for root in 0..n {
        if colour[root] != 0 || plan(root).is_empty() {
            continue;
        }
        let mut stack: Vec<(SkillId, usize)> = vec![(root, 0)];
        colour[root] = 1;
        while let Some(&(id, next)) = stack.last() {
            let p = plan(id);
            if next < p.len() {
                if let Some(top) = stack.last_mut() {
                    top.1 += 1;
                }
                let t = p[next];
                match colour[t] {
                    0 => {
                        colour[t] = 1;
                        stack.push((t, 0));
                    }
                    1 => {
                        let from = stack.iter().position(|&(s, _)| s == t).unwrap_or(0);
                        let members: Vec<SkillId> = stack[from..].iter().map(|&(s, _)| s).collect();
                        if members.iter().all(|&m| !in_cycle[m]) {
                            for &m in &members {
                                in_cycle[m] = true;
                            }
                            let mut skills = members.clone();
                            skills.push(t);
                            // The step index taken out of each member is
                            // one less than its `next` counter.
                            let steps = stack[from..].iter().map(|&(_, nx)| nx - 1).collect();
                            cycles.push(Cycle { skills, steps });
                        }
                    }
                    _ => {}
                }
            } else {
                colour[id] = 2;
                stack.pop();
            }
        }
    }
    // Stable topological order: source order, a composite deferred until
    // its last unplaced step is placed. Skills that depend on a cycle are
    // never placed.
    let mut placed = vec![false; n];
    let mut waiting: HashMap<SkillId, Vec<SkillId>> = HashMap::new();
    let mut pending_count = vec![0usize; n];
    let mut topo = Vec::with_capacity(n);
    for id in 0..n {
        let mut missing = 0;
        let mut deps: Vec<SkillId> = plan(id).to_vec();
        deps.sort_unstable();
        deps.dedup();
        for d in deps {
            if !placed[d] {
                missing += 1;
                waiting.entry(d).or_default().push(id);
            }
        }
        pending_count[id] = missing;
        if missing == 0 && !in_cycle[id] {
            let mut work = vec![id];
            while let Some(s) = work.pop() {
                placed[s] = true;
                topo.push(s);
                if let Some(ws) = waiting.remove(&s) {
                    // Release in reverse so the earliest waiter is placed first.
                    for &w in ws.iter().rev() {
                        pending_count[w] -= 1;
                        if pending_count[w] == 0 && !in_cycle[w] {
                            work.push(w);
                        }
                    }
                }
            }
        }
    }
    (topo, cycles)
}

/// Derive every composite's condition, effect and side effects, in `topo`
/// order so a step's own derivation is always ready.
pub fn derive_all(model: &mut Model) {
    let start = model.start_values();
    let topo = model.topo.clone();
    for id in topo {
        let Body::Composite(c) = &model.skills[id].body else {
            continue;
        };
        let d = derive(model, &start, &c.plan, c.stated_effect.as_deref());
        if let Body::Composite(c) = &mut model.skills[id].body {
            c.derived = Some(d);
        }
    }
}

/// A step's (condition cube, effect) given the state so far.
fn step_parts(model: &Model, s: SkillId, value: &dyn Fn(usize) -> bool) -> (Cube, Vec<Lit>) {
    match &model.skills[s].body {
        Body::Primitive(p) => {
            let pre = match &p.pre {
                Precondition::Known(d) => d
                    .cubes
                    .iter()
                    .min_by_key(|c| c.iter().filter(|&&(v, val)| value(v) != val).count())
                    .cloned()
                    .unwrap_or_default(),
                Precondition::Unknown => Vec::new(),
            };
            (pre, p.effect.clone())
        }
        Body::Composite(c) => {
            let d = c.derived.clone().unwrap_or_default();
            (d.pre, d.effect)
        }
    }
}

fn derive(model: &Model, start: &[bool], plan: &[SkillId], intended: Option<&[Lit]>) -> Derived {
    // Forward: choose each step's cube and compose the effects.
    let mut overlay: HashMap<usize, bool> = HashMap::new();
    let mut conds: Vec<Cube> = Vec::with_capacity(plan.len());
    let mut effects: Vec<Vec<Lit>> = Vec::with_capacity(plan.len());
    let mut effect: Vec<Lit> = Vec::new();
    for &s in plan {
        let value = |v: usize| overlay.get(&v).copied().unwrap_or(start[v]);
        let (pre, eff) = step_parts(model, s, &value);
        for &(v, val) in &eff {
            overlay.insert(v, val);
        }
        effect = then(&effect, &eff);
        conds.push(pre);
        effects.push(eff);
    }
    // Backward: the reference's condition of a plan.
    let mut pre: Cube = conds.last().cloned().unwrap_or_default();
    for i in (0..plan.len().saturating_sub(1)).rev() {
        pre = remove_matching(&pre, &effects[i]);
        pre = union_first_wins(&pre, &conds[i]);
    }
    let side_effects = match intended {
        Some(i) => remove_matching(&effect, i),
        None => Vec::new(),
    };
    Derived {
        pre,
        effect,
        side_effects,
    }
}
