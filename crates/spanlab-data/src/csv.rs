//! CSV records: a header row (or column names given), one numeric column per channel;
//! fields separated by commas (or semicolons or tabs), quoted as RFC 4180 has it.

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

/// The field separator, from the first non-blank line outside its quotes: a comma where it
/// has one, else a semicolon or a tab (spreadsheets with a decimal comma write `;`; some
/// loggers tabs), else a comma (a single column).
fn separator(text: &str) -> u8 {
    let first = text.lines().find(|l| !l.trim().is_empty()).unwrap_or("");
    let mut quoted = false;
    let outside: Vec<u8> = first
        .bytes()
        .filter(|&b| {
            quoted ^= b == b'"';
            !quoted && b != b'"'
        })
        .collect();
    [b',', b';', b'\t']
        .into_iter()
        .find(|c| outside.contains(c))
        .unwrap_or(b',')
}

/// A field's number: with a decimal point, or, where the separator is not a comma, with a
/// decimal comma (`0,25`, as spreadsheets in many locales write it). None if it is neither.
fn number(field: &str, separator: u8) -> Option<f64> {
    field.parse().ok().or_else(|| {
        (separator != b',' && field.contains(','))
            .then(|| field.replacen(',', ".", 1).parse().ok())
            .flatten()
    })
}

/// Parses CSV text (RFC 4180 quoting: `"a,b"` is one field; blanks around fields and blank
/// lines ignored; a UTF-8 byte-order mark ignored) into a record. Errors name `path`, the
/// line and the column.
pub(crate) fn parse_csv(path: &Path, text: &str, opts: &ReadOptions) -> Result<Record, DataError> {
    // A UTF-8 byte-order mark (spreadsheets' "CSV UTF-8") is not part of the first name.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let sep = separator(text);
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .delimiter(sep)
        .from_reader(text.as_bytes());
    let line_of = |r: &csv::StringRecord| r.position().map_or(0, |p| p.line() as usize);
    let mut rows = reader
        .records()
        .map(|r| {
            r.map_err(|e| {
                let line = e.position().map(|p| p.line() as usize);
                DataError::at(
                    path,
                    line,
                    None,
                    format!("not readable as CSV ({e}): fix the row"),
                )
            })
        })
        .filter(|r| !matches!(r, Ok(rec) if rec.iter().all(str::is_empty)))
        .peekable();
    let first = match rows.peek() {
        None => {
            return Err(DataError::at(
                path,
                None,
                None,
                "the file is empty: give a CSV with a header row",
            ));
        }
        Some(Err(_)) => return Err(rows.next().and_then(Result::err).expect("peeked error")),
        Some(Ok(first)) => first.clone(),
    };
    let looks_numeric = first.iter().all(|f| number(f, sep).is_some());
    let names: Vec<String> = match (&opts.columns, looks_numeric) {
        (Some(cols), _) => {
            if !looks_numeric {
                rows.next(); // a header row is there too: the given names win
            }
            cols.clone()
        }
        (None, false) => {
            rows.next();
            first.iter().map(str::to_string).collect()
        }
        (None, true) => {
            return Err(DataError::at(
                path,
                Some(line_of(&first)),
                None,
                "the first row holds numbers, not column names: add a header row (e.g. time_s,acc_L1_m_per_s2) \
                 or name the columns with --columns time_s,a0",
            ));
        }
    };
    let header_line = line_of(&first);
    for (i, c) in names.iter().enumerate() {
        if c.is_empty() {
            return Err(DataError::at(
                path,
                Some(header_line),
                None,
                format!("column {} has no name: name every column", i + 1),
            ));
        }
        if names[..i].contains(c) {
            return Err(DataError::at(
                path,
                Some(header_line),
                Some(c),
                "this column name appears twice: give each column its own name",
            ));
        }
    }
    let mut data: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    let mut first_line = None;
    for row in rows {
        let row = row?;
        let lineno = line_of(&row);
        first_line.get_or_insert(lineno);
        if row.len() != names.len() {
            return Err(DataError::at(
                path,
                Some(lineno),
                None,
                format!(
                    "{} fields where there are {} columns: fix the row (is the separator `{}`?)",
                    row.len(),
                    names.len(),
                    char::from(sep).escape_default()
                ),
            ));
        }
        for (j, f) in row.iter().enumerate() {
            let v = number(f, sep).ok_or_else(|| {
                DataError::at(
                    path,
                    Some(lineno),
                    Some(&names[j]),
                    if sep == b',' && f.contains(',') {
                        format!(
                            "`{f}` is not a number: a decimal comma needs `;` or tabs between \
                             fields; re-export with decimal points or another separator"
                        )
                    } else {
                        format!("`{f}` is not a number: fix or remove the row")
                    },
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
        first_line.unwrap_or(header_line + 1),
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
