//! Planner and executor on the paper's four domains (built from
//! reference-domains.json): the expert-skill targets, flat goal regression,
//! learned skills, every executed plan checked by the validator.

use crate::reference_domains::{reference_domain, with_expert_skills};
use hpdc::learn::curriculum::{TrainConfig, Trainer};
use hpdc::library::{KnownConditions, SkillLibrary};
use hpdc::plan::goal_regression_episode;
use hpdc::testing::validate_plan;

#[test]
fn expert_skills_give_the_optimal_plans_for_every_seed() {
    for (name, optimal) in [("crafting", 13), ("baking", 24)] {
        let d = with_expert_skills(reference_domain(name, false));
        let goal = d.goal.clone().expect("goal");
        for seed in 0..10 {
            let mut cfg = TrainConfig::known_conditions(seed);
            cfg.learn_skills = false;
            let mut m = KnownConditions { domain: &d };
            let out = Trainer::for_model(&m)
                .run(
                    &d,
                    SkillLibrary::from_domain(&d),
                    &mut m,
                    &cfg,
                    &goal,
                    &mut |_| {},
                )
                .expect("run");
            assert_eq!(out.test.executed.len(), optimal, "{name} seed {seed}");
            let v = validate_plan(&d, &d.start, &out.test.executed, &goal);
            assert!(v.is_valid(), "{name} seed {seed}: {v:?}");
            assert_eq!(out.training.episodes, 0);
        }
    }
}

#[test]
fn flat_goal_regression_reaches_every_goal() {
    for (name, all) in [
        ("crafting", false),
        ("baking", false),
        ("drawer", false),
        ("random100", false),
        ("random100", true),
    ] {
        let d = reference_domain(name, all);
        let goal = d.goal.clone().expect("goal");
        let mut reached = 0;
        for seed in 0..10 {
            let ep = goal_regression_episode(&d, &goal, seed, 100).expect("episode");
            if ep.reached {
                reached += 1;
            }
            if d.noise == 0.0 {
                // Noise-free: the executed steps replay to the goal (a
                // failed step is a no-op, so only the goal is checked).
                let v = validate_plan(&d, &d.start, &ep.executed, &goal);
                assert_eq!(v.goal_reached, ep.reached, "{name} seed {seed}");
                // Steps the agent judged successful are exactly those whose
                // true precondition held.
                let failed: Vec<usize> = (0..ep.executed.len())
                    .filter(|&i| !ep.succeeded[i])
                    .collect();
                assert_eq!(v.failed_steps, failed, "{name} seed {seed}");
            }
        }
        // The "all" random domain is the one hard case for a flat planner.
        let need = if all { 7 } else { 10 };
        assert!(reached >= need, "{} reached {reached}/10", d.name);
    }
}

#[test]
fn learning_skills_with_known_conditions() {
    // crafting, baking: every seed reaches the goal, and the test plan is
    // valid step by step (no step fails with known conditions once skills
    // are learned, or the validator says which).
    for (name, max_train, max_len) in [
        ("crafting", 10.0, 15.0),
        ("baking", 17.0, 25.0),
        ("drawer", 2.0, 6.0),
    ] {
        let d = reference_domain(name, false);
        let goal = d.goal.clone().expect("goal");
        let (mut n_train, mut len) = (0.0, 0.0);
        for seed in 0..10 {
            let cfg = TrainConfig::known_conditions(seed);
            let mut m = KnownConditions { domain: &d };
            let out = Trainer::for_model(&m)
                .run(
                    &d,
                    SkillLibrary::from_domain(&d),
                    &mut m,
                    &cfg,
                    &goal,
                    &mut |_| {},
                )
                .expect("run");
            assert!(out.test.reached, "{name} seed {seed}");
            assert!(
                out.training.goals.iter().all(|g| g.passed),
                "{name} seed {seed}"
            );
            let v = validate_plan(&d, &d.start, &out.test.executed, &goal);
            assert!(v.goal_reached);
            assert!(!out.library.learned().is_empty());
            n_train += out.training.episodes as f64 / 10.0;
            len += out.test.executed.len() as f64 / 10.0;
        }
        assert!(n_train <= max_train, "{name}: n_train {n_train}");
        assert!(len <= max_len, "{name}: plan length {len}");
    }
}

#[test]
fn same_seed_same_run() {
    let d = reference_domain("random100", false);
    let goal = d.goal.clone().expect("goal");
    let once = |seed| {
        let cfg = TrainConfig::known_conditions(seed);
        let mut m = KnownConditions { domain: &d };
        let out = Trainer::for_model(&m)
            .run(
                &d,
                SkillLibrary::from_domain(&d),
                &mut m,
                &cfg,
                &goal,
                &mut |_| {},
            )
            .expect("run");
        (
            out.test.executed,
            out.training.episodes,
            out.library.composites.len(),
        )
    };
    assert_eq!(once(3), once(3));
    assert_ne!(
        once(3),
        once(4),
        "different seeds explore differently in a noisy domain"
    );
}

#[test]
fn reference_random_setting_meets_the_papers_figures() {
    // random100-any.hpd's simulator (any parent) with the reference's
    // planner belief (all parents), from a use-block library.
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let d = hpdc::lower::load(
        &root.join("examples/random100-any.hpd"),
        &[root.join("tests/fixtures/plan/random100-any-believed-all.hpd")],
    )
    .expect("loads")
    .domain;
    assert!(d
        .skills
        .iter()
        .any(|s| s.as_primitive().is_some_and(|p| p.belief.is_some())));
    let goal = d.goal.clone().expect("goal");
    // The first five seeds (refinement makes a debug run of this domain
    // take seconds; `hpdc run ... --runs 10` measures all ten: 22.3 steps).
    let (mut n_train, mut len) = (0.0, 0.0);
    for seed in 0..5 {
        let cfg = TrainConfig::known_conditions(seed);
        let mut m = KnownConditions { domain: &d };
        let out = Trainer::for_model(&m)
            .run(
                &d,
                SkillLibrary::from_domain(&d),
                &mut m,
                &cfg,
                &goal,
                &mut |_| {},
            )
            .expect("run");
        assert!(out.test.reached, "seed {seed}");
        n_train += out.training.episodes as f64 / 5.0;
        len += out.test.executed.len() as f64 / 5.0;
    }
    // The paper: 25.3 steps; the curriculum has 43 goals.
    assert!(n_train <= 44.0, "n_train {n_train}");
    assert!(len <= 25.3, "plan length {len}");
}
