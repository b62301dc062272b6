//! A learning session: the typed specification of a run ([`RunSpec`]),
//! built from a profile and the flags given, and the one function that
//! runs it ([`run`]) for `hpdc run` (built-in simulator or `--env`) and
//! for the hierarchical rows of `hpdc bench`.
//!
//! What it is for: deciding once what a run's every setting is (a
//! profile's value unless a flag overrides it), refusing combinations
//! that mean nothing ([`Conflict`], naming both sides), listing the
//! effective settings in a fixed order ([`RunSpec::settings`]), and
//! building the condition model and the curriculum trainer from them.
//!
//! What it must never do: know about clap or the command line's types
//! (the CLI maps its flags onto [`Choices`]), keep a [`RunSpec`] in
//! long-lived state (it is passed by reference), or hold planner or
//! learner logic (it only wires `learn::curriculum` up).

pub mod profiles;

use crate::ir::{Cube, Domain};
use crate::learn::conditions::{mixed, new_learner, LearnerKind, LearnerParams};
pub use crate::learn::curriculum::Advance;
use crate::learn::curriculum::{Progress, RunOutcome, TrainConfig, Trainer};
use crate::learn::right_by_step::{RightByStep, StepRecord, StepRight};
use crate::library::{ConditionModel, KnownConditions, SkillLibrary};
use crate::plan::{PlannerKind, SuccessRule};
use crate::sim::{Environment, SimError};
pub use profiles::{
    default_profile, profile_named, Choice, Explore, LearnerChoice, ProbeOrder, Profile, PROFILES,
};
use std::cell::RefCell;
use std::rc::Rc;

/// What the user chose, flag by flag: `None` (or `false`) where a flag was
/// not given, so the profile's value applies. Switches (`fresh_plan`, …)
/// are `Some(false)` when given `=off`: that turns off what a profile
/// turns on.
#[derive(Debug, Clone, Default)]
pub struct Choices {
    pub profile: Option<&'static Profile>,
    pub rec_max: Option<usize>,
    pub max_steps: Option<usize>,
    pub success_rule: Option<SuccessRule>,
    pub fresh_plan: Option<bool>,
    pub check_conditions: Option<bool>,
    pub explore_drop: Option<f64>,
    pub choice: Option<Choice>,
    pub train_steps: Option<usize>,
    pub random_start: Option<f64>,
    pub self_sufficient: Option<bool>,
    pub tight_refinement: Option<bool>,
    pub normal_form: Option<bool>,
    pub condition_learner: Option<LearnerChoice>,
    pub gmm_components: Option<usize>,
    pub omp_tolerance: Option<f64>,
    pub gmm_min_successes: Option<usize>,
    pub every_sample: Option<bool>,
    pub explore: Option<Explore>,
    pub probe_order: Option<ProbeOrder>,
    pub experiments: Option<usize>,
    pub questions: Option<usize>,
    pub label_noise: Option<f64>,
    pub planner: Option<PlannerKind>,
    pub advance: Option<Advance>,
}

/// What kind of session: whether it trains on the curriculum and whether
/// the stated conditions are hidden from the agent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Mode {
    /// Train on the curriculum (`--no-learn-skills` turns it off).
    pub learn_skills: bool,
    /// Hide every stated `pre` and learn them (`--learn-conditions`).
    pub learn_conditions: bool,
}

/// How the agent acts, in training and in the test episode.
#[derive(Debug, Clone, PartialEq)]
pub struct Acting {
    /// Planner recursion limit (the paper's rec_max).
    pub rec_max: usize,
    /// Step limit of the test episode.
    pub max_steps: usize,
    pub success_rule: SuccessRule,
    /// Forget the plan at the start of every episode.
    pub fresh_plan: bool,
    pub check_conditions: bool,
    pub explore_drop: f64,
    pub choice: Choice,
    /// Which planner makes the plans (`--planner`).
    pub planner: PlannerKind,
}

