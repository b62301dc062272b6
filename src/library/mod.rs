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
//! What it must never do: know the simulator's truth when conditions are
//! being learned (only a `ConditionModel` answers condition questions), or
//! iterate in hash order (the index is a `BTreeMap` keyed by variable).

use crate::ir::hash::FastMap;
use crate::ir::{Condition, Cube, CubeWords, Domain, EffectWords, SkillId, State, VarId};
use crate::sim::Rng64;
use serde::Serialize;
use std::collections::BTreeMap;
use std::sync::Arc;

/// Index of a composite in [`SkillLibrary::composites`].
pub type CompositeId = usize;

/// A skill the planner can put in a plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub enum SkillRef {
    /// A primitive skill of the domain, by its [`SkillId`].
    Primitive(SkillId),
    /// A composite (written or learned) skill of the library.
    Composite(CompositeId),
}

/// Where a composite came from.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub enum Origin {
    /// Written in a `.hpd` file (domain or `--skills` library); the domain
    /// skill id it was lowered to.
    Written(SkillId),
    /// Learned in this run from a curriculum goal.
    Learned,
}

/// One successful way of achieving a composite's effect: the sequence of
/// skills and the state it started from (the paper's trajectory `τ`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Trajectory {
    pub steps: Vec<SkillRef>,
    /// Shared: every training episode starts from the domain's start state
    /// unless starts are drawn at random, and a dense state costs a bit per
    /// variable, so the trajectories of one run share one copy of each
    /// start they have in a row (see [`SkillLibrary::learn_trajectory`]).
    /// Serialised as the state itself.
    #[serde(serialize_with = "serialize_state")]
    pub start: Arc<State>,
}

/// Serialise a shared state exactly as an unshared one would be.
fn serialize_state<S: serde::Serializer>(
    state: &Arc<State>,
    serializer: S,
) -> Result<S::Ok, S::Error> {
    state.serialize(serializer)
}

/// A composite skill: intended effect, the trajectories that achieved it,
/// and the refined plan once Algorithm 2 found one.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CompositeSkill {
    /// Name from the source, or assigned at export.
    pub name: Option<String>,
    /// The intended effect `e`, as the target values of the variables it
    /// changes (a learned skill's effect is "from s₀ to g"). A learned copy
    /// that refinement took out of the index for good is retired
    /// ([`Composites::retire`]): it reads as a skill with no effect (a cube
    /// over no variables), no trajectory and no key, and nothing can reach
    /// it again (`learn::memo`, `RefineMemo::after_refinement`).
    pub effect: Cube,
    /// Every trajectory recorded for it; the shortest is its plan until
    /// refinement replaces it. Shared, never changed in place: a skill is
    /// stored as one copy per index key and one episode's trajectory is
    /// added to several copies, and each would otherwise own its steps and
    /// its start state (a bit per variable). Serialised as the
    /// trajectories themselves.
    #[serde(serialize_with = "serialize_shared")]
    pub trajectories: Vec<Arc<Trajectory>>,
    /// The refined plan, if refinement kept one.
    pub refined: Option<Vec<SkillRef>>,
    pub origin: Origin,
    /// The index entry this copy lives under. The reference stores a
    /// separate copy of a composite under each of its unit effects, and
    /// refines each copy towards that unit effect (its desired effect);
    /// `None` for a written skill's master copy, which plans refer to and
    /// which is never in the index.
    pub key: Option<(VarId, bool)>,
}

/// Serialise shared trajectories exactly as unshared ones would be.
fn serialize_shared<S: serde::Serializer>(
    trajectories: &[Arc<Trajectory>],
    serializer: S,
) -> Result<S::Ok, S::Error> {
    serializer.collect_seq(trajectories.iter().map(|t| &**t))
}

impl CompositeSkill {
    /// The plan the skill expands to: the refined plan, else the shortest
    /// trajectory (first of equal length, as numpy's argmin).
    pub fn plan(&self) -> &[SkillRef] {
        if let Some(r) = &self.refined {
            return r;
        }
        self.shortest_trajectory()
            .map(|t| t.steps.as_slice())
            .unwrap_or(&[])
    }

    pub fn shortest_trajectory(&self) -> Option<&Trajectory> {
        let mut best: Option<&Trajectory> = None;
        for t in self.trajectories.iter().map(|t| &**t) {
            if best.map_or(true, |b| t.steps.len() < b.steps.len()) {
                best = Some(t);
            }
        }
        best
    }
}

