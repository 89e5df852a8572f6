//! Blind TMD detection on a record's identified modes (spanlab-modal), assuming nothing
//! about the structure unless a prior on its bare fundamental is given.
//!
//! A TMD tuned near a structural mode turns it into a pair of modes that carry the same
//! shape at the structure's stations (MAC near 1) and whose quartic inverts to a physical
//! structure + TMD ([`crate::two_dof`]). Every pair of identified modes within
//! `max_pair_ratio` of each other is such a candidate; its log-likelihood ratio against the
//! bare alternatives (one mode; two natural modes of different shape) is the sum of
//! - `shape`: ln p(MAC | TMD pair) − ln p(MAC | two natural modes), with 1 − MAC
//!   exponential of scale `mac_scale` under a pair and MAC uniform on [0, 1] otherwise
//!   (0 with one station, where every pair has MAC 1);
//! - `design`: how far the inverted μ, f_t / f_opt and ξ_t / ξ_opt lie outside the ranges
//!   TMDs are built in (a Gaussian fall-off in log units of width `design_width`);
//! - `damping`: the pair's mean modal damping, log-normal around `pair_damping_median`
//!   under a TMD and around `natural_damping_median` for natural modes;
//! - `spectrum`: the pair's peak-amplitude ratio in the first singular value of the
//!   spectral matrix against the two-DOF accelerance's (broadband force on the structure),
//!   log-normal of spread `spectrum_sigma`, against log-uniform within `spectrum_range`
//!   (a match counted from `spectrum_min_stations` stations: with one, natural modes'
//!   pairs match as closely; a mismatch always counts).
//!
//! The structural damping ξ_s the inversion needs is searched over
//! `structure_damping_range` (a heavy TMD's pair swaps its roles within a few tenths of a
//! percent of it): the inversion kept is the one whose `design` and `spectrum` terms, with a
//! log-normal prior about the other modes' median damping, are best.
//!
//! With a prior on f_s (`--f0-hz`), a pair must straddle it, f_s is the prior's, and the
//! PSD split test scored against it joins (`psd-split`, [`psd_split_llr`]: its clamped
//! log-odds where its peaks straddle the prior's band, beside the modes for a TMD only),
//! unless the pair's shapes differ. Without any pair, the most damped mode may be a merged pair:
//! its `damping` term, capped at 0 and less `single_mode_penalty`, raises doubt but does not
//! decide; with two stations or more and other modes beside it, damping beyond
//! `relative_damping_ceiling` times theirs may (`relative-damping`: a TMD damps its own
//! mode, and natural modes of one structure are damped alike; `tuning-unknown` where no
//! `merged-pair` fit gives estimates); with one shape across its band, damping beyond natural
//! modes' ceiling may (`damping-ceiling`, `natural_damping_ceiling`; where its spectrum
//! was not fitted, beyond a higher ceiling, without the shape check and without estimates:
//! `tuning-unknown`, `unfitted_ceiling_factor`); so may its spectrum
//! (`merged-pair`: the two-DOF pair against one mode, fitted to the
//! first singular value of an ambient record's Welch average or of a free decay's
//! whole-record DFT, [`crate::merged_pair`]; the statistic times
//! `merged_llr_scale`, clamped to [0, `merged_llr_limit`]). Three or more modes of one shape
//! within `comb_ratio` are one drifting mode (a
//! mass on the span): the modal test is then undecided. So is a winning pair on an ambient
//! record whose two modes take turns in it instead of ringing together ([`crate::drift`]):
//! the two ends of one mode's drift; and so is a lone mode that would decide beside a pair
//! that takes turns (the drift's smear). The record's probability is
//! σ(a·LLR + b), with (a, b) fitted on the development draw of the labelled set
//! (`datasets/tmd-detection.toml`, seed 1) and reported on another draw (seed 2), one
//! calibration for one station and one for two or more.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::Serialize;
use spanlab_modal::{Excitation, ModalResult, Mode, SingularSpectrum, mac};

use crate::detect::{invert_split, logistic};
use crate::drift::{StructureSignals, pair_drift};
use crate::merged_pair::{Decline, MergedPairFit, band_short_of_neighbours, fit_merged_pair};
use crate::two_dof::{
    PairPoles, TwoDof, den_hartog, invert_pair, single_mode_shape, structure_accelerance,
};

/// Every threshold and scale of the blind detector, in one place.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DetectionCriteria {
    /// Largest f₊ / f₋ of a candidate pair (the paper's μ_m = 0.47 gives 2.02).
    pub max_pair_ratio: f64,
    /// Scale of 1 − MAC for the two modes of a TMD pair.
    pub mac_scale: f64,
    /// μ range TMDs are built in.
    pub mass_ratio_range: (f64, f64),
    /// f_t / f_opt range (the paper's as-built TMD, μ_m = 0.47, is at 1.58).
    pub tuning_range: (f64, f64),
    /// ξ_t / ξ_opt range (the paper's as-built TMD is at 0.03).
    pub damping_over_optimal_range: (f64, f64),
    /// Width (natural-log units) of the fall-off outside those ranges.
    pub design_width: f64,
    /// Median modal damping of natural modes.
    pub natural_damping_median: f64,
    /// Its spread, natural-log units.
    pub natural_damping_sigma: f64,
    /// Median of the mean modal damping of a TMD pair.
    pub pair_damping_median: f64,
    /// Its spread, natural-log units.
    pub pair_damping_sigma: f64,
    /// Subtracted from a lone damped mode's evidence (it lacks the pair's support); a lone
    /// mode's damping evidence is also capped at 0, so its damping alone can raise doubt but
    /// not decide, except beyond `natural_damping_ceiling` (`damping-ceiling`) or beyond
    /// `relative_damping_ceiling` times its structure's other modes (`relative-damping`);
    /// its spectrum may (`merged-pair`).
    pub single_mode_penalty: f64,
    /// The damping ceiling of natural modes as identified: the structure's own damping
    /// (at most `structure_damping_range`'s top, 2 %) times SSI's scatter on these records.
    /// A lone mode damped beyond it is a pair merged into one mode when there are two
    /// stations or more, its band keeps one shape (the `merged-pair` fit ran, and the MAC of
    /// the first singular vectors at the fitted pair's modes or at the mode's half-power
    /// points is at least `merged_min_mac`), and that band (× `merged_band_ratio` above the
    /// mode) lies inside the analysed band: the `damping-ceiling` term then adds
    /// ((ln(ξ / ceiling)) / `lone_damping_width`)², at most `lone_damping_limit`. Chosen on
    /// the development draw (seed 1): of the lone modes that meet those conditions, 147 with
    /// a TMD and 4 without are damped beyond 3 %, 170 and 357 below it. Not with one
    /// station (footbridge B's stepped drive makes a 5 % mode), nor where the band holds two
    /// shapes (footbridge A's 43 Hz, 3.3 %, MAC 0.17), nor near the band's top, where the
    /// sensors' anti-alias roll-off shapes the spectrum (bare spans' modes at 47-48 Hz
    /// damped at 3.4-5.5 %; no TMD of the development set made a lone mode above 40 Hz).
    pub natural_damping_ceiling: f64,
    /// Where the `merged-pair` fit did not run or declined (a crossing's peaks too narrow
    /// for its lines, a band of too few lines), the ceiling's term is given to a lone mode
    /// damped beyond this factor times `natural_damping_ceiling` (5 % at the default 3 %),
    /// with the same station and band conditions but no shape check (a mass on the span
    /// turns the shapes whether a TMD acts or not). The TMD it finds has no estimates
    /// (verdict `tuning-unknown`: the fit that would give them is missing); where the
    /// record's likeliest pair takes turns (`drift`), the damped mode is the drift's smear
    /// and the record is undecided, as for every lone-mode decision. Chosen on the
    /// development draw (seed 1: 21 more TMDs found, 3 more bare spans called TMDs; at 4 %,
    /// 28 and 4), checked on seed 14 (22 and 2; at 4 %, 27 and 4).
    pub unfitted_ceiling_factor: f64,
    /// Width of that term (and of `relative-damping`'s), natural-log units.
    pub lone_damping_width: f64,
    /// Largest value of that term (and of `relative-damping`'s).
    pub lone_damping_limit: f64,
    /// Spread (natural-log units) of the observed peak-amplitude ratio of a pair about the
    /// two-DOF model's, under broadband force on the structure.
    pub spectrum_sigma: f64,
    /// Under the bare alternative the ratio is log-uniform within this factor either way.
    pub spectrum_range: f64,
    /// Stations from which a match in the `spectrum` test counts in the decision (a
    /// mismatch always does). With one station the pairs of natural modes that win match
    /// the two-DOF model's ratio as closely as TMDs' pairs do (on the development draw,
    /// seed 1: the log of the observed over the model's ratio has a median 0.04 and a
    /// spread of 0.30 over 77 bare pairs, 0.05 and 0.36 over 130 TMD pairs), so a match
    /// tells nothing there; a mismatch still rejects a pair.
    pub spectrum_min_stations: usize,
    /// The largest peak-amplitude ratio of a TMD pair in the two-DOF model (beyond it, a
    /// Gaussian fall-off of width `design_width` in log units).
    pub max_pair_level_ratio: f64,
    /// Structural damping searched by the inversion (the pair's own modes cannot tell it).
    pub structure_damping_range: (f64, f64),
    /// Width (natural-log units) of the prior on the structural damping about the other
    /// modes' median damping, when the record has other modes.
    pub structure_damping_sigma: f64,
    /// Stations from which a lone mode's damping is weighed against its structure's other
    /// modes (`relative-damping`): a TMD damps the mode it is tuned to, not the others.
    /// Not with one station: on the development draw (seed 1) it would find 54 more TMDs
    /// there and call 19 more bare spans TMDs (against 48 and 1 with 2-3 stations).
    pub relative_damping_min_stations: usize,
    /// A lone mode damped beyond this factor times the median of its structure's other
    /// modes (those damped as natural modes are, within 1.5 × `structure_damping_range`'s
    /// top, the median clamped into that range) is a pair merged into one mode: the
    /// `relative-damping` term, as `damping-ceiling`'s beyond its ceiling (width
    /// `lone_damping_width`, at most `lone_damping_limit`), may decide alone (verdict
    /// `tuning-unknown` where no `merged-pair` fit gives estimates). Natural modes of one
    /// structure are damped within this factor of their median: USC footbridge A, a bare
    /// span, has its 17.26 Hz mode (2.0 %) at 2.9 times its other modes' median, so the
    /// ceiling sits clear of that (3 would find 25 more TMDs on the development draw, seed
    /// 1, and call 1 more bare span a TMD, but leave footbridge A's mode 3 % under it).
    pub relative_damping_ceiling: f64,
    /// Calibration σ(a·LLR + b) of a record with two stations or more: a. Fitted on the
    /// development draw (seed 1) with the threshold −b/a held at the earlier calibration's
    /// (a free fit would put the single-mode cap, LLR −1, above one half and call a TMD on
    /// every damped lone mode without further evidence).
    pub calibration_slope: f64,
    /// Its b.
    pub calibration_offset: f64,
    /// Calibration of a one-station record, whose LLR lacks the terms that need two
    /// stations (`shape`, a `spectrum` match, `damping-ceiling`, `relative-damping`), so
    /// that one LLR means less there: a.
    pub calibration_slope_one_station: f64,
    /// Its b.
    pub calibration_offset_one_station: f64,
    /// |f_t / f_opt − 1| within which a TMD is "well tuned".
    pub tuning_tolerance: f64,
    /// ξ_t / ξ_opt range within which a tuned TMD's damping is right.
    pub damping_band: (f64, f64),
    /// Monte-Carlo draws for the 90 % intervals.
    pub interval_draws: usize,
    /// Limit of the PSD split test's log-odds (with a prior).
    pub psd_llr_limit: f64,
    /// The PSD split test is ignored when the likeliest pair's MAC is below this.
    pub psd_ignored_below_mac: f64,
    /// Modes within this frequency ratio of each other…
    pub comb_ratio: f64,
    /// …and at least this MAC, three or more of them, are one drifting mode.
    pub comb_mac: f64,
    /// The lone mode's merged-pair spectrum test ([`crate::merged_pair`]) fits the lines
    /// within this frequency ratio of the mode (and short of the neighbouring modes).
    pub merged_band_ratio: f64,
    /// Fewest lines (resolution cells) it fits.
    pub merged_min_lines: usize,
    /// Fewest resolution cells across the fitted single mode's half-power band (2ξf): a
    /// narrower peak is the window's shape.
    pub merged_min_cells: f64,
    /// Blind, the lone-mode alternative reads as a merged pair only a mode up to this many
    /// times the lowest usable mode's frequency (with a prior: the modes near it).
    pub lone_max_over_lowest: f64,
    /// On a record the modal analysis reads as stationary (`Excitation::Ambient`), seen by
    /// two or more stations, whose spectrum's cells are too coarse for the lone mode's peak, the merged-pair test is fitted again on spectra of segments 2, 4, … up to this many times
    /// longer (fewer averaged, each line weighing less), while the record holds at least
    /// [`DetectionCriteria::merged_finer_min_segments`] of them. 1: no refit.
    pub merged_finer_max_factor: usize,
    /// Fewest half-overlapping segments a finer spectrum averages.
    pub merged_finer_min_segments: usize,
    /// The fitted pair's structure lies within this ratio of the mode's frequency.
    pub merged_structure_ratio: f64,
    /// μ range of the fitted pair.
    pub merged_mass_ratio_range: (f64, f64),
    /// f_t / f_opt range of the fitted pair.
    pub merged_tuning_range: (f64, f64),
    /// ξ_t / ξ_opt range of the fitted pair.
    pub merged_damping_over_optimal_range: (f64, f64),
    /// With two or more stations, the first singular vectors at the fitted pair's modes
    /// must have at least this MAC (else two natural modes of different shape fill the band).
    pub merged_min_mac: f64,
    /// The test's statistic (log-likelihood gain less the Schwarz penalty) enters the
    /// record's evidence times this factor (the lines are not independent: Hann windows
    /// correlate neighbouring cells, and the model is only near the truth)…
    pub merged_llr_scale: f64,
    /// …clamped to [0, this]. Only its positive side counts: a statistic below 0 (the
    /// penalty outweighs the gain) is what a bare mode and a TMD too weak or too far off to
    /// shape the peak both give, so it says nothing either way.
    pub merged_llr_limit: f64,
    /// Gamma shape a line of a free decay's whole-record DFT weighs in the test, with two or
    /// more stations (one station: 1). Its lines are the impulse response's, deterministic
    /// but for the noise: Gamma(1), exact for the noise floor, understates what the decay's
    /// lines carry. Chosen on the development draw (seed 1): up to 12, no more bare hammer
    /// records with 2–3 stations were called TMDs; 8 leaves a margin. With one station,
    /// where the shape check is not available, 8 called 7 more bare records TMDs for 3
    /// more TMDs found.
    pub merged_decay_degrees: f64,
    /// The anti-resonance test ([`trough_llr`]): the observed trough between a pair's
    /// peaks may stand this far above the two-DOF model's (or the floor), nepers of a power
    /// ratio (ln, as the drift test's)…
    pub trough_slack_np: f64,
    /// …beyond it a Gaussian fall-off of this width, nepers of a power ratio.
    pub trough_sigma_np: f64,
    /// With one station the trough's floor is the spectrum's noise floor, read as this
    /// quantile of s₁ over the analysed band's lines (the sensors' noise is white and the
    /// modes fill a small part of the band; the 0.1 and 0.25 quantiles made the same
    /// decisions on the development draw).
    pub one_station_floor_quantile: f64,
    /// Modes above (1 − this) × the analysed band's top frequency are not used. The development set's
    /// sensors (an anti-alias filter at 0.8 of the Nyquist frequency, 51.2 Hz at 128 Hz)
    /// put an SSI pole at 48.9–50 Hz, just under the default band's 50 Hz top, in one record
    /// in ten (seed 1: 208 modes in 49–50 Hz against about 12 per hertz around it), and it
    /// made pairs with the second bending mode.
    pub band_edge_fraction: f64,
    /// The drift test of a winning pair ([`crate::drift`]): fewest
    /// segments that resolve the pair…
    pub drift_min_segments: usize,
    /// …the trend's tail probability at most this…
    pub drift_max_p_value: f64,
    /// …and its turn (the lower mode's share rising from both ends of the record to
    /// mid-record) at least this, nepers, on a record read as ambient: then the pair is one
    /// mode that drifted. Chosen on the development draw (seed 1): bare crossings' pairs
    /// turn by 4.7–14 nepers (21 of 25), TMD pairs on ambient records by at most 0.7, free
    /// decays' by at most 3.2.
    pub drift_min_turn_np: f64,
    /// The turn that makes a pair one drifting mode on a record read as a free decay,
    /// nepers. A crossing is loudest at the mass's entry and may decay from it like a blow
    /// (and so be read as a free decay, `spanlab_modal::Excitation`); a free decay's pair,
    /// whose modes die out at different rates down to the noise, bends its share too, but
    /// less. Chosen on the development draw (seed 1): the bare crossing read as a free decay
    /// whose pair won turns by 10.4 nepers, the TMD pairs of hammer tests by up to 4.1.
    pub drift_min_turn_free_decay_np: f64,
}

