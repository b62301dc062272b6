//! Skill refinement (the paper's Algorithm 2).
//!
//! What it is for: rewriting a learned skill's plan to reuse other learned
//! skills. The skill's shortest trajectory is replayed (noise-free) from its
//! start state into a DAG with one node per step and an edge from an earlier
//! node to a later one when the earlier effect satisfies part of the later
//! condition. Groups of nodes whose effects a refined learned skill covers,
//! and whose outside conditions it accepts, are replaced by one node for
//! that skill; the refined plan is the ancestors of the node(s) carrying
//! the skill's desired effect (an index copy's key, as the reference
//! refines each index entry towards its own unit effect), in topological
//! order.
//!
//! What it must never do: make a plan longer (in flattened primitive
//! steps), build a cyclic graph (edges are added from earlier to later
//! nodes only, and a replacement that would close a cycle is refused
//! before the graph changes), loop without bound, or panic on a trajectory whose desired effect
//! is missing from the graph (that is [`RefineOutcome::Unchanged`]).
//!
//! The reference crashes or recurses forever on the last two; where it is
//! silent or specific to its all-false start state, the choices are written
//! beside the code (search for "reference:").

use crate::ir::hash::{FastMap, FastSet};
use crate::ir::{Cube, Domain, Effect, EffectWords, SkillId, SkillKind, SparseCube, State, VarId};
use crate::library::{CompositeId, ConditionModel, Origin, SkillLibrary, SkillRef};
use crate::sim::Rng64;
use petgraph::algo::is_cyclic_directed;
use petgraph::stable_graph::{NodeIndex, StableDiGraph};
use petgraph::visit::{EdgeRef, NodeIndexable};
use petgraph::Direction;
use std::cmp::Reverse;
use std::collections::hash_map::Entry;
use std::collections::{BTreeSet, BinaryHeap, VecDeque};
use std::sync::Arc;

/// What refining one skill did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum RefineOutcome {
    /// Some step's condition is not ready yet: nothing was tried.
    NotReady,
    /// No refined plan was kept: the skill plans with its shortest
    /// trajectory (the refinement would be longer, the desired effect is
    /// missing from the graph, or the skill is not a learned one).
    Unchanged,
    /// A refined plan (no longer than the trajectory, possibly equal to
    /// it) was kept; the skill may now be reused by other refinements.
    Refined,
    /// The skill refined to a single skill and was removed from the index.
    Removed,
}

impl RefineOutcome {
    /// Its place in a table of counts (`Training::refine_counts`): the
    /// order of the variants.
    pub fn slot(self) -> usize {
        match self {
            RefineOutcome::NotReady => 0,
            RefineOutcome::Unchanged => 1,
            RefineOutcome::Refined => 2,
            RefineOutcome::Removed => 3,
        }
    }
}

/// Upper bound on the skill expansions one top-level fact computation may
/// do (the count restarts with each), so a
/// hand-written library whose plans nest exponentially (`a = b, b`,
/// `b = c, c`, …) is refused instead of hanging.
const WORK_BUDGET: usize = 1_000_000;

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
    /// Set when the condition oracle is pure (see
    /// [`ConditionModel::pure_conditions`]): composite conditions are then
    /// memoised by (skill, start state's words: hashing them is far cheaper
    /// than hashing the bit vector), with the work they cost so the
    /// budget counts as if they had been recomputed. Only looked up, never
    /// iterated, so a hash map cannot affect results.
    pure: bool,
    /// Set when, besides pure, the oracle gives each primitive the same
    /// cube in every state ([`ConditionModel::state_free_conditions`]).
    /// A composite's condition is then the same from every start state,
    /// and so is the work computing it costs (the same steps are walked
    /// and asked), so it is memoised once per composite instead of once
    /// per (composite, start state): refinement asks each candidate's
    /// condition from every new trajectory's start state.
    state_free: bool,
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
    /// Composite → whether all its primitives are ready, for the one
    /// condition model these facts are asked with.
    ready: FastMap<CompositeId, bool>,
    condition_memo: FastMap<CompositeId, FastMap<Vec<u64>, (Cube, usize)>>,
    /// With state-free conditions, in place of `condition_memo`: each
    /// primitive's condition, and each composite's with the work it cost,
    /// as the sparse cube refinement's graph holds
    /// ([`SkillFacts::sparse_condition`]).
    primitive_conditions: FastMap<SkillId, SparseCube>,
    sparse_conditions: FastMap<CompositeId, (SparseCube, usize)>,
    /// Composite → the composites whose facts were computed from a plan
    /// naming it (possibly stale, which only forgets more than needed).
    users: FastMap<CompositeId, Vec<CompositeId>>,
    /// Composites registered in `users` under their current plan.
    registered: FastSet<CompositeId>,
    /// Forget every fact on any plan change instead of the affected ones.
    clear_all: bool,
    /// [`ConditionModel::state_free_conditions`] of the one model these
    /// facts are asked with, once: it looks at every primitive.
    state_free: Option<bool>,
    graphs: GraphStore,
    /// The index keys whose lists the last refinement read (in no order):
    /// what a memo across episodes depends on (`learn::memo`).
    read_keys: Vec<(VarId, bool)>,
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
    /// Forget every fact that depends on plans. The built trajectory
    /// graphs stay: they depend on primitives only.
    pub fn clear(&mut self) {
        let graphs = std::mem::take(&mut self.graphs);
        let read_keys = std::mem::take(&mut self.read_keys);
        *self = FactsCache {
            graphs,
            read_keys,
            clear_all: self.clear_all,
            state_free: self.state_free,
            ..FactsCache::default()
        };
    }

    /// The index keys whose lists the last refinement through this cache
    /// read, in no order.
    pub fn read_keys(&self) -> &[(VarId, bool)] {
        &self.read_keys
    }

    /// Whether `conditions` (the one model this cache serves) is
    /// state-free, asked once.
    fn state_free(&mut self, conditions: &dyn ConditionModel) -> bool {
        *self
            .state_free
            .get_or_insert_with(|| conditions.state_free_conditions())
    }

    /// A cache that forgets everything on any plan change (the behaviour
    /// before precise invalidation), for comparisons.
    pub fn clear_on_change() -> FactsCache {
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
            self.registered.remove(&x);
            if let Some(list) = self.users.remove(&x) {
                todo.extend(list);
            }
        }
    }
}

