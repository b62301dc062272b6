//! The paper's comparison methods (Table II), each a planner or learner
//! over the IR and the simulator, behind one trait.
//!
//! What it is for: running one method on one domain's test goal with one
//! seed and reporting what the paper reports: whether the goal was reached,
//! training episodes `n_train`, plan length `|π|` (primitive steps executed)
//! and timings. Methods are selected by name ([`NAMES`], [`by_name`]):
//! `mcts-100/300/1000`, `rrt-1000/10000`, `q-learning`, `dqn`,
//! `goal-regression`, and the three rows of our own method.
//!
//! What it must never do: draw randomness from anything but
//! `sim::rng_for(seed, ..)` (a cell's result depends only on method, domain
//! and seed, whatever runs beside it), act with composites (baselines use the
//! domain's primitive skills only), or loop without a bound (every search
//! and rollout has a step cap).

pub mod dqn;
pub mod goal_regression;
pub mod hierarchical;
pub mod mcts;
pub mod qlearning;
pub mod rrt;

use crate::ir::{Cube, Domain, SkillId, State};
use crate::sim::{Environment, Rng64, SimError, Simulator};
use rand::Rng;
use serde::Serialize;
use std::fmt;
use std::time::Instant;

/// What one run of a method on one domain gives (the paper's columns).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MethodResult {
    pub goal_reached: bool,
    /// Training episodes, for methods that train.
    pub n_train: Option<f64>,
    /// Primitive steps executed in the test episode; for Q-learning and DQN,
    /// as the reference computes it, the mean length of the successful
    /// episodes among the last 20 training episodes. Steps taken when the
    /// goal was not reached (the episode's limit) otherwise.
    pub plan_length: f64,
    /// Wall time of the test episode (the reference scripts' `t_plan`).
    pub episode_time_s: f64,
    /// Time spent choosing skills (planning / search / policy) in it.
    pub plan_time_s: f64,
}

/// Why a method could not run at all.
#[derive(Debug, Clone, PartialEq)]
pub enum MethodError {
    /// The domain has no `goal` to test on.
    NoGoal,
    /// The domain has no primitive skill to act with.
    NoPrimitives,
    Sim(SimError),
    /// The method needs a part of hpdc that is not built yet.
    NotAvailable(&'static str),
    /// The method's own failure (e.g. training could not start).
    Failed(String),
}

impl fmt::Display for MethodError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MethodError::NoGoal => write!(f, "the domain has no `goal` to test on"),
            MethodError::NoPrimitives => write!(f, "the domain has no primitive skill"),
            MethodError::Sim(e) => write!(f, "{e}"),
            MethodError::NotAvailable(why) => write!(f, "not available yet: {why}"),
            MethodError::Failed(why) => write!(f, "{why}"),
        }
    }
}

impl std::error::Error for MethodError {}

impl From<SimError> for MethodError {
    fn from(e: SimError) -> Self {
        MethodError::Sim(e)
    }
}

/// Budgets and settings shared by the methods. [`Config::paper`] is the
/// paper's setting; [`Config::quick`] a smoke-test budget.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Config {
    /// Step limit of a test (and training) episode: 100 in the paper.
    pub max_steps: usize,
    /// Cap on one MCTS random rollout. The reference rolls out without a
    /// limit until the goal; a cap keeps a run bounded. A capped rollout
    /// scores as many -1 rewards as steps taken.
    pub rollout_cap: usize,
    /// Training episodes allowed to Q-learning and DQN: 5,000.
    pub train_episodes: usize,
    /// Q-learning learning rate: 0.1 (paper), 0.3 (reference code).
    pub q_alpha: f64,
    /// Q-learning ε: 0.2 (paper), 0.1 (reference code).
    pub q_epsilon: f64,
    /// Discount factor of Q-learning and DQN: 0.99.
    pub gamma: f64,
    /// DQN: episodes over which ε decays linearly from 1.0 to 0.1.
    pub dqn_decay_episodes: usize,
    /// Planner recursion limit of the hierarchical rows (3; the profile's).
    pub rec_max: usize,
    /// The profile of the hierarchical rows' sessions (`--profile`); not
    /// in the JSON report, whose `rec_max` shows what it changes.
    #[serde(skip)]
    pub profile: &'static crate::session::Profile,
}

impl Config {
    /// The paper's settings (Sec. V).
    pub fn paper() -> Config {
        Config {
            max_steps: 100,
            rollout_cap: 2_000,
            train_episodes: 5_000,
            q_alpha: 0.1,
            q_epsilon: 0.2,
            gamma: 0.99,
            dqn_decay_episodes: 1_000,
            rec_max: 3,
            // The table reproduces the paper's: its method's rows run the
            // paper's profile unless `hpdc bench --profile` says otherwise;
            // the `hpdc-*` rows always run the default profile.
            profile: crate::session::profile_named("paper").expect("the paper profile exists"),
        }
    }

