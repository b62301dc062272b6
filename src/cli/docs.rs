//! `hpdc completions SHELL` and `hpdc man`: shell completion scripts
//! (clap_complete) and manual pages (clap_mangen), generated from the same
//! clap definitions the parser uses, so they never fall behind.
//!
//! What it must never do: write anywhere but stdout, or files under the
//! `--out` directory it was given.

use super::error::CliError;
use super::out;
use std::path::PathBuf;

/// Arguments of `hpdc completions`.
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:
  hpdc completions bash > ~/.local/share/bash-completion/completions/hpdc
  hpdc completions zsh > ~/.zfunc/_hpdc
  hpdc completions fish > ~/.config/fish/completions/hpdc.fish")]
pub struct CompletionsArgs {
    /// The shell to complete for.
    #[arg(value_enum)]
    pub shell: clap_complete::Shell,
}

/// Arguments of `hpdc man`.
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:
  hpdc man | man -l -
  hpdc man --out /usr/local/share/man/man1")]
pub struct ManArgs {
    /// Write hpdc.1 and one page per command (hpdc-run.1, ...) into this
    /// existing directory instead of printing hpdc.1 to stdout.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

pub fn completions(a: CompletionsArgs) -> Result<(), CliError> {
    let mut cmd = super::command();
    let mut buf = Vec::new();
    clap_complete::generate(a.shell, &mut cmd, "hpdc", &mut buf);
    out::write(out::Stream::Stdout, &buf)
}

fn page(cmd: clap::Command) -> Result<Vec<u8>, CliError> {
    let mut buf = Vec::new();
    clap_mangen::Man::new(cmd)
        .render(&mut buf)
        .map_err(|e| CliError::input("hpd::internal", format!("cannot render the manual: {e}")))?;
    Ok(buf)
}

pub fn man(a: ManArgs) -> Result<(), CliError> {
    let mut cmd = super::command().disable_help_subcommand(true);
    cmd.build();
    let Some(dir) = a.out else {
        return out::write(out::Stream::Stdout, &page(cmd)?);
    };
    if !dir.is_dir() {
        return Err(CliError::usage(format!(
            "--out {}: not an existing directory",
            dir.display()
        )));
    }
    // hpdc.1, hpdc-run.1, ..., hpdc-gen-random.1: every command, depth first.
    let mut todo = vec![cmd];
    while let Some(c) = todo.pop() {
        todo.extend(c.get_subcommands().filter(|s| !s.is_hide_set()).cloned());
        let file = clap_mangen::Man::new(c.clone()).get_filename();
        let path = dir.join(file);
        crate::outfile::write(&path, &page(c)?)?;
        out::note(&format!("wrote {}", path.display()))?;
    }
    Ok(())
}
