//! DQN baseline: Q-learning with a small neural network.
//!
//! What it is for: the paper's DQN row. A multilayer perceptron (the state's
//! bits in, one hidden layer of 16 ReLU units, one Q value per skill out),
//! trained with Adam on a Huber loss from an experience replay buffer (one
//! minibatch of 32 every 4 steps), with a target network copied every
//! `TARGET_SYNC` updates. ε decays linearly
//! from 1.0 to 0.1 over `Config::dqn_decay_episodes`; the episode budget,
//! rewards, stopping rule and statistics are Q-learning's.
//!
//! What it must never do: spend time on the zero inputs. States are sparse
//! 0/1 vectors, so the first layer sums the weight rows of the set bits
//! only, forward and backward (what keeps 10 runs on crafting well under a
//! minute).

use super::qlearning::episode;
use super::{prepare, Config, Method, MethodError, MethodResult, Window};
use crate::ir::Domain;
use crate::sim::{rng_for, stream, Rng64, Simulator};
use rand::Rng;
use std::time::Instant;

pub struct Dqn {
    config: Config,
}

impl Dqn {
    pub fn new(config: Config) -> Dqn {
        Dqn { config }
    }
}

const HIDDEN: usize = 16;
const BATCH: usize = 32;
const REPLAY: usize = 10_000;
const WARMUP: usize = 100;
/// One gradient step every this many environment steps (Mnih et al. 2015).
const TRAIN_EVERY: usize = 4;
const TARGET_SYNC: usize = 250;
const LEARNING_RATE: f32 = 1e-3;
const EPS_START: f64 = 1.0;
const EPS_END: f64 = 0.1;

/// Indices of the set bits of a state, as the network's input.
fn ones(words: &[u64]) -> Vec<u32> {
    let mut v = Vec::new();
    for (wi, &w) in words.iter().enumerate() {
        let mut w = w;
        while w != 0 {
            v.push((wi * 64) as u32 + w.trailing_zeros());
            w &= w - 1;
        }
    }
    v
}

/// The Q network's parameters, flat: `w1` is inputs × HIDDEN (a row per
/// input, so a set bit adds one contiguous row), `w2` is actions × HIDDEN.
#[derive(Clone)]
struct Net {
    w1: Vec<f32>,
    b1: Vec<f32>,
    w2: Vec<f32>,
    b2: Vec<f32>,
    actions: usize,
}

impl Net {
    fn new(inputs: usize, actions: usize, rng: &mut Rng64) -> Net {
        // He-uniform initialisation for the ReLU layer, Glorot for the
        // linear output.
        let l1 = (6.0 / inputs.max(1) as f32).sqrt();
        let l2 = (6.0 / (HIDDEN + actions) as f32).sqrt();
        Net {
            w1: (0..inputs * HIDDEN)
                .map(|_| rng.gen_range(-l1..l1))
                .collect(),
            b1: vec![0.0; HIDDEN],
            w2: (0..actions * HIDDEN)
                .map(|_| rng.gen_range(-l2..l2))
                .collect(),
            b2: vec![0.0; actions],
            actions,
        }
    }

    fn hidden(&self, x: &[u32], h: &mut [f32; HIDDEN]) {
        h.copy_from_slice(&self.b1);
        for &i in x {
            let row = &self.w1[i as usize * HIDDEN..(i as usize + 1) * HIDDEN];
            for (hj, w) in h.iter_mut().zip(row) {
                *hj += w;
            }
        }
        for hj in h.iter_mut() {
            *hj = hj.max(0.0);
        }
    }

    fn q(&self, h: &[f32; HIDDEN], a: usize) -> f32 {
        let row = &self.w2[a * HIDDEN..(a + 1) * HIDDEN];
        self.b2[a] + row.iter().zip(h).map(|(w, x)| w * x).sum::<f32>()
    }

    fn greedy(&self, x: &[u32]) -> usize {
        let mut h = [0.0; HIDDEN];
        self.hidden(x, &mut h);
        let mut best = 0;
        let mut best_q = f32::NEG_INFINITY;
        for a in 0..self.actions {
            let q = self.q(&h, a);
            if q > best_q {
                best_q = q;
                best = a;
            }
        }
        best
    }

    fn max_q(&self, x: &[u32]) -> f32 {
        let mut h = [0.0; HIDDEN];
        self.hidden(x, &mut h);
        (0..self.actions)
            .map(|a| self.q(&h, a))
            .fold(f32::NEG_INFINITY, f32::max)
    }
}

/// Adam moments for every parameter, in `Net`'s layout.
struct Adam {
    m: Net,
    v: Net,
    t: i32,
}

fn zeros_like(n: &Net) -> Net {
    Net {
        w1: vec![0.0; n.w1.len()],
        b1: vec![0.0; n.b1.len()],
        w2: vec![0.0; n.w2.len()],
        b2: vec![0.0; n.b2.len()],
        actions: n.actions,
    }
}

fn adam_step(p: &mut [f32], g: &[f32], m: &mut [f32], v: &mut [f32], c1: f32, c2: f32) {
    const B1: f32 = 0.9;
    const B2: f32 = 0.999;
    for i in 0..p.len() {
        m[i] = B1 * m[i] + (1.0 - B1) * g[i];
        v[i] = B2 * v[i] + (1.0 - B2) * g[i] * g[i];
        p[i] -= LEARNING_RATE * (m[i] / c1) / ((v[i] / c2).sqrt() + 1e-8);
    }
}

