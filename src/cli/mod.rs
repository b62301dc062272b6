//! The `hpdc` command line (contract: shared/design/cli.md).
//!
//! What it is for: turning arguments into calls on the library and results
//! into reports and exit codes. Each subcommand lives in its own file with
//! its own `Args`.
//!
//! What it must never do: panic on user input, print in hash order, or hold
//! logic the library should own (a command is glue: load, call, report).

use clap::{Parser, Subcommand};
use std::process::ExitCode;

pub mod bench;
pub mod check;
pub mod env;
pub mod explain;
pub mod fmt;
pub mod gen;
pub mod graph;
pub mod lower;
pub mod plan;
pub mod run;

/// Exit codes of every subcommand (shared/design/cli.md).
pub mod exit {
    /// Success (for `run`: the goal was reached).
    pub const OK: u8 = 0;
    /// The input has errors, or `fmt --check` found differences.
    pub const INPUT: u8 = 1;
    /// Usage error.
    pub const USAGE: u8 = 2;
    /// `run` finished but did not reach the goal.
    pub const GOAL_NOT_REACHED: u8 = 3;
    /// The external environment failed.
    pub const ENVIRONMENT: u8 = super::env::ENVIRONMENT_FAILED;
}

#[derive(Parser, Debug)]
#[command(
    name = "hpdc",
    version,
    about = "Compile, check and run .hpd planning domains: hierarchical planning and \
             skill learning from curriculum (Morere, Ott, Ramos, RA-L 2019)",
    propagate_version = true
)]
pub struct Cli {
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
    Run(run::Args),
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
}

pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() {
                exit::USAGE
            } else {
                exit::OK
            };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let code = match cli.command {
        Command::Check(a) => check::run(a),
        Command::Fmt(a) => fmt::run(a),
        Command::Lower(a) => lower::run(a),
        Command::Plan(a) => plan::run(a),
        Command::Run(a) => run::run(a),
        Command::Explain(a) => explain::run(a),
        Command::Graph(a) => graph::run(a),
        Command::Gen(a) => gen::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Env(a) => env::run(a),
    };
    ExitCode::from(code)
}

/// Print a usage error the way clap does and return the usage exit code.
pub fn usage_error(msg: impl std::fmt::Display) -> u8 {
    eprintln!("error: {msg}");
    exit::USAGE
}