/// How the agent trains on the curriculum.
#[derive(Debug, Clone, PartialEq)]
pub struct Training {
    pub train_steps: usize,
    /// The ceiling of a training step limit that follows the goal (the
    /// default profile's; `train_steps` is then its floor); `None`: fixed
    /// (`--train-steps N`, the paper).
    pub train_steps_cap: Option<usize>,
    pub random_start: Option<f64>,
    pub self_sufficient: bool,
    pub tight_refinement: bool,
    /// A refined plan in normal form (`--normal-form`).
    pub normal_form: bool,
    /// Successes after which a curriculum goal is passed (1 with known
    /// conditions, 5 when learning some).
    pub successes_to_pass: usize,
    /// Episodes after which a goal is given up (20, or 50 when learning).
    pub max_episodes_per_goal: usize,
    /// When else a goal is passed (`--advance`).
    pub advance: Advance,
    /// With every condition known, the random skill after a failed step
    /// or plan (`--explore`, given; no profile sets it): [`Explore::Random`]
    /// is the reference's draw, `active` or `probe` a skill the agent knows
    /// can run there (`plan::choice::applicable_random_skill`; issue #21,
    /// ninth session). Always `Random` when conditions are learned: the
    /// learner's own `explore` says what follows a failure then.
    pub known_explore: Explore,
}

/// The condition learner and only its own settings.
#[derive(Debug, Clone, PartialEq)]
pub enum LearnerSpec {
    OmpGmm {
        components: usize,
        omp_tolerance: f64,
        min_successes: usize,
        every_sample: bool,
    },
    VersionSpace {
        explore: Explore,
        probe_order: ProbeOrder,
        experiments: usize,
        questions: usize,
        label_noise: f64,
    },
}

/// Everything a learning session is told.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSpec {
    pub profile: &'static Profile,
    /// Every random choice derives from it.
    pub seed: u64,
    pub acting: Acting,
    /// `None`: no training (`--no-learn-skills`).
    pub training: Option<Training>,
    /// Every stated condition is hidden (`--learn-conditions`); otherwise
    /// only `pre ?` is learned, when there is any.
    pub learn_conditions: bool,
    /// `None`: every condition is known.
    pub learner: Option<LearnerSpec>,
}

/// Two settings that mean nothing together: a usage error.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Conflict(pub String);

impl std::fmt::Display for Conflict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// The names settings are listed and printed under.
pub fn rule_name(r: SuccessRule) -> &'static str {
    match r {
        SuccessRule::Contains => "contains",
        SuccessRule::Exact => "exact",
    }
}

pub fn learner_name(l: LearnerChoice) -> &'static str {
    match l {
        LearnerChoice::OmpGmm => "omp-gmm",
        LearnerChoice::VersionSpace => "version-space",
    }
}

pub fn explore_name(e: Explore) -> &'static str {
    match e {
        Explore::Random => "random",
        Explore::Active => "active",
        Explore::Probe => "probe",
    }
}

pub fn choice_name(c: Choice) -> &'static str {
    match c {
        Choice::Indexed => "indexed",
        Choice::Keyed => "keyed",
    }
}

pub fn advance_name(a: Advance) -> &'static str {
    match a {
        Advance::Successes => "successes",
        Advance::Settled => "settled",
        Advance::Confirmed => "confirmed",
    }
}

pub fn probe_order_name(p: ProbeOrder) -> &'static str {
    match p {
        ProbeOrder::Random => "random",
        ProbeOrder::FewestSuccesses => "fewest-successes",
    }
}

pub fn planner_name(p: PlannerKind) -> &'static str {
    match p {
        PlannerKind::Regression => "regression",
        PlannerKind::Search => "search",
    }
}

fn on_off(b: bool) -> String {
    if b { "on" } else { "off" }.to_string()
}

