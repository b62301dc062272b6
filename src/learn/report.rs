//! Results of `hpdc run`: one run's figures, the learned-skills table (the
//! paper's Table I), learned versus true conditions, the summary over
//! several runs, and their human and JSON renderings.
//!
//! What it is for: turning a [`RunOutcome`] into what cli.md promises
//! (`--json` fields: domain, goal, seed, goal_reached, plan_length,
//! train_episodes, plan_time_s, episode_time_s, learned_skills, conditions;
//! with `--runs`: runs, mean, sd).
//!
//! What it must never do: print in hash order or let anything but the
//! timings depend on the machine.

use super::curriculum::RunOutcome;
use crate::ir::{Condition, Cube, Domain, Precondition, State};
use crate::library::{Certainty, ConditionModel, SkillLibrary, SkillRef};
use serde::Serialize;
use std::collections::BTreeSet;
use std::fmt::Write as _;

/// One learned skill as the paper's Table I shows it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct SkillRow {
    /// `skill(v)`: the unit effect it is indexed (and refined) under.
    pub name: String,
    /// Its whole effect, as `.hpd` literals.
    pub effect: String,
    /// Its plan, learned skills written `skill(v)`.
    pub plan: Vec<String>,
    /// The primitive skills it finally runs.
    pub flattened: Vec<String>,
    pub refined: bool,
}

/// A primitive skill's learned and true condition.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct ConditionRow {
    pub skill: String,
    /// What the agent believes, as a `.hpd` condition (`none` when empty).
    pub learned: String,
    #[serde(rename = "true")]
    pub truth: String,
    pub differs: bool,
    /// Right, wrong, not identifiable from the states seen, or uncertain
    /// ([`classify`]); only from a learner that keeps the states it saw.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub class: Option<ConditionClass>,
    /// Whether the learner says its condition is settled (absent when it
    /// cannot tell).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub settled: Option<bool>,
    /// When not settled: the conditions still consistent with the data,
    /// most general first.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub candidates: Vec<String>,
}

/// How a learned condition compares with the truth (issue #17).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ConditionClass {
    /// The same condition (as sets of literal sets).
    Right,
    /// Different, but equal on every visited state where the skill's
    /// effect did not already hold: the states seen cannot tell them
    /// apart, so no learner could have done better without other start
    /// states.
    NotIdentifiable,
    /// Different, and the learner says so: its condition is not settled.
    Uncertain,
    /// Different on a state the agent saw, and the learner believes it.
    Wrong,
}

impl ConditionClass {
    pub fn label(self) -> &'static str {
        match self {
            ConditionClass::Right => "right",
            ConditionClass::NotIdentifiable => "not identifiable",
            ConditionClass::Uncertain => "uncertain",
            ConditionClass::Wrong => "wrong",
        }
    }
}

/// Classify a primitive's learned condition against its true one.
/// `visited`: the states steps were executed in; `certainty`: what the
/// learner says of its own condition (`None`: it cannot tell).
pub fn classify(
    domain: &Domain,
    skill: crate::ir::SkillId,
    learned: Option<&Condition>,
    truth: &Condition,
    certainty: Option<&Certainty>,
    visited: &BTreeSet<State>,
) -> ConditionClass {
    let always = Condition::always(domain.num_vars());
    let learned = learned.unwrap_or(&always);
    if same_condition(learned, truth) {
        return ConditionClass::Right;
    }
    let effect = domain.skills[skill].as_primitive().map(|p| &p.effect);
    let agrees = visited
        .iter()
        .filter(|s| !effect.is_some_and(|e| e.holds_in(s)))
        .all(|s| learned.holds(s) == truth.holds(s));
    if agrees {
        ConditionClass::NotIdentifiable
    } else if certainty.is_some_and(|c| !c.settled) {
        ConditionClass::Uncertain
    } else {
        ConditionClass::Wrong
    }
}

