//! Planner and executor tests on tiny hand-made domains whose optimal plans
//! are known.

use super::*;
use crate::ir::{Bits, Condition, Cube, Domain, Effect, Precondition, Primitive, Skill, SkillKind};
use crate::ir::{SkillId, State};
use crate::library::{ConditionModel, KnownConditions, LearnOutcome, SkillLibrary, SkillRef};
use crate::sim::Rng64;
use crate::sim::{rng_for, Simulator};
use crate::testing::validate_plan;

/// One planning call with a fresh [`Planner`].
fn plan(
    lib: &SkillLibrary,
    m: &dyn ConditionModel,
    s: &State,
    g: &Cube,
    rec_max: usize,
    rng: &mut Rng64,
) -> Result<Vec<SkillRef>, PlanFailed> {
    Planner::new(lib, m).plan(m, s, g, rec_max, rng)
}

/// Skills: (name, effect var, condition vars (conjunction), belief).
fn domain(vars: &[&str], skills: &[(&str, usize, &[usize])]) -> Domain {
    let n = vars.len();
    Domain {
        name: "t".into(),
        vars: vars.iter().map(|s| s.to_string()).collect(),
        skills: skills
            .iter()
            .map(|(name, e, pre)| Skill {
                name: name.to_string(),
                kind: SkillKind::Primitive(Primitive {
                    pre: Precondition::Known(if pre.is_empty() {
                        Condition::always(n)
                    } else {
                        Condition::from_cube(Cube::from_literals(n, pre.iter().map(|&p| (p, true))))
                    }),
                    effect: Effect::from_literals(n, [(*e, true)]),
                    fail: 0.0,
                    belief: None,
                }),
            })
            .collect(),
        noise: 0.0,
        start: Bits::zeros(n),
        curriculum: vec![],
        goal: None,
    }
}

fn goal(n: usize, vars: &[usize]) -> Cube {
    Cube::from_literals(n, vars.iter().map(|&v| (v, true)))
}

fn chain() -> Domain {
    // a → b → c, and d independent.
    domain(
        &["a", "b", "c", "d"],
        &[
            ("make_a", 0, &[]),
            ("make_b", 1, &[0]),
            ("make_c", 2, &[1]),
            ("make_d", 3, &[]),
        ],
    )
}

#[test]
fn regression_on_a_chain_is_optimal_and_respects_rec_max() {
    let d = chain();
    let lib = SkillLibrary::from_domain(&d);
    let m = KnownConditions { domain: &d };
    let mut rng = rng_for(0, 2);
    // Three skills chained: recursion levels 0, 1, 2, so rec_max 2 is
    // enough (the paper's `rec > rec_max` bound) and rec_max 1 is not.
    let full = vec![
        SkillRef::Primitive(0),
        SkillRef::Primitive(1),
        SkillRef::Primitive(2),
    ];
    let p = plan(&lib, &m, &d.start, &goal(4, &[2]), 3, &mut rng).unwrap();
    assert_eq!(p, full);
    let p = plan(&lib, &m, &d.start, &goal(4, &[2]), 2, &mut rng).unwrap();
    assert_eq!(p, full);
    assert_eq!(
        plan(&lib, &m, &d.start, &goal(4, &[2]), 1, &mut rng),
        Err(PlanFailed)
    );
    // From a state where `a` holds, one level less is needed.
    let s = Bits::from_indices(4, [0]);
    let p = plan(&lib, &m, &s, &goal(4, &[2]), 1, &mut rng).unwrap();
    assert_eq!(p, vec![SkillRef::Primitive(1), SkillRef::Primitive(2)]);
}

