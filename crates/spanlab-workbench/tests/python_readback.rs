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
                            ("record_features", "spanlab.record-features/5", spec["field_records"])]:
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

#[test]
fn pyarrow_and_polars_read_the_tables() {
    let python = std::env::var("SPANLAB_PYTHON").unwrap_or_else(|_| "python3".into());
    let ok = Command::new(&python)
        .args(["-c", "import pyarrow, polars"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if !ok {
        let msg = format!(
            "python read-back skipped: `{python}` cannot import pyarrow and polars (set SPANLAB_PYTHON)"
        );
        assert!(std::env::var("CI").as_deref() != Ok("true"), "{msg}");
        eprintln!("{msg}");
        return;
    }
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
