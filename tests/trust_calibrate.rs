//! Issue 9 ("Answers a designer can trust"), points 3 and 4, end to end and as properties:
//!
//! - #3: a calibration with more parameters never ends worse than the nested one, and the order
//!   of `--fit` does not matter (the issue's own example through the binary, and a property test
//!   on synthetic data with noise through the library);
//! - #4: `bpm identify` says loudly when its model is unstable or its discretisation fell back
//!   to Tustin (the README's example of before), and the example that replaces it identifies a
//!   stable model that predicts its held-out tail.
//!
//! Figures are printed: `cargo test --release --test trust_calibrate -- --nocapture`.

mod common;

use bpm_design::calibrate::{
    Calibration, CalibrationData, CalibrationRequest, Param, Point, calibrate, isometric_force,
};
use bpm_design::model::{GaugePressure, Muscle};
use common::{TempDir, bpm};
use proptest::prelude::*;
use std::path::Path;

/// The grid: 28–32 cm in 1 cm steps × 100–250 kPa in 50 kPa steps.
const LENGTHS_CM: [f64; 5] = [28.0, 29.0, 30.0, 31.0, 32.0];
const PRESSURES_KPA: [f64; 4] = [100.0, 150.0, 200.0, 250.0];

fn json(bytes: &[u8]) -> serde_json::Value {
    serde_json::from_slice(bytes)
        .unwrap_or_else(|e| panic!("not JSON ({e}):\n{}", String::from_utf8_lossy(bytes)))
}

/// `bpm calibrate --data DATA --fit FIT --format json` in `dir`; the JSON report.
fn calibrate_json(dir: &Path, data: &Path, fit: &str, tag: &str) -> serde_json::Value {
    let out = bpm()
        .args(["calibrate", "--data"])
        .arg(data)
        .args(["--fit", fit, "--format", "json", "--out"])
        .arg(dir.join(format!("{tag}.toml")))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "--fit {fit}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    json(&out.stdout)
}

fn fitted(report: &serde_json::Value) -> Vec<(String, f64)> {
    report["values"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| {
            (
                v["param"].as_str().unwrap().to_string(),
                v["value"].as_f64().unwrap(),
            )
        })
        .collect()
}

#[test]
fn a_second_parameter_never_fits_worse_and_the_fit_order_does_not_matter() {
    let dir = TempDir::new("trust-nested");
    // The points: `bpm predict` of n2_D1.9_E1.3_B2.0 on the grid, scaled by 1.08.
    let mut grid = String::from("length_cm,pressure_kpa,n,d_o_cm,end_cm,bladder_cm\n");
    for l in LENGTHS_CM {
        for p in PRESSURES_KPA {
            grid.push_str(&format!("{l},{p},2,1.9,1.3,2.0\n"));
        }
    }
    let grid_path = dir.0.join("grid.csv");
    std::fs::write(&grid_path, grid).unwrap();
    let predicted = bpm()
        .args(["predict", "--data"])
        .arg(&grid_path)
        .output()
        .unwrap();
    assert!(predicted.status.success());
    let text = String::from_utf8(predicted.stdout).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = header
        .iter()
        .position(|h| *h == "predicted_force_n")
        .unwrap();
    let mut points = String::from("length_cm,pressure_kpa,n,d_o_cm,end_cm,bladder_cm,force_n\n");
    for line in lines {
        let cells: Vec<&str> = line.split(',').collect();
        let f: f64 = cells[col].parse().unwrap();
        points.push_str(&format!("{},{:.3}\n", cells[..6].join(","), 1.08 * f));
    }
    let data = dir.0.join("pts.csv");
    std::fs::write(&data, points).unwrap();

    let one = calibrate_json(&dir.0, &data, "friction", "one");
    let two = calibrate_json(&dir.0, &data, "friction,bladder_stiffness", "two");
    let owt = calibrate_json(&dir.0, &data, "bladder_stiffness,friction", "owt");
    let stiff = calibrate_json(&dir.0, &data, "bladder_stiffness", "stiff");
    let rms = |r: &serde_json::Value| r["rms_n"].as_f64().unwrap();
    println!(
        "RMS: friction {:.3} N, bladder_stiffness {:.3} N, both {:.3} N ({:?})",
        rms(&one),
        rms(&stiff),
        rms(&two),
        fitted(&two)
    );
    // Before issue 9: 16.15 N with friction alone, 19.12 N with the stiffness added.
    assert!(
        rms(&two) <= rms(&one) * (1.0 + 1e-12),
        "{} > {}",
        rms(&two),
        rms(&one)
    );
    assert!(rms(&two) <= rms(&stiff) * (1.0 + 1e-12));
    // The same fit, whatever the order asked for, reported in one order.
    assert_eq!(rms(&two), rms(&owt));
    assert_eq!(fitted(&two), fitted(&owt));
    assert_eq!(fitted(&two)[0].0, "friction");
    assert_eq!(two["correlation"], owt["correlation"]);
}

