//! The calibration library (`bpm calibrate`, `bpm predict`, `bpm identify`) through its public API:
//! parameters recovered from synthetic data, the thesis isometric table held out by prototype, a
//! commercial muscle known only by its size, the ARX model of thesis (8-16)/(8-17), and bad data.
//!
//! Figures are printed: `cargo test --release --test calibrate -- --nocapture`.

use bpm_design::calibrate::identify::{
    Arx, Conversion, IdentifyError, continuous_tf, fit_arx, identify, parse_series,
};
use bpm_design::calibrate::{
    CalibrateError, Calibration, CalibrationData, CalibrationRequest, Param, calibrate,
    commercial_start, isometric_force, predict_csv,
};
use bpm_design::model::muscle::{
    Bladder, Braid, PET_BAND_WIDTH_M, StressLaw, default_cone_generator,
};
use bpm_design::model::{ForceModel, GaugePressure, ModelId, Muscle, force::ForceBased};
use std::f64::consts::PI;
use std::fmt::Write;

const ISOMETRIC: &str = include_str!("data/isometric_force.csv");

/// xorshift64* with Box–Muller: deterministic Gaussian noise without a dependency.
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
        (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
    }
}

fn n2() -> Muscle {
    Muscle::doumit_pet(2.0, 0.019, 0.013, 0.020).unwrap()
}

/// The force a load cell reads: the model's force, zero while the muscle is slack, plus noise.
fn measured(m: &Muscle, l: f64, p_pa: f64, sigma: f64, rng: &mut Rng) -> f64 {
    let f = isometric_force(m, l, GaugePressure(p_pa)).unwrap();
    if f <= 0.0 {
        0.0
    } else {
        (f + sigma * rng.normal()).max(0.0)
    }
}

fn value(c: &Calibration, p: Param) -> (f64, f64) {
    let v = c.values.iter().find(|v| v.param == p).unwrap();
    (v.value, v.std_error.expect("a standard error"))
}

fn no_nan(s: &str) {
    assert!(!s.contains("NaN") && !s.contains("inf"), "{s}");
}

#[test]
fn synthetic_parameters_come_back_within_two_standard_errors() {
    // n2_D1.9_E1.3_B2.0 with friction 0.26 and a bladder 1.35 times as stiff as (5-1).
    let (mu, k) = (0.26, 1.35);
    let mut truth = n2();
    truth.braid.friction_static = mu;
    truth.braid.friction_dynamic = mu;
    for c in truth.bladder.law.coefficients_kpa.iter_mut() {
        *c *= k;
    }
    let mut rng = Rng(0x5EED_1234_ABCD_0001);
    let mut csv = String::from("n,d_o_cm,end_cm,bladder_cm,length_cm,pressure_kpa,force_n\n");
    for l_cm in [25.0, 26.5, 28.0, 29.5, 31.0, 32.5] {
        for p_kpa in [0.0, 50.0, 100.0, 150.0, 200.0, 250.0, 300.0, 350.0] {
            let f = measured(&truth, l_cm / 100.0, p_kpa * 1e3, 2.0, &mut rng);
            writeln!(csv, "2,1.9,1.3,2.0,{l_cm},{p_kpa},{f:.3}").unwrap();
        }
    }
    let data = CalibrationData::parse("synthetic.csv", &csv).unwrap();
    let req = CalibrationRequest {
        start: None,
        fit: vec![Param::Friction, Param::BladderStiffness],
    };
    let cal = calibrate(&data, &req).unwrap();
    println!("{}", cal.report());
    let (mu_fit, mu_se) = value(&cal, Param::Friction);
    let (k_fit, k_se) = value(&cal, Param::BladderStiffness);
    println!(
        "synthetic: friction {mu_fit:.4} ± {mu_se:.4} (truth {mu}), bladder_stiffness {k_fit:.4} ± {k_se:.4} (truth {k})"
    );
    assert!(
        (mu_fit - mu).abs() <= 2.0 * mu_se,
        "friction {mu_fit} ± {mu_se}"
    );
    assert!(
        (k_fit - k).abs() <= 2.0 * k_se,
        "stiffness {k_fit} ± {k_se}"
    );
    // The noise is 2 N: the fit's residual RMS is that, the start's much larger.
    assert!(
        cal.rms_n < 2.5 && cal.start_rms_n > 3.0 * cal.rms_n,
        "{}",
        cal.rms_n
    );
    assert!(cal.warnings.is_empty(), "{:?}", cal.warnings);
    // The fitted muscle carries the values and serialises.
    assert_eq!(cal.muscle.braid.friction_static, mu_fit);
    let toml = bpm_design::muscle_file::to_toml(&cal.muscle, &cal.toml_header());
    assert!(
        toml.starts_with("# calibrated by bpm calibrate on synthetic.csv"),
        "{toml}"
    );
    let json = serde_json::to_string(&cal).unwrap();
    assert!(json.contains("\"param\":\"bladder_stiffness\"") && !json.contains("null,null"));
    assert_eq!(data.default_fit(), vec![Param::Friction]);
    assert_eq!(
        bpm_design::muscle_file::parse("x.toml", &toml).unwrap(),
        cal.muscle
    );
    // Residual chart data: one row per input row, rows at zero pressure predicted as zero.
    assert_eq!(cal.residuals.len(), 48);
    assert!(
        cal.residuals
            .iter()
            .filter(|r| r.pressure_pa == 0.0)
            .all(|r| r.predicted_n == 0.0)
    );
    assert_eq!(cal.per_length.len(), 6);
    assert!(
        cal.per_length
            .iter()
            .all(|l| l.rows == 8 && l.nrms_pct.is_some())
    );
    no_nan(&cal.report());
    no_nan(&cal.residuals_csv());
    // Standard errors scale as the noise: exact data gives a near-exact fit.
    let mut exact = String::from("n,d_o_cm,end_cm,bladder_cm,length_cm,pressure_kpa,force_n\n");
    for l_cm in [25.0, 28.0, 31.0] {
        for p_kpa in [100.0, 200.0, 300.0] {
            let f = isometric_force(&truth, l_cm / 100.0, GaugePressure(p_kpa * 1e3)).unwrap();
            writeln!(exact, "2,1.9,1.3,2.0,{l_cm},{p_kpa},{f}").unwrap();
        }
    }
    let cal = calibrate(&CalibrationData::parse("exact.csv", &exact).unwrap(), &req).unwrap();
    let (mu_fit, _) = value(&cal, Param::Friction);
    let (k_fit, _) = value(&cal, Param::BladderStiffness);
    assert!(
        (mu_fit - mu).abs() < 1e-5 && (k_fit - k).abs() < 1e-4,
        "{mu_fit} {k_fit}"
    );
}

