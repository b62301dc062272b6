//! The checker's diagnostics as data: every `tests/fixtures/check/*.hpd`
//! is checked (with the files it uses) and its reports, rendered without
//! colour at width 80, are snapshotted under the source. Files in
//! `ok/` must give no errors; files in `skills/` are checked as `--skills`
//! libraries of `use/base.hpd`; each folder in `libraries/` is a
//! `domain.hpd` checked with the folder's other files as `--skills`
//! libraries (in name order), which must give exactly one error.

use hpdc::check::{self, report};
use std::path::{Path, PathBuf};

/// Paths relative to the crate root, so file names in reports are stable.
fn relative(path: &Path) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    path.strip_prefix(root).unwrap_or(path).to_path_buf()
}

fn snapshot(path: &Path, sources: &check::SourceMap, diags: &check::Diagnostics) -> String {
    let bytes = std::fs::read(path).expect("fixture is readable");
    format!(
        "----- SOURCE CODE\n{}\n----- ERROR\n{}",
        String::from_utf8_lossy(&bytes),
        report::render_plain(&diags.0, sources)
    )
}

#[test]
fn diagnostics() {
    std::env::set_current_dir(env!("CARGO_MANIFEST_DIR")).expect("crate root");
    insta::glob!("../fixtures/check", "*.hpd", |path| {
        let rel = relative(path);
        let (sources, diags) = check::check_paths(std::slice::from_ref(&rel));
        assert!(
            !diags.is_empty() || rel.ends_with("empty.hpd"),
            "{} is a fixture for a diagnostic but gives none",
            rel.display()
        );
        insta::assert_snapshot!(snapshot(path, &sources, &diags));
    });
}

#[test]
fn library_diagnostics() {
    std::env::set_current_dir(env!("CARGO_MANIFEST_DIR")).expect("crate root");
    let domain = PathBuf::from("tests/fixtures/check/use/base.hpd");
    insta::glob!("../fixtures/check/skills", "*.hpd", |path| {
        let rel = relative(path);
        let checked = check::check(&domain, &[rel]);
        assert!(checked.diagnostics.has_errors());
        insta::assert_snapshot!(snapshot(path, &checked.sources, &checked.diagnostics));
    });
}

#[test]
fn library_sets_give_one_error_each() {
    std::env::set_current_dir(env!("CARGO_MANIFEST_DIR")).expect("crate root");
    let mut dirs: Vec<PathBuf> = std::fs::read_dir("tests/fixtures/check/libraries")
        .expect("fixture folder")
        .map(|e| e.expect("entry").path())
        .collect();
    dirs.sort();
    assert!(dirs.len() >= 3);
    for dir in dirs {
        let mut libs: Vec<PathBuf> = std::fs::read_dir(&dir)
            .expect("case folder")
            .map(|e| e.expect("entry").path())
            .filter(|p| p.file_name().is_some_and(|n| n != "domain.hpd"))
            .collect();
        libs.sort();
        let checked = check::check(&dir.join("domain.hpd"), &libs);
        let rendered = report::render_plain(&checked.diagnostics.0, &checked.sources);
        assert_eq!(
            checked.diagnostics.error_count(),
            1,
            "{}: one mistake, one diagnostic:\n{rendered}",
            dir.display()
        );
        let name = dir.file_name().and_then(|n| n.to_str()).unwrap_or("case");
        let mut sources = String::new();
        for f in &libs {
            sources.push_str(&format!(
                "--- {}\n{}",
                f.display(),
                std::fs::read_to_string(f).expect("readable")
            ));
        }
        insta::assert_snapshot!(
            format!("libraries@{name}"),
            format!("----- LIBRARIES\n{sources}\n----- ERROR\n{rendered}")
        );
    }
}

#[test]
fn valid_files_have_no_errors() {
    std::env::set_current_dir(env!("CARGO_MANIFEST_DIR")).expect("crate root");
    insta::glob!("../fixtures/check/ok", "*.hpd", |path| {
        let rel = relative(path);
        let (sources, diags) = check::check_paths(&[rel]);
        assert!(
            !diags.has_errors(),
            "{}",
            report::render_plain(&diags.0, &sources)
        );
    });
}

