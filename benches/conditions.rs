//! Condition learners: cost of observing one sample (and the refit it
//! triggers) for 22-, 100- and 1,000-variable skills, as `hpdc run
//! --learn-conditions` feeds them. At 1,000 variables (issue #21) a refit
//! reads the kept pair counts of the Gram columns it selected before
//! instead of counting every sample again.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use hpdc::ir::{Bits, Condition, Cube, Domain, Effect, Precondition, Primitive, Skill, SkillKind};
use hpdc::learn::conditions::{new_learner, LearnerKind, LearnerParams};
use hpdc::sim::rng_for;
use rand::Rng;
use std::hint::black_box;

/// One skill that needs variables 1 and 2, over `n` variables.
fn domain(n: usize) -> Domain {
    let pre = Cube::from_literals(n, [(1, true), (2, true)]);
    Domain {
        name: "bench".into(),
        vars: (0..n).map(|i| format!("v{i}")).collect(),
        skills: vec![Skill {
            name: "make_v0".into(),
            kind: SkillKind::Primitive(Primitive {
                pre: Precondition::Known(Condition::from_cube(pre)),
                effect: Effect::from_literals(n, [(0, true)]),
                fail: 0.0,
                belief: None,
            }),
        }],
        noise: 0.0,
        start: Bits::zeros(n),
        curriculum: vec![],
        goal: None,
    }
}

/// `count` random sparse states (about one variable in five true,
/// variable 0 false), labelled by the condition.
fn samples(n: usize, count: usize) -> Vec<(Bits, bool)> {
    let mut rng = rng_for(1, 0);
    (0..count)
        .map(|_| {
            let mut s = Bits::zeros(n);
            for v in 1..n {
                if rng.gen_bool(0.2) || (v <= 2 && rng.gen_bool(0.5)) {
                    s.set(v, true);
                }
            }
            let ok = s.get(1) && s.get(2);
            (s, ok)
        })
        .collect()
}

fn observe(c: &mut Criterion) {
    for n in [22usize, 100, 1000] {
        let d = domain(n);
        // 200 samples: more than a long crafting run gives one skill.
        let data = samples(n, 201);
        for (kind, name) in [
            (LearnerKind::OmpGmm, "omp-gmm"),
            (LearnerKind::VersionSpace, "version-space"),
        ] {
            c.bench_function(&format!("conditions/{name}/{n}-vars/201st-sample"), |b| {
                b.iter_batched(
                    || {
                        let mut l = new_learner(kind, &d, &LearnerParams::default());
                        for (s, ok) in &data[..200] {
                            l.observe(0, s, *ok);
                        }
                        l
                    },
                    |mut l| {
                        let (s, ok) = &data[200];
                        l.observe(0, black_box(s), *ok);
                        l
                    },
                    BatchSize::LargeInput,
                )
            });
            c.bench_function(&format!("conditions/{name}/{n}-vars/200-samples"), |b| {
                b.iter(|| {
                    let mut l = new_learner(kind, &d, &LearnerParams::default());
                    for (s, ok) in &data[..200] {
                        l.observe(0, black_box(s), *ok);
                    }
                    l
                })
            });
        }
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = observe
}
criterion_main!(benches);
