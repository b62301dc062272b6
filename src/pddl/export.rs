//! A lowered domain → PDDL (`domain.pddl`, `problem.pddl`) or HDDL
//! (`domain.hddl`, `problem.hddl`).
//!
//! What it is for: handing a `.hpd` domain to classical planners (one
//! 0-ary predicate per variable, one 0-ary action per primitive) and a
//! learned hierarchy to HTN planners (each composite a compound task with
//! one method whose ordered subtasks are its plan). Requirements are the
//! ones the text needs: `:negative-preconditions` for a `!` in a
//! condition or goal, `:disjunctive-preconditions` for a condition with
//! alternatives.
//!
//! What it must never do: write a name PDDL cannot read or two things
//! under one name, or write a `pre ?` skill as if its condition were
//! known (it is refused).

use crate::ir::{Condition, Cube, Domain, Effect, Precondition, SkillKind};
use std::collections::BTreeSet;
use std::fmt::Write as _;

/// PDDL names for a domain's variables and skills: lower case (PDDL is
/// case-insensitive), characters outside `[a-z0-9_-]` as `_`, a letter
/// first, clashes given `_2`, `_3` in order. Variables and skills have
/// separate name spaces, as in PDDL (predicates vs actions and tasks).
pub struct Names {
    pub vars: Vec<String>,
    pub skills: Vec<String>,
}

/// `name` as a PDDL name (without clash resolution).
pub fn pddl_name(name: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| {
            let c = c.to_ascii_lowercase();
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if !s.starts_with(|c: char| c.is_ascii_alphabetic()) {
        s.insert(0, 'x');
    }
    s
}

fn unique(names: impl Iterator<Item = String>) -> Vec<String> {
    let mut used = BTreeSet::new();
    names
        .map(|base| {
            // Words PDDL itself gives meaning to are kept off.
            let base = if ["and", "or", "not", "either", "object", "imply"].contains(&base.as_str())
            {
                format!("{base}_")
            } else {
                base
            };
            if used.insert(base.clone()) {
                return base;
            }
            let n = (2..)
                .map(|k| format!("{base}_{k}"))
                .find(|n| !used.contains(n))
                .unwrap_or_default();
            used.insert(n.clone());
            n
        })
        .collect()
}

impl Names {
    pub fn new(d: &Domain) -> Names {
        Names {
            vars: unique(d.vars.iter().map(|v| pddl_name(v))),
            skills: unique(d.skills.iter().map(|s| pddl_name(&s.name))),
        }
    }
}

/// Why a domain cannot be exported.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExportError {
    pub message: String,
    pub help: String,
}

/// The text of the four (or two) files.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Exported {
    pub domain: String,
    pub problem: String,
}

struct Needs {
    negative: bool,
    disjunctive: bool,
}

fn lit(out: &mut String, names: &Names, v: usize, val: bool, needs: &mut Needs) {
    if val {
        let _ = write!(out, "({})", names.vars[v]);
    } else {
        needs.negative = true;
        let _ = write!(out, "(not ({}))", names.vars[v]);
    }
}

fn cube(out: &mut String, names: &Names, c: &Cube, needs: &mut Needs) {
    out.push_str("(and");
    for (v, val) in c.literals() {
        out.push(' ');
        lit(out, names, v, val, needs);
    }
    out.push(')');
}

fn condition(out: &mut String, names: &Names, c: &Condition, needs: &mut Needs) {
    match c.cubes.as_slice() {
        [one] => cube(out, names, one, needs),
        many => {
            needs.disjunctive = true;
            out.push_str("(or");
            for k in many {
                out.push(' ');
                cube(out, names, k, needs);
            }
            out.push(')');
        }
    }
}

fn effect(out: &mut String, names: &Names, e: &Effect, needs: &mut Needs) {
    out.push_str("(and");
    for (v, val) in e.literals() {
        out.push(' ');
        if val {
            let _ = write!(out, "({})", names.vars[v]);
        } else {
            // A delete is not a negative precondition.
            let _ = write!(out, "(not ({}))", names.vars[v]);
        }
    }
    out.push(')');
    let _ = needs;
}

fn requirements(needs: &Needs, hierarchy: bool) -> String {
    let mut r = String::from("(:requirements :strips");
    if needs.negative {
        r.push_str(" :negative-preconditions");
    }
    if needs.disjunctive {
        r.push_str(" :disjunctive-preconditions");
    }
    if hierarchy {
        r.push_str(" :hierarchy");
    }
    r.push(')');
    r
}

/// How every exported file starts. `hpdc export` overwrites a file in
/// its output folder only when it starts with this (an earlier export),
/// so a hand-written `domain.pddl` there is never lost.
pub const EXPORTED_BY: &str = "; Exported by `hpdc export ";

fn first_line(source: &str, d: &Domain, what: &str) -> String {
    format!("{EXPORTED_BY}{what}` from {source} (domain {}).\n", d.name)
}

fn header(source: &str, d: &Domain, what: &str) -> String {
    let mut h = first_line(source, d, what);
    let fails = d
        .skills
        .iter()
        .any(|s| s.as_primitive().is_some_and(|p| p.fail > 0.0));
    if d.noise > 0.0 || fails {
        h.push_str(
            "; The domain's noise and failure probabilities are not expressible here:\n\
             ; this is its deterministic part.\n",
        );
    }
    h
}

