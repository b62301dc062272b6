//! Trajectory learning: how a successful episode becomes a learned skill,
//! or another way of achieving one (the paper's "Skill learning", the
//! reference's `learn_demonstration` and `SkillBase.add_skill`).
//!
//! What it is for: adding composites to the library, as one copy per
//! index key of their effect, and trajectories to existing ones.
//!
//! What it must never do: add a copy under a key where a composite with a
//! shorter plan already is, or store a start state twice in a row (the
//! trajectories of a run share it).

use super::{
    CompositeId, CompositeSkill, ConditionModel, Origin, SkillLibrary, SkillRef, Trajectory,
};
use crate::ir::{Cube, SkillId, State, VarId};
use crate::sim::Rng64;
use serde::Serialize;
use std::sync::Arc;

/// What learning from one successful trajectory did to the library.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub enum LearnOutcome {
    /// The trajectory was empty, or only primitive skills already achieve
    /// the goal from its start state: nothing to learn.
    Nothing,
    /// A new learned skill, stored as one copy per index key it was added
    /// under (none when every key already has a shorter learned skill).
    NewSkill(Vec<CompositeId>),
    /// The trajectory was added to these existing skills as another way.
    AddedTo(Vec<CompositeId>),
}

impl SkillLibrary {
    /// `start` as a trajectory's start state: the last one recorded when
    /// equal (a state comparison costs what a copy would, once per
    /// recorded episode), else a new shared copy.
    pub(super) fn shared_start(&mut self, start: &State) -> Arc<State> {
        match &self.last_start {
            Some(s) if **s == *start => s.clone(),
            _ => self.last_start.insert(Arc::new(start.clone())).clone(),
        }
    }

    /// Add a composite under each unit effect of its effect, as a separate
    /// copy per key (the reference's `SkillBase.add_skill`). It is not added
    /// under a key where a composite whose plan has fewer elements already
    /// is (the reference compares the new skill's shortest trajectory with
    /// the existing skills' current top-level plans, refined or not; equal
    /// lengths are added). Returns the copies made.
    pub fn add_composite(&mut self, skill: CompositeSkill) -> Vec<CompositeId> {
        let lits: Vec<(VarId, bool)> = skill.effect.literals().collect();
        self.add_composite_under(skill, lits)
    }

    /// [`SkillLibrary::add_composite`] with the index keys given apart from
    /// the skill's effect (written composites are keyed by their stated
    /// effect).
    pub fn add_composite_under(
        &mut self,
        skill: CompositeSkill,
        lits: Vec<(VarId, bool)>,
    ) -> Vec<CompositeId> {
        let len = skill.shortest_trajectory().map_or(0, |t| t.steps.len());
        let mut made = Vec::new();
        // The last key's copy takes the skill itself: a copy's effect is a
        // cube over every variable (the clones were 1.5% of the 100,000-
        // variable fixed workload, issue #21).
        let last = lits.len().saturating_sub(1);
        let mut skill = Some(skill);
        for (i, k) in lits.into_iter().enumerate() {
            let shortest = self
                .skills_under(k)
                .iter()
                .filter_map(|r| match r {
                    SkillRef::Composite(c) => Some(self.composites[*c].plan().len()),
                    SkillRef::Primitive(_) => None,
                })
                .min();
            if shortest.is_some_and(|m| len > m) {
                continue;
            }
            let mut copy = match i == last {
                true => skill.take().expect("taken at the last key only"),
                false => skill.clone().expect("taken at the last key only"),
            };
            copy.key = Some(k);
            let id = self.composites.len();
            self.composites.push(copy);
            self.push_under(k, SkillRef::Composite(id));
            made.push(id);
        }
        made
    }

    /// Learn from a successful episode (the reference's
    /// `learn_demonstration`): `steps` are its successful primitive steps
    /// from `start`, which reached `goal`.
    ///
    /// The skills "with the same effect" are those under the index key of
    /// the intended effect from `start` to `goal` — which exists only when
    /// that effect is a single literal, as the reference looks its whole
    /// effect up among unit keys. Those not known to fail in `start` are
    /// the candidates: with none, a new learned skill is made whose effect
    /// is the union of its steps' effects (first step wins a conflict) and
    /// whose plan is `steps`; otherwise the trajectory is added to every
    /// composite candidate as another way (replacing its ways when its
    /// effect is smaller), and nothing is learned when all candidates are
    /// primitive.
    pub fn learn_trajectory(
        &mut self,
        start: &State,
        goal: &Cube,
        steps: &[SkillId],
        model: &dyn ConditionModel,
        rng: &mut Rng64,
    ) -> LearnOutcome {
        if steps.is_empty() {
            return LearnOutcome::Nothing;
        }
        let intended = goal.unsatisfied_in(start);
        let mut candidates: Vec<SkillRef> = Vec::new();
        if intended.len() == 1 {
            if let Some(k) = intended.literals().next() {
                for &r in self.skills_under(k) {
                    if !self.fails_in(r, start, model, rng) {
                        candidates.push(r);
                    }
                }
            }
        }
        let refs: Vec<SkillRef> = steps.iter().map(|&id| SkillRef::Primitive(id)).collect();
        let mut effect = Cube::empty_dense(self.num_vars);
        for &id in steps {
            effect.union_assign_words(&self.primitive_effect_words[id]);
        }
        effect.compact();
        let start = self.shared_start(start);
        if candidates.is_empty() {
            let skill = CompositeSkill {
                name: None,
                effect,
                trajectories: vec![Arc::new(Trajectory { steps: refs, start })],
                refined: None,
                origin: Origin::Learned,
                key: None,
            };
            return LearnOutcome::NewSkill(self.add_composite(skill));
        }
        let mut added = Vec::new();
        // One trajectory, shared by every copy it is added to.
        let mut shared: Option<Arc<Trajectory>> = None;
        let mut way = || {
            shared
                .get_or_insert_with(|| {
                    Arc::new(Trajectory {
                        steps: refs.clone(),
                        start: start.clone(),
                    })
                })
                .clone()
        };
        for r in candidates {
            let SkillRef::Composite(c) = r else {
                continue;
            };
            let skill = &mut self.composites[c];
            if effect.len() < skill.effect.len() {
                skill.effect = effect.clone();
                skill.trajectories = vec![way()];
            } else if !skill.trajectories.iter().any(|t| t.steps == refs) {
                skill.trajectories.push(way());
            }
            added.push(c);
        }
        if added.is_empty() {
            LearnOutcome::Nothing
        } else {
            LearnOutcome::AddedTo(added)
        }
    }
}
