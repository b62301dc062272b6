//! Algorithm 2 for one learned copy: build (or take) its trajectory
//! graph, replace groups of nodes by refined learned skills while one
//! accepts, and keep the refined plan if it is no longer in flattened
//! steps.
//!
//! What it must never do: make a plan longer (in flattened primitive
//! steps), loop without bound (each accepted replacement removes an
//! original node), or panic on a trajectory whose desired effect is
//! missing from the graph (that is [`RefineOutcome::Unchanged`]).

use super::graph::{NodeMemo, TrajectoryGraph, Walk};
use super::store::SharedGraph;
use super::{RefineCache, RefineOutcome, Refined};
use crate::ir::hash::{FastMap, FastSet};
use crate::ir::{Cube, Domain, SkillId, SparseCube, State, VarId};
use crate::library::facts::{FactsError, Oracle, SkillFacts};
use crate::library::{CompositeId, ConditionModel, Origin, SkillLibrary, SkillRef};
use crate::sim::Rng64;
use petgraph::stable_graph::NodeIndex;
use std::collections::hash_map::Entry;
use std::sync::Arc;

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

/// Refine composite `id` of `library` against the other learned skills,
/// reusing (and extending) `cache`, which must describe `library`'s
/// current plans; what `id`'s plan change affects is forgotten here, so it
/// stays valid for the next call. A fresh cache for each call gives the
/// same outcomes.
pub fn refine(
    library: &mut SkillLibrary,
    id: CompositeId,
    domain: &Domain,
    conditions: &dyn ConditionModel,
    rng: &mut Rng64,
    cache: &mut RefineCache,
) -> Refined {
    let before: Option<Vec<SkillRef>> = library.composites.get(id).map(|c| c.plan().to_vec());
    let decision = refined_plan(library, id, domain, conditions, rng, cache);
    let (outcome, from_error) = apply(library, id, decision);
    let after = library.composites.get(id).map(|c| c.plan());
    if before.as_deref() != after {
        cache.plan_changed(id);
    }
    Refined {
        outcome,
        from_error,
    }
}

