//! The rules that judge a resolved [`Model`], one per file (the layout
//! ruff follows): each gets the model and what it needs to stay quiet
//! about what only follows from an error reported already, and adds its
//! diagnostics. Errors first (`plan_cycle`, `effect_plan_mismatch`,
//! `plan_cannot_run`, `unreachable_goal`); the warnings run only on a
//! model without errors.
//!
//! What a rule must never do: report twice what one mistake causes, depend
//! on hash order, or take more than linear time in the size of the domain.

pub mod constant_variable;
pub mod effect_always_holds;
pub mod effect_plan_mismatch;
pub mod library_domain_changed;
pub mod plan_cannot_run;
pub mod plan_cycle;
pub mod pre_stricter_than_plan;
pub mod unreachable_goal;
pub mod unused_composite;

use super::diagnostic::Diagnostic;
use super::load::Loader;
use super::model::Model;

/// What a rule may look at.
#[derive(Clone, Copy)]
pub struct Context<'a> {
    pub model: &'a Model,
    pub loader: &'a Loader,
    /// Per file id: a `--skills` library file.
    pub skills_library: &'a [bool],
    /// Per file id: a file in scope of it has syntax errors.
    pub scope_broken: &'a [bool],
}

/// Every warning rule, in the order their reports come (before sorting).
pub fn warnings(cx: &Context<'_>, out: &mut Vec<Diagnostic>) {
    effect_always_holds::check(cx, out);
    constant_variable::check(cx, out);
    unused_composite::check(cx, out);
    pre_stricter_than_plan::check(cx, out);
    library_domain_changed::check(cx, out);
}
