//! RRT baseline over states, as the reference runs it.
//!
//! What it is for: the paper's RRT rows. Before every step a fresh tree is
//! grown from the current state for a fixed number of iterations: sample a
//! uniformly random state (or, with probability 0.1, the goal point: the
//! goal's literals, every other variable 0), find the nearest tree node
//! (squared Euclidean = Hamming distance), pick the skill whose effect,
//! added to the node as a ±1 vector, lands nearest the sample, and keep the new node only if the model really goes
//! there (the skill succeeds and no noise fires). The search stops early
//! when a new node is within distance 1 of the goal point. The executed
//! skill is the first step of the path to the last node added, or a random
//! skill when no node was added.
//!
//! Ties (nearest node, best skill) go to the LAST candidate: the reference
//! takes `torch.argmin`, which on CPU returned the last minimal index in
//! the PyTorch of the paper's time (pytorch/pytorch#17914, changed to the
//! first in 1.7, #37864). With first-index ties the search is biased to the
//! low-numbered skills, which in crafting and baking are the early steps,
//! and plans come out far shorter than the paper's.
//!
//! What it must never do: allocate per iteration in the nearest-node scan
//! (nodes live in one flat word array), or treat the goal point as the goal
//! (it is only what the reference samples; success is the goal's literals).

use super::{
    planning_episode, prepare, random_action, Config, FnAgent, Method, MethodError, MethodResult,
};
use crate::ir::{Bits, Cube, Domain, SkillId, State};
use crate::sim::{rng_for, stream, Rng64, Simulator};
use rand::Rng;

pub struct Rrt {
    name: &'static str,
    iterations: usize,
    config: Config,
}

impl Rrt {
    pub fn new(name: &'static str, iterations: usize, config: Config) -> Rrt {
        Rrt {
            name,
            iterations,
            config,
        }
    }
}

/// The reference's goal bias.
const GOAL_SAMPLE_RATE: f64 = 0.1;

/// A primitive's effect as the ±1 vector the reference adds to a node.
struct Move {
    skill: SkillId,
    /// `(variable, true)` for a variable the effect sets, `false` for one it
    /// clears.
    lits: Vec<(usize, bool)>,
}

fn bit(words: &[u64], i: usize) -> bool {
    words[i / 64] >> (i % 64) & 1 == 1
}

fn hamming(a: &[u64], b: &[u64]) -> u32 {
    a.iter().zip(b).map(|(x, y)| (x ^ y).count_ones()).sum()
}

impl Move {
    /// Change of the squared distance to `sample` when this move is added
    /// to `node`, per variable: moving towards the sample −1, moving a
    /// variable that already agreed +1, and pushing a variable off the cube
    /// (setting a true one, clearing a false one) +1 or +3.
    fn delta(&self, node: &[u64], sample: &[u64]) -> i64 {
        self.lits
            .iter()
            .map(|&(v, up)| {
                let n = bit(node, v) as i64;
                let s = bit(sample, v) as i64;
                let d = if up { 1 } else { -1 };
                let after = n + d - s;
                let before = n - s;
                after * after - before * before
            })
            .sum()
    }

    /// Whether the move stays on the cube from `node` (the reference's
    /// collision test fails otherwise, since no state has a 2 or a −1).
    fn on_cube(&self, node: &[u64]) -> bool {
        self.lits.iter().all(|&(v, up)| bit(node, v) != up)
    }
}

struct Tree {
    words: usize,
    /// Node states, `words` words each.
    states: Vec<u64>,
    parents: Vec<usize>,
    moves: Vec<usize>,
}

impl Tree {
    fn node(&self, i: usize) -> &[u64] {
        &self.states[i * self.words..(i + 1) * self.words]
    }

    fn len(&self) -> usize {
        self.parents.len()
    }

    fn nearest(&self, point: &[u64]) -> usize {
        let mut best = 0;
        let mut best_d = u32::MAX;
        for i in 0..self.len() {
            let d = hamming(self.node(i), point);
            if d <= best_d {
                best_d = d;
                best = i;
            }
        }
        best
    }
}

