//! The canonical printer as data: `tests/fixtures/fmt/*.hpd` → snapshot,
//! then the gofmt checks: formatting the output again changes nothing,
//! the tree survives printing (modulo spans and the canonical clause
//! order), comments survive in order, and the shipped examples are
//! already canonical (rustfmt's check on its own sources).

use crate::bin::command as hpdc;
use hpdc::format;
use hpdc::syntax::{self, ast};

/// The tree as the printer means it: spans gone, clauses in canonical
/// order, comment text without trailing blanks.
fn canonical_tree(file: &ast::File) -> ast::File {
    let mut f = file.strip_spans();
    for item in &mut f.items {
        if let ast::ItemKind::Skill(s) = &mut item.kind {
            s.clauses.sort_by_key(|c| match c.kind {
                ast::ClauseKind::Pre(_) => 0,
                ast::ClauseKind::Effect(_) => 1,
                ast::ClauseKind::Fail(_) => 2,
                ast::ClauseKind::Plan(_) => 3,
            });
        }
    }
    for c in &mut f.comments {
        c.text = c.text.trim_end().to_string();
    }
    // Comments move with their clause when clauses are put in canonical
    // order, so only the order of comments across items is fixed; compare
    // them as a sorted list here (comments_survive_in_order checks order).
    f.comments.sort_by(|a, b| a.text.cmp(&b.text));
    f
}

fn check_round_trip(name: &str, src: &str) -> String {
    let parsed = syntax::parse(src);
    assert!(parsed.errors.is_empty(), "{name}: {:?}", parsed.errors);
    let out = format::format_source(src).expect("no syntax errors");
    assert!(
        out.is_empty() || out.ends_with('\n') && !out.ends_with("\n\n"),
        "{name}: one trailing newline"
    );
    assert_eq!(
        format::format_source(&out).as_deref(),
        Ok(out.as_str()),
        "{name}: not idempotent"
    );
    let again = syntax::parse(&out);
    assert!(
        again.errors.is_empty(),
        "{name}: output does not parse: {:?}",
        again.errors
    );
    assert_eq!(
        canonical_tree(&again.file),
        canonical_tree(&parsed.file),
        "{name}: tree changed"
    );
    // print() without the source also keeps the tree and is stable.
    let plain = format::print(&parsed.file);
    assert_eq!(
        canonical_tree(&syntax::parse(&plain).file),
        canonical_tree(&parsed.file),
        "{name}: print()"
    );
    assert_eq!(
        format::print(&syntax::parse(&plain).file),
        plain,
        "{name}: print() not idempotent"
    );
    for line in out.lines() {
        assert!(!line.ends_with(' '), "{name}: trailing blank in {line:?}");
    }
    out
}

#[test]
fn fmt_snapshots() {
    insta::glob!("../fixtures/fmt", "*.hpd", |path| {
        let src = std::fs::read_to_string(path).expect("fixture is readable");
        let name = path.display().to_string();
        let out = check_round_trip(&name, &src);
        insta::assert_snapshot!(out);
    });
}

/// A conjunction too long for a line is broken after its `&`s, but the
/// domain's fingerprint (recorded in exported libraries) is what it was
/// when such a `pre` stayed on one line: layout never changes it.
#[test]
fn a_long_conjunction_breaks_and_keeps_the_fingerprint() {
    let src = std::fs::read_to_string("tests/fixtures/fmt/long_and.hpd").unwrap();
    let out = format::format_source(&src).unwrap();
    let broken: Vec<&str> = out.lines().filter(|l| l.ends_with(" &")).collect();
    assert!(!broken.is_empty(), "{out}");
    for line in out.lines() {
        assert!(line.chars().count() <= format::WIDTH, "too wide: {line}");
    }
    // The file as `print` writes it without its comments, with every
    // broken conjunction joined on one line again: what the printer wrote
    // before conjunctions were broken, and what the fingerprint hashes.
    let parsed = syntax::parse(&src);
    let bare_file = hpdc::syntax::ast::File {
        comments: Vec::new(),
        ..parsed.file.clone()
    };
    let printed = format::print(&bare_file);
    assert!(printed.contains(" &\n        "), "{printed}");
    let bare = printed.replace(" &\n        ", " & ");
    assert_eq!(
        format::fingerprint(&parsed.file),
        format!("fnv1a64:{:016x}", hpdc::ir::hash::fnv1a64(bare.as_bytes())),
        "{bare}"
    );
}

