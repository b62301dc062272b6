//! The pest grammar of record (grammar/hpd.pest): source text → [`File`]
//! plus every syntax error.
//!
//! What it is for: running the grammar, turning its tree into the AST, and
//! turning each recovery node into one diagnostic worded "expected X, found
//! Y". [`super::parse`] calls it for every file the fast path refuses.
//!
//! What it must never do: fail, panic, recurse without bound or take more
//! than linear time on valid input. Errors go into the returned list; the
//! AST holds whatever could be parsed. It knows nothing of the fast path.

use super::ast::*;
use super::error::{SyntaxCode, SyntaxError};
use super::{Parsed, KEYWORDS, NESTING_LIMIT};
use pest::iterators::Pair;
use pest::Parser as _;

#[derive(pest_derive::Parser)]
#[grammar = "../grammar/hpd.pest"]
pub(crate) struct HpdParser;

/// Parse with the pest grammar only (no fast path). Same result as
/// [`super::parse`]; public so tests can check that the two paths agree.
pub fn parse_with_pest(source: &str) -> Parsed {
    let mut errors = Vec::new();
    let text = prepare(source, &mut errors);
    let text: &str = &text;
    let mut cx = Cx { src: text, errors };
    let file = match HpdParser::parse(Rule::file, text) {
        Ok(mut pairs) => match pairs.next() {
            Some(pair) => cx.file(pair),
            None => File::default(),
        },
        // The grammar recovers from any input, so this means pest hit an
        // internal limit. Report it rather than guess.
        Err(e) => {
            let pos = error_pos(&e);
            let (found, span) = found_at(text, pos);
            cx.error(
                SyntaxCode::Syntax,
                format!("could not parse the file, stopped at {found}"),
                span,
                "the parser stopped here".into(),
                "simplify the text around this place".into(),
            );
            File {
                span: Span::new(0, text.len()),
                ..File::default()
            }
        }
    };
    let mut errors = cx.errors;
    errors.sort_by_key(|e| (e.span.start, e.span.end));
    errors.dedup_by(|a, b| a.span.start == b.span.start && a.code == b.code);
    Parsed { file, errors }
}

/// Blank out a leading byte-order mark and parentheses nested deeper than
/// [`NESTING_LIMIT`] (same byte length, so spans stay right), with one
/// error per excursion.
fn prepare<'a>(source: &'a str, errors: &mut Vec<SyntaxError>) -> std::borrow::Cow<'a, str> {
    let bytes = source.as_bytes();
    let mut depth = 0usize;
    let bom = super::bom_len(source);
    let mut blank: Vec<usize> = (0..bom).collect();
    let mut i = bom;
    while i < bytes.len() {
        match bytes[i] {
            b'/' if bytes.get(i + 1) == Some(&b'/') => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'"' => {
                i += 1;
                while i < bytes.len() && bytes[i] != b'"' && bytes[i] != b'\n' {
                    i += 1;
                }
            }
            b'{' | b'}' => depth = 0,
            b'(' => {
                depth += 1;
                if depth > NESTING_LIMIT {
                    if depth == NESTING_LIMIT + 1 {
                        errors.push(SyntaxError {
                            code: SyntaxCode::NestingTooDeep,
                            message: format!("parentheses nested more than {NESTING_LIMIT} deep"),
                            span: Span::new(i, i + 1),
                            label: format!("this `(` is {} deep", NESTING_LIMIT + 1),
                            related: None,
                            help: format!(
                                "flatten the condition: `&` and `|` chains need no \
                                 parentheses, and at most {NESTING_LIMIT} levels are allowed"
                            ),
                        });
                    }
                    blank.push(i);
                }
            }
            b')' if depth > 0 => {
                if depth > NESTING_LIMIT {
                    blank.push(i);
                }
                depth -= 1;
            }
            _ => {}
        }
        i += 1;
    }
    if blank.is_empty() {
        return std::borrow::Cow::Borrowed(source);
    }
    let mut out = bytes.to_vec();
    for b in blank {
        out[b] = b' ';
    }
    // A whole character (the mark) or ASCII bytes were replaced by ASCII,
    // so this stays UTF-8.
    std::borrow::Cow::Owned(String::from_utf8(out).unwrap_or_else(|_| source.to_owned()))
}

