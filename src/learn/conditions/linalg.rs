//! Small dense linear algebra for the condition learners: Cholesky
//! factorisation and triangular solves over row-major `f64` slices.
//!
//! What it is for: the least-squares steps of orthogonal matching pursuit
//! and the Gaussian densities of the mixture model, where matrices are at
//! most a few dozen rows (the support of one skill's condition).
//!
//! What it must never do: allocate inside the solves, panic on a matrix that
//! is not positive definite (it reports `None` instead), or pull in a
//! general linear-algebra crate for work this size.

/// Lower Cholesky factor `L` (row-major `n × n`, upper part zero) of a
/// symmetric positive-definite `a`, or `None` when a pivot is not positive.
pub fn cholesky(a: &[f64], n: usize) -> Option<Vec<f64>> {
    let mut l = vec![0.0; n * n];
    cholesky_into(a, n, &mut l)?;
    Some(l)
}

/// [`cholesky`] into `l` (`n × n`, its upper part zero, as a factor this
/// wrote leaves it): the same operations, without allocating. Every entry
/// it reads was written earlier in the same call. `None` when a pivot is
/// not positive (`l` is then partly overwritten).
pub fn cholesky_into(a: &[f64], n: usize, l: &mut [f64]) -> Option<()> {
    for i in 0..n {
        for j in 0..=i {
            let mut sum = a[i * n + j];
            for k in 0..j {
                sum -= l[i * n + k] * l[j * n + k];
            }
            if i == j {
                if sum.is_nan() || sum <= 0.0 || sum.is_infinite() {
                    return None;
                }
                l[i * n + i] = sum.sqrt();
            } else {
                l[i * n + j] = sum / l[j * n + j];
            }
        }
    }
    Some(())
}

/// Solve `L y = b` in place (`L` lower triangular, row-major, `n × n`).
pub fn forward_substitute(l: &[f64], n: usize, b: &mut [f64]) {
    for i in 0..n {
        let mut sum = b[i];
        for k in 0..i {
            sum -= l[i * n + k] * b[k];
        }
        b[i] = sum / l[i * n + i];
    }
}

/// Solve `Lᵀ x = y` in place.
pub fn backward_substitute_transposed(l: &[f64], n: usize, b: &mut [f64]) {
    for i in (0..n).rev() {
        let mut sum = b[i];
        for k in i + 1..n {
            sum -= l[k * n + i] * b[k];
        }
        b[i] = sum / l[i * n + i];
    }
}

/// Solve `(L Lᵀ) x = b` in place, given the Cholesky factor `L`.
pub fn cholesky_solve(l: &[f64], n: usize, b: &mut [f64]) {
    forward_substitute(l, n, b);
    backward_substitute_transposed(l, n, b);
}

/// `log det(L Lᵀ)` from the Cholesky factor.
pub fn log_det_from_cholesky(l: &[f64], n: usize) -> f64 {
    (0..n).map(|i| 2.0 * crate::math::ln(l[i * n + i])).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_a_known_system() {
        // A = [[4, 2], [2, 3]], b = A · [1, -1] = [2, -1].
        let a = [4.0, 2.0, 2.0, 3.0];
        let l = cholesky(&a, 2).expect("positive definite");
        let mut b = [2.0, -1.0];
        cholesky_solve(&l, 2, &mut b);
        assert!((b[0] - 1.0).abs() < 1e-12 && (b[1] + 1.0).abs() < 1e-12);
        assert!((log_det_from_cholesky(&l, 2) - crate::math::ln(8.0)).abs() < 1e-12);
    }

    #[test]
    fn cholesky_rejects_indefinite() {
        assert!(cholesky(&[1.0, 2.0, 2.0, 1.0], 2).is_none());
        assert!(cholesky(&[0.0], 1).is_none());
    }
}
