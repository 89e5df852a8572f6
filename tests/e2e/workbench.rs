//! End-to-end tests of the workbench: the `spanlab` binary runs each shipped pipeline (the
//! classifier sweep in a reduced form), every output is checked to exist and parse, and the
//! JSON summaries are snapshotted (insta, floats rounded to 4 significant digits). Also:
//! `validate`, configuration errors, and streaming to an unreachable viewer.
//!
//! This file is compiled as a test of the spanlab-cli package (so that Cargo builds the
//! binary for it); it lives in the workspace's top-level `tests/`.

mod common;

use serde_json::Value;

use common::{check_png, ok, out_dir, read_json, repo, spanlab};

/// Rounds every float to 4 significant digits (and -0 to 0) so snapshots survive the last
/// bits of floating point.
fn rounded(v: &Value) -> Value {
    match v {
        Value::Number(n) if n.is_f64() => {
            let x = n.as_f64().unwrap_or(f64::NAN);
            if x == 0.0 || !x.is_finite() {
                return serde_json::json!(0.0);
            }
            let digits = 3 - x.abs().log10().floor() as i32;
            let p = 10f64.powi(digits);
            serde_json::json!((x * p).round() / p)
        }
        Value::Array(a) => Value::Array(a.iter().map(rounded).collect()),
        Value::Object(o) => Value::Object(o.iter().map(|(k, v)| (k.clone(), rounded(v))).collect()),
        other => other.clone(),
    }
}

fn outputs(summary: &Value, kind: &str) -> Vec<String> {
    summary["outputs"][kind]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|v| v.as_str().map(String::from))
                .collect()
        })
        .unwrap_or_default()
}

#[test]
fn the_paper_pipeline_writes_its_recording_figures_features_and_summary() {
    let out = out_dir("paper");
    let copy = out.join("copy/paper-copy.rrd");
    let o = spanlab(
        &[
            "run",
            "pipelines/paper.toml",
            "--out",
            out.to_str().expect("utf8"),
            "--rrd",
            copy.to_str().expect("utf8"),
        ],
        &repo(),
    );
    ok(&o);
    // `run --rrd` saves a copy of the log stage's recording.
    assert_eq!(
        std::fs::read(&copy).expect("copy"),
        std::fs::read(out.join("paper.rrd")).expect("rrd")
    );
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(
        table.contains("[yes] the TMD splits the 9.8 Hz fundamental"),
        "{table}"
    );
    assert!(table.contains("first order"), "{table}");
    let summary = read_json(&out.join("summary.json"));

    // Every claim but the solver finding agrees with the paper.
    let claims = summary["claims"].as_array().expect("claims");
    assert_eq!(claims.len(), 6);
    for c in claims {
        let verdict = c["agrees"].as_str().expect("verdict");
        assert!(verdict == "yes" || verdict == "finding", "{c}");
    }
    // Figures.
    let figs = outputs(&summary, "figures");
    assert_eq!(figs.len(), 5);
    for f in &figs {
        check_png(&out.join(f));
    }
    // Features: one row per channel of the 11 runs (the bare run has no TMD channel).
    let df = spanlab_data::table::read_table(&out.join("features.parquet")).expect("parquet");
    assert_eq!(df.height(), 2 + 10 * 3);
    // The recording: three runs, each under /runs/<id>, with its scene and spectra.
    let rrd = spanlab_rerun::read_summary(&out.join("paper.rrd")).expect("rrd");
    for id in ["no_tmd", "as_built", "den_hartog"] {
        for e in [
            "structure/beam/deflected",
            "sensors/L1",
            "spectra/L1/spectrogram",
            "identification/summary",
        ] {
            let path = format!("/runs/{id}/{e}");
            assert!(rrd.entities.contains_key(&path), "no {path}");
        }
    }
    assert!(
        !rrd.entities
            .contains_key("/runs/no_tmd/tmd_energy/tmd1/flow")
    );
    assert!(
        rrd.entities
            .contains_key("/runs/as_built/tmd_energy/tmd1/flow")
    );
    insta::assert_json_snapshot!("paper_summary", rounded(&summary));
}

