//! The complete search planner (`--planner search`, the hpdc profile's)
//! against a breadth-first-search oracle: the oracle's optimum is each
//! fixture's stated one, the search finds plans of that length noise-free,
//! and the hpdc profile's test plans with known conditions stay within
//! 1.1× of it on every example and user-style fixture domain (seeds 0–9).
//!
//! The oracle is written here, apart from the planner: breadth-first over
//! the noise-free dynamics of the IR (a step runs where the file's `pre`
//! holds, and applies its effect; `fail` and noise ignored), over whole
//! states, so it is only for domains whose reachable states are few.

use crate::bin::{output as hpdc, root, runs};
use hpdc::ir::{Cube, Domain, Precondition, SkillId, State};
use hpdc::library::{KnownConditions, SkillLibrary};
use hpdc::plan::search;
use std::collections::{HashMap, VecDeque};

/// Every domain measured: file, and the optimum the oracle must find.
/// The fixtures state theirs in their first line; the examples' are the
/// README's (crafting 13, baking 24, drawer 6) and, for random100-any, 3
/// (`s47` needs nothing and sets `v91`: the README's 5 is goal regression).
const DOMAINS: &[(&str, Option<usize>)] = &[
    ("tests/fixtures/domains/lab.hpd", None),
    ("tests/fixtures/domains/workshop.hpd", None),
    ("tests/fixtures/domains/kitchen.hpd", None),
    ("tests/fixtures/domains/garden.hpd", None),
    ("tests/fixtures/domains/darkroom.hpd", None),
    ("tests/fixtures/domains/rover.hpd", None),
    ("tests/fixtures/domains/shed.hpd", None),
    ("examples/crafting.hpd", Some(13)),
    ("examples/baking.hpd", Some(24)),
    ("examples/drawer.hpd", Some(6)),
    ("examples/random100-any.hpd", Some(3)),
];

fn load(file: &str) -> Domain {
    hpdc::lower::load(&root().join(file), &[])
        .unwrap_or_else(|_| panic!("{file} loads"))
        .domain
}

/// The optimum a file states in its first line, `// optimum: N steps (BFS)`.
fn stated_optimum(file: &str) -> usize {
    let text = std::fs::read_to_string(root().join(file)).unwrap();
    text.lines()
        .next()
        .and_then(|l| l.strip_prefix("// optimum: "))
        .and_then(|l| l.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("{file}: no `// optimum: N steps (BFS)` first line"))
}

fn optimum_of(file: &str, given: Option<usize>) -> usize {
    given.unwrap_or_else(|| stated_optimum(file))
}

/// The true successor of `s` under primitive `k`, noise-free: `None`
/// where its `pre` does not hold.
fn step(d: &Domain, k: SkillId, s: &State) -> Option<State> {
    let p = d.skills[k].as_primitive()?;
    match &p.pre {
        Precondition::Known(c) if !c.holds(s) => return None,
        _ => {}
    }
    let mut next = s.clone();
    p.effect.apply(&mut next);
    Some(next)
}

/// Breadth-first search from `start` to `goal`: a shortest plan, or
/// `None` when no plan exists; panics beyond `cap` states (the oracle is
/// for small domains).
fn bfs(d: &Domain, start: &State, goal: &Cube, cap: usize) -> Option<Vec<SkillId>> {
    let prims: Vec<SkillId> = d.primitives().collect();
    let mut parent: HashMap<State, Option<(State, SkillId)>> = HashMap::new();
    parent.insert(start.clone(), None);
    let mut queue = VecDeque::from([start.clone()]);
    while let Some(s) = queue.pop_front() {
        if goal.holds(&s) {
            let mut plan = Vec::new();
            let mut at = s;
            while let Some(Some((prev, k))) = parent.get(&at).cloned() {
                plan.push(k);
                at = prev;
            }
            plan.reverse();
            return Some(plan);
        }
        for &k in &prims {
            if let Some(next) = step(d, k, &s) {
                if !parent.contains_key(&next) {
                    parent.insert(next.clone(), Some((s.clone(), k)));
                    queue.push_back(next);
                }
            }
        }
        assert!(parent.len() <= cap, "the oracle saw more than {cap} states");
    }
    None
}

