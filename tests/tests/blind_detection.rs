//! The blind TMD decision (`analyze` without `--f0-hz`) and its prior form, on records whose
//! truth comes from outside the detector: the configured TMD of a simulation (its modal
//! mass ratio from the beam's mass and the mode shape at the TMD, its optimum from Den
//! Hartog's closed form), the paper's text (the as-built TMD at 10.54 Hz, μ_m ≈ 0.47 in
//! DESIGN.md §3) and two footbridges that carry no TMD.

use std::path::PathBuf;

use spanlab_e2e::real_record as real;
use spanlab_identify::{Evidence, Verdict, den_hartog};
use spanlab_model::{Labels, Unit};
use spanlab_signal::SensorModel;
use spanlab_workbench::analysis::{analyse, identify};
use spanlab_workbench::analyze::{AnalyzeRequest, analyze, measured_run, run_identify};
use spanlab_workbench::detection_set::{DetectionSetSpec, FieldRanges, Outcome};
use spanlab_workbench::load::LoadRequest;
use spanlab_workbench::simulate::{TmdChoice, scenario_for};
use spanlab_workbench::sweep::measure;
use spanlab_workbench::{Log, Run, Verbosity, WorkspaceConfig};

fn quiet() -> Log {
    Log(Verbosity::Quiet)
}

/// A record of the configured scenario with `sets`, through the G-Link-200 model, analysed
/// as a measured record (blind, or with a prior).
fn analysed(sets: &[String], tmd: TmdChoice, f0_hz: Option<f64>) -> Run {
    let cfg = WorkspaceConfig::default().with_sets(sets).expect("sets");
    let s = scenario_for(&cfg, tmd).expect("scenario");
    let labels = Labels::of(&s);
    let record = measure("case", &s, &labels, &SensorModel::default()).expect("simulate");
    let ident = run_identify(&cfg, f0_hz, None, None).expect("identify settings");
    let mut run = measured_run(record, "case".into(), ident, None);
    analyse(&cfg, &mut run).expect("spectra");
    identify(&cfg, &mut run, false).expect("identify");
    run
}

fn ambient(seconds: f64, seed: u64) -> Vec<String> {
    [
        "moving_mass.mass_kg=0".to_string(),
        format!("time.duration_s={seconds}"),
        "ambient.psd_n2_per_hz=4".into(),
        "ambient.band_hz=[1.0, 50.0]".into(),
        "ambient.spread_points=8".into(),
        format!("ambient.seed={seed}"),
    ]
    .to_vec()
}

#[test]
fn ambient_optimal_light_tmds_are_found_blind_with_their_parameters() {
    let cfg = WorkspaceConfig::default();
    let beam = &cfg.scenario.beam;
    let (l, x) = (beam.length_m, 2.70);
    let modal_mass_kg = beam.mass_kg() / 2.0;
    let phi = (std::f64::consts::PI * x / l).sin();
    let f_s = spanlab_model::frozen_modes(&cfg.scenario, None, false)
        .expect("eigen")
        .frequencies_hz[0];
    for (k, mu) in [0.01, 0.05].into_iter().enumerate() {
        let (q, xi) = den_hartog(mu);
        let m = mu * modal_mass_kg / (phi * phi);
        let f_t = q * f_s;
        let k_n_per_m = m * (2.0 * std::f64::consts::PI * f_t).powi(2);
        let mut sets = ambient(300.0, 20 + k as u64);
        sets.extend([
            format!("tmds.0.position_m={x}"),
            format!("tmds.0.mass_kg={m}"),
            format!("tmds.0.stiffness_n_per_m={k_n_per_m}"),
            format!("tmds.0.damping_ratio={xi}"),
        ]);
        let run = analysed(&sets, TmdChoice::Configured, None);
        let d = run.tmd.as_ref().expect("decision");
        assert!(d.present && d.probability > 0.9, "μ {mu}: {d:#?}");
        assert_eq!(d.verdict, Verdict::WellTuned, "μ {mu}: {}", d.reason);
        let ft = d.f_tmd_hz.expect("f_t");
        assert!(
            (ft.value / f_t - 1.0).abs() < 0.03,
            "μ {mu}: f_t {ft:?} vs {f_t}"
        );
        // One record's μ within 35 % (the 25 % is a median, held by the
        // development set's report).
        let mr = d.modal_mass_ratio.expect("μ");
        assert!((mr.value / mu - 1.0).abs() < 0.35, "μ {mu}: {mr:?}");
        assert!(mr.lo <= mr.value && mr.value <= mr.hi);
        let dd = d.damping_over_optimal.expect("ξ_t/ξ_opt").value;
        assert!((0.6..1.4).contains(&dd), "μ {mu}: ξ_t/ξ_opt {dd}");
        // The structure's frequency is found without being told.
        let fs = d.f_structure_hz.expect("f_s").value;
        assert!((fs / f_s - 1.0).abs() < 0.03, "μ {mu}: f_s {fs} vs {f_s}");
    }
}

#[test]
fn bare_ambient_and_hammer_records_carry_no_tmd() {
    let hammer = vec![
        "moving_mass.mass_kg=0".to_string(),
        "time.duration_s=12".into(),
        "impulses=[{position_m = 1.9, impulse_n_s = 20.0, at_s = 0.5, duration_s = 0.004}]".into(),
    ];
    for sets in [ambient(300.0, 31), hammer] {
        let run = analysed(&sets, TmdChoice::None, None);
        let d = run.tmd.as_ref().expect("decision");
        assert!(!d.present && d.probability < 0.5, "{d:#?}");
        assert_eq!(d.verdict, Verdict::NoTmd);
        assert!(d.f_tmd_hz.is_none());
    }
}

