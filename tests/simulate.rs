//! `bpm simulate` against the thesis's measurements (Fig. 3-8, section 7.6) and physics checks.

use bpm_design::model::dynamics::{Phase, PhaseKind, SimConfig, simulate, tank};
use bpm_design::model::equilibrium::hanging_equilibrium;
use bpm_design::model::valve::{R_AIR, flow_constant};
use bpm_design::model::{ATMOSPHERE_PA, AbsolutePressure, GaugePressure, ModelId, Muscle};
use bpm_design::simulate::AreaBasis;
mod common;

use common::bpm;
use predicates::prelude::*;

fn fig_3_8(supply_kpa: f64, basis: AreaBasis) -> SimConfig {
    bpm_design::simulate::config(
        supply_kpa * 1e3,
        4.6,
        0.00258e-4,
        0.00258e-4,
        basis,
        vec![Phase {
            kind: PhaseKind::Inflate,
            duration_s: 10.0,
            opening: 1.0,
        }],
        1.3,
        0.323, // Table A-1: n2_D1.9_E1.3 deflated under 4.6 kg
        None,
    )
}

fn prototype() -> Muscle {
    Muscle::doumit_pet(2.0, 0.019, 0.013, 0.020).unwrap()
}

#[test]
fn peak_velocities_match_fig_3_8() {
    let m = prototype();
    let hi = simulate(&m, &fig_3_8(207.0, AreaBasis::Gauge)).unwrap();
    let lo = simulate(&m, &fig_3_8(138.0, AreaBasis::Gauge)).unwrap();
    let (v_hi, v_lo) = (hi.peak_velocity_m_s * 100.0, lo.peak_velocity_m_s * 100.0);
    // Measured 3.0 and 1.92 cm/s, ratio 1.56.
    assert!((2.0..=4.5).contains(&v_hi), "207 kPa: {v_hi} cm/s");
    assert!((1.2..=2.8).contains(&v_lo), "138 kPa: {v_lo} cm/s");
    let ratio = v_hi / v_lo;
    assert!((ratio / 1.56 - 1.0).abs() <= 0.25, "ratio {ratio}");
}

#[test]
fn steady_contraction_equals_the_static_equilibrium() {
    let m = prototype();
    for kpa in [138.0, 207.0] {
        let cfg = fig_3_8(kpa, AreaBasis::Gauge);
        let r = simulate(&m, &cfg).unwrap();
        let eq = hanging_equilibrium(
            ModelId::ForceBased.model(),
            &m,
            GaugePressure(kpa * 1e3),
            4.6,
            0.323,
        )
        .unwrap();
        let rel = (r.steady_contraction_m - eq.contraction_m).abs() / eq.contraction_m;
        assert!(
            rel < 0.01,
            "{kpa} kPa: {} vs {} ({rel})",
            r.steady_contraction_m,
            eq.contraction_m
        );
    }
}