/// Carry out what refinement decided for `id`; also whether the outcome
/// came from a [`FactsError`].
fn apply(
    library: &mut SkillLibrary,
    id: CompositeId,
    decision: Result<Decision, FactsError>,
) -> (RefineOutcome, bool) {
    let outcome = match decision {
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
            library.take_out_of_index(id);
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

/// The composites under index entry `key` that may replace groups of
/// nodes when refining `id`: other than `id`, settled (refined, or
/// hand-written), never expanding to `id`.
fn indexed_under(
    library: &SkillLibrary,
    key: (VarId, bool),
    id: CompositeId,
    unnamed: bool,
    facts: &mut SkillFacts<'_>,
) -> Result<Vec<CompositeId>, FactsError> {
    let mut out = Vec::new();
    for &r in library.skills_under(key) {
        if let SkillRef::Composite(c) = r {
            let Some(k) = library.composites.get(c) else {
                continue;
            };
            let settled = k.refined.is_some() || matches!(k.origin, Origin::Written(_));
            if c != id && settled && !uses(facts, r, id, unnamed)? {
                out.push(c);
            }
        }
    }
    Ok(out)
}

/// Whether `r` expands to `id` ([`SkillFacts::uses`]), told whether no plan
/// names `id` ([`RefineCache::set_unnamed`]).
fn uses(
    facts: &mut SkillFacts<'_>,
    r: SkillRef,
    id: CompositeId,
    unnamed: bool,
) -> Result<bool, FactsError> {
    match unnamed {
        true => facts.uses_unnamed(r, id),
        false => facts.uses(r, id),
    }
}

/// Dense words of a cube, for a refinement that tests many literal lists
/// against one candidate's effect at a time: zero between uses, each use
/// writing a sparse cube's nonzero words in and clearing them after, so a
/// use costs the cube's words, not the domain's.
#[derive(Default)]
struct ScratchWords {
    mask: Vec<u64>,
    values: Vec<u64>,
}

impl ScratchWords {
    fn fill(&mut self, mask: &crate::ir::Bits, values: &crate::ir::Bits) {
        let words = mask.len().div_ceil(64);
        if self.mask.len() < words {
            self.mask.resize(words, 0);
            self.values.resize(words, 0);
        }
        for (i, w) in mask.nonzero_words() {
            self.mask[i] = w;
        }
        for (i, w) in values.nonzero_words() {
            self.values[i] = w;
        }
    }

    fn clear(&mut self, mask: &crate::ir::Bits, values: &crate::ir::Bits) {
        for (i, _) in mask.nonzero_words() {
            self.mask[i] = 0;
        }
        for (i, _) in values.nonzero_words() {
            self.values[i] = 0;
        }
    }
}

/// The whole of Algorithm 2 for one skill, without touching the library.
fn refined_plan(
    library: &SkillLibrary,
    id: CompositeId,
    domain: &Domain,
    conditions: &dyn ConditionModel,
    rng: &mut Rng64,
    cache: &mut RefineCache,
) -> Result<Decision, FactsError> {
    cache.read_keys.clear();
    let Some(skill) = library.composites.get(id) else {
        return Ok(Decision::Keep);
    };
    // Hand-written plans are the author's; only learned ones are refined.
    if skill.origin != Origin::Learned {
        return Ok(Decision::Keep);
    }
    let Some(trajectory) = skill.shortest_trajectory_shared() else {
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
    let reuse = cache.reuse(conditions);
    let mut facts = SkillFacts::from_cache(library, domain, std::mem::take(&mut cache.facts))
        .with_reuse(reuse)
        .with_state_blind(conditions.state_blind());
    let mut indexed = FastMap::default();
    let unnamed = cache.unnamed == Some(id);
    let result = decide(
        library,
        id,
        unnamed,
        domain,
        trajectory,
        desired,
        &mut facts,
        &mut cache.graphs,
        conditions,
        rng,
        &mut indexed,
    );
    cache.facts = facts.into_cache();
    cache.read_keys.extend(indexed.into_keys());
    result
}

/// The condition model as refinement's oracle: its dense and its sparse
/// answers (the same draws either way).
struct ModelOracle<'m, 'r> {
    conditions: &'m dyn ConditionModel,
    rng: &'r mut Rng64,
}

impl Oracle for ModelOracle<'_, '_> {
    fn condition(&mut self, k: SkillId, s: &State) -> Cube {
        self.conditions.condition(k, s, self.rng)
    }
    fn sparse_condition(&mut self, k: SkillId, s: &State) -> Arc<SparseCube> {
        self.conditions.sparse_condition(k, s, self.rng)
    }
}

/// [`refined_plan`] once the skill is known to be a learned one with a
/// trajectory and a desired effect.
#[allow(clippy::too_many_arguments)]
fn decide(
    library: &SkillLibrary,
    id: CompositeId,
    unnamed: bool,
    domain: &Domain,
    trajectory: &Arc<crate::library::Trajectory>,
    desired: Cube,
    facts: &mut SkillFacts<'_>,
    graphs: &mut super::store::GraphStore,
    conditions: &dyn ConditionModel,
    rng: &mut Rng64,
    indexed: &mut FastMap<(VarId, bool), Vec<CompositeId>>,
) -> Result<Decision, FactsError> {
    let shared = facts.is_pure()
        && trajectory
            .steps
            .iter()
            .all(|r| matches!(r, SkillRef::Primitive(_)));
    // A stored graph's trajectory was found ready when it was built, and
    // still is (see `GraphStore`).
    let stored = shared.then(|| graphs.position(trajectory)).flatten();
    if stored.is_none() {
        for &step in &trajectory.steps {
            if !facts.ready(step, conditions)? {
                return Ok(Decision::NotReady);
            }
        }
    }
    let mut oracle = ModelOracle { conditions, rng };
    let mut g = if shared {
        let at = match stored {
            Some(at) => at,
            None => {
                let (steps, start) = (&trajectory.steps, &trajectory.start);
                let built = TrajectoryGraph::build(steps, start, facts, &mut oracle)?;
                graphs.insert(trajectory, SharedGraph::new(built))
            }
        };
        let full = graphs.get(at);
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
    // Scratch for the descendants of each replacement's new node.
    let (mut seen, mut below): (Vec<bool>, Vec<NodeIndex>) = Default::default();
    // Per seed: its candidates whose condition accepts its sub-graph
    // condition, shortest first. They depend on that condition only, so
    // they are kept while it is and forgotten with it.
    let mut seed_candidates: NodeMemo<Vec<Candidate>> = NodeMemo::default();
    // Per candidate tried: the nodes its stated effect covers, ascending.
    // A node's effect never changes (a replacement removes nodes and adds
    // one), so each set is brought up to date by the replacements instead
    // of being found again, by testing every node, at every try.
    let mut covers: FastMap<CompositeId, Vec<NodeIndex>> = FastMap::default();
    let mut scratch = ScratchWords::default();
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
                        e.insert(indexed_under(library, key, id, unnamed, facts)?);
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
                            e.insert(facts.sparse_condition(r, &g.start, &mut oracle)?);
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
                    // node's literals are then direct lookups. A sparse
                    // effect's words are written into the scratch words
                    // (all zero between uses) and cleared after, rather
                    // than a dense copy made for each candidate.
                    let mut set = Vec::with_capacity(spans.len());
                    let mut covered_by = |mask: &[u64], values: &[u64]| {
                        for &(m, from, to) in &spans {
                            if crate::ir::sparse::within_words(&literals[from..to], mask, values) {
                                set.push(m);
                            }
                        }
                    };
                    match (
                        cand_effect.mask.dense_words(),
                        cand_effect.values.dense_words(),
                    ) {
                        (Some(mask), Some(values)) => covered_by(mask, values),
                        _ => {
                            scratch.fill(&cand_effect.mask, &cand_effect.values);
                            covered_by(&scratch.mask, &scratch.values);
                            scratch.clear(&cand_effect.mask, &cand_effect.values);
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
                    g.descendants_into(new, &mut seen, &mut below);
                    for &m in removed.iter().chain([&new]).chain(&below) {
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
    let mut plan: Vec<SkillRef> = plan_nodes.iter().map(|&n| g.graph[n].skill).collect();
    // `--normal-form`: idle steps out, commuting steps in canonical order,
    // so runs that learned the same thing keep the same plan. Its
    // questions draw from a copy of the generator: a sampling learner's
    // answers vary, but the run's stream is the same with or without it.
    if library.normal_form {
        let mut side = rng.clone();
        let mut oracle = ModelOracle {
            conditions,
            rng: &mut side,
        };
        plan = super::normal::normal_form(plan, &desired, &g.start, domain, facts, &mut oracle)?;
    }
    if plan.len() == 1 {
        return Ok(Decision::Useless);
    }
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
