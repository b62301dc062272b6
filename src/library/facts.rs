//! Facts derived from a library's plans: flattened lengths, composed
//! effects, expansions, readiness, and composite conditions from a start
//! state (each step asked in the state a noise-free replay of the plan
//! reaches). Refinement asks them of every candidate; export asks them of
//! what it writes.
//!
//! What it is for: answering those questions once per composite and
//! keeping the answers ([`FactsCache`]) until a plan they read changes.
//!
//! What it must never do: recurse without bound (a plan that refers to
//! itself is [`FactsError::Cycle`], an expansion past [`WORK_BUDGET`]
//! steps [`FactsError::TooLarge`]), or answer differently from a memo than
//! from a recomputation: the work a memoised answer cost is counted again
//! on every hit, so the budget runs out where it would without the memo.

use super::{CompositeId, ConditionModel, Reuse, SkillLibrary, SkillRef};
use crate::ir::compose::{self, PlanSteps};
use crate::ir::hash::{FastMap, FastSet};
use crate::ir::{Cube, Domain, Effect, SkillId, SkillKind, SparseCube, State};
use std::borrow::Cow;
use std::collections::BTreeSet;
use std::sync::Arc;

/// Upper bound on the skill expansions one top-level fact computation may
/// do (the count restarts with each), so a
/// hand-written library whose plans nest exponentially (`a = b, b`,
/// `b = c, c`, …) is refused instead of hanging.
const WORK_BUDGET: usize = 1_000_000;

/// Where [`SkillFacts`] asks a primitive's condition: refinement's
/// condition model (a learner may draw), export's summaries. Every closure
/// `FnMut(SkillId, &State) -> Cube` is one.
pub trait Oracle {
    /// Primitive `k`'s condition in `s`.
    fn condition(&mut self, k: SkillId, s: &State) -> Cube;
    /// The same answer as a shared sparse cube, with the same draws: what
    /// `SparseCube::from_cube` of [`Oracle::condition`] gives. Overridden
    /// where the model keeps its answers sparse.
    fn sparse_condition(&mut self, k: SkillId, s: &State) -> Arc<SparseCube> {
        Arc::new(SparseCube::from_cube(&self.condition(k, s)))
    }
}

impl<F: FnMut(SkillId, &State) -> Cube> Oracle for F {
    fn condition(&mut self, k: SkillId, s: &State) -> Cube {
        self(k, s)
    }
}

/// Why facts about a skill could not be computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FactsError {
    /// A plan refers to itself through other composites.
    Cycle(CompositeId),
    /// Expanding the plans would take more than [`WORK_BUDGET`] steps.
    TooLarge,
    /// A skill reference outside the domain or library.
    Dangling,
}

/// Derived facts about skills of a library: flattened lengths, composed
/// effects, conditions, readiness. Memoised per call site; conditions are
/// asked from an oracle so refinement can sample a learner while export
/// uses its deterministic summary.
pub struct SkillFacts<'a> {
    library: &'a SkillLibrary,
    domain: &'a Domain,
    /// The memoised facts (see [`FactsCache`]).
    cache: FactsCache,
    in_progress: BTreeSet<CompositeId>,
    work: usize,
    /// Set when the condition oracle is pure (see [`Reuse::Pure`]):
    /// composite conditions are then
    /// memoised by (skill, start state's words: hashing them is far cheaper
    /// than hashing the bit vector), with the work they cost so the
    /// budget counts as if they had been recomputed. Only looked up, never
    /// iterated, so a hash map cannot affect results.
    pure: bool,
    /// Set when, besides pure, the oracle gives each primitive the same
    /// cube in every state ([`Reuse::StateFree`]).
    /// A composite's condition is then the same from every start state,
    /// and so is the work computing it costs (the same steps are walked
    /// and asked), so it is memoised once per composite instead of once
    /// per (composite, start state): refinement asks each candidate's
    /// condition from every new trajectory's start state.
    state_free: bool,
    /// Set when the oracle's answers do not depend on the state asked in
    /// (they may draw: a sampling learner such as omp-gmm,
    /// [`crate::library::ConditionModel::state_blind`]): a composite's
    /// condition is then derived on sparse cubes, every step asked in the
    /// start state, as with [`Reuse::StateFree`] but kept nowhere.
    blind: bool,
}

