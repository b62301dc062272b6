//! Refinement (Algorithm 2) on hand-built trajectories.
//!
//! Fixture-driven: every `tests/fixtures/refine/*.txt` is a script (format
//! in `tests/support/mini.rs`) of successful episodes, each learned as the
//! trainer does (`SkillLibrary::learn_trajectory`, one copy per index key)
//! and followed by an end-of-episode refinement of every learned copy in
//! the index; the snapshot shows each outcome, the plan, its flattened form
//! and the final index. The named tests pin the cases the brief calls out.

#[path = "../support/mini.rs"]
pub(crate) mod mini;

use hpdc::ir::{Cube, Domain, SkillId, State};
use hpdc::learn::refine::{RefineCache, RefineOutcome, TrajectoryGraph};
use hpdc::library::facts::SkillFacts;
use hpdc::library::{
    ConditionModel, ConditionSummary, KnownConditions, LearnOutcome, SkillLibrary, SkillRef,
};
use hpdc::sim::{rng_for, Rng64};
use mini::{Command, ScriptConditions};
use rand::Rng;

/// One refinement with a fresh cache: its outcome.
fn refine(
    lib: &mut SkillLibrary,
    c: usize,
    d: &Domain,
    model: &dyn ConditionModel,
    rng: &mut Rng64,
) -> RefineOutcome {
    hpdc::learn::refine::refine(lib, c, d, model, rng, &mut RefineCache::default()).outcome
}
use std::fmt::Write;

/// Every learned composite in the index, in the trainer's order.
fn refine_round(
    d: &Domain,
    lib: &mut SkillLibrary,
    model: &dyn ConditionModel,
    rng: &mut Rng64,
    out: &mut String,
) {
    for c in lib.learned() {
        let outcome = refine(lib, c, d, model, rng);
        let plan = lib.composites[c].plan().to_vec();
        let flat: Vec<String> = plan
            .iter()
            .flat_map(|&r| lib.flatten(r))
            .map(|k| d.skills[k].name.clone())
            .collect();
        writeln!(
            out,
            "  {} #{c}: {:?}\n    plan: {}\n    flat: {}",
            lib.display_name(d, SkillRef::Composite(c)),
            outcome,
            mini::names(d, lib, &plan),
            flat.join(", ")
        )
        .unwrap();
    }
}

/// Run a script with `model`; return the report the snapshots hold.
fn run_with(
    d: &Domain,
    script: &mini::Script,
    model: &dyn ConditionModel,
    seed: u64,
) -> (String, SkillLibrary) {
    let mut rng = rng_for(seed, 2);
    let mut lib = SkillLibrary::from_domain(d);
    let mut out = String::new();
    for (line, cmd) in &script.commands {
        writeln!(out, "> {line}").unwrap();
        if let Command::Learn { goal, steps } = cmd {
            let names: Vec<&str> = steps.iter().map(String::as_str).collect();
            let learned = lib.learn_trajectory(
                &d.start,
                &mini::cube(d, goal),
                &mini::steps(d, &names),
                model,
                &mut rng,
            );
            writeln!(out, "  learned: {learned:?}").unwrap();
        }
        refine_round(d, &mut lib, model, &mut rng, &mut out);
    }
    writeln!(out, "index:").unwrap();
    for key in lib.keys() {
        let learned_refs: Vec<SkillRef> = lib
            .skills_under(*key)
            .iter()
            .copied()
            .filter(|r| matches!(r, SkillRef::Composite(_)))
            .collect();
        if learned_refs.is_empty() {
            continue;
        }
        let (v, val) = *key;
        let lit = if val {
            d.vars[v].clone()
        } else {
            format!("!{}", d.vars[v])
        };
        writeln!(out, "  {lit}: {}", mini::names(d, &lib, &learned_refs)).unwrap();
    }
    (out, lib)
}

