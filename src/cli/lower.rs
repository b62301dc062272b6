//! `hpdc lower`: print the compiled IR of a file, for inspection.
//!
//! What it must never do: print an IR for a file with errors.

use super::args::{Diagnostics, SourceArgs};
use super::error::CliError;
use super::load::{self, Purpose};
use super::out;
use std::path::PathBuf;

/// What `--emit` prints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Emit {
    /// The `ir::Domain`, as pretty JSON.
    #[default]
    Json,
}

/// Arguments of `hpdc lower`.
#[derive(clap::Args, Debug)]
#[command(after_help = "\
Example:
  hpdc lower examples/crafting.hpd --skills examples/crafting-expert.hpd --emit json

Prints the IR the planner and learners run on: variables, skills (conditions
in DNF as bitset cubes, composites with derived_pre, derived_effect and
side_effects), start state, curriculum and goal. Bitsets print as lists of
variable indices.")]
pub struct Args {
    /// The domain file.
    #[arg(value_name = "FILE")]
    pub file: PathBuf,
    /// A skill library for the domain (repeatable); its composites are appended.
    #[arg(long = "skills", value_name = "LIB")]
    pub skills: Vec<PathBuf>,
    /// What to print.
    #[arg(long, value_enum, default_value_t = Emit::Json)]
    pub emit: Emit,
    #[command(flatten)]
    pub diagnostics: Diagnostics,
    #[command(flatten)]
    pub source: SourceArgs,
}

pub fn run(args: Args) -> Result<(), CliError> {
    let input = load::load(
        &args.file,
        &args.skills,
        &args.source,
        &args.diagnostics,
        Purpose::Read,
    )?;
    match args.emit {
        Emit::Json => {
            let text = serde_json::to_string_pretty(&input.domain).map_err(|e| {
                CliError::input("hpd::internal", format!("cannot serialise the IR: {e}"))
            })?;
            out::stdout(&(text + "\n"))
        }
    }
}
