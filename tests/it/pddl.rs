//! PDDL in and out (#22): imports of the fixtures in tests/fixtures/pddl/
//! against snapshots, every diagnostic against snapshots, plans checked by
//! an independent validator (Unified Planning's, in the test-only venv
//! `.ci/pddl-env` makes), export → import round trips, HDDL read back by
//! Unified Planning's HDDL reader.

use crate::bin::output as hpdc;
use hpdc::check::report::render_plain;
use hpdc::pddl::{self, Curriculum};
use std::path::{Path, PathBuf};
use std::process::Command;

const FIXTURES: &str = "tests/fixtures/pddl";

/// The independent tools' Python. Missing is a loud failure, not a skip.
fn python() -> PathBuf {
    let p = match std::env::var_os("HPDC_PDDL_PYTHON") {
        Some(p) => PathBuf::from(p),
        None => {
            // The project installs its test-only tools itself, once per
            // test binary (idempotent: a working venv is kept).
            static INSTALL: std::sync::Once = std::sync::Once::new();
            INSTALL.call_once(|| {
                let _ = Command::new("bash").arg(".ci/pddl-env").status();
            });
            PathBuf::from("target/pddl-venv/bin/python")
        }
    };
    assert!(
        p.exists(),
        "the independent PDDL validator is not installed ({}): run `bash .ci/pddl-env` \
         (it makes a venv with unified-planning and up-fast-downward from PyPI)",
        p.display()
    );
    p
}

fn tool(args: &[&Path]) -> (bool, String) {
    let out = Command::new(python())
        .arg("tests/pddl/tool.py")
        .args(args)
        .output()
        .expect("the validator starts");
    let text =
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    (out.status.success(), text)
}

/// Every (domain, problem) fixture pair, in name order.
fn problems() -> Vec<(String, PathBuf, PathBuf)> {
    let mut out = Vec::new();
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(FIXTURES)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir() && !p.ends_with("diagnostics"))
        .collect();
    dirs.sort();
    for d in dirs {
        let mut ps: Vec<PathBuf> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "pddl") && !p.ends_with("domain.pddl"))
            .collect();
        ps.sort();
        for p in ps {
            let name = format!(
                "{}-{}",
                d.file_name().unwrap().to_string_lossy(),
                p.file_stem().unwrap().to_string_lossy()
            );
            out.push((name, d.join("domain.pddl"), p));
        }
    }
    out
}

#[test]
fn imports_match_snapshots_and_are_canonical_checked_hpd() {
    let all = problems();
    assert!(all.len() >= 15, "{} fixtures", all.len());
    for (name, d, p) in &all {
        let imported = pddl::import(d, p, Curriculum::Goals)
            .unwrap_or_else(|e| panic!("{name}: {}", render_plain(&e.diagnostics.0, &e.sources)));
        // Canonical: the formatter leaves it as it is.
        assert_eq!(
            hpdc::format::format_source(&imported.hpd).unwrap(),
            imported.hpd,
            "{name}"
        );
        // The checker accepts it (warnings allowed).
        let (sources, ds) = hpdc::check::check_text(&format!("{name}.hpd"), &imported.hpd);
        assert!(
            !ds.has_errors(),
            "{name}:\n{}",
            render_plain(&ds.0, &sources)
        );
        insta::assert_snapshot!(format!("import-{name}"), imported.hpd);
    }
}

#[test]
fn curriculum_none_has_no_curriculum_and_same_skills() {
    let d = Path::new(FIXTURES).join("gripper/domain.pddl");
    let p = Path::new(FIXTURES).join("gripper/p2.pddl");
    let with = pddl::import(&d, &p, Curriculum::Goals).unwrap();
    let without = pddl::import(&d, &p, Curriculum::None).unwrap();
    assert!(with.hpd.contains("curriculum {"));
    assert!(!without.hpd.contains("curriculum"));
    assert_eq!(with.skills, without.skills);
}