/// The memoised facts of a [`SkillFacts`], kept between refinements of
/// one library. Every fact about a composite depends only on its plan and,
/// through it, on the plans of the composites it expands to (and, for
/// conditions and readiness, on the condition model), so it stays valid
/// until one of those plans changes; whoever keeps it must call
/// [`FactsCache::plan_changed`] then.
///
/// Invalidation is precise: each composite whose facts were computed is
/// registered as a user of the composites its plan names, and a plan
/// change forgets the changed composite and, transitively, its users.
/// [`FactsCache::clear_on_change`] forgets everything instead (what the
/// trainer did before; tests compare both).
#[derive(Default)]
pub struct FactsCache {
    // Every table here is only looked up, never iterated, so hashing
    // cannot change a result.
    flat_len: FastMap<CompositeId, usize>,
    effect: FastMap<CompositeId, Effect>,
    /// Per composite, per target: whether it expands to the target. The
    /// target is stored as a `u32` (a target beyond is not cached): there
    /// is an entry per composite a refinement's candidates reach, for every
    /// copy refined, the cache's bulk on large libraries.
    uses: FastMap<CompositeId, FastMap<u32, bool>>,
    /// Per composite: how many steps walking its expansion visits at most
    /// (every plan step of the expansion tree, sharing not counted), for
    /// [`SkillFacts::uses_unnamed`].
    walk_bound: FastMap<CompositeId, usize>,
    /// Composite → whether all its primitives are ready, for the one
    /// condition model these facts are asked with.
    ready: FastMap<CompositeId, bool>,
    condition_memo: FastMap<CompositeId, FastMap<Vec<u64>, (Cube, usize)>>,
    /// With state-free conditions, in place of `condition_memo`: each
    /// primitive's condition, and each composite's with the work it cost,
    /// as the sparse cube refinement's graph holds
    /// ([`SkillFacts::sparse_condition`]).
    primitive_conditions: FastMap<SkillId, Arc<SparseCube>>,
    sparse_conditions: FastMap<CompositeId, (Arc<SparseCube>, usize)>,
    /// Composite → the composites whose facts were computed from a plan
    /// naming it (possibly stale, which only forgets more than needed).
    users: FastMap<CompositeId, Vec<CompositeId>>,
    /// Composites registered in `users` under their current plan.
    registered: FastSet<CompositeId>,
    /// Forget every fact on any plan change instead of the affected ones.
    clear_all: bool,
    /// [`ConditionModel::reuse`] of the one model these facts are asked
    /// with, once: it may look at every primitive.
    reuse: Option<Reuse>,
}

impl std::fmt::Debug for FactsCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FactsCache")
            .field("flat_len", &self.flat_len.len())
            .field("conditions", &self.condition_memo.len())
            .field("clear_all", &self.clear_all)
            .finish_non_exhaustive()
    }
}

impl FactsCache {
    /// Forget every fact that depends on plans.
    pub fn clear(&mut self) {
        *self = FactsCache {
            clear_all: self.clear_all,
            reuse: self.reuse,
            ..FactsCache::default()
        };
    }

    /// [`ConditionModel::reuse`] of `conditions` (the one model this cache
    /// serves), asked once.
    pub fn reuse(&mut self, conditions: &dyn ConditionModel) -> Reuse {
        *self.reuse.get_or_insert_with(|| conditions.reuse())
    }

    /// A cache that forgets everything on any plan change (the behaviour
    /// before precise invalidation), for comparisons.
    pub(crate) fn clear_on_change() -> FactsCache {
        FactsCache {
            clear_all: true,
            ..FactsCache::default()
        }
    }

    /// Composite `c`'s plan changed: forget its facts and those of every
    /// composite that expands to it.
    pub fn plan_changed(&mut self, c: CompositeId) {
        if self.clear_all {
            self.clear();
            return;
        }
        let mut todo = vec![c];
        let mut seen: BTreeSet<CompositeId> = BTreeSet::new();
        while let Some(x) = todo.pop() {
            if !seen.insert(x) {
                continue;
            }
            self.flat_len.remove(&x);
            self.effect.remove(&x);
            self.ready.remove(&x);
            self.condition_memo.remove(&x);
            self.sparse_conditions.remove(&x);
            self.uses.remove(&x);
            self.walk_bound.remove(&x);
            self.registered.remove(&x);
            if let Some(list) = self.users.remove(&x) {
                todo.extend(list);
            }
        }
    }
}

