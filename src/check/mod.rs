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
mod load;
pub mod model;
mod parse;
pub mod reach;
pub mod report;
mod resolve;
pub mod source;
/// The typo finder lives with the parser, which needs it for keywords.
pub use crate::syntax::suggest;

pub use diagnostic::{codes, Diagnostic, Diagnostics, Label, Severity};
pub use load::{project_root, LoadOptions, MAX_FILE_BYTES, ROOT_MARKER};
pub use model::Model;
pub use report::{emit, MessageFormat};
pub use source::{FileId, SourceMap};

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
    let (_, mut all) = resolve_root(&loader, root, domain_files, &[]);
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
        let (_, model, d) = check_root(&mut loader, p, &[]);
        all.extend(d);
        if leak {
            std::mem::forget(model);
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
    let mut loader = Loader::new(options);
    loader.name_files(std::slice::from_ref(&path.to_path_buf()));
    loader.name_files(libraries);
    let (root, model, mut diagnostics) = check_root(&mut loader, path, libraries);
    diagnostics.extend(std::mem::take(&mut loader.diagnostics));
    diagnostics.sort();
    Checked {
        sources: loader.sources,
        diagnostics,
        model,
        root,
    }
}

fn check_root(
    loader: &mut Loader,
    path: &Path,
    libraries: &[PathBuf],
) -> (FileId, Model, Diagnostics) {
    let (root, domain_files) = loader.load_tree(path);
    // Library trees: read them all first, so every file has an id.
    let mut libs: Vec<(FileId, Vec<FileId>)> = Vec::new();
    for l in libraries {
        libs.push(loader.load_tree(l));
    }
    let (model, diags) = resolve_root(loader, root, domain_files, &libs);
    (root, model, diags)
}

fn resolve_root(
    loader: &Loader,
    root: FileId,
    domain_files: Vec<FileId>,
    libs: &[(FileId, Vec<FileId>)],
) -> (Model, Diagnostics) {
    let mut extra = Diagnostics::new();
    let n = loader.files.len();
    let mut in_domain = vec![false; n];
    for f in &domain_files {
        in_domain[f.0 as usize] = true;
    }
    let root_name = loader.info(root).and_then(|i| i.domain()).cloned();
    let mut files = domain_files.clone();
    let mut skills_library = vec![false; n];
    let mut alias = vec![false; n];
    let mut merged = in_domain.clone();
    for (lid, lfiles) in libs {
        if in_domain[lid.0 as usize] || merged[lid.0 as usize] {
            // The library is part of the domain already (or given twice).
            continue;
        }
        let info = loader.info(*lid);
        let lib_name = info.and_then(|i| i.domain());
        if let (Some(ln), Some(rn)) = (lib_name, root_name.as_ref()) {
            if ln.name != rn.name {
                extra.push(
                    Diagnostic::error(
                        codes::LIBRARY_OTHER_DOMAIN,
                        *lid,
                        ln.span,
                        format!(
                            "skills for another domain: this library is for `{}`, the domain is `{}`",
                            ln.name, rn.name
                        ),
                    )
                    .with_label(format!("domain `{}`", ln.name))
                    .with_secondary(root, rn.span, "the domain being run")
                    .with_help(format!(
                        "a `--skills` library must be for the same domain: `domain {}` and `use` of its file",
                        rn.name
                    )),
                );
                continue;
            }
        }
        // Files of the library's tree that the domain does not have: a
        // copy of the domain file elsewhere (same domain name, declares
        // `state`) stands for the domain itself; other files are merged.
        for f in lfiles {
            let i = f.0 as usize;
            if in_domain[i] || merged[i] {
                continue;
            }
            let finfo = loader.info(*f);
            let same_name = finfo
                .and_then(|x| x.domain())
                .zip(root_name.as_ref())
                .is_some_and(|(a, b)| a.name == b.name);
            let declares_state = finfo.is_some_and(|x| {
                x.ast
                    .items
                    .iter()
                    .any(|it| matches!(it.kind, crate::syntax::ast::ItemKind::State(_)))
            });
            if *f != *lid && same_name && declares_state {
                alias[i] = true;
                continue;
            }
            merged[i] = true;
            skills_library[i] = true;
            files.push(*f);
        }
    }
    // Visibility: a file sees itself and what it uses, transitively; an
    // alias of the domain stands for every domain file.
    let mut visible = vec![Vec::new(); n];
    for &f in &files {
        visible[f.0 as usize] = reachable_files(loader, f, &alias, &in_domain);
    }
    for i in 0..n {
        if alias[i] {
            visible[i] = in_domain.clone();
        }
    }
    let input = resolve::Input {
        loader,
        files,
        skills_library,
        visible,
        domain_files,
    };
    let (model, mut diags) = resolve::resolve(&input);
    diags.extend(extra);
    (model, diags)
}

fn reachable_files(loader: &Loader, from: FileId, alias: &[bool], domain: &[bool]) -> Vec<bool> {
    let n = loader.files.len();
    let mut seen = vec![false; n];
    let mut stack = vec![from];
    seen[from.0 as usize] = true;
    while let Some(f) = stack.pop() {
        let Some(info) = loader.info(f) else { continue };
        for e in &info.uses {
            let Some(t) = e.target else { continue };
            let ti = t.0 as usize;
            if alias[ti] {
                for (j, &d) in domain.iter().enumerate() {
                    seen[j] |= d;
                }
                continue;
            }
            if !seen[ti] {
                seen[ti] = true;
                stack.push(t);
            }
        }
    }
    seen
}