#[test]
fn every_diagnostic_matches_its_snapshot() {
    let dir = Path::new(FIXTURES).join("diagnostics");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            !p.file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with("base.")
        })
        .collect();
    files.sort();
    assert!(files.len() >= 15);
    for f in files {
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        let (d, p) = if name.ends_with(".domain.pddl") {
            (f.clone(), dir.join("base.problem.pddl"))
        } else {
            (dir.join("base.domain.pddl"), f.clone())
        };
        let e = pddl::import(&d, &p, Curriculum::Goals)
            .err()
            .unwrap_or_else(|| panic!("{name} imports without a diagnostic"));
        assert!(!e.diagnostics.is_empty());
        for diag in e.diagnostics.iter() {
            assert!(diag.code.starts_with("pddl::"), "{name}: {}", diag.code);
        }
        let source = std::fs::read_to_string(&f).unwrap();
        let rendered = render_plain(&e.diagnostics.0, &e.sources);
        insta::assert_snapshot!(
            format!("diagnostic-{}", name.trim_end_matches(".pddl")),
            format!("----- SOURCE\n{source}----- ERROR\n{rendered}")
        );
    }
}

#[test]
fn cli_import_reports_and_exits_1_and_writes_nothing_on_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.hpd");
    let d = format!("{FIXTURES}/diagnostics/when.domain.pddl");
    let p = format!("{FIXTURES}/diagnostics/base.problem.pddl");
    let r = hpdc(&["import", "pddl", &d, &p, "-o", out.to_str().unwrap()]);
    assert_eq!(r.status.code(), Some(1));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains("pddl::unsupported_conditional_effects"),
        "{err}"
    );
    assert!(err.contains("when.domain.pddl:7:"), "{err}");
    assert!(!out.exists());
    let r = hpdc(&["import", "pddl", &d, &p, "--message-format", "json"]);
    let line = String::from_utf8_lossy(&r.stdout);
    let v: serde_json::Value = serde_json::from_str(line.lines().next().unwrap()).unwrap();
    assert_eq!(v["code"], "pddl::unsupported_conditional_effects");
    assert_eq!(v["line"], 7);
}

/// Plan each imported fixture with `hpdc plan` (the default profile, more
/// steps than the default 100) and have the independent validator judge
/// every plan that reaches the goal; the rest must say so.
#[test]
fn plans_of_imported_problems_pass_the_independent_validator() {
    let dir = tempfile::tempdir().unwrap();
    let mut valid = 0;
    for (name, d, p) in problems() {
        let hpd = dir.path().join(format!("{name}.hpd"));
        let plan = dir.path().join(format!("{name}.plan"));
        let r = hpdc(&[
            "import",
            "pddl",
            d.to_str().unwrap(),
            p.to_str().unwrap(),
            "-o",
            hpd.to_str().unwrap(),
        ]);
        assert!(
            r.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&r.stderr)
        );
        let r = hpdc(&[
            "plan",
            hpd.to_str().unwrap(),
            "--max-steps",
            "1000",
            "--plan-out",
            plan.to_str().unwrap(),
        ]);
        let stdout = String::from_utf8_lossy(&r.stdout);
        match r.status.code() {
            // The referee's reader cannot parse `either` in a predicate's
            // parameters (a pyparsing error; reading it as `object` breaks
            // its type checks instead): such a plan is only counted as
            // reached, not as valid.
            Some(0) if std::fs::read_to_string(&d).unwrap().contains("(either") => {
                assert!(stdout.contains("The goal is reached"), "{name}: {stdout}");
            }
            Some(0) => {
                let (ok, text) = tool(&[Path::new("validate"), &d, &p, &plan]);
                assert!(ok && text.starts_with("valid"), "{name}: {text}");
                valid += 1;
            }
            Some(3) => assert!(stdout.contains("NOT reached"), "{name}: {stdout}"),
            other => panic!(
                "{name}: exit {other:?}: {}",
                String::from_utf8_lossy(&r.stderr)
            ),
        }
    }
    assert!(valid >= 8, "only {valid} plans reached the goal");
}

#[test]
fn run_plan_out_after_learning_passes_the_validator() {
    let dir = tempfile::tempdir().unwrap();
    let d = Path::new(FIXTURES).join("blocks/domain.pddl");
    let p = Path::new(FIXTURES).join("blocks/p3.pddl");
    let hpd = dir.path().join("b.hpd");
    let plan = dir.path().join("b.plan");
    std::fs::write(&hpd, pddl::import(&d, &p, Curriculum::Goals).unwrap().hpd).unwrap();
    let r = hpdc(&[
        "run",
        hpd.to_str().unwrap(),
        "--plan-out",
        plan.to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stdout));
    let (ok, text) = tool(&[Path::new("validate"), &d, &p, &plan]);
    assert!(ok, "{text}");
}

