//! Checkpoints (`run --checkpoint FILE`, `--resume FILE`; the format is
//! documented in docs/checkpoint.md).
//!
//! What it is for: a run stopped at any moment — killed, Ctrl-C, its
//! environment gone — continues from its last finished training episode
//! and ends exactly as the uninterrupted run would have, byte for byte.
//!
//! How: the agent is deterministic given what it observes. Its library,
//! every condition learner's data, the refinement memo, the curriculum
//! position, the counters and the agent's generators are a function of the
//! seed, the settings and the world's replies. So a checkpoint holds what
//! cannot be recomputed — every exchange with the world up to the end of
//! the last finished episode ([`Recorded`], the journal) — and the
//! position reached there ([`Position`]: curriculum goal, its episodes and
//! successes, counters, skills learned, the agent generator's position),
//! and `--resume` rebuilds the state by running the agent against the
//! journal ([`Replay`]) instead of the world, then checks that it reached
//! exactly the recorded position before it goes on in the world. Rebuilding
//! costs the agent's computation again (not the world's: a robot is not
//! moved); the alternative, serialising every learner's internals and the
//! memo's tables, would make every new learner a new format and could
//! drift from what the code computes, which replaying cannot.
//!
//! What it must never do: let a checkpoint of another domain, hpdc version
//! or settings be used ([`Checkpoint::refuse`]), or let a replay that does
//! not match its journal go on silently (every replayed request is
//! compared with the recorded one; a mismatch stops the run).

use crate::ir::{Bits, Domain, SkillId, State};
use crate::learn::curriculum::EpisodeEnd;
use crate::sim::{Environment, SimError};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// The format's name and version (the `format` and `version` fields).
pub const FORMAT: &str = "hpdc-checkpoint";
pub const VERSION: u32 = 1;

/// One exchange with the world, as the journal keeps it. States are
/// `state_bits` strings: one `0`/`1` per variable, in declaration order.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "do", rename_all = "snake_case")]
pub enum Recorded {
    Reset { observed: String },
    Step { skill: String, observed: String },
    SetState { to: String, observed: String },
}

/// Where a run was after a finished training episode.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Position {
    /// Training episodes finished.
    pub episodes: usize,
    /// The curriculum goal the episode was on, and its episodes and
    /// successes so far.
    pub goal: usize,
    pub goal_episodes: usize,
    pub goal_successes: usize,
    /// Designed experiments run.
    pub experiments: usize,
    /// Refinement calls by outcome (not ready, unchanged, refined, removed).
    pub refine_counts: [usize; 4],
    /// Learned skill copies in the library.
    pub composites: usize,
    /// The agent generator's position (ChaCha8 words drawn), as decimal.
    pub agent_draws: String,
}

impl Position {
    pub fn of(end: &EpisodeEnd<'_>) -> Position {
        Position {
            episodes: end.training.episodes,
            goal: end.goal_index,
            goal_episodes: end.report.episodes,
            goal_successes: end.report.successes,
            experiments: end.training.experiments,
            refine_counts: end.training.refine_counts,
            composites: end.library.composites.len(),
            agent_draws: end.rng.get_word_pos().to_string(),
        }
    }
}

/// A checkpoint file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    pub format: String,
    pub version: u32,
    /// The hpdc version that wrote it.
    pub hpdc: String,
    pub domain: String,
    /// [`domain_hash`] of the lowered domain (with its `--skills`).
    pub domain_hash: String,
    /// Every effective setting of the run, by name, in a fixed order.
    pub settings: Vec<(String, String)>,
    pub position: Position,
    /// The length of the `--log` file when the checkpoint was written (a
    /// resumed run cuts what the lost episode appended), and that file
    /// (its canonical path: only that file is ever cut).
    pub log_bytes: Option<u64>,
    #[serde(default)]
    pub log_file: Option<String>,
    /// Exchanges with the world training acts in, in order.
    pub world: Vec<Recorded>,
    /// Exchanges with the built-in laboratory simulator (`--experiments`).
    pub laboratory: Vec<Recorded>,
}

/// Why a checkpoint is refused.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Refusal {
    pub what: String,
    pub help: String,
}

