//! Python reads spanlab's tables as they are: pyarrow and polars read a feature table, a
//! two-shard Hive-partitioned sweep and both tables of a two-shard field sweep, and check
//! the schema, its version and the row counts.
//!
//! Python comes from `SPANLAB_PYTHON` (`.ci/run` installs pyarrow and polars in a virtual
//! environment), else `python3`. Without them the test prints a notice and passes, except
//! under CI (`CI=true`), where it fails.

use std::process::Command;

use spanlab_data::table::{feature_frame, write_table};
use spanlab_identify::COLUMNS;
use spanlab_model::Scenario;
use spanlab_workbench::WorkspaceConfig;
use spanlab_workbench::log::{Log, Verbosity};
use spanlab_workbench::sweep::{SweepConfig, SweepRequest, draw, sweep};

mod common;
use common::rows;

const SCRIPT: &str = r#"
import json, sys
import pyarrow.parquet as pq
import polars as pl
spec = json.loads(sys.argv[1])
t = pq.read_table(spec["file"])
assert t.column_names == spec["columns"], t.column_names
assert t.num_rows == spec["rows"], t.num_rows
df = pl.read_parquet(spec["file"])
assert df.columns == spec["columns"] and df.height == spec["rows"]
assert df.schema["tmd_present"] == pl.Boolean and df.schema["peak1_hz"] == pl.Float64
hive = pl.scan_parquet(spec["dir"] + "/**/*.parquet", hive_partitioning=True).collect()
assert hive.height == spec["sweep_rows"], hive.height
assert sorted(hive["shard"].unique().to_list()) == [0, 1], hive["shard"].unique()
print("python read", t.num_rows, "rows and", hive.height, "sweep rows from", hive["shard"].n_unique(), "shards")
# A two-shard field sweep: both tables, each read as one Hive-partitioned table by polars and
# pyarrow, and every file read alike by both, with its schema version.
import glob
import pyarrow.dataset as ds
for table, schema, rows in [("features", "spanlab.channel-features/2", None),
                            ("record_features", "spanlab.record-features/6", spec["field_records"])]:
    root = spec["field"] + "/" + table
    files = sorted(glob.glob(root + "/shard=*/part-0.parquet"))
    assert len(files) == 2, files
    for f in files:
        meta = pq.read_metadata(f).metadata
        assert meta[b"spanlab.schema"].decode() == schema, meta
        assert pl.from_arrow(pq.read_table(f)).equals(pl.read_parquet(f)), f
    hive = pl.scan_parquet(root + "/**/*.parquet", hive_partitioning=True).collect()
    arrow = ds.dataset(root, format="parquet", partitioning="hive").to_table()
    assert arrow.num_rows == hive.height, (arrow.num_rows, hive.height)
    assert sorted(hive["shard"].unique().to_list()) == [0, 1]
    if rows is not None:
        assert hive.height == rows, hive.height
        assert hive["record"].n_unique() == rows
        assert hive.schema["tmd_probability"] == pl.Float64 and hive.schema["family"] == pl.String
    print("python read", table, "of the field sweep:", hive.height, "rows")
"#;

/// The Python of `SPANLAB_PYTHON` (else `python3`) if it imports `modules`; None, with a
/// notice, when it does not (a failure under CI).
fn python_with(modules: &str, test: &str) -> Option<String> {
    let python = std::env::var("SPANLAB_PYTHON").unwrap_or_else(|_| "python3".into());
    let ok = Command::new(&python)
        .args(["-c", &format!("import {modules}")])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if !ok {
        let msg =
            format!("{test} skipped: `{python}` cannot import {modules} (set SPANLAB_PYTHON)");
        assert!(std::env::var("CI").as_deref() != Ok("true"), "{msg}");
        eprintln!("{msg}");
        return None;
    }
    Some(python)
}

