//! Quantities with units, at the edges of the program.
//!
//! Everything inside `bpm_design` computes in plain SI values (`f64` in metres, newtons,
//! pascals, ...). Units exist only where people type or read numbers: CLI flags, TOML specs,
//! reports. This module is that boundary:
//!
//! - [`parse_quantity`] turns text such as `"7 cm"` or `"200 kPa"` into an SI value. A unit is
//!   always required (a bare `"200"` is rejected, because a silent default unit is how a
//!   millimetre becomes a metre), units are case-sensitive (`mPa` and `MPa` differ by a factor of
//!   10⁹), and every error says which units are accepted and suggests the nearest one.
//! - [`format_si`] turns an SI value back into text in a readable display unit, with up to four
//!   significant digits, in a form that [`parse_quantity`] accepts again.
//!
//! Pressures are plain values here: whether a pressure is gauge or absolute is decided by the
//! caller (the model's convention), not by this module, so `"200 kPa"` is just 200 000 Pa.

use std::f64::consts::PI;
use std::fmt;

/// Significant digits written by [`format_si`].
const SIG_DIGITS: usize = 4;

/// The kind of a quantity: which units it accepts and which SI unit it is stored in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Dimension {
    /// SI unit: m.
    Length,
    /// SI unit: N.
    Force,
    /// SI unit: Pa (gauge or absolute is the caller's convention).
    Pressure,
    /// SI unit: N/m.
    Stiffness,
    /// SI unit: m³.
    Volume,
    /// SI unit: m².
    Area,
    /// SI unit: kg.
    Mass,
    /// SI unit: s.
    Time,
    /// SI unit: m/s.
    Velocity,
    /// A dimensionless fraction, always written in percent: `"10 %"` is 0.1.
    Ratio,
    /// SI unit: rad.
    Angle,
}

const DEG: f64 = PI / 180.0;
/// Pound-force per square inch in pascals (0.45359237 kg × 9.80665 m/s² / (0.0254 m)²).
const PSI: f64 = 6_894.757_293_168_361;

impl Dimension {
    /// Every dimension, in declaration order.
    pub const ALL: [Dimension; 11] = [
        Dimension::Length,
        Dimension::Force,
        Dimension::Pressure,
        Dimension::Stiffness,
        Dimension::Volume,
        Dimension::Area,
        Dimension::Mass,
        Dimension::Time,
        Dimension::Velocity,
        Dimension::Ratio,
        Dimension::Angle,
    ];