/// Whether `plan` runs from `start` (every step's `pre` holds where it
/// runs) and ends where `goal` holds.
fn runs_to_goal(d: &Domain, start: &State, goal: &Cube, plan: &[SkillId]) -> bool {
    let mut s = start.clone();
    for &k in plan {
        match step(d, k, &s) {
            Some(next) => s = next,
            None => return false,
        }
    }
    goal.holds(&s)
}

#[test]
fn the_oracle_finds_each_domains_stated_optimum() {
    for &(file, given) in DOMAINS {
        let d = load(file);
        let goal = d.goal.clone().expect("a goal");
        let plan = bfs(&d, &d.start, &goal, 2_000_000).unwrap_or_else(|| panic!("{file}"));
        assert!(runs_to_goal(&d, &d.start, &goal, &plan), "{file}");
        assert_eq!(plan.len(), optimum_of(file, given), "{file}");
    }
}

#[test]
fn the_search_plans_the_optimum_noise_free_for_every_goal() {
    for &(file, _) in DOMAINS {
        let d = load(file);
        let library = SkillLibrary::primitives_only(&d);
        let model = KnownConditions { domain: &d };
        // Every curriculum goal on the small domains (the oracle is for up
        // to ~25 variables); the test goal on baking and random100-any.
        let curriculum = if d.num_vars() <= 25 {
            &d.curriculum[..]
        } else {
            &[]
        };
        let goals = curriculum.iter().chain(d.goal.as_ref());
        for goal in goals {
            let best = bfs(&d, &d.start, goal, 2_000_000).expect("reachable");
            let (found, stats) = search::search(
                &library,
                &model,
                &d.start,
                goal,
                search::DEFAULT_WORK_BUDGET,
            );
            let plan = found.unwrap_or_else(|e| panic!("{file}: {e:?}"));
            assert!(runs_to_goal(&d, &d.start, goal, &plan), "{file}");
            assert_eq!(
                plan.len(),
                best.len(),
                "{file} {}: {stats:?}",
                d.cube_to_string(goal)
            );
        }
    }
}

#[test]
fn the_search_says_unreachable_or_out_of_budget_and_never_hangs() {
    // A goal no skill can reach: relaxed reachability proves it at once.
    let d = load("tests/fixtures/domains/garden.hpd");
    let library = SkillLibrary::primitives_only(&d);
    let model = KnownConditions { domain: &d };
    let v = d.vars.len();
    let unsettable = (0..v)
        .find(|&x| d.primitives().all(|k| !d.skills[k].effect().set.get(x)) && !d.start.get(x));
    if let Some(x) = unsettable {
        let goal = Cube::from_literals(v, [(x, true)]);
        let (r, _) = search::search(&library, &model, &d.start, &goal, 1000);
        assert_eq!(r, Err(search::SearchFailed::Unreachable));
    }
    // A budget too small for the goal runs out instead of searching on.
    let goal = d.goal.clone().unwrap();
    let (r, stats) = search::search(&library, &model, &d.start, &goal, 50);
    assert_eq!(r, Err(search::SearchFailed::Budget));
    assert!(stats.work < 50 + 2 * d.skills.len() * 16, "{stats:?}");
    // random100-all (100 variables, optimum 39): a plan within the
    // default budget, no longer than 1.1× the optimum.
    let d = load("examples/random100-all.hpd");
    let library = SkillLibrary::primitives_only(&d);
    let model = KnownConditions { domain: &d };
    let goal = d.goal.clone().unwrap();
    let (r, _) = search::search(
        &library,
        &model,
        &d.start,
        &goal,
        search::DEFAULT_WORK_BUDGET,
    );
    let plan = r.expect("a plan");
    assert!(runs_to_goal(&d, &d.start, &goal, &plan));
    assert!(plan.len() <= 42, "{} steps", plan.len());
}

