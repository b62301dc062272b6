//! Composite conditions as the planner asks them: every step's condition
//! asked in the one state the planner is in.
//!
//! What it is for: "the condition the agent believes `r` needs in `s`",
//! for a primitive from the [`ConditionModel`], for a composite worked
//! backwards over its plan by the shared rule (`ir::compose`), as the
//! reference's `Skill.get_condition` does; and a memo that computes each
//! composite's condition once per planning call (or once per episode, for
//! a model whose answers do not depend on the state).
//!
//! What it must never do: recurse without bound ([`MAX_DEPTH`]), give a
//! different answer through the memo than without it, or keep an answer of
//! a model that may draw ([`Reuse::Nothing`]: every question asks again).

use super::{CompositeId, ConditionModel, Reuse, SkillLibrary, SkillRef};
use crate::ir::compose::{self, PlanSteps};
use crate::ir::hash::FastMap;
use crate::ir::{Cube, CubeWords, SkillId, State};
use crate::sim::Rng64;
use std::borrow::Cow;
use std::convert::Infallible;

/// Composite nesting deeper than this is treated as a cycle (which only a
/// bug elsewhere could create): condition and flatten stop there instead of
/// overflowing the stack.
pub const MAX_DEPTH: usize = 64;

/// Composite conditions computed at one state, as [`CubeWords`], with their
/// composite heights; and what that computation reads of an unchanging
/// library at this state: primitive conditions (of a pure model) and
/// composite effects, as words. Only looked up, never iterated.
///
/// It must only ever be used at one state, of one unchanging library — or,
/// for a [`Reuse::StateFree`] model, at any state of one unchanging
/// library. With a model whose answers may draw it keeps nothing.
#[derive(Debug, Clone, Default)]
pub struct ConditionMemo {
    /// The model's answers may be kept ([`Reuse::pure`]).
    pure: bool,
    conditions: FastMap<CompositeId, MemoEntry>,
    primitives: FastMap<SkillId, CubeWords>,
    effects: FastMap<CompositeId, CubeWords>,
}

#[derive(Debug, Clone)]
struct MemoEntry {
    words: CubeWords,
    height: usize,
}

impl SkillLibrary {
    /// The condition the agent believes `r` needs in `s`. A composite's is
    /// computed from its plan as the reference's `Skill.get_condition`
    /// (`ir::compose::condition`), every step asked in `s`.
    pub fn condition(
        &self,
        r: SkillRef,
        s: &State,
        model: &dyn ConditionModel,
        rng: &mut Rng64,
    ) -> Cube {
        self.condition_at(r, s, model, rng, 0)
    }

    /// Whether the agent believes `r` fails in `s`: a primitive asks the
    /// condition model; a composite, whether its computed condition fails.
    pub fn fails_in(
        &self,
        r: SkillRef,
        s: &State,
        model: &dyn ConditionModel,
        rng: &mut Rng64,
    ) -> bool {
        match r {
            SkillRef::Primitive(id) => model.fails_in(id, s),
            SkillRef::Composite(_) => !self.condition(r, s, model, rng).holds(s),
        }
    }

    fn condition_at(
        &self,
        r: SkillRef,
        s: &State,
        model: &dyn ConditionModel,
        rng: &mut Rng64,
        depth: usize,
    ) -> Cube {
        let c = match r {
            SkillRef::Primitive(id) => return model.condition(id, s, rng),
            SkillRef::Composite(c) => c,
        };
        let plan = self.composites[c].plan();
        if plan.is_empty() || depth >= MAX_DEPTH {
            return Cube::empty(self.num_vars);
        }
        let mut steps = AtState {
            library: self,
            plan,
            s,
            model,
            rng,
            depth,
        };
        match compose::condition(&mut steps) {
            Ok(cond) => cond.unwrap_or_else(|| Cube::empty(self.num_vars)),
            Err(never) => match never {},
        }
    }
}

/// A plan's steps asked in one state, without a memo.
struct AtState<'a> {
    library: &'a SkillLibrary,
    plan: &'a [SkillRef],
    s: &'a State,
    model: &'a dyn ConditionModel,
    rng: &'a mut Rng64,
    depth: usize,
}

