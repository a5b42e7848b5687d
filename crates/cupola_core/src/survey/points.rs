//! Total-station survey points: the measured points a monument's model rests on.
//!
//! File format: CSV with the header `id,E,N,H,code`, one point a line, coordinates in metres
//! in the scene's CRS (kept in `f64`: see [`crate::georef`]). `code` says what the point
//! measures (a wall, an opening, the vault), as surveyors code points in the field. Blank
//! lines and lines starting with `#` are ignored; what else is accepted (quotes, `;`, a BOM,
//! CRLF) is listed at [`parse_csv`].

use crate::georef::Enh;
use std::fmt;
use std::path::{Path, PathBuf};

#[derive(Clone, Debug, PartialEq)]
pub struct SurveyPoint {
    pub id: String,
    pub position: Enh,
    pub code: String,
}

/// A survey file that could not be read, naming the file, the line and the column.
#[derive(Debug, Clone, PartialEq)]
pub struct SurveyError {
    pub file: PathBuf,
    pub line: usize,
    pub column: Option<&'static str>,
    pub message: String,
}

impl fmt::Display for SurveyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.file.display(), self.line)?;
        if let Some(c) = self.column {
            write!(f, ": column `{c}`")?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for SurveyError {}

pub const HEADER: &str = "id,E,N,H,code";

/// A row of a survey file that could not be read: its line and why.
#[derive(Debug, Clone, PartialEq)]
pub struct SkippedRow {
    pub line: usize,
    pub column: Option<&'static str>,
    pub message: String,
}

/// What a survey file holds: its points, and the rows a lenient read left out.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SurveyFile {
    pub points: Vec<SurveyPoint>,
    pub skipped: Vec<SkippedRow>,
    /// Whether the file began with a header line (else the columns are `id,E,N,H,code`).
    pub had_header: bool,
}

/// Reads a survey CSV file; any unreadable row is an error.
pub fn read_csv(path: &Path) -> Result<Vec<SurveyPoint>, SurveyError> {
    read_survey(path, false).map(|f| f.points)
}

/// Reads a survey CSV file. With `lenient`, rows that cannot be read are left out and listed
/// in [`SurveyFile::skipped`]; without it they are an error that lists every one of them.
/// Duplicate ids and non-finite coordinates are errors either way.
pub fn read_survey(path: &Path, lenient: bool) -> Result<SurveyFile, SurveyError> {
    let text = std::fs::read_to_string(path).map_err(|e| SurveyError {
        file: path.to_owned(),
        line: 0,
        column: None,
        message: format!("cannot read the file: {e}"),
    })?;
    parse_survey(&text, path, lenient)
}

/// Parses survey CSV text strictly; `file` is only used to name the source in errors.
pub fn parse_csv(text: &str, file: &Path) -> Result<Vec<SurveyPoint>, SurveyError> {
    parse_survey(text, file, false).map(|f| f.points)
}

