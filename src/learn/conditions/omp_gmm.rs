//! The paper's condition learner (faithful mode): orthogonal matching
//! pursuit finds which variables matter, a Gaussian mixture over the
//! successful states restricted to them is the generative model
//! `p(s | success)`, and rounded samples from it are the candidate
//! conditions the planner regresses to.
//!
//! What it is for: reproducing the reference's `LearnedCondition`. Per
//! primitive skill it keeps the distinct (start state, success) samples;
//! every new distinct sample refits (as the reference does), once there are
//! at least 3 samples with both outcomes. OMP runs on the Gram form of the
//! samples, built from counts: per variable how often it was true (in all
//! samples and in successes), and the distinct samples with their
//! multiplicities, from which the pursuit counts the Gram columns of the
//! few variables it selects. No `d × d` table is kept or built, so memory
//! is `O(d)` plus the samples, and a refit costs the selected columns
//! (`O(support × samples × d / 64)`) plus a small EM on the successes; the
//! fits are bit-identical to the dense running sums this replaced
//! (docs/performance.md). Deviations, each to avoid the reference's failure modes:
//! the mixture never has more components than successful samples (the
//! reference raises there), a rounded sample value above 1 counts as 1 and
//! one below 0 as 0 (the reference would keep a literal `v = 2` no state
//! can satisfy), and a failed EM (non-definite covariance) keeps the
//! previous candidates instead of crashing. The report
//! ([`OmpGmmSkill::summary`]) is the most frequent candidate, where the
//! reference prints one drawn at random: the candidates of one fit nearly
//! always agree (a mixture over 0/1 points with 0.01 jitter), and the mode
//! keeps the report stable.
//!
//! Options, not the reference's behaviour: `min_successes` 1 (the
//! reference waits for two distinct successes before fitting the mixture;
//! with deterministic starts a skill often has one, and plans as if it had
//! no condition although OMP has found its support); `every_sample`, the
//! paper's data set `D_a` of every execution of the skill (repeated states
//! included, a refit after each) instead of the reference's distinct pairs:
//! repetitions weigh in OMP's residual, so the fixed tolerance admits a
//! second variable sooner, and repeated successes fit the mixture.
//!
//! What it must never do: look at the domain's true `pre`, draw randomness
//! outside the seeded generators, or iterate a hash container.

use super::gmm::{kmeans, EmWork, Gmm, GmmOptions};
use super::omp::{omp_in, pair_counts_into, CountGram, OmpWork};
use super::LearnerParams;
use crate::ir::hash::FastMap;
use crate::ir::{Condition, Cube, Domain, SkillId, SparseCube, State, VarId};
use crate::library::{ConditionModel, ConditionSummary};
use crate::sim::{rng_for, stream, Rng64};
use rand::Rng;
use rand_distr::StandardNormal;
use std::borrow::Cow;
use std::cell::RefCell;
use std::collections::{BTreeMap, BTreeSet};
use std::sync::Arc;

/// Candidate conditions drawn from the mixture after each fit.
const CANDIDATES: usize = 20;
/// Standard deviation of the jitter added to successful samples so that
/// duplicates do not collapse a mixture component.
const JITTER: f64 = 0.01;
/// Up to this many successes the mixture is fitted to jittered points as
/// the reference does; beyond, to the distinct patterns with counts (the
/// same mixture in distribution, at the cost of at most `2^support`
/// points: a root skill in the 100-variable domain has thousands of
/// successes and refits after every new one).
const JITTER_POINTS: usize = 256;

