//! Model updating of the configured TMD on a record of the model's own crossing
//! (`analyze --trace`): which TMD frequency, damping and mass make the simulated
//! crossing's station accelerations match the record's?
//!
//! The blind decision reads modes, and under a heavy moving mass a heavily damped TMD's
//! pair is no mode at all (the paper's Den Hartog retune, ξ_t 0.27: SSI finds nothing near
//! it on three of its four crossings). A lab span whose beam, crossing and TMD position
//! are known can instead be updated: the configured scenario is simulated with the
//! first TMD at its position and a trial (f_t, ξ_t, m_t), and the trial whose station
//! accelerations fit the record's best is the estimate. The alternative is the same
//! crossing without the TMDs.
//!
//! The fit compares the records sample by sample, on the model's clock (t = 0 when the
//! mass enters; the record's start is searched, below): with the residuals Gaussian and
//! white, of one unknown variance profiled out, −ln L = (N/2) ln(RSS/N) over the N samples
//! of all channels. (A fit of Welch spectra was tried first on the paper's four Den Hartog
//! crossings: its optimum moved by up to a factor of two in f_t with the Welch segment's
//! length, a crossing's 10–20 s giving too few and too scattered lines.) The search is a
//! grid over ln(f_t / f_s) and ln ξ_t at the configured mass, then Nelder–Mead from its
//! best point in (ln f_t, ln ξ_t, ln m_t); the 90 % intervals are the Laplace approximation
//! about the optimum (the inverse Hessian of −ln L in those three, by central differences),
//! the profiled variance carrying the model's own misfit on a measured record into them.
//! The decision's log-likelihood ratio is the bare model's −ln L less the TMD's, less the
//! Schwarz penalty of the TMD's three parameters (1.5 ln N). The record's start on the model's clock is searched too, by whole samples
//! within `max_shift_s`, for every trial and for the bare model. Not searched: the
//! crossing's speed and mass, and the beam's own frequency and damping (all as configured).

use argmin::core::{CostFunction, Error};
use spanlab_model::{
    ModelError, ResponseFields, Scenario, SolverOptions, System, frozen_modes, simulate,
};
use spanlab_signal::sensor::decimate;

use crate::blind::{DetectionCriteria, Estimate, Evidence, TmdDecision, verdict_of};
use crate::merged_pair::minimise;
use crate::two_dof::{TwoDof, den_hartog};

/// What the update searches.
#[derive(Debug, Clone, PartialEq)]
pub struct UpdatingSettings {
    /// f_t / f_s searched (f_s the bare model's fundamental).
    pub tuning_range: (f64, f64),
    /// ξ_t searched.
    pub damping_range: (f64, f64),
    /// The TMD's mass searched, as multiples of the configured one.
    pub mass_range: (f64, f64),
    /// Grid points along ln f_t and along ln ξ_t (at the configured mass; Nelder–Mead then
    /// frees the mass too).
    pub grid: (usize, usize),
    /// The largest shift searched between the record's start and the mass's entry, s
    /// (either way: a record that starts late, or one with a lead-in).
    pub max_shift_s: f64,
}

impl Default for UpdatingSettings {
    fn default() -> Self {
        Self {
            tuning_range: (0.5, 1.5),
            damping_range: (0.002, 0.5),
            mass_range: (0.25, 4.0),
            grid: (41, 13),
            max_shift_s: 2.0,
        }
    }
}

/// Why an update could not run.
#[derive(Debug, thiserror::Error)]
pub enum UpdatingError {
    /// The configured scenario does not simulate.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The record does not match the configured crossing.
    #[error("{0}")]
    Mismatch(String),
}

