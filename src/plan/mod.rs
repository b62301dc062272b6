//! Algorithm 1: hierarchical goal regression over a [`SkillLibrary`], with
//! lazy plans, and the executor that runs one episode with it.
//!
//! What it is for: choosing, from state `s`, the skills that lead to goal
//! `g` exactly as the paper's reference planner does (see
//! shared/design/reference-behaviour.md, "Planner"): the skill whose effect
//! is most similar to "from `s` to `g`", preferring the most recently added
//! (higher-level) ones, then the one whose condition is closest to `s`; when
//! the agent believes it fails in `s`, plan for its condition first, up to
//! `rec_max` levels. A plan is a list of [`SkillRef`]s whose composite
//! elements are expanded only when they reach the front ([`executor`]).
//! Which skill it takes for a goal is [`choice`]'s.
//!
//! What it must never do: look at the simulator's truth (only the
//! [`ConditionModel`] answers condition questions), draw randomness from
//! anything but the caller's seeded generator, or flatten a plan it does
//! not have to (laziness is what makes plans adapt to noise).

pub mod choice;
pub mod episode;
pub mod executor;
pub mod explain;
pub mod graph;
mod nodes;
mod relaxed;
pub mod search;
pub(crate) mod validate;

pub use episode::{
    goal_regression_episode, run_episode, step_succeeded, EpisodeResult, SuccessRule,
};
pub use executor::{Agent, PlanEvent, PlannerKind};

pub use choice::random_skill;

use crate::ir::{Cube, State};
use crate::library::{ConditionMemo, ConditionModel, Reuse, SkillLibrary, SkillRef};
use crate::sim::Rng64;

/// The hierarchical planner's recursion limit (the paper's `rec_max`; a
/// plan chains at most `REC_MAX + 1` skills, see [`Planner::plan`]).
pub const REC_MAX: usize = 3;

/// The flat goal-regression baseline's recursion limit (the paper's).
pub const FLAT_REC_MAX: usize = 100;

/// Planning gave up: the recursion limit was reached (the goal is "too
/// complicated" for the skills at hand), or the library is empty. The
/// executor then takes a random skill, as the reference does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PlanFailed;

/// Algorithm 1 over one unchanging library, with the memo of composite
/// conditions it owns: every condition a planning call asks is asked in
/// one state of that library, so with a pure condition model each
/// composite's condition is computed once per call instead of once per
/// occurrence in the candidates' expansion trees; with a model whose
/// conditions do not depend on the state either ([`Reuse::StateFree`]) the
/// memo lasts as long as the planner (the executor keeps one for a whole
/// episode). The library is borrowed, so it cannot change meanwhile.
/// Same plans as without any memo.
pub struct Planner<'l> {
    library: &'l SkillLibrary,
    reuse: Reuse,
    memo: ConditionMemo,
}

impl<'l> Planner<'l> {
    /// A planner over `library` for `model` (asks [`ConditionModel::reuse`]
    /// once, which may look at every primitive).
    pub fn new(library: &'l SkillLibrary, model: &dyn ConditionModel) -> Planner<'l> {
        Planner::with_reuse(library, model.reuse())
    }

    /// A planner over `library` for a model whose [`ConditionModel::reuse`]
    /// is `reuse` (the executor asks it once per run).
    pub fn with_reuse(library: &'l SkillLibrary, reuse: Reuse) -> Planner<'l> {
        Planner {
            library,
            reuse,
            memo: ConditionMemo::new(reuse),
        }
    }

    pub fn library(&self) -> &'l SkillLibrary {
        self.library
    }

    /// Whether the agent believes `r` runs in `s` (its condition, a
    /// composite's computed through the planner's memo, holds there).
    pub fn runs(
        &mut self,
        r: SkillRef,
        s: &State,
        model: &dyn ConditionModel,
        rng: &mut Rng64,
    ) -> bool {
        match r {
            SkillRef::Primitive(id) => !model.fails_in(id, s),
            SkillRef::Composite(_) => {
                self.at_state();
                self.memo.holds(self.library, r, s, model, rng)
            }
        }
    }

    /// The memo is about to be asked in `s`: one that holds conditions
    /// of another state goes, unless the model's do not depend on it.
    fn at_state(&mut self) {
        if self.reuse < Reuse::StateFree {
            self.memo = ConditionMemo::new(self.reuse);
        }
    }

    /// Algorithm 1 from `s` to `g`: a lazy plan, head first, whose last
    /// element is the skill chosen for `g` and whose earlier elements are
    /// the plan for that skill's condition (recursively).
    ///
    /// Recursion `rec` starts at 0 and planning fails at `rec > rec_max`,
    /// as the paper's Algorithm 1 writes it (`if rec > rec_max`): a plan
    /// chains at most `rec_max + 1` skills. The reference code stops one
    /// level earlier (`rec >= rec_max`); `rec_max - 1` here reproduces it.
    /// As in the reference, a failed plan makes the executor take one
    /// random skill; an empty goal, or one that already holds, gets a
    /// random skill; a skill the agent does not believe fails in `s` ends
    /// the recursion.
    pub fn plan(
        &mut self,
        model: &dyn ConditionModel,
        s: &State,
        g: &Cube,
        rec_max: usize,
        rng: &mut Rng64,
    ) -> Result<Vec<SkillRef>, PlanFailed> {
        self.at_state();
        let library = self.library;
        let memo = &mut self.memo;
        let mut reversed = Vec::new();
        let mut goal = std::borrow::Cow::Borrowed(g);
        let mut rec = 0;
        // The recursion of Algorithm 1 is a tail call on the condition of
        // the chosen skill, so it runs as a loop (rec_max 100 must not cost
        // stack).
        loop {
            if rec > rec_max {
                return Err(PlanFailed);
            }
            let chosen = if goal.is_empty() || goal.holds(s) {
                choice::random_skill(library, rng)
            } else {
                choice::closest_skill(library, s, &goal, model, rng, memo)
            }
            .ok_or(PlanFailed)?;
            reversed.push(chosen);
            let next = match chosen {
                SkillRef::Primitive(id) => {
                    if !model.fails_in(id, s) {
                        break;
                    }
                    model.condition(id, s, rng)
                }
                SkillRef::Composite(_) => {
                    // A composite fails where its computed condition does
                    // not hold. As in the reference (`fails_in`, then
                    // `get_condition` for the next goal), the next goal is
                    // a fresh computation: with a learner that samples its
                    // conditions it is another draw, which may differ from
                    // the one that was found to fail (a pure model answers
                    // both from the memo).
                    if !memo.holds(library, chosen, s, model, rng) {
                        memo.condition(library, chosen, s, model, rng)
                    } else {
                        break;
                    }
                }
            };
            goal = std::borrow::Cow::Owned(next);
            rec += 1;
        }
        reversed.reverse();
        Ok(reversed)
    }

    /// The skill Algorithm 1 takes for goal `g` from `s`
    /// ([`choice::closest_skill`]), composite conditions through the memo.
    pub fn closest_skill(
        &mut self,
        model: &dyn ConditionModel,
        s: &State,
        g: &Cube,
        rng: &mut Rng64,
    ) -> Option<SkillRef> {
        self.at_state();
        choice::closest_skill(self.library, s, g, model, rng, &mut self.memo)
    }
}

#[cfg(test)]
mod tests;
