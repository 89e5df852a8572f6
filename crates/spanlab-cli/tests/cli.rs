//! End-to-end checks of the `spanlab` binary: JSON summaries, files, exit codes, messages.

use std::path::PathBuf;
use std::process::{Command, Output};

fn spanlab(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_spanlab"))
        .args(args)
        // Run outside the repository so that the embedded defaults are used.
        .current_dir(std::env::temp_dir())
        .output()
        .expect("run spanlab")
}

/// Runs `args`, which must succeed (the message on stderr otherwise).
fn succeeds(args: &[&str]) -> Output {
    let out = spanlab(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn json(args: &[&str]) -> serde_json::Value {
    serde_json::from_slice(&succeeds(args).stdout).expect("JSON on stdout")
}

/// Runs `args`, which must fail with status 1 and a message on stderr holding each of
/// `words`; returns the message.
fn fails_naming(args: &[&str], words: &[&str]) -> String {
    let r = spanlab(args);
    let err = String::from_utf8_lossy(&r.stderr).into_owned();
    assert_eq!(r.status.code(), Some(1), "{args:?}: {err}");
    for w in words {
        assert!(err.contains(w), "{args:?}: no {w:?} in {err}");
    }
    err
}

fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("spanlab-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("mkdir");
    d.join(name)
}

#[test]
fn eigen_json_gives_the_papers_frequencies() {
    let v = json(&["eigen", "--json"]);
    let bare = floats(&v["without_tmd"]["frequencies_hz"]);
    let with = floats(&v["with_tmd"]["frequencies_hz"]);
    // The paper's text: f1 = 9.80 Hz, f2 "around 39 Hz"; with the TMD "around 7 Hz and 14 Hz".
    assert!(
        (bare[0] - 9.80).abs() < 0.01 && (bare[1] - 39.0).abs() < 0.5,
        "{bare:?}"
    );
    assert!(
        (with[0] - 7.0).abs() < 0.5 && (with[1] - 14.0).abs() < 0.5,
        "{with:?}"
    );
    // Closed forms: the bare beam's (iπ/L)²√(EI/ρA)/2π, and the two-DOF pair of mode 1 and
    // the TMD (10.54 Hz, μ_m = 0.473): 7.150 and 14.441 Hz, within the second mode's 0.2 %.
    let f1 = (std::f64::consts::PI / 5.83).powi(2)
        * (198.5e9_f64 * 450e-8 / (7650.0 * 26e-4)).sqrt()
        / (2.0 * std::f64::consts::PI);
    assert!((bare[0] / f1 - 1.0).abs() < 1e-9 && (bare[1] / (4.0 * f1) - 1.0).abs() < 1e-9);
    assert!(
        (with[0] / 7.150 - 1.0).abs() < 2e-3 && (with[1] / 14.441 - 1.0).abs() < 2e-3,
        "{with:?}"
    );
    assert_eq!(floats(&v["with_tmd"]["damping_ratios"]).len(), 3);
}

#[test]
fn design_json_reproduces_table_3() {
    let v = json(&["design", "--json"]);
    let row = v["rows"]
        .as_array()
        .expect("rows")
        .iter()
        .find(|r| r["method"] == "den-hartog-paper")
        .expect("den hartog row");
    let f = row["frequency_hz"].as_f64().expect("f");
    let xi = row["damping_ratio"].as_f64().expect("xi");
    let k = row["stiffness_n_per_m"].as_f64().expect("k");
    assert_eq!(format!("{f:.2} {xi:.3} {:.1}", k / 1e3), "7.90 0.269 68.5");
    assert!((v["mass_ratio"].as_f64().expect("mu") - 0.24).abs() < 0.005);
}

#[test]
fn simulate_writes_the_documented_csv_and_summary() {
    let out = scratch("paper.csv");
    let v = json(&["simulate", "--out", out.to_str().expect("utf8"), "--json"]);
    let text = std::fs::read_to_string(&out).expect("csv written");
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("time_s,acc_L1_m_per_s2,acc_Q3_m_per_s2,acc_tmd1_m_per_s2")
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().expect("number")).collect())
        .collect();
    assert_eq!(rows.len() as u64, v["samples"].as_u64().expect("samples"));
    assert!((rows[1][0] - 1.0 / 128.0).abs() < 1e-15);
    let st = &v["stations"][0];
    let sum: f64 = rows.iter().map(|r| r[1] * r[1]).sum();
    let reported = st["sum_sq_acc_m2_per_s4"].as_f64().expect("sum");
    assert!((sum - reported).abs() < 1e-12 * reported);
    assert!(st["max_abs_acc_m_per_s2"].as_f64().expect("max") > 0.005);
}

#[test]
fn set_overrides_change_the_run_and_tmd_none_drops_the_channel() {
    let out = scratch("bare.csv");
    let o = out.to_str().expect("utf8");
    let v = json(&[
        "simulate",
        "--out",
        o,
        "--tmd",
        "none",
        "--set",
        "moving_mass.speed_m_per_s=0.5",
        "--json",
    ]);
    assert!((v["crossing_time_s"].as_f64().expect("t") - 5.83 / 0.5).abs() < 1e-12);
    let header = std::fs::read_to_string(&out).expect("csv");
    assert_eq!(
        header.lines().next(),
        Some("time_s,acc_L1_m_per_s2,acc_Q3_m_per_s2")
    );
}

#[test]
fn den_hartog_tmd_absorbs_more_than_the_as_built_one() {
    let out = scratch("dh.csv");
    let o = out.to_str().expect("utf8");
    let built = json(&["simulate", "--out", o, "--json"]);
    let dh = json(&["simulate", "--out", o, "--tmd", "den-hartog", "--json"]);
    let diss = |v: &serde_json::Value| v["tmds"][0]["dissipated_energy_j"].as_f64().expect("e");
    assert!(
        diss(&dh) > diss(&built),
        "{} vs {}",
        diss(&dh),
        diss(&built)
    );
}

#[test]
fn bad_input_is_an_error_naming_the_key_and_leaves_no_file() {
    let out = scratch("never.csv");
    let o = out.to_str().expect("utf8");
    fails_naming(
        &["simulate", "--out", o, "--set", "tmds.0.position_m=9"],
        &["tmds.0.position_m", "inside the span"],
    );
    assert!(!out.exists());
    fails_naming(&["eigen", "--set", "beam.lenght_m=3"], &["lenght_m"]);
    fails_naming(
        &["--config", "/nonexistent/workspace.toml", "eigen"],
        &["/nonexistent/workspace.toml"],
    );
    fails_naming(
        &[
            "simulate",
            "--out",
            o,
            "--solver",
            "paper",
            "--set",
            "beam.modes=8",
        ],
        &["too coarse for beam.modes = 8", "Nyquist"],
    );

    // A prior's error outside [0, 0.5) names the flag and the range.
    let spec = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../datasets/tmd-detection.toml");
    fails_naming(
        &[
            "detection-set",
            spec.to_str().expect("path"),
            "--records",
            "2",
            "--prior-error",
            "0.7",
        ],
        &["--prior-error", "[0, 0.5)"],
    );
}

