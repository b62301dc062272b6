//! Condition learning at scale (issue #21): the promises the search's
//! shortcuts while learning rest on, checked against the plain answers.

use hpdc::learn::conditions::version_space::VersionSpace;
use hpdc::learn::conditions::LearnerParams;
use hpdc::learn::right_by_step::RightByStep;
use hpdc::library::ConditionModel;
use hpdc::sim::{rng_for, Environment, Simulator};
use rand::Rng;
use std::path::Path;

fn example(name: &str) -> hpdc::ir::Domain {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples")
        .join(name);
    hpdc::lower::load(&path, &[]).expect("example loads").domain
}

/// `summaries_version` changes whenever some primitive's summary
/// condition changed (the agent keeps the search's view of every primitive
/// while it stays the same, so a missed change would plan with a stale
/// belief), and seldom otherwise (each needless change costs a rebuild).
#[test]
fn summaries_version_changes_whenever_a_summary_condition_does() {
    for (file, seed) in [("random100-all.hpd", 1), ("crafting.hpd", 2)] {
        let d = example(file);
        let mut vs = VersionSpace::new(&d, &LearnerParams::default());
        let conditions = |vs: &VersionSpace| -> Vec<_> {
            (0..d.skills.len())
                .map(|k| vs.summary(k).condition)
                .collect()
        };
        let mut sim = Simulator::new(&d, seed);
        let mut rng = rng_for(seed, 7);
        let mut s = sim.reset().expect("resets");
        let (mut changes, mut same, mut needless) = (0, 0, 0);
        for step in 0..3000 {
            if step % 60 == 0 {
                s = sim.reset().expect("resets");
            }
            let k = rng.gen_range(0..d.skills.len());
            let before = (vs.summaries_version(), conditions(&vs));
            let after = sim.step(k).expect("steps");
            let ok = d.skills[k].effect().holds_in(&after) && !d.skills[k].effect().holds_in(&s);
            vs.observe(k, &s, ok);
            let changed = conditions(&vs) != before.1;
            let bumped = vs.summaries_version() != before.0;
            assert!(bumped || !changed, "{file} step {step}: skill {k}");
            needless += usize::from(bumped && !changed);
            changes += usize::from(changed);
            same += usize::from(!changed);
            s = after;
        }
        assert!(
            changes > 10 && same > 1000,
            "{file}: {changes} changes, {same} not"
        );
        assert!(
            needless * 10 <= changes,
            "{file}: {needless} needless of {changes}"
        );
    }
}

/// The wrapped learner answers `summaries_version` as the bare one does
/// after the same observations (without it the wrapper said "no promise"
/// and every search read every primitive again: 0.84x CPU on a
/// 100-variable run, 55 against 33 curriculum goals in 60 CPU seconds at
/// 1,000 variables, docs/performance.md).
#[test]
fn the_conditions_right_wrapper_passes_the_summaries_version_on() {
    let d = example("crafting.hpd");
    let params = LearnerParams::default();
    let mut bare = VersionSpace::new(&d, &params);
    let (mut wrapped, _record) = RightByStep::new(&d, Box::new(VersionSpace::new(&d, &params)));
    assert_eq!(wrapped.summaries_version(), bare.summaries_version());
    assert!(wrapped.summaries_version().is_some());
    let mut sim = Simulator::new(&d, 3);
    let mut rng = rng_for(3, 7);
    let mut s = sim.reset().expect("resets");
    let mut bumps = 0;
    for step in 0..600 {
        if step % 40 == 0 {
            s = sim.reset().expect("resets");
        }
        let k = rng.gen_range(0..d.skills.len());
        let after = sim.step(k).expect("steps");
        let ok = d.skills[k].effect().holds_in(&after) && !d.skills[k].effect().holds_in(&s);
        let before = wrapped.summaries_version();
        bare.observe(k, &s, ok);
        wrapped.observe(k, &s, ok);
        assert_eq!(
            wrapped.summaries_version(),
            bare.summaries_version(),
            "step {step}"
        );
        bumps += usize::from(wrapped.summaries_version() != before);
        s = after;
    }
    assert!(bumps > 5, "{bumps} changes in 600 steps");
}
