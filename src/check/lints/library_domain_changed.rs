//! `hpd::library_domain_changed` (warning): an exported library whose
//! header records the fingerprint of the domain it was learned on
//! (`// Domain: PATH (fingerprint fnv1a64:…`), `use`s a file that no
//! longer has that fingerprint (`format::fingerprint`: the canonical form
//! without comments, so layout and comment edits do not count).
//!
//! What it must never do: warn about a file without such a header (a
//! hand-written library, a domain), or compare anything but the first
//! `use` (the one export writes).

use super::Context;
use crate::check::diagnostic::{codes, Diagnostic};
use crate::check::FileId;

pub fn check(cx: &Context<'_>, out: &mut Vec<Diagnostic>) {
    for (i, info) in cx.loader.files.iter().enumerate() {
        let Some(info) = info else { continue };
        let Some((recorded, span)) = crate::format::recorded_fingerprint(&info.ast.comments) else {
            continue;
        };
        let Some(edge) = info.uses.first() else {
            continue;
        };
        let Some(target) = edge.target.and_then(|t| cx.loader.info(t)) else {
            continue;
        };
        let now = crate::format::fingerprint(&target.ast);
        if now == recorded {
            continue;
        }
        let file = FileId(i as u32);
        out.push(
            Diagnostic::warning(
                codes::LIBRARY_DOMAIN_CHANGED,
                file,
                edge.span,
                "this library was learned on another version of the domain it uses",
            )
            .with_label(format!("now {now}"))
            .with_secondary(file, span, format!("learned on {recorded}"))
            .with_help(
                "the domain's declarations changed since the export (layout and comments do \
                 not count): run the `Regenerate` command in the header again, or compare \
                 with `hpdc diff OLD NEW`",
            ),
        );
    }
}
