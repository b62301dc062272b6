//! The agent's side of the protocol: [`ExternalEnvironment`].
//!
//! What it is for: turning `reset`, `step` and `set_state` calls of the
//! executor and trainer into request lines, and reply lines into states,
//! checking every reply against the domain (known variable names, a state
//! present, `state_bits` of the right length).
//!
//! What it must never do: guess: a reply that is not what the contract
//! says stops the run with an [`EnvError`] naming the environment and the
//! exchange; after one failure the environment is not used again.

use super::error::{EnvError, EnvErrorKind};
use super::protocol::{self, Hello, Reply, Request, Reset};
pub use super::transport::StderrSink;
use super::transport::{ChildProcess, Tcp, Transport};
use crate::ir::hash::FastMap;
use crate::ir::{Bits, Domain, SkillId, SkillKind, State};
use crate::sim::{Environment, SimError};
use std::fmt;
use std::sync::Arc;
use std::time::Duration;

/// Where the environment is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Target {
    /// A command to start, split like a shell would (no shell involved).
    Command(Vec<String>),
    /// `HOST:PORT` of a running environment (`tcp://HOST:PORT`).
    Tcp(String),
}

/// How to reach an environment (`--env`, `--env-timeout`, `--env-log`).
#[derive(Clone)]
pub struct EnvSpec {
    /// The `--env` text, which names the environment in every error.
    pub name: String,
    pub target: Target,
    /// How long a reply may take.
    pub timeout: Duration,
    /// Where a child's standard error goes.
    pub stderr: StderrSink,
}

impl EnvSpec {
    /// Read `--env TEXT`: `tcp://HOST:PORT`, or a command line.
    pub fn parse(text: &str, timeout: Duration, stderr: StderrSink) -> Result<EnvSpec, String> {
        let target = if let Some(addr) = text.strip_prefix("tcp://") {
            let ok = addr
                .rsplit_once(':')
                .is_some_and(|(host, port)| !host.is_empty() && port.parse::<u16>().is_ok());
            if !ok {
                return Err(format!(
                    "--env `{text}`: a TCP environment is written tcp://HOST:PORT"
                ));
            }
            Target::Tcp(addr.to_string())
        } else {
            let argv = shlex::split(text)
                .ok_or_else(|| format!("--env `{text}`: unbalanced quotes or a stray `\\`"))?;
            if argv.is_empty() {
                return Err("--env needs a command (or tcp://HOST:PORT)".into());
            }
            Target::Command(argv)
        };
        Ok(EnvSpec {
            name: text.to_string(),
            target,
            timeout,
            stderr,
        })
    }
}

/// One exchange of requests and replies, as errors and observers name it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exchange {
    Start,
    Hello,
    /// Episodes count from 0 for each connection.
    Reset {
        episode: u64,
    },
    /// Steps count from 1 within an episode.
    Step {
        skill: SkillId,
        episode: u64,
        step: u64,
    },
    SetState {
        episode: u64,
    },
}

/// An environment reached over the protocol. Implements
/// [`crate::sim::Environment`].
pub struct ExternalEnvironment {
    name: String,
    link: Box<dyn Transport>,
    timeout: Duration,
    /// The domain's variable names in hello order, and their indices.
    vars: Vec<String>,
    var_index: FastMap<String, usize>,
    /// Per domain skill: its name, and its `step` request line (primitives
    /// only).
    skill_names: Vec<String>,
    step_lines: Vec<Option<Arc<[u8]>>>,
    set_state: bool,
    capabilities: Vec<String>,
    state: State,
    /// The next `reset`'s episode number; the current episode's steps.
    episodes: u64,
    steps: u64,
    /// The reply being read (kept to reuse its allocation).
    buf: Vec<u8>,
    failed: Option<EnvError>,
    /// The last reply's `info`, as written ([`Environment::info`]: what
    /// `sim::observe` hands to interaction logs).
    info: Option<String>,
    child_id: Option<u32>,
}

const CLOSE_GRACE: Duration = Duration::from_secs(2);

