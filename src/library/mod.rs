//! The skill library `A` the planner chooses from.
//!
//! What it is for: holding the primitive skills `A⁰` of a domain and every
//! composite skill — hand-written in a domain or library file, or learned
//! from a curriculum — indexed, as the reference does, by single-variable
//! effects `(variable, target value)`, in insertion order so that "prefer
//! the most recently learned" is "prefer the later entry". It also defines
//! what the agent knows about primitive conditions ([`ConditionModel`]):
//! the file's `pre` when conditions are known, a learner otherwise.
//!
//!
//! One file per job: this one holds the library and its effect index (the
//! index is private: it changes only through the methods here and in
//! [`learning`]); [`composites`] the composites store; [`model`] what the
//! agent believes about primitive conditions; [`condition`] composite
//! conditions as the planner asks them; [`facts`] the facts refinement
//! and export derive from plans; [`learning`] how trajectories become
//! skills. Which skill the planner chooses is the planner's
//! (`plan::choice`).
//!
//! What it must never do: know the simulator's truth when conditions are
//! being learned (only a `ConditionModel` answers condition questions), or
//! iterate in hash order (the index is kept in key insertion order).

pub mod composites;
pub mod condition;
pub mod facts;
pub mod learning;
pub mod model;

pub use composites::{CompositeSkill, Composites, Origin, Trajectory};
pub use condition::{ConditionMemo, MAX_DEPTH};
pub use learning::LearnOutcome;
pub use model::{Certainty, ConditionModel, ConditionSummary, KnownConditions, Reuse};

use crate::ir::{Cube, CubeWords, Domain, EffectWords, SkillId, State, VarId};
use serde::Serialize;
use std::collections::BTreeMap;
use std::sync::Arc;

/// Index of a composite in [`SkillLibrary::composites`].
pub type CompositeId = usize;

/// What a library holds ([`SkillLibrary::held`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Held {
    /// Distinct trajectories.
    pub trajectories: usize,
    /// Steps of the distinct trajectories and of the refined plans.
    pub steps: usize,
}

/// A skill the planner can put in a plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub enum SkillRef {
    /// A primitive skill of the domain, by its [`SkillId`].
    Primitive(SkillId),
    /// A composite (written or learned) skill of the library.
    Composite(CompositeId),
}

