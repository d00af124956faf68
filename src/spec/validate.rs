//! The section validators: a [`RawSpec`] as serde read it, turned into a [`DesignSpec`] one spec
//! section at a time.
//!
//! [`Validator::validate`] is the order in which the sections are checked (the mode and
//! `[requirement]`, `[design]`, `[limits]`, `[sweep]`, `[rank]`, `[output] top`, `name`,
//! `[speed]`, `[output] export`); it stops at the first problem, so a spec with several problems
//! always reports the same one first. Each helper here knows one section: which keys it needs in
//! which mode, their defaults, and how the keys of a section constrain each other.
//!
//! A file of its own so that the typed spec in `mod.rs` (what the rest of the crate uses) reads
//! without the checks, and the checks read top to bottom in the order they run. The readers of
//! single values these helpers call (a quantity with its unit, a plain number, a count, a sweep
//! axis) stay in `mod.rs`; the TOML structure they start from is `raw.rs`.

use super::raw::{self, RawDesign, RawLimits, RawSpec, RawSweep};
use super::{
    Criterion, DEFAULT_POLYTROPIC_INDEX, DesignSpec, Grid, Limits, MAX_CANDIDATES, Mode,
    MuscleFamily, Objective, Physics, SpecError, Speed, Sv, THESIS_ANGLES, THESIS_POLYTROPIC_INDEX,
    Validator,
};
use crate::model::force::Motion;
use crate::units::Dimension;
use std::path::Path;
use toml::Spanned;

/// The largest `[rank] weights` value. Weights are relative (only their ratios matter), so a
/// million to one is more than any ranking needs; far larger ones overflow the score (weights of
/// 1e308 made every candidate's score infinite, so the ranking ranked nothing).
pub const MAX_RANK_WEIGHT: f64 = 1e6;