#[test]
fn a_reader_that_closes_the_pipe_early_ends_the_run_quietly() {
    // `spanlab … | head`: the reader is gone before the first line is written. Before, the
    // first `println!` panicked ("failed printing to stdout: Broken pipe"). Now the run ends
    // with status 141 (128 + SIGPIPE, what the shell reports for tools the signal ends), so
    // a pipeline under `set -o pipefail` still sees that the output was cut.
    // A command that computes for a while (20 records drawn and decided) before its first
    // line, so that the pipe is closed by then.
    let spec = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../datasets/tmd-detection.toml");
    let mut child = Command::new(env!("CARGO_BIN_EXE_spanlab"))
        .args([
            "detection-set",
            spec.to_str().expect("path"),
            "--records",
            "20",
        ])
        .current_dir(std::env::temp_dir())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run spanlab");
    drop(child.stdout.take());
    let out = child.wait_with_output().expect("wait");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(141), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

#[test]
fn usage_errors_exit_with_status_2() {
    assert_eq!(spanlab(&["eigen", "--bogus"]).status.code(), Some(2));
    assert_eq!(
        spanlab(&["simulate", "--solver", "nope"]).status.code(),
        Some(2)
    );
    assert_eq!(spanlab(&["run"]).status.code(), Some(2));
}

#[test]
fn a_config_file_is_read_and_validated() {
    let cfg = scratch("light.toml");
    // Three modes (mode 3 at 88 Hz) need a step finer than the 1/128 s default.
    std::fs::write(
        &cfg,
        "[moving_mass]\nmass_kg = 18.0\n[beam]\nmodes = 3\n[time]\ndt_s = 0.001953125\n",
    )
    .expect("write");
    let v = json(&["--config", cfg.to_str().expect("utf8"), "eigen", "--json"]);
    // A config that omits [[tmds]] has none; three modes are kept.
    assert_eq!(floats(&v["with_tmd"]["frequencies_hz"]).len(), 3);
    std::fs::write(&cfg, "[beam]\nmodes = \"two\"\n").expect("write");
    fails_naming(
        &["--config", cfg.to_str().expect("utf8"), "eigen"],
        &["light.toml"],
    );
}

#[test]
fn analyze_finds_the_split_with_the_tmd_and_none_without() {
    let with = scratch("with.csv");
    let bare = scratch("bare-for-analyze.csv");
    let (w, b) = (with.to_str().expect("utf8"), bare.to_str().expect("utf8"));
    assert!(spanlab(&["simulate", "--out", w, "-q"]).status.success());
    assert!(
        spanlab(&["simulate", "--out", b, "--tmd", "none", "-q"])
            .status
            .success()
    );
    // Blind: the record-level decision is the modal one, in `tmd`. On a crossing the mass
    // makes the modes drift; the blind test then never claims a TMD on the bare span.
    let v = json(&["analyze", w, b, "--json"]);
    let recs = v["records"].as_array().expect("records");
    assert_eq!(recs.len(), 2);
    assert_eq!(recs[1]["tmd"]["present"], false, "{}", recs[1]["tmd"]);
    assert!(recs[1]["tmd"]["f_tmd_hz"].is_null());
    for r in recs {
        assert_eq!(r["score"], r["tmd"]["probability"]);
    }
    // With the prior, the TMD is found on the crossing and not on the bare span.
    let v = json(&["analyze", w, b, "--f0-hz", "9.8", "--json"]);
    assert_eq!(
        v["records"][0]["tmd"]["present"], true,
        "{}",
        v["records"][0]["tmd"]
    );
    assert_eq!(
        v["records"][1]["tmd"]["present"], false,
        "{}",
        v["records"][1]["tmd"]
    );
    // With the bare fundamental as a prior, the per-channel PSD evidence is scored against
    // it (the paper's 9.80 Hz).
    let v = json(&["analyze", w, b, "--f0-hz", "9.8", "--json"]);
    let recs = v["records"].as_array().expect("records");
    assert_eq!(recs[0]["tmd_present"], true);
    for ch in recs[0]["channels"]
        .as_array()
        .expect("channels")
        .iter()
        .take(2)
    {
        let s = &ch["split"];
        let (lo, hi) = (
            s["f_low_hz"].as_f64().expect("lo"),
            s["f_high_hz"].as_f64().expect("hi"),
        );
        assert!(
            (lo - 7.0).abs() < 0.5 && (hi - 14.4).abs() < 0.5,
            "{}: {lo} {hi}",
            ch["name"]
        );
        assert!(
            s["f_tmd_est_hz"].as_f64().expect("ft") > 9.0
                && s["mass_ratio_est"].as_f64().expect("mu") > 0.3
        );
    }
    assert_eq!(recs[1]["tmd_present"], false);
    for ch in recs[1]["channels"].as_array().expect("channels") {
        assert!(ch["split"]["f_high_hz"].is_null());
        let p = ch["peaks_hz"][0].as_f64().expect("peak");
        assert!((p - 9.8).abs() < 0.5, "bare peak {p}");
    }
    // The model's trace agrees.
    let v = json(&["analyze", w, b, "--trace", "--json"]);
    let t = |r: usize| {
        v["records"][r]["channels"][0]["split"]["trace_score"]
            .as_f64()
            .expect("trace")
    };
    assert!(t(0) > 0.9 && t(1) < 0.1, "{} {}", t(0), t(1));
    // With the trace the record's decision is the configured TMD's model updating: the
    // simulated TMD (10.54 Hz, 0.75 %) is found again, and none on the bare crossing.
    for r in 0..2 {
        let d = &v["records"][r]["tmd"];
        assert_eq!(d["evidence"][0]["test"], "model-updating", "{d}");
        assert_eq!(v["records"][r]["score"], d["probability"]);
    }
    let d = &v["records"][0]["tmd"];
    let ft = d["f_tmd_hz"]["value"].as_f64().expect("f_t");
    let xi = d["tmd_damping_ratio"]["value"].as_f64().expect("ξ_t");
    assert!(
        (ft / 10.543 - 1.0).abs() < 0.002 && (xi / 0.0075 - 1.0).abs() < 0.02,
        "{d}"
    );
    assert_eq!(v["records"][1]["tmd"]["present"], false);
    // --channel keeps only the named columns.
    let v = json(&["analyze", w, "--channel", "Q3", "--json"]);
    assert_eq!(
        v["records"][0]["channels"]
            .as_array()
            .expect("channels")
            .len(),
        1
    );
}

#[test]
fn analyze_errors_name_the_file_the_line_and_the_fix() {
    let cases: [(&str, String, &str); 6] = [
        (
            "nan.csv",
            "time_s,a\n0,1\n0.0078125,NaN\n".to_string(),
            "line 3",
        ),
        (
            "uneven.csv",
            "time_s,a\n0,1\n0.0078125,2\n0.03,3\n0.0390625,1\n".to_string(),
            "uneven time step",
        ),
        ("notime.csv", "a,b\n1,2\n3,4\n".to_string(), "--fs"),
        (
            "short.csv",
            format!(
                "time_s,a\n{}",
                (0..50)
                    .map(|k| format!("{},0.1\n", k as f64 / 128.0))
                    .collect::<String>()
            ),
            "two analysis windows",
        ),
        (
            "text.csv",
            "time_s,a\n0,1\n0.0078125,abc\n".to_string(),
            "`abc` is not a number",
        ),
        (
            "noheader.csv",
            "0,1\n0.0078125,2\n".to_string(),
            "--columns",
        ),
    ];
    for (name, body, needle) in cases {
        let p = scratch(name);
        std::fs::write(&p, body).expect("write");
        let err = fails_naming(&["analyze", p.to_str().expect("utf8")], &[needle]);
        assert!(err.contains(name) || needle == "--fs", "{name}: {err}");
    }
}

#[test]
fn analyze_reads_lvm_and_headerless_csv() {
    // A free decay at 12 Hz, ξ = 1 %, sampled at 1 kHz for 6 s.
    let decay: Vec<(f64, f64)> = (0..6000)
        .map(|k| {
            let t = k as f64 / 1000.0;
            let w = 2.0 * std::f64::consts::PI * 12.0;
            (t, 0.1 * (-0.01 * w * t).exp() * (w * t).sin())
        })
        .collect();
    let lvm = scratch("decay.lvm");
    let mut body = String::from(
        "LabVIEW Measurement,\nSeparator,Comma\n***End_of_Header***,\n,\nChannels,1,\nY_Unit_Label,g,\n***End_of_Header***,,\nX_Value,Acceleration_0,Comment\n",
    );
    for (t, a) in &decay {
        body.push_str(&format!("{t:.6},{a}\n"));
    }
    std::fs::write(&lvm, body).expect("write");
    let csv = scratch("decay-noheader.csv");
    std::fs::write(
        &csv,
        decay
            .iter()
            .map(|(t, a)| format!("{t},{a}\n"))
            .collect::<String>(),
    )
    .expect("write");
    for args in [
        vec![
            "analyze",
            lvm.to_str().expect("utf8"),
            "--tail-s",
            "0",
            "--json",
        ],
        vec![
            "analyze",
            csv.to_str().expect("utf8"),
            "--columns",
            "time_s,a0",
            "--unit",
            "g",
            "--tail-s",
            "0",
            "--json",
        ],
    ] {
        let v = json(&args);
        let c = &v["records"][0]["channels"][0];
        let f1 = c["fundamental_hz"].as_f64().expect("fundamental");
        let xi = c["free_decay"]["damping_ratio"].as_f64().expect("damping");
        assert!(
            (f1 - 12.0).abs() < 0.1 && (xi - 0.01).abs() < 0.001,
            "{args:?}: {f1} {xi}"
        );
    }
}

#[test]
fn dataset_features_and_sweep_commands_write_their_tables() {
    let dir = scratch("ds");
    let d = dir.to_str().expect("utf8");
    let v = json(&["dataset", "paper-reference", "--out", d, "--json", "-q"]);
    let manifest = dir.join("manifest.toml");
    assert!(manifest.is_file());
    // The JSON lists the files written, each one there, with the paper's ten cases.
    let written = v["dataset"]["records"].as_array().expect("records");
    assert_eq!(written.len(), 10, "{v}");
    for r in written {
        assert!(dir.join(r["file"].as_str().expect("file")).is_file(), "{r}");
    }
    assert_eq!(v["manifest"].as_str(), manifest.to_str(), "{v}");
    let out = scratch("ds-features.csv");
    let rec_out = scratch("ds-record-features.csv");
    let v = json(&[
        "features",
        manifest.to_str().expect("utf8"),
        "--out",
        out.to_str().expect("utf8"),
        "--record-out",
        rec_out.to_str().expect("utf8"),
        "--json",
        "-q",
    ]);
    // 10 records: 9 with a TMD channel (3 channels), 1 without (2).
    assert_eq!(v["rows"], 29);
    assert_eq!(v["record_rows"], 10);
    let text = std::fs::read_to_string(&out).expect("csv");
    assert!(text.starts_with("record,channel,level,station_m,window_start_s,tmd_present"));
    let text = std::fs::read_to_string(&rec_out).expect("csv");
    assert!(text.starts_with("record,level,tmd_present,family"));
    assert_eq!(text.lines().count(), 11, "a header and a row per record");
    // analyze --features writes the same kind of table; a manifest is an input too.
    let f2 = scratch("an-features.parquet");
    let r = spanlab(&[
        "analyze",
        manifest.to_str().expect("utf8"),
        "--features",
        f2.to_str().expect("utf8"),
        "-q",
    ]);
    assert!(r.status.success() && f2.is_file());
    // Two shards of a small sweep land in Hive partitions.
    let sw = scratch("sweep");
    for shard in ["0/2", "1/2"] {
        let v = json(&[
            "sweep",
            "--out",
            sw.to_str().expect("utf8"),
            "--n",
            "6",
            "--shard",
            shard,
            "--records",
            "--json",
            "-q",
        ]);
        assert_eq!(v["scenarios"], 3);
        // The records' blind decisions against their labels, as the README says.
        let d = &v["detection"];
        let counts: Vec<u64> = [
            "true_positive",
            "false_positive",
            "false_negative",
            "true_negative",
        ]
        .iter()
        .map(|k| d[*k].as_u64().unwrap_or(99))
        .collect();
        assert_eq!(counts.iter().sum::<u64>(), 3, "{v}");
        let right = (counts[0] + counts[3]) as f64 / 3.0;
        assert_eq!(d["accuracy"].as_f64(), Some(right), "{v}");
        // ... and they are the record rows' labels and decisions.
        let i = shard.split('/').next().expect("shard");
        let df = spanlab_data::table::read_table(
            &sw.join(format!("record_features/shard={i}/part-0.parquet")),
        )
        .expect("record rows");
        let column = |name: &str| -> Vec<bool> {
            df.column(name)
                .expect(name)
                .cast(&polars::prelude::DataType::Float64)
                .expect("flags")
                .f64()
                .expect("flags")
                .iter()
                .map(|b| b == Some(1.0))
                .collect()
        };
        let mut from_rows = [0u64; 4];
        for (truth, called) in column("tmd_present")
            .into_iter()
            .zip(column("tmd_detected"))
        {
            let k = match (truth, called) {
                (true, true) => 0,
                (false, true) => 1,
                (true, false) => 2,
                (false, false) => 3,
            };
            from_rows[k] += 1;
        }
        assert_eq!(counts, from_rows, "{v}");
    }
    for shard in 0..2 {
        for table in ["features", "record_features"] {
            assert!(
                sw.join(format!("{table}/shard={shard}/part-0.parquet"))
                    .is_file()
            );
        }
        assert!(
            sw.join(format!("records/shard={shard}"))
                .read_dir()
                .expect("records")
                .count()
                == 3
        );
    }
    fails_naming(
        &[
            "sweep",
            "--out",
            sw.to_str().expect("utf8"),
            "--shard",
            "2/2",
        ],
        &["0 <= i < n"],
    );
}

#[test]
fn outputs_that_clash_or_cannot_be_written_fail_before_any_is_written() {
    let rec = scratch("clash-rec.csv");
    succeeds(&["simulate", "--out", rec.to_str().expect("utf8")]);
    let before = std::fs::read(&rec).expect("record");
    let p = |name: &str| scratch(name).to_str().expect("utf8").to_string();
    let (recs, x, d) = (
        rec.to_str().expect("utf8"),
        p("clash-x.csv"),
        p("clash-d.png"),
    );
    // An output that is an input, or two outputs that are one file (spelt another way too).
    fails_naming(&["analyze", recs, "--out", recs], &["read as input"]);
    fails_naming(&["modes", recs, "--out", recs], &["read as input"]);
    fails_naming(&["monitor", recs, "--out", recs], &["read as input"]);
    assert_eq!(
        std::fs::read(&rec).expect("record"),
        before,
        "the input was replaced"
    );
    let dotted = format!("{}/./clash-x.csv", scratch("").display());
    fails_naming(
        &["simulate", "--out", &x, "--rrd", &dotted],
        &["both --out and --rrd"],
    );
    fails_naming(
        &["monitor", recs, "--out", &x, "--figure", &x],
        &["both --out and --figure"],
    );
    fails_naming(
        &["features", recs, "--out", &x, "--record-out", &x],
        &["both --out and --record-out"],
    );
    // An output that cannot be written stops the run before any other is written.
    #[cfg(target_os = "linux")]
    {
        fails_naming(
            &["simulate", "--out", &x, "--rrd", "/proc/x.rrd"],
            &["/proc/x.rrd", "folder you can write"],
        );
        fails_naming(
            &["modes", recs, "--out", &d, "--rrd", "/proc/x.rrd"],
            &["/proc/x.rrd"],
        );
        let sw = p("clash-sweep");
        fails_naming(
            &["sweep", "--out", &sw, "--n", "2", "--rrd", "/proc/x.rrd"],
            &["/proc/x.rrd"],
        );
        assert!(!scratch("clash-sweep").exists());
    }
    assert!(!scratch("clash-x.csv").exists() && !scratch("clash-d.png").exists());
    // A record a manifest lists; the detection set's spec; a file where a folder goes.
    let manifest = scratch("clash.toml");
    std::fs::write(
        &manifest,
        "name = \"m\"\n[[records]]\nfile = \"clash-rec.csv\"\n",
    )
    .expect("manifest");
    fails_naming(
        &["features", manifest.to_str().expect("utf8"), "--out", recs],
        &["read as input"],
    );
    assert_eq!(
        std::fs::read(&rec).expect("record"),
        before,
        "the input was replaced"
    );
    let spec = scratch("clash-spec.toml");
    std::fs::copy(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../datasets/tmd-detection.toml"),
        &spec,
    )
    .expect("spec");
    let specs = spec.to_str().expect("utf8");
    fails_naming(
        &["detection-set", specs, "--records", "1", "--out", specs],
        &["read as input"],
    );
    fails_naming(&["sweep", "--out", recs, "--n", "1"], &["names a file"]);
}

#[test]
fn specs_manifests_and_records_with_impossible_values_name_the_file_and_the_field() {
    let put = |name: &str, body: &str| {
        let p = scratch(name);
        std::fs::write(&p, body).expect("write");
        p.to_str().expect("utf8").to_string()
    };
    // An unknown section names the workbench's sections as well as the scenario's.
    fails_naming(
        &["eigen", "--set", "sensr.seed=1"],
        &["--set sensr.seed=1", "`sensr`", "`sensor`", "`beam`"],
    );
    // Values each finite whose product is not (before: a panic, status 101).
    fails_naming(
        &["eigen", "--set", "beam.length_m=1e-200"],
        &["beam", "no finite, positive frequency"],
    );
    // A lab sweep spec: a range low first, a share in [0, 1], a grid with values, cases.
    let out = scratch("spec-out");
    let o = out.to_str().expect("utf8");
    for (body, words) in [
        (
            "n = 2\nmass_kg = [50.0, 10.0]\n",
            &["mass_kg", "low <= high"][..],
        ),
        ("n = 2\ntmd_fraction = 1.5\n", &["tmd_fraction", "[0, 1]"]),
        (
            "[grid]\nmass_kg = []\nspeed_m_per_s = [0.3]\ntmd_present = [true]\n",
            &["[grid]", "at least one value"],
        ),
        ("n = 0\n", &["n = 0", "at least 1"]),
    ] {
        let spec = put("lab-spec.toml", body);
        let mut w = words.to_vec();
        w.push("lab-spec.toml");
        fails_naming(&["sweep", "--spec", &spec, "--out", o], &w);
    }
    fails_naming(&["sweep", "--out", o, "--n", "0"], &["--n 0"]);
    // A grid fixes its cases: --n beside it is refused, not ignored.
    let grid = put(
        "grid-spec.toml",
        "[grid]\nmass_kg = [27.0]\nspeed_m_per_s = [0.33]\ntmd_present = [true]\n",
    );
    fails_naming(
        &["sweep", "--spec", &grid, "--out", o, "--n", "5"],
        &["--n 5", "[grid]", "drop --n"],
    );
    assert!(!out.exists());
    // A field spec's free-vibration and level ranges, its damping in fractions.
    let field = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../datasets/tmd-detection.toml"),
    )
    .expect("spec");
    let edit = |key: &str, value: &str| {
        field
            .lines()
            .map(|l| {
                if l.starts_with(&format!("{key} =")) {
                    format!("{key} = {value}")
                } else {
                    l.to_string()
                }
            })
            .collect::<Vec<_>>()
            .join("\n")
    };
    for (key, value) in [
        ("crossing_tail_s", "[3.0, -1.0]"),
        ("snr_db", "[40.0, 20.0]"),
        ("structural_damping", "[0.002, 2.0]"),
    ] {
        let spec = put("field-spec.toml", &edit(key, value));
        fails_naming(
            &["detection-set", &spec, "--records", "2"],
            &["field-spec.toml", key],
        );
    }
    // Records too short for the spectra: named with the shortest, before any is drawn.
    for (key, value) in [("ambient_s", "[0.5, 1.0]"), ("hammer_s", "[1.0, 1.5]")] {
        let spec = put("short-spec.toml", &edit(key, value));
        fails_naming(
            &["detection-set", &spec, "--records", "2"],
            &["short-spec.toml", key, "at least 2 s"],
        );
    }
    let spec = put("field-spec.toml", &field);
    fails_naming(
        &["detection-set", &spec, "--records", "0"],
        &["--records 0"],
    );
    // A manifest without records, or with a time that is not one.
    let m = put("empty.toml", "name = \"x\"\nrecords = []\n");
    fails_naming(&["analyze", &m], &["empty.toml", "no records"]);
    let body: String = (0..600)
        .map(|k| format!("{},{}\n", k as f64 / 100.0, ((k * 7) % 11) as f64))
        .collect();
    let rec = put("ok.csv", &format!("time_s,acc_L1_m_per_s2\n{body}"));
    let m = put(
        "nan.toml",
        "name = \"x\"\n[[records]]\nfile = \"ok.csv\"\nlabels = { time_s = nan }\n",
    );
    fails_naming(
        &["monitor", &m, "--out", &put("m.csv", "")],
        &["records.0.labels.time_s"],
    );
    // Some records timed and some not: refused, not the untimed ones put at their index.
    put("ok2.csv", &format!("time_s,acc_L1_m_per_s2\n{body}"));
    let m = put(
        "part-timed.toml",
        "name = \"x\"\n[[records]]\nfile = \"ok.csv\"\nlabels = { time_s = 3600.0 }\n[[records]]\nfile = \"ok2.csv\"\n",
    );
    fails_naming(
        &["monitor", &m, "--out", &put("pm.csv", "")],
        &["ok.csv has labels.time_s", "ok2.csv has none"],
    );
    // A label of the wrong type names its key; a manifest listing a manifest says so.
    let m = put(
        "typed.toml",
        "name = \"x\"\n[[records]]\nfile = \"ok.csv\"\n[[records]]\nfile = \"ok.csv\"\nlabels = { tmd_present = \"yes\" }\n",
    );
    fails_naming(
        &["analyze", &m],
        &["typed.toml", "records.1.labels.tmd_present", "boolean"],
    );
    let m = put(
        "nested.toml",
        "name = \"x\"\n[[records]]\nfile = \"typed.toml\"\n",
    );
    fails_naming(
        &["analyze", &m],
        &["nested.toml", "records.0.file", "not manifests"],
    );
    // A rate that contradicts the time column; picks outside the band; a dead record.
    fails_naming(
        &["analyze", &rec, "--fs", "200"],
        &["ok.csv", "--fs", "100.0000 Hz"],
    );
    fails_naming(
        &["modes", &rec, "--pick", "1000"],
        &["--pick", "analysed band"],
    );
    let zeros: String = (0..600)
        .map(|k| format!("{},0\n", k as f64 / 100.0))
        .collect();
    let dead = put("dead.csv", &format!("time_s,acc_L1_m_per_s2\n{zeros}"));
    fails_naming(&["analyze", &dead], &["dead.csv", "L1", "constant"]);
    // A finite sample whose square overflows (a corrupt value) is named, not read as a
    // channel with an infinite spectrum.
    let huge: String = (0..600)
        .map(|k| {
            let v = if k == 300 {
                1e308
            } else {
                (k as f64 * 0.7).sin()
            };
            format!("{},{v}\n", k as f64 / 100.0)
        })
        .collect();
    let huge = put("huge.csv", &format!("time_s,acc_L1_m_per_s2\n{huge}"));
    fails_naming(
        &["analyze", &huge],
        &["huge.csv", "L1", "sample 300", "beyond any sensor's range"],
    );
    // A report of the paper's claims without the runs that play them fails on reading the
    // pipeline, before a stage writes.
    let pipeline = put(
        "roles.toml",
        "name = \"p\"\ndescription = \"x\"\n\n[[stage]]\nkind = \"simulate\"\nid = \"a\"\n\n\
         [[stage]]\nkind = \"features\"\nfile = \"features.csv\"\n\n[[stage]]\nkind = \"report\"\n\
         file = \"summary.json\"\nclaims = \"paper\"\n",
    );
    let pout = scratch("roles-out");
    fails_naming(
        &["run", &pipeline, "--out", pout.to_str().expect("utf8")],
        &["roles.toml", "roles.bare"],
    );
    assert!(!pout.join("features.csv").exists());
    // A load stage's keys are named as the pipeline spells them, before a stage writes.
    for (key, value) in [("f0_hz", "-1.0"), ("tail_s", "-2.0")] {
        let pipeline = put(
            "load-keys.toml",
            &format!(
                "name = \"p\"\ndescription = \"x\"\n\n[[stage]]\nkind = \"simulate\"\nid = \"a\"\n\n\
                 [[stage]]\nkind = \"features\"\nfile = \"features.csv\"\n\n[[stage]]\nkind = \"load\"\n\
                 id = \"m\"\nfile = {rec:?}\n{key} = {value}\n"
            ),
        );
        let pout = scratch("load-keys-out");
        fails_naming(
            &["run", &pipeline, "--out", pout.to_str().expect("utf8")],
            &[
                "load-keys.toml",
                "stage 3 (load `m`)",
                &format!("{key} = -"),
            ],
        );
        assert!(!pout.join("features.csv").exists());
    }
    // A figure is PNG: another name is refused, as is a time range given backwards.
    fails_naming(
        &["modes", &rec, "--out", &put("d.jpg", "")],
        &["d.jpg", "give a .png path"],
    );
    let pipeline = put(
        "figs.toml",
        "name = \"p\"\ndescription = \"x\"\n\n[[stage]]\nkind = \"simulate\"\nid = \"a\"\n\n\
         [[stage]]\nkind = \"figures\"\n[[stage.figure]]\nkind = \"psd\"\nfile = \"f.png\"\n\
         title = \"t\"\nt_range_s = [10.0, 2.0]\npanels = [{ title = \"p\", runs = [\"a\"] }]\n",
    );
    fails_naming(
        &["run", &pipeline, "--out", pout.to_str().expect("utf8")],
        &["figs.toml", "t_range_s", "start first"],
    );
    // A gap is not resampled.
    let gap: String = (0..600)
        .map(|k| format!("{},{}\n", k as f64 / 100.0, (k % 7) as f64))
        .chain((0..600).map(|k| format!("{},{}\n", 100.0 + k as f64 / 100.0, (k % 7) as f64)))
        .collect();
    let gap = put("gap.csv", &format!("time_s,acc_L1_m_per_s2\n{gap}"));
    fails_naming(
        &["analyze", &gap, "--resample"],
        &["gap.csv", "a gap of", "split the record"],
    );
}