impl PlanSteps for AtState<'_> {
    type Lits = Cube;
    type Error = Infallible;
    fn len(&self) -> usize {
        self.plan.len()
    }
    fn condition(&mut self, i: usize) -> Result<Cow<'_, Cube>, Infallible> {
        let c =
            self.library
                .condition_at(self.plan[i], self.s, self.model, self.rng, self.depth + 1);
        Ok(Cow::Owned(c))
    }
    fn achieves(&mut self, i: usize) -> Result<Cow<'_, Cube>, Infallible> {
        Ok(Cow::Borrowed(self.library.effect(self.plan[i])))
    }
}

impl ConditionMemo {
    /// A memo for a model that allows `reuse` (nothing is kept below
    /// [`Reuse::Pure`]).
    pub fn new(reuse: Reuse) -> ConditionMemo {
        ConditionMemo {
            pure: reuse.pure(),
            ..ConditionMemo::default()
        }
    }

    /// [`SkillLibrary::condition`] remembering composite conditions here
    /// (see the type for where it may be used). A plan's skills share
    /// sub-skills, so the recursion visits each composite once instead of
    /// once per occurrence. Same result as without it: a value is reused
    /// only at depths where the [`MAX_DEPTH`] cut-off cannot reach into it.
    pub fn condition(
        &mut self,
        library: &SkillLibrary,
        r: SkillRef,
        s: &State,
        model: &dyn ConditionModel,
        rng: &mut Rng64,
    ) -> Cube {
        if self.pure {
            self.condition_at(library, r, s, model, rng, 0)
                .0
                .to_cube(library.num_vars)
        } else {
            library.condition_at(r, s, model, rng, 0)
        }
    }

    /// Distance of `r`'s condition from `s` (the closest-skill tie-break).
    pub fn distance(
        &mut self,
        library: &SkillLibrary,
        r: SkillRef,
        s: &State,
        model: &dyn ConditionModel,
        rng: &mut Rng64,
    ) -> usize {
        match r {
            SkillRef::Primitive(id) => model.distance(id, s, rng),
            SkillRef::Composite(c) if self.pure => {
                self.words(library, c, s, model, rng).distance(s)
            }
            SkillRef::Composite(_) => library.condition_at(r, s, model, rng, 0).distance(s),
        }
    }

    /// Whether `r`'s condition ([`ConditionMemo::condition`]) holds in `s`.
    pub fn holds(
        &mut self,
        library: &SkillLibrary,
        r: SkillRef,
        s: &State,
        model: &dyn ConditionModel,
        rng: &mut Rng64,
    ) -> bool {
        match r {
            SkillRef::Composite(c) if self.pure => self.words(library, c, s, model, rng).holds(s),
            _ => self.condition(library, r, s, model, rng).holds(s),
        }
    }

