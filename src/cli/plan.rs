//! `hpdc plan` (shared/design/cli.md): plan from the start state with known
//! conditions and print the hierarchical (lazy) plan and its flattened
//! form, without executing.
//!
//! Algorithm 1 returns only a first chunk when `rec_max` cuts the
//! regression, so the command simulates the plan noise-free from the start
//! state, replanning exactly as the executor would, and prints every
//! planner call's lazy plan and the flattened sequence of primitive steps.
//! A lazy plan is printed as a DAG: each composite is expanded the first
//! time it appears in the output and referred to afterwards ("expanded
//! above"), so the output is at most the sum of the composites' plan
//! lengths plus a line per lazy-plan element, however often composites
//! share sub-skills (a tree of 63 composites each `plan cK, cK` over the
//! previous would be 2⁶³ lines).
//!
//! The planner is the profile's (`--profile`, default `hpdc`: the complete
//! search, whose plan is one flat level; `paper`: Algorithm 1), so that
//! `plan` shows the plan `run` would follow with known conditions;
//! `--planner` and `--rec-max` override it as they do for `run`.
//!
//! What it must never do: expand a composite twice, recurse over the
//! hierarchy (a chain of 100,000 composites must not overflow the stack),
//! or print more flattened steps than `--max-steps`.

use super::args::{self, Diagnostics, SourceArgs};
use super::error::CliError;
use super::load::{self, Purpose};
use super::out;
use crate::ir::{Domain, SkillKind};
use crate::library::{CompositeId, KnownConditions, SkillLibrary, SkillRef, MAX_DEPTH};
use crate::plan::{run_episode, Agent, PlanEvent, PlannerKind};
use crate::sim::{rng_for, stream, Simulator};
use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `hpdc plan`.
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:
  hpdc plan examples/crafting.hpd
  hpdc plan examples/crafting.hpd --profile paper
  hpdc plan examples/crafting.hpd --skills examples/crafting-expert.hpd --goal stone_pickaxe

Exit status: 0 when the simulated plan reaches the goal, 3 when it does not
(within --max-steps, or the recursion limit keeps it from getting there),
1 for errors in the files, 2 for usage errors.")]
pub struct Args {
    /// The domain file.
    pub file: PathBuf,
    /// The goal (default: the file's `goal`).
    #[arg(long)]
    pub goal: Option<String>,
    /// Skill libraries whose composites the planner may use; repeatable.
    #[arg(long = "skills", value_name = "LIB")]
    pub skills: Vec<PathBuf>,
    /// The profile whose planner and planner settings are used (as for
    /// `run`).
    #[arg(long, value_name = "NAME", value_parser = args::profile)]
    pub profile: Option<&'static crate::session::Profile>,
    /// Which planner: `regression` (the paper's Algorithm 1) or `search`
    /// (a complete search over primitive skills; Algorithm 1 where it runs
    /// out of budget).
    #[arg(long, value_enum)]
    pub planner: Option<args::Planner>,
    /// Planner recursion limit (1 to 10000).
    #[arg(long, allow_negative_numbers = true, value_parser = args::usize_in::<1, 10_000>)]
    pub rec_max: Option<usize>,
    /// Seed of the planner's random choices (after a failed planner call).
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub seed: u64,
    /// Step limit of the simulated plan (0 to 10⁶).
    #[arg(long, default_value_t = 100, allow_negative_numbers = true, value_parser = args::usize_in::<0, 1_000_000>)]
    pub max_steps: usize,
    /// Also write the executed plan here, one `(action arg...)` per line
    /// (PDDL plan format; an imported file's steps in its PDDL's words).
    #[arg(long, value_name = "FILE")]
    pub plan_out: Option<PathBuf>,
    #[command(flatten)]
    pub diagnostics: Diagnostics,
    #[command(flatten)]
    pub source: SourceArgs,
}

/// Print a lazy plan as a DAG (see the module doc), without recursion.
fn dag_lines(
    domain: &Domain,
    library: &SkillLibrary,
    plan: &[SkillRef],
    expanded: &mut BTreeSet<CompositeId>,
    out: &mut String,
) {
    let mut stack: Vec<(SkillRef, usize)> = plan.iter().rev().map(|&r| (r, 0)).collect();
    while let Some((r, depth)) = stack.pop() {
        let name = library.display_name(domain, r);
        // Depth is at most MAX_DEPTH, so indentation stays bounded.
        let indent = "    ".repeat(depth + 1);
        let kind = match r {
            SkillRef::Primitive(_) => String::new(),
            SkillRef::Composite(c) => {
                let effect = domain.cube_to_string(&library.composites[c].effect);
                // The depth cut-off of the library (a composite deeper than
                // MAX_DEPTH is not expanded there either).
                if depth >= MAX_DEPTH {
                    format!("  [composite: {effect}]")
                } else if expanded.insert(c) {
                    for &child in library.plan_of(r).iter().rev() {
                        stack.push((child, depth + 1));
                    }
                    format!("  [composite: {effect}]")
                } else {
                    format!("  [composite: {effect}; expanded above]")
                }
            }
        };
        let _ = writeln!(out, "{indent}{name}{kind}");
    }
}

/// How `hpdc plan` plans: the planner, its recursion limit, the seed of
/// its random choices and the step limit of the simulated plan.
#[derive(Debug, Clone, Copy)]
pub struct Planning {
    pub planner: PlannerKind,
    pub rec_max: usize,
    pub seed: u64,
    pub max_steps: usize,
}

/// The text `hpdc plan` prints, and whether the goal was reached.
pub fn render(
    domain: &Domain,
    goal: &crate::ir::Cube,
    how: Planning,
) -> Result<(String, bool), String> {
    render_steps(domain, goal, how).map(|(t, r, _)| (t, r))
}

