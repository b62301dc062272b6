//! The refinement memo across episodes (`learn::memo`) changes nothing:
//! training with it and without it (every learned copy refined live after
//! every episode, as the reference does) gives the same training report,
//! the same test episode and the same library, on generated conjunctive
//! domains with noise and on the example domains — and it did skip
//! refinements, so the comparison is not vacuous.

use hpdc::gen::{self, RandomParams, Semantics};
use hpdc::ir::{Cube, Domain};
use hpdc::learn::curriculum::{RunOutcome, TrainConfig, Trainer};
use hpdc::learn::memo::RefineMemo;
use hpdc::library::{ConditionModel, KnownConditions, Reuse, SkillLibrary, SkillRef};
use hpdc::plan::Planner;

/// A generated conjunctive domain (`hpdc gen random --semantics all`).
fn conjunctive(vars: usize, seed: u64) -> Domain {
    gen::random(&RandomParams {
        vars,
        semantics: Semantics::All,
        seed,
        ..RandomParams::default()
    })
    .unwrap()
    .to_domain()
}

fn run(domain: &Domain, cfg: &TrainConfig, memo: bool) -> (RunOutcome, usize) {
    run_with(domain, cfg, RefineMemo::new(memo))
}

fn run_with(domain: &Domain, cfg: &TrainConfig, memo: RefineMemo) -> (RunOutcome, usize) {
    let goal = domain
        .goal
        .clone()
        .unwrap_or_else(|| Cube::empty(domain.num_vars()));
    let mut model = KnownConditions { domain };
    let mut trainer = Trainer::with_memo(memo);
    let out = trainer
        .run(
            domain,
            SkillLibrary::from_domain(domain),
            &mut model,
            cfg,
            &goal,
            &mut |_| {},
        )
        .expect("run");
    (out, trainer.memo().skipped)
}

/// Runs `domain` every way (every copy live; the memo with the facts
/// cache kept across passes and invalidated precisely; the memo with the
/// facts cache cleared on every plan change, as before) and asserts they
/// agree; returns the skips.
fn same_both_ways(domain: &Domain, cfg: &TrainConfig) -> usize {
    let (live, none) = run(domain, cfg, false);
    let (cleared, _) = run_with(domain, cfg, hpdc::testing::memo_clearing_facts());
    assert_same(domain, &live, &cleared);
    let (memo, skipped) = run(domain, cfg, true);
    assert_eq!(none, 0);
    assert_same(domain, &live, &memo);
    skipped
}

fn assert_same(domain: &Domain, live: &RunOutcome, memo: &RunOutcome) {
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
    assert_eq!(
        (x.index(), x.keys()),
        (y.index(), y.keys()),
        "{}",
        domain.name
    );
}