/// Parses survey CSV text; `file` is only used to name the source in errors.
///
/// Read as instrument software exports it: a UTF-8 byte-order mark is skipped, the
/// delimiter is `,`, or `;` or a tab when the first line uses it (with `;` or a tab, a decimal
/// comma is read as a point), fields may be quoted (`"P 12, east"`), lines may end in CRLF.
/// A header line names the columns, in any order (matched by name, any case; others are
/// ignored); a file whose first line is already a point (its E, N and H are numbers) has no
/// header and its columns are `id,E,N,H,code`.
pub fn parse_survey(text: &str, file: &Path, lenient: bool) -> Result<SurveyFile, SurveyError> {
    let err = |line: usize, column: Option<&'static str>, message: String| SurveyError {
        file: file.to_owned(),
        line,
        column,
        message,
    };
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let delimiter = sniff_delimiter(text);
    let decimal_comma = delimiter != b',';
    let mut reader = csv::ReaderBuilder::new()
        .delimiter(delimiter)
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .flexible(true)
        .has_headers(false)
        .from_reader(text.as_bytes());
    let line_of = |p: Option<&csv::Position>| p.map_or(1, |p| line_at(text, p.byte()));
    let mut records = reader.records();
    let first = match records.next() {
        None => {
            return Err(err(
                1,
                None,
                format!("the file has no header line `{HEADER}` and no points"),
            ));
        }
        Some(Err(e)) => {
            return Err(err(
                line_of(e.position()),
                None,
                format!("not readable as CSV: {e}"),
            ));
        }
        Some(Ok(r)) => r,
    };
    let is_point = first.len() >= 4
        && (1..4).all(|k| parse_number(first.get(k).unwrap_or(""), decimal_comma).is_some());
    let (columns, width, names, header_row) = if is_point {
        ([0, 1, 2, 3, 4], 4, HEADER.to_owned(), None)
    } else {
        if first.is_empty() || first.iter().all(str::is_empty) {
            return Err(err(
                1,
                None,
                format!("the file has no header line `{HEADER}`"),
            ));
        }
        let header_at = line_of(first.position());
        let names: Vec<String> = first.iter().map(|c| c.to_ascii_lowercase()).collect();
        let shown = first.iter().collect::<Vec<_>>().join(",");
        let column = |name: &'static str| -> Result<usize, SurveyError> {
            names
                .iter()
                .position(|n| n == &name.to_ascii_lowercase())
                .ok_or_else(|| {
                    err(
                        header_at,
                        None,
                        format!(
                            "the header is `{shown}`, which has no column `{name}` (expected `{HEADER}`)"
                        ),
                    )
                })
        };
        let columns = [
            column("id")?,
            column("E")?,
            column("N")?,
            column("H")?,
            column("code")?,
        ];
        let width = columns.iter().max().map_or(0, |m| m + 1);
        (columns, width, shown, Some(()))
    };
    let mut out = SurveyFile {
        had_header: header_row.is_some(),
        ..Default::default()
    };
    let mut seen = std::collections::HashMap::new();
    let rows = std::iter::once(Ok(first))
        .filter(|_| is_point)
        .chain(records);
    for record in rows {
        let record = match record {
            Ok(r) => r,
            Err(e) => {
                out.skipped.push(SkippedRow {
                    line: line_of(e.position()),
                    column: None,
                    message: format!("not readable as CSV: {e}"),
                });
                continue;
            }
        };
        let ln = line_of(record.position());
        if record.iter().all(str::is_empty) {
            continue;
        }
        if record.len() < width {
            out.skipped.push(SkippedRow {
                line: ln,
                column: None,
                message: format!(
                    "expected {} values ({names}), found {}",
                    names.split(',').count(),
                    record.len()
                ),
            });
            continue;
        }
        let cell = |k: usize| record.get(columns[k]).unwrap_or("");
        let mut coordinate = [0.0f64; 3];
        let mut unreadable = None;
        for (k, name) in [(1, "E"), (2, "N"), (3, "H")] {
            let raw = cell(k);
            match parse_number(raw, decimal_comma) {
                None => {
                    unreadable = Some((name, format!("`{raw}` is not a number")));
                    break;
                }
                Some(v) if !v.is_finite() => {
                    return Err(err(
                        ln,
                        Some(name),
                        format!("`{raw}` is not a finite number"),
                    ));
                }
                Some(v) => coordinate[k - 1] = v,
            }
        }
        let id = cell(0).to_owned();
        if unreadable.is_none() && id.is_empty() {
            unreadable = Some(("id", "the point has no id".to_owned()));
        }
        if let Some((name, message)) = unreadable {
            out.skipped.push(SkippedRow {
                line: ln,
                column: Some(name),
                message,
            });
            continue;
        }
        if let Some(first) = seen.insert(id.clone(), ln) {
            return Err(err(
                ln,
                Some("id"),
                format!("point id `{id}` was already used on line {first}"),
            ));
        }
        out.points.push(SurveyPoint {
            position: Enh::new(coordinate[0], coordinate[1], coordinate[2]),
            id,
            code: cell(4).to_owned(),
        });
    }
    if !lenient && let [only] = out.skipped.as_slice() {
        return Err(err(only.line, only.column, only.message.clone()));
    }
    if !lenient && let Some(first) = out.skipped.first() {
        let listed: Vec<String> = out
            .skipped
            .iter()
            .take(20)
            .map(|r| match r.column {
                Some(c) => format!("line {}: column `{c}`: {}", r.line, r.message),
                None => format!("line {}: {}", r.line, r.message),
            })
            .collect();
        let more = out.skipped.len().saturating_sub(20);
        return Err(err(
            first.line,
            None,
            format!(
                "{} row{} cannot be read ({}{}); fix them, or read leniently to leave them out",
                out.skipped.len(),
                if out.skipped.len() == 1 { "" } else { "s" },
                listed.join("; "),
                if more > 0 {
                    format!("; and {more} more")
                } else {
                    String::new()
                }
            ),
        ));
    }
    Ok(out)
}

