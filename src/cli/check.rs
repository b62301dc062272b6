//! `hpdc check` (shared/design/cli.md): parse and check files, print every
//! diagnostic and a closing summary line, nothing else.
//!
//! What it must never do: stop at the first file or the first error, print
//! anything but diagnostics and the summary, or ignore a failed write (a
//! full or closed output is the command line's error, rendered once by
//! `main`).

use super::args::{Diagnostics, SourceArgs};
use super::error::CliError;
use super::out;
use crate::check::{self, MessageFormat};
use crate::lower::Failure;
use std::path::PathBuf;

/// Arguments of `hpdc check`.
#[derive(clap::Args, Debug)]
#[command(after_help = "\
Examples:
  hpdc check examples/crafting.hpd
  hpdc check --message-format json examples/*.hpd | jq .code

Exit status: 0 when there are no errors (warnings allowed), 1 when there are
(or the diagnostics could not be written).
Human reports go to stderr (colour only on a terminal, never with NO_COLOR),
at most 50 unless --max-diagnostics or --all-diagnostics says otherwise,
then a summary line (\"error: 3 errors and 1 warning in 2 files\").
JSON goes to stdout, one object per diagnostic per line (all of them), with
the fields code, severity, message, file, line, column, span {start, end},
help, labels.")]
pub struct Args {
    /// The .hpd files to check; each is checked with the files it `use`s.
    #[arg(required = true, value_name = "FILE")]
    pub files: Vec<PathBuf>,
    #[command(flatten)]
    pub diagnostics: Diagnostics,
    #[command(flatten)]
    pub source: SourceArgs,
}

pub fn run(args: Args) -> Result<(), CliError> {
    let (sources, diagnostics) = check::check_paths_then_exit(&args.files, &args.source.options());
    let emitter = args.diagnostics.emitter();
    // The summary closes human output; JSON is the objects alone.
    let summary = match emitter.format {
        MessageFormat::Human => check::report::summary(&diagnostics.0).map(|l| format!("\n{l}\n")),
        MessageFormat::Json => None,
    };
    if diagnostics.has_errors() {
        // Rendered once by `main`, as every command's errors are.
        return Err(CliError::Diagnostics {
            failure: Box::new(Failure {
                diagnostics,
                sources,
            }),
            then: summary,
        });
    }
    out::diagnostics(&emitter, &diagnostics.0, &sources)?;
    match summary {
        Some(text) => out::write(out::Stream::Stderr, text.as_bytes()),
        None => Ok(()),
    }
}
