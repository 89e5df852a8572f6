//! LabVIEW Measurement (LVM) text files, as the USC footbridge records are written: a file
//! header and a channel header, each closed by a line starting `***End_of_Header***`, then a
//! row of column names (`X_Value`, the channels, `Comment`) and the rows. Fields are
//! separated as the header's `Separator` says (`Tab`, LabVIEW's default, or `Comma`), numbers
//! written with the `Decimal_Separator` (`.` or `,`). Each channel's unit is its entry in
//! the `Y_Unit_Label` row, the one under its column (g or m/s²; no row, or a row of blanks:
//! `--unit`); a channel in another unit (an impact hammer's force in N, a voltage) is left out
//! of the record and listed in its `left_out`. The first `X_Value` column is the time (further
//! ones, LabVIEW's `X_Columns Multi`, must repeat it), and the rate comes from its whole time
//! span, since both `Delta_X` and the printed time column are rounded. One data segment is
//! read: a file of several is refused, with the fix. (Without a `Separator` line, the column
//! names' separator is taken.) A first column named `Time` or `time_s` (in any case) is
//! taken as the X column too.

use std::path::Path;

use crate::error::DataError;
use spanlab_model::Unit;

use crate::record::{LeftOut, ReadOptions, Record, finish};

/// Reads an LVM text record.
pub fn read_lvm(path: &Path, opts: &ReadOptions) -> Result<Record, DataError> {
    let text = std::fs::read_to_string(path).map_err(|source| DataError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_lvm(path, &text, opts)
}

pub(crate) fn parse_lvm(path: &Path, text: &str, opts: &ReadOptions) -> Result<Record, DataError> {
    let lines: Vec<&str> = text.lines().collect();
    let ends: Vec<usize> = lines
        .iter()
        .enumerate()
        .filter(|(_, l)| l.starts_with("***End_of_Header***"))
        .map(|(i, _)| i)
        .collect();
    let Some(&end) = ends.get(1) else {
        return Err(DataError::at(
            path,
            None,
            None,
            "an LVM file needs two header blocks, each ending with `***End_of_Header***`: the file is truncated or not LVM",
        ));
    };
    // `Separator<sep>Tab` or `Separator<sep>Comma` in the file header; where the line is
    // missing (a hand-trimmed header), as the column names are separated.
    let sep = match lines[..ends[0]].iter().find(|l| l.starts_with("Separator")) {
        None => match lines.get(end + 1) {
            Some(names) if !names.contains('\t') => ',',
            _ => '\t',
        },
        // (The word decides: a hand-edited `Separator<Tab>Comma` means commas.)
        Some(l) => match l["Separator".len()..]
            .trim_end_matches([',', '\t'])
            .trim_start_matches([',', '\t', ' '])
        {
            "Tab" => '\t',
            "Comma" => ',',
            other => {
                return Err(DataError::at(
                    path,
                    Some(lines.iter().position(|x| x == l).unwrap_or(0) + 1),
                    Some("Separator"),
                    format!(
                        "`Separator{}` is not an LVM separator: LabVIEW writes `Tab` or `Comma`",
                        other.escape_default()
                    ),
                ));
            }
        },
    };
    if ends.len() > 2 {
        return Err(DataError::at(
            path,
            Some(ends[2] + 1),
            None,
            format!(
                "{} data segments (each after its own `***End_of_Header***`): spanlab reads one \
                 record per file; save one segment per file (LabVIEW's Write To Measurement \
                 File: one file per acquisition, or Segment Headers: One header only)",
                ends.len() - 1
            ),
        ));
    }
    // `Decimal_Separator<sep>.` or `Decimal_Separator<sep>,`.
    let decimal_comma = lines[..ends[0]]
        .iter()
        .filter_map(|l| l.strip_prefix("Decimal_Separator"))
        .any(|v| v.chars().nth(1) == Some(','));
    if decimal_comma && sep == ',' {
        return Err(DataError::at(
            path,
            None,
            Some("Decimal_Separator"),
            "a decimal comma between comma-separated fields cannot be read: re-export with \
             `Separator` Tab or a decimal point",
        ));
    }
    let unit_line = lines[ends[0]..end]
        .iter()
        .position(|l| l.starts_with("Y_Unit_Label"))
        .map(|i| ends[0] + i);
    let header_line = end + 1;
    let header = lines.get(header_line).ok_or_else(|| {
        DataError::at(
            path,
            Some(header_line + 1),
            None,
            "no column names after the header: the file is truncated",
        )
    })?;
    let cols: Vec<&str> = header.split(sep).map(str::trim).collect();
    let labels: Option<Vec<&str>> = unit_line.map(|i| lines[i].split(sep).map(str::trim).collect());
    let Columns {
        keep,
        names,
        units,
        left_out,
        extra_x,
    } = columns(path, unit_line, &cols, labels.as_deref(), opts)?;
    let mut data: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    let time_slot = names.iter().position(|c| c == "time_s");
    let mut rows = Vec::new();
    for (idx, line) in lines.iter().enumerate().skip(header_line + 1) {
        if line.trim().is_empty() {
            continue;
        }
        rows.push(idx + 1);
        let fields: Vec<&str> = line.split(sep).collect();
        for (slot, &i) in keep.iter().enumerate() {
            let raw = fields.get(i).map(|f| f.trim()).unwrap_or("");
            let v: f64 = number(raw, decimal_comma).ok_or_else(|| {
                DataError::at(
                    path,
                    Some(idx + 1),
                    Some(&names[slot]),
                    format!("`{raw}` is not a number: fix or remove the row"),
                )
            })?;
            if !v.is_finite() {
                return Err(DataError::at(
                    path,
                    Some(idx + 1),
                    Some(&names[slot]),
                    format!("{v} is not a finite number: remove or interpolate the sample"),
                ));
            }
            data[slot].push(v);
        }
        if let Some(t) = time_slot.and_then(|slot| data[slot].last()) {
            for &i in &extra_x {
                let raw = fields.get(i).map(|f| f.trim()).unwrap_or("");
                let x = number(raw, decimal_comma);
                if !x.is_some_and(|x| (x - t).abs() <= 1e-9 * t.abs().max(1.0)) {
                    return Err(DataError::at(
                        path,
                        Some(idx + 1),
                        Some("X_Value"),
                        format!(
                            "the X columns differ (`{raw}` in column {} against {t} in the \
                             first): the channels were not sampled together; save each rate \
                             to its own file",
                            i + 1
                        ),
                    ));
                }
            }
        }
    }
    let mut record = finish(path, names, data, time_slot, &rows, units, opts)?;
    record.left_out.splice(0..0, left_out);
    Ok(record)
}

/// A field as a number, written with the file's decimal mark (`decimal_comma`: `0,25`).
fn number(raw: &str, decimal_comma: bool) -> Option<f64> {
    if decimal_comma {
        raw.replacen(',', ".", 1).parse().ok()
    } else {
        raw.parse().ok()
    }
}

/// Whether column `index` named `name` holds the X values (the time): LabVIEW's `X_Value`,
/// or a first column named `Time` or `time_s` (as some exports and hand edits name it).
fn is_time_column(name: &str, index: usize) -> bool {
    name == "X_Value"
        || (index == 0
            && (name.eq_ignore_ascii_case("time") || name.eq_ignore_ascii_case("time_s")))
}

/// The columns read: their indices in the row (`keep`), names (`time_s` for the X column),
/// units, the channels left out for their unit, and further `X_Value` columns (LabVIEW's
/// `X_Columns Multi`: one per channel), which must repeat the first.
struct Columns {
    keep: Vec<usize>,
    names: Vec<String>,
    units: Vec<Unit>,
    left_out: Vec<LeftOut>,
    extra_x: Vec<usize>,
}

/// Pairs the column names with the `Y_Unit_Label` row (`labels`, its tag first). The channel
/// header's values sit under their data columns: with an `X_Value` column first, field i of
/// the row is column i's (the tag over the X column); without one (`X_Columns No`), field i + 1.
/// A channel in g or m/s² is read in its unit; one in another unit (a hammer's force in N, a
/// voltage) is left out; a row of blanks, or none, gives every channel `opts.unit` (else m/s²).
/// Errors: a channel without a label beside labelled ones, an acceleration unit spanlab does not
/// read (`mg`, `in/s^2`), a label under no channel, two columns of one name, no channel left.
fn columns(
    path: &Path,
    unit_line: Option<usize>,
    cols: &[&str],
    labels: Option<&[&str]>,
    opts: &ReadOptions,
) -> Result<Columns, DataError> {
    let default = opts.unit.unwrap_or(Unit::MPerS2);
    let labels = labels.filter(|v| v.iter().skip(1).any(|f| !f.is_empty()));
    let offset = usize::from(!cols.first().is_some_and(|c| is_time_column(c, 0)));
    let at = |msg: String| DataError::at(path, unit_line.map(|i| i + 1), Some("Y_Unit_Label"), msg);
    let mut out = Columns {
        keep: Vec::new(),
        names: Vec::new(),
        units: Vec::new(),
        left_out: Vec::new(),
        extra_x: Vec::new(),
    };
    // Label fields that pair with a channel column.
    let mut paired = vec![false; labels.map_or(0, <[&str]>::len)];
    for (i, &name) in cols.iter().enumerate() {
        // A trailing `Comment` column is not a channel.
        if name.is_empty() || name == "Comment" {
            continue;
        }
        if is_time_column(name, i) {
            if out.names.iter().any(|n| n == "time_s") {
                out.extra_x.push(i);
            } else {
                out.keep.push(i);
                out.names.push("time_s".into());
                out.units.push(default);
            }
            continue;
        }
        if out.names.iter().any(|n| n == name) || out.left_out.iter().any(|l| l.name == name) {
            return Err(DataError::at(
                path,
                None,
                Some(name),
                "two columns name this channel: give each column its own name",
            ));
        }
        let unit = match labels {
            None => default,
            Some(v) => {
                let label = v.get(i + offset).copied().unwrap_or("");
                if let Some(p) = paired.get_mut(i + offset) {
                    *p = true;
                }
                if label.is_empty() {
                    return Err(at(format!(
                        "no unit label for channel `{name}` (column {}) while other channels \
                         have one: fill its entry, under its column, with g or m/s2",
                        i + 1
                    )));
                }
                match Unit::parse(label) {
                    Some(u) => u,
                    None if looks_like_acceleration(label) => {
                        return Err(at(format!(
                            "channel `{name}` is in `{label}`, an acceleration unit spanlab does \
                             not read: re-export it in g or m/s2"
                        )));
                    }
                    None => {
                        out.left_out.push(LeftOut {
                            name: name.to_string(),
                            unit: Some(label.to_string()),
                            reason: format!("the file gives it in `{label}`, not in g or m/s2"),
                        });
                        continue;
                    }
                }
            }
        };
        out.keep.push(i);
        out.names.push(name.to_string());
        out.units.push(unit);
    }
    if let Some(v) = labels
        && let Some(k) = (1..v.len()).find(|&k| !paired[k] && !v[k].is_empty())
    {
        return Err(at(format!(
            "the unit label `{}` (field {}) stands under no channel's column: one label per \
             channel, under its column",
            v[k],
            k + 1
        )));
    }
    if out.names.iter().all(|n| n == "time_s") && !out.left_out.is_empty() {
        let listed: Vec<String> = out
            .left_out
            .iter()
            .map(|l| format!("{} in {}", l.name, l.unit.as_deref().unwrap_or("?")))
            .collect();
        return Err(at(format!(
            "no channel in g or m/s2 ({}): spanlab reads accelerations in g or m/s2; fix the \
             unit labels if these are accelerations",
            listed.join(", ")
        )));
    }
    Ok(out)
}

/// Whether a unit label spanlab does not read names an acceleration all the same (milli-g,
/// inches or feet per second squared, ...): such a channel is refused, not left out.
fn looks_like_acceleration(label: &str) -> bool {
    let l = label.to_lowercase().replace(' ', "");
    [
        "/s2", "/s^2", "/s²", "/s/s", "/sec2", "/sec^2", "/sec²", "s-2", "s^-2", "s⁻²",
    ]
    .iter()
    .any(|p| l.ends_with(p))
        || ["mg", "gn", "g's", "gs", "ug", "µg", "μg", "milli-g"].contains(&l.as_str())
}
