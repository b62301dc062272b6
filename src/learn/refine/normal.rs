//! The normal form of a learned skill's plan (`--normal-form`, on in the
//! `hpdc` profile): what makes two runs that learned the same thing write
//! the same skill (issue #19, seed-stable exports).
//!
//! What it is for: a refined plan keeps whatever its training trajectory
//! did, and a noisy or exploring trajectory did more than the skill needs
//! (`achieve_necklace` that also fetched `string`), in an order the seed
//! chose (`get_string, get_wood` or `get_wood, get_string`). The normal
//! form drops every step whose removal keeps the desired effect achieved
//! with a derived condition no stronger (the condition worked backwards,
//! [`crate::ir::compose::condition`]), then orders steps that commute
//! canonically: each next step is the one of smallest stable name (what
//! export calls it: a primitive's name, `achieve_…` for a learned skill)
//! among those whose dependencies are placed.
//!
//! What it must never do: make a plan longer or its condition stronger,
//! lose the desired effect, return a plan that cannot run from the
//! trajectory's start state (each candidate is replayed noise-free from
//! it, and kept only if every step finds its condition), or draw from the
//! run's generator (the caller's oracle asks with a copy of it, so the
//! run's random stream does not depend on how many questions it asked).

use crate::ir::compose::{self, PlanSteps};
use crate::ir::hash::FastMap;
use crate::ir::{Cube, Domain, Effect, SparseCube, State, VarId};
use crate::library::facts::{FactsError, Oracle, SkillFacts};
use crate::library::{SkillLibrary, SkillRef};
use std::borrow::Cow;
use std::collections::hash_map::Entry;
use std::collections::BTreeSet;
use std::rc::Rc;

/// The normal form of `plan` for desired effect `desired`, from `start`
/// (the trajectory's start state); `plan` itself when it does not run
/// from there or already is one.
pub fn normal_form(
    plan: Vec<SkillRef>,
    desired: &Cube,
    start: &State,
    domain: &Domain,
    facts: &mut SkillFacts<'_>,
    oracle: &mut dyn Oracle,
) -> Result<Vec<SkillRef>, FactsError> {
    // One primitive step: nothing to drop or order, and nothing to ask
    // (its condition and effect are the domain's).
    if let [SkillRef::Primitive(_)] = plan[..] {
        return Ok(plan);
    }
    let mut eval = Eval {
        desired: desired.literals().collect(),
        start,
        facts,
        oracle,
        conditions: FastMap::default(),
        effects: FastMap::default(),
        state: None,
        last: Vec::new(),
    };
    let Some(mut best) = eval.run(&plan)? else {
        return Ok(plan);
    };
    let mut plan = plan;
    // With a state-free model nothing a replay asks depends on the state
    // or draws, so a plan that starts like the current one starts from
    // where the current one's replay was after those steps (each of which
    // found its condition then): kept as the sweep goes, `prefix` is the
    // current plan's replay up to step `i`. Otherwise every candidate is
    // replayed from the start, as each question may depend on its state.
    let reuse_prefix = eval.facts.is_state_free();
    // Drop steps, first to last, until a whole sweep drops none: a drop
    // can make an earlier step idle (it only served the dropped one).
    loop {
        let mut dropped = false;
        let mut i = 0;
        let mut prefix = Prefix::default();
        while i < plan.len() && plan.len() > 1 {
            let mut shorter = plan.clone();
            shorter.remove(i);
            let found = match reuse_prefix {
                true => eval.run_after(&prefix, &shorter[i..])?,
                false => eval.run(&shorter)?,
            };
            match found {
                Some(found) if no_stronger(&found.cond, &best.cond) => {
                    plan = shorter;
                    best = found;
                    dropped = true;
                }
                _ => {
                    if reuse_prefix {
                        eval.extend(&mut prefix, plan[i], &best, i);
                    }
                    i += 1;
                }
            }
        }
        if !dropped {
            break;
        }
    }
    let ordered = canonical_order(&plan, &best, domain, eval.facts.library());
    if ordered != plan {
        if let Some(found) = eval.run(&ordered)? {
            if no_stronger(&found.cond, &best.cond) {
                return Ok(ordered);
            }
        }
    }
    Ok(plan)
}

/// Whether condition `new` asks nothing `old` does not: each of its
/// literals is one of `old`'s.
fn no_stronger(new: &SparseCube, old: &SparseCube) -> bool {
    new.literals().all(|(v, x)| old.value_of(v) == Some(x))
}

/// A plan as replayed: each step's condition (asked in the state before
/// it) and effect, and the plan's derived condition.
struct Replay {
    conds: Vec<Rc<SparseCube>>,
    effects: Vec<Rc<SparseCube>>,
    cond: SparseCube,
}