/// MAPE of the isometric force over `data`, each row on its own prototype, with the calibration's
/// shared constants applied (or the preset), %.
fn mape(cal: Option<&Calibration>, data: &CalibrationData) -> f64 {
    let mut sum = 0.0;
    let mut n = 0;
    for p in &data.points {
        let base = p.prototype.as_ref().unwrap().muscle().unwrap();
        let m = match cal {
            Some(c) => c.with_shared_constants(&base).unwrap(),
            None => base,
        };
        let f = isometric_force(&m, p.length_m, GaugePressure(p.pressure_pa)).unwrap();
        if p.force_n != 0.0 {
            sum += ((f - p.force_n) / p.force_n).abs();
            n += 1;
        }
    }
    100.0 * sum / n as f64
}

#[test]
fn thesis_rows_of_one_prototype_predict_the_others_no_worse_than_the_preset() {
    let data = CalibrationData::parse("isometric_force.csv", ISOMETRIC).unwrap();
    let mut keys: Vec<String> = data
        .points
        .iter()
        .map(|p| p.prototype.as_ref().unwrap().key())
        .collect();
    keys.dedup();
    assert_eq!(keys.len(), 4);
    println!(
        "\nthesis isometric rows (207 kPa): calibrate on one prototype, predict the other three"
    );
    println!(
        "{:<28} {:<18} {:>26} {:>12} {:>12} {:>12} {:>12}",
        "fit", "trained on", "fitted", "train preset", "train cal", "others preset", "others cal"
    );
    let mut n2_result = None;
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let mut folds = 0;
    for fit in ["friction", "friction,bladder_stiffness"] {
        for key in &keys {
            let train = data.filter(|k| k == key);
            let others = data.filter(|k| k != key);
            let req = CalibrationRequest {
                start: None,
                fit: Param::parse_list(fit).unwrap(),
            };
            let cal = calibrate(&train, &req).unwrap();
            let fitted: Vec<String> = cal
                .values
                .iter()
                .map(|v| {
                    format!(
                        "{:.3}±{}",
                        v.value,
                        v.std_error.map_or("–".into(), |e| format!("{e:.3}"))
                    )
                })
                .collect();
            let (preset, calibrated) = (mape(None, &others), mape(Some(&cal), &others));
            println!(
                "{:<28} {:<18} {:>26} {:>11.2}% {:>11.2}% {:>12.2}% {:>11.2}%",
                fit,
                key,
                fitted.join(" "),
                mape(None, &train),
                mape(Some(&cal), &train),
                preset,
                calibrated
            );
            if fit == "friction" && key == "n2_D1.9_E2.5_B2" {
                n2_result = Some((preset, calibrated, cal.value(Param::Friction).unwrap()));
            }
            // Every fold, not one: its friction is a coefficient (0…1), it fits its own rows no
            // worse than the preset, and its figures are the README's row for it.
            let mu = cal.value(Param::Friction).unwrap();
            assert!((0.0..=1.0).contains(&mu), "{key}: {mu}");
            assert!(cal.rms_n <= cal.start_rms_n, "{key} ({fit})");
            if fit == "friction" {
                folds += 1;
                let v = &cal.values[0];
                let fitted = match v.std_error {
                    Some(e) if v.value > 0.0 => format!("{:.3} ± {e:.3}", v.value),
                    _ => format!("{:.3} (at its bound)", v.value),
                };
                let row = format!(
                    "| {} | {fitted} | {preset:.2} % | {calibrated:.2} % |",
                    key.trim_end_matches("_B2")
                );
                assert!(readme.contains(&row), "the README lacks {row}");
                // The README's reading of the table: only the n2 and n8 calibrations transfer
                // (no worse than the preset on the other three, within 0.5 points); n1's and
                // n3's pull the friction towards their own misfit and predict the others worse.
                if key.starts_with("n2_") || key.starts_with("n8_") {
                    assert!(
                        calibrated <= preset + 0.5,
                        "{key}: {calibrated} vs {preset}"
                    );
                } else {
                    assert!(calibrated > preset + 0.5, "{key}: {calibrated} vs {preset}");
                }
            }
        }
    }
    // All four prototypes at once: one shared friction, each row on its own geometry.
    let all = calibrate(
        &data,
        &CalibrationRequest {
            start: None,
            fit: vec![Param::Friction],
        },
    )
    .unwrap();
    assert_eq!(all.prototypes.len(), 4);
    println!(
        "all 24 rows: friction {:.4} ± {:.4}, MAPE {:.2} % (preset {:.2} %)",
        all.values[0].value,
        all.values[0].std_error.unwrap(),
        mape(Some(&all), &data),
        mape(None, &data)
    );
    assert_eq!(folds, 4);
    assert!(all.rms_n <= all.start_rms_n);
    // The thesis's main prototype (n2_D1.9, chapters 7 and 8) fixes the friction coefficient,
    // the one constant the preset takes from a handbook (PET on PET 0.2–0.3) rather than a fit.
    let (preset, calibrated, mu) = n2_result.unwrap();
    println!("n2 → others: friction {mu:.4}; MAPE {calibrated:.2} % vs preset {preset:.2} %");
    assert!((0.1..=0.3).contains(&mu), "{mu}");
    assert!(calibrated <= preset + 0.5, "{calibrated} vs {preset}");
}

