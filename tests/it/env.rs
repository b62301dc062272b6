//! External environments end to end (docs/environment.md): a run through
//! `hpdc env` is the run in the built-in simulator, byte for byte; the
//! example environment written only from the contract teaches what its
//! hidden rules are; and every fault of a real misbehaving environment
//! process (tests/fixtures/env/faulty.py) ends the run with a clear error
//! naming the environment and the exchange, exit code 4, and the process
//! gone.

use crate::bin::{hpdc, root, BIN};
use std::io::{BufRead, BufReader, Read, Write};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// `hpdc env FILE --seed S` as an `--env` command.
fn hpdc_env(file: &str, seed: u64) -> String {
    let bin = shlex::try_quote(BIN).expect("a quotable path");
    format!("{bin} env {file} --seed {seed}")
}

/// Timings are the only machine-dependent output: every number on the
/// report's timing line, and the JSON timing fields.
fn mask(out: &str) -> String {
    out.lines()
        .map(|l| {
            if l.trim_start().starts_with("planning time:") {
                l.split(' ')
                    .map(|w| {
                        if w.trim_matches(|c| c == '(' || c == ')')
                            .parse::<f64>()
                            .is_ok()
                        {
                            "T"
                        } else {
                            w
                        }
                    })
                    .collect::<Vec<_>>()
                    .join(" ")
            } else if l.contains("\"plan_time_s\"") || l.contains("\"episode_time_s\"") {
                l.split(':').next().unwrap_or("").to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn through_hpdc_env_a_run_is_the_built_in_run_byte_for_byte() {
    let seed = 3;
    let cases: &[(&str, &[&str])] = &[
        ("crafting", &[]),
        ("crafting", &["--learn-conditions"]),
        ("baking", &[]),
        ("baking", &["--learn-conditions", "--json"]),
        ("drawer", &[]),
        ("drawer", &["--learn-conditions"]),
        // Random starts reach the environment through set_state.
        (
            "crafting",
            &["--random-start", "--self-sufficient", "--json"],
        ),
        // Designed experiments, through set_state (crafting has no noise,
        // so where they run draws nothing: docs/environment.md).
        (
            "crafting",
            &[
                "--learn-conditions",
                "--condition-learner",
                "version-space",
                "--experiments",
                "5",
                "--json",
            ],
        ),
        // Noise: the environment's random stream is the simulator's.
        ("random100-all", &["--json"]),
    ];
    for (name, flags) in cases {
        let file = format!("examples/{name}.hpd");
        let seed_s = seed.to_string();
        let mut args = vec!["run", file.as_str(), "--seed", &seed_s];
        args.extend_from_slice(flags);
        let (code, builtin, _) = hpdc(&args);
        let env = hpdc_env(&file, seed);
        let log = std::env::temp_dir().join(format!("hpdc-env-log-{name}-{}", std::process::id()));
        let log_s = log.to_string_lossy().into_owned();
        let mut with_env = args.clone();
        with_env.extend_from_slice(&["--env", &env, "--env-log", &log_s]);
        let (env_code, external, err) = hpdc(&with_env);
        assert_eq!(code, env_code, "{name} {flags:?}: {err}");
        assert!(!builtin.is_empty(), "{name} {flags:?}");
        assert_eq!(mask(&builtin), mask(&external), "{name} {flags:?}");
        // The run really went through the environment: it says so in its
        // log (its standard error, here a file).
        let served = std::fs::read_to_string(&log).unwrap_or_default();
        let _ = std::fs::remove_file(&log);
        assert!(
            served.contains("hpdc env: served") && !served.contains("served 0 episodes"),
            "{name} {flags:?}: {served}"
        );
    }
    // And its randomness is the environment's: another seed there, another
    // noisy run.
    let file = "examples/random100-all.hpd";
    let (_, builtin, _) = hpdc(&["run", file, "--seed", "3", "--json"]);
    let other = hpdc_env(file, 4);
    let (_, external, _) = hpdc(&["run", file, "--seed", "3", "--json", "--env", &other]);
    assert_ne!(mask(&builtin), mask(&external));
}

#[test]
fn over_tcp_a_run_is_the_built_in_run() {
    let mut server = crate::bin::command()
        .args([
            "env",
            "examples/crafting.hpd",
            "--seed",
            "5",
            "--listen",
            "127.0.0.1:0",
        ])
        .current_dir(root())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start hpdc env --listen");
    let mut err = BufReader::new(server.stderr.take().unwrap());
    let mut line = String::new();
    err.read_line(&mut line).unwrap();
    let addr = line
        .trim()
        .strip_prefix("hpdc env: listening on ")
        .unwrap_or_else(|| panic!("{line}"))
        .to_string();
    let tcp = format!("tcp://{addr}");
    let builtin = hpdc(&["run", "examples/crafting.hpd", "--seed", "5"]);
    // Two runs in a row: one connection at a time, each a fresh simulator.
    for _ in 0..2 {
        let external = hpdc(&["run", "examples/crafting.hpd", "--seed", "5", "--env", &tcp]);
        assert_eq!(builtin.0, external.0, "{}", external.2);
        assert_eq!(mask(&builtin.1), mask(&external.1));
    }
    server.kill().unwrap();
    server.wait().unwrap();
}

/// Whether process `pid` is gone (not running, not a zombie), waiting up
/// to two seconds for it.
fn gone(pid: u32) -> bool {
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(2) {
        if !Path::new(&format!("/proc/{pid}")).exists() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    false
}

fn read_pid(file: &Path) -> u32 {
    std::fs::read_to_string(file)
        .unwrap_or_else(|e| panic!("{}: {e}", file.display()))
        .trim()
        .parse()
        .unwrap()
}

/// `hpdc run tiny.hpd --env 'faulty.py --fault FAULT --at 2 ...'`: exit
/// code, standard error, and the environment's process id.
fn run_faulty(fault: &str, extra: &[&str], timeout: &str) -> (i32, String, u32) {
    let pid_file = std::env::temp_dir().join(format!(
        "hpdc-faulty-{fault}-{}-{}",
        extra.join("_").replace('-', ""),
        std::process::id()
    ));
    let env = format!(
        "python3 tests/fixtures/env/faulty.py --fault {fault} --at 2 --pid-file {} {}",
        pid_file.display(),
        extra.join(" ")
    );
    let args = [
        "run",
        "tests/fixtures/env/tiny.hpd",
        "--env",
        &env,
        "--env-timeout",
        timeout,
    ];
    let (code, _, err) = hpdc(&args);
    let pid = read_pid(&pid_file);
    let _ = std::fs::remove_file(&pid_file);
    (code, err, pid)
}

#[test]
fn every_fault_is_a_clear_error_with_exit_code_4_and_the_process_gone() {
    let at = "failed at step `make_b` (episode 0, step 2): ";
    let cases = [
        (
            "not-json",
            "it printed a line that is not a JSON object: `moving the arm to the left`",
        ),
        (
            "unknown-var",
            "the reply's state names `unicorn`, which is not a variable of the domain",
        ),
        ("no-state", "the reply has no `state` (nor `state_bits`)"),
        ("error", "it replied with an error: the arm is stuck"),
        ("exit", "the process ended (exit status 3) without replying"),
        // Long enough for Python to start on a busy machine.
        ("hang", "no reply within 3 s"),
        (
            "bad-bits",
            "the reply's state is malformed: `state_bits` has 2 characters, the domain 3 \
             variables",
        ),
    ];
    for (fault, says) in cases {
        let t0 = Instant::now();
        let (code, err, pid) = run_faulty(fault, &[], "3");
        assert_eq!(code, 4, "{fault}: {err}");
        let name = format!("environment `python3 tests/fixtures/env/faulty.py --fault {fault}");
        assert!(err.contains(&name), "{fault}: {err}");
        assert!(err.contains(&format!("{at}{says}")), "{fault}: {err}");
        assert!(!err.contains("panicked"), "{fault}: {err}");
        assert!(gone(pid), "{fault}: process {pid} is left behind");
        // Nobody waits for the default minute: the timeout is the one given.
        assert!(t0.elapsed() < Duration::from_secs(20), "{fault}");
    }
    // An exit quotes the last lines of the environment's standard error.
    let (_, err, _) = run_faulty("exit", &[], "5");
    assert!(err.contains("    | faulty.py: motor 3 overheated"), "{err}");
}

#[test]
fn a_slow_environment_is_waited_for() {
    // Every reply 0.2 s late, within a 2 s timeout.
    let (code, err, pid) = run_faulty("slow", &[], "2");
    assert_eq!(code, 0, "{err}");
    assert!(gone(pid));
}

#[test]
fn options_that_need_set_state_are_a_usage_error_without_the_capability() {
    let pid_file = std::env::temp_dir().join(format!("hpdc-noset-{}", std::process::id()));
    let env = format!(
        "python3 tests/fixtures/env/faulty.py --no-set-state --pid-file {}",
        pid_file.display()
    );
    let (code, _, err) = hpdc(&["run", "tests/fixtures/env/tiny.hpd", "--env", &env]);
    assert_eq!(code, 0, "{err}");
    // ...with one, it is refused before the first episode.
    let (code, _, err) = hpdc(&[
        "run",
        "tests/fixtures/env/tiny.hpd",
        "--env",
        &env,
        "--random-start",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--random-start") && err.contains("`set_state` capability"),
        "{err}"
    );
    assert!(gone(read_pid(&pid_file)));
    let _ = std::fs::remove_file(&pid_file);
}

#[test]
fn a_closed_tcp_connection_is_a_clear_error() {
    let mut world = Command::new("python3")
        .args([
            "tests/fixtures/env/faulty.py",
            "--listen",
            "--fault",
            "close",
            "--at",
            "2",
        ])
        .current_dir(root())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("start python3");
    let mut port = String::new();
    BufReader::new(world.stdout.take().unwrap())
        .read_line(&mut port)
        .unwrap();
    let tcp = format!("tcp://127.0.0.1:{}", port.trim());
    let (code, _, err) = hpdc(&["run", "tests/fixtures/env/tiny.hpd", "--env", &tcp]);
    assert_eq!(code, 4, "{err}");
    assert!(
        err.contains(&format!(
            "environment `{tcp}` failed at step `make_b` (episode 0, step 2): the connection was \
             closed"
        )),
        "{err}"
    );
    let _ = world.kill();
    world.wait().unwrap();
    // Nobody listening: a clear error too.
    let (code, _, err) = hpdc(&["run", "tests/fixtures/env/tiny.hpd", "--env", &tcp]);
    assert_eq!(code, 4, "{err}");
    assert!(err.contains("failed at start: cannot connect"), "{err}");
}

#[test]
fn a_command_that_cannot_start_and_bad_env_options() {
    let (code, _, err) = hpdc(&[
        "run",
        "tests/fixtures/env/tiny.hpd",
        "--env",
        "hpdc-no-such-environment --x",
    ]);
    assert_eq!(code, 4, "{err}");
    assert!(
        err.contains("environment `hpdc-no-such-environment --x` failed at start: cannot start it"),
        "{err}"
    );
    for (args, says) in [
        (&["--env", "python3 'unclosed"][..], "unbalanced quotes"),
        (&["--env", ""][..], "needs a command"),
        (&["--env", "tcp://nowhere"][..], "tcp://HOST:PORT"),
        (&["--env", "x", "--env-timeout", "0"][..], "--env-timeout"),
        (&["--env-log", "/tmp/x"][..], "--env-log needs --env"),
    ] {
        let mut a = vec!["run", "tests/fixtures/env/tiny.hpd"];
        a.extend_from_slice(args);
        let (code, _, err) = hpdc(&a);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
    }
}

/// In-process, the test is the environment's parent: a child that was not
/// reaped would stay a zombie in /proc for as long as the test runs.
#[test]
fn the_client_reaps_its_child_on_every_path() {
    use hpdc::sim::Environment;
    let domain = hpdc::lower::load(&root().join("tests/fixtures/env/tiny.hpd"), &[])
        .map_err(|f| f.render_plain())
        .unwrap()
        .domain;
    let faulty = root().join("tests/fixtures/env/faulty.py");
    let spec = |fault: &str| {
        hpdc::env::EnvSpec::parse(
            &format!("python3 {} --fault {fault} --at 2", faulty.display()),
            Duration::from_secs(3),
            hpdc::env::StderrSink::File(std::sync::Arc::new(
                std::sync::Mutex::new(tempfile_sink()),
            )),
        )
        .unwrap()
    };
    for fault in ["exit", "hang", "not-json", "none"] {
        let mut env = hpdc::env::ExternalEnvironment::start(&spec(fault), &domain).unwrap();
        let pid = env.child_id().unwrap();
        env.reset().unwrap();
        env.step(0).unwrap();
        let second = env.step(1);
        match fault {
            "none" => {
                assert!(second.unwrap().get(1), "make_b after make_a sets b");
                // An observer sees every exchange's state and info
                // (`sim::observe`, the one hook of logs and checkpoints).
                let mut seen = Vec::new();
                {
                    let mut observed = hpdc::sim::observe::Observed::new(
                        &mut env,
                        Box::new(|e: &hpdc::sim::observe::Event<'_>| {
                            seen.push((
                                matches!(e.request, hpdc::sim::observe::Request::Reset),
                                e.before.count(),
                                e.after.count(),
                                e.info.map(str::to_string),
                            ));
                            Ok(())
                        }),
                    );
                    observed.reset().unwrap();
                    observed.step(0).unwrap();
                }
                assert_eq!(
                    seen,
                    vec![
                        (true, 2, 0, None),
                        (false, 0, 1, Some(r#"{"step": 3}"#.to_string())),
                    ]
                );
                env.close();
            }
            _ => {
                let e = second.unwrap_err();
                assert!(matches!(e, hpdc::sim::SimError::Environment(_)), "{e}");
                // Once failed, it is not used again.
                let again = env.step(0).unwrap_err().to_string();
                assert!(again.contains("an earlier exchange failed"), "{again}");
                drop(env);
            }
        }
        assert!(gone(pid), "{fault}: child {pid} not reaped");
    }
    // A panic while the environment is in use reaps it too.
    let mut pid = 0;
    let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let env = hpdc::env::ExternalEnvironment::start(&spec("hang"), &domain).unwrap();
        pid = env.child_id().unwrap();
        panic!("a bug while acting");
    }));
    assert!(caught.is_err());
    assert!(gone(pid), "child {pid} not reaped after a panic");
}

/// The environment's log, not needed here.
fn tempfile_sink() -> std::fs::File {
    std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/null")
        .unwrap()
}

#[test]
fn hpdc_env_refuses_pre_unknown_and_survives_a_closed_output() {
    let (code, _, err) = hpdc(&["env", "examples/env/coffee.hpd"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("`pre ?`"), "{err}");
    // The agent goes away without reading: the server ends quietly.
    let mut child = crate::bin::command()
        .args(["env", "examples/crafting.hpd"])
        .current_dir(root())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let mut stdin = child.stdin.take().unwrap();
    let hello = r#"{"hello":{"protocol":1,"domain":"crafting","variables":[],"skills":[]}}"#;
    for _ in 0..100 {
        if writeln!(stdin, "{hello}").is_err() {
            break;
        }
    }
    drop(stdin);
    let status = child.wait().unwrap();
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(status.code(), Some(0), "{err}");
}

/// The example environment (examples/env/coffee.py) keeps its rules to
/// itself; the domain file's skills are almost all `pre ?`.
#[test]
fn the_example_environment_teaches_its_hidden_rules() {
    let hidden = |skill: &str| -> &[&str] {
        match skill {
            "grind_beans" => &["beans"],
            "brew" => &["water", "ground", "cup"],
            "pour_milk" => &["cup"],
            "froth_milk" => &["milk"],
            "make_latte" => &["coffee", "frothed"],
            _ => &[],
        }
    };
    let log = std::env::temp_dir().join(format!("hpdc-coffee-log-{}", std::process::id()));
    let log_s = log.to_string_lossy().into_owned();
    // The default profile and the paper's, each with and without
    // --learn-conditions (the file's `pre ?` are learned either way).
    for flags in [
        &[][..],
        &["--learn-conditions"][..],
        &["--profile", "paper"][..],
        &["--profile", "paper", "--learn-conditions"][..],
    ] {
        let mut args = vec![
            "run",
            "examples/env/coffee.hpd",
            "--env",
            "python3 examples/env/coffee.py",
            "--env-log",
            &log_s,
            "--json",
        ];
        args.extend_from_slice(flags);
        let (code, out, err) = hpdc(&args);
        assert_eq!(code, 0, "{flags:?}: {err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert_eq!(v["goal_reached"], true);
        let learned = |skill: &str| -> (String, String) {
            let row = v["conditions"]
                .as_array()
                .unwrap()
                .iter()
                .find(|c| c["skill"] == skill)
                .unwrap_or_else(|| panic!("{skill}: {v}"));
            (
                row["learned"].as_str().unwrap().to_string(),
                row["true"].as_str().unwrap().to_string(),
            )
        };
        // What the curriculum's episodes can show is learned exactly...
        assert_eq!(learned("grind_beans"), ("beans".into(), "?".into()));
        assert_eq!(learned("pour_milk").0, "cup");
        // ...and nothing learned is outside the hidden rule, unless the
        // learner says the data do not settle it (a tie between two
        // literals that every failure lacked together; version-space
        // rows carry `settled`, omp-gmm's do not and must be exact).
        for row in v["conditions"].as_array().unwrap() {
            let skill = row["skill"].as_str().unwrap();
            let text = row["learned"].as_str().unwrap();
            if row["settled"] == false {
                assert!(
                    row["candidates"].as_array().is_some_and(|c| c.len() > 1),
                    "{flags:?}: {skill} unsettled without candidates: {row}"
                );
                continue;
            }
            for lit in text.split(" & ").filter(|l| *l != "none") {
                assert!(
                    hidden(skill).contains(&lit),
                    "{flags:?}: {skill} learned {text}"
                );
            }
        }
        // The stated condition is the file's, or learned when hidden.
        assert_eq!(learned("take_cup"), ("none".into(), "none".into()));
        // The world's log went to the file, not to hpdc's standard error.
        let world_log = std::fs::read_to_string(&log).unwrap();
        assert!(
            world_log.contains("coffee.py: hello from coffee"),
            "{world_log}"
        );
        assert!(!err.contains("coffee.py:"), "{err}");
    }
    let _ = std::fs::remove_file(&log);
}

/// docs/environment.md's complete exchange is what `hpdc env` replies to
/// its requests, line for line.
#[test]
fn the_documented_exchange_is_what_hpdc_env_replies() {
    let doc = std::fs::read_to_string(root().join("docs/environment.md")).unwrap();
    let section = doc
        .split("### A complete exchange")
        .nth(1)
        .expect("the section");
    let block = section
        .split("```text\n")
        .nth(1)
        .and_then(|b| b.split("```").next())
        .expect("its exchange");
    let requests: Vec<&str> = block.lines().filter_map(|l| l.strip_prefix("> ")).collect();
    let replies: Vec<&str> = block.lines().filter_map(|l| l.strip_prefix("< ")).collect();
    assert!(requests.len() > 5 && requests.last() == Some(&r#"{"close":true}"#));
    let mut child = crate::bin::command()
        .args(["env", "tests/fixtures/env/tiny.hpd"])
        .current_dir(root())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    for r in &requests {
        writeln!(stdin, "{r}").unwrap();
    }
    drop(stdin);
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success());
    let got = String::from_utf8(out.stdout).unwrap();
    assert_eq!(got.lines().collect::<Vec<_>>(), replies);
}

#[test]
fn the_example_and_fixture_domains_check_clean_and_are_canonical() {
    for file in ["examples/env/coffee.hpd", "tests/fixtures/env/tiny.hpd"] {
        let (code, out, err) = hpdc(&["check", file]);
        assert_eq!((code, out.as_str(), err.as_str()), (0, "", ""), "{file}");
        let (code, _, err) = hpdc(&["fmt", "--check", file]);
        assert_eq!(code, 0, "{file} is not canonical: {err}");
    }
}