#[test]
fn examples_are_canonical_and_round_trip() {
    let mut n = 0;
    for entry in std::fs::read_dir("examples").unwrap() {
        let path = entry.unwrap().path();
        if path.extension().map_or(true, |x| x != "hpd") {
            continue;
        }
        let src = std::fs::read_to_string(&path).unwrap();
        let out = check_round_trip(&path.display().to_string(), &src);
        assert_eq!(
            out,
            src,
            "{} is not in canonical form: run hpdc fmt",
            path.display()
        );
        n += 1;
    }
    assert!(n >= 7);
}

#[test]
fn files_with_syntax_errors_are_refused() {
    let errors = format::format_source("domain d\nskill { effect }\n").unwrap_err();
    assert!(!errors.is_empty());
}

fn ident(name: &str) -> ast::Ident {
    ast::Ident {
        name: name.into(),
        span: ast::Span::DUMMY,
    }
}

fn lit(name: &str, positive: bool) -> ast::Literal {
    ast::Literal {
        var: ident(name),
        positive,
        span: ast::Span::DUMMY,
    }
}

fn item(kind: ast::ItemKind) -> ast::Item {
    ast::Item {
        kind,
        span: ast::Span::DUMMY,
    }
}

fn clause(kind: ast::ClauseKind) -> ast::Clause {
    ast::Clause {
        kind,
        span: ast::Span::DUMMY,
    }
}

/// What export does: a tree with dummy spans and no comments.
#[test]
fn prints_a_built_tree_with_dummy_spans() {
    use ast::{ClauseKind, Cond, ItemKind, Pre};
    let or = Cond::Or(
        vec![Cond::Lit(lit("a", true)), Cond::Lit(lit("b", false))],
        ast::Span::DUMMY,
    );
    let file = ast::File {
        items: vec![
            item(ItemKind::Domain(ident("crafting"))),
            item(ItemKind::Use(ast::UsePath {
                path: "crafting.hpd".into(),
                span: ast::Span::DUMMY,
                beliefs: vec![ast::Belief {
                    skill: ident("make_stick"),
                    pre: Cond::Lit(lit("wood", true)),
                    span: ast::Span::DUMMY,
                }],
            })),
            item(ItemKind::Skill(ast::SkillDecl {
                name: ident("learned_1"),
                clauses: vec![
                    clause(ClauseKind::Plan(vec![
                        ident("get_wood"),
                        ident("make_stick"),
                    ])),
                    clause(ClauseKind::Effect(vec![
                        lit("wood", true),
                        lit("stick", true),
                    ])),
                    // An `|` under an `&` must come back parenthesised.
                    clause(ClauseKind::Pre(Pre::Known(Cond::And(
                        vec![or, Cond::Lit(lit("c", true))],
                        ast::Span::DUMMY,
                    )))),
                ],
                span: ast::Span::DUMMY,
            })),
            item(ItemKind::Skill(ast::SkillDecl {
                name: ident("learned_2"),
                clauses: vec![clause(ClauseKind::Plan(vec![ident("learned_1")]))],
                span: ast::Span::DUMMY,
            })),
        ],
        comments: vec![],
        span: ast::Span::DUMMY,
    };
    let out = format::print(&file);
    insta::assert_snapshot!(out);
    let back = syntax::parse(&out);
    assert!(back.errors.is_empty(), "{:?}", back.errors);
    assert_eq!(format::print(&back.file), out);
    assert_eq!(back.file.items.len(), 4);
}

/// Does canonical order move any clause of this file?
fn clauses_move(file: &ast::File) -> bool {
    file.items.iter().any(|item| match &item.kind {
        ast::ItemKind::Skill(s) => {
            let ranks: Vec<u8> = s
                .clauses
                .iter()
                .map(|c| match c.kind {
                    ast::ClauseKind::Pre(_) => 0,
                    ast::ClauseKind::Effect(_) => 1,
                    ast::ClauseKind::Fail(_) => 2,
                    ast::ClauseKind::Plan(_) => 3,
                })
                .collect();
            ranks.windows(2).any(|w| w[0] > w[1])
        }
        _ => false,
    })
}