impl Default for DetectionCriteria {
    fn default() -> Self {
        Self {
            max_pair_ratio: 2.3,
            mac_scale: 0.05,
            mass_ratio_range: (0.004, 0.6),
            tuning_range: (0.8, 1.7),
            damping_over_optimal_range: (0.02, 2.0),
            design_width: 0.15,
            natural_damping_median: 0.008,
            natural_damping_sigma: 0.7,
            pair_damping_median: 0.035,
            pair_damping_sigma: 1.0,
            single_mode_penalty: 1.0,
            natural_damping_ceiling: 0.03,
            unfitted_ceiling_factor: 5.0 / 3.0,
            lone_damping_width: 0.15,
            lone_damping_limit: 3.0,
            spectrum_sigma: 0.4,
            spectrum_range: 30.0,
            spectrum_min_stations: 2,
            max_pair_level_ratio: 20.0,
            structure_damping_range: (0.002, 0.02),
            structure_damping_sigma: std::f64::consts::LN_2,
            relative_damping_min_stations: 2,
            relative_damping_ceiling: 4.0,
            // Two stations or more: the slope fitted on the development draw (seed 1, 2000
            // records) with the relative damping, the threshold −b/a held at the
            // one-station calibration's (`--calibrate` fits both freely, a diagnostic).
            calibration_slope: 0.920,
            calibration_offset: 0.7135,
            // One station: fitted by `spanlab detection-set datasets/tmd-detection.toml
            // --calibrate` on the development draw before the one-station `spectrum` rule
            // (`spectrum_min_stations`), and kept.
            calibration_slope_one_station: 0.713,
            calibration_offset_one_station: 0.553,
            tuning_tolerance: 0.05,
            damping_band: (0.6, 1.4),
            interval_draws: 200,
            psd_llr_limit: 3.0,
            psd_ignored_below_mac: 0.5,
            comb_ratio: 1.25,
            comb_mac: 0.9,
            merged_band_ratio: 1.3,
            merged_min_lines: 8,
            merged_min_cells: 2.0,
            lone_max_over_lowest: 1.5,
            merged_finer_max_factor: 4,
            merged_finer_min_segments: 8,
            merged_structure_ratio: 1.1,
            merged_mass_ratio_range: (0.003, 0.15),
            merged_tuning_range: (0.8, 1.2),
            merged_damping_over_optimal_range: (0.2, 2.0),
            merged_min_mac: 0.8,
            merged_llr_scale: 0.5,
            merged_llr_limit: 6.0,
            merged_decay_degrees: 8.0,
            trough_slack_np: 1.0,
            trough_sigma_np: 1.0,
            one_station_floor_quantile: 0.1,
            band_edge_fraction: 0.03,
            drift_min_segments: 6,
            drift_max_p_value: 0.05,
            drift_min_turn_np: 4.0,
            drift_min_turn_free_decay_np: 6.0,
        }
    }
}

/// A prior on the bare structure's fundamental (from design or a baseline test).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct F0Prior {
    /// f_s, Hz.
    pub f0_hz: f64,
    /// Relative tolerance (one standard deviation), e.g. 0.05.
    pub tolerance: f64,
}

/// The decision's wording; serialised as its [`Verdict::key`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// No TMD acts on the record's modes.
    NoTmd,
    /// A TMD near Den Hartog's optimum.
    WellTuned,
    /// f_t below f_opt by more than the tolerance.
    DetunedLow,
    /// f_t above f_opt by more than the tolerance.
    DetunedHigh,
    /// Tuned, damped beyond the band.
    OverDamped,
    /// Tuned, damped below the band.
    UnderDamped,
    /// A TMD's merged pair, found by its damping where its spectrum was not fitted: no
    /// estimates, so no tuning or damping verdict.
    TuningUnknown,
    /// No decision possible (see the reason).
    Undecided,
}

impl Verdict {
    /// The human wording.
    pub fn text(&self) -> &'static str {
        match self {
            Verdict::NoTmd => "no TMD",
            Verdict::WellTuned => "TMD well tuned",
            Verdict::DetunedLow => "TMD detuned low",
            Verdict::DetunedHigh => "TMD detuned high",
            Verdict::OverDamped => "TMD over-damped",
            Verdict::UnderDamped => "TMD under-damped",
            Verdict::TuningUnknown => "TMD present, tuning not identified",
            Verdict::Undecided => "undecided",
        }
    }

    /// The machine key: JSON's `verdict` and the record rows' column.
    pub fn key(&self) -> &'static str {
        match self {
            Verdict::NoTmd => "no-tmd",
            Verdict::WellTuned => "well-tuned",
            Verdict::DetunedLow => "detuned-low",
            Verdict::DetunedHigh => "detuned-high",
            Verdict::OverDamped => "over-damped",
            Verdict::UnderDamped => "under-damped",
            Verdict::TuningUnknown => "tuning-unknown",
            Verdict::Undecided => "undecided",
        }
    }
}

impl Serialize for Verdict {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.key())
    }
}

/// An estimate with its 90 % interval; serialised as `{"value", "interval_90": [lo, hi]}`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Point estimate.
    pub value: f64,
    /// 5th percentile.
    pub lo: f64,
    /// 95th percentile.
    pub hi: f64,
}

impl Serialize for Estimate {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let mut st = s.serialize_struct("Estimate", 2)?;
        st.serialize_field("value", &self.value)?;
        st.serialize_field("interval_90", &[self.lo, self.hi])?;
        st.end()
    }
}

/// One test and what it said.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evidence {
    /// One of [`crate::EVIDENCE_TESTS`]: `shape`, `design`, `damping`, `spectrum`,
    /// `trough`, `structure-damping`, `prior`, `psd-split`, `single-mode`, `damping-ceiling`,
    /// `relative-damping`, `merged-pair` or `modes`; or `drift`, which adds nothing (its
    /// log-likelihood ratio is 0: a pair that drifts leaves the record undecided), so it has
    /// no column; or
    /// `model-updating`, the only test of `analyze --trace`'s decision
    /// ([`crate::updating`]), which has no column either (record rows describe the blind
    /// decision).
    pub test: &'static str,
    /// Its log-likelihood ratio (TMD over bare).
    pub llr: f64,
    /// What it measured.
    pub says: String,
}

/// The blind decision on one record.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TmdDecision {
    /// probability ≥ 0.5.
    pub present: bool,
    /// Calibrated probability that a TMD acts.
    pub probability: f64,
    /// The verdict.
    pub verdict: Verdict,
    /// Why, in words.
    pub reason: String,
    /// The total log-likelihood ratio.
    pub log_likelihood_ratio: f64,
    /// The pair's two modes (frequencies, Hz), when a pair carries the decision.
    pub pair_hz: Option<(f64, f64)>,
    /// The pair's MAC at the structure's stations.
    pub mac: Option<f64>,
    /// The structure's bare frequency, Hz.
    pub f_structure_hz: Option<Estimate>,
    /// The TMD's frequency, Hz.
    pub f_tmd_hz: Option<Estimate>,
    /// μ.
    pub modal_mass_ratio: Option<Estimate>,
    /// ξ_t (referred to f_t).
    pub tmd_damping_ratio: Option<Estimate>,
    /// f_t / f_opt.
    pub tuning_ratio: Option<Estimate>,
    /// ξ_t / ξ_opt.
    pub damping_over_optimal: Option<Estimate>,
    /// Structural damping used in the inversion.
    pub structure_damping_ratio: Option<f64>,
    /// The merged-pair spectrum test of the lone (most damped) mode, on an ambient record
    /// or a free decay ([`crate::merged_pair`]); None when it did not run or declined (see
    /// [`crate::merged_pair::fit_merged_pair`]). With a prior, its f_s is the fit's (the
    /// prior only chose the lone mode).
    pub merged_pair: Option<MergedPairFit>,
    /// The tests.
    pub evidence: Vec<Evidence>,
}

fn log_normal_pdf_ln(x: f64, median: f64, sigma: f64) -> f64 {
    let z = (x.ln() - median.ln()) / sigma;
    -0.5 * z * z - sigma.ln()
}

/// How far `x` lies outside [lo, hi], in natural-log units.
fn log_excess(x: f64, (lo, hi): (f64, f64)) -> f64 {
    if x < lo {
        (lo / x).ln()
    } else if x > hi {
        (x / hi).ln()
    } else {
        0.0
    }
}

struct Candidate {
    llr: f64,
    sys: TwoDof,
    low: usize,
    high: usize,
    mac: Option<f64>,
    evidence: Vec<Evidence>,
}

impl DetectionCriteria {
    /// The `damping` test's log-likelihood ratio at modal damping `xi`: the pair's
    /// log-normal against the natural modes'. The two log-normals' tails cross again below
    /// the natural median (the pair's is the wider): there the ratio is held at its least
    /// value ([`DetectionCriteria::least_damping_llr_at`]), since a mode damped less than
    /// natural modes is no merged pair (an undamped line read 0.0 % was "damped like one").
    fn damping_llr(&self, xi: f64) -> f64 {
        let xi = xi
            .max(1e-4)
            .max(self.least_damping_llr_at().min(self.natural_damping_median));
        log_normal_pdf_ln(xi, self.pair_damping_median, self.pair_damping_sigma)
            - log_normal_pdf_ln(xi, self.natural_damping_median, self.natural_damping_sigma)
    }

