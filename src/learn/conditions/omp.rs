//! Orthogonal matching pursuit (OMP) with a residual tolerance: which few
//! state variables explain a skill's success.
//!
//! What it is for: the first stage of the paper's condition learner. The
//! fit works on the Gram form of the centred (and, as the reference's
//! library version did, unit-normalised) design matrix, so a learner can
//! keep running counts of its samples and refit without building the
//! `d × d` matrix: the pursuit reads only the columns it selects ([`Gram`]). Each round selects the column most correlated with the
//! residual (first one on ties, with the column swaps of the textbook
//! Cholesky-OMP, so ties resolve as scikit-learn's `orthogonal_mp_gram`
//! does), solves least squares on the selected set through an updated
//! Cholesky factor, and stops once the squared residual norm is at most the
//! tolerance, when no column correlates with the residual any more, or when
//! the next column depends linearly on the selected ones. With no more
//! samples than variables scikit-learn pursues on the samples instead of
//! the Gram matrix, where "no column correlates" is tested against the
//! target rather than the residual; [`GramProblem::gram_path`] keeps that
//! difference, so the supports are the reference's.
//!
//! What it must never do: panic on degenerate data (constant or duplicate
//! columns, fewer samples than variables), or draw randomness.

/// The normal equations of a centred regression problem: `gram = XᵀX`
/// (row-major `d × d`), `xy = Xᵀy`, `y_sq = yᵀy`.
#[derive(Debug, Clone, PartialEq)]
pub struct GramProblem {
    pub d: usize,
    pub gram: Vec<f64>,
    pub xy: Vec<f64>,
    pub y_sq: f64,
    /// Whether scikit-learn would fit this problem on its Gram matrix:
    /// `OrthogonalMatchingPursuit` precomputes it only with more samples
    /// than variables. Otherwise it runs the pursuit on the samples
    /// themselves (`_cholesky_omp`), whose "inner product too small" stop
    /// tests the column's correlation with the target `y` rather than with
    /// the residual: a column uncorrelated with `y` ends the pursuit when it
    /// becomes the best one. [`omp`] reproduces both.
    pub gram_path: bool,
}

impl GramProblem {
    /// From dense samples (`x` row-major `n × d`, `y` of length `n`): centre
    /// every column and the target (fit with intercept) and, with
    /// `normalise`, scale every centred column to unit norm (a constant
    /// column keeps scale 1 and so stays all zero).
    pub fn from_samples(x: &[f64], y: &[f64], n: usize, d: usize, normalise: bool) -> GramProblem {
        let mut sums = vec![0.0; d];
        let mut cross = vec![0.0; d * d];
        let mut xy = vec![0.0; d];
        let (mut y_sum, mut y_sq) = (0.0, 0.0);
        for r in 0..n {
            let row = &x[r * d..(r + 1) * d];
            for i in 0..d {
                sums[i] += row[i];
                xy[i] += row[i] * y[r];
                for j in 0..d {
                    cross[i * d + j] += row[i] * row[j];
                }
            }
            y_sum += y[r];
            y_sq += y[r] * y[r];
        }
        GramProblem::from_sums(n as f64, &sums, &cross, &xy, y_sum, y_sq, normalise)
    }

    /// From raw sums over `n` samples: `sums[i] = Σ xᵢ`, `cross[i·d+j] =
    /// Σ xᵢxⱼ`, `xy[i] = Σ xᵢ y`, `y_sum = Σ y`, `y_sq = Σ y²`.
    pub fn from_sums(
        n: f64,
        sums: &[f64],
        cross: &[f64],
        xy: &[f64],
        y_sum: f64,
        y_sq: f64,
        normalise: bool,
    ) -> GramProblem {
        let d = sums.len();
        let mut gram = vec![0.0; d * d];
        for i in 0..d {
            for j in 0..d {
                gram[i * d + j] = cross[i * d + j] - sums[i] * sums[j] / n;
            }
        }
        let mut cxy: Vec<f64> = (0..d).map(|i| xy[i] - sums[i] * y_sum / n).collect();
        let cy_sq = y_sq - y_sum * y_sum / n;
        if normalise {
            let scale: Vec<f64> = (0..d)
                .map(|i| {
                    let v = gram[i * d + i];
                    if v > 0.0 {
                        v.sqrt()
                    } else {
                        1.0
                    }
                })
                .collect();
            for i in 0..d {
                for j in 0..d {
                    gram[i * d + j] /= scale[i] * scale[j];
                }
                cxy[i] /= scale[i];
            }
        }
        GramProblem {
            d,
            gram,
            xy: cxy,
            y_sq: cy_sq,
            gram_path: n > d as f64,
        }
    }
}

