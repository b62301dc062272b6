//! `hpdc gen` (shared/design/cli.md): write generated domains as `.hpd`.

use super::args::{self, Semantics};
use super::error::CliError;
use super::out;
use crate::gen::{self, RandomParams};
use std::path::PathBuf;

/// Arguments of `hpdc gen`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Example:\n  hpdc gen random --vars 100 --lambda 2 --noise 0.2 --semantics all --seed 0 -o random100-all.hpd"
)]
pub struct Args {
    #[command(subcommand)]
    pub kind: Kind,
}

#[derive(clap::Subcommand, Debug)]
pub enum Kind {
    /// A random task graph in the paper's manner (Sec. V-C).
    Random(RandomArgs),
}

/// Arguments of `hpdc gen random`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Example:\n  hpdc gen random --vars 100 --semantics any --seed 0 -o random100-any.hpd"
)]
pub struct RandomArgs {
    /// Number of variables (and skills), 1 to 1000000.
    #[arg(long, allow_negative_numbers = true, value_parser = args::usize_in::<1, { gen::MAX_VARS as u64 }>)]
    pub vars: usize,
    /// Mean number of parents of a variable (Poisson), 0 to 1000.
    #[arg(long, default_value_t = 2.0, allow_negative_numbers = true, value_parser = args::lambda)]
    pub lambda: f64,
    /// Probability of the paper's noise g after every step, in [0, 1].
    #[arg(long, default_value_t = 0.2, allow_negative_numbers = true, value_parser = args::probability)]
    pub noise: f64,
    /// `all`: a conjunction of the parents (the paper's text); `any`: a
    /// disjunction (the reference environment).
    #[arg(long, value_enum, default_value_t = Semantics::All)]
    pub semantics: Semantics,
    /// Every random choice derives from it.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub seed: u64,
    /// Write here (atomically) instead of stdout.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}

pub fn run(args: Args) -> Result<(), CliError> {
    match args.kind {
        Kind::Random(a) => run_random(a),
    }
}

fn run_random(a: RandomArgs) -> Result<(), CliError> {
    if let Some(path) = &a.output {
        super::load::check_output("-o", path, &[])?;
    }
    let params = RandomParams {
        vars: a.vars,
        lambda: a.lambda,
        noise: a.noise,
        semantics: a.semantics.into(),
        seed: a.seed,
    };
    let domain = gen::random(&params).map_err(|e| CliError::usage(e.to_string()))?;
    let text = domain.to_source();
    match &a.output {
        None => out::stdout(&text),
        Some(path) => {
            crate::outfile::write(path, text.as_bytes())?;
            out::note(&format!("wrote {}", path.display()))
        }
    }
}
