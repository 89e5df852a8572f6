//! Tables: record round trips (CSV, Parquet), the feature schema against the README's
//! column table, sweeps (shards, seeds).

use spanlab_data::parquet::read_parquet;
use spanlab_data::parquet::record_frame;
use spanlab_data::table::{SCHEMA_KEY, feature_frame, read_table, write_table};
use spanlab_data::{ReadOptions, read_record};
use spanlab_model::{ChannelKind, Scenario};
use spanlab_signal::SensorModel;
use spanlab_workbench::WorkspaceConfig;
use spanlab_workbench::analyze::{feature_runs, run_identify};
use spanlab_workbench::features;
use spanlab_workbench::load::LoadRequest;
use spanlab_workbench::log::{Log, Verbosity};
use spanlab_workbench::sweep::{SweepConfig, SweepReport, SweepRequest, draw, measure, sweep};

mod common;
use common::rows;

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("spanlab-tables-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("dir");
    d.join(name)
}

fn small_sweep(n: usize, seed: u64) -> SweepConfig {
    SweepConfig {
        n,
        seed,
        ..SweepConfig::default()
    }
}

#[test]
fn records_round_trip_through_csv_and_parquet() {
    let cases = draw(&small_sweep(1, 3), &Scenario::default());
    let c = &cases[0];
    let rec = measure(&c.id(), &c.scenario, &c.labels, &SensorModel::default()).expect("measure");
    for ext in ["csv", "parquet"] {
        let p = tmp(&format!("rec.{ext}"));
        if ext == "parquet" {
            spanlab_data::write_record(&rec, &p).expect("write");
        } else {
            let mut df = record_frame(&rec).expect("frame");
            write_table(&mut df, &p).expect("write");
        }
        let back = read_record(&p, &ReadOptions::default()).expect("read back");
        assert!((back.fs_hz - rec.fs_hz).abs() < 1e-9 * rec.fs_hz, "{ext}");
        assert_eq!(back.channels.len(), rec.channels.len());
        for (a, b) in back.channels.iter().zip(&rec.channels) {
            // The column `acc_L1_m_per_s2` reads back as the channel `L1`.
            assert_eq!(a.name, b.name);
            // Parquet is exact; CSV prints shortest round-trip decimals.
            assert_eq!(a.samples, b.samples, "{ext}: {}", a.name);
        }
        if ext == "parquet" {
            // spanlab's own records keep their channels' kinds and positions, and labels.
            for (a, b) in back.channels.iter().zip(&rec.channels) {
                assert_eq!((a.kind, a.position_m), (b.kind, b.position_m), "{}", a.name);
            }
            assert!(back.channels.iter().any(|c| c.kind == ChannelKind::Station));
            assert_eq!(back.labels, rec.labels);
        } else {
            assert!(
                back.channels
                    .iter()
                    .all(|c| c.kind == ChannelKind::Measured)
            );
        }
    }
}

/// The columns the README documents under `heading`: the first column of the table that
/// follows it, in order.
fn readme_columns_under(heading: &str) -> Vec<String> {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../README.md"))
        .expect("README.md");
    let section = readme
        .split(heading)
        .nth(1)
        .unwrap_or_else(|| panic!("a '{heading}' section in the README"));
    section
        .lines()
        .skip_while(|l| !l.starts_with('|'))
        .take_while(|l| l.starts_with('|'))
        .skip(2)
        .filter_map(|l| l.split('|').nth(1))
        .map(|c| c.trim().trim_matches('`').to_string())
        .collect()
}

/// The channel-level feature columns the README documents.
fn readme_columns() -> Vec<String> {
    readme_columns_under("### Feature table columns")
}

fn column_names(df: &polars::prelude::DataFrame) -> Vec<String> {
    df.get_column_names()
        .iter()
        .map(|n| n.to_string())
        .collect()
}

/// A small field sweep written by `spanlab sweep`'s library call, shard `shard` of `shards`.
fn field_sweep(out: &std::path::Path, n: usize, seed: u64, shard: (usize, usize)) -> SweepReport {
    field_sweep_with(out, n, seed, shard, false)
}

