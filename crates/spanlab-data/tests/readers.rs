//! Readers: every bad input is an error naming the file and the place, never a panic.

use std::path::PathBuf;

use spanlab_data::{ReadOptions, TimeBase, read_record};
use spanlab_model::Unit;

/// Writes `body` to `name` in a scratch folder of this process and this test (the test
/// harness names each test's thread after it), so that tests running in parallel never
/// share a file.
fn write(name: &str, body: &[u8]) -> PathBuf {
    let test = std::thread::current()
        .name()
        .unwrap_or("main")
        .replace(':', "_");
    let d = std::env::temp_dir()
        .join(format!("spanlab-data-{}", std::process::id()))
        .join(test);
    std::fs::create_dir_all(&d).expect("dir");
    let p = d.join(name);
    std::fs::write(&p, body).expect("write");
    p
}

fn err(name: &str, body: &str, opts: &ReadOptions) -> String {
    let p = write(name, body.as_bytes());
    let e = read_record(&p, opts).expect_err("should fail").to_string();
    assert!(e.contains(name), "{e}");
    e
}

fn rows(n: usize, dt: f64) -> String {
    (0..n)
        .map(|k| format!("{},{}\n", k as f64 * dt, (k as f64 * 0.3).sin()))
        .collect()
}

#[test]
fn header_csv_reads_with_its_time_base() {
    let p = write(
        "ok.csv",
        format!("time_s,a\n{}", rows(100, 0.01)).as_bytes(),
    );
    let r = read_record(&p, &ReadOptions::default()).expect("read");
    assert!((r.fs_hz - 100.0).abs() < 1e-9);
    assert_eq!(r.channels.len(), 1);
    assert_eq!(r.channels[0].samples.len(), 100);
    // --unit g converts to m/s².
    let g = read_record(
        &p,
        &ReadOptions {
            unit: Some(Unit::G),
            ..ReadOptions::default()
        },
    )
    .expect("read");
    assert!((g.channels[0].samples[5] - 9.80665 * r.channels[0].samples[5]).abs() < 1e-12);
}

#[test]
fn headerless_csv_needs_column_names() {
    let body = rows(50, 0.0025);
    let e = err("nohead.csv", &body, &ReadOptions::default());
    assert!(e.contains("--columns"), "{e}");
    let p = write("nohead2.csv", body.as_bytes());
    let opts = ReadOptions {
        columns: Some(vec!["time_s".into(), "a0".into()]),
        ..ReadOptions::default()
    };
    let r = read_record(&p, &opts).expect("read");
    assert_eq!(r.channels[0].name, "a0");
    assert!((r.fs_hz - 400.0).abs() < 1e-6);
}

#[test]
fn every_bad_input_names_the_place_and_the_fix() {
    let o = ReadOptions::default();
    assert!(err("empty.csv", "", &o).contains("empty"));
    assert!(err("nan.csv", "time_s,a\n0,1\n0.01,NaN\n", &o).contains("line 3, column `a`"));
    assert!(err("inf.csv", "time_s,a\n0,1\n0.01,inf\n", &o).contains("finite"));
    assert!(err("text.csv", "time_s,a\n0,1\n0.01,abc\n", &o).contains("`abc` is not a number"));
    assert!(err("fields.csv", "time_s,a\n0,1\n0.01;2\n", &o).contains("separator"));
    assert!(err("dup.csv", "a,a\n1,2\n", &o).contains("appears twice"));
    assert!(err("back.csv", "time_s,a\n0,1\n0.02,1\n0.01,1\n", &o).contains("backwards"));
    assert!(err("notime.csv", "a\n1\n2\n", &o).contains("--fs"));
    assert!(err("one.csv", "time_s,a\n0,1\n", &o).contains("two samples"));
    let e = err("uneven.csv", "time_s,a\n0,1\n0.01,2\n0.03,3\n0.04,1\n", &o);
    assert!(
        e.contains("uneven time step") && e.contains("--resample") && e.contains("line 4"),
        "{e}"
    );
}

