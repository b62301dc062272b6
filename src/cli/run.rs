//! `hpdc run` (shared/design/cli.md): the paper's loop — train on the
//! curriculum, then solve the goal in a test episode.
//!
//! Also the loading glue the planner's other commands share (`plan`,
//! `explain`, `graph`): load a file with its `--skills` libraries, read a
//! `--goal`, refuse an unreachable goal before any episode starts.

use super::exit;
use crate::check::MessageFormat;
use crate::ir::{Cube, Domain};
use crate::learn::conditions::{mixed, new_learner, LearnerKind, LearnerParams};
use crate::learn::curriculum::{self, Progress, TrainConfig, DEFAULT_TRAIN_STEPS};
use crate::learn::report::{self, RunResult};
use crate::library::{ConditionModel, KnownConditions, SkillLibrary};
use crate::plan::SuccessRule;
use rayon::prelude::*;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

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
    pub condition_learner: LearnerKind,
    /// Gaussian mixture components K of the omp-gmm learner (paper: 3).
    #[arg(long, default_value_t = 3)]
    pub gmm_components: usize,
    /// OMP residual tolerance of the omp-gmm learner (paper: 3).
    #[arg(long, default_value_t = 3.0, allow_negative_numbers = true)]
    pub omp_tolerance: f64,
    /// Distinct successes a skill needs before omp-gmm fits its mixture
    /// (the reference: 2). Option: 1, where a single success restricted to
    /// the OMP support becomes the condition instead of none.
    #[arg(long, default_value_t = 2)]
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
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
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
    /// start.
    #[arg(long, value_name = "LAMBDA", num_args = 0..=1, default_missing_value = "2")]
    pub random_start: Option<f64>,
    /// Option (a stronger assumption than the paper's): after every
    /// training episode, run up to N single-step experiments, each in a
    /// state the condition learner designs (the simulator is put in that
    /// state), to settle what the states training reaches cannot show.
    /// version-space only. Reported as `experiments`.
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub experiments: usize,
    /// Write the learned skills and conditions as a `.hpd` library.
    #[arg(long, value_name = "LIB")]
    pub export: Option<PathBuf>,
    /// Seed of every random choice (with --runs: the first seed).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Planner recursion limit (the paper's rec_max, 3): planning fails
    /// beyond it (`rec > rec_max`, as the paper's Algorithm 1 writes it, so
    /// a plan chains up to rec_max + 1 skills). The reference code stops one
    /// level earlier: `--rec-max 2` reproduces it.
    #[arg(long, default_value_t = crate::plan::REC_MAX)]
    pub rec_max: usize,
    /// Step limit of the test episode.
    #[arg(long, default_value_t = 100)]
    pub max_steps: usize,
    /// Step limit of each training episode (the reference used 20 for
    /// crafting, 40 baking, 10 drawer, 100 random).
    #[arg(long, default_value_t = DEFAULT_TRAIN_STEPS)]
    pub train_steps: usize,
    /// Independent runs with seeds S..S+N-1, each from nothing learned.
    #[arg(long, default_value_t = 1)]
    pub runs: u64,
    /// Print one JSON object instead of the human report.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub environment: super::env::EnvOptions,
}

/// Load `file` with its `--skills` libraries; errors (and warnings) are
/// reported the way `hpdc check` reports them.
pub(crate) fn load_domain(file: &Path, skills: &[PathBuf]) -> Result<Domain, u8> {
    match crate::lower::load(file, skills) {
        Ok(loaded) => {
            loaded.emit_warnings(MessageFormat::Human);
            Ok(loaded.domain)
        }
        Err(failure) => {
            failure.emit(MessageFormat::Human);
            Err(exit::INPUT)
        }
    }
}

/// [`load_domain`] for a command that runs the built-in simulator (`run`,
/// `plan`): a primitive with `pre ?` is an error there
/// (`hpd::unknown_condition_needs_env`), reported in `format`.
pub(crate) fn load_simulated(
    file: &Path,
    skills: &[PathBuf],
    format: MessageFormat,
) -> Result<Domain, u8> {
    match crate::lower::load(file, skills).and_then(crate::lower::Loaded::for_simulation) {
        Ok(loaded) => {
            loaded.emit_warnings(MessageFormat::Human);
            Ok(loaded.domain)
        }
        Err(failure) => {
            failure.emit(format);
            Err(exit::INPUT)
        }
    }
}