impl RunSpec {
    /// The session `choices` and `mode` ask for on `domain` (whose `pre ?`
    /// needs a learner even without `--learn-conditions`), or the first
    /// combination of flags that means nothing.
    pub fn new(
        choices: &Choices,
        mode: Mode,
        domain: &Domain,
        seed: u64,
    ) -> Result<RunSpec, Conflict> {
        let profile = choices.profile.unwrap_or_else(default_profile);
        let d = &profile.defaults;
        let learns = mode.learn_conditions || mixed::needs_learning(domain);
        check_conflicts(choices, mode, learns, profile)?;
        let learner_choice = choices.condition_learner.unwrap_or(d.condition_learner);
        let learner = learns.then(|| match learner_choice {
            LearnerChoice::OmpGmm => LearnerSpec::OmpGmm {
                components: choices.gmm_components.unwrap_or(d.gmm_components),
                omp_tolerance: choices.omp_tolerance.unwrap_or(d.omp_tolerance),
                min_successes: choices.gmm_min_successes.unwrap_or(d.gmm_min_successes),
                every_sample: choices.every_sample.unwrap_or(d.every_sample),
            },
            LearnerChoice::VersionSpace => LearnerSpec::VersionSpace {
                explore: choices.explore.unwrap_or(d.explore),
                probe_order: choices.probe_order.unwrap_or(d.probe_order),
                experiments: choices.experiments.unwrap_or(d.experiments),
                questions: choices.questions.unwrap_or(d.questions),
                label_noise: choices.label_noise.unwrap_or(d.label_noise),
            },
        });
        let (successes_to_pass, max_episodes_per_goal) = if learns { (5, 50) } else { (1, 20) };
        Ok(RunSpec {
            profile,
            seed,
            acting: Acting {
                rec_max: choices.rec_max.unwrap_or(d.rec_max),
                max_steps: choices.max_steps.unwrap_or(d.max_steps),
                success_rule: choices.success_rule.unwrap_or(d.success_rule),
                fresh_plan: choices.fresh_plan.unwrap_or(d.fresh_plan),
                check_conditions: choices.check_conditions.unwrap_or(d.check_conditions),
                explore_drop: choices.explore_drop.unwrap_or(d.explore_drop),
                choice: choices.choice.unwrap_or(d.choice),
                planner: choices.planner.unwrap_or(d.planner),
            },
            training: mode.learn_skills.then(|| Training {
                train_steps: choices
                    .train_steps
                    .unwrap_or_else(|| d.train_steps.on(domain)),
                train_steps_cap: match choices.train_steps {
                    Some(_) => None,
                    None => d.train_steps.cap(),
                },
                random_start: choices.random_start.or(d.random_start),
                self_sufficient: choices.self_sufficient.unwrap_or(d.self_sufficient),
                tight_refinement: choices.tight_refinement.unwrap_or(d.tight_refinement),
                normal_form: choices.normal_form.unwrap_or(d.normal_form),
                successes_to_pass,
                max_episodes_per_goal,
                advance: choices.advance.unwrap_or(d.advance),
                // Only when given: no profile's default changes this
                // (measured against the reference's draw and not made the
                // default: docs/performance.md, "ninth session").
                known_explore: match learns {
                    true => Explore::Random,
                    false => choices.explore.unwrap_or(Explore::Random),
                },
            }),
            learn_conditions: mode.learn_conditions,
            learner,
        })
    }

    /// The same session with another seed (`--runs`).
    pub fn with_seed(&self, seed: u64) -> RunSpec {
        RunSpec {
            seed,
            ..self.clone()
        }
    }

    /// Designed experiments after each training episode (version-space).
    pub fn experiments(&self) -> usize {
        match (&self.training, &self.learner) {
            (Some(_), Some(LearnerSpec::VersionSpace { experiments, .. })) => *experiments,
            _ => 0,
        }
    }

    /// Question episodes after the curriculum, one per this many training
    /// episodes (version-space; 0: none).
    pub fn questions(&self) -> usize {
        match (&self.training, &self.learner) {
            (Some(_), Some(LearnerSpec::VersionSpace { questions, .. })) => *questions,
            _ => 0,
        }
    }

    /// Whether training episodes start from random states.
    pub fn random_start(&self) -> Option<f64> {
        self.training.as_ref().and_then(|t| t.random_start)
    }