/// What one primitive skill's learner knows.
#[derive(Debug, Clone)]
pub struct OmpGmmSkill {
    n: usize,
    /// Every distinct state observed, once, in the order first seen, with
    /// its multiplicity in the data set and which outcomes were seen
    /// there (bit 0 success, bit 1 failure): the distinct (state, success)
    /// pairs the reference keeps, each state stored once.
    rows: Vec<State>,
    mult: Vec<u32>,
    outcomes: Vec<u8>,
    /// The row of each state. Looked up, never iterated.
    row_of: FastMap<State, u32>,
    /// Distinct (state, success) pairs seen, and how many are successes.
    distinct: usize,
    distinct_successes: usize,
    /// Samples in the data set: the distinct ones, or with
    /// `every_sample` every observation.
    count: usize,
    /// The successful samples of the data set (repeated with
    /// `every_sample`), as rows, in the order observed.
    successes: Vec<u32>,
    failures: Vec<u32>,
    /// The failures restricted to the support, for `fails_in`: each as
    /// its values on the support's variables in support order
    /// ([`Projection`]): the words the support touches, where a masked
    /// state would be a copy of every word (rebuilt at every support
    /// change, which was a sixth of a 1,000-variable run).
    failure_proj: BTreeSet<Vec<u64>>,
    /// The successes restricted to the support, each distinct pattern with
    /// how many successes have it and the first row that does (in the
    /// order of `successes`): the mixture's data past [`JITTER_POINTS`].
    /// Kept up to date as successes arrive and rebuilt at a support change,
    /// where projecting every success at every refit was a fifth of a
    /// 1,000-variable omp-gmm run (issue #21). Counts of 1.0 summed, so
    /// exact in `f64` and the same map a fresh count gives.
    success_patterns: BTreeMap<Vec<u64>, (f64, u32)>,
    /// The support's words and masks.
    projection: Projection,
    /// Counts for the Gram form: Σx and Σx·t per variable (0/1 data, so
    /// exact in `f64`).
    sums: Vec<f64>,
    xy: Vec<f64>,
    /// The pair counts (Σ m·xⱼ·x_c for every `c`) of the Gram columns the
    /// last pursuit selected, kept up to date as samples arrive: the next
    /// refit's pursuit reads them in `O(d)` instead of counting every row
    /// again (most refits select the same columns). Integer counts, so
    /// exactly the sums a count over the rows gives.
    columns: Vec<(VarId, Vec<u32>)>,
    support: Vec<VarId>,
    candidates: Vec<Cube>,
    /// Each candidate as the sparse cube refinement's graph holds
    /// (`SparseCube::from_cube` of it), made with it: refinement draws a
    /// condition per graph node of every copy after every episode, and a
    /// dense clone scanned for its few literals was most of that.
    sparse_candidates: Vec<Arc<SparseCube>>,
    fitted: bool,
    refits: usize,
    /// The last mixture fitted to the success patterns (past
    /// [`JITTER_POINTS`]) and what it was fitted from.
    kept_fit: Option<KeptFit>,
}

/// The empty condition (an unfitted skill's), shared: refinement asks
/// one per graph node.
static EMPTY: std::sync::LazyLock<Arc<SparseCube>> =
    std::sync::LazyLock::new(|| Arc::new(SparseCube::default()));

/// A refit's vectors, kept from one refit to the next (of any skill): the
/// pursuit's and the Gram form's `d`-vectors, which were allocated afresh
/// at every refit (issue #21). Holds no learned state.
#[derive(Debug, Clone, Default)]
pub struct RefitWork {
    omp: OmpWork,
    gram: (Vec<f64>, Vec<f64>),
    /// The mixture's: EM buffers, the jittered points and their unit
    /// weights, and one candidate's literals.
    em: EmWork,
    points: Vec<f64>,
    ones: Vec<f64>,
    literals: Vec<VarId>,
}

/// An EM result and its inputs: the same inputs give the same mixture
/// ([`Gmm::fit_from_labels`] draws nothing), so a refit whose patterns,
/// counts, options and k-means clusters are these reuses it.
#[derive(Debug, Clone)]
struct KeptFit {
    x: Vec<f64>,
    w: Vec<f64>,
    opts: GmmOptions,
    labels: Vec<usize>,
    gmm: Option<Gmm>,
}

impl OmpGmmSkill {
    pub fn new(n: usize) -> OmpGmmSkill {
        OmpGmmSkill {
            n,
            rows: Vec::new(),
            mult: Vec::new(),
            outcomes: Vec::new(),
            row_of: FastMap::default(),
            distinct: 0,
            distinct_successes: 0,
            count: 0,
            successes: Vec::new(),
            failures: Vec::new(),
            failure_proj: BTreeSet::new(),
            success_patterns: BTreeMap::new(),
            projection: Projection::default(),
            sums: vec![0.0; n],
            xy: vec![0.0; n],
            columns: Vec::new(),
            support: Vec::new(),
            candidates: Vec::new(),
            sparse_candidates: Vec::new(),
            fitted: false,
            refits: 0,
            kept_fit: None,
        }
    }

    /// Record one sample; refit when it is new and there is enough data.
    pub fn observe(&mut self, s: &State, success: bool, params: &LearnerParams, rng: &mut Rng64) {
        self.observe_in(s, success, params, rng, &mut RefitWork::default());
    }

