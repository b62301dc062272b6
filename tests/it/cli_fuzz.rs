//! A fuzzing pass over the command line (issue 15's "done when"): every
//! subcommand with random flag values (zero, negative, huge, non-numeric,
//! non-UTF-8, ordinary) and random files, into random outputs (a pipe read
//! to the end, a pipe closed at once or after N bytes as `| head -c N`
//! does, `/dev/full`, `/dev/null`; stderr to a pipe or `/dev/full`; stdin
//! closed or empty), each invocation with a timeout. It flags panics (exit
//! 101 or "panicked"), deaths by a signal (aborts, stack overflows), hangs,
//! and a full stdout that a command which always prints reported as
//! success.
//!
//! `cargo test` runs it for a few seconds. A long run against a release
//! build:
//!
//! ```sh
//! cargo build --release
//! HPDC_BIN=target/release/hpdc HPDC_CLI_FUZZ_SECS=600 HPDC_CLI_FUZZ_SEED=1 \
//!     cargo test --release --test it cli_fuzz -- --nocapture
//! ```
//!
//! Values are drawn so that an accepted one finishes quickly (ordinary
//! values are small; huge ones are far outside every flag's range): a
//! timeout means a hang or an unbounded command, never a slow valid run.

use std::ffi::OsString;
use std::fs;
use std::io::Read;
use std::os::unix::ffi::OsStringExt;
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// xorshift64*: the harness's own generator, seeded, so a finding can be
/// replayed with the same seed.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn chance(&mut self, percent: u64) -> bool {
        self.next() % 100 < percent
    }
    fn pick<'a, T>(&mut self, xs: &'a [T]) -> &'a T {
        &xs[self.below(xs.len())]
    }
}

/// What a flag takes.
#[derive(Clone, Copy)]
enum Kind {
    Bool,
    Int,
    Float,
    File,
    Goal,
    /// An `--env` command: the binary serving one of the domains.
    Env,
    Word(&'static [&'static str]),
}

use Kind::*;

/// A subcommand, its positionals and its flags.
type Spec = (&'static str, Vec<Kind>, Vec<(&'static str, Kind)>);