impl<'a> SkillFacts<'a> {
    pub fn new(library: &'a SkillLibrary, domain: &'a Domain) -> SkillFacts<'a> {
        SkillFacts::from_cache(library, domain, FactsCache::default())
    }

    /// Facts starting from what `cache` already knows about `library`
    /// (which must have the same plans as when the cache was filled).
    pub fn from_cache(
        library: &'a SkillLibrary,
        domain: &'a Domain,
        cache: FactsCache,
    ) -> SkillFacts<'a> {
        SkillFacts {
            library,
            domain,
            cache,
            in_progress: BTreeSet::new(),
            work: 0,
            pure: false,
            state_free: false,
            blind: false,
        }
    }

    /// What these facts memoised, to start the next ones from.
    pub fn into_cache(self) -> FactsCache {
        self.cache
    }

    /// Register `c` as a user of the composites its plan names, once per
    /// plan (before a fact about `c` is memoised).
    fn note_plan(&mut self, c: CompositeId) {
        if self.cache.clear_all || !self.cache.registered.insert(c) {
            return;
        }
        let Some(k) = self.library.composites.get(c) else {
            return;
        };
        for &r in k.plan() {
            if let SkillRef::Composite(x) = r {
                self.cache.users.entry(x).or_default().push(c);
            }
        }
    }

    /// Declare how far the condition oracle's answers may be reused: from
    /// [`Reuse::Pure`] on, composite conditions are memoised (the library
    /// must not change while these facts live); with [`Reuse::StateFree`],
    /// once per composite whatever the start state.
    pub fn with_reuse(mut self, reuse: Reuse) -> SkillFacts<'a> {
        self.pure = reuse.pure();
        self.state_free = reuse == Reuse::StateFree;
        self
    }

    /// Declare that the oracle's answers do not depend on the state asked
    /// in, though they may draw (see `blind`): composite conditions are
    /// then derived on sparse cubes, with the same questions in the same
    /// order as the dense derivation asks them.
    pub fn with_state_blind(mut self, blind: bool) -> SkillFacts<'a> {
        self.blind = blind;
        self
    }

    /// Whether the condition oracle was declared pure.
    pub fn is_pure(&self) -> bool {
        self.pure
    }

    /// Whether the condition oracle was declared pure and to give each
    /// primitive the same cube in every state ([`Reuse::StateFree`]): a
    /// skill's condition is then the same whatever the state it is asked
    /// in.
    pub fn is_state_free(&self) -> bool {
        self.pure && self.state_free
    }

    /// The library these facts are about.
    pub fn library(&self) -> &'a SkillLibrary {
        self.library
    }

    /// The memo key of a composite condition asked from `s`.
    fn condition_key<'s>(&self, s: &'s State) -> std::borrow::Cow<'s, [u64]> {
        match self.state_free {
            true => std::borrow::Cow::Borrowed(&[]),
            false => s.words(),
        }
    }

    /// Restart the work count at a top-level call (nothing in progress).
    fn top(&mut self) {
        if self.in_progress.is_empty() {
            self.work = 0;
        }
    }

    fn tick(&mut self) -> Result<(), FactsError> {
        self.work += 1;
        if self.work > WORK_BUDGET {
            Err(FactsError::TooLarge)
        } else {
            Ok(())
        }
    }

    fn plan_of(&self, c: CompositeId) -> Result<&'a [SkillRef], FactsError> {
        self.library
            .composites
            .get(c)
            .map(|k| k.plan())
            .ok_or(FactsError::Dangling)
    }

    /// Primitive `k`'s effect ([`FactsError::Dangling`]: no such primitive).
    pub fn primitive_effect(&self, k: SkillId) -> Result<&'a Effect, FactsError> {
        match self.domain.skills.get(k).map(|s| &s.kind) {
            Some(SkillKind::Primitive(p)) => Ok(&p.effect),
            _ => Err(FactsError::Dangling),
        }
    }

    /// Primitive `k`'s stated effect as a sparse cube
    /// (`SparseCube::from_words` of its effect words), shared.
    pub fn primitive_effect_cube(&mut self, k: SkillId) -> Arc<SparseCube> {
        self.library.primitive_effect_cube(k)
    }

    fn enter(&mut self, c: CompositeId) -> Result<(), FactsError> {
        if !self.in_progress.insert(c) {
            return Err(FactsError::Cycle(c));
        }
        Ok(())
    }

    /// Number of primitive steps `r` expands to (saturating).
    pub fn flat_len(&mut self, r: SkillRef) -> Result<usize, FactsError> {
        self.top();
        let c = match r {
            SkillRef::Primitive(k) => {
                self.primitive_effect(k)?;
                return Ok(1);
            }
            SkillRef::Composite(c) => c,
        };
        if let Some(&n) = self.cache.flat_len.get(&c) {
            return Ok(n);
        }
        self.enter(c)?;
        let mut n = 0usize;
        let mut result = Ok(());
        for &step in self.plan_of(c)? {
            match self.tick().and_then(|_| self.flat_len(step)) {
                Ok(k) => n = n.saturating_add(k),
                Err(e) => {
                    result = Err(e);
                    break;
                }
            }
        }
        self.in_progress.remove(&c);
        result?;
        self.note_plan(c);
        self.cache.flat_len.insert(c, n);
        Ok(n)
    }

    /// Flattened length of a sequence of skills.
    pub fn seq_len(&mut self, seq: &[SkillRef]) -> Result<usize, FactsError> {
        let mut n = 0usize;
        for &r in seq {
            n = n.saturating_add(self.flat_len(r)?);
        }
        Ok(n)
    }

    /// What executing `r` noise-free does: a primitive's effect, or the
    /// composition of a composite's plan (later steps win).
    pub fn effect(&mut self, r: SkillRef) -> Result<Effect, FactsError> {
        self.top();
        let c = match r {
            SkillRef::Primitive(k) => return self.primitive_effect(k).cloned(),
            SkillRef::Composite(c) => c,
        };
        if let Some(e) = self.cache.effect.get(&c) {
            return Ok(e.clone());
        }
        self.enter(c)?;
        let mut e = Effect::empty(self.domain.num_vars());
        let mut result = Ok(());
        for &step in self.plan_of(c)? {
            match self.tick().and_then(|_| self.effect(step)) {
                Ok(s) => e = e.then(&s),
                Err(err) => {
                    result = Err(err);
                    break;
                }
            }
        }
        self.in_progress.remove(&c);
        result?;
        self.note_plan(c);
        self.cache.effect.insert(c, e.clone());
        Ok(e)
    }

    /// The effect the library states for `r`: a primitive's, or a
    /// composite's `effect` (for a learned skill, the union of its steps'
    /// effects, as the reference keeps it). Containment and the graph's
    /// node effects use this; the replay applies [`SkillFacts::effect`].
    pub fn stated_effect(&self, r: SkillRef) -> Result<Cube, FactsError> {
        match r {
            SkillRef::Primitive(k) => Ok(self.primitive_effect(k)?.as_cube()),
            SkillRef::Composite(c) => self
                .library
                .composites
                .get(c)
                .map(|k| k.effect.clone())
                .ok_or(FactsError::Dangling),
        }
    }

    /// The primitives `r` expands to, in order.
    pub fn flatten(&mut self, r: SkillRef) -> Result<Vec<SkillId>, FactsError> {
        self.top();
        let mut out = Vec::new();
        self.flatten_into(r, &mut out)?;
        Ok(out)
    }

    fn flatten_into(&mut self, r: SkillRef, out: &mut Vec<SkillId>) -> Result<(), FactsError> {
        self.tick()?;
        match r {
            SkillRef::Primitive(k) => {
                self.primitive_effect(k)?;
                out.push(k);
                Ok(())
            }
            SkillRef::Composite(c) => {
                self.enter(c)?;
                // Readiness is memoised from flattening: every composite
                // it went through must forget it when its plan changes.
                self.note_plan(c);
                let mut result = Ok(());
                for &step in self.plan_of(c)? {
                    result = self.flatten_into(step, out);
                    if result.is_err() {
                        break;
                    }
                }
                self.in_progress.remove(&c);
                result
            }
        }
    }

    /// Whether composite `target` occurs anywhere in `r`'s expansion.
    pub fn uses(&mut self, r: SkillRef, target: CompositeId) -> Result<bool, FactsError> {
        self.top();
        let c = match r {
            SkillRef::Primitive(_) => return Ok(false),
            SkillRef::Composite(c) => c,
        };
        if c == target {
            return Ok(true);
        }
        let short = u32::try_from(target).ok();
        if let Some(&u) = short.and_then(|t| self.cache.uses.get(&c)?.get(&t)) {
            return Ok(u);
        }
        self.enter(c)?;
        let mut result = Ok(false);
        for &step in self.plan_of(c)? {
            result = self.tick().and_then(|_| self.uses(step, target));
            if !matches!(result, Ok(false)) {
                break;
            }
        }
        self.in_progress.remove(&c);
        let u = result?;
        self.note_plan(c);
        if let Some(t) = short {
            self.cache.uses.entry(c).or_default().insert(t, u);
        }
        Ok(u)
    }

    /// [`SkillFacts::uses`] for a `target` that no plan of the library
    /// names (the caller knows: a copy learned in this training and never
    /// settled, so never a step of another plan). No expansion can reach
    /// it, so the answer is `false` unless the walk `uses` makes would fail:
    /// a cycle or a missing composite (then [`SkillFacts::walk_bound`]
    /// fails too), or more steps than [`WORK_BUDGET`]. The walk ticks once
    /// per plan step it visits, at most the expansion tree's steps; only
    /// when that bound exceeds the budget is the walk made. Without this,
    /// every new copy walked every candidate's expansion once more (the
    /// target is new, so nothing was memoised for it).
    pub fn uses_unnamed(&mut self, r: SkillRef, target: CompositeId) -> Result<bool, FactsError> {
        let c = match r {
            SkillRef::Primitive(_) => return Ok(false),
            SkillRef::Composite(c) => c,
        };
        if c == target {
            return Ok(true);
        }
        match self.walk_bound(c) {
            Ok(steps) if steps <= WORK_BUDGET => Ok(false),
            _ => self.uses(r, target),
        }
    }

    /// The number of plan steps in `c`'s expansion tree (saturating): a
    /// bound on the steps any walk of its expansion visits.
    fn walk_bound(&mut self, c: CompositeId) -> Result<usize, FactsError> {
        if let Some(&n) = self.cache.walk_bound.get(&c) {
            return Ok(n);
        }
        self.enter(c)?;
        let mut n = 0usize;
        let mut result = Ok(());
        let plan = match self.plan_of(c) {
            Ok(plan) => plan,
            Err(e) => {
                self.in_progress.remove(&c);
                return Err(e);
            }
        };
        for &step in plan {
            n = n.saturating_add(1);
            if let SkillRef::Composite(s) = step {
                match self.walk_bound(s) {
                    Ok(k) => n = n.saturating_add(k),
                    Err(e) => {
                        result = Err(e);
                        break;
                    }
                }
            }
        }
        self.in_progress.remove(&c);
        result?;
        self.note_plan(c);
        self.cache.walk_bound.insert(c, n);
        Ok(n)
    }

    /// The condition of `r` started in `s`. A primitive's comes from
    /// `oracle`; a composite's is derived from its plan as the reference
    /// does: start from the last step's condition and walk backwards,
    /// removing what each earlier step achieves and adding its condition
    /// (where both name a variable, the later requirement is kept). Steps
    /// are asked in the state the noise-free replay of the plan reaches.
    pub fn condition(
        &mut self,
        r: SkillRef,
        s: &State,
        oracle: &mut dyn Oracle,
    ) -> Result<Cube, FactsError> {
        self.top();
        let c = match r {
            SkillRef::Primitive(k) => {
                self.primitive_effect(k)?;
                return Ok(oracle.condition(k, s));
            }
            SkillRef::Composite(c) => c,
        };
        if self.pure && self.state_free {
            // One computation and one memo for both forms: the sparse one.
            let n = self.domain.num_vars();
            return Ok(self.sparse_condition(r, s, oracle)?.to_cube(n));
        }
        if self.pure {
            if let Some((cube, cost)) = self
                .cache
                .condition_memo
                .get(&c)
                .and_then(|m| m.get(&*self.condition_key(s)))
            {
                let cube = cube.clone();
                self.work = self.work.saturating_add(*cost);
                if self.work > WORK_BUDGET {
                    return Err(FactsError::TooLarge);
                }
                return Ok(cube);
            }
        }
        let plan = self.plan_of(c)?;
        // States before each step, and each step's effect (as a cube for
        // the backward walk), computed once.
        let mut states = Vec::with_capacity(plan.len());
        let mut effects = Vec::with_capacity(plan.len());
        let mut cur = s.clone();
        for &step in plan {
            states.push(cur.clone());
            let e = self.effect(step)?;
            e.apply(&mut cur);
            effects.push(e.as_cube());
        }
        // What a recomputation would tick (the effects above are memoised).
        let work_before = self.work;
        self.enter(c)?;
        let n = self.domain.num_vars();
        let mut steps = Replayed {
            facts: self,
            plan,
            states: &states,
            effects: &effects,
            oracle,
        };
        let result = compose::condition(&mut steps).map(|c| c.unwrap_or_else(|| Cube::empty(n)));
        self.in_progress.remove(&c);
        if self.pure {
            if let Ok(cube) = &result {
                let cost = self.work.saturating_sub(work_before);
                self.note_plan(c);
                let key = self.condition_key(s).to_vec();
                self.cache
                    .condition_memo
                    .entry(c)
                    .or_default()
                    .insert(key, (cube.clone(), cost));
            }
        }
        result
    }

    /// [`SkillFacts::condition`] as a sparse cube, the form refinement's
    /// graph holds. With state-free conditions a primitive's condition is
    /// the same in every state and a composite's is memoised once, so both
    /// are kept sparse too: otherwise each ask clones a dense cube over
    /// every variable and scans it for its few literals. Same cube, same
    /// work counted, same errors as [`SkillFacts::condition`].
    pub fn sparse_condition(
        &mut self,
        r: SkillRef,
        s: &State,
        oracle: &mut dyn Oracle,
    ) -> Result<Arc<SparseCube>, FactsError> {
        if !(self.state_free && self.pure) {
            // A primitive's: what `condition` would ask (`top`, the
            // primitive's existence, the oracle), in the oracle's sparse
            // form (a learner keeps its candidates sparse too: no dense
            // cube cloned and scanned per graph node).
            if let SkillRef::Primitive(k) = r {
                self.top();
                self.primitive_effect(k)?;
                return Ok(oracle.sparse_condition(k, s));
            }
            if let (SkillRef::Composite(c), true) = (r, self.blind) {
                // `condition`'s derivation (no memo: the oracle is not
                // pure) on sparse cubes, every step asked in `s`: the
                // answers do not depend on the state.
                self.top();
                return self.derive_sparse(c, s, oracle).map(|(cube, _)| cube);
            }
            return Ok(Arc::new(SparseCube::from_cube(
                &self.condition(r, s, oracle)?,
            )));
        }
        self.top();
        match r {
            SkillRef::Primitive(k) => {
                self.primitive_effect(k)?;
                if let Some(c) = self.cache.primitive_conditions.get(&k) {
                    return Ok(Arc::clone(c));
                }
                let c = Arc::new(SparseCube::from_cube(&oracle.condition(k, s)));
                self.cache.primitive_conditions.insert(k, Arc::clone(&c));
                Ok(c)
            }
            SkillRef::Composite(c) => {
                // A memo hit costs the work the computation did, as in
                // `condition`.
                if let Some((cube, cost)) = self.cache.sparse_conditions.get(&c) {
                    let (cube, cost) = (Arc::clone(cube), *cost);
                    self.work = self.work.saturating_add(cost);
                    if self.work > WORK_BUDGET {
                        return Err(FactsError::TooLarge);
                    }
                    return Ok(cube);
                }
                let (cube, cost) = self.derive_sparse(c, s, oracle)?;
                self.note_plan(c);
                self.cache
                    .sparse_conditions
                    .insert(c, (Arc::clone(&cube), cost));
                Ok(cube)
            }
        }
    }

    /// `condition`'s computation of composite `c`'s condition step for
    /// step, on sparse cubes and without the states before each step (the
    /// answers must not depend on them: state-free or state-blind): the
    /// same effects asked in the same order, the same questions, the same
    /// work counted. Also the work it cost, for a memo.
    fn derive_sparse(
        &mut self,
        c: CompositeId,
        s: &State,
        oracle: &mut dyn Oracle,
    ) -> Result<(Arc<SparseCube>, usize), FactsError> {
        let plan = self.plan_of(c)?;
        let mut effects = Vec::with_capacity(plan.len());
        for &step in plan {
            effects.push(match step {
                SkillRef::Primitive(k) => {
                    self.top();
                    self.primitive_effect(k)?;
                    SparseCube::from_words(self.library.primitive_effect_words(k))
                }
                SkillRef::Composite(_) => SparseCube::from_cube(&self.effect(step)?.as_cube()),
            });
        }
        let work_before = self.work;
        self.enter(c)?;
        let mut steps = StateFree {
            facts: self,
            plan,
            s,
            effects: &effects,
            oracle,
        };
        let result = compose::condition(&mut steps)
            .map(Option::unwrap_or_default)
            .map(Arc::new);
        self.in_progress.remove(&c);
        let cost = self.work.saturating_sub(work_before);
        result.map(|cube| (cube, cost))
    }

    /// Whether every primitive `r` expands to has a ready condition.
    /// Memoised per composite: one `SkillFacts` (and its [`FactsCache`])
    /// must only be asked with one, unchanging, condition model.
    pub fn ready(
        &mut self,
        r: SkillRef,
        conditions: &dyn ConditionModel,
    ) -> Result<bool, FactsError> {
        match r {
            // What `flatten` would check of a primitive, without its list.
            SkillRef::Primitive(k) => {
                self.primitive_effect(k)?;
                return Ok(conditions.is_ready(k));
            }
            SkillRef::Composite(c) => {
                if let Some(&b) = self.cache.ready.get(&c) {
                    return Ok(b);
                }
            }
        }
        let b = self.flatten(r)?.into_iter().all(|k| conditions.is_ready(k));
        if let SkillRef::Composite(c) = r {
            self.cache.ready.insert(c, b);
        }
        Ok(b)
    }
}

