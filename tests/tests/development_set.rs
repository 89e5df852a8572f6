//! The development set's records tell their label by their physics only: its ambient
//! forces and hammer blows are set from the bare structure, whatever TMD hangs on it, so a
//! record's loudness alone must not say whether a TMD acts (the field's loudness is the
//! traffic's and the wind's). Held by the rank statistic of the stations' largest |a| and
//! RMS between the records with and without a TMD, against its value for no difference.
//!
//! Not held on crossings, which do tell: every crossing's mass is the paper's 27 kg per
//! 5.83 m of span, so its loudness is fixed by the span, and a TMD, which holds the
//! resonant build-up, makes it quieter (P(TMD record louder) 0.39 over the stations'
//! largest |a| on 400 crossings of this seed; 0.47 with the mass drawn over 0.1–10 times
//! that: loudness there reads the TMD's damping of the free vibration that the mass's entry
//! and exit set off). The blind decision reads no absolute level; a classifier trained on
//! the sweep's level columns may.

use std::path::PathBuf;

use spanlab_workbench::WorkspaceConfig;
use spanlab_workbench::detection_set::{DetectionSetSpec, case_record};

/// The probability that a record with a TMD is louder than one without (the area under
/// the ROC curve, Mann–Whitney's U over n₁n₂, ties counted half): 0.5 when loudness says
/// nothing about the label.
fn auc(with_tmd: &[f64], bare: &[f64]) -> f64 {
    let mut u = 0.0;
    for a in with_tmd {
        for b in bare {
            u += if a > b {
                1.0
            } else if a == b {
                0.5
            } else {
                0.0
            };
        }
    }
    u / (with_tmd.len() * bare.len()) as f64
}

/// (the largest |a| over the stations, the largest RMS) of `n` records of the development
/// set (seed 24, not tuned on) excited as `excitation_weights` says, and their labels.
fn loudness(excitation_weights: [f64; 3], n: usize) -> Vec<(f64, f64, bool)> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../datasets/tmd-detection.toml");
    let mut spec = DetectionSetSpec::read(&path).expect("spec");
    spec.seed = 24;
    spec.ranges.excitation_weights = excitation_weights;
    spec.ranges.ambient_s = [60.0, 90.0];
    let cfg = WorkspaceConfig::default();
    (0..n)
        .map(|i| {
            let case = spec.case(&cfg, i).expect("case");
            let record = case_record(&case).expect("record");
            let (mut peak, mut rms) = (0.0f64, 0.0f64);
            for c in record.structure_channels() {
                let s = &c.samples;
                peak = peak.max(s.iter().fold(0.0, |m, v| m.max(v.abs())));
                rms = rms.max((s.iter().map(|v| v * v).sum::<f64>() / s.len() as f64).sqrt());
            }
            (peak, rms, case.truth.is_some())
        })
        .collect()
}

#[test]
fn a_records_loudness_does_not_tell_whether_a_tmd_acts() {
    // 1000 records each: the statistic's spread under no difference is ±0.018; the bound
    // 0.08 leaves the draws' own (ambient 0.47, hammer 0.50 on a 3000-record field sweep,
    // seed 101). Forces set to put the pair's peak, not the bare mode's, at the drawn level
    // made a TMD record louder: 0.80 there.
    for (name, weights) in [("ambient", [1.0, 0.0, 0.0]), ("hammer", [0.0, 1.0, 0.0])] {
        let rows = loudness(weights, 1000);
        let pick = |tmd: bool, f: fn(&(f64, f64, bool)) -> f64| -> Vec<f64> {
            rows.iter().filter(|r| r.2 == tmd).map(f).collect()
        };
        for (what, f) in [
            (
                "largest |a|",
                (|r: &(f64, f64, bool)| r.0) as fn(&(f64, f64, bool)) -> f64,
            ),
            ("RMS", |r| r.1),
        ] {
            let (t, b) = (pick(true, f), pick(false, f));
            assert!(
                t.len() >= 400 && b.len() >= 400,
                "{} and {}",
                t.len(),
                b.len()
            );
            let a = auc(&t, &b);
            eprintln!("{name}: {what}, P(TMD record louder) {a:.3}");
            assert!(
                (a - 0.5).abs() <= 0.08,
                "{name}: {what} tells the label, {a:.3}"
            );
        }
    }
}