    /// Lower-case name used in messages: `"length"`, `"pressure"`, ...
    pub fn name(&self) -> &'static str {
        match self {
            Dimension::Length => "length",
            Dimension::Force => "force",
            Dimension::Pressure => "pressure",
            Dimension::Stiffness => "stiffness",
            Dimension::Volume => "volume",
            Dimension::Area => "area",
            Dimension::Mass => "mass",
            Dimension::Time => "time",
            Dimension::Velocity => "velocity",
            Dimension::Ratio => "ratio",
            Dimension::Angle => "angle",
        }
    }

    /// A typical value written with its unit, for error messages: `"7 cm"`, `"200 kPa"`, ...
    pub fn example(&self) -> &'static str {
        match self {
            Dimension::Length => "7 cm",
            Dimension::Force => "150 N",
            Dimension::Pressure => "200 kPa",
            Dimension::Stiffness => "2 kN/m",
            Dimension::Volume => "0.05 L",
            Dimension::Area => "0.5 cm2",
            Dimension::Mass => "20 g",
            Dimension::Time => "2 s",
            Dimension::Velocity => "5 cm/s",
            Dimension::Ratio => "10 %",
            Dimension::Angle => "25 deg",
        }
    }

    /// Accepted unit symbols with their factor to SI (SI value = number × factor).
    pub fn units(&self) -> &'static [(&'static str, f64)] {
        match self {
            Dimension::Length => &[("mm", 1e-3), ("cm", 1e-2), ("m", 1.0)],
            Dimension::Force => &[("N", 1.0), ("kN", 1e3)],
            Dimension::Pressure => &[
                ("Pa", 1.0),
                ("kPa", 1e3),
                ("MPa", 1e6),
                ("bar", 1e5),
                ("psi", PSI),
            ],
            Dimension::Stiffness => &[("N/m", 1.0), ("kN/m", 1e3), ("N/mm", 1e3)],
            Dimension::Volume => &[("L", 1e-3), ("cm3", 1e-6), ("m3", 1.0), ("mL", 1e-6)],
            Dimension::Area => &[("mm2", 1e-6), ("cm2", 1e-4), ("m2", 1.0)],
            Dimension::Mass => &[("g", 1e-3), ("kg", 1.0)],
            Dimension::Time => &[("ms", 1e-3), ("s", 1.0), ("min", 60.0)],
            Dimension::Velocity => &[("mm/s", 1e-3), ("cm/s", 1e-2), ("m/s", 1.0)],
            Dimension::Ratio => &[("%", 1e-2)],
            Dimension::Angle => &[("deg", DEG), ("°", DEG), ("rad", 1.0)],
        }
    }

    /// The unit [`format_si`] writes this dimension in, with its factor to SI.
    pub fn display_unit(&self) -> (&'static str, f64) {
        let symbol = match self {
            Dimension::Length => "cm",
            Dimension::Force => "N",
            Dimension::Pressure => "kPa",
            Dimension::Stiffness => "kN/m",
            Dimension::Volume => "L",
            Dimension::Area => "cm2",
            Dimension::Mass => "kg",
            Dimension::Time => "s",
            Dimension::Velocity => "cm/s",
            Dimension::Ratio => "%",
            Dimension::Angle => "deg",
        };
        (symbol, self.factor(symbol).expect("display unit is listed"))
    }

    fn factor(&self, symbol: &str) -> Option<f64> {
        self.units()
            .iter()
            .find(|(s, _)| *s == symbol)
            .map(|&(_, f)| f)
    }

    /// "a length", "an area", ...
    fn with_article(&self) -> String {
        let article = match self {
            Dimension::Area | Dimension::Angle => "an",
            _ => "a",
        };
        format!("{article} {}", self.name())
    }

    /// "Pa, kPa, MPa, bar, psi"
    fn accepted(&self) -> String {
        let symbols: Vec<&str> = self.units().iter().map(|&(s, _)| s).collect();
        symbols.join(", ")
    }
}

impl fmt::Display for Dimension {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Why a text could not be read as a quantity.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UnitError {
    /// The text is empty or only whitespace.
    #[error("empty value; write {} with its unit, e.g. \"{}\"", .dim.with_article(), .dim.example())]
    Empty { dim: Dimension },

    /// A number with no unit after it.
    #[error("\"{text}\" has no unit; write {} with its unit, e.g. \"{}\"", .dim.with_article(), .dim.example())]
    MissingUnit { text: String, dim: Dimension },

    /// The text does not start with a number.
    #[error("\"{text}\" is not a valid {dim}; write a number followed by its unit, e.g. \"{}\"", .dim.example())]
    InvalidNumber { text: String, dim: Dimension },

    /// NaN, infinity, or a value too large for an `f64`.
    #[error("\"{text}\" is not a finite number; write {} as a finite number with its unit, e.g. \"{}\"", .dim.with_article(), .dim.example())]
    NonFinite { text: String, dim: Dimension },

    /// A unit that no dimension knows (or not with this spelling).
    #[error("unknown unit \"{unit}\" for {}; {}accepted: {}", .dim.with_article(), did_you_mean(.suggestion), .dim.accepted())]
    UnknownUnit {
        unit: String,
        dim: Dimension,
        suggestion: Option<&'static str>,
    },

