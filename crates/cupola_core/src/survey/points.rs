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

/// Reads a survey CSV file.
pub fn read_csv(path: &Path) -> Result<Vec<SurveyPoint>, SurveyError> {
    let text = std::fs::read_to_string(path).map_err(|e| SurveyError {
        file: path.to_owned(),
        line: 0,
        column: None,
        message: format!("cannot read the file: {e}"),
    })?;
    parse_csv(&text, path)
}

/// Parses survey CSV text; `file` is only used to name the source in errors.
///
/// Read as instrument software exports it: a UTF-8 byte-order mark is skipped, the
/// delimiter is `,`, or `;` or a tab when the header uses it (with `;`, a decimal comma is
/// read as a point), fields may be quoted (`"P 12, east"`), lines may end in CRLF, and the
/// columns may come in any order (matched by name, any case; others are ignored).
pub fn parse_csv(text: &str, file: &Path) -> Result<Vec<SurveyPoint>, SurveyError> {
    let err = |line: usize, column: Option<&'static str>, message: String| SurveyError {
        file: file.to_owned(),
        line,
        column,
        message,
    };
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let delimiter = sniff_delimiter(text);
    let decimal_comma = delimiter == b';';
    let mut reader = csv::ReaderBuilder::new()
        .delimiter(delimiter)
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .flexible(true)
        .has_headers(true)
        .from_reader(text.as_bytes());
    let line_of = |p: Option<&csv::Position>| p.map_or(1, |p| line_at(text, p.byte()));
    let csv_error = |e: csv::Error| {
        let line = line_of(e.position());
        err(line, None, format!("not readable as CSV: {e}"))
    };
    let header = reader.headers().map_err(csv_error)?.clone();
    if header.is_empty() || header.iter().all(str::is_empty) {
        return Err(err(
            1,
            None,
            format!("the file has no header line `{HEADER}`"),
        ));
    }
    let header_at = line_of(header.position());
    let names: Vec<String> = header.iter().map(|c| c.to_ascii_lowercase()).collect();
    let column =
        |name: &'static str| -> Result<usize, SurveyError> {
            names.iter().position(|n| n == &name.to_ascii_lowercase()).ok_or_else(|| {
            err(
                header_at,
                None,
                format!(
                    "the header is `{}`, which has no column `{name}` (expected `{HEADER}`)",
                    header.iter().collect::<Vec<_>>().join(",")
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
    let mut points = Vec::new();
    let mut seen = std::collections::HashMap::new();
    for record in reader.records() {
        let record = record.map_err(csv_error)?;
        let ln = line_of(record.position());
        if record.iter().all(str::is_empty) {
            continue;
        }
        if record.len() < width {
            return Err(err(
                ln,
                None,
                format!(
                    "expected {} values ({}), found {}",
                    header.len(),
                    header.iter().collect::<Vec<_>>().join(","),
                    record.len()
                ),
            ));
        }
        let cell = |k: usize| record.get(columns[k]).unwrap_or("");
        let num = |k: usize, name: &'static str| -> Result<f64, SurveyError> {
            let raw = cell(k);
            match parse_number(raw, decimal_comma) {
                None => Err(err(ln, Some(name), format!("`{raw}` is not a number"))),
                Some(v) if !v.is_finite() => Err(err(
                    ln,
                    Some(name),
                    format!("`{raw}` is not a finite number"),
                )),
                Some(v) => Ok(v),
            }
        };
        let id = cell(0).to_owned();
        if id.is_empty() {
            return Err(err(ln, Some("id"), "the point has no id".into()));
        }
        let position = Enh::new(num(1, "E")?, num(2, "N")?, num(3, "H")?);
        if let Some(first) = seen.insert(id.clone(), ln) {
            return Err(err(
                ln,
                Some("id"),
                format!("point id `{id}` was already used on line {first}"),
            ));
        }
        points.push(SurveyPoint {
            position,
            id,
            code: cell(4).to_owned(),
        });
    }
    Ok(points)
}

/// The delimiter the header line uses most: `,` (also on a tie), `;` or a tab.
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
}
