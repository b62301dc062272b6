//! Unit tests of the version-space model (a file of its own: they load
//! shipped examples, which the layers rule allows only in `tests.rs`).

use super::VersionSpace;
use crate::learn::conditions::LearnerParams;
use crate::library::{ConditionModel, KnownConditions, SkillLibrary};
use rand::Rng;

/// The scan's skip of sample lookups (a state the frequency never saw
/// is no skill's sample), and its answers from the kept words
/// ([`super::FastScan`]) without the skill's record, give every skill's
/// full `openness`: after
/// each of 1,500 random steps on random100-all, in the current state
/// and in a state one variable away.
#[test]
fn the_scan_without_lookups_is_openness() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let d = crate::lower::load(&root.join("examples/random100-all.hpd"), &[])
        .expect("random100-all loads")
        .domain;
    let library = SkillLibrary::primitives_only(&d);
    let truth = KnownConditions { domain: &d };
    let mut model = VersionSpace::new(&d, &LearnerParams::default());
    let mut rng = crate::sim::rng_for(11, 0);
    let primitives: Vec<usize> = d.primitives().collect();
    let mut s = d.start.clone();
    let (mut unseen, mut open, mut fast) = (0, 0, 0);
    for _ in 0..1500 {
        let k = primitives[rng.gen_range(0..primitives.len())];
        let ok = !truth.fails_in(k, &s);
        model.observe(k, &s, ok);
        if ok {
            library.primitive_effect_change(k).apply(&mut s);
        }
        let mut near = s.clone();
        near.toggle(rng.gen_range(0..d.num_vars()));
        for x in [&s, &near] {
            let hash = super::state_hash(x);
            let full: Vec<u8> = (0..model.skills.len())
                .map(|k| model.skill(k).map_or(0, |l| l.openness(x, hash)))
                .collect();
            assert_eq!(model.scan(x), full);
            unseen += usize::from(!model.frequency.seen.contains(x));
            fast += (0..model.skills.len())
                .filter(|&k| model.fast.open_unsampled(k, x, d.num_vars()).is_some())
                .count();
            open += full.iter().filter(|&&r| r > 0).count();
        }
    }
    assert!(
        unseen > 300 && open > 1000 && fast > 1000,
        "{unseen} unseen, {open} open, {fast} answered from the kept words"
    );
}
