//! Recordings decoded with rerun's own decoder: entity paths, component types, row counts
//! and values against the simulation they came from.

use std::path::PathBuf;

use spanlab_identify::{AnalysisConfig, ChannelAnalysis, IdentifyConfig, Trace, identify_record};
use spanlab_model::{Scenario, SolverOptions, simulate};
use spanlab_rerun::{
    Layout, Recorder, RunData, SceneOptions, Sinks, log_run, model_tracks, read_scalars,
    read_summary, send_layout,
};

/// Where the tests' recordings go: `$SPANLAB_RRD_DIR` (CI checks every file there with
/// `rerun rrd verify`), else a folder under the target directory.
fn rrd_dir() -> PathBuf {
    let dir = std::env::var_os("SPANLAB_RRD_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            std::env::temp_dir().join(format!("spanlab-rerun-tests-{}", std::process::id()))
        });
    std::fs::create_dir_all(&dir).expect("rrd dir");
    dir
}

struct Paper {
    scenario: Scenario,
    response: spanlab_model::Response,
    channels: Vec<ChannelAnalysis>,
    result: spanlab_identify::RecordResult,
    trace: Trace,
}

fn paper() -> Paper {
    let scenario = Scenario::default();
    let response = simulate(&scenario, &SolverOptions::default()).expect("simulate");
    let fs = 1.0 / scenario.time.dt_s;
    let typed = response.channels();
    let channels: Vec<ChannelAnalysis> = typed
        .iter()
        .map(|c| {
            ChannelAnalysis::compute(&c.name, &c.samples, fs, &AnalysisConfig::default())
                .expect("spectra")
        })
        .collect();
    let beam: Vec<(&str, &[f64])> = typed
        .iter()
        .filter(|c| c.on_structure())
        .map(|c| (c.name.as_str(), c.samples.as_slice()))
        .collect();
    let result = identify_record(
        &beam,
        fs,
        &IdentifyConfig::default(),
        &AnalysisConfig::default(),
        None,
    )
    .expect("identify");
    let trace = Trace::from_scenario(&scenario, 0.25).expect("trace");
    Paper {
        scenario,
        response,
        channels,
        result,
        trace,
    }
}

/// The paper run's recording data, with the blind decision `tmd` when given.
fn run_data<'a>(p: &'a Paper, tmd: Option<&'a spanlab_identify::TmdDecision>) -> RunData<'a> {
    RunData {
        tmd: tmd.map(|d| (d, true)),
        prefix: String::new(),
        title: "paper".into(),
        simulation: Some((&p.scenario, &p.response)),
        channels: &p.channels,
        legends: p.channels.iter().map(|c| c.name.clone()).collect(),
        tmd_channels: p.response.tmds.iter().map(|t| t.name.clone()).collect(),
        band_hz: (1.0, 50.0),
        model: model_tracks(&p.trace, true),
        identification: Some((9.79, &p.result)),
        scene: SceneOptions::default(),
        modes: None,
    }
}

fn write(p: &Paper, sinks: &Sinks) -> spanlab_rerun::Finished {
    let rec = Recorder::open("spanlab-test", "paper run", sinks).expect("open");
    let (layout, scene) = log_run(rec.stream(), &run_data(p, None)).expect("log");
    assert_eq!(scene.expect("scene").exaggeration, 500.0);
    send_layout(rec.stream(), &Layout::Runs(vec![layout])).expect("layout");
    rec.finish().expect("finish")
}

