//! Total-station survey points: the measured points a monument's model rests on.
//!
//! File format: CSV with the header `id,E,N,H,code`, one point a line, coordinates in metres
//! in the scene's CRS (kept in `f64`: see [`crate::georef`]). `code` says what the point
//! measures (a wall, an opening, the vault), as surveyors code points in the field. Blank
//! lines and lines starting with `#` are ignored.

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
pub fn parse_csv(text: &str, file: &Path) -> Result<Vec<SurveyPoint>, SurveyError> {
    let err = |line: usize, column: Option<&'static str>, message: String| SurveyError {
        file: file.to_owned(),
        line,
        column,
        message,
    };
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let Some((hl, header)) = lines.next() else {
        return Err(err(
            1,
            None,
            "the file has no header line `id,E,N,H,code`".into(),
        ));
    };
    let names: Vec<String> = header
        .split(',')
        .map(|c| c.trim().to_ascii_lowercase())
        .collect();
    if names != ["id", "e", "n", "h", "code"] {
        return Err(err(
            hl,
            None,
            format!("the header is `{header}`, expected `{HEADER}`"),
        ));
    }
    let mut points = Vec::new();
    let mut seen = std::collections::HashMap::new();
    for (ln, line) in lines {
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        if cells.len() != 5 {
            return Err(err(
                ln,
                None,
                format!("expected 5 values (id,E,N,H,code), found {}", cells.len()),
            ));
        }
        let num = |i: usize, name: &'static str| -> Result<f64, SurveyError> {
            let v: f64 = cells[i]
                .parse()
                .map_err(|_| err(ln, Some(name), format!("`{}` is not a number", cells[i])))?;
            if !v.is_finite() {
                return Err(err(
                    ln,
                    Some(name),
                    format!("`{}` is not a finite number", cells[i]),
                ));
            }
            Ok(v)
        };
        let id = cells[0].to_owned();
        if id.is_empty() {
            return Err(err(ln, Some("id"), "the point has no id".into()));
        }
        if let Some(first) = seen.insert(id.clone(), ln) {
            return Err(err(
                ln,
                Some("id"),
                format!("point id `{id}` was already used on line {first}"),
            ));
        }
        points.push(SurveyPoint {
            position: Enh::new(num(1, "E")?, num(2, "N")?, num(3, "H")?),
            id,
            code: cells[4].to_owned(),
        });
    }
    Ok(points)
}

/// Writes points as survey CSV text, coordinates to the tenth of a millimetre.
pub fn to_csv(points: &[SurveyPoint]) -> String {
    let mut s = String::with_capacity(points.len() * 48);
    s.push_str(HEADER);
    s.push('\n');
    for p in points {
        s.push_str(&format!(
            "{},{:.4},{:.4},{:.4},{}\n",
            p.id, p.position.e, p.position.n, p.position.h, p.code
        ));
    }
    s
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
}
