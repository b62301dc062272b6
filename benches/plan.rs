//! Planner speed: one Algorithm 1 call on crafting and on a generated
//! 10,000-skill conjunctive random domain, and a whole flat goal-regression
//! episode on that domain from source text to goal.
//!
//! cargo bench --bench plan

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use hpdc::gen::{random, RandomParams, Semantics};
use hpdc::library::ConditionModel;
use hpdc::library::{KnownConditions, SkillLibrary};
use hpdc::plan::{goal_regression_episode, Planner, REC_MAX};
use hpdc::sim::{rng_for, stream};
use std::path::PathBuf;

fn crafting() -> hpdc::ir::Domain {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    hpdc::lower::load(&root.join("examples/crafting.hpd"), &[])
        .expect("examples/crafting.hpd loads")
        .domain
}

fn big_source(dir: &std::path::Path) -> PathBuf {
    let params = RandomParams {
        vars: 10_000,
        semantics: Semantics::All,
        seed: 0,
        ..RandomParams::default()
    };
    let d = random(&params).expect("generator");
    let path = dir.join("random10000.hpd");
    std::fs::write(&path, d.to_source()).expect("write");
    path
}

fn bench(c: &mut Criterion) {
    let d = crafting();
    let lib = SkillLibrary::from_domain(&d);
    let model = KnownConditions { domain: &d };
    let goal = d.goal.clone().expect("goal");
    let mut rng = rng_for(0, stream::AGENT);
    // One planning call: a fresh planner (memo) each time, the model's
    // reuse level asked once, as the executor does.
    let reuse = model.reuse();
    c.bench_function("plan/crafting necklace (rec_max 3)", |b| {
        b.iter(|| {
            Planner::with_reuse(&lib, reuse).plan(
                &model,
                black_box(&d.start),
                black_box(&goal),
                REC_MAX,
                &mut rng,
            )
        })
    });

    let dir = std::env::temp_dir().join(format!("hpdc-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = big_source(&dir);
    let big = hpdc::lower::load(&path, &[])
        .expect("generated domain loads")
        .domain;
    let big_lib = SkillLibrary::primitives_only(&big);
    let big_model = KnownConditions { domain: &big };
    let big_goal = big.goal.clone().expect("goal");
    let big_reuse = big_model.reuse();
    c.bench_function("plan/random 10,000 skills, one call (rec_max 100)", |b| {
        b.iter(|| {
            Planner::with_reuse(&big_lib, big_reuse).plan(
                &big_model,
                black_box(&big.start),
                black_box(&big_goal),
                100,
                &mut rng,
            )
        })
    });
    let mut group = c.benchmark_group("episode");
    group.sample_size(10);
    group.bench_function("flat goal regression, random 10,000, parse to goal", |b| {
        b.iter(|| {
            let d = hpdc::lower::load(&path, &[]).expect("loads").domain;
            let g = d.goal.clone().expect("goal");
            let ep = goal_regression_episode(&d, &g, 0, 2000).expect("episode");
            black_box(ep.executed.len())
        })
    });
    group.finish();
    let ep = goal_regression_episode(&big, &big_goal, 0, 2000).expect("episode");
    eprintln!(
        "random 10,000: flat goal regression reached={} in {} steps ({} planner calls)",
        ep.reached,
        ep.executed.len(),
        ep.plan_calls
    );
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, bench);
criterion_main!(benches);
