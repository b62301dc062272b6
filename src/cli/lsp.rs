//! `hpdc lsp`: the language server on standard input and output
//! (`crate::lsp`; editors start it, see README "Editors").
//!
//! What it must never do: write anything but protocol messages on stdout
//! (the editor reads it as the protocol), or exit 0 after a client that
//! left without `shutdown` (the protocol's exit code is then 1).

use super::args::SourceArgs;
use super::error::CliError;
use super::out;

/// Arguments of `hpdc lsp`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Editors start it themselves; see README, \"Editors\" (VS Code, Neovim, Helix)."
)]
pub struct Args {
    /// Accepted for editors that pass it; stdio is the only transport.
    #[arg(long)]
    pub stdio: bool,
    #[command(flatten)]
    pub source: SourceArgs,
}

pub fn run(a: Args) -> Result<(), CliError> {
    let options = crate::lsp::Options {
        load: a.source.options(),
    };
    let input = std::io::BufReader::new(std::io::stdin());
    let mut output = out::protocol_stdout();
    if crate::lsp::serve(input, &mut output, options) {
        Ok(())
    } else {
        Err(CliError::input(
            "hpd::lsp_no_shutdown",
            "the client ended the session without `shutdown`",
        ))
    }
}