/// The normal form replays many plans made of the same few steps (every
/// plan it tries is its input less some steps, or reordered), so what it
/// asks the facts about a step is asked once: its effect, and its
/// condition when the condition model answers the same in every state
/// ([`SkillFacts::is_state_free`]; otherwise it is asked in each state,
/// as the oracle may answer by state). Asked again, the facts would give
/// the same answer (they memoise it, and the work budget restarts at each
/// question, a memoised answer costing what it cost), and the first
/// question about a step comes where it came before, so a plan replays as
/// it did, errors included.
struct Eval<'e, 'f, 'a> {
    /// The desired literals, in order.
    desired: Vec<(VarId, bool)>,
    start: &'e State,
    facts: &'f mut SkillFacts<'a>,
    oracle: &'e mut dyn Oracle,
    /// A step's condition, with a state-free model.
    conditions: FastMap<SkillRef, Rc<SparseCube>>,
    /// A step's effect, and the same as a cube (what it achieves).
    effects: FastMap<SkillRef, (Effect, Rc<SparseCube>)>,
    /// Scratch: the replay's state, and per desired literal the value the
    /// last step writing its variable gave it.
    state: Option<State>,
    last: Vec<Option<bool>>,
}

/// The replay of a plan's first steps (each found its condition): the
/// state after them (`None`: none yet, the start state), per desired
/// literal the value the last of them writing its variable gave it, and
/// their conditions and effects.
#[derive(Default)]
struct Prefix {
    state: Option<State>,
    last: Vec<Option<bool>>,
    conds: Vec<Rc<SparseCube>>,
    effects: Vec<Rc<SparseCube>>,
}

impl Eval<'_, '_, '_> {
    /// `plan` replayed noise-free from the start state: `None` when a step
    /// does not find its condition there, or the composed effect lacks a
    /// desired literal (no step writes its variable, or the last one that
    /// does writes the other value).
    fn run(&mut self, plan: &[SkillRef]) -> Result<Option<Replay>, FactsError> {
        self.run_after(&Prefix::default(), plan)
    }

    /// `prefix` extended by step `i` of the plan `replay` replayed: `r`,
    /// whose effect was asked then.
    fn extend(&self, prefix: &mut Prefix, r: SkillRef, replay: &Replay, i: usize) {
        let state = prefix.state.get_or_insert_with(|| self.start.clone());
        if prefix.last.is_empty() {
            prefix.last.resize(self.desired.len(), None);
        }
        // Asked when `replay` was made.
        debug_assert!(self.effects.contains_key(&r));
        if let Some((e, achieves)) = self.effects.get(&r) {
            e.apply(state);
            for (last, &(v, _)) in prefix.last.iter_mut().zip(&self.desired) {
                if let Some(x) = achieves.value_of(v) {
                    *last = Some(x);
                }
            }
        }
        prefix.conds.push(Rc::clone(&replay.conds[i]));
        prefix.effects.push(Rc::clone(&replay.effects[i]));
    }

    /// [`Eval::run`] of `prefix`'s steps then `plan`, from what `prefix`
    /// says its steps' replay reached.
    fn run_after(
        &mut self,
        prefix: &Prefix,
        plan: &[SkillRef],
    ) -> Result<Option<Replay>, FactsError> {
        let from = prefix.state.as_ref().unwrap_or(self.start);
        let state = match &mut self.state {
            Some(s) => {
                s.clone_from(from);
                s
            }
            None => self.state.insert(from.clone()),
        };
        self.last.clear();
        match prefix.last.is_empty() {
            true => self.last.resize(self.desired.len(), None),
            false => self.last.extend_from_slice(&prefix.last),
        }
        let state_free = self.facts.is_state_free();
        let mut conds = Vec::with_capacity(prefix.conds.len() + plan.len());
        let mut effects = Vec::with_capacity(prefix.conds.len() + plan.len());
        conds.extend(prefix.conds.iter().cloned());
        effects.extend(prefix.effects.iter().cloned());
        for &r in plan {
            let c = match self.conditions.get(&r) {
                Some(c) => Rc::clone(c),
                None => {
                    let c = Rc::new(std::sync::Arc::unwrap_or_clone(
                        self.facts.sparse_condition(r, state, self.oracle)?,
                    ));
                    if state_free {
                        self.conditions.insert(r, Rc::clone(&c));
                    }
                    c
                }
            };
            if !c.literals().all(|(v, x)| state.get(v) == x) {
                return Ok(None);
            }
            let (e, achieves) = match self.effects.entry(r) {
                Entry::Occupied(o) => o.into_mut(),
                Entry::Vacant(v) => {
                    let e = self.facts.effect(r)?;
                    let achieves = Rc::new(SparseCube::from_cube(&e.as_cube()));
                    v.insert((e, achieves))
                }
            };
            e.apply(state);
            for (last, &(v, _)) in self.last.iter_mut().zip(&self.desired) {
                if let Some(x) = achieves.value_of(v) {
                    *last = Some(x);
                }
            }
            conds.push(c);
            effects.push(Rc::clone(achieves));
        }
        let achieved = self
            .desired
            .iter()
            .zip(&self.last)
            .all(|(&(_, x), &last)| last == Some(x));
        if !achieved {
            return Ok(None);
        }
        let mut steps = Steps {
            conds: &conds,
            effects: &effects,
        };
        let cond = match compose::condition(&mut steps) {
            Ok(c) => c.unwrap_or_default(),
            Err(never) => match never {},
        };
        Ok(Some(Replay {
            conds,
            effects,
            cond,
        }))
    }
}

