//! The spectrum bound (`spanlab_workbench::detectability`): the `merged-pair` test on an
//! ambient record's expected spectrum, from the drawn system's closed-form cross-spectra,
//! and on a hammer test's, from its noise-free decay, against the same test on the record
//! the solver simulated and the sensors measured.

use std::path::PathBuf;

use spanlab_workbench::WorkspaceConfig;
use spanlab_workbench::detection_set::{DetectionSetSpec, Outcome};

/// Records of the development set's structures and TMDs, 2-3 stations, of one excitation
/// (`weights`: ambient, hammer, crossing), drawn with `seed`: `n` with a TMD when `tmds`,
/// else `n` bare.
fn draw(weights: [f64; 3], seed: u64, tmds: bool, n: usize) -> Vec<Outcome> {
    draw_with(weights, seed, tmds, n, |_, _| {})
}

/// [`draw`] with the spec's ranges and the configuration changed by `change` first.
fn draw_with(
    weights: [f64; 3],
    seed: u64,
    tmds: bool,
    n: usize,
    change: impl FnOnce(&mut DetectionSetSpec, &mut WorkspaceConfig),
) -> Vec<Outcome> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../datasets/tmd-detection.toml");
    let mut spec = DetectionSetSpec::read(&path).expect("spec");
    let mut cfg = WorkspaceConfig::default();
    spec.seed = seed;
    let r = &mut spec.ranges;
    r.excitation_weights = weights;
    r.stations = vec![2, 3];
    r.tmd_fraction = if tmds { 1.0 } else { 0.0 };
    change(&mut spec, &mut cfg);
    spec.evaluate(&cfg, n).expect("draw")
}

/// Ambient records (see [`draw`]).
fn ambient_draw(seed: u64, tmds: bool, n: usize) -> Vec<Outcome> {
    draw([1.0, 0.0, 0.0], seed, tmds, n)
}

/// Hammer tests (see [`draw`]).
fn hammer_draw(seed: u64, tmds: bool, n: usize) -> Vec<Outcome> {
    draw([0.0, 1.0, 0.0], seed, tmds, n)
}

/// (expected statistic, the record's statistic at the same peak) where both fits ran.
fn pairs(outcomes: &[Outcome]) -> Vec<(f64, f64)> {
    outcomes
        .iter()
        .filter_map(|o| o.spectrum_bound.as_ref())
        .filter_map(|b| b.statistic.zip(b.record_statistic))
        .collect()
}

#[test]
fn the_expected_spectrum_predicts_the_merged_pair_test_on_the_records() {
    // Seed 21: not a draw anything was tuned on.
    let bare = ambient_draw(21, false, 30);
    let tmds = ambient_draw(21, true, 90);
    assert!(
        bare.iter().chain(&tmds).all(|o| o.spectrum_bound.is_some()),
        "every ambient record gets a bound"
    );
    // A bare span's expected spectrum is one mode's (with the noise and the other modes'
    // skirts): a pair gains less than the Schwarz penalty on it.
    let bare_pairs = pairs(&bare);
    assert!(bare_pairs.len() >= 10, "{bare_pairs:?}");
    assert!(
        bare_pairs.iter().all(|(e, _)| *e <= 0.0),
        "bare spans whose expected spectrum reads as a pair: {bare_pairs:?}"
    );
    // On a bare span the record's statistic exceeds the expected one by the fitted pair's
    // bonus of 3 free parameters, χ²₃/2 (median 1.18); the lines' correlation (neighbouring
    // Hann cells) widens it, 1.3-fold on the development draw (seed 1), 1.9-fold on seed 2.
    let mut excess: Vec<f64> = bare_pairs.iter().map(|(e, r)| r - e).collect();
    excess.sort_by(f64::total_cmp);
    let median = excess[excess.len() / 2];
    assert!((0.4..=3.0).contains(&median), "{excess:?}");
    // Where the expected spectrum shows the TMD plainly, the record shows it at that peak;
    // where it does not, the record rarely does.
    let seen = plain_and_hidden(&pairs(&tmds), 10);
    eprintln!("ambient records: {seen}; bare excess median {median:.2}");
}

/// Of TMDs whose expected statistic exceeds 5 (plain), at least 80 % positive on their
/// records at that peak; of those under −3 (hidden), at most 25 %; at least `min_plain` plain
/// and 10 hidden among `tmd_pairs` (expected, record's statistic). What was seen, in words.
fn plain_and_hidden(tmd_pairs: &[(f64, f64)], min_plain: usize) -> String {
    let plain: Vec<&(f64, f64)> = tmd_pairs.iter().filter(|(e, _)| *e > 5.0).collect();
    let hidden: Vec<&(f64, f64)> = tmd_pairs.iter().filter(|(e, _)| *e < -3.0).collect();
    assert!(
        plain.len() >= min_plain && hidden.len() >= 10,
        "{tmd_pairs:?}"
    );
    let plain_seen = plain.iter().filter(|(_, r)| *r > 0.0).count();
    let hidden_seen = hidden.iter().filter(|(_, r)| *r > 0.0).count();
    assert!(
        plain_seen as f64 >= 0.8 * plain.len() as f64,
        "{plain_seen} of {} plain TMDs positive on their records",
        plain.len()
    );
    assert!(
        hidden_seen as f64 <= 0.25 * hidden.len() as f64,
        "{hidden_seen} of {} hidden TMDs positive on their records",
        hidden.len()
    );
    format!(
        "{plain_seen} of {} TMDs plain in the expected spectrum positive on their records, \
         {hidden_seen} of {} hidden",
        plain.len(),
        hidden.len()
    )
}

