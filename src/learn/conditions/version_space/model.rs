//! The `version-space` [`ConditionModel`]: one [`VersionSpaceSkill`] per
//! primitive of a domain, the [`Frequency`] of the states every skill has
//! seen, and the choice of the skill a probe or an experiment tries.
//!
//! What it must never do: draw from any generator but the one it is handed,
//! look at the domain's true `pre`, or iterate a hash container.

use super::frequency::{state_hash, Frequency};
use super::VersionSpaceSkill;
use crate::ir::{Cube, Domain, SkillId, State};
use crate::learn::conditions::LearnerParams;
use crate::library::{Certainty, ConditionModel, ConditionSummary};
use crate::sim::Rng64;
use std::collections::BTreeSet;

/// `version-space` over every primitive of a domain.
pub struct VersionSpace {
    n: usize,
    skills: Vec<Option<VersionSpaceSkill>>,
    frequency: Frequency,
    probe_fewest: bool,
    /// Every variable some primitive's success has set: what the
    /// curriculum has made true, from which a never-succeeded skill's
    /// planning condition grows ([`VersionSpaceSkill::set_achieved`]).
    achieved: crate::ir::Bits,
    /// [`ConditionModel::summaries_version`]: bumped by an observation
    /// that changes the observed skill's summary condition.
    summaries_version: u64,
    /// Observations so far, and per skill the count at its last one: a
    /// skill's openness in a state changes only when that skill observes
    /// (it reads nothing but the skill's own record and the state).
    observations: u64,
    changed_at: Vec<u64>,
    /// The probe's open set in the last few states probed ([`OpenSets`]).
    open_sets: std::cell::RefCell<OpenSets>,
    /// What a full scan reads first of each skill, kept in one place
    /// ([`FastScan`]).
    fast: FastScan,
}

/// Per primitive, on contiguous words: its effect when it writes one word
/// only, whether it has succeeded, and while it has not, the words of its
/// failures' union ([`VersionSpaceSkill::openness_in`]'s first test).
/// A scan of a new state (no skill sampled there) answers "open" for a
/// skill never seen succeed whose effect does not hold and which has a
/// variable true that no failure had, without reading the skill's own
/// record: at 1,000 variables and skills the scan's time was the first
/// touch of a thousand records scattered over the heap (issue #21,
/// thirteenth session: `EffectWords::holds_in` a fifth of a learning run,
/// nearly all of it cache misses). Brought up to date by every
/// observation of the skill (the only change to its record). Exact: the
/// answer the record gives.
struct FastScan {
    words: usize,
    /// Per skill: `Some((word, set, clear))` for a primitive whose effect
    /// lies in one word, `None` otherwise (not a primitive, or asked of
    /// the record).
    effect: Vec<Option<(u32, u64, u64)>>,
    /// Per skill: true once it has succeeded (then the record answers).
    ready: Vec<bool>,
    /// Per skill, `words` words: the union of its failures while `ready`
    /// is false.
    union: Vec<u64>,
    /// Per [`state_hash`] of an observed state, the skills observed in a
    /// state of that hash, ascending (lookups only): a skill not listed
    /// under a state's hash never sampled that state.
    sampled_by: crate::ir::hash::FastMap<u64, Vec<u32>>,
}

impl FastScan {
    fn new(n: usize, skills: &[Option<VersionSpaceSkill>]) -> FastScan {
        let words = n.div_ceil(64);
        let effect = skills
            .iter()
            .map(|k| {
                let k = k.as_ref()?;
                match k.effect_words.words() {
                    [(i, set, clear)] => Some((*i as u32, *set, *clear)),
                    _ => None,
                }
            })
            .collect();
        FastScan {
            words,
            effect,
            ready: vec![false; skills.len()],
            union: vec![0; skills.len() * words],
            sampled_by: Default::default(),
        }
    }

    /// After an observation of skill `k` (record `l`) in `s`.
    fn update(&mut self, k: usize, l: &VersionSpaceSkill, s: &State) {
        let list = self.sampled_by.entry(state_hash(s)).or_default();
        if let Err(i) = list.binary_search(&(k as u32)) {
            list.insert(i, k as u32);
        }
        let ready = !l.successes.is_empty();
        self.ready[k] = ready;
        let row = &mut self.union[k * self.words..(k + 1) * self.words];
        if ready {
            return;
        }
        for (i, w) in row.iter_mut().enumerate() {
            *w = l.failure_union.word(i);
        }
    }

    /// `Some(1)` where skill `k` is open in `s` by the first test
    /// (see [`FastScan`]); `None`: ask the record. Only for a skill that
    /// never sampled `s` (not listed in [`Self::sampled_by`]).
    #[inline]
    fn open_unsampled(&self, k: usize, s: &State, n: usize) -> Option<u8> {
        let (i, set, clear) = self.effect[k]?;
        if self.ready[k] || s.len() != n {
            return None;
        }
        let w = s.word(i as usize);
        if set & !w == 0 && clear & w == 0 {
            // The effect holds: nothing to learn.
            return Some(0);
        }
        let row = &self.union[k * self.words..(k + 1) * self.words];
        s.nonzero_words()
            .any(|(i, w)| w & !row[i] != 0)
            .then_some(1)
    }
}

