//! Why a muscle cannot be simulated, or cannot start from the deflated length asked for, in terms
//! of the muscle keys a user wrote and what would be right.
//!
//! The frustum-end model (4-3…4-5, Table 4-1; see [`geometry`](crate::model::geometry)) has a
//! shape at the braid angle θ only when
//!
//! - the end cones reach from the fixture to the braid: |sin β| ≤ 1 with
//!   sin β = (D − d) / (2 L_z) (4-4), D = D_90 sin θ;
//! - the cones leave fibre for the middle: L_y − 2 ℓ_c ≥ 0 with
//!   ℓ_c = L_z (θ − θ_e) / (sin θ − sin θ_e), sin θ_e = d / D_90;
//! - the muscle shortens as it inflates, between the jamming angles θ_js…θ_jc (4-10).
//!
//! [`shape_diagnosis`] names the condition that fails at every angle (scanning the jamming range
//! for the smallest cone span and the least cone fibre); the start-length check names the one
//! that narrows the range of lengths, and the full-contraction stop (the cones lying flat at the
//! jammed diameter), from which a muscle cannot contract.
//!
//! Why apart: the geometry reports a bare range error; only here is it turned into advice, and the
//! advice changes with the wording of the muscle file, never with the physics of a run.

use crate::model::geometry;
use crate::model::{ModelError, Muscle};
use crate::units::{Dimension, format_si};

use super::error::SimError;

/// The braid angles at which the frustum model of `m` has a shape, rad; when it has none, the
/// error says why in terms of the muscle keys ([`shape_diagnosis`]).
pub(super) fn angle_range(m: &Muscle) -> Result<(f64, f64), SimError> {
    geometry::frustum_angle_range(m).map_err(|e| SimError::Muscle {
        reason: match e {
            ModelError::InvalidParameter {
                name: "cone_generator_m",
                ..
            } => shape_diagnosis(m),
            other => other.to_string(),
        },
    })
}

/// (θ − θ_e)/(sin θ − sin θ_e): the cone fibre per unit cone generator (see `geometry`).
fn cone_fibre_ratio(theta: f64, theta_e: f64) -> f64 {
    if (theta - theta_e).abs() < 1e-9 {
        1.0 / theta.cos()
    } else {
        (theta - theta_e) / (theta.sin() - theta_e.sin())
    }
}

/// Why the frustum model of `m` has no braid angle at all, naming the muscle keys and what
/// would be right.
pub fn shape_diagnosis(m: &Muscle) -> String {
    let b = &m.braid;
    let (d, lz, d90) = (m.end_diameter_m, m.cone_generator_m, b.d90_m());
    let (js, jc) = match geometry::jamming_angles(b) {
        Ok(j) => j,
        Err(e) => return e.to_string(),
    };
    let cm = |x: f64| format_si(x, Dimension::Length);
    let theta_e = (d / d90).clamp(-1.0, 1.0).asin();
    let mut min_span = f64::INFINITY;
    let mut min_fibre = f64::INFINITY;
    const SCAN: usize = 400;
    for i in 0..=SCAN {
        let t = js + (jc - js) * i as f64 / SCAN as f64;
        let gap = (d90 * t.sin() - d).abs() / 2.0;
        min_span = min_span.min(gap);
        if gap <= lz {
            min_fibre = min_fibre.min(2.0 * lz * cone_fibre_ratio(t, theta_e));
        }
    }
    if !min_fibre.is_finite() {
        format!(
            "its end cones are too short to reach from the fixture to the braid at any braid angle: cone_generator_m = {lz} m spans a diameter difference of at most {}, while end_diameter_m = {d} m and the braid's diameter runs from {} to {} between its jamming angles; a cone_generator_m of at least {} m would",
            cm(2.0 * lz),
            cm(d90 * js.sin()),
            cm(d90 * jc.sin()),
            (min_span * 1e5).ceil() / 1e5
        )
    } else if min_fibre > b.fibre_length_m {
        format!(
            "its two end cones need at least {} of fibre (at the braid angle where they need least), more than the whole braid has (braid.fibre_length_m = {} m over braid.turns = {}); a fibre at least that long (more turns for the same diameter) or a shorter cone_generator_m (now {lz} m) would do",
            cm(min_fibre),
            b.fibre_length_m,
            b.turns
        )
    } else {
        format!(
            "at no braid angle between the jamming angles {:.2}° and {:.2}° does the frustum muscle shorten as it inflates; check cone_generator_m = {lz} m and end_diameter_m = {d} m against braid.fibre_length_m = {} m",
            js.to_degrees(),
            jc.to_degrees(),
            b.fibre_length_m
        )
    }
}