/// The span of a pair without the whitespace and comments pest's implicit
/// skip may leave at its end (before an optional part that was absent):
/// from its start to the end of its last real token.
fn span_of(p: &Pair<'_, Rule>) -> Span {
    let start = p.as_span().start();
    let mut cur = p.clone();
    loop {
        let last = cur
            .clone()
            .into_inner()
            .filter(|q| !matches!(q.as_rule(), Rule::COMMENT | Rule::unclosed))
            .last();
        match last {
            Some(q) => cur = q,
            None => return Span::new(start, cur.as_span().end().max(start)),
        }
    }
}

fn error_pos(e: &pest::error::Error<Rule>) -> usize {
    match e.location {
        pest::error::InputLocation::Pos(p) => p,
        pest::error::InputLocation::Span((s, _)) => s,
    }
}

fn is_ident_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// Describe the token at `pos` for a "found ..." message, and its span.
fn found_at(src: &str, pos: usize) -> (String, Span) {
    let pos = pos.min(src.len());
    let rest = src.get(pos..).unwrap_or("");
    let Some(c) = rest.chars().next() else {
        return ("end of file".into(), Span::new(src.len(), src.len()));
    };
    if c == '\n' || rest.starts_with("\r\n") {
        return ("end of line".into(), Span::new(pos, pos));
    }
    if is_ident_char(c) {
        let len = rest.find(|c: char| !is_ident_char(c)).unwrap_or(rest.len());
        let word = &rest[..len];
        let span = Span::new(pos, pos + len);
        if KEYWORDS.contains(&word) {
            return (format!("keyword `{word}`"), span);
        }
        return (format!("`{}`", shorten(word)), span);
    }
    if c == '"' {
        let line_end = rest.find('\n').unwrap_or(rest.len());
        let end = rest[1..line_end]
            .find('"')
            .map(|e| e + 2)
            .unwrap_or(line_end);
        let text = rest[..end].trim_end();
        return (
            format!("`{}`", shorten(text)),
            Span::new(pos, pos + text.len()),
        );
    }
    (format!("`{c}`"), Span::new(pos, pos + c.len_utf8()))
}

fn shorten(s: &str) -> String {
    if s.chars().count() <= 32 {
        return s.to_string();
    }
    let mut out: String = s.chars().take(29).collect();
    out.push_str("...");
    out
}

fn join_or(parts: &[String]) -> String {
    match parts {
        [] => "something else".into(),
        [one] => one.clone(),
        _ => {
            let (last, init) = parts.split_last().unwrap_or((&parts[0], &[]));
            format!("{} or {}", init.join(", "), last)
        }
    }
}

/// What a rule means to a user, for "expected ...". `None`: say nothing
/// (an alternative already described by another rule).
fn describe(rule: Rule) -> Option<&'static str> {
    Some(match rule {
        Rule::item | Rule::probe_top => "an item",
        Rule::probe_clauses => "a clause or `}`",
        Rule::probe_beliefs => "`pre SKILL: COND` or `}`",
        Rule::domain_item | Rule::kw_domain => "`domain`",
        Rule::use_item | Rule::kw_use => "`use`",
        Rule::state_item | Rule::kw_state => "`state`",
        Rule::skill_item | Rule::kw_skill => "`skill`",
        Rule::noise_item | Rule::kw_noise => "`noise`",
        Rule::start_item | Rule::kw_start => "`start`",
        Rule::curriculum_item | Rule::kw_curriculum => "`curriculum`",
        Rule::goal_item | Rule::kw_goal => "`goal`",
        Rule::kw_flip => "`flip`",
        Rule::pre_clause | Rule::kw_pre | Rule::belief => "`pre`",
        Rule::effect_clause | Rule::kw_effect => "`effect`",
        Rule::fail_clause | Rule::kw_fail => "`fail`",
        Rule::plan_clause | Rule::kw_plan => "`plan`",
        Rule::kw_none => "`none`",
        Rule::ident | Rule::literal | Rule::literal_braced | Rule::literal_top => "a name",
        Rule::cond | Rule::conj | Rule::paren => "a condition",
        Rule::goal | Rule::goal_braced => "a goal",
        Rule::probability => "a probability",
        Rule::string => "a quoted path",
        Rule::lbrace => "`{`",
        Rule::rbrace => "`}`",
        Rule::lparen => "`(`",
        Rule::rparen => "`)`",
        Rule::comma => "`,`",
        Rule::amp => "`&`",
        Rule::bar => "`|`",
        Rule::bang => "`!`",
        Rule::colon => "`:`",
        Rule::question => "`?`",
        Rule::EOI => "end of file",
        _ => return None,
    })
}

