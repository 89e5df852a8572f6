//! The spectrum bound (`spanlab_workbench::detectability`): the `merged-pair` test on an
//! ambient record's expected spectrum, from the drawn system's closed-form cross-spectra,
//! against the same test on the record the solver simulated and the sensors measured.

use std::path::PathBuf;

use spanlab_workbench::WorkspaceConfig;
use spanlab_workbench::detection_set::{DetectionSetSpec, Outcome};

/// Ambient records of the development set's structures and TMDs, 2-3 stations, drawn with
/// `seed`: `n` with a TMD when `tmds`, else `n` bare.
fn ambient_draw(seed: u64, tmds: bool, n: usize) -> Vec<Outcome> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../datasets/tmd-detection.toml");
    let mut spec = DetectionSetSpec::read(&path).expect("spec");
    spec.seed = seed;
    let r = &mut spec.ranges;
    r.excitation_weights = [1.0, 0.0, 0.0];
    r.stations = vec![2, 3];
    r.tmd_fraction = if tmds { 1.0 } else { 0.0 };
    spec.evaluate(&WorkspaceConfig::default(), n).expect("draw")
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
    let tmd_pairs = pairs(&tmds);
    let plain: Vec<&(f64, f64)> = tmd_pairs.iter().filter(|(e, _)| *e > 5.0).collect();
    let hidden: Vec<&(f64, f64)> = tmd_pairs.iter().filter(|(e, _)| *e < -3.0).collect();
    assert!(plain.len() >= 10 && hidden.len() >= 10, "{tmd_pairs:?}");
    let plain_seen = plain.iter().filter(|(_, r)| *r > 0.0).count();
    let hidden_seen = hidden.iter().filter(|(_, r)| *r > 0.0).count();
    eprintln!(
        "{plain_seen} of {} TMDs plain in the expected spectrum positive on their records, \
         {hidden_seen} of {} hidden; bare excess median {median:.2}",
        plain.len(),
        hidden.len()
    );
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
