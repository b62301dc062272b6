//! The environment the agent acts in: the paper's transition `T = g ∘ f`.
//!
//! What it is for: executing primitive skills. `f` applies the skill's
//! effect where its true precondition holds (and the skill's `fail` draw
//! does not fire), and leaves the state unchanged otherwise; `g` then flips,
//! with the domain's `noise` probability, one uniformly random variable that
//! is not part of the executed skill's effect.
//!
//! What it must never do: tell the agent anything but the new state (the
//! agent judges success by comparing states, as in the paper), draw from
//! any randomness but its own seeded generator, or execute a composite.

use crate::ir::{CubeWords, Domain, EffectWords, SkillId, SkillKind, State};
use crate::math;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::fmt;
use std::sync::Arc;

pub mod observe;

/// The portable, seeded generator every random choice in hpdc uses.
pub type Rng64 = ChaCha8Rng;

/// A generator for `seed` and a named stream, so that independent consumers
/// (simulator, planner, learner) do not perturb each other's draws.
pub fn rng_for(seed: u64, stream: u64) -> Rng64 {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(stream);
    r
}

/// Streams of [`rng_for`], one per consumer.
pub mod stream {
    pub const SIMULATOR: u64 = 1;
    pub const AGENT: u64 = 2;
    pub const LEARNER: u64 = 3;
    pub const BASELINE: u64 = 4;
    pub const GENERATOR: u64 = 5;
    /// Random start states (`--random-start`).
    pub const START: u64 = 6;
    /// The states of designed experiments (`--experiments`), and the
    /// noise of the simulator they run in.
    pub const EXPERIMENT: u64 = 7;
    pub const LABORATORY: u64 = 8;
}

/// Why a step could not be simulated at all.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SimError {
    /// The skill's precondition is `?`: nothing knows when it succeeds.
    UnknownPrecondition {
        skill: String,
    },
    /// Only primitive skills can be executed.
    NotPrimitive {
        skill: String,
    },
    NoSuchSkill {
        id: SkillId,
    },
    /// `set_state` was asked of an environment that cannot be put in a
    /// state (an external one without the `set_state` capability).
    CannotSetState,
    /// An external environment failed (`crate::env`): it names the
    /// environment and the exchange.
    Environment(Box<crate::env::EnvError>),
    /// The run's observer stopped it between two exchanges
    /// ([`observe::Observed`]): Ctrl-C, or a checkpoint that could not be
    /// written. Whoever stopped it knows why and says so.
    Stopped,
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::UnknownPrecondition { skill } => write!(
                f,
                "skill `{skill}` has `pre ?`: the simulator has no truth for when it succeeds; \
                 write its precondition (or `pre none`) to simulate it"
            ),
            SimError::NotPrimitive { skill } => {
                write!(
                    f,
                    "skill `{skill}` is composite and cannot be executed directly"
                )
            }
            SimError::NoSuchSkill { id } => write!(f, "no skill with id {id}"),
            SimError::CannotSetState => {
                write!(f, "the environment cannot be put in a given state")
            }
            SimError::Environment(e) => write!(f, "{e}"),
            SimError::Stopped => write!(f, "the run was stopped"),
        }
    }
}

impl std::error::Error for SimError {}

/// Something the agent can act in. The simulator is one; an external
/// environment over the protocol (`crate::env`: a robot bridge, another
/// simulator) is another. Every call that talks to the world may fail.
pub trait Environment {
    fn num_vars(&self) -> usize;
    /// Start a new episode; returns the observed start state.
    fn reset(&mut self) -> Result<State, SimError>;
    /// Execute primitive skill `skill`; returns the observed new state.
    fn step(&mut self, skill: SkillId) -> Result<State, SimError>;
    /// [`Environment::step`] into `after` (left as it was on an error): the
    /// episode loop keeps two states and swaps them, so an environment
    /// that holds its state can copy it into the buffer instead of
    /// allocating a new one per step (12.5 KB at 100,000 variables).
    fn step_into(&mut self, skill: SkillId, after: &mut State) -> Result<(), SimError> {
        *after = self.step(skill)?;
        Ok(())
    }
    /// The current state.
    fn state(&self) -> &State;
    /// Whether [`Environment::set_state`] works (the protocol's
    /// `set_state` capability); options that need it ask first.
    fn can_set_state(&self) -> bool {
        false
    }
    /// Put the world in state `s`; returns the observed state.
    fn set_state(&mut self, _s: &State) -> Result<State, SimError> {
        Err(SimError::CannotSetState)
    }
    /// The `info` of the last reply, as written (JSON text): what an
    /// external environment chose to say about it. The built-in simulator
    /// says nothing.
    fn info(&self) -> Option<&str> {
        None
    }
}