/// The library's composite skills, by [`CompositeId`].
///
/// A slot holds its skill boxed, so that a learned copy refinement took out
/// of the index for good can be *retired*: its slot then holds nothing (a
/// null pointer, 8 bytes) and reads as [`Composites::retired`], a skill
/// with no effect, no trajectory, no plan and no key. Most copies end that
/// way (98% of them at 100,000 variables), and each kept its whole
/// `CompositeSkill` before (184 bytes, plus the list's doubling). Ids
/// never move: plans, index lists and memos name copies by id.
///
/// A retired copy can never be reached again (`learn::memo`,
/// `RefineMemo::after_refinement`), so it is never changed:
/// [`Composites::get_mut`] answers `None` for it.
#[derive(Debug, Clone)]
pub struct Composites {
    slots: Vec<Option<Box<CompositeSkill>>>,
    /// What a retired slot reads as.
    retired: CompositeSkill,
}

impl Default for Composites {
    fn default() -> Composites {
        Composites {
            slots: Vec::new(),
            retired: CompositeSkill {
                name: None,
                effect: Cube::empty(0),
                trajectories: Vec::new(),
                refined: None,
                origin: Origin::Learned,
                key: None,
            },
        }
    }
}

impl Composites {
    /// How many ids there are, retired ones included.
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    /// Append `skill` under the next id.
    pub fn push(&mut self, skill: CompositeSkill) {
        self.slots.push(Some(Box::new(skill)));
    }

    /// The skill under `c` (a retired one reads as [`Composites::retired`]);
    /// `None`: no such id.
    pub fn get(&self, c: CompositeId) -> Option<&CompositeSkill> {
        self.slots
            .get(c)
            .map(|s| s.as_deref().unwrap_or(&self.retired))
    }

    /// The skill under `c`, to change; `None` for no such id or a retired
    /// copy.
    pub fn get_mut(&mut self, c: CompositeId) -> Option<&mut CompositeSkill> {
        self.slots.get_mut(c)?.as_deref_mut()
    }

    /// What a retired copy reads as: no name, effect, trajectory, plan or
    /// key.
    pub fn retired(&self) -> &CompositeSkill {
        &self.retired
    }

    /// Free `c`'s skill for good (see the type's documentation).
    pub fn retire(&mut self, c: CompositeId) {
        if let Some(s) = self.slots.get_mut(c) {
            *s = None;
        }
    }

    /// Whether `c` was retired.
    pub fn is_retired(&self, c: CompositeId) -> bool {
        matches!(self.slots.get(c), Some(None))
    }

    /// Every id's skill, in id order (retired ones as
    /// [`Composites::retired`]).
    pub fn iter(&self) -> impl Iterator<Item = &CompositeSkill> + '_ {
        self.slots
            .iter()
            .map(|s| s.as_deref().unwrap_or(&self.retired))
    }
}

impl std::ops::Index<CompositeId> for Composites {
    type Output = CompositeSkill;

    fn index(&self, c: CompositeId) -> &CompositeSkill {
        match self.get(c) {
            Some(s) => s,
            None => panic!("composite #{c} out of range ({} ids)", self.len()),
        }
    }
}

impl std::ops::IndexMut<CompositeId> for Composites {
    /// Panics for a retired copy, which nothing may change.
    fn index_mut(&mut self, c: CompositeId) -> &mut CompositeSkill {
        let n = self.len();
        match self.slots.get_mut(c) {
            Some(Some(s)) => s,
            Some(None) => panic!("composite #{c} was retired and cannot change"),
            None => panic!("composite #{c} out of range ({n} ids)"),
        }
    }
}

/// Equal when every id reads as the same skill (a retired slot equals any
/// slot holding [`Composites::retired`]'s empty skill).
impl PartialEq for Composites {
    fn eq(&self, other: &Composites) -> bool {
        self.len() == other.len() && self.iter().eq(other.iter())
    }
}

impl Serialize for Composites {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_seq(self.iter())
    }
}

/// The skills the planner may use, and the effect index over them.
#[derive(Debug, Clone, Default, Serialize)]
pub struct SkillLibrary {
    pub composites: Composites,
    /// `(variable, target value)` → skills with that unit effect, in
    /// insertion order. Primitives are inserted first, at construction.
    pub index: BTreeMap<(VarId, bool), Vec<SkillRef>>,
    /// The index keys in the order they were first inserted: the
    /// reference's dict order, which decides ties in the closest-skill
    /// choice and what the random skill draw indexes.
    pub keys: Vec<(VarId, bool)>,
    /// Position of each key in `keys`, at `2 * var + value` (`usize::MAX`
    /// when absent): a lookup without hashing on the planner's hot path.
    key_pos: Vec<usize>,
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
    /// The composite copy that the domain's written composite `SkillId`
    /// maps to in plans (its master copy).
    written: BTreeMap<SkillId, CompositeId>,
    num_vars: usize,
    /// Option `--tight-refinement` (not the reference's behaviour): in
    /// refinement, a learned skill may replace a group of steps only when
    /// its flattened plan is no longer than theirs, so a replacement never
    /// brings in work (side effects) the trajectory did not do.
    pub tight_refinement: bool,
    /// The start state of the trajectory recorded last, for the next one
    /// to share when it starts from the same state ([`Trajectory::start`]).
    #[serde(skip)]
    last_start: Option<Arc<State>>,
}