#[test]
fn the_papers_crossings_as_built_with_the_prior_bare_and_den_hartog_blind() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../datasets/paper-reference");
    let cfg = WorkspaceConfig::default();
    let req = |file: &str, f0: Option<f64>| AnalyzeRequest {
        load: LoadRequest {
            files: vec![dir.join(file)],
            ..LoadRequest::default()
        },
        f0_hz: f0,
        ..AnalyzeRequest::default()
    };
    let built =
        analyze(&cfg, &req("m27_v033_as-built.parquet", Some(9.8)), quiet()).expect("analyze");
    let d = built.runs[0].tmd.as_ref().expect("decision");
    assert!(d.present, "{d:#?}");
    // The paper's TMD: 10.54 Hz; DESIGN.md §3: μ_m ≈ 0.47 (27.8 kg at 2.70 m on the beam).
    let ft = d.f_tmd_hz.expect("f_t").value;
    assert!((ft / 10.54 - 1.0).abs() < 0.03, "f_t {ft}");
    let mu = d.modal_mass_ratio.expect("μ").value;
    assert!((mu / 0.47 - 1.0).abs() < 0.10, "μ {mu}");
    assert_eq!(d.verdict, Verdict::DetunedHigh, "{}", d.reason);
    // The bare crossing, with the prior and blind.
    for f0 in [Some(9.8), None] {
        let bare = analyze(&cfg, &req("m27_v033_none.parquet", f0), quiet()).expect("analyze");
        let d = bare.runs[0].tmd.as_ref().expect("decision");
        assert!(!d.present && d.probability < 0.5, "prior {f0:?}: {d:#?}");
        assert!(
            !bare.runs[0]
                .identification
                .as_ref()
                .expect("id")
                .tmd_present
        );
    }
    // The Den Hartog retune (f_t 7.90 Hz, ξ_t 0.27) under the 27 kg mass at 0.50 m/s, blind:
    // SSI makes one mode of its pair, 6.77 Hz damped at 9.1 %, of one shape at its half-power
    // points, and the damping ceiling finds a TMD (before it: no TMD, probability 0.47). Its
    // estimates are the merged-pair fit's, which stops at μ 0.15 and is rough here (f_t
    // 7.16 Hz): not held. On the other three crossings (27 kg at 0.30 m/s, 18 kg at 0.30
    // and 0.50 m/s) SSI finds no mode near it.
    let retune =
        analyze(&cfg, &req("m27_v050_den-hartog.parquet", None), quiet()).expect("analyze");
    let d = retune.runs[0].tmd.as_ref().expect("decision");
    assert!(d.present && d.probability > 0.5, "{d:#?}");
    assert!(spoke_for_tmd(&d.evidence, "damping-ceiling"), "{d:#?}");
}

#[test]
fn a_record_too_short_for_modes_is_undecided_at_one_half() {
    let mut sets = ambient(1.5, 7);
    sets.push("ambient.psd_n2_per_hz=1e-6".into());
    let run = analysed(&sets, TmdChoice::None, None);
    let d = run.tmd.as_ref().expect("decision");
    assert_eq!(d.verdict, Verdict::Undecided, "{d:#?}");
    assert_eq!(d.probability, 0.5);
    assert!(d.reason.contains("too short or too noisy"), "{}", d.reason);
}

#[test]
fn neither_footbridge_carries_a_tmd() {
    // USC footbridge A (hammer, 3 channels, modes 11.9 and 17.3 Hz of different shape) and B
    // (stepped shaker, one channel): bridges without TMDs.
    let cfg = WorkspaceConfig::default();
    let (Some(a), Some(b)) = (
        real("usc-footbridge-a-hammer/VI0.txt"),
        real("usc-footbridge-b-shaker/A0_000.CSV"),
    ) else {
        return;
    };
    let reqs = [
        LoadRequest {
            files: vec![a],
            ..LoadRequest::default()
        },
        LoadRequest {
            files: vec![b],
            unit: Unit::G,
            columns: Some(vec!["time_s".into(), "a0".into()]),
            ..LoadRequest::default()
        },
    ];
    for load in reqs {
        let req = AnalyzeRequest {
            load,
            ..AnalyzeRequest::default()
        };
        let report = analyze(&cfg, &req, quiet()).expect("analyze");
        let run = &report.runs[0];
        let d = run.tmd.as_ref().expect("decision");
        assert!(!d.present && d.probability < 0.5, "{}: {d:#?}", run.title);
        assert_eq!(d.verdict, Verdict::NoTmd, "{}", run.title);
        assert!(!run.identification.as_ref().expect("id").tmd_present);
        // A's lone mode, 17.26 Hz at 2.0 %, is 2.9 times its other modes' median: a bare
        // span's spread, within the relative damping's ceiling (B has one station).
        let relative: Vec<f64> = d
            .evidence
            .iter()
            .filter(|e| e.test == "relative-damping")
            .map(|e| e.llr)
            .collect();
        assert!(relative.iter().all(|&l| l == 0.0), "{}: {d:#?}", run.title);
    }
}