/// How many built trajectory graphs a [`GraphStore`] keeps: the copies of
/// one learned skill are refined within one pass, interleaved with the
/// few other live refinements of that pass, so a handful suffices and
/// memory stays bounded.
const GRAPH_STORE_SIZE: usize = 8;

/// Trajectory graphs already built in this pass, by trajectory (steps and
/// start state's words). A learned skill is stored as one copy per index
/// key, each with the same trajectory, and refinement builds the same
/// graph for each: with a pure condition oracle and primitive steps only
/// (whose facts never change), the graph depends on the trajectory alone,
/// so it is built once and each copy takes (the part it needs of) it.
/// Looked up by comparing the trajectory with each stored one (there are
/// at most [`GRAPH_STORE_SIZE`]): no key is copied or hashed per lookup.
/// Eviction is first in, first out by insertion order.
#[derive(Default)]
struct GraphStore {
    graphs: VecDeque<(Vec<SkillRef>, State, SharedGraph)>,
}

impl GraphStore {
    fn position(&self, steps: &[SkillRef], start: &State) -> Option<usize> {
        self.graphs
            .iter()
            .position(|(k, s, _)| k.as_slice() == steps && s == start)
    }

    /// Store a graph, forgetting the oldest when full; its place.
    fn insert(&mut self, steps: &[SkillRef], start: &State, graph: SharedGraph) -> usize {
        if self.graphs.len() >= GRAPH_STORE_SIZE {
            self.graphs.pop_front();
        }
        self.graphs
            .push_back((steps.to_vec(), start.clone(), graph));
        self.graphs.len() - 1
    }
}

/// A built trajectory graph with, per literal (slot `2 * var + value`),
/// its last carrier in topological order: what [`TrajectoryGraph::plan_for`]
/// looks up, computed once for every copy that prunes the graph.
struct SharedGraph {
    graph: TrajectoryGraph,
    last_carrier: FastMap<usize, NodeIndex>,
}

impl SharedGraph {
    fn new(graph: TrajectoryGraph) -> SharedGraph {
        // Only looked up, never iterated.
        let mut last_carrier = FastMap::default();
        for n in graph.topological() {
            for (v, val) in graph.graph[n].effect.literals() {
                last_carrier.insert(2 * v + usize::from(val), n);
            }
        }
        SharedGraph {
            graph,
            last_carrier,
        }
    }

    /// [`TrajectoryGraph::pruned`], from the precomputed carriers.
    fn pruned(&self, desired: &Cube) -> Option<TrajectoryGraph> {
        let mut keep = vec![false; self.graph.graph.node_bound()];
        for (v, val) in desired.literals() {
            let carrier = *self.last_carrier.get(&(2 * v + usize::from(val)))?;
            self.graph.mark_ancestors(carrier, &mut keep);
        }
        let kept: Vec<NodeIndex> = self
            .graph
            .graph
            .node_indices()
            .filter(|n| keep[n.index()])
            .collect();
        Some(self.graph.subgraph(&kept))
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

    /// Declare the condition oracle pure, so composite conditions may be
    /// memoised (the library must not change while these facts live).
    pub fn with_pure_oracle(mut self, pure: bool) -> SkillFacts<'a> {
        self.pure = pure;
        self
    }

    /// Declare the pure oracle also state-free (see the field).
    pub fn with_state_free_oracle(mut self, state_free: bool) -> SkillFacts<'a> {
        self.state_free = self.pure && state_free;
        self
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