/// The goal from `--goal` (a diagnostic when it names an unknown variable
/// or is written wrongly), else the file's goal.
pub(crate) fn goal_of(domain: &Domain, goal: Option<&str>) -> Result<Cube, u8> {
    match goal {
        Some(text) => crate::lower::parse_goal(domain, text).map_err(|failure| {
            failure.emit(MessageFormat::Human);
            exit::INPUT
        }),
        None => domain.goal.clone().ok_or_else(|| {
            eprintln!(
                "error: `{}` has no `goal`; give one with --goal",
                domain.name
            );
            exit::INPUT
        }),
    }
}

/// Refuse a goal no sequence of skills can reach from the start state
/// (`check::reach`, the test `hpdc check` applies to the file's goals),
/// before an episode is run.
pub(crate) fn check_reachable(domain: &Domain, goal: &Cube) -> Result<(), u8> {
    match crate::check::lints::unreachable_goal::for_domain(domain, goal) {
        None => Ok(()),
        Some((sources, diagnostics)) => {
            let _ = crate::check::emit(&diagnostics.0, &sources, MessageFormat::Human);
            Err(exit::INPUT)
        }
    }
}

fn usage_checks(a: &Args) -> Result<(), u8> {
    let bad = |m: &str| Err(super::usage_error(m));
    if a.gmm_components == 0 {
        return bad("--gmm-components must be at least 1");
    }
    if a.omp_tolerance.is_nan() || a.omp_tolerance < 0.0 {
        return bad("--omp-tolerance must be a non-negative number");
    }
    if a.gmm_min_successes == 0 {
        return bad("--gmm-min-successes must be at least 1");
    }
    if a.random_start
        .is_some_and(|l| !(l.is_finite() && l > 0.0 && l <= 1000.0))
    {
        return bad("--random-start takes a mean number of variables in (0, 1000]");
    }
    if a.experiments > 0
        && !(a.learn_conditions && a.condition_learner == LearnerKind::VersionSpace)
    {
        return bad("--experiments needs --learn-conditions --condition-learner version-space (omp-gmm designs no experiments)");
    }
    if a.experiments > 100_000 {
        return bad("--experiments takes at most 100000 per episode");
    }
    if !(0.0..=1.0).contains(&a.explore_drop) {
        return bad("--explore-drop is a probability in [0, 1]");
    }
    if a.runs == 0 {
        return bad("--runs must be at least 1");
    }
    if a.rec_max == 0 {
        return bad("--rec-max must be at least 1");
    }
    if a.seed.checked_add(a.runs - 1).is_none() {
        return bad("--seed + --runs overflows");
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
    cfg.success_rule = a.success_rule;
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
    domain: &Domain,
    goal: &Cube,
    seed: u64,
    progress: &mut dyn FnMut(Progress),
    world: Option<&crate::env::EnvSpec>,
) -> Result<RunResult, super::env::Failure> {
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
        learner = new_learner(a.condition_learner, domain, &params);
        if mixed {
            learner = Box::new(mixed::Mixed::new(domain, learner));
        }
        learner.as_mut()
    } else {
        &mut known
    };
    let outcome = match world {
        None => curriculum::Trainer::for_model(&*model)
            .run(domain, library, model, &cfg, goal, progress)?,
        Some(spec) => {
            super::env::run_in_environment(spec, domain, library, model, &cfg, goal, progress)?
        }
    };
    let conds: Option<&dyn ConditionModel> = if learns { Some(&*model) } else { None };
    if let Some(path) = &a.export {
        // With --runs, the first run's library is the one written.
        if seed == a.seed {
            export(a, path, domain, &outcome.library, conds)?;
        }
    }
    Ok(report::run_result(domain, goal, seed, &outcome, conds))
}

fn export(
    a: &Args,
    path: &Path,
    domain: &Domain,
    library: &SkillLibrary,
    conds: Option<&dyn ConditionModel>,
) -> Result<(), String> {
    // The program is written as `hpdc` whatever path it was started by, so
    // the header does not depend on where the binary lives.
    let command = std::iter::once("hpdc".to_string())
        .chain(std::env::args().skip(1))
        .map(|x| if x.contains(' ') { format!("'{x}'") } else { x })
        .collect::<Vec<_>>()
        .join(" ");
    let mut opts = crate::export::ExportOptions::new(&a.file, path, Some(command));
    if !a.skills.is_empty() {
        // The loader puts `--skills` libraries' skills last: they start
        // where the domain's own skills end.
        let own = crate::lower::load(&a.file, &[]).map_err(|f| f.render_plain())?;
        opts.library_skills_from = Some(own.domain.skills.len());
    }
    crate::export::write_library(path, domain, library, conds, &opts)
        .map_err(|e| format!("{e}\n  help: {}", e.help()))
}

