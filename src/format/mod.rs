//! Stage `format`: AST → canonical `.hpd` text (`hpdc fmt`, and export).
//!
//! What it is for: the one printer of the language. [`print`] writes any
//! [`ast::File`] (parsed, or built by export with dummy spans and no
//! comments) in the canonical form of docs/language.md; [`format_source`]
//! is `hpdc fmt`: parse, refuse on syntax errors, print keeping comments
//! and blank lines where the user had them.
//!
//! What it must never do: drop a comment, reorder items, depend on hash
//! order, time or addresses, or produce text that parses differently from
//! the tree it was given (beyond the canonical clause order).
//!
//! Canonical form, in short: four-space indent; a skill's clauses one per
//! line in the order `pre`, `effect`, `fail`, `plan`, keywords padded to
//! the longest one in the skill; a skill with exactly one clause and no
//! comments stays on one line if it fits in [`WIDTH`] columns; braced lists
//! stay on one line if they fit, else fill lines of four-space-indented
//! entries, each line ending in `,`; a `pre` too long for a line breaks
//! before each `|` of a disjunction, or fills lines after the `&`s of a
//! conjunction; comments stay before the node they
//! preceded, or at the end of the line they ended; at most one blank line
//! between top-level items (kept where the source had one); one trailing
//! newline.

use crate::syntax::ast::{self, ClauseKind, Cond, Item, ItemKind, Literal, Pre, Span};
use crate::syntax::{self, SyntaxError};

/// Lines longer than this are broken where the form allows.
pub const WIDTH: usize = 80;
const INDENT: &str = "    ";

/// Print a file in canonical form. Comments are placed by their spans,
/// each on its own line; blank lines between items follow a fixed rule
/// (none between consecutive one-line items of the same kind, one
/// elsewhere). Use [`format_source`] to keep a source's layout choices.
pub fn print(file: &ast::File) -> String {
    Printer::new(file, None).run()
}

/// Print a parsed file, using its source to keep comments at line ends
/// and blank lines between items where the user had them.
pub fn print_with_source(file: &ast::File, source: &str) -> String {
    Printer::new(file, Some(source)).run()
}

/// The identity of a domain as export records it and `hpdc check` and
/// `hpdc diff` compare it: FNV-1a (64 bits) of [`print`] of the file with
/// its comments removed, as `fnv1a64:` and 16 hex digits. Layout and
/// comment edits do not change it; any edit to what the file declares
/// does. FNV-1a because it is a dozen lines, needs no crate and gives the
/// same value on every platform and release (not a security hash: it
/// tells versions apart, it does not protect against forgery).
pub fn fingerprint(file: &ast::File) -> String {
    let bare = ast::File {
        comments: Vec::new(),
        ..file.clone()
    };
    let mut printer = Printer::new(&bare, None);
    printer.break_and = false;
    format!(
        "fnv1a64:{:016x}",
        crate::ir::hash::fnv1a64(printer.run().as_bytes())
    )
}

/// The word before the fingerprint in an exported library's `// Domain:`
/// header line (`export::header` writes it, [`recorded_fingerprint`]
/// reads it).
pub const FINGERPRINT_LABEL: &str = "fingerprint ";

/// The domain fingerprint a library's header records (`// Domain: PATH
/// (fingerprint fnv1a64:…, …)`), with the comment's span; `None` for a
/// file without one (hand-written libraries, domains).
pub fn recorded_fingerprint(comments: &[ast::Comment]) -> Option<(String, Span)> {
    comments.iter().find_map(|c| {
        let rest = c.text.trim().strip_prefix("Domain:")?;
        let at = rest.find(FINGERPRINT_LABEL)? + FINGERPRINT_LABEL.len();
        let value: String = rest[at..]
            .chars()
            .take_while(|ch| ch.is_ascii_alphanumeric() || *ch == ':')
            .collect();
        value.starts_with("fnv1a64:").then_some((value, c.span))
    })
}

