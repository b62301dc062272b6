//! The training step limit that follows the goal (issue #21, the default
//! profile's `--train-steps`): a curriculum goal whose plan needs more than
//! 100 steps is trained within the default's limit, while a fixed limit of
//! 100 (`--train-steps 100`, the paper's profile) fails every episode of it
//! at the limit.

use crate::bin::{output, runs, text};
use hpdc::learn::curriculum::{TrainConfig, DEFAULT_TRAIN_STEPS_CAP, FOLLOW_FACTOR};

/// A chain of 160 variables: curriculum goals needing 31, 61, 91, 121 and
/// 151 steps from the start, test goal 160.
const CHAIN: &str = "tests/fixtures/steps/chain160.hpd";

/// `hpdc run ARGS --json`, reached or not (exit 0 or 3: design/cli.md).
fn run_any(args: &[&str]) -> serde_json::Value {
    let mut all = vec!["run"];
    all.extend_from_slice(args);
    all.push("--json");
    let o = output(&all);
    let code = o.status.code();
    assert!(
        matches!(code, Some(0 | 3)),
        "{args:?}: {code:?} {}",
        text(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).expect("json")
}

fn strings(v: &serde_json::Value) -> Vec<String> {
    v.as_array()
        .expect("an array")
        .iter()
        .map(|g| g.as_str().expect("a goal").to_string())
        .collect()
}

#[test]
fn the_default_trains_goals_deeper_than_100_steps_and_a_fixed_100_does_not() {
    // The test episode's limit is raised in every run so that only training
    // differs (its default, 100, is the contract's: design/cli.md).
    let follow = &runs(&[CHAIN, "--seed", "3", "--max-steps", "200"])[0];
    assert_eq!(follow["settings"]["train-steps"], "follow 100..10000");
    assert_eq!(strings(&follow["unlearned_goals"]), Vec::<String>::new());
    // One successful episode per goal: 91 steps → a limit of 182 for the
    // goal needing 121, then 242 for the one needing 151.
    assert_eq!(follow["train_episodes"], 5);
    assert_eq!(follow["goal_reached"], true);
    assert_eq!(follow["plan_length"], 160);

    let fixed = &runs(&[
        CHAIN,
        "--seed",
        "3",
        "--max-steps",
        "200",
        "--train-steps",
        "100",
    ])[0];
    assert_eq!(fixed["settings"]["train-steps"], "100");
    assert_eq!(
        strings(&fixed["unlearned_goals"]),
        ["c120", "c150"],
        "both deep goals fail at the limit"
    );
    // 3 goals passed at the first episode, 2 × 20 episodes spent.
    assert_eq!(fixed["train_episodes"], 43);
}

#[test]
fn the_papers_profile_keeps_its_fixed_limit() {
    // Its planner (Algorithm 1, depth 3) plans none of these goals from
    // primitives alone, so only the setting is compared; its outputs are
    // checked byte for byte by the identity runs.
    let r = run_any(&[CHAIN, "--profile", "paper"]);
    assert_eq!(r["settings"]["train-steps"], "100");
    let r = run_any(&[CHAIN, "--profile", "reference"]);
    assert_eq!(r["settings"]["train-steps"], "100");
}

#[test]
fn a_given_train_steps_fixes_the_limit_whatever_the_goal() {
    // 200 fixes it at 200: the goal needing 121 trains, and the test goal's
    // 160-step plan is still planned (the curriculum's skills, not the
    // limit's, shorten nothing here: each step is one primitive).
    let r = &runs(&[CHAIN, "--max-steps", "200", "--train-steps", "200"])[0];
    assert_eq!(r["settings"]["train-steps"], "200");
    assert_eq!(strings(&r["unlearned_goals"]), Vec::<String>::new());
    let r = &runs(&[CHAIN, "--max-steps", "200", "--train-steps", "120"])[0];
    assert_eq!(r["settings"]["train-steps"], "120");
    assert_eq!(strings(&r["unlearned_goals"]), ["c120", "c150"]);
}

#[test]
fn the_limit_is_twice_the_longest_success_between_floor_and_cap() {
    let fixed = TrainConfig::known_conditions(0);
    for longest in [0, 10, 99, 400, 1_000_000] {
        assert_eq!(fixed.train_limit(longest), fixed.train_steps, "fixed");
    }
    let follow = TrainConfig {
        train_steps: 100,
        train_steps_cap: Some(DEFAULT_TRAIN_STEPS_CAP),
        ..TrainConfig::known_conditions(0)
    };
    assert_eq!(FOLLOW_FACTOR, 2);
    assert_eq!(follow.train_limit(0), 100, "the floor before any success");
    assert_eq!(follow.train_limit(50), 100);
    assert_eq!(follow.train_limit(51), 102);
    assert_eq!(follow.train_limit(175), 350);
    assert_eq!(follow.train_limit(4_999), 9_998);
    assert_eq!(
        follow.train_limit(5_001),
        DEFAULT_TRAIN_STEPS_CAP,
        "the cap"
    );
    assert_eq!(follow.train_limit(usize::MAX), DEFAULT_TRAIN_STEPS_CAP);
    // A floor above the cap wins: the user's floor is never lowered.
    let high = TrainConfig {
        train_steps: 20_000,
        ..follow.clone()
    };
    assert_eq!(high.train_limit(7), 20_000);
}
