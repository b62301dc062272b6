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
    solve(sets, universe, cost, rank).0
}

/// [`min_hitting_set`] and the nodes its search entered.
fn solve(
    sets: &[Bits],
    universe: usize,
    cost: &dyn Fn(usize) -> u32,
    rank: &dyn Fn(usize) -> usize,
) -> (Bits, usize) {
    let mut sorted: Vec<&Bits> = sets.iter().filter(|s| s.any()).collect();
    // Stable, as `sort_by_key`: each count taken once.
    sorted.sort_by_cached_key(|s| s.count());
    let mut minimal: Vec<&Bits> = Vec::new();
    // Each minimal set's lowest element: a set without it does not hold
    // it (one bit read before the subset test, which was most of
    // `observe`'s hitting sets at 1,000 variables: hundreds of violations
    // against tens of minimal sets).
    let mut lowest: Vec<usize> = Vec::new();
    for s in sorted {
        if !minimal
            .iter()
            .zip(&lowest)
            .any(|(m, &e)| s.get(e) && m.is_subset(s))
        {
            lowest.push(s.ones_iter().next().unwrap_or(0));
            minimal.push(s);
        }
    }
    if minimal.is_empty() {
        return (Bits::zeros(universe), 0);
    }
    let c = Compact::of(&minimal, universe, cost, rank);
    // Greedy: most sets met per unit cost (elements in increasing order,
    // as over the whole universe: those no open set holds are skipped).
    let mut greedy: Vec<u32> = Vec::new();
    let mut open: Vec<u32> = (0..c.sets).map(|i| i as u32).collect();
    let mut count = vec![0usize; c.elems];
    while !open.is_empty() {
        count.iter_mut().for_each(|x| *x = 0);
        for &i in &open {
            for &e in &c.set_elems[i as usize] {
                count[e as usize] += 1;
            }
        }
        let best = (0..c.elems).filter(|&e| count[e] > 0).max_by(|&a, &b| {
            let ra = count[a] as u64 * c.cost[b] as u64;
            let rb = count[b] as u64 * c.cost[a] as u64;
            ra.cmp(&rb).then(c.rank[b].cmp(&c.rank[a])).then(b.cmp(&a))
        });
        let Some(e) = best else { break };
        greedy.push(e as u32);
        open.retain(|&i| !c.has(i, e as u32));
    }
    let mut search = Search {
        c: &c,
        best_cost: greedy.iter().map(|&e| c.cost[e as usize]).sum(),
        best_rank: greedy.iter().map(|&e| c.rank[e as usize]).sum(),
        best: greedy,
        chosen: Vec::new(),
        nodes: 0,
        used: vec![0; c.words],
        stack: (0..c.sets as u32).collect(),
        orders: vec![Vec::new(); c.sets],
    };
    search.descend(0, 0, 0, c.sets);
    let mut out = Bits::zeros(universe);
    for &e in &search.best {
        out.set(c.orig[e as usize], true);
    }
    (out, search.nodes)
}

/// The minimal sets on the elements they hold, renumbered in increasing
/// order (so comparisons by element are unchanged), with what the search
/// asks of each set and element computed once: the search reads a few
/// words per set instead of the whole universe's, and calls no closure.
struct Compact {
    /// Elements (those of some minimal set) and sets.
    elems: usize,
    sets: usize,
    /// Words per set.
    words: usize,
    orig: Vec<usize>,
    cost: Vec<u32>,
    rank: Vec<usize>,
    /// Set `i` at `bits[i * words..(i + 1) * words]`.
    bits: Vec<u64>,
    count: Vec<usize>,
    min_cost: Vec<u32>,
    /// How many minimal sets each element is in (a key of
    /// [`Compact::order`]).
    hits: Vec<usize>,
    /// Each set's elements in increasing order.
    set_elems: Vec<Vec<u32>>,
}

