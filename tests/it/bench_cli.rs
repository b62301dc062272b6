//! `hpdc bench`: the JSON report (snapshot, timings redacted; DQN is left
//! out only because it is slow in debug builds — tests/it/baselines.rs runs it),
//! identical
//! results whatever `--jobs`, usage errors, and the paper's Table II as
//! transcribed in `compare::paper` against the CSV it came from.

use hpdc::compare::paper::TABLE_II;
use serde_json::Value;

fn bench(args: &[&str]) -> std::process::Output {
    crate::bin::command()
        .arg("bench")
        .args(args)
        .output()
        .unwrap()
}

const QUICK: &[&str] = &[
    "--quick",
    "--format",
    "json",
    "--domains",
    "crafting",
    "--methods",
    "mcts-100,rrt-1000,q-learning,goal-regression,hierarchical-learn-skills",
];

fn json_of(jobs: &str) -> Value {
    let mut args = QUICK.to_vec();
    args.extend(["--jobs", jobs]);
    let out = bench(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("bench prints JSON")
}

/// Replace every timing (the only thing that may differ between runs).
fn redact_times(v: &mut Value) {
    match v {
        Value::Object(m) => {
            for (k, x) in m.iter_mut() {
                if matches!(k.as_str(), "episode_time_s" | "plan_time_s" | "t_plan_s")
                    && !x.is_null()
                {
                    // The paper's own t_plan_s is a constant; keep it.
                    if !(k == "t_plan_s" && x.is_number()) {
                        *x = Value::String("[time]".into());
                    }
                } else {
                    redact_times(x);
                }
            }
        }
        Value::Array(a) => a.iter_mut().for_each(redact_times),
        _ => {}
    }
}

#[test]
fn quick_json_report_snapshot_and_jobs_do_not_change_results() {
    let mut one = json_of("1");
    let mut two = json_of("2");
    redact_times(&mut one);
    redact_times(&mut two);
    assert_eq!(one, two, "--jobs 1 and --jobs 2 must give the same results");
    // Every method is named exactly as on the command line.
    let names: Vec<&str> = one["results"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["method"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "mcts-100",
            "rrt-1000",
            "q-learning",
            "goal-regression",
            "hierarchical-learn-skills"
        ]
    );
    insta::assert_json_snapshot!("bench_quick_crafting", one);
}

#[test]
fn unknown_names_are_usage_errors_listing_the_valid_ones() {
    let out = bench(&["--methods", "mcts-7"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("mcts-7") && err.contains("mcts-100") && err.contains("dqn"),
        "{err}"
    );

    let out = bench(&["--domains", "chess", "--methods", "dqn"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("chess") && err.contains("crafting") && err.contains("random100-all"),
        "{err}"
    );

    for args in [&["--jobs", "0"][..], &["--runs", "0"], &["--format", "xml"]] {
        assert_eq!(bench(args).status.code(), Some(2), "{args:?}");
    }
}

#[test]
fn table_and_csv_show_the_paper_beside() {
    let base = [
        "--quick",
        "--runs",
        "1",
        "--domains",
        "crafting",
        "--methods",
        "goal-regression",
    ];
    let out = bench(&base);
    assert!(out.status.success());
    let table = String::from_utf8(out.stdout).unwrap();
    let row = table
        .lines()
        .find(|l| l.starts_with("goal-regression"))
        .unwrap();
    assert!(row.contains("24.1") && row.contains("0.0082"), "{row}");
    let mut args = base.to_vec();
    args.extend(["--format", "csv"]);
    let out = bench(&args);
    let csv = String::from_utf8(out.stdout).unwrap();
    let mut lines = csv.lines();
    assert!(lines
        .next()
        .unwrap()
        .starts_with("method,domain,runs,successes,"));
    let row: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(&row[..4], ["goal-regression", "crafting", "1", "1"]);
    assert_eq!(row[12], "24.1");
}

#[test]
fn paper_table_matches_the_csv_it_was_transcribed_from() {
    let csv = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/bench/paper-results.csv"
    ))
    .unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("method,learns_skills,learns_transitions,domain,n_train,plan_length,t_plan_s")
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), TABLE_II.len());
    let num = |s: &str| (!s.is_empty()).then(|| s.parse::<f64>().unwrap());
    for (r, t) in rows.iter().zip(TABLE_II) {
        let method = match (r[0], r[1], r[2]) {
            ("Hierarchical", "no", "no") => "hierarchical-given".to_string(),
            ("Hierarchical", "yes", "no") => "hierarchical-learn-skills".to_string(),
            ("Hierarchical", "yes", "yes") => "hierarchical-learn-all".to_string(),
            (m, _, _) => m.to_lowercase().replace(" (", "-").replace(')', ""),
        };
        assert_eq!(t.method, method, "{r:?}");
        assert_eq!(t.domain, r[3]);
        assert_eq!(t.n_train, num(r[4]), "{r:?}");
        assert_eq!(t.plan_length, num(r[5]), "{r:?}");
        assert_eq!(t.t_plan_s, num(r[6]), "{r:?}");
    }
    // Every method of the table is one `hpdc bench` knows.
    for t in TABLE_II {
        assert!(hpdc::baselines::NAMES.contains(&t.method), "{}", t.method);
    }
}