    /// Q-learning as the reference code runs it (α 0.3, ε 0.1).
    pub fn reference_q(mut self) -> Config {
        self.q_alpha = 0.3;
        self.q_epsilon = 0.1;
        self
    }

    /// Small budgets for a smoke run: same methods, same shape of result.
    pub fn quick() -> Config {
        Config {
            rollout_cap: 200,
            train_episodes: 300,
            dqn_decay_episodes: 100,
            ..Config::paper()
        }
    }
}

impl Default for Config {
    fn default() -> Self {
        Config::paper()
    }
}

/// One comparison method.
pub trait Method: Sync {
    /// The name `hpdc bench` and its JSON use (one of [`NAMES`]).
    fn name(&self) -> &'static str;
    /// Solve `domain`'s goal from its start state; every random choice
    /// derives from `seed`.
    fn run(&self, domain: &Domain, seed: u64) -> Result<MethodResult, MethodError>;
}

/// Every method, in the paper's table order.
pub const NAMES: &[&str] = &[
    "mcts-100",
    "mcts-300",
    "mcts-1000",
    "rrt-1000",
    "rrt-10000",
    "q-learning",
    "dqn",
    "goal-regression",
    "hierarchical-given",
    "hierarchical-learn-skills",
    "hierarchical-learn-all",
    "hpdc-learn-skills",
    "hpdc-learn-all",
];

/// The method called `name`, with settings `config`.
pub fn by_name(name: &str, config: &Config) -> Option<Box<dyn Method>> {
    let c = config.clone();
    Some(match name {
        "mcts-100" => Box::new(mcts::Mcts::new("mcts-100", 100, c)),
        "mcts-300" => Box::new(mcts::Mcts::new("mcts-300", 300, c)),
        "mcts-1000" => Box::new(mcts::Mcts::new("mcts-1000", 1000, c)),
        "rrt-1000" => Box::new(rrt::Rrt::new("rrt-1000", 1000, c)),
        "rrt-10000" => Box::new(rrt::Rrt::new("rrt-10000", 10_000, c)),
        "q-learning" => Box::new(qlearning::QLearning::new(c)),
        "dqn" => Box::new(dqn::Dqn::new(c)),
        "goal-regression" => Box::new(goal_regression::GoalRegression::new(c)),
        "hierarchical-given" => Box::new(hierarchical::Hierarchical::new(
            hierarchical::Variant::Given,
            c,
        )),
        "hierarchical-learn-skills" => Box::new(hierarchical::Hierarchical::new(
            hierarchical::Variant::LearnSkills,
            c,
        )),
        "hierarchical-learn-all" => Box::new(hierarchical::Hierarchical::new(
            hierarchical::Variant::LearnAll,
            c,
        )),
        "hpdc-learn-skills" => Box::new(
            hierarchical::Hierarchical::new(hierarchical::Variant::LearnSkills, c)
                .with_default_profile("hpdc-learn-skills"),
        ),
        "hpdc-learn-all" => Box::new(
            hierarchical::Hierarchical::new(hierarchical::Variant::LearnAll, c)
                .with_default_profile("hpdc-learn-all"),
        ),
        _ => return None,
    })
}

/// What every method needs before it starts: the test goal and the
/// primitive skills to act with, and a domain the simulator can run.
pub(crate) fn prepare(domain: &Domain) -> Result<(Cube, Vec<SkillId>), MethodError> {
    let goal = domain.goal.clone().ok_or(MethodError::NoGoal)?;
    let actions: Vec<SkillId> = domain.primitives().collect();
    if actions.is_empty() {
        return Err(MethodError::NoPrimitives);
    }
    Simulator::validate(domain)?;
    Ok((goal, actions))
}

/// A uniformly random primitive (what a planner falls back on).
pub(crate) fn random_action(actions: &[SkillId], rng: &mut Rng64) -> SkillId {
    actions[rng.gen_range(0..actions.len())]
}

/// A planner acting one skill at a time: asked for a skill in the current
/// state, then told what executing it did.
pub(crate) trait Agent {
    fn choose(&mut self, s: &State) -> Result<SkillId, MethodError>;
    fn observe(&mut self, _before: &State, _skill: SkillId, _after: &State) {}
}

/// A stateless [`Agent`] from a closure.
pub(crate) struct FnAgent<F>(pub F);

