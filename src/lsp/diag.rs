//! The checker's diagnostics as LSP diagnostics for one buffer: each with
//! its code, severity, message, help (after the message: LSP has no field
//! for it), primary label and secondary labels as related locations. A
//! diagnostic in a file the buffer `use`s is shown at the `use` that leads
//! to it, with the real place as a related location.
//!
//! What it must never do: drop a diagnostic of the buffer's domain, or
//! reword one (the text is the checker's, as `hpdc check` prints it).

use super::index::Analyzed;
use crate::check::{Diagnostic, FileId, Severity};
use crate::syntax::ast::Span;
use lsp_types as lt;

/// For each file of the check: the root's `use` that leads to it, if any.
fn via_use(a: &Analyzed) -> Vec<Option<Span>> {
    let files = &a.analysis.files;
    let mut via: Vec<Option<Span>> = vec![None; files.len()];
    let root = a.root().0 as usize;
    let Some(Some(info)) = files.get(root) else {
        return via;
    };
    for edge in &info.uses {
        let Some(t) = edge.target else { continue };
        let mut stack = vec![t.0 as usize];
        while let Some(f) = stack.pop() {
            if f == root || !matches!(via.get(f), Some(None)) {
                continue;
            }
            via[f] = Some(edge.span);
            if let Some(Some(i)) = files.get(f) {
                stack.extend(i.uses.iter().filter_map(|e| e.target).map(|t| t.0 as usize));
            }
        }
    }
    via
}

fn message(d: &Diagnostic) -> String {
    match &d.help {
        Some(h) => format!("{}\nhelp: {h}", d.message),
        None => d.message.clone(),
    }
}

/// The diagnostics to publish for the root buffer of `a`.
pub fn for_root(a: &Analyzed) -> Vec<lt::Diagnostic> {
    let root = a.root();
    let via = via_use(a);
    let mut out = Vec::new();
    for d in a.analysis.checked.diagnostics.iter() {
        let (range, mut related, msg) = if d.file == root {
            (a.range(root, d.span), Vec::new(), message(d))
        } else {
            let Some(Some(at)) = via.get(d.file.0 as usize) else {
                continue;
            };
            let name = &a.analysis.checked.sources.get(d.file).name;
            let mut related = Vec::new();
            if let Some(l) = a.location(d.file, d.span) {
                related.push(lt::DiagnosticRelatedInformation {
                    location: l,
                    message: d.label.clone().unwrap_or_else(|| d.message.clone()),
                });
            }
            (
                a.range(root, *at),
                related,
                format!("in `{name}`: {}", message(d)),
            )
        };
        if d.file == root {
            if let (Some(label), Some(l)) = (&d.label, a.location(root, d.span)) {
                related.push(lt::DiagnosticRelatedInformation {
                    location: l,
                    message: label.clone(),
                });
            }
        }
        for l in &d.labels {
            if let Some(loc) = a.location(l.file, l.span) {
                related.push(lt::DiagnosticRelatedInformation {
                    location: loc,
                    message: l.message.clone(),
                });
            }
        }
        out.push(lt::Diagnostic {
            range,
            severity: Some(match d.severity {
                Severity::Error => lt::DiagnosticSeverity::ERROR,
                Severity::Warning => lt::DiagnosticSeverity::WARNING,
            }),
            code: Some(lt::NumberOrString::String(d.code.clone())),
            source: Some("hpdc".into()),
            message: msg,
            related_information: (!related.is_empty()).then_some(related),
            ..Default::default()
        });
    }
    out
}

/// The root's diagnostics whose span touches `[start, end]`.
pub fn touching(a: &Analyzed, start: usize, end: usize) -> Vec<&Diagnostic> {
    let root: FileId = a.root();
    a.analysis
        .checked
        .diagnostics
        .iter()
        .filter(|d| d.file == root && d.span.start <= end && start <= d.span.end)
        .collect()
}
