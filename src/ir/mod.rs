//! The compact intermediate representation every later stage runs on.
//!
//! What it is for: a checked domain with names resolved to dense indices.
//! States are [`Bits`] over variable indices; a [`Cube`] is a conjunction of
//! literals (mask + values); a [`Condition`] is a disjunction of cubes (one
//! cube per `|` alternative, after lowering to DNF); an [`Effect`] is a set
//! mask and a clear mask. Two sparse forms of a cube serve the hot paths
//! on large domains: a [`CubeWords`] keeps a cube's nonzero words, for a
//! cube asked about many dense states (simulator, executor, planner); a
//! [`SparseCube`] keeps its sorted literal list, for refinement's graph,
//! whose cubes meet other few-literal cubes rather than states. The
//! simulator, planner, learners and baselines only ever see this module's
//! types.
//!
//! What it must never do: refer back to source text or spans (diagnostics
//! belong to `check`), or hold mutable learning state (that lives in
//! `library` and `learn`). A `Domain` is immutable once lowered.

pub mod bits;
pub mod compose;
pub mod hash;
pub mod sparse;
pub mod words;

pub use bits::Bits;
use serde::Serialize;
pub use sparse::SparseCube;
pub use words::{CubeWords, EffectWords};

/// A whole state of the world: bit `i` is variable `i`.
pub type State = Bits;

/// Index of a variable in [`Domain::vars`].
pub type VarId = usize;

/// Index of a skill in [`Domain::skills`].
pub type SkillId = usize;

/// A conjunction of literals: variable `i` must equal `values[i]` wherever
/// `mask[i]` is set. `values` is zero outside `mask`. The empty cube (no
/// literals) always holds; it is the `none` condition and the empty goal.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub struct Cube {
    pub mask: Bits,
    pub values: Bits,
}

impl Cube {
    /// The always-true cube over `n` variables.
    pub fn empty(n: usize) -> Cube {
        Cube {
            mask: Bits::new_sparse(n),
            values: Bits::new_sparse(n),
        }
    }

    /// The always-true cube on dense words, to build a union of many cubes
    /// in (each union a word loop, not a merge of sparse lists); then
    /// [`Cube::compact`] it for keeping.
    pub fn empty_dense(n: usize) -> Cube {
        Cube {
            mask: Bits::zeros(n),
            values: Bits::zeros(n),
        }
    }

    /// Sparse again if it holds few words ([`Bits::compact`]).
    pub fn compact(&mut self) {
        self.mask.compact();
        self.values.compact();
    }

    /// From `(variable, value)` pairs; a later pair for the same variable
    /// overrides an earlier one.
    pub fn from_literals(n: usize, lits: impl IntoIterator<Item = (VarId, bool)>) -> Cube {
        let mut c = Cube::empty(n);
        for (v, val) in lits {
            c.mask.set(v, true);
            c.values.set(v, val);
        }
        c
    }

    pub fn num_vars(&self) -> usize {
        self.mask.len()
    }

    /// Number of literals.
    pub fn len(&self) -> usize {
        self.mask.count()
    }

    pub fn is_empty(&self) -> bool {
        self.mask.none()
    }

