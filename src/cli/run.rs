//! `hpdc run` (shared/design/cli.md): the paper's loop — train on the
//! curriculum, then solve the goal in a test episode.
//!
//! In the built-in simulator by default, or in an external environment
//! with `--env` (`cli::env`), which is the truth for `pre ?`: then those
//! conditions are learned (a mixed condition model) and the file's stated
//! ones stay beliefs unless `--learn-conditions`.
//!
//! What it must never do: start training before every check that could
//! refuse the run (flags, the file, the goal, the `--export` path, the
//! environment's spelling) has passed, or overwrite an input with
//! `--export`.

use super::args::{self, Diagnostics, Learner, SourceArgs, SuccessRule};
use super::error::CliError;
use super::load::{self, Input, Purpose};
use super::out;
use crate::check::MessageFormat;
use crate::env::EnvSpec;
use crate::ir::{Cube, Domain};
use crate::learn::conditions::{mixed, new_learner, LearnerKind, LearnerParams};
use crate::learn::curriculum::{self, Progress, TrainConfig, DEFAULT_TRAIN_STEPS};
use crate::learn::report::{self, RunResult};
use crate::library::{ConditionModel, KnownConditions, SkillLibrary};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Arguments of `hpdc run`.
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:
  hpdc run examples/crafting.hpd
  hpdc run examples/crafting.hpd --runs 10 --json
  hpdc run examples/baking.hpd --skills examples/baking-expert.hpd --no-learn-skills
  hpdc run examples/crafting.hpd --learn-conditions --condition-learner version-space")]