/// The hpdc profile's test plans with known conditions, seeds 0–9: the
/// goal reached in every run, the mean within 1.1× of the oracle's
/// optimum, and these exact lengths (seeded: a change of the planner shows
/// here). A length under the optimum is a noise flip that did a step's
/// work.
#[test]
fn the_hpdc_profile_plans_within_a_tenth_of_the_optimum() {
    let expected: &[(&str, [u64; 10])] = &[
        ("lab", [14, 13, 15, 14, 16, 15, 13, 14, 14, 15]),
        ("workshop", [14, 13, 15, 14, 13, 15, 14, 14, 5, 11]),
        ("kitchen", [8, 16, 16, 16, 16, 16, 16, 16, 16, 16]),
        ("garden", [13, 13, 12, 12, 14, 12, 12, 12, 12, 10]),
        ("darkroom", [14, 5, 14, 15, 15, 18, 15, 14, 16, 15]),
        // Written in the third session from the language contract alone
        // (a tool put back before the data can be sent, a flaky drill, a
        // disjunctive condition).
        ("rover", [8, 8, 8, 9, 9, 5, 8, 8, 10, 8]),
        // Fourth session, the same way: tools put back before the shed
        // closes, either tool cuts (a disjunction), a jamming saw.
        ("shed", [10, 9, 10, 10, 9, 9, 9, 9, 8, 9]),
        ("crafting", [13; 10]),
        ("baking", [24; 10]),
        ("drawer", [6; 10]),
        ("random100-any", [3; 10]),
    ];
    for &(file, given) in DOMAINS {
        let name = file.rsplit('/').next().unwrap().trim_end_matches(".hpd");
        let Some((_, lengths)) = expected.iter().find(|(n, _)| *n == name) else {
            continue;
        };
        let optimum = optimum_of(file, given) as f64;
        let rs = runs(&[file, "--profile", "hpdc", "--runs", "10"]);
        let got: Vec<u64> = rs
            .iter()
            .map(|r| r["plan_length"].as_u64().unwrap())
            .collect();
        let reached = rs.iter().filter(|r| r["goal_reached"] == true).count();
        assert_eq!(reached, 10, "{name}");
        assert_eq!(got, lengths.to_vec(), "{name}");
        let mean = got.iter().sum::<u64>() as f64 / 10.0;
        assert!(mean <= 1.1 * optimum, "{name}: {mean} vs {optimum}");
    }
    let one = runs(&["examples/drawer.hpd", "--profile", "hpdc"]);
    assert_eq!(one[0]["settings"]["planner"], "search");
    // The paper's profile lists no planner: its outputs are as before.
    let one = runs(&["examples/drawer.hpd", "--profile", "paper"]);
    assert!(one[0]["settings"].get("planner").is_none());
}

