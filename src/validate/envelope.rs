//! The validity envelope: the states the models were validated on.
//!
//! A model answers anywhere its equations can be evaluated, but it was checked only where the
//! measured rows are. The envelope is the box of the built-in tables (Tables,
//! A-6) in five variables, each the range the rows cover:
//!
//! - the contraction ratio c = L / L_y (4-2): isometric rows at their held length, concentric
//!   rows at their deflated length and at their measured final length L₀ − s;
//! - the gauge pressure (138 and 207 kPa in the thesis tests);
//! - the middle braid angle θ at those lengths, from the frustum model (4-3…4-5);
//! - the braid diameter D_o as made (0.9 and 1.9 cm);
//! - the end-fixture ratio d / D_o.
//!
//! A prediction inside every range is inside the envelope and nothing changes. Outside, the
//! answer names each variable that is out, its value, the range and how far outside (in the
//! variable's unit and as a share of the range's nearer edge): a prediction there is an
//! extrapolation of the model, whatever its band says. A calibrated muscle's own data are not
//! carried in its muscle file, so its envelope is the built-in tables' too (named shortcut).

use super::{Validation, v};
use crate::model::envelope::{Envelope, Range};
use crate::model::geometry;
use crate::model::muscle::fibre_length;
use crate::model::{ModelId, Muscle};

/// The envelope of a validation's rows (their geometry as `bpm validate` built it).
pub fn of(val: &Validation) -> Envelope {
    let iso = &val.isometric;
    let con = &val.concentric;
    // (n used, D_o cm, d cm, B cm, length cm) of every measured state.
    let mut states: Vec<(f64, f64, f64, f64, f64)> = Vec::new();
    for r in iso {
        let b = super::isometric_bladder_m(&r.row) * 100.0;
        states.push((v(&r.row, 0), v(&r.row, 1), v(&r.row, 2), b, v(&r.row, 4)));
    }
    for r in con {
        let n = r.as_built_turns.unwrap_or(v(&r.row, 0));
        let (d_o, d, b, l0) = (v(&r.row, 1), v(&r.row, 2), v(&r.row, 5), v(&r.row, 6));
        states.push((n, d_o, d, b, l0));
        if let Some(s) = r.measured {
            states.push((n, d_o, d, b, l0 - s));
        }
    }
    let angle = |&(n, d_o, d, b, l): &(f64, f64, f64, f64, f64)| {
        Muscle::doumit_pet(n, d_o / 100.0, d / 100.0, b / 100.0)
            .and_then(|m| geometry::frustum_angle_at_length(&m, l / 100.0))
            .unwrap_or(f64::NAN)
    };
    Envelope {
        contraction_ratio: Range::of(
            states
                .iter()
                .map(|&(n, d_o, _, _, l)| l / fibre_length(n, d_o)),
        ),
        pressure_pa: Range::of(
            iso.iter()
                .map(|r| v(&r.row, 3))
                .chain(con.iter().map(|r| v(&r.row, 3)))
                .map(|kpa| kpa * 1e3),
        ),
        braid_angle_rad: Range::of(states.iter().map(angle)),
        d_o_m: Range::of(states.iter().map(|s| s.1 / 100.0)),
        fixture_ratio: Range::of(states.iter().map(|s| s.2 / s.1)),
    }
}

/// The envelope of the built-in tables, computed once per process.
pub fn builtin() -> Result<&'static Envelope, String> {
    static ENV: std::sync::OnceLock<Result<Envelope, String>> = std::sync::OnceLock::new();
    ENV.get_or_init(|| {
        let (iso, con) = super::builtin_tables().map_err(|e| e.to_string())?;
        let val = super::validate(Some(&iso), Some(&con), &[ModelId::ForceBased], None);
        Ok(of(&val))
    })
    .as_ref()
    .map_err(Clone::clone)
}

impl Validation {
    /// Checks every row's state against `env` and records what lies outside
    /// ([`super::RowResult::envelope`]): isometric rows at their held length and pressure,
    /// concentric rows at their deflated length and supply pressure, each with the `doumit-pet`
    /// geometry of its n (as built where known), D_o, d and B.
    pub fn add_envelope(&mut self, env: &Envelope) {
        let check = |r: &super::RowResult, length_cm: f64, bladder_cm: f64| {
            let n = r.as_built_turns.unwrap_or(v(&r.row, 0));
            let (d_o, d, kpa) = (v(&r.row, 1), v(&r.row, 2), v(&r.row, 3));
            let m = Muscle::doumit_pet(n, d_o / 100.0, d / 100.0, bladder_cm / 100.0).ok()?;
            env.check(crate::model::envelope::State {
                muscle: &m,
                length_m: length_cm / 100.0,
                pressure_pa: kpa * 1e3,
            })
        };
        for r in &mut self.isometric {
            let b = super::isometric_bladder_m(&r.row) * 100.0;
            r.envelope = check(r, v(&r.row, 4), b);
        }
        for r in &mut self.concentric {
            r.envelope = check(r, v(&r.row, 6), v(&r.row, 5));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::envelope::State;

    /// The thesis tables: 138 and 207 kPa, D_o 0.9 and 1.9 cm, fixtures 1.3/1.9 … 1.3/0.9.
    #[test]
    fn the_builtin_envelope_is_the_tables_box() {
        let e = builtin().unwrap();
        assert_eq!((e.pressure_pa.lo, e.pressure_pa.hi), (138e3, 207e3));
        assert!((e.d_o_m.lo - 0.009).abs() < 1e-12 && (e.d_o_m.hi - 0.019).abs() < 1e-12);
        assert!((e.fixture_ratio.lo - 1.3 / 1.9).abs() < 1e-12);
        assert!((e.fixture_ratio.hi - 1.3 / 0.9).abs() < 1e-12);
        // Isometric n1 at 11.9 cm is the most contracted held row: c = 11.9 / 17.4523.
        assert!(e.contraction_ratio.lo < 11.9 / 17.4523 + 1e-9);
        assert!(e.contraction_ratio.hi < 1.0 && e.braid_angle_rad.hi < 1.0);
    }

    #[test]
    fn inside_says_nothing_and_outside_names_the_variable() {
        let e = builtin().unwrap();
        let m = Muscle::doumit_pet(2.0, 0.019, 0.025, 0.020).unwrap();
        let inside = State {
            muscle: &m,
            length_m: 0.30,
            pressure_pa: 207e3,
        };
        assert_eq!(e.check(inside), None);
        let hot = State {
            pressure_pa: 300e3,
            ..inside
        };
        let text = e.check(hot).unwrap();
        assert!(
            text.starts_with("pressure 300 kPa outside 138…207 kPa (+93 kPa, +45 %)"),
            "{text}"
        );
        let wide = Muscle::doumit_pet(2.0, 0.05, 0.05, 0.05).unwrap();
        let text = e
            .check(State {
                muscle: &wide,
                length_m: 0.8 * wide.braid.fibre_length_m,
                pressure_pa: 150e3,
            })
            .unwrap();
        assert!(text.contains("D_o 5.00 cm outside 0.90…1.90 cm"), "{text}");
        assert!(!text.contains("pressure"), "{text}");
    }
}
