//! The named profiles of `--profile`: one table entry each, holding a value
//! for every setting a run has, and the reference's own domains, whose
//! training step limits the `reference` profile uses.
//!
//! What it is for: a profile is a complete set of defaults, so adding one
//! (as `hpdc` was) is adding one entry to
//! [`PROFILES`]; the help text of every profile-dependent flag and the
//! profile list of `hpdc run --help` are generated from the table.
//!
//! What it must never do: change a value of the `paper` profile (it is
//! the paper's method, and every identity output of `--profile paper`
//! depends on it), or match a
//! reference domain by name alone (a user's own `domain crafting` with
//! other variables is not the reference's crafting).

use crate::ir::Domain;
use crate::learn::curriculum::{
    Advance, DEFAULT_TRAIN_STEPS, DEFAULT_TRAIN_STEPS_CAP, FOLLOW_FACTOR,
};
use crate::plan::{PlannerKind, SuccessRule};

/// Which condition learner a run uses when it learns conditions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LearnerChoice {
    /// The paper's: orthogonal matching pursuit + Gaussian mixture.
    OmpGmm,
    /// Most specific conjunction, refuted by counted evidence.
    VersionSpace,
}

/// After a failed step, which skill the agent tries (training only).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Explore {
    /// A uniformly random skill (the reference).
    Random,
    /// A primitive the condition learner cannot predict there.
    Active,
    /// `Active`, and such a primitive between plan steps too.
    Probe,
}

/// Which unpredictable skill a version-space probe tries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ProbeOrder {
    Random,
    FewestSuccesses,
}

/// How a random skill (and a noise flip's variable) is chosen among
/// candidates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Choice {
    /// The candidate at a uniformly drawn index (the reference).
    Indexed,
    /// The candidate whose name scores lowest under one draw
    /// (`SkillLibrary::keyed_choice`): adding an unrelated skill or
    /// variable shifts no other choice.
    Keyed,
}

/// A training episode's step limit as a profile states it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepLimit {
    /// The same limit on every domain.
    Fixed(usize),
    /// The reference's per-domain limit on one of its domains
    /// ([`REFERENCE_DOMAINS`]), else this.
    Reference { otherwise: usize },
    /// A limit that follows the curriculum's goals: twice the longest
    /// successful training episode so far, at least `floor`, at most `cap`
    /// ([`crate::learn::curriculum::TrainConfig::train_limit`]). A goal
    /// deeper than the fixed limit is then trained within its limit
    /// instead of failing every episode at it (issue #21).
    FollowGoal { floor: usize, cap: usize },
}

impl StepLimit {
    /// The limit on `domain`; for [`StepLimit::FollowGoal`], its floor.
    pub fn on(self, domain: &Domain) -> usize {
        match self {
            StepLimit::Fixed(n) => n,
            StepLimit::Reference { otherwise } => {
                reference_domain(domain).map_or(otherwise, |r| r.episode_steps)
            }
            StepLimit::FollowGoal { floor, .. } => floor,
        }
    }

    /// The ceiling of a limit that follows the goal; `None` for a fixed one.
    pub fn cap(self) -> Option<usize> {
        match self {
            StepLimit::FollowGoal { cap, .. } => Some(cap),
            _ => None,
        }
    }
}

/// Every setting a profile gives a value to. A flag given on the command
/// line overrides its field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Defaults {
    pub rec_max: usize,
    pub max_steps: usize,
    pub success_rule: SuccessRule,
    pub fresh_plan: bool,
    pub check_conditions: bool,
    pub explore_drop: f64,
    pub choice: Choice,
    pub train_steps: StepLimit,
    pub random_start: Option<f64>,
    pub self_sufficient: bool,
    pub tight_refinement: bool,
    /// A refined plan in normal form (`learn::refine::normal`).
    pub normal_form: bool,
    pub condition_learner: LearnerChoice,
    pub gmm_components: usize,
    pub omp_tolerance: f64,
    pub gmm_min_successes: usize,
    pub every_sample: bool,
    pub explore: Explore,
    pub probe_order: ProbeOrder,
    pub experiments: usize,
    /// One question episode per this many training episodes after the
    /// curriculum (`learn::questions`); 0: none.
    pub questions: usize,
    /// `version-space`: the rate at which an outcome may be mislabelled
    /// (`LearnerParams::noise_rate`); 0: every outcome is exact, as in
    /// the built-in simulator, whose noise flips state variables and
    /// never an outcome.
    pub label_noise: f64,
    pub planner: PlannerKind,
    pub advance: Advance,
}

