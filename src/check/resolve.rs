//! Name resolution and every check, over the files of one domain (merged
//! in `use` order, then `--skills` libraries), building the [`Model`].
//!
//! What it must never do: report an error that only follows from another
//! one (a name undefined because its `state` item did not parse, a goal
//! unreachable because a skill was dropped), or take more than linear time
//! (names are looked up in hash maps; nothing printed depends on their
//! order).

use super::derive;
use super::diagnostic::{codes, Diagnostic, Diagnostics};
use super::dnf::{to_dnf, DnfError, MAX_CUBES, MAX_DEPTH};
use super::load::Loader;
use super::model::{
    normalise, Body, Composite, Dnf, GoalDef, Lit, Model, Precondition, Primitive, SkillDef,
    SkillId, VarDecl, VarId,
};
use super::reach;
use super::source::FileId;
use super::suggest::closest;
use crate::ir::hash::FastMap;
use crate::syntax::ast::{self, ClauseKind, Cond, Ident, ItemKind, Literal, Pre, Span};
use std::collections::HashMap;

/// Names come from the user's own file, so hash flooding is not a concern
/// (see `ir::hash`).
type NameMap<'a, V> = FastMap<&'a str, V>;

/// What to resolve: the files in merge order and how they relate.
pub struct Input<'a> {
    pub loader: &'a Loader,
    /// Merge order: the domain's files (used before users), then each
    /// library's own files.
    pub files: Vec<FileId>,
    /// Per file id: a `--skills` library file (composites only).
    pub skills_library: Vec<bool>,
    /// Per file id: the file ids whose declarations it sees (itself and
    /// what it uses, transitively). Empty for files not merged.
    pub visible: Vec<Vec<bool>>,
    /// Files whose `start`, `noise`, `curriculum` and `goal` count, in
    /// merge order (the last one having an item wins).
    pub domain_files: Vec<FileId>,
}

/// How many "did you mean" searches one run does at most: each scans
/// every declared name, and a file with thousands of typos should not
/// turn the check quadratic.
const MAX_SUGGESTIONS: usize = 200;

struct Resolver<'a> {
    input: &'a Input<'a>,
    diags: Diagnostics,
    model: Model,
    var_index: NameMap<'a, VarId>,
    skill_index: NameMap<'a, SkillId>,
    suggestions_left: usize,
    /// Per file id: a file in scope of it has syntax errors.
    scope_broken: Vec<bool>,
    any_broken: bool,
    /// Every merged file sees every other (one file, or a chain of
    /// uses): visibility checks can be skipped on the hot path.
    all_visible: bool,
}

pub fn resolve(input: &Input<'_>) -> (Model, Diagnostics) {
    let n = input.loader.files.len();
    let broken: Vec<bool> = (0..n)
        .map(|i| {
            input
                .loader
                .info(FileId(i as u32))
                .is_some_and(|f| f.may_hide_declarations())
        })
        .collect();
    let scope_broken: Vec<bool> = (0..n)
        .map(|i| {
            input.visible.get(i).is_some_and(|vis| {
                vis.iter()
                    .enumerate()
                    .any(|(j, &on)| on && broken.get(j).copied().unwrap_or(false))
            })
        })
        .collect();
    let any_broken = input.files.iter().any(|f| broken[f.0 as usize]);
    let all_visible = input.files.iter().all(|a| {
        input.files.iter().all(|b| {
            input
                .visible
                .get(a.0 as usize)
                .and_then(|v| v.get(b.0 as usize))
                .copied()
                .unwrap_or(false)
        })
    });
    // Size the name tables once: rehashing 100,000 names shows in profiles.
    let (mut n_vars, mut n_skills) = (0, 0);
    for &f in &input.files {
        for it in input.loader.info(f).map_or(&[][..], |i| &i.ast.items[..]) {
            match &it.kind {
                ItemKind::State(v) => n_vars += v.len(),
                ItemKind::Skill(_) => n_skills += 1,
                _ => {}
            }
        }
    }
    let mut r = Resolver {
        input,
        diags: Diagnostics::new(),
        model: Model::default(),
        var_index: NameMap::with_capacity_and_hasher(n_vars, Default::default()),
        skill_index: NameMap::with_capacity_and_hasher(n_skills, Default::default()),
        suggestions_left: MAX_SUGGESTIONS,
        scope_broken,
        any_broken,
        all_visible,
    };
    r.run();
    (r.model, r.diags)
}

