//! A tiny text format for hand-built domains and learned skills, shared by
//! the refinement and export tests (no parser needed).
//!
//! ```text
//! # comment
//! start wood                      (variables true at the start)
//! skill get_wood: none -> wood
//! skill make_stick: wood -> stick
//! skill either: a | b & c -> d, !e
//! notready make_stick             (its condition is not ready yet)
//! learn stick: get_wood, make_stick
//!                                 (a successful episode for goal `stick`
//!                                  with these primitive steps, learned with
//!                                  `SkillLibrary::learn_trajectory`, then an
//!                                  end-of-episode refinement)
//! episode                         (another end-of-episode refinement)
//! ```
#![allow(dead_code)]

use hpdc::ir::{
    Bits, Composite, Condition, Cube, Domain, Effect, Precondition, Primitive, Skill, SkillId,
    SkillKind, State,
};
use hpdc::library::{
    CompositeSkill, ConditionModel, ConditionSummary, KnownConditions, Origin, SkillLibrary,
    SkillRef, Trajectory,
};
use hpdc::sim::Rng64;
use std::collections::BTreeSet;

/// One line of a script after the domain.
#[derive(Debug, Clone)]
pub enum Command {
    Learn { goal: String, steps: Vec<String> },
    Episode,
}

#[derive(Debug, Clone)]
pub struct Script {
    pub domain: Domain,
    pub not_ready: BTreeSet<SkillId>,
    pub commands: Vec<(String, Command)>,
}

/// A skill line: name, condition alternatives, effect literals.
type RawSkill = (String, Vec<Vec<(usize, bool)>>, Vec<(usize, bool)>);

fn var(vars: &mut Vec<String>, name: &str) -> usize {
    if let Some(i) = vars.iter().position(|v| v == name) {
        return i;
    }
    vars.push(name.to_string());
    vars.len() - 1
}

fn literal(vars: &mut Vec<String>, text: &str) -> (usize, bool) {
    let t = text.trim();
    match t.strip_prefix('!') {
        Some(rest) => (var(vars, rest.trim()), false),
        None => (var(vars, t), true),
    }
}

/// Parse a script. Variables are numbered in order of first appearance.
pub fn parse(text: &str) -> Script {
    let mut vars: Vec<String> = Vec::new();
    // First pass: collect variable names in order, so cubes get the final
    // width.
    let mut raw_skills: Vec<RawSkill> = Vec::new();
    let mut start_lits = Vec::new();
    let mut not_ready_names = Vec::new();
    let mut commands_raw = Vec::new();
    for line in text.lines() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        if let Some(rest) = line.strip_prefix("skill ") {
            let (name, body) = rest.split_once(':').expect("skill NAME: PRE -> EFFECT");
            let (pre, eff) = body.split_once("->").expect("PRE -> EFFECT");
            let pre = pre.trim();
            let cubes = if pre == "none" {
                vec![vec![]]
            } else {
                pre.split('|')
                    .map(|alt| alt.split('&').map(|l| literal(&mut vars, l)).collect())
                    .collect()
            };
            let eff = eff.split(',').map(|l| literal(&mut vars, l)).collect();
            raw_skills.push((name.trim().to_string(), cubes, eff));
        } else if let Some(rest) = line.strip_prefix("start ") {
            for l in rest.split_whitespace() {
                start_lits.push(var(&mut vars, l));
            }
        } else if let Some(rest) = line.strip_prefix("notready ") {
            not_ready_names.push(rest.trim().to_string());
        } else if line == "episode" {
            commands_raw.push((line.to_string(), Command::Episode));
        } else if let Some(rest) = line.strip_prefix("learn ") {
            let (eff, steps) = rest.split_once(':').expect("learn EFFECT: STEPS");
            for l in eff.split('&') {
                literal(&mut vars, l);
            }
            commands_raw.push((
                line.to_string(),
                Command::Learn {
                    goal: eff.trim().to_string(),
                    steps: steps
                        .split(',')
                        .map(|s| s.trim().to_string())
                        .filter(|s| !s.is_empty())
                        .collect(),
                },
            ));
        } else {
            panic!("unknown script line: {line}");
        }
    }
    let n = vars.len();
    let skills = raw_skills
        .into_iter()
        .map(|(name, cubes, eff)| Skill {
            name,
            kind: SkillKind::Primitive(Primitive {
                pre: Precondition::Known(Condition {
                    cubes: cubes
                        .into_iter()
                        .map(|c| Cube::from_literals(n, c))
                        .collect(),
                }),
                effect: Effect::from_literals(n, eff),
                fail: 0.0,
                belief: None,
            }),
        })
        .collect();
    let domain = Domain {
        name: "mini".to_string(),
        vars,
        skills,
        noise: 0.0,
        start: Bits::from_indices(n, start_lits),
        curriculum: vec![],
        goal: None,
    };
    let not_ready = not_ready_names
        .iter()
        .map(|s| domain.skill_id(s).expect("notready: unknown skill"))
        .collect();
    Script {
        domain,
        not_ready,
        commands: commands_raw,
    }
}

