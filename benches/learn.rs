//! Learning speed: the whole crafting curriculum (training, refinement
//! after every episode, the test episode) with known conditions, and with
//! conditions learned by each learner (`--learn-conditions`; target: well
//! under a second), the version-space learner also with designed
//! experiments (`--experiments 20`).
//!
//! cargo bench --bench learn

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use hpdc::learn::conditions::{new_learner, LearnerKind, LearnerParams};
use hpdc::learn::curriculum::{TrainConfig, Trainer};
use hpdc::library::{KnownConditions, SkillLibrary};
use std::path::PathBuf;

fn bench(c: &mut Criterion) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let d = hpdc::lower::load(&root.join("examples/crafting.hpd"), &[])
        .expect("examples/crafting.hpd loads")
        .domain;
    let goal = d.goal.clone().expect("goal");
    let mut seed = 0u64;
    c.bench_function("learn/crafting curriculum + test episode", |b| {
        b.iter(|| {
            seed += 1;
            let cfg = TrainConfig::known_conditions(seed % 10);
            let mut model = KnownConditions { domain: &d };
            let out = Trainer::for_model(&model)
                .run(
                    &d,
                    SkillLibrary::from_domain(&d),
                    &mut model,
                    &cfg,
                    &goal,
                    &mut |_| {},
                )
                .expect("run");
            black_box(out.test.executed.len())
        })
    });
    // The version-space learner also with `--experiments 20`.
    for (kind, experiments) in [
        (LearnerKind::OmpGmm, 0),
        (LearnerKind::VersionSpace, 0),
        (LearnerKind::VersionSpace, 20),
    ] {
        let name = if experiments > 0 {
            format!("learn/crafting learning conditions ({kind:?}, {experiments} experiments)")
        } else {
            format!("learn/crafting learning conditions ({kind:?})")
        };
        let mut seed = 0u64;
        c.bench_function(&name, |b| {
            b.iter(|| {
                seed += 1;
                let mut cfg = TrainConfig::learning_conditions(seed % 10);
                cfg.experiments = experiments;
                let params = LearnerParams {
                    seed: seed % 10,
                    ..LearnerParams::default()
                };
                let mut model = new_learner(kind, &d, &params);
                let out = Trainer::for_model(model.as_ref())
                    .run(
                        &d,
                        SkillLibrary::from_domain(&d),
                        model.as_mut(),
                        &cfg,
                        &goal,
                        &mut |_| {},
                    )
                    .expect("run");
                black_box(out.test.executed.len())
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
