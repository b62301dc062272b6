//! A fast path for error-free files: a hand-written recursive-descent
//! reader of exactly the language of grammar/hpd.pest.
//!
//! What it is for: speed. pest builds a token queue with a pair per token
//! and tracks failed attempts; on a 100,000-skill file that costs about a
//! second, ten times the budget of `hpdc check`. This reader makes one pass
//! over the bytes and builds the AST directly.
//!
//! What it must never do: accept anything the grammar rejects, or build a
//! different tree. On the first thing it does not like it gives up
//! (`None`) and the pest grammar, the language of record, parses the file
//! and words the errors. tests/it/syntax.rs (every fixture and example),
//! tests/it/no_panic.rs (random mutations) and the `parse_fmt` fuzz target
//! check that both paths build the same tree, spans and comments included.

use super::ast::*;
use super::{KEYWORDS, NESTING_LIMIT};

/// The AST of `src` if it is a file without syntax errors (and without
/// anything else the fast path leaves to pest), else `None`.
pub fn parse_fast(src: &str) -> Option<File> {
    let mut p = Reader {
        src,
        s: src.as_bytes(),
        i: super::bom_len(src),
        comments: Vec::new(),
        depth: 0,
    };
    let mut items = Vec::new();
    p.ws();
    while p.i < p.s.len() {
        items.push(p.item()?);
        p.ws();
    }
    Some(File {
        items,
        comments: p.comments,
        span: Span::new(0, src.len()),
    })
}

fn is_ident_start(b: u8) -> bool {
    b.is_ascii_alphabetic() || b == b'_'
}

fn is_ident_char(b: u8) -> bool {
    b.is_ascii_alphanumeric() || b == b'_'
}

fn is_keyword(w: &str) -> bool {
    KEYWORDS.contains(&w)
}

struct Reader<'a> {
    src: &'a str,
    s: &'a [u8],
    i: usize,
    comments: Vec<Comment>,
    depth: usize,
}

impl<'a> Reader<'a> {
    /// pest's implicit whitespace: blanks and `//` comments (kept).
    fn ws(&mut self) {
        loop {
            while self.i < self.s.len() && matches!(self.s[self.i], b' ' | b'\t' | b'\r' | b'\n') {
                self.i += 1;
            }
            if self.s[self.i..].starts_with(b"//") {
                let start = self.i;
                while self.i < self.s.len() && self.s[self.i] != b'\n' {
                    self.i += 1;
                }
                let raw = &self.src[start + 2..self.i];
                let text = raw.strip_suffix('\r').unwrap_or(raw);
                self.comments.push(Comment {
                    text: text.to_string(),
                    span: Span::new(start, self.i),
                });
            } else {
                return;
            }
        }
    }

    /// A place to come back to; comments read after it are forgotten on
    /// [`Reader::reset`], so that no comment is recorded twice.
    fn mark(&self) -> (usize, usize) {
        (self.i, self.comments.len())
    }

    fn reset(&mut self, m: (usize, usize)) {
        self.i = m.0;
        self.comments.truncate(m.1);
    }

    fn peek(&self) -> Option<u8> {
        self.s.get(self.i).copied()
    }

    fn eat(&mut self, b: u8) -> Option<Span> {
        if self.peek() == Some(b) {
            self.i += 1;
            Some(Span::new(self.i - 1, self.i))
        } else {
            None
        }
    }

    /// The word at the cursor, without consuming it.
    fn peek_word(&self) -> Option<(&'a str, Span)> {
        let start = self.i;
        if !self.s.get(start).copied().is_some_and(is_ident_start) {
            return None;
        }
        let mut end = start + 1;
        while end < self.s.len() && is_ident_char(self.s[end]) {
            end += 1;
        }
        Some((&self.src[start..end], Span::new(start, end)))
    }

    fn keyword(&mut self, kw: &str) -> Option<Span> {
        let (w, span) = self.peek_word()?;
        if w != kw {
            return None;
        }
        self.i = span.end;
        Some(span)
    }

    /// A name that is not a keyword.
    fn ident(&mut self) -> Option<Ident> {
        let (w, span) = self.peek_word()?;
        if is_keyword(w) {
            return None;
        }
        self.i = span.end;
        Some(Ident {
            name: w.to_string(),
            span,
        })
    }

    /// Is a name (not a keyword) next?
    fn ident_next(&self) -> bool {
        matches!(self.peek_word(), Some((w, _)) if !is_keyword(w))
    }

