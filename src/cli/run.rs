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

use super::args::{self, Diagnostics, Explore, Learner, ProbeOrder, SourceArgs, SuccessRule};
use super::error::CliError;
use super::load::{self, Input, Purpose};
use super::out;
use crate::check::MessageFormat;
use crate::env::EnvSpec;
use crate::ir::{Cube, Domain};
use crate::learn::conditions::LearnerKind;
use crate::learn::curriculum::Progress;
use crate::learn::report::{self, RunResult};
use crate::session::{self, Choices, Mode, RunSpec, Session, World};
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
    /// A named set of settings (below: Profiles); a flag given overrides
    /// its profile's value.
    #[arg(long, value_name = "NAME", value_parser = args::profile)]
    pub profile: Option<&'static crate::session::Profile>,
    /// The condition learner used with --learn-conditions (and for `pre ?`).
    #[arg(long, value_enum)]
    pub condition_learner: Option<Learner>,
    /// Gaussian mixture components K of the omp-gmm learner (1 to 64).
    #[arg(long, allow_negative_numbers = true, value_parser = args::usize_in::<1, 64>)]
    pub gmm_components: Option<usize>,
    /// OMP residual tolerance of the omp-gmm learner (0 to 10⁶).
    #[arg(long, allow_negative_numbers = true, value_parser = args::tolerance)]
    pub omp_tolerance: Option<f64>,
    /// Distinct successes a skill needs before omp-gmm fits its mixture
    /// (the reference: 2). Option: 1, where a single success restricted to
    /// the OMP support becomes the condition instead of none. 1 to 10⁶.
    #[arg(long, allow_negative_numbers = true, value_parser = args::usize_in::<1, 1_000_000>)]
    pub gmm_min_successes: Option<usize>,
    /// Option (not the reference's behaviour): omp-gmm learns from every
    /// executed step, repeated states included (the paper's data set of a
    /// skill's executions), instead of the distinct (state, success) pairs
    /// the reference keeps.
    #[arg(long, value_name = "on|off", num_args = 0..=1, require_equals = true, default_missing_value = "on", value_parser = args::switch)]
    pub every_sample: Option<bool>,
    /// Probability of dropping one random element of a learned skill's plan
    /// when expanding it (the reference's exploration rule, dead code
    /// there; 0 is the faithful mode).
    #[arg(long, allow_negative_numbers = true, value_parser = args::probability)]
    pub explore_drop: Option<f64>,
    /// When a step counts as successful: `contains` (the observed change
    /// contains the effect) or `exact` (also: no other variable became
    /// true, the reference IntentLearner's comparison).
    #[arg(long, value_enum)]
    pub success_rule: Option<SuccessRule>,
    /// Forget the current plan at the start of every episode (the
    /// reference keeps it from one episode to the next).
    #[arg(long, value_name = "on|off", num_args = 0..=1, require_equals = true, default_missing_value = "on", value_parser = args::switch)]
    pub fresh_plan: Option<bool>,
    /// Option (not the reference's behaviour): learn only from training
    /// episodes whose trajectory reaches the goal on its own (replayed
    /// without noise, each step believed to succeed); an episode that a
    /// noise flip finished or helped is not counted and the goal is tried
    /// again. The reference learns from it, making skills that rely on the
    /// flip.
    #[arg(long, value_name = "on|off", num_args = 0..=1, require_equals = true, default_missing_value = "on", value_parser = args::switch)]
    pub self_sufficient: Option<bool>,
    /// Option (not the reference's behaviour): before expanding a learned
    /// skill or executing a step at the head of the plan, check that its
    /// condition is believed to hold in the observed state; if not (a noise
    /// flip broke it, or an earlier element did not achieve it), plan
    /// afresh from that state instead of executing a step expected to fail.
    /// The reference replans only after a failed step and a random one.
    #[arg(long, value_name = "on|off", num_args = 0..=1, require_equals = true, default_missing_value = "on", value_parser = args::switch)]
    pub check_conditions: Option<bool>,
    /// After a failed step in training, which skill to try: `random` (the
    /// reference) or `active`, a primitive whose outcome the condition
    /// learner cannot predict in the observed state (version-space only);
    /// `probe` also runs such a primitive before plan steps as an
    /// experiment (at most a quarter of a training episode's steps). With
    /// every condition known, `active` and `probe` take a random primitive
    /// whose condition holds there instead (after a failed plan too).
    #[arg(long, value_enum)]
    pub explore: Option<Explore>,
    /// In refinement, let a learned skill replace a group of steps only
    /// when its flattened plan is no longer than theirs (the reference
    /// accepts any whose effect covers them, side effects and all).
    #[arg(long, value_name = "on|off", num_args = 0..=1, require_equals = true, default_missing_value = "on", value_parser = args::switch)]
    pub tight_refinement: Option<bool>,
    /// Put every refined plan in normal form: drop each step whose removal
    /// keeps the skill's effect with a condition no stronger, and order
    /// steps that commute by name, so runs that learned the same thing
    /// export the same skills (README, "Reviewing learned libraries").
    #[arg(long, value_name = "on|off", num_args = 0..=1, require_equals = true, default_missing_value = "on", value_parser = args::switch)]
    pub normal_form: Option<bool>,
    /// Which skill a version-space probe (`--explore active|probe`) tries
    /// among those whose outcome it cannot predict: any (`random`) or one
    /// with the fewest distinct successes so far (`fewest-successes`).
    #[arg(long, value_enum)]
    pub probe_order: Option<ProbeOrder>,
    /// When the curriculum moves on from a goal: after 5 successes
    /// (`successes`, the paper), or also as soon as a success relied only
    /// on primitives whose learned conditions are settled by the states
    /// seen (`settled`; with known conditions every one is).
    #[arg(long, value_enum)]
    pub advance: Option<args::Advance>,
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
    #[arg(long, value_name = "N", allow_negative_numbers = true, value_parser = args::usize_in::<0, 100_000>)]
    pub experiments: Option<usize>,
    /// After the curriculum, one question episode per N training episodes:
    /// the agent plans from the start to a state where an unsettled
    /// primitive's outcome would settle a literal of its condition and
    /// executes it there (only executing skills, as a robot can), then
    /// trains the last curriculum goal again until confirmed. 0: none.
    /// version-space with `--explore probe` and `--advance confirmed`.
    /// Reported as `questions`. 0 to 100000.
    #[arg(long, value_name = "N", allow_negative_numbers = true, value_parser = args::usize_in::<0, 100_000>)]
    pub questions: Option<usize>,
    /// version-space: the rate at which an outcome may be mislabelled (an
    /// environment whose success reports are sometimes wrong). 0: every
    /// outcome is exact (the built-in simulator's noise flips state
    /// variables, never outcomes), so one success outside a literal drops
    /// it and a failure where every kept literal held names the two
    /// variables each success had one of. The hpdc profile: 0; paper and
    /// reference: 0.002. Reported as `label-noise`. 0 to 0.5.
    #[arg(long, value_name = "RATE", allow_negative_numbers = true, value_parser = args::label_noise)]
    pub label_noise: Option<f64>,
    /// Which planner makes the agent's plans: `regression` (the paper's
    /// Algorithm 1) or `search` (a complete search over primitive skills
    /// under the agent's belief, replanned after any surprise; Algorithm 1
    /// where it runs out of budget).
    #[arg(long, value_enum)]
    pub planner: Option<args::Planner>,
    /// Write the learned skills and conditions as a `.hpd` library.
    #[arg(long, value_name = "LIB")]
    pub export: Option<PathBuf>,
    /// With --export and learned conditions: also write each primitive's
    /// sample counts (they change from run to run), in one comment block
    /// at the end of the library.
    #[arg(long, requires = "export")]
    pub export_stats: bool,
    /// How a random skill (and the variable a noise flip changes) is
    /// chosen: `indexed` (the reference: the candidate at a drawn index)
    /// or `keyed` (the candidate whose name scores lowest under the draw,
    /// so adding an unrelated skill or variable shifts no other choice).
    #[arg(long, value_enum)]
    pub choice: Option<args::Choice>,
    /// Write the test episode's executed plan (its steps that succeeded),
    /// one `(action arg...)` per line: PDDL plan format, an imported
    /// file's steps in its PDDL's words. With --runs, the first run's.
    #[arg(long, value_name = "FILE")]
    pub plan_out: Option<PathBuf>,
    /// Seed of every random choice (with --runs: the first seed).
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub seed: u64,
    /// Planner recursion limit (the paper's rec_max, 3): planning fails
    /// beyond it (`rec > rec_max`, as the paper's Algorithm 1 writes it, so
    /// a plan chains up to rec_max + 1 skills). The reference code stops one
    /// level earlier: `--rec-max 2` reproduces it. 1 to 10000.
    #[arg(long, allow_negative_numbers = true, value_parser = args::usize_in::<1, 10_000>)]
    pub rec_max: Option<usize>,
    /// Step limit of the test episode (0 to 10⁶).
    #[arg(long, allow_negative_numbers = true, value_parser = args::usize_in::<0, 1_000_000>)]
    pub max_steps: Option<usize>,
    /// Step limit of each training episode, the same for every goal (the
    /// reference used 20 for crafting, 40 baking, 10 drawer, 100 random;
    /// 0 to 10⁶). Without it the default profile's limit follows the goal.
    /// A goal deeper than 100 steps then trains instead of failing at the
    /// limit.
    #[arg(long, allow_negative_numbers = true, value_parser = args::usize_in::<0, 1_000_000>)]
    pub train_steps: Option<usize>,
    /// Independent runs with seeds S..S+N-1, each from nothing learned
    /// (1 to 100000).
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = args::int_in::<1, 100_000>)]
    pub runs: u64,
    /// Print one JSON object instead of the human report.
    #[arg(long)]
    pub json: bool,
    /// Show the learned skills in the report as the paper's Table I
    /// (`skill(v)`, effect, plan, flattened plan) instead of `.hpd` source.
    #[arg(long, conflicts_with = "json")]
    pub table: bool,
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

