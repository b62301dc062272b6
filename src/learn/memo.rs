//! A memo of refinement results that lasts from one episode to the next.
//!
//! What it is for: the reference refines every learned skill at the end of
//! every episode, and almost every one of those refinements reads exactly
//! what the previous one read and so decides the same. This memo keeps, per
//! learned copy, the outcome of its last refinement together with what that
//! refinement could have read, and drops it as soon as any of that changes;
//! [`crate::learn::curriculum::refine_all_memo`] then skips the refinement
//! and reports the kept outcome.
//!
//! What it must never do: skip a refinement whose result could differ, or
//! one that would have drawn randomness. It is therefore only switched on
//! for a condition model whose answers are pure (no draws) and fixed for
//! the whole run ([`crate::library::Reuse::Fixed`]: known conditions).
//! Learners refine live every time, as before.
//!
//! What a refinement of copy `x` reads (`learn/refine.rs`): `x`'s origin,
//! key, trajectories (and effect, for a copy outside the index); for each
//! step of its shortest trajectory, the step's facts; the index list under
//! each literal of the graph nodes it tries as seeds (at most the literals
//! of the steps' effects; fewer when tight refinement pruned the graph:
//! the refinement reports them, [`RefineCache::read_keys`]); for every
//! composite in those lists, whether it is settled, its effect, and —
//! through its plan, recursively — flattened lengths, composed effects and
//! conditions. So the dependencies recorded are: those index lists, and
//! every composite reachable from their members (and from composite steps)
//! through plans. What a refinement reads follows from what it read before,
//! so while none of it changes, it reads the same again.
//! It does not read its own refined plan or effect (a learned copy is
//! always under a key, and candidates exclude it), so its own refinement
//! changing them does not invalidate it; it does invalidate every other
//! refinement that read it.
//!
//! A composite "changes" when its plan, effect, settledness, trajectories
//! or index membership change. The two places that change learned
//! composites during training report to the memo: skill learning
//! (`learn_from_episode`: a new copy is appended to its key's list, or
//! trajectories are added to existing copies) and refinement itself (a
//! refined plan set or dropped, an effect rewritten, a copy taken out of the
//! index). Outcomes that came from a `FactsError` are never kept (their
//! work budget depends on what was memoised), nor are removals (the copy
//! leaves the index and is not visited again).

use crate::ir::hash::FastMap;
use crate::ir::{Cube, Domain, VarId};
use crate::learn::refine::{RefineCache, RefineOutcome};
use crate::library::{
    CompositeId, CompositeSkill, ConditionModel, LearnOutcome, Origin, SkillLibrary, SkillRef,
};
use std::collections::BTreeSet;

/// A dependent: a composite and the stamp its kept outcome had when it
/// registered (a stale entry, from an outcome since dropped or replaced,
/// has an older stamp and is ignored). The composite is stored as a `u32`
/// (see [`RefineMemo::record`]): the lists hold one entry per dependency
/// of every kept outcome, the memo's bulk.
type Dependent = (u32, u32);