    /// [`OmpGmmSkill::observe`] with the refit's vectors taken from
    /// `work` (shared by every skill of an [`OmpGmm`]; what it held before
    /// does not matter).
    pub fn observe_in(
        &mut self,
        s: &State,
        success: bool,
        params: &LearnerParams,
        rng: &mut Rng64,
        work: &mut RefitWork,
    ) {
        if s.len() != self.n {
            return;
        }
        let row = match self.row_of.get(s) {
            Some(&r) => r,
            None => {
                let r = u32::try_from(self.rows.len()).unwrap_or(u32::MAX);
                self.rows.push(s.clone());
                self.mult.push(0);
                self.outcomes.push(0);
                self.row_of.insert(s.clone(), r);
                r
            }
        };
        let bit = if success { 1 } else { 2 };
        let at = row as usize;
        let new = self.outcomes[at] & bit == 0;
        if new {
            self.outcomes[at] |= bit;
            self.distinct += 1;
            self.distinct_successes += usize::from(success);
        }
        if !new && !params.every_sample {
            return;
        }
        self.count += 1;
        for i in s.ones_iter() {
            self.sums[i] += 1.0;
            if success {
                self.xy[i] += 1.0;
            }
        }
        self.mult[at] += 1;
        for (j, column) in &mut self.columns {
            if s.get(*j) {
                for c in s.ones_iter() {
                    column[c] += 1;
                }
            }
        }
        if success {
            self.successes.push(row);
            self.success_patterns
                .entry(self.projection.of(s))
                .or_insert((0.0, row))
                .0 += 1.0;
        } else if new {
            // `fails_in` needs each failed state once.
            self.failure_proj.insert(self.projection.of(s));
            self.failures.push(row);
        }
        if self.count >= 3 && !self.successes.is_empty() && !self.failures.is_empty() {
            self.refit(params, rng, work);
        }
    }