    /// The literals, by ascending variable index.
    pub fn literals(&self) -> impl Iterator<Item = (VarId, bool)> + '_ {
        self.mask.ones_iter().map(|v| (v, self.values.get(v)))
    }

    pub fn value_of(&self, v: VarId) -> Option<bool> {
        self.mask.get(v).then(|| self.values.get(v))
    }

    /// Whether every literal holds in `s`.
    #[inline]
    pub fn holds(&self, s: &State) -> bool {
        s.eq_masked(&self.values, &self.mask)
    }

    /// The paper's distance of a condition from a state: how many literals
    /// `s` does not satisfy.
    #[inline]
    pub fn distance(&self, s: &State) -> usize {
        s.diff_count_masked(&self.values, &self.mask)
    }

    /// The literals of `self` that `s` does not satisfy, as a cube.
    pub fn unsatisfied_in(&self, s: &State) -> Cube {
        let mut mask = s.xor(&self.values);
        mask.and_assign(&self.mask);
        let values = self.values.and(&mask);
        Cube { mask, values }
    }

    /// Whether two cubes demand opposite values of some variable.
    pub fn conflicts_with(&self, other: &Cube) -> bool {
        let both = self.mask.and(&other.mask);
        !self.values.eq_masked(&other.values, &both)
    }

    /// Union of the literals; on a conflict `self`'s value wins (as the
    /// reference's `SparseState.union` does).
    pub fn union(&self, other: &Cube) -> Cube {
        let mut out = self.clone();
        out.union_assign(other);
        out
    }

    /// `*self = self.union(other)`: on a dense `self`, word by word over
    /// `other`'s words without allocating (this runs for every step of
    /// every composite condition derived); on a sparse one, a merge.
    pub fn union_assign(&mut self, other: &Cube) {
        if let Some((m, v)) = self.dense_words_mut() {
            let mut ov = other.values.cursor();
            for (i, om) in other.mask.nonzero_words() {
                v[i] |= ov.at(i) & om & !m[i];
                m[i] |= om;
            }
            return;
        }
        // Values are zero outside the mask: `other`'s values where `self`
        // has no literal.
        let added = other.values.and_not(&self.mask);
        self.values.or_assign(&added);
        self.mask.or_assign(&other.mask);
    }

    /// The mask's and values' words, when both are dense (small domains,
    /// accumulators, cubes that grew past sparse): the cube operations'
    /// word loops then visit only the other cube's nonzero words.
    fn dense_words_mut(&mut self) -> Option<(&mut [u64], &mut [u64])> {
        if self.mask.is_sparse() || self.values.is_sparse() {
            return None;
        }
        let Cube { mask, values } = self;
        Some((mask.words_mut(), values.words_mut()))
    }

    /// [`Cube::union_assign`] with a cube given by its nonzero words: only
    /// those words are read and written (skill learning unions the effect
    /// of every step of a trajectory).
    pub fn union_assign_words(&mut self, other: &CubeWords) {
        // A sparse `self` merges; callers that union many build on
        // `Cube::empty_dense` instead.
        if self.mask.is_sparse() || self.values.is_sparse() {
            self.union_assign(&other.to_cube(self.num_vars()));
            return;
        }
        let (m, v) = (self.mask.words_mut(), self.values.words_mut());
        for &(i, om, ov) in &other.words {
            v[i] |= ov & om & !m[i];
            m[i] |= om;
        }
    }

    /// Remove the literals that `other` also has with the same value (the
    /// reference's `SparseState.remove`): on a dense `self`, word by word
    /// without allocating.
    pub fn remove_matching(&mut self, other: &Cube) {
        if let Some((m, v)) = self.dense_words_mut() {
            let mut ov = other.values.cursor();
            for (i, om) in other.mask.nonzero_words() {
                // In both masks with the same value: dropped.
                let same = m[i] & om & !(v[i] ^ ov.at(i));
                m[i] &= !same;
                v[i] &= !same;
            }
            return;
        }
        let mut same = self.mask.and(&other.mask);
        same.and_not_assign(&self.values.xor(&other.values));
        self.mask.and_not_assign(&same);
        self.values.and_not_assign(&same);
    }

    /// Apply this cube to a state, as if it were an effect.
    pub fn apply_to(&self, s: &mut State) {
        s.and_not_assign(&self.mask);
        s.or_assign(&self.values);
    }
}

/// A precondition in disjunctive normal form: it holds where any cube holds.
/// `cubes` empty means never; a single empty cube means always (`none`).
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize)]
pub struct Condition {
    pub cubes: Vec<Cube>,
}

impl Condition {
    pub fn always(n: usize) -> Condition {
        Condition {
            cubes: vec![Cube::empty(n)],
        }
    }

    pub fn from_cube(c: Cube) -> Condition {
        Condition { cubes: vec![c] }
    }