/// Issue #17, "Bad input": a goal the skills cannot reach is said to be
/// unreachable with the chain `explain` prints, and `run` (and `plan`)
/// exit 3, "did not reach the goal"; `check` still calls it an error of
/// the input (exit 1).
#[test]
fn run_says_why_a_goal_is_unreachable_and_exits_3() {
    let file = "tests/fixtures/plan/unreachable-goal.hpd";
    let chain = "`tea_made` needs `pour_water`, which\n  │ needs `water_boiled`; no skill sets `water_boiled`";
    let explain = hpdc(&["explain", file, "tea_made"]);
    let explained = String::from_utf8_lossy(&explain.stderr).to_string()
        + &String::from_utf8_lossy(&explain.stdout);
    assert!(explained.contains(chain), "{explained}");
    for cmd in ["run", "plan"] {
        let o = hpdc(&[cmd, file]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(3), "{cmd}: {err}");
        assert!(err.contains("hpd::unreachable_goal"), "{cmd}: {err}");
        assert!(err.contains(chain), "{cmd}: {err}");
        assert!(o.stdout.is_empty(), "{cmd}: nothing was run");
    }
    let o = hpdc(&["run", file, "--message-format", "json"]);
    assert_eq!(o.status.code(), Some(3));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("one JSON diagnostic");
    assert_eq!(v["code"], "hpd::unreachable_goal");
    assert_eq!(hpdc(&["check", file]).status.code(), Some(1));
    // An unreachable `--goal` on a domain whose own goal is fine: the
    // same (the only sheet of paper is used up by exposing it).
    let o = hpdc(&[
        "run",
        "tests/fixtures/domains/darkroom.hpd",
        "--goal",
        "paper_in_box & paper_exposed",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(
        err.contains("`paper_exposed` needs `expose_paper`"),
        "{err}"
    );
}

/// The world of `domain` without noise or flaky skills, that flips one
/// variable after a chosen step: a surprise the agent did not plan for.
struct Surprise<'d> {
    sim: hpdc::sim::Simulator<'d>,
    steps: usize,
    flip_after: usize,
    flip: usize,
}

impl hpdc::sim::Environment for Surprise<'_> {
    fn reset(&mut self) -> Result<State, hpdc::sim::SimError> {
        self.steps = 0;
        self.sim.reset()
    }
    fn step(&mut self, skill: SkillId) -> Result<State, hpdc::sim::SimError> {
        let mut s = self.sim.step(skill)?;
        self.steps += 1;
        if self.steps == self.flip_after {
            s.toggle(self.flip);
            self.sim.set_state(&s);
        }
        Ok(s)
    }
    fn state(&self) -> &State {
        self.sim.state()
    }
    fn num_vars(&self) -> usize {
        self.sim.num_vars()
    }
}

fn noise_free(mut d: Domain) -> Domain {
    d.noise = 0.0;
    for s in &mut d.skills {
        if let hpdc::ir::SkillKind::Primitive(p) = &mut s.kind {
            p.fail = 0.0;
        }
    }
    d
}

/// After a surprise, the searching agent's recovery is the shortest one
/// from the state it observes: the episode is the steps before the flip
/// plus the oracle's optimum from the state after it, for every variable
/// flipped after every step of the first plan (garden and darkroom, whose
/// goals delete and interfere).
#[test]
fn after_a_surprise_the_agent_replans_the_shortest_recovery() {
    for file in [
        "tests/fixtures/domains/garden.hpd",
        "tests/fixtures/domains/darkroom.hpd",
    ] {
        let d = noise_free(load(file));
        let goal = d.goal.clone().unwrap();
        let library = SkillLibrary::primitives_only(&d);
        let first = bfs(&d, &d.start, &goal, 100_000).unwrap();
        for flip_after in 1..first.len() {
            for flip in 0..d.num_vars() {
                let mut env = Surprise {
                    sim: hpdc::sim::Simulator::new(&d, 0),
                    steps: 0,
                    flip_after,
                    flip,
                };
                let mut model = KnownConditions { domain: &d };
                let mut agent = hpdc::plan::Agent::new(hpdc::plan::REC_MAX);
                agent.planner = hpdc::plan::PlannerKind::Search;
                let mut rng = hpdc::sim::rng_for(0, hpdc::sim::stream::AGENT);
                let ep = hpdc::plan::run_episode(
                    &mut env, &library, &mut model, &mut agent, &goal, 100, &mut rng,
                )
                .unwrap();
                assert!(ep.reached, "{file}: flip {flip} after {flip_after}");
                // Where the flip happened: replay the executed prefix.
                let mut s = d.start.clone();
                for &k in &ep.executed[..flip_after] {
                    s = step(&d, k, &s).unwrap();
                }
                s.toggle(flip);
                let rest = bfs(&d, &s, &goal, 100_000).expect("no dead end");
                assert_eq!(
                    ep.executed.len(),
                    flip_after + rest.len(),
                    "{file}: {} flipped after step {flip_after}",
                    d.vars[flip]
                );
            }
        }
    }
}