    /// A valid unit, but of another dimension (`"5 kPa"` where a length is expected).
    #[error("unit \"{unit}\" is for {}, but {} is expected here; accepted: {}", .found.with_article(), .expected.with_article(), .expected.accepted())]
    WrongDimension {
        unit: String,
        expected: Dimension,
        found: Dimension,
    },
}

fn did_you_mean(suggestion: &Option<&str>) -> String {
    match suggestion {
        Some(s) => format!("did you mean \"{s}\"? "),
        None => String::new(),
    }
}

/// Parses `"<number> <unit>"` (the space is optional) into the SI value of `dim`.
///
/// The number is a decimal literal with optional sign and exponent (`"-5 mm"`, `"1e3 Pa"`,
/// `"0.00258 cm2"`); the unit must be one of [`Dimension::units`], spelled exactly.
pub fn parse_quantity(text: &str, dim: Dimension) -> Result<f64, UnitError> {
    let text = text.trim();
    if text.is_empty() {
        return Err(UnitError::Empty { dim });
    }
    let end = number_prefix_len(text);
    if end == 0 {
        let unsigned = text.trim_start_matches(['+', '-']).to_ascii_lowercase();
        if unsigned.starts_with("nan") || unsigned.starts_with("inf") {
            return Err(UnitError::NonFinite {
                text: text.to_owned(),
                dim,
            });
        }
        return Err(UnitError::InvalidNumber {
            text: text.to_owned(),
            dim,
        });
    }
    let (number, rest) = text.split_at(end);
    let unit = rest.trim_start();
    if unit.is_empty() {
        return Err(UnitError::MissingUnit {
            text: text.to_owned(),
            dim,
        });
    }
    // "7,5 cm", "1_000 Pa", "1.2.3 m": the number itself is malformed, not the unit.
    if unit.starts_with(|c: char| c.is_ascii_digit() || ".,+-_".contains(c)) {
        return Err(UnitError::InvalidNumber {
            text: text.to_owned(),
            dim,
        });
    }
    let value: f64 = number.parse().map_err(|_| UnitError::InvalidNumber {
        text: text.to_owned(),
        dim,
    })?;
    let Some(factor) = dim.factor(unit) else {
        return Err(unit_error(unit, dim));
    };
    let si = value * factor;
    if !si.is_finite() {
        return Err(UnitError::NonFinite {
            text: text.to_owned(),
            dim,
        });
    }
    Ok(si)
}

/// Length in bytes of the decimal literal `[+-]? (d+ (. d*)? | . d+) ([eE] [+-]? d+)?` at the
/// start of `s`, or 0 if there is none.
fn number_prefix_len(s: &str) -> usize {
    let b = s.as_bytes();
    let digits = |mut i: usize| {
        while i < b.len() && b[i].is_ascii_digit() {
            i += 1;
        }
        i
    };
    let mut i = 0;
    if i < b.len() && (b[i] == b'+' || b[i] == b'-') {
        i += 1;
    }
    let int_end = digits(i);
    let mut mantissa_digits = int_end - i;
    i = int_end;
    if i < b.len() && b[i] == b'.' {
        let frac_end = digits(i + 1);
        mantissa_digits += frac_end - (i + 1);
        i = frac_end;
    }
    if mantissa_digits == 0 {
        return 0;
    }
    if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
        let mut j = i + 1;
        if j < b.len() && (b[j] == b'+' || b[j] == b'-') {
            j += 1;
        }
        let exp_end = digits(j);
        if exp_end > j {
            i = exp_end;
        }
    }
    i
}

fn unit_error(unit: &str, dim: Dimension) -> UnitError {
    if let Some(found) = Dimension::ALL
        .into_iter()
        .find(|d| *d != dim && d.factor(unit).is_some())
    {
        return UnitError::WrongDimension {
            unit: unit.to_owned(),
            expected: dim,
            found,
        };
    }
    UnitError::UnknownUnit {
        unit: unit.to_owned(),
        dim,
        suggestion: suggest(unit, dim),
    }
}

/// The accepted unit nearest to `unit`: same letters in another case, or else within edit
/// distance 2 (and closer than the length of `unit`, so `"x"` suggests nothing).
fn suggest(unit: &str, dim: Dimension) -> Option<&'static str> {
    let symbols = dim.units().iter().map(|&(s, _)| s);
    if let Some(s) = symbols
        .clone()
        .find(|s| s.to_lowercase() == unit.to_lowercase())
    {
        return Some(s);
    }
    let len = unit.chars().count();
    symbols
        .map(|s| (edit_distance(unit, s), s))
        .filter(|&(d, _)| d <= 2 && d < len)
        .min_by_key(|&(d, _)| d)
        .map(|(_, s)| s)
}

