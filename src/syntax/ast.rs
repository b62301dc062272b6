//! The abstract syntax tree of one `.hpd` file.
//!
//! What it is for: the parser's output and the printer's input. Every node
//! carries the byte span it came from, so diagnostics can point at it and the
//! printer can put comments back where they were.
//!
//! What it must never do: resolve names, compute anything about the domain,
//! or drop source text a user wrote (comments live in [`File::comments`]).
//! Equality on the AST ignores nothing; use [`File::strip_spans`] before
//! comparing trees that came from different sources.

use serde::Serialize;

/// A half-open byte range `start..end` into the file's source text.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default, Serialize)]
pub struct Span {
    pub start: usize,
    pub end: usize,
}

impl Span {
    pub const DUMMY: Span = Span { start: 0, end: 0 };

    pub fn new(start: usize, end: usize) -> Span {
        Span { start, end }
    }

    pub fn len(&self) -> usize {
        self.end - self.start
    }

    pub fn is_empty(&self) -> bool {
        self.start == self.end
    }

    /// The smallest span covering both.
    pub fn join(self, other: Span) -> Span {
        Span {
            start: self.start.min(other.start),
            end: self.end.max(other.end),
        }
    }
}

impl From<Span> for miette::SourceSpan {
    fn from(s: Span) -> Self {
        (s.start, s.end - s.start).into()
    }
}

/// A name as written: a variable, a skill or the domain.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Ident {
    pub name: String,
    pub span: Span,
}

/// A `//` comment, text without the leading `//` and without the newline.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Comment {
    pub text: String,
    pub span: Span,
}

