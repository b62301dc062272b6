//! S-expressions → a PDDL domain or problem, as written (names not yet
//! resolved).
//!
//! What it is for: knowing the supported fragment (`:strips`, `:typing`
//! with hierarchies and `either`, `:negative-preconditions`, `:equality`,
//! `:disjunctive-preconditions`, constants, objects) and saying, for
//! anything else, `pddl::unsupported_*` with the construct's name at its
//! own span. Formulas come out in negation normal form (`not` only on an
//! atom or an equality; `imply` rewritten), which is what grounding and
//! `.hpd` conditions want.
//!
//! What it must never do: resolve names or types (grounding does, so it can
//! say which one is undefined), or stop at the first error.

use super::codes;
use super::sexpr::Sx;
use crate::check::{Diagnostic, FileId};
use crate::syntax::ast::Span;

/// A name as written (lower-cased), with its span.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Name {
    pub text: String,
    pub span: Span,
}

/// An argument: a `?variable` or an object (constant) name.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Term {
    Var(Name),
    Obj(Name),
}

impl Term {
    pub fn name(&self) -> &Name {
        match self {
            Term::Var(n) | Term::Obj(n) => n,
        }
    }
}

/// An atom `(pred arg...)`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Atom {
    pub pred: Name,
    pub args: Vec<Term>,
    pub span: Span,
}

/// A goal description in negation normal form.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Formula {
    True,
    Lit(Atom, bool),
    /// `(= a b)`, or its negation.
    Eq(Term, Term, bool, Span),
    And(Vec<Formula>),
    Or(Vec<Formula>),
}