pub struct Args {
    /// The domain file.
    pub file: PathBuf,
    /// The test goal, e.g. `necklace` or `iron & !furnace_lit` (default: the
    /// file's `goal`).
    #[arg(long)]
    pub goal: Option<String>,
    /// Start from a skill library (hand-written or exported); repeatable.
    #[arg(long = "skills", value_name = "LIB")]
    pub skills: Vec<PathBuf>,
    /// Plan with primitive (and hand-written composite) skills only: no
    /// training.
    #[arg(long)]
    pub no_learn_skills: bool,
    /// Hide every `pre` from the agent and learn conditions from
    /// interaction (the simulator still uses them as the truth).
    #[arg(long)]
    pub learn_conditions: bool,
    /// The condition learner used with --learn-conditions.
    #[arg(long, value_enum, default_value = "omp-gmm")]
    pub condition_learner: Learner,
    /// Gaussian mixture components K of the omp-gmm learner (paper: 3;
    /// 1 to 64).
    #[arg(long, default_value_t = 3, allow_negative_numbers = true, value_parser = args::usize_in::<1, 64>)]
    pub gmm_components: usize,
    /// OMP residual tolerance of the omp-gmm learner (paper: 3; 0 to 10⁶).
    #[arg(long, default_value_t = 3.0, allow_negative_numbers = true, value_parser = args::tolerance)]
    pub omp_tolerance: f64,
    /// Distinct successes a skill needs before omp-gmm fits its mixture
    /// (the reference: 2). Option: 1, where a single success restricted to
    /// the OMP support becomes the condition instead of none. 1 to 10⁶.
    #[arg(long, default_value_t = 2, allow_negative_numbers = true, value_parser = args::usize_in::<1, 1_000_000>)]
    pub gmm_min_successes: usize,
    /// Option (not the reference's behaviour): omp-gmm learns from every
    /// executed step, repeated states included (the paper's data set of a
    /// skill's executions), instead of the distinct (state, success) pairs
    /// the reference keeps.
    #[arg(long)]
    pub every_sample: bool,
    /// Probability of dropping one random element of a learned skill's plan
    /// when expanding it (the reference's exploration rule, dead code
    /// there; 0 is the faithful mode).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true, value_parser = args::probability)]
    pub explore_drop: f64,
    /// When a step counts as successful: `contains` (the observed change
    /// contains the effect) or `exact` (also: no other variable became
    /// true, the reference IntentLearner's comparison).
    #[arg(long, value_enum, default_value = "contains")]
    pub success_rule: SuccessRule,
    /// Forget the current plan at the start of every episode (the
    /// reference keeps it from one episode to the next).
    #[arg(long)]
    pub fresh_plan: bool,
    /// Option (not the reference's behaviour): learn only from training
    /// episodes whose trajectory reaches the goal on its own (replayed
    /// without noise, each step believed to succeed); an episode that a
    /// noise flip finished or helped is not counted and the goal is tried
    /// again. The reference learns from it, making skills that rely on the
    /// flip.
    #[arg(long)]
    pub self_sufficient: bool,
    /// Option (not the reference's behaviour): before expanding a learned
    /// skill or executing a step at the head of the plan, check that its
    /// condition is believed to hold in the observed state; if not (a noise
    /// flip broke it, or an earlier element did not achieve it), plan
    /// afresh from that state instead of executing a step expected to fail.
    /// The reference replans only after a failed step and a random one.
    #[arg(long)]
    pub check_conditions: bool,
    /// After a failed step, which skill to try: `random` (the reference)
    /// or `active`, a primitive whose outcome the condition learner cannot
    /// predict in the observed state (version-space only; otherwise random);
    /// `probe` also runs such a primitive before plan steps as an
    /// experiment (training only, at most a quarter of its steps).
    #[arg(long, value_enum, default_value_t = Explore::Random)]
    pub explore: Explore,
    /// In refinement, let a learned skill replace a group of steps only
    /// when its flattened plan is no longer than theirs (the reference
    /// accepts any whose effect covers them, side effects and all).
    #[arg(long)]
    pub tight_refinement: bool,
    /// Which skill a version-space probe tries among those whose outcome
    /// it cannot predict: any (`random`) or one with the fewest distinct
    /// successes so far (`fewest-successes`).
    #[arg(long, value_enum, default_value_t = ProbeOrder::Random)]
    pub probe_order: ProbeOrder,
    /// Start training episodes from the file's start with Poisson(λ)
    /// random variables set (the reference's optional random start; λ 2
    /// when given without a value). The test episode starts from the file's
    /// start. λ above 0, at most 1000.
    #[arg(long, value_name = "LAMBDA", num_args = 0..=1, allow_negative_numbers = true, default_missing_value = "2", value_parser = args::random_start)]
    pub random_start: Option<f64>,
    /// Option (a stronger assumption than the paper's): after every
    /// training episode, run up to N single-step experiments, each in a
    /// state the condition learner designs (the simulator is put in that
    /// state), to settle what the states training reaches cannot show.
    /// version-space only. Reported as `experiments`. 0 to 100000.
    #[arg(long, value_name = "N", default_value_t = 0, allow_negative_numbers = true, value_parser = args::usize_in::<0, 100_000>)]
    pub experiments: usize,
    /// Write the learned skills and conditions as a `.hpd` library.
    #[arg(long, value_name = "LIB")]
    pub export: Option<PathBuf>,
    /// Seed of every random choice (with --runs: the first seed).
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub seed: u64,
    /// Planner recursion limit (the paper's rec_max, 3): planning fails
    /// beyond it (`rec > rec_max`, as the paper's Algorithm 1 writes it, so
    /// a plan chains up to rec_max + 1 skills). The reference code stops one
    /// level earlier: `--rec-max 2` reproduces it. 1 to 10000.
    #[arg(long, default_value_t = crate::plan::REC_MAX, allow_negative_numbers = true, value_parser = args::usize_in::<1, 10_000>)]
    pub rec_max: usize,
    /// Step limit of the test episode (0 to 10⁶).
    #[arg(long, default_value_t = 100, allow_negative_numbers = true, value_parser = args::usize_in::<0, 1_000_000>)]
    pub max_steps: usize,
    /// Step limit of each training episode (the reference used 20 for
    /// crafting, 40 baking, 10 drawer, 100 random; 0 to 10⁶).
    #[arg(long, default_value_t = DEFAULT_TRAIN_STEPS, allow_negative_numbers = true, value_parser = args::usize_in::<0, 1_000_000>)]
    pub train_steps: usize,
    /// Independent runs with seeds S..S+N-1, each from nothing learned
    /// (1 to 100000).
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = args::int_in::<1, 100_000>)]
    pub runs: u64,
    /// Print one JSON object instead of the human report.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub environment: super::env::EnvOptions,
    #[command(flatten)]
    pub record: super::record::RecordArgs,
    #[command(flatten)]
    pub diagnostics: Diagnostics,
    #[command(flatten)]
    pub source: SourceArgs,
}