const ITEM_WORDS: &[&str] = &[
    "`domain`",
    "`use`",
    "`state`",
    "`skill`",
    "`noise`",
    "`start`",
    "`curriculum`",
    "`goal`",
];
const CLAUSE_WORDS: &[&str] = &["`pre`", "`effect`", "`fail`", "`plan`"];

/// Turn pest's expected rules into a short list, folding the keyword sets
/// of items and clauses into one phrase each.
fn expected_list(positives: &[Rule]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for r in positives {
        if let Some(d) = describe(*r) {
            if !out.iter().any(|o| o == d) {
                out.push(d.to_string());
            }
        }
    }
    let fold = |out: &mut Vec<String>, words: &[&str], phrase: &str| {
        let n = words.iter().filter(|w| out.iter().any(|o| o == *w)).count();
        if n >= 2 {
            let at = out
                .iter()
                .position(|o| words.contains(&o.as_str()))
                .unwrap_or(0);
            out.retain(|o| !words.contains(&o.as_str()));
            out.insert(at.min(out.len()), phrase.to_string());
        }
    };
    fold(&mut out, ITEM_WORDS, "an item");
    fold(&mut out, CLAUSE_WORDS, "a clause");
    // An operand of `&`/`|`: a name, `!`, `none` or `(` is a condition.
    if out.iter().any(|o| o == "`(`") && out.iter().any(|o| o == "a name") {
        let at = out.iter().position(|o| o == "a name").unwrap_or(0);
        out.insert(at, "a condition".to_string());
    }
    // "a name" and "a condition" overlap: a condition starts with a name.
    if out.iter().any(|o| o == "a condition") {
        out.retain(|o| o != "a name" && o != "`(`" && o != "`none`" && o != "`!`");
    }
    if out.iter().any(|o| o == "an item") {
        out.retain(|o| o != "end of file");
    }
    out
}

/// Which parser context a recovery node is in, for wording.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Ctx {
    Top,
    SkillBody,
    UseBlock,
}

struct Cx<'a> {
    src: &'a str,
    errors: Vec<SyntaxError>,
}

impl<'a> Cx<'a> {
    fn error(
        &mut self,
        code: SyntaxCode,
        message: String,
        span: Span,
        label: String,
        help: String,
    ) {
        self.errors.push(SyntaxError {
            code,
            message,
            span,
            label,
            related: None,
            help,
        });
    }

