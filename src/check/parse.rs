//! The bridge to the parser: text → AST plus its syntax errors as our
//! [`Diagnostic`]s (the caller fills in the file id).
//!
//! What it must never do: drop a syntax error.

use super::diagnostic::Diagnostic;
use super::source::FileId;
use crate::syntax::{self, ast};

/// Parse `text`; every syntax error becomes a diagnostic with a
/// placeholder file id the loader replaces.
pub fn parse(text: &str) -> (ast::File, Vec<Diagnostic>) {
    let parsed = syntax::parse(text);
    let errors = parsed
        .errors
        .iter()
        .map(|e| Diagnostic::from_miette(FileId(0), e))
        .collect();
    (parsed.file, errors)
}