impl Rrt {
    #[allow(clippy::too_many_arguments)]
    fn choose(
        &self,
        state: &State,
        goal_point: &[u64],
        moves: &[Move],
        actions: &[SkillId],
        model: &mut Simulator<'_>,
        rng: &mut Rng64,
        scratch: &mut State,
    ) -> Result<SkillId, MethodError> {
        let n = state.len();
        let words = state.words().len();
        let mut tree = Tree {
            words,
            states: state.words().to_vec(),
            parents: vec![usize::MAX],
            moves: vec![usize::MAX],
        };
        let last_mask = if n % 64 == 0 {
            u64::MAX
        } else {
            (1u64 << (n % 64)) - 1
        };
        let mut sample = vec![0u64; words];
        let mut target = vec![0u64; words];
        for _ in 0..self.iterations {
            let point: &[u64] = if rng.gen::<f64>() > GOAL_SAMPLE_RATE {
                for w in sample.iter_mut() {
                    *w = rng.gen::<u64>();
                }
                if let Some(l) = sample.last_mut() {
                    *l &= last_mask;
                }
                &sample
            } else {
                goal_point
            };
            let near = tree.nearest(point);
            let node = tree.node(near);
            let mut best = 0;
            let mut best_d = i64::MAX;
            for (m, mv) in moves.iter().enumerate() {
                let d = mv.delta(node, point);
                if d <= best_d {
                    best_d = d;
                    best = m;
                }
            }
            let mv = &moves[best];
            if !mv.on_cube(node) {
                continue;
            }
            // The intended new node, and whether the model really gets there.
            target.copy_from_slice(node);
            for &(v, up) in &mv.lits {
                let (w, b) = (v / 64, 1u64 << (v % 64));
                if up {
                    target[w] |= b;
                } else {
                    target[w] &= !b;
                }
            }
            scratch.words_mut().copy_from_slice(node);
            model.set_state(scratch);
            let reached = model.step_in_place(mv.skill)?;
            if reached.words() != target.as_slice() {
                continue;
            }
            tree.states.extend_from_slice(&target);
            tree.parents.push(near);
            tree.moves.push(best);
            if hamming(&target, goal_point) <= 1 {
                break;
            }
        }
        // First step of the path to the last node added.
        let mut i = tree.len() - 1;
        if i == 0 {
            return Ok(random_action(actions, rng));
        }
        while tree.parents[i] != 0 {
            i = tree.parents[i];
        }
        Ok(moves[tree.moves[i]].skill)
    }
}

impl Method for Rrt {
    fn name(&self) -> &'static str {
        self.name
    }

    fn run(&self, domain: &Domain, seed: u64) -> Result<MethodResult, MethodError> {
        let (goal, actions) = prepare(domain)?;
        let moves: Vec<Move> = actions
            .iter()
            .map(|&a| Move {
                skill: a,
                lits: domain.skills[a].effect().literals().collect(),
            })
            .collect();
        let goal_point = goal_point(&goal);
        let mut model = Simulator::with_rng(domain, rng_for(seed, stream::BASELINE));
        let mut rng = rng_for(seed, stream::AGENT);
        let mut scratch = Bits::zeros(domain.num_vars());
        let mut agent = FnAgent(|s: &State| {
            self.choose(
                s,
                &goal_point.words(),
                &moves,
                &actions,
                &mut model,
                &mut rng,
                &mut scratch,
            )
        });
        planning_episode(domain, &goal, seed, self.config.max_steps, &mut agent)
    }
}

/// The reference's goal sample: the goal's literals, every other variable 0.
fn goal_point(goal: &Cube) -> Bits {
    goal.values.clone()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn move_prefers_a_variable_the_sample_wants() {
        let set3 = Move {
            skill: 0,
            lits: vec![(3, true)],
        };
        let node = [0b0001u64];
        assert_eq!(set3.delta(&node, &[0b1000]), -1);
        assert_eq!(set3.delta(&node, &[0b0000]), 1);
        assert_eq!(set3.delta(&[0b1000], &[0b1000]), 1);
        assert_eq!(set3.delta(&[0b1000], &[0b0000]), 3);
        assert!(set3.on_cube(&node));
        assert!(!set3.on_cube(&[0b1000]));
    }
}
