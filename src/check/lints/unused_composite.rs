//! `hpd::unused_composite` (warning): a composite of a domain file that
//! no plan uses and whose effect helps no curriculum entry or the goal
//! (backwards relevance, `check::reach::relevant`). Libraries are left
//! alone: their composites are there to be used by others.

use super::Context;
use crate::check::diagnostic::{codes, Diagnostic};
use crate::check::model::Body;
use crate::check::reach;

pub fn check(cx: &Context<'_>, out: &mut Vec<Diagnostic>) {
    let m = cx.model;
    let rel = reach::relevant(m);
    let mut in_plan = vec![false; m.skills.len()];
    for s in &m.skills {
        if let Body::Composite(c) = &s.body {
            for &p in &c.plan {
                in_plan[p] = true;
            }
        }
    }
    for (id, s) in m.skills.iter().enumerate() {
        if !matches!(s.body, Body::Composite(_)) || in_plan[id] {
            continue;
        }
        let is_library = cx.skills_library[s.file.0 as usize]
            || cx.loader.info(s.file).is_some_and(|i| !i.uses.is_empty());
        if is_library {
            continue;
        }
        if s.intended_effect()
            .iter()
            .any(|&l| reach::is_relevant(&rel, l))
        {
            continue;
        }
        out.push(
            Diagnostic::warning(
                codes::UNUSED_COMPOSITE,
                s.file,
                s.span,
                format!("composite skill `{}` is never used", s.name),
            )
            .with_label("in no plan, and helps no goal")
            .with_help("no plan uses it and its effect helps no curriculum entry or the goal; use it or remove it"),
        );
    }
}
