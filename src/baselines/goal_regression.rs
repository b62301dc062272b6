//! The flat goal-regression baseline (Algorithm 1 over primitives only,
//! rec_max 100), as the reference's `run_goal_regression.py` runs it.
//!
//! What it is for: the paper's Goal-regression row. The planner chains
//! back from the goal: the skill whose effect best matches "from s to g"
//! (most shared target literals; among equals the later skill, then the
//! one whose condition is closest to s); if that skill's condition does not
//! hold in s, the same for its condition, and so on, up to rec_max links;
//! the plan is the chain from its far end. The executor (the reference's
//! `IntentLearner`) keeps the plan: it drops leading skills whose effect
//! already holds, executes the first, removes it when its effect was
//! observed, and after a failure executes a random skill and then plans
//! afresh. A chain that hits rec_max gives a random skill.
//!
//! This is a private stand-in until the planner of branch `planner` is
//! merged; it follows shared/design/reference-behaviour.md ("Planner") with
//! the library's known conditions.
//!
//! What it must never do: recurse on the call stack (the chain is a loop),
//! or look at the simulator's truth other than through `KnownConditions`.

use super::{planning_episode, Agent, prepare, random_action, Config, Method, MethodError, MethodResult};
use crate::ir::{Cube, Domain, SkillId, State};
use crate::library::{ConditionModel, KnownConditions};
use crate::sim::{rng_for, stream, Rng64};

/// The flat planner's recursion limit (paper, Sec. V).
pub const REC_MAX: usize = 100;

pub struct GoalRegression {
    config: Config,
}

impl GoalRegression {
    pub fn new(config: Config) -> GoalRegression {
        GoalRegression { config }
    }
}

/// How many of the intended effect's literals `skill`'s effect also has.
fn similarity(domain: &Domain, skill: SkillId, intended: &Cube) -> usize {
    let e = domain.skills[skill].effect();
    // Agreeing "set" literals plus agreeing "clear" literals.
    let set_wanted = intended.values.and(&intended.mask);
    let clear_wanted = intended.mask.and_not(&intended.values);
    e.set.and_count(&set_wanted) + e.clear.and_count(&clear_wanted)
}

/// Algorithm 1 over primitives from `s` to `goal`: the plan, first skill
/// first, or `None` when the chain reaches `rec_max` links.
pub fn plan(
    domain: &Domain,
    actions: &[SkillId],
    known: &KnownConditions<'_>,
    s: &State,
    goal: &Cube,
    rec_max: usize,
    rng: &mut Rng64,
) -> Option<Vec<SkillId>> {
    let mut g = goal.clone();
    let mut chain = Vec::new();
    for _ in 0..rec_max {
        let main = if g.is_empty() || g.holds(s) {
            random_action(actions, rng)
        } else {
            let intended = g.unsatisfied_in(s);
            let best_sim = actions
                .iter()
                .map(|&a| similarity(domain, a, &intended))
                .max()
                .unwrap_or(0);
            // Later skills first (the reference reverses its candidates),
            // then the first closest condition.
            let mut choice = None;
            let mut choice_d = usize::MAX;
            for &a in actions.iter().rev() {
                if similarity(domain, a, &intended) != best_sim {
                    continue;
                }
                let d = known.condition(a, s, rng).distance(s);
                if d < choice_d {
                    choice_d = d;
                    choice = Some(a);
                }
            }
            choice.unwrap_or_else(|| random_action(actions, rng))
        };
        chain.push(main);
        if !known.fails_in(main, s) {
            chain.reverse();
            return Some(chain);
        }
        g = known.condition(main, s, rng);
    }
    None
}

/// The reference's executor around [`plan`].
struct Executor<'a, 'd> {
    domain: &'d Domain,
    actions: &'a [SkillId],
    known: KnownConditions<'d>,
    goal: &'a Cube,
    rng: Rng64,
    /// The current plan, next skill first; `None`: plan afresh.
    current: Option<Vec<SkillId>>,
}

impl Agent for Executor<'_, '_> {
    fn choose(&mut self, s: &State) -> Result<SkillId, MethodError> {
        // Two tries: a fresh plan whose every skill already holds would
        // otherwise be re-made forever; then a random skill.
        for _ in 0..2 {
            let plan = match self.current.take() {
                Some(p) => p,
                None => match plan(
                    self.domain,
                    self.actions,
                    &self.known,
                    s,
                    self.goal,
                    REC_MAX,
                    &mut self.rng,
                ) {
                    Some(p) => p,
                    None => {
                        let a = random_action(self.actions, &mut self.rng);
                        self.current = Some(vec![a]);
                        return Ok(a);
                    }
                },
            };
            let skip = plan
                .iter()
                .take_while(|&&a| self.domain.skills[a].effect().holds_in(s))
                .count();
            let rest = plan[skip..].to_vec();
            if let Some(&first) = rest.first() {
                self.current = Some(rest);
                return Ok(first);
            }
        }
        let a = random_action(self.actions, &mut self.rng);
        self.current = Some(vec![a]);
        Ok(a)
    }

    fn observe(&mut self, _before: &State, skill: SkillId, after: &State) {
        if self.domain.skills[skill].effect().holds_in(after) {
            if let Some(p) = &mut self.current {
                if !p.is_empty() {
                    p.remove(0);
                }
                if p.is_empty() {
                    self.current = None;
                }
            }
        } else {
            let a = random_action(self.actions, &mut self.rng);
            self.current = Some(vec![a]);
        }
    }
}

impl Method for GoalRegression {
    fn name(&self) -> &'static str {
        "goal-regression"
    }

    fn run(&self, domain: &Domain, seed: u64) -> Result<MethodResult, MethodError> {
        let (goal, actions) = prepare(domain)?;
        let mut agent = Executor {
            domain,
            actions: &actions,
            known: KnownConditions { domain },
            goal: &goal,
            rng: rng_for(seed, stream::AGENT),
            current: None,
        };
        planning_episode(domain, &goal, seed, self.config.max_steps, &mut agent)
    }
}
