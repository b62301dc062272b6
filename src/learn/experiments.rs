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
//! Where experiments run is the caller's choice: with the built-in
//! simulator, a second simulator with its own noise stream
//! (`stream::LABORATORY`), so training episodes draw exactly what they
//! would without experiments; with an external environment, that world
//! itself (through its `set_state`: there is no second robot).
//!
//! What it must never do: touch the training episodes' random streams (a
//! run with no experiment designed is the run without the option), show
//! the model anything but (state, success), or teach skills: experiments
//! are not trajectories.

use crate::ir::Domain;
use crate::library::{ConditionModel, SkillLibrary, SkillRef};
use crate::plan::{step_succeeded, SuccessRule};
use crate::sim::{rng_for, stream, Environment, Rng64, SimError, Simulator};

/// The stream experiments' states are drawn from, and their count.
pub struct Laboratory {
    rng: Rng64,
    /// Experiments run so far.
    pub count: usize,
}

/// The built-in laboratory: a simulator of `domain` with its own noise
/// stream, apart from the one training episodes act in.
pub fn laboratory_simulator(domain: &Domain, seed: u64) -> Simulator<'_> {
    Simulator::with_rng(domain, rng_for(seed, stream::LABORATORY))
}

impl Laboratory {
    pub fn new(seed: u64) -> Laboratory {
        Laboratory {
            rng: rng_for(seed, stream::EXPERIMENT),
            count: 0,
        }
    }

    /// Run up to `budget` experiments the model designs in `world` (which
    /// must be able to be put in a state); stops early when the model has
    /// nothing left to test.
    pub fn run(
        &mut self,
        world: &mut dyn Environment,
        library: &SkillLibrary,
        model: &mut dyn ConditionModel,
        budget: usize,
        rule: SuccessRule,
    ) -> Result<(), SimError> {
        for _ in 0..budget {
            let Some((skill, state)) = model.experiment(&mut self.rng) else {
                break;
            };
            // The state the world is in is what the outcome is judged from.
            let state = world.set_state(&state)?;
            let after = world.step(skill)?;
            let effect = library.effect(SkillRef::Primitive(skill));
            let ok = step_succeeded(effect, &state, &after, rule);
            model.observe(skill, &state, ok);
            self.count += 1;
        }
        Ok(())
    }
}
