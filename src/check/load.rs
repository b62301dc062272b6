//! Reading a file and everything it `use`s: bytes → text → AST, the `use`
//! graph, and the diagnostics of that stage (unreadable files, not UTF-8,
//! syntax errors, `use` cycles, `use` paths that leave the project).
//!
//! What it must never do: read a file twice, follow a `use` cycle forever,
//! recurse along a `use` chain (a chain of 8,000 files is walked with a
//! stack of its own), read a file a `use` names outside the project root
//! (unless [`LoadOptions::allow_outside_root`]) or that is not a `.hpd`
//! file, read anything but a regular file of at most
//! [`LoadOptions::max_file_bytes`], or panic on a path (missing, a folder,
//! not UTF-8).

use super::diagnostic::{codes, Diagnostic, Diagnostics};
use super::source::{human_bytes, FileId, ReadError, SourceMap};
use crate::syntax::ast::{self, Ident, ItemKind, Span};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// A folder holding a file of this name is a project root: `use` paths of
/// the files below it may name any file below it (docs/language.md).
pub const ROOT_MARKER: &str = "hpdc.toml";

/// The default cap on the size of a file read: far above any domain a
/// person writes (a 100,000-skill domain is a few megabytes), far below
/// what `use "/dev/zero"` would allocate.
pub const MAX_FILE_BYTES: u64 = 64 << 20;

/// How files are found and read. The default is the safe behaviour: a
/// `use` stays inside the project root found from each file named on the
/// command line, and only regular files up to [`MAX_FILE_BYTES`] are read.
/// Every command that loads files takes one (`hpdc check --root DIR
/// --allow-outside-root`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LoadOptions {
    /// The project root. `None`: for each file named on the command line,
    /// the nearest folder at or above its own that holds [`ROOT_MARKER`],
    /// else the current directory when the file is below it, else the
    /// file's own folder ([`project_root`]).
    pub root: Option<PathBuf>,
    /// Let `use` name files outside the project root.
    pub allow_outside_root: bool,
    /// Files larger than this are not read (`hpd::unreadable`,
    /// `hpd::use_unreadable` say the limit).
    pub max_file_bytes: u64,
    /// Texts read instead of the files at these paths: an editor's unsaved
    /// buffers (`hpdc lsp`). Empty for the command line.
    pub overlay: Overlay,
}

/// Unsaved texts by path, which the loader reads before the disk: the
/// language server's open buffers, so that a buffer and every file it
/// `use`s go through this same loader whether saved or not. Keys are
/// absolute paths (canonical where the file exists).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Overlay(pub std::sync::Arc<std::collections::BTreeMap<PathBuf, std::sync::Arc<str>>>);

impl Overlay {
    /// The unsaved text for `path`, if the editor has one: looked up by
    /// canonical path, else (a buffer not yet saved) by the path itself.
    pub fn get(&self, path: &Path) -> Option<std::sync::Arc<str>> {
        if self.0.is_empty() {
            return None;
        }
        let canon = std::fs::canonicalize(path).ok();
        canon
            .as_deref()
            .and_then(|c| self.0.get(c))
            .or_else(|| self.0.get(path))
            .cloned()
    }
}

impl Default for LoadOptions {
    fn default() -> LoadOptions {
        LoadOptions {
            root: None,
            allow_outside_root: false,
            max_file_bytes: MAX_FILE_BYTES,
            overlay: Overlay::default(),
        }
    }
}

/// The project root of a file named on the command line: the nearest
/// folder at or above its own with a [`ROOT_MARKER`], else the current
/// directory when the file is below it, else the file's folder.
/// Canonical (symbolic links resolved), or `None` when the folder does not
/// exist.
///
/// Why the current directory: `hpdc run domains/d.hpd --export libs/l.hpd`
/// writes `use "../domains/d.hpd"`, and `hpdc check libs/l.hpd` from the
/// same folder must read it back without flags or a marker file; the
/// person running hpdc chose that folder, so files below it are theirs.
pub fn project_root(file: &Path) -> Option<PathBuf> {
    project_root_from(file, std::env::current_dir().ok().as_deref())
}

fn project_root_from(file: &Path, cwd: Option<&Path>) -> Option<PathBuf> {
    let canon = std::fs::canonicalize(file).ok()?;
    let folder = canon.parent()?.to_path_buf();
    let mut at = Some(folder.as_path());
    while let Some(dir) = at {
        if dir.join(ROOT_MARKER).is_file() {
            return Some(dir.to_path_buf());
        }
        at = dir.parent();
    }
    let cwd = cwd.and_then(|c| std::fs::canonicalize(c).ok());
    match cwd {
        // Not the filesystem's root: run from `/`, every file is below it
        // and the rule would allow any `use`.
        Some(c) if c.parent().is_some() && folder.starts_with(&c) => Some(c),
        _ => Some(folder),
    }
}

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
    options: LoadOptions,
    /// Canonical paths of the files named on the command line: a `use` of
    /// one of them is never outside the root (a library's `use` of its
    /// domain, given too).
    named: BTreeSet<PathBuf>,
    /// The root of the tree being loaded (canonical); `None` while loading
    /// text that is not a file, whose `use`s are relative to the current
    /// folder and bounded by it.
    root: Option<PathBuf>,
}