    fn refit(&mut self, params: &LearnerParams, rng: &mut Rng64, work: &mut RefitWork) {
        self.refits += 1;
        let n_samples = self.count as f64;
        let n_succ = self.successes.len() as f64;
        let (rows, mult) = (&self.rows, &self.mult);
        // The kept columns, and those the pursuit counts afresh: after the
        // fit, the ones it selected are kept.
        let kept = RefCell::new(std::mem::take(&mut self.columns));
        let n = self.n;
        let problem = CountGram::with_buffers(
            n_samples,
            &self.sums,
            &self.xy,
            n_succ,
            n_succ,
            params.normalise,
            |j, out: &mut Vec<f64>| {
                if let Some((_, c)) = kept.borrow().iter().find(|(v, _)| *v == j) {
                    out.clear();
                    out.extend(c.iter().map(|&x| f64::from(x)));
                    return;
                }
                let rows = rows.iter().zip(mult).map(|(x, &m)| (x, f64::from(m)));
                pair_counts_into(rows, j, n, out);
                // Counts of samples: integers below 2³², exact either way.
                let counts = out.iter().map(|&p| p as u32).collect();
                kept.borrow_mut().push((j, counts));
            },
            std::mem::take(&mut work.gram),
        );
        omp_in(&problem, params.omp_tolerance, &mut work.omp);
        work.gram = problem.into_buffers();
        let mut kept = kept.into_inner();
        kept.retain(|(v, _)| work.omp.selected().contains(v));
        self.columns = kept;
        let support = work.omp.support();
        if support != self.support {
            self.support = support;
            self.projection = Projection::new(&self.support);
            self.failure_proj = self
                .failures
                .iter()
                .map(|&f| self.projection.of(&self.rows[f as usize]))
                .collect();
            self.success_patterns.clear();
            for &r in &self.successes {
                self.success_patterns
                    .entry(self.projection.of(&self.rows[r as usize]))
                    .or_insert((0.0, r))
                    .0 += 1.0;
            }
        }
        let d = self.support.len();
        let m = self.successes.len();
        // The reference fits the mixture from two successes on; with
        // `min_successes` 1 a single one (plus the jitter) is a
        // one-component mixture whose samples round to it.
        if m < params.min_successes.max(1) || d == 0 {
            return;
        }
        let k = d.min(params.components.max(1)).min(m);
        let fitted = if m <= JITTER_POINTS {
            // `Gmm::fit` (unit weights) in the kept buffers.
            let x = &mut work.points;
            x.clear();
            for &r in &self.successes {
                let s = &self.rows[r as usize];
                for &v in &self.support {
                    let jitter: f64 = rng.sample(StandardNormal);
                    x.push(if s.get(v) { 1.0 } else { 0.0 } + JITTER * jitter);
                }
            }
            if work.ones.len() < m {
                work.ones.resize(m, 1.0);
            }
            let opts = GmmOptions::new(k);
            Gmm::fit_weighted_in(x, &work.ones[..m], d, &opts, rng, &mut work.em).map(Cow::Owned)
        } else {
            // Many successes: their distinct patterns on the support, with
            // counts, and the jitter's variance added to every covariance.
            // (Projected patterns sort as the masked states did: see
            // `Projection::of`.) Each with a row that has it.
            let patterns = &self.success_patterns;
            let mut x = Vec::with_capacity(patterns.len() * d);
            let mut w = Vec::with_capacity(patterns.len());
            for (c, r) in patterns.values() {
                let p = &self.rows[*r as usize];
                for &v in &self.support {
                    x.push(if p.get(v) { 1.0 } else { 0.0 });
                }
                w.push(*c);
            }
            let mut opts = GmmOptions::new(k.min(w.len()));
            opts.reg_covar += JITTER * JITTER;
            if Gmm::can_fit(&x, &w, d, &opts) {
                // `Gmm::fit_weighted` in two halves: the k-means seeds are
                // drawn every time (the generator moves on as it did), and
                // the EM, which draws nothing, is run again only when its
                // inputs changed. After a new failure with the support
                // unchanged the successes' patterns and counts are the
                // same, and often so are the clusters: most refits at
                // 1,000 variables (issue #21).
                let labels = kmeans(&x, &w, d, opts.components, rng);
                let kept = self.kept_fit.as_ref();
                if !kept
                    .is_some_and(|f| f.x == x && f.w == w && f.opts == opts && f.labels == labels)
                {
                    let gmm = Gmm::fit_from_labels_in(&x, &w, d, &opts, &labels, &mut work.em);
                    self.kept_fit = Some(KeptFit {
                        x,
                        w,
                        opts,
                        labels,
                        gmm,
                    });
                }
                self.kept_fit
                    .as_ref()
                    .and_then(|f| f.gmm.as_ref())
                    .map(Cow::Borrowed)
            } else {
                None
            }
        };
        let Some(gmm) = fitted else {
            return;
        };
        let draws = gmm.sample(CANDIDATES, rng);
        // Each candidate is the draw's rounded literals; one equal to the
        // candidate it replaces is kept rather than built again (a cube
        // is two `n`-bit sets, and consecutive fits mostly draw the same
        // candidates). Only the values matter: a kept cube is equal to
        // the one `Cube::from_literals` would build.
        self.candidates.truncate(draws.len() / d);
        // Aligned with `candidates` (a test may empty those alone).
        self.sparse_candidates.truncate(self.candidates.len());
        if self.sparse_candidates.len() != self.candidates.len() {
            self.sparse_candidates = (self.candidates.iter())
                .map(|c| Arc::new(SparseCube::from_cube(c)))
                .collect();
        }
        for (i, row) in draws.chunks(d).enumerate() {
            let lits = &mut work.literals;
            lits.clear();
            lits.extend(
                self.support
                    .iter()
                    .zip(row)
                    .filter(|(_, &val)| val.round() >= 1.0)
                    .map(|(&v, _)| v),
            );
            if self
                .candidates
                .get(i)
                .is_some_and(|c| is_positive_cube_of(c, lits))
            {
                continue;
            }
            let cube = Cube::from_literals(self.n, lits.iter().map(|&v| (v, true)));
            let sparse = Arc::new(SparseCube::from_cube(&cube));
            if i < self.candidates.len() {
                self.candidates[i] = cube;
                self.sparse_candidates[i] = sparse;
            } else {
                self.candidates.push(cube);
                self.sparse_candidates.push(sparse);
            }
        }
        self.fitted = true;
    }

    pub fn condition(&self, rng: &mut Rng64) -> Cube {
        if !self.fitted || self.candidates.is_empty() {
            return Cube::empty(self.n);
        }
        self.candidates[rng.gen_range(0..self.candidates.len())].clone()
    }

