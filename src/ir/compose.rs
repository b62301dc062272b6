//! Composite semantics: what a plan needs and what it does, worked out
//! from its steps. The one derivation the checker, the library, refinement
//! and export all use.
//!
//! What it is for: the paper's (Skill learning) and the reference's
//! `Skill.get_condition` rule, written once. A composite's condition is
//! its plan's condition worked *backwards*: start from the last step's
//! condition; for each earlier step, remove what that step achieves and add
//! its own condition (where both name a variable, the later requirement is
//! kept). Its effect is the steps' effects composed *forwards* (later
//! writes win), and its side effects are that effect less the intended
//! one. Forwards, too, whether a plan can run: from what is known to hold
//! before it, each step must find one alternative of its condition among
//! the literals known so far ([`first_unmet`]); a plan whose steps'
//! conditions no choice of alternatives makes consistent (a step needs a
//! literal an earlier step made false, by its effect or by needing the
//! other value) can run from no state at all ([`derive`]'s
//! [`Blocked`]).
//!
//! The callers differ in how a step's condition and effect are had, not in
//! the rule, so the walk is generic over both: [`Literals`] is the set
//! representation (the checker's sorted literal lists, dense or sparse
//! [`Cube`]s, [`CubeWords`], [`SparseCube`]s), and [`PlanSteps`] says how
//! to get step `i`'s condition and effect (asked at one state, at the
//! states a noise-free replay reaches, from a memo, with a work budget).
//! Generic rather than one representation: the library asks composite
//! conditions of states at 10,000 variables on [`CubeWords`] and
//! refinement on [`SparseCube`]s; converting to one form per step was what
//! the separate copies had been written to avoid.
//!
//! What it must never do: recurse (a step's own condition is the caller's
//! to compute, with its own depth or cycle guard), ask a step twice, or ask
//! in another order than from the last step to the first (a learner's
//! sampled conditions draw from the caller's generator in that order).

use super::{Cube, CubeWords, SparseCube, VarId};
use std::borrow::Cow;

/// A literal: a variable and the value it must have (or gets).
pub type Lit = (VarId, bool);

/// A set of literals, as the backward walk combines them.
pub trait Literals: Clone {
    /// Drop the literals `achieved` has with the same value: an earlier
    /// step achieves them.
    fn remove_matching(&mut self, achieved: &Self);
    /// Add `earlier`'s literals; where both name a variable, `self`'s (the
    /// later requirement) is kept.
    fn union_assign(&mut self, earlier: &Self);
}

impl Literals for Cube {
    fn remove_matching(&mut self, achieved: &Cube) {
        Cube::remove_matching(self, achieved);
    }
    fn union_assign(&mut self, earlier: &Cube) {
        Cube::union_assign(self, earlier);
    }
}

impl Literals for CubeWords {
    fn remove_matching(&mut self, achieved: &CubeWords) {
        CubeWords::remove_matching(self, achieved);
    }
    fn union_assign(&mut self, earlier: &CubeWords) {
        CubeWords::union_assign(self, earlier);
    }
}

impl Literals for SparseCube {
    fn remove_matching(&mut self, achieved: &SparseCube) {
        SparseCube::remove_matching(self, achieved);
    }
    fn union_assign(&mut self, earlier: &SparseCube) {
        SparseCube::union_assign(self, earlier);
    }
}

/// Sorted by variable, each variable once (the checker's cubes).
impl Literals for Vec<Lit> {
    fn remove_matching(&mut self, achieved: &Vec<Lit>) {
        super::sparse::remove_matching_in(self, achieved);
    }
    fn union_assign(&mut self, earlier: &Vec<Lit>) {
        if !earlier.is_empty() {
            *self = super::sparse::union_first_wins(self, earlier);
        }
    }
}

/// The steps of one plan, as [`condition`] asks them.
pub trait PlanSteps {
    type Lits: Literals;
    /// Why a step could not be had (a work budget, a cycle, a dangling
    /// reference); `std::convert::Infallible` where nothing can fail.
    type Error;
    /// How many steps the plan has.
    fn len(&self) -> usize;
    /// Whether the plan has no step.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Step `i`'s condition.
    fn condition(&mut self, i: usize) -> Result<Cow<'_, Self::Lits>, Self::Error>;
    /// What step `i` achieves, as literals (its effect as the values it
    /// writes).
    fn achieves(&mut self, i: usize) -> Result<Cow<'_, Self::Lits>, Self::Error>;
}

