//! `--advance` (issue #17, "Beyond the paper's episode floor"): what
//! `settled` promises against the paper's `successes` on the same seeds.
//! Every figure is seeded, so exact; README's "Learned conditions …
//! `--advance`" table has the means over seeds 0-9.

use crate::bin::runs;

fn episodes(rs: &[serde_json::Value]) -> Vec<u64> {
    rs.iter()
        .map(|r| r["train_episodes"].as_u64().unwrap())
        .collect()
}

/// Conditions the report classes `wrong` while calling them settled: a
/// belief held as fact that the truth contradicts.
fn settled_but_wrong(r: &serde_json::Value) -> Vec<String> {
    r["conditions"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["class"] == "wrong" && c["settled"] == true)
        .map(|c| c["skill"].as_str().unwrap().to_string())
        .collect()
}

#[test]
fn settled_lifts_the_floor_of_five_successes_per_goal_on_crafting() {
    let args = |advance: &'static str| {
        [
            "examples/crafting.hpd",
            "--learn-conditions",
            "--runs",
            "10",
            "--advance",
            advance,
        ]
    };
    // The paper's rule: 8 curriculum goals, 5 successes each, on every seed.
    let paper = runs(&args("successes"));
    assert_eq!(episodes(&paper), vec![40; 10]);
    let settled = runs(&args("settled"));
    let eps = episodes(&settled);
    // Under 30 on every seed (issue #17's target; 18 to 27 when measured,
    // mean 22.0; judged on every state a step ran in, the same goals took
    // 29.5, up to 36, because a state where a relied skill had already
    // failed kept it unsettled with nothing left to ask).
    assert!(eps.iter().all(|&e| e < 30), "{eps:?}");
    for r in &settled {
        assert_eq!(r["goal_reached"], true, "{r}");
        // Every condition right, not identifiable from the states seen, or
        // shown as uncertain: none wrong.
        assert_eq!(r["condition_classes"]["wrong"], 0, "{r}");
        assert_eq!(settled_but_wrong(r), Vec::<String>::new(), "{r}");
    }
    // Test plans within issue #17's 13.5 steps on the mean (optimum 13;
    // one seed of ten takes 18 when measured).
    let plans: u64 = settled
        .iter()
        .map(|r| r["plan_length"].as_u64().unwrap())
        .sum();
    assert!(plans <= 135, "{plans}");
}

#[test]
fn settled_advances_on_the_first_success_when_nothing_is_left_to_ask() {
    // drawer: every condition settled on the goal's own states after its
    // first success on most seeds (paper rule: 10 episodes on every seed).
    let rs = runs(&[
        "examples/drawer.hpd",
        "--learn-conditions",
        "--runs",
        "10",
        "--advance",
        "settled",
    ]);
    let eps = episodes(&rs);
    assert!(eps.iter().all(|&e| e <= 5), "{eps:?}");
    for r in &rs {
        assert_eq!(r["goal_reached"], true, "{r}");
        assert_eq!(settled_but_wrong(r), Vec::<String>::new(), "{r}");
    }
}

#[test]
fn the_default_trains_crafting_in_under_30_episodes_with_every_used_condition_right() {
    // Issue #17's row: `confirmed` (the default) passes a goal once its
    // success relied on settled conditions and changed no learned plan, so
    // it keeps `settled`'s episode count (22.0 on seeds 0-9 when measured)
    // without its untested plans (settled: one seed of ten takes 18 steps).
    let rs = runs(&[
        "examples/crafting.hpd",
        "--learn-conditions",
        "--runs",
        "10",
    ]);
    let eps = episodes(&rs);
    assert!(eps.iter().all(|&e| e < 30), "{eps:?}");
    for r in &rs {
        assert_eq!(r["goal_reached"], true, "{r}");
        assert_eq!(r["plan_length"], 13, "{r}");
        assert_eq!(settled_but_wrong(r), Vec::<String>::new(), "{r}");
        // Every skill the test plan executes has its condition right or not
        // identifiable from the states seen (the uncertain ones, if any, are
        // skills the plan does not use).
        let used: Vec<&str> = r["test_plan"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s.as_str().unwrap())
            .collect();
        for c in r["conditions"].as_array().unwrap() {
            if used.contains(&c["skill"].as_str().unwrap()) {
                assert!(
                    c["class"] == "right" || c["class"] == "not_identifiable",
                    "{c}"
                );
            }
        }
    }
}

/// `--questions` (here one per 16 training episodes; the `hpdc` default is
/// one per 3): the
/// curriculum runs as without them (same seed, same steps), then the
/// question episodes, then the last goal again until confirmed; all are
/// training episodes, and the JSON and the report say how many asked.
#[test]
fn questions_come_after_the_curriculum_and_count_as_training_episodes() {
    let args = |q: &'static str| {
        [
            "tests/fixtures/domains/lab.hpd",
            "--learn-conditions",
            "--runs",
            "5",
            "--questions",
            q,
        ]
    };
    let without = runs(&args("0"));
    let with = runs(&args("16"));
    for (a, b) in without.iter().zip(&with) {
        assert!(a.get("question_episodes").is_none(), "{a}");
        let asked = b["question_episodes"].as_u64().expect("questions asked");
        // At most ceil(curriculum episodes / 16): lab trains 19-38
        // (crafting's outcomes, exact, often leave nothing to ask).
        assert!((1..=3).contains(&asked), "{b}");
        assert!(
            b["train_episodes"].as_u64().unwrap() > a["train_episodes"].as_u64().unwrap() + asked,
            "the last goal trains again after the questions: {a} {b}"
        );
    }
    let (code, out, err) = crate::bin::hpdc(&[
        "run",
        "tests/fixtures/domains/lab.hpd",
        "--learn-conditions",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("of them questions)"), "{out}");
}