#[test]
fn pyarrow_and_polars_read_the_tables() {
    let Some(python) = python_with("pyarrow, polars", "python read-back") else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("spanlab-py-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let cfg = SweepConfig {
        n: 6,
        seed: 2,
        ..SweepConfig::default()
    };
    let all = draw(&cfg, &Scenario::default());
    let mut total = 0;
    for shard in 0..2 {
        let mine: Vec<_> = all
            .iter()
            .filter(|c| c.index % 2 == shard)
            .cloned()
            .collect();
        let part = rows(&mine);
        total += part.len();
        let mut df = feature_frame(&part).expect("frame");
        write_table(
            &mut df,
            &dir.join("sweep")
                .join(format!("shard={shard}"))
                .join("part-0.parquet"),
        )
        .expect("write");
    }
    let field = dir.join("field");
    for shard in 0..2 {
        sweep(
            &WorkspaceConfig::default(),
            &SweepRequest {
                out: field.clone(),
                spec: Some(
                    concat!(
                        env!("CARGO_MANIFEST_DIR"),
                        "/../../pipelines/field-sweep.toml"
                    )
                    .into(),
                ),
                n: Some(6),
                seed: Some(4),
                shard: (shard, 2),
                ..SweepRequest::default()
            },
            Log(Verbosity::Quiet),
        )
        .expect("field sweep");
    }
    let rows = rows(&all);
    let file = dir.join("features.parquet");
    let mut df = feature_frame(&rows).expect("frame");
    write_table(&mut df, &file).expect("write");
    let spec = format!(
        "{{\"file\": {:?}, \"dir\": {:?}, \"field\": {:?}, \"field_records\": 6, \"rows\": {}, \"sweep_rows\": {total}, \"columns\": [{}]}}",
        file.to_string_lossy(),
        dir.join("sweep").to_string_lossy(),
        field.to_string_lossy(),
        rows.len(),
        COLUMNS
            .iter()
            .map(|c| format!("\"{c}\""))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let out = Command::new(&python)
        .args(["-c", SCRIPT, &spec])
        .output()
        .expect("python");
    println!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let _ = std::fs::remove_dir_all(&dir);
    assert!(out.status.success(), "python could not read the tables");
}

/// Parquet records written by pyarrow with columns spanlab does not read as numbers
/// (decimals, a struct, a map, times of day, 16-bit floats, text, a timestamp, a duration):
/// each is an error that names the column or the type and the fix, never a panic (polars
/// panics on decimal and nested columns in this build).
#[test]
fn parquet_columns_that_are_not_numbers_are_named() {
    let Some(python) = python_with("pyarrow, numpy", "pyarrow column types") else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("spanlab-pytypes-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let script = r#"
import sys, datetime, decimal
import numpy as np, pyarrow as pa, pyarrow.parquet as pq
d = sys.argv[1]; n = 400
t = pa.array(np.arange(n) / 200.0)
a = np.sin(np.arange(n) * 0.3)
cols = {
    "decimal": pa.array([decimal.Decimal(f"{v:.5f}") for v in a], pa.decimal128(10, 5)),
    "struct": pa.array([{"x": float(v)} for v in a]),
    "map": pa.array([[("k", float(v))] for v in a], pa.map_(pa.string(), pa.float64())),
    "time": pa.array([datetime.time(0, 0, k % 60) for k in range(n)], pa.time64("us")),
    "float16": pa.array(a.astype(np.float16)),
    "text": pa.array([f"{v}" for v in a]),
    "timestamp": pa.array(np.arange(n).astype("datetime64[ms]")),
    "duration": pa.array(np.arange(n).astype("timedelta64[us]")),
}
for name, col in cols.items():
    pq.write_table(pa.table({"time_s": t, "a0": pa.array(a), name: col}), f"{d}/{name}.parquet")
"#;
    let out = Command::new(&python)
        .args(["-c", script, dir.to_str().expect("utf8")])
        .output()
        .expect("python");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let opts = spanlab_data::ReadOptions::default();
    for (name, says) in [
        (
            "decimal",
            "column `decimal`: the column holds decimal numbers",
        ),
        ("struct", "column `struct`: the column holds nested values"),
        ("map", "column `map`: the column holds nested values"),
        ("time", "column `time`: the column holds times of day"),
        (
            "float16",
            "column `float16`: the column holds 16-bit floats",
        ),
        (
            "text",
            "column `text`: the column holds str values, not numbers",
        ),
        (
            "timestamp",
            "column `timestamp`: the column holds timestamps or dates",
        ),
        ("duration", "cast the columns to floats"),
    ] {
        let path = dir.join(format!("{name}.parquet"));
        let e = std::panic::catch_unwind(|| spanlab_data::read_record(&path, &opts))
            .unwrap_or_else(|_| panic!("{name}: the reader panicked"))
            .expect_err(name)
            .to_string();
        assert!(
            e.contains(&format!("{name}.parquet")) && e.contains(says),
            "{name}: {e}"
        );
    }
}
