//! The trajectory graphs one refinement pass shares between the copies of
//! a learned skill.
//!
//! What it is for: a learned skill is stored as one copy per index key,
//! each with the same trajectory, and refinement would build the same
//! graph for each; with a pure condition oracle and primitive steps only
//! (whose facts never change) the graph depends on the trajectory alone,
//! so it is built once and each copy takes (the part it needs of) it.
//!
//! What it must never do: grow without bound ([`GRAPH_STORE_SIZE`]), or
//! hand out a graph built from another trajectory or start state.

use super::graph::TrajectoryGraph;
use crate::ir::hash::FastMap;
use crate::ir::Cube;
use crate::library::Trajectory;
use petgraph::stable_graph::NodeIndex;
use petgraph::visit::NodeIndexable;
use std::collections::VecDeque;
use std::sync::Arc;

/// How many built trajectory graphs a [`GraphStore`] keeps: the copies of
/// one learned skill are refined within one pass, interleaved with the
/// few other live refinements of that pass, so a handful suffices and
/// memory stays bounded.
pub const GRAPH_STORE_SIZE: usize = 8;

/// Trajectory graphs already built in this pass, by trajectory (steps and
/// start state). A learned skill is stored as one copy per index
/// key, each with the same trajectory, and refinement builds the same
/// graph for each: with a pure condition oracle and primitive steps only
/// (whose facts never change), the graph depends on the trajectory alone,
/// so it is built once and each copy takes (the part it needs of) it.
/// Looked up by comparing the trajectory with each stored one (there are
/// at most [`GRAPH_STORE_SIZE`]): the stored trajectory is the skill's own
/// shared one, so a copy of the same skill is recognised by its pointer,
/// and another trajectory is compared step by step; no key is copied or
/// hashed. Eviction is first in, first out by insertion order.
///
/// A graph is stored only once every step of its trajectory was found
/// ready (`SkillFacts::ready`), and readiness does not change while the
/// store lives (within a pass the condition model is not touched; the
/// store outlives a pass only with a model whose answers are fixed for the
/// run), so a trajectory found here is ready without asking again.
#[derive(Default)]
pub struct GraphStore {
    graphs: VecDeque<(Arc<Trajectory>, SharedGraph)>,
}

impl std::fmt::Debug for GraphStore {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GraphStore")
            .field("graphs", &self.graphs.len())
            .finish()
    }
}

impl GraphStore {
    pub fn position(&self, t: &Arc<Trajectory>) -> Option<usize> {
        self.graphs.iter().position(|(k, _)| {
            Arc::ptr_eq(k, t)
                || (k.steps == t.steps && (Arc::ptr_eq(&k.start, &t.start) || k.start == t.start))
        })
    }

    /// Store a graph, forgetting the oldest when full; its place.
    pub fn insert(&mut self, t: &Arc<Trajectory>, graph: SharedGraph) -> usize {
        if self.graphs.len() >= GRAPH_STORE_SIZE {
            self.graphs.pop_front();
        }
        self.graphs.push_back((Arc::clone(t), graph));
        self.graphs.len() - 1
    }

    /// The graph stored at `at` (a place [`GraphStore::position`] or
    /// [`GraphStore::insert`] gave).
    pub fn get(&self, at: usize) -> &SharedGraph {
        &self.graphs[at].1
    }
}

/// A built trajectory graph with, per literal (slot `2 * var + value`),
/// its last carrier in topological order: what [`TrajectoryGraph::plan_for`]
/// looks up, computed once for every copy that prunes the graph.
pub struct SharedGraph {
    pub graph: TrajectoryGraph,
    last_carrier: FastMap<usize, NodeIndex>,
}

impl SharedGraph {
    pub fn new(graph: TrajectoryGraph) -> SharedGraph {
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
    pub fn pruned(&self, desired: &Cube) -> Option<TrajectoryGraph> {
        let mut keep = vec![false; self.graph.graph.node_bound()];
        let mut kept: Vec<NodeIndex> = Vec::new();
        for (v, val) in desired.literals() {
            let carrier = *self.last_carrier.get(&(2 * v + usize::from(val)))?;
            self.graph.collect_ancestors(carrier, &mut keep, &mut kept);
        }
        // Ascending node index: the order a walk of the nodes gives.
        kept.sort_unstable();
        Some(self.graph.subgraph(&kept))
    }
}
