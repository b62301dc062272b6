//! The curriculum trainer and skill learning (the paper's "Learning from
//! curriculum" and "Skill learning"), as the reference's
//! `train_with_curriculum` + `Runner.run` do them.
//!
//! What it is for: walking the curriculum goals in order, running training
//! episodes on each until it passes (a number of successes) or its episode
//! limit is spent; learning a skill (or another way of achieving one) from
//! each successful episode; refining every learned skill at the end of
//! every episode; then the test episode on the test goal.
//!
//! What it must never do: keep anything learned from one run to the next
//! (every [`Trainer::run`] starts from the library it is given and a fresh
//! agent),
//! read the simulator's truth except by executing steps, or draw randomness
//! other than the seeded generators derived from the run's seed.

use crate::ir::{Cube, Domain, State};
use crate::learn::experiments::{laboratory_simulator, Laboratory};
use crate::learn::memo::{RefineMemo, Visible};
use crate::learn::refine::{refine, RefineCache, RefineOutcome};
use crate::library::{CompositeId, ConditionModel, LearnOutcome, SkillLibrary, SkillRef};
use crate::plan::{run_episode, Agent, EpisodeResult, PlannerKind, SuccessRule, REC_MAX};
use crate::sim::{rng_for, stream, Environment, RandomStart, Rng64, SimError, Simulator};
use std::collections::BTreeSet;

/// When the curriculum moves on from a goal (`--advance`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Advance {
    /// After [`TrainConfig::successes_to_pass`] successes (the paper).
    #[default]
    Successes,
    /// Also as soon as an episode succeeded and the condition of every
    /// primitive its learned steps rely on is settled on the states the
    /// goal's episodes executed steps in
    /// ([`crate::library::ConditionModel::certainty_on`]: no such state,
    /// other than one where the skill already ran, would tell two of its
    /// candidates apart): more episodes of the same goal would confirm,
    /// not teach. Lifts the paper's floor of five episodes per goal.
    /// Judging on every state of the run instead was measured and not kept
    /// (README, "`--advance`").
    Settled,
    /// As `Settled` (after [`TrainConfig::successes_to_pass`] successes,
    /// or once a success relied only on settled conditions), and only once
    /// a success left every learned skill's plan as it found it: when the
    /// learning and refinement after the passing success changed a plan
    /// (a condition learned late made refinement drop a step), that plan
    /// has never been executed, so the goal trains on until a success
    /// changes nothing, for at most [`CONFIRM_MAX`] successes beyond
    /// `successes_to_pass`. With `--explore probe`, what is left of each
    /// successful episode's step budget goes to probes, all of it (`Settled`
    /// stops once the relied conditions are settled). With every condition
    /// known it is `Successes`: a fixed model's refinements need no
    /// confirming, and settling is a learner's notion. The `hpdc` profile's
    /// default (README, "`--advance`").
    Confirmed,
}

/// `--advance confirmed`: successes beyond [`TrainConfig::successes_to_pass`]
/// a goal may take to confirm its plans (measured: crafting needed one).
pub const CONFIRM_MAX: usize = 5;

impl Advance {
    fn is_successes(&self) -> bool {
        *self == Advance::Successes
    }
}

/// Everything a run of the paper's loop can be told. Build one with
/// [`TrainConfig::known_conditions`] or [`TrainConfig::learning_conditions`]
/// and change fields.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TrainConfig {
    /// Every random choice derives from it.
    pub seed: u64,
    /// Planner recursion limit (paper: 3).
    pub rec_max: usize,
    /// Train on the curriculum (false: `--no-learn-skills`, test only).
    pub learn_skills: bool,
    /// Step limit of a training episode. The reference uses per-domain
    /// limits (crafting 20, baking 40, drawer 10, random 100) that a `.hpd`
    /// file does not carry; see [`DEFAULT_TRAIN_STEPS`].
    pub train_steps: usize,
    /// `Some(cap)`: the training step limit follows the goal
    /// ([`TrainConfig::train_limit`]): `train_steps` is its floor and
    /// `cap` its ceiling. `None`: `train_steps` on every goal (the paper).
    /// Not serialized when `None`, so the paper's settings stay as they were.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub train_steps_cap: Option<usize>,
    /// Step limit of the test episode (paper: 100).
    pub test_steps: usize,
    /// Successes after which a curriculum goal is passed (paper: 1 with
    /// known conditions, 5 when learning them).
    pub successes_to_pass: usize,
    /// When else a curriculum goal is passed ([`Advance`]; not serialized
    /// at the paper's value, so its settings stay as they were).
    #[serde(skip_serializing_if = "Advance::is_successes")]
    pub advance: Advance,
    /// Episodes after which a curriculum goal is given up (reference: 20
    /// with known conditions, 50 when learning them).
    pub max_episodes_per_goal: usize,
    /// Probability of dropping one random element of a learned skill's plan
    /// when expanding it (reference: dead code, so 0).
    pub explore_drop: f64,
    /// When a step counts as a success.
    pub success_rule: SuccessRule,
    /// Keep the agent's current plan from one episode to the next, as the
    /// reference does (its agent object lives through training and test).
    pub keep_plan_between_episodes: bool,
    /// Call refinement at the end of every episode (the reference does).
    pub refine: bool,
    /// Option (not the reference's behaviour): a training episode counts
    /// as a success, and is learned from, only when its trajectory achieves
    /// the goal on its own — replayed noise-free from its start, every step
    /// is one the agent believes succeeds there, and the goal holds at the
    /// end. The reference also learns from episodes that noise finished or
    /// helped (a flip that set the goal, or a step's condition), which
    /// makes learned skills that rely on that flip. `--self-sufficient`.
    pub self_sufficient: bool,
    /// Option (not the reference's behaviour): plan afresh from the
    /// observed state when the head of the plan is believed to fail there,
    /// instead of executing it ([`Agent::check_conditions`]).
    /// `--check-conditions`.
    pub check_conditions: bool,
    /// Option (not the reference's behaviour): after a failed step, try a
    /// primitive whose outcome the condition learner cannot predict in the
    /// observed state instead of a random skill. `--explore active`.
    pub explore_active: bool,
    /// Option: also probe between plan steps ([`Agent::explore_probe`]).
    /// `--explore probe`.
    pub explore_probe: bool,
    /// Option: [`SkillLibrary::tight_refinement`]. `--tight-refinement`.
    pub tight_refinement: bool,
    /// Option: [`SkillLibrary::normal_form`]. `--normal-form`.
    pub normal_form: bool,
    /// Option: [`SkillLibrary::keyed_choice`] and the simulator's
    /// [`Simulator::keyed_noise`]. `--choice keyed`.
    pub keyed_choice: bool,
    /// Option (the reference's optional random start): training episodes
    /// start from the domain's start with Poisson(λ) random variables set;
    /// the test episode starts from the domain's start. A start where the
    /// goal already holds is drawn again (up to 100 times; nothing was
    /// executed, so it is no episode), and an episode that still executed
    /// nothing does not count as a success. `--random-start`.
    pub random_start: Option<f64>,
    /// Option: after every training episode, up to this many single-step
    /// experiments in states the condition model designs
    /// ([`crate::learn::experiments`]). 0: none. `--experiments`.
    pub experiments: usize,
    /// Option: after the curriculum, one question episode per this many
    /// training episodes ([`crate::learn::questions`]), then the last
    /// curriculum goal again until confirmed; only while learning
    /// conditions with probes and `--advance confirmed`, from a fixed start.
    /// 0: none (not serialized, so other settings stay as they were).
    /// `--questions`.
    #[serde(skip_serializing_if = "is_zero")]
    pub questions: usize,
    /// Option: which planner makes the agent's plans
    /// ([`Agent::planner`]). `--planner`.
    pub planner: PlannerKind,
}

