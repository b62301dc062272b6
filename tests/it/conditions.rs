//! Condition learners on synthetic data with known answers: OMP support
//! recovery, EM clusters, the version-space learner on conjunctions (with
//! and without noise) and disjunctions, omp-gmm on crafting-like data, and
//! determinism per seed.

use hpdc::ir::{Bits, Condition, Cube, Domain, Effect, Precondition, Primitive, Skill, SkillKind};
use hpdc::learn::conditions::gmm::{Gmm, GmmOptions};
use hpdc::learn::conditions::omp::{omp, GramProblem};
use hpdc::learn::conditions::version_space::{Mode, VersionSpace};
use hpdc::learn::conditions::{new_learner, LearnerKind, LearnerParams, OmpGmm};
use hpdc::library::ConditionModel;
use hpdc::sim::{rng_for, Environment, Rng64, Simulator};
use rand::Rng;
use rand_distr::{Distribution, Poisson, StandardNormal};
use std::path::Path;

/// A domain where skill `i` sets variable `i` and needs its parents: all of
/// them (`any == false`) or at least one.
fn dag_domain(
    name: &str,
    vars: Vec<String>,
    parents: &[Vec<usize>],
    any: bool,
    noise: f64,
) -> Domain {
    let n = vars.len();
    let skills = parents
        .iter()
        .enumerate()
        .map(|(i, ps)| {
            let cond = if ps.is_empty() {
                Condition::always(n)
            } else if any {
                Condition {
                    cubes: ps
                        .iter()
                        .map(|&p| Cube::from_literals(n, [(p, true)]))
                        .collect(),
                }
            } else {
                Condition::from_cube(Cube::from_literals(n, ps.iter().map(|&p| (p, true))))
            };
            Skill {
                name: format!("make_{}", vars[i]),
                kind: SkillKind::Primitive(Primitive {
                    pre: Precondition::Known(cond),
                    effect: Effect::from_literals(n, [(i, true)]),
                    fail: 0.0,
                    belief: None,
                }),
            }
        })
        .collect();
    Domain {
        name: name.into(),
        vars,
        skills,
        noise,
        start: Bits::zeros(n),
        curriculum: vec![],
        goal: None,
    }
}

fn fixture_domain(file: &str, noise: f64) -> Domain {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/conditions")
        .join(file);
    let text = std::fs::read_to_string(&path).expect("fixture");
    let json: serde_json::Value = serde_json::from_str(&text).expect("fixture json");
    let vars: Vec<String> = json["vars"]
        .as_array()
        .expect("vars")
        .iter()
        .map(|v| v.as_str().expect("var").to_string())
        .collect();
    let parents: Vec<Vec<usize>> = json["skills"]
        .as_array()
        .expect("skills")
        .iter()
        .map(|s| {
            s["pre"]
                .as_array()
                .expect("pre")
                .iter()
                .map(|p| {
                    vars.iter()
                        .position(|v| v == p.as_str().expect("name"))
                        .expect("known")
                })
                .collect()
        })
        .collect();
    dag_domain(file, vars, &parents, false, noise)
}

/// A random DAG in the paper's manner: skill `i` has Poisson(2) parents
/// among the earlier variables.
fn random_domain(n: usize, any: bool, noise: f64, seed: u64) -> Domain {
    let mut rng = rng_for(seed, 77);
    let poisson = Poisson::new(2.0).expect("lambda");
    let parents: Vec<Vec<usize>> = (0..n)
        .map(|i| {
            let k = (poisson.sample(&mut rng) as usize).min(i);
            let mut ps: Vec<usize> = Vec::new();
            while ps.len() < k {
                let p = rng.gen_range(0..i);
                if !ps.contains(&p) {
                    ps.push(p);
                }
            }
            ps.sort_unstable();
            ps
        })
        .collect();
    dag_domain(
        "random",
        (0..n).map(|i| format!("v{i}")).collect(),
        &parents,
        any,
        noise,
    )
}

fn truth(d: &Domain, skill: usize) -> Condition {
    match &d.skills[skill].as_primitive().expect("primitive").pre {
        Precondition::Known(c) => c.clone(),
        Precondition::Unknown => unreachable!("fixtures have every pre"),
    }
}