/// Equal as sets of cubes (`a | b` and `b | a` are one condition; `none`
/// is the empty cube or no cube at all).
pub(crate) fn same_condition(a: &Condition, b: &Condition) -> bool {
    let norm = |c: &Condition| -> Option<Vec<Cube>> {
        (!c.is_always()).then(|| {
            let mut cubes = c.cubes.clone();
            cubes.sort();
            cubes.dedup();
            cubes
        })
    };
    norm(a) == norm(b)
}

/// How many primitives fall in each [`ConditionClass`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct ClassCounts {
    pub right: usize,
    pub not_identifiable: usize,
    pub uncertain: usize,
    pub wrong: usize,
}

impl ClassCounts {
    pub fn of(rows: &[ConditionRow]) -> Option<ClassCounts> {
        let mut c = ClassCounts::default();
        for r in rows {
            match r.class? {
                ConditionClass::Right => c.right += 1,
                ConditionClass::NotIdentifiable => c.not_identifiable += 1,
                ConditionClass::Uncertain => c.uncertain += 1,
                ConditionClass::Wrong => c.wrong += 1,
            }
        }
        Some(c)
    }

    /// `20 right, 2 not identifiable, 0 uncertain, 0 wrong`.
    pub fn line(&self) -> String {
        format!(
            "{} right, {} not identifiable, {} uncertain, {} wrong",
            self.right, self.not_identifiable, self.uncertain, self.wrong
        )
    }
}

/// One run's result; the JSON object of `hpdc run --json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunResult {
    pub domain: String,
    pub goal: String,
    pub seed: u64,
    pub goal_reached: bool,
    /// Primitive steps executed in the test episode.
    pub plan_length: usize,
    /// n_train: every training episode.
    pub train_episodes: usize,
    /// Designed experiments run (`--experiments`; absent when none).
    #[serde(skip_serializing_if = "is_zero")]
    pub experiments: usize,
    /// Question episodes among `train_episodes` (`--questions`; absent
    /// when none).
    #[serde(skip_serializing_if = "is_zero")]
    pub question_episodes: usize,
    /// Time spent in planner calls in the test episode.
    pub plan_time_s: f64,
    /// Wall time of the whole test episode (the paper's t_plan).
    pub episode_time_s: f64,
    /// Learned skills in the library (one per index key they live under,
    /// as the reference stores them).
    pub learned_skills: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub conditions: Option<Vec<ConditionRow>>,
    /// How many of `conditions` are right, not identifiable, uncertain and
    /// wrong (only where each row has a class).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub condition_classes: Option<ClassCounts>,
    /// Per primitive with a stated condition, the training step after
    /// which the learned condition was right and stayed right
    /// (`learn::right_by_step`; version-space runs only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub conditions_right_by_step: Option<Vec<crate::learn::right_by_step::StepRight>>,
    /// Curriculum goals not passed within their episode limit.
    pub unlearned_goals: Vec<String>,
    /// The executed primitive names of the test episode.
    pub test_plan: Vec<String>,
    /// Whether each step of `test_plan` succeeded (for `--plan-out`, which
    /// writes only the steps that did; not in the JSON report).
    #[serde(skip)]
    pub test_succeeded: Vec<bool>,
    /// Planner calls in the test episode.
    pub plan_calls: usize,
    /// What the run keeps at its end, which its memory grows with.
    pub kept: Kept,
    pub skills: Vec<SkillRow>,
    /// The learned skills as `.hpd` source with the export's names, for
    /// the human report (the command line fills it in: only it may call
    /// the exporter). Not in the JSON report, whose `skills` has them.
    #[serde(skip)]
    pub skills_source: Option<String>,
}

/// What a run keeps at its end (`kept` in `run --json`): the data its
/// memory grows with, for the memory-against-data report (README, issue
/// #21). Peak memory is the process's; these say what it holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Kept {
    /// The library's distinct trajectories.
    pub trajectories: usize,
    /// Steps of those trajectories and of the refined plans.
    pub library_steps: usize,
    /// Distinct (state, outcome) samples the condition learner keeps, over
    /// every primitive (absent with known conditions). Each holds a state,
    /// a bit per variable.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub condition_samples: Option<usize>,
}

