//! `bpm validate --floor`: the error the rows themselves leave to any model of the state.
//!
//! ## Why
//! A static model predicts a muscle's force from its state. For prototypes of one braid (D_o),
//! fixture (d) and bladder (B) that differ only in their turns n, the cylindrical state at a
//! length L is c = L / L_y = cos θ (4-2, with L_y = π n D_o / sin θ_o, 4-1): D = D_90 sin θ is
//! the same, and so is every term per unit length (walls, bladder strains, crossings, the
//! bladder's axial strain L / L_o = c / cos θ_o). Two isometric rows at the same c and pressure
//! are therefore the same state, and every model whose force depends on the state — the three
//! cylindrical models exactly, the force-based one up to its end cones, which vanish where
//! D = d and grow with D − d — must give them one force. What separates their measurements is
//! what regression calls *pure error*: no such model can remove it, however good its physics.
//! Likewise a hanging mass m at a supply pressure P stops every prototype of one braid, fixture
//! and bladder at one state c_eq, whatever its n, so their contractions L_0 − c_eq L_y are tied.
//! (The force-based model's bladder compression depends on the state it was inflated at, L_0 / L_y,
//! too ([`Inflation`](crate::model::bladder::Inflation)); for a bladder the braid stretches round
//! it is nil, for a folded one the concentric floor binds only models of the state.)
//!
//! Knowing that floor tells a designer, before any model is blamed, how much of a validation
//! error is in the data. On the thesis tables it is large: `bpm validate --floor`.
//!
//! ## What is computed (no model is evaluated)
//! Rows are grouped into *replicates*: isometric rows of one (D_o, d, B, P) whose c agree within
//! [`STATE_TOLERANCE`]; concentric rows of one (D_o, d, B, P, m). A group of one row can be fitted
//! exactly by some model and is left out. For each group:
//!
//! - **least-squares split**: the one force X that minimises Σ ((X − F_i) / F_max,i)² (errors in
//!   % of each prototype's largest force), and the one c_eq that minimises
//!   Σ (L_0,i − c_eq L_y,i − s_i)² (contractions s_i, cm): the per-prototype figures at it;
//! - **MAPE floor**: min_X Σ |X − F_i| / F_i over each group (a weighted median), divided by
//!   all isometric rows: a strict lower bound on any such model's isometric MAPE;
//! - **MAE floor**: min Σ |L_0,i − c L_y,i − s_i| (a weighted median of (L_0,i − s_i) / L_y,i
//!   with weights L_y,i), divided by all concentric rows: a strict lower bound on the MAE;
//! - **minimax**: the smallest t such that one value per group keeps *every* prototype's RMS
//!   force error within t % of its largest force (respectively every prototype's mean
//!   contraction bias within ±t cm), by bisection on t with alternating projections onto the
//!   convex sets of the constraints (ellipsoids for the RMS, slabs for the bias). A target
//!   below it is out of reach of every model of the state on these rows.
//!
//! ## The recorded-state check (when the table carries the thesis's Chou–Hannaford error)
//! Chou–Hannaford (2-14) has no parameter beyond the row's own n, D_o and L, so its error at a
//! row is a property of the row. The thesis quotes it as an RMS over the 0–207 kPa ramp
//! (`thesis_chou_hannaford_rms_n`). Its end-point error |F_CH(L) − F_max| recomputed here is
//! within 0.86–1.58 × that RMS on 22 of the 24 shipped rows; a ratio far from the others says
//! the row's recorded (L, F_max) is not the state the thesis computed from.

use super::{isometric_bladder_m, v};
use crate::data::Table;
use crate::model::force::ChouHannaford;
use crate::model::muscle::fibre_length;
use crate::model::{ForceModel, GaugePressure, Motion, Muscle};

/// Two isometric rows are one state when their c = L / L_y differ by at most this fraction of
/// c (0.05 %: 0.1 mm in 20 cm, below the 1 mm the tables record).
pub const STATE_TOLERANCE: f64 = 5e-4;