/// Known conditions, except that some skills are declared not ready.
pub struct ScriptConditions<'d> {
    pub known: KnownConditions<'d>,
    pub not_ready: BTreeSet<SkillId>,
}

impl ConditionModel for ScriptConditions<'_> {
    fn condition(&self, skill: SkillId, s: &State, rng: &mut Rng64) -> Cube {
        self.known.condition(skill, s, rng)
    }
    fn fails_in(&self, skill: SkillId, s: &State) -> bool {
        self.known.fails_in(skill, s)
    }
    fn is_ready(&self, skill: SkillId) -> bool {
        !self.not_ready.contains(&skill)
    }
    fn observe(&mut self, _skill: SkillId, _s: &State, _success: bool) {}
    fn summary(&self, skill: SkillId) -> ConditionSummary {
        let mut s = self.known.summary(skill);
        s.ready = self.is_ready(skill);
        s
    }
}

pub fn cube(domain: &Domain, text: &str) -> Cube {
    let lits = text.split('&').map(|l| {
        let l = l.trim();
        match l.strip_prefix('!') {
            Some(v) => (domain.var_id(v.trim()).expect("variable"), false),
            None => (domain.var_id(l).expect("variable"), true),
        }
    });
    Cube::from_literals(domain.num_vars(), lits)
}

/// Primitive steps by name.
pub fn steps(domain: &Domain, names: &[&str]) -> Vec<SkillId> {
    names
        .iter()
        .map(|n| domain.skill_id(n).unwrap_or_else(|| panic!("no skill {n}")))
        .collect()
}

pub fn names(domain: &Domain, lib: &SkillLibrary, rs: &[SkillRef]) -> String {
    rs.iter()
        .map(|&r| lib.display_name(domain, r))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A composite outside the index (key `None`), refined towards its whole
/// effect: for cases the trainer cannot produce (composite steps, broken
/// trajectories).
pub fn push_composite(
    lib: &mut SkillLibrary,
    domain: &Domain,
    effect: Cube,
    steps: Vec<SkillRef>,
) -> usize {
    lib.composites.push(CompositeSkill {
        name: None,
        effect,
        trajectories: vec![std::sync::Arc::new(Trajectory {
            steps,
            start: domain.start.clone().into(),
        })],
        refined: None,
        origin: Origin::Learned,
        key: None,
    });
    lib.composites.len() - 1
}

/// Turn a domain composite into an IR composite skill (for export tests
/// that need a written composite).
pub fn written_composite(plan: Vec<SkillId>, n: usize) -> SkillKind {
    SkillKind::Composite(Box::new(Composite {
        plan,
        stated_pre: None,
        stated_effect: None,
        derived_pre: Cube::empty(n),
        derived_effect: Effect::empty(n),
        side_effects: Effect::empty(n),
    }))
}