    fn primitive_effect(&self, k: SkillId) -> Result<&'a Effect, FactsError> {
        match self.domain.skills.get(k).map(|s| &s.kind) {
            Some(SkillKind::Primitive(p)) => Ok(&p.effect),
            _ => Err(FactsError::Dangling),
        }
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
        oracle: &mut dyn FnMut(SkillId, &State) -> Cube,
    ) -> Result<Cube, FactsError> {
        self.top();
        let c = match r {
            SkillRef::Primitive(k) => {
                self.primitive_effect(k)?;
                return Ok(oracle(k, s));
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
        let result = (|| {
            let mut cond = Cube::empty(self.domain.num_vars());
            for (i, &step) in plan.iter().enumerate().rev() {
                self.tick()?;
                let step_cond = self.condition(step, &states[i], oracle)?;
                if i + 1 == plan.len() {
                    cond = step_cond;
                } else {
                    cond.remove_matching(&effects[i]);
                    cond.union_assign(&step_cond);
                }
            }
            Ok(cond)
        })();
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
        oracle: &mut dyn FnMut(SkillId, &State) -> Cube,
    ) -> Result<SparseCube, FactsError> {
        if !(self.state_free && self.pure) {
            return Ok(SparseCube::from_cube(&self.condition(r, s, oracle)?));
        }
        self.top();
        match r {
            SkillRef::Primitive(k) => {
                self.primitive_effect(k)?;
                if let Some(c) = self.cache.primitive_conditions.get(&k) {
                    return Ok(c.clone());
                }
                let c = SparseCube::from_cube(&oracle(k, s));
                self.cache.primitive_conditions.insert(k, c.clone());
                Ok(c)
            }
            SkillRef::Composite(c) => {
                // A memo hit costs the work the computation did, as in
                // `condition`.
                if let Some((cube, cost)) = self.cache.sparse_conditions.get(&c) {
                    let (cube, cost) = (cube.clone(), *cost);
                    self.work = self.work.saturating_add(cost);
                    if self.work > WORK_BUDGET {
                        return Err(FactsError::TooLarge);
                    }
                    return Ok(cube);
                }
                // `condition`'s computation step for step, on sparse cubes
                // and without the states before each step (the answers do
                // not depend on them): the same effects asked in the same
                // order, the same work counted.
                let plan = self.plan_of(c)?;
                let mut effects = Vec::with_capacity(plan.len());
                for &step in plan {
                    effects.push(match step {
                        SkillRef::Primitive(k) => {
                            self.top();
                            self.primitive_effect(k)?;
                            SparseCube::from_words(self.library.primitive_effect_words(k))
                        }
                        SkillRef::Composite(_) => {
                            SparseCube::from_cube(&self.effect(step)?.as_cube())
                        }
                    });
                }
                let work_before = self.work;
                self.enter(c)?;
                let result = (|| {
                    let mut cond = SparseCube::default();
                    let mut scratch = Vec::new();
                    for (i, &step) in plan.iter().enumerate().rev() {
                        self.tick()?;
                        let step_cond = self.sparse_condition(step, s, oracle)?;
                        if i + 1 == plan.len() {
                            cond = step_cond;
                        } else {
                            cond.remove_matching(&effects[i]);
                            cond.union_assign_using(&step_cond, &mut scratch);
                        }
                    }
                    Ok(cond)
                })();
                self.in_progress.remove(&c);
                if let Ok(cube) = &result {
                    let cost = self.work.saturating_sub(work_before);
                    self.note_plan(c);
                    self.cache.sparse_conditions.insert(c, (cube.clone(), cost));
                }
                result
            }
        }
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

/// One node of a [`TrajectoryGraph`]: a step of the trajectory, or a
/// learned skill that replaced a group of steps.
#[derive(Debug, Clone, PartialEq)]
pub struct StepNode {
    pub skill: SkillRef,
    /// What the step achieves, as the target values of the variables it
    /// writes. Sparse, as every cube of the graph: a node names a few
    /// variables of a domain that may have thousands.
    ///
    /// Shared: a node's cubes never change (a replacement makes a new
    /// node), and every copy refined from one trajectory starts from a
    /// sub-graph of its graph, so copying a node copies two pointers.
    pub effect: Arc<SparseCube>,
    /// The step's condition, as the condition model gave it.
    pub condition: Arc<SparseCube>,
    /// Index of the first trajectory step it stands for: the tie-break of
    /// the topological order, so plans keep the trajectory's order.
    pub position: usize,
    /// Built from a trajectory step (not by a replacement). Only these are
    /// tried as replacement seeds, and every replacement removes its seed,
    /// which bounds the number of replacements by the trajectory length.
    pub original: bool,
}

/// A trajectory step's effect while [`TrajectoryGraph::build`] replays it:
/// a primitive's as words (most steps; a dense pass would read every word
/// of the state), a composite's composed.
enum Step<'a> {
    Primitive(&'a EffectWords),
    Composite(Effect),
}

/// The trajectory DAG of Algorithm 2.
#[derive(Debug, Clone)]
pub struct TrajectoryGraph {
    pub graph: StableDiGraph<StepNode, ()>,
    /// The state the trajectory started from.
    pub start: State,
}

impl TrajectoryGraph {
    /// Replay `steps` noise-free from `start`. A step whose effect already
    /// holds changes nothing and gets no node (reference: only steps whose
    /// effect shows in the observed change are added).
    pub fn build(
        steps: &[SkillRef],
        start: &State,
        facts: &mut SkillFacts<'_>,
        oracle: &mut dyn FnMut(SkillId, &State) -> Cube,
    ) -> Result<TrajectoryGraph, FactsError> {
        let mut graph: StableDiGraph<StepNode, ()> = StableDiGraph::new();
        let mut s = start.clone();
        // The nodes so far whose effect has each literal (slot
        // `2 * var + value`), in node order: the earlier nodes satisfying
        // part of a condition are found from the condition's few literals
        // instead of by testing every pair of nodes.
        let mut carriers: FastMap<usize, Vec<NodeIndex>> = FastMap::default();
        for (position, &step) in steps.iter().enumerate() {
            // A primitive's effect is borrowed, and its stated effect read
            // from its nonzero words: most steps are primitives, and a
            // dense copy of either is a cube over every variable.
            let effect = match step {
                SkillRef::Primitive(k) => {
                    facts.primitive_effect(k)?;
                    Step::Primitive(facts.library.primitive_effect_change(k))
                }
                SkillRef::Composite(_) => Step::Composite(facts.effect(step)?),
            };
            let holds = match &effect {
                Step::Primitive(w) => w.holds_in(&s),
                Step::Composite(e) => e.holds_in(&s),
            };
            if holds {
                continue;
            }
            let condition = facts.sparse_condition(step, &s, oracle)?;
            let effect_cube = match step {
                SkillRef::Primitive(k) => {
                    SparseCube::from_words(facts.library.primitive_effect_words(k))
                }
                SkillRef::Composite(_) => SparseCube::from_cube(&facts.stated_effect(step)?),
            };
            // Ascending node index, each once: the order (and set) a scan of
            // `graph.node_indices()` with `shares_literal` gives. Looked up,
            // never iterated, so the hash map cannot change the result.
            let mut earlier: Vec<NodeIndex> = condition
                .literals()
                .filter_map(|(v, val)| carriers.get(&(2 * v + usize::from(val))))
                .flatten()
                .copied()
                .collect();
            earlier.sort_unstable();
            earlier.dedup();
            debug_assert!(earlier
                .iter()
                .all(|&m| graph[m].effect.shares_literal(&condition)));
            let n = graph.add_node(StepNode {
                skill: step,
                effect: Arc::new(effect_cube),
                condition: Arc::new(condition),
                position,
                original: true,
            });
            // Edges only from nodes added before: acyclic by construction.
            for m in earlier {
                graph.add_edge(m, n, ());
            }
            for (v, val) in graph[n].effect.literals() {
                carriers
                    .entry(2 * v + usize::from(val))
                    .or_default()
                    .push(n);
            }
            match &effect {
                Step::Primitive(w) => w.apply(&mut s),
                Step::Composite(e) => e.apply(&mut s),
            }
        }
        Ok(TrajectoryGraph {
            graph,
            start: start.clone(),
        })
    }

    /// Every node in topological order; among nodes ready at the same time,
    /// the one with the smaller position (trajectory order) first.
    pub fn topological(&self) -> Vec<NodeIndex> {
        self.order(self.is_monotone())
    }

    /// Whether every edge goes to a larger position: always after `build`,
    /// in every sub-graph of such a graph, and after most replacements.
    pub fn is_monotone(&self) -> bool {
        let g = &self.graph;
        g.edge_indices().all(|e| {
            g.edge_endpoints(e)
                .is_some_and(|(a, b)| g[a].position < g[b].position)
        })
    }

    /// Whether node `n`'s own edges go to larger positions: a graph stays
    /// monotone through a replacement when its new node's do.
    fn is_monotone_at(&self, n: NodeIndex) -> bool {
        let g = &self.graph;
        let p = g[n].position;
        g.neighbors_directed(n, Direction::Incoming)
            .all(|a| g[a].position < p)
            && g.neighbors_directed(n, Direction::Outgoing)
                .all(|b| p < g[b].position)
    }

    /// [`TrajectoryGraph::topological`], told whether the graph is
    /// monotone ([`TrajectoryGraph::is_monotone`]): refinement keeps track
    /// instead of testing every edge every round.
    fn order(&self, monotone: bool) -> Vec<NodeIndex> {
        let g = &self.graph;
        // Positions are unique among the nodes (a replacement takes the
        // smallest position of the nodes it removes). When every edge goes
        // to a larger position, the smallest remaining position is always
        // ready, so the order is simply by position: sorted instead of
        // going through the heap.
        if monotone {
            let mut by_position: Vec<(usize, NodeIndex)> =
                g.node_indices().map(|n| (g[n].position, n)).collect();
            by_position.sort_unstable();
            if by_position.windows(2).all(|w| w[0].0 < w[1].0) {
                return by_position.into_iter().map(|(_, n)| n).collect();
            }
        }
        // Dense by node index: this runs every round of every refinement.
        let mut indegree = vec![0usize; g.node_bound()];
        for e in g.edge_indices() {
            if let Some((_, b)) = g.edge_endpoints(e) {
                indegree[b.index()] += 1;
            }
        }
        // A min-heap of (position, node): the keys are unique, so it pops
        // in the same order a sorted set would, without its allocations.
        let mut ready: BinaryHeap<Reverse<(usize, NodeIndex)>> = g
            .node_indices()
            .filter(|n| indegree[n.index()] == 0)
            .map(|n| Reverse((g[n].position, n)))
            .collect();
        let mut order = Vec::with_capacity(g.node_count());
        while let Some(Reverse((_, n))) = ready.pop() {
            order.push(n);
            for c in g.neighbors_directed(n, Direction::Outgoing) {
                let d = &mut indegree[c.index()];
                *d = d.saturating_sub(1);
                if *d == 0 {
                    ready.push(Reverse((g[c].position, c)));
                }
            }
        }
        order
    }

    /// The sub-graph condition of `n` (reference: `get_parent_conditions`):
    /// its own condition plus, for each parent, the parent's sub-graph
    /// condition, minus what the parent achieves. Memoised in `memo`
    /// (valid until the graph changes) instead of re-walking every path:
    /// only `n`'s ancestors without a memoised condition are visited.
    fn sub_condition<'a>(
        &'a self,
        n: NodeIndex,
        memo: &'a mut NodeMemo<SparseCube>,
        walk: &mut Walk,
    ) -> &'a SparseCube {
        if !memo.contains(n) {
            // Ancestors in an order where parents come first: a post-order
            // walk (the graph is acyclic).
            let Walk {
                seen,
                post,
                stack,
                scratch,
            } = walk;
            post.clear();
            stack.clear();
            // Dense by node index, as in `topological`; every node marked
            // ends in `post`, which unmarks it below.
            if seen.len() < self.graph.node_bound() {
                seen.resize(self.graph.node_bound(), false);
            }
            stack.push((n, false));
            while let Some((m, done)) = stack.pop() {
                if done {
                    post.push(m);
                    continue;
                }
                if memo.contains(m) || std::mem::replace(&mut seen[m.index()], true) {
                    continue;
                }
                stack.push((m, true));
                for p in self.graph.neighbors_directed(m, Direction::Incoming) {
                    stack.push((p, false));
                }
            }
            for &m in post.iter() {
                seen[m.index()] = false;
                let c = self.own_sub_condition(m, memo, scratch);
                memo.insert(m, c);
            }
        }
        memo.get(n).unwrap_or(&*self.graph[n].condition)
    }

    /// One node's sub-graph condition from its parents' (in `memo`).
    fn own_sub_condition(
        &self,
        n: NodeIndex,
        memo: &NodeMemo<SparseCube>,
        scratch: &mut Vec<(VarId, bool)>,
    ) -> SparseCube {
        let mut cond = SparseCube::clone(&self.graph[n].condition);
        let mut parents: Vec<NodeIndex> = self
            .graph
            .neighbors_directed(n, Direction::Incoming)
            .collect();
        parents.sort_by_key(|&p| (self.graph[p].position, p));
        parents.dedup();
        for p in parents {
            if let Some(pc) = memo.get(p) {
                cond.union_assign_using(pc, scratch);
            }
            cond.remove_matching(&self.graph[p].effect);
        }
        cond
    }

    /// The last node (in topological order) whose effect sets `v` to `val`.
    fn last_carrier(&self, order: &[NodeIndex], v: VarId, val: bool) -> Option<NodeIndex> {
        order
            .iter()
            .rev()
            .copied()
            .find(|&n| self.graph[n].effect.value_of(v) == Some(val))
    }

    /// The plan achieving `desired`: the ancestors (inclusive) of the last
    /// node carrying each of its literals, in topological order. `None`
    /// when some literal is carried by no node (the reference raises).
    pub fn plan_for(&self, desired: &Cube) -> Option<Vec<NodeIndex>> {
        let order = self.topological();
        let mut keep = vec![false; self.graph.node_bound()];
        for (v, val) in desired.literals() {
            let carrier = self.last_carrier(&order, v, val)?;
            self.mark_ancestors(carrier, &mut keep);
        }
        Some(order.into_iter().filter(|n| keep[n.index()]).collect())
    }

    /// Mark `n` and all of its ancestors in `seen` (dense by node index).
    fn mark_ancestors(&self, n: NodeIndex, seen: &mut [bool]) {
        let mut todo = vec![n];
        while let Some(m) = todo.pop() {
            if !std::mem::replace(&mut seen[m.index()], true) {
                todo.extend(self.graph.neighbors_directed(m, Direction::Incoming));
            }
        }
    }

    /// Keep only the nodes the desired effect needs ([`Self::plan_for`]);
    /// `false` (graph untouched) when a desired literal has no carrier.
    pub fn prune_to(&mut self, desired: &Cube) -> bool {
        let Some(keep) = self.plan_for(desired) else {
            return false;
        };
        let keep: BTreeSet<NodeIndex> = keep.into_iter().collect();
        let drop: Vec<NodeIndex> = self
            .graph
            .node_indices()
            .filter(|n| !keep.contains(n))
            .collect();
        for n in drop {
            self.graph.remove_node(n);
        }
        true
    }

    /// The graph [`Self::prune_to`] would leave, built from the kept nodes
    /// only (in the same relative node order, with the same edges) instead
    /// of copying every node and removing most; `None` when a desired
    /// literal has no carrier (`prune_to` leaves the graph whole then).
    /// Node indices differ from `prune_to`'s, but nothing reads them
    /// beyond identity: orders go by position, which is unique.
    pub fn pruned(&self, desired: &Cube) -> Option<TrajectoryGraph> {
        let mut keep = self.plan_for(desired)?;
        keep.sort_unstable();
        Some(self.subgraph(&keep))
    }

    /// The nodes `keep` (ascending: their relative node order) and the
    /// edges among them (in edge order).
    fn subgraph(&self, keep: &[NodeIndex]) -> TrajectoryGraph {
        let mut graph: StableDiGraph<StepNode, ()> = StableDiGraph::with_capacity(keep.len(), 0);
        // Dense by node index. The edges among kept nodes are found from
        // the kept nodes' own incoming edges (not by scanning every edge of
        // the whole trajectory's graph, which most copies keep a few nodes
        // of), then added in edge order.
        let mut new_of: Vec<Option<NodeIndex>> = vec![None; self.graph.node_bound()];
        for &n in keep {
            new_of[n.index()] = Some(graph.add_node(self.graph[n].clone()));
        }
        let mut edges: Vec<(usize, NodeIndex, NodeIndex)> = Vec::new();
        for &b in keep {
            for e in self.graph.edges_directed(b, Direction::Incoming) {
                if let (Some(x), Some(y)) = (new_of[e.source().index()], new_of[b.index()]) {
                    edges.push((e.id().index(), x, y));
                }
            }
        }
        edges.sort_unstable_by_key(|&(i, _, _)| i);
        for (_, x, y) in edges {
            graph.add_edge(x, y, ());
        }
        TrajectoryGraph {
            graph,
            start: self.start.clone(),
        }
    }

    /// Replace `covered` by one node for `skill`; `None` if that would make
    /// the graph cyclic. Parents of covered nodes stay parents of the new
    /// node when their effect satisfies part of its condition; children of
    /// covered nodes become its children.
    pub fn replace(
        &self,
        covered: &BTreeSet<NodeIndex>,
        skill: SkillRef,
        effect: Cube,
        condition: Cube,
    ) -> Option<TrajectoryGraph> {
        let mut next = self.clone();
        next.replace_in_place(covered, skill, effect, condition)
            .then_some(next)
    }

    /// [`TrajectoryGraph::replace`] without a copy: `false`, and the graph
    /// untouched, when the replacement would close a cycle. The graph was
    /// acyclic, so a cycle can only run from a child of the new node back
    /// to one of its parents through nodes that stay: that is checked
    /// before anything changes (and `debug_assert`ed with petgraph after).
    pub fn replace_in_place(
        &mut self,
        covered: &BTreeSet<NodeIndex>,
        skill: SkillRef,
        effect: Cube,
        condition: Cube,
    ) -> bool {
        let covered: Vec<NodeIndex> = covered.iter().copied().collect();
        let monotone = self.is_monotone();
        self.replace_at(
            &covered,
            skill,
            Arc::new(SparseCube::from_cube(&effect)),
            Arc::new(SparseCube::from_cube(&condition)),
            monotone,
        )
        .is_some()
    }

    /// `n` and every node reachable from it (in no particular order).
    pub fn descendants(&self, n: NodeIndex) -> Vec<NodeIndex> {
        // Dense by node index: this runs after every replacement.
        let mut seen = vec![false; self.graph.node_bound()];
        let mut out = Vec::new();
        let mut todo = vec![n];
        while let Some(m) = todo.pop() {
            if !std::mem::replace(&mut seen[m.index()], true) {
                out.push(m);
                todo.extend(self.graph.neighbors_directed(m, Direction::Outgoing));
            }
        }
        out
    }

    /// [`TrajectoryGraph::replace_in_place`], returning the new node.
    /// `covered` is ascending (the order a `BTreeSet` iterates in);
    /// `monotone` says whether the graph is ([`Self::is_monotone`]).
    fn replace_at(
        &mut self,
        covered: &[NodeIndex],
        skill: SkillRef,
        effect: Arc<SparseCube>,
        condition: Arc<SparseCube>,
        monotone: bool,
    ) -> Option<NodeIndex> {
        let position = covered
            .iter()
            .filter_map(|&n| self.graph.node_weight(n).map(|w| w.position))
            .min()?;
        // Sorted and deduplicated below: edges are added in ascending node
        // order, as a set would give them.
        let mut parents: Vec<NodeIndex> = Vec::new();
        let mut children: Vec<NodeIndex> = Vec::new();
        for &n in covered {
            for p in self.graph.neighbors_directed(n, Direction::Incoming) {
                if covered.binary_search(&p).is_err()
                    && self.graph[p].effect.shares_literal(&condition)
                {
                    parents.push(p);
                }
            }
            for c in self.graph.neighbors_directed(n, Direction::Outgoing) {
                if covered.binary_search(&c).is_err() {
                    children.push(c);
                }
            }
        }
        parents.sort_unstable();
        parents.dedup();
        children.sort_unstable();
        children.dedup();
        // Does some child reach some parent without passing covered nodes?
        // (Dense by node index, as in `topological`.) In a monotone graph
        // positions grow along every path, so a node past the last
        // parent's position reaches no parent and is not walked from.
        let reach = match (monotone, parents.is_empty()) {
            // No parent: nothing to close a cycle through.
            (_, true) => None,
            (true, false) => parents.iter().map(|&p| self.graph[p].position).max(),
            (false, false) => Some(usize::MAX),
        };
        if let Some(last) = reach {
            let mut seen = vec![false; self.graph.node_bound()];
            let mut todo: Vec<NodeIndex> = children
                .iter()
                .copied()
                .filter(|&c| self.graph[c].position <= last)
                .collect();
            while let Some(m) = todo.pop() {
                if parents.binary_search(&m).is_ok() {
                    return None;
                }
                if !std::mem::replace(&mut seen[m.index()], true) {
                    todo.extend(
                        self.graph
                            .neighbors_directed(m, Direction::Outgoing)
                            .filter(|x| {
                                covered.binary_search(x).is_err() && self.graph[*x].position <= last
                            }),
                    );
                }
            }
        }
        for &n in covered {
            self.graph.remove_node(n);
        }
        let new = self.graph.add_node(StepNode {
            skill,
            effect,
            condition,
            position,
            original: false,
        });
        for p in parents {
            self.graph.add_edge(p, new, ());
        }
        for c in children {
            self.graph.add_edge(new, c, ());
        }
        debug_assert!(!is_cyclic_directed(&self.graph));
        Some(new)
    }
}

/// Buffers for [`TrajectoryGraph::sub_condition`]'s walks, kept for a
/// whole refinement (it walks once per seed whose condition is not known).
#[derive(Default)]
struct Walk {
    seen: Vec<bool>,
    post: Vec<NodeIndex>,
    stack: Vec<(NodeIndex, bool)>,
    scratch: Vec<(VarId, bool)>,
}

/// A table by node index, for the per-node memos of one refinement: a
/// graph's indices are small and dense (a stable graph reuses the slots
/// of removed nodes), so a vector beats a map; a removed node's entry
/// must be removed with it.
struct NodeMemo<T> {
    slots: Vec<Option<T>>,
}

impl<T> Default for NodeMemo<T> {
    fn default() -> Self {
        NodeMemo { slots: Vec::new() }
    }
}

impl<T> NodeMemo<T> {
    fn contains(&self, n: NodeIndex) -> bool {
        self.get(n).is_some()
    }

    fn get(&self, n: NodeIndex) -> Option<&T> {
        self.slots.get(n.index()).and_then(Option::as_ref)
    }

    fn insert(&mut self, n: NodeIndex, value: T) {
        if self.slots.len() <= n.index() {
            self.slots.resize_with(n.index() + 1, || None);
        }
        self.slots[n.index()] = Some(value);
    }

    fn remove(&mut self, n: NodeIndex) {
        if let Some(slot) = self.slots.get_mut(n.index()) {
            *slot = None;
        }
    }
}

#[derive(Clone, Copy)]
struct Candidate {
    id: CompositeId,
    len: usize,
}

/// A composite's stated effect ([`SkillFacts::stated_effect`]) by
/// reference, without copying the cube.
fn stated_composite_effect(library: &SkillLibrary, c: CompositeId) -> Result<&Cube, FactsError> {
    library
        .composites
        .get(c)
        .map(|k| &k.effect)
        .ok_or(FactsError::Dangling)
}

/// Refine composite `id` of `library` against the other learned skills.
pub fn refine(
    library: &mut SkillLibrary,
    id: CompositeId,
    domain: &Domain,
    conditions: &dyn ConditionModel,
    rng: &mut Rng64,
) -> RefineOutcome {
    refine_cached(
        library,
        id,
        domain,
        conditions,
        rng,
        &mut FactsCache::default(),
    )
}

/// [`refine`] reusing (and extending) `cache`, which must describe
/// `library`'s current plans; what `id`'s plan change affects is forgotten here
/// ([`FactsCache::plan_changed`]), so it stays valid for the next call. Same
/// result as [`refine`].
pub fn refine_cached(
    library: &mut SkillLibrary,
    id: CompositeId,
    domain: &Domain,
    conditions: &dyn ConditionModel,
    rng: &mut Rng64,
    cache: &mut FactsCache,
) -> RefineOutcome {
    refine_detailed(library, id, domain, conditions, rng, cache).0
}

/// [`refine_cached`], also saying whether the outcome came from a
/// [`FactsError`] (reported as [`RefineOutcome::Unchanged`]). Such an
/// outcome may depend on how much the cache already knew (the work budget
/// counts only what is recomputed), so a memo across episodes must not
/// keep it.
pub fn refine_detailed(
    library: &mut SkillLibrary,
    id: CompositeId,
    domain: &Domain,
    conditions: &dyn ConditionModel,
    rng: &mut Rng64,
    cache: &mut FactsCache,
) -> (RefineOutcome, bool) {
    let before: Option<Vec<SkillRef>> = library.composites.get(id).map(|c| c.plan().to_vec());
    let outcome = refine_uncleared(library, id, domain, conditions, rng, cache);
    let after = library.composites.get(id).map(|c| c.plan());
    if before.as_deref() != after {
        cache.plan_changed(id);
    }
    outcome
}

fn refine_uncleared(
    library: &mut SkillLibrary,
    id: CompositeId,
    domain: &Domain,
    conditions: &dyn ConditionModel,
    rng: &mut Rng64,
    cache: &mut FactsCache,
) -> (RefineOutcome, bool) {
    let outcome = match refined_plan(library, id, domain, conditions, rng, cache) {
        Ok(Decision::NotReady) => RefineOutcome::NotReady,
        Ok(Decision::Keep) => RefineOutcome::Unchanged,
        Err(_) => return (RefineOutcome::Unchanged, true),
        Ok(Decision::Drop) => {
            if let Some(c) = library.composites.get_mut(id) {
                c.refined = None;
            }
            RefineOutcome::Unchanged
        }
        Ok(Decision::Useless) => {
            remove_from_index(library, id);
            if let Some(c) = library.composites.get_mut(id) {
                c.refined = None;
            }
            RefineOutcome::Removed
        }
        Ok(Decision::Refine { plan, effect }) => {
            if let Some(c) = library.composites.get_mut(id) {
                c.refined = Some(plan);
                c.effect = effect;
            }
            RefineOutcome::Refined
        }
    };
    (outcome, false)
}

enum Decision {
    NotReady,
    /// Leave the skill exactly as it was.
    Keep,
    /// The refinement is longer: plan with the trajectory again (the
    /// reference resets its refined plan before trying).
    Drop,
    /// One skill: useless, leaves the index (and, as in the reference,
    /// its refined plan is reset).
    Useless,
    Refine {
        plan: Vec<SkillRef>,
        effect: Cube,
    },
}

/// Take `id` out of every index entry (the entries themselves stay, as
/// the reference's keys do).
fn remove_from_index(library: &mut SkillLibrary, id: CompositeId) {
    let me = SkillRef::Composite(id);
    // A copy is only ever added under its own key
    // (`SkillLibrary::add_composite_under`), so only that list can hold
    // it: scanning every list made each removal cost the whole index.
    match library.composites.get(id).and_then(|c| c.key) {
        Some(k) => {
            if let Some(list) = library.index.get_mut(&k) {
                list.retain(|&r| r != me);
            }
            debug_assert!(library.index.values().all(|l| !l.contains(&me)));
        }
        None => {
            for list in library.index.values_mut() {
                list.retain(|&r| r != me);
            }
        }
    }
}

/// The composites under index entry `key` that may replace groups of
/// nodes when refining `id`: other than `id`, settled (refined, or
/// hand-written), never expanding to `id`.
fn indexed_under(
    library: &SkillLibrary,
    key: (VarId, bool),
    id: CompositeId,
    facts: &mut SkillFacts<'_>,
) -> Result<Vec<CompositeId>, FactsError> {
    let mut out = Vec::new();
    for &r in library.skills_under(key) {
        if let SkillRef::Composite(c) = r {
            let Some(k) = library.composites.get(c) else {
                continue;
            };
            let settled = k.refined.is_some() || matches!(k.origin, Origin::Written(_));
            if c != id && settled && !facts.uses(r, id)? {
                out.push(c);
            }
        }
    }
    Ok(out)
}

/// The whole of Algorithm 2 for one skill, without touching the library.
fn refined_plan(
    library: &SkillLibrary,
    id: CompositeId,
    domain: &Domain,
    conditions: &dyn ConditionModel,
    rng: &mut Rng64,
    cache: &mut FactsCache,
) -> Result<Decision, FactsError> {
    cache.read_keys.clear();
    let Some(skill) = library.composites.get(id) else {
        return Ok(Decision::Keep);
    };
    // Hand-written plans are the author's; only learned ones are refined.
    if skill.origin != Origin::Learned {
        return Ok(Decision::Keep);
    }
    let Some(trajectory) = skill.shortest_trajectory() else {
        return Ok(Decision::Keep);
    };
    // Each index copy is refined towards its own key, as the reference
    // refines each entry of its effect index; a copy outside the index
    // towards its whole effect.
    let desired = match skill.key {
        Some(k) => Cube::from_literals(domain.num_vars(), [k]),
        None => skill.effect.clone(),
    };
    if desired.is_empty() {
        return Ok(Decision::Keep);
    }
    let state_free = cache.state_free(conditions);
    let mut facts = SkillFacts::from_cache(library, domain, std::mem::take(cache))
        .with_pure_oracle(conditions.pure_conditions())
        .with_state_free_oracle(state_free);
    let mut indexed = FastMap::default();
    let result = decide(
        library,
        id,
        domain,
        trajectory,
        desired,
        &mut facts,
        conditions,
        rng,
        &mut indexed,
    );
    *cache = facts.into_cache();
    cache.read_keys.extend(indexed.into_keys());
    result
}

/// [`refined_plan`] once the skill is known to be a learned one with a
/// trajectory and a desired effect.
#[allow(clippy::too_many_arguments)]
fn decide(
    library: &SkillLibrary,
    id: CompositeId,
    domain: &Domain,
    trajectory: &crate::library::Trajectory,
    desired: Cube,
    facts: &mut SkillFacts<'_>,
    conditions: &dyn ConditionModel,
    rng: &mut Rng64,
    indexed: &mut FastMap<(VarId, bool), Vec<CompositeId>>,
) -> Result<Decision, FactsError> {
    for &step in &trajectory.steps {
        if !facts.ready(step, conditions)? {
            return Ok(Decision::NotReady);
        }
    }
    let mut oracle = |k: SkillId, s: &State| conditions.condition(k, s, rng);
    let shared = facts.pure
        && trajectory
            .steps
            .iter()
            .all(|r| matches!(r, SkillRef::Primitive(_)));
    let mut g = if shared {
        let (steps, start) = (&trajectory.steps, &trajectory.start);
        let at = match facts.cache.graphs.position(steps, start) {
            Some(at) => at,
            None => {
                let built = TrajectoryGraph::build(steps, start, facts, &mut oracle)?;
                facts
                    .cache
                    .graphs
                    .insert(steps, start, SharedGraph::new(built))
            }
        };
        let full = &facts.cache.graphs.graphs[at].2;
        // Replace only among the steps the desired effect needs (see below).
        match library.tight_refinement {
            true => full.pruned(&desired).unwrap_or_else(|| full.graph.clone()),
            false => full.graph.clone(),
        }
    } else {
        let mut g =
            TrajectoryGraph::build(&trajectory.steps, &trajectory.start, facts, &mut oracle)?;
        if library.tight_refinement {
            // Replace only among the steps the desired effect needs: a
            // replacement that covers an idle step would bring it back.
            g.prune_to(&desired);
        }
        g
    };

    // Skills that may replace groups of nodes: learned (or hand-written)
    // composites other than this one, still in the index, already refined
    // (reference: `refined_seq is not None`), never expanding to this one.
    // Looked up only for the keys the graph's nodes carry (the rest of the
    // index cannot offer a candidate), once per key.
    // (`indexed` comes from the caller: the keys whose lists it holds are
    // the ones this refinement read, which the memo across episodes
    // registers as its dependencies.)
    // Per original node, the candidates whose stated effect contains the
    // node's: neither changes while the graph does, so this is asked once.
    let mut containing: NodeMemo<Vec<CompositeId>> = NodeMemo::default();

    // Each accepted replacement removes its seed, an original node; the
    // bound is a second guard.
    let max_rounds = g.graph.node_count() + 1;
    let mut known_conditions: FastMap<CompositeId, Arc<SparseCube>> = FastMap::default();
    // Sub-graph conditions, computed for the seeds that need them. A
    // replacement changes the sub-graph of its new node's descendants
    // only (every node that had a covered ancestor becomes one), so the
    // others are kept from one round to the next.
    let mut sub_memo: NodeMemo<SparseCube> = NodeMemo::default();
    let mut walk = Walk::default();
    // Per seed: its candidates whose condition accepts its sub-graph
    // condition, shortest first. They depend on that condition only, so
    // they are kept while it is and forgotten with it.
    let mut seed_candidates: NodeMemo<Vec<Candidate>> = NodeMemo::default();
    // Per candidate tried: the nodes its stated effect covers, ascending.
    // A node's effect never changes (a replacement removes nodes and adds
    // one), so each set is brought up to date by the replacements instead
    // of being found again, by testing every node, at every try.
    let mut covers: FastMap<CompositeId, Vec<NodeIndex>> = FastMap::default();
    // Candidates tried and refused in this round. Whether a candidate's
    // replacement is accepted does not depend on the seed that offered it
    // (what it covers, its work and whether it closes a cycle depend on
    // the graph and the candidate alone), so within a round it is tried
    // once.
    let mut refused: FastSet<CompositeId> = FastSet::default();
    // Whether every edge goes to a larger position (see `order`), kept up
    // to date through the replacements.
    let mut monotone = g.is_monotone();
    let mut literals: Vec<(VarId, bool)> = Vec::with_capacity(4 * g.graph.node_count());
    let mut spans: Vec<(NodeIndex, usize, usize)> = Vec::with_capacity(g.graph.node_count());
    // The seeds' order, kept from one round to the next while the graph is
    // monotone: it is then the nodes by position, and a replacement only
    // removes the nodes it covers and adds one at the smallest of their
    // positions, so sorting every node again each round (a third of the
    // faithful mode's time at 1,000 variables) is not needed.
    let mut order: Vec<NodeIndex> = Vec::new();
    let mut order_kept = false;
    for _ in 0..max_rounds {
        if !order_kept {
            order = g.order(monotone);
            order_kept = monotone;
        }
        debug_assert_eq!(order, g.order(monotone));
        // The replacement this round made: the nodes it removed, and the
        // one it added.
        let mut last: Option<(Vec<NodeIndex>, NodeIndex)> = None;
        refused.clear();
        // Every node's effect literals in one list, in node order, for the
        // coverage tests below (a stable graph's node walk skips vacant
        // slots and unwraps each weight; this runs for every candidate).
        literals.clear();
        spans.clear();
        for m in g.graph.node_indices() {
            let from = literals.len();
            literals.extend(g.graph[m].effect.literals());
            spans.push((m, from, literals.len()));
        }
        'seeds: for &n in &order {
            let node = &g.graph[n];
            if !node.original {
                continue;
            }
            if !containing.contains(n) {
                let mut ids: Vec<CompositeId> = Vec::new();
                for key in node.effect.literals() {
                    if let Entry::Vacant(e) = indexed.entry(key) {
                        e.insert(indexed_under(library, key, id, facts)?);
                    }
                    ids.extend(indexed.get(&key).into_iter().flatten().copied());
                }
                ids.sort_unstable();
                ids.dedup();
                let mut found = Vec::new();
                for c in ids {
                    let effect = stated_composite_effect(library, c)?;
                    if node.effect.within(effect) {
                        found.push(c);
                    }
                }
                containing.insert(n, found);
            }
            if !seed_candidates.contains(n) {
                let mut candidates: Vec<Candidate> = Vec::new();
                let ids = containing.get(n).map_or(&[][..], Vec::as_slice);
                if !ids.is_empty() {
                    // The seed's sub-graph condition, once while it is valid.
                    let sub = g.sub_condition(n, &mut sub_memo, &mut walk);
                    for &c in ids {
                        let r = SkillRef::Composite(c);
                        // A candidate's condition is asked once per
                        // refinement (with a learner: one sample), not once
                        // per round.
                        if let Entry::Vacant(e) = known_conditions.entry(c) {
                            e.insert(Arc::new(facts.sparse_condition(
                                r,
                                &g.start,
                                &mut oracle,
                            )?));
                        }
                        if !known_conditions[&c].accepts(sub, &g.start) {
                            continue;
                        }
                        candidates.push(Candidate {
                            id: c,
                            len: facts.flat_len(r)?,
                        });
                    }
                }
                // Shortest first; ties to the earliest learned.
                candidates.sort_by_key(|c| (c.len, c.id));
                seed_candidates.insert(n, candidates);
            }
            for cand in seed_candidates.get(n).into_iter().flatten() {
                if refused.contains(&cand.id) {
                    continue;
                }
                let cand_effect = stated_composite_effect(library, cand.id)?;
                let covered = covers.entry(cand.id).or_insert_with(|| {
                    // Every word of the effect, once per candidate: each
                    // node's literals are then direct lookups.
                    let (mask, values) = (cand_effect.mask.words(), cand_effect.values.words());
                    let mut set = Vec::with_capacity(spans.len());
                    for &(m, from, to) in &spans {
                        if crate::ir::sparse::within_words(&literals[from..to], &mask, &values) {
                            set.push(m);
                        }
                    }
                    set
                });
                if library.tight_refinement {
                    let mut work = 0usize;
                    for &m in covered.iter() {
                        work = work.saturating_add(facts.flat_len(g.graph[m].skill)?);
                    }
                    if cand.len > work {
                        refused.insert(cand.id);
                        continue;
                    }
                }
                let Some(condition) = known_conditions.get(&cand.id) else {
                    continue;
                };
                if let Some(new) = g.replace_at(
                    covered,
                    SkillRef::Composite(cand.id),
                    Arc::new(SparseCube::from_cube(cand_effect)),
                    Arc::clone(condition),
                    monotone,
                ) {
                    monotone = monotone && g.is_monotone_at(new);
                    let removed = std::mem::take(covered);
                    for (&k, set) in covers.iter_mut() {
                        set.retain(|m| removed.binary_search(m).is_err());
                        if g.graph[new]
                            .effect
                            .within(stated_composite_effect(library, k)?)
                        {
                            if let Err(at) = set.binary_search(&new) {
                                set.insert(at, new);
                            }
                        }
                    }
                    for &m in removed.iter().chain([&new]).chain(&g.descendants(new)) {
                        sub_memo.remove(m);
                        seed_candidates.remove(m);
                    }
                    last = Some((removed, new));
                    break 'seeds;
                }
                refused.insert(cand.id);
            }
        }
        let Some((removed, new)) = last else {
            break;
        };
        if monotone && order_kept {
            order.retain(|m| removed.binary_search(m).is_err());
            let p = g.graph[new].position;
            match order.binary_search_by_key(&p, |&m| g.graph[m].position) {
                Err(at) => order.insert(at, new),
                // Positions are unique; were they not, `order` decides.
                Ok(_) => order_kept = false,
            }
        } else {
            order_kept = false;
        }
    }

    let Some(plan_nodes) = g.plan_for(&desired) else {
        return Ok(Decision::Keep);
    };
    if plan_nodes.len() == 1 {
        return Ok(Decision::Useless);
    }
    let plan: Vec<SkillRef> = plan_nodes.iter().map(|&n| g.graph[n].skill).collect();
    if facts.seq_len(&plan)? <= facts.seq_len(&trajectory.steps)? {
        // Reference: the skill's effect becomes what its new plan's steps
        // state, first step winning a conflict.
        let mut effect = Cube::empty_dense(domain.num_vars());
        for &r in &plan {
            effect.union_assign(&facts.stated_effect(r)?);
        }
        effect.compact();
        Ok(Decision::Refine { plan, effect })
    } else {
        Ok(Decision::Drop)
    }
}