/// The probe's ranks (`openness`) of every primitive in a few recent
/// states, each brought up to date by recomputing only the skills that
/// observed since (issue #21: the scan of every primitive per probe was a
/// third of a learning run at 1,000 variables; most steps fail, leaving
/// the state and every other skill's belief as they were, and each
/// episode starts again from the same state). Exact: the ranks are what
/// a full scan would give.
#[derive(Default)]
struct OpenSets {
    entries: Vec<OpenSet>,
    /// The entry the next new state replaces (in turn: deterministic).
    next: usize,
}

struct OpenSet {
    state: State,
    rank: Vec<u8>,
    /// [`VersionSpace::observations`] when `rank` was last brought up to date.
    at: u64,
}

/// States whose open sets are kept: the current one and the episode's
/// start, with room for a plan's neighbours.
const OPEN_SETS: usize = 4;

impl VersionSpace {
    pub fn new(domain: &Domain, params: &LearnerParams) -> VersionSpace {
        let n = domain.num_vars();
        let mut skills: Vec<Option<VersionSpaceSkill>> = domain
            .skills
            .iter()
            .map(|s| {
                s.as_primitive()
                    .map(|p| VersionSpaceSkill::new(n, &p.effect, params.noise_rate))
            })
            .collect();
        // The belief before a first success grows from the largest failure
        // only where the search plans in the goal's cone (issue #21).
        let primitives = skills.iter().flatten().count();
        let grow = crate::plan::search::defers_estimates(
            primitives,
            n,
            crate::plan::search::DEFAULT_WORK_BUDGET,
        );
        for k in skills.iter_mut().flatten() {
            k.grow = grow;
        }
        let fast = FastScan::new(n, &skills);
        VersionSpace {
            n,
            fast,
            skills,
            frequency: Frequency::new(n),
            probe_fewest: params.probe_fewest,
            summaries_version: 0,
            observations: 0,
            changed_at: vec![0; domain.skills.len()],
            open_sets: std::cell::RefCell::default(),
            achieved: crate::ir::Bits::zeros(n),
        }
    }

    pub fn skill(&self, skill: SkillId) -> Option<&VersionSpaceSkill> {
        self.skills.get(skill).and_then(Option::as_ref)
    }

    /// Every skill's `openness` in `s`, computed afresh.
    fn scan(&self, s: &State) -> Vec<u8> {
        let hash = state_hash(s);
        // Every skill's samples are among the frequency's states (each
        // observation adds its state there first): a state never seen
        // there is looked up in no skill's samples.
        let maybe_sampled = self.frequency.seen.contains(s);
        // The skills observed in a state of `s`'s hash, ascending: the
        // others never sampled `s`.
        let mut sampled = self
            .fast
            .sampled_by
            .get(&hash)
            .map_or(&[][..], Vec::as_slice)
            .iter()
            .peekable();
        (0..self.skills.len())
            .map(|k| {
                let listed = sampled.next_if(|&&j| j as usize == k).is_some();
                let fast = (!listed)
                    .then(|| self.fast.open_unsampled(k, s, self.n))
                    .flatten();
                fast.unwrap_or_else(|| {
                    self.skill(k)
                        .map_or(0, |l| l.openness_in(s, hash, maybe_sampled))
                })
            })
            .collect()
    }

    /// `f` of every skill's `openness` in `s`: the kept ranks of `s` with
    /// the skills that observed since recomputed, or a fresh scan.
    fn with_ranks<R>(&self, s: &State, f: impl FnOnce(&[u8]) -> R) -> R {
        let mut sets = self.open_sets.borrow_mut();
        let i = match sets.entries.iter().position(|e| e.state == *s) {
            Some(i) => {
                let e = &mut sets.entries[i];
                if e.at != self.observations {
                    let hash = state_hash(s);
                    for (k, &at) in self.changed_at.iter().enumerate() {
                        if at > e.at {
                            e.rank[k] = self.skill(k).map_or(0, |l| l.openness(s, hash));
                        }
                    }
                    e.at = self.observations;
                }
                i
            }
            None => {
                let fresh = OpenSet {
                    state: s.clone(),
                    rank: self.scan(s),
                    at: self.observations,
                };
                let i = if sets.entries.len() < OPEN_SETS {
                    sets.entries.push(fresh);
                    sets.entries.len() - 1
                } else {
                    let i = sets.next;
                    sets.entries[i] = fresh;
                    i
                };
                sets.next = (i + 1) % OPEN_SETS;
                i
            }
        };
        f(&sets.entries[i].rank)
    }

    /// The skills a probe in `s` chooses among (before `probe_fewest`),
    /// from the kept open sets.
    pub fn open_skills(&self, s: &State) -> Vec<SkillId> {
        self.with_ranks(s, |rank| (0..rank.len()).filter(|&k| rank[k] > 0).collect())
    }

