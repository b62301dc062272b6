//! `hpdc fmt` (shared/design/cli.md): rewrite files in canonical form.
//!
//! What it is for: glue between the command line and
//! [`crate::format::format_source`]: read, format, write back through
//! [`crate::outfile`] (atomic; a symbolic link's target is formatted and
//! the link kept; owner and mode kept; read-only and hard-linked files
//! refused), or only report with a unified diff (`--check`), or filter
//! stdin to stdout (`-`).
//!
//! What it must never do: lose a user's file, write a file that has syntax
//! errors or that is not a regular file (`/dev/stdin` is formatted with
//! `-`), or stop at the first file with an error.

use super::args::Diagnostics;
use super::error::CliError;
use super::out;
use crate::check::source::{self, ReadError};
use crate::check::{codes, Diagnostic, SourceMap, MAX_FILE_BYTES};
use crate::format;
use crate::lower::Failure;
use std::io::Read;
use std::path::{Path, PathBuf};

/// Arguments of `hpdc fmt`.
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:\n  \
    hpdc fmt examples/*.hpd          rewrite the files in canonical form\n  \
    hpdc fmt --check examples/*.hpd  print a unified diff of each file that is not canonical (exit 1)\n  \
    hpdc fmt - < in.hpd > out.hpd    format stdin to stdout\n\n\
    A file is replaced atomically (a new file renamed over it), keeping its mode and owner; \
    a symbolic link's target is formatted and the link kept. Read-only files, files with \
    more than one hard link (a rename would break the link) and files that are not regular \
    (devices, FIFOs: use `-`) are refused, and nothing is written to them.")]
pub struct Args {
    /// Input files; `-` reads stdin and writes the result to stdout.
    #[arg(required = true, value_name = "FILE")]
    pub files: Vec<PathBuf>,
    /// Do not write anything: print a unified diff of each file that is not
    /// in canonical form and exit with 1 if there are any.
    #[arg(long)]
    pub check: bool,
    #[command(flatten)]
    pub diagnostics: Diagnostics,
}

pub fn run(args: Args) -> Result<(), CliError> {
    let mut errors = Vec::new();
    for path in &args.files {
        let result = if path.as_os_str() == "-" {
            stdin(args.check)
        } else {
            file(path, args.check)
        };
        match result {
            Ok(()) => {}
            // Nobody is left to read the rest.
            Err(CliError::ClosedPipe) => return Err(CliError::ClosedPipe),
            Err(e) => errors.push(e),
        }
    }
    match errors.len() {
        0 => Ok(()),
        1 => Err(errors.remove(0)),
        _ => Err(CliError::Several(errors)),
    }
}

fn stdin(check: bool) -> Result<(), CliError> {
    let mut bytes = Vec::new();
    // A stream gets the cap a file gets (`/dev/zero` never ends).
    std::io::stdin()
        .take(MAX_FILE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| {
            CliError::input(
                codes::UNREADABLE,
                format!("cannot read standard input: {e}"),
            )
        })?;
    let read = if bytes.len() as u64 > MAX_FILE_BYTES {
        Err((
            ReadError::TooLarge {
                limit: MAX_FILE_BYTES,
            },
            String::new(),
        ))
    } else {
        source::decode(bytes)
    };
    let src = readable("<stdin>", Path::new("<stdin>"), read)?;
    let formatted = formatted("<stdin>", &src)?;
    if check {
        return report_difference("<stdin>", &src, &formatted);
    }
    out::stdout(&formatted)
}

/// The text read, or the loader's diagnostic for why it could not be read
/// (`hpd::unreadable`, `hpd::not_utf8`): files are read by the loader's
/// one function, so `fmt` refuses what `check` refuses (folders, devices,
/// FIFOs, files over 64 MiB).
fn readable(
    name: &str,
    path: &Path,
    read: Result<String, (ReadError, String)>,
) -> Result<String, CliError> {
    let (e, lossy) = match read {
        Ok(text) => return Ok(text),
        Err(failed) => failed,
    };
    let mut sources = SourceMap::new();
    let id = sources.add_virtual(name, &lossy);
    let mut d = crate::check::read_failure(&sources, id, path, &e);
    match e {
        // Writing a device or FIFO back in place means nothing.
        ReadError::NotRegular => d = d.with_help("to format a stream, use `hpdc fmt - < FILE`"),
        ReadError::Directory => d = d.with_help("give the .hpd files in it"),
        _ => {}
    }
    let mut diagnostics = crate::check::Diagnostics::new();
    diagnostics.push(d);
    Err(CliError::diagnostics(Failure {
        diagnostics,
        sources,
    }))
}

fn file(path: &Path, check: bool) -> Result<(), CliError> {
    let name = path.display().to_string();
    let src = readable(&name, path, source::read_text(path, MAX_FILE_BYTES))?;
    let formatted = formatted(&name, &src)?;
    if formatted == src {
        return Ok(());
    }
    if check {
        return report_difference(&name, &src, &formatted);
    }
    crate::outfile::write(path, formatted.as_bytes())?;
    out::note(&format!("formatted {name}"))
}

/// `--check`: the unified diff from the file to its canonical form.
fn report_difference(name: &str, src: &str, formatted: &str) -> Result<(), CliError> {
    if src == formatted {
        return Ok(());
    }
    let diff = similar::TextDiff::from_lines(src, formatted)
        .unified_diff()
        .context_radius(3)
        .header(name, &format!("{name} (formatted)"))
        .to_string();
    out::stdout(&diff)?;
    // Otherwise a CRLF file's diff shows every line removed and added again,
    // looking the same: say what differs.
    if src.contains("\r\n") {
        out::stdout("\\ the file's line endings are CRLF; the canonical form's are LF\n")?;
    }
    Err(CliError::Differences)
}

fn formatted(name: &str, src: &str) -> Result<String, CliError> {
    format::format_source(src).map_err(|errors| {
        let mut sources = SourceMap::new();
        let id = sources.add_virtual(name, src);
        let mut diagnostics = crate::check::Diagnostics::new();
        for e in &errors {
            diagnostics.push(Diagnostic::from_miette(id, e));
        }
        CliError::Diagnostics {
            failure: Box::new(Failure {
                diagnostics,
                sources,
            }),
            then: Some(format!(
                "error: {name} has {} syntax error{}; not formatted\n",
                errors.len(),
                if errors.len() == 1 { "" } else { "s" }
            )),
        }
    })
}