/// Default training step limit: the paper's test-episode limit. With the
/// reference's shorter per-domain limits an episode that wanders is cut and
/// retried (more training episodes, cleaner trajectories); with 100 it is
/// more often completed at the first try.
pub const DEFAULT_TRAIN_STEPS: usize = 100;

/// How far above the longest successful training episode so far a
/// goal-following limit reaches ([`TrainConfig::train_limit`]). On the
/// generated task graphs (`hpdc gen random`) no curriculum goal needs more
/// than twice the longest plan of the goals before it (measured at 1,000
/// and 10,000 variables: docs/performance.md, "sixth pass").
pub const FOLLOW_FACTOR: usize = 2;

/// Default ceiling of a goal-following limit: a goal that cannot be
/// reached costs its episodes up to this many steps each. The deepest
/// curriculum goal of `hpdc gen random --vars 100000 --seed 5` needs 2,434
/// steps, so 1,000 would leave its last 2,570 goals failing at the cap.
pub const DEFAULT_TRAIN_STEPS_CAP: usize = 10_000;

impl TrainConfig {
    /// The paper's setting with known conditions.
    pub fn known_conditions(seed: u64) -> TrainConfig {
        TrainConfig {
            seed,
            rec_max: REC_MAX,
            learn_skills: true,
            train_steps: DEFAULT_TRAIN_STEPS,
            train_steps_cap: None,
            test_steps: 100,
            successes_to_pass: 1,
            advance: Advance::Successes,
            max_episodes_per_goal: 20,
            explore_drop: 0.0,
            success_rule: SuccessRule::Contains,
            keep_plan_between_episodes: true,
            refine: true,
            self_sufficient: false,
            check_conditions: false,
            explore_active: false,
            explore_probe: false,
            tight_refinement: false,
            normal_form: false,
            keyed_choice: false,
            random_start: None,
            experiments: 0,
            questions: 0,
            planner: PlannerKind::Regression,
        }
    }

    /// The step limit of a training episode when the longest successful
    /// training episode of this run so far executed `longest` steps: the
    /// fixed `train_steps`, or, following the goal, [`FOLLOW_FACTOR`] times
    /// `longest` between `train_steps` and `train_steps_cap`. A curriculum
    /// grows its goals step by step, so the goals before one tell how long
    /// its plan may be; a fixed limit of 100 cut every episode of every goal
    /// that needs more, and each such goal spent its episodes failing at
    /// the limit (issue #21: from goal ~6,700 of 43,258 on at 100,000
    /// variables). Only what the agent executed is read, as a real
    /// environment allows.
    pub fn train_limit(&self, longest: usize) -> usize {
        match self.train_steps_cap {
            None => self.train_steps,
            Some(cap) => FOLLOW_FACTOR
                .saturating_mul(longest)
                .min(cap)
                .max(self.train_steps),
        }
    }

    /// The paper's setting when learning conditions too.
    pub fn learning_conditions(seed: u64) -> TrainConfig {
        TrainConfig {
            successes_to_pass: 5,
            max_episodes_per_goal: 50,
            ..TrainConfig::known_conditions(seed)
        }
    }
}

/// How one curriculum goal went.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GoalReport {
    pub goal: Cube,
    pub episodes: usize,
    pub successes: usize,
    pub passed: bool,
}

/// What training did.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct Training {
    /// n_train: every training episode.
    pub episodes: usize,
    pub goals: Vec<GoalReport>,
    /// Refinement calls by outcome: not ready, unchanged, refined, removed.
    pub refine_counts: [usize; 4],
    /// Designed experiments run (`--experiments`).
    pub experiments: usize,
    /// Question episodes among `episodes` (`--questions`).
    #[serde(skip_serializing_if = "is_zero")]
    pub questions: usize,
    /// Probe steps after a reached goal (`--advance settled` with
    /// `--explore probe`).
    pub probes: usize,
    /// Every step executed in training: episodes' steps and the probes
    /// after them (not designed experiments).
    pub steps: usize,
}

