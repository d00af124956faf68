//! `bpm validate --floor`, second part: what the rows ask of an end effect.
//!
//! ## Why
//! The floor ([`super::floor`]) bounds every model whose force depends on the muscle's state
//! c = L / L_y only. What such a model cannot remove could still be an *end effect*: the two
//! fixtures and the ends beside them are the same for a short muscle and a long one, so they
//! hold a fixed length b that a model of the state does not have. A muscle with ends is then at
//! the state of the middle (L − b) / L_y, and prototypes of one braid (D_o), fixture (d) and
//! bladder (B) that differ only in their turns n reach one force, or stop under one load, at
//! lengths L = a·n + b (L_y = π n D_o / sin θ_o ∝ n, 4-1): a straight line in n whose intercept
//! is the end effect. A model of the state has b = 0.
//!
//! The ends are part of the muscle, not of the test: one muscle's b has one sign in every test
//! (its size may move with the force, as the ends' shape does). Measuring b from the rows for
//! each test, next to what the force-based model gives on the same rows, says whether some end
//! effect could close the gap that the floor leaves, and which sign it would need.
//!
//! ## What is computed (one straight line per force level or load case)
//! - **Isometric** (groups of one D_o, d, B and pressure with two turns or more): each prototype's
//!   length at a force F by linear interpolation between its rows (rows whose force does not
//!   grow with the length leave the prototype out), at [`FORCE_LEVELS`] forces evenly inside the
//!   range every prototype of the group measured; the model's, the same way from its forces at
//!   the same rows.
//! - **Concentric** (load cases of one D_o, d, B, supply pressure and mass with two turns or
//!   more): each row's final length L_0 − s, measured and predicted.
//! - b is the least-squares intercept of L on n, in cm.

use super::{ModelId, RowResult, prediction};

/// Force levels per isometric group, evenly spaced strictly inside the common measured range.
pub const FORCE_LEVELS: usize = 8;

/// One fitted straight line L = a·n + b.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct EndOffset {
    /// `isometric` (equal force) or `concentric` (equal load).
    pub test: &'static str,
    /// The braid, fixture and bladder, e.g. `D1.9_E2.5_B2`.
    pub muscle: String,
    /// Gauge pressure of the test (isometric) or of the supply (concentric), kPa.
    pub pressure_kpa: f64,
    /// The force level, N (isometric lines).
    pub force_n: Option<f64>,
    /// The hanging mass, kg (concentric lines).
    pub mass_kg: Option<f64>,
    /// Turns n of the prototypes on the line, in table order.
    pub turns: Vec<f64>,
    /// The measured intercept b, cm.
    pub measured_b_cm: f64,
    /// The force-based model's intercept on the same rows, cm; `None` when it was not run or did
    /// not reach the level on every prototype.
    pub force_based_b_cm: Option<f64>,
}

/// The least-squares intercept b of y = a x + b; `None` unless x takes two values or more.
pub fn intercept(x: &[f64], y: &[f64]) -> Option<f64> {
    let k = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / k, y.iter().sum::<f64>() / k);
    let sxx: f64 = x.iter().map(|xi| (xi - mx) * (xi - mx)).sum();
    let sxy: f64 = x.iter().zip(y).map(|(xi, yi)| (xi - mx) * (yi - my)).sum();
    (sxx > 0.0).then(|| my - sxy / sxx * mx)
}

/// The length at which the points (L, F), sorted by L with F strictly increasing, reach `force`
/// by linear interpolation; `None` outside their range.
pub fn length_at(points: &[(f64, f64)], force: f64) -> Option<f64> {
    points.windows(2).find_map(|w| {
        let ((l0, f0), (l1, f1)) = (w[0], w[1]);
        (f0 <= force && force <= f1).then(|| l0 + (force - f0) / (f1 - f0) * (l1 - l0))
    })
}

/// Every end-offset line of the validated rows (isometric groups first, each in order of its
/// first row). The model's intercepts come from its predictions in the rows.
pub fn end_offsets(isometric: &[RowResult], concentric: &[RowResult]) -> Vec<EndOffset> {
    let mut out = isometric_lines(isometric);
    out.extend(concentric_lines(concentric));
    out
}

/// The indices `idx` grouped by `key` (those without one left out), in order of first appearance.
fn groups<K: PartialEq>(idx: &[usize], key: impl Fn(usize) -> Option<K>) -> Vec<Vec<usize>> {
    let mut keys: Vec<K> = Vec::new();
    let mut out: Vec<Vec<usize>> = Vec::new();
    for &i in idx {
        let Some(k) = key(i) else { continue };
        match keys.iter().position(|x| *x == k) {
            Some(g) => out[g].push(i),
            None => {
                keys.push(k);
                out.push(vec![i]);
            }
        }
    }
    out
}

fn all(rows: &[RowResult]) -> Vec<usize> {
    (0..rows.len()).collect()
}

fn value(r: &RowResult, i: usize) -> f64 {
    r.row.values[i].expect("required column checked by the parser")
}

