//! Which files make one domain, and what each of them sees: the domain's
//! `use` tree, then each `--skills` library's files, then the sets of files
//! whose declarations each file may name.
//!
//! What it is for: judging a library as a whole before its names are
//! resolved, so that one mistake gives one diagnostic: a library for
//! another domain, a copy of the domain passed as a library ("this file is
//! a domain, not a skill library"), a library whose skills are declared
//! already (a library loaded twice under two names, or a clash with the
//! domain). Such a library is not merged at all, so none of its names
//! causes a follow-on error.
//!
//! What it must never do: merge a file twice, or cost more than
//! (files × files / 64) words for visibility (a chain of 8,000 `use`d
//! files is 8 MB of bits, not 64 MB of flags).

use super::diagnostic::{codes, Diagnostic, Diagnostics};
use super::load::Loader;
use super::resolve;
use super::source::FileId;
use crate::ir::hash::FastMap;
use crate::syntax::ast::{Ident, ItemKind, Span};

/// A set of file ids, as bits.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct FileSet(Vec<u64>);

impl FileSet {
    pub fn with_capacity(n: usize) -> FileSet {
        FileSet(vec![0; n.div_ceil(64)])
    }

    pub fn from_flags(flags: &[bool]) -> FileSet {
        let mut s = FileSet::with_capacity(flags.len());
        for (i, &f) in flags.iter().enumerate() {
            if f {
                s.insert(i);
            }
        }
        s
    }

    pub fn insert(&mut self, i: usize) {
        if self.0.len() <= i / 64 {
            self.0.resize(i / 64 + 1, 0);
        }
        self.0[i / 64] |= 1 << (i % 64);
    }

    pub fn contains(&self, i: usize) -> bool {
        self.0.get(i / 64).is_some_and(|w| w >> (i % 64) & 1 == 1)
    }

    /// Add every member of `other`; whether anything was added.
    pub fn union_with(&mut self, other: &FileSet) -> bool {
        if self.0.len() < other.0.len() {
            self.0.resize(other.0.len(), 0);
        }
        let mut changed = false;
        for (a, b) in self.0.iter_mut().zip(&other.0) {
            let n = *a | b;
            changed |= n != *a;
            *a = n;
        }
        changed
    }

    pub fn intersects(&self, other: &FileSet) -> bool {
        self.0.iter().zip(&other.0).any(|(a, b)| a & b != 0)
    }

    pub fn contains_all(&self, other: &FileSet) -> bool {
        other
            .0
            .iter()
            .enumerate()
            .all(|(i, &b)| self.0.get(i).copied().unwrap_or(0) & b == b)
    }
}

/// The skill names a file declares, with their spans.
fn skill_names(loader: &Loader, f: FileId) -> impl Iterator<Item = &Ident> {
    loader
        .info(f)
        .filter(|i| i.readable)
        .into_iter()
        .flat_map(|i| i.ast.items.iter())
        .filter_map(|it| match &it.kind {
            ItemKind::Skill(s) => Some(&s.name),
            _ => None,
        })
}

fn state_item(loader: &Loader, f: FileId) -> Option<Span> {
    let info = loader.info(f)?;
    info.ast
        .items
        .iter()
        .find(|it| matches!(it.kind, ItemKind::State(_)))
        .map(|it| it.span)
}

/// Merge the domain's files and the libraries', resolve them, and add the
/// diagnostics about libraries as wholes.
pub(super) fn resolve_root(
    loader: &Loader,
    root: FileId,
    domain_files: Vec<FileId>,
    libs: &[(FileId, Vec<FileId>)],
) -> resolve::Resolved {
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
    // Every skill name merged so far, with the file that declared it
    // first (only needed, and only built, when there are libraries).
    let mut declared: FastMap<&str, (FileId, Span)> = FastMap::default();
    if !libs.is_empty() {
        for &f in &domain_files {
            for name in skill_names(loader, f) {
                declared.entry(&name.name).or_insert((f, name.span));
            }
        }
    }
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
        if let Some(span) = state_item(loader, *lid) {
            let name = &loader.sources.get(*lid).name;
            let mut d = Diagnostic::error(
                codes::LIBRARY_IS_DOMAIN,
                *lid,
                state_header(loader, *lid, span),
                format!("`{name}` is a domain, not a skill library"),
            )
            .with_label("a domain declares its variables; a library does not")
            .with_help(
                "a `--skills` library holds composite skills (and beliefs in `use` blocks) and `use`s the domain file; pass this file as the domain, or write a library with `hpdc run ... --export LIB`",
            );
            if let Some(rs) = state_item(loader, root) {
                d = d.with_secondary(root, state_header(loader, root, rs), "the domain being run");
            }
            extra.push(d);
            continue;
        }
        // Files of the library's tree that the domain does not have: a
        // copy of the domain file elsewhere (same domain name, declares
        // `state`) stands for the domain itself; other files are merged.
        let mut own: Vec<FileId> = Vec::new();
        for f in lfiles {
            let i = f.0 as usize;
            if in_domain[i] || merged[i] || own.contains(f) {
                continue;
            }
            let same_name = loader
                .info(*f)
                .and_then(|x| x.domain())
                .zip(root_name.as_ref())
                .is_some_and(|(a, b)| a.name == b.name);
            if *f != *lid && same_name && state_item(loader, *f).is_some() {
                alias[i] = true;
                continue;
            }
            own.push(*f);
        }
        if let Some(d) = conflict(loader, *lid, &own, &declared) {
            extra.push(d);
            continue;
        }
        for f in own {
            merged[f.0 as usize] = true;
            skills_library[f.0 as usize] = true;
            files.push(f);
            for name in skill_names(loader, f) {
                declared.entry(&name.name).or_insert((f, name.span));
            }
        }
    }
    let visible = visibility(loader, &files, &alias, &in_domain);
    let input = resolve::Input {
        loader,
        files,
        skills_library,
        visible,
        domain_files,
    };
    let mut resolved = resolve::resolve(&input);
    resolved.diagnostics.extend(extra);
    resolved
}