/// The skills the planner may use, and the effect index over them.
#[derive(Debug, Clone, Default, Serialize)]
pub struct SkillLibrary {
    pub composites: Composites,
    /// The index keys in the order they were first inserted: the
    /// reference's dict order, which decides ties in the closest-skill
    /// choice and what the random skill draw indexes.
    keys: Vec<(VarId, bool)>,
    /// Position of each key in `keys`, at `2 * var + value` (`usize::MAX`
    /// when absent): a lookup without hashing on the planner's hot path.
    key_pos: Vec<usize>,
    /// The effect index: per key of `keys` (same position), the skills
    /// with that unit effect `(variable, target value)`, in insertion
    /// order. Primitives are inserted first, at construction. By position
    /// rather than in a map by key: the random skill draw and the
    /// closest-skill choice look a list up per candidate key, and at
    /// 100,000 keys a B-tree's search was half of a random draw (issue
    /// #21, ninth session).
    ///
    /// A list's first skill is kept inline (a list of one, the primitive
    /// alone, is common at 100,000 variables, and the random draw after
    /// every failed step reads one list: one cache miss fewer; the same
    /// 24 bytes as a `Vec`).
    lists: Vec<smallvec::SmallVec<[SkillRef; 1]>>,
    /// The lengths of `lists` (by key position) as a Fenwick tree, so the
    /// random skill draw's fallback, "the i-th skill of all lists in key
    /// order", is found without collecting every list (at 100,000 keys,
    /// many of them emptied by removals, collecting them was most of a
    /// random draw: issue #21, eleventh session).
    #[serde(skip)]
    list_lengths: Fenwick,
    /// Each domain skill's effect as a cube (primitives; empty for
    /// composites), so the planner never rebuilds one.
    primitive_effects: Vec<Cube>,
    /// The same effects as [`CubeWords`]: the executor asks whether one
    /// holds several times per step (dropping satisfied plan elements,
    /// judging success), and an effect touches a word or two of the
    /// state's many. Never changes after construction, so clones share it.
    #[serde(skip)]
    primitive_effect_words: std::sync::Arc<[CubeWords]>,
    /// Each primitive's effect itself (set, then clear) as words, for
    /// replaying a trajectory step by step (refinement's graphs).
    #[serde(skip)]
    primitive_effect_changes: std::sync::Arc<[EffectWords]>,
    /// Each primitive's stated effect as a shared sparse cube (a
    /// refinement graph node's effect), made on first use: it never
    /// changes, so one allocation per primitive for the run instead of one
    /// per primitive and refinement pass (a learner's passes each start a
    /// fresh facts cache). Shared by clones.
    #[serde(skip)]
    primitive_effect_cubes: std::sync::Arc<[std::sync::OnceLock<Arc<crate::ir::SparseCube>>]>,
    /// The composite copy that the domain's written composite `SkillId`
    /// maps to in plans (its master copy).
    written: BTreeMap<SkillId, CompositeId>,
    num_vars: usize,
    /// Option `--tight-refinement` (not the reference's behaviour): in
    /// refinement, a learned skill may replace a group of steps only when
    /// its flattened plan is no longer than theirs, so a replacement never
    /// brings in work (side effects) the trajectory did not do.
    pub tight_refinement: bool,
    /// Option `--normal-form` (not the reference's behaviour): a refined
    /// plan is put in normal form (`learn::refine::normal`): idle steps
    /// dropped, commuting steps in canonical order. Not saved in a
    /// checkpoint (the trainer sets it from its configuration, as every
    /// checkpoint before the option was made without it).
    #[serde(skip)]
    pub normal_form: bool,
    /// Option `--choice keyed` (not the reference's behaviour): a random
    /// skill is the candidate of lowest score under one draw, each
    /// candidate scored by its name (a composite by its flattened plan's
    /// names), instead of the candidate at a drawn index. Adding an
    /// unrelated skill or variable then changes no other choice.
    pub keyed_choice: bool,
    /// FNV-1a of each domain skill's name (by `SkillId`) and each
    /// variable's name: the identities keyed choice scores.
    #[serde(skip)]
    name_keys: Arc<[u64]>,
    #[serde(skip)]
    var_keys: Arc<[u64]>,
    /// The start state of the trajectory recorded last, for the next one
    /// to share when it starts from the same state ([`Trajectory::start`]).
    #[serde(skip)]
    last_start: Option<Arc<State>>,
}

impl SkillLibrary {
    /// The library of a domain: its primitive skills first, in skill order,
    /// each under every unit effect it has; then its written composites,
    /// each with its plan as a trajectory from the start state, added under
    /// its intended effect's unit effects with the learned-skill rule (see
    /// [`SkillLibrary::add_composite`]), as the reference adds given skills.
    pub fn from_domain(domain: &Domain) -> SkillLibrary {
        SkillLibrary::build(domain, true)
    }

    /// The primitive skills of a domain only (the flat baseline's library,
    /// and `--no-learn-skills` without written composites).
    pub fn primitives_only(domain: &Domain) -> SkillLibrary {
        SkillLibrary::build(domain, false)
    }