/// The normal equations as the pursuit reads them: it needs `Xᵀy`, `yᵀy`,
/// the diagonal, and only the Gram columns of the variables it selects, so
/// a learner with many variables need never build the `d × d` matrix
/// ([`CountGram`]).
pub trait Gram {
    fn d(&self) -> usize;
    /// `Xᵀy` (centred, normalised as the problem is).
    fn xy(&self) -> &[f64];
    fn y_sq(&self) -> f64;
    /// See [`GramProblem::gram_path`].
    fn gram_path(&self) -> bool;
    /// `G[j][j]`.
    fn diagonal(&self, j: usize) -> f64;
    /// Column `j` into `out` (whatever it held replaced): `G[c][j]` for
    /// every `c`.
    fn column_into(&self, j: usize, out: &mut Vec<f64>);
    /// Column `j` as a new vector.
    fn column(&self, j: usize) -> Vec<f64> {
        let mut out = Vec::new();
        self.column_into(j, &mut out);
        out
    }
}

impl Gram for GramProblem {
    fn d(&self) -> usize {
        self.d
    }
    fn xy(&self) -> &[f64] {
        &self.xy
    }
    fn y_sq(&self) -> f64 {
        self.y_sq
    }
    fn gram_path(&self) -> bool {
        self.gram_path
    }
    fn diagonal(&self, j: usize) -> f64 {
        self.gram[j * self.d + j]
    }
    fn column_into(&self, j: usize, out: &mut Vec<f64>) {
        out.clear();
        out.extend((0..self.d).map(|c| self.gram[c * self.d + j]));
    }
}

/// The Gram form of binary samples from counts: `ones[i]` = samples with
/// `xᵢ` true, `xy[i]` = successes with `xᵢ` true, and a source of a
/// column's pair counts (`Σ m·xⱼ·x_c` for every `c`, over the distinct
/// rows with their multiplicities `m`: [`pair_counts`], or a learner's
/// counts kept up to date as samples arrive). Every entry is computed with
/// exactly the operations [`GramProblem::from_sums`] uses (for 0/1 data
/// `Σxᵢxᵢ = Σxᵢ`, and the counts are exact in `f64` whatever order they
/// were summed in), so a pursuit gives bit-identical fits while memory is
/// `O(d)` plus the rows.
pub struct CountGram<'a, P> {
    n: f64,
    sums: &'a [f64],
    scale: Vec<f64>,
    xy: Vec<f64>,
    y_sq: f64,
    pairs: P,
}

/// Column `j`'s pair counts over `rows` (each distinct sample with its
/// multiplicity): for every `c`, `Σ m` over the rows where `xⱼ` and `x_c`
/// are both true. Integer sums, so exact in any order.
pub fn pair_counts<'a>(
    rows: impl Iterator<Item = (&'a crate::ir::State, f64)>,
    j: usize,
    d: usize,
) -> Vec<f64> {
    let mut pairs = Vec::new();
    pair_counts_into(rows, j, d, &mut pairs);
    pairs
}

/// [`pair_counts`] into `out` (whatever it held replaced).
pub fn pair_counts_into<'a>(
    rows: impl Iterator<Item = (&'a crate::ir::State, f64)>,
    j: usize,
    d: usize,
    out: &mut Vec<f64>,
) {
    out.clear();
    out.resize(d, 0.0);
    for (x, m) in rows {
        if x.get(j) {
            for c in x.ones_iter() {
                out[c] += m;
            }
        }
    }
}