impl Checkpoint {
    /// Parse checkpoint text.
    pub fn parse(text: &str) -> Result<Checkpoint, String> {
        // The header first, so that a future version is named as such
        // rather than as a parse error of its body.
        #[derive(Deserialize)]
        struct Header {
            format: Option<String>,
            version: Option<u32>,
        }
        let h: Header = serde_json::from_str(text).map_err(|e| format!("not a checkpoint: {e}"))?;
        if h.format.as_deref() != Some(FORMAT) {
            return Err(format!("not a checkpoint (its `format` is not `{FORMAT}`)"));
        }
        if h.version != Some(VERSION) {
            return Err(format!(
                "checkpoint format version {} (this hpdc reads version {VERSION})",
                h.version.map_or("?".to_string(), |v| v.to_string())
            ));
        }
        serde_json::from_str(text).map_err(|e| format!("not a checkpoint: {e}"))
    }

    /// The file's text.
    pub fn to_text(&self) -> String {
        serde_json::to_string(self).unwrap_or_default() + "\n"
    }

    /// The file's text with the journals given as their entries' JSON
    /// texts joined by commas (each entry serialised once, when it was
    /// recorded): rewriting the whole journal after every episode then
    /// costs copying it, not serialising it again. `self`'s own journals
    /// must be empty.
    pub fn to_text_with(&self, world: &str, laboratory: &str) -> String {
        let head = serde_json::to_string(self).unwrap_or_default();
        const EMPTY: &str = "\"world\":[],\"laboratory\":[]}";
        let Some(body) = head.strip_suffix(EMPTY) else {
            return head + "\n";
        };
        let mut text = String::with_capacity(head.len() + world.len() + laboratory.len() + 32);
        text.push_str(body);
        text.push_str("\"world\":[");
        text.push_str(world);
        text.push_str("],\"laboratory\":[");
        text.push_str(laboratory);
        text.push_str("]}\n");
        text
    }

    /// Whether this checkpoint may continue a run of `domain` with
    /// `settings` by this hpdc: `Err` says what differs.
    pub fn refuse(&self, domain: &Domain, settings: &[(String, String)]) -> Result<(), Refusal> {
        let ours = env!("CARGO_PKG_VERSION");
        if self.hpdc != ours {
            return Err(Refusal {
                what: format!("it was written by hpdc {}, this is hpdc {ours}", self.hpdc),
                help: "resume with the hpdc that wrote it, or start the run afresh".into(),
            });
        }
        let hash = domain_hash(domain);
        if self.domain_hash != hash || self.domain != domain.name {
            return Err(Refusal {
                what: format!(
                    "it is of another domain (`{}`, hash {}; this is `{}`, hash {hash})",
                    self.domain, self.domain_hash, domain.name
                ),
                help: "the file (or a `--skills` library) changed since the checkpoint was \
                       written; start the run afresh"
                    .into(),
            });
        }
        let theirs: std::collections::BTreeMap<&str, &str> = self
            .settings
            .iter()
            .map(|(k, v)| (k.as_str(), v.as_str()))
            .collect();
        let mut differ = Vec::new();
        for (k, v) in settings {
            match theirs.get(k.as_str()) {
                Some(t) if t == v => {}
                Some(t) => differ.push(format!("{k}: {t} there, {v} here")),
                None => differ.push(format!("{k}: not there, {v} here")),
            }
        }
        let ours: std::collections::BTreeSet<&str> =
            settings.iter().map(|(k, _)| k.as_str()).collect();
        for k in theirs.keys().filter(|k| !ours.contains(*k)) {
            differ.push(format!("{k}: there, not here"));
        }
        if !differ.is_empty() {
            return Err(Refusal {
                what: format!("it was written with other settings ({})", differ.join("; ")),
                help: "resume with the options of the run that wrote it".into(),
            });
        }
        Ok(())
    }
}

