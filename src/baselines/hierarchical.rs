//! Our own method's three rows of Table II, behind the baselines' trait.
//!
//! What it is for: `hierarchical-given` (the expert library
//! `examples/<domain>-expert.hpd`, no skill learning), `hierarchical-learn-skills`
//! (skills learned from the curriculum, conditions known) and
//! `hierarchical-learn-all` (skills and conditions learned), so that
//! `hpdc bench` puts them in the same table as the baselines.
//!
//! What it must never do: hold planner or learner logic of its own: it only
//! calls the curriculum trainer (`learn`) and the executor (`plan`).

use super::{Config, Method, MethodError, MethodResult};
use crate::ir::Domain;

/// Which row of the table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variant {
    Given,
    LearnSkills,
    LearnAll,
}

pub struct Hierarchical {
    variant: Variant,
    #[allow(dead_code)]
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

    fn run(&self, _domain: &Domain, _seed: u64) -> Result<MethodResult, MethodError> {
        Err(MethodError::NotAvailable(
            "needs the curriculum trainer and executor (branch `planner`) and the condition \
             learners (branch `conditions`)",
        ))
    }
}