/// Outcome `k` of a synthetic draw of `stations` stations whose label is drawn from
/// σ(a·x + b) at LLR x by a fixed quasi-random sequence (x over −8 to 8).
fn logistic_outcome(k: usize, stations: usize, (a, b): (f64, f64)) -> Outcome {
    use spanlab_workbench::detection_set::Family;
    let x = -8.0 + 16.0 * ((k as f64 * 0.618_034) % 1.0);
    let u = (k as f64 * 0.754_877_666) % 1.0;
    Outcome {
        id: format!("{stations}-{k}"),
        family: Family {
            excitation: "ambient",
            tmd: "bare",
            close_modes: false,
            stations,
        },
        label: u < 1.0 / (1.0 + (-(a * x + b)).exp()),
        llr: x,
        undecided: false,
        verdict: Verdict::NoTmd,
        f_tmd_hz: None,
        mass_ratio: None,
        truth: None,
        prior_f0_hz: None,
        evidence: Vec::new(),
        spectrum_bound: None,
        response_over_noise_db: None,
    }
}

#[test]
fn the_calibrations_are_fitted_per_station_class() {
    use spanlab_identify::DetectionCriteria;
    use spanlab_workbench::detection_set::calibrated;
    // Labels drawn from σ(0.6·x + 0.3) on one-station records and σ(1.2·x + 0.9) on
    // three-station ones: each class gets its own fit; a class without records keeps its own.
    let one: Vec<Outcome> = (0..4000)
        .map(|k| logistic_outcome(k, 1, (0.6, 0.3)))
        .collect();
    let three: Vec<Outcome> = (0..4000)
        .map(|k| logistic_outcome(k, 3, (1.2, 0.9)))
        .collect();
    let both: Vec<Outcome> = one.iter().chain(&three).cloned().collect();
    let base = DetectionCriteria::default();
    let c = calibrated(&both, &base);
    let close =
        |(a, b): (f64, f64), (ta, tb): (f64, f64)| (a - ta).abs() < 0.1 && (b - tb).abs() < 0.15;
    assert!(
        close(c.calibration(1), (0.6, 0.3)),
        "{:?}",
        c.calibration(1)
    );
    assert!(
        close(c.calibration(2), (1.2, 0.9)),
        "{:?}",
        c.calibration(2)
    );
    let only_one = calibrated(&one, &base);
    assert_eq!(only_one.calibration(2), base.calibration(2));
    assert!(close(only_one.calibration(1), (0.6, 0.3)));
}

#[test]
fn the_calibration_fit_recovers_a_known_logistic() {
    use spanlab_workbench::detection_set::calibrate;
    // Labels drawn from σ(0.8·x − 0.5) by a fixed quasi-random sequence: the fit returns it.
    let (a, b) = (0.8, -0.5);
    let outcomes: Vec<Outcome> = (0..4000).map(|k| logistic_outcome(k, 2, (a, b))).collect();
    let (fa, fb) = calibrate(&outcomes);
    assert!((fa - a).abs() < 0.08 && (fb - b).abs() < 0.12, "{fa} {fb}");
}

/// With a prior on the bare f1 (within ±2 %, as a baseline test gives it), a bare span's
/// close mode of another shape is no split: the PSD split test sees the bare mode at the
/// prior and the close mode above it, which its peaks' place tells apart from a TMD's pair
/// (that straddles the prior's band). 40 bare spans with a close mode, ambient records and
/// hammer tests, 2-3 stations, seed 23 (not tuned on). Before the straddle rule, 86 of
/// seed 2's 225 bare spans with a close mode (2-3 stations) were called TMDs with such a
/// prior.
#[test]
fn with_a_prior_a_close_mode_is_no_split() {
    let mut spec = development_spec(23);
    spec.prior_error = Some(0.02);
    let r = &mut spec.ranges;
    r.tmd_fraction = 0.0;
    r.excitation_weights = [0.6, 0.4, 0.0];
    r.stations = vec![2, 3];
    r.close_mode_fraction = 1.0;
    let outcomes = spec
        .evaluate(&WorkspaceConfig::default(), 40)
        .expect("draw");
    assert!(outcomes.iter().all(|o| o.prior_f0_hz.is_some()));
    let false_alarms = outcomes.iter().filter(found).count();
    let unsplit = outcomes
        .iter()
        .filter(|o| {
            o.evidence
                .iter()
                .any(|e| e.test == "psd-split" && e.says.contains("do not straddle"))
        })
        .count();
    eprintln!("{false_alarms} of 40 called TMDs; {unsplit} PSD splits not counted");
    assert!(false_alarms <= 1, "{false_alarms} of 40 called TMDs");
    assert!(unsplit >= 10, "{unsplit} PSD splits not counted");
}

/// The development set's spec (`datasets/tmd-detection.toml`) drawn with `seed`.
fn development_spec(seed: u64) -> DetectionSetSpec {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../datasets/tmd-detection.toml");
    let mut spec = DetectionSetSpec::read(&path).expect("spec");
    spec.seed = seed;
    spec
}

/// `n` bare spans of the development set's structures with 2-3 stations, excited as
/// `excitation_weights` says (ambient, hammer, crossing), drawn with `seed` after `edit`
/// narrows the ranges further.
fn bare_spans(
    seed: u64,
    excitation_weights: [f64; 3],
    n: usize,
    edit: impl FnOnce(&mut FieldRanges),
) -> Vec<Outcome> {
    let mut spec = development_spec(seed);
    let r = &mut spec.ranges;
    r.tmd_fraction = 0.0;
    r.excitation_weights = excitation_weights;
    r.stations = vec![2, 3];
    edit(r);
    spec.evaluate(&WorkspaceConfig::default(), n).expect("draw")
}

