//! Stage `syntax`: source text → [`ast::File`] and every syntax error.
//!
//! What it is for: the one place that knows the concrete syntax of `.hpd`
//! (grammar/hpd.pest). [`parse`] never fails: it returns what it could
//! parse together with all syntax errors, so one mistake does not hide the
//! next (rust-analyzer's invariant).
//!
//! Two readers build the tree: `fast` (a hand-written reader for files
//! without errors) and `grammar` (the pest grammar of record, which words
//! every diagnostic). This module owns what both must agree on — the
//! reserved words, the nesting limit, the byte-order mark — and [`parse`],
//! which chooses between them, so neither reader imports the other.
//!
//! What it must never do: resolve names or judge meaning (that is `check`),
//! panic, hang, or overflow the stack on any input.

pub mod ast;
mod error;
mod fast;
mod grammar;
pub mod suggest;

pub use error::{SyntaxCode, SyntaxError};
pub use fast::parse_fast;
pub use grammar::parse_with_pest;

/// Parentheses may nest this deep in a condition. Deeper groups are
/// diagnosed (`hpd::nesting_too_deep`) and their extra parentheses ignored,
/// so the recursive grammar can never exhaust the stack (a test thread
/// has 2 MiB, and debug builds use big frames).
pub const NESTING_LIMIT: usize = 64;

/// The reserved words of the language, in the contract's order.
pub const KEYWORDS: [&str; 14] = [
    "domain",
    "state",
    "skill",
    "pre",
    "effect",
    "plan",
    "fail",
    "noise",
    "flip",
    "start",
    "curriculum",
    "goal",
    "use",
    "none",
];

/// The UTF-8 byte-order mark some editors write at the start of a file.
/// It is accepted there (and only there) and is not part of the tree:
/// `hpdc fmt` drops it.
pub const BOM: char = '\u{FEFF}';

/// Bytes of a leading byte-order mark: 3 or 0.
fn bom_len(src: &str) -> usize {
    if src.starts_with(BOM) {
        BOM.len_utf8()
    } else {
        0
    }
}

/// The result of parsing: the tree and every syntax error, in source order.
#[derive(Debug, Clone, PartialEq)]
pub struct Parsed {
    pub file: ast::File,
    pub errors: Vec<SyntaxError>,
}

impl Parsed {
    pub fn has_errors(&self) -> bool {
        !self.errors.is_empty()
    }
}

/// Parse a whole file. Never fails: see [`Parsed`].
///
/// Error-free files take the fast path (src/syntax/fast.rs); anything
/// else, and every diagnostic, comes from the pest grammar of record.
pub fn parse(source: &str) -> Parsed {
    if let Some(file) = fast::parse_fast(source) {
        return Parsed {
            file,
            errors: Vec::new(),
        };
    }
    grammar::parse_with_pest(source)
}