/// Every subcommand.
fn spec() -> Vec<Spec> {
    let common = |mut v: Vec<(&'static str, Kind)>| {
        v.extend([
            ("--quiet", Bool),
            ("--verbose", Bool),
            ("--message-format", Word(&["human", "json", "xml"])),
        ]);
        v
    };
    // Every command that reads files: the report cap and the loader's
    // options.
    let reads = move |mut v: Vec<(&'static str, Kind)>| {
        v.extend([
            ("--max-diagnostics", Int),
            ("--all-diagnostics", Bool),
            ("--root", File),
            ("--allow-outside-root", Bool),
        ]);
        common(v)
    };
    vec![
        ("check", vec![File], reads(vec![])),
        (
            "fmt",
            vec![File],
            common(vec![
                ("--check", Bool),
                ("--max-diagnostics", Int),
                ("--all-diagnostics", Bool),
            ]),
        ),
        (
            "env",
            vec![File],
            // `--listen` with a valid address serves forever: only the
            // ones that cannot be bound.
            reads(vec![
                ("--seed", Int),
                ("--state-bits", Bool),
                ("--listen", Word(&["nope", "256.0.0.1:1", ""])),
            ]),
        ),
        (
            "lower",
            vec![File],
            reads(vec![("--skills", File), ("--emit", Word(&["json", "dot"]))]),
        ),
        (
            "plan",
            vec![File],
            reads(vec![
                ("--goal", Goal),
                ("--skills", File),
                ("--rec-max", Int),
                ("--seed", Int),
                ("--max-steps", Int),
            ]),
        ),
        (
            "run",
            vec![File],
            reads(vec![
                ("--goal", Goal),
                ("--skills", File),
                ("--no-learn-skills", Bool),
                ("--learn-conditions", Bool),
                (
                    "--condition-learner",
                    Word(&["omp-gmm", "version-space", "nope"]),
                ),
                ("--gmm-components", Int),
                ("--omp-tolerance", Float),
                ("--gmm-min-successes", Int),
                ("--every-sample", Bool),
                ("--label-noise", Float),
                ("--explore-drop", Float),
                ("--success-rule", Word(&["contains", "exact"])),
                ("--fresh-plan", Bool),
                ("--self-sufficient", Bool),
                ("--check-conditions", Bool),
                ("--explore", Word(&["random", "active", "probe"])),
                ("--tight-refinement", Bool),
                ("--probe-order", Word(&["random", "fewest-successes"])),
                ("--random-start", Float),
                ("--experiments", Int),
                ("--export", File),
                ("--seed", Int),
                ("--rec-max", Int),
                ("--max-steps", Int),
                ("--train-steps", Int),
                ("--runs", Int),
                ("--json", Bool),
                ("--env", Env),
                (
                    "--env",
                    Word(&[
                        "hpdc-no-such-env",
                        "",
                        "tcp://nowhere",
                        "tcp://127.0.0.1:1",
                        "sh -c 'x",
                    ]),
                ),
                ("--env-timeout", Float),
                ("--env-log", File),
                (
                    "--profile",
                    Word(&["paper", "hpdc", "reference", "fast", ""]),
                ),
                ("--choice", Word(&["indexed", "keyed", "nope"])),
                ("--tight-refinement=off", Bool),
                ("--check-conditions=on", Bool),
                ("--fresh-plan=maybe", Bool),
                ("--export-stats", Bool),
                ("--plan-out", File),
                ("--checkpoint", File),
                ("--resume", File),
                ("--log", File),
            ]),
        ),
        (
            "diff",
            vec![File, File],
            reads(vec![
                ("--format", Word(&["human", "markdown", "json", "xml"])),
                ("--json", Bool),
            ]),
        ),
        (
            "learn",
            vec![File],
            reads(vec![
                ("--from", File),
                (
                    "--condition-learner",
                    Word(&["omp-gmm", "version-space", "nope"]),
                ),
                ("--no-learn-skills", Bool),
                ("--seed", Int),
                ("--export", File),
                ("--json", Bool),
            ]),
        ),
        (
            "import",
            vec![Word(&["pddl", "hddl", "strips"]), File, File],
            common(vec![
                ("-o", File),
                ("--curriculum", Word(&["goals", "none", "all"])),
            ]),
        ),
        (
            "export",
            vec![Word(&["pddl", "hddl", "json"]), File],
            common(vec![("-o", File), ("--skills", File), ("--goal", Goal)]),
        ),
        ("lsp", vec![], common(vec![])),
        ("explain", vec![File, Goal], reads(vec![("--skills", File)])),
        ("graph", vec![File], reads(vec![("--skills", File)])),
        (
            "gen",
            vec![Word(&["random"])],
            common(vec![
                ("--vars", Int),
                ("--lambda", Float),
                ("--noise", Float),
                ("--semantics", Word(&["all", "any", "some"])),
                ("--seed", Int),
                ("--output", File),
            ]),
        ),
        (
            "bench",
            vec![],
            reads(vec![
                (
                    "--domains",
                    Word(&["crafting", "drawer", "nope", "crafting.hpd", "broken.hpd"]),
                ),
                (
                    "--methods",
                    Word(&["goal-regression", "hierarchical-given", "mcts-100", "nope"]),
                ),
                ("--runs", Int),
                ("--jobs", Int),
                ("--format", Word(&["table", "csv", "json"])),
                ("--seed", Int),
                ("--reference-q", Bool),
                ("--rollout-cap", Int),
            ]),
        ),
        (
            "completions",
            vec![Word(&["bash", "zsh", "fish", "tcsh"])],
            common(vec![]),
        ),
        ("man", vec![], common(vec![("--out", File)])),
    ]
}