/// `hpdc fmt` on a string: the canonical form, or every syntax error.
pub fn format_source(source: &str) -> Result<String, Vec<SyntaxError>> {
    let parsed = syntax::parse(source);
    if !parsed.errors.is_empty() {
        return Err(parsed.errors);
    }
    Ok(print_with_source(&parsed.file, source))
}

/// A condition as `.hpd` text (`a & !b | c`, `none`).
pub fn cond(c: &Cond) -> String {
    let mut s = String::new();
    write_cond(&mut s, c, false);
    s
}

/// A literal as `.hpd` text (`v`, `!v`).
pub fn literal(l: &Literal) -> String {
    if l.positive {
        l.var.name.clone()
    } else {
        format!("!{}", l.var.name)
    }
}

/// A goal (conjunction of literals) as `.hpd` text.
pub fn goal(g: &ast::Goal) -> String {
    g.literals
        .iter()
        .map(literal)
        .collect::<Vec<_>>()
        .join(" & ")
}

fn write_cond(out: &mut String, c: &Cond, in_and: bool) {
    match c {
        Cond::None(_) => out.push_str("none"),
        Cond::Lit(l) => out.push_str(&literal(l)),
        Cond::Paren(inner, _) => {
            out.push('(');
            write_cond(out, inner, false);
            out.push(')');
        }
        Cond::And(cs, _) => {
            if cs.is_empty() {
                out.push_str("none");
            }
            for (i, x) in cs.iter().enumerate() {
                if i > 0 {
                    out.push_str(" & ");
                }
                write_cond(out, x, true);
            }
        }
        Cond::Or(cs, _) => {
            // An `|` under an `&` needs parentheses to keep its meaning
            // (only built trees can have one; parsed ones carry `Paren`).
            if in_and {
                out.push('(');
            }
            if cs.is_empty() {
                out.push_str("none");
            }
            for (i, x) in cs.iter().enumerate() {
                if i > 0 {
                    out.push_str(" | ");
                }
                write_cond(out, x, false);
            }
            if in_and {
                out.push(')');
            }
        }
    }
}

fn probability(p: &ast::Probability) -> String {
    if p.text.is_empty() {
        format!("{}", p.value)
    } else {
        p.text.clone()
    }
}

fn clause_keyword(k: &ClauseKind) -> &'static str {
    match k {
        ClauseKind::Pre(_) => "pre",
        ClauseKind::Effect(_) => "effect",
        ClauseKind::Fail(_) => "fail",
        ClauseKind::Plan(_) => "plan",
    }
}

fn clause_rank(k: &ClauseKind) -> u8 {
    match k {
        ClauseKind::Pre(_) => 0,
        ClauseKind::Effect(_) => 1,
        ClauseKind::Fail(_) => 2,
        ClauseKind::Plan(_) => 3,
    }
}

/// One list entry: its text and where it was.
struct Entry {
    text: String,
    span: Span,
}

struct Printer<'a> {
    src: Option<&'a str>,
    file: &'a ast::File,
    /// Next comment of `file.comments` not yet printed.
    next_comment: usize,
    out: String,
    /// Whether a conjunction too long for a line is broken at its `&`s.
    /// Off for [`fingerprint`]: the breaking came after fingerprints were
    /// recorded in exported libraries, and a layout change must not change
    /// a domain's identity.
    break_and: bool,
}

impl<'a> Printer<'a> {
    fn new(file: &'a ast::File, src: Option<&'a str>) -> Self {
        Printer {
            src,
            file,
            next_comment: 0,
            out: String::new(),
            break_and: true,
        }
    }