/// The domain's own simulator. `Clone` gives an independent copy (same
/// state, same generator position): search-based baselines use a clone, or
/// [`Simulator::with_rng`], as their model of the true dynamics.
#[derive(Clone)]
pub struct Simulator<'d> {
    domain: &'d Domain,
    state: State,
    rng: Rng64,
    /// Per domain skill, what a step of it reads and writes, as words.
    /// Shared by clones (search models clone the simulator often).
    compiled: Arc<[Compiled]>,
    /// `--choice keyed`: FNV-1a of each variable's name, by which the
    /// noise flip chooses its variable ([`Simulator::keyed_noise`]);
    /// `None`: the variable at a drawn index (the reference).
    keyed: Option<Arc<[u64]>>,
}

/// A primitive's true precondition and effect restricted to the words they
/// touch, so a step costs what the skill touches rather than what the
/// state holds (at 10,000 variables a dense pass is 157 words, a skill's
/// literals usually one or two). Built once per simulator; the dense IR
/// stays the truth and decides every error.
#[derive(Debug, Clone, Default)]
struct Compiled {
    /// A primitive with a `Known` precondition: one that can be simulated
    /// (the others go to the dense IR, which decides the error).
    runs: bool,
    /// Its `fail` probability (read here so that a step need not read the
    /// domain's skill: one cache miss fewer per step at 100,000 skills).
    fail: f64,
    /// The cubes of a `Known` precondition (empty for a composite or `?`),
    /// the first inline (the `all` semantics has one).
    pre: smallvec::SmallVec<[CubeWords; 1]>,
    /// The effect's nonzero words.
    effect: EffectWords,
    /// How many variables the effect touches.
    touched: usize,
}

fn compile(domain: &Domain) -> Arc<[Compiled]> {
    domain
        .skills
        .iter()
        .map(|s| match &s.kind {
            SkillKind::Primitive(p) => {
                let pre = match &p.pre {
                    crate::ir::Precondition::Known(c) => {
                        c.cubes.iter().map(CubeWords::of).collect()
                    }
                    crate::ir::Precondition::Unknown => smallvec::SmallVec::new(),
                };
                let effect = EffectWords::of(&p.effect);
                let touched = effect.touched();
                Compiled {
                    runs: matches!(p.pre, crate::ir::Precondition::Known(_)),
                    fail: p.fail,
                    pre,
                    effect,
                    touched,
                }
            }
            SkillKind::Composite(_) => Compiled::default(),
        })
        .collect()
}

impl<'d> Simulator<'d> {
    pub fn new(domain: &'d Domain, seed: u64) -> Simulator<'d> {
        Simulator::with_rng(domain, rng_for(seed, stream::SIMULATOR))
    }

    /// Check up front that every primitive can be simulated, so a run fails
    /// before its first episode rather than in the middle of one.
    pub fn validate(domain: &Domain) -> Result<(), SimError> {
        for s in &domain.skills {
            if let SkillKind::Primitive(p) = &s.kind {
                if matches!(p.pre, crate::ir::Precondition::Unknown) {
                    return Err(SimError::UnknownPrecondition {
                        skill: s.name.clone(),
                    });
                }
            }
        }
        Ok(())
    }

    /// A simulator drawing from `rng` instead of the seed's simulator
    /// stream (a search model must not consume the acting world's draws).
    pub fn with_rng(domain: &'d Domain, rng: Rng64) -> Simulator<'d> {
        Simulator {
            domain,
            state: domain.start.clone(),
            rng,
            compiled: compile(domain),
            keyed: None,
        }
    }

    /// `--choice keyed`: the noise flip takes, among the variables outside
    /// the executed effect, the one whose name scores lowest under one
    /// draw (`ir::hash::mix`), instead of the one at a drawn index, so an
    /// added variable changes no flip it does not win itself, and every
    /// flip takes one draw whatever the number of variables. Costs a pass
    /// over the variables per flip.
    pub fn keyed_noise(mut self, on: bool) -> Simulator<'d> {
        self.keyed = on.then(|| {
            self.domain
                .vars
                .iter()
                .map(|v| crate::ir::hash::fnv1a64(v.as_bytes()))
                .collect()
        });
        self
    }

    pub fn domain(&self) -> &'d Domain {
        self.domain
    }

