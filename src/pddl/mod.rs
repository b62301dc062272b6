//! Stage `pddl`: PDDL in (`hpdc import pddl`) and PDDL/HDDL out (`hpdc
//! export pddl`, `hpdc export hddl`), and plans in PDDL's words
//! (`--plan-out`).
//!
//! What it is for: letting planning people try hpdc on the problems they
//! have and check its plans with tools they trust. The pipeline is
//! `sexpr` (grammar/pddl.pest, with spans) → `read` (the supported
//! fragment; `pddl::unsupported_*` for the rest) → `compile` (names) →
//! `ground` (relaxed reachability) → `emit` (`.hpd` text) → the formatter.
//! Diagnostics are the checker's [`Diagnostic`]s in the PDDL files'
//! [`SourceMap`], so they render as `.hpd` ones do.
//!
//! What it must never do: panic or hang on any input, print (the command
//! line does), or put anything in the output that depends on hash order.

pub mod compile;
pub mod emit;
pub mod export;
pub mod ground;
pub mod read;
pub mod sexpr;

pub use emit::Curriculum;

use crate::check::{Diagnostic, Diagnostics, FileId, SourceMap};
use crate::syntax::ast::{ItemKind, Span};
use ground::GCond;
use std::collections::BTreeMap;
use std::path::Path;

/// Stable diagnostic codes of this stage.
pub mod codes {
    pub const SYNTAX: &str = "pddl::syntax";
    pub const TOO_DEEP: &str = "pddl::too_deep";
    pub const EXPECTED: &str = "pddl::expected";
    pub const UNSUPPORTED_REQUIREMENT: &str = "pddl::unsupported_requirement";
    pub const UNSUPPORTED_CONDITIONAL: &str = "pddl::unsupported_conditional_effects";
    pub const UNSUPPORTED_QUANTIFIERS: &str = "pddl::unsupported_quantifiers";
    pub const UNSUPPORTED_NUMERIC: &str = "pddl::unsupported_numeric_fluents";
    pub const UNSUPPORTED_DERIVED: &str = "pddl::unsupported_derived_predicates";
    pub const UNSUPPORTED_DURATIVE: &str = "pddl::unsupported_durative_actions";
    pub const UNSUPPORTED_CONSTRAINTS: &str = "pddl::unsupported_constraints";
    pub const UNSUPPORTED_PREFERENCES: &str = "pddl::unsupported_preferences";
    pub const UNSUPPORTED_TIMED: &str = "pddl::unsupported_timed_initial_literals";
    pub const UNSUPPORTED_METRIC: &str = "pddl::unsupported_metric";
    pub const UNSUPPORTED_HIERARCHY: &str = "pddl::unsupported_hierarchy";
    pub const UNSUPPORTED_EITHER: &str = "pddl::unsupported_either";
    pub const UNSUPPORTED_DISJUNCTIVE_GOAL: &str = "pddl::unsupported_disjunctive_goal";
    pub const UNDEFINED_TYPE: &str = "pddl::undefined_type";
    pub const UNDEFINED_PREDICATE: &str = "pddl::undefined_predicate";
    pub const UNDEFINED_OBJECT: &str = "pddl::undefined_object";
    pub const UNDEFINED_VARIABLE: &str = "pddl::undefined_variable";
    pub const WRONG_ARITY: &str = "pddl::wrong_arity";
    pub const DUPLICATE: &str = "pddl::duplicate";
    pub const DOMAIN_MISMATCH: &str = "pddl::domain_mismatch";
    pub const UNREACHABLE_GOAL: &str = "pddl::unreachable_goal";
    pub const TRIVIAL_GOAL: &str = "pddl::trivial_goal";
    pub const UNREADABLE: &str = "pddl::unreadable";
    /// `export pddl`/`export hddl` refused the domain (a `pre ?`).
    pub const CANNOT_EXPORT: &str = "pddl::cannot_export";

