//! The isometric/eccentric design chart (thesis Fig. 6-5): one vertical axis, the muscle length,
//! shared by two quadrants.
//!
//! - Right quadrant: the force against length for a set of D_o.
//! - Left quadrant (growing to the left): the stiffness against length for the same D_o.
//! - Every curve is a sealed muscle: charged at 35° to the spec's charge pressure, sealed, then
//!   taken over the operating braid angles (25°–35° by default); the gas follows
//!   P_abs V^n_g = const from the charge state, the force is the force-based model at that
//!   pressure and the stiffness dF/dL along the constant-mass path in an eccentric stretch —
//!   the physics of `sweep::eval`, so chart and sweep agree.
//! - The requirements as vertical lines (the stiffness tolerance shaded), each chosen candidate
//!   as a horizontal line at its operating length through both quadrants.

use super::{
    Band, Chart, ChartError, ChartKind, Figure, Layout, LineKind, Panel, Sealed, Series, chosen,
    cm, kpa, linspace, longest_run, marked_candidates, model_name, nearest, nice_max, nice_range,
    rank_name, trim, turns,
};
use crate::model::force::Motion;
use crate::model::geometry;
use crate::spec::{DesignSpec, Mode, MuscleFamily, Physics};
use crate::sweep::{Candidate, SweepState};
use std::ops::Range;

/// Everything the isometric chart is drawn from. Lengths m, pressures gauge Pa, angles rad.
#[derive(Clone, Debug)]
pub struct IsometricParams {
    /// Chart title.
    pub title: String,
    /// The muscles.
    pub family: MuscleFamily,
    /// Required force, N.
    pub force_n: f64,
    /// Required stiffness, N/m.
    pub stiffness_n_per_m: f64,
    /// Relative stiffness tolerance.
    pub tolerance: f64,
    /// Polytropic index of the sealed gas.
    pub polytropic_index: f64,
    /// Friction sign of the force.
    pub motion: Motion,
    /// The physics the curves are drawn in: the spec's, as its candidates are judged.
    pub physics: Physics,
    /// Fibre turns of every curve.
    pub turns: f64,
    /// Charge pressure (at 35°), Pa.
    pub charge_pa: f64,
    /// Fixture ratio d/D_o of every curve.
    pub fixture_ratio: f64,
    /// One curve per D_o, m.
    pub d_o_m: Vec<f64>,
    /// Operating braid angles (low, high), rad.
    pub angles: (f64, f64),
    /// Candidates to draw, with their rank (0 = nearest miss).
    pub candidates: Vec<(usize, Candidate)>,
    /// Extra subtitle lines.
    pub notes: Vec<String>,
}

const SAMPLES: usize = 41;

impl IsometricParams {
    /// The chart of an isometric spec and its sweep: six D_o across the grid plus the chosen
    /// candidates', at the best candidate's n, charge pressure and d/D_o.
    pub fn from_spec(spec: &DesignSpec, state: &SweepState) -> Result<Self, ChartError> {
        let Mode::Isometric {
            force_n,
            stiffness_n_per_m,
            tolerance,
        } = spec.mode
        else {
            return Err(ChartError::NotApplicable {
                kind: "isometric",
                why: format!("needs an isometric spec; \"{}\" is concentric", spec.name),
            });
        };
        let g = &spec.grid;
        let best = chosen(state).map(|(c, _)| c);
        let lo = g.d_o_m.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = g.d_o_m.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let mut ds: Vec<f64> = if hi > lo {
            linspace(lo, hi, 6).collect()
        } else {
            vec![lo]
        };
        let candidates = marked_candidates(state, 3, 0.03 * (hi - lo));
        for (_, c) in &candidates {
            ds = super::with_value(ds, c.d_o_m);
        }
        let a_lo = g
            .operating_angle
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        let a_hi = g
            .operating_angle
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        Ok(IsometricParams {
            title: format!("Isometric design chart — {}", spec.name),
            family: spec.family.clone(),
            force_n,
            stiffness_n_per_m,
            tolerance,
            polytropic_index: spec.polytropic_index,
            motion: spec.force_motion,
            physics: spec.physics,
            turns: best.map_or_else(|| g.turns[g.turns.len() / 2], |b| b.turns),
            charge_pa: best.map_or_else(|| g.pressure_pa[0], |b| b.pressure_pa),
            fixture_ratio: best.map_or_else(|| nearest(&g.fixture_ratio, 1.0), |b| b.fixture_ratio),
            d_o_m: ds,
            angles: (a_lo, a_hi),
            candidates,
            notes: Vec::new(),
        })
    }

