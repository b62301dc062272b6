//! Refinement (Algorithm 2) on hand-built trajectories.
//!
//! Fixture-driven: every `tests/fixtures/refine/*.txt` is a script (format
//! in `tests/support/mini.rs`) of learned skills, each refined when learned;
//! the snapshot shows each outcome, the plan, its flattened form and the
//! final index. The named tests below pin the cases the brief calls out.

#[path = "support/mini.rs"]
mod mini;

use hpdc::ir::{Cube, Domain, SkillId, State};
use hpdc::learn::refine::{refine, RefineOutcome, SkillFacts, TrajectoryGraph};
use hpdc::library::{ConditionModel, ConditionSummary, KnownConditions, SkillLibrary, SkillRef};
use hpdc::sim::{rng_for, Rng64};
use mini::{Command, ScriptConditions};
use rand::Rng;
use std::fmt::Write;

/// Run a script; return the report the snapshots hold.
fn run_script(text: &str, seed: u64) -> (String, SkillLibrary) {
    let script = mini::parse(text);
    let d = &script.domain;
    let conditions = ScriptConditions {
        known: KnownConditions { domain: d },
        not_ready: script.not_ready.clone(),
    };
    let mut rng = rng_for(seed, 2);
    let mut lib = mini::primitive_library(d);
    let mut learned: Vec<(String, usize)> = Vec::new();
    let mut out = String::new();
    for (line, cmd) in &script.commands {
        writeln!(out, "> {line}").unwrap();
        let ids: Vec<usize> = match cmd {
            Command::Learn { effect, steps } => {
                let st = mini::steps(d, &learned, steps);
                let id =
                    mini::add_learned(&mut lib, d, mini::cube(d, effect), st, script.index_all);
                learned.push((effect.clone(), id));
                vec![id]
            }
            Command::Episode => learned.iter().map(|(_, id)| *id).collect(),
        };
        for id in ids {
            let outcome = refine(&mut lib, id, d, &conditions, &mut rng);
            let plan = lib.composites[id].plan().to_vec();
            let mut facts = SkillFacts::new(&lib, d);
            let flat: Vec<String> = plan
                .iter()
                .flat_map(|&r| facts.flatten(r).expect("flatten"))
                .map(|k| d.skills[k].name.clone())
                .collect();
            writeln!(
                out,
                "  {}: {:?}\n    plan: {}\n    flat: {}",
                mini::name(d, &lib, SkillRef::Composite(id)),
                outcome,
                mini::names(d, &lib, &plan),
                flat.join(", ")
            )
            .unwrap();
        }
    }
    writeln!(out, "index:").unwrap();
    for ((v, val), refs) in &lib.index {
        let learned_refs: Vec<SkillRef> = refs
            .iter()
            .copied()
            .filter(|r| matches!(r, SkillRef::Composite(_)))
            .collect();
        if learned_refs.is_empty() {
            continue;
        }
        let lit = if *val {
            d.vars[*v].clone()
        } else {
            format!("!{}", d.vars[*v])
        };
        writeln!(out, "  {lit}: {}", mini::names(d, &lib, &learned_refs)).unwrap();
    }
    (out, lib)
}

#[test]
fn fixtures() {
    insta::glob!("fixtures/refine/*.txt", |path| {
        let text = std::fs::read_to_string(path).unwrap();
        let (report, _) = run_script(&text, 0);
        insta::assert_snapshot!(report);
    });
}

const CRAFTING_START: &str = "
skill get_wood: none -> wood
skill get_stone: none -> stone
skill make_stick: wood -> stick
skill make_stone_pickaxe: stone & stick -> stone_pickaxe
skill get_coal: stone_pickaxe -> coal
";

fn plan_names(text: &str, id: usize) -> (String, RefineOutcome) {
    let script = mini::parse(text);
    let d = &script.domain;
    let conditions = KnownConditions { domain: d };
    let mut rng = rng_for(0, 2);
    let mut lib = mini::primitive_library(d);
    let mut learned = Vec::new();
    let mut last = RefineOutcome::Unchanged;
    for (_, cmd) in &script.commands {
        if let Command::Learn { effect, steps } = cmd {
            let st = mini::steps(d, &learned, steps);
            let cid = mini::add_learned(&mut lib, d, mini::cube(d, effect), st, script.index_all);
            learned.push((effect.clone(), cid));
            last = refine(&mut lib, cid, d, &conditions, &mut rng);
        }
    }
    (mini::names(d, &lib, lib.composites[id].plan()), last)
}

