//! The bodies of skills (clauses, primitives and composites), the beliefs
//! of `use` blocks, and the domain's `noise`, `start`, `curriculum` and
//! `goal`.

use super::{clause_name, Resolver};
use crate::check::diagnostic::{codes, Diagnostic};
use crate::check::model::{Body, Composite, Dnf, GoalDef, Precondition, Primitive, SkillId};
use crate::check::source::FileId;
use crate::check::UnknownCondition;
use crate::syntax::ast::{self, ClauseKind, ItemKind, Pre, Span};
use std::collections::HashMap;

impl<'a> Resolver<'a> {
    pub(super) fn skill_body(&mut self, f: FileId, s: &'a ast::SkillDecl) -> Option<Body> {
        let name = &s.name.name;
        let broken = self
            .input
            .loader
            .info(f)
            .is_some_and(|i| i.broken_within(s.span));
        // Index by clause kind: no allocation per skill.
        let mut first: [Option<Span>; 4] = [None; 4];
        for c in &s.clauses {
            let k = clause_name(&c.kind);
            let slot = match c.kind {
                ClauseKind::Pre(_) => 0,
                ClauseKind::Effect(_) => 1,
                ClauseKind::Fail(_) => 2,
                ClauseKind::Plan(_) => 3,
            };
            if let Some(prev) = first[slot] {
                let cspan = self.trim(f, c.span);
                self.diags.push(
                    Diagnostic::error(
                        codes::DUPLICATE_CLAUSE,
                        f,
                        cspan,
                        format!("skill `{name}` has two `{k}` clauses"),
                    )
                    .with_label("second `".to_string() + k + "`")
                    .with_secondary(f, prev, "first here")
                    .with_help(format!(
                        "a skill has at most one `{k}`; merge them into one"
                    )),
                );
            } else {
                first[slot] = Some(self.trim(f, c.span));
            }
        }
        let whose = format!("`{name}`");
        let fail = s.fail().map(|p| self.probability(f, p, "fail"));
        let effect = s.effect().map(|e| self.literals(f, e, "one effect"));
        let pre_clause_span = match s.pre() {
            Some(Pre::Known(c)) => Some(c.span()),
            Some(Pre::Unknown(sp)) => Some(*sp),
            None => None,
        };
        let pre = match s.pre() {
            None => Some(Precondition::Known(Dnf::always())),
            Some(Pre::Unknown(_)) => Some(Precondition::Unknown),
            Some(Pre::Known(c)) => self.condition(f, c, &whose).map(Precondition::Known),
        };
        if let Some(plan) = s.plan() {
            if let Some(p) = s.fail() {
                self.diags.push(
                    Diagnostic::error(
                        codes::COMPOSITE_CLAUSE,
                        f,
                        p.span,
                        format!("composite skill `{name}` cannot have `fail`"),
                    )
                    .with_label("`fail` on a composite")
                    .with_help("a composite fails when one of its steps fails; put `fail` on the primitive skills it uses"),
                );
            }
            if let Some(Pre::Unknown(sp)) = s.pre() {
                self.diags.push(
                    Diagnostic::error(
                        codes::COMPOSITE_CLAUSE,
                        f,
                        *sp,
                        format!("composite skill `{name}` cannot have `pre ?`"),
                    )
                    .with_label("unknown condition on a composite")
                    .with_help("a composite's condition is derived from its plan; remove the `pre`, or state the condition you intend"),
                );
            }
            let plan_span = s
                .clauses
                .iter()
                .find_map(|c| matches!(c.kind, ClauseKind::Plan(_)).then_some(self.trim(f, c.span)))
                .unwrap_or(s.name.span);
            if plan.is_empty() && !broken {
                self.diags.push(
                    Diagnostic::error(
                        codes::COMPOSITE_CLAUSE,
                        f,
                        plan_span,
                        format!("the plan of `{name}` is empty"),
                    )
                    .with_label("no steps")
                    .with_help("list the skills it runs: `plan first_skill, second_skill`"),
                );
            }
            let mut steps = Vec::with_capacity(plan.len());
            let mut spans = Vec::with_capacity(plan.len());
            let mut complete = true;
            for step in plan {
                match self.skill_ref(f, step, f, "not a declared skill") {
                    Some(id) => {
                        steps.push(id);
                        spans.push(step.span);
                    }
                    None => complete = false,
                }
            }
            // A plan with an undefined step derives nothing trustworthy
            // (already an error): state nothing, so nothing is compared.
            let stated_pre = match pre {
                Some(Precondition::Known(d)) if s.pre().is_some() && complete => Some(d),
                _ => None,
            };
            let (stated_effect, stated_effect_spans) = match effect {
                Some((e, sp)) if complete => (Some(e), sp),
                _ => (None, Vec::new()),
            };
            return Some(Body::Composite(Composite {
                plan: steps,
                plan_spans: spans,
                stated_pre,
                stated_pre_span: pre_clause_span,
                stated_effect,
                stated_effect_spans,
                derived: None,
            }));
        }
        if self.input.skills_library[f.0 as usize] {
            self.diags.push(
                Diagnostic::error(
                    codes::LIBRARY_ITEM,
                    f,
                    s.name.span,
                    format!("`{name}` is a primitive skill, and a `--skills` library cannot add primitives"),
                )
                .with_label("no `plan`: a primitive")
                .with_help("a library adds composite skills (with `plan`); primitives belong in the domain file"),
            );
        }
        if let Some(Pre::Unknown(sp)) = s.pre() {
            self.unknown.push(UnknownCondition {
                skill: name.clone(),
                file: f,
                span: *sp,
            });
        }
        let effect = match effect {
            Some((e, _)) => e,
            None => {
                if !broken {
                    self.diags.push(
                        Diagnostic::error(
                            codes::MISSING_EFFECT,
                            f,
                            s.name.span,
                            format!("primitive skill `{name}` has no effect"),
                        )
                        .with_label("no `effect` and no `plan`")
                        .with_help("add `effect LITERALS` (what the skill sets, e.g. `effect stick`), or a `plan` to make it a composite"),
                    );
                }
                Vec::new()
            }
        };
        Some(Body::Primitive(Primitive {
            pre: pre.unwrap_or(Precondition::Known(Dnf::always())),
            effect,
            fail: fail.unwrap_or(0.0),
            belief: None,
        }))
    }