    fn run(mut self) -> String {
        let file = self.file;
        // End of the last top-level thing printed (item or comment line),
        // and (one-line, kind) of the last item, for the blank-line rules.
        let mut prev_end: Option<usize> = None;
        let mut prev_item: Option<(bool, u8)> = None;
        for item in &file.items {
            let kind = item_rank(item);
            let one_line = self.is_one_line_item(item);
            let mut first = true;
            while let Some(c) = file.comments.get(self.next_comment) {
                if c.span.start >= item.span.start {
                    break;
                }
                let blank = match (self.src, prev_end) {
                    (Some(src), Some(end)) => has_blank_line(src, end, c.span.start),
                    (None, Some(_)) => first,
                    _ => false,
                };
                if blank {
                    self.out.push('\n');
                }
                self.leading_comments(c.span.end, "", true);
                prev_end = Some(c.span.end);
                first = false;
            }
            let blank = match (self.src, prev_end) {
                (Some(src), Some(end)) => has_blank_line(src, end, item.span.start),
                (None, Some(_)) if first => {
                    !matches!(prev_item, Some((true, k)) if one_line && k == kind)
                }
                _ => false,
            };
            if blank {
                self.out.push('\n');
            }
            self.item(item);
            self.trailing_comment(item.span.end);
            self.out.push('\n');
            prev_end = Some(self.last_top_end(item.span).end);
            prev_item = Some((one_line, kind));
        }
        // Comments after the last item.
        while let Some(c) = file.comments.get(self.next_comment) {
            let blank = match (self.src, prev_end) {
                (Some(src), Some(end)) => has_blank_line(src, end, c.span.start),
                _ => false,
            };
            if blank {
                self.out.push('\n');
            }
            self.leading_comments(c.span.end, "", true);
            prev_end = Some(c.span.end);
        }
        // One trailing newline, none for an empty file.
        while self.out.ends_with("\n\n") {
            self.out.pop();
        }
        if self.out == "\n" {
            self.out.clear();
        }
        self.out
    }

    /// End of the last thing printed for an item: its trailing comment if
    /// one was taken, else the item.
    fn last_top_end(&self, item: Span) -> Span {
        if self.next_comment > 0 {
            let c = &self.file.comments[self.next_comment - 1];
            if c.span.start >= item.end {
                return c.span;
            }
        }
        item
    }

    fn has_comments_within(&self, span: Span) -> bool {
        self.file.comments[self.next_comment..]
            .iter()
            .take_while(|c| c.span.start < span.end)
            .any(|c| c.span.start >= span.start)
    }

    /// Print every unprinted comment that starts before `before`, each on
    /// its own line at `indent`. `at_line_start`: the output is at the
    /// start of a line already.
    fn leading_comments(&mut self, before: usize, indent: &str, at_line_start: bool) -> bool {
        let mut printed = false;
        while let Some(c) = self.file.comments.get(self.next_comment) {
            if c.span.start >= before {
                break;
            }
            if !at_line_start && !printed {
                self.out.push('\n');
            }
            self.out.push_str(indent);
            self.out.push_str("//");
            self.out.push_str(c.text.trim_end());
            self.out.push('\n');
            self.next_comment += 1;
            printed = true;
        }
        printed
    }

    /// If the next comment sits on the same source line right after
    /// `end`, append it to the current line. Needs the source.
    fn trailing_comment(&mut self, end: usize) -> bool {
        let Some(src) = self.src else { return false };
        let Some(c) = self.file.comments.get(self.next_comment) else {
            return false;
        };
        if c.span.start < end {
            return false;
        }
        let between = src.get(end..c.span.start).unwrap_or("\n");
        if between.contains('\n') || !between.trim().is_empty() && !only_punct(between) {
            return false;
        }
        self.out.push_str(" //");
        self.out.push_str(c.text.trim_end());
        self.next_comment += 1;
        true
    }

    fn is_one_line_item(&self, item: &Item) -> bool {
        match &item.kind {
            ItemKind::Domain(_) | ItemKind::Noise(_) | ItemKind::Goal(_) => true,
            ItemKind::Use(u) => u.beliefs.is_empty(),
            ItemKind::Skill(s) => s.clauses.len() <= 1,
            _ => false,
        }
    }