#[test]
fn comments_survive_in_order() {
    for entry in std::fs::read_dir("tests/fixtures/fmt").unwrap() {
        let path = entry.unwrap().path();
        let src = std::fs::read_to_string(&path).unwrap();
        let before: Vec<String> = syntax::parse(&src)
            .file
            .comments
            .iter()
            .map(|c| c.text.trim_end().to_string())
            .collect();
        let out = format::format_source(&src).unwrap();
        let after: Vec<String> = syntax::parse(&out)
            .file
            .comments
            .iter()
            .map(|c| c.text.trim_end().to_string())
            .collect();
        let mut sorted_before = before.clone();
        let mut sorted_after = after.clone();
        sorted_before.sort();
        sorted_after.sort();
        assert_eq!(
            sorted_before,
            sorted_after,
            "{}: comments lost",
            path.display()
        );
        // Where no clause moved, the order is exactly the source order.
        if !clauses_move(&syntax::parse(&src).file) {
            assert_eq!(before, after, "{}", path.display());
        }
    }
}

// ------------------------------------------------------------ hpdc fmt

fn scratch_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("hpdc-fmt-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn cli_rewrites_in_place_and_check_reports() {
    use std::os::unix::fs::PermissionsExt;
    let dir = scratch_dir("inplace");
    let messy = dir.join("messy.hpd");
    let clean = dir.join("clean.hpd");
    std::fs::write(&messy, "domain   d\nskill a{effect x}\n").unwrap();
    std::fs::write(&clean, "domain d\nskill a { effect x }\n").unwrap();
    std::fs::set_permissions(&messy, std::fs::Permissions::from_mode(0o640)).unwrap();

    let out = hpdc()
        .arg("fmt")
        .arg("--check")
        .arg(&messy)
        .arg(&clean)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let listed = String::from_utf8_lossy(&out.stdout);
    assert!(
        listed.contains("messy.hpd") && !listed.contains("clean.hpd"),
        "{listed}"
    );
    assert_eq!(
        std::fs::read_to_string(&messy).unwrap(),
        "domain   d\nskill a{effect x}\n"
    );

    let out = hpdc().arg("fmt").arg(&messy).arg(&clean).output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        std::fs::read_to_string(&messy).unwrap(),
        "domain d\nskill a { effect x }\n"
    );
    let mode = std::fs::metadata(&messy).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o640, "permissions kept");
    // No temporary file is left behind.
    let names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");

    let out = hpdc()
        .arg("fmt")
        .arg("--check")
        .arg(&messy)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn cli_stdin_to_stdout() {
    use std::io::Write;
    let mut child = hpdc()
        .args(["fmt", "-"])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    child.stdin.take().unwrap().write_all(b"goal  a&b").unwrap();
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert_eq!(String::from_utf8_lossy(&out.stdout), "goal a & b\n");
}

