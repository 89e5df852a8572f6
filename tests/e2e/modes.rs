//! End-to-end tests of `spanlab modes`: a synthetic free decay of two modes known in closed
//! form (its JSON, its diagram, its recording, EFDD on picks), and an error naming the
//! file, the channel or the option and the fix for each bad input; a record without modes is
//! a result, not an error.
//!
//! Compiled as a test of the spanlab-cli package, like `workbench.rs`.

mod common;

use std::f64::consts::PI;
use std::path::Path;

use serde_json::Value;

use common::{check_png, ok, out_dir, spanlab};

/// (frequency Hz, damping ratio, real shape over three channels, amplitude).
const MODES: [(f64, f64, [f64; 3], f64); 2] = [
    (7.3, 0.015, [1.0, 0.6, -0.4], 1.0),
    (19.1, 0.020, [0.3, 1.0, 0.8], 0.7),
];

/// Deterministic standard normal numbers (xorshift64* and Box-Muller).
struct Normal(u64);

impl Normal {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        ((self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn next(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * PI * v).cos()
    }
}

/// Writes a CSV (time_s, a0, a1, a2) of the free decay of [`MODES`], sampled at `fs_hz` for
/// `secs`, plus white measurement noise of `noise` times the first sample's RMS.
fn free_decay_csv(path: &Path, fs_hz: f64, secs: f64, noise: f64) {
    let mut rng = Normal(0x9E37_79B9_7F4A_7C15);
    let n = (fs_hz * secs) as usize;
    let mut text = String::from("time_s,a0,a1,a2\n");
    for i in 0..n {
        let t = i as f64 / fs_hz;
        let mut row = format!("{t:.6}");
        for c in 0..3 {
            let x: f64 = MODES
                .iter()
                .map(|(f, z, shape, a)| {
                    let w = 2.0 * PI * f;
                    let wd = w * (1.0 - z * z).sqrt();
                    a * shape[c] * (-z * w * t).exp() * (wd * t).cos()
                })
                .sum();
            row.push_str(&format!(",{:.9}", x + noise * rng.next()));
        }
        text.push_str(&row);
        text.push('\n');
    }
    std::fs::write(path, text).expect("write csv");
}

/// Three channels of independent white noise: no structure, so no modes.
fn noise_csv(path: &Path, fs_hz: f64, secs: f64) {
    let mut rng = Normal(7);
    let mut text = String::from("time_s,a0,a1,a2\n");
    for i in 0..(fs_hz * secs) as usize {
        text.push_str(&format!(
            "{:.6},{:.6},{:.6},{:.6}\n",
            i as f64 / fs_hz,
            rng.next(),
            rng.next(),
            rng.next()
        ));
    }
    std::fs::write(path, text).expect("write csv");
}

fn mac(a: &[f64], b: &[f64]) -> f64 {
    let dot: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
    let na: f64 = a.iter().map(|x| x * x).sum();
    let nb: f64 = b.iter().map(|x| x * x).sum();
    dot * dot / (na * nb)
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .map(|a| a.iter().filter_map(Value::as_f64).collect())
        .unwrap_or_default()
}

#[test]
fn modes_finds_the_two_modes_of_a_closed_form_free_decay() {
    let dir = out_dir("modes-free-decay");
    let csv = dir.join("decay.csv");
    free_decay_csv(&csv, 200.0, 20.0, 0.01);
    let png = dir.join("diagram.png");
    let rrd = dir.join("modes.rrd");
    let o = spanlab(
        &[
            "modes",
            "decay.csv",
            "--band",
            "2:40",
            "--json",
            "--out",
            png.to_str().expect("utf8"),
            "--rrd",
            rrd.to_str().expect("utf8"),
            "-q",
        ],
        &dir,
    );
    ok(&o);
    let v: Value = serde_json::from_slice(&o.stdout).expect("json");
    let r = &v["records"][0];
    assert_eq!(r["method"], "ssi");
    assert_eq!(r["excitation"], "free-decay", "detected from the envelope");
    assert_eq!(r["channels"], serde_json::json!(["a0", "a1", "a2"]));
    assert!((r["fs_hz"].as_f64().expect("fs") - 200.0).abs() < 1e-6);
    let modes = r["modes"].as_array().expect("modes");
    assert_eq!(modes.len(), 2, "{modes:?}");
    let f: Vec<f64> = modes
        .iter()
        .filter_map(|m| m["frequency_hz"].as_f64())
        .collect();
    assert!(f.windows(2).all(|w| w[0] < w[1]), "ascending: {f:?}");
    for (m, (f0, z0, shape, _)) in modes.iter().zip(MODES) {
        // Undamped natural frequency and damping ratio of each term of the closed form.
        let f_got = m["frequency_hz"].as_f64().expect("f");
        let z_got = m["damping_ratio"].as_f64().expect("xi");
        assert!((f_got / f0 - 1.0).abs() < 0.005, "{m}");
        assert!((z_got / z0 - 1.0).abs() < 0.2, "{m}");
        let s = floats(&m["shape"]);
        assert_eq!(s.len(), 3);
        assert!((s.iter().fold(0.0f64, |a, x| a.max(x.abs())) - 1.0).abs() < 1e-9);
        assert!(mac(&s, &shape) > 0.99, "{m}");
        assert_eq!(m["shape_complex"].as_array().map(Vec::len), Some(3));
        assert!(m["mpc"].as_f64().expect("mpc") > 0.95);
        assert!(m["n_poles"].as_u64().expect("poles") >= 3);
        let orders = floats(&m["orders"]);
        assert!(orders.len() == 2 && orders[0] <= orders[1]);
        assert!(m["frequency_std_hz"].as_f64().is_some() && m["damping_std"].as_f64().is_some());
    }
    check_png(&png);
    let s = spanlab_rerun::read_summary(&rrd).expect("recording");
    for e in [
        "/modes/diagram/poles/stable",
        "/modes/diagram/singular_value_1",
        "/modes/shapes/mode_2",
        "/modes/table",
    ] {
        assert!(s.entities.contains_key(e), "{e}: {:?}", s.entities.keys());
    }
    // EFDD at picks: the same two modes, read off the spectrum.
    let o = spanlab(
        &[
            "modes",
            "decay.csv",
            "--method",
            "efdd",
            "--pick",
            "7.3,19.1",
            "--json",
            "-q",
        ],
        &dir,
    );
    ok(&o);
    let v: Value = serde_json::from_slice(&o.stdout).expect("json");
    let modes = v["records"][0]["modes"].as_array().expect("modes").clone();
    assert_eq!(modes.len(), 2);
    for (m, (f0, _, shape, _)) in modes.iter().zip(MODES) {
        assert!(
            (m["frequency_hz"].as_f64().expect("f") / f0 - 1.0).abs() < 0.01,
            "{m}"
        );
        assert!(mac(&floats(&m["shape"]), &shape) > 0.98, "{m}");
    }
}

/// The modes `spanlab modes --json` identifies become a modal structure with one key
/// (`structure.modes_from`), whose eigen-analysis gives them back.
#[test]
fn identified_modes_become_a_modal_structure() {
    let dir = out_dir("modes-import");
    free_decay_csv(&dir.join("decay.csv"), 200.0, 20.0, 0.01);
    let o = spanlab(
        &["modes", "decay.csv", "--band", "2:40", "--json", "-q"],
        &dir,
    );
    ok(&o);
    std::fs::write(dir.join("modes.json"), &o.stdout).expect("write");
    let sets = [
        "structure.modes_from=\"modes.json\"",
        "structure.modal_masses_kg=[40.0, 25.0]",
        "moving_mass.mass_kg=0",
        "stations=[]",
        "tmds=[]",
        "time.dt_s=0.005",
    ];
    let mut args = vec!["eigen", "--json"];
    for s in &sets {
        args.extend(["--set", s]);
    }
    let o = spanlab(&args, &dir);
    ok(&o);
    let v: Value = serde_json::from_slice(&o.stdout).expect("json");
    let f = floats(&v["without_tmd"]["frequencies_hz"]);
    assert_eq!(f.len(), 2, "{v}");
    for (g, (f0, _, _, _)) in f.iter().zip(MODES) {
        assert!((g / f0 - 1.0).abs() < 0.005, "{g} vs {f0}");
    }
    // A configuration file's `modes_from` names a file beside it, from any working folder.
    std::fs::create_dir_all(dir.join("bridge")).expect("mkdir");
    std::fs::rename(dir.join("modes.json"), dir.join("bridge/modes.json")).expect("move");
    std::fs::write(
        dir.join("bridge/span.toml"),
        "[structure]\nmodes_from = \"modes.json\"\nmodal_masses_kg = [40.0, 25.0]\n\
         [moving_mass]\nmass_kg = 0\n[time]\ndt_s = 0.005\n",
    )
    .expect("write");
    let o = spanlab(&["--config", "bridge/span.toml", "eigen", "--json"], &dir);
    ok(&o);
    let v: Value = serde_json::from_slice(&o.stdout).expect("json");
    assert_eq!(
        v["without_tmd"]["frequencies_hz"],
        serde_json::json!(f),
        "{v}"
    );
    std::fs::rename(dir.join("bridge/modes.json"), dir.join("modes.json")).expect("move");
    // Without the masses the import says what is missing.
    let o = spanlab(
        &[
            "eigen",
            "--set",
            "structure.modes_from=\"modes.json\"",
            "--set",
            "moving_mass.mass_kg=0",
        ],
        &dir,
    );
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("structure.modal_masses_kg"), "{e}");
    // A simulation on it: a blow at a point, the stations every point.
    let mut args = vec!["simulate", "--json", "-q"];
    for s in &sets {
        args.extend(["--set", s]);
    }
    args.extend([
        "--set",
        "impulses=[{point = \"a1\", impulse_n_s = 5.0, at_s = 0.5}]",
        "--set",
        "time.duration_s=4.0",
    ]);
    let o = spanlab(&args, &dir);
    ok(&o);
    let v: Value = serde_json::from_slice(&o.stdout).expect("json");
    assert_eq!(v["stations"].as_array().map(Vec::len), Some(3), "{v}");
}