/// A commercial-like muscle the preset does not know: made at 14° (not 20°), n = 1.6, 10° coverage,
/// friction 0.3; nominal length 20 cm, inner diameter 8 mm.
fn commercial_truth() -> Muscle {
    let (l0, d0, n) = (0.20, 0.010, 1.6);
    let ly = (l0 * l0 + (PI * n * d0) * (PI * n * d0)).sqrt();
    let js = 10f64.to_radians();
    let braid = Braid {
        fibre_length_m: ly,
        turns: n,
        band_count: 2.0 * (ly / n) * js.sin() * js.cos() / PET_BAND_WIDTH_M,
        band_width_m: PET_BAND_WIDTH_M,
        thickness_m: 0.508e-3,
        fibre_modulus_pa: 3.0e9,
        poisson_ratio: 0.4,
        friction_static: 0.3,
        friction_dynamic: 0.3,
    };
    let bladder = Bladder {
        diameter_m: 0.010,
        thickness_m: 0.001,
        length_m: l0,
        law: StressLaw::thesis_butyl(),
    };
    let cone = default_cone_generator(&braid, 0.010).unwrap();
    Muscle::new(braid, bladder, 0.010, cone).unwrap()
}

/// The commercial muscle's force map: 6 lengths (m) × 8 pressures 0…600 kPa, 3 N noise, zero
/// while slack.
fn commercial_map() -> (Vec<f64>, Vec<f64>, Vec<Vec<f64>>) {
    let truth = commercial_truth();
    let (lmin, lmax) = ForceBased.length_range(&truth).unwrap();
    let lengths: Vec<f64> = (0..6).map(|i| 0.15 + 0.009 * i as f64).collect();
    assert!(lengths[0] > lmin && lengths[5] < lmax, "{lmin} {lmax}");
    let pressures: Vec<f64> = (0..8).map(|i| 600.0 * i as f64 / 7.0).collect();
    let mut rng = Rng(0xC0FF_EE00_1234_5678);
    let mut map = vec![vec![0.0; pressures.len()]; lengths.len()];
    for (i, &l) in lengths.iter().enumerate() {
        for (j, &p) in pressures.iter().enumerate() {
            map[i][j] = measured(&truth, l, p * 1e3, 3.0, &mut rng);
        }
    }
    (lengths, pressures, map)
}

/// The calibration table of the commercial muscle at the lengths `rows` (indices).
fn commercial_csv(rows: &[usize]) -> String {
    let (lengths, pressures, map) = commercial_map();
    let mut csv =
        String::from("nominal_length_m,inner_diameter_mm,length_cm,pressure_kpa,force_n\n");
    for &i in rows {
        for (j, p) in pressures.iter().enumerate() {
            writeln!(
                csv,
                "0.20,8,{:.2},{p:.3},{:.3}",
                lengths[i] * 100.0,
                map[i][j]
            )
            .unwrap();
        }
    }
    csv
}