#[test]
fn cli_refuses_bad_input() {
    let dir = scratch_dir("bad");
    let broken = dir.join("broken.hpd");
    let source = "domain d\nskill a { pre x & }\n";
    std::fs::write(&broken, source).unwrap();
    let out = hpdc().arg("fmt").arg(&broken).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("hpd::syntax") && err.contains("expected a condition"),
        "{err}"
    );
    assert!(
        !err.contains('\u{1b}'),
        "no colour when stderr is not a terminal"
    );
    assert_eq!(
        std::fs::read_to_string(&broken).unwrap(),
        source,
        "file untouched"
    );

    let latin1 = dir.join("latin1.hpd");
    std::fs::write(&latin1, b"domain caf\xe9\n").unwrap();
    let out = hpdc().arg("fmt").arg(&latin1).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("not UTF-8"));

    let out = hpdc().arg("fmt").arg(&dir).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("is a directory"));

    let out = hpdc()
        .arg("fmt")
        .arg(dir.join("missing.hpd"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot read"));

    let out = hpdc().args(["fmt", "--help"]).output().unwrap();
    assert!(String::from_utf8_lossy(&out.stdout).contains("Examples:"));
    let _ = std::fs::remove_dir_all(&dir);
}

// ------------------------------------------- generated files, every comment

/// Generated files: every kind of item, clause, condition and list, with a
/// comment (on its own line or at the end of one) or a line break in any
/// place between two tokens. `fmt` must parse its own output to the same
/// tree, keep every comment, and be idempotent: fmt(fmt(x)) == fmt(x).
mod generated {
    use super::{canonical_tree, format, syntax};
    use proptest::prelude::*;

    fn name() -> impl Strategy<Value = String> {
        prop_oneof![Just("a"), Just("b"), Just("c"), Just("s1"), Just("s2")].prop_map(String::from)
    }

    fn literal() -> impl Strategy<Value = Vec<String>> {
        (any::<bool>(), name()).prop_map(|(neg, n)| if neg { vec!["!".into(), n] } else { vec![n] })
    }

    /// `sep`-separated list of `item`s, optionally with a trailing `,`.
    fn list(
        item: impl Strategy<Value = Vec<String>>,
        sep: &'static str,
        max: usize,
        trailing: bool,
    ) -> impl Strategy<Value = Vec<String>> {
        (proptest::collection::vec(item, 1..max), any::<bool>()).prop_map(move |(xs, comma)| {
            let mut out = Vec::new();
            for (i, x) in xs.into_iter().enumerate() {
                if i > 0 {
                    out.push(sep.to_string());
                }
                out.extend(x);
            }
            if trailing && comma {
                out.push(",".into());
            }
            out
        })
    }

    fn cond() -> impl Strategy<Value = Vec<String>> {
        let atom = prop_oneof![
            3 => literal(),
            1 => Just(vec!["none".to_string()]),
        ];
        atom.prop_recursive(3, 12, 3, |inner| {
            prop_oneof![
                list(inner.clone(), "&", 3, false),
                list(inner.clone(), "|", 3, false),
                inner.prop_map(|c| {
                    let mut v = vec!["(".to_string()];
                    v.extend(c);
                    v.push(")".into());
                    v
                }),
            ]
        })
    }

    fn words(ws: &[&str]) -> Vec<String> {
        ws.iter().map(|w| w.to_string()).collect()
    }

    fn clause() -> impl Strategy<Value = Vec<String>> {
        prop_oneof![
            cond().prop_map(|c| [words(&["pre"]), c].concat()),
            Just(words(&["pre", "?"])),
            list(literal(), ",", 4, true).prop_map(|l| [words(&["effect"]), l].concat()),
            Just(words(&["fail", "0.25"])),
            list(name().prop_map(|n| vec![n]), ",", 4, true)
                .prop_map(|l| [words(&["plan"]), l].concat()),
        ]
    }

    fn item() -> impl Strategy<Value = Vec<String>> {
        prop_oneof![
            Just(words(&["use", "\"x.hpd\""])),
            proptest::collection::vec((name(), cond()), 0..3).prop_map(|bs| {
                let mut v = words(&["use", "\"lib.hpd\"", "{"]);
                for (s, c) in bs {
                    v.extend([words(&["pre", &s, ":"]), c].concat());
                }
                v.push("}".into());
                v
            }),
            list(name().prop_map(|n| vec![n]), ",", 5, true).prop_map(|l| [
                words(&["state", "{"]),
                l,
                words(&["}"])
            ]
            .concat()),
            (name(), proptest::collection::vec(clause(), 0..4)).prop_map(|(n, cs)| {
                let mut v = words(&["skill", &n, "{"]);
                v.extend(cs.concat());
                v.push("}".into());
                v
            }),
            Just(words(&["noise", "flip", "0.1"])),
            list(literal(), ",", 4, true)
                .prop_map(|l| [words(&["start", "{"]), l, words(&["}"])].concat()),
            list(list(literal(), "&", 3, false), ",", 3, true).prop_map(|l| [
                words(&["curriculum", "{"]),
                l,
                words(&["}"])
            ]
            .concat()),
            list(literal(), "&", 3, false).prop_map(|l| [words(&["goal"]), l].concat()),
        ]
    }

    /// What goes between two tokens: a space, a line break, a blank line, a
    /// comment at the end of the line, or a comment on a line of its own.
    fn gap() -> impl Strategy<Value = u8> {
        prop_oneof![6 => Just(0u8), 2 => Just(1u8), 1 => Just(2u8), 2 => Just(3u8), 2 => Just(4u8)]
    }

    fn file() -> impl Strategy<Value = String> {
        (proptest::collection::vec(item(), 0..6), any::<bool>())
            .prop_flat_map(|(items, leading)| {
                let mut tokens = words(&["domain", "d"]);
                tokens.extend(items.concat());
                let n = tokens.len();
                (
                    Just(tokens),
                    proptest::collection::vec(gap(), n),
                    Just(leading),
                )
            })
            .prop_map(|(tokens, gaps, leading)| {
                let mut s = String::new();
                if leading {
                    s.push_str("// head\n");
                }
                for (i, (t, g)) in tokens.iter().zip(gaps).enumerate() {
                    s.push_str(t);
                    match g {
                        0 => s.push(' '),
                        1 => s.push('\n'),
                        2 => s.push_str("\n\n"),
                        3 => s.push_str(&format!(" // c{i}\n")),
                        _ => s.push_str(&format!("\n// c{i}\n")),
                    }
                }
                s
            })
    }

    fn comments(src: &str) -> Vec<String> {
        let mut c: Vec<String> = syntax::parse(src)
            .file
            .comments
            .iter()
            .map(|c| c.text.trim().to_string())
            .collect();
        c.sort();
        c
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 3000, ..ProptestConfig::default() })]

        #[test]
        fn fmt_is_idempotent_with_comments_everywhere(src in file()) {
            let parsed = syntax::parse(&src);
            prop_assert!(parsed.errors.is_empty(), "generated file does not parse:\n{src}\n{:?}", parsed.errors);
            let once = format::format_source(&src).expect("parses");
            let twice = format::format_source(&once);
            prop_assert_eq!(twice.as_deref(), Ok(once.as_str()), "not idempotent:\n{}\n--- once:\n{}", src, once);
            let again = syntax::parse(&once);
            prop_assert!(again.errors.is_empty(), "output does not parse:\n{once}");
            prop_assert_eq!(canonical_tree(&again.file), canonical_tree(&parsed.file), "tree changed:\n{}\n--- once:\n{}", src, once);
            prop_assert_eq!(comments(&once), comments(&src), "comments changed:\n{}\n--- once:\n{}", src, once);
        }
    }
}

