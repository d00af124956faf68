//! The raw TOML structure of a spec, before units and ranges are checked.

use super::{SpecError, line_col};
use serde::Deserialize;
use toml::Spanned;

type Sv = Spanned<toml::Value>;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct De {
    name: Spanned<String>,
    mode: Option<Spanned<String>>,
    requirement: Spanned<RawRequirement>,
    #[serde(default)]
    design: RawDesign,
    #[serde(default)]
    limits: RawLimits,
    sweep: Spanned<RawSweep>,
    #[serde(default)]
    rank: RawRank,
    #[serde(default)]
    output: RawOutput,
    speed: Option<Spanned<RawSpeed>>,
}

/// A spec as read, with the spans of its values.
#[derive(Debug)]
pub struct RawSpec {
    pub(super) name: Spanned<String>,
    pub(super) mode: Option<Spanned<String>>,
    pub(super) requirement: RawRequirement,
    pub(super) requirement_span: std::ops::Range<usize>,
    pub(super) design: RawDesign,
    pub(super) limits: RawLimits,
    pub(super) sweep: RawSweep,
    pub(super) sweep_span: std::ops::Range<usize>,
    pub(super) rank: RawRank,
    pub(super) output: RawOutput,
    pub(super) speed: Option<Spanned<RawSpeed>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawRequirement {
    pub force: Option<Sv>,
    pub stroke: Option<Sv>,
    pub stiffness: Option<Sv>,
    pub stiffness_tolerance: Option<Sv>,
    pub confidence: Option<Sv>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawDesign {
    pub criterion: Option<Spanned<String>>,
    pub muscle: Option<Spanned<String>>,
    pub rest_angle: Option<Sv>,
    pub polytropic_index: Option<Sv>,
    pub physics: Option<Spanned<String>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawLimits {
    pub max_pressure: Option<Sv>,
    pub max_length: Option<Sv>,
    pub max_diameter: Option<Sv>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSweep {
    pub d_o: Option<Sv>,
    pub n: Option<Sv>,
    pub pressure: Option<Sv>,
    pub fixture_ratio: Option<Sv>,
    pub operating_angle: Option<Sv>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawRank {
    pub objective: Option<Spanned<String>>,
    pub weights: Option<Sv>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSpeed {
    pub min_velocity: Option<Sv>,
    pub max_stroke_time: Option<Sv>,
    pub inlet_area: Option<Sv>,
    pub area_basis: Option<Spanned<String>>,
    pub supply: Option<Sv>,
    pub shortlist: Option<Sv>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawOutput {
    pub top: Option<Sv>,
    pub export: Option<Sv>,
}

/// Levenshtein distance, for "did you mean" hints.
fn distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, &cb) in b.iter().enumerate() {
            cur[j + 1] = (prev[j] + usize::from(ca != cb))
                .min(prev[j + 1] + 1)
                .min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// `"; did you mean \"x\"?"` for the nearest of `options` within a few edits, else `""`.
pub(super) fn nearest(word: &str, options: &[&str]) -> String {
    options
        .iter()
        .map(|o| (distance(word, o), *o))
        .filter(|(d, o)| *d <= 3.max(o.len() / 3) && *d < o.len())
        .min()
        .map_or(String::new(), |(_, o)| format!("; did you mean \"{o}\"?"))
}

/// Parse the TOML structure; errors carry line and column and suggest the nearest key.
pub(super) fn parse_raw(file: &str, text: &str) -> Result<RawSpec, SpecError> {
    let de: De = toml::from_str(text).map_err(|e| {
        let (line, column) = e.span().map_or((0, 0), |s| line_col(text, s.start));
        let msg = e.message().trim().to_string();
        SpecError {
            file: file.to_string(),
            line,
            column,
            message: improve(&msg),
        }
    })?;
    Ok(RawSpec {
        name: de.name,
        mode: de.mode,
        requirement_span: de.requirement.span(),
        requirement: de.requirement.into_inner(),
        design: de.design,
        limits: de.limits,
        sweep_span: de.sweep.span(),
        sweep: de.sweep.into_inner(),
        rank: de.rank,
        output: de.output,
        speed: de.speed,
    })
}

/// Add a "did you mean" to serde's unknown-field message.
fn improve(msg: &str) -> String {
    let Some(rest) = msg.strip_prefix("unknown field `") else {
        if msg.contains("string values must be quoted") {
            return format!("{msg} (a key needs a value, e.g. force = \"225 N\")");
        }
        return msg.to_string();
    };
    let Some((field, tail)) = rest.split_once('`') else {
        return msg.to_string();
    };
    let options: Vec<&str> = tail.split('`').skip(1).step_by(2).collect();
    format!(
        "unknown key \"{field}\"{}; valid keys here: {}",
        nearest(field, &options),
        options.join(", ")
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_suggests_close_keys_only() {
        assert_eq!(
            nearest("stroek", &["force", "stroke"]),
            "; did you mean \"stroke\"?"
        );
        assert_eq!(nearest("zzzzzzzz", &["force", "stroke"]), "");
    }
}