/// The checks clap cannot make that need no file: the seed range.
/// Combinations of settings are [`RunSpec::new`]'s to refuse.
fn usage_checks(a: &Args) -> Result<(), CliError> {
    if a.runs > 1 {
        if let Some(path) = &a.export {
            // One file can hold one run's library; writing the first of N
            // silently would pass for all of them.
            return Err(CliError::usage(format!(
                "--export {} with --runs {} would write one library of {} runs; nothing was \
                 written\n  help: export one run at a time: `--seed S --export LIB` (without \
                 --runs) for each seed S you want",
                path.display(),
                a.runs,
                a.runs
            )));
        }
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

/// The flags as the session sees them: `None` where not given.
fn choices(a: &Args) -> Choices {
    Choices {
        profile: a.profile,
        rec_max: a.rec_max,
        max_steps: a.max_steps,
        success_rule: a.success_rule.map(Into::into),
        fresh_plan: a.fresh_plan,
        check_conditions: a.check_conditions,
        explore_drop: a.explore_drop,
        choice: a.choice.map(Into::into),
        train_steps: a.train_steps,
        random_start: a.random_start,
        self_sufficient: a.self_sufficient,
        tight_refinement: a.tight_refinement,
        normal_form: a.normal_form,
        condition_learner: a.condition_learner.map(Into::into),
        gmm_components: a.gmm_components,
        omp_tolerance: a.omp_tolerance,
        gmm_min_successes: a.gmm_min_successes,
        every_sample: a.every_sample,
        explore: a.explore.map(Into::into),
        probe_order: a.probe_order.map(Into::into),
        experiments: a.experiments,
        questions: a.questions,
        label_noise: a.label_noise,
        planner: a.planner.map(Into::into),
        advance: a.advance.map(Into::into),
    }
}

/// The session of the first run (`--seed`): the profile, the flags and
/// the domain decide it; a combination that means nothing is a usage
/// error.
pub fn spec_of(a: &Args, domain: &Domain) -> Result<RunSpec, CliError> {
    let mode = Mode {
        learn_skills: !a.no_learn_skills,
        learn_conditions: a.learn_conditions,
    };
    RunSpec::new(&choices(a), mode, domain, a.seed).map_err(|c| CliError::usage(c.0))
}

/// One run from nothing learned, in the built-in simulator or in `world`.
fn one_run(
    a: &Args,
    spec: &RunSpec,
    input: &Input,
    goal: &Cube,
    progress: &mut dyn FnMut(Progress),
    world: Option<&EnvSpec>,
) -> Result<RunResult, CliError> {
    let domain = &input.domain;
    // Checkpoints, logs and Ctrl-C (`cli::record`): the settings a
    // checkpoint is bound to, and a resumed checkpoint judged, first.
    let settings = super::record::settings(spec, goal, world.is_some());
    let recorder = super::record::Recorder::new(&a.record, domain, settings)?;
    let session = match world {
        None => session::run_with(spec, domain, goal, World::Simulator, progress, |p| {
            recorder.drive(p)
        })?,
        Some(w) => super::env::run_in_environment(w, spec, domain, goal, progress, &recorder)?,
    };
    if let Some(path) = &a.export {
        // `usage_checks` refuses --export with --runs: this is the one run.
        export(a, input, path, domain, &session, &spec.settings())?;
        out::note(&format!("wrote {}", path.display()))?;
    }
    let mut result = report::run_result(
        domain,
        goal,
        spec.seed,
        &session.outcome,
        session.conditions(),
    );
    result.conditions_right_by_step = session.conditions_right_by_step();
    if !a.json && a.runs == 1 {
        result.skills_source = Some(crate::export::skills_source(
            domain,
            &session.outcome.library,
            session.conditions(),
        ));
    }
    Ok(result)
}

fn export(
    a: &Args,
    input: &Input,
    path: &Path,
    domain: &Domain,
    session: &Session<'_>,
    settings: &[(String, String)],
) -> Result<(), CliError> {
    let library_dir = path.parent().unwrap_or(Path::new(""));
    let settings = header_settings(a, settings, library_dir);
    let mut opts = crate::export::ExportOptions::new(&a.file, path, None).with_settings(&settings);
    opts.command = Some(regenerate_command(
        &opts.use_path,
        &settings,
        &default_settings(a, domain)?,
    ));
    opts.stats = a.export_stats;
    let parsed = crate::syntax::parse(&input.sources.get(input.root).text);
    opts.domain_fingerprint = Some(crate::format::fingerprint(&parsed.file));
    if !a.skills.is_empty() {
        // The loader puts `--skills` libraries' skills last: they start
        // where the domain's own skills end.
        let own = crate::lower::load_with(&a.file, &[], &a.source.options())
            .map_err(CliError::diagnostics)?;
        opts.library_skills_from = Some(own.domain.skills.len());
    }
    let library = &session.outcome.library;
    crate::export::write_library(path, domain, library, session.conditions(), &opts).map_err(|e| {
        match e {
            crate::export::ExportError::Write(w) => CliError::Write(w),
            other => {
                CliError::input("hpd::export_failed", other.to_string()).with_help(other.help())
            }
        }
    })
}

/// What an export's header records: the session's effective settings
/// (`RunSpec::settings`: the profile, the seed, every value) with the
/// run's inputs beside them — the goal, the `--skills` libraries (relative
/// to `library_dir`, where the regenerating command runs) and the
/// environment. [`regenerate_command`] turns it back into flags.
pub fn header_settings(
    a: &Args,
    spec_settings: &[(String, String)],
    library_dir: &Path,
) -> Vec<(String, String)> {
    let skills: Vec<String> = a
        .skills
        .iter()
        .map(|p| crate::export::relative_path(library_dir, p))
        .collect();
    let inputs = [
        (
            "goal",
            a.goal
                .clone()
                .unwrap_or_else(|| "the file's goal".to_string()),
        ),
        (
            "skills",
            if skills.is_empty() {
                "none".to_string()
            } else {
                skills.join(", ")
            },
        ),
        (
            "env",
            a.environment
                .env
                .clone()
                .unwrap_or_else(|| "none".to_string()),
        ),
    ];
    let mut out = Vec::with_capacity(spec_settings.len() + inputs.len());
    for (k, v) in spec_settings {
        out.push((k.clone(), v.clone()));
        if k == "seed" {
            out.extend(inputs.iter().map(|(k, v)| (k.to_string(), v.clone())));
        }
    }
    out
}

/// The settings a run of the same profile and mode gets with no other
/// flag: what [`regenerate_command`] leaves out.
fn default_settings(a: &Args, domain: &Domain) -> Result<Vec<(String, String)>, CliError> {
    let choices = Choices {
        profile: a.profile,
        ..Choices::default()
    };
    let mode = Mode {
        learn_skills: !a.no_learn_skills,
        learn_conditions: a.learn_conditions,
    };
    let spec = RunSpec::new(&choices, mode, domain, 0).map_err(|c| CliError::usage(c.0))?;
    Ok(spec.settings())
}

/// The command that regenerates an export, run in the library's folder:
/// `hpdc run DOMAIN`, the profile unless it is the default, `--seed`, each
/// setting that differs from the profile's value as its flag, then
/// `--export FILE` (a placeholder, so the command, like the file, does not
/// depend on the output path). Derived counts (`successes-to-pass`,
/// `max-episodes-per-goal`) have no flag: the mode decides them.
pub fn regenerate_command(
    use_path: &str,
    settings: &[(String, String)],
    defaults: &[(String, String)],
) -> String {
    let quote = |x: &str| shlex::try_quote(x).map_or_else(|_| x.to_string(), |q| q.into_owned());
    let mut cmd = vec!["hpdc".to_string(), "run".to_string(), quote(use_path)];
    for (k, x) in settings {
        let default = defaults.iter().find(|(dk, _)| dk == k).map(|(_, d)| d);
        let skip = match k.as_str() {
            "profile" => x == crate::session::default_profile().name,
            "seed" => false,
            "goal" => x == "the file's goal",
            "skills" | "env" => x == "none",
            // The mode is not a default of anything: always said.
            "learn-conditions" => x != "on",
            "learn-skills" => x != "off",
            "successes-to-pass" | "max-episodes-per-goal" => true,
            _ => default == Some(x),
        };
        if skip {
            continue;
        }
        match (k.as_str(), x.as_str()) {
            ("learn-skills", "off") => cmd.push("--no-learn-skills".to_string()),
            ("learn-skills", _) => {}
            ("skills", _) => {
                for p in x.split(", ") {
                    cmd.push("--skills".to_string());
                    cmd.push(quote(p));
                }
            }
            (_, "on") => cmd.push(format!("--{k}")),
            // A switch the profile turns on, turned off.
            (_, "off") if default.is_some_and(|d| d == "on") => cmd.push(format!("--{k}=off")),
            _ => {
                cmd.push(format!("--{k}"));
                cmd.push(quote(x));
            }
        }
    }
    cmd.push("--export".to_string());
    cmd.push("FILE".to_string());
    cmd.join(" ")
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
    let mut input = load::load(&a.file, &a.skills, &a.source, &a.diagnostics, purpose)
        .map_err(CliError::unreachable_goal_is_not_reached)?;
    let (goal, source) = load::goal(&mut input, a.goal.as_deref())?;
    load::check_reachable(&input, &goal, &source)
        .map_err(CliError::unreachable_goal_is_not_reached)?;
    let spec = spec_of(&a, &input.domain)?;
    if spec.learner.is_some() && spec.training.is_some() && input.domain.curriculum.is_empty() {
        // Conditions are learned while training on the curriculum; without
        // one the agent would face the test goal knowing nothing.
        return Err(CliError::usage(format!(
            "--learn-conditions needs a curriculum, and `{}` has none\n  \
             help: add a `curriculum {{ ... }}` block of goals to the file, or run \
             without --learn-conditions",
            a.file.display()
        )));
    }
    if let Some(learner) = &spec.learner {
        // Refused before training rather than killed halfway (issue #21).
        let kind = match learner {
            crate::session::LearnerSpec::OmpGmm { .. } => LearnerKind::OmpGmm,
            crate::session::LearnerSpec::VersionSpace { .. } => LearnerKind::VersionSpace,
        };
        let file = a.file.display().to_string();
        super::memory::check_learner(kind, &input.domain, &file, a.learn_conditions)?;
    }
    if let Some(path) = &a.export {
        load::check_output("--export", path, &load::input_paths(&input))?;
    }
    if let Some(path) = &a.plan_out {
        load::check_output("--plan-out", path, &load::input_paths(&input))?;
    }
    a.record.check_outputs(&load::input_paths(&input))?;
    let results = train_all(&a, &spec, &input, &goal, world.as_ref())?;
    if let Some(path) = &a.plan_out {
        let r = &results[0];
        let steps: Vec<usize> = r
            .test_plan
            .iter()
            .zip(&r.test_succeeded)
            .filter(|(_, &ok)| ok)
            .filter_map(|(name, _)| input.domain.skill_id(name))
            .collect();
        let root = input.sources.get(input.root).text.clone();
        super::pddl::write_plan(path, &input.domain, &root, &steps)?;
    }
    let all_reached = results.iter().all(|r| r.goal_reached);
    // With --runs, the settings are the first run's (its seed).
    let settings = spec.settings();
    let text = if a.runs == 1 {
        let r = &results[0];
        if a.json {
            json(&WithSettings::new(r, &settings))?
        } else {
            report::human(
                r,
                if a.table {
                    report::SkillsAs::Table
                } else {
                    report::SkillsAs::Source
                },
            )
        }
    } else {
        let m = report::summarise(results);
        if a.json {
            json(&WithSettings::new(&m, &settings))?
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

/// A result with the session's effective settings as a `settings` object
/// (in [`RunSpec::settings`]'s order) after its own fields.
#[derive(serde::Serialize)]
struct WithSettings<'a, T: serde::Serialize> {
    #[serde(flatten)]
    result: &'a T,
    settings: Settings<'a>,
}

impl<'a, T: serde::Serialize> WithSettings<'a, T> {
    fn new(result: &'a T, settings: &'a [(String, String)]) -> Self {
        WithSettings {
            result,
            settings: Settings(settings),
        }
    }
}

/// Settings as a JSON object, in their order.
struct Settings<'a>(&'a [(String, String)]);

impl serde::Serialize for Settings<'_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap as _;
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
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
    spec: &RunSpec,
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
            let r = one_run(a, &spec.with_seed(seed), input, goal, &mut progress, world);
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