    fn text(&self, span: Span) -> &'a str {
        self.src.get(span.start..span.end).unwrap_or("")
    }

    // ------------------------------------------------------------ file

    fn file(&mut self, pair: Pair<'a, Rule>) -> File {
        let span = span_of(&pair);
        let mut items = Vec::new();
        let mut comments = Vec::new();
        for p in pair.clone().into_inner().flatten() {
            if p.as_rule() == Rule::COMMENT {
                let s = span_of(&p);
                let text = p.as_str().strip_prefix("//").unwrap_or(p.as_str());
                let text = text.strip_suffix('\r').unwrap_or(text);
                comments.push(Comment {
                    text: text.to_string(),
                    span: s,
                });
            }
        }
        // Start of the previous item if it parsed without errors: a probe
        // from there can say what could have continued it.
        let mut prev_clean: Option<usize> = None;
        let mut prev_was_junk = false;
        for p in pair.into_inner() {
            match p.as_rule() {
                Rule::item => {
                    let before = self.errors.len();
                    let start = p.as_span().start();
                    if let Some(item) = self.item(p) {
                        items.push(item);
                    }
                    prev_clean = (self.errors.len() == before).then_some(start);
                    prev_was_junk = false;
                }
                Rule::item_junk => {
                    // One error per run of junk lines (the first says it
                    // all), but a line that starts an item is a new error.
                    if !prev_was_junk || starts_with_item_keyword(p.as_str()) {
                        let s = span_of(&p);
                        self.junk_error(Ctx::Top, prev_clean, s);
                    }
                    prev_was_junk = true;
                    prev_clean = None;
                }
                _ => {}
            }
        }
        File {
            items,
            comments,
            span,
        }
    }

    /// Word a recovery node at `junk` with a strict probe parse, started at
    /// `anchor` (the previous clean sibling) or at the junk itself.
    fn junk_error(&mut self, ctx: Ctx, anchor: Option<usize>, junk: Span) {
        let rule = match ctx {
            Ctx::Top => Rule::probe_top,
            Ctx::SkillBody => Rule::probe_clauses,
            Ctx::UseBlock => Rule::probe_beliefs,
        };
        let start = anchor.unwrap_or(junk.start).min(junk.start);
        let slice = self.src.get(start..).unwrap_or("");
        let (pos, positives) = match HpdParser::parse(rule, slice) {
            Err(e) => {
                let pos = start + error_pos(&e);
                let positives = match &e.variant {
                    pest::error::ErrorVariant::ParsingError { positives, .. } => positives.clone(),
                    _ => Vec::new(),
                };
                (pos, positives)
            }
            Ok(_) => (junk.start, vec![rule]),
        };
        // A probe anchored on the previous sibling may stop before the junk
        // (it cannot, for a clean sibling, but stay safe).
        let (pos, positives) = if pos < junk.start {
            (junk.start, vec![rule])
        } else {
            (pos, positives)
        };
        let mut expected = expected_list(&positives);
        if expected.is_empty() {
            expected.push(describe(rule).unwrap_or("something else").to_string());
        }
        let (found, span) = found_at(self.src, pos);
        self.expected_found(ctx, &expected, &found, span);
    }

    fn expected_found(&mut self, ctx: Ctx, expected: &[String], found: &str, span: Span) {
        let wants_name = expected
            .iter()
            .any(|e| e == "a name" || e == "a condition" || e == "a goal");
        if let Some(word) = found
            .strip_prefix("keyword `")
            .and_then(|w| w.strip_suffix('`'))
        {
            // A keyword that can start what comes next here is most likely
            // the next clause or item after something left unfinished,
            // not a misused name.
            let quoted = format!("`{word}`");
            let starts_next = ITEM_WORDS.contains(&quoted.as_str())
                || ctx != Ctx::Top && CLAUSE_WORDS.contains(&quoted.as_str());
            if wants_name && word != "none" && !starts_next {
                self.keyword_as_name(word, span);
                return;
            }
        }
        if found.starts_with("`\"") && !found.ends_with("\"`") {
            self.errors.push(SyntaxError {
                code: SyntaxCode::UnclosedString,
                message: format!("expected a closing `\"`, found {}", "end of line"),
                span,
                label: "this path has no closing `\"`".into(),
                related: None,
                help: "write the path in double quotes on one line: `use \"crafting.hpd\"`".into(),
            });
            return;
        }
        let mut related = None;
        let mut code = SyntaxCode::Syntax;
        if expected.iter().any(|e| e == "`)`") {
            if let Some(open) = unmatched_paren_before(self.src, span.start) {
                code = SyntaxCode::UnclosedParen;
                related = Some((
                    Span::new(open, open + 1),
                    "this `(` is never closed".to_string(),
                ));
            }
        }
        let mut help = help_for(ctx, expected, code);
        if let Some(keyword) = misspelt_keyword(self.text(span), expected) {
            help = format!("did you mean `{keyword}`? {help}");
        }
        let label = format!("expected {} here", join_or(expected));
        self.errors.push(SyntaxError {
            code,
            message: format!("expected {}, found {}", join_or(expected), found),
            span,
            label,
            related,
            help,
        });
    }

    fn keyword_as_name(&mut self, word: &str, span: Span) {
        self.errors.push(SyntaxError {
            code: SyntaxCode::KeywordAsName,
            message: format!("expected a name, found keyword `{word}`"),
            span,
            label: "a reserved keyword cannot be a name".into(),
            related: None,
            help: format!(
                "`{word}` is reserved in .hpd; rename it, for example `{word}_` or `my_{word}`"
            ),
        });
    }

    fn unclosed(&mut self, open: Span, at: Pair<'a, Rule>, what: &str) {
        let (found, span) = found_at(self.src, at.as_span().start());
        self.errors.push(SyntaxError {
            code: SyntaxCode::UnclosedBrace,
            message: format!("expected `}}` to close the {what}, found {found}"),
            span,
            label: "expected `}` before this".into(),
            related: Some((open, "this `{` is never closed".into())),
            help: format!("add `}}` at the end of the {what}"),
        });
    }

    // ------------------------------------------------------------ items

    fn item(&mut self, pair: Pair<'a, Rule>) -> Option<Item> {
        let span = span_of(&pair);
        let inner = pair.into_inner().find(|p| p.as_rule() != Rule::COMMENT)?;
        let kind = match inner.as_rule() {
            Rule::domain_item => ItemKind::Domain(self.name_after_kw(inner)?),
            Rule::use_item => ItemKind::Use(self.use_item(inner)),
            Rule::state_item => ItemKind::State(self.state_item(inner)),
            Rule::skill_item => ItemKind::Skill(self.skill_item(inner)?),
            Rule::noise_item => {
                let p = inner
                    .into_inner()
                    .find(|p| p.as_rule() == Rule::probability)?;
                ItemKind::Noise(self.probability(p))
            }
            Rule::start_item => ItemKind::Start(self.start_item(inner)),
            Rule::curriculum_item => ItemKind::Curriculum(self.curriculum_item(inner)),
            Rule::goal_item => {
                let g = inner.into_inner().find(|p| p.as_rule() == Rule::goal)?;
                ItemKind::Goal(self.goal(g))
            }
            _ => return None,
        };
        Some(Item { kind, span })
    }

    fn name_after_kw(&mut self, pair: Pair<'a, Rule>) -> Option<Ident> {
        let p = pair.into_inner().find(|p| {
            matches!(
                p.as_rule(),
                Rule::ident | Rule::kw_name | Rule::domain_kw_name
            )
        })?;
        Some(self.ident(p))
    }

    /// An identifier, or a keyword used as one (diagnosed, kept).
    fn ident(&mut self, p: Pair<'a, Rule>) -> Ident {
        let span = span_of(&p);
        if matches!(p.as_rule(), Rule::kw_name | Rule::domain_kw_name) {
            self.keyword_as_name(p.as_str(), span);
        }
        Ident {
            name: p.as_str().to_string(),
            span,
        }
    }

    fn probability(&mut self, p: Pair<'a, Rule>) -> Probability {
        let text = p.as_str().to_string();
        Probability {
            value: text.parse::<f64>().unwrap_or(f64::NAN),
            text,
            span: span_of(&p),
        }
    }

    fn use_item(&mut self, pair: Pair<'a, Rule>) -> UsePath {
        let mut out = UsePath {
            path: String::new(),
            span: Span::DUMMY,
            beliefs: Vec::new(),
        };
        for p in pair.into_inner() {
            match p.as_rule() {
                Rule::string => {
                    let s = p.as_str();
                    out.path = s
                        .get(1..s.len().saturating_sub(1))
                        .unwrap_or("")
                        .to_string();
                    out.span = span_of(&p);
                }
                Rule::use_block => out.beliefs = self.use_block(p),
                _ => {}
            }
        }
        out
    }

    fn use_block(&mut self, pair: Pair<'a, Rule>) -> Vec<Belief> {
        let mut beliefs = Vec::new();
        let mut open = Span::DUMMY;
        let mut prev_clean: Option<usize> = None;
        let mut prev_was_junk = false;
        for p in pair.into_inner() {
            match p.as_rule() {
                Rule::lbrace => open = span_of(&p),
                Rule::belief => {
                    let before = self.errors.len();
                    let start = p.as_span().start();
                    if let Some(b) = self.belief(p) {
                        beliefs.push(b);
                    }
                    prev_clean = (self.errors.len() == before).then_some(start);
                    prev_was_junk = false;
                }
                Rule::block_line_junk => {
                    if !prev_was_junk || starts_with_clause_keyword(p.as_str()) {
                        self.junk_error(Ctx::UseBlock, prev_clean, span_of(&p));
                    }
                    prev_was_junk = true;
                    prev_clean = None;
                }
                Rule::unclosed => self.unclosed(open, p, "`use` block"),
                _ => {}
            }
        }
        beliefs
    }

    fn belief(&mut self, pair: Pair<'a, Rule>) -> Option<Belief> {
        let span = span_of(&pair);
        let mut skill = None;
        let mut pre = None;
        for p in pair.into_inner() {
            match p.as_rule() {
                Rule::ident | Rule::kw_name => skill = Some(self.ident(p)),
                Rule::cond => pre = Some(self.cond(p)),
                _ => {}
            }
        }
        Some(Belief {
            skill: skill?,
            pre: pre?,
            span,
        })
    }

    fn state_item(&mut self, pair: Pair<'a, Rule>) -> Vec<Ident> {
        let mut vars = Vec::new();
        self.braced_list(pair, "`state` block", "a variable name", |cx, p| {
            if matches!(p.as_rule(), Rule::ident | Rule::kw_name) {
                vars.push(cx.ident(p));
            }
        });
        vars
    }

    fn start_item(&mut self, pair: Pair<'a, Rule>) -> Vec<Literal> {
        let mut lits = Vec::new();
        self.braced_list(pair, "`start` block", "a literal (`v` or `!v`)", |cx, p| {
            if p.as_rule() == Rule::literal_braced {
                lits.push(cx.literal(p));
            }
        });
        lits
    }

    fn curriculum_item(&mut self, pair: Pair<'a, Rule>) -> Vec<Goal> {
        let mut goals = Vec::new();
        self.braced_list(
            pair,
            "`curriculum` block",
            "a goal (literals joined by `&`)",
            |cx, p| {
                if p.as_rule() == Rule::goal_braced {
                    goals.push(cx.goal(p));
                }
            },
        );
        goals
    }

    /// The shared shape of `state`, `start` and `curriculum`: `{`, elements
    /// separated by `,`, `}`, with element- and block-level recovery.
    fn braced_list(
        &mut self,
        pair: Pair<'a, Rule>,
        what: &str,
        element: &str,
        mut on_elem: impl FnMut(&mut Self, Pair<'a, Rule>),
    ) {
        let mut open = Span::DUMMY;
        let mut after_separator = true;
        let is_goals = what.starts_with("`curriculum`");
        for p in pair.into_inner() {
            match p.as_rule() {
                Rule::lbrace => {
                    open = span_of(&p);
                    after_separator = true;
                }
                Rule::comma => after_separator = true,
                Rule::elem_junk => {
                    let s = span_of(&p);
                    let found = format!("`{}`", shorten(self.text(s).trim()));
                    let span = trim_span(self.src, s);
                    self.list_error(&[element.to_string()], &found, span, element);
                    after_separator = false;
                }
                Rule::block_junk => {
                    let s = span_of(&p);
                    let (found, span) = found_at(self.src, s.start);
                    let expected: Vec<String> = if after_separator {
                        vec![element.to_string(), "`}`".into()]
                    } else if is_goals {
                        vec!["`&`".into(), "`,`".into(), "`}`".into()]
                    } else {
                        vec!["`,`".into(), "`}`".into()]
                    };
                    let text = self.text(s);
                    if is_goals && text.starts_with('&') {
                        // `a & ,`: the `&` wants another literal.
                        let next = s.start + 1 + (text.len() - 1 - text[1..].trim_start().len());
                        let (found, span) = found_at(self.src, next);
                        self.list_error(&["a name".to_string()], &found, span, element);
                    } else if found.starts_with("keyword `") && after_separator {
                        let word = found.trim_start_matches("keyword `").trim_end_matches('`');
                        self.keyword_as_name(word, span);
                    } else {
                        self.list_error(&expected, &found, span, element);
                    }
                    if !self.text(s).ends_with('}') {
                        self.errors.push(SyntaxError {
                            code: SyntaxCode::UnclosedBrace,
                            message: format!("expected `}}` to close the {what}"),
                            span: Span::new(s.end, s.end),
                            label: "expected `}` before this".into(),
                            related: Some((open, "this `{` is never closed".into())),
                            help: format!("add `}}` at the end of the {what}"),
                        });
                    }
                }
                Rule::unclosed => self.unclosed(open, p, what),
                Rule::rbrace | Rule::COMMENT => {}
                Rule::kw_state | Rule::kw_start | Rule::kw_curriculum => {}
                _ => {
                    on_elem(self, p);
                    after_separator = false;
                }
            }
        }
    }

    fn list_error(&mut self, expected: &[String], found: &str, span: Span, element: &str) {
        self.errors.push(SyntaxError {
            code: SyntaxCode::Syntax,
            message: format!("expected {}, found {}", join_or(expected), found),
            span,
            label: format!("expected {} here", join_or(expected)),
            related: None,
            help: format!(
                "separate the entries with `,` (a trailing `,` is fine); each entry is {element}"
            ),
        });
    }

    fn skill_item(&mut self, pair: Pair<'a, Rule>) -> Option<SkillDecl> {
        let span = span_of(&pair);
        let mut name = None;
        let mut clauses = Vec::new();
        let mut open = Span::DUMMY;
        let mut prev_clean: Option<usize> = None;
        let mut prev_was_junk = false;
        for p in pair.into_inner() {
            let rule = p.as_rule();
            match rule {
                Rule::ident | Rule::kw_name => name = Some(self.ident(p)),
                Rule::lbrace => open = span_of(&p),
                Rule::pre_clause | Rule::effect_clause | Rule::fail_clause | Rule::plan_clause => {
                    let before = self.errors.len();
                    let start = p.as_span().start();
                    if let Some(c) = self.clause(p) {
                        clauses.push(c);
                    }
                    prev_clean = (self.errors.len() == before).then_some(start);
                    prev_was_junk = false;
                }
                Rule::block_line_junk => {
                    if !prev_was_junk || starts_with_clause_keyword(p.as_str()) {
                        self.junk_error(Ctx::SkillBody, prev_clean, span_of(&p));
                    }
                    prev_was_junk = true;
                    prev_clean = None;
                }
                Rule::unclosed => self.unclosed(open, p, "skill"),
                _ => {}
            }
        }
        Some(SkillDecl {
            name: name?,
            clauses,
            span,
        })
    }

    fn clause(&mut self, pair: Pair<'a, Rule>) -> Option<Clause> {
        let span = span_of(&pair);
        let rule = pair.as_rule();
        let mut inner = pair.into_inner().filter(|p| p.as_rule() != Rule::COMMENT);
        inner.next(); // the keyword
        let kind = match rule {
            Rule::pre_clause => {
                let p = inner.next()?;
                if p.as_rule() == Rule::question {
                    ClauseKind::Pre(Pre::Unknown(span_of(&p)))
                } else {
                    ClauseKind::Pre(Pre::Known(self.cond(p)))
                }
            }
            Rule::effect_clause => ClauseKind::Effect(
                inner
                    .filter(|p| p.as_rule() == Rule::literal)
                    .map(|p| self.literal(p))
                    .collect(),
            ),
            Rule::fail_clause => ClauseKind::Fail(self.probability(inner.next()?)),
            Rule::plan_clause => ClauseKind::Plan(
                inner
                    .filter(|p| matches!(p.as_rule(), Rule::ident | Rule::kw_name))
                    .map(|p| self.ident(p))
                    .collect(),
            ),
            _ => return None,
        };
        Some(Clause { kind, span })
    }

    // ------------------------------------------------------ conditions

    fn cond(&mut self, pair: Pair<'a, Rule>) -> Cond {
        let span = span_of(&pair);
        let mut conjs: Vec<Cond> = pair
            .into_inner()
            .filter(|p| p.as_rule() == Rule::conj)
            .map(|p| self.conj(p))
            .collect();
        if conjs.len() == 1 {
            if let Some(c) = conjs.pop() {
                return c;
            }
        }
        Cond::Or(conjs, span)
    }

    fn conj(&mut self, pair: Pair<'a, Rule>) -> Cond {
        let span = span_of(&pair);
        let mut atoms: Vec<Cond> = pair
            .into_inner()
            .filter(|p| matches!(p.as_rule(), Rule::kw_none | Rule::paren | Rule::literal))
            .map(|p| self.atom(p))
            .collect();
        if atoms.len() == 1 {
            if let Some(a) = atoms.pop() {
                return a;
            }
        }
        Cond::And(atoms, span)
    }

    fn atom(&mut self, p: Pair<'a, Rule>) -> Cond {
        let span = span_of(&p);
        match p.as_rule() {
            Rule::kw_none => Cond::None(span),
            Rule::paren => {
                let inner = p.into_inner().find(|q| q.as_rule() == Rule::cond);
                match inner {
                    Some(c) => Cond::Paren(Box::new(self.cond(c)), span),
                    None => Cond::None(span),
                }
            }
            _ => Cond::Lit(self.literal(p)),
        }
    }

    fn literal(&mut self, pair: Pair<'a, Rule>) -> Literal {
        let span = span_of(&pair);
        let mut positive = true;
        let mut var = Ident {
            name: String::new(),
            span,
        };
        for p in pair.into_inner() {
            match p.as_rule() {
                Rule::bang => positive = false,
                Rule::ident | Rule::kw_name => var = self.ident(p),
                _ => {}
            }
        }
        Literal {
            var,
            positive,
            span,
        }
    }

    fn goal(&mut self, pair: Pair<'a, Rule>) -> Goal {
        let span = span_of(&pair);
        let literals = pair
            .into_inner()
            .filter(|p| matches!(p.as_rule(), Rule::literal_top | Rule::literal_braced))
            .map(|p| self.literal(p))
            .collect();
        Goal { literals, span }
    }
}

