//! Question episodes (`--questions N`, the `hpdc` profile's default): after
//! the curriculum, episodes whose goal is a state where an unsettled
//! primitive's outcome would settle a literal of its condition, then the
//! primitive executed there.
//!
//! What it is for: the probes of training ask only in the states the
//! agent's plans happen to pass through; a literal of a primitive's
//! specific boundary `S` that every such state held (`gloves_on` with every
//! `cut_wood` so far) stays a candidate. A question travels there: with
//! the agent's own planner, from the start state, to `G & !l & !e` (`G` the
//! condition the agent plans with, `l` a literal of `S` outside `G`, `e` one
//! effect literal, so the step can show its outcome), and executes the
//! primitive. A success drops every literal of `S` false there, a failure
//! makes `G` hit one. The trainer then trains the last curriculum goal
//! again until confirmed (`--advance confirmed`), so the test runs plans
//! that were executed under what the questions taught.
//!
//! What it must never do: put the world in a state (it only executes
//! skills, as a robot can), ask what the planner cannot reach under the
//! belief (no step is spent on an unreachable question), learn skills from
//! a question episode (its goal is no curriculum goal), or ask the same
//! literal of the same primitive twice.

use crate::ir::{Cube, Domain, SkillId, State, VarId};
use crate::learn::curriculum::{TrainConfig, Training};
use crate::library::{ConditionModel, SkillLibrary, SkillRef};
use crate::plan::{run_episode, Agent};
use crate::sim::{Environment, Rng64, SimError};
use std::collections::BTreeSet;

/// Planner searches a question episode may try before it gives up (every
/// unreachable question costs a search, never a step).
const SEARCHES_PER_QUESTION: usize = 256;

/// Unreachable questions one primitive may cost a question episode before
/// the search moves on to the next primitive: a primitive whose `S` is
/// full of literals no plan can falsify (crafting's `make_stick` keeps
/// `!iron` and 14 more like it, and nothing is ever made without a stick)
/// would otherwise spend every search and end the questions before the
/// primitives after it were asked (session 13: `make_earrings`'s
/// `diamond`, reachable, was never asked on crafting seed 1).
const SEARCHES_PER_PRIMITIVE: usize = 4;

/// Work budget of one question's search: a hundredth of the planner's
/// (`plan::search::DEFAULT_WORK_BUDGET`). An unreachable question spends
/// all of it, and at the full budget those searches made baking's run 11
/// times slower; on crafting and the seven fixtures, seeds 0–299, a
/// hundredth finds the same questions (session 13, README).
const QUESTION_WORK_BUDGET: usize = crate::plan::search::DEFAULT_WORK_BUDGET / 100;

/// Steps beyond four times the searched plan a question episode may take
/// (2× + 4 lost 0.4 points of right conditions on the fixtures; no limit
/// made crafting's run 2.8 times the CPU, session 13).
const QUESTION_SLACK: usize = 10;

/// Run up to `training.episodes / share` (rounded up) question episodes
/// from `start`. Each counts as a training episode (`training.questions`
/// says how many were).
#[allow(clippy::too_many_arguments)]
pub fn ask_questions(
    domain: &Domain,
    library: &SkillLibrary,
    model: &mut dyn ConditionModel,
    agent: &mut Agent,
    env: &mut dyn Environment,
    cfg: &TrainConfig,
    rng: &mut Rng64,
    training: &mut Training,
    max_steps: usize,
    start: &State,
) -> Result<(), SimError> {
    let budget = training.episodes.div_ceil(cfg.questions.max(1));
    let mut asked = BTreeSet::new();
    // Primitives in turn, so that one skill's unreachable literals do not
    // take every question.
    let mut turn = 0;
    for _ in 0..budget {
        let Some((k, question, planned)) =
            next_question(domain, library, &*model, start, turn, &mut asked)
        else {
            break;
        };
        turn = k + 1;
        agent.forget_plan();
        // The agent may wander where the search went straight (it plans
        // hierarchically first): four times the searched plan and a little
        // more is the question's step limit, not the training's.
        let limit = max_steps.min(4 * planned + QUESTION_SLACK);
        let ep = run_episode(env, library, model, agent, &question, limit, rng)?;
        training.episodes += 1;
        training.questions += 1;
        training.steps += ep.executed.len();
        if ep.reached {
            let after = env.step(k)?;
            let effect = library.effect(SkillRef::Primitive(k));
            let ok = crate::plan::step_succeeded(effect, &ep.end, &after, cfg.success_rule);
            model.observe(k, &ep.end, ok);
            training.steps += 1;
        }
    }
    Ok(())
}

/// The next reachable question from primitive `turn` on: a primitive
/// whose condition the states seen leave unsettled and a literal of its
/// `S` not yet asked, with the question's cube; `None` when the searches
/// run out.
fn next_question(
    domain: &Domain,
    library: &SkillLibrary,
    model: &dyn ConditionModel,
    start: &State,
    turn: usize,
    asked: &mut BTreeSet<(SkillId, VarId, bool)>,
) -> Option<(SkillId, Cube, usize)> {
    let skills = domain.skills.len();
    let mut searches = 0;
    // Rounds over the primitives while one of them was cut off with
    // literals left to ask (`asked` grows, so every round asks new ones).
    let mut cut_off = true;
    while std::mem::take(&mut cut_off) {
        for k in (0..skills).map(|i| (turn + i) % skills) {
            let mut unreachable = 0;
            if !domain.skills[k].is_primitive() || !model.certainty(k).is_some_and(|c| !c.settled) {
                continue;
            }
            let (Some(specific), Some(general)) = (model.may_need(k), model.planning_condition(k))
            else {
                continue;
            };
            // A disjunction or two terms: no one `G` to ask against.
            let [g] = &general.cubes[..] else { continue };
            let effect = library.effect(SkillRef::Primitive(k));
            for (v, b) in specific.literals() {
                if g.literals().any(|(w, _)| w == v) || !asked.insert((k, v, b)) {
                    continue;
                }
                let mut lits: Vec<(VarId, bool)> = g.literals().collect();
                lits.push((v, !b));
                // The effect must not hold already, or the step shows nothing.
                if !effect.literals().any(|(e, x)| lits.contains(&(e, !x))) {
                    match effect.literals().find(|&(e, x)| !lits.contains(&(e, x))) {
                        Some((e, x)) => lits.push((e, !x)),
                        None => continue,
                    }
                }
                let question = Cube::from_literals(start.len(), lits);
                let (plan, _) = crate::plan::search::search(
                    library,
                    model,
                    start,
                    &question,
                    QUESTION_WORK_BUDGET,
                );
                if let Ok(steps) = plan {
                    return Some((k, question, steps.len()));
                }
                searches += 1;
                unreachable += 1;
                if searches >= SEARCHES_PER_QUESTION {
                    return None;
                }
                if unreachable >= SEARCHES_PER_PRIMITIVE {
                    cut_off = true;
                    break;
                }
            }
        }
    }
    None
}