/// Commands that always print a result on stdout when they succeed.
fn always_prints(args: &[OsString]) -> bool {
    let has = |f: &str| args.iter().any(|a| a == f);
    match args[0].to_str() {
        Some("plan" | "lower" | "explain" | "graph" | "completions" | "run" | "bench") => true,
        Some("gen") => !has("--output"),
        Some("man") => !has("--out"),
        _ => false,
    }
}

fn bytes(s: impl AsRef<std::ffi::OsStr>) -> OsString {
    s.as_ref().to_owned()
}

fn int(rng: &mut Rng) -> OsString {
    let v: &[&str] = &[
        "0",
        "1",
        "2",
        "3",
        "5",
        "-1",
        "-9223372036854775808",
        "18446744073709551615",
        "18446744073709551616",
        "1000000000000",
        "4294967296",
        "1e3",
        "abc",
        "",
        " 3",
        "0x10",
    ];
    if rng.chance(40) {
        bytes(rng.below(6).to_string())
    } else if rng.chance(5) {
        OsString::from_vec(b"1\xff".to_vec())
    } else {
        bytes(rng.pick(v))
    }
}

fn float(rng: &mut Rng) -> OsString {
    let v: &[&str] = &[
        "0", "0.5", "1", "2", "-0.1", "-1", "1e307", "1e-320", "NaN", "inf", "-inf", "abc", "",
        "1.5", "1000", "1001",
    ];
    if rng.chance(5) {
        OsString::from_vec(b"0.\xff".to_vec())
    } else {
        bytes(rng.pick(v))
    }
}

fn goal(rng: &mut Rng) -> OsString {
    let v: &[&str] = &[
        "necklace",
        "wood & !wood",
        "!wood",
        "stick & stone",
        "nope",
        "",
        "&",
        "(",
        "wood |",
        "drawer_closed",
        "v5",
    ];
    if rng.chance(5) {
        OsString::from_vec(b"wo\xffod".to_vec())
    } else {
        bytes(rng.pick(v))
    }
}

/// Files the harness sets up; some paths are outputs, some are traps.
fn file(rng: &mut Rng, dir: &Path) -> OsString {
    let v: &[&str] = &[
        "crafting.hpd",
        "crafting.hpd",
        "drawer.hpd",
        "crafting-expert.hpd",
        "broken.hpd",
        "latin1.hpd",
        "unknown.hpd",
        "nogoal.hpd",
        "big.hpd",
        "missing.hpd",
        "subdir",
        "/dev/null",
        "/dev/full",
        "-",
        "nodir/out.hpd",
        "out.hpd",
        "link.hpd",
        "ro.hpd",
    ];
    if rng.chance(4) {
        let mut p = dir.as_os_str().to_owned().into_vec();
        p.extend_from_slice(b"/out\xff.hpd");
        return OsString::from_vec(p);
    }
    bytes(rng.pick(v))
}

fn value(rng: &mut Rng, kind: Kind, dir: &Path) -> Option<OsString> {
    Some(match kind {
        Bool => return None,
        Int => int(rng),
        Float => float(rng),
        File => file(rng, dir),
        Goal => goal(rng),
        Env => {
            let mut cmd = bin().into_os_string();
            cmd.push(" env ");
            cmd.push(rng.pick(&["drawer.hpd", "crafting.hpd", "unknown.hpd"]));
            cmd
        }
        Word(ws) => bytes(rng.pick(ws)),
    })
}

