//! Planned questions (issue #17, "exploration that asks the useful
//! question"): after a training episode reached its goal, the agent spends
//! what is left of its step budget *travelling* to a state where two of a
//! relied-on primitive's candidate conditions disagree, and executes the
//! primitive there. A probe (`--explore probe`) can only ask in the state
//! the agent happens to be in; a question's state is one the agent plans
//! to with its own skills, as a robot would, so it needs nothing an
//! environment does not allow (no reset into a chosen state, unlike
//! `--experiments`).
//!
//! A question for primitive `k` is a cube `Q`: one candidate `C1` holds,
//! one literal of another candidate `C2` is false (`C1 ∧ ¬l`, for `l` in
//! `C2 \ C1`), and `k`'s effect does not already hold (a step whose effect
//! held is no evidence). Executed where `Q` holds, `k` succeeds under `C1`
//! and fails under `C2`: whichever happens removes one of them.
//!
//! What it must never do: read the domain's true conditions (only the
//! model's candidates), change the episode already learned from, or spend
//! more than the budget it is given.

use crate::ir::{Cube, SkillId, State};
use crate::library::{ConditionModel, SkillLibrary, SkillRef};
use crate::plan::{run_from, step_succeeded, Agent, SuccessRule};
use crate::sim::{Environment, Rng64, SimError};
use std::time::Instant;

/// The questions worth asking about `k` now, in the model's candidate
/// order (most general first). Empty when the model has none (settled, or
/// no boundaries) or a candidate is not a conjunction.
pub fn questions(model: &dyn ConditionModel, library: &SkillLibrary, k: SkillId) -> Vec<Cube> {
    let Some(certainty) = model.certainty(k) else {
        return Vec::new();
    };
    if certainty.settled {
        return Vec::new();
    }
    let cubes: Vec<&Cube> = certainty
        .candidates
        .iter()
        .filter(|c| c.is_conjunction())
        .map(|c| &c.cubes[0])
        .collect();
    let effect = library.effect(SkillRef::Primitive(k));
    let mut out: Vec<Cube> = Vec::new();
    for (i, c1) in cubes.iter().enumerate() {
        for (j, c2) in cubes.iter().enumerate() {
            if i == j {
                continue;
            }
            for (v, val) in c2.literals() {
                if c1.value_of(v) == Some(val) {
                    continue;
                }
                let mut q = (*c1).clone();
                if q.value_of(v).is_none() {
                    q.union_assign(&Cube::from_literals(q.num_vars(), [(v, !val)]));
                }
                // The effect must not hold where the question is asked.
                if let Some((ev, eval)) = effect.literals().next() {
                    match q.value_of(ev) {
                        Some(x) if x == eval => continue,
                        Some(_) => {}
                        None => q.union_assign(&Cube::from_literals(q.num_vars(), [(ev, !eval)])),
                    }
                }
                if !out.contains(&q) {
                    out.push(q);
                }
            }
        }
    }
    out
}

/// What [`ask`] did.
#[derive(Debug, Default, Clone, Copy)]
pub struct Asked {
    /// Steps executed (routes and questions).
    pub steps: usize,
    /// Questions whose state was reached and asked.
    pub asked: usize,
}

/// Travel to a question's state and ask it, for the primitives in
/// `relied` (in order, each once), within `budget` steps. `unreachable`
/// keeps the questions whose state a route did not reach, so that they
/// are not tried again every episode.
#[allow(clippy::too_many_arguments)]
pub fn ask(
    env: &mut dyn Environment,
    library: &SkillLibrary,
    model: &mut dyn ConditionModel,
    agent: &mut Agent,
    relied: &[SkillId],
    budget: usize,
    unreachable: &mut Vec<(SkillId, Cube)>,
    success_rule: SuccessRule,
    rng: &mut Rng64,
) -> Result<Asked, SimError> {
    let mut done = Asked::default();
    let mut seen = Vec::new();
    for &k in relied {
        if seen.contains(&k) {
            continue;
        }
        seen.push(k);
        for q in questions(&*model, library, k) {
            if done.steps >= budget {
                return Ok(done);
            }
            if unreachable.iter().any(|(s, c)| *s == k && *c == q) {
                continue;
            }
            let start: State = env.state().clone();
            agent.forget_plan();
            agent.begin_episode(budget - done.steps);
            let route = run_from(
                env,
                library,
                model,
                agent,
                start,
                &q,
                budget - done.steps - 1,
                rng,
                Instant::now(),
            )?;
            done.steps += route.executed.len();
            agent.forget_plan();
            if !route.reached || done.steps >= budget {
                if !route.reached {
                    unreachable.push((k, q));
                }
                continue;
            }
            let before = env.state().clone();
            let after = env.step(k)?;
            let ok = step_succeeded(
                library.effect(SkillRef::Primitive(k)),
                &before,
                &after,
                success_rule,
            );
            model.observe(k, &before, ok);
            done.steps += 1;
            done.asked += 1;
            // The candidates changed: the next question comes from them.
            break;
        }
    }
    Ok(done)
}
