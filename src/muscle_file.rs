//! Muscle TOML files: the one format that `bpm design` exports for a candidate and that a spec's
//! `design.muscle` (and later the simulator and the calibration) read. It is the serde form of
//! [`Muscle`]: SI values with the unit in every key name (`fibre_length_m`, `fibre_modulus_pa`).
//! An optional `[wall]` section (a thick elastomer wall with embedded fibres, the `tube` family of
//! `bpm calibrate --family tube`, [`Wall`](crate::model::Wall)) selects the thick-tube terms of
//! the force-based model; a file without it is read and written exactly as before.

use crate::model::{ModelError, Muscle};
use std::path::Path;
use thiserror::Error;

/// Why a muscle file could not be used.
#[derive(Debug, Error)]
pub enum MuscleFileError {
    /// Unreadable file.
    #[error("{file}: cannot read: {reason}")]
    Unreadable {
        /// File name.
        file: String,
        /// Reason.
        reason: String,
    },
    /// Not valid muscle TOML.
    #[error("{file}:{line}:{column}: {message}")]
    Syntax {
        /// File name.
        file: String,
        /// Line.
        line: usize,
        /// Column.
        column: usize,
        /// What was wrong.
        message: String,
    },
    /// Parsed but physically invalid.
    #[error("{file}: {source}")]
    Invalid {
        /// File name.
        file: String,
        /// The model's complaint.
        source: ModelError,
    },
}

/// Parse a muscle from TOML text.
pub fn parse(file: &str, text: &str) -> Result<Muscle, MuscleFileError> {
    let m: Muscle = toml::from_str(text).map_err(|e| {
        let (line, column) = e
            .span()
            .map_or((0, 0), |s| crate::spec::line_col(text, s.start));
        MuscleFileError::Syntax {
            file: file.to_string(),
            line,
            column,
            message: e.message().trim().to_string(),
        }
    })?;
    m.validate_physical()
        .map_err(|source| MuscleFileError::Invalid {
            file: file.to_string(),
            source,
        })?;
    Ok(m)
}

/// Read a muscle TOML file.
pub fn load(path: &Path) -> Result<Muscle, MuscleFileError> {
    let file = path.display().to_string();
    let text = crate::input::read_text(path, crate::input::Kind::Muscle).map_err(|e| {
        MuscleFileError::Unreadable {
            file: file.clone(),
            reason: e,
        }
    })?;
    parse(&file, &text)
}

/// The TOML text of a muscle, with a comment header.
pub fn to_toml(m: &Muscle, header: &str) -> String {
    let body = toml::to_string(m).expect("a muscle serialises to TOML");
    let mut out = String::new();
    for line in header.lines() {
        out.push_str("# ");
        out.push_str(line);
        out.push('\n');
    }
    out.push_str(&body);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip() {
        let m = Muscle::doumit_pet(2.0, 0.019, 0.013, 0.02).unwrap();
        let text = to_toml(&m, "test muscle");
        let back = parse("t.toml", &text).unwrap();
        assert_eq!(m, back);
        assert!(!text.contains("[wall]"));
        // With a thick wall the section round-trips.
        let t = crate::calibrate::commercial_tube_start(0.25, 0.010, None).unwrap();
        let text = to_toml(&t, "tube");
        assert!(
            text.contains("[wall]") && text.contains("rest_length_m = 0.25"),
            "{text}"
        );
        assert_eq!(parse("t.toml", &text).unwrap(), t);
    }

    #[test]
    fn invalid_values_name_the_file_and_key() {
        let m = Muscle::doumit_pet(2.0, 0.019, 0.013, 0.02).unwrap();
        let text = to_toml(&m, "x").replace("turns = 2.0", "turns = -2.0");
        let e = parse("t.toml", &text).unwrap_err().to_string();
        assert!(e.contains("t.toml") && e.contains("braid.turns"), "{e}");
    }
}