/// Progress of a run, for the command line's progress display.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress {
    /// Curriculum goal index (== number of goals for the test episode).
    pub goal: usize,
    pub goals: usize,
    /// Training episodes so far.
    pub episodes: usize,
}

/// The curriculum trainer: the paper's loop, with the memo of refinement
/// results it owns (`learn::memo`), which lasts from one episode to the
/// next. [`Trainer::for_model`] keeps results only where the condition
/// model allows it; [`Trainer::with_memo`] takes a memo set up otherwise
/// (one that refines every copy live, for comparisons). The results are
/// the same either way.
pub struct Trainer {
    memo: RefineMemo,
    /// Told of every finished training episode and of the start of the
    /// test (checkpoints and interaction logs, `learn::checkpoint`).
    hook: Option<Hook>,
}

impl std::fmt::Debug for Trainer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Trainer")
            .field("memo", &self.memo)
            .field("hook", &self.hook.is_some())
            .finish()
    }
}

/// What the trainer tells its hook ([`Trainer::set_hook`]).
pub enum Milestone<'a> {
    /// A training episode is over: learned from, experiments run, every
    /// skill refined. Nothing of the run is in flight: a checkpoint taken
    /// here is the whole learning state.
    Episode(EpisodeEnd<'a>),
    /// Training is over; the test episode comes next.
    Test,
}

/// The trainer's position after a training episode.
pub struct EpisodeEnd<'a> {
    pub training: &'a Training,
    /// The curriculum goal's index, and how it has gone so far.
    pub goal_index: usize,
    pub report: &'a GoalReport,
    /// When the episode was learned from: its start state and the steps
    /// skill learning was given (after [`without_idle_probes`]).
    pub learned_from: Option<(&'a crate::ir::State, &'a [crate::ir::SkillId])>,
    pub library: &'a SkillLibrary,
    /// The agent's generator (its position is part of the state).
    pub rng: &'a Rng64,
}

/// The trainer's hook: `Err` stops the run (the error is returned).
pub type Hook = Box<dyn FnMut(&Milestone<'_>) -> Result<(), SimError>>;

/// The built-in world of a run: the domain's simulator (noise keyed as
/// `cfg` says) and, with experiments, the laboratory simulator, each on
/// its own random stream. The one place that makes them, for the plain
/// trainer and for the recorded one (`cli::record`).
pub fn builtin_worlds<'d>(
    domain: &'d Domain,
    cfg: &TrainConfig,
) -> Result<(Simulator<'d>, Option<Simulator<'d>>), SimError> {
    Simulator::validate(domain)?;
    let world = Simulator::new(domain, cfg.seed).keyed_noise(cfg.keyed_choice);
    let lab = (cfg.experiments > 0).then(|| laboratory_simulator(domain, cfg.seed));
    Ok((world, lab))
}

impl Trainer {
    /// A trainer whose memo keeps refinement results when `model`'s
    /// answers are pure and fixed for the run ([`RefineMemo::for_model`]).
    pub fn for_model(model: &dyn ConditionModel) -> Trainer {
        Trainer::with_memo(RefineMemo::for_model(model))
    }

    /// A trainer with the given memo ([`RefineMemo::new`]`(false)` refines
    /// every skill live after every episode).
    pub fn with_memo(memo: RefineMemo) -> Trainer {
        Trainer { memo, hook: None }
    }

    /// Tell `hook` of every finished training episode and of the start of
    /// the test episode.
    pub fn set_hook(&mut self, hook: Hook) {
        self.hook = Some(hook);
    }

    /// The memo, for what it counted (refinements skipped).
    pub fn memo(&self) -> &RefineMemo {
        &self.memo
    }