/// [`render`], and the executed steps that succeeded (for `--plan-out`).
pub fn render_steps(
    domain: &Domain,
    goal: &crate::ir::Cube,
    how: Planning,
) -> Result<(String, bool, Vec<crate::ir::SkillId>), String> {
    let Planning {
        planner,
        rec_max,
        seed,
        max_steps,
    } = how;
    // Noise-free and failure-free: the plan as it would unfold if every
    // step did what its effect says.
    let mut quiet = domain.clone();
    quiet.noise = 0.0;
    for s in &mut quiet.skills {
        if let SkillKind::Primitive(p) = &mut s.kind {
            p.fail = 0.0;
        }
    }
    Simulator::validate(&quiet).map_err(|e| e.to_string())?;
    let library = SkillLibrary::from_domain(&quiet);
    let mut model = KnownConditions { domain: &quiet };
    let mut agent = Agent::new(rec_max);
    agent.planner = planner;
    agent.record = Some(Vec::new());
    let mut env = Simulator::new(&quiet, seed);
    let mut rng = rng_for(seed, stream::AGENT);
    let ep = run_episode(
        &mut env, &library, &mut model, &mut agent, goal, max_steps, &mut rng,
    )
    .map_err(|e| e.to_string())?;
    let mut out = String::new();
    let mut expanded = BTreeSet::new();
    let how = match planner {
        PlannerKind::Regression => format!("rec_max {rec_max}"),
        PlannerKind::Search => format!("search planner, rec_max {rec_max} where it gives up"),
    };
    let _ = writeln!(
        out,
        "Plan for `{}` from the start state of `{}` (known conditions, {how}):",
        domain.cube_to_string(goal),
        domain.name
    );
    let events = agent.record.take().unwrap_or_default();
    if events.is_empty() && ep.executed.is_empty() {
        let _ = writeln!(out, "\nThe goal already holds at the start: nothing to do.");
        return Ok((out, true, Vec::new()));
    }
    // The search's plans are flat sequences of primitives, not lazy.
    let lazy = if planner == PlannerKind::Search {
        ""
    } else {
        "lazy "
    };
    let mut calls = 0;
    for e in &events {
        if !matches!(e, PlanEvent::AfterFailure { .. }) {
            calls += 1;
        }
        let i = calls - 1;
        match e {
            PlanEvent::Planned { step, plan } => {
                let _ = writeln!(
                    out,
                    "\nPlanner call {} (before step {}): {lazy}plan of {} element{}",
                    i + 1,
                    step + 1,
                    plan.len(),
                    if plan.len() == 1 { "" } else { "s" }
                );
                dag_lines(domain, &library, plan, &mut expanded, &mut out);
            }
            PlanEvent::Failed { step, random } => {
                let _ = writeln!(
                    out,
                    "\nPlanner call {} (before step {}): recursion limit reached; random skill {}",
                    i + 1,
                    step + 1,
                    library.display_name(domain, *random)
                );
            }
            PlanEvent::AfterFailure { step, random } => {
                let _ = writeln!(
                    out,
                    "\nStep {} failed; next a random skill: {}",
                    step,
                    library.display_name(domain, *random)
                );
            }
        }
    }
    let steps = |n: usize| format!("{n} step{}", if n == 1 { "" } else { "s" });
    let _ = writeln!(out, "\nFlattened plan ({}):", steps(ep.executed.len()));
    for (i, (&p, &ok)) in ep.executed.iter().zip(&ep.succeeded).enumerate() {
        let _ = writeln!(
            out,
            "  {:>3}. {}{}",
            i + 1,
            domain.skills[p].name,
            if ok {
                ""
            } else {
                "  (fails: its condition does not hold)"
            }
        );
    }
    if ep.reached {
        let _ = writeln!(
            out,
            "\nThe goal is reached after {}.",
            steps(ep.executed.len())
        );
    } else {
        let _ = writeln!(out, "\nThe goal is NOT reached within {max_steps} steps.");
    }
    let done = ep
        .executed
        .iter()
        .zip(&ep.succeeded)
        .filter(|(_, &ok)| ok)
        .map(|(&p, _)| p)
        .collect();
    Ok((out, ep.reached, done))
}

pub fn run(a: Args) -> Result<(), CliError> {
    let mut input = load::load(
        &a.file,
        &a.skills,
        &a.source,
        &a.diagnostics,
        Purpose::Simulate,
    )
    .map_err(CliError::unreachable_goal_is_not_reached)?;
    let (goal, source) = load::goal(&mut input, a.goal.as_deref())?;
    load::check_reachable(&input, &goal, &source)
        .map_err(CliError::unreachable_goal_is_not_reached)?;
    if let Some(p) = &a.plan_out {
        load::check_output("--plan-out", p, &load::input_paths(&input))?;
    }
    let profile = a.profile.unwrap_or_else(crate::session::default_profile);
    let how = Planning {
        planner: a.planner.map_or(profile.defaults.planner, Into::into),
        rec_max: a.rec_max.unwrap_or(profile.defaults.rec_max),
        seed: a.seed,
        max_steps: a.max_steps,
    };
    let (text, reached, steps) = render_steps(&input.domain, &goal, how)
        .map_err(|e| CliError::input("hpd::simulation_failed", e))?;
    if let Some(p) = &a.plan_out {
        let root = input.sources.get(input.root).text.clone();
        super::pddl::write_plan(p, &input.domain, &root, &steps)?;
    }
    out::stdout(&text)?;
    if reached {
        Ok(())
    } else {
        Err(CliError::GoalNotReached)
    }
}
