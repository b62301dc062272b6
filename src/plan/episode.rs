//! One episode: the agent acting from the environment's start state until
//! the goal holds or the step limit is reached, and when a step counts as
//! successful.
//!
//! What it is for: the loop around [`Agent`] (reset, plan, step, judge,
//! update) that training, testing and the baselines share, and the success
//! rule every judgement of a step goes through.
//!
//! What it must never do: read the environment's truth (it sees states
//! only), or time anything but the planning calls as planning time.

use super::executor::Agent;
use super::Planner;
use crate::ir::{Cube, Domain, SkillId, State};
use crate::library::{ConditionModel, KnownConditions, SkillLibrary, SkillRef};
use crate::sim::{rng_for, stream, Environment, Rng64, SimError, Simulator};
use std::time::{Duration, Instant};

/// When a step counts as successful.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub enum SuccessRule {
    /// The observed change contains the skill's effect: every effect
    /// literal holds afterwards and at least one of them changed (the
    /// contract in reference-behaviour.md; the reference's trajectory rule).
    #[default]
    Contains,
    /// Additionally, no variable outside the effect became true: the
    /// reference's `IntentLearner.update` compares the observed effect
    /// (the variables that became true) with the skill's effect for
    /// equality, so a noise flip to true in the same step is a failure.
    Exact,
}

/// Whether executing a skill with effect `effect` in `before` and
/// observing `after` was a success under `rule`.
pub fn step_succeeded(effect: &Cube, before: &State, after: &State, rule: SuccessRule) -> bool {
    if !effect.holds(after) || effect.holds(before) {
        return false;
    }
    match rule {
        SuccessRule::Contains => true,
        SuccessRule::Exact => {
            // Variables that went false → true, outside the effect.
            let became_true = match (after.dense_words(), before.dense_words()) {
                (Some(a), Some(b)) if !effect.mask.is_sparse() => a
                    .iter()
                    .zip(b)
                    .zip(&*effect.mask.words())
                    .any(|((a, b), m)| a & !b & !m != 0),
                _ => after
                    .support()
                    .any(|(i, a)| a & !before.word(i) & !effect.mask.word(i) != 0),
            };
            !became_true
        }
    }
}

/// [`step_succeeded`] for primitive `skill` of `library`, through the
/// effect's words (the executor judges every step, twice).
pub(super) fn primitive_step_succeeded(
    library: &SkillLibrary,
    skill: SkillId,
    before: &State,
    after: &State,
    rule: SuccessRule,
) -> bool {
    let words = library.primitive_effect_words(skill);
    if !words.holds(after) || words.holds(before) {
        return false;
    }
    match rule {
        SuccessRule::Contains => true,
        SuccessRule::Exact => step_succeeded(
            library.effect(SkillRef::Primitive(skill)),
            before,
            after,
            rule,
        ),
    }
}

/// What one episode did.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeResult {
    pub reached: bool,
    /// The state the episode started from.
    pub start: State,
    /// Every executed primitive, in order (the paper's plan `|π|` counts
    /// these).
    pub executed: Vec<SkillId>,
    /// Whether each executed step succeeded (by the agent's rule).
    pub succeeded: Vec<bool>,
    /// The successful primitive steps (the reference's trajectory rule:
    /// the observed change contains the effect): what skill learning uses.
    pub trajectory: Vec<SkillId>,
    /// Per trajectory step, whether it was a probe (`--explore probe`), an
    /// experiment rather than a step towards the goal.
    pub probes: Vec<bool>,
    /// Time spent in planner calls.
    pub plan_time: Duration,
    pub plan_calls: usize,
    /// Wall time of the whole episode (every plan call, step and update).
    pub wall_time: Duration,
    pub end: State,
}

/// Run one episode from `env.reset()` towards `goal` for at most
/// `max_steps` steps. A goal that holds in the start state is reached with
/// no step.
#[allow(clippy::too_many_arguments)]
pub fn run_episode(
    env: &mut dyn Environment,
    library: &SkillLibrary,
    model: &mut dyn ConditionModel,
    agent: &mut Agent,
    goal: &Cube,
    max_steps: usize,
    rng: &mut Rng64,
) -> Result<EpisodeResult, SimError> {
    let t0 = Instant::now();
    agent.take_stats();
    agent.begin_episode(max_steps);
    // The library does not change during the episode: one planner for it,
    // which with conditions that do not depend on the state computes
    // composite conditions once for the whole episode instead of once per
    // planning call.
    let reuse = agent.reuse(&*model);
    let mut planner = Planner::with_reuse(library, reuse);
    let start = env.reset()?;
    let mut state = start.clone();
    // The state after each step, written in place: swapped with `state`
    // after the step, so no state is allocated per step.
    let mut after = start.clone();
    let mut executed = Vec::new();
    let mut succeeded = Vec::new();
    let mut trajectory = Vec::new();
    let mut probes = Vec::new();
    // Asked after every step: the goal's words only.
    let goal_words = crate::ir::CubeWords::of(goal);
    let mut reached = goal_words.holds(&state);
    while !reached && executed.len() < max_steps {
        let Some(skill) = agent.next_step(&mut planner, &*model, &state, goal, rng) else {
            break;
        };
        env.step_into(skill, &mut after)?;
        let ok = agent.update(library, model, &state, skill, &after, rng);
        executed.push(skill);
        succeeded.push(ok);
        if primitive_step_succeeded(library, skill, &state, &after, SuccessRule::Contains) {
            trajectory.push(skill);
            probes.push(agent.last_step_was_probe());
        }
        std::mem::swap(&mut state, &mut after);
        reached = goal_words.holds(&state);
    }
    let (plan_time, plan_calls) = agent.take_stats();
    Ok(EpisodeResult {
        reached,
        start,
        executed,
        succeeded,
        trajectory,
        probes,
        plan_time,
        plan_calls,
        wall_time: t0.elapsed(),
        end: state,
    })
}

/// The flat goal-regression baseline (the paper's "Goal-regression" row):
/// Algorithm 1 with primitive skills only, known conditions and
/// `rec_max` 100, one test episode in the domain's simulator.
pub fn goal_regression_episode(
    domain: &Domain,
    goal: &Cube,
    seed: u64,
    max_steps: usize,
) -> Result<EpisodeResult, SimError> {
    Simulator::validate(domain)?;
    let library = SkillLibrary::primitives_only(domain);
    let mut model = KnownConditions { domain };
    let mut agent = Agent::new(super::FLAT_REC_MAX);
    let mut env = Simulator::new(domain, seed);
    let mut rng = rng_for(seed, stream::AGENT);
    run_episode(
        &mut env, &library, &mut model, &mut agent, goal, max_steps, &mut rng,
    )
}
