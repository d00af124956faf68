//! What a sweep computes once, before its cells: the roots of the pressure axis, and for the
//! full-stroke and isometric sweeps the reachable braid angles of every braid family (n, d/D_o).
//!
//! ## Why once per family
//! A family's muscles differ only in D_o at given n and d/D_o, and every length of the frustum
//! geometry (4-1…4-5) scales with it: L_y = π n D_o / sin θ_o, D_90 = L_y / (π n), d = (d/D_o) D_o,
//! L_z = max(D_max − d, d − D_min)/2 with D_max, D_min = D_90 sin θ_jc, D_90 sin θ_js (4-11), the
//! jamming angles fixed by the family's coverage N w/(L_y/n) (4-10). So sin β = (D − d)/(2 L_z), θ_e
//! and the sign of dL/dθ at a braid angle θ do not depend on D_o, and the reachable range
//! [θ_lo, θ_hi] that `geometry::frustum_angle_range` scans for (97 evaluations and two 60-step
//! bisections) is the same for the whole family, up to the rounding of the lengths. The plan finds
//! it once per family at D_o = 1 cm, with the lengths L(θ)/L_y on a table of angles from which the
//! full-stroke solver takes its first guess.
//!
//! A cell uses the family's range only where rounding cannot matter: an angle at least
//! [`EDGE_MARGIN`] inside it is inside the cell's own range. Where the answer depends on the edge
//! itself (a full stroke that ends at the shortest reachable length) the cell finds its own edge,
//! float by float from the family's ([`Plan::cell_upper_edge`]), which is where the bisection of
//! `frustum_angle_range` ends.

use crate::model::geometry::{self, Angle, Frustum};
use crate::spec::{CHARGE_ANGLE, THESIS_ANGLES};
use crate::spec::{Criterion, DesignSpec, Mode};
use rayon::prelude::*;

/// D_o at which a family's range is found, m (any value gives the same angles).
const REFERENCE_D_O_M: f64 = 0.01;

/// Angles on a family's table of lengths.
const TABLE_NODES: usize = 129;

/// How far inside a family's reachable range an angle must be for the cell to use the family's
/// range instead of its own, rad. The family's edges and a cell's differ by the rounding of the
/// lengths (about 10⁻¹⁵ rad); 10⁻⁷ rad is far above that and far below any grid step.
pub const EDGE_MARGIN: f64 = 1e-7;

/// The reachable braid angles of one family (n, d/D_o), and its lengths L/L_y on a table.
#[derive(Clone, Debug)]
pub struct Family {
    /// Smallest reachable middle braid angle, rad.
    pub lo: f64,
    /// Largest reachable middle braid angle, rad.
    pub hi: f64,
    /// True when the range reaches the full-contraction jamming angle θ_jc itself.
    pub hi_at_jamming: bool,
    /// L/L_y at `hi`.
    pub shortest: f64,
    /// (θ, L(θ)/L_y, dL/dθ / L_y) from the full-stroke rest angle to `hi`, L decreasing (empty
    /// unless the sweep is full-stroke with the rest angle inside the range).
    pub table: Vec<(f64, f64, f64)>,
}

impl Family {
    fn new(spec: &DesignSpec, turns: f64, ratio: f64) -> Option<Family> {
        let d = REFERENCE_D_O_M;
        let m = spec.family.build_unchecked(turns, d, ratio * d).ok()?;
        let jam = geometry::jamming_angles(&m.braid).ok()?;
        let f = Frustum::new(&m);
        let (lo, hi) = f.angle_range(jam)?;
        let ly = m.braid.fibre_length_m;
        let shortest = f.length(hi)?.0 / ly;
        let mut table = Vec::new();
        if let (Criterion::FullStroke { rest_angle }, Mode::Concentric { .. }) =
            (spec.criterion, &spec.mode)
            && rest_angle > lo + EDGE_MARGIN
            && rest_angle < hi - EDGE_MARGIN
        {
            for j in 0..TABLE_NODES {
                let t = rest_angle + (hi - rest_angle) * j as f64 / (TABLE_NODES - 1) as f64;
                match f.length(t) {
                    Some((l, dl)) if l.is_finite() => table.push((t, l / ly, dl / ly)),
                    _ => {}
                }
            }
            // The solver needs a decreasing table; anything else leaves the family without one.
            if table.windows(2).any(|w| w[1].1 >= w[0].1) {
                table.clear();
            }
        }
        Some(Family {
            lo,
            hi,
            hi_at_jamming: hi == jam.1,
            shortest,
            table,
        })
    }

