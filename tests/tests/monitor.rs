//! `monitor`: a TMD drifting out of tune, record by record. Six ten-minute-class ambient
//! records (600 s each) of the paper's beam carrying a μ = 0.05 TMD whose frequency
//! falls from 9.5 to 9.0 Hz (a spring losing stiffness); the monitoring table must follow
//! the configured frequency (the truth, set in the scenario) record by record.

use spanlab_model::{Labels, Unit};
use spanlab_signal::SensorModel;
use spanlab_workbench::load::LoadRequest;
use spanlab_workbench::monitor::{MonitorRequest, monitor};
use spanlab_workbench::simulate::{TmdChoice, scenario_for};
use spanlab_workbench::sweep::measure;
use spanlab_workbench::{Log, Verbosity, WorkspaceConfig};

#[test]
fn monitoring_follows_a_tmd_drifting_out_of_tune() {
    let dir = std::env::temp_dir().join("spanlab-monitor-test");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    let cfg = WorkspaceConfig::default();
    let beam = &cfg.scenario.beam;
    let phi = (std::f64::consts::PI * 2.70 / beam.length_m).sin();
    let mu = 0.05;
    let m = mu * beam.mass_kg() / 2.0 / (phi * phi);
    let xi = spanlab_identify::den_hartog(mu).1;
    let truth: Vec<f64> = (0..6).map(|k| 9.5 - 0.1 * k as f64).collect();
    for (k, f_t) in truth.iter().enumerate() {
        let sets = [
            "moving_mass.mass_kg=0".to_string(),
            "time.duration_s=600".into(),
            "ambient.psd_n2_per_hz=4".into(),
            "ambient.band_hz=[1.0, 50.0]".into(),
            "ambient.spread_points=8".into(),
            format!("ambient.seed={}", 40 + k),
            "tmds.0.position_m=2.7".into(),
            format!("tmds.0.mass_kg={m}"),
            format!(
                "tmds.0.stiffness_n_per_m={}",
                m * (2.0 * std::f64::consts::PI * f_t).powi(2)
            ),
            format!("tmds.0.damping_ratio={xi}"),
        ];
        let c = cfg.with_sets(&sets).expect("sets");
        let s = scenario_for(&c, TmdChoice::Configured).expect("scenario");
        // Structure channels only, as a field record has.
        let mut rec = measure(
            &format!("day{k}"),
            &s,
            &Labels::of(&s),
            &SensorModel::default(),
        )
        .expect("record");
        rec.channels.retain(|c| c.on_structure());
        spanlab_data::write_record(&rec, &dir.join(format!("day{k}.parquet"))).expect("write");
    }
    let mut files: Vec<_> = (0..6)
        .rev()
        .map(|k| dir.join(format!("day{k}.parquet")))
        .collect();
    files.push(dir.join("day0.parquet"));
    files.pop(); // given out of order: monitor sorts by name
    let req = MonitorRequest {
        load: LoadRequest {
            files,
            unit: Unit::MPerS2,
            ..LoadRequest::default()
        },
        f0_hz: None,
        out: dir.join("monitor.parquet"),
        figure: Some(dir.join("monitor.png")),
    };
    let rows = monitor(&cfg, &req, Log(Verbosity::Quiet)).expect("monitor");
    assert_eq!(rows.len(), 6);
    for (r, f_t) in rows.iter().zip(&truth) {
        assert!(
            r.file.ends_with(&format!("day{}.parquet", r.index)),
            "{}",
            r.file
        );
        let est = r.estimates[1].expect("f_t").value;
        assert!(r.present, "{}: {}", r.file, r.verdict);
        assert!(
            (est / f_t - 1.0).abs() < 0.04,
            "{}: f_t {est} vs {f_t}",
            r.file
        );
    }
    // The drift shows: the last record's TMD is clearly below the first's.
    let first = rows[0].estimates[1].expect("f_t").value;
    let last = rows[5].estimates[1].expect("f_t").value;
    assert!(first - last > 0.25, "{first} → {last}");
    let df = spanlab_data::table::read_table(&req.out).expect("table");
    assert_eq!(df.height(), 6);
    for c in [
        "time",
        "tmd_present",
        "probability",
        "verdict",
        "f_tmd_hz",
        "f_tmd_hz_lo",
        "f_tmd_hz_hi",
        "tmd_damping_ratio",
    ] {
        assert!(df.column(c).is_ok(), "column {c}");
    }
    let png = std::fs::read(dir.join("monitor.png")).expect("figure");
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
}