#[test]
fn the_paper_run_decodes_to_the_logged_entities_rows_and_values() {
    let p = paper();
    let path = rrd_dir().join("paper-run.rrd");
    let done = write(
        &p,
        &Sinks {
            rrd: Some(path.clone()),
            ..Sinks::default()
        },
    );
    let (written, bytes) = done.rrd.expect("file");
    assert_eq!(written, path);
    assert!(bytes > 100_000 && bytes < 20_000_000, "{bytes} bytes");
    let s = read_summary(&path).expect("decode");
    assert!(s.application_ids.contains("spanlab-test"));
    assert!(
        s.blueprint_chunks > 0 && s.blueprint_activations == 1,
        "{s:?}"
    );

    let n = p.response.time_s.len();
    let e = |path: &str| {
        s.entities
            .get(path)
            .unwrap_or_else(|| panic!("no entity {path}: {:?}", s.entities.keys()))
    };
    // Sensors: one row per sample, on the time timeline.
    for ch in ["/sensors/L1", "/sensors/Q3", "/sensors/tmd1"] {
        let x = e(ch);
        assert_eq!(x.temporal_rows, n, "{ch}");
        assert!(x.timelines.contains("time"));
        assert!(
            x.component_types.contains("rerun.components.Scalar"),
            "{ch}: {x:?}"
        );
    }
    let l1 = read_scalars(&path, "/sensors/L1").expect("scalars");
    assert_eq!(l1, p.response.stations[0].acceleration_m_per_s2);
    // The beam shape at ≥ 30 frames/s (every 4th sample of 128 Hz = 32 frames/s).
    let beam = e("/structure/beam/deflected");
    assert_eq!(beam.temporal_rows, n.div_ceil(4));
    assert!(
        beam.component_types
            .contains("rerun.components.LineStrip3D")
    );
    assert!(
        e("/structure/moving_mass")
            .component_types
            .contains("rerun.components.HalfSize3D")
    );
    assert_eq!(
        e("/structure/tmds/tmd1/spring").temporal_rows,
        n.div_ceil(4)
    );
    assert_eq!(e("/structure/stations").temporal_rows, n.div_ceil(4));
    assert!(e("/structure/supports").static_rows > 0);
    // Spectra: an image per channel with its axes stated, a PSD bar chart, ridges.
    for ch in ["L1", "Q3", "tmd1"] {
        let img = e(&format!("/spectra/{ch}/spectrogram"));
        assert!(
            img.component_types.contains("rerun.components.ImageBuffer"),
            "{img:?}"
        );
        assert!(
            e(&format!("/spectra/{ch}/spectrogram/axes"))
                .component_types
                .contains("rerun.components.Text")
        );
        assert!(
            e(&format!("/spectra/{ch}/psd"))
                .component_types
                .contains("rerun.components.TensorData")
        );
        assert_eq!(
            e(&format!("/spectra/{ch}/spectrogram/cursor")).temporal_rows,
            p.channels[0].spectrogram.times_s.len()
        );
    }
    assert!(s.entities.contains_key("/frequencies/L1/ridge_1"));
    assert_eq!(
        e("/frequencies/model/track_2").temporal_rows,
        p.trace.times_s.len()
    );
    // Identification: decision and the split as scalars.
    assert_eq!(
        read_scalars(&path, "/identification/tmd_present").expect("s"),
        vec![1.0]
    );
    let f_low = read_scalars(&path, "/identification/L1/f_low_hz").expect("s");
    assert!((f_low[0] - 7.15).abs() < 0.3, "{f_low:?}");
    let f_high = read_scalars(&path, "/identification/L1/f_high_hz").expect("s");
    assert!((f_high[0] - 14.4).abs() < 0.5, "{f_high:?}");
    // The TMD's energy flow, value for value.
    let flow = read_scalars(&path, "/tmd_energy/tmd1/flow").expect("s");
    assert_eq!(flow, p.response.tmds[0].energy_flow_j);
    assert_eq!(
        read_scalars(&path, "/tmd_force/tmd1").expect("s"),
        p.response.tmds[0].contact_force_n
    );
}