#[test]
fn a_small_draw_of_the_development_set_keeps_bare_spans_bare() {
    // Neither the calibration draw (1) nor the README's (2).
    let spec = development_spec(3);
    let cfg = WorkspaceConfig::default();
    // Case i comes from its own stream of the seed: the first 40 of 100 are a 40-record draw.
    let outcomes = spec.evaluate(&cfg, 100).expect("draw");
    assert_eq!(outcomes.len(), 100);
    assert_eq!(outcomes[..40], spec.evaluate(&cfg, 40).expect("draw")[..]);
    // The bare spans with 2-3 stations of the 100 (31 of them): at most 2 called TMDs, 6.5 %
    // (the README's draw: 3.6 %). Held on the first 40 alone (8 bare, at most 1) before the
    // set drew its higher mode, which made its 2 false alarms both fall in the first 40: a
    // close mode and the third bending mode whose shapes two stations cannot tell apart, and
    // a merged-pair reading of the third bending mode.
    let bare: Vec<_> = outcomes
        .iter()
        .filter(|o| !o.label && o.family.stations >= 2)
        .collect();
    let false_alarms = bare
        .iter()
        .filter(|o| !o.undecided && o.verdict != Verdict::NoTmd)
        .count();
    assert!(
        bare.len() >= 20 && false_alarms <= 2,
        "{false_alarms} of {}",
        bare.len()
    );
    // The detected TMDs' frequencies over the 100: the median error within the 3 %
    // (a median over the few detections of 40 records swings by several percent).
    let mut errors: Vec<f64> = outcomes
        .iter()
        .filter(|o| o.label && !o.undecided && o.verdict != Verdict::NoTmd)
        .filter(|o| o.f_tmd_hz.is_some())
        .map(|o| (o.f_tmd_hz.expect("f_t") / o.truth.expect("truth").f_tmd_hz - 1.0).abs())
        .collect();
    errors.sort_by(f64::total_cmp);
    assert!(errors.len() >= 10, "{errors:?}");
    assert!(errors[errors.len() / 2] < 0.03, "{errors:?}");
}

/// The bare one-station spans of seed 27 called TMDs, at most: 12 of 120 now, 24 while a
/// `spectrum` match counted with one station (the README's seeds 1-4: 8-11 % now, 15-23 %
/// before).
const MAX_ONE_STATION_FALSE_ALARMS: usize = 15;

#[test]
fn with_one_station_a_bare_span_is_seldom_called_a_tmd() {
    // 120 bare spans of the development set's structures, one station, every excitation,
    // seed 27 (not tuned on). No shape test guards a pair there, and a match of the pair's
    // peak-amplitude ratio (the `spectrum` test), which natural modes' pairs show as often
    // as TMDs' pairs, used to carry it.
    let mut spec = development_spec(27);
    let r = &mut spec.ranges;
    r.tmd_fraction = 0.0;
    r.stations = vec![1];
    let outcomes = spec
        .evaluate(&WorkspaceConfig::default(), 120)
        .expect("draw");
    let called: Vec<&str> = outcomes
        .iter()
        .filter(|o| !o.undecided && o.verdict != Verdict::NoTmd)
        .map(|o| o.id.as_str())
        .collect();
    eprintln!("{} of 120 called TMDs: {called:?}", called.len());
    // A match with one station counts nothing; a mismatch still rejects a pair.
    for o in &outcomes {
        for e in o.evidence.iter().filter(|e| e.test == "spectrum") {
            assert!(e.llr <= 0.0, "{}: {}", o.id, e.says);
        }
    }
    assert!(called.len() <= MAX_ONE_STATION_FALSE_ALARMS, "{called:?}");
}

#[test]
fn a_mass_crossing_a_bare_span_is_not_read_as_a_tmd_pair() {
    // 40 crossings of bare spans of the development set's structures, 2-3 stations, seed 7
    // (not a draw anything was tuned on). The mass pulls the fundamental down towards
    // mid-span and lets it back; SSI resolves the two ends of that drift as two modes of one
    // shape. Before the drift test 8 of these 40 were called TMDs; the drift test made 6 of
    // them undecided (2 left). Since the set draws the second mode at 2.6-4.2 f1 instead of
    // 4 f1, that mode drifts under the mass too, and 2 more are called TMDs at it (at most 4
    // now, 3 before; on the development draw's 132 bare crossings 8 against 4). With the
    // relative damping: 4, as before it.
    let outcomes = bare_spans(7, [0.0, 0.0, 1.0], 40, |_| {});
    let false_alarms = outcomes.iter().filter(found).count();
    let took_turns: Vec<_> = outcomes
        .iter()
        .filter(|o| {
            o.evidence
                .iter()
                .any(|e| e.test == "drift" && e.says.contains("take turns"))
        })
        .collect();
    eprintln!(
        "{false_alarms} of 40 bare crossings called TMDs; {} pairs took turns",
        took_turns.len()
    );
    assert!(false_alarms <= 4, "{false_alarms} of 40 called TMDs");
    assert!(took_turns.len() >= 4, "{} took turns", took_turns.len());
    // A pair that took turns leaves the record undecided, at one half.
    assert!(took_turns.iter().all(|o| o.undecided));
}