    // ------------------------------------------------------------ items

    fn item(&mut self, item: &Item) {
        match &item.kind {
            ItemKind::Domain(name) => {
                self.out.push_str("domain ");
                self.out.push_str(&name.name);
            }
            ItemKind::Use(u) => {
                self.out.push_str("use \"");
                self.out.push_str(&u.path);
                self.out.push('"');
                if !u.beliefs.is_empty() {
                    self.out.push_str(" {");
                    // A comment at the end of the path's line, or of the
                    // `{` line, ends the `{` line: canonical either way, so
                    // a second pass leaves it there.
                    if !self.trailing_comment(u.span.end) {
                        self.trailing_comment_after_open(u.span.end);
                    }
                    self.out.push('\n');
                    for b in &u.beliefs {
                        self.leading_comments(b.span.start, INDENT, true);
                        self.out.push_str(INDENT);
                        self.out.push_str("pre ");
                        self.out.push_str(&b.skill.name);
                        self.out.push_str(": ");
                        let c = cond(&b.pre);
                        self.out.push_str(&c);
                        self.trailing_comment(b.span.end);
                        self.out.push('\n');
                    }
                    self.leading_comments(item.span.end, INDENT, true);
                    self.out.push('}');
                }
            }
            ItemKind::State(vars) => {
                let entries = vars
                    .iter()
                    .map(|v| Entry {
                        text: v.name.clone(),
                        span: v.span,
                    })
                    .collect();
                self.braced_list("state", entries, item.span);
            }
            ItemKind::Start(lits) => {
                let entries = lits
                    .iter()
                    .map(|l| Entry {
                        text: literal(l),
                        span: l.span,
                    })
                    .collect();
                self.braced_list("start", entries, item.span);
            }
            ItemKind::Curriculum(goals) => {
                let entries = goals
                    .iter()
                    .map(|g| Entry {
                        text: goal(g),
                        span: g.span,
                    })
                    .collect();
                self.braced_list("curriculum", entries, item.span);
            }
            ItemKind::Noise(p) => {
                self.out.push_str("noise flip ");
                self.out.push_str(&probability(p));
            }
            ItemKind::Goal(g) => {
                self.out.push_str("goal ");
                self.out.push_str(&goal(g));
            }
            ItemKind::Skill(s) => self.skill(s),
        }
    }

    /// `KW { a, b, c }` on one line if it fits and holds no comment, else
    /// filled lines ending in `,`.
    fn braced_list(&mut self, kw: &str, entries: Vec<Entry>, span: Span) {
        let inner: Vec<&str> = entries.iter().map(|e| e.text.as_str()).collect();
        let one = if inner.is_empty() {
            format!("{kw} {{}}")
        } else {
            format!("{kw} {{ {} }}", inner.join(", "))
        };
        if one.len() <= WIDTH && !self.has_comments_within(span) {
            self.out.push_str(&one);
            return;
        }
        self.out.push_str(kw);
        self.out.push_str(" {");
        // A comment right after `{` on its line stays there.
        self.trailing_comment_after_open(span.start);
        self.out.push('\n');
        self.fill(&entries, INDENT, INDENT.len());
        self.leading_comments(span.end, INDENT, true);
        self.out.push('}');
    }

    /// A comment on the same line as an opening `{` (searched from `from`).
    fn trailing_comment_after_open(&mut self, from: usize) {
        let Some(src) = self.src else { return };
        let Some(c) = self.file.comments.get(self.next_comment) else {
            return;
        };
        let Some(text) = src.get(from..c.span.start) else {
            return;
        };
        if let Some(brace) = text.find('{') {
            let after = &text[brace + 1..];
            if !after.contains('\n') && after.trim().is_empty() {
                self.out.push_str(" //");
                self.out.push_str(c.text.trim_end());
                self.next_comment += 1;
            }
        }
    }