/// One prototype's isometric figures at the least-squares split.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct IsometricPrototypeFloor {
    /// Prototype key, e.g. `n1_D1.9_E2.5_B2`.
    pub prototype: String,
    /// Its isometric rows (all of them: the RMS is over every row).
    pub rows: usize,
    /// Of those, rows that share their state with another row.
    pub replicate_rows: usize,
    /// RMS force error at the least-squares split, N.
    pub rms_n: f64,
    /// The same as % of the prototype's largest measured force.
    pub rms_pct_of_max: f64,
}

/// The isometric floor.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct IsometricFloor {
    /// Replicate groups (two rows or more in one state).
    pub groups: usize,
    /// Isometric rows with a measured force.
    pub rows: usize,
    /// Per prototype, in table order.
    pub per_prototype: Vec<IsometricPrototypeFloor>,
    /// Strict lower bound on the isometric MAPE of any model of the state, %.
    pub mape_floor_pct: f64,
    /// Smallest possible largest per-prototype RMS, % of that prototype's largest force.
    pub minimax_rms_pct_of_max: f64,
}

/// One prototype's concentric figures at the least-squares split.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ConcentricPrototypeFloor {
    /// Prototype key.
    pub prototype: String,
    /// Its concentric rows.
    pub rows: usize,
    /// Of those, rows that share their load case with another prototype's row.
    pub replicate_rows: usize,
    /// Mean signed contraction error (predicted − measured), cm.
    pub bias_cm: f64,
    /// Mean absolute contraction error, cm.
    pub mae_cm: f64,
}

/// The concentric floor.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ConcentricFloor {
    /// Replicate groups (two rows or more of one load case).
    pub groups: usize,
    /// Concentric rows with a measured contraction.
    pub rows: usize,
    /// Per prototype, in table order.
    pub per_prototype: Vec<ConcentricPrototypeFloor>,
    /// Strict lower bound on the contraction MAE of any model of the state, cm.
    pub mae_floor_cm: f64,
    /// Smallest possible largest |mean bias| over the prototypes, cm.
    pub minimax_abs_bias_cm: f64,
}

/// One row of the recorded-state check.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct StateCheck {
    /// Row number in the table (1-based, as in the rest of the report).
    pub row: usize,
    /// Prototype key.
    pub prototype: String,
    /// Recorded length, cm.
    pub length_cm: f64,
    /// |F_CH(L) − F_max| at the end point, N.
    pub chou_hannaford_error_n: f64,
    /// The thesis's Chou–Hannaford RMS over its pressure ramp, N.
    pub thesis_chou_hannaford_rms_n: f64,
    /// The first over the second (dimensionless).
    pub ratio: f64,
}

/// Everything `--floor` reports.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct Floor {
    /// Isometric floor, when the isometric table has replicate rows.
    pub isometric: Option<IsometricFloor>,
    /// Concentric floor, when the concentric table has replicate rows.
    pub concentric: Option<ConcentricFloor>,
    /// The recorded-state check, per isometric row, when the table has the thesis's CH column.
    pub recorded_state: Vec<StateCheck>,
    /// What the rows ask of an end effect ([`super::ends`]); empty from [`floor`], which sees
    /// only the tables: [`Validation::add_floor`](super::Validation::add_floor) fills it from the
    /// validated rows.
    pub ends: Vec<super::ends::EndOffset>,
}

/// Index of `thesis_chou_hannaford_rms_n` in [`ISOMETRIC_COLUMNS`](super::ISOMETRIC_COLUMNS).
const THESIS_CH_COLUMN: usize = 8;

/// The floor of the given tables (either may be absent).
pub fn floor(isometric: Option<&Table>, concentric: Option<&Table>) -> Floor {
    Floor {
        isometric: isometric.and_then(isometric_floor),
        concentric: concentric.and_then(concentric_floor),
        recorded_state: isometric.map(recorded_state).unwrap_or_default(),
        ends: Vec::new(),
    }
}