/// What the agent believes about primitive skills' success conditions.
///
/// Known conditions answer from the file's `pre`; a condition learner
/// answers from what it has seen. The planner and refinement only ever ask
/// through this trait.
pub trait ConditionModel {
    /// A condition (a cube) for `skill` to pursue from state `s`. For a
    /// disjunctive known condition, the cube closest to `s`; a learner may
    /// sample one of its candidates (hence `rng`).
    fn condition(&self, skill: SkillId, s: &State, rng: &mut Rng64) -> Cube;
    /// Whether the agent believes `skill` fails in `s`.
    fn fails_in(&self, skill: SkillId, s: &State) -> bool;
    /// Whether the condition is trustworthy enough to refine with.
    fn is_ready(&self, skill: SkillId) -> bool;
    /// Record one executed step (start state, success).
    fn observe(&mut self, skill: SkillId, s: &State, success: bool);
    /// For reports and export: what it believes about `skill` now.
    fn summary(&self, skill: SkillId) -> ConditionSummary;
    /// Option `--explore active`: a primitive whose outcome in `s` the model
    /// cannot predict (its consistent hypotheses disagree there), to try
    /// instead of a uniformly random skill after a failure. `None`: no
    /// opinion (the default; the caller falls back to a random skill).
    fn probe(&self, _s: &State, _rng: &mut Rng64) -> Option<SkillId> {
        None
    }
    /// Every literal `skill`'s success may need, as far as the model can
    /// tell (for a conjunction learner, its most specific hypothesis);
    /// `None`: it cannot bound them. Used to tell which probe steps of an
    /// episode a later step relied on.
    fn may_need(&self, _skill: SkillId) -> Option<Cube> {
        None
    }
    /// Option `--experiments`: a primitive and a state to put the world in
    /// before executing it, whose outcome would teach the model most (see
    /// `VersionSpaceSkill::design`). `None`: nothing to test, or the model
    /// designs no experiments.
    fn experiment(&self, _rng: &mut Rng64) -> Option<(SkillId, State)> {
        None
    }
    /// Distance of the condition it would pursue from `s` (the planner's
    /// tie-break). Overridden where the cube need not be built.
    fn distance(&self, skill: SkillId, s: &State, rng: &mut Rng64) -> usize {
        self.condition(skill, s, rng).distance(s)
    }
    /// Whether [`ConditionModel::condition`] is a pure function of
    /// `(skill, state)` that never draws from `rng`, so callers may cache
    /// its answers (and conditions derived from them) without changing
    /// any result. A learner that samples must keep the default `false`.
    fn pure_conditions(&self) -> bool {
        false
    }
    /// Whether the answers never change during a run: `observe` learns
    /// nothing and readiness is fixed. With [`ConditionModel::pure_conditions`]
    /// this lets the trainer keep refinement results from one episode to
    /// the next (`learn::memo`). A learner must keep the default `false`.
    fn fixed_conditions(&self) -> bool {
        false
    }
    /// Whether, besides [`ConditionModel::pure_conditions`] and
    /// [`ConditionModel::fixed_conditions`], [`ConditionModel::condition`]
    /// gives the same cube in every state (no disjunction to choose from),
    /// so composite conditions may be kept for a whole episode of an
    /// unchanging library. A learner must keep the default `false`.
    fn state_free_conditions(&self) -> bool {
        false
    }
}

/// What a condition model has to say about one primitive, for reports and
/// export.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConditionSummary {
    /// The condition it would plan with now; `None` when it knows nothing.
    pub condition: Option<Condition>,
    /// Distinct (state, outcome) samples seen.
    pub samples: usize,
    /// How many of them were successes.
    pub successes: usize,
    pub ready: bool,
}

/// The file's preconditions, known to the agent (or what a library's `use`
/// block says the agent believes).
pub struct KnownConditions<'d> {
    pub domain: &'d Domain,
}