    /// Train on `domain.curriculum` (skill learning from each success, refine
    /// after every episode) in `env`; designed experiments
    /// (`cfg.experiments`) run in `laboratory`, or in `env` itself when it
    /// is `None`.
    #[allow(clippy::too_many_arguments)]
    pub fn train(
        &mut self,
        domain: &Domain,
        library: &mut SkillLibrary,
        model: &mut dyn ConditionModel,
        agent: &mut Agent,
        env: &mut dyn Environment,
        mut laboratory: Option<&mut dyn Environment>,
        cfg: &TrainConfig,
        rng: &mut Rng64,
        progress: &mut dyn FnMut(Progress),
    ) -> Result<Training, SimError> {
        let mut training = Training::default();
        self.memo.begin(library);
        let goals = domain.curriculum.len();
        let mut lab = (cfg.experiments > 0).then(|| Laboratory::new(cfg.seed));
        // Steps of the longest successful training episode so far: what a
        // goal-following step limit follows (`TrainConfig::train_limit`).
        let mut longest_success = 0;
        // What the test would execute is confirmed only where conditions
        // are learned: a fixed model's refinements need no confirming.
        let confirm =
            cfg.advance == Advance::Confirmed && model.reuse() < crate::library::Reuse::Fixed;
        // Whether a goal may pass once what its success relied on is
        // settled (`settled`, and `confirmed` where conditions are learned).
        let judge_settled = cfg.advance == Advance::Settled || confirm;
        // With questions, the last goal comes again after them
        // (`learn::questions`), from the start every episode had.
        let questions = cfg.questions > 0
            && goals > 0
            && cfg.random_start.is_none()
            && cfg.explore_probe
            && confirm;
        let mut schedule: Vec<(usize, bool)> = (0..goals).map(|g| (g, false)).collect();
        if questions {
            schedule.push((goals - 1, true));
        }
        let mut start = None;
        for (gi, after_questions) in schedule {
            let goal = &domain.curriculum[gi];
            if let (true, Some(start)) = (after_questions, &start) {
                let steps = cfg.train_limit(longest_success);
                crate::learn::questions::ask_questions(
                    domain,
                    library,
                    model,
                    agent,
                    env,
                    cfg,
                    rng,
                    &mut training,
                    steps,
                    start,
                )?;
            }
            let mut report = GoalReport {
                goal: goal.clone(),
                episodes: 0,
                successes: 0,
                passed: false,
            };
            let mut goal_states = std::collections::BTreeSet::new();
            while report.episodes < cfg.max_episodes_per_goal {
                progress(Progress {
                    goal: gi,
                    goals,
                    episodes: training.episodes,
                });
                if !cfg.keep_plan_between_episodes {
                    agent.forget_plan();
                }
                // With `--advance settled`, the states this goal's episodes
                // executed steps in: what "settled" is judged on.
                let mut rec = Recording {
                    inner: &mut *env,
                    states: judge_settled.then_some(&mut goal_states),
                };
                let env = &mut rec;
                let train_steps = cfg.train_limit(longest_success);
                let mut ep = run_episode(env, library, model, agent, goal, train_steps, rng)?;
                // A random start where the goal already holds is drawn again:
                // nothing was executed, so it is no training episode.
                let mut redraws = 0;
                while cfg.random_start.is_some() && ep.executed.is_empty() && redraws < 100 {
                    redraws += 1;
                    ep = run_episode(env, library, model, agent, goal, train_steps, rng)?;
                }
                training.episodes += 1;
                training.steps += ep.executed.len();
                report.episodes += 1;
                start = Some(ep.start.clone());
                let counts = counts_as_success(cfg, library, &*model, &ep, goal)
                    && !(cfg.random_start.is_some() && ep.executed.is_empty());
                // What the test would execute, before this episode's
                // learning and refinement: taken for every success, as any
                // may pass the goal (`--advance confirmed`).
                let plans_before = (confirm && counts).then(|| plan_snapshot(library));
                // What skill learning is given, for the hook (the same pure
                // function `learn_from_episode` applies).
                let mut learned_steps = None;
                let mut settled = false;
                if counts {
                    report.successes += 1;
                    longest_success = longest_success.max(ep.executed.len());
                    if self.hook.is_some() {
                        learned_steps = Some(without_idle_probes(library, &*model, &ep, goal));
                    }
                    // `settled` stops probing once what the episode relied
                    // on is settled; `confirmed` probes while it can
                    // (measured: shorter plans than stopping).
                    let relied =
                        judge_settled.then(|| without_idle_probes(library, &*model, &ep, goal));
                    let stop_probing_when_settled = relied
                        .as_deref()
                        .filter(|_| cfg.advance == Advance::Settled);
                    if cfg.explore_probe && cfg.advance != Advance::Successes {
                        let budget = train_steps.saturating_sub(ep.executed.len());
                        let probes = probe_after_goal(
                            env,
                            library,
                            model,
                            stop_probing_when_settled,
                            budget,
                            cfg,
                            rng,
                        )?;
                        training.probes += probes;
                        training.steps += probes;
                    }
                    if let Some(steps) = &relied {
                        let states = env.states.as_deref().unwrap_or(&EMPTY);
                        settled = relies_on_settled(&*model, steps, states);
                    }
                    let learned = learn_from_episode(library, &*model, &ep, goal, rng);
                    self.memo.learned(library, &learned);
                }
                if let Some(lab) = &mut lab {
                    // Not through the recording: experiments are no episode's
                    // steps, and `hpdc env` runs them in a laboratory of its own.
                    let world: &mut dyn Environment = match &mut laboratory {
                        Some(w) => &mut **w,
                        None => &mut *env.inner,
                    };
                    lab.run(world, library, model, cfg.experiments, cfg.success_rule)?;
                    training.experiments = lab.count;
                }
                if cfg.refine {
                    refine_all(
                        domain,
                        library,
                        &*model,
                        rng,
                        &mut training.refine_counts,
                        &mut self.memo,
                    );
                }
                let confirmed =
                    confirm.then(|| plans_before.is_some_and(|b| b == plan_snapshot(library)));
                let passed =
                    goal_passed(report.successes, cfg.successes_to_pass, settled, confirmed);
                report.passed = passed;
                if let Some(hook) = &mut self.hook {
                    hook(&Milestone::Episode(EpisodeEnd {
                        training: &training,
                        goal_index: gi,
                        report: &report,
                        learned_from: learned_steps.as_deref().map(|s| (&ep.start, s)),
                        library,
                        rng: &*rng,
                    }))?;
                }
                if passed {
                    break;
                }
            }
            training.goals.push(report);
        }
        progress(Progress {
            goal: goals,
            goals,
            episodes: training.episodes,
        });
        Ok(training)
    }

    /// Skill learning from steps that were logged rather than executed now
    /// (`hpdc learn --from LOG`): `steps` from `start` achieved `goal`, so
    /// they become a learned skill (or another way of achieving one), and
    /// every learned skill is refined, as at the end of a training
    /// episode.
    #[allow(clippy::too_many_arguments)]
    pub fn learn_steps(
        &mut self,
        domain: &Domain,
        library: &mut SkillLibrary,
        model: &dyn ConditionModel,
        start: &crate::ir::State,
        goal: &Cube,
        steps: &[crate::ir::SkillId],
        rng: &mut Rng64,
        counts: &mut [usize; 4],
    ) {
        self.memo.begin(library);
        let learned = library.learn_trajectory(start, goal, steps, model, rng);
        self.memo.learned(library, &learned);
        refine_all(domain, library, model, rng, counts, &mut self.memo);
    }

    /// The reference's end-of-episode update, through this trainer's memo
    /// (see the free [`refine_all`]).
    pub fn refine_all(
        &mut self,
        domain: &Domain,
        library: &mut SkillLibrary,
        model: &dyn ConditionModel,
        rng: &mut Rng64,
        counts: &mut [usize; 4],
    ) {
        refine_all(domain, library, model, rng, counts, &mut self.memo);
    }
}