#[test]
fn the_expected_first_singular_value_is_the_records_mean() {
    // The simulated records' first singular value over the fitted band against the closed
    // form's expected one (the system's cross-spectra, the window's kernel, the sensors'
    // noise and the Welch estimate's eigenvalue bias): the median ratio of a Gamma(K) line is
    // 1 − 1/(3K), within a few per cent of 1 (seed 2's 943 ambient records: 0.92-1.05 for
    // 90 % of them). With the noise doubled in the closed form, 30 of these 60 fall outside.
    let outcomes: Vec<Outcome> = ambient_draw(22, true, 30)
        .into_iter()
        .chain(ambient_draw(22, false, 30))
        .collect();
    let ratios: Vec<f64> = outcomes
        .iter()
        .filter_map(|o| o.spectrum_bound.as_ref()?.record_over_expected)
        .collect();
    assert!(ratios.len() >= 40, "{ratios:?}");
    let outside = ratios
        .iter()
        .filter(|r| !(0.85..=1.15).contains(*r))
        .count();
    assert!(
        outside <= ratios.len() / 20,
        "{outside} outside 0.85-1.15: {ratios:?}"
    );
}

#[test]
fn the_expected_free_decay_predicts_the_records_spectrum_and_test() {
    // Seed 23: not a draw anything was tuned on.
    let bare = hammer_draw(23, false, 40);
    let tmds = hammer_draw(23, true, 80);
    assert!(
        bare.iter().chain(&tmds).all(|o| o.spectrum_bound.is_some()),
        "every hammer test gets a bound"
    );
    // The record's whole-record s₁ over the fitted band against the expected one (the
    // noise-free decay through the sensor, cut and decimated as the modal analysis cut the
    // record, plus the stations' noise density): on the decay's lines the noise only
    // scatters, so the median ratio sits near 1 (seed 2's 470 hammer tests: 0.94-1.02 for
    // 90 % of them, median 0.995).
    let ratios: Vec<f64> = bare
        .iter()
        .chain(&tmds)
        .filter_map(|o| o.spectrum_bound.as_ref()?.record_over_expected)
        .collect();
    assert!(ratios.len() >= 60, "{ratios:?}");
    let outside = ratios.iter().filter(|r| !(0.9..=1.1).contains(*r)).count();
    assert!(
        outside <= ratios.len() / 20,
        "{outside} outside 0.9-1.1: {ratios:?}"
    );
    // A bare span's expected decay is one mode's: a pair gains less than the penalty on it.
    let bare_pairs = pairs(&bare);
    assert!(bare_pairs.len() >= 8, "{bare_pairs:?}");
    assert!(
        bare_pairs.iter().all(|(e, _)| *e <= 0.0),
        "bare spans whose expected decay reads as a pair: {bare_pairs:?}"
    );
    // Where the expected decay shows the TMD plainly, the record shows it at that peak;
    // where it does not, the record rarely does.
    let seen = plain_and_hidden(&pairs(&tmds), 5);
    eprintln!(
        "hammer tests: {seen}; {} bare fitted; ratios {outside} of {} outside 0.9-1.1",
        bare_pairs.len(),
        ratios.len()
    );
}

#[test]
fn the_expected_free_decay_follows_a_decimated_analysis() {
    // Structures of 3-6 Hz analysed up to 15 Hz: the modal analysis decimates the 128 Hz
    // records by 2 before SSI and the decay's spectrum, so the bound must cut and scale its
    // noise-free decay at 64 Hz too (at the record's 128 Hz the decay's lines would come out
    // half as strong, and most ratios near 2).
    let outcomes = draw_with([0.0, 1.0, 0.0], 25, true, 40, |spec, cfg| {
        spec.ranges.f1_hz = [3.0, 6.0];
        cfg.analysis.f_max_hz = 15.0;
    });
    let ratios: Vec<f64> = outcomes
        .iter()
        .filter_map(|o| o.spectrum_bound.as_ref()?.record_over_expected)
        .collect();
    assert!(ratios.len() >= 20, "{ratios:?}");
    let outside = ratios.iter().filter(|r| !(0.9..=1.1).contains(*r)).count();
    eprintln!("decimated: {outside} of {} outside 0.9-1.1", ratios.len());
    assert!(
        outside <= ratios.len() / 10,
        "{outside} outside 0.9-1.1: {ratios:?}"
    );
}
