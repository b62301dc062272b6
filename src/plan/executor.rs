//! The executor: the agent's planning and acting step by step, as the
//! reference's `IntentLearner` does it ([`super::episode`] is the loop
//! around it, the reference's `Runner`).
//!
//! What it is for: turning lazy plans into executed primitive steps. Each
//! step: make a plan if there is none (a failed plan becomes one random
//! skill); drop leading elements whose primitive effect already holds;
//! expand the head until it is a primitive; execute it; judge success from
//! the observed change; feed (state, skill, success) to the condition model;
//! on success pop the head, on failure the next plan is one uniformly random
//! skill, after which the agent plans afresh.
//!
//! What it must never do: read the environment's truth (it sees states
//! only), expand more of a plan than the head, or time anything but the
//! planning calls as planning time.

use super::choice::applicable_random_skill;
use super::episode::{primitive_step_succeeded, SuccessRule};
use super::search::{self, SearchFailed};
use super::{random_skill, PlanFailed, Planner};
use crate::ir::{Cube, SkillId, State};
use crate::library::{ConditionModel, Reuse, SkillLibrary, SkillRef};
use crate::sim::Rng64;
use rand::Rng;
use std::time::{Duration, Instant};

/// One planner call the agent made, for display (`hpdc plan`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PlanEvent {
    /// Algorithm 1 returned this lazy plan before step `step`.
    Planned { step: usize, plan: Vec<SkillRef> },
    /// Algorithm 1 failed (recursion limit) before step `step`; the agent
    /// took this random skill.
    Failed { step: usize, random: SkillRef },
    /// Step `step` failed; the agent takes this random skill next.
    AfterFailure { step: usize, random: SkillRef },
}

