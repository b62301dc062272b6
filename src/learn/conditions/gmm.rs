//! Gaussian mixture models fitted by expectation–maximisation: the
//! generative half of the paper's condition learner, `p(s | success)`
//! restricted to the variables OMP selected.
//!
//! What it is for: fitting `K` full-covariance components to a few dozen
//! points in a handful of dimensions and drawing samples from the result.
//! It follows the behaviour of scikit-learn's `GaussianMixture` defaults:
//! k-means (k-means++ seeded) initial responsibilities, `reg_covar = 1e-6`
//! added to every covariance diagonal, at most 100 EM iterations, stopping
//! when the mean log-likelihood changes by less than `1e-3`.
//!
//! What it must never do: panic on degenerate data (it returns `None`
//! when a covariance cannot be factorised or there are fewer points than
//! components), or draw from anything but the generator it is handed.

use super::linalg::{cholesky_into, forward_substitute, log_det_from_cholesky};
use crate::math;
use crate::sim::Rng64;
use rand::Rng;
use rand_distr::StandardNormal;

/// Settings of one fit.
#[derive(Debug, Clone, PartialEq)]
pub struct GmmOptions {
    pub components: usize,
    pub reg_covar: f64,
    pub max_iter: usize,
    pub tol: f64,
}

impl GmmOptions {
    pub fn new(components: usize) -> GmmOptions {
        GmmOptions {
            components,
            reg_covar: 1e-6,
            max_iter: 100,
            tol: 1e-3,
        }
    }
}

/// A fitted mixture over `d` dimensions.
#[derive(Debug, Clone, PartialEq)]
pub struct Gmm {
    pub d: usize,
    pub weights: Vec<f64>,
    /// One mean per component, each of length `d`.
    pub means: Vec<Vec<f64>>,
    /// One row-major `d × d` covariance per component.
    pub covariances: Vec<Vec<f64>>,
    /// Their lower Cholesky factors.
    chol: Vec<Vec<f64>>,
    /// EM iterations run.
    pub iterations: usize,
    pub converged: bool,
}

const LN_2PI: f64 = 1.837_877_066_409_345_3;
/// Points whose densities an E-step computes together
/// ([`Gmm::block_log_probs`]).
const LANES: usize = 4;

/// A fit's buffers, allocated once for all its EM iterations, and kept
/// by a learner from one fit to the next ([`Gmm::fit_weighted_in`]): a
/// 1,000-variable omp-gmm run fits a mixture after nearly every sample.
#[derive(Debug, Clone, Default)]
pub struct EmWork {
    /// The responsibilities (`n × k`).
    resp: Vec<f64>,
    /// E-step: one point's log densities, a block's, and the forward
    /// substitutions' rows.
    lp: Vec<f64>,
    block: Vec<[f64; LANES]>,
    buf: Vec<f64>,
    lanes: Vec<[f64; LANES]>,
    /// M-step: each point's weighted responsibility for one component,
    /// the points where it is not zero, and their offsets from the mean.
    r: Vec<f64>,
    live: Vec<usize>,
    diff: Vec<f64>,
}

impl EmWork {
    #[cfg(test)]
    fn new(n: usize, d: usize, k: usize) -> EmWork {
        let mut work = EmWork::default();
        work.prepare(n, d, k);
        work
    }

    /// Sized for `n` points in `d` dimensions and `k` components: the
    /// responsibilities all zero; every other buffer is written before it
    /// is read, so keeps what it held.
    fn prepare(&mut self, n: usize, d: usize, k: usize) {
        self.resp.clear();
        self.resp.resize(n * k, 0.0);
        self.lp.resize(k, 0.0);
        self.block.resize(k, [0.0; LANES]);
        self.buf.resize(d, 0.0);
        self.lanes.resize(d, [0.0; LANES]);
        self.r.resize(n, 0.0);
        self.live.clear();
        self.diff.resize(n * d, 0.0);
    }
}

impl Gmm {
    /// Fit to `x` (row-major `n × d`). `None` when `n < components`, the
    /// data are not finite, or a covariance is not positive definite.
    pub fn fit(x: &[f64], n: usize, d: usize, opts: &GmmOptions, rng: &mut Rng64) -> Option<Gmm> {
        Gmm::fit_weighted(x, &vec![1.0; n], d, opts, rng)
    }

