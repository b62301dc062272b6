//! One diagnostic value for every stage: a stable code, a severity, the
//! message, the primary span (file + bytes), secondary labels (possibly in
//! other files) and help.
//!
//! What it is for: the checker, the parser (converted from its
//! `SyntaxError`), `--goal` parsing and lowering all report through it, so
//! every command renders errors the same way (`report`).
//!
//! What it must never do: hold source text (the [`SourceMap`] does), or be
//! ordered by anything but (file, span start, code, message).
//!
//! [`SourceMap`]: super::SourceMap

use super::source::FileId;
use crate::syntax::ast::Span;

/// Errors fail `check`; warnings are printed and do not.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Severity {
    Error,
    Warning,
}

impl Severity {
    pub fn as_str(self) -> &'static str {
        match self {
            Severity::Error => "error",
            Severity::Warning => "warning",
        }
    }
}

/// A secondary label: "first declared here", "which needs `diamond`".
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Label {
    pub file: FileId,
    pub span: Span,
    pub message: String,
}

#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Diagnostic {
    /// `hpd::...`, stable: users and editors match on it.
    pub code: String,
    pub severity: Severity,
    pub message: String,
    pub file: FileId,
    /// The offending text.
    pub span: Span,
    /// Text of the primary label (under the span), if any.
    pub label: Option<String>,
    pub labels: Vec<Label>,
    /// How to fix it.
    pub help: Option<String>,
}

impl Diagnostic {
    pub fn error(code: &str, file: FileId, span: Span, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            code: code.to_string(),
            severity: Severity::Error,
            message: message.into(),
            file,
            span,
            label: None,
            labels: Vec::new(),
            help: None,
        }
    }

    pub fn warning(code: &str, file: FileId, span: Span, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            severity: Severity::Warning,
            ..Diagnostic::error(code, file, span, message)
        }
    }

    /// Text under the primary span.
    pub fn with_label(mut self, text: impl Into<String>) -> Diagnostic {
        self.label = Some(text.into());
        self
    }

    pub fn with_secondary(
        mut self,
        file: FileId,
        span: Span,
        text: impl Into<String>,
    ) -> Diagnostic {
        self.labels.push(Label {
            file,
            span,
            message: text.into(),
        });
        self
    }

    pub fn with_help(mut self, text: impl Into<String>) -> Diagnostic {
        self.help = Some(text.into());
        self
    }

    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }

    /// Convert any miette diagnostic (the parser's `SyntaxError`) whose spans
    /// point into `file`.
    pub fn from_miette(file: FileId, d: &dyn miette::Diagnostic) -> Diagnostic {
        let code = d
            .code()
            .map(|c| c.to_string())
            .unwrap_or_else(|| codes::SYNTAX.to_string());
        let severity = match d.severity() {
            Some(miette::Severity::Warning) | Some(miette::Severity::Advice) => Severity::Warning,
            _ => Severity::Error,
        };
        let mut primary: Option<(Span, Option<String>)> = None;
        let mut labels = Vec::new();
        if let Some(ls) = d.labels() {
            let all: Vec<miette::LabeledSpan> = ls.collect();
            let primary_idx = all.iter().position(|l| l.primary()).unwrap_or(0);
            for (i, l) in all.into_iter().enumerate() {
                let span = Span::new(l.offset(), l.offset() + l.len());
                if i == primary_idx {
                    primary = Some((span, l.label().map(str::to_string)));
                } else {
                    labels.push(Label {
                        file,
                        span,
                        message: l.label().unwrap_or_default().to_string(),
                    });
                }
            }
        }
        let (span, label) = primary.unwrap_or((Span::DUMMY, None));
        Diagnostic {
            code,
            severity,
            message: d.to_string(),
            file,
            span,
            label,
            labels,
            help: d.help().map(|h| h.to_string()),
        }
    }
}

/// A set of diagnostics, kept in the one order every output uses.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Diagnostics(pub Vec<Diagnostic>);

impl Diagnostics {
    pub fn new() -> Diagnostics {
        Diagnostics(Vec::new())
    }

    pub fn push(&mut self, d: Diagnostic) {
        self.0.push(d);
    }

    pub fn extend(&mut self, ds: impl IntoIterator<Item = Diagnostic>) {
        self.0.extend(ds);
    }