/// See the module documentation.
#[derive(Debug, Default)]
pub struct RefineMemo {
    enabled: bool,
    /// Per composite: the outcome of its last refinement, while valid.
    kept: Vec<Option<RefineOutcome>>,
    /// Per composite: bumped whenever its kept outcome is dropped or
    /// replaced.
    stamp: Vec<u32>,
    /// Per composite: the kept outcomes that read its plan (it is reachable
    /// through plans from a settled member of a list they read). A map, not
    /// a list per id: few composites are ever read this way (settled ones
    /// and the steps of their plans), and most ids are copies retired
    /// unread. Only looked up, never iterated.
    by_plan: FastMap<CompositeId, Vec<Dependent>>,
    /// Per index key (slot `2 * var + value`): the kept outcomes that read
    /// its list (which members are settled, and their plans and effects).
    by_key: Vec<Vec<Dependent>>,
    /// Scratch for the reachability walk: `seen[c] == mark` when visited.
    seen: Vec<u32>,
    mark: u32,
    /// Refinements skipped, for benchmarks and tests.
    pub skipped: usize,
    /// Facts about the library's plans (`refine::RefineCache`), kept from
    /// one refinement pass to the next while `enabled` (the condition
    /// model is pure and fixed, so only plan changes invalidate them, and
    /// both places that change plans report here or to the cache).
    facts: RefineCache,
    /// Off switch for comparisons: a fresh cache every pass that forgets
    /// everything on any plan change (the trainer's earlier behaviour).
    clear_facts: bool,
    /// Off switch for comparisons: every refinement from a cache of its
    /// own (no graph, fact or readiness kept from another refinement) and
    /// no promise that a copy is unnamed ([`RefineMemo::unnamed`]).
    fresh_caches: bool,
    /// Composites from this id on were made during this training (see
    /// [`RefineMemo::begin`]); earlier ones are never retired.
    first_new: Option<CompositeId>,
    /// Per composite: a refinement in this training once kept a refined
    /// plan for it, so other plans may name it.
    ever_settled: Vec<bool>,
    /// The learned copies in the index whose outcome is not kept, by
    /// (index key position, id): exactly the copies a pass refines live,
    /// in the order it meets them (see [`RefineMemo::sync`]).
    pending: BTreeSet<(usize, CompositeId)>,
    /// Composites [`RefineMemo::sync`] has looked at (ids below this).
    synced: usize,
    /// Kept outcomes dropped since the last [`RefineMemo::take_dropped`],
    /// with the outcome each had.
    dropped: Vec<(CompositeId, RefineOutcome)>,
    /// How many kept outcomes there are of each kind
    /// ([`RefineOutcome::slot`]).
    kept_count: [usize; 4],
}

/// What other refinements can see of a composite: whether it is settled
/// (refined, or hand-written: only those are candidates), its plan and,
/// when it is settled, its stated effect. An unsettled composite's effect
/// is read by no other refinement, and [`RefineMemo::refined`] compares
/// effects only when the composite is settled before and after (otherwise
/// settledness alone decides), so it is not copied: it is a cube over
/// every variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Visible {
    settled: bool,
    plan: Vec<SkillRef>,
    effect: Option<Cube>,
}

impl Visible {
    /// What others see of `c` now (`None`: no such composite).
    pub fn of(library: &SkillLibrary, c: CompositeId) -> Option<Visible> {
        let k = library.composites.get(c)?;
        let settled = is_settled(k);
        Some(Visible {
            settled,
            plan: k.plan().to_vec(),
            effect: settled.then(|| k.effect.clone()),
        })
    }
}

/// Refinement's "settled" (`refine::indexed_under`): only these may
/// replace nodes.
fn is_settled(k: &CompositeSkill) -> bool {
    k.refined.is_some() || matches!(k.origin, Origin::Written(_))
}

/// Append `me` to a list of dependents. When the list is full, its stale
/// entries (whose composite's stamp has moved on: their outcome was since
/// dropped or replaced, and [`RefineMemo::drop_all`] would skip them) are
/// removed first, and its capacity is kept within a constant factor of
/// what is left: otherwise a list read by every refinement of a long run
/// (a common sub-skill's plan, a busy key) keeps one entry per refinement
/// ever recorded. Only skipped entries go, so nothing that is dropped
/// changes. Amortised constant time: after a compaction at least half the
/// capacity is free.
fn push_dependent(list: &mut Vec<Dependent>, me: Dependent, stamp: &[u32]) {
    if list.len() == list.capacity() && list.len() >= 8 {
        list.retain(|&(d, st)| stamp.get(d as usize) == Some(&st));
        let cap = list.capacity();
        if 2 * list.len() > cap {
            list.reserve(cap);
        } else if 4 * list.len() < cap {
            list.shrink_to(2 * list.len().max(4));
        }
    }
    list.push(me);
}

fn slot(k: (usize, bool)) -> usize {
    2 * k.0 + usize::from(k.1)
}

impl RefineMemo {
    /// A memo that keeps outcomes when `model` allows it (see the module
    /// documentation), else one that never does.
    pub fn for_model(model: &dyn ConditionModel) -> RefineMemo {
        RefineMemo::new(model.reuse() >= crate::library::Reuse::Fixed)
    }

    /// A memo that keeps outcomes only if `enabled`.
    pub fn new(enabled: bool) -> RefineMemo {
        RefineMemo {
            enabled,
            ..RefineMemo::default()
        }
    }

