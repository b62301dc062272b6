//! `hpdc diff`'s three forms of a [`Report`]: human text (coloured when
//! asked), Markdown for a pull-request comment, JSON for tools.
//!
//! What it must never do: decide what changed (that is `diff::diff`), or
//! print in any order but the report's (by name).

use super::Report;
use std::fmt::Write as _;

/// ANSI colours of the human form, or none.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Colour(pub bool);

impl Colour {
    fn paint(self, code: &str, text: &str) -> String {
        if self.0 {
            format!("\x1b[{code}m{text}\x1b[0m")
        } else {
            text.to_string()
        }
    }
    fn added(self, t: &str) -> String {
        self.paint("32", t)
    }
    fn removed(self, t: &str) -> String {
        self.paint("31", t)
    }
    fn changed(self, t: &str) -> String {
        self.paint("33", t)
    }
    fn bold(self, t: &str) -> String {
        self.paint("1", t)
    }
}

/// The human form: a title line, then one line per change (`+` added,
/// `-` removed, `~` changed, `>` renamed), details indented below.
pub fn human(r: &Report, colour: Colour) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{}",
        colour.bold(&format!("hpdc diff {} {}", r.old, r.new))
    );
    if !r.has_changes() {
        out.push_str("no semantic changes\n");
        return out;
    }
    if let Some(d) = &r.domain {
        let _ = writeln!(
            out,
            "{}",
            colour.changed(&format!("~ domain fingerprint: {} -> {}", d.old, d.new))
        );
    }
    for v in &r.variables_added {
        let _ = writeln!(out, "{}", colour.added(&format!("+ variable {v}")));
    }
    for v in &r.variables_removed {
        let _ = writeln!(out, "{}", colour.removed(&format!("- variable {v}")));
    }
    for s in &r.added {
        let _ = writeln!(out, "{}", colour.added(&format!("+ {} {}", s.kind, s.name)));
        let _ = writeln!(out, "      pre    {}", s.pre);
        let _ = writeln!(out, "      effect {}", s.effect);
        if let Some(p) = &s.plan {
            let _ = writeln!(out, "      plan   {p}");
        }
    }
    for s in &r.removed {
        let _ = writeln!(
            out,
            "{}",
            colour.removed(&format!("- {} {}", s.kind, s.name))
        );
    }
    for n in &r.renamed {
        let _ = writeln!(
            out,
            "{}",
            colour.changed(&format!("> renamed {} -> {}", n.old, n.new))
        );
    }
    for c in &r.changed {
        let _ = writeln!(out, "{}", colour.changed(&format!("~ skill {}", c.skill)));
        for f in &c.changes {
            let _ = writeln!(out, "      {}: {} -> {}", f.what, f.old, f.new);
        }
    }
    for b in &r.beliefs {
        let _ = writeln!(
            out,
            "{}",
            colour.changed(&format!("~ belief {}: {} -> {}", b.skill, b.old, b.new))
        );
    }
    out
}

/// `code` for Markdown: backticks that cannot end early.
fn code(t: &str) -> String {
    if t.contains('`') {
        format!("`` {t} ``")
    } else {
        format!("`{t}`")
    }
}

/// The Markdown form: a heading and one section per kind of change.
pub fn markdown(r: &Report) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "### hpdc diff {} → {}\n", code(&r.old), code(&r.new));
    if !r.has_changes() {
        out.push_str("No semantic changes.\n");
        return out;
    }
    if let Some(d) = &r.domain {
        let _ = writeln!(
            out,
            "**Domain changed**: fingerprint {} → {}\n",
            code(&d.old),
            code(&d.new)
        );
    }
    let mut section = |title: &str, lines: Vec<String>| {
        if !lines.is_empty() {
            let _ = writeln!(out, "**{title}**\n");
            for l in lines {
                let _ = writeln!(out, "- {l}");
            }
            out.push('\n');
        }
    };
    section(
        "Variables",
        r.variables_added
            .iter()
            .map(|v| format!("added {}", code(v)))
            .chain(
                r.variables_removed
                    .iter()
                    .map(|v| format!("removed {}", code(v))),
            )
            .collect(),
    );
    section(
        "Skills added",
        r.added
            .iter()
            .map(|s| {
                let mut l = format!(
                    "{} ({}): pre {}, effect {}",
                    code(&s.name),
                    s.kind,
                    code(&s.pre),
                    code(&s.effect)
                );
                if let Some(p) = &s.plan {
                    let _ = write!(l, ", plan {}", code(p));
                }
                l
            })
            .collect(),
    );
    section(
        "Skills removed",
        r.removed
            .iter()
            .map(|s| format!("{} ({})", code(&s.name), s.kind))
            .collect(),
    );
    section(
        "Skills renamed",
        r.renamed
            .iter()
            .map(|n| format!("{} → {}", code(&n.old), code(&n.new)))
            .collect(),
    );
    section(
        "Skills changed",
        r.changed
            .iter()
            .flat_map(|c| {
                c.changes.iter().map(move |f| {
                    format!(
                        "{} {}: {} → {}",
                        code(&c.skill),
                        f.what,
                        code(&f.old),
                        code(&f.new)
                    )
                })
            })
            .collect(),
    );
    section(
        "Beliefs changed",
        r.beliefs
            .iter()
            .map(|b| format!("{}: {} → {}", code(&b.skill), code(&b.old), code(&b.new)))
            .collect(),
    );
    while out.ends_with("\n\n") {
        out.pop();
    }
    out
}

/// The JSON form: the report and `"differs": bool` (keys in name order).
pub fn json(r: &Report) -> String {
    let mut v = serde_json::to_value(r).unwrap_or_default();
    if let Some(o) = v.as_object_mut() {
        o.insert(
            "differs".to_string(),
            serde_json::Value::Bool(r.has_changes()),
        );
    }
    serde_json::to_string_pretty(&v).unwrap_or_default() + "\n"
}