    /// Every code, for the documentation test.
    pub const ALL: &[&str] = &[
        SYNTAX,
        TOO_DEEP,
        EXPECTED,
        UNSUPPORTED_REQUIREMENT,
        UNSUPPORTED_CONDITIONAL,
        UNSUPPORTED_QUANTIFIERS,
        UNSUPPORTED_NUMERIC,
        UNSUPPORTED_DERIVED,
        UNSUPPORTED_DURATIVE,
        UNSUPPORTED_CONSTRAINTS,
        UNSUPPORTED_PREFERENCES,
        UNSUPPORTED_TIMED,
        UNSUPPORTED_METRIC,
        UNSUPPORTED_HIERARCHY,
        UNSUPPORTED_EITHER,
        UNSUPPORTED_DISJUNCTIVE_GOAL,
        UNDEFINED_TYPE,
        UNDEFINED_PREDICATE,
        UNDEFINED_OBJECT,
        UNDEFINED_VARIABLE,
        WRONG_ARITY,
        DUPLICATE,
        DOMAIN_MISMATCH,
        UNREACHABLE_GOAL,
        TRIVIAL_GOAL,
        UNREADABLE,
        CANNOT_EXPORT,
    ];
}

/// What `import` made.
#[derive(Debug)]
pub struct Imported {
    /// Canonical `.hpd` source.
    pub hpd: String,
    pub skills: usize,
    pub vars: usize,
}

/// A failed import: every diagnostic, and the files they point into.
#[derive(Debug)]
pub struct ImportError {
    pub sources: SourceMap,
    pub diagnostics: Diagnostics,
}

/// Read, ground and emit. Files are read as the checker reads `.hpd`
/// files (regular files, UTF-8, size-capped).
pub fn import(
    domain_path: &Path,
    problem_path: &Path,
    curriculum: Curriculum,
) -> Result<Imported, ImportError> {
    let mut sources = SourceMap::new();
    let mut errors = Vec::new();
    let mut texts = Vec::new();
    for path in [domain_path, problem_path] {
        let (id, read) = sources.load(path, crate::check::MAX_FILE_BYTES);
        if let Err(e) = read {
            let mut d = crate::check::read_failure(&sources, id, path, &e);
            d.code = codes::UNREADABLE.to_string();
            errors.push(d);
        }
        texts.push((id, sources.get(id).text.clone()));
    }
    let fail = |sources: SourceMap, errors: Vec<Diagnostic>| {
        let mut diagnostics = Diagnostics(errors);
        diagnostics.sort();
        ImportError {
            sources,
            diagnostics,
        }
    };
    if !errors.is_empty() {
        return Err(fail(sources, errors));
    }
    let (dfile, dtext) = &texts[0];
    let (pfile, ptext) = &texts[1];
    let (dsx, psx) = (sexpr::read(*dfile, dtext), sexpr::read(*pfile, ptext));
    let (dsx, psx) = match (dsx, psx) {
        (Ok(d), Ok(p)) => (d, p),
        (d, p) => {
            errors.extend(d.err().unwrap_or_default());
            errors.extend(p.err().unwrap_or_default());
            return Err(fail(sources, errors));
        }
    };
    let mut dr = read::Reader::new(*dfile);
    let domain = dr.domain(&dsx);
    let mut pr = read::Reader::new(*pfile);
    let problem = pr.problem(&psx);
    errors.extend(dr.errors);
    errors.extend(pr.errors);
    if !errors.is_empty() {
        return Err(fail(sources, errors));
    }
    let Some(task) = compile::compile(&domain, *dfile, &problem, *pfile, &mut errors) else {
        return Err(fail(sources, errors));
    };
    let g = ground::ground(&task);
    let goal_span = problem.goal.as_ref().map_or(Span::DUMMY, |(_, s)| *s);
    let goal = match goal_literals(&task, &g, *pfile, goal_span) {
        Ok(goal) => goal,
        Err(d) => return Err(fail(sources, vec![*d])),
    };
    let header = emit::Header {
        domain_file: &sources.get(*dfile).name,
        problem_file: &sources.get(*pfile).name,
    };
    let text = emit::hpd_text(&task, &g, &goal, curriculum, &header);
    // Printed from the tree (blank lines by the printer's fixed rule), not
    // with `format_source`'s look back at the source: a third of the time
    // at 100,000 skills went there.
    let parsed = crate::syntax::parse(&text);
    if !parsed.errors.is_empty() {
        // The emitter writes only what the grammar accepts; if it did not,
        // say so rather than write a broken file.
        let id = sources.add_virtual("<import output>", &text);
        let ds = parsed
            .errors
            .iter()
            .map(|e| Diagnostic::from_miette(id, e))
            .collect();
        return Err(fail(sources, ds));
    }
    let hpd = crate::format::print(&parsed.file);
    Ok(Imported {
        hpd,
        skills: g.actions.len(),
        vars: g.vars.len(),
    })
}