/// Every ```hpd block of README.md and docs/*.md is in canonical form:
/// what the documentation shows is what `hpdc fmt` writes. A block inside
/// a list item is taken without the list's indent.
#[test]
fn documented_examples_are_canonical() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = vec![root.join("README.md")];
    for e in std::fs::read_dir(root.join("docs")).expect("docs/") {
        let p = e.expect("entry").path();
        if p.extension().is_some_and(|x| x == "md") {
            files.push(p);
        }
    }
    files.sort();
    let mut blocks = 0;
    for f in files {
        let text = std::fs::read_to_string(&f).expect("readable");
        let mut lines = text.lines().enumerate();
        while let Some((at, line)) = lines.next() {
            let Some(indent) = line.strip_suffix("```hpd").filter(|i| i.trim().is_empty()) else {
                continue;
            };
            let mut block = String::new();
            for (_, l) in lines.by_ref() {
                if l.trim() == "```" {
                    break;
                }
                block.push_str(l.strip_prefix(indent).unwrap_or(l));
                block.push('\n');
            }
            let out = format::format_source(&block)
                .unwrap_or_else(|e| panic!("{}:{}: does not parse: {e:?}", f.display(), at + 1));
            assert_eq!(
                out,
                block,
                "{}:{}: not in canonical form (hpdc fmt writes the left side)",
                f.display(),
                at + 1
            );
            blocks += 1;
        }
    }
    assert!(blocks >= 3, "found {blocks} hpd blocks");
}
