//! `hpdc explain`: "what do I need for GOAL?" as the chain of conditions
//! from the start state, and relaxed reachability of a goal.
//!
//! What it is for: a person-readable account of which skills achieve a goal
//! and what each of them needs, down to skills that need nothing the start
//! state lacks; from what the agent believes (the file's `pre`, or a
//! library's beliefs).
//!
//! Whether the goal can be reached at all is not its question:
//! `check::reach` answers that for every command (`hpdc explain` asks it
//! first and reports an unreachable goal as `hpd::unreachable_goal`).
//!
//! What it must never do: recurse without bound (every literal is explained
//! once; later mentions say "see above"), or print in hash order.

use crate::ir::{Cube, Domain, SkillId, State, VarId};
use std::collections::BTreeSet;
use std::fmt::Write as _;

/// The primitives whose effect makes literal `(v, val)` hold, in skill
/// order.
pub fn achievers(domain: &Domain, v: VarId, val: bool) -> Vec<SkillId> {
    domain
        .primitives()
        .filter(|&id| {
            let e = domain.skills[id].effect();
            if val {
                e.set.get(v)
            } else {
                e.clear.get(v)
            }
        })
        .collect()
}

fn lit(domain: &Domain, (v, val): (VarId, bool)) -> String {
    if val {
        format!("`{}`", domain.vars[v])
    } else {
        format!("`!{}`", domain.vars[v])
    }
}

fn and_list(items: &[String]) -> String {
    match items.len() {
        0 => String::new(),
        1 => items[0].clone(),
        _ => format!(
            "{} and {}",
            items[..items.len() - 1].join(", "),
            items[items.len() - 1]
        ),
    }
}

/// The explanation of `goal` from the domain's start state.
pub fn explain(domain: &Domain, goal: &Cube) -> String {
    let s0 = &domain.start;
    let mut out = String::new();
    let mut seen: BTreeSet<(VarId, bool)> = BTreeSet::new();
    let mut order: Vec<SkillId> = Vec::new();
    let goal_lits: Vec<(VarId, bool)> = goal.literals().collect();
    let _ = writeln!(
        out,
        "To get {}:",
        and_list(
            &goal_lits
                .iter()
                .map(|&l| lit(domain, l))
                .collect::<Vec<_>>()
        )
    );
    for &l in &goal_lits {
        explain_literal(domain, s0, l, 1, &mut seen, &mut order, &mut out);
    }
    // One skill can achieve several goal literals (`effect a, !b`): it is
    // one step, not two.
    let mut listed = vec![false; domain.skills.len()];
    order.retain(|&id| !std::mem::replace(&mut listed[id], true));
    if order.is_empty() {
        let _ = writeln!(out, "Nothing to do: it holds at the start.");
    } else {
        let names: Vec<&str> = order
            .iter()
            .map(|&id| domain.skills[id].name.as_str())
            .collect();
        let _ = writeln!(
            out,
            "In order ({} skill{}): {}",
            names.len(),
            if names.len() == 1 { "" } else { "s" },
            names.join(", ")
        );
        if let Some(why) = order_fails(domain, goal, &order) {
            let _ = writeln!(
                out,
                "Note: this order ignores what steps undo; followed from the start,\n  \
                 {why}.\n  `hpdc plan` gives an order that works."
            );
        }
    }
    out
}

/// Why following `order` from the start state with the believed conditions
/// does not reach `goal` (the chain above is delete-relaxed: a skill that
/// clears a literal a later step needs is not accounted for), or `None`
/// when it does. A `pre ?` skill is taken to succeed.
fn order_fails(domain: &Domain, goal: &Cube, order: &[SkillId]) -> Option<String> {
    let mut s = domain.start.clone();
    for &id in order {
        if let Some(cond) = domain.believed(id) {
            if !cond.holds(&s) {
                let missing = cond
                    .closest_cube(&s)
                    .map(|c| c.unsatisfied_in(&s))
                    .map(|c| and_list(&c.literals().map(|l| lit(domain, l)).collect::<Vec<_>>()))
                    .unwrap_or_default();
                return Some(format!(
                    "`{}` would fail: it needs {missing}, which an earlier step undid",
                    domain.skills[id].name
                ));
            }
        }
        domain.skills[id].effect().apply(&mut s);
    }
    let missing = goal.unsatisfied_in(&s);
    (!missing.is_empty()).then(|| {
        format!(
            "the goal does not hold at the end ({} undone)",
            and_list(
                &missing
                    .literals()
                    .map(|l| lit(domain, l))
                    .collect::<Vec<_>>()
            )
        )
    })
}

fn explain_literal(
    domain: &Domain,
    s0: &State,
    l: (VarId, bool),
    depth: usize,
    seen: &mut BTreeSet<(VarId, bool)>,
    order: &mut Vec<SkillId>,
    out: &mut String,
) {
    let pad = "  ".repeat(depth);
    let (v, val) = l;
    if s0.get(v) == val {
        let _ = writeln!(out, "{pad}{} holds at the start", lit(domain, l));
        return;
    }
    if !seen.insert(l) {
        let _ = writeln!(out, "{pad}{} (see above)", lit(domain, l));
        return;
    }
    let skills = achievers(domain, v, val);
    // The achiever whose believed condition is closest to the start state
    // (first of equals): the one the planner would prefer among primitives.
    let Some(&chosen) = skills.iter().min_by_key(|&&id| match domain.believed(id) {
        Some(c) => c.distance(s0),
        None => 0,
    }) else {
        let _ = writeln!(out, "{pad}{}: no skill achieves it", lit(domain, l));
        return;
    };
    let name = &domain.skills[chosen].name;
    let others: Vec<&str> = skills
        .iter()
        .filter(|&&id| id != chosen)
        .map(|&id| domain.skills[id].name.as_str())
        .collect();
    let alt = if others.is_empty() {
        String::new()
    } else {
        format!(" (also: {})", others.join(", "))
    };
    let cond = domain.believed(chosen);
    let Some(cond) = cond else {
        let _ = writeln!(
            out,
            "{pad}{} ← {name}, whose condition is unknown (`pre ?`){alt}",
            lit(domain, l)
        );
        order.push(chosen);
        return;
    };
    if cond.is_always() {
        let _ = writeln!(out, "{pad}{} ← {name} (no condition){alt}", lit(domain, l));
        order.push(chosen);
        return;
    }
    let words = |c: &Cube| and_list(&c.literals().map(|x| lit(domain, x)).collect::<Vec<_>>());
    let need = if cond.is_conjunction() {
        words(&cond.cubes[0])
    } else {
        cond.cubes
            .iter()
            .map(|c| {
                if c.len() > 1 {
                    format!("({})", words(c))
                } else {
                    words(c)
                }
            })
            .collect::<Vec<_>>()
            .join(" or ")
    };
    let _ = writeln!(
        out,
        "{pad}{} ← {name}, which needs {need}{alt}",
        lit(domain, l)
    );
    if let Some(cube) = cond.closest_cube(s0) {
        if !cond.is_conjunction() {
            let _ = writeln!(out, "{pad}  (closest to the start: {})", words(cube));
        }
        let lits: Vec<(VarId, bool)> = cube.literals().collect();
        for sub in lits {
            explain_literal(domain, s0, sub, depth + 1, seen, order, out);
        }
    }
    order.push(chosen);
}
