//! Issue 9 ("Answers a designer can trust"), points 5, 12 and 16, for `bpm simulate`: no panic
//! and no internal error from a muscle the user wrote, bounded work and output for any request,
//! and an energy balance whose terms are computed apart.
//!
//! Work is bounded by step counts (the `steps` of summary.json, [`SimConfig::max_steps`]), never
//! by the clock.

use bpm_design::model::dynamics::{
    self, MAX_SAMPLES, MAX_STEPS, Phase, PhaseKind, SimConfig, SimError, StiffCause, simulate,
};
use bpm_design::model::{ATMOSPHERE_PA, GRAVITY, Muscle, geometry};
use bpm_design::simulate::AreaBasis;
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

mod common;
use common::{TempDir, bpm};

/// `bpm simulate` of the n2_D1.9_E1.3_B2.0 prototype at 207 kPa (inlet 0.00258 cm² unless
/// `extra` gives one) with `extra` arguments, writing to `out`.
fn run_prototype(extra: &[&str], out: &std::path::Path) -> assert_cmd::assert::Assert {
    let mut args = vec![
        "simulate",
        "--prototype",
        "n2_D1.9_E1.3_B2.0",
        "--supply",
        "207kPa",
    ];
    if !extra.contains(&"--inlet-area") {
        args.extend(["--inlet-area", "0.00258cm2"]);
    }
    bpm().args(args).args(extra).arg("--out").arg(out).assert()
}