/// A measured isometric row: prototype, state key and force.
struct IsoPoint {
    prototype: String,
    /// (D_o, d, B, P) as written, for grouping.
    case: [f64; 4],
    c: f64,
    force: f64,
}

fn iso_points(t: &Table) -> Vec<IsoPoint> {
    t.rows
        .iter()
        .filter_map(|r| {
            let (n, d_o, end, p, l) = (v(r, 0), v(r, 1), v(r, 2), v(r, 3), v(r, 4));
            let b = isometric_bladder_m(r) * 100.0;
            Some(IsoPoint {
                prototype: super::prototype_key(n, d_o, end, b),
                case: [d_o, end, b, p],
                c: l / fibre_length(n, d_o),
                force: r.values[5]?,
            })
        })
        .collect()
}

/// Groups of indices into `cases` with equal case and, when `state` is given, states within
/// [`STATE_TOLERANCE`] of their neighbour; groups of one are dropped. Deterministic: groups in
/// order of their first member.
fn replicate_groups(cases: &[Vec<f64>], state: Option<&[f64]>) -> Vec<Vec<usize>> {
    let mut order: Vec<usize> = (0..cases.len()).collect();
    order.sort_by(|&a, &b| {
        let state_order = state.map_or(std::cmp::Ordering::Equal, |s| s[a].total_cmp(&s[b]));
        cases[a]
            .partial_cmp(&cases[b])
            .unwrap_or(std::cmp::Ordering::Equal)
            .then(state_order)
            .then(a.cmp(&b))
    });
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for &i in &order {
        let joins = groups.last().is_some_and(|g| {
            let j = *g.last().expect("groups are not empty");
            cases[j] == cases[i]
                && state.is_none_or(|s| (s[i] - s[j]).abs() <= STATE_TOLERANCE * s[j].abs())
        });
        match groups.last_mut() {
            Some(g) if joins => g.push(i),
            _ => groups.push(vec![i]),
        }
    }
    groups.retain(|g| g.len() > 1);
    groups.sort_by_key(|g| *g.iter().min().expect("groups are not empty"));
    groups
}

/// min_x Σ w_i |x − r_i| over the points (r_i, w_i), w_i > 0: the sum at the weighted median.
fn weighted_median_spread(points: &mut [(f64, f64)]) -> f64 {
    points.sort_by(|a, b| a.0.total_cmp(&b.0));
    let half = points.iter().map(|p| p.1).sum::<f64>() / 2.0;
    let mut acc = 0.0;
    let mut x = points[0].0;
    for &(r, w) in points.iter() {
        acc += w;
        x = r;
        if acc >= half {
            break;
        }
    }
    points.iter().map(|&(r, w)| w * (x - r).abs()).sum()
}

/// The prototypes of a table's points: their keys in order of first appearance, and each
/// point's index into them.
struct Members {
    names: Vec<String>,
    of: Vec<usize>,
}

impl Members {
    fn of<'a>(keys: impl Iterator<Item = &'a str>) -> Members {
        let mut names: Vec<String> = Vec::new();
        let mut of = Vec::new();
        for k in keys {
            let i = match names.iter().position(|n| n == k) {
                Some(i) => i,
                None => {
                    names.push(k.to_string());
                    names.len() - 1
                }
            };
            of.push(i);
        }
        Members { names, of }
    }

    /// Points of prototype `k`.
    fn count(&self, k: usize) -> usize {
        self.of.iter().filter(|q| **q == k).count()
    }

    /// The points of prototype `k` in group `g`.
    fn in_group<'a>(&'a self, g: &'a [usize], k: usize) -> impl Iterator<Item = usize> + 'a {
        g.iter().copied().filter(move |&i| self.of[i] == k)
    }
}

