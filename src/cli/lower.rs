//! `hpdc lower`: print the compiled IR of a file, for inspection.
//!
//! What it must never do: print an IR for a file with errors.

use crate::check::MessageFormat;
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
    /// How to print diagnostics.
    #[arg(long, value_enum, default_value_t = MessageFormat::Human)]
    pub message_format: MessageFormat,
}

pub fn run(args: Args) -> u8 {
    let loaded = match crate::lower::load(&args.file, &args.skills) {
        Ok(l) => l,
        Err(f) => {
            f.emit(args.message_format);
            return super::exit::INPUT;
        }
    };
    loaded.emit_warnings(args.message_format);
    match args.emit {
        Emit::Json => match serde_json::to_string_pretty(&loaded.domain) {
            Ok(s) => {
                use std::io::Write;
                let _ = writeln!(std::io::stdout().lock(), "{s}");
                super::exit::OK
            }
            Err(e) => {
                eprintln!("error: cannot serialise the IR: {e}");
                super::exit::INPUT
            }
        },
    }
}