impl<F: FnMut(&State) -> Result<SkillId, MethodError>> Agent for FnAgent<F> {
    fn choose(&mut self, s: &State) -> Result<SkillId, MethodError> {
        (self.0)(s)
    }
}

/// One test episode, as the reference's `run_episode` scripts: choose,
/// execute, observe; stop at the goal or after `max_steps` steps.
pub(crate) fn planning_episode(
    domain: &Domain,
    goal: &Cube,
    seed: u64,
    max_steps: usize,
    agent: &mut impl Agent,
) -> Result<MethodResult, MethodError> {
    let mut env = Simulator::new(domain, seed);
    let t0 = Instant::now();
    let mut plan_time = 0.0;
    let mut state = env.reset()?;
    let mut steps = 0usize;
    let mut reached = goal.holds(&state);
    while !reached && steps < max_steps {
        let tp = Instant::now();
        let a = agent.choose(&state)?;
        plan_time += tp.elapsed().as_secs_f64();
        let next = env.step(a)?;
        let tp = Instant::now();
        agent.observe(&state, a, &next);
        plan_time += tp.elapsed().as_secs_f64();
        state = next;
        steps += 1;
        reached = goal.holds(&state);
    }
    Ok(MethodResult {
        goal_reached: reached,
        n_train: None,
        plan_length: steps as f64,
        episode_time_s: t0.elapsed().as_secs_f64(),
        plan_time_s: plan_time,
    })
}

/// The reference's statistics over the last 20 training episodes of
/// Q-learning and DQN: success flags, lengths and times in a window.
#[derive(Debug, Clone)]
pub(crate) struct Window {
    size: usize,
    episodes: std::collections::VecDeque<(bool, usize, f64, f64)>,
}

impl Window {
    pub(crate) fn new(size: usize) -> Window {
        Window {
            size,
            episodes: std::collections::VecDeque::with_capacity(size + 1),
        }
    }

    pub(crate) fn push(&mut self, success: bool, length: usize, time_s: f64, plan_s: f64) {
        self.episodes.push_back((success, length, time_s, plan_s));
        if self.episodes.len() > self.size {
            self.episodes.pop_front();
        }
    }

    pub(crate) fn successes(&self) -> usize {
        self.episodes.iter().filter(|e| e.0).count()
    }

    /// The reference's stopping rule: at least 95% (19 of 20) of the window
    /// succeeded. An unfilled window counts its missing episodes as failures.
    pub(crate) fn converged(&self) -> bool {
        self.successes() as f64 >= 0.95 * self.size as f64
    }

    /// Mean length, episode time and policy time of the successful episodes.
    pub(crate) fn result(&self, n_train: usize, max_steps: usize) -> MethodResult {
        let ok: Vec<_> = self.episodes.iter().filter(|e| e.0).collect();
        let n = ok.len() as f64;
        if ok.is_empty() {
            return MethodResult {
                goal_reached: false,
                n_train: Some(n_train as f64),
                plan_length: max_steps as f64,
                episode_time_s: 0.0,
                plan_time_s: 0.0,
            };
        }
        MethodResult {
            goal_reached: true,
            n_train: Some(n_train as f64),
            plan_length: ok.iter().map(|e| e.1 as f64).sum::<f64>() / n,
            episode_time_s: ok.iter().map(|e| e.2).sum::<f64>() / n,
            plan_time_s: ok.iter().map(|e| e.3).sum::<f64>() / n,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_name_resolves_and_reports_its_name() {
        let c = Config::quick();
        for &n in NAMES {
            let m = by_name(n, &c).expect("known name");
            assert_eq!(m.name(), n);
        }
        assert!(by_name("mcts", &c).is_none());
    }

    #[test]
    fn window_stops_at_19_of_20() {
        // As the reference's buffer of 20 that starts all failures: the
        // 19th success in a row converges.
        let mut w = Window::new(20);
        w.push(false, 100, 0.0, 0.0);
        for i in 0..18 {
            w.push(true, 10 + i, 0.0, 0.0);
            assert!(!w.converged(), "after {} successes", i + 1);
        }
        w.push(true, 28, 0.0, 0.0);
        assert!(w.converged());
        let r = w.result(20, 100);
        // Mean of the successes' lengths 10..=28.
        assert!((r.plan_length - 19.0).abs() < 1e-9, "{}", r.plan_length);
        // The first failure leaves the window; a new one keeps 19 of 20,
        // a second makes it 18.
        w.push(false, 100, 0.0, 0.0);
        assert!(w.converged());
        w.push(false, 100, 0.0, 0.0);
        assert!(!w.converged(), "18 of the last 20");
    }
}
