//! Completion: skill names after `plan` and in a `use` block's beliefs,
//! variable names in conditions, effects, `start`, `goal` and the
//! curriculum, clause keywords and snippets inside a skill, item keywords
//! and snippets at the top level.
//!
//! Where the cursor is, is read from the text before it (the buffer being
//! typed rarely parses); which names exist comes from the check (every
//! name declared in the files the buffer sees).
//!
//! What it must never do: offer a name of the wrong kind for the
//! position, or send an unbounded list (at most [`MAX_ITEMS`], marked
//! incomplete, so the editor asks again as the user types).

use super::index::{Analyzed, Kind};
use super::server::{json, offset, Fail};
use lsp_types as lt;
use serde_json::Value;
use std::collections::BTreeSet;

const MAX_ITEMS: usize = 200;

/// What may be written at the cursor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Place {
    TopLevel,
    /// Right inside `skill NAME {`, or at the start of a line in it.
    Clause,
    Skills {
        line_start: bool,
    },
    Variables {
        line_start: bool,
    },
    /// A new name (`skill NAME`, `state { }`, `domain NAME`): nothing.
    NewName,
}

fn is_ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// The text before `at`, with `//` comments blanked (so a word in a
/// comment does not decide the place).
fn place(text: &str, at: usize) -> Place {
    let before = &text[..at];
    let line_start = before
        .rsplit('\n')
        .next()
        .is_some_and(|l| l.trim_start().chars().all(is_ident));
    let mut words: Vec<&str> = Vec::new();
    let mut i = before.len();
    let bytes = before.as_bytes();
    // Walk back token by token to the nearest keyword or brace.
    while i > 0 {
        let c = bytes[i - 1] as char;
        if is_ident(c) {
            let end = i;
            while i > 0 && is_ident(bytes[i - 1] as char) {
                i -= 1;
            }
            let w = &before[i..end];
            // Skip it if it sits in a comment on its line.
            let line = &before[before[..i].rfind('\n').map_or(0, |n| n + 1)..i];
            if line.contains("//") {
                continue;
            }
            if end != before.len() {
                words.push(w);
            }
            match w {
                "plan" => return Place::Skills { line_start },
                "pre" | "effect" | "goal" => return Place::Variables { line_start },
                "skill" | "domain" => return Place::NewName,
                "fail" | "noise" => return Place::NewName,
                _ => {}
            }
            continue;
        }
        i -= 1;
        match c {
            '}' => return Place::TopLevel,
            ':' => return Place::Variables { line_start },
            '{' => {
                let head: Vec<&str> = before[..i]
                    .split(|c: char| !is_ident(c) && c != '"')
                    .filter(|w| !w.is_empty())
                    .rev()
                    .take(2)
                    .collect();
                return match head.as_slice() {
                    ["state", ..] => Place::NewName,
                    ["start", ..] | ["curriculum", ..] => Place::Variables { line_start },
                    [_, "skill"] => Place::Clause,
                    // `use "x.hpd" {`: beliefs, `pre SKILL: COND`.
                    _ => Place::Clause,
                };
            }
            '"' => return Place::NewName,
            _ => {}
        }
    }
    Place::TopLevel
}

/// The skill whose `{ … }` the cursor at `at` is in, if any: a plan never
/// offers its own skill (a plan that names itself is `hpd::plan_cycle`).
fn enclosing_skill(text: &str, at: usize) -> Option<&str> {
    let before = &text[..at];
    let mut depth = 0usize;
    let open = before.char_indices().rev().find_map(|(i, c)| match c {
        '}' => {
            depth += 1;
            None
        }
        '{' if depth == 0 => Some(i),
        '{' => {
            depth -= 1;
            None
        }
        _ => None,
    })?;
    let mut words = before[..open]
        .rsplit(|c: char| !is_ident(c))
        .filter(|w| !w.is_empty());
    let name = words.next()?;
    (words.next() == Some("skill")).then_some(name)
}

fn keyword(word: &str) -> lt::CompletionItem {
    lt::CompletionItem {
        label: word.to_string(),
        kind: Some(lt::CompletionItemKind::KEYWORD),
        ..Default::default()
    }
}

fn snippet(label: &str, body: &str, detail: &str) -> lt::CompletionItem {
    lt::CompletionItem {
        label: label.to_string(),
        kind: Some(lt::CompletionItemKind::SNIPPET),
        detail: Some(detail.to_string()),
        insert_text: Some(body.to_string()),
        insert_text_format: Some(lt::InsertTextFormat::SNIPPET),
        ..Default::default()
    }
}

