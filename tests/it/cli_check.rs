//! `hpdc check` as a user runs it: bad inputs give a diagnostic naming the
//! offending text and exit 1, never a panic; a large valid file exits 0;
//! JSON lines parse and carry the documented fields.
//!
//! Human output wraps at the terminal's width, so every command here runs
//! with `COLUMNS=100` inside its scratch folder and names files relative to
//! it: what a test reads does not depend on where the checkout is.

use crate::bin::{output as hpdc, output_in as hpdc_in};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

#[path = "../../benches/support/domain_gen.rs"]
mod domain_gen;

/// A scratch folder of its own per test (tests run in parallel).
fn scratch(test: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("cli_check")
        .join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("tmp dir");
    dir
}

fn tmp(name: &str, bytes: &[u8]) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cli_check");
    std::fs::create_dir_all(&dir).expect("tmp dir");
    let p = dir.join(name);
    std::fs::write(&p, bytes).expect("write fixture");
    p
}

fn write(dir: &Path, name: &str, bytes: impl AsRef<[u8]>) {
    let p = dir.join(name);
    if let Some(parent) = p.parent() {
        std::fs::create_dir_all(parent).expect("folder");
    }
    std::fs::write(p, bytes).expect("write fixture");
}

fn json_lines(o: &Output) -> Vec<serde_json::Value> {
    String::from_utf8_lossy(&o.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).expect("one JSON object per line"))
        .collect()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn assert_no_panic(o: &Output) {
    let e = stderr(o);
    assert!(!e.contains("panicked"), "hpdc panicked:\n{e}");
}

#[test]
fn not_utf8_names_the_offset() {
    let dir = scratch("not_utf8");
    write(&dir, "latin1.hpd", b"domain d\nstate { caf\xe9 }\n");
    let o = hpdc_in(&dir, &["check", "latin1.hpd"]);
    assert_no_panic(&o);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(e.contains("hpd::not_utf8"), "{e}");
    assert!(e.contains("byte 0xE9 at offset 20"), "{e}");
    // The same from JSON, whatever the width.
    let o = hpdc_in(&dir, &["check", "--message-format", "json", "latin1.hpd"]);
    let v = json_lines(&o);
    assert_eq!(v[0]["code"], "hpd::not_utf8");
    assert_eq!(v[0]["span"]["start"], 20);
}

#[test]
fn empty_file_lacks_a_domain() {
    let p = tmp("empty.hpd", b"");
    let o = hpdc(&["check", p.to_str().unwrap()]);
    assert_no_panic(&o);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("hpd::missing_domain"), "{}", stderr(&o));
}

#[test]
fn missing_file_and_directory() {
    let o = hpdc(&["check", "no/such/file.hpd"]);
    assert_no_panic(&o);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.contains("cannot read `no/such/file.hpd`: no such file"),
        "{e}"
    );

    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    let o = hpdc(&["check", dir.to_str().unwrap()]);
    assert_no_panic(&o);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("it is a directory"), "{}", stderr(&o));
}

#[test]
fn deep_nesting_is_a_diagnostic_not_a_crash() {
    let depth = 10_000;
    let src = format!(
        "domain d\nstate {{ a }}\nskill s {{ pre {}a{} effect a }}\n",
        "(".repeat(depth),
        ")".repeat(depth)
    );
    let p = tmp("deep.hpd", src.as_bytes());
    let o = hpdc(&["check", p.to_str().unwrap()]);
    assert_no_panic(&o);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("nest"), "{}", stderr(&o));
}

#[test]
fn a_hundred_thousand_skills_check_clean() {
    let p = tmp("large.hpd", domain_gen::domain(100_000, 100_000).as_bytes());
    let o = hpdc(&["check", p.to_str().unwrap()]);
    assert_no_panic(&o);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(o.stdout.is_empty() && o.stderr.is_empty(), "{}", stderr(&o));
}