    /// [`Self::open_skills`] by a full scan of every primitive (what the
    /// kept open sets must agree with).
    pub fn open_skills_scanned(&self, s: &State) -> Vec<SkillId> {
        let rank = self.scan(s);
        (0..rank.len()).filter(|&k| rank[k] > 0).collect()
    }
}

impl ConditionModel for VersionSpace {
    fn condition(&self, skill: SkillId, s: &State, _rng: &mut Rng64) -> Cube {
        self.skill(skill)
            .map_or_else(|| Cube::empty(self.n), |k| k.condition(s))
    }

    fn fails_in(&self, skill: SkillId, s: &State) -> bool {
        self.skill(skill).is_some_and(|k| k.fails_in(s))
    }

    fn is_ready(&self, skill: SkillId) -> bool {
        self.skill(skill).is_some_and(VersionSpaceSkill::is_ready)
    }

    fn observe(&mut self, skill: SkillId, s: &State, success: bool) {
        if let Some(Some(k)) = self.skills.get_mut(skill) {
            self.observations += 1;
            self.changed_at[skill] = self.observations;
            self.frequency.add(s);
            let before = k.summary_key();
            k.observe(s, success, &self.frequency);
            self.fast.update(skill, k, s);
            let wider = success && !k.effect.set.is_subset(&self.achieved);
            if wider {
                self.achieved.or_assign(&k.effect.set);
            } else {
                k.set_achieved(&self.achieved);
            }
            if k.summary_key() != before {
                self.summaries_version += 1;
            }
            if wider {
                // Rare (a skill's first success): every skill not yet seen
                // succeed may plan with more.
                let mut changed = false;
                for (l, at) in self.skills.iter_mut().zip(&mut self.changed_at) {
                    if let Some(l) = l {
                        if l.set_achieved(&self.achieved) {
                            // Openness does not read the grown condition;
                            // marked anyway, so the kept open sets never
                            // depend on that.
                            *at = self.observations;
                            changed = true;
                        }
                    }
                }
                if changed {
                    self.summaries_version += 1;
                }
            }
        }
    }

    fn probe(&self, s: &State, rng: &mut Rng64) -> Option<SkillId> {
        use rand::Rng;
        // Every skill whose outcome is open here, alike: where `G` holds
        // or only another plausible conjunction does. (Preferring the
        // second kind, rare on the agent's own plans, was measured over
        // seeds 0-9: random100-all 5 -> 8 goals of 10, but a generated
        // 100-variable domain `gen random --vars 100 --seed 5` 8 -> 3 and
        // the shed fixture 10 -> 9, garden 14.4 -> 15.8 steps: not kept.)
        let mut open = self.open_skills(s);
        if open.is_empty() {
            return None;
        }
        if self.probe_fewest {
            // The least known skills first: what they learn from a probe
            // is most, and skills no goal needs get their turn.
            let fewest = open
                .iter()
                .filter_map(|&k| self.skill(k).map(|l| l.successes.len()))
                .min()
                .unwrap_or(0);
            open.retain(|&k| self.skill(k).is_some_and(|l| l.successes.len() == fewest));
        }
        Some(open[rng.gen_range(0..open.len())])
    }

    fn planning_condition(&self, skill: SkillId) -> Option<crate::ir::Condition> {
        self.skill(skill)
            .and_then(VersionSpaceSkill::planning_condition)
    }

    fn may_need(&self, skill: SkillId) -> Option<Cube> {
        self.skill(skill)?.specific()
    }

    fn experiment(&self, rng: &mut Rng64) -> Option<(SkillId, State)> {
        use rand::Rng;
        // A skill in turn at random among those with something to test.
        let mut open: Vec<SkillId> = (0..self.skills.len())
            .filter(|&k| self.skill(k).is_some())
            .collect();
        while !open.is_empty() {
            let k = open.swap_remove(rng.gen_range(0..open.len()));
            if let Some(x) = self.skill(k).and_then(|l| l.design(rng)) {
                return Some((k, x));
            }
        }
        None
    }

    fn certainty(&self, skill: SkillId) -> Option<Certainty> {
        self.skill(skill)
            .map(|k| k.certainty(&self.frequency.seen, true))
    }

    fn certainty_on(&self, skill: SkillId, states: &BTreeSet<State>) -> Option<Certainty> {
        self.skill(skill)
            .map(|k| k.certainty_with(states, false, true))
    }

    fn visited(&self) -> Option<&BTreeSet<State>> {
        Some(&self.frequency.seen)
    }

    fn summaries_version(&self) -> Option<u64> {
        Some(self.summaries_version)
    }

    fn summary(&self, skill: SkillId) -> ConditionSummary {
        self.skill(skill).map_or(
            ConditionSummary {
                condition: None,
                samples: 0,
                successes: 0,
                ready: false,
            },
            VersionSpaceSkill::summary,
        )
    }
}

#[cfg(test)]
#[path = "model/tests.rs"]
mod tests;
