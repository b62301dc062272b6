//! `hpd::plan_cannot_run`: a step of a composite's plan needs what an
//! earlier step undid (by its effect, or by needing the opposite with no
//! step between setting it back), so the plan runs to its end from no
//! state. The derivation finds it (`check::derive`, `ir::compose`); this
//! rule reports it, on the step that cannot run.
//!
//! A plan that cannot run is one mistake: `effect_plan_mismatch` does not
//! judge its stated `pre` as well.

use super::Context;
use crate::check::derive;
use crate::check::diagnostic::Diagnostic;
use crate::check::model::Body;

pub fn check(cx: &Context<'_>, out: &mut Vec<Diagnostic>) {
    let model = cx.model;
    for (id, s) in model.skills.iter().enumerate() {
        if !matches!(s.body, Body::Composite(_)) || cx.scope_broken[s.file.0 as usize] {
            continue;
        }
        out.extend(derive::cannot_run(model, id));
    }
}