    pub fn enabled(&self) -> bool {
        self.enabled
    }

    /// Forget the facts cache between passes and clear it on every plan
    /// change, as the trainer did before precise invalidation (`true`);
    /// results are the same either way, which tests check.
    pub(crate) fn with_cleared_facts(mut self, clear: bool) -> RefineMemo {
        self.clear_facts = clear;
        self
    }

    /// Refine every copy from a cache of its own, promising nothing about
    /// names (`true`), as a reference for what the caches kept between
    /// refinements must not change; tests compare.
    pub(crate) fn with_fresh_caches(mut self, fresh: bool) -> RefineMemo {
        self.fresh_caches = fresh;
        self
    }

    pub(crate) fn fresh_caches(&self) -> bool {
        self.fresh_caches
    }

    /// Training starts on `library`: the composites it already has may be
    /// settled, or named by plans, from before.
    pub fn begin(&mut self, library: &SkillLibrary) {
        self.first_new.get_or_insert(library.composites.len());
    }

    /// The outcome of refining `c` live. A copy made during this training
    /// that refinement removed from the index without ever having been
    /// settled can never be reached again: the index no longer holds it,
    /// and only settled composites become steps of other plans (refined
    /// plans name candidates, which are settled; learned trajectories are
    /// primitive steps). It is retired
    /// ([`crate::library::Composites::retire`]): its slot frees the skill
    /// — most of what the library holds, since most copies end this way —
    /// and reads as a skill with no effect, trajectory, plan or key.
    /// Returns whether it was retired (its plan changed).
    pub fn after_refinement(
        &mut self,
        library: &mut SkillLibrary,
        c: CompositeId,
        outcome: RefineOutcome,
    ) -> bool {
        if c >= self.ever_settled.len() {
            self.ever_settled.resize(c + 1, false);
        }
        match outcome {
            RefineOutcome::Refined => self.ever_settled[c] = true,
            RefineOutcome::Removed
                if self.first_new.is_some_and(|f| c >= f) && !self.ever_settled[c] =>
            {
                if let Some(k) = library.composites.get(c) {
                    debug_assert!(k.refined.is_none() && k.origin == Origin::Learned);
                    library.composites.retire(c);
                    return true;
                }
            }
            _ => {}
        }
        false
    }

    /// Whether no plan of `library` can name `c`: a copy made during this
    /// training that no refinement ever settled (plans name only settled
    /// composites and primitives; plans from before training name only
    /// older composites). See [`RefineCache::set_unnamed`].
    pub fn unnamed(&self, c: CompositeId) -> bool {
        !self.fresh_caches
            && self.first_new.is_some_and(|f| c >= f)
            && !self.ever_settled.get(c).copied().unwrap_or(false)
    }

    /// The refinement cache a pass starts from.
    pub fn take_facts(&mut self) -> RefineCache {
        if self.clear_facts {
            RefineCache::clear_on_change()
        } else if self.enabled {
            std::mem::take(&mut self.facts)
        } else {
            RefineCache::default()
        }
    }

    /// The refinement cache at the end of a pass, kept for the next one
    /// when allowed.
    pub fn keep_facts(&mut self, facts: RefineCache) {
        if self.enabled && !self.clear_facts {
            self.facts = facts;
        }
    }

    fn grow(&mut self, c: CompositeId) {
        if c >= self.kept.len() {
            self.kept.resize(c + 1, None);
            self.stamp.resize(c + 1, 0);
            self.seen.resize(c + 1, 0);
        }
    }

    /// The kept outcome of refining `c`, if nothing it read has changed.
    pub fn lookup(&self, c: CompositeId) -> Option<RefineOutcome> {
        if !self.enabled {
            return None;
        }
        self.kept.get(c).copied().flatten()
    }

    /// Drop `c`'s kept outcome.
    fn drop_kept(&mut self, c: CompositeId) {
        self.grow(c);
        if let Some(outcome) = self.kept[c].take() {
            self.stamp[c] = self.stamp[c].wrapping_add(1);
            self.kept_count[outcome.slot()] -= 1;
            self.dropped.push((c, outcome));
        }
    }