    /// Fit to points with multiplicities: `w[i]` copies of row `i` (the
    /// same mixture as `fit` on the repeated rows, at the cost of the
    /// distinct ones). `None` as for [`Gmm::fit`], or when a weight is not
    /// positive.
    pub fn fit_weighted(
        x: &[f64],
        w: &[f64],
        d: usize,
        opts: &GmmOptions,
        rng: &mut Rng64,
    ) -> Option<Gmm> {
        Gmm::fit_weighted_in(x, w, d, opts, rng, &mut EmWork::default())
    }

    /// [`Gmm::fit_weighted`] in the buffers of `work` (what an earlier fit
    /// left there does not matter).
    pub fn fit_weighted_in(
        x: &[f64],
        w: &[f64],
        d: usize,
        opts: &GmmOptions,
        rng: &mut Rng64,
        work: &mut EmWork,
    ) -> Option<Gmm> {
        if !Gmm::can_fit(x, w, d, opts) {
            return None;
        }
        let labels = kmeans(x, w, d, opts.components, rng);
        Gmm::fit_from_labels_in(x, w, d, opts, &labels, work)
    }

    /// Whether [`Gmm::fit_weighted`] gets as far as drawing its k-means
    /// seeds: enough points, finite data, positive weights.
    pub fn can_fit(x: &[f64], w: &[f64], d: usize, opts: &GmmOptions) -> bool {
        let n = w.len();
        let k = opts.components;
        !(k == 0
            || d == 0
            || n < k
            || x.len() != n * d
            || x.iter().any(|v| !v.is_finite())
            || w.iter().any(|v| !v.is_finite() || *v <= 0.0))
    }

    /// The EM half of [`Gmm::fit_weighted`], from the k-means clusters
    /// (`labels[i] < opts.components`) of points that [`Gmm::can_fit`]:
    /// no randomness, so the same inputs give the same mixture (a learner
    /// may keep one fit and reuse it while its data and clusters stay the
    /// same).
    pub fn fit_from_labels(
        x: &[f64],
        w: &[f64],
        d: usize,
        opts: &GmmOptions,
        labels: &[usize],
    ) -> Option<Gmm> {
        Gmm::fit_from_labels_in(x, w, d, opts, labels, &mut EmWork::default())
    }

    /// [`Gmm::fit_from_labels`] in the buffers of `work`.
    pub fn fit_from_labels_in(
        x: &[f64],
        w: &[f64],
        d: usize,
        opts: &GmmOptions,
        labels: &[usize],
        work: &mut EmWork,
    ) -> Option<Gmm> {
        let n = w.len();
        let k = opts.components;
        work.prepare(n, d, k);
        let mut resp = std::mem::take(&mut work.resp);
        for (i, &c) in labels.iter().enumerate() {
            resp[i * k + c] = 1.0;
        }
        let gmm = Gmm::em(x, w, d, opts, &mut resp, work);
        work.resp = resp;
        gmm
    }

    /// EM from the responsibilities `resp` of the k-means clusters.
    fn em(
        x: &[f64],
        w: &[f64],
        d: usize,
        opts: &GmmOptions,
        resp: &mut [f64],
        work: &mut EmWork,
    ) -> Option<Gmm> {
        let k = opts.components;
        let mut gmm = Gmm {
            d,
            weights: vec![0.0; k],
            means: vec![vec![0.0; d]; k],
            covariances: vec![vec![0.0; d * d]; k],
            chol: vec![vec![0.0; d * d]; k],
            iterations: 0,
            converged: false,
        };
        gmm.m_step(x, w, resp, opts, work)?;
        let mut lower_bound = f64::NEG_INFINITY;
        for it in 1..=opts.max_iter {
            let prev = lower_bound;
            lower_bound = gmm.e_step(x, w, resp, work);
            gmm.m_step(x, w, resp, opts, work)?;
            gmm.iterations = it;
            if (lower_bound - prev).abs() < opts.tol {
                gmm.converged = true;
                break;
            }
        }
        Some(gmm)
    }

    pub fn components(&self) -> usize {
        self.weights.len()
    }