    /// The damping at which the `damping` test's ratio is least: where the derivative of
    /// ln N(ln ξ; ln m₁, s₁) − ln N(ln ξ; ln m₂, s₂) in ln ξ vanishes,
    /// ln ξ = (ln m₂ / s₂² − ln m₁ / s₁²) / (1 / s₂² − 1 / s₁²) (0.19 % at the defaults).
    /// Without such a least point (the natural spread not the narrower): 0, nothing held.
    fn least_damping_llr_at(&self) -> f64 {
        let (w1, w2) = (
            self.pair_damping_sigma.powi(-2),
            self.natural_damping_sigma.powi(-2),
        );
        if w2 <= w1 {
            return 0.0;
        }
        let ln_xi = (self.natural_damping_median.ln() * w2 - self.pair_damping_median.ln() * w1)
            / (w2 - w1);
        ln_xi.exp()
    }

    /// The `relative-damping` term of a lone mode damped at `xi` on a structure whose other
    /// modes' median damping is `others_xi`: 0 within `relative_damping_ceiling` times it,
    /// beyond as the `damping-ceiling` term is beyond its ceiling.
    fn relative_damping_llr(&self, xi: f64, others_xi: f64) -> f64 {
        self.beyond_llr(xi / others_xi, self.relative_damping_ceiling)
    }

    fn design_llr(&self, sys: &TwoDof) -> (f64, String) {
        let e = [
            log_excess(sys.mass_ratio, self.mass_ratio_range),
            log_excess(sys.tuning_ratio(), self.tuning_range),
            log_excess(sys.damping_over_optimal(), self.damping_over_optimal_range),
        ];
        let llr = -e
            .iter()
            .map(|v| (v / self.design_width).powi(2))
            .sum::<f64>()
            .min(30.0);
        (
            llr,
            format!(
                "inverted μ {:.4}, f_t/f_opt {:.3}, ξ_t/ξ_opt {:.2}",
                sys.mass_ratio,
                sys.tuning_ratio(),
                sys.damping_over_optimal()
            ),
        )
    }

    /// The `damping-ceiling` term of a lone mode damped at `xi` (see `natural_damping_ceiling`).
    fn ceiling_llr(&self, xi: f64) -> f64 {
        self.beyond_llr(xi, self.natural_damping_ceiling)
    }

    /// A ceiling's term: ((ln(x / ceiling)) / `lone_damping_width`)² beyond it, at most
    /// `lone_damping_limit`; 0 within.
    fn beyond_llr(&self, x: f64, ceiling: f64) -> f64 {
        if x > ceiling {
            ((x / ceiling).ln() / self.lone_damping_width)
                .powi(2)
                .min(self.lone_damping_limit)
        } else {
            0.0
        }
    }

    /// What a line of a free decay's whole-record DFT weighs in the `merged-pair` test on a
    /// record of `stations` stations (Gamma shape): `merged_decay_degrees` with two or more;
    /// 1 with one, where the fit's shape check is not available and its lines weigh as the
    /// noise floor's.
    pub fn decay_line_degrees(&self, stations: usize) -> f64 {
        if stations >= 2 {
            self.merged_decay_degrees
        } else {
            1.0
        }
    }

    /// The calibration (a, b) of a record with `stations` stations.
    pub fn calibration(&self, stations: usize) -> (f64, f64) {
        if stations >= 2 {
            (self.calibration_slope, self.calibration_offset)
        } else {
            (
                self.calibration_slope_one_station,
                self.calibration_offset_one_station,
            )
        }
    }

    /// The probability σ(a·LLR + b) of a TMD on a record of `stations` stations.
    pub fn probability(&self, llr: f64, stations: usize) -> f64 {
        let (a, b) = self.calibration(stations);
        logistic(a * llr + b)
    }

    /// The merged-pair test's evidence: the statistic times `merged_llr_scale`, clamped to
    /// [0, `merged_llr_limit`]; 0 when two stations or more see different shapes at the
    /// fitted pair's modes.
    fn merged_llr(&self, f: &MergedPairFit) -> f64 {
        if f.mac.is_some_and(|m| m < self.merged_min_mac) {
            0.0
        } else {
            (self.merged_llr_scale * f.statistic)
                .min(self.merged_llr_limit)
                .max(0.0)
        }
    }
}

/// What the other modes say of the structural damping: the median damping of the modes
/// outside the pair that look natural, clamped into the criteria's range (None: no other
/// mode).
fn structure_damping(modes: &[Mode], skip: (usize, usize), c: &DetectionCriteria) -> Option<f64> {
    other_modes_damping(modes, skip, c).map(|(xi, _)| xi)
}

/// [`structure_damping`] and how many modes it is the median of.
fn other_modes_damping(
    modes: &[Mode],
    skip: (usize, usize),
    c: &DetectionCriteria,
) -> Option<(f64, usize)> {
    let (lo, hi) = c.structure_damping_range;
    let mut others: Vec<f64> = modes
        .iter()
        .enumerate()
        .filter(|(k, _)| *k != skip.0 && *k != skip.1)
        .filter_map(|(_, m)| m.damping_ratio)
        .filter(|x| *x > 0.0 && *x <= 1.5 * hi)
        .collect();
    if others.is_empty() {
        return None;
    }
    others.sort_by(f64::total_cmp);
    Some((others[others.len() / 2].clamp(lo, hi), others.len()))
}

/// The `relative-damping` term of a lone mode (see
/// [`DetectionCriteria::relative_damping_llr`]).
#[derive(Debug, Clone, Copy)]
struct RelativeDamping {
    /// The term's log-likelihood ratio (0 within the ceiling).
    llr: f64,
    /// The lone mode's damping ratio.
    xi: f64,
    /// The other modes' median damping ratio, clamped into `structure_damping_range`.
    others_xi: f64,
    /// How many modes that median is of.
    count: usize,
}

impl RelativeDamping {
    /// The lone mode's damping over the other modes' median.
    fn ratio(&self) -> f64 {
        self.xi / self.others_xi
    }
}

/// The structural damping ratios the inversion tries: [`STRUCTURE_DAMPING_STEPS`]
/// log-spaced over the criteria's range, and the other modes' median when there is one.
fn structure_damping_trials(hint: Option<f64>, c: &DetectionCriteria) -> Vec<f64> {
    let (lo, hi) = c.structure_damping_range;
    let n = STRUCTURE_DAMPING_STEPS;
    let mut v: Vec<f64> = (0..n)
        .map(|k| lo * (hi / lo).powf(k as f64 / (n - 1) as f64))
        .collect();
    v.extend(hint);
    v
}

/// Steps of the structural-damping search of [`candidate`].
const STRUCTURE_DAMPING_STEPS: usize = 13;

/// The first singular value's amplitude (√ of the power) near `f_hz`: the largest within
/// one resolution cell.
fn amplitude_at(spectrum: &SingularSpectrum, f_hz: f64) -> Option<f64> {
    let s1 = spectrum.values.first()?;
    let half = spectrum.resolution_hz;
    spectrum
        .freqs_hz
        .iter()
        .zip(s1)
        .filter(|(f, _)| (**f - f_hz).abs() <= half)
        .map(|(_, v)| v.sqrt())
        .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))))
}

/// With a prior, f_s is the prior's and the undamped invariants give f_t and μ
/// (f₋f₊ = f_s f_t, f₋² + f₊² = f_s² + (1+μ) f_t²); the sum of the decay rates (c₃) gives ξ_t.
fn invert_with_prior(p: &PairPoles, f0_hz: f64, xi_s: f64) -> Option<TwoDof> {
    let (f_t, mu) = invert_split(p.f_low_hz, p.f_high_hz, f0_hz);
    let [c3, ..] = p.coefficients();
    let (ws, wt) = (
        2.0 * std::f64::consts::PI * f0_hz,
        2.0 * std::f64::consts::PI * f_t,
    );
    let xi_t = (c3 - 2.0 * xi_s * ws) / (2.0 * (1.0 + mu) * wt);
    (mu > 0.0 && xi_t > 0.0).then_some(TwoDof {
        f_structure_hz: f0_hz,
        structure_damping_ratio: xi_s,
        f_tmd_hz: f_t,
        tmd_damping_ratio: xi_t,
        mass_ratio: mu,
    })
}

/// The two-DOF spectrum test: under broadband force on the structure, the pair's peak
/// amplitudes at the structure's stations stand in the ratio |A(f₋)| / |A(f₊)| of `sys`.
/// None when the spectrum has no amplitude at either peak.
fn spectrum_llr(
    modal: &ModalResult,
    poles: &PairPoles,
    sys: &TwoDof,
    c: &DetectionCriteria,
) -> Option<(f64, String)> {
    let lo = amplitude_at(&modal.spectrum, poles.f_low_hz)?;
    let hi = amplitude_at(&modal.spectrum, poles.f_high_hz)?;
    if !(lo > 0.0 && hi > 0.0) {
        return None;
    }
    let predicted =
        structure_accelerance(sys, poles.f_low_hz) / structure_accelerance(sys, poles.f_high_hz);
    let observed = lo / hi;
    let z = (observed / predicted).ln() / c.spectrum_sigma;
    // A TMD acts on the mode only when both modes of its pair carry the structure's
    // motion: a model pair whose peaks differ by more than `max_pair_level_ratio` is a
    // weak mode beside a strong one (noise, or a TMD too far off to matter).
    let lopsided = log_excess(
        predicted.max(1.0 / predicted),
        (0.0, c.max_pair_level_ratio),
    );
    let z = z.hypot(lopsided / c.design_width);
    let t = (-0.5 * z * z - (c.spectrum_sigma * (2.0 * std::f64::consts::PI).sqrt()).ln()
        + (2.0 * c.spectrum_range.ln()).ln())
    .max(-20.0);
    Some((
        t,
        format!("peak amplitude ratio f₋/f₊ {observed:.3}, the two-DOF model's {predicted:.3}"),
    ))
}

/// The anti-resonance test: between its two peaks a TMD pair's structure response dips to
/// the anti-resonance at f_t, whatever the force's distribution (the TMD holds the
/// structure's mode there, only its damping fills the dip); two natural modes under
/// distributed force add their responses' powers and dip far less. The observed trough,
/// the least s₁ more than two resolution cells from both peaks, relative to the peaks'
/// geometric mean (powers), is held against the inverted two-DOF model's (the least |A|²
/// over the same lines relative to |A(f₋)||A(f₊)|), or against s₂ at the trough where that
/// is higher (the noise and the other modes: a dip is not seen below them). A trough
/// shallower than that by more than `trough_slack_np` costs a Gaussian fall-off of width
/// `trough_sigma_np` (nepers of a power ratio); a deeper one costs nothing, so the test only
/// ever subtracts. With one station there is no s₂: the floor is the spectrum's noise floor
/// over `band_hz` ([`noise_floor`]) plus the skirts there of the record's `other_modes`
/// (frequency in Hz, damping ratio; [`mode_skirts`]), which fill a dip as s₂ would; it called
/// 4 fewer of the development draw's 336 one-station bare spans TMDs and missed no TMD more.
/// None when the peaks leave no lines between them. The spectrum is the Welch average: its
/// peaks are the largest line within a cell of each pole and its lines carry Hann's
/// leakage, neither of which the model has, so a lightly damped TMD's dip reads somewhat
/// shallower than the model's (the slack absorbs it). On a free decay, too, it reads the
/// Welch average, as the `spectrum` test does: the decay's whole-record spectrum is one
/// segment, so its cross-spectral matrix has rank one and, with two stations or more, no s₂
/// floor (tried on the development draw: 8 more TMDs missed).
fn trough_llr(
    sp: &SingularSpectrum,
    band_hz: (f64, f64),
    other_modes: &[(f64, f64)],
    poles: &PairPoles,
    sys: &TwoDof,
    stations: usize,
    c: &DetectionCriteria,
) -> Option<(f64, String)> {
    let s1 = sp.values.first()?;
    let floor_at = |k: usize| -> Option<f64> {
        if stations >= 2 {
            sp.values.get(1).map(|s2| s2[k])
        } else {
            Some(
                noise_floor(sp, band_hz, c.one_station_floor_quantile)?
                    + mode_skirts(sp, other_modes, sp.freqs_hz[k]),
            )
        }
    };
    let lo = amplitude_at(sp, poles.f_low_hz)?;
    let hi = amplitude_at(sp, poles.f_high_hz)?;
    let guard = 2.0 * sp.resolution_hz;
    let (a, b) = (poles.f_low_hz + guard, poles.f_high_hz - guard);
    let lines: Vec<usize> = (0..sp.freqs_hz.len())
        .filter(|&k| sp.freqs_hz[k] > a && sp.freqs_hz[k] < b)
        .collect();
    let k_min = *lines.iter().min_by(|&&x, &&y| s1[x].total_cmp(&s1[y]))?;
    // Powers relative to the peaks' geometric mean (lo, hi are amplitudes).
    let peaks = lo * hi;
    let model_peaks =
        structure_accelerance(sys, poles.f_low_hz) * structure_accelerance(sys, poles.f_high_hz);
    let model = lines
        .iter()
        .map(|&k| structure_accelerance(sys, sp.freqs_hz[k]).powi(2))
        .fold(f64::INFINITY, f64::min)
        / model_peaks;
    let observed = s1[k_min] / peaks;
    let floor = floor_at(k_min)? / peaks;
    let expected = model.max(floor);
    if observed.is_nan() || observed <= 0.0 || expected.is_nan() || expected <= 0.0 {
        return None;
    }
    let excess = ((observed / expected).ln() - c.trough_slack_np).max(0.0);
    let llr = (-0.5 * (excess / c.trough_sigma_np).powi(2)).max(-20.0);
    Some((
        llr,
        format!(
            "the trough between the peaks at {:.2} Hz: {observed:.1e} of their power, the \
             two-DOF model's {model:.1e}, the floor ({}) {floor:.1e}",
            sp.freqs_hz[k_min],
            if stations >= 2 {
                "s₂"
            } else {
                "the noise's and the other modes' skirts"
            }
        ),
    ))
}