    /// [`OmpGmmSkill::condition`] as a shared sparse cube: the same draw,
    /// `SparseCube::from_cube` of the same candidate.
    pub fn sparse_condition(&self, rng: &mut Rng64) -> Arc<SparseCube> {
        if !self.fitted || self.candidates.is_empty() {
            return Arc::clone(&EMPTY);
        }
        let i = rng.gen_range(0..self.candidates.len());
        match self.sparse_candidates.len() == self.candidates.len() {
            true => Arc::clone(&self.sparse_candidates[i]),
            false => Arc::new(SparseCube::from_cube(&self.candidates[i])),
        }
    }

    /// Some recorded failure agrees with `s` on the support (on the whole
    /// state while the support is empty).
    pub fn fails_in(&self, s: &State) -> bool {
        if s.len() != self.n {
            return false;
        }
        // With an empty support the projection is the whole state: an
        // exact match, as the reference does.
        if self.support.is_empty() {
            return self
                .row_of
                .get(s)
                .is_some_and(|&r| self.outcomes[r as usize] & 2 != 0);
        }
        self.failure_proj.contains(&self.projection.of(s))
    }

    pub fn is_ready(&self) -> bool {
        self.fitted || (self.distinct > 0 && self.failures.is_empty())
    }

    /// The most frequent candidate (first on ties): a stable report of a
    /// condition that is sampled at planning time.
    pub fn typical_condition(&self) -> Option<Cube> {
        if !self.fitted {
            return None;
        }
        let mut best: Option<(&Cube, usize)> = None;
        for c in &self.candidates {
            let count = self.candidates.iter().filter(|o| *o == c).count();
            if best.map_or(true, |(_, b)| count > b) {
                best = Some((c, count));
            }
        }
        best.map(|(c, _)| c.clone())
    }

    pub fn summary(&self) -> ConditionSummary {
        let condition = if self.distinct == 0 {
            None
        } else {
            Some(Condition::from_cube(
                self.typical_condition()
                    .unwrap_or_else(|| Cube::empty(self.n)),
            ))
        };
        ConditionSummary {
            condition,
            samples: self.distinct,
            successes: self.distinct_successes,
            ready: self.is_ready(),
        }
    }

    /// The variables OMP selected at the last fit.
    pub fn support(&self) -> &[VarId] {
        &self.support
    }

    pub fn candidates(&self) -> &[Cube] {
        &self.candidates
    }

    pub fn refits(&self) -> usize {
        self.refits
    }
}

/// Whether `c` is the conjunction of exactly the positive literals `vars`
/// (ascending, distinct): what `Cube::from_literals` of them gives.
fn is_positive_cube_of(c: &Cube, vars: &[VarId]) -> bool {
    c.mask.count() == vars.len()
        && c.values.count() == vars.len()
        && vars.iter().all(|&v| c.mask.get(v) && c.values.get(v))
}

/// A state restricted to a support, as the words the support touches:
/// whole-word masks, so projecting costs the support's words, not the
/// state's.
#[derive(Debug, Clone, Default)]
struct Projection {
    /// (word index, mask of the support's variables in it), ascending.
    words: Vec<(usize, u64)>,
}

impl Projection {
    fn new(support: &[VarId]) -> Projection {
        let mut words: Vec<(usize, u64)> = Vec::new();
        for &v in support {
            let (w, bit) = (v / 64, 1u64 << (v % 64));
            match words.last_mut() {
                Some((last, mask)) if *last == w => *mask |= bit,
                _ => words.push((w, bit)),
            }
        }
        Projection { words }
    }

    /// `s` restricted to the support. Each word's bits are reversed, so
    /// that two projections compare (lexicographically) as the two masked
    /// states do as `Bits`: at the lowest differing variable, the one with
    /// it true is the greater.
    fn of(&self, s: &State) -> Vec<u64> {
        self.words
            .iter()
            .map(|&(w, mask)| (s.word(w) & mask).reverse_bits())
            .collect()
    }
}

/// `omp-gmm` over every primitive of a domain.
pub struct OmpGmm {
    n: usize,
    params: LearnerParams,
    skills: Vec<Option<OmpGmmSkill>>,
    rng: Rng64,
    work: RefitWork,
}

impl OmpGmm {
    pub fn new(domain: &Domain, params: &LearnerParams) -> OmpGmm {
        let n = domain.num_vars();
        let skills = domain
            .skills
            .iter()
            .map(|s| s.is_primitive().then(|| OmpGmmSkill::new(n)))
            .collect();
        OmpGmm {
            n,
            params: params.clone(),
            skills,
            rng: rng_for(params.seed, stream::LEARNER),
            work: RefitWork::default(),
        }
    }

