//! What a run's condition model promises the search (issue #21, fifth
//! pass): the wrapper every version-space run goes through
//! (`RightByStep`, conditions right per step) passes the learner's
//! `summaries_version` on, so the agent keeps the search's view of the
//! primitives between searches in real runs too, not only in tests of the
//! bare learner.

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