#[test]
fn closest_condition_wins_then_the_later_skill() {
    // Two ways to get `c`: via_b needs b (distance 1), direct needs nothing.
    let d = domain(
        &["a", "b", "c"],
        &[
            ("make_b", 1, &[0]),
            ("via_b", 2, &[1]),
            ("direct", 2, &[]),
            ("also_direct", 2, &[]),
        ],
    );
    let lib = SkillLibrary::from_domain(&d);
    let m = KnownConditions { domain: &d };
    let mut rng = rng_for(0, 2);
    let r = Planner::new(&lib, &m).closest_skill(&m, &d.start, &goal(3, &[2]), &mut rng);
    // Equal distance 0: the most recently added (reversed order) wins.
    assert_eq!(r, Some(SkillRef::Primitive(3)));
    let s = Bits::from_indices(3, [1]);
    // With b holding all three are at distance 0: still the last one.
    assert_eq!(
        Planner::new(&lib, &m).closest_skill(&m, &s, &goal(3, &[2]), &mut rng),
        Some(SkillRef::Primitive(3))
    );
}

#[test]
fn a_goal_that_holds_gets_a_random_skill() {
    let d = chain();
    let lib = SkillLibrary::from_domain(&d);
    let m = KnownConditions { domain: &d };
    let mut rng = rng_for(1, 2);
    let s = Bits::from_indices(4, [0, 1, 2, 3]);
    let mut seen = std::collections::BTreeSet::new();
    for _ in 0..200 {
        let p = plan(&lib, &m, &s, &goal(4, &[2]), 3, &mut rng).unwrap();
        assert_eq!(p.len(), 1);
        seen.insert(p[0]);
    }
    assert_eq!(seen.len(), 4, "every skill is drawn: {seen:?}");
}

#[test]
fn composite_condition_walks_the_plan_backwards() {
    let d = chain();
    let mut lib = SkillLibrary::from_domain(&d);
    let m = KnownConditions { domain: &d };
    let mut rng = rng_for(0, 2);
    // Learn [make_b, make_c] from a state where a holds: it needs a.
    let start = Bits::from_indices(4, [0]);
    let out = lib.learn_trajectory(&start, &goal(4, &[2]), &[1, 2], &m, &mut rng);
    let LearnOutcome::NewSkill(ids) = out else {
        panic!("{out:?}")
    };
    // Indexed under b and c, one copy each.
    assert_eq!(ids.len(), 2);
    let c = lib.condition(SkillRef::Composite(ids[0]), &d.start, &m, &mut rng);
    assert_eq!(c.literals().collect::<Vec<_>>(), vec![(0, true)]);
    assert!(lib.fails_in(SkillRef::Composite(ids[0]), &d.start, &m, &mut rng));
    assert_eq!(lib.flatten(SkillRef::Composite(ids[1])), vec![1, 2]);
    // The learned skill is preferred over make_c (most recent, same
    // distance 1 from the empty state): the plan is [make_a, skill(c)].
    let p = plan(&lib, &m, &d.start, &goal(4, &[2]), 3, &mut rng).unwrap();
    assert_eq!(p, vec![SkillRef::Primitive(0), SkillRef::Composite(ids[1])]);
}

#[test]
fn dedupe_keeps_longer_skills_out_of_keys_with_shorter_ones() {
    let d = chain();
    let mut lib = SkillLibrary::from_domain(&d);
    let m = KnownConditions { domain: &d };
    let mut rng = rng_for(0, 2);
    let s0 = d.start.clone();
    let LearnOutcome::NewSkill(first) =
        lib.learn_trajectory(&s0, &goal(4, &[1]), &[0, 1], &m, &mut rng)
    else {
        panic!()
    };
    assert_eq!(first.len(), 2, "under a and b");
    let LearnOutcome::NewSkill(second) =
        lib.learn_trajectory(&s0, &goal(4, &[2]), &[0, 1, 2], &m, &mut rng)
    else {
        panic!()
    };
    // Not under a or b (a 2-step learned skill is there), only under c.
    assert_eq!(second.len(), 1);
    assert_eq!(lib.composites[second[0]].key, Some((2, true)));
    // The same goal again, from the same start: another way for the
    // existing skill, not a new skill.
    let again = lib.learn_trajectory(&s0, &goal(4, &[2]), &[0, 3, 1, 2], &m, &mut rng);
    assert_eq!(again, LearnOutcome::AddedTo(vec![second[0]]));
    assert_eq!(lib.composites[second[0]].trajectories.len(), 2);
    assert_eq!(
        lib.composites[second[0]].plan().len(),
        3,
        "shortest way is the plan"
    );
}

