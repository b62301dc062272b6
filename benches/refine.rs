//! Refinement (Algorithm 2) and export on the library the trainer learns on
//! crafting at seed 0: one end-of-episode round (every learned copy in the
//! index refined once), and one export to text.
//!
//! `cargo bench --bench refine`

#[path = "../tests/fixtures/plan/reference_domains.rs"]
mod reference_domains;

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use hpdc::export::{library_source, ExportOptions};
use hpdc::learn::curriculum::{TrainConfig, Trainer};
use hpdc::learn::refine::{refine, RefineCache};
use hpdc::library::{KnownConditions, SkillLibrary};
use hpdc::sim::rng_for;

fn bench(c: &mut Criterion) {
    let d = reference_domains::reference_domain("crafting", false);
    let mut model = KnownConditions { domain: &d };
    let goal = d.goal.clone().expect("crafting has a goal");
    let trained = Trainer::for_model(&model)
        .run(
            &d,
            SkillLibrary::from_domain(&d),
            &mut model,
            &TrainConfig::known_conditions(0),
            &goal,
            &mut |_| {},
        )
        .expect("crafting trains")
        .library;
    let model = KnownConditions { domain: &d };
    c.bench_function("refine_round_crafting", |b| {
        b.iter(|| {
            let mut lib = trained.clone();
            let mut rng = rng_for(0, 2);
            for id in lib.learned() {
                black_box(refine(
                    &mut lib,
                    id,
                    &d,
                    &model,
                    &mut rng,
                    &mut RefineCache::default(),
                ));
            }
            lib
        })
    });
    let opts = ExportOptions {
        use_path: "crafting.hpd".into(),
        ..ExportOptions::default()
    };
    c.bench_function("export_crafting", |b| {
        b.iter(|| black_box(library_source(&d, &trained, None, &opts)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