impl Args {
    /// How errors are printed: `--message-format`, else as JSON lines with
    /// `--json` (so a program reading the JSON object reads the errors
    /// too), else human.
    pub fn error_format(&self) -> MessageFormat {
        self.diagnostics.format_or(if self.json {
            MessageFormat::Json
        } else {
            MessageFormat::Human
        })
    }
}

/// The checks clap cannot make: combinations of flags.
fn usage_checks(a: &Args) -> Result<(), CliError> {
    if a.experiments > 0 && !(a.learn_conditions && a.condition_learner == Learner::VersionSpace) {
        return Err(CliError::usage(
            "--experiments needs --learn-conditions --condition-learner version-space \
             (omp-gmm designs no experiments)",
        ));
    }
    if a.seed.checked_add(a.runs - 1).is_none() {
        return Err(CliError::usage(format!(
            "--seed {} + --runs {} overflows: the last seed would pass {}",
            a.seed,
            a.runs,
            u64::MAX
        )));
    }
    Ok(())
}

/// The configuration of one run from the arguments.
pub fn config_of(a: &Args, seed: u64) -> TrainConfig {
    let mut cfg = if a.learn_conditions {
        TrainConfig::learning_conditions(seed)
    } else {
        TrainConfig::known_conditions(seed)
    };
    cfg.rec_max = a.rec_max;
    cfg.learn_skills = !a.no_learn_skills;
    cfg.train_steps = a.train_steps;
    cfg.test_steps = a.max_steps;
    cfg.explore_drop = a.explore_drop;
    cfg.success_rule = a.success_rule.into();
    cfg.keep_plan_between_episodes = !a.fresh_plan;
    cfg.self_sufficient = a.self_sufficient;
    cfg.check_conditions = a.check_conditions;
    cfg.explore_active = a.explore != Explore::Random;
    cfg.explore_probe = a.explore == Explore::Probe;
    cfg.tight_refinement = a.tight_refinement;
    cfg.random_start = a.random_start;
    cfg.experiments = a.experiments;
    cfg
}

/// One run from nothing learned, in the built-in simulator or in `world`.
fn one_run(
    a: &Args,
    input: &Input,
    goal: &Cube,
    seed: u64,
    progress: &mut dyn FnMut(Progress),
    world: Option<&EnvSpec>,
) -> Result<RunResult, CliError> {
    let domain = &input.domain;
    // `pre ?` (only runnable in an external environment) is always learned;
    // the stated conditions stay beliefs unless --learn-conditions.
    let mixed = !a.learn_conditions && mixed::needs_learning(domain);
    let learns = a.learn_conditions || mixed;
    let mut cfg = config_of(a, seed);
    if mixed {
        let counts = TrainConfig::learning_conditions(seed);
        cfg.successes_to_pass = counts.successes_to_pass;
        cfg.max_episodes_per_goal = counts.max_episodes_per_goal;
    }
    let library = SkillLibrary::from_domain(domain);
    let mut known = KnownConditions { domain };
    let mut learner: Box<dyn ConditionModel + '_>;
    let model: &mut dyn ConditionModel = if learns {
        let params = LearnerParams {
            components: a.gmm_components,
            omp_tolerance: a.omp_tolerance,
            min_successes: a.gmm_min_successes,
            every_sample: a.every_sample,
            probe_fewest: a.probe_order == ProbeOrder::FewestSuccesses,
            seed,
            ..LearnerParams::default()
        };
        learner = new_learner(LearnerKind::from(a.condition_learner), domain, &params);
        if mixed {
            learner = Box::new(mixed::Mixed::new(domain, learner));
        }
        learner.as_mut()
    } else {
        &mut known
    };
    // Checkpoints, logs and Ctrl-C (`cli::record`): the settings a
    // checkpoint is bound to, and a resumed checkpoint judged, first.
    let settings = super::record::settings(a, &cfg, goal, world.is_some());
    let recorder = super::record::Recorder::new(&a.record, domain, settings)?;
    let outcome = match world {
        None if !a.record.active() => curriculum::Trainer::for_model(&*model)
            .run(domain, library, model, &cfg, goal, progress)?,
        None => recorder.run_builtin(domain, library, model, &cfg, goal, progress)?,
        Some(spec) => super::env::run_in_environment(
            spec, domain, library, model, &cfg, goal, progress, &recorder,
        )?,
    };
    let conds: Option<&dyn ConditionModel> = if learns { Some(&*model) } else { None };
    if let Some(path) = &a.export {
        // With --runs, the first run's library is the one written.
        if seed == a.seed {
            export(a, path, domain, &outcome.library, conds)?;
            out::note(&format!("wrote {}", path.display()))?;
        }
    }
    Ok(report::run_result(domain, goal, seed, &outcome, conds))
}

