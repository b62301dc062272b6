//! `hpdc run` end to end: the JSON contract at a fixed seed (timings
//! redacted), determinism, the expert-library targets, exit codes and bad
//! input.

use crate::bin::hpdc;

fn json(args: &[&str]) -> (i32, serde_json::Value) {
    let (code, out, err) = hpdc(args);
    let v = serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out}\n{err}"));
    (code, v)
}

/// Timings are the only machine-dependent fields.
fn redact(v: &mut serde_json::Value) {
    if let Some(o) = v.as_object_mut() {
        for k in ["plan_time_s", "episode_time_s"] {
            if o.contains_key(k) {
                o.insert(k.into(), "[time]".into());
            }
        }
        for (_, x) in o.iter_mut() {
            redact(x);
        }
    } else if let Some(a) = v.as_array_mut() {
        for x in a {
            redact(x);
        }
    }
}

#[test]
fn run_json_at_a_fixed_seed() {
    for name in ["crafting", "baking", "drawer"] {
        let file = format!("examples/{name}.hpd");
        let (code, mut v) = json(&["run", &file, "--seed", "1", "--json"]);
        assert_eq!(code, 0, "{name}: {v}");
        for field in [
            "domain",
            "goal",
            "seed",
            "goal_reached",
            "plan_length",
            "train_episodes",
            "plan_time_s",
            "episode_time_s",
            "learned_skills",
        ] {
            assert!(v.get(field).is_some(), "{name}: missing {field}");
        }
        assert!(
            v.get("conditions").is_none(),
            "only with --learn-conditions"
        );
        assert_eq!(
            v["plan_length"].as_u64(),
            Some(v["test_plan"].as_array().map_or(0, |a| a.len()) as u64)
        );
        redact(&mut v);
        insta::assert_json_snapshot!(format!("run_{name}_seed1"), v);
    }
}

#[test]
fn same_seed_same_json() {
    let args = ["run", "examples/random100-all.hpd", "--seed", "5", "--json"];
    let (_, mut a) = json(&args);
    let (_, mut b) = json(&args);
    redact(&mut a);
    redact(&mut b);
    assert_eq!(a, b);
}

#[test]
fn runs_report_mean_and_sd_and_parallel_equals_sequential() {
    let (code, mut v) = json(&[
        "run",
        "examples/crafting.hpd",
        "--runs",
        "4",
        "--seed",
        "2",
        "--json",
    ]);
    assert_eq!(code, 0);
    let runs = v["runs"].as_array().expect("runs").clone();
    assert_eq!(runs.len(), 4);
    let seeds: Vec<u64> = runs.iter().filter_map(|r| r["seed"].as_u64()).collect();
    assert_eq!(seeds, vec![2, 3, 4, 5]);
    let mean_len = runs
        .iter()
        .filter_map(|r| r["plan_length"].as_f64())
        .sum::<f64>()
        / 4.0;
    assert!((v["mean"]["plan_length"].as_f64().unwrap_or(-1.0) - mean_len).abs() < 1e-9);
    assert_eq!(v["mean"]["goal_reached"].as_f64(), Some(1.0));
    assert!(v["sd"]["plan_length"].as_f64().is_some());
    // Each run equals the same seed run alone.
    for r in &runs {
        let seed = r["seed"].to_string();
        let (_, mut alone) = json(&["run", "examples/crafting.hpd", "--seed", &seed, "--json"]);
        // A run alone carries its session's settings; within --runs they
        // are once, for the whole (the first seed's).
        let settings = alone.as_object_mut().and_then(|o| o.remove("settings"));
        assert_eq!(
            settings.map(|s| s["seed"].clone()),
            Some(seed.clone().into())
        );
        let mut r = r.clone();
        redact(&mut alone);
        redact(&mut r);
        assert_eq!(alone, r);
    }
    redact(&mut v);
}

#[test]
fn expert_libraries_give_optimal_plans() {
    for (name, optimal) in [("crafting", 13), ("baking", 24)] {
        let file = format!("examples/{name}.hpd");
        let lib = format!("examples/{name}-expert.hpd");
        let (code, v) = json(&[
            "run",
            &file,
            "--skills",
            &lib,
            "--no-learn-skills",
            "--runs",
            "10",
            "--json",
        ]);
        assert_eq!(code, 0);
        for r in v["runs"].as_array().expect("runs") {
            assert_eq!(r["plan_length"].as_u64(), Some(optimal), "{name}: {r}");
            assert_eq!(r["train_episodes"].as_u64(), Some(0));
        }
    }
}

#[test]
fn goal_not_reached_exits_3() {
    // One step is not enough for necklace.
    let (code, v) = json(&[
        "run",
        "examples/crafting.hpd",
        "--no-learn-skills",
        "--max-steps",
        "1",
        "--json",
    ]);
    assert_eq!(code, 3);
    assert_eq!(v["goal_reached"], false);
    assert_eq!(v["plan_length"], 1);
}

