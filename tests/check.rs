//! The checker's diagnostics as data: every `tests/fixtures/check/*.hpd`
//! is checked (with the files it uses) and its reports, rendered without
//! colour at width 80, are snapshotted under the source. Files in
//! `ok/` must give no errors; files in `skills/` are checked as `--skills`
//! libraries of `use/base.hpd`.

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
    insta::glob!("fixtures/check/*.hpd", |path| {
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
    insta::glob!("fixtures/check/skills/*.hpd", |path| {
        let rel = relative(path);
        let checked = check::check(&domain, &[rel]);
        assert!(checked.diagnostics.has_errors());
        insta::assert_snapshot!(snapshot(path, &checked.sources, &checked.diagnostics));
    });
}

#[test]
fn valid_files_have_no_errors() {
    std::env::set_current_dir(env!("CARGO_MANIFEST_DIR")).expect("crate root");
    insta::glob!("fixtures/check/ok/*.hpd", |path| {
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
