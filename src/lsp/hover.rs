//! Hover: what the checker knows of the name under the cursor, as
//! Markdown. A primitive: its `pre`, `effect`, `fail`, the belief a
//! library states about it, and the skills that need what it sets. A
//! composite: the condition, effect and side effects the checker derived
//! (`check::derive`, on `ir::compose`) and its plan flattened to
//! primitives. A variable: the skills that set, clear and need it.
//!
//! What it must never do: derive anything itself (a composite whose
//! derivation the checker did not reach says so), or print an unbounded
//! list (a variable needed by 10,000 skills names the first few).

use super::index::{Analyzed, Kind};
use crate::check::model::{Body, Dnf, Model, Precondition, SkillDef};
use crate::check::FileId;

/// How many skills a list in a hover names before "and N more".
const LIST_CAP: usize = 12;
/// How many primitives a flattened plan shows.
const FLAT_CAP: usize = 64;

/// The hover text at `offset` of `file`, with the span it is about.
pub fn hover(
    a: &Analyzed,
    file: FileId,
    offset: usize,
) -> Option<(String, crate::syntax::ast::Span)> {
    let o = a.at(file, offset)?;
    let m = &a.analysis.checked.model;
    let text = match o.kind {
        Kind::Skill => match m.skills.iter().find(|s| s.name == o.name) {
            Some(s) => skill(m, s),
            None => format!("**skill `{}`**: not declared in this domain", o.name),
        },
        Kind::Variable => match m.vars.iter().position(|v| v.name == o.name) {
            Some(v) => variable(m, v),
            None => format!("**variable `{}`**: not declared in this domain", o.name),
        },
    };
    Some((text, o.span))
}

fn dnf_text(m: &Model, d: &Dnf) -> String {
    if d.cubes.is_empty() {
        return "never".to_string();
    }
    d.cubes
        .iter()
        .map(|c| m.cube_text(c))
        .collect::<Vec<_>>()
        .join(" | ")
}

fn names<'a>(it: impl Iterator<Item = &'a str>) -> String {
    let all: Vec<&str> = it.collect();
    if all.is_empty() {
        return "none".to_string();
    }
    let mut s = all
        .iter()
        .take(LIST_CAP)
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ");
    if all.len() > LIST_CAP {
        s.push_str(&format!(" and {} more", all.len() - LIST_CAP));
    }
    s
}

/// The condition a skill is run under: a primitive's `pre` (none for
/// `pre ?`), a composite's stated `pre` or else the derived one.
fn condition(s: &SkillDef) -> Option<Dnf> {
    match &s.body {
        Body::Primitive(p) => match &p.pre {
            Precondition::Known(d) => Some(d.clone()),
            Precondition::Unknown => None,
        },
        Body::Composite(c) => c.stated_pre.clone().or_else(|| {
            c.derived.as_ref().map(|d| Dnf {
                cubes: vec![d.pre.clone()],
            })
        }),
    }
}

fn needs(s: &SkillDef, lit: (usize, bool)) -> bool {
    condition(s).is_some_and(|d| d.cubes.iter().any(|c| c.contains(&lit)))
}

fn skill(m: &Model, s: &SkillDef) -> String {
    let mut out = Vec::new();
    let partial = match s.body_errors {
        0 => None,
        1 => Some("1 error".to_string()),
        n => Some(format!("{n} errors")),
    };
    let partial = partial.map(|n| {
        format!(
            "- **incomplete**: this skill has {n} (see the diagnostics); \
             what follows leaves out what they are about"
        )
    });
    match &s.body {
        Body::Primitive(p) => {
            out.push(format!("**skill `{}`** (primitive)", s.name));
            out.push(String::new());
            out.extend(partial);
            let pre = match &p.pre {
                Precondition::Known(d) => dnf_text(m, d),
                Precondition::Unknown => "? (only an environment knows)".to_string(),
            };
            out.push(format!("- pre: `{pre}`"));
            out.push(format!("- effect: `{}`", m.cube_text(&p.effect)));
            out.push(format!("- fail: {}", p.fail));
            if let Some(b) = &p.belief {
                out.push(format!(
                    "- belief (a library's `use` block): `{}`; the skill's own condition: `{pre}`",
                    dnf_text(m, b)
                ));
            }
            let needed = m
                .skills
                .iter()
                .filter(|t| t.name != s.name && p.effect.iter().any(|&l| needs(t, l)));
            out.push(format!(
                "- needed by: {}",
                names(needed.map(|t| t.name.as_str()))
            ));
        }
        Body::Composite(c) => {
            out.push(format!("**skill `{}`** (composite)", s.name));
            out.push(String::new());
            out.extend(partial);
            match &c.derived {
                Some(d) => {
                    out.push(format!("- derived pre: `{}`", m.cube_text(&d.pre)));
                    out.push(format!("- derived effect: `{}`", m.cube_text(&d.effect)));
                    out.push(format!(
                        "- side effects: `{}`",
                        m.cube_text(&d.side_effects)
                    ));
                }
                None => out.push(
                    "- derived condition: not derived (the check stopped at an error)".to_string(),
                ),
            }
            let plan: Vec<&str> = c.plan.iter().map(|&i| m.skills[i].name.as_str()).collect();
            out.push(format!("- plan: {}", plan.join(", ")));
            out.push(format!("- flattened: {}", flatten(m, s)));
        }
    }
    out.join("\n")
}

/// A composite's plan expanded down to primitives, in order (at most
/// [`FLAT_CAP`] shown; an explicit stack, bounded, so a cycle the checker
/// reported cannot loop here).
fn flatten(m: &Model, s: &SkillDef) -> String {
    let mut shown = Vec::new();
    let mut total = 0usize;
    let mut stack: Vec<usize> = match &s.body {
        Body::Composite(c) => c.plan.iter().rev().copied().collect(),
        Body::Primitive(_) => Vec::new(),
    };
    let mut budget = 100_000usize;
    while let Some(i) = stack.pop() {
        budget -= 1;
        if budget == 0 {
            shown.push("…".to_string());
            break;
        }
        match &m.skills[i].body {
            Body::Primitive(_) => {
                total += 1;
                if shown.len() < FLAT_CAP {
                    shown.push(m.skills[i].name.clone());
                }
            }
            Body::Composite(c) => stack.extend(c.plan.iter().rev().copied()),
        }
    }
    let mut text = shown.join(", ");
    if total > FLAT_CAP {
        text.push_str(&format!(" … ({total} primitives)"));
    }
    text
}

fn variable(m: &Model, v: usize) -> String {
    let setters = m.skills.iter().filter(|s| {
        matches!(s.body, Body::Primitive(_)) && s.intended_effect().contains(&(v, true))
    });
    let clearers = m.skills.iter().filter(|s| {
        matches!(s.body, Body::Primitive(_)) && s.intended_effect().contains(&(v, false))
    });
    let needers = m
        .skills
        .iter()
        .filter(|s| needs(s, (v, true)) || needs(s, (v, false)));
    [
        format!("**variable `{}`**", m.vars[v].name),
        String::new(),
        format!("- set by: {}", names(setters.map(|s| s.name.as_str()))),
        format!("- cleared by: {}", names(clearers.map(|s| s.name.as_str()))),
        format!("- needed by: {}", names(needers.map(|s| s.name.as_str()))),
    ]
    .join("\n")
}
