//! Calibration and prediction tables: the CSV columns, read with errors that name the file, the
//! row and the column.
//!
//! Columns: `length_cm` or `length_m`; `pressure_kpa` (gauge); `force_n` (or `max_force_n`, the
//! thesis tables' name; required to calibrate, optional to predict); optional per-row prototype
//! columns `n, d_o_cm, end_cm[, bladder_cm]` or `nominal_length_m, inner_diameter_mm[, end_cm]`.
//! Other columns are carried along (`bpm predict` writes them back).

use super::start::DEFAULT_BLADDER_M;
use super::{CalibrateError, Family, Param, Prototype};
use crate::data::{self, Column, DataError};

/// One isometric measurement. SI.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    /// 1-based data row of the source table.
    pub row: usize,
    /// Overall muscle length, m.
    pub length_m: f64,
    /// Gauge pressure, Pa.
    pub pressure_pa: f64,
    /// Measured force, N.
    pub force_n: f64,
    /// The row's prototype columns, if any.
    pub prototype: Option<Prototype>,
}

/// A calibration table.
#[derive(Clone, Debug, PartialEq)]
pub struct CalibrationData {
    /// Source name (file path).
    pub source: String,
    /// Rows in file order.
    pub points: Vec<Point>,
}

/// The columns a calibration or prediction table may have.
const COLUMNS: [Column; 11] = [
    col("length_cm", "31.0"),
    col("length_m", "0.31"),
    col("pressure_kpa", "207"),
    col("force_n", "561"),
    col("max_force_n", "561"),
    col("n", "2"),
    col("d_o_cm", "1.9"),
    col("end_cm", "1.3"),
    col("bladder_cm", "2.0"),
    col("nominal_length_m", "0.20"),
    col("inner_diameter_mm", "8"),
];

const fn col(name: &'static str, example: &'static str) -> Column {
    Column {
        name,
        example,
        required: false,
    }
}

/// A parsed input row (force optional).
pub(super) struct InputRow {
    pub row: usize,
    pub length_m: f64,
    pub pressure_pa: f64,
    pub force_n: Option<f64>,
    pub prototype: Option<Prototype>,
}

/// Parse a calibration or prediction table; returns the raw table and the typed rows.
pub(super) fn parse_rows(
    source: &str,
    text: &str,
    require_force: bool,
) -> Result<(data::Table, Vec<InputRow>, bool), CalibrateError> {
    let table = data::parse_table(source, text, &COLUMNS)?;
    let layout = Layout::of(source, &table, require_force)?;
    let rows = table
        .rows
        .iter()
        .map(|r| layout.row(source, r))
        .collect::<Result<Vec<_>, _>>()?;
    Ok((table, rows, layout.force_col.is_some()))
}

/// Which of the optional columns a calibration table has.
struct Layout {
    /// Index in [`COLUMNS`] of the force column (`force_n`, else `max_force_n`).
    force_col: Option<usize>,
    /// Whether every row must have a force.
    require_force: bool,
    /// Thesis prototype columns (n, d_o_cm, end_cm) are present.
    thesis: bool,
    /// Commercial muscle columns (nominal_length_m, inner_diameter_mm) are present.
    commercial: bool,
}