impl<'a, P> CountGram<'a, P>
where
    P: Fn(usize, &mut Vec<f64>),
{
    /// `pairs(j, out)` puts column `j`'s pair counts ([`pair_counts`])
    /// over the samples `sums` and `xy` count into `out`; `y_sum`, `y_sq`
    /// as in [`GramProblem::from_sums`].
    pub fn new(
        n: f64,
        sums: &'a [f64],
        xy: &[f64],
        y_sum: f64,
        y_sq: f64,
        normalise: bool,
        pairs: P,
    ) -> Self {
        CountGram::with_buffers(
            n,
            sums,
            xy,
            y_sum,
            y_sq,
            normalise,
            pairs,
            (Vec::new(), Vec::new()),
        )
    }

    /// [`CountGram::new`] in the vectors of an earlier one
    /// ([`CountGram::into_buffers`]): the same entries, without
    /// allocating two `d`-vectors per refit.
    #[allow(clippy::too_many_arguments)]
    pub fn with_buffers(
        n: f64,
        sums: &'a [f64],
        xy: &[f64],
        y_sum: f64,
        y_sq: f64,
        normalise: bool,
        pairs: P,
        buffers: (Vec<f64>, Vec<f64>),
    ) -> Self {
        let (mut scale, mut cxy) = buffers;
        // Without a branch per variable (the square root of a negative
        // diagonal is computed and not used), so both loops vectorise.
        scale.clear();
        scale.extend(sums.iter().map(|&s| {
            let v = s - s * s / n;
            let root = v.sqrt();
            if normalise && v > 0.0 {
                root
            } else {
                1.0
            }
        }));
        cxy.clear();
        if normalise {
            cxy.extend(
                xy.iter()
                    .zip(sums)
                    .zip(&scale)
                    .map(|((&x, &s), &k)| (x - s * y_sum / n) / k),
            );
        } else {
            cxy.extend(xy.iter().zip(sums).map(|(&x, &s)| x - s * y_sum / n));
        }
        let xy = cxy;
        CountGram {
            n,
            sums,
            scale,
            xy,
            y_sq: y_sq - y_sum * y_sum / n,
            pairs,
            // `normalise` is folded into `scale` (1 when off: `x / (1·1)`
            // is `x`, so the unnormalised entries are unchanged too).
        }
    }

    /// The vectors for the next [`CountGram::with_buffers`].
    pub fn into_buffers(self) -> (Vec<f64>, Vec<f64>) {
        (self.scale, self.xy)
    }
}

impl<'a, P> Gram for CountGram<'a, P>
where
    P: Fn(usize, &mut Vec<f64>),
{
    fn d(&self) -> usize {
        self.sums.len()
    }
    fn xy(&self) -> &[f64] {
        &self.xy
    }
    fn y_sq(&self) -> f64 {
        self.y_sq
    }
    fn gram_path(&self) -> bool {
        self.n > self.sums.len() as f64
    }
    fn diagonal(&self, j: usize) -> f64 {
        let g = self.sums[j] - self.sums[j] * self.sums[j] / self.n;
        g / (self.scale[j] * self.scale[j])
    }
    fn column_into(&self, j: usize, out: &mut Vec<f64>) {
        (self.pairs)(j, out);
        let (sj, scale_j) = (self.sums[j], self.scale[j]);
        for (c, e) in out.iter_mut().enumerate() {
            let g = *e - self.sums[c] * sj / self.n;
            *e = g / (self.scale[c] * scale_j);
        }
    }
}

/// What a pursuit found.
#[derive(Debug, Clone, PartialEq)]
pub struct OmpFit {
    /// The selected columns, in selection order.
    pub selected: Vec<usize>,
    /// One coefficient per column (zero outside the selection).
    pub coef: Vec<f64>,
    /// Squared residual norm at the end.
    pub residual_sq: f64,
}

impl OmpFit {
    /// The columns with a non-zero coefficient, ascending: the support.
    pub fn support(&self) -> Vec<usize> {
        let mut s: Vec<usize> = self
            .coef
            .iter()
            .enumerate()
            .filter(|(_, c)| **c != 0.0)
            .map(|(i, _)| i)
            .collect();
        s.sort_unstable();
        s
    }
}

/// Orthogonal matching pursuit on the normal equations until the squared
/// residual norm is at most `tol`.
pub fn omp(p: &impl Gram, tol: f64) -> OmpFit {
    let mut work = OmpWork::default();
    let residual_sq = omp_in(p, tol, &mut work);
    let mut coef = vec![0.0; p.d()];
    for (&c, &gm) in work.active.iter().zip(&work.gamma) {
        coef[c] = gm;
    }
    OmpFit {
        selected: work.active,
        coef,
        residual_sq,
    }
}

/// The pursuit's vectors, kept from one [`omp_in`] to the next so that a
/// learner refitting after every sample does not allocate its `d`-vectors
/// (the order, the correlations, `β`, the selected columns) each time.
/// After a pursuit, [`OmpWork::selected`] and [`OmpWork::support`] are its
/// result.
#[derive(Debug, Clone, Default)]
pub struct OmpWork {
    /// The Gram columns of the selected variables (the first
    /// `active.len()`; the rest are spare vectors).
    columns: Vec<Vec<f64>>,
    order: Vec<usize>,
    alpha: Vec<f64>,
    beta: Vec<f64>,
    active: Vec<usize>,
    gamma: Vec<f64>,
}

