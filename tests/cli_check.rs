//! `hpdc check` as a user runs it: bad inputs give a diagnostic naming the
//! offending text and exit 1, never a panic; a large valid file exits 0;
//! JSON lines parse and carry the documented fields.

use std::path::PathBuf;
use std::process::{Command, Output};

#[path = "../benches/support/domain_gen.rs"]
mod domain_gen;

fn hpdc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hpdc"))
        .args(args)
        .env("NO_COLOR", "1")
        .output()
        .expect("run hpdc")
}

fn tmp(name: &str, bytes: &[u8]) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cli_check");
    std::fs::create_dir_all(&dir).expect("tmp dir");
    let p = dir.join(name);
    std::fs::write(&p, bytes).expect("write fixture");
    p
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
    let p = tmp("latin1.hpd", b"domain d\nstate { caf\xe9 }\n");
    let o = hpdc(&["check", p.to_str().unwrap()]);
    assert_no_panic(&o);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(e.contains("hpd::not_utf8"), "{e}");
    assert!(e.contains("byte 0xE9 at offset 20"), "{e}");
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