fn run_script(text: &str, seed: u64) -> (String, SkillLibrary) {
    let script = mini::parse(text);
    let d = &script.domain;
    let conditions = ScriptConditions {
        known: KnownConditions { domain: d },
        not_ready: script.not_ready.clone(),
    };
    run_with(d, &script, &conditions, seed)
}

#[test]
fn fixtures() {
    insta::glob!("../fixtures/refine", "*.txt", |path| {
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
skill get_string: none -> string
skill make_bow: wood & string -> bow
skill make_arrow: stone & string -> arrow
";

/// The learned copy indexed under `var` (true), if any.
fn copy_under(d: &Domain, lib: &SkillLibrary, var: &str) -> Option<usize> {
    let v = d.var_id(var).unwrap();
    lib.skills_under((v, true)).iter().find_map(|r| match r {
        SkillRef::Composite(c) => Some(*c),
        SkillRef::Primitive(_) => None,
    })
}

fn plan_under(text: &str, var: &str) -> String {
    let (_, lib) = run_script(text, 0);
    let d = mini::parse(text).domain;
    match copy_under(&d, &lib, var) {
        Some(c) => mini::names(&d, &lib, lib.composites[c].plan()),
        None => "(none)".to_string(),
    }
}

/// The paper's Figure 1: with learned skills for stick and stone_pickaxe,
/// the coal trajectory refines to `skill(stone_pickaxe), get_coal`.
#[test]
fn figure_1_get_coal() {
    let text = format!(
        "{CRAFTING_START}
learn stick: get_wood, make_stick
learn stone_pickaxe: get_wood, make_stick, get_stone, make_stone_pickaxe
learn coal: get_wood, make_stick, get_stone, make_stone_pickaxe, get_coal
"
    );
    assert_eq!(plan_under(&text, "stick"), "get_wood, make_stick");
    assert_eq!(
        plan_under(&text, "stone_pickaxe"),
        "skill(stick), get_stone, make_stone_pickaxe"
    );
    assert_eq!(plan_under(&text, "coal"), "skill(stone_pickaxe), get_coal");
    // The copies under intermediate variables refined to one skill each
    // and left the index: wood is get_wood, stone get_stone, …
    let (_, lib) = run_script(&text, 0);
    let d = mini::parse(&text).domain;
    for var in ["wood", "stone"] {
        assert_eq!(copy_under(&d, &lib, var), None, "{var}");
    }
}

/// Refinement drops steps the desired effect does not need.
#[test]
fn unneeded_steps_are_dropped() {
    let text = format!("{CRAFTING_START}\nlearn stick: get_stone, get_wood, make_stick\n");
    assert_eq!(plan_under(&text, "stick"), "get_wood, make_stick");
}

/// A replacement that makes the plan longer is not kept: the plan stays the
/// trajectory and the skill is not marked refined.
#[test]
fn longer_refinement_is_not_kept() {
    // Built by hand: the trainer's per-key copies make this rare (a copy
    // that covers get_string is usually the `string` copy, which refines
    // to one skill and leaves the index first).
    let script = mini::parse(CRAFTING_START);
    let d = &script.domain;
    let model = KnownConditions { domain: d };
    let mut rng = rng_for(0, 2);
    let mut lib = SkillLibrary::from_domain(d);
    // A refined skill with effect {string, wood, bow}, indexed under string.
    let bow = mini::push_composite(
        &mut lib,
        d,
        mini::cube(d, "string & wood & bow"),
        mini::steps(d, &["get_string", "get_wood", "make_bow"])
            .into_iter()
            .map(SkillRef::Primitive)
            .collect(),
    );
    let string = d.var_id("string").unwrap();
    lib.push_under((string, true), SkillRef::Composite(bow));
    assert_eq!(
        refine(&mut lib, bow, d, &model, &mut rng),
        RefineOutcome::Refined
    );
    // The arrow trajectory: get_string seeds a replacement by the bow skill
    // (its effect contains string, its condition is none), giving
    // skill(bow), get_stone, make_arrow: 5 steps instead of 3.
    let arrow = mini::push_composite(
        &mut lib,
        d,
        mini::cube(d, "arrow"),
        mini::steps(d, &["get_string", "get_stone", "make_arrow"])
            .into_iter()
            .map(SkillRef::Primitive)
            .collect(),
    );
    assert_eq!(
        refine(&mut lib, arrow, d, &model, &mut rng),
        RefineOutcome::Unchanged
    );
    assert!(lib.composites[arrow].refined.is_none());
    assert_eq!(
        mini::names(d, &lib, lib.composites[arrow].plan()),
        "get_string, get_stone, make_arrow"
    );
}

/// A learned skill whose plan refines to one skill is useless: removed
/// from the index (kept in `composites`, so ids stay valid).
#[test]
fn single_skill_refinement_is_removed() {
    // Learning `stick` makes a copy under wood too, whose plan for wood is
    // just get_wood.
    let script = mini::parse(CRAFTING_START);
    let d = &script.domain;
    let model = KnownConditions { domain: d };
    let mut rng = rng_for(0, 2);
    let mut lib = SkillLibrary::from_domain(d);
    let LearnOutcome::NewSkill(copies) = lib.learn_trajectory(
        &d.start,
        &mini::cube(d, "stick"),
        &mini::steps(d, &["get_wood", "make_stick"]),
        &model,
        &mut rng,
    ) else {
        panic!("expected a new skill");
    };
    let wood = copy_under(d, &lib, "wood").expect("a copy under wood");
    assert!(copies.contains(&wood));
    assert_eq!(
        refine(&mut lib, wood, d, &model, &mut rng),
        RefineOutcome::Removed
    );
    assert!(!lib.learned().contains(&wood));
    assert_eq!(copy_under(d, &lib, "wood"), None);
    assert!(lib.composites.len() > wood, "ids stay valid");
    let stick = copy_under(d, &lib, "stick").expect("a copy under stick");
    assert_eq!(
        refine(&mut lib, stick, d, &model, &mut rng),
        RefineOutcome::Refined
    );
}

/// A trajectory that never achieves the skill's effect: handled, and the
/// skill is left exactly as it was.
#[test]
fn missing_desired_effect_is_unchanged() {
    let script = mini::parse(CRAFTING_START);
    let d = &script.domain;
    let model = KnownConditions { domain: d };
    let mut lib = SkillLibrary::from_domain(d);
    let steps = vec![SkillRef::Primitive(d.skill_id("get_wood").unwrap())];
    let id = mini::push_composite(&mut lib, d, mini::cube(d, "coal"), steps);
    let before = format!("{:?}", lib.composites);
    assert_eq!(
        refine(&mut lib, id, d, &model, &mut rng_for(0, 2)),
        RefineOutcome::Unchanged
    );
    assert_eq!(format!("{:?}", lib.composites), before);
    // Out-of-range ids and empty trajectories are handled too.
    assert_eq!(
        refine(&mut lib, 99, d, &model, &mut rng_for(0, 2)),
        RefineOutcome::Unchanged
    );
    lib.composites[id].trajectories.clear();
    assert_eq!(
        refine(&mut lib, id, d, &model, &mut rng_for(0, 2)),
        RefineOutcome::Unchanged
    );
}

/// With noise, an episode can start with wood already true and still run
/// get_wood (noise took it away): the noise-free replay skips that step,
/// so the copy under wood finds no node carrying wood.
#[test]
fn replayed_start_without_carrier_is_unchanged() {
    let text = format!(
        "start wood\n{CRAFTING_START}\nlearn stone_pickaxe: get_wood, make_stick, get_stone, make_stone_pickaxe\n"
    );
    let (report, lib) = run_script(&text, 0);
    assert!(report.contains("skill(wood) #0: Unchanged"), "{report}");
    let d = mini::parse(&text).domain;
    assert_eq!(
        copy_under(&d, &lib, "stone_pickaxe").map(|c| mini::names(
            &d,
            &lib,
            lib.composites[c].plan()
        )),
        Some("make_stick, get_stone, make_stone_pickaxe".to_string())
    );
}

#[test]
fn not_ready_conditions_block_refinement() {
    let text = format!(
        "{CRAFTING_START}\nnotready make_stick\nlearn stick: get_stone, get_wood, make_stick\n"
    );
    let (report, lib) = run_script(&text, 0);
    assert!(report.contains("NotReady"), "{report}");
    assert!(lib.composites.iter().all(|c| c.refined.is_none()));
}

/// A composite step counts as ready only when all its primitives are.
#[test]
fn composite_steps_need_all_primitives_ready() {
    let script = mini::parse(CRAFTING_START);
    let d = &script.domain;
    let mut lib = SkillLibrary::from_domain(d);
    let prim = |names: &[&str]| -> Vec<SkillRef> {
        mini::steps(d, names)
            .into_iter()
            .map(SkillRef::Primitive)
            .collect()
    };
    let stick = mini::push_composite(
        &mut lib,
        d,
        mini::cube(d, "wood & stick"),
        prim(&["get_wood", "make_stick"]),
    );
    let mut steps = vec![SkillRef::Composite(stick)];
    steps.extend(prim(&["get_stone", "make_stone_pickaxe"]));
    let pick = mini::push_composite(&mut lib, d, mini::cube(d, "stone_pickaxe"), steps);
    let not_ready = ScriptConditions {
        known: KnownConditions { domain: d },
        not_ready: [d.skill_id("get_wood").unwrap()].into_iter().collect(),
    };
    assert_eq!(
        refine(&mut lib, pick, d, &not_ready, &mut rng_for(0, 2)),
        RefineOutcome::NotReady
    );
    let ready = KnownConditions { domain: d };
    assert_eq!(
        refine(&mut lib, pick, d, &ready, &mut rng_for(0, 2)),
        RefineOutcome::Refined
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
    let lib = SkillLibrary::from_domain(d);
    let known = KnownConditions { domain: d };
    let mut rng = rng_for(0, 2);
    let mut oracle = |k: SkillId, s: &State| known.condition(k, s, &mut rng);
    let mut facts = SkillFacts::new(&lib, d);
    let steps: Vec<SkillRef> = mini::steps(d, &["get_wood", "make_bow", "make_stick"])
        .into_iter()
        .map(SkillRef::Primitive)
        .collect();
    let g = TrajectoryGraph::build(&steps, &d.start, &mut facts, &mut oracle).unwrap();
    for e in g.graph.edge_indices() {
        let (a, b) = g.graph.edge_endpoints(e).unwrap();
        assert!(g.graph[a].position < g.graph[b].position);
    }
    assert_eq!(g.graph.edge_count(), 3);
    let nodes = g.topological();
    let covered = [nodes[0], nodes[2]].into_iter().collect();
    let effect = mini::cube(d, "wood & stick");
    assert!(g
        .replace(
            &covered,
            SkillRef::Composite(0),
            effect.clone(),
            mini::cube(d, "bow")
        )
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
    assert_eq!(plan_under(&text, "stick"), "get_wood, make_stick");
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

const SAMPLED: &str = "
learn stick: get_stone, get_wood, make_stick
learn stone_pickaxe: get_wood, get_stone, make_stick, make_stone_pickaxe
learn coal: get_stone, get_wood, make_stick, make_stone_pickaxe, get_coal
episode
episode
";

/// Same input and seed, same refinement, even when conditions sample.
#[test]
fn deterministic_with_sampled_conditions() {
    let script = mini::parse(&format!("{CRAFTING_START}{SAMPLED}"));
    let d = &script.domain;
    let model = Sampling {
        known: KnownConditions { domain: d },
    };
    let mut distinct = std::collections::BTreeSet::new();
    for seed in 0..8 {
        let (a, _) = run_with(d, &script, &model, seed);
        let (b, _) = run_with(d, &script, &model, seed);
        assert_eq!(a, b, "seed {seed}");
        distinct.insert(a);
    }
    // The sampling does reach refinement (else this test shows nothing).
    assert!(distinct.len() > 1);
}

/// Whatever the sampled conditions, refinement never lengthens a plan.
/// (Wrong conditions may make a plan wrong, as in the reference: that is
/// the condition learner's business, not refinement's.)
#[test]
fn sampled_conditions_never_lengthen_plans() {
    let script = mini::parse(&format!("{CRAFTING_START}{SAMPLED}"));
    let d = &script.domain;
    let model = Sampling {
        known: KnownConditions { domain: d },
    };
    for seed in 0..32 {
        let (_, lib) = run_with(d, &script, &model, seed);
        for c in lib.learned() {
            let skill = &lib.composites[c];
            let flat = lib.flatten(SkillRef::Composite(c)).len();
            let traj = skill.shortest_trajectory().unwrap();
            assert!(flat <= traj.steps.len(), "seed {seed}");
        }
    }
}

/// With known conditions every kept plan achieves its key from its start
/// state, each primitive's condition holding when it runs.
#[test]
fn known_conditions_keep_plans_valid() {
    let text = format!("{CRAFTING_START}{SAMPLED}");
    let (_, lib) = run_script(&text, 0);
    let d = mini::parse(&text).domain;
    assert!(lib.learned().len() >= 3);
    for c in lib.learned() {
        let skill = &lib.composites[c];
        let mut s = skill.shortest_trajectory().unwrap().start.as_ref().clone();
        for k in lib.flatten(SkillRef::Composite(c)) {
            let p = d.skills[k].as_primitive().unwrap();
            if let hpdc::ir::Precondition::Known(cond) = &p.pre {
                assert!(cond.holds(&s), "{} fails", d.skills[k].name);
            }
            p.effect.apply(&mut s);
        }
        let (v, val) = skill.key.unwrap();
        assert_eq!(s.get(v), val);
    }
}

/// Random domains (skill i sets variable i and needs a random set of
/// earlier variables), random successful episodes with exploration steps,
/// learned and refined with sampled conditions for many rounds: refinement
/// never panics, never lengthens a plan, and the export of the result
/// parses and names every plan step.
#[test]
fn random_domains_with_sampled_conditions() {
    use hpdc::ir::{Bits, Condition, Effect, Precondition, Primitive, Skill, SkillKind};
    for seed in 0..24u64 {
        let mut rng = rng_for(seed, 7);
        let n = 12;
        let vars: Vec<String> = (0..n).map(|i| format!("v{i}")).collect();
        let pres: Vec<Vec<usize>> = (0..n)
            .map(|i| (0..i).filter(|_| rng.gen_bool(0.25)).collect())
            .collect();
        let skills = (0..n)
            .map(|i| Skill {
                name: format!("s{i}"),
                kind: SkillKind::Primitive(Primitive {
                    pre: Precondition::Known(Condition::from_cube(Cube::from_literals(
                        n,
                        pres[i].iter().map(|&p| (p, true)),
                    ))),
                    effect: Effect::from_literals(n, [(i, true)]),
                    fail: 0.0,
                    belief: None,
                }),
            })
            .collect();
        let d = Domain {
            name: "random".into(),
            vars,
            skills,
            noise: 0.0,
            start: Bits::zeros(n),
            curriculum: vec![],
            goal: None,
        };
        let model = Sampling {
            known: KnownConditions { domain: &d },
        };
        let mut lib = SkillLibrary::from_domain(&d);
        for _episode in 0..10 {
            // A valid trajectory to a random goal: its ancestors in index
            // order, with random extra steps mixed in.
            let goal = rng.gen_range(0..n);
            let mut need = vec![false; n];
            need[goal] = true;
            for i in (0..n).rev() {
                if need[i] {
                    for &p in &pres[i] {
                        need[p] = true;
                    }
                }
            }
            let mut steps: Vec<SkillId> = Vec::new();
            let mut have = vec![false; n];
            for (i, needed) in need.iter().enumerate() {
                if !needed {
                    continue;
                }
                for j in 0..i {
                    if !have[j] && pres[j].iter().all(|&p| have[p]) && rng.gen_bool(0.2) {
                        steps.push(j);
                        have[j] = true;
                    }
                }
                steps.push(i);
                have[i] = true;
            }
            let g = Cube::from_literals(n, [(goal, true)]);
            lib.learn_trajectory(&d.start, &g, &steps, &model, &mut rng);
            for c in lib.learned() {
                refine(&mut lib, c, &d, &model, &mut rng);
            }
        }
        for c in lib.learned() {
            let skill = &lib.composites[c];
            let flat = lib.flatten(SkillRef::Composite(c)).len();
            assert!(
                flat <= skill.shortest_trajectory().unwrap().steps.len(),
                "seed {seed}"
            );
        }
        let opts = hpdc::export::ExportOptions {
            use_path: "random.hpd".into(),
            ..Default::default()
        };
        let text = hpdc::export::library_source(&d, &lib, Some(&model), &opts);
        let parsed = hpdc::syntax::parse(&text);
        assert!(
            parsed.errors.is_empty(),
            "seed {seed}: {:?}\n{text}",
            parsed.errors
        );
        let defined: std::collections::BTreeSet<String> = parsed
            .file
            .items
            .iter()
            .filter_map(|it| match &it.kind {
                hpdc::syntax::ast::ItemKind::Skill(s) => Some(s.name.name.clone()),
                _ => None,
            })
            .chain(d.skills.iter().map(|s| s.name.clone()))
            .collect();
        for it in &parsed.file.items {
            if let hpdc::syntax::ast::ItemKind::Skill(s) = &it.kind {
                for step in s.plan().unwrap_or(&[]) {
                    assert!(
                        defined.contains(&step.name),
                        "seed {seed}: {}\n{text}",
                        step.name
                    );
                }
            }
        }
    }
}

/// A state-blind oracle's composite conditions (`SkillFacts::with_state_blind`,
/// derived on sparse cubes, every step asked in the start state) are the
/// dense derivation's, asked step by step in the replayed states: the same
/// cubes, the same draws in the same order. Nested written composites
/// (crafting-expert), random start states, an oracle that draws a random
/// cube per question whatever the state (as omp-gmm's does).
#[test]
fn state_blind_composite_conditions_are_the_dense_derivation() {
    let path =
        std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/crafting-expert.hpd");
    let d = hpdc::lower::load(&path, &[]).expect("example loads").domain;
    let lib = SkillLibrary::from_domain(&d);
    let n = d.num_vars();
    assert!(lib.composites.len() >= 5);
    let draw = |rng: &mut Rng64| {
        let k = rng.gen_range(0..4);
        Cube::from_literals(n, (0..k).map(|_| (rng.gen_range(0..n), rng.gen_bool(0.5))))
    };
    let mut states = rng_for(7, 1);
    let mut compared = 0;
    for round in 0..40u64 {
        let mut s = d.start.clone();
        for v in 0..n {
            if states.gen_bool(0.3) {
                s.set(v, true);
            }
        }
        for c in 0..lib.composites.len() {
            let r = SkillRef::Composite(c);
            let (mut ra, mut rb) = (rng_for(round, 3), rng_for(round, 3));
            let mut dense = SkillFacts::new(&lib, &d);
            let mut blind = SkillFacts::new(&lib, &d).with_state_blind(true);
            let mut oa = |_: SkillId, _: &State| draw(&mut ra);
            let mut ob = |_: SkillId, _: &State| draw(&mut rb);
            let a = dense.sparse_condition(r, &s, &mut oa).map(|c| (*c).clone());
            let b = blind.sparse_condition(r, &s, &mut ob).map(|c| (*c).clone());
            assert_eq!(a, b, "composite {c}, round {round}");
            assert_eq!(ra.gen::<u64>(), rb.gen::<u64>(), "draws, composite {c}");
            compared += 1;
        }
    }
    assert!(compared >= 200);
}