/// A stable hash of the lowered domain (FNV-1a, 64 bits, of its JSON
/// form): the same domain gives the same hash on every machine and run.
pub fn domain_hash(domain: &Domain) -> String {
    let bytes = serde_json::to_vec(domain).unwrap_or_default();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// A state as a `state_bits` string.
pub fn bits_text(s: &State) -> String {
    (0..s.len())
        .map(|i| if s.get(i) { '1' } else { '0' })
        .collect()
}

fn parse_bits(text: &str, n: usize) -> Result<State, String> {
    if text.len() != n || !text.bytes().all(|b| b == b'0' || b == b'1') {
        return Err(format!("a state of {} characters, not {n} 0/1", text.len()));
    }
    Ok(Bits::from_indices(
        n,
        text.bytes()
            .enumerate()
            .filter(|(_, b)| *b == b'1')
            .map(|(i, _)| i),
    ))
}

/// A journal entry in the agent's terms: what was asked.
#[derive(Debug, Clone, PartialEq)]
pub enum Asked {
    Reset,
    Step(SkillId),
    SetState(State),
}

/// The journal of one world, read against the domain.
pub fn read_journal(domain: &Domain, entries: &[Recorded]) -> Result<Vec<(Asked, State)>, String> {
    let n = domain.num_vars();
    let skill = |name: &str| {
        domain
            .skills
            .iter()
            .position(|s| s.name == name)
            .ok_or_else(|| format!("the journal names `{name}`, not a skill of the domain"))
    };
    entries
        .iter()
        .map(|e| match e {
            Recorded::Reset { observed } => Ok((Asked::Reset, parse_bits(observed, n)?)),
            Recorded::Step { skill: k, observed } => {
                Ok((Asked::Step(skill(k)?), parse_bits(observed, n)?))
            }
            Recorded::SetState { to, observed } => Ok((
                Asked::SetState(parse_bits(to, n)?),
                parse_bits(observed, n)?,
            )),
        })
        .collect()
}

/// An exchange as the journal records it.
pub fn record(
    domain: &Domain,
    request: crate::sim::observe::Request<'_>,
    after: &State,
) -> Recorded {
    use crate::sim::observe::Request;
    let observed = bits_text(after);
    match request {
        Request::Reset => Recorded::Reset { observed },
        Request::Step(k) => Recorded::Step {
            skill: domain.skills[k].name.clone(),
            observed,
        },
        Request::SetState(s) => Recorded::SetState {
            to: bits_text(s),
            observed,
        },
    }
}

/// The world as a resumed run first meets it: the journal's replies, in
/// order, to the same requests; then the live world. With `forward` (a
/// built-in simulator, which is cheap and whose generator must end where
/// it was) every replayed request is also made of the live world, and its
/// reply must be the recorded one; an external world is not asked (a
/// robot is not moved again).
pub struct Replay<'w> {
    live: &'w mut dyn Environment,
    journal: VecDeque<(Asked, State)>,
    forward: bool,
    state: State,
    at: usize,
    diverged: Option<String>,
}

impl<'w> Replay<'w> {
    pub fn new(
        live: &'w mut dyn Environment,
        journal: Vec<(Asked, State)>,
        forward: bool,
    ) -> Replay<'w> {
        let state = live.state().clone();
        Replay {
            live,
            journal: journal.into(),
            forward,
            state,
            at: 0,
            diverged: None,
        }
    }

    /// Why the replay stopped the run, if it did: the agent asked other
    /// than the journal says (a different build, or a journal edited).
    pub fn diverged(&self) -> Option<&str> {
        self.diverged.as_deref()
    }

    /// Journal entries not replayed (the resumed run did not get as far).
    pub fn left(&self) -> usize {
        self.journal.len()
    }

    fn exchange(&mut self, asked: Asked) -> Result<State, SimError> {
        let Some((recorded, observed)) = self.journal.pop_front() else {
            let s = match &asked {
                Asked::Reset => self.live.reset()?,
                Asked::Step(k) => self.live.step(*k)?,
                Asked::SetState(s) => self.live.set_state(s)?,
            };
            self.state.clone_from(&s);
            return Ok(s);
        };
        self.at += 1;
        if recorded != asked {
            self.diverged = Some(format!(
                "exchange {} of the journal is {recorded:?}, the resumed run asked {asked:?}",
                self.at
            ));
            return Err(SimError::Stopped);
        }
        if self.forward {
            let live = match &asked {
                Asked::Reset => self.live.reset()?,
                Asked::Step(k) => self.live.step(*k)?,
                Asked::SetState(s) => self.live.set_state(s)?,
            };
            if live != observed {
                self.diverged = Some(format!(
                    "exchange {} of the journal: the simulator now answers otherwise",
                    self.at
                ));
                return Err(SimError::Stopped);
            }
        }
        self.state.clone_from(&observed);
        Ok(observed)
    }
}

