//! Condition learning at 1,000 variables (issue #21): the probe's kept
//! open sets against a full scan, and the belief before a first success
//! that grows from the largest failure only where the search defers its
//! estimates (never on a shipped example).

use hpdc::ir::{Domain, Precondition, State};
use hpdc::learn::conditions::version_space::VersionSpace;
use hpdc::learn::conditions::LearnerParams;
use hpdc::library::ConditionModel;
use hpdc::sim::{rng_for, Environment, Simulator};
use rand::Rng;
use std::path::Path;

fn example(name: &str) -> Domain {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples")
        .join(name);
    hpdc::lower::load(&path, &[]).expect("example loads").domain
}

fn generated(vars: usize, seed: u64) -> Domain {
    hpdc::gen::random(&hpdc::gen::RandomParams {
        vars,
        seed,
        ..hpdc::gen::RandomParams::default()
    })
    .expect("generates")
    .to_domain()
}

/// Whether `k`'s true precondition holds in `s` (to steer the random
/// steps towards successes on a domain where few skills run anywhere).
fn runs(d: &Domain, k: usize, s: &State) -> bool {
    d.skills[k].as_primitive().is_some_and(|p| match &p.pre {
        Precondition::Known(c) => c.holds(s),
        Precondition::Unknown => false,
    })
}

/// Random steps, like a learning agent's: mostly failures that leave the
/// state as it was, a reset to the start every `episode` steps, and half
/// the time a skill that runs here. `each` sees the model after every
/// observation with the state the step led to and the start state.
fn walk(
    d: &Domain,
    seed: u64,
    steps: usize,
    episode: usize,
    mut each: impl FnMut(&VersionSpace, &State, &State, usize),
) {
    let mut vs = VersionSpace::new(d, &LearnerParams::default());
    let mut sim = Simulator::new(d, seed);
    let mut rng = rng_for(seed, 7);
    let primitives: Vec<usize> = (0..d.skills.len())
        .filter(|&k| d.skills[k].as_primitive().is_some())
        .collect();
    let start = sim.reset().expect("resets");
    let mut s = start.clone();
    for step in 0..steps {
        if step % episode == 0 {
            s = sim.reset().expect("resets");
        }
        let any = primitives[rng.gen_range(0..primitives.len())];
        let k = if rng.gen_bool(0.5) {
            let ready: Vec<usize> = primitives
                .iter()
                .copied()
                .filter(|&k| runs(d, k, &s))
                .collect();
            ready
                .get(rng.gen_range(0..ready.len().max(1)))
                .copied()
                .unwrap_or(any)
        } else {
            any
        };
        let after = sim.step(k).expect("steps");
        let ok = d.skills[k].effect().holds_in(&after) && !d.skills[k].effect().holds_in(&s);
        vs.observe(k, &s, ok);
        s = after;
        each(&vs, &s, &start, step);
    }
}

/// The probe's open set, kept per state and brought up to date by the
/// skills that observed since, is the full scan's after every step, in
/// the current state and in the start state (kept across episodes); and
/// it changes often enough for a stale entry to show.
#[test]
fn the_kept_open_sets_are_the_full_scans() {
    for (d, seed, steps, name) in [
        (example("random100-all.hpd"), 1, 2000, "random100-all"),
        (example("crafting.hpd"), 2, 2000, "crafting"),
        (generated(1000, 5), 3, 400, "gen 1000 seed 5"),
    ] {
        let mut last: Option<(State, Vec<usize>)> = None;
        let (mut changed, mut open) = (0, 0);
        walk(&d, seed, steps, 50, |vs, s, start, step| {
            let kept = vs.open_skills(s);
            assert_eq!(kept, vs.open_skills_scanned(s), "{name} step {step}");
            assert_eq!(
                vs.open_skills(start),
                vs.open_skills_scanned(start),
                "{name} step {step}: the start state"
            );
            if let Some((t, before)) = &last {
                changed += usize::from(t == s && *before != kept);
            }
            open += usize::from(!kept.is_empty());
            last = Some((s.clone(), kept));
        });
        assert!(
            changed > 10 && open > steps / 2,
            "{name}: the open set changed {changed} times in the same state; open in {open} states"
        );
    }
}

/// On every shipped example the search's estimate plans with what the
/// learner reports (the exact-state belief before a first success, as
/// before); at 1,000 variables some never-succeeded skill plans with a
/// condition grown from its largest failure that it does not report.
#[test]
fn the_grown_belief_is_used_only_where_estimates_are_deferred() {
    let same = |vs: &VersionSpace, d: &Domain| {
        (0..d.skills.len()).all(|k| vs.planning_condition(k) == vs.summary(k).condition)
    };
    for file in [
        "random100-all.hpd",
        "random100-any.hpd",
        "crafting.hpd",
        "baking.hpd",
        "drawer.hpd",
    ] {
        let d = example(file);
        walk(&d, 4, 600, 40, |vs, _, _, step| {
            assert!(same(vs, &d), "{file} step {step}");
        });
    }
    let d = generated(1000, 5);
    let mut grown = 0;
    walk(&d, 4, 600, 60, |vs, _, _, _| {
        grown += usize::from(!same(vs, &d));
    });
    assert!(grown > 100, "grown in {grown} of 600 steps");
}