#[test]
fn commercial_muscle_fitted_at_two_lengths_predicts_its_force_map() {
    let truth = commercial_truth();
    let (lengths, pressures, map) = commercial_map();
    let fit_on = [1usize, 4];
    let csv = commercial_csv(&fit_on);
    let data = CalibrationData::parse("commercial.csv", &csv).unwrap();
    assert_eq!(
        data.default_fit(),
        vec![Param::FibreLength, Param::Turns, Param::Friction]
    );
    let req = CalibrationRequest {
        start: None,
        fit: vec![Param::FibreLength, Param::Turns, Param::Friction],
    };
    let cal = calibrate(&data, &req).unwrap();
    println!("{}", cal.report());
    let start = commercial_start(0.20, 0.008, None).unwrap();
    println!(
        "commercial: L_y {:.2} → {:.2} cm (truth {:.2}), n {:.3} → {:.3} (truth 1.6), friction {:.3} (truth 0.3)",
        start.braid.fibre_length_m * 100.0,
        cal.muscle.braid.fibre_length_m * 100.0,
        truth.braid.fibre_length_m * 100.0,
        start.braid.turns,
        cal.muscle.braid.turns,
        cal.muscle.braid.friction_static
    );
    // Predict the other four lengths through predict_csv, as `bpm predict` would.
    let mut rest = String::from("length_cm,pressure_kpa,force_n\n");
    let mut measured_rest = Vec::new();
    for i in (0..lengths.len()).filter(|i| !fit_on.contains(i)) {
        for (j, p) in pressures.iter().enumerate() {
            writeln!(rest, "{:.2},{p:.3},{:.3}", lengths[i] * 100.0, map[i][j]).unwrap();
            measured_rest.push(map[i][j]);
        }
    }
    let out = predict_csv(Some(&cal.muscle), ModelId::ForceBased, "rest.csv", &rest).unwrap();
    no_nan(&out);
    let predicted: Vec<f64> = out
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(3).unwrap().parse().unwrap())
        .collect();
    let rms = (predicted
        .iter()
        .zip(&measured_rest)
        .map(|(a, b)| (a - b) * (a - b))
        .sum::<f64>()
        / predicted.len() as f64)
        .sqrt();
    let hi = measured_rest.iter().cloned().fold(f64::MIN, f64::max);
    let lo = measured_rest.iter().cloned().fold(f64::MAX, f64::min);
    let nrms = 100.0 * rms / (hi - lo);
    // The uncalibrated start for comparison.
    let start_out = predict_csv(Some(&start), ModelId::ForceBased, "rest.csv", &rest).unwrap();
    let start_pred: Vec<f64> = start_out
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(3).unwrap().parse().unwrap())
        .collect();
    let start_rms = (start_pred
        .iter()
        .zip(&measured_rest)
        .map(|(a, b)| (a - b) * (a - b))
        .sum::<f64>()
        / start_pred.len() as f64)
        .sqrt();
    println!(
        "commercial: other four lengths NRMS {nrms:.2} % (RMS {rms:.2} N; the uncalibrated start: {:.1} %)",
        100.0 * start_rms / (hi - lo)
    );
    assert!(nrms <= 10.0, "{nrms}");
    // The threshold is reproduced: rows the truth reads as zero are predicted as (near) zero.
    assert!(
        measured_rest
            .iter()
            .zip(&predicted)
            .all(|(m, p)| *m > 0.0 || *p < 10.0)
    );
}

/// Thesis (8-16) in this crate's indexing.
fn thesis_8_16() -> (Vec<f64>, Vec<f64>) {
    (vec![1.8716, -0.8775], vec![0.1286, -0.1225])
}

/// A PRBS-like input: levels held for 1…8 samples.
fn prbs(n: usize, rng: &mut Rng) -> Vec<f64> {
    let mut u = Vec::with_capacity(n);
    while u.len() < n {
        let level = if rng.uniform() < 0.5 { 0.0 } else { 100.0 };
        let hold = 1 + (rng.uniform() * 8.0) as usize;
        u.extend(std::iter::repeat_n(level, hold));
    }
    u.truncate(n);
    u
}

fn arx_series(u: &[f64], noise: f64, rng: &mut Rng) -> Vec<f64> {
    let (a, b) = thesis_8_16();
    let mut y = vec![0.0; u.len()];
    for k in 2..u.len() {
        y[k] = a[0] * y[k - 1]
            + a[1] * y[k - 2]
            + b[0] * u[k - 1]
            + b[1] * u[k - 2]
            + noise * rng.normal();
    }
    y
}

#[test]
fn arx_recovers_thesis_8_16_exactly_without_noise_and_within_2_sigma_with() {
    let mut rng = Rng(0xA2C5_0000_0000_0816);
    let u = prbs(800, &mut rng);
    let y = arx_series(&u, 0.0, &mut rng);
    let arx = fit_arx("8-16", &y, &u, 2, 0.2).unwrap();
    let (a, b) = thesis_8_16();
    let err = arx
        .a
        .iter()
        .zip(&a)
        .chain(arx.b.iter().zip(&b))
        .map(|(x, t)| (x - t).abs())
        .fold(0.0, f64::max);
    println!(
        "ARX without noise: {}  (largest coefficient error {err:.2e})",
        arx.equation()
    );
    assert!(err < 1e-6, "{err}");
    assert!(arx.offset.abs() < 1e-6);

    // Equation-error noise (the ARX noise model 8-2): every coefficient within 2σ of the truth.
    let y = arx_series(&u, 0.05, &mut rng);
    let arx = fit_arx("8-16 + noise", &y, &u, 2, 0.2).unwrap();
    println!("ARX with noise σ = 0.05: {}", arx.equation());
    for (i, (x, t)) in arx.a.iter().zip(&a).enumerate() {
        println!("  a{} = {x:.5} ± {:.5} (truth {t})", i + 1, arx.a_std[i]);
        assert!(
            (x - t).abs() <= 2.0 * arx.a_std[i],
            "a{}: {x} ± {}",
            i + 1,
            arx.a_std[i]
        );
    }
    for (i, (x, t)) in arx.b.iter().zip(&b).enumerate() {
        println!("  b{} = {x:.5} ± {:.5} (truth {t})", i + 1, arx.b_std[i]);
        assert!(
            (x - t).abs() <= 2.0 * arx.b_std[i],
            "b{}: {x} ± {}",
            i + 1,
            arx.b_std[i]
        );
    }
    assert!(arx.offset.abs() <= 2.0 * arx.offset_std);
}