/// The paper's Figure 1: with learned skills for stick and stone_pickaxe,
/// the coal trajectory refines to `skill(stone_pickaxe), get_coal`.
#[test]
fn figure_1_get_coal() {
    for index in ["", "index all"] {
        let text = format!(
            "{CRAFTING_START}{index}
learn stick: get_wood, make_stick
learn stone_pickaxe: get_wood, make_stick, get_stone, make_stone_pickaxe
learn coal: get_wood, make_stick, get_stone, make_stone_pickaxe, get_coal
"
        );
        let (pick, _) = plan_names(&text, 1);
        assert_eq!(
            pick, "skill(stick), get_stone, make_stone_pickaxe",
            "{index}"
        );
        let (coal, outcome) = plan_names(&text, 2);
        assert_eq!(coal, "skill(stone_pickaxe), get_coal", "{index}");
        assert_eq!(outcome, RefineOutcome::Refined);
    }
}

/// Refinement drops steps the desired effect does not need.
#[test]
fn unneeded_steps_are_dropped() {
    let text = format!("{CRAFTING_START}\nlearn stick: get_stone, get_wood, make_stick\n");
    let (plan, outcome) = plan_names(&text, 0);
    assert_eq!(plan, "get_wood, make_stick");
    assert_eq!(outcome, RefineOutcome::Refined);
}

/// A replacement that makes the plan longer is not kept.
#[test]
fn longer_refinement_is_not_kept() {
    // The string-and-bow skill is indexed under string and covers
    // get_string, so the arrow plan would become
    // `skill(string & bow), get_stone, make_arrow`: 5 steps instead of 3.
    let text = "
skill get_wood: none -> wood
skill get_string: none -> string
skill get_stone: none -> stone
skill make_bow: wood & string -> bow
skill make_arrow: stone & string -> arrow
learn string & bow: get_string, get_wood, make_bow
learn arrow: get_string, get_stone, make_arrow
";
    let (plan, outcome) = plan_names(text, 1);
    assert_eq!(outcome, RefineOutcome::Unchanged);
    assert_eq!(plan, "get_string, get_stone, make_arrow");
    let (_, lib) = run_script(text, 0);
    assert!(lib.composites[1].refined.is_none());
    assert!(lib.composites[0].refined.is_some());
}

/// A learned skill whose plan refines to one skill is useless: removed
/// from the index (kept in `composites`, so ids stay valid).
#[test]
fn single_skill_refinement_is_removed() {
    let text = format!(
        "{CRAFTING_START}
learn stone_pickaxe: get_wood, make_stick, get_stone, make_stone_pickaxe
learn stone_pickaxe: get_stone, get_wood, make_stick, make_stone_pickaxe
learn wood: get_wood
"
    );
    let (_, lib) = run_script(&text, 0);
    let in_index = |id: usize| {
        lib.index
            .values()
            .any(|v| v.contains(&SkillRef::Composite(id)))
    };
    assert!(in_index(0));
    assert!(
        !in_index(1),
        "second stone_pickaxe skill is [skill(stone_pickaxe)]"
    );
    assert!(!in_index(2), "wood skill is [get_wood]");
    assert_eq!(lib.composites.len(), 3);
    let (_, outcome) = plan_names(&text, 2);
    assert_eq!(outcome, RefineOutcome::Removed);
}

/// A trajectory that never achieves the skill's effect: handled, and the
/// skill is left as it was.
#[test]
fn missing_desired_effect_is_unchanged() {
    let script = mini::parse(CRAFTING_START);
    let d = &script.domain;
    let conditions = KnownConditions { domain: d };
    let mut lib = mini::primitive_library(d);
    let steps = vec![SkillRef::Primitive(d.skill_id("get_wood").unwrap())];
    let id = mini::add_learned(&mut lib, d, mini::cube(d, "coal"), steps, false);
    let before = format!("{lib:?}");
    let outcome = refine(&mut lib, id, d, &conditions, &mut rng_for(0, 2));
    assert_eq!(outcome, RefineOutcome::Unchanged);
    assert_eq!(format!("{lib:?}"), before);
    // Out-of-range ids and empty trajectories are handled too.
    assert_eq!(
        refine(&mut lib, 99, d, &conditions, &mut rng_for(0, 2)),
        RefineOutcome::Unchanged
    );
    lib.composites[id].trajectories.clear();
    assert_eq!(
        refine(&mut lib, id, d, &conditions, &mut rng_for(0, 2)),
        RefineOutcome::Unchanged
    );
}

#[test]
fn not_ready_conditions_block_refinement() {
    let text = format!(
        "{CRAFTING_START}
notready make_stick
learn stick: get_stone, get_wood, make_stick
"
    );
    let (report, lib) = run_script(&text, 0);
    assert!(report.contains("NotReady"), "{report}");
    assert!(lib.composites[0].refined.is_none());
}