/// The learned skills of `library` as Table I rows, shortest first (ties in
/// index order).
pub fn skill_table(domain: &Domain, library: &SkillLibrary) -> Vec<SkillRow> {
    let mut rows: Vec<(usize, SkillRow)> = library
        .learned()
        .into_iter()
        .map(|c| {
            let r = SkillRef::Composite(c);
            let flat: Vec<String> = library
                .flatten(r)
                .into_iter()
                .map(|p| domain.skills[p].name.clone())
                .collect();
            let row = SkillRow {
                name: library.display_name(domain, r),
                effect: domain.cube_to_string(&library.composites[c].effect),
                plan: library
                    .plan_of(r)
                    .iter()
                    .map(|&s| library.display_name(domain, s))
                    .collect(),
                refined: library.composites[c].refined.is_some(),
                flattened: flat,
            };
            (row.flattened.len(), row)
        })
        .collect();
    rows.sort_by_key(|(l, _)| *l);
    rows.into_iter().map(|(_, r)| r).collect()
}

/// Learned versus true condition of every primitive.
pub fn condition_table(domain: &Domain, model: &dyn ConditionModel) -> Vec<ConditionRow> {
    domain
        .primitives()
        .map(|id| {
            let learned = model.summary(id).condition;
            let truth = match &domain.skills[id].as_primitive().map(|p| &p.pre) {
                Some(Precondition::Known(c)) => Some(c.clone()),
                _ => None,
            };
            let show = |c: &Option<Condition>| match c {
                Some(c) => domain.condition_to_string(c),
                None => "none".to_string(),
            };
            // A disjunction is a set of cubes: `a | b` and `b | a` are the
            // same condition (learners list cubes by variable, files in
            // source order).
            let norm = |c: &Option<Condition>| -> Option<Condition> {
                c.clone().filter(|c| !c.is_always()).map(|mut c| {
                    c.cubes.sort();
                    c.cubes.dedup();
                    c
                })
            };
            let certainty = model.certainty(id);
            let class = match (&truth, model.visited()) {
                (Some(t), Some(visited)) => Some(classify(
                    domain,
                    id,
                    learned.as_ref(),
                    t,
                    certainty.as_ref(),
                    visited,
                )),
                _ => None,
            };
            let (settled, candidates) = match (&certainty, model.visited()) {
                // Only from a learner (known conditions are settled).
                (Some(c), Some(_)) => (
                    Some(c.settled),
                    c.candidates
                        .iter()
                        .map(|c| domain.condition_to_string(c))
                        .collect(),
                ),
                _ => (None, Vec::new()),
            };
            ConditionRow {
                class,
                settled,
                candidates,
                skill: domain.skills[id].name.clone(),
                learned: show(&learned),
                truth: match &truth {
                    Some(c) => domain.condition_to_string(c),
                    None => "?".to_string(),
                },
                // Where nobody knows the truth (`pre ?`), nothing differs
                // from it.
                differs: truth.is_some() && norm(&learned) != norm(&truth),
            }
        })
        .collect()
}

/// Build one run's result.
pub fn run_result(
    domain: &Domain,
    goal: &Cube,
    seed: u64,
    outcome: &RunOutcome,
    conditions: Option<&dyn ConditionModel>,
) -> RunResult {
    let mut r = run_result_rows(domain, goal, seed, outcome, conditions);
    r.condition_classes = r.conditions.as_deref().and_then(ClassCounts::of);
    r
}