/// The agent: its current lazy plan and how it plans. It lives as long as a
/// run (the reference keeps its current plan from one episode to the next;
/// [`Agent::forget_plan`] is the option not to).
#[derive(Debug, Clone)]
pub struct Agent {
    /// The current lazy plan as a stack: the head is the last element.
    stack: Vec<SkillRef>,
    /// Whether there is a current plan (the reference's `current_plan is
    /// not None`); an empty active stack is replanned.
    active: bool,
    pub rec_max: usize,
    /// Probability of dropping one random element of a learned skill's plan
    /// when expanding it (0: the reference's effective behaviour).
    pub explore_drop: f64,
    pub success_rule: SuccessRule,
    /// Option (not the reference's behaviour): before expanding a composite
    /// at the head of the plan, or executing a primitive there, check that
    /// the agent believes its condition holds in the observed state; if
    /// not (a noise flip, or a plan element whose condition an earlier
    /// element was assumed to achieve), plan afresh from the observed state
    /// instead of executing a step expected to fail. At most one fresh plan
    /// per step; its head is executed even if it is blocked too. The
    /// paper's argument for lazy plans is that they adapt to what happens;
    /// the reference only adapts after a step has failed.
    pub check_conditions: bool,
    /// Option `--explore active`: after a failure, try a skill the
    /// condition model cannot predict ([`ConditionModel::probe`]) instead of
    /// a random one.
    pub explore_active: bool,
    /// Option `--explore probe`: besides [`Agent::explore_active`], before
    /// a plan step, execute a skill whose outcome the condition model
    /// cannot predict in the observed state (an experiment), leaving the
    /// plan as it is. At most a quarter of an episode's steps are probes
    /// ([`PROBE_SHARE`], [`Agent::begin_episode`]), so the plan keeps room
    /// to finish.
    pub explore_probe: bool,
    probes_left: usize,
    /// The probe being executed, if the last step returned was one.
    probing: Option<SkillId>,
    /// The primitive [`applicable_random_skill`] drew last, until
    /// [`Agent::next_step`] returns it (or another step).
    exploring: Option<SkillId>,
    /// The last step failed and the next one is drawn among the skills
    /// believed to run in the observed state ([`Agent::random_skill`]):
    /// the draw is made when the next step is chosen, with the planner's
    /// memo of composite conditions.
    draw_after_failure: bool,
    /// The step last returned was that random primitive: a step that
    /// explores rather than one towards the goal, which skill learning
    /// drops when nothing after it relied on it, as it drops idle probes
    /// (`learn::curriculum::without_idle_probes`).
    explored: bool,
    /// Time spent in planner calls since the last [`Agent::take_stats`].
    pub plan_time: Duration,
    pub plan_calls: usize,
    /// When `Some`, every planner call is recorded here.
    pub record: Option<Vec<PlanEvent>>,
    steps_taken: usize,
    /// [`ConditionModel::reuse`] of the run's model, asked once when its
    /// answers are fixed for the run ([`Reuse::Fixed`] or more): it may
    /// look at every primitive, and an agent lives as long as one run with
    /// one model.
    fixed_reuse: Option<Reuse>,
    /// Option `--planner`: which planner makes the plans
    /// ([`PlannerKind`]).
    pub planner: PlannerKind,
    /// Work budget of one complete search ([`search::DEFAULT_WORK_BUDGET`]).
    pub search_budget: usize,
    /// The complete search's current plan, if the agent follows one.
    searched: Option<SearchedPlan>,
    /// The goal for which a search ran out of budget (or found none) this
    /// episode: it is not searched again until the next episode, so a
    /// domain too large for the search costs one budget per episode, not
    /// one per step.
    search_gave_up: Option<Cube>,
    /// The step last returned came from the searched plan.
    from_search: bool,
    /// While conditions are learned: (skill, state) pairs whose searched
    /// step failed this episode, which the search then avoids (at most
    /// [`MAX_REFUTED`], the latest). A learner's hypothesis can go on
    /// predicting success where a step keeps failing (it weighs counted
    /// evidence), and a search on it would retry the same step to the
    /// step limit; Algorithm 1's random step after a failure breaks such a
    /// loop by chance, this by reasoning. With known conditions a failure
    /// is a flaky skill, and retrying it is right.
    refuted: Vec<(SkillId, State)>,
    /// The search's view of the primitives, kept for the run when the
    /// model's answers are fixed for it ([`Agent::fixed_reuse`]): making it
    /// reads every primitive's condition, most of a search at 100,000
    /// variables. Primitives never leave the index, and an agent lives
    /// for one run with one model.
    prepared: PreparedSearch,
}

/// [`search::Prepared`], kept by the agent; a copy of an agent makes its
/// own when it first searches. With a learning model, the
/// [`ConditionModel::summaries_version`] it was made at (`None`: made for
/// a fixed model, or not kept).
#[derive(Default)]
struct PreparedSearch(Option<search::Prepared>, Option<u64>);

impl Clone for PreparedSearch {
    fn clone(&self) -> PreparedSearch {
        PreparedSearch(None, None)
    }
}

impl std::fmt::Debug for PreparedSearch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.0.is_some() { "Prepared" } else { "None" })
    }
}

/// Which planner makes the agent's plans (`--planner`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub enum PlannerKind {
    /// Algorithm 1 (hierarchical goal regression), the paper's.
    #[default]
    Regression,
    /// A complete heuristic search over primitive skills under the agent's
    /// belief ([`search`]), replanned from the observed state whenever a
    /// step's outcome differs from what the belief predicted; Algorithm 1
    /// where the search runs out of budget or finds no plan.
    Search,
}

/// A plan of the complete search being followed: the steps still to go,
/// head last, and the state the belief predicts before the head.
#[derive(Debug, Clone)]
struct SearchedPlan {
    goal: Cube,
    steps: Vec<SkillId>,
    expected: State,
}

/// What [`Agent::expand_head_checked`] found at the head of the plan.
enum Head {
    Step(SkillId),
    /// The head is believed to fail in the observed state.
    Blocked,
}

