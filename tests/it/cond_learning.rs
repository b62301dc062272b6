//! Learning conditions with the `hpdc` profile (#17, "Conditions that are
//! right, or honestly uncertain"): per domain of issue #17's learning
//! rows, the exact figures seeded runs reach — goals reached, plan length,
//! training episodes, and how many learned conditions are right, not
//! identifiable from the states seen, uncertain and wrong (`condition_classes`
//! of `hpdc run --json`). The table is data: tests/fixtures/cond/learning.txt,
//! one line per domain and option set. A change that moves a figure must
//! change the table (the failure prints the line to paste).

/// One row: `domain | flags | runs | reached | plan sum | episodes sum |
/// right | not identifiable | uncertain | wrong | right after training |
/// steps to right` (sums over the runs; the last two from
/// `conditions_right_by_step`: how many primitives' conditions were right
/// at the end of training, and the sum of the training steps after which
/// each was right and stayed right).
fn measure(domain: &str, flags: &str, runs: usize) -> String {
    let mut cmd = crate::bin::command();
    cmd.args([
        "run",
        domain,
        "--profile",
        "hpdc",
        "--learn-conditions",
        "--json",
    ])
    .args(["--runs", &runs.to_string()])
    .args(flags.split_whitespace())
    .current_dir(env!("CARGO_MANIFEST_DIR"));
    let o = cmd.output().expect("run hpdc");
    assert!(
        o.status.success(),
        "{domain} {flags}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    // `--runs 1` prints the run itself.
    let rs = v["runs"]
        .as_array()
        .cloned()
        .unwrap_or_else(|| vec![v.clone()]);
    let sum = |f: &dyn Fn(&serde_json::Value) -> u64| rs.iter().map(f).sum::<u64>();
    let class = |name: &'static str| {
        sum(&|r| {
            r["condition_classes"][name]
                .as_u64()
                .unwrap_or_else(|| panic!("{domain}: no condition_classes in {r}"))
        })
    };
    let by_step: Vec<Option<u64>> = rs
        .iter()
        .flat_map(|r| {
            r["conditions_right_by_step"]
                .as_array()
                .unwrap_or_else(|| panic!("{domain}: no conditions_right_by_step in {r}"))
                .iter()
                .map(|row| row["step"].as_u64())
                .collect::<Vec<_>>()
        })
        .collect();
    format!(
        "{domain} | {flags} | {runs} | {} | {} | {} | {} | {} | {} | {} | {} | {}",
        sum(&|r| u64::from(r["goal_reached"].as_bool().unwrap())),
        sum(&|r| r["plan_length"].as_u64().unwrap()),
        sum(&|r| r["train_episodes"].as_u64().unwrap()),
        class("right"),
        class("not_identifiable"),
        class("uncertain"),
        class("wrong"),
        by_step.iter().flatten().count(),
        by_step.iter().flatten().sum::<u64>(),
    )
}

#[test]
fn learning_figures_are_those_of_the_table() {
    let table = include_str!("../fixtures/cond/learning.txt");
    let mut wrong = Vec::new();
    for line in table
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
    {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        assert_eq!(cells.len(), 12, "bad fixture line: {line}");
        let runs: usize = cells[2].parse().expect("runs");
        let got = measure(cells[0], cells[1], runs);
        let want: Vec<&str> = cells.clone();
        let got_cells: Vec<&str> = got.split('|').map(str::trim).collect();
        if got_cells != want {
            wrong.push(format!("want {line}\n got {got}"));
        }
    }
    assert!(wrong.is_empty(), "figures moved:\n{}", wrong.join("\n"));
}

