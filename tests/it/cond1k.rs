//! Condition learning at scale (issue #21): the promises the search's
//! shortcuts while learning rest on, checked against the plain answers.

use hpdc::learn::conditions::version_space::VersionSpace;
use hpdc::learn::conditions::LearnerParams;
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
