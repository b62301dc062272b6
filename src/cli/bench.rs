//! `hpdc bench` (shared/design/cli.md): the paper's comparison table,
//! methods × domains × seeds.

use crate::baselines::{self, Config};
use crate::compare::{self, DomainError};
use std::io::IsTerminal as _;
use std::path::PathBuf;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    Table,
    Csv,
    Json,
}

/// Arguments of `hpdc bench`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Examples:\n  hpdc bench --domains crafting,baking --runs 10 --jobs 2\n  \
                        hpdc bench --methods mcts-100,q-learning --domains my-domain.hpd --format json\n  \
                        hpdc bench --quick"
)]
pub struct Args {
    /// Domains: crafting, baking, drawer, random100 (= random100-any),
    /// random100-any, random100-all, or paths to .hpd files.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "crafting,baking,random100"
    )]
    pub domains: Vec<String>,
    /// Methods (default: all): mcts-100, mcts-300, mcts-1000, rrt-1000,
    /// rrt-10000, q-learning, dqn, goal-regression, hierarchical-given,
    /// hierarchical-learn-skills, hierarchical-learn-all.
    #[arg(long, value_delimiter = ',')]
    pub methods: Vec<String>,
    /// Runs per (method, domain), with seeds S, S+1, … [default: 10, or 2
    /// with --quick]
    #[arg(long)]
    pub runs: Option<usize>,
    /// Parallel jobs; results are identical whatever the number.
    #[arg(long, default_value_t = 1)]
    pub jobs: usize,
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
    /// A smoke run: 2 runs, small training budgets and rollout caps.
    #[arg(long)]
    pub quick: bool,
    /// The first run's seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Where the shipped example domains are [default: ./examples, else the
    /// crate's examples/].
    #[arg(long)]
    pub examples: Option<PathBuf>,
    /// Q-learning with the reference code's α 0.3 and ε 0.1 instead of the
    /// paper's 0.1 and 0.2.
    #[arg(long)]
    pub reference_q: bool,
    /// Cap on an MCTS rollout's steps [default: 2000, or 200 with --quick].
    #[arg(long)]
    pub rollout_cap: Option<usize>,
}

pub fn run(args: Args) -> u8 {
    let methods: Vec<String> = if args.methods.is_empty() {
        baselines::NAMES.iter().map(|s| s.to_string()).collect()
    } else {
        args.methods.clone()
    };
    for m in &methods {
        if !baselines::NAMES.contains(&m.as_str()) {
            return super::usage_error(format!(
                "unknown method `{m}`; valid methods: {}",
                baselines::NAMES.join(", ")
            ));
        }
    }
    if args.jobs == 0 {
        return super::usage_error("--jobs must be at least 1");
    }
    let runs = args.runs.unwrap_or(if args.quick { 2 } else { 10 });
    if runs == 0 {
        return super::usage_error("--runs must be at least 1");
    }
    let mut domains = Vec::new();
    for name in &args.domains {
        match compare::resolve_domain(name, args.examples.as_deref()) {
            Ok(d) => domains.push(d),
            Err(DomainError::Unknown(n)) => {
                return super::usage_error(format!(
                    "unknown domain `{n}`; valid domains: {}, or a path to a .hpd file",
                    compare::domain_names().join(", ")
                ))
            }
            Err(DomainError::Load(failure)) => {
                failure.emit(if args.format == Format::Json {
                    crate::check::MessageFormat::Json
                } else {
                    crate::check::MessageFormat::Human
                });
                return super::exit::INPUT;
            }
        }
    }
    let mut config = if args.quick {
        Config::quick()
    } else {
        Config::paper()
    };
    if args.reference_q {
        config = config.reference_q();
    }
    if let Some(cap) = args.rollout_cap {
        config.rollout_cap = cap;
    }

    let total = (methods.len() * domains.len() * runs) as u64;
    let bar = if std::io::stderr().is_terminal() {
        indicatif::ProgressBar::new(total)
    } else {
        indicatif::ProgressBar::hidden()
    };
    let cells = compare::run_cells(
        &methods,
        &domains,
        runs,
        args.seed,
        &config,
        args.jobs,
        &|| bar.inc(1),
    );
    bar.finish_and_clear();
    let summaries = compare::summarise(&cells, &domains);
    let text = match args.format {
        Format::Table => compare::table(&summaries),
        Format::Csv => compare::csv(&summaries),
        Format::Json => {
            let report = compare::Report {
                runs,
                seed: args.seed,
                quick: args.quick,
                config: &config,
                results: &summaries,
                cells: compare::json_cells(&cells),
            };
            match serde_json::to_string_pretty(&report) {
                Ok(s) => s + "\n",
                Err(e) => {
                    eprintln!("error: cannot write JSON: {e}");
                    return super::exit::INPUT;
                }
            }
        }
    };
    print!("{text}");
    super::exit::OK
}
