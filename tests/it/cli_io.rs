//! The command line's file and stream safety (issue 15): outputs that are
//! inputs, protections and links, temporary names, device files, closed and
//! full outputs, non-UTF-8 arguments, absurd flag values, the plan DAG,
//! exit codes, `--quiet`/`--verbose`, completions and the manual, `fmt
//! --check` diffs, and `--message-format json` on every command that reads
//! files. Every test runs the binary in a temporary directory.

use crate::bin::{command_in as hpdc, text};
use std::fs;
use std::os::unix::fs::{MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const CRAFTING: &str = include_str!("../../examples/crafting.hpd");
const CRAFTING_EXPERT: &str = include_str!("../../examples/crafting-expert.hpd");

fn run(dir: &Path, args: &[&str]) -> Output {
    hpdc(dir).args(args).output().expect("run hpdc")
}

/// A fresh scratch directory holding the crafting domain and its expert
/// library.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hpdc-cli-io-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    fs::write(dir.join("crafting.hpd"), CRAFTING).unwrap();
    fs::write(dir.join("crafting-expert.hpd"), CRAFTING_EXPERT).unwrap();
    dir
}

fn no_panic(o: &Output) {
    let err = text(&o.stderr);
    assert!(
        o.status.code().is_some() && o.status.code() != Some(101) && !err.contains("panicked"),
        "{:?}\n{err}",
        o.status
    );
}

#[test]
fn export_never_overwrites_an_input() {
    let dir = scratch("export-input");
    fs::write(
        dir.join("lib.hpd"),
        "domain crafting\nuse \"crafting.hpd\"\n",
    )
    .unwrap();
    std::os::unix::fs::symlink("crafting.hpd", dir.join("link.hpd")).unwrap();
    for (args, input) in [
        (
            vec!["run", "crafting.hpd", "--export", "crafting.hpd"],
            "crafting.hpd",
        ),
        (
            vec!["run", "crafting.hpd", "--export", "./crafting.hpd"],
            "crafting.hpd",
        ),
        (
            vec!["run", "crafting.hpd", "--export", "link.hpd"],
            "crafting.hpd",
        ),
        (
            vec![
                "run",
                "crafting.hpd",
                "--skills",
                "lib.hpd",
                "--export",
                "lib.hpd",
            ],
            "lib.hpd",
        ),
        (
            vec!["run", "lib.hpd", "--export", "crafting.hpd"],
            "crafting.hpd",
        ),
    ] {
        let before = fs::read(dir.join(input)).unwrap();
        let o = run(&dir, &args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o.stderr));
        assert!(
            text(&o.stderr).contains("would overwrite the input"),
            "{args:?}"
        );
        assert!(
            !text(&o.stderr).contains("training"),
            "refused before training"
        );
        assert_eq!(fs::read(dir.join(input)).unwrap(), before, "{args:?}");
    }
    // A missing directory is reported before training, not after it.
    let o = run(&dir, &["run", "crafting.hpd", "--export", "nodir/lib.hpd"]);
    assert_eq!(o.status.code(), Some(2));
    let err = text(&o.stderr);
    assert!(
        err.contains("does not exist") && !err.contains("training"),
        "{err}"
    );
    let _ = fs::remove_dir_all(&dir);
}

const MESSY: &str = "domain   d\nstate { x }\nskill a{effect x}\ngoal x\n";
const TIDY: &str = "domain d\nstate { x }\nskill a { effect x }\ngoal x\n";

