//! The refinement memo across episodes (`learn::memo`) changes nothing:
//! training with it and without it (every learned copy refined live after
//! every episode, as the reference does) gives the same training report,
//! the same test episode and the same library, on generated conjunctive
//! domains with noise and on the example domains — and it did skip
//! refinements, so the comparison is not vacuous.

use hpdc::gen::{self, RandomParams, Semantics};
use hpdc::ir::{Cube, Domain};
use hpdc::learn::curriculum::{self, RunOutcome, TrainConfig};
use hpdc::learn::memo::RefineMemo;
use hpdc::library::{KnownConditions, SkillLibrary};

fn run(domain: &Domain, cfg: &TrainConfig, memo: bool) -> (RunOutcome, usize) {
    let goal = domain
        .goal
        .clone()
        .unwrap_or_else(|| Cube::empty(domain.num_vars()));
    let mut model = KnownConditions { domain };
    let mut memo = RefineMemo::new(memo);
    let out = curriculum::run_memo(
        domain,
        SkillLibrary::from_domain(domain),
        &mut model,
        cfg,
        &goal,
        &mut |_| {},
        &mut memo,
    )
    .expect("run");
    (out, memo.skipped)
}

/// Runs `domain` both ways and asserts they agree; returns the skips.
fn same_both_ways(domain: &Domain, cfg: &TrainConfig) -> usize {
    let (live, none) = run(domain, cfg, false);
    let (memo, skipped) = run(domain, cfg, true);
    assert_eq!(none, 0);
    assert_eq!(live.training, memo.training, "{}", domain.name);
    let (a, b) = (&live.test, &memo.test);
    assert_eq!(
        (&a.start, &a.executed, &a.succeeded, &a.trajectory, &a.end),
        (&b.start, &b.executed, &b.succeeded, &b.trajectory, &b.end),
        "{}",
        domain.name
    );
    assert_eq!((a.reached, a.plan_calls), (b.reached, b.plan_calls));
    let (x, y) = (&live.library, &memo.library);
    assert_eq!(x.composites, y.composites, "{}", domain.name);
    assert_eq!((&x.index, &x.keys), (&y.index, &y.keys), "{}", domain.name);
    skipped
}

#[test]
fn generated_domains_train_identically_with_the_memo() {
    for (vars, seed) in [(60, 0), (60, 1), (120, 2), (120, 3)] {
        let g = gen::random(&RandomParams {
            vars,
            semantics: Semantics::All,
            seed,
            ..RandomParams::default()
        })
        .unwrap();
        let domain = g.to_domain();
        for steps in [100, 300] {
            let mut cfg = TrainConfig::known_conditions(seed);
            cfg.train_steps = steps;
            let skipped = same_both_ways(&domain, &cfg);
            assert!(skipped > 0, "{vars} vars seed {seed}: nothing skipped");
        }
    }
}

#[test]
fn example_domains_train_identically_with_the_memo() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
    let mut skipped = 0;
    for name in [
        "crafting",
        "baking",
        "drawer",
        "random100-all",
        "crafting-expert",
    ] {
        let path = dir.join(format!("{name}.hpd"));
        let domain = hpdc::lower::load(&path, &[]).expect("example loads").domain;
        for seed in 0..3 {
            skipped += same_both_ways(&domain, &TrainConfig::known_conditions(seed));
        }
    }
    assert!(skipped > 0);
}

#[test]
fn the_memo_is_only_on_for_fixed_pure_conditions() {
    let g = gen::random(&RandomParams {
        vars: 10,
        ..RandomParams::default()
    })
    .unwrap();
    let domain = g.to_domain();
    assert!(RefineMemo::for_model(&KnownConditions { domain: &domain }).enabled());
    assert!(!RefineMemo::new(false).enabled());
}