fn run_result_rows(
    domain: &Domain,
    goal: &Cube,
    seed: u64,
    outcome: &RunOutcome,
    conditions: Option<&dyn ConditionModel>,
) -> RunResult {
    RunResult {
        domain: domain.name.clone(),
        goal: domain.cube_to_string(goal),
        seed,
        goal_reached: outcome.test.reached,
        plan_length: outcome.test.executed.len(),
        train_episodes: outcome.training.episodes,
        experiments: outcome.training.experiments,
        question_episodes: outcome.training.questions,
        plan_time_s: outcome.test.plan_time.as_secs_f64(),
        episode_time_s: outcome.test.wall_time.as_secs_f64(),
        learned_skills: outcome.library.learned().len(),
        conditions: conditions.map(|m| condition_table(domain, m)),
        condition_classes: None,
        conditions_right_by_step: None,
        // Once each: with `--questions` the last goal trains twice.
        unlearned_goals: {
            let mut named = std::collections::BTreeSet::new();
            outcome
                .training
                .goals
                .iter()
                .filter(|g| !g.passed)
                .map(|g| domain.cube_to_string(&g.goal))
                .filter(|g| named.insert(g.clone()))
                .collect()
        },
        test_plan: outcome
            .test
            .executed
            .iter()
            .map(|&p| domain.skills[p].name.clone())
            .collect(),
        test_succeeded: outcome.test.succeeded.clone(),
        plan_calls: outcome.test.plan_calls,
        kept: {
            let held = outcome.library.held();
            Kept {
                trajectories: held.trajectories,
                library_steps: held.steps,
                condition_samples: conditions
                    .map(|m| domain.primitives().map(|id| m.summary(id).samples).sum()),
            }
        },
        skills: skill_table(domain, &outcome.library),
        skills_source: None,
    }
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

fn is_zero_f64(x: &f64) -> bool {
    *x == 0.0
}

/// The numeric fields of [`RunResult`], for means and spreads.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Figures {
    /// Fraction of runs that reached the goal (in `mean`).
    pub goal_reached: f64,
    pub plan_length: f64,
    pub train_episodes: f64,
    #[serde(skip_serializing_if = "is_zero_f64")]
    pub experiments: f64,
    pub plan_time_s: f64,
    pub episode_time_s: f64,
    pub learned_skills: f64,
}

impl Figures {
    fn of(r: &RunResult) -> Figures {
        Figures {
            goal_reached: if r.goal_reached { 1.0 } else { 0.0 },
            plan_length: r.plan_length as f64,
            train_episodes: r.train_episodes as f64,
            experiments: r.experiments as f64,
            plan_time_s: r.plan_time_s,
            episode_time_s: r.episode_time_s,
            learned_skills: r.learned_skills as f64,
        }
    }
}

/// `hpdc run --runs N --json`: every run, and the mean and (sample)
/// standard deviation of the numeric fields over all runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MultiRun {
    pub domain: String,
    pub goal: String,
    pub runs: Vec<RunResult>,
    pub mean: Figures,
    /// Sample standard deviation (n − 1); 0 for a single run.
    pub sd: Figures,
}

pub fn summarise(runs: Vec<RunResult>) -> MultiRun {
    let figures: Vec<Figures> = runs.iter().map(Figures::of).collect();
    let stat = |f: fn(&Figures) -> f64| {
        crate::stats::Stat::of(&figures.iter().map(f).collect::<Vec<_>>())
            .unwrap_or(crate::stats::Stat { mean: 0.0, sd: 0.0 })
    };
    let fields: [fn(&Figures) -> f64; 7] = [
        |f| f.goal_reached,
        |f| f.plan_length,
        |f| f.train_episodes,
        |f| f.experiments,
        |f| f.plan_time_s,
        |f| f.episode_time_s,
        |f| f.learned_skills,
    ];
    let s = fields.map(stat);
    let pick = |g: fn(&crate::stats::Stat) -> f64| Figures {
        goal_reached: g(&s[0]),
        plan_length: g(&s[1]),
        train_episodes: g(&s[2]),
        experiments: g(&s[3]),
        plan_time_s: g(&s[4]),
        episode_time_s: g(&s[5]),
        learned_skills: g(&s[6]),
    };
    MultiRun {
        domain: runs.first().map(|r| r.domain.clone()).unwrap_or_default(),
        goal: runs.first().map(|r| r.goal.clone()).unwrap_or_default(),
        mean: pick(|s| s.mean),
        sd: pick(|s| s.sd),
        runs,
    }
}

/// Columns padded to their widest cell, indented, under a rule.
fn table(header: &[&str], rows: &[Vec<String>]) -> String {
    let style = crate::table::Style {
        indent: "  ",
        rule: true,
    };
    crate::table::render(header, rows, style)
}