/// The power the `modes` (frequency in Hz, damping ratio) put into s₁ at `f_hz`: each a
/// single mode's acceleration response |H|² = r⁴/((1 − r²)² + (2ξr)²), r = f/f_m, scaled to
/// the spectrum's peak at it ([`amplitude_at`]), the powers added.
fn mode_skirts(sp: &SingularSpectrum, modes: &[(f64, f64)], f_hz: f64) -> f64 {
    modes
        .iter()
        .filter(|(fm, xi)| *fm > 0.0 && *xi > 0.0)
        .filter_map(|&(fm, xi)| {
            let peak = amplitude_at(sp, fm)?.powi(2);
            Some(peak * single_mode_shape(f_hz / fm, xi) / single_mode_shape(1.0, xi))
        })
        .sum()
}

/// The noise floor of a one-station spectrum: the `quantile` of s₁ over its positive lines
/// within `band_hz`. None when the band holds no such line.
fn noise_floor(sp: &SingularSpectrum, (lo, hi): (f64, f64), quantile: f64) -> Option<f64> {
    let s1 = sp.values.first()?;
    let mut v: Vec<f64> = sp
        .freqs_hz
        .iter()
        .zip(s1)
        .filter(|(f, x)| **f >= lo && **f <= hi && **x > 0.0)
        .map(|(_, x)| *x)
        .collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(percentile(&v, quantile.clamp(0.0, 1.0)))
}

fn candidate(
    modal: &ModalResult,
    modes: &[Mode],
    (i, j): (usize, usize),
    stations: usize,
    prior: Option<F0Prior>,
    c: &DetectionCriteria,
) -> Option<Candidate> {
    let (a, b) = (&modes[i], &modes[j]);
    let poles = PairPoles {
        f_low_hz: a.frequency_hz,
        xi_low: a.damping_ratio?,
        f_high_hz: b.frequency_hz,
        xi_high: b.damping_ratio?,
    };
    if poles.f_high_hz / poles.f_low_hz > c.max_pair_ratio {
        return None;
    }
    // A TMD pair straddles the bare frequency: f₋ < f_s < f₊.
    if let Some(p) = prior {
        let tol = 2.0 * p.tolerance;
        if poles.f_low_hz > p.f0_hz * (1.0 + tol) || poles.f_high_hz < p.f0_hz * (1.0 - tol) {
            return None;
        }
    }
    // The structural damping is not known, and a heavy TMD's inversion turns on it: a few
    // tenths of a percent move the pair's roles (which of f₋, f₊ is the structure's).
    // So it is searched: over the criteria's range, each inversion scored by how it fits
    // the design ranges and the pair's peak amplitudes, with a log-normal prior of width
    // `structure_damping_sigma` about the other modes' median damping when there are
    // other modes. The undamped inversion is the last resort.
    let hint = structure_damping(modes, (i, j), c);
    let invert = |xs: f64| match prior {
        Some(p) => invert_with_prior(&poles, p.f0_hz, xs),
        None => invert_pair(&poles, xs),
    };
    let fit = |sys: &TwoDof| {
        let spectrum = spectrum_llr(modal, &poles, sys, c).map_or(0.0, |t| t.0);
        let prior_llr = hint.map_or(0.0, |h| {
            -0.5 * ((sys.structure_damping_ratio / h).ln() / c.structure_damping_sigma).powi(2)
        });
        c.design_llr(sys).0 + spectrum + prior_llr
    };
    let trials = structure_damping_trials(hint, c);
    let fits: Vec<(f64, TwoDof)> = trials
        .iter()
        .filter_map(|&xs| invert(xs))
        .map(|sys| (fit(&sys), sys))
        .collect();
    let best = fits.iter().max_by(|a, b| a.0.total_cmp(&b.0));
    // What the search costs: the log of the mean of the fits' likelihoods over the trials
    // relative to the best (0 when every trial fits as well; −ln(trials) when one does).
    let occam = best.map_or(0.0, |(top, _)| {
        (fits.iter().map(|(f, _)| (f - top).exp()).sum::<f64>() / trials.len() as f64).ln()
    });
    let (sys, searched) = match best {
        Some((_, sys)) => (*sys, true),
        None => (invert(0.0)?, false),
    };
    let mut evidence = Vec::new();
    if searched {
        evidence.push(Evidence {
            test: "structure-damping",
            llr: occam,
            says: format!(
                "ξ_s {:.2} % fits best of {} trials over {:.1}–{:.1} % ({} invert){}",
                100.0 * sys.structure_damping_ratio,
                trials.len(),
                100.0 * c.structure_damping_range.0,
                100.0 * c.structure_damping_range.1,
                fits.len(),
                hint.map_or(String::new(), |h| format!(
                    "; the other modes' median {:.2} %",
                    100.0 * h
                ))
            ),
        });
    }
    let mac = (stations >= 2).then(|| mac(&a.shape_c64(), &b.shape_c64()));
    let shape = match mac {
        Some(m) => {
            let llr = ((1.0 / c.mac_scale).ln() - (1.0 - m) / c.mac_scale).max(-20.0);
            evidence.push(Evidence {
                test: "shape",
                llr,
                says: format!("MAC {m:.3} between the pair's shapes at {stations} stations"),
            });
            llr
        }
        None => {
            evidence.push(Evidence {
                test: "shape",
                llr: 0.0,
                says: "one station: a pair and two natural modes look alike".into(),
            });
            0.0
        }
    };
    let (design, says) = c.design_llr(&sys);
    evidence.push(Evidence {
        test: "design",
        llr: design,
        says,
    });
    let mean_xi = 0.5 * (poles.xi_low + poles.xi_high);
    let damping = c.damping_llr(mean_xi);
    evidence.push(Evidence {
        test: "damping",
        llr: damping,
        says: format!(
            "pair damping {:.2} % and {:.2} % (mean {:.2} %)",
            100.0 * poles.xi_low,
            100.0 * poles.xi_high,
            100.0 * mean_xi
        ),
    });
    let mut llr = shape + design + damping + occam;
    if let Some((t, says)) = spectrum_llr(modal, &poles, &sys, c) {
        let (t, says) = if stations >= c.spectrum_min_stations || t <= 0.0 {
            (t, says)
        } else {
            (
                0.0,
                format!(
                    "{says}; a match not counted with {stations} station (natural modes' \
                     pairs match as closely)"
                ),
            )
        };
        evidence.push(Evidence {
            test: "spectrum",
            llr: t,
            says,
        });
        llr += t;
    }
    let other_modes: Vec<(f64, f64)> = modes
        .iter()
        .enumerate()
        .filter(|(k, _)| *k != i && *k != j)
        .filter_map(|(_, m)| Some((m.frequency_hz, m.damping_ratio?)))
        .collect();
    if let Some((t, says)) = trough_llr(
        &modal.spectrum,
        modal.band_hz,
        &other_modes,
        &poles,
        &sys,
        stations,
        c,
    ) {
        evidence.push(Evidence {
            test: "trough",
            llr: t,
            says,
        });
        llr += t;
    }
    if let Some(p) = prior {
        evidence.push(Evidence {
            test: "prior",
            llr: 0.0,
            says: format!(
                "the pair straddles the prior {:.3} Hz ± {:.0} %; f_s taken from it",
                p.f0_hz,
                100.0 * p.tolerance
            ),
        });
    }
    Some(Candidate {
        llr,
        sys,
        low: i,
        high: j,
        mac,
        evidence,
    })
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    let k = ((sorted.len() - 1) as f64 * q).round() as usize;
    sorted[k]
}

/// 90 % intervals of the inverted quantities by Monte Carlo over the modes' spreads and the
/// structural damping's range.
fn intervals(
    a: &Mode,
    b: &Mode,
    xi_s: f64,
    prior: Option<F0Prior>,
    c: &DetectionCriteria,
) -> [(f64, f64); 6] {
    let mut rng = ChaCha8Rng::seed_from_u64(0x7d3d);
    let std_norm = Normal::new(0.0, 1.0).expect("unit normal");
    let mut cols: [Vec<f64>; 6] = Default::default();
    let draw_mode = |m: &Mode, rng: &mut ChaCha8Rng| -> (f64, f64) {
        let fs = m.frequency_std_hz.max(0.002 * m.frequency_hz);
        let xi = m.damping_ratio.unwrap_or(0.01).max(1e-4);
        let xs = m.damping_std.unwrap_or(0.1 * xi).max(0.1 * xi);
        let f = m.frequency_hz + fs * std_norm.sample(rng);
        let x = xi * ((xs / xi) * std_norm.sample(rng)).exp();
        (f, x)
    };
    for _ in 0..c.interval_draws {
        let (f1, x1) = draw_mode(a, &mut rng);
        let (f2, x2) = draw_mode(b, &mut rng);
        let (lo, hi) = c.structure_damping_range;
        let xs = (xi_s * rng.random_range(0.5..1.5)).clamp(0.5 * lo, hi);
        let p = PairPoles {
            f_low_hz: f1.min(f2),
            xi_low: if f1 <= f2 { x1 } else { x2 },
            f_high_hz: f1.max(f2),
            xi_high: if f1 <= f2 { x2 } else { x1 },
        };
        // The same inversion as the point estimate's; with a prior, f_s drawn from it.
        let inverted = match prior {
            Some(pr) => {
                let f0 = pr.f0_hz * (1.0 + pr.tolerance * std_norm.sample(&mut rng));
                invert_with_prior(&p, f0, xs)
            }
            None => invert_pair(&p, xs),
        };
        if let Some(s) = inverted {
            for (col, v) in cols.iter_mut().zip([
                s.f_structure_hz,
                s.f_tmd_hz,
                s.mass_ratio,
                s.tmd_damping_ratio,
                s.tuning_ratio(),
                s.damping_over_optimal(),
            ]) {
                col.push(v);
            }
        }
    }
    let mut out = [(f64::NAN, f64::NAN); 6];
    for (o, col) in out.iter_mut().zip(cols.iter_mut()) {
        if col.len() >= 10 {
            col.sort_by(f64::total_cmp);
            *o = (percentile(col, 0.05), percentile(col, 0.95));
        }
    }
    out
}

fn estimate(value: f64, (lo, hi): (f64, f64)) -> Estimate {
    let (lo, hi) = if lo.is_finite() && hi.is_finite() {
        (lo.min(value), hi.max(value))
    } else {
        (value, value)
    };
    Estimate { value, lo, hi }
}

impl TmdDecision {
    /// No decision possible: probability 1/2, the reason in words.
    pub fn undecided(reason: String, evidence: Vec<Evidence>) -> Self {
        Self {
            present: false,
            probability: 0.5,
            verdict: Verdict::Undecided,
            reason,
            log_likelihood_ratio: 0.0,
            pair_hz: None,
            mac: None,
            f_structure_hz: None,
            f_tmd_hz: None,
            modal_mass_ratio: None,
            tmd_damping_ratio: None,
            tuning_ratio: None,
            damping_over_optimal: None,
            structure_damping_ratio: None,
            merged_pair: None,
            evidence,
        }
    }

    /// The fitted structure + TMD pair (the point estimates; ξ_s the structural damping the
    /// inversion used, 0 when none was), or None when no TMD was estimated.
    pub fn system(&self) -> Option<TwoDof> {
        Some(TwoDof {
            f_structure_hz: self.f_structure_hz?.value,
            structure_damping_ratio: self.structure_damping_ratio.unwrap_or(0.0),
            f_tmd_hz: self.f_tmd_hz?.value,
            tmd_damping_ratio: self.tmd_damping_ratio?.value,
            mass_ratio: self.modal_mass_ratio?.value,
        })
    }
}

/// The per-channel PSD split test of a record scored against a prior's f_s
/// ([`crate::Split`], the best channel): its score and its undamped inversion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PsdSplit {
    /// The split test's score in [0, 1].
    pub score: f64,
    /// f₋ f₊ / f_s, Hz.
    pub f_tmd_hz: Option<f64>,
    /// μ from the invariants.
    pub mass_ratio: Option<f64>,
    /// The split's lower and upper peak, Hz (None: the test found no pair of peaks).
    pub peaks_hz: Option<(f64, f64)>,
}

/// The `psd-split` evidence from the test's clamped log-odds `t`. A TMD's pair straddles the
/// structure's mode: both peaks lie outside the prior's band f_s (1 ± tolerance)
/// (`straddles`; None when the score is the tail's or the trace's, without a pair of
/// peaks). A peak inside the band is the bare mode itself, the other a mode above it (a
/// bare span's close mode; a light TMD detuned high): no split. Beside the modes' evidence
/// the split speaks only for a TMD, its absence saying nothing (light and detuned TMDs
/// leave none the test sees: on the development draw with a prior, its negative side lost
/// 93 of the TMDs the blind decision found and made no bare span more right). `alone`,
/// where the modes decide nothing (they drift, a mass on the span), it decides both ways:
/// a split for a TMD by its log-odds, anything else against one at `-limit`.
fn psd_split_llr(t: f64, alone: bool, straddles: Option<bool>, limit: f64) -> f64 {
    match (alone, straddles) {
        (false, Some(false)) => 0.0,
        (false, _) => t.max(0.0),
        (true, Some(true) | None) if t > 0.0 => t,
        (true, _) => -limit,
    }
}

