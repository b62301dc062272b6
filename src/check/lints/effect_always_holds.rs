//! `hpd::effect_always_holds` (warning): a skill whose effect already
//! holds wherever its precondition holds, so it never changes anything.

use super::Context;
use crate::check::diagnostic::{codes, Diagnostic};
use crate::check::model::{Body, Lit, Precondition};

pub fn check(cx: &Context<'_>, out: &mut Vec<Diagnostic>) {
    let m = cx.model;
    for s in &m.skills {
        let (pre_cubes, effect): (Vec<&[Lit]>, &[Lit]) = match &s.body {
            Body::Primitive(p) => match &p.pre {
                Precondition::Known(d) => (d.cubes.iter().map(Vec::as_slice).collect(), &p.effect),
                Precondition::Unknown => continue,
            },
            Body::Composite(c) => match &c.derived {
                Some(d) => (vec![d.pre.as_slice()], &d.effect),
                None => continue,
            },
        };
        if effect.is_empty() || pre_cubes.is_empty() {
            continue;
        }
        if pre_cubes
            .iter()
            .all(|c| effect.iter().all(|l| c.binary_search(l).is_ok()))
        {
            let e = effect
                .iter()
                .map(|&l| m.lit_text(l))
                .collect::<Vec<_>>()
                .join(", ");
            out.push(
                Diagnostic::warning(
                    codes::EFFECT_ALWAYS_HOLDS,
                    s.file,
                    s.span,
                    format!("`{}` never changes anything: its effect already holds wherever its precondition holds", s.name),
                )
                .with_label(format!("needs and sets `{e}`"))
                .with_help("check the `pre` and the `effect`: a skill usually needs something other than what it achieves"),
            );
        }
    }
}