/// The primitives of a lowered domain as comparable data: per skill, the
/// condition's cubes and the effect, over variable indices.
fn primitives(d: &hpdc::ir::Domain) -> Vec<String> {
    d.primitives()
        .map(|i| {
            let p = d.skills[i].as_primitive().unwrap();
            let pre = match &p.pre {
                hpdc::ir::Precondition::Known(c) => {
                    let mut cubes: Vec<Vec<(usize, bool)>> =
                        c.cubes.iter().map(|k| k.literals().collect()).collect();
                    cubes.sort();
                    format!("{cubes:?}")
                }
                hpdc::ir::Precondition::Unknown => "?".into(),
            };
            format!("{pre} -> {:?}", p.effect.literals().collect::<Vec<_>>())
        })
        .collect()
}

#[test]
fn export_then_import_lowers_to_the_same_primitives() {
    let dir = tempfile::tempdir().unwrap();
    let mut files = vec![
        "examples/drawer.hpd".to_string(),
        "examples/crafting.hpd".to_string(),
        "examples/baking.hpd".to_string(),
        "examples/random100-any.hpd".to_string(),
    ];
    files.push(format!("{FIXTURES}/roundtrip.hpd"));
    for f in files {
        let original = hpdc::lower::load(Path::new(&f), &[]).unwrap().domain;
        let out = dir.path().join(f.replace('/', "_"));
        let r = hpdc(&["export", "pddl", &f, "-o", out.to_str().unwrap()]);
        assert!(
            r.status.success(),
            "{f}: {}",
            String::from_utf8_lossy(&r.stderr)
        );
        let back = pddl::import(
            &out.join("domain.pddl"),
            &out.join("problem.pddl"),
            Curriculum::None,
        )
        .unwrap_or_else(|e| panic!("{f}: {}", render_plain(&e.diagnostics.0, &e.sources)));
        let hpd = out.join("back.hpd");
        std::fs::write(&hpd, &back.hpd).unwrap();
        let again = hpdc::lower::load(&hpd, &[]).unwrap().domain;
        assert_eq!(again.num_vars(), original.num_vars(), "{f}");
        assert_eq!(again.start, original.start, "{f}");
        assert_eq!(again.goal, original.goal, "{f}");
        assert_eq!(primitives(&again), primitives(&original), "{f}");
        // The exported files are PDDL the independent reader accepts, and
        // the validator accepts hpdc's plan of the original on them.
        let plan = out.join("plan");
        let r = hpdc(&[
            "plan",
            &f,
            "--max-steps",
            "1000",
            "--plan-out",
            plan.to_str().unwrap(),
        ]);
        if r.status.success() {
            let (ok, text) = tool(&[
                Path::new("validate"),
                &out.join("domain.pddl"),
                &out.join("problem.pddl"),
                &plan,
            ]);
            assert!(ok, "{f}: {text}");
        }
    }
}

#[test]
fn export_replaces_its_own_files_but_never_a_hand_written_one() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let export = || hpdc(&["export", "pddl", "examples/drawer.hpd", "-o", out]);
    // Exporting twice into one folder replaces the first export.
    assert!(export().status.success());
    let first = std::fs::read(dir.path().join("problem.pddl")).unwrap();
    assert!(export().status.success());
    assert_eq!(
        std::fs::read(dir.path().join("problem.pddl")).unwrap(),
        first
    );
    // A problem.pddl the user wrote is refused before anything is
    // written: domain.pddl is not touched either.
    let mine = "(define (problem mine) (:domain drawer) (:init) (:goal (and)))\n";
    std::fs::write(dir.path().join("problem.pddl"), mine).unwrap();
    std::fs::remove_file(dir.path().join("domain.pddl")).unwrap();
    let r = export();
    assert_eq!(r.status.code(), Some(2));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("not written by `hpdc export`"), "{err}");
    assert!(err.contains("nothing was written"), "{err}");
    assert_eq!(
        std::fs::read_to_string(dir.path().join("problem.pddl")).unwrap(),
        mine
    );
    assert!(!dir.path().join("domain.pddl").exists());
}