/// Columns the human reports fit in (shared/design/cli.md).
pub const WIDTH: usize = 100;

/// How [`human`] shows the learned skills.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SkillsAs {
    /// `.hpd` source with the names the export uses (the default).
    Source,
    /// The paper's Table I: `skill(v)`, effect, plan, flattened plan.
    Table,
}

/// The human report of one run: what happened, the test plan as a numbered
/// list (failed steps marked), the learned skills, learned versus true
/// conditions. Every line fits [`WIDTH`] columns except a name or literal
/// longer than that on its own.
pub fn human(r: &RunResult, skills_as: SkillsAs) -> String {
    let mut out = String::new();
    // A long goal wraps at a space, continued under an indent.
    let headline = format!(
        "{}: goal `{}` {} in {} step{} (seed {})",
        r.domain,
        r.goal,
        if r.goal_reached {
            "reached"
        } else {
            "NOT reached"
        },
        r.plan_length,
        if r.plan_length == 1 { "" } else { "s" },
        r.seed
    );
    for (i, line) in wrap_words(&headline, WIDTH - 4).into_iter().enumerate() {
        let indent = if i == 0 { "" } else { "    " };
        let _ = writeln!(out, "{indent}{line}");
    }
    let s = |n: usize| if n == 1 { "" } else { "s" };
    let mut training = format!(
        "{} training episode{}",
        r.train_episodes,
        s(r.train_episodes)
    );
    if r.question_episodes > 0 {
        let _ = write!(training, " ({} of them questions)", r.question_episodes);
    }
    if r.experiments > 0 {
        let _ = write!(
            training,
            ", {} designed experiment{}",
            r.experiments,
            s(r.experiments)
        );
    }
    let _ = writeln!(out, "  {training}");
    if !r.unlearned_goals.is_empty() {
        let goals: Vec<String> = r.unlearned_goals.iter().map(|g| format!("`{g}`")).collect();
        out.push_str(&wrapped("  curriculum goals not learned: ", &goals, ", "));
    }
    let _ = writeln!(
        out,
        "  planning time: {:.6} s in {} planner call{} (test episode wall time {:.6} s)",
        r.plan_time_s,
        r.plan_calls,
        if r.plan_calls == 1 { "" } else { "s" },
        r.episode_time_s
    );
    let failed = r.test_succeeded.iter().filter(|ok| !**ok).count();
    let _ = writeln!(
        out,
        "\nTest plan ({} step{}{}):",
        r.test_plan.len(),
        if r.test_plan.len() == 1 { "" } else { "s" },
        match failed {
            0 => String::new(),
            n => format!(", {n} failed, marked x"),
        }
    );
    out.push_str(&numbered(&r.test_plan, &r.test_succeeded));
    if !r.skills.is_empty() {
        match (skills_as, &r.skills_source) {
            (SkillsAs::Source, Some(source)) => {
                let shown = source.lines().filter(|l| l.starts_with("skill ")).count();
                let _ = writeln!(
                    out,
                    "\nLearned skills ({shown}), as --export writes them:\n"
                );
                out.push_str(source);
            }
            _ => {
                let _ = writeln!(out, "\nLearned skills ({}):", r.skills.len());
                let rows: Vec<Vec<String>> = r
                    .skills
                    .iter()
                    .map(|s| {
                        vec![
                            s.name.clone(),
                            s.effect.clone(),
                            s.plan.join(", "),
                            s.flattened.join(", "),
                        ]
                    })
                    .collect();
                out.push_str(&table(
                    &["skill", "effect", "plan", "flattened plan"],
                    &rows,
                ));
            }
        }
    }
    if let Some(conds) = &r.conditions {
        match ClassCounts::of(conds) {
            // The learner keeps the states it saw: right / not identifiable
            // / uncertain / wrong per primitive, candidates where unsettled.
            Some(c) => {
                let _ = writeln!(out, "\nLearned conditions ({}):", c.line());
                out.push_str(&classified(conds));
            }
            // omp-gmm keeps no states: only "differs from the truth".
            None => {
                let known = conds.iter().filter(|c| c.truth != "?").count();
                let wrong = conds.iter().filter(|c| c.differs).count();
                let _ = writeln!(
                    out,
                    "\nLearned conditions ({} primitive{}{}):",
                    conds.len(),
                    if conds.len() == 1 { "" } else { "s" },
                    if known == 0 {
                        String::new()
                    } else {
                        format!("; {} as true, {wrong} differ", known - wrong)
                    }
                );
                out.push_str(&classified(conds));
            }
        }
    }
    out
}