impl OmpWork {
    /// The selected columns, in selection order ([`OmpFit::selected`]).
    pub fn selected(&self) -> &[usize] {
        &self.active
    }

    /// The selected columns with a non-zero coefficient, ascending
    /// ([`OmpFit::support`]).
    pub fn support(&self) -> Vec<usize> {
        let mut s: Vec<usize> = self
            .active
            .iter()
            .zip(&self.gamma)
            .filter(|(_, g)| **g != 0.0)
            .map(|(&c, _)| c)
            .collect();
        s.sort_unstable();
        s
    }
}

/// [`omp`] in `work`'s vectors; returns the squared residual norm and
/// leaves the selection and coefficients in `work`. The same operations
/// in the same order as a pursuit in fresh vectors.
pub fn omp_in(p: &impl Gram, tol: f64, work: &mut OmpWork) -> f64 {
    let d = p.d();
    let xy = p.xy();
    let min_float = f64::EPSILON;
    let OmpWork {
        columns,
        order,
        alpha,
        beta,
        active,
        gamma,
    } = work;
    // The Gram columns of the selected variables, in selection order: all
    // the pursuit reads besides the diagonal (`G` is symmetric, so
    // `G[a][col]` is `columns[a][col]`).
    // position → column; selected columns are swapped to the front, which
    // decides ties between equally correlated columns.
    order.clear();
    order.extend(0..d);
    alpha.clear();
    alpha.extend_from_slice(xy);
    active.clear();
    gamma.clear();
    // Cholesky factor of the Gram matrix restricted to `active`: row `i`
    // holds its `i + 1` entries.
    let mut l: Vec<Vec<f64>> = Vec::new();
    let mut residual_sq = p.y_sq();
    // Where `Iterator::sum` of `f64` starts (its sign of zero decides an
    // all-zero β's bits).
    let sum_start: f64 = std::iter::empty::<f64>().sum();
    while active.len() < d {
        let lam = first_largest(order, alpha);
        let k = active.len();
        let col = order[lam];
        // The "inner product too small" stop: on the Gram path the
        // correlation with the residual, on the sample path (few samples)
        // the correlation with `y` (see `GramProblem::gram_path`).
        let inner = if p.gram_path() { alpha[col] } else { xy[col] };
        if lam < k || inner * inner < min_float {
            break;
        }
        if k > 0 {
            // New row of the factor: solve L w = G[active, col].
            let mut w: Vec<f64> = columns[..k].iter().map(|column| column[col]).collect();
            for i in 0..k {
                let mut s = w[i];
                for j in 0..i {
                    s -= l[i][j] * w[j];
                }
                w[i] = s / l[i][i];
            }
            let v: f64 = w.iter().map(|x| x * x).sum();
            let lkk = p.diagonal(col) - v;
            if lkk <= min_float {
                // The column depends on the selected ones.
                break;
            }
            w.push(lkk.sqrt());
            l.push(w);
        } else {
            let v = p.diagonal(col);
            if v <= min_float {
                break;
            }
            l.push(vec![v.sqrt()]);
        }
        order.swap(k, lam);
        active.push(col);
        if columns.len() == k {
            columns.push(Vec::new());
        }
        p.column_into(col, &mut columns[k]);
        let k = active.len();
        // Least squares on the selected set: (L Lᵀ) γ = Xᵀy restricted.
        gamma.clear();
        gamma.extend(active.iter().map(|&a| xy[a]));
        for i in 0..k {
            let mut s = gamma[i];
            for j in 0..i {
                s -= l[i][j] * gamma[j];
            }
            gamma[i] = s / l[i][i];
        }
        for i in (0..k).rev() {
            let mut s = gamma[i];
            for j in i + 1..k {
                s -= l[j][i] * gamma[j];
            }
            gamma[i] = s / l[i][i];
        }
        // ‖y − X_S γ‖² = yᵀy − γᵀ X_Sᵀ y at the least-squares solution.
        // Tested before the correlations are updated: when it stops the
        // pursuit they would not be read (most refits of a 1,000-variable
        // run select one column and stop here, issue #21).
        let explained: f64 = active
            .iter()
            .zip(gamma.iter())
            .map(|(&s, gm)| xy[s] * gm)
            .sum();
        residual_sq = p.y_sq() - explained;
        if residual_sq.abs() <= tol {
            break;
        }
        // β[c] = Σⱼ G[c][active j]·γⱼ, accumulated one selected column at
        // a time over every `c` (a loop that vectorises; per variable it
        // was a strided `sum()` across the columns, a tenth of a
        // 1,000-variable omp-gmm run, issue #21). Each `β[c]` gets the
        // same additions in the same order from the same start as that
        // `sum()`, so the same bits.
        beta.clear();
        beta.resize(d, sum_start);
        for (column, &gm) in columns[..k].iter().zip(gamma.iter()) {
            for (b, &g) in beta.iter_mut().zip(column) {
                *b += g * gm;
            }
        }
        for ((a, &x), &b) in alpha.iter_mut().zip(xy).zip(beta.iter()) {
            *a = x - b;
        }
    }
    residual_sq
}