/// A plan whose head keeps expanding into nothing (or into itself) is given
/// up after this many attempts at finding a step; then a random primitive
/// runs. Only a degenerate library can get here.
const MAX_ATTEMPTS: usize = 1000;

/// At most this many refuted (skill, state) pairs are kept per episode
/// ([`Agent::refuted`]); the search scans them per successor.
const MAX_REFUTED: usize = 64;

/// `--explore probe` spends at most one step in this many on probes. A
/// quarter leaves a training episode room for its plan on long-plan
/// domains (random100-all plans 40-70 steps of its 100) while still
/// testing most open hypotheses on crafting; measured against a half and a
/// tenth in the README.
const PROBE_SHARE: usize = 4;

impl Agent {
    pub fn new(rec_max: usize) -> Agent {
        Agent {
            stack: Vec::new(),
            active: false,
            rec_max,
            explore_drop: 0.0,
            success_rule: SuccessRule::default(),
            check_conditions: false,
            explore_active: false,
            explore_probe: false,
            probing: None,
            exploring: None,
            explored: false,
            draw_after_failure: false,
            probes_left: 0,
            plan_time: Duration::ZERO,
            plan_calls: 0,
            record: None,
            steps_taken: 0,
            fixed_reuse: None,
            planner: PlannerKind::Regression,
            search_budget: search::DEFAULT_WORK_BUDGET,
            searched: None,
            search_gave_up: None,
            from_search: false,
            refuted: Vec::new(),
            prepared: PreparedSearch::default(),
        }
    }

    /// Whether the step last returned by [`Agent::next_step`] was a probe
    /// ([`Agent::explore_probe`]).
    pub fn last_step_was_probe(&self) -> bool {
        self.probing.is_some() || self.explored
    }

    /// An episode of at most `max_steps` steps starts: the probe budget.
    pub fn begin_episode(&mut self, max_steps: usize) {
        self.probing = None;
        self.search_gave_up = None;
        self.refuted.clear();
        self.probes_left = max_steps / PROBE_SHARE;
    }

    /// Drop the current plan: the next step plans afresh.
    pub fn forget_plan(&mut self) {
        self.stack.clear();
        self.active = false;
        self.searched = None;
    }

    /// The current lazy plan, head first.
    pub fn current_plan(&self) -> Option<Vec<SkillRef>> {
        self.active
            .then(|| self.stack.iter().rev().copied().collect())
    }

    /// Planning time and calls since the last call, and reset them.
    pub fn take_stats(&mut self) -> (Duration, usize) {
        let r = (self.plan_time, self.plan_calls);
        self.plan_time = Duration::ZERO;
        self.plan_calls = 0;
        r
    }

    pub(crate) fn push_plan(&mut self, plan: &[SkillRef]) {
        self.stack.clear();
        self.stack.extend(plan.iter().rev());
        self.active = true;
    }

    /// How far `model`'s answers may be reused, asked once per run when
    /// they are fixed for it, else once per call.
    pub fn reuse(&mut self, model: &dyn ConditionModel) -> Reuse {
        if let Some(known) = self.fixed_reuse {
            return known;
        }
        let now = model.reuse();
        if now >= Reuse::Fixed {
            self.fixed_reuse = Some(now);
        }
        now
    }

    /// Expand the head until it is a primitive; `None` when the plan runs
    /// out.
    fn expand_head(&mut self, library: &SkillLibrary, rng: &mut Rng64) -> Option<SkillId> {
        match self.expand_head_checked(library, None, rng) {
            Some(Head::Step(id)) => Some(id),
            _ => None,
        }
    }

