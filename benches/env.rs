//! The environment protocol's cost: steps per second through `hpdc env`
//! over pipes, measured with hpdc's own client (`ExternalEnvironment`), the
//! one `hpdc run --env` uses.
//!
//! Cases: crafting (22 variables, states as names), and a generated
//! 1,000-variable domain (`hpdc gen random --vars 1000`) with states as
//! names and as `state_bits`. The built-in simulator in-process is shown
//! beside them for scale. Each case steps uniformly random primitives,
//! with a reset every 50 steps, for about `HPDC_ENV_BENCH_SECONDS` seconds
//! (default 3).
//!
//! Run: `cargo bench --bench env`. Target: at least 50,000 steps per second
//! on crafting (so that a real environment, not the protocol, is the slow
//! side of any setup).

use hpdc::env::{EnvSpec, ExternalEnvironment, StderrSink};
use hpdc::ir::Domain;
use hpdc::sim::{rng_for, Environment, Simulator};
use rand::Rng;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_hpdc");

fn load(path: &Path) -> Domain {
    match hpdc::lower::load(path, &[]) {
        Ok(l) => l.domain,
        Err(f) => panic!("{}", f.render_plain()),
    }
}

/// Steps per second of `env` on `domain`'s primitives.
fn measure(domain: &Domain, env: &mut dyn Environment, seconds: f64) -> (f64, u64) {
    let prims: Vec<usize> = domain.primitives().collect();
    let mut rng = rng_for(0, 99);
    let t0 = Instant::now();
    let mut steps = 0u64;
    let budget = Duration::from_secs_f64(seconds);
    env.reset().expect("reset");
    while t0.elapsed() < budget {
        for _ in 0..50 {
            let k = prims[rng.gen_range(0..prims.len())];
            env.step(k).expect("step");
        }
        steps += 50;
        env.reset().expect("reset");
    }
    (steps as f64 / t0.elapsed().as_secs_f64(), steps)
}

fn external(domain: &Domain, file: &Path, state_bits: bool, seconds: f64) -> (f64, u64) {
    let mut cmd = format!(
        "{} env {}",
        shlex::try_quote(BIN).expect("quotable"),
        shlex::try_quote(&file.to_string_lossy()).expect("quotable")
    );
    if state_bits {
        cmd.push_str(" --state-bits");
    }
    let spec = EnvSpec::parse(&cmd, Duration::from_secs(60), StderrSink::Inherit).expect("spec");
    let mut env = ExternalEnvironment::start(&spec, domain).expect("start hpdc env");
    let r = measure(domain, &mut env, seconds);
    env.close();
    r
}

fn main() {
    // `cargo bench` passes `--bench`; a filter argument is not supported.
    let seconds: f64 = std::env::var("HPDC_ENV_BENCH_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3.0);
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let crafting = root.join("examples/crafting.hpd");
    let dir = std::env::temp_dir().join(format!("hpdc-env-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let big = dir.join("random1000.hpd");
    let ok = Command::new(BIN)
        .args(["gen", "random", "--vars", "1000", "--seed", "1", "-o"])
        .arg(&big)
        .status()
        .expect("hpdc gen")
        .success();
    assert!(ok, "hpdc gen random failed");

    println!("{:<34} {:>14} {:>10}", "case", "steps/s", "steps");
    let row = |name: &str, (rate, steps): (f64, u64)| {
        println!("{name:<34} {rate:>14.0} {steps:>10}");
    };
    for (label, file) in [("crafting", &crafting), ("random 1000 vars", &big)] {
        let d = load(file);
        let mut sim = Simulator::new(&d, 0);
        row(
            &format!("{label}: built-in, in-process"),
            measure(&d, &mut sim, seconds),
        );
        row(
            &format!("{label}: hpdc env, names"),
            external(&d, file, false, seconds),
        );
        row(
            &format!("{label}: hpdc env, state_bits"),
            external(&d, file, true, seconds),
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
