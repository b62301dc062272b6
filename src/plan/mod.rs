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
//!
//! What it must never do: look at the simulator's truth (only the
//! [`ConditionModel`] answers condition questions), draw randomness from
//! anything but the caller's seeded generator, or flatten a plan it does
//! not have to (laziness is what makes plans adapt to noise).

pub mod executor;
pub mod explain;
pub mod graph;
pub mod validate;

pub use executor::{
    goal_regression_episode, run_episode, step_succeeded, Agent, EpisodeResult, PlanEvent,
    SuccessRule,
};
pub use validate::{validate_plan, Validation};

use crate::ir::{Cube, State};
use crate::library::{ConditionModel, SkillLibrary, SkillRef};
use crate::sim::Rng64;

/// The hierarchical planner's recursion limit (the paper's `rec_max`; a
/// plan chains at most `REC_MAX + 1` skills, see [`plan`]).
pub const REC_MAX: usize = 3;

/// The flat goal-regression baseline's recursion limit (the paper's).
pub const FLAT_REC_MAX: usize = 100;

/// Planning gave up: the recursion limit was reached (the goal is "too
/// complicated" for the skills at hand), or the library is empty. The
/// executor then takes a random skill, as the reference does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PlanFailed;

/// Algorithm 1 from `s` to `g`: a lazy plan, head first, whose last element
/// is the skill chosen for `g` and whose earlier elements are the plan for
/// that skill's condition (recursively).
///
/// Recursion `rec` starts at 0 and planning fails at `rec > rec_max`, as
/// the paper's Algorithm 1 writes it (`if rec > rec_max`): a plan chains
/// at most `rec_max + 1` skills. The reference code stops one level
/// earlier (`rec >= rec_max`); `rec_max - 1` here reproduces it. As in the
/// reference, a failed plan makes the executor take one random skill; an
/// empty goal, or one that already holds, gets a random skill; a skill the
/// agent does not believe fails in `s` ends the recursion.
pub fn plan(
    library: &SkillLibrary,
    model: &dyn ConditionModel,
    s: &State,
    g: &Cube,
    rec_max: usize,
    rng: &mut Rng64,
) -> Result<Vec<SkillRef>, PlanFailed> {
    // Every condition below is asked in `s`, of an unchanging library:
    // composite conditions are computed once per call (a pure model only).
    plan_memo(
        library,
        model,
        s,
        g,
        rec_max,
        rng,
        &mut crate::library::ConditionMemo::default(),
    )
}

/// [`plan`] with composite conditions through `memo`, which must hold
/// conditions of this library in this state `s` only — or, for a model with
/// [`ConditionModel::state_free_conditions`], of this library in any state
/// (the executor keeps one for a whole episode then). Same plan.
pub fn plan_memo(
    library: &SkillLibrary,
    model: &dyn ConditionModel,
    s: &State,
    g: &Cube,
    rec_max: usize,
    rng: &mut Rng64,
    memo: &mut crate::library::ConditionMemo,
) -> Result<Vec<SkillRef>, PlanFailed> {
    let mut reversed = Vec::new();
    let mut goal = std::borrow::Cow::Borrowed(g);
    let mut rec = 0;
    // The recursion of Algorithm 1 is a tail call on the condition of the
    // chosen skill, so it runs as a loop (rec_max 100 must not cost stack).
    loop {
        if rec > rec_max {
            return Err(PlanFailed);
        }
        let chosen = if goal.is_empty() || goal.holds(s) {
            library.random_skill(rng)
        } else {
            library.closest_skill_memo(s, &goal, model, rng, memo)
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
                // A composite fails where its computed condition does not
                // hold. As in the reference (`fails_in`, then
                // `get_condition` for the next goal), the next goal is a
                // fresh computation: with a learner that samples its
                // conditions it is another draw, which may differ from the
                // one that was found to fail (a pure model answers both
                // from `memo`).
                if !library.condition_holds_memo(chosen, s, model, rng, memo) {
                    library.condition_memo(chosen, s, model, rng, memo)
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

#[cfg(test)]
mod tests;