    fn build(domain: &Domain, with_composites: bool) -> SkillLibrary {
        let n = domain.num_vars();
        let mut lib = SkillLibrary {
            composites: Composites::default(),
            keys: Vec::new(),
            key_pos: vec![usize::MAX; 2 * n],
            lists: Vec::new(),
            list_lengths: Fenwick::default(),
            primitive_effects: domain
                .skills
                .iter()
                .map(|s| match s.as_primitive() {
                    Some(p) => p.effect.as_cube(),
                    None => Cube::empty(n),
                })
                .collect(),
            primitive_effect_words: std::sync::Arc::from([]),
            primitive_effect_cubes: domain
                .skills
                .iter()
                .map(|_| std::sync::OnceLock::new())
                .collect(),
            primitive_effect_changes: domain
                .skills
                .iter()
                .map(|s| {
                    s.as_primitive()
                        .map(|p| EffectWords::of(&p.effect))
                        .unwrap_or_default()
                })
                .collect(),
            written: BTreeMap::new(),
            num_vars: n,
            tight_refinement: false,
            normal_form: false,
            keyed_choice: false,
            name_keys: domain
                .skills
                .iter()
                .map(|s| crate::ir::hash::fnv1a64(s.name.as_bytes()))
                .collect(),
            var_keys: domain
                .vars
                .iter()
                .map(|v| crate::ir::hash::fnv1a64(v.as_bytes()))
                .collect(),
            last_start: None,
        };
        lib.primitive_effect_words = lib.primitive_effects.iter().map(CubeWords::of).collect();
        for id in domain.primitives() {
            let lits: Vec<(VarId, bool)> = lib.primitive_effects[id].literals().collect();
            for k in lits {
                lib.push_under(k, SkillRef::Primitive(id));
            }
        }
        for (id, skill) in domain.skills.iter().enumerate() {
            if !with_composites {
                break;
            }
            let Some(c) = skill.as_composite() else {
                continue;
            };
            let steps = c.plan.iter().map(|&p| lib.ref_of(p)).collect();
            // Indexed under what the author says it is for (an exported
            // library states each copy's key), but it behaves like the
            // learned copy it was exported from: its effect is everything
            // its plan does, so "drop steps whose effect already holds"
            // treats it the same after a round trip.
            let keys: Vec<(VarId, bool)> = c.effect().as_cube().literals().collect();
            let master = CompositeSkill {
                name: Some(skill.name.clone()),
                effect: c.derived_effect.as_cube(),
                trajectories: vec![Arc::new(Trajectory {
                    steps,
                    start: lib.shared_start(&domain.start),
                })],
                refined: None,
                origin: Origin::Written(id),
                key: None,
            };
            lib.written.insert(id, lib.composites.len());
            lib.composites.push(master.clone());
            lib.add_composite_under(master, keys);
        }
        lib
    }

    /// What keyed choice scores a skill by: its name's hash, a
    /// composite's the hashes of its flattened plan's names in order.
    pub fn choice_key(&self, r: SkillRef) -> u64 {
        match r {
            SkillRef::Primitive(k) => self.name_keys.get(k).copied().unwrap_or(0),
            SkillRef::Composite(_) => self.flatten(r).iter().fold(0x00c0_ffee, |h, &k| {
                crate::ir::hash::mix(h, self.name_keys.get(k).copied().unwrap_or(0))
            }),
        }
    }

    /// What keyed choice scores an index key by: its variable's name and
    /// target value.
    pub fn key_choice_key(&self, (v, val): (VarId, bool)) -> u64 {
        crate::ir::hash::mix(self.var_keys.get(v).copied().unwrap_or(0), u64::from(val))
    }

    pub fn num_vars(&self) -> usize {
        self.num_vars
    }

    /// How a domain skill appears in plans: a primitive, or the master copy
    /// of a written composite.
    pub fn ref_of(&self, id: SkillId) -> SkillRef {
        match self.written.get(&id) {
            Some(&c) => SkillRef::Composite(c),
            None => SkillRef::Primitive(id),
        }
    }

    /// Put `r` at the end of key `k`'s list (a key not used before goes
    /// last in [`SkillLibrary::keys`]).
    pub fn push_under(&mut self, k: (VarId, bool), r: SkillRef) {
        let slot = 2 * k.0 + usize::from(k.1);
        if self.key_pos[slot] == usize::MAX {
            self.key_pos[slot] = self.keys.len();
            self.keys.push(k);
            self.lists.push(smallvec::SmallVec::new());
            self.list_lengths.push(0);
        }
        let p = self.key_pos[slot];
        self.lists[p].push(r);
        self.list_lengths.add(p, 1);
    }

    /// How many skills all index lists hold together (a skill under two
    /// keys counted twice).
    pub fn indexed_count(&self) -> usize {
        self.list_lengths.total()
    }

    /// The `i`-th skill of all index lists one after the other, in key
    /// order (`i` < [`SkillLibrary::indexed_count`]): what collecting
    /// every list into one vector and indexing it gives.
    pub fn nth_indexed(&self, i: usize) -> Option<SkillRef> {
        let (p, offset) = self.list_lengths.find(i)?;
        self.lists.get(p)?.get(offset).copied()
    }

    /// Where key `k` is in [`SkillLibrary::keys`] (`None`: never used).
    pub fn key_position(&self, k: (VarId, bool)) -> Option<usize> {
        let p = *self.key_pos.get(2 * k.0 + usize::from(k.1))?;
        (p != usize::MAX).then_some(p)
    }