fn isometric_floor(t: &Table) -> Option<IsometricFloor> {
    let pts = iso_points(t);
    let cases: Vec<Vec<f64>> = pts.iter().map(|p| p.case.to_vec()).collect();
    let states: Vec<f64> = pts.iter().map(|p| p.c).collect();
    let groups = replicate_groups(&cases, Some(&states));
    if groups.is_empty() {
        return None;
    }
    let who = Members::of(pts.iter().map(|p| p.prototype.as_str()));
    let max: Vec<f64> = (0..who.names.len())
        .map(|k| {
            (0..pts.len())
                .filter(|&i| who.of[i] == k)
                .map(|i| pts[i].force)
                .fold(0.0, f64::max)
        })
        .collect();
    let force: Vec<f64> = pts.iter().map(|p| p.force).collect();
    let (per_prototype, mape_sum) = isometric_split(&force, &groups, &who, &max);
    Some(IsometricFloor {
        groups: groups.len(),
        rows: pts.len(),
        per_prototype,
        mape_floor_pct: mape_sum / pts.len() as f64 * 100.0,
        minimax_rms_pct_of_max: isometric_minimax(&force, &groups, &who, &max),
    })
}

/// The least-squares split in % of each prototype's largest force `max`, per prototype, and
/// Σ over the groups of min_X Σ |X − F_i| / F_i (the MAPE floor's numerator).
fn isometric_split(
    force: &[f64],
    groups: &[Vec<usize>],
    who: &Members,
    max: &[f64],
) -> (Vec<IsometricPrototypeFloor>, f64) {
    let mut sq = vec![0.0; who.names.len()];
    let mut replicate = vec![0usize; who.names.len()];
    let mut mape_sum = 0.0;
    for g in groups {
        let w = |i: usize| 1.0 / max[who.of[i]].powi(2);
        let x =
            g.iter().map(|&i| w(i) * force[i]).sum::<f64>() / g.iter().map(|&i| w(i)).sum::<f64>();
        for &i in g {
            sq[who.of[i]] += (x - force[i]).powi(2);
            replicate[who.of[i]] += 1;
        }
        let mut med: Vec<(f64, f64)> = g.iter().map(|&i| (force[i], 1.0 / force[i])).collect();
        mape_sum += weighted_median_spread(&mut med);
    }
    let per_prototype = who
        .names
        .iter()
        .enumerate()
        .map(|(k, name)| {
            let rms = (sq[k] / who.count(k) as f64).sqrt();
            IsometricPrototypeFloor {
                prototype: name.clone(),
                rows: who.count(k),
                replicate_rows: replicate[k],
                rms_n: rms,
                rms_pct_of_max: rms / max[k] * 100.0,
            }
        })
        .collect();
    (per_prototype, mape_sum)
}

/// The smallest largest per-prototype RMS (% of its largest force) over one value per group:
/// one ellipsoid per prototype in the space of the group values.
fn isometric_minimax(force: &[f64], groups: &[Vec<usize>], who: &Members, max: &[f64]) -> f64 {
    let sets: Vec<Ellipsoid> = (0..who.names.len())
        .map(|k| {
            let terms: Vec<(usize, f64)> = groups
                .iter()
                .enumerate()
                .flat_map(|(gi, g)| who.in_group(g, k).map(move |i| (gi, force[i])))
                .collect();
            Ellipsoid::new(&terms, who.count(k) as f64 * (max[k] / 100.0).powi(2))
        })
        .collect();
    let start: Vec<f64> = groups
        .iter()
        .map(|g| g.iter().map(|&i| force[i]).sum::<f64>() / g.len() as f64)
        .collect();
    let hi = per_prototype_max(&sets, &start);
    bisect(hi, &start, |t, x| {
        project_until_feasible(x, |x| sets.iter().map(|s| s.project(x, t)).sum())
    })
}

/// Σ_i (x_{g_i} − F_i)² ≤ scale · t²: one prototype's RMS within t (in the unit `scale` sets).
/// With k_g of its rows, of mean a_g, in group g, the sum is Σ_g k_g (x_g − a_g)² + S, S the
/// scatter of its own rows within their groups.
struct Ellipsoid {
    /// (group, rows k_g, mean a_g) of the prototype's replicate rows.
    groups: Vec<(usize, f64, f64)>,
    /// S, in the unit of the values squared.
    scatter: f64,
    /// Rows × (unit of t)², so that the bound is scale · t².
    scale: f64,
}