    /// Fig. 6-5 with the thesis's parameters: n = 2, D_o 0.72…1.91 cm, charged to 125 kPa at 35°,
    /// operating 25°–35°, 17 kN/m and 425 N, with the best candidate of the sweep.
    pub fn thesis_fig_6_5(spec: &DesignSpec, state: &SweepState) -> Result<Self, ChartError> {
        let mut p = Self::from_spec(spec, state)?;
        p.title =
            "Fig. 6-5  Isometric/eccentric design chart (thesis example: 17 kN/m, 425 N)".into();
        p.turns = 2.0;
        p.charge_pa = 125e3;
        p.angles = (25f64.to_radians(), 35f64.to_radians());
        p.candidates.truncate(1);
        let mut ds: Vec<f64> = linspace(0.0072, 0.0191, 6).collect();
        for (_, c) in &p.candidates {
            ds = super::with_value(ds, c.d_o_m);
        }
        p.d_o_m = ds;
        p.notes.push("The thesis reads D_o ≈ 1.68 cm and L ≈ 28 cm off its chart; it put the gauge pressure in the gas stiffness, where this chart uses the absolute pressure, here with isothermal gas (n_g = 1; see README).".into());
        Ok(p)
    }

    /// Compute the curves.
    pub fn chart(&self) -> Result<Chart, ChartError> {
        let (left, right) = self.curves();
        let all = || left.iter().chain(&right).flat_map(|s| s.points.iter());
        if all().next().is_none() {
            return Err(ChartError::NoData(
                "isometric",
                "no D_o gives a valid sealed muscle".into(),
            ));
        }
        let y = self.length_axis(all().map(|p| p.1));
        let mut lp = self.stiffness_panel(left, y.clone());
        let mut rp = self.force_panel(right, y);
        self.mark_candidates(&mut lp, &mut rp);
        Ok(Chart::new(
            ChartKind::Isometric,
            Figure {
                title: self.title.clone(),
                subtitle: self.subtitle(),
                layout: Layout::Quadrants,
                panels: vec![lp, rp],
            },
        ))
    }

    /// The curves of every D_o: (stiffness kN/m against length cm, force N against length cm).
    fn curves(&self) -> (Vec<Series>, Vec<Series>) {
        let mut left = Vec::new();
        let mut right = Vec::new();
        for (i, &d) in self.d_o_m.iter().enumerate() {
            let Some(states) = self.sealed_states(d) else {
                continue;
            };
            let label = self.curve_label(d);
            left.push(Series {
                label: label.clone(),
                points: longest_run(states.iter().map(|s| s.map(|(l, _, k)| (k, l)))),
                style: i,
            });
            right.push(Series {
                label,
                points: longest_run(states.iter().map(|s| s.map(|(l, f, _)| (f, l)))),
                style: i,
            });
        }
        (left, right)
    }

    /// D_o `d`'s sealed muscle at each operating angle: (length cm, force N, stiffness kN/m).
    fn sealed_states(&self, d: f64) -> Option<Vec<Option<(f64, f64, f64)>>> {
        let (a_lo, a_hi) = self.angles;
        let n_g = self.polytropic_index;
        let m = self
            .family
            .build(self.turns, d, self.fixture_ratio * d)
            .ok()?;
        // Charged at 35°, moved sealed: in the spec's physics, as the sweep judges it.
        let sealed = Sealed::new(&m, self.charge_pa, n_g, self.motion, self.physics).ok()?;
        Some(
            linspace(a_lo, a_hi, SAMPLES)
                .map(|t| {
                    let s = geometry::frustum_shape(&m, t).ok()?;
                    let (p, f) = sealed.at(s);
                    let k = sealed.stiffness(s, p)?;
                    Some((s.length_m * 100.0, f, k / 1e3))
                })
                .collect(),
        )
    }

    /// The legend of D_o `d`'s curves, naming the candidate drawn at that D_o.
    fn curve_label(&self, d: f64) -> String {
        let mark = self
            .candidates
            .iter()
            .find(|(_, c)| (c.d_o_m - d).abs() < 1e-9)
            .map(|(rank, _)| format!(" ({})", rank_name(*rank)))
            .unwrap_or_default();
        format!("D_o = {} cm{mark}", cm(d))
    }