#[test]
fn the_json_says_what_is_uncertain_and_why() {
    // kitchen seed 0: `toast_bread` (true: a disjunction, toaster or
    // grill, with `!holding_knife`) is planned with the toaster only (no
    // step ran with the grill on and the toaster off). A question taught
    // it `knife_in_drawer`, which every state seen agrees with
    // `!holding_knife` on: not identifiable, and the learner still says
    // it is not settled (the grill is never tried), candidates listed,
    // its own first.
    let o = crate::bin::command()
        .args([
            "run",
            "tests/fixtures/domains/kitchen.hpd",
            "--profile",
            "hpdc",
        ])
        .args(["--learn-conditions", "--json", "--seed", "0"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run hpdc");
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    let rows = v["conditions"].as_array().expect("conditions");
    let row = |skill: &str| {
        rows.iter()
            .find(|r| r["skill"] == skill)
            .unwrap_or_else(|| panic!("no {skill}"))
            .clone()
    };
    let toast = row("toast_bread");
    assert_eq!(toast["settled"], false, "{toast}");
    assert_eq!(toast["class"], "not_identifiable", "{toast}");
    assert_eq!(
        toast["learned"], "bread_out & toaster_plugged & knife_in_drawer",
        "{toast}"
    );
    assert_eq!(toast["candidates"][0], toast["learned"], "{toast}");
    // `take_milk` learned `fridge_open` (true: `fridge_open &
    // !holding_milk`): holding the milk, its effect already holds, and
    // only a noise flip shows the rest; the truth is the second
    // candidate, among the rest the two variables every success had one
    // of (`uncovered_pair` with exact outcomes), and the condition is
    // uncertain, not wrong.
    let milk = row("take_milk");
    assert_eq!(milk["class"], "uncertain", "{milk}");
    assert_eq!(milk["settled"], false, "{milk}");
    assert_eq!(milk["candidates"][0], milk["learned"], "{milk}");
    assert_eq!(milk["candidates"][1], milk["true"], "{milk}");
    let candidates = milk["candidates"].as_array().expect("candidates");
    assert!(
        candidates
            .iter()
            .any(|c| c.as_str().is_some_and(|c| c.matches(" | ").count() == 1)),
        "a two-term candidate: {milk}"
    );
    // `close_fridge` (true: `fridge_open`) learned `none`: its effect
    // holds wherever the truth fails, so no state seen tells them apart
    // and the learner calls it settled: not identifiable is the report's
    // word for it, not a miss.
    let close = row("close_fridge");
    assert_eq!(close["class"], "not_identifiable", "{close}");
    assert_eq!(close["settled"], true, "{close}");
    assert!(close["candidates"].is_null(), "{close}");
    // Conditions right per training step: `fill_kettle` (no condition)
    // is right before any step, `pour_water` after some, and the
    // uncertain `toast_bread` is not right when training ends.
    let steps = v["conditions_right_by_step"].as_array().expect("by step");
    let step = |skill: &str| {
        steps
            .iter()
            .find(|r| r["skill"] == skill)
            .unwrap_or_else(|| panic!("no {skill} in {steps:?}"))["step"]
            .clone()
    };
    assert_eq!(step("fill_kettle"), 0);
    assert!(step("pour_water").as_u64().is_some_and(|s| s > 0));
    assert!(step("toast_bread").is_null());
    assert_eq!(
        steps.len(),
        rows.len(),
        "one row per primitive with a truth"
    );
}

/// A flaky skill (kitchen's `boil_water`, fail 0.2) keeps the one literal
/// that explains its failures, not the most specific cube of the states it
/// succeeded in (seed 0 learns `kettle_full & toast`, settled: one of the
/// confidently wrong conditions README's table counts).
#[test]
fn a_flaky_skill_gets_the_short_condition() {
    let o = crate::bin::command()
        .args(["run", "tests/fixtures/domains/kitchen.hpd"])
        .args(["--learn-conditions", "--json", "--seed", "1", "--runs", "3"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run hpdc");
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    for r in v["runs"].as_array().expect("runs") {
        let boil = r["conditions"]
            .as_array()
            .expect("conditions")
            .iter()
            .find(|c| c["skill"] == "boil_water")
            .expect("boil_water")
            .clone();
        assert_eq!(boil["learned"], "kettle_full", "seed {}: {boil}", r["seed"]);
        assert_eq!(boil["class"], "right");
    }
}