    /// The index keys in the order they were first used: the reference's
    /// dict order, which decides ties in the closest-skill choice and what
    /// the random skill draw indexes.
    pub fn keys(&self) -> &[(VarId, bool)] {
        &self.keys
    }

    /// The whole index, read-only: key → skills in insertion order (made
    /// on demand, for comparisons; the planner reads
    /// [`SkillLibrary::skills_under`]).
    pub fn index(&self) -> BTreeMap<(VarId, bool), &[SkillRef]> {
        self.keys
            .iter()
            .zip(&self.lists)
            .map(|(&k, l)| (k, l.as_slice()))
            .collect()
    }

    /// Take composite `c` out of every index list (the keys themselves
    /// stay, as the reference's do).
    pub fn take_out_of_index(&mut self, c: CompositeId) {
        let me = SkillRef::Composite(c);
        // A copy is only ever added under its own key
        // (`add_composite_under`), so only that list can hold it: scanning
        // every list made each removal cost the whole index.
        match self.composites.get(c).and_then(|k| k.key) {
            Some(k) => {
                if let Some(p) = self.key_position(k) {
                    let before = self.lists[p].len();
                    self.lists[p].retain(|r| *r != me);
                    self.list_lengths.sub(p, before - self.lists[p].len());
                }
                debug_assert!(self.lists.iter().all(|l| !l.contains(&me)));
            }
            None => {
                for (p, list) in self.lists.iter_mut().enumerate() {
                    let before = list.len();
                    list.retain(|r| *r != me);
                    if list.len() != before {
                        self.list_lengths.sub(p, before - list.len());
                    }
                }
            }
        }
    }

    /// The skills under the key at position `p` of
    /// [`SkillLibrary::keys`]: `skills_under(keys()[p])` without looking
    /// the key's position up again.
    pub fn list_at(&self, p: usize) -> &[SkillRef] {
        &self.lists[p]
    }

    /// The skills under one index key, in insertion order.
    pub fn skills_under(&self, k: (VarId, bool)) -> &[SkillRef] {
        self.key_position(k).map_or(&[][..], |p| &self.lists[p])
    }

    /// The effect of a skill as the target values of what it changes.
    pub fn effect(&self, r: SkillRef) -> &Cube {
        match r {
            SkillRef::Primitive(id) => &self.primitive_effects[id],
            SkillRef::Composite(c) => &self.composites[c].effect,
        }
    }

    /// Primitive `id`'s effect ([`SkillLibrary::effect`]) as words.
    pub fn primitive_effect_words(&self, id: SkillId) -> &CubeWords {
        &self.primitive_effect_words[id]
    }

    /// Primitive `id`'s stated effect as a sparse cube
    /// (`SparseCube::from_words` of [`SkillLibrary::primitive_effect_words`]),
    /// shared.
    pub fn primitive_effect_cube(&self, id: SkillId) -> Arc<crate::ir::SparseCube> {
        Arc::clone(self.primitive_effect_cubes[id].get_or_init(|| {
            Arc::new(crate::ir::SparseCube::from_words(
                &self.primitive_effect_words[id],
            ))
        }))
    }

    /// Primitive `id`'s effect as it applies (set, then clear), as words.
    pub fn primitive_effect_change(&self, id: SkillId) -> &EffectWords {
        &self.primitive_effect_changes[id]
    }

    /// The plan a skill expands to (a primitive expands to nothing).
    pub fn plan_of(&self, r: SkillRef) -> &[SkillRef] {
        match r {
            SkillRef::Primitive(_) => &[],
            SkillRef::Composite(c) => self.composites[c].plan(),
        }
    }

    /// The primitive skills `r` finally runs, in order.
    pub fn flatten(&self, r: SkillRef) -> Vec<SkillId> {
        let mut out = Vec::new();
        self.flatten_into(r, &mut out, 0);
        out
    }

    fn flatten_into(&self, r: SkillRef, out: &mut Vec<SkillId>, depth: usize) {
        match r {
            SkillRef::Primitive(id) => out.push(id),
            SkillRef::Composite(c) => {
                if depth >= MAX_DEPTH {
                    return;
                }
                for &step in self.composites[c].plan() {
                    self.flatten_into(step, out, depth + 1);
                }
            }
        }
    }