/// The updated TMD: estimates, the fit's log-likelihood ratio over the bare model, and
/// what it compared.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TmdUpdate {
    /// The bare model's fundamental, Hz.
    pub f_structure_hz: f64,
    /// The bare model's first-mode damping ratio.
    pub structure_damping_ratio: f64,
    /// The TMD's mass, kg, with its 90 % interval.
    pub tmd_mass_kg: Estimate,
    /// Its modal mass ratio on the first mode, m_t φ₁(x_t)² (φ mass-normalised), with its
    /// 90 % interval.
    pub mass_ratio: Estimate,
    /// The configured TMD's mass, kg.
    pub configured_mass_kg: f64,
    /// f_t, Hz, with its 90 % interval.
    pub f_tmd_hz: Estimate,
    /// ξ_t (referred to f_t), with its 90 % interval.
    pub tmd_damping_ratio: Estimate,
    /// Bare −ln L less the TMD's, less 1.5 ln N (Schwarz, three parameters; N samples).
    pub log_likelihood_ratio: f64,
    /// The record's start on the model's clock, s (positive: it started after the mass
    /// entered).
    pub shift_s: f64,
    /// Samples compared (all channels).
    pub samples: usize,
    /// Channels compared.
    pub channels: usize,
}

/// The record and the model's frame to compare it in.
struct Problem<'a> {
    scenario: &'a Scenario,
    /// Indices of the record's channels among the simulated stations.
    stations: Vec<usize>,
    /// Each channel's samples (all of one length).
    measured: Vec<&'a [f64]>,
    decimation: usize,
    /// The largest lag searched, samples.
    max_lag: isize,
    f_structure_hz: f64,
    /// The search's bounds in (ln f_t, ln ξ_t, ln m_t).
    bounds: [(f64, f64); 3],
}

impl Problem<'_> {
    /// −ln L of the scenario with its first TMD at (f_t, ξ_t, m_t), or of the bare one (None),
    /// at its best lag in `lags` (record sample k against model sample k + lag; the model is
    /// zero outside its record), and that lag.
    fn fit(
        &self,
        tmd: Option<[f64; 3]>,
        (lag_lo, lag_hi): (isize, isize),
    ) -> Result<(f64, isize), UpdatingError> {
        let mut s = self.scenario.clone();
        match tmd {
            Some([f_hz, xi, m_kg]) => {
                let t = &mut s.tmds[0];
                t.frequency_hz = Some(f_hz);
                t.stiffness_n_per_m = None;
                t.damping_ratio = xi;
                t.mass_kg = m_kg;
                s.tmds.truncate(1);
            }
            None => s.tmds.clear(),
        }
        let r = simulate(
            &s,
            &SolverOptions {
                fields: ResponseFields::Channels,
                ..SolverOptions::default()
            },
        )?;
        let models: Vec<Vec<f64>> = self
            .stations
            .iter()
            .map(|&i| {
                let full = &r.stations[i].acceleration_m_per_s2;
                if self.decimation > 1 {
                    decimate(full, self.decimation)
                } else {
                    full.clone()
                }
            })
            .collect();
        let n: usize = self.measured.iter().map(|a| a.len()).sum();
        let mut best = (f64::INFINITY, 0);
        for lag in lag_lo..=lag_hi {
            let mut rss = 0.0;
            for (m, a) in models.iter().zip(&self.measured) {
                for (k, &x) in a.iter().enumerate() {
                    let j = k as isize + lag;
                    let v = if j >= 0 {
                        m.get(j as usize).copied().unwrap_or(0.0)
                    } else {
                        0.0
                    };
                    rss += (x - v) * (x - v);
                }
            }
            if rss < best.0 {
                best = (rss, lag);
            }
        }
        let n = n as f64;
        Ok((0.5 * n * (best.0 / n).max(f64::MIN_POSITIVE).ln(), best.1))
    }

    /// −ln L at the best lag within `max_lag` samples.
    fn nll(&self, tmd: Option<[f64; 3]>) -> Result<f64, UpdatingError> {
        Ok(self.fit(tmd, (-self.max_lag, self.max_lag))?.0)
    }

    /// (f_t, ξ_t, m_t) of a point in (ln f_t, ln ξ_t, ln m_t), held in the bounds.
    fn clamp(&self, u: &[f64]) -> [f64; 3] {
        std::array::from_fn(|k| u[k].clamp(self.bounds[k].0, self.bounds[k].1).exp())
    }
}

