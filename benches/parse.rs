//! Parse speed: a generated 100,000-skill file (two literals per
//! condition), the size `hpdc check` must handle in under 0.5 s in all.
//! Run: `cargo bench --bench parse`.

use criterion::{criterion_group, criterion_main, Criterion};

fn big_source(n: usize) -> String {
    let mut s = String::from("domain big\nstate {\n");
    for i in 0..n {
        s.push_str(&format!("    v{i},\n"));
    }
    s.push_str("}\n");
    for i in 0..n {
        s.push_str(&format!(
            "skill s{i} {{ pre v{} & !v{} effect v{i} }}\n",
            i / 2,
            i / 3
        ));
    }
    s
}

fn parse(c: &mut Criterion) {
    let src = big_source(100_000);
    let mut g = c.benchmark_group("parse");
    g.sample_size(10);
    g.bench_function("100k_skills", |b| {
        b.iter(|| hpdc::syntax::parse(std::hint::black_box(&src)))
    });
    g.bench_function("100k_skills_fmt", |b| {
        b.iter(|| hpdc::format::format_source(std::hint::black_box(&src)))
    });
    g.finish();
}

criterion_group!(benches, parse);
criterion_main!(benches);