    pub fn skill(&self, skill: SkillId) -> Option<&OmpGmmSkill> {
        self.skills.get(skill).and_then(Option::as_ref)
    }
}

impl ConditionModel for OmpGmm {
    fn condition(&self, skill: SkillId, _s: &State, rng: &mut Rng64) -> Cube {
        self.skill(skill)
            .map_or_else(|| Cube::empty(self.n), |k| k.condition(rng))
    }

    fn state_blind(&self) -> bool {
        // `condition` draws one of the skill's candidates, whatever the
        // state.
        true
    }

    fn sparse_condition(&self, skill: SkillId, _s: &State, rng: &mut Rng64) -> Arc<SparseCube> {
        self.skill(skill)
            .map_or_else(|| Arc::clone(&EMPTY), |k| k.sparse_condition(rng))
    }

    fn fails_in(&self, skill: SkillId, s: &State) -> bool {
        self.skill(skill).is_some_and(|k| k.fails_in(s))
    }

    fn is_ready(&self, skill: SkillId) -> bool {
        self.skill(skill).is_some_and(OmpGmmSkill::is_ready)
    }

    fn observe(&mut self, skill: SkillId, s: &State, success: bool) {
        if let Some(Some(k)) = self.skills.get_mut(skill) {
            k.observe_in(s, success, &self.params, &mut self.rng, &mut self.work);
        }
    }