#[test]
fn fmt_respects_protections_links_owner_and_mode() {
    let dir = scratch("fmt-protect");
    // Read-only: an error, even for root, and the file is untouched.
    let ro = dir.join("ro.hpd");
    fs::write(&ro, MESSY).unwrap();
    fs::set_permissions(&ro, fs::Permissions::from_mode(0o444)).unwrap();
    let o = run(&dir, &["fmt", "ro.hpd"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o.stderr).contains("read-only"), "{}", text(&o.stderr));
    assert_eq!(fs::read_to_string(&ro).unwrap(), MESSY);

    // A symbolic link: its target is formatted, the link stays a link.
    let target = dir.join("target.hpd");
    fs::write(&target, MESSY).unwrap();
    std::os::unix::fs::symlink("target.hpd", dir.join("link.hpd")).unwrap();
    let o = run(&dir, &["fmt", "link.hpd"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(fs::symlink_metadata(dir.join("link.hpd"))
        .unwrap()
        .file_type()
        .is_symlink());
    let formatted = fs::read_to_string(&target).unwrap();
    assert_ne!(formatted, MESSY);
    let again = run(&dir, &["fmt", "--check", "target.hpd"]);
    assert_eq!(again.status.code(), Some(0), "the target is canonical now");

    // Mode 0640 and another owner are kept (root can give a file back).
    let owned = dir.join("owned.hpd");
    fs::write(&owned, MESSY).unwrap();
    fs::set_permissions(&owned, fs::Permissions::from_mode(0o640)).unwrap();
    let root = fs::metadata(&dir).unwrap().uid() == 0
        && std::os::unix::fs::chown(&owned, Some(4321), Some(4322)).is_ok();
    let o = run(&dir, &["fmt", "owned.hpd"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let meta = fs::metadata(&owned).unwrap();
    assert_eq!(meta.permissions().mode() & 0o7777, 0o640);
    if root {
        assert_eq!((meta.uid(), meta.gid()), (4321, 4322), "owner kept");
    }
    assert_ne!(fs::read_to_string(&owned).unwrap(), MESSY);

    // Hard links are refused: a rename would break them.
    let a = dir.join("a.hpd");
    fs::write(&a, MESSY).unwrap();
    fs::hard_link(&a, dir.join("b.hpd")).unwrap();
    let o = run(&dir, &["fmt", "a.hpd"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("hard links"),
        "{}",
        text(&o.stderr)
    );
    assert_eq!(fs::read_to_string(&a).unwrap(), MESSY);
    assert_eq!(fs::metadata(&a).unwrap().nlink(), 2);

    // Other files on the same command line are still formatted.
    let c = dir.join("c.hpd");
    fs::write(&c, MESSY).unwrap();
    let o = run(&dir, &["fmt", "a.hpd", "c.hpd"]);
    assert_eq!(o.status.code(), Some(1));
    assert_ne!(fs::read_to_string(&c).unwrap(), MESSY);
    let _ = fs::remove_dir_all(&dir);
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn temporary_files_are_ours_and_stale_ones_are_cleaned() {
    let dir = scratch("temps");
    let x = dir.join("x.hpd");
    fs::write(&x, MESSY).unwrap();
    let stale = dir.join(".x.hpd.hpdc-AbC123.tmp");
    let fresh = dir.join(".x.hpd.hpdc-ZyX987.tmp");
    let foreign = dir.join(".x.hpd.hpdc-fmt-1.tmp");
    for p in [&stale, &fresh, &foreign] {
        fs::write(p, "not ours to keep?").unwrap();
    }
    let hour_ago = std::time::SystemTime::now() - Duration::from_secs(3600);
    for p in [&stale, &foreign] {
        fs::File::options()
            .write(true)
            .open(p)
            .unwrap()
            .set_modified(hour_ago)
            .unwrap();
    }
    let o = run(&dir, &["fmt", "x.hpd"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(!stale.exists(), "a stale temporary of ours is removed");
    assert!(fresh.exists(), "a recent one may belong to a running hpdc");
    assert!(
        foreign.exists(),
        "a name not of our pattern is never touched"
    );
    assert_eq!(fs::read_to_string(&x).unwrap(), TIDY);
    let left: Vec<String> = names(&dir)
        .into_iter()
        .filter(|n| {
            n.starts_with(".x.hpd.hpdc-")
                && n != ".x.hpd.hpdc-ZyX987.tmp"
                && n != ".x.hpd.hpdc-fmt-1.tmp"
        })
        .collect();
    assert!(left.is_empty(), "no temporary left behind: {left:?}");
    let _ = fs::remove_dir_all(&dir);
}

/// A SIGKILL at any moment leaves the old file or the whole new one.
#[test]
fn sigkill_never_damages_the_original() {
    let dir = scratch("sigkill");
    let out = dir.join("out.hpd");
    let old = "// the old file\n";
    let full = run(&dir, &["gen", "random", "--vars", "20000", "--seed", "3"]);
    assert_eq!(full.status.code(), Some(0));
    for i in 0..8u64 {
        fs::write(&out, old).unwrap();
        let mut child = hpdc(&dir)
            .args([
                "gen", "random", "--vars", "20000", "--seed", "3", "-o", "out.hpd",
            ])
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(5 + 7 * i));
        let _ = child.kill();
        let _ = child.wait();
        let now = fs::read(&out).unwrap();
        assert!(
            now == old.as_bytes() || now == full.stdout,
            "run {i}: the file is neither the old nor the new text ({} bytes)",
            now.len()
        );
    }
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn device_files_are_written_directly_never_replaced() {
    let dir = scratch("devices");
    let o = run(&dir, &["run", "crafting.hpd", "--export", "/dev/null"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let o = run(&dir, &["gen", "random", "--vars", "10", "-o", "/dev/null"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let o = run(&dir, &["fmt", "/dev/null"]);
    assert_eq!(o.status.code(), Some(1), "fmt formats regular files only");
    assert!(text(&o.stderr).contains("not a regular file"));
    let meta = fs::symlink_metadata("/dev/null").unwrap();
    use std::os::unix::fs::FileTypeExt;
    assert!(
        meta.file_type().is_char_device(),
        "/dev/null is still a device"
    );
    let _ = fs::remove_dir_all(&dir);
}

/// Output into a pipe whose reader has gone: exit 141, nothing on stderr.
/// The read end is closed before the program starts, so even its first
/// small write fails (closing it after the start raced with that write).
fn closed_pipe(dir: &Path, args: &[&str]) -> Output {
    // The write end of a pipe whose only reader, `true`, has exited.
    let mut reader = Command::new("true").stdin(Stdio::piped()).spawn().unwrap();
    let writer = reader.stdin.take().unwrap();
    reader.wait().unwrap();
    hpdc(dir)
        .args(args)
        .stdout(Stdio::from(writer))
        .stderr(Stdio::piped())
        .output()
        .unwrap()
}

#[test]
fn closed_and_full_outputs_never_panic_and_never_pass_silently() {
    let dir = scratch("outputs");
    let big = run(&dir, &["gen", "random", "--vars", "3000", "-o", "big.hpd"]);
    assert_eq!(big.status.code(), Some(0));
    fs::write(dir.join("broken.hpd"), "domain d\nskill a { pre x & }\n").unwrap();
    let commands: Vec<Vec<&str>> = vec![
        // Errors are output too: `check`'s JSON diagnostics.
        vec!["check", "broken.hpd", "--message-format", "json"],
        vec!["graph", "big.hpd"],
        vec!["lower", "big.hpd"],
        vec!["plan", "big.hpd"],
        vec!["explain", "big.hpd", "v2999"],
        vec!["run", "crafting.hpd", "--runs", "300", "--json"],
        vec!["gen", "random", "--vars", "3000"],
        vec![
            "bench",
            "--quick",
            "--methods",
            "goal-regression",
            "--domains",
            "crafting",
            "--runs",
            "400",
            "--format",
            "json",
        ],
        vec!["completions", "bash"],
        vec!["man"],
    ];
    for args in &commands {
        let o = closed_pipe(&dir, args);
        no_panic(&o);
        assert_eq!(o.status.code(), Some(141), "{args:?}: {}", text(&o.stderr));
        assert_eq!(text(&o.stderr), "", "{args:?}: quiet");

        let o = hpdc(&dir)
            .args(args)
            .stdout(fs::File::create("/dev/full").unwrap())
            .output()
            .unwrap();
        no_panic(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        let err = text(&o.stderr);
        assert!(
            err.contains("cannot write standard output"),
            "{args:?}: {err}"
        );
        assert_eq!(
            err.lines().filter(|l| l.starts_with("error")).count(),
            1,
            "{err}"
        );
    }
    // stderr full: progress (run, which prints it only with --verbose when
    // not on a terminal) and diagnostics (fmt and check of a broken file).
    for args in [
        vec!["run", "crafting.hpd", "--verbose"],
        vec!["fmt", "broken.hpd"],
        vec!["check", "broken.hpd"],
    ] {
        let o = hpdc(&dir)
            .args(&args)
            .stderr(fs::File::create("/dev/full").unwrap())
            .output()
            .unwrap();
        assert!(
            o.status.code().is_some_and(|c| c != 0 && c != 101),
            "{args:?}: {:?}",
            o.status
        );
    }
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn non_utf8_export_path_is_written_and_shown_lossily() {
    use std::os::unix::ffi::OsStrExt;
    let dir = scratch("non-utf8");
    let name = std::ffi::OsStr::from_bytes(b"lib\xff.hpd");
    let o = hpdc(&dir)
        .args(["run", "crafting.hpd", "--export"])
        .arg(name)
        .output()
        .unwrap();
    no_panic(&o);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let lib = fs::read_to_string(dir.join(name)).unwrap();
    // The header does not depend on the output path, so its odd bytes
    // are nowhere in the file.
    assert!(
        lib.contains(
            "// Regenerate, in this file's folder, as FILE: hpdc run crafting.hpd --seed 0 --export FILE"
        ),
        "{lib}"
    );
    assert!(!lib.contains('\u{FFFD}'), "{lib}");
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn absurd_flag_values_are_usage_errors_naming_the_flag() {
    let dir = scratch("flags");
    let cases: &[(&[&str], &str)] = &[
        (
            &["run", "crafting.hpd", "--runs", "1000000000000"],
            "--runs",
        ),
        (&["run", "crafting.hpd", "--runs", "0"], "--runs"),
        (&["run", "crafting.hpd", "--rec-max", "0"], "--rec-max"),
        (&["run", "crafting.hpd", "--max-steps", "-1"], "--max-steps"),
        (
            &["run", "crafting.hpd", "--train-steps", "99999999999"],
            "--train-steps",
        ),
        (
            &["run", "crafting.hpd", "--gmm-components", "0"],
            "--gmm-components",
        ),
        (
            &["run", "crafting.hpd", "--gmm-components", "100000"],
            "--gmm-components",
        ),
        (
            &["run", "crafting.hpd", "--omp-tolerance", "NaN"],
            "--omp-tolerance",
        ),
        (
            &["run", "crafting.hpd", "--gmm-min-successes", "0"],
            "--gmm-min-successes",
        ),
        (
            &["run", "crafting.hpd", "--explore-drop", "2"],
            "--explore-drop",
        ),
        (
            &["run", "crafting.hpd", "--random-start", "1e307"],
            "--random-start",
        ),
        (
            &["run", "crafting.hpd", "--experiments", "1000000000"],
            "--experiments",
        ),
        (
            &[
                "run",
                "crafting.hpd",
                "--seed",
                "18446744073709551615",
                "--runs",
                "2",
            ],
            "--seed",
        ),
        (&["run", "crafting.hpd", "--seed", "x"], "--seed"),
        (&["plan", "crafting.hpd", "--rec-max", "0"], "--rec-max"),
        (
            &["plan", "crafting.hpd", "--max-steps", "10000000000"],
            "--max-steps",
        ),
        (
            &["gen", "random", "--vars", "18446744073709551615"],
            "--vars",
        ),
        (&["gen", "random", "--vars", "100000000"], "--vars"),
        (&["gen", "random", "--vars", "0"], "--vars"),
        (
            &["gen", "random", "--vars", "2", "--lambda", "1e307"],
            "--lambda",
        ),
        (
            &["gen", "random", "--vars", "2", "--lambda", "-1"],
            "--lambda",
        ),
        (
            &["gen", "random", "--vars", "2", "--noise", "inf"],
            "--noise",
        ),
        (&["bench", "--jobs", "10000"], "--jobs"),
        (&["bench", "--jobs", "0"], "--jobs"),
        (&["bench", "--runs", "0"], "--runs"),
        (&["bench", "--rollout-cap", "0"], "--rollout-cap"),
    ];
    for (args, flag) in cases {
        let start = Instant::now();
        let o = run(&dir, args);
        no_panic(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o.stderr));
        assert!(
            text(&o.stderr).contains(flag),
            "{args:?}: {}",
            text(&o.stderr)
        );
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "{args:?} is refused up front"
        );
    }
    let _ = fs::remove_dir_all(&dir);
}

/// 63 composites, each `plan cK, cK` over the previous: a 2⁶³-line tree,
/// printed as a DAG in a few lines per composite (the paper's planner: the
/// default's search plans over primitives, so it has no composites to
/// print).
#[test]
fn plan_prints_shared_composites_once() {
    let dir = scratch("plan-dag");
    let mut src = String::from("domain deep\nstate { a, b }\nskill s { effect a }\nskill t { pre a  effect b }\nskill c0 { plan s, t }\n");
    for k in 1..63 {
        src.push_str(&format!("skill c{k} {{ plan c{}, c{} }}\n", k - 1, k - 1));
    }
    src.push_str("goal b\n");
    fs::write(dir.join("deep.hpd"), &src).unwrap();
    let start = Instant::now();
    let o = hpdc(&dir)
        .args(["plan", "--profile", "paper", "deep.hpd", "--goal", "b"])
        .output()
        .unwrap();
    no_panic(&o);
    assert!(start.elapsed() < Duration::from_secs(20));
    assert!(o.stdout.len() < 1_000_000, "{} bytes", o.stdout.len());
    let _ = fs::remove_dir_all(&dir);

    // With a library of such composites the expansion is shared: the
    // planner picks k62 (the most recent skill with the goal's effect),
    // each composite is expanded once and its second use refers back.
    let dir = scratch("plan-dag-lib");
    let mut lib = String::from(
        "domain crafting\nuse \"crafting.hpd\"\nskill k0 { plan get_wood, make_stick }\n",
    );
    for k in 1..63 {
        lib.push_str(&format!("skill k{k} {{ plan k{}, k{} }}\n", k - 1, k - 1));
    }
    fs::write(dir.join("lib.hpd"), &lib).unwrap();
    let start = Instant::now();
    let o = run(
        &dir,
        &[
            "plan",
            "--profile",
            "paper",
            "crafting.hpd",
            "--skills",
            "lib.hpd",
            "--goal",
            "wood & stick",
        ],
    );
    no_panic(&o);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(start.elapsed() < Duration::from_secs(20));
    let out = text(&o.stdout);
    assert!(
        out.contains("    k62  [composite: wood & stick]\n"),
        "{out}"
    );
    assert_eq!(out.matches("expanded above").count(), 62, "{out}");
    assert!(out.lines().count() < 200, "{} lines", out.lines().count());
    assert!(out.contains("Flattened plan (2 steps)"), "{out}");
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn plan_exits_3_when_the_goal_is_not_reached() {
    let dir = scratch("plan-exit");
    let o = run(&dir, &["plan", "crafting.hpd", "--max-steps", "2"]);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    assert!(out.contains("NOT reached within 2 steps"), "{out}");
    assert!(
        out.contains("Flattened plan (2 steps)"),
        "--max-steps bounds it: {out}"
    );
    let o = run(&dir, &["plan", "crafting.hpd"]);
    assert_eq!(o.status.code(), Some(0));
    let help = text(&run(&dir, &["plan", "--help"]).stdout);
    assert!(help.contains("3 when it does not"), "{help}");
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn bench_names_the_missing_expert_library_after_the_file() {
    let dir = scratch("bench-expert");
    fs::write(dir.join("bike2.hpd"), CRAFTING).unwrap();
    let o = run(
        &dir,
        &[
            "bench",
            "--quick",
            "--methods",
            "hierarchical-given",
            "--domains",
            "bike2.hpd",
            "--runs",
            "1",
            "--format",
            "csv",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    assert!(out.contains("(bike2-expert.hpd)"), "{out}");
    assert!(!out.contains("bike2.hpd-expert"), "{out}");
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn quiet_and_verbose_on_every_command() {
    let dir = scratch("verbosity");
    fs::write(
        dir.join("warn.hpd"),
        "domain w\nstate { x, y }\nskill a { effect x }\ngoal x\n",
    )
    .unwrap();
    let o = run(&dir, &["run", "crafting.hpd", "--quiet"]);
    assert_eq!(o.status.code(), Some(0));
    assert_eq!(text(&o.stderr), "", "no progress with --quiet");
    assert!(text(&o.stdout).contains("reached"));
    let loud = run(&dir, &["plan", "warn.hpd"]);
    assert!(
        text(&loud.stderr).contains("hpd::constant_variable"),
        "{}",
        text(&loud.stderr)
    );
    let o = run(&dir, &["plan", "warn.hpd", "-q"]);
    assert_eq!(text(&o.stderr), "", "no warnings with --quiet");
    let o = run(
        &dir,
        &[
            "--verbose",
            "run",
            "crafting.hpd",
            "--export",
            "lib.hpd",
            "--json",
        ],
    );
    assert_eq!(o.status.code(), Some(0));
    let err = text(&o.stderr);
    assert!(
        err.contains("note: wrote lib.hpd") && err.contains("training"),
        "{err}"
    );
    for cmd in [
        "check",
        "fmt",
        "lower",
        "plan",
        "run",
        "explain",
        "graph",
        "gen",
        "bench",
        "completions",
        "man",
    ] {
        let o = run(&dir, &[cmd, "--quiet", "--help"]);
        assert_eq!(o.status.code(), Some(0), "{cmd} accepts --quiet");
        let o = run(&dir, &[cmd, "--verbose", "--help"]);
        assert_eq!(o.status.code(), Some(0), "{cmd} accepts --verbose");
    }
    let o = run(&dir, &["run", "crafting.hpd", "-q", "-v"]);
    assert_eq!(o.status.code(), Some(2), "--quiet and --verbose conflict");
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn completions_and_manual() {
    let dir = scratch("docs");
    for shell in ["bash", "zsh", "fish"] {
        let o = run(&dir, &["completions", shell]);
        assert_eq!(o.status.code(), Some(0));
        let s = text(&o.stdout);
        assert!(s.contains("hpdc") && s.contains("export"), "{shell}");
    }
    assert_eq!(run(&dir, &["completions", "tcsh"]).status.code(), Some(2));
    let o = run(&dir, &["man"]);
    assert_eq!(o.status.code(), Some(0));
    assert!(text(&o.stdout).starts_with(".ie") || text(&o.stdout).contains(".TH hpdc"));
    fs::create_dir(dir.join("man")).unwrap();
    let o = run(&dir, &["man", "--out", "man"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    for page in ["hpdc.1", "hpdc-run.1", "hpdc-gen-random.1"] {
        let p = fs::read_to_string(dir.join("man").join(page)).unwrap();
        assert!(p.contains(".TH"), "{page}");
    }
    assert_eq!(
        run(&dir, &["man", "--out", "nowhere"]).status.code(),
        Some(2)
    );
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn fmt_check_prints_a_unified_diff() {
    let dir = scratch("fmt-diff");
    fs::write(dir.join("m.hpd"), MESSY).unwrap();
    let o = run(&dir, &["fmt", "--check", "m.hpd"]);
    assert_eq!(o.status.code(), Some(1));
    let out = text(&o.stdout);
    assert!(out.contains("--- m.hpd\n+++ m.hpd (formatted)\n"), "{out}");
    assert!(
        out.contains("@@") && out.contains("-domain   d\n") && out.contains("+domain d\n"),
        "{out}"
    );
    assert_eq!(fs::read_to_string(dir.join("m.hpd")).unwrap(), MESSY);
    // A CRLF file otherwise canonical: the diff says why it differs.
    fs::write(dir.join("crlf.hpd"), "domain d\r\nstate { a }\r\n").unwrap();
    let o = run(&dir, &["fmt", "--check", "crlf.hpd"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stdout)
            .ends_with("\\ the file's line endings are CRLF; the canonical form's are LF\n"),
        "{}",
        text(&o.stdout)
    );
    let _ = fs::remove_dir_all(&dir);
}

fn json_lines(o: &Output) -> Vec<serde_json::Value> {
    text(&o.stdout)
        .lines()
        .filter(|l| l.starts_with('{'))
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .collect()
}

#[test]
fn message_format_json_on_every_command_that_reads_files() {
    let dir = scratch("json");
    fs::write(dir.join("broken.hpd"), "domain d\nskill a { pre x & }\n").unwrap();
    for args in [
        vec!["check", "broken.hpd"],
        vec!["fmt", "broken.hpd"],
        vec!["lower", "broken.hpd"],
        vec!["plan", "broken.hpd"],
        vec!["run", "broken.hpd"],
        vec!["explain", "broken.hpd", "x"],
        vec!["graph", "broken.hpd"],
        vec!["bench", "--domains", "broken.hpd"],
    ] {
        let mut a = args.clone();
        a.extend(["--message-format", "json"]);
        let o = run(&dir, &a);
        assert_eq!(o.status.code(), Some(1), "{a:?}: {}", text(&o.stderr));
        let lines = json_lines(&o);
        assert!(
            lines
                .iter()
                .any(|v| v["code"] == "hpd::syntax" && v["line"] == 2),
            "{a:?}: {}",
            text(&o.stdout)
        );
    }
    // A file that cannot be read at all is named in the JSON.
    let o = run(&dir, &["fmt", "missing.hpd", "--message-format", "json"]);
    assert_eq!(o.status.code(), Some(1));
    let v = &json_lines(&o)[0];
    assert_eq!(
        (v["code"].as_str(), v["file"].as_str()),
        (Some("hpd::unreadable"), Some("missing.hpd"))
    );
    // Errors about the goal and `pre ?` are diagnostics too.
    let o = run(
        &dir,
        &[
            "run",
            "crafting.hpd",
            "--goal",
            "!wood & wood",
            "--message-format",
            "json",
        ],
    );
    assert_eq!(o.status.code(), Some(1));
    fs::write(
        dir.join("nogoal.hpd"),
        "domain n\nstate { x }\nskill a { effect x }\n",
    )
    .unwrap();
    let o = run(&dir, &["plan", "nogoal.hpd", "--message-format", "json"]);
    assert_eq!(o.status.code(), Some(1));
    let v = &json_lines(&o)[0];
    assert_eq!(v["code"], "hpd::no_goal");
    assert_eq!(v["file"], "nogoal.hpd");
    fs::write(
        dir.join("unknown.hpd"),
        "domain u\nstate { x }\nskill a { pre ?  effect x }\ngoal x\n",
    )
    .unwrap();
    for args in [
        vec!["run", "unknown.hpd"],
        vec!["plan", "unknown.hpd"],
        vec![
            "bench",
            "--quick",
            "--domains",
            "unknown.hpd",
            "--methods",
            "goal-regression",
            "--runs",
            "1",
        ],
    ] {
        let mut a = args.clone();
        a.extend(["--message-format", "json"]);
        let o = run(&dir, &a);
        assert_eq!(o.status.code(), Some(1), "{a:?}: {}", text(&o.stdout));
        let v = &json_lines(&o)[0];
        assert_eq!(v["code"], "hpd::unknown_condition_needs_env", "{a:?}");
        assert_eq!(
            (v["line"].as_u64(), v["file"].as_str()),
            (Some(3), Some("unknown.hpd"))
        );
    }
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn unreachable_goal_is_a_diagnostic_on_the_goal_argument() {
    let dir = scratch("unreachable");
    fs::write(
        dir.join("u.hpd"),
        "domain u\nstate { x, y }\nskill a { effect x }\ngoal x\n",
    )
    .unwrap();
    let o = run(
        &dir,
        &["run", "u.hpd", "--goal", "y", "--message-format", "json"],
    );
    // Exit 3: `run` cannot reach the goal (issue #17, "Bad input").
    assert_eq!(o.status.code(), Some(3));
    let lines = json_lines(&o);
    let v = lines
        .iter()
        .find(|v| v["severity"] == "error")
        .expect("an error");
    assert_eq!(v["code"], "hpd::unreachable_goal");
    assert_eq!(v["file"], "--goal");
    // The report points at the literal as typed, in the text as typed.
    let o = run(
        &dir,
        &[
            "run",
            "u.hpd",
            "--goal",
            "x  &  y",
            "--message-format",
            "json",
        ],
    );
    let lines = json_lines(&o);
    let v = lines
        .iter()
        .find(|v| v["severity"] == "error")
        .expect("an error");
    assert_eq!(
        (v["code"].as_str(), v["column"].as_u64(), &v["span"]),
        (
            Some("hpd::unreachable_goal"),
            Some(7),
            &serde_json::json!({"start": 6, "end": 7})
        ),
        "{v}"
    );
    assert!(v["message"].as_str().unwrap().contains("`x  &  y`"), "{v}");
    // A goal that stops short (`x & `) points at what it stopped after,
    // inside the text as typed (an empty span at its end gets no caret).
    let o = run(
        &dir,
        &["run", "u.hpd", "--goal", "x & ", "--message-format", "json"],
    );
    assert_eq!(o.status.code(), Some(1));
    let lines = json_lines(&o);
    let v = lines
        .iter()
        .find(|v| v["code"] == "hpd::syntax")
        .expect("a syntax error");
    assert_eq!(v["span"], serde_json::json!({"start": 2, "end": 3}), "{v}");
    assert_eq!(
        v["labels"][0]["message"], "expected a variable after this",
        "{v}"
    );
    let o = run(&dir, &["plan", "u.hpd", "--goal", "y"]);
    assert_eq!(o.status.code(), Some(3));
    let err = text(&o.stderr);
    assert!(
        err.contains("hpd::unreachable_goal") && err.contains("--goal"),
        "{err}"
    );
    let _ = fs::remove_dir_all(&dir);
}

/// `println!` and friends panic on a closed or full output: nothing in the
/// crate uses them (tests and benchmarks may). The platform's `exp`, `ln`
/// and kin differ in their last bits between C libraries, so a seeded run
/// would print other bytes elsewhere: the crate calls `hpdc::math` instead
/// (src/math.rs, the one file allowed to name them).
#[test]
fn no_print_macros_or_platform_maths_in_the_crate() {
    const PRINTS: [&str; 5] = ["println!", "eprintln!", "print!(", "eprint!(", "dbg!("];
    const PLATFORM_MATHS: [&str; 14] = [
        ".exp()",
        ".ln()",
        ".log(",
        ".log2()",
        ".log10()",
        ".exp2()",
        ".exp_m1()",
        ".ln_1p()",
        ".powf(",
        ".sin()",
        ".cos()",
        ".tan()",
        ".tanh()",
        ".cbrt()",
    ];
    let mut todo = vec![Path::new(env!("CARGO_MANIFEST_DIR")).join("src")];
    let mut offenders = Vec::new();
    while let Some(dir) = todo.pop() {
        for entry in fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                todo.push(path);
                continue;
            }
            if path.extension().is_none_or(|e| e != "rs") {
                continue;
            }
            for (i, line) in fs::read_to_string(&path).unwrap().lines().enumerate() {
                let code = line.split("//").next().unwrap_or("");
                let maths =
                    !path.ends_with("math.rs") && PLATFORM_MATHS.iter().any(|m| code.contains(m));
                if maths || PRINTS.iter().any(|m| code.contains(m)) {
                    offenders.push(format!("{}:{}: {line}", path.display(), i + 1));
                }
            }
        }
    }
    assert!(offenders.is_empty(), "{}", offenders.join("\n"));
}

/// Every command that reads a domain takes the loader's flags (`--root`,
/// `--allow-outside-root`) and the report cap (`--max-diagnostics`,
/// `--all-diagnostics`), and means the same by them as `check`.
#[test]
fn loader_and_report_flags_on_every_command_that_reads_files() {
    let dir = scratch("loader-flags");
    fs::create_dir_all(dir.join("shared")).unwrap();
    fs::create_dir_all(dir.join("proj")).unwrap();
    fs::write(dir.join("shared/vars.hpd"), "domain d\nstate { a }\n").unwrap();
    fs::write(
        dir.join("proj/d.hpd"),
        "domain d\nuse \"../shared/vars.hpd\"\nskill make_a { effect a }\ngoal a\n",
    )
    .unwrap();
    fs::write(
        dir.join("proj/many.hpd"),
        "domain m\nstate { a }\nskill s1 { effect z1 }\nskill s2 { effect z2 }\n\
         skill s3 { effect z3 }\ngoal a\n",
    )
    .unwrap();
    let proj = dir.join("proj");
    let commands = |file: &'static str| -> Vec<Vec<&'static str>> {
        vec![
            vec!["check", file],
            vec!["run", file],
            vec!["plan", file],
            vec!["explain", file, "a"],
            vec!["graph", file],
            vec!["lower", file],
            vec!["env", file],
            vec![
                "bench",
                "--quick",
                "--methods",
                "goal-regression",
                "--runs",
                "1",
                "--domains",
                file,
            ],
        ]
    };
    for args in commands("d.hpd") {
        let mut a = args.clone();
        a.extend(["--message-format", "json"]);
        let o = run(&proj, &a);
        no_panic(&o);
        assert_eq!(o.status.code(), Some(1), "{a:?}");
        assert_eq!(json_lines(&o)[0]["code"], "hpd::use_outside_root", "{a:?}");
        for flags in [&["--allow-outside-root"][..], &["--root", ".."]] {
            let mut a = args.clone();
            a.extend(flags);
            let o = run(&proj, &a);
            assert_eq!(o.status.code(), Some(0), "{a:?}: {}", text(&o.stderr));
        }
    }
    for args in commands("many.hpd") {
        let mut a = args.clone();
        a.extend(["--max-diagnostics", "1"]);
        let o = run(&proj, &a);
        assert_eq!(o.status.code(), Some(1), "{a:?}");
        let err = text(&o.stderr);
        // Three undefined variables, and the goal nothing sets: four
        // errors, one shown.
        assert_eq!(err.matches("  × ").count(), 1, "{a:?}: {err}");
        assert!(err.contains("… and 3 more errors"), "{a:?}: {err}");
        let mut a = args.clone();
        a.push("--all-diagnostics");
        let err = text(&run(&proj, &a).stderr);
        assert_eq!(err.matches("  × ").count(), 4, "{a:?}: {err}");
        assert!(!err.contains("… and"), "{a:?}: {err}");
    }
    let _ = fs::remove_dir_all(&dir);
}

/// Progress: nothing when piped (cli.md: nothing per step or goal unless
/// --verbose), a line per curriculum goal with --verbose.
#[test]
fn progress_is_silent_when_piped_unless_verbose() {
    let dir = scratch("progress");
    let o = run(&dir, &["run", "crafting.hpd"]);
    assert_eq!(o.status.code(), Some(0));
    assert_eq!(text(&o.stderr), "");
    let o = run(&dir, &["run", "crafting.hpd", "--verbose"]);
    let err = text(&o.stderr);
    assert_eq!(
        err.lines()
            .filter(|l| l.starts_with("training: curriculum goal "))
            .count(),
        8,
        "{err}"
    );
    assert!(err.contains("training done after"), "{err}");
    let o = run(&dir, &["run", "crafting.hpd", "--runs", "2", "--verbose"]);
    let err = text(&o.stderr);
    assert!(
        err.contains("seed 1: training: curriculum goal 8/8"),
        "{err}"
    );
    assert!(err.contains("run with seed 0 done"), "{err}");
    let _ = fs::remove_dir_all(&dir);
}