    /// The composites currently in the index, each once, in key insertion
    /// order then list order.
    pub fn indexed_composites(&self) -> Vec<CompositeId> {
        let mut out = Vec::new();
        for k in &self.keys {
            for r in self.skills_under(*k) {
                if let SkillRef::Composite(c) = r {
                    if !out.contains(c) {
                        out.push(*c);
                    }
                }
            }
        }
        out
    }

    /// What the library holds, for the memory report: its distinct
    /// trajectories (copies of a skill share theirs) and the steps of
    /// those and of its refined plans (what its memory grows with; the
    /// copies refinement retired for good cost a slot each).
    pub fn held(&self) -> Held {
        let mut seen = std::collections::BTreeSet::new();
        let mut held = Held::default();
        for c in self.composites.iter() {
            for t in &c.trajectories {
                if seen.insert(std::sync::Arc::as_ptr(t)) {
                    held.trajectories += 1;
                    held.steps += t.steps.len();
                }
            }
            held.steps += c.refined.as_ref().map_or(0, Vec::len);
        }
        held
    }

    /// The learned composites currently in the index.
    pub fn learned(&self) -> Vec<CompositeId> {
        self.indexed_composites()
            .into_iter()
            .filter(|&c| self.composites[c].origin == Origin::Learned)
            .collect()
    }

    /// A short readable name for a skill in reports: a primitive's or
    /// written composite's name; a learned skill as the paper's Table I
    /// writes it, `skill(v)` after the variable it is indexed under.
    pub fn display_name(&self, domain: &Domain, r: SkillRef) -> String {
        match r {
            SkillRef::Primitive(id) => domain.skills[id].name.clone(),
            SkillRef::Composite(c) => {
                let skill = &self.composites[c];
                if let Some(n) = &skill.name {
                    return n.clone();
                }
                match skill.key {
                    Some((v, true)) => format!("skill({})", domain.vars[v]),
                    Some((v, false)) => format!("skill(!{})", domain.vars[v]),
                    None => format!("skill#{c}"),
                }
            }
        }
    }
}

/// A Fenwick (binary indexed) tree of counts by position: add and subtract
/// at a position, append a position, and find which position the `i`-th
/// unit falls in, each in O(log n).
#[derive(Debug, Clone, Default)]
struct Fenwick {
    /// `tree[j - 1]` holds the sum of the counts at positions
    /// `(j - lowbit(j))..j` (1-based `j`).
    tree: Vec<usize>,
    total: usize,
}

impl Fenwick {
    fn total(&self) -> usize {
        self.total
    }

    /// The sum of the counts at positions `0..n`.
    fn prefix(&self, mut n: usize) -> usize {
        let mut s = 0;
        while n > 0 {
            s += self.tree[n - 1];
            n &= n - 1;
        }
        s
    }

    /// A new last position holding `count`.
    fn push(&mut self, count: usize) {
        let j = self.tree.len() + 1;
        let low = j & j.wrapping_neg();
        let below = self.prefix(j - 1) - self.prefix(j - low);
        self.tree.push(below + count);
        self.total += count;
    }

    fn add(&mut self, p: usize, count: usize) {
        let mut j = p + 1;
        while j <= self.tree.len() {
            self.tree[j - 1] += count;
            j += j & j.wrapping_neg();
        }
        self.total += count;
    }

    fn sub(&mut self, p: usize, count: usize) {
        let mut j = p + 1;
        while j <= self.tree.len() {
            self.tree[j - 1] -= count;
            j += j & j.wrapping_neg();
        }
        self.total -= count;
    }

    /// The position the `i`-th unit (0-based, in position order) falls
    /// in, and its offset there; `None` when `i >= total`.
    fn find(&self, mut i: usize) -> Option<(usize, usize)> {
        if i >= self.total {
            return None;
        }
        let n = self.tree.len();
        let mut pos = 0;
        let mut step = if n == 0 {
            0
        } else {
            1 << (usize::BITS - 1 - n.leading_zeros())
        };
        while step > 0 {
            let next = pos + step;
            if next <= n && self.tree[next - 1] <= i {
                i -= self.tree[next - 1];
                pos = next;
            }
            step >>= 1;
        }
        Some((pos, i))
    }
}
