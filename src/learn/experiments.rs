//! Designed experiments (option `--experiments N`).
//!
//! What it is for: some conditions cannot be learned from the states
//! training reaches. In crafting every state with `iron` also has `stick`,
//! so nothing the agent does from the all-false start can tell whether
//! `make_iron_pickaxe` needs `stick`. A simulator can be put in any state,
//! though, so after each training episode the condition model may ask for
//! up to N single-step experiments: it names a primitive and a state
//! ([`ConditionModel::experiment`]), the world is put in that state, the
//! primitive is executed and the model observes the outcome. This is a
//! stronger assumption than the paper's (the agent only ever starts from
//! the domain's start), which is why it is an option and every report
//! counts the experiments beside the training episodes.
//!
//! What it must never do: touch the training episodes' simulator or random
//! streams (the laboratory is a separate simulator with its own streams, so
//! a run with no experiment designed is the run without the option), show
//! the model anything but (state, success), or teach skills: experiments
//! are not trajectories.

use crate::ir::Domain;
use crate::library::{ConditionModel, SkillLibrary, SkillRef};
use crate::plan::executor::{step_succeeded, SuccessRule};
use crate::sim::{rng_for, stream, Environment, Rng64, SimError, Simulator};

/// A simulator for experiments and the stream their states are drawn from.
pub struct Laboratory<'d> {
    sim: Simulator<'d>,
    rng: Rng64,
    /// Experiments run so far.
    pub count: usize,
}

impl<'d> Laboratory<'d> {
    pub fn new(domain: &'d Domain, seed: u64) -> Laboratory<'d> {
        Laboratory {
            sim: Simulator::with_rng(domain, rng_for(seed, stream::LABORATORY)),
            rng: rng_for(seed, stream::EXPERIMENT),
            count: 0,
        }
    }

    /// Run up to `budget` experiments the model designs; stops early when
    /// it has nothing left to test.
    pub fn run(
        &mut self,
        library: &SkillLibrary,
        model: &mut dyn ConditionModel,
        budget: usize,
        rule: SuccessRule,
    ) -> Result<(), SimError> {
        for _ in 0..budget {
            let Some((skill, state)) = model.experiment(&mut self.rng) else {
                break;
            };
            self.sim.set_state(&state);
            let after = self.sim.step(skill)?;
            let effect = library.effect(SkillRef::Primitive(skill));
            let ok = step_succeeded(effect, &state, &after, rule);
            model.observe(skill, &state, ok);
            self.count += 1;
        }
        Ok(())
    }
}
