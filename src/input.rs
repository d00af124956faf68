//! How the files a user names are read: whole, but never more than a generous limit per kind of
//! file, so that a wrong path (`--muscle /dev/zero`, a 20 GB log given as a spec) is refused with
//! a message instead of taking all memory.
//!
//! The limit is checked twice: on the size the file system reports (a regular file larger than
//! the limit is refused before a byte is read), and on the bytes actually read, through a reader
//! that stops one byte past the limit (a device or a pipe that never ends is refused too).

use std::io::Read;
use std::path::Path;

/// The kinds of input file, each with its limit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A design spec (TOML): a few kB; 1 MiB leaves a thousandfold margin.
    Spec,
    /// A muscle file (TOML) as `bpm design` and `bpm calibrate` write it: under 2 kB.
    Muscle,
    /// A small JSON file a user names (a plant, a gains file): under 2 kB as bpm writes them.
    Json,
    /// The `sweep-state.json` of a `bpm design --shard` folder, which `bpm merge` reads: about
    /// 70 kB for the specs of this project, growing with the number of candidates kept.
    State,
    /// A measurement CSV (`calibrate --data`, `identify --data`, `validate`): the thesis tables
    /// are a few kB; 64 MiB is about 1.5 million rows of 40 characters, over four hours of a
    /// test logged at 100 Hz.
    Csv,
}

/// 1 MiB, for TOML specs.
pub const SPEC_LIMIT: u64 = 1 << 20;
/// 1 MiB, for muscle files.
pub const MUSCLE_LIMIT: u64 = 1 << 20;
/// 1 MiB, for the small JSON files a user names (plants, gains).
pub const JSON_LIMIT: u64 = 1 << 20;
/// 256 MiB, for a shard's `sweep-state.json`.
pub const STATE_LIMIT: u64 = 256 << 20;
/// 64 MiB, for measurement CSV files.
pub const CSV_LIMIT: u64 = 64 << 20;

impl Kind {
    /// The most bytes a file of this kind may hold.
    pub fn limit(self) -> u64 {
        match self {
            Kind::Spec => SPEC_LIMIT,
            Kind::Muscle => MUSCLE_LIMIT,
            Kind::Json => JSON_LIMIT,
            Kind::State => STATE_LIMIT,
            Kind::Csv => CSV_LIMIT,
        }
    }

    fn what(self) -> &'static str {
        match self {
            Kind::Spec => "a TOML spec",
            Kind::Muscle => "a muscle file",
            Kind::Json => "a JSON input",
            Kind::State => "a shard's state file",
            Kind::Csv => "a CSV file",
        }
    }
}

/// A size in bytes as people read it: `64 MiB`, `1.5 GiB`, `812 bytes`.
pub fn size_text(bytes: u64) -> String {
    const UNITS: [&str; 4] = ["KiB", "MiB", "GiB", "TiB"];
    if bytes < 1024 {
        return format!("{bytes} bytes");
    }
    let mut v = bytes as f64 / 1024.0;
    let mut u = 0;
    while v >= 1024.0 && u + 1 < UNITS.len() {
        v /= 1024.0;
        u += 1;
    }
    if v.fract() == 0.0 {
        format!("{v:.0} {}", UNITS[u])
    } else {
        format!("{v:.1} {}", UNITS[u])
    }
}

/// Read the whole text of `path`, a file of `kind`, refusing one larger than the kind's limit.
/// The error is the reason only (the caller names the file and the flag): e.g. "it holds 2 GiB,
/// over the limit of 1 MiB for a muscle file; …".
pub fn read_text(path: &Path, kind: Kind) -> Result<String, String> {
    let limit = kind.limit();
    let over = |size: String| {
        format!(
            "it holds {size}, over the limit of {} for {}; check that this is the file you \
             meant{}",
            size_text(limit),
            kind.what(),
            match kind {
                Kind::Csv => ", or split the measurements into several files",
                _ => "",
            }
        )
    };
    let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    if let Ok(m) = file.metadata()
        && m.is_file()
        && m.len() > limit
    {
        return Err(over(size_text(m.len())));
    }
    let mut bytes = Vec::new();
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| e.to_string())?;
    if bytes.len() as u64 > limit {
        return Err(over(format!("more than {}", size_text(limit))));
    }
    String::from_utf8(bytes).map_err(|e| {
        format!(
            "it is not UTF-8 text (byte {} is not valid UTF-8); save it as UTF-8 text",
            e.utf8_error().valid_up_to() + 1
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_read_as_people_write_them() {
        assert_eq!(size_text(812), "812 bytes");
        assert_eq!(size_text(CSV_LIMIT), "64 MiB");
        assert_eq!(size_text(3 << 29), "1.5 GiB");
    }

    #[cfg(unix)]
    #[test]
    fn an_endless_device_is_refused() {
        let e = read_text(Path::new("/dev/zero"), Kind::Muscle).unwrap_err();
        assert!(e.contains("more than 1 MiB"), "{e}");
    }
}
