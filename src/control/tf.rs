//! The plant: a continuous transfer function G(s) = N(s) / D(s) from the valve command to the
//! contraction, written as text (`"14998.601/(s^2+1.499s+0.5)"`, thesis 9-2) or read from the
//! JSON that `bpm identify --format json` writes (its `transfer_function.numerator` /
//! `.denominator`, descending powers of s, time in s).
//!
//! Why apart: every design and analysis starts from a validated plant. A plant is accepted only
//! when the root-locus design of chapter 9 applies to it: finite coefficients, strictly proper
//! (deg N < deg D: the PID's derivative on a biproper plant would make the loop improper), and
//! stable (every pole with Re s < 0: the thesis designs around a stable open loop, 9.1, and the
//! identified ARX models it uses are stable).

use super::poly::{self, Complex};
use thiserror::Error;

/// Why a plant is refused. Messages name the plant and say what would be right.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PlantError {
    /// The text is not a transfer function.
    #[error(
        "plant \"{text}\": {why}; write it as numerator/denominator in s, e.g. \
         \"14998.601/(s^2+1.499s+0.5)\" or \"-7748.59/(s^3+2.2s^2+1.5375s+0.3375)\", or give a \
         JSON file written by `bpm identify --format json`"
    )]
    Syntax {
        /// The plant as given.
        text: String,
        /// What is wrong.
        why: String,
    },
    /// More zeros than poles, or as many.
    #[error(
        "plant {plant}: the numerator has degree {num} and the denominator {den}: the plant must \
         be strictly proper (fewer zeros than poles) for a PID loop to be proper"
    )]
    NotProper {
        /// The plant.
        plant: String,
        /// Degree of N.
        num: usize,
        /// Degree of D.
        den: usize,
    },
    /// A pole at or right of the imaginary axis.
    #[error(
        "plant {plant} is not stable: pole(s) {poles} have Re s ≥ 0; the design of thesis \
         chapter 9 starts from a stable open loop (identify around a steady operating point)"
    )]
    Unstable {
        /// The plant.
        plant: String,
        /// The offending poles, as text.
        poles: String,
    },
    /// The file cannot be read as `bpm identify` JSON.
    #[error("{file}: {why}; give the JSON that `bpm identify --format json` writes")]
    File {
        /// The file.
        file: String,
        /// What is wrong.
        why: String,
    },
}

/// The highest degree of a plant's numerator or denominator. The identified plants of thesis
/// chapter 9 are of degree 2 and 3; root finding and the root locus cost grows with the square of
/// the degree, and beyond about 20 the roots of a polynomial in floating point are no longer
/// trustworthy anyway. The text form and the JSON form share it.
pub const MAX_DEGREE: usize = 20;

/// A validated plant G(s) = N(s)/D(s), D monic. Input and output units are the caller's (for
/// `bpm control simulate` the valve opening, 0…1, and the contraction in m).
#[derive(Clone, Debug, PartialEq)]
pub struct Plant {
    /// Numerator, descending powers of s.
    pub num: Vec<f64>,
    /// Denominator, descending powers of s, leading coefficient 1.
    pub den: Vec<f64>,
}

impl Plant {
    /// Validate N/D: finite, strictly proper, stable; D is made monic.
    pub fn new(num: &[f64], den: &[f64]) -> Result<Plant, PlantError> {
        if let Some(n) = [num.len(), den.len()]
            .into_iter()
            .find(|n| *n > MAX_DEGREE + 1)
        {
            return Err(PlantError::Syntax {
                text: format!("a polynomial of {n} coefficients"),
                why: format!(
                    "the degree is {}, above the limit of {MAX_DEGREE} (the plants of thesis \
                     chapter 9 are of degree 2 and 3)",
                    n - 1
                ),
            });
        }
        let (num, den) = (poly::trim(num), poly::trim(den));
        let text = format_tf(&num, &den);
        if num.iter().chain(&den).any(|c| !c.is_finite()) || den[0] == 0.0 {
            return Err(PlantError::Syntax {
                text,
                why: "coefficients must be finite and the denominator not zero".into(),
            });
        }
        if num.iter().all(|c| *c == 0.0) {
            return Err(PlantError::Syntax {
                text,
                why: "the numerator is zero (no input reaches the output)".into(),
            });
        }
        let (dn, dd) = (poly::degree(&num), poly::degree(&den));
        if dn >= dd {
            return Err(PlantError::NotProper {
                plant: text,
                num: dn,
                den: dd,
            });
        }
        let lead = den[0];
        let plant = Plant {
            num: num.iter().map(|c| c / lead).collect(),
            den: den.iter().map(|c| c / lead).collect(),
        };
        let poles = plant.poles();
        let bad: Vec<String> = poles
            .iter()
            .filter(|p| p.re >= 0.0)
            .map(|p| complex_text(*p))
            .collect();
        if !bad.is_empty() {
            return Err(PlantError::Unstable {
                plant: text,
                poles: bad.join(", "),
            });
        }
        Ok(plant)
    }

