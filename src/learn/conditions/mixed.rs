//! Conditions partly stated, partly learned.
//!
//! What it is for: with an external environment, a primitive written
//! `pre ?` ("nobody knows this condition") has no stated condition to
//! believe, so its condition is learned, while every stated `pre` (or a
//! library's `use`-block belief) stays what the agent believes. [`Mixed`]
//! answers each skill from the one that owns it: the file for stated
//! conditions, a condition learner for the others.
//!
//! What it must never do: let the learner see or answer for a skill whose
//! condition is stated (it observes only the learned skills, and its
//! probes and experiments on stated skills are dropped), or look at a true
//! condition (there is none for `pre ?`).

use crate::ir::{Cube, Domain, Precondition, SkillId, State};
use crate::library::{ConditionModel, ConditionSummary, KnownConditions};
use crate::sim::Rng64;

/// Whether the agent has nothing to believe about `skill`'s condition: a
/// primitive written `pre ?` with no belief from a library.
pub fn unstated(domain: &Domain, skill: SkillId) -> bool {
    domain.skills[skill]
        .as_primitive()
        .is_some_and(|p| p.belief.is_none() && matches!(p.pre, Precondition::Unknown))
}

/// Whether some primitive of `domain` is [`unstated`].
pub fn needs_learning(domain: &Domain) -> bool {
    domain.primitives().any(|k| unstated(domain, k))
}

/// Stated conditions from the file, learned ones from `learner`.
pub struct Mixed<'d> {
    known: KnownConditions<'d>,
    learner: Box<dyn ConditionModel + 'd>,
    /// Per domain skill: whether `learner` owns it.
    learned: Vec<bool>,
}

impl<'d> Mixed<'d> {
    /// `learner` answers for the [`unstated`] primitives of `domain`.
    pub fn new(domain: &'d Domain, learner: Box<dyn ConditionModel + 'd>) -> Mixed<'d> {
        Mixed {
            known: KnownConditions { domain },
            learner,
            learned: (0..domain.skills.len())
                .map(|k| unstated(domain, k))
                .collect(),
        }
    }

    fn owner(&self, skill: SkillId) -> &dyn ConditionModel {
        if self.learned.get(skill).copied().unwrap_or(false) {
            &*self.learner
        } else {
            &self.known
        }
    }

    fn learns(&self, skill: SkillId) -> bool {
        self.learned.get(skill).copied().unwrap_or(false)
    }
}

impl ConditionModel for Mixed<'_> {
    fn condition(&self, skill: SkillId, s: &State, rng: &mut Rng64) -> Cube {
        self.owner(skill).condition(skill, s, rng)
    }

    fn fails_in(&self, skill: SkillId, s: &State) -> bool {
        self.owner(skill).fails_in(skill, s)
    }

    fn is_ready(&self, skill: SkillId) -> bool {
        self.owner(skill).is_ready(skill)
    }

    fn observe(&mut self, skill: SkillId, s: &State, success: bool) {
        if self.learns(skill) {
            self.learner.observe(skill, s, success);
        }
    }

    fn summary(&self, skill: SkillId) -> ConditionSummary {
        self.owner(skill).summary(skill)
    }

    fn planning_condition(&self, skill: SkillId) -> Option<crate::ir::Condition> {
        self.owner(skill).planning_condition(skill)
    }

    fn probe(&self, s: &State, rng: &mut Rng64) -> Option<SkillId> {
        self.learner.probe(s, rng).filter(|&k| self.learns(k))
    }

    fn may_need(&self, skill: SkillId) -> Option<Cube> {
        // A stated condition's bound (`KnownConditions::may_need`) is not
        // used here: the probes of `pre ?` runs are judged as they were
        // before it existed (measured nowhere else).
        match self.learns(skill) {
            true => self.learner.may_need(skill),
            false => None,
        }
    }

    fn certainty(&self, skill: SkillId) -> Option<crate::library::Certainty> {
        self.owner(skill).certainty(skill)
    }

    fn certainty_on(
        &self,
        skill: SkillId,
        states: &std::collections::BTreeSet<State>,
    ) -> Option<crate::library::Certainty> {
        self.owner(skill).certainty_on(skill, states)
    }

    fn visited(&self) -> Option<&std::collections::BTreeSet<State>> {
        self.learner.visited()
    }

    // The stated summaries never change, so the learner's version is the
    // whole model's: the search keeps its view of the primitives between
    // searches here too (issue #21; `RightByStep` forwards it likewise).
    fn summaries_version(&self) -> Option<u64> {
        self.learner.summaries_version()
    }

    fn experiment(&self, rng: &mut Rng64) -> Option<(SkillId, State)> {
        self.learner
            .experiment(rng)
            .filter(|(k, _)| self.learns(*k))
    }

    fn distance(&self, skill: SkillId, s: &State, rng: &mut Rng64) -> usize {
        self.owner(skill).distance(skill, s, rng)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ir::{Bits, Condition, Effect, Primitive, Skill, SkillKind};
    use crate::learn::conditions::{new_learner, LearnerKind, LearnerParams};
    use crate::library::Reuse;

    /// make_a (stated: none), make_b (`pre ?`, truly needs a).
    fn domain() -> Domain {
        let n = 2;
        let prim = |name: &str, e: usize, pre: Precondition| Skill {
            name: name.into(),
            kind: SkillKind::Primitive(Primitive {
                pre,
                effect: Effect::from_literals(n, [(e, true)]),
                fail: 0.0,
                belief: None,
            }),
        };
        Domain {
            name: "t".into(),
            vars: vec!["a".into(), "b".into()],
            skills: vec![
                prim("make_a", 0, Precondition::Known(Condition::always(n))),
                prim("make_b", 1, Precondition::Unknown),
            ],
            noise: 0.0,
            start: Bits::zeros(n),
            curriculum: vec![],
            goal: None,
        }
    }

    #[test]
    fn stated_skills_answer_from_the_file_and_unstated_ones_are_learned() {
        let d = domain();
        assert!(needs_learning(&d));
        assert!(!unstated(&d, 0) && unstated(&d, 1));
        let params = LearnerParams::default();
        let learner = new_learner(LearnerKind::VersionSpace, &d, &params);
        let mut m = Mixed::new(&d, learner);
        let none = Bits::zeros(2);
        let a = Bits::from_indices(2, [0]);
        // Stated: believed from the start, and nothing observed changes it
        // (nor the version the search keeps its view of the summaries by).
        assert!(m.summary(0).ready);
        let v0 = m.summaries_version();
        assert!(v0.is_some());
        m.observe(0, &a, false);
        assert_eq!(m.summary(0).samples, 0);
        assert_eq!(m.summaries_version(), v0);
        assert!(!m.fails_in(0, &none));
        // Unstated: learned from what is observed.
        assert_eq!(m.summary(1).samples, 0);
        m.observe(1, &none, false);
        m.observe(1, &a, true);
        assert_eq!(m.summary(1).samples, 2);
        assert_ne!(m.summaries_version(), v0);
        let learned = m.summary(1).condition.expect("a condition is learned");
        assert!(learned.holds(&a) && !learned.holds(&none), "{learned:?}");
        // A learner inside: nothing it answers may be kept.
        assert_eq!(m.reuse(), Reuse::Nothing);
    }
}
