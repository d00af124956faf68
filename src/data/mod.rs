//! Measured-data tables: reading the isometric and concentric CSVs with errors that name the
//! file, the row and the column.
//!
//! The column layout is the one of the thesis tables shipped in `tests/data/`; extra columns are
//! carried along untouched (they appear in the reports) and the measured column is optional, so a
//! file of inputs alone is a prediction request. The shipped tables are embedded in the binary so
//! that `bpm validate` works without any file.

use std::path::Path;
use thiserror::Error;

/// The thesis isometric table (Tables ), embedded.
pub const ISOMETRIC_CSV: &str = include_str!("../../tests/data/isometric_force.csv");
/// The thesis concentric table (Tables ), embedded.
pub const CONCENTRIC_CSV: &str = include_str!("../../tests/data/concentric_contraction.csv");

/// A problem with an input table. Every variant names the source.
#[derive(Debug, Error)]
pub enum DataError {
    /// The file could not be read.
    #[error("{file}: cannot read: {reason}")]
    Unreadable {
        /// File name as given.
        file: String,
        /// The operating-system or CSV error.
        reason: String,
    },
    /// A required column is missing from the header.
    #[error(
        "{file}: missing column \"{column}\"; the header must include {required} (found: {found})"
    )]
    MissingColumn {
        /// File name.
        file: String,
        /// The missing column.
        column: String,
        /// All required columns.
        required: String,
        /// The header as found.
        found: String,
    },
    /// The header names a column twice, or two columns for one quantity.
    #[error("{file}: line 1 (the header): {message}")]
    BadHeader {
        /// File name.
        file: String,
        /// What is wrong, with an example of right.
        message: String,
    },
    /// A cell that must be a number is not.
    #[error(
        "{file}: row {row} (line {line}), column \"{column}\": \"{value}\" is not a number (e.g. {example})"
    )]
    NotANumber {
        /// File name.
        file: String,
        /// 1-based data row.
        row: usize,
        /// 1-based line in the file.
        line: u64,
        /// Column name.
        column: String,
        /// The text found.
        value: String,
        /// An example of a valid value.
        example: &'static str,
    },
    /// The table has a header but no data rows.
    #[error("{file}: no data rows")]
    Empty {
        /// File name.
        file: String,
    },
}

/// One column specification: name, example value, required or optional.
#[derive(Clone, Copy, Debug)]
pub struct Column {
    /// Header name.
    pub name: &'static str,
    /// Example value for error messages.
    pub example: &'static str,
    /// Whether the column must be present.
    pub required: bool,
}

/// A parsed row: the typed values of the known columns (NaN-free; `None` for a missing optional
/// value) and every original cell for reporting.
#[derive(Clone, Debug)]
pub struct Row {
    /// 1-based data row number.
    pub row: usize,
    /// Values of the specified columns, in the order of the specification.
    pub values: Vec<Option<f64>>,
    /// All original cells, header name → text, in file order.
    pub cells: Vec<(String, String)>,
}

/// A parsed table.
#[derive(Clone, Debug)]
pub struct Table {
    /// Source name (file path or "built-in …").
    pub source: String,
    /// Rows in file order.
    pub rows: Vec<Row>,
}