/// Levenshtein distance over chars.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = Vec::with_capacity(b.len() + 1);
        cur.push(i + 1);
        for (j, &cb) in b.iter().enumerate() {
            let substitute = prev[j] + usize::from(ca != cb);
            cur.push(substitute.min(prev[j + 1] + 1).min(cur[j] + 1));
        }
        prev = cur;
    }
    prev[b.len()]
}

/// Formats an SI value in the display unit of `dim` ([`Dimension::display_unit`]) with up to
/// four significant digits: `"7 cm"`, `"200 kPa"`, `"0.00258 cm2"`, `"1.5e-7 cm"`.
///
/// The result parses back with [`parse_quantity`] (to within the rounding), except for
/// non-finite values, which are written as `"NaN kPa"`, `"inf kPa"`.
pub fn format_si(value: f64, dim: Dimension) -> String {
    let (unit, factor) = dim.display_unit();
    format!("{} {unit}", format_number(value / factor))
}

/// Up to [`SIG_DIGITS`] significant digits, trailing zeros dropped; plain decimal notation for
/// magnitudes from 1e-4 to below 1e9, scientific notation outside.
fn format_number(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x == 0.0 {
        return "0".to_owned(); // also for -0.0
    }
    let sci = format!("{:.*e}", SIG_DIGITS - 1, x); // e.g. "2.580e-3"
    let (mantissa, exponent) = sci.split_once('e').expect("`{:e}` output has an exponent");
    let exponent: i32 = exponent.parse().expect("`{:e}` exponent is an integer");
    if (-4..9).contains(&exponent) {
        let rounded: f64 = sci.parse().expect("`{:e}` output parses");
        // Display gives the shortest text that round-trips, so at most SIG_DIGITS digits.
        format!("{rounded}")
    } else {
        let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
        format!("{mantissa}e{exponent}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    fn parse(text: &str, dim: Dimension) -> f64 {
        parse_quantity(text, dim).unwrap_or_else(|e| panic!("{text:?} as {dim}: {e}"))
    }

    fn err(text: &str, dim: Dimension) -> String {
        match parse_quantity(text, dim) {
            Ok(v) => panic!("{text:?} as {dim} parsed to {v}, expected an error"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn every_unit_converts_to_si() {
        use Dimension::*;
        let cases: &[(Dimension, &str, f64)] = &[
            (Length, "2.5 mm", 2.5e-3),
            (Length, "7 cm", 0.07),
            (Length, "1.2 m", 1.2),
            (Force, "150 N", 150.0),
            (Force, "1.5 kN", 1500.0),
            (Pressure, "101325 Pa", 101_325.0),
            (Pressure, "200 kPa", 200e3),
            (Pressure, "0.6 MPa", 0.6e6),
            (Pressure, "3 bar", 3e5),
            (Pressure, "1 psi", PSI),
            (Pressure, "50 psi", 344_737.864_658_418),
            (Stiffness, "500 N/m", 500.0),
            (Stiffness, "2 kN/m", 2000.0),
            (Stiffness, "3 N/mm", 3000.0),
            (Volume, "0.05 L", 5e-5),
            (Volume, "12 cm3", 1.2e-5),
            (Volume, "0.002 m3", 0.002),
            (Volume, "250 mL", 2.5e-4),
            (Area, "4 mm2", 4e-6),
            (Area, "0.00258 cm2", 2.58e-7),
            (Area, "0.01 m2", 0.01),
            (Mass, "20 g", 0.02),
            (Mass, "1.5 kg", 1.5),
            (Time, "250 ms", 0.25),
            (Time, "2 s", 2.0),
            (Time, "1.5 min", 90.0),
            (Velocity, "40 mm/s", 0.04),
            (Velocity, "5 cm/s", 0.05),
            (Velocity, "0.3 m/s", 0.3),
            (Ratio, "10 %", 0.1),
            (Ratio, "12.5%", 0.125),
            (Angle, "180 deg", PI),
            (Angle, "90°", PI / 2.0),
            (Angle, "90 °", PI / 2.0),
            (Angle, "0.5 rad", 0.5),
        ];
        for &(dim, text, expected) in cases {
            assert_relative_eq!(parse(text, dim), expected, max_relative = 1e-12);
        }
        // Every listed unit appears in the table above.
        for dim in Dimension::ALL {
            for (unit, _) in dim.units() {
                assert!(
                    cases.iter().any(|(d, t, _)| *d == dim
                        && t.trim_start_matches(|c: char| {
                            c.is_ascii_digit() || c == '.' || c == ' '
                        }) == *unit),
                    "unit {unit} of {dim} not tested"
                );
            }
        }
    }

    #[test]
    fn whitespace_sign_and_exponent() {
        let l = Dimension::Length;
        assert_relative_eq!(parse("7cm", l), 0.07);
        assert_relative_eq!(parse("7 cm", l), 0.07);
        assert_relative_eq!(parse("  7 \t cm  ", l), 0.07);
        assert_relative_eq!(parse("-5 mm", l), -5e-3);
        assert_relative_eq!(parse("+5 mm", l), 5e-3);
        assert_relative_eq!(parse(".5 m", l), 0.5);
        assert_relative_eq!(parse("5. m", l), 5.0);
        assert_relative_eq!(parse("1e3 Pa", Dimension::Pressure), 1e3);
        assert_relative_eq!(parse("1E3Pa", Dimension::Pressure), 1e3);
        assert_relative_eq!(parse("2.5e-1 kPa", Dimension::Pressure), 250.0);
        assert_relative_eq!(parse("1e+2 m", l), 100.0);
    }

    #[test]
    fn examples_parse_in_their_dimension() {
        for dim in Dimension::ALL {
            parse(dim.example(), dim);
        }
    }

    #[test]
    fn bare_number_is_rejected_with_an_example() {
        assert_eq!(
            err("200", Dimension::Pressure),
            "\"200\" has no unit; write a pressure with its unit, e.g. \"200 kPa\""
        );
        assert_eq!(
            err("0.1", Dimension::Ratio),
            "\"0.1\" has no unit; write a ratio with its unit, e.g. \"10 %\""
        );
        assert!(err(" 3 ", Dimension::Area).contains("write an area with its unit"));
    }

    #[test]
    fn unknown_unit_lists_accepted_and_suggests_nearest() {
        assert_eq!(
            err("200 kpa", Dimension::Pressure),
            "unknown unit \"kpa\" for a pressure; did you mean \"kPa\"? \
             accepted: Pa, kPa, MPa, bar, psi"
        );
        assert_eq!(
            err("7 furlong", Dimension::Length),
            "unknown unit \"furlong\" for a length; accepted: mm, cm, m"
        );
        let suggested = |text: &str, dim: Dimension| match parse_quantity(text, dim) {
            Err(UnitError::UnknownUnit { suggestion, .. }) => suggestion,
            other => panic!("{text:?}: expected UnknownUnit, got {other:?}"),
        };
        assert_eq!(suggested("2 sec", Dimension::Time), Some("s"));
        assert_eq!(suggested("5 mm/sec", Dimension::Velocity), Some("mm/s"));
        assert_eq!(suggested("1 l", Dimension::Volume), Some("L"));
        assert_eq!(suggested("1 ml", Dimension::Volume), Some("mL"));
        assert_eq!(suggested("2 kn/m", Dimension::Stiffness), Some("kN/m"));
        assert_eq!(suggested("3 degs", Dimension::Angle), Some("deg"));
        assert_eq!(suggested("3 x", Dimension::Length), None);
        assert_eq!(suggested("3 inch", Dimension::Length), None);
    }

    #[test]
    fn unit_of_another_dimension_is_named() {
        assert_eq!(
            err("5 kPa", Dimension::Length),
            "unit \"kPa\" is for a pressure, but a length is expected here; accepted: mm, cm, m"
        );
        assert!(matches!(
            parse_quantity("3 cm2", Dimension::Volume),
            Err(UnitError::WrongDimension {
                expected: Dimension::Volume,
                found: Dimension::Area,
                ..
            })
        ));
    }

    #[test]
    fn empty_and_malformed_numbers_are_rejected() {
        assert_eq!(
            err("", Dimension::Length),
            "empty value; write a length with its unit, e.g. \"7 cm\""
        );
        assert!(matches!(
            parse_quantity("   ", Dimension::Angle),
            Err(UnitError::Empty { .. })
        ));
        assert_eq!(
            err("cm", Dimension::Length),
            "\"cm\" is not a valid length; write a number followed by its unit, e.g. \"7 cm\""
        );
        for text in ["-", ".", "- 5 cm", "7,5 cm", "1_000 Pa", "1.2.3 m"] {
            assert!(
                matches!(
                    parse_quantity(text, Dimension::Length),
                    Err(UnitError::InvalidNumber { .. })
                ),
                "{text:?}"
            );
        }
    }

    #[test]
    fn non_finite_values_are_rejected() {
        for text in [
            "nan kPa",
            "NaN kPa",
            "inf kPa",
            "-inf kPa",
            "+Infinity kPa",
            "1e999 Pa",
            "1e308 MPa",
        ] {
            assert!(
                matches!(
                    parse_quantity(text, Dimension::Pressure),
                    Err(UnitError::NonFinite { .. })
                ),
                "{text:?}"
            );
        }
        assert_eq!(
            err("nan kPa", Dimension::Pressure),
            "\"nan kPa\" is not a finite number; write a pressure as a finite number with its \
             unit, e.g. \"200 kPa\""
        );
    }

    #[test]
    fn format_uses_display_units_and_four_digits() {
        assert_eq!(format_si(0.07, Dimension::Length), "7 cm");
        assert_eq!(format_si(200e3, Dimension::Pressure), "200 kPa");
        assert_eq!(format_si(2.58e-7, Dimension::Area), "0.00258 cm2");
        assert_eq!(format_si(123.456, Dimension::Force), "123.5 N");
        assert_eq!(format_si(2000.0, Dimension::Stiffness), "2 kN/m");
        assert_eq!(format_si(5e-5, Dimension::Volume), "0.05 L");
        assert_eq!(format_si(0.02, Dimension::Mass), "0.02 kg");
        assert_eq!(format_si(90.0, Dimension::Time), "90 s");
        assert_eq!(format_si(0.05, Dimension::Velocity), "5 cm/s");
        assert_eq!(format_si(0.1, Dimension::Ratio), "10 %");
        assert_eq!(format_si(PI / 2.0, Dimension::Angle), "90 deg");
        assert_eq!(format_si(-0.0123456, Dimension::Length), "-1.235 cm");
        assert_eq!(format_si(0.0, Dimension::Length), "0 cm");
        assert_eq!(format_si(-0.0, Dimension::Length), "0 cm");
        assert_eq!(format_si(9.99996, Dimension::Force), "10 N");
        assert_eq!(format_si(123_456_789.0, Dimension::Force), "123500000 N");
        assert_eq!(format_si(1.5e-9, Dimension::Length), "1.5e-7 cm");
        assert_eq!(format_si(4.2e12, Dimension::Force), "4.2e12 N");
    }

    #[test]
    fn format_round_trips_through_parse() {
        let values = [
            0.0, 1.0, -1.0, 0.07, 2.58e-7, 123.456, 1e-9, 3.3e11, -4.2e-5, 6.02e23, 1e-300,
        ];
        for dim in Dimension::ALL {
            for v in values {
                let text = format_si(v, dim);
                assert_relative_eq!(parse(&text, dim), v, max_relative = 5e-4);
            }
        }
    }

    proptest! {
        #[test]
        fn any_finite_value_in_any_unit_parses_back(
            v in prop::num::f64::NORMAL | prop::num::f64::ZERO | prop::num::f64::SUBNORMAL,
            spaced in any::<bool>(),
        ) {
            prop_assume!(v.abs() < 1e300); // keep v × factor finite
            for dim in Dimension::ALL {
                for &(unit, factor) in dim.units() {
                    let text = if spaced { format!("{v} {unit}") } else { format!("{v}{unit}") };
                    let parsed = parse_quantity(&text, dim);
                    prop_assert_eq!(parsed, Ok(v * factor), "{}", text);
                }
            }
        }

        #[test]
        fn format_si_round_trips(v in -1e15f64..1e15, dim_index in 0..Dimension::ALL.len()) {
            let dim = Dimension::ALL[dim_index];
            let text = format_si(v, dim);
            let parsed = parse_quantity(&text, dim).map_err(|e| TestCaseError::fail(e.to_string()))?;
            prop_assert!((parsed - v).abs() <= 5e-4 * v.abs(), "{} -> {} -> {}", v, text, parsed);
        }
    }
}