    /// Fill lines with entries, each followed by `,`; a leading comment
    /// starts a new line, a trailing one ends the line. The output is at
    /// the start of a line on entry and on exit.
    fn fill(&mut self, entries: &[Entry], indent: &str, indent_width: usize) {
        let mut col = 0usize; // 0: nothing on the current line yet
        for e in entries {
            if self
                .file
                .comments
                .get(self.next_comment)
                .is_some_and(|c| c.span.start < e.span.start)
            {
                if col > 0 {
                    self.out.push('\n');
                    col = 0;
                }
                self.leading_comments(e.span.start, indent, true);
            }
            let piece = e.text.len() + 1; // with the comma
            if col > 0 && col + 1 + piece > WIDTH {
                self.out.push('\n');
                col = 0;
            }
            if col == 0 {
                self.out.push_str(indent);
                col = indent_width;
            } else {
                self.out.push(' ');
                col += 1;
            }
            self.out.push_str(&e.text);
            self.out.push(',');
            col += piece;
            if self.trailing_comment_after_entry(e.span.end) {
                self.out.push('\n');
                col = 0;
            }
        }
        if col > 0 {
            self.out.push('\n');
        }
    }

    /// A trailing comment after a list entry, allowing the entry's comma
    /// in between.
    fn trailing_comment_after_entry(&mut self, end: usize) -> bool {
        self.trailing_comment(end)
    }

    // ----------------------------------------------------------- skills

    fn skill(&mut self, s: &ast::SkillDecl) {
        let mut order: Vec<&ast::Clause> = s.clauses.iter().collect();
        order.sort_by_key(|c| clause_rank(&c.kind)); // stable: keeps duplicates in order
        let head = format!("skill {} {{", s.name.name);
        if order.is_empty() && !self.has_comments_within(s.span) {
            self.out.push_str(&head);
            self.out.push('}');
            return;
        }
        if order.len() == 1 && !self.has_comments_within(s.span) {
            let line = format!("{head} {} }}", self.clause_text(order[0], 0));
            if line.len() <= WIDTH && !line.contains('\n') {
                self.out.push_str(&line);
                return;
            }
        }
        let pad = order
            .iter()
            .map(|c| clause_keyword(&c.kind).len())
            .max()
            .unwrap_or(0);
        self.out.push_str(&head);
        self.trailing_comment_after_open(s.span.start);
        self.out.push('\n');
        // Render each clause with its comments in source order (so every
        // comment goes with the clause it was written at), then emit the
        // blocks in canonical order.
        let mut blocks: Vec<(u8, String)> = Vec::with_capacity(s.clauses.len());
        for c in &s.clauses {
            let saved = std::mem::take(&mut self.out);
            self.leading_comments(c.span.start, INDENT, true);
            self.out.push_str(INDENT);
            let text = self.clause_text(c, pad);
            self.out.push_str(&text);
            self.trailing_comment(c.span.end);
            self.out.push('\n');
            // Comments inside the clause (in a condition or list) follow it.
            self.leading_comments(c.span.end, INDENT, true);
            let block = std::mem::replace(&mut self.out, saved);
            blocks.push((clause_rank(&c.kind), block));
        }
        blocks.sort_by_key(|b| b.0); // stable: duplicates keep their order
        for (_, block) in blocks {
            self.out.push_str(&block);
        }
        self.leading_comments(s.span.end, INDENT, true);
        self.out.push('}');
    }

