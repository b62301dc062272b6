//! Stage `lower`: a checked [`Model`] → the dense bitset [`ir::Domain`],
//! and the one entry point every command uses to get a domain from a
//! file: [`load`].
//!
//! Order: variables in declaration order, files in `use` order (used
//! files first). Skills in source order, files likewise, `--skills`
//! libraries last — except that a composite written before a skill of its
//! plan moves to just after the last such skill, so a composite only ever
//! refers to smaller ids (`Model::topo`). Conditions are the checker's DNF
//! (capped at 1024 cubes, `hpd::condition_too_complex`). A composite's
//! `derived_pre`, `derived_effect` and `side_effects` are the checker's
//! derivation (see `check::derive`: for a step whose condition has
//! alternatives, the cube closest to the state the plan has produced so
//! far from the start state); its stated `effect` is its intended effect.
//! Beliefs from `use "..." { pre SKILL: COND }` fill `Primitive::belief`.
//!
//! What it must never do: lower a model that has errors, or hand out a
//! composite that refers to a larger id.
//!
//! ```no_run
//! use hpdc::check::MessageFormat;
//! let loaded = match hpdc::lower::load("examples/crafting.hpd".as_ref(), &[]) {
//!     Ok(l) => l,
//!     Err(failure) => {
//!         failure.emit(MessageFormat::Human);
//!         std::process::exit(1);
//!     }
//! };
//! loaded.emit_warnings(MessageFormat::Human);
//! let goal = hpdc::lower::parse_goal(&loaded.domain, "necklace");
//! # let _ = goal;
//! ```

use crate::check::{self, codes, model, Diagnostic, Diagnostics, MessageFormat, SourceMap};
use crate::ir;
use crate::syntax::ast::Span;
use std::path::{Path, PathBuf};

/// A loaded domain, and the warnings its check produced.
#[derive(Debug)]
pub struct Loaded {
    pub domain: ir::Domain,
    pub warnings: Diagnostics,
    pub sources: SourceMap,
    /// The errors simulating this domain would be (`check::needs_env`: a
    /// primitive with `pre ?`); see [`Loaded::for_simulation`].
    pub needs_env: Diagnostics,
}

impl Loaded {
    /// This domain, for the built-in simulator: a [`Failure`] when a
    /// primitive has `pre ?` (`hpd::unknown_condition_needs_env`, at the
    /// `?`), which only an external environment could run.
    pub fn for_simulation(self) -> Result<Loaded, Failure> {
        if self.needs_env.is_empty() {
            return Ok(self);
        }
        let mut diagnostics = self.needs_env;
        diagnostics.extend(self.warnings);
        diagnostics.sort();
        Err(Failure {
            diagnostics,
            sources: self.sources,
        })
    }

    /// Print the warnings the way `check` does (nothing when there are none).
    /// A write error is dropped: see [`check::report::Emitter`] to handle it.
    pub fn emit_warnings(&self, format: MessageFormat) {
        let _ = check::emit(&self.warnings.0, &self.sources, format);
    }
}

/// The errors (and any warnings) that stopped a load, with the sources to
/// render them against.
#[derive(Debug)]
pub struct Failure {
    pub diagnostics: Diagnostics,
    pub sources: SourceMap,
}

impl Failure {
    /// Print every diagnostic to stderr (human) or stdout (JSON lines).
    /// A write error is dropped: see [`check::report::Emitter`] to handle it.
    pub fn emit(&self, format: MessageFormat) {
        let _ = check::emit(&self.diagnostics.0, &self.sources, format);
    }

    /// The reports without colour at width 80 (tests, logs).
    pub fn render_plain(&self) -> String {
        check::report::render_plain(&self.diagnostics.0, &self.sources)
    }
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.render_plain())
    }
}

impl std::error::Error for Failure {}

/// Read, check and lower `path` with `--skills` libraries. Errors of any
/// file give a [`Failure`] holding every diagnostic.
pub fn load(path: &Path, libraries: &[PathBuf]) -> Result<Loaded, Failure> {
    load_with(path, libraries, &check::LoadOptions::default())
}

/// [`load`] with the loader's options (`--root`, `--allow-outside-root`).
pub fn load_with(
    path: &Path,
    libraries: &[PathBuf],
    options: &check::LoadOptions,
) -> Result<Loaded, Failure> {
    let checked = check::check_with(path, libraries, options);
    if checked.diagnostics.has_errors() {
        return Err(Failure {
            diagnostics: checked.diagnostics,
            sources: checked.sources,
        });
    }
    let domain = lower(&checked.model);
    Ok(Loaded {
        domain,
        warnings: checked.diagnostics,
        sources: checked.sources,
        needs_env: check::needs_env(&checked.unknown_conditions),
    })
}

