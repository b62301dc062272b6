//! PDDL text → s-expressions with byte spans (grammar/pddl.pest).
//!
//! What it is for: the lexical layer of the PDDL and HDDL reader. A
//! pre-scan checks the parentheses (an unmatched `)`, a `(` never closed)
//! and the nesting depth first, each with its own diagnostic, so pest only
//! ever sees balanced input of bounded depth and its recursion cannot
//! overflow the stack; pest then builds the tree.
//!
//! What it must never do: interpret a list (that is `read`'s job), fold
//! case in spans, or panic on any input.

use super::codes;
use crate::check::{Diagnostic, FileId};
use crate::syntax::ast::Span;
use pest::iterators::Pair;
use pest::Parser as _;

#[derive(pest_derive::Parser)]
#[grammar = "../grammar/pddl.pest"]
struct PddlGrammar;

/// Deeper nesting than this is refused (real domains nest a dozen deep).
pub const NESTING_LIMIT: usize = 256;

/// One s-expression: an atom (a name, `?var`, `:keyword`, `-`, a number)
/// or a parenthesised list.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Sx {
    /// The text lower-cased (PDDL is case-insensitive), and its span.
    Atom(String, Span),
    List(Vec<Sx>, Span),
}

impl Sx {
    pub fn span(&self) -> Span {
        match self {
            Sx::Atom(_, s) | Sx::List(_, s) => *s,
        }
    }

    pub fn atom(&self) -> Option<&str> {
        match self {
            Sx::Atom(a, _) => Some(a),
            Sx::List(..) => None,
        }
    }

    pub fn list(&self) -> Option<&[Sx]> {
        match self {
            Sx::List(items, _) => Some(items),
            Sx::Atom(..) => None,
        }
    }

    /// The first element's atom, when this is a list that starts with one
    /// (`and`, `:action`, `define`).
    pub fn head(&self) -> Option<&str> {
        self.list()?.first()?.atom()
    }
}

/// Read every top-level s-expression of `text`, or the diagnostics that
/// say why the text is not balanced s-expressions.
pub fn read(file: FileId, text: &str) -> Result<Vec<Sx>, Vec<Diagnostic>> {
    prescan(file, text)?;
    let mut pairs = match PddlGrammar::parse(Rule::file, text) {
        Ok(p) => p,
        Err(e) => {
            // The pre-scan accepted it, so this would be a grammar bug:
            // still a diagnostic, never a panic.
            let at = match e.location {
                pest::error::InputLocation::Pos(p) => p,
                pest::error::InputLocation::Span((s, _)) => s,
            };
            return Err(vec![Diagnostic::error(
                codes::SYNTAX,
                file,
                Span::new(at, at),
                format!("cannot read this as PDDL: {}", e.variant.message()),
            )]);
        }
    };
    let Some(top) = pairs.next() else {
        return Ok(Vec::new());
    };
    Ok(top
        .into_inner()
        .filter(|p| p.as_rule() != Rule::EOI)
        .map(build)
        .collect())
}

/// Pest pairs to [`Sx`]; recursion is bounded by [`NESTING_LIMIT`].
fn build(p: Pair<'_, Rule>) -> Sx {
    let s = p.as_span();
    let span = Span::new(s.start(), s.end());
    match p.as_rule() {
        Rule::list => Sx::List(p.into_inner().map(build).collect(), span),
        _ => Sx::Atom(p.as_str().to_ascii_lowercase(), span),
    }
}

/// Parentheses and depth, skipping comments: one diagnostic per problem.
fn prescan(file: FileId, text: &str) -> Result<(), Vec<Diagnostic>> {
    let mut open: Vec<usize> = Vec::new();
    let mut errors = Vec::new();
    let bytes = text.as_bytes();
    let mut i = 0;
    let mut too_deep_reported = false;
    while i < bytes.len() {
        match bytes[i] {
            b';' => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'(' => {
                open.push(i);
                if open.len() > NESTING_LIMIT && !too_deep_reported {
                    too_deep_reported = true;
                    errors.push(
                        Diagnostic::error(
                            codes::TOO_DEEP,
                            file,
                            Span::new(i, i + 1),
                            format!("nesting deeper than {NESTING_LIMIT} levels"),
                        )
                        .with_label("this `(` is too deep")
                        .with_help("real PDDL nests a dozen levels at most; is a `)` missing?"),
                    );
                }
            }
            // The guard pops: a `)` that closes something is done here.
            b')' if open.pop().is_none() => {
                errors.push(
                    Diagnostic::error(codes::SYNTAX, file, Span::new(i, i + 1), "unmatched `)`")
                        .with_label("nothing open to close here")
                        .with_help("remove it, or add the `(` it was meant to close"),
                );
            }
            _ => {}
        }
        i += 1;
    }
    if let Some(&first) = open.first() {
        errors.push(
            Diagnostic::error(
                codes::SYNTAX,
                file,
                Span::new(first, first + 1),
                format!(
                    "{} `(` never closed by the end of the file",
                    if open.len() == 1 {
                        "this".to_string()
                    } else {
                        format!("this and {} more", open.len() - 1)
                    }
                ),
            )
            .with_label("opened here")
            .with_help("add the missing `)`"),
        );
    }
    if errors.is_empty() {
        Ok(())
    } else {
        Err(errors)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atoms_are_folded_and_comments_dropped() {
        let sx = read(FileId(0), "(Define ; note (\n (DOMAIN Gripper))").unwrap();
        assert_eq!(sx.len(), 1);
        assert_eq!(sx[0].head(), Some("define"));
        let inner = &sx[0].list().unwrap()[1];
        assert_eq!(inner.list().unwrap()[1].atom(), Some("gripper"));
        // Spans point at the original text.
        assert_eq!(inner.list().unwrap()[1].span(), Span::new(26, 33));
    }

    #[test]
    fn unbalanced_and_deep_input_is_a_diagnostic() {
        let e = read(FileId(0), "(a))").unwrap_err();
        assert_eq!(e[0].message, "unmatched `)`");
        assert_eq!(e[0].span, Span::new(3, 4));
        let e = read(FileId(0), "(a (b").unwrap_err();
        assert!(e[0].message.contains("never closed"), "{}", e[0].message);
        let deep = "(".repeat(100_000);
        let e = read(FileId(0), &deep).unwrap_err();
        assert!(e.iter().any(|d| d.code == codes::TOO_DEEP));
        let ok = format!("{}{}", "(".repeat(200), ")".repeat(200));
        assert!(read(FileId(0), &ok).is_ok());
    }
}
