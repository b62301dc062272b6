//! The comparison methods on the paper's small domains, built from the
//! reference's JSON facts (tests/fixtures/bench/reference-domains.json) so
//! that these tests do not depend on the `.hpd` front end.

use hpdc::baselines::{by_name, Config, MethodError, MethodResult, NAMES};
use hpdc::compare::reference;
use hpdc::ir::{Cube, Domain};

fn domain(name: &str) -> Domain {
    let json = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/bench/reference-domains.json"
    ))
    .expect("fixture");
    reference::domain(&json, name).expect("reference domain")
}

fn run(method: &str, d: &Domain, seed: u64) -> MethodResult {
    run_with(method, d, seed, &Config::paper())
}

fn run_with(method: &str, d: &Domain, seed: u64, c: &Config) -> MethodResult {
    by_name(method, c)
        .expect("known method")
        .run(d, seed)
        .unwrap_or_else(|e| panic!("{method} on {}: {e}", d.name))
}

/// The result without its timings, which are the only thing allowed to
/// differ between two runs with the same seed.
fn untimed(r: &MethodResult) -> (bool, Option<f64>, f64) {
    (r.goal_reached, r.n_train, r.plan_length)
}

const BASELINES: &[&str] = &[
    "mcts-100",
    "rrt-1000",
    "q-learning",
    "dqn",
    "goal-regression",
];

#[test]
fn every_baseline_solves_drawer_and_crafting() {
    for name in ["drawer", "crafting"] {
        let d = domain(name);
        for &m in BASELINES {
            let r = run(m, &d, 0);
            assert!(
                r.goal_reached,
                "{m} did not reach the goal on {name}: {r:?}"
            );
            assert!(r.plan_length >= 1.0 && r.plan_length <= 100.0, "{m}: {r:?}");
            // No method can beat the optimal plan: drawer needs 6 steps,
            // crafting 13 (the paper, Sec. V).
            let optimal = if name == "drawer" { 6.0 } else { 13.0 };
            assert!(
                r.plan_length >= optimal,
                "{m} on {name}: shorter than optimal: {r:?}"
            );
            assert!(
                r.episode_time_s >= r.plan_time_s || r.n_train.is_some(),
                "{m}: {r:?}"
            );
        }
    }
}

#[test]
fn rrt_10000_and_mcts_1000_solve_drawer() {
    let d = domain("drawer");
    for m in ["rrt-10000", "mcts-1000"] {
        assert!(run(m, &d, 1).goal_reached, "{m}");
    }
}

#[test]
fn same_seed_same_result_and_seeds_differ() {
    let quick = Config::quick();
    for (m, name) in [
        ("mcts-100", "crafting"),
        ("rrt-1000", "crafting"),
        ("q-learning", "drawer"),
        ("dqn", "drawer"),
    ] {
        let d = domain(name);
        let a = run_with(m, &d, 3, &quick);
        let b = run_with(m, &d, 3, &quick);
        assert_eq!(untimed(&a), untimed(&b), "{m} is not deterministic");
        // Randomised methods give different episodes for different seeds
        // (over a few seeds, at least one pair differs).
        let results: Vec<_> = (0..4)
            .map(|s| untimed(&run_with(m, &d, s, &quick)))
            .collect();
        assert!(results.windows(2).any(|w| w[0] != w[1]), "{m}: {results:?}");
    }
}

#[test]
fn learners_stop_by_the_rule_and_within_budget() {
    let d = domain("drawer");
    let mut c = Config::paper();
    c.train_episodes = 500;
    for m in ["q-learning", "dqn"] {
        let r = by_name(m, &c).unwrap().run(&d, 0).unwrap();
        let n = r.n_train.expect("learners report n_train");
        // The rule needs 19 successes in the last 20 episodes.
        assert!((19.0..=500.0).contains(&n), "{m}: {r:?}");
    }
    // With a budget too small to converge, n_train is the whole budget.
    c.train_episodes = 5;
    let r = by_name("q-learning", &c)
        .unwrap()
        .run(&domain("crafting"), 0)
        .unwrap();
    assert_eq!(r.n_train, Some(5.0));
}

#[test]
fn a_goal_that_already_holds_takes_no_step() {
    let mut d = domain("drawer");
    d.goal = Some(Cube::empty(d.num_vars()));
    for &m in BASELINES {
        let r = run(m, &d, 0);
        assert!(r.goal_reached, "{m}");
        if r.n_train.is_none() {
            assert_eq!(r.plan_length, 0.0, "{m}");
        }
    }
}

#[test]
fn a_domain_without_goal_is_an_error_not_a_panic() {
    let mut d = domain("drawer");
    d.goal = None;
    for &m in NAMES {
        let e = by_name(m, &Config::quick())
            .unwrap()
            .run(&d, 0)
            .unwrap_err();
        assert_eq!(e, MethodError::NoGoal, "{m}");
    }
}

#[test]
fn hierarchical_learn_skills_solves_crafting_optimally_or_close() {
    let d = domain("crafting");
    let r = run("hierarchical-learn-skills", &d, 0);
    assert!(r.goal_reached);
    assert!(r.n_train.is_some_and(|n| n >= d.curriculum.len() as f64));
    assert!((13.0..=20.0).contains(&r.plan_length), "{r:?}");
}

#[test]
fn unreachable_goal_fails_within_the_step_limit() {
    // A goal no skill can achieve: clearing a variable nothing clears.
    let mut d = domain("drawer");
    let n = d.num_vars();
    d.goal = Some(Cube::from_literals(n, [(0, true), (1, false)]));
    d.start.set(1, true);
    for &m in &["mcts-100", "rrt-1000", "goal-regression"] {
        let r = run_with(m, &d, 0, &Config::quick());
        assert!(!r.goal_reached, "{m}");
        assert_eq!(r.plan_length, 100.0, "{m}");
    }
}

/// The shipped examples describe the same domains as the reference's facts
/// (so the bench's numbers are about the paper's domains).
#[test]
fn shipped_examples_match_the_reference_domains() {
    let norm = |mut d: Domain| {
        for s in &mut d.skills {
            if let hpdc::ir::SkillKind::Primitive(p) = &mut s.kind {
                if let hpdc::ir::Precondition::Known(c) = &mut p.pre {
                    c.cubes.sort();
                }
            }
        }
        d.name = String::new();
        d
    };
    for (file, name, all) in [
        ("crafting.hpd", "crafting", false),
        ("baking.hpd", "baking", false),
        ("random100-any.hpd", "random100", false),
        ("random100-all.hpd", "random100", true),
    ] {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("examples")
            .join(file);
        let shipped = hpdc::lower::load(&path, &[])
            .map_err(|_| format!("{file} does not load"))
            .unwrap()
            .domain;
        let mut reference = domain(name);
        if all {
            reference = hpdc::compare::as_conjunctive(reference);
        }
        let (a, b) = (norm(shipped), norm(reference));
        assert_eq!(a.vars, b.vars, "{file}");
        assert_eq!(a.skills, b.skills, "{file}");
        assert_eq!(a.curriculum, b.curriculum, "{file}");
        assert_eq!(a.goal, b.goal, "{file}");
        assert_eq!(a.noise, b.noise, "{file}");
    }
}
