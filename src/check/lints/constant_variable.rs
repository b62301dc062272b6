//! `hpd::constant_variable` (warning): a variable no skill's effect
//! changes.

use super::Context;
use crate::check::diagnostic::{codes, Diagnostic};
use crate::check::reach;

pub fn check(cx: &Context<'_>, out: &mut Vec<Diagnostic>) {
    let m = cx.model;
    let start = m.start_values();
    for v in reach::constant_vars(m) {
        let d = &m.vars[v];
        out.push(
            Diagnostic::warning(
                codes::CONSTANT_VARIABLE,
                d.file,
                d.span,
                format!("no skill changes `{}`", d.name),
            )
            .with_label(format!("always {}", start[v]))
            .with_help("add a skill whose effect sets or clears it, or remove it from `state`"),
        );
    }
}
