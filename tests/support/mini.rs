//! A tiny text format for hand-built domains and learned skills, shared by
//! the refinement and export tests (no parser needed).
//!
//! ```text
//! # comment
//! start wood                      (variables true at the start)
//! index all                       (index learned skills under every variable
//!                                  their trajectory changes, as the reference;
//!                                  default: only their intended effect)
//! skill get_wood: none -> wood
//! skill make_stick: wood -> stick
//! skill either: a | b & c -> d, !e
//! notready make_stick             (its condition is not ready yet)
//! learn stick: get_wood, make_stick
//!                                 (a learned skill with that intended effect
//!                                  and trajectory, then refined at once)
//! learn coal: skill(stone_pickaxe), get_coal
//!                                 (skill(E): the latest learned skill with
//!                                  intended effect E, as written)
//! episode                         (refine every learned skill, in order)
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
    Learn { effect: String, steps: Vec<String> },
    Episode,
}

#[derive(Debug, Clone)]
pub struct Script {
    pub domain: Domain,
    pub index_all: bool,
    pub not_ready: BTreeSet<SkillId>,
    pub commands: Vec<(String, Command)>,
}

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
    let mut raw_skills: Vec<(String, Vec<Vec<(usize, bool)>>, Vec<(usize, bool)>)> = Vec::new();
    let mut start_lits = Vec::new();
    let mut index_all = false;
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
        } else if line == "index all" {
            index_all = true;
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
                    effect: eff.trim().to_string(),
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
        index_all,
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

/// A library holding the domain's primitives, indexed by their effects.
pub fn primitive_library(domain: &Domain) -> SkillLibrary {
    let mut lib = SkillLibrary::default();
    for k in domain.primitives() {
        for lit in domain.skills[k].effect().literals() {
            lib.index
                .entry(lit)
                .or_default()
                .push(SkillRef::Primitive(k));
        }
    }
    lib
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

/// Resolve step names: primitives by name, `skill(E)` the latest learned
/// skill whose effect was written `E`.
pub fn steps(domain: &Domain, learned: &[(String, usize)], names: &[String]) -> Vec<SkillRef> {
    names
        .iter()
        .map(|name| {
            if let Some(inner) = name
                .strip_prefix("skill(")
                .and_then(|r| r.strip_suffix(')'))
            {
                let (_, id) = learned
                    .iter()
                    .rev()
                    .find(|(e, _)| e == inner.trim())
                    .unwrap_or_else(|| panic!("no learned skill {inner}"));
                SkillRef::Composite(*id)
            } else {
                SkillRef::Primitive(
                    domain
                        .skill_id(name)
                        .unwrap_or_else(|| panic!("no skill {name}")),
                )
            }
        })
        .collect()
}

/// Add a learned skill with `effect` and one trajectory from the domain's
/// start state, indexed under its intended effect (or, with `index_all`,
/// under every variable the trajectory changes too, intended ones last).
pub fn add_learned(
    lib: &mut SkillLibrary,
    domain: &Domain,
    effect: Cube,
    steps: Vec<SkillRef>,
    index_all: bool,
) -> usize {
    let id = lib.composites.len();
    let mut keys: Vec<(usize, bool)> = Vec::new();
    if index_all {
        let mut facts = hpdc::learn::refine::SkillFacts::new(lib, domain);
        let mut e = Effect::empty(domain.num_vars());
        for &s in &steps {
            e = e.then(&facts.effect(s).expect("effect"));
        }
        keys.extend(e.literals());
    }
    keys.extend(effect.literals());
    keys.sort();
    keys.dedup();
    lib.composites.push(CompositeSkill {
        name: None,
        effect,
        trajectories: vec![Trajectory {
            steps,
            start: domain.start.clone(),
        }],
        refined: None,
        origin: Origin::Learned,
    });
    for k in keys {
        lib.index
            .entry(k)
            .or_default()
            .push(SkillRef::Composite(id));
    }
    id
}

/// A skill as the tests print it: a primitive's name, `skill(EFFECT)` for
/// a composite.
pub fn name(domain: &Domain, lib: &SkillLibrary, r: SkillRef) -> String {
    match r {
        SkillRef::Primitive(k) => domain.skills[k].name.clone(),
        SkillRef::Composite(c) => {
            format!(
                "skill({})",
                domain.cube_to_string(&lib.composites[c].effect)
            )
        }
    }
}

pub fn names(domain: &Domain, lib: &SkillLibrary, rs: &[SkillRef]) -> String {
    rs.iter()
        .map(|&r| name(domain, lib, r))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Turn a domain composite into an IR composite skill (for export tests
/// that need a written composite).
pub fn written_composite(plan: Vec<SkillId>, n: usize) -> SkillKind {
    SkillKind::Composite(Composite {
        plan,
        stated_pre: None,
        stated_effect: None,
        derived_pre: Cube::empty(n),
        derived_effect: Effect::empty(n),
        side_effects: Effect::empty(n),
    })
}
