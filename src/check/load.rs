//! Reading a file and everything it `use`s: bytes → text → AST, the `use`
//! graph, and the diagnostics of that stage (unreadable files, not UTF-8,
//! syntax errors, `use` cycles).
//!
//! What it must never do: read a file twice, follow a `use` cycle forever,
//! or panic on a path (missing, a folder, not UTF-8).

use super::diagnostic::{codes, Diagnostic, Diagnostics};
use super::source::{FileId, ReadError, SourceMap};
use crate::syntax::ast::{self, Ident, ItemKind, Span};
use std::path::{Path, PathBuf};

/// One `use` item of a file, and the file it names once read.
#[derive(Debug, Clone)]
pub struct UseEdge {
    /// Index of the `use` item in the file's items.
    pub item: usize,
    /// Span of the quoted path.
    pub span: Span,
    /// `None` when the path could not be read.
    pub target: Option<FileId>,
}

#[derive(Debug, Clone)]
pub struct FileInfo {
    pub ast: ast::File,
    /// False when the file could not be read or decoded: nothing else is
    /// checked in it.
    pub readable: bool,
    /// Spans of the syntax errors, so later checks can stay quiet about
    /// what a broken item might have meant.
    pub syntax_errors: Vec<Span>,
    pub uses: Vec<UseEdge>,
}

impl FileInfo {
    /// The first `domain NAME` item, wherever it is.
    pub fn domain(&self) -> Option<&Ident> {
        self.ast.items.iter().find_map(|i| match &i.kind {
            ItemKind::Domain(d) => Some(d),
            _ => None,
        })
    }

    pub fn is_broken(&self) -> bool {
        !self.syntax_errors.is_empty()
    }

    /// Whether a syntax error may have swallowed a declaration, so that
    /// names it declared would be reported as undefined. An error inside a
    /// parsed item other than `state` (a clause-level error in a skill, a
    /// bad goal) cannot have: the item is there, with its name. Anything
    /// else — an error inside `state`, or text no item took — might have.
    pub fn may_hide_declarations(&self) -> bool {
        self.syntax_errors.iter().any(|e| {
            !self.ast.items.iter().any(|i| {
                !matches!(i.kind, ItemKind::State(_))
                    && e.start >= i.span.start
                    && e.start < i.span.end
            })
        })
    }

    /// Whether a syntax error lies inside `span`.
    pub fn broken_within(&self, span: Span) -> bool {
        self.syntax_errors
            .iter()
            .any(|e| e.start >= span.start && e.start <= span.end)
    }
}

/// Every file read so far, by id, and the diagnostics of reading them.
#[derive(Debug, Default)]
pub struct Loader {
    pub sources: SourceMap,
    pub files: Vec<Option<FileInfo>>,
    pub diagnostics: Diagnostics,
}

impl Loader {
    pub fn new() -> Loader {
        Loader::default()
    }

    pub fn info(&self, id: FileId) -> Option<&FileInfo> {
        self.files.get(id.0 as usize).and_then(Option::as_ref)
    }

    /// Read `path` (a file named on the command line) and every file it
    /// uses. Returns its id and the files of its tree in `use` order
    /// (used files before their users, the root last).
    pub fn load_tree(&mut self, path: &Path) -> (FileId, Vec<FileId>) {
        let (id, err) = self.open(path);
        if let Some(e) = err {
            let d = self.unreadable(id, path, &e);
            self.diagnostics.push(d);
        }
        let mut order = Vec::new();
        let mut state = vec![0u8; self.files.len()];
        let mut stack = Vec::new();
        self.visit(id, &mut stack, &mut state, &mut order);
        (id, order)
    }

    /// Check text that is not a file (an editor buffer, a test): named
    /// `name`; its `use` paths are relative to the current directory.
    pub fn load_text(&mut self, name: &str, text: &str) -> (FileId, Vec<FileId>) {
        let id = self.sources.add_virtual(name, text);
        let idx = id.0 as usize;
        if self.files.len() <= idx {
            self.files.resize(idx + 1, None);
        }
        let (ast, errors) = super::parse::parse(text);
        let syntax_errors = errors.iter().map(|d| d.span).collect();
        for mut d in errors {
            d.file = id;
            for l in &mut d.labels {
                l.file = id;
            }
            self.diagnostics.push(d);
        }
        self.files[idx] = Some(FileInfo {
            ast,
            readable: true,
            syntax_errors,
            uses: Vec::new(),
        });
        let mut order = Vec::new();
        let mut state = vec![0u8; self.files.len()];
        let mut stack = Vec::new();
        self.visit(id, &mut stack, &mut state, &mut order);
        (id, order)
    }

    /// Open a file, parsing it the first time. Returns its id and, the
    /// first time only, why it could not be read.
    fn open(&mut self, path: &Path) -> (FileId, Option<ReadError>) {
        let (id, result) = self.sources.load(path);
        let idx = id.0 as usize;
        if self.files.len() <= idx {
            self.files.resize(idx + 1, None);
        }
        if self.files[idx].is_some() {
            return (id, None);
        }
        let mut error = None;
        let info = match result {
            Ok(()) => {
                let text = self.sources.get(id).text.clone();
                let (ast, errors) = super::parse::parse(&text);
                let syntax_errors = errors.iter().map(|d| d.span).collect();
                for mut d in errors {
                    d.file = id;
                    for l in &mut d.labels {
                        l.file = id;
                    }
                    self.diagnostics.push(d);
                }
                FileInfo {
                    ast,
                    readable: true,
                    syntax_errors,
                    uses: Vec::new(),
                }
            }
            Err(e) => {
                error = Some(e);
                FileInfo {
                    ast: ast::File::default(),
                    readable: false,
                    syntax_errors: Vec::new(),
                    uses: Vec::new(),
                }
            }
        };
        self.files[idx] = Some(info);
        (id, error)
    }