    /// Per component, `log w_j` and `log |Σ_j|`: the same for every point
    /// of one E-step, so computed once ([`Gmm::weighted_log_probs`]).
    fn log_terms(&self) -> Vec<(f64, f64)> {
        (0..self.components())
            .map(|j| {
                (
                    math::ln(self.weights[j]),
                    log_det_from_cholesky(&self.chol[j], self.d),
                )
            })
            .collect()
    }

    /// `log(w_j N(x | μ_j, Σ_j))` for every component (`terms` from
    /// [`Gmm::log_terms`]).
    fn weighted_log_probs(
        &self,
        terms: &[(f64, f64)],
        point: &[f64],
        out: &mut [f64],
        buf: &mut [f64],
    ) {
        let d = self.d;
        for (j, o) in out.iter_mut().enumerate().take(self.components()) {
            for t in 0..d {
                buf[t] = point[t] - self.means[j][t];
            }
            forward_substitute(&self.chol[j], d, buf);
            let maha: f64 = buf.iter().map(|v| v * v).sum();
            let (log_w, log_det) = terms[j];
            *o = log_w - 0.5 * (d as f64 * LN_2PI + log_det + maha);
        }
    }

    /// Mean log-likelihood of `x`.
    pub fn score(&self, x: &[f64], n: usize) -> f64 {
        let mut lp = vec![0.0; self.components()];
        let mut buf = vec![0.0; self.d];
        let mut total = 0.0;
        let terms = self.log_terms();
        for i in 0..n {
            self.weighted_log_probs(&terms, &x[i * self.d..(i + 1) * self.d], &mut lp, &mut buf);
            total += log_sum_exp(&lp);
        }
        total / n as f64
    }

    /// Responsibilities into `resp`; returns the mean log-likelihood.
    /// Points go through [`Gmm::block_log_probs`] [`LANES`] at a time
    /// (the rest one by one), each with exactly the operations of
    /// [`Gmm::weighted_log_probs`], and are summed in point order.
    fn e_step(&self, x: &[f64], w: &[f64], resp: &mut [f64], work: &mut EmWork) -> f64 {
        let (k, d) = (self.components(), self.d);
        let n = w.len();
        let EmWork {
            lp,
            block,
            buf,
            lanes,
            ..
        } = work;
        let mut total = 0.0;
        let terms = self.log_terms();
        let mut i = 0;
        while i < n {
            let whole = i + LANES <= n;
            if whole {
                self.block_log_probs(&terms, &x[i * d..(i + LANES) * d], block, lanes);
            }
            let end = if whole { i + LANES } else { i + 1 };
            for p in i..end {
                if whole {
                    for (o, b) in lp.iter_mut().zip(block.iter()) {
                        *o = b[p - i];
                    }
                } else {
                    self.weighted_log_probs(&terms, &x[p * d..(p + 1) * d], lp, buf);
                }
                let norm = log_sum_exp(lp);
                total += w[p] * norm;
                for j in 0..k {
                    resp[p * k + j] = math::exp(lp[j] - norm);
                }
            }
            i = end;
        }
        total / w.iter().sum::<f64>()
    }

    /// [`Gmm::weighted_log_probs`] of [`LANES`] consecutive points
    /// (`points`, row-major) at once: `out[j][p]` for component `j` and
    /// point `p`. Each lane does that function's operations in its order
    /// (the forward substitution's sums over earlier rows, then the sum of
    /// squares from where `Iterator::sum` starts), so the same bits; the
    /// lanes share each load of the Cholesky factor and vectorise, where
    /// one point at a time was a quarter of a 1,000-variable omp-gmm run
    /// (issue #21).
    fn block_log_probs(
        &self,
        terms: &[(f64, f64)],
        points: &[f64],
        out: &mut [[f64; LANES]],
        lanes: &mut [[f64; LANES]],
    ) {
        let d = self.d;
        let sum_start: f64 = std::iter::empty::<f64>().sum();
        for (j, o) in out.iter_mut().enumerate().take(self.components()) {
            let (mean, l) = (&self.means[j], &self.chol[j]);
            for (t, lane) in lanes.iter_mut().enumerate() {
                for (p, v) in lane.iter_mut().enumerate() {
                    *v = points[p * d + t] - mean[t];
                }
            }
            for r in 0..d {
                let (done, rest) = lanes.split_at_mut(r);
                let mut sum = rest[0];
                for (&lrk, bk) in l[r * d..r * d + r].iter().zip(done.iter()) {
                    for p in 0..LANES {
                        sum[p] -= lrk * bk[p];
                    }
                }
                let lrr = l[r * d + r];
                for p in 0..LANES {
                    rest[0][p] = sum[p] / lrr;
                }
            }
            let mut maha = [sum_start; LANES];
            for lane in lanes.iter() {
                for p in 0..LANES {
                    maha[p] += lane[p] * lane[p];
                }
            }
            let (log_w, log_det) = terms[j];
            for p in 0..LANES {
                o[p] = log_w - 0.5 * (d as f64 * LN_2PI + log_det + maha[p]);
            }
        }
    }

