//! COND → disjunctive normal form, with a cap on the blow-up.
//!
//! What it is for: `pre` conditions and beliefs become a list of cubes,
//! which the checker reasons on and `lower` turns into `ir::Condition`.
//!
//! What it must never do: recurse without bound (a 10,000-deep nesting is
//! diagnosed, not a stack overflow) or build more than [`MAX_CUBES`] cubes.

use super::model::{normalise, Cube, Dnf, Lit};
use crate::syntax::ast::{Cond, Literal, Span};

/// The most alternatives a condition may have in DNF.
pub const MAX_CUBES: usize = 1024;
/// The deepest nesting of `&`, `|` and parentheses accepted.
pub const MAX_DEPTH: usize = 200;

#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DnfError {
    TooManyCubes(Span),
    TooDeep(Span),
}

/// Convert `cond`. `resolve` gives a literal's variable id, or `None` for
/// an undefined name (already reported): such a literal is treated as
/// true, so it neither hides nor invents other errors. Cubes that need a
/// variable both ways are dropped; all of them dropped means the condition
/// can never hold (`cubes` empty).
pub fn to_dnf(
    cond: &Cond,
    resolve: &mut dyn FnMut(&Literal) -> Option<usize>,
) -> Result<Dnf, DnfError> {
    let raw = go(cond, resolve, 0)?;
    let mut cubes: Vec<Cube> = Vec::with_capacity(raw.len());
    for c in raw {
        if let Some(c) = normalise(c) {
            if !cubes.contains(&c) {
                cubes.push(c);
            }
        }
    }
    Ok(Dnf { cubes })
}

fn go(
    cond: &Cond,
    resolve: &mut dyn FnMut(&Literal) -> Option<usize>,
    depth: usize,
) -> Result<Vec<Vec<Lit>>, DnfError> {
    if depth > MAX_DEPTH {
        return Err(DnfError::TooDeep(cond.span()));
    }
    match cond {
        Cond::None(_) => Ok(vec![Vec::new()]),
        Cond::Lit(l) => Ok(vec![resolve(l)
            .map(|v| (v, l.positive))
            .into_iter()
            .collect()]),
        Cond::Paren(inner, _) => go(inner, resolve, depth + 1),
        Cond::Or(xs, span) => {
            let mut out = Vec::new();
            for x in xs {
                out.extend(go(x, resolve, depth + 1)?);
                if out.len() > MAX_CUBES {
                    return Err(DnfError::TooManyCubes(*span));
                }
            }
            Ok(out)
        }
        Cond::And(xs, span) => {
            let mut acc: Vec<Vec<Lit>> = vec![Vec::new()];
            for x in xs {
                let rhs = go(x, resolve, depth + 1)?;
                if rhs.len() == 1 {
                    // The common case (a conjunction of literals): extend in
                    // place, so a long `a & b & ...` stays linear.
                    for a in &mut acc {
                        a.extend_from_slice(&rhs[0]);
                    }
                    continue;
                }
                if acc.len().saturating_mul(rhs.len()) > MAX_CUBES {
                    return Err(DnfError::TooManyCubes(*span));
                }
                let mut next = Vec::with_capacity(acc.len() * rhs.len());
                for a in &acc {
                    for b in &rhs {
                        let mut c = a.clone();
                        c.extend_from_slice(b);
                        next.push(c);
                    }
                }
                acc = next;
            }
            Ok(acc)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::syntax::ast::{Ident, Literal};

    fn lit(name: &str, positive: bool) -> Cond {
        Cond::Lit(Literal {
            var: Ident {
                name: name.to_string(),
                span: Span::DUMMY,
            },
            positive,
            span: Span::DUMMY,
        })
    }

    fn ids(l: &Literal) -> Option<usize> {
        match l.var.name.as_str() {
            "a" => Some(0),
            "b" => Some(1),
            "c" => Some(2),
            _ => None,
        }
    }

    #[test]
    fn distributes_and_over_or_and_drops_contradictions() {
        // (a | b) & (!a | c)
        let c = Cond::And(
            vec![
                Cond::Or(vec![lit("a", true), lit("b", true)], Span::DUMMY),
                Cond::Or(vec![lit("a", false), lit("c", true)], Span::DUMMY),
            ],
            Span::DUMMY,
        );
        let d = to_dnf(&c, &mut ids).unwrap();
        assert_eq!(
            d.cubes,
            vec![
                vec![(0, true), (2, true)],
                vec![(0, false), (1, true)],
                vec![(1, true), (2, true)],
            ]
        );
    }

    #[test]
    fn caps_blow_up_and_depth() {
        // 11 factors of (a | b) would be 2048 cubes.
        let c = Cond::And(
            (0..11)
                .map(|_| Cond::Or(vec![lit("a", true), lit("b", true)], Span::DUMMY))
                .collect(),
            Span::new(1, 2),
        );
        assert_eq!(
            to_dnf(&c, &mut ids),
            Err(DnfError::TooManyCubes(Span::new(1, 2)))
        );
        let mut deep = lit("a", true);
        for _ in 0..300 {
            deep = Cond::Paren(Box::new(deep), Span::DUMMY);
        }
        assert!(matches!(to_dnf(&deep, &mut ids), Err(DnfError::TooDeep(_))));
    }
}