fn invocation(rng: &mut Rng, dir: &Path) -> Vec<OsString> {
    let spec = spec();
    let (name, positionals, flags) = rng.pick(&spec);
    let mut args = vec![bytes(name)];
    for &p in positionals {
        if rng.chance(95) {
            args.extend(value(rng, p, dir));
        }
    }
    if *name == "bench" {
        // The full table takes minutes by design: always the smoke size, on
        // the small domains, with a fast method (flags below may add more;
        // these lists accumulate).
        for a in [
            "--quick",
            "--domains",
            "drawer",
            "--methods",
            "goal-regression",
        ] {
            args.push(bytes(a));
        }
    }
    let count = rng.below(5);
    for _ in 0..count {
        let (flag, kind) = *rng.pick(flags);
        args.push(bytes(flag));
        args.extend(value(rng, kind, dir));
    }
    if *name == "run" {
        // Training on the 500-variable domain is valid and takes minutes
        // (omp-gmm's refits cost variables², version-space's curriculum
        // has 216 goals): a timeout there would be no finding.
        for a in args.iter_mut().filter(|a| *a == "big.hpd") {
            *a = bytes("drawer.hpd");
        }
    }
    args
}

/// Where stdout goes.
#[derive(Debug, Clone, Copy)]
enum Sink {
    ReadAll,
    CloseAt(usize),
    Full,
    Null,
}

fn set_up(dir: &Path) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
    for f in ["crafting.hpd", "crafting-expert.hpd", "drawer.hpd"] {
        fs::copy(root.join(f), dir.join(f)).unwrap();
    }
    fs::write(dir.join("broken.hpd"), "domain d\nskill a { pre x & }\n").unwrap();
    fs::write(dir.join("latin1.hpd"), b"domain caf\xe9\n").unwrap();
    fs::write(
        dir.join("unknown.hpd"),
        "domain u\nstate { x }\nskill a { pre ?  effect x }\ngoal x\n",
    )
    .unwrap();
    fs::write(
        dir.join("nogoal.hpd"),
        "domain n\nstate { x }\nskill a { effect x }\n",
    )
    .unwrap();
    let _ = fs::create_dir(dir.join("subdir"));
    let _ = std::os::unix::fs::symlink("crafting.hpd", dir.join("link.hpd"));
}