fn starts_with_item_keyword(text: &str) -> bool {
    let word = text.split(|c: char| !is_ident_char(c)).next().unwrap_or("");
    matches!(
        word,
        "domain" | "use" | "state" | "skill" | "noise" | "start" | "curriculum" | "goal"
    )
}

fn starts_with_clause_keyword(text: &str) -> bool {
    let word = text.split(|c: char| !is_ident_char(c)).next().unwrap_or("");
    matches!(word, "pre" | "effect" | "fail" | "plan")
}

fn trim_span(src: &str, s: Span) -> Span {
    let text = src.get(s.start..s.end).unwrap_or("");
    let lead = text.len() - text.trim_start().len();
    let trail = text.len() - text.trim_end().len();
    if lead + trail >= text.len() {
        return s;
    }
    Span::new(s.start + lead, s.end - trail)
}

/// The innermost `(` before `pos` that has no `)` before `pos`, within the
/// current block (stops at `{` or `}`).
fn unmatched_paren_before(src: &str, pos: usize) -> Option<usize> {
    let bytes = src.as_bytes();
    let mut depth = 0usize;
    let mut i = pos.min(bytes.len());
    while i > 0 {
        i -= 1;
        match bytes[i] {
            b')' => depth += 1,
            b'(' if depth == 0 => return Some(i),
            b'(' => depth -= 1,
            b'{' | b'}' => return None,
            _ => {}
        }
    }
    None
}

