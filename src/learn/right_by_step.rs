//! Conditions right per training step (issue #17): for each primitive
//! whose true condition the file states, the training step after which
//! the learner's reported condition was the truth and stayed it.
//!
//! What it is for: `hpdc run --json`'s `conditions_right_by_step`, a
//! measure of how fast exploration settles conditions, finer than per
//! episode. [`RightByStep`] wraps the run's condition model and passes
//! every call through unchanged; after each observed step it compares the
//! observed skill's summary (the only one a sample can change) with the
//! truth.
//!
//! What it must never do: change an answer of the model it wraps (runs
//! stay byte-identical with and without it), or let the truth reach the
//! agent (only the record reads it).

use crate::ir::{Condition, Cube, Domain, Precondition, SkillId, State};
use crate::library::{Certainty, ConditionModel, ConditionSummary, Reuse};
use crate::sim::Rng64;
use serde::Serialize;
use std::cell::RefCell;
use std::collections::BTreeSet;
use std::rc::Rc;

/// One primitive's row of `conditions_right_by_step`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct StepRight {
    pub skill: String,
    /// The training step (1-based count of executed training steps,
    /// probes and designed experiments included) after which the learned
    /// condition was right and stayed right to the end of training; `0`:
    /// right before any step (a skill with no condition); `null`: not
    /// right at the end of training.
    pub step: Option<usize>,
}

/// What the wrapper has seen: per primitive with a stated truth, the
/// observed-step indices at which its rightness changed.
#[derive(Debug, Default)]
pub struct StepRecord {
    /// Per skill id: the truth (primitives with a stated `pre` only).
    truth: Vec<Option<Condition>>,
    names: Vec<String>,
    num_vars: usize,
    observed: usize,
    /// Per skill id: (step, right from that step on).
    changes: Vec<Vec<(usize, bool)>>,
}

impl StepRecord {
    /// The rows, counting only the first `training_steps` observed steps
    /// (the test episode's come after them).
    pub fn rows(&self, training_steps: usize) -> Vec<StepRight> {
        (0..self.truth.len())
            .filter(|&k| self.truth[k].is_some())
            .map(|k| {
                let last = self.changes[k]
                    .iter()
                    .rev()
                    .find(|&&(step, _)| step <= training_steps);
                StepRight {
                    skill: self.names[k].clone(),
                    step: match last {
                        Some(&(step, true)) => Some(step),
                        _ => None,
                    },
                }
            })
            .collect()
    }

    /// Every observed step so far (training, experiments and the test).
    pub fn observed(&self) -> usize {
        self.observed
    }

    fn note(&mut self, skill: SkillId, summary: &ConditionSummary) {
        let Some(truth) = self.truth.get(skill).and_then(Option::as_ref) else {
            return;
        };
        let always = Condition::always(self.num_vars);
        let learned = summary.condition.as_ref().unwrap_or(&always);
        let right = crate::learn::report::same_condition(learned, truth);
        let step = self.observed;
        let changes = &mut self.changes[skill];
        if changes.last().map(|&(_, r)| r) != Some(right) {
            changes.push((step, right));
        }
    }
}

/// A condition model that records [`StepRecord`] as it is told outcomes.
pub struct RightByStep<'d> {
    inner: Box<dyn ConditionModel + 'd>,
    record: Rc<RefCell<StepRecord>>,
}

impl<'d> RightByStep<'d> {
    /// Wrap `inner`, a fresh learner for `domain`; the record is shared
    /// with the caller.
    pub fn new(
        domain: &Domain,
        inner: Box<dyn ConditionModel + 'd>,
    ) -> (RightByStep<'d>, Rc<RefCell<StepRecord>>) {
        let truth: Vec<Option<Condition>> = domain
            .skills
            .iter()
            .map(|s| match s.as_primitive().map(|p| &p.pre) {
                Some(Precondition::Known(c)) => Some(c.clone()),
                _ => None,
            })
            .collect();
        let mut record = StepRecord {
            names: domain.skills.iter().map(|s| s.name.clone()).collect(),
            changes: vec![Vec::new(); truth.len()],
            truth,
            num_vars: domain.num_vars(),
            observed: 0,
        };
        for k in 0..record.truth.len() {
            record.note(k, &inner.summary(k));
        }
        let record = Rc::new(RefCell::new(record));
        (
            RightByStep {
                inner,
                record: Rc::clone(&record),
            },
            record,
        )
    }
}

impl ConditionModel for RightByStep<'_> {
    fn condition(&self, skill: SkillId, s: &State, rng: &mut Rng64) -> Cube {
        self.inner.condition(skill, s, rng)
    }
    fn fails_in(&self, skill: SkillId, s: &State) -> bool {
        self.inner.fails_in(skill, s)
    }
    fn is_ready(&self, skill: SkillId) -> bool {
        self.inner.is_ready(skill)
    }
    fn observe(&mut self, skill: SkillId, s: &State, success: bool) {
        self.inner.observe(skill, s, success);
        let mut record = self.record.borrow_mut();
        record.observed += 1;
        record.note(skill, &self.inner.summary(skill));
    }
    fn summary(&self, skill: SkillId) -> ConditionSummary {
        self.inner.summary(skill)
    }
    fn planning_condition(&self, skill: SkillId) -> Option<Condition> {
        self.inner.planning_condition(skill)
    }
    fn probe(&self, s: &State, rng: &mut Rng64) -> Option<SkillId> {
        self.inner.probe(s, rng)
    }
    fn may_need(&self, skill: SkillId) -> Option<Cube> {
        self.inner.may_need(skill)
    }
    fn experiment(&self, rng: &mut Rng64) -> Option<(SkillId, State)> {
        self.inner.experiment(rng)
    }
    fn distance(&self, skill: SkillId, s: &State, rng: &mut Rng64) -> usize {
        self.inner.distance(skill, s, rng)
    }
    fn reuse(&self) -> Reuse {
        self.inner.reuse()
    }
    fn certainty(&self, skill: SkillId) -> Option<Certainty> {
        self.inner.certainty(skill)
    }
    fn certainty_on(&self, skill: SkillId, states: &BTreeSet<State>) -> Option<Certainty> {
        self.inner.certainty_on(skill, states)
    }
    fn visited(&self) -> Option<&BTreeSet<State>> {
        self.inner.visited()
    }
    // Forwarded so the search keeps its view of the primitives while no
    // summary changes (without it every search of a version-space run
    // read every primitive again: issue #21).
    fn summaries_version(&self) -> Option<u64> {
        self.inner.summaries_version()
    }
}