#[test]
fn json_lines_parse_with_every_field() {
    let p = tmp(
        "two_errors.hpd",
        b"domain d\nstate { wood }\nskill a { pre wodo effect wood }\nskill b { }\n",
    );
    let o = hpdc(&["check", "--message-format", "json", p.to_str().unwrap()]);
    assert_no_panic(&o);
    assert_eq!(o.status.code(), Some(1));
    let out = String::from_utf8(o.stdout).expect("utf-8 json");
    let lines: Vec<serde_json::Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).expect("one JSON object per line"))
        .collect();
    assert_eq!(lines.len(), 2, "{out}");
    for v in &lines {
        for field in [
            "code", "severity", "message", "file", "line", "column", "span", "help", "labels",
        ] {
            assert!(v.get(field).is_some(), "{field} missing in {v}");
        }
    }
    assert_eq!(lines[0]["code"], "hpd::undefined_variable");
    assert_eq!(lines[0]["line"], 3);
    assert_eq!(lines[0]["column"], 15);
    assert_eq!(lines[1]["code"], "hpd::missing_effect");
}

#[test]
fn warnings_do_not_fail_and_help_has_an_example() {
    let o = hpdc(&["check", "tests/fixtures/check/warnings.hpd"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).contains("hpd::unused_composite"));
    let o = hpdc(&["check", "--help"]);
    assert_eq!(o.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&o.stdout).contains("hpdc check examples/"));
}

#[test]
fn lower_prints_the_ir() {
    let o = hpdc(&["lower", "tests/fixtures/lower/drawer.hpd", "--emit", "json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json IR");
    assert_eq!(v["name"], "drawer");
    assert_eq!(v["skills"].as_array().map(Vec::len), Some(7));
}

// ------------------------------------------------------------ issue 15

/// A line of 4,000 skills (84 KB): diagnostics at columns past 65,535
/// render (miette panicked there), cut around their labels; at most 50
/// are shown, then a count of the rest and the summary.
#[test]
fn long_lines_render_cut_and_capped() {
    let dir = scratch("long_lines");
    let line = "skill s { effect a } ".repeat(4000);
    write(
        &dir,
        "long.hpd",
        format!("domain d\nstate {{ a }}\n{line}skill t {{ effect zz }}\n"),
    );
    let o = hpdc_in(&dir, &["check", "long.hpd"]);
    assert_no_panic(&o);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert_eq!(
        e.matches("hpd::duplicate_skill").count(),
        50,
        "{}",
        &e[..2000.min(e.len())]
    );
    // 3,999 duplicates of `s` and the undefined `zz`.
    assert!(
        e.contains("… and 3950 more errors (use --max-diagnostics N or --all-diagnostics"),
        "{}",
        &e[e.len().saturating_sub(600)..]
    );
    assert!(
        e.trim_end().ends_with("error: 4000 errors in 1 file"),
        "{}",
        &e[e.len().saturating_sub(300)..]
    );
    // No line of the report is much longer than the window around a label.
    assert!(e.lines().all(|l| l.chars().count() < 1000));
    // The last diagnostic, `zz` at column 84,018, with --all-diagnostics.
    let o = hpdc_in(&dir, &["check", "--all-diagnostics", "long.hpd"]);
    assert_no_panic(&o);
    let e = stderr(&o);
    assert_eq!(e.matches("hpd::duplicate_skill").count(), 3999);
    assert!(
        e.contains("long.hpd:3:84018"),
        "{}",
        &e[e.len().saturating_sub(1500)..]
    );
    assert!(e.contains("undefined variable `zz`"));
    let o = hpdc_in(&dir, &["check", "--max-diagnostics", "3", "long.hpd"]);
    assert_eq!(stderr(&o).matches("hpd::duplicate_skill").count(), 3);
    // JSON is never capped.
    let o = hpdc_in(&dir, &["check", "--message-format", "json", "long.hpd"]);
    assert_eq!(json_lines(&o).len(), 4000);
}

/// The cases of the issue that took 87 s and 8 GB, and 23 s: the human
/// report of each is small (50 reports) and quick, and JSON has them all.
#[test]
fn many_diagnostics_on_one_line_stream_and_stop_at_fifty() {
    let dir = scratch("many");
    let vars: Vec<String> = (0..100_000).map(|i| format!("v{i}")).collect();
    write(
        &dir,
        "unused.hpd",
        format!("domain d\nstate {{ {} }}\n", vars.join(", ")),
    );
    write(
        &dir,
        "skills.hpd",
        format!("domain d\n{}\n", "skill s { ".repeat(8000)),
    );
    let o = hpdc_in(&dir, &["check", "unused.hpd"]);
    assert_no_panic(&o);
    assert_eq!(o.status.code(), Some(0), "warnings only");
    let e = stderr(&o);
    assert_eq!(e.matches("hpd::constant_variable").count(), 50);
    assert!(e.contains("… and 99950 more warnings"));
    assert!(e.trim_end().ends_with("warning: 100000 warnings in 1 file"));
    assert!(e.len() < 100_000, "{} bytes", e.len());
    let o = hpdc_in(&dir, &["check", "skills.hpd"]);
    assert_no_panic(&o);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).len() < 100_000);
    let o = hpdc_in(&dir, &["check", "--message-format", "json", "unused.hpd"]);
    assert_eq!(json_lines(&o).len(), 100_000);
}

