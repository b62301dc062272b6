//! A cube as its sorted list of literals.
//!
//! What it is for: the one implementation of the sorted-literal-list
//! operations (union with the left side winning, remove matching,
//! composition of effects), for the checker's literal lists and for
//! [`SparseCube`]. The cubes refinement works on (a trajectory node's
//! effect and condition, a sub-graph's outside condition, a candidate's
//! condition) have a handful of literals in a domain of thousands of
//! variables. As dense [`Cube`]s every copy, union and test costs a pass
//! over all variables' words; refinement makes millions of them on large
//! domains, which made its cost grow with the domain's size instead of
//! with the trajectory's. A [`SparseCube`] costs what its literals cost.
//!
//! What it must never do: disagree with [`Cube`]. Every operation here is
//! the same operation on the dense form, literal for literal (conflicts are
//! resolved the same way); `tests` check each against it. The list is
//! sorted by variable with each variable once, so equal cubes are equal
//! lists and iteration order is the dense form's ascending order.

use super::{Cube, CubeWords, State, VarId};

/// A conjunction of literals, sorted by variable (each variable once).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SparseCube {
    lits: Vec<(VarId, bool)>,
}

impl SparseCube {
    /// The literals of a dense cube.
    pub fn from_cube(c: &Cube) -> SparseCube {
        SparseCube {
            lits: c.literals().collect(),
        }
    }

    /// The literals of a cube's nonzero words (ascending, as they are).
    pub fn from_words(w: &CubeWords) -> SparseCube {
        SparseCube::from_sorted(w.literals().collect())
    }

    /// From literals already sorted by variable, each variable once.
    fn from_sorted(lits: Vec<(VarId, bool)>) -> SparseCube {
        debug_assert!(lits.windows(2).all(|w| w[0].0 < w[1].0));
        SparseCube { lits }
    }

    /// The dense cube over `n` variables.
    pub fn to_cube(&self, n: usize) -> Cube {
        Cube::from_literals(n, self.lits.iter().copied())
    }

    /// The literals, by ascending variable index.
    pub fn literals(&self) -> impl Iterator<Item = (VarId, bool)> + '_ {
        self.lits.iter().copied()
    }

    pub fn as_slice(&self) -> &[(VarId, bool)] {
        &self.lits
    }

    pub fn len(&self) -> usize {
        self.lits.len()
    }

    pub fn is_empty(&self) -> bool {
        self.lits.is_empty()
    }

    pub fn value_of(&self, v: VarId) -> Option<bool> {
        self.lits
            .binary_search_by_key(&v, |&(w, _)| w)
            .ok()
            .map(|i| self.lits[i].1)
    }

    /// Whether the two share a literal (same variable, same value): an
    /// effect that satisfies part of a condition.
    pub fn shares_literal(&self, other: &SparseCube) -> bool {
        let (mut a, mut b) = (self.lits.iter().peekable(), other.lits.iter().peekable());
        while let (Some(&&(va, xa)), Some(&&(vb, xb))) = (a.peek(), b.peek()) {
            match va.cmp(&vb) {
                std::cmp::Ordering::Less => {
                    a.next();
                }
                std::cmp::Ordering::Greater => {
                    b.next();
                }
                std::cmp::Ordering::Equal => {
                    if xa == xb {
                        return true;
                    }
                    a.next();
                    b.next();
                }
            }
        }
        false
    }

    /// Whether every literal is in `outer` with the same value.
    pub fn within(&self, outer: &Cube) -> bool {
        within(&self.lits, outer)
    }

    /// [`Cube::union_assign`]: the union of the literals, `self`'s value
    /// winning a conflict.
    pub fn union_assign(&mut self, other: &SparseCube) {
        self.union_assign_using(other, &mut Vec::new());
    }

    /// [`SparseCube::union_assign`], merging into `scratch` (whose old
    /// contents go) and keeping this cube's old list there: a caller that
    /// unions many times passes the same one and allocates once.
    pub fn union_assign_using(&mut self, other: &SparseCube, scratch: &mut Vec<(VarId, bool)>) {
        if other.lits.is_empty() {
            return;
        }
        union_into(&self.lits, &other.lits, scratch);
        std::mem::swap(&mut self.lits, scratch);
    }

    /// [`Cube::remove_matching`]: drop the literals `other` has with the
    /// same value.
    pub fn remove_matching(&mut self, other: &SparseCube) {
        remove_matching_in(&mut self.lits, &other.lits);
    }

    /// Whether a learned skill's condition (`self`) accepts what a
    /// sub-graph needs from outside (`needed`): each literal is needed with
    /// the same value or, where `needed` says nothing of the variable,
    /// holds in `start`.
    pub fn accepts(&self, needed: &SparseCube, start: &State) -> bool {
        let b = &needed.lits;
        let mut j = 0;
        self.lits.iter().all(|&(v, x)| {
            while j < b.len() && b[j].0 < v {
                j += 1;
            }
            match b.get(j) {
                Some(&(w, y)) if w == v => y == x,
                _ => start.get(v) == x,
            }
        })
    }
}

