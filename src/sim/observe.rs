//! The one observer hook on the path between the agent and its world.
//!
//! What it is for: interaction logs (`run --log`) and checkpoints
//! (`run --checkpoint`) both need every exchange with the world — what was
//! asked, the state before, the state observed after, and the reply's
//! `info` where an external environment sent one. [`Observed`] wraps any
//! [`Environment`] (the built-in simulator, a laboratory simulator, an
//! external environment) and hands each exchange to one callback, so the
//! built-in simulator and external environments are observed by the same
//! code and logged in the same format.
//!
//! What it must never do: change what the world answers (it passes every
//! reply through unchanged), or draw randomness. Its callback may stop the
//! run (`Err`), which is how Ctrl-C and a failed checkpoint write end it
//! between two exchanges.

use super::{Environment, SimError};
use crate::ir::{SkillId, State};

/// What the agent asked of the world.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Request<'a> {
    /// `reset`: a new episode.
    Reset,
    /// `step`: execute a primitive.
    Step(SkillId),
    /// `set_state`: put the world in this state.
    SetState(&'a State),
}

/// One exchange: the request, the state the world was in before it (the
/// last state observed; for the first `reset`, the world's state before
/// any request), the observed state after it, and the reply's `info` as
/// written (JSON text; external environments only).
#[derive(Debug, Clone, Copy)]
pub struct Event<'a> {
    pub request: Request<'a>,
    pub before: &'a State,
    pub after: &'a State,
    pub info: Option<&'a str>,
}

/// The callback: `Err` stops the run at this exchange (its reply is not
/// given to the agent).
pub type Observer<'o> = Box<dyn FnMut(&Event<'_>) -> Result<(), SimError> + 'o>;

/// An environment whose every exchange is shown to an observer first.
pub struct Observed<'w, 'o> {
    world: &'w mut dyn Environment,
    observer: Observer<'o>,
    /// The last observed state (what the agent believes the world is in).
    last: State,
}

impl<'w, 'o> Observed<'w, 'o> {
    pub fn new(world: &'w mut dyn Environment, observer: Observer<'o>) -> Observed<'w, 'o> {
        let last = world.state().clone();
        Observed {
            world,
            observer,
            last,
        }
    }

    fn seen(&mut self, request: Request<'_>, after: State) -> Result<State, SimError> {
        let info = self.world.info();
        (self.observer)(&Event {
            request,
            before: &self.last,
            after: &after,
            info,
        })?;
        self.last.clone_from(&after);
        Ok(after)
    }
}

impl Environment for Observed<'_, '_> {
    fn num_vars(&self) -> usize {
        self.world.num_vars()
    }

    fn reset(&mut self) -> Result<State, SimError> {
        let after = self.world.reset()?;
        self.seen(Request::Reset, after)
    }

    fn step(&mut self, skill: SkillId) -> Result<State, SimError> {
        let after = self.world.step(skill)?;
        self.seen(Request::Step(skill), after)
    }

    fn state(&self) -> &State {
        self.world.state()
    }

    fn can_set_state(&self) -> bool {
        self.world.can_set_state()
    }

    fn set_state(&mut self, s: &State) -> Result<State, SimError> {
        let after = self.world.set_state(s)?;
        self.seen(Request::SetState(s), after)
    }

    fn info(&self) -> Option<&str> {
        self.world.info()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ir::{Bits, Condition, Domain, Effect, Precondition, Primitive, Skill, SkillKind};
    use crate::sim::Simulator;

    #[test]
    fn every_exchange_is_seen_with_its_before_and_after_and_passed_through() {
        let n = 2;
        let d = Domain {
            name: "t".into(),
            vars: vec!["a".into(), "b".into()],
            skills: vec![Skill {
                name: "make_a".into(),
                kind: SkillKind::Primitive(Primitive {
                    pre: Precondition::Known(Condition::always(n)),
                    effect: Effect::from_literals(n, [(0, true)]),
                    fail: 0.0,
                    belief: None,
                }),
            }],
            noise: 0.0,
            start: Bits::zeros(n),
            curriculum: vec![],
            goal: None,
        };
        let mut sim = Simulator::new(&d, 0);
        let mut seen = Vec::new();
        {
            let mut obs = Observed::new(
                &mut sim,
                Box::new(|e: &Event<'_>| {
                    let what = match e.request {
                        Request::Reset => "reset".to_string(),
                        Request::Step(k) => format!("step {k}"),
                        Request::SetState(s) => format!("set {}", s.count()),
                    };
                    seen.push((what, e.before.count(), e.after.count()));
                    Ok(())
                }),
            );
            assert_eq!(obs.reset().unwrap().count(), 0);
            assert!(obs.step(0).unwrap().get(0));
            assert_eq!(
                obs.set_state(&Bits::from_indices(n, [1])).unwrap().count(),
                1
            );
        }
        assert_eq!(
            seen,
            vec![
                ("reset".to_string(), 0, 0),
                ("step 0".to_string(), 0, 1),
                ("set 1".to_string(), 1, 1),
            ]
        );
        // An observer that stops the run stops it at that exchange.
        let mut obs = Observed::new(&mut sim, Box::new(|_: &Event<'_>| Err(SimError::Stopped)));
        assert_eq!(obs.reset(), Err(SimError::Stopped));
    }
}
