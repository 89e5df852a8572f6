//! The structure + TMD two-degree-of-freedom model in modal form, and its blind inversion.
//!
//! One structural mode (modal mass M, frequency ω_s, damping ratio ξ_s) carries a TMD of
//! modal mass ratio μ = m φ²/M, frequency ω_t and damping ratio ξ_t referred to its own
//! frequency (c = 2 ξ_t m ω_t). The characteristic polynomial of the pair is
//!
//! s⁴ + c₃ s³ + c₂ s² + c₁ s + c₀ with
//! c₃ = 2ξ_sω_s + 2(1+μ)ξ_tω_t, c₂ = ω_s² + (1+μ)ω_t² + 4ξ_sξ_tω_sω_t,
//! c₁ = 2ξ_sω_sω_t² + 2ξ_tω_tω_s², c₀ = ω_s²ω_t²,
//!
//! and the same polynomial is the product of the two identified modes' factors
//! (s² + 2ξ₋ω₋s + ω₋²)(s² + 2ξ₊ω₊s + ω₊²). Four coefficients, five unknowns: with the
//! structural damping ξ_s given, ω_s, ω_t, μ and ξ_t follow. With ξ_s = 0 the inversion is
//! closed (DESIGN.md §3): ω_s² = c₂ − c₀c₃/c₁, ω_t² = c₀/ω_s², 1+μ = ω_s²c₃/c₁,
//! ξ_t = c₁/(2ω_tω_s²). Ignoring a structural damping ξ_s > 0 charges the structure's own
//! dissipation to the TMD: ξ_t and μ come out too high, the more so the lighter the TMD
//! (optimal TMDs on a structure damped at 1 %: at μ = 0.24, the paper's Den Hartog retune,
//! ξ_t +2.8 % and μ +5.2 % of their values; at μ = 0.01, ξ_t +16 % and μ +25 %; the tests
//! hold these numbers). So [`invert_pair`] takes ξ_s and solves the damped equations.

use nalgebra::Matrix4;
use serde::Serialize;
use spanlab_model::DesignMethod;
use std::f64::consts::PI;

/// Two identified modes: frequencies (undamped natural, |λ|/2π) in Hz and damping ratios.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PairPoles {
    /// The lower mode's frequency, Hz.
    pub f_low_hz: f64,
    /// Its damping ratio.
    pub xi_low: f64,
    /// The upper mode's frequency, Hz.
    pub f_high_hz: f64,
    /// Its damping ratio.
    pub xi_high: f64,
}

/// The structure's mode with its TMD.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TwoDof {
    /// The bare structure's frequency f_s, Hz.
    pub f_structure_hz: f64,
    /// The structure's damping ratio ξ_s.
    pub structure_damping_ratio: f64,
    /// The TMD's frequency f_t, Hz.
    pub f_tmd_hz: f64,
    /// The TMD's damping ratio ξ_t (referred to f_t).
    pub tmd_damping_ratio: f64,
    /// The modal mass ratio μ = m φ² / M.
    pub mass_ratio: f64,
}

/// Den Hartog's optimum for a modal mass ratio μ, with ξ referred to the TMD's own
/// frequency: (f_opt / f_s, ξ_opt) = (1/(1+μ), √(3μ/(8(1+μ)))), the design rule
/// spanlab-model owns ([`DesignMethod::DenHartogPaper`]).
pub fn den_hartog(mass_ratio: f64) -> (f64, f64) {
    DesignMethod::DenHartogPaper.ratios(mass_ratio, 0.0)
}

impl TwoDof {
    /// f_t / f_opt with f_opt = f_s / (1 + μ).
    pub fn tuning_ratio(&self) -> f64 {
        self.f_tmd_hz * (1.0 + self.mass_ratio) / self.f_structure_hz
    }

    /// ξ_t / ξ_opt (Den Hartog).
    pub fn damping_over_optimal(&self) -> f64 {
        self.tmd_damping_ratio / den_hartog(self.mass_ratio).1
    }