/// A name with its declared types (`a b - t`, `?x - (either u v)`); no
/// types means `object`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Typed {
    pub name: Name,
    pub types: Vec<Name>,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Predicate {
    pub name: Name,
    pub params: Vec<Typed>,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Action {
    pub name: Name,
    pub params: Vec<Typed>,
    pub pre: Formula,
    /// Literals of the effect: `true` adds, `false` deletes.
    pub effect: Vec<(Atom, bool)>,
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Domain {
    pub name: Option<Name>,
    pub requirements: Vec<Name>,
    /// Each type with its parents (`object` when none is written).
    pub types: Vec<Typed>,
    pub constants: Vec<Typed>,
    pub predicates: Vec<Predicate>,
    pub actions: Vec<Action>,
}

#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Problem {
    pub name: Option<Name>,
    pub domain: Option<Name>,
    pub objects: Vec<Typed>,
    /// Ground atoms true at the start (closed world).
    pub init: Vec<Atom>,
    pub goal: Option<(Formula, Span)>,
}

/// Requirements the importer understands.
pub const SUPPORTED_REQUIREMENTS: &[&str] = &[
    ":strips",
    ":typing",
    ":negative-preconditions",
    ":equality",
    ":disjunctive-preconditions",
];

/// Collects diagnostics for one file.
pub struct Reader {
    pub file: FileId,
    pub errors: Vec<Diagnostic>,
}

impl Reader {
    pub fn new(file: FileId) -> Reader {
        Reader {
            file,
            errors: Vec::new(),
        }
    }

    fn error(&mut self, code: &str, span: Span, message: String, label: &str, help: &str) {
        self.errors.push(
            Diagnostic::error(code, self.file, span, message)
                .with_label(label)
                .with_help(help),
        );
    }

    /// A construct outside the supported fragment.
    pub fn unsupported(&mut self, code: &str, span: Span, construct: &str) {
        self.error(
            code,
            span,
            format!("unsupported PDDL: {construct}"),
            &format!("{construct} here"),
            "hpdc imports :strips, :typing, :negative-preconditions, :equality and \
             :disjunctive-preconditions; rewrite this part without it",
        );
    }

    fn expected(&mut self, span: Span, what: &str, found: &Sx) {
        let found = match found {
            Sx::Atom(a, _) => format!("`{a}`"),
            Sx::List(items, _) if items.is_empty() => "`()`".to_string(),
            Sx::List(..) => "a list".to_string(),
        };
        self.error(
            codes::EXPECTED,
            span,
            format!("expected {what}, found {found}"),
            &format!("expected {what}"),
            "see the PDDL 3.1 BNF; hpdc reads its classical fragment",
        );
    }

    fn name(&mut self, sx: &Sx, what: &str) -> Option<Name> {
        match sx {
            Sx::Atom(a, s) if !a.starts_with('?') && !a.starts_with(':') && a != "-" => {
                Some(Name {
                    text: a.clone(),
                    span: *s,
                })
            }
            _ => {
                self.expected(sx.span(), what, sx);
                None
            }
        }
    }

    /// `(define (KIND NAME) SECTION...)`: the define's sections, or a
    /// diagnostic.
    fn define<'a>(&mut self, top: &'a [Sx], kind: &str) -> Option<(Name, &'a [Sx])> {
        let whole = Span::new(
            top.first().map_or(0, |s| s.span().start),
            top.last().map_or(0, |s| s.span().end),
        );
        for sx in top {
            if sx.head() != Some("define") {
                continue;
            }
            let items = sx.list()?;
            let header = items.get(1).and_then(Sx::list);
            match header {
                Some([Sx::Atom(k, _), n]) if k == kind => {
                    let name = self.name(n, &format!("the {kind}'s name"))?;
                    return Some((name, &items[2..]));
                }
                Some([Sx::Atom(k, ks), ..]) if k == "domain" || k == "problem" => {
                    self.error(
                        codes::EXPECTED,
                        *ks,
                        format!("expected a {kind} file, found a {k}"),
                        &format!("a {k}"),
                        "give the domain file first, then the problem file",
                    );
                    return None;
                }
                _ => {
                    self.expected(sx.span(), &format!("`(define ({kind} NAME) ...)`"), sx);
                    return None;
                }
            }
        }
        self.error(
            codes::EXPECTED,
            Span::new(whole.start, whole.start),
            format!("no `(define ({kind} NAME) ...)` in this file"),
            "expected here",
            &format!("a PDDL {kind} file is one `(define ({kind} NAME) ...)`"),
        );
        None
    }

    pub fn domain(&mut self, top: &[Sx]) -> Domain {
        let mut d = Domain::default();
        let Some((name, sections)) = self.define(top, "domain") else {
            return d;
        };
        d.name = Some(name);
        for s in sections {
            let Some(items) = s.list() else {
                self.expected(s.span(), "a section such as `(:predicates ...)`", s);
                continue;
            };
            let head = s.head().unwrap_or("");
            let rest = items.get(1..).unwrap_or(&[]);
            match head {
                ":requirements" => self.requirements(rest, &mut d.requirements),
                ":types" => {
                    d.types = self.typed_list(rest, "a type name", false);
                    for t in &d.types {
                        if t.types.len() > 1 {
                            let span = t.types[0].span.join(t.types[t.types.len() - 1].span);
                            self.unsupported(
                                codes::UNSUPPORTED_EITHER,
                                span,
                                "`either` as a supertype in `:types`",
                            );
                        }
                    }
                }
                ":constants" => d.constants = self.typed_list(rest, "a constant name", false),
                ":predicates" => {
                    for p in rest {
                        match p.list() {
                            Some([head @ Sx::Atom(..), args @ ..]) => {
                                if let Some(name) = self.name(head, "a predicate name") {
                                    let params = self.typed_list(args, "a `?variable`", true);
                                    d.predicates.push(Predicate { name, params });
                                }
                            }
                            _ => self.expected(p.span(), "a predicate `(name ?x ...)`", p),
                        }
                    }
                }
                ":action" => {
                    if let Some(a) = self.action(items, s.span()) {
                        d.actions.push(a);
                    }
                }
                ":functions" => self.unsupported(
                    codes::UNSUPPORTED_NUMERIC,
                    s.span(),
                    "numeric fluents (`:functions`)",
                ),
                ":derived" => self.unsupported(
                    codes::UNSUPPORTED_DERIVED,
                    s.span(),
                    "derived predicates (`:derived`)",
                ),
                ":durative-action" => self.unsupported(
                    codes::UNSUPPORTED_DURATIVE,
                    s.span(),
                    "durative actions (`:durative-action`)",
                ),
                ":constraints" => self.unsupported(
                    codes::UNSUPPORTED_CONSTRAINTS,
                    s.span(),
                    "state trajectory constraints (`:constraints`)",
                ),
                ":task" | ":method" => self.unsupported(
                    codes::UNSUPPORTED_HIERARCHY,
                    s.span(),
                    "HDDL tasks and methods (hpdc writes HDDL but imports classical PDDL)",
                ),
                _ => self.error(
                    codes::EXPECTED,
                    items.first().map_or(s.span(), Sx::span),
                    format!("unknown domain section `{head}`"),
                    "not a PDDL domain section",
                    "domain sections are :requirements, :types, :constants, :predicates \
                     and :action",
                ),
            }
        }
        d
    }

    pub fn problem(&mut self, top: &[Sx]) -> Problem {
        let mut p = Problem::default();
        let Some((name, sections)) = self.define(top, "problem") else {
            return p;
        };
        p.name = Some(name);
        let mut requirements = Vec::new();
        for s in sections {
            let Some(items) = s.list() else {
                self.expected(s.span(), "a section such as `(:init ...)`", s);
                continue;
            };
            let head = s.head().unwrap_or("");
            let rest = items.get(1..).unwrap_or(&[]);
            match head {
                ":domain" => {
                    p.domain = rest.first().and_then(|n| self.name(n, "the domain's name"));
                }
                ":requirements" => self.requirements(rest, &mut requirements),
                ":objects" => p.objects = self.typed_list(rest, "an object name", false),
                ":init" => {
                    for fact in rest {
                        self.init_fact(fact, &mut p.init);
                    }
                }
                ":goal" => match rest {
                    [g] => p.goal = Some((self.gd(g, true), g.span())),
                    _ => self.expected(s.span(), "one goal formula", s),
                },
                ":metric" => self.unsupported(
                    codes::UNSUPPORTED_METRIC,
                    s.span(),
                    "plan metrics (`:metric`)",
                ),
                ":constraints" => self.unsupported(
                    codes::UNSUPPORTED_CONSTRAINTS,
                    s.span(),
                    "state trajectory constraints (`:constraints`)",
                ),
                ":htn" => self.unsupported(
                    codes::UNSUPPORTED_HIERARCHY,
                    s.span(),
                    "an HDDL task network (`:htn`)",
                ),
                _ => self.error(
                    codes::EXPECTED,
                    items.first().map_or(s.span(), Sx::span),
                    format!("unknown problem section `{head}`"),
                    "not a PDDL problem section",
                    "problem sections are :domain, :requirements, :objects, :init and :goal",
                ),
            }
        }
        p
    }

    fn requirements(&mut self, rest: &[Sx], out: &mut Vec<Name>) {
        for r in rest {
            match r {
                Sx::Atom(a, s) if SUPPORTED_REQUIREMENTS.contains(&a.as_str()) => out.push(Name {
                    text: a.clone(),
                    span: *s,
                }),
                Sx::Atom(a, s) => self.error(
                    codes::UNSUPPORTED_REQUIREMENT,
                    *s,
                    format!("unsupported PDDL: the requirement `{a}`"),
                    &format!("`{a}` here"),
                    "hpdc imports :strips, :typing, :negative-preconditions, :equality and \
                     :disjunctive-preconditions",
                ),
                other => self.expected(other.span(), "a requirement such as `:strips`", other),
            }
        }
    }

    /// `a b - t c - (either u v) d`: names with their types. `vars`: the
    /// names must be `?variables` (parameters), else plain names.
    fn typed_list(&mut self, items: &[Sx], what: &str, vars: bool) -> Vec<Typed> {
        let mut out: Vec<Typed> = Vec::new();
        let mut pending = 0; // entries of `out` still waiting for a type
        let mut i = 0;
        while i < items.len() {
            let sx = &items[i];
            if sx.atom() == Some("-") {
                let Some(t) = items.get(i + 1) else {
                    self.expected(sx.span(), "a type after `-`", sx);
                    break;
                };
                let types = self.type_spec(t);
                let n = out.len();
                for entry in &mut out[n - pending..] {
                    entry.types = types.clone();
                }
                if pending == 0 {
                    self.expected(sx.span(), what, sx);
                }
                pending = 0;
                i += 2;
                continue;
            }
            let ok = match sx {
                Sx::Atom(a, s) => {
                    let is_var = a.starts_with('?') && a.len() > 1;
                    if is_var == vars && !a.starts_with(':') {
                        Some(Name {
                            text: a.clone(),
                            span: *s,
                        })
                    } else {
                        None
                    }
                }
                Sx::List(..) => None,
            };
            match ok {
                Some(name) => {
                    out.push(Typed {
                        name,
                        types: Vec::new(),
                    });
                    pending += 1;
                }
                None => self.expected(sx.span(), what, sx),
            }
            i += 1;
        }
        out
    }

    fn type_spec(&mut self, t: &Sx) -> Vec<Name> {
        match t {
            Sx::List(items, _) if t.head() == Some("either") => items[1..]
                .iter()
                .filter_map(|x| self.name(x, "a type name"))
                .collect(),
            _ => self.name(t, "a type name").into_iter().collect(),
        }
    }

    fn action(&mut self, items: &[Sx], span: Span) -> Option<Action> {
        let Some(first) = items.get(1) else {
            self.expected(
                span,
                "`(:action NAME :parameters ... :effect ...)`",
                &items[0],
            );
            return None;
        };
        let name = self.name(first, "the action's name")?;
        let mut a = Action {
            name,
            params: Vec::new(),
            pre: Formula::True,
            effect: Vec::new(),
            span,
        };
        let mut i = 2;
        while i < items.len() {
            let key = &items[i];
            let Some(value) = items.get(i + 1) else {
                self.expected(key.span(), "a value after this key", key);
                break;
            };
            match key.atom() {
                Some(":parameters") => match value.list() {
                    Some(ps) => a.params = self.typed_list(ps, "a `?variable`", true),
                    None => self.expected(value.span(), "a parameter list `(?x - t ...)`", value),
                },
                Some(":precondition") => a.pre = self.gd(value, true),
                Some(":effect") => self.effect(value, &mut a.effect),
                _ => self.expected(
                    key.span(),
                    "`:parameters`, `:precondition` or `:effect`",
                    key,
                ),
            }
            i += 2;
        }
        Some(a)
    }

    /// A goal description read with `positive` polarity, into NNF.
    pub fn gd(&mut self, sx: &Sx, positive: bool) -> Formula {
        let Sx::List(items, span) = sx else {
            self.expected(sx.span(), "a formula `(...)`", sx);
            return Formula::True;
        };
        let span = *span;
        let Some(head) = items.first() else {
            return Formula::True;
        };
        let args = &items[1..];
        let Some(h) = head.atom() else {
            self.expected(head.span(), "a predicate or connective", head);
            return Formula::True;
        };
        let join = |parts: Vec<Formula>, conj: bool| {
            if conj {
                Formula::And(parts)
            } else {
                Formula::Or(parts)
            }
        };
        match h {
            "and" => join(
                args.iter().map(|a| self.gd(a, positive)).collect(),
                positive,
            ),
            "or" => join(
                args.iter().map(|a| self.gd(a, positive)).collect(),
                !positive,
            ),
            "not" => match args {
                [x] => self.gd(x, !positive),
                _ => {
                    self.expected(span, "`(not FORMULA)`", sx);
                    Formula::True
                }
            },
            "imply" => match args {
                [a, b] => {
                    // (imply a b) = (or (not a) b)
                    let parts = vec![self.gd(a, !positive), self.gd(b, positive)];
                    join(parts, !positive)
                }
                _ => {
                    self.expected(span, "`(imply A B)`", sx);
                    Formula::True
                }
            },
            "forall" | "exists" => {
                self.unsupported(
                    codes::UNSUPPORTED_QUANTIFIERS,
                    span,
                    &format!("quantifiers (`{h}`)"),
                );
                Formula::True
            }
            "when" => {
                self.unsupported(
                    codes::UNSUPPORTED_CONDITIONAL,
                    span,
                    "conditional effects (`when`)",
                );
                Formula::True
            }
            "preference" => {
                self.unsupported(
                    codes::UNSUPPORTED_PREFERENCES,
                    span,
                    "preferences (`preference`)",
                );
                Formula::True
            }
            "<" | ">" | "<=" | ">=" => {
                self.unsupported(
                    codes::UNSUPPORTED_NUMERIC,
                    span,
                    &format!("numeric comparisons (`{h}`)"),
                );
                Formula::True
            }
            "=" => match args {
                [a, b] if a.atom().is_some() && b.atom().is_some() => {
                    match (self.term(a), self.term(b)) {
                        (Some(x), Some(y)) => Formula::Eq(x, y, positive, span),
                        _ => Formula::True,
                    }
                }
                _ => {
                    self.unsupported(
                        codes::UNSUPPORTED_NUMERIC,
                        span,
                        "numeric comparisons (`=` on function terms)",
                    );
                    Formula::True
                }
            },
            _ => match self.atom(items, span) {
                Some(a) => Formula::Lit(a, positive),
                None => Formula::True,
            },
        }
    }

    fn term(&mut self, sx: &Sx) -> Option<Term> {
        match sx {
            Sx::Atom(a, s) if a.starts_with('?') && a.len() > 1 => Some(Term::Var(Name {
                text: a.clone(),
                span: *s,
            })),
            Sx::Atom(..) => self.name(sx, "an object or `?variable`").map(Term::Obj),
            Sx::List(..) => {
                self.unsupported(
                    codes::UNSUPPORTED_NUMERIC,
                    sx.span(),
                    "function terms (object or numeric fluents)",
                );
                None
            }
        }
    }

    /// `(pred arg...)`, the head already known to be an atom.
    fn atom(&mut self, items: &[Sx], span: Span) -> Option<Atom> {
        let pred = self.name(&items[0], "a predicate name")?;
        let mut args = Vec::new();
        let mut ok = true;
        for a in &items[1..] {
            match self.term(a) {
                Some(t) => args.push(t),
                None => ok = false,
            }
        }
        ok.then_some(Atom { pred, args, span })
    }

    fn effect(&mut self, sx: &Sx, out: &mut Vec<(Atom, bool)>) {
        let Sx::List(items, span) = sx else {
            self.expected(sx.span(), "an effect `(...)`", sx);
            return;
        };
        let span = *span;
        let Some(h) = items.first().map(|h| h.atom()) else {
            return;
        };
        match h {
            Some("and") => {
                for e in &items[1..] {
                    self.effect(e, out);
                }
            }
            Some("not") => match &items[1..] {
                [Sx::List(inner, s)] if !inner.is_empty() && inner[0].atom().is_some() => {
                    if let Some(a) = self.atom(inner, *s) {
                        out.push((a, false));
                    }
                }
                _ => self.expected(span, "`(not ATOM)`", sx),
            },
            Some("when") => self.unsupported(
                codes::UNSUPPORTED_CONDITIONAL,
                span,
                "conditional effects (`when`)",
            ),
            Some("forall") => self.unsupported(
                codes::UNSUPPORTED_QUANTIFIERS,
                span,
                "quantified effects (`forall`)",
            ),
            Some(op @ ("increase" | "decrease" | "assign" | "scale-up" | "scale-down")) => self
                .unsupported(
                    codes::UNSUPPORTED_NUMERIC,
                    span,
                    &format!("numeric effects (`{op}`)"),
                ),
            Some(_) => {
                if let Some(a) = self.atom(items, span) {
                    out.push((a, true));
                }
            }
            None => self.expected(span, "an effect literal", sx),
        }
    }

    fn init_fact(&mut self, fact: &Sx, out: &mut Vec<Atom>) {
        let Sx::List(items, span) = fact else {
            self.expected(fact.span(), "a ground atom `(pred obj...)`", fact);
            return;
        };
        match fact.head() {
            // Closed world: a negative fact says what is already so.
            Some("not") => {}
            Some("=") => self.unsupported(
                codes::UNSUPPORTED_NUMERIC,
                *span,
                "numeric fluents (`=` in `:init`)",
            ),
            Some("at")
                if items.len() == 3
                    && items[1].atom().is_some_and(|a| a.parse::<f64>().is_ok())
                    && items[2].list().is_some() =>
            {
                self.unsupported(
                    codes::UNSUPPORTED_TIMED,
                    *span,
                    "timed initial literals (`at TIME`)",
                )
            }
            Some(_) => {
                if let Some(a) = self.atom(items, *span) {
                    if let Some(v) = a.args.iter().find_map(|t| match t {
                        Term::Var(v) => Some(v.clone()),
                        Term::Obj(_) => None,
                    }) {
                        self.error(
                            codes::EXPECTED,
                            v.span,
                            format!("`{}` is a variable in `:init`", v.text),
                            "not an object",
                            "facts of `:init` are ground: name objects",
                        );
                    } else {
                        out.push(a);
                    }
                }
            }
            None => self.expected(*span, "a ground atom `(pred obj...)`", fact),
        }
    }
}