/// Same condition up to the order of its cubes.
fn same_condition(a: &Condition, b: &Condition) -> bool {
    if a.is_always() || b.is_always() {
        return a.is_always() && b.is_always();
    }
    let mut x = a.cubes.clone();
    let mut y = b.cubes.clone();
    x.sort();
    y.sort();
    x == y
}

/// Explore as a curious agent would without a planner: every step, a
/// random skill whose effect does not hold yet, biased to the ones that
/// would work (the generator may use the truth; the learner never sees it).
fn explore(d: &Domain, learner: &mut dyn ConditionModel, episodes: usize, steps: usize, seed: u64) {
    // About 4 variables true at the start of a crafting episode, 3 of a
    // 100-variable one.
    let start_p = if d.num_vars() > 50 { 0.03 } else { 0.2 };
    explore_biased(d, learner, episodes, steps, seed, 0.3, start_p)
}

fn explore_biased(
    d: &Domain,
    learner: &mut dyn ConditionModel,
    episodes: usize,
    steps: usize,
    seed: u64,
    bias: f64,
    start_p: f64,
) {
    let mut rng: Rng64 = rng_for(seed, 99);
    for e in 0..episodes {
        // Every episode starts from a random state (each variable true with
        // probability `start_p`), so that variables the curriculum order makes
        // co-occur are sometimes apart: otherwise no data could tell them
        // apart.
        let mut start = d.clone();
        for v in 0..d.num_vars() {
            if rng.gen_bool(start_p) {
                start.start.set(v, true);
            }
        }
        let mut sim = Simulator::new(&start, seed * 1000 + e as u64);
        let mut s = sim.reset().expect("the simulator resets");
        for _ in 0..steps {
            let open: Vec<usize> = (0..d.skills.len())
                .filter(|&k| !d.skills[k].effect().holds_in(&s))
                .collect();
            if open.is_empty() {
                break;
            }
            let enabled: Vec<usize> = open
                .iter()
                .copied()
                .filter(|&k| truth(d, k).holds(&s))
                .collect();
            // What the planner does: mostly skills the learner believes
            // will work (testing its hypothesis), some that truly work
            // (progress), some at random.
            let believed: Vec<usize> = open
                .iter()
                .copied()
                .filter(|&k| !learner.fails_in(k, &s))
                .collect();
            // Near misses (one literal short of the truth) are the failures
            // that tell which literal matters.
            let near: Vec<usize> = open
                .iter()
                .copied()
                .filter(|&k| truth(d, k).distance(&s) == 1)
                .collect();
            let u: f64 = rng.gen();
            let k = if !enabled.is_empty() && u < bias {
                enabled[rng.gen_range(0..enabled.len())]
            } else if !near.is_empty() && u < bias + 0.2 {
                near[rng.gen_range(0..near.len())]
            } else if !believed.is_empty() && u < bias + 0.5 {
                believed[rng.gen_range(0..believed.len())]
            } else {
                open[rng.gen_range(0..open.len())]
            };
            let next = sim.step(k).expect("simulates");
            let success = d.skills[k].effect().holds_in(&next);
            learner.observe(k, &s, success);
            s = next;
        }
    }
}

fn right_count(d: &Domain, learner: &dyn ConditionModel) -> (usize, Vec<String>) {
    let mut right = 0;
    let mut wrong = Vec::new();
    for k in d.primitives() {
        let learned = learner
            .summary(k)
            .condition
            .unwrap_or_else(|| Condition::always(d.num_vars()));
        if same_condition(&learned, &truth(d, k)) {
            right += 1;
        } else {
            wrong.push(format!(
                "{}: learned {} true {}",
                d.skills[k].name,
                d.condition_to_string(&learned),
                d.condition_to_string(&truth(d, k))
            ));
        }
    }
    (right, wrong)
}

#[test]
fn omp_recovers_a_known_sparse_support_from_noiseless_data() {
    let (n, d) = (60, 30);
    let mut rng = rng_for(4, 0);
    let x: Vec<f64> = (0..n * d)
        .map(|_| if rng.gen_bool(0.4) { 1.0 } else { 0.0 })
        .collect();
    let w = [(3usize, 1.5), (11, -2.0), (20, 0.7)];
    let y: Vec<f64> = (0..n)
        .map(|r| w.iter().map(|&(c, wc)| wc * x[r * d + c]).sum())
        .collect();
    for normalise in [true, false] {
        let fit = omp(&GramProblem::from_samples(&x, &y, n, d, normalise), 1e-8);
        assert_eq!(fit.support(), vec![3, 11, 20], "normalise={normalise}");
        if !normalise {
            for &(c, wc) in &w {
                assert!(
                    (fit.coef[c] - wc).abs() < 1e-8,
                    "coefficient of {c}: {}",
                    fit.coef[c]
                );
            }
        }
    }
}

