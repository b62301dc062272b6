//! The normal form of a refined plan (`--normal-form`,
//! `learn::refine::normal`) on hand-built trajectories.
//!
//! Fixture-driven: every `tests/fixtures/normal-form/*.txt` is a script
//! (format in `tests/support/mini.rs`) run as `tests/it/refine.rs` runs
//! one, with tight refinement as the `hpdc` profile has it, once without
//! the normal form and once with it; the snapshot shows both, and the
//! test asserts the normal form never lengthens a plan. The named tests
//! pin what it is for: trajectories that did the same thing in another
//! order learn the same plan, and an idle step is dropped.

use super::refine::mini::{self, Command};
use hpdc::ir::Domain;
use hpdc::learn::refine::normal::normal_form;
use hpdc::learn::refine::{refine, RefineCache};
use hpdc::library::facts::SkillFacts;
use hpdc::library::{ConditionModel, KnownConditions, SkillLibrary, SkillRef};
use hpdc::sim::rng_for;
use std::fmt::Write;

/// Run `text` (every learned copy refined after each command); the
/// report of every learned copy's plan after the last, and the library.
fn run(text: &str, normal_form: bool) -> (String, SkillLibrary, Domain) {
    let script = mini::parse(text);
    let d = script.domain.clone();
    let model = KnownConditions { domain: &d };
    let mut rng = rng_for(0, 2);
    let mut lib = SkillLibrary::from_domain(&d);
    lib.tight_refinement = true;
    lib.normal_form = normal_form;
    for (_, cmd) in &script.commands {
        if let Command::Learn { goal, steps } = cmd {
            let names: Vec<&str> = steps.iter().map(String::as_str).collect();
            lib.learn_trajectory(
                &d.start,
                &mini::cube(&d, goal),
                &mini::steps(&d, &names),
                &model,
                &mut rng,
            );
        }
        for c in lib.learned() {
            refine(
                &mut lib,
                c,
                &d,
                &model,
                &mut rng,
                &mut RefineCache::default(),
            );
        }
    }
    let mut out = String::new();
    for c in lib.learned() {
        let plan = lib.composites[c].plan().to_vec();
        let flat: usize = plan.iter().map(|&r| lib.flatten(r).len()).sum();
        writeln!(
            out,
            "  {} #{c} ({flat} steps): {}",
            lib.display_name(&d, SkillRef::Composite(c)),
            mini::names(&d, &lib, &plan)
        )
        .unwrap();
    }
    (out, lib, d)
}

/// Flattened lengths of the learned copies, in order.
fn lengths(lib: &SkillLibrary) -> Vec<usize> {
    lib.learned()
        .into_iter()
        .map(|c| {
            lib.composites[c]
                .plan()
                .iter()
                .map(|&r| lib.flatten(r).len())
                .sum()
        })
        .collect()
}

#[test]
fn fixtures() {
    insta::glob!("../fixtures/normal-form", "*.txt", |path| {
        let text = std::fs::read_to_string(path).unwrap();
        let (off, off_lib, _) = run(&text, false);
        let (on, on_lib, _) = run(&text, true);
        let (a, b) = (lengths(&off_lib), lengths(&on_lib));
        assert_eq!(a.len(), b.len(), "{off}\n{on}");
        for (x, y) in a.iter().zip(&b) {
            assert!(y <= x, "the normal form lengthened a plan:\n{off}\n{on}");
        }
        insta::assert_snapshot!(format!("without:\n{off}with --normal-form:\n{on}"));
    });
}

/// The plan of the learned copy indexed under `var`.
fn plan_for(text: &str, normal_form: bool, var: &str) -> String {
    let (_, lib, d) = run(text, normal_form);
    let v = d.var_id(var).unwrap();
    let c = lib
        .skills_under((v, true))
        .iter()
        .find_map(|r| match r {
            SkillRef::Composite(c) => Some(*c),
            SkillRef::Primitive(_) => None,
        })
        .unwrap_or_else(|| panic!("no learned skill for {var}"));
    mini::names(&d, &lib, lib.composites[c].plan())
}

const BOW: &str = "
skill get_wood: none -> wood
skill get_string: none -> string
skill get_bundle: none -> wood, string
skill make_bow: wood & string -> bow
";

#[test]
fn trajectories_in_another_order_learn_the_same_plan() {
    let one = format!("{BOW}learn bow: get_wood, get_string, make_bow\n");
    let two = format!("{BOW}learn bow: get_string, get_wood, make_bow\n");
    // Without it, each keeps its trajectory's order.
    assert_ne!(plan_for(&one, false, "bow"), plan_for(&two, false, "bow"));
    assert_eq!(
        plan_for(&one, true, "bow"),
        "get_string, get_wood, make_bow"
    );
    assert_eq!(
        plan_for(&two, true, "bow"),
        "get_string, get_wood, make_bow"
    );
}

/// Refinement's graph already leaves out a step no later one needs (each
/// literal's last carrier is the parent), so an idle step reaches the
/// normal form from a plan that names it directly: `get_wood` before a
/// step that fetches `wood` too.
#[test]
fn an_idle_step_is_dropped() {
    let script = mini::parse(BOW);
    let d = &script.domain;
    let lib = SkillLibrary::from_domain(d);
    let model = KnownConditions { domain: d };
    let mut rng = rng_for(0, 2);
    let mut oracle = |k, s: &hpdc::ir::State| model.condition(k, s, &mut rng);
    let bow = mini::cube(d, "bow");
    let normal = |names: &[&str], oracle: &mut dyn FnMut(_, &_) -> _| {
        let plan: Vec<SkillRef> = mini::steps(d, names)
            .into_iter()
            .map(SkillRef::Primitive)
            .collect();
        let mut facts = SkillFacts::new(&lib, d);
        let out = normal_form(plan, &bow, &d.start, d, &mut facts, &mut { oracle }).unwrap();
        mini::names(d, &lib, &out)
    };
    assert_eq!(
        normal(&["get_wood", "get_bundle", "make_bow"], &mut oracle),
        "get_bundle, make_bow"
    );
    // Both fetches are needed where nothing else fetches: nothing drops,
    // and the two come in name order.
    assert_eq!(
        normal(&["get_wood", "get_string", "make_bow"], &mut oracle),
        "get_string, get_wood, make_bow"
    );
    // A plan that does not run from the start state is left as it is.
    assert_eq!(
        normal(&["get_wood", "make_bow"], &mut oracle),
        "get_wood, make_bow"
    );
}

/// A step whose removal would make the skill's condition stronger stays:
/// without `get_wood`, the skill would need `wood`.
#[test]
fn a_step_the_condition_needs_stays() {
    let text = format!("{BOW}learn bow: get_wood, get_string, make_bow\n");
    let plan = plan_for(&text, true, "bow");
    assert!(
        plan.contains("get_wood") && plan.contains("get_string"),
        "{plan}"
    );
}
