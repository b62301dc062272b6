//! `hpd::unreachable_goal`: a curriculum entry or the goal that no
//! sequence of skills reaches from the start state (`check::reach`, the
//! test `run`, `plan` and `explain` use too), with the first missing step
//! of the chain that fails.

use super::Context;
use crate::check::diagnostic::{codes, Diagnostic, Diagnostics};
use crate::check::model::{GoalDef, Model};
use crate::check::reach::{self, Unreachable};
use crate::check::source::SourceMap;
use crate::ir;
use crate::syntax::ast::Span;

pub fn check(cx: &Context<'_>, out: &mut Vec<Diagnostic>) {
    let model = cx.model;
    if model.curriculum.is_empty() && model.goal.is_none() {
        return;
    }
    let problem = reach::Problem::from_model(model);
    let goals = model
        .curriculum
        .iter()
        .map(|g| (g, "curriculum goal"))
        .chain(model.goal.iter().map(|g| (g, "goal")));
    for (g, what) in goals {
        if let Some(u) = problem.unreachable(&g.lits) {
            out.push(report(model, g, what, &u));
        }
    }
}

fn report(m: &Model, g: &GoalDef, what: &str, u: &Unreachable) -> Diagnostic {
    let (reason, help) = u.describe(&|l| m.lit_text(l), &|v| m.vars[v].name.clone(), &|s| {
        m.skills[s].name.clone()
    });
    let more = match u.more {
        0 => String::new(),
        k => format!(" (and {k} more of its literals)"),
    };
    let span = g.lit_spans.get(u.literal).copied().unwrap_or(g.span);
    let mut d = Diagnostic::error(
        codes::UNREACHABLE_GOAL,
        g.file,
        span,
        format!(
            "{what} `{}` cannot be reached from the start state{more}: {reason}",
            m.cube_text(&g.lits)
        ),
    )
    .with_label("unreachable")
    .with_help(help);
    for (s, needs) in u.named_skills() {
        let sk = &m.skills[s];
        let text = match &u.end {
            reach::End::Breaks { skill, lit, .. } if *skill == s && *lit == needs => {
                format!("sets `{}`", m.lit_text(needs))
            }
            _ => format!("needs `{}`", m.lit_text(needs)),
        };
        d = d.with_secondary(sk.file, sk.span, text);
    }
    d
}

/// The same test for a goal given on the command line (`--goal`, or the
/// goal `explain` is asked about) against a lowered domain: `None` when it
/// may be reachable, else the report, pointing into a source named
/// `--goal` that holds the goal as written back from its literals.
pub fn for_domain(domain: &ir::Domain, goal: &ir::Cube) -> Option<(SourceMap, Diagnostics)> {
    let lits: Vec<(usize, bool)> = goal.literals().collect();
    let u = reach::Problem::from_domain(domain).unreachable(&lits)?;
    let lit = |(v, val): (usize, bool)| {
        if val {
            domain.vars[v].clone()
        } else {
            format!("!{}", domain.vars[v])
        }
    };
    let mut text = String::new();
    let mut spans = Vec::with_capacity(lits.len());
    for (i, &l) in lits.iter().enumerate() {
        if i > 0 {
            text.push_str(" & ");
        }
        let start = text.len();
        text.push_str(&lit(l));
        spans.push(Span::new(start, text.len()));
    }
    let (reason, help) = u.describe(&lit, &|v| domain.vars[v].clone(), &|s| {
        domain.skills[s].name.clone()
    });
    let more = match u.more {
        0 => String::new(),
        k => format!(" (and {k} more of its literals)"),
    };
    let mut sources = SourceMap::new();
    let file = sources.add_virtual("--goal", &text);
    let d = Diagnostic::error(
        codes::UNREACHABLE_GOAL,
        file,
        spans
            .get(u.literal)
            .copied()
            .unwrap_or(Span::new(0, text.len())),
        format!("the goal `{text}` cannot be reached from the start state{more}: {reason}"),
    )
    .with_label("unreachable")
    .with_help(format!(
        "{help}; `hpdc explain` shows what each skill needs"
    ));
    Some((sources, Diagnostics(vec![d])))
}
