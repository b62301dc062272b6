//! `hpd::pre_stricter_than_plan` (warning): a composite's stated `pre`
//! asks for more than its plan needs. The plan runs from every state where
//! the derived `pre` holds (`check::derive`), and the stated one, a single
//! conjunction, adds literals to it, so the planner will not use the skill
//! in states where it would work. Often intended (a skill meant only for
//! some states), so a warning, not an error; the other direction, a stated
//! `pre` from which the plan may not run, is `effect_plan_mismatch`'s.
//!
//! Libraries are left alone (as by `unused_composite`): an exported
//! library states the condition its learner believed, which is the point
//! of reviewing it, not a mistake.
//!
//! What it must never do: judge a composite whose derivation failed or
//! whose stated `pre` does not ensure its plan (errors, reported already;
//! warnings run only on a model without errors), a disjunctive stated
//! `pre`, or a plan with a step whose condition is a disjunction or `pre ?`
//! at any depth (the derived `pre` is then one conjunction standing for
//! several, and a warning must never be wrong).

use super::Context;
use crate::check::diagnostic::{codes, Diagnostic};
use crate::check::model::{Body, Model, Precondition};

/// Per skill: whether its condition is one conjunction all the way down
/// (a primitive's known `pre` with one alternative; a composite whose
/// plan's steps all are), so that a composite's derived `pre` is exactly
/// where its plan runs. An explicit stack: plans may nest deeply.
fn conjunctive(m: &Model) -> Vec<bool> {
    let n = m.skills.len();
    let mut done: Vec<Option<bool>> = vec![None; n];
    for root in 0..n {
        let mut stack = vec![root];
        while let Some(&k) = stack.last() {
            if done[k].is_some() {
                stack.pop();
                continue;
            }
            match &m.skills[k].body {
                Body::Primitive(p) => {
                    done[k] = Some(matches!(&p.pre, Precondition::Known(d) if d.cubes.len() <= 1));
                    stack.pop();
                }
                Body::Composite(c) => {
                    if let Some(&next) = c.plan.iter().find(|&&s| done[s].is_none() && s != k) {
                        stack.push(next);
                    } else {
                        done[k] = Some(c.plan.iter().all(|&s| s != k && done[s] == Some(true)));
                        stack.pop();
                    }
                }
            }
            // A cycle (an error, so warnings do not run) must not loop here.
            if stack.len() > n + 1 {
                return vec![false; n];
            }
        }
    }
    done.into_iter().map(|d| d.unwrap_or(false)).collect()
}

pub fn check(cx: &Context<'_>, out: &mut Vec<Diagnostic>) {
    let m = cx.model;
    let exact = conjunctive(m);
    for (id, s) in m.skills.iter().enumerate() {
        let Body::Composite(c) = &s.body else {
            continue;
        };
        let (Some(stated), Some(derived)) = (&c.stated_pre, &c.derived) else {
            continue;
        };
        if derived.blocked.is_some() || cx.scope_broken[s.file.0 as usize] || !exact[id] {
            continue;
        }
        let is_library = cx.skills_library[s.file.0 as usize]
            || cx.loader.info(s.file).is_some_and(|i| !i.uses.is_empty());
        if is_library {
            continue;
        }
        let [cube] = stated.cubes.as_slice() else {
            continue;
        };
        // A stated `pre` that ensures the plan contains the derived one.
        if !derived.pre.iter().all(|l| cube.contains(l)) {
            continue;
        }
        let extra: Vec<_> = cube
            .iter()
            .filter(|l| !derived.pre.contains(l))
            .copied()
            .collect();
        if extra.is_empty() {
            continue;
        }
        let extra_text = m.cube_text(&extra);
        let derived_text = m.cube_text(&derived.pre);
        out.push(
            Diagnostic::warning(
                codes::PRE_STRICTER_THAN_PLAN,
                s.file,
                c.stated_pre_span.unwrap_or(s.span),
                format!(
                    "the stated `pre` of `{}` asks for `{extra_text}`, which its plan does not need",
                    s.name
                ),
            )
            .with_label(format!("the plan derives `pre {derived_text}`"))
            .with_help(format!(
                "if the skill is meant only for states where `{extra_text}` holds, keep it; otherwise write `pre {derived_text}` (or leave `pre` out: it is derived)"
            )),
        );
    }
}