#[test]
fn em_separates_two_well_separated_clusters_in_three_dimensions() {
    let mut rng = rng_for(8, 0);
    let mut x = Vec::new();
    for i in 0..60 {
        let centre = if i < 20 {
            [0.0, 0.0, 1.0]
        } else {
            [1.0, 1.0, 0.0]
        };
        for c in centre {
            let z: f64 = rng.sample(StandardNormal);
            x.push(c + 0.05 * z);
        }
    }
    let g = Gmm::fit(&x, 60, 3, &GmmOptions::new(2), &mut rng).expect("fits");
    let mut comps: Vec<(f64, Vec<f64>)> = g.weights.iter().copied().zip(g.means.clone()).collect();
    comps.sort_by(|a, b| a.0.total_cmp(&b.0));
    assert!(
        (comps[0].0 - 1.0 / 3.0).abs() < 1e-6 && (comps[1].0 - 2.0 / 3.0).abs() < 1e-6,
        "{comps:?}"
    );
    let expect = [[0.0, 0.0, 1.0], [1.0, 1.0, 0.0]];
    for (c, e) in comps.iter().zip(expect) {
        for (m, t) in c.1.iter().zip(e) {
            assert!((m - t).abs() < 0.05, "{comps:?}");
        }
    }
}

#[test]
fn version_space_learns_every_crafting_condition_exactly() {
    let d = fixture_domain("crafting.json", 0.0);
    let mut vs = VersionSpace::new(&d, &LearnerParams::default());
    explore(&d, &mut vs, 100, 60, 1);
    let (right, wrong) = right_count(&d, &vs);
    assert_eq!(right, 22, "{wrong:#?}");
}

#[test]
fn version_space_is_exact_under_state_noise() {
    // The simulator flips one random variable with probability 0.2 after
    // every step: states disagree with the curriculum's order, labels stay
    // true.
    let d = fixture_domain("crafting.json", 0.2);
    let mut vs = VersionSpace::new(&d, &LearnerParams::default());
    explore(&d, &mut vs, 100, 60, 2);
    let (right, wrong) = right_count(&d, &vs);
    assert_eq!(right, 22, "{wrong:#?}");
    let d = random_domain(100, false, 0.2, 3);
    let mut vs = VersionSpace::new(&d, &LearnerParams::default());
    explore(&d, &mut vs, 60, 150, 3);
    let (right, wrong) = right_count(&d, &vs);
    // Passive exploration cannot separate every co-occurring parent of a
    // 100-variable graph (84 right when this was written): the bound
    // guards against regressions, the crafting case above is the exact one.
    assert!(right >= 80, "{right}/100 right: {wrong:#?}");
}

#[test]
fn version_space_keeps_true_literals_despite_flipped_labels() {
    // Target a & b & !c over 30 uniformly random variables; 1% of labels
    // flipped both ways. The target holds in 1/8 of the states, so about 7%
    // of the successes are false ones: that is the noise rate to declare.
    let n = 30;
    let target = Cube::from_literals(n, [(4, true), (9, true), (17, false)]);
    let d = dag_domain(
        "labels",
        (0..n).map(|i| format!("x{i}")).collect(),
        &vec![vec![]; n],
        false,
        0.0,
    );
    let params = LearnerParams {
        noise_rate: 0.07,
        ..LearnerParams::default()
    };
    let mut vs = VersionSpace::new(&d, &params);
    let mut rng = rng_for(5, 0);
    let mut flipped = 0;
    for _ in 0..600 {
        let mut s = Bits::zeros(n);
        for v in 0..n {
            if v != 0 && rng.gen_bool(0.5) {
                s.set(v, true);
            }
        }
        let mut label = target.holds(&s);
        if rng.gen_bool(0.01) {
            label = !label;
            flipped += 1;
        }
        vs.observe(0, &s, label);
    }
    assert!(flipped > 0, "the test must flip some labels");
    let learned = vs.summary(0).condition.expect("learned");
    assert_eq!(learned, Condition::from_cube(target));
}