    /// The shared length axis, cm: the curves' lengths and the candidates' operating lengths.
    fn length_axis(&self, lengths: impl Iterator<Item = f64> + Clone) -> Range<f64> {
        let mut l_lo = lengths.clone().fold(f64::INFINITY, f64::min);
        let mut l_hi = lengths.fold(f64::NEG_INFINITY, f64::max);
        for (_, c) in &self.candidates {
            if let Some(l) = c.operating_length_m {
                l_lo = l_lo.min(l * 100.0);
                l_hi = l_hi.max(l * 100.0);
            }
        }
        let yr = nice_range(l_lo, l_hi);
        yr.start.max(0.0)..yr.end
    }

    /// The left quadrant (growing to the left): stiffness curves, required stiffness and its band.
    fn stiffness_panel(&self, left: Vec<Series>, y: Range<f64>) -> Panel {
        let k_req = self.stiffness_n_per_m / 1e3;
        let k_max = left
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.0))
            .fold(k_req * (1.0 + self.tolerance) * 1.2, f64::max);
        let mut lp = Panel::new("stiffness [kN/m]", "length [cm]", 0.0..nice_max(k_max), y);
        lp.x_reversed = true;
        lp.legend_title = "braid:".into();
        lp.series = left;
        lp.bands.push(Band {
            from: k_req * (1.0 - self.tolerance),
            to: k_req * (1.0 + self.tolerance),
            vertical: true,
            label: None,
        });
        lp.line(
            k_req,
            true,
            LineKind::Requirement,
            Some(format!(
                "required {} kN/m ± {} %",
                trim(k_req, 2),
                trim(self.tolerance * 100.0, 1)
            )),
        );
        lp
    }

    /// The right quadrant: force curves and the required force.
    fn force_panel(&self, right: Vec<Series>, y: Range<f64>) -> Panel {
        let f_max = right
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.0))
            .fold(self.force_n * 1.25, f64::max);
        let mut rp = Panel::new("force [N]", "length [cm]", 0.0..nice_max(f_max), y);
        rp.y_desc = None;
        rp.legend_title = "braid:".into();
        rp.series = right;
        rp.line(
            self.force_n,
            true,
            LineKind::Requirement,
            Some(format!("required force {} N", trim(self.force_n, 1))),
        );
        rp
    }

    /// Each candidate as a horizontal line at its operating length, ringed in both quadrants.
    fn mark_candidates(&self, lp: &mut Panel, rp: &mut Panel) {
        for (rank, c) in &self.candidates {
            let Some(l) = c.operating_length_m else {
                continue;
            };
            let yl = l * 100.0;
            let label = format!(
                "{}: D_o = {} cm, {}, {} kPa, L = {} cm",
                rank_name(*rank),
                cm(c.d_o_m),
                turns(c.turns),
                kpa(c.pressure_pa),
                trim(yl, 1)
            );
            lp.line(yl, false, LineKind::Candidate, Some(label.clone()));
            rp.line(yl, false, LineKind::Candidate, Some(label));
            if let Some(k) = c.stiffness_n_per_m {
                lp.marks.push((k / 1e3, yl));
            }
            rp.marks.push((c.force_n, yl));
        }
    }

    /// The subtitle: the sealed muscle, its charge and operating range, the model, then the notes.
    fn subtitle(&self) -> Vec<String> {
        let (a_lo, a_hi) = self.angles;
        vec![
            format!(
                "Sealed muscle, {}, d/D_o = {}: charged to {} kPa at 35°, then operated over {}°–{}° (each curve spans that range); gas {}·V^{} = const.",
                turns(self.turns),
                trim(self.fixture_ratio, 3),
                kpa(self.charge_pa),
                trim(a_lo.to_degrees(), 1),
                trim(a_hi.to_degrees(), 1),
                match self.physics {
                    Physics::Validated => "P_abs",
                    Physics::Thesis => "P (gauge)",
                },
                trim(self.polytropic_index, 2)
            ),
            match self.physics {
                Physics::Validated => "Force-based model with friction of a stretched muscle; stiffness dF/dL at constant gas mass. Longer = stretched = higher pressure.".into(),
                Physics::Thesis => format!("{}: force (5-16), stiffness (5-45) and the sealed gas law in gauge pressure on the cylinder's volume. Longer = stretched = higher pressure.", model_name(self.physics)),
            },
        ]
        .into_iter()
        .chain(self.notes.iter().cloned())
        .collect()
    }
}