/// A named profile.
#[derive(Debug, PartialEq)]
pub struct Profile {
    pub name: &'static str,
    /// One line for `hpdc run --help`.
    pub about: &'static str,
    pub defaults: Defaults,
}

/// The paper's stated settings (shared/design/reference-behaviour.md).
const PAPER: Defaults = Defaults {
    rec_max: crate::plan::REC_MAX,
    max_steps: 100,
    success_rule: SuccessRule::Contains,
    fresh_plan: false,
    check_conditions: false,
    explore_drop: 0.0,
    choice: Choice::Indexed,
    train_steps: StepLimit::Fixed(DEFAULT_TRAIN_STEPS),
    random_start: None,
    self_sufficient: false,
    tight_refinement: false,
    normal_form: false,
    condition_learner: LearnerChoice::OmpGmm,
    gmm_components: 3,
    omp_tolerance: 3.0,
    gmm_min_successes: 2,
    every_sample: false,
    explore: Explore::Random,
    probe_order: ProbeOrder::Random,
    experiments: 0,
    questions: 0,
    label_noise: 0.002,
    planner: PlannerKind::Regression,
    advance: Advance::Successes,
};

/// The best measured on the paper's four domains and the user-style ones
/// (issue #17; README, "Profiles", has the figures against `paper` on the
/// same seeds): each change is an option of the paper's loop, not another
/// method, and each assumes only what a real environment allows (executing
/// skills and observing states: no random starts, no designed experiments).
/// The default.
const HPDC: Defaults = Defaults {
    tight_refinement: true,
    // Runs that learned the same thing keep the same plans, so exports of
    // converged runs are the same file (issue #19; README, "Reviewing
    // learned libraries").
    normal_form: true,
    condition_learner: LearnerChoice::VersionSpace,
    explore: Explore::Probe,
    // Known conditions: within 1.1x of the optimum on every example and
    // user-style fixture (paper: up to 3.3x); README, "The planner".
    planner: PlannerKind::Search,
    // A goal needing more than 100 steps is trained within its limit
    // (issue #21; docs/performance.md, "sixth pass").
    train_steps: StepLimit::FollowGoal {
        floor: DEFAULT_TRAIN_STEPS,
        cap: DEFAULT_TRAIN_STEPS_CAP,
    },
    // A goal passes once its plans, as learning left them, have run; and
    // each success's leftover steps go to probes (README, "`--advance`").
    advance: Advance::Confirmed,
    // After the curriculum, travel to states that settle a literal the
    // plans' states never tested, then confirm the last goal again
    // (README, "Session 11"); one per 3 training episodes since session
    // 13, when one primitive's unreachable questions stopped ending them.
    questions: 3,
    // Outcomes are exact: a success outside `S` is evidence, and a
    // failure where all of `S` held names the two variables every success
    // had one of (README, "Session 12").
    label_noise: 0.0,
    ..PAPER
};

/// Every profile; the first is the default. Adding a profile is adding an
/// entry.
pub const PROFILES: &[Profile] = &[
    Profile {
        name: "hpdc",
        about: "the best measured (the default): the complete search planner, the \
                version-space learner with probes, and refinement that never lengthens a \
                plan (README, \"Profiles\")",
        defaults: HPDC,
    },
    Profile {
        name: "paper",
        about: "the paper's method as reference-behaviour.md states it",
        defaults: PAPER,
    },
    Profile {
        name: "reference",
        about: "the authors' reference code: its planner depth, success test, mixture \
                and training step limits",
        defaults: Defaults {
            rec_max: 2,
            success_rule: SuccessRule::Exact,
            gmm_components: 1,
            omp_tolerance: 2.0,
            train_steps: StepLimit::Reference {
                otherwise: DEFAULT_TRAIN_STEPS,
            },
            ..PAPER
        },
    },
];