#[test]
fn mass_and_energy_are_accounted_for() {
    let m = prototype();
    let mut cfg = fig_3_8(207.0, AreaBasis::Absolute);
    cfg.schedule = vec![
        Phase {
            kind: PhaseKind::Inflate,
            duration_s: 6.0,
            opening: 1.0,
        },
        Phase {
            kind: PhaseKind::Hold,
            duration_s: 1.0,
            opening: 1.0,
        },
        Phase {
            kind: PhaseKind::Exhaust,
            duration_s: 10.0,
            opening: 1.0,
        },
    ];
    let r = simulate(&m, &cfg).unwrap();
    // After exhausting, most of the air is gone and the muscle is back near its deflated length.
    let last = r.samples.last().unwrap();
    assert!(last.pressure_pa < 1e3, "{}", last.pressure_pa);
    assert!(last.contraction_m < 1e-6, "{}", last.contraction_m);
    let e = r.energy;
    // Each term below is computed on its own: the work of the lossless force and the friction
    // work as integrated states, the kinetic and potential energy in closed form at the end of
    // inflation, the stop losses when they happen. Their balance is not a definition.
    let balance = e.kinetic_j + e.potential_j + e.friction_j + e.impact_j;
    assert!(
        (e.mechanical_work_j - balance).abs() < 1e-6 * e.mechanical_work_j,
        "work {} vs kinetic + potential + friction + stops {balance}",
        e.mechanical_work_j
    );
    assert!(e.friction_j > 0.0 && e.impact_j >= 0.0 && e.kinetic_j >= 0.0);
    // The end of inflation is the first sample of the hold phase.
    let end = r.samples.iter().find(|s| s.phase == 1).unwrap();
    // Potential energy: the weight times the contraction there.
    let pot = 4.6 * 9.806_65 * end.contraction_m;
    assert!(
        (e.potential_j - pot).abs() < 1e-9 * pot,
        "{} vs {pot}",
        e.potential_j
    );
    // Stored exergy: its closed form P V ln(P/P_atm) − (P − P_atm) V at that state.
    let theta = bpm_design::model::geometry::frustum_angle_at_length(&m, end.length_m).unwrap();
    let v = bpm_design::model::geometry::frustum_shape(&m, theta)
        .unwrap()
        .gas_volume_m3;
    let p = end.pressure_pa + ATMOSPHERE_PA;
    let stored = p * v * (p / ATMOSPHERE_PA).ln() - (p - ATMOSPHERE_PA) * v;
    assert!(
        (e.stored_j - stored).abs() < 1e-6 * stored,
        "{} vs {stored}",
        e.stored_j
    );
    // Friction work: the sliding friction force times the sliding distance, read off the samples
    // (trapezoids over 0.01 s), against the integrated state.
    let inflation: Vec<_> = r.samples.iter().take_while(|s| s.phase == 0).collect();
    let from_samples: f64 = inflation
        .windows(2)
        .map(|w| {
            0.5 * (w[0].dynamic_friction_n + w[1].dynamic_friction_n)
                * (w[1].contraction_m - w[0].contraction_m).abs()
        })
        .sum();
    assert!(
        (e.friction_j - from_samples).abs() < 0.02 * e.friction_j,
        "friction work {} vs {from_samples} from the samples",
        e.friction_j
    );
    assert!(e.input_j > e.stored_j + e.potential_j && e.stored_j > 0.0);
    // Losses of the same order as the thesis's Table A-3 (15–41 %).
    assert!(e.lost_pct > 10.0 && e.lost_pct < 70.0, "{}", e.lost_pct);
}

#[test]
fn isothermal_gas_keeps_pv_equal_mrt() {
    let m = prototype();
    let mut cfg = fig_3_8(207.0, AreaBasis::Absolute);
    cfg.polytropic_index = 1.0;
    let r = simulate(&m, &cfg).unwrap();
    let s = r.samples.last().unwrap();
    let theta = bpm_design::model::geometry::frustum_angle_at_length(&m, s.length_m).unwrap();
    let v = bpm_design::model::geometry::frustum_shape(&m, theta)
        .unwrap()
        .gas_volume_m3;
    let m0 = ATMOSPHERE_PA
        * bpm_design::model::geometry::frustum_shape(
            &m,
            bpm_design::model::geometry::frustum_angle_at_length(&m, 0.323).unwrap(),
        )
        .unwrap()
        .gas_volume_m3
        / (R_AIR * 293.15);
    let pv = (s.pressure_pa + ATMOSPHERE_PA) * v;
    let mrt = (m0 + r.gas_mass_change_kg) * R_AIR * 293.15;
    assert!((pv - mrt).abs() / pv < 1e-5, "{pv} vs {mrt}");
    // The integrated net inflow against the same closed form: the pressure and the flows are
    // integrated apart, so this can fail.
    let inflow = pv / (R_AIR * 293.15) - m0;
    assert!(
        (r.net_flow_kg - inflow).abs() < 1e-5 * inflow,
        "{} vs {inflow}",
        r.net_flow_kg
    );
}