#[test]
fn the_classifier_dataset_pipeline_writes_a_labelled_feature_table_reduced() {
    let spec = std::fs::read_to_string(repo().join("pipelines/classifier-dataset.toml"))
        .expect("pipeline");
    assert!(spec.contains("n = 2000"));
    let out = out_dir("classifier");
    let reduced = out.join("classifier-reduced.toml");
    let field = repo().join("pipelines/field-sweep.toml");
    std::fs::write(
        &reduced,
        spec.replace("n = 2000", "n = 40").replace(
            "spec = \"field-sweep.toml\"",
            &format!("spec = {:?}", field.to_str().expect("utf8")),
        ),
    )
    .expect("write");
    let o = spanlab(
        &[
            "run",
            reduced.to_str().expect("utf8"),
            "--out",
            out.to_str().expect("utf8"),
            "-q",
        ],
        &repo(),
    );
    ok(&o);
    let summary = read_json(&out.join("summary.json"));
    let sweep = &summary["sweeps"][0];
    assert_eq!(sweep["scenarios"], 40);
    let df = spanlab_data::table::read_table(&out.join("sweep/features/shard=0/part-0.parquet"))
        .expect("parquet");
    assert_eq!(df.height() as u64, sweep["rows"].as_u64().expect("rows"));
    // One record-level row per scenario, with its truth; the blind decisions' confusion
    // counts every record once.
    let records =
        spanlab_data::table::read_table(&out.join("sweep/record_features/shard=0/part-0.parquet"))
            .expect("parquet");
    assert_eq!(records.height(), 40);
    let d = &sweep["detection"];
    let counted: u64 = [
        "true_positive",
        "false_positive",
        "false_negative",
        "true_negative",
    ]
    .iter()
    .map(|k| d[k].as_u64().expect("count"))
    .sum();
    assert_eq!(counted, 40, "{sweep}");
    let with_tmd =
        d["true_positive"].as_u64().expect("tp") + d["false_negative"].as_u64().expect("fn");
    assert!(
        (10..=30).contains(&with_tmd),
        "balanced labels: {with_tmd} of 40"
    );
    let rrd = spanlab_rerun::read_summary(&out.join("sweep/sweep.rrd")).expect("rrd");
    let score = &rrd.entities["/sweep/score/split_score"];
    assert_eq!(
        score.temporal_rows as u64,
        sweep["rows"].as_u64().expect("rows")
    );
    assert!(score.timelines.contains("case"));
    insta::assert_json_snapshot!("classifier_summary", rounded(&summary));
}

#[test]
fn the_real_bridge_pipeline_summarises_the_measured_records() {
    let real = repo().join("../shared/datasets/real");
    if !real.join("usc-footbridge-a-hammer/VI0.txt").exists() {
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "CI=true but the measured records are missing at {}",
            real.display()
        );
        eprintln!(
            "skipped: the measured records are not at {} (not shipped)",
            real.display()
        );
        return;
    }
    let out = out_dir("real-bridge");
    let o = spanlab(
        &[
            "run",
            "pipelines/real-bridge.toml",
            "--out",
            out.to_str().expect("utf8"),
        ],
        &repo(),
    );
    ok(&o);
    let summary = read_json(&out.join("summary.json"));
    let rows = summary["claims"].as_array().expect("modal rows");
    let (modes, channels): (Vec<&Value>, Vec<&Value>) =
        rows.iter().partition(|r| r.get("mode").is_some());
    assert_eq!(channels.len(), 4);
    // The modes stages: footbridge A's first two modes (held in detail by real_data.rs).
    let hammer: Vec<f64> = modes
        .iter()
        .filter(|r| r["run"] == "hammer")
        .filter_map(|r| r["frequency_hz"].as_f64())
        .collect();
    assert!(
        hammer.iter().any(|f| (f - 11.9).abs() < 0.15)
            && hammer.iter().any(|f| (f - 17.3).abs() < 0.3),
        "{hammer:?}"
    );
    assert!(modes.iter().any(|r| r["run"] == "shaker"));
    let runs = summary["runs"].as_array().expect("runs");
    assert!(
        runs.iter().all(|r| r["modes"]["modes"].is_array()),
        "modes per run"
    );
    for r in channels.iter().filter(|r| r["run"] == "hammer") {
        let f = r["fundamental_hz"].as_f64().expect("f");
        let xi = r["damping_ratio"].as_f64().expect("damping");
        assert!((f - 11.9).abs() < 0.2 && (0.008..0.02).contains(&xi), "{r}");
    }
    for f in outputs(&summary, "figures") {
        check_png(&out.join(f));
    }
    let df = spanlab_data::table::read_table(&out.join("features.parquet")).expect("parquet");
    assert_eq!(df.height(), 4);
    let rrd = spanlab_rerun::read_summary(&out.join("real-bridge.rrd")).expect("rrd");
    assert!(
        rrd.entities
            .contains_key("/runs/shaker/spectra/a0/spectrogram")
    );
    assert!(!rrd.entities.keys().any(|k| k.contains("/structure/")));
    assert!(
        rrd.entities
            .contains_key("/runs/hammer/modes/diagram/poles/stable"),
        "the modes tab: {:?}",
        rrd.entities
            .keys()
            .filter(|k| k.contains("modes"))
            .collect::<Vec<_>>()
    );
    // Footbridge A carries no TMD: with the pipeline's prior (11.9 Hz) its PSD test sees
    // a "split" (11.9 and 17.3 Hz), which the modes' different shapes overrule.
    let hammer = summary["runs"]
        .as_array()
        .expect("runs")
        .iter()
        .find(|r| r["id"] == "hammer")
        .expect("hammer run");
    assert_eq!(hammer["identification"]["tmd_present"], false, "{hammer}");
    insta::assert_json_snapshot!("real_bridge_summary", rounded(&summary));
}