#[test]
fn success_rules() {
    let e = Cube::from_literals(3, [(0, true)]);
    let before = Bits::zeros(3);
    let after = Bits::from_indices(3, [0]);
    let noisy = Bits::from_indices(3, [0, 2]);
    assert!(step_succeeded(&e, &before, &after, SuccessRule::Contains));
    assert!(step_succeeded(&e, &before, &noisy, SuccessRule::Contains));
    assert!(step_succeeded(&e, &before, &after, SuccessRule::Exact));
    assert!(!step_succeeded(&e, &before, &noisy, SuccessRule::Exact));
    assert!(
        !step_succeeded(&e, &after, &after, SuccessRule::Contains),
        "no change"
    );
    assert!(!step_succeeded(&e, &before, &before, SuccessRule::Contains));
}

#[test]
fn episode_with_the_goal_already_holding_takes_no_step() {
    let mut d = chain();
    d.start = Bits::from_indices(4, [2]);
    let lib = SkillLibrary::from_domain(&d);
    let mut m = KnownConditions { domain: &d };
    let mut agent = Agent::new(3);
    let mut env = Simulator::new(&d, 0);
    let mut rng = rng_for(0, 2);
    let ep = run_episode(
        &mut env,
        &lib,
        &mut m,
        &mut agent,
        &goal(4, &[2]),
        100,
        &mut rng,
    )
    .unwrap();
    assert!(ep.reached);
    assert!(ep.executed.is_empty());
    assert_eq!(ep.plan_calls, 0);
}

#[test]
fn failure_takes_one_random_step_then_replans() {
    // The agent wrongly believes make_b needs nothing.
    let mut d = chain();
    if let SkillKind::Primitive(p) = &mut d.skills[1].kind {
        p.belief = Some(Condition::always(4));
    }
    let lib = SkillLibrary::from_domain(&d);
    let mut m = KnownConditions { domain: &d };
    for seed in 0..20 {
        let mut agent = Agent::new(3);
        agent.record = Some(Vec::new());
        let mut env = Simulator::new(&d, seed);
        let mut rng = rng_for(seed, 2);
        let ep = run_episode(
            &mut env,
            &lib,
            &mut m,
            &mut agent,
            &goal(4, &[1]),
            100,
            &mut rng,
        )
        .unwrap();
        assert!(ep.reached, "seed {seed}");
        // First step: make_b (believed fine) fails.
        assert_eq!(ep.executed[0], 1);
        assert!(!ep.succeeded[0]);
        let events = agent.record.unwrap();
        let PlanEvent::AfterFailure { step: 1, random } = events[1] else {
            panic!("{events:?}")
        };
        // The random skill is the second step (its effect cannot already
        // hold: nothing holds yet).
        assert_eq!(SkillRef::Primitive(ep.executed[1]), random);
        // After the random step the agent plans afresh (unless the random
        // step was itself make_b and failed again).
        if ep.succeeded[1] {
            assert!(
                matches!(events[2], PlanEvent::Planned { step: 2, .. }),
                "{events:?}"
            );
        }
    }
}

#[test]
fn satisfied_heads_are_dropped() {
    // Plan [make_a, make_b, make_c]; the agent starts where a holds after
    // planning (a plan kept across episodes): make_a is skipped.
    let d = chain();
    let lib = SkillLibrary::from_domain(&d);
    let m = KnownConditions { domain: &d };
    let mut agent = Agent::new(3);
    let mut rng = rng_for(0, 2);
    let first = agent.next_step(
        &mut Planner::new(&lib, &m),
        &m,
        &d.start,
        &goal(4, &[2]),
        &mut rng,
    );
    assert_eq!(first, Some(0));
    let s = Bits::from_indices(4, [0]);
    assert_eq!(
        agent.next_step(
            &mut Planner::new(&lib, &m),
            &m,
            &s,
            &goal(4, &[2]),
            &mut rng
        ),
        Some(1)
    );
    assert_eq!(
        agent.current_plan(),
        Some(vec![SkillRef::Primitive(1), SkillRef::Primitive(2)])
    );
}

