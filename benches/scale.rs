//! Scale: `hierarchical-learn-skills` on generated conjunctive domains of
//! growing size (`hpdc gen random --semantics all`, λ 2, noise 0.2 or
//! `HPDC_SCALE_NOISE`).
//!
//! A custom harness (`harness = false`): every size runs in a fresh child
//! process (this same binary with `--one N`) so that its peak resident
//! memory (VmHWM) is its own. Per size it reports the time to generate the
//! source, to compile it (`lower::load`: parse, check, lower), to train on
//! the curriculum and to run the test episode, the peak memory, and the
//! learned copies in the library (`composites`; `live`: those still holding
//! a trajectory) and the library's size in steps (`library_steps`: the
//! steps of its distinct trajectories and of its refined plans), which is
//! what memory grows with.
//!
//! Run: `cargo bench --bench scale`. By default it runs the faithful mode
//! at 100, 1,000 and 2,000 variables (it grows too fast for more within the
//! timeout) and `--tight-refinement` at 100, 1,000 and 10,000.
//! `HPDC_SCALE_OPTIONS` picks one mode for every size instead: empty for
//! the faithful mode, `tight`, `tight,search` (the complete search
//! planner, the default profile's), or `tight,check` (with
//! `--check-conditions`); `HPDC_SCALE_SIZES=100,1000,10000,100000` sets the
//! sizes of every mode. Each size is stopped after `HPDC_SCALE_TIMEOUT`
//! seconds (default 120).
//! Targets: 10,000 variables trains and solves in under 10 s; memory grows
//! linearly.

use hpdc::gen::{self, RandomParams, Semantics};
use hpdc::learn::curriculum::{self, TrainConfig};
use hpdc::library::{KnownConditions, SkillLibrary};
use std::process::Command;
use std::time::Instant;

/// Peak resident set size of this process, in KiB (Linux).
fn peak_rss_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    status
        .lines()
        .find(|l| l.starts_with("VmHWM:"))?
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()
}

/// How many distinct variables `v` depends on, transitively.
fn distinct_ancestors(parents: &[Vec<usize>], v: usize) -> usize {
    let mut seen = vec![false; parents.len()];
    let mut stack = vec![v];
    let mut count = 0;
    while let Some(x) = stack.pop() {
        for &p in &parents[x] {
            if !seen[p] {
                seen[p] = true;
                count += 1;
                stack.push(p);
            }
        }
    }
    count
}

fn one(n: usize) {
    let noise = std::env::var("HPDC_SCALE_NOISE")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.2);
    let params = RandomParams {
        vars: n,
        semantics: Semantics::All,
        noise,
        ..RandomParams::default()
    };
    let t = Instant::now();
    let g = match gen::random(&params) {
        Ok(g) => g,
        Err(e) => {
            eprintln!("gen: {e}");
            std::process::exit(2);
        }
    };
    let source = g.to_source();
    let gen_s = t.elapsed().as_secs_f64();

    // Compile through the front end when it accepts the file; otherwise
    // build the IR directly (and say so).
    let path = std::env::temp_dir().join(format!("hpdc-scale-{n}-{}.hpd", std::process::id()));
    let written = std::fs::write(&path, &source).is_ok();
    let t = Instant::now();
    let loaded = if written {
        hpdc::lower::load(&path, &[]).ok().map(|l| l.domain)
    } else {
        None
    };
    let compile_s = loaded.as_ref().map(|_| t.elapsed().as_secs_f64());
    let _ = std::fs::remove_file(&path);
    let domain = loaded.unwrap_or_else(|| g.to_domain());

    let goal = domain
        .goal
        .clone()
        .unwrap_or_else(|| hpdc::ir::Cube::empty(n));
    // The paper's 100-step limit is for 100 variables: a goal deep in a
    // large graph needs one step per ancestor. Allow twice the goal's
    // distinct ancestors (plus the paper's 100) for training and test.
    let ancestors = distinct_ancestors(&g.parents, g.goal());
    let mut cfg = TrainConfig::known_conditions(0);
    cfg.train_steps = 100 + 2 * ancestors;
    cfg.test_steps = 100 + 2 * ancestors;
    // `HPDC_SCALE_OPTIONS=tight,check`: the `--tight-refinement` and
    // `--check-conditions` options (default: the faithful mode).
    let options = std::env::var("HPDC_SCALE_OPTIONS").unwrap_or_default();
    cfg.tight_refinement = options.split(',').any(|o| o == "tight");
    cfg.check_conditions = options.split(',').any(|o| o == "check");
    // `search`: the default profile's planner (issue #21: skill learning
    // with it at 1,000 to 100,000 variables).
    if options.split(',').any(|o| o == "search") {
        cfg.planner = hpdc::plan::PlannerKind::Search;
    }
    let mut known = KnownConditions { domain: &domain };
    let t = Instant::now();
    let out = curriculum::Trainer::for_model(&known).run(
        &domain,
        SkillLibrary::from_domain(&domain),
        &mut known,
        &cfg,
        &goal,
        &mut |_| {},
    );
    let total_s = t.elapsed().as_secs_f64();
    let (reached, n_train, len, test_s, failed, useful, copies, live, steps) = match &out {
        Ok(o) => (
            o.test.reached,
            o.training.episodes,
            o.test.executed.len(),
            o.test.wall_time.as_secs_f64(),
            // Steps of the test episode that failed, and steps that
            // changed the state as intended (its trajectory).
            o.test.succeeded.iter().filter(|&&ok| !ok).count(),
            o.test.trajectory.len(),
            // Learned copies in the library, and those refinement has not
            // taken out for good: what memory grows with.
            o.library.composites.len(),
            o.library
                .composites
                .iter()
                .filter(|c| !c.trajectories.is_empty())
                .count(),
            o.library.held().steps,
        ),
        Err(e) => {
            eprintln!("run: {e}");
            std::process::exit(1);
        }
    };
    let fmt = |x: Option<f64>| x.map_or("null".to_string(), |x| format!("{x:.6}"));
    println!(
        "{{\"vars\":{n},\"ancestors\":{ancestors},\"gen_s\":{gen_s:.6},\"compile_s\":{},\"train_s\":{:.6},\"test_s\":{test_s:.6},\
         \"n_train\":{n_train},\"plan_length\":{len},\"reached\":{reached},\"test_failed\":{failed},\"test_effective\":{useful},\"composites\":{copies},\"live\":{live},\"library_steps\":{steps},\"peak_rss_kib\":{}}}",
        fmt(compile_s),
        total_s - test_s,
        peak_rss_kib().map_or("null".to_string(), |k| k.to_string()),
    );
}