    /// Parse `"N/D"` (see the module documentation).
    pub fn parse(text: &str) -> Result<Plant, PlantError> {
        let err = |why: &str| PlantError::Syntax {
            text: text.to_string(),
            why: why.to_string(),
        };
        let t: String = text.chars().filter(|c| !c.is_whitespace()).collect();
        let t = t.replace('−', "-");
        let (n, d) = split_ratio(&t).ok_or_else(|| err("there is no top-level '/'"))?;
        let num = parse_poly(n).map_err(|w| err(&format!("numerator: {w}")))?;
        let den = parse_poly(d).map_err(|w| err(&format!("denominator: {w}")))?;
        Plant::new(&num, &den)
    }

    /// Read the `transfer_function` of a `bpm identify --format json` report.
    pub fn from_identify_json(file: &str, text: &str) -> Result<Plant, PlantError> {
        let err = |why: String| PlantError::File {
            file: file.to_string(),
            why,
        };
        let v: serde_json::Value =
            serde_json::from_str(text).map_err(|e| err(format!("not JSON: {e}")))?;
        let tf = v
            .get("transfer_function")
            .ok_or_else(|| err("no key \"transfer_function\"".into()))?;
        let coeffs = |key: &str| -> Result<Vec<f64>, PlantError> {
            let a = tf
                .get(key)
                .and_then(|x| x.as_array())
                .ok_or_else(|| err(format!("no array \"transfer_function.{key}\"")))?;
            if a.len() > MAX_DEGREE + 1 {
                return Err(err(format!(
                    "\"transfer_function.{key}\" has {} coefficients (degree {}), above the limit \
                     of degree {MAX_DEGREE}; the plants of thesis chapter 9 are of degree 2 and 3, \
                     e.g. \"denominator\": [1, 1.499, 0.5]",
                    a.len(),
                    a.len() - 1
                )));
            }
            a.iter()
                .map(|x| {
                    x.as_f64()
                        .ok_or_else(|| err(format!("\"transfer_function.{key}\" holds {x}")))
                })
                .collect()
        };
        let (num, den) = (coeffs("numerator")?, coeffs("denominator")?);
        if num.is_empty() || den.is_empty() {
            return Err(err("an empty numerator or denominator".into()));
        }
        Plant::new(&num, &den)
    }

    /// G(s) at a complex s.
    pub fn at(&self, s: Complex) -> Complex {
        poly::eval(&self.num, s).over(poly::eval(&self.den, s))
    }

    /// Poles (roots of D), sorted by real part.
    pub fn poles(&self) -> Vec<Complex> {
        poly::roots(&self.den).unwrap_or_default()
    }

    /// Static gain N(0)/D(0) (output unit per input unit).
    pub fn dc_gain(&self) -> f64 {
        self.num.last().copied().unwrap_or(0.0) / self.den.last().copied().unwrap_or(1.0)
    }
}

impl std::fmt::Display for Plant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&format_tf(&self.num, &self.den))
    }
}

/// "a + b j" with four significant digits.
pub fn complex_text(z: Complex) -> String {
    if z.im == 0.0 {
        format!("{:.4}", z.re)
    } else {
        let sign = if z.im < 0.0 { '-' } else { '+' };
        format!("{:.4} {sign} {:.4}j", z.re, z.im.abs())
    }
}

fn poly_text(p: &[f64]) -> String {
    let deg = p.len() - 1;
    let mut s = String::new();
    for (i, c) in p.iter().enumerate() {
        let k = deg - i;
        if *c == 0.0 && p.len() > 1 {
            continue;
        }
        let var = match k {
            0 => String::new(),
            1 => "s".into(),
            _ => format!("s^{k}"),
        };
        let mag = if (c.abs() - 1.0).abs() < 1e-15 && k > 0 {
            String::new()
        } else {
            format!("{}", c.abs())
        };
        if s.is_empty() {
            s = format!("{}{mag}{var}", if *c < 0.0 { "-" } else { "" });
        } else {
            s += &format!("{}{mag}{var}", if *c < 0.0 { "-" } else { "+" });
        }
    }
    if s.is_empty() { "0".into() } else { s }
}

fn format_tf(num: &[f64], den: &[f64]) -> String {
    format!("({})/({})", poly_text(num), poly_text(den))
}

/// Split at the one '/' outside parentheses.
fn split_ratio(t: &str) -> Option<(&str, &str)> {
    let mut depth = 0i32;
    let mut at = None;
    for (i, c) in t.char_indices() {
        match c {
            '(' => depth += 1,
            ')' => depth -= 1,
            '/' if depth == 0 => {
                if at.is_some() {
                    return None;
                }
                at = Some(i);
            }
            _ => {}
        }
    }
    at.map(|i| (&t[..i], &t[i + 1..]))
}

