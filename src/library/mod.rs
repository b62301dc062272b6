//! The skill library `A` the planner chooses from.
//!
//! What it is for: holding the primitive skills `A⁰` of a domain and every
//! composite skill — hand-written in a domain or library file, or learned
//! from a curriculum — indexed, as the reference does, by single-variable
//! effects `(variable, target value)`, in insertion order so that "prefer
//! the most recently learned" is "prefer the later entry". It also defines
//! what the agent knows about primitive conditions ([`ConditionModel`]):
//! the file's `pre` when conditions are known, a learner otherwise.
//!
//! What it must never do: know the simulator's truth when conditions are
//! being learned (only a `ConditionModel` answers condition questions), or
//! iterate in hash order (the index is a `BTreeMap` keyed by variable).

use crate::ir::{Condition, Cube, Domain, SkillId, State, VarId};
use crate::sim::Rng64;
use serde::Serialize;
use std::collections::BTreeMap;

/// Index of a composite in [`SkillLibrary::composites`].
pub type CompositeId = usize;

/// A skill the planner can put in a plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub enum SkillRef {
    /// A primitive skill of the domain, by its [`SkillId`].
    Primitive(SkillId),
    /// A composite (written or learned) skill of the library.
    Composite(CompositeId),
}

/// Where a composite came from.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub enum Origin {
    /// Written in a `.hpd` file (domain or `--skills` library); the domain
    /// skill id it was lowered to.
    Written(SkillId),
    /// Learned in this run from a curriculum goal.
    Learned,
}

/// One successful way of achieving a composite's effect: the sequence of
/// skills and the state it started from (the paper's trajectory `τ`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Trajectory {
    pub steps: Vec<SkillRef>,
    pub start: State,
}

/// A composite skill: intended effect, the trajectories that achieved it,
/// and the refined plan once Algorithm 2 found one.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CompositeSkill {
    /// Name from the source, or assigned at export.
    pub name: Option<String>,
    /// The intended effect `e`, as the target values of the variables it
    /// changes (a learned skill's effect is "from s₀ to g").
    pub effect: Cube,
    /// Every trajectory recorded for it; the shortest is its plan until
    /// refinement replaces it.
    pub trajectories: Vec<Trajectory>,
    /// The refined plan, if refinement kept one.
    pub refined: Option<Vec<SkillRef>>,
    pub origin: Origin,
}

impl CompositeSkill {
    /// The plan the skill expands to: the refined plan, else the shortest
    /// trajectory (first of equal length, as numpy's argmin).
    pub fn plan(&self) -> &[SkillRef] {
        if let Some(r) = &self.refined {
            return r;
        }
        self.shortest_trajectory()
            .map(|t| t.steps.as_slice())
            .unwrap_or(&[])
    }

    pub fn shortest_trajectory(&self) -> Option<&Trajectory> {
        let mut best: Option<&Trajectory> = None;
        for t in &self.trajectories {
            if best.is_none_or(|b| t.steps.len() < b.steps.len()) {
                best = Some(t);
            }
        }
        best
    }
}

/// The skills the planner may use, and the effect index over them.
#[derive(Debug, Clone, Default, Serialize)]
pub struct SkillLibrary {
    pub composites: Vec<CompositeSkill>,
    /// `(variable, target value)` → skills with that unit effect, in
    /// insertion order. Primitives are inserted first, at construction.
    pub index: BTreeMap<(VarId, bool), Vec<SkillRef>>,
}

/// What the agent believes about primitive skills' success conditions.
///
/// Known conditions answer from the file's `pre`; a condition learner
/// answers from what it has seen. The planner and refinement only ever ask
/// through this trait.
pub trait ConditionModel {
    /// A condition (a cube) for `skill` to pursue from state `s`. For a
    /// disjunctive known condition, the cube closest to `s`; a learner may
    /// sample one of its candidates (hence `rng`).
    fn condition(&self, skill: SkillId, s: &State, rng: &mut Rng64) -> Cube;
    /// Whether the agent believes `skill` fails in `s`.
    fn fails_in(&self, skill: SkillId, s: &State) -> bool;
    /// Whether the condition is trustworthy enough to refine with.
    fn is_ready(&self, skill: SkillId) -> bool;
    /// Record one executed step (start state, success).
    fn observe(&mut self, skill: SkillId, s: &State, success: bool);
    /// For reports and export: what it believes about `skill` now.
    fn summary(&self, skill: SkillId) -> ConditionSummary;
}

/// What a condition model has to say about one primitive, for reports and
/// export.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConditionSummary {
    /// The condition it would plan with now; `None` when it knows nothing.
    pub condition: Option<Condition>,
    /// Distinct (state, outcome) samples seen.
    pub samples: usize,
    /// How many of them were successes.
    pub successes: usize,
    pub ready: bool,
}

/// The file's preconditions, known to the agent (or what a library's `use`
/// block says the agent believes).
pub struct KnownConditions<'d> {
    pub domain: &'d Domain,
}

impl KnownConditions<'_> {
    fn believed(&self, skill: SkillId) -> Option<&Condition> {
        let p = self.domain.skills[skill].as_primitive()?;
        match (&p.belief, &p.pre) {
            (Some(b), _) => Some(b),
            (None, crate::ir::Precondition::Known(c)) => Some(c),
            (None, crate::ir::Precondition::Unknown) => None,
        }
    }
}

impl ConditionModel for KnownConditions<'_> {
    fn condition(&self, skill: SkillId, s: &State, _rng: &mut Rng64) -> Cube {
        self.believed(skill)
            .and_then(|c| c.closest_cube(s).cloned())
            .unwrap_or_else(|| Cube::empty(self.domain.num_vars()))
    }

    fn fails_in(&self, skill: SkillId, s: &State) -> bool {
        self.believed(skill).is_some_and(|c| !c.holds(s))
    }

    fn is_ready(&self, _skill: SkillId) -> bool {
        true
    }

    fn observe(&mut self, _skill: SkillId, _s: &State, _success: bool) {}

    fn summary(&self, skill: SkillId) -> ConditionSummary {
        ConditionSummary {
            condition: self.believed(skill).cloned(),
            samples: 0,
            successes: 0,
            ready: true,
        }
    }
}
