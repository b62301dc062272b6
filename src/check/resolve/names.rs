//! Declarations (variables, skills) and references to them: "declared
//! twice", "undefined" with a "did you mean", literal lists, conditions in
//! DNF, probabilities.

use super::Resolver;
use crate::check::diagnostic::{codes, Diagnostic};
use crate::check::dnf::{to_dnf, DnfError, MAX_CUBES, MAX_DEPTH};
use crate::check::model::{
    normalise, Body, Dnf, Lit, Precondition, Primitive, SkillDef, SkillId, VarDecl, VarId,
};
use crate::check::source::FileId;
use crate::syntax::ast::{self, Cond, Ident, ItemKind, Literal, Span};
use crate::syntax::suggest::closest;
use std::collections::HashMap;

impl<'a> Resolver<'a> {
    pub(super) fn declare_vars(&mut self, f: FileId) {
        for it in self.items(f) {
            let ItemKind::State(vars) = &it.kind else {
                continue;
            };
            for v in vars {
                if let Some(&prev) = self.var_index.get(v.name.as_str()) {
                    let p = &self.model.vars[prev];
                    let (pf, ps) = (p.file, p.span);
                    let help = if pf == f {
                        "remove one of them".to_string()
                    } else {
                        format!(
                            "`{}` is already declared in `{}`, which this file uses; remove this one",
                            v.name,
                            self.file_name(pf)
                        )
                    };
                    self.diags.push(
                        Diagnostic::error(
                            codes::DUPLICATE_VARIABLE,
                            f,
                            v.span,
                            format!("variable `{}` is declared twice", v.name),
                        )
                        .with_label("declared again")
                        .with_secondary(pf, ps, "first declared here")
                        .with_help(help),
                    );
                } else {
                    self.var_index.insert(&v.name, self.model.vars.len());
                    self.model.vars.push(VarDecl {
                        name: v.name.clone(),
                        file: f,
                        span: v.span,
                    });
                }
            }
        }
    }

    pub(super) fn declare_skill(&mut self, f: FileId, s: &'a ast::SkillDecl) -> Option<SkillId> {
        if let Some(&prev) = self.skill_index.get(s.name.name.as_str()) {
            let p = &self.model.skills[prev];
            let (pf, ps) = (p.file, p.span);
            let help = if pf == f {
                "rename one of them or remove it".to_string()
            } else {
                format!(
                    "`{}` already has a skill `{}`; rename this one",
                    self.file_name(pf),
                    s.name.name
                )
            };
            self.diags.push(
                Diagnostic::error(
                    codes::DUPLICATE_SKILL,
                    f,
                    s.name.span,
                    format!("skill `{}` is declared twice", s.name.name),
                )
                .with_label("declared again")
                .with_secondary(pf, ps, "first declared here")
                .with_help(help),
            );
            return None;
        }
        let id = self.model.skills.len();
        self.skill_index.insert(&s.name.name, id);
        self.model.skills.push(SkillDef {
            name: s.name.name.clone(),
            file: f,
            span: s.name.span,
            // Replaced once the body is resolved.
            body: Body::Primitive(Primitive {
                pre: Precondition::Known(Dnf::always()),
                effect: Vec::new(),
                fail: 0.0,
                belief: None,
            }),
            body_errors: 0,
        });
        Some(id)
    }