    /// The effective settings, in this fixed order: `profile`, `seed`;
    /// acting (`rec-max`, `max-steps`, `success-rule`, `fresh-plan`,
    /// `check-conditions`, `explore-drop`, `choice`, and `planner` unless it is
    /// `regression`); `learn-skills` and, when on,
    /// training (`train-steps`, `random-start`, `self-sufficient`,
    /// `tight-refinement`, `successes-to-pass`, `max-episodes-per-goal`);
    /// `learn-conditions`, `condition-learner` (`none` when every
    /// condition is known) and that learner's own settings (omp-gmm:
    /// `gmm-components`, `omp-tolerance`, `gmm-min-successes`,
    /// `every-sample`; version-space: `explore`, `probe-order`,
    /// `experiments`). Names are the flags'; switches are `on`/`off`.
    pub fn settings(&self) -> Vec<(String, String)> {
        let mut s: Vec<(&str, String)> = vec![
            ("profile", self.profile.name.to_string()),
            ("seed", self.seed.to_string()),
            ("rec-max", self.acting.rec_max.to_string()),
            ("max-steps", self.acting.max_steps.to_string()),
            (
                "success-rule",
                rule_name(self.acting.success_rule).to_string(),
            ),
            ("fresh-plan", on_off(self.acting.fresh_plan)),
            ("check-conditions", on_off(self.acting.check_conditions)),
            ("explore-drop", self.acting.explore_drop.to_string()),
            ("choice", choice_name(self.acting.choice).to_string()),
        ];
        // Listed only when it is not the paper's planner: every output of
        // `--profile paper` (and every checkpoint made before the setting
        // existed, bound to this list) stays as it was.
        if self.acting.planner != PlannerKind::Regression {
            s.push(("planner", planner_name(self.acting.planner).to_string()));
        }
        s.push(("learn-skills", on_off(self.training.is_some())));
        if let Some(t) = &self.training {
            s.extend([
                (
                    "train-steps",
                    match t.train_steps_cap {
                        None => t.train_steps.to_string(),
                        Some(cap) => format!("follow {}..{cap}", t.train_steps),
                    },
                ),
                (
                    "random-start",
                    t.random_start.map_or("off".to_string(), |l| l.to_string()),
                ),
                ("self-sufficient", on_off(t.self_sufficient)),
                ("tight-refinement", on_off(t.tight_refinement)),
                ("successes-to-pass", t.successes_to_pass.to_string()),
                ("max-episodes-per-goal", t.max_episodes_per_goal.to_string()),
            ]);
            // Said only when on, so the settings (and what is bound to
            // them) of `--profile paper` and earlier runs stay as they were.
            if t.normal_form {
                s.push(("normal-form", on_off(true)));
            }
            // Said only when not the paper's rule, so the settings (and
            // what is bound to them) of every earlier run stay as they were.
            if t.advance != Advance::Successes {
                s.push(("advance", advance_name(t.advance).to_string()));
            }
            // Said only when not the reference's draw, so `--profile
            // paper`'s settings stay as they were.
            if t.known_explore != Explore::Random {
                s.push(("explore", explore_name(t.known_explore).to_string()));
            }
        }
        s.push(("learn-conditions", on_off(self.learn_conditions)));
        match &self.learner {
            None => s.push(("condition-learner", "none".to_string())),
            Some(LearnerSpec::OmpGmm {
                components,
                omp_tolerance,
                min_successes,
                every_sample,
            }) => s.extend([
                ("condition-learner", "omp-gmm".to_string()),
                ("gmm-components", components.to_string()),
                ("omp-tolerance", omp_tolerance.to_string()),
                ("gmm-min-successes", min_successes.to_string()),
                ("every-sample", on_off(*every_sample)),
            ]),
            Some(LearnerSpec::VersionSpace {
                explore,
                probe_order,
                experiments,
                questions,
                label_noise,
            }) => s.extend([
                ("condition-learner", "version-space".to_string()),
                ("explore", explore_name(*explore).to_string()),
                ("probe-order", probe_order_name(*probe_order).to_string()),
                ("experiments", experiments.to_string()),
                ("questions", questions.to_string()),
                ("label-noise", label_noise.to_string()),
            ]),
        }
        s.into_iter().map(|(k, v)| (k.to_string(), v)).collect()
    }