#[test]
fn continuous_transfer_function_of_8_16_is_thesis_8_17() {
    // (8-17): (0.67 s + 0.1628) / (s² + 0.6534 s + 0.158): the exact ZOH inverse of (8-16)
    // reproduces it with a sample time of 0.2 s (the thesis does not print its sample time).
    let (a, b) = thesis_8_16();
    let arx = Arx {
        order: 2,
        a,
        b,
        offset: 0.0,
        a_std: vec![0.0; 2],
        b_std: vec![0.0; 2],
        offset_std: 0.0,
        dt_s: 0.2,
        residual_rms: 0.0,
        equations: 0,
    };
    let tf = continuous_tf(&arx);
    println!(
        "8-16 at dt = 0.2 s: {tf}   (thesis 8-17: (0.67 s + 0.1628) / (s^2 + 0.6534 s + 0.158))"
    );
    assert_eq!(tf.method, Conversion::ZeroOrderHold);
    let rel = |x: f64, t: f64| ((x - t) / t).abs();
    assert!(rel(tf.numerator[0], 0.67) < 0.005, "{tf}");
    assert!(rel(tf.numerator[1], 0.1628) < 0.005, "{tf}");
    assert!(rel(tf.denominator[1], 0.6534) < 0.005, "{tf}");
    assert!(rel(tf.denominator[2], 0.158) < 0.005, "{tf}");
}

#[test]
fn identify_works_on_the_timeseries_that_simulate_writes() {
    use bpm_design::model::dynamics::{Phase, PhaseKind};
    use bpm_design::simulate::{AreaBasis, SimRequest, config, run};
    let phase = |kind, duration_s, opening| Phase {
        kind,
        duration_s,
        opening,
    };
    // Inflate/exhaust cycles of different lengths and valve openings, as in the thesis's tests.
    let mut schedule = Vec::new();
    for (inflate, exhaust, opening) in [
        (2.0, 2.0, 1.0),
        (1.0, 1.5, 0.6),
        (3.0, 2.5, 1.0),
        (1.5, 1.0, 0.8),
        (2.5, 3.0, 1.0),
        (0.8, 1.2, 1.0),
        (2.0, 2.5, 0.7),
        (1.2, 2.0, 1.0),
        (2.5, 2.0, 1.0),
        (1.0, 2.5, 0.9),
    ] {
        schedule.push(phase(PhaseKind::Inflate, inflate, opening));
        schedule.push(phase(PhaseKind::Exhaust, exhaust, 1.0));
    }
    let cfg = config(
        207e3,
        4.6,
        0.00258e-4,
        0.00258e-4,
        AreaBasis::Gauge,
        schedule,
        1.3,
        0.323,
        None,
    );
    let req = SimRequest {
        muscle: n2(),
        source: "n2_D1.9_E1.3".into(),
        config: cfg,
        given_inlet_area_m2: 0.00258e-4,
        area_basis: AreaBasis::Gauge,
        tank_m3: None,
    };
    let files = run(&req).unwrap();
    let (_, ts) = files.iter().find(|(n, _)| n == "timeseries.csv").unwrap();
    let text = std::str::from_utf8(ts).unwrap();
    let series = parse_series(
        "timeseries.csv",
        text,
        "pressure_kpa",
        "contraction_cm",
        None,
    )
    .unwrap();
    assert!((series.dt_s - 0.01).abs() < 1e-9, "{}", series.dt_s);
    assert_eq!(series.y.len(), text.lines().count() - 1);
    // At the simulator's 10 ms an order-2 ARX sees mostly y(k−1); at 0.1 s it sees the dynamics.
    let coarse = series.decimate(10);
    assert!((coarse.dt_s - 0.1).abs() < 1e-9);
    let id = identify(&coarse, 2, Some(0.25)).unwrap();
    println!("{}", id.report());
    no_nan(&id.report());
    let v = id.validation.as_ref().unwrap();
    assert!(v.nrms_pct.is_some() && v.fit_pct.is_some());
    // A linear model of a muscle with stiction and a threshold: it follows the contraction on the
    // held-out cycles, not closely (the thesis's finding too, Fig. 8-7, 8-8).
    assert!(v.fit_pct.unwrap() > 40.0, "{v:?}");
    let first = identify(&series, 1, Some(0.25)).unwrap();
    assert_eq!(first.tf.method, Conversion::ZeroOrderHold);
    assert!(first.validation.unwrap().fit_pct.unwrap() > 40.0);
}