/// The keyword a word found where keywords were expected is most likely
/// a typo of (`efect` for `effect`, `curriculm` for `curriculum`).
fn misspelt_keyword(word: &str, expected: &[String]) -> Option<&'static str> {
    if word.is_empty() || !word.chars().all(is_ident_char) || KEYWORDS.contains(&word) {
        return None;
    }
    let unquote = |w: &&'static str| w.trim_matches('`');
    let mut candidates: Vec<&'static str> = Vec::new();
    for e in expected {
        match e.as_str() {
            "an item" => candidates.extend(ITEM_WORDS.iter().map(unquote)),
            "a clause" | "a clause or `}`" => candidates.extend(CLAUSE_WORDS.iter().map(unquote)),
            "`pre SKILL: COND` or `}`" => candidates.push("pre"),
            other => {
                if let Some(k) = KEYWORDS.iter().find(|k| other == format!("`{k}`")) {
                    candidates.push(k);
                }
            }
        }
    }
    super::suggest::closest(word, candidates.iter().copied())
}

fn help_for(ctx: Ctx, expected: &[String], code: SyntaxCode) -> String {
    let has = |s: &str| expected.iter().any(|e| e == s);
    if code == SyntaxCode::UnclosedParen {
        return "add `)` to close the group".into();
    }
    if has("a probability") {
        return "a probability is a decimal literal such as `0.2`, `1` or `0`".into();
    }
    if has("a quoted path") {
        return "write the path in double quotes: `use \"crafting.hpd\"`".into();
    }
    if has("a condition") {
        return "a condition is literals (`v`, `!v`) joined by `&` and `|`, with \
                parentheses for grouping, or `none`"
            .into();
    }
    if has("`(`") {
        return "a condition is literals (`v`, `!v`) joined by `&` and `|`, with \
                parentheses for grouping, or `none`"
            .into();
    }
    if has("a name") {
        return "names are letters, digits and `_`, not starting with a digit".into();
    }
    match ctx {
        Ctx::Top => "each item starts with `domain`, `use`, `state`, `skill`, `noise`, \
                     `start`, `curriculum` or `goal`"
            .into(),
        Ctx::SkillBody => "a skill holds clauses `pre COND`, `effect LITERALS`, `fail P` and \
                           `plan S1, S2`, and ends with `}`"
            .into(),
        Ctx::UseBlock => "a `use` block holds beliefs `pre SKILL: COND` and ends with `}`".into(),
    }
}
