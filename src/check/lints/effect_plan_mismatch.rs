//! `hpd::effect_plan_mismatch`: a composite's stated `effect` or `pre`
//! disagrees with what its plan derives (`check::derive`): a stated effect
//! the plan does not end with, or a stated `pre` from which some step's
//! condition may not hold.

use super::Context;
use crate::check::diagnostic::{codes, Diagnostic};
use crate::check::model::{Body, Lit, Precondition, VarId};
use std::collections::HashMap;

pub fn check(cx: &Context<'_>, out: &mut Vec<Diagnostic>) {
    let model = cx.model;
    for id in 0..model.skills.len() {
        let s = &model.skills[id];
        let Body::Composite(c) = &s.body else {
            continue;
        };
        let Some(derived) = &c.derived else { continue };
        if cx.scope_broken[s.file.0 as usize] {
            continue;
        }
        let mut new = Vec::new();
        if let Some(stated) = &c.stated_effect {
            for &(v, val) in stated {
                let span = c
                    .stated_effect_spans
                    .iter()
                    .find(|&&(sv, _)| sv == v)
                    .map_or(s.span, |&(_, sp)| sp);
                let got = derived
                    .effect
                    .iter()
                    .find(|&&(dv, _)| dv == v)
                    .map(|&(_, x)| x);
                if got == Some(val) {
                    continue;
                }
                let message = match got {
                    Some(_) => format!(
                        "the plan of `{}` ends with `{}`, but its stated effect says `{}`",
                        s.name,
                        model.lit_text((v, !val)),
                        model.lit_text((v, val))
                    ),
                    None => format!(
                        "the plan of `{}` does not set `{}`, but its stated effect says so",
                        s.name,
                        model.lit_text((v, val))
                    ),
                };
                let effect_text = if derived.effect.is_empty() {
                    "nothing".to_string()
                } else {
                    derived
                        .effect
                        .iter()
                        .map(|&l| model.lit_text(l))
                        .collect::<Vec<_>>()
                        .join(", ")
                };
                new.push(
                    Diagnostic::error(codes::EFFECT_PLAN_MISMATCH, s.file, span, message)
                        .with_label("stated here")
                        .with_secondary(s.file, s.span, format!("its plan's effect: {effect_text}"))
                        .with_help(
                            "change the stated `effect` to what the plan does, or change the plan",
                        ),
                );
            }
        }
        if let Some(pre) = &c.stated_pre {
            // From every state where the stated `pre` holds, each step
            // must find its own condition true.
            'cubes: for cube in &pre.cubes {
                let mut known: HashMap<VarId, bool> = cube.iter().copied().collect();
                for (i, &step) in c.plan.iter().enumerate() {
                    let need: Vec<Vec<Lit>> = match &model.skills[step].body {
                        Body::Primitive(p) => match &p.pre {
                            Precondition::Known(d) => d.cubes.clone(),
                            Precondition::Unknown => vec![Vec::new()],
                        },
                        Body::Composite(k) => {
                            vec![k
                                .derived
                                .as_ref()
                                .map(|d| d.pre.clone())
                                .unwrap_or_default()]
                        }
                    };
                    let missing = need
                        .iter()
                        .map(|nc| {
                            nc.iter()
                                .copied()
                                .filter(|&(v, val)| known.get(&v) != Some(&val))
                                .collect::<Vec<_>>()
                        })
                        .min_by_key(Vec::len)
                        .unwrap_or_default();
                    if !missing.is_empty() {
                        let step_name = &model.skills[step].name;
                        let m = model.cube_text(&missing);
                        let span = c.stated_pre_span.unwrap_or(s.span);
                        let step_span = c.plan_spans.get(i).copied().unwrap_or(s.span);
                        new.push(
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
                            .with_help(format!(
                                "add `{m}` to the `pre`, or put a step that achieves it before `{step_name}`; the plan derives `pre {}`",
                                model.cube_text(&derived.pre)
                            )),
                        );
                        break 'cubes;
                    }
                    let eff: Vec<Lit> = match &model.skills[step].body {
                        Body::Primitive(p) => p.effect.clone(),
                        Body::Composite(k) => k
                            .derived
                            .as_ref()
                            .map(|d| d.effect.clone())
                            .unwrap_or_default(),
                    };
                    for (v, val) in eff {
                        known.insert(v, val);
                    }
                }
            }
        }
        out.extend(new);
    }
}
