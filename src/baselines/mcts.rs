//! MCTS (UCT) baseline, as the reference runs it.
//!
//! What it is for: the paper's MCTS rows. Before every step a fresh tree is
//! grown for a fixed number of iterations from the current state: select by
//! UCB1 with exploration constant 1/√2, expand the first untried skill,
//! roll out with uniformly random skills until the goal (reward −1 per step,
//! 0 on reaching the goal), back up the return. The executed skill is the
//! root child with the best mean return. The model is a simulator of the
//! domain's true dynamics, noise included, with its own random stream.
//!
//! What it must never do: roll out without a bound. The reference does
//! (random walks until the goal); here a rollout stops after
//! `Config::rollout_cap` steps and scores the steps it took.

use super::{
    planning_episode, prepare, random_action, Config, FnAgent, Method, MethodError, MethodResult,
};
use crate::ir::{Cube, Domain, SkillId, State};
use crate::math;
use crate::sim::{rng_for, stream, Rng64, Simulator};

pub struct Mcts {
    name: &'static str,
    iterations: usize,
    config: Config,
}

impl Mcts {
    pub fn new(name: &'static str, iterations: usize, config: Config) -> Mcts {
        Mcts {
            name,
            iterations,
            config,
        }
    }
}

/// The reference's exploration constant.
const EXPLORATION: f64 = std::f64::consts::FRAC_1_SQRT_2;

const NO_PARENT: usize = usize::MAX;

struct Node {
    state: State,
    parent: usize,
    /// Children in the order they were expanded, which is action order.
    children: Vec<usize>,
    /// The action (index into the action list) that led here.
    action: usize,
    visits: u64,
    total: f64,
    terminal: bool,
}

/// One search tree and the model it simulates with.
struct Search<'a, 'd> {
    goal: &'a Cube,
    actions: &'a [SkillId],
    model: &'a mut Simulator<'d>,
    rng: &'a mut Rng64,
    rollout_cap: usize,
    nodes: Vec<Node>,
}

impl Search<'_, '_> {
    fn child_state(&mut self, s: &State, action: usize) -> Result<State, MethodError> {
        self.model.set_state(s);
        Ok(self.model.step_in_place(self.actions[action])?.clone())
    }

    /// UCB1 over the children; ties go to the later child (the reference
    /// compares with `>=`).
    fn best_child(&self, node: usize, c: f64) -> usize {
        let parent = &self.nodes[node];
        let ln_n = math::ln(parent.visits as f64);
        let mut best = parent.children[0];
        let mut best_value = f64::NEG_INFINITY;
        for &ch in &parent.children {
            let child = &self.nodes[ch];
            let visits = child.visits as f64;
            let value = child.total / visits + c * (2.0 * ln_n / visits).sqrt();
            if value >= best_value {
                best_value = value;
                best = ch;
            }
        }
        best
    }

    fn select(&mut self) -> Result<usize, MethodError> {
        let mut node = 0;
        while !self.nodes[node].terminal {
            if self.nodes[node].children.len() < self.actions.len() {
                return self.expand(node);
            }
            node = self.best_child(node, EXPLORATION);
        }
        Ok(node)
    }

    fn expand(&mut self, node: usize) -> Result<usize, MethodError> {
        let action = self.nodes[node].children.len();
        let parent_state = self.nodes[node].state.clone();
        let state = self.child_state(&parent_state, action)?;
        let terminal = self.goal.holds(&state);
        let id = self.nodes.len();
        self.nodes.push(Node {
            state,
            parent: node,
            children: Vec::new(),
            action,
            visits: 0,
            total: 0.0,
            terminal,
        });
        self.nodes[node].children.push(id);
        Ok(id)
    }

    /// Random skills until the goal (or the cap): −1 per step that does not
    /// reach the goal.
    fn rollout(&mut self, node: usize) -> Result<f64, MethodError> {
        if self.nodes[node].terminal {
            return Ok(0.0);
        }
        self.model.set_state(&self.nodes[node].state);
        let mut reward = 0.0;
        for _ in 0..self.rollout_cap {
            let a = random_action(self.actions, self.rng);
            let s = self.model.step_in_place(a)?;
            if self.goal.holds(s) {
                break;
            }
            reward -= 1.0;
        }
        Ok(reward)
    }

    fn back_propagate(&mut self, mut node: usize, reward: f64) {
        while node != NO_PARENT {
            let n = &mut self.nodes[node];
            n.visits += 1;
            n.total += reward;
            node = n.parent;
        }
    }
}

impl Mcts {
    fn choose(
        &self,
        state: &State,
        goal: &Cube,
        actions: &[SkillId],
        model: &mut Simulator<'_>,
        rng: &mut Rng64,
    ) -> Result<SkillId, MethodError> {
        let mut search = Search {
            goal,
            actions,
            model,
            rng,
            rollout_cap: self.config.rollout_cap,
            nodes: Vec::with_capacity(self.iterations + 1),
        };
        search.nodes.push(Node {
            state: state.clone(),
            parent: NO_PARENT,
            children: Vec::new(),
            action: 0,
            visits: 0,
            total: 0.0,
            terminal: goal.holds(state),
        });
        for _ in 0..self.iterations {
            let node = search.select()?;
            let reward = search.rollout(node)?;
            search.back_propagate(node, reward);
        }
        if search.nodes[0].children.is_empty() {
            return Ok(random_action(actions, search.rng));
        }
        let best = search.best_child(0, 0.0);
        Ok(actions[search.nodes[best].action])
    }
}

impl Method for Mcts {
    fn name(&self) -> &'static str {
        self.name
    }

    fn run(&self, domain: &Domain, seed: u64) -> Result<MethodResult, MethodError> {
        let (goal, actions) = prepare(domain)?;
        let mut model = Simulator::with_rng(domain, rng_for(seed, stream::BASELINE));
        let mut rng = rng_for(seed, stream::AGENT);
        let mut agent = FnAgent(|s: &State| self.choose(s, &goal, &actions, &mut model, &mut rng));
        planning_episode(domain, &goal, seed, self.config.max_steps, &mut agent)
    }
}