/// The conditions with their classes (or, from a learner that keeps no
/// states, `differs` where they differ from the truth), one primitive a
/// row; where the learned condition is not the true one, the true one on
/// the next line, and long conditions wrapped at a space, so every line
/// fits [`WIDTH`].
fn classified(conds: &[ConditionRow]) -> String {
    let label = |c: &ConditionRow| match c.class {
        Some(k) => k.label(),
        None if c.differs => "differs",
        None => "",
    };
    // Shown once: right, or nothing to compare with.
    let agrees = |c: &ConditionRow| match c.class {
        Some(k) => k == ConditionClass::Right,
        None => !c.differs,
    };
    let class_w = conds.iter().map(|c| label(c).len()).max().unwrap_or(0);
    let skill_w = conds
        .iter()
        .map(|c| c.skill.chars().count())
        .max()
        .unwrap_or(0);
    let lead = 2 + class_w + 2 + skill_w + 2;
    // After the lead: a condition shown once starts there; a learned / true
    // pair after its label column (7 wide, 2 spaces).
    const LABEL: usize = 7 + 2;
    let room = WIDTH.saturating_sub(lead + LABEL).max(20);
    let mut out = String::new();
    for c in conds {
        // The range planned with … most specific, then the other
        // plausible conditions (another hitting set, a wider disjunction).
        let learned = match c.candidates.as_slice() {
            [first, rest @ ..] if !rest.is_empty() && c.class != Some(ConditionClass::Right) => {
                let mut text = first.clone();
                for (i, other) in rest.iter().enumerate() {
                    // The second is the most specific conjunction (a range
                    // from the first) unless it is already a disjunction.
                    let sep = if i == 0 && !other.contains(" | ") {
                        " … "
                    } else {
                        "; or "
                    };
                    text.push_str(sep);
                    text.push_str(other);
                }
                text
            }
            _ => c.learned.clone(),
        };
        let class = label(c);
        let head = format!("  {class:<class_w$}  {:<skill_w$}  ", c.skill);
        let mut lines: Vec<(&str, String)> = Vec::new();
        if agrees(c) || c.truth == "?" {
            lines.extend(
                wrap_words(&learned, room + LABEL)
                    .into_iter()
                    .map(|l| ("", l)),
            );
        } else {
            for (label, text) in [("learned", &learned), ("true", &c.truth)] {
                for (i, l) in wrap_words(text, room).into_iter().enumerate() {
                    lines.push((if i == 0 { label } else { "" }, l));
                }
            }
        }
        for (i, (label, text)) in lines.iter().enumerate() {
            let start = if i == 0 {
                head.clone()
            } else {
                " ".repeat(lead)
            };
            let line = match (label.is_empty(), agrees(c)) {
                (true, true) => format!("{start}{text}"),
                (true, false) if c.truth == "?" => format!("{start}{text}"),
                (true, false) => format!("{start}         {text}"),
                (false, _) => format!("{start}{label:<7}  {text}"),
            };
            out.push_str(line.trim_end());
            out.push('\n');
        }
    }
    out
}