    pub fn holds(&self, s: &State) -> bool {
        self.cubes.iter().any(|c| c.holds(s))
    }

    pub fn is_always(&self) -> bool {
        self.cubes.iter().any(Cube::is_empty)
    }

    /// Whether this is a single conjunction (no `|`).
    pub fn is_conjunction(&self) -> bool {
        self.cubes.len() == 1
    }

    /// The cube closest to `s` (fewest unsatisfied literals; ties to the
    /// first written). This is the goal a disjunctive condition becomes.
    pub fn closest_cube(&self, s: &State) -> Option<&Cube> {
        match self.cubes.as_slice() {
            // A conjunction is its own closest cube: no distance to count
            // (the planner asks this of every condition it pursues).
            [only] => Some(only),
            cubes => cubes.iter().min_by_key(|c| c.distance(s)),
        }
    }

    /// Distance of the closest cube.
    pub fn distance(&self, s: &State) -> usize {
        self.closest_cube(s).map_or(usize::MAX, |c| c.distance(s))
    }
}

/// What a skill's success does: variables in `set` become true, in `clear`
/// false. The two masks are disjoint (the checker rejects contradictions).
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub struct Effect {
    pub set: Bits,
    pub clear: Bits,
}

impl Effect {
    pub fn empty(n: usize) -> Effect {
        Effect {
            set: Bits::new_sparse(n),
            clear: Bits::new_sparse(n),
        }
    }

    pub fn from_literals(n: usize, lits: impl IntoIterator<Item = (VarId, bool)>) -> Effect {
        let mut e = Effect::empty(n);
        for (v, val) in lits {
            e.set.set(v, val);
            e.clear.set(v, !val);
        }
        e
    }

    /// The variables the effect touches.
    pub fn mask(&self) -> Bits {
        self.set.or(&self.clear)
    }

    pub fn is_empty(&self) -> bool {
        self.set.none() && self.clear.none()
    }

    /// The effect as a cube (variable → value it ends at).
    pub fn as_cube(&self) -> Cube {
        Cube {
            mask: self.mask(),
            values: self.set.clone(),
        }
    }

    pub fn literals(&self) -> impl Iterator<Item = (VarId, bool)> + '_ {
        let mask = self.mask();
        let set = self.set.clone();
        mask.ones_iter()
            .map(move |v| (v, set.get(v)))
            .collect::<Vec<_>>()
            .into_iter()
    }

    #[inline]
    pub fn apply(&self, s: &mut State) {
        s.or_assign(&self.set);
        s.and_not_assign(&self.clear);
    }

    /// Whether the effect already holds in `s` (applying it changes nothing).
    #[inline]
    pub fn holds_in(&self, s: &State) -> bool {
        self.set.is_subset(s) && !self.clear.intersects(s)
    }

    /// Sequential composition: `self` then `then` (later writes win).
    pub fn then(&self, then: &Effect) -> Effect {
        let mut set = self.set.and_not(&then.clear);
        set.or_assign(&then.set);
        let mut clear = self.clear.and_not(&then.set);
        clear.or_assign(&then.clear);
        Effect { set, clear }
    }
}

/// What a primitive skill's agent-side knowledge of its precondition is.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Precondition {
    /// Written in the file: the simulator's truth, known to the agent unless
    /// the run learns conditions.
    Known(Condition),
    /// `pre ?`: no truth for the simulator either.
    Unknown,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Primitive {
    pub pre: Precondition,
    pub effect: Effect,
    /// Probability that the skill fails even where its precondition holds.
    pub fail: f64,
    /// What the agent believes the precondition is, when a library said so
    /// (`use "d.hpd" { pre skill: COND }`, written by export of learned
    /// conditions). The agent plans with it; the simulator keeps `pre`.
    pub belief: Option<Condition>,
}