#[test]
fn validator_checks_preconditions_and_goal() {
    let d = chain();
    let v = validate_plan(&d, &d.start, &[0, 1, 2], &goal(4, &[2]));
    assert!(v.is_valid());
    let v = validate_plan(&d, &d.start, &[1, 0, 1, 2], &goal(4, &[2]));
    assert_eq!(v.failed_steps, vec![0]);
    assert!(v.goal_reached);
    assert!(!validate_plan(&d, &d.start, &[0, 1], &goal(4, &[2])).goal_reached);
}

#[test]
fn flat_goal_regression_solves_a_long_chain() {
    // 90 variables in a chain: beyond the hierarchical rec_max 3, within
    // the flat baseline's 100 (a longer chain makes the first call fail and
    // the agent walk randomly, as the reference's does).
    let n = 90;
    let names: Vec<String> = (0..n).map(|i| format!("v{i}")).collect();
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let pres: Vec<Vec<usize>> = (0..n)
        .map(|i| if i == 0 { vec![] } else { vec![i - 1] })
        .collect();
    let skill_names: Vec<String> = (0..n).map(|i| format!("s{i}")).collect();
    let specs: Vec<(&str, usize, &[usize])> = (0..n)
        .map(|i| (skill_names[i].as_str(), i, pres[i].as_slice()))
        .collect();
    let d = domain(&refs, &specs);
    let g = goal(n, &[n - 1]);
    let ep = goal_regression_episode(&d, &g, 0, 2000).unwrap();
    assert!(ep.reached);
    assert_eq!(ep.executed.len(), n, "optimal: one step per variable");
    assert!(validate_plan(&d, &d.start, &ep.executed, &g).is_valid());
}

/// `make_c` needs `a & b`; Algorithm 1 picks one skill (the later key,
/// `make_b`) for the whole condition, so the plan is `[make_b, make_c]`
/// and `make_c` is reached with `a` still false.
fn half_planned_condition() -> Domain {
    domain(
        &["a", "b", "c"],
        &[
            ("make_a", 0, &[]),
            ("make_b", 1, &[]),
            ("make_c", 2, &[0, 1]),
        ],
    )
}

fn episode_on(d: &Domain, agent: &mut Agent, seed: u64) -> EpisodeResult {
    let lib = SkillLibrary::from_domain(d);
    let mut m = KnownConditions { domain: d };
    let mut env = Simulator::new(d, seed);
    let mut rng = rng_for(seed, 2);
    run_episode(&mut env, &lib, &mut m, agent, &goal(3, &[2]), 100, &mut rng).unwrap()
}

#[test]
fn faithful_executor_runs_a_step_whose_condition_the_plan_missed() {
    let d = half_planned_condition();
    for seed in 0..10 {
        let ep = episode_on(&d, &mut Agent::new(3), seed);
        assert!(ep.reached, "seed {seed}");
        // The reference executes the lazy plan as is: make_b, then make_c
        // fails because nothing planned for `a`.
        assert_eq!(&ep.executed[..2], &[1, 2], "seed {seed}");
        assert!(!ep.succeeded[1], "seed {seed}");
    }
}

#[test]
fn check_conditions_replans_instead_of_executing_a_blocked_step() {
    let d = half_planned_condition();
    for seed in 0..10 {
        let mut agent = Agent::new(3);
        agent.check_conditions = true;
        agent.record = Some(Vec::new());
        let ep = episode_on(&d, &mut agent, seed);
        assert!(ep.reached, "seed {seed}");
        // make_b; make_c is blocked (a is false): plan afresh from the
        // observed state, which now plans for `a`.
        assert_eq!(ep.executed, vec![1, 0, 2], "seed {seed}");
        assert!(ep.succeeded.iter().all(|&ok| ok), "seed {seed}");
        let events = agent.record.unwrap();
        assert!(
            matches!(events.as_slice(), [PlanEvent::Planned { step: 0, .. }, PlanEvent::Planned { step: 1, plan }]
                if plan == &vec![SkillRef::Primitive(0), SkillRef::Primitive(2)]),
            "{events:?}"
        );
    }
}