#[test]
fn json_lines_carry_every_field() {
    std::env::set_current_dir(env!("CARGO_MANIFEST_DIR")).expect("crate root");
    let (sources, diags) =
        check::check_paths(&["tests/fixtures/check/undefined_variable.hpd".into()]);
    let d = &diags.0[0];
    let v = report::to_json(d, &sources);
    assert_eq!(v["code"], "hpd::undefined_variable");
    assert_eq!(v["severity"], "error");
    assert_eq!(v["file"], "tests/fixtures/check/undefined_variable.hpd");
    assert_eq!(v["line"], 7);
    assert_eq!(v["column"], 24);
    let text = &sources.get(d.file).text;
    let (s, e) = (
        v["span"]["start"].as_u64().unwrap() as usize,
        v["span"]["end"].as_u64().unwrap() as usize,
    );
    assert_eq!(&text[s..e], "wodo");
    assert_eq!(v["help"], "did you mean `wood`?");
    assert!(v["labels"].is_array());
}

#[test]
fn every_code_is_documented() {
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/diagnostics.md"))
        .expect("docs/diagnostics.md");
    for (code, _, _) in check::codes::ALL {
        assert!(
            doc.contains(code),
            "{code} is missing from docs/diagnostics.md"
        );
    }
}

/// Relaxed reachability is sound: it never calls a goal unreachable that a
/// breadth-first search over the noise-free dynamics reaches. Random small
/// domains with deletes, negative conditions and disjunctions; the test
/// also counts the unreachable goals it caught, so a checker that never
/// reports anything would fail it.
mod reachability_oracle {
    use hpdc::check::{self, codes};
    use proptest::prelude::*;

    const VARS: usize = 5;

    /// (var, value) pairs on distinct variables.
    fn cube() -> impl Strategy<Value = Vec<(usize, bool)>> {
        proptest::collection::btree_map(0..VARS, any::<bool>(), 0..3)
            .prop_map(|m| m.into_iter().collect())
    }

    fn lit_text((v, val): (usize, bool)) -> String {
        if val {
            format!("v{v}")
        } else {
            format!("!v{v}")
        }
    }

    fn join(c: &[(usize, bool)], sep: &str) -> String {
        c.iter().map(|&l| lit_text(l)).collect::<Vec<_>>().join(sep)
    }

    #[derive(Debug, Clone)]
    struct Prim {
        pre: Vec<Vec<(usize, bool)>>,
        effect: Vec<(usize, bool)>,
    }

    fn prim() -> impl Strategy<Value = Prim> {
        (
            proptest::collection::vec(cube(), 1..3),
            cube().prop_filter("an effect", |e| !e.is_empty()),
        )
            .prop_map(|(pre, effect)| Prim { pre, effect })
    }

    fn holds(s: u32, c: &[(usize, bool)]) -> bool {
        c.iter().all(|&(v, val)| (s >> v & 1 == 1) == val)
    }

    /// Breadth-first search over every state reachable from `start`.
    fn bfs_reaches(prims: &[Prim], start: u32, goal: &[(usize, bool)]) -> bool {
        let mut seen = [false; 1 << VARS];
        let mut queue = vec![start];
        seen[start as usize] = true;
        while let Some(s) = queue.pop() {
            if holds(s, goal) {
                return true;
            }
            for p in prims {
                if !p.pre.iter().any(|c| holds(s, c)) {
                    continue;
                }
                let mut t = s;
                for &(v, val) in &p.effect {
                    if val {
                        t |= 1 << v;
                    } else {
                        t &= !(1 << v);
                    }
                }
                if !std::mem::replace(&mut seen[t as usize], true) {
                    queue.push(t);
                }
            }
        }
        false
    }