#[test]
fn printed_time_rounding_is_tolerated_and_jitter_reported_or_resampled() {
    // A 7314.29 Hz time column printed to 1 µs (as the footbridge file is).
    let fs = 51200.0 / 7.0;
    let body: String = (0..2000)
        .map(|k| format!("{:.6},{}\n", k as f64 / fs, k % 7))
        .collect();
    let p = write("rounded.csv", format!("time_s,a\n{body}").as_bytes());
    let r = read_record(&p, &ReadOptions::default()).expect("rounding tolerated");
    assert!((r.fs_hz / fs - 1.0).abs() < 1e-6);
    let TimeBase::Column { jitter, resampled } = r.time_base else {
        panic!("column")
    };
    assert!(jitter > 0.0 && jitter < 0.01 && !resampled);
    // Uneven sampling resampled on request onto the median step, linear in between: the
    // sample dropped at 0.02 s is filled, and the rate is the sensor's 100 Hz, not the mean
    // step's 75 Hz.
    let p = write("uneven2.csv", b"time_s,a\n0,0\n0.01,1\n0.03,3\n0.04,4\n");
    let r = read_record(
        &p,
        &ReadOptions {
            resample: true,
            ..ReadOptions::default()
        },
    )
    .expect("resampled");
    let s = &r.channels[0].samples;
    assert!((r.fs_hz - 100.0).abs() < 1e-9, "{}", r.fs_hz);
    assert_eq!(s.len(), 5, "{s:?}");
    assert!(
        s.iter()
            .enumerate()
            .all(|(k, v)| (v - k as f64).abs() < 1e-9),
        "{s:?}"
    );
    // A gap is not resampled: it would invent the samples in it.
    let gap: String = (0..20)
        .map(|k| format!("{},{}\n", k as f64 * 0.01, k))
        .chain((0..20).map(|k| format!("{},{}\n", 1.0 + k as f64 * 0.01, k)))
        .collect();
    let p = write("gap.csv", format!("time_s,a\n{gap}").as_bytes());
    let e = read_record(
        &p,
        &ReadOptions {
            resample: true,
            ..ReadOptions::default()
        },
    )
    .expect_err("gap")
    .to_string();
    assert!(e.contains("a gap of") && e.contains("line 22"), "{e}");
}

const LVM: &str = "LabVIEW Measurement,\nSeparator,Comma\n***End_of_Header***,\n,\nChannels,2,,\nY_Unit_Label,g,g,\nDelta_X,0.001,0.001,\n***End_of_Header***,,,\nX_Value,Acceleration_0,Acceleration_1,Comment\n";

#[test]
fn lvm_reads_names_units_and_rate() {
    let body: String = (0..500)
        .map(|k| format!("{:.6},{},{}\n", k as f64 / 1000.0, 0.5, -0.25))
        .collect();
    let p = write("ok.lvm", format!("{LVM}{body}").as_bytes());
    let r = read_record(&p, &ReadOptions::default()).expect("lvm");
    assert_eq!(
        r.channels
            .iter()
            .map(|c| c.name.as_str())
            .collect::<Vec<_>>(),
        ["Acceleration_0", "Acceleration_1"]
    );
    assert_eq!(r.channels[0].unit, Unit::G);
    assert!((r.channels[0].samples[0] - 0.5 * 9.80665).abs() < 1e-12);
    assert!((r.fs_hz - 1000.0).abs() < 1e-6);
    let e = err(
        "trunc.lvm",
        "LabVIEW Measurement,\nSeparator,Comma\n***End_of_Header***,\n",
        &ReadOptions::default(),
    );
    assert!(e.contains("two header blocks"));
    // Each channel's label counts: a second channel in m/s2 is read in m/s2, not in the
    // first one's g (9.81 times off).
    let p = write(
        "units.lvm",
        format!(
            "{}{body}",
            LVM.replace("Y_Unit_Label,g,g", "Y_Unit_Label,g,m/s2")
        )
        .as_bytes(),
    );
    let r = read_record(&p, &ReadOptions::default()).expect("g and m/s2");
    assert_eq!(
        (r.channels[0].unit, r.channels[1].unit),
        (Unit::G, Unit::MPerS2)
    );
    assert!((r.channels[0].samples[0] - 0.5 * 9.80665).abs() < 1e-12);
    assert!((r.channels[1].samples[0] + 0.25).abs() < 1e-12);
    // Labels that do not pair with the channels are named.
    let e = err(
        "count.lvm",
        &LVM.replace("Y_Unit_Label,g,g", "Y_Unit_Label,g,g,g"),
        &ReadOptions::default(),
    );
    assert!(
        e.contains("the unit label `g` (field 4) stands under no channel's column")
            && e.contains("Y_Unit_Label"),
        "{e}"
    );
    // A blank label beside labelled channels is named (read in --unit, it could be 9.81
    // times off); a row of blanks is no row: every channel takes --unit.
    let e = err(
        "blank.lvm",
        &LVM.replace("Y_Unit_Label,g,g", "Y_Unit_Label,g,"),
        &ReadOptions::default(),
    );
    assert!(
        e.contains("no unit label for channel `Acceleration_1` (column 3)"),
        "{e}"
    );
    let p = write(
        "blanks.lvm",
        format!(
            "{}{body}",
            LVM.replace("Y_Unit_Label,g,g", "Y_Unit_Label,,")
        )
        .as_bytes(),
    );
    let opts = ReadOptions {
        unit: Some(Unit::G),
        ..ReadOptions::default()
    };
    let r = read_record(&p, &opts).expect("blank labels");
    assert_eq!((r.channels[0].unit, r.channels[1].unit), (Unit::G, Unit::G));
    // An acceleration unit spanlab does not read is refused, not left out.
    for unit in ["mg", "in/s^2", "ft/s/s"] {
        let e = err(
            "mg.lvm",
            &LVM.replace("Y_Unit_Label,g,g", &format!("Y_Unit_Label,g,{unit}")),
            &ReadOptions::default(),
        );
        assert!(
            e.contains(&format!(
                "is in `{unit}`, an acceleration unit spanlab does not read"
            )),
            "{e}"
        );
    }
}