/// A polynomial in s: terms `[±][coef][*]s[^k]` or `[±]coef`, optionally in parentheses (with an
/// optional sign before them).
fn parse_poly(t: &str) -> Result<Vec<f64>, String> {
    let (sign, body) = match t.strip_prefix('-') {
        Some(rest) if rest.starts_with('(') => (-1.0, rest),
        _ => (
            1.0,
            t.strip_prefix('+')
                .filter(|r| r.starts_with('('))
                .unwrap_or(t),
        ),
    };
    let body = match body.strip_prefix('(') {
        Some(inner) => inner
            .strip_suffix(')')
            .ok_or_else(|| "unbalanced parentheses".to_string())?,
        None => body,
    };
    if body.is_empty() {
        return Err("empty".into());
    }
    if body.contains(['(', ')']) {
        return Err("nested parentheses (multiply the factors out)".into());
    }
    // Split into signed terms; a sign right after 'e' belongs to an exponent.
    let mut terms = Vec::new();
    let mut start = 0;
    let b = body.as_bytes();
    for i in 1..b.len() {
        if (b[i] == b'+' || b[i] == b'-') && !matches!(b[i - 1], b'e' | b'E' | b'^') {
            terms.push(&body[start..i]);
            start = i;
        }
    }
    terms.push(&body[start..]);
    let mut coeffs: Vec<f64> = Vec::new();
    for term in terms {
        let (c, k) = parse_term(term)?;
        if k > MAX_DEGREE {
            return Err(format!("the power s^{k} is above {MAX_DEGREE}"));
        }
        if coeffs.len() <= k {
            coeffs.resize(k + 1, 0.0);
        }
        coeffs[k] += c;
    }
    coeffs.reverse();
    Ok(coeffs.into_iter().map(|c| sign * c).collect())
}

fn parse_term(term: &str) -> Result<(f64, usize), String> {
    let (sign, t) = match term.as_bytes().first() {
        Some(b'-') => (-1.0, &term[1..]),
        Some(b'+') => (1.0, &term[1..]),
        _ => (1.0, term),
    };
    let Some(pos) = t.find('s') else {
        let c: f64 = t
            .parse()
            .map_err(|_| format!("\"{term}\" is not a number or a term in s"))?;
        return Ok((sign * c, 0));
    };
    let coef = t[..pos].trim_end_matches('*');
    let c: f64 = if coef.is_empty() {
        1.0
    } else {
        coef.parse()
            .map_err(|_| format!("\"{term}\": \"{coef}\" is not a number"))?
    };
    let rest = &t[pos + 1..];
    let k = if rest.is_empty() {
        1
    } else {
        rest.strip_prefix('^')
            .and_then(|p| p.parse::<usize>().ok())
            .ok_or_else(|| format!("\"{term}\": after s comes ^ and a whole power, e.g. s^2"))?
    };
    Ok((sign * c, k))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_thesis_plants_parse() {
        let g = Plant::parse("14998.601/(s^2+1.499s+0.5)").unwrap();
        assert_eq!(g.num, vec![14998.601]);
        assert_eq!(g.den, vec![1.0, 1.499, 0.5]);
        let g = Plant::parse("-7748.590/(s^3 + 2.2000s^2 + 1.5375s + 0.3375)").unwrap();
        assert_eq!(g.num, vec![-7748.59]);
        assert_eq!(g.den, vec![1.0, 2.2, 1.5375, 0.3375]);
        let g = Plant::parse("-(2*s+1e-1)/(2s^2+6s+4)").unwrap();
        assert_eq!(g.num, vec![-1.0, -0.05]);
        assert_eq!(g.den, vec![1.0, 3.0, 2.0]);
        assert!((g.dc_gain() + 0.025).abs() < 1e-15);
    }

    #[test]
    fn bad_plants_are_refused_with_the_reason() {
        let e = Plant::parse("s^2/(s+1)").unwrap_err();
        assert!(
            matches!(e, PlantError::NotProper { num: 2, den: 1, .. }),
            "{e}"
        );
        let e = Plant::parse("(s+1)/(s+2)").unwrap_err();
        assert!(matches!(e, PlantError::NotProper { .. }));
        let e = Plant::parse("1/(s^2-1)").unwrap_err();
        assert!(e.to_string().contains("not stable"), "{e}");
        assert!(e.to_string().contains("1.0000"), "{e}");
        let e = Plant::parse("1/(s^2+s)").unwrap_err();
        assert!(matches!(e, PlantError::Unstable { .. }));
        for bad in [
            "1/",
            "x/(s+1)",
            "1/(s^2.5+1)",
            "1/(s+1)/(s+2)",
            "1/((s+1)(s+2))",
        ] {
            assert!(
                matches!(Plant::parse(bad), Err(PlantError::Syntax { .. })),
                "{bad}"
            );
        }
    }

    #[test]
    fn identify_json() {
        let j = r#"{"transfer_function": {"text": "x", "numerator": [0.2, 0.1],
                    "denominator": [1.0, 1.5, 0.5]}}"#;
        let g = Plant::from_identify_json("m.json", j).unwrap();
        assert_eq!(g.num, vec![0.2, 0.1]);
        let e = Plant::from_identify_json("m.json", "{}").unwrap_err();
        assert!(e.to_string().starts_with("m.json: no key"), "{e}");
    }
}
