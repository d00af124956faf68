//! Requirement specs: the TOML a designer writes, validated into a typed [`DesignSpec`].
//!
//! Parsing happens in two steps, as ripgrep does with its flags: serde reads the raw TOML
//! (structure, unknown keys, types), then the section validators (`validate.rs`) turn every value
//! with a unit into SI and check ranges and mode-specific keys. Every error carries the file, line and column of the
//! offending value and an example of a right one; unknown keys suggest the nearest valid key.
//!
//! Pressures in specs are gauge (what a regulator shows). Every dimensional value is a string with
//! its unit ("7 cm", "225 N", "200 kPa"); a bare number for a dimensional key is an error.
//!
//! This file holds the typed spec, the entry points and the readers of single values (a quantity,
//! a plain number, a count, a sweep axis); `raw.rs` holds the TOML structure and `validate.rs` the
//! section validators, one helper per spec section, called in a fixed order.

mod raw;
mod validate;

pub use crate::model::family::MuscleFamily;
use crate::model::force::Motion;
use crate::units::{Dimension, format_si, parse_quantity};
use std::path::Path;
use thiserror::Error;
use toml::Spanned;

pub use raw::RawSpec;

/// A spec error: where it is, what is wrong, and what would be right.
#[derive(Debug, Error, Clone, PartialEq)]
#[error("{file}:{line}:{column}: {message}")]
pub struct SpecError {
    /// Spec file name (or "built-in").
    pub file: String,
    /// 1-based line of the offending value (0 when unknown).
    pub line: usize,
    /// 1-based column.
    pub column: usize,
    /// What was wrong, with the key and an example.
    pub message: String,
}

/// What the muscle must do.
#[derive(Clone, Debug, PartialEq)]
pub enum Mode {
    /// Pull `force_n` over a stroke of `stroke_m` (thesis 6.1).
    Concentric {
        /// Required force, N.
        force_n: f64,
        /// Required contraction, m.
        stroke_m: f64,
    },
    /// Hold `force_n` with stiffness `stiffness_n_per_m` ± `tolerance` after being charged and
    /// sealed (thesis 6.2).
    Isometric {
        /// Required force, N.
        force_n: f64,
        /// Required stiffness, N/m.
        stiffness_n_per_m: f64,
        /// Allowed relative deviation of the stiffness (0.1 = ±10 %).
        tolerance: f64,
    },
}

impl Mode {
    /// `"concentric"` or `"isometric"`.
    pub fn name(&self) -> &'static str {
        match self {
            Mode::Concentric { .. } => "concentric",
            Mode::Isometric { .. } => "isometric",
        }
    }
    /// Required force, N.
    pub fn force_n(&self) -> f64 {
        match self {
            Mode::Concentric { force_n, .. } | Mode::Isometric { force_n, .. } => *force_n,
        }
    }
}

/// How the stroke and the force of a concentric candidate are judged.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Criterion {
    /// Thesis chapter 6: force at θ = 30°, stroke from 20° to 40°.
    Thesis,
    /// The required force over the whole stroke, starting from the rest angle (rad).
    FullStroke {
        /// Braid angle at rest, rad.
        rest_angle: f64,
    },
}

/// Which equations judge the candidates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Physics {
    /// This tool's validated models: the force-based model with its corrections, the frustum gas
    /// volume at absolute pressure, the full-model stiffness (see `bpm validate`).
    #[default]
    Validated,
    /// The thesis's chapter-5/6 equations as printed ([`crate::model::thesis`]): (5-16) with the
    /// printed projection and cone terms, (5-45) with gauge pressure, the sealed charge's gas law
    /// in gauge pressure on the cylinder's volume, adiabatic gas (n_g = 1.4 unless the spec says
    /// otherwise), the thesis criterion in concentric mode. For reproducing the thesis's charts.
    Thesis,
}

impl Physics {
    /// The name as written in a spec.
    pub fn as_str(self) -> &'static str {
        match self {
            Physics::Validated => "validated",
            Physics::Thesis => "thesis",
        }
    }
}

/// The polytropic index `physics = "thesis"` defaults to: 1.4, adiabatic, as (5-45) and the
/// thesis's 6.2 example take it (its 125 kPa charge at 35° reaches 255 kPa gauge at 25° with 1.4
/// on the cylinder's volume, the "does not exceed the design pressure of 250 kPa" of 6.2).
pub const THESIS_POLYTROPIC_INDEX: f64 = 1.4;