/// What narrows the braid angles of `m` to `lo…hi` inside its jamming angles, naming the keys
/// (each clause starts with "; "), or an empty string when the jamming angles set both ends.
fn limit_note(m: &Muscle, lo: f64, hi: f64) -> String {
    let b = &m.braid;
    let Ok((js, jc)) = geometry::jamming_angles(b) else {
        return String::new();
    };
    let (d, lz, d90) = (m.end_diameter_m, m.cone_generator_m, b.d90_m());
    let cm = |x: f64| format_si(x, Dimension::Length);
    let span = |t: f64| (d90 * t.sin() - d) / (2.0 * lz);
    let theta_e = (d / d90).clamp(-1.0, 1.0).asin();
    let middle_fibre = |t: f64| b.fibre_length_m - 2.0 * lz * cone_fibre_ratio(t, theta_e);
    let eps = 1e-6 * (jc - js);
    let mut out = String::new();
    if hi < jc - eps {
        let t = hi + eps;
        let why = if span(t) > 1.0 {
            format!(
                "the end cones lie flat at the braid angle {:.2}°, where the braid reaches end_diameter_m + 2 × cone_generator_m = {} (cone_generator_m = {lz} m), so the muscle cannot contract further; a cone_generator_m of at least {} m, (D_max − d)/2, lets it contract to its jamming angle {:.2}°",
                hi.to_degrees(),
                cm(d + 2.0 * lz),
                ((d90 * jc.sin() - d) / 2.0 * 1e5).ceil() / 1e5,
                jc.to_degrees()
            )
        } else if middle_fibre(t) < 0.0 {
            format!(
                "beyond the braid angle {:.2}° the two end cones (cone_generator_m = {lz} m) would take more fibre than the braid has (braid.fibre_length_m = {} m)",
                hi.to_degrees(),
                b.fibre_length_m
            )
        } else {
            format!(
                "beyond the braid angle {:.2}° the frustum muscle would lengthen as it inflates",
                hi.to_degrees()
            )
        };
        out.push_str("; ");
        out.push_str(&why);
    }
    if lo > js + eps {
        let t = lo - eps;
        let why = if span(t) < -1.0 {
            format!(
                "below the braid angle {:.2}° the end cones (cone_generator_m = {lz} m) cannot reach from end_diameter_m = {d} m down to the braid",
                lo.to_degrees()
            )
        } else {
            format!(
                "below the braid angle {:.2}° the frustum muscle would not shorten as it inflates",
                lo.to_degrees()
            )
        };
        out.push_str("; ");
        out.push_str(&why);
    }
    out
}

/// The braid angle at the deflated length, which must lie between the full-contraction stop
/// `theta_stop` and the longest length (at `lo`).
pub(super) fn start_angle(
    m: &Muscle,
    length_m: f64,
    (lo, hi): (f64, f64),
    theta_stop: f64,
) -> Result<f64, SimError> {
    let max_m = geometry::frustum_shape(m, lo)?.length_m;
    let min_m = geometry::frustum_shape(m, theta_stop)?.length_m;
    if !(length_m.is_finite() && length_m > min_m && length_m <= max_m) {
        let mut note = limit_note(m, lo, hi);
        let stop_m = geometry::frustum_shape(m, hi)?.length_m;
        if length_m.is_finite() && length_m <= min_m && length_m >= stop_m - 1e-9 {
            note.push_str("; this length is the muscle's full-contraction stop, from which it cannot contract");
        }
        return Err(SimError::DeflatedLength {
            length_m,
            min_m,
            max_m,
            min_deg: lo.to_degrees(),
            max_deg: theta_stop.to_degrees(),
            note,
        });
    }
    Ok(geometry::frustum_angle_at_length_within(
        m,
        length_m,
        (lo, hi),
    )?)
}