/// The decision from a record's identified modes (ascending, with shapes at `stations`
/// structure channels), with an optional prior on the bare fundamental. `signals`, the
/// structure channels the modes came from, let a winning pair be checked for drift
/// ([`crate::drift`]; None: not checked). With a prior, the
/// PSD split test scored against it (`psd`) joins the evidence as the log-odds of its
/// score, clamped to `psd_llr_limit`, as [`psd_split_llr`] says: where its peaks straddle
/// the prior's band, and beside the modes only for a TMD. On a crossing, where the mass on
/// the span makes the record's modes drift and an optimal TMD's heavily damped branch
/// escapes SSI, it is the test that sees the split, and decides alone.
pub fn detect_tmd(
    modal: &ModalResult,
    signals: Option<StructureSignals<'_>>,
    stations: usize,
    prior: Option<F0Prior>,
    psd: Option<PsdSplit>,
    c: &DetectionCriteria,
) -> TmdDecision {
    let mut d = detect_on_modes(modal, signals, stations, prior, c);
    let (Some(p), Some(split)) = (prior, psd) else {
        return d;
    };
    // Two modes of different shape straddle f_s: the PSD sees a "split" there that is two
    // natural modes (USC footbridge A: 11.9 and 17.3 Hz, MAC 0.06), so it does not count.
    if d.mac.is_some_and(|m| m < c.psd_ignored_below_mac) {
        d.evidence.push(Evidence {
            test: "psd-split",
            llr: 0.0,
            says: format!(
                "ignored: the PSD split test scores {:.2}, but the pair's shapes differ",
                split.score
            ),
        });
        return d;
    }
    let s = split.score.clamp(1e-6, 1.0 - 1e-6);
    let t = (s / (1.0 - s))
        .ln()
        .clamp(-c.psd_llr_limit, c.psd_llr_limit);
    // A TMD's pair straddles the structure's mode: both peaks lie outside the prior's band
    // f_s (1 ± tolerance). A peak inside it is the bare mode itself, and the other a mode
    // above it (a close mode of a bare span; a light TMD detuned high), which is no split.
    let band = (p.f0_hz * (1.0 - p.tolerance), p.f0_hz * (1.0 + p.tolerance));
    let straddles = split.peaks_hz.map(|(lo, hi)| lo < band.0 && hi > band.1);
    let unsplit = split.peaks_hz.filter(|_| straddles == Some(false));
    let alone = d.verdict == Verdict::Undecided;
    let t = psd_split_llr(t, alone, straddles, c.psd_llr_limit);
    d.evidence.push(Evidence {
        test: "psd-split",
        llr: t,
        says: format!(
            "the PSD split test against {:.3} Hz scores {:.2}{}{}",
            p.f0_hz,
            split.score,
            match (split.f_tmd_hz, split.mass_ratio) {
                (Some(f), Some(mu)) => format!(" (f_t {f:.2} Hz, μ {mu:.3})"),
                _ => String::new(),
            },
            match unsplit {
                Some((lo, hi)) if split.score > 0.5 => format!(
                    "; {}: its peaks at {lo:.2} and {hi:.2} Hz do not straddle the prior's \
                     {:.2}–{:.2} Hz, as a TMD's pair does",
                    if alone {
                        "no split"
                    } else {
                        "not counted for a TMD"
                    },
                    band.0,
                    band.1
                ),
                _ => String::new(),
            }
        ),
    });
    if alone {
        if modal.modes.is_empty() {
            return d;
        }
        // Drifting modes: the PSD split against the prior decides alone.
        d.verdict = Verdict::NoTmd;
        d.log_likelihood_ratio = 0.0;
    }
    d.log_likelihood_ratio += t;
    d.probability = c.probability(d.log_likelihood_ratio, stations);
    // Only a split for a TMD (t > 0) turns a decision into one for a TMD.
    let was = d.present;
    d.present = was || (t > 0.0 && d.probability >= 0.5);
    if !was && d.present {
        // The modes gave no pair: the estimates are the PSD split's (no damping).
        let point = |v: f64| Estimate {
            value: v,
            lo: v,
            hi: v,
        };
        d.f_structure_hz = Some(Estimate {
            value: p.f0_hz,
            lo: p.f0_hz * (1.0 - 1.645 * p.tolerance),
            hi: p.f0_hz * (1.0 + 1.645 * p.tolerance),
        });
        d.f_tmd_hz = split.f_tmd_hz.map(point);
        d.modal_mass_ratio = split.mass_ratio.map(point);
        let q = split
            .f_tmd_hz
            .zip(split.mass_ratio)
            .map(|(f, mu)| f * (1.0 + mu) / p.f0_hz);
        d.tuning_ratio = q.map(point);
        d.verdict = match q {
            Some(q) if q < 1.0 - c.tuning_tolerance => Verdict::DetunedLow,
            Some(q) if q > 1.0 + c.tuning_tolerance => Verdict::DetunedHigh,
            _ => Verdict::WellTuned,
        };
        d.reason = format!(
            "the PSD splits around the prior {:.2} Hz; the modes resolve no pair (a mass on the \
             span or a heavily damped branch), so the estimates are the PSD split's, without damping",
            p.f0_hz
        );
    }
    d
}

/// A lone damped mode beside a pair (the record's likeliest, `best`) that takes turns is the
/// smear of one mode that drifted: the record is undecided (the drift's evidence joins
/// `evidence`). None when there is no pair, or it rings together, or the test does not run.
fn drift_smear(
    modal: &ModalResult,
    signals: Option<StructureSignals<'_>>,
    best: &Option<Candidate>,
    usable: &[Mode],
    lone: &Mode,
    evidence: &mut Vec<Evidence>,
    c: &DetectionCriteria,
) -> Option<TmdDecision> {
    let b = best.as_ref()?;
    let (lo_m, hi_m) = (&usable[b.low], &usable[b.high]);
    let (e, drifts) = drift_evidence(modal, signals, lo_m, hi_m, c)?;
    if !drifts {
        return None;
    }
    evidence.push(e);
    Some(drifting_pair(
        (lo_m.frequency_hz, hi_m.frequency_hz),
        "",
        &format!(
            "; the mode at {:.2} Hz, damped at {:.1} %, may be its smear",
            lone.frequency_hz,
            100.0 * lone.damping_ratio.unwrap_or(0.0)
        ),
        evidence.clone(),
    ))
}

/// The undecided decision on a pair (`pair_hz`; `origin` says where it came from, `tail`
/// ends the reason) whose two modes take turns in the record: one mode that drifted.
fn drifting_pair(
    pair_hz: (f64, f64),
    origin: &str,
    tail: &str,
    evidence: Vec<Evidence>,
) -> TmdDecision {
    TmdDecision {
        pair_hz: Some(pair_hz),
        ..TmdDecision::undecided(
            format!(
                "the modes drift: the pair {:.2} / {:.2} Hz{origin} takes turns in the record \
                 instead of ringing together, as one mode does {DRIFT_REASON}{tail}",
                pair_hz.0, pair_hz.1
            ),
            evidence,
        )
    }
}

/// The `drift` test of a pair (see [`crate::drift`]) on a record read as ambient or as a
/// free decay (whose threshold is `drift_min_turn_free_decay_np`): its evidence, and whether
/// the two modes take turns (one mode that drifted), or None where the test does not run.
fn drift_evidence(
    modal: &ModalResult,
    signals: Option<StructureSignals<'_>>,
    lo_m: &Mode,
    hi_m: &Mode,
    c: &DetectionCriteria,
) -> Option<(Evidence, bool)> {
    let dr = signals
        .filter(|_| modal.excitation != Excitation::Auto)
        .and_then(|s| {
            pair_drift(
                s,
                lo_m.frequency_hz,
                hi_m.frequency_hz,
                c.drift_min_segments,
            )
        })?;
    let min_turn_np = match modal.excitation {
        Excitation::FreeDecay => c.drift_min_turn_free_decay_np,
        _ => c.drift_min_turn_np,
    };
    let drifts = dr.p_value <= c.drift_max_p_value && dr.turn_np >= min_turn_np;
    let e = Evidence {
        test: "drift",
        llr: 0.0,
        says: format!(
            "over {} segments of {:.1} s, ln(P₋/P₊) follows the clock with R² {:.2} (tail \
             probability {:.1e}), swinging {:.1} nepers, turning {:.1}{}",
            dr.segments,
            dr.segment_s,
            dr.r_squared,
            dr.p_value,
            dr.swing_np,
            dr.turn_np,
            if drifts {
                ": the two modes take turns, one mode that drifted"
            } else {
                ": they ring together"
            }
        ),
    };
    Some((e, drifts))
}

/// Why drifting modes leave the modal test undecided (the tail of both drift reasons).
const DRIFT_REASON: &str = "whose frequency changes during the record (a mass on the span); \
     the modes are not an LTI system's, so the modal test cannot decide (give --f0-hz, or \
     --trace on the model's clock)";

/// Three or more modes within `comb_ratio` of each other sharing one shape (MAC ≥
/// `comb_mac` with the first; with one station, frequency alone) are one mode whose
/// frequency moved during the record: a TMD makes a pair, never a comb.
fn drifting_comb(modes: &[Mode], stations: usize, c: &DetectionCriteria) -> Option<String> {
    for (i, a) in modes.iter().enumerate() {
        let same: Vec<&Mode> = modes[i..]
            .iter()
            .filter(|b| b.frequency_hz <= a.frequency_hz * c.comb_ratio)
            .filter(|b| stations < 2 || mac(&a.shape_c64(), &b.shape_c64()) >= c.comb_mac)
            .collect();
        if same.len() >= 3 {
            return Some(
                same.iter()
                    .map(|m| format!("{:.2}", m.frequency_hz))
                    .collect::<Vec<_>>()
                    .join(", ")
                    + " Hz",
            );
        }
    }
    None
}

/// The merged-pair test ([`merged_test`]): the fit and its evidence (the statistic scaled
/// and clamped; 0 when the shapes differ).
#[derive(Clone, Copy)]
struct MergedTest {
    fit: MergedPairFit,
    llr: f64,
    /// The segment length of the finer spectrum it was fitted on, s (None: the record's
    /// own spectrum).
    finer_segment_s: Option<f64>,
}

/// The merged-pair test about the lone mode `m` of `modes`, over the lines between its
/// neighbouring modes; on a free decay seen by two or more stations every line weighs
/// `merged_decay_degrees` (one station: 1).
fn merged_test(
    s: &SingularSpectrum,
    excitation: Excitation,
    band_hz: (f64, f64),
    modes: &[Mode],
    m: &Mode,
    stations: usize,
    c: &DetectionCriteria,
) -> Result<MergedTest, Decline> {
    let f_hz = m.frequency_hz;
    let (below, above) =
        band_short_of_neighbours(f_hz, modes.iter().map(|u| u.frequency_hz), band_hz);
    let degrees = (excitation == Excitation::FreeDecay).then(|| c.decay_line_degrees(stations));
    let xi = m.damping_ratio.unwrap_or(0.01);
    let fit = fit_merged_pair(s, f_hz, xi, (below, above), stations, degrees, c)?;
    Ok(MergedTest {
        fit,
        llr: c.merged_llr(&fit),
        finer_segment_s: None,
    })
}

/// The merged-pair test about the lone mode `m` of a stationary record on spectra of its
/// `signals` with segments 2, 4, … (up to `c.merged_finer_max_factor`) times those of
/// `display`, each averaging at least `c.merged_finer_min_segments` half-overlapping
/// segments: the first that does not decline [`Decline::NarrowPeak`], else the last
/// decline. None when no finer spectrum fits in the record (or the first cannot be formed).
fn finer_merged_test(
    display: &SingularSpectrum,
    signals: StructureSignals<'_>,
    band_hz: (f64, f64),
    modes: &[Mode],
    m: &Mode,
    stations: usize,
    c: &DetectionCriteria,
) -> Option<Result<MergedTest, Decline>> {
    let n = signals.channels.first().map_or(0, |x| x.len());
    let fs = signals.fs_hz;
    // The display spectrum's segment, 1 / its resolution, in the signals' samples (the
    // modal analysis may have decimated its channels).
    let base = (fs / display.resolution_hz).round() as usize;
    let mut last = None;
    let mut factor = 2;
    while factor <= c.merged_finer_max_factor {
        let nperseg = base * factor;
        if n < (c.merged_finer_min_segments + 1) * nperseg / 2 {
            break;
        }
        let Ok(spectrum) = spanlab_modal::fdd::singular_spectrum(
            signals.channels,
            fs,
            &spanlab_modal::FddOptions {
                segment_s: Some(nperseg as f64 / fs),
                ..spanlab_modal::FddOptions::default()
            },
            // The segment is `segment_s`'s; the plan only pads and spreads the averages.
            spanlab_modal::fdd::SpectrumPlan {
                segments: c.merged_finer_min_segments,
                longest: None,
                padding: 1,
                max_segments: Some(spanlab_modal::fdd::DISPLAY_MAX_SEGMENTS),
                smooth_band_hz: None,
            },
        ) else {
            break;
        };
        let t = merged_test(
            &spectrum,
            Excitation::Ambient,
            band_hz,
            modes,
            m,
            stations,
            c,
        );
        if !matches!(t, Err(Decline::NarrowPeak)) {
            return Some(t.map(|t| MergedTest {
                finer_segment_s: Some(nperseg as f64 / fs),
                ..t
            }));
        }
        last = Some(t);
        factor *= 2;
    }
    last
}

