//! The thesis's Fig. 3-8 test: n2_D1.9_E1.3_B2.0 lifting 4.6 kg through its fully open valve
//! (0.00258 cm², identified by the thesis on a gauge-pressure basis), at 207 and 138 kPa, next to
//! the static equilibrium. `cargo run --release --example lift`

use bpm_design::model::dynamics::{Phase, PhaseKind, simulate};
use bpm_design::model::equilibrium::hanging_equilibrium;
use bpm_design::model::{GaugePressure, ModelId, Muscle};
use bpm_design::simulate::{AreaBasis, config};

fn main() {
    let m = Muscle::doumit_pet(2.0, 0.019, 0.013, 0.020).expect("valid prototype");
    for (supply_kpa, measured) in [(207.0, 3.0), (138.0, 1.92)] {
        let schedule = vec![Phase {
            kind: PhaseKind::Inflate,
            duration_s: 10.0,
            opening: 1.0,
        }];
        let cfg = config(
            supply_kpa * 1e3,
            4.6,
            0.00258e-4,
            0.00258e-4,
            AreaBasis::Gauge,
            schedule,
            1.3,
            0.323,
            None,
        );
        let t0 = std::time::Instant::now();
        let r = simulate(&m, &cfg).expect("simulation runs");
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        let eq = hanging_equilibrium(
            ModelId::ForceBased.model(),
            &m,
            GaugePressure(supply_kpa * 1e3),
            4.6,
            0.323,
        )
        .expect("static equilibrium");
        println!(
            "{supply_kpa} kPa: peak {:.2} cm/s (measured {measured}), steady {:.3} cm (static {:.3} cm), air {:.3} g, {} steps in {ms:.1} ms",
            r.peak_velocity_m_s * 100.0,
            r.steady_contraction_m * 100.0,
            eq.contraction_m * 100.0,
            r.air_used_kg * 1e3,
            r.steps,
        );
    }
}