#[test]
fn monitoring_records_without_a_tmd_still_draws_its_figure() {
    // No record with a TMD estimate is a monitoring outcome, not an error.
    let a = scratch("quiet-a.csv");
    succeeds(&[
        "simulate",
        "--out",
        a.to_str().expect("utf8"),
        "--tmd",
        "none",
    ]);
    let b = scratch("quiet-b.csv");
    std::fs::copy(&a, &b).expect("copy");
    let (table, png) = (scratch("quiet.csv"), scratch("quiet.png"));
    succeeds(&[
        "monitor",
        a.to_str().expect("utf8"),
        b.to_str().expect("utf8"),
        "--out",
        table.to_str().expect("utf8"),
        "--figure",
        png.to_str().expect("utf8"),
    ]);
    assert_eq!(&std::fs::read(&png).expect("figure")[..4], b"\x89PNG");
}

#[test]
fn a_pipelines_blind_load_stage_gives_features_without_an_identify_stage() {
    let body: String = (0..1200)
        .map(|k| {
            let t = k as f64 / 100.0;
            format!("{t},{}\n", (2.0 * std::f64::consts::PI * 7.0 * t).sin())
        })
        .collect();
    let rec = scratch("blind-load.csv");
    std::fs::write(&rec, format!("time_s,acc_L1_m_per_s2\n{body}")).expect("record");
    let pipeline = scratch("blind-load.toml");
    std::fs::write(
        &pipeline,
        format!(
            "name = \"p\"\ndescription = \"blind load\"\n\n[[stage]]\nkind = \"load\"\nid = \"m\"\n\
             file = \"{}\"\n\n[[stage]]\nkind = \"features\"\nfile = \"f.csv\"\n",
            rec.display()
        ),
    )
    .expect("pipeline");
    let out = scratch("blind-load-out");
    succeeds(&[
        "run",
        pipeline.to_str().expect("utf8"),
        "--out",
        out.to_str().expect("utf8"),
    ]);
    // The record's own fundamental, 7 Hz, in the row.
    let table = std::fs::read_to_string(out.join("f.csv")).expect("features");
    let (head, row) = table.split_once('\n').expect("rows");
    let k = head.split(',').position(|c| c == "f0_hz").expect("f0_hz");
    let f0: f64 = row.split(',').nth(k).expect("cell").parse().expect("f0");
    assert!((f0 - 7.0).abs() < 0.1, "{f0}");
}

