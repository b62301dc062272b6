//! What the agent believes about primitive conditions: the
//! [`ConditionModel`] the planner and refinement ask, how far its answers
//! may be reused ([`Reuse`]), and the file's conditions as one
//! ([`KnownConditions`]).
//!
//! What it must never do: let a caller reach the simulator's truth when
//! conditions are learned (a learner answers from what it has seen), or
//! promise more reuse than the answers allow (a cache built on a wrong
//! promise changes results).

use crate::ir::{Condition, Cube, Domain, SkillId, State};
use crate::sim::Rng64;
use serde::Serialize;
use std::collections::BTreeSet;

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
    /// [`ConditionModel::condition`] as a shared sparse cube, with the same
    /// draws: `SparseCube::from_cube` of it. Overridden by a learner that
    /// keeps its candidates sparse (refinement asks once per graph node).
    fn sparse_condition(
        &self,
        skill: SkillId,
        s: &State,
        rng: &mut Rng64,
    ) -> std::sync::Arc<crate::ir::SparseCube> {
        std::sync::Arc::new(crate::ir::SparseCube::from_cube(
            &self.condition(skill, s, rng),
        ))
    }
    /// Whether [`ConditionModel::condition`]'s answers never depend on the
    /// state asked in (they may still draw): refinement then derives
    /// composite conditions on sparse cubes. Default `false`.
    fn state_blind(&self) -> bool {
        false
    }
    /// Whether the agent believes `skill` fails in `s`.
    fn fails_in(&self, skill: SkillId, s: &State) -> bool;
    /// Whether the condition is trustworthy enough to refine with.
    fn is_ready(&self, skill: SkillId) -> bool;
    /// Record one executed step (start state, success).
    fn observe(&mut self, skill: SkillId, s: &State, success: bool);
    /// For reports and export: what it believes about `skill` now.
    fn summary(&self, skill: SkillId) -> ConditionSummary;
    /// The condition the search's estimate pursues for `skill`
    /// (`plan::search`): [`ConditionModel::summary`]'s, unless the model
    /// plans with more than it reports (`version-space` before a skill's
    /// first success). Covered by [`ConditionModel::summaries_version`]
    /// like the summary.
    fn planning_condition(&self, skill: SkillId) -> Option<Condition> {
        self.summary(skill).condition
    }
    /// Option `--explore active`: a primitive whose outcome in `s` the model
    /// cannot predict (its consistent hypotheses disagree there), to try
    /// instead of a uniformly random skill after a failure. `None`: no
    /// opinion (the default; the caller falls back to a random skill).
    fn probe(&self, _s: &State, _rng: &mut Rng64) -> Option<SkillId> {
        None
    }
    /// Every literal `skill`'s success may need, as far as the model can
    /// tell (for a conjunction learner, its most specific hypothesis);
    /// `None`: it cannot bound them. Used to tell which probe steps of an
    /// episode a later step relied on.
    fn may_need(&self, _skill: SkillId) -> Option<Cube> {
        None
    }
    /// Option `--experiments`: a primitive and a state to put the world in
    /// before executing it, whose outcome would teach the model most (see
    /// `VersionSpaceSkill::design`). `None`: nothing to test, or the model
    /// designs no experiments.
    fn experiment(&self, _rng: &mut Rng64) -> Option<(SkillId, State)> {
        None
    }
    /// Distance of the condition it would pursue from `s` (the planner's
    /// tie-break). Overridden where the cube need not be built.
    fn distance(&self, skill: SkillId, s: &State, rng: &mut Rng64) -> usize {
        self.condition(skill, s, rng).distance(s)
    }
    /// How far callers may reuse the answers ([`Reuse`]). A learner must
    /// keep the default, [`Reuse::Nothing`]. May look at every primitive:
    /// callers ask once per run, planner or refinement, not per question.
    fn reuse(&self) -> Reuse {
        Reuse::Nothing
    }
    /// Whether `skill`'s condition is settled by the states seen, and the
    /// candidates when not. `None`: the model cannot tell (a learner
    /// without boundaries, such as `omp-gmm`).
    fn certainty(&self, _skill: SkillId) -> Option<Certainty> {
        None
    }
    /// [`ConditionModel::certainty`] judged on `states` only (the curriculum
    /// asks about the states one goal's episodes reached), as conjunctions,
    /// and not unsettled by a state where the skill was already executed
    /// (nothing is left to ask there).
    fn certainty_on(&self, skill: SkillId, _states: &BTreeSet<State>) -> Option<Certainty> {
        self.certainty(skill)
    }
    /// Every distinct state a step was executed in, for telling a wrong
    /// condition from one the states seen cannot identify. `None`: not
    /// kept.
    fn visited(&self) -> Option<&BTreeSet<State>> {
        None
    }
    /// A number that changes whenever the condition of any primitive's
    /// [`ConditionModel::summary`] may have changed, so that a caller may
    /// keep what it derived from the summaries (the search's relaxed
    /// estimate) while the number stays the same. `None`: no such promise;
    /// ask again every time.
    fn summaries_version(&self) -> Option<u64> {
        None
    }
}

