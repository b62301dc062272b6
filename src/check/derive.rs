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
//! `pre` has alternatives (`|`), the step uses, among the alternatives no
//! earlier step rules out (by its chosen condition or its effect), the
//! cube closest to the state the plan has produced so far, starting from
//! the domain's start state (fewest unsatisfied literals, ties to the
//! first written) — the choice the planner makes
//! (`ir::Condition::closest_cube`), less the alternatives that could
//! never hold there.
//!
//! The rule itself (backwards for the condition, forwards for the effect
//! and for whether the plan can run at all) is `ir::compose`'s, shared with
//! the library, refinement and export; this file chooses each step's cube
//! and hands the steps over.
//!
//! What it must never do: recurse along plans (an iterative order is
//! computed once), or derive anything for a skill in a cycle.

use super::diagnostic::{codes, Diagnostic};
use super::model::{remove_matching, Body, Cube, Derived, Lit, Model, Precondition, SkillId};
use crate::ir::compose::{self, Step};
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

fn derive(model: &Model, start: &[bool], plan: &[SkillId], intended: Option<&[Lit]>) -> Derived {
    let parts: Vec<(Vec<Cube>, &[Lit])> = plan.iter().map(|&k| forward_parts(model, k)).collect();
    let steps: Vec<Step<'_>> = parts
        .iter()
        .map(|(alternatives, achieves)| Step {
            alternatives,
            achieves,
        })
        .collect();
    let d = compose::derive(&|v| start[v], &steps);
    let side_effects = match intended {
        Some(i) => remove_matching(&d.effect, i),
        None => Vec::new(),
    };
    Derived {
        pre: d.pre,
        effect: d.effect,
        side_effects,
        blocked: d.blocked,
    }
}

/// A step's condition alternatives and effect as the forward checks see
/// them: a primitive's `pre` (`pre ?`: anything), a composite's derived
/// condition and effect.
fn forward_parts(model: &Model, s: SkillId) -> (Vec<Cube>, &[Lit]) {
    match &model.skills[s].body {
        Body::Primitive(p) => match &p.pre {
            Precondition::Known(d) => (d.cubes.clone(), &p.effect),
            Precondition::Unknown => (vec![Vec::new()], &p.effect),
        },
        Body::Composite(c) => match &c.derived {
            Some(d) => (vec![d.pre.clone()], &d.effect),
            None => (vec![Vec::new()], &[]),
        },
    }
}

/// `hpd::plan_cannot_run` for composite `id` when an earlier step of its
/// plan undoes what a later one needs, with the span on the step that
/// cannot run and a label on the one that undid it.
pub fn cannot_run(model: &Model, id: SkillId) -> Option<Diagnostic> {
    let s = &model.skills[id];
    let Body::Composite(c) = &s.body else {
        return None;
    };
    let b = c.derived.as_ref()?.blocked.as_ref()?;
    let name = |i: usize| &model.skills[c.plan[i]].name;
    let span = |i: usize| c.plan_spans.get(i).copied().unwrap_or(s.span);
    let (step, by) = (name(b.step), name(b.by));
    let needs = model.lit_text(b.needs);
    let undone = model.lit_text((b.needs.0, !b.needs.1));
    let (alternatives, _) = forward_parts(model, c.plan[b.step]);
    let what = if alternatives.len() > 1 {
        format!("every alternative of `{step}`'s condition needs what an earlier step rules out, such as `{needs}`")
    } else {
        format!("`{step}` needs `{needs}`")
    };
    let (why, label, between) = if b.by_effect {
        (
            format!("`{by}` before it sets `{undone}`"),
            format!("sets `{undone}`"),
            "",
        )
    } else {
        (
            format!("`{by}` before it needs `{undone}`"),
            format!("needs `{undone}`"),
            " and no step between sets it",
        )
    };
    Some(
        Diagnostic::error(
            codes::PLAN_CANNOT_RUN,
            s.file,
            span(b.step),
            format!(
                "the plan of `{}` cannot run: {what}, but {why}{between}",
                s.name
            ),
        )
        .with_label(format!("needs `{needs}`"))
        .with_secondary(s.file, span(b.by), label)
        .with_help(format!(
            "no start state lets this plan run to its end; put a step that achieves `{needs}` between `{by}` and `{step}`, or reorder the plan"
        )),
    )
}

/// `hpd::effect_plan_mismatch` for composite `id` when its stated `pre`
/// does not ensure that each step of its plan finds its own condition
/// (from every state where the `pre` holds), for the first alternative of
/// the `pre` where one does not.
pub fn stated_pre_unmet(model: &Model, id: SkillId) -> Option<Diagnostic> {
    let s = &model.skills[id];
    let Body::Composite(c) = &s.body else {
        return None;
    };
    let (pre, derived) = (c.stated_pre.as_ref()?, c.derived.as_ref()?);
    let parts: Vec<(Vec<Cube>, &[Lit])> = c.plan.iter().map(|&k| forward_parts(model, k)).collect();
    for cube in &pre.cubes {
        let steps = parts.iter().map(|(alternatives, achieves)| Step {
            alternatives,
            achieves,
        });
        let Some(u) = compose::first_unmet(cube, steps) else {
            continue;
        };
        let step_name = &model.skills[c.plan[u.step]].name;
        let m = model.cube_text(&u.missing);
        let d = model.cube_text(&derived.pre);
        let span = c.stated_pre_span.unwrap_or(s.span);
        let step_span = c.plan_spans.get(u.step).copied().unwrap_or(s.span);
        // Add `m`, unless the `pre` (or a step before) already says
        // otherwise: then adding it would contradict.
        let help = if u.contradicted {
            format!("where the `pre` holds, the steps before `{step_name}` do not leave `{m}`; change the `pre` (the plan derives `pre {d}`), or put a step that achieves `{m}` before `{step_name}`")
        } else {
            format!("add `{m}` to the `pre`, or put a step that achieves it before `{step_name}`; the plan derives `pre {d}`")
        };
        return Some(
            Diagnostic::error(
                codes::EFFECT_PLAN_MISMATCH,
                s.file,
                span,
                format!(
                    "the stated `pre` of `{}` does not ensure its plan can run: step `{step_name}` needs `{m}`",
                    s.name
                ),
            )
            .with_label(format!("holds where `{m}` may not"))
            .with_secondary(s.file, step_span, format!("needs `{m}`"))
            .with_help(help),
        );
    }
    None
}
