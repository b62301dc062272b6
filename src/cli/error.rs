//! The command line's one error type, and its exit codes
//! (shared/design/cli.md).
//!
//! What it is for: every command returns `Result<(), CliError>`; `main`
//! renders the error once ([`render`]) and exits with [`CliError::code`].
//! Errors that come from a file are diagnostics (code, span, help) and
//! render as `hpdc check` renders them, as JSON lines with
//! `--message-format json`.
//!
//! What it must never do: print anything itself before `main` asks, or
//! give two errors the same exit code when the contract tells them apart.

use super::out::{self, Stream};
use crate::check::report::Emitter;
use crate::check::MessageFormat;
use crate::lower::Failure;
use crate::outfile::WriteError;
use crate::sim::SimError;
use std::io;

/// Exit codes of every subcommand (shared/design/cli.md).
pub mod exit {
    /// Success (for `run` and `plan`: the goal was reached).
    pub const OK: u8 = 0;
    /// The input has errors, `fmt --check` found differences, or output
    /// could not be written.
    pub const INPUT: u8 = 1;
    /// Usage error.
    pub const USAGE: u8 = 2;
    /// `run` or `plan` finished but did not reach the goal.
    pub const GOAL_NOT_REACHED: u8 = 3;
    /// The external environment of `run --env` failed.
    pub const ENVIRONMENT: u8 = 4;
    /// A closed output pipe ended the program: 128 + SIGPIPE, the status a
    /// shell reports for `cat` in the same place.
    pub const CLOSED_PIPE: u8 = 141;
    /// Ctrl-C stopped `run`: 128 + SIGINT, as a shell reports it.
    pub const INTERRUPTED: u8 = 130;
}

/// Why a command did not succeed.
#[derive(Debug)]
pub enum CliError {
    /// Diagnostics from files (errors, and any warnings with them); `then`
    /// is closing text for human output, printed as it is after them
    /// ("error: x.hpd has 1 syntax error; not formatted", `check`'s
    /// summary).
    Diagnostics {
        failure: Box<Failure>,
        then: Option<String>,
    },
    /// The input is wrong where no file position says so (a file that
    /// cannot be read at all, a domain with no goal given none).
    Input {
        code: &'static str,
        message: String,
        help: Option<String>,
        /// The file it is about, when there is one (for JSON's `file`).
        file: Option<String>,
    },
    /// The command line asks for something that cannot be done.
    Usage(String),
    /// The command ran to the end and its report is printed, but the goal
    /// was not reached.
    GoalNotReached,
    /// The external environment failed (`run --env`): how, in words.
    Environment(String),
    /// `fmt --check` found files that differ (their diffs are printed).
    Differences,
    /// A file could not be written; nothing was.
    Write(WriteError),
    /// stdout or stderr could not be written (not a closed pipe).
    Output { stream: Stream, source: io::Error },
    /// stdout or stderr is a closed pipe: end quietly.
    ClosedPipe,
    /// Several files' errors, in order (`fmt A B C`).
    Several(Vec<CliError>),
    /// An error of a command whose exit 1 means "the inputs differ"
    /// (`hpdc diff`, as diff(1)): rendered as the error it holds, exit 2.
    Trouble(Box<CliError>),
    /// Ctrl-C stopped the run (`cli::interrupt`): what was kept, in words.
    Interrupted(String),
    /// `run` or `plan` was asked for a goal no sequence of skills reaches
    /// from the start (`hpd::unreachable_goal`, the chain `explain`
    /// prints): rendered as those diagnostics, exit 3 — the run cannot
    /// reach its goal, which is what 3 says (issue #17, "Bad input").
    GoalUnreachable(Box<Failure>),
}

impl CliError {
    pub fn usage(message: impl Into<String>) -> CliError {
        CliError::Usage(message.into())
    }

    pub fn input(code: &'static str, message: impl Into<String>) -> CliError {
        CliError::Input {
            code,
            message: message.into(),
            help: None,
            file: None,
        }
    }

    pub fn with_help(mut self, text: impl Into<String>) -> CliError {
        if let CliError::Input { help, .. } = &mut self {
            *help = Some(text.into());
        }
        self
    }

    /// Name the file an input error is about.
    pub fn in_file(mut self, name: &str) -> CliError {
        if let CliError::Input { file, .. } = &mut self {
            *file = Some(name.to_string());
        }
        self
    }

    /// For `run` and `plan`: diagnostics that are only
    /// `hpd::unreachable_goal` errors become [`CliError::GoalUnreachable`];
    /// anything else is returned as it is.
    pub fn unreachable_goal_is_not_reached(self) -> CliError {
        use crate::check::{codes, Severity};
        match self {
            CliError::Diagnostics {
                failure,
                then: None,
            } if failure
                .diagnostics
                .0
                .iter()
                .filter(|d| d.severity == Severity::Error)
                .all(|d| d.code == codes::UNREACHABLE_GOAL)
                && failure
                    .diagnostics
                    .0
                    .iter()
                    .any(|d| d.code == codes::UNREACHABLE_GOAL) =>
            {
                CliError::GoalUnreachable(failure)
            }
            other => other,
        }
    }

