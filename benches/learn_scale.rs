//! Learning at scale through the real binary: `hpdc run FILE --json` on
//! generated domains (`hpdc gen random --vars N --seed 5`, noise 0.2), one
//! child process per (mode, size), so that each figure is the operating
//! system's own accounting of that run: wall time, user + system CPU and
//! peak resident memory (`wait4`'s `ru_maxrss`), beside what the run
//! learned (goal reached, training episodes, test plan length, learned
//! skills, conditions right or not identifiable of those with a truth),
//! and what it kept at its end (`kept` in the JSON: the library's distinct
//! trajectories and steps, the condition learner's distinct samples), which
//! the memory-against-data table in README is made from.
//!
//! Modes (issue #21's rows):
//! - `skills`: the default profile with known conditions (skill learning);
//! - `vs`: the default profile `--learn-conditions` (version-space);
//! - `omp`: `--profile paper --learn-conditions` (omp-gmm, the paper's).
//!
//! Run: `cargo bench --bench learn_scale`. `HPDC_LEARN_SCALE_MODES`
//! (default `skills,vs,omp`), `HPDC_LEARN_SCALE_SIZES` (default
//! `100,300,1000`) and `HPDC_LEARN_SCALE_TIMEOUT` (CPU seconds per run,
//! default 120; a run past it, or past ten times it in wall time, is killed
//! and reported with its peak memory so far) choose what runs. Targets (README, "Benchmarks"): `vs` at 1,000
//! variables under 10 s and 300 MB, at 10,000 under 120 s and 2 GB; `omp`
//! at 1,000 under 30 s and 1 GB; `skills` at 100,000 under 60 s.
//!
//! What it must never do: leave a child running (every child is waited
//! for or killed and reaped) or write outside the system's temporary
//! directory.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_hpdc");

/// What the operating system says of one finished (or killed) child.
struct Usage {
    wall_s: f64,
    cpu_s: f64,
    peak_mib: f64,
    finished: bool,
}

fn seconds(t: libc::timeval) -> f64 {
    t.tv_sec as f64 + t.tv_usec as f64 / 1e6
}

/// Peak resident memory of a live process, from `/proc` (for a run that is
/// killed at the timeout: `wait4` would then report the kill's moment too,
/// but reading it first keeps the figure independent of the signal).
fn live_peak_mib(pid: u32) -> Option<f64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let kib: f64 = status
        .lines()
        .find(|l| l.starts_with("VmHWM:"))?
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()?;
    Some(kib / 1024.0)
}

/// CPU seconds (user + system) a live process has used so far, from
/// `/proc/PID/stat` (fields 14 and 15, in clock ticks).
fn live_cpu_s(pid: u32) -> Option<f64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name (field 2) is parenthesised and may hold spaces.
    let rest = &stat[stat.rfind(')')? + 2..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = fields.get(11)?.parse::<f64>().ok()? + fields.get(12)?.parse::<f64>().ok()?;
    // SAFETY: sysconf has no preconditions.
    let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) };
    (hz > 0).then(|| ticks / hz as f64)
}

