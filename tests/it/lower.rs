//! Lowering as data: the JSON IR of every `tests/fixtures/lower/*.hpd`,
//! and of a domain with a `--skills` library.

use std::path::{Path, PathBuf};

fn relative(path: &Path) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    path.strip_prefix(root).unwrap_or(path).to_path_buf()
}

/// Every composite refers only to smaller ids (the IR's invariant).
fn assert_plans_point_back(d: &hpdc::ir::Domain) {
    for (i, s) in d.skills.iter().enumerate() {
        if let Some(c) = s.as_composite() {
            assert!(c.plan.iter().all(|&p| p < i), "{} refers forward", s.name);
        }
    }
}

#[test]
fn ir() {
    std::env::set_current_dir(env!("CARGO_MANIFEST_DIR")).expect("crate root");
    insta::glob!("../fixtures/lower", "*.hpd", |path| {
        let loaded = match hpdc::lower::load(&relative(path), &[]) {
            Ok(l) => l,
            Err(f) => panic!("{}", f.render_plain()),
        };
        assert_plans_point_back(&loaded.domain);
        insta::assert_json_snapshot!(loaded.domain);
    });
}

#[test]
fn skills_library_is_appended_with_its_beliefs() {
    std::env::set_current_dir(env!("CARGO_MANIFEST_DIR")).expect("crate root");
    let loaded = hpdc::lower::load(
        Path::new("tests/fixtures/check/use/base.hpd"),
        &["tests/fixtures/check/ok/library.hpd".into()],
    )
    .unwrap_or_else(|f| panic!("{}", f.render_plain()));
    let d = &loaded.domain;
    assert_plans_point_back(d);
    assert_eq!(
        d.skills.last().map(|s| s.name.as_str()),
        Some("kit_then_iron")
    );
    let iron = d
        .skill_id("get_iron")
        .and_then(|i| d.skills[i].as_primitive())
        .unwrap();
    assert_eq!(iron.pre, hpdc::ir::Precondition::Unknown);
    let belief = iron.belief.as_ref().expect("belief from the use block");
    assert_eq!(d.condition_to_string(belief), "stick");
    let kit = d.skills.last().and_then(|s| s.as_composite()).unwrap();
    assert_eq!(d.effect_to_string(&kit.derived_effect), "wood, stick, iron");
    assert_eq!(d.effect_to_string(&kit.side_effects), "wood");
    insta::assert_json_snapshot!(d);
}

#[test]
fn a_library_for_another_domain_is_refused() {
    std::env::set_current_dir(env!("CARGO_MANIFEST_DIR")).expect("crate root");
    let f = hpdc::lower::load(
        Path::new("tests/fixtures/check/use/base.hpd"),
        &["tests/fixtures/check/skills/library_other_domain.hpd".into()],
    )
    .unwrap_err();
    assert_eq!(f.diagnostics.0[0].code, "hpd::library_other_domain");
}