    pub fn iter(&self) -> std::slice::Iter<'_, Diagnostic> {
        self.0.iter()
    }

    pub fn len(&self) -> usize {
        self.0.len()
    }

    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    pub fn has_errors(&self) -> bool {
        self.0.iter().any(Diagnostic::is_error)
    }

    pub fn error_count(&self) -> usize {
        self.0.iter().filter(|d| d.is_error()).count()
    }

    /// Sort by (file, span start, code, message) and drop exact repeats (a
    /// file `use`d by two checked roots reports once).
    pub fn sort(&mut self) {
        self.0.sort_by(|a, b| {
            (a.file, a.span.start, &a.code, &a.message, a.span.end).cmp(&(
                b.file,
                b.span.start,
                &b.code,
                &b.message,
                b.span.end,
            ))
        });
        self.0.dedup();
    }

    /// Split into (errors, warnings), keeping order.
    pub fn partition(self) -> (Diagnostics, Diagnostics) {
        let (e, w): (Vec<_>, Vec<_>) = self.0.into_iter().partition(Diagnostic::is_error);
        (Diagnostics(e), Diagnostics(w))
    }
}

impl IntoIterator for Diagnostics {
    type Item = Diagnostic;
    type IntoIter = std::vec::IntoIter<Diagnostic>;
    fn into_iter(self) -> Self::IntoIter {
        self.0.into_iter()
    }
}

/// Every code the checker, loader, lowering and `--goal` parsing raise.
/// (`hpd::syntax` and the parser's other codes come from `syntax`.) The
/// table [`ALL`] is the list docs/diagnostics.md documents.
pub mod codes {
    pub const SYNTAX: &str = "hpd::syntax";
    pub const NOT_UTF8: &str = "hpd::not_utf8";
    pub const UNREADABLE: &str = "hpd::unreadable";
    pub const MISSING_DOMAIN: &str = "hpd::missing_domain";
    pub const DOMAIN_NOT_FIRST: &str = "hpd::domain_not_first";
    pub const DUPLICATE_ITEM: &str = "hpd::duplicate_item";
    pub const DUPLICATE_CLAUSE: &str = "hpd::duplicate_clause";
    pub const UNDEFINED_VARIABLE: &str = "hpd::undefined_variable";
    pub const UNDEFINED_SKILL: &str = "hpd::undefined_skill";
    pub const DUPLICATE_VARIABLE: &str = "hpd::duplicate_variable";
    pub const DUPLICATE_SKILL: &str = "hpd::duplicate_skill";
    pub const PLAN_CYCLE: &str = "hpd::plan_cycle";
    pub const PROBABILITY_RANGE: &str = "hpd::probability_range";
    pub const MISSING_EFFECT: &str = "hpd::missing_effect";
    pub const COMPOSITE_CLAUSE: &str = "hpd::composite_clause";
    pub const EFFECT_PLAN_MISMATCH: &str = "hpd::effect_plan_mismatch";
    pub const PLAN_CANNOT_RUN: &str = "hpd::plan_cannot_run";
    pub const CONTRADICTORY_LITERAL: &str = "hpd::contradictory_literal";
    pub const UNSATISFIABLE_CONDITION: &str = "hpd::unsatisfiable_condition";
    pub const CONDITION_TOO_COMPLEX: &str = "hpd::condition_too_complex";
    pub const UNREACHABLE_GOAL: &str = "hpd::unreachable_goal";
    pub const USE_UNREADABLE: &str = "hpd::use_unreadable";
    pub const USE_OTHER_DOMAIN: &str = "hpd::use_other_domain";
    pub const USE_CYCLE: &str = "hpd::use_cycle";
    pub const USE_OUTSIDE_ROOT: &str = "hpd::use_outside_root";
    pub const USE_NOT_HPD: &str = "hpd::use_not_hpd";
    pub const BELIEF_NOT_PRIMITIVE: &str = "hpd::belief_not_primitive";
    pub const DUPLICATE_BELIEF: &str = "hpd::duplicate_belief";
    pub const LIBRARY_OTHER_DOMAIN: &str = "hpd::library_other_domain";
    pub const LIBRARY_ITEM: &str = "hpd::library_item";
    pub const LIBRARY_IS_DOMAIN: &str = "hpd::library_is_domain";
    pub const LIBRARY_CONFLICT: &str = "hpd::library_conflict";
    pub const EMPTY_GOAL: &str = "hpd::empty_goal";
    pub const NO_GOAL: &str = "hpd::no_goal";
    pub const UNKNOWN_CONDITION_NEEDS_ENV: &str = "hpd::unknown_condition_needs_env";
    pub const EFFECT_ALWAYS_HOLDS: &str = "hpd::effect_always_holds";
    pub const CONSTANT_VARIABLE: &str = "hpd::constant_variable";
    pub const UNUSED_COMPOSITE: &str = "hpd::unused_composite";
    pub const PRE_STRICTER_THAN_PLAN: &str = "hpd::pre_stricter_than_plan";
    pub const LIBRARY_DOMAIN_CHANGED: &str = "hpd::library_domain_changed";