/// Thesis 6.1 angles (rad): rest, force and contracted.
pub const THESIS_ANGLES: (f64, f64, f64) = (
    20.0 * std::f64::consts::PI / 180.0,
    30.0 * std::f64::consts::PI / 180.0,
    40.0 * std::f64::consts::PI / 180.0,
);

/// The isometric design's charge angle, rad (thesis 6.2: charged at 35°, then sealed).
pub const CHARGE_ANGLE: f64 = 35.0 * std::f64::consts::PI / 180.0;

/// The ranking objective; lower scores rank first.
#[derive(Clone, Debug, PartialEq)]
pub enum Objective {
    /// Free air used per stroke (concentric).
    AirPerStroke,
    /// Operating (charge) pressure.
    Pressure,
    /// Rest length.
    Length,
    /// Largest diameter.
    Diameter,
    /// Smallest relative margin over the requirements, maximised.
    Margin,
    /// Weighted sum of the metrics divided by their scales (see `sweep::rank`).
    Weights(Vec<(Objective, f64)>),
}

impl Objective {
    /// Name as written in a spec.
    pub fn name(&self) -> &'static str {
        match self {
            Objective::AirPerStroke => "air_per_stroke",
            Objective::Pressure => "pressure",
            Objective::Length => "length",
            Objective::Diameter => "diameter",
            Objective::Margin => "margin",
            Objective::Weights(_) => "weights",
        }
    }
    const SIMPLE: [&'static str; 5] =
        ["air_per_stroke", "pressure", "length", "diameter", "margin"];
    fn parse(s: &str) -> Option<Objective> {
        Some(match s {
            "air_per_stroke" => Objective::AirPerStroke,
            "pressure" => Objective::Pressure,
            "length" => Objective::Length,
            "diameter" => Objective::Diameter,
            "margin" => Objective::Margin,
            _ => return None,
        })
    }
}

/// Design limits. Pressure gauge, Pa; lengths m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Largest allowed gauge pressure, Pa (infinite when not set).
    pub max_pressure_pa: f64,
    /// Largest allowed rest length, m (infinite when not set).
    pub max_length_m: f64,
    /// Largest allowed muscle diameter, m (infinite when not set).
    pub max_diameter_m: f64,
}

/// Default polytropic index of the gas in a spec, dimensionless: 1.0, isothermal.
///
/// Chosen from the evidence, the thesis's eccentric test (Fig. 3-23, 5.7): n2_D1.9 charged to
/// 96 kPa at 26.5 cm, sealed and stretched slowly in a tensile machine, measured from 5 kN/m.
/// The full model starts at 4.90 kN/m with n_g = 1.0 and at 5.96 kN/m with n_g = 1.4 (the
/// thesis's adiabatic choice), and reaches the measured 26 kN/m after 4.1 and 3.3 cm
/// (`cargo run --release --example eccentric_test`). A slow stretch lets the gas exchange heat
/// with the walls, so isothermal is also the physical expectation. The same index is used for the
/// speed requirement's simulations, so that one spec has one gas.
pub const DEFAULT_POLYTROPIC_INDEX: f64 = 1.0;

/// Largest grid a spec may ask for, candidates (10¹²: about 4 hours at 70 M/s). Larger grids
/// are refused when the spec is read; the run itself is also refused up front when its measured
/// estimate exceeds [`crate::sweep::MAX_RUN_SECONDS`].
pub const MAX_CANDIDATES: u64 = 1_000_000_000_000;

/// The sweep axes, in SI. Every axis has at least one value.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    /// Original braid diameters D_o, m.
    pub d_o_m: Vec<f64>,
    /// Fibre turns n.
    pub turns: Vec<f64>,
    /// Gauge pressures (the charge pressure in isometric mode), Pa.
    pub pressure_pa: Vec<f64>,
    /// End-fixture ratios d / D_o.
    pub fixture_ratio: Vec<f64>,
    /// Operating braid angles of the isometric mode, rad (a single unused value otherwise).
    pub operating_angle: Vec<f64>,
}

