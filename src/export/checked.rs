//! What `hpdc check` will make of the library export writes: the
//! checker's derivation (`ir::compose::derive`) of each composite it
//! writes, with the true conditions, from the domain's start.
//!
//! What it is for: deciding, before writing, which learned skills can be
//! written (a plan that can run from no state cannot) and whether a
//! believed `pre` may be stated, by the checker's own rule, so that every
//! export passes `hpdc check`.
//!
//! What it must never do: judge by another rule than the checker's (a
//! flattened plan, the agent's beliefs), or recurse past `MAX_DEPTH`.

use crate::ir::compose::{self, Lit, Step};
use crate::ir::{Cube, Domain, Precondition};
use crate::library::{CompositeId, Origin, SkillLibrary, SkillRef, MAX_DEPTH};
use std::collections::BTreeMap;

/// Whether composite `c` is exported as a learned skill: a learned one,
/// or a copy of a written one whose plan learning replaced (a trajectory
/// with a smaller effect, `SkillLibrary::learn_trajectory`): it is then no
/// longer the skill its written name stands for in the file.
pub(super) fn exported_as_learned(domain: &Domain, library: &SkillLibrary, c: CompositeId) -> bool {
    let Some(k) = library.composites.get(c) else {
        return false;
    };
    match k.origin {
        Origin::Learned => true,
        Origin::Written(sid) => match domain.skills.get(sid).and_then(|s| s.as_composite()) {
            Some(w) => !k
                .plan()
                .iter()
                .copied()
                .eq(w.plan.iter().map(|&p| library.ref_of(p))),
            None => false,
        },
    }
}

/// A plan step as `hpdc check` sees it in the exported file: the
/// alternatives of its condition (a primitive's true `pre`, `pre ?` as
/// anything; a composite's derived condition) and what it achieves, as
/// sorted literal lists.
pub(super) type CheckedStep = (Vec<Vec<Lit>>, Vec<Lit>);

/// What `hpdc check` will derive for the composites the export writes:
/// `ir::compose::derive` over their plans with the true conditions, from
/// the domain's start state, as the checker derives every composite.
/// Memoised by composite.
pub(super) struct CheckerView<'a> {
    domain: &'a Domain,
    library: &'a SkillLibrary,
    memo: BTreeMap<CompositeId, Option<compose::Derived>>,
}

impl<'a> CheckerView<'a> {
    pub(super) fn new(domain: &'a Domain, library: &'a SkillLibrary) -> CheckerView<'a> {
        CheckerView {
            domain,
            library,
            memo: BTreeMap::new(),
        }
    }

    /// Composite `c` as the checker derives it; `None` past
    /// [`MAX_DEPTH`] nested plans (a cycle, which refinement never makes).
    pub(super) fn derived(&mut self, c: CompositeId, depth: usize) -> Option<compose::Derived> {
        if let Some(d) = self.memo.get(&c) {
            return d.clone();
        }
        let (domain, library) = (self.domain, self.library);
        let lits = |c: &Cube| -> Vec<Lit> { c.literals().collect() };
        let d = match library.composites.get(c).map(|k| &k.origin) {
            // Written back as written: what the checker derived loading it.
            Some(Origin::Written(sid)) if !exported_as_learned(domain, library, c) => domain
                .skills
                .get(*sid)
                .and_then(|s| s.as_composite())
                .map(|w| compose::Derived {
                    pre: lits(&w.derived_pre),
                    effect: w.derived_effect.literals().collect(),
                    blocked: None,
                }),
            Some(_) if depth < MAX_DEPTH => {
                let plan = library.composites[c].plan();
                self.parts(plan, depth + 1).map(|parts| {
                    let start = |v| domain.start.get(v);
                    compose::derive(&start, &steps_of(&parts).collect::<Vec<_>>())
                })
            }
            _ => None,
        };
        self.memo.insert(c, d.clone());
        d
    }

    /// The [`CheckedStep`]s of `plan`; `None` when a step cannot be
    /// derived (a dangling reference, too deep a nesting).
    pub(super) fn parts(&mut self, plan: &[SkillRef], depth: usize) -> Option<Vec<CheckedStep>> {
        let lits = |c: &Cube| -> Vec<Lit> { c.literals().collect() };
        let mut parts = Vec::with_capacity(plan.len());
        for &r in plan {
            parts.push(match r {
                SkillRef::Primitive(k) => {
                    let p = self.domain.skills.get(k)?.as_primitive()?;
                    let alternatives = match &p.pre {
                        Precondition::Known(c) => c.cubes.iter().map(lits).collect(),
                        Precondition::Unknown => vec![Vec::new()],
                    };
                    (alternatives, p.effect.literals().collect())
                }
                SkillRef::Composite(d) => {
                    let d = self.derived(d, depth)?;
                    (vec![d.pre], d.effect)
                }
            });
        }
        Some(parts)
    }
}

fn steps_of(parts: &[CheckedStep]) -> impl Iterator<Item = Step<'_>> {
    parts.iter().map(|(alternatives, achieves)| Step {
        alternatives,
        achieves,
    })
}

/// Whether `pre` ensures that the plan can run under the true conditions,
/// as `hpdc check` judges a stated `pre` (each step finds one alternative
/// of its condition among the literals known so far,
/// `ir::compose::first_unmet`); `None` steps: it cannot tell, so no.
pub(super) fn ensures(pre: &Cube, steps: Option<&[CheckedStep]>) -> bool {
    let Some(parts) = steps else {
        return false;
    };
    // A primitive whose `pre` has no alternative at all never runs.
    if parts
        .iter()
        .any(|(alternatives, _)| alternatives.is_empty())
    {
        return false;
    }
    let known: Vec<Lit> = pre.literals().collect();
    compose::first_unmet(&known, steps_of(parts)).is_none()
}