    /// Put the world in state `s` (a search model jumps between tree nodes).
    pub fn set_state(&mut self, s: &State) {
        self.state.clone_from(s);
    }

    /// [`Environment::step`] without copying the new state out: the hot
    /// loop of rollouts and training.
    pub fn step_in_place(&mut self, skill: SkillId) -> Result<&State, SimError> {
        self.advance(skill)?;
        Ok(&self.state)
    }

    /// Why `skill` cannot be simulated: the dense IR's answer.
    fn cannot_run(&self, skill: SkillId) -> SimError {
        let Some(s) = self.domain.skills.get(skill) else {
            return SimError::NoSuchSkill { id: skill };
        };
        match &s.kind {
            SkillKind::Composite(_) => SimError::NotPrimitive {
                skill: s.name.clone(),
            },
            SkillKind::Primitive(_) => SimError::UnknownPrecondition {
                skill: s.name.clone(),
            },
        }
    }

    fn advance(&mut self, skill: SkillId) -> Result<(), SimError> {
        let c = match self.compiled.get(skill) {
            Some(c) if c.runs => c,
            _ => return Err(self.cannot_run(skill)),
        };
        let holds = c.pre.iter().any(|k| k.holds(&self.state));
        // f: the effect applies where the condition holds, unless the
        // skill's own failure draw fires. Draw only when `fail > 0` so a
        // domain without `fail` uses the same random stream as the reference.
        let failed = c.fail > 0.0 && self.rng.gen::<f64>() < c.fail;
        if holds && !failed {
            c.effect.apply(&mut self.state);
        }
        // g: one uniformly random variable outside the effect flips.
        let noise = self.domain.noise;
        if noise > 0.0 && self.rng.gen::<f64>() < noise {
            let n = self.domain.num_vars();
            let candidates = n - c.touched;
            if let Some(keys) = &self.keyed {
                let draw: u64 = self.rng.gen();
                let touched = |v: usize| {
                    c.effect
                        .words()
                        .iter()
                        .any(|&(i, set, clear)| i == v / 64 && ((set | clear) >> (v % 64)) & 1 == 1)
                };
                let pick = (0..n)
                    .filter(|&v| !touched(v))
                    .min_by_key(|&v| (crate::ir::hash::mix(draw, keys[v]), v));
                if let Some(v) = pick {
                    self.state.toggle(v);
                }
            } else if candidates > 0 {
                let k = self.rng.gen_range(0..candidates);
                // The k-th variable not in the effect; effects are tiny, so
                // skipping over them is cheaper than building a list.
                let mut idx = k;
                'skip: for &(i, set, clear) in c.effect.words() {
                    let mut w = set | clear;
                    while w != 0 {
                        let t = i * 64 + w.trailing_zeros() as usize;
                        w &= w - 1;
                        if t <= idx {
                            idx += 1;
                        } else {
                            break 'skip;
                        }
                    }
                }
                self.state.toggle(idx);
            }
        }
        Ok(())
    }
}

/// A Poisson(`lambda`) draw (Knuth's product of uniforms; λ is small).
fn poisson(lambda: f64, rng: &mut Rng64) -> usize {
    let limit = math::exp(-lambda);
    let mut k = 0;
    let mut p: f64 = rng.gen();
    while p > limit && k < 10_000 {
        k += 1;
        p *= rng.gen::<f64>();
    }
    k
}