#[test]
fn predict_keeps_the_columns_and_adds_prediction_and_error() {
    let out = predict_csv(None, ModelId::ForceBased, "isometric_force.csv", ISOMETRIC).unwrap();
    let mut lines = out.lines();
    let header = lines.next().unwrap();
    let input_header = ISOMETRIC.lines().next().unwrap();
    assert_eq!(
        header,
        format!("{input_header},predicted_force_n,error_pct")
    );
    assert_eq!(lines.clone().count(), 24);
    // The first row: n1_D1.9_E2.5 at 15.5 cm, measured 688 N.
    let first: Vec<&str> = lines.next().unwrap().split(',').collect();
    let m = Muscle::doumit_pet(1.0, 0.019, 0.025, 0.020).unwrap();
    let f = isometric_force(&m, 0.155, GaugePressure(207e3)).unwrap();
    assert_eq!(first[11], format!("{f:.3}"));
    assert_eq!(first[12], format!("{:.3}", 100.0 * (f - 688.0) / 688.0));
    no_nan(&out);
    // Without a measured force there is no error column; with a muscle every row uses it.
    let out = predict_csv(
        Some(&n2()),
        ModelId::TonduLopez,
        "p.csv",
        "length_cm,pressure_kpa,note\n30,207,a\n28,100,b\n",
    )
    .unwrap();
    assert!(
        out.starts_with("length_cm,pressure_kpa,note,predicted_force_n\n"),
        "{out}"
    );
    assert!(out.contains(",b,"), "{out}");
}