impl Layout {
    /// Check the header: a length, a pressure and (when `require_force`) a force column.
    fn of(
        source: &str,
        table: &data::Table,
        require_force: bool,
    ) -> Result<Layout, CalibrateError> {
        // parse_table returns at least one row, and every row carries the whole header.
        let header: Vec<String> = table.rows[0].cells.iter().map(|(h, _)| h.clone()).collect();
        let has = |name: &str| header.iter().any(|h| h == name);
        let missing = |column: &str, required: &str| {
            CalibrateError::Data(DataError::MissingColumn {
                file: source.to_string(),
                column: column.to_string(),
                required: required.to_string(),
                found: header.join(","),
            })
        };
        let required = if require_force {
            "length_cm (or length_m), pressure_kpa, force_n (or max_force_n)"
        } else {
            "length_cm (or length_m), pressure_kpa"
        };
        if !has("length_cm") && !has("length_m") {
            return Err(missing("length_cm", required));
        }
        // Two columns for one quantity: which one holds the measurement is not for bpm to guess.
        for (a, b) in [("length_cm", "length_m"), ("force_n", "max_force_n")] {
            if has(a) && has(b) {
                return Err(CalibrateError::Data(DataError::BadHeader {
                    file: source.to_string(),
                    message: format!(
                        "both \"{a}\" and \"{b}\" are given; give one of them, e.g. only {a}"
                    ),
                }));
            }
        }
        if !has("pressure_kpa") {
            return Err(missing("pressure_kpa", required));
        }
        let force_col = if has("force_n") {
            Some(3)
        } else if has("max_force_n") {
            Some(4)
        } else {
            None
        };
        if require_force && force_col.is_none() {
            return Err(missing("force_n", required));
        }
        Ok(Layout {
            force_col,
            require_force,
            thesis: ["n", "d_o_cm", "end_cm"].iter().any(|c| has(c)),
            commercial: has("nominal_length_m") || has("inner_diameter_mm"),
        })
    }

    /// One row: its length, gauge pressure, force and prototype, each checked.
    fn row(&self, source: &str, r: &data::Row) -> Result<InputRow, CalibrateError> {
        let cells = RowCells { file: source, r };
        let (length_m, li, lraw) = match (cells.v(1), cells.v(0)) {
            (Some(m), _) => (m, 1, m),
            (None, Some(cm)) => (cm / 100.0, 0, cm),
            (None, None) => {
                return Err(CalibrateError::Row {
                    file: source.to_string(),
                    row: r.row,
                    message:
                        "no length: column \"length_cm\" (or \"length_m\") is empty (e.g. 31.0)"
                            .into(),
                });
            }
        };
        if length_m <= 0.0 {
            return Err(cells.range(li, lraw, "a length > 0"));
        }
        let p_kpa = cells.need(2)?;
        if p_kpa < 0.0 {
            return Err(cells.range(2, p_kpa, "a gauge pressure ≥ 0 kPa"));
        }
        if p_kpa * 1e3 > crate::model::MAX_GAUGE_PRESSURE_PA {
            return Err(cells.range(
                2,
                p_kpa,
                "a gauge pressure of at most 10 000 kPa (10 MPa: pneumatic muscles work below \
                 1 MPa; is the column in Pa?), e.g. 207",
            ));
        }
        let force_n = match self.force_col {
            Some(i) if self.require_force => Some(cells.need(i)?),
            Some(i) => cells.v(i),
            None => None,
        };
        Ok(InputRow {
            row: r.row,
            length_m,
            pressure_pa: p_kpa * 1e3,
            force_n,
            prototype: self.prototype(&cells)?,
        })
    }

    /// The row's prototype: a thesis braid (n, D_o, d, B) or a commercial muscle (nominal
    /// length, bore, fixture), as the table's columns say; `None` for neither.
    fn prototype(&self, cells: &RowCells<'_>) -> Result<Option<Prototype>, CalibrateError> {
        if self.thesis {
            let bladder_m = match cells.v(8) {
                Some(b) if b > 0.0 => b / 100.0,
                Some(b) => return Err(cells.range(8, b, "a diameter > 0 cm")),
                None => DEFAULT_BLADDER_M,
            };
            Ok(Some(Prototype::Thesis {
                turns: cells.positive(5)?,
                d_o_m: cells.positive(6)? / 100.0,
                end_m: cells.positive(7)? / 100.0,
                bladder_m,
            }))
        } else if self.commercial {
            let end_m = match cells.v(7) {
                Some(e) if e > 0.0 => Some(e / 100.0),
                Some(e) => return Err(cells.range(7, e, "a diameter > 0 cm")),
                None => None,
            };
            Ok(Some(Prototype::Commercial {
                nominal_length_m: cells.positive(9)?,
                inner_diameter_m: cells.positive(10)? / 1e3,
                end_m,
            }))
        } else {
            Ok(None)
        }
    }
}

/// One parsed row and its file, for the cell checks' error messages.
struct RowCells<'a> {
    file: &'a str,
    r: &'a data::Row,
}

