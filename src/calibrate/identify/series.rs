//! The time series `bpm identify` reads: two columns of a CSV at a uniform sample time, checked
//! before any fit so that a bad file is named with its row rather than surfacing as a poor model.

use super::IdentifyError;
use crate::data::DataError;

/// A uniformly sampled input/output series.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Series {
    /// Source name.
    pub source: String,
    /// Input column name.
    pub input: String,
    /// Output column name.
    pub output: String,
    /// Sample time, s.
    pub dt_s: f64,
    /// Input samples (in the column's unit).
    pub u: Vec<f64>,
    /// Output samples (in the column's unit).
    pub y: Vec<f64>,
}

impl Series {
    /// Every `k`-th sample (k ≥ 1), sample time k·dt. No anti-alias filter: meant for smooth
    /// signals sampled much faster than their dynamics, such as `bpm simulate`'s 10 ms output.
    pub fn decimate(&self, k: usize) -> Series {
        let k = k.max(1);
        Series {
            dt_s: self.dt_s * k as f64,
            u: self.u.iter().step_by(k).copied().collect(),
            y: self.y.iter().step_by(k).copied().collect(),
            ..self.clone()
        }
    }
}

/// Read the columns `input` and `output` of a CSV time series. The sample time is `dt_s` when
/// given, otherwise the step of the `t_s` column, which must then be uniform (to 1 % + 0.1 ms,
/// the rounding of `bpm simulate`'s four decimals).
pub fn parse_series(
    source: &str,
    text: &str,
    input: &str,
    output: &str,
    dt_s: Option<f64>,
) -> Result<Series, IdentifyError> {
    let file = source.to_string();
    let mut wanted = vec![input.to_string(), output.to_string()];
    if dt_s.is_none() {
        wanted.push("t_s".to_string());
    }
    let mut cols = read_columns(&file, text, &wanted)?;
    if cols[0].is_empty() {
        return Err(DataError::Empty { file }.into());
    }
    let dt = match dt_s {
        Some(dt) => dt,
        None => uniform_step(&file, &cols[2])?,
    };
    if !(dt.is_finite() && dt > 0.0) {
        return Err(IdentifyError::BadSampleTime { file, dt_s: dt });
    }
    let y = cols.swap_remove(1);
    let u = cols.swap_remove(0);
    Ok(Series {
        source: file,
        input: input.to_string(),
        output: output.to_string(),
        dt_s: dt,
        u,
        y,
    })
}

/// The `wanted` columns of CSV `text`, every cell a finite number (the error names the file,
/// row, line and column).
fn read_columns(file: &str, text: &str, wanted: &[String]) -> Result<Vec<Vec<f64>>, IdentifyError> {
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let unreadable = |e: csv::Error| DataError::Unreadable {
        file: file.to_string(),
        reason: e.to_string(),
    };
    let names: Vec<String> = rdr
        .headers()
        .map_err(unreadable)?
        .iter()
        .map(str::to_string)
        .collect();
    let mut idx = Vec::new();
    for w in wanted {
        match names.iter().position(|n| n == w) {
            Some(i) => idx.push(i),
            None => {
                return Err(DataError::MissingColumn {
                    file: file.to_string(),
                    column: w.clone(),
                    required: wanted.join(","),
                    found: names.join(","),
                }
                .into());
            }
        }
    }
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); wanted.len()];
    for (r, rec) in rdr.records().enumerate() {
        let rec = rec.map_err(unreadable)?;
        let line = rec.position().map_or(r as u64 + 2, |p| p.line());
        for (c, &i) in idx.iter().enumerate() {
            let cell = rec.get(i).unwrap_or("");
            match cell.parse::<f64>() {
                Ok(v) if v.is_finite() => cols[c].push(v),
                _ => {
                    return Err(DataError::NotANumber {
                        file: file.to_string(),
                        row: r + 1,
                        line,
                        column: wanted[c].clone(),
                        value: cell.to_string(),
                        example: "12.5",
                    }
                    .into());
                }
            }
        }
    }
    Ok(cols)
}

/// The sample time of a `t_s` column, s: its mean step, refused when the column is too short,
/// not increasing, or any step differs from the mean by more than 1 % (+ 0.1 ms).
fn uniform_step(file: &str, t: &[f64]) -> Result<f64, IdentifyError> {
    let file = file.to_string();
    if t.len() < 2 {
        return Err(IdentifyError::TooShort {
            file,
            samples: t.len(),
            order: 1,
            params: 3,
            needed: 5,
        });
    }
    let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(IdentifyError::BadSampleTime { file, dt_s: dt });
    }
    for (k, w) in t.windows(2).enumerate() {
        let step = w[1] - w[0];
        if (step - dt).abs() > 0.01 * dt + 1e-4 {
            return Err(IdentifyError::NonUniform {
                file,
                row: k + 2,
                step_s: step,
                dt_s: dt,
            });
        }
    }
    Ok(dt)
}