/// ESC and BEL in a comment and in a `use` path are shown as control
/// pictures, never written to the terminal.
#[test]
fn control_bytes_are_escaped() {
    let dir = scratch("control");
    write(
        &dir,
        "ctl.hpd",
        b"domain d\nstate { a }\nskill s { effect b } // \x1b]0;PWNED\x07\x1b[2J\nuse \"x\x1b[31m.hpd\"\n",
    );
    let o = hpdc_in(&dir, &["check", "ctl.hpd"]);
    assert_no_panic(&o);
    let e = stderr(&o);
    assert!(!e.contains('\x1b') && !e.contains('\x07'), "{e:?}");
    assert!(e.contains("// ␛]0;PWNED␇␛[2J"), "{e}");
    assert!(e.contains("cannot read `x␛[31m.hpd`"), "{e}");
}

#[test]
fn a_byte_order_mark_is_accepted_and_empty_no_color_is_unset() {
    let dir = scratch("bom");
    write(
        &dir,
        "bom.hpd",
        "\u{feff}domain d\nstate { a }\nskill s { effect a }\ngoal a\n",
    );
    let o = hpdc_in(&dir, &["check", "bom.hpd"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(o.stderr.is_empty(), "{}", stderr(&o));
    // `NO_COLOR=` (empty) is unset; output that is not a terminal still has
    // no colour, so the report is the same as with NO_COLOR=1.
    write(
        &dir,
        "bad.hpd",
        "domain d\nstate { a }\nskill s { effect b }\n",
    );
    let plain = hpdc_in(&dir, &["check", "bad.hpd"]);
    let empty = crate::bin::command()
        .args(["check", "bad.hpd"])
        .current_dir(&dir)
        .env("NO_COLOR", "")
        .env("COLUMNS", "100")
        .output()
        .expect("run hpdc");
    assert_eq!(stderr(&empty), stderr(&plain));
}

/// Without an `hpdc.toml`, a file below the current directory has it as
/// its root: `run domains/d.hpd --export libs/l.hpd` writes `use
/// "../domains/d.hpd"`, and `check libs/l.hpd` from the same folder reads
/// it back (the outsider's audit: it was `hpd::use_outside_root`). From
/// inside `libs/` the rule still holds. The scratch folder is outside this
/// checkout, whose own hpdc.toml would be the root.
#[test]
fn an_export_rechecks_from_the_folder_it_was_made_in() {
    let dir = std::env::temp_dir().join(format!("hpdc-cwd-root-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    if dir.ancestors().any(|d| d.join("hpdc.toml").is_file()) {
        panic!("{} is inside a marked project", dir.display());
    }
    write(
        &dir,
        "domains/d.hpd",
        "domain d\nstate { a, b }\nskill sa { effect a }\nskill sb { pre a effect b }\n\
         curriculum { a, b }\ngoal b\n",
    );
    std::fs::create_dir_all(dir.join("libs")).expect("libs");
    let o = hpdc_in(&dir, &["run", "domains/d.hpd", "--export", "libs/l.hpd"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let lib = std::fs::read_to_string(dir.join("libs/l.hpd")).expect("export");
    assert!(lib.contains("use \"../domains/d.hpd\""), "{lib}");
    let o = hpdc_in(&dir, &["check", "libs/l.hpd"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = hpdc_in(
        &dir.join("libs"),
        &["check", "--message-format", "json", "l.hpd"],
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert_eq!(json_lines(&o)[0]["code"], "hpd::use_outside_root");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `use` stays inside the project root: the nearest folder at or above
/// the checked file's with an `hpdc.toml` (else the file's folder; see
/// `check::load`'s unit test), or `--root`; leaving it needs
/// `--allow-outside-root`, and a file that is not `.hpd` is never read (so
/// nothing of it is quoted).
#[test]
fn use_stays_inside_the_project_root() {
    let dir = scratch("root");
    write(
        &dir,
        "secret/id_ed25519",
        "-----BEGIN OPENSSH PRIVATE KEY-----\nAAAA\n",
    );
    write(&dir, "secret/lib.hpd", "domain d\nstate { s }\n");
    write(
        &dir,
        "proj/d.hpd",
        "domain d\nuse \"../secret/lib.hpd\"\nstate { a }\n",
    );
    write(
        &dir,
        "proj/key.hpd",
        "domain d\nuse \"../secret/id_ed25519\"\n",
    );
    // The scratch folder is inside this checkout, whose own hpdc.toml
    // would be the root: mark `proj` as one.
    write(&dir, "proj/hpdc.toml", "");
    let proj = dir.join("proj");
    let o = hpdc_in(&proj, &["check", "--message-format", "json", "d.hpd"]);
    let v = json_lines(&o);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(v[0]["code"], "hpd::use_outside_root", "{v:?}");
    assert_eq!(v[0]["line"], 2);
    // Widened by --root, by a marker above, or allowed by the flag.
    let o = hpdc_in(&proj, &["check", "--root", "..", "d.hpd"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = hpdc_in(&proj, &["check", "--allow-outside-root", "d.hpd"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    std::fs::remove_file(proj.join("hpdc.toml")).expect("remove marker");
    write(&dir, "hpdc.toml", "");
    let o = hpdc_in(&proj, &["check", "d.hpd"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // Inside the root now, but not a .hpd file: not read, not quoted.
    let o = hpdc_in(&proj, &["check", "key.hpd"]);
    let e = stderr(&o);
    assert!(e.contains("hpd::use_not_hpd"), "{e}");
    assert!(!e.contains("OPENSSH") && !e.contains("AAAA"), "{e}");
    let o = hpdc_in(&proj, &["check", "--allow-outside-root", "key.hpd"]);
    assert!(!stderr(&o).contains("OPENSSH"));
}

/// Devices and pipes are not read: `/dev/zero` would allocate without
/// bound, a FIFO or `/dev/stdin` would block forever.
#[cfg(unix)]
#[test]
fn use_of_special_files_is_refused() {
    let dir = scratch("special");
    write(
        &dir,
        "zero.hpd",
        "domain d\nuse \"/dev/zero\"\nuse \"/dev/stdin\"\nuse \"fifo.hpd\"\n",
    );
    let fifo = dir.join("fifo.hpd");
    let made = Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success());
    let o = hpdc_in(
        &dir,
        &[
            "check",
            "--allow-outside-root",
            "--message-format",
            "json",
            "zero.hpd",
        ],
    );
    assert_no_panic(&o);
    assert_eq!(o.status.code(), Some(1));
    let v = json_lines(&o);
    let refused: Vec<&serde_json::Value> = v
        .iter()
        .filter(|d| {
            d["message"].as_str().is_some_and(|m| {
                m.contains("not a regular file") || m.contains("not a `.hpd` file")
            })
        })
        .collect();
    assert_eq!(refused.len(), if made { 3 } else { 2 }, "{v:?}");
    // Named on the command line, too.
    let o = hpdc_in(&dir, &["check", "/dev/zero"]);
    assert!(stderr(&o).contains("not a regular file"), "{}", stderr(&o));
}

/// A chain of 8,000 files, each using the next (5,000 used to be the most
/// the stack allowed).
#[test]
fn a_deep_use_chain_is_walked_without_recursion() {
    let dir = scratch("chain");
    let n = 8000;
    for i in 0..n {
        let next = if i + 1 < n {
            format!("use \"f{}.hpd\"\n", i + 1)
        } else {
            String::new()
        };
        write(
            &dir,
            &format!("f{i}.hpd"),
            format!("domain d\n{next}state {{ v{i} }}\nskill s{i} {{ effect v{i} }}\n"),
        );
    }
    let o = hpdc_in(&dir, &["check", "f0.hpd"]);
    assert_no_panic(&o);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

/// One mistake with `--skills`, one diagnostic, from `run` too.
#[test]
fn library_mistakes_give_one_diagnostic() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = scratch("libraries");
    for f in ["crafting.hpd", "crafting-expert.hpd"] {
        std::fs::copy(root.join("examples").join(f), dir.join(f)).expect("copy example");
    }
    std::fs::copy(dir.join("crafting-expert.hpd"), dir.join("lib_copy.hpd")).expect("copy");
    std::fs::copy(dir.join("crafting.hpd"), dir.join("dom_copy.hpd")).expect("copy");
    for (libs, code) in [
        (
            &["crafting-expert.hpd", "lib_copy.hpd"][..],
            "hpd::library_conflict",
        ),
        (&["dom_copy.hpd"][..], "hpd::library_is_domain"),
    ] {
        let mut args = vec!["run", "crafting.hpd", "--json"];
        for l in libs {
            args.extend(["--skills", l]);
        }
        let o = hpdc_in(&dir, &args);
        assert_no_panic(&o);
        assert_eq!(o.status.code(), Some(1));
        let v = json_lines(&o);
        assert_eq!(v.len(), 1, "{v:?}");
        assert_eq!(v[0]["code"], code);
    }
}

/// `pre ?` passes `check`; `run`, `plan` and `bench` refuse it with a
/// located diagnostic, in human and JSON output alike.
#[test]
fn pre_unknown_needs_an_environment() {
    let dir = scratch("unknown");
    write(
        &dir,
        "bike.hpd",
        "domain bike\nstate { fork, frame, bike }\nskill fit_fork { pre ?  effect fork }\nskill get_frame { effect frame }\nskill build { pre fork & frame  effect bike }\ncurriculum { fork }\ngoal bike\n",
    );
    let o = hpdc_in(&dir, &["check", "bike.hpd"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    for args in [
        &["run", "bike.hpd"][..],
        &["plan", "bike.hpd"],
        &[
            "bench",
            "--quick",
            "--methods",
            "goal-regression",
            "--domains",
            "bike.hpd",
        ],
    ] {
        let o = hpdc_in(&dir, args);
        assert_no_panic(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        let e = stderr(&o);
        assert!(
            e.contains("hpd::unknown_condition_needs_env") && e.contains("bike.hpd:3:22"),
            "{args:?}: {e}"
        );
        assert!(e.contains("--env"), "{e}");
    }
    for args in [
        &["run", "bike.hpd", "--json"][..],
        &[
            "bench",
            "--quick",
            "--methods",
            "goal-regression",
            "--domains",
            "bike.hpd",
            "--format",
            "json",
        ],
    ] {
        let o = hpdc_in(&dir, args);
        let v = json_lines(&o);
        assert_eq!(v.len(), 1, "{args:?}");
        assert_eq!(v[0]["code"], "hpd::unknown_condition_needs_env");
        assert_eq!(
            (v[0]["line"].as_u64(), v[0]["column"].as_u64()),
            (Some(3), Some(22))
        );
    }
}

/// `explain`, `run` and `plan` agree with `check`: a goal whose `!box_open`
/// cannot survive the way to `ready` is unreachable, named with the first
/// missing step, before any episode.
#[test]
fn unreachable_goals_agree_across_commands() {
    let dir = scratch("box");
    write(
        &dir,
        "box.hpd",
        "domain box\nstate { box_open, tool, ready }\nskill open_box  { effect box_open }\nskill take_tool { pre box_open  effect tool }\nskill prepare   { pre tool  effect ready }\ngoal ready\n",
    );
    for cmd in ["explain", "run", "plan"] {
        let args: Vec<&str> = if cmd == "explain" {
            vec![cmd, "box.hpd", "ready & !box_open"]
        } else {
            vec![cmd, "box.hpd", "--goal", "ready & !box_open"]
        };
        let o = hpdc_in(&dir, &args);
        assert_no_panic(&o);
        // `run` and `plan` cannot reach it: exit 3 (issue #17, "Bad
        // input"); `explain` reports an error of its argument.
        let code = if cmd == "explain" { 1 } else { 3 };
        assert_eq!(o.status.code(), Some(code), "{cmd}");
        let e = stderr(&o);
        assert!(e.contains("hpd::unreachable_goal"), "{cmd}: {e}");
        assert!(e.contains("no skill clears `box_open`"), "{cmd}: {e}");
        assert!(
            !String::from_utf8_lossy(&o.stdout).contains("holds at the start"),
            "{cmd}"
        );
    }
    // A goal that is reachable keeps its explanation.
    let o = hpdc_in(&dir, &["explain", "box.hpd", "ready"]);
    assert_eq!(o.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&o.stdout)
        .contains("In order (3 skills): open_box, take_tool, prepare"));
}

#[test]
fn misspelt_keywords_get_a_suggestion() {
    let dir = scratch("keywords");
    write(
        &dir,
        "kw.hpd",
        "domain d\nstate { a }\nskill s { efect a }\ncurriculm { a }\n",
    );
    let o = hpdc_in(&dir, &["check", "--message-format", "json", "kw.hpd"]);
    let helps: Vec<String> = json_lines(&o)
        .iter()
        .map(|v| v["help"].as_str().unwrap_or("").to_string())
        .collect();
    assert!(
        helps
            .iter()
            .any(|h| h.starts_with("did you mean `effect`?")),
        "{helps:?}"
    );
    assert!(
        helps
            .iter()
            .any(|h| h.starts_with("did you mean `curriculum`?")),
        "{helps:?}"
    );
}

#[test]
fn summary_line_counts_errors_warnings_and_files() {
    let dir = scratch("summary");
    write(
        &dir,
        "a.hpd",
        "domain d\nuse \"b.hpd\"\nskill s { effect nope }\n",
    );
    write(
        &dir,
        "b.hpd",
        "domain d\nstate { x, y }\nskill t { effect zz }\n",
    );
    let o = hpdc_in(&dir, &["check", "a.hpd"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o)
            .trim_end()
            .ends_with("error: 2 errors in 2 files"),
        "{}",
        stderr(&o)
    );
    // Nothing at all for a clean file (what `check` printed before).
    let o = hpdc(&["check", "examples/crafting.hpd"]);
    assert!(o.stderr.is_empty() && o.stdout.is_empty());
}
