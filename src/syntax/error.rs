//! Syntax errors: what the parser found wrong, where, and how to fix it.
//!
//! What it is for: one value per syntax error, with a stable code, a byte
//! span, labels and help, rendered by miette like every other diagnostic.
//!
//! What it must never do: own or copy the source text (attach it when
//! rendering, `miette::Report::new(e).with_source_code(..)`), or depend on
//! anything but the span, so that errors stay cheap and comparable.

use super::ast::Span;
use miette::{Diagnostic, LabeledSpan};
use std::fmt;

/// The stable code of a syntax error (shown as `hpd::...`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
pub enum SyntaxCode {
    /// `hpd::syntax`: expected one thing, found another.
    Syntax,
    /// `hpd::unclosed_brace`: a `{` without its `}`.
    UnclosedBrace,
    /// `hpd::unclosed_paren`: a `(` without its `)`.
    UnclosedParen,
    /// `hpd::unclosed_string`: a `"` without its closing `"` on the line.
    UnclosedString,
    /// `hpd::keyword_as_name`: a reserved word where a name belongs.
    KeywordAsName,
    /// `hpd::nesting_too_deep`: parentheses nested beyond the limit.
    NestingTooDeep,
}

impl SyntaxCode {
    pub fn as_str(self) -> &'static str {
        match self {
            SyntaxCode::Syntax => "hpd::syntax",
            SyntaxCode::UnclosedBrace => "hpd::unclosed_brace",
            SyntaxCode::UnclosedParen => "hpd::unclosed_paren",
            SyntaxCode::UnclosedString => "hpd::unclosed_string",
            SyntaxCode::KeywordAsName => "hpd::keyword_as_name",
            SyntaxCode::NestingTooDeep => "hpd::nesting_too_deep",
        }
    }

    /// Every code, for the language reference and tests.
    pub const ALL: [SyntaxCode; 6] = [
        SyntaxCode::Syntax,
        SyntaxCode::UnclosedBrace,
        SyntaxCode::UnclosedParen,
        SyntaxCode::UnclosedString,
        SyntaxCode::KeywordAsName,
        SyntaxCode::NestingTooDeep,
    ];
}

impl fmt::Display for SyntaxCode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One syntax error. `message` reads "expected X, found Y".
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error, serde::Serialize)]
#[error("{message}")]
pub struct SyntaxError {
    pub code: SyntaxCode,
    pub message: String,
    /// The offending text (may be empty at the end of a line or file).
    pub span: Span,
    /// Label on `span`.
    pub label: String,
    /// A second place that explains the first, e.g. where an unclosed `{`
    /// opened.
    pub related: Option<(Span, String)>,
    pub help: String,
}

impl SyntaxError {
    pub fn code_str(&self) -> &'static str {
        self.code.as_str()
    }
}

impl Diagnostic for SyntaxError {
    fn code<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        Some(Box::new(self.code.as_str()))
    }

    fn help<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        Some(Box::new(&self.help))
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        let mut labels = vec![LabeledSpan::new_primary_with_span(
            Some(self.label.clone()),
            self.span,
        )];
        if let Some((span, text)) = &self.related {
            labels.push(LabeledSpan::new_with_span(Some(text.clone()), *span));
        }
        Some(Box::new(labels.into_iter()))
    }
}
