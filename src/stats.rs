//! Mean and sample standard deviation, the one way every report (`run
//! --runs N`, `bench`) summarises a series.
//!
//! What it must never do: reorder the series (sums are taken in order, so
//! the same runs give the same digits).

use serde::Serialize;

/// Mean and sample standard deviation (n − 1; 0 for a single value).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stat {
    pub mean: f64,
    pub sd: f64,
}

impl Stat {
    /// `None` for an empty series.
    pub fn of(xs: &[f64]) -> Option<Stat> {
        if xs.is_empty() {
            return None;
        }
        let n = xs.len() as f64;
        let mean = xs.iter().fold(0.0, |a, x| a + x) / n;
        let sd = if xs.len() > 1 {
            (xs.iter().fold(0.0, |a, x| a + (x - mean) * (x - mean)) / (n - 1.0)).sqrt()
        } else {
            0.0
        };
        Some(Stat { mean, sd })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stat_is_mean_and_sample_sd() {
        let s = Stat::of(&[1.0, 2.0, 3.0]).unwrap();
        assert!((s.mean - 2.0).abs() < 1e-12 && (s.sd - 1.0).abs() < 1e-12);
        assert_eq!(Stat::of(&[5.0]), Some(Stat { mean: 5.0, sd: 0.0 }));
        assert_eq!(Stat::of(&[]), None);
    }
}