impl Ellipsoid {
    /// From (group, measured value) of each replicate row of the prototype.
    fn new(terms: &[(usize, f64)], scale: f64) -> Ellipsoid {
        let mut groups: Vec<(usize, f64, f64)> = Vec::new();
        for &(g, f) in terms {
            match groups.iter_mut().find(|e| e.0 == g) {
                Some(e) => {
                    e.1 += 1.0;
                    e.2 += f;
                }
                None => groups.push((g, 1.0, f)),
            }
        }
        for e in &mut groups {
            e.2 /= e.1;
        }
        let scatter = terms
            .iter()
            .map(|&(g, f)| {
                let a = groups.iter().find(|e| e.0 == g).expect("grouped").2;
                (f - a).powi(2)
            })
            .sum();
        Ellipsoid {
            groups,
            scatter,
            scale,
        }
    }

    /// Σ_g k_g (x_g − a_g)² / (1 + λ k_g)²: the distance term after a step λ.
    fn spread(&self, x: &[f64], lam: f64) -> f64 {
        self.groups
            .iter()
            .map(|&(g, k, a)| k * ((x[g] - a) / (1.0 + lam * k)).powi(2))
            .sum()
    }

    /// The smallest t the prototype meets at `x`.
    fn level(&self, x: &[f64]) -> f64 {
        ((self.spread(x, 0.0) + self.scatter) / self.scale).sqrt()
    }

    /// Project `x` onto the set at level `t`; returns the violation before projecting (≥ 0,
    /// in the unit of t²). The projection is x_g' = (x_g + λ k_g a_g) / (1 + λ k_g) for the
    /// λ ≥ 0 on the boundary, found by bisection (the spread decreases with λ).
    fn project(&self, x: &mut [f64], t: f64) -> f64 {
        let r2 = (self.scale * t * t - self.scatter).max(0.0);
        let excess = self.spread(x, 0.0) - r2;
        if excess <= 0.0 {
            return 0.0;
        }
        let (mut lo, mut hi) = (0.0, 1.0);
        while self.spread(x, hi) > r2 && hi < 1e30 {
            hi *= 2.0;
        }
        for _ in 0..64 {
            let mid = 0.5 * (lo + hi);
            if self.spread(x, mid) > r2 {
                lo = mid
            } else {
                hi = mid
            }
        }
        for &(g, k, a) in &self.groups {
            x[g] = (x[g] + hi * k * a) / (1.0 + hi * k);
        }
        excess / self.scale
    }
}

fn per_prototype_max(sets: &[Ellipsoid], x: &[f64]) -> f64 {
    sets.iter().map(|s| s.level(x)).fold(0.0, f64::max)
}

/// Alternating projections from `x` (`sweep` projects onto every set once and returns the
/// summed violation); true when a sweep finds `x` inside every set (within 10⁻¹² relative).
fn project_until_feasible(x: &mut [f64], mut sweep: impl FnMut(&mut [f64]) -> f64) -> bool {
    for _ in 0..5_000 {
        if sweep(x) <= 1e-12 {
            return true;
        }
    }
    false
}

/// Smallest t in [0, hi] (to 10⁻⁴ of hi) for which `feasible(t, x)` holds, starting each test
/// from `start`; `hi` itself is known to be feasible.
fn bisect(hi: f64, start: &[f64], mut feasible: impl FnMut(f64, &mut [f64]) -> bool) -> f64 {
    let (mut lo, mut hi) = (0.0, hi);
    let tol = 1e-4 * hi.max(1e-12);
    while hi - lo > tol {
        let mid = 0.5 * (lo + hi);
        let mut x = start.to_vec();
        if feasible(mid, &mut x) {
            hi = mid
        } else {
            lo = mid
        }
    }
    hi
}

/// A measured concentric row: prototype, load case, L_y, L_0 and the contraction, cm.
struct ConPoint {
    prototype: String,
    case: [f64; 5],
    fibre_cm: f64,
    deflated_cm: f64,
    contraction_cm: f64,
}

