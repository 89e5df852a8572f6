//! FFT plans, kept per thread: a plan (its twiddle factors) is made once per length and
//! thread, not once per spectrum, which matters when a sweep analyses thousands of records.

use std::cell::RefCell;
use std::sync::Arc;

use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use rustfft::{Fft, FftPlanner};

thread_local! {
    static REAL: RefCell<RealFftPlanner<f64>> = RefCell::new(RealFftPlanner::new());
    static COMPLEX: RefCell<FftPlanner<f64>> = RefCell::new(FftPlanner::new());
}

/// The forward real FFT of length `n`.
pub fn real_forward(n: usize) -> Arc<dyn RealToComplex<f64>> {
    REAL.with(|p| p.borrow_mut().plan_fft_forward(n))
}

/// The inverse real FFT of length `n`.
pub fn real_inverse(n: usize) -> Arc<dyn ComplexToReal<f64>> {
    REAL.with(|p| p.borrow_mut().plan_fft_inverse(n))
}

/// The forward complex FFT of length `n`.
pub fn complex_forward(n: usize) -> Arc<dyn Fft<f64>> {
    COMPLEX.with(|p| p.borrow_mut().plan_fft_forward(n))
}

/// The inverse complex FFT of length `n`.
pub fn complex_inverse(n: usize) -> Arc<dyn Fft<f64>> {
    COMPLEX.with(|p| p.borrow_mut().plan_fft_inverse(n))
}

/// The FFT length for `n` samples: the smallest 2^k, 3·2^k or 5·2^k at or above `n` (at
/// least 2). At most a third above `n` (a power of two can be twice it), and few distinct
/// lengths, so that the per-thread plans above are made once and reused, not one per record.
pub fn fft_length(n: usize) -> usize {
    let n = n.max(2);
    [1usize, 3, 5]
        .iter()
        .map(|&f| {
            let mut m = f;
            while m < n {
                m *= 2;
            }
            m
        })
        .min()
        .unwrap_or(n)
}

#[cfg(test)]
mod tests {
    use super::fft_length;

    #[test]
    fn fft_lengths_are_the_least_of_their_family_at_or_above() {
        let family = |m: usize| {
            let mut r = m;
            while r.is_multiple_of(2) {
                r /= 2;
            }
            r == 1 || r == 3 || r == 5
        };
        for n in 0..5000 {
            let m = fft_length(n);
            assert!(m >= n.max(2) && family(m), "{n} -> {m}");
            assert!((n.max(2)..m).all(|k| !family(k)), "{n} -> {m}");
            assert!(n < 4 || 3 * m <= 4 * n + 3, "{n} -> {m}");
        }
        assert_eq!(fft_length(76_801), 81_920);
        assert_eq!(fft_length(153_600), 163_840);
    }
}