#[test]
fn bad_input_is_diagnosed() {
    let (code, _, err) = hpdc(&["run", "examples/crafting.hpd", "--goal", "neckless"]);
    assert_eq!(code, 1);
    assert!(err.contains("undefined variable `neckless`"), "{err}");
    let (code, _, err) = hpdc(&["run", "examples/crafting.hpd", "--goal", "wood &"]);
    assert_eq!(code, 1, "{err}");
    let (code, _, err) = hpdc(&["run", "examples/crafting.hpd", "--gmm-components", "0"]);
    assert_eq!(code, 2, "{err}");
    let (code, _, err) = hpdc(&["run", "examples/crafting.hpd", "--omp-tolerance", "-1"]);
    assert_eq!(code, 2, "{err}");
    let (code, _, _) = hpdc(&["run", "examples/crafting.hpd", "--runs", "0"]);
    assert_eq!(code, 2);
    let (code, _, err) = hpdc(&["run", "examples/does-not-exist.hpd"]);
    assert_eq!(code, 1, "{err}");
    // A skills library for another domain.
    let (code, _, err) = hpdc(&[
        "run",
        "examples/drawer.hpd",
        "--skills",
        "examples/crafting-expert.hpd",
    ]);
    assert_eq!(code, 1, "{err}");
}

