//! The thesis's eccentric test (Fig. 3-23, 5.7) under each polytropic index of the sealed gas:
//! n2_D1.9_E1.3_B2.0 charged to 96 kPa (gauge) at 26.5 cm, sealed, then stretched. Measured: the
//! stiffness starts near 5 kN/m and reaches 26 kN/m after 3–5 cm of stretch. This is the evidence
//! the default `design.polytropic_index` is chosen from (see README).
//!
//! `cargo run --release --example eccentric_test`

use bpm_design::model::force::Motion;
use bpm_design::model::geometry::{frustum_angle_at_length, frustum_shape};
use bpm_design::model::stiffness::stiffness_full;
use bpm_design::model::{ATMOSPHERE_PA, GaugePressure, Muscle};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let m = Muscle::doumit_pet(2.0, 0.019, 0.013, 0.020)?;
    let l0 = 0.265;
    let s0 = frustum_shape(&m, frustum_angle_at_length(&m, l0)?)?;
    println!("n_g   K at 26.5 cm (kN/m)   K after 3 cm   stretch to reach 26 kN/m (cm)");
    for n_g in [1.0, 1.1, 1.2, 1.3, 1.4] {
        let k_at = |dl: f64| -> Result<f64, Box<dyn std::error::Error>> {
            let t = frustum_angle_at_length(&m, l0 + dl)?;
            let s = frustum_shape(&m, t)?;
            // P_abs V^n_g = const from the charge (absolute pressures in the gas law).
            let p = (96e3 + ATMOSPHERE_PA) * (s0.gas_volume_m3 / s.gas_volume_m3).powf(n_g)
                - ATMOSPHERE_PA;
            Ok(stiffness_full(
                &m,
                t,
                GaugePressure(p),
                n_g,
                Motion::Stretching,
            )?)
        };
        let reach = (0..=80)
            .map(|i| i as f64 * 1e-3)
            .find(|&dl| k_at(dl).is_ok_and(|k| k >= 26e3));
        println!(
            "{n_g:.1}   {:>8.2}              {:>8.2}       {}",
            k_at(0.0)? / 1e3,
            k_at(0.03)? / 1e3,
            reach.map_or("beyond 8 cm".into(), |d| format!("{:.1}", d * 100.0))
        );
    }
    Ok(())
}