    pub(super) fn beliefs(&mut self, f: FileId) {
        let Some(info) = self.input.loader.info(f) else {
            return;
        };
        let mut seen: HashMap<SkillId, Span> = HashMap::new();
        for e in &info.uses {
            let ItemKind::Use(u) = &info.ast.items[e.item].kind else {
                continue;
            };
            let Some(t) = e.target else { continue };
            for b in &u.beliefs {
                let bspan = self.trim(f, b.span);
                let Some(id) = self.skill_ref(f, &b.skill, t, "not a skill of the used file")
                else {
                    continue;
                };
                let whose = format!("the belief about `{}`", b.skill.name);
                let dnf = self.condition(f, &b.pre, &whose);
                let skill = &self.model.skills[id];
                let (sfile, sspan) = (skill.file, skill.span);
                if !matches!(skill.body, Body::Primitive(_)) {
                    self.diags.push(
                        Diagnostic::error(
                            codes::BELIEF_NOT_PRIMITIVE,
                            f,
                            b.skill.span,
                            format!("`{}` is a composite skill; beliefs are about primitives", b.skill.name),
                        )
                        .with_label("a composite")
                        .with_secondary(sfile, sspan, "declared here with a `plan`")
                        .with_help("a composite's condition is derived from its plan; state beliefs about the primitives it uses"),
                    );
                    continue;
                }
                if let Some(&prev) = seen.get(&id) {
                    self.diags.push(
                        Diagnostic::error(
                            codes::DUPLICATE_BELIEF,
                            f,
                            bspan,
                            format!("two beliefs about `{}`", b.skill.name),
                        )
                        .with_label("second belief")
                        .with_secondary(f, prev, "first belief")
                        .with_help("keep one `pre` per skill in a `use` block"),
                    );
                    continue;
                }
                seen.insert(id, bspan);
                if let (Some(d), Body::Primitive(p)) = (dnf, &mut self.model.skills[id].body) {
                    p.belief = Some(d);
                }
            }
        }
    }

    pub(super) fn domain_items(&mut self) {
        let mut noise = None;
        let mut start = None;
        let mut curriculum = None;
        let mut goal = None;
        for &f in &self.input.domain_files {
            for it in self.items(f) {
                match &it.kind {
                    ItemKind::Domain(d) => self.model.name = d.name.clone(),
                    ItemKind::Noise(p) => noise = Some((f, p)),
                    ItemKind::Start(l) => start = Some((f, l)),
                    ItemKind::Curriculum(c) => curriculum = Some((f, c)),
                    ItemKind::Goal(g) => goal = Some((f, g)),
                    _ => {}
                }
            }
        }
        if let Some((f, p)) = noise {
            self.model.noise = self.probability(f, p, "noise flip");
        }
        if let Some((f, l)) = start {
            self.model.start = self.literals(f, l, "`start`").0;
        }
        if let Some((f, c)) = curriculum {
            for g in c {
                let d = self.goal(f, g);
                self.model.curriculum.push(d);
            }
        }
        if let Some((f, g)) = goal {
            self.model.goal = Some(self.goal(f, g));
        }
    }

    pub(super) fn goal(&mut self, f: FileId, g: &ast::Goal) -> GoalDef {
        let (lits, spans) = self.literals(f, &g.literals, "one goal");
        GoalDef {
            lits,
            file: f,
            span: g.span,
            lit_spans: spans.into_iter().map(|(_, s)| s).collect(),
        }
    }
}
