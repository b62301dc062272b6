//! Checkpoints, interaction logs and `hpdc learn` end to end
//! (docs/checkpoint.md): a run killed with SIGKILL at several points and
//! resumed ends byte for byte as the uninterrupted run (report, export,
//! log); a checkpoint of another domain, version or settings is refused;
//! Ctrl-C closes a real environment process and keeps the checkpoint; an
//! environment failure leaves the last finished episode; a log learned
//! offline gives the conditions learned online; a malformed log line names
//! its file and line; and every example under every learner runs through
//! `hpdc env` exactly as in the built-in simulator.

use crate::bin::{hpdc, root, BIN};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn spawn(args: &[&str]) -> Child {
    crate::bin::command()
        .args(args)
        .current_dir(root())
        .env("NO_COLOR", "1")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start hpdc")
}

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hpdc-ckpt-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> String {
    p.to_string_lossy().into_owned()
}

/// The JSON timing fields are the only machine-dependent output.
fn mask(out: &str) -> String {
    out.lines()
        .map(|l| {
            if l.contains("\"plan_time_s\"") || l.contains("\"episode_time_s\"") {
                l.split(':').next().unwrap_or("").to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// An export without its header's command line (which names the paths
/// and flags of the command that wrote it).
fn export_body(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines()
        .filter(|l| !l.starts_with("// Regenerate with:"))
        .collect::<Vec<_>>()
        .join("\n")
}

fn episodes_in(checkpoint: &Path) -> Option<usize> {
    let text = std::fs::read_to_string(checkpoint).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    v["position"]["episodes"].as_u64().map(|e| e as usize)
}

fn gone(pid: u32) -> bool {
    let stat = format!("/proc/{pid}/stat");
    let deadline = Instant::now() + Duration::from_secs(5);
    loop {
        match std::fs::read_to_string(&stat) {
            Err(_) => return true,
            Ok(s) if s.contains(") Z ") => {}
            Ok(_) => {}
        }
        if Instant::now() > deadline {
            return false;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Flag sets of the kill test: both condition learners, and skill
/// learning with known conditions (with noise: the simulator's generator
/// must be where it was).
const KILLED: &[(&str, &[&str])] = &[
    ("random100-all", &[]),
    ("baking", &["--learn-conditions"]),
    (
        "crafting",
        &[
            "--learn-conditions",
            "--condition-learner",
            "version-space",
            "--explore",
            "probe",
        ],
    ),
];

#[test]
fn a_run_killed_at_any_moment_and_resumed_is_the_uninterrupted_run_byte_for_byte() {
    let dir = scratch("kill");
    for (name, flags) in KILLED {
        let file = format!("examples/{name}.hpd");
        let base = |tag: &str| {
            let ck = dir.join(format!("{name}-{tag}.ckpt"));
            let log = dir.join(format!("{name}-{tag}.jsonl"));
            let ex = dir.join(format!("{name}-{tag}-lib.hpd"));
            (ck, log, ex)
        };
        let args = |ck: &Path, log: &Path, ex: &Path, resume: bool| {
            let mut v: Vec<String> = vec!["run".into(), file.clone(), "--seed".into(), "3".into()];
            v.extend(flags.iter().map(|f| f.to_string()));
            v.extend([
                "--json".into(),
                "--log".into(),
                s(log),
                "--export".into(),
                s(ex),
            ]);
            v.push(if resume { "--resume" } else { "--checkpoint" }.into());
            v.push(s(ck));
            v
        };
        // The uninterrupted run, and the same without any recording.
        let (ck, log, ex) = base("whole");
        let whole = args(&ck, &log, &ex, false);
        let whole: Vec<&str> = whole.iter().map(String::as_str).collect();
        let (code, reference, err) = hpdc(&whole);
        assert!(code == 0 || code == 3, "{name}: {err}");
        let plain: Vec<&str> =
            [&["run", file.as_str(), "--seed", "3", "--json"][..], flags].concat();
        let (_, unrecorded, _) = hpdc(&plain);
        assert_eq!(
            mask(&reference),
            mask(&unrecorded),
            "{name}: recording changed the run"
        );
        let reference_log = std::fs::read(&log).unwrap();
        let reference_lib = export_body(&ex);
        let total = episodes_in(&ck).expect("a checkpoint");
        assert!(total >= 3, "{name}: {total} episodes");
        // Kill points: by how much of the log is written (mid-episode,
        // any moment) and right after a checkpoint of a given episode.
        let mut killed = 0;
        for (i, point) in [0.3, 0.6, 0.9, -0.5].iter().enumerate() {
            let (ck, log, ex) = base(&format!("kill{i}"));
            let a = args(&ck, &log, &ex, false);
            let a: Vec<&str> = a.iter().map(String::as_str).collect();
            let mut child = spawn(&a);
            let deadline = Instant::now() + Duration::from_secs(600);
            loop {
                let due = if *point > 0.0 {
                    let len = std::fs::metadata(&log).map_or(0, |m| m.len()) as f64;
                    len >= point * reference_log.len() as f64 && ck.exists()
                } else {
                    episodes_in(&ck).is_some_and(|e| e as f64 >= -point * total as f64)
                };
                if due || child.try_wait().unwrap().is_some() || Instant::now() > deadline {
                    break;
                }
                std::thread::sleep(Duration::from_millis(1));
            }
            let was_running = child.try_wait().unwrap().is_none();
            let _ = child.kill();
            let status = child.wait().unwrap();
            use std::os::unix::process::ExitStatusExt;
            if was_running && status.signal() == Some(9) {
                killed += 1;
            }
            let r = args(&ck, &log, &ex, true);
            let r: Vec<&str> = r.iter().map(String::as_str).collect();
            let (rcode, resumed, rerr) = hpdc(&r);
            assert_eq!(rcode, code, "{name} kill {i}: {rerr}");
            assert_eq!(mask(&resumed), mask(&reference), "{name} kill {i}");
            assert_eq!(export_body(&ex), reference_lib, "{name} kill {i}: export");
            assert!(
                std::fs::read(&log).unwrap() == reference_log,
                "{name} kill {i}: the log differs"
            );
            assert_eq!(episodes_in(&ck), Some(total), "{name} kill {i}");
        }
        assert!(killed >= 2, "{name}: only {killed} kills landed mid-run");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_checkpoint_of_another_domain_version_or_settings_is_refused() {
    let dir = scratch("refuse");
    let ck = dir.join("c.ckpt");
    let cks = s(&ck);
    let file = "examples/crafting.hpd";
    let (code, _, err) = hpdc(&["run", file, "--learn-conditions", "--checkpoint", &cks]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&ck).unwrap();
    // The same command resumes (and ends as the run did).
    let (code, _, err) = hpdc(&["run", file, "--learn-conditions", "--resume", &cks]);
    assert_eq!(code, 0, "{err}");
    let refused = |args: &[&str], says: &str| {
        let (code, _, err) = hpdc(args);
        assert_eq!(code, 1, "{args:?}: {err}");
        assert!(
            err.contains("hpd::checkpoint_refused") && err.contains(says),
            "{args:?}: {err}"
        );
    };
    refused(
        &[
            "run",
            file,
            "--learn-conditions",
            "--seed",
            "1",
            "--resume",
            &cks,
        ],
        "seed: 0 there, 1 here",
    );
    refused(
        &["run", file, "--resume", &cks],
        "learn-conditions: on there, off here",
    );
    refused(
        &[
            "run",
            file,
            "--learn-conditions",
            "--condition-learner",
            "omp-gmm",
            "--resume",
            &cks,
        ],
        "condition-learner",
    );
    refused(
        &[
            "run",
            "examples/baking.hpd",
            "--learn-conditions",
            "--resume",
            &cks,
        ],
        "another domain",
    );
    // The domain with a library is another domain too.
    refused(
        &[
            "run",
            file,
            "--learn-conditions",
            "--skills",
            "examples/crafting-expert.hpd",
            "--resume",
            &cks,
        ],
        "another domain",
    );
    let edited = dir.join("e.ckpt");
    let es = s(&edited);
    let with = |from: &str, to: &str, says: &str| {
        assert!(text.contains(from), "{from}");
        std::fs::write(&edited, text.replacen(from, to, 1)).unwrap();
        refused(&["run", file, "--learn-conditions", "--resume", &es], says);
    };
    with("\"hpdc\":\"", "\"hpdc\":\"0.0.0-", "written by hpdc 0.0.0-");
    with("\"version\":1", "\"version\":2", "format version 2");
    with(
        "\"format\":\"hpdc-checkpoint\"",
        "\"format\":\"other\"",
        "not a checkpoint",
    );
    // A journal that does not replay to its recorded position.
    with(
        "\"agent_draws\":\"",
        "\"agent_draws\":\"9",
        "did not reach its recorded position",
    );
    with(
        "{\"do\":\"step\",\"skill\":\"",
        "{\"do\":\"step\",\"skill\":\"x",
        "not a skill of the domain",
    );
    std::fs::write(&edited, "{ not json").unwrap();
    refused(
        &["run", file, "--learn-conditions", "--resume", &es],
        "not a checkpoint",
    );
    refused(
        &[
            "run",
            file,
            "--learn-conditions",
            "--resume",
            &s(&dir.join("none")),
        ],
        "cannot be read",
    );
    // Recording flags that cannot work are usage errors.
    for bad in [
        &["run", file, "--checkpoint", file][..],
        &["run", file, "--log", file][..],
        &["run", file, "--checkpoint", &cks, "--log", &cks][..],
        &["run", file, "--checkpoint", &cks, "--runs", "2"][..],
        &["run", file, "--log", &cks, "--runs", "2"][..],
        &["run", file, "--checkpoint", &cks, "--no-learn-skills"][..],
    ] {
        let (code, _, err) = hpdc(bad);
        assert_eq!(code, 2, "{bad:?}: {err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

fn faulty(fault: &str, extra: &str) -> String {
    format!("python3 tests/fixtures/env/faulty.py --fault {fault} {extra}")
}

#[test]
fn ctrl_c_closes_the_environment_and_keeps_the_checkpoint() {
    let dir = scratch("sigint");
    let ck = dir.join("c.ckpt");
    let pid_file = dir.join("pid");
    // Every reply 0.2 s late: the run is certainly mid-training when the
    // first checkpoint is on disk.
    let env = faulty("slow", &format!("--pid-file {}", pid_file.display()));
    let tiny = "tests/fixtures/env/tiny.hpd";
    let args = [
        "run",
        tiny,
        "--learn-conditions",
        "--env",
        &env,
        "--checkpoint",
        &s(&ck),
        "--json",
    ];
    let mut child = spawn(&args);
    let deadline = Instant::now() + Duration::from_secs(120);
    while episodes_in(&ck).is_none() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before its first checkpoint"
        );
        assert!(Instant::now() < deadline, "no checkpoint after 120 s");
        std::thread::sleep(Duration::from_millis(10));
    }
    let env_pid: u32 = std::fs::read_to_string(&pid_file)
        .unwrap()
        .trim()
        .parse()
        .unwrap();
    let ok = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted (Ctrl-C)"), "{err}");
    assert!(gone(env_pid), "the environment {env_pid} outlived the run");
    let kept = episodes_in(&ck).expect("the checkpoint is still a checkpoint");
    assert!(kept >= 1);
    // And it resumes, with a fast world, to the end.
    let fast = faulty("none", "");
    let (code, resumed, err) = hpdc(&[
        "run",
        tiny,
        "--learn-conditions",
        "--env",
        &fast,
        "--resume",
        &s(&ck),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let (_, whole, _) = hpdc(&["run", tiny, "--learn-conditions", "--env", &fast, "--json"]);
    assert_eq!(mask(&resumed), mask(&whole));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_environment_failure_leaves_the_last_finished_episode_on_disk() {
    let dir = scratch("envfail");
    let ck = dir.join("c.ckpt");
    let tiny = "tests/fixtures/env/tiny.hpd";
    for fault in ["exit", "not-json", "hang"] {
        let _ = std::fs::remove_file(&ck);
        // Step 12 of the run's 17 (the default profile's): after an episode ended.
        let env = faulty(fault, "--at 12");
        let (code, _, err) = hpdc(&[
            "run",
            tiny,
            "--learn-conditions",
            "--env",
            &env,
            "--env-timeout",
            "2",
            "--checkpoint",
            &s(&ck),
            "--json",
        ]);
        assert_eq!(code, 4, "{fault}: {err}");
        let kept = episodes_in(&ck).unwrap_or_else(|| panic!("{fault}: no checkpoint"));
        assert!(kept >= 1, "{fault}");
        // Resumed in a working world, the run ends as one that never failed.
        let fast = faulty("none", "");
        let (code, resumed, err) = hpdc(&[
            "run",
            tiny,
            "--learn-conditions",
            "--env",
            &fast,
            "--resume",
            &s(&ck),
            "--json",
        ]);
        assert_eq!(code, 0, "{fault}: {err}");
        let (_, whole, _) = hpdc(&["run", tiny, "--learn-conditions", "--env", &fast, "--json"]);
        assert_eq!(mask(&resumed), mask(&whole), "{fault}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

fn conditions(json: &str) -> serde_json::Value {
    let v: serde_json::Value = serde_json::from_str(json).unwrap_or_else(|e| panic!("{e}: {json}"));
    v["conditions"].clone()
}

#[test]
fn a_log_learned_offline_gives_the_conditions_learned_online() {
    let dir = scratch("offline");
    let file = "examples/crafting.hpd";
    for learner in ["omp-gmm", "version-space"] {
        let log = dir.join(format!("{learner}.jsonl"));
        let (code, online, err) = hpdc(&[
            "run",
            file,
            "--learn-conditions",
            "--condition-learner",
            learner,
            "--seed",
            "5",
            "--json",
            "--log",
            &s(&log),
        ]);
        assert!(code == 0 || code == 3, "{err}");
        let lib = dir.join(format!("{learner}.hpd"));
        let (code, offline, err) = hpdc(&[
            "learn",
            file,
            "--from",
            &s(&log),
            "--condition-learner",
            learner,
            "--seed",
            "5",
            "--json",
            "--export",
            &s(&lib),
        ]);
        assert_eq!(code, 0, "{err}");
        let online_c = conditions(&online);
        assert!(online_c.as_array().is_some_and(|a| !a.is_empty()));
        assert_eq!(online_c, conditions(&offline), "{learner}");
        // Skills too: the library checks clean.
        let v: serde_json::Value = serde_json::from_str(&offline).unwrap();
        assert!(v["learned_skills"].as_u64().unwrap() > 0, "{offline}");
        let (code, _, err) = hpdc(&["check", "--allow-outside-root", &s(&lib)]);
        assert_eq!(code, 0, "{err}");
        // Through an external environment the log is the same, line for
        // line (`hpdc env` sends no `info`).
        let env_log = dir.join(format!("{learner}-env.jsonl"));
        let env = format!("{} env {file} --seed 5", shlex::try_quote(BIN).unwrap());
        let (_, _, err) = hpdc(&[
            "run",
            file,
            "--learn-conditions",
            "--condition-learner",
            learner,
            "--seed",
            "5",
            "--json",
            "--log",
            &s(&env_log),
            "--env",
            &env,
        ]);
        assert!(
            std::fs::read(&log).unwrap() == std::fs::read(&env_log).unwrap(),
            "{learner}: {err}"
        );
    }
    // Two logs are read in order: the second's steps after the first's.
    let a = s(&dir.join("omp-gmm.jsonl"));
    let (code, twice, err) = hpdc(&["learn", file, "--from", &a, "--from", &a, "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&twice).unwrap();
    let (_, once, _) = hpdc(&["learn", file, "--from", &a, "--json"]);
    let w: serde_json::Value = serde_json::from_str(&once).unwrap();
    assert_eq!(
        v["steps"].as_u64().unwrap(),
        2 * w["steps"].as_u64().unwrap()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_log_carries_the_environments_info_and_every_phase() {
    let dir = scratch("info");
    let log = dir.join("l.jsonl");
    let tiny = "tests/fixtures/env/tiny.hpd";
    let (code, _, err) = hpdc(&["run", tiny, "--env", &faulty("none", ""), "--log", &s(&log)]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&log).unwrap();
    let lines: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let steps: Vec<&serde_json::Value> = lines.iter().filter(|l| l["kind"] == "step").collect();
    assert!(!steps.is_empty());
    assert!(steps.iter().all(|l| l["info"]["step"].is_u64()), "{text}");
    assert!(
        steps.iter().any(|l| l["phase"] == "train") && steps.iter().any(|l| l["phase"] == "test")
    );
    assert_eq!(
        lines.iter().filter(|l| l["kind"] == "episode").count(),
        2,
        "{text}"
    );
    // Designed experiments are their own phase, in the built-in laboratory.
    let log = dir.join("x.jsonl");
    let (_, _, err) = hpdc(&[
        "run",
        "examples/crafting.hpd",
        "--learn-conditions",
        "--condition-learner",
        "version-space",
        "--experiments",
        "3",
        "--log",
        &s(&log),
    ]);
    let text = std::fs::read_to_string(&log).unwrap_or_else(|e| panic!("{e}: {err}"));
    assert!(text.contains("\"phase\":\"experiment\""));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_malformed_log_line_names_its_file_and_line() {
    let dir = scratch("badlog");
    let good = r#"{"kind":"step","episode":0,"step":1,"phase":"train","skill":"make_a","before":[],"after":["a"],"success":true}"#;
    let cases = [
        ("not json", "not a log line"),
        (
            r#"{"kind":"step","skill":"make_z","before":[],"success":true}"#,
            "`make_z` is not a primitive skill",
        ),
        (
            r#"{"kind":"step","skill":"make_a","before":["q"],"success":true}"#,
            "`before` names `q`",
        ),
        (
            r#"{"kind":"step","skill":"make_a","before":[]}"#,
            "needs `success`",
        ),
        (r#"{"kind":"jump"}"#, "unknown line kind `jump`"),
    ];
    for (bad, says) in cases {
        let log = dir.join("l.jsonl");
        std::fs::write(&log, format!("{good}\n\n{bad}\n{good}\n")).unwrap();
        for json in [false, true] {
            let mut args = vec!["learn", "tests/fixtures/env/tiny.hpd", "--from"];
            let ls = s(&log);
            args.push(&ls);
            if json {
                args.push("--json");
            }
            let (code, out, err) = hpdc(&args);
            assert_eq!(code, 1, "{bad}: {err}");
            let said = if json { &out } else { &err };
            assert!(said.contains("hpd::bad_log_line"), "{said}");
            assert!(
                said.contains(&format!("{}:3: ", log.display())) && said.contains(says),
                "{bad}: {said}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The learner profiles every example runs through `hpdc env` under; a
/// new profile is one line.
const PROFILES: &[&[&str]] = &[
    &[],
    &["--learn-conditions", "--condition-learner", "omp-gmm"],
    &[
        "--learn-conditions",
        "--condition-learner",
        "version-space",
        "--explore",
        "probe",
    ],
    &[
        "--learn-conditions",
        "--condition-learner",
        "version-space",
        "--experiments",
        "3",
    ],
];

/// Pairs left out of the debug-build test for time alone (each takes
/// minutes unoptimised); README, "Checkpoints, logs and offline learning",
/// gives the release-build check that covers them.
fn too_slow_in_debug(example: &str, profile: &[&str]) -> bool {
    example.starts_with("random100") && !profile.is_empty()
}

#[test]
fn every_example_and_learner_through_hpdc_env_is_the_built_in_run() {
    let mut examples: Vec<String> = std::fs::read_dir(root().join("examples"))
        .unwrap()
        .filter_map(|e| {
            let p = e.ok()?.path();
            let name = p.file_name()?.to_string_lossy().into_owned();
            (p.extension()? == "hpd").then(|| format!("examples/{name}"))
        })
        .collect();
    examples.sort();
    assert!(examples.len() >= 7, "{examples:?}");
    let seed = "2";
    let mut ran = 0;
    for file in &examples {
        for profile in PROFILES {
            if too_slow_in_debug(file.trim_start_matches("examples/"), profile) {
                continue;
            }
            let mut args = vec!["run", file.as_str(), "--seed", seed, "--json"];
            args.extend_from_slice(profile);
            let (code, builtin, err) = hpdc(&args);
            let env = format!(
                "{} env {file} --seed {seed}",
                shlex::try_quote(BIN).unwrap()
            );
            let mut with_env = args.clone();
            with_env.extend_from_slice(&["--env", &env]);
            let (env_code, external, env_err) = hpdc(&with_env);
            assert_eq!(code, env_code, "{file} {profile:?}: {err} / {env_err}");
            assert_eq!(mask(&builtin), mask(&external), "{file} {profile:?}");
            ran += 1;
        }
    }
    assert!(ran >= 5 * PROFILES.len(), "{ran}");
}

#[test]
fn options_that_need_set_state_are_usage_errors_in_a_world_without_it() {
    let dir = scratch("noset");
    let pid_file = dir.join("pid");
    let env = faulty(
        "none",
        &format!("--no-set-state --pid-file {}", pid_file.display()),
    );
    let tiny = "tests/fixtures/env/tiny.hpd";
    let needs: &[&[&str]] = &[
        &["--random-start"],
        &[
            "--learn-conditions",
            "--condition-learner",
            "version-space",
            "--experiments",
            "2",
        ],
    ];
    for flags in needs {
        let _ = std::fs::remove_file(&pid_file);
        let mut args = vec!["run", tiny, "--env", &env];
        args.extend_from_slice(flags);
        let (code, _, err) = hpdc(&args);
        assert_eq!(code, 2, "{flags:?}: {err}");
        let flag = flags
            .iter()
            .find(|f| *f == &"--random-start" || *f == &"--experiments");
        assert!(err.contains(flag.unwrap()), "{flags:?}: {err}");
        assert!(err.contains("`set_state` capability"), "{flags:?}: {err}");
        let pid: u32 = std::fs::read_to_string(&pid_file)
            .unwrap()
            .trim()
            .parse()
            .unwrap();
        assert!(gone(pid), "{flags:?}: the environment outlived the refusal");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_resumed_run_cuts_only_the_log_its_checkpoint_wrote() {
    let dir = scratch("logcut");
    let (ck, a, b) = (dir.join("c.ckpt"), dir.join("a.jsonl"), dir.join("b.jsonl"));
    let file = "examples/crafting.hpd";
    let (code, _, err) = hpdc(&["run", file, "--checkpoint", &s(&ck), "--log", &s(&a)]);
    assert_eq!(code, 0, "{err}");
    let written = std::fs::metadata(&a).unwrap().len() as usize;
    // Another file, longer than the checkpoint's log: appended to, not cut.
    let other = "not this run's\n".repeat(written / 10);
    std::fs::write(&b, &other).unwrap();
    let (code, _, err) = hpdc(&["run", file, "--resume", &s(&ck), "--log", &s(&b)]);
    assert_eq!(code, 0, "{err}");
    let now = std::fs::read_to_string(&b).unwrap();
    assert!(now.starts_with(&other) && now.len() > other.len());
    // The same file is cut back to the checkpoint's length, then the test
    // episode appended again: the uninterrupted log.
    let before = std::fs::read(&a).unwrap();
    let (code, _, err) = hpdc(&["run", file, "--resume", &s(&ck), "--log", &s(&a)]);
    assert_eq!(code, 0, "{err}");
    assert!(std::fs::read(&a).unwrap() == before);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A log or checkpoint that is a device is refused at once, not read
/// forever (the CLI fuzzer found `learn --from /dev/full` hanging).
#[test]
fn a_device_as_log_or_checkpoint_is_refused() {
    let (code, _, err) = hpdc(&["learn", "examples/crafting.hpd", "--from", "/dev/zero"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("not a regular file"), "{err}");
    let (code, _, err) = hpdc(&["run", "examples/drawer.hpd", "--resume", "/dev/zero"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("not a regular file"), "{err}");
}