    /// [`Agent::expand_head`]; with `check` (model and observed state), a
    /// head composite or primitive the agent believes fails there is not
    /// expanded: [`Head::Blocked`].
    fn expand_head_checked(
        &mut self,
        library: &SkillLibrary,
        check: Option<(&dyn ConditionModel, &State)>,
        rng: &mut Rng64,
    ) -> Option<Head> {
        let mut expansions = 0usize;
        while let Some(&top) = self.stack.last() {
            if let Some((model, s)) = check {
                // A head whose effect already holds is dropped by the
                // caller, not replanned.
                if !library.effect(top).holds(s) && library.fails_in(top, s, model, rng) {
                    return Some(Head::Blocked);
                }
            }
            match top {
                SkillRef::Primitive(id) => return Some(Head::Step(id)),
                SkillRef::Composite(_) => {
                    self.stack.pop();
                    expansions += 1;
                    if expansions > 100_000 {
                        // Only a cyclic library could expand this much.
                        self.stack.clear();
                        return None;
                    }
                    let sub = library.plan_of(top);
                    // (expanding: the checks above apply to its elements)
                    let drop = if self.explore_drop > 0.0
                        && !sub.is_empty()
                        && rng.gen::<f64>() < self.explore_drop
                    {
                        Some(rng.gen_range(0..sub.len()))
                    } else {
                        None
                    };
                    for (i, &r) in sub.iter().enumerate().rev() {
                        if Some(i) != drop {
                            self.stack.push(r);
                        }
                    }
                }
            }
        }
        None
    }

    fn make_plan(
        &mut self,
        planner: &mut Planner<'_>,
        model: &dyn ConditionModel,
        s: &State,
        goal: &Cube,
        rng: &mut Rng64,
    ) -> Result<(), PlanFailed> {
        let t = Instant::now();
        let r = planner.plan(model, s, goal, self.rec_max, rng);
        self.plan_time += t.elapsed();
        self.plan_calls += 1;
        match r {
            Ok(p) => {
                if let Some(rec) = &mut self.record {
                    rec.push(PlanEvent::Planned {
                        step: self.steps_taken,
                        plan: p.clone(),
                    });
                }
                self.push_plan(&p);
                Ok(())
            }
            Err(e) => Err(e),
        }
    }

    /// The primitive to execute next from `s` towards `goal`, planning
    /// with `planner` (over the library the episode runs with). `None`
    /// only for an empty library.
    pub fn next_step(
        &mut self,
        planner: &mut Planner<'_>,
        model: &dyn ConditionModel,
        s: &State,
        goal: &Cube,
        rng: &mut Rng64,
    ) -> Option<SkillId> {
        // Drawn after the last step failed (`update`), or below.
        let pending = self.exploring.take();
        let k = self.choose_step(planner, model, s, goal, rng);
        let drawn = self.exploring.take().or(pending);
        self.explored = k.is_some() && k == drawn && !self.from_search && self.probing.is_none();
        k
    }

