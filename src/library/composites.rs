//! The composites store: the library's composite skills by id, and what
//! each one is (its effect, trajectories, refined plan, origin and key).
//!
//! What it is for: holding every copy a run makes, retired ones at the
//! cost of a pointer, under ids that never move (plans, index lists and
//! memos name copies by id).
//!
//! What it must never do: let a retired copy change, or compare or
//! serialise by storage rather than by what each id reads as.

use super::{CompositeId, SkillRef};
use crate::ir::{Cube, SkillId, State, VarId};
use serde::Serialize;
use std::sync::Arc;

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
    /// start they have in a row (see [`super::SkillLibrary::learn_trajectory`]).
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
        self.shortest_trajectory_shared().map(|t| &**t)
    }

    /// [`CompositeSkill::shortest_trajectory`] as the shared pointer the
    /// skill holds: the copies of a learned skill hold the same one, which
    /// refinement's graph store recognises without comparing steps.
    pub fn shortest_trajectory_shared(&self) -> Option<&Arc<Trajectory>> {
        let mut best: Option<&Arc<Trajectory>> = None;
        for t in &self.trajectories {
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
