//! `--profile` and the typed run spec (session): each profile's effective
//! settings, flags overriding a profile, combinations that mean nothing as
//! usage errors naming both sides (tests/fixtures/profiles/conflicts.txt),
//! the help text, and the reference's per-domain training step limits.

use crate::bin::hpdc;
use std::path::Path;

/// `run --json`'s `settings` object for `args`, as `key = value` lines in
/// its order (so a snapshot also pins the order).
fn settings(args: &[&str]) -> String {
    let mut all = vec!["run"];
    all.extend_from_slice(args);
    all.push("--json");
    let (code, out, err) = hpdc(&all);
    assert_eq!(code, 0, "{args:?}: {err}");
    settings_of(&out)
}

/// The `settings` object of a `--json` output, read from the text (a
/// parsed `serde_json::Value` would sort the keys).
fn settings_of(out: &str) -> String {
    let v: serde_json::Value = serde_json::from_str(out).expect("one JSON object");
    let map = v["settings"].as_object().expect("a settings object");
    assert!(
        map.values().all(|v| v.is_string()),
        "string values: {map:?}"
    );
    let start = out.find("\"settings\": {").expect("settings");
    let lines: Vec<String> = out[start..]
        .lines()
        .skip(1)
        .take_while(|l| l.trim() != "}")
        .map(|l| {
            let (k, v) = l
                .trim()
                .trim_end_matches(',')
                .split_once(": ")
                .expect("k: v");
            format!("{} = {}\n", k.trim_matches('"'), v.trim_matches('"'))
        })
        .collect();
    assert_eq!(lines.len(), map.len());
    lines.concat()
}

/// The output without its timings (the only part that differs between two
/// runs of the same session).
fn untimed((code, out, err): (i32, String, String)) -> (i32, String, String) {
    let out = out
        .lines()
        .filter(|l| !l.contains("planning time:") && !l.contains("_time_s\""))
        .collect::<Vec<_>>()
        .join("\n");
    (code, out, err)
}

#[test]
fn each_profiles_settings() {
    for (name, args) in [
        ("hpdc", &["examples/drawer.hpd"][..]),
        ("paper", &["examples/drawer.hpd", "--profile", "paper"][..]),
        (
            "reference",
            &["examples/drawer.hpd", "--profile", "reference"][..],
        ),
        (
            "reference_learning",
            &[
                "examples/drawer.hpd",
                "--profile",
                "reference",
                "--learn-conditions",
            ][..],
        ),
        (
            "version_space",
            &[
                "examples/drawer.hpd",
                "--learn-conditions",
                "--condition-learner",
                "version-space",
                "--explore",
                "probe",
                "--seed",
                "4",
            ][..],
        ),
        (
            "no_training",
            &[
                "examples/baking.hpd",
                "--skills",
                "examples/baking-expert.hpd",
                "--no-learn-skills",
            ][..],
        ),
    ] {
        insta::assert_snapshot!(format!("settings_{name}"), settings(args));
    }
}

#[test]
fn a_flag_overrides_its_profiles_value_and_nothing_else() {
    let profile = settings(&["examples/drawer.hpd", "--profile", "reference"]);
    let flagged = settings(&[
        "examples/drawer.hpd",
        "--profile",
        "reference",
        "--rec-max",
        "5",
        "--train-steps",
        "33",
    ]);
    let changed: Vec<(&str, &str)> = profile
        .lines()
        .zip(flagged.lines())
        .filter(|(a, b)| a != b)
        .collect();
    assert_eq!(
        changed,
        [
            ("rec-max = 2", "rec-max = 5"),
            ("train-steps = 10", "train-steps = 33")
        ]
    );
}

#[test]
fn profile_hpdc_is_the_default_byte_for_byte() {
    for extra in [
        &[][..],
        &["--json"][..],
        &["--learn-conditions", "--json"][..],
    ] {
        let mut plain = vec!["run", "examples/drawer.hpd", "--seed", "3"];
        plain.extend_from_slice(extra);
        let mut named = plain.clone();
        named.extend_from_slice(&["--profile", "hpdc"]);
        let (a, b) = (untimed(hpdc(&plain)), untimed(hpdc(&named)));
        assert_eq!(a.0, 0, "{}", a.2);
        assert_eq!(a, b, "{extra:?}");
    }
}