/// The goal as literals over variables, or why it cannot be a `.hpd` goal.
fn goal_literals(
    task: &compile::Task,
    g: &ground::Ground,
    pfile: FileId,
    span: Span,
) -> Result<Vec<(usize, bool)>, Box<Diagnostic>> {
    if let Some(key) = g.unreached_goal.first() {
        let words: Vec<&str> = std::iter::once(task.preds[key[0] as usize].as_str())
            .chain(key[1..].iter().map(|&o| task.objects[o as usize].as_str()))
            .collect();
        return Err(Box::new(
            Diagnostic::error(
                codes::UNREACHABLE_GOAL,
                pfile,
                span,
                format!(
                    "the goal needs `({})`, which no action can make true, even ignoring deletes",
                    words.join(" ")
                ),
            )
            .with_label("this goal")
            .with_help("check the initial state and the actions that add this atom"),
        ));
    }
    let lits = match &g.goal {
        GCond::Lit(v, val) => vec![(*v, *val)],
        GCond::And(cs) if cs.iter().all(|c| matches!(c, GCond::Lit(..))) => cs
            .iter()
            .filter_map(|c| match c {
                GCond::Lit(v, val) => Some((*v, *val)),
                _ => None,
            })
            .collect(),
        GCond::True => {
            return Err(Box::new(
                Diagnostic::error(
                    codes::TRIVIAL_GOAL,
                    pfile,
                    span,
                    "the goal holds in every state: it is made only of facts no action changes",
                )
                .with_label("this goal")
                .with_help("a `.hpd` goal needs a literal some skill can change"),
            ))
        }
        GCond::False => {
            return Err(Box::new(
                Diagnostic::error(
                    codes::UNREACHABLE_GOAL,
                    pfile,
                    span,
                    "the goal can never hold: it needs a fact both true and false, or a fact \
                     that is false and no action changes",
                )
                .with_label("this goal")
                .with_help(
                    "check the goal for an atom and its `(not ...)` together, and its static \
                     facts against `:init`",
                ),
            ))
        }
        _ => return Err(Box::new(
            Diagnostic::error(
                codes::UNSUPPORTED_DISJUNCTIVE_GOAL,
                pfile,
                span,
                "unsupported PDDL: a disjunctive goal (`.hpd` goals are conjunctions of literals)",
            )
            .with_label("this goal has alternatives after grounding")
            .with_help(
                "write the goal as `(and ...)` of literals; disjunctions are fine in preconditions",
            ),
        )),
    };
    Ok(lits)
}

/// From an imported `.hpd` file's source: each skill's PDDL action, as the
/// `// pddl: (action args...)` comment above it says. Skills without one
/// are absent.
pub fn action_names(hpd_source: &str) -> BTreeMap<String, String> {
    let parsed = crate::syntax::parse(hpd_source);
    let mut out = BTreeMap::new();
    let comments = &parsed.file.comments;
    let mut c = 0;
    let mut prev_end = 0;
    for item in &parsed.file.items {
        // The last comment between the previous item and this one.
        let mut found = None;
        while c < comments.len() && comments[c].span.start < item.span.start {
            if comments[c].span.start >= prev_end {
                found = Some(&comments[c]);
            }
            c += 1;
        }
        if let (ItemKind::Skill(s), Some(cm)) = (&item.kind, found) {
            if let Some(action) = cm.text.trim().strip_prefix(emit::ACTION_COMMENT) {
                out.insert(s.name.name.clone(), action.trim().to_string());
            }
        }
        prev_end = item.span.end;
    }
    out
}

/// A plan as PDDL plan text: one `(action args...)` per line, each step
/// named by `names` (from [`action_names`]) or else `(skill)`, the 0-ary
/// action `export pddl` writes for it.
pub fn plan_text(
    domain: &crate::ir::Domain,
    steps: &[crate::ir::SkillId],
    names: &BTreeMap<String, String>,
) -> String {
    let exported = export::Names::new(domain);
    let mut out = String::new();
    for &s in steps {
        match names.get(&domain.skills[s].name) {
            Some(a) => out.push_str(a),
            None => {
                out.push('(');
                out.push_str(&exported.skills[s]);
                out.push(')');
            }
        }
        out.push('\n');
    }
    out
}
