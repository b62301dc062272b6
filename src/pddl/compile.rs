//! A read PDDL domain and problem → resolved tables and action schemas
//! (names to indices, types to the objects they admit).
//!
//! What it is for: every name-level diagnostic (undefined type, predicate,
//! object or variable; wrong arity; duplicates; a problem for another
//! domain), each at its span in its own file, and the indexed form
//! grounding runs on.
//!
//! What it must never do: ground (that is `ground`), or give up on the
//! first error: it reports them all and returns `None` when any was found.

use super::codes;
use super::read::{Atom, Domain, Formula, Name, Problem, Term, Typed};
use crate::check::{Diagnostic, FileId};
use crate::ir::hash::FastMap;

/// An argument, resolved: a schema parameter or an object.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CTerm {
    Param(usize),
    Obj(u32),
}

/// A resolved literal `(pred args)`, positive or negative.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CLit {
    pub pred: u32,
    pub args: Vec<CTerm>,
    pub positive: bool,
}

/// A resolved formula, in negation normal form.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CForm {
    True,
    Lit(CLit),
    Eq(CTerm, CTerm, bool),
    And(Vec<CForm>),
    Or(Vec<CForm>),
}

impl CForm {
    pub fn has_or(&self) -> bool {
        match self {
            CForm::Or(_) => true,
            CForm::And(fs) => fs.iter().any(CForm::has_or),
            _ => false,
        }
    }

    /// The literals every satisfying assignment must make true: the
    /// top-level conjunction's literals.
    pub fn top_literals<'a>(&'a self, out: &mut Vec<&'a CLit>) {
        match self {
            CForm::Lit(l) => out.push(l),
            CForm::And(fs) => fs.iter().for_each(|f| f.top_literals(out)),
            _ => {}
        }
    }
}

#[derive(Debug, Clone)]
pub struct Schema {
    pub name: String,
    /// Per parameter, whether object `o` may fill it (by type).
    pub allowed: Vec<Vec<bool>>,
    /// Per parameter, the objects that may fill it, ascending.
    pub domain: Vec<Vec<u32>>,
    pub pre: CForm,
    pub effect: Vec<CLit>,
}

#[derive(Debug, Clone)]
pub struct Task {
    pub domain_name: String,
    pub problem_name: String,
    pub objects: Vec<String>,
    pub preds: Vec<String>,
    pub arity: Vec<usize>,
    /// A predicate some action changes (otherwise it is static: only the
    /// initial state says where it holds).
    pub fluent: Vec<bool>,
    pub schemas: Vec<Schema>,
    /// Ground atoms of `:init` as `[pred, args...]`.
    pub init: Vec<Vec<u32>>,
    pub goal: CForm,
}

struct Ctx<'a> {
    errors: &'a mut Vec<Diagnostic>,
    types: FastMap<String, usize>,
    objects: FastMap<String, u32>,
    preds: FastMap<String, u32>,
    arity: Vec<usize>,
}