    /// Weights, means, covariances and their factors from the
    /// responsibilities. A point whose weighted responsibility `w·r` for a
    /// component is exactly zero is skipped in that component's mean and
    /// covariance: its terms there are `±0 · finite` (the points are
    /// finite, [`Gmm::can_fit`], and so are the means, weighted averages
    /// of them), and adding a zero changes no sum that starts at `+0.0` (a
    /// nonzero sum stays itself, a zero one stays `+0.0`, and such a sum is
    /// never `-0.0`), so every entry has the bits the full sweep gives. In a mixture over 0/1 patterns with 0.01 jitter most points
    /// have a responsibility that underflows to zero for all but one
    /// component, so this is most of the M-step's work past one component
    /// (issue #21; `gmm::tests::m_step_equals_the_full_sweep_bit_for_bit`).
    fn m_step(
        &mut self,
        x: &[f64],
        w: &[f64],
        resp: &[f64],
        opts: &GmmOptions,
        work: &mut EmWork,
    ) -> Option<()> {
        let (k, d) = (self.components(), self.d);
        let n = w.len();
        let total: f64 = w.iter().sum();
        let EmWork { r, diff, live, .. } = work;
        for j in 0..k {
            // The 10·eps keeps an emptied component from dividing by zero.
            let nk: f64 = (0..n).map(|i| w[i] * resp[i * k + j]).sum::<f64>() + 10.0 * f64::EPSILON;
            live.clear();
            for i in 0..n {
                r[i] = w[i] * resp[i * k + j];
                if r[i] != 0.0 {
                    live.push(i);
                }
            }
            let mean = &mut self.means[j];
            mean.iter_mut().for_each(|m| *m = 0.0);
            for &i in live.iter() {
                let r = r[i];
                for t in 0..d {
                    mean[t] += r * x[i * d + t];
                }
            }
            mean.iter_mut().for_each(|m| *m /= nk);
            let cov = &mut self.covariances[j];
            cov.iter_mut().for_each(|c| *c = 0.0);
            // The lower triangle only (what `cholesky` reads), mirrored at
            // the end: the same operations in the same order for every
            // entry it keeps, so the factor is bit-identical, at half the
            // work of the mixture's refits (issue #21). Row by row over
            // every point (a row stays in cache and its loop vectorises;
            // a sweep of the whole triangle per point was a third of a
            // 1,000-variable run): each entry still adds its points'
            // terms in point order. `diff` holds the live points' rows,
            // in order.
            for (l, &i) in live.iter().enumerate() {
                for t in 0..d {
                    diff[l * d + t] = x[i * d + t] - mean[t];
                }
            }
            for a in 0..d {
                let row = &mut cov[a * d..=a * d + a];
                for (l, &i) in live.iter().enumerate() {
                    let di = &diff[l * d..=l * d + a];
                    let ra = r[i] * di[a];
                    for (c, &db) in row.iter_mut().zip(di) {
                        *c += ra * db;
                    }
                }
            }
            for a in 0..d {
                for b in 0..=a {
                    cov[a * d + b] /= nk;
                }
                cov[a * d + a] += opts.reg_covar;
                for b in 0..a {
                    cov[b * d + a] = cov[a * d + b];
                }
            }
            cholesky_into(cov, d, &mut self.chol[j])?;
            self.weights[j] = nk / total;
        }
        Some(())
    }