    /// The quartic's coefficients (c₃, c₂, c₁, c₀) in rad/s units.
    pub fn coefficients(&self) -> [f64; 4] {
        let (ws, wt) = (2.0 * PI * self.f_structure_hz, 2.0 * PI * self.f_tmd_hz);
        let (xs, xt, mu) = (
            self.structure_damping_ratio,
            self.tmd_damping_ratio,
            self.mass_ratio,
        );
        [
            2.0 * xs * ws + 2.0 * (1.0 + mu) * xt * wt,
            ws * ws + (1.0 + mu) * wt * wt + 4.0 * xs * xt * ws * wt,
            2.0 * xs * ws * wt * wt + 2.0 * xt * wt * ws * ws,
            ws * ws * wt * wt,
        ]
    }

    /// The pair's two modes (from the quartic's roots); None when a root is real (an
    /// overdamped mode has no frequency to identify).
    pub fn poles(&self) -> Option<PairPoles> {
        let [c3, c2, c1, c0] = self.coefficients();
        let companion = Matrix4::new(
            -c3, -c2, -c1, -c0, //
            1.0, 0.0, 0.0, 0.0, //
            0.0, 1.0, 0.0, 0.0, //
            0.0, 0.0, 1.0, 0.0,
        );
        let mut modes: Vec<(f64, f64)> = companion
            .complex_eigenvalues()
            .iter()
            .filter(|l| l.im > 1e-9 * l.norm())
            .map(|l| (l.norm() / (2.0 * PI), -l.re / l.norm()))
            .collect();
        if modes.len() != 2 {
            return None;
        }
        modes.sort_by(|a, b| a.0.total_cmp(&b.0));
        Some(PairPoles {
            f_low_hz: modes[0].0,
            xi_low: modes[0].1,
            f_high_hz: modes[1].0,
            xi_high: modes[1].1,
        })
    }
}

impl PairPoles {
    /// The quartic (c₃, c₂, c₁, c₀) of the two modes' factors, in rad/s units.
    pub fn coefficients(&self) -> [f64; 4] {
        let (w1, w2) = (2.0 * PI * self.f_low_hz, 2.0 * PI * self.f_high_hz);
        let (b1, b2) = (2.0 * self.xi_low * w1, 2.0 * self.xi_high * w2);
        [
            b1 + b2,
            w1 * w1 + w2 * w2 + b1 * b2,
            b1 * w2 * w2 + b2 * w1 * w1,
            w1 * w1 * w2 * w2,
        ]
    }
}

/// The structure and TMD whose pair is `p`, for a structural damping ratio `xi_s`; None
/// when no physical system (ω_s between the two modes, μ > 0, ξ_t > 0) has these poles.
pub fn invert_pair(p: &PairPoles, xi_s: f64) -> Option<TwoDof> {
    let [c3, c2, c1, c0] = p.coefficients();
    if !(c1 > 0.0 && c3 > 0.0 && xi_s >= 0.0) {
        return None;
    }
    // For a trial ω_s the other coefficients give ω_t, ξ_t and μ; the remaining one (c₂)
    // is the residual whose root is sought.
    let unknowns = |ws: f64| -> Option<(f64, f64, f64, f64)> {
        let wt = c0.sqrt() / ws;
        let xt = (c1 - 2.0 * xi_s * ws * wt * wt) / (2.0 * wt * ws * ws);
        if xt <= 0.0 {
            return None;
        }
        let one_mu = (c3 - 2.0 * xi_s * ws) / (2.0 * xt * wt);
        let r = ws * ws + one_mu * wt * wt + 4.0 * xi_s * xt * ws * wt - c2;
        Some((wt, xt, one_mu, r))
    };
    let (w1, w2) = (2.0 * PI * p.f_low_hz, 2.0 * PI * p.f_high_hz);
    // The undamped closed form, the start and the answer when ξ_s = 0.
    let ws0_sq = c2 - c0 * c3 / c1;
    let ws0 = (ws0_sq > 0.0).then(|| ws0_sq.sqrt());
    let ws = if xi_s == 0.0 {
        ws0?
    } else {
        // Roots of the residual over (ω₋, ω₊), by a scan and bisection; the one nearest the
        // undamped solution.
        let n = 400;
        let grid: Vec<f64> = (0..=n)
            .map(|k| w1 + (w2 - w1) * k as f64 / n as f64)
            .collect();
        let mut roots = Vec::new();
        for w in grid.windows(2) {
            let (Some(a), Some(b)) = (unknowns(w[0]), unknowns(w[1])) else {
                continue;
            };
            if a.3 == 0.0 || a.3.signum() != b.3.signum() {
                let (mut lo, mut hi, mut rlo) = (w[0], w[1], a.3);
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    let Some(m) = unknowns(mid) else { break };
                    if m.3.signum() == rlo.signum() {
                        lo = mid;
                        rlo = m.3;
                    } else {
                        hi = mid;
                    }
                }
                roots.push(0.5 * (lo + hi));
            }
        }
        let target = ws0.unwrap_or(0.5 * (w1 + w2));
        roots
            .into_iter()
            .min_by(|a, b| (a - target).abs().total_cmp(&(b - target).abs()))?
    };
    let (wt, xt, one_mu, _) = unknowns(ws)?;
    let mu = one_mu - 1.0;
    (mu > 0.0 && xt > 0.0 && wt.is_finite()).then_some(TwoDof {
        f_structure_hz: ws / (2.0 * PI),
        structure_damping_ratio: xi_s,
        f_tmd_hz: wt / (2.0 * PI),
        tmd_damping_ratio: xt,
        mass_ratio: mu,
    })
}

