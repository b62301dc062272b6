//! Skill refinement (the paper's Algorithm 2). Being built (issue 4).
//!
//! What it is for: rewriting a learned skill's plan to reuse other learned
//! skills, from a DAG of its shortest trajectory.
//!
//! What it must never do: make a plan longer, build a cyclic graph, or
//! panic on a trajectory whose desired effect is missing from the graph.

use crate::ir::Domain;
use crate::library::{CompositeId, ConditionModel, SkillLibrary};
use crate::sim::Rng64;

/// What refining one skill did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum RefineOutcome {
    /// Some step's condition is not ready yet: nothing was tried.
    NotReady,
    /// No shorter-or-equal reuse found; plan unchanged.
    Unchanged,
    /// The refined plan was kept.
    Refined,
    /// The skill refined to a single skill and was removed from the index.
    Removed,
}

/// Refine composite `id` of `library` against the other learned skills.
pub fn refine(
    library: &mut SkillLibrary,
    id: CompositeId,
    domain: &Domain,
    conditions: &dyn ConditionModel,
    rng: &mut Rng64,
) -> RefineOutcome {
    let _ = (library, id, domain, conditions, rng);
    RefineOutcome::Unchanged
}