impl Ctx<'_> {
    fn err(&mut self, file: FileId, code: &str, n: &Name, message: String, help: &str) {
        self.errors.push(
            Diagnostic::error(code, file, n.span, message)
                .with_label("here")
                .with_help(help),
        );
    }

    fn type_id(&mut self, file: FileId, n: &Name) -> Option<usize> {
        let t = self.types.get(&n.text).copied();
        if t.is_none() {
            self.err(
                file,
                codes::UNDEFINED_TYPE,
                n,
                format!("undefined type `{}`", n.text),
                "declare it in the domain's `(:types ...)`",
            );
        }
        t
    }

    fn term(&mut self, file: FileId, t: &Term, params: &[Typed]) -> Option<CTerm> {
        match t {
            Term::Var(v) => match params.iter().position(|p| p.name.text == v.text) {
                Some(i) => Some(CTerm::Param(i)),
                None => {
                    self.err(
                        file,
                        codes::UNDEFINED_VARIABLE,
                        v,
                        format!("undefined variable `{}`", v.text),
                        "declare it in the action's `:parameters`",
                    );
                    None
                }
            },
            Term::Obj(o) => match self.objects.get(&o.text) {
                Some(&i) => Some(CTerm::Obj(i)),
                None => {
                    self.err(
                        file,
                        codes::UNDEFINED_OBJECT,
                        o,
                        format!("undefined object `{}`", o.text),
                        "declare it in `(:constants ...)` or the problem's `(:objects ...)`",
                    );
                    None
                }
            },
        }
    }

    fn lit(&mut self, file: FileId, a: &Atom, positive: bool, params: &[Typed]) -> Option<CLit> {
        let Some(&pred) = self.preds.get(&a.pred.text) else {
            self.err(
                file,
                codes::UNDEFINED_PREDICATE,
                &a.pred,
                format!("undefined predicate `{}`", a.pred.text),
                "declare it in the domain's `(:predicates ...)`",
            );
            return None;
        };
        let want = self.arity[pred as usize];
        if a.args.len() != want {
            self.errors.push(
                Diagnostic::error(
                    codes::WRONG_ARITY,
                    file,
                    a.span,
                    format!(
                        "`{}` takes {want} argument{}, found {}",
                        a.pred.text,
                        if want == 1 { "" } else { "s" },
                        a.args.len()
                    ),
                )
                .with_label("here")
                .with_help("match the predicate's declaration in `(:predicates ...)`"),
            );
            return None;
        }
        let args: Option<Vec<CTerm>> = a.args.iter().map(|t| self.term(file, t, params)).collect();
        Some(CLit {
            pred,
            args: args?,
            positive,
        })
    }

    fn form(&mut self, file: FileId, f: &Formula, params: &[Typed]) -> CForm {
        match f {
            Formula::True => CForm::True,
            Formula::Lit(a, pos) => self
                .lit(file, a, *pos, params)
                .map_or(CForm::True, CForm::Lit),
            Formula::Eq(a, b, pos, _) => {
                match (self.term(file, a, params), self.term(file, b, params)) {
                    (Some(x), Some(y)) => CForm::Eq(x, y, *pos),
                    _ => CForm::True,
                }
            }
            Formula::And(fs) => CForm::And(fs.iter().map(|g| self.form(file, g, params)).collect()),
            Formula::Or(fs) => CForm::Or(fs.iter().map(|g| self.form(file, g, params)).collect()),
        }
    }
}