/// The n2_D1.9_E1.3_B2.0 preset, the starting muscle of the property test.
fn n2() -> Muscle {
    Muscle::doumit_pet(2.0, 0.019, 0.013, 0.020).unwrap()
}

/// xorshift64* with Box–Muller: Gaussian noise from a proptest seed.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let v = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        ((v >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// A load cell's readings of a "true" muscle on the grid: its friction and bladder
/// stiffness differ from the preset's, a model error scales every force, and Gaussian noise of
/// `sigma` N is added (a slack muscle reads zero).
fn synthetic(friction: f64, stiffness: f64, scale: f64, sigma: f64, seed: u64) -> CalibrationData {
    let mut truth = n2();
    truth.braid.friction_dynamic *= friction / truth.braid.friction_static;
    truth.braid.friction_static = friction;
    for c in truth.bladder.law.coefficients_kpa.iter_mut() {
        *c *= stiffness;
    }
    let mut rng = Rng(seed | 1);
    let mut points = Vec::new();
    for l in LENGTHS_CM {
        for p in PRESSURES_KPA {
            let f = isometric_force(&truth, l / 100.0, GaugePressure(p * 1e3)).unwrap();
            let force_n = if f <= 0.0 {
                0.0
            } else {
                (scale * f + sigma * rng.normal()).max(0.0)
            };
            points.push(Point {
                row: points.len() + 1,
                length_m: l / 100.0,
                pressure_pa: p * 1e3,
                force_n,
                prototype: None,
            });
        }
    }
    CalibrationData {
        source: "synthetic.csv".into(),
        points,
    }
}

fn fit(data: &CalibrationData, params: &[Param]) -> Calibration {
    calibrate(
        data,
        &CalibrationRequest {
            start: Some(n2()),
            fit: params.to_vec(),
        },
    )
    .unwrap()
}

/// The shared constants, which every subset of can be fitted on one prototype's rows.
const POOL: [Param; 4] = [
    Param::Friction,
    Param::BladderThickness,
    Param::BladderStiffness,
    Param::Wall,
];

/// (a set of 2–3 parameters, a proper non-empty subset of it, the set in another order).
fn nested_sets() -> impl Strategy<Value = (Vec<Param>, Vec<Param>, Vec<Param>)> {
    prop::sample::subsequence(POOL.to_vec(), 2..=3).prop_flat_map(|set| {
        let n = set.len();
        (
            Just(set.clone()),
            prop::sample::subsequence(set.clone(), 1..n),
            Just(set).prop_shuffle(),
        )
    })
}

proptest! {
    #![proptest_config(ProptestConfig {
        failure_persistence: None,
        ..ProptestConfig::with_cases(16)
    })]

    /// (a) More parameters never end with a higher cost than a nested subset of them, and (b)
    /// the order of the list changes nothing: values, standard errors, cost.
    #[test]
    fn more_freedom_never_fits_worse_and_order_does_not_matter(
        (set, subset, shuffled) in nested_sets(),
        friction in 0.02f64..0.35,
        stiffness in 0.7f64..1.5,
        scale in 0.95f64..1.12,
        sigma in 0.5f64..4.0,
        seed in any::<u64>(),
    ) {
        let data = synthetic(friction, stiffness, scale, sigma, seed);
        let big = fit(&data, &set);
        let small = fit(&data, &subset);
        prop_assert!(
            big.rms_n <= small.rms_n * (1.0 + 1e-9) + 1e-12,
            "{set:?}: {} N > {subset:?}: {} N",
            big.rms_n,
            small.rms_n
        );
        let other = fit(&data, &shuffled);
        prop_assert_eq!(big.rms_n, other.rms_n);
        prop_assert_eq!(&big.values, &other.values);
        prop_assert_eq!(&big.correlation, &other.correlation);
        prop_assert_eq!(&big.muscle, &other.muscle);
    }
}

/// `bpm simulate` of n2_D1.9_E1.3_B2.0 on the thesis valve into `dir`, with `extra` arguments.
fn simulate(dir: &Path, extra: &[&str]) {
    bpm()
        .args([
            "simulate",
            "--prototype",
            "n2_D1.9_E1.3_B2.0",
            "--supply",
            "207kPa",
            "--inlet-area",
            "0.00258cm2",
        ])
        .args(extra)
        .arg("--out")
        .arg(dir)
        .assert()
        .success();
}

