//! The search's shortcuts against the plain search, on the shipped examples
//! (a file of its own: it loads them through `lower`, which `plan` itself
//! must not use; ARCHITECTURE.md's layers exempt `tests.rs` files).

use super::*;
use crate::ir::Condition;
use crate::library::KnownConditions;

/// Whether `plan` takes `start` to `goal` under known conditions, every
/// step's condition holding and its effect changing something.
fn valid(d: &crate::ir::Domain, plan: &[SkillId], goal: &Cube) -> bool {
    let library = SkillLibrary::primitives_only(d);
    let model = KnownConditions { domain: d };
    let mut s = d.start.clone();
    for &k in plan {
        let effect = library.primitive_effect_change(k);
        if model.fails_in(k, &s) || effect.holds_in(&s) {
            return false;
        }
        effect.apply(&mut s);
    }
    goal.holds(&s)
}

/// With known conditions the search expands only the goal's cone, with the
/// shortcuts (estimates over the cone, successors left unestimated past
/// the budget, lazy states, incremental applicability): wherever the plain
/// search (every step, every estimate over every skill) proves a goal
/// unreachable so does it; wherever the plain one finds a plan it finds a
/// valid one too, no longer in total, and it answers at least as often,
/// with budgets that run out at every stage.
#[test]
fn the_cone_search_answers_where_the_plain_search_does() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let (mut budget_runs, mut answered, mut plain_answered) = (0, 0, 0);
    let (mut len, mut plain_len) = (0, 0);
    for (file, goals) in [
        ("examples/random100-all.hpd", 12),
        ("examples/crafting.hpd", 40),
        ("examples/baking.hpd", 40),
    ] {
        let d = crate::lower::load(&root.join(file), &[])
            .unwrap_or_else(|_| panic!("{file} loads"))
            .domain;
        let library = SkillLibrary::primitives_only(&d);
        let model = KnownConditions { domain: &d };
        let curriculum = d.curriculum.iter().take(goals);
        for goal in curriculum.chain(d.goal.as_ref()) {
            for budget in [300, 3_000, 30_000, 300_000] {
                let mut fast = Prepared::fixed(&library, &model);
                let mut search = Search::new(&mut fast, &model, goal, budget, &[]);
                let got = search.run(&d.start);
                let mut plain = Prepared::new(&library, &model);
                let mut reference = Search::new(&mut plain, &model, goal, budget, &[]);
                reference.plain = true;
                let want = reference.run(&d.start);
                budget_runs += usize::from(want == Err(SearchFailed::Budget));
                if want == Err(SearchFailed::Unreachable) {
                    assert_eq!(got, want, "{file} budget {budget}");
                }
                if let Ok(p) = &got {
                    assert!(valid(&d, p, goal), "{file} budget {budget}: {p:?}");
                    answered += 1;
                }
                if let (Ok(p), Ok(q)) = (&got, &want) {
                    len += p.len();
                    plain_len += q.len();
                }
                plain_answered += usize::from(want.is_ok());
            }
        }
    }
    assert!(budget_runs > 5, "budget ran out {budget_runs} times");
    assert!(answered >= plain_answered, "{answered} < {plain_answered}");
    assert!(len <= plain_len, "{len} > {plain_len}");
}