struct Transition {
    s: Vec<u32>,
    a: usize,
    r: f32,
    sp: Vec<u32>,
    done: bool,
}

struct Learner {
    net: Net,
    target: Net,
    grad: Net,
    adam: Adam,
    replay: Vec<Transition>,
    next_slot: usize,
    steps: usize,
    updates: usize,
    gamma: f32,
}

impl Learner {
    fn remember(&mut self, t: Transition) {
        if self.replay.len() < REPLAY {
            self.replay.push(t);
        } else {
            self.replay[self.next_slot] = t;
            self.next_slot = (self.next_slot + 1) % REPLAY;
        }
    }

    fn train(&mut self, rng: &mut Rng64) {
        self.steps += 1;
        if self.replay.len() < WARMUP || self.steps % TRAIN_EVERY != 0 {
            return;
        }
        let g = &mut self.grad;
        g.w1.iter_mut().for_each(|x| *x = 0.0);
        g.b1.iter_mut().for_each(|x| *x = 0.0);
        g.w2.iter_mut().for_each(|x| *x = 0.0);
        g.b2.iter_mut().for_each(|x| *x = 0.0);
        // Input rows touched this batch; only they have non-zero gradient,
        // but Adam still decays every moment, so the update is dense.
        let scale = 1.0 / BATCH as f32;
        let mut h = [0.0f32; HIDDEN];
        for _ in 0..BATCH {
            let t = &self.replay[rng.gen_range(0..self.replay.len())];
            let y = if t.done {
                t.r
            } else {
                t.r + self.gamma * self.target.max_q(&t.sp)
            };
            self.net.hidden(&t.s, &mut h);
            let q = self.net.q(&h, t.a);
            // Huber loss: the gradient of the error, clipped to [-1, 1].
            let d = (q - y).clamp(-1.0, 1.0) * scale;
            let a = t.a;
            g.b2[a] += d;
            let mut dh = [0.0f32; HIDDEN];
            for j in 0..HIDDEN {
                g.w2[a * HIDDEN + j] += d * h[j];
                if h[j] > 0.0 {
                    dh[j] = d * self.net.w2[a * HIDDEN + j];
                }
            }
            for (b, d) in g.b1.iter_mut().zip(&dh) {
                *b += d;
            }
            for &i in &t.s {
                let row = &mut g.w1[i as usize * HIDDEN..(i as usize + 1) * HIDDEN];
                for (r, d) in row.iter_mut().zip(&dh) {
                    *r += d;
                }
            }
        }
        self.adam.t += 1;
        let c1 = 1.0 - 0.9f32.powi(self.adam.t);
        let c2 = 1.0 - 0.999f32.powi(self.adam.t);
        let (n, m, v) = (&mut self.net, &mut self.adam.m, &mut self.adam.v);
        adam_step(&mut n.w1, &g.w1, &mut m.w1, &mut v.w1, c1, c2);
        adam_step(&mut n.b1, &g.b1, &mut m.b1, &mut v.b1, c1, c2);
        adam_step(&mut n.w2, &g.w2, &mut m.w2, &mut v.w2, c1, c2);
        adam_step(&mut n.b2, &g.b2, &mut m.b2, &mut v.b2, c1, c2);
        self.updates += 1;
        if self.updates % TARGET_SYNC == 0 {
            self.target.clone_from(&self.net);
        }
    }
}

impl Method for Dqn {
    fn name(&self) -> &'static str {
        "dqn"
    }

    fn run(&self, domain: &Domain, seed: u64) -> Result<MethodResult, MethodError> {
        let (goal, actions) = prepare(domain)?;
        let c = &self.config;
        let mut env = Simulator::new(domain, seed);
        let mut init_rng = rng_for(seed, stream::LEARNER);
        let net = Net::new(domain.num_vars(), actions.len(), &mut init_rng);
        let learner = std::cell::RefCell::new(Learner {
            target: net.clone(),
            grad: zeros_like(&net),
            adam: Adam {
                m: zeros_like(&net),
                v: zeros_like(&net),
                t: 0,
            },
            net,
            replay: Vec::new(),
            next_slot: 0,
            steps: 0,
            updates: 0,
            gamma: c.gamma as f32,
        });
        let rng = std::cell::RefCell::new(rng_for(seed, stream::AGENT));
        let mut window = Window::new(20);
        let mut n_train = 0;
        let decay = c.dqn_decay_episodes.max(1) as f64;
        for ep in 0..c.train_episodes {
            let eps = EPS_START - (EPS_START - EPS_END) * (ep as f64 / decay).min(1.0);
            let t = Instant::now();
            let n_actions = actions.len();
            let (ok, len, policy_s) = episode(
                &mut env,
                &goal,
                c.max_steps,
                |s| {
                    let mut r = rng.borrow_mut();
                    if r.gen::<f64>() < eps {
                        r.gen_range(0..n_actions)
                    } else {
                        learner.borrow().net.greedy(&ones(s))
                    }
                },
                |s, a, r, sp, done| {
                    let mut l = learner.borrow_mut();
                    l.remember(Transition {
                        s: ones(s),
                        a,
                        r: r as f32,
                        sp: ones(sp),
                        done,
                    });
                    l.train(&mut rng.borrow_mut());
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
