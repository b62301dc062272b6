//! `hpd::plan_cycle`: a composite whose plan uses the composite itself,
//! directly or through other composites. The report follows the chain of
//! steps that closes the cycle.

use super::Context;
use crate::check::derive;
use crate::check::diagnostic::{codes, Diagnostic};
use crate::check::model::{Body, Model};
use crate::check::source::FileId;
use crate::syntax::ast::Span;

/// One report per cycle `derive::order` found.
pub fn check(cx: &Context<'_>, cycles: &[derive::Cycle]) -> Vec<Diagnostic> {
    cycles.iter().filter_map(|c| one(cx.model, c)).collect()
}

fn one(model: &Model, c: &derive::Cycle) -> Option<Diagnostic> {
    let names: Vec<String> = c
        .skills
        .iter()
        .map(|&s| format!("`{}`", model.skills[s].name))
        .collect();
    let step_span = |m: &Model, i: usize| -> Option<(FileId, Span)> {
        let s = &m.skills[c.skills[i]];
        match &s.body {
            Body::Composite(k) => k.plan_spans.get(c.steps[i]).map(|&sp| (s.file, sp)),
            Body::Primitive(_) => None,
        }
    };
    let (f, span) = step_span(model, 0)?;
    let first = &model.skills[c.skills[0]].name;
    let mut d = Diagnostic::error(
        codes::PLAN_CYCLE,
        f,
        span,
        format!("the plan of `{first}` uses `{first}` itself: {}", names.join(" → ")),
    )
    .with_label(format!("{} uses {}", names[0], names[1]))
    .with_help("a composite cannot contain itself, even through other composites; remove one of these steps");
    for i in 1..c.steps.len() {
        if let Some((sf, sp)) = step_span(model, i) {
            d = d.with_secondary(sf, sp, format!("{} uses {}", names[i], names[i + 1]));
        }
    }
    Some(d)
}