fn cube(n: usize, c: &[model::Lit]) -> ir::Cube {
    ir::Cube::from_literals(n, c.iter().copied())
}

fn condition(n: usize, d: &model::Dnf) -> ir::Condition {
    ir::Condition {
        cubes: d.cubes.iter().map(|c| cube(n, c)).collect(),
    }
}

fn effect(n: usize, e: &[model::Lit]) -> ir::Effect {
    ir::Effect::from_literals(n, e.iter().copied())
}

/// Lower a model the checker accepted (no errors).
pub fn lower(m: &model::Model) -> ir::Domain {
    let n = m.vars.len();
    // Model id → IR id, following the checker's topological order.
    let mut new_id = vec![usize::MAX; m.skills.len()];
    for (i, &s) in m.topo.iter().enumerate() {
        new_id[s] = i;
    }
    let skills = m
        .topo
        .iter()
        .map(|&s| {
            let sk = &m.skills[s];
            let kind = match &sk.body {
                model::Body::Primitive(p) => ir::SkillKind::Primitive(ir::Primitive {
                    pre: match &p.pre {
                        model::Precondition::Known(d) => ir::Precondition::Known(condition(n, d)),
                        model::Precondition::Unknown => ir::Precondition::Unknown,
                    },
                    effect: effect(n, &p.effect),
                    fail: p.fail,
                    belief: p.belief.as_ref().map(|d| condition(n, d)),
                }),
                model::Body::Composite(c) => {
                    let d = c.derived.clone().unwrap_or_default();
                    ir::SkillKind::Composite(Box::new(ir::Composite {
                        plan: c.plan.iter().map(|&p| new_id[p]).collect(),
                        stated_pre: c.stated_pre.as_ref().map(|d| condition(n, d)),
                        stated_effect: c.stated_effect.as_ref().map(|e| effect(n, e)),
                        derived_pre: cube(n, &d.pre),
                        derived_effect: effect(n, &d.effect),
                        side_effects: effect(n, &d.side_effects),
                    }))
                }
            };
            ir::Skill {
                name: sk.name.clone(),
                kind,
            }
        })
        .collect();
    let mut start = ir::Bits::zeros(n);
    for &(v, val) in &m.start {
        start.set(v, val);
    }
    ir::Domain {
        name: m.name.clone(),
        vars: m.vars.iter().map(|v| v.name.clone()).collect(),
        skills,
        noise: m.noise,
        start,
        curriculum: m.curriculum.iter().map(|g| cube(n, &g.lits)).collect(),
        goal: m.goal.as_ref().map(|g| cube(n, &g.lits)),
    }
}

/// Parse a `--goal` argument: a conjunction of literals (`necklace`,
/// `iron & !furnace_lit`) over the domain's variables. Diagnostics point
/// into a source named `--goal`.
pub fn parse_goal(domain: &ir::Domain, text: &str) -> Result<ir::Cube, Failure> {
    let lits = parse_goal_literals(domain, text)?;
    Ok(ir::Cube::from_literals(
        domain.num_vars(),
        lits.iter().map(|&(l, _)| l),
    ))
}

/// A goal's literals as written: each (variable, value) with its span.
pub type WrittenGoal = Vec<((usize, bool), Span)>;