/// The delimiter the first line uses most: `,` (also on a tie), `;` or a tab.
fn sniff_delimiter(text: &str) -> u8 {
    let header = text
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with('#'))
        .unwrap_or("");
    [b',', b';', b'\t']
        .into_iter()
        .max_by_key(|d| (header.bytes().filter(|b| b == d).count(), *d == b','))
        .unwrap_or(b',')
}

/// The line (from 1) a record starting at byte `byte` is on, counted in the text itself:
/// the reader's own count does not follow CRLF files, and a record read after a CRLF may
/// start at the LF the reader left.
fn line_at(text: &str, byte: u64) -> usize {
    let bytes = text.as_bytes();
    let mut at = (byte as usize).min(bytes.len());
    while at < bytes.len() && (bytes[at] == b'\n' || bytes[at] == b'\r') {
        at += 1;
    }
    1 + bytes[..at].iter().filter(|b| **b == b'\n').count()
}

/// A number as written, with a decimal comma where the file uses `;` between fields.
fn parse_number(raw: &str, decimal_comma: bool) -> Option<f64> {
    if decimal_comma {
        raw.replace(',', ".").parse().ok()
    } else {
        raw.parse().ok()
    }
}

/// One row of a survey CSV as written (coordinates to the tenth of a millimetre).
#[derive(serde::Serialize)]
struct Row<'a> {
    id: &'a str,
    #[serde(rename = "E")]
    e: String,
    #[serde(rename = "N")]
    n: String,
    #[serde(rename = "H")]
    h: String,
    code: &'a str,
}

