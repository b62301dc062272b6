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
//! calls the curriculum trainer (`learn::curriculum::Trainer::run`), exactly as
//! `hpdc run` does.

use super::{prepare, Config, Method, MethodError, MethodResult};
use crate::ir::Domain;
use crate::learn::conditions::{new_learner, LearnerKind, LearnerParams};
use crate::learn::curriculum::{self, TrainConfig};
use crate::library::{ConditionModel, KnownConditions, SkillLibrary};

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
}

impl Hierarchical {
    pub fn new(variant: Variant, config: Config) -> Hierarchical {
        Hierarchical { variant, config }
    }
}

impl Method for Hierarchical {
    fn name(&self) -> &'static str {
        match self.variant {
            Variant::Given => "hierarchical-given",
            Variant::LearnSkills => "hierarchical-learn-skills",
            Variant::LearnAll => "hierarchical-learn-all",
        }
    }

    fn run(&self, domain: &Domain, seed: u64) -> Result<MethodResult, MethodError> {
        let (goal, _) = prepare(domain)?;
        let mut cfg = match self.variant {
            Variant::LearnAll => TrainConfig::learning_conditions(seed),
            Variant::Given | Variant::LearnSkills => TrainConfig::known_conditions(seed),
        };
        cfg.rec_max = self.config.rec_max;
        cfg.test_steps = self.config.max_steps;
        cfg.learn_skills = self.variant != Variant::Given;
        if self.variant == Variant::Given && !domain.skills.iter().any(|s| !s.is_primitive()) {
            return Err(MethodError::Failed(
                "no expert skills: hierarchical-given needs the domain's expert library \
                 (<domain>-expert.hpd beside it)"
                    .to_string(),
            ));
        }
        let library = SkillLibrary::from_domain(domain);
        let mut known = KnownConditions { domain };
        let mut learner: Box<dyn ConditionModel + '_>;
        let model: &mut dyn ConditionModel = if self.variant == Variant::LearnAll {
            let params = LearnerParams {
                seed,
                ..LearnerParams::default()
            };
            learner = new_learner(LearnerKind::OmpGmm, domain, &params);
            learner.as_mut()
        } else {
            &mut known
        };
        let out = curriculum::Trainer::for_model(&*model).run(
            domain,
            library,
            model,
            &cfg,
            &goal,
            &mut |_| {},
        )?;
        Ok(MethodResult {
            goal_reached: out.test.reached,
            n_train: (self.variant != Variant::Given).then_some(out.training.episodes as f64),
            plan_length: out.test.executed.len() as f64,
            episode_time_s: out.test.wall_time.as_secs_f64(),
            plan_time_s: out.test.plan_time.as_secs_f64(),
        })
    }
}
