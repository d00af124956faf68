//! The thesis's Fig. 3-8 test: n2_D1.9_E1.3_B2.0 lifting 4.6 kg through a fully open valve.
//!
//! `cargo run --release --example lift`

use bpm_design::model::dynamics::{Phase, PhaseKind, SimConfig, simulate};
use bpm_design::model::equilibrium::hanging_equilibrium;
use bpm_design::model::{ATMOSPHERE_PA, AbsolutePressure, GaugePressure, ModelId, Muscle};

fn main() {
    let mut m = Muscle::doumit_pet(2.0, 0.019, 0.013, 0.020).expect("valid prototype");
    if let Some(r) = std::env::var("MUD")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
    {
        m.braid.friction_dynamic = r * m.braid.friction_static;
    }
    for supply_kpa in [207.0, 138.0] {
        let cfg = SimConfig {
            supply: AbsolutePressure(supply_kpa * 1e3 + ATMOSPHERE_PA),
            mass_kg: 4.6,
            inlet_area_m2: std::env::var("AREA")
                .ok()
                .and_then(|v| v.parse::<f64>().ok())
                .unwrap_or(0.00258)
                * 1e-4,
            exhaust_area_m2: 0.00258e-4,
            schedule: vec![Phase {
                kind: PhaseKind::Inflate,
                duration_s: 10.0,
                opening: 1.0,
            }],
            polytropic_index: std::env::var("NG")
                .ok()
                .and_then(|v| v.parse().ok())
                .unwrap_or(1.3),
            temperature_k: 293.15,
            friction_sharpness: std::env::var("KF").ok().and_then(|k| k.parse().ok()),
            deflated_length_m: 0.323,
            sample_interval_s: 0.01,
        };
        let t0 = std::time::Instant::now();
        let r = simulate(&m, &cfg).expect("simulation runs");
        if std::env::var("DUMP").is_ok() {
            dump(&r);
        }
        let el = t0.elapsed();
        let eq = hanging_equilibrium(
            ModelId::ForceBased.model(),
            &m,
            GaugePressure(supply_kpa * 1e3),
            4.6,
            0.323,
        )
        .unwrap();
        println!(
            "{supply_kpa} kPa: peak {:.2} cm/s, steady {:.3} cm (static {:.3} cm), rise {:?} s, air {:.3} g, steps {}, {:.1} ms; mass {:.3e} vs flow {:.3e}; energy {:?}",
            r.peak_velocity_m_s * 100.0,
            r.steady_contraction_m * 100.0,
            eq.contraction_m * 100.0,
            r.rise_time_s,
            r.air_used_kg * 1e3,
            r.steps,
            el.as_secs_f64() * 1e3,
            r.gas_mass_change_kg,
            r.net_flow_kg,
            r.energy
        );
    }
}

#[allow(dead_code)]
fn dump(r: &bpm_design::model::dynamics::SimResult) {
    for s in r.samples.iter().step_by(
        std::env::var("STEP")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(20),
    ) {
        println!(
            "{:.2} {:.1} {:.2} {:.2} {:.1}",
            s.t_s,
            s.pressure_pa / 1e3,
            s.contraction_m * 100.0,
            s.velocity_m_s * 100.0,
            s.force_n
        );
    }
}