/// With `--advance settled` or `confirmed` and probes: after a training
/// episode reached its goal, spend what is left of its step budget asking
/// questions in the states the agent's own plan reached. Each step
/// executes the primitive the condition model cannot predict there (its
/// hypotheses disagree: either outcome moves a boundary). Stops when the
/// model has no question in the current state, or (`relied`, `settled`)
/// once the conditions the episode relied on are settled, which lets the
/// curriculum advance. Returns the steps
/// executed; the episode's trajectory, already learned from, is not
/// touched, and the next episode starts afresh.
fn probe_after_goal(
    env: &mut Recording<'_>,
    library: &SkillLibrary,
    model: &mut dyn ConditionModel,
    relied: Option<&[crate::ir::SkillId]>,
    budget: usize,
    cfg: &TrainConfig,
    rng: &mut Rng64,
) -> Result<usize, SimError> {
    let mut steps = 0;
    while steps < budget
        && !relied.is_some_and(|relied| {
            relies_on_settled(&*model, relied, env.states.as_deref().unwrap_or(&EMPTY))
        })
    {
        let before = env.state().clone();
        let Some(k) = model.probe(&before, rng) else {
            break;
        };
        let after = env.step(k)?;
        let effect = library.effect(SkillRef::Primitive(k));
        let ok = crate::plan::step_succeeded(effect, &before, &after, cfg.success_rule);
        model.observe(k, &before, ok);
        steps += 1;
    }
    Ok(steps)
}

/// Whether a curriculum goal is passed after an episode: `successes` of
/// `to_pass`, or `settled` (what the success relied on is settled).
/// `confirmed`, under `--advance confirmed` where conditions are learned:
/// whether this episode was a success that left every learned plan as it
/// found it. A failed episode confirms nothing; after [`CONFIRM_MAX`] more
/// successes than `to_pass` the goal passes anyway. `None`: nothing to
/// confirm.
fn goal_passed(successes: usize, to_pass: usize, settled: bool, confirmed: Option<bool>) -> bool {
    let passed = successes >= to_pass || settled;
    match confirmed {
        Some(unchanged) if successes < to_pass + CONFIRM_MAX => passed && unchanged,
        _ => passed,
    }
}

/// Every learned skill's plan: what a test would execute (equal
/// snapshots, equal flattened plans).
fn plan_snapshot(library: &SkillLibrary) -> Vec<(CompositeId, Vec<SkillRef>)> {
    library
        .learned()
        .into_iter()
        .map(|c| (c, library.plan_of(SkillRef::Composite(c)).to_vec()))
        .collect()
}

/// Whether the condition of every primitive in `steps` is settled on
/// `states` (a model that cannot tell is taken as not settled).
pub fn relies_on_settled(
    model: &dyn ConditionModel,
    steps: &[crate::ir::SkillId],
    states: &BTreeSet<State>,
) -> bool {
    let mut seen = BTreeSet::new();
    steps
        .iter()
        .filter(|k| seen.insert(**k))
        .all(|&k| model.certainty_on(k, states).is_some_and(|c| c.settled))
}

static EMPTY: BTreeSet<State> = BTreeSet::new();

/// An environment that also records the state every step starts in.
struct Recording<'a> {
    inner: &'a mut dyn Environment,
    states: Option<&'a mut BTreeSet<State>>,
}

impl Recording<'_> {
    /// Record the state the next step starts in.
    fn record_start(&mut self) {
        if let Some(states) = &mut self.states {
            if !states.contains(self.inner.state()) {
                states.insert(self.inner.state().clone());
            }
        }
    }
}

impl Environment for Recording<'_> {
    fn num_vars(&self) -> usize {
        self.inner.num_vars()
    }
    fn reset(&mut self) -> Result<State, SimError> {
        self.inner.reset()
    }
    fn step(&mut self, skill: crate::ir::SkillId) -> Result<State, SimError> {
        self.record_start();
        self.inner.step(skill)
    }
    fn step_into(&mut self, skill: crate::ir::SkillId, after: &mut State) -> Result<(), SimError> {
        self.record_start();
        self.inner.step_into(skill, after)
    }
    fn state(&self) -> &State {
        self.inner.state()
    }
    fn can_set_state(&self) -> bool {
        self.inner.can_set_state()
    }
    fn set_state(&mut self, s: &State) -> Result<State, SimError> {
        self.inner.set_state(s)
    }
    fn info(&self) -> Option<&str> {
        self.inner.info()
    }
}

/// Whether a training episode is a success that counts towards passing its
/// goal and is learned from: it reached the goal (the reference), and with
/// [`TrainConfig::self_sufficient`] its trajectory also reaches it alone.
pub fn counts_as_success(
    cfg: &TrainConfig,
    library: &SkillLibrary,
    model: &dyn ConditionModel,
    episode: &EpisodeResult,
    goal: &Cube,
) -> bool {
    episode.reached
        && (!cfg.self_sufficient
            || self_sufficient(library, model, &episode.start, &episode.trajectory, goal))
}

/// Whether `steps`, replayed noise-free from `start`, achieve `goal` on
/// their own: before each step the agent does not believe it fails, and
/// `goal` holds after the last (see [`TrainConfig::self_sufficient`]).
pub fn self_sufficient(
    library: &SkillLibrary,
    model: &dyn ConditionModel,
    start: &crate::ir::State,
    steps: &[crate::ir::SkillId],
    goal: &Cube,
) -> bool {
    let mut s = start.clone();
    for &k in steps {
        if model.fails_in(k, &s) {
            return false;
        }
        library.effect(SkillRef::Primitive(k)).apply_to(&mut s);
    }
    goal.holds(&s)
}