/// [`parse_goal`]'s literals as written, each with its span in `text`, so
/// that a later report on the goal (`hpd::unreachable_goal`) can point at
/// the literal the user typed.
pub fn parse_goal_literals(domain: &ir::Domain, text: &str) -> Result<WrittenGoal, Failure> {
    let mut sources = SourceMap::new();
    let file = sources.add_virtual("--goal", text);
    let mut diags = Diagnostics::new();
    let bytes = text.as_bytes();
    let mut i = 0;
    let mut lits: Vec<(usize, bool, Span)> = Vec::new();
    let skip_ws = |i: &mut usize| {
        while *i < bytes.len() && bytes[*i].is_ascii_whitespace() {
            *i += 1;
        }
    };
    let found = |i: usize| -> (Span, String) {
        match text[i..].chars().next() {
            Some(c) => (Span::new(i, i + c.len_utf8()), format!("`{c}`")),
            // At the end: the last character written, since miette draws
            // no caret under an empty span at the end of the text (`a &`
            // points at the `&`).
            None => match text.trim_end().char_indices().next_back() {
                Some((j, c)) => (Span::new(j, j + c.len_utf8()), "the end".to_string()),
                None => (Span::new(i, i), "the end".to_string()),
            },
        }
    };
    loop {
        skip_ws(&mut i);
        let lit_start = i;
        let positive = if bytes.get(i) == Some(&b'!') {
            i += 1;
            skip_ws(&mut i);
            false
        } else {
            true
        };
        let name_start = i;
        while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
            i += 1;
        }
        let name = &text[name_start..i];
        if name.is_empty() || name.as_bytes()[0].is_ascii_digit() {
            if lits.is_empty() && positive && text[i..].trim().is_empty() {
                diags.push(
                    Diagnostic::error(codes::EMPTY_GOAL, file, Span::new(0, text.len()), "the goal is empty")
                        .with_help("write a conjunction of literals, such as `necklace` or `iron & !furnace_lit`"),
                );
            } else {
                let (span, what) = found(name_start);
                let at_end = name_start >= text.trim_end().len();
                diags.push(
                    Diagnostic::error(
                        codes::SYNTAX,
                        file,
                        span,
                        format!("expected a variable name, found {what}"),
                    )
                    .with_label(if at_end {
                        "expected a variable after this"
                    } else {
                        "expected a variable"
                    })
                    .with_help("a goal is literals joined by `&`: `a & !b`"),
                );
            }
            break;
        }
        let span = Span::new(lit_start, i);
        match domain.var_id(name) {
            Some(v) => lits.push((v, positive, span)),
            None => {
                let help =
                    match check::suggest::closest(name, domain.vars.iter().map(String::as_str)) {
                        Some(s) => format!("did you mean `{s}`?"),
                        None => format!(
                            "the variables of `{}` are declared in its `state`",
                            domain.name
                        ),
                    };
                diags.push(
                    Diagnostic::error(
                        codes::UNDEFINED_VARIABLE,
                        file,
                        Span::new(name_start, i),
                        format!("undefined variable `{name}`"),
                    )
                    .with_label(format!("not a variable of `{}`", domain.name))
                    .with_help(help),
                );
            }
        }
        skip_ws(&mut i);
        if i >= bytes.len() {
            break;
        }
        if bytes[i] == b'&' {
            i += 1;
            continue;
        }
        let (span, what) = found(i);
        diags.push(
            Diagnostic::error(
                codes::SYNTAX,
                file,
                span,
                format!("expected `&` or the end, found {what}"),
            )
            .with_label("expected `&`")
            .with_help("a goal is a conjunction: literals joined by `&` (no `|`)"),
        );
        break;
    }
    for (k, &(v, val, span)) in lits.iter().enumerate() {
        if let Some(&(_, _, prev)) = lits[..k].iter().find(|&&(w, wv, _)| w == v && wv != val) {
            diags.push(
                Diagnostic::error(
                    codes::CONTRADICTORY_LITERAL,
                    file,
                    span,
                    format!("`{}` is both true and false in one goal", domain.vars[v]),
                )
                .with_label("contradicts")
                .with_secondary(file, prev, "this")
                .with_help(format!("keep only one of `{0}` and `!{0}`", domain.vars[v])),
            );
        }
    }
    if diags.has_errors() {
        diags.sort();
        return Err(Failure {
            diagnostics: diags,
            sources,
        });
    }
    Ok(lits
        .into_iter()
        .map(|(v, val, span)| ((v, val), span))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn domain() -> ir::Domain {
        ir::Domain {
            name: "d".into(),
            vars: vec!["iron".into(), "furnace_lit".into()],
            skills: Vec::new(),
            noise: 0.0,
            start: ir::Bits::zeros(2),
            curriculum: Vec::new(),
            goal: None,
        }
    }

    #[test]
    fn goals_parse_and_errors_point_into_the_argument() {
        let d = domain();
        let g = parse_goal(&d, " iron & !furnace_lit ").unwrap();
        assert_eq!(
            g.literals().collect::<Vec<_>>(),
            vec![(0, true), (1, false)]
        );
        let e = parse_goal(&d, "irn").unwrap_err();
        assert_eq!(e.diagnostics.0[0].code, codes::UNDEFINED_VARIABLE);
        assert_eq!(
            e.diagnostics.0[0].help.as_deref(),
            Some("did you mean `iron`?")
        );
        let e = parse_goal(&d, "iron | furnace_lit").unwrap_err();
        assert_eq!(e.diagnostics.0[0].span, Span::new(5, 6));
        let e = parse_goal(&d, "iron & !iron").unwrap_err();
        assert_eq!(e.diagnostics.0[0].code, codes::CONTRADICTORY_LITERAL);
        let e = parse_goal(&d, "  ").unwrap_err();
        assert_eq!(e.diagnostics.0[0].code, codes::EMPTY_GOAL);
        let e = parse_goal(&d, "iron &").unwrap_err();
        assert_eq!(e.diagnostics.0[0].code, codes::SYNTAX);
    }
}