/// The union of two sorted literal lists into `out` (its old contents
/// go); where both name a variable, `a`'s value wins (the reference's
/// `SparseState.union`). The one merge behind every sorted-literal union
/// (refinement's [`SparseCube`]s and the checker's literal lists).
pub fn union_into(a: &[(VarId, bool)], b: &[(VarId, bool)], out: &mut Vec<(VarId, bool)>) {
    out.clear();
    out.reserve(a.len() + b.len());
    let (mut i, mut j) = (0, 0);
    while i < a.len() && j < b.len() {
        match a[i].0.cmp(&b[j].0) {
            std::cmp::Ordering::Less => {
                out.push(a[i]);
                i += 1;
            }
            std::cmp::Ordering::Greater => {
                out.push(b[j]);
                j += 1;
            }
            std::cmp::Ordering::Equal => {
                out.push(a[i]);
                i += 1;
                j += 1;
            }
        }
    }
    out.extend_from_slice(&a[i..]);
    out.extend_from_slice(&b[j..]);
    debug_assert!(out.windows(2).all(|w| w[0].0 < w[1].0));
}

/// [`union_into`] as a new list.
pub fn union_first_wins(a: &[(VarId, bool)], b: &[(VarId, bool)]) -> Vec<(VarId, bool)> {
    let mut out = Vec::new();
    union_into(a, b, &mut out);
    out
}

/// Drop from the sorted list `lits` the literals the sorted list `other`
/// has with the same value (the reference's `SparseState.remove`): one
/// pass over both.
pub fn remove_matching_in(lits: &mut Vec<(VarId, bool)>, other: &[(VarId, bool)]) {
    if other.is_empty() {
        return;
    }
    let mut j = 0;
    lits.retain(|&(v, x)| {
        while j < other.len() && other[j].0 < v {
            j += 1;
        }
        !(j < other.len() && other[j] == (v, x))
    });
}

/// [`remove_matching_in`] as a new list.
pub fn remove_matching(a: &[(VarId, bool)], b: &[(VarId, bool)]) -> Vec<(VarId, bool)> {
    let mut out = a.to_vec();
    remove_matching_in(&mut out, b);
    out
}

/// Sequential composition of two effects as sorted literal lists: `a`
/// then `b`, later writes win.
pub fn then(a: &[(VarId, bool)], b: &[(VarId, bool)]) -> Vec<(VarId, bool)> {
    union_first_wins(b, a)
}

