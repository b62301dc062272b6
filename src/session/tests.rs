use super::profiles::*;
use super::*;

fn domain(name: &str, vars: &[&str]) -> Domain {
    Domain {
        name: name.to_string(),
        vars: vars.iter().map(|v| v.to_string()).collect(),
        skills: Vec::new(),
        noise: 0.0,
        start: crate::ir::Bits::zeros(vars.len()),
        curriculum: Vec::new(),
        goal: None,
    }
}

#[test]
fn a_reference_domain_is_known_by_name_and_variables() {
    let drawer = [
        "drawer_open",
        "spoon_out_of_cup",
        "box_pushed_aside",
        "pen_in_drawer",
        "cup_in_drawer",
        "drawer_closed",
    ];
    assert_eq!(
        reference_domain(&domain("drawer", &drawer)).map(|r| r.episode_steps),
        Some(10)
    );
    // Same name, other variables; same variables, other name.
    assert!(reference_domain(&domain("drawer", &drawer[..5])).is_none());
    assert!(reference_domain(&domain("cupboard", &drawer)).is_none());
    let numbered: Vec<String> = (0..100).map(|i| format!("v{i}")).collect();
    let refs: Vec<&str> = numbered.iter().map(String::as_str).collect();
    assert!(reference_domain(&domain("random100", &refs)).is_some());
    assert!(reference_domain(&domain("random100", &refs[1..])).is_none());
    let limit = StepLimit::Reference { otherwise: 77 };
    assert_eq!(limit.on(&domain("drawer", &drawer)), 10);
    assert_eq!(limit.on(&domain("mine", &drawer)), 77);
}

#[test]
fn every_profile_has_a_distinct_name_and_the_first_is_paper() {
    assert_eq!(default_profile().name, "hpdc");
    for (i, p) in PROFILES.iter().enumerate() {
        assert!(PROFILES[..i].iter().all(|q| q.name != p.name), "{}", p.name);
        assert_eq!(profile_named(p.name), Ok(p));
    }
    let e = profile_named("nope").unwrap_err();
    assert!(e.contains("paper") && e.contains("reference"), "{e}");
}

#[test]
fn notes_give_one_value_or_each_profiles() {
    assert_eq!(default_note("max-steps"), "[default: 100]");
    assert_eq!(
        default_note("gmm-components"),
        "[default: hpdc 3; paper 3; reference 1]"
    );
    for f in PROFILE_FLAGS {
        assert!(!default_note(f).contains(": ]"), "{f}");
    }
}