#[test]
fn condition_learning_settings_and_files_are_checked() {
    // Usage errors (exit 2) before anything runs.
    for args in [
        ["--gmm-components", "0"],
        ["--omp-tolerance", "-0.5"],
        ["--omp-tolerance", "NaN"],
        ["--gmm-min-successes", "0"],
        ["--random-start", "0"],
        ["--random-start", "1e9"],
        ["--label-noise", "0.7"],
        ["--label-noise", "NaN"],
        // omp-gmm (the paper's learner) designs no experiments.
        ["--experiments", "5"],
    ] {
        let mut all = vec![
            "run",
            "examples/crafting.hpd",
            "--profile",
            "paper",
            "--learn-conditions",
        ];
        all.extend(args);
        let (code, out, err) = hpdc(&all);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(out.is_empty(), "{args:?}: nothing runs: {out}");
        assert!(err.contains(args[0]), "{args:?}: names the flag: {err}");
    }
    // Learning conditions needs a curriculum to learn them from.
    let file = "tests/fixtures/run/no_curriculum.hpd";
    let (code, out, err) = hpdc(&["run", file, "--learn-conditions", "--json"]);
    assert_eq!(code, 2, "{err}");
    assert!(out.is_empty(), "{out}");
    insta::assert_snapshot!("learn_conditions_without_curriculum", err);
    // Without --learn-conditions the same file runs (known conditions).
    let (code, _, err) = hpdc(&["run", file, "--json"]);
    assert_eq!(code, 0, "{err}");
    // Counts of one are singular in the report.
    let (code, out, err) = hpdc(&["run", "tests/fixtures/run/one_goal.hpd"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("reached in 1 step (") && out.contains("\n  1 training episode\n"),
        "{out}"
    );
}

#[test]
fn unreachable_goal_is_refused_before_any_episode() {
    let dir = std::env::temp_dir().join(format!("hpdc-run-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let file = dir.join("t.hpd");
    std::fs::write(
        &file,
        "domain t\nstate { a, b, c }\nskill get_a { effect a }\nskill get_b { pre c effect b }\ngoal a\n",
    )
    .expect("write");
    let f = file.to_string_lossy().into_owned();
    // Exit 3, "the goal was not reached" (issue #17, "Bad input"); the
    // chain says why, as `explain` does.
    let (code, _, err) = hpdc(&["run", &f, "--goal", "b"]);
    assert_eq!(code, 3);
    assert!(err.contains("unreachable") && err.contains("`b`"), "{err}");
    // With --json the error is a JSON line on stdout, as the result would be.
    let (code, out, err) = hpdc(&["run", &f, "--goal", "b", "--json"]);
    assert_eq!(code, 3);
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("one JSON line");
    assert_eq!(v["code"], "hpd::unreachable_goal", "{out}");
    assert!(!err.contains("unreachable"), "{err}");
    let (code, _, _) = hpdc(&["run", &f, "--json"]);
    assert_eq!(code, 0);
    // `pre ?` cannot be simulated: a clear error naming the skill.
    std::fs::write(
        &file,
        "domain t\nstate { a }\nskill get_a { pre ? effect a }\ngoal a\n",
    )
    .expect("write");
    let (code, _, err) = hpdc(&["run", &f]);
    assert_eq!(code, 1);
    assert!(err.contains("get_a") && err.contains("pre ?"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every line of the human report fits 100 columns on the user-style
/// domains too, whose long goals, learned conditions with candidates and
/// learned `pre`s (omp-gmm's, as long as the state) wrap.
#[test]
fn every_report_line_fits_100_columns_on_the_user_style_domains() {
    for file in ["garden", "darkroom", "kitchen", "lab", "rover"] {
        let path = format!("tests/fixtures/domains/{file}.hpd");
        for flags in [
            &["--learn-conditions"][..],
            &["--learn-conditions", "--profile", "paper"][..],
        ] {
            let mut args = vec!["run", path.as_str()];
            args.extend_from_slice(flags);
            let (code, out, err) = hpdc(&args);
            assert!(code == 0 || code == 3, "{args:?}: {err}");
            for line in out.lines() {
                assert!(line.chars().count() <= 100, "{args:?}: too wide: {line}");
            }
        }
    }
}

/// The human report (cli.md): fits 100 columns, the test plan as a
/// numbered list, the learned skills as `.hpd` source under the names the
/// export gives them (the paper's Table I with `--table`), learned versus
/// true conditions; a snapshot of each, timings masked.
#[test]
fn human_report_fits_100_columns_and_names_skills_as_the_export_does() {
    let dir = std::env::temp_dir().join(format!("hpdc-report-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (name, flags) in [
        ("known", &["--seed", "0"][..]),
        ("learned", &["--seed", "1", "--learn-conditions"][..]),
        // omp-gmm keeps no states: conditions marked only where they differ.
        (
            "paper_learned",
            &["--profile", "paper", "--seed", "1", "--learn-conditions"][..],
        ),
    ] {
        let lib = dir.join(format!("{name}.hpd"));
        let lib_s = lib.to_string_lossy().into_owned();
        let mut args = vec!["run", "examples/crafting.hpd"];
        args.extend_from_slice(flags);
        let (code, out, err) = hpdc(&args);
        assert_eq!(code, 0, "{err}");
        for line in out.lines() {
            assert!(line.chars().count() <= 100, "{name}: too wide: {line}");
        }
        assert!(out.contains("goal `necklace` reached in "), "{out}");
        assert!(out.contains("\nTest plan ("), "{out}");
        assert!(
            out.contains("\n   1  ") || out.contains("\n   1 x "),
            "numbered: {out}"
        );
        let mut export = args.clone();
        export.extend(["--export", &lib_s]);
        assert_eq!(hpdc(&export).0, 0);
        let skill_names = |text: &str| -> Vec<String> {
            text.lines()
                .filter_map(|l| l.strip_prefix("skill "))
                .map(|l| l.trim_end_matches(" {").to_string())
                .collect()
        };
        let exported = skill_names(&std::fs::read_to_string(&lib).unwrap());
        assert!(!exported.is_empty());
        assert_eq!(skill_names(&out), exported, "{name}");
        let masked: String = out
            .lines()
            .map(|l| {
                if l.contains("planning time:") {
                    "  planning time: [masked]"
                } else {
                    l
                }
            })
            .collect::<Vec<_>>()
            .join("\n");
        insta::assert_snapshot!(format!("human_report_{name}"), masked);
        let mut table = args.clone();
        table.push("--table");
        let (code, out, _) = hpdc(&table);
        assert_eq!(code, 0);
        assert!(out.contains("skill(stick)"), "{out}");
        assert!(!out.contains("skill achieve_"), "{out}");
    }
    let (code, _, err) = hpdc(&["run", "examples/drawer.hpd", "--table", "--json"]);
    assert_eq!(code, 2, "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn check_conditions_option_gives_optimal_plans_after_learning() {
    // Known conditions, no noise: replanning where the lazy plan's head is
    // believed to fail removes every failed step (and so every random step
    // whose success would have entered a learned trajectory), which the
    // faithful default does not.
    for (name, optimal) in [("crafting", 13), ("baking", 24)] {
        let file = format!("examples/{name}.hpd");
        let (code, v) = json(&["run", &file, "--check-conditions", "--runs", "4", "--json"]);
        assert_eq!(code, 0);
        for r in v["runs"].as_array().expect("runs") {
            assert_eq!(r["plan_length"].as_u64(), Some(optimal), "{name}: {r}");
        }
    }
    let (_, out, _) = hpdc(&["run", "--help"]);
    for flag in ["--check-conditions", "--self-sufficient"] {
        assert!(out.contains(flag), "{flag} in --help");
    }
}

/// An exported library, read back with `--skills` and `--no-learn-skills`,
/// plans no longer than the run that learned it.
#[test]
fn reimported_library_plans_no_longer_than_the_learning_run() {
    let dir = std::env::temp_dir().join(format!("hpdc-reimport-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for seed in ["0", "1", "2", "3"] {
        let lib = dir.join(format!("crafting-skills-{seed}.hpd"));
        let lib = lib.to_str().unwrap();
        let (code, learned) = json(&[
            "run",
            "examples/crafting.hpd",
            "--seed",
            seed,
            "--export",
            lib,
            "--json",
        ]);
        assert_eq!(code, 0, "learning run, seed {seed}");
        let (code, reused) = json(&[
            "run",
            "examples/crafting.hpd",
            "--seed",
            seed,
            "--skills",
            lib,
            "--no-learn-skills",
            "--json",
        ]);
        assert_eq!(code, 0, "re-import run, seed {seed}");
        assert_eq!(reused["train_episodes"], 0);
        let (a, b) = (
            learned["plan_length"].as_u64().unwrap(),
            reused["plan_length"].as_u64().unwrap(),
        );
        assert!(
            b <= a,
            "seed {seed}: re-imported library planned {b} steps, learning run {a}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