    fn source(prims: &[Prim], start: u32, goal: &[(usize, bool)]) -> String {
        let vars: Vec<String> = (0..VARS).map(|v| format!("v{v}")).collect();
        let mut s = format!("domain d\nstate {{ {} }}\n", vars.join(", "));
        for (i, p) in prims.iter().enumerate() {
            let pre: Vec<String> = p
                .pre
                .iter()
                .map(|c| {
                    if c.is_empty() {
                        "none".to_string()
                    } else {
                        format!("({})", join(c, " & "))
                    }
                })
                .collect();
            s.push_str(&format!(
                "skill p{i} {{ pre {}  effect {} }}\n",
                pre.join(" | "),
                join(&p.effect, ", ")
            ));
        }
        let on: Vec<String> = (0..VARS)
            .filter(|v| start >> v & 1 == 1)
            .map(|v| format!("v{v}"))
            .collect();
        s.push_str(&format!("start {{ {} }}\n", on.join(", ")));
        s.push_str(&format!("goal {}\n", join(goal, " & ")));
        s
    }

    static CAUGHT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    static UNREACHABLE: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

    proptest! {
        #![proptest_config(ProptestConfig { cases: 600, ..ProptestConfig::default() })]

        #[test]
        fn never_calls_a_reachable_goal_unreachable(
            prims in proptest::collection::vec(prim(), 1..6),
            start in 0u32..(1 << VARS),
            goal in cube().prop_filter("a goal", |g| !g.is_empty()),
        ) {
            let text = source(&prims, start, &goal);
            let (sources, diags) = check::check_text("oracle.hpd", &text);
            let said_unreachable = diags.iter().any(|d| d.code == codes::UNREACHABLE_GOAL);
            let reachable = bfs_reaches(&prims, start, &goal);
            prop_assert!(
                !(reachable && said_unreachable),
                "reachable goal called unreachable:\n{text}\n{}",
                check::report::render_plain(&diags.0, &sources)
            );
            if !reachable {
                UNREACHABLE.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                if said_unreachable {
                    CAUGHT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                }
            }
        }
    }

    #[test]
    fn catches_unreachable_goals_too() {
        // Run the property first (tests run in any order; run it here).
        never_calls_a_reachable_goal_unreachable();
        let caught = CAUGHT.load(std::sync::atomic::Ordering::Relaxed);
        let all = UNREACHABLE.load(std::sync::atomic::Ordering::Relaxed);
        assert!(all > 20, "the generator makes unreachable goals ({all})");
        assert!(
            caught * 2 > all,
            "caught {caught} of {all} unreachable goals"
        );
    }
}

mod no_panic {
    use hpdc::check;
    use proptest::prelude::*;

    /// Tokens of the language and a few near-misses, so random files are
    /// mostly plausible and reach the checker, not only the parser.
    const TOKENS: &[&str] = &[
        "domain d\n",
        "state {",
        "}",
        "{",
        ",",
        "skill",
        "pre",
        "effect",
        "plan",
        "fail",
        "noise flip",
        "start",
        "curriculum",
        "goal",
        "use \"x.hpd\"",
        "none",
        "?",
        "&",
        "|",
        "!",
        "(",
        ")",
        "a",
        "b",
        "c",
        "s",
        "t",
        "0.5",
        "2",
        ":",
        "\n",
        " ",
        "//c\n",
        "é",
    ];

    proptest! {
        #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

        #[test]
        fn checking_never_panics(picks in proptest::collection::vec(0..TOKENS.len(), 0..60)) {
            let text: String = picks.iter().map(|&i| TOKENS[i]).collect::<Vec<_>>().join(" ");
            let (sources, diags) = check::check_text("random.hpd", &text);
            // Sorted, every span inside its file, and renderable.
            for w in diags.0.windows(2) {
                prop_assert!((w[0].file, w[0].span.start) <= (w[1].file, w[1].span.start));
            }
            for d in diags.iter() {
                prop_assert!(d.span.end <= sources.get(d.file).text.len());
            }
            let _ = check::report::render_plain(&diags.0, &sources);
        }
    }
}
