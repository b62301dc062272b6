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
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::fmt;
use std::sync::Arc;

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
        }
    }
}

impl std::error::Error for SimError {}

/// Something the agent can act in. The simulator is one; a robot bridge or
/// a recorded log could be others.
pub trait Environment {
    fn num_vars(&self) -> usize;
    /// Start a new episode; returns the start state.
    fn reset(&mut self) -> State;
    /// Execute primitive skill `skill`; returns the observed new state.
    fn step(&mut self, skill: SkillId) -> Result<State, SimError>;
    /// The current state.
    fn state(&self) -> &State;
}

/// The domain's own simulator. `Clone` gives an independent copy (same
/// state, same generator position): search-based baselines use a clone, or
/// [`Simulator::with_rng`], as their model of the true dynamics.
#[derive(Clone)]
pub struct Simulator<'d> {
    domain: &'d Domain,
    state: State,
    rng: Rng64,
    /// When set, [`Environment::reset`] also sets Poisson(λ) distinct,
    /// uniformly drawn variables true (the reference's optional random
    /// start), from their own stream so noise draws stay as without it.
    random_start: Option<(f64, Rng64)>,
    /// Per domain skill, what a step of it reads and writes, as words.
    /// Shared by clones (search models clone the simulator often).
    compiled: Arc<[Compiled]>,
}

/// A primitive's true precondition and effect restricted to the words they
/// touch, so a step costs what the skill touches rather than what the
/// state holds (at 10,000 variables a dense pass is 157 words, a skill's
/// literals usually one or two). Built once per simulator; the dense IR
/// stays the truth and decides every error.
#[derive(Debug, Clone, Default)]
struct Compiled {
    /// The cubes of a `Known` precondition (empty for a composite or `?`).
    pre: Vec<CubeWords>,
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
                    crate::ir::Precondition::Unknown => Vec::new(),
                };
                let effect = EffectWords::of(&p.effect);
                let touched = effect.touched();
                Compiled {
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

    /// Start episodes from random states (Poisson(`lambda`) variables set
    /// on top of the domain's start), or, with `None`, from the domain's
    /// start. The draws come from `seed`'s own start stream.
    pub fn set_random_start(&mut self, lambda: Option<f64>, seed: u64) {
        self.random_start = lambda.map(|l| (l, rng_for(seed, stream::START)));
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
            random_start: None,
            compiled: compile(domain),
        }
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

    fn advance(&mut self, skill: SkillId) -> Result<(), SimError> {
        let s = self
            .domain
            .skills
            .get(skill)
            .ok_or(SimError::NoSuchSkill { id: skill })?;
        let p = match &s.kind {
            SkillKind::Primitive(p) => p,
            SkillKind::Composite(_) => {
                return Err(SimError::NotPrimitive {
                    skill: s.name.clone(),
                })
            }
        };
        if matches!(p.pre, crate::ir::Precondition::Unknown) {
            return Err(SimError::UnknownPrecondition {
                skill: s.name.clone(),
            });
        }
        let c = &self.compiled[skill];
        let holds = c.pre.iter().any(|k| k.holds(&self.state));
        // f: the effect applies where the condition holds, unless the
        // skill's own failure draw fires. Draw only when `fail > 0` so a
        // domain without `fail` uses the same random stream as the reference.
        let failed = p.fail > 0.0 && self.rng.gen::<f64>() < p.fail;
        if holds && !failed {
            c.effect.apply(&mut self.state);
        }
        // g: one uniformly random variable outside the effect flips.
        let noise = self.domain.noise;
        if noise > 0.0 && self.rng.gen::<f64>() < noise {
            let n = self.domain.num_vars();
            let candidates = n - c.touched;
            if candidates > 0 {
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
    let limit = (-lambda).exp();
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

    fn reset(&mut self) -> State {
        self.state = self.domain.start.clone();
        if let Some((lambda, rng)) = &mut self.random_start {
            let n = self.domain.num_vars();
            let k = poisson(*lambda, rng).min(n);
            // k distinct variables: a partial Fisher-Yates shuffle.
            let mut vars: Vec<usize> = (0..n).collect();
            for i in 0..k {
                let j = rng.gen_range(i..n);
                vars.swap(i, j);
                self.state.set(vars[i], true);
            }
        }
        self.state.clone()
    }

    fn step(&mut self, skill: SkillId) -> Result<State, SimError> {
        self.advance(skill)?;
        Ok(self.state.clone())
    }

    fn state(&self) -> &State {
        &self.state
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
        sim.reset();
        let s = sim.step(1).unwrap();
        assert!(!s.get(1), "make_b must fail without a");
        let s = sim.step(0).unwrap();
        assert!(s.get(0));
        let s = sim.step(1).unwrap();
        assert!(s.get(1));
    }

    #[test]
    fn noise_never_flips_the_executed_effect_and_has_its_frequency() {
        let d = two_var_domain(0.5, 0.0);
        let mut sim = Simulator::new(&d, 7);
        let mut flips = 0;
        let trials = 20_000;
        for _ in 0..trials {
            sim.reset();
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
                    sim.reset();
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
        let mut a = Simulator::new(&d, 7);
        a.set_random_start(Some(1.0), 7);
        let mut b = Simulator::new(&d, 7);
        b.set_random_start(Some(1.0), 7);
        let mut total = 0usize;
        let mut distinct = std::collections::BTreeSet::new();
        for _ in 0..2000 {
            let s = a.reset();
            assert_eq!(s, b.reset(), "same seed, same starts");
            total += s.count();
            distinct.insert(s);
        }
        // Poisson(1) capped at 3 variables: mean just under 1.
        let mean = total as f64 / 2000.0;
        assert!((0.8..1.05).contains(&mean), "mean {mean}");
        assert!(distinct.len() >= 6, "{} distinct starts", distinct.len());
        // Switched off, the domain's start again.
        a.set_random_start(None, 7);
        assert_eq!(a.reset(), d.start);
    }
}