/// The condition of a plan, worked backwards (see the module): every
/// step's condition is asked once, from the last step to the first, and
/// what an earlier step achieves just before its condition. `None` for an
/// empty plan (the caller's empty set: no requirement).
pub fn condition<S: PlanSteps + ?Sized>(steps: &mut S) -> Result<Option<S::Lits>, S::Error> {
    let Some(last) = steps.len().checked_sub(1) else {
        return Ok(None);
    };
    let mut cond = steps.condition(last)?.into_owned();
    for i in (0..last).rev() {
        cond.remove_matching(&*steps.achieves(i)?);
        cond.union_assign(&*steps.condition(i)?);
    }
    Ok(Some(cond))
}

/// A step, forwards: the alternatives of its condition (one cube each; a
/// conjunction is one, `none` one empty cube) and what it achieves, as
/// sorted literal lists.
#[derive(Debug, Clone, Copy)]
pub struct Step<'a> {
    pub alternatives: &'a [Vec<Lit>],
    pub achieves: &'a [Lit],
}

/// Where a plan started where `known` holds first reaches a step none of
/// whose alternatives holds in what is known by then: that step, and the
/// literals its closest alternative (fewest missing; ties to the first)
/// lacks. A literal is known when `known` or an earlier step's effect says
/// so (the later says last). `None`: every step finds its condition.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Unmet {
    pub step: usize,
    pub missing: Vec<Lit>,
    /// Whether what is known gives some missing literal the other value
    /// (rather than saying nothing of its variable).
    pub contradicted: bool,
}

/// See [`Unmet`]. `known` is a sorted literal list.
pub fn first_unmet<'a>(known: &[Lit], steps: impl IntoIterator<Item = Step<'a>>) -> Option<Unmet> {
    let mut known = known.to_vec();
    for (i, step) in steps.into_iter().enumerate() {
        let missing = step
            .alternatives
            .iter()
            .map(|alt| {
                alt.iter()
                    .copied()
                    .filter(|&(v, x)| value(&known, v) != Some(x))
                    .collect::<Vec<_>>()
            })
            .min_by_key(Vec::len)
            .unwrap_or_default();
        if !missing.is_empty() {
            let contradicted = missing.iter().any(|&(v, _)| value(&known, v).is_some());
            return Some(Unmet {
                step: i,
                missing,
                contradicted,
            });
        }
        known = super::sparse::then(&known, step.achieves);
    }
    None
}

/// A step of a plan that can run from no state ([`derive`]): whatever
/// alternatives the earlier steps' conditions take, each alternative of
/// its condition needs a literal whose variable an earlier step left with
/// the other value (noise aside), and nothing in between changed it. An
/// earlier step leaves a value by setting it, or by needing it (a step's
/// condition holds when it runs). `needs` is the first such literal of its
/// first alternative under the closest choices, and `by` the step that
/// last set or needed the other value.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Blocked {
    pub step: usize,
    pub needs: Lit,
    pub by: usize,
    /// Whether step `by` sets the other value (else it needs it).
    pub by_effect: bool,
}

/// What a plan derives as `hpdc check` derives it (the checker's view of a
/// composite, which export must agree with): the condition, the effect,
/// and the first step that can run from no state.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Derived {
    pub pre: Vec<Lit>,
    pub effect: Vec<Lit>,
    pub blocked: Option<Blocked>,
}

/// How many choices [`derive`] may try before it settles for the
/// closest alternatives: plans are short and few steps have alternatives,
/// but their combinations multiply.
const CHOICE_BUDGET: usize = 10_000;