/// Parse CSV `text` from `source` against `spec`.
pub fn parse_table(source: &str, text: &str, spec: &[Column]) -> Result<Table, DataError> {
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .flexible(false)
        .from_reader(text.as_bytes());
    let unreadable = |e: csv::Error| DataError::Unreadable {
        file: source.to_string(),
        reason: e.to_string(),
    };
    let headers = rdr.headers().map_err(unreadable)?.clone();
    let names: Vec<String> = headers.iter().map(|h| h.to_string()).collect();
    // A column named twice would be read from one of the two without a word.
    for (j, h) in names.iter().enumerate() {
        if let Some(i) = names[..j].iter().position(|x| x == h && !x.is_empty()) {
            return Err(DataError::BadHeader {
                file: source.to_string(),
                message: format!(
                    "the column \"{h}\" appears twice (columns {} and {}); name each column \
                     once, e.g. n,d_o_cm,end_cm,pressure_kpa,length_cm,max_force_n",
                    i + 1,
                    j + 1
                ),
            });
        }
    }
    let mut index = Vec::with_capacity(spec.len());
    for c in spec {
        let pos = names.iter().position(|h| h == c.name);
        if pos.is_none() && c.required {
            let required: Vec<_> = spec.iter().filter(|c| c.required).map(|c| c.name).collect();
            return Err(DataError::MissingColumn {
                file: source.to_string(),
                column: c.name.to_string(),
                required: required.join(","),
                found: names.join(","),
            });
        }
        index.push(pos);
    }
    let mut rows = Vec::new();
    for (i, rec) in rdr.records().enumerate() {
        let rec = rec.map_err(unreadable)?;
        let line = rec.position().map_or(i as u64 + 2, |p| p.line());
        let mut values = Vec::with_capacity(spec.len());
        for (c, pos) in spec.iter().zip(&index) {
            let cell = pos.and_then(|p| rec.get(p)).unwrap_or("");
            if cell.is_empty() {
                if c.required {
                    return Err(DataError::NotANumber {
                        file: source.to_string(),
                        row: i + 1,
                        line,
                        column: c.name.to_string(),
                        value: String::new(),
                        example: c.example,
                    });
                }
                values.push(None);
                continue;
            }
            match cell.parse::<f64>() {
                Ok(v) if v.is_finite() => values.push(Some(v)),
                _ => {
                    return Err(DataError::NotANumber {
                        file: source.to_string(),
                        row: i + 1,
                        line,
                        column: c.name.to_string(),
                        value: cell.to_string(),
                        example: c.example,
                    });
                }
            }
        }
        let cells = names
            .iter()
            .cloned()
            .zip(rec.iter().map(str::to_string))
            .collect();
        rows.push(Row {
            row: i + 1,
            values,
            cells,
        });
    }
    if rows.is_empty() {
        return Err(DataError::Empty {
            file: source.to_string(),
        });
    }
    Ok(Table {
        source: source.to_string(),
        rows,
    })
}

/// Read and parse a CSV file.
pub fn read_table(path: &Path, spec: &[Column]) -> Result<Table, DataError> {
    let name = path.display().to_string();
    let text = crate::input::read_text(path, crate::input::Kind::Csv).map_err(|e| {
        DataError::Unreadable {
            file: name.clone(),
            reason: e,
        }
    })?;
    parse_table(&name, &text, spec)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPEC: [Column; 2] = [
        Column {
            name: "a",
            example: "1.5",
            required: true,
        },
        Column {
            name: "b",
            example: "2",
            required: false,
        },
    ];

    #[test]
    fn missing_column_names_it() {
        let e = parse_table("x.csv", "b,c\n1,2\n", &SPEC).unwrap_err();
        let s = e.to_string();
        assert!(s.contains("x.csv") && s.contains("\"a\""), "{s}");
    }

    #[test]
    fn non_number_names_row_line_and_column() {
        let e = parse_table("x.csv", "a,b\n1,2\nfoo,3\n", &SPEC).unwrap_err();
        let s = e.to_string();
        assert!(
            s.contains("row 2") && s.contains("line 3") && s.contains("\"a\"") && s.contains("foo"),
            "{s}"
        );
    }

    #[test]
    fn optional_column_may_be_absent_or_empty() {
        let t = parse_table("x.csv", "a,extra\n1,hello\n", &SPEC).unwrap();
        assert_eq!(t.rows[0].values, vec![Some(1.0), None]);
        assert_eq!(
            t.rows[0].cells[1],
            ("extra".to_string(), "hello".to_string())
        );
        let t = parse_table("x.csv", "a,b\n1,\n", &SPEC).unwrap();
        assert_eq!(t.rows[0].values, vec![Some(1.0), None]);
    }

    #[test]
    fn embedded_tables_parse() {
        let spec = [Column {
            name: "n",
            example: "2",
            required: true,
        }];
        assert_eq!(
            parse_table("iso", ISOMETRIC_CSV, &spec).unwrap().rows.len(),
            24
        );
        assert_eq!(
            parse_table("con", CONCENTRIC_CSV, &spec)
                .unwrap()
                .rows
                .len(),
            48
        );
    }
}