/// A composite step counts as ready only when all its primitives are.
#[test]
fn composite_steps_need_all_primitives_ready() {
    let text = format!(
        "{CRAFTING_START}
learn stick: get_wood, make_stick
learn stone_pickaxe: skill(stick), get_stone, make_stone_pickaxe
"
    );
    let script = mini::parse(&text);
    let d = &script.domain;
    let mut lib = mini::primitive_library(d);
    let st = mini::steps(d, &[], &["get_wood".into(), "make_stick".into()]);
    let stick = mini::add_learned(&mut lib, d, mini::cube(d, "stick"), st, false);
    let st = mini::steps(
        d,
        &[("stick".into(), stick)],
        &[
            "skill(stick)".into(),
            "get_stone".into(),
            "make_stone_pickaxe".into(),
        ],
    );
    let pick = mini::add_learned(&mut lib, d, mini::cube(d, "stone_pickaxe"), st, false);
    let conditions = ScriptConditions {
        known: KnownConditions { domain: d },
        not_ready: [d.skill_id("get_wood").unwrap()].into_iter().collect(),
    };
    assert_eq!(
        refine(&mut lib, pick, d, &conditions, &mut rng_for(0, 2)),
        RefineOutcome::NotReady
    );
}

/// Graph edges only go from earlier to later nodes, and a replacement that
/// would close a cycle is refused.
#[test]
fn graph_is_acyclic_and_cyclic_replacements_are_refused() {
    // make_stick needs the bow, which needs wood: replacing get_wood and
    // make_stick by one node that needs the bow would put the bow both
    // after (it needs wood) and before (the new node needs it) that node.
    let script = mini::parse(
        "
skill get_wood: none -> wood
skill make_bow: wood -> bow
skill make_stick: wood & bow -> stick
",
    );
    let d = &script.domain;
    let lib = mini::primitive_library(d);
    let known = KnownConditions { domain: d };
    let mut rng = rng_for(0, 2);
    let mut oracle = |k: SkillId, s: &State| known.condition(k, s, &mut rng);
    let mut facts = SkillFacts::new(&lib, d);
    let steps: Vec<SkillRef> = ["get_wood", "make_bow", "make_stick"]
        .iter()
        .map(|n| SkillRef::Primitive(d.skill_id(n).unwrap()))
        .collect();
    let g = TrajectoryGraph::build(&steps, &d.start, &mut facts, &mut oracle).unwrap();
    for e in g.graph.edge_indices() {
        let (a, b) = g.graph.edge_endpoints(e).unwrap();
        assert!(g.graph[a].position < g.graph[b].position);
    }
    assert_eq!(g.graph.edge_count(), 3);
    let nodes: Vec<_> = g.topological();
    let covered = [nodes[0], nodes[2]].into_iter().collect();
    let effect = mini::cube(d, "wood & stick");
    let needs_bow = mini::cube(d, "bow");
    assert!(g
        .replace(&covered, SkillRef::Composite(0), effect.clone(), needs_bow)
        .is_none());
    // The same replacement with a condition the bow does not feed is fine.
    let next = g
        .replace(
            &covered,
            SkillRef::Composite(0),
            effect,
            Cube::empty(d.num_vars()),
        )
        .expect("acyclic");
    assert_eq!(next.graph.node_count(), 2);
}

/// A step whose effect already holds in the replay gets no node, so a
/// repeated step (noise undid it) does not reach the plan twice.
#[test]
fn replay_skips_steps_that_change_nothing() {
    let text = format!("{CRAFTING_START}\nlearn stick: get_wood, get_wood, make_stick\n");
    let (plan, _) = plan_names(&text, 0);
    assert_eq!(plan, "get_wood, make_stick");
}

/// A condition model that samples, as a learner does: each condition is
/// the true one or, with probability 1/2, the true one without its first
/// literal.
struct Sampling<'d> {
    known: KnownConditions<'d>,
}

impl ConditionModel for Sampling<'_> {
    fn condition(&self, skill: SkillId, s: &State, rng: &mut Rng64) -> Cube {
        let mut c = self.known.condition(skill, s, rng);
        if rng.gen_bool(0.5) {
            let first = c.literals().next();
            if let Some((v, _)) = first {
                c.mask.set(v, false);
                c.values.set(v, false);
            }
        }
        c
    }
    fn fails_in(&self, skill: SkillId, s: &State) -> bool {
        self.known.fails_in(skill, s)
    }
    fn is_ready(&self, _skill: SkillId) -> bool {
        true
    }
    fn observe(&mut self, _skill: SkillId, _s: &State, _success: bool) {}
    fn summary(&self, skill: SkillId) -> ConditionSummary {
        self.known.summary(skill)
    }
}

