//! The thesis's eccentric test of n2_D1.9 (Fig. 3-23): charged to 96 kPa at 26.5 cm, sealed, then
//! stretched. The thesis measured a stiffness from 5 to 26 kN/m. This prints force, pressure and
//! stiffness along the stretch for isothermal and adiabatic gas.
//! `cargo run --release --example eccentric_check`

use bpm_design::model::force::{ForceBased, Motion};
use bpm_design::model::geometry::{frustum_angle_at_length, frustum_shape};
use bpm_design::model::stiffness::stiffness_full;
use bpm_design::model::{ATMOSPHERE_PA, GaugePressure, Muscle};

fn main() {
    for (end, n_g) in [(0.013, 1.0), (0.013, 1.4), (0.025, 1.0)] {
        let m = Muscle::doumit_pet(2.0, 0.019, end, 0.020).expect("valid prototype");
        let t0 = frustum_angle_at_length(&m, 0.265).expect("26.5 cm is reachable");
        let s0 = frustum_shape(&m, t0).expect("shape");
        println!(
            "E{:.1}, n_g = {n_g}: charged at θ = {:.1}°",
            end * 100.0,
            t0.to_degrees()
        );
        for dl in [0.0, 0.01, 0.02, 0.03, 0.04, 0.05] {
            let l = 0.265 + dl;
            let Ok(t) = frustum_angle_at_length(&m, l) else {
                break;
            };
            let s = frustum_shape(&m, t).expect("shape");
            let p = (96e3 + ATMOSPHERE_PA) * (s0.gas_volume_m3 / s.gas_volume_m3).powf(n_g)
                - ATMOSPHERE_PA;
            let f = ForceBased::prepare(&m, s).force(p, Motion::Stretching);
            let k = stiffness_full(&m, t, GaugePressure(p), n_g, Motion::Stretching)
                .expect("stiffness");
            println!(
                "  L {:.1} cm  θ {:.1}°  P {:.0} kPa  F {:.0} N  K {:.1} kN/m",
                l * 100.0,
                t.to_degrees(),
                p / 1e3,
                f,
                k / 1e3
            );
        }
    }
}