/// The default profile.
pub fn default_profile() -> &'static Profile {
    &PROFILES[0]
}

/// The profile called `name`; otherwise a message listing them all (for
/// clap: `--profile` is parsed with this, so an unknown name is a usage
/// error).
pub fn profile_named(name: &str) -> Result<&'static Profile, String> {
    PROFILES.iter().find(|p| p.name == name).ok_or_else(|| {
        format!(
            "unknown profile `{name}`; profiles: {}",
            PROFILES
                .iter()
                .map(|p| p.name)
                .collect::<Vec<_>>()
                .join(", ")
        )
    })
}

/// One of the reference's benchmark domains
/// (shared/data/reference-domains.json).
#[derive(Debug)]
pub struct ReferenceDomain {
    pub name: &'static str,
    /// Its state variables in order: a file is this domain only if it has
    /// exactly these.
    pub vars: RefVars,
    /// The reference's step limit of a training episode there.
    pub episode_steps: usize,
}

/// A reference domain's variables.
#[derive(Debug)]
pub enum RefVars {
    Named(&'static [&'static str]),
    /// `v0` … `v{n-1}`.
    Numbered(usize),
}

impl RefVars {
    fn matches(&self, vars: &[String]) -> bool {
        match self {
            RefVars::Named(names) => {
                names.len() == vars.len() && names.iter().zip(vars).all(|(a, b)| *a == b)
            }
            RefVars::Numbered(n) => {
                vars.len() == *n && vars.iter().enumerate().all(|(i, v)| *v == format!("v{i}"))
            }
        }
    }
}

/// The reference's domains and their training step limits.
pub const REFERENCE_DOMAINS: &[ReferenceDomain] = &[
    ReferenceDomain {
        name: "crafting",
        vars: RefVars::Named(&[
            "wood",
            "stone",
            "string",
            "firewood",
            "stick",
            "arrow",
            "bow",
            "stone_pickaxe",
            "coal",
            "iron_ore",
            "silver_ore",
            "furnace_lit",
            "iron",
            "silver",
            "iron_pickaxe",
            "silverware",
            "gold_ore",
            "diamond",
            "gold",
            "earrings",
            "goldware",
            "necklace",
        ]),
        episode_steps: 20,
    },
    ReferenceDomain {
        name: "baking",
        vars: RefVars::Named(&[
            "egg",
            "egg_broken",
            "egg_whisked",
            "egg_poured",
            "flour",
            "flour_added",
            "sugar",
            "sugar_poured",
            "salt",
            "salt_added",
            "oil",
            "oil_poured",
            "milk",
            "milk_poured",
            "liquids_mixed",
            "solids_mixed",
            "batter_mixed",
            "butter",
            "tray",
            "tray_oiled",
            "chocolate",
            "chocolate_chips",
            "chocolate_chips_mixed_in",
            "chocolate_batter_poured",
            "oven_on",
            "chocolate_cookies",
            "sultanas",
            "sultanas_mixed_in",
            "sultana_batter_poured",
            "sultana_cookies",
        ]),
        episode_steps: 40,
    },
    ReferenceDomain {
        name: "drawer",
        vars: RefVars::Named(&[
            "drawer_open",
            "spoon_out_of_cup",
            "box_pushed_aside",
            "pen_in_drawer",
            "cup_in_drawer",
            "drawer_closed",
        ]),
        episode_steps: 10,
    },
    ReferenceDomain {
        name: "random100",
        vars: RefVars::Numbered(100),
        episode_steps: 100,
    },
];

/// The reference domain `domain` is, by name and variables.
pub fn reference_domain(domain: &Domain) -> Option<&'static ReferenceDomain> {
    REFERENCE_DOMAINS
        .iter()
        .find(|r| r.name == domain.name && r.vars.matches(&domain.vars))
}

