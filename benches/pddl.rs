//! Import speed (#22): a gripper problem of 50 rooms and 500 balls grounds
//! to 102,450 actions (pick and drop for each ball, room and gripper, and
//! the 2,450 moves) over 26,052 variables; `hpdc import pddl` must take
//! under 2 s for it. Also a logistics problem whose drive and fly actions
//! are bound through static `in-city` facts (the join, not the product).
//! Run: `cargo bench --bench pddl`.

use criterion::{criterion_group, criterion_main, Criterion};
use std::fmt::Write as _;
use std::path::Path;

fn gripper(rooms: usize, balls: usize) -> String {
    let mut s = String::from("(define (problem big) (:domain gripper-typed) (:objects");
    for r in 0..rooms {
        let _ = write!(s, " r{r}");
    }
    s.push_str(" - room left right - gripper");
    for b in 0..balls {
        let _ = write!(s, " b{b}");
    }
    s.push_str(" - ball) (:init (at-robby r0) (free left) (free right)");
    for b in 0..balls {
        let _ = write!(s, " (at b{b} r{})", b % rooms);
    }
    s.push_str(") (:goal (and");
    for b in 0..balls {
        let _ = write!(s, " (at b{b} r{})", (b + 1) % rooms);
    }
    s.push_str(")))");
    s
}

fn logistics(cities: usize, per_city: usize, packages: usize) -> String {
    let mut s =
        String::from("(define (problem big) (:domain logistics) (:objects plane1 - airplane");
    let mut init = String::from(" (at plane1 apt0)");
    for c in 0..cities {
        let _ = write!(s, " city{c} - city apt{c} - airport truck{c} - truck");
        let _ = write!(init, " (in-city apt{c} city{c}) (at truck{c} apt{c})");
        for l in 0..per_city {
            let _ = write!(s, " pos{c}_{l} - location");
            let _ = write!(init, " (in-city pos{c}_{l} city{c})");
        }
    }
    let mut goal = String::new();
    for p in 0..packages {
        let _ = write!(s, " pkg{p} - package");
        let _ = write!(init, " (at pkg{p} pos{}_0)", p % cities);
        let _ = write!(goal, " (at pkg{p} pos{}_1)", (p + 1) % cities);
    }
    let _ = write!(s, ") (:init{init}) (:goal (and{goal})))");
    s
}

fn import(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/pddl");
    let g = dir.path().join("gripper.pddl");
    std::fs::write(&g, gripper(50, 500)).unwrap();
    let l = dir.path().join("logistics.pddl");
    std::fs::write(&l, logistics(10, 10, 100)).unwrap();
    let gd = fixtures.join("gripper/domain.pddl");
    let ld = fixtures.join("logistics/domain.pddl");
    let n = hpdc::pddl::import(&gd, &g, hpdc::pddl::Curriculum::Goals)
        .unwrap()
        .skills;
    assert!(n >= 100_000, "{n} actions");
    let mut group = c.benchmark_group("pddl_import");
    group.sample_size(10);
    group.bench_function("gripper_102450_actions", |b| {
        b.iter(|| hpdc::pddl::import(&gd, &g, hpdc::pddl::Curriculum::Goals).unwrap())
    });
    group.bench_function("logistics_10_cities", |b| {
        b.iter(|| hpdc::pddl::import(&ld, &l, hpdc::pddl::Curriculum::Goals).unwrap())
    });
    group.finish();
}

criterion_group!(benches, import);
criterion_main!(benches);