impl ExternalEnvironment {
    /// Start (or connect to) the environment of `spec` and greet it with
    /// `domain`'s names.
    pub fn start(spec: &EnvSpec, domain: &Domain) -> Result<ExternalEnvironment, EnvError> {
        let fail = |kind| EnvError {
            env: spec.name.clone(),
            exchange: describe_static(&Exchange::Start),
            kind,
        };
        let (link, child_id): (Box<dyn Transport>, _) = match &spec.target {
            Target::Command(argv) => {
                let c = ChildProcess::spawn(argv, spec.stderr.clone())
                    .map_err(|e| fail(EnvErrorKind::Start(e)))?;
                let id = c.id();
                (Box::new(c), Some(id))
            }
            Target::Tcp(addr) => (
                Box::new(
                    Tcp::connect(addr, spec.timeout).map_err(|e| fail(EnvErrorKind::Connect(e)))?,
                ),
                None,
            ),
        };
        let n = domain.num_vars();
        let mut env = ExternalEnvironment {
            name: spec.name.clone(),
            link,
            timeout: spec.timeout,
            vars: domain.vars.clone(),
            var_index: domain
                .vars
                .iter()
                .enumerate()
                .map(|(i, v)| (v.clone(), i))
                .collect(),
            skill_names: domain.skills.iter().map(|s| s.name.clone()).collect(),
            step_lines: domain
                .skills
                .iter()
                .map(|s| match s.kind {
                    SkillKind::Primitive(_) => Some(Arc::from(protocol::line(&Request::Step(
                        s.name.as_str().into(),
                    )))),
                    SkillKind::Composite(_) => None,
                })
                .collect(),
            set_state: false,
            capabilities: Vec::new(),
            state: Bits::zeros(n),
            episodes: 0,
            steps: 0,
            buf: Vec::new(),
            failed: None,
            info: None,
            child_id,
        };
        env.hello(domain)?;
        Ok(env)
    }

    fn hello(&mut self, domain: &Domain) -> Result<(), EnvError> {
        let line = protocol::line(&Request::Hello(Hello {
            protocol: super::PROTOCOL,
            domain: domain.name.as_str().into(),
            variables: domain.vars.iter().map(|v| v.as_str().into()).collect(),
            skills: domain
                .primitives()
                .map(|k| domain.skills[k].name.as_str().into())
                .collect(),
        }));
        let x = Exchange::Hello;
        self.exchange(&line, &x)?;
        let buf = std::mem::take(&mut self.buf);
        let result = (|| {
            let reply = self.parse(&buf)?;
            if let Some(e) = reply.error {
                return Err(EnvErrorKind::Refused(e.into_owned()));
            }
            if reply.ready != Some(true) {
                return Err(EnvErrorKind::NotReady {
                    line: String::from_utf8_lossy(&buf).into_owned(),
                });
            }
            let caps: Vec<String> = reply
                .capabilities
                .unwrap_or_default()
                .into_iter()
                .map(|c| c.into_owned())
                .collect();
            self.set_state = caps.iter().any(|c| c == protocol::SET_STATE);
            self.capabilities = caps;
            Ok(())
        })();
        self.buf = buf;
        result.map_err(|k| self.fail(&x, k))
    }

    /// The environment's name (the `--env` text).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The capabilities the environment declared in its reply to hello.
    pub fn capabilities(&self) -> &[String] {
        &self.capabilities
    }

    /// The child process's id, for a command environment.
    pub fn child_id(&self) -> Option<u32> {
        self.child_id
    }

    /// Say `close` and end the connection: a child gets a moment to exit,
    /// then is killed; it is reaped either way. (Dropping does the same.)
    pub fn close(mut self) {
        self.link
            .close(&protocol::line(&Request::Close(true)), CLOSE_GRACE);
    }

    /// How `x` reads in an error.
    fn describe(&self, x: &Exchange) -> String {
        match *x {
            Exchange::Step {
                skill,
                episode,
                step,
            } => format!(
                "step `{}` (episode {episode}, step {step})",
                self.skill_names.get(skill).map_or("?", |s| s.as_str())
            ),
            _ => describe_static(x),
        }
    }

    fn fail(&mut self, x: &Exchange, kind: EnvErrorKind) -> EnvError {
        let e = EnvError {
            env: self.name.clone(),
            exchange: self.describe(x),
            kind,
        };
        self.failed = Some(e.clone());
        e
    }

    /// Send `line` and receive the reply into `self.buf`.
    fn exchange(&mut self, line: &[u8], x: &Exchange) -> Result<(), EnvError> {
        if let Some(e) = &self.failed {
            return Err(EnvError {
                kind: EnvErrorKind::AlreadyFailed,
                exchange: self.describe(x),
                ..e.clone()
            });
        }
        let sent = self.link.send(line);
        let got = sent.and_then(|()| self.link.recv(&mut self.buf, self.timeout));
        match got {
            Ok(()) => Ok(()),
            Err(fault) => {
                let kind = self.link.diagnose(fault, self.timeout);
                Err(self.fail(x, kind))
            }
        }
    }