/// Run `args` with stdout to `out`, reaping it with `wait4` for its usage;
/// killed after `limit` of CPU time (on a shared machine wall time says
/// more about the other jobs than about this one), or ten times `limit`
/// of wall time, whichever comes first.
fn run(args: &[&str], out: &Path, limit: Duration) -> Option<Usage> {
    let file = std::fs::File::create(out).ok()?;
    let child = Command::new(BIN)
        .args(args)
        .env("NO_COLOR", "1")
        .stdin(Stdio::null())
        .stdout(file)
        .stderr(Stdio::null())
        .spawn()
        .ok()?;
    let pid = child.id();
    let start = Instant::now();
    let mut killed_peak = None;
    loop {
        let mut status = 0;
        // SAFETY: `rusage` is plain data that wait4 fills; `pid` is our
        // own child, not yet reaped (the `Child` handle is never waited).
        let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
        let flags = if killed_peak.is_some() {
            0
        } else {
            libc::WNOHANG
        };
        let r = unsafe { libc::wait4(pid as libc::pid_t, &mut status, flags, &mut usage) };
        if r == pid as libc::pid_t {
            let peak_kib = usage.ru_maxrss as f64;
            return Some(Usage {
                wall_s: start.elapsed().as_secs_f64(),
                cpu_s: seconds(usage.ru_utime) + seconds(usage.ru_stime),
                peak_mib: killed_peak.unwrap_or(peak_kib / 1024.0),
                finished: killed_peak.is_none(),
            });
        }
        if r < 0 {
            return None;
        }
        let over = start.elapsed() > limit * 10
            || live_cpu_s(pid).is_some_and(|cpu| cpu > limit.as_secs_f64());
        if killed_peak.is_none() && over {
            killed_peak = Some(live_peak_mib(pid).unwrap_or(f64::NAN));
            // SAFETY: signalling our own unreaped child.
            unsafe {
                libc::kill(pid as libc::pid_t, libc::SIGKILL);
            }
            continue;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The learning results of one finished run's `--json`.
fn results(out: &Path) -> String {
    let Ok(text) = std::fs::read_to_string(out) else {
        return "no output".into();
    };
    let Ok(v) = serde_json::from_str::<serde_json::Value>(&text) else {
        return "output is not JSON".into();
    };
    let classes = &v["condition_classes"];
    let conditions = if classes.is_object() {
        let get = |k: &str| classes[k].as_u64().unwrap_or(0);
        let known = v["conditions"]
            .as_array()
            .map_or(0, |c| c.iter().filter(|c| c["true"] != "?").count());
        format!(
            "{} right + {} not identifiable of {known}",
            get("right"),
            get("not_identifiable")
        )
    } else {
        "-".into()
    };
    // What the run kept (memory grows with it): distinct trajectories,
    // library steps, the condition learner's distinct samples.
    let kept = &v["kept"];
    let kept = format!(
        "{:>6} {:>8} {:>8}",
        kept["trajectories"].to_string(),
        kept["library_steps"].to_string(),
        kept["condition_samples"]
            .as_u64()
            .map_or_else(|| "-".to_string(), |n| n.to_string()),
    );
    format!(
        "{:>7} {:>8} {:>5} {:>8} {kept}  {conditions}",
        v["goal_reached"]
            .as_bool()
            .map_or("?", |r| if r { "yes" } else { "no" }),
        v["train_episodes"].to_string(),
        v["plan_length"].to_string(),
        v["learned_skills"]
            .as_array()
            .map_or_else(|| v["learned_skills"].to_string(), |a| a.len().to_string()),
    )
}

fn main() {
    // `cargo bench` passes `--bench`; this harness has no filters.
    let env_list = |name: &str, default: &str| -> Vec<String> {
        std::env::var(name)
            .unwrap_or_else(|_| default.to_string())
            .split(',')
            .map(|s| s.trim().to_string())
            .filter(|s| !s.is_empty())
            .collect()
    };
    let modes = env_list("HPDC_LEARN_SCALE_MODES", "skills,vs,omp");
    let sizes: Vec<usize> = env_list("HPDC_LEARN_SCALE_SIZES", "100,300,1000")
        .iter()
        .filter_map(|s| s.parse().ok())
        .collect();
    let limit = Duration::from_secs_f64(
        std::env::var("HPDC_LEARN_SCALE_TIMEOUT")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(120.0),
    );
    let dir = std::env::temp_dir().join(format!("hpdc-learn-scale-{}", std::process::id()));
    if std::fs::create_dir_all(&dir).is_err() {
        eprintln!("cannot create {}", dir.display());
        std::process::exit(1);
    }
    println!(
        "{:>6} {:>7} {:>9} {:>8} {:>9} {:>7} {:>8} {:>5} {:>8} {:>6} {:>8} {:>8}  conditions",
        "mode",
        "vars",
        "wall (s)",
        "cpu (s)",
        "peak MiB",
        "reached",
        "episodes",
        "|π|",
        "skills",
        "trajs",
        "steps",
        "samples"
    );
    for &n in &sizes {
        let file = dir.join(format!("r{n}.hpd"));
        let gen = Command::new(BIN)
            .args(["gen", "random", "--vars", &n.to_string(), "--seed", "5"])
            .output();
        match gen {
            Ok(o) if o.status.success() && std::fs::write(&file, &o.stdout).is_ok() => {}
            _ => {
                eprintln!("hpdc gen random --vars {n} failed");
                continue;
            }
        }
        let path = file.to_string_lossy().to_string();
        for mode in &modes {
            let mut args = vec!["run", path.as_str(), "--json"];
            match mode.as_str() {
                "skills" => {}
                "vs" => args.push("--learn-conditions"),
                "omp" => args.extend(["--profile", "paper", "--learn-conditions"]),
                other => {
                    eprintln!("unknown mode `{other}` (skills, vs, omp)");
                    continue;
                }
            }
            let out = dir.join(format!("{mode}-{n}.json"));
            match run(&args, &out, limit) {
                Some(u) => {
                    let what = if u.finished {
                        results(&out)
                    } else {
                        format!("not done in {} CPU s", limit.as_secs())
                    };
                    println!(
                        "{mode:>6} {n:>7} {:>9.2} {:>8.2} {:>9.1} {what}",
                        u.wall_s, u.cpu_s, u.peak_mib
                    );
                }
                None => println!("{mode:>6} {n:>7} could not be run"),
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
