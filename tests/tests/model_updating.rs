//! Model updating (`analyze --trace` on a measured record): the configured TMD's frequency,
//! damping and mass fitted on the configured crossing, checked on the paper's reference
//! records against their manifest's labels (the parameters they were simulated with, before
//! the G-Link-200 noise and quantisation) and against the closed-form modal mass ratio.

use std::path::PathBuf;

use spanlab_data::Record;
use spanlab_identify::{Verdict, den_hartog};
use spanlab_model::Scenario;
use spanlab_model::validation::modal_mass_ratio;
use spanlab_workbench::analysis::{analyse, identify};
use spanlab_workbench::analyze::{measured_run, run_identify};
use spanlab_workbench::load::{LoadRequest, load_records};
use spanlab_workbench::{Log, Run, Verbosity, WorkspaceConfig};

/// The paper's reference records (`datasets/paper-reference`), with their labels.
fn paper_records() -> Vec<Record> {
    let manifest =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../datasets/paper-reference/manifest.toml");
    load_records(
        &LoadRequest {
            files: vec![manifest],
            ..LoadRequest::default()
        },
        Log(Verbosity::Quiet),
    )
    .expect("manifest")
}

/// `rec` analysed as a measured record and identified with the trace (model updating on
/// `cfg`'s crossing): the run, and the identification's outcome.
fn updated(
    cfg: &WorkspaceConfig,
    rec: Record,
    title: &str,
) -> (Run, spanlab_workbench::Result<()>) {
    let ident = run_identify(cfg, None, None, None).expect("identify settings");
    let mut run = measured_run(rec, title.into(), ident, None);
    analyse(cfg, &mut run).expect("spectra");
    let outcome = identify(cfg, &mut run, true);
    (run, outcome)
}

#[test]
fn the_papers_den_hartog_retune_and_as_built_tmd_are_found_by_model_updating() {
    let records = paper_records();
    assert_eq!(records.len(), 10);
    // The closed form m_t φ₁(x_t)², φ₁ = √(2/(ρAL)) sin(πx/L) (DESIGN.md §3), for the
    // paper's TMD (27.8 kg at 2.70 m).
    let default = Scenario::default();
    let mu = modal_mass_ratio(&default, &default.tmds[0]);
    let mut retunes = 0;
    for rec in records {
        let labels = rec.labels.clone();
        let id = rec.id.clone();
        let mut cfg = WorkspaceConfig::default();
        cfg.scenario.moving_mass.mass_kg = labels.mass_kg.expect("mass label");
        cfg.scenario.moving_mass.speed_m_per_s = labels.speed_m_per_s.expect("speed label");
        let (run, outcome) = updated(&cfg, rec, &id);
        outcome.expect("model updating");
        let d = run.tmd.as_ref().expect("decision");
        assert_eq!(d.evidence[0].test, "model-updating", "{id}: {d:#?}");
        if labels.tmd_present != Some(true) {
            assert!(!d.present && d.probability < 0.5, "{id}: {d:#?}");
            assert_eq!(d.verdict, Verdict::NoTmd);
            continue;
        }
        assert!(d.present && d.probability > 0.99, "{id}: {d:#?}");
        let (ft, xi) = (
            labels.tmd_frequency_hz.expect("f_t label"),
            labels.tmd_damping_ratio.expect("ξ_t label"),
        );
        let ft_hat = d.f_tmd_hz.expect("f_t").value;
        let xi_hat = d.tmd_damping_ratio.expect("ξ_t").value;
        let mu_hat = d.modal_mass_ratio.expect("μ").value;
        assert!(
            (ft_hat / ft - 1.0).abs() < 0.04,
            "{id}: f_t {ft_hat} vs {ft}"
        );
        assert!(
            (xi_hat / xi - 1.0).abs() < 0.15,
            "{id}: ξ_t {xi_hat} vs {xi}"
        );
        assert!((mu_hat / mu - 1.0).abs() < 0.08, "{id}: μ {mu_hat} vs {mu}");
        if xi > 0.1 {
            // The paper's retune (f_t 7.90 Hz, ξ_t 0.27) takes μ = m_t/(ρAL) = 0.24, the
            // beam's whole mass; against the modal μ_m ≈ 0.47 at the TMD's station Den
            // Hartog's optimum is f_s/(1 + μ_m) ≈ 6.65 Hz, so the retune is tuned high.
            retunes += 1;
            let f_s = d.f_structure_hz.expect("f_s").value;
            let f_opt = den_hartog(mu).0 * f_s;
            assert!(ft / f_opt > 1.15, "{id}: f_opt {f_opt}");
            assert_eq!(d.verdict, Verdict::DetunedHigh, "{id}: {}", d.reason);
        }
    }
    assert_eq!(retunes, 4);
}

#[test]
fn a_record_of_another_crossing_is_refused_with_the_keys_to_set() {
    let records = paper_records();
    // A 0.50 m/s crossing (14.7 s) against the configured 0.33 m/s (20.7 s).
    let rec = records
        .into_iter()
        .find(|r| r.labels.speed_m_per_s == Some(0.5))
        .expect("a 0.5 m/s record");
    let (_, outcome) = updated(&WorkspaceConfig::default(), rec, "fast");
    let e = format!("{:#}", outcome.expect_err("mismatch"));
    assert!(
        e.contains("moving_mass.speed_m_per_s") && e.contains("14.7 s"),
        "{e}"
    );
}

#[test]
fn a_record_that_starts_late_or_early_is_placed_on_the_models_clock() {
    let records = paper_records();
    let rec = records
        .into_iter()
        .find(|r| r.id == "m27_v050_den-hartog")
        .expect("the 0.50 m/s retune");
    let fs = rec.fs_hz;
    let mut cfg = WorkspaceConfig::default();
    cfg.scenario.moving_mass.speed_m_per_s = 0.5;
    // Started 0.5 s after the mass entered (64 samples dropped); started 0.3125 s before it
    // (a lead-in of 40 samples, the record's own last ones: its noise and a faint ring).
    for (name, shift_s) in [("late", 0.5f64), ("early", -0.3125)] {
        let mut r = rec.clone();
        for c in &mut r.channels {
            let k = (shift_s.abs() * fs).round() as usize;
            c.samples = if shift_s > 0.0 {
                c.samples[k..].to_vec()
            } else {
                let lead = c.samples[c.samples.len() - k..].to_vec();
                lead.into_iter().chain(c.samples.iter().copied()).collect()
            };
        }
        let (run, outcome) = updated(&cfg, r, name);
        outcome.expect("model updating");
        let d = run.tmd.as_ref().expect("decision");
        let says = &d.evidence[0].says;
        assert!(
            says.contains(&format!("its start at {shift_s:+.3} s")),
            "{name}: {says}"
        );
        let ft = d.f_tmd_hz.expect("f_t").value;
        let xi = d.tmd_damping_ratio.expect("ξ_t").value;
        assert!((ft / 7.90 - 1.0).abs() < 0.04, "{name}: f_t {ft}");
        assert!((xi / 0.2693 - 1.0).abs() < 0.15, "{name}: ξ_t {xi}");
    }
}