/// Whether a condition is settled, and the candidates when it is not (a
/// sibling of [`ConditionSummary`], asked separately because summaries
/// are built field by field in many places).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Certainty {
    /// No state seen tells the candidates apart: executing the skill
    /// anywhere the agent has been would not change what it believes.
    pub settled: bool,
    /// When not settled, the conditions still consistent with the data,
    /// most general first (for a conjunction: the condition planned with,
    /// then the most specific one the states seen can tell from it).
    pub candidates: Vec<Condition>,
}

impl Certainty {
    pub fn settled() -> Certainty {
        Certainty {
            settled: true,
            candidates: Vec::new(),
        }
    }
}

/// How far a [`ConditionModel`]'s answers may be reused without changing
/// any result: one ordered scale, each level promising everything the
/// ones before it do.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Default)]
pub enum Reuse {
    /// Any answer may draw from the generator or change (a learner that
    /// samples): nothing may be kept.
    #[default]
    Nothing,
    /// [`ConditionModel::condition`] is a pure function of (skill, state)
    /// that never draws: answers, and composite conditions derived from
    /// them, may be kept while the library and the state stay the same.
    Pure,
    /// Pure, and fixed for the run: `observe` learns nothing and readiness
    /// never changes, so the trainer may keep refinement results from one
    /// episode to the next (`learn::memo`).
    Fixed,
    /// Fixed, and the same cube in every state (no disjunction to choose
    /// from): composite conditions may be kept across states, for a whole
    /// episode of an unchanging library.
    StateFree,
}

impl Reuse {
    /// At least [`Reuse::Pure`].
    pub fn pure(self) -> bool {
        self >= Reuse::Pure
    }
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
        self.domain.believed(skill)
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

    fn reuse(&self) -> Reuse {
        // The closest cube of a fixed condition: no sampling, no state
        // kept, nothing learned. The closest cube of a single-cube (or
        // empty) condition is that cube, whatever the state.
        let state_free = self
            .domain
            .primitives()
            .all(|k| self.believed(k).map_or(true, |c| c.cubes.len() <= 1));
        match state_free {
            true => Reuse::StateFree,
            false => Reuse::Fixed,
        }
    }

    fn observe(&mut self, _skill: SkillId, _s: &State, _success: bool) {}

    fn may_need(&self, skill: SkillId) -> Option<Cube> {
        // Every literal of every cube; a disjunction needing `v` in one
        // cube and `!v` in another is not one cube: no bound.
        let n = self.domain.num_vars();
        let Some(c) = self.believed(skill) else {
            return Some(Cube::empty(n));
        };
        let mut need = std::collections::BTreeMap::new();
        for (v, b) in c.cubes.iter().flat_map(Cube::literals) {
            if *need.entry(v).or_insert(b) != b {
                return None;
            }
        }
        Some(Cube::from_literals(n, need))
    }

    fn distance(&self, skill: SkillId, s: &State, _rng: &mut Rng64) -> usize {
        // The closest cube's distance, without cloning it: this runs for
        // every candidate of every planning call.
        self.believed(skill)
            .and_then(|c| c.cubes.iter().map(|k| k.distance(s)).min())
            .unwrap_or(0)
    }

    fn certainty(&self, _skill: SkillId) -> Option<Certainty> {
        Some(Certainty::settled())
    }

    fn summary(&self, skill: SkillId) -> ConditionSummary {
        ConditionSummary {
            condition: self.believed(skill).cloned(),
            samples: 0,
            successes: 0,
            ready: true,
        }
    }
}