#[test]
fn version_space_learns_disjunctions_of_the_random_any_domain() {
    let d = random_domain(60, true, 0.2, 6);
    let mut vs = VersionSpace::new(&d, &LearnerParams::default());
    explore(&d, &mut vs, 80, 120, 6);
    let (right, wrong) = right_count(&d, &vs);
    let disjunctive = d
        .primitives()
        .filter(|&k| truth(&d, k).cubes.len() > 1)
        .count();
    let switched = d
        .primitives()
        .filter(|&k| vs.skill(k).is_some_and(|s| s.mode() == Mode::Disjunction))
        .count();
    assert!(
        disjunctive >= 15,
        "the domain must have disjunctions ({disjunctive})"
    );
    assert!(
        switched * 10 >= disjunctive * 8,
        "{switched} of {disjunctive} switched"
    );
    // 53 of 60 when this was written; the misses are parents never seen
    // enabling a success on their own.
    assert!(right >= 50, "{right}/60 right: {wrong:#?}");
}

/// Learn from designed experiments only (`ConditionModel::experiment`),
/// each judged by the true condition: how many are right, and how many
/// experiments it took before the learner had nothing left to test.
fn learn_by_experiments(d: &Domain, budget: usize, seed: u64) -> (usize, Vec<String>, usize) {
    let mut vs = VersionSpace::new(d, &LearnerParams::default());
    let mut rng = rng_for(seed, 7);
    let mut used = 0;
    while used < budget {
        let Some((k, x)) = vs.experiment(&mut rng) else {
            break;
        };
        assert!(!d.skills[k].effect().holds_in(&x), "the effect is undone");
        vs.observe(k, &x, truth(d, k).holds(&x));
        used += 1;
    }
    let (right, wrong) = right_count(d, &vs);
    (right, wrong, used)
}

#[test]
fn designed_experiments_identify_conjunctions_and_disjunctions_exactly() {
    // Random domains, conjunctive and disjunctive: with no trajectory at
    // all, group testing alone settles every condition, within a few
    // experiments per literal, and then stops.
    for (any, seed) in [(false, 1), (false, 2), (true, 3), (true, 4)] {
        let d = random_domain(30, any, 0.0, seed);
        let (right, wrong, used) = learn_by_experiments(&d, 20_000, seed);
        assert_eq!(right, 30, "any {any}, seed {seed}: {wrong:#?}");
        assert!(used < 20_000, "any {any}: never finished");
        assert!(used <= 30 * 40, "any {any}: {used} experiments");
    }
}

#[test]
fn designed_experiments_separate_a_parent_from_its_ancestor() {
    // c needs a and b, and b needs a: every state a trajectory reaches
    // with b has a, so only a state the learner designs (b without a)
    // shows that c needs a.
    let vars = ["a", "b", "c"].map(String::from).to_vec();
    let d = dag_domain("chain", vars, &[vec![], vec![0], vec![0, 1]], false, 0.0);
    let mut vs = VersionSpace::new(&d, &LearnerParams::default());
    // What training would show: b and c made in order from nothing.
    let st = |v: &[usize]| Bits::from_indices(3, v.iter().copied());
    for (k, s, ok) in [
        (2, st(&[]), false),
        (1, st(&[]), false),
        (0, st(&[]), true),
        (2, st(&[0]), false),
        (1, st(&[0]), true),
        (2, st(&[0, 1]), true),
    ] {
        vs.observe(k, &s, ok);
    }
    let c = truth(&d, 2);
    let before = vs.summary(2).condition.expect("learned");
    assert!(!same_condition(&before, &c), "b alone explains the data");
    let mut rng = rng_for(0, 7);
    for _ in 0..50 {
        let Some((k, x)) = vs.experiment(&mut rng) else {
            break;
        };
        vs.observe(k, &x, truth(&d, k).holds(&x));
    }
    let after = vs.summary(2).condition.expect("learned");
    assert!(
        same_condition(&after, &c),
        "{}",
        d.condition_to_string(&after)
    );
}

