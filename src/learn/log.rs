//! Interaction logs: the JSON-lines format `run --log FILE.jsonl` appends
//! and `hpdc learn --from FILE.jsonl` reads (docs/checkpoint.md, "The
//! interaction log").
//!
//! What it is for: one line per executed step — episode, step, phase,
//! skill, the state before and the state after (names of the true
//! variables), whether the agent judged it a success, and the
//! environment's `info` — the same from the built-in simulator and from an
//! external environment, since both are observed through the one hook
//! (`sim::observe`). A line per learned-from training episode says which
//! steps skill learning was given, so skills can be learned offline too.
//! [`Logger`] turns observed exchanges into lines; [`Reader`] turns lines
//! back into what a condition model and skill learning take.
//!
//! What it must never do: touch a file (the command line owns the file:
//! opening, appending, truncating on resume), or guess: a line that does
//! not fit the domain is an error naming what is wrong, never skipped.

use crate::ir::{Bits, Cube, Domain, SkillId, SkillKind, State};
use crate::library::{SkillLibrary, SkillRef};
use crate::plan::{step_succeeded, SuccessRule};
use crate::sim::observe::{Event, Request};
use serde::{Deserialize, Serialize};
use serde_json::value::RawValue;
use std::collections::HashMap;

/// Which part of a run a step belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// A training episode on a curriculum goal.
    Train,
    /// A designed experiment (`--experiments`): observed, never a
    /// trajectory.
    Experiment,
    /// The test episode.
    Test,
}

/// Which world an exchange was with: the one training acts in, or the
/// built-in laboratory simulator of designed experiments.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channel {
    World,
    Laboratory,
}

#[derive(Serialize)]
struct StepOut<'a> {
    kind: &'static str,
    episode: u64,
    step: u64,
    phase: Phase,
    skill: &'a str,
    before: Vec<&'a str>,
    after: Vec<&'a str>,
    success: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    info: Option<&'a RawValue>,
}

#[derive(Serialize, Deserialize)]
struct Learned<S> {
    start: Vec<S>,
    steps: Vec<S>,
}

#[derive(Serialize)]
struct EpisodeOut<'a> {
    kind: &'static str,
    episode: u64,
    training_episode: usize,
    goal: Vec<String>,
    learned: Option<Learned<&'a str>>,
}

/// Turns the exchanges of a run into log lines.
pub struct Logger {
    vars: Vec<String>,
    skills: Vec<String>,
    /// Per skill, a primitive's effect (the agent's success judgement).
    effects: Vec<Option<Cube>>,
    rule: SuccessRule,
    /// World resets so far (the log's episode numbers are the world's
    /// episodes, as the protocol's `reset` numbers them, from 0).
    resets: u64,
    step: u64,
    phase: Phase,
    after_reset: bool,
}

fn names<'a>(vars: &'a [String], s: &State) -> Vec<&'a str> {
    s.ones_iter().map(|i| vars[i].as_str()).collect()
}

impl Logger {
    pub fn new(domain: &Domain, rule: SuccessRule) -> Logger {
        let library = SkillLibrary::from_domain(domain);
        let effects = domain
            .skills
            .iter()
            .enumerate()
            .map(|(k, s)| {
                matches!(s.kind, SkillKind::Primitive(_))
                    .then(|| library.effect(SkillRef::Primitive(k)).clone())
            })
            .collect();
        Logger {
            vars: domain.vars.clone(),
            skills: domain.skills.iter().map(|s| s.name.clone()).collect(),
            effects,
            rule,
            resets: 0,
            step: 0,
            phase: Phase::Train,
            after_reset: false,
        }
    }

    /// The line for `event` on `channel`, if it is an executed step. Every
    /// event must be shown, in order (episode and step numbers and the
    /// phase follow from them).
    pub fn event(&mut self, channel: Channel, event: &Event<'_>) -> Option<String> {
        match (channel, event.request) {
            (Channel::World, Request::Reset) => {
                self.resets += 1;
                self.step = 0;
                self.after_reset = true;
                if self.phase == Phase::Experiment {
                    self.phase = Phase::Train;
                }
                None
            }
            // A random start follows its reset; any other `set_state` of
            // the world is a designed experiment's (an external world is
            // its own laboratory), until the next episode.
            (Channel::World, Request::SetState(_)) => {
                if !self.after_reset && self.phase == Phase::Train {
                    self.phase = Phase::Experiment;
                }
                self.after_reset = false;
                None
            }
            (Channel::Laboratory, Request::Reset | Request::SetState(_)) => None,
            (_, Request::Step(k)) => {
                self.after_reset = false;
                self.step += 1;
                let phase = match channel {
                    Channel::Laboratory => Phase::Experiment,
                    Channel::World => self.phase,
                };
                let success = self.effects[k]
                    .as_ref()
                    .is_some_and(|e| step_succeeded(e, event.before, event.after, self.rule));
                let info = event.info.and_then(|i| serde_json::from_str(i).ok());
                let line = StepOut {
                    kind: "step",
                    episode: self.resets.saturating_sub(1),
                    step: self.step,
                    phase,
                    skill: &self.skills[k],
                    before: names(&self.vars, event.before),
                    after: names(&self.vars, event.after),
                    success,
                    info,
                };
                Some(serde_json::to_string(&line).ok()? + "\n")
            }
        }
    }

