//! Bad input never panics, hangs or overflows: random bytes, random
//! mutations of the shipped examples, absurd nesting and a huge file go
//! through parse and fmt. Seeded (sim::rng_for), bounded to a few seconds.
//! Each mutation also checks that the fast path and the pest grammar agree.

use hpdc::{format, syntax};
use rand::Rng;

const TOKENS: &[&str] = &[
    "{",
    "}",
    "(",
    ")",
    "&",
    "|",
    "!",
    ",",
    ":",
    "?",
    "\"",
    "//",
    "\n",
    " ",
    "0.5",
    "1.5",
    "-",
    "skill",
    "pre",
    "effect",
    "plan",
    "fail",
    "state",
    "use",
    "goal",
    "none",
    "domain",
    "noise",
    "flip",
    "start",
    "curriculum",
    "x",
    "é",
    "\r\n",
    "\t",
];

fn exercise(src: &str) {
    let parsed = syntax::parse(src);
    for e in &parsed.errors {
        assert!(
            e.span.start <= e.span.end && e.span.end <= src.len(),
            "{e:?}"
        );
        assert!(src.is_char_boundary(e.span.start) && src.is_char_boundary(e.span.end));
        assert!(!e.message.is_empty() && !e.help.is_empty());
    }
    if let Some(fast) = syntax::parse_fast(src) {
        let pest = syntax::parse_with_pest(src);
        assert!(
            pest.errors.is_empty(),
            "fast path accepted {src:?}: {:?}",
            pest.errors
        );
        assert_eq!(fast, pest.file, "trees differ for {src:?}");
    }
    if let Ok(out) = format::format_source(src) {
        assert_eq!(
            format::format_source(&out).as_deref(),
            Ok(out.as_str()),
            "idempotence: {src:?}"
        );
    }
    let _ = format::print(&parsed.file);
}

fn mutate(rng: &mut hpdc::sim::Rng64, src: &str) -> String {
    let mut s: Vec<u8> = src.as_bytes().to_vec();
    for _ in 0..rng.gen_range(1..4) {
        let at = if s.is_empty() {
            0
        } else {
            rng.gen_range(0..=s.len())
        };
        match rng.gen_range(0..3) {
            0 if !s.is_empty() => {
                let end = (at + rng.gen_range(1..12)).min(s.len());
                s.drain(at.min(end)..end);
            }
            1 => {
                let t = TOKENS[rng.gen_range(0..TOKENS.len())];
                s.splice(at..at, t.bytes());
            }
            _ => {
                let b: u8 = rng.gen();
                s.insert(at, b);
            }
        }
    }
    String::from_utf8_lossy(&s).into_owned()
}

#[test]
fn random_bytes_do_not_panic() {
    let mut rng = hpdc::sim::rng_for(7, 100);
    exercise("");
    for _ in 0..300 {
        let len = rng.gen_range(0..120);
        let bytes: Vec<u8> = (0..len).map(|_| rng.gen()).collect();
        exercise(&String::from_utf8_lossy(&bytes));
        // Random token soup reaches deeper into the grammar than bytes.
        let soup: String = (0..rng.gen_range(0..40))
            .map(|_| TOKENS[rng.gen_range(0..TOKENS.len())])
            .collect::<Vec<_>>()
            .join(" ");
        exercise(&soup);
    }
}

#[test]
fn mutated_examples_do_not_panic() {
    let mut rng = hpdc::sim::rng_for(11, 101);
    let mut paths: Vec<_> = std::fs::read_dir("examples")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .collect();
    paths.sort();
    for path in paths {
        let src = std::fs::read_to_string(&path).unwrap();
        // Big examples cost more per parse in debug builds.
        let rounds = if src.len() > 4000 { 15 } else { 60 };
        for _ in 0..rounds {
            exercise(&mutate(&mut rng, &src));
        }
    }
}

#[test]
fn nesting_ten_thousand_deep_is_diagnosed() {
    let n = 10_000;
    let closed = format!(
        "skill s {{ pre {}a{} effect a }}",
        "(".repeat(n),
        ")".repeat(n)
    );
    let unclosed = format!("skill s {{ pre {}a effect a }}", "(".repeat(n));
    let closers = format!("skill s {{ pre a{} effect a }}", ")".repeat(n));
    for src in [closed, unclosed, closers] {
        let p = syntax::parse(&src);
        assert!(!p.errors.is_empty());
        let _ = format::format_source(&src);
    }
    let p = syntax::parse(&format!(
        "skill s {{ pre {}a{} effect a }}",
        "(".repeat(n),
        ")".repeat(n)
    ));
    assert!(p
        .errors
        .iter()
        .any(|e| e.code == syntax::SyntaxCode::NestingTooDeep));
}

#[test]
fn hundred_thousand_skills_parse() {
    let n = 100_000;
    let mut s = String::from("domain big\nstate {\n");
    for i in 0..n {
        s.push_str(&format!("    v{i},\n"));
    }
    s.push_str("}\n");
    for i in 0..n {
        s.push_str(&format!(
            "skill s{i} {{ pre v{} & !v{} effect v{i} }}\n",
            i / 2,
            i / 3
        ));
    }
    let p = syntax::parse(&s);
    assert!(
        p.errors.is_empty(),
        "{:?}",
        &p.errors[..p.errors.len().min(3)]
    );
    assert_eq!(p.file.items.len(), n + 2);
}

/// Every diagnostic renders, whatever its column: mutated examples squashed
/// onto one line and repeated past 65,535 columns (where miette panicked),
/// with control bytes mixed in, go through check and the one renderer.
#[test]
fn diagnostics_on_long_mutated_lines_render() {
    let mut rng = hpdc::sim::rng_for(13, 102);
    let src = std::fs::read_to_string("examples/crafting.hpd").unwrap();
    // Without its comments, which would run to the end of the one line.
    let flat: String = src
        .lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join(" ");
    for round in 0..6 {
        // Copies of the file on one line (each one's names are declared
        // again: diagnostics all along it), the last one mutated.
        let mut line = String::new();
        while line.len() < 70_000 {
            line.push_str(&flat);
            if round % 2 == 1 {
                line.push_str("use \"\u{1b}[2J.hpd\" ");
            }
        }
        line.push_str(&mutate(&mut rng, &flat));
        let (sources, diags) = hpdc::check::check_text("long.hpd", &line);
        assert!(!diags.is_empty());
        // The last ones: furthest along the line.
        let tail = &diags.0[diags.len().saturating_sub(200)..];
        assert!(
            sources
                .get(tail[tail.len() - 1].file)
                .line_col(tail[tail.len() - 1].span.start)
                .1
                > 65_535
        );
        let out = hpdc::check::report::render_plain(tail, &sources);
        assert!(!out.contains('\u{1b}'), "a control byte reached the output");
        assert!(out.lines().all(|l| l.len() < 4000), "a line was not cut");
    }
}