    fn parse<'b>(&self, buf: &'b [u8]) -> Result<Reply<'b>, EnvErrorKind> {
        let text = || String::from_utf8_lossy(buf).into_owned();
        let first = buf.iter().find(|b| !b.is_ascii_whitespace());
        if first != Some(&b'{') {
            return Err(EnvErrorKind::NotAnObject { line: text() });
        }
        serde_json::from_slice(buf).map_err(|e| {
            if e.is_data() {
                EnvErrorKind::Malformed {
                    line: text(),
                    reason: e.to_string(),
                }
            } else {
                EnvErrorKind::NotAnObject { line: text() }
            }
        })
    }

    /// The state a reply carries.
    fn decode(&self, reply: &Reply<'_>) -> Result<State, EnvErrorKind> {
        if let Some(e) = &reply.error {
            return Err(EnvErrorKind::Refused(e.to_string()));
        }
        let n = self.vars.len();
        match (&reply.state, &reply.state_bits) {
            (Some(_), Some(_)) => Err(EnvErrorKind::BadState {
                reason: "it has both `state` and `state_bits`".into(),
            }),
            (Some(names), None) => {
                let mut s = Bits::zeros(n);
                for name in names {
                    match self.var_index.get(name.as_ref()) {
                        Some(&i) => s.set(i, true),
                        None => {
                            return Err(EnvErrorKind::UnknownVariable {
                                name: name.to_string(),
                            })
                        }
                    }
                }
                Ok(s)
            }
            (None, Some(bits)) => protocol::parse_state_bits(bits, n)
                .map_err(|reason| EnvErrorKind::BadState { reason }),
            (None, None) => Err(EnvErrorKind::MissingState),
        }
    }

    /// One exchange whose reply is a state: the new current state.
    fn state_exchange(&mut self, line: &[u8], x: Exchange) -> Result<State, SimError> {
        let wrap = |e| SimError::Environment(Box::new(e));
        self.exchange(line, &x).map_err(wrap)?;
        let buf = std::mem::take(&mut self.buf);
        let decoded = self.parse(&buf).and_then(|reply| {
            let s = self.decode(&reply)?;
            Ok((s, reply.info.map(|i| i.get())))
        });
        let result = match decoded {
            Ok((s, info)) => {
                match (info, &mut self.info) {
                    (Some(i), Some(kept)) => {
                        kept.clear();
                        kept.push_str(i);
                    }
                    (i, kept) => *kept = i.map(str::to_string),
                }
                self.state.clone_from(&s);
                Ok(s)
            }
            Err(kind) => Err(kind),
        };
        self.buf = buf;
        result.map_err(|k| wrap(self.fail(&x, k)))
    }
}

fn describe_static(x: &Exchange) -> String {
    match x {
        Exchange::Start => "start".into(),
        Exchange::Hello => "hello".into(),
        Exchange::Reset { episode } => format!("reset (episode {episode})"),
        Exchange::Step { skill, .. } => format!("step {skill}"),
        Exchange::SetState { episode } => format!("set_state (episode {episode})"),
    }
}

impl fmt::Debug for ExternalEnvironment {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ExternalEnvironment")
            .field("name", &self.name)
            .field("capabilities", &self.capabilities)
            .finish_non_exhaustive()
    }
}

impl Environment for ExternalEnvironment {
    fn num_vars(&self) -> usize {
        self.vars.len()
    }

    fn reset(&mut self) -> Result<State, SimError> {
        let episode = self.episodes;
        let line = protocol::line(&Request::Reset(Reset { episode }));
        let s = self.state_exchange(&line, Exchange::Reset { episode })?;
        self.episodes += 1;
        self.steps = 0;
        Ok(s)
    }

    fn step(&mut self, skill: SkillId) -> Result<State, SimError> {
        let line = match self.step_lines.get(skill) {
            Some(Some(l)) => l.clone(),
            Some(None) => {
                return Err(SimError::NotPrimitive {
                    skill: self.skill_names[skill].clone(),
                })
            }
            None => return Err(SimError::NoSuchSkill { id: skill }),
        };
        self.steps += 1;
        let x = Exchange::Step {
            skill,
            episode: self.episodes.saturating_sub(1),
            step: self.steps,
        };
        self.state_exchange(&line, x)
    }

    fn state(&self) -> &State {
        &self.state
    }

    fn can_set_state(&self) -> bool {
        self.set_state
    }

    fn set_state(&mut self, s: &State) -> Result<State, SimError> {
        if !self.set_state {
            return Err(SimError::CannotSetState);
        }
        let names = s
            .ones_iter()
            .map(|i| self.vars[i].as_str().into())
            .collect();
        let line = protocol::line(&Request::SetState(names));
        let x = Exchange::SetState {
            episode: self.episodes.saturating_sub(1),
        };
        self.state_exchange(&line, x)
    }

    fn info(&self) -> Option<&str> {
        self.info.as_deref()
    }
}