impl Compact {
    fn of(
        minimal: &[&Bits],
        universe: usize,
        cost: &dyn Fn(usize) -> u32,
        rank: &dyn Fn(usize) -> usize,
    ) -> Compact {
        let mut union = Bits::zeros(universe);
        for s in minimal {
            union.or_assign(s);
        }
        let orig: Vec<usize> = union.ones_iter().collect();
        let elems = orig.len();
        let words = elems.div_ceil(64).max(1);
        let mut index = vec![u32::MAX; universe];
        for (c, &e) in orig.iter().enumerate() {
            index[e] = c as u32;
        }
        let costs: Vec<u32> = orig.iter().map(|&e| cost(e)).collect();
        let ranks: Vec<usize> = orig.iter().map(|&e| rank(e)).collect();
        let mut bits = vec![0u64; minimal.len() * words];
        let mut set_elems = Vec::with_capacity(minimal.len());
        let mut hits = vec![0usize; elems];
        for (i, s) in minimal.iter().enumerate() {
            let list: Vec<u32> = s.ones_iter().map(|e| index[e]).collect();
            for &e in &list {
                bits[i * words + e as usize / 64] |= 1u64 << (e % 64);
                hits[e as usize] += 1;
            }
            set_elems.push(list);
        }
        let count = set_elems.iter().map(|l| l.len()).collect();
        let min_cost = set_elems
            .iter()
            .map(|l| l.iter().map(|&e| costs[e as usize]).min().unwrap_or(0))
            .collect();
        Compact {
            elems,
            sets: minimal.len(),
            words,
            orig,
            cost: costs,
            rank: ranks,
            bits,
            count,
            min_cost,
            hits,
            set_elems,
        }
    }

    /// Set `i`'s elements in the order the search tries them: by cost,
    /// rank, most sets met, element. Made only for the sets the search
    /// branches on (sorting every set's hundreds of literals up front was
    /// most of `observe`'s hitting sets at 1,000 variables, issue #21).
    fn order(&self, i: u32) -> Vec<u32> {
        let mut o = self.set_elems[i as usize].clone();
        o.sort_by_key(|&e| {
            let e = e as usize;
            (
                self.cost[e],
                self.rank[e],
                std::cmp::Reverse(self.hits[e]),
                e,
            )
        });
        o
    }

    fn has(&self, set: u32, e: u32) -> bool {
        self.bits[set as usize * self.words + e as usize / 64] >> (e % 64) & 1 == 1
    }

    fn set_words(&self, set: u32) -> &[u64] {
        let i = set as usize * self.words;
        &self.bits[i..i + self.words]
    }
}

struct Search<'a> {
    c: &'a Compact,
    best: Vec<u32>,
    best_cost: u32,
    best_rank: usize,
    /// The elements chosen on the current branch.
    chosen: Vec<u32>,
    nodes: usize,
    /// Scratch for the bound.
    used: Vec<u64>,
    /// The open lists of the current branch, one after another.
    stack: Vec<u32>,
    /// [`Compact::order`] of the sets branched on so far (empty: not yet
    /// made; a minimal set is never empty).
    orders: Vec<Vec<u32>>,
}

impl Search<'_> {
    /// `stack[lo..hi]`: the sets `chosen` does not meet yet, in `sets`
    /// order (a child's are its parent's without those holding the
    /// element added: one bit read per set instead of a scan of every
    /// set). `spent`, `rank`: the cost and total rank of `chosen`.
    fn descend(&mut self, spent: u32, rank: usize, lo: usize, hi: usize) {
        self.nodes += 1;
        if self.nodes > SEARCH_BUDGET {
            return;
        }
        let c = self.c;
        if lo == hi {
            if (spent, rank) < (self.best_cost, self.best_rank) {
                self.best_cost = spent;
                self.best_rank = rank;
                self.best.clone_from(&self.chosen);
            }
            return;
        }
        // Lower bound: pairwise disjoint open sets each need their own
        // element.
        let mut bound = spent;
        self.used.iter_mut().for_each(|w| *w = 0);
        for &i in &self.stack[lo..hi] {
            let s = c.set_words(i);
            if !s.iter().zip(&self.used).any(|(a, b)| a & b != 0) {
                bound += c.min_cost[i as usize];
                for (u, a) in self.used.iter_mut().zip(s) {
                    *u |= a;
                }
            }
        }
        // Equal cost is still searched: the tie-break by rank decides.
        if bound > self.best_cost {
            return;
        }
        // The first open set of the fewest elements.
        let mut branch = self.stack[lo];
        for &i in &self.stack[lo + 1..hi] {
            if c.count[i as usize] < c.count[branch as usize] {
                branch = i;
            }
        }
        // Taken out while its children are searched: the branch set is met
        // by each of them, so no node below branches on it again.
        let mut order = std::mem::take(&mut self.orders[branch as usize]);
        if order.is_empty() {
            order = c.order(branch);
        }
        for &e in &order {
            for j in lo..hi {
                let i = self.stack[j];
                if !c.has(i, e) {
                    self.stack.push(i);
                }
            }
            let end = self.stack.len();
            self.chosen.push(e);
            self.descend(
                spent + c.cost[e as usize],
                rank + c.rank[e as usize],
                hi,
                end,
            );
            self.chosen.pop();
            self.stack.truncate(hi);
        }
        self.orders[branch as usize] = order;
    }
}