/// Writes points as survey CSV text, coordinates to the tenth of a millimetre; ids and codes
/// with commas or quotes are quoted.
pub fn to_csv(points: &[SurveyPoint]) -> String {
    let rows = points.iter().map(|p| Row {
        id: &p.id,
        e: format!("{:.4}", p.position.e),
        n: format!("{:.4}", p.position.n),
        h: format!("{:.4}", p.position.h),
        code: &p.code,
    });
    crate::io::table::csv_text(rows, &HEADER.split(',').collect::<Vec<_>>())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_and_names_bad_lines() {
        let pts = vec![SurveyPoint {
            id: "P1".into(),
            position: Enh::new(502_345.678_9, 3_929_001.25, 3.5),
            code: "WALL_E".into(),
        }];
        let text = to_csv(&pts);
        assert_eq!(parse_csv(&text, Path::new("s.csv")).unwrap(), pts);
        let bad = "id,E,N,H,code\nP1,502000.0,3929000.0,1.0,W\nP2,50x,3929000.0,1.0,W\n";
        let e = parse_csv(bad, Path::new("s.csv")).unwrap_err();
        assert_eq!((e.line, e.column), (3, Some("E")));
        assert!(e.to_string().starts_with("s.csv:3: column `E`"), "{e}");
        let dup = "id,E,N,H,code\nP1,1,2,3,W\nP1,1,2,3,W\n";
        assert!(
            parse_csv(dup, Path::new("s.csv"))
                .unwrap_err()
                .message
                .contains("already used on line 2")
        );
        let nan = "id,E,N,H,code\nP1,NaN,2,3,W\n";
        assert_eq!(
            parse_csv(nan, Path::new("s.csv")).unwrap_err().column,
            Some("E")
        );
    }

    #[test]
    fn reads_quotes_bom_semicolons_and_crlf_as_instruments_export_them() {
        let quoted =
            "id,E,N,H,code\r\n\"P 1, east\",502000.5,3929000.25,1.5,\"WALL \"\"A\"\"\"\r\n";
        let p = parse_csv(quoted, Path::new("q.csv")).unwrap();
        assert_eq!(p[0].id, "P 1, east");
        assert_eq!(p[0].code, "WALL \"A\"");
        assert_eq!(p[0].position, Enh::new(502_000.5, 3_929_000.25, 1.5));
        let bom = "\u{feff}id;E;N;H;code\r\nP2;502000,125;3929000,5;2,75;VAULT\r\n\r\n";
        let p = parse_csv(bom, Path::new("b.csv")).unwrap();
        assert_eq!(p[0].position, Enh::new(502_000.125, 3_929_000.5, 2.75));
        assert_eq!(p[0].code, "VAULT");
        let reordered = "# station 3\nE,N,H,Id,Code,remark\n1,2,3,P9,W,ok\n";
        let p = parse_csv(reordered, Path::new("r.csv")).unwrap();
        assert_eq!(
            (p[0].id.as_str(), p[0].position),
            ("P9", Enh::new(1.0, 2.0, 3.0))
        );
        // What Cupola writes reads back, quotes and all.
        let pts = vec![SurveyPoint {
            id: "P, 3".into(),
            position: Enh::new(502_345.678_9, 3_929_001.25, 3.5),
            code: "DOOR \"W\"".into(),
        }];
        assert_eq!(parse_csv(&to_csv(&pts), Path::new("w.csv")).unwrap(), pts);
        // A bad number in a CRLF file is still named by its line.
        let bad = "id;E;N;H;code\r\nP1;1;2;3;W\r\nP2;1;x;3;W\r\n";
        let e = parse_csv(bad, Path::new("s.csv")).unwrap_err();
        assert_eq!((e.line, e.column), (3, Some("N")), "{e}");
        let missing = "id,E,N,code\nP1,1,2,W\n";
        let e = parse_csv(missing, Path::new("m.csv")).unwrap_err();
        assert!(e.message.contains("no column `H`"), "{e}");
    }

    #[test]
    fn headerless_tabbed_and_lenient_files_are_read_and_bad_rows_listed() {
        let f = Path::new("t.csv");
        // No header: the columns are id, E, N, H, code.
        let p = parse_csv("P1,502000.5,3929000.25,1.5,WALL_A_IN\nP2,1,2,3,\n", f).unwrap();
        assert_eq!((p.len(), p[0].code.as_str()), (2, "WALL_A_IN"));
        // Tabs with decimal commas.
        let p = parse_csv("id\tE\tN\tH\tcode\nP1\t502000,5\t3929000,25\t1,5\tW\n", f).unwrap();
        assert_eq!(p[0].position, Enh::new(502_000.5, 3_929_000.25, 1.5));
        // Several unreadable rows: all listed by line, unless read leniently.
        let text = "id,E,N,H,code\nP1,1,2,3,W\nP2,x,2,3,W\nP3,1,2\nP4,1,2,3,W\n,1,2,3,W\n";
        let e = parse_survey(text, f, false).unwrap_err();
        assert_eq!(e.line, 3);
        for want in [
            "3 rows cannot be read",
            "line 3: column `E`",
            "line 4: expected 5 values",
            "line 6: column `id`",
        ] {
            assert!(e.message.contains(want), "{want:?} not in {e}");
        }
        let lenient = parse_survey(text, f, true).unwrap();
        assert_eq!(lenient.points.len(), 2);
        assert_eq!(
            lenient.skipped.iter().map(|r| r.line).collect::<Vec<_>>(),
            [3, 4, 6]
        );
        // Duplicates and non-finite values are errors even leniently.
        assert!(parse_survey("P1,1,2,3,W\nP1,1,2,3,W\n", f, true).is_err());
        assert!(parse_survey("P1,1,inf,3,W\n", f, true).is_err());
        assert!(
            parse_survey("", f, true)
                .unwrap_err()
                .message
                .contains("no points")
        );
    }
}
