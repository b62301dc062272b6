//! Checker throughput: parse + check + lower of generated domains with
//! 1,000, 10,000 and 100,000 skills (benches/support/domain_gen.rs), and
//! parse + check alone (what `hpdc check` does) with one variable per
//! skill. Target: 100,000 skills checked in under 0.5 s; time linear in
//! the number of skills.
//!
//! Lowering builds dense bitsets (one bit per variable in every cube and
//! effect), so its input keeps 1,000 variables: with one variable per
//! skill the IR itself would be 100,000 × 100,000 bits.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::path::PathBuf;

#[path = "support/domain_gen.rs"]
mod domain_gen;

fn write(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hpdc-bench-check-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write bench fixture");
    p
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("check");
    g.sample_size(10);
    for &n in &[1_000usize, 10_000, 100_000] {
        g.throughput(Throughput::Elements(n as u64));
        let wide_text = domain_gen::domain(n, n);
        let wide = write(&format!("wide{n}.hpd"), &wide_text);
        // The parser's share, to tell its cost from the checker's.
        g.bench_with_input(BenchmarkId::new("parse", n), &wide_text, |b, t| {
            b.iter(|| assert!(hpdc::syntax::parse(t).errors.is_empty()))
        });
        g.bench_with_input(BenchmarkId::new("parse+check", n), &wide, |b, p| {
            b.iter(|| {
                let (_, d) = hpdc::check::check_paths(std::slice::from_ref(p));
                assert!(!d.has_errors());
            })
        });
        let narrow = write(&format!("narrow{n}.hpd"), &domain_gen::domain(n, 1_000));
        g.bench_with_input(BenchmarkId::new("parse+check+lower", n), &narrow, |b, p| {
            b.iter(|| {
                let l = hpdc::lower::load(p, &[]).expect("generated domain is valid");
                assert_eq!(l.domain.primitives().count(), n);
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