#[test]
fn check_conditions_replans_before_expanding_a_blocked_composite() {
    // A composite whose computed condition (`a`) does not hold at the head
    // is not expanded: the agent plans afresh and achieves `a` first.
    let d = domain(
        &["a", "b", "c"],
        &[("make_a", 0, &[]), ("make_b", 1, &[0]), ("make_c", 2, &[1])],
    );
    let mut lib = SkillLibrary::from_domain(&d);
    let m = KnownConditions { domain: &d };
    let mut rng = rng_for(0, 2);
    let LearnOutcome::NewSkill(ids) = lib.learn_trajectory(
        &Bits::from_indices(3, [0]),
        &goal(3, &[2]),
        &[1, 2],
        &m,
        &mut rng,
    ) else {
        panic!("a skill must be learned");
    };
    let bc = SkillRef::Composite(ids[0]);
    let mut agent = Agent::new(3);
    agent.check_conditions = true;
    agent.push_plan(&[bc]);
    let first = agent.next_step(
        &mut Planner::new(&lib, &m),
        &m,
        &d.start,
        &goal(3, &[2]),
        &mut rng,
    );
    assert_eq!(first, Some(0), "make_a before the composite's steps");
    let mut faithful = Agent::new(3);
    faithful.push_plan(&[bc]);
    let first = faithful.next_step(
        &mut Planner::new(&lib, &m),
        &m,
        &d.start,
        &goal(3, &[2]),
        &mut rng,
    );
    assert_eq!(first, Some(1), "the reference expands it as is");
}

/// Known conditions that always propose `make_a` as a probe while `a` is
/// false.
struct ProbeA<'d>(KnownConditions<'d>);

impl ConditionModel for ProbeA<'_> {
    fn condition(&self, k: SkillId, s: &State, rng: &mut Rng64) -> Cube {
        self.0.condition(k, s, rng)
    }
    fn fails_in(&self, k: SkillId, s: &State) -> bool {
        self.0.fails_in(k, s)
    }
    fn is_ready(&self, k: SkillId) -> bool {
        self.0.is_ready(k)
    }
    fn observe(&mut self, k: SkillId, s: &State, ok: bool) {
        self.0.observe(k, s, ok)
    }
    fn summary(&self, k: SkillId) -> crate::library::ConditionSummary {
        self.0.summary(k)
    }
    fn probe(&self, s: &State, _rng: &mut Rng64) -> Option<SkillId> {
        (!s.get(0)).then_some(0)
    }
}

#[test]
fn probes_run_before_plan_steps_and_stop_when_probing_is_off() {
    // make_c needs a & b; the plan is make_a, make_b, make_c. A probe of
    // make_a comes first, the plan goes on without repeating it, and the
    // trajectory marks it.
    let d = half_planned_condition();
    let lib = SkillLibrary::from_domain(&d);
    let mut m = ProbeA(KnownConditions { domain: &d });
    let mut env = Simulator::new(&d, 0);
    let mut rng = rng_for(0, 2);
    let mut agent = Agent::new(3);
    agent.explore_probe = true;
    let ep = run_episode(
        &mut env,
        &lib,
        &mut m,
        &mut agent,
        &goal(3, &[2]),
        100,
        &mut rng,
    )
    .unwrap();
    assert!(ep.reached);
    assert_eq!(ep.executed, vec![0, 1, 2]);
    assert_eq!(ep.probes, vec![true, false, false]);
    // Probing off (the test episode): the same model's proposals are
    // ignored, and the last episode's probe leaves no trace.
    agent.explore_probe = false;
    agent.forget_plan();
    let ep = run_episode(
        &mut env,
        &lib,
        &mut m,
        &mut agent,
        &goal(3, &[2]),
        100,
        &mut rng,
    )
    .unwrap();
    assert!(ep.reached);
    assert!(ep.probes.iter().all(|&p| !p), "{:?}", ep.probes);
}