    /// The curriculum trainer's configuration for this session.
    fn train_config(&self) -> TrainConfig {
        let mut cfg = TrainConfig::known_conditions(self.seed);
        let a = &self.acting;
        cfg.rec_max = a.rec_max;
        cfg.test_steps = a.max_steps;
        cfg.success_rule = a.success_rule;
        cfg.keep_plan_between_episodes = !a.fresh_plan;
        cfg.check_conditions = a.check_conditions;
        cfg.explore_drop = a.explore_drop;
        cfg.keyed_choice = a.choice == Choice::Keyed;
        cfg.planner = a.planner;
        cfg.learn_skills = self.training.is_some();
        if let Some(t) = &self.training {
            cfg.train_steps = t.train_steps;
            cfg.train_steps_cap = t.train_steps_cap;
            cfg.random_start = t.random_start;
            cfg.self_sufficient = t.self_sufficient;
            cfg.tight_refinement = t.tight_refinement;
            cfg.normal_form = t.normal_form;
            cfg.successes_to_pass = t.successes_to_pass;
            cfg.max_episodes_per_goal = t.max_episodes_per_goal;
            cfg.advance = t.advance;
            cfg.explore_active = t.known_explore != Explore::Random;
        }
        if let Some(LearnerSpec::VersionSpace { explore, .. }) = &self.learner {
            cfg.explore_active = *explore != Explore::Random;
            cfg.explore_probe = *explore == Explore::Probe;
        }
        cfg.experiments = self.experiments();
        cfg.questions = self.questions();
        cfg
    }

    /// The condition model the agent starts with: the file's conditions,
    /// a fresh learner, or (with `pre ?` and no `--learn-conditions`) the
    /// stated ones with a learner for the rest.
    fn model<'d>(&self, domain: &'d Domain) -> Box<dyn ConditionModel + 'd> {
        let Some(spec) = &self.learner else {
            return Box::new(KnownConditions { domain });
        };
        let mut params = LearnerParams {
            seed: self.seed,
            ..LearnerParams::default()
        };
        let kind = match spec {
            LearnerSpec::OmpGmm {
                components,
                omp_tolerance,
                min_successes,
                every_sample,
            } => {
                params.components = *components;
                params.omp_tolerance = *omp_tolerance;
                params.min_successes = *min_successes;
                params.every_sample = *every_sample;
                LearnerKind::OmpGmm
            }
            LearnerSpec::VersionSpace {
                probe_order,
                label_noise,
                ..
            } => {
                params.probe_fewest = *probe_order == ProbeOrder::FewestSuccesses;
                params.noise_rate = *label_noise;
                LearnerKind::VersionSpace
            }
        };
        let learner = new_learner(kind, domain, &params);
        if self.learn_conditions {
            learner
        } else {
            Box::new(mixed::Mixed::new(domain, learner))
        }
    }
}

/// Where a session acts.
pub enum World<'w> {
    /// The domain's own simulator (designed experiments in one of their
    /// own).
    Simulator,
    /// An external environment (experiments in it too).
    External(&'w mut dyn Environment),
}

/// What a session did, with the condition model it ended with.
pub struct Session<'d> {
    pub outcome: RunOutcome,
    /// The model the agent ended with.
    pub model: Box<dyn ConditionModel + 'd>,
    /// Whether conditions were learned (then `model` is worth reporting
    /// and exporting).
    pub learned_conditions: bool,
    /// What `model` recorded of conditions right per step (version-space).
    pub right_by_step: Option<Rc<RefCell<StepRecord>>>,
}

impl Session<'_> {
    /// `conditions_right_by_step`: the record up to the end of training
    /// (the test episode's steps are the last observed).
    pub fn conditions_right_by_step(&self) -> Option<Vec<StepRight>> {
        let record = self.right_by_step.as_ref()?.borrow();
        let test = self.outcome.test.executed.len();
        Some(record.rows(record.observed().saturating_sub(test)))
    }
}

impl Session<'_> {
    /// The learned conditions, when any were learned.
    pub fn conditions(&self) -> Option<&dyn ConditionModel> {
        self.learned_conditions.then_some(&*self.model)
    }
}