/// While learning, successors are estimated only when taken off the open
/// list, and an estimate counts what it reads: wherever the plain search
/// finds a plan or proves there is none within its budget, the deferred one
/// gives the same answer (or, having finished A* where the plain one ran
/// out of its share, a shorter plan) with no more work; where the plain
/// one runs out, the deferred one may still answer.
#[test]
fn deferred_estimates_give_the_plain_answer_with_less_work() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let (mut less, mut rescued) = (0, 0);
    for (file, goals) in [
        ("examples/random100-all.hpd", 12),
        ("examples/crafting.hpd", 40),
        ("examples/baking.hpd", 40),
    ] {
        let d = crate::lower::load(&root.join(file), &[])
            .unwrap_or_else(|_| panic!("{file} loads"))
            .domain;
        let library = SkillLibrary::primitives_only(&d);
        let model = KnownConditions { domain: &d };
        let curriculum = d.curriculum.iter().take(goals);
        for goal in curriculum.chain(d.goal.as_ref()) {
            for budget in [3_000, 30_000, 300_000, 3_000_000] {
                // `Prepared::new` is what a learning agent searches with.
                let mut deferred = Prepared::new(&library, &model);
                let mut search = Search::new(&mut deferred, &model, goal, budget, &[]);
                // Deferral alone (the cone's pruning is the next test's).
                search.prune = false;
                // At the default budget the shipped examples keep the
                // eager search (their learning runs stay as they were).
                assert!(budget < DEFAULT_WORK_BUDGET || !search.deferred, "{file}");
                let got = search.run(&d.start);
                let mut plain = Prepared::new(&library, &model);
                let mut reference = Search::new(&mut plain, &model, goal, budget, &[]);
                reference.plain = true;
                let want = reference.run(&d.start);
                if want == Err(SearchFailed::Budget) {
                    rescued += usize::from(got.is_ok());
                    continue;
                }
                assert!(search.stats.work <= reference.stats.work, "{file}");
                match (&got, &want) {
                    // The plain search left A* with h-max for lack of
                    // budget; the deferred one finished it: a shortest plan.
                    (Ok(a), Ok(b)) if a != b => {
                        assert!(a.len() <= b.len(), "{file} budget {budget}");
                        continue;
                    }
                    _ => assert_eq!(got, want, "{file} budget {budget}"),
                }
                less += usize::from(search.stats.work < reference.stats.work);
            }
        }
    }
    assert!(less > 20, "less work in {less} searches");
    assert!(
        rescued > 0,
        "no search answered where the plain one ran out"
    );
}

/// While conditions are learned, a view kept across searches (as the agent
/// keeps it while [`ConditionModel::summaries_version`] stays the same)
/// remembers its tables and estimates: after random steps on a shipped
/// example, every search over it gives the plan, the expansions and the
/// work of a search over a view made afresh, from repeated and nearby
/// states, towards goals that change.
#[test]
fn a_kept_view_searches_as_a_fresh_one() {
    use crate::learn::conditions::{version_space::VersionSpace, LearnerParams};
    use rand::Rng;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let d = crate::lower::load(&root.join("examples/random100-all.hpd"), &[])
        .expect("random100-all loads")
        .domain;
    let library = SkillLibrary::primitives_only(&d);
    let truth = KnownConditions { domain: &d };
    let mut model = VersionSpace::new(&d, &LearnerParams::default());
    let mut rng = crate::sim::rng_for(3, 0);
    let goals: Vec<&Cube> = d.curriculum.iter().take(6).collect();
    let primitives: Vec<SkillId> = d.primitives().collect();
    let mut kept: Option<(Prepared, Option<u64>)> = None;
    let mut s = d.start.clone();
    let (mut searches, mut answered, mut hits) = (0, 0, 0);
    for step in 0..400 {
        let k = primitives[rng.gen_range(0..primitives.len())];
        let ok = !truth.fails_in(k, &s);
        model.observe(k, &s, ok);
        if ok {
            library.primitive_effect_change(k).apply(&mut s);
        }
        if step % 3 != 0 {
            continue;
        }
        let version = model.summaries_version();
        if kept.as_ref().map(|k| k.1) != Some(version) {
            hits += kept.as_ref().map_or(0, |k| k.0.scratch.memo.hits);
            kept = Some((Prepared::new(&library, &model), version));
        }
        let view = &mut kept.as_mut().expect("made above").0;
        // The same state twice, towards a goal that changes every 30
        // steps (as the curriculum's does).
        let goal = goals[(step / 30) % goals.len()];
        for goal in [goal, goal] {
            // The agent's budget: eager estimates on this domain (the
            // memo is for them; deferred ones are not remembered).
            let budget = DEFAULT_WORK_BUDGET;
            let mut search = Search::new(&mut *view, &model, goal, budget, &[]);
            assert!(!search.deferred);
            let got = search.run(&s);
            let got_stats = search.stats;
            let mut fresh = Prepared::new(&library, &model);
            let mut reference = Search::new(&mut fresh, &model, goal, budget, &[]);
            let want = reference.run(&s);
            assert_eq!(got, want, "step {step}");
            assert_eq!(got_stats, reference.stats, "step {step}");
            searches += 1;
            answered += usize::from(got.is_ok());
        }
    }
    hits += kept.map_or(0, |k| k.0.scratch.memo.hits);
    assert!(searches > 200 && answered > 30, "{searches} {answered}");
    assert!(hits > 1000, "estimates remembered: {hits}");
}