pub fn run(a: Args) -> u8 {
    if let Err(code) = usage_checks(&a) {
        return code;
    }
    let format = if a.json {
        MessageFormat::Json
    } else {
        MessageFormat::Human
    };
    let world = match a.environment.spec() {
        Ok(w) => w,
        Err(code) => return code,
    };
    // An external environment is the truth for `pre ?`; the built-in
    // simulator has none, so without one `pre ?` is a located diagnostic.
    let loaded = if world.is_some() {
        load_domain(&a.file, &a.skills)
    } else {
        load_simulated(&a.file, &a.skills, format)
    };
    let domain = match loaded {
        Ok(d) => d,
        Err(code) => return code,
    };
    let goal = match goal_of(&domain, a.goal.as_deref()) {
        Ok(g) => g,
        Err(code) => return code,
    };
    if let Err(code) = check_reachable(&domain, &goal) {
        return code;
    }
    let learns = a.learn_conditions || mixed::needs_learning(&domain);
    if learns && !a.no_learn_skills && domain.curriculum.is_empty() {
        // Conditions are learned while training on the curriculum; without
        // one the agent would face the test goal knowing nothing.
        return super::usage_error(format!(
            "--learn-conditions needs a curriculum, and `{}` has none\n  \
             help: add a `curriculum {{ ... }}` block of goals to the file, or run \
             without --learn-conditions",
            a.file.display()
        ));
    }
    let seeds: Vec<u64> = (0..a.runs).map(|i| a.seed + i).collect();
    let per_run = domain.curriculum.len() as u64 + 1;
    let terminal = std::io::stderr().is_terminal() && !a.json;
    let bar = terminal.then(|| {
        let b = indicatif::ProgressBar::new(per_run * a.runs);
        b.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} goals {msg}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    });
    let plain = !terminal && !a.json;
    let results: Vec<Result<RunResult, super::env::Failure>> = seeds
        .par_iter()
        // An external environment serves one run at a time (a TCP one one
        // connection at a time): a single job, runs in order.
        .with_min_len(if world.is_some() { seeds.len() } else { 1 })
        .map(|&seed| {
            let mut last_goal = usize::MAX;
            let mut progress = |p: Progress| {
                if p.goal != last_goal {
                    if last_goal != usize::MAX {
                        if let Some(b) = &bar {
                            b.inc(1);
                        }
                    }
                    last_goal = p.goal;
                    if plain && a.runs == 1 {
                        if p.goal < p.goals {
                            eprintln!(
                                "training: curriculum goal {}/{} ({} episodes so far)",
                                p.goal + 1,
                                p.goals,
                                p.episodes
                            );
                        } else {
                            eprintln!("training done after {} episodes; test episode", p.episodes);
                        }
                    }
                }
            };
            let r = one_run(&a, &domain, &goal, seed, &mut progress, world.as_ref());
            if let Some(b) = &bar {
                // Whatever was not counted (no curriculum, goals skipped).
                let done = if last_goal == usize::MAX {
                    0
                } else {
                    last_goal as u64
                };
                b.inc(per_run.saturating_sub(done));
            }
            if plain && a.runs > 1 {
                eprintln!("run with seed {seed} done");
            }
            r
        })
        .collect();
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let mut runs = Vec::new();
    for r in results {
        match r {
            Ok(r) => runs.push(r),
            Err(e) => {
                eprintln!("error: {}", e.message);
                return e.code;
            }
        }
    }
    let all_reached = runs.iter().all(|r| r.goal_reached);
    if a.runs == 1 {
        let r = &runs[0];
        if a.json {
            match serde_json::to_string_pretty(r) {
                Ok(s) => println!("{s}"),
                Err(e) => {
                    eprintln!("error: {e}");
                    return exit::INPUT;
                }
            }
        } else {
            print!("{}", report::human(r));
        }
    } else {
        let m = report::summarise(runs);
        if a.json {
            match serde_json::to_string_pretty(&m) {
                Ok(s) => println!("{s}"),
                Err(e) => {
                    eprintln!("error: {e}");
                    return exit::INPUT;
                }
            }
        } else {
            print!("{}", report::human_multi(&m));
        }
    }
    if all_reached {
        exit::OK
    } else {
        exit::GOAL_NOT_REACHED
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