impl Grid {
    /// Number of geometry cells (n × D_o × fixture ratio); `u64::MAX` if that overflows (a
    /// validated spec never does: see [`MAX_CANDIDATES`]).
    pub fn cells(&self) -> u64 {
        [self.d_o_m.len(), self.fixture_ratio.len()]
            .iter()
            .fold(self.turns.len() as u64, |a, &b| a.saturating_mul(b as u64))
    }
    /// Number of candidate designs (cells × pressures); `u64::MAX` if that overflows.
    pub fn candidates(&self) -> u64 {
        self.cells().saturating_mul(self.pressure_pa.len() as u64)
    }
    /// (turns, D_o, ratio) of cell `c`; cells run n slowest, ratio fastest.
    pub fn cell(&self, c: u64) -> (f64, f64, f64) {
        let nr = self.fixture_ratio.len() as u64;
        let nd = self.d_o_m.len() as u64;
        let r = (c % nr) as usize;
        let d = ((c / nr) % nd) as usize;
        let n = (c / (nr * nd)) as usize;
        (self.turns[n], self.d_o_m[d], self.fixture_ratio[r])
    }
}

/// An optional speed requirement, checked by simulating the short-list on its valves.
#[derive(Clone, Debug, PartialEq)]
pub struct Speed {
    /// Smallest acceptable peak contraction velocity, m/s.
    pub min_velocity_m_s: Option<f64>,
    /// Longest acceptable time to complete the required stroke, s.
    pub max_stroke_time_s: Option<f64>,
    /// Inlet valve effective area, m² (physical, already converted from its basis at `supply`).
    pub inlet_area_m2: f64,
    /// How the area was given (for the report).
    pub area_basis: crate::simulate::AreaBasis,
    /// Supply gauge pressure, Pa (`None`: each candidate's operating pressure).
    pub supply_pa: Option<f64>,
    /// How many of the statically best candidates to simulate.
    pub shortlist: usize,
}

/// A validated design request.
#[derive(Clone, Debug, PartialEq)]
pub struct DesignSpec {
    /// Spec name (used for the output folder).
    pub name: String,
    /// What the muscle must do.
    pub mode: Mode,
    /// Concentric criterion.
    pub criterion: Criterion,
    /// Which equations judge the candidates.
    pub physics: Physics,
    /// Candidate muscles.
    pub family: MuscleFamily,
    /// Limits.
    pub limits: Limits,
    /// Sweep axes.
    pub grid: Grid,
    /// Ranking objective.
    pub objective: Objective,
    /// How many ranked candidates to keep.
    pub top: usize,
    /// Simulator formats each ranked candidate is exported to (`[output] export`), in order.
    pub export: Vec<crate::export::Format>,
    /// Polytropic index of the gas (the sealed gas in isometric mode, the inflating gas of the
    /// speed requirement), 1…1.4, dimensionless.
    pub polytropic_index: f64,
    /// Friction sign for the force requirement.
    pub force_motion: Motion,
    /// Optional speed requirement (concentric).
    pub speed: Option<Speed>,
    /// `[requirement] confidence`: the level (a fraction, 0.9 for "90 %") of the prediction band
    /// whose pessimistic side judges force and stroke ([`crate::validate::band`]); `None` judges
    /// the central prediction.
    pub confidence: Option<f64>,
    /// The spec text, for the report.
    pub text: String,
}

/// Read and validate a spec file.
pub fn load(path: &Path) -> Result<DesignSpec, SpecError> {
    let file = path.display().to_string();
    let text = crate::input::read_text(path, crate::input::Kind::Spec).map_err(|e| SpecError {
        file: file.clone(),
        line: 0,
        column: 0,
        message: format!("cannot read the spec: {e}"),
    })?;
    let base = path.parent().unwrap_or(Path::new("."));
    parse(&file, &text, base)
}

/// Parse and validate spec `text` (from `file`; muscle paths resolve against `base`).
pub fn parse(file: &str, text: &str, base: &Path) -> Result<DesignSpec, SpecError> {
    let raw = raw::parse_raw(file, text)?;
    Validator { file, text }.validate(raw, base)
}

