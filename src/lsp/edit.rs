//! Edits: formatting through the canonical printer (`format`), whole or
//! a range of it, and quick fixes for the checker's diagnostics (each
//! "did you mean", declaring an undefined variable, removing an unused
//! composite).
//!
//! What it must never do: touch a buffer with syntax errors when
//! formatting (the printer refuses it, and so do we: no edit), or invent a
//! fix the checker did not point at (a replacement comes from its help
//! text, the places from its spans).

use super::diag;
use super::index::Analyzed;
use super::position::LineIndex;
use super::server::{json, offset, params, Fail};
use crate::check::codes;
use crate::syntax::ast::{ItemKind, Span};
use lsp_server::Request;
use lsp_types as lt;
use serde_json::Value;

/// `textDocument/formatting` and `textDocument/rangeFormatting`.
pub fn format(text: &str, lines: &LineIndex, r: &Request) -> Result<Value, Fail> {
    let Ok(new) = crate::format::format_source(text) else {
        // Syntax errors: left as it is.
        return json(Vec::<lt::TextEdit>::new());
    };
    if new == text {
        return json(Vec::<lt::TextEdit>::new());
    }
    let whole = lines.range(text, 0, text.len());
    if r.method == "textDocument/formatting" {
        return json(vec![lt::TextEdit::new(whole, new)]);
    }
    let p: lt::DocumentRangeFormattingParams = params(r)?;
    let (from, to) = (p.range.start.line as usize, p.range.end.line as usize);
    // The printer's output, diffed by lines; the changed runs that touch
    // the range are the edits.
    let starts = |t: &str| {
        let mut v = vec![0];
        v.extend(t.match_indices('\n').map(|(i, _)| i + 1));
        if *v.last().unwrap_or(&0) != t.len() {
            v.push(t.len());
        }
        v
    };
    let (old_starts, new_starts) = (starts(text), starts(&new));
    let at = |v: &[usize], i: usize| v.get(i).copied().unwrap_or(*v.last().unwrap_or(&0));
    let diff = similar::TextDiff::from_lines(text, new.as_str());
    let mut edits = Vec::new();
    for op in diff.ops() {
        if matches!(op, similar::DiffOp::Equal { .. }) {
            continue;
        }
        let (o, n) = (op.old_range(), op.new_range());
        let last = o.end.max(o.start + 1) - 1;
        if last < from || o.start > to {
            continue;
        }
        let (s, e) = (at(&old_starts, o.start), at(&old_starts, o.end));
        let replacement = &new[at(&new_starts, n.start)..at(&new_starts, n.end)];
        edits.push(lt::TextEdit::new(
            lines.range(text, s, e),
            replacement.to_string(),
        ));
    }
    json(edits)
}

/// The name in a "did you mean `x`?" help.
fn suggestion(help: &str) -> Option<&str> {
    let rest = &help[help.find("did you mean `")? + "did you mean `".len()..];
    Some(&rest[..rest.find('`')?])
}

fn action(
    a: &Analyzed,
    title: String,
    d: &crate::check::Diagnostic,
    edits: Vec<lt::TextEdit>,
) -> Option<lt::CodeActionOrCommand> {
    let uri = a.uri(a.root())?;
    let diagnostic = lt::Diagnostic {
        range: a.range(a.root(), d.span),
        code: Some(lt::NumberOrString::String(d.code.clone())),
        source: Some("hpdc".into()),
        message: d.message.clone(),
        ..Default::default()
    };
    Some(lt::CodeActionOrCommand::CodeAction(lt::CodeAction {
        title,
        kind: Some(lt::CodeActionKind::QUICKFIX),
        diagnostics: Some(vec![diagnostic]),
        edit: Some(lt::WorkspaceEdit {
            changes: Some([(uri, edits)].into_iter().collect()),
            ..Default::default()
        }),
        is_preferred: Some(true),
        ..Default::default()
    }))
}

/// Where to add a variable to the root's `state` block: after its last
/// name. `None` when the file has no `state` item.
fn declare(a: &Analyzed, name: &str) -> Option<lt::TextEdit> {
    let root = a.root();
    let info = a.analysis.files.get(root.0 as usize)?.as_ref()?;
    let text = a.text(root);
    let state = info
        .ast
        .items
        .iter()
        .find(|i| matches!(i.kind, ItemKind::State(_)))?;
    let ItemKind::State(vars) = &state.kind else {
        return None;
    };
    let (at, insert) = match vars.last() {
        Some(v) => {
            let after = &text[v.span.end..state.span.end];
            match after.find(',') {
                // `necklace,` → `necklace, name,`
                Some(i) if after[..i].trim().is_empty() => {
                    (v.span.end + i + 1, format!(" {name},"))
                }
                _ => (v.span.end, format!(", {name}")),
            }
        }
        None => (
            state.span.start + text[state.span.start..].find('{')? + 1,
            format!(" {name} "),
        ),
    };
    Some(lt::TextEdit::new(a.range(root, Span::new(at, at)), insert))
}

/// The whole item around `span`, with the line break after it.
fn removal(a: &Analyzed, span: Span) -> Option<lt::TextEdit> {
    let root = a.root();
    let info = a.analysis.files.get(root.0 as usize)?.as_ref()?;
    let item = info
        .ast
        .items
        .iter()
        .find(|i| i.span.start <= span.start && span.end <= i.span.end)?;
    let text = a.text(root);
    let mut end = item.span.end;
    if text[end..].starts_with("\r\n") {
        end += 2;
    } else if text[end..].starts_with('\n') {
        end += 1;
    }
    Some(lt::TextEdit::new(
        a.range(root, Span::new(item.span.start, end)),
        String::new(),
    ))
}

pub fn code_actions(a: &Analyzed, p: lt::CodeActionParams) -> Result<Value, Fail> {
    let (s, e) = (offset(a, p.range.start)?, offset(a, p.range.end)?);
    let root = a.root();
    let text = a.text(root);
    let mut out = Vec::new();
    for d in diag::touching(a, s.min(e), s.max(e)) {
        let written = text.get(d.span.start..d.span.end).unwrap_or("");
        if let Some(x) = d.help.as_deref().and_then(suggestion) {
            let edit = lt::TextEdit::new(a.range(root, d.span), x.to_string());
            out.extend(action(
                a,
                format!("Replace `{written}` with `{x}`"),
                d,
                vec![edit],
            ));
        }
        if d.code == codes::UNDEFINED_VARIABLE {
            if let Some(edit) = declare(a, written) {
                out.extend(action(
                    a,
                    format!("Declare variable `{written}`"),
                    d,
                    vec![edit],
                ));
            }
        }
        if d.code == codes::UNUSED_COMPOSITE {
            if let Some(edit) = removal(a, d.span) {
                out.extend(action(
                    a,
                    format!("Remove unused composite `{written}`"),
                    d,
                    vec![edit],
                ));
            }
        }
    }
    json(out)
}