/// `state {` of a `state` item: a short span to point at.
fn state_header(loader: &Loader, f: FileId, item: Span) -> Span {
    let text = &loader.sources.get(f).text;
    let end = text
        .get(item.start..item.end)
        .and_then(|t| t.find('{'))
        .map_or(item.end, |i| item.start + i + 1);
    Span::new(item.start, end.min(item.end))
}

/// A library whose skills are declared already: one report for the whole
/// library, naming the first clash and where that name was declared.
fn conflict(
    loader: &Loader,
    lib: FileId,
    own: &[FileId],
    declared: &FastMap<&str, (FileId, Span)>,
) -> Option<Diagnostic> {
    let mut total = 0;
    let mut clashes: Vec<(FileId, &Ident, (FileId, Span))> = Vec::new();
    for &f in own {
        for name in skill_names(loader, f) {
            total += 1;
            if let Some(&first) = declared.get(name.name.as_str()) {
                clashes.push((f, name, first));
            }
        }
    }
    let &(f, name, (pf, ps)) = clashes.first()?;
    let lib_name = &loader.sources.get(lib).name;
    let prev_name = &loader.sources.get(pf).name;
    let same_source = clashes.iter().all(|c| c.2 .0 == pf);
    let (message, label) = if clashes.len() == total && same_source {
        (
            format!("this library is loaded twice: every skill of `{lib_name}` is already declared by `{prev_name}`"),
            format!("`{}` again", name.name),
        )
    } else {
        let more = match clashes.len() - 1 {
            0 => String::new(),
            1 => " (and 1 more skill)".to_string(),
            k => format!(" (and {k} more skills)"),
        };
        (
            format!(
                "`{lib_name}` declares `{}`{more}, already declared by `{prev_name}`",
                name.name
            ),
            "declared again".to_string(),
        )
    };
    Some(
        Diagnostic::error(codes::LIBRARY_CONFLICT, f, name.span, message)
            .with_label(label)
            .with_secondary(pf, ps, "first declared here")
            .with_help("give each library once, and each skill one name across the domain and its libraries; this library was not loaded"),
    )
}

/// Per file id, the files whose declarations it sees: itself and what it
/// uses, transitively; an alias of the domain stands for every domain
/// file. Computed as unions of bit sets, repeated until nothing changes
/// (once more than the depth of `use` cycles, which are errors anyway).
fn visibility(
    loader: &Loader,
    files: &[FileId],
    alias: &[bool],
    in_domain: &[bool],
) -> Vec<FileSet> {
    let n = loader.files.len();
    let domain = FileSet::from_flags(in_domain);
    let mut reach: Vec<FileSet> = (0..n)
        .map(|i| {
            let mut s = FileSet::with_capacity(n);
            s.insert(i);
            s
        })
        .collect();
    // Used files get larger ids than their first user, so going down the
    // ids settles a chain in one pass.
    loop {
        let mut changed = false;
        for i in (0..n).rev() {
            if alias[i] {
                continue;
            }
            let Some(info) = loader.info(FileId(i as u32)) else {
                continue;
            };
            for e in &info.uses {
                let Some(t) = e.target else { continue };
                let ti = t.0 as usize;
                if alias[ti] {
                    changed |= reach[i].union_with(&domain);
                } else if ti != i {
                    let other = std::mem::take(&mut reach[ti]);
                    changed |= reach[i].union_with(&other);
                    reach[ti] = other;
                }
            }
        }
        if !changed {
            break;
        }
    }
    let mut visible = vec![FileSet::default(); n];
    for &f in files {
        visible[f.0 as usize] = std::mem::take(&mut reach[f.0 as usize]);
    }
    for (i, &a) in alias.iter().enumerate() {
        if a {
            visible[i] = domain.clone();
        }
    }
    visible
}

#[cfg(test)]
mod tests {
    use super::FileSet;

    #[test]
    fn file_sets() {
        let mut a = FileSet::with_capacity(130);
        a.insert(3);
        a.insert(129);
        assert!(a.contains(3) && a.contains(129) && !a.contains(4) && !a.contains(1000));
        let mut b = FileSet::default();
        b.insert(3);
        assert!(a.contains_all(&b) && !b.contains_all(&a));
        assert!(a.intersects(&b));
        assert!(b.union_with(&a));
        assert!(!b.union_with(&a));
        assert!(b.contains_all(&a));
    }
}