/// A view made again from the one kept ([`Prepared::renewed`]) is the view
/// made afresh: after random steps of a learner on a shipped example and on
/// a generated 1,000-variable domain (where the belief before a first
/// success grows, and every skill's planning condition moves on another's
/// first success), at every change of the summaries the renewed view has
/// the fresh one's steps, effects, believed conditions and relaxed
/// alternatives, and searches as it does.
#[test]
fn a_renewed_view_is_a_fresh_one() {
    use crate::learn::conditions::{version_space::VersionSpace, LearnerParams};
    use rand::Rng;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let small = crate::lower::load(&root.join("examples/random100-all.hpd"), &[])
        .expect("random100-all loads")
        .domain;
    let large = crate::gen::random(&crate::gen::RandomParams {
        vars: 1000,
        seed: 5,
        ..crate::gen::RandomParams::default()
    })
    .expect("generates")
    .to_domain();
    let (mut renewals, mut taken, mut remade) = (0, 0, 0);
    for (d, steps) in [(&small, 600), (&large, 300)] {
        let library = SkillLibrary::primitives_only(d);
        let truth = KnownConditions { domain: d };
        let mut model = VersionSpace::new(d, &LearnerParams::default());
        let mut rng = crate::sim::rng_for(7, 0);
        let primitives: Vec<SkillId> = d.primitives().collect();
        let goal = d.curriculum.first().expect("a curriculum").clone();
        let mut kept: Option<(Prepared, Option<u64>)> = None;
        let mut s = d.start.clone();
        for step in 0..steps {
            // Mostly skills that run here, so that skills succeed (and
            // first successes move every planning condition).
            let runnable: Vec<SkillId> = primitives
                .iter()
                .copied()
                .filter(|&k| !truth.fails_in(k, &s))
                .collect();
            let k = if !runnable.is_empty() && rng.gen_bool(0.5) {
                runnable[rng.gen_range(0..runnable.len())]
            } else {
                primitives[rng.gen_range(0..primitives.len())]
            };
            let ok = !truth.fails_in(k, &s);
            model.observe(k, &s, ok);
            if ok {
                library.primitive_effect_change(k).apply(&mut s);
            }
            let version = model.summaries_version();
            if kept.as_ref().map(|k| k.1) == Some(version) {
                continue;
            }
            let old = kept.take().map(|k| k.0);
            let before: Vec<Option<Condition>> =
                old.as_ref().map_or_else(Vec::new, |o| o.conditions.clone());
            let mut view = Prepared::renewed(&library, &model, old);
            let mut fresh = Prepared::new(&library, &model);
            let ids = |p: &Prepared| p.steps.iter().map(|a| a.id).collect::<Vec<_>>();
            assert_eq!(ids(&view), ids(&fresh), "step {step}");
            assert_eq!(view.effects, fresh.effects, "step {step}");
            assert_eq!(view.one_word, fresh.one_word, "step {step}");
            assert_eq!(view.conditions, fresh.conditions, "step {step}");
            assert_eq!(view.believed, fresh.believed, "step {step}");
            assert_eq!(view.alternatives, fresh.alternatives, "step {step}");
            if !before.is_empty() {
                renewals += 1;
                let same = before
                    .iter()
                    .zip(&fresh.conditions)
                    .filter(|(a, b)| a == b)
                    .count();
                taken += same;
                remade += fresh.conditions.len() - same;
            }
            let budget = DEFAULT_WORK_BUDGET;
            let got = Search::new(&mut view, &model, &goal, budget, &[]).run(&s);
            let want = Search::new(&mut fresh, &model, &goal, budget, &[]).run(&s);
            assert_eq!(got, want, "step {step}");
            kept = Some((view, version));
        }
    }
    assert!(renewals > 100, "{renewals} renewals");
    assert!(
        taken > 10 * remade && remade > 100,
        "{taken} taken, {remade} remade"
    );
}

