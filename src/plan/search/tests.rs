//! The search's shortcuts against the plain search, on the shipped examples
//! (a file of its own: it loads them through `lower`, which `plan` itself
//! must not use; ARCHITECTURE.md's layers exempt `tests.rs` files).

use super::*;
use crate::library::KnownConditions;

/// The shortcuts (estimates over the goal's cone, successors left
/// unestimated past the budget, lazy states) give the same result as
/// estimating everything over every skill, on a forward domain and on
/// ones that are not, with budgets that run out at every stage.
#[test]
fn shortcuts_give_the_plain_search_result() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut budget_runs = 0;
    for (file, goals) in [
        ("examples/random100-all.hpd", 12),
        ("examples/crafting.hpd", 40),
        ("examples/baking.hpd", 40),
    ] {
        let d = crate::lower::load(&root.join(file), &[])
            .unwrap_or_else(|_| panic!("{file} loads"))
            .domain;
        let library = SkillLibrary::primitives_only(&d);
        let model = KnownConditions { domain: &d };
        let curriculum = d.curriculum.iter().take(goals);
        for goal in curriculum.chain(d.goal.as_ref()) {
            for budget in [300, 3_000, 30_000, 300_000] {
                let mut fast = Prepared::fixed(&library, &model);
                let mut search = Search::new(&mut fast, &model, goal, budget, &[]);
                let got = search.run(&d.start);
                let mut plain = Prepared::new(&library, &model);
                let mut reference = Search::new(&mut plain, &model, goal, budget, &[]);
                reference.plain = true;
                let want = reference.run(&d.start);
                assert_eq!(got, want, "{file} budget {budget}");
                budget_runs += usize::from(want == Err(SearchFailed::Budget));
            }
        }
    }
    assert!(budget_runs > 5, "budget ran out {budget_runs} times");
}