/// A composite skill written in a file (domain or library): a plan over
/// other skills, with what composing that plan derives.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Composite {
    pub plan: Vec<SkillId>,
    /// The `pre` the author stated, if any.
    pub stated_pre: Option<Condition>,
    /// The `effect` the author stated, if any: the skill's intended effect.
    pub stated_effect: Option<Effect>,
    /// Derived by walking the plan backwards: the conditions of later steps
    /// not achieved by earlier ones, plus the earlier steps' conditions.
    pub derived_pre: Cube,
    /// The composition of the plan's effects.
    pub derived_effect: Effect,
    /// `derived_effect` minus the intended effect.
    pub side_effects: Effect,
}

impl Primitive {
    /// What the agent believes the precondition is: a library's belief,
    /// else the file's `pre`; `None` for `pre ?`.
    pub fn believed(&self) -> Option<&Condition> {
        match (&self.belief, &self.pre) {
            (Some(b), _) => Some(b),
            (None, Precondition::Known(c)) => Some(c),
            (None, Precondition::Unknown) => None,
        }
    }
}

impl Composite {
    /// The intended effect: the stated one, else what the plan derives.
    pub fn effect(&self) -> &Effect {
        self.stated_effect.as_ref().unwrap_or(&self.derived_effect)
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum SkillKind {
    Primitive(Primitive),
    /// Boxed: a composite holds several cubes and effects, and a domain of
    /// many primitives should not pay a composite's size for each.
    Composite(Box<Composite>),
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Skill {
    pub name: String,
    pub kind: SkillKind,
}

impl Skill {
    pub fn as_primitive(&self) -> Option<&Primitive> {
        match &self.kind {
            SkillKind::Primitive(p) => Some(p),
            SkillKind::Composite(_) => None,
        }
    }
    pub fn as_composite(&self) -> Option<&Composite> {
        match &self.kind {
            SkillKind::Composite(c) => Some(c),
            SkillKind::Primitive(_) => None,
        }
    }
    pub fn is_primitive(&self) -> bool {
        matches!(self.kind, SkillKind::Primitive(_))
    }
    /// The skill's (intended) effect.
    pub fn effect(&self) -> &Effect {
        match &self.kind {
            SkillKind::Primitive(p) => &p.effect,
            SkillKind::Composite(c) => c.effect(),
        }
    }
}

/// A checked, lowered domain: the domain file plus every `use`d library,
/// names resolved. Skills keep source order, files in `use` order; a
/// composite only refers to skills with smaller ids.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Domain {
    pub name: String,
    pub vars: Vec<String>,
    pub skills: Vec<Skill>,
    /// Probability of the paper's noise `g` after every executed step.
    pub noise: f64,
    pub start: State,
    pub curriculum: Vec<Cube>,
    pub goal: Option<Cube>,
}

impl Domain {
    pub fn num_vars(&self) -> usize {
        self.vars.len()
    }

    pub fn var_id(&self, name: &str) -> Option<VarId> {
        self.vars.iter().position(|v| v == name)
    }

    pub fn skill_id(&self, name: &str) -> Option<SkillId> {
        self.skills.iter().position(|s| s.name == name)
    }

    /// What the agent believes about primitive `id`'s condition
    /// ([`Primitive::believed`]); `None` for `pre ?`, a composite or no
    /// such skill.
    pub fn believed(&self, id: SkillId) -> Option<&Condition> {
        self.skills.get(id)?.as_primitive()?.believed()
    }

    /// Ids of the primitive skills, ascending.
    pub fn primitives(&self) -> impl Iterator<Item = SkillId> + '_ {
        self.skills
            .iter()
            .enumerate()
            .filter(|(_, s)| s.is_primitive())
            .map(|(i, _)| i)
    }

    /// A cube written as `.hpd` source: `a & !b`, or `none` when empty.
    pub fn cube_to_string(&self, c: &Cube) -> String {
        if c.is_empty() {
            return "none".to_string();
        }
        c.literals()
            .map(|(v, val)| {
                if val {
                    self.vars[v].clone()
                } else {
                    format!("!{}", self.vars[v])
                }
            })
            .collect::<Vec<_>>()
            .join(" & ")
    }

    /// A condition written as `.hpd` source; cubes joined by ` | `.
    pub fn condition_to_string(&self, c: &Condition) -> String {
        if c.cubes.is_empty() {
            // Unsatisfiable; the language has no literal for it, and the
            // checker never produces it from source.
            return "!none".to_string();
        }
        if c.is_always() {
            return "none".to_string();
        }
        let parts: Vec<String> = c.cubes.iter().map(|k| self.cube_to_string(k)).collect();
        if parts.len() == 1 {
            parts.into_iter().next().unwrap_or_default()
        } else {
            parts
                .iter()
                .map(|p| {
                    if p.contains('&') {
                        format!("({p})")
                    } else {
                        p.clone()
                    }
                })
                .collect::<Vec<_>>()
                .join(" | ")
        }
    }

    /// An effect written as `.hpd` effect literals: `stick, !drawer_open`.
    pub fn effect_to_string(&self, e: &Effect) -> String {
        e.literals()
            .map(|(v, val)| {
                if val {
                    self.vars[v].clone()
                } else {
                    format!("!{}", self.vars[v])
                }
            })
            .collect::<Vec<_>>()
            .join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn union_with_words_agrees_with_the_dense_union() {
        let a = Cube::from_literals(130, [(0, true), (64, false), (129, true)]);
        for b in [
            Cube::from_literals(130, [(0, false), (1, true), (100, false), (129, true)]),
            Cube::empty(130),
            Cube::from_literals(130, [(64, true), (65, true)]),
        ] {
            let mut dense = a.clone();
            dense.union_assign(&b);
            let mut words = a.clone();
            words.union_assign_words(&CubeWords::of(&b));
            assert_eq!(words, dense);
        }
    }

    #[test]
    fn cube_distance_and_union() {
        let c = Cube::from_literals(4, [(0, true), (2, false)]);
        let s = Bits::from_indices(4, [2]);
        assert_eq!(c.distance(&s), 2);
        assert!(!c.holds(&s));
        assert!(c.holds(&Bits::from_indices(4, [0, 1])));
        let d = Cube::from_literals(4, [(0, false), (3, true)]);
        let u = c.union(&d);
        assert_eq!(
            u.literals().collect::<Vec<_>>(),
            vec![(0, true), (2, false), (3, true)]
        );
        let mut r = u.clone();
        r.remove_matching(&Cube::from_literals(4, [(0, true), (3, false)]));
        assert_eq!(
            r.literals().collect::<Vec<_>>(),
            vec![(2, false), (3, true)]
        );
    }

    #[test]
    fn effect_composition_later_wins() {
        let a = Effect::from_literals(3, [(0, true), (1, true)]);
        let b = Effect::from_literals(3, [(1, false)]);
        let ab = a.then(&b);
        assert_eq!(
            ab.literals().collect::<Vec<_>>(),
            vec![(0, true), (1, false)]
        );
        let mut s = Bits::zeros(3);
        ab.apply(&mut s);
        assert!(ab.holds_in(&s));
    }

    /// Cube and effect operations answer as their literals, whatever the
    /// representation of each side (dense accumulators, sparse cubes,
    /// compacted ones) on a domain large enough to be sparse.
    mod representations {
        use super::*;
        use proptest::prelude::*;
        use std::collections::BTreeMap;

        const N: usize = 64 * 40;

        fn lits() -> impl Strategy<Value = BTreeMap<VarId, bool>> {
            // Few literals (sparse) to many (past a quarter of the words).
            // Variables from 80 spread over all the words, so that two
            // cubes often share some (conflicts, matches).
            let var = || (0..80usize).prop_map(|k| k * 31 + k % 3);
            prop_oneof![
                proptest::collection::btree_map(var(), any::<bool>(), 0..6),
                proptest::collection::btree_map(var(), any::<bool>(), 0..40),
            ]
        }

        /// The cube in one of three forms: sparse, dense, or built dense
        /// and compacted.
        fn cube(l: &BTreeMap<VarId, bool>, form: u8) -> Cube {
            match form % 3 {
                0 => Cube::from_literals(N, l.iter().map(|(&v, &b)| (v, b))),
                1 => {
                    let mut c = Cube::empty_dense(N);
                    for (&v, &b) in l {
                        c.mask.set(v, true);
                        c.values.set(v, b);
                    }
                    c
                }
                _ => {
                    let mut c = cube(l, 1);
                    c.compact();
                    c
                }
            }
        }

        fn literals(c: &Cube) -> BTreeMap<VarId, bool> {
            c.literals().collect()
        }

        proptest! {
            #![proptest_config(ProptestConfig::with_cases(200))]

            #[test]
            fn cube_operations_answer_as_their_literals(
                a in lits(), b in lits(), fa in 0u8..3, fb in 0u8..3,
                state in proptest::collection::btree_set(0..N, 0..300),
            ) {
                let (x, y) = (cube(&a, fa), cube(&b, fb));
                prop_assert_eq!(literals(&x), a.clone());
                // Union: `self`'s value wins a conflict.
                let mut want = b.clone();
                want.extend(a.iter().map(|(&v, &val)| (v, val)));
                let mut u = x.clone();
                u.union_assign(&y);
                prop_assert_eq!(literals(&u), want.clone());
                let mut uw = x.clone();
                uw.union_assign_words(&CubeWords::of(&y));
                prop_assert_eq!(literals(&uw), want.clone());
                prop_assert_eq!(&CubeWords::of(&u), &{
                    let mut w = CubeWords::of(&x);
                    w.union_assign(&CubeWords::of(&y));
                    w
                });
                // Remove matching: drop literals `other` has with the same value.
                let kept: BTreeMap<VarId, bool> = a
                    .iter()
                    .filter(|(v, val)| b.get(v) != Some(val))
                    .map(|(&v, &val)| (v, val))
                    .collect();
                let mut r = x.clone();
                r.remove_matching(&y);
                prop_assert_eq!(literals(&r), kept.clone());
                let mut rw = CubeWords::of(&x);
                rw.remove_matching(&CubeWords::of(&y));
                prop_assert_eq!(literals(&rw.to_cube(N)), kept);
                prop_assert_eq!(
                    x.conflicts_with(&y),
                    a.iter().any(|(v, val)| b.get(v).is_some_and(|w| w != val))
                );
                // Against a dense state.
                let s = Bits::from_indices(N, state.iter().copied());
                let unsat: BTreeMap<VarId, bool> = a
                    .iter()
                    .filter(|(&v, &val)| state.contains(&v) != val)
                    .map(|(&v, &val)| (v, val))
                    .collect();
                prop_assert_eq!(x.holds(&s), unsat.is_empty());
                prop_assert_eq!(x.distance(&s), unsat.len());
                prop_assert_eq!(literals(&x.unsatisfied_in(&s)), unsat.clone());
                let words = CubeWords::of(&x);
                prop_assert_eq!(words.holds(&s), unsat.is_empty());
                prop_assert_eq!(words.distance(&s), unsat.len());
                // Ordered and equal as their literals, not their storage.
                prop_assert!(x == cube(&a, fa + 1));
                prop_assert_eq!(x.cmp(&y), cube(&a, 1).cmp(&cube(&b, 1)));
                // The same literals as an effect.
                let e = Effect::from_literals(N, a.iter().map(|(&v, &val)| (v, val)));
                let mut applied = s.clone();
                e.apply(&mut applied);
                let mut by_words = s.clone();
                EffectWords::of(&e).apply(&mut by_words);
                prop_assert_eq!(&applied, &by_words);
                prop_assert!(x.holds(&applied));
                prop_assert_eq!(EffectWords::of(&e).holds_in(&s), unsat.is_empty());
                prop_assert_eq!(e.holds_in(&s), unsat.is_empty());
            }
        }
    }
}
