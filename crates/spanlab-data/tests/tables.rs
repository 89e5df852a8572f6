//! Tables: record round trips (CSV, Parquet), the feature schema, sweeps (shards, seeds).

use spanlab_data::features::COLUMNS;
use spanlab_data::sweep::{SweepConfig, draw, run};
use spanlab_data::table::{feature_frame, read_table, record_frame, write_table};
use spanlab_data::{ReadOptions, read_record};
use spanlab_identify::IdentifyConfig;
use spanlab_model::Scenario;
use spanlab_signal::SensorModel;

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

fn id() -> IdentifyConfig {
    IdentifyConfig {
        f0_hz: 9.7938,
        ..IdentifyConfig::default()
    }
}

#[test]
fn records_round_trip_through_csv_and_parquet() {
    let cases = draw(&small_sweep(1, 3), &Scenario::default());
    let rec = spanlab_data::sweep::measure(&cases[0], &SensorModel::default()).expect("measure");
    for ext in ["csv", "parquet"] {
        let p = tmp(&format!("rec.{ext}"));
        let mut df = record_frame(&rec).expect("frame");
        write_table(&mut df, &p).expect("write");
        let back = read_record(&p, &ReadOptions::default()).expect("read back");
        assert!((back.fs_hz - rec.fs_hz).abs() < 1e-9 * rec.fs_hz, "{ext}");
        assert_eq!(back.channels.len(), rec.channels.len());
        for (a, b) in back.channels.iter().zip(&rec.channels) {
            assert_eq!(a.name, b.name);
            // Parquet is exact; CSV prints shortest round-trip decimals.
            assert_eq!(a.samples, b.samples, "{ext}: {}", a.name);
        }
    }
}

#[test]
fn feature_tables_have_the_documented_columns_in_order() {
    let cases = draw(&small_sweep(4, 5), &Scenario::default());
    let (rows, _) = run(&cases, &SensorModel::default(), &id(), false, &|| ()).expect("run");
    let df = feature_frame(&rows).expect("frame");
    let names: Vec<String> = df
        .get_column_names()
        .iter()
        .map(|n| n.to_string())
        .collect();
    assert_eq!(names, COLUMNS);
    assert_eq!(df.height(), rows.len());
    let p = tmp("features.parquet");
    let mut df2 = df.clone();
    write_table(&mut df2, &p).expect("write");
    assert!(read_table(&p).expect("read").equals_missing(&df));
    // A bad extension is refused and leaves nothing.
    let bad = tmp("features.xlsx");
    assert!(write_table(&mut df2, &bad).is_err() && !bad.exists());
}

#[test]
fn shards_partition_the_sweep_and_the_seed_fixes_every_bit() {
    let cfg = small_sweep(12, 11);
    let all = draw(&cfg, &Scenario::default());
    let (whole, _) = run(&all, &SensorModel::default(), &id(), false, &|| ()).expect("whole");
    let again = run(
        &draw(&cfg, &Scenario::default()),
        &SensorModel::default(),
        &id(),
        false,
        &|| (),
    )
    .expect("again")
    .0;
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
        union.extend(
            run(&mine, &SensorModel::default(), &id(), false, &|| ())
                .expect("shard")
                .0,
        );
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