#[test]
fn the_bands_edge_makes_no_pair_with_the_second_bending_mode() {
    // 40 bare ambient records (60-120 s, 2-3 stations, seed 8, not tuned on) of spans with
    // f1 of 11-12.5 Hz, whose second bending mode (4 f1) lies at 44-45 Hz where f1 is below
    // 11.25 Hz (the set leaves it out from 45 Hz), under the default band's 50 Hz top. The
    // sensors' anti-alias filter cuts the record off at 51 Hz, and SSI fits the cliff with a
    // pole at 49-50 Hz in one record in ten: with the second bending mode it made a "pair"
    // of one shape, and 2 of these 40 were called TMDs.
    let outcomes = bare_spans(8, [1.0, 0.0, 0.0], 40, |r| {
        r.f1_hz = [11.0, 12.5];
        r.higher_mode_ratio = [4.0, 4.0];
        r.close_mode_fraction = 0.0;
        r.ambient_s = [60.0, 120.0];
    });
    let false_alarms = outcomes.iter().filter(found).count();
    assert!(false_alarms <= 1, "{false_alarms} of 40 called TMDs");
}

/// `n` records with a Den Hartog TMD of μ in `mass_ratio` and `n` bare, of the
/// development set's structures with 2-3 stations and no close mode, excited as
/// `excitation_weights` says (ambient, hammer, crossing), drawn with `seed` and decided
/// under `cfg`.
fn light_tuned_draws(
    cfg: &WorkspaceConfig,
    seed: u64,
    excitation_weights: [f64; 3],
    mass_ratio: [f64; 2],
    n: usize,
) -> (Vec<Outcome>, Vec<Outcome>) {
    let mut spec = development_spec(seed);
    let r = &mut spec.ranges;
    r.excitation_weights = excitation_weights;
    r.stations = vec![2, 3];
    r.mass_ratio = mass_ratio;
    r.tuning = [1.0, 1.0];
    r.damping_over_optimal = [1.0, 1.0];
    r.as_built_fraction = 0.0;
    r.close_mode_fraction = 0.0;
    spec.ranges.tmd_fraction = 1.0;
    let tmds = spec.evaluate(cfg, n).expect("draw");
    spec.ranges.tmd_fraction = 0.0;
    let bare = spec.evaluate(cfg, n).expect("draw");
    (tmds, bare)
}

/// The decision says a TMD acts.
fn found(o: &&Outcome) -> bool {
    !o.undecided && o.verdict != Verdict::NoTmd
}

/// The test named `test` spoke for a TMD (a positive log-likelihood ratio).
fn spoke_for_tmd(evidence: &[Evidence], test: &str) -> bool {
    evidence.iter().any(|e| e.test == test && e.llr > 0.0)
}

/// The `merged-pair` test spoke for a TMD.
fn by_spectrum(o: &&Outcome) -> bool {
    spoke_for_tmd(&o.evidence, "merged-pair")
}

#[test]
fn light_tuned_tmds_whose_pair_merges_are_found_on_ambient_records_by_their_spectrum() {
    // Ambient records: 12 with a Den Hartog TMD of μ 0.5-1 % (a plateau SSI resolves as one
    // damped mode or none) and 12 bare. Seed 5: not a draw anything was tuned on.
    let (tmds, bare) = light_tuned_draws(
        &WorkspaceConfig::default(),
        5,
        [1.0, 0.0, 0.0],
        [0.005, 0.01],
        12,
    );
    let hits_by_spectrum = tmds.iter().filter(found).filter(by_spectrum).count();
    let hits = tmds.iter().filter(found).count();
    let false_alarms = bare.iter().filter(found).count();
    eprintln!(
        "{hits} of 12 light tuned TMDs found ({hits_by_spectrum} by the spectrum test); \
         {false_alarms} of 12 bare spans called TMDs"
    );
    // Without the spectrum test 6 of these 12 are found (11 with it, 5 by it; since the set
    // draws its higher mode, 12 and 7); the README's
    // limits table (seed 11) found 5 and 9 of 12 at the optimum for μ 0.005 and 0.01 before
    // it.
    assert!(hits >= 8, "{hits} of 12 found");
    assert!(
        hits_by_spectrum >= 4,
        "{hits_by_spectrum} found by the spectrum test"
    );
    assert!(
        false_alarms <= 1,
        "{false_alarms} of 12 bare spans called TMDs"
    );
}

#[test]
fn light_detuned_tmds_on_long_ambient_records_are_fitted_on_longer_segments() {
    // Long ambient records (400-600 s) of low spans (f1 3-5 Hz), 2-3 stations, 16 with a
    // light TMD (μ 0.5-2 %) tuned 8-12 % above its optimum and damped 0.3-0.5 times it, and
    // 16 bare. The lone mode's peak is narrower than the two cells of the records' spectrum
    // (16 s segments) the merged-pair test needs; on longer segments the TMD's own lightly
    // damped mode shapes it. Seed 8: not a draw anything was tuned on.
    let mut spec = development_spec(8);
    let r = &mut spec.ranges;
    r.excitation_weights = [1.0, 0.0, 0.0];
    r.stations = vec![2, 3];
    r.f1_hz = [3.0, 5.0];
    r.ambient_s = [400.0, 600.0];
    r.mass_ratio = [0.005, 0.02];
    r.tuning = [1.08, 1.12];
    r.damping_over_optimal = [0.3, 0.5];
    r.as_built_fraction = 0.0;
    r.close_mode_fraction = 0.0;
    r.tmd_fraction = 1.0;
    let cfg = WorkspaceConfig::default();
    let tmds = spec.evaluate(&cfg, 16).expect("draw");
    spec.ranges.tmd_fraction = 0.0;
    let bare = spec.evaluate(&cfg, 16).expect("draw");
    let finer = |o: &&Outcome| {
        o.evidence
            .iter()
            .any(|e| e.test == "merged-pair" && e.llr > 0.0 && e.says.contains(" s segments"))
    };
    let mut errors: Vec<f64> = tmds
        .iter()
        .filter(found)
        .filter(finer)
        .filter_map(|o| Some((o.f_tmd_hz? / o.truth?.f_tmd_hz - 1.0).abs()))
        .collect();
    errors.sort_by(f64::total_cmp);
    let hits = tmds.iter().filter(found).count();
    let false_alarms = bare.iter().filter(found).count();
    eprintln!(
        "{hits} of 16 light detuned TMDs found, {} by the spectrum test on longer segments \
         (f_t errors {errors:.3?}); {false_alarms} of 16 bare spans called TMDs",
        errors.len()
    );
    // Fitted on the records' own spectrum only (`merged_finer_max_factor` 1), 1 of the 16
    // is found; with the longer segments 10, 9 of them by those, f_t within 1 % (11 and 10
    // since the lone mode is looked for near the lowest mode).
    assert!(
        errors.len() >= 6,
        "{} found on longer segments",
        errors.len()
    );
    assert!(
        errors[errors.len() / 2] <= 0.03,
        "median f_t error {:.3}",
        errors[errors.len() / 2]
    );
    assert!(hits >= 7, "{hits} of 16 found");
    assert!(
        false_alarms <= 1,
        "{false_alarms} of 16 bare spans called TMDs"
    );
}