/// Restore the files an invocation may legitimately have changed (an
/// `--export` or `-o` may name any of them).
fn restore(dir: &Path, big: &[u8]) {
    set_up(dir);
    fs::write(dir.join("big.hpd"), big).unwrap();
    let ro = dir.join("ro.hpd");
    let _ = fs::remove_file(&ro);
    fs::write(
        &ro,
        "domain   r\nstate { x }\nskill a { effect x }\ngoal x\n",
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt;
    fs::set_permissions(&ro, fs::Permissions::from_mode(0o444)).unwrap();
}

fn wait(child: &mut Child, timeout: Duration) -> Option<std::process::ExitStatus> {
    let start = Instant::now();
    loop {
        if let Ok(Some(s)) = child.try_wait() {
            return Some(s);
        }
        if start.elapsed() > timeout {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Run one invocation; a finding as text, or `None`.
fn one(
    bin: &Path,
    dir: &Path,
    args: &[OsString],
    sink: Sink,
    full_stderr: bool,
    timeout: Duration,
) -> Option<String> {
    let mut cmd = Command::new(bin);
    cmd.args(args).current_dir(dir).env("NO_COLOR", "1");
    cmd.stdin(Stdio::null());
    match sink {
        Sink::ReadAll | Sink::CloseAt(_) => cmd.stdout(Stdio::piped()),
        Sink::Full => cmd.stdout(fs::File::create("/dev/full").unwrap()),
        Sink::Null => cmd.stdout(Stdio::null()),
    };
    if full_stderr {
        cmd.stderr(fs::File::create("/dev/full").unwrap());
    } else {
        cmd.stderr(Stdio::piped());
    }
    let mut child = cmd.spawn().unwrap();
    let out = child.stdout.take().map(|mut o| {
        std::thread::spawn(move || {
            let mut seen = 0usize;
            let mut buf = [0u8; 8192];
            loop {
                if let Sink::CloseAt(n) = sink {
                    if seen >= n {
                        return; // drops the pipe: the reader has gone
                    }
                }
                match o.read(&mut buf) {
                    Ok(0) | Err(_) => return,
                    Ok(k) => seen += k,
                }
            }
        })
    });
    let err = child.stderr.take().map(|mut e| {
        std::thread::spawn(move || {
            let mut s = Vec::new();
            let _ = e.read_to_end(&mut s);
            String::from_utf8_lossy(&s).into_owned()
        })
    });
    let status = wait(&mut child, timeout);
    if let Some(h) = out {
        let _ = h.join();
    }
    let stderr = err.and_then(|h| h.join().ok()).unwrap_or_default();
    let shown = format!("{args:?} stdout={sink:?} stderr_full={full_stderr}");
    let Some(status) = status else {
        return Some(format!("HANG (> {timeout:?}): {shown}"));
    };
    if let Some(sig) = status.signal() {
        return Some(format!("SIGNAL {sig}: {shown}\n{stderr}"));
    }
    if status.code() == Some(101) || stderr.contains("panicked") {
        return Some(format!("PANIC: {shown}\n{stderr}"));
    }
    if matches!(sink, Sink::Full) && status.code() == Some(0) && always_prints(args) {
        return Some(format!("SILENT SUCCESS on a full stdout: {shown}"));
    }
    None
}

/// The binary under test, as an absolute path (invocations run in the
/// scratch folder, and `--env` commands name it).
fn bin() -> PathBuf {
    let bin = std::env::var_os("HPDC_BIN")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_hpdc")));
    fs::canonicalize(&bin).unwrap_or(bin)
}

/// Run invocations for `secs` seconds; returns (count, findings).
fn fuzz(secs: u64, seed: u64) -> (usize, Vec<String>) {
    let bin = bin();
    let dir = std::env::temp_dir().join(format!("hpdc-cli-fuzz-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    set_up(&dir);
    // Big enough that its graph and IR overflow a pipe's buffer (so a
    // closed pipe is met mid-write); small enough that omp-gmm's dense
    // variables² tables per primitive (a known limit, ARCHITECTURE.md)
    // stay within memory.
    let big = Command::new(&bin)
        .args(["gen", "random", "--vars", "500", "--seed", "5"])
        .output()
        .unwrap()
        .stdout;
    let mut rng = Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1);
    let deadline = Instant::now() + Duration::from_secs(secs);
    let timeout = Duration::from_secs(
        std::env::var("HPDC_CLI_FUZZ_TIMEOUT")
            .ok()
            .and_then(|t| t.parse().ok())
            .unwrap_or(30),
    );
    let (mut count, mut findings) = (0, Vec::new());
    while Instant::now() < deadline {
        restore(&dir, &big);
        let args = invocation(&mut rng, &dir);
        let sink = match rng.below(10) {
            0..=3 => Sink::ReadAll,
            4 => Sink::CloseAt(0),
            5 | 6 => Sink::CloseAt(rng.below(4096)),
            7 | 8 => Sink::Full,
            _ => Sink::Null,
        };
        let full_stderr = rng.chance(15);
        count += 1;
        if let Some(f) = one(&bin, &dir, &args, sink, full_stderr, timeout) {
            eprintln!("{f}");
            findings.push(f);
        }
    }
    let _ = fs::remove_dir_all(&dir);
    (count, findings)
}

#[test]
fn command_line_fuzz() {
    let secs = std::env::var("HPDC_CLI_FUZZ_SECS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(4);
    let seed = std::env::var("HPDC_CLI_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    let (count, findings) = fuzz(secs, seed);
    eprintln!(
        "cli fuzz: {count} invocations in {secs} s (seed {seed}), {} findings",
        findings.len()
    );
    assert!(count > 0);
    assert!(
        findings.is_empty(),
        "{} findings:\n{}",
        findings.len(),
        findings.join("\n")
    );
}