/// Skill learning from one successful episode: its successful primitive
/// steps from its start state become a learned skill, or another way of
/// achieving an existing one ([`SkillLibrary::learn_trajectory`]).
pub fn learn_from_episode(
    library: &mut SkillLibrary,
    model: &dyn ConditionModel,
    episode: &EpisodeResult,
    goal: &Cube,
    rng: &mut Rng64,
) -> LearnOutcome {
    let steps = without_idle_probes(library, model, episode, goal);
    library.learn_trajectory(&episode.start, goal, &steps, model, rng)
}

/// The episode's successful steps without the probes nothing after them
/// relied on (`--explore probe`): a probe is kept only when one of its
/// effect literals is in the goal or may be needed (by the condition
/// model's most specific hypothesis) by a later kept step. The experiments
/// are not part of how the goal was achieved, and a learned skill that
/// repeats them would carry their effects into every plan that uses it.
/// Conservative: where the model cannot bound a step's needs, every probe
/// before it is kept.
pub fn without_idle_probes(
    library: &SkillLibrary,
    model: &dyn ConditionModel,
    episode: &EpisodeResult,
    goal: &Cube,
) -> Vec<crate::ir::SkillId> {
    let steps = &episode.trajectory;
    if !episode.probes.iter().any(|&p| p) {
        return steps.clone();
    }
    // Literals a later kept step (or the goal) may need, by polarity: a
    // step may need `v` and an earlier one `!v`.
    let n = goal.num_vars();
    let mut needed = [crate::ir::Bits::zeros(n), crate::ir::Bits::zeros(n)];
    let need = |needed: &mut [crate::ir::Bits; 2], c: &Cube| {
        for (v, b) in c.literals() {
            needed[usize::from(b)].set(v, true);
        }
    };
    need(&mut needed, goal);
    let mut bounded = true;
    let mut keep = vec![true; steps.len()];
    for i in (0..steps.len()).rev() {
        let k = steps[i];
        let effect = library.effect(SkillRef::Primitive(k));
        if episode.probes.get(i) == Some(&true)
            && bounded
            && !effect
                .literals()
                .any(|(v, b)| needed[usize::from(b)].get(v))
        {
            keep[i] = false;
            continue;
        }
        match model.may_need(k) {
            Some(c) => need(&mut needed, &c),
            None => bounded = false,
        }
    }
    steps
        .iter()
        .zip(keep)
        .filter_map(|(&k, kept)| kept.then_some(k))
        .collect()
}

/// The reference's end-of-episode update: every learned skill in the index,
/// key by key in insertion order, is refined towards its key. As in the
/// reference (which removes from the list it is iterating), the skill after
/// one that refinement removed is not visited this time. Every copy whose
/// last refinement `memo` still holds (see `learn::memo`) is skipped: same
/// outcomes, same library, same draws.
fn refine_all(
    domain: &Domain,
    library: &mut SkillLibrary,
    model: &dyn ConditionModel,
    rng: &mut Rng64,
    counts: &mut [usize; 4],
    memo: &mut RefineMemo,
) {
    // Facts about the library's plans, shared by the refinements of this
    // pass and, with a pure and fixed condition model, kept for the next
    // (`refine` forgets the ones a plan change affects).
    let mut cache = memo.take_facts();
    // The pass meets every copy in the index, key by key, and refines
    // live the learned ones whose outcome the memo does not keep; the kept
    // ones it reports as they are. Walking every list every episode cost
    // a tenth of training on large domains, so only the pending copies are
    // visited, in the same order, and the kept outcomes are counted from
    // the memo's totals: those the pass meets are the ones kept at the
    // start, less the ones a live refinement drops before the pass gets
    // to them (they are refined live when it does) and the ones it steps
    // over.
    memo.sync(library);
    let mut kept = memo.kept_counts();
    let mut after = None;
    while let Some(at) = memo.next_pending(after) {
        let c = at.1;
        let key = library.composites[c].key;
        let me = SkillRef::Composite(c);
        let list_at = key.and_then(|k| library.skills_under(k).iter().position(|&r| r == me));
        if memo.fresh_caches() {
            cache = RefineCache::default();
        }
        let outcome = refine_live(domain, library, model, rng, &mut cache, memo, c);
        counts[outcome.slot()] += 1;
        memo.visited(at, outcome);
        for (d, was) in memo.take_dropped(library) {
            if RefineMemo::position(library, d) > Some(at) {
                kept[was.slot()] -= 1;
            }
        }
        after = Some(at);
        // As in the reference, which removes from the list it iterates,
        // the entry after a removed copy is not visited this time.
        if outcome == RefineOutcome::Removed {
            let next = key
                .zip(list_at)
                .and_then(|(k, i)| library.skills_under(k).get(i));
            if let Some(&SkillRef::Composite(s)) = next {
                if let Some(was) = memo.lookup(s) {
                    kept[was.slot()] -= 1;
                }
                after = RefineMemo::position(library, s).or(after);
            }
        }
    }
    for (slot, n) in kept.into_iter().enumerate() {
        counts[slot] += n;
        memo.skipped += n;
    }
    memo.keep_facts(cache);
}

/// Refine `c` now, telling `memo` what changed and what it read.
fn refine_live(
    domain: &Domain,
    library: &mut SkillLibrary,
    model: &dyn ConditionModel,
    rng: &mut Rng64,
    cache: &mut RefineCache,
    memo: &mut RefineMemo,
    c: CompositeId,
) -> RefineOutcome {
    cache.set_unnamed(memo.unnamed(c).then_some(c));
    let outcome = if !memo.enabled() {
        refine(library, c, domain, model, rng, cache).outcome
    } else {
        let before = Visible::of(library, c);
        let r = refine(library, c, domain, model, rng, cache);
        let (outcome, errored) = (r.outcome, r.from_error);
        if let Some(before) = &before {
            memo.refined(library, c, before, outcome == RefineOutcome::Removed);
        }
        if !errored {
            memo.record(library, domain, c, outcome, cache.read_keys());
        }
        outcome
    };
    cache.set_unnamed(None);
    if memo.after_refinement(library, c, outcome) {
        // Nothing can ask about it again; forget what was known anyway.
        cache.plan_changed(c);
    }
    outcome
}

