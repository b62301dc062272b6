//! Stage `syntax`: source text → [`ast::File`] and every syntax error.
//!
//! What it is for: the one place that knows the concrete syntax of `.hpd`
//! (grammar/hpd.pest). [`parse`] never fails: it returns what it could
//! parse together with all syntax errors, so one mistake does not hide the
//! next (rust-analyzer's invariant).
//!
//! What it must never do: resolve names or judge meaning (that is `check`),
//! panic, hang, or overflow the stack on any input.

pub mod ast;
mod error;
mod fast;
mod parse;

pub use error::{SyntaxCode, SyntaxError};
pub use fast::parse_fast;
pub use parse::{parse, parse_with_pest, Parsed, KEYWORDS, NESTING_LIMIT};