#[test]
fn hddl_export_is_read_by_an_independent_hddl_parser() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("h");
    let r = hpdc(&[
        "export",
        "hddl",
        "examples/crafting.hpd",
        "--skills",
        "examples/crafting-expert.hpd",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let loaded = hpdc::lower::load(
        Path::new("examples/crafting.hpd"),
        &[PathBuf::from("examples/crafting-expert.hpd")],
    )
    .unwrap()
    .domain;
    let composites = loaded.skills.len() - loaded.primitives().count();
    assert!(composites > 0);
    let (ok, text) = tool(&[
        Path::new("hddl"),
        &out.join("domain.hddl"),
        &out.join("problem.hddl"),
    ]);
    assert!(ok, "{text}");
    assert_eq!(
        text.trim(),
        format!(
            "tasks {composites} methods {composites} actions {}",
            loaded.primitives().count()
        )
    );
}

fn import_text(domain: &str, problem: &str) -> Result<pddl::Imported, String> {
    let dir = tempfile::tempdir().unwrap();
    let (d, p) = (dir.path().join("d.pddl"), dir.path().join("p.pddl"));
    std::fs::write(&d, domain).unwrap();
    std::fs::write(&p, problem).unwrap();
    pddl::import(&d, &p, Curriculum::Goals).map_err(|e| render_plain(&e.diagnostics.0, &e.sources))
}

#[test]
fn only_relaxed_reachable_actions_are_grounded_and_names_never_clash() {
    let domain = "(define (domain chain)
      (:predicates (at ?x) (link ?x ?y) (lit ?x))
      (:action go :parameters (?x ?y)
        :precondition (and (at ?x) (link ?x ?y)) :effect (and (at ?y) (not (at ?x))))
      (:action light :parameters (?x)
        :precondition (and (at ?x) (lit ?x)) :effect (not (lit ?x))))";
    // n0 → n1 → n2; n3 is linked to nothing reachable, and `a-b` and
    // `a_b` both sanitise to `a_b`.
    let problem = "(define (problem c) (:domain chain) (:objects n0 n1 n2 n3 a-b a_b)
      (:init (at n0) (link n0 n1) (link n1 n2) (link n3 n0) (link n2 a-b) (link n2 a_b)
             (lit n1))
      (:goal (and (at a_b) (not (lit n1)))))";
    let hpd = import_text(domain, problem).unwrap().hpd;
    let skills: Vec<&str> = hpd
        .lines()
        .filter_map(|l| l.strip_prefix("skill "))
        .map(|l| l.split_whitespace().next().unwrap())
        .collect();
    assert_eq!(
        skills,
        [
            "go_n0_n1",
            "go_n1_n2",
            "go_n2_a_b",
            "go_n2_a_b_2",
            "light_n1"
        ],
        "{hpd}"
    );
    assert!(
        hpd.contains("// pddl: (go n2 a-b)\nskill go_n2_a_b "),
        "{hpd}"
    );
    // `at n3` is never reached: not a variable; `link` is static: gone.
    assert!(!hpd.contains("at_n3") && !hpd.contains("link"), "{hpd}");
    // The mapping back to PDDL survives `hpdc fmt`.
    let names = pddl::action_names(&hpdc::format::format_source(&hpd).unwrap());
    assert_eq!(names["go_n2_a_b_2"], "(go n2 a_b)");
    assert_eq!(names.len(), 5);
}

#[test]
fn hostile_input_is_a_diagnostic_not_a_crash() {
    let ok_domain =
        std::fs::read_to_string(format!("{FIXTURES}/diagnostics/base.domain.pddl")).unwrap();
    for (d, p) in [
        ("(".repeat(100_000), "x".to_string()),
        (
            "\u{feff}(define (domain u))".to_string(),
            "(define)".to_string(),
        ),
        ("".to_string(), "".to_string()),
        (
            ok_domain.clone(),
            "(define (problem p) (:domain u) (:goal (and (p ?x))))".into(),
        ),
        (
            ok_domain,
            "(define (problem p) (:domain u) (:init (p)) (:goal ()))".into(),
        ),
        (
            "(define (domain u) (:action))".to_string(),
            "()".to_string(),
        ),
    ] {
        let e = import_text(&d, &p).unwrap_err();
        assert!(e.contains("pddl::"), "{e}");
    }
}

#[test]
fn every_pddl_code_is_documented() {
    let doc = std::fs::read_to_string("docs/diagnostics.md").unwrap();
    for code in pddl::codes::ALL {
        assert!(
            doc.contains(code),
            "{code} is missing from docs/diagnostics.md"
        );
    }
}
