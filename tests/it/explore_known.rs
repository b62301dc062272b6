//! `--explore active` with known conditions (issue #21, ninth session): the
//! random skill after a failed step or plan is drawn among the skills the
//! agent believes can run, while every profile keeps the reference's draw.
//! On `tests/fixtures/explore/known.hpd` Algorithm 1 (rec-max 1) cannot
//! plan from the start, so the random skill decides what happens.

use crate::bin::{hpdc, root, runs};
use hpdc::ir::{Cube, Domain};
use hpdc::library::{KnownConditions, SkillLibrary, SkillRef};
use hpdc::plan::{choice, run_episode, Agent, EpisodeResult, PlanEvent};
use hpdc::sim::{rng_for, stream, Simulator};

const FILE: &str = "tests/fixtures/explore/known.hpd";

fn load() -> Domain {
    hpdc::lower::load(&root().join(FILE), &[])
        .expect("the fixture loads")
        .domain
}

fn goal(d: &Domain) -> Cube {
    let e = d.vars.iter().position(|v| v == "e").expect("e");
    Cube::from_literals(d.num_vars(), [(e, true)])
}

/// One episode of at most 100 steps from the start, seed `seed`, the
/// agent's random skill drawn as `explore_active` says; with its events.
fn episode(d: &Domain, explore_active: bool, seed: u64) -> (EpisodeResult, Vec<PlanEvent>) {
    let lib = SkillLibrary::from_domain(d);
    let mut model = KnownConditions { domain: d };
    let mut agent = Agent::new(1);
    agent.explore_active = explore_active;
    agent.record = Some(Vec::new());
    let mut env = Simulator::new(d, seed);
    let mut rng = rng_for(seed, stream::AGENT);
    let ep = run_episode(
        &mut env,
        &lib,
        &mut model,
        &mut agent,
        &goal(d),
        100,
        &mut rng,
    )
    .expect("episode");
    (ep, agent.record.take().unwrap_or_default())
}

fn names<'d>(d: &'d Domain, ids: &[usize]) -> Vec<&'d str> {
    ids.iter().map(|&k| d.skills[k].name.as_str()).collect()
}

#[test]
fn the_applicable_draw_never_takes_a_step_known_to_fail() {
    let d = load();
    for seed in 0..5 {
        let (ep, events) = episode(&d, true, seed);
        assert!(ep.reached, "seed {seed}");
        // The only skill that can run and is not done yet, each time.
        assert_eq!(
            names(&d, &ep.executed),
            ["make_a", "make_b", "make_c", "make_d", "make_e"],
            "seed {seed}"
        );
        assert!(ep.succeeded.iter().all(|&ok| ok), "seed {seed}");
        let failed_plans = events
            .iter()
            .filter(|e| matches!(e, PlanEvent::Failed { .. }))
            .count();
        assert_eq!(failed_plans, 3, "seed {seed}: {events:?}");
        // The drawn steps are explorations: marked, and kept by skill
        // learning only because the plan's later steps needed them.
        assert_eq!(ep.probes, [true, true, true, false, false], "seed {seed}");
    }
}

#[test]
fn without_it_the_agent_takes_the_references_random_skill() {
    let d = load();
    let lib = SkillLibrary::from_domain(&d);
    let mut any_failed = false;
    for seed in 0..5 {
        let (ep, events) = episode(&d, false, seed);
        // Planning from the start draws nothing (distances of known
        // conditions do not), so the first random skill is the reference's
        // first draw from the agent's generator.
        let first = events.iter().find_map(|e| match e {
            PlanEvent::Failed { random, .. } => Some(*random),
            _ => None,
        });
        let reference = choice::random_skill(&lib, &mut rng_for(seed, stream::AGENT));
        assert_eq!(first, reference, "seed {seed}");
        any_failed |= ep.succeeded.contains(&false);
        assert!(ep.probes.iter().all(|&p| !p), "seed {seed}");
    }
    // Eight decoys of thirteen keys: the reference's draw takes some.
    assert!(
        any_failed,
        "the reference's draw takes decoys known to fail"
    );
    // And an explicit applicable draw takes none of them.
    let mut rng = rng_for(7, stream::AGENT);
    let start = d.start.clone();
    for _ in 0..50 {
        let r = choice::applicable_random_skill(&lib, &start, &mut rng, |r, _| match r {
            SkillRef::Primitive(k) => d.skills[k].name == "make_a",
            SkillRef::Composite(_) => false,
        });
        assert_eq!(r, Some(SkillRef::Primitive(0)));
    }
}

/// A run's JSON without its timings.
fn untimed(mut v: serde_json::Value) -> serde_json::Value {
    if let Some(o) = v.as_object_mut() {
        o.retain(|k, _| !k.ends_with("_time_s"));
    }
    v
}

#[test]
fn no_profile_changes_the_draw_and_the_flag_is_a_setting() {
    let file = root().join(FILE);
    let file = file.to_str().expect("utf-8 path");
    let run = |seed: &'static str, extra: &[&'static str]| {
        let mut a = vec![file, "--rec-max", "1", "--planner", "regression"];
        a.extend_from_slice(&["--seed", seed]);
        a.extend_from_slice(extra);
        let mut one = runs(&a);
        assert_eq!(one.len(), 1);
        untimed(one.remove(0))
    };
    for seed in ["0", "1", "2"] {
        let plain = run(seed, &[]);
        assert_eq!(plain, run(seed, &["--explore", "random"]), "seed {seed}");
        let settings = plain["settings"].as_object().expect("settings");
        assert!(!settings.contains_key("explore"), "{plain}");
        for profile in ["hpdc", "paper"] {
            let active = run(seed, &["--explore", "active", "--profile", profile]);
            assert_eq!(active["settings"]["explore"], "active", "{active}");
            assert_eq!(active["goal_reached"], true, "{active}");
        }
    }
    // Learning conditions, `--explore` stays the version-space learner's.
    let (code, _, err) = hpdc(&[
        "run",
        file,
        "--learn-conditions",
        "--profile",
        "paper",
        "--explore",
        "active",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("version-space"), "{err}");
}