#[test]
fn omp_gmm_recovers_wood_for_make_stick() {
    let d = fixture_domain("crafting.json", 0.0);
    let stick = d.skill_id("make_stick").expect("skill");
    let wood = d.var_id("wood").expect("var");
    for params in [
        LearnerParams::default(),
        LearnerParams {
            components: 1,
            omp_tolerance: 2.0,
            ..LearnerParams::default()
        },
    ] {
        let mut m = OmpGmm::new(&d, &params);
        explore(&d, &mut m, 20, 30, 7);
        let k = m.skill(stick).expect("primitive");
        let sum = k.summary();
        assert!(k.is_ready(), "{sum:?}");
        assert!(k.refits() > 0 && sum.successes < sum.samples, "{sum:?}");
        assert_eq!(k.support(), &[wood], "support");
        assert_eq!(
            k.typical_condition(),
            Some(Cube::from_literals(d.num_vars(), [(wood, true)]))
        );
        // Known to fail without wood, not with it.
        assert!(m.fails_in(stick, &Bits::zeros(d.num_vars())));
        assert!(!m.fails_in(stick, &Bits::from_indices(d.num_vars(), [wood])));
        // Root skills never fail: nothing to learn, ready, condition none.
        let get_wood = d.skill_id("make_wood").expect("skill");
        assert!(m.is_ready(get_wood));
        assert!(m
            .condition(get_wood, &Bits::zeros(d.num_vars()), &mut rng_for(0, 0))
            .is_empty());
    }
}

#[test]
fn omp_gmm_learns_most_crafting_conditions_from_exploration() {
    let d = fixture_domain("crafting.json", 0.0);
    let mut m = OmpGmm::new(&d, &LearnerParams::default());
    explore(&d, &mut m, 40, 60, 1);
    let (right, wrong) = right_count(&d, &m);
    // The reference's learner, started fresh, gets about half right; the
    // misses are two-variable conditions learned as one of the two.
    assert!(right >= 11, "{right}/22: {wrong:#?}");
}