/// LabVIEW's `X_Columns Multi`: an X column before each channel, its unit label blank. The
/// labels pair with the columns they stand under; the X columns must repeat the first.
#[test]
fn lvm_with_an_x_column_per_channel_pairs_labels_by_column() {
    let header = "LabVIEW Measurement\nSeparator\tTab\nX_Columns\tMulti\n***End_of_Header***\n\nChannels\t2\t\t\t\nY_Unit_Label\tN\t\tg\t\n***End_of_Header***\t\t\t\t\nX_Value\tForce\tX_Value\tAcceleration\tComment\n";
    let body = |skew: f64| -> String {
        (0..400)
            .map(|k| {
                let t = k as f64 / 200.0;
                let t2 = if k == 7 { t + skew } else { t };
                format!("{t:.6}\t{}\t{t2:.6}\t{}\n", 10.0, (k as f64 * 0.3).sin())
            })
            .collect()
    };
    let p = write("multi.lvm", format!("{header}{}", body(0.0)).as_bytes());
    let r = read_record(&p, &ReadOptions::default()).expect("multi X columns");
    let names: Vec<&str> = r.channels.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["Acceleration"]);
    assert_eq!(r.channels[0].unit, Unit::G);
    assert!((r.fs_hz - 200.0).abs() < 1e-6);
    assert_eq!(r.left_out[0].name, "Force");
    let e = err(
        "multi-skew.lvm",
        &format!("{header}{}", body(0.001)),
        &ReadOptions::default(),
    );
    assert!(
        e.contains("line 17") && e.contains("the X columns differ"),
        "{e}"
    );
}

/// An impact hammer's force channel (in N) beside the accelerometers, as a hammer test's LVM
/// file holds it: the accelerations are read, the force is left out and listed, and asking
/// for it by name says why it is not there.
#[test]
fn lvm_force_channel_is_left_out_and_named() {
    let header = "LabVIEW Measurement,\nSeparator,Comma\n***End_of_Header***,\n,\nChannels,3,,,\nY_Unit_Label,N,g,g,\n***End_of_Header***,,,,\nX_Value,Force_0,Acceleration_0,Acceleration_1,Comment\n";
    // The force column holds what no acceleration reader would take (a hammer's text
    // marker), to show that it is not parsed at all.
    let body: String = (0..500)
        .map(|k| {
            format!(
                "{:.6},{},{},{}\n",
                k as f64 / 1000.0,
                if k == 3 { "hit" } else { "120.5" },
                0.5,
                -0.25
            )
        })
        .collect();
    let p = write("force.lvm", format!("{header}{body}").as_bytes());
    let mut r = read_record(&p, &ReadOptions::default()).expect("accelerations beside a force");
    let names: Vec<&str> = r.channels.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["Acceleration_0", "Acceleration_1"]);
    assert_eq!(r.left_out.len(), 1);
    assert_eq!(
        (
            r.left_out[0].name.as_str(),
            r.left_out[0].unit.as_deref().unwrap_or("")
        ),
        ("Force_0", "N")
    );
    assert!((r.channels[1].samples[0] + 0.25 * 9.80665).abs() < 1e-12);
    let e = r
        .select(&["Force_0".to_string()])
        .expect_err("a left-out channel")
        .to_string();
    assert!(
        e.contains("force.lvm") && e.contains("Force_0") && e.contains("`N`"),
        "{e}"
    );
    // Every channel in another unit: nothing to read, and the error lists them.
    let e = err(
        "forces.lvm",
        &format!(
            "{}{body}",
            header.replace("Y_Unit_Label,N,g,g", "Y_Unit_Label,N,V,furlongs")
        ),
        &ReadOptions::default(),
    );
    assert!(
        e.contains("no channel in g or m/s2")
            && e.contains("Force_0 in N, Acceleration_0 in V, Acceleration_1 in furlongs"),
        "{e}"
    );
}

