//! Seed-stable exports, provenance and `hpdc diff` (issue #19), through
//! the binary: the same run exported to two paths, seeds that converge,
//! an unrelated edit, `hpdc diff`'s verdicts and formats, the check
//! warning for a changed domain, and git's diff driver and textconv with
//! a real `git` repository.

use crate::bin::{output_in as hpdc, text};
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const CRAFTING: &str = include_str!("../../examples/crafting.hpd");
const BAKING: &str = include_str!("../../examples/baking.hpd");
const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/diff");

/// A project folder (with `hpdc.toml`) holding the example domains.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hpdc-diff-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    fs::write(dir.join("hpdc.toml"), "").unwrap();
    fs::write(dir.join("crafting.hpd"), CRAFTING).unwrap();
    fs::write(dir.join("baking.hpd"), BAKING).unwrap();
    dir
}

fn ok(o: Output) -> Output {
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    o
}

/// The file without its header (everything before `domain`).
fn body(path: &Path) -> String {
    let t = fs::read_to_string(path).unwrap();
    let at = t.find("\ndomain ").map_or(0, |i| i + 1);
    t[at..].to_string()
}

/// Lines of `a` and `b` that differ (a multiset difference, both ways).
fn differing_lines(a: &str, b: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest: Vec<&str> = b.lines().collect();
    for l in a.lines() {
        match rest.iter().position(|r| *r == l) {
            Some(i) => {
                rest.remove(i);
            }
            None => out.push(format!("- {l}")),
        }
    }
    out.extend(rest.iter().map(|l| format!("+ {l}")));
    out
}

fn export(dir: &Path, domain: &str, seed: u64, to: &str, extra: &[&str]) {
    let seed = seed.to_string();
    let mut args = vec!["run", domain, "--seed", &seed];
    args.extend_from_slice(extra);
    args.extend_from_slice(&["--export", to]);
    ok(hpdc(dir, &args));
}