impl RowCells<'_> {
    /// Column `i` of [`COLUMNS`], if given.
    fn v(&self, i: usize) -> Option<f64> {
        self.r.values[i]
    }

    /// Column `i`, which must be given.
    fn need(&self, i: usize) -> Result<f64, CalibrateError> {
        self.v(i).ok_or_else(|| CalibrateError::Row {
            file: self.file.to_string(),
            row: self.r.row,
            message: format!(
                "column \"{}\" is empty (e.g. {})",
                COLUMNS[i].name, COLUMNS[i].example
            ),
        })
    }

    /// Column `i`, which must be given and positive.
    fn positive(&self, i: usize) -> Result<f64, CalibrateError> {
        let x = self.need(i)?;
        if x > 0.0 {
            Ok(x)
        } else {
            Err(self.range(i, x, "a value > 0"))
        }
    }

    /// Column `i` holds `value`, outside `expected`.
    fn range(&self, i: usize, value: f64, expected: &str) -> CalibrateError {
        CalibrateError::OutOfRange {
            file: self.file.to_string(),
            row: self.r.row,
            column: COLUMNS[i].name.to_string(),
            value,
            expected: expected.to_string(),
        }
    }
}

impl CalibrationData {
    /// Parse a calibration CSV (`source` names it in errors).
    pub fn parse(source: &str, text: &str) -> Result<CalibrationData, CalibrateError> {
        let (_, rows, _) = parse_rows(source, text, true)?;
        Ok(CalibrationData {
            source: source.to_string(),
            points: rows
                .into_iter()
                .map(|r| Point {
                    row: r.row,
                    length_m: r.length_m,
                    pressure_pa: r.pressure_pa,
                    force_n: r.force_n.unwrap_or(0.0),
                    prototype: r.prototype,
                })
                .collect(),
        })
    }

    /// Read and parse a calibration CSV file.
    pub fn read(path: &std::path::Path) -> Result<CalibrationData, CalibrateError> {
        let name = path.display().to_string();
        let text = crate::input::read_text(path, crate::input::Kind::Csv).map_err(|e| {
            DataError::Unreadable {
                file: name.clone(),
                reason: e,
            }
        })?;
        CalibrationData::parse(&name, &text)
    }

    /// The rows whose prototype key satisfies `keep` (rows without a prototype have key "").
    pub fn filter(&self, keep: impl Fn(&str) -> bool) -> CalibrationData {
        CalibrationData {
            source: self.source.clone(),
            points: self
                .points
                .iter()
                .filter(|p| keep(&p.prototype.as_ref().map(Prototype::key).unwrap_or_default()))
                .cloned()
                .collect(),
        }
    }

    /// The parameters to fit when none are asked for: for a commercial muscle of the braid
    /// family (rows with `nominal_length_m`) its unknown braid and friction
    /// (`fibre_length,turns,friction`); of the `tube` family its unknown fibre net and the
    /// length at which its wall is unstressed (`fibre_length,turns,wall_rest_length`: the
    /// rubber keeps its literature constants, the embedded fibres do not rub); otherwise the one
    /// constant the preset does not measure (`friction`).
    pub fn default_fit(&self) -> Vec<Param> {
        let any = |f: fn(&Prototype) -> bool| {
            self.points
                .iter()
                .any(|p| p.prototype.as_ref().is_some_and(f))
        };
        if any(|p| matches!(p, Prototype::Tube { .. })) {
            vec![Param::FibreLength, Param::Turns, Param::WallRestLength]
        } else if any(|p| matches!(p, Prototype::Commercial { .. })) {
            vec![Param::FibreLength, Param::Turns, Param::Friction]
        } else {
            vec![Param::Friction]
        }
    }

    /// The table with its commercial rows built as muscles of `family`
    /// ([`Prototype::in_family`]; thesis rows are unchanged).
    pub fn in_family(mut self, family: Family) -> CalibrationData {
        for p in &mut self.points {
            if let Some(proto) = &p.prototype {
                p.prototype = Some(proto.in_family(family));
            }
        }
        self
    }
}