/// Runs `spanlab modes ARGS` in `dir`, expects exit status 1, returns stderr.
fn fails(dir: &Path, args: &[&str]) -> String {
    let mut all = vec!["modes"];
    all.extend_from_slice(args);
    let o = spanlab(&all, dir);
    let e = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(1), "{args:?}: {e}");
    assert!(!e.contains("panicked"), "{args:?}: {e}");
    e
}

#[test]
fn bad_modes_input_is_an_error_naming_the_file_the_channel_or_the_option() {
    let dir = out_dir("modes-bad-input");
    free_decay_csv(&dir.join("ok.csv"), 200.0, 20.0, 0.01);
    let base = std::fs::read_to_string(dir.join("ok.csv")).expect("csv");
    // A constant third channel.
    let constant: String = base
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 0 {
                format!("{l}\n")
            } else {
                let (head, _) = l.rsplit_once(',').expect("row");
                format!("{head},0.25\n")
            }
        })
        .collect();
    std::fs::write(dir.join("constant.csv"), constant).expect("w");
    // A NaN sample in the second row of data.
    let nan: String = base
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 2 {
                let (head, _) = l.rsplit_once(',').expect("row");
                format!("{head},NaN\n")
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    std::fs::write(dir.join("nan.csv"), nan).expect("w");
    // Half a second of data.
    let short: String = base.lines().take(101).map(|l| format!("{l}\n")).collect();
    std::fs::write(dir.join("short.csv"), short).expect("w");

    let e = fails(&dir, &["constant.csv"]);
    assert!(
        e.contains("constant.csv") && e.contains("`a2`") && e.contains("constant"),
        "{e}"
    );
    let e = fails(&dir, &["nan.csv"]);
    assert!(
        e.contains("nan.csv") && e.contains("NaN") && e.contains("a2"),
        "{e}"
    );
    let e = fails(&dir, &["short.csv"]);
    assert!(
        e.contains("short.csv") && e.contains("record at least"),
        "{e}"
    );
    let e = fails(&dir, &["ok.csv", "--block-rows", "2000"]);
    assert!(
        e.contains("ok.csv") && e.contains("2000 block rows") && e.contains("--block-rows"),
        "{e}"
    );
    let e = fails(&dir, &["ok.csv", "--band", "10:300"]);
    assert!(e.contains("Nyquist") && e.contains("100.00"), "{e}");
    let e = fails(&dir, &["ok.csv", "--orders", "2-60"]);
    assert!(
        e.contains("--orders 2-60") && e.contains("MIN:MAX:STEP"),
        "{e}"
    );
    let e = fails(&dir, &["ok.csv", "--orders", "60:2"]);
    assert!(e.contains("--orders") && e.contains("MIN <= MAX"), "{e}");
    let e = fails(&dir, &["ok.csv", "--ref", "a9"]);
    assert!(e.contains("a9") && e.contains("a0, a1, a2"), "{e}");
    let e = fails(&dir, &["missing.csv"]);
    assert!(
        e.contains("missing.csv") && e.contains("check the path"),
        "{e}"
    );
    let e = fails(&dir, &["ok.csv", "--set", "modal.mac_tolerance=2"]);
    assert!(e.contains("modal.mac_tolerance"), "{e}");

    // No structure, no modes: a result (exit 0), with the orders tried.
    noise_csv(&dir.join("noise.csv"), 200.0, 60.0);
    for method in ["ssi", "fdd"] {
        let o = spanlab(&["modes", "noise.csv", "--method", method, "-q"], &dir);
        ok(&o);
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(text.contains("no modes found"), "{method}: {text}");
        if method == "ssi" {
            assert!(text.contains("orders 2-60"), "{text}");
        }
    }
    let o = spanlab(&["modes", "noise.csv", "--json", "-q"], &dir);
    ok(&o);
    let v: Value = serde_json::from_slice(&o.stdout).expect("json");
    assert_eq!(v["records"][0]["modes"], serde_json::json!([]));
}