#[test]
fn a_decided_pair_is_drawn_on_the_stations_spectra_only() {
    // The paper's as-built TMD as a decision would give it (DESIGN.md §3: f_s 9.8 Hz,
    // f_t 10.54 Hz, μ_m 0.47, ξ_t 0.75 %), its pair from the two-DOF poles.
    use spanlab_identify::blind::Estimate;
    use spanlab_identify::{TmdDecision, TwoDof};
    let p = paper();
    let sys = TwoDof {
        f_structure_hz: 9.8,
        structure_damping_ratio: 0.005,
        f_tmd_hz: 10.54,
        tmd_damping_ratio: 0.0075,
        mass_ratio: 0.47,
    };
    let poles = sys.poles().expect("a pair");
    let at = |v: f64| {
        Some(Estimate {
            value: v,
            lo: v,
            hi: v,
        })
    };
    let mut d = TmdDecision::undecided(String::new(), Vec::new());
    d.present = true;
    d.pair_hz = Some((poles.f_low_hz, poles.f_high_hz));
    d.f_structure_hz = at(sys.f_structure_hz);
    d.f_tmd_hz = at(sys.f_tmd_hz);
    d.modal_mass_ratio = at(sys.mass_ratio);
    d.tmd_damping_ratio = at(sys.tmd_damping_ratio);
    d.structure_damping_ratio = Some(sys.structure_damping_ratio);
    let path = rrd_dir().join("paper-pair.rrd");
    for (decision, drawn) in [(Some(&d), true), (None, false)] {
        let rec = Recorder::open(
            "spanlab-test",
            "pair",
            &Sinks {
                rrd: Some(path.clone()),
                ..Sinks::default()
            },
        )
        .expect("open");
        let (layout, _) = log_run(rec.stream(), &run_data(&p, decision)).expect("log");
        assert_eq!(layout.pair_spectrum, drawn);
        send_layout(rec.stream(), &Layout::Runs(vec![layout])).expect("layout");
        rec.finish().expect("finish");
        let s = read_summary(&path).expect("decode");
        let base = "/identification/spectrum";
        for part in ["frame", "ticks", "two_dof", "pair", "labels"] {
            let e = format!("{base}/{part}");
            assert_eq!(s.entities.contains_key(&e), drawn, "{e}");
        }
        // The stations' PSDs, not the TMD mass's (the simulation's TMD is not a station).
        for c in &p.channels {
            let e = format!("{base}/psd/{}", c.name);
            let station = !p.response.tmds.iter().any(|t| t.name == c.name);
            assert_eq!(s.entities.contains_key(&e), drawn && station, "{e}");
        }
    }
}

#[test]
fn an_unreachable_viewer_is_reported_and_the_file_is_still_finished() {
    let p = paper();
    let l = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
    let port = l.local_addr().expect("addr").port();
    drop(l);
    let path = rrd_dir().join("paper-run-no-viewer.rrd");
    let done = write(
        &p,
        &Sinks {
            rrd: Some(path.clone()),
            connect: Some(format!("rerun+http://127.0.0.1:{port}/proxy")),
            spawn: false,
        },
    );
    let err = done.stream_error.expect("reported");
    assert!(
        err.contains("no Rerun viewer answers") && err.contains(&port.to_string()),
        "{err}"
    );
    assert!(done.streamed_to.is_none());
    let s = read_summary(&path).expect("a complete file");
    assert!(s.entities.contains_key("/sensors/L1"));
}

#[test]
fn a_failed_run_leaves_no_file_under_the_final_name() {
    let dir = rrd_dir().join(format!("abandoned-{}", std::process::id()));
    let path = dir.join("never.rrd");
    let rec = Recorder::open(
        "spanlab-test",
        "abandoned",
        &Sinks {
            rrd: Some(path.clone()),
            ..Sinks::default()
        },
    )
    .expect("open");
    rec.abandon();
    assert!(!path.exists());
    let leftovers: Vec<_> = std::fs::read_dir(&dir).expect("dir").collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    // Nor does a panic while logging: the recorder is dropped unfinished.
    let panicking = path.clone();
    let caught = std::panic::catch_unwind(move || {
        let _rec = Recorder::open(
            "spanlab-test",
            "panics",
            &Sinks {
                rrd: Some(panicking),
                ..Sinks::default()
            },
        )
        .expect("open");
        panic!("a failure while logging");
    });
    assert!(caught.is_err());
    assert!(!path.exists());
    assert_eq!(std::fs::read_dir(&dir).expect("dir").count(), 0);
    std::fs::remove_dir(&dir).expect("empty");
    // An unwritable destination fails at open, naming the file.
    let e = Recorder::open(
        "spanlab-test",
        "x",
        &Sinks {
            rrd: Some("/proc/spanlab/x.rrd".into()),
            ..Sinks::default()
        },
    )
    .err()
    .expect("unwritable");
    assert!(e.to_string().contains("/proc/spanlab/x.rrd"), "{e}");
}
