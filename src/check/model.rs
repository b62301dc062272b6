//! The resolved domain the checker builds: names replaced by dense ids,
//! conditions in disjunctive normal form, all still *sparse* (literal lists)
//! and carrying the spans diagnostics need.
//!
//! What it is for: the checks that look across items (reachability, plan
//! cycles, composite derivation) and the input of `lower`, which turns it
//! into the dense bitset IR. Sparse, because a 100,000-variable domain must
//! be checkable without 100,000 × 100,000 bits.
//!
//! What it must never do: hold anything the checker reported an error
//! about as if it were valid (an undefined name is left out, never guessed).

use super::source::FileId;
use crate::syntax::ast::Span;

pub type VarId = usize;
pub type SkillId = usize;

/// A literal: variable and the value it must have (or gets).
pub type Lit = (VarId, bool);

/// A conjunction of literals, sorted by variable, each variable once.
pub type Cube = Vec<Lit>;

/// A condition in disjunctive normal form: one cube per alternative, in
/// the order written; a single empty cube is `none` (always).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Dnf {
    pub cubes: Vec<Cube>,
}

impl Dnf {
    pub fn always() -> Dnf {
        Dnf {
            cubes: vec![Vec::new()],
        }
    }
}

#[derive(Debug, Clone)]
pub struct VarDecl {
    pub name: String,
    pub file: FileId,
    pub span: Span,
}

#[derive(Debug, Clone)]
pub enum Precondition {
    Known(Dnf),
    /// `pre ?`
    Unknown,
}

#[derive(Debug, Clone)]
pub struct Primitive {
    pub pre: Precondition,
    pub effect: Vec<Lit>,
    pub fail: f64,
    /// From a `use "..." { pre SKILL: COND }` block.
    pub belief: Option<Dnf>,
}

/// What composing a composite's plan gives (see `derive`).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Derived {
    pub pre: Cube,
    pub effect: Vec<Lit>,
    pub side_effects: Vec<Lit>,
    /// The first step of the plan that can run from no state: an earlier
    /// step undid what it needs (`hpd::plan_cannot_run`).
    pub blocked: Option<crate::ir::compose::Blocked>,
}

#[derive(Debug, Clone)]
pub struct Composite {
    pub plan: Vec<SkillId>,
    /// Span of each plan step's name.
    pub plan_spans: Vec<Span>,
    pub stated_pre: Option<Dnf>,
    /// Span of the stated `pre` clause.
    pub stated_pre_span: Option<Span>,
    pub stated_effect: Option<Vec<Lit>>,
    /// Span of each stated effect literal, by variable (sorted like the effect).
    pub stated_effect_spans: Vec<(VarId, Span)>,
    /// Filled by `derive` once the plan is known to be acyclic.
    pub derived: Option<Derived>,
}

#[derive(Debug, Clone)]
pub enum Body {
    Primitive(Primitive),
    Composite(Composite),
}

#[derive(Debug, Clone)]
pub struct SkillDef {
    pub name: String,
    pub file: FileId,
    /// Span of the name in `skill NAME`.
    pub span: Span,
    pub body: Body,
    /// Errors reported while the body was resolved (an undeclared name in
    /// `pre`, a probability out of range...): the body leaves out what
    /// they are about, so a reader of it (hover) must say it is partial.
    pub body_errors: usize,
}

impl SkillDef {
    /// The effect the skill is meant to have: a primitive's effect, a
    /// composite's stated effect or else what its plan derives.
    pub fn intended_effect(&self) -> &[Lit] {
        match &self.body {
            Body::Primitive(p) => &p.effect,
            Body::Composite(c) => c
                .stated_effect
                .as_deref()
                .or(c.derived.as_ref().map(|d| d.effect.as_slice()))
                .unwrap_or(&[]),
        }
    }
}

/// A goal or curriculum entry, resolved.
#[derive(Debug, Clone)]
pub struct GoalDef {
    pub lits: Cube,
    pub file: FileId,
    pub span: Span,
    /// Span of each literal, in `lits` order.
    pub lit_spans: Vec<Span>,
}

/// The whole resolved domain: files merged in `use` order (used files
/// first), then `--skills` libraries.
#[derive(Debug, Clone, Default)]
pub struct Model {
    pub name: String,
    pub vars: Vec<VarDecl>,
    pub skills: Vec<SkillDef>,
    pub noise: f64,
    /// Literals of `start` (everything else starts false).
    pub start: Vec<Lit>,
    pub curriculum: Vec<GoalDef>,
    pub goal: Option<GoalDef>,
    /// Skill ids in an order where every composite comes after its plan's
    /// steps: source order, except that a composite written before one of
    /// its steps moves to just after the last such step. Skills in a plan
    /// cycle are left out (the cycle is an error).
    pub topo: Vec<SkillId>,
}

impl Model {
    /// The start state as one bool per variable.
    pub fn start_values(&self) -> Vec<bool> {
        let mut s = vec![false; self.vars.len()];
        for &(v, val) in &self.start {
            s[v] = val;
        }
        s
    }

    /// `a & !b`, or `none` for the empty cube.
    pub fn cube_text(&self, c: &[Lit]) -> String {
        if c.is_empty() {
            return "none".to_string();
        }
        c.iter()
            .map(|&l| self.lit_text(l))
            .collect::<Vec<_>>()
            .join(" & ")
    }

    pub fn lit_text(&self, (v, val): Lit) -> String {
        if val {
            self.vars[v].name.clone()
        } else {
            format!("!{}", self.vars[v].name)
        }
    }
}

/// Sort a literal list by variable and drop exact repeats. Returns `None`
/// when it holds a variable both ways.
pub fn normalise(mut lits: Vec<Lit>) -> Option<Cube> {
    lits.sort_unstable();
    lits.dedup();
    if lits.windows(2).any(|w| w[0].0 == w[1].0) {
        None
    } else {
        Some(lits)
    }
}

// The sorted-literal operations the checker's derivation uses: one
// implementation, in the IR (refinement's sparse cubes use the same).
pub use crate::ir::sparse::{remove_matching, then, union_first_wins};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalise_sorts_and_refuses_contradictions() {
        assert_eq!(
            normalise(vec![(2, true), (1, false), (2, true)]),
            Some(vec![(1, false), (2, true)])
        );
        assert_eq!(normalise(vec![(2, true), (2, false)]), None);
    }
}