fn muscle_name(d_o_cm: f64, end_cm: f64, bladder_cm: f64) -> String {
    format!("D{d_o_cm}_E{end_cm}_B{bladder_cm}")
}

/// One isometric group's prototypes: their turns, measured (L, F) points and the force-based
/// model's at the same lengths (`None` unless every prototype has monotone predictions), each
/// sorted by L. A prototype whose measured force does not grow with the length is left out.
struct Curves {
    turns: Vec<f64>,
    measured: Vec<Vec<(f64, f64)>>,
    model: Option<Vec<Vec<(f64, f64)>>>,
}

fn curves(rows: &[RowResult], case: &[usize]) -> Curves {
    let sorted = |mut pts: Vec<(f64, f64)>| {
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        pts
    };
    let mut c = Curves {
        turns: Vec::new(),
        measured: Vec::new(),
        model: Some(Vec::new()),
    };
    for p in groups(case, |i| Some(value(&rows[i], 0).to_bits())) {
        let members: Vec<&RowResult> = p.iter().map(|&i| &rows[i]).collect();
        let measured = sorted(
            members
                .iter()
                .map(|r| (value(r, 4), r.measured.expect("grouped on it")))
                .collect(),
        );
        if !increasing(&measured) {
            continue;
        }
        let model: Option<Vec<(f64, f64)>> = members
            .iter()
            .map(|r| Some((value(r, 4), prediction(r, ModelId::ForceBased)?)))
            .collect();
        let model = model.map(sorted).filter(|f| increasing(f));
        c.model = c.model.zip(model).map(|(mut all, f)| {
            all.push(f);
            all
        });
        c.turns.push(value(members[0], 0));
        c.measured.push(measured);
    }
    c
}

fn isometric_lines(rows: &[RowResult]) -> Vec<EndOffset> {
    let cases = groups(&all(rows), |i| {
        let r = &rows[i];
        r.measured?;
        let b = super::isometric_bladder_m(&r.row) * 100.0;
        Some([value(r, 1), value(r, 2), b, value(r, 3)])
    });
    let mut out = Vec::new();
    for case in cases {
        let c = curves(rows, &case);
        if !c.turns.iter().any(|&n| n != c.turns[0]) {
            continue;
        }
        let first = &rows[case[0]];
        let b_cm = super::isometric_bladder_m(&first.row) * 100.0;
        let muscle = muscle_name(value(first, 1), value(first, 2), b_cm);
        let lo = c.measured.iter().map(|m| m[0].1).fold(f64::MIN, f64::max);
        let hi = c
            .measured
            .iter()
            .map(|m| m[m.len() - 1].1)
            .fold(f64::MAX, f64::min);
        for k in 1..=FORCE_LEVELS {
            let force = lo + (hi - lo) * k as f64 / (FORCE_LEVELS + 1) as f64;
            let at = |pts: &[Vec<(f64, f64)>]| -> Option<Vec<f64>> {
                pts.iter().map(|p| length_at(p, force)).collect()
            };
            let Some(lengths) = at(&c.measured) else {
                continue;
            };
            out.push(EndOffset {
                test: "isometric",
                muscle: muscle.clone(),
                pressure_kpa: value(first, 3),
                force_n: Some(force),
                mass_kg: None,
                turns: c.turns.clone(),
                measured_b_cm: intercept(&c.turns, &lengths).expect("two turns or more"),
                force_based_b_cm: c
                    .model
                    .as_deref()
                    .and_then(at)
                    .and_then(|l| intercept(&c.turns, &l)),
            });
        }
    }
    out
}

fn increasing(points: &[(f64, f64)]) -> bool {
    points.len() >= 2 && points.windows(2).all(|w| w[1].1 > w[0].1)
}

fn concentric_lines(rows: &[RowResult]) -> Vec<EndOffset> {
    let cases = groups(&all(rows), |i| {
        let r = &rows[i];
        r.measured?;
        Some([
            value(r, 1),
            value(r, 2),
            value(r, 5),
            value(r, 3),
            value(r, 4),
        ])
    });
    cases
        .into_iter()
        .filter_map(|case| {
            let members: Vec<&RowResult> = case.iter().map(|&i| &rows[i]).collect();
            let turns: Vec<f64> = members.iter().map(|r| value(r, 0)).collect();
            let final_length = |s: Option<f64>, r: &RowResult| Some(value(r, 6) - s?);
            let measured: Vec<f64> = members
                .iter()
                .map(|r| final_length(r.measured, r).expect("grouped on it"))
                .collect();
            let model: Option<Vec<f64>> = members
                .iter()
                .map(|r| final_length(prediction(r, ModelId::ForceBased), r))
                .collect();
            let first = members[0];
            Some(EndOffset {
                test: "concentric",
                muscle: muscle_name(value(first, 1), value(first, 2), value(first, 5)),
                pressure_kpa: value(first, 3),
                force_n: None,
                mass_kg: Some(value(first, 4)),
                measured_b_cm: intercept(&turns, &measured)?,
                // The model's line runs over the turns its muscles had: as built where the
                // deflated lengths gave them (`as_built`), so its b is its ends' alone.
                force_based_b_cm: model.and_then(|m| {
                    let used: Vec<f64> = members
                        .iter()
                        .map(|r| r.as_built_turns.unwrap_or(value(r, 0)))
                        .collect();
                    intercept(&used, &m)
                }),
                turns,
            })
        })
        .collect()
}