fn check_known(d: &Domain) -> Result<(), ExportError> {
    for s in &d.skills {
        if let SkillKind::Primitive(p) = &s.kind {
            if matches!(p.pre, Precondition::Unknown) {
                return Err(ExportError {
                    message: format!("skill `{}` has `pre ?`: its condition is unknown", s.name),
                    help: "PDDL needs every precondition; write it, or learn it first \
                           (`hpdc run --learn-conditions --export`)"
                        .into(),
                });
            }
        }
    }
    Ok(())
}

/// The predicates block.
fn predicates(names: &Names) -> String {
    let mut out = String::from("  (:predicates");
    for v in &names.vars {
        let _ = write!(out, "\n    ({v})");
    }
    out.push_str(")\n");
    out
}

/// Every primitive as an action, into `body`.
fn actions(d: &Domain, names: &Names, body: &mut String, needs: &mut Needs) {
    for (i, s) in d.skills.iter().enumerate() {
        let SkillKind::Primitive(p) = &s.kind else {
            continue;
        };
        let _ = write!(body, "  (:action {}\n    :parameters ()", names.skills[i]);
        if let Precondition::Known(c) = &p.pre {
            if !c.is_always() {
                body.push_str("\n    :precondition ");
                condition(body, names, c, needs);
            }
        }
        body.push_str("\n    :effect ");
        effect(body, names, &p.effect, needs);
        body.push_str(")\n");
    }
}

fn problem(
    d: &Domain,
    names: &Names,
    goal: &Cube,
    htn: Option<&str>,
    needs: &mut Needs,
    (source, what): (&str, &str),
) -> String {
    let mut p = format!(
        "{}(define (problem {}-problem)\n  (:domain {})\n",
        first_line(source, d, what),
        pddl_name(&d.name),
        pddl_name(&d.name)
    );
    if let Some(task) = htn {
        let _ = writeln!(
            p,
            "  (:htn\n    :parameters ()\n    :ordered-subtasks (and (t1 ({task}))))"
        );
    }
    p.push_str("  (:init");
    for v in d.start.ones_iter() {
        let _ = write!(p, " ({})", names.vars[v]);
    }
    p.push_str(")\n  (:goal ");
    cube(&mut p, names, goal, needs);
    p.push_str("))\n");
    p
}

/// `hpdc export pddl`: one action per primitive; composites are left out
/// (they are plans over the actions, not actions).
pub fn to_pddl(d: &Domain, goal: &Cube, source: &str) -> Result<Exported, ExportError> {
    check_known(d)?;
    let names = Names::new(d);
    let mut needs = Needs {
        negative: false,
        disjunctive: false,
    };
    let mut body = String::new();
    actions(d, &names, &mut body, &mut needs);
    let problem = problem(d, &names, goal, None, &mut needs, (source, "pddl"));
    let domain = format!(
        "{}(define (domain {})\n  {}\n{}{body})\n",
        header(source, d, "pddl"),
        pddl_name(&d.name),
        requirements(&needs, false),
        predicates(&names)
    );
    Ok(Exported { domain, problem })
}

/// `hpdc export hddl`: primitives as actions, each composite a compound
/// task with one method, `m_NAME`, whose ordered subtasks are its plan.
/// The problem's task network is the composite with the shortest plan
/// whose effect achieves the goal, if there is one; else it is empty and
/// only the goal is given.
pub fn to_hddl(d: &Domain, goal: &Cube, source: &str) -> Result<Exported, ExportError> {
    check_known(d)?;
    let names = Names::new(d);
    let mut needs = Needs {
        negative: false,
        disjunctive: false,
    };
    let mut body = String::new();
    actions(d, &names, &mut body, &mut needs);
    let mut tasks = String::new();
    let mut methods = String::new();
    let mut top: Option<(usize, usize)> = None;
    for (i, s) in d.skills.iter().enumerate() {
        let SkillKind::Composite(c) = &s.kind else {
            continue;
        };
        let name = &names.skills[i];
        let _ = writeln!(tasks, "  (:task {name} :parameters ())");
        let _ = write!(
            methods,
            "  (:method m_{name}\n    :parameters ()\n    :task ({name})\n    :ordered-subtasks (and"
        );
        for (k, &step) in c.plan.iter().enumerate() {
            let _ = write!(methods, " (t{} ({}))", k + 1, names.skills[step]);
        }
        methods.push_str("))\n");
        let achieves = goal
            .literals()
            .all(|(v, val)| c.derived_effect.as_cube().value_of(v) == Some(val));
        if achieves && top.map_or(true, |(_, len)| c.plan.len() < len) {
            top = Some((i, c.plan.len()));
        }
    }
    let htn = top.map(|(i, _)| names.skills[i].as_str());
    let problem = problem(d, &names, goal, htn, &mut needs, (source, "hddl"));
    let domain = format!(
        "{}(define (domain {})\n  {}\n{}{tasks}{methods}{body})\n",
        header(source, d, "hddl"),
        pddl_name(&d.name),
        requirements(&needs, true),
        predicates(&names)
    );
    Ok(Exported { domain, problem })
}