    fn literal(&mut self) -> Option<Literal> {
        let start = self.i;
        let positive = self.eat(b'!').is_none();
        if !positive {
            self.ws();
        }
        let var = self.ident()?;
        Some(Literal {
            span: Span::new(start, var.span.end),
            var,
            positive,
        })
    }

    fn literal_next(&self) -> bool {
        self.peek() == Some(b'!') || self.ident_next()
    }

    fn probability(&mut self) -> Option<Probability> {
        let start = self.i;
        if self.peek() == Some(b'-') {
            self.i += 1;
        }
        let digits = |r: &mut Self| {
            let from = r.i;
            while r.peek().is_some_and(|b| b.is_ascii_digit()) {
                r.i += 1;
            }
            r.i > from
        };
        if !digits(self) {
            return None;
        }
        if self.peek() == Some(b'.') && self.s.get(self.i + 1).is_some_and(|b| b.is_ascii_digit()) {
            self.i += 1;
            digits(self);
        }
        let text = &self.src[start..self.i];
        Some(Probability {
            value: text.parse::<f64>().ok()?,
            text: text.to_string(),
            span: Span::new(start, self.i),
        })
    }

    /// `a & b & c`: literals joined by `&`.
    fn goal(&mut self) -> Option<Goal> {
        let first = self.literal()?;
        let start = first.span.start;
        let mut end = first.span.end;
        let mut literals = vec![first];
        loop {
            let save = self.mark();
            self.ws();
            if self.eat(b'&').is_none() {
                self.reset(save);
                break;
            }
            self.ws();
            let l = self.literal()?;
            end = l.span.end;
            literals.push(l);
        }
        Some(Goal {
            literals,
            span: Span::new(start, end),
        })
    }

    fn cond(&mut self) -> Option<Cond> {
        let mut first = Some(self.conj()?);
        // Most conditions have one operand: allocate a list only for two.
        let mut parts: Vec<Cond> = Vec::new();
        loop {
            let save = self.mark();
            self.ws();
            if self.eat(b'|').is_none() {
                self.reset(save);
                break;
            }
            self.ws();
            let next = self.conj()?;
            if let Some(f) = first.take() {
                parts.reserve(4);
                parts.push(f);
            }
            parts.push(next);
        }
        if let Some(f) = first {
            return Some(f);
        }
        let start = parts.first().map(|c| c.span().start).unwrap_or(0);
        let end = parts.last().map(|c| c.span().end).unwrap_or(start);
        Some(Cond::Or(parts, Span::new(start, end)))
    }

    fn conj(&mut self) -> Option<Cond> {
        let mut first = Some(self.atom()?);
        // Most conditions have one operand: allocate a list only for two.
        let mut parts: Vec<Cond> = Vec::new();
        loop {
            let save = self.mark();
            self.ws();
            if self.eat(b'&').is_none() {
                self.reset(save);
                break;
            }
            self.ws();
            let next = self.atom()?;
            if let Some(f) = first.take() {
                parts.reserve(4);
                parts.push(f);
            }
            parts.push(next);
        }
        if let Some(f) = first {
            return Some(f);
        }
        let start = parts.first().map(|c| c.span().start).unwrap_or(0);
        let end = parts.last().map(|c| c.span().end).unwrap_or(start);
        Some(Cond::And(parts, Span::new(start, end)))
    }

    fn atom(&mut self) -> Option<Cond> {
        if let Some(open) = self.eat(b'(') {
            self.depth += 1;
            if self.depth > NESTING_LIMIT {
                return None;
            }
            self.ws();
            let inner = self.cond()?;
            self.ws();
            let close = self.eat(b')')?;
            self.depth -= 1;
            return Some(Cond::Paren(Box::new(inner), open.join(close)));
        }
        if let Some(span) = self.keyword("none") {
            return Some(Cond::None(span));
        }
        Some(Cond::Lit(self.literal()?))
    }

    /// `x, y, z` after a clause keyword, with an optional trailing comma;
    /// the list ends where no entry follows a comma.
    fn list<T>(
        &mut self,
        mut entry: impl FnMut(&mut Self) -> Option<T>,
        next: fn(&Self) -> bool,
    ) -> Option<(Vec<T>, usize)> {
        let mut out = vec![entry(self)?];
        let mut end = self.i;
        loop {
            let save = self.mark();
            self.ws();
            if self.eat(b',').is_none() {
                self.reset(save);
                break;
            }
            end = self.i;
            let save = self.mark();
            self.ws();
            if !next(self) {
                self.reset(save);
                break;
            }
            out.push(entry(self)?);
            end = self.i;
        }
        Some((out, end))
    }

