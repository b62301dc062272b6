//! The `hpdc` command line (contract: shared/design/cli.md).
//!
//! What it is for: turning arguments into calls on the library and results
//! into reports and exit codes. Each subcommand lives in its own file with
//! its own `Args` and returns `Result<(), CliError>`; [`main`] renders the
//! error once and exits with its code. Output goes through [`out`], files
//! are written through [`crate::outfile`].
//!
//! What it must never do: panic on user input or on a closed or full
//! output, print in hash order, or hold logic the library should own (a
//! command is glue: load, call, report).

use crate::check::report::Emitter;
use crate::check::MessageFormat;
use clap::{CommandFactory as _, Parser, Subcommand};
use std::process::ExitCode;

pub mod args;
pub mod bench;
pub mod check;
pub mod diff;
pub mod docs;
pub mod env;
pub mod error;
pub mod explain;
pub mod fmt;
pub mod gen;
pub mod graph;
pub mod interrupt;
pub mod learn;
pub mod load;
pub mod lower;
pub mod lsp;
pub mod memory;
pub mod out;
pub mod pddl;
pub mod plan;
pub mod record;
pub mod run;

pub use error::{exit, CliError};

#[derive(Parser, Debug)]
#[command(
    name = "hpdc",
    version,
    about = "Compile, check and run .hpd planning domains: hierarchical planning and \
             skill learning from curriculum (Morere, Ott, Ramos, RA-L 2019)",
    propagate_version = true,
    after_help = "Exit status: 0 success; 1 the input has errors (or `fmt --check` found \
                  differences, or output could not be written); 2 usage error; 3 `run` or \
                  `plan` did not reach the goal; 4 the external environment failed; 130 Ctrl-C \
                  stopped `run`; 141 a closed output pipe ended the program."
)]
pub struct Cli {
    /// Print only results and errors: no warnings, no progress.
    #[arg(long, short, global = true, conflicts_with = "verbose")]
    pub quiet: bool,
    /// Also print progress when not on a terminal, and notes on what was
    /// done.
    #[arg(long, short, global = true)]
    pub verbose: bool,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Parse and check .hpd files; print every diagnostic.
    Check(check::Args),
    /// Rewrite .hpd files in canonical form.
    Fmt(fmt::Args),
    /// Print the compiled IR of a file.
    Lower(lower::Args),
    /// Plan from the start state with known conditions, without executing.
    Plan(plan::Args),
    /// Train on the curriculum, then solve the goal in a test episode.
    // Boxed: its many flags make it much the largest variant.
    Run(Box<run::Args>),
    /// What do I need for GOAL? The chain of conditions from the start state.
    Explain(explain::Args),
    /// The skill dependency graph as Graphviz DOT.
    Graph(graph::Args),
    /// Generate domains.
    Gen(gen::Args),
    /// The paper's comparison table: methods × domains × seeds.
    Bench(bench::Args),
    /// Serve a file's simulator over the environment protocol.
    Env(env::Args),
    /// Semantic diff of two skill libraries or domains (exit 1 when they
    /// differ).
    Diff(diff::Args),
    /// The language server for editors, on stdin and stdout.
    Lsp(lsp::Args),
    /// Read another format into a `.hpd` domain (`import pddl`).
    Import(pddl::ImportArgs),
    /// Write a `.hpd` domain in another format (`export pddl`, `export hddl`).
    Export(pddl::ExportArgs),
    /// Learn conditions (and skills) offline from interaction logs.
    Learn(learn::Args),
    /// Print a shell completion script.
    Completions(docs::CompletionsArgs),
    /// Print the manual page (roff), or write one per command.
    Man(docs::ManArgs),
}

impl Command {
    /// How the command's error is rendered: the diagnostics format it was
    /// asked for (or its JSON output implies) and the report cap; human
    /// for the commands that read no files.
    fn emitter(&self) -> Emitter {
        match self {
            Command::Check(a) => a.diagnostics.emitter(),
            Command::Fmt(a) => a.diagnostics.emitter(),
            Command::Lower(a) => a.diagnostics.emitter(),
            Command::Plan(a) => a.diagnostics.emitter(),
            Command::Run(a) => a.diagnostics.emitter_or(a.error_format()),
            Command::Explain(a) => a.diagnostics.emitter(),
            Command::Graph(a) => a.diagnostics.emitter(),
            Command::Bench(a) => a.diagnostics.emitter_or(a.error_format()),
            Command::Env(a) => a.diagnostics.emitter(),
            Command::Diff(a) => a.diagnostics.emitter(),
            Command::Import(a) => a.diagnostics().emitter(),
            Command::Export(a) => a.diagnostics().emitter(),
            Command::Learn(a) => a.diagnostics.emitter_or(a.error_format()),
            Command::Gen(_) | Command::Lsp(_) | Command::Completions(_) | Command::Man(_) => {
                Emitter::new(MessageFormat::Human)
            }
        }
    }
}

/// The clap command, for completions and the manual.
pub fn command() -> clap::Command {
    // The profile-dependent defaults are generated from the profile table.
    Cli::command()
        .mut_subcommand("run", args::with_profile_defaults)
        .mut_subcommand("plan", args::with_profile_defaults)
        .mut_subcommand("bench", args::with_profile_defaults)
}

pub fn main() -> ExitCode {
    let parsed = command()
        .try_get_matches_from(std::env::args_os())
        .and_then(|m| <Cli as clap::FromArgMatches>::from_arg_matches(&m));
    let cli = match parsed {
        Ok(c) => c,
        Err(e) => {
            // --help and --version are "errors" that print to stdout.
            let (stream, code) = if e.use_stderr() {
                (out::Stream::Stderr, exit::USAGE)
            } else {
                (out::Stream::Stdout, exit::OK)
            };
            let styled = e.render();
            let colour = match stream {
                out::Stream::Stderr => crate::check::report::colour_wanted(),
                out::Stream::Stdout => {
                    use std::io::IsTerminal as _;
                    !std::env::var_os("NO_COLOR").is_some_and(|v| !v.is_empty())
                        && std::io::stdout().is_terminal()
                }
            };
            let text = if colour {
                styled.ansi().to_string()
            } else {
                styled.to_string()
            };
            return ExitCode::from(match out::write(stream, text.as_bytes()) {
                Ok(()) => code,
                Err(err) => code.max(err.code()),
            });
        }
    };
    out::set_verbosity(if cli.quiet {
        out::Verbosity::Quiet
    } else if cli.verbose {
        out::Verbosity::Verbose
    } else {
        out::Verbosity::Normal
    });
    let emitter = cli.command.emitter();
    let result = match cli.command {
        Command::Check(a) => check::run(a),
        Command::Fmt(a) => fmt::run(a),
        Command::Lower(a) => lower::run(a),
        Command::Plan(a) => plan::run(a),
        Command::Run(a) => run::run(*a),
        Command::Explain(a) => explain::run(a),
        Command::Graph(a) => graph::run(a),
        Command::Gen(a) => gen::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Env(a) => env::run(a),
        Command::Diff(a) => diff::run(a),
        Command::Lsp(a) => lsp::run(a),
        Command::Import(a) => pddl::import(a),
        Command::Export(a) => pddl::export(a),
        Command::Learn(a) => learn::run(a),
        Command::Completions(a) => docs::completions(a),
        Command::Man(a) => docs::man(a),
    };
    ExitCode::from(match result {
        Ok(()) => exit::OK,
        Err(e) => error::render(&e, &emitter),
    })
}
