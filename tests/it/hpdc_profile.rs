//! The `hpdc` profile (#17): what it must do better than `paper` on the
//! same seeds, each row of README's "Profiles" table that can fail, and
//! the user-style domains it is measured on (tests/fixtures/domains/, each
//! with its optimum found by breadth-first search).

use crate::bin::runs;
use std::process::Command;

fn plan_lengths(rs: &[serde_json::Value]) -> Vec<u64> {
    rs.iter()
        .map(|r| r["plan_length"].as_u64().unwrap())
        .collect()
}

/// A fixture's optimum, from its `// optimum: N steps (BFS)` line.
fn optimum(file: &str) -> f64 {
    std::fs::read_to_string(file)
        .unwrap()
        .lines()
        .find_map(|l| l.strip_prefix("// optimum: "))
        .and_then(|l| l.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .expect("an optimum comment")
}

fn right(r: &serde_json::Value) -> usize {
    r["conditions"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["learned"] == c["true"])
        .count()
}

#[test]
fn known_conditions_plan_the_optimum_on_crafting_and_baking() {
    for (file, optimum) in [("examples/crafting.hpd", 13), ("examples/baking.hpd", 24)] {
        let hpdc = runs(&[file, "--profile", "hpdc", "--runs", "4"]);
        assert_eq!(plan_lengths(&hpdc), vec![optimum; 4], "{file}");
        // The paper's method on the same seeds does not, every time.
        let paper = runs(&[file, "--profile", "paper", "--runs", "4"]);
        assert!(
            plan_lengths(&paper).iter().any(|&l| l > optimum),
            "{file}: {:?}",
            plan_lengths(&paper)
        );
    }
}

#[test]
fn learned_conditions_are_right_where_the_paper_gets_half() {
    // baking: 30 of 30 conditions and the optimal plan in every run
    // (paper: 18.5 of 30, 29.6 steps over seeds 0-9).
    for r in runs(&[
        "examples/baking.hpd",
        "--profile",
        "hpdc",
        "--learn-conditions",
        "--runs",
        "2",
    ]) {
        assert_eq!(right(&r), 30, "{r}");
        assert_eq!(r["plan_length"], 24);
    }
    // drawer: every condition (paper: 3 of 6).
    for r in runs(&[
        "examples/drawer.hpd",
        "--profile",
        "hpdc",
        "--learn-conditions",
        "--runs",
        "2",
    ]) {
        assert_eq!(right(&r), 6, "{r}");
    }
    // crafting: at least 19 of 22 (paper: 5.3), near the optimum 13 (the
    // search planner: seed 0 plans 20, trying `make_necklace` four times
    // while the learner still believes it needs only `gold`; seed 1, 13).
    for r in runs(&[
        "examples/crafting.hpd",
        "--profile",
        "hpdc",
        "--learn-conditions",
        "--runs",
        "2",
    ]) {
        assert!(right(&r) >= 19, "{r}");
        assert!(r["plan_length"].as_u64().unwrap() <= 20, "{r}");
    }
}

#[test]
fn a_switch_the_profile_turns_on_can_be_turned_off() {
    let rs = runs(&[
        "examples/drawer.hpd",
        "--profile",
        "hpdc",
        "--tight-refinement=off",
    ]);
    assert_eq!(rs[0]["settings"]["tight-refinement"], "off");
    let rs = runs(&["examples/drawer.hpd", "--profile", "hpdc"]);
    assert_eq!(rs[0]["settings"]["tight-refinement"], "on");
    assert_eq!(rs[0]["settings"]["profile"], "hpdc");
}

/// Each user-style domain: its stated optimum is what breadth-first search
/// finds, and with known conditions both profiles reach its goal in most
/// runs within 3× the optimum (noise recovery makes plans long: README,
/// "Profiles", has the 10-seed means; neither profile is near 1.1× yet).
#[test]
fn user_style_domains_have_their_optimum_and_are_solved() {
    for name in ["lab", "workshop", "kitchen", "garden", "rover", "shed"] {
        let file = format!("tests/fixtures/domains/{name}.hpd");
        let bfs = Command::new("python3")
            .args(["tests/fixtures/domains/bfs.py", &file, "--verify"])
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .expect("python3 runs the BFS oracle");
        assert!(
            bfs.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&bfs.stdout)
        );
        let optimum = optimum(&file);
        for profile in ["hpdc", "paper"] {
            let rs = runs(&[&file, "--profile", profile, "--runs", "4"]);
            let reached = rs.iter().filter(|r| r["goal_reached"] == true).count();
            assert!(reached >= 3, "{name} {profile}: {reached} of 4");
            let mean = plan_lengths(&rs).iter().sum::<u64>() as f64 / 4.0;
            assert!(
                mean <= 3.0 * optimum,
                "{name} {profile}: {mean} steps, optimum {optimum}"
            );
        }
    }
}