fn calibration_error(text: &str, fit: &[Param]) -> String {
    let req = CalibrationRequest {
        start: None,
        fit: fit.to_vec(),
    };
    match CalibrationData::parse("bad.csv", text).and_then(|d| calibrate(&d, &req)) {
        Ok(_) => panic!("expected an error for\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_calibration_data_is_a_clear_error() {
    let f = [Param::Friction, Param::BladderStiffness];
    let head = "n,d_o_cm,end_cm,length_cm,pressure_kpa,force_n\n";
    // Too few rows.
    let e = calibration_error(
        &format!("{head}2,1.9,1.3,30,207,400\n2,1.9,1.3,28,207,300\n"),
        &f,
    );
    assert!(
        e.contains("bad.csv") && e.contains("2 rows") && e.contains("2 parameters"),
        "{e}"
    );
    // All forces zero.
    let e = calibration_error(
        &format!("{head}2,1.9,1.3,30,0,0\n2,1.9,1.3,28,10,0\n2,1.9,1.3,26,20,0\n"),
        &f,
    );
    assert!(e.contains("every measured force is zero"), "{e}");
    // One operating point.
    let e = calibration_error(
        &format!("{head}2,1.9,1.3,30,207,400\n2,1.9,1.3,30,207,401\n2,1.9,1.3,30,207,399\n"),
        &f,
    );
    assert!(e.contains("same length") && e.contains("pressure"), "{e}");
    // Every row at zero pressure.
    let e = calibration_error(
        &format!("{head}2,1.9,1.3,30,0,1\n2,1.9,1.3,29,0,2\n2,1.9,1.3,28,0,1\n"),
        &f,
    );
    assert!(e.contains("zero pressure"), "{e}");
    // A non-number: file, row, line and column.
    let e = calibration_error(
        &format!("{head}2,1.9,1.3,30,207,400\n2,1.9,1.3,28,abc,300\n"),
        &f,
    );
    assert!(
        e.contains("bad.csv")
            && e.contains("row 2")
            && e.contains("line 3")
            && e.contains("pressure_kpa")
            && e.contains("abc"),
        "{e}"
    );
    // Missing columns.
    let e = calibration_error("n,d_o_cm,end_cm,length_cm,force_n\n2,1.9,1.3,30,400\n", &f);
    assert!(e.contains("bad.csv") && e.contains("pressure_kpa"), "{e}");
    let e = calibration_error("length_cm,pressure_kpa\n30,207\n", &f);
    assert!(e.contains("force_n"), "{e}");
    let e = calibration_error("pressure_kpa,force_n\n207,400\n", &f);
    assert!(e.contains("length_cm"), "{e}");
    // A negative pressure, an empty force.
    let e = calibration_error(&format!("{head}2,1.9,1.3,30,-5,400\n"), &f);
    assert!(
        e.contains("row 1") && e.contains("pressure_kpa") && e.contains("-5"),
        "{e}"
    );
    let e = calibration_error(&format!("{head}2,1.9,1.3,30,207,\n"), &f);
    assert!(e.contains("row 1") && e.contains("force_n"), "{e}");
    // No starting muscle.
    let e = calibration_error(
        "length_cm,pressure_kpa,force_n\n30,207,400\n28,207,300\n26,207,100\n",
        &f,
    );
    assert!(
        e.contains("no starting muscle") && e.contains("--muscle"),
        "{e}"
    );
    // A length the prototype cannot reach names the row.
    let e = calibration_error(
        &format!("{head}2,1.9,1.3,30,207,400\n2,1.9,1.3,80,207,300\n2,1.9,1.3,26,207,100\n"),
        &f,
    );
    assert!(
        e.contains("row 2") && e.contains("80.00 cm") && e.contains("reachable"),
        "{e}"
    );
    // An unbuildable prototype.
    let e = calibration_error(
        &format!("{head}2,1.9,9.0,30,207,400\n2,1.9,9.0,28,207,300\n2,1.9,9.0,26,207,100\n"),
        &f,
    );
    assert!(e.contains("row 1") && e.contains("end_diameter_m"), "{e}");
    // A prototype's geometry cannot be shared by several prototypes.
    let two = format!(
        "{head}2,1.9,1.3,30,207,400\n2,1.9,1.3,28,207,300\n3,1.9,1.3,45,207,400\n3,1.9,1.3,43,207,300\n"
    );
    let e = calibration_error(&two, &[Param::Cone]);
    assert!(e.contains("cone") && e.contains("2 prototypes"), "{e}");
    // Bad --fit lists.
    assert!(
        Param::parse_list("friction,cone,cone")
            .unwrap_err()
            .to_string()
            .contains("twice")
    );
    assert!(
        Param::parse_list("mu")
            .unwrap_err()
            .to_string()
            .contains("valid parameters")
    );
}

#[test]
fn bad_predict_and_identify_data_is_a_clear_error() {
    // predict: a length out of range names the row and the model.
    let e = predict_csv(
        Some(&n2()),
        ModelId::ForceBased,
        "p.csv",
        "length_cm,pressure_kpa\n30,207\n90,207\n",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("p.csv") && e.contains("row 2") && e.contains("force-based"),
        "{e}"
    );
    let e = predict_csv(
        None,
        ModelId::ForceBased,
        "p.csv",
        "length_cm,pressure_kpa\n30,207\n",
    )
    .unwrap_err();
    assert!(matches!(e, CalibrateError::NoStart { .. }), "{e}");

    let ts = |rows: &[(f64, f64, f64)]| {
        let mut s = String::from("t_s,pressure_kpa,contraction_cm,phase\n");
        for (t, p, c) in rows {
            writeln!(s, "{t},{p},{c},0").unwrap();
        }
        s
    };
    let rows: Vec<(f64, f64, f64)> = (0..100)
        .map(|k| (k as f64 * 0.01, (k % 7) as f64, (k % 5) as f64))
        .collect();
    // Missing column.
    let e = parse_series("ts.csv", &ts(&rows), "pressure_kpa", "length_cm", None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("ts.csv") && e.contains("length_cm"), "{e}");
    // A non-number.
    let mut bad = ts(&rows);
    bad = bad.replacen("0.05,5,0", "0.05,x,0", 1);
    let e = parse_series("ts.csv", &bad, "pressure_kpa", "contraction_cm", None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("row 6") && e.contains("pressure_kpa") && e.contains("\"x\""),
        "{e}"
    );
    // Non-uniform sampling.
    let mut skew = rows.clone();
    skew[50].0 += 0.004;
    let e = parse_series("ts.csv", &ts(&skew), "pressure_kpa", "contraction_cm", None).unwrap_err();
    assert!(
        matches!(e, IdentifyError::NonUniform { row: 51, .. }),
        "{e}"
    );
    // ... unless the sample time is given.
    assert!(
        parse_series(
            "ts.csv",
            &ts(&skew),
            "pressure_kpa",
            "contraction_cm",
            Some(0.01)
        )
        .is_ok()
    );
    // A constant pressure.
    let flat: Vec<(f64, f64, f64)> = rows.iter().map(|&(t, _, c)| (t, 207.0, c)).collect();
    let s = parse_series("ts.csv", &ts(&flat), "pressure_kpa", "contraction_cm", None).unwrap();
    let e = identify(&s, 2, None).unwrap_err().to_string();
    assert!(
        e.contains("ts.csv")
            && e.contains("input")
            && e.contains("pressure_kpa")
            && e.contains("constant"),
        "{e}"
    );
    // Too short.
    let s = parse_series(
        "ts.csv",
        &ts(&rows[..8]),
        "pressure_kpa",
        "contraction_cm",
        None,
    )
    .unwrap();
    let e = identify(&s, 2, None).unwrap_err().to_string();
    assert!(e.contains("8 samples") && e.contains("order-2"), "{e}");
    // Bad arguments.
    let s = parse_series("ts.csv", &ts(&rows), "pressure_kpa", "contraction_cm", None).unwrap();
    assert!(identify(&s, 0, None).is_err());
    assert!(identify(&s, 2, Some(1.0)).is_err());
    // An input of period 4 (u(k−3) = −u(k−1)) cannot identify an order-3 model.
    let sine: Vec<(f64, f64, f64)> = (0..100)
        .map(|k| {
            (
                k as f64 * 0.01,
                [0.0, 1.0, 0.0, -1.0][k % 4],
                (k % 7) as f64,
            )
        })
        .collect();
    let s = parse_series("ts.csv", &ts(&sine), "pressure_kpa", "contraction_cm", None).unwrap();
    let e = identify(&s, 3, None).unwrap_err();
    assert!(matches!(e, IdentifyError::NotRich { .. }), "{e}");
    assert!(e.to_string().contains("not rich enough"), "{e}");
}

#[test]
fn parameters_the_data_cannot_tell_apart_are_warned_about() {
    let data = CalibrationData::parse("isometric_force.csv", ISOMETRIC).unwrap();
    // Six rows at one pressure cannot separate four constants: the bladder's stiffness and its
    // thickness trade off (σ t_b) along a valley.
    let n2 = data.filter(|k| k == "n2_D1.9_E2.5_B2");
    let req = CalibrationRequest {
        start: None,
        fit: Param::parse_list("friction,wall,bladder_thickness,bladder_stiffness").unwrap(),
    };
    let cal = calibrate(&n2, &req).unwrap();
    println!("{}", cal.report());
    no_nan(&cal.report());
    let has = |s: &str| cal.warnings.iter().any(|w| w.contains(s));
    assert!(
        has("bladder_thickness and bladder_stiffness are correlated"),
        "{:?}",
        cal.warnings
    );
    assert!(
        has("standard error") && has("larger than its value"),
        "{:?}",
        cal.warnings
    );
    // The D0.9 braid never stretches its 2 cm bladder at these lengths: its stiffness moves no
    // prediction, and gets no standard error.
    let n8 = data.filter(|k| k == "n8_D0.9_E1.3_B2");
    let req = CalibrationRequest {
        start: None,
        fit: vec![Param::Friction, Param::BladderStiffness],
    };
    let cal = calibrate(&n8, &req).unwrap();
    assert_eq!(cal.values[1].std_error, None);
    assert!(
        cal.warnings
            .iter()
            .any(|w| w.contains("bladder_stiffness is not identifiable")),
        "{:?}",
        cal.warnings
    );
    assert_eq!(cal.correlation[0][1], 0.0);
    no_nan(&cal.report());
}

/// Inputs for the CLI tests in `tests/data/calibration/`: rewritten when `BPM_WRITE_FIXTURES` is
/// set, and checked here either way.
///
/// - `commercial_two_lengths.csv`: the commercial muscle at 15.9 and 18.6 cm (fit
///   `fibre_length,turns,friction`);
/// - `commercial_force_map.csv`: all six lengths (for `bpm predict`);
/// - `arx_8_16.csv`: `t_s,pressure_kpa,contraction_cm` generated by (8-16) at 0.2 s from a
///   PRBS, noise-free (order 2 gives back 8-16 and, in continuous time, 8-17).
#[test]
fn calibration_fixtures() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/calibration");
    if std::env::var_os("BPM_WRITE_FIXTURES").is_some() {
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(
            dir.join("commercial_two_lengths.csv"),
            commercial_csv(&[1, 4]),
        )
        .unwrap();
        let all = commercial_csv(&[0, 1, 2, 3, 4, 5]);
        let map: String = all
            .lines()
            .map(|l| l.splitn(3, ',').nth(2).unwrap().to_string() + "\n")
            .collect();
        std::fs::write(dir.join("commercial_force_map.csv"), map).unwrap();
        let mut rng = Rng(0xF1C5_0000_0000_0816);
        let u = prbs(400, &mut rng);
        let y = arx_series(&u, 0.0, &mut rng);
        let mut ts = String::from("t_s,pressure_kpa,contraction_cm\n");
        for (k, (u, y)) in u.iter().zip(&y).enumerate() {
            writeln!(ts, "{:.1},{u},{y}", k as f64 * 0.2).unwrap();
        }
        std::fs::write(dir.join("arx_8_16.csv"), ts).unwrap();
    }
    let read = |name: &str| std::fs::read_to_string(dir.join(name)).unwrap();
    let data = CalibrationData::parse(
        "commercial_two_lengths.csv",
        &read("commercial_two_lengths.csv"),
    )
    .unwrap();
    let cal = calibrate(
        &data,
        &CalibrationRequest {
            start: None,
            fit: Param::parse_list("fibre_length,turns,friction").unwrap(),
        },
    )
    .unwrap();
    assert!(cal.nrms_pct.unwrap() < 2.0, "{}", cal.report());
    let out = predict_csv(
        Some(&cal.muscle),
        ModelId::ForceBased,
        "commercial_force_map.csv",
        &read("commercial_force_map.csv"),
    )
    .unwrap();
    assert_eq!(out.lines().count(), 49);
    let series = parse_series(
        "arx_8_16.csv",
        &read("arx_8_16.csv"),
        "pressure_kpa",
        "contraction_cm",
        None,
    )
    .unwrap();
    assert!((series.dt_s - 0.2).abs() < 1e-12);
    let id = identify(&series, 2, Some(0.25)).unwrap();
    let (a, b) = thesis_8_16();
    assert!((id.arx.a[0] - a[0]).abs() < 1e-6 && (id.arx.b[1] - b[1]).abs() < 1e-6);
    assert!(id.validation.unwrap().fit_pct.unwrap() > 99.9);
}