/// While conditions are learned the search expands only the goal's cone of
/// the believed conditions (every step at a node where a cone step is
/// refuted beyond its summary): after random steps of a learner on shipped
/// examples, with the steps seen failing refuted, the pruned search gives
/// the unpruned one's answer under the same belief, a plan of the same
/// length that the belief allows, with fewer expansions' worth of nodes.
#[test]
fn the_learning_cone_search_plans_as_long_as_the_unpruned_one() {
    use crate::learn::conditions::{version_space::VersionSpace, LearnerParams};
    use rand::Rng;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let (mut compared, mut planned, mut refuted_runs, mut fewer) = (0, 0, 0, 0);
    for (file, seed) in [
        ("examples/random100-all.hpd", 3),
        ("examples/crafting.hpd", 4),
        ("examples/baking.hpd", 5),
    ] {
        let d = crate::lower::load(&root.join(file), &[])
            .unwrap_or_else(|_| panic!("{file} loads"))
            .domain;
        let library = SkillLibrary::primitives_only(&d);
        let truth = KnownConditions { domain: &d };
        let mut model = VersionSpace::new(&d, &LearnerParams::default());
        let mut rng = crate::sim::rng_for(seed, 0);
        let goals: Vec<&Cube> = d.curriculum.iter().chain(d.goal.as_ref()).collect();
        let primitives: Vec<SkillId> = d.primitives().collect();
        let mut s = d.start.clone();
        let mut refuted: Vec<(SkillId, State)> = Vec::new();
        for step in 0..300 {
            let k = primitives[rng.gen_range(0..primitives.len())];
            let ok = !truth.fails_in(k, &s);
            model.observe(k, &s, ok);
            if ok {
                library.primitive_effect_change(k).apply(&mut s);
            } else if refuted.len() < 8 {
                refuted.push((k, s.clone()));
            }
            if step % 5 != 0 {
                continue;
            }
            let goal = goals[(step / 20) % goals.len()];
            for refuted in [&[][..], &refuted[..]] {
                let budget = DEFAULT_WORK_BUDGET;
                let mut view = Prepared::new(&library, &model);
                let mut search = Search::new(&mut view, &model, goal, budget, refuted);
                // (Pruned as at 1,000 variables and up.)
                search.prune = true;
                let got = search.run(&s);
                let got_nodes = search
                    .prepared
                    .scratch
                    .nodes
                    .as_ref()
                    .map_or(0, |n| n.len());
                let mut full = Prepared::new(&library, &model);
                let mut reference = Search::new(&mut full, &model, goal, budget, refuted);
                reference.prune = false;
                let want = reference.run(&s);
                let want_nodes = reference
                    .prepared
                    .scratch
                    .nodes
                    .as_ref()
                    .map_or(0, |n| n.len());
                compared += 1;
                refuted_runs += usize::from(!refuted.is_empty());
                match (&got, &want) {
                    (Ok(p), Ok(q)) => {
                        assert_eq!(p.len(), q.len(), "{file} step {step}: {p:?} {q:?}");
                        let mut at = s.clone();
                        for &k in p {
                            let effect = library.primitive_effect_change(k);
                            assert!(!model.fails_in(k, &at) && !effect.holds_in(&at));
                            assert!(!refuted.iter().any(|(r, x)| *r == k && *x == at));
                            effect.apply(&mut at);
                        }
                        assert!(goal.holds(&at), "{file} step {step}");
                        planned += usize::from(!p.is_empty());
                    }
                    _ => assert_eq!(got, want, "{file} step {step}"),
                }
                fewer += usize::from(got_nodes < want_nodes);
            }
        }
    }
    assert!(
        compared > 300 && refuted_runs > 100,
        "{compared} {refuted_runs}"
    );
    assert!(planned > 100, "{planned} plans");
    assert!(fewer > 50, "fewer nodes in {fewer} searches");
}