#[test]
fn the_ambient_pipeline_writes_field_records_whose_modes_are_the_models() {
    let out = out_dir("ambient");
    let o = spanlab(
        &[
            "run",
            "pipelines/ambient.toml",
            "--out",
            out.to_str().expect("utf8"),
        ],
        &repo(),
    );
    ok(&o);
    let summary = read_json(&out.join("summary.json"));
    let records = outputs(&summary, "records");
    assert_eq!(records.len(), 8, "{records:?}");
    for rel in &records {
        let rec = spanlab_data::read_record(&out.join(rel), &Default::default())
            .unwrap_or_else(|e| panic!("{rel}: {e}"));
        let secs = rec.samples() as f64 / rec.fs_hz;
        let want = if rel.contains("ambient") { 600.0 } else { 12.0 };
        assert!((secs - want).abs() < 0.05, "{rel}: {secs} s");
    }
    for f in outputs(&summary, "figures") {
        check_png(&out.join(f));
    }
    // The identified modes against the model's own eigenvalues (`spanlab eigen`).
    let eig = read_json_stdout(&spanlab(&["eigen", "--json"], &repo()));
    let bare = floats(&eig["without_tmd"]["frequencies_hz"]);
    let with = floats(&eig["with_tmd"]["frequencies_hz"]);
    let runs = summary["runs"].as_array().expect("runs");
    for r in runs {
        let found = floats(
            &r["modes"]["modes"]
                .as_array()
                .map(|m| m.iter().map(|m| m["frequency_hz"].clone()).collect())
                .unwrap_or(Value::Null),
        );
        let want = if r["id"].as_str().unwrap_or("").ends_with("tmd") {
            &with
        } else {
            &bare
        };
        for f in want {
            assert!(
                found.iter().any(|g| (g / f - 1.0).abs() < 0.005),
                "{}: no mode near {f:.3} Hz in {found:?}",
                r["id"]
            );
        }
    }
    let rrd = spanlab_rerun::read_summary(&out.join("ambient.rrd")).expect("rrd");
    assert!(
        rrd.entities
            .contains_key("/runs/ambient_tmd/modes/diagram/poles/stable")
    );
    assert!(
        rrd.entities
            .contains_key("/runs/hammer_bare/structure/beam/deflected")
    );
}

fn read_json_stdout(o: &std::process::Output) -> Value {
    ok(o);
    serde_json::from_slice(&o.stdout).expect("json")
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .map(|a| a.iter().filter_map(Value::as_f64).collect())
        .unwrap_or_default()
}

#[test]
fn validate_prints_every_closed_form_check_and_all_pass() {
    let o = spanlab(&["validate", "--json"], &repo());
    ok(&o);
    let v: Value = serde_json::from_slice(&o.stdout).expect("json");
    let checks = v["checks"].as_array().expect("checks");
    assert_eq!(checks.len(), 36, "{}", checks.len());
    assert_eq!(v["failed"], 0);
    for c in checks {
        assert_eq!(c["pass"], true, "{c}");
        assert!(c["reference"].as_str().is_some_and(|r| !r.is_empty()));
    }
    let table = spanlab(&["validate"], &repo());
    let text = String::from_utf8_lossy(&table.stdout);
    assert!(
        text.contains("expected") && text.contains("obtained") && text.contains("pass"),
        "{text}"
    );
}