impl Environment for Simulator<'_> {
    fn num_vars(&self) -> usize {
        self.domain.num_vars()
    }

    fn reset(&mut self) -> Result<State, SimError> {
        self.state = self.domain.start.clone();
        Ok(self.state.clone())
    }

    fn step(&mut self, skill: SkillId) -> Result<State, SimError> {
        self.advance(skill)?;
        Ok(self.state.clone())
    }

    fn step_into(&mut self, skill: SkillId, after: &mut State) -> Result<(), SimError> {
        self.advance(skill)?;
        after.clone_from(&self.state);
        Ok(())
    }

    fn state(&self) -> &State {
        &self.state
    }

    fn can_set_state(&self) -> bool {
        true
    }

    fn set_state(&mut self, s: &State) -> Result<State, SimError> {
        Simulator::set_state(self, s);
        Ok(self.state.clone())
    }
}

/// Training episodes from random starts (the reference's optional random
/// start, `--random-start`): every reset of the world it wraps is followed
/// by Poisson(λ) distinct, uniformly drawn variables set true on top of the
/// observed start, and the world is put in that state.
///
/// The draws are the agent's (its own `stream::START`), not the world's, so
/// the simulator's noise draws are the same with or without it, and the
/// same random starts are imposed on an external environment (through its
/// `set_state`) as on the built-in simulator.
pub struct RandomStart<'w> {
    world: &'w mut dyn Environment,
    lambda: f64,
    rng: Rng64,
}

impl<'w> RandomStart<'w> {
    pub fn new(world: &'w mut dyn Environment, lambda: f64, seed: u64) -> RandomStart<'w> {
        RandomStart {
            world,
            lambda,
            rng: rng_for(seed, stream::START),
        }
    }
}

impl Environment for RandomStart<'_> {
    fn num_vars(&self) -> usize {
        self.world.num_vars()
    }

    fn reset(&mut self) -> Result<State, SimError> {
        let mut start = self.world.reset()?;
        let n = self.world.num_vars();
        let k = poisson(self.lambda, &mut self.rng).min(n);
        if k == 0 {
            return Ok(start);
        }
        // k distinct variables: a partial Fisher-Yates shuffle.
        let mut vars: Vec<usize> = (0..n).collect();
        for i in 0..k {
            let j = self.rng.gen_range(i..n);
            vars.swap(i, j);
            start.set(vars[i], true);
        }
        self.world.set_state(&start)
    }

    fn step(&mut self, skill: SkillId) -> Result<State, SimError> {
        self.world.step(skill)
    }

    fn step_into(&mut self, skill: SkillId, after: &mut State) -> Result<(), SimError> {
        self.world.step_into(skill, after)
    }

    fn state(&self) -> &State {
        self.world.state()
    }

    fn can_set_state(&self) -> bool {
        self.world.can_set_state()
    }

    fn set_state(&mut self, s: &State) -> Result<State, SimError> {
        self.world.set_state(s)
    }

