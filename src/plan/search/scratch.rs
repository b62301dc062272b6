//! What one search leaves behind for the next over the same
//! [`super::Prepared`]: its tables with their memory ([`Scratch`]), and the
//! relaxed estimates it computed ([`EstimateMemo`]).
//!
//! What it is for: a learning agent searches again after most failed or
//! unexpected steps, from nearly the same state towards the same goal over
//! the same view, so it allocates the same tables and estimates many of
//! the same states again (at 300 variables the estimate was 86% of a
//! learning run, issue #21).
//!
//! What it must never do: change a search's result or its work count. An
//! estimate is a pure function of the view, the goal, the aggregate and
//! the state (and what it counts as work too), so the memo is kept only
//! for one goal over one view (a new view is a new `Prepared`), and a
//! remembered estimate adds the work it counted when it was computed.
//! The tables are emptied before use; only their capacity is kept. Nothing
//! here is iterated (hash maps are lookups only).

use super::super::nodes::Nodes;
use super::super::relaxed::Fact;
use crate::ir::hash::FastMap;
use crate::ir::State;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// The open list's key: (f, h, node number, g when listed).
pub(super) type Key = (u64, u32, u32, u32);

/// A search's tables, emptied by each best-first phase before use.
#[derive(Default)]
pub(super) struct Scratch {
    pub nodes: Option<Nodes>,
    pub hs: Vec<u32>,
    pub pending: Vec<bool>,
    pub open: BinaryHeap<Reverse<Key>>,
    pub applicable: Vec<usize>,
    pub applicable_at: FastMap<u32, Vec<u32>>,
    pub memo: EstimateMemo,
}

/// At most about this many bytes are remembered (16 MB); past it the memo
/// starts again empty. An entry costs its state's words and about 112
/// bytes besides (the state's header and allocation, the estimate, the
/// table's slot): a cap on words alone let 100-variable states take 40 MB.
const MEMO_BYTES: usize = 16 << 20;
const ENTRY_BYTES: usize = 112;

/// Relaxed estimates by state, for one goal: h-max and h-add apart, each
/// with the work it counted.
#[derive(Default)]
pub(super) struct EstimateMemo {
    /// The goal the entries are for (`None`: not kept).
    goal: Option<Vec<Fact>>,
    max: FastMap<State, (u32, usize)>,
    add: FastMap<State, (u32, usize)>,
    /// What the entries cost, roughly ([`MEMO_BYTES`]).
    bytes: usize,
    /// Tests: how many estimates were answered from the memo.
    #[cfg(test)]
    pub hits: usize,
}

impl EstimateMemo {
    /// Keep estimates for `goal` from now on: what was kept for another
    /// goal is dropped.
    pub fn keep_for(&mut self, goal: &[Fact]) {
        if self.goal.as_deref() != Some(goal) {
            self.clear();
            self.goal = Some(goal.to_vec());
        }
    }

    /// Keep nothing (a search whose estimates are not to be remembered).
    pub fn off(&mut self) {
        self.clear();
        self.goal = None;
    }

    pub fn is_on(&self) -> bool {
        self.goal.is_some()
    }

    fn clear(&mut self) {
        self.max.clear();
        self.add.clear();
        self.bytes = 0;
    }

    /// The remembered `(estimate, work)` of `s` (`max`: h-max, else h-add).
    pub fn get(&mut self, max: bool, s: &State) -> Option<(u32, usize)> {
        let map = if max { &self.max } else { &self.add };
        let found = map.get(s).copied();
        #[cfg(test)]
        {
            self.hits += usize::from(found.is_some());
        }
        found
    }

    pub fn put(&mut self, max: bool, s: &State, value: (u32, usize)) {
        let bytes = 8 * s.len().div_ceil(64) + ENTRY_BYTES;
        if self.bytes + bytes > MEMO_BYTES {
            self.clear();
        }
        self.bytes += bytes;
        let map = if max { &mut self.max } else { &mut self.add };
        map.insert(s.clone(), value);
    }
}
