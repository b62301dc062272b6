//! The command line's only way to stdout and stderr.
//!
//! What it is for: every byte a command prints goes through here, so that
//! a write error is a value ([`CliError::ClosedPipe`] for a closed pipe,
//! [`CliError::Output`] otherwise) and never a panic (`println!` panics on
//! EPIPE and ENOSPC), and so that `--quiet` and `--verbose` mean the same in
//! every command. Progress bars (indicatif) are drawn here too, and only
//! on a terminal.
//!
//! What it must never do: ignore a write error, or print a result in hash
//! order (callers hand it finished text).

use super::error::CliError;
use crate::check::{Diagnostic, MessageFormat, SourceMap};
use std::io::{self, IsTerminal as _, Write};
use std::sync::atomic::{AtomicU8, Ordering};

/// How much a command says beyond its result and its errors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Verbosity {
    /// `--quiet`: results and errors only (no warnings, no progress).
    Quiet = 0,
    Normal = 1,
    /// `--verbose`: also progress lines when not on a terminal, and notes.
    Verbose = 2,
}

static VERBOSITY: AtomicU8 = AtomicU8::new(Verbosity::Normal as u8);

/// Set once by `main` from `--quiet` / `--verbose`.
pub fn set_verbosity(v: Verbosity) {
    VERBOSITY.store(v as u8, Ordering::Relaxed);
}

pub fn verbosity() -> Verbosity {
    match VERBOSITY.load(Ordering::Relaxed) {
        0 => Verbosity::Quiet,
        2 => Verbosity::Verbose,
        _ => Verbosity::Normal,
    }
}

/// Which stream a failed write was to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stream {
    Stdout,
    Stderr,
}

impl Stream {
    pub fn name(self) -> &'static str {
        match self {
            Stream::Stdout => "standard output",
            Stream::Stderr => "standard error",
        }
    }
}

/// A write error as the command line reports it.
pub fn failed(stream: Stream, e: io::Error) -> CliError {
    if e.kind() == io::ErrorKind::BrokenPipe {
        CliError::ClosedPipe
    } else {
        CliError::Output { stream, source: e }
    }
}

/// Write `bytes` to `stream` and flush.
pub fn write(stream: Stream, bytes: &[u8]) -> Result<(), CliError> {
    let result = match stream {
        Stream::Stdout => {
            let mut o = io::stdout().lock();
            o.write_all(bytes).and_then(|_| o.flush())
        }
        Stream::Stderr => {
            let mut e = io::stderr().lock();
            e.write_all(bytes).and_then(|_| e.flush())
        }
    };
    result.map_err(|e| failed(stream, e))
}

/// The command's result on stdout.
pub fn stdout(text: &str) -> Result<(), CliError> {
    write(Stream::Stdout, text.as_bytes())
}

/// A line on stderr that is part of the normal output (progress when
/// piped); dropped with `--quiet`.
pub fn progress_line(text: &str) -> Result<(), CliError> {
    if verbosity() == Verbosity::Quiet {
        return Ok(());
    }
    write(Stream::Stderr, format!("{text}\n").as_bytes())
}

/// A line on stderr only with `--verbose`.
pub fn note(text: &str) -> Result<(), CliError> {
    if verbosity() < Verbosity::Verbose {
        return Ok(());
    }
    write(Stream::Stderr, format!("note: {text}\n").as_bytes())
}

/// Diagnostics on the stream their format goes to (JSON: stdout; human:
/// stderr).
pub fn diagnostics(
    diagnostics: &[Diagnostic],
    sources: &SourceMap,
    format: MessageFormat,
) -> Result<(), CliError> {
    if diagnostics.is_empty() {
        return Ok(());
    }
    let (stream, result) = match format {
        MessageFormat::Json => (
            Stream::Stdout,
            crate::check::report::emit_to(&mut io::stdout().lock(), diagnostics, sources, format),
        ),
        MessageFormat::Human => (
            Stream::Stderr,
            crate::check::report::emit_to(&mut io::stderr().lock(), diagnostics, sources, format),
        ),
    };
    result.map_err(|e| failed(stream, e))
}

/// Warnings (never with `--quiet`).
pub fn warnings(
    warnings: &[Diagnostic],
    sources: &SourceMap,
    format: MessageFormat,
) -> Result<(), CliError> {
    if verbosity() == Verbosity::Quiet {
        return Ok(());
    }
    diagnostics(warnings, sources, format)
}

/// Whether progress may be drawn as a bar: stderr is a terminal and the
/// user did not ask for quiet.
pub fn bar_wanted() -> bool {
    verbosity() > Verbosity::Quiet && io::stderr().is_terminal()
}

/// A progress bar of `len` steps on stderr, or a hidden one when
/// [`bar_wanted`] is false. indicatif ignores write errors on its target,
/// so a full or closed stderr cannot make it panic.
pub fn bar(len: u64, template: &str) -> indicatif::ProgressBar {
    if !bar_wanted() {
        return indicatif::ProgressBar::hidden();
    }
    let b = indicatif::ProgressBar::with_draw_target(
        Some(len),
        indicatif::ProgressDrawTarget::stderr(),
    );
    b.set_style(
        indicatif::ProgressStyle::with_template(template)
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    b
}
