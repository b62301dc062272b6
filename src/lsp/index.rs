//! One check of an open buffer, as the features read it: the checker's
//! [`Analysis`] (sources, diagnostics, model, syntax trees), every name
//! written in every file of the domain with its span, and each file's line
//! index.
//!
//! What it is for: hover, definition, references, rename, symbols and
//! semantic tokens all ask "which name is written here, and where else is
//! it written". The answers come from the syntax trees the checker built;
//! what a name *means* (declared where, derived what) comes from the
//! checker's model, never from a second resolver.
//!
//! What it must never do: decide anything the checker decides (an
//! undefined name is indexed as written, and the model says it is
//! undefined), or cost more than linear time in the domain.

use super::position::{Encoding, LineIndex};
use crate::check::{Analysis, FileId};
use crate::syntax::ast::{ClauseKind, Cond, Ident, ItemKind, Literal, Pre, Span};
use std::path::PathBuf;

/// What a name names: names of skills and of variables are separate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Kind {
    Skill,
    Variable,
}

/// One name as written.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Occurrence {
    pub span: Span,
    pub kind: Kind,
    pub name: String,
    /// `skill NAME` or a name in `state { }`.
    pub declaration: bool,
    /// Negated (`!v`): semantic tokens mark it.
    pub negated: bool,
}

/// A buffer's check and its index.
#[derive(Debug)]
pub struct Analyzed {
    pub analysis: Analysis,
    /// By file id: every name written, by span start.
    pub occurrences: Vec<Vec<Occurrence>>,
    pub lines: Vec<LineIndex>,
    /// By file id: the file's path (`None` for text that is not a file).
    pub paths: Vec<Option<PathBuf>>,
}

impl Analyzed {
    pub fn new(analysis: Analysis, encoding: Encoding) -> Analyzed {
        let sources = &analysis.checked.sources;
        let mut occurrences = Vec::with_capacity(sources.len());
        let mut lines = Vec::with_capacity(sources.len());
        let mut paths = Vec::with_capacity(sources.len());
        for id in sources.ids() {
            let f = sources.get(id);
            lines.push(LineIndex::new(&f.text, encoding));
            paths.push(f.path.clone());
            let mut occ = Vec::new();
            if let Some(Some(info)) = analysis.files.get(id.0 as usize) {
                collect(&info.ast.items, &mut occ);
            }
            occ.sort_by_key(|o| o.span.start);
            occurrences.push(occ);
        }
        Analyzed {
            analysis,
            occurrences,
            lines,
            paths,
        }
    }

    /// The `file://` address of a file (`None` for text that is not one).
    pub fn uri(&self, file: FileId) -> Option<lsp_types::Url> {
        let p = self.paths.get(file.0 as usize)?.as_ref()?;
        lsp_types::Url::from_file_path(p).ok()
    }

    pub fn range(&self, file: FileId, span: Span) -> lsp_types::Range {
        let ix = &self.lines[file.0 as usize];
        ix.range(self.text(file), span.start, span.end)
    }

    pub fn location(&self, file: FileId, span: Span) -> Option<lsp_types::Location> {
        Some(lsp_types::Location::new(
            self.uri(file)?,
            self.range(file, span),
        ))
    }

    /// The byte offset of a position in `file`, `None` outside its text.
    pub fn offset(&self, file: FileId, pos: lsp_types::Position) -> Option<usize> {
        self.lines[file.0 as usize].offset(self.text(file), pos)
    }

    pub fn root(&self) -> FileId {
        self.analysis.checked.root
    }

    pub fn text(&self, file: FileId) -> &str {
        &self.analysis.checked.sources.get(file).text
    }

    /// The file read from `path`, if this check read it.
    pub fn file_of(&self, path: &std::path::Path) -> Option<FileId> {
        let canon = std::fs::canonicalize(path).ok();
        self.paths
            .iter()
            .position(|p| {
                p.as_deref().is_some_and(|p| {
                    p == path || canon.is_some() && std::fs::canonicalize(p).ok() == canon
                })
            })
            .map(|i| FileId(i as u32))
    }

