//! What a search reads of the library and the model before it starts
//! ([`Prepared`]): the primitives it expands, their effects on words, the
//! relaxed estimate's view of their believed conditions, and, for a model
//! fixed for the run, their conditions on words and readers by variable.
//!
//! What it must never do: read the simulator's truth (conditions come from
//! the model's [`ConditionModel::summary`]), or outlive the model state it
//! was made from (the agent makes it again when
//! [`ConditionModel::summaries_version`] changes).

use super::super::relaxed::{Fact, Relaxation, RelaxedSkill};
use super::scratch::Scratch;
use crate::ir::{Condition, Cube, CubeWords, EffectWords, SkillId};
use crate::library::{ConditionModel, SkillLibrary, SkillRef};
use std::collections::BTreeSet;

/// One primitive as the search expands it (its effect as words is
/// [`Prepared::effects`] at the same position).
pub(super) struct Step {
    pub(super) id: SkillId,
}

/// What a search reads of the library and the model before it starts:
/// every primitive with an effect (the ones in the index), in ascending
/// id order, with its believed condition as the relaxed estimate sees it.
/// Built once per search, or once per run for a model whose answers are
/// fixed for the run ([`Prepared::new`] reads every primitive's
/// condition: at 100,000 variables that was most of a search).
pub struct Prepared {
    pub(super) steps: Vec<Step>,
    /// Per step, its effect as words: the node table reads them by
    /// position, kept here so that a search does not collect them (at
    /// 100,000 variables a list of every step per search phase).
    pub(super) effects: Vec<EffectWords>,
    pub(super) relaxation: Relaxation,
    /// For a model whose answers are fixed for the run
    /// ([`Prepared::fixed`]): per step, its condition as words (`None`: no
    /// condition), which is what the model's `fails_in` answers from.
    /// Asking the model was most of an expansion at 10,000 variables.
    pub(super) fixed: Option<Vec<Option<Vec<CubeWords>>>>,
    /// Without `fixed` (conditions learned): per step, its believed
    /// condition as the estimate reads it (the model's summary; `None`: no
    /// condition), on words. The search expands the goal's cone of these
    /// conditions, and expands every step at a node where a cone step is
    /// believed to fail although this condition holds (the model reads
    /// more of the state than its summary says: a skill never seen succeed
    /// fails in the very states it failed in), see `Search::in_cone`.
    pub(super) believed: Vec<Option<Vec<CubeWords>>>,
    /// With `fixed`: per variable, the steps whose condition or effect
    /// mentions it.
    /// Per step, the planning condition `believed` and the relaxation's
    /// alternatives were made from (`None`: no condition), and those
    /// alternatives: what [`Prepared::renewed`] takes over.
    pub(super) conditions: Vec<Option<Condition>>,
    pub(super) alternatives: Vec<Option<Vec<Vec<Fact>>>>,
    pub(super) readers: Readers,
    /// Per step, its effect when it writes one word: `(word, set,
    /// clear)`, else word `u32::MAX` (ask [`Prepared::effects`]). An
    /// expansion tests every step's effect, and following each one's list
    /// was a tenth of a learning run at 1,000 variables.
    pub(super) one_word: Vec<(u32, u64, u64)>,
    /// The last search's tables and estimates, for the next over this
    /// view ([`scratch`]).
    pub(super) scratch: Scratch,
}

/// Steps by variable, as offsets.
#[derive(Default)]
pub(super) struct Readers {
    start: Vec<u32>,
    steps: Vec<u32>,
}

impl Readers {
    pub(super) fn of(&self, v: usize) -> &[u32] {
        match (self.start.get(v), self.start.get(v + 1)) {
            (Some(&a), Some(&b)) => &self.steps[a as usize..b as usize],
            _ => &[],
        }
    }
}

impl Prepared {
    pub fn new(library: &SkillLibrary, model: &dyn ConditionModel) -> Prepared {
        Prepared::renewed(library, model, None)
    }