/// Run the paper's loop once as `spec` says: train on `domain`'s
/// curriculum (unless `spec.training` is `None`), then the test episode on
/// `goal`, in `world`.
pub fn run<'d>(
    spec: &RunSpec,
    domain: &'d Domain,
    goal: &Cube,
    world: World<'_>,
    progress: &mut dyn FnMut(Progress),
) -> Result<Session<'d>, SimError> {
    run_with(spec, domain, goal, world, progress, train)
}

/// What a session hands whoever drives its trainer ([`run_with`]).
pub struct Parts<'a, 'w, 'd> {
    pub domain: &'d Domain,
    pub library: SkillLibrary,
    pub model: &'a mut (dyn ConditionModel + 'd),
    pub cfg: &'a TrainConfig,
    pub goal: &'a Cube,
    pub progress: &'a mut dyn FnMut(Progress),
    pub world: World<'w>,
}

/// The trainer driven plainly: the built-in simulator (and its
/// laboratory), or the external environment.
pub fn train(p: Parts<'_, '_, '_>) -> Result<RunOutcome, SimError> {
    let mut trainer = Trainer::for_model(&*p.model);
    match p.world {
        World::Simulator => trainer.run(p.domain, p.library, p.model, p.cfg, p.goal, p.progress),
        World::External(env) => trainer.run_in(
            p.domain, p.library, p.model, p.cfg, p.goal, p.progress, env, None,
        ),
    }
}

/// [`run`], with the trainer driven by `drive` (the command line observes
/// it for logs, checkpoints and Ctrl-C: `cli::record`). The session still
/// builds the library, the condition model and the configuration: one
/// place for what a run is, whoever watches it.
pub fn run_with<'w, 'd, E>(
    spec: &RunSpec,
    domain: &'d Domain,
    goal: &Cube,
    world: World<'w>,
    progress: &mut dyn FnMut(Progress),
    drive: impl FnOnce(Parts<'_, 'w, 'd>) -> Result<RunOutcome, E>,
) -> Result<Session<'d>, E> {
    let cfg = spec.train_config();
    let mut model = spec.model(domain);
    // Conditions right per training step (issue #17), for the
    // version-space learner: the wrapper changes no answer.
    let mut right_by_step = None;
    if matches!(spec.learner, Some(LearnerSpec::VersionSpace { .. })) {
        let (wrapped, record) = RightByStep::new(domain, model);
        model = Box::new(wrapped);
        right_by_step = Some(record);
    }
    let outcome = drive(Parts {
        domain,
        library: SkillLibrary::from_domain(domain),
        model: model.as_mut(),
        cfg: &cfg,
        goal,
        progress,
        world,
    })?;
    Ok(Session {
        outcome,
        model,
        learned_conditions: spec.learner.is_some(),
        right_by_step,
    })
}

/// `--flag` as a message names it, with `value` when it says more.
fn flag(name: &str) -> String {
    format!("--{name}")
}