/// The items of a file that must appear at most once.
fn once_kind(k: &ItemKind) -> Option<&'static str> {
    match k {
        ItemKind::Domain(_) => Some("domain"),
        ItemKind::State(_) => Some("state"),
        ItemKind::Noise(_) => Some("noise"),
        ItemKind::Start(_) => Some("start"),
        ItemKind::Curriculum(_) => Some("curriculum"),
        ItemKind::Goal(_) => Some("goal"),
        ItemKind::Use(_) | ItemKind::Skill(_) => None,
    }
}

fn clause_name(k: &ClauseKind) -> &'static str {
    match k {
        ClauseKind::Pre(_) => "pre",
        ClauseKind::Effect(_) => "effect",
        ClauseKind::Fail(_) => "fail",
        ClauseKind::Plan(_) => "plan",
    }
}

impl<'a> Resolver<'a> {
    fn items(&self, f: FileId) -> &'a [ast::Item] {
        match self.input.loader.info(f) {
            Some(i) if i.readable => &i.ast.items,
            _ => &[],
        }
    }

    /// A span without the whitespace (and comments' newlines) the parser
    /// may include at its end, so labels underline only the text.
    fn trim(&self, f: FileId, span: Span) -> Span {
        let text = &self.input.loader.sources.get(f).text;
        let end = span.end.min(text.len());
        let start = span.start.min(end);
        match text.get(start..end) {
            Some(t) => Span::new(start, start + t.trim_end().len()),
            None => span,
        }
    }

    fn file_name(&self, f: FileId) -> &'a str {
        &self.input.loader.sources.get(f).name
    }

    fn sees(&self, from: FileId, decl: FileId) -> bool {
        self.input
            .visible
            .get(from.0 as usize)
            .and_then(|v| v.get(decl.0 as usize))
            .copied()
            .unwrap_or(false)
    }

    fn run(&mut self) {
        let files = self.input.files.clone();
        for &f in &files {
            self.file_structure(f);
        }
        self.domain_names(&files);
        for &f in &files {
            self.declare_vars(f);
        }
        let mut decls: Vec<(FileId, &'a ast::SkillDecl, Option<SkillId>)> = Vec::new();
        for &f in &files {
            for it in self.items(f) {
                if let ItemKind::Skill(s) = &it.kind {
                    let id = self.declare_skill(f, s);
                    decls.push((f, s, id));
                }
            }
        }
        // Bodies after every name is declared: a plan may name a skill
        // written further down.
        let mut bodies: Vec<(SkillId, Body)> = Vec::new();
        for (f, s, id) in decls {
            let body = self.skill_body(f, s);
            if let (Some(id), Some(body)) = (id, body) {
                bodies.push((id, body));
            }
        }
        for (id, body) in bodies {
            self.model.skills[id].body = body;
        }
        for &f in &files {
            self.beliefs(f);
        }
        self.domain_items();
        let (topo, cycles) = derive::order(&self.model);
        self.model.topo = topo;
        for c in cycles {
            self.plan_cycle(&c);
        }
        derive::derive_all(&mut self.model);
        self.composite_mismatches();
        if !self.any_broken {
            self.reachability();
        }
        if !self.any_broken && !self.diags.has_errors() {
            self.warnings();
        }
    }

    // ---------------------------------------------------------------- files

    fn file_structure(&mut self, f: FileId) {
        let Some(info) = self.input.loader.info(f) else {
            return;
        };
        if !info.readable {
            return;
        }
        let items = &info.ast.items;
        let broken = info.is_broken();
        let mut first: HashMap<&'static str, Span> = HashMap::new();
        for it in items {
            let span = self.trim(f, it.span);
            if let Some(kind) = once_kind(&it.kind) {
                if let Some(&prev) = first.get(kind) {
                    self.diags.push(
                        Diagnostic::error(
                            codes::DUPLICATE_ITEM,
                            f,
                            span,
                            format!("`{kind}` appears twice in this file"),
                        )
                        .with_label("second `".to_string() + kind + "`")
                        .with_secondary(f, prev, "first here")
                        .with_help(format!(
                            "a file has at most one `{kind}` item; merge the two or remove one"
                        )),
                    );
                } else {
                    first.insert(kind, span);
                }
                if self.input.skills_library[f.0 as usize] && kind != "domain" {
                    self.diags.push(
                        Diagnostic::error(
                            codes::LIBRARY_ITEM,
                            f,
                            span,
                            format!("a `--skills` library cannot have `{kind}`"),
                        )
                        .with_label("not allowed in a skill library")
                        .with_help(
                            "a library given with `--skills` adds composite skills (and beliefs in `use` blocks) to its domain; move this item into the domain file",
                        ),
                    );
                }
            }
        }
        match items
            .iter()
            .position(|i| matches!(i.kind, ItemKind::Domain(_)))
        {
            None if !broken => {
                let span = items
                    .first()
                    .map(|i| Span::new(i.span.start, i.span.start))
                    .unwrap_or(Span::DUMMY);
                self.diags.push(
                    Diagnostic::error(
                        codes::MISSING_DOMAIN,
                        f,
                        span,
                        format!("`{}` has no `domain` item", self.file_name(f)),
                    )
                    .with_help("start the file with `domain NAME`"),
                );
            }
            Some(i) if i > 0 => {
                self.diags.push(
                    Diagnostic::error(
                        codes::DOMAIN_NOT_FIRST,
                        f,
                        self.trim(f, items[i].span),
                        "`domain` must be the first item",
                    )
                    .with_label("declared here")
                    .with_secondary(f, self.trim(f, items[0].span), "this comes before it")
                    .with_help(
                        "move `domain NAME` to the top of the file (comments may come before it)",
                    ),
                );
            }
            _ => {}
        }
    }

    /// `use`d files must be of the same domain.
    fn domain_names(&mut self, files: &[FileId]) {
        for &f in files {
            let Some(info) = self.input.loader.info(f) else {
                continue;
            };
            let Some(mine) = info.domain() else { continue };
            for e in &info.uses {
                let Some(t) = e.target else { continue };
                let Some(theirs) = self.input.loader.info(t).and_then(|i| i.domain()) else {
                    continue;
                };
                if theirs.name != mine.name {
                    self.diags.push(
                        Diagnostic::error(
                            codes::USE_OTHER_DOMAIN,
                            f,
                            e.span,
                            format!(
                                "`{}` is domain `{}`, not `{}`",
                                self.file_name(t),
                                theirs.name,
                                mine.name
                            ),
                        )
                        .with_label(format!("a file of domain `{}`", theirs.name))
                        .with_secondary(t, theirs.span, "declared here")
                        .with_secondary(f, mine.span, "this file's domain")
                        .with_help(format!(
                            "a file may only use files of its own domain (`{}`)",
                            mine.name
                        )),
                    );
                }
            }
        }
    }

    // --------------------------------------------------------- declarations

    fn declare_vars(&mut self, f: FileId) {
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

    fn declare_skill(&mut self, f: FileId, s: &'a ast::SkillDecl) -> Option<SkillId> {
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
        });
        Some(id)
    }

    // ---------------------------------------------------------------- names

    /// Whether one more "did you mean" search is allowed.
    fn take_suggestion(&mut self) -> bool {
        if self.suggestions_left == 0 {
            return false;
        }
        self.suggestions_left -= 1;
        true
    }

    fn var(&mut self, f: FileId, id: &Ident) -> Option<VarId> {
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
        if self.scope_broken[f.0 as usize] {
            return None;
        }
        let suggestion = self.take_suggestion().then(|| {
            closest(
                &id.name,
                self.model
                    .vars
                    .iter()
                    .filter(|v| self.sees(f, v.file))
                    .map(|v| v.name.as_str()),
            )
            .map(str::to_string)
        });
        let help = match suggestion.flatten() {
            Some(s) => format!("did you mean `{s}`?"),
            None => format!("declare it: `state {{ {} }}`", id.name),
        };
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

    fn skill_ref(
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
        if self.scope_broken[f.0 as usize] {
            return None;
        }
        let suggestion = self.take_suggestion().then(|| {
            closest(
                &id.name,
                self.model
                    .skills
                    .iter()
                    .filter(|s| self.sees(scope_of, s.file))
                    .map(|s| s.name.as_str()),
            )
            .map(str::to_string)
        });
        let help = match suggestion.flatten() {
            Some(s) => format!("did you mean `{s}`?"),
            None => format!("declare it: `skill {} {{ effect ... }}`", id.name),
        };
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
    fn literals(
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

    fn condition(&mut self, f: FileId, cond: &Cond, whose: &str) -> Option<Dnf> {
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

    fn probability(&mut self, f: FileId, p: &ast::Probability, what: &str) -> f64 {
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

    // --------------------------------------------------------------- skills

    fn skill_body(&mut self, f: FileId, s: &'a ast::SkillDecl) -> Option<Body> {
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

    // -------------------------------------------------------------- beliefs

    fn beliefs(&mut self, f: FileId) {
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

    // --------------------------------------------------------- domain items

    fn domain_items(&mut self) {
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

    fn goal(&mut self, f: FileId, g: &ast::Goal) -> GoalDef {
        let (lits, spans) = self.literals(f, &g.literals, "one goal");
        GoalDef {
            lits,
            file: f,
            span: g.span,
            lit_spans: spans.into_iter().map(|(_, s)| s).collect(),
        }
    }

    // ----------------------------------------------------------- composites

    fn plan_cycle(&mut self, c: &derive::Cycle) {
        let names: Vec<String> = c
            .skills
            .iter()
            .map(|&s| format!("`{}`", self.model.skills[s].name))
            .collect();
        let step_span = |m: &Model, i: usize| -> Option<(FileId, Span)> {
            let s = &m.skills[c.skills[i]];
            match &s.body {
                Body::Composite(k) => k.plan_spans.get(c.steps[i]).map(|&sp| (s.file, sp)),
                Body::Primitive(_) => None,
            }
        };
        let Some((f, span)) = step_span(&self.model, 0) else {
            return;
        };
        let first = &self.model.skills[c.skills[0]].name;
        let mut d = Diagnostic::error(
            codes::PLAN_CYCLE,
            f,
            span,
            format!("the plan of `{first}` uses `{first}` itself: {}", names.join(" → ")),
        )
        .with_label(format!("{} uses {}", names[0], names[1]))
        .with_help("a composite cannot contain itself, even through other composites; remove one of these steps");
        for i in 1..c.steps.len() {
            if let Some((sf, sp)) = step_span(&self.model, i) {
                d = d.with_secondary(sf, sp, format!("{} uses {}", names[i], names[i + 1]));
            }
        }
        self.diags.push(d);
    }

    fn composite_mismatches(&mut self) {
        for id in 0..self.model.skills.len() {
            let s = &self.model.skills[id];
            let Body::Composite(c) = &s.body else {
                continue;
            };
            let Some(derived) = &c.derived else { continue };
            if self.scope_broken[s.file.0 as usize] {
                continue;
            }
            let mut new = Vec::new();
            if let Some(stated) = &c.stated_effect {
                for &(v, val) in stated {
                    let span = c
                        .stated_effect_spans
                        .iter()
                        .find(|&&(sv, _)| sv == v)
                        .map_or(s.span, |&(_, sp)| sp);
                    let got = derived
                        .effect
                        .iter()
                        .find(|&&(dv, _)| dv == v)
                        .map(|&(_, x)| x);
                    if got == Some(val) {
                        continue;
                    }
                    let message = match got {
                        Some(_) => format!(
                            "the plan of `{}` ends with `{}`, but its stated effect says `{}`",
                            s.name,
                            self.model.lit_text((v, !val)),
                            self.model.lit_text((v, val))
                        ),
                        None => format!(
                            "the plan of `{}` does not set `{}`, but its stated effect says so",
                            s.name,
                            self.model.lit_text((v, val))
                        ),
                    };
                    let effect_text = if derived.effect.is_empty() {
                        "nothing".to_string()
                    } else {
                        derived
                            .effect
                            .iter()
                            .map(|&l| self.model.lit_text(l))
                            .collect::<Vec<_>>()
                            .join(", ")
                    };
                    new.push(
                        Diagnostic::error(codes::EFFECT_PLAN_MISMATCH, s.file, span, message)
                            .with_label("stated here")
                            .with_secondary(s.file, s.span, format!("its plan's effect: {effect_text}"))
                            .with_help("change the stated `effect` to what the plan does, or change the plan"),
                    );
                }
            }
            // A plan that cannot run is one mistake: its stated `pre` is
            // not judged as well (`check::derive` owns both checks).
            match derive::cannot_run(&self.model, id) {
                Some(d) => new.push(d),
                None => new.extend(derive::stated_pre_unmet(&self.model, id)),
            }
            self.diags.extend(new);
        }
    }

    // --------------------------------------------------------- reachability

    fn reachability(&mut self) {
        if self.model.curriculum.is_empty() && self.model.goal.is_none() {
            return;
        }
        let r = reach::forward(&self.model);
        let goals: Vec<(GoalDef, &str)> = self
            .model
            .curriculum
            .iter()
            .map(|g| (g.clone(), "curriculum goal"))
            .chain(self.model.goal.iter().map(|g| (g.clone(), "goal")))
            .collect();
        for (g, what) in goals {
            let bad: Vec<usize> = (0..g.lits.len())
                .filter(|&i| !r.reachable(g.lits[i]))
                .collect();
            let Some(&first) = bad.first() else { continue };
            let lit = g.lits[first];
            let ex = reach::explain(&self.model, &r, lit);
            let m = &self.model;
            let mut parts: Vec<String> = ex
                .steps
                .iter()
                .map(|s| {
                    format!(
                        "`{}` needs `{}`, which needs `{}`",
                        m.lit_text(s.lit),
                        m.skills[s.skill].name,
                        m.lit_text(s.needs)
                    )
                })
                .collect();
            let (end, help) = match ex.end {
                reach::End::NoSetter((v, true)) => (
                    format!("no skill sets `{}`", m.vars[v].name),
                    format!(
                        "add a skill whose effect sets `{0}`, or put `{0}` in `start`",
                        m.vars[v].name
                    ),
                ),
                reach::End::NoSetter((v, false)) => (
                    format!("`{}` starts true and no skill clears it", m.vars[v].name),
                    format!(
                        "add a skill with `effect !{0}`, or take `{0}` out of `start`",
                        m.vars[v].name
                    ),
                ),
                reach::End::Circular(l) => (
                    format!("`{}` is only reachable through itself", m.lit_text(l)),
                    format!(
                        "give one skill on this chain a way to run without `{}`, or set it in `start`",
                        m.lit_text(l)
                    ),
                ),
                reach::End::Truncated => (
                    "…".to_string(),
                    "follow the chain: each step needs the next".to_string(),
                ),
            };
            parts.push(end);
            let more = if bad.len() > 1 {
                format!(" (and {} more of its literals)", bad.len() - 1)
            } else {
                String::new()
            };
            let span = g.lit_spans.get(first).copied().unwrap_or(g.span);
            let mut d = Diagnostic::error(
                codes::UNREACHABLE_GOAL,
                g.file,
                span,
                format!(
                    "{what} `{}` cannot be reached from the start state{more}: {}",
                    m.cube_text(&g.lits),
                    parts.join("; ")
                ),
            )
            .with_label("unreachable")
            .with_help(help);
            for s in &ex.steps {
                let sk = &m.skills[s.skill];
                d = d.with_secondary(sk.file, sk.span, format!("needs `{}`", m.lit_text(s.needs)));
            }
            self.diags.push(d);
        }
    }

    // ------------------------------------------------------------- warnings

    fn warnings(&mut self) {
        let m = &self.model;
        let mut out = Vec::new();
        for s in &m.skills {
            let (pre_cubes, effect): (Vec<&[Lit]>, &[Lit]) = match &s.body {
                Body::Primitive(p) => match &p.pre {
                    Precondition::Known(d) => {
                        (d.cubes.iter().map(Vec::as_slice).collect(), &p.effect)
                    }
                    Precondition::Unknown => continue,
                },
                Body::Composite(c) => match &c.derived {
                    Some(d) => (vec![d.pre.as_slice()], &d.effect),
                    None => continue,
                },
            };
            if effect.is_empty() || pre_cubes.is_empty() {
                continue;
            }
            if pre_cubes
                .iter()
                .all(|c| effect.iter().all(|l| c.binary_search(l).is_ok()))
            {
                let e = effect
                    .iter()
                    .map(|&l| m.lit_text(l))
                    .collect::<Vec<_>>()
                    .join(", ");
                out.push(
                    Diagnostic::warning(
                        codes::EFFECT_ALWAYS_HOLDS,
                        s.file,
                        s.span,
                        format!("`{}` never changes anything: its effect already holds wherever its precondition holds", s.name),
                    )
                    .with_label(format!("needs and sets `{e}`"))
                    .with_help("check the `pre` and the `effect`: a skill usually needs something other than what it achieves"),
                );
            }
        }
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
        let rel = reach::relevant(m);
        let mut in_plan = vec![false; m.skills.len()];
        for s in &m.skills {
            if let Body::Composite(c) = &s.body {
                for &p in &c.plan {
                    in_plan[p] = true;
                }
            }
        }
        for (id, s) in m.skills.iter().enumerate() {
            if !matches!(s.body, Body::Composite(_)) || in_plan[id] {
                continue;
            }
            let is_library = self.input.skills_library[s.file.0 as usize]
                || self
                    .input
                    .loader
                    .info(s.file)
                    .is_some_and(|i| !i.uses.is_empty());
            if is_library {
                continue;
            }
            if s.intended_effect()
                .iter()
                .any(|&l| reach::is_relevant(&rel, l))
            {
                continue;
            }
            out.push(
                Diagnostic::warning(
                    codes::UNUSED_COMPOSITE,
                    s.file,
                    s.span,
                    format!("composite skill `{}` is never used", s.name),
                )
                .with_label("in no plan, and helps no goal")
                .with_help("no plan uses it and its effect helps no curriculum entry or the goal; use it or remove it"),
            );
        }
        self.diags.extend(out);
    }
}
