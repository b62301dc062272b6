//! Condition learners: what the agent believes about primitive skills'
//! success conditions when it is not told them (`--learn-conditions`).
//!
//! What it is for: turning the executor's (state, skill, success) stream
//! into conditions the planner and refinement can use, behind
//! [`ConditionModel`]. `omp-gmm` is the paper's learner (faithful mode);
//! `version-space` is exact for conjunctions and tolerant of noise. The
//! numerical parts (OMP, EM, Cholesky) are written here over plain `f64`
//! slices: they are small, and owning them keeps every run deterministic
//! per seed.
//!
//! What it must never do: look at the domain's true `pre` (only the
//! simulator may), or draw randomness other than the seeded generator.

pub mod gmm;
pub mod linalg;
pub mod mixed;
pub mod omp;
pub mod omp_gmm;
pub mod version_space;

pub use omp_gmm::OmpGmm;
pub use version_space::VersionSpace;

use crate::ir::Domain;
use crate::library::ConditionModel;

/// Which learner `--condition-learner` selects.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum LearnerKind {
    /// The paper's: orthogonal matching pursuit + Gaussian mixture.
    OmpGmm,
    /// Most specific conjunction, refuted by counted evidence.
    VersionSpace,
}

/// Settings of the learners (the paper's defaults).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LearnerParams {
    /// Gaussian mixture components K (paper: 3; the reference code: 1).
    pub components: usize,
    /// OMP residual tolerance (paper: 3; the reference code: 2).
    pub omp_tolerance: f64,
    /// Centre and unit-normalise columns before OMP, as the library version
    /// that produced the reference's figures did.
    pub normalise: bool,
    /// `omp-gmm`: distinct successful samples needed before the mixture is
    /// fitted (the reference: 2; until then the skill has no candidate
    /// condition and plans as if it had none). 1 is an option
    /// (`--gmm-min-successes 1`): a single success, restricted to the
    /// support, is the candidate.
    pub min_successes: usize,
    /// `omp-gmm`: learn from every observation, as the paper's data set
    /// `D_a` of the skill's executions, instead of the reference's distinct
    /// (state, success) pairs (`--every-sample`, an option).
    pub every_sample: bool,
    /// Seed for the learner's own random stream.
    pub seed: u64,
    /// `version-space`: the rate at which a sample may contradict the true
    /// condition (label noise); it sets how many contradictions a literal
    /// survives before it is dropped.
    pub noise_rate: f64,
    /// `version-space` probes (`--explore probe`/`active`): among the
    /// skills worth probing, only those with the fewest distinct successes
    /// so far (`--probe-order fewest-successes`); otherwise any, uniformly.
    pub probe_fewest: bool,
}

impl Default for LearnerParams {
    fn default() -> Self {
        LearnerParams {
            components: 3,
            omp_tolerance: 3.0,
            normalise: true,
            min_successes: 2,
            every_sample: false,
            seed: 0,
            noise_rate: 0.002,
            probe_fewest: false,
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
    match kind {
        LearnerKind::OmpGmm => Box::new(OmpGmm::new(domain, params)),
        LearnerKind::VersionSpace => Box::new(VersionSpace::new(domain, params)),
    }
}

/// What a learner of `kind` keeps for `domain` before any sample, and
/// touches as training goes (sample counts reach every variable): per
/// primitive, `omp-gmm`'s two `f64` counts per variable plus the pair
/// counts of the Gram columns it selects (`u32` per variable, taken as
/// [`OMP_GMM_COLUMNS_KEPT`] columns), `version-space`'s two `usize` counts
/// per variable and four bit sets. Samples and trajectories come on top:
/// this is a floor, so a domain over it is refused before training starts
/// rather than killed by the operating system halfway (`hpdc run`,
/// `hpdc learn`; docs/performance.md).
pub fn fixed_memory(kind: LearnerKind, domain: &Domain) -> u64 {
    let n = domain.num_vars() as u64;
    let primitives = domain.skills.iter().filter(|s| s.is_primitive()).count() as u64;
    let per_variable = match kind {
        // sums + xy, and the kept columns' pair counts.
        LearnerKind::OmpGmm => 16 + 4 * OMP_GMM_COLUMNS_KEPT,
        // succ_true + fail_true, and s_pos, s_neg, disj, disj_candidates
        // (a bit each, rounded up to a byte for all four).
        LearnerKind::VersionSpace => 16 + 1,
    };
    primitives.saturating_mul(n).saturating_mul(per_variable)
}

/// How many Gram columns [`fixed_memory`] takes an `omp-gmm` primitive to
/// keep: the support OMP selects at tolerance 3 on the generated domains
/// (a handful of variables; measured, docs/performance.md).
pub const OMP_GMM_COLUMNS_KEPT: u64 = 8;