/// Run `exe --one n`, killing it after `limit` seconds.
fn run_child(
    exe: &std::path::Path,
    n: usize,
    options: &str,
    limit: f64,
) -> Option<std::process::Output> {
    let mut child = Command::new(exe)
        .args(["--one", &n.to_string()])
        .env("HPDC_SCALE_OPTIONS", options)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .ok()?;
    let t = Instant::now();
    loop {
        match child.try_wait() {
            Ok(Some(_)) => return child.wait_with_output().ok(),
            Ok(None) if t.elapsed().as_secs_f64() < limit => {
                std::thread::sleep(std::time::Duration::from_millis(50))
            }
            _ => {
                let _ = child.kill();
                let _ = child.wait();
                return None;
            }
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--one") {
        let n = args.get(i + 1).and_then(|s| s.parse().ok()).unwrap_or(100);
        one(n);
        return;
    }
    let sizes: Option<Vec<usize>> = std::env::var("HPDC_SCALE_SIZES")
        .ok()
        .map(|s| s.split(',').filter_map(|x| x.trim().parse().ok()).collect());
    // (options, default sizes) per mode.
    let modes: Vec<(String, Vec<usize>)> = match std::env::var("HPDC_SCALE_OPTIONS") {
        Ok(options) => vec![(options, vec![100, 1_000, 10_000])],
        Err(_) => vec![
            (String::new(), vec![100, 1_000, 2_000]),
            ("tight".to_string(), vec![100, 1_000, 10_000]),
        ],
    };
    let Ok(exe) = std::env::current_exe() else {
        eprintln!("cannot find the bench executable");
        return;
    };
    println!(
        "{:>9} {:>8} {:>9} {:>9} {:>10} {:>9} {:>9} {:>8} {:>5} {:>8} {:>11} {:>13}",
        "mode",
        "vars",
        "ancestors",
        "gen (s)",
        "compile(s)",
        "train (s)",
        "test (s)",
        "n_train",
        "|π|",
        "reached",
        "peak (MiB)",
        "library steps"
    );
    let limit = std::env::var("HPDC_SCALE_TIMEOUT")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(120.0);
    for (options, default_sizes) in &modes {
        let mode = if options.is_empty() {
            "faithful"
        } else {
            options
        };
        for &n in sizes.as_ref().unwrap_or(default_sizes) {
            let Some(out) = run_child(&exe, n, options, limit) else {
                println!("{mode:>9} {n:>8} did not finish within {limit} s (HPDC_SCALE_TIMEOUT)");
                continue;
            };
            let line = String::from_utf8_lossy(&out.stdout);
            let Ok(v) = serde_json::from_str::<serde_json::Value>(line.trim()) else {
                println!(
                    "{mode:>9} {n:>8} failed: {}",
                    String::from_utf8_lossy(&out.stderr).trim()
                );
                continue;
            };
            let f = |k: &str| {
                v[k].as_f64()
                    .map_or("n/a".to_string(), |x| format!("{x:.3}"))
            };
            let mib = v["peak_rss_kib"]
                .as_f64()
                .map_or("n/a".to_string(), |k| format!("{:.1}", k / 1024.0));
            println!(
                "{:>9} {:>8} {:>9} {:>9} {:>10} {:>9} {:>9} {:>8} {:>5} {:>8} {:>11} {:>13}",
                mode,
                n,
                v["ancestors"].to_string(),
                f("gen_s"),
                f("compile_s"),
                f("train_s"),
                f("test_s"),
                v["n_train"].to_string(),
                v["plan_length"].to_string(),
                v["reached"].to_string(),
                mib,
                v["library_steps"].to_string()
            );
        }
    }
}