/// The command line as the export header shows it: `hpdc` whatever path
/// the binary was started by (so the header does not depend on where it
/// lives), arguments with white space quoted, control characters escaped
/// (a line break would end the comment), non-UTF-8 bytes shown lossily.
pub fn command_line(args: impl Iterator<Item = std::ffi::OsString>) -> String {
    std::iter::once("hpdc".to_string())
        .chain(args.skip(1).map(|x| {
            let x = x.to_string_lossy();
            let escaped: String = x
                .chars()
                .map(|c| {
                    if c.is_control() {
                        c.escape_default().to_string()
                    } else {
                        c.to_string()
                    }
                })
                .collect();
            if x.contains(' ') {
                format!("'{escaped}'")
            } else {
                escaped
            }
        }))
        .collect::<Vec<_>>()
        .join(" ")
}

fn export(
    a: &Args,
    path: &Path,
    domain: &Domain,
    library: &SkillLibrary,
    conds: Option<&dyn ConditionModel>,
) -> Result<(), CliError> {
    let command = command_line(std::env::args_os());
    let mut opts = crate::export::ExportOptions::new(&a.file, path, Some(command));
    if !a.skills.is_empty() {
        // The loader puts `--skills` libraries' skills last: they start
        // where the domain's own skills end.
        let own = crate::lower::load_with(&a.file, &[], &a.source.options())
            .map_err(CliError::diagnostics)?;
        opts.library_skills_from = Some(own.domain.skills.len());
    }
    crate::export::write_library(path, domain, library, conds, &opts).map_err(|e| match e {
        crate::export::ExportError::Write(w) => CliError::Write(w),
        other => CliError::input("hpd::export_failed", other.to_string()).with_help(other.help()),
    })
}

pub fn run(a: Args) -> Result<(), CliError> {
    usage_checks(&a)?;
    a.record.usage_checks(a.runs, !a.no_learn_skills)?;
    let world = a.environment.spec()?;
    // An external environment is the truth for `pre ?`; the built-in
    // simulator has none, so without one `pre ?` is a located diagnostic.
    let purpose = if world.is_some() {
        Purpose::Read
    } else {
        Purpose::Simulate
    };
    let mut input = load::load(&a.file, &a.skills, &a.source, &a.diagnostics, purpose)?;
    let (goal, source) = load::goal(&mut input, a.goal.as_deref())?;
    load::check_reachable(&input, &goal, &source)?;
    let learns = a.learn_conditions || mixed::needs_learning(&input.domain);
    if learns && !a.no_learn_skills && input.domain.curriculum.is_empty() {
        // Conditions are learned while training on the curriculum; without
        // one the agent would face the test goal knowing nothing.
        return Err(CliError::usage(format!(
            "--learn-conditions needs a curriculum, and `{}` has none\n  \
             help: add a `curriculum {{ ... }}` block of goals to the file, or run \
             without --learn-conditions",
            a.file.display()
        )));
    }
    if let Some(path) = &a.export {
        load::check_output("--export", path, &load::input_paths(&input))?;
    }
    a.record.check_outputs(&load::input_paths(&input))?;
    let results = train_all(&a, &input, &goal, world.as_ref())?;
    let all_reached = results.iter().all(|r| r.goal_reached);
    let text = if a.runs == 1 {
        let r = &results[0];
        if a.json {
            json(r)?
        } else {
            report::human(r)
        }
    } else {
        let m = report::summarise(results);
        if a.json {
            json(&m)?
        } else {
            report::human_multi(&m)
        }
    };
    out::stdout(&text)?;
    if all_reached {
        Ok(())
    } else {
        Err(CliError::GoalNotReached)
    }
}