fn sampled_run(d: &Domain, seed: u64) -> String {
    let conditions = Sampling {
        known: KnownConditions { domain: d },
    };
    let mut rng = rng_for(seed, 2);
    let mut lib = mini::primitive_library(d);
    let mut out = String::new();
    let mut learned = Vec::new();
    let plans: [(&str, &[&str]); 3] = [
        ("stick", &["get_stone", "get_wood", "make_stick"]),
        (
            "stone_pickaxe",
            &["get_wood", "make_stick", "get_stone", "make_stone_pickaxe"],
        ),
        (
            "coal",
            &[
                "get_wood",
                "make_stick",
                "get_stone",
                "make_stone_pickaxe",
                "get_coal",
            ],
        ),
    ];
    for round in 0..3 {
        if round == 0 {
            for (e, st) in plans {
                let names: Vec<String> = st.iter().map(|s| s.to_string()).collect();
                let steps = mini::steps(d, &learned, &names);
                let id = mini::add_learned(&mut lib, d, mini::cube(d, e), steps, true);
                learned.push((e.to_string(), id));
            }
        }
        for (_, id) in &learned {
            let o = refine(&mut lib, *id, d, &conditions, &mut rng);
            writeln!(
                out,
                "{o:?} {}",
                mini::names(d, &lib, lib.composites[*id].plan())
            )
            .unwrap();
        }
    }
    write!(out, "{:?}", lib.index).unwrap();
    out
}

/// Same input and seed, same refinement, even when conditions sample.
#[test]
fn deterministic_with_sampled_conditions() {
    let d = mini::parse(CRAFTING_START).domain;
    for seed in 0..8 {
        assert_eq!(sampled_run(&d, seed), sampled_run(&d, seed));
    }
}

/// Whatever the sampled conditions, refinement never lengthens a plan.
/// (Wrong conditions may make a plan wrong, as in the reference: that is
/// the condition learner's business, not refinement's.)
#[test]
fn sampled_conditions_never_lengthen_plans() {
    let d = mini::parse(CRAFTING_START).domain;
    let conditions = Sampling {
        known: KnownConditions { domain: &d },
    };
    for seed in 0..32 {
        let mut rng = rng_for(seed, 2);
        let mut lib = mini::primitive_library(&d);
        let mut learned = Vec::new();
        for (e, st) in [
            ("stick", vec!["get_wood", "make_stick"]),
            (
                "stone_pickaxe",
                vec!["get_wood", "get_stone", "make_stick", "make_stone_pickaxe"],
            ),
            (
                "coal",
                vec![
                    "get_stone",
                    "get_wood",
                    "make_stick",
                    "make_stone_pickaxe",
                    "get_coal",
                ],
            ),
        ] {
            let names: Vec<String> = st.iter().map(|s| s.to_string()).collect();
            let steps = mini::steps(&d, &learned, &names);
            let id = mini::add_learned(&mut lib, &d, mini::cube(&d, e), steps, seed % 2 == 0);
            learned.push((e.to_string(), id));
            for &(_, id) in &learned {
                refine(&mut lib, id, &d, &conditions, &mut rng);
            }
        }
        for &(_, id) in &learned {
            let skill = &lib.composites[id];
            let mut facts = SkillFacts::new(&lib, &d);
            let flat = facts.seq_len(skill.plan()).unwrap();
            let traj = skill.shortest_trajectory().unwrap();
            assert!(flat <= traj.steps.len(), "seed {seed}");
        }
    }
}

/// With known conditions every kept plan achieves the skill's effect from
/// its start state, each primitive's condition holding when it runs.
#[test]
fn known_conditions_keep_plans_valid() {
    let text = format!(
        "{CRAFTING_START}
index all
learn stick: get_stone, get_wood, make_stick
learn stone_pickaxe: get_wood, get_stone, make_stick, make_stone_pickaxe
learn coal: get_stone, get_wood, make_stick, make_stone_pickaxe, get_coal
episode
"
    );
    let (_, lib) = run_script(&text, 0);
    let d = mini::parse(&text).domain;
    for skill in &lib.composites {
        let mut facts = SkillFacts::new(&lib, &d);
        let flat: Vec<SkillId> = skill
            .plan()
            .iter()
            .flat_map(|&r| facts.flatten(r).unwrap())
            .collect();
        let mut s = skill.shortest_trajectory().unwrap().start.clone();
        for k in flat {
            let p = d.skills[k].as_primitive().unwrap();
            if let hpdc::ir::Precondition::Known(c) = &p.pre {
                assert!(c.holds(&s), "{} fails", d.skills[k].name);
            }
            p.effect.apply(&mut s);
        }
        assert!(skill.effect.holds(&s));
    }
}