    /// A first guess of the angle at which L/L_y = `x`: the inverse of the cubic Hermite
    /// interpolant of the table (values and analytic slopes) on the interval that holds `x`, by
    /// Newton's method on the polynomial from the linear guess. Within about 10⁻¹⁰ rad of the root
    /// away from the singular upper edge, so that the solver's first Newton step is usually its
    /// last. Only a guess: the solver brackets and converges on the model itself.
    pub fn guess(&self, x: f64) -> Option<f64> {
        let t = &self.table;
        if t.len() < 2 {
            return None;
        }
        // First node at or below x (lengths decrease along the table).
        let j = t.partition_point(|&(_, l, _)| l > x).clamp(1, t.len() - 1);
        let ((t0, l0, d0), (t1, l1, d1)) = (t[j - 1], t[j]);
        let w = ((l0 - x) / (l0 - l1)).clamp(0.0, 1.0);
        let linear = t0 + w * (t1 - t0);
        let h = t1 - t0;
        let (m0, m1) = (d0 * h, d1 * h);
        if !(m0.is_finite() && m1.is_finite()) {
            return Some(linear);
        }
        // H(u) = h00 l0 + h10 m0 + h01 l1 + h11 m1 on u ∈ [0, 1].
        let mut u = w;
        for _ in 0..3 {
            let (u2, u3) = (u * u, u * u * u);
            let hv = (2.0 * u3 - 3.0 * u2 + 1.0) * l0
                + (u3 - 2.0 * u2 + u) * m0
                + (-2.0 * u3 + 3.0 * u2) * l1
                + (u3 - u2) * m1;
            let hd = (6.0 * u2 - 6.0 * u) * l0
                + (3.0 * u2 - 4.0 * u + 1.0) * m0
                + (-6.0 * u2 + 6.0 * u) * l1
                + (3.0 * u2 - 2.0 * u) * m1;
            let next = u - (hv - x) / hd;
            if !(next.is_finite() && (0.0..=1.0).contains(&next)) {
                return Some(linear);
            }
            u = next;
        }
        Some(t0 + u * h)
    }
}

/// The per-sweep precomputation.
#[derive(Debug)]
pub struct Plan<'a> {
    spec: &'a DesignSpec,
    /// √max(P, 0) for each pressure of the grid.
    pub(crate) root_p: Vec<f64>,
    /// Each pressure's miss of the pressure limit (concentric: the grid pressure is the
    /// operating pressure), Pa, and that miss over the limit.
    pub(crate) pressure_misses: Vec<f64>,
    /// See `pressure_misses`.
    pub(crate) pressure_relative: Vec<f64>,
    /// Every pressure finite and at most `eval::BOUND` in magnitude.
    pub(crate) pressures_bounded: bool,
    /// The pressure axis does not decrease.
    pub(crate) pressures_ascending: bool,
    /// One entry per (n, d/D_o), n slowest; empty for the thesis criterion.
    families: Vec<Option<Family>>,
    /// The angles every cell evaluates, with their functions.
    pub(crate) angles: Angles,
    /// The family's bladder modulus for [`Inflation`](crate::model::bladder::Inflation), Pa.
    pub(crate) bladder_modulus_pa: f64,
    /// How long building the plan took, s (a run's `elapsed_s` counts it with the sweep).
    pub build_seconds: f64,
}

/// The braid angles every cell of a sweep evaluates, with their sine, cosine and sin 2θ
/// ([`Angle`]), computed once per sweep instead of once per cell.
#[derive(Debug)]
pub(crate) struct Angles {
    /// Thesis 6.1: rest (20°), force (30°) and contracted (40°).
    pub thesis: [Angle; 3],
    /// The full-stroke rest angle (the thesis rest angle otherwise).
    pub rest: Angle,
    /// The isometric charge angle (35°).
    pub charge: Angle,
    /// Each isometric operating angle θ and θ ± h with the stencil step h = [`STENCIL_STEP`].
    pub operating: Vec<[Angle; 3]>,
}