#[test]
fn generated_domains_train_identically_with_the_memo() {
    for (vars, seed) in [(60, 0), (60, 1), (120, 2), (120, 3)] {
        let domain = conjunctive(vars, seed);
        for (steps, tight) in [(100, false), (300, false), (300, true)] {
            let mut cfg = TrainConfig::known_conditions(seed);
            cfg.train_steps = steps;
            cfg.tight_refinement = tight;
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

/// Training empties copies that refinement removed before they were ever
/// settled; none of them may be reachable from the index through plans
/// (which would change what those plans flatten to), and it did happen.
#[test]
fn emptied_copies_are_unreachable() {
    let domain = conjunctive(120, 2);
    for tight in [false, true] {
        let mut cfg = TrainConfig::known_conditions(2);
        cfg.train_steps = 300;
        cfg.tight_refinement = tight;
        let (out, _) = run(&domain, &cfg, true);
        let lib = &out.library;
        let emptied: Vec<usize> = (0..lib.composites.len())
            .filter(|&c| lib.composites[c].trajectories.is_empty())
            .collect();
        assert!(
            emptied.iter().all(|&c| lib.composites.is_retired(c)),
            "an emptied copy still holds its slot"
        );
        assert!(!emptied.is_empty(), "nothing emptied");
        let mut todo: Vec<usize> = lib.indexed_composites();
        let mut seen = std::collections::BTreeSet::new();
        while let Some(c) = todo.pop() {
            if !seen.insert(c) {
                continue;
            }
            assert!(
                !lib.composites[c].trajectories.is_empty(),
                "copy {c} is reachable but emptied"
            );
            for r in lib.composites[c].plan() {
                if let SkillRef::Composite(d) = r {
                    todo.push(*d);
                }
            }
        }
    }
}

/// Every training episode starts from the domain's start state, and the
/// trajectories learned from them share one copy of it (a dense state is
/// a bit per variable; `library::Trajectory::start`).
#[test]
fn trajectories_share_their_start_state() {
    let domain = conjunctive(120, 2);
    let cfg = TrainConfig::known_conditions(2);
    let (out, _) = run(&domain, &cfg, true);
    let starts: Vec<_> = out
        .library
        .composites
        .iter()
        .flat_map(|c| c.trajectories.iter().map(|t| t.start.clone()))
        .collect();
    assert!(starts.len() > 10, "{} trajectories", starts.len());
    assert!(starts.iter().all(|s| **s == domain.start));
    assert!(
        starts.iter().all(|s| std::sync::Arc::ptr_eq(s, &starts[0])),
        "a trajectory owns its own copy of the start state"
    );
}

/// The planner's condition memo (per call, or kept for a whole episode
/// when conditions do not depend on the state) plans exactly as without
/// it, in every state of a trained agent's test episode.
#[test]
fn planning_with_a_kept_condition_memo_plans_the_same() {
    let domain = conjunctive(120, 3);
    let mut cfg = TrainConfig::known_conditions(3);
    cfg.train_steps = 300;
    let (out, _) = run(&domain, &cfg, true);
    let model = KnownConditions { domain: &domain };
    assert_eq!(model.reuse(), Reuse::StateFree);
    let goal = domain.goal.clone().unwrap();
    // One planner for the whole episode: its memo is kept across states.
    let mut kept = Planner::new(&out.library, &model);
    let mut state = out.test.start.clone();
    let mut planned = 0;
    for &k in &out.test.executed {
        let mut a = hpdc::sim::rng_for(7, 0);
        let mut b = hpdc::sim::rng_for(7, 0);
        let fresh = Planner::new(&out.library, &model).plan(&model, &state, &goal, 3, &mut a);
        let memo = kept.plan(&model, &state, &goal, 3, &mut b);
        assert_eq!(fresh, memo);
        planned += usize::from(fresh.is_ok());
        out.library
            .effect(SkillRef::Primitive(k))
            .apply_to(&mut state);
    }
    assert!(planned > 0);
}

/// The end-of-episode pass (`Trainer::refine_all`, which visits only the
/// copies it must refine, in the order it meets them) refines what the
/// reference's loop refines, written out plainly here: every learned copy
/// in the index, key by key in insertion order, list by list, skipping the
/// entry after a removed copy (the reference removes from the list it
/// iterates). Same outcomes, same library, over two passes on libraries
/// trained without refinement (so there are many copies to refine).
#[test]
fn the_pass_refines_what_the_reference_loop_refines() {
    use hpdc::learn::refine::{refine, RefineCache};
    use hpdc::library::Origin;
    use hpdc::sim::{rng_for, stream};
    for (vars, seed, tight) in [(80, 0, false), (80, 1, true), (150, 2, true)] {
        let domain = conjunctive(vars, seed);
        let mut cfg = TrainConfig::known_conditions(seed);
        cfg.refine = false;
        cfg.tight_refinement = tight;
        let (trained, _) = run(&domain, &cfg, false);
        let model = KnownConditions { domain: &domain };
        let (mut pass, mut plain) = (trained.library.clone(), trained.library.clone());
        let (mut rng_pass, mut rng_plain) =
            (rng_for(seed, stream::AGENT), rng_for(seed, stream::AGENT));
        let mut removed = 0;
        for round in 0..2 {
            let mut counts = [0usize; 4];
            // A memo that keeps nothing, new for each pass.
            Trainer::with_memo(RefineMemo::new(false)).refine_all(
                &domain,
                &mut pass,
                &model,
                &mut rng_pass,
                &mut counts,
            );
            let mut plain_counts = [0usize; 4];
            for ki in 0..plain.keys().len() {
                let key = plain.keys()[ki];
                let mut i = 0;
                while i < plain.skills_under(key).len() {
                    if let SkillRef::Composite(c) = plain.skills_under(key)[i] {
                        if plain.composites[c].origin == Origin::Learned {
                            let outcome = refine(
                                &mut plain,
                                c,
                                &domain,
                                &model,
                                &mut rng_plain,
                                &mut RefineCache::default(),
                            )
                            .outcome;
                            plain_counts[outcome.slot()] += 1;
                        }
                    }
                    i += 1;
                }
            }
            assert_eq!(counts, plain_counts, "{vars} vars seed {seed} pass {round}");
            assert_eq!(
                pass.composites, plain.composites,
                "{vars} vars seed {seed} pass {round}"
            );
            assert_eq!(
                pass.index(),
                plain.index(),
                "{vars} vars seed {seed} pass {round}"
            );
            removed += counts[3];
        }
        // Copies were removed, so the skip after a removal was exercised.
        assert!(removed > 0, "{vars} vars seed {seed}: nothing removed");
    }
}

/// What refinements keep for each other within a pass and across passes
/// (the trajectory graphs and the readiness found when each was built,
/// the facts about plans, the bound on a candidate's expansion walk, the
/// promise that a new copy is named by no plan) changes nothing: training
/// with them, with and without the memo, gives what training gives when
/// every refinement starts from a cache of its own and is promised
/// nothing. With the default profile's tight refinement and normal form,
/// on generated domains whose plans change as copies are refined and
/// trajectories added: a cache gone stale after such a change (a graph,
/// readiness or bound kept for a plan that changed) would show here.
#[test]
fn refinements_sharing_caches_agree_with_fresh_caches() {
    for (vars, seed) in [(60, 0), (120, 1), (150, 2)] {
        let domain = conjunctive(vars, seed);
        for (tight, normal) in [(true, true), (false, true), (true, false)] {
            let mut cfg = TrainConfig::known_conditions(seed);
            cfg.train_steps = 300;
            cfg.tight_refinement = tight;
            cfg.normal_form = normal;
            for memo in [false, true] {
                let (fresh, _) =
                    run_with(&domain, &cfg, hpdc::testing::memo_with_fresh_caches(memo));
                let (shared, _) = run(&domain, &cfg, memo);
                assert_same(&domain, &fresh, &shared);
                assert!(
                    fresh.training.refine_counts[2] > 0,
                    "{vars} vars seed {seed}: nothing refined"
                );
            }
        }
    }
}
