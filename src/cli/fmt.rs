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
use crate::check::{codes, Diagnostic, FileId, SourceMap};
use crate::format;
use crate::lower::Failure;
use crate::syntax::ast::Span;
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
    std::io::stdin().read_to_end(&mut bytes).map_err(|e| {
        CliError::input(
            codes::UNREADABLE,
            format!("cannot read standard input: {e}"),
        )
    })?;
    let src = decode("<stdin>", &bytes)?;
    let formatted = formatted("<stdin>", &src)?;
    if check {
        return report_difference("<stdin>", &src, &formatted);
    }
    out::stdout(&formatted)
}

fn unreadable(name: &str, why: &str) -> CliError {
    CliError::input(codes::UNREADABLE, format!("cannot read `{name}`: {why}")).in_file(name)
}

fn file(path: &Path, check: bool) -> Result<(), CliError> {
    let name = path.display().to_string();
    let meta = std::fs::metadata(path).map_err(|e| {
        let why = match e.kind() {
            std::io::ErrorKind::NotFound => "no such file".to_string(),
            std::io::ErrorKind::PermissionDenied => "permission denied".to_string(),
            _ => e.to_string(),
        };
        unreadable(&name, &why)
    })?;
    if meta.is_dir() {
        return Err(unreadable(&name, "it is a directory").with_help("give the .hpd files in it"));
    }
    if !meta.is_file() {
        // Reading a device or FIFO may never end, and writing one back in
        // place means nothing.
        return Err(unreadable(&name, "it is not a regular file")
            .with_help("to format a stream, use `hpdc fmt - < FILE`"));
    }
    let bytes = std::fs::read(path).map_err(|e| unreadable(&name, &e.to_string()))?;
    let src = decode(&name, &bytes)?;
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
    Err(CliError::Differences)
}

/// One diagnostic about `text`, shown as the file `name`.
fn single(name: &str, text: &str, d: impl FnOnce(FileId) -> Diagnostic) -> CliError {
    let mut sources = SourceMap::new();
    let id = sources.add_virtual(name, text);
    let mut diagnostics = crate::check::Diagnostics::new();
    diagnostics.push(d(id));
    CliError::diagnostics(Failure {
        diagnostics,
        sources,
    })
}

fn decode(name: &str, bytes: &[u8]) -> Result<String, CliError> {
    match std::str::from_utf8(bytes) {
        Ok(s) => Ok(s.to_string()),
        Err(e) => {
            let offset = e.valid_up_to();
            let byte = bytes.get(offset).copied().unwrap_or(0);
            // The lossy text equals the file up to the first bad byte,
            // where it holds the three-byte U+FFFD.
            let lossy = String::from_utf8_lossy(bytes);
            let end = (offset + 3).min(lossy.len());
            Err(single(name, &lossy, |id| {
                Diagnostic::error(
                    codes::NOT_UTF8,
                    id,
                    Span::new(offset, end),
                    format!("`{name}` is not UTF-8: byte 0x{byte:02X} at offset {offset}"),
                )
                .with_label("not UTF-8")
                .with_help("save the file as UTF-8; .hpd files are UTF-8")
            }))
        }
    }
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
                "{name} has {} syntax error{}; not formatted",
                errors.len(),
                if errors.len() == 1 { "" } else { "s" }
            )),
        }
    })
}