/// [`Derived`] for a plan of `steps`, from a start state where variable
/// `v` has value `start(v)`.
///
/// Forwards, each step's alternative is chosen so that the plan can run:
/// an alternative is open when nothing earlier rules it out (an earlier
/// step's chosen condition or effect giving one of its variables the other
/// value); of a step's open alternatives the closest to the state the plan
/// has produced so far comes first (fewest unsatisfied literals, ties to
/// the first written: the planner's choice), and a later step with none
/// open makes the search try the next earlier choice. So where the
/// closest choices work they are the ones taken. When no choice works the
/// plan can run from no state: it is [`Blocked`] at the step the closest
/// choices could not pass, and those choices are its condition. (Past
/// [`CHOICE_BUDGET`] tries, the closest choices are taken and nothing is
/// said.) The effects are composed forwards and the chosen conditions
/// worked backwards ([`condition`]).
pub fn derive(start: &dyn Fn(VarId) -> bool, steps: &[Step<'_>]) -> Derived {
    // The state the plan has produced before each step (start values
    // overlaid with effects: independent of the choices), and the effect.
    let mut written: Vec<Lit> = Vec::new();
    let mut order: Vec<Vec<usize>> = Vec::with_capacity(steps.len());
    let mut effect: Vec<Lit> = Vec::new();
    for step in steps {
        let now = |v: VarId| value(&written, v).unwrap_or_else(|| start(v));
        let distance = |alt: &Vec<Lit>| alt.iter().filter(|&&(v, x)| now(v) != x).count();
        let mut by_distance: Vec<usize> = (0..step.alternatives.len()).collect();
        by_distance.sort_by_key(|&a| (distance(&step.alternatives[a]), a));
        order.push(by_distance);
        written = super::sparse::then(&written, step.achieves);
        effect = super::sparse::then(&effect, step.achieves);
    }
    let mut budget = CHOICE_BUDGET;
    let mut picks = Vec::with_capacity(steps.len());
    let (picks, blocked) = if choose(steps, &order, &Decided::new(), &mut picks, &mut budget) {
        (picks, None)
    } else {
        closest_choices(steps, &order, budget > 0)
    };
    let conds: Vec<Vec<Lit>> = picks
        .iter()
        .zip(steps)
        .map(|(&a, step)| step.alternatives.get(a).cloned().unwrap_or_default())
        .collect();
    let effects: Vec<Vec<Lit>> = steps.iter().map(|s| s.achieves.to_vec()).collect();
    let mut chosen = Chosen {
        conds: &conds,
        effects: &effects,
    };
    let pre = match condition(&mut chosen) {
        Ok(pre) => pre.unwrap_or_default(),
        Err(never) => match never {},
    };
    Derived {
        pre,
        effect,
        blocked,
    }
}

/// What the steps so far decide for certain, by variable: the value, the
/// step that decided it and whether by its effect (else by its chosen
/// condition), sorted by variable.
type Decided = Vec<(VarId, bool, usize, bool)>;

fn decide(known: &mut Decided, lits: &[Lit], step: usize, by_effect: bool) {
    for &(v, x) in lits {
        match known.binary_search_by_key(&v, |&(w, ..)| w) {
            Ok(k) => known[k] = (v, x, step, by_effect),
            Err(k) => known.insert(k, (v, x, step, by_effect)),
        }
    }
}

/// The first literal of `alt` that `known` gives the other value, as a
/// [`Blocked`] of step `step`.
fn ruled_out(known: &Decided, alt: &[Lit], step: usize) -> Option<Blocked> {
    alt.iter().find_map(|&(v, x)| {
        let k = known.binary_search_by_key(&v, |&(w, ..)| w).ok()?;
        let (_, y, by, by_effect) = known[k];
        (y != x).then_some(Blocked {
            step,
            needs: (v, x),
            by,
            by_effect,
        })
    })
}

/// Depth-first: extend `picks` (the alternative chosen for each step so
/// far, with `known` what they decide) to every step so that each chosen
/// alternative is open. `false` when none does or the budget ran out.
fn choose(
    steps: &[Step<'_>],
    order: &[Vec<usize>],
    known: &Decided,
    picks: &mut Vec<usize>,
    budget: &mut usize,
) -> bool {
    let i = picks.len();
    let Some(step) = steps.get(i) else {
        return true;
    };
    // No alternative at all (a condition that never holds): nothing to
    // choose, and nothing it decides.
    if step.alternatives.is_empty() {
        picks.push(0);
        let mut next = known.clone();
        decide(&mut next, step.achieves, i, true);
        if choose(steps, order, &next, picks, budget) {
            return true;
        }
        picks.pop();
        return false;
    }
    for &a in &order[i] {
        if *budget == 0 {
            return false;
        }
        *budget -= 1;
        let alt = &step.alternatives[a];
        if ruled_out(known, alt, i).is_some() {
            continue;
        }
        let mut next = known.clone();
        decide(&mut next, alt, i, false);
        decide(&mut next, step.achieves, i, true);
        picks.push(a);
        if choose(steps, order, &next, picks, budget) {
            return true;
        }
        picks.pop();
    }
    false
}

/// The closest choices, open ones first, and (when `exhaustive`: the
/// search saw every combination fail) where they get stuck.
fn closest_choices(
    steps: &[Step<'_>],
    order: &[Vec<usize>],
    exhaustive: bool,
) -> (Vec<usize>, Option<Blocked>) {
    let mut known = Decided::new();
    let mut picks = Vec::with_capacity(steps.len());
    let mut blocked = None;
    for (i, step) in steps.iter().enumerate() {
        let open = order[i]
            .iter()
            .copied()
            .find(|&a| ruled_out(&known, &step.alternatives[a], i).is_none());
        let a = match open {
            Some(a) => a,
            None => {
                if blocked.is_none() && !step.alternatives.is_empty() {
                    blocked = ruled_out(&known, &step.alternatives[0], i);
                }
                order[i].first().copied().unwrap_or(0)
            }
        };
        if let Some(alt) = step.alternatives.get(a) {
            decide(&mut known, alt, i, false);
        }
        decide(&mut known, step.achieves, i, true);
        picks.push(a);
    }
    (picks, blocked.filter(|_| exhaustive))
}

/// A plan's chosen step conditions and effects, for the backward walk.
struct Chosen<'a> {
    conds: &'a [Vec<Lit>],
    effects: &'a [Vec<Lit>],
}

impl PlanSteps for Chosen<'_> {
    type Lits = Vec<Lit>;
    type Error = std::convert::Infallible;
    fn len(&self) -> usize {
        self.conds.len()
    }
    fn condition(&mut self, i: usize) -> Result<Cow<'_, Vec<Lit>>, Self::Error> {
        Ok(Cow::Borrowed(&self.conds[i]))
    }
    fn achieves(&mut self, i: usize) -> Result<Cow<'_, Vec<Lit>>, Self::Error> {
        Ok(Cow::Borrowed(&self.effects[i]))
    }
}

