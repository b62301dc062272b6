//! Portable transcendental functions: `exp` and `ln`.
//!
//! What it is for: the same bits on every machine. `f64::exp` and
//! `f64::ln` call the platform's C library, whose last bits differ between
//! glibc, musl, macOS and Windows; one bit can flip a mixture's
//! responsibility, a likelihood comparison or a Poisson draw, and then a
//! seeded run prints something else. These are the `libm` crate's (a port
//! of musl's), computed by the same Rust code everywhere.
//!
//! What it must never do: call the platform's maths library. Elsewhere in
//! the crate only `+ − × ÷`, `sqrt` and `powi` are used on floats (IEEE 754
//! rounds the first five exactly; `powi` is repeated multiplication); a
//! test in `tests/it/cli_io.rs` forbids `.exp()`, `.ln()` and their kin in
//! `src/`.

/// e^x, the same bits on every machine.
#[inline]
pub fn exp(x: f64) -> f64 {
    libm::exp(x)
}

/// The natural logarithm of x, the same bits on every machine.
#[inline]
pub fn ln(x: f64) -> f64 {
    libm::log(x)
}

#[cfg(test)]
mod tests {
    #[test]
    fn agrees_with_the_platform_to_the_last_few_bits() {
        for &x in &[1e-300, 1e-9, 0.002, 0.5, 1.0, 2.0, 8.0, 700.0] {
            let (a, b) = (super::ln(x), x.ln());
            assert!(
                (a - b).abs() <= 4.0 * f64::EPSILON * b.abs().max(1.0),
                "ln {x}"
            );
        }
        for &x in &[-745.0, -30.0, -1.0, -1e-12, 0.0, 0.3, 1.0, 700.0] {
            let (a, b) = (super::exp(x), x.exp());
            assert!((a - b).abs() <= 4.0 * f64::EPSILON * b, "exp {x}");
        }
        assert_eq!(super::exp(0.0), 1.0);
        assert_eq!(super::ln(1.0), 0.0);
    }
}