/// A profile-dependent setting's value in words, for `--help`.
fn describe(d: &Defaults, flag: &str) -> String {
    let on_off = |b: bool| if b { "on" } else { "off" }.to_string();
    match flag {
        "rec-max" => d.rec_max.to_string(),
        "max-steps" => d.max_steps.to_string(),
        "success-rule" => super::rule_name(d.success_rule).to_string(),
        "fresh-plan" => on_off(d.fresh_plan),
        "check-conditions" => on_off(d.check_conditions),
        "explore-drop" => d.explore_drop.to_string(),
        "choice" => super::choice_name(d.choice).to_string(),
        "train-steps" => match d.train_steps {
            StepLimit::Fixed(n) => n.to_string(),
            StepLimit::Reference { otherwise } => format!(
                "{} on the reference's domains, else {otherwise}",
                REFERENCE_DOMAINS
                    .iter()
                    .map(|r| format!("{} {}", r.name, r.episode_steps))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            StepLimit::FollowGoal { floor, cap } => format!(
                "{FOLLOW_FACTOR} × the longest successful training episode so far, \
                 from {floor} to {cap}"
            ),
        },
        "random-start" => d.random_start.map_or("off".to_string(), |l| l.to_string()),
        "self-sufficient" => on_off(d.self_sufficient),
        "tight-refinement" => on_off(d.tight_refinement),
        "normal-form" => on_off(d.normal_form),
        "condition-learner" => super::learner_name(d.condition_learner).to_string(),
        "gmm-components" => d.gmm_components.to_string(),
        "omp-tolerance" => d.omp_tolerance.to_string(),
        "gmm-min-successes" => d.gmm_min_successes.to_string(),
        "every-sample" => on_off(d.every_sample),
        "explore" => super::explore_name(d.explore).to_string(),
        "probe-order" => super::probe_order_name(d.probe_order).to_string(),
        "experiments" => d.experiments.to_string(),
        "questions" => d.questions.to_string(),
        "planner" => super::planner_name(d.planner).to_string(),
        "advance" => super::advance_name(d.advance).to_string(),
        _ => String::new(),
    }
}

/// The flags whose default a profile sets, as `hpdc run` spells them.
pub const PROFILE_FLAGS: &[&str] = &[
    "rec-max",
    "max-steps",
    "success-rule",
    "fresh-plan",
    "check-conditions",
    "explore-drop",
    "choice",
    "train-steps",
    "random-start",
    "self-sufficient",
    "tight-refinement",
    "normal-form",
    "condition-learner",
    "gmm-components",
    "omp-tolerance",
    "gmm-min-successes",
    "every-sample",
    "explore",
    "probe-order",
    "experiments",
    "questions",
    "planner",
    "advance",
];

/// `[default: …]` for `flag`: one value when every profile agrees,
/// otherwise each profile's.
pub fn default_note(flag: &str) -> String {
    let values: Vec<String> = PROFILES
        .iter()
        .map(|p| describe(&p.defaults, flag))
        .collect();
    if values.iter().all(|v| *v == values[0]) {
        format!("[default: {}]", values[0])
    } else {
        let each: Vec<String> = PROFILES
            .iter()
            .zip(&values)
            .map(|(p, v)| format!("{} {v}", p.name))
            .collect();
        format!("[default: {}]", each.join("; "))
    }
}

/// The profile list of a command's `--help` (`run`, `bench`, `plan`,
/// `learn`): for each profile, how it differs from the default in the
/// settings `flags` (those the command has; `plan` has only the planner's,
/// so its list does not name learning settings it ignores).
pub fn profiles_help(flags: &[&str]) -> String {
    let mut text = String::from(
        "Profiles (--profile NAME): a value for every setting; a flag given overrides its \
         profile's value. `settings` in --json lists the effective ones.\n",
    );
    for (i, p) in PROFILES.iter().enumerate() {
        let differs: Vec<String> = PROFILE_FLAGS
            .iter()
            .filter(|f| flags.contains(f))
            .filter(|f| i > 0 && describe(&p.defaults, f) != describe(&PROFILES[0].defaults, f))
            .map(|f| format!("--{f} {}", describe(&p.defaults, f)))
            .collect();
        text.push_str(&format!("  {:<10} {}", p.name, p.about));
        if !differs.is_empty() {
            text.push_str(&format!(
                "\n  {:<10} (differs from {}: {})",
                "",
                PROFILES[0].name,
                differs.join(", ")
            ));
        }
        text.push('\n');
    }
    text
}
