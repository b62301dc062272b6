//! The bridge to the parser: text → AST plus its syntax errors as our
//! [`Diagnostic`]s (file id filled in by the caller).
//!
//! What it must never do: drop a syntax error.

use super::diagnostic::Diagnostic;
use super::source::FileId;
use crate::syntax::ast;

/// Parse `text`; every syntax error becomes a diagnostic (with a
/// placeholder file id the loader replaces).
pub fn parse(text: &str) -> (ast::File, Vec<Diagnostic>) {
    // Stand-in until the parser lands on branch `syntax`.
    let _ = text;
    let _ = FileId(0);
    (ast::File::default(), Vec::new())
}
