//! `hpdc fmt` (shared/design/cli.md): rewrite files in canonical form.
//!
//! What it is for: glue between the command line and
//! [`crate::format::format_source`]: read, format, write back atomically,
//! or only report (`--check`), or filter stdin to stdout (`-`).
//!
//! What it must never do: lose a user's file (writes go to a temporary
//! file in the same directory, then rename over the original, keeping its
//! permissions), write a file that has syntax errors, or panic on input.

use crate::format;
use crate::syntax::SyntaxError;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// Arguments of `hpdc fmt`.
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:\n  \
    hpdc fmt examples/*.hpd          rewrite the files in canonical form\n  \
    hpdc fmt --check examples/*.hpd  list the files that are not canonical (exit 1)\n  \
    hpdc fmt - < in.hpd > out.hpd    format stdin to stdout")]
pub struct Args {
    /// Input files; `-` reads stdin and writes the result to stdout.
    #[arg(required = true, value_name = "FILE")]
    pub files: Vec<PathBuf>,
    /// Do not write anything: print the files that are not in canonical
    /// form and exit with 1 if there are any.
    #[arg(long)]
    pub check: bool,
}

pub fn run(args: Args) -> u8 {
    let mut code = super::exit::OK;
    for path in &args.files {
        let result = if path.as_os_str() == "-" {
            stdin(args.check)
        } else {
            file(path, args.check)
        };
        if let Err(()) = result {
            code = super::exit::INPUT;
        }
    }
    code
}

/// `Err(())`: the file had errors or differs under `--check`; the reason
/// has been printed.
fn stdin(check: bool) -> Result<(), ()> {
    let mut bytes = Vec::new();
    if let Err(e) = std::io::stdin().read_to_end(&mut bytes) {
        eprintln!("error: cannot read stdin: {e}");
        return Err(());
    }
    let src = decode("<stdin>", &bytes)?;
    let out = formatted("<stdin>", &src)?;
    if check {
        if out != src {
            println!("<stdin>");
            return Err(());
        }
        return Ok(());
    }
    let mut stdout = std::io::stdout().lock();
    if let Err(e) = stdout
        .write_all(out.as_bytes())
        .and_then(|_| stdout.flush())
    {
        eprintln!("error: cannot write stdout: {e}");
        return Err(());
    }
    Ok(())
}

fn file(path: &Path, check: bool) -> Result<(), ()> {
    let name = path.display().to_string();
    if path.is_dir() {
        eprintln!("error: {name} is a directory; give the .hpd files in it");
        return Err(());
    }
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("error: cannot read {name}: {e}");
            return Err(());
        }
    };
    let src = decode(&name, &bytes)?;
    let out = formatted(&name, &src)?;
    if out == src {
        return Ok(());
    }
    if check {
        println!("{name}");
        return Err(());
    }
    if let Err(e) = write_atomically(path, out.as_bytes()) {
        eprintln!("error: cannot write {name}: {e}");
        return Err(());
    }
    Ok(())
}

fn decode(name: &str, bytes: &[u8]) -> Result<String, ()> {
    match std::str::from_utf8(bytes) {
        Ok(s) => Ok(s.to_string()),
        Err(e) => {
            eprintln!(
                "error: {name} is not UTF-8 (invalid byte at offset {}); .hpd files are UTF-8",
                e.valid_up_to()
            );
            Err(())
        }
    }
}

fn formatted(name: &str, src: &str) -> Result<String, ()> {
    format::format_source(src).map_err(|errors| {
        eprint!("{}", render(name, src, &errors));
        eprintln!(
            "error: {name} has {} syntax error{}; not formatted",
            errors.len(),
            if errors.len() == 1 { "" } else { "s" }
        );
    })
}

/// Render syntax errors with the one renderer (`check::report`), the way
/// `hpdc check` shows them.
pub fn render(name: &str, src: &str, errors: &[SyntaxError]) -> String {
    let mut sources = crate::check::SourceMap::new();
    let file = sources.add_virtual(name, src);
    let diagnostics: Vec<crate::check::Diagnostic> = errors
        .iter()
        .map(|e| crate::check::Diagnostic::from_miette(file, e))
        .collect();
    let emitter = crate::check::report::Emitter::new(crate::check::MessageFormat::Human);
    let mut out = Vec::new();
    let _ = emitter.write(&mut out, &diagnostics, &sources);
    String::from_utf8_lossy(&out).into_owned() + "\n"
}

/// Write `bytes` to `path` through a temporary file in the same directory
/// and a rename, so the file is either the old or the new text, never a
/// mix; the original's permissions are kept.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let file_name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "file".into());
    let tmp = dir.join(format!(".{file_name}.hpdc-fmt-{}.tmp", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        if let Ok(meta) = std::fs::metadata(path) {
            std::fs::set_permissions(&tmp, meta.permissions())?;
        }
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