impl Environment for Replay<'_> {
    fn num_vars(&self) -> usize {
        self.live.num_vars()
    }

    fn reset(&mut self) -> Result<State, SimError> {
        self.exchange(Asked::Reset)
    }

    fn step(&mut self, skill: SkillId) -> Result<State, SimError> {
        self.exchange(Asked::Step(skill))
    }

    fn state(&self) -> &State {
        &self.state
    }

    fn can_set_state(&self) -> bool {
        self.live.can_set_state()
    }

    fn set_state(&mut self, s: &State) -> Result<State, SimError> {
        self.exchange(Asked::SetState(s.clone()))
    }

    fn info(&self) -> Option<&str> {
        if self.journal.is_empty() {
            self.live.info()
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ir::{Condition, Effect, Precondition, Primitive, Skill, SkillKind};
    use crate::sim::Simulator;

    fn domain() -> Domain {
        let n = 2;
        let prim = |name: &str, e: usize| Skill {
            name: name.into(),
            kind: SkillKind::Primitive(Primitive {
                pre: Precondition::Known(Condition::always(n)),
                effect: Effect::from_literals(n, [(e, true)]),
                fail: 0.0,
                belief: None,
            }),
        };
        Domain {
            name: "t".into(),
            vars: vec!["a".into(), "b".into()],
            skills: vec![prim("make_a", 0), prim("make_b", 1)],
            noise: 0.0,
            start: Bits::zeros(n),
            curriculum: vec![],
            goal: None,
        }
    }

    #[test]
    fn a_replay_answers_from_the_journal_then_from_the_world_and_stops_on_a_mismatch() {
        let d = domain();
        let journal = vec![
            Recorded::Reset {
                observed: "00".into(),
            },
            // Recorded as the world answered then, whatever it would now.
            Recorded::Step {
                skill: "make_a".into(),
                observed: "11".into(),
            },
        ];
        let read = read_journal(&d, &journal).unwrap();
        let mut sim = Simulator::new(&d, 0);
        let mut r = Replay::new(&mut sim, read.clone(), false);
        assert_eq!(r.reset().unwrap(), Bits::zeros(2));
        assert_eq!(bits_text(&r.step(0).unwrap()), "11");
        assert_eq!(r.left(), 0);
        // Past the journal: the live world.
        assert_eq!(bits_text(&r.step(1).unwrap()), "01");
        // Forwards, the live world must agree with the journal.
        let mut sim = Simulator::new(&d, 0);
        let mut r = Replay::new(&mut sim, read.clone(), true);
        r.reset().unwrap();
        assert_eq!(r.step(0), Err(SimError::Stopped));
        assert!(r.diverged().unwrap().contains("answers otherwise"));
        // Another request than the recorded one stops the run.
        let mut sim = Simulator::new(&d, 0);
        let mut r = Replay::new(&mut sim, read, false);
        r.reset().unwrap();
        assert_eq!(r.step(1), Err(SimError::Stopped));
        assert!(r.diverged().unwrap().contains("exchange 2"));
        assert!(read_journal(
            &d,
            &[Recorded::Reset {
                observed: "0".into()
            }]
        )
        .is_err());
    }

    #[test]
    fn a_checkpoint_written_from_journal_texts_is_the_checkpoint() {
        let world = vec![
            Recorded::Reset {
                observed: "00".into(),
            },
            Recorded::Step {
                skill: "make_a".into(),
                observed: "10".into(),
            },
        ];
        let lab = vec![Recorded::SetState {
            to: "01".into(),
            observed: "01".into(),
        }];
        let join = |r: &[Recorded]| {
            r.iter()
                .map(|e| serde_json::to_string(e).unwrap())
                .collect::<Vec<_>>()
                .join(",")
        };
        let head = Checkpoint {
            format: FORMAT.into(),
            version: VERSION,
            hpdc: "x".into(),
            domain: "t".into(),
            domain_hash: domain_hash(&domain()),
            settings: vec![("seed".into(), "0".into())],
            position: Position {
                episodes: 1,
                goal: 0,
                goal_episodes: 1,
                goal_successes: 1,
                experiments: 0,
                refine_counts: [1, 0, 0, 0],
                composites: 1,
                agent_draws: "12".into(),
            },
            log_bytes: Some(7),
            log_file: Some("/tmp/l.jsonl".into()),
            world: Vec::new(),
            laboratory: Vec::new(),
        };
        let whole = Checkpoint {
            world: world.clone(),
            laboratory: lab.clone(),
            ..head.clone()
        };
        assert_eq!(
            head.to_text_with(&join(&world), &join(&lab)),
            whole.to_text()
        );
        assert_eq!(Checkpoint::parse(&whole.to_text()).unwrap(), whole);
    }

    #[test]
    fn the_domain_hash_is_stable_and_tells_domains_apart() {
        let d = domain();
        assert_eq!(domain_hash(&d), domain_hash(&d.clone()));
        let mut other = d.clone();
        other.noise = 0.1;
        assert_ne!(domain_hash(&d), domain_hash(&other));
    }
}
