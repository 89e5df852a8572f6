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

/// Where a line ends: `\n`, `\r\n`, or a lone `\r`.
fn line_ends(text: &str) -> Vec<usize> {
    let b = text.as_bytes();
    (0..b.len())
        .filter(|&i| b[i] == b'\n' || (b[i] == b'\r' && b.get(i + 1) != Some(&b'\n')))
        .collect()
}

/// The 1-based line of the record that the reader reports at byte offset `byte`: past the
/// line ends and blanks it may still count as the record's start (after a `\r`, or blank
/// lines, the reader's own line count lags).
fn line_at(text: &str, ends: &[usize], byte: usize) -> usize {
    let b = text.as_bytes();
    let mut at = byte.min(b.len());
    while at < b.len() && b[at].is_ascii_whitespace() {
        at += 1;
    }
    1 + ends.partition_point(|&e| e < at)
}

/// The field separator: of `;`, tab and `,` (in that order), the first that splits each of
/// the first ten non-blank lines into one and the same number (at least two) of fields,
/// quotes respected; else `,` (a single column, or a file whose rows disagree, which the
/// field count check then names). Spreadsheets with a decimal comma write `;`, some loggers
/// tabs; a decimal comma in a `;` or tab file does not make it a comma file.
fn separator(text: &str) -> u8 {
    let head = text
        .split(['\n', '\r'])
        .filter(|l| !l.trim().is_empty())
        .take(10)
        .collect::<Vec<_>>()
        .join("\n");
    let splits_evenly = |sep: u8| {
        let counts: Vec<usize> = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .delimiter(sep)
            .from_reader(head.as_bytes())
            .records()
            .map(|r| r.map_or(0, |r| r.len()))
            .collect();
        counts.first().is_some_and(|&n| n > 1) && counts.windows(2).all(|w| w[0] == w[1])
    };
    [b';', b'\t', b',']
        .into_iter()
        .find(|&sep| splits_evenly(sep))
        .unwrap_or(b',')
}

/// A field without the blanks and one pair of double quotes around it (`, "0.5"`: the CSV
/// reader opens a quote only at a field's first byte).
fn unquote(field: &str) -> &str {
    let t = field.trim();
    t.strip_prefix('"')
        .and_then(|u| u.strip_suffix('"'))
        .map_or(t, str::trim)
}

/// At most 40 characters of a field, for a message (an unbalanced quote can make one field
/// of the rest of the file).
fn shown(field: &str) -> String {
    let mut s: String = field.chars().take(40).collect();
    if s.len() < field.len() {
        s.push('…');
    }
    s
}

/// A field as a number with the file's decimal mark (`decimal_comma`: `0,25`).
fn number(field: &str, decimal_comma: bool) -> Option<f64> {
    if decimal_comma {
        if field.contains('.') {
            return None;
        }
        field.replacen(',', ".", 1).parse().ok()
    } else {
        field.parse().ok()
    }
}

/// Parses CSV text (RFC 4180 quoting: `"a,b"` is one field; blanks around fields and blank
/// lines ignored; a UTF-8 byte-order mark ignored) into a record. A file separated by `;` or
/// tabs may write its numbers with a decimal comma: its first row with a decimal mark
/// decides which, for the whole file. Errors name `path`, the line and the column.
pub(crate) fn parse_csv(path: &Path, text: &str, opts: &ReadOptions) -> Result<Record, DataError> {
    // A UTF-8 byte-order mark (spreadsheets' "CSV UTF-8") is not part of the first name.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let sep = separator(text);
    let ends = line_ends(text);
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .delimiter(sep)
        .from_reader(text.as_bytes());
    // The rows one by one, each with its line; a line of blanks only is skipped, as an
    // empty one is (a row of empty fields is not).
    let mut rows = reader
        .records()
        .map(|r| {
            let at = |byte: u64| line_at(text, &ends, byte as usize);
            match r {
                Ok(r) => Ok((r.position().map_or(0, |p| at(p.byte())), r)),
                Err(e) => Err(DataError::at(
                    path,
                    e.position().map(|p| at(p.byte())),
                    None,
                    format!("not readable as CSV ({e}): fix the row"),
                )),
            }
        })
        .filter(|r| !matches!(r, Ok((_, rec)) if rec.len() == 1 && rec[0].trim().is_empty()))
        .peekable();
    let (header_line, first) = match rows.peek() {
        None => {
            return Err(DataError::at(
                path,
                None,
                None,
                "the file is empty: give a CSV with a header row",
            ));
        }
        Some(Err(_)) => return Err(rows.next().and_then(Result::err).expect("peeked error")),
        Some(Ok((line, r))) => (
            *line,
            r.iter().map(|f| unquote(f).to_string()).collect::<Vec<_>>(),
        ),
    };
    let looks_numeric = first.iter().all(|f| {
        number(f, false)
            .or_else(|| number(f, sep != b','))
            .is_some()
    });
    let names: Vec<String> = match (&opts.columns, looks_numeric) {
        (Some(cols), _) => {
            if !looks_numeric {
                rows.next(); // a header row is there too: the given names win
            }
            cols.clone()
        }
        (None, false) => {
            rows.next();
            first
        }
        (None, true) => {
            return Err(DataError::at(
                path,
                Some(header_line),
                None,
                "the first row holds numbers, not column names: add a header row (e.g. time_s,acc_L1_m_per_s2) \
                 or name the columns with --columns time_s,a0",
            ));
        }
    };
    for (i, c) in names.iter().enumerate() {
        // (An unnamed first column may be an index: the reader leaves it out if it counts.)
        if c.is_empty() && i > 0 {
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
    // The file's decimal mark, from its first row that writes one (the rows before it hold
    // whole numbers, read alike either way).
    let mut decimal_comma: Option<bool> = (sep == b',').then_some(false);
    let mut data: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    let mut lines = Vec::new();
    for row in rows {
        let (lineno, row) = row?;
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
        if decimal_comma.is_none() {
            decimal_comma = row
                .iter()
                .find(|f| f.contains(['.', ',']))
                .map(|f| f.contains(','));
        }
        let comma = decimal_comma.unwrap_or(false);
        for (j, raw) in row.iter().enumerate() {
            let f = unquote(raw);
            let v = number(f, comma).ok_or_else(|| {
                let f = shown(f);
                if names[j].is_empty() {
                    return DataError::at(
                        path,
                        Some(lineno),
                        None,
                        format!(
                            "the unnamed first column holds `{f}`, not numbers (a pandas index \
                             of dates or names?): write the file without it (to_csv(index=False)), \
                             with the time in seconds as a `time_s` column"
                        ),
                    );
                }
                DataError::at(
                    path,
                    Some(lineno),
                    Some(&names[j]),
                    match (sep, comma) {
                        (b',', _) if f.contains(',') => format!(
                            "`{f}` is not a number: a decimal comma needs `;` or tabs between \
                             fields; re-export with decimal points or another separator"
                        ),
                        (_, true) if f.contains('.') => format!(
                            "`{f}` is not a number in this file, whose numbers have a decimal \
                             comma: write one decimal mark throughout"
                        ),
                        (_, false) if f.contains(',') => format!(
                            "`{f}` is not a number in this file, whose numbers have a decimal \
                             point: write one decimal mark throughout"
                        ),
                        _ => format!("`{f}` is not a number: fix or remove the row"),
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
        lines.push(lineno);
    }
    let time_col = names.iter().position(|c| c == "time_s");
    let names_len = names.len();
    finish(
        path,
        names,
        data,
        time_col,
        &lines,
        vec![opts.unit.unwrap_or(Unit::MPerS2); names_len],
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