impl Validator<'_> {
    /// The whole spec, section by section; the first problem found is the error.
    pub(super) fn validate(&self, raw: RawSpec, base: &Path) -> Result<DesignSpec, SpecError> {
        let mode = self.mode(&raw)?;
        let physics = self.physics(&raw.design)?;
        let criterion = self.criterion(&raw.design, physics, &mode)?;
        let family = self.family(&raw.design, base)?;
        let polytropic_index = self.polytropic_index(&raw.design, physics)?;
        let limits = self.limits(&raw.limits)?;
        let grid = self.grid(&raw, &mode)?;
        let objective = self.objective(&raw, &mode)?;
        let top = self.top(&raw)?;
        let name = self.name(&raw)?;
        let speed = self.speed(&raw, &mode, physics)?;
        let export = self.export_formats(&raw)?;
        let confidence = self.confidence(&raw, &mode, physics)?;
        Ok(DesignSpec {
            confidence,
            export,
            speed,
            name,
            // Concentric: the muscle shortens against its load, friction lowers the force. Isometric/
            // eccentric (6.2): the load grows and stretches the sealed muscle, friction raises it.
            force_motion: if matches!(mode, Mode::Concentric { .. }) {
                Motion::Contracting
            } else {
                Motion::Stretching
            },
            mode,
            criterion,
            physics,
            family,
            limits,
            grid,
            objective,
            top,
            polytropic_index,
            text: self.text.to_string(),
        })
    }

    /// `mode` and `[requirement] force`: what the muscle must do, the rest by its mode.
    fn mode(&self, raw: &RawSpec) -> Result<Mode, SpecError> {
        let mode_name = raw
            .mode
            .as_ref()
            .map_or("concentric", |m| m.get_ref().as_str());
        let force = self.positive(
            "requirement.force",
            self.required(raw, mode_name, "force", &raw.requirement.force)?,
            Dimension::Force,
        )?;
        match mode_name {
            "concentric" => self.concentric(raw, force),
            "isometric" => self.isometric(raw, force),
            other => {
                let span = raw.mode.as_ref().map(|m| m.span()).unwrap_or(0..0);
                Err(self.err(
                    span,
                    format!(
                        "mode: \"{other}\" is not a mode{}; use \"concentric\" or \"isometric\"",
                        raw::nearest(other, &["concentric", "isometric"])
                    ),
                ))
            }
        }
    }

    /// `[requirement]` in concentric mode: the stroke, and no stiffness.
    fn concentric(&self, raw: &RawSpec, force_n: f64) -> Result<Mode, SpecError> {
        let req = &raw.requirement;
        self.forbidden("concentric", "stiffness", &req.stiffness)?;
        self.forbidden(
            "concentric",
            "stiffness_tolerance",
            &req.stiffness_tolerance,
        )?;
        let stroke = self.positive(
            "requirement.stroke",
            self.required(raw, "concentric", "stroke", &req.stroke)?,
            Dimension::Length,
        )?;
        Ok(Mode::Concentric {
            force_n,
            stroke_m: stroke,
        })
    }

    /// `[requirement] confidence`: a level strictly between 0 and 100 %, for the validated
    /// physics of a concentric design (the bands are the force-based model's, and an isometric
    /// design's sealed stiffness has no band yet).
    fn confidence(
        &self,
        raw: &RawSpec,
        mode: &Mode,
        physics: Physics,
    ) -> Result<Option<f64>, SpecError> {
        let Some(v) = &raw.requirement.confidence else {
            return Ok(None);
        };
        let level = self.quantity("requirement.confidence", v, Dimension::Ratio)?;
        if !(level > 0.0 && level < 1.0) {
            return Err(self.err(
                v.span(),
                "requirement.confidence: must lie strictly between 0 % and 100 %, e.g. \
                 confidence = \"90 %\""
                    .to_string(),
            ));
        }
        if physics == Physics::Thesis || !matches!(mode, Mode::Concentric { .. }) {
            return Err(self.err(
                v.span(),
                "requirement.confidence: the prediction band is the validated force-based \
                 model's and judges concentric designs; remove it, or use mode = \"concentric\" \
                 with the default physics"
                    .to_string(),
            ));
        }
        Ok(Some(level))
    }

    /// `[requirement]` in isometric mode: the stiffness and its tolerance, and no stroke.
    fn isometric(&self, raw: &RawSpec, force_n: f64) -> Result<Mode, SpecError> {
        let req = &raw.requirement;
        self.forbidden("isometric", "stroke", &req.stroke)?;
        let k = self.positive(
            "requirement.stiffness",
            self.required(raw, "isometric", "stiffness", &req.stiffness)?,
            Dimension::Stiffness,
        )?;
        let tol = match &req.stiffness_tolerance {
            Some(v) => self.positive("requirement.stiffness_tolerance", v, Dimension::Ratio)?,
            None => 0.10,
        };
        Ok(Mode::Isometric {
            force_n,
            stiffness_n_per_m: k,
            tolerance: tol,
        })
    }

    /// `[requirement]`: key `k`, which `mode_name` mode needs, or an error at the section.
    fn required<'v>(
        &self,
        raw: &RawSpec,
        mode_name: &str,
        k: &str,
        v: &'v Option<Sv>,
    ) -> Result<&'v Sv, SpecError> {
        v.as_ref().ok_or_else(|| {
            self.err(
                raw.requirement_span.clone(),
                format!("[requirement] {k} is required in {mode_name} mode"),
            )
        })
    }

    /// `[requirement]`: an error at key `k` if it is set, since `mode_name` mode does not use it.
    fn forbidden(&self, mode_name: &str, k: &str, v: &Option<Sv>) -> Result<(), SpecError> {
        match v {
            Some(v) => Err(self.err(
                v.span(),
                format!(
                    "[requirement] {k} does not apply to {mode_name} mode; remove it or set mode"
                ),
            )),
            None => Ok(()),
        }
    }

    /// `[design] physics`: which equations judge the candidates.
    fn physics(&self, d: &RawDesign) -> Result<Physics, SpecError> {
        match d.physics.as_ref().map(|p| (p.get_ref().as_str(), p.span())) {
            None | Some(("validated", _)) => Ok(Physics::Validated),
            Some(("thesis", _)) => Ok(Physics::Thesis),
            Some((other, span)) => Err(self.err(span, format!("design.physics: \"{other}\" is not a physics{}; use \"validated\" (the default) or \"thesis\" (the thesis's equations as printed)", raw::nearest(other, &["validated", "thesis"])))),
        }
    }

    /// `[design] criterion` and `rest_angle`: how a concentric candidate is judged.
    fn criterion(
        &self,
        d: &RawDesign,
        physics: Physics,
        mode: &Mode,
    ) -> Result<Criterion, SpecError> {
        let criterion = match d
            .criterion
            .as_ref()
            .map(|c| (c.get_ref().as_str(), c.span()))
        {
            None if physics == Physics::Thesis => Criterion::Thesis,
            Some(("full-stroke", span)) if physics == Physics::Thesis => {
                return Err(self.err(span, "design.criterion: physics = \"thesis\" judges the thesis's criterion (force at 30°, stroke from 20° to 40°); use criterion = \"thesis\" or leave it out".into()));
            }
            None | Some(("full-stroke", _)) => {
                let rest = match &d.rest_angle {
                    Some(v) => self.positive("design.rest_angle", v, Dimension::Angle)?,
                    None => THESIS_ANGLES.0,
                };
                Criterion::FullStroke { rest_angle: rest }
            }
            Some(("thesis", _)) => Criterion::Thesis,
            Some((other, span)) => {
                return Err(self.err(span, format!("design.criterion: \"{other}\" is not a criterion{}; use \"full-stroke\" or \"thesis\"", raw::nearest(other, &["full-stroke", "thesis"]))));
            }
        };
        if let (Mode::Isometric { .. }, Some(c)) = (mode, &d.criterion) {
            return Err(self.err(
                c.span(),
                "design.criterion applies to concentric mode only".into(),
            ));
        }
        Ok(criterion)
    }

    /// `[design] muscle`: the candidate muscles, built in or read from a muscle file.
    fn family(&self, d: &RawDesign, base: &Path) -> Result<MuscleFamily, SpecError> {
        Ok(match d.muscle.as_ref() {
            None => MuscleFamily::doumit_pet(),
            Some(s) if s.get_ref() == "doumit-pet" => MuscleFamily::doumit_pet(),
            Some(s) => {
                let path = base.join(s.get_ref());
                let m = crate::muscle_file::load(&path)
                    .map_err(|e| self.err(s.span(), format!("design.muscle: {e}")))?;
                MuscleFamily::from_muscle(path.display().to_string(), m)
            }
        })
    }

    /// `[design] polytropic_index`: the gas's index, by default the one of the physics.
    fn polytropic_index(&self, d: &RawDesign, physics: Physics) -> Result<f64, SpecError> {
        Ok(match &d.polytropic_index {
            Some(v) => {
                let x = self.number("design.polytropic_index", v.get_ref(), v.span(), "1.0")?;
                if !(1.0..=1.4).contains(&x) {
                    return Err(self.err(v.span(), format!("design.polytropic_index: {x} is outside 1.0 (isothermal) … 1.4 (adiabatic)")));
                }
                x
            }
            None if physics == Physics::Thesis => THESIS_POLYTROPIC_INDEX,
            None => DEFAULT_POLYTROPIC_INDEX,
        })
    }

    /// `[limits]`: the largest pressure, length and diameter (infinite when not set).
    fn limits(&self, lim: &RawLimits) -> Result<Limits, SpecError> {
        let opt = |k: &str, v: &Option<Sv>, dim| -> Result<f64, SpecError> {
            v.as_ref()
                .map_or(Ok(f64::INFINITY), |v| self.positive(k, v, dim))
        };
        Ok(Limits {
            max_pressure_pa: opt(
                "limits.max_pressure",
                &lim.max_pressure,
                Dimension::Pressure,
            )?,
            max_length_m: opt("limits.max_length", &lim.max_length, Dimension::Length)?,
            max_diameter_m: opt("limits.max_diameter", &lim.max_diameter, Dimension::Length)?,
        })
    }

    /// `[sweep]`: the axes in SI, on a grid no larger than [`MAX_CANDIDATES`].
    fn grid(&self, raw: &RawSpec, mode: &Mode) -> Result<Grid, SpecError> {
        let sw = &raw.sweep;
        let need_axis = |k: &str, v: &Option<Sv>| {
            v.clone()
                .ok_or_else(|| self.err(raw.sweep_span.clone(), format!("[sweep] {k} is required")))
        };
        let grid = Grid {
            d_o_m: self.axis(
                "sweep.d_o",
                &need_axis("d_o", &sw.d_o)?,
                Some(Dimension::Length),
                false,
                "{ from = \"0.5 cm\", to = \"2.5 cm\", steps = 201 }",
            )?,
            turns: self.axis(
                "sweep.n",
                &need_axis("n", &sw.n)?,
                None,
                true,
                "{ from = 1, to = 6 }",
            )?,
            pressure_pa: self.axis(
                "sweep.pressure",
                &need_axis("pressure", &sw.pressure)?,
                Some(Dimension::Pressure),
                false,
                "{ from = \"80 kPa\", to = \"280 kPa\", steps = 21 }",
            )?,
            fixture_ratio: match &sw.fixture_ratio {
                Some(v) => self.axis(
                    "sweep.fixture_ratio",
                    v,
                    None,
                    false,
                    "{ from = 0.6, to = 1.4, steps = 9 }",
                )?,
                None => vec![1.0],
            },
            operating_angle: self.operating_angles(sw, mode)?,
        };
        self.check_grid_size(&grid, raw)?;
        Ok(grid)
    }

    /// `[sweep] operating_angle`: isometric mode's operating angles (25° to 35° when not set).
    fn operating_angles(&self, sw: &RawSweep, mode: &Mode) -> Result<Vec<f64>, SpecError> {
        Ok(match (mode, &sw.operating_angle) {
            (Mode::Isometric { .. }, Some(v)) => self.axis(
                "sweep.operating_angle",
                v,
                Some(Dimension::Angle),
                false,
                "{ from = \"25 deg\", to = \"35 deg\", steps = 11 }",
            )?,
            (Mode::Isometric { .. }, None) => {
                (0..11).map(|i| (25.0 + i as f64).to_radians()).collect()
            }
            (Mode::Concentric { .. }, Some(v)) => {
                return Err(self.err(
                    v.span(),
                    "sweep.operating_angle applies to isometric mode only".into(),
                ));
            }
            (Mode::Concentric { .. }, None) => vec![THESIS_ANGLES.1],
        })
    }

    /// `[sweep]`'s size: an error at the section when the grid exceeds [`MAX_CANDIDATES`].
    fn check_grid_size(&self, grid: &Grid, raw: &RawSpec) -> Result<(), SpecError> {
        if grid.candidates() > MAX_CANDIDATES {
            let exact = [
                grid.d_o_m.len(),
                grid.turns.len(),
                grid.pressure_pa.len(),
                grid.fixture_ratio.len(),
            ]
            .iter()
            .fold(1u128, |a, &b| a * b as u128);
            return Err(self.err(
                raw.sweep_span.clone(),
                format!(
                    "[sweep] has {exact} candidates (d_o {} × n {} × pressure {} × fixture_ratio {}); \
                     keep it at most 10^12 (e.g. d_o steps = 1001, pressure steps = 51), or split a \
                     large design space into several specs",
                    grid.d_o_m.len(),
                    grid.turns.len(),
                    grid.pressure_pa.len(),
                    grid.fixture_ratio.len()
                ),
            ));
        }
        Ok(())
    }

    /// `[rank]`: the ranking objective, one named objective or weights (a default by mode).
    fn objective(&self, raw: &RawSpec, mode: &Mode) -> Result<Objective, SpecError> {
        let r = &raw.rank;
        let default = match mode {
            Mode::Concentric { .. } => Objective::AirPerStroke,
            Mode::Isometric { .. } => Objective::Diameter,
        };
        match (&r.objective, &r.weights) {
            (Some(o), Some(_)) => Err(self.err(
                o.span(),
                "rank: give either objective or weights, not both".into(),
            )),
            (None, None) => Ok(default),
            (Some(o), None) => {
                let obj = Objective::parse(o.get_ref()).ok_or_else(|| {
                    self.err(
                        o.span(),
                        format!(
                            "rank.objective: \"{}\" is not an objective{}; use one of {}",
                            o.get_ref(),
                            raw::nearest(o.get_ref(), &Objective::SIMPLE),
                            Objective::SIMPLE.join(", ")
                        ),
                    )
                })?;
                self.check_objective_mode(&obj, mode, o.span())?;
                Ok(obj)
            }
            (None, Some(w)) => self.weights(w, mode),
        }
    }

    /// `[rank] weights`: a table of objectives and their weights, at least one positive and none
    /// above [`MAX_RANK_WEIGHT`].
    fn weights(&self, w: &Sv, mode: &Mode) -> Result<Objective, SpecError> {
        let toml::Value::Table(t) = w.get_ref() else {
            return Err(self.err(w.span(), "rank.weights: expected a table, e.g. weights = { air_per_stroke = 1.0, length = 0.5 }".into()));
        };
        let mut out = Vec::new();
        for (k, v) in t {
            let obj = Objective::parse(k).ok_or_else(|| {
                self.err(
                    w.span(),
                    format!(
                        "rank.weights: \"{k}\" is not an objective{}; use one of {}",
                        raw::nearest(k, &Objective::SIMPLE),
                        Objective::SIMPLE.join(", ")
                    ),
                )
            })?;
            self.check_objective_mode(&obj, mode, w.span())?;
            let x = self.number(&format!("rank.weights.{k}"), v, w.span(), "1.0")?;
            if x < 0.0 {
                return Err(self.err(
                    w.span(),
                    format!("rank.weights.{k}: weights must not be negative"),
                ));
            }
            if x > MAX_RANK_WEIGHT {
                return Err(self.err(
                    w.span(),
                    format!(
                        "rank.weights.{k}: {x:e} is above {MAX_RANK_WEIGHT:e}, the largest weight; \
                         weights are relative (only their ratios matter), so give e.g. 1.0 and \
                         0.5"
                    ),
                ));
            }
            out.push((obj, x));
        }
        if out.iter().all(|(_, x)| *x == 0.0) {
            return Err(self.err(
                w.span(),
                "rank.weights: give at least one positive weight".into(),
            ));
        }
        Ok(Objective::Weights(out))
    }

    /// `[rank]`: an error at `span` when objective `o` does not apply to `mode`.
    fn check_objective_mode(
        &self,
        o: &Objective,
        mode: &Mode,
        span: std::ops::Range<usize>,
    ) -> Result<(), SpecError> {
        match (o, mode) {
            (Objective::AirPerStroke, Mode::Isometric { .. }) => Err(self.err(span, "rank: air_per_stroke applies to concentric mode only; use pressure, length, diameter or margin".into())),
            _ => Ok(()),
        }
    }

    /// `[output] top`: how many ranked candidates to keep (20 when not set).
    fn top(&self, raw: &RawSpec) -> Result<usize, SpecError> {
        match &raw.output.top {
            Some(v) => self.whole_number("output.top", v, "20", 10_000),
            None => Ok(20),
        }
    }

    /// `name`: the spec's name, trimmed; it must not be empty.
    fn name(&self, raw: &RawSpec) -> Result<String, SpecError> {
        let name = raw.name.get_ref().trim().to_string();
        if name.is_empty() {
            return Err(self.err(
                raw.name.span(),
                "name: must not be empty, e.g. name = \"Elbow flexor\"".into(),
            ));
        }
        Ok(name)
    }

    /// `[speed]`: the optional speed requirement (concentric mode, validated physics only).
    fn speed(
        &self,
        raw: &RawSpec,
        mode: &Mode,
        physics: Physics,
    ) -> Result<Option<Speed>, SpecError> {
        let Some(sp) = &raw.speed else {
            return Ok(None);
        };
        let span = sp.span();
        let r = sp.get_ref();
        if let Mode::Isometric { .. } = mode {
            return Err(self.err(span, "[speed] applies to concentric mode only".into()));
        }
        let min_velocity_m_s = r
            .min_velocity
            .as_ref()
            .map(|v| self.positive("speed.min_velocity", v, Dimension::Velocity))
            .transpose()?;
        let max_stroke_time_s = r
            .max_stroke_time
            .as_ref()
            .map(|v| self.positive("speed.max_stroke_time", v, Dimension::Time))
            .transpose()?;
        if min_velocity_m_s.is_none() && max_stroke_time_s.is_none() {
            return Err(self.err(
                span,
                "[speed] needs min_velocity or max_stroke_time, e.g. min_velocity = \"4 cm/s\""
                    .into(),
            ));
        }
        let area = match &r.inlet_area {
            Some(v) => self.positive("speed.inlet_area", v, Dimension::Area)?,
            None => return Err(self.err(span, "[speed] needs inlet_area, the valve's effective area, e.g. inlet_area = \"0.00258 cm2\"".into())),
        };
        let area_basis = self.area_basis(r.area_basis.as_ref())?;
        let supply_pa = r
            .supply
            .as_ref()
            .map(|v| self.positive("speed.supply", v, Dimension::Pressure))
            .transpose()?;
        let shortlist = match &r.shortlist {
            Some(v) => self.whole_number("speed.shortlist", v, "20", 1000)?,
            None => 20,
        };
        if physics == Physics::Thesis {
            return Err(self.err(span, "[speed] is simulated with the validated physics; it cannot judge a design made with physics = \"thesis\" (remove [speed] or the physics key)".into()));
        }
        Ok(Some(Speed {
            min_velocity_m_s,
            max_stroke_time_s,
            inlet_area_m2: area,
            area_basis,
            supply_pa,
            shortlist,
        }))
    }

    /// `[speed] area_basis`: the pressure the valve's area was measured at (absolute when not set).
    fn area_basis(
        &self,
        basis: Option<&Spanned<String>>,
    ) -> Result<crate::simulate::AreaBasis, SpecError> {
        match basis.map(|b| (b.get_ref().as_str(), b.span())) {
            None | Some(("absolute", _)) => Ok(crate::simulate::AreaBasis::Absolute),
            Some(("gauge", _)) => Ok(crate::simulate::AreaBasis::Gauge),
            Some((other, span)) => Err(self.err(
                span,
                format!(
                    "speed.area_basis: \"{other}\" is not a basis{}; use \"absolute\" or \"gauge\"",
                    raw::nearest(other, &["absolute", "gauge"])
                ),
            )),
        }
    }

    /// `[output] export = ["opensim", "mujoco", "force-map"]`: a list of distinct format names.
    fn export_formats(&self, raw: &RawSpec) -> Result<Vec<crate::export::Format>, SpecError> {
        let Some(v) = &raw.output.export else {
            return Ok(Vec::new());
        };
        let example = "e.g. export = [\"opensim\", \"mujoco\"]";
        let toml::Value::Array(items) = v.get_ref() else {
            return Err(self.err(
                v.span(),
                format!("output.export: expected a list of format names, {example}"),
            ));
        };
        let mut out = Vec::new();
        for item in items {
            let f = item
                .as_str()
                .ok_or_else(|| format!("{item} is not a format name"))
                .and_then(crate::export::Format::parse)
                .map_err(|e| self.err(v.span(), format!("output.export: {e}; {example}")))?;
            if !out.contains(&f) {
                out.push(f);
            }
        }
        Ok(out)
    }
}
