//! Condition learners: what the agent believes about primitive skills'
//! success conditions when it is not told them (`--learn-conditions`).
//!
//! What it is for: turning the executor's (state, skill, success) stream
//! into conditions the planner and refinement can use, behind
//! [`ConditionModel`]. `omp-gmm` is the paper's learner (faithful mode);
//! `version-space` is exact for conjunctions and tolerant of noise.
//!
//! What it must never do: look at the domain's true `pre` (only the
//! simulator may), or draw randomness other than the seeded generator.

use crate::ir::{Cube, Domain, SkillId, State};
use crate::library::{ConditionModel, ConditionSummary};
use crate::sim::Rng64;

/// Which learner `--condition-learner` selects.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
pub enum LearnerKind {
    /// The paper's: orthogonal matching pursuit + Gaussian mixture.
    OmpGmm,
    /// Most specific conjunction, refuted by counted evidence.
    VersionSpace,
}

/// Settings of the learners (the paper's defaults).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LearnerParams {
    /// Gaussian mixture components K (paper: 3).
    pub components: usize,
    /// OMP residual tolerance (paper: 3).
    pub omp_tolerance: f64,
    /// Centre and unit-normalise columns before OMP, as the library version
    /// that produced the reference's figures did.
    pub normalise: bool,
    /// Seed for the learner's own random stream.
    pub seed: u64,
}

impl Default for LearnerParams {
    fn default() -> Self {
        LearnerParams {
            components: 3,
            omp_tolerance: 3.0,
            normalise: true,
            seed: 0,
        }
    }
}

/// A fresh learner of `kind` for every primitive of `domain`, knowing
/// nothing yet.
pub fn new_learner<'d>(
    kind: LearnerKind,
    domain: &'d Domain,
    params: &LearnerParams,
) -> Box<dyn ConditionModel + 'd> {
    // Being built (issue 5): a learner that has seen nothing believes every
    // skill always succeeds.
    let _ = (kind, params);
    Box::new(NothingLearned {
        n: domain.num_vars(),
    })
}

struct NothingLearned {
    n: usize,
}

impl ConditionModel for NothingLearned {
    fn condition(&self, _skill: SkillId, _s: &State, _rng: &mut Rng64) -> Cube {
        Cube::empty(self.n)
    }
    fn fails_in(&self, _skill: SkillId, _s: &State) -> bool {
        false
    }
    fn is_ready(&self, _skill: SkillId) -> bool {
        true
    }
    fn observe(&mut self, _skill: SkillId, _s: &State, _success: bool) {}
    fn summary(&self, _skill: SkillId) -> ConditionSummary {
        ConditionSummary {
            condition: None,
            samples: 0,
            successes: 0,
            ready: true,
        }
    }
}