    fn drop_plan_readers(&mut self, c: CompositeId) {
        self.grow(c);
        let list = self.by_plan.remove(&c).unwrap_or_default();
        self.drop_all(list);
    }

    fn drop_list_readers(&mut self, library: &SkillLibrary, c: CompositeId) {
        if let Some(k) = library.composites.get(c).and_then(|s| s.key) {
            if let Some(list) = self.by_key.get_mut(slot(k)).map(std::mem::take) {
                self.drop_all(list);
            }
        }
    }

    fn drop_all(&mut self, list: Vec<Dependent>) {
        for (d, st) in list {
            let d = d as usize;
            if self.stamp.get(d) == Some(&st) {
                self.drop_kept(d);
            }
        }
    }

    /// `c` was refined (live): `before` is what others saw of it before,
    /// `removed` whether the refinement took it out of the index. Drops the
    /// kept outcomes that read what changed; `c`'s own is not among them
    /// (a refinement does not read its own refined plan or effect, and
    /// candidates never expand to the skill being refined).
    pub fn refined(
        &mut self,
        library: &SkillLibrary,
        c: CompositeId,
        before: &Visible,
        removed: bool,
    ) {
        if !self.enabled {
            return;
        }
        let after = Visible::of(library, c);
        let (plan_changed, seen_changed) = match &after {
            Some(a) => (
                a.plan != before.plan,
                (a.settled || before.settled) && a != before,
            ),
            None => (true, true),
        };
        // The kept outcome of `c` (if any) must survive: take it out while
        // dropping readers (`c` may read itself through another plan only
        // in a way that stops at it, see `refine::SkillFacts::uses`).
        self.grow(c);
        let own = self.kept[c].take();
        if plan_changed {
            self.drop_plan_readers(c);
        }
        if seen_changed || (removed && before.settled) {
            self.drop_list_readers(library, c);
        }
        self.kept[c] = own;
    }

    /// What skill learning did to the library. A new copy is appended to
    /// its key's list unsettled, which no refinement reads; trajectories
    /// added to an existing copy change its own inputs, its plan if it is
    /// not refined, and its effect (seen by list readers) if it is settled.
    pub fn learned(&mut self, library: &SkillLibrary, outcome: &LearnOutcome) {
        if !self.enabled {
            return;
        }
        match outcome {
            LearnOutcome::Nothing | LearnOutcome::NewSkill(_) => {}
            LearnOutcome::AddedTo(ids) => {
                for &c in ids {
                    // Its shortest trajectory (its plan, if unrefined) may
                    // have changed.
                    self.facts.plan_changed(c);
                    self.drop_kept(c);
                    let settled = library.composites.get(c).is_some_and(is_settled);
                    if !settled || library.composites[c].refined.is_none() {
                        self.drop_plan_readers(c);
                    }
                    if settled {
                        self.drop_list_readers(library, c);
                    }
                }
            }
        }
    }

