//! Stage `check`: read a `.hpd` file and everything it `use`s, resolve
//! names across files, and run every check of the language contract
//! (shared/design/hpd-language.md), reporting each problem as a
//! [`Diagnostic`] with a stable `hpd::...` code, its span, labels and help.
//!
//! The result is a [`Model`]: the resolved domain, sparse, which `lower`
//! turns into the dense IR when there were no errors.
//!
//! Architecture invariant: checking never stops at the first error. A run
//! reports every diagnostic of the file and of the files it uses (syntax
//! errors included), sorted by (file, span start, code), and stays quiet
//! about what only follows from an earlier error. Warnings are computed
//! only when there are no errors.
//!
//! What it must never do: panic or hang on any input (bytes that are not
//! UTF-8, missing files, `use` cycles, 10,000-deep nesting), print in hash
//! order, or take more than linear time in the size of the domain.
//!
//! Entry points: [`check_paths`] for `hpdc check FILE...`; [`check`] for a
//! domain plus `--skills` libraries (what `lower::load` calls).

pub mod derive;
pub mod diagnostic;
pub mod dnf;
pub mod lints;
mod load;
mod merge;
pub mod model;
mod parse;
pub mod reach;
pub mod report;
mod resolve;
pub mod source;
/// The typo finder lives with the parser, which needs it for keywords.
pub use crate::syntax::suggest;

pub use diagnostic::{codes, Diagnostic, Diagnostics, Label, Severity};
pub use load::{
    project_root, read_failure, FileInfo, LoadOptions, Overlay, UseEdge, MAX_FILE_BYTES,
    ROOT_MARKER,
};
pub use merge::FileSet;
pub use model::Model;
pub use report::{emit, MessageFormat};
pub use source::{FileId, ReadError, SourceMap};

use crate::syntax::ast::Span;
use load::Loader;
use std::path::{Path, PathBuf};

/// What checking a domain gives: every file read, every diagnostic
/// (sorted), and the resolved model (meaningful only without errors).
#[derive(Debug)]
pub struct Checked {
    pub sources: SourceMap,
    pub diagnostics: Diagnostics,
    pub model: Model,
    /// The root file's id.
    pub root: FileId,
    /// Every primitive with `pre ?` (see [`needs_env`]).
    pub unknown_conditions: Vec<UnknownCondition>,
}

/// A primitive whose condition is `pre ?`: nobody knows when it
/// succeeds. `check` accepts it; only an environment can run it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UnknownCondition {
    pub skill: String,
    pub file: FileId,
    /// The `?`.
    pub span: Span,
}

/// The errors of a domain that is to be simulated by the built-in
/// simulator (no external environment): one `hpd::unknown_condition_needs_env`
/// per primitive with `pre ?`, at its `?`. `hpdc check` does not call it
/// (`pre ?` is valid source); `run`, `plan` and `bench` do.
pub fn needs_env(unknown: &[UnknownCondition]) -> Diagnostics {
    let mut out = Diagnostics::new();
    for u in unknown {
        out.push(
            Diagnostic::error(
                codes::UNKNOWN_CONDITION_NEEDS_ENV,
                u.file,
                u.span,
                format!(
                    "skill `{}` has `pre ?`: the built-in simulator has no truth for when it succeeds",
                    u.skill
                ),
            )
            .with_label("unknown condition")
            .with_help(
                "run it against an environment that knows (`--env CMD`), or write its precondition (`pre none` if it always succeeds)",
            ),
        );
    }
    out
}

/// Check each file as its own root (`hpdc check FILE...`). Files shared
/// between roots are read once and their diagnostics reported once.
pub fn check_paths(paths: &[PathBuf]) -> (SourceMap, Diagnostics) {
    check_paths_inner(paths, &LoadOptions::default(), false)
}

/// [`check_paths`] with options (`--root`, `--allow-outside-root`).
pub fn check_paths_with(paths: &[PathBuf], options: &LoadOptions) -> (SourceMap, Diagnostics) {
    check_paths_inner(paths, options, false)
}