    /// A clause's text, its keyword padded to `pad`; broken over lines
    /// (continuations indented twice) when longer than [`WIDTH`].
    fn clause_text(&self, c: &ast::Clause, pad: usize) -> String {
        let kw = clause_keyword(&c.kind);
        let head = format!("{kw:<pad$} ", pad = pad.max(kw.len()));
        let continuation = format!("{INDENT}{INDENT}");
        match &c.kind {
            ClauseKind::Pre(Pre::Unknown(_)) => format!("{head}?"),
            ClauseKind::Pre(Pre::Known(cd)) => {
                let one = format!("{head}{}", cond(cd));
                match cd {
                    Cond::Or(parts, _) if INDENT.len() + one.len() > WIDTH => {
                        let mut s = head.clone();
                        for (i, p) in parts.iter().enumerate() {
                            if i > 0 {
                                s.push('\n');
                                s.push_str(&continuation);
                                s.push_str("| ");
                            }
                            s.push_str(&cond(p));
                        }
                        s
                    }
                    Cond::And(parts, _)
                        if self.break_and
                            && parts.len() > 1
                            && INDENT.len() + one.len() > WIDTH =>
                    {
                        let items = parts
                            .iter()
                            .map(|p| {
                                let mut s = String::new();
                                write_cond(&mut s, p, true);
                                s
                            })
                            .collect();
                        and_clause(&head, items, &continuation)
                    }
                    _ => one,
                }
            }
            ClauseKind::Effect(lits) => {
                list_clause(&head, lits.iter().map(literal).collect(), &continuation)
            }
            ClauseKind::Fail(p) => format!("{head}{}", probability(p)),
            ClauseKind::Plan(steps) => list_clause(
                &head,
                steps.iter().map(|s| s.name.clone()).collect(),
                &continuation,
            ),
        }
    }
}

/// `head a & b & c` filled over continuation lines, each broken line
/// ending in `&` (a long conjunction: a learned `pre`, a generated domain's).
fn and_clause(head: &str, items: Vec<String>, continuation: &str) -> String {
    let mut s = head.to_string();
    let mut col = INDENT.len() + head.len();
    let last = items.len().saturating_sub(1);
    for (i, it) in items.into_iter().enumerate() {
        let piece = it.len() + if i < last { 2 } else { 0 };
        if i > 0 {
            if col + 1 + piece > WIDTH {
                s.push('\n');
                s.push_str(continuation);
                col = continuation.len();
            } else {
                s.push(' ');
                col += 1;
            }
        }
        s.push_str(&it);
        if i < last {
            s.push_str(" &");
        }
        col += piece;
    }
    s
}

/// `head a, b, c` on one line if it fits (after the body indent), else
/// filled continuation lines, every line ending in `,`.
fn list_clause(head: &str, items: Vec<String>, continuation: &str) -> String {
    let one = format!("{head}{}", items.join(", "));
    if INDENT.len() + one.len() <= WIDTH {
        return one;
    }
    let mut s = head.to_string();
    let mut col = INDENT.len() + head.len();
    let mut first_on_line = true;
    for it in items {
        let piece = it.len() + 1;
        if !first_on_line && col + 1 + piece > WIDTH {
            s.push('\n');
            s.push_str(continuation);
            col = continuation.len();
            first_on_line = true;
        }
        if !first_on_line {
            s.push(' ');
            col += 1;
        }
        s.push_str(&it);
        s.push(',');
        col += piece;
        first_on_line = false;
    }
    s
}

fn item_rank(item: &Item) -> u8 {
    match item.kind {
        ItemKind::Domain(_) => 0,
        ItemKind::Use(_) => 1,
        ItemKind::State(_) => 2,
        ItemKind::Skill(_) => 3,
        ItemKind::Noise(_) => 4,
        ItemKind::Start(_) => 5,
        ItemKind::Curriculum(_) => 6,
        ItemKind::Goal(_) => 7,
    }
}

/// Text between two nodes that holds only list punctuation (`,`), so a
/// comment after `a,` still counts as trailing `a`.
fn only_punct(s: &str) -> bool {
    s.chars()
        .all(|c| c == ',' || c == ' ' || c == '\t' || c == '\r')
}

fn has_blank_line(src: &str, from: usize, to: usize) -> bool {
    // Only whitespace lies between two top-level things (comments are
    // things of their own), so two newlines mean a blank line.
    let text = src.get(from.min(to)..to).unwrap_or("");
    text.bytes().filter(|&b| b == b'\n').count() >= 2
}
