//! A plan validator for tests and reports: replay executed steps without
//! noise and check each step's precondition and the goal.
//!
//! What it is for: an independent check of what the executor did, using
//! the domain's true preconditions (it is a test oracle, not agent
//! knowledge).
//!
//! What it must never do: be used by the agent while planning.

use crate::ir::{Cube, Domain, Precondition, SkillId, State};

/// What replaying a step sequence found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Validation {
    /// Indices of steps whose true precondition did not hold when replayed
    /// (a failed step changes nothing).
    pub failed_steps: Vec<usize>,
    /// Whether the goal holds after the last step.
    pub goal_reached: bool,
    pub end: State,
}

impl Validation {
    /// Every step's precondition held and the goal was reached.
    pub fn is_valid(&self) -> bool {
        self.failed_steps.is_empty() && self.goal_reached
    }
}

/// Replay `steps` from `start` noise-free and deterministically (no `fail`
/// draws): a step whose precondition holds applies its effect.
pub fn validate_plan(domain: &Domain, start: &State, steps: &[SkillId], goal: &Cube) -> Validation {
    let mut s = start.clone();
    let mut failed_steps = Vec::new();
    for (i, &id) in steps.iter().enumerate() {
        let Some(p) = domain.skills.get(id).and_then(|k| k.as_primitive()) else {
            failed_steps.push(i);
            continue;
        };
        let holds = match &p.pre {
            Precondition::Known(c) => c.holds(&s),
            Precondition::Unknown => false,
        };
        if holds {
            p.effect.apply(&mut s);
        } else {
            failed_steps.push(i);
        }
    }
    Validation {
        failed_steps,
        goal_reached: goal.holds(&s),
        end: s,
    }
}