    /// Keep `outcome` as the result of refining `c` in `library` as it is
    /// now (after the refinement was applied), with what it read.
    pub fn record(
        &mut self,
        library: &SkillLibrary,
        domain: &Domain,
        c: CompositeId,
        outcome: RefineOutcome,
        read_keys: &[(VarId, bool)],
    ) {
        if !self.enabled || outcome == RefineOutcome::Removed {
            return;
        }
        let Some(skill) = library.composites.get(c) else {
            return;
        };
        // Not keeping an outcome is always correct (it is refined live
        // next time): a library too large for `u32` ids keeps none.
        let Ok(short) = u32::try_from(c) else {
            return;
        };
        self.grow(c);
        self.stamp[c] = self.stamp[c].wrapping_add(1);
        let me = (short, self.stamp[c]);
        self.mark = self.mark.wrapping_add(1);
        if self.mark == 0 {
            self.seen.iter_mut().for_each(|s| *s = 0);
            self.mark = 1;
        }
        let mark = self.mark;
        // `c`'s own plan is not read by its refinement (candidates never
        // expand to it, and `uses` stops at it).
        self.seen[c] = mark;
        let mut todo: Vec<CompositeId> = Vec::new();
        let steps = skill
            .shortest_trajectory()
            .map_or(&[][..], |t| &t.steps[..]);
        let n = domain.num_vars();
        if self.by_key.len() < 2 * n {
            self.by_key.resize_with(2 * n, Vec::new);
        }
        // The index lists the refinement read (`RefineCache::read_keys`:
        // those under the literals of the graph's nodes it looked at as
        // seeds, fewer than the trajectory's when the graph was pruned),
        // then the settled members of each. Only the set of what is reached
        // matters: every dependency is registered once, whatever the order.
        for &step in steps {
            if let SkillRef::Composite(s) = step {
                todo.push(s);
            }
        }
        let mut keys: Vec<usize> = read_keys.iter().map(|&k| slot(k)).collect();
        keys.sort_unstable();
        keys.dedup();
        for &k in &keys {
            for &r in library.skills_under((k / 2, k % 2 == 1)) {
                if let SkillRef::Composite(m) = r {
                    // An unsettled member is looked at for that alone
                    // (the list reader sees it become settled).
                    if library.composites.get(m).is_some_and(is_settled) {
                        todo.push(m);
                    }
                }
            }
        }
        for k in keys {
            if let Some(list) = self.by_key.get_mut(k) {
                push_dependent(list, me, &self.stamp);
            }
        }
        while let Some(m) = todo.pop() {
            self.grow(m);
            if self.seen[m] == mark {
                continue;
            }
            self.seen[m] = mark;
            push_dependent(self.by_plan.entry(m).or_default(), me, &self.stamp);
            if let Some(k) = library.composites.get(m) {
                for &r in k.plan() {
                    if let SkillRef::Composite(x) = r {
                        todo.push(x);
                    }
                }
            }
        }
        if self.kept[c].replace(outcome).is_none() {
            self.kept_count[outcome.slot()] += 1;
        }
    }

    /// Where `c` is met by a pass: its index key's position, then its id
    /// (an index list holds its composites in id order: each is appended
    /// when it is made). `None` outside the index.
    pub fn position(library: &SkillLibrary, c: CompositeId) -> Option<(usize, CompositeId)> {
        let k = library.composites.get(c)?.key?;
        Some((library.key_position(k)?, c))
    }

    /// Bring [`RefineMemo::pending`] up to date before a pass: the copies
    /// made since the last pass (or, for a new memo, every learned copy in
    /// the index), and the copies whose kept outcome was dropped since.
    pub fn sync(&mut self, library: &SkillLibrary) {
        for c in self.synced..library.composites.len() {
            let k = &library.composites[c];
            if k.origin != Origin::Learned || self.lookup(c).is_some() {
                continue;
            }
            let me = SkillRef::Composite(c);
            let in_index = k
                .key
                .is_some_and(|key| library.skills_under(key).iter().rev().any(|&r| r == me));
            if let (true, Some(at)) = (in_index, RefineMemo::position(library, c)) {
                self.pending.insert(at);
            }
        }
        self.synced = library.composites.len();
        self.take_dropped(library);
    }

    /// The kept outcomes dropped since last asked, each with the outcome
    /// it had; their copies are pending again.
    pub fn take_dropped(&mut self, library: &SkillLibrary) -> Vec<(CompositeId, RefineOutcome)> {
        let dropped = std::mem::take(&mut self.dropped);
        for &(c, _) in &dropped {
            if let Some(at) = RefineMemo::position(library, c) {
                self.pending.insert(at);
            }
        }
        dropped
    }

    /// The first pending copy after `after` (from the start: `None`).
    pub fn next_pending(
        &self,
        after: Option<(usize, CompositeId)>,
    ) -> Option<(usize, CompositeId)> {
        match after {
            None => self.pending.first().copied(),
            Some(a) => self
                .pending
                .range((std::ops::Bound::Excluded(a), std::ops::Bound::Unbounded))
                .next()
                .copied(),
        }
    }

    /// The pass refined the pending copy at `at` live: it stops being
    /// pending once its outcome is kept or it left the index.
    pub fn visited(&mut self, at: (usize, CompositeId), outcome: RefineOutcome) {
        if outcome == RefineOutcome::Removed || self.lookup(at.1).is_some() {
            self.pending.remove(&at);
        }
    }

    /// How many kept outcomes there are of each kind.
    pub fn kept_counts(&self) -> [usize; 4] {
        self.kept_count
    }
}
