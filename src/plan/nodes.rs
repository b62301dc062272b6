//! The search's node table: each state it has generated, its parent and
//! the step that led there, its cost so far, and a lookup from state to
//! node.
//!
//! What it is for: an expansion at 100,000 variables has thousands of
//! successors, and copying and hashing each 12.5 kB state was most of a
//! search once estimates stopped being (the search estimates few of them
//! past its budget). Here a successor's hash is its parent's, changed in
//! the words its step writes (a sum over nonzero words, so it follows the
//! words written and nothing else), and its state is made from its
//! parent's only when something reads it.
//!
//! What it must never do: merge two different states (a lookup that
//! matches the hash compares the states), or iterate the lookup (it is a
//! hash map: lookups only).

use crate::ir::hash::{mix, FastMap};
use crate::ir::{EffectWords, SkillId, State};

const NONE: u32 = u32::MAX;

/// See the module documentation.
pub(super) struct Nodes {
    /// `None` until read: then the parent's state with the step applied.
    states: Vec<Option<State>>,
    /// Parent node and the skill that led here (`NONE` for the start).
    pub parent: Vec<(u32, SkillId)>,
    /// The effect of the step that led here, as an index into the caller's
    /// list of effects.
    via: Vec<u32>,
    /// Cost of the best path found to each node.
    pub g: Vec<u32>,
    hash: Vec<u64>,
    /// Hash → the latest node with it; earlier nodes with the same hash
    /// follow through `same`.
    seen: FastMap<u64, u32>,
    same: Vec<u32>,
}

fn word_key(i: usize, w: u64) -> u64 {
    if w == 0 {
        0
    } else {
        mix(i as u64 + 1, w)
    }
}

fn state_hash(s: &State) -> u64 {
    s.nonzero_words()
        .fold(0u64, |h, (i, w)| h.wrapping_add(word_key(i, w)))
}

/// Word `i` of `s` after `effect`.
fn word_after(s: &State, effect: &EffectWords, i: usize) -> u64 {
    let w = s.word(i);
    match effect.words().iter().find(|&&(j, _, _)| j == i) {
        Some(&(_, set, clear)) => (w | set) & !clear,
        None => w,
    }
}

/// What [`Nodes::reach`] found.
pub(super) enum Reached {
    /// A state seen before, at this node.
    Seen(u32),
    /// A new node.
    New(u32),
}

impl Nodes {
    pub fn new(start: &State) -> Nodes {
        let h = state_hash(start);
        let mut seen = FastMap::default();
        seen.insert(h, 0);
        Nodes {
            states: vec![Some(start.clone())],
            parent: vec![(NONE, 0)],
            via: vec![NONE],
            g: vec![0],
            hash: vec![h],
            seen,
            same: vec![NONE],
        }
    }

    /// [`Nodes::new`] in place: every table emptied, their memory kept
    /// (a learning agent searches on most steps, and growing the lookup
    /// again each time was a twentieth of a run at 1,000 variables).
    pub fn reset(&mut self, start: &State) {
        let h = state_hash(start);
        self.states.clear();
        self.parent.clear();
        self.via.clear();
        self.g.clear();
        self.hash.clear();
        self.seen.clear();
        self.same.clear();
        self.states.push(Some(start.clone()));
        self.parent.push((NONE, 0));
        self.via.push(NONE);
        self.g.push(0);
        self.hash.push(h);
        self.seen.insert(h, 0);
        self.same.push(NONE);
    }

    pub fn len(&self) -> usize {
        self.g.len()
    }

    /// Node `k`'s state (made now from its parent's if not yet).
    pub fn state(&mut self, k: usize, effects: &[EffectWords]) -> &State {
        if self.states[k].is_none() {
            let p = self.parent[k].0 as usize;
            let mut s = self.state(p, effects).clone();
            effects[self.via[k] as usize].apply(&mut s);
            self.states[k] = Some(s);
        }
        self.states[k].as_ref().expect("made above")
    }

    /// Whether `cube_words` (the goal's `(word, mask, values)`) holds in
    /// node `k`'s state after `effect`, reading only those words.
    pub fn holds_after(
        &mut self,
        k: usize,
        effects: &[EffectWords],
        step: usize,
        cube_words: &[(usize, u64, u64)],
    ) -> bool {
        let s = self.state(k, effects);
        let e = &effects[step];
        cube_words
            .iter()
            .all(|&(i, m, v)| (word_after(s, e, i) ^ v) & m == 0)
    }

    /// The node of the state effect `step` leads to from node `from`
    /// (already made: it is being expanded), new or seen before; a new one
    /// records `from`, `id` and `g`.
    pub fn reach(
        &mut self,
        from: usize,
        effects: &[EffectWords],
        step: usize,
        id: SkillId,
        g: u32,
    ) -> Reached {
        let e = &effects[step];
        let h0 = self.hash[from];
        let h = {
            let s = self.state(from, effects);
            e.words().iter().fold(h0, |h, &(i, set, clear)| {
                let old = s.word(i);
                let new = (old | set) & !clear;
                h.wrapping_sub(word_key(i, old))
                    .wrapping_add(word_key(i, new))
            })
        };
        let head = self.seen.get(&h).copied().unwrap_or(NONE);
        let mut next: Option<State> = None;
        if head != NONE {
            // The hash matches: compare the states themselves.
            let mut s = self.state(from, effects).clone();
            e.apply(&mut s);
            let mut at = head;
            while at != NONE {
                let k = at as usize;
                if *self.state(k, effects) == s {
                    return Reached::Seen(at);
                }
                at = self.same[k];
            }
            next = Some(s);
        }
        let k = self.len() as u32;
        self.states.push(next);
        self.parent.push((from as u32, id));
        self.via.push(step as u32);
        self.g.push(g);
        self.hash.push(h);
        self.same.push(head);
        self.seen.insert(h, k);
        Reached::New(k)
    }

    /// Which effect (position in the caller's list) led to node `k` (the
    /// start: none, `usize::MAX`).
    pub fn via(&self, k: usize) -> usize {
        match self.via[k] {
            NONE => usize::MAX,
            v => v as usize,
        }
    }

    /// A better path reached node `k`: from `from` by `step` (skill `id`).
    pub fn improve(&mut self, k: usize, from: usize, step: usize, id: SkillId, g: u32) {
        // The state stays what it is (made, or to be made from the new
        // parent: the same state).
        self.parent[k] = (from as u32, id);
        self.via[k] = step as u32;
        self.g[k] = g;
    }
}