/// One whole run: training (unless `cfg.learn_skills` is off), then the
/// test episode on `goal`. `library` is the starting library (primitives,
/// written composites); `model` what the agent believes about conditions.
pub struct RunOutcome {
    pub training: Training,
    pub test: EpisodeResult,
    pub library: SkillLibrary,
}

impl Trainer {
    /// Run the paper's loop once in the domain's simulator: training
    /// (unless `cfg.learn_skills` is off), then the test episode on `goal`.
    /// Designed experiments run in a simulator of their own
    /// (`learn::experiments`).
    pub fn run(
        &mut self,
        domain: &Domain,
        library: SkillLibrary,
        model: &mut dyn ConditionModel,
        cfg: &TrainConfig,
        goal: &Cube,
        progress: &mut dyn FnMut(Progress),
    ) -> Result<RunOutcome, SimError> {
        let (mut world, mut lab) = builtin_worlds(domain, cfg)?;
        let lab = lab.as_mut().map(|s| s as &mut dyn Environment);
        self.run_in(domain, library, model, cfg, goal, progress, &mut world, lab)
    }

    /// [`Trainer::run`] acting in `world` (the domain's simulator, or an
    /// external environment), with designed experiments in `laboratory`,
    /// or in `world` when it is `None`. Random starts (`cfg.random_start`)
    /// are imposed on `world` through its `set_state`, for training
    /// episodes only.
    #[allow(clippy::too_many_arguments)]
    pub fn run_in(
        &mut self,
        domain: &Domain,
        library: SkillLibrary,
        model: &mut dyn ConditionModel,
        cfg: &TrainConfig,
        goal: &Cube,
        progress: &mut dyn FnMut(Progress),
        world: &mut dyn Environment,
        laboratory: Option<&mut dyn Environment>,
    ) -> Result<RunOutcome, SimError> {
        let mut library = library;
        library.tight_refinement = cfg.tight_refinement;
        library.normal_form = cfg.normal_form;
        library.keyed_choice = cfg.keyed_choice;
        let mut rng = rng_for(cfg.seed, stream::AGENT);
        let mut agent = Agent::new(cfg.rec_max);
        agent.explore_drop = cfg.explore_drop;
        agent.success_rule = cfg.success_rule;
        agent.check_conditions = cfg.check_conditions;
        agent.explore_active = cfg.explore_active;
        agent.explore_probe = cfg.explore_probe;
        agent.planner = cfg.planner;
        let training = if cfg.learn_skills {
            let mut starts = cfg
                .random_start
                .map(|lambda| RandomStart::new(&mut *world, lambda, cfg.seed));
            let env: &mut dyn Environment = match &mut starts {
                Some(s) => s,
                None => &mut *world,
            };
            self.train(
                domain,
                &mut library,
                model,
                &mut agent,
                env,
                laboratory,
                cfg,
                &mut rng,
                progress,
            )?
        } else {
            Training::default()
        };
        if !cfg.keep_plan_between_episodes {
            agent.forget_plan();
        }
        if let Some(hook) = &mut self.hook {
            hook(&Milestone::Test)?;
        }
        // Random starts and `--explore active` are for training; the test
        // starts from the world's own start and exploits.
        agent.explore_active = false;
        agent.explore_probe = false;
        let test = run_episode(
            world,
            &library,
            model,
            &mut agent,
            goal,
            cfg.test_steps,
            &mut rng,
        )?;
        Ok(RunOutcome {
            training,
            test,
            library,
        })
    }
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ir::{Bits, Condition, Effect, Precondition, Primitive, Skill, SkillKind};
    use crate::library::KnownConditions;

    /// make_a; make_b; make_c needs a & b.
    fn domain() -> Domain {
        let n = 3;
        let prim = |name: &str, e: usize, pre: &[usize]| Skill {
            name: name.into(),
            kind: SkillKind::Primitive(Primitive {
                pre: Precondition::Known(if pre.is_empty() {
                    Condition::always(n)
                } else {
                    Condition::from_cube(Cube::from_literals(n, pre.iter().map(|&p| (p, true))))
                }),
                effect: Effect::from_literals(n, [(e, true)]),
                fail: 0.0,
                belief: None,
            }),
        };
        Domain {
            name: "t".into(),
            vars: vec!["a".into(), "b".into(), "c".into()],
            skills: vec![
                prim("make_a", 0, &[]),
                prim("make_b", 1, &[]),
                prim("make_c", 2, &[0, 1]),
            ],
            noise: 0.0,
            start: Bits::zeros(n),
            curriculum: vec![],
            goal: None,
        }
    }

    #[test]
    fn a_goal_passes_confirmed_only_by_a_success_that_changed_no_plan() {
        // The paper's rule, and settled's.
        assert!(!goal_passed(4, 5, false, None));
        assert!(goal_passed(5, 5, false, None));
        assert!(goal_passed(2, 5, true, None));
        // The fifth success changed a plan: not passed, nor by a failed
        // episode after it (`train` gives a failure `Some(false)`: it
        // takes no snapshot)...
        assert!(!goal_passed(5, 5, false, Some(false)));
        // ...but by the next success that changes nothing,
        assert!(goal_passed(6, 5, false, Some(true)));
        // and, at the cap, whatever the plans do.
        assert!(!goal_passed(9, 5, false, Some(false)));
        assert!(goal_passed(5 + CONFIRM_MAX, 5, false, Some(false)));
        // Confirming never passes a goal early,
        assert!(!goal_passed(4, 5, false, Some(true)));
        // but settled conditions do, once the success changed no plan.
        assert!(goal_passed(2, 5, true, Some(true)));
        assert!(!goal_passed(2, 5, true, Some(false)));
    }