    /// `count` points drawn from the mixture (row-major `count × d`).
    pub fn sample(&self, count: usize, rng: &mut Rng64) -> Vec<f64> {
        let d = self.d;
        let total: f64 = self.weights.iter().sum();
        let mut out = Vec::with_capacity(count * d);
        let mut z = vec![0.0; d];
        for _ in 0..count {
            let u: f64 = rng.gen::<f64>() * total;
            let mut acc = 0.0;
            let mut j = self.components() - 1;
            for (c, w) in self.weights.iter().enumerate() {
                acc += w;
                if u < acc {
                    j = c;
                    break;
                }
            }
            for v in z.iter_mut() {
                *v = rng.sample(StandardNormal);
            }
            let l = &self.chol[j];
            for a in 0..d {
                let lz: f64 = (0..=a).map(|b| l[a * d + b] * z[b]).sum();
                out.push(self.means[j][a] + lz);
            }
        }
        out
    }
}

fn log_sum_exp(v: &[f64]) -> f64 {
    let m = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !m.is_finite() {
        return m;
    }
    m + math::ln(v.iter().map(|&x| math::exp(x - m)).sum::<f64>())
}

fn sq_dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// Lloyd's k-means from k-means++ seeds (with `2 + ln k` local trials per
/// seed, as scikit-learn) over points with multiplicities `w`; the cluster
/// of every point.
pub fn kmeans(x: &[f64], w: &[f64], d: usize, k: usize, rng: &mut Rng64) -> Vec<usize> {
    let n = w.len();
    let point = |i: usize| &x[i * d..(i + 1) * d];
    let mut centres: Vec<Vec<f64>> = Vec::with_capacity(k);
    let total: f64 = w.iter().sum();
    let first = {
        let u = rng.gen::<f64>() * total;
        let mut acc = 0.0;
        let mut c = n - 1;
        for (i, wi) in w.iter().enumerate() {
            acc += wi;
            if u < acc {
                c = i;
                break;
            }
        }
        c
    };
    centres.push(point(first).to_vec());
    let mut closest: Vec<f64> = (0..n)
        .map(|i| w[i] * sq_dist(point(i), &centres[0]))
        .collect();
    let trials = 2 + math::ln(k as f64) as usize;
    while centres.len() < k {
        let pot: f64 = closest.iter().sum();
        let mut best: Option<(f64, usize, Vec<f64>)> = None;
        for _ in 0..trials {
            let cand = if pot > 0.0 {
                let u = rng.gen::<f64>() * pot;
                let mut acc = 0.0;
                let mut c = n - 1;
                for (i, w) in closest.iter().enumerate() {
                    acc += w;
                    if u < acc {
                        c = i;
                        break;
                    }
                }
                c
            } else {
                rng.gen_range(0..n)
            };
            let new_closest: Vec<f64> = (0..n)
                .map(|i| closest[i].min(w[i] * sq_dist(point(i), point(cand))))
                .collect();
            let new_pot: f64 = new_closest.iter().sum();
            if best.as_ref().map_or(true, |b| new_pot < b.0) {
                best = Some((new_pot, cand, new_closest));
            }
        }
        if let Some((_, c, nc)) = best {
            centres.push(point(c).to_vec());
            closest = nc;
        }
    }
    let mut labels = vec![usize::MAX; n];
    for _ in 0..300 {
        let mut changed = false;
        for (i, label) in labels.iter_mut().enumerate() {
            let mut best = 0;
            let mut bd = f64::INFINITY;
            for (c, centre) in centres.iter().enumerate() {
                let dd = sq_dist(point(i), centre);
                if dd < bd {
                    bd = dd;
                    best = c;
                }
            }
            if *label != best {
                *label = best;
                changed = true;
            }
        }
        if !changed {
            break;
        }
        for (c, centre) in centres.iter_mut().enumerate() {
            let members: Vec<usize> = (0..n).filter(|&i| labels[i] == c).collect();
            // An emptied cluster keeps its centre.
            if members.is_empty() {
                continue;
            }
            let mass: f64 = members.iter().map(|&i| w[i]).sum();
            for t in 0..d {
                centre[t] = members.iter().map(|&i| w[i] * x[i * d + t]).sum::<f64>() / mass;
            }
        }
    }
    labels
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::rng_for;

    fn two_clusters(rng: &mut Rng64) -> Vec<f64> {
        let mut x = Vec::new();
        for i in 0..40 {
            let (cx, cy) = if i % 2 == 0 { (0.0, 0.0) } else { (5.0, 5.0) };
            let nx: f64 = rng.sample(StandardNormal);
            let ny: f64 = rng.sample(StandardNormal);
            x.push(cx + 0.3 * nx);
            x.push(cy + 0.3 * ny);
        }
        x
    }

    #[test]
    fn em_separates_two_clusters() {
        let mut rng = rng_for(1, 9);
        let x = two_clusters(&mut rng);
        let g = Gmm::fit(&x, 40, 2, &GmmOptions::new(2), &mut rng).expect("fits");
        let mut means = g.means.clone();
        means.sort_by(|a, b| a[0].total_cmp(&b[0]));
        assert!(
            means[0][0].abs() < 0.3 && means[0][1].abs() < 0.3,
            "{means:?}"
        );
        assert!((means[1][0] - 5.0).abs() < 0.3 && (means[1][1] - 5.0).abs() < 0.3);
        for w in &g.weights {
            assert!((w - 0.5).abs() < 1e-6);
        }
        // Each component's variance is near the generating 0.09.
        for c in &g.covariances {
            assert!(c[0] > 0.02 && c[0] < 0.3, "{c:?}");
        }
        let s = g.sample(200, &mut rng);
        let near_far = s.chunks(2).filter(|p| p[0] > 2.5).count();
        assert!((60..140).contains(&near_far), "{near_far}");
    }

    #[test]
    fn too_few_points_or_degenerate_data_give_none() {
        let mut rng = rng_for(0, 0);
        assert!(Gmm::fit(&[1.0, 2.0], 2, 1, &GmmOptions::new(3), &mut rng).is_none());
        assert!(Gmm::fit(&[f64::NAN, 2.0], 2, 1, &GmmOptions::new(1), &mut rng).is_none());
        // Identical points: reg_covar keeps the covariance definite.
        let g = Gmm::fit(&[1.0; 6], 6, 1, &GmmOptions::new(1), &mut rng).expect("reg_covar");
        assert!((g.means[0][0] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn weights_act_as_repeated_points() {
        // Two patterns, 30 and 10 copies: weights 0.75 / 0.25, whether
        // given repeated or weighted.
        let x = [0.0, 1.0, 1.0, 0.0];
        let g = Gmm::fit_weighted(
            &x,
            &[30.0, 10.0],
            2,
            &GmmOptions::new(2),
            &mut rng_for(0, 0),
        )
        .expect("fits");
        let mut w = g.weights.clone();
        w.sort_by(f64::total_cmp);
        assert!(
            (w[0] - 0.25).abs() < 1e-9 && (w[1] - 0.75).abs() < 1e-9,
            "{w:?}"
        );
        let mut rep = Vec::new();
        for _ in 0..30 {
            rep.extend_from_slice(&x[..2]);
        }
        for _ in 0..10 {
            rep.extend_from_slice(&x[2..]);
        }
        let r = Gmm::fit(&rep, 40, 2, &GmmOptions::new(2), &mut rng_for(0, 0)).expect("fits");
        let mut rw = r.weights.clone();
        rw.sort_by(f64::total_cmp);
        assert!((rw[0] - w[0]).abs() < 1e-9);
    }

    /// The E-step's blocks of points give each point's densities bit for
    /// bit as one point at a time does, and the M-step's row-by-row
    /// covariance is the per-point sweep's (both kept beside the paper
    /// profile's identity check, which needs exactly these bits).
    #[test]
    fn blocked_steps_give_the_one_point_arithmetic_bit_for_bit() {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let mut rng = rng_for(4, 2);
        for case in 0..60 {
            let d = 1 + case % 9;
            let n = 3 + (case * 7) % 23;
            let x: Vec<f64> = (0..n * d)
                .map(|_| {
                    let z: f64 = rng.sample(StandardNormal);
                    f64::from(u8::from(rng.gen_bool(0.5))) + 0.01 * z
                })
                .collect();
            let w: Vec<f64> = (0..n).map(|_| f64::from(rng.gen_range(1..5u8))).collect();
            let opts = GmmOptions::new(1 + case % 3);
            let Some(g) = Gmm::fit_weighted(&x, &w, d, &opts, &mut rng) else {
                continue;
            };
            let k = g.components();
            // E-step: blocks against single points.
            let mut resp = vec![0.0; n * k];
            let mut work = EmWork::new(n, d, k);
            g.e_step(&x, &w, &mut resp, &mut work);
            let terms = g.log_terms();
            let (mut lp, mut buf) = (vec![0.0; k], vec![0.0; d]);
            for i in 0..n {
                g.weighted_log_probs(&terms, &x[i * d..(i + 1) * d], &mut lp, &mut buf);
                let norm = log_sum_exp(&lp);
                let want: Vec<f64> = lp.iter().map(|l| math::exp(l - norm)).collect();
                assert_eq!(bits(&resp[i * k..(i + 1) * k]), bits(&want), "case {case}");
            }
            // M-step: the row-by-row covariance over the points with a
            // nonzero responsibility against the per-point sweep over all
            // of them, with the E-step's responsibilities and with some
            // made exactly zero (hard assignments, as 0/1 patterns give).
            let mut hard = resp.clone();
            for (i, row) in hard.chunks_mut(k).enumerate() {
                for (j, r) in row.iter_mut().enumerate() {
                    if *r < 0.5 || (i + j) % 5 == 0 {
                        *r = 0.0;
                    }
                }
            }
            for resp in [&resp, &hard] {
                let mut m = g.clone();
                if m.m_step(&x, &w, resp, &opts, &mut work).is_none() {
                    continue;
                }
                full_sweep_m_step(&m, &x, &w, resp, &opts, case);
            }
        }
    }

    /// The M-step's results for `resp`, each computed over every point
    /// (zero responsibilities included) with the one-point arithmetic.
    fn full_sweep_m_step(
        m: &Gmm,
        x: &[f64],
        w: &[f64],
        resp: &[f64],
        opts: &GmmOptions,
        case: usize,
    ) {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let (n, d, k) = (w.len(), m.d, m.components());
        {
            for j in 0..k {
                let nk: f64 =
                    (0..n).map(|i| w[i] * resp[i * k + j]).sum::<f64>() + 10.0 * f64::EPSILON;
                let mut mean = vec![0.0; d];
                for i in 0..n {
                    let r = w[i] * resp[i * k + j];
                    for t in 0..d {
                        mean[t] += r * x[i * d + t];
                    }
                }
                mean.iter_mut().for_each(|m| *m /= nk);
                assert_eq!(bits(&m.means[j]), bits(&mean), "case {case}");
                let mut cov = vec![0.0; d * d];
                let mut diff = vec![0.0; d];
                for i in 0..n {
                    let r = w[i] * resp[i * k + j];
                    for t in 0..d {
                        diff[t] = x[i * d + t] - mean[t];
                    }
                    for a in 0..d {
                        let ra = r * diff[a];
                        for b in 0..=a {
                            cov[a * d + b] += ra * diff[b];
                        }
                    }
                }
                for a in 0..d {
                    for b in 0..=a {
                        cov[a * d + b] /= nk;
                    }
                    cov[a * d + a] += opts.reg_covar;
                    for b in 0..a {
                        cov[b * d + a] = cov[a * d + b];
                    }
                }
                assert_eq!(bits(&m.covariances[j]), bits(&cov), "case {case}");
                let l = super::super::linalg::cholesky(&cov, d).expect("definite");
                assert_eq!(bits(&m.chol[j]), bits(&l), "case {case}");
            }
        }
    }

    #[test]
    fn fit_is_deterministic_per_seed() {
        let x = two_clusters(&mut rng_for(3, 0));
        let a = Gmm::fit(&x, 40, 2, &GmmOptions::new(3), &mut rng_for(5, 0));
        let b = Gmm::fit(&x, 40, 2, &GmmOptions::new(3), &mut rng_for(5, 0));
        assert_eq!(a, b);
    }
}