/// The first combination of given flags that means nothing, if any. Only
/// flags the user gave count: a profile's values never conflict.
fn check_conflicts(
    c: &Choices,
    mode: Mode,
    learns: bool,
    profile: &'static Profile,
) -> Result<(), Conflict> {
    let learner = c
        .condition_learner
        .unwrap_or(profile.defaults.condition_learner);
    // What decided the learner, as the message names it.
    let learner_source = |l: LearnerChoice| match c.condition_learner {
        Some(_) => format!("--condition-learner {}", learner_name(l)),
        None => format!(
            "--profile {} (its condition learner is {})",
            profile.name,
            learner_name(l)
        ),
    };
    let explore_on = matches!(c.explore, Some(Explore::Active | Explore::Probe));
    let experiments_on = c.experiments.is_some_and(|n| n > 0);
    let questions_on = c.questions.is_some_and(|n| n > 0);
    let omp_gmm_only: [(&str, bool); 4] = [
        ("gmm-components", c.gmm_components.is_some()),
        ("omp-tolerance", c.omp_tolerance.is_some()),
        ("gmm-min-successes", c.gmm_min_successes.is_some()),
        ("every-sample", c.every_sample.is_some()),
    ];
    let explore_text = c.explore.map(|e| format!("explore {}", explore_name(e)));
    let version_space_only: [(String, bool); 5] = [
        // With known conditions `--explore` chooses the random skill after
        // a failure (`Training::known_explore`), whatever the learner.
        (
            explore_text.clone().unwrap_or_default(),
            explore_on && learns,
        ),
        ("probe-order".to_string(), c.probe_order.is_some()),
        ("experiments".to_string(), experiments_on),
        ("questions".to_string(), questions_on),
        ("label-noise".to_string(), c.label_noise.is_some()),
    ];
    // Without --learn-conditions the last check below says what is
    // missing: with the default profile's version-space learner, "give
    // --condition-learner omp-gmm" would send the user the wrong way.
    for (name, given) in omp_gmm_only {
        if given && learns && learner == LearnerChoice::VersionSpace {
            return Err(Conflict(format!(
                "{} is a setting of the omp-gmm learner and means nothing with {}; give \
                 --condition-learner omp-gmm (or --profile paper)",
                flag(name),
                learner_source(learner)
            )));
        }
    }
    for (name, given) in &version_space_only {
        if *given && learner == LearnerChoice::OmpGmm {
            return Err(Conflict(format!(
                "{} is a setting of the version-space learner (omp-gmm has no probes, experiments, \
                 questions or label-noise rate) and means nothing with {}; give --condition-learner version-space",
                flag(name),
                learner_source(learner)
            )));
        }
    }
    if c.probe_order.is_some() {
        let explore = c.explore.unwrap_or(profile.defaults.explore);
        if explore == Explore::Random {
            let why = match c.explore {
                Some(_) => "--explore random".to_string(),
                None => format!("--profile {} (it explores at random)", profile.name),
            };
            return Err(Conflict(format!(
                "--probe-order chooses among probes, and {why} makes none; give --explore \
                 active or --explore probe"
            )));
        }
    }
    if questions_on && learns && learner == LearnerChoice::VersionSpace {
        // Questions follow a curriculum of probes and confirmed goals from
        // a fixed start (`learn::questions`); elsewhere they would never run.
        let explore = c.explore.unwrap_or(profile.defaults.explore);
        let advance = c.advance.unwrap_or(profile.defaults.advance);
        let why = if explore != Explore::Probe {
            Some(format!("--explore {}", explore_name(explore)))
        } else if advance != Advance::Confirmed {
            Some(format!("--advance {}", advance_name(advance)))
        } else if c.random_start.is_some() {
            Some("--random-start".to_string())
        } else {
            None
        };
        if let Some(why) = why {
            return Err(Conflict(format!(
                "--questions asks after a curriculum of probes, confirmed goals and a fixed \
                 start, and {why} has none of that; give --explore probe --advance confirmed \
                 without --random-start, or --questions 0"
            )));
        }
    }
    if !mode.learn_skills {
        let training_only = [
            ("train-steps".to_string(), c.train_steps.is_some()),
            ("random-start".to_string(), c.random_start.is_some()),
            ("self-sufficient".to_string(), c.self_sufficient.is_some()),
            ("tight-refinement".to_string(), c.tight_refinement.is_some()),
            ("normal-form".to_string(), c.normal_form.is_some()),
            ("advance".to_string(), c.advance.is_some()),
            ("fresh-plan".to_string(), c.fresh_plan.is_some()),
            ("experiments".to_string(), experiments_on),
            ("questions".to_string(), questions_on),
            (explore_text.unwrap_or_default(), explore_on),
        ];
        for (name, given) in training_only {
            if given {
                return Err(Conflict(format!(
                    "{} is a training setting and means nothing with --no-learn-skills \
                     (no training)",
                    flag(&name)
                )));
            }
        }
    }
    if !learns {
        let learner_flags = omp_gmm_only
            .iter()
            .map(|(n, g)| (n.to_string(), *g))
            .chain([(
                "condition-learner".to_string(),
                c.condition_learner.is_some(),
            )])
            .chain(version_space_only);
        for (name, given) in learner_flags {
            if given {
                return Err(Conflict(format!(
                    "{} is a condition learner's setting, and without --learn-conditions no \
                     condition is learned (the file states every one); give \
                     --learn-conditions",
                    flag(&name)
                )));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests;
