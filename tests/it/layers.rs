//! The layer rule of ARCHITECTURE.md, checked: every `crate::X` edge in
//! `src/` must be one the "Layers" block allows. Modelled on rust-lang's
//! tidy checks: the rule lives in the document people read, and this test
//! keeps the two true of each other.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Allowed edges: module → the modules it may name (`*`: any).
type Allowed = BTreeMap<String, BTreeSet<String>>;

fn allowed_from(architecture: &str) -> Allowed {
    let block = architecture
        .split("```layers\n")
        .nth(1)
        .and_then(|rest| rest.split("```").next())
        .expect("ARCHITECTURE.md has a ```layers block");
    block
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let (module, deps) = l.split_once(':').expect("`module: deps` lines");
            (
                module.trim().to_string(),
                deps.split_whitespace().map(str::to_string).collect(),
            )
        })
        .collect()
}

/// The top-level modules a piece of Rust source names as `crate::X`,
/// `crate::{X, Y::z}`, outside `//` comments.
fn named_modules(source: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for line in source.lines() {
        let code = match line.find("//") {
            Some(i) => &line[..i],
            None => line,
        };
        let mut rest = code;
        while let Some(i) = rest.find("crate::") {
            // `hpdc_crate::x` or `my_crate::x` are not ours.
            let before = rest[..i].chars().last();
            rest = &rest[i + "crate::".len()..];
            if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
                continue;
            }
            if let Some(group) = rest.strip_prefix('{') {
                let end = group.find('}').unwrap_or(group.len());
                for item in group[..end].split(',') {
                    let name: String = item
                        .trim()
                        .chars()
                        .take_while(|c| c.is_alphanumeric() || *c == '_')
                        .collect();
                    if !name.is_empty() && name != "self" {
                        out.insert(name);
                    }
                }
            } else {
                let name: String = rest
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                if !name.is_empty() {
                    out.insert(name);
                }
            }
        }
    }
    out
}

/// Every edge the rule forbids, as `from → to (file)`; a module missing
/// from the block is itself a violation.
fn violations(files: &[(String, String)], allowed: &Allowed) -> Vec<String> {
    let mut bad = Vec::new();
    for (path, source) in files {
        let module = path
            .split('/')
            .next()
            .unwrap_or("")
            .trim_end_matches(".rs")
            .to_string();
        if matches!(module.as_str(), "lib" | "main") || path.ends_with("/tests.rs") {
            continue;
        }
        let Some(deps) = allowed.get(&module) else {
            bad.push(format!(
                "module `{module}` ({path}) has no line in ARCHITECTURE.md's layers block"
            ));
            continue;
        };
        for to in named_modules(source) {
            if to != module && !deps.contains("*") && !deps.contains(&to) {
                bad.push(format!("{module} → {to} (src/{path}) is not allowed"));
            }
        }
    }
    bad
}

fn rust_files(dir: &Path, root: &Path, out: &mut Vec<(String, String)>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("src/ readable")
        .map(|e| e.expect("entry").path())
        .collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            rust_files(&path, root, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            let rel = path
                .strip_prefix(root)
                .expect("under src")
                .to_string_lossy()
                .replace('\\', "/");
            out.push((
                rel,
                std::fs::read_to_string(&path).expect("source readable"),
            ));
        }
    }
}

#[test]
fn src_follows_the_layers_of_architecture_md() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let allowed = allowed_from(
        &std::fs::read_to_string(root.join("ARCHITECTURE.md")).expect("ARCHITECTURE.md"),
    );
    let mut files = Vec::new();
    rust_files(&root.join("src"), &root.join("src"), &mut files);
    assert!(
        files.len() > 50,
        "read the crate's sources ({} files)",
        files.len()
    );
    let bad = violations(&files, &allowed);
    assert!(bad.is_empty(), "layer violations:\n{}", bad.join("\n"));
}

#[test]
fn a_forbidden_import_is_caught() {
    let allowed = allowed_from("```layers\nir:\nplan: ir\ncli: *\n```\n");
    let files = vec![
        (
            "ir/bits.rs".to_string(),
            "use crate::plan::Planner;\n".to_string(),
        ),
        (
            "plan/mod.rs".to_string(),
            "use crate::{ir::Bits, library};\n// crate::cli in a comment\n".to_string(),
        ),
        ("plan/tests.rs".to_string(), "use crate::cli;\n".to_string()),
        (
            "cli/mod.rs".to_string(),
            "use crate::plan; use crate::ir;\n".to_string(),
        ),
        ("gen/mod.rs".to_string(), "fn f() {}\n".to_string()),
    ];
    let bad = violations(&files, &allowed);
    assert_eq!(
        bad,
        vec![
            "ir → plan (src/ir/bits.rs) is not allowed",
            "plan → library (src/plan/mod.rs) is not allowed",
            "module `gen` (gen/mod.rs) has no line in ARCHITECTURE.md's layers block",
        ]
    );
}
