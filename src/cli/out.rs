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
use crate::check::report::Emitter;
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

/// A line on stderr that is part of a command's normal output (`hpdc
/// env`'s log); dropped with `--quiet`.
pub fn status(text: &str) -> Result<(), CliError> {
    if verbosity() == Verbosity::Quiet {
        return Ok(());
    }
    write(Stream::Stderr, format!("{text}\n").as_bytes())
}

/// stdout as a byte stream for a protocol (`hpdc env` speaks the
/// environment protocol on it), buffered. Its writes return `io::Error`s to
/// the protocol code; [`failed`] turns one into the command's error.
pub fn protocol_stdout() -> io::BufWriter<io::StdoutLock<'static>> {
    io::BufWriter::new(io::stdout().lock())
}

/// Whether progress is written as lines: `--verbose` (per
/// shared/design/cli.md, a command says nothing per step or goal when
/// piped unless asked to). On a terminal without `--verbose` the progress
/// is a [`bar`] instead.
pub fn progress_lines() -> bool {
    verbosity() == Verbosity::Verbose
}

/// A progress line on stderr, only when [`progress_lines`].
pub fn progress_line(text: &str) -> Result<(), CliError> {
    if !progress_lines() {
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

/// Diagnostics through the one renderer ([`Emitter::write`]) on the stream
/// their format goes to (JSON: stdout; human: stderr, capped as the emitter
/// says).
pub fn diagnostics(
    emitter: &Emitter,
    diagnostics: &[Diagnostic],
    sources: &SourceMap,
) -> Result<(), CliError> {
    if diagnostics.is_empty() {
        return Ok(());
    }
    let (stream, result) = match emitter.format {
        MessageFormat::Json => (
            Stream::Stdout,
            emitter.write(&mut io::stdout().lock(), diagnostics, sources),
        ),
        MessageFormat::Human => (
            Stream::Stderr,
            emitter.write(&mut io::stderr().lock(), diagnostics, sources),
        ),
    };
    result.map(|_| ()).map_err(|e| failed(stream, e))
}

/// Warnings (never with `--quiet`).
pub fn warnings(
    emitter: &Emitter,
    warnings: &[Diagnostic],
    sources: &SourceMap,
) -> Result<(), CliError> {
    if verbosity() == Verbosity::Quiet {
        return Ok(());
    }
    diagnostics(emitter, warnings, sources)
}

/// Whether progress may be drawn as a bar: stderr is a terminal and the
/// user asked for neither quiet nor progress lines.
pub fn bar_wanted() -> bool {
    verbosity() == Verbosity::Normal && io::stderr().is_terminal()
}

/// A progress bar of `len` `units` (`goals`, `runs`) on stderr, with the
/// elapsed time and an estimate of the time left, or a hidden one when
/// [`bar_wanted`] is false. indicatif ignores write errors on its target,
/// so a full or closed stderr cannot make it panic.
pub fn bar(len: u64, units: &str) -> indicatif::ProgressBar {
    if !bar_wanted() {
        return indicatif::ProgressBar::hidden();
    }
    let b = indicatif::ProgressBar::with_draw_target(
        Some(len),
        indicatif::ProgressDrawTarget::stderr(),
    );
    // `units` is ours, never the user's: no braces to break the template.
    let template =
        format!("[{{elapsed_precise}}] {{wide_bar}} {{pos}}/{{len}} {units} (about {{eta}} left)");
    b.set_style(
        indicatif::ProgressStyle::with_template(&template)
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    b
}