fn summary(dir: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

fn rows(dir: &std::path::Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(dir.join("timeseries.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect()
}

fn stderr(a: &assert_cmd::assert::Assert) -> String {
    String::from_utf8_lossy(&a.get_output().stderr).into_owned()
}

/// The thesis prototype n2_D1.9_E1.3_B2.0 as a muscle TOML with `cone_generator_m` replaced.
fn muscle_file(dir: &TempDir, cone_generator_m: &str) -> std::path::PathBuf {
    let m = Muscle::doumit_pet(2.0, 0.019, 0.013, 0.020).unwrap();
    let text = bpm_design::muscle_file::to_toml(&m, "n2_D1.9_E1.3_B2.0 with a short cone")
        .lines()
        .map(|l| {
            if l.starts_with("cone_generator_m") {
                format!("cone_generator_m = {cone_generator_m}")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let path = dir.0.join(format!("cone-{cone_generator_m}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

// ---------------------------------------------------------------------------------------------
// 5. A panic reachable from a muscle file; model errors from user input are exit 2.

#[test]
fn short_cone_generator_in_a_muscle_file_never_panics_and_names_the_key() {
    let dir = TempDir::new("trust-cone");
    let file = muscle_file(&dir, "0.003");
    // With L_z = 3 mm the end cones lie flat once the braid reaches d + 2 L_z = 1.9 cm, at 20°:
    // from 33 cm the muscle can contract up to that stop (it panicked here, exit 101).
    let out = dir.0.join("run");
    let a = bpm()
        .args(["simulate", "--muscle"])
        .arg(&file)
        .args(["--supply", "207kPa", "--inlet-area", "0.00258cm2"])
        .args(["--deflated-length", "33 cm", "--out"])
        .arg(&out)
        .assert();
    let code = a.get_output().status.code();
    assert_eq!(code, Some(0), "exit {code:?}: {}", stderr(&a));
    let m = bpm_design::muscle_file::load(&file).unwrap();
    let (_, hi) = geometry::frustum_angle_range(&m).unwrap();
    let stroke_cm = 33.0 - geometry::frustum_shape(&m, hi).unwrap().length_m * 100.0;
    let s = summary(&out);
    let x = s["steady_contraction_cm"].as_f64().unwrap();
    assert!(
        x > 0.0 && x <= stroke_cm + 1e-3,
        "{x} cm, stop at {stroke_cm} cm"
    );
    // From the default deflated length (the length at 20°, the stop itself) it cannot contract:
    // exit 2, naming the key the user set and the flag that would help.
    let a = bpm()
        .args(["simulate", "--muscle"])
        .arg(&file)
        .args(["--supply", "207kPa", "--inlet-area", "0.00258cm2", "--out"])
        .arg(dir.0.join("run2"))
        .assert()
        .code(2);
    let err = stderr(&a);
    for want in ["cone_generator_m = 0.003", "--deflated-length", "e.g."] {
        assert!(err.contains(want), "{want:?} missing from: {err}");
    }
    // Far too short for any braid angle near the fixture: still exit 2, naming the key.
    let a = bpm()
        .args(["simulate", "--muscle"])
        .arg(muscle_file(&dir, "0.0001"))
        .args(["--supply", "207kPa", "--inlet-area", "0.00258cm2"])
        .args(["--deflated-length", "33 cm", "--out"])
        .arg(dir.0.join("run3"))
        .assert()
        .code(2);
    assert!(stderr(&a).contains("cone_generator_m"), "{}", stderr(&a));
}

#[test]
fn prototype_with_too_few_turns_names_n_and_its_valid_range() {
    let dir = TempDir::new("trust-turns");
    let a = bpm()
        .args([
            "simulate",
            "--prototype",
            "n0.01_D1.9_E1.3",
            "--supply",
            "207kPa",
        ])
        .args(["--inlet-area", "0.00258cm2", "--out"])
        .arg(dir.0.join("run"))
        .assert()
        .code(2);
    let err = stderr(&a);
    for want in [
        "turns n = 0.01",
        "valid range is n ≥ 0.2",
        "e.g. n1_D1.9_E1.3",
    ] {
        assert!(err.contains(want), "{want:?} missing from: {err}");
    }
    assert!(
        !err.contains("cone_generator_m"),
        "names a key the user never wrote: {err}"
    );
    // The example it gives works.
    bpm()
        .args([
            "simulate",
            "--prototype",
            "n1_D1.9_E1.3",
            "--supply",
            "207kPa",
        ])
        .args(["--inlet-area", "0.00258cm2", "--mass", "1kg", "--out"])
        .arg(dir.0.join("example"))
        .assert()
        .success();
}

// ---------------------------------------------------------------------------------------------
// 12. Long durations and stiff valves: bounded output, bounded work, or a refusal.

#[test]
fn long_runs_write_a_bounded_time_series_and_overlong_ones_are_refused() {
    let dir = TempDir::new("trust-long");
    // 300 s at 0.01 s would be 30001 rows: the default interval coarsens to stay within bounds.
    let out = dir.0.join("300s");
    run_prototype(&["--duration", "300 s"], &out).success();
    let r = rows(&out);
    assert!(r.len() <= MAX_SAMPLES, "{} rows", r.len());
    assert_eq!(r.len(), 15_001, "300 s at 0.02 s");
    // The peak velocity and the rise time are read on their own 0.01 s grid: the same figures
    // as a 10 s run (the same first 10 s) at 0.01 s output.
    let ten = dir.0.join("10s");
    run_prototype(&["--duration", "10 s"], &ten).success();
    let (a, b) = (summary(&out), summary(&ten));
    for k in ["peak_velocity_cm_per_s", "steady_contraction_cm"] {
        let (x, y) = (a[k].as_f64().unwrap(), b[k].as_f64().unwrap());
        assert!((x - y).abs() <= 1e-3 * y.abs(), "{k}: {x} vs {y}");
    }
    // The rise time is a crossing on that 0.01 s grid, of thresholds (10 and 90 % of the steady
    // contraction) that differ in their last digits between the two runs: within one grid step.
    let (x, y) = (
        a["rise_time_s"].as_f64().unwrap(),
        b["rise_time_s"].as_f64().unwrap(),
    );
    assert!((x - y).abs() <= 0.01 + 1e-9, "rise_time_s: {x} vs {y}");
    // 10⁶ s (it used to take 10⁸ steps and write 10⁸ rows): at most MAX_SAMPLES rows, few steps.
    let out = dir.0.join("1e6s");
    run_prototype(&["--duration", "1e6 s"], &out).success();
    let r = rows(&out);
    assert!(r.len() <= MAX_SAMPLES, "{} rows", r.len());
    assert_eq!(r.last().unwrap()[0], 1e6);
    let s = summary(&out);
    assert_eq!(s["sample_interval_s"].as_f64(), Some(100.0));
    assert!(s["steps"].as_u64().unwrap() < 50_000, "{}", s["steps"]);
    // Beyond MAX_DURATION_S: refused up front, naming the flag and the limit.
    let a = run_prototype(&["--schedule", "inflate:1e9s"], &dir.0.join("1e9s")).code(2);
    let err = stderr(&a);
    for want in ["--schedule inflate:1e9s", "1e9 s", "1000000 s", "e.g. 10 s"] {
        assert!(err.contains(want), "{want:?} missing from: {err}");
    }
    assert!(!dir.0.join("1e9s").exists());
}

#[test]
fn sample_interval_flag_sets_the_rows_and_a_too_fine_one_is_refused() {
    let dir = TempDir::new("trust-interval");
    let out = dir.0.join("coarse");
    run_prototype(&["--duration", "20 s", "--sample-interval", "0.5 s"], &out).success();
    let r = rows(&out);
    assert_eq!(r.len(), 41);
    assert!((r[1][0] - 0.5).abs() < 1e-9, "{}", r[1][0]);
    // 300 s at 1 ms would be 300001 rows: refused with the finest interval that fits.
    let a = run_prototype(
        &["--duration", "300 s", "--sample-interval", "1 ms"],
        &dir.0.join("fine"),
    )
    .code(2);
    let err = stderr(&a);
    for want in [
        "--sample-interval 1 ms",
        "300001 rows",
        "20000",
        "at least 0.02 s",
    ] {
        assert!(err.contains(want), "{want:?} missing from: {err}");
    }
}

#[test]
fn a_huge_inlet_valve_is_handled_in_few_steps() {
    let dir = TempDir::new("trust-valve");
    // 2 ms of a 1000 cm² inlet took 7.7·10⁵ explicit steps; the filled muscle now holds the
    // supply pressure and only the motion is integrated.
    let out = dir.0.join("2ms");
    run_prototype(&["--inlet-area", "1000cm2", "--duration", "2 ms"], &out).success();
    let steps = summary(&out)["steps"].as_u64().unwrap();
    assert!(steps < 1_000, "{steps} steps");
    // A whole cycle: the pressure sits at the supply, then at the atmosphere.
    let out = dir.0.join("cycle");
    run_prototype(
        &[
            "--inlet-area",
            "1000cm2",
            "--schedule",
            "inflate:3s,hold:1s,exhaust:3s",
        ],
        &out,
    )
    .success();
    let s = summary(&out);
    assert!(s["steps"].as_u64().unwrap() < 20_000, "{}", s["steps"]);
    let r = rows(&out);
    let at = |t: f64| r.iter().find(|row| (row[0] - t).abs() < 1e-6).unwrap();
    assert!((at(2.5)[1] - 207.0).abs() < 1e-3, "{} kPa", at(2.5)[1]);
    assert!(at(6.5)[1].abs() < 1e-3, "{} kPa", at(6.5)[1]);
    // The ideal valve lifts the load at least as far as the static equilibrium.
    let x = s["steady_contraction_cm"].as_f64().unwrap();
    let eq = s["static_equilibrium_contraction_cm"].as_f64().unwrap();
    assert!(x >= 0.99 * eq, "{x} vs {eq}");
}

#[test]
fn a_run_beyond_the_step_budget_is_refused_naming_the_flag() {
    let dir = TempDir::new("trust-budget");
    // A needlessly sharp tanh friction is stiff: the run reaches the budget and says which flag.
    let a = run_prototype(
        &[
            "--inlet-area",
            "0.0258cm2",
            "--friction-sharpness",
            "1e4 s/mm",
        ],
        &dir.0.join("run"),
    )
    .code(2);
    let err = stderr(&a);
    for want in [
        "--friction-sharpness 1e4 s/mm",
        "1000000 integration steps",
        "fits",
    ] {
        assert!(err.contains(want), "{want:?} missing from: {err}");
    }
    assert!(!dir.0.join("run").exists());
}

fn fig_3_8(duration_s: f64) -> SimConfig {
    bpm_design::simulate::config(
        207e3,
        4.6,
        0.00258e-4,
        0.00258e-4,
        AreaBasis::Gauge,
        vec![Phase {
            kind: PhaseKind::Inflate,
            duration_s,
            opening: 1.0,
        }],
        1.3,
        0.323,
        None,
    )
}

#[test]
fn the_step_budget_stops_a_run_and_says_what_took_the_steps() {
    let m = Muscle::doumit_pet(2.0, 0.019, 0.013, 0.020).unwrap();
    let mut cfg = fig_3_8(10.0);
    assert_eq!(cfg.max_steps, MAX_STEPS);
    cfg.max_steps = 500;
    match simulate(&m, &cfg) {
        Err(SimError::StepBudget {
            steps,
            estimate,
            cause,
            ..
        }) => {
            assert_eq!(steps, 500);
            assert!(estimate > 500.0, "{estimate}");
            // The pressure is still rising through the small valve when the budget runs out.
            assert_eq!(cause, StiffCause::InletValve);
        }
        other => panic!("{other:?}"),
    }
}

// ---------------------------------------------------------------------------------------------
// 16. An energy balance whose terms are computed apart.

#[test]
fn summary_energy_terms_balance_and_match_their_closed_forms() {
    let dir = TempDir::new("trust-energy");
    let out = dir.0.join("run");
    run_prototype(
        &[
            "--schedule",
            "inflate:6s,hold:1s,exhaust:3s",
            "--deflated-length",
            "32.3 cm",
        ],
        &out,
    )
    .success();
    let s = summary(&out);
    let e = &s["energy"];
    let f = |k: &str| e[k].as_f64().unwrap_or_else(|| panic!("energy.{k}: {e}"));
    // The work of the lossless force (an integrated state) against the kinetic and potential
    // energy (closed forms), the friction work (its own integrated state) and the stop losses.
    let work = f("mechanical_work_j");
    let sum = f("kinetic_j") + f("potential_j") + f("friction_j") + f("impact_j");
    assert!((work - sum).abs() < 1e-5 * work, "{work} vs {sum}");
    assert!(f("friction_j") > 0.0 && f("impact_j") >= 0.0 && f("kinetic_j") >= 0.0);
    // Potential: the weight times the contraction at the end of inflation.
    let x = s["steady_contraction_cm"].as_f64().unwrap() / 100.0;
    let pot = 4.6 * GRAVITY * x;
    assert!(
        (f("potential_j") - pot).abs() < 1e-4 * pot,
        "{} vs {pot}",
        f("potential_j")
    );
    // Stored exergy: P V ln(P/P_atm) − (P − P_atm) V from the row at the end of inflation.
    let r = rows(&out);
    let end = r.iter().find(|row| (row[0] - 6.0).abs() < 1e-6).unwrap();
    let m = Muscle::doumit_pet(2.0, 0.019, 0.013, 0.020).unwrap();
    let theta = geometry::frustum_angle_at_length(&m, end[2] / 100.0).unwrap();
    let v = geometry::frustum_shape(&m, theta).unwrap().gas_volume_m3;
    let p = end[1] * 1e3 + ATMOSPHERE_PA;
    let stored = p * v * (p / ATMOSPHERE_PA).ln() - (p - ATMOSPHERE_PA) * v;
    assert!(
        (f("stored_j") - stored).abs() < 1e-3 * stored,
        "{} vs {stored}",
        f("stored_j")
    );
    // What is left (throttling, heat, bladder) is a remainder and is reported as one.
    let lost = f("input_j") - f("stored_j") - f("potential_j");
    assert!(
        (f("lost_j") - lost).abs() < 2e-3,
        "{} vs {lost}",
        f("lost_j")
    );
    assert!(
        lost > f("friction_j"),
        "the remainder holds the friction work"
    );
}

// ---------------------------------------------------------------------------------------------
// Property: `dynamics::simulate` over the muscle domain returns Ok or Err, never panics, never
// reports an internal error for a valid muscle, and stays within its step budget.

/// Steps allowed to one proptest case (a count): a tenth of the default budget.
const CASE_STEPS: usize = 100_000;

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 128,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(9),
        ..ProptestConfig::default()
    })]

    #[test]
    fn simulate_never_panics_over_the_muscle_domain(
        turns in 0.05f64..6.0,
        d_o_cm in 0.5f64..4.0,
        end_frac in 0.05f64..0.95,
        bladder_cm in 0.3f64..4.0,
        cone_log in -1.3f64..0.3,
        supply_log in 1.0f64..2.8,
        load_log in -4.0f64..-0.7,
        inlet_log in -10.0f64..0.0,
        exhaust_log in -10.0f64..0.0,
        start_frac in -0.05f64..1.05,
        durations in (0.01f64..3.0, 0.001f64..1.0, 0.01f64..3.0),
        opening in 0.0f64..1.0,
        n_g in 1.0f64..1.4,
        sharpness in prop::option::weighted(0.3, 0.0f64..4.0),
    ) {
        let d_o = d_o_cm / 100.0;
        // End fixture as a fraction of the largest braid diameter D_o/sin 20° · sin 78°.
        let d_max = d_o / 20f64.to_radians().sin() * 78f64.to_radians().sin();
        let Ok(mut m) = Muscle::doumit_pet(turns, d_o, end_frac * d_max, bladder_cm / 100.0) else {
            return Ok(());
        };
        m.cone_generator_m *= 10f64.powf(cone_log);
        prop_assume!(m.validate().is_ok());
        let deflated = match geometry::frustum_length_range(&m) {
            Ok((l_min, l_max)) => l_max - start_frac * (l_max - l_min),
            Err(_) => 0.3,
        };
        let (inflate, hold, exhaust) = durations;
        let schedule = vec![
            Phase { kind: PhaseKind::Inflate, duration_s: inflate, opening },
            Phase { kind: PhaseKind::Hold, duration_s: hold, opening: 1.0 },
            Phase { kind: PhaseKind::Exhaust, duration_s: exhaust, opening: 1.0 - 0.5 * opening },
        ];
        // The load as a fraction of the ideal force at 20°, P π D_90²/4 (3 cos² 20° − 1).
        let supply = 10f64.powf(supply_log) * 1e3;
        let d90 = m.braid.d90_m();
        let ideal = supply * std::f64::consts::PI * d90 * d90 / 4.0
            * (3.0 * 20f64.to_radians().cos().powi(2) - 1.0);
        let mut cfg = bpm_design::simulate::config(
            supply,
            10f64.powf(load_log) * ideal / GRAVITY,
            10f64.powf(inlet_log),
            10f64.powf(exhaust_log),
            AreaBasis::Absolute,
            schedule,
            n_g,
            deflated,
            sharpness.map(|k| 10f64.powf(k)),
        );
        cfg.max_steps = CASE_STEPS;
        match simulate(&m, &cfg) {
            Ok(r) => {
                prop_assert!(r.steps <= CASE_STEPS, "{} steps", r.steps);
                prop_assert!(r.samples.len() <= MAX_SAMPLES);
                let e = r.energy;
                let sum = e.kinetic_j + e.potential_j + e.friction_j + e.impact_j;
                prop_assert!(
                    (e.mechanical_work_j - sum).abs() <= 2e-3 * e.mechanical_work_j.abs() + 1e-9,
                    "work {} vs {sum}", e.mechanical_work_j
                );
                prop_assert!(e.friction_j >= -1e-12 && e.impact_j >= -1e-12);
                prop_assert!(r.samples.iter().all(|s| s.pressure_pa.is_finite()
                    && s.length_m.is_finite() && s.force_n.is_finite()));
            }
            Err(SimError::Model(e)) => prop_assert!(false, "internal error: {e}"),
            Err(SimError::StepBudget { steps, .. }) => prop_assert_eq!(steps, CASE_STEPS),
            Err(_) => {}
        }
    }
}

#[test]
fn default_sample_interval_keeps_every_schedule_within_max_samples() {
    for total in [0.5, 10.0, 199.99, 200.0, 300.0, 5000.0, 86_400.0, 1e6] {
        let dt = dynamics::default_sample_interval(total);
        assert!(
            dynamics::sample_rows(total, dt) <= MAX_SAMPLES as f64,
            "{total}: {dt}"
        );
        assert!(dt >= dynamics::FINEST_DEFAULT_SAMPLE_S);
    }
    assert_eq!(dynamics::default_sample_interval(10.0), 0.01);
    assert_eq!(dynamics::default_sample_interval(5000.0), 0.5);
    assert_eq!(dynamics::default_sample_interval(1e6), 100.0);
}