#[test]
fn the_same_run_exported_to_two_paths_differs_only_in_the_use_path() {
    let dir = scratch("two-paths");
    fs::create_dir_all(dir.join("sub")).unwrap();
    let flags = ["--learn-conditions"];
    export(&dir, "crafting.hpd", 3, "a.hpd", &flags);
    export(&dir, "crafting.hpd", 3, "b.hpd", &flags);
    export(&dir, "crafting.hpd", 3, "sub/c.hpd", &flags);
    let a = fs::read_to_string(dir.join("a.hpd")).unwrap();
    assert_eq!(a, fs::read_to_string(dir.join("b.hpd")).unwrap());
    let c = fs::read_to_string(dir.join("sub/c.hpd")).unwrap();
    let changed = differing_lines(&a, &c);
    assert!(!changed.is_empty());
    for l in &changed {
        assert!(
            l.contains("crafting.hpd"),
            "a line that does not name the path: {l}"
        );
    }
    // The header: version, fingerprint, every setting, no output path.
    for want in [
        concat!("by hpdc ", env!("CARGO_PKG_VERSION")),
        "(fingerprint fnv1a64:",
        "//     seed: 3",
        "//     learn-conditions: on",
        "//     choice: indexed",
        "hpdc run crafting.hpd --seed 3 --learn-conditions --export FILE",
    ] {
        assert!(a.contains(want), "no `{want}` in\n{a}");
    }
    assert!(!a.contains("a.hpd") && !a.contains("samples"), "{a}");
    // Statistics only when asked, in one block at the end.
    export(
        &dir,
        "crafting.hpd",
        3,
        "stats.hpd",
        &["--learn-conditions", "--export-stats"],
    );
    let s = fs::read_to_string(dir.join("stats.hpd")).unwrap();
    let block = s
        .find("// Statistics of this run (--export-stats):")
        .unwrap();
    assert!(
        s[block..].contains("samples") && !s[..block].contains("samples"),
        "{s}"
    );
    // `hpdc diff` agrees: nothing semantic between them.
    for (x, y) in [
        ("a.hpd", "b.hpd"),
        ("a.hpd", "sub/c.hpd"),
        ("a.hpd", "stats.hpd"),
    ] {
        let o = hpdc(&dir, &["diff", x, y]);
        assert_eq!(o.status.code(), Some(0), "{x} {y}: {}", text(&o.stdout));
        assert!(text(&o.stdout).contains("no semantic changes"));
    }
    // And `hpdc check` accepts every one, without a warning.
    let o = ok(hpdc(&dir, &["check", "a.hpd", "sub/c.hpd", "stats.hpd"]));
    assert!(!text(&o.stderr).contains("warning"), "{}", text(&o.stderr));
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn the_regenerate_command_regenerates_the_file() {
    let dir = scratch("regenerate");
    fs::create_dir_all(dir.join("libs")).unwrap();
    let flags = [
        "--choice",
        "keyed",
        "--train-steps",
        "40",
        "--tight-refinement",
    ];
    export(&dir, "crafting.hpd", 7, "libs/one.hpd", &flags);
    let one = fs::read_to_string(dir.join("libs/one.hpd")).unwrap();
    let line = one
        .lines()
        .find_map(|l| l.strip_prefix("// Regenerate, in this file's folder, as FILE: hpdc "))
        .unwrap();
    let args: Vec<String> = shlex::split(line)
        .unwrap()
        .into_iter()
        .map(|a| {
            if a == "FILE" {
                "two.hpd".to_string()
            } else {
                a
            }
        })
        .collect();
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    ok(hpdc(&dir.join("libs"), &args));
    assert_eq!(one, fs::read_to_string(dir.join("libs/two.hpd")).unwrap());
    let _ = fs::remove_dir_all(&dir);
}

/// With the default profile (`hpdc`), crafting and baking give the same
/// library from seeds 0–4, and so does baking while learning its
/// conditions: the normal form of refined plans (`--normal-form`, on in
/// `hpdc`) is what makes the last hold (without it seeds 2 and 3 keep
/// steps in the order their trajectories took; README, "Reviewing
/// learned libraries").
#[test]
fn converged_seeds_give_the_same_library() {
    let dir = scratch("seeds");
    for (domain, flags) in [
        ("crafting", &[][..]),
        ("baking", &[][..]),
        ("baking", &["--learn-conditions"][..]),
    ] {
        let file = format!("{domain}.hpd");
        let tag = format!("{domain}{}", flags.len());
        for seed in 0..5 {
            export(&dir, &file, seed, &format!("{tag}-{seed}.hpd"), flags);
        }
        let first = body(&dir.join(format!("{tag}-0.hpd")));
        for seed in 1..5 {
            let other = dir.join(format!("{tag}-{seed}.hpd"));
            assert_eq!(
                first,
                body(&other),
                "{domain} {flags:?}: seed 0 and seed {seed}"
            );
            let header = differing_lines(
                &fs::read_to_string(dir.join(format!("{tag}-0.hpd"))).unwrap(),
                &fs::read_to_string(&other).unwrap(),
            );
            // Only the seed, in the settings and in the command.
            assert_eq!(header.len(), 4, "{header:?}");
            assert!(header.iter().all(|l| l.contains("seed")), "{header:?}");
            let o = hpdc(
                &dir,
                &[
                    "diff",
                    &format!("{tag}-0.hpd"),
                    &format!("{tag}-{seed}.hpd"),
                ],
            );
            assert_eq!(o.status.code(), Some(0), "{}", text(&o.stdout));
        }
        // The default profile's settings, the normal form among them.
        let lib = fs::read_to_string(dir.join(format!("{tag}-0.hpd"))).unwrap();
        assert!(
            lib.contains("//     profile: hpdc") && lib.contains("//     normal-form: on"),
            "{lib}"
        );
    }
    let _ = fs::remove_dir_all(&dir);
}

/// Crafting plus a variable and a skill that no curriculum goal needs:
/// the export's body does not change at all (it names neither), for
/// seeds 0–4, with the default profile; the header's fingerprint does,
/// and `hpdc diff` says so.
#[test]
fn an_unrelated_skill_and_variable_change_only_the_fingerprint() {
    let dir = scratch("unrelated");
    let plus = dir.join("plus");
    fs::create_dir_all(&plus).unwrap();
    let edited = CRAFTING
        .replace("goldware, necklace,", "goldware, necklace, widget,")
        .replace(
            "skill make_necklace {",
            "skill make_widget {\n    pre    stone\n    effect widget\n}\n\nskill make_necklace {",
        );
    assert_ne!(edited, CRAFTING);
    fs::write(plus.join("crafting.hpd"), edited).unwrap();
    fs::write(plus.join("hpdc.toml"), "").unwrap();
    for seed in 0..5 {
        export(&dir, "crafting.hpd", seed, "lib.hpd", &[]);
        export(&plus, "crafting.hpd", seed, "lib.hpd", &[]);
        assert_eq!(
            body(&dir.join("lib.hpd")),
            body(&plus.join("lib.hpd")),
            "seed {seed}"
        );
        let o = hpdc(&dir, &["diff", "--json", "lib.hpd", "plus/lib.hpd"]);
        assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert!(v["domain"]["old"] != v["domain"]["new"], "{v}");
        // The used domain's new skill and variable, and nothing else.
        assert_eq!(v["changed"], serde_json::json!([]), "{v}");
        assert_eq!(v["added"].as_array().map(Vec::len), Some(1), "{v}");
        assert_eq!(v["added"][0]["name"], "make_widget", "{v}");
        assert_eq!(v["variables_added"], serde_json::json!(["widget"]), "{v}");
        assert_eq!(v["beliefs"], serde_json::json!([]), "{v}");
    }
    // The two domains themselves: exactly the variable and the skill.
    let o = hpdc(&dir, &["diff", "crafting.hpd", "plus/crafting.hpd"]);
    assert_eq!(o.status.code(), Some(1));
    let out = text(&o.stdout);
    assert!(
        out.contains("+ variable widget") && out.contains("+ primitive make_widget"),
        "{out}"
    );
    assert_eq!(
        out.lines()
            .filter(|l| l.starts_with(['+', '-', '~', '>']))
            .count(),
        3,
        "{out}"
    );
    let _ = fs::remove_dir_all(&dir);
}

fn fixture_diff(args: &[&str]) -> Output {
    hpdc(Path::new(FIXTURES), args)
}

#[test]
fn diff_of_the_fixture_libraries_in_each_format() {
    let human = fixture_diff(&["diff", "old-lib.hpd", "new-lib.hpd"]);
    assert_eq!(human.status.code(), Some(1));
    insta::assert_snapshot!("diff_human", text(&human.stdout));
    let md = fixture_diff(&["diff", "--format", "markdown", "old-lib.hpd", "new-lib.hpd"]);
    assert_eq!(md.status.code(), Some(1));
    insta::assert_snapshot!("diff_markdown", text(&md.stdout));
    let json = fixture_diff(&["diff", "--json", "old-lib.hpd", "new-lib.hpd"]);
    assert_eq!(json.status.code(), Some(1));
    insta::assert_snapshot!("diff_json", text(&json.stdout));
    let domains = fixture_diff(&["diff", "kitchen.hpd", "kitchen-v2.hpd"]);
    assert_eq!(domains.status.code(), Some(1));
    insta::assert_snapshot!("diff_domains", text(&domains.stdout));
}

#[test]
fn diff_verdicts_and_exit_status() {
    // Same file; a reformatting (layout, comments, order): 0.
    for (a, b) in [
        ("old-lib.hpd", "old-lib.hpd"),
        ("old-lib.hpd", "old-lib-reformatted.hpd"),
        ("kitchen.hpd", "kitchen.hpd"),
    ] {
        let o = fixture_diff(&["diff", a, b]);
        assert_eq!(o.status.code(), Some(0), "{a} {b}: {}", text(&o.stdout));
    }
    // Reversed, the fixture's changes turn around.
    let o = fixture_diff(&["diff", "--json", "new-lib.hpd", "old-lib.hpd"]);
    assert_eq!(o.status.code(), Some(1));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["renamed"][0]["old"], "achieve_a");
    assert_eq!(v["added"][0]["name"], "only_old");
    assert_eq!(v["removed"][0]["name"], "fetch_c");
    assert_eq!(v["differs"], true);
    // Trouble is 2, with the usual diagnostics: a missing file, a file
    // with an error, a bad flag.
    let dir = scratch("trouble");
    fs::write(
        dir.join("bad.hpd"),
        "domain crafting\nuse \"crafting.hpd\"\nskill x { plan nope }\n",
    )
    .unwrap();
    for (args, says) in [
        (
            vec!["diff", "crafting.hpd", "missing.hpd"],
            "hpd::unreadable",
        ),
        (
            vec!["diff", "bad.hpd", "crafting.hpd"],
            "hpd::undefined_skill",
        ),
        (
            vec!["diff", "--format", "yaml", "crafting.hpd", "crafting.hpd"],
            "yaml",
        ),
    ] {
        let o = hpdc(&dir, &args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(
            text(&o.stderr).contains(says),
            "{args:?}: {}",
            text(&o.stderr)
        );
        assert!(o.stdout.is_empty(), "{args:?}");
    }
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn check_warns_when_the_domain_changed_since_the_export() {
    let dir = scratch("changed");
    export(&dir, "crafting.hpd", 0, "lib.hpd", &[]);
    // A comment and layout edit does not count.
    let relaid = format!(
        "// a new comment\n{}",
        CRAFTING.replace("goal necklace", "goal   necklace")
    );
    fs::write(dir.join("crafting.hpd"), relaid).unwrap();
    let o = ok(hpdc(&dir, &["check", "lib.hpd"]));
    assert!(
        !text(&o.stderr).contains("library_domain_changed"),
        "{}",
        text(&o.stderr)
    );
    // A declaration does.
    fs::write(
        dir.join("crafting.hpd"),
        CRAFTING.replace("noise flip 0", "noise flip 0.1"),
    )
    .unwrap();
    let o = ok(hpdc(&dir, &["check", "lib.hpd"]));
    let err = text(&o.stderr);
    assert!(err.contains("hpd::library_domain_changed"), "{err}");
    assert!(err.contains("learned on another version"), "{err}");
    assert!(err.contains("help:"), "{err}");
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn runs_with_export_are_refused_and_nothing_is_written() {
    let dir = scratch("runs");
    let o = hpdc(
        &dir,
        &["run", "crafting.hpd", "--runs", "3", "--export", "lib.hpd"],
    );
    assert_eq!(o.status.code(), Some(2));
    let err = text(&o.stderr);
    assert!(
        err.contains("--runs 3") && err.contains("--seed S --export LIB"),
        "{err}"
    );
    assert!(!dir.join("lib.hpd").exists());
    let _ = fs::remove_dir_all(&dir);
}

fn git(dir: &Path, args: &[&str]) -> Output {
    let o = Command::new("git")
        .current_dir(dir)
        .env("HPDC", env!("CARGO_BIN_EXE_hpdc"))
        .env("GIT_CONFIG_NOSYSTEM", "1")
        .env("HOME", dir)
        .env("NO_COLOR", "1")
        .args(args)
        .output()
        .expect("git must be installed for this test (it tests git's diff driver)");
    assert!(o.status.success(), "git {args:?}: {}", text(&o.stderr));
    o
}

/// git with the README's setup: `git diff` and `git log -p --ext-diff`
/// show `hpdc diff`'s report; a commit that only reformats shows nothing
/// through the driver, and nothing through textconv in `git log -p`.
#[test]
fn git_shows_hpdc_diff_and_hides_reformatting() {
    let dir = scratch("git");
    let scripts = concat!(env!("CARGO_MANIFEST_DIR"), "/editors/git");
    git(&dir, &["init", "-q", "."]);
    git(&dir, &["config", "user.email", "test@example.com"]);
    git(&dir, &["config", "user.name", "test"]);
    git(
        &dir,
        &[
            "config",
            "diff.hpd.command",
            &format!("{scripts}/hpdc-git-diff"),
        ],
    );
    git(
        &dir,
        &[
            "config",
            "diff.hpd.textconv",
            &format!("{scripts}/hpdc-git-textconv"),
        ],
    );
    fs::write(dir.join(".gitattributes"), "*.hpd diff=hpd\n").unwrap();
    // The paper's profile: its libraries differ from seed to seed, which
    // is what this test needs to see in `git diff`.
    let paper = ["--profile", "paper"];
    export(&dir, "crafting.hpd", 1, "lib.hpd", &paper);
    git(&dir, &["add", "-A"]);
    git(&dir, &["commit", "-qm", "seed 1"]);
    export(&dir, "crafting.hpd", 2, "lib.hpd", &paper);
    let d = text(&git(&dir, &["diff"]).stdout);
    assert!(d.contains("hpdc diff a/lib.hpd b/lib.hpd"), "{d}");
    assert!(d.contains("~ skill achieve_stone_pickaxe"), "{d}");
    assert!(!d.contains("@@"), "a line diff: {d}");
    git(&dir, &["commit", "-qam", "seed 2"]);
    // Reformat only: clauses no longer aligned.
    let lib = fs::read_to_string(dir.join("lib.hpd")).unwrap();
    let relaid = lib.replace("    pre    none\n", "  pre none\n");
    assert_ne!(lib, relaid);
    fs::write(dir.join("lib.hpd"), relaid).unwrap();
    assert!(text(&git(&dir, &["diff"]).stdout).is_empty());
    git(&dir, &["commit", "-qam", "reformat"]);
    let ext = text(&git(&dir, &["log", "-p", "--ext-diff", "--format=commit %s"]).stdout);
    let reformat = &ext[..ext.find("commit seed 2").unwrap()];
    assert_eq!(reformat.trim(), "commit reformat", "{ext}");
    assert!(ext.contains("~ skill achieve_stone_pickaxe"), "{ext}");
    let plain = text(&git(&dir, &["log", "-p", "-1", "--format=commit %s"]).stdout);
    assert_eq!(
        plain.trim(),
        "commit reformat",
        "textconv showed a change: {plain}"
    );
    let _ = fs::remove_dir_all(&dir);
}