fn field_sweep_with(
    out: &std::path::Path,
    n: usize,
    seed: u64,
    shard: (usize, usize),
    records: bool,
) -> SweepReport {
    let spec = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../pipelines/field-sweep.toml"
    );
    sweep(
        &WorkspaceConfig::default(),
        &SweepRequest {
            out: out.to_path_buf(),
            spec: Some(spec.into()),
            n: Some(n),
            seed: Some(seed),
            shard,
            records,
            ..SweepRequest::default()
        },
        Log(Verbosity::Quiet),
    )
    .expect("field sweep")
}

#[test]
fn features_of_a_sweep_record_file_are_the_sweeps_rows() {
    // What a classifier trained on a sweep meets later: `spanlab features --record-out` of a
    // record file. The same record must give the same rows, bit for bit.
    let out = tmp("field-records");
    let report = field_sweep_with(&out, 5, 21, (0, 1), true);
    let mut files: Vec<std::path::PathBuf> = std::fs::read_dir(out.join("records/shard=0"))
        .expect("records")
        .map(|e| e.expect("entry").path())
        .collect();
    files.sort();
    assert_eq!(files.len(), 5);
    let cfg = WorkspaceConfig::default();
    let runs = feature_runs(
        &cfg,
        &LoadRequest {
            files,
            ..LoadRequest::default()
        },
        run_identify(&cfg, None, None, None).expect("blind"),
        true,
        Log(Verbosity::Quiet),
    )
    .expect("runs");
    let refs: Vec<_> = runs.iter().collect();
    let rows = features::rows(&cfg, &refs, None).expect("rows");
    let records: Vec<_> = runs
        .iter()
        .map(|r| features::record_row(r).expect("record row"))
        .collect();
    let (again, again_records) = (tmp("again.parquet"), tmp("again-records.parquet"));
    features::write(&rows, &again).expect("write");
    features::write_records(&records, &again_records).expect("write");
    let sort = |df: polars::prelude::DataFrame, by: &[&str]| {
        df.sort(by.to_vec(), Default::default()).expect("sort")
    };
    let (a, _) = read_parquet(&report.features).expect("sweep rows");
    let (b, _) = read_parquet(&again).expect("features rows");
    assert!(
        sort(a, &["record", "channel"]).equals_missing(&sort(b, &["record", "channel"])),
        "channel rows differ"
    );
    let (a, _) = read_parquet(&report.record_features).expect("sweep records");
    let (b, _) = read_parquet(&again_records).expect("features records");
    assert_eq!(a.height(), 5);
    assert!(
        sort(a, &["record"]).equals_missing(&sort(b, &["record"])),
        "record rows differ"
    );
}

#[test]
fn record_level_tables_have_the_readme_columns_a_schema_version_and_the_truth() {
    let out = tmp("field-sweep");
    let report = field_sweep(&out, 12, 3, (0, 1));
    let (df, meta) = read_parquet(&report.record_features).expect("read record table");
    assert_eq!(
        column_names(&df),
        readme_columns_under("### Record-level feature columns"),
        "the README's record-level table and the file differ"
    );
    assert_eq!(df.height(), 12, "one row per record");
    let schema = |m: &[(String, String)]| {
        m.iter()
            .find(|(k, _)| k == SCHEMA_KEY)
            .map(|(_, v)| v.clone())
    };
    assert_eq!(schema(&meta).as_deref(), Some("spanlab.record-features/6"));
    let (channels, meta) = read_parquet(&report.features).expect("read channel table");
    assert_eq!(schema(&meta).as_deref(), Some("spanlab.channel-features/2"));
    assert_eq!(column_names(&channels), readme_columns());
    // A field record is its stations: no row of the TMD mass's own channel (which would
    // give the label away), one row per station.
    let names = channels
        .column("channel")
        .expect("col")
        .str()
        .expect("str")
        .clone();
    assert!(
        (0..channels.height()).all(|k| names.get(k).is_some_and(|n| n.starts_with('S'))),
        "a field sweep's channel rows are the stations'"
    );
    let per_record = df
        .column("stations")
        .expect("col")
        .u64()
        .expect("u64")
        .clone();
    let stations: u64 = (0..df.height()).filter_map(|k| per_record.get(k)).sum();
    assert_eq!(channels.height() as u64, stations);
    // The truth: a TMD record has a family other than bare and its μ, tuning and damping
    // over the optimum; a bare one none of them.
    let present = df
        .column("tmd_present")
        .expect("col")
        .bool()
        .expect("bool")
        .clone();
    let family = df
        .column("family")
        .expect("col")
        .str()
        .expect("str")
        .clone();
    let mu = df
        .column("tmd_mass_ratio")
        .expect("col")
        .f64()
        .expect("f64")
        .clone();
    let blind = df.column("f0_prior_hz").expect("col");
    assert_eq!(blind.null_count(), 12, "a blind sweep has no prior");
    for k in 0..df.height() {
        let tmd = present.get(k).expect("label");
        assert_eq!(family.get(k) == Some("bare"), !tmd, "row {k}");
        assert_eq!(mu.get(k).is_some(), tmd, "row {k}");
        if let Some(m) = mu.get(k) {
            assert!((0.005..=0.24).contains(&m), "row {k}: mu {m}");
        }
    }
}