/// A hammer test's LVM file with the hammer's force channel (in N) beside two accelerometers:
/// `analyze` reads the accelerations, says that the force was not read, and refuses it by
/// name with the reason.
#[test]
fn an_lvm_force_channel_is_left_out_with_a_notice() {
    let header = "LabVIEW Measurement,\nSeparator,Comma\n***End_of_Header***,\n,\nChannels,3,,,\nY_Unit_Label,N,g,m/s^2,\n***End_of_Header***,,,,\nX_Value,Force_0,Acceleration_0,Acceleration_1,Comment\n";
    let fs = 200.0;
    let body: String = (0..(8.0 * fs) as usize)
        .map(|k| {
            let t = k as f64 / fs;
            let force = if t < 0.005 { 500.0 } else { 0.0 };
            let a = (-0.6 * t).exp() * (2.0 * std::f64::consts::PI * 10.0 * t).sin()
                + 1e-3 * ((k * 7919) % 101) as f64 / 101.0;
            format!("{t:.6},{force},{},{}\n", 0.01 * a, 0.07 * a)
        })
        .collect();
    let p = scratch("hammer-force.lvm");
    std::fs::write(&p, format!("{header}{body}")).expect("write");
    let path = p.to_str().expect("utf8");
    let out = succeeds(&["analyze", path, "--json"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(
            "column `Force_0` not read as a channel: the file gives it in `N`, not in g or m/s2"
        ),
        "{err}"
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let r = &v["records"][0];
    let read: Vec<&str> = r["channels"]
        .as_array()
        .expect("channels")
        .iter()
        .map(|c| c["name"].as_str().expect("name"))
        .collect();
    assert_eq!(read, ["Acceleration_0", "Acceleration_1"], "{r}");
    assert_eq!(
        r["channels_not_read"],
        serde_json::json!([{"name": "Force_0", "unit": "N",
            "reason": "the file gives it in `N`, not in g or m/s2"}])
    );
    fails_naming(
        &["analyze", path, "--channel", "Force_0"],
        &["hammer-force.lvm", "Force_0", "`N`", "not in g or m/s2"],
    );
}

/// No output replaces an input: the configuration (given with --config, or the folder's
/// workspace.toml), a pipeline, its stages' outputs; a pipeline's stages may not share a file
/// or write outside the output folder; all refused before any work, the inputs left intact.
#[test]
fn outputs_never_replace_the_configuration_or_the_pipeline() {
    let dir = scratch("inputs");
    std::fs::create_dir_all(&dir).expect("dir");
    let cfg = dir.join("c.toml");
    let original = spanlab_workbench::config::EMBEDDED_DEFAULTS;
    std::fs::write(&cfg, original).expect("config");
    let c = cfg.to_str().expect("utf8");
    for args in [
        vec!["--config", c, "simulate", "--out", c],
        vec!["--config", c, "validate", "--out", c],
        vec!["--config", c, "simulate", "--rrd", c],
    ] {
        fails_naming(&args, &["c.toml", "read as input"]);
        assert_eq!(
            std::fs::read_to_string(&cfg).expect("read"),
            original,
            "{args:?}"
        );
    }
    let pipeline = dir.join("p.toml");
    let body = "name = \"p\"\n[[stage]]\nkind = \"simulate\"\nid = \"a\"\n[[stage]]\nkind = \"analyze\"\n[[stage]]\nkind = \"log\"\nfile = \"a.rrd\"\n[[stage]]\nkind = \"report\"\nfile = \"summary.json\"\nclaims = \"none\"\n";
    std::fs::write(&pipeline, body).expect("pipeline");
    let p = pipeline.to_str().expect("utf8");
    let out = dir.join("o");
    let o = out.to_str().expect("utf8");
    fails_naming(
        &["run", p, "--out", o, "--rrd", p],
        &["p.toml", "--rrd", "read as input"],
    );
    assert_eq!(std::fs::read_to_string(&pipeline).expect("read"), body);
    let summary = out.join("summary.json");
    fails_naming(
        &[
            "run",
            p,
            "--out",
            o,
            "--rrd",
            summary.to_str().expect("utf8"),
        ],
        &["stage 4 (report) file", "--rrd"],
    );
    assert!(!out.join("a.rrd").exists(), "a stage ran before the check");
    for (file, says) in [
        ("a.rrd", "is also stage 3 (log) file"),
        ("../escaped.json", "inside the pipeline's output folder"),
    ] {
        let bad = dir.join("bad.toml");
        std::fs::write(&bad, body.replace("summary.json", file)).expect("pipeline");
        fails_naming(&["run", bad.to_str().expect("utf8"), "--out", o], &[says]);
    }
    assert!(!dir.join("escaped.json").exists());
    // A figure's time range that holds none of its run's samples names its key.
    let bad = dir.join("bad.toml");
    let figure = "[[stage]]\nkind = \"figures\"\n[[stage.figure]]\nkind = \"time-history\"\n\
                  file = \"t.png\"\ntitle = \"T\"\nt_range_s = [100.0, 200.0]\npanels = [{ title = \
                  \"P\", runs = [\"a\"], channel = \"L1\" }]\n";
    std::fs::write(
        &bad,
        body.replace(
            "[[stage]]\nkind = \"log\"",
            &format!("{figure}[[stage]]\nkind = \"log\""),
        ),
    )
    .expect("pipeline");
    fails_naming(
        &["run", bad.to_str().expect("utf8"), "--out", o],
        &[
            "figure `T`",
            "t_range_s = [100, 200]",
            "holds none of its samples",
        ],
    );
    // A simulate stage's `set` and a features stage's format, named before stage 1 runs.
    let analyze = "[[stage]]\nkind = \"analyze\"\n";
    for (stage, says) in [
        (
            "[[stage]]\nkind = \"simulate\"\nid = \"b\"\nset = [\"beam.length_m=-1\"]\n",
            &["stage 2 (simulate `b`)", "beam.length_m"][..],
        ),
        (
            "[[stage]]\nkind = \"features\"\nfile = \"f.txt\"\n",
            &["stage 2 (features)", "FILE.parquet or FILE.csv"],
        ),
    ] {
        let bad = dir.join("bad.toml");
        std::fs::write(&bad, body.replace(analyze, &format!("{stage}{analyze}")))
            .expect("pipeline");
        fails_naming(&["run", bad.to_str().expect("utf8"), "--out", o], says);
    }
}

/// Checked before the work: a feature table's format, a simulated record's format; a moving
/// mass past ten beams' mass (which would take steps without end) and two channels of one
/// name are configuration errors naming the key.
#[test]
fn formats_masses_and_names_are_checked_before_the_work() {
    let rec = scratch("fmt-rec.csv");
    let body: String = (0..800)
        .map(|k| format!("{},{}\n", k as f64 / 100.0, (k as f64 * 0.61).sin()))
        .collect();
    std::fs::write(&rec, format!("time_s,a0\n{body}")).expect("write");
    let out = scratch("fmt-f.csv");
    let _ = std::fs::remove_file(&out);
    fails_naming(
        &[
            "features",
            rec.to_str().expect("utf8"),
            "--out",
            out.to_str().expect("utf8"),
            "--record-out",
            scratch("fmt-r.txt").to_str().expect("utf8"),
        ],
        &["fmt-r.txt", "--record-out", "FILE.parquet or FILE.csv"],
    );
    assert!(
        !out.exists(),
        "--out was written before --record-out was checked"
    );
    // An extension in capitals names the same format, written and read back.
    let caps = scratch("FMT-F.CSV");
    succeeds(&[
        "features",
        rec.to_str().expect("utf8"),
        "--out",
        caps.to_str().expect("utf8"),
        "-q",
    ]);
    let text = std::fs::read_to_string(&caps).expect("a CSV table");
    assert!(
        text.starts_with("record,"),
        "{}",
        &text[..text.len().min(80)]
    );
    // A record named .PARQUET is written and read as Parquet (its channel kinds kept: the
    // TMD's channel stays out of the stations), not as CSV text.
    let pq = scratch("SIM-CAPS.PARQUET");
    succeeds(&["simulate", "--out", pq.to_str().expect("utf8"), "-q"]);
    assert_eq!(&std::fs::read(&pq).expect("record")[..4], b"PAR1");
    let v = json(&["analyze", pq.to_str().expect("utf8"), "--json", "-q"]);
    let names: Vec<&str> = v["records"][0]["channels"]
        .as_array()
        .expect("channels")
        .iter()
        .map(|c| c["name"].as_str().expect("name"))
        .collect();
    assert!(!names.is_empty() && !names.contains(&"time_s"), "{names:?}");
    fails_naming(
        &[
            "simulate",
            "--out",
            scratch("x.rrd").to_str().expect("utf8"),
        ],
        &["x.rrd", "FILE.csv or FILE.parquet"],
    );
    fails_naming(
        &["simulate", "--set", "moving_mass.mass_kg=1e15"],
        &["moving_mass.mass_kg", "10 times the beam's mass"],
    );
    // A huge value is printed as the user wrote it, not in 301 digits.
    let e = fails_naming(
        &["simulate", "--set", "moving_mass.mass_kg=1e300"],
        &["moving_mass.mass_kg", "1e300"],
    );
    assert!(!e.contains("0000000000"), "{e}");
    let e = fails_naming(
        &["simulate", "--set", "moving_mass.speed_m_per_s=1e-300"],
        &["moving_mass.speed_m_per_s", "1e-300", "e300 s"],
    );
    assert!(!e.contains("0000000000"), "{e}");
    // A crawl of a crossing (weeks at 1 µm/s) is the speed's fault, not the step's.
    fails_naming(
        &["simulate", "--set", "moving_mass.speed_m_per_s=1e-6"],
        &["`moving_mass.speed_m_per_s`", "over 5e7 samples"],
    );
    fails_naming(
        &[
            "simulate",
            "--set",
            "roughness.rms_m=1e-6",
            "--set",
            "roughness.components=100000000",
        ],
        &["roughness.components", "4096"],
    );
    fails_naming(
        &["simulate", "--set", "stations.1.name=L1"],
        &["stations.1.name", "stations.0.name has this name too"],
    );
    // A simulated Parquet record keeps the TMD's channel a TMD's: identification uses the
    // stations only, as a CSV file read back cannot tell.
    let pq = scratch("sim.parquet");
    succeeds(&["simulate", "--out", pq.to_str().expect("utf8")]);
    let v = json(&["analyze", pq.to_str().expect("utf8"), "--json", "-q"]);
    let names: Vec<&str> = v["records"][0]["channels"]
        .as_array()
        .expect("channels")
        .iter()
        .map(|c| c["name"].as_str().expect("name"))
        .collect();
    assert_eq!(names, ["L1", "Q3"]);
}

/// Two records of one file name (in two folders) would share their rows' `record` and
/// their figures' names: refused, naming both. A design rule without a real value at the
/// mass ratio prints `-`, not NaN, and says why.
#[test]
fn records_of_one_name_and_undefined_design_rules_are_named() {
    let body: String = (0..800)
        .map(|k| format!("{},{}\n", k as f64 / 100.0, (k as f64 * 0.61).sin()))
        .collect();
    let mut paths = Vec::new();
    for folder in ["A", "B"] {
        let p = scratch(folder).join("r.csv");
        std::fs::create_dir_all(p.parent().expect("folder")).expect("dir");
        std::fs::write(&p, format!("time_s,a0\n{body}")).expect("write");
        paths.push(p.to_str().expect("utf8").to_string());
    }
    fails_naming(
        &["analyze", &paths[0], &paths[1]],
        &["A/r.csv", "B/r.csv", "record `r`", "rename one"],
    );
    let out = succeeds(&["design", "--set", "tmds.0.mass_kg=300"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        !text.contains("NaN") && text.contains("-: the rule has no real value"),
        "{text}"
    );
}

/// A time column in milliseconds reads as a rate of a fraction of a hertz: named, with the
/// fix, before the spectra fail on it. An LVM file that starts with a byte-order mark reads.
#[test]
fn a_time_column_in_milliseconds_and_an_lvm_byte_order_mark() {
    let body: String = (0..800)
        .map(|k| format!("{},{}\n", k as f64 * 5.0, (k as f64 * 0.61).sin()))
        .collect();
    let ms = scratch("ms.csv");
    std::fs::write(&ms, format!("time_s,a0\n{body}")).expect("write");
    fails_naming(
        &["analyze", ms.to_str().expect("utf8")],
        &["ms.csv", "0.2 Hz", "milliseconds"],
    );
    let lvm = "\u{feff}LabVIEW Measurement,\nSeparator,Comma\n***End_of_Header***,\n,\nChannels,1,\nY_Unit_Label,g,\n***End_of_Header***,,\nX_Value,Acceleration_0,Comment\n";
    let rows: String = (0..800)
        .map(|k| {
            format!(
                "{:.6},{}\n",
                k as f64 / 100.0,
                0.01 * (k as f64 * 0.61).sin()
            )
        })
        .collect();
    let p = scratch("bom.lvm");
    std::fs::write(&p, format!("{lvm}{rows}")).expect("write");
    let v = json(&["analyze", p.to_str().expect("utf8"), "--json", "-q"]);
    assert_eq!(v["records"][0]["channels"][0]["name"], "Acceleration_0");
}

/// Flags with values that cannot work are named before the work: a viewer URL of the wrong
/// form (a usage error, status 2), a feature window under 4 s, a mass off the span (a
/// negative number taken as the value, not as a flag).
#[test]
fn flag_values_that_cannot_work_are_named_with_the_flag() {
    let rec = scratch("flags-rec.csv");
    let body: String = (0..2000)
        .map(|k| format!("{},{}\n", k as f64 / 100.0, (k as f64 * 0.61).sin()))
        .collect();
    std::fs::write(&rec, format!("time_s,a0\n{body}")).expect("write");
    let r = rec.to_str().expect("utf8");
    let o = spanlab(&["analyze", r, "--connect", "not-a-url"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--connect") && err.contains("rerun+http://HOST:PORT/proxy"),
        "{err}"
    );
    assert!(o.stdout.is_empty(), "the analysis ran first");
    let out = scratch("flags-f.csv");
    let _ = std::fs::remove_file(&out);
    fails_naming(
        &[
            "features",
            r,
            "--out",
            out.to_str().expect("utf8"),
            "--window-s",
            "2",
        ],
        &["--window-s 2", "at least 4 s"],
    );
    assert!(!out.exists());
    fails_naming(
        &["eigen", "--mass-at-m", "-1"],
        &["--mass-at-m -1", "0 <= x <= 5.83 m"],
    );
    // validate's --out is checked before the checks run (a folder is named as one).
    let folder = scratch("flags-folder");
    std::fs::create_dir_all(&folder).expect("mkdir");
    fails_naming(
        &["validate", "--out", folder.to_str().expect("utf8")],
        &["--out names a folder"],
    );
    // A dead channel's error names its record once.
    let dead = scratch("flags-dead.csv");
    let rows: String = (0..800)
        .map(|k| format!("{},{},0\n", k as f64 / 100.0, (k as f64 * 0.61).sin()))
        .collect();
    std::fs::write(&dead, format!("time_s,a0,a1\n{rows}")).expect("write");
    let e = fails_naming(
        &["analyze", dead.to_str().expect("utf8")],
        &["spectra of", "`a1`", "constant"],
    );
    assert_eq!(e.matches("flags-dead.csv").count(), 1, "{e}");
    // A record of many channels says that its analysis will take time, and how to choose.
    let names: Vec<String> = (0..40).map(|c| format!("a{c}")).collect();
    let rows: String = (0..300)
        .map(|k| {
            let v: Vec<String> = (0..40)
                .map(|c| format!("{:.6}", ((k * (c + 3)) as f64 * 0.37).sin()))
                .collect();
            format!("{},{}\n", k as f64 / 100.0, v.join(","))
        })
        .collect();
    let wide = scratch("flags-wide.csv");
    std::fs::write(&wide, format!("time_s,{}\n{rows}", names.join(","))).expect("write");
    let w = wide.to_str().expect("utf8");
    let o = spanlab(&["analyze", w, "--channel", "a0", "--channel", "a1"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success() && !err.contains("40 channels"), "{err}");
    let f = scratch("flags-wide-f.csv");
    let o = spanlab(&["features", w, "--out", f.to_str().expect("utf8")]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("40 channels") && err.contains("--channel"),
        "{err}"
    );
}