#[test]
fn configuration_errors_name_the_file_the_key_and_the_range() {
    let dir = out_dir("bad-config");
    // A time step too coarse for the modes kept.
    let o = spanlab(&["eigen", "--set", "beam.modes=3"], &dir);
    assert_eq!(o.status.code(), Some(1));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("time.dt_s") && e.contains("beam.modes = 3") && e.contains("Nyquist"),
        "{e}"
    );
    // An unknown key and a wrong type in ./workspace.toml.
    let base = std::fs::read_to_string(repo().join("workspace.toml")).expect("defaults");
    std::fs::write(
        dir.join("workspace.toml"),
        base.replace("[analysis]", "[analysis]\nwindow_length = 2"),
    )
    .expect("w");
    let o = spanlab(&["eigen"], &dir);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("workspace.toml") && e.contains("window_length") && e.contains("analysis"),
        "{e}"
    );
    std::fs::write(
        dir.join("workspace.toml"),
        base.replace("mass_kg = 27.8", "mass_kg = \"heavy\""),
    )
    .expect("w");
    let e = String::from_utf8_lossy(&spanlab(&["eigen"], &dir).stderr).to_string();
    assert!(
        e.contains("tmds[0].mass_kg") || e.contains("tmds.0.mass_kg"),
        "{e}"
    );
    std::fs::write(
        dir.join("workspace.toml"),
        base.replace("mass_kg = 27.8", "mass_kg = -2.0"),
    )
    .expect("w");
    let e = String::from_utf8_lossy(&spanlab(&["eigen"], &dir).stderr).to_string();
    assert!(e.contains("mass_kg"), "{e}");
    std::fs::remove_file(dir.join("workspace.toml")).expect("rm");
    // A usage error exits with 2.
    assert_eq!(
        spanlab(&["simulate", "--tmd", "maybe"], &dir).status.code(),
        Some(2)
    );
}

#[test]
fn pipeline_errors_name_the_file_the_stage_and_the_fix() {
    let dir = out_dir("bad-pipeline");
    let p = dir.join("bad.toml");
    std::fs::write(
        &p,
        "name = \"bad\"\n[[stage]]\nkind = \"analyze\"\nruns = [\"ghost\"]\n",
    )
    .expect("w");
    let o = spanlab(&["run", p.to_str().expect("utf8")], &dir);
    assert_eq!(o.status.code(), Some(1));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("bad.toml") && e.contains("stage 1") && e.contains("ghost"),
        "{e}"
    );
    // A run used before the stage that defines it.
    std::fs::write(
        &p,
        "name = \"bad\"\n[[stage]]\nkind = \"analyze\"\nruns = [\"a\"]\n[[stage]]\nkind = \"simulate\"\nid = \"a\"\n",
    )
    .expect("w");
    let e = String::from_utf8_lossy(&spanlab(&["run", p.to_str().expect("utf8")], &dir).stderr)
        .to_string();
    assert!(
        e.contains("stage 1") && e.contains("no earlier simulate or load stage"),
        "{e}"
    );
    // Recording flags on a pipeline without a log stage.
    std::fs::write(
        &p,
        "name = \"bad\"\n[[stage]]\nkind = \"simulate\"\nid = \"a\"\n",
    )
    .expect("w");
    let o = spanlab(&["run", p.to_str().expect("utf8"), "--rrd", "x.rrd"], &dir);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("kind = \"log\""));
    std::fs::write(
        &p,
        "name = \"bad\"\n[[stage]]\nkind = \"simulate\"\nid = \"a\"\nspeed = 3\n",
    )
    .expect("w");
    let e = String::from_utf8_lossy(&spanlab(&["run", p.to_str().expect("utf8")], &dir).stderr)
        .to_string();
    assert!(e.contains("bad.toml") && e.contains("speed"), "{e}");
    // Missing measured records: where they were looked for and how to point at them.
    let o = spanlab(
        &[
            "run",
            "pipelines/real-bridge.toml",
            "--out",
            dir.join("r").to_str().expect("utf8"),
            "--set",
            "datasets.real=/nonexistent",
        ],
        &repo(),
    );
    assert_eq!(o.status.code(), Some(1));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("/nonexistent") && e.contains("datasets.real"),
        "{e}"
    );
    assert!(!dir.join("r/summary.json").exists());
}

#[test]
fn streaming_to_an_unreachable_viewer_fails_clearly_and_still_finishes_the_file() {
    let dir = out_dir("no-viewer");
    let port = {
        let l = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
        l.local_addr().expect("addr").port()
    };
    let rrd = dir.join("run.rrd");
    let url = format!("rerun+http://127.0.0.1:{port}/proxy");
    let o = spanlab(
        &[
            "simulate",
            "--rrd",
            rrd.to_str().expect("utf8"),
            "--connect",
            &url,
            "-q",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(1));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("no Rerun viewer answers") && e.contains(&url) && e.contains("is complete"),
        "{e}"
    );
    let s = spanlab_rerun::read_summary(&rrd).expect("complete recording");
    assert!(s.entities.contains_key("/structure/beam/deflected"));
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .expect("dir")
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".partial"))
        .collect();
    assert!(leftovers.is_empty());
}
