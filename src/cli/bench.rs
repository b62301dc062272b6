//! `hpdc bench` (shared/design/cli.md): the paper's comparison table,
//! methods × domains × seeds.

use super::args::{self, Diagnostics, SourceArgs};
use super::error::CliError;
use super::out;
use crate::baselines::{self, Config};
use crate::compare::{self, DomainError};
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
    /// Runs per (method, domain), with seeds S, S+1, …, 1 to 10000
    /// [default: 10, or 2 with --quick]
    #[arg(long, allow_negative_numbers = true, value_parser = args::usize_in::<1, 10_000>)]
    pub runs: Option<usize>,
    /// Parallel jobs, 1 to 256 (never more threads than cells); results are
    /// identical whatever the number.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = args::usize_in::<1, 256>)]
    pub jobs: usize,
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
    /// A smoke run: 2 runs, small training budgets and rollout caps.
    #[arg(long)]
    pub quick: bool,
    /// The first run's seed.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub seed: u64,
    /// Where the shipped example domains are [default: ./examples, else the
    /// crate's examples/].
    #[arg(long)]
    pub examples: Option<PathBuf>,
    /// Q-learning with the reference code's α 0.3 and ε 0.1 instead of the
    /// paper's 0.1 and 0.2.
    #[arg(long)]
    pub reference_q: bool,
    /// Cap on an MCTS rollout's steps, 1 to 1000000 [default: 2000, or 200
    /// with --quick].
    #[arg(long, allow_negative_numbers = true, value_parser = args::usize_in::<1, 1_000_000>)]
    pub rollout_cap: Option<usize>,
    /// The profile of the `hierarchical-*` rows' sessions (as `hpdc run
    /// --profile`; below: Profiles) [default: paper, the table being the
    /// paper's]; the `hpdc-*` rows always run the default profile.
    #[arg(long, value_name = "NAME", value_parser = args::profile)]
    pub profile: Option<&'static crate::session::Profile>,
    #[command(flatten)]
    pub diagnostics: Diagnostics,
    /// Where `use` in a domain given as a path may lead.
    #[command(flatten)]
    pub source: SourceArgs,
}

impl Args {
    /// How errors are printed: `--message-format`, else as JSON lines with
    /// `--format json`, else human.
    pub fn error_format(&self) -> crate::check::MessageFormat {
        use crate::check::MessageFormat;
        self.diagnostics.format_or(if self.format == Format::Json {
            MessageFormat::Json
        } else {
            MessageFormat::Human
        })
    }
}

pub fn run(args: Args) -> Result<(), CliError> {
    let methods: Vec<String> = if args.methods.is_empty() {
        baselines::NAMES.iter().map(|s| s.to_string()).collect()
    } else {
        args.methods.clone()
    };
    for m in &methods {
        if !baselines::NAMES.contains(&m.as_str()) {
            return Err(CliError::usage(format!(
                "unknown method `{m}`; valid methods: {}",
                baselines::NAMES.join(", ")
            )));
        }
    }
    let runs = args.runs.unwrap_or(if args.quick { 2 } else { 10 });
    let mut domains = Vec::new();
    let options = args.source.options();
    for name in &args.domains {
        // A domain the simulator cannot run (`pre ?`) is a load error here,
        // as in `run`.
        match compare::resolve_domain(name, args.examples.as_deref(), &options) {
            Ok(d) => domains.push(d),
            Err(DomainError::Unknown(n)) => {
                return Err(CliError::usage(format!(
                    "unknown domain `{n}`; valid domains: {}, or a path to a .hpd file",
                    compare::domain_names().join(", ")
                )))
            }
            Err(DomainError::Load(failure)) => return Err(CliError::diagnostics(*failure)),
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
    if let Some(profile) = args.profile {
        config.profile = profile;
        config.rec_max = profile.defaults.rec_max;
    }

    let cells_count = methods.len() * domains.len() * runs;
    let bar = out::bar(cells_count as u64, "runs");
    let cells = compare::run_cells(
        &methods,
        &domains,
        runs,
        args.seed,
        &config,
        args.jobs.min(cells_count.max(1)),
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
            serde_json::to_string_pretty(&report)
                .map(|s| s + "\n")
                .map_err(|e| CliError::input("hpd::internal", format!("cannot write JSON: {e}")))?
        }
    };
    out::stdout(&text)
}
