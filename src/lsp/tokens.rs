//! Semantic tokens (skills, variables, keywords, numbers, strings,
//! comments, the negation `!`), folding ranges for blocks, and inlay hints
//! with each composite's derived condition and effect.
//!
//! The lexical classes are the grammar's (`grammar/hpd.pest`: `//`
//! comments, `"` strings on one line, probabilities, identifiers, the
//! parser's keyword list); whether an identifier is a skill or a variable
//! is the occurrence index's, so a name the parser placed is coloured by
//! its role, not guessed.
//!
//! What it must never do: emit a token that spans lines or overlaps
//! another (the protocol forbids both), or derive anything itself.

use super::index::{Analyzed, Kind};
use super::server::{json, Fail};
use crate::check::model::Body;
use crate::syntax::KEYWORDS;
use lsp_types as lt;
use serde_json::Value;

const TYPES: [lt::SemanticTokenType; 8] = [
    lt::SemanticTokenType::KEYWORD,
    lt::SemanticTokenType::FUNCTION,
    lt::SemanticTokenType::VARIABLE,
    lt::SemanticTokenType::NUMBER,
    lt::SemanticTokenType::STRING,
    lt::SemanticTokenType::OPERATOR,
    lt::SemanticTokenType::COMMENT,
    lt::SemanticTokenType::NAMESPACE,
];
const KEYWORD: u32 = 0;
const SKILL: u32 = 1;
const VARIABLE: u32 = 2;
const NUMBER: u32 = 3;
const STRING: u32 = 4;
const OPERATOR: u32 = 5;
const COMMENT: u32 = 6;
const NAMESPACE: u32 = 7;
/// Modifier bits: a declaration, a negated literal.
const DECLARATION: u32 = 1;
const NEGATED: u32 = 2;

pub fn legend() -> lt::SemanticTokensLegend {
    lt::SemanticTokensLegend {
        token_types: TYPES.to_vec(),
        token_modifiers: vec![
            lt::SemanticTokenModifier::DECLARATION,
            lt::SemanticTokenModifier::new("negated"),
        ],
    }
}

pub fn semantic(a: &Analyzed) -> Result<Value, Fail> {
    let root = a.root();
    let text = a.text(root);
    let b = text.as_bytes();
    let mut raw: Vec<(usize, usize, u32, u32)> = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        let start = i;
        if c == b'/' && b.get(i + 1) == Some(&b'/') {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
            // A `\r` before the newline is not part of the comment's line.
            let end = if i > start && b[i - 1] == b'\r' {
                i - 1
            } else {
                i
            };
            raw.push((start, end, COMMENT, 0));
        } else if c == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' && b[i] != b'\n' {
                i += 1;
            }
            if i < b.len() && b[i] == b'"' {
                i += 1;
            }
            raw.push((start, i, STRING, 0));
        } else if c.is_ascii_digit() {
            while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
                i += 1;
            }
            raw.push((start, i, NUMBER, 0));
        } else if c.is_ascii_alphabetic() || c == b'_' {
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                i += 1;
            }
            let word = &text[start..i];
            if KEYWORDS.contains(&word) {
                raw.push((start, i, KEYWORD, 0));
            } else if let Some(o) = a.at(root, start).filter(|o| o.span.start == start) {
                let t = match o.kind {
                    Kind::Skill => SKILL,
                    Kind::Variable => VARIABLE,
                };
                let m = if o.declaration { DECLARATION } else { 0 }
                    | if o.negated { NEGATED } else { 0 };
                raw.push((start, i, t, m));
            } else {
                raw.push((start, i, NAMESPACE, 0));
            }
        } else if c == b'!' || c == b'&' || c == b'|' {
            i += 1;
            raw.push((start, i, OPERATOR, 0));
        } else {
            // One character (of any width).
            i += text[i..].chars().next().map_or(1, char::len_utf8);
        }
    }
    let ix = &a.lines[root.0 as usize];
    let mut data = Vec::with_capacity(raw.len());
    let (mut line, mut col) = (0u32, 0u32);
    for (s, e, t, m) in raw {
        let ps = ix.position(text, s);
        let pe = ix.position(text, e);
        if pe.line != ps.line || pe.character <= ps.character {
            continue;
        }
        let delta_line = ps.line - line;
        let delta_start = if delta_line == 0 {
            ps.character - col
        } else {
            ps.character
        };
        data.push(lt::SemanticToken {
            delta_line,
            delta_start,
            length: pe.character - ps.character,
            token_type: t,
            token_modifiers_bitset: m,
        });
        line = ps.line;
        col = ps.character;
    }
    json(lt::SemanticTokensResult::Tokens(lt::SemanticTokens {
        result_id: None,
        data,
    }))
}

/// One range per item that spans lines (a skill, `state`, `curriculum`,
/// a `use` block), and per run of two or more comment lines.
pub fn folding(a: &Analyzed) -> Result<Value, Fail> {
    let root = a.root();
    let text = a.text(root);
    let ix = &a.lines[root.0 as usize];
    let mut out = Vec::new();
    let Some(Some(info)) = a.analysis.files.get(root.0 as usize) else {
        return json(out);
    };
    let mut fold = |s: usize, e: usize, kind: Option<lt::FoldingRangeKind>| {
        let (ps, pe) = (ix.position(text, s), ix.position(text, e));
        if pe.line > ps.line {
            out.push(lt::FoldingRange {
                start_line: ps.line,
                start_character: None,
                end_line: pe.line,
                end_character: None,
                kind,
                collapsed_text: None,
            });
        }
    };
    for item in &info.ast.items {
        fold(item.span.start, item.span.end, None);
    }
    let mut run: Option<(usize, usize, u32)> = None;
    for c in &info.ast.comments {
        let line = ix.position(text, c.span.start).line;
        run = match run {
            Some((s, _, l)) if l + 1 == line => Some((s, c.span.end, line)),
            Some((s, e, _)) => {
                fold(s, e, Some(lt::FoldingRangeKind::Comment));
                Some((c.span.start, c.span.end, line))
            }
            None => Some((c.span.start, c.span.end, line)),
        };
    }
    if let Some((s, e, _)) = run {
        fold(s, e, Some(lt::FoldingRangeKind::Comment));
    }
    json(out)
}

/// After each composite's name in the requested range: the condition and
/// effect the checker derived for it.
pub fn inlay_hints(a: &Analyzed, p: lt::InlayHintParams) -> Result<Value, Fail> {
    let root = a.root();
    let m = &a.analysis.checked.model;
    let mut out = Vec::new();
    let (from, to) = (p.range.start.line, p.range.end.line);
    for def in m.skills.iter().filter(|d| d.file == root) {
        let Body::Composite(c) = &def.body else {
            continue;
        };
        let Some(d) = &c.derived else { continue };
        let pos = a.range(root, def.span).end;
        if pos.line < from || pos.line > to {
            continue;
        }
        out.push(lt::InlayHint {
            position: pos,
            label: lt::InlayHintLabel::String(format!(
                "pre {} ⇒ effect {}",
                m.cube_text(&d.pre),
                m.cube_text(&d.effect)
            )),
            kind: Some(lt::InlayHintKind::TYPE),
            text_edits: None,
            tooltip: None,
            padding_left: Some(true),
            padding_right: Some(true),
            data: None,
        });
    }
    json(out)
}