    /// "did you mean `x`?" for the closest of `candidates`, while the
    /// run's budget of searches lasts (each scans the names, and a file
    /// with thousands of typos should not turn the check quadratic).
    fn did_you_mean<'n>(
        &self,
        name: &str,
        candidates: impl Iterator<Item = &'n str>,
    ) -> Option<String> {
        let left = self.suggestions_left.get();
        if left == 0 {
            return None;
        }
        self.suggestions_left.set(left - 1);
        closest(name, candidates).map(|s| format!("did you mean `{s}`?"))
    }

    pub(super) fn var(&mut self, f: FileId, id: &Ident) -> Option<VarId> {
        if let Some(&v) = self.var_index.get(id.name.as_str()) {
            if self.all_visible {
                return Some(v);
            }
            let decl = self.model.vars[v].file;
            if self.sees(f, decl) {
                return Some(v);
            }
            if !self.scope_broken[f.0 as usize] {
                let help = format!(
                    "`{}` is declared in `{}`, which this file does not `use`; add `use \"...\"` for it",
                    id.name,
                    self.file_name(decl)
                );
                self.diags.push(
                    Diagnostic::error(
                        codes::UNDEFINED_VARIABLE,
                        f,
                        id.span,
                        format!("undefined variable `{}`", id.name),
                    )
                    .with_label("not declared in this file or a file it uses")
                    .with_help(help),
                );
            }
            return None;
        }
        // A keyword where a name belongs was diagnosed by the parser
        // (`hpd::keyword_as_name`); that it names nothing is the same
        // mistake, not a second one.
        if self.scope_broken[f.0 as usize] || crate::syntax::KEYWORDS.contains(&id.name.as_str()) {
            return None;
        }
        let candidates = self
            .model
            .vars
            .iter()
            .filter(|v| self.sees(f, v.file))
            .map(|v| v.name.as_str());
        let help = self
            .did_you_mean(&id.name, candidates)
            .unwrap_or_else(|| format!("declare it: `state {{ {} }}`", id.name));
        self.diags.push(
            Diagnostic::error(
                codes::UNDEFINED_VARIABLE,
                f,
                id.span,
                format!("undefined variable `{}`", id.name),
            )
            .with_label("not declared in any `state`")
            .with_help(help),
        );
        None
    }

    pub(super) fn skill_ref(
        &mut self,
        f: FileId,
        id: &Ident,
        scope_of: FileId,
        what: &str,
    ) -> Option<SkillId> {
        if let Some(&s) = self.skill_index.get(id.name.as_str()) {
            if self.sees(scope_of, self.model.skills[s].file) {
                return Some(s);
            }
        }
        if self.scope_broken[f.0 as usize] || crate::syntax::KEYWORDS.contains(&id.name.as_str()) {
            return None;
        }
        let candidates = self
            .model
            .skills
            .iter()
            .filter(|s| self.sees(scope_of, s.file))
            .map(|s| s.name.as_str());
        let help = self
            .did_you_mean(&id.name, candidates)
            .unwrap_or_else(|| format!("declare it: `skill {} {{ effect ... }}`", id.name));
        self.diags.push(
            Diagnostic::error(
                codes::UNDEFINED_SKILL,
                f,
                id.span,
                format!("undefined skill `{}`", id.name),
            )
            .with_label(what.to_string())
            .with_help(help),
        );
        None
    }

    /// Resolve a literal list; the second literal of a variable set both
    /// ways is reported. Returns the sorted cube and each literal's span.
    pub(super) fn literals(
        &mut self,
        f: FileId,
        lits: &[Literal],
        what: &str,
    ) -> (Vec<Lit>, Vec<(VarId, Span)>) {
        let mut out: Vec<Lit> = Vec::with_capacity(lits.len());
        let mut spans: Vec<(VarId, Span)> = Vec::with_capacity(lits.len());
        // Literal lists are short: a linear scan beats a hash map, except
        // for a huge `start` or goal, which gets one.
        let mut seen_map: Option<HashMap<VarId, (bool, Span)>> =
            (lits.len() > 16).then(HashMap::new);
        let mut seen_vec: Vec<(VarId, bool, Span)> = Vec::new();
        for l in lits {
            let Some(v) = self.var(f, &l.var) else {
                continue;
            };
            let prev = match &seen_map {
                Some(m) => m.get(&v).copied(),
                None => seen_vec
                    .iter()
                    .find(|&&(w, _, _)| w == v)
                    .map(|&(_, val, sp)| (val, sp)),
            };
            match prev {
                Some((val, prev)) if val != l.positive => {
                    self.diags.push(
                        Diagnostic::error(
                            codes::CONTRADICTORY_LITERAL,
                            f,
                            l.span,
                            format!("`{}` is both true and false in {what}", l.var.name),
                        )
                        .with_label(if l.positive {
                            "true here"
                        } else {
                            "false here"
                        })
                        .with_secondary(f, prev, if val { "true here" } else { "false here" })
                        .with_help(format!("keep only one of `{0}` and `!{0}`", l.var.name)),
                    );
                }
                Some(_) => {}
                None => {
                    match &mut seen_map {
                        Some(m) => {
                            m.insert(v, (l.positive, l.span));
                        }
                        None => seen_vec.push((v, l.positive, l.span)),
                    }
                    out.push((v, l.positive));
                    spans.push((v, l.span));
                }
            }
        }
        let out = normalise(out).unwrap_or_default();
        spans.sort_by_key(|&(v, _)| v);
        (out, spans)
    }

    pub(super) fn condition(&mut self, f: FileId, cond: &Cond, whose: &str) -> Option<Dnf> {
        let mut resolve = |l: &Literal| self.var(f, &l.var);
        match to_dnf(cond, &mut resolve) {
            Ok(d) if d.cubes.is_empty() => {
                self.diags.push(
                    Diagnostic::error(
                        codes::UNSATISFIABLE_CONDITION,
                        f,
                        cond.span(),
                        format!("the condition of {whose} can never hold"),
                    )
                    .with_label("needs some variable both true and false")
                    .with_help("every alternative requires both `v` and `!v` for some `v`; remove one of them"),
                );
                None
            }
            Ok(d) => Some(d),
            Err(DnfError::TooManyCubes(span)) => {
                self.diags.push(
                    Diagnostic::error(
                        codes::CONDITION_TOO_COMPLEX,
                        f,
                        span,
                        format!("the condition of {whose} has more than {MAX_CUBES} alternatives"),
                    )
                    .with_label("expands to too many `|` alternatives")
                    .with_help("write it as a disjunction of conjunctions (`a & b | c & d`), or split the skill"),
                );
                None
            }
            Err(DnfError::TooDeep(span)) => {
                self.diags.push(
                    Diagnostic::error(
                        codes::CONDITION_TOO_COMPLEX,
                        f,
                        span,
                        format!("the condition of {whose} is nested more than {MAX_DEPTH} deep"),
                    )
                    .with_label("nested too deeply")
                    .with_help("remove redundant parentheses"),
                );
                None
            }
        }
    }

    pub(super) fn probability(&mut self, f: FileId, p: &ast::Probability, what: &str) -> f64 {
        if (0.0..=1.0).contains(&p.value) && p.value.is_finite() {
            return p.value;
        }
        self.diags.push(
            Diagnostic::error(
                codes::PROBABILITY_RANGE,
                f,
                p.span,
                format!("{what} probability `{}` is not in [0, 1]", p.text),
            )
            .with_label("outside [0, 1]")
            .with_help("write a probability between 0 and 1, such as `0.1`"),
        );
        0.0
    }
}
