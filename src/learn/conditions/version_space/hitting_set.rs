//! The minimum-cost hitting set behind the general boundary `G`: greedy
//! first, then branch and bound within a node budget.
//!
//! What it must never do: depend on anything but its arguments (it is
//! deterministic: ties go to the lowest total rank).

use super::SEARCH_BUDGET;
use crate::ir::Bits;

/// A minimum-cost set of elements (bits of `universe` width) meeting every
/// set in `sets`: greedy first, then branch and bound within a node budget.
/// Sets that are supersets of others are dropped first (meeting the smaller
/// meets them). Deterministic: among sets of equal cost the one with the
/// lowest total `rank` wins (the greedy cover, which prefers elements
/// meeting more sets, when the search finds nothing better in its budget).
/// Rank matters: in a dependency graph a descendant meets every set its
/// ancestor meets and more, so coverage alone would always prefer it.
pub fn min_hitting_set(
    sets: &[Bits],
    universe: usize,
    cost: &dyn Fn(usize) -> u32,
    rank: &dyn Fn(usize) -> usize,
) -> Bits {
    let mut sorted: Vec<&Bits> = sets.iter().filter(|s| s.any()).collect();
    sorted.sort_by_key(|s| s.count());
    let mut minimal: Vec<Bits> = Vec::new();
    for s in sorted {
        if !minimal.iter().any(|m| m.is_subset(s)) {
            minimal.push(s.clone());
        }
    }
    if minimal.is_empty() {
        return Bits::zeros(universe);
    }
    let mut hits = vec![0usize; universe];
    for s in &minimal {
        for e in s.ones_iter() {
            hits[e] += 1;
        }
    }
    // Greedy: most sets met per unit cost.
    let mut greedy = Bits::zeros(universe);
    let mut open: Vec<&Bits> = minimal.iter().collect();
    while !open.is_empty() {
        let mut count = vec![0usize; universe];
        for s in &open {
            for e in s.ones_iter() {
                count[e] += 1;
            }
        }
        let best = (0..universe).filter(|&e| count[e] > 0).max_by(|&a, &b| {
            let ra = count[a] as u64 * cost(b) as u64;
            let rb = count[b] as u64 * cost(a) as u64;
            ra.cmp(&rb).then(rank(b).cmp(&rank(a))).then(b.cmp(&a))
        });
        let Some(e) = best else { break };
        greedy.set(e, true);
        open.retain(|s| !s.get(e));
    }
    let set_cost = |b: &Bits| b.ones_iter().map(cost).sum::<u32>();
    let mut search = Search {
        hits: &hits,
        cost,
        rank,
        best_cost: set_cost(&greedy),
        best_rank: greedy.ones_iter().map(rank).sum(),
        best: greedy,
        nodes: 0,
    };
    let mut chosen = Bits::zeros(universe);
    let open: Vec<&Bits> = minimal.iter().collect();
    search.descend(&mut chosen, 0, &open);
    search.best
}

struct Search<'a> {
    hits: &'a [usize],
    cost: &'a dyn Fn(usize) -> u32,
    rank: &'a dyn Fn(usize) -> usize,
    best: Bits,
    best_cost: u32,
    best_rank: usize,
    nodes: usize,
}

impl Search<'_> {
    /// `open`: the sets `chosen` does not meet yet, in `sets` order (a
    /// child's are its parent's without those holding the element added:
    /// one bit read per set instead of a scan of every set).
    fn descend(&mut self, chosen: &mut Bits, spent: u32, open: &[&Bits]) {
        self.nodes += 1;
        if self.nodes > SEARCH_BUDGET {
            return;
        }
        if open.is_empty() {
            let rank: usize = chosen.ones_iter().map(self.rank).sum();
            if (spent, rank) < (self.best_cost, self.best_rank) {
                self.best_cost = spent;
                self.best_rank = rank;
                self.best = chosen.clone();
            }
            return;
        }
        // Lower bound: pairwise disjoint open sets each need their own
        // element.
        let mut bound = spent;
        let mut used = Bits::zeros(chosen.len());
        for s in open {
            if !s.intersects(&used) {
                bound += s.ones_iter().map(self.cost).min().unwrap_or(0);
                used.or_assign(s);
            }
        }
        // Equal cost is still searched: the tie-break by rank decides.
        if bound > self.best_cost {
            return;
        }
        let Some(branch) = open.iter().min_by_key(|s| s.count()) else {
            return;
        };
        let mut elems: Vec<usize> = branch.ones_iter().collect();
        elems.sort_by_key(|&e| {
            (
                (self.cost)(e),
                (self.rank)(e),
                std::cmp::Reverse(self.hits[e]),
                e,
            )
        });
        for e in elems {
            let rest: Vec<&Bits> = open.iter().filter(|s| !s.get(e)).copied().collect();
            chosen.set(e, true);
            self.descend(chosen, spent + (self.cost)(e), &rest);
            chosen.set(e, false);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::min_hitting_set;
    use crate::ir::Bits;

    #[test]
    fn hitting_set_is_minimum_not_greedy() {
        // After dropping the superset {0,1,3}, greedy takes 0 (ties go
        // low) and then needs 1 and 2; {1, 2} alone meets every set.
        let n = 6;
        let sets: Vec<Bits> = [
            vec![0, 1],
            vec![0, 2],
            vec![0, 3, 1],
            vec![1, 4],
            vec![2, 5],
        ]
        .iter()
        .map(|v| Bits::from_indices(n, v.iter().copied()))
        .collect();
        let h = min_hitting_set(&sets, n, &|_| 1, &|_| 0);
        assert_eq!(h.ones_iter().collect::<Vec<_>>(), vec![1, 2]);
        assert!(min_hitting_set(&[], n, &|_| 1, &|_| 0).none());
        // Equal covers: the lower rank wins.
        let sets = vec![Bits::from_indices(n, [0, 3])];
        let h = min_hitting_set(&sets, n, &|_| 1, &|e| if e == 3 { 0 } else { 5 });
        assert_eq!(h.ones_iter().collect::<Vec<_>>(), vec![3]);
    }
}