    /// The test episode comes next.
    pub fn test_begins(&mut self) {
        self.phase = Phase::Test;
    }

    /// The line for a finished training episode: its goal, and the steps
    /// skill learning was given, if it was learned from.
    pub fn episode(
        &self,
        training_episode: usize,
        goal: &Cube,
        learned: Option<(&State, &[SkillId])>,
    ) -> String {
        let goal = goal
            .literals()
            .map(|(v, b)| {
                if b {
                    self.vars[v].clone()
                } else {
                    format!("!{}", self.vars[v])
                }
            })
            .collect();
        let learned = learned.map(|(start, steps)| Learned {
            start: names(&self.vars, start),
            steps: steps.iter().map(|&k| self.skills[k].as_str()).collect(),
        });
        let line = EpisodeOut {
            kind: "episode",
            episode: self.resets.saturating_sub(1),
            training_episode,
            goal,
            learned,
        };
        serde_json::to_string(&line).unwrap_or_default() + "\n"
    }
}

/// A log line as read.
#[derive(Debug, Clone, PartialEq)]
pub enum Entry {
    /// An executed step: what a condition model observes.
    Step {
        skill: SkillId,
        before: State,
        success: bool,
    },
    /// A training episode that was learned from: `steps` from `start`
    /// achieved `goal`.
    Learned {
        goal: Cube,
        start: State,
        steps: Vec<SkillId>,
    },
    /// A training episode that was not learned from.
    Episode,
}

#[derive(Deserialize)]
struct LineIn {
    kind: String,
    skill: Option<String>,
    before: Option<Vec<String>>,
    success: Option<bool>,
    goal: Option<Vec<String>>,
    learned: Option<Learned<String>>,
}

/// Reads log lines against a domain.
pub struct Reader {
    n: usize,
    vars: HashMap<String, usize>,
    primitives: HashMap<String, SkillId>,
}

impl Reader {
    pub fn new(domain: &Domain) -> Reader {
        Reader {
            n: domain.num_vars(),
            vars: domain
                .vars
                .iter()
                .enumerate()
                .map(|(i, v)| (v.clone(), i))
                .collect(),
            primitives: domain
                .skills
                .iter()
                .enumerate()
                .filter(|(_, s)| matches!(s.kind, SkillKind::Primitive(_)))
                .map(|(k, s)| (s.name.clone(), k))
                .collect(),
        }
    }

    fn state(&self, names: &[String], field: &str) -> Result<State, String> {
        let mut s = Bits::zeros(self.n);
        for v in names {
            match self.vars.get(v) {
                Some(&i) => s.set(i, true),
                None => {
                    return Err(format!(
                        "`{field}` names `{v}`, not a variable of the domain"
                    ))
                }
            }
        }
        Ok(s)
    }

    fn skill(&self, name: &str) -> Result<SkillId, String> {
        self.primitives
            .get(name)
            .copied()
            .ok_or_else(|| format!("`{name}` is not a primitive skill of the domain"))
    }

    /// One line (without its line break); `Ok(None)` for a blank line.
    pub fn line(&self, text: &str) -> Result<Option<Entry>, String> {
        if text.trim().is_empty() {
            return Ok(None);
        }
        let l: LineIn = serde_json::from_str(text).map_err(|e| format!("not a log line: {e}"))?;
        let missing = |f: &str| format!("a `{}` line needs `{f}`", l.kind);
        match l.kind.as_str() {
            "step" => {
                let skill = self.skill(l.skill.as_deref().ok_or_else(|| missing("skill"))?)?;
                let before = self.state(
                    l.before.as_deref().ok_or_else(|| missing("before"))?,
                    "before",
                )?;
                let success = l.success.ok_or_else(|| missing("success"))?;
                Ok(Some(Entry::Step {
                    skill,
                    before,
                    success,
                }))
            }
            "episode" => {
                let Some(learned) = l.learned else {
                    return Ok(Some(Entry::Episode));
                };
                let mut lits = Vec::new();
                for lit in l.goal.as_deref().ok_or_else(|| missing("goal"))? {
                    let (name, value) = match lit.strip_prefix('!') {
                        Some(rest) => (rest, false),
                        None => (lit.as_str(), true),
                    };
                    let Some(&v) = self.vars.get(name) else {
                        return Err(format!(
                            "`goal` names `{name}`, not a variable of the domain"
                        ));
                    };
                    lits.push((v, value));
                }
                let goal = Cube::from_literals(self.n, lits);
                let start = self.state(&learned.start, "learned.start")?;
                let steps = learned
                    .steps
                    .iter()
                    .map(|k| self.skill(k))
                    .collect::<Result<_, _>>()?;
                Ok(Some(Entry::Learned { goal, start, steps }))
            }
            other => Err(format!(
                "unknown line kind `{other}` (a log has `step` and `episode` lines)"
            )),
        }
    }
}