/// The first position in `order` whose column has the largest `|alpha|`
/// (0 when there is none: no columns, or every value NaN): what a scan
/// keeping the first strictly larger value finds. The largest value is
/// found first, over `alpha` directly (`order` is a permutation of its
/// columns, and a maximum does not depend on the order it is taken in),
/// in lanes without a branch, then the first position holding it; a scan
/// through `order` with a branch per column was most of the pursuit's
/// time at 1,000 variables (issue #21).
fn first_largest(order: &[usize], alpha: &[f64]) -> usize {
    const W: usize = 8;
    let mut lanes = [f64::NEG_INFINITY; W];
    let chunks = alpha.chunks_exact(W);
    let rest = chunks.remainder();
    for chunk in chunks {
        for (m, &x) in lanes.iter_mut().zip(chunk) {
            let a = x.abs();
            *m = if a > *m { a } else { *m };
        }
    }
    let mut best = f64::NEG_INFINITY;
    for &m in lanes.iter() {
        if m > best {
            best = m;
        }
    }
    for &x in rest {
        let a = x.abs();
        if a > best {
            best = a;
        }
    }
    if best == f64::NEG_INFINITY {
        return 0;
    }
    order
        .iter()
        .position(|&col| alpha[col].abs() == best)
        .unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_exact_linear_support() {
        // y = 2·x1 − x3 over 5 columns, 8 samples in general position.
        let rows: [[f64; 5]; 8] = [
            [1., 0., 0., 1., 0.],
            [0., 1., 1., 0., 1.],
            [1., 1., 0., 0., 0.],
            [0., 0., 1., 1., 1.],
            [1., 0., 1., 0., 1.],
            [0., 1., 0., 1., 0.],
            [1., 1., 1., 1., 0.],
            [0., 0., 0., 0., 1.],
        ];
        let x: Vec<f64> = rows.iter().flatten().copied().collect();
        let y: Vec<f64> = rows.iter().map(|r| 2.0 * r[1] - r[3]).collect();
        for normalise in [false, true] {
            let p = GramProblem::from_samples(&x, &y, 8, 5, normalise);
            let fit = omp(&p, 1e-9);
            assert_eq!(fit.support(), vec![1, 3], "normalise={normalise}");
            assert!(fit.residual_sq.abs() < 1e-9);
        }
    }

    #[test]
    fn tolerance_stops_early_and_constant_columns_are_never_chosen() {
        // Column 0 constant, column 1 strongly predictive, column 2 weakly.
        let rows: [[f64; 3]; 6] = [
            [1., 1., 0.],
            [1., 1., 1.],
            [1., 0., 0.],
            [1., 0., 1.],
            [1., 1., 0.],
            [1., 0., 0.],
        ];
        let x: Vec<f64> = rows.iter().flatten().copied().collect();
        let y = [1., 1., 0., 1., 1., 0.];
        let p = GramProblem::from_samples(&x, &y, 6, 3, true);
        let loose = omp(&p, 1.0);
        assert_eq!(loose.support(), vec![1]);
        let tight = omp(&p, 1e-12);
        assert!(!tight.support().contains(&0));
        assert_eq!(tight.support(), vec![1, 2]);
    }

    #[test]
    fn with_few_samples_a_column_uncorrelated_with_y_stops_the_pursuit() {
        // y = (1, 1, 0, 0); x0 = (1, 1, 1, 0) correlates with it, x1 =
        // (1, 0, 1, 0) does not, but does with the residual after x0.
        let x0 = [1., 1., 1., 0.];
        let x1 = [1., 0., 1., 0.];
        let y = [1., 1., 0., 0.];
        let rows = |d: usize| -> Vec<f64> {
            (0..4)
                .flat_map(|r| {
                    let mut row = vec![0.0; d];
                    row[0] = x0[r];
                    row[1] = x1[r];
                    row
                })
                .collect()
        };
        // 4 samples, 2 variables: scikit-learn's Gram path takes both.
        let gram = GramProblem::from_samples(&rows(2), &y, 4, 2, true);
        assert!(gram.gram_path);
        assert_eq!(omp(&gram, 1e-9).support(), vec![0, 1]);
        // 4 samples, 4 variables (two constant): its sample path stops at
        // x1, whose correlation with y is zero.
        let few = GramProblem::from_samples(&rows(4), &y, 4, 4, true);
        assert!(!few.gram_path);
        let fit = omp(&few, 1e-9);
        assert_eq!(fit.support(), vec![0]);
        assert!((fit.residual_sq - 2.0 / 3.0).abs() < 1e-9, "{fit:?}");
    }

    /// The counted Gram form gives bit-identical fits to the dense sums,
    /// with repeated rows, constant and duplicate columns, both paths and
    /// both normalisations.
    #[test]
    fn counted_gram_equals_dense_sums_bit_for_bit() {
        use crate::ir::Bits;
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut work = OmpWork::default();
        for case in 0..400 {
            let d = rng.gen_range(1..24);
            let n = rng.gen_range(2..40);
            let density = rng.gen_range(0.05..0.95);
            let mut rows: Vec<Bits> = Vec::new();
            for _ in 0..n {
                if !rows.is_empty() && rng.gen_bool(0.2) {
                    let again = rows[rng.gen_range(0..rows.len())].clone();
                    rows.push(again);
                    continue;
                }
                let mut x = Bits::zeros(d);
                for v in 0..d {
                    if rng.gen_bool(density) {
                        x.set(v, true);
                    }
                }
                if d > 2 && case % 3 == 0 {
                    // A duplicate column and a constant one.
                    x.set(1, x.get(0));
                    x.set(2, true);
                }
                rows.push(x);
            }
            let y: Vec<f64> = rows
                .iter()
                .map(|_| if rng.gen_bool(0.5) { 1.0 } else { 0.0 })
                .collect();
            let dense: Vec<f64> = rows
                .iter()
                .flat_map(|x| (0..d).map(move |v| if x.get(v) { 1.0 } else { 0.0 }))
                .collect();
            let mut sums = vec![0.0; d];
            let mut xy = vec![0.0; d];
            let mut counted: std::collections::BTreeMap<Bits, f64> = Default::default();
            for (x, t) in rows.iter().zip(&y) {
                for v in x.ones_iter() {
                    sums[v] += 1.0;
                    xy[v] += t;
                }
                *counted.entry(x.clone()).or_insert(0.0) += 1.0;
            }
            let y_sum: f64 = y.iter().sum();
            let bits = |f: &OmpFit| f.coef.iter().map(|c| c.to_bits()).collect::<Vec<_>>();
            for normalise in [false, true] {
                let want = GramProblem::from_samples(&dense, &y, n, d, normalise);
                let got =
                    CountGram::new(n as f64, &sums, &xy, y_sum, y_sum, normalise, |j, out| {
                        *out = pair_counts(counted.iter().map(|(x, m)| (x, *m)), j, d)
                    });
                for tol in [0.0, 0.5, 3.0] {
                    let (a, b) = (omp(&want, tol), omp(&got, tol));
                    assert_eq!(a.selected, b.selected, "case {case}");
                    assert_eq!(bits(&a), bits(&b), "case {case}");
                    assert_eq!(
                        a.residual_sq.to_bits(),
                        b.residual_sq.to_bits(),
                        "case {case}"
                    );
                    // A pursuit in vectors another problem (of another
                    // size) left behind gives the fresh pursuit's result.
                    let residual = omp_in(&got, tol, &mut work);
                    assert_eq!(residual.to_bits(), b.residual_sq.to_bits(), "case {case}");
                    assert_eq!(work.selected(), b.selected.as_slice(), "case {case}");
                    assert_eq!(work.support(), b.support(), "case {case}");
                    let gamma: Vec<u64> = b.selected.iter().map(|&c| b.coef[c].to_bits()).collect();
                    let kept: Vec<u64> = work.gamma.iter().map(|g| g.to_bits()).collect();
                    assert_eq!(kept, gamma, "case {case}");
                }
            }
        }
    }

    /// The pursuit as it was written before its vectors were kept and
    /// its loops reordered (issue #21, twelfth session), word for word:
    /// what [`omp`] must give bit for bit.
    fn reference_omp(p: &impl Gram, tol: f64) -> OmpFit {
        let d = p.d();
        let xy = p.xy();
        let min_float = f64::EPSILON;
        // The Gram columns of the selected variables, in selection order: all
        // the pursuit reads besides the diagonal (`G` is symmetric, so
        // `G[a][col]` is `columns[a][col]`).
        let mut columns: Vec<Vec<f64>> = Vec::new();
        // position → column; selected columns are swapped to the front, which
        // decides ties between equally correlated columns.
        let mut order: Vec<usize> = (0..d).collect();
        let mut alpha = xy.to_vec();
        let mut active: Vec<usize> = Vec::new();
        // Cholesky factor of the Gram matrix restricted to `active`: row `i`
        // holds its `i + 1` entries.
        let mut l: Vec<Vec<f64>> = Vec::new();
        let mut gamma: Vec<f64> = Vec::new();
        let mut residual_sq = p.y_sq();
        // Where `Iterator::sum` of `f64` starts (its sign of zero decides an
        // all-zero β's bits).
        let sum_start: f64 = std::iter::empty::<f64>().sum();
        let mut beta: Vec<f64> = Vec::with_capacity(d);
        while active.len() < d {
            let mut lam = 0;
            let mut best = f64::NEG_INFINITY;
            for (pos, &col) in order.iter().enumerate() {
                let a = alpha[col].abs();
                if a > best {
                    best = a;
                    lam = pos;
                }
            }
            let k = active.len();
            let col = order[lam];
            // The "inner product too small" stop: on the Gram path the
            // correlation with the residual, on the sample path (few samples)
            // the correlation with `y` (see `GramProblem::gram_path`).
            let inner = if p.gram_path() { alpha[col] } else { xy[col] };
            if lam < k || inner * inner < min_float {
                break;
            }
            if k > 0 {
                // New row of the factor: solve L w = G[active, col].
                let mut w: Vec<f64> = columns.iter().map(|column| column[col]).collect();
                for i in 0..k {
                    let mut s = w[i];
                    for j in 0..i {
                        s -= l[i][j] * w[j];
                    }
                    w[i] = s / l[i][i];
                }
                let v: f64 = w.iter().map(|x| x * x).sum();
                let lkk = p.diagonal(col) - v;
                if lkk <= min_float {
                    // The column depends on the selected ones.
                    break;
                }
                w.push(lkk.sqrt());
                l.push(w);
            } else {
                let v = p.diagonal(col);
                if v <= min_float {
                    break;
                }
                l.push(vec![v.sqrt()]);
            }
            order.swap(k, lam);
            active.push(col);
            columns.push(p.column(col));
            let k = active.len();
            // Least squares on the selected set: (L Lᵀ) γ = Xᵀy restricted.
            gamma = active.iter().map(|&a| xy[a]).collect();
            for i in 0..k {
                let mut s = gamma[i];
                for j in 0..i {
                    s -= l[i][j] * gamma[j];
                }
                gamma[i] = s / l[i][i];
            }
            for i in (0..k).rev() {
                let mut s = gamma[i];
                for j in i + 1..k {
                    s -= l[j][i] * gamma[j];
                }
                gamma[i] = s / l[i][i];
            }
            // β[c] = Σⱼ G[c][active j]·γⱼ, accumulated one selected column at
            // a time over every `c` (a loop that vectorises; per variable it
            // was a strided `sum()` across the columns, a tenth of a
            // 1,000-variable omp-gmm run, issue #21). Each `β[c]` gets the
            // same additions in the same order from the same start as that
            // `sum()`, so the same bits.
            beta.clear();
            beta.resize(d, sum_start);
            for (column, &gm) in columns.iter().zip(&gamma) {
                for (b, &g) in beta.iter_mut().zip(column) {
                    *b += g * gm;
                }
            }
            for ((a, &x), &b) in alpha.iter_mut().zip(xy).zip(&beta) {
                *a = x - b;
            }
            // ‖y − X_S γ‖² = yᵀy − γᵀ X_Sᵀ y at the least-squares solution.
            let explained: f64 = active.iter().zip(&gamma).map(|(&s, gm)| xy[s] * gm).sum();
            residual_sq = p.y_sq() - explained;
            if residual_sq.abs() <= tol {
                break;
            }
        }
        let mut coef = vec![0.0; d];
        for (&c, &gm) in active.iter().zip(&gamma) {
            coef[c] = gm;
        }
        OmpFit {
            selected: active,
            coef,
            residual_sq,
        }
    }

    /// [`omp`] against [`reference_omp`] on random binary problems, with
    /// supports from one to a few dozen columns (tolerance 0: the pursuit
    /// runs until a column depends on the others), both paths, both
    /// normalisations, and a vector set kept across the problems.
    #[test]
    fn pursuit_is_the_reference_pursuit_bit_for_bit() {
        use crate::ir::Bits;
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(17);
        let bits = |f: &OmpFit| f.coef.iter().map(|c| c.to_bits()).collect::<Vec<_>>();
        let mut work = OmpWork::default();
        let mut large = 0;
        for case in 0..300 {
            let d = rng.gen_range(1..70);
            let n = rng.gen_range(2..120);
            let rows: Vec<Bits> = (0..n)
                .map(|_| {
                    let mut x = Bits::zeros(d);
                    for v in 0..d {
                        if rng.gen_bool(0.3) {
                            x.set(v, true);
                        }
                    }
                    x
                })
                .collect();
            let y: Vec<f64> = rows
                .iter()
                .map(|x| f64::from(u8::from(x.get(0) != rng.gen_bool(0.3))))
                .collect();
            let dense: Vec<f64> = rows
                .iter()
                .flat_map(|x| (0..d).map(move |v| if x.get(v) { 1.0 } else { 0.0 }))
                .collect();
            for normalise in [false, true] {
                let p = GramProblem::from_samples(&dense, &y, n, d, normalise);
                for tol in [0.0, 1.0, 3.0] {
                    let (want, got) = (reference_omp(&p, tol), omp(&p, tol));
                    assert_eq!(want.selected, got.selected, "case {case}");
                    assert_eq!(bits(&want), bits(&got), "case {case}");
                    assert_eq!(want.residual_sq.to_bits(), got.residual_sq.to_bits());
                    let residual = omp_in(&p, tol, &mut work);
                    assert_eq!(
                        residual.to_bits(),
                        want.residual_sq.to_bits(),
                        "case {case}"
                    );
                    assert_eq!(work.support(), want.support(), "case {case}");
                    large += usize::from(want.selected.len() > 20);
                }
            }
        }
        assert!(large > 20, "pursuits past 20 columns: {large}");
    }

    /// The two-phase search finds what the one-pass scan through `order`
    /// finds: ties (to the first position), NaN, infinities, signed
    /// zeros, permuted orders, every length around the lane width.
    #[test]
    fn first_largest_is_the_first_strictly_larger_scan() {
        use rand::{Rng, SeedableRng};
        let scan = |order: &[usize], alpha: &[f64]| {
            let (mut lam, mut best) = (0, f64::NEG_INFINITY);
            for (pos, &col) in order.iter().enumerate() {
                let a = alpha[col].abs();
                if a > best {
                    best = a;
                    lam = pos;
                }
            }
            lam
        };
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(13);
        let specials = [
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            f64::NAN,
            f64::INFINITY,
            -f64::INFINITY,
        ];
        for case in 0..3000 {
            let d = case % 40;
            let alpha: Vec<f64> = (0..d)
                .map(|_| {
                    if rng.gen_bool(0.5) {
                        specials[rng.gen_range(0..specials.len())]
                    } else {
                        rng.gen_range(-1.0..1.0)
                    }
                })
                .collect();
            let mut order: Vec<usize> = (0..d).collect();
            for _ in 0..rng.gen_range(0..4) {
                if d > 1 {
                    order.swap(rng.gen_range(0..d), rng.gen_range(0..d));
                }
            }
            assert_eq!(
                first_largest(&order, &alpha),
                scan(&order, &alpha),
                "{alpha:?} {order:?}"
            );
        }
        assert_eq!(first_largest(&[0, 1], &[f64::NAN, f64::NAN]), 0);
    }

    #[test]
    fn duplicate_columns_pick_the_first_and_stop() {
        let rows: [[f64; 2]; 4] = [[1., 1.], [0., 0.], [1., 1.], [0., 0.]];
        let x: Vec<f64> = rows.iter().flatten().copied().collect();
        let y = [1., 0., 1., 0.];
        let fit = omp(&GramProblem::from_samples(&x, &y, 4, 2, true), 0.0);
        assert_eq!(fit.support(), vec![0]);
    }
}
