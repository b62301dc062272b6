//! `hpdc plan` (shared/design/cli.md): plan from the start state with known
//! conditions and print the hierarchical (lazy) plan and its flattened
//! form, without executing.
//!
//! Algorithm 1 returns only a first chunk when `rec_max` cuts the
//! regression, so the command simulates the plan noise-free from the start
//! state, replanning exactly as the executor would, and prints every
//! planner call's lazy plan (expanded for display only) and the flattened
//! sequence of primitive steps.

use super::exit;
use super::run::{check_reachable, goal_of, load_simulated};
use crate::ir::{Domain, SkillKind};
use crate::library::{KnownConditions, SkillLibrary, SkillRef};
use crate::plan::{plan_tree, run_episode, Agent, PlanEvent, PlanTree};
use crate::sim::{rng_for, stream, Simulator};
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `hpdc plan`.
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:
  hpdc plan examples/crafting.hpd
  hpdc plan examples/crafting.hpd --skills examples/crafting-expert.hpd --goal stone_pickaxe")]
pub struct Args {
    /// The domain file.
    pub file: PathBuf,
    /// The goal (default: the file's `goal`).
    #[arg(long)]
    pub goal: Option<String>,
    /// Skill libraries whose composites the planner may use; repeatable.
    #[arg(long = "skills", value_name = "LIB")]
    pub skills: Vec<PathBuf>,
    /// Planner recursion limit.
    #[arg(long, default_value_t = crate::plan::REC_MAX)]
    pub rec_max: usize,
    /// Seed of the planner's random choices (after a failed planner call).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Step limit of the simulated plan.
    #[arg(long, default_value_t = 100)]
    pub max_steps: usize,
}

fn tree_lines(
    domain: &Domain,
    library: &SkillLibrary,
    trees: &[PlanTree],
    depth: usize,
    out: &mut String,
) {
    for t in trees {
        let name = library.display_name(domain, t.skill);
        let kind = match t.skill {
            SkillRef::Primitive(_) => String::new(),
            SkillRef::Composite(c) => format!(
                "  [composite: {}]",
                domain.cube_to_string(&library.composites[c].effect)
            ),
        };
        let _ = writeln!(out, "{}{}{}", "    ".repeat(depth + 1), name, kind);
        tree_lines(domain, library, &t.children, depth + 1, out);
    }
}

/// The text `hpdc plan` prints, and whether the goal was reached.
pub fn render(
    domain: &Domain,
    goal: &crate::ir::Cube,
    rec_max: usize,
    seed: u64,
    max_steps: usize,
) -> Result<(String, bool), String> {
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
    agent.record = Some(Vec::new());
    let mut env = Simulator::new(&quiet, seed);
    let mut rng = rng_for(seed, stream::AGENT);
    let ep = run_episode(
        &mut env, &library, &mut model, &mut agent, goal, max_steps, &mut rng,
    )
    .map_err(|e| e.to_string())?;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Plan for `{}` from the start state of `{}` (known conditions, rec_max {rec_max}):",
        domain.cube_to_string(goal),
        domain.name
    );
    let events = agent.record.take().unwrap_or_default();
    if events.is_empty() && ep.executed.is_empty() {
        let _ = writeln!(out, "\nThe goal already holds at the start: nothing to do.");
        return Ok((out, true));
    }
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
                    "\nPlanner call {} (before step {}): lazy plan of {} element{}",
                    i + 1,
                    step + 1,
                    plan.len(),
                    if plan.len() == 1 { "" } else { "s" }
                );
                tree_lines(domain, &library, &plan_tree(&library, plan), 0, &mut out);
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
    let _ = writeln!(out, "\nFlattened plan ({} steps):", ep.executed.len());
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
            "\nThe goal is reached after {} steps.",
            ep.executed.len()
        );
    } else {
        let _ = writeln!(out, "\nThe goal is NOT reached within {max_steps} steps.");
    }
    Ok((out, ep.reached))
}

pub fn run(a: Args) -> u8 {
    if a.rec_max == 0 {
        return super::usage_error("--rec-max must be at least 1");
    }
    let domain = match load_simulated(&a.file, &a.skills, crate::check::MessageFormat::Human) {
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
    match render(&domain, &goal, a.rec_max, a.seed, a.max_steps) {
        Ok((text, reached)) => {
            print!("{text}");
            if reached {
                exit::OK
            } else {
                exit::GOAL_NOT_REACHED
            }
        }
        Err(e) => {
            eprintln!("error: {e}");
            exit::INPUT
        }
    }
}
