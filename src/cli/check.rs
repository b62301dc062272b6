//! `hpdc check` (shared/design/cli.md): parse and check files, print every
//! diagnostic and nothing else.
//!
//! What it must never do: stop at the first file or the first error, or
//! print anything but diagnostics.

use crate::check::{self, MessageFormat};
use std::path::PathBuf;

/// Arguments of `hpdc check`.
#[derive(clap::Args, Debug)]
#[command(after_help = "\
Examples:
  hpdc check examples/crafting.hpd
  hpdc check --message-format json examples/*.hpd | jq .code

Exit status: 0 when there are no errors (warnings allowed), 1 when there are.
Human reports go to stderr (colour only on a terminal, never with NO_COLOR);
JSON goes to stdout, one object per diagnostic per line, with the fields
code, severity, message, file, line, column, span {start, end}, help, labels.")]
pub struct Args {
    /// The .hpd files to check; each is checked with the files it `use`s.
    #[arg(required = true, value_name = "FILE")]
    pub files: Vec<PathBuf>,
    /// How to print diagnostics.
    #[arg(long, value_enum, default_value_t = MessageFormat::Human)]
    pub message_format: MessageFormat,
}

pub fn run(args: Args) -> u8 {
    let (sources, diagnostics) = check::check_paths_then_exit(&args.files);
    check::emit(&diagnostics.0, &sources, args.message_format);
    if diagnostics.has_errors() {
        super::exit::INPUT
    } else {
        super::exit::OK
    }
}