/// The stiffness stencil's step inside the reachable range, rad (`stiffness::stencil_step`).
pub(crate) const STENCIL_STEP: f64 = 1e-6;

impl<'a> Plan<'a> {
    /// The plan of a spec's sweep (the families in parallel, a few tens of µs each).
    pub fn new(spec: &'a DesignSpec) -> Plan<'a> {
        let t0 = std::time::Instant::now();
        let g = &spec.grid;
        let needs_range = matches!(
            (spec.criterion, &spec.mode),
            (_, Mode::Isometric { .. }) | (Criterion::FullStroke { .. }, Mode::Concentric { .. })
        );
        let families = if needs_range {
            let nr = g.fixture_ratio.len();
            (0..g.turns.len() * nr)
                .into_par_iter()
                .map(|i| Family::new(spec, g.turns[i / nr], g.fixture_ratio[i % nr]))
                .collect()
        } else {
            Vec::new()
        };
        let (pressure_misses, pressure_relative) = g
            .pressure_pa
            .iter()
            .map(|&p| {
                let m = super::eval::pressure_miss(spec, p);
                (m.pressure_pa, super::eval::relative(spec, &m)[1])
            })
            .unzip();
        let rest = match spec.criterion {
            Criterion::FullStroke { rest_angle } => rest_angle,
            Criterion::Thesis => THESIS_ANGLES.0,
        };
        let angles = Angles {
            thesis: [THESIS_ANGLES.0, THESIS_ANGLES.1, THESIS_ANGLES.2].map(Angle::new),
            rest: Angle::new(rest),
            charge: Angle::new(CHARGE_ANGLE),
            operating: g
                .operating_angle
                .iter()
                .map(|&t| [t, t + STENCIL_STEP, t - STENCIL_STEP].map(Angle::new))
                .collect(),
        };
        Plan {
            build_seconds: t0.elapsed().as_secs_f64(),
            spec,
            angles,
            bladder_modulus_pa: spec.family.bladder_modulus_pa(),
            root_p: g.pressure_pa.iter().map(|p| p.max(0.0).sqrt()).collect(),
            pressure_misses,
            pressure_relative,
            pressures_bounded: g.pressure_pa.iter().all(|p| p.abs() <= super::eval::BOUND),
            pressures_ascending: g.pressure_pa.windows(2).all(|w| w[0] <= w[1]),
            families,
        }
    }

    /// The spec swept.
    pub fn spec(&self) -> &'a DesignSpec {
        self.spec
    }

    /// The family of cell `cell`, if its range was found.
    pub fn family(&self, cell: u64) -> Option<&Family> {
        let g = &self.spec.grid;
        let (nr, nd) = (g.fixture_ratio.len() as u64, g.d_o_m.len() as u64);
        let r = cell % nr;
        let n = cell / (nr * nd);
        self.families.get((n * nr + r) as usize)?.as_ref()
    }

    /// The upper edge of the reachable range of the cell's own muscle (evaluator `f`, jamming
    /// angles `jam`), as `geometry::frustum_angle_range` finds it: θ_jc itself when the family's
    /// range reaches it, otherwise the last admissible float, found by stepping float by float
    /// from the family's edge. `None` if that takes more than 64 steps (then the cell is left to
    /// the direct evaluation).
    pub fn cell_upper_edge(fam: &Family, f: &Frustum, jam: (f64, f64)) -> Option<f64> {
        if fam.hi_at_jamming {
            // The scan's last angle, as frustum_angle_range computes it.
            let (js, jc) = jam;
            let last = js + (jc - js) * 96.0 / 96.0;
            return f.admissible(last).then_some(jc);
        }
        let mut t = fam.hi;
        if f.admissible(t) {
            for _ in 0..64 {
                let up = t.next_up();
                if !f.admissible(up) {
                    return Some(t);
                }
                t = up;
            }
        } else {
            for _ in 0..64 {
                t = t.next_down();
                if f.admissible(t) {
                    return Some(t);
                }
            }
        }
        None
    }
}
