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
