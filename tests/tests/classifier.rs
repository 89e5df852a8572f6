//! The classifier example (examples/classifier.py) on small field sweeps: trained on one
//! seeded draw, evaluated on an independent one, its accuracy on records with two or three
//! stations held at a floor that chance cannot reach (a coin on ~140 balanced records
//! scores 50 % ± 4 %).
//!
//! Python comes from `SPANLAB_PYTHON` (`.ci/run` installs polars and scikit-learn), else
//! `python3`; without them the test prints a notice and passes, except under CI (`CI=true`).

use std::path::{Path, PathBuf};
use std::process::Command;

use spanlab_workbench::sweep::{SweepRequest, sweep};
use spanlab_workbench::{Log, Verbosity, WorkspaceConfig};

/// The accuracy floor on the independent draw's records with 2-3 stations.
const FLOOR_2_3_STATIONS: f64 = 0.80;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn field_sweep(out: &Path, n: usize, seed: u64) {
    sweep(
        &WorkspaceConfig::default(),
        &SweepRequest {
            out: out.to_path_buf(),
            spec: Some(root().join("pipelines/field-sweep.toml")),
            n: Some(n),
            seed: Some(seed),
            shard: (0, 1),
            ..SweepRequest::default()
        },
        Log(Verbosity::Quiet),
    )
    .expect("field sweep");
}

#[test]
fn the_example_classifier_beats_chance_by_far_on_an_independent_draw() {
    let python = std::env::var("SPANLAB_PYTHON").unwrap_or_else(|_| "python3".into());
    let ok = Command::new(&python)
        .args(["-c", "import polars, sklearn"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if !ok {
        let msg = format!(
            "classifier example skipped: `{python}` cannot import polars and sklearn (set SPANLAB_PYTHON)"
        );
        assert!(std::env::var("CI").as_deref() != Ok("true"), "{msg}");
        eprintln!("{msg}");
        return;
    }
    let dir = std::env::temp_dir().join(format!("spanlab-classifier-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let (train, test) = (dir.join("train"), dir.join("test"));
    field_sweep(&train, 400, 31);
    field_sweep(&test, 200, 32);
    let json = dir.join("result.json");
    let out = Command::new(&python)
        .arg(root().join("examples/classifier.py"))
        .arg("--train")
        .arg(&train)
        .arg("--test")
        .arg(&test)
        .arg("--json")
        .arg(&json)
        .output()
        .expect("python");
    println!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "the example failed");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).expect("result")).expect("json");
    let _ = std::fs::remove_dir_all(&dir);
    let group = |name: &str| {
        let g = v["accuracy"]
            .as_array()
            .expect("rows")
            .iter()
            .find(|r| r["group"] == name)
            .unwrap_or_else(|| panic!("no group {name}"));
        (
            g["correct"].as_f64().expect("correct"),
            g["records"].as_f64().expect("records"),
        )
    };
    let (right, n) = group("2 or 3 stations");
    assert!(n >= 100.0, "{n} records with 2-3 stations");
    assert!(
        right / n >= FLOOR_2_3_STATIONS,
        "accuracy {:.3} on {n} records with 2-3 stations, floor {FLOOR_2_3_STATIONS}",
        right / n
    );
    // Both classes are found: a classifier that says one answer everywhere scores ~50 %.
    let cm = &v["confusion_2_3_stations"];
    for (t, p) in [(0, 0), (1, 1)] {
        let hits = cm[t][p].as_f64().expect("count");
        let all = cm[t][0].as_f64().expect("c") + cm[t][1].as_f64().expect("c");
        assert!(hits / all >= 0.7, "class {t}: {hits} of {all} right");
    }
}