    /// [`Prepared::new`], taking over from `old` (made from the same library
    /// and model before the model's summaries changed) each step's believed
    /// condition on words and its relaxed alternatives where the model's
    /// planning condition is the one `old` was made from: the same values
    /// as made afresh, without reading the condition's literals again (most
    /// steps keep theirs: an observation changes one skill's summary, and
    /// a learning agent made this again after most steps at 1,000
    /// variables, issue #21).
    pub fn renewed(
        library: &SkillLibrary,
        model: &dyn ConditionModel,
        mut old: Option<Prepared>,
    ) -> Prepared {
        // Ascending ids: successors, and therefore ties, in skill order.
        let ids: BTreeSet<SkillId> = library
            .keys()
            .iter()
            .flat_map(|&k| library.skills_under(k))
            .filter_map(|r| match r {
                SkillRef::Primitive(id) => Some(*id),
                SkillRef::Composite(_) => None,
            })
            .collect();
        let mut steps = Vec::with_capacity(ids.len());
        let mut effects = Vec::with_capacity(ids.len());
        let mut relaxed = Vec::with_capacity(ids.len());
        let mut believed = Vec::with_capacity(ids.len());
        let mut conditions = Vec::with_capacity(ids.len());
        // `old`'s steps are ascending too: one cursor.
        let mut at = 0;
        for id in ids {
            let condition = model
                .planning_condition(id)
                .filter(|c: &Condition| !c.is_always());
            let kept = old.as_mut().and_then(|o| {
                while o.steps.get(at).is_some_and(|s| s.id < id) {
                    at += 1;
                }
                (o.steps.get(at).is_some_and(|s| s.id == id) && o.conditions[at] == condition).then(
                    || {
                        (
                            std::mem::take(&mut o.believed[at]),
                            std::mem::take(&mut o.alternatives[at]),
                        )
                    },
                )
            });
            let alternatives = match kept {
                Some((words, alternatives)) => {
                    believed.push(words);
                    alternatives
                }
                None => {
                    believed.push(
                        condition
                            .as_ref()
                            .map(|c| c.cubes.iter().map(CubeWords::of).collect()),
                    );
                    condition
                        .as_ref()
                        .map(|c| c.cubes.iter().map(facts_of).collect())
                }
            };
            conditions.push(condition);
            let effect_cube = library.effect(SkillRef::Primitive(id));
            relaxed.push(RelaxedSkill {
                alternatives,
                adds: facts_of(effect_cube),
            });
            steps.push(Step { id });
            effects.push(library.primitive_effect_change(id).clone());
        }
        let one_word = effects
            .iter()
            .map(|e: &EffectWords| match e.words() {
                &[(w, set, clear)] if w < u32::MAX as usize => (w as u32, set, clear),
                _ => (u32::MAX, 0, 0),
            })
            .collect();
        let relaxation = Relaxation::new(library.num_vars(), &relaxed);
        Prepared {
            steps,
            effects,
            relaxation,
            fixed: None,
            believed,
            conditions,
            alternatives: relaxed.into_iter().map(|r| r.alternatives).collect(),
            readers: Readers::default(),
            one_word,
            scratch: Scratch::default(),
        }
    }

    /// [`Prepared::new`] for a model whose answers are fixed for the run
    /// (known conditions, [`crate::library::Reuse::Fixed`]): a step fails
    /// in `s` exactly when its stated condition (the model's
    /// [`ConditionModel::summary`]) does not hold there.
    pub fn fixed(library: &SkillLibrary, model: &dyn ConditionModel) -> Prepared {
        let mut p = Prepared::new(library, model);
        p.believed = Vec::new();
        p.fixed = Some(
            p.steps
                .iter()
                .map(|a| {
                    let c = model.summary(a.id).condition?;
                    Some(c.cubes.iter().map(CubeWords::of).collect())
                })
                .collect(),
        );
        let n = library.num_vars();
        let mut by_var: Vec<Vec<u32>> = vec![Vec::new(); n];
        for (i, effect) in p.effects.iter().enumerate() {
            let mut vars: Vec<usize> = Vec::new();
            for &(w, set, clear) in effect.words() {
                let mut bits = set | clear;
                while bits != 0 {
                    vars.push(w * 64 + bits.trailing_zeros() as usize);
                    bits &= bits - 1;
                }
            }
            if let Some(Some(Some(cubes))) = p.fixed.as_ref().map(|f| f.get(i)) {
                for c in cubes {
                    vars.extend(c.literals().map(|(v, _)| v));
                }
            }
            vars.sort_unstable();
            vars.dedup();
            for v in vars {
                if let Some(list) = by_var.get_mut(v) {
                    list.push(i as u32);
                }
            }
        }
        let mut start = vec![0u32];
        let mut steps = Vec::new();
        for list in by_var {
            steps.extend(list);
            start.push(steps.len() as u32);
        }
        p.readers = Readers { start, steps };
        p
    }
}

pub(super) fn facts_of(c: &Cube) -> Vec<Fact> {
    c.literals()
        .map(|(v, val)| (2 * v + usize::from(val)) as Fact)
        .collect()
}
