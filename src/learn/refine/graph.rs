//! The trajectory DAG of Algorithm 2: one node per step of a learned
//! skill's trajectory that changes the state, an edge from an earlier node
//! to a later one when the earlier effect satisfies part of the later
//! condition; and the replacement of a group of nodes by one node for a
//! learned skill.
//!
//! What it must never do: build or leave a cycle (edges go from earlier to
//! later nodes only, and a replacement that would close one is refused
//! before the graph changes), or order nodes other than topologically
//! with trajectory order as the tie-break.

use crate::ir::hash::FastMap;
use crate::ir::{Cube, Effect, EffectWords, SparseCube, State, VarId};
use crate::library::facts::{FactsError, Oracle, SkillFacts};
use crate::library::SkillRef;
use petgraph::algo::is_cyclic_directed;
use petgraph::stable_graph::{NodeIndex, StableDiGraph};
use petgraph::visit::{EdgeRef, NodeIndexable};
use petgraph::Direction;
use std::cmp::Reverse;
use std::collections::{BTreeSet, BinaryHeap};
use std::sync::Arc;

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

/// The end of a carrier chain in [`TrajectoryGraph::build`].
const NO_LINK: u32 = u32::MAX;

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
        oracle: &mut dyn Oracle,
    ) -> Result<TrajectoryGraph, FactsError> {
        // At most a node per step (capacity only: the same indices).
        let mut graph: StableDiGraph<StepNode, ()> = StableDiGraph::with_capacity(steps.len(), 0);
        let mut s = start.clone();
        // The nodes so far whose effect has each literal (slot
        // `2 * var + value`): the earlier nodes satisfying part of a
        // condition are found from the condition's few literals instead of
        // by testing every pair of nodes. One chain per literal through
        // `links` (last carrier first) instead of a vector per literal:
        // the nodes found are sorted and deduplicated, so the order they
        // are found in does not matter, and a graph is built per learned
        // copy per pass with a learner (issue #21, thirteenth session).
        let mut carriers: FastMap<usize, u32> = FastMap::default();
        let mut links: Vec<(NodeIndex, u32)> = Vec::new();
        let mut earlier: Vec<NodeIndex> = Vec::new();
        for (position, &step) in steps.iter().enumerate() {
            // A primitive's effect is borrowed, and its stated effect read
            // from its nonzero words: most steps are primitives, and a
            // dense copy of either is a cube over every variable.
            let effect = match step {
                SkillRef::Primitive(k) => {
                    facts.primitive_effect(k)?;
                    Step::Primitive(facts.library().primitive_effect_change(k))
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
                SkillRef::Primitive(k) => facts.primitive_effect_cube(k),
                SkillRef::Composite(_) => {
                    Arc::new(SparseCube::from_cube(&facts.stated_effect(step)?))
                }
            };
            // Ascending node index, each once: the order (and set) a scan of
            // `graph.node_indices()` with `shares_literal` gives. Looked up,
            // never iterated, so the hash map cannot change the result.
            earlier.clear();
            for (v, val) in condition.literals() {
                let mut at = carriers
                    .get(&(2 * v + usize::from(val)))
                    .copied()
                    .unwrap_or(NO_LINK);
                while at != NO_LINK {
                    let (m, next) = links[at as usize];
                    earlier.push(m);
                    at = next;
                }
            }
            earlier.sort_unstable();
            earlier.dedup();
            debug_assert!(earlier
                .iter()
                .all(|&m| graph[m].effect.shares_literal(&condition)));
            let n = graph.add_node(StepNode {
                skill: step,
                effect: effect_cube,
                condition,
                position,
                original: true,
            });
            // Edges only from nodes added before: acyclic by construction.
            for &m in &earlier {
                graph.add_edge(m, n, ());
            }
            for (v, val) in graph[n].effect.literals() {
                let head = carriers.entry(2 * v + usize::from(val)).or_insert(NO_LINK);
                links.push((n, *head));
                *head = (links.len() - 1) as u32;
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
    pub(super) fn is_monotone_at(&self, n: NodeIndex) -> bool {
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
    pub(super) fn order(&self, monotone: bool) -> Vec<NodeIndex> {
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
    pub(super) fn sub_condition<'a>(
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
    pub(super) fn mark_ancestors(&self, n: NodeIndex, seen: &mut [bool]) {
        let mut todo = vec![n];
        while let Some(m) = todo.pop() {
            if !std::mem::replace(&mut seen[m.index()], true) {
                todo.extend(self.graph.neighbors_directed(m, Direction::Incoming));
            }
        }
    }

    /// [`Self::mark_ancestors`], also pushing each node newly marked onto
    /// `marked` (in no order).
    pub(super) fn collect_ancestors(
        &self,
        n: NodeIndex,
        seen: &mut [bool],
        marked: &mut Vec<NodeIndex>,
    ) {
        let mut todo = vec![n];
        while let Some(m) = todo.pop() {
            if !std::mem::replace(&mut seen[m.index()], true) {
                marked.push(m);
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
    pub(super) fn subgraph(&self, keep: &[NodeIndex]) -> TrajectoryGraph {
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

    /// [`TrajectoryGraph::descendants`] into `out` (breadth first: the
    /// same set, in another order), with `seen` kept by the caller: all
    /// false on entry and on return (dense by node index, allocated once
    /// per refinement instead of once per replacement).
    pub(super) fn descendants_into(
        &self,
        n: NodeIndex,
        seen: &mut Vec<bool>,
        out: &mut Vec<NodeIndex>,
    ) {
        out.clear();
        if seen.len() < self.graph.node_bound() {
            seen.resize(self.graph.node_bound(), false);
        }
        seen[n.index()] = true;
        out.push(n);
        let mut i = 0;
        while let Some(&m) = out.get(i) {
            for c in self.graph.neighbors_directed(m, Direction::Outgoing) {
                if !std::mem::replace(&mut seen[c.index()], true) {
                    out.push(c);
                }
            }
            i += 1;
        }
        for m in out.iter() {
            seen[m.index()] = false;
        }
    }

    /// [`TrajectoryGraph::replace_in_place`], returning the new node.
    /// `covered` is ascending (the order a `BTreeSet` iterates in);
    /// `monotone` says whether the graph is ([`Self::is_monotone`]).
    pub(super) fn replace_at(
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
pub(super) struct Walk {
    seen: Vec<bool>,
    post: Vec<NodeIndex>,
    stack: Vec<(NodeIndex, bool)>,
    scratch: Vec<(VarId, bool)>,
}

/// A table by node index, for the per-node memos of one refinement: a
/// graph's indices are small and dense (a stable graph reuses the slots
/// of removed nodes), so a vector beats a map; a removed node's entry
/// must be removed with it.
pub(super) struct NodeMemo<T> {
    slots: Vec<Option<T>>,
}

impl<T> Default for NodeMemo<T> {
    fn default() -> Self {
        NodeMemo { slots: Vec::new() }
    }
}

impl<T> NodeMemo<T> {
    pub(super) fn contains(&self, n: NodeIndex) -> bool {
        self.get(n).is_some()
    }

    pub(super) fn get(&self, n: NodeIndex) -> Option<&T> {
        self.slots.get(n.index()).and_then(Option::as_ref)
    }

    pub(super) fn insert(&mut self, n: NodeIndex, value: T) {
        if self.slots.len() <= n.index() {
            self.slots.resize_with(n.index() + 1, || None);
        }
        self.slots[n.index()] = Some(value);
    }

    pub(super) fn remove(&mut self, n: NodeIndex) {
        if let Some(slot) = self.slots.get_mut(n.index()) {
            *slot = None;
        }
    }
}