fn top_level() -> Vec<lt::CompletionItem> {
    let mut out: Vec<_> = [
        "domain",
        "use",
        "state",
        "skill",
        "noise",
        "start",
        "curriculum",
        "goal",
    ]
    .iter()
    .map(|k| keyword(k))
    .collect();
    out.push(snippet(
        "skill (primitive)",
        "skill ${1:name} {\n    pre    ${2:none}\n    effect ${3:variable}\n}",
        "skill NAME { pre … effect … }",
    ));
    out.push(snippet(
        "skill (composite)",
        "skill ${1:name} {\n    plan ${2:step}\n}",
        "skill NAME { plan … }",
    ));
    out.push(snippet(
        "state",
        "state {\n    ${1:variable},\n}",
        "state { … }",
    ));
    out.push(snippet("start", "start { ${1:variable} }", "start { … }"));
    out.push(snippet(
        "curriculum",
        "curriculum {\n    ${1:goal},\n}",
        "curriculum { … }",
    ));
    out
}

fn clauses() -> Vec<lt::CompletionItem> {
    let mut out: Vec<_> = ["pre", "effect", "fail", "plan"]
        .iter()
        .map(|k| keyword(k))
        .collect();
    out.push(snippet("pre", "pre ${1:none}", "pre COND"));
    out.push(snippet("effect", "effect ${1:variable}", "effect LITERALS"));
    out.push(snippet("fail", "fail ${1:0.1}", "fail P"));
    out.push(snippet("plan", "plan ${1:step}", "plan S1, S2, …"));
    out
}

pub fn completion(a: &Analyzed, p: lt::CompletionParams) -> Result<Value, Fail> {
    let root = a.root();
    let at = offset(a, p.text_document_position.position)?;
    let text = a.text(root);
    let mut start = at;
    while start > 0 && is_ident(text.as_bytes()[start - 1] as char) {
        start -= 1;
    }
    let typed = text[start..at].to_lowercase();
    let names = |kind: Kind, item: lt::CompletionItemKind| {
        let mut seen = BTreeSet::new();
        for occ in &a.occurrences {
            for o in occ.iter().filter(|o| o.declaration && o.kind == kind) {
                if o.name.to_lowercase().contains(&typed) {
                    seen.insert(o.name.as_str());
                }
            }
        }
        seen.into_iter()
            .map(|n| lt::CompletionItem {
                label: n.to_string(),
                kind: Some(item),
                ..Default::default()
            })
            .collect::<Vec<_>>()
    };
    let mut items = match place(text, start) {
        Place::TopLevel => top_level(),
        Place::Clause => clauses(),
        Place::NewName => Vec::new(),
        Place::Skills { line_start } => {
            let mut v = names(Kind::Skill, lt::CompletionItemKind::FUNCTION);
            if let Some(own) = enclosing_skill(text, start) {
                v.retain(|item| item.label != own);
            }
            if line_start {
                v.extend(clauses());
            }
            v
        }
        Place::Variables { line_start } => {
            let mut v = names(Kind::Variable, lt::CompletionItemKind::VARIABLE);
            v.push(keyword("none"));
            if line_start {
                v.extend(clauses());
            }
            v
        }
    };
    let incomplete = items.len() > MAX_ITEMS;
    items.truncate(MAX_ITEMS);
    json(lt::CompletionResponse::List(lt::CompletionList {
        is_incomplete: incomplete,
        items,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_place_follows_the_nearest_keyword() {
        let cases = [
            ("skill a { plan b, ", Place::Skills { line_start: false }),
            (
                "skill a { pre x & !",
                Place::Variables { line_start: false },
            ),
            (
                "skill a {\n    effect x\n    ",
                Place::Variables { line_start: true },
            ),
            ("skill a { ", Place::Clause),
            ("skill a { effect x }\n", Place::TopLevel),
            ("", Place::TopLevel),
            ("start { ", Place::Variables { line_start: false }),
            ("state { a, ", Place::NewName),
            ("skill ", Place::NewName),
            ("// plan\nskill a { effect x }\n", Place::TopLevel),
        ];
        for (text, want) in cases {
            assert_eq!(place(text, text.len()), want, "{text:?}");
        }
    }

    #[test]
    fn a_plan_is_inside_its_own_skill() {
        let cases = [
            ("skill make_tea { plan boil, ", Some("make_tea")),
            (
                "skill a {
    pre x
    plan b, ",
                Some("a"),
            ),
            (
                "skill a { effect x }
skill b { plan ",
                Some("b"),
            ),
            (
                "skill a { effect x }
",
                None,
            ),
            ("use \"lib.hpd\" { pre s: ", None),
            ("", None),
        ];
        for (text, want) in cases {
            assert_eq!(enclosing_skill(text, text.len()), want, "{text:?}");
        }
    }
}
