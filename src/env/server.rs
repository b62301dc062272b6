//! The environment's side of the protocol for the built-in simulator
//! (`hpdc env`): other agents can use `.hpd` domains as environments, and
//! the protocol is tested end to end against hpdc's own client.
//!
//! What it is for: answering `hello`, `reset`, `step`, `set_state` and
//! `close` with the domain's simulator, whose conditions are the truth and
//! whose random stream is the one `hpdc run` uses for the same seed (so a
//! run through `hpdc env` is the run in the built-in simulator).
//!
//! What it must never do: panic or stop on a bad request (it replies
//! `{"error": ...}` and goes on), or draw randomness other than the
//! simulator's own stream.

use super::protocol::{self, Reply, Request};
use crate::ir::hash::FastMap;
use crate::ir::{Domain, SkillId, SkillKind};
use crate::sim::{Environment, Simulator};
use std::io::{self, BufRead, Write};

/// How the simulator is served.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ServeOptions {
    /// The simulator's seed (`hpdc run --seed`'s).
    pub seed: u64,
    /// Reply with `state_bits` instead of variable names.
    pub state_bits: bool,
}

/// What to do after a request.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    Continue,
    Close,
}

/// One connection's simulator: a fresh one per connection, so every
/// connection with the same seed sees the same world.
pub struct Session<'d> {
    domain: &'d Domain,
    sim: Simulator<'d>,
    opts: ServeOptions,
    greeted: bool,
    skills: FastMap<&'d str, SkillId>,
    vars: FastMap<&'d str, usize>,
    /// Each variable's name as a JSON string, for state replies.
    var_json: Vec<String>,
    /// What was served so far.
    pub served: Served,
}

/// What one connection was served.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Served {
    pub episodes: u64,
    pub steps: u64,
}

