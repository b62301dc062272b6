//! Tabular Q-learning baseline, as the reference runs it.
//!
//! What it is for: the paper's Q-learning row. Reward −1 per step and 0 on
//! reaching the goal; up to `Config::train_episodes` episodes of up to 100
//! steps; training stops when 19 of the last 20 episodes reached the goal.
//! The reference's update bootstraps from the action its ε-greedy policy
//! draws in the next state (`r + γ Q(s', π_ε(s'))`), not from the maximum;
//! that is kept. Greedy ties go to the first skill. |π| and the times are,
//! as in the reference, means over the successful episodes among the last
//! 20 training episodes.
//!
//! What it must never do: iterate the Q table (it is a hash map keyed by
//! state words; only lookups and inserts, so its order cannot leak into a
//! result).

use super::{prepare, Config, Method, MethodError, MethodResult, Window};
use crate::ir::{Cube, Domain, SkillId};
use crate::sim::{rng_for, stream, Environment, Rng64, Simulator};
use rand::Rng;
use std::collections::HashMap;
use std::time::Instant;

pub struct QLearning {
    config: Config,
}

impl QLearning {
    pub fn new(config: Config) -> QLearning {
        QLearning { config }
    }
}

/// Q values per state (one entry per action), 0 where never updated.
struct Table {
    q: HashMap<Vec<u64>, Vec<f64>>,
    n_actions: usize,
}

impl Table {
    fn value(&self, s: &[u64], a: usize) -> f64 {
        self.q.get(s).map_or(0.0, |v| v[a])
    }

    fn policy(&self, s: &[u64], epsilon: f64, rng: &mut Rng64) -> usize {
        if rng.gen::<f64>() < epsilon {
            return rng.gen_range(0..self.n_actions);
        }
        match self.q.get(s) {
            None => 0,
            Some(v) => {
                let mut best = 0;
                for (a, &q) in v.iter().enumerate() {
                    if q > v[best] {
                        best = a;
                    }
                }
                best
            }
        }
    }

    fn update(&mut self, s: &[u64], a: usize, target: f64, alpha: f64) {
        let n = self.n_actions;
        let v = match self.q.get_mut(s) {
            Some(v) => v,
            None => self.q.entry(s.to_vec()).or_insert_with(|| vec![0.0; n]),
        };
        v[a] = (1.0 - alpha) * v[a] + alpha * target;
    }
}

/// One training episode; returns (success, steps, policy seconds).
pub(crate) fn episode<E: Environment>(
    env: &mut E,
    goal: &Cube,
    max_steps: usize,
    mut act: impl FnMut(&[u64]) -> usize,
    mut learn: impl FnMut(&[u64], usize, f64, &[u64], bool),
    actions: &[SkillId],
) -> Result<(bool, usize, f64), MethodError> {
    let mut state = env.reset()?;
    let mut policy_s = 0.0;
    for step in 0..max_steps {
        let t = Instant::now();
        let a = act(&state.words());
        policy_s += t.elapsed().as_secs_f64();
        let next = env.step(actions[a])?;
        let done = goal.holds(&next);
        let r = if done { 0.0 } else { -1.0 };
        learn(&state.words(), a, r, &next.words(), done);
        state = next;
        if done {
            return Ok((true, step + 1, policy_s));
        }
    }
    Ok((false, max_steps, policy_s))
}

impl Method for QLearning {
    fn name(&self) -> &'static str {
        "q-learning"
    }

    fn run(&self, domain: &Domain, seed: u64) -> Result<MethodResult, MethodError> {
        let (goal, actions) = prepare(domain)?;
        let c = &self.config;
        let mut env = Simulator::new(domain, seed);
        // The policy's draws feed both acting and the update's bootstrap
        // action, as in the reference; one generator for both.
        let rng = std::cell::RefCell::new(rng_for(seed, stream::AGENT));
        let table = std::cell::RefCell::new(Table {
            q: HashMap::new(),
            n_actions: actions.len(),
        });
        let mut window = Window::new(20);
        let mut n_train = 0;
        for _ in 0..c.train_episodes {
            let t = Instant::now();
            let (ok, len, policy_s) = episode(
                &mut env,
                &goal,
                c.max_steps,
                |s| table.borrow().policy(s, c.q_epsilon, &mut rng.borrow_mut()),
                |s, a, r, sp, _done| {
                    let mut tb = table.borrow_mut();
                    let ap = tb.policy(sp, c.q_epsilon, &mut rng.borrow_mut());
                    let target = r + c.gamma * tb.value(sp, ap);
                    tb.update(s, a, target, c.q_alpha);
                },
                &actions,
            )?;
            n_train += 1;
            window.push(ok, len, t.elapsed().as_secs_f64(), policy_s);
            if window.converged() {
                break;
            }
        }
        Ok(window.result(n_train, c.max_steps))
    }
}
