//! Skill refinement (the paper's Algorithm 2).
//!
//! What it is for: rewriting a learned skill's plan to reuse other learned
//! skills. The skill's shortest trajectory is replayed (noise-free) from its
//! start state into a DAG with one node per step and an edge from an earlier
//! node to a later one when the earlier effect satisfies part of the later
//! condition. Groups of nodes whose effects a refined learned skill covers,
//! and whose outside conditions it accepts, are replaced by one node for
//! that skill; the refined plan is the ancestors of the node(s) carrying
//! the skill's desired effect (an index copy's key, as the reference
//! refines each index entry towards its own unit effect), in topological
//! order.
//!
//! What it must never do: make a plan longer (in flattened primitive
//! steps), build a cyclic graph (edges are added from earlier to later
//! nodes only, and a replacement that would close a cycle is refused
//! before the graph changes), loop without bound, or panic on a trajectory whose desired effect
//! is missing from the graph (that is [`RefineOutcome::Unchanged`]).
//!
//! The reference crashes or recurses forever on the last two; where it is
//! silent or specific to its all-false start state, the choices are written
//! beside the code (search for "reference:").
//!
//! One file per job: [`graph`] the trajectory DAG and its replacements;
//! [`store`] the graphs one pass shares between the copies of a skill;
//! [`driver`] Algorithm 2 itself, for one copy; [`normal`] the normal form
//! of a refined plan (`--normal-form`). The facts refinement asks
//! of plans (lengths, effects, conditions) are the library's
//! (`library::facts`).

pub mod driver;
pub mod graph;
pub mod normal;
pub mod store;

pub use driver::refine;
pub use graph::{StepNode, TrajectoryGraph};

use crate::ir::VarId;
use crate::library::facts::FactsCache;
use crate::library::{CompositeId, ConditionModel, Reuse};
use store::GraphStore;

/// What refining one skill did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum RefineOutcome {
    /// Some step's condition is not ready yet: nothing was tried.
    NotReady,
    /// No refined plan was kept: the skill plans with its shortest
    /// trajectory (the refinement would be longer, the desired effect is
    /// missing from the graph, or the skill is not a learned one).
    Unchanged,
    /// A refined plan (no longer than the trajectory, possibly equal to
    /// it) was kept; the skill may now be reused by other refinements.
    Refined,
    /// The skill refined to a single skill and was removed from the index.
    Removed,
}

impl RefineOutcome {
    /// Its place in a table of counts (`Training::refine_counts`): the
    /// order of the variants.
    pub fn slot(self) -> usize {
        match self {
            RefineOutcome::NotReady => 0,
            RefineOutcome::Unchanged => 1,
            RefineOutcome::Refined => 2,
            RefineOutcome::Removed => 3,
        }
    }
}

/// What [`refine`] did: the outcome, and whether it came from a
/// [`crate::library::facts::FactsError`] (reported as
/// [`RefineOutcome::Unchanged`]). Such an outcome may depend on how much
/// the cache already knew (the work budget counts only what is
/// recomputed), so a memo across episodes must not keep it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Refined {
    pub outcome: RefineOutcome,
    pub from_error: bool,
}

/// What refinements of one library keep between calls: the facts about
/// its plans, the trajectory graphs built this pass, and the index keys
/// the last refinement read. It must describe the library's current
/// plans: [`refine`] forgets what its own change affects, and whoever
/// else changes a plan calls [`RefineCache::plan_changed`].
#[derive(Debug, Default)]
pub struct RefineCache {
    facts: FactsCache,
    graphs: GraphStore,
    /// The index keys whose lists the last refinement read (in no order):
    /// what a memo across episodes depends on (`learn::memo`).
    read_keys: Vec<(VarId, bool)>,
    /// A composite no plan of the library names, as the caller knows
    /// ([`RefineCache::set_unnamed`]).
    unnamed: Option<CompositeId>,
}

impl RefineCache {
    /// A cache whose facts are forgotten whole on any plan change instead
    /// of the affected ones (the behaviour before precise invalidation),
    /// for comparisons.
    pub(crate) fn clear_on_change() -> RefineCache {
        RefineCache {
            facts: FactsCache::clear_on_change(),
            ..RefineCache::default()
        }
    }

    /// Composite `c`'s plan changed: forget the facts it affects. The
    /// built trajectory graphs stay: they depend on primitives only.
    pub fn plan_changed(&mut self, c: CompositeId) {
        self.facts.plan_changed(c);
    }

    /// Tell the next refinements that no plan of the library names `c`
    /// (`None`: nothing known). Refining `c` then does not walk every
    /// candidate's expansion to see whether it reaches `c`
    /// ([`SkillFacts::uses_unnamed`](crate::library::facts::SkillFacts::uses_unnamed)).
    /// A wrong promise would let a skill be replaced by one that expands
    /// to it.
    pub fn set_unnamed(&mut self, c: Option<CompositeId>) {
        self.unnamed = c;
    }

    /// The index keys whose lists the last refinement through this cache
    /// read, in no order.
    pub fn read_keys(&self) -> &[(VarId, bool)] {
        &self.read_keys
    }

    /// How far `conditions` (the one model this cache serves) may be
    /// reused, asked once.
    fn reuse(&mut self, conditions: &dyn ConditionModel) -> Reuse {
        self.facts.reuse(conditions)
    }
}