#[test]
fn light_tuned_tmds_whose_pair_merges_are_found_on_hammer_tests_by_their_decays_spectrum() {
    // Hammer tests (10-30 s): 16 with a Den Hartog TMD of μ 0.5-2 % and 16 bare. Seed 6:
    // not a draw anything was tuned on.
    let (tmds, bare) = light_tuned_draws(
        &WorkspaceConfig::default(),
        6,
        [0.0, 1.0, 0.0],
        [0.005, 0.02],
        16,
    );
    let hits = tmds.iter().filter(found).count();
    let hits_by_spectrum = tmds.iter().filter(found).filter(by_spectrum).count();
    let false_alarms = bare.iter().filter(found).count();
    let bare_by_spectrum = bare.iter().filter(by_spectrum).count();
    eprintln!(
        "{hits} of 16 light tuned TMDs found ({hits_by_spectrum} by the decay's spectrum); \
         {false_alarms} of 16 bare spans called TMDs ({bare_by_spectrum} positive by it)"
    );
    // Before the test ran on free decays, 5 of these 16 were found (9 with it, 4 by it), and
    // 1 bare span was called a TMD by the modes' pair test; with the damping ceiling and its
    // refitted calibration, 11 are found and 2 bare spans called TMDs (one by the ceiling,
    // none by the decay's spectrum); with the calibration refitted with the unfitted
    // ceiling, 1; since the set draws its higher mode, 13 found (5 by the decay's
    // spectrum) and 1 bare span called a TMD.
    assert!(hits >= 7, "{hits} of 16 found");
    assert!(
        hits_by_spectrum >= 2,
        "{hits_by_spectrum} found by the spectrum"
    );
    assert_eq!(
        bare_by_spectrum, 0,
        "the decay's spectrum test spoke for a bare span"
    );
    assert!(
        false_alarms <= 2,
        "{false_alarms} of 16 bare spans called TMDs"
    );
    // Where it decided, the fitted pair's TMD is the truth's.
    for o in tmds.iter().filter(found).filter(by_spectrum) {
        let truth = o.truth.expect("truth").f_tmd_hz;
        let f_t = o.f_tmd_hz.expect("an estimate");
        assert!(
            (f_t / truth - 1.0).abs() < 0.03,
            "{}: f_t {f_t} against {truth}",
            o.id
        );
    }
}

/// The `damping-ceiling` test spoke for a TMD.
fn by_damping(o: &&Outcome) -> bool {
    spoke_for_tmd(&o.evidence, "damping-ceiling")
}

/// 40 records with a Den Hartog TMD of μ 1-10 % and 40 bare (`light_tuned_draws`), decided
/// by default and with `identify.natural_damping_ceiling = 1` and
/// `identify.relative_damping_ceiling = 1000`, which turn the damping ceilings (absolute,
/// unfitted and relative) off: [TMDs, bare, TMDs with the ceilings off, bare with them off].
fn with_and_without_ceilings(seed: u64, excitation_weights: [f64; 3]) -> [Vec<Outcome>; 4] {
    let draws =
        |cfg: &WorkspaceConfig| light_tuned_draws(cfg, seed, excitation_weights, [0.01, 0.1], 40);
    let (tmds, bare) = draws(&WorkspaceConfig::default());
    let off = WorkspaceConfig::default()
        .with_sets(&[
            "identify.natural_damping_ceiling=1".to_string(),
            "identify.relative_damping_ceiling=1000".to_string(),
        ])
        .expect("sets");
    let (tmds_off, bare_off) = draws(&off);
    [tmds, bare, tmds_off, bare_off]
}

