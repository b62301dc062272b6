//! `hpdc check` (shared/design/cli.md): parse and check files, print every
//! diagnostic and a closing summary line, nothing else.
//!
//! Also the flags every command that reads `.hpd` files shares:
//! [`SourceArgs`] (where `use` may lead) and [`ReportArgs`] (how many
//! human reports are shown), to `#[command(flatten)]` into their `Args`.
//!
//! What it must never do: stop at the first file or the first error, print
//! anything but diagnostics and the summary, or panic on a closed or full
//! output.

use crate::check::report::Emitter;
use crate::check::{self, LoadOptions, MessageFormat};
use std::io::Write;
use std::path::PathBuf;

/// Where `use` paths may lead (docs/language.md, "Project root").
#[derive(clap::Args, Debug, Clone, Default)]
pub struct SourceArgs {
    /// The project root `use` paths must stay in [default: the nearest
    /// folder at or above each file's with an `hpdc.toml`, else the file's
    /// folder].
    #[arg(long, value_name = "DIR")]
    pub root: Option<PathBuf>,
    /// Let `use` read files outside the project root.
    #[arg(long)]
    pub allow_outside_root: bool,
}

impl SourceArgs {
    /// The loader's options for these flags.
    pub fn options(&self) -> LoadOptions {
        LoadOptions {
            root: self.root.clone(),
            allow_outside_root: self.allow_outside_root,
            ..LoadOptions::default()
        }
    }
}

/// How many human reports are shown (JSON always has them all).
#[derive(clap::Args, Debug, Clone, Default)]
pub struct ReportArgs {
    /// Show at most N human reports [default: 50].
    #[arg(long, value_name = "N", conflicts_with = "all_diagnostics")]
    pub max_diagnostics: Option<usize>,
    /// Show every human report.
    #[arg(long)]
    pub all_diagnostics: bool,
}

impl ReportArgs {
    /// The emitter for `format` with these flags.
    pub fn emitter(&self, format: MessageFormat) -> Emitter {
        let mut e = Emitter::new(format);
        if self.all_diagnostics {
            e.max_shown = None;
        } else if let Some(n) = self.max_diagnostics {
            e.max_shown = Some(n);
        }
        e
    }
}

/// Arguments of `hpdc check`.
#[derive(clap::Args, Debug)]
#[command(after_help = "\
Examples:
  hpdc check examples/crafting.hpd
  hpdc check --message-format json examples/*.hpd | jq .code

Exit status: 0 when there are no errors (warnings allowed), 1 when there are.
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
    /// How to print diagnostics.
    #[arg(long, value_enum, default_value_t = MessageFormat::Human)]
    pub message_format: MessageFormat,
    #[command(flatten)]
    pub source: SourceArgs,
    #[command(flatten)]
    pub report: ReportArgs,
}

pub fn run(args: Args) -> u8 {
    let (sources, diagnostics) = check::check_paths_then_exit(&args.files, &args.source.options());
    let code = if diagnostics.has_errors() {
        super::exit::INPUT
    } else {
        super::exit::OK
    };
    let emitter = args.report.emitter(args.message_format);
    let written = emitter.emit(&diagnostics.0, &sources).and_then(|_| {
        match (args.message_format, check::report::summary(&diagnostics.0)) {
            (MessageFormat::Human, Some(line)) => {
                let mut err = std::io::stderr().lock();
                writeln!(err, "\n{line}").and_then(|_| err.flush())
            }
            _ => Ok(()),
        }
    });
    match written {
        Ok(()) => code,
        // Nobody is reading: end quietly, as `cat` does.
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => code,
        Err(e) => {
            let _ = writeln!(
                std::io::stderr(),
                "error: cannot write the diagnostics: {e}"
            );
            super::exit::INPUT
        }
    }
}