/// The reference profile on the reference's crafting is the paper's
/// settings with the reference's values given as flags, train steps 20
/// included; a domain of another name (or other variables) gets the
/// paper's limit.
#[test]
fn the_reference_profile_uses_the_references_training_step_limit() {
    let by_profile = untimed(hpdc(&[
        "run",
        "examples/crafting.hpd",
        "--profile",
        "reference",
        "--seed",
        "2",
    ]));
    let by_flags = untimed(hpdc(&[
        "run",
        "examples/crafting.hpd",
        "--profile",
        "paper",
        "--rec-max",
        "2",
        "--success-rule",
        "exact",
        "--train-steps",
        "20",
        "--seed",
        "2",
    ]));
    assert_eq!(by_profile, by_flags);
    let s = settings(&["examples/crafting.hpd", "--profile", "reference"]);
    assert!(s.contains("train-steps = 20\n"), "{s}");

    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("profiles");
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string("examples/crafting.hpd").unwrap();
    for (file, edited) in [
        (
            "renamed.hpd",
            text.replace("domain crafting", "domain my_crafting"),
        ),
        // Same name, one more variable: not the reference's crafting.
        (
            "extended.hpd",
            text.replacen("state {", "state {\n    extra,", 1),
        ),
    ] {
        assert_ne!(edited, text, "{file}: the edit applies");
        let path = dir.join(file);
        std::fs::write(&path, edited).unwrap();
        let s = settings(&[path.to_str().unwrap(), "--profile", "reference"]);
        assert!(s.contains("train-steps = 100\n"), "{file}: {s}");
    }
}

#[test]
fn every_meaningless_combination_is_a_usage_error_naming_both_flags() {
    let table = std::fs::read_to_string("tests/fixtures/profiles/conflicts.txt").unwrap();
    let mut cases = 0;
    for line in table.lines() {
        if line.starts_with('#') || line.trim().is_empty() {
            continue;
        }
        let parts: Vec<&str> = line.split('|').map(str::trim).collect();
        assert_eq!(parts.len(), 3, "{line}");
        let mut args = vec!["run", "examples/drawer.hpd"];
        args.extend(parts[0].split_whitespace());
        let (code, out, err) = hpdc(&args);
        assert_eq!(code, 2, "{line}: {err}");
        assert!(out.is_empty(), "{line}: nothing runs: {out}");
        for flag in &parts[1..] {
            assert!(err.contains(flag), "{line}: names `{flag}`: {err}");
        }
        cases += 1;
    }
    assert!(cases >= 20, "{cases}");
}

#[test]
fn the_same_flags_are_fine_where_they_mean_something() {
    for args in [
        &[
            "--profile",
            "paper",
            "--learn-conditions",
            "--gmm-components",
            "2",
            "--every-sample",
        ][..],
        &[
            "--learn-conditions",
            "--condition-learner",
            "omp-gmm",
            "--gmm-components",
            "2",
        ][..],
        &[
            "--learn-conditions",
            "--condition-learner",
            "version-space",
            "--explore",
            "active",
            "--probe-order",
            "fewest-successes",
            "--experiments",
            "1",
        ][..],
        // A profile's learner settings are not flags given: no conflict.
        &[
            "--profile",
            "reference",
            "--learn-conditions",
            "--condition-learner",
            "version-space",
        ][..],
        &["--explore", "random", "--no-learn-skills"][..],
        // Every condition known, `--explore` chooses the random skill after
        // a failure, whatever the profile's learner (issue #21).
        &["--profile", "paper", "--explore", "active"][..],
    ] {
        let mut all = vec!["run", "examples/drawer.hpd"];
        all.extend_from_slice(args);
        let (code, _, err) = hpdc(&all);
        assert_eq!(code, 0, "{args:?}: {err}");
    }
}

#[test]
fn an_unknown_profile_is_a_usage_error_listing_the_profiles() {
    for command in [
        &["run", "examples/drawer.hpd"][..],
        &["bench", "--quick"][..],
    ] {
        let mut args = command.to_vec();
        args.extend(["--profile", "fast"]);
        let (code, out, err) = hpdc(&args);
        assert_eq!(code, 2, "{err}");
        assert!(out.is_empty());
        assert!(
            err.contains("unknown profile `fast`") && err.contains("hpdc, paper, reference"),
            "{err}"
        );
    }
}