fn detect_on_modes(
    modal: &ModalResult,
    signals: Option<StructureSignals<'_>>,
    stations: usize,
    prior: Option<F0Prior>,
    c: &DetectionCriteria,
) -> TmdDecision {
    // A mode at the band's top edge is the edge's: the record's content falls off a cliff
    // just above it (an anti-alias filter's corner), which SSI fits with a pole.
    let edge_hz = modal.band_hz.1 * (1.0 - c.band_edge_fraction);
    let usable: Vec<Mode> = modal
        .modes
        .iter()
        .filter(|m| m.damping_ratio.is_some_and(|x| x > 0.0))
        .filter(|m| m.frequency_hz <= edge_hz)
        .cloned()
        .collect();
    if usable.is_empty() {
        let (reason, says) = if modal.modes.is_empty() {
            (
                "no modes identified: the record is too short or too noisy for a decision".into(),
                "no stable poles".into(),
            )
        } else {
            (
                format!(
                    "no usable modes: the {} identified are undamped or at the band's top edge \
                     (above {edge_hz:.1} Hz, where a filter's corner makes poles)",
                    modal.modes.len()
                ),
                format!("{} modes, none usable", modal.modes.len()),
            )
        };
        return TmdDecision::undecided(
            reason,
            vec![Evidence {
                test: "modes",
                llr: 0.0,
                says,
            }],
        );
    }
    if let Some(comb) = drifting_comb(&usable, stations, c) {
        return TmdDecision::undecided(
            format!("the modes drift: {comb} share one shape, as a mode does {DRIFT_REASON}"),
            vec![Evidence {
                test: "modes",
                llr: 0.0,
                says: format!("{} modes; a comb of one shape: {comb}", usable.len()),
            }],
        );
    }
    let mut best: Option<Candidate> = None;
    for i in 0..usable.len() {
        for j in i + 1..usable.len() {
            if let Some(cand) = candidate(modal, &usable, (i, j), stations, prior, c)
                && best.as_ref().is_none_or(|b| cand.llr > b.llr)
            {
                best = Some(cand);
            }
        }
    }
    // The lone-mode alternative: the most damped mode (near the prior, with one) read as a
    // merged pair.
    let near_prior =
        |f_hz: f64| prior.is_none_or(|p| (f_hz / p.f0_hz - 1.0).abs() <= 3.0 * p.tolerance);
    // Blind, among the modes up to `lone_max_over_lowest` times the lowest: a TMD damps the
    // mode it is tuned to, the span's fundamental or one close to it, and a heavily damped
    // pole far above the lowest mode is, on the development draw, mostly SSI splitting a
    // strong higher mode's response. (A spurious damped pole below the fundamental caps the
    // search at 1.5 times itself, and is then the most damped mode, as it was before the
    // rule: 5 of seeds 1-4's 7,604 records with modes had one, below 2 Hz. Taking the
    // lowest among modes damped as natural ones instead let the higher damped poles back in
    // where the lowest mode is a TMD's merged one: tried, one TMD lost, one false alarm more.)
    let lowest_hz = usable
        .iter()
        .map(|m| m.frequency_hz)
        .fold(f64::INFINITY, f64::min);
    let low_enough = |f_hz: f64| prior.is_some() || f_hz <= c.lone_max_over_lowest * lowest_hz;
    let lone = usable
        .iter()
        .filter(|m| near_prior(m.frequency_hz) && low_enough(m.frequency_hz))
        .max_by(|a, b| {
            a.damping_ratio
                .unwrap_or(0.0)
                .total_cmp(&b.damping_ratio.unwrap_or(0.0))
        });
    let lone_damping_llr = lone.map(|m| c.damping_llr(m.damping_ratio.unwrap_or(0.0)));
    // The lone mode's spectrum: one mode, or a pair merged into one peak? Not fitted when
    // the likeliest pair wins whatever it says. (Fitting it about every mode, and about the
    // strongest peak no mode explains, was tried on the development draw: it found as many
    // TMDs on the wrong mode as on the right one, and called more bare spans TMDs.)
    // The lone mode's evidence without its spectrum: its damping, capped at 0, and (with two
    // stations or more and other modes beside it) its damping against its own structure's
    // (`relative-damping`), less the penalty.
    let relative = lone
        .filter(|_| stations >= c.relative_damping_min_stations)
        .and_then(|m| {
            let k = usable.iter().position(|u| std::ptr::eq(u, m))?;
            let (others_xi, count) = other_modes_damping(&usable, (k, k), c)?;
            let xi = m.damping_ratio?;
            Some(RelativeDamping {
                llr: c.relative_damping_llr(xi, others_xi),
                xi,
                others_xi,
                count,
            })
        });
    // The `single-mode` evidence: the damping term capped at 0, less the penalty.
    let single_llr = lone_damping_llr.map(|l| l.min(0.0) - c.single_mode_penalty);
    let lone_base = single_llr.map(|l| l + relative.map_or(0.0, |r| r.llr));
    let lone_xi = lone.and_then(|m| m.damping_ratio).unwrap_or(0.0);
    let ceiling_best = if stations >= 2 {
        c.ceiling_llr(lone_xi)
    } else {
        0.0
    };
    let lone_best = lone_base.map(|l| l + ceiling_best + c.merged_llr_limit);
    let pair_wins_anyway = best
        .as_ref()
        .is_some_and(|b| lone_best.is_none_or(|l| b.llr >= l));
    // An ambient record's Welch spectrum; a free decay's whole-record DFT, whose lines are
    // its impulse response's shape (a Welch average of a transient smears it).
    let merged_spectrum = match modal.excitation {
        Excitation::Ambient => Some(&modal.spectrum),
        Excitation::FreeDecay => modal.decay_spectrum.as_ref(),
        Excitation::Auto => None,
    };
    let attempt = lone
        .zip(merged_spectrum)
        .filter(|_| !pair_wins_anyway)
        .map(|(m, spectrum)| {
            merged_test(
                spectrum,
                modal.excitation,
                modal.band_hz,
                &usable,
                m,
                stations,
                c,
            )
        });
    // A stationary record's display spectrum averages many short segments; a lone mode's
    // peak narrower than its cells is fitted again on longer segments.
    let attempt = match (attempt, lone, signals) {
        (Some(Err(Decline::NarrowPeak)), Some(m), Some(sig))
            if modal.excitation == Excitation::Ambient && stations >= 2 =>
        {
            Some(
                finer_merged_test(&modal.spectrum, sig, modal.band_hz, &usable, m, stations, c)
                    .unwrap_or(Err(Decline::NarrowPeak)),
            )
        }
        (a, ..) => a,
    };
    let tested = attempt.and_then(Result::ok);
    // Why the test declined, when it ran and did.
    let declined = attempt.and_then(Result::err);
    let merged = tested.map(|t| t.fit);
    let merged_llr = tested.map(|t| t.llr);
    // With two stations or more, a lone mode whose band keeps one shape and that is damped
    // beyond what natural modes are is a pair merged into one mode. One shape: at the
    // fitted pair's modes or at the mode's own half-power points, f(1 ∓ ξ) (a rough fit's
    // modes may sit off the peak, where the noise's vectors turn).
    let inside = lone.is_some_and(|m| m.frequency_hz * c.merged_band_ratio <= modal.band_hz.1);
    let half_power_mac = lone.zip(merged_spectrum).and_then(|(m, sp)| {
        let f_hz = m.frequency_hz;
        Some(mac(
            sp.first_vector_near(f_hz * (1.0 - lone_xi))?,
            sp.first_vector_near(f_hz * (1.0 + lone_xi))?,
        ))
    });
    let fit_mac = merged.and_then(|f| f.mac);
    let one_shape_mac = fit_mac
        .map(|m| half_power_mac.map_or(m, |h| m.max(h)))
        .filter(|&m| inside && stations >= 2 && m >= c.merged_min_mac);
    // The fit declined (too few lines across the peak; a best-fitting structure + TMD with
    // an overdamped root, which gives no pair to estimate from; or the single mode's fit
    // failed, which on the development draw happens on broad, damped peaks, 78 of seed 1's
    // records): a mode damped beyond the (higher) unfitted ceiling gets the term; no shape
    // check, its half-power MAC is only reported.
    let unfit = declined;
    let unfitted_mac = half_power_mac.filter(|_| {
        unfit.is_some()
            && inside
            && stations >= 2
            && lone_xi > c.unfitted_ceiling_factor * c.natural_damping_ceiling
    });
    let ceiling_llr = one_shape_mac
        .or(unfitted_mac)
        .map(|_| c.ceiling_llr(lone_xi));
    let lone_llr = lone_base.map(|l| l + ceiling_llr.unwrap_or(0.0) + merged_llr.unwrap_or(0.0));
    let modes_says = format!(
        "{} modes: {}",
        usable.len(),
        usable
            .iter()
            .map(|m| format!(
                "{:.2} Hz ({:.2} %)",
                m.frequency_hz,
                100.0 * m.damping_ratio.unwrap_or(0.0)
            ))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let mut evidence = vec![Evidence {
        test: "modes",
        llr: 0.0,
        says: modes_says,
    }];
    let pair_wins = match (&best, lone_llr) {
        (Some(b), Some(l)) => b.llr >= l,
        (Some(_), None) => true,
        _ => false,
    };
    if !pair_wins {
        let Some(m) = lone else {
            evidence.push(Evidence {
                test: "single-mode",
                llr: -c.single_mode_penalty,
                says: "no identified mode near the prior's f0".into(),
            });
            return TmdDecision {
                present: false,
                probability: c.probability(-c.single_mode_penalty, stations),
                verdict: Verdict::NoTmd,
                reason: "no identified mode near the prior's f0 and no pair straddling it".into(),
                log_likelihood_ratio: -c.single_mode_penalty,
                merged_pair: merged,
                ..TmdDecision::undecided(String::new(), evidence)
            };
        };
        let llr = lone_llr.unwrap_or(-10.0);
        let damped = lone_damping_llr.is_some_and(|l| l > 0.0);
        evidence.push(Evidence {
            test: "single-mode",
            // The lone mode's own share (the relative damping's term apart, below).
            llr: single_llr.unwrap_or(llr),
            says: format!(
                "no pair; the most damped mode, {:.2} Hz at {:.2} %, read as a merged pair{}",
                m.frequency_hz,
                100.0 * m.damping_ratio.unwrap_or(0.0),
                match (declined, merged_spectrum) {
                    (Some(d), _) => format!("; its spectrum not fitted: {}", d.text()),
                    (None, None) => "; its spectrum not fitted: no stationary or free-decay \
                                     spectrum"
                        .into(),
                    _ => String::new(),
                }
            ),
        });
        if let Some(r) = relative {
            evidence.push(Evidence {
                test: "relative-damping",
                llr: r.llr,
                says: format!(
                    "damped at {:.2} %, {:.1} times its structure's other modes (median {:.2} % \
                     over {} mode{}), {} natural modes' spread of {:.1} times",
                    100.0 * r.xi,
                    r.ratio(),
                    100.0 * r.others_xi,
                    r.count,
                    if r.count == 1 { "" } else { "s" },
                    if r.llr > 0.0 { "beyond" } else { "within" },
                    c.relative_damping_ceiling
                ),
            });
        }
        if let (Some(t), Some(fit_mac)) = (ceiling_llr, fit_mac) {
            let half_power = half_power_mac.map_or(String::new(), |h| {
                format!("at its half-power points {h:.3}, ")
            });
            evidence.push(Evidence {
                test: "damping-ceiling",
                llr: t,
                says: format!(
                    "one shape across the mode's band (MAC {half_power}at the fitted pair's \
                     modes {fit_mac:.3}); damped at {:.2} %, {} natural modes' ceiling of {:.1} %",
                    100.0 * lone_xi,
                    if t > 0.0 { "beyond" } else { "within" },
                    100.0 * c.natural_damping_ceiling
                ),
            });
        }
        if let (Some(t), Some(h)) = (ceiling_llr, unfitted_mac) {
            evidence.push(Evidence {
                test: "damping-ceiling",
                llr: t,
                says: format!(
                    "no spectrum fit ({}), so no shape check (MAC at the mode's half-power \
                     points {h:.3}); damped at {:.2} %, beyond the ceiling without a fit of {:.1} %",
                    unfit.map_or("", |d| d.text()),
                    100.0 * lone_xi,
                    100.0 * c.unfitted_ceiling_factor * c.natural_damping_ceiling
                ),
            });
        }
        let centre_hz = m.frequency_hz;
        if let Some(MergedTest {
            fit: f,
            llr: t,
            finer_segment_s,
        }) = tested
        {
            evidence.push(Evidence {
                test: "merged-pair",
                llr: t,
                says: format!(
                    "the spectrum about {centre_hz:.2} Hz{} over {} lines (Gamma shape {:.1}): a merged pair (f_s {:.2} Hz, \
                     f_t {:.2} Hz, μ {:.4}, ξ_t {:.1} %) fits better than one mode ({:.2} Hz, \
                     {:.2} %) by {:.1} in log-likelihood less the Schwarz penalty{}",
                    finer_segment_s.map_or(String::new(), |s| format!(
                        " (on {s:.0} s segments: the record's spectrum is too coarse for its peak)"
                    )),
                    f.lines,
                    f.degrees,
                    f.sys.f_structure_hz,
                    f.sys.f_tmd_hz,
                    f.sys.mass_ratio,
                    100.0 * f.sys.tmd_damping_ratio,
                    f.single_hz,
                    100.0 * f.single_damping,
                    f.statistic,
                    match f.mac {
                        Some(mac) if mac < c.merged_min_mac => format!(
                            "; ignored: the shapes at the pair's modes differ (MAC {mac:.2})"
                        ),
                        Some(mac) => format!("; one shape at its modes (MAC {mac:.3})"),
                        None => String::new(),
                    }
                ),
            });
        }
        // The lone mode decides by the unfitted ceiling, or by its fit (either ceiling or
        // its spectrum)…
        let p = c.probability(llr, stations);
        let by_relative = relative.is_some_and(|r| r.llr > 0.0);
        let decides = p >= 0.5 && (unfitted_mac.is_some() || tested.is_some() || by_relative);
        // …unless a pair beside it takes turns: then it is the drift's smear.
        if decides && let Some(d) = drift_smear(modal, signals, &best, &usable, m, &mut evidence, c)
        {
            return TmdDecision {
                merged_pair: merged,
                ..d
            };
        }
        if decides && (unfitted_mac.is_some() || (by_relative && tested.is_none())) {
            // Decided by the unfitted ceiling, else by the relative damping.
            let beyond = match relative {
                Some(r) if unfitted_mac.is_none() => {
                    format!("{:.1} times its structure's other modes", r.ratio())
                }
                _ => "beyond natural modes and the ceiling without a fit".to_string(),
            };
            return TmdDecision {
                present: true,
                probability: p,
                verdict: Verdict::TuningUnknown,
                reason: format!(
                    "no identified pair makes a TMD; the mode at {centre_hz:.2} Hz is damped at \
                     {:.1} %, {beyond}: a merged pair, whose spectrum the merged-pair test could \
                     not fit ({}), so the TMD's frequency, mass and damping are not identified",
                    100.0 * lone_xi,
                    unfit.map_or("no stationary or free-decay spectrum", |d| d.text())
                ),
                log_likelihood_ratio: llr,
                ..TmdDecision::undecided(String::new(), evidence)
            };
        }
        if let Some(MergedTest { fit: f, llr: t, .. }) = tested
            && p >= 0.5
            && let Some(poles) = f.sys.poles()
        {
            // The intervals are drawn about the fitted pair's modes with the lone mode's
            // spreads.
            let pseudo = |f_hz: f64, xi: f64| Mode {
                frequency_hz: f_hz,
                damping_ratio: Some(xi),
                ..m.clone()
            };
            let (lo_m, hi_m) = (
                pseudo(poles.f_low_hz, poles.xi_low),
                pseudo(poles.f_high_hz, poles.xi_high),
            );
            // A merged pair rings together as an identified one does; the smear of one
            // mode that a mass on the span pulls down and lets back takes turns at the
            // fitted pair's two frequencies.
            if let Some((e, drifts)) = drift_evidence(modal, signals, &lo_m, &hi_m, c) {
                evidence.push(e);
                if drifts {
                    return TmdDecision {
                        mac: f.mac,
                        merged_pair: merged,
                        ..drifting_pair(
                            (poles.f_low_hz, poles.f_high_hz),
                            &format!(" fitted about the mode at {centre_hz:.2} Hz"),
                            "",
                            evidence,
                        )
                    };
                }
            }
            // What the mode's damping said: beyond natural modes' ceiling (with one shape
            // across its band), and/or beyond its structure's other modes.
            let mut said = Vec::new();
            if ceiling_llr.is_some_and(|x| x > 0.0) {
                said.push("beyond natural modes, with one shape across its band".to_string());
            }
            if let Some(r) = relative.filter(|r| r.llr > 0.0) {
                said.push(format!(
                    "{:.1} times its structure's other modes",
                    r.ratio()
                ));
            }
            let damped_at = format!("damped at {:.1} %", 100.0 * lone_xi);
            let damping_says =
                (!said.is_empty()).then(|| format!("{damped_at}, {}", said.join(", and ")));
            let reason = if t > 0.0 {
                format!(
                    "no identified pair makes a TMD; the spectrum about {centre_hz:.2} Hz fits a \
                         pair {:.2} / {:.2} Hz (merged, or one branch unresolved){}, which",
                    poles.f_low_hz,
                    poles.f_high_hz,
                    damping_says.map_or(String::new(), |d| format!(", and the mode is {d}"))
                )
            } else {
                format!(
                    "no identified pair makes a TMD; the mode at {centre_hz:.2} Hz is {}: a \
                         merged pair; the pair fitted about it, {:.2} / {:.2} Hz (rough: one \
                         mode fits the spectrum as well),",
                    damping_says.unwrap_or(damped_at),
                    poles.f_low_hz,
                    poles.f_high_hz
                )
            };
            return TmdDecision {
                pair_hz: Some((poles.f_low_hz, poles.f_high_hz)),
                mac: f.mac,
                merged_pair: merged,
                // The fit's f_s, not the prior's: the intervals invert blind.
                ..tmd_found(f.sys, (&lo_m, &hi_m), p, llr, reason, evidence, None, c)
            };
        }
        return TmdDecision {
            present: false,
            probability: c.probability(llr, stations),
            verdict: Verdict::NoTmd,
            reason: if damped {
                format!(
                    "no TMD pair; one mode, {:.2} Hz, is damped at {:.1} %, beyond natural \
                     damping: a pair merged into one mode cannot be excluded",
                    m.frequency_hz,
                    100.0 * m.damping_ratio.unwrap_or(0.0)
                )
            } else {
                "no pair of modes with a common shape, a physical TMD inversion and the \
                 two-DOF spectrum; modes damped as natural ones"
                    .into()
            },
            log_likelihood_ratio: llr,
            mac: best.as_ref().and_then(|b| b.mac),
            pair_hz: best
                .as_ref()
                .map(|b| (usable[b.low].frequency_hz, usable[b.high].frequency_hz)),
            merged_pair: merged,
            ..TmdDecision::undecided(String::new(), evidence)
        };
    }
    let b = best.expect("a pair wins");
    evidence.extend(b.evidence.iter().cloned());
    let p = c.probability(b.llr, stations);
    let present = p >= 0.5;
    let (lo_m, hi_m) = (&usable[b.low], &usable[b.high]);
    let pair_hz = Some((lo_m.frequency_hz, hi_m.frequency_hz));
    if !present {
        return TmdDecision {
            present,
            probability: p,
            verdict: Verdict::NoTmd,
            reason: format!(
                "the likeliest pair, {:.2} and {:.2} Hz, is better explained without a TMD",
                lo_m.frequency_hz, hi_m.frequency_hz
            ),
            log_likelihood_ratio: b.llr,
            pair_hz,
            mac: b.mac,
            merged_pair: merged,
            ..TmdDecision::undecided(String::new(), evidence)
        };
    }
    // A pair must ring together (a structure + TMD is time-invariant); one mode pulled down
    // and let back by a mass on the span takes turns at the two frequencies.
    if let Some((e, drifts)) = drift_evidence(modal, signals, lo_m, hi_m, c) {
        evidence.push(e);
        if drifts {
            return TmdDecision {
                mac: b.mac,
                merged_pair: merged,
                ..drifting_pair((lo_m.frequency_hz, hi_m.frequency_hz), "", "", evidence)
            };
        }
    }
    let reason = format!(
        "pair {:.2} / {:.2} Hz",
        lo_m.frequency_hz, hi_m.frequency_hz
    );
    TmdDecision {
        pair_hz,
        mac: b.mac,
        merged_pair: merged,
        ..tmd_found(b.sys, (lo_m, hi_m), p, b.llr, reason, evidence, prior, c)
    }
}

/// The verdict on a found TMD `s`: detuned when f_t / f_opt is off by more than
/// `c.tuning_tolerance`, else under- or over-damped outside `c.damping_band` of ξ_t / ξ_opt,
/// else well tuned.
pub(crate) fn verdict_of(s: &TwoDof, c: &DetectionCriteria) -> Verdict {
    let q = s.tuning_ratio();
    let d = s.damping_over_optimal();
    if q < 1.0 - c.tuning_tolerance {
        Verdict::DetunedLow
    } else if q > 1.0 + c.tuning_tolerance {
        Verdict::DetunedHigh
    } else if d < c.damping_band.0 {
        Verdict::UnderDamped
    } else if d > c.damping_band.1 {
        Verdict::OverDamped
    } else {
        Verdict::WellTuned
    }
}

/// The decision "TMD present" for the fitted structure + TMD `s`, its 90 % intervals drawn
/// about the two modes `(lo_m, hi_m)`; `reason` names where the pair came from.
#[allow(clippy::too_many_arguments)]
fn tmd_found(
    s: TwoDof,
    (lo_m, hi_m): (&Mode, &Mode),
    probability: f64,
    llr: f64,
    reason: String,
    evidence: Vec<Evidence>,
    prior: Option<F0Prior>,
    c: &DetectionCriteria,
) -> TmdDecision {
    let iv = intervals(lo_m, hi_m, s.structure_damping_ratio, prior, c);
    let q = s.tuning_ratio();
    let d = s.damping_over_optimal();
    let verdict = verdict_of(&s, c);
    let (f_opt, xi_opt) = den_hartog(s.mass_ratio);
    TmdDecision {
        present: true,
        probability,
        verdict,
        reason: format!(
            "{reason} inverts to f_s {:.2} Hz and a TMD at {:.2} Hz (f_opt {:.2} Hz), μ {:.3}, ξ_t {:.1} % (ξ_opt {:.1} %)",
            s.f_structure_hz,
            s.f_tmd_hz,
            f_opt * s.f_structure_hz,
            s.mass_ratio,
            100.0 * s.tmd_damping_ratio,
            100.0 * xi_opt
        ),
        log_likelihood_ratio: llr,
        f_structure_hz: Some(estimate(s.f_structure_hz, iv[0])),
        f_tmd_hz: Some(estimate(s.f_tmd_hz, iv[1])),
        modal_mass_ratio: Some(estimate(s.mass_ratio, iv[2])),
        tmd_damping_ratio: Some(estimate(s.tmd_damping_ratio, iv[3])),
        tuning_ratio: Some(estimate(q, iv[4])),
        damping_over_optimal: Some(estimate(d, iv[5])),
        structure_damping_ratio: Some(s.structure_damping_ratio),
        ..TmdDecision::undecided(String::new(), evidence)
    }
}

#[cfg(test)]
mod tests {
    /// The relative damping: nothing within 4 times the other modes' median (USC footbridge
    /// A's 17.26 Hz mode sits at 2.9 times), beyond it ((ln(r / 4)) / 0.15)², capped at 3;
    /// the calibrations keep a lone damped mode without more evidence under one half and
    /// share the decision threshold.
    #[test]
    fn the_relative_damping_speaks_only_beyond_natural_modes_spread() {
        let c = super::DetectionCriteria::default();
        assert_eq!(c.relative_damping_llr(0.0199, 0.0068), 0.0);
        assert_eq!(c.relative_damping_llr(0.002, 0.01), 0.0);
        assert_eq!(c.relative_damping_llr(0.039, 0.01), 0.0);
        let by_hand = ((4.4f64 / 4.0).ln() / 0.15).powi(2);
        assert!((c.relative_damping_llr(0.044, 0.01) - by_hand).abs() < 1e-12);
        assert_eq!(c.relative_damping_llr(0.08, 0.01), 3.0);
        // A lone damped mode with nothing more (the single-mode cap) stays under one half
        // with either calibration, and both call a TMD from the same LLR on.
        for stations in [1, 2, 3] {
            assert!(c.probability(-c.single_mode_penalty, stations) < 0.5);
        }
        let threshold = |stations| {
            let (a, b) = c.calibration(stations);
            -b / a
        };
        assert!((threshold(1) - threshold(2)).abs() < 1e-3);
    }

    /// The four cases of the PSD split's evidence: beside the modes, a split that does not
    /// straddle the prior counts nothing, any other for a TMD only; alone, a split for a TMD
    /// (straddling, or the tail's without peaks) by its log-odds, anything else at −3.
    #[test]
    fn the_psd_split_speaks_for_a_tmd_beside_the_modes_and_both_ways_alone() {
        use super::psd_split_llr as f;
        assert_eq!(f(2.5, false, Some(false), 3.0), 0.0);
        assert_eq!(f(2.5, false, Some(true), 3.0), 2.5);
        assert_eq!(f(-2.0, false, Some(true), 3.0), 0.0);
        assert_eq!(f(1.5, false, None, 3.0), 1.5);
        assert_eq!(f(2.5, true, Some(true), 3.0), 2.5);
        assert_eq!(f(1.5, true, None, 3.0), 1.5);
        assert_eq!(f(2.5, true, Some(false), 3.0), -3.0);
        assert_eq!(f(-0.4, true, Some(true), 3.0), -3.0);
        assert_eq!(f(-0.4, true, None, 3.0), -3.0);
    }

    /// The damping test never reads a mode damped less than natural modes as more like a
    /// pair: non-decreasing in ξ up to the pair's median (a brute scan of the log-normals'
    /// ratio, computed here from their densities), its least value at the closed form's
    /// point, and an undamped line as unlike a pair as the least.
    #[test]
    fn the_damping_test_rises_with_damping_below_the_pair_median() {
        let c = super::DetectionCriteria::default();
        let raw = |xi: f64| {
            let ln_n = |m: f64, s: f64| {
                -(xi * s * (2.0 * std::f64::consts::PI).sqrt()).ln()
                    - (xi / m).ln().powi(2) / (2.0 * s * s)
            };
            ln_n(c.pair_damping_median, c.pair_damping_sigma)
                - ln_n(c.natural_damping_median, c.natural_damping_sigma)
        };
        // The raw ratio turns up below its least point (2.08 at 0.01 %, -2.49 at 0.2 %).
        let grid: Vec<f64> = (0..400).map(|k| 1e-5 * 1.02f64.powi(k)).collect();
        let (arg, least) = grid
            .iter()
            .map(|&x| (x, raw(x)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("grid");
        assert!(raw(1e-4) > 0.0 && least < -2.0, "{least}");
        assert!((arg / c.least_damping_llr_at() - 1.0).abs() < 0.02, "{arg}");
        let held: Vec<f64> = grid
            .iter()
            .filter(|&&x| x <= c.pair_damping_median)
            .map(|&x| c.damping_llr(x))
            .collect();
        assert!(held.windows(2).all(|w| w[1] >= w[0] - 1e-12));
        assert!(
            (c.damping_llr(0.0) - least).abs() < 1e-3,
            "{}",
            c.damping_llr(0.0)
        );
        // Above the least point the test is the log-normals' ratio, unchanged.
        assert!((c.damping_llr(0.02) - raw(0.02)).abs() < 1e-9);
    }

    use super::*;
    use spanlab_modal::C64;
    use std::f64::consts::PI;

    /// A two-station spectrum whose s₁ is `power` and s₂ a flat floor 60 dB under its peak.
    fn spectrum(freqs_hz: Vec<f64>, power: Vec<f64>) -> SingularSpectrum {
        let peak = power.iter().cloned().fold(0.0, f64::max);
        let n = freqs_hz.len();
        SingularSpectrum {
            resolution_hz: freqs_hz[1] - freqs_hz[0],
            freqs_hz,
            values: vec![power, vec![1e-6 * peak; n]],
            first_vectors: vec![vec![C64::new(1.0, 0.0); 2]; n],
            nperseg: n,
            padding: 1,
            segments: 1,
            effective_segments: 1.0,
        }
    }

    /// The trough tests' case: a structure + TMD (10 Hz, μ 0.05, f_t 9.5 Hz, both damped at
    /// 1 %), its pair, `lines` lines 0.005 Hz apart from `from_hz`, its structure's |A|², and
    /// two natural modes at the pair's poles with the same peaks, their powers added.
    fn trough_case(
        lines: usize,
        from_hz: f64,
    ) -> (TwoDof, PairPoles, Vec<f64>, Vec<f64>, Vec<f64>) {
        let sys = TwoDof {
            f_structure_hz: 10.0,
            structure_damping_ratio: 0.01,
            f_tmd_hz: 9.5,
            tmd_damping_ratio: 0.01,
            mass_ratio: 0.05,
        };
        let poles = sys.poles().expect("an underdamped pair");
        let freqs: Vec<f64> = (0..lines).map(|k| from_hz + 0.005 * k as f64).collect();
        let tmd: Vec<f64> = freqs
            .iter()
            .map(|&f| structure_accelerance(&sys, f).powi(2))
            .collect();
        let sdof = |f: f64, fn_hz: f64, xi: f64| {
            let r = f / fn_hz;
            r.powi(4) / ((1.0 - r * r).powi(2) + (2.0 * xi * r).powi(2))
        };
        let peak = |f: f64| structure_accelerance(&sys, f).powi(2);
        let (lo, hi) = (
            peak(poles.f_low_hz) / sdof(poles.f_low_hz, poles.f_low_hz, poles.xi_low),
            peak(poles.f_high_hz) / sdof(poles.f_high_hz, poles.f_high_hz, poles.xi_high),
        );
        let two_modes: Vec<f64> = freqs
            .iter()
            .map(|&f| {
                lo * sdof(f, poles.f_low_hz, poles.xi_low)
                    + hi * sdof(f, poles.f_high_hz, poles.xi_high)
            })
            .collect();
        (sys, poles, freqs, tmd, two_modes)
    }

    /// The anti-resonance test against closed forms: the structure + TMD's own accelerance
    /// (DESIGN.md §3) passes it; two natural modes at the same poles, each the squared
    /// accelerance of a single-degree-of-freedom mode with its peak matched and their powers
    /// added (independent forces), dip far less between the peaks and fail it. Here, with
    /// ξ_t = 1 %, the pair's trough is 0.017 of its peaks in amplitude and the two modes'
    /// 0.126; at
    /// ξ_t = 3 % they are 0.096 and 0.250, and the test costs the two modes only 0.4: it
    /// tells a lightly damped TMD's deep anti-resonance best.
    #[test]
    fn a_tmd_pairs_trough_is_its_anti_resonance_and_two_modes_have_none() {
        let (sys, poles, freqs, tmd, two_modes) = trough_case(2000, 5.0);
        let c = DetectionCriteria::default();
        let all = (0.0, f64::INFINITY);
        let (t, says) = trough_llr(&spectrum(freqs.clone(), tmd), all, &[], &poles, &sys, 2, &c)
            .expect("lines between the peaks");
        assert!(t > -1e-9, "{t}: {says}");
        let (t, says) = trough_llr(&spectrum(freqs, two_modes), all, &[], &poles, &sys, 2, &c)
            .expect("lines between the peaks");
        assert!(t < -3.0, "{t}: {says}");
    }

    /// A one-station spectrum of `power` on `freqs` (0.005 Hz lines).
    fn one_station(freqs: &[f64], power: Vec<f64>) -> SingularSpectrum {
        SingularSpectrum {
            resolution_hz: 0.005,
            freqs_hz: freqs.to_vec(),
            values: vec![power],
            first_vectors: vec![vec![C64::new(1.0, 0.0)]; freqs.len()],
            nperseg: 200,
            padding: 1,
            segments: 64,
            effective_segments: 64.0,
        }
    }

    /// With one station the floor is the spectrum's noise floor (its 10th percentile over
    /// the band) and the other modes' skirts, not s₂. The pair and the two modes above, on
    /// 1–50 Hz lines over a white sensor floor 10⁻⁴ of the higher peak's power: the pair's
    /// anti-resonance passes, the two modes' shallow dip does not, and a floor 3 times their
    /// dip makes it unreadable (the test then costs nothing). A natural mode at 12 Hz as
    /// strong as the pair, whose skirt fills the pair's dip, costs the pair nothing once it
    /// is among the other modes, and does when it is left out.
    #[test]
    fn with_one_station_the_trough_is_held_against_the_noise_floor() {
        let (sys, poles, freqs, tmd, two_modes) = trough_case(9800, 1.0);
        let c = DetectionCriteria::default();
        let top = tmd.iter().cloned().fold(0.0, f64::max);
        let plus = |p: &[f64], floor: f64| p.iter().map(|v| v + floor).collect::<Vec<f64>>();
        let band = (1.0, 50.0);
        let trough = |power: Vec<f64>, others: &[(f64, f64)]| {
            trough_llr(
                &one_station(&freqs, power),
                band,
                others,
                &poles,
                &sys,
                1,
                &c,
            )
            .expect("a trough")
        };
        let (t, says) = trough(plus(&tmd, 1e-4 * top), &[]);
        assert!(t > -1e-9, "{t}: {says}");
        assert!(says.contains("the noise's"), "{says}");
        // Measured −3.35: the band's 10th percentile lies on the pair's skirts, 4.4e-4 of
        // the peaks' power, above the white floor's 1.6e-4.
        let (t, says) = trough(plus(&two_modes, 1e-4 * top), &[]);
        assert!(t < -2.0, "{t}: {says}");
        let dip = 0.126_f64.powi(2) * top;
        let (t, says) = trough(plus(&two_modes, 3.0 * dip), &[]);
        assert!(t > -0.5, "{t}: {says}");
        let neighbour = |f: f64| {
            let r = f / 12.0;
            top * 0.04_f64.powi(2) * r.powi(4) / ((1.0 - r * r).powi(2) + (0.04 * r).powi(2))
        };
        let with_mode: Vec<f64> = freqs
            .iter()
            .zip(&tmd)
            .map(|(&f, p)| p + neighbour(f) + 1e-4 * top)
            .collect();
        let (t, says) = trough(with_mode.clone(), &[(12.0, 0.02)]);
        assert!(t > -1e-9, "{t}: {says}");
        // Left out, the mode's skirt reads as a dip filled in (measured −0.50; the skirt
        // also lifts the band's 10th percentile, which softens it).
        let (t, says) = trough(with_mode, &[]);
        assert!(t < -0.25, "{t}: {says}");
    }

    #[test]
    fn the_noise_floor_is_a_quantile_of_the_bands_lines() {
        // Lines 0–60 Hz: 1, 2, 3, … in 1–50 Hz, far lower outside it (a filter's skirt).
        let freqs: Vec<f64> = (0..600).map(|k| 0.1 * k as f64).collect();
        let power: Vec<f64> = freqs
            .iter()
            .enumerate()
            .map(|(k, &f)| {
                if (1.0..=50.0).contains(&f) {
                    k as f64
                } else {
                    1e-12
                }
            })
            .collect();
        let sp = one_station(&freqs, power);
        let inside: Vec<f64> = (10..=500).map(|k| k as f64).collect();
        assert_eq!(noise_floor(&sp, (1.0, 50.0), 0.0), Some(inside[0]));
        assert_eq!(noise_floor(&sp, (1.0, 50.0), 0.1), Some(inside[49]));
        assert_eq!(noise_floor(&sp, (1.0, 50.0), 1.0), Some(inside[490]));
        assert_eq!(noise_floor(&sp, (70.0, 80.0), 0.1), None);
    }

    /// The modal damping ratios of a structure (mass 1) with a TMD (mass μ) hung on it, from
    /// the eigenvalues of the two-degree-of-freedom state matrix built from M, C and K (not
    /// from the quartic [`TwoDof::poles`] solves), ascending in frequency.
    fn state_matrix_damping(f_s_hz: f64, xi_s: f64, f_t_hz: f64, xi_t: f64, mu: f64) -> Vec<f64> {
        use nalgebra::{Matrix2, Matrix4};
        let (ws, wt) = (2.0 * PI * f_s_hz, 2.0 * PI * f_t_hz);
        let (kt, ct) = (mu * wt * wt, 2.0 * mu * xi_t * wt);
        let m = Matrix2::new(1.0, 0.0, 0.0, mu);
        let k = Matrix2::new(ws * ws + kt, -kt, -kt, kt);
        let cm = Matrix2::new(2.0 * xi_s * ws + ct, -ct, -ct, ct);
        let mi = m.try_inverse().expect("invertible mass");
        let (a, b) = (-mi * k, -mi * cm);
        let mut s = Matrix4::zeros();
        s.fixed_view_mut::<2, 2>(0, 2).fill_with_identity();
        s.fixed_view_mut::<2, 2>(2, 0).copy_from(&a);
        s.fixed_view_mut::<2, 2>(2, 2).copy_from(&b);
        let mut modes: Vec<(f64, f64)> = s
            .complex_eigenvalues()
            .iter()
            .filter(|l| l.im > 0.0)
            .map(|l| (l.norm(), -l.re / l.norm()))
            .collect();
        modes.sort_by(|x, y| x.0.total_cmp(&y.0));
        modes.into_iter().map(|(_, xi)| xi).collect()
    }

    /// The damping ceiling's premise against the two-DOF physics: a Den Hartog TMD of
    /// μ ≥ 1 % damps both modes of its pair beyond the 3 % ceiling (3.15 % at μ = 1 % on a
    /// structure damped at 0.2 %), whatever the structure's own damping in the issue's
    /// 0.2-2 % range, so the lone mode SSI makes of the merged pair is damped beyond it too;
    /// natural modes (at most 2 %) are not, and get no evidence. A μ = 0.5 % TMD's modes on a
    /// lightly damped structure (0.2 %) stay under it (on one damped at 2 % they reach 3.1 and
    /// 3.2 %): there the spectrum test speaks.
    #[test]
    fn den_hartog_pairs_are_damped_beyond_the_ceiling_and_natural_modes_are_not() {
        let c = DetectionCriteria::default();
        for mu in [0.01, 0.015, 0.02, 0.05, 0.1] {
            let (tune, xi_t) = den_hartog(mu);
            for xi_s in [0.002, 0.02] {
                let xi = state_matrix_damping(10.0, xi_s, 10.0 * tune, xi_t, mu);
                assert_eq!(xi.len(), 2, "μ {mu}: two underdamped modes");
                assert!(
                    xi.iter().all(|&x| c.ceiling_llr(x) > 0.0),
                    "μ {mu}, ξ_s {xi_s}: {xi:?}"
                );
            }
        }
        let (tune, xi_t) = den_hartog(0.005);
        let light = state_matrix_damping(10.0, 0.002, 10.0 * tune, xi_t, 0.005);
        assert!(
            light.iter().all(|&x| x < c.natural_damping_ceiling),
            "{light:?}"
        );
        for xi in [0.002, 0.01, 0.02, c.structure_damping_range.1] {
            assert_eq!(c.ceiling_llr(xi), 0.0);
        }
    }
}