#[test]
fn tuned_tmds_of_one_to_ten_percent_are_found_by_their_merged_modes_damping() {
    // Ambient records and hammer tests: 40 with a Den Hartog TMD of μ 1-10 % (its pair's
    // modes damped at 3-11 %, beyond natural modes' 3 % ceiling) and 40 bare. Seed 13: not
    // a draw anything was tuned on (the ceiling's band-top condition came from seed 12).
    let [tmds, bare, tmds_off, _] = with_and_without_ceilings(13, [1.0, 1.0, 0.0]);
    let hits = tmds.iter().filter(found).count();
    let hits_by_damping = tmds.iter().filter(found).filter(by_damping).count();
    let false_alarms = bare.iter().filter(found).count();
    let bare_by_damping = bare.iter().filter(by_damping).count();
    let hits_off = tmds_off.iter().filter(found).count();
    eprintln!(
        "{hits} of 40 tuned TMDs found ({hits_by_damping} by the damping ceiling, {hits_off} \
         with it off); {false_alarms} of 40 bare spans called TMDs ({bare_by_damping} \
         positive by it)"
    );
    // Measured: 31 found, 19 by the ceiling, 18 with the ceilings and the relative damping
    // off; no bare span called a TMD (31, 18 and 18 with the ceilings alone off, before the
    // relative damping; 34, 18 and 23 before the set drew its higher mode).
    assert!(hits >= 30, "{hits} of 40 found");
    assert!(
        hits_by_damping >= 12,
        "{hits_by_damping} by the damping ceiling"
    );
    assert_eq!(
        bare_by_damping, 0,
        "the damping ceiling spoke for a bare span"
    );
    assert!(
        false_alarms <= 2,
        "{false_alarms} of 40 bare spans called TMDs"
    );
    assert_eq!(tmds_off.iter().filter(by_damping).count(), 0);
    assert!(
        hits_off + 6 <= hits,
        "{hits_off} found with the ceiling off"
    );
}

#[test]
fn a_lone_mode_damped_beyond_its_structures_other_modes_is_a_merged_pair() {
    // The development set's ranges with 2-3 stations, 400 records, seed 16 (not a draw
    // anything was tuned on), decided by default and with the relative damping off
    // (`identify.relative_damping_ceiling = 1000`). A TMD damps the mode it is tuned to and
    // leaves the structure's other modes as they were; natural modes of one structure are
    // damped within 4 times their median.
    let mut spec = development_spec(16);
    spec.ranges.stations = vec![2, 3];
    let cfg = WorkspaceConfig::default();
    let on = spec.evaluate(&cfg, 400).expect("draw");
    let off_cfg = cfg
        .with_sets(&["identify.relative_damping_ceiling=1000".to_string()])
        .expect("sets");
    let off = spec.evaluate(&off_cfg, 400).expect("draw");
    let count =
        |v: &[Outcome], label: bool| v.iter().filter(|o| o.label == label).filter(found).count();
    let by_relative = |label: bool| {
        on.iter()
            .filter(|o| o.label == label)
            .filter(found)
            .filter(|o| spoke_for_tmd(&o.evidence, "relative-damping"))
            .count()
    };
    let (tmds, tmds_off) = (count(&on, true), count(&off, true));
    let (bare, bare_off) = (count(&on, false), count(&off, false));
    let (tmds_rel, bare_rel) = (by_relative(true), by_relative(false));
    eprintln!(
        "TMDs found {tmds} ({tmds_rel} with the relative damping for them), {tmds_off} with it \
         off, of {}; bare spans called TMDs {bare} ({bare_rel}), {bare_off} with it off, of {}",
        on.iter().filter(|o| o.label).count(),
        on.iter().filter(|o| !o.label).count()
    );
    // Measured: 151 (58, 4 of them without a fit) and 135 of 216; bare 7 (1) and 7 of 184.
    // With the ceiling at 3
    // times: 156 (71) and 9 (3).
    assert!(
        tmds >= tmds_off + 12,
        "{tmds} against {tmds_off} with it off"
    );
    assert!(
        tmds_rel >= 50,
        "{tmds_rel} found with the relative damping for them"
    );
    assert!(
        bare <= bare_off + 3,
        "{bare} bare called, {bare_off} with it off"
    );
    assert!(
        bare_rel <= 4,
        "{bare_rel} bare called with the relative damping for them"
    );
    // Without a merged-pair fit such a TMD has no estimates; some are decided that way.
    let unfitted: Vec<&Outcome> = on
        .iter()
        .filter(|o| o.verdict == Verdict::TuningUnknown)
        .filter(|o| spoke_for_tmd(&o.evidence, "relative-damping"))
        .collect();
    eprintln!("{} found by it without a fit", unfitted.len());
    assert!(!unfitted.is_empty());
    for o in &unfitted {
        assert!(o.f_tmd_hz.is_none() && o.mass_ratio.is_none(), "{}", o.id);
    }
    // The lone mode's evidence adds up to the record's log-likelihood ratio.
    for o in on
        .iter()
        .filter(|o| o.evidence.iter().any(|e| e.test == "relative-damping") && !o.undecided)
    {
        let sum: f64 = o.evidence.iter().map(|e| e.llr).sum();
        assert!(
            (sum - o.llr).abs() < 1e-9,
            "{}: {sum} against {}",
            o.id,
            o.llr
        );
    }
}