/// A learner whose every condition draw for `make_c` alternates between
/// `a` (even draws) and `b` (odd draws); `make_c` is known to fail.
struct Alternating {
    draws: std::cell::Cell<usize>,
}

impl ConditionModel for Alternating {
    fn condition(&self, skill: SkillId, _s: &State, _rng: &mut Rng64) -> Cube {
        if skill != 2 {
            return Cube::empty(3);
        }
        let n = self.draws.get();
        self.draws.set(n + 1);
        goal(3, &[n % 2])
    }
    fn fails_in(&self, skill: SkillId, _s: &State) -> bool {
        skill == 2
    }
    fn is_ready(&self, _skill: SkillId) -> bool {
        true
    }
    fn observe(&mut self, _skill: SkillId, _s: &State, _success: bool) {}
    fn summary(&self, _skill: SkillId) -> crate::library::ConditionSummary {
        crate::library::ConditionSummary {
            condition: None,
            samples: 0,
            successes: 0,
            ready: true,
        }
    }
}

#[test]
fn a_composite_that_fails_plans_for_a_fresh_draw_of_its_condition() {
    // The reference asks a learned skill whether it fails (one draw of the
    // sampled primitive conditions) and then, for the next goal, for its
    // condition again (another draw).
    let d = domain(
        &["a", "b", "c"],
        &[("make_a", 0, &[]), ("make_b", 1, &[]), ("make_c", 2, &[0])],
    );
    let mut lib = SkillLibrary::from_domain(&d);
    let m = Alternating {
        draws: std::cell::Cell::new(0),
    };
    let mut rng = rng_for(0, 2);
    let learned = lib.learn_trajectory(&d.start, &goal(3, &[2]), &[2], &m, &mut rng);
    let LearnOutcome::NewSkill(ids) = learned else {
        panic!("{learned:?}");
    };
    let composite = SkillRef::Composite(ids[0]);
    // Draws: 0 (`a`) and 1 (`b`) for the closest-skill distances of the
    // composite and of `make_c`; 2 (`a`) finds the composite failing; 3
    // (`b`) is the goal planned for.
    let p = plan(&lib, &m, &d.start, &goal(3, &[2]), REC_MAX, &mut rng).unwrap();
    assert_eq!(p, vec![SkillRef::Primitive(1), composite]);
    assert_eq!(m.draws.get(), 4);
}

/// A retired copy frees its skill and reads as an empty one, under the
/// same id; the others keep theirs, and nothing may change it.
#[test]
fn a_retired_copy_reads_as_an_empty_skill() {
    let d = chain();
    let mut lib = SkillLibrary::from_domain(&d);
    let m = KnownConditions { domain: &d };
    let mut rng = rng_for(0, 2);
    let LearnOutcome::NewSkill(ids) =
        lib.learn_trajectory(&d.start, &goal(4, &[1]), &[0, 1], &m, &mut rng)
    else {
        panic!()
    };
    let (gone, kept) = (ids[0], ids[1]);
    let before = lib.composites[kept].clone();
    let n = lib.composites.len();
    lib.composites.retire(gone);
    assert_eq!(lib.composites.len(), n, "ids do not move");
    assert!(lib.composites.is_retired(gone) && !lib.composites.is_retired(kept));
    let r = &lib.composites[gone];
    assert!(r.trajectories.is_empty() && r.refined.is_none() && r.key.is_none());
    assert!(r.plan().is_empty() && r.effect.literals().next().is_none());
    assert!(lib.composites.get_mut(gone).is_none());
    assert_eq!(lib.composites[kept], before);
    assert_eq!(lib.composites.iter().count(), n);
    assert!(lib.composites.get(n).is_none());
}