    /// The name written at byte `offset` of `file` (its span holds the
    /// offset, or ends at it: a cursor just after a name is on it).
    pub fn at(&self, file: FileId, offset: usize) -> Option<&Occurrence> {
        let occ = self.occurrences.get(file.0 as usize)?;
        let i = occ.partition_point(|o| o.span.start <= offset);
        occ[..i]
            .iter()
            .rev()
            .take(2)
            .find(|o| o.span.start <= offset && offset <= o.span.end)
    }

    /// Every occurrence of the name, in every file, in (file, offset) order.
    pub fn all(&self, kind: Kind, name: &str) -> Vec<(FileId, &Occurrence)> {
        let mut out = Vec::new();
        for (i, occ) in self.occurrences.iter().enumerate() {
            for o in occ {
                if o.kind == kind && o.name == name {
                    out.push((FileId(i as u32), o));
                }
            }
        }
        out
    }

    /// Where the model says the name is declared.
    pub fn declaration(&self, kind: Kind, name: &str) -> Option<(FileId, Span)> {
        let m = &self.analysis.checked.model;
        match kind {
            Kind::Skill => m
                .skills
                .iter()
                .find(|s| s.name == name)
                .map(|s| (s.file, s.span)),
            Kind::Variable => m
                .vars
                .iter()
                .find(|v| v.name == name)
                .map(|v| (v.file, v.span)),
        }
        .or_else(|| {
            // Not in the model (the check had errors before it got there):
            // the first declaration as written.
            self.all(kind, name)
                .into_iter()
                .find(|(_, o)| o.declaration)
                .map(|(f, o)| (f, o.span))
        })
    }
}

fn push(out: &mut Vec<Occurrence>, id: &Ident, kind: Kind, declaration: bool) {
    if id.name.is_empty() {
        return;
    }
    out.push(Occurrence {
        span: id.span,
        kind,
        name: id.name.clone(),
        declaration,
        negated: false,
    });
}

fn literal(out: &mut Vec<Occurrence>, l: &Literal) {
    push(out, &l.var, Kind::Variable, false);
    if let Some(o) = out.last_mut() {
        o.negated = !l.positive;
    }
}

fn cond(out: &mut Vec<Occurrence>, c: &Cond) {
    // An explicit stack: conditions nest up to the parser's limit, and
    // this must not be the one place that recurses on them.
    let mut stack = vec![c];
    while let Some(c) = stack.pop() {
        match c {
            Cond::None(_) => {}
            Cond::Lit(l) => literal(out, l),
            Cond::And(cs, _) | Cond::Or(cs, _) => stack.extend(cs.iter()),
            Cond::Paren(c, _) => stack.push(c),
        }
    }
}

fn collect(items: &[crate::syntax::ast::Item], out: &mut Vec<Occurrence>) {
    for item in items {
        match &item.kind {
            ItemKind::Domain(_) | ItemKind::Noise(_) => {}
            ItemKind::Use(u) => {
                for b in &u.beliefs {
                    push(out, &b.skill, Kind::Skill, false);
                    cond(out, &b.pre);
                }
            }
            ItemKind::State(vars) => {
                for v in vars {
                    push(out, v, Kind::Variable, true);
                }
            }
            ItemKind::Skill(s) => {
                push(out, &s.name, Kind::Skill, true);
                for c in &s.clauses {
                    match &c.kind {
                        ClauseKind::Pre(Pre::Known(c)) => cond(out, c),
                        ClauseKind::Pre(Pre::Unknown(_)) | ClauseKind::Fail(_) => {}
                        ClauseKind::Effect(lits) => lits.iter().for_each(|l| literal(out, l)),
                        ClauseKind::Plan(steps) => {
                            steps.iter().for_each(|s| push(out, s, Kind::Skill, false))
                        }
                    }
                }
            }
            ItemKind::Start(lits) => lits.iter().for_each(|l| literal(out, l)),
            ItemKind::Curriculum(goals) => goals
                .iter()
                .flat_map(|g| &g.literals)
                .for_each(|l| literal(out, l)),
            ItemKind::Goal(g) => g.literals.iter().for_each(|l| literal(out, l)),
        }
    }
}
