//! CSV records: a header row (or column names given), one numeric column per channel.

use std::path::Path;

use crate::error::DataError;
use spanlab_model::Unit;

use crate::record::{ReadOptions, Record, finish};

/// Reads a CSV record: with a header row, or with `opts.columns` for a file without one.
pub fn read_csv(path: &Path, opts: &ReadOptions) -> Result<Record, DataError> {
    let text = std::fs::read_to_string(path).map_err(|source| DataError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_csv(path, &text, opts)
}

/// A field without its surrounding blanks and double quotes (`"0.5"`, as spreadsheets
/// quote every field). A quoted comma is not read: it splits the field.
fn unquote(field: &str) -> &str {
    let t = field.trim();
    t.strip_prefix('"')
        .and_then(|u| u.strip_suffix('"'))
        .map_or(t, str::trim)
}

pub(crate) fn parse_csv(path: &Path, text: &str, opts: &ReadOptions) -> Result<Record, DataError> {
    // A UTF-8 byte-order mark (spreadsheets' "CSV UTF-8") is not part of the first name.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .peekable();
    let Some(&(_, first)) = lines.peek() else {
        return Err(DataError::at(
            path,
            None,
            None,
            "the file is empty: give a CSV with a header row",
        ));
    };
    let looks_numeric = first.split(',').all(|f| f.trim().parse::<f64>().is_ok());
    let names: Vec<String> = match (&opts.columns, looks_numeric) {
        (Some(cols), _) => {
            if !looks_numeric {
                lines.next(); // a header row is there too: the given names win
            }
            cols.clone()
        }
        (None, false) => {
            let (_, header) = lines.next().unwrap_or((0, ""));
            header.split(',').map(|c| unquote(c).to_string()).collect()
        }
        (None, true) => {
            return Err(DataError::at(
                path,
                Some(1),
                None,
                "the first row holds numbers, not column names: add a header row (e.g. time_s,acc_L1_m_per_s2) \
                 or name the columns with --columns time_s,a0",
            ));
        }
    };
    for (i, c) in names.iter().enumerate() {
        if c.is_empty() {
            return Err(DataError::at(
                path,
                Some(1),
                None,
                format!("column {} has no name: name every column", i + 1),
            ));
        }
        if names[..i].contains(c) {
            return Err(DataError::at(
                path,
                Some(1),
                Some(c),
                "this column name appears twice: give each column its own name",
            ));
        }
    }
    let mut data: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    let mut first_line = None;
    for (idx, line) in lines {
        let lineno = idx + 1;
        first_line.get_or_insert(lineno);
        let fields: Vec<&str> = line.split(',').collect();
        if fields.len() != names.len() {
            return Err(DataError::at(
                path,
                Some(lineno),
                None,
                format!(
                    "{} fields where there are {} columns: fix the row (is the separator a comma?)",
                    fields.len(),
                    names.len()
                ),
            ));
        }
        for (j, f) in fields.iter().enumerate() {
            let v: f64 = unquote(f).parse().map_err(|_| {
                DataError::at(
                    path,
                    Some(lineno),
                    Some(&names[j]),
                    format!("`{}` is not a number: fix or remove the row", f.trim()),
                )
            })?;
            if !v.is_finite() {
                return Err(DataError::at(
                    path,
                    Some(lineno),
                    Some(&names[j]),
                    format!("{v} is not a finite number: remove or interpolate the sample"),
                ));
            }
            data[j].push(v);
        }
    }
    let time_col = names.iter().position(|c| c == "time_s");
    finish(
        path,
        names,
        data,
        time_col,
        first_line.unwrap_or(2),
        opts.unit.unwrap_or(Unit::MPerS2),
        opts,
    )
}

/// Writes `time_s` and the `channels` (equally long) as a CSV with a header row
/// (`time_s,acc_<name>_m_per_s2,...`), through a temporary renamed into place.
pub fn write_channels_csv(
    path: &Path,
    time_s: &[f64],
    channels: &[spanlab_model::Channel],
) -> Result<(), DataError> {
    spanlab_io::write_atomic(path, |w| -> std::io::Result<()> {
        write!(w, "time_s")?;
        for c in channels {
            write!(w, ",{}", c.column_name())?;
        }
        writeln!(w)?;
        for (k, t) in time_s.iter().enumerate() {
            write!(w, "{t}")?;
            for c in channels {
                write!(w, ",{}", c.samples[k])?;
            }
            writeln!(w)?;
        }
        Ok(())
    })?;
    Ok(())
}

/// Writes a record as CSV ([`write_channels_csv`]), its time column k / f_s.
pub fn write_record_csv(record: &Record, path: &Path) -> Result<(), DataError> {
    let t: Vec<f64> = (0..record.samples())
        .map(|k| k as f64 / record.fs_hz)
        .collect();
    write_channels_csv(path, &t, &record.channels)
}
