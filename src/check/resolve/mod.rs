//! Name resolution over the files of one domain (merged in `use` order,
//! then `--skills` libraries), building the [`Model`]; then the rules that
//! judge the resolved model (`check::lints`, one rule per file).
//!
//! The resolver's own checks are the ones name resolution cannot do
//! without: the structure of each file (`files`), declarations and
//! references (`names`), and the bodies of skills, beliefs and the domain's
//! items (`skills`).
//!
//! What it must never do: report an error that only follows from another
//! one (a name undefined because its `state` item did not parse, a goal
//! unreachable because a skill was dropped), or take more than linear time
//! (names are looked up in hash maps; nothing printed depends on their
//! order).

mod files;
mod names;
mod skills;

use super::derive;
use super::diagnostic::Diagnostics;
use super::lints;
use super::load::Loader;
use super::model::{Body, Model, SkillId, VarId};
use super::source::FileId;
use super::{FileSet, UnknownCondition};
use crate::ir::hash::FastMap;
use crate::syntax::ast::{self, ClauseKind, ItemKind, Span};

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
    pub visible: Vec<FileSet>,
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
    suggestions_left: std::cell::Cell<usize>,
    /// Per file id: a file in scope of it has syntax errors.
    scope_broken: Vec<bool>,
    any_broken: bool,
    /// Every merged file sees every other (one file, or a chain of
    /// uses): visibility checks can be skipped on the hot path.
    all_visible: bool,
    /// Primitives with `pre ?`, in source order.
    unknown: Vec<UnknownCondition>,
}

/// What resolving gives: the model, every diagnostic, and where the
/// `pre ?` of each primitive is (for [`super::needs_env`]).
pub struct Resolved {
    pub model: Model,
    pub diagnostics: Diagnostics,
    pub unknown: Vec<UnknownCondition>,
}

pub fn resolve(input: &Input<'_>) -> Resolved {
    let n = input.loader.files.len();
    let broken: Vec<bool> = (0..n)
        .map(|i| {
            input
                .loader
                .info(FileId(i as u32))
                .is_some_and(|f| f.may_hide_declarations())
        })
        .collect();
    let broken_set = FileSet::from_flags(&broken);
    let scope_broken: Vec<bool> = (0..n)
        .map(|i| {
            input
                .visible
                .get(i)
                .is_some_and(|vis| vis.intersects(&broken_set))
        })
        .collect();
    let any_broken = input.files.iter().any(|f| broken[f.0 as usize]);
    let mut merged = FileSet::with_capacity(n);
    for f in &input.files {
        merged.insert(f.0 as usize);
    }
    let all_visible = input.files.iter().all(|a| {
        input
            .visible
            .get(a.0 as usize)
            .is_some_and(|v| v.contains_all(&merged))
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
        suggestions_left: std::cell::Cell::new(MAX_SUGGESTIONS),
        scope_broken,
        any_broken,
        all_visible,
        unknown: Vec::new(),
    };
    r.run();
    Resolved {
        model: r.model,
        diagnostics: r.diags,
        unknown: r.unknown,
    }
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
            .is_some_and(|v| v.contains(decl.0 as usize))
    }

    fn lint_context(&self) -> lints::Context<'_> {
        lints::Context {
            model: &self.model,
            loader: self.input.loader,
            skills_library: &self.input.skills_library,
            scope_broken: &self.scope_broken,
        }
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
        let mut bodies: Vec<(SkillId, Body, usize)> = Vec::new();
        for (f, s, id) in decls {
            let errors = self.diags.error_count();
            let body = self.skill_body(f, s);
            let errors = self.diags.error_count() - errors;
            if let (Some(id), Some(body)) = (id, body) {
                bodies.push((id, body, errors));
            }
        }
        for (id, body, errors) in bodies {
            self.model.skills[id].body = body;
            self.model.skills[id].body_errors = errors;
        }
        for &f in &files {
            self.beliefs(f);
        }
        self.domain_items();
        let (topo, cycles) = derive::order(&self.model);
        self.model.topo = topo;
        let mut found = lints::plan_cycle::check(&self.lint_context(), &cycles);
        self.diags.extend(found.drain(..));
        derive::derive_all(&mut self.model);
        let cx = self.lint_context();
        // Rules that judge the resolved model; each stays quiet about what
        // follows from an error already reported (a broken file, an error
        // of an earlier rule).
        lints::effect_plan_mismatch::check(&cx, &mut found);
        lints::plan_cannot_run::check(&cx, &mut found);
        if !self.any_broken {
            lints::unreachable_goal::check(&cx, &mut found);
        }
        if !self.any_broken && !self.diags.has_errors() && found.is_empty() {
            lints::warnings(&cx, &mut found);
        }
        self.diags.extend(found);
    }
}