/// The range of the measured and of the model's intercepts per test and muscle, in order of
/// first appearance: (test, muscle, measured (min, max), model (min, max) over the lines where
/// it was evaluated).
pub type Range<'a> = (&'a str, &'a str, (f64, f64), Option<(f64, f64)>);

/// [`Range`]s of `lines`.
pub fn ranges(lines: &[EndOffset]) -> Vec<Range<'_>> {
    let mut out: Vec<Range<'_>> = Vec::new();
    for l in lines {
        let widen = |r: (f64, f64), x: f64| (r.0.min(x), r.1.max(x));
        match out.iter_mut().find(|r| r.0 == l.test && r.1 == l.muscle) {
            Some(r) => {
                r.2 = widen(r.2, l.measured_b_cm);
                if let Some(b) = l.force_based_b_cm {
                    r.3 = Some(r.3.map_or((b, b), |m| widen(m, b)));
                }
            }
            None => out.push((
                l.test,
                &l.muscle,
                (l.measured_b_cm, l.measured_b_cm),
                l.force_based_b_cm.map(|b| (b, b)),
            )),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::Row;
    use approx::assert_relative_eq;

    #[test]
    fn intercept_by_hand() {
        // D1.9_E1.3_B2 at 207 kPa under 9.1 kg (Tables ): final lengths 16.8 − 4.01,
        // 33.2 − 9.19 and 49.0 − 13.64 = 12.79, 24.01, 35.36 cm; a = (35.36 − 12.79) / 2 = 11.285,
        // b = 24.0533 − 2 a = 1.4833.
        let b = intercept(&[1.0, 2.0, 3.0], &[12.79, 24.01, 35.36]).unwrap();
        assert_relative_eq!(b, 1.483_333, epsilon = 1e-6);
        assert_eq!(intercept(&[2.0, 2.0], &[1.0, 3.0]), None);
    }

    #[test]
    fn interpolated_length() {
        let pts = [(10.0, 100.0), (12.0, 300.0), (13.0, 500.0)];
        assert_relative_eq!(length_at(&pts, 200.0).unwrap(), 11.0);
        assert_relative_eq!(length_at(&pts, 400.0).unwrap(), 12.5);
        assert_eq!(length_at(&pts, 50.0), None);
        assert_eq!(length_at(&pts, 501.0), None);
    }

    fn iso_row(n: f64, l_cm: f64, force: f64, model: f64) -> RowResult {
        let values = vec![
            Some(n),
            Some(1.9),
            Some(2.5),
            Some(207.0),
            Some(l_cm),
            Some(force),
            None,
            None,
            None,
        ];
        RowResult {
            row: Row {
                row: 1,
                values,
                cells: Vec::new(),
            },
            prototype: format!("n{n}"),
            measured: Some(force),
            predictions: vec![(ModelId::ForceBased, Ok(model))],
            as_built_turns: None,
            envelope: None,
        }
    }

    /// Forces linear in the state of the middle, c = (L − b₀) / (n L₁): the interpolation is exact,
    /// so the measured line has b = b₀ exactly and a model of the state (b₀ = 0) has b = 0.
    #[test]
    fn recovers_a_known_end_length() {
        let (l1, b0) = (17.45, 0.6);
        let force = |n: f64, l: f64, b: f64| 2000.0 * ((l - b) / (n * l1) - 0.6);
        let mut rows = Vec::new();
        for n in [1.0, 2.0, 3.0] {
            for c in [0.70, 0.75, 0.80, 0.85, 0.90] {
                let l = c * n * l1;
                rows.push(iso_row(n, l, force(n, l, b0), force(n, l, 0.0)));
            }
        }
        let lines = end_offsets(&rows, &[]);
        assert_eq!(lines.len(), FORCE_LEVELS);
        for l in &lines {
            assert_relative_eq!(l.measured_b_cm, b0, epsilon = 1e-9);
            assert_relative_eq!(l.force_based_b_cm.unwrap(), 0.0, epsilon = 1e-9);
            assert_eq!(l.turns, [1.0, 2.0, 3.0]);
        }
        let r = ranges(&lines);
        assert_eq!(r.len(), 1);
        assert_eq!((r[0].0, r[0].1), ("isometric", "D1.9_E2.5_B2"));
    }

    #[test]
    fn one_prototype_gives_no_line() {
        let rows: Vec<RowResult> = [(13.0, 200.0), (15.0, 600.0)]
            .iter()
            .map(|&(l, f)| iso_row(1.0, l, f, f))
            .collect();
        assert!(end_offsets(&rows, &[]).is_empty());
    }
}