/// A column that counts (a pandas index, unnamed or not, a sample counter in Parquet) is no
/// acceleration: it is left out and listed with why; an unnamed column that does not count
/// is still an error, and a counter is never taken for the time.
#[test]
fn index_columns_are_left_out_and_named() {
    let n = 400;
    let wave = |k: usize| (k as f64 * 0.61).sin() + 0.3 * (k as f64 * 0.2).cos();
    let csv: String = (0..n)
        .map(|k| format!("{k},{},{}\n", k as f64 / 100.0, wave(k)))
        .collect();
    let plain: String = (0..n)
        .map(|k| format!("{},{}\n", k as f64 / 100.0, wave(k)))
        .collect();
    let want = read_record(
        &write("plain.csv", format!("time_s,a0\n{plain}").as_bytes()),
        &ReadOptions::default(),
    )
    .expect("plain");
    for (name, header) in [
        ("pandas.csv", ",time_s,a0"),
        ("named.csv", "index,time_s,a0"),
    ] {
        let p = write(name, format!("{header}\n{csv}").as_bytes());
        let r = read_record(&p, &ReadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(r.channels.len(), 1, "{name}");
        assert_eq!(r.channels[0].samples, want.channels[0].samples, "{name}");
        assert_eq!(r.fs_hz, want.fs_hz, "{name}");
        assert_eq!(r.left_out.len(), 1, "{name}");
        assert!(r.left_out[0].reason.contains("counts (0, 1, 2"), "{name}");
    }
    // A Parquet file with an integer sample counter in steps of 2.
    let p = write("counter.parquet", b"");
    let mut df = polars::prelude::DataFrame::new(
        n,
        vec![
            polars::prelude::Column::new(
                "sample".into(),
                (0..n as i64).map(|k| 2 * k).collect::<Vec<_>>(),
            ),
            polars::prelude::Column::new(
                "time_s".into(),
                (0..n).map(|k| k as f64 / 100.0).collect::<Vec<_>>(),
            ),
            polars::prelude::Column::new("a0".into(), (0..n).map(wave).collect::<Vec<_>>()),
        ],
    )
    .expect("frame");
    spanlab_data::table::write_table(&mut df, &p).expect("write");
    let r = read_record(&p, &ReadOptions::default()).expect("parquet");
    assert_eq!(r.channels.len(), 1);
    assert_eq!(r.left_out[0].name, "sample");
    assert!(
        r.left_out[0].reason.contains("(0, 2, 4, ...)"),
        "{:?}",
        r.left_out
    );
    // An unnamed column of samples is still an error; a counter is not the time.
    let e = err(
        "unnamed.csv",
        &format!(
            ",time_s\n{}",
            (0..n)
                .map(|k| format!("{},{}\n", wave(k), k as f64 / 100.0))
                .collect::<String>()
        ),
        &ReadOptions::default(),
    );
    assert!(e.contains("column 1 has no name"), "{e}");
    let e = err(
        "no-time.csv",
        &format!(
            "t_ms,a0\n{}",
            (0..n)
                .map(|k| format!("{},{}\n", 10 * k, wave(k)))
                .collect::<String>()
        ),
        &ReadOptions::default(),
    );
    assert!(
        e.contains("no time base") && e.contains("t_ms") && e.contains("(0, 10, 20, ...)"),
        "{e}"
    );
    // A pandas index of dates is named as the unnamed column it is; a file of an index and
    // a time has no channel, and says why.
    let e = err(
        "dates.csv",
        &format!(
            ",time_s,a0\n{}",
            (0..n)
                .map(|k| format!(
                    "2024-01-01 00:00:{:02},{},{}\n",
                    k % 60,
                    k as f64 / 100.0,
                    wave(k)
                ))
                .collect::<String>()
        ),
        &ReadOptions::default(),
    );
    assert!(
        e.contains("unnamed first column") && e.contains("index=False"),
        "{e}"
    );
    let e = err(
        "index-only.csv",
        &format!(
            "n,time_s\n{}",
            (0..n)
                .map(|k| format!("{k},{}\n", k as f64 / 100.0))
                .collect::<String>()
        ),
        &ReadOptions::default(),
    );
    assert!(e.contains("no channel") && e.contains("`n` counts"), "{e}");
}

#[test]
fn tab_separated_lvm_with_decimal_commas_reads_as_the_comma_one() {
    let rows = |sep: char, point: char| -> String {
        (0..500)
            .map(|k| {
                let f = |v: f64| format!("{v:.6}").replace('.', &point.to_string());
                format!(
                    "{}{sep}{}{sep}{}\n",
                    f(k as f64 / 1000.0),
                    f(0.5),
                    f(-0.25 * (k % 3) as f64)
                )
            })
            .collect()
    };
    let comma = write("c.lvm", format!("{LVM}{}", rows(',', '.')).as_bytes());
    let c = read_record(&comma, &ReadOptions::default()).expect("comma lvm");
    // LabVIEW's default: tabs between fields; here with a decimal comma too.
    let tab_header = LVM
        .replace(',', "\t")
        .replace("Separator\tComma", "Separator\tTab\nDecimal_Separator\t,");
    for (name, point, header) in [
        (
            "t.lvm",
            '.',
            tab_header.replace("Decimal_Separator\t,\n", ""),
        ),
        ("tc.lvm", ',', tab_header.clone()),
    ] {
        let p = write(name, format!("{header}{}", rows('\t', point)).as_bytes());
        let r = read_record(&p, &ReadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(r.channels.len(), 2, "{name}");
        assert_eq!(r.channels[1].samples, c.channels[1].samples, "{name}");
        assert_eq!(r.fs_hz, c.fs_hz, "{name}");
    }
    // Without a `Separator` line, the column names' separator is taken.
    for (name, header, sep) in [
        ("nosep-c.lvm", LVM.replace("Separator,Comma\n", ""), ','),
        (
            "nosep-t.lvm",
            tab_header.replace("Separator\tTab\nDecimal_Separator\t,\n", ""),
            '\t',
        ),
    ] {
        let p = write(name, format!("{header}{}", rows(sep, '.')).as_bytes());
        let r = read_record(&p, &ReadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(r.channels[1].samples, c.channels[1].samples, "{name}");
    }
    // The separator's word decides (a hand-edited `Separator<Tab>Comma` means commas), and a
    // first column named `Time` is the X column: both read as the LabVIEW file.
    for (name, header) in [
        (
            "word.lvm",
            LVM.replace("Separator,Comma", "Separator\tComma"),
        ),
        ("time.lvm", LVM.replace("X_Value,", "Time,")),
    ] {
        let p = write(name, format!("{header}{}", rows(',', '.')).as_bytes());
        let r = read_record(&p, &ReadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(r.channels.len(), 2, "{name}");
        assert_eq!(r.channels[1].samples, c.channels[1].samples, "{name}");
        assert_eq!(r.fs_hz, c.fs_hz, "{name}");
    }
    // A third `***End_of_Header***` starts a second segment: refused, with the fix.
    let two = format!(
        "{LVM}{}Channels,2,,\n***End_of_Header***,,,\nX_Value,Acceleration_0,Acceleration_1,Comment\n{}",
        rows(',', '.'),
        rows(',', '.')
    );
    let e = err("seg.lvm", &two, &ReadOptions::default());
    assert!(
        e.contains("2 data segments") && e.contains("one segment per file"),
        "{e}"
    );
    let e = err(
        "sep.lvm",
        &LVM.replace("Separator,Comma", "Separator,Semicolon"),
        &ReadOptions::default(),
    );
    assert!(
        e.contains("`Tab` or `Comma`") && e.contains("Separator"),
        "{e}"
    );
}

#[test]
fn a_spreadsheets_byte_order_mark_is_not_part_of_the_first_name() {
    // 3 s at 100 Hz, each field wrapped in `q`.
    let csv = |q: &str| -> String {
        let rows: String = (0..300)
            .map(|k| format!("{q}{}{q},{q}{}{q}\n", k as f64 / 100.0, (k % 5) as f64))
            .collect();
        format!("{q}time_s{q},{q}acc_L1_m_per_s2{q}\n{rows}")
    };
    let p = write("bom.csv", format!("\u{feff}{}", csv("")).as_bytes());
    let r = read_record(&p, &ReadOptions::default()).expect("BOM read");
    assert_eq!(r.channels.len(), 1);
    assert_eq!(r.channels[0].name, "L1");
    assert!((r.fs_hz - 100.0).abs() < 1e-9);
    // Spreadsheets also quote every field.
    let p = write("quoted.csv", csv("\"").as_bytes());
    let q = read_record(&p, &ReadOptions::default()).expect("quoted read");
    assert_eq!(q.channels[0].name, "L1");
    assert_eq!(q.channels[0].samples, r.channels[0].samples);
}

#[test]
fn quoted_fields_semicolons_and_decimal_commas_read_as_spreadsheets_write_them() {
    // 3 s at 100 Hz of a channel k mod 5 (exact in every notation below).
    let expect: Vec<f64> = (0..300).map(|k| (k % 5) as f64 * 0.25).collect();
    let body = |sep: &str, point: &str, q: &str| -> String {
        let rows: String = (0..300)
            .map(|k| {
                let t = format!("{}", k as f64 / 100.0).replace('.', point);
                let v = format!("{}", (k % 5) as f64 * 0.25).replace('.', point);
                format!("{q}{t}{q}{sep}{q}{v}{q}{sep}1\n")
            })
            .collect();
        format!("time_s{sep}\"acc_L1_m_per_s2\"{sep}\"gain, V/g\"\n{rows}")
    };
    // A quoted name holding the separator is one column (RFC 4180), not two.
    for (sep, point, q) in [
        (",", ".", ""),
        (",", ".", "\""),
        (";", ",", ""),
        (";", ".", "\""),
        ("\t", ",", ""),
    ] {
        let p = write("sheet.csv", body(sep, point, q).as_bytes());
        let r = read_record(&p, &ReadOptions::default())
            .unwrap_or_else(|e| panic!("separator {sep:?}, point {point:?}: {e}"));
        let names: Vec<&str> = r.channels.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["L1", "gain, V/g"], "separator {sep:?}");
        assert_eq!(r.channels[0].samples, expect, "separator {sep:?}");
        assert!((r.fs_hz - 100.0).abs() < 1e-9);
    }
    // A decimal comma between comma-separated fields cannot be read: the error says why.
    let e = err(
        "comma.csv",
        "time_s,a\n0,0,\"0,5\"\n",
        &ReadOptions::default(),
    );
    assert!(e.contains("line 2") && e.contains("3 fields"), "{e}");
    let e = err(
        "comma2.csv",
        "time_s,a\n0,\"0,5\"\n0.01,\"0,25\"\n",
        &ReadOptions::default(),
    );
    assert!(e.contains("`0,5`") && e.contains("decimal comma"), "{e}");
}

#[test]
fn errors_name_the_line_whatever_the_line_ends_and_blank_lines() {
    // The bad sample is on file line 6 in each: after a header, two rows, a blank line (or a
    // line of blanks) and a row.
    for (name, body) in [
        ("lf.csv", "time_s,a\n0,1\n0.01,2\n\n0.02,3\nx,4\n"),
        (
            "crlf.csv",
            "time_s,a\r\n0,1\r\n0.01,2\r\n\r\n0.02,3\r\nx,4\r\n",
        ),
        ("cr.csv", "time_s,a\r0,1\r0.01,2\r  \r0.02,3\rx,4\r"),
        ("blanks.csv", "time_s,a\n0,1\n0.01,2\n   \n0.02,3\nx,4\n"),
    ] {
        let e = err(name, body, &ReadOptions::default());
        assert!(e.contains("line 6") && e.contains("`x`"), "{name}: {e}");
    }
    // The time column's checks name the row's own line past a blank one (here the repeat).
    let e = err(
        "repeat.csv",
        "time_s,a\r\n0,1\r\n\r\n0.01,2\r\n0.01,3\r\n0.03,4\r\n",
        &ReadOptions::default(),
    );
    assert!(e.contains("line 5") && e.contains("repeats"), "{e}");
    // A row of empty fields is a row, refused, not skipped.
    let e = err(
        "empty-fields.csv",
        "time_s,a\n0,1\n,\n0.02,3\n",
        &ReadOptions::default(),
    );
    assert!(e.contains("line 3"), "{e}");
}

#[test]
fn headerless_and_spaced_spreadsheet_files_read() {
    // A blank before a quoted field (`, "0.5"`) still unquotes it.
    let rows: String = (0..200)
        .map(|k| format!("\"{}\", \"{}\"\n", k as f64 / 100.0, (k % 4) as f64 * 0.5))
        .collect();
    let p = write(
        "spaced.csv",
        format!("time_s, \"acc_L1_m_per_s2\"\n{rows}").as_bytes(),
    );
    let r = read_record(&p, &ReadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(r.channels[0].name, "L1");
    assert_eq!(r.channels[0].samples[3], 1.5);
    // No header, `;` between fields and decimal commas: the separator is still `;`.
    let rows: String = (0..200)
        .map(|k| format!("{};{}\n", k as f64 / 100.0, (k % 4) as f64 * 0.5).replace('.', ","))
        .collect();
    let p = write("nohead-semi.csv", rows.as_bytes());
    let opts = ReadOptions {
        columns: Some(vec!["time_s".into(), "a0".into()]),
        ..ReadOptions::default()
    };
    let r = read_record(&p, &opts).unwrap_or_else(|e| panic!("{e}"));
    assert!((r.fs_hz - 100.0).abs() < 1e-9);
    assert_eq!(r.channels[0].samples[3], 1.5);
    // One decimal mark per file: a point among decimal commas is named.
    let e = err(
        "mixed.csv",
        "time_s;a\n0;0,5\n0,01;0.25\n0,02;1\n",
        &ReadOptions::default(),
    );
    assert!(
        e.contains("line 3") && e.contains("one decimal mark"),
        "{e}"
    );
}

/// Random bytes and mutated valid files (truncated, wrong separators, huge numbers, duplicate
/// headers): each read returns a record or an error, and never panics.
#[test]
fn hostile_input_never_panics() {
    let valid = format!(
        "time_s,a,b\n{}",
        (0..64)
            .map(|k| format!("{},{},{}\n", k as f64 * 0.01, k, -(k as i64)))
            .collect::<String>()
    );
    let lvm = format!(
        "{LVM}{}",
        (0..64)
            .map(|k| format!("{:.6},{},{}\n", k as f64 / 1000.0, k, k))
            .collect::<String>()
    );
    let mut state = 0x2545F4914F6CDD1Du64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let opts = [
        ReadOptions::default(),
        ReadOptions {
            fs_hz: Some(100.0),
            ..ReadOptions::default()
        },
        ReadOptions {
            columns: Some(vec!["time_s".into(), "a".into(), "b".into()]),
            resample: true,
            ..ReadOptions::default()
        },
    ];
    for case in 0..3000 {
        let base = if case % 2 == 0 {
            valid.as_bytes()
        } else {
            lvm.as_bytes()
        };
        let mut bytes: Vec<u8> = match case % 5 {
            0 => (0..(next() % 400)).map(|_| next() as u8).collect(),
            1 => base[..(next() as usize % base.len())].to_vec(),
            2 => base
                .iter()
                .map(|b| {
                    if *b == b',' && next() % 5 == 0 {
                        b';'
                    } else {
                        *b
                    }
                })
                .collect(),
            3 => {
                let mut v = base.to_vec();
                for _ in 0..(next() % 8) {
                    let i = next() as usize % v.len();
                    v[i] = b"9e999-.,\n"[next() as usize % 9];
                }
                v
            }
            _ => {
                let s = String::from_utf8_lossy(base).replace("time_s,a,b", "a,a,time_s");
                s.into_bytes()
            }
        };
        if next() % 7 == 0 {
            bytes.extend_from_slice(b"1e308,1e308,1e308\n");
        }
        let p = write("fuzz.dat", &bytes);
        for o in &opts {
            let _ = read_record(&p, o);
        }
    }
}

mod property {
    use proptest::prelude::*;
    use spanlab_data::{ReadOptions, read_record};

    fn valid_csv() -> String {
        format!(
            "time_s,a,b\n{}",
            (0..40)
                .map(|k| format!("{},{},{}\n", k as f64 * 0.01, k, -(k as i64)))
                .collect::<String>()
        )
    }

    fn read_all(name: &str, bytes: &[u8]) {
        let p = super::write(name, bytes);
        for o in [
            ReadOptions::default(),
            ReadOptions {
                fs_hz: Some(128.0),
                ..ReadOptions::default()
            },
            ReadOptions {
                columns: Some(vec!["time_s".into(), "a".into()]),
                resample: true,
                ..ReadOptions::default()
            },
        ] {
            let _ = read_record(&p, &o);
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        /// Random bytes, as CSV/LVM text and as Parquet: a record or an error, never a panic.
        #[test]
        fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
            read_all("prop.csv", &bytes);
            read_all("prop.parquet", &bytes);
        }

        /// A valid file cut short, with bytes replaced and lines duplicated.
        #[test]
        fn mutated_files_never_panic(cut in 0usize..600, edits in proptest::collection::vec((0usize..600, any::<u8>()), 0..6), dup in any::<bool>()) {
            let mut v = valid_csv().into_bytes();
            for (i, b) in edits {
                let n = v.len();
                v[i % n] = b;
            }
            if dup {
                let head: Vec<u8> = v.iter().take_while(|b| **b != b'\n').copied().collect();
                v.splice(0..0, head.into_iter().chain([b'\n']));
            }
            v.truncate(cut.min(v.len()));
            read_all("mut.csv", &v);
            let mut lvm = format!("LabVIEW Measurement,\nSeparator,Comma\n***End_of_Header***,\n***End_of_Header***,\nX_Value,A,Comment\n{}", String::from_utf8_lossy(&v)).into_bytes();
            lvm.truncate(cut.max(40).min(lvm.len()));
            read_all("mut.lvm", &lvm);
        }
    }
}

mod parquet_mutations {
    use polars::prelude::{Column, DataFrame};
    use proptest::prelude::*;
    use spanlab_data::table::write_table;
    use spanlab_data::{ReadOptions, read_record};

    /// A valid record file, `time_s,a` over five samples: the bytes the regression
    /// corruptions below were found on.
    fn valid_parquet() -> Vec<u8> {
        let p = super::write("valid-src.parquet", b"");
        let mut df = DataFrame::new(
            5,
            vec![
                Column::new("time_s".into(), vec![0.0, 0.01, 0.02, 0.03, 0.04]),
                Column::new("a".into(), vec![1.0, 2.0, 3.0, 4.0, 5.0]),
            ],
        )
        .expect("frame");
        write_table(&mut df, &p).expect("write");
        assert!(read_record(&p, &ReadOptions::default()).is_ok());
        std::fs::read(&p).expect("bytes")
    }

    /// Corruptions that made polars-parquet 0.55 abort the process (a 2⁶¹-byte allocation
    /// from a negative page value count) before the pre-flight check: now errors.
    #[test]
    fn corrupted_page_headers_are_errors_not_aborts() {
        let cases: [(usize, &[(usize, u8)]); 3] = [
            (2183, &[(243, 102), (150, 35)]),
            (3573, &[(12, 37), (71, 140), (409, 51)]),
            (3910, &[(150, 113), (311, 26)]),
        ];
        for (cut, edits) in cases {
            let mut v = valid_parquet();
            for &(i, b) in edits {
                let n = v.len();
                v[i % n] = b;
            }
            v.truncate(cut.min(v.len()));
            let p = super::write("abort.parquet", &v);
            let e = read_record(&p, &ReadOptions::default()).expect_err("corrupt");
            assert!(e.to_string().contains("abort.parquet"), "{e}");
        }
        let p = super::write("fine.parquet", &valid_parquet());
        read_record(&p, &ReadOptions::default()).expect("a valid file still reads");
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(500))]

        /// A valid Parquet record truncated or with bytes replaced: an error, never a panic.
        #[test]
        fn mutated_parquet_never_panics(cut in 0usize..4096, edits in proptest::collection::vec((0usize..4096, any::<u8>()), 0..4)) {
            let mut v = valid_parquet();
            for (i, b) in edits {
                let n = v.len();
                v[i % n] = b;
            }
            v.truncate(cut.min(v.len()).max(1));
            let p = super::write("mut.parquet", &v);
            let _ = read_record(&p, &ReadOptions::default());
        }
    }
}