/// The value sorted literal list `lits` gives `v`.
fn value(lits: &[Lit], v: VarId) -> Option<bool> {
    lits.binary_search_by_key(&v, |&(w, _)| w)
        .ok()
        .map(|k| lits[k].1)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A plan of precomputed steps, on sorted literal lists.
    struct Fixed {
        conds: Vec<Vec<Lit>>,
        effects: Vec<Vec<Lit>>,
        asked: Vec<String>,
    }

    impl PlanSteps for Fixed {
        type Lits = Vec<Lit>;
        type Error = std::convert::Infallible;
        fn len(&self) -> usize {
            self.conds.len()
        }
        fn condition(&mut self, i: usize) -> Result<Cow<'_, Vec<Lit>>, Self::Error> {
            self.asked.push(format!("c{i}"));
            Ok(Cow::Borrowed(&self.conds[i]))
        }
        fn achieves(&mut self, i: usize) -> Result<Cow<'_, Vec<Lit>>, Self::Error> {
            self.asked.push(format!("e{i}"));
            Ok(Cow::Borrowed(&self.effects[i]))
        }
    }

    #[test]
    fn the_condition_is_worked_backwards_and_later_requirements_win() {
        // p0 needs a and sets b; p1 needs b & !c; p2 needs c... (c set by
        // p1): the plan needs a and !c; p2's `c` is achieved by p1.
        let mut plan = Fixed {
            conds: vec![
                vec![(0, true)],
                vec![(1, true), (2, false)],
                vec![(2, true)],
            ],
            effects: vec![vec![(1, true)], vec![(2, true)], vec![(3, true)]],
            asked: Vec::new(),
        };
        let c = condition(&mut plan).unwrap();
        assert_eq!(c, Some(vec![(0, true), (2, false)]));
        assert_eq!(plan.asked, ["c2", "e1", "c1", "e0", "c0"]);
        // A conflict keeps the later requirement: p1 needs !a, p0 needs a.
        let mut plan = Fixed {
            conds: vec![vec![(0, true)], vec![(0, false)]],
            effects: vec![vec![(1, true)], vec![]],
            asked: Vec::new(),
        };
        assert_eq!(condition(&mut plan).unwrap(), Some(vec![(0, false)]));
        let mut empty = Fixed {
            conds: vec![],
            effects: vec![],
            asked: Vec::new(),
        };
        assert_eq!(condition(&mut empty).unwrap(), None);
    }

    fn steps<'a>(conds: &'a [Vec<Vec<Lit>>], effects: &'a [Vec<Lit>]) -> Vec<Step<'a>> {
        conds
            .iter()
            .zip(effects)
            .map(|(alternatives, achieves)| Step {
                alternatives,
                achieves,
            })
            .collect()
    }

    #[test]
    fn a_step_whose_need_an_earlier_step_undid_blocks_the_plan() {
        // p0 sets a; p1 sets b; p2 needs !a: blocked by p0.
        let conds = [vec![vec![]], vec![vec![]], vec![vec![(0, false)]]];
        let effects = [vec![(0, true)], vec![(1, true)], vec![(2, true)]];
        assert_eq!(
            derive(&|_| false, &steps(&conds, &effects)).blocked,
            Some(Blocked {
                step: 2,
                needs: (0, false),
                by: 0,
                by_effect: true,
            })
        );
        // A step that needs `!a` before one that needs `a`, with nothing
        // setting `a` between: blocked by the first one's need.
        let conds = [vec![vec![(0, false)]], vec![vec![]], vec![vec![(0, true)]]];
        let effects = [vec![(1, true)], vec![(2, true)], vec![(3, true)]];
        assert_eq!(
            derive(&|_| false, &steps(&conds, &effects)).blocked,
            Some(Blocked {
                step: 2,
                needs: (0, true),
                by: 0,
                by_effect: false,
            })
        );
        // A step in between that sets `!a` again unblocks the first case.
        let conds = [vec![vec![]], vec![vec![]], vec![vec![(0, false)]]];
        let effects = [vec![(0, true)], vec![(0, false)], vec![(2, true)]];
        assert_eq!(derive(&|_| false, &steps(&conds, &effects)).blocked, None);
        // One alternative the earlier steps leave possible is enough.
        let conds = [
            vec![vec![]],
            vec![vec![]],
            vec![vec![(0, false)], vec![(3, true)]],
        ];
        let effects = [vec![(0, true)], vec![(1, true)], vec![(2, true)]];
        assert_eq!(derive(&|_| false, &steps(&conds, &effects)).blocked, None);
    }

    #[test]
    fn an_alternative_an_earlier_step_rules_out_is_not_chosen() {
        // p0 needs !a; p1 needs a | b: `a` is closer (a tie, first
        // written) but p0 rules it out, so the plan needs !a & b.
        let conds = [
            vec![vec![(0, false)]],
            vec![vec![(0, true)], vec![(1, true)]],
        ];
        let effects = [vec![(2, true)], vec![(3, true)]];
        let d = derive(&|_| false, &steps(&conds, &effects));
        assert_eq!(d.pre, vec![(0, false), (1, true)]);
        assert_eq!(d.effect, vec![(2, true), (3, true)]);
        assert_eq!(d.blocked, None);
        // Without p0 the closest alternative is chosen.
        let d = derive(&|_| false, &steps(&conds[1..], &effects[1..]));
        assert_eq!(d.pre, vec![(0, true)]);
    }

    #[test]
    fn a_closer_choice_that_blocks_a_later_step_is_given_up() {
        // p0 needs a | !c and clears a; p1 needs a | c. `!c` is closer for
        // p0 (nothing holds at the start), but then p1 has nothing open:
        // p0 takes `a`, p1 `c`.
        let conds = [
            vec![vec![(0, true)], vec![(2, false)]],
            vec![vec![(0, true)], vec![(2, true)]],
        ];
        let effects = [vec![(0, false), (1, true)], vec![(0, false)]];
        let d = derive(&|_| false, &steps(&conds, &effects));
        assert_eq!(d.pre, vec![(0, true), (2, true)]);
        assert_eq!(d.blocked, None);
    }

    #[test]
    fn a_stated_condition_must_give_every_step_its_own() {
        let conds = [vec![vec![(0, true)]], vec![vec![(1, true), (2, true)]]];
        let effects = [vec![(1, true)], vec![]];
        // `a` is known; p0 gives b; p1 still lacks c.
        assert_eq!(
            first_unmet(&[(0, true)], steps(&conds, &effects)),
            Some(Unmet {
                step: 1,
                missing: vec![(2, true)],
                contradicted: false,
            })
        );
        assert_eq!(
            first_unmet(&[(0, true), (2, true)], steps(&conds, &effects)),
            None
        );
        // Nothing known: the first step lacks `a`.
        assert_eq!(
            first_unmet(&[], steps(&conds, &effects)),
            Some(Unmet {
                step: 0,
                missing: vec![(0, true)],
                contradicted: false,
            })
        );
        // Known the other way: contradicted.
        assert_eq!(
            first_unmet(&[(0, false)], steps(&conds, &effects)).map(|u| u.contradicted),
            Some(true)
        );
    }
}