    fn summary(&self, skill: SkillId) -> ConditionSummary {
        self.skill(skill).map_or(
            ConditionSummary {
                condition: None,
                samples: 0,
                successes: 0,
                ready: false,
            },
            OmpGmmSkill::summary,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ir::Bits;

    fn state(n: usize, ones: &[usize]) -> State {
        Bits::from_indices(n, ones.iter().copied())
    }

    #[test]
    fn nothing_is_learned_before_three_samples_with_both_outcomes() {
        let p = LearnerParams::default();
        let mut rng = rng_for(0, 0);
        let mut k = OmpGmmSkill::new(4);
        assert!(!k.is_ready(), "no samples: not ready");
        k.observe(&state(4, &[0]), true, &p, &mut rng);
        assert!(k.is_ready(), "all successes so far: ready");
        k.observe(&state(4, &[0]), true, &p, &mut rng);
        assert_eq!(k.summary().samples, 1, "duplicates are not added");
        k.observe(&state(4, &[]), false, &p, &mut rng);
        assert!(!k.is_ready() && k.refits() == 0);
        assert!(k.fails_in(&state(4, &[])), "exact failure recorded");
        assert!(!k.fails_in(&state(4, &[1])));
        k.observe(&state(4, &[0, 1]), true, &p, &mut rng);
        assert_eq!(k.refits(), 1);
        assert_eq!(k.support(), &[0]);
        assert!(k.is_ready());
        assert_eq!(
            k.typical_condition(),
            Some(Cube::from_literals(4, [(0, true)]))
        );
        // Known to fail wherever a failure agrees on the support.
        assert!(k.fails_in(&state(4, &[1, 2])));
        assert!(!k.fails_in(&state(4, &[0])));
    }

    #[test]
    fn every_sample_keeps_repetitions_in_the_data() {
        let run = |every_sample: bool| {
            let p = LearnerParams {
                every_sample,
                ..LearnerParams::default()
            };
            let mut rng = rng_for(0, 0);
            let mut k = OmpGmmSkill::new(4);
            for _ in 0..3 {
                k.observe(&state(4, &[0, 2]), true, &p, &mut rng);
            }
            k.observe(&state(4, &[]), false, &p, &mut rng);
            k
        };
        // The reference: one distinct success and one failure, too few.
        let distinct = run(false);
        assert_eq!(distinct.refits(), 0);
        assert!(!distinct.is_ready());
        // The paper's D_a: four executions, three of them successes, so
        // OMP runs and the mixture is fitted on the repeated success.
        let every = run(true);
        assert_eq!(every.refits(), 1);
        assert!(every.is_ready());
        let sum = every.summary();
        assert_eq!(
            (sum.samples, sum.successes),
            (2, 1),
            "reports count distinct pairs"
        );
        let c = every.typical_condition().expect("fitted");
        assert!(
            c.literals().all(|(v, val)| val && (v == 0 || v == 2)),
            "{c:?}"
        );
        assert!(!c.is_empty());
    }

    #[test]
    fn one_success_gives_a_condition_only_with_min_successes_one() {
        let run = |min_successes: usize| {
            let p = LearnerParams {
                min_successes,
                ..LearnerParams::default()
            };
            let mut rng = rng_for(0, 0);
            let mut k = OmpGmmSkill::new(4);
            k.observe(&state(4, &[0, 2]), true, &p, &mut rng);
            k.observe(&state(4, &[]), false, &p, &mut rng);
            k.observe(&state(4, &[2]), false, &p, &mut rng);
            k
        };
        // The reference: OMP finds the support, but with one success there
        // is no mixture, so no candidate and not ready.
        let faithful = run(2);
        assert_eq!(faithful.support(), &[0]);
        assert!(!faithful.is_ready());
        assert_eq!(faithful.typical_condition(), None);
        assert!(faithful.condition(&mut rng_for(1, 0)).is_empty());
        // The option: the success restricted to the support.
        let one = run(1);
        assert_eq!(one.support(), &[0]);
        assert!(one.is_ready());
        let a = Cube::from_literals(4, [(0, true)]);
        assert_eq!(one.typical_condition(), Some(a.clone()));
        assert!(one.candidates().iter().all(|c| *c == a));
    }

    /// The kept pair counts must give the pursuit exactly what counting
    /// every sample again gives: after every refit, the support equals the
    /// one a dense Gram matrix of all the samples selects.
    #[test]
    fn kept_columns_select_what_a_dense_gram_selects() {
        use crate::learn::conditions::omp::{omp, GramProblem};
        use rand::SeedableRng;
        let n = 40;
        let p = LearnerParams::default();
        let mut data = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut rng = rng_for(0, 0);
        let mut k = OmpGmmSkill::new(n);
        let mut samples: Vec<(State, bool)> = Vec::new();
        let mut checked = 0;
        for _ in 0..150 {
            let mut s = Bits::zeros(n);
            for v in 0..n {
                if data.gen_bool(0.3) {
                    s.set(v, true);
                }
            }
            // Needs 1 and 2, with label noise.
            let ok = (s.get(1) && s.get(2)) != data.gen_bool(0.1);
            let before = k.refits();
            k.observe(&s, ok, &p, &mut rng);
            if !samples.contains(&(s.clone(), ok)) {
                samples.push((s, ok));
            }
            if k.refits() == before {
                continue;
            }
            let x: Vec<f64> = samples
                .iter()
                .flat_map(|(s, _)| (0..n).map(move |v| f64::from(u8::from(s.get(v)))))
                .collect();
            let y: Vec<f64> = samples
                .iter()
                .map(|(_, t)| f64::from(u8::from(*t)))
                .collect();
            let dense = GramProblem::from_samples(&x, &y, samples.len(), n, p.normalise);
            assert_eq!(
                k.support(),
                omp(&dense, p.omp_tolerance).support().as_slice()
            );
            checked += 1;
        }
        assert!(checked > 100, "refits checked: {checked}");
        assert!(!k.columns.is_empty(), "columns were kept between refits");
    }

    /// Refits in one shared [`RefitWork`] (as [`OmpGmm`]'s skills share
    /// it, here between two interleaved skills) learn exactly what refits
    /// in fresh vectors learn: the same supports, candidates and generator
    /// state after every sample.
    #[test]
    fn shared_refit_work_learns_what_fresh_vectors_learn() {
        use rand::SeedableRng;
        let n = 150;
        let p = LearnerParams::default();
        let mut data = rand_chacha::ChaCha8Rng::seed_from_u64(21);
        let (mut rng_a, mut rng_b) = (rng_for(2, 0), rng_for(2, 0));
        let mut shared = RefitWork::default();
        let mut a = [OmpGmmSkill::new(n), OmpGmmSkill::new(n)];
        let mut b = [OmpGmmSkill::new(n), OmpGmmSkill::new(n)];
        for step in 0..300 {
            let mut s = Bits::zeros(n);
            for v in 0..n {
                if data.gen_bool(0.3) {
                    s.set(v, true);
                }
            }
            let which = step % 2;
            let ok = if which == 0 {
                s.get(7) && s.get(70)
            } else {
                s.get(3) || s.get(140)
            } != data.gen_bool(0.1);
            a[which].observe_in(&s, ok, &p, &mut rng_a, &mut shared);
            b[which].observe(&s, ok, &p, &mut rng_b);
            assert_eq!(a[which].support(), b[which].support(), "step {step}");
            assert_eq!(a[which].candidates(), b[which].candidates(), "step {step}");
            assert_eq!(rng_a.gen::<u64>(), rng_b.gen::<u64>(), "step {step}");
        }
        assert!(a.iter().all(|k| k.refits() > 100));
    }

    /// Candidates kept because they equal the new draw's are the cubes
    /// built afresh: a learner whose candidates are dropped before every
    /// sample (so each is built again) holds the same ones after it.
    #[test]
    fn kept_candidates_are_the_cubes_built_afresh() {
        use rand::SeedableRng;
        let n = 90;
        let p = LearnerParams::default();
        let mut data = rand_chacha::ChaCha8Rng::seed_from_u64(8);
        let (mut rng_a, mut rng_b) = (rng_for(6, 0), rng_for(6, 0));
        let (mut a, mut b) = (OmpGmmSkill::new(n), OmpGmmSkill::new(n));
        let mut kept = 0;
        for step in 0..400 {
            let mut s = Bits::zeros(n);
            for v in 0..n {
                if data.gen_bool(0.4) {
                    s.set(v, true);
                }
            }
            let ok = (s.get(5) && (s.get(60) || s.get(61))) != data.gen_bool(0.1);
            let before = std::mem::take(&mut b.candidates);
            let unchanged = a.candidates.clone();
            a.observe(&s, ok, &p, &mut rng_a);
            b.observe(&s, ok, &p, &mut rng_b);
            if b.candidates.is_empty() {
                b.candidates = before;
            }
            assert_eq!(a.candidates, b.candidates, "step {step}");
            kept += a
                .candidates
                .iter()
                .zip(&unchanged)
                .filter(|(x, y)| x == y)
                .count();
        }
        assert!(kept > 100, "candidates kept: {kept}");
        // The test itself, on cubes that are not positive conjunctions.
        let mixed = Cube::from_literals(n, [(3, true), (4, false)]);
        assert!(!is_positive_cube_of(&mixed, &[3, 4]));
        assert!(!is_positive_cube_of(&mixed, &[3]));
        let pos = Cube::from_literals(n, [(3, true), (4, true)]);
        assert!(is_positive_cube_of(&pos, &[3, 4]));
        assert!(!is_positive_cube_of(&pos, &[3, 5]));
        assert!(is_positive_cube_of(&Cube::empty(n), &[]));
    }

    /// The success patterns kept from sample to sample are the map a
    /// fresh count of every success under the current support gives, with
    /// the same first row per pattern, through support changes and with
    /// repeated samples (`every_sample`).
    #[test]
    fn kept_success_patterns_are_a_fresh_count() {
        use rand::SeedableRng;
        let n = 30;
        let p = LearnerParams {
            every_sample: true,
            ..LearnerParams::default()
        };
        let mut data = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut rng = rng_for(0, 0);
        let mut k = OmpGmmSkill::new(n);
        let mut supports = BTreeSet::new();
        for _ in 0..400 {
            let mut s = Bits::zeros(n);
            for v in 0..n {
                if data.gen_bool(0.4) {
                    s.set(v, true);
                }
            }
            let ok = (s.get(3) || s.get(4)) != data.gen_bool(0.15);
            k.observe(&s, ok, &p, &mut rng);
            let mut fresh: BTreeMap<Vec<u64>, (f64, u32)> = BTreeMap::new();
            for &r in &k.successes {
                fresh
                    .entry(k.projection.of(&k.rows[r as usize]))
                    .or_insert((0.0, r))
                    .0 += 1.0;
            }
            assert_eq!(k.success_patterns, fresh);
            supports.insert(k.support.clone());
        }
        assert!(supports.len() > 2, "the support changed: {supports:?}");
    }

    /// Projections order as the masked states do (the mixture's patterns
    /// are read in that order), and agree on equality.
    #[test]
    fn projections_order_as_masked_states() {
        use rand::SeedableRng;
        let mut data = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for _ in 0..200 {
            let n = data.gen_range(1..300);
            let support: Vec<VarId> = (0..n).filter(|_| data.gen_bool(0.1)).collect();
            let mask = Bits::from_indices(n, support.iter().copied());
            let proj = Projection::new(&support);
            let mut random = || {
                let mut s = Bits::zeros(n);
                for v in 0..n {
                    if data.gen_bool(0.5) {
                        s.set(v, true);
                    }
                }
                s
            };
            let (a, b) = (random(), random());
            assert_eq!(
                proj.of(&a).cmp(&proj.of(&b)),
                a.and(&mask).cmp(&b.and(&mask))
            );
        }
    }
}