fn json(value: &impl serde::Serialize) -> Result<String, CliError> {
    serde_json::to_string_pretty(value)
        .map(|s| s + "\n")
        .map_err(|e| CliError::input("hpd::internal", format!("cannot write JSON: {e}")))
}

/// Every run (in parallel with --runs; in order, one at a time, in an
/// external environment, which serves one run at a time), with progress on
/// stderr: a bar with the elapsed time and an estimate on a terminal,
/// nothing when piped, a line per curriculum goal and per finished run
/// with --verbose (nothing with --quiet).
fn train_all(
    a: &Args,
    input: &Input,
    goal: &Cube,
    world: Option<&EnvSpec>,
) -> Result<Vec<RunResult>, CliError> {
    let seeds: Vec<u64> = (0..a.runs).map(|i| a.seed + i).collect();
    let per_run = input.domain.curriculum.len() as u64 + 1;
    let bar = (out::bar_wanted() && !a.json).then(|| out::bar(per_run * a.runs, "goals"));
    let lines = out::progress_lines();
    // The first failure to write progress; training goes on, the error is
    // reported at the end.
    let failed: Mutex<Option<CliError>> = Mutex::new(None);
    let say = |text: String| {
        if let Err(e) = out::progress_line(&text) {
            if let Ok(mut f) = failed.lock() {
                f.get_or_insert(e);
            }
        }
    };
    let results: Vec<Result<RunResult, CliError>> = seeds
        .par_iter()
        .with_min_len(if world.is_some() { seeds.len() } else { 1 })
        .map(|&seed| {
            let mut last_goal = usize::MAX;
            let mut progress = |p: Progress| {
                if p.goal == last_goal {
                    return;
                }
                if last_goal != usize::MAX {
                    if let Some(b) = &bar {
                        b.inc(1);
                    }
                }
                last_goal = p.goal;
                if lines {
                    let prefix = if a.runs == 1 {
                        String::new()
                    } else {
                        format!("seed {seed}: ")
                    };
                    if p.goal < p.goals {
                        say(format!(
                            "{prefix}training: curriculum goal {}/{} ({} episodes so far)",
                            p.goal + 1,
                            p.goals,
                            p.episodes
                        ));
                    } else {
                        say(format!(
                            "{prefix}training done after {} episodes; test episode",
                            p.episodes
                        ));
                    }
                }
            };
            let r = one_run(a, input, goal, seed, &mut progress, world);
            if let Some(b) = &bar {
                // Whatever was not counted (no curriculum, goals skipped).
                let done = if last_goal == usize::MAX {
                    0
                } else {
                    last_goal as u64
                };
                b.inc(per_run.saturating_sub(done));
            }
            if lines && a.runs > 1 {
                say(format!("run with seed {seed} done"));
            }
            r
        })
        .collect();
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let runs = results.into_iter().collect::<Result<Vec<_>, _>>()?;
    match failed.into_inner() {
        Ok(Some(e)) => Err(e),
        _ => Ok(runs),
    }
}

/// `--probe-order`: which unpredictable skill a probe tries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ProbeOrder {
    /// Any of them, uniformly.
    Random,
    /// One with the fewest distinct successes so far.
    FewestSuccesses,
}

/// `--explore`: what the agent tries after a failed step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Explore {
    /// A uniformly random skill (the reference).
    Random,
    /// A primitive the condition learner cannot predict there.
    Active,
    /// `active`, and also such a primitive between plan steps (an
    /// experiment; the plan goes on after it).
    Probe,
}
