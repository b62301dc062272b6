//! `hpd::effect_plan_mismatch`: a composite's stated `effect` or `pre`
//! disagrees with what its plan derives (`check::derive`): a stated effect
//! the plan does not end with, or a stated `pre` from which some step's
//! condition may not hold (`derive::stated_pre_unmet`; not judged for a
//! plan that cannot run at all, which `plan_cannot_run` reports).

use super::Context;
use crate::check::derive;
use crate::check::diagnostic::{codes, Diagnostic};
use crate::check::model::Body;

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
        // A plan that cannot run is one mistake, reported by
        // `plan_cannot_run`: its stated `pre` is not judged as well.
        if derived.blocked.is_none() {
            new.extend(derive::stated_pre_unmet(model, id));
        }
        out.extend(new);
    }
}