#[test]
fn learners_are_deterministic_per_seed() {
    let d = fixture_domain("crafting.json", 0.2);
    for kind in [LearnerKind::OmpGmm, LearnerKind::VersionSpace] {
        let run = |seed: u64| {
            let params = LearnerParams {
                seed,
                ..LearnerParams::default()
            };
            let mut l = new_learner(kind, &d, &params);
            explore(&d, l.as_mut(), 10, 40, 11);
            let mut rng = rng_for(seed, 2);
            let s = Bits::from_indices(d.num_vars(), [0, 1, 2]);
            d.primitives()
                .map(|k| {
                    let sum = l.summary(k);
                    format!(
                        "{:?} {} {} {} {:?}",
                        sum.condition.map(|c| d.condition_to_string(&c)),
                        sum.samples,
                        sum.ready,
                        l.fails_in(k, &s),
                        l.condition(k, &s, &mut rng)
                    )
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(run(5), run(5), "{kind:?}");
    }
}

/// `hpdc run FILE --learn-conditions --json` with `learner` (the reference's
/// training step limits: crafting 20, baking 40): the parsed
/// output, times removed (they differ between runs).
fn run_json(file: &str, learner: &str, extra: &[&str]) -> serde_json::Value {
    let out = crate::bin::command()
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "run",
            file,
            "--profile",
            "paper",
            "--learn-conditions",
            "--condition-learner",
            learner,
            "--json",
        ])
        .args(extra)
        .output()
        .expect("runs hpdc");
    let code = out.status.code();
    assert!(
        matches!(code, Some(0) | Some(3)),
        "{file} {learner}: exit {code:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    for k in ["plan_time_s", "episode_time_s"] {
        if let Some(o) = v.as_object_mut() {
            o.remove(k);
        }
    }
    v
}

/// How many primitives a run's learned condition gets exactly right.
fn conditions_right(run: &serde_json::Value) -> usize {
    run["conditions"]
        .as_array()
        .expect("conditions")
        .iter()
        .filter(|c| c["differs"] == serde_json::Value::Bool(false))
        .count()
}

#[test]
fn hpdc_run_learns_conditions_end_to_end_and_deterministically() {
    for (file, n, steps) in [
        ("examples/crafting.hpd", 22, "20"),
        ("examples/baking.hpd", 30, "40"),
    ] {
        for learner in ["omp-gmm", "version-space"] {
            let a = run_json(file, learner, &["--seed", "3", "--train-steps", steps]);
            let rows = a["conditions"]
                .as_array()
                .expect("conditions with --learn-conditions");
            assert_eq!(rows.len(), n, "{file} {learner}: one row per primitive");
            assert!(rows
                .iter()
                .all(|r| r["learned"].is_string() && r["true"].is_string()));
            assert_eq!(
                a["goal_reached"],
                serde_json::Value::Bool(true),
                "{file} {learner}"
            );
            // Clearly more than the root skills' `none` (3 of 22 on
            // crafting, which a learner that believes `none` everywhere
            // gets): at least a quarter.
            let right = rows
                .iter()
                .filter(|r| r["differs"] == serde_json::Value::Bool(false))
                .count();
            assert!(right * 4 >= n, "{file} {learner}: {right}/{n} right");
            assert_eq!(
                a,
                run_json(file, learner, &["--seed", "3", "--train-steps", steps]),
                "{file} {learner}: same seed, same run"
            );
        }
    }
}

#[test]
fn explore_active_gives_the_version_space_more_conditions_and_stays_deterministic() {
    // Trying, after a failure, a skill the learner cannot predict instead of
    // a random one: on crafting (seeds 0..3) every run learns more
    // conditions exactly than the reference's random choice does (measured
    // 16, 16, 14 against 12, 10, 9 when this was written).
    let right = |v: &serde_json::Value| -> Vec<usize> {
        v["runs"]
            .as_array()
            .expect("runs")
            .iter()
            .map(conditions_right)
            .collect()
    };
    let strip = |mut v: serde_json::Value| {
        if let Some(runs) = v["runs"].as_array_mut() {
            for r in runs {
                if let Some(o) = r.as_object_mut() {
                    o.remove("plan_time_s");
                    o.remove("episode_time_s");
                }
            }
        }
        if let Some(o) = v.as_object_mut() {
            o.remove("mean");
            o.remove("sd");
        }
        v
    };
    let file = "examples/crafting.hpd";
    let args = |e: &'static str| ["--runs", "3", "--explore", e];
    let random = strip(run_json(file, "version-space", &args("random")));
    let active = strip(run_json(file, "version-space", &args("active")));
    let (r, a) = (right(&random), right(&active));
    assert_eq!(r.len(), 3);
    for (i, (r, a)) in r.iter().zip(&a).enumerate() {
        assert!(a > r, "seed {i}: active {a} right, random {r}");
    }
    assert!(active["runs"]
        .as_array()
        .expect("runs")
        .iter()
        .all(|r| r["goal_reached"] == serde_json::Value::Bool(true)));
    assert_eq!(
        active,
        strip(run_json(file, "version-space", &args("active"))),
        "same seed, same run"
    );
}

#[test]
fn probing_and_tight_refinement_learn_every_identifiable_crafting_condition() {
    // `--explore probe --tight-refinement --check-conditions` on crafting,
    // seeds 0..3. Of the 22 conditions, two cannot be told from the data
    // an all-false start without deletes gives: `make_iron_pickaxe` needs
    // `stick & iron`, but `iron` is never true without `stick`, and
    // `smelt_gold` needs `furnace_lit & gold_ore`, but `gold_ore` is never
    // true without `furnace_lit` (README, "Learned conditions"). Every run
    // gets at least 19 of the other 20 and plans near the optimum 13, most
    // runs exactly (measured on seeds 0..10: 19-20 right; 13 steps in 8
    // runs, 16 in 2).
    let file = "examples/crafting.hpd";
    let v = run_json(
        file,
        "version-space",
        &[
            "--runs",
            "3",
            "--explore",
            "probe",
            "--tight-refinement",
            "--check-conditions",
        ],
    );
    let mut optimal = 0;
    for r in v["runs"].as_array().expect("runs") {
        let rows = r["conditions"].as_array().expect("conditions");
        let wrong: Vec<&str> = rows
            .iter()
            .filter(|c| c["differs"] == serde_json::Value::Bool(true))
            .map(|c| c["skill"].as_str().expect("skill name"))
            .collect();
        let unidentifiable = ["make_iron_pickaxe", "smelt_gold"];
        let other_wrong = wrong.iter().filter(|w| !unidentifiable.contains(w)).count();
        assert!(other_wrong <= 1, "seed {}: wrong {wrong:?}", r["seed"]);
        assert_eq!(r["goal_reached"], serde_json::Value::Bool(true));
        let len = r["plan_length"].as_u64().expect("plan length");
        assert!(len <= 16, "seed {}: plan length {len}", r["seed"]);
        optimal += usize::from(len == 13);
        // The training episodes stay at the floor: 8 goals x 5 successes.
        assert_eq!(r["train_episodes"].as_u64(), Some(40), "seed {}", r["seed"]);
    }
    assert!(optimal >= 2, "{optimal} of 3 runs optimal");
}

#[test]
fn tight_refinement_gives_the_optimal_crafting_plan_with_known_conditions() {
    // The reference's refinement lets a learned skill replace steps it
    // covers even when it brings its own side effects (14 steps on
    // crafting); `--tight-refinement` keeps only the steps the skill's
    // effect needs, so every seed plans the optimal 13.
    for extra in [&[][..], &["--tight-refinement"][..]] {
        let out = crate::bin::command()
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .args([
                "run",
                "examples/crafting.hpd",
                "--profile",
                "paper",
                "--runs",
                "4",
                "--json",
            ])
            .args(extra)
            .output()
            .expect("runs hpdc");
        assert_eq!(out.status.code(), Some(0));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
        let lens: Vec<u64> = v["runs"]
            .as_array()
            .expect("runs")
            .iter()
            .map(|r| r["plan_length"].as_u64().expect("plan length"))
            .collect();
        if extra.is_empty() {
            assert!(lens.iter().all(|&l| l >= 13), "{lens:?}");
            assert!(lens.iter().any(|&l| l > 13), "faithful: {lens:?}");
        } else {
            assert_eq!(lens, vec![13; 4], "tight");
        }
    }
}

/// The parts of a run that the condition learner decides: figures and the
/// learned-versus-true table.
fn learned_summary(v: &serde_json::Value) -> serde_json::Value {
    serde_json::json!({
        "goal_reached": v["goal_reached"],
        "plan_length": v["plan_length"],
        "train_episodes": v["train_episodes"],
        "learned_skills": v["learned_skills"],
        "conditions": v["conditions"]
            .as_array()
            .expect("conditions")
            .iter()
            .map(|r| format!("{}: {} (true: {})", r["skill"].as_str().unwrap_or("?"),
                r["learned"].as_str().unwrap_or("?"), r["true"].as_str().unwrap_or("?")))
            .collect::<Vec<_>>(),
    })
}

#[test]
fn omp_gmm_on_crafting_at_a_fixed_seed() {
    // The faithful learner with the reference's crafting step limit (20),
    // seed 0: pinned, so that a change to OMP, EM, the data kept or the
    // report shows up here.
    let faithful = run_json(
        "examples/crafting.hpd",
        "omp-gmm",
        &["--seed", "0", "--train-steps", "20"],
    );
    insta::assert_json_snapshot!("omp_gmm_crafting_seed0", learned_summary(&faithful));
    // The options learn from more of the same episodes' data: every
    // execution, and a condition from a single success.
    let every = run_json(
        "examples/crafting.hpd",
        "omp-gmm",
        &[
            "--seed",
            "0",
            "--train-steps",
            "20",
            "--every-sample",
            "--gmm-min-successes",
            "1",
        ],
    );
    insta::assert_json_snapshot!(
        "omp_gmm_crafting_seed0_every_sample_min1",
        learned_summary(&every)
    );
    let right = |v: &serde_json::Value| {
        v["conditions"]
            .as_array()
            .expect("conditions")
            .iter()
            .filter(|c| c["differs"] == serde_json::Value::Bool(false))
            .count()
    };
    assert!(
        right(&every) > right(&faithful),
        "{} vs {}",
        right(&every),
        right(&faithful)
    );
}

#[test]
fn random_starts_make_the_two_hidden_crafting_conditions_learnable() {
    // From the all-false start `iron` never holds without `stick`, nor
    // `gold_ore` without `furnace_lit`, so no run learns `make_iron_pickaxe`
    // or `smelt_gold` exactly (the test above). Training from the
    // reference's optional random starts shows the learner such states:
    // on seeds 0..3 both come out right in most runs, and nearly every
    // condition is right (measured: 22, 21, 21 of 22).
    let v = run_json(
        "examples/crafting.hpd",
        "version-space",
        &[
            "--runs",
            "3",
            "--explore",
            "probe",
            "--tight-refinement",
            "--check-conditions",
            "--random-start",
        ],
    );
    let runs = v["runs"].as_array().expect("runs");
    let mut right = 0;
    let mut hidden_right = 0;
    for r in runs {
        assert_eq!(r["goal_reached"], serde_json::Value::Bool(true));
        for c in r["conditions"].as_array().expect("conditions") {
            if c["differs"] == serde_json::Value::Bool(false) {
                right += 1;
                if ["make_iron_pickaxe", "smelt_gold"].contains(&c["skill"].as_str().unwrap_or(""))
                {
                    hidden_right += 1;
                }
            }
        }
    }
    assert!(right >= 62, "{right} of 66 right");
    assert!(
        hidden_right >= 4,
        "{hidden_right} of the 6 hidden ones right"
    );
}

#[test]
fn probing_the_least_known_skills_first_learns_crafting_nearly_exactly() {
    // Random starts and `--probe-order fewest-successes`: every run gets
    // at least 21 of 22 conditions and most all 22, within the 44
    // episodes, and plans near the optimum 13. Measured on seeds 0..10
    // (this session, uncertain skills probed alike): 22 right in 7 runs,
    // 21 in 3 (seeds 0, 2, 3); 13 steps in 9 runs, 15 in 1; 40-41
    // episodes. (Preferring rare alternative states: 22 in 7, 21 in 2, 20
    // in 1; before issue #17's certainty test: 22 in 5, 21 in 5.)
    let v = run_json(
        "examples/crafting.hpd",
        "version-space",
        &[
            "--runs",
            "3",
            "--explore",
            "probe",
            "--probe-order",
            "fewest-successes",
            "--tight-refinement",
            "--check-conditions",
            "--random-start",
        ],
    );
    let mut exact = 0;
    for r in v["runs"].as_array().expect("runs") {
        let right = conditions_right(r);
        assert!(right >= 21, "seed {}: {right} of 22 right", r["seed"]);
        exact += usize::from(right == 22);
        assert_eq!(r["goal_reached"], serde_json::Value::Bool(true));
        let len = r["plan_length"].as_u64().expect("plan length");
        assert!(len <= 15, "seed {}: plan length {len}", r["seed"]);
        let episodes = r["train_episodes"].as_u64().expect("episodes");
        assert!(episodes <= 44, "seed {}: {episodes} episodes", r["seed"]);
    }
    assert!(exact >= 1, "{exact} of 3 runs learned all 22");
}

#[test]
fn designed_experiments_learn_every_crafting_condition_in_every_run() {
    // `--experiments 20` with tight refinement and condition checks: all
    // 22 conditions right, the optimal 13-step plan, the 40-episode floor
    // (measured on seeds 0..10: 22/22, 13 steps and 40 episodes in every
    // run, 204-233 experiments).
    let v = run_json(
        "examples/crafting.hpd",
        "version-space",
        &[
            "--runs",
            "3",
            "--experiments",
            "20",
            "--tight-refinement",
            "--check-conditions",
        ],
    );
    for r in v["runs"].as_array().expect("runs") {
        assert_eq!(conditions_right(r), 22, "seed {}", r["seed"]);
        assert_eq!(r["goal_reached"], serde_json::Value::Bool(true));
        let len = r["plan_length"].as_u64().expect("plan length");
        assert!(len <= 14, "seed {}: plan length {len}", r["seed"]);
        let episodes = r["train_episodes"].as_u64().expect("episodes");
        assert!(episodes <= 44, "seed {}: {episodes} episodes", r["seed"]);
        let experiments = r["experiments"].as_u64().expect("experiments counted");
        assert!(
            experiments > 0 && experiments <= 20 * episodes,
            "seed {}: {experiments} experiments",
            r["seed"]
        );
    }
    // Without the option the field is absent and nothing changes.
    let plain = run_json("examples/crafting.hpd", "version-space", &[]);
    assert!(plain.get("experiments").is_none());
    assert_eq!(
        run_json(
            "examples/crafting.hpd",
            "version-space",
            &["--experiments", "20"]
        ),
        run_json(
            "examples/crafting.hpd",
            "version-space",
            &["--experiments", "20"]
        ),
        "deterministic"
    );
}
