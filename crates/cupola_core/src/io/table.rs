//! CSV tables as Cupola writes them: one serde row per line through the `csv` crate (text
//! quoted only where it must be, `\n` line ends), the header taken from the row's field
//! names, and written on its own when there are no rows.

use serde::Serialize;

/// The CSV text of `rows`, under `header` (the row type's field names, in order: the
/// header the crate writes itself from the first row, spelled out for a table with none).
pub fn csv_text<T: Serialize>(rows: impl IntoIterator<Item = T>, header: &[&str]) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut any = false;
    for row in rows {
        w.serialize(row)
            .expect("a table row serializes into memory");
        any = true;
    }
    if !any {
        w.write_record(header).expect("a header writes into memory");
    }
    let bytes = w.into_inner().expect("writing into memory cannot fail");
    String::from_utf8(bytes).expect("the CSV writer writes the UTF-8 it is given")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize)]
    struct Row<'a> {
        name: &'a str,
        value: f64,
    }

    #[test]
    fn rows_are_quoted_where_they_must_be_and_an_empty_table_keeps_its_header() {
        let rows = [
            Row {
                name: "plain",
                value: 1.5,
            },
            Row {
                name: "with, comma",
                value: -2.0,
            },
        ];
        assert_eq!(
            csv_text(rows, &["name", "value"]),
            "name,value\nplain,1.5\n\"with, comma\",-2.0\n"
        );
        assert_eq!(
            csv_text(Vec::<Row>::new(), &["name", "value"]),
            "name,value\n"
        );
    }
}