impl CostFunction for &Problem<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, u: &Self::Param) -> Result<f64, Error> {
        // Outside the searched box: the box's edge, made worse by the distance.
        let out: f64 = self
            .bounds
            .iter()
            .zip(u)
            .map(|(&(lo, hi), &v)| (lo - v).max(0.0) + (v - hi).max(0.0))
            .sum();
        let nll = self.nll(Some(self.clamp(u)))?;
        Ok(nll + 1e3 * out)
    }
}

/// Updates the first TMD of `scenario` (its frequency, damping and mass; its position
/// kept) on the record's
/// structure `channels` (name, acceleration in m/s², sampled at `fs_hz`, starting within
/// `settings.max_shift_s` of the mass's entry). Every channel must name a station of the
/// scenario (one named as a configured TMD is left out), the record must last as long as
/// the configured crossing (within 10 % and the shift searched), and `fs_hz` must
/// divide the model's output rate 1/`time.dt_s`.
pub fn update_tmd(
    scenario: &Scenario,
    channels: &[(&str, &[f64])],
    fs_hz: f64,
    settings: &UpdatingSettings,
) -> Result<TmdUpdate, UpdatingError> {
    if scenario.tmds.is_empty() {
        return Err(UpdatingError::Mismatch(
            "the configuration has no [[tmds]] entry: model updating fits the frequency, \
             damping and mass of the first TMD at its configured position; add one"
                .into(),
        ));
    }
    if !scenario.crossing() {
        return Err(UpdatingError::Mismatch(
            "moving_mass.mass_kg = 0: model updating compares a record with the configured \
             crossing; configure the crossing's mass and speed"
                .into(),
        ));
    }
    let names: Vec<String> = scenario
        .output_stations()
        .into_iter()
        .map(|(n, _, _)| n)
        .collect();
    // The model's own reading of the configuration: the TMDs' channel names and mode
    // shapes at their places.
    let system = System::new(scenario)?;
    // A channel named as a configured TMD is that TMD's mass, not the structure: left out.
    let channels: Vec<(&str, &[f64])> = channels
        .iter()
        .filter(|(c, _)| !system.tmds.iter().any(|t| t.name == *c))
        .copied()
        .collect();
    if channels.is_empty() {
        return Err(UpdatingError::Mismatch(
            "the record has no structure channel to compare (only TMD channels): give the \
             stations' channels"
                .into(),
        ));
    }
    let stations = channels
        .iter()
        .map(|(c, _)| {
            names.iter().position(|n| n == c).ok_or_else(|| {
                UpdatingError::Mismatch(format!(
                    "record channel `{c}` is not a configured station ({}): name the \
                     [[stations]] as the record's channels",
                    names.join(", ")
                ))
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let fs_model_hz = 1.0 / scenario.time.dt_s;
    let decimation = (fs_model_hz / fs_hz).round() as usize;
    if decimation == 0 || (decimation as f64 * fs_hz / fs_model_hz - 1.0).abs() > 1e-6 {
        return Err(UpdatingError::Mismatch(format!(
            "the record's {fs_hz} Hz does not divide the model's output rate {fs_model_hz} Hz \
             (time.dt_s): set time.dt_s to a divisor of 1/{fs_hz} s"
        )));
    }
    let samples = channels.iter().map(|(_, a)| a.len()).min().unwrap_or(0);
    let record_s = samples as f64 / fs_hz;
    let model_s = scenario.duration_s();
    if (record_s - model_s).abs() > 0.1 * model_s + settings.max_shift_s {
        return Err(UpdatingError::Mismatch(format!(
            "the record lasts {record_s:.1} s, the configured crossing {model_s:.1} s \
             (L / moving_mass.speed_m_per_s + time.free_vibration_s): set \
             moving_mass.speed_m_per_s and time.free_vibration_s to the record's (e.g. \
             --set moving_mass.speed_m_per_s=0.5)"
        )));
    }
    let bare = frozen_modes(scenario, None, false)?;
    let f_s = bare.frequencies_hz[0];
    let xi_s = bare.damping_ratios.first().copied().unwrap_or(0.0);
    let m0 = scenario.tmds[0].mass_kg;
    let p = Problem {
        scenario,
        stations,
        measured: channels.iter().map(|(_, a)| &a[..samples]).collect(),
        decimation,
        max_lag: (settings.max_shift_s.max(0.0) * fs_hz).round() as isize,
        f_structure_hz: f_s,
        bounds: [
            (
                (settings.tuning_range.0 * f_s).ln(),
                (settings.tuning_range.1 * f_s).ln(),
            ),
            (settings.damping_range.0.ln(), settings.damping_range.1.ln()),
            (
                (settings.mass_range.0 * m0).ln(),
                (settings.mass_range.1 * m0).ln(),
            ),
        ],
    };
    let compared = samples * p.stations.len();
    let nll_bare = p.nll(None)?;
    // The grid, then Nelder–Mead from its best point.
    let (nf, nx) = (settings.grid.0.max(2), settings.grid.1.max(2));
    let [(a0, a1), (b0, b1), _] = p.bounds;
    let mut best = (f64::INFINITY, vec![a0, b0, m0.ln()]);
    for i in 0..nf {
        for j in 0..nx {
            let u = vec![
                a0 + (a1 - a0) * i as f64 / (nf - 1) as f64,
                b0 + (b1 - b0) * j as f64 / (nx - 1) as f64,
                m0.ln(),
            ];
            let c = p.nll(Some(p.clamp(&u)))?;
            if c < best.0 {
                best = (c, u);
            }
        }
    }
    let step = 0.5 * ((a1 - a0) / (nf - 1) as f64).min((b1 - b0) / (nx - 1) as f64);
    let (u, _) = minimise(&p, &best.1, step, 150)
        .filter(|(_, c)| *c <= best.0)
        .unwrap_or((best.1.clone(), best.0));
    // The optimum held in the box, and its −ln L without the box's penalty.
    let x = p.clamp(&u);
    let (nll_tmd, lag) = p.fit(Some(x), (-p.max_lag, p.max_lag))?;
    let sigma = laplace_sigmas(&p, &x.map(f64::ln), lag, nll_tmd)?;
    let z90 = 1.6449;
    let interval = |v: f64, s: f64| Estimate {
        value: v,
        lo: v * (-z90 * s).exp(),
        hi: v * (z90 * s).exp(),
    };
    let phi = system.tmds[0].phi[0];
    let mass = interval(x[2], sigma[2]);
    Ok(TmdUpdate {
        f_structure_hz: p.f_structure_hz,
        structure_damping_ratio: xi_s,
        tmd_mass_kg: mass,
        mass_ratio: Estimate {
            value: mass.value * phi * phi,
            lo: mass.lo * phi * phi,
            hi: mass.hi * phi * phi,
        },
        configured_mass_kg: m0,
        f_tmd_hz: interval(x[0], sigma[0]),
        tmd_damping_ratio: interval(x[1], sigma[1]),
        log_likelihood_ratio: nll_bare - nll_tmd - 1.5 * (compared as f64).ln(),
        shift_s: lag as f64 / fs_hz,
        samples: compared,
        channels: p.stations.len(),
    })
}

/// Standard deviations of (ln f_t, ln ξ_t, ln m_t) from the inverse Hessian of −ln L at
/// `u` (at the optimum's `lag`), by central differences of 0.01 in each; when the Hessian
/// is not positive definite, or along a direction it leaves wider, the searched box's
/// half-width.
fn laplace_sigmas(
    p: &Problem<'_>,
    u: &[f64; 3],
    lag: isize,
    c0: f64,
) -> Result<[f64; 3], UpdatingError> {
    let h = 0.01;
    let nll = |d: [f64; 3]| {
        let v: [f64; 3] = std::array::from_fn(|k| u[k] + d[k]);
        p.fit(Some(p.clamp(&v)), (lag, lag)).map(|(c, _)| c)
    };
    let step = |i: usize, a: f64, j: usize, b: f64| {
        let mut d = [0.0; 3];
        d[i] += a;
        d[j] += b;
        d
    };
    let mut hess = nalgebra::Matrix3::<f64>::zeros();
    for i in 0..3 {
        hess[(i, i)] = (nll(step(i, h, i, 0.0))? - 2.0 * c0 + nll(step(i, -h, i, 0.0))?) / (h * h);
        for j in 0..i {
            let v = (nll(step(i, h, j, h))? - nll(step(i, h, j, -h))? - nll(step(i, -h, j, h))?
                + nll(step(i, -h, j, -h))?)
                / (4.0 * h * h);
            hess[(i, j)] = v;
            hess[(j, i)] = v;
        }
    }
    let wide: [f64; 3] = std::array::from_fn(|k| (p.bounds[k].1 - p.bounds[k].0) / 2.0);
    let Some(chol) = hess.cholesky() else {
        return Ok(wide);
    };
    let cov = chol.inverse();
    Ok(std::array::from_fn(|k| cov[(k, k)].sqrt().min(wide[k])))
}

impl TmdUpdate {
    /// The decision this update makes: a TMD when the log-likelihood ratio is positive, at
    /// probability logistic(ratio) (equal prior odds; not calibrated on field draws), its
    /// verdict from `c`'s tuning tolerance and damping band.
    pub fn decision(&self, c: &DetectionCriteria) -> TmdDecision {
        let llr = self.log_likelihood_ratio;
        let probability = crate::logistic(llr);
        let sys = TwoDof {
            f_structure_hz: self.f_structure_hz,
            structure_damping_ratio: self.structure_damping_ratio,
            f_tmd_hz: self.f_tmd_hz.value,
            tmd_damping_ratio: self.tmd_damping_ratio.value,
            mass_ratio: self.mass_ratio.value,
        };
        let (f_opt, xi_opt) = den_hartog(self.mass_ratio.value);
        let says = format!(
            "the configured crossing simulated with the TMD at {:.2} Hz, ξ_t {:.1} %, {:.2} kg \
             (configured {:.2} kg) fits the record ({} samples, {} channels, its start at \
             {:+.3} s on the model's clock) better than without it by {:.1} in \
             log-likelihood less the Schwarz penalty",
            self.f_tmd_hz.value,
            100.0 * self.tmd_damping_ratio.value,
            self.tmd_mass_kg.value,
            self.configured_mass_kg,
            self.samples,
            self.channels,
            self.shift_s,
            llr
        );
        let evidence = vec![Evidence {
            test: "model-updating",
            llr,
            says,
        }];
        if llr <= 0.0 {
            return TmdDecision {
                log_likelihood_ratio: llr,
                probability,
                verdict: crate::blind::Verdict::NoTmd,
                reason: "model updating: the configured crossing without its TMD fits the \
                         record as well as with any TMD searched"
                    .into(),
                ..TmdDecision::undecided(String::new(), evidence)
            };
        }
        // f_t / f_opt = f_t (1 + μ) / f_s rises with f_t and μ; ξ_t / ξ_opt rises with ξ_t
        // and falls with μ: their intervals from the estimates' (taken as independent).
        let (f, xi, mu) = (self.f_tmd_hz, self.tmd_damping_ratio, self.mass_ratio);
        let at = |f_tmd_hz: f64, tmd_damping_ratio: f64, mass_ratio: f64| TwoDof {
            f_tmd_hz,
            tmd_damping_ratio,
            mass_ratio,
            ..sys
        };
        let tuning = Estimate {
            value: sys.tuning_ratio(),
            lo: at(f.lo, xi.value, mu.lo).tuning_ratio(),
            hi: at(f.hi, xi.value, mu.hi).tuning_ratio(),
        };
        let damping = Estimate {
            value: sys.damping_over_optimal(),
            lo: at(f.value, xi.lo, mu.hi).damping_over_optimal(),
            hi: at(f.value, xi.hi, mu.lo).damping_over_optimal(),
        };
        TmdDecision {
            present: true,
            probability,
            verdict: verdict_of(&sys, c),
            reason: format!(
                "model updating: the TMD at its configured station fits at {:.2} kg (configured \
                 {:.2} kg; modal mass ratio {:.3}), f_t {:.2} Hz (f_opt {:.2} Hz) and ξ_t {:.1} % \
                 (ξ_opt {:.1} %) on the configured beam's f_s {:.2} Hz (not fitted)",
                self.tmd_mass_kg.value,
                self.configured_mass_kg,
                self.mass_ratio.value,
                self.f_tmd_hz.value,
                f_opt * self.f_structure_hz,
                100.0 * self.tmd_damping_ratio.value,
                100.0 * xi_opt,
                self.f_structure_hz
            ),
            log_likelihood_ratio: llr,
            // The fitted system's free pair (none when a root is overdamped).
            pair_hz: sys.poles().map(|p| (p.f_low_hz, p.f_high_hz)),
            f_structure_hz: Some(Estimate {
                value: self.f_structure_hz,
                lo: self.f_structure_hz,
                hi: self.f_structure_hz,
            }),
            f_tmd_hz: Some(self.f_tmd_hz),
            modal_mass_ratio: Some(self.mass_ratio),
            tmd_damping_ratio: Some(self.tmd_damping_ratio),
            tuning_ratio: Some(tuning),
            damping_over_optimal: Some(damping),
            structure_damping_ratio: Some(self.structure_damping_ratio),
            ..TmdDecision::undecided(String::new(), evidence)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use spanlab_signal::SensorModel;

    /// The scenario's station accelerations through the G-Link-200 model (its noise and
    /// quantisation), as a record of it would read.
    fn measured(s: &Scenario) -> Vec<(String, Vec<f64>)> {
        let r = simulate(s, &SolverOptions::default()).expect("simulate");
        let sensor = SensorModel::default();
        r.stations
            .iter()
            .enumerate()
            .map(|(k, st)| {
                let a = sensor
                    .measure(&st.acceleration_m_per_s2, 1.0 / s.time.dt_s, 7 + k as u64)
                    .expect("measure");
                (st.name.clone(), a)
            })
            .collect()
    }

    fn update(configured: &Scenario, record: &[(String, Vec<f64>)]) -> TmdUpdate {
        let channels: Vec<(&str, &[f64])> = record
            .iter()
            .map(|(n, a)| (n.as_str(), a.as_slice()))
            .collect();
        update_tmd(
            configured,
            &channels,
            SensorModel::default().sample_rate_hz,
            &UpdatingSettings::default(),
        )
        .expect("update")
    }

    #[test]
    fn a_light_den_hartog_tmd_is_recovered_and_a_bare_span_is_not_given_one() {
        // A TMD of a tenth of the paper's mass (μ_m ≈ 0.047) at Den Hartog's optimum on the
        // bare beam's f_s: its pair merges into one plateau, which a mode reading misses.
        let mut s = Scenario::default();
        let f_s = frozen_modes(&s, None, false).expect("eigen").frequencies_hz[0];
        s.tmds[0].mass_kg = 2.78;
        let mu = spanlab_model::validation::modal_mass_ratio(&s, &s.tmds[0]);
        let t = &mut s.tmds[0];
        let (f_ratio, xi_opt) = den_hartog(mu);
        t.frequency_hz = Some(f_ratio * f_s);
        t.stiffness_n_per_m = None;
        t.damping_ratio = xi_opt;
        let u = update(&s, &measured(&s));
        let mu_hat = u.mass_ratio.value;
        assert!((mu_hat / mu - 1.0).abs() < 0.25, "μ {mu_hat} vs {mu}");
        let ft = u.f_tmd_hz.value;
        assert!((ft / (f_ratio * f_s) - 1.0).abs() < 0.03, "f_t {ft}");
        let xi = u.tmd_damping_ratio.value;
        assert!((xi / xi_opt - 1.0).abs() < 0.25, "ξ_t {xi} vs {xi_opt}");
        assert!(u.log_likelihood_ratio > 0.0, "{u:?}");
        // The same crossing without the TMD, against a configuration that has one.
        let mut bare = s.clone();
        bare.tmds.clear();
        let u = update(&s, &measured(&bare));
        assert!(u.log_likelihood_ratio < 0.0, "{u:?}");
    }
}