fn concentric_floor(t: &Table) -> Option<ConcentricFloor> {
    let pts = con_points(t);
    let cases: Vec<Vec<f64>> = pts.iter().map(|p| p.case.to_vec()).collect();
    let groups = replicate_groups(&cases, None);
    if groups.is_empty() {
        return None;
    }
    let who = Members::of(pts.iter().map(|p| p.prototype.as_str()));
    // Row i at state c predicts L_0 − c L_y; its error is r_i − c L_y with r_i = L_0 − s.
    let r: Vec<f64> = pts
        .iter()
        .map(|p| p.deflated_cm - p.contraction_cm)
        .collect();
    let ly: Vec<f64> = pts.iter().map(|p| p.fibre_cm).collect();
    let (per_prototype, mae_sum) = concentric_split(&r, &ly, &groups, &who);
    Some(ConcentricFloor {
        groups: groups.len(),
        rows: pts.len(),
        per_prototype,
        mae_floor_cm: mae_sum / pts.len() as f64,
        minimax_abs_bias_cm: concentric_minimax(&r, &ly, &groups, &who),
    })
}

fn con_points(t: &Table) -> Vec<ConPoint> {
    t.rows
        .iter()
        .filter_map(|r| {
            let (n, d_o, end, p, m, b, l0) = (
                v(r, 0),
                v(r, 1),
                v(r, 2),
                v(r, 3),
                v(r, 4),
                v(r, 5),
                v(r, 6),
            );
            Some(ConPoint {
                prototype: super::prototype_key(n, d_o, end, b),
                case: [d_o, end, b, p, m],
                fibre_cm: fibre_length(n, d_o),
                deflated_cm: l0,
                contraction_cm: r.values[7]?,
            })
        })
        .collect()
}

/// The least-squares state of each group, c = Σ r_i L_y,i / Σ L_y,i²: the per-prototype bias
/// and MAE at it, and Σ over the groups of min_c Σ |r_i − c L_y,i| (the MAE floor's numerator).
fn concentric_split(
    r: &[f64],
    ly: &[f64],
    groups: &[Vec<usize>],
    who: &Members,
) -> (Vec<ConcentricPrototypeFloor>, f64) {
    let mut sum = vec![0.0; who.names.len()];
    let mut abs = vec![0.0; who.names.len()];
    let mut replicate = vec![0usize; who.names.len()];
    let mut mae_sum = 0.0;
    for g in groups {
        let c = least_squares_state(r, ly, g);
        for &i in g {
            let e = r[i] - c * ly[i];
            sum[who.of[i]] += e;
            abs[who.of[i]] += e.abs();
            replicate[who.of[i]] += 1;
        }
        let mut med: Vec<(f64, f64)> = g.iter().map(|&i| (r[i] / ly[i], ly[i])).collect();
        mae_sum += weighted_median_spread(&mut med);
    }
    let per_prototype = who
        .names
        .iter()
        .enumerate()
        .map(|(k, name)| ConcentricPrototypeFloor {
            prototype: name.clone(),
            rows: who.count(k),
            replicate_rows: replicate[k],
            bias_cm: sum[k] / who.count(k) as f64,
            mae_cm: abs[k] / who.count(k) as f64,
        })
        .collect();
    (per_prototype, mae_sum)
}

fn least_squares_state(r: &[f64], ly: &[f64], g: &[usize]) -> f64 {
    g.iter().map(|&i| r[i] * ly[i]).sum::<f64>() / g.iter().map(|&i| ly[i] * ly[i]).sum::<f64>()
}