    /// (code, severity, one line saying what it means).
    pub const ALL: &[(&str, &str, &str)] = &[
        (NOT_UTF8, "error", "the file is not UTF-8; the report gives the byte offset"),
        (UNREADABLE, "error", "a file named on the command line cannot be read (missing, a directory, a device or pipe, larger than 64 MiB, no permission)"),
        (MISSING_DOMAIN, "error", "the file has no `domain NAME` item"),
        (DOMAIN_NOT_FIRST, "error", "`domain NAME` is not the first item"),
        (DUPLICATE_ITEM, "error", "an item that may appear once (`domain`, `state`, `noise`, `start`, `curriculum`, `goal`) appears twice"),
        (DUPLICATE_CLAUSE, "error", "a skill has two clauses of the same kind (`pre`, `effect`, `fail`, `plan`)"),
        (UNDEFINED_VARIABLE, "error", "a literal names a variable no visible `state` declares"),
        (UNDEFINED_SKILL, "error", "a plan or a `use` belief names a skill that is not declared"),
        (DUPLICATE_VARIABLE, "error", "a variable is declared twice (in one file or across `use`d files)"),
        (DUPLICATE_SKILL, "error", "a skill is declared twice (in one file or across `use`d files)"),
        (PLAN_CYCLE, "error", "a composite's plan uses the composite itself, directly or through other composites"),
        (PROBABILITY_RANGE, "error", "a `fail` or `noise flip` probability is outside [0, 1]"),
        (MISSING_EFFECT, "error", "a primitive skill (no `plan`) has no `effect`"),
        (COMPOSITE_CLAUSE, "error", "a composite skill has a clause only primitives may have (`fail`, `pre ?`), or an empty plan"),
        (EFFECT_PLAN_MISMATCH, "error", "a composite's stated `pre` or `effect` disagrees with what its plan derives"),
        (PLAN_CANNOT_RUN, "error", "a step of a composite's plan needs what an earlier step undid, so the plan runs to its end from no state"),
        (CONTRADICTORY_LITERAL, "error", "one effect, start or goal sets a variable both true and false"),
        (UNSATISFIABLE_CONDITION, "error", "a precondition can never hold (every alternative needs `v` and `!v`)"),
        (CONDITION_TOO_COMPLEX, "error", "a condition is nested too deeply or has more than 1024 alternatives in disjunctive normal form"),
        (UNREACHABLE_GOAL, "error", "no sequence of skills reaches a curriculum entry or the goal from the start state; the report names the first missing step"),
        (USE_UNREADABLE, "error", "a `use` path cannot be read (missing, a directory, a device or pipe, larger than 64 MiB)"),
        (USE_OTHER_DOMAIN, "error", "a `use`d file declares a different domain"),
        (USE_CYCLE, "error", "files `use` each other in a cycle; the report shows the chain"),
        (USE_OUTSIDE_ROOT, "error", "a `use` path leads outside the project root (`--root`, `hpdc.toml`); the file is not read"),
        (USE_NOT_HPD, "error", "a `use` path names a file that is not a `.hpd` file; it is not read, so nothing of it is shown"),
        (BELIEF_NOT_PRIMITIVE, "error", "a `use` block belief (`pre SKILL: COND`) names a composite, or a skill the used file does not have"),
        (DUPLICATE_BELIEF, "error", "two beliefs about the same primitive skill"),
        (LIBRARY_OTHER_DOMAIN, "error", "a `--skills` library is for another domain"),
        (LIBRARY_ITEM, "error", "a `--skills` library holds something other than composite skills and beliefs"),
        (LIBRARY_IS_DOMAIN, "error", "a file passed with `--skills` is a domain (it declares `state`), not a skill library; it is not loaded"),
        (LIBRARY_CONFLICT, "error", "a `--skills` library declares a skill the domain or an earlier library declares already (a library loaded twice); it is not loaded"),
        (EMPTY_GOAL, "error", "a `--goal` argument has no literals"),
        (NO_GOAL, "error", "a command that needs a goal (`run`, `plan`) was given a file with no `goal` and no `--goal`"),
        (UNKNOWN_CONDITION_NEEDS_ENV, "error", "`run`, `plan` or `bench` would simulate a primitive with `pre ?`, whose truth only an external environment knows (`hpdc check` accepts `pre ?`)"),
        (EFFECT_ALWAYS_HOLDS, "warning", "a skill's effect already holds wherever its precondition holds, so it never changes anything"),
        (CONSTANT_VARIABLE, "warning", "no skill can change a variable"),
        (UNUSED_COMPOSITE, "warning", "a composite of a domain file is in no plan and its effect helps no curriculum entry or goal"),
        (PRE_STRICTER_THAN_PLAN, "warning", "a composite's stated `pre` (one conjunction) asks for literals its plan does not need, so the planner will not use it where it would work"),
        (LIBRARY_DOMAIN_CHANGED, "warning", "an exported library's header records a domain fingerprint that the file it `use`s no longer has: the library was learned on another version of the domain"),
    ];
}