struct Steps<'s> {
    conds: &'s [Rc<SparseCube>],
    effects: &'s [Rc<SparseCube>],
}

impl PlanSteps for Steps<'_> {
    type Lits = SparseCube;
    type Error = std::convert::Infallible;
    fn len(&self) -> usize {
        self.conds.len()
    }
    fn condition(&mut self, i: usize) -> Result<Cow<'_, SparseCube>, Self::Error> {
        Ok(Cow::Borrowed(&self.conds[i]))
    }
    fn achieves(&mut self, i: usize) -> Result<Cow<'_, SparseCube>, Self::Error> {
        Ok(Cow::Borrowed(&self.effects[i]))
    }
}

/// The name export gives step `r`, as far as the learner knows it: a
/// primitive's (or written skill's) own, `achieve_…` after a learned
/// skill's index key (else its stated effect).
fn stable_name(r: SkillRef, domain: &Domain, library: &SkillLibrary) -> String {
    match r {
        SkillRef::Primitive(k) => domain
            .skills
            .get(k)
            .map_or_else(String::new, |s| s.name.clone()),
        SkillRef::Composite(c) => {
            let Some(k) = library.composites.get(c) else {
                return String::new();
            };
            let lits: Vec<(usize, bool)> = match k.key {
                Some(key) => vec![key],
                None => k.effect.literals().collect(),
            };
            let parts: Vec<String> = lits
                .into_iter()
                .map(|(v, val)| {
                    let name = domain.vars.get(v).map_or("", String::as_str);
                    match val {
                        true => name.to_string(),
                        false => format!("not_{name}"),
                    }
                })
                .collect();
            format!("achieve_{}", parts.join("_and_"))
        }
    }
}

/// `plan`'s steps with commuting ones in canonical order: step `j` after
/// an earlier step `i` that it depends on (one writes a variable the other
/// needs, or both write one), and otherwise smallest stable name first
/// (then the earlier step). The replay's conditions and effects decide.
fn canonical_order(
    plan: &[SkillRef],
    replay: &Replay,
    domain: &Domain,
    library: &SkillLibrary,
) -> Vec<SkillRef> {
    // A cube's variables, ascending and each once (a sparse cube's order).
    let vars = |c: &Rc<SparseCube>| -> Vec<usize> { c.literals().map(|(v, _)| v).collect() };
    let needs: Vec<Vec<usize>> = replay.conds.iter().map(vars).collect();
    let writes: Vec<Vec<usize>> = replay.effects.iter().map(vars).collect();
    let meets = |a: &[usize], b: &[usize]| {
        let (mut i, mut j) = (0, 0);
        while i < a.len() && j < b.len() {
            match a[i].cmp(&b[j]) {
                std::cmp::Ordering::Less => i += 1,
                std::cmp::Ordering::Greater => j += 1,
                std::cmp::Ordering::Equal => return true,
            }
        }
        false
    };
    let n = plan.len();
    let mut waiting = vec![0usize; n];
    let mut after: Vec<Vec<usize>> = vec![Vec::new(); n];
    for j in 0..n {
        for i in 0..j {
            if meets(&writes[i], &needs[j])
                || meets(&writes[j], &needs[i])
                || meets(&writes[i], &writes[j])
            {
                waiting[j] += 1;
                after[i].push(j);
            }
        }
    }
    let names: Vec<String> = plan
        .iter()
        .map(|&r| stable_name(r, domain, library))
        .collect();
    let mut ready: BTreeSet<(&str, usize)> = (0..n)
        .filter(|&j| waiting[j] == 0)
        .map(|j| (names[j].as_str(), j))
        .collect();
    let mut out = Vec::with_capacity(n);
    while let Some((_, i)) = ready.pop_first() {
        out.push(plan[i]);
        for &j in &after[i] {
            waiting[j] -= 1;
            if waiting[j] == 0 {
                ready.insert((names[j].as_str(), j));
            }
        }
    }
    out
}