#[test]
fn run_help_explains_the_profiles_and_each_flags_defaults() {
    let (code, out, _) = hpdc(&["run", "--help"]);
    assert_eq!(code, 0);
    assert!(out.contains("--profile <NAME>"), "{out}");
    assert!(out.contains("Profiles (--profile NAME)"), "{out}");
    for profile in ["hpdc", "paper", "reference"] {
        assert!(out.contains(&format!("\n  {profile} ")), "{profile}: {out}");
    }
    assert!(
        out.contains("[default: hpdc 3; paper 3; reference 1]"),
        "K per profile: {out}"
    );
    assert!(out.contains("[default: hpdc contains; paper contains; reference exact]"));
    assert!(
        out.contains("drawer 10"),
        "the reference's step limits: {out}"
    );
    let (_, short, _) = hpdc(&["run", "-h"]);
    assert!(short.contains("Profiles (--profile NAME)"), "{short}");
    assert!(out.contains(
        "--condition-learner omp-gmm, --explore random, --questions 0, --planner regression"
    ));
    // `plan` trains nothing: its list names only the planner's settings.
    let (code, plan, _) = hpdc(&["plan", "--help"]);
    assert_eq!(code, 0);
    assert!(
        plan.contains("(differs from hpdc: --planner regression)"),
        "{plan}"
    );
    assert!(
        plan.contains("(differs from hpdc: --rec-max 2, --planner regression)"),
        "{plan}"
    );
    assert!(!plan.contains("--condition-learner"), "{plan}");
}

#[test]
fn multi_run_json_and_the_export_carry_the_settings() {
    let (code, out, err) = hpdc(&[
        "run",
        "examples/drawer.hpd",
        "--runs",
        "2",
        "--seed",
        "5",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        settings_of(&out),
        settings(&["examples/drawer.hpd", "--seed", "5"])
    );

    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("profiles");
    std::fs::create_dir_all(&dir).unwrap();
    let lib = dir.join("drawer-lib.hpd");
    let (code, _, err) = hpdc(&[
        "run",
        "examples/drawer.hpd",
        "--profile",
        "reference",
        "--export",
        lib.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&lib).unwrap();
    // The header's settings block, less the run's inputs (goal, skills,
    // environment), is `--json`'s settings.
    let header: String = text
        .lines()
        .skip_while(|l| *l != "// Settings:")
        .skip(1)
        .take_while(|l| l.starts_with("//     "))
        .filter_map(|l| l["//     ".len()..].split_once(": "))
        .filter(|(k, _)| !matches!(*k, "goal" | "skills" | "env"))
        .map(|(k, v)| format!("{k} = {v}\n"))
        .collect();
    assert_eq!(
        header,
        settings(&["examples/drawer.hpd", "--profile", "reference"])
    );
    // The exported library still loads.
    let (code, _, err) = hpdc(&["check", "--allow-outside-root", lib.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn bench_runs_its_hierarchical_rows_with_the_profile() {
    let run = |profile: &str| {
        let (code, out, err) = hpdc(&[
            "bench",
            "--quick",
            "--runs",
            "1",
            "--domains",
            "drawer",
            "--methods",
            "hierarchical-learn-skills",
            "--format",
            "json",
            "--profile",
            profile,
        ]);
        assert_eq!(code, 0, "{err}");
        serde_json::from_str::<serde_json::Value>(&out).unwrap()
    };
    assert_eq!(run("paper")["config"]["rec_max"], 3);
    assert_eq!(run("reference")["config"]["rec_max"], 2);
}

/// `pre ?` is learned without `--learn-conditions`: there a learner's
/// settings mean something, and the settings say which learner it was.
#[test]
fn learner_flags_are_fine_for_pre_unknown_without_learn_conditions() {
    for (learner, extra) in [
        ("omp-gmm", &["--gmm-components", "2"][..]),
        ("version-space", &["--explore", "active"][..]),
    ] {
        let mut args = vec![
            "examples/env/coffee.hpd",
            "--env",
            "python3 examples/env/coffee.py",
            "--condition-learner",
            learner,
        ];
        args.extend_from_slice(extra);
        let s = settings(&args);
        assert!(s.contains("learn-conditions = off\n"), "{s}");
        assert!(
            s.contains(&format!("condition-learner = {learner}\n")),
            "{s}"
        );
        assert!(s.contains("successes-to-pass = 5\n"), "{s}");
    }
}
