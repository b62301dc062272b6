//! Syntax errors as data: every `tests/fixtures/syntax/*.hpd` is parsed and
//! its rendered diagnostics snapshotted with the source (gleam's
//! `----- SOURCE CODE` / `----- ERROR` layout). Also: the fast path and the
//! pest grammar of record agree on every example and fixture.

use hpdc::check::{report, Diagnostic, SourceMap};
use hpdc::syntax::{self, SyntaxCode};

/// The syntax errors as every command renders them (the one renderer),
/// without colour at width 80, each followed by a blank line.
fn render(name: &str, src: &str) -> String {
    let parsed = syntax::parse(src);
    let mut sources = SourceMap::new();
    let file = sources.add_virtual(name, src);
    let diagnostics: Vec<Diagnostic> = parsed
        .errors
        .iter()
        .map(|e| Diagnostic::from_miette(file, e))
        .collect();
    let mut out = report::render_plain(&diagnostics, &sources);
    if !out.is_empty() {
        out.push('\n');
    }
    out
}

#[test]
fn syntax_error_snapshots() {
    insta::glob!("../fixtures/syntax", "*.hpd", |path| {
        let src = std::fs::read_to_string(path).expect("fixture is readable");
        let name = path
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or("fixture");
        let errors = syntax::parse(&src).errors;
        assert!(
            !errors.is_empty(),
            "{name}: a syntax fixture must have errors"
        );
        // The fast path must refuse every file with errors.
        assert!(
            syntax::parse_fast(&src).is_none(),
            "{name}: fast path accepted an error"
        );
        insta::assert_snapshot!(format!(
            "----- SOURCE CODE\n{src}\n----- ERROR\n{}",
            render(name, &src)
        ));
    });
}

#[test]
fn several_errors_in_one_file_are_all_reported() {
    let src = std::fs::read_to_string("tests/fixtures/syntax/many_errors.hpd").unwrap();
    let errors = syntax::parse(&src).errors;
    // state list, dangling `&`, bad probability, missing probability, goal.
    assert!(errors.len() >= 5, "got {errors:#?}");
    let lines: std::collections::BTreeSet<usize> = errors
        .iter()
        .map(|e| src[..e.span.start].matches('\n').count())
        .collect();
    assert!(
        lines.len() >= 4,
        "errors should be on distinct lines: {lines:?}"
    );
}

fn files(dir: &str) -> Vec<std::path::PathBuf> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "hpd"))
        .collect();
    v.sort();
    v
}

#[test]
fn examples_parse_cleanly_on_the_fast_path() {
    let examples = files("examples");
    assert!(examples.len() >= 7);
    for path in examples {
        let src = std::fs::read_to_string(&path).unwrap();
        let pest = syntax::parse_with_pest(&src);
        assert!(
            pest.errors.is_empty(),
            "{}: {:?}",
            path.display(),
            pest.errors
        );
        let fast = syntax::parse_fast(&src).expect("fast path accepts an example");
        assert_eq!(
            fast,
            pest.file,
            "{}: fast and pest trees differ",
            path.display()
        );
    }
}

#[test]
fn fast_path_agrees_with_pest_on_every_fixture() {
    for dir in ["tests/fixtures/fmt", "tests/fixtures/syntax"] {
        for path in files(dir) {
            let src = std::fs::read_to_string(&path).unwrap();
            let pest = syntax::parse_with_pest(&src);
            match syntax::parse_fast(&src) {
                Some(fast) => {
                    assert!(pest.errors.is_empty(), "{}", path.display());
                    assert_eq!(fast, pest.file, "{}", path.display());
                }
                None => assert!(
                    !pest.errors.is_empty(),
                    "{}: fast path refused a valid file",
                    path.display()
                ),
            }
        }
    }
}

#[test]
fn every_keyword_as_a_skill_name_is_diagnosed_with_its_code() {
    for kw in syntax::KEYWORDS {
        let src = format!("domain d\nskill {kw} {{ effect x }}\n");
        let errors = syntax::parse(&src).errors;
        assert!(
            errors.iter().any(|e| e.code == SyntaxCode::KeywordAsName),
            "`{kw}`: {errors:?}"
        );
        assert!(errors.iter().all(|e| !e.help.is_empty()));
    }
}

#[test]
fn ast_shapes() {
    let src = "domain d\nskill s { pre a & !b | (c | none) effect x, !y, fail 1.5 plan p, q, }\n\
               use \"lib.hpd\" { pre s: a }\nnoise flip 0.2\n";
    let p = syntax::parse(src);
    assert!(p.errors.is_empty(), "{:?}", p.errors);
    let skill = match &p.file.items[1].kind {
        syntax::ast::ItemKind::Skill(s) => s,
        other => panic!("expected a skill, got {other:?}"),
    };
    let shown = hpdc::format::cond(match skill.pre().unwrap() {
        syntax::ast::Pre::Known(c) => c,
        syntax::ast::Pre::Unknown(_) => panic!("known pre"),
    });
    assert_eq!(shown, "a & !b | (c | none)");
    assert!(matches!(
        skill.pre(),
        Some(syntax::ast::Pre::Known(syntax::ast::Cond::Or(parts, _))) if parts.len() == 2
    ));
    assert_eq!(skill.effect().unwrap().len(), 2);
    assert!(!skill.effect().unwrap()[1].positive);
    // Out-of-range probabilities parse; the checker judges them.
    assert_eq!(skill.fail().unwrap().value, 1.5);
    assert_eq!(skill.fail().unwrap().text, "1.5");
    assert_eq!(skill.plan().unwrap().len(), 2);
    // Spans end at the last token, not at trailing whitespace.
    let clause = &skill.clauses[0];
    assert_eq!(
        &src[clause.span.start..clause.span.end],
        "pre a & !b | (c | none)"
    );
    match &p.file.items[2].kind {
        syntax::ast::ItemKind::Use(u) => {
            assert_eq!(u.path, "lib.hpd");
            assert_eq!(&src[u.span.start..u.span.end], "\"lib.hpd\"");
            assert_eq!(u.beliefs.len(), 1);
        }
        other => panic!("expected use, got {other:?}"),
    }
}

#[test]
fn pre_unknown_and_comments_are_kept() {
    let p = syntax::parse("// one\nskill s { pre ? // two\n effect x }\n// three");
    assert!(p.errors.is_empty());
    let texts: Vec<&str> = p.file.comments.iter().map(|c| c.text.as_str()).collect();
    assert_eq!(texts, [" one", " two", " three"]);
}