/// The smallest largest |mean bias| over one state per group: bias_k(c) = (Σ_{i of k} r_i −
/// Σ c_g L_y,i) / rows_k, a slab per prototype.
fn concentric_minimax(r: &[f64], ly: &[f64], groups: &[Vec<usize>], who: &Members) -> f64 {
    let slabs: Vec<Slab> = (0..who.names.len())
        .map(|k| {
            let rows = who.count(k) as f64;
            let mut a = vec![0.0; groups.len()];
            let mut b = 0.0;
            for (gi, g) in groups.iter().enumerate() {
                for i in who.in_group(g, k) {
                    a[gi] += ly[i] / rows;
                    b += r[i] / rows;
                }
            }
            Slab { a, b }
        })
        .filter(|s| s.a.iter().any(|&x| x != 0.0))
        .collect();
    let start: Vec<f64> = groups
        .iter()
        .map(|g| least_squares_state(r, ly, g))
        .collect();
    let hi = slabs
        .iter()
        .map(|s| s.bias(&start).abs())
        .fold(0.0, f64::max);
    bisect(hi, &start, |t, x| {
        project_until_feasible(x, |x| slabs.iter().map(|s| s.project(x, t)).sum())
    })
}

/// |b − a·x| ≤ t: one prototype's mean contraction bias within ±t cm.
struct Slab {
    a: Vec<f64>,
    b: f64,
}

impl Slab {
    /// The bias at `x` (predicted − measured), cm.
    fn bias(&self, x: &[f64]) -> f64 {
        self.b - self.a.iter().zip(x).map(|(a, x)| a * x).sum::<f64>()
    }

    /// Project `x` onto the slab at half-width `t`; returns the violation before projecting.
    fn project(&self, x: &mut [f64], t: f64) -> f64 {
        let bias = self.bias(x);
        let excess = bias.abs() - t;
        if excess <= 0.0 {
            return 0.0;
        }
        let norm2: f64 = self.a.iter().map(|a| a * a).sum();
        // Moving x along a changes the bias by −a·dx: bring it back to ±t.
        let step = bias.signum() * excess / norm2;
        for (xi, ai) in x.iter_mut().zip(&self.a) {
            *xi += step * ai;
        }
        excess
    }
}