impl<'d> Session<'d> {
    /// The domain must pass [`Simulator::validate`] (no `pre ?`).
    pub fn new(domain: &'d Domain, opts: ServeOptions) -> Session<'d> {
        Session {
            domain,
            sim: Simulator::new(domain, opts.seed),
            opts,
            greeted: false,
            skills: domain
                .skills
                .iter()
                .enumerate()
                .map(|(i, s)| (s.name.as_str(), i))
                .collect(),
            vars: domain
                .vars
                .iter()
                .enumerate()
                .map(|(i, v)| (v.as_str(), i))
                .collect(),
            var_json: domain
                .vars
                .iter()
                .map(|v| serde_json::to_string(v).unwrap_or_default())
                .collect(),
            served: Served::default(),
        }
    }

    /// Answer one request line; the reply (with its `\n`) goes to `out`.
    pub fn handle(&mut self, line: &[u8], out: &mut Vec<u8>) -> Flow {
        if line.iter().all(u8::is_ascii_whitespace) {
            return Flow::Continue;
        }
        let request: Request = match serde_json::from_slice(line) {
            Ok(r) => r,
            Err(e) => {
                error(
                    out,
                    &format!(
                        "not a request ({e}): expected one of hello, reset, step, set_state, \
                         close"
                    ),
                );
                return Flow::Continue;
            }
        };
        match request {
            Request::Close(_) => return Flow::Close,
            Request::Hello(h) => match self.hello(&h) {
                Ok(()) => {
                    let caps = [protocol::SET_STATE.into()];
                    let r = Reply {
                        ready: Some(true),
                        capabilities: Some(caps.to_vec()),
                        ..Reply::default()
                    };
                    reply(out, &r);
                }
                Err(e) => error(out, &e),
            },
            _ if !self.greeted => error(out, "the first request must be hello"),
            Request::Reset(_) => {
                // The simulator's reset cannot fail.
                let _ = self.sim.reset();
                self.served.episodes += 1;
                self.state(out);
            }
            Request::Step(name) => match self.skills.get(name.as_ref()) {
                Some(&k) if matches!(self.domain.skills[k].kind, SkillKind::Primitive(_)) => {
                    self.served.steps += 1;
                    match self.sim.step_in_place(k) {
                        Ok(_) => self.state(out),
                        Err(e) => error(out, &e.to_string()),
                    }
                }
                Some(_) => error(out, &format!("`{name}` is composite: step only primitives")),
                None => error(out, &format!("no skill `{name}` in `{}`", self.domain.name)),
            },
            Request::SetState(names) => {
                let mut s = crate::ir::Bits::zeros(self.domain.num_vars());
                for name in &names {
                    match self.vars.get(name.as_ref()) {
                        Some(&i) => s.set(i, true),
                        None => {
                            error(
                                out,
                                &format!("no variable `{name}` in `{}`", self.domain.name),
                            );
                            return Flow::Continue;
                        }
                    }
                }
                self.sim.set_state(&s);
                self.state(out);
            }
        }
        Flow::Continue
    }

    /// Check the agent's names against the domain's.
    fn hello(&mut self, h: &protocol::Hello<'_>) -> Result<(), String> {
        if self.greeted {
            return Err("hello was already said on this connection".into());
        }
        if h.protocol != super::PROTOCOL {
            return Err(format!(
                "protocol {} is not spoken here (this is protocol {})",
                h.protocol,
                super::PROTOCOL
            ));
        }
        let ours = &self.domain.vars;
        if h.variables.len() != ours.len() || h.variables.iter().zip(ours).any(|(a, b)| a != b) {
            let at = h
                .variables
                .iter()
                .zip(ours)
                .position(|(a, b)| a != b)
                .unwrap_or(h.variables.len().min(ours.len()));
            return Err(format!(
                "the variables differ from `{}`'s at position {at}: the agent has {}, this \
                 environment {} (both must list the domain's variables in declaration order)",
                self.domain.name,
                h.variables
                    .get(at)
                    .map_or("none".into(), |v| format!("`{v}`")),
                ours.get(at).map_or("none".into(), |v| format!("`{v}`")),
            ));
        }
        for s in &h.skills {
            match self.skills.get(s.as_ref()) {
                Some(&k) if matches!(self.domain.skills[k].kind, SkillKind::Primitive(_)) => {}
                _ => {
                    return Err(format!(
                        "`{s}` is not a primitive skill of `{}`",
                        self.domain.name
                    ))
                }
            }
        }
        self.greeted = true;
        Ok(())
    }

    /// The current state as a reply.
    fn state(&self, out: &mut Vec<u8>) {
        let s = self.sim.state();
        if self.opts.state_bits {
            out.extend_from_slice(b"{\"state_bits\":\"");
            out.extend_from_slice(protocol::state_bits(s, self.domain.num_vars()).as_bytes());
            out.extend_from_slice(b"\"}\n");
        } else {
            out.extend_from_slice(b"{\"state\":[");
            for (j, i) in s.ones_iter().enumerate() {
                if j > 0 {
                    out.push(b',');
                }
                out.extend_from_slice(self.var_json[i].as_bytes());
            }
            out.extend_from_slice(b"]}\n");
        }
    }
}

fn reply(out: &mut Vec<u8>, r: &Reply<'_>) {
    // A reply of strings and booleans: serialising cannot fail.
    let _ = serde_json::to_writer(&mut *out, r);
    out.push(b'\n');
}

fn error(out: &mut Vec<u8>, text: &str) {
    reply(
        out,
        &Reply {
            error: Some(text.into()),
            ..Reply::default()
        },
    );
}

/// Serve `domain` on one connection until `close` or the end of `input`.
/// Errors are the connection's (a closed output is `BrokenPipe`).
pub fn serve(
    domain: &Domain,
    opts: ServeOptions,
    mut input: impl BufRead,
    mut output: impl Write,
) -> io::Result<Served> {
    let mut session = Session::new(domain, opts);
    let mut line = Vec::new();
    let mut out = Vec::new();
    loop {
        line.clear();
        if input.read_until(b'\n', &mut line)? == 0 {
            return Ok(session.served);
        }
        out.clear();
        let flow = session.handle(&line, &mut out);
        if !out.is_empty() {
            output.write_all(&out)?;
            output.flush()?;
        }
        if flow == Flow::Close {
            return Ok(session.served);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn domain() -> Domain {
        let src = "domain t\nstate { a, b }\nskill make_a { effect a }\n\
                   skill make_b { pre a effect b }\nskill both { plan make_a, make_b }\n";
        let dir = std::env::temp_dir().join(format!("hpdc-server-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("t.hpd");
        std::fs::write(&f, src).unwrap();
        let d = crate::lower::load(&f, &[])
            .map_err(|e| e.render_plain())
            .unwrap()
            .domain;
        let _ = std::fs::remove_dir_all(&dir);
        d
    }

    fn talk(session: &mut Session<'_>, request: &str) -> String {
        let mut out = Vec::new();
        session.handle(request.as_bytes(), &mut out);
        String::from_utf8(out).unwrap()
    }

    #[test]
    fn a_session_answers_the_contracts_requests() {
        let d = domain();
        let mut s = Session::new(&d, ServeOptions::default());
        assert!(talk(&mut s, r#"{"reset":{"episode":0}}"#).contains("hello"));
        let hello = r#"{"hello":{"protocol":1,"domain":"t","variables":["a","b"],"skills":["make_a","make_b"]}}"#;
        assert_eq!(
            talk(&mut s, hello),
            "{\"ready\":true,\"capabilities\":[\"set_state\"]}\n"
        );
        assert_eq!(
            talk(&mut s, r#"{"reset":{"episode":0}}"#),
            "{\"state\":[]}\n"
        );
        assert_eq!(talk(&mut s, r#"{"step":"make_b"}"#), "{\"state\":[]}\n");
        assert_eq!(
            talk(&mut s, r#"{"step":"make_a"}"#),
            "{\"state\":[\"a\"]}\n"
        );
        assert_eq!(
            talk(&mut s, r#"{"step":"make_b"}"#),
            "{\"state\":[\"a\",\"b\"]}\n"
        );
        assert_eq!(
            talk(&mut s, r#"{"set_state":["b"]}"#),
            "{\"state\":[\"b\"]}\n"
        );
        for (bad, says) in [
            (r#"{"step":"both"}"#, "composite"),
            (r#"{"step":"fly"}"#, "no skill `fly`"),
            (r#"{"set_state":["c"]}"#, "no variable `c`"),
            ("nonsense", "not a request"),
            (r#"{"jump":1}"#, "not a request"),
        ] {
            let r = talk(&mut s, bad);
            assert!(
                r.starts_with("{\"error\":") && r.contains(says),
                "{bad}: {r}"
            );
        }
        let mut out = Vec::new();
        assert_eq!(s.handle(br#"{"close":true}"#, &mut out), Flow::Close);
        assert!(out.is_empty(), "close has no reply");
    }

    #[test]
    fn hello_must_name_the_domains_variables_in_order() {
        let d = domain();
        let mut s = Session::new(&d, ServeOptions::default());
        let r = talk(
            &mut s,
            r#"{"hello":{"protocol":1,"domain":"t","variables":["b","a"],"skills":[]}}"#,
        );
        assert!(
            r.contains("position 0: the agent has `b`, this environment `a`"),
            "{r}"
        );
        let r = talk(
            &mut s,
            r#"{"hello":{"protocol":2,"domain":"t","variables":["a","b"],"skills":[]}}"#,
        );
        assert!(r.contains("protocol 2"), "{r}");
    }

    #[test]
    fn state_bits_replies_when_asked() {
        let d = domain();
        let opts = ServeOptions {
            seed: 0,
            state_bits: true,
        };
        let input = concat!(
            r#"{"hello":{"protocol":1,"domain":"t","variables":["a","b"],"skills":["make_a"]}}"#,
            "\n",
            r#"{"reset":{"episode":0}}"#,
            "\n",
            r#"{"step":"make_a"}"#,
            "\n",
            r#"{"close":true}"#,
            "\n",
            r#"{"step":"make_a"}"#,
            "\n"
        );
        let mut out = Vec::new();
        let served = serve(&d, opts, input.as_bytes(), &mut out).unwrap();
        assert_eq!(
            served,
            Served {
                episodes: 1,
                steps: 1
            },
            "nothing after close is served"
        );
        assert_eq!(
            String::from_utf8(out).unwrap(),
            "{\"ready\":true,\"capabilities\":[\"set_state\"]}\n\
             {\"state_bits\":\"00\"}\n{\"state_bits\":\"10\"}\n"
        );
    }
}