#[test]
fn tuned_tmds_on_crossings_are_found_by_damping_where_the_spectrum_is_not_fitted() {
    // Crossings: 40 with a Den Hartog TMD of μ 1-10 % and 40 bare spans. A crossing's modes
    // are damped and short-lived, its Welch peaks span too few lines for the `merged-pair`
    // fit, so a merged pair has only its damping (beyond 5 % without a fit) to show; such a
    // TMD has no estimates. Seed 15: not a draw anything was tuned on.
    let [tmds, bare, tmds_off, bare_off] = with_and_without_ceilings(15, [0.0, 0.0, 1.0]);
    let unfitted = |o: &&Outcome| o.verdict == Verdict::TuningUnknown;
    let hits = tmds.iter().filter(found).count();
    let hits_unfitted = tmds.iter().filter(unfitted).count();
    let false_alarms = bare.iter().filter(found).count();
    let bare_unfitted = bare.iter().filter(unfitted).count();
    let hits_off = tmds_off.iter().filter(found).count();
    let false_alarms_off = bare_off.iter().filter(found).count();
    eprintln!(
        "{hits} of 40 tuned TMDs on crossings found ({hits_unfitted} without a spectrum fit, \
         {hits_off} with the ceilings off); {false_alarms} of 40 bare crossings called TMDs \
         ({bare_unfitted} without a fit; {false_alarms_off} with the ceilings off)"
    );
    // Measured: 19 found, 5 of them without a fit, 5 with the ceilings and the relative
    // damping off; 1 bare crossing called a TMD, without a fit, none with them off (18, 5
    // and 5 found before the relative damping). Before: 1 bare crossing
    // called a TMD, without a fit, none with the ceilings off (3, 1 and 1 before the merged
    // pair's fitted pair was checked for drift). Before the set drew its higher
    // mode: 6 without a fit, 4 with the ceilings off; bare, none without a fit, 2 with them
    // off. A pair beside the damped mode that takes turns leaves a record undecided; a mass
    // crossing a bare span smears its mode into a damped-looking one: crossings are the
    // blind decision's weakest family (the README).
    assert!(hits >= 15, "{hits} of 40 found");
    assert!(
        hits_unfitted >= 4,
        "{hits_unfitted} found without a spectrum fit"
    );
    assert!(
        hits_off + 10 <= hits,
        "{hits_off} found with the ceilings off"
    );
    assert!(
        bare_unfitted <= 1,
        "{bare_unfitted} bare crossings called TMDs without a fit"
    );
    assert!(
        false_alarms <= 4,
        "{false_alarms} of 40 bare crossings called TMDs"
    );
    assert_eq!(tmds_off.iter().filter(unfitted).count(), 0);
    // A TMD found without a fit has no estimates, and says why.
    for o in tmds.iter().chain(&bare).filter(unfitted) {
        assert!(o.f_tmd_hz.is_none() && o.mass_ratio.is_none(), "{}", o.id);
        assert!(
            spoke_for_tmd(&o.evidence, "damping-ceiling")
                || spoke_for_tmd(&o.evidence, "relative-damping"),
            "{}",
            o.id
        );
    }
}

#[test]
fn a_bad_spec_names_its_file_and_field() {
    let dir = std::env::temp_dir().join("spanlab-bad-detection-spec");
    std::fs::create_dir_all(&dir).expect("dir");
    let good = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../datasets/tmd-detection.toml"),
    )
    .expect("spec");
    let bad = dir.join("spec.toml");
    std::fs::write(&bad, good.replace("stations = [1, 2, 3]", "stations = [4]")).expect("write");
    let e = spanlab_workbench::detection_set::DetectionSetSpec::read(&bad)
        .expect_err("a station count of 4")
        .to_string();
    assert!(e.contains("spec.toml") && e.contains("stations"), "{e}");
    // A misspelt key is refused, not ignored.
    std::fs::write(&bad, good.replace("tuning = ", "tunning = ")).expect("write");
    let e = spanlab_workbench::detection_set::DetectionSetSpec::read(&bad)
        .expect_err("a misspelt key")
        .to_string();
    assert!(
        e.contains("spec.toml") && e.contains("unknown field `tunning`"),
        "{e}"
    );
}

#[test]
fn a_mass_crossing_is_not_read_as_a_merged_pair() {
    // 200 crossings of bare spans and 200 of spans with a TMD, 2-3 stations, seed 14 (not a
    // draw anything was tuned on). The mass smears the fundamental over the frequencies it
    // pulls it to, and the merged-pair test can fit that smear with a structure + TMD. The
    // fitted pair's two frequencies then take turns in the record, as an identified pair's do
    // under the drift test. Before the drift test also ran on the fitted pair, 16 of the bare
    // 200 were called TMDs, 10 of them by the merged-pair test; since, 9 and 3. The TMDs
    // found went from 50 to 48 of 200 (2 more undecided). Since the lone mode is looked for
    // within 1.5 times the lowest mode (`lone_max_over_lowest`): 6 and 2 bare, 45 TMDs (the
    // floor below was 45 and is 42 since; the false alarms' ceiling came down from 11 to 8).
    // With the relative damping: 7 and 2 bare, 46 TMDs (with its ceiling at 3 times: 8 and 57;
    // its first build, weighing the damping against the other modes' by two log-normals,
    // called 15 of these bare crossings TMDs).
    let outcomes = bare_spans(14, [0.0, 0.0, 1.0], 200, |_| {});
    let false_alarms: Vec<_> = outcomes.iter().filter(found).collect();
    let by_merged_pair = false_alarms
        .iter()
        .filter(|o| spoke_for_tmd(&o.evidence, "merged-pair"))
        .count();
    eprintln!(
        "{} of 200 bare crossings called TMDs, {by_merged_pair} by the merged-pair test",
        false_alarms.len()
    );
    assert!(false_alarms.len() <= 8, "{} of 200", false_alarms.len());
    assert!(
        by_merged_pair <= 5,
        "{by_merged_pair} of 200 by the merged-pair test"
    );
    let mut spec = development_spec(14);
    let r = &mut spec.ranges;
    r.tmd_fraction = 1.0;
    r.excitation_weights = [0.0, 0.0, 1.0];
    r.stations = vec![2, 3];
    let tmds = spec
        .evaluate(&WorkspaceConfig::default(), 200)
        .expect("draw");
    let found_n = tmds.iter().filter(found).count();
    eprintln!("{found_n} of 200 TMD crossings found");
    assert!(found_n >= 42, "{found_n} of 200 TMD crossings found");
}
