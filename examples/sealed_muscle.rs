//! A sealed muscle stretched from its charge state: force, pressure and stiffness along the way.
//!
//! `cargo run --release --example sealed_muscle -- [D_o cm] [n] [charge kPa]` (default: the
//! thesis isometric example, 1.68 cm, n = 2, 125 kPa, charged at 35°).

use bpm_design::model::force::{ForceBased, Motion};
use bpm_design::model::geometry::frustum_shape;
use bpm_design::model::stiffness::{stiffness_cylindrical, stiffness_full};
use bpm_design::model::{ATMOSPHERE_PA, GaugePressure};
use bpm_design::spec::MuscleFamily;

fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let d_o = args.first().copied().unwrap_or(1.68) / 100.0;
    let n = args.get(1).copied().unwrap_or(2.0);
    let p_c = args.get(2).copied().unwrap_or(125.0) * 1e3;
    let n_g = 1.4;
    let m = MuscleFamily::doumit_pet()
        .build(n, d_o, d_o)
        .expect("valid muscle");
    let charge = frustum_shape(&m, 35f64.to_radians()).unwrap();
    println!(
        "D_o = {:.2} cm, n = {n}, charged to {:.0} kPa at 35° (L = {:.2} cm), n_g = {n_g}",
        d_o * 100.0,
        p_c / 1e3,
        charge.length_m * 100.0
    );
    println!(
        "{:>6} {:>8} {:>8} {:>9} {:>11} {:>11}",
        "θ °", "L cm", "P kPa", "F N", "K kN/m", "K5-45 kN/m"
    );
    for i in 0..=10 {
        let t = (25.0 + i as f64).to_radians();
        let s = frustum_shape(&m, t).unwrap();
        let p = (p_c + ATMOSPHERE_PA) * (charge.gas_volume_m3 / s.gas_volume_m3).powf(n_g)
            - ATMOSPHERE_PA;
        let f = ForceBased::prepare(&m, s).force(p, Motion::Contracting);
        let k = stiffness_full(&m, t, GaugePressure(p), n_g, Motion::Stretching).unwrap();
        let kc = stiffness_cylindrical(&m, t, GaugePressure(p), n_g).unwrap();
        println!(
            "{:>6.1} {:>8.2} {:>8.1} {:>9.1} {:>11.2} {:>11.2}",
            t.to_degrees(),
            s.length_m * 100.0,
            p / 1e3,
            f,
            k / 1e3,
            kc / 1e3
        );
    }
}