    fn unreadable(&self, id: FileId, path: &Path, e: &ReadError) -> Diagnostic {
        match e {
            ReadError::NotUtf8 { offset, .. } => not_utf8(id, &self.sources, *offset, e),
            ReadError::Directory => Diagnostic::error(
                codes::UNREADABLE,
                id,
                Span::DUMMY,
                format!("cannot read `{}`: {e}", path.display()),
            )
            .with_help("name a .hpd file"),
            ReadError::Io(_) => Diagnostic::error(
                codes::UNREADABLE,
                id,
                Span::DUMMY,
                format!("cannot read `{}`: {e}", path.display()),
            )
            .with_help("check the path and its permissions"),
        }
    }

    /// Depth-first over `use` edges; `state` is 0 unseen, 1 on the stack,
    /// 2 done. `stack` holds (file, span of the `use` that entered it).
    fn visit(
        &mut self,
        id: FileId,
        stack: &mut Vec<(FileId, Span)>,
        state: &mut Vec<u8>,
        order: &mut Vec<FileId>,
    ) {
        let idx = id.0 as usize;
        if state.len() <= idx {
            state.resize(self.files.len().max(idx + 1), 0);
        }
        state[idx] = 1;
        let edges = self.resolve_uses(id);
        for e in &edges {
            let Some(t) = e.target else { continue };
            let ti = t.0 as usize;
            if state.len() <= ti {
                state.resize(self.files.len().max(ti + 1), 0);
            }
            match state[ti] {
                0 => {
                    stack.push((id, e.span));
                    self.visit(t, stack, state, order);
                    stack.pop();
                }
                1 => {
                    let d = self.use_cycle(id, e.span, t, stack);
                    self.diagnostics.push(d);
                }
                _ => {}
            }
        }
        state[idx] = 2;
        order.push(id);
    }

    /// Read the files a file's `use` items name (once per file; later
    /// visits reuse the edges).
    fn resolve_uses(&mut self, id: FileId) -> Vec<UseEdge> {
        let Some(info) = self.info(id) else {
            return Vec::new();
        };
        if !info.uses.is_empty() || !info.readable {
            return info.uses.clone();
        }
        let uses: Vec<(usize, String, Span)> = info
            .ast
            .items
            .iter()
            .enumerate()
            .filter_map(|(i, it)| match &it.kind {
                ItemKind::Use(u) => Some((i, u.path.clone(), u.span)),
                _ => None,
            })
            .collect();
        let base: PathBuf = self
            .sources
            .get(id)
            .path
            .as_ref()
            .and_then(|p| p.parent().map(Path::to_path_buf))
            .unwrap_or_default();
        let mut edges = Vec::new();
        for (item, rel, span) in uses {
            let path = base.join(&rel);
            let (t, err) = self.open(&path);
            let readable = self.info(t).is_some_and(|i| i.readable);
            match err {
                Some(e @ ReadError::NotUtf8 { offset, .. }) => {
                    // Reported in the file itself, where the bad byte is.
                    let d = not_utf8(t, &self.sources, offset, &e);
                    self.diagnostics.push(d);
                }
                Some(e) => {
                    let user = self.sources.get(id).name.clone();
                    let d = Diagnostic::error(
                        codes::USE_UNREADABLE,
                        id,
                        span,
                        format!("cannot read `{}`: {e}", path.display()),
                    )
                    .with_label("this `use`")
                    .with_help(format!(
                        "a `use` path is relative to the folder of the file that uses it (`{user}`)"
                    ));
                    self.diagnostics.push(d);
                }
                None => {}
            }
            edges.push(UseEdge {
                item,
                span,
                target: readable.then_some(t),
            });
        }
        if let Some(Some(info)) = self.files.get_mut(id.0 as usize) {
            info.uses = edges.clone();
        }
        edges
    }

    fn use_cycle(
        &self,
        from: FileId,
        span: Span,
        to: FileId,
        stack: &[(FileId, Span)],
    ) -> Diagnostic {
        // The cycle is the part of the stack from `to` on, then `from`.
        let start = stack.iter().position(|(f, _)| *f == to).unwrap_or(0);
        let mut chain: Vec<String> = stack[start..]
            .iter()
            .map(|(f, _)| self.sources.get(*f).name.clone())
            .collect();
        chain.push(self.sources.get(from).name.clone());
        chain.push(self.sources.get(to).name.clone());
        let mut d = Diagnostic::error(
            codes::USE_CYCLE,
            from,
            span,
            format!("`use` cycle: {}", chain.join(" → ")),
        )
        .with_label("this `use` closes the cycle")
        .with_help("files may not use each other in a circle; move the shared declarations into one file both use");
        for (f, s) in &stack[start..] {
            d = d.with_secondary(*f, *s, "uses");
        }
        d
    }
}

fn not_utf8(id: FileId, sources: &SourceMap, offset: usize, e: &ReadError) -> Diagnostic {
    let f = sources.get(id);
    let byte = match e {
        ReadError::NotUtf8 { byte, .. } => *byte,
        _ => 0,
    };
    // The lossy text equals the file up to the first bad byte, where it
    // holds the three-byte U+FFFD.
    let end = (offset + 3).min(f.text.len());
    Diagnostic::error(
        codes::NOT_UTF8,
        id,
        Span::new(offset, end),
        format!(
            "`{}` is not UTF-8: byte 0x{byte:02X} at offset {offset}",
            f.name
        ),
    )
    .with_label("not UTF-8")
    .with_help("save the file as UTF-8")
}