/// `text` in lines of at most `width` characters, broken at spaces (a
/// word longer than that stands on its own line).
fn wrap_words(text: &str, width: usize) -> Vec<String> {
    let mut lines = Vec::new();
    let mut line = String::new();
    for word in text.split(' ') {
        if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > width {
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    lines.push(line);
    lines
}

/// `items` after `lead`, joined by `sep`, wrapped at [`WIDTH`] with the
/// continuation lines indented under the first item.
fn wrapped(lead: &str, items: &[String], sep: &str) -> String {
    let indent = " ".repeat(lead.chars().count().min(WIDTH / 2));
    let mut out = String::new();
    let mut line = lead.to_string();
    let mut fresh = true;
    for (i, item) in items.iter().enumerate() {
        let piece = if i + 1 < items.len() {
            format!("{item}{}", sep.trim_end())
        } else {
            item.clone()
        };
        let width = line.chars().count() + usize::from(!fresh) + piece.chars().count();
        if !fresh && width > WIDTH {
            out.push_str(line.trim_end());
            out.push('\n');
            line = indent.clone();
            fresh = true;
        }
        if !fresh {
            line.push(' ');
        }
        line.push_str(&piece);
        fresh = false;
    }
    out.push_str(line.trim_end());
    out.push('\n');
    out
}

/// The steps as a numbered list in columns (down, then across) that fit
/// [`WIDTH`]; a step that failed is marked `x`.
fn numbered(steps: &[String], succeeded: &[bool]) -> String {
    if steps.is_empty() {
        return "  (no step)\n".to_string();
    }
    let digits = steps.len().to_string().len();
    let ok = |i: usize| succeeded.get(i).copied().unwrap_or(true);
    // The mark column only when some step failed.
    let marks = (0..steps.len()).any(|i| !ok(i));
    let cells: Vec<String> = steps
        .iter()
        .enumerate()
        .map(|(i, s)| match (marks, ok(i)) {
            (false, _) => format!("{:>digits$}  {s}", i + 1),
            (true, true) => format!("{:>digits$}   {s}", i + 1),
            (true, false) => format!("{:>digits$} x {s}", i + 1),
        })
        .collect();
    let cell = cells.iter().map(|c| c.chars().count()).max().unwrap_or(0) + 3;
    let columns = ((WIDTH - 2) / cell).max(1);
    let rows = steps.len().div_ceil(columns);
    let mut out = String::new();
    for row in 0..rows {
        let mut line = String::from("  ");
        for col in 0..columns {
            let Some(c) = cells.get(col * rows + row) else {
                break;
            };
            line.push_str(c);
            line.extend(std::iter::repeat(' ').take(cell - c.chars().count()));
        }
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out
}

/// The human report of several runs: one line each, then mean ± sd.
pub fn human_multi(m: &MultiRun) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{}: goal `{}`, {} runs",
        m.domain,
        m.goal,
        m.runs.len()
    );
    let rows: Vec<Vec<String>> = m
        .runs
        .iter()
        .map(|r| {
            vec![
                r.seed.to_string(),
                if r.goal_reached {
                    "yes".into()
                } else {
                    "no".into()
                },
                r.plan_length.to_string(),
                r.train_episodes.to_string(),
                format!("{:.6}", r.plan_time_s),
                r.learned_skills.to_string(),
            ]
        })
        .collect();
    out.push_str(&table(
        &[
            "seed",
            "reached",
            "plan length",
            "training episodes",
            "planning time (s)",
            "learned skills",
        ],
        &rows,
    ));
    let _ = writeln!(
        out,
        "\n  reached: {:.0}% of runs\n  plan length: {:.2} ± {:.2}\n  training episodes: {:.2} ± {:.2}\n  planning time: {:.6} ± {:.6} s\n  test episode time: {:.6} ± {:.6} s\n  learned skills: {:.2} ± {:.2}",
        m.mean.goal_reached * 100.0,
        m.mean.plan_length,
        m.sd.plan_length,
        m.mean.train_episodes,
        m.sd.train_episodes,
        m.mean.plan_time_s,
        m.sd.plan_time_s,
        m.mean.episode_time_s,
        m.sd.episode_time_s,
        m.mean.learned_skills,
        m.sd.learned_skills
    );
    if m.mean.experiments > 0.0 {
        let _ = writeln!(
            out,
            "  designed experiments: {:.2} ± {:.2}",
            m.mean.experiments, m.sd.experiments
        );
    }
    out
}