#[cfg(test)]
mod reference {
    //! The search as it was before [`Compact`] (issue #21, session 11):
    //! the same answers, on the whole universe's words.
    use super::SEARCH_BUDGET;
    use crate::ir::Bits;

    pub(super) fn min_hitting_set_reference(
        sets: &[Bits],
        universe: usize,
        cost: &dyn Fn(usize) -> u32,
        rank: &dyn Fn(usize) -> usize,
    ) -> (Bits, usize) {
        let mut sorted: Vec<&Bits> = sets.iter().filter(|s| s.any()).collect();
        sorted.sort_by_key(|s| s.count());
        let mut minimal: Vec<Bits> = Vec::new();
        for s in sorted {
            if !minimal.iter().any(|m| m.is_subset(s)) {
                minimal.push(s.clone());
            }
        }
        if minimal.is_empty() {
            return (Bits::zeros(universe), 0);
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
        let mut search = RefSearch {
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
        (search.best, search.nodes)
    }

    struct RefSearch<'a> {
        hits: &'a [usize],
        cost: &'a dyn Fn(usize) -> u32,
        rank: &'a dyn Fn(usize) -> usize,
        best: Bits,
        best_cost: u32,
        best_rank: usize,
        nodes: usize,
    }

    impl RefSearch<'_> {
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
}

#[cfg(test)]
mod tests {
    use super::{min_hitting_set, reference, solve, SEARCH_BUDGET};
    use crate::ir::Bits;
    use rand::{Rng, SeedableRng};

    type Cost<'a> = dyn Fn(usize) -> u32 + 'a;
    type Rank<'a> = dyn Fn(usize) -> usize + 'a;

    /// The compact search against the one it replaced, on random set
    /// systems from a few elements to a 2,000-literal universe, with the
    /// version space's costs and ranks and with ties everywhere (equal
    /// costs, equal ranks): the same hitting set after the same number of
    /// nodes, also where the node budget cuts the search short.
    #[test]
    fn the_compact_search_is_the_reference_search() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(21);
        let mut cut = 0;
        for case in 0..600 {
            let universe = [6, 70, 130, 2000][case % 4];
            let sets_n = rng.gen_range(0..40);
            let width = rng.gen_range(1..=universe.min(60));
            let sets: Vec<Bits> = (0..sets_n)
                .map(|_| {
                    let k = rng.gen_range(0..=width);
                    let lo = rng.gen_range(0..universe);
                    let span = rng.gen_range(1..=universe);
                    Bits::from_indices(
                        universe,
                        (0..k).map(|_| (lo + rng.gen_range(0..span)) % universe),
                    )
                })
                .collect();
            let half = universe / 2;
            let ranks: Vec<usize> = (0..universe).map(|_| rng.gen_range(0..4)).collect();
            let costs: Vec<u32> = (0..universe).map(|_| rng.gen_range(1..4)).collect();
            let vs_cost = move |l: usize| if l < half { 2 } else { 3 };
            let kinds: [(&Cost, &Rank); 4] = [
                (&vs_cost, &|l| l),
                (&|_| 1, &|_| 0),
                (&|l| costs[l], &|l| ranks[l]),
                (&|_| 2, &|l| ranks[l]),
            ];
            let (cost, rank) = kinds[case / 4 % 4];
            let (a, na) = solve(&sets, universe, cost, rank);
            let (b, nb) = reference::min_hitting_set_reference(&sets, universe, cost, rank);
            assert_eq!(a, b, "case {case}");
            assert_eq!(na, nb, "case {case}: nodes");
            cut += usize::from(na > SEARCH_BUDGET);
        }
        assert!(cut > 10, "the budget cut {cut} searches only");
    }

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
