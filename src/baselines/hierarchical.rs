//! Our own method's three rows of Table II, behind the baselines' trait.
//!
//! What it is for: `hierarchical-given` (an expert library of composite
//! skills, `examples/<domain>-expert.hpd`, no training), and
//! `hierarchical-learn-skills` (skills learned from the curriculum,
//! conditions known) and `hierarchical-learn-all` (skills and conditions
//! learned, the paper's OMP + GMM learner), so that `hpdc bench` puts them
//! in the same table as the baselines. For `hierarchical-given` the domain
//! handed to [`Method::run`] must already hold the expert composites
//! (`hpdc bench` loads the domain with its expert file).
//!
//! What it must never do: hold planner or learner logic of its own: it only
//! runs a learning session (`session::run`), exactly as `hpdc run` does,
//! with the profile `hpdc bench --profile` names (the paper's unless
//! told), or for the `hpdc-learn-skills` and `hpdc-learn-all` rows the
//! default profile, so the table shows what a user gets beside the paper.

use super::{prepare, Config, Method, MethodError, MethodResult};
use crate::ir::Domain;
use crate::session::{self, Choices, Mode, RunSpec, World};

/// Which row of the table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variant {
    Given,
    LearnSkills,
    LearnAll,
}

pub struct Hierarchical {
    variant: Variant,
    config: Config,
    /// `Some(row name)`: the row runs the default profile, whatever
    /// `--profile` says, under this name.
    default_row: Option<&'static str>,
}

impl Hierarchical {
    pub fn new(variant: Variant, config: Config) -> Hierarchical {
        Hierarchical {
            variant,
            config,
            default_row: None,
        }
    }

    /// The same row with the default profile (`hpdc-learn-*`).
    pub fn with_default_profile(mut self, name: &'static str) -> Hierarchical {
        self.default_row = Some(name);
        self
    }
}

impl Method for Hierarchical {
    fn name(&self) -> &'static str {
        if let Some(name) = self.default_row {
            return name;
        }
        match self.variant {
            Variant::Given => "hierarchical-given",
            Variant::LearnSkills => "hierarchical-learn-skills",
            Variant::LearnAll => "hierarchical-learn-all",
        }
    }

    fn run(&self, domain: &Domain, seed: u64) -> Result<MethodResult, MethodError> {
        let (goal, _) = prepare(domain)?;
        if self.variant == Variant::Given && !domain.skills.iter().any(|s| !s.is_primitive()) {
            return Err(MethodError::Failed(
                "no expert skills: hierarchical-given needs the domain's expert library \
                 (<domain>-expert.hpd beside it)"
                    .to_string(),
            ));
        }
        // The profile's session, with the table's shared budgets.
        let choices = match self.default_row {
            None => Choices {
                profile: Some(self.config.profile),
                rec_max: Some(self.config.rec_max),
                max_steps: Some(self.config.max_steps),
                ..Choices::default()
            },
            Some(_) => Choices {
                max_steps: Some(self.config.max_steps),
                ..Choices::default()
            },
        };
        let mode = Mode {
            learn_skills: self.variant != Variant::Given,
            learn_conditions: self.variant == Variant::LearnAll,
        };
        let spec = RunSpec::new(&choices, mode, domain, seed)
            .map_err(|c| MethodError::Failed(c.to_string()))?;
        let out = session::run(&spec, domain, &goal, World::Simulator, &mut |_| {})?.outcome;
        Ok(MethodResult {
            goal_reached: out.test.reached,
            n_train: (self.variant != Variant::Given).then_some(out.training.episodes as f64),
            plan_length: out.test.executed.len() as f64,
            episode_time_s: out.test.wall_time.as_secs_f64(),
            plan_time_s: out.test.plan_time.as_secs_f64(),
        })
    }
}