/// Check source text that is not a file (an editor buffer, a property
/// test), as a root named `name`; `use` paths resolve from the current
/// directory.
pub fn check_text(name: &str, text: &str) -> (SourceMap, Diagnostics) {
    let mut loader = Loader::new(&LoadOptions::default());
    let (root, domain_files) = loader.load_text(name, text);
    let mut all = merge::resolve_root(&loader, root, domain_files, &[]).diagnostics;
    all.extend(std::mem::take(&mut loader.diagnostics));
    all.sort();
    (loader.sources, all)
}

/// [`check_paths`] for a process that exits right after reporting (`hpdc
/// check`): the syntax trees and models are not freed, the operating
/// system takes them back. Freeing a 100,000-skill tree node by node is a
/// sixth of the whole check.
pub fn check_paths_then_exit(paths: &[PathBuf], options: &LoadOptions) -> (SourceMap, Diagnostics) {
    check_paths_inner(paths, options, true)
}

fn check_paths_inner(
    paths: &[PathBuf],
    options: &LoadOptions,
    leak: bool,
) -> (SourceMap, Diagnostics) {
    let mut loader = Loader::new(options);
    loader.name_files(paths);
    let mut all = Diagnostics::new();
    for p in paths {
        let (_, resolved) = check_root(&mut loader, p, &[]);
        all.extend(resolved.diagnostics);
        if leak {
            std::mem::forget(resolved.model);
        }
    }
    all.extend(std::mem::take(&mut loader.diagnostics));
    all.sort();
    if leak {
        std::mem::forget(std::mem::take(&mut loader.files));
    }
    (loader.sources, all)
}

/// Check a domain file together with `--skills` libraries: each library
/// must be of the same domain (its `domain` name, and its `use` of the
/// domain file or of a file with that domain name); its composites are
/// appended to the domain's skills, resolved against the domain's names.
pub fn check(path: &Path, libraries: &[PathBuf]) -> Checked {
    check_with(path, libraries, &LoadOptions::default())
}

/// [`check`] with options (`--root`, `--allow-outside-root`).
pub fn check_with(path: &Path, libraries: &[PathBuf], options: &LoadOptions) -> Checked {
    check_keeping_files(path, libraries, options).checked
}

/// What an editor needs of one check (`hpdc lsp`): everything [`check`]
/// gives, and every file's syntax tree and `use` edges, by file id.
#[derive(Debug)]
pub struct Analysis {
    pub checked: Checked,
    pub files: Vec<Option<FileInfo>>,
}

/// [`check_with`], keeping the syntax trees (which the command line frees).
pub fn check_keeping_files(path: &Path, libraries: &[PathBuf], options: &LoadOptions) -> Analysis {
    let mut loader = Loader::new(options);
    loader.name_files(std::slice::from_ref(&path.to_path_buf()));
    loader.name_files(libraries);
    let (root, resolved) = check_root(&mut loader, path, libraries);
    let mut diagnostics = resolved.diagnostics;
    diagnostics.extend(std::mem::take(&mut loader.diagnostics));
    diagnostics.sort();
    let checked = Checked {
        sources: loader.sources,
        diagnostics,
        model: resolved.model,
        root,
        unknown_conditions: resolved.unknown,
    };
    Analysis {
        checked,
        files: loader.files,
    }
}

fn check_root(
    loader: &mut Loader,
    path: &Path,
    libraries: &[PathBuf],
) -> (FileId, resolve::Resolved) {
    let (root, domain_files) = loader.load_tree(path);
    // Library trees: read them all first, so every file has an id.
    let mut libs: Vec<(FileId, Vec<FileId>)> = Vec::new();
    for l in libraries {
        libs.push(loader.load_tree(l));
    }
    (root, merge::resolve_root(loader, root, domain_files, &libs))
}