    /// Composite `c`'s condition as [`ConditionMemo::condition`] computes
    /// it for a pure model, without making it a dense cube: its entry when
    /// there is one that would be returned (no copy), else computed now.
    fn words(
        &mut self,
        library: &SkillLibrary,
        c: CompositeId,
        s: &State,
        model: &dyn ConditionModel,
        rng: &mut Rng64,
    ) -> Cow<'_, CubeWords> {
        let hit = self
            .conditions
            .get(&c)
            .is_some_and(|e| e.height <= MAX_DEPTH);
        if !hit {
            let r = SkillRef::Composite(c);
            return Cow::Owned(self.condition_at(library, r, s, model, rng, 0).0);
        }
        // (`hit`: the entry is there; the default is not reached.)
        self.conditions.get(&c).map_or_else(
            || Cow::Owned(CubeWords::default()),
            |e| Cow::Borrowed(&e.words),
        )
    }

    /// The condition at `depth` and, when the depth cut-off did not apply
    /// anywhere inside, the composite height (composites with a plan on
    /// the longest chain below, this one included): the value is then the
    /// same at every depth `d` with `d + height <= MAX_DEPTH`. The same
    /// computation as [`SkillLibrary::condition`], on [`CubeWords`]: a
    /// learned skill's plan has hundreds of steps at 10,000 variables, each
    /// of a literal or two, and every episode computes its condition anew
    /// (the library changed since the last).
    fn condition_at(
        &mut self,
        library: &SkillLibrary,
        r: SkillRef,
        s: &State,
        model: &dyn ConditionModel,
        rng: &mut Rng64,
        depth: usize,
    ) -> (CubeWords, Option<usize>) {
        let c = match r {
            SkillRef::Primitive(id) => {
                // A pure model's answer for this state: ask it once.
                let words = self
                    .primitives
                    .entry(id)
                    .or_insert_with(|| CubeWords::of(&model.condition(id, s, rng)));
                return (words.clone(), Some(0));
            }
            SkillRef::Composite(c) => c,
        };
        if let Some(e) = self.conditions.get(&c) {
            if depth + e.height <= MAX_DEPTH {
                return (e.words.clone(), Some(e.height));
            }
        }
        let plan = library.composites[c].plan();
        if plan.is_empty() {
            return (CubeWords::default(), Some(0));
        }
        if depth >= MAX_DEPTH {
            return (CubeWords::default(), None);
        }
        let mut steps = Memoised {
            memo: self,
            library,
            plan,
            s,
            model,
            rng,
            depth,
            height: Some(0),
        };
        let cond = match compose::condition(&mut steps) {
            Ok(cond) => cond.unwrap_or_default(),
            Err(never) => match never {},
        };
        let height = steps.height.map(|h| h + 1);
        if let Some(h) = height {
            let entry = MemoEntry {
                words: cond.clone(),
                height: h,
            };
            self.conditions.insert(c, entry);
        }
        (cond, height)
    }
}

/// A plan's steps asked in one state through a [`ConditionMemo`]; tracks
/// the height of what it asked (`None` once the depth cut-off applied).
struct Memoised<'a> {
    memo: &'a mut ConditionMemo,
    library: &'a SkillLibrary,
    plan: &'a [SkillRef],
    s: &'a State,
    model: &'a dyn ConditionModel,
    rng: &'a mut Rng64,
    depth: usize,
    height: Option<usize>,
}

impl PlanSteps for Memoised<'_> {
    type Lits = CubeWords;
    type Error = Infallible;
    fn len(&self) -> usize {
        self.plan.len()
    }
    fn condition(&mut self, i: usize) -> Result<Cow<'_, CubeWords>, Infallible> {
        let (model, s) = (self.model, self.s);
        match self.plan[i] {
            // A primitive's words (height 0) and a usable memo entry are
            // read in place: copying them was an allocation per step.
            SkillRef::Primitive(id) => {
                let rng = &mut *self.rng;
                let words = self
                    .memo
                    .primitives
                    .entry(id)
                    .or_insert_with(|| CubeWords::of(&model.condition(id, s, rng)));
                Ok(Cow::Borrowed(words))
            }
            SkillRef::Composite(k) => {
                let usable = self
                    .memo
                    .conditions
                    .get(&k)
                    .is_some_and(|e| self.depth + 1 + e.height <= MAX_DEPTH);
                if usable {
                    let e = &self.memo.conditions[&k];
                    self.height = self.height.map(|a| a.max(e.height));
                    return Ok(Cow::Borrowed(&e.words));
                }
                let step = SkillRef::Composite(k);
                let (sub, h) =
                    self.memo
                        .condition_at(self.library, step, s, model, self.rng, self.depth + 1);
                self.height = self.height.zip(h).map(|(a, b)| a.max(b));
                Ok(Cow::Owned(sub))
            }
        }
    }
    fn achieves(&mut self, i: usize) -> Result<Cow<'_, CubeWords>, Infallible> {
        let library = self.library;
        Ok(Cow::Borrowed(match self.plan[i] {
            SkillRef::Primitive(id) => library.primitive_effect_words(id),
            SkillRef::Composite(k) => self
                .memo
                .effects
                .entry(k)
                .or_insert_with(|| CubeWords::of(&library.composites[k].effect)),
        }))
    }
}