/// One parsed file: its items in source order, and every comment.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct File {
    pub items: Vec<Item>,
    /// Every comment of the file, in source order. The printer re-attaches
    /// them to the nearest node by position.
    pub comments: Vec<Comment>,
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Item {
    pub kind: ItemKind,
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum ItemKind {
    /// `domain NAME`
    Domain(Ident),
    /// `use "PATH"`; the path as written, without quotes.
    Use(UsePath),
    /// `state { v, w, ... }`
    State(Vec<Ident>),
    /// `skill NAME { CLAUSES }`
    Skill(SkillDecl),
    /// `noise flip P`
    Noise(Probability),
    /// `start { LITERALS }`
    Start(Vec<Literal>),
    /// `curriculum { GOAL, GOAL, ... }`
    Curriculum(Vec<Goal>),
    /// `goal GOAL`
    Goal(Goal),
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct UsePath {
    pub path: String,
    /// Span of the quoted path.
    pub span: Span,
    /// `use "PATH" { pre SKILL: COND ... }`: what the agent should believe
    /// about the used file's primitive skills (learned conditions, written
    /// by export). Empty for a plain `use "PATH"`.
    pub beliefs: Vec<Belief>,
}

/// `pre SKILL: COND` inside a `use` block: the agent's belief about a
/// primitive's precondition. The simulator keeps using the skill's own
/// `pre` as the truth.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Belief {
    pub skill: Ident,
    pub pre: Cond,
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SkillDecl {
    pub name: Ident,
    pub clauses: Vec<Clause>,
    /// Span of the whole `skill NAME { ... }`.
    pub span: Span,
}

impl SkillDecl {
    pub fn pre(&self) -> Option<&Pre> {
        self.clauses.iter().find_map(|c| match &c.kind {
            ClauseKind::Pre(p) => Some(p),
            _ => None,
        })
    }
    pub fn effect(&self) -> Option<&[Literal]> {
        self.clauses.iter().find_map(|c| match &c.kind {
            ClauseKind::Effect(e) => Some(e.as_slice()),
            _ => None,
        })
    }
    pub fn fail(&self) -> Option<&Probability> {
        self.clauses.iter().find_map(|c| match &c.kind {
            ClauseKind::Fail(p) => Some(p),
            _ => None,
        })
    }
    pub fn plan(&self) -> Option<&[Ident]> {
        self.clauses.iter().find_map(|c| match &c.kind {
            ClauseKind::Plan(p) => Some(p.as_slice()),
            _ => None,
        })
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Clause {
    pub kind: ClauseKind,
    /// Span from the clause keyword to the end of its last token.
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum ClauseKind {
    /// `pre COND` or `pre ?`
    Pre(Pre),
    /// `effect LITERALS`
    Effect(Vec<Literal>),
    /// `fail P`
    Fail(Probability),
    /// `plan S1, S2, ...`
    Plan(Vec<Ident>),
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Pre {
    /// `pre ?`: only interaction can tell.
    Unknown(Span),
    Known(Cond),
}

/// A boolean formula over variables. `&` binds tighter than `|`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Cond {
    /// `none`: always true.
    None(Span),
    Lit(Literal),
    /// Two or more operands joined by `&`.
    And(Vec<Cond>, Span),
    /// Two or more operands joined by `|`.
    Or(Vec<Cond>, Span),
    /// `( COND )`, kept so the printer can reproduce a user's grouping.
    Paren(Box<Cond>, Span),
}

impl Cond {
    pub fn span(&self) -> Span {
        match self {
            Cond::None(s) | Cond::And(_, s) | Cond::Or(_, s) | Cond::Paren(_, s) => *s,
            Cond::Lit(l) => l.span,
        }
    }
}

/// `v` or `!v`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Literal {
    pub var: Ident,
    pub positive: bool,
    pub span: Span,
}

/// A conjunction of literals: `necklace`, `iron & !furnace_lit`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Goal {
    pub literals: Vec<Literal>,
    pub span: Span,
}

/// A probability literal as written (`0.2`), and its value.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Probability {
    pub value: f64,
    pub text: String,
    pub span: Span,
}

// ------------------------------------------------------------ strip_spans
//
// Trees from different sources (a file and its formatted form, or an AST
// built by export) differ only in spans; these copies set every span to
// `Span::DUMMY` so such trees compare equal. Comments are kept (their text
// and order matter), with dummy spans.

impl File {
    /// A copy with every span set to [`Span::DUMMY`].
    pub fn strip_spans(&self) -> File {
        File {
            items: self.items.iter().map(Item::strip_spans).collect(),
            comments: self
                .comments
                .iter()
                .map(|c| Comment {
                    text: c.text.clone(),
                    span: Span::DUMMY,
                })
                .collect(),
            span: Span::DUMMY,
        }
    }
}

impl Ident {
    pub fn strip_spans(&self) -> Ident {
        Ident {
            name: self.name.clone(),
            span: Span::DUMMY,
        }
    }
}

impl Item {
    pub fn strip_spans(&self) -> Item {
        let kind = match &self.kind {
            ItemKind::Domain(i) => ItemKind::Domain(i.strip_spans()),
            ItemKind::Use(u) => ItemKind::Use(UsePath {
                path: u.path.clone(),
                span: Span::DUMMY,
                beliefs: u
                    .beliefs
                    .iter()
                    .map(|b| Belief {
                        skill: b.skill.strip_spans(),
                        pre: b.pre.strip_spans(),
                        span: Span::DUMMY,
                    })
                    .collect(),
            }),
            ItemKind::State(vs) => ItemKind::State(vs.iter().map(Ident::strip_spans).collect()),
            ItemKind::Skill(s) => ItemKind::Skill(s.strip_spans()),
            ItemKind::Noise(p) => ItemKind::Noise(p.strip_spans()),
            ItemKind::Start(ls) => ItemKind::Start(ls.iter().map(Literal::strip_spans).collect()),
            ItemKind::Curriculum(gs) => {
                ItemKind::Curriculum(gs.iter().map(Goal::strip_spans).collect())
            }
            ItemKind::Goal(g) => ItemKind::Goal(g.strip_spans()),
        };
        Item {
            kind,
            span: Span::DUMMY,
        }
    }
}

impl SkillDecl {
    pub fn strip_spans(&self) -> SkillDecl {
        SkillDecl {
            name: self.name.strip_spans(),
            clauses: self
                .clauses
                .iter()
                .map(|c| Clause {
                    kind: match &c.kind {
                        ClauseKind::Pre(Pre::Unknown(_)) => {
                            ClauseKind::Pre(Pre::Unknown(Span::DUMMY))
                        }
                        ClauseKind::Pre(Pre::Known(c)) => {
                            ClauseKind::Pre(Pre::Known(c.strip_spans()))
                        }
                        ClauseKind::Effect(ls) => {
                            ClauseKind::Effect(ls.iter().map(Literal::strip_spans).collect())
                        }
                        ClauseKind::Fail(p) => ClauseKind::Fail(p.strip_spans()),
                        ClauseKind::Plan(ss) => {
                            ClauseKind::Plan(ss.iter().map(Ident::strip_spans).collect())
                        }
                    },
                    span: Span::DUMMY,
                })
                .collect(),
            span: Span::DUMMY,
        }
    }
}

impl Cond {
    pub fn strip_spans(&self) -> Cond {
        match self {
            Cond::None(_) => Cond::None(Span::DUMMY),
            Cond::Lit(l) => Cond::Lit(l.strip_spans()),
            Cond::And(cs, _) => Cond::And(cs.iter().map(Cond::strip_spans).collect(), Span::DUMMY),
            Cond::Or(cs, _) => Cond::Or(cs.iter().map(Cond::strip_spans).collect(), Span::DUMMY),
            Cond::Paren(c, _) => Cond::Paren(Box::new(c.strip_spans()), Span::DUMMY),
        }
    }
}

impl Literal {
    pub fn strip_spans(&self) -> Literal {
        Literal {
            var: self.var.strip_spans(),
            positive: self.positive,
            span: Span::DUMMY,
        }
    }
}

impl Goal {
    pub fn strip_spans(&self) -> Goal {
        Goal {
            literals: self.literals.iter().map(Literal::strip_spans).collect(),
            span: Span::DUMMY,
        }
    }
}

impl Probability {
    pub fn strip_spans(&self) -> Probability {
        Probability {
            value: self.value,
            text: self.text.clone(),
            span: Span::DUMMY,
        }
    }
}