/// Resolve `d` (read from `dfile`) and `p` (from `pfile`).
pub fn compile(
    d: &Domain,
    dfile: FileId,
    p: &Problem,
    pfile: FileId,
    errors: &mut Vec<Diagnostic>,
) -> Option<Task> {
    let before = errors.len();
    let mut cx = Ctx {
        errors,
        types: FastMap::default(),
        objects: FastMap::default(),
        preds: FastMap::default(),
        arity: Vec::new(),
    };
    if let (Some(want), Some(dn)) = (&p.domain, &d.name) {
        if want.text != dn.text {
            cx.err(
                pfile,
                codes::DOMAIN_MISMATCH,
                want,
                format!(
                    "this problem is for domain `{}`, not `{}`",
                    want.text, dn.text
                ),
                "give the problem's own domain file",
            );
        }
    }
    // Types: `object` is 0; parents by index.
    let mut type_names = vec!["object".to_string()];
    cx.types.insert("object".into(), 0);
    // A supertype named only after `-` in `:types` is declared by that use,
    // as in the PDDL files planners read.
    for t in &d.types {
        for n in std::iter::once(&t.name).chain(&t.types) {
            if !cx.types.contains_key(&n.text) {
                cx.types.insert(n.text.clone(), type_names.len());
                type_names.push(n.text.clone());
            }
        }
    }
    let mut parents: Vec<Vec<usize>> = vec![Vec::new(); type_names.len()];
    for t in &d.types {
        let me = cx.types[&t.name.text];
        for p in &t.types {
            if let Some(pi) = cx.type_id(dfile, p) {
                if pi != me {
                    parents[me].push(pi);
                }
            }
        }
    }
    // Every type's ancestors (itself included), guarded against cycles.
    let ancestors: Vec<Vec<bool>> = (0..type_names.len())
        .map(|t| {
            let mut seen = vec![false; type_names.len()];
            let mut stack = vec![t];
            while let Some(x) = stack.pop() {
                if !std::mem::replace(&mut seen[x], true) {
                    stack.extend(&parents[x]);
                }
            }
            seen[0] = true;
            seen
        })
        .collect();
    // Objects: constants, then the problem's objects; each with the set of
    // types it belongs to.
    let mut objects: Vec<String> = Vec::new();
    let mut obj_types: Vec<Vec<bool>> = Vec::new();
    for (file, list) in [(dfile, &d.constants), (pfile, &p.objects)] {
        for o in list {
            let mut member = vec![false; type_names.len()];
            member[0] = true;
            for t in &o.types {
                if let Some(ti) = cx.type_id(file, t) {
                    for (m, &a) in member.iter_mut().zip(&ancestors[ti]) {
                        *m |= a;
                    }
                }
            }
            if cx.objects.contains_key(&o.name.text) {
                cx.err(
                    file,
                    codes::DUPLICATE,
                    &o.name,
                    format!("object `{}` declared twice", o.name.text),
                    "remove one of the declarations",
                );
                continue;
            }
            cx.objects.insert(o.name.text.clone(), objects.len() as u32);
            objects.push(o.name.text.clone());
            obj_types.push(member);
        }
    }
    let allowed_for = |cx: &mut Ctx, file: FileId, p: &Typed| -> Vec<bool> {
        let ts: Vec<usize> = if p.types.is_empty() {
            vec![0]
        } else {
            p.types.iter().filter_map(|t| cx.type_id(file, t)).collect()
        };
        obj_types.iter().map(|m| ts.iter().any(|&t| m[t])).collect()
    };
    let mut preds = Vec::new();
    for pr in &d.predicates {
        if cx.preds.contains_key(&pr.name.text) {
            cx.err(
                dfile,
                codes::DUPLICATE,
                &pr.name,
                format!("predicate `{}` declared twice", pr.name.text),
                "remove one of the declarations",
            );
            continue;
        }
        for param in &pr.params {
            let _ = allowed_for(&mut cx, dfile, param);
        }
        cx.preds.insert(pr.name.text.clone(), preds.len() as u32);
        preds.push(pr.name.text.clone());
        cx.arity.push(pr.params.len());
    }
    let mut fluent = vec![false; preds.len()];
    let mut schemas = Vec::new();
    let mut action_names = FastMap::default();
    for a in &d.actions {
        if action_names.insert(a.name.text.clone(), ()).is_some() {
            cx.err(
                dfile,
                codes::DUPLICATE,
                &a.name,
                format!("action `{}` declared twice", a.name.text),
                "rename or remove one of them",
            );
            continue;
        }
        let allowed: Vec<Vec<bool>> = a
            .params
            .iter()
            .map(|p| allowed_for(&mut cx, dfile, p))
            .collect();
        let domain = allowed
            .iter()
            .map(|al| (0..al.len() as u32).filter(|&o| al[o as usize]).collect())
            .collect();
        let pre = cx.form(dfile, &a.pre, &a.params);
        let effect: Vec<CLit> = a
            .effect
            .iter()
            .filter_map(|(at, pos)| cx.lit(dfile, at, *pos, &a.params))
            .collect();
        for l in &effect {
            fluent[l.pred as usize] = true;
        }
        schemas.push(Schema {
            name: a.name.text.clone(),
            allowed,
            domain,
            pre,
            effect,
        });
    }
    let mut init = Vec::new();
    for at in &p.init {
        if let Some(l) = cx.lit(pfile, at, true, &[]) {
            let mut key = vec![l.pred];
            key.extend(l.args.iter().map(|t| match t {
                CTerm::Obj(o) => *o,
                CTerm::Param(_) => unreachable!("`:init` facts have no variables"),
            }));
            init.push(key);
        }
    }
    let goal = match &p.goal {
        Some((g, _)) => cx.form(pfile, g, &[]),
        None => {
            if let Some(n) = &p.name {
                cx.err(
                    pfile,
                    codes::EXPECTED,
                    n,
                    "this problem has no `(:goal ...)`".to_string(),
                    "add `(:goal (and ...))`",
                );
            }
            CForm::True
        }
    };
    if cx.errors.len() > before || d.name.is_none() || p.name.is_none() {
        return None;
    }
    Some(Task {
        domain_name: d.name.as_ref().map_or_else(String::new, |n| n.text.clone()),
        problem_name: p.name.as_ref().map_or_else(String::new, |n| n.text.clone()),
        objects,
        preds,
        arity: cx.arity,
        fluent,
        schemas,
        init,
        goal,
    })
}
