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
pub(super) struct Scratch {
    pub nodes: Option<Nodes>,
    pub hs: Vec<u32>,
    pub pending: Vec<bool>,
    pub open: BinaryHeap<Reverse<Key>>,
    pub applicable: Vec<usize>,
    pub applicable_at: FastMap<u32, Vec<u32>>,
    pub memo: EstimateMemo,
}

impl Default for Scratch {
    fn default() -> Scratch {
        Scratch {
            nodes: None,
            hs: Vec::new(),
            pending: Vec::new(),
            open: BinaryHeap::new(),
            applicable: Vec::new(),
            applicable_at: FastMap::default(),
            memo: EstimateMemo::default(),
        }
    }
}

/// At most this many state words are remembered (32 MB); past it the memo
/// starts again empty.
const MEMO_WORDS: usize = 1 << 22;

/// Relaxed estimates by state, for one goal: h-max and h-add apart, each
/// with the work it counted.
#[derive(Default)]
pub(super) struct EstimateMemo {
    /// The goal the entries are for (`None`: not kept).
    goal: Option<Vec<Fact>>,
    max: FastMap<State, (u32, usize)>,
    add: FastMap<State, (u32, usize)>,
    words: usize,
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
        self.words = 0;
    }

    /// The remembered `(estimate, work)` of `s` (`max`: h-max, else h-add).
    pub fn get(&self, max: bool, s: &State) -> Option<(u32, usize)> {
        let map = if max { &self.max } else { &self.add };
        map.get(s).copied()
    }

    pub fn put(&mut self, max: bool, s: &State, value: (u32, usize)) {
        let w = s.len().div_ceil(64).max(1);
        if self.words + w > MEMO_WORDS {
            self.clear();
        }
        self.words += w;
        let map = if max { &mut self.max } else { &mut self.add };
        map.insert(s.clone(), value);
    }
}