    fn info(&self) -> Option<&str> {
        self.world.info()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ir::{Bits, Condition, Cube, Effect, Precondition, Primitive, Skill};

    fn two_var_domain(noise: f64, fail: f64) -> Domain {
        let n = 3;
        Domain {
            name: "t".into(),
            vars: vec!["a".into(), "b".into(), "c".into()],
            skills: vec![
                Skill {
                    name: "make_a".into(),
                    kind: SkillKind::Primitive(Primitive {
                        pre: Precondition::Known(Condition::always(n)),
                        effect: Effect::from_literals(n, [(0, true)]),
                        fail,
                        belief: None,
                    }),
                },
                Skill {
                    name: "make_b".into(),
                    kind: SkillKind::Primitive(Primitive {
                        pre: Precondition::Known(Condition::from_cube(Cube::from_literals(
                            n,
                            [(0, true)],
                        ))),
                        effect: Effect::from_literals(n, [(1, true)]),
                        fail: 0.0,
                        belief: None,
                    }),
                },
            ],
            noise,
            start: Bits::zeros(n),
            curriculum: vec![],
            goal: None,
        }
    }

    #[test]
    fn effect_applies_only_where_condition_holds() {
        let d = two_var_domain(0.0, 0.0);
        let mut sim = Simulator::new(&d, 0);
        sim.reset().unwrap();
        let s = sim.step(1).unwrap();
        assert!(!s.get(1), "make_b must fail without a");
        let s = sim.step(0).unwrap();
        assert!(s.get(0));
        let s = sim.step(1).unwrap();
        assert!(s.get(1));
    }

    #[test]
    fn keyed_noise_flips_by_name_whatever_variables_are_added() {
        // The same domain with a variable `z` added first: every index
        // moves, the flipped variable's name does not (unless it is `z`).
        let d = two_var_domain(0.5, 0.0);
        let mut e = two_var_domain(0.5, 0.0);
        e.vars.insert(0, "z".into());
        let n = e.vars.len();
        for s in e.skills.iter_mut() {
            if let SkillKind::Primitive(p) = &mut s.kind {
                let k = if s.name == "make_a" { 1 } else { 2 };
                p.effect = Effect::from_literals(n, [(k, true)]);
                p.pre = Precondition::Known(Condition::always(n));
            }
        }
        e.start = Bits::zeros(n);
        let flipped = |d: &Domain, keyed: bool| -> Vec<String> {
            let mut sim = Simulator::new(d, 3).keyed_noise(keyed);
            (0..300)
                .map(|_| {
                    sim.reset().unwrap();
                    let s = sim.step(0).unwrap();
                    (0..d.vars.len())
                        .filter(|&v| s.get(v) && d.vars[v] != "a")
                        .map(|v| d.vars[v].clone())
                        .collect::<Vec<_>>()
                        .join(",")
                })
                .collect()
        };
        let (a, b) = (flipped(&d, true), flipped(&e, true));
        assert!(
            a.iter().any(|x| x == "b") && a.iter().any(|x| x == "c"),
            "{a:?}"
        );
        let moved = a
            .iter()
            .zip(&b)
            .filter(|(x, y)| x != y && y.as_str() != "z")
            .count();
        assert_eq!(moved, 0, "{a:?}\n{b:?}");
        let (a, b) = (flipped(&d, false), flipped(&e, false));
        let moved = a
            .iter()
            .zip(&b)
            .filter(|(x, y)| x != y && y.as_str() != "z")
            .count();
        assert!(moved > 10, "indexed flips shift: {moved}");
    }

    #[test]
    fn noise_never_flips_the_executed_effect_and_has_its_frequency() {
        let d = two_var_domain(0.5, 0.0);
        let mut sim = Simulator::new(&d, 7);
        let mut flips = 0;
        let trials = 20_000;
        for _ in 0..trials {
            sim.reset().unwrap();
            let s = sim.step(0).unwrap();
            assert!(s.get(0), "the executed skill's own variable never flips");
            if s.get(1) || s.get(2) {
                flips += 1;
            }
        }
        let rate = flips as f64 / trials as f64;
        assert!((rate - 0.5).abs() < 0.02, "noise rate {rate}");
    }

    #[test]
    fn fail_probability_is_respected_and_runs_are_deterministic() {
        let d = two_var_domain(0.0, 0.3);
        let run = |seed| {
            let mut sim = Simulator::new(&d, seed);
            (0..10_000)
                .filter(|_| {
                    sim.reset().unwrap();
                    !sim.step(0).unwrap().get(0)
                })
                .count()
        };
        let fails = run(3);
        assert_eq!(fails, run(3));
        let rate = fails as f64 / 10_000.0;
        assert!((rate - 0.3).abs() < 0.02, "fail rate {rate}");
    }

    #[test]
    fn random_start_sets_about_lambda_variables_deterministically() {
        let d = two_var_domain(0.0, 0.0);
        let mut sa = Simulator::new(&d, 7);
        let mut a = RandomStart::new(&mut sa, 1.0, 7);
        let mut sb = Simulator::new(&d, 7);
        let mut b = RandomStart::new(&mut sb, 1.0, 7);
        let mut total = 0usize;
        let mut distinct = std::collections::BTreeSet::new();
        for _ in 0..2000 {
            let s = a.reset().unwrap();
            assert_eq!(s, b.reset().unwrap(), "same seed, same starts");
            assert_eq!(&s, a.state(), "the world is put in the start drawn");
            total += s.count();
            distinct.insert(s);
        }
        // Poisson(1) capped at 3 variables: mean just under 1.
        let mean = total as f64 / 2000.0;
        assert!((0.8..1.05).contains(&mean), "mean {mean}");
        assert!(distinct.len() >= 6, "{} distinct starts", distinct.len());
        // Unwrapped, the domain's start again.
        assert_eq!(sa.reset().unwrap(), d.start);
    }
}