/// One file on the walk's stack: its edges and the next one to follow.
struct Frame {
    id: FileId,
    edges: Vec<UseEdge>,
    next: usize,
}

impl Loader {
    pub fn new(options: &LoadOptions) -> Loader {
        Loader {
            options: options.clone(),
            ..Loader::default()
        }
    }

    /// Note files named on the command line before loading any tree, so
    /// that one tree's `use` of another's file is not outside the root.
    pub fn name_files(&mut self, paths: &[PathBuf]) {
        for p in paths {
            if let Ok(c) = std::fs::canonicalize(p) {
                self.named.insert(c);
            }
        }
    }

    fn root_for(&self, file: &Path) -> Option<PathBuf> {
        match &self.options.root {
            Some(r) => std::fs::canonicalize(r).ok().or_else(|| Some(r.clone())),
            None => project_root(file),
        }
    }

    pub fn info(&self, id: FileId) -> Option<&FileInfo> {
        self.files.get(id.0 as usize).and_then(Option::as_ref)
    }

    /// Read `path` (a file named on the command line) and every file it
    /// uses. Returns its id and the files of its tree in `use` order
    /// (used files before their users, the root last).
    pub fn load_tree(&mut self, path: &Path) -> (FileId, Vec<FileId>) {
        if let Ok(c) = std::fs::canonicalize(path) {
            self.named.insert(c);
        }
        self.root = self.root_for(path);
        let (id, err) = self.open(path);
        if let Some(e) = err {
            let d = read_failure(&self.sources, id, path, &e);
            self.diagnostics.push(d);
        }
        let order = self.walk(id);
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
        self.root = match &self.options.root {
            Some(r) => std::fs::canonicalize(r).ok(),
            None => std::env::current_dir()
                .ok()
                .and_then(|d| std::fs::canonicalize(d).ok()),
        };
        let order = self.walk(id);
        (id, order)
    }