/// A single mode's acceleration response squared under white force,
/// r⁴/((1 − r²)² + (2ξr)²), at r = f/f_n (1/(2ξ)² at resonance): a lone mode's spectrum
/// shape, and a natural mode's skirt.
pub(crate) fn single_mode_shape(r: f64, xi: f64) -> f64 {
    r.powi(4) / ((1.0 - r * r).powi(2) + (2.0 * xi * r).powi(2))
}

/// The structure's accelerance |A(f)| (acceleration over force, per unit modal mass) of
/// the two-DOF system at `f_hz`: the spectrum shape a pair shows at the structure's
/// stations, with its anti-resonance at f_t.
pub fn structure_accelerance(sys: &TwoDof, f_hz: f64) -> f64 {
    structure_accelerance_complex(sys, f_hz).norm()
}

/// The structure's complex accelerance under a force on it, ẍ_s/F·M (dimensionless: 1 far
/// above the pair), at `f_hz`.
#[inline]
pub fn structure_accelerance_complex(sys: &TwoDof, f_hz: f64) -> nalgebra::Complex<f64> {
    use nalgebra::Complex;
    let w = 2.0 * PI * f_hz;
    let s = Complex::new(0.0, w);
    let (ws, wt) = (2.0 * PI * sys.f_structure_hz, 2.0 * PI * sys.f_tmd_hz);
    let (xs, xt, mu) = (
        sys.structure_damping_ratio,
        sys.tmd_damping_ratio,
        sys.mass_ratio,
    );
    let tmd = s * s + s * (2.0 * xt * wt) + wt * wt;
    let coupling = s * (2.0 * xt * wt) + wt * wt;
    let den = (s * s + s * (2.0 * xs * ws) + ws * ws) * tmd + coupling * s * s * mu;
    s * s * tmd / den
}

/// The acceleration PSD the pair `sys` predicts at the structure under a white force,
/// c·|A(f)|² on `freqs_hz` ([`structure_accelerance`]), its level c the geometric mean of
/// `psd / |A|²` over the lines in `bands_hz` (around the pair's peaks, where the structure's
/// response stands above the noise and the other forces), so that the curve sits on the
/// measured PSD `psd` (same lines as `freqs_hz`). None when no positive line lies in them.
pub fn fitted_spectrum(
    sys: &TwoDof,
    freqs_hz: &[f64],
    psd: &[f64],
    bands_hz: &[(f64, f64)],
) -> Option<Vec<f64>> {
    let shape: Vec<f64> = freqs_hz
        .iter()
        .map(|&f| structure_accelerance(sys, f).powi(2))
        .collect();
    let logs: Vec<f64> = freqs_hz
        .iter()
        .zip(psd)
        .zip(&shape)
        .filter(|((f, p), a)| {
            bands_hz.iter().any(|b| (b.0..=b.1).contains(*f)) && **p > 0.0 && **a > 0.0
        })
        .map(|((_, p), a)| (p / a).ln())
        .collect();
    if logs.is_empty() {
        return None;
    }
    let level = (logs.iter().sum::<f64>() / logs.len() as f64).exp();
    Some(shape.into_iter().map(|a| level * a).collect())
}