    #[test]
    fn self_sufficient_needs_every_step_believed_to_succeed_and_the_goal() {
        let d = domain();
        let lib = SkillLibrary::from_domain(&d);
        let m = KnownConditions { domain: &d };
        let c = Cube::from_literals(3, [(2, true)]);
        let start = Bits::zeros(3);
        assert!(self_sufficient(&lib, &m, &start, &[0, 1, 2], &c));
        // make_c ran with `a` set by noise, not by a step.
        assert!(!self_sufficient(&lib, &m, &start, &[1, 2], &c));
        // The goal itself was flipped on by noise.
        assert!(!self_sufficient(&lib, &m, &start, &[0, 1], &c));
        // What the start state gives counts.
        let a = Bits::from_indices(3, [0]);
        assert!(self_sufficient(&lib, &m, &a, &[1, 2], &c));
    }

    #[test]
    fn a_noise_finished_episode_is_not_learned_from_when_self_sufficient() {
        // An episode where noise set `a`: its successful steps are
        // make_b, make_c.
        let d = domain();
        let mut lib = SkillLibrary::from_domain(&d);
        let m = KnownConditions { domain: &d };
        let c = Cube::from_literals(3, [(2, true)]);
        let ep = EpisodeResult {
            reached: true,
            start: Bits::zeros(3),
            executed: vec![1, 2],
            succeeded: vec![true, true],
            trajectory: vec![1, 2],
            probes: vec![false, false],
            plan_time: std::time::Duration::ZERO,
            plan_calls: 1,
            wall_time: std::time::Duration::ZERO,
            end: Bits::from_indices(3, [0, 1, 2]),
        };
        let cfg = TrainConfig {
            self_sufficient: true,
            ..TrainConfig::known_conditions(0)
        };
        assert!(!counts_as_success(&cfg, &lib, &m, &ep, &c));
        let faithful = TrainConfig::known_conditions(0);
        assert!(counts_as_success(&faithful, &lib, &m, &ep, &c));
        // With `a` achieved by a step it counts.
        let mut whole = ep.clone();
        whole.trajectory = vec![0, 1, 2];
        assert!(counts_as_success(&cfg, &lib, &m, &whole, &c));
        // The faithful mode learns a skill from it.
        let mut rng = rng_for(0, stream::AGENT);
        assert!(matches!(
            learn_from_episode(&mut lib, &m, &ep, &c, &mut rng),
            LearnOutcome::NewSkill(_)
        ));
    }

    /// A model that bounds every skill's needs by a fixed cube.
    struct Needs(Vec<Option<Cube>>);

    impl ConditionModel for Needs {
        fn condition(&self, _: crate::ir::SkillId, _: &crate::ir::State, _: &mut Rng64) -> Cube {
            Cube::empty(3)
        }
        fn fails_in(&self, _: crate::ir::SkillId, _: &crate::ir::State) -> bool {
            false
        }
        fn is_ready(&self, _: crate::ir::SkillId) -> bool {
            true
        }
        fn observe(&mut self, _: crate::ir::SkillId, _: &crate::ir::State, _: bool) {}
        fn summary(&self, _: crate::ir::SkillId) -> crate::library::ConditionSummary {
            crate::library::ConditionSummary {
                condition: None,
                samples: 0,
                successes: 0,
                ready: true,
            }
        }
        fn may_need(&self, skill: crate::ir::SkillId) -> Option<Cube> {
            self.0[skill].clone()
        }
    }

    fn probed_episode(trajectory: Vec<usize>, probes: Vec<bool>) -> EpisodeResult {
        EpisodeResult {
            reached: true,
            start: Bits::zeros(3),
            executed: trajectory.clone(),
            succeeded: vec![true; trajectory.len()],
            trajectory,
            probes,
            plan_time: std::time::Duration::ZERO,
            plan_calls: 1,
            wall_time: std::time::Duration::ZERO,
            end: Bits::from_indices(3, [0, 1, 2]),
        }
    }

    #[test]
    fn probes_nothing_later_needs_are_not_learned_from() {
        let d = domain();
        let lib = SkillLibrary::from_domain(&d);
        let goal = Cube::from_literals(3, [(2, true)]);
        let ab = Cube::from_literals(3, [(0, true), (1, true)]);
        let only_b = Cube::from_literals(3, [(1, true)]);
        // make_c may need a and b: the probe make_a is kept.
        let m = Needs(vec![Some(Cube::empty(3)), Some(Cube::empty(3)), Some(ab)]);
        let ep = probed_episode(vec![0, 1, 2], vec![true, false, false]);
        assert_eq!(without_idle_probes(&lib, &m, &ep, &goal), vec![0, 1, 2]);
        // make_c needs only b: the probe make_a was idle.
        let m = Needs(vec![
            Some(Cube::empty(3)),
            Some(Cube::empty(3)),
            Some(only_b),
        ]);
        assert_eq!(without_idle_probes(&lib, &m, &ep, &goal), vec![1, 2]);
        // A model that cannot bound make_c's needs keeps every probe.
        let m = Needs(vec![Some(Cube::empty(3)), Some(Cube::empty(3)), None]);
        assert_eq!(without_idle_probes(&lib, &m, &ep, &goal), vec![0, 1, 2]);
        // A probe whose effect is the goal is kept; plan steps always are.
        let m = Needs(vec![Some(Cube::empty(3)); 3]);
        let ep = probed_episode(vec![0, 1, 2], vec![false, true, true]);
        assert_eq!(without_idle_probes(&lib, &m, &ep, &goal), vec![0, 2]);
    }
}