/// `bpm identify … --decimate 10 [--format json]` on `dir/timeseries.csv`: (stdout, stderr).
fn identify(dir: &Path, format: Option<&str>) -> (String, String) {
    let mut cmd = bpm();
    cmd.args(["identify", "--data"])
        .arg(dir.join("timeseries.csv"))
        .args([
            "--input",
            "pressure_kpa",
            "--output",
            "contraction_cm",
            "--decimate",
            "10",
        ]);
    if let Some(f) = format {
        cmd.args(["--format", f]);
    }
    let out = cmd.output().unwrap();
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(out.status.success(), "{stderr}");
    (String::from_utf8(out.stdout).unwrap(), stderr)
}

#[test]
fn identify_warns_loudly_about_an_unstable_model_and_says_why_it_used_tustin() {
    // The README's example of before: one inflation, after which nothing moves.
    let dir = TempDir::new("trust-identify-bad");
    let sim = dir.0.join("sim");
    simulate(&sim, &[]);
    let (text, stderr) = identify(&sim, None);
    println!("{text}{stderr}");
    assert!(
        stderr.contains("warning: the identified model is UNSTABLE"),
        "{stderr}"
    );
    assert!(
        stderr.contains("warning: the exact zero-order-hold inverse is impossible"),
        "{stderr}"
    );
    assert!(stderr.contains("negative real axis"), "{stderr}");
    assert!(
        stderr.contains("warning: the output does not vary over the held-out tail"),
        "{stderr}"
    );
    assert!(
        text.contains("UNSTABLE") && text.contains("warnings:"),
        "{text}"
    );
    // No fit % made of rounding errors (it printed −8·10^15 % before).
    let held_out = text
        .lines()
        .find(|l| l.starts_with("simulated, held-out tail"))
        .unwrap();
    assert!(held_out.ends_with("NRMS –, fit –"), "{held_out}");

    let (out, _) = identify(&sim, Some("json"));
    let j = json(out.as_bytes());
    assert_eq!(j["stable"], false);
    assert_eq!(j["discretisation"], "tustin");
    assert!(
        j["discretisation_reason"]
            .as_str()
            .unwrap()
            .contains("negative real axis")
    );
    assert!(j["condition_number"].as_f64().unwrap() > 1.0);
    assert!(j["condition_warning"].as_f64().is_some());
    assert_eq!(j["coefficients"]["a"].as_array().unwrap().len(), 2);
    assert_eq!(j["transfer_function"]["denominator"][0], 1.0);
    let warnings = j["warnings"].as_array().unwrap();
    assert!(warnings.len() >= 3, "{warnings:?}");
    let right_half = j["continuous_poles"]
        .as_array()
        .unwrap()
        .iter()
        .any(|p| p["re"].as_f64().unwrap() >= 0.0);
    assert!(right_half, "{j}");
}

#[test]
fn the_new_readme_example_identifies_a_stable_model_that_predicts_its_held_out_tail() {
    let dir = TempDir::new("trust-identify-good");
    let sim = dir.0.join("sim");
    simulate(
        &sim,
        &[
            "--mass",
            "4.6kg",
            "--area-basis",
            "gauge",
            "--deflated-length",
            "32.3cm",
            "--schedule",
            "inflate:3s,exhaust:4s,inflate@60%:3s,exhaust:4s,inflate:2s,exhaust:4s,\
             inflate@80%:3s,exhaust:4s",
        ],
    );
    let (text, stderr) = identify(&sim, None);
    println!("{text}{stderr}");
    assert!(!stderr.contains("warning"), "{stderr}");
    assert!(text.contains("exact zero-order-hold inverse") && text.contains("; stable"));
    let (out, stderr) = identify(&sim, Some("json"));
    assert!(!stderr.contains("warning"), "{stderr}");
    let j = json(out.as_bytes());
    assert_eq!(j["stable"], true);
    assert_eq!(j["discretisation"], "zoh");
    assert!(j["discretisation_reason"].is_null());
    assert_eq!(j["warnings"].as_array().unwrap().len(), 0);
    let held_out = j["validation"]["fit_pct"].as_f64().unwrap();
    assert!(held_out > 75.0, "held-out fit {held_out} %");
    assert!(j["condition_number"].as_f64().unwrap() < j["condition_warning"].as_f64().unwrap());
}
