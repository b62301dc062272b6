//! Test oracles and comparison switches: what the tests hold the toolchain
//! against, kept out of the modules' own API.
//!
//! What it is for: an independent replay of executed steps against the
//! domain's true preconditions ([`validate_plan`]), and the settings that
//! reproduce earlier, slower mechanisms so tests can assert the current
//! ones give the same results ([`memo_clearing_facts`]).
//!
//! What it must never do: be used by the agent, the planner or a command:
//! an oracle knows the simulator's truth, and a comparison switch only
//! costs time.

pub use crate::plan::validate::{validate_plan, Validation};

use crate::learn::memo::RefineMemo;

/// A refinement memo that keeps outcomes across episodes but forgets the
/// facts about plans on every plan change and between passes (the trainer
/// before precise invalidation): the same results, which
/// `tests/it/refine_memo.rs` checks.
pub fn memo_clearing_facts() -> RefineMemo {
    RefineMemo::new(true).with_cleared_facts(true)
}

/// A memo (on or off) under which every refinement starts from a cache of
/// its own and is promised nothing about names: the reference for the
/// graphs, facts and readiness refinements keep for each other, which
/// `tests/it/refine_memo.rs` checks give the same results.
pub fn memo_with_fresh_caches(on: bool) -> RefineMemo {
    RefineMemo::new(on).with_fresh_caches(true)
}