    pub fn diagnostics(failure: Failure) -> CliError {
        CliError::Diagnostics {
            failure: Box::new(failure),
            then: None,
        }
    }

    /// The exit code (shared/design/cli.md, "Exit codes").
    pub fn code(&self) -> u8 {
        match self {
            CliError::Diagnostics { .. }
            | CliError::Input { .. }
            | CliError::Differences
            | CliError::Write(_)
            | CliError::Output { .. } => exit::INPUT,
            CliError::Usage(_) => exit::USAGE,
            CliError::GoalNotReached | CliError::GoalUnreachable(_) => exit::GOAL_NOT_REACHED,
            CliError::Environment(_) => exit::ENVIRONMENT,
            CliError::ClosedPipe => exit::CLOSED_PIPE,
            CliError::Interrupted(_) => exit::INTERRUPTED,
            CliError::Several(all) => all.iter().map(CliError::code).max().unwrap_or(exit::OK),
            CliError::Trouble(inner) => match inner.code() {
                exit::CLOSED_PIPE => exit::CLOSED_PIPE,
                _ => exit::USAGE,
            },
        }
    }
}

/// A simulator error after the checks (which refuse `pre ?` without an
/// environment, with a diagnostic): the external environment's failure
/// (exit 4), or else a bug, reported as an input error rather than a panic.
impl From<SimError> for CliError {
    fn from(e: SimError) -> CliError {
        match e {
            SimError::Environment(_) => CliError::Environment(e.to_string()),
            other => CliError::input("hpd::simulation_failed", other.to_string()),
        }
    }
}

impl From<WriteError> for CliError {
    fn from(e: WriteError) -> CliError {
        CliError::Write(e)
    }
}

/// Print `e` the one way: diagnostics through the one renderer
/// (`emitter`: JSON lines on stdout with `--message-format json`, capped
/// human reports on stderr), everything else as one `error:` line with its
/// help on stderr. Returns the exit code. When printing the error fails,
/// that failure is said instead (a full stdout: one line on stderr) and the
/// exit code is the larger of the two (a closed pipe: quietly, 141).
pub fn render(e: &CliError, emitter: &Emitter) -> u8 {
    match render_inner(e, emitter) {
        Ok(()) => e.code(),
        Err(failed) => {
            let _ = render_inner(&failed, emitter);
            e.code().max(failed.code())
        }
    }
}

fn line(message: &str, help: Option<&str>) -> Result<(), CliError> {
    let mut text = format!("error: {message}\n");
    if let Some(h) = help {
        text.push_str(&format!("  help: {h}\n"));
    }
    out::write(Stream::Stderr, text.as_bytes())
}

fn render_inner(e: &CliError, emitter: &Emitter) -> Result<(), CliError> {
    match e {
        CliError::GoalUnreachable(failure) => {
            out::diagnostics(emitter, &failure.diagnostics.0, &failure.sources)
        }
        CliError::Diagnostics { failure, then } => {
            out::diagnostics(emitter, &failure.diagnostics.0, &failure.sources)?;
            match then {
                Some(t) if emitter.format == MessageFormat::Human => {
                    out::write(Stream::Stderr, t.as_bytes())
                }
                _ => Ok(()),
            }
        }
        CliError::Input {
            code,
            message,
            help,
            file,
        } => match emitter.format {
            MessageFormat::Json => {
                let v = serde_json::json!({
                    "code": code,
                    "severity": "error",
                    "message": message,
                    "file": file,
                    "line": null,
                    "column": null,
                    "span": null,
                    "help": help,
                    "labels": [],
                });
                out::stdout(&format!("{v}\n"))
            }
            MessageFormat::Human => {
                let mut text = format!("error[{code}]: {message}\n");
                if let Some(h) = help {
                    text.push_str(&format!("  help: {h}\n"));
                }
                out::write(Stream::Stderr, text.as_bytes())
            }
        },
        CliError::Usage(m) => line(m, None),
        // The message names the environment and says how it failed.
        CliError::Environment(m) => line(m, None),
        CliError::Interrupted(m) => line(m, None),
        CliError::Write(w) => line(&w.to_string(), Some(w.help())),
        CliError::Output { stream, source } => {
            // Saying so on the stream that failed may fail again; stderr is
            // the only place left either way.
            line(&format!("cannot write {}: {source}", stream.name()), None)
        }
        CliError::GoalNotReached | CliError::Differences | CliError::ClosedPipe => Ok(()),
        CliError::Several(all) => {
            for e in all {
                render_inner(e, emitter)?;
            }
            Ok(())
        }
        CliError::Trouble(inner) => render_inner(inner, emitter),
    }
}
