//! What can go wrong with an external environment, as a typed error that
//! names the environment and the exchange that failed. Every one of them
//! ends `hpdc run` with exit code 4.

use std::fmt;
use std::time::Duration;

/// An external environment failed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EnvError {
    /// The environment as it was given (`--env` text).
    pub env: String,
    /// The exchange that failed, e.g. ``step `get_wood` (episode 3, step 7)``.
    pub exchange: String,
    pub kind: EnvErrorKind,
}

/// How it failed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum EnvErrorKind {
    /// The command could not be started.
    Start(String),
    /// The TCP connection could not be made.
    Connect(String),
    /// A request could not be sent (the connection broke).
    Send(String),
    /// A reply line that is not a JSON object, as it was printed.
    NotAnObject { line: String },
    /// A JSON object that is not a reply (a field of the wrong type).
    Malformed { line: String, reason: String },
    /// A state names a variable the domain does not have.
    UnknownVariable { name: String },
    /// A reply that should carry a state has neither `state` nor
    /// `state_bits`.
    MissingState,
    /// `state_bits` of the wrong length or with a character not 0 or 1, or
    /// both `state` and `state_bits`.
    BadState { reason: String },
    /// The environment replied `{"error": ...}`.
    Refused(String),
    /// The reply to `hello` is not `{"ready": true}`.
    NotReady { line: String },
    /// The process exited (or closed its output) before replying.
    Exited { status: String, stderr: Vec<String> },
    /// No reply within the timeout.
    Timeout(Duration),
    /// The TCP peer closed the connection.
    Closed,
    /// A reply line longer than the limit.
    LineTooLong { limit: usize },
    /// An earlier exchange failed; the environment is not used again.
    AlreadyFailed,
}

/// At most this much of a line the environment printed is quoted.
const QUOTE_CHARS: usize = 200;

/// `text` for a one-line quotation: control characters escaped, long text
/// cut.
pub(crate) fn quote(text: &str) -> String {
    let mut out = String::new();
    for (i, c) in text.chars().enumerate() {
        if i == QUOTE_CHARS {
            out.push('…');
            break;
        }
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

impl fmt::Display for EnvError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "environment `{}` failed at {}: {}",
            self.env, self.exchange, self.kind
        )
    }
}

impl fmt::Display for EnvErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use EnvErrorKind::*;
        match self {
            Start(e) => write!(f, "cannot start it: {e}"),
            Connect(e) => write!(f, "cannot connect: {e}"),
            Send(e) => write!(f, "cannot send the request: {e}"),
            NotAnObject { line } => write!(
                f,
                "it printed a line that is not a JSON object: `{}`\n  help: an environment's \
                 standard output carries protocol messages only, one JSON object per line; \
                 write logs to standard error",
                quote(line)
            ),
            Malformed { line, reason } => {
                write!(
                    f,
                    "the reply is not a valid message ({reason}): `{}`",
                    quote(line)
                )
            }
            UnknownVariable { name } => write!(
                f,
                "the reply's state names `{}`, which is not a variable of the domain",
                quote(name)
            ),
            MissingState => write!(
                f,
                "the reply has no `state` (nor `state_bits`)\n  help: reply \
                 {{\"state\": [names of the true variables]}}, or {{\"error\": \"why\"}}"
            ),
            BadState { reason } => write!(f, "the reply's state is malformed: {reason}"),
            Refused(text) => write!(f, "it replied with an error: {}", quote(text)),
            NotReady { line } => write!(
                f,
                "the reply to hello is not {{\"ready\": true}}: `{}`",
                quote(line)
            ),
            Exited { status, stderr } => {
                write!(f, "the process ended ({status}) without replying")?;
                if stderr.is_empty() {
                    write!(f, "; it wrote nothing on standard error")
                } else {
                    write!(f, "; the last lines of its standard error:")?;
                    for l in stderr {
                        write!(f, "\n    | {}", quote(l))?;
                    }
                    Ok(())
                }
            }
            Timeout(d) => write!(
                f,
                "no reply within {} s\n  help: --env-timeout SECONDS sets how long hpdc waits",
                d.as_secs_f64()
            ),
            Closed => write!(f, "the connection was closed"),
            LineTooLong { limit } => write!(f, "a reply line is longer than {limit} bytes"),
            AlreadyFailed => write!(f, "an earlier exchange failed"),
        }
    }
}

impl std::error::Error for EnvError {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quotes_are_one_line_and_bounded() {
        assert_eq!(quote("a\nb\"c"), "a\\nb\"c");
        let long = "x".repeat(500);
        let q = quote(&long);
        assert_eq!(q.chars().count(), QUOTE_CHARS + 1);
        assert!(q.ends_with('…'));
    }

    #[test]
    fn an_error_names_the_environment_and_the_exchange() {
        let e = EnvError {
            env: "python3 world.py".into(),
            exchange: "step `grind` (episode 2, step 5)".into(),
            kind: EnvErrorKind::NotAnObject {
                line: "grinding...".into(),
            },
        };
        let text = e.to_string();
        assert!(text.starts_with(
            "environment `python3 world.py` failed at step `grind` (episode 2, step 5): \
             it printed a line that is not a JSON object: `grinding...`"
        ));
    }
}