/// [`SparseCube::within`] on sorted literals that need not be a
/// [`SparseCube`] of their own (refinement tests slices of one list of every
/// node's literals against each candidate's effect).
#[inline]
pub fn within(lits: &[(VarId, bool)], outer: &Cube) -> bool {
    match (outer.mask.dense_words(), outer.values.dense_words()) {
        (Some(mask), Some(values)) => within_words(lits, mask, values),
        // A sparse cube: a search of its few words per literal.
        _ => lits
            .iter()
            .all(|&(v, b)| outer.mask.get(v) && outer.values.get(v) == b),
    }
}

/// [`within`] against an outer cube's words, read once by a caller that
/// tests many literal lists against one cube: each literal is then one
/// word lookup, where a sparse cube would search its entries.
#[inline]
pub fn within_words(lits: &[(VarId, bool)], mask: &[u64], values: &[u64]) -> bool {
    lits.iter().all(|&(v, b)| {
        let (w, bit) = (v / 64, 1u64 << (v % 64));
        mask.get(w).is_some_and(|&m| m & bit != 0)
            && values.get(w).is_some_and(|&x| (x & bit != 0) == b)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ir::Bits;

    /// A few cubes over 130 variables (three words), overlapping and
    /// conflicting in every way.
    fn cubes() -> Vec<Cube> {
        let n = 130;
        let lit_sets: [&[(usize, bool)]; 7] = [
            &[],
            &[(0, true)],
            &[(0, false), (64, true)],
            &[(3, true), (64, false), (129, true)],
            &[(3, true), (70, true), (129, false)],
            &[(0, true), (3, false), (64, true), (70, true), (128, false)],
            &[(1, false), (2, false), (127, true)],
        ];
        lit_sets
            .iter()
            .map(|l| Cube::from_literals(n, l.iter().copied()))
            .collect()
    }

    #[test]
    fn literal_list_algebra_matches_the_reference() {
        let a = vec![(0, true), (2, false), (3, true)];
        let b = vec![(0, false), (1, true), (3, true)];
        assert_eq!(
            union_first_wins(&a, &b),
            vec![(0, true), (1, true), (2, false), (3, true)]
        );
        assert_eq!(remove_matching(&a, &b), vec![(0, true), (2, false)]);
        assert_eq!(
            then(&a, &b),
            vec![(0, false), (1, true), (2, false), (3, true)]
        );
    }

    #[test]
    fn every_operation_agrees_with_the_dense_cube() {
        let mut start = Bits::zeros(130);
        for v in [0, 3, 70, 128] {
            start.set(v, true);
        }
        for a in cubes() {
            let sa = SparseCube::from_cube(&a);
            assert_eq!(sa.to_cube(130), a);
            assert_eq!(SparseCube::from_words(&CubeWords::of(&a)), sa);
            assert_eq!(sa.len(), a.len());
            for v in 0..130 {
                assert_eq!(sa.value_of(v), a.value_of(v));
            }
            for b in cubes() {
                let sb = SparseCube::from_cube(&b);
                let shares = a.literals().any(|(v, x)| b.value_of(v) == Some(x));
                assert_eq!(sa.shares_literal(&sb), shares);
                let inside = a.literals().all(|(v, x)| b.value_of(v) == Some(x));
                assert_eq!(sa.within(&b), inside);
                assert_eq!(within(sa.as_slice(), &b), inside);
                let mut u = a.clone();
                u.union_assign(&b);
                let mut su = sa.clone();
                su.union_assign(&sb);
                assert_eq!(su.to_cube(130), u);
                let mut scratch = vec![(7, true)];
                let mut sv = sa.clone();
                sv.union_assign_using(&sb, &mut scratch);
                assert_eq!(sv, su);
                let mut r = a.clone();
                r.remove_matching(&b);
                let mut sr = sa.clone();
                sr.remove_matching(&sb);
                assert_eq!(sr.to_cube(130), r);
                let accepts = a.literals().all(|(v, x)| match b.value_of(v) {
                    Some(y) => y == x,
                    None => start.get(v) == x,
                });
                assert_eq!(sa.accepts(&sb, &start), accepts);
            }
        }
    }
}