/// Issue #17's row for the user-style domains, learning conditions with
/// the default profile on seeds 0-9: every goal reached, each domain's
/// mean plan within 1.3x its optimum, at least 90% of the conditions
/// right or not identifiable from the states seen over the seven, and
/// none settled but wrong (README, "Profiles" and "Session 14").
#[test]
fn user_style_domains_learn_conditions_to_the_issue_row() {
    let (mut ok, mut all, mut settled_wrong) = (0, 0, Vec::new());
    for name in [
        "darkroom", "garden", "kitchen", "lab", "rover", "shed", "workshop",
    ] {
        let file = format!("tests/fixtures/domains/{name}.hpd");
        let optimum = optimum(&file);
        let rs = runs(&[&file, "--learn-conditions", "--runs", "10"]);
        assert!(
            rs.iter().all(|r| r["goal_reached"] == true),
            "{name}: a goal not reached"
        );
        let mean = plan_lengths(&rs).iter().sum::<u64>() as f64 / 10.0;
        assert!(
            mean <= 1.3 * optimum,
            "{name}: {mean} steps, optimum {optimum}"
        );
        for r in &rs {
            for c in r["conditions"].as_array().unwrap() {
                all += 1;
                if c["class"] == "right" || c["class"] == "not_identifiable" {
                    ok += 1;
                }
                if c["class"] == "wrong" && c["settled"] == true {
                    settled_wrong.push(format!("{name} seed {}: {}", r["seed"], c["skill"]));
                }
            }
        }
    }
    assert!(
        settled_wrong.is_empty(),
        "settled but wrong: {settled_wrong:?}"
    );
    assert!(
        ok * 10 >= all * 9,
        "{ok} of {all} right or not identifiable: under 90%"
    );
}

/// Right or not identifiable from the states seen, per the learner's class.
fn right_or_not_identifiable(r: &serde_json::Value) -> usize {
    r["conditions"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["class"] == "right" || c["class"] == "not_identifiable")
        .count()
}

/// Issue #17's random100-any row, seeds 0-9: every goal reached in at
/// most 6 steps on average (the optimum is 3), and what a disjunction
/// leaves identifiable reported as such (README, "Profiles": 97.0 of 100
/// right or not identifiable).
#[test]
fn random100_any_learns_its_disjunctions_to_the_issue_row() {
    let rs = runs(&[
        "examples/random100-any.hpd",
        "--learn-conditions",
        "--runs",
        "10",
    ]);
    assert!(rs.iter().all(|r| r["goal_reached"] == true));
    let mean = plan_lengths(&rs).iter().sum::<u64>() as f64 / 10.0;
    assert!(mean <= 6.0, "{mean} steps");
    let ok: usize = rs.iter().map(right_or_not_identifiable).sum();
    assert!(ok >= 950, "{ok} of 1,000 right or not identifiable");
}

/// Issue #17's random100-all row (10/10, at most 43 steps, at least 95 of
/// 100 right) on its first two seeds: the ten take a minute in release,
/// too long for the debug suite; `scripts/compare-profiles.py` measures
/// all ten (README, "Profiles": 34.7 steps, 97.7 right).
#[test]
fn random100_all_learns_to_the_issue_row_on_its_first_seeds() {
    let rs = runs(&[
        "examples/random100-all.hpd",
        "--learn-conditions",
        "--runs",
        "2",
    ]);
    for r in &rs {
        assert_eq!(r["goal_reached"], true, "seed {}", r["seed"]);
        assert!(
            r["plan_length"].as_u64().unwrap() <= 43,
            "seed {}",
            r["seed"]
        );
        let ok = right_or_not_identifiable(r);
        assert!(ok >= 95, "seed {}: {ok} of 100", r["seed"]);
    }
}
