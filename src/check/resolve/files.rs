//! The structure of each file: items that may appear once, `domain`
//! first, items a `--skills` library may not hold, and `use`d files of
//! another domain.

use super::{once_kind, Resolver};
use crate::check::diagnostic::{codes, Diagnostic};
use crate::check::source::FileId;
use crate::syntax::ast::{ItemKind, Span};
use std::collections::HashMap;

impl<'a> Resolver<'a> {
    pub(super) fn file_structure(&mut self, f: FileId) {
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
    pub(super) fn domain_names(&mut self, files: &[FileId]) {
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
}