#[test]
fn tank_test_matches_the_constant_volume_solution() {
    // Isothermal filling of 0.35 L: choked while P_tank/P_supply < 0.528, so dP/dt = R T K P_s A / (√T V).
    let v = 0.35e-3;
    let cfg = SimConfig {
        supply: AbsolutePressure(207e3 + ATMOSPHERE_PA),
        mass_kg: 1.0,
        inlet_area_m2: 0.00258e-4,
        exhaust_area_m2: 0.0,
        schedule: vec![Phase {
            kind: PhaseKind::Inflate,
            duration_s: 8.0,
            opening: 1.0,
        }],
        polytropic_index: 1.0,
        temperature_k: 293.15,
        friction_sharpness: None,
        deflated_length_m: 0.3,
        sample_interval_s: 0.01,
        max_steps: bpm_design::model::dynamics::MAX_STEPS,
    };
    let s = tank(v, &cfg).unwrap();
    let rate = R_AIR * 293.15 * flow_constant() * cfg.supply.pa() * cfg.inlet_area_m2
        / (293.15f64.sqrt() * v);
    let p_choked_end = 0.528 * cfg.supply.pa() - ATMOSPHERE_PA;
    let mut checked = 0;
    for x in s.iter().filter(|x| x.pressure_pa < p_choked_end - 1e3) {
        let expect = rate * x.t_s;
        assert!(
            (x.pressure_pa - expect).abs() < 1e-6 * cfg.supply.pa(),
            "t = {}: {} vs {expect}",
            x.t_s,
            x.pressure_pa
        );
        // Ideal gas at constant volume: P V = M R T.
        let pv = (x.pressure_pa + ATMOSPHERE_PA) * v;
        assert!((pv - x.mass_kg * R_AIR * 293.15).abs() / pv < 1e-7);
        checked += 1;
    }
    assert!(checked > 50, "{checked}");
    // It ends at the supply pressure.
    assert!(
        (s.last().unwrap().pressure_pa - 207e3).abs() < 500.0,
        "{}",
        s.last().unwrap().pressure_pa
    );
}

#[test]
fn cli_writes_timeseries_and_summary() {
    let dir = std::env::temp_dir().join(format!("bpm-sim-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    bpm()
        .args([
            "simulate",
            "--prototype",
            "n2_D1.9_E1.3_B2.0",
            "--supply",
            "207kPa",
            "--mass",
            "4.6kg",
        ])
        .args([
            "--inlet-area",
            "0.00258cm2",
            "--area-basis",
            "gauge",
            "--deflated-length",
            "32.3 cm",
            "--out",
        ])
        .arg(&dir)
        .assert()
        .success();
    let csv = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    assert!(csv.starts_with("t_s,pressure_kpa,length_cm,contraction_cm,velocity_cm_per_s,force_n,inflow_g_per_s,outflow_g_per_s,phase\n"));
    assert_eq!(csv.lines().count(), 1 + 1001);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    for k in [
        "steady_contraction_cm",
        "peak_velocity_cm_per_s",
        "rise_time_s",
        "air_used_g",
    ] {
        assert!(summary[k].as_f64().unwrap() > 0.0, "{k}");
    }
    for k in ["input_j", "stored_j", "potential_j", "lost_j"] {
        assert!(summary["energy"][k].is_number(), "{k}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_input_gets_a_clear_message_and_exit_2() {
    let out = std::env::temp_dir().join(format!("bpm-sim-bad-{}", std::process::id()));
    let cases: [(&[&str], &str); 5] = [
        (
            &["--inlet-area", "-1cm2"],
            "inlet area -1 cm2 must be greater than zero",
        ),
        (&["--supply", "-5kPa"], "not above the atmosphere"),
        (&["--mass", "100kg"], "cannot lift 100 kg"),
        (&["--supply", "200"], "has no unit"),
        (&["--prototype", "n2_Q1"], "unknown part"),
    ];
    for (extra, expect) in cases {
        let mut args = vec![
            "simulate",
            "--prototype",
            "n2_D1.9_E1.3_B2.0",
            "--supply",
            "200kPa",
            "--inlet-area",
            "0.00258cm2",
        ];
        for pair in extra.chunks(2) {
            if let Some(i) = args.iter().position(|a| *a == pair[0]) {
                args[i + 1] = pair[1];
            } else {
                args.extend_from_slice(pair);
            }
        }
        bpm()
            .args(&args)
            .arg("--out")
            .arg(&out)
            .assert()
            .code(2)
            .stderr(predicate::str::contains(expect));
        assert!(!out.exists(), "{expect}: output left behind");
    }
}