/// 1-based (line, column) of byte offset `pos` in `text`.
pub(crate) fn line_col(text: &str, pos: usize) -> (usize, usize) {
    let before = &text[..pos.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

struct Validator<'a> {
    file: &'a str,
    text: &'a str,
}

type Sv = Spanned<toml::Value>;

impl Validator<'_> {
    fn err(&self, span: std::ops::Range<usize>, message: String) -> SpecError {
        let (line, column) = line_col(self.text, span.start);
        SpecError {
            file: self.file.to_string(),
            line,
            column,
            message,
        }
    }

    fn quantity(&self, key: &str, v: &Sv, dim: Dimension) -> Result<f64, SpecError> {
        match v.get_ref() {
            toml::Value::String(s) => {
                parse_quantity(s, dim).map_err(|e| self.err(v.span(), format!("{key}: {e}")))
            }
            toml::Value::Integer(_) | toml::Value::Float(_) => Err(self.err(
                v.span(),
                format!(
                    "{key}: {} has no unit; write a {} as a string with its unit, e.g. {} = \"{} {}\"",
                    v.get_ref(),
                    dim.name(),
                    key.rsplit('.').next().unwrap_or(key),
                    v.get_ref(),
                    dim.display_unit().0
                ),
            )),
            other => Err(self.err(
                v.span(),
                format!("{key}: expected a string with a unit, e.g. {key} = \"{}\", found {}", dim.example(), other.type_str()),
            )),
        }
    }

    fn positive(&self, key: &str, v: &Sv, dim: Dimension) -> Result<f64, SpecError> {
        let x = self.quantity(key, v, dim)?;
        if x > 0.0 {
            Ok(x)
        } else {
            Err(self.err(
                v.span(),
                format!(
                    "{key}: must be greater than zero, e.g. {key} = \"{}\"",
                    dim.example()
                ),
            ))
        }
    }

    fn number(
        &self,
        key: &str,
        v: &toml::Value,
        span: std::ops::Range<usize>,
        example: &str,
    ) -> Result<f64, SpecError> {
        match v {
            toml::Value::Integer(i) => Ok(*i as f64),
            toml::Value::Float(f) if f.is_finite() => Ok(*f),
            toml::Value::String(s) => Err(self.err(
                span,
                format!(
                    "{key}: \"{s}\" should be a plain number without a unit, e.g. {key} = {example}"
                ),
            )),
            other => Err(self.err(
                span,
                format!(
                    "{key}: expected a number, e.g. {key} = {example}, found {}",
                    other.type_str()
                ),
            )),
        }
    }

    /// A count such as `output.top`: a whole number from 1 to `max`.
    fn whole_number(
        &self,
        key: &str,
        v: &Sv,
        example: &str,
        max: usize,
    ) -> Result<usize, SpecError> {
        let n = self.number(key, v.get_ref(), v.span(), example)?;
        if n < 1.0 || n.fract() != 0.0 || n > max as f64 {
            return Err(self.err(
                v.span(),
                format!("{key}: must be a whole number from 1 to {max}, got {n}"),
            ));
        }
        Ok(n as usize)
    }

    /// One axis value: a quantity with a unit, or a bare number when `dim` is None.
    fn axis_value(
        &self,
        key: &str,
        v: &toml::Value,
        span: std::ops::Range<usize>,
        dim: Option<Dimension>,
        example: &str,
    ) -> Result<f64, SpecError> {
        match dim {
            Some(d) => self.quantity(key, &Spanned::new(span, v.clone()), d),
            None => self.number(key, v, span, example),
        }
    }

    /// A sweep axis: `{ from, to, steps }`, a list, or a single value. `integer` axes (n) step by
    /// one when `steps` is omitted.
    fn axis(
        &self,
        key: &str,
        v: &Sv,
        dim: Option<Dimension>,
        integer: bool,
        example: &str,
    ) -> Result<Vec<f64>, SpecError> {
        let span = v.span();
        let values = match v.get_ref() {
            toml::Value::Table(t) => {
                self.range_axis(key, t, span.clone(), dim, integer, example)?
            }
            toml::Value::Array(items) => self.list_axis(key, items, span.clone(), dim, example)?,
            single => vec![self.axis_value(key, single, span.clone(), dim, example)?],
        };
        self.all_positive(key, &values, span, dim)?;
        Ok(values)
    }

    /// A range axis `{ from, to, steps }`: `steps` evenly spaced values from `from` to `to`.
    fn range_axis(
        &self,
        key: &str,
        t: &toml::Table,
        span: std::ops::Range<usize>,
        dim: Option<Dimension>,
        integer: bool,
        example: &str,
    ) -> Result<Vec<f64>, SpecError> {
        let (from, to) = self.range_bounds(key, t, span.clone(), dim, example)?;
        let steps = self.range_steps(
            key,
            t.get("steps"),
            span.clone(),
            (from, to),
            integer,
            example,
        )?;
        if steps == 1 && from != to {
            return Err(self.err(
                span,
                format!("{key}: steps = 1 needs from = to (one value); use steps ≥ 2 for a range"),
            ));
        }
        Ok((0..steps)
            .map(|i| {
                if steps == 1 {
                    from
                } else {
                    from + (to - from) * i as f64 / (steps - 1) as f64
                }
            })
            .collect())
    }

    /// A range's keys checked and its `from` and `to` read, in increasing order.
    fn range_bounds(
        &self,
        key: &str,
        t: &toml::Table,
        span: std::ops::Range<usize>,
        dim: Option<Dimension>,
        example: &str,
    ) -> Result<(f64, f64), SpecError> {
        for k in t.keys() {
            if !["from", "to", "steps"].contains(&k.as_str()) {
                let hint = raw::nearest(k, &["from", "to", "steps"]);
                return Err(self.err(span, format!("{key}: unknown key \"{k}\" in a range{hint}; a range is {{ from = …, to = …, steps = … }}")));
            }
        }
        let get = |k: &str| {
            t.get(k).ok_or_else(|| {
                self.err(
                    span.clone(),
                    format!("{key}: a range needs \"{k}\", e.g. {key} = {example}"),
                )
            })
        };
        let from = self.axis_value(
            &format!("{key}.from"),
            get("from")?,
            span.clone(),
            dim,
            example,
        )?;
        let to = self.axis_value(&format!("{key}.to"), get("to")?, span.clone(), dim, example)?;
        if from > to {
            let show = |x: f64| dim.map_or_else(|| format!("{x}"), |d| format_si(x, d));
            return Err(self.err(
                span,
                format!(
                    "{key}: from ({}) is larger than to ({}); write the range in increasing order",
                    show(from),
                    show(to)
                ),
            ));
        }
        Ok((from, to))
    }

    /// A range's number of values: its `steps`, or one per whole number on an integer axis.
    fn range_steps(
        &self,
        key: &str,
        steps: Option<&toml::Value>,
        span: std::ops::Range<usize>,
        (from, to): (f64, f64),
        integer: bool,
        example: &str,
    ) -> Result<usize, SpecError> {
        match steps {
            Some(s) => {
                let n = self.number(&format!("{key}.steps"), s, span.clone(), "21")?;
                if n < 1.0 || n.fract() != 0.0 || n > 1e7 {
                    return Err(self.err(
                        span,
                        format!("{key}.steps: must be a whole number from 1 to 10000000, got {n}"),
                    ));
                }
                Ok(n as usize)
            }
            None if integer => {
                if from.fract() != 0.0 || to.fract() != 0.0 {
                    return Err(self.err(
                        span,
                        format!("{key}: without steps, from and to must be whole numbers"),
                    ));
                }
                let n = to - from + 1.0;
                if n > 1e7 {
                    return Err(self.err(span, format!("{key}: from {from} to {to} is {n} values; keep a range at most 10000000 values long")));
                }
                Ok(n as usize)
            }
            None => Err(self.err(
                span,
                format!("{key}: a range needs \"steps\", e.g. {key} = {example}"),
            )),
        }
    }

    /// A list axis: every value of a non-empty list.
    fn list_axis(
        &self,
        key: &str,
        items: &[toml::Value],
        span: std::ops::Range<usize>,
        dim: Option<Dimension>,
        example: &str,
    ) -> Result<Vec<f64>, SpecError> {
        if items.is_empty() {
            return Err(self.err(
                span,
                format!(
                    "{key}: the list is empty; give at least one value, e.g. {key} = {example}"
                ),
            ));
        }
        let mut out = Vec::with_capacity(items.len());
        for it in items {
            out.push(self.axis_value(key, it, span.clone(), dim, example)?);
        }
        Ok(out)
    }

    /// An error at the axis unless every value is finite and greater than zero.
    fn all_positive(
        &self,
        key: &str,
        values: &[f64],
        span: std::ops::Range<usize>,
        dim: Option<Dimension>,
    ) -> Result<(), SpecError> {
        for &x in values {
            if !(x.is_finite() && x > 0.0) {
                return Err(self.err(
                    span,
                    format!(
                        "{key}: every value must be greater than zero (found {})",
                        dim.map_or_else(|| format!("{x}"), |d| format_si(x, d))
                    ),
                ));
            }
        }
        Ok(())
    }
}