    fn choose_step(
        &mut self,
        planner: &mut Planner<'_>,
        model: &dyn ConditionModel,
        s: &State,
        goal: &Cube,
        rng: &mut Rng64,
    ) -> Option<SkillId> {
        let draw_after_failure = std::mem::take(&mut self.draw_after_failure);
        self.probing = None;
        self.from_search = false;
        if self.explore_probe && self.probes_left > 0 {
            if let Some(k) = model.probe(s, rng) {
                self.probes_left -= 1;
                self.probing = Some(k);
                return Some(k);
            }
        }
        let library = planner.library();
        if self.planner == PlannerKind::Search {
            if let Some(k) = self.searched_step(library, model, s, goal) {
                self.from_search = true;
                return Some(k);
            }
        }
        if draw_after_failure {
            if let Some(random) = self.random_skill(planner, model, s, rng) {
                if let Some(rec) = &mut self.record {
                    rec.push(PlanEvent::AfterFailure {
                        step: self.steps_taken,
                        random,
                    });
                }
                self.push_plan(&[random]);
            }
        }
        // With `check_conditions`, whether this step already planned afresh
        // because the head was blocked.
        let mut replanned = false;
        'attempts: for _ in 0..MAX_ATTEMPTS {
            if !self.active && self.make_plan(planner, model, s, goal, rng).is_err() {
                // The reference takes one random skill and executes its
                // head as is, without dropping satisfied elements.
                let random = self.random_skill(planner, model, s, rng)?;
                if let Some(rec) = &mut self.record {
                    rec.push(PlanEvent::Failed {
                        step: self.steps_taken,
                        random,
                    });
                }
                self.push_plan(&[random]);
                if let Some(id) = self.expand_head(library, rng) {
                    return Some(id);
                }
                self.active = false;
                continue;
            }
            // Drop leading elements whose effect already holds.
            let check = (self.check_conditions && !replanned).then_some((model, s));
            while let Some(head) = self.expand_head_checked(library, check, rng) {
                let id = match head {
                    Head::Step(id) => id,
                    Head::Blocked => {
                        replanned = true;
                        self.forget_plan();
                        continue 'attempts;
                    }
                };
                if !library.primitive_effect_words(id).holds(s) {
                    return Some(id);
                }
                self.stack.pop();
            }
            self.active = false;
        }
        let random = self.random_skill(planner, model, s, rng)?;
        self.push_plan(&[random]);
        self.expand_head(library, rng)
    }

    /// The random skill the agent takes after a failure (of a step, or of
    /// Algorithm 1): the reference's draw ([`random_skill`]), or, with
    /// [`Agent::explore_active`] and a model whose answers are fixed for
    /// the run (conditions the agent knows, which no probe can teach it
    /// anything about), a draw among the primitives it believes can run in
    /// `s` ([`applicable_random_skill`]). A step it knows will fail
    /// teaches nothing and is followed by another random draw.
    fn random_skill(
        &mut self,
        planner: &mut Planner<'_>,
        model: &dyn ConditionModel,
        s: &State,
        rng: &mut Rng64,
    ) -> Option<SkillRef> {
        let library = planner.library();
        if !self.draws_applicable() {
            return random_skill(library, rng);
        }
        let r = applicable_random_skill(library, s, rng, |r, rng| planner.runs(r, s, model, rng));
        self.exploring = match r {
            Some(SkillRef::Primitive(id)) => Some(id),
            _ => None,
        };
        r
    }

    /// Whether the random skill after a failure is drawn among the skills
    /// believed to run ([`Agent::random_skill`]).
    fn draws_applicable(&self) -> bool {
        self.explore_active && self.fixed_reuse.is_some()
    }

    /// The next step of the complete search's plan from `s` to `goal`:
    /// the current one's head while the world is where the belief said it
    /// would be, else a fresh search from `s` (which, after a noise flip
    /// or a failed step, is the shortest recovery the agent knows).
    /// `None`: the search ran out of budget or found no plan (this episode,
    /// for this goal), so Algorithm 1 plans instead.
    fn searched_step(
        &mut self,
        library: &SkillLibrary,
        model: &dyn ConditionModel,
        s: &State,
        goal: &Cube,
    ) -> Option<SkillId> {
        if let Some(p) = &self.searched {
            if p.goal == *goal && p.expected == *s {
                if let Some(&k) = p.steps.last() {
                    return Some(k);
                }
            }
        }
        self.searched = None;
        if self.search_gave_up.as_ref() == Some(goal) {
            return None;
        }
        let t = Instant::now();
        let mut fresh = None;
        // A learning model's view is made again only when a summary may
        // have changed: making it reads every primitive's condition, which
        // was most of a search at 1,000 variables (issue #21), while most
        // steps change no summary (a failure of a skill never seen
        // succeed leaves it "always").
        let version = model.summaries_version();
        let PreparedSearch(kept, kept_version) = &mut self.prepared;
        let prepared = match (self.fixed_reuse, kept) {
            (Some(_), Some(p)) => p,
            (Some(_), kept) => kept.insert(search::Prepared::fixed(library, model)),
            (None, Some(p)) if version.is_some() && *kept_version == version => p,
            (None, kept) if version.is_some() => {
                *kept_version = version;
                let old = kept.take();
                kept.insert(search::Prepared::renewed(library, model, old))
            }
            (None, _) => fresh.insert(search::Prepared::new(library, model)),
        };
        let (found, _) =
            search::search_prepared(prepared, model, s, goal, self.search_budget, &self.refuted);
        self.plan_time += t.elapsed();
        self.plan_calls += 1;
        match found {
            Ok(mut steps) if !steps.is_empty() => {
                if let Some(rec) = &mut self.record {
                    rec.push(PlanEvent::Planned {
                        step: self.steps_taken,
                        plan: steps.iter().map(|&k| SkillRef::Primitive(k)).collect(),
                    });
                }
                steps.reverse();
                let head = *steps.last()?;
                self.searched = Some(SearchedPlan {
                    goal: goal.clone(),
                    steps,
                    expected: s.clone(),
                });
                Some(head)
            }
            Ok(_) => None,
            // No plan avoids the steps seen failing: Algorithm 1 takes
            // this step, and the next searches again from where it leads.
            Err(SearchFailed::Unreachable) if !self.refuted.is_empty() => None,
            Err(SearchFailed::Budget | SearchFailed::Unreachable) => {
                self.search_gave_up = Some(goal.clone());
                None
            }
        }
    }

    /// Record the outcome of executing `skill` in `before` (observing
    /// `after`): judge success, feed the condition model, and advance or
    /// abandon the plan. Returns whether the step succeeded.
    #[allow(clippy::too_many_arguments)]
    pub fn update(
        &mut self,
        library: &SkillLibrary,
        model: &mut dyn ConditionModel,
        before: &State,
        skill: SkillId,
        after: &State,
        rng: &mut Rng64,
    ) -> bool {
        let ok = primitive_step_succeeded(library, skill, before, after, self.success_rule);
        model.observe(skill, before, ok);
        self.steps_taken += 1;
        if self.probing == Some(skill) {
            // An experiment: the plan goes on whatever its outcome.
            // The searched plan goes on only if the probe left the world
            // where it was.
            if self.searched.as_ref().is_some_and(|p| p.expected != *after) {
                self.searched = None;
            }
            return ok;
        }
        if self.from_search {
            // The searched plan goes on only where the belief predicted
            // the world would be; anywhere else (noise, a failed step,
            // a wrong belief) the next step searches afresh.
            if !ok && self.fixed_reuse.is_none() {
                // (A model whose answers are fixed for the run learns
                // nothing: known conditions.)
                if self.refuted.len() == MAX_REFUTED {
                    self.refuted.remove(0);
                }
                self.refuted.push((skill, before.clone()));
            }
            if let Some(p) = &mut self.searched {
                let mut predicted = before.clone();
                library.primitive_effect_change(skill).apply(&mut predicted);
                p.steps.pop();
                if ok && predicted == *after && !p.steps.is_empty() {
                    p.expected = predicted;
                } else {
                    self.searched = None;
                }
            }
            return ok;
        }
        if ok {
            if self.stack.last() == Some(&SkillRef::Primitive(skill)) {
                self.stack.pop();
            }
            if self.stack.is_empty() {
                self.active = false;
            }
        } else {
            // `--explore active`: a skill the model cannot predict in the
            // observed state, if any, teaches it more than a random one.
            let probe = if self.explore_active {
                model.probe(after, rng).map(SkillRef::Primitive)
            } else {
                None
            };
            if probe.is_none() && self.draws_applicable() {
                // Drawn when the next step is chosen (`next_step`).
                self.forget_plan();
                self.draw_after_failure = true;
                return ok;
            }
            match probe.or_else(|| random_skill(library, rng)) {
                Some(random) => {
                    if let Some(rec) = &mut self.record {
                        rec.push(PlanEvent::AfterFailure {
                            step: self.steps_taken,
                            random,
                        });
                    }
                    self.push_plan(&[random]);
                }
                None => self.forget_plan(),
            }
        }
        ok
    }
}