#[test]
fn field_sweep_shards_make_the_whole_record_table() {
    let whole = field_sweep(&tmp("field-whole"), 6, 9, (0, 1));
    let (all, _) = read_parquet(&whole.record_features).expect("whole");
    let mut parts = Vec::new();
    for shard in 0..2 {
        let r = field_sweep(&tmp("field-parts"), 6, 9, (shard, 2));
        parts.push(read_parquet(&r.record_features).expect("part").0);
    }
    let mut union = parts[0].vstack(&parts[1]).expect("stack");
    union = union.sort(["record"], Default::default()).expect("sort");
    let all = all.sort(["record"], Default::default()).expect("sort");
    assert!(union.equals_missing(&all), "shards differ from the whole");
}

#[test]
fn feature_tables_have_the_columns_the_readme_documents_in_order() {
    let cases = draw(&small_sweep(4, 5), &Scenario::default());
    let rows = rows(&cases);
    let p = tmp("features.parquet");
    let mut df = feature_frame(&rows).expect("frame");
    write_table(&mut df, &p).expect("write");
    let back = read_table(&p).expect("read");
    let written: Vec<String> = back
        .get_column_names()
        .iter()
        .map(|n| n.to_string())
        .collect();
    assert_eq!(
        written,
        readme_columns(),
        "the README's feature table and the file differ"
    );
    assert_eq!(back.height(), rows.len());
    assert!(back.equals_missing(&df));
    // Every channel's position is in the table.
    assert_eq!(back.column("station_m").expect("station_m").null_count(), 0);
    // A bad extension is refused and leaves nothing.
    let bad = tmp("features.xlsx");
    assert!(write_table(&mut df, &bad).is_err() && !bad.exists());
}

#[test]
fn shards_partition_the_sweep_and_the_seed_fixes_every_bit() {
    let cfg = small_sweep(12, 11);
    let all = draw(&cfg, &Scenario::default());
    let whole = rows(&all);
    let again = rows(&draw(&cfg, &Scenario::default()));
    assert_eq!(
        feature_frame(&whole).expect("a"),
        feature_frame(&again).expect("b")
    );
    let mut union = Vec::new();
    for shard in 0..3 {
        let mine: Vec<_> = all
            .iter()
            .filter(|c| c.index % 3 == shard)
            .cloned()
            .collect();
        union.extend(rows(&mine));
    }
    union.sort_by(|a, b| {
        (a.record.as_str(), a.channel.as_str()).cmp(&(b.record.as_str(), b.channel.as_str()))
    });
    let mut sorted = whole.clone();
    sorted.sort_by(|a, b| {
        (a.record.as_str(), a.channel.as_str()).cmp(&(b.record.as_str(), b.channel.as_str()))
    });
    assert_eq!(union, sorted);
    // Half the cases carry a TMD, about.
    let with = all
        .iter()
        .filter(|c| c.labels.tmd_present == Some(true))
        .count();
    assert!((3..=9).contains(&with), "{with}");
}
