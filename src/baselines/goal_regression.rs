//! The flat goal-regression baseline (the paper's "Goal-regression" row):
//! Algorithm 1 over primitive skills only, known conditions, rec_max 100,
//! with the reference's executor (keep the plan, drop leading skills whose
//! effect holds, a random skill after a failure, then plan afresh).
//!
//! What it is for: exposing `plan::goal_regression_episode` (the planner's
//! own implementation) through the baselines' [`Method`] trait.
//!
//! What it must never do: plan with composites or learned skills, or keep
//! a planner of its own (one Algorithm 1 in the crate).

use super::{prepare, Config, Method, MethodError, MethodResult};
use crate::ir::Domain;

pub struct GoalRegression {
    config: Config,
}

impl GoalRegression {
    pub fn new(config: Config) -> GoalRegression {
        GoalRegression { config }
    }
}

impl Method for GoalRegression {
    fn name(&self) -> &'static str {
        "goal-regression"
    }

    fn run(&self, domain: &Domain, seed: u64) -> Result<MethodResult, MethodError> {
        let (goal, _) = prepare(domain)?;
        let r = crate::plan::goal_regression_episode(domain, &goal, seed, self.config.max_steps)?;
        Ok(MethodResult {
            goal_reached: r.reached,
            n_train: None,
            plan_length: r.executed.len() as f64,
            episode_time_s: r.wall_time.as_secs_f64(),
            plan_time_s: r.plan_time.as_secs_f64(),
        })
    }
}