    /// `{ x, y, z }` with an optional trailing comma; returns the `}` end.
    fn braced<T>(
        &mut self,
        mut entry: impl FnMut(&mut Self) -> Option<T>,
    ) -> Option<(Vec<T>, usize)> {
        self.eat(b'{')?;
        self.ws();
        let mut out = Vec::new();
        loop {
            if let Some(close) = self.eat(b'}') {
                return Some((out, close.end));
            }
            out.push(entry(self)?);
            self.ws();
            if self.eat(b',').is_some() {
                self.ws();
            } else {
                let close = self.eat(b'}')?;
                return Some((out, close.end));
            }
        }
    }

    fn item(&mut self) -> Option<Item> {
        let (w, kw) = self.peek_word()?;
        self.i = kw.end;
        self.ws();
        let (kind, end) = match w {
            "domain" => {
                let name = self.ident()?;
                let end = name.span.end;
                (ItemKind::Domain(name), end)
            }
            "use" => {
                let start = self.i;
                self.eat(b'"')?;
                while self.peek().is_some_and(|b| b != b'"' && b != b'\n') {
                    self.i += 1;
                }
                self.eat(b'"')?;
                let span = Span::new(start, self.i);
                let path = self.src[start + 1..self.i - 1].to_string();
                let mut end = self.i;
                let save = self.mark();
                self.ws();
                let mut beliefs = Vec::new();
                if self.eat(b'{').is_some() {
                    self.ws();
                    while self.eat(b'}').is_none() {
                        beliefs.push(self.belief()?);
                        self.ws();
                    }
                    end = self.i;
                } else {
                    self.reset(save);
                }
                (
                    ItemKind::Use(UsePath {
                        path,
                        span,
                        beliefs,
                    }),
                    end,
                )
            }
            "state" => {
                let (vars, end) = self.braced(|r| r.ident())?;
                (ItemKind::State(vars), end)
            }
            "start" => {
                let (lits, end) = self.braced(|r| r.literal())?;
                (ItemKind::Start(lits), end)
            }
            "curriculum" => {
                let (goals, end) = self.braced(|r| r.goal())?;
                (ItemKind::Curriculum(goals), end)
            }
            "goal" => {
                let g = self.goal()?;
                let end = g.span.end;
                (ItemKind::Goal(g), end)
            }
            "noise" => {
                self.keyword("flip")?;
                self.ws();
                let p = self.probability()?;
                let end = p.span.end;
                (ItemKind::Noise(p), end)
            }
            "skill" => {
                let name = self.ident()?;
                self.ws();
                self.eat(b'{')?;
                self.ws();
                let mut clauses = Vec::new();
                while self.eat(b'}').is_none() {
                    clauses.push(self.clause()?);
                    self.ws();
                }
                let span = Span::new(kw.start, self.i);
                (
                    ItemKind::Skill(SkillDecl {
                        name,
                        clauses,
                        span,
                    }),
                    self.i,
                )
            }
            _ => return None,
        };
        Some(Item {
            kind,
            span: Span::new(kw.start, end),
        })
    }

    fn belief(&mut self) -> Option<Belief> {
        let kw = self.keyword("pre")?;
        self.ws();
        let skill = self.ident()?;
        self.ws();
        self.eat(b':')?;
        self.ws();
        let pre = self.cond()?;
        let end = pre.span().end;
        Some(Belief {
            skill,
            pre,
            span: Span::new(kw.start, end),
        })
    }

    fn clause(&mut self) -> Option<Clause> {
        let (w, kw) = self.peek_word()?;
        self.i = kw.end;
        self.ws();
        let (kind, end) = match w {
            "pre" => {
                if let Some(q) = self.eat(b'?') {
                    (ClauseKind::Pre(Pre::Unknown(q)), q.end)
                } else {
                    let c = self.cond()?;
                    let end = c.span().end;
                    (ClauseKind::Pre(Pre::Known(c)), end)
                }
            }
            "effect" => {
                let (lits, end) = self.list(|r| r.literal(), Reader::literal_next)?;
                (ClauseKind::Effect(lits), end)
            }
            "fail" => {
                let p = self.probability()?;
                let end = p.span.end;
                (ClauseKind::Fail(p), end)
            }
            "plan" => {
                let (steps, end) = self.list(|r| r.ident(), Reader::ident_next)?;
                (ClauseKind::Plan(steps), end)
            }
            _ => return None,
        };
        Some(Clause {
            kind,
            span: Span::new(kw.start, end),
        })
    }
}