impl KnownConditions<'_> {
    fn believed(&self, skill: SkillId) -> Option<&Condition> {
        let p = self.domain.skills[skill].as_primitive()?;
        match (&p.belief, &p.pre) {
            (Some(b), _) => Some(b),
            (None, crate::ir::Precondition::Known(c)) => Some(c),
            (None, crate::ir::Precondition::Unknown) => None,
        }
    }
}

impl ConditionModel for KnownConditions<'_> {
    fn condition(&self, skill: SkillId, s: &State, _rng: &mut Rng64) -> Cube {
        self.believed(skill)
            .and_then(|c| c.closest_cube(s).cloned())
            .unwrap_or_else(|| Cube::empty(self.domain.num_vars()))
    }

    fn fails_in(&self, skill: SkillId, s: &State) -> bool {
        self.believed(skill).is_some_and(|c| !c.holds(s))
    }

    fn is_ready(&self, _skill: SkillId) -> bool {
        true
    }

    fn pure_conditions(&self) -> bool {
        // The closest cube of a fixed condition: no sampling, no state kept.
        true
    }

    fn fixed_conditions(&self) -> bool {
        // The file's conditions: `observe` learns nothing.
        true
    }

    fn state_free_conditions(&self) -> bool {
        // The closest cube of a single-cube (or empty) condition is that
        // cube, whatever the state.
        self.domain
            .primitives()
            .all(|k| self.believed(k).map_or(true, |c| c.cubes.len() <= 1))
    }

    fn observe(&mut self, _skill: SkillId, _s: &State, _success: bool) {}

    fn distance(&self, skill: SkillId, s: &State, _rng: &mut Rng64) -> usize {
        // The closest cube's distance, without cloning it: this runs for
        // every candidate of every planning call.
        self.believed(skill)
            .and_then(|c| c.cubes.iter().map(|k| k.distance(s)).min())
            .unwrap_or(0)
    }

    fn summary(&self, skill: SkillId) -> ConditionSummary {
        ConditionSummary {
            condition: self.believed(skill).cloned(),
            samples: 0,
            successes: 0,
            ready: true,
        }
    }
}

/// Composite nesting deeper than this is treated as a cycle (which only a
/// bug elsewhere could create): condition and flatten stop there instead of
/// overflowing the stack.
pub const MAX_DEPTH: usize = 64;

/// Composite conditions computed at one state by
/// [`SkillLibrary::condition_memo`], as [`CubeWords`], with their composite
/// heights; and what that computation reads of an unchanging library at
/// this state: primitive conditions (of a pure model) and composite
/// effects, as words. Only looked up, never iterated.
#[derive(Debug, Clone, Default)]
pub struct ConditionMemo {
    conditions: FastMap<CompositeId, MemoEntry>,
    primitives: FastMap<SkillId, CubeWords>,
    effects: FastMap<CompositeId, CubeWords>,
}

#[derive(Debug, Clone)]
struct MemoEntry {
    words: CubeWords,
    height: usize,
}