/// `--choice keyed`: adding an unrelated skill and variable (here, first,
/// so every index shifts) changes no random choice but those the new
/// skill wins; `--choice indexed` shifts many. And keyed choice still
/// reaches every skill.
#[test]
fn keyed_choice_ignores_unrelated_additions() {
    let names = |d: &Domain, lib: &SkillLibrary, seed: u64| -> Vec<String> {
        let mut rng = rng_for(seed, 2);
        (0..200)
            .map(|_| match choice::random_skill(lib, &mut rng) {
                Some(SkillRef::Primitive(k)) => d.skills[k].name.clone(),
                other => format!("{other:?}"),
            })
            .collect()
    };
    let small = chain();
    let big = domain(
        &["w", "a", "b", "c", "d"],
        &[
            ("make_w", 0, &[]),
            ("make_a", 1, &[]),
            ("make_b", 2, &[1]),
            ("make_c", 3, &[2]),
            ("make_d", 4, &[]),
        ],
    );
    let run = |keyed: bool| {
        let mut a = SkillLibrary::from_domain(&small);
        let mut b = SkillLibrary::from_domain(&big);
        a.keyed_choice = keyed;
        b.keyed_choice = keyed;
        (names(&small, &a, 9), names(&big, &b, 9))
    };
    let (a, b) = run(true);
    let moved = a
        .iter()
        .zip(&b)
        .filter(|(x, y)| x != y && y.as_str() != "make_w")
        .count();
    assert_eq!(moved, 0, "keyed: {a:?}\n{b:?}");
    assert_eq!(a.iter().collect::<std::collections::BTreeSet<_>>().len(), 4);
    let (a, b) = run(false);
    let moved = a
        .iter()
        .zip(&b)
        .filter(|(x, y)| x != y && y.as_str() != "make_w")
        .count();
    assert!(moved > 20, "indexed choices shift: {moved}");
}

/// The random draw's fallback (the drawn key's list is empty) indexes all
/// lists one after the other; the library finds that skill through its
/// lists' lengths. Against the plain computation (collecting every list)
/// over a library whose lists grow and are emptied again, by both removal
/// paths (a copy with a key, and ids without one).
#[test]
fn the_random_draw_fallback_agrees_with_collecting_every_list() {
    let d = chain();
    let mut lib = SkillLibrary::from_domain(&d);
    let m = KnownConditions { domain: &d };
    let mut rng = rng_for(0, 2);
    let LearnOutcome::NewSkill(ids) =
        lib.learn_trajectory(&d.start, &goal(4, &[1]), &[0, 1], &m, &mut rng)
    else {
        panic!()
    };
    let check = |lib: &SkillLibrary| {
        let all: Vec<SkillRef> = lib
            .keys()
            .iter()
            .flat_map(|k| lib.skills_under(*k).iter().copied())
            .collect();
        assert_eq!(lib.indexed_count(), all.len());
        for (i, r) in all.iter().enumerate() {
            assert_eq!(lib.nth_indexed(i), Some(*r), "{i}");
        }
        assert_eq!(lib.nth_indexed(all.len()), None);
        for (p, k) in lib.keys().iter().enumerate() {
            assert_eq!(lib.list_at(p), lib.skills_under(*k));
        }
        let (mut a, mut b) = (rng_for(7, 3), rng_for(7, 3));
        for _ in 0..300 {
            assert_eq!(
                choice::random_skill(lib, &mut a),
                choice::random_skill_collected(lib, &mut b)
            );
        }
    };
    check(&lib);
    // Ids past the library's copies have no key: removal scans every list.
    let base = lib.composites.len() + 10;
    let mut x: u64 = 12345;
    let mut next = |n: u64| {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (x >> 33) % n
    };
    let n = d.num_vars() as u64;
    for round in 0..6 {
        for j in 0..40 {
            let k = (next(n) as usize, next(2) == 1);
            lib.push_under(k, SkillRef::Composite(base + (round * 40 + j) % 23));
        }
        check(&lib);
        for _ in 0..5 {
            lib.take_out_of_index(base + next(23) as usize);
            check(&lib);
        }
    }
    for &c in &ids {
        lib.take_out_of_index(c);
    }
    check(&lib);
    for c in 0..23 {
        lib.take_out_of_index(base + c);
    }
    check(&lib);
}