    /// Open a file, parsing it the first time. Returns its id and, the
    /// first time only, why it could not be read.
    fn open(&mut self, path: &Path) -> (FileId, Option<ReadError>) {
        let (id, result) = match self.options.overlay.get(path) {
            Some(text) => self.sources.load_unsaved(path, text),
            None => self.sources.load(path, self.options.max_file_bytes),
        };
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

    /// Depth-first over `use` edges from `root`, on a stack of its own
    /// (a chain of thousands of files must not exhaust the thread's).
    /// Returns the files in `use` order: used files before their users.
    fn walk(&mut self, root: FileId) -> Vec<FileId> {
        // 0 unseen, 1 on the stack, 2 done.
        let mut state = vec![0u8; self.files.len()];
        let mut order = Vec::new();
        let edges = self.resolve_uses(root);
        let mut stack = vec![Frame {
            id: root,
            edges,
            next: 0,
        }];
        grow(&mut state, root.0 as usize)[root.0 as usize] = 1;
        while let Some(top) = stack.last_mut() {
            let Some(e) = top.edges.get(top.next).cloned() else {
                let id = top.id;
                stack.pop();
                state[id.0 as usize] = 2;
                order.push(id);
                continue;
            };
            top.next += 1;
            let from = top.id;
            let Some(t) = e.target else { continue };
            let ti = t.0 as usize;
            match grow(&mut state, ti)[ti] {
                0 => {
                    state[ti] = 1;
                    let edges = self.resolve_uses(t);
                    stack.push(Frame {
                        id: t,
                        edges,
                        next: 0,
                    });
                }
                1 => {
                    // The chain of `use`s that led here: each frame below
                    // the top entered the next one through its last edge.
                    let chain: Vec<(FileId, Span)> = stack[..stack.len() - 1]
                        .iter()
                        .map(|f| (f.id, f.edges[f.next - 1].span))
                        .collect();
                    let d = self.use_cycle(from, e.span, t, &chain);
                    self.diagnostics.push(d);
                }
                _ => {}
            }
        }
        order
    }

    /// Whether a `use` may read `path`: it lies inside the project root,
    /// or is a file named on the command line, or the options allow it.
    fn inside_root(&self, path: &Path) -> bool {
        if self.options.allow_outside_root {
            return true;
        }
        let Ok(canon) = std::fs::canonicalize(path) else {
            // Not there: reading it fails with the reason, leaking nothing.
            return true;
        };
        self.named.contains(&canon) || self.root.as_ref().is_some_and(|r| canon.starts_with(r))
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
            if let Some(d) = self.refuse_use(id, &path, span) {
                self.diagnostics.push(d);
                edges.push(UseEdge {
                    item,
                    span,
                    target: None,
                });
                continue;
            }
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
                    let help = match e {
                        ReadError::TooLarge { limit } => format!(
                            "files over {} are not read; a domain is far smaller",
                            human_bytes(limit)
                        ),
                        ReadError::NotRegular => {
                            "`use` reads .hpd files, not devices or pipes".to_string()
                        }
                        _ => format!(
                            "a `use` path is relative to the folder of the file that uses it (`{user}`)"
                        ),
                    };
                    let d = Diagnostic::error(
                        codes::USE_UNREADABLE,
                        id,
                        span,
                        format!("cannot read `{}`: {e}", path.display()),
                    )
                    .with_label("this `use`")
                    .with_help(help);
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

    /// Why a `use` of `path` must not be read, if it must not: it leaves
    /// the project root, or names something that is not a `.hpd` file
    /// (whose content a syntax error would quote). Directories and missing
    /// files are left to the read, which says so.
    fn refuse_use(&self, user: FileId, path: &Path, span: Span) -> Option<Diagnostic> {
        if !self.inside_root(path) {
            let root = self.root.as_ref().map_or_else(
                || "the current folder".to_string(),
                |r| format!("`{}`", r.display()),
            );
            return Some(
                Diagnostic::error(
                    codes::USE_OUTSIDE_ROOT,
                    user,
                    span,
                    format!(
                        "`use` of `{}` leaves the project root {root}",
                        path.display()
                    ),
                )
                .with_label("outside the project")
                .with_help(format!(
                    "`use` may name files below the project root: the folder of the file checked, or the nearest folder above it with an `{ROOT_MARKER}`; widen it with `--root DIR`, or allow this with `--allow-outside-root`"
                )),
            );
        }
        let canon = std::fs::canonicalize(path).ok();
        let is_hpd = |p: &Path| p.extension().is_some_and(|x| x == "hpd");
        let regular_file = canon.as_ref().is_some_and(|c| c.is_file());
        if regular_file && !(is_hpd(path) && canon.as_deref().is_some_and(is_hpd)) {
            return Some(
                Diagnostic::error(
                    codes::USE_NOT_HPD,
                    user,
                    span,
                    format!("`use` of `{}`, which is not a `.hpd` file", path.display()),
                )
                .with_label("not a .hpd file")
                .with_help("`use` reads .hpd source files only (a link must lead to one); the file was not read"),
            );
        }
        None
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

/// The diagnostic for a file named on the command line that could not be
/// read (`id` is its entry in `sources`, holding the lossy text of a file
/// that is not UTF-8): the loader's and `hpdc fmt`'s.
pub fn read_failure(sources: &SourceMap, id: FileId, path: &Path, e: &ReadError) -> Diagnostic {
    match e {
        ReadError::NotUtf8 { offset, .. } => not_utf8(id, sources, *offset, e),
        ReadError::TooLarge { limit } => Diagnostic::error(
            codes::UNREADABLE,
            id,
            Span::DUMMY,
            format!("cannot read `{}`: {e}", path.display()),
        )
        .with_help(format!(
            "files over {} are not read; a domain is far smaller",
            human_bytes(*limit)
        )),
        ReadError::Directory | ReadError::NotRegular => Diagnostic::error(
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

/// `v`, long enough to index `i`.
fn grow(v: &mut Vec<u8>, i: usize) -> &mut Vec<u8> {
    if v.len() <= i {
        v.resize(i + 1, 0);
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_root_is_the_nearest_marked_folder_else_the_files() {
        let base = std::env::temp_dir().join(format!("hpdc-root-{}", std::process::id()));
        let deep = base.join("a").join("b");
        std::fs::create_dir_all(&deep).unwrap();
        let file = deep.join("f.hpd");
        std::fs::write(&file, "domain d\n").unwrap();
        let base = std::fs::canonicalize(&base).unwrap();
        let deep = std::fs::canonicalize(&deep).unwrap();
        // Without a marker here, the root is the file's folder, unless a
        // folder above the temporary one is marked.
        let above = base
            .ancestors()
            .skip(1)
            .find(|d| d.join(ROOT_MARKER).is_file())
            .map(Path::to_path_buf);
        assert_eq!(
            project_root_from(&file, None),
            Some(above.clone().unwrap_or(deep.clone()))
        );
        // Unmarked, a file below the current directory has it as its root
        // (an exported library's `use "../domain.hpd"` stays readable).
        assert_eq!(
            project_root_from(&file, Some(&base)),
            Some(above.clone().unwrap_or(base.clone()))
        );
        // Run from the filesystem's root, that is not the project's.
        assert_eq!(
            project_root_from(&file, Some(Path::new("/"))),
            Some(above.clone().unwrap_or(deep.clone()))
        );
        assert_eq!(
            project_root_from(&file, Some(&base.join("elsewhere"))),
            Some(above.unwrap_or(deep.clone()))
        );
        std::fs::write(base.join(ROOT_MARKER), "").unwrap();
        assert_eq!(project_root_from(&file, None), Some(base.clone()));
        std::fs::write(base.join("a").join(ROOT_MARKER), "").unwrap();
        assert_eq!(project_root_from(&file, Some(&base)), Some(base.join("a")));
        let _ = std::fs::remove_dir_all(&base);
    }
}