/// A plan's steps for [`SkillFacts::condition`]: each asked in the state
/// the noise-free replay reaches before it, one work tick per step.
struct Replayed<'f, 'a, 'o> {
    facts: &'f mut SkillFacts<'a>,
    plan: &'a [SkillRef],
    states: &'f [State],
    effects: &'f [Cube],
    oracle: &'f mut (dyn Oracle + 'o),
}

impl PlanSteps for Replayed<'_, '_, '_> {
    type Lits = Cube;
    type Error = FactsError;
    fn len(&self) -> usize {
        self.plan.len()
    }
    fn condition(&mut self, i: usize) -> Result<Cow<'_, Cube>, FactsError> {
        self.facts.tick()?;
        let c = self
            .facts
            .condition(self.plan[i], &self.states[i], self.oracle)?;
        Ok(Cow::Owned(c))
    }
    fn achieves(&mut self, i: usize) -> Result<Cow<'_, Cube>, FactsError> {
        Ok(Cow::Borrowed(&self.effects[i]))
    }
}

/// A plan's steps for [`SkillFacts::sparse_condition`] with a state-free
/// oracle: every step asked in the start state (the answers do not depend
/// on it), one work tick per step.
struct StateFree<'f, 'a, 'o> {
    facts: &'f mut SkillFacts<'a>,
    plan: &'a [SkillRef],
    s: &'f State,
    effects: &'f [SparseCube],
    oracle: &'f mut (dyn Oracle + 'o),
}

impl PlanSteps for StateFree<'_, '_, '_> {
    type Lits = SparseCube;
    type Error = FactsError;
    fn len(&self) -> usize {
        self.plan.len()
    }
    fn condition(&mut self, i: usize) -> Result<Cow<'_, SparseCube>, FactsError> {
        self.facts.tick()?;
        let c = self
            .facts
            .sparse_condition(self.plan[i], self.s, self.oracle)?;
        Ok(Cow::Owned(Arc::unwrap_or_clone(c)))
    }
    fn achieves(&mut self, i: usize) -> Result<Cow<'_, SparseCube>, FactsError> {
        Ok(Cow::Borrowed(&self.effects[i]))
    }
}