fn recorded_state(t: &Table) -> Vec<StateCheck> {
    t.rows
        .iter()
        .filter_map(|r| {
            let thesis = r.values.get(THESIS_CH_COLUMN).copied().flatten()?;
            let measured = r.values[5]?;
            let (n, d_o, end, p, l) = (v(r, 0), v(r, 1), v(r, 2), v(r, 3), v(r, 4));
            let b_m = isometric_bladder_m(r);
            let b = b_m * 100.0;
            let m = Muscle::doumit_pet(n, d_o / 100.0, end / 100.0, b_m).ok()?;
            let ch = ChouHannaford
                .force_at_length(&m, l / 100.0, GaugePressure(p * 1e3), Motion::Frictionless)
                .ok()?;
            let err = (ch - measured).abs();
            Some(StateCheck {
                row: r.row,
                prototype: super::prototype_key(n, d_o, end, b),
                length_cm: l,
                chou_hannaford_error_n: err,
                thesis_chou_hannaford_rms_n: thesis,
                ratio: err / thesis,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::parse_table;
    use crate::validate::{CONCENTRIC_COLUMNS, ISOMETRIC_COLUMNS};
    use approx::assert_relative_eq;

    fn iso(text: &str) -> Table {
        parse_table("test", text, &ISOMETRIC_COLUMNS).unwrap()
    }

    #[test]
    fn replicates_of_one_state_share_one_value() {
        // n1 at 15.5 cm and n2 at 31.0 cm are one state (c = 0.888); 700 and 600 N, largest
        // forces 700 and 600 (each prototype's only row): the split in % of max weights them
        // 1/700² and 1/600², X = (700/700² + 600/600²)/(1/700² + 1/600²) = 642.4 N.
        let t = iso("n,d_o_cm,end_cm,pressure_kpa,length_cm,max_force_n\n\
                     1,1.9,2.5,207,15.5,700\n2,1.9,2.5,207,31.0,600\n3,1.9,2.5,207,40.0,300\n");
        let f = isometric_floor(&t).unwrap();
        assert_eq!(f.groups, 1);
        let x = (1.0 / 700.0 + 1.0 / 600.0) / (1.0 / 700f64.powi(2) + 1.0 / 600f64.powi(2));
        assert_relative_eq!(f.per_prototype[0].rms_n, 700.0 - x, epsilon = 1e-9);
        assert_relative_eq!(f.per_prototype[1].rms_n, x - 600.0, epsilon = 1e-9);
        assert_eq!(f.per_prototype[2].rms_n, 0.0); // alone in its state: fitted exactly
        // MAPE floor: the weighted median with weights 1/F is 600 (weight 1/600 > 1/700), so
        // Σ|X − F|/F = 100/700, over 3 rows.
        assert_relative_eq!(
            f.mape_floor_pct,
            100.0 / 700.0 / 3.0 * 100.0,
            epsilon = 1e-9
        );
        // Minimax: equal % of max, (700 − X)/700 = (X − 600)/600 → X = 646.15, 7.69 %.
        let x = 2.0 / (1.0 / 700.0 + 1.0 / 600.0);
        assert_relative_eq!(
            f.minimax_rms_pct_of_max,
            (700.0 - x) / 700.0 * 100.0,
            max_relative = 2e-4
        );
    }

    #[test]
    fn different_pressures_or_states_are_not_replicates() {
        let t = iso("n,d_o_cm,end_cm,pressure_kpa,length_cm,max_force_n\n\
                     1,1.9,2.5,207,15.5,700\n2,1.9,2.5,138,31.0,600\n2,1.9,2.5,207,31.1,600\n");
        assert!(isometric_floor(&t).is_none());
    }

    #[test]
    fn concentric_minimax_trades_bias_between_turns() {
        // One load case, two prototypes with L_y = 17.45 and 34.90 cm; r = L_0 − s gives
        // states r/L_y of 0.70 and 0.66. Minimax bias: |b_1 − 17.45 c| = |b_2 − 34.9 c| with
        // opposite signs → c = (r_1 + r_2)/(17.45 + 34.9).
        let ly1 = fibre_length(1.0, 1.9);
        let ly2 = fibre_length(2.0, 1.9);
        let (s1, s2) = (16.0 - 0.70 * ly1, 32.0 - 0.66 * ly2);
        let text = format!(
            "n,d_o_cm,end_cm,supply_kpa,mass_kg,bladder_cm,deflated_length_cm,contraction_cm\n\
             1,1.9,1.3,207,2.3,2.0,16.0,{s1}\n2,1.9,1.3,207,2.3,2.0,32.0,{s2}\n"
        );
        let t = parse_table("test", &text, &CONCENTRIC_COLUMNS).unwrap();
        let f = concentric_floor(&t).unwrap();
        let c = (0.70 * ly1 + 0.66 * ly2) / (ly1 + ly2);
        let expect = (0.70 * ly1 - c * ly1).abs();
        assert_relative_eq!(f.minimax_abs_bias_cm, expect, max_relative = 2e-4);
        // Least squares: c = Σ r L_y / Σ L_y²; the biases have opposite signs.
        let b = &f.per_prototype;
        assert!(b[0].bias_cm > 0.0 && b[1].bias_cm < 0.0, "{b:?}");
        assert!(b[0].bias_cm.abs() > expect && b[1].bias_cm.abs() < expect);
    }

    #[test]
    fn chou_hannaford_check_recomputes_the_end_point_error() {
        // n2_D1.9 at 31.0 cm and 207 kPa: F_CH = 685.5 N (the hand value of force.rs at θ
        // with cos θ = 31.0/34.905); measured 561 → 124.5 N over the thesis's 114.6 N.
        let t = iso(
            "n,d_o_cm,end_cm,pressure_kpa,length_cm,max_force_n,bladder_cm,\
                     thesis_force_model_rms_n,thesis_chou_hannaford_rms_n\n\
                     2,1.9,2.5,207,31.0,561,,14.2,114.6\n",
        );
        let s = &recorded_state(&t)[0];
        assert_relative_eq!(s.chou_hannaford_error_n, 124.5, epsilon = 0.1);
        assert_relative_eq!(s.ratio, 124.5 / 114.6, epsilon = 1e-3);
    }
}