/// What learning from one successful trajectory did to the library.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub enum LearnOutcome {
    /// The trajectory was empty, or only primitive skills already achieve
    /// the goal from its start state: nothing to learn.
    Nothing,
    /// A new learned skill, stored as one copy per index key it was added
    /// under (none when every key already has a shorter learned skill).
    NewSkill(Vec<CompositeId>),
    /// The trajectory was added to these existing skills as another way.
    AddedTo(Vec<CompositeId>),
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
            index: BTreeMap::new(),
            keys: Vec::new(),
            key_pos: vec![usize::MAX; 2 * n],
            primitive_effects: domain
                .skills
                .iter()
                .map(|s| match s.as_primitive() {
                    Some(p) => p.effect.as_cube(),
                    None => Cube::empty(n),
                })
                .collect(),
            primitive_effect_words: std::sync::Arc::from([]),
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
            last_start: None,
        };
        lib.primitive_effect_words = lib.primitive_effects.iter().map(CubeWords::of).collect();
        for id in domain.primitives() {
            let lits: Vec<(VarId, bool)> = lib.primitive_effects[id].literals().collect();
            for k in lits {
                lib.push_key(k, SkillRef::Primitive(id));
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

    pub fn num_vars(&self) -> usize {
        self.num_vars
    }

    /// `start` as a trajectory's start state: the last one recorded when
    /// equal (a state comparison costs what a copy would, once per
    /// recorded episode), else a new shared copy.
    fn shared_start(&mut self, start: &State) -> Arc<State> {
        match &self.last_start {
            Some(s) if **s == *start => s.clone(),
            _ => self.last_start.insert(Arc::new(start.clone())).clone(),
        }
    }

    /// How a domain skill appears in plans: a primitive, or the master copy
    /// of a written composite.
    pub fn ref_of(&self, id: SkillId) -> SkillRef {
        match self.written.get(&id) {
            Some(&c) => SkillRef::Composite(c),
            None => SkillRef::Primitive(id),
        }
    }

    fn push_key(&mut self, k: (VarId, bool), r: SkillRef) {
        let slot = 2 * k.0 + usize::from(k.1);
        if self.key_pos[slot] == usize::MAX {
            self.key_pos[slot] = self.keys.len();
            self.keys.push(k);
        }
        self.index.entry(k).or_default().push(r);
    }

    /// Add a composite under each unit effect of its effect, as a separate
    /// copy per key (the reference's `SkillBase.add_skill`). It is not added
    /// under a key where a composite whose plan has fewer elements already
    /// is (the reference compares the new skill's shortest trajectory with
    /// the existing skills' current top-level plans, refined or not; equal
    /// lengths are added). Returns the copies made.
    pub fn add_composite(&mut self, skill: CompositeSkill) -> Vec<CompositeId> {
        let lits: Vec<(VarId, bool)> = skill.effect.literals().collect();
        self.add_composite_under(skill, lits)
    }

    /// [`SkillLibrary::add_composite`] with the index keys given apart from
    /// the skill's effect (written composites are keyed by their stated
    /// effect).
    pub fn add_composite_under(
        &mut self,
        skill: CompositeSkill,
        lits: Vec<(VarId, bool)>,
    ) -> Vec<CompositeId> {
        let len = skill.shortest_trajectory().map_or(0, |t| t.steps.len());
        let mut made = Vec::new();
        for k in lits {
            let shortest = self
                .skills_under(k)
                .iter()
                .filter_map(|r| match r {
                    SkillRef::Composite(c) => Some(self.composites[*c].plan().len()),
                    SkillRef::Primitive(_) => None,
                })
                .min();
            if shortest.is_some_and(|m| len > m) {
                continue;
            }
            let mut copy = skill.clone();
            copy.key = Some(k);
            let id = self.composites.len();
            self.composites.push(copy);
            self.push_key(k, SkillRef::Composite(id));
            made.push(id);
        }
        made
    }

    /// Where key `k` is in [`SkillLibrary::keys`] (`None`: never used).
    pub fn key_position(&self, k: (VarId, bool)) -> Option<usize> {
        let p = *self.key_pos.get(2 * k.0 + usize::from(k.1))?;
        (p != usize::MAX).then_some(p)
    }

    /// The skills under one index key, in insertion order.
    pub fn skills_under(&self, k: (VarId, bool)) -> &[SkillRef] {
        self.index.get(&k).map_or(&[], Vec::as_slice)
    }

    /// Remove `r` from key `k` (the key itself stays, as in the reference).
    pub fn remove(&mut self, k: (VarId, bool), r: SkillRef) -> bool {
        match self.index.get_mut(&k) {
            Some(list) => match list.iter().position(|x| *x == r) {
                Some(i) => {
                    list.remove(i);
                    true
                }
                None => false,
            },
            None => false,
        }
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

    /// The condition the agent believes `r` needs in `s`. A composite's is
    /// computed from its plan as the reference's `Skill.get_condition`:
    /// start from the last step's condition and walk backwards, removing
    /// what each earlier step achieves and adding its condition (later
    /// steps' literals win a conflict).
    pub fn condition(
        &self,
        r: SkillRef,
        s: &State,
        model: &dyn ConditionModel,
        rng: &mut Rng64,
    ) -> Cube {
        self.condition_at(r, s, model, rng, 0)
    }

    /// [`SkillLibrary::condition`] remembering composite conditions in
    /// `memo`, which must only ever be used at this one state `s`, with
    /// this library unchanged and a pure `model`
    /// ([`ConditionModel::pure_conditions`]; with any other model the
    /// memo is ignored, since every answer may draw). A plan's skills
    /// share sub-skills, so the recursion visits each composite once
    /// instead of once per occurrence. Same result as without it: a value
    /// is reused only at depths where the [`MAX_DEPTH`] cut-off cannot
    /// reach into it.
    pub fn condition_memo(
        &self,
        r: SkillRef,
        s: &State,
        model: &dyn ConditionModel,
        rng: &mut Rng64,
        memo: &mut ConditionMemo,
    ) -> Cube {
        if model.pure_conditions() {
            self.condition_memo_at(r, s, model, rng, 0, memo)
                .0
                .to_cube(self.num_vars)
        } else {
            self.condition_at(r, s, model, rng, 0)
        }
    }

    /// The condition at `depth` and, when the depth cut-off did not apply
    /// anywhere inside, the composite height (composites with a plan on
    /// the longest chain below, this one included): the value is then the
    /// same at every depth `d` with `d + height <= MAX_DEPTH`. The same
    /// computation as [`SkillLibrary::condition_at`], on [`CubeWords`]: a
    /// learned skill's plan has hundreds of steps at 10,000 variables, each
    /// of a literal or two, and every episode computes its condition anew
    /// (the library changed since the last).
    fn condition_memo_at(
        &self,
        r: SkillRef,
        s: &State,
        model: &dyn ConditionModel,
        rng: &mut Rng64,
        depth: usize,
        memo: &mut ConditionMemo,
    ) -> (CubeWords, Option<usize>) {
        let c = match r {
            SkillRef::Primitive(id) => {
                // A pure model's answer for this state: ask it once.
                let words = memo
                    .primitives
                    .entry(id)
                    .or_insert_with(|| CubeWords::of(&model.condition(id, s, rng)));
                return (words.clone(), Some(0));
            }
            SkillRef::Composite(c) => c,
        };
        if let Some(e) = memo.conditions.get(&c) {
            if depth + e.height <= MAX_DEPTH {
                return (e.words.clone(), Some(e.height));
            }
        }
        let plan = self.composites[c].plan();
        let Some((&last, earlier)) = plan.split_last() else {
            return (CubeWords::default(), Some(0));
        };
        if depth >= MAX_DEPTH {
            return (CubeWords::default(), None);
        }
        let (mut cond, mut height) = self.condition_memo_at(last, s, model, rng, depth + 1, memo);
        for &step in earlier.iter().rev() {
            match step {
                SkillRef::Primitive(id) => cond.remove_matching(&self.primitive_effect_words[id]),
                SkillRef::Composite(k) => cond.remove_matching(
                    memo.effects
                        .entry(k)
                        .or_insert_with(|| CubeWords::of(&self.composites[k].effect)),
                ),
            }
            // A primitive's words (height 0) and a usable memo entry are
            // read in place: copying them was an allocation per step.
            if let SkillRef::Primitive(id) = step {
                let words = memo
                    .primitives
                    .entry(id)
                    .or_insert_with(|| CubeWords::of(&model.condition(id, s, rng)));
                cond.union_assign(words);
                continue;
            }
            if let SkillRef::Composite(k) = step {
                if let Some(e) = memo.conditions.get(&k) {
                    if depth + 1 + e.height <= MAX_DEPTH {
                        height = height.map(|a| a.max(e.height));
                        cond.union_assign(&e.words);
                        continue;
                    }
                }
            }
            let (sub, h) = self.condition_memo_at(step, s, model, rng, depth + 1, memo);
            height = height.zip(h).map(|(a, b)| a.max(b));
            cond.union_assign(&sub);
        }
        let height = height.map(|h| h + 1);
        if let Some(h) = height {
            let entry = MemoEntry {
                words: cond.clone(),
                height: h,
            };
            memo.conditions.insert(c, entry);
        }
        (cond, height)
    }

    fn condition_at(
        &self,
        r: SkillRef,
        s: &State,
        model: &dyn ConditionModel,
        rng: &mut Rng64,
        depth: usize,
    ) -> Cube {
        match r {
            SkillRef::Primitive(id) => model.condition(id, s, rng),
            SkillRef::Composite(c) => {
                let plan = self.composites[c].plan();
                let Some((&last, earlier)) = plan.split_last() else {
                    return Cube::empty(self.num_vars);
                };
                if depth >= MAX_DEPTH {
                    return Cube::empty(self.num_vars);
                }
                let mut cond = self.condition_at(last, s, model, rng, depth + 1);
                for &step in earlier.iter().rev() {
                    cond.remove_matching(self.effect(step));
                    let sub = self.condition_at(step, s, model, rng, depth + 1);
                    cond.union_assign(&sub);
                }
                cond
            }
        }
    }

    /// Whether the agent believes `r` fails in `s`: a primitive asks the
    /// condition model; a composite, whether its computed condition fails.
    pub fn fails_in(
        &self,
        r: SkillRef,
        s: &State,
        model: &dyn ConditionModel,
        rng: &mut Rng64,
    ) -> bool {
        match r {
            SkillRef::Primitive(id) => model.fails_in(id, s),
            SkillRef::Composite(_) => !self.condition(r, s, model, rng).holds(s),
        }
    }

    /// Distance of `r`'s condition from `s` (the closest-skill tie-break).
    pub fn condition_distance(
        &self,
        r: SkillRef,
        s: &State,
        model: &dyn ConditionModel,
        rng: &mut Rng64,
    ) -> usize {
        match r {
            SkillRef::Primitive(id) => model.distance(id, s, rng),
            SkillRef::Composite(_) => self.condition(r, s, model, rng).distance(s),
        }
    }

    /// [`SkillLibrary::condition_distance`] through a [`ConditionMemo`]
    /// (same rules as [`SkillLibrary::condition_memo`]).
    pub fn condition_distance_memo(
        &self,
        r: SkillRef,
        s: &State,
        model: &dyn ConditionModel,
        rng: &mut Rng64,
        memo: &mut ConditionMemo,
    ) -> usize {
        match r {
            SkillRef::Primitive(id) => model.distance(id, s, rng),
            SkillRef::Composite(c) if model.pure_conditions() => {
                self.memo_words(c, s, model, rng, memo).distance(s)
            }
            SkillRef::Composite(_) => self.condition_at(r, s, model, rng, 0).distance(s),
        }
    }

    /// Whether `r`'s condition ([`SkillLibrary::condition_memo`]) holds in
    /// `s`.
    pub fn condition_holds_memo(
        &self,
        r: SkillRef,
        s: &State,
        model: &dyn ConditionModel,
        rng: &mut Rng64,
        memo: &mut ConditionMemo,
    ) -> bool {
        match r {
            SkillRef::Composite(c) if model.pure_conditions() => {
                self.memo_words(c, s, model, rng, memo).holds(s)
            }
            _ => self.condition_memo(r, s, model, rng, memo).holds(s),
        }
    }

    /// Composite `c`'s condition as [`SkillLibrary::condition_memo`]
    /// computes it for a pure model, without making it a dense cube: its
    /// memo entry when there is one that would be returned (no copy), else
    /// computed now.
    fn memo_words<'m>(
        &self,
        c: CompositeId,
        s: &State,
        model: &dyn ConditionModel,
        rng: &mut Rng64,
        memo: &'m mut ConditionMemo,
    ) -> std::borrow::Cow<'m, CubeWords> {
        use std::borrow::Cow;
        let hit = memo
            .conditions
            .get(&c)
            .is_some_and(|e| e.height <= MAX_DEPTH);
        if !hit {
            let r = SkillRef::Composite(c);
            return Cow::Owned(self.condition_memo_at(r, s, model, rng, 0, memo).0);
        }
        // (`hit`: the entry is there; the default is not reached.)
        memo.conditions.get(&c).map_or_else(
            || Cow::Owned(CubeWords::default()),
            |e| Cow::Borrowed(&e.words),
        )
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

    /// The reference's `find_closest_skill`: the index keys most similar to
    /// the intended effect "from `s` to `g`" (similarity = shared variables
    /// with the same target value; for unit keys that is 1 for each literal
    /// of `g` that `s` does not satisfy, so the best keys are exactly those
    /// literals' keys, or every key when none exists); their skills
    /// concatenated in key insertion order and reversed (prefer the most
    /// recently added), then the first of minimal condition distance from
    /// `s`. `None` only for an empty library.
    pub fn closest_skill(
        &self,
        s: &State,
        g: &Cube,
        model: &dyn ConditionModel,
        rng: &mut Rng64,
    ) -> Option<SkillRef> {
        self.closest_skill_memo(s, g, model, rng, &mut ConditionMemo::default())
    }

    /// [`SkillLibrary::closest_skill`] with composite conditions through
    /// `memo` (valid for this state `s` only; see
    /// [`SkillLibrary::condition_memo`]). Same choice.
    pub fn closest_skill_memo(
        &self,
        s: &State,
        g: &Cube,
        model: &dyn ConditionModel,
        rng: &mut Rng64,
        memo: &mut ConditionMemo,
    ) -> Option<SkillRef> {
        let mut positions: Vec<usize> = Vec::new();
        for (wi, m) in g.mask.nonzero_words() {
            let (gv, sv) = (g.values.word(wi), s.word(wi));
            let mut diff = (gv ^ sv) & m;
            while diff != 0 {
                let t = diff.trailing_zeros() as usize;
                diff &= diff - 1;
                let v = wi * 64 + t;
                let val = (gv >> t) & 1 == 1;
                let p = self.key_pos[2 * v + usize::from(val)];
                if p != usize::MAX && !self.skills_under(self.keys[p]).is_empty() {
                    positions.push(p);
                }
            }
        }
        let mut best: Option<(usize, SkillRef)> = None;
        let mut consider = |r: SkillRef, rng: &mut Rng64| -> bool {
            let d = self.condition_distance_memo(r, s, model, rng, memo);
            if best.map_or(true, |(bd, _)| d < bd) {
                best = Some((d, r));
            }
            d == 0
        };
        if positions.is_empty() {
            // No key shares anything with the intended effect: every skill
            // is equally (un)similar.
            'all: for k in self.keys.iter().rev() {
                for &r in self.skills_under(*k).iter().rev() {
                    if consider(r, rng) {
                        break 'all;
                    }
                }
            }
        } else {
            positions.sort_unstable();
            'best: for &p in positions.iter().rev() {
                for &r in self.skills_under(self.keys[p]).iter().rev() {
                    // The first minimum of the reversed list: a zero
                    // distance cannot be beaten, so stop there.
                    if consider(r, rng) {
                        break 'best;
                    }
                }
            }
        }
        best.map(|(_, r)| r)
    }

    /// The reference's `random_skill`: a uniformly random index key, then a
    /// uniformly random skill under it. A key emptied by refinement is
    /// skipped by drawing among every skill instead. `None` for an empty
    /// library.
    pub fn random_skill(&self, rng: &mut Rng64) -> Option<SkillRef> {
        use rand::Rng;
        if self.keys.is_empty() {
            return None;
        }
        let k = self.keys[rng.gen_range(0..self.keys.len())];
        let list = self.skills_under(k);
        if !list.is_empty() {
            return Some(list[rng.gen_range(0..list.len())]);
        }
        let all: Vec<SkillRef> = self
            .keys
            .iter()
            .flat_map(|k| self.skills_under(*k).iter().copied())
            .collect();
        if all.is_empty() {
            None
        } else {
            Some(all[rng.gen_range(0..all.len())])
        }
    }

    /// Learn from a successful episode (the reference's
    /// `learn_demonstration`): `steps` are its successful primitive steps
    /// from `start`, which reached `goal`.
    ///
    /// The skills "with the same effect" are those under the index key of
    /// the intended effect from `start` to `goal` — which exists only when
    /// that effect is a single literal, as the reference looks its whole
    /// effect up among unit keys. Those not known to fail in `start` are
    /// the candidates: with none, a new learned skill is made whose effect
    /// is the union of its steps' effects (first step wins a conflict) and
    /// whose plan is `steps`; otherwise the trajectory is added to every
    /// composite candidate as another way (replacing its ways when its
    /// effect is smaller), and nothing is learned when all candidates are
    /// primitive.
    pub fn learn_trajectory(
        &mut self,
        start: &State,
        goal: &Cube,
        steps: &[SkillId],
        model: &dyn ConditionModel,
        rng: &mut Rng64,
    ) -> LearnOutcome {
        if steps.is_empty() {
            return LearnOutcome::Nothing;
        }
        let intended = goal.unsatisfied_in(start);
        let mut candidates: Vec<SkillRef> = Vec::new();
        if intended.len() == 1 {
            if let Some(k) = intended.literals().next() {
                for &r in self.skills_under(k) {
                    if !self.fails_in(r, start, model, rng) {
                        candidates.push(r);
                    }
                }
            }
        }
        let refs: Vec<SkillRef> = steps.iter().map(|&id| SkillRef::Primitive(id)).collect();
        let mut effect = Cube::empty_dense(self.num_vars);
        for &id in steps {
            effect.union_assign_words(&self.primitive_effect_words[id]);
        }
        effect.compact();
        let start = self.shared_start(start);
        if candidates.is_empty() {
            let skill = CompositeSkill {
                name: None,
                effect,
                trajectories: vec![Arc::new(Trajectory { steps: refs, start })],
                refined: None,
                origin: Origin::Learned,
                key: None,
            };
            return LearnOutcome::NewSkill(self.add_composite(skill));
        }
        let mut added = Vec::new();
        // One trajectory, shared by every copy it is added to.
        let mut shared: Option<Arc<Trajectory>> = None;
        let mut way = || {
            shared
                .get_or_insert_with(|| {
                    Arc::new(Trajectory {
                        steps: refs.clone(),
                        start: start.clone(),
                    })
                })
                .clone()
        };
        for r in candidates {
            let SkillRef::Composite(c) = r else {
                continue;
            };
            let skill = &mut self.composites[c];
            if effect.len() < skill.effect.len() {
                skill.effect = effect.clone();
                skill.trajectories = vec![way()];
            } else if !skill.trajectories.iter().any(|t| t.steps == refs) {
                skill.trajectories.push(way());
            }
            added.push(c);
        }
        if added.is_empty() {
            LearnOutcome::Nothing
        } else {
            LearnOutcome::AddedTo(added)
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
