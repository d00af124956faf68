//! `bpm validate` end to end: the acceptance figures on the shipped thesis data, and bad input.

mod common;

use common::{TempDir, bpm};
use predicates::prelude::*;
use serde_json::Value;
use std::io::Write;

fn validate_json(args: &[&str]) -> Value {
    let out = bpm()
        .arg("validate")
        .args(args)
        .args(["--format", "json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn temp_csv(name: &str, text: &str) -> (TempDir, std::path::PathBuf) {
    let dir = TempDir::new(name);
    let path = dir.0.join(format!("{name}.csv"));
    std::fs::File::create(&path)
        .unwrap()
        .write_all(text.as_bytes())
        .unwrap();
    (dir, path)
}

#[test]
fn acceptance_figures_on_the_shipped_data() {
    let v = validate_json(&[]);
    let s = &v["summary"];
    let fb = &s["force-based"];
    let ch = &s["chou-hannaford"];
    let f = |o: &Value, k: &str| {
        o[k].as_f64()
            .unwrap_or_else(|| panic!("{k} missing in {o}"))
    };
    // Force-based model, today's figures (`bpm validate --format json`): isometric MAPE
    // 11.134 %, prototype-normalised MAE 5.633 %, concentric MAE 0.404 cm, better than
    // Chou–Hannaford on 22 of 24 rows (91.667 %). The thresholds are those plus 10 % (relative),
    // so that a change which makes the model worse by more than that fails here (the old
    // thresholds, 15 %, 7 %, 0.8 cm, allowed up to twice today's error); the row count may drop
    // by one row (21/24 = 87.5 %), the smallest step it has.
    let margin = 1.10;
    assert!(f(fb, "isometric_mape_pct") <= 11.134 * margin, "{fb}");
    assert!(f(fb, "isometric_range_pct") <= 5.633 * margin, "{fb}");
    assert!(
        f(fb, "isometric_better_than_chou_hannaford_pct") >= 87.5,
        "{fb}"
    );
    assert!(f(fb, "concentric_mae_cm") <= 0.404 * margin, "{fb}");
    // The reference model is as bad as the issue says (47 %, 18 %, about 2.5 cm).
    assert!((f(ch, "isometric_mape_pct") - 47.0).abs() < 2.0, "{ch}");
    assert!((f(ch, "isometric_range_pct") - 18.0).abs() < 1.5, "{ch}");
    assert!(f(ch, "concentric_mae_cm") > 2.0, "{ch}");
    assert_eq!(v["isometric"].as_array().unwrap().len(), 24);
    assert_eq!(v["concentric"].as_array().unwrap().len(), 48);
    // Rows keep their input columns and carry one prediction per model.
    let row = &v["isometric"][0];
    assert_eq!(row["length_cm"].as_f64(), Some(15.5));
    assert_eq!(row["predicted"].as_object().unwrap().len(), 4);
}

#[test]
fn table_and_csv_formats_run() {
    bpm()
        .arg("validate")
        .assert()
        .success()
        .stdout(predicate::str::contains("Summary").and(predicate::str::contains("force-based")));
    let out = bpm()
        .args(["validate", "--format", "csv", "--model", "force-based"])
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.starts_with("table,row,prototype,measured,model,predicted,error_pct,reason\n"));
    let (rows, per) = text.split_once("\n\n").unwrap();
    assert_eq!(rows.lines().count(), 1 + 24 + 48);
    // Then the per-prototype table: a header and the 10 prototypes of the two tables.
    assert_eq!(per.lines().count(), 1 + 10);
}

#[test]
fn files_without_measurements_only_predict() {
    let (_d, iso) = temp_csv(
        "predict",
        "n,d_o_cm,end_cm,pressure_kpa,length_cm\n2,1.9,1.3,207,30\n",
    );
    let v = validate_json(&[
        "--isometric",
        iso.to_str().unwrap(),
        "--model",
        "force-based",
    ]);
    assert!(
        v["isometric"][0]["predicted"]["force-based"]
            .as_f64()
            .unwrap()
            > 100.0
    );
    assert!(v["summary"]["force-based"]["isometric_mape_pct"].is_null());
    assert_eq!(v["concentric"].as_array().unwrap().len(), 0);
}

#[test]
fn impossible_rows_get_a_reason_and_the_others_still_run() {
    let text = "n,d_o_cm,end_cm,pressure_kpa,length_cm,max_force_n\n\
                2,1.9,1.3,207,30,400\n\
                2,1.9,1.3,207,40,100\n\
                2,1.9,9.0,207,30,100\n";
    let (_d, iso) = temp_csv("impossible", text);
    let v = validate_json(&["--isometric", iso.to_str().unwrap()]);
    let rows = v["isometric"].as_array().unwrap();
    assert!(rows[0]["predicted"]["force-based"].is_number());
    // 40 cm is longer than the 34.9 cm of fibre.
    assert!(rows[1]["predicted"]["force-based"].is_null());
    let why = rows[1]["errors"]["force-based"].as_str().unwrap();
    assert!(why.contains("reachable range"), "{why}");
    // A 9 cm fixture is wider than the braid can open.
    let why = rows[2]["errors"]["chou-hannaford"].as_str().unwrap();
    assert!(
        why.contains("end_diameter_m") && why.contains("D_max"),
        "{why}"
    );
    assert_eq!(v["summary"]["force-based"]["failed_rows"], 2);
}

#[test]
fn missing_column_is_exit_2_and_names_file_and_column() {
    let (_d, iso) = temp_csv("missing", "n,d_o_cm,end_cm,length_cm\n2,1.9,1.3,30\n");
    bpm()
        .args(["validate", "--isometric", iso.to_str().unwrap()])
        .assert()
        .code(2)
        .stderr(
            predicate::str::contains("missing.csv")
                .and(predicate::str::contains("\"pressure_kpa\"")),
        );
}

#[test]
fn non_number_is_exit_2_and_names_row_and_column() {
    let text = "n,d_o_cm,end_cm,supply_kpa,mass_kg,bladder_cm,deflated_length_cm\n\
                2,1.9,1.3,207,4.6,2.0,32.3\n\
                2,1.9,1.3,207,heavy,2.0,32.3\n";
    let (_d, con) = temp_csv("nan", text);
    bpm()
        .args(["validate", "--concentric", con.to_str().unwrap()])
        .assert()
        .code(2)
        .stderr(
            predicate::str::contains("row 2")
                .and(predicate::str::contains("\"mass_kg\""))
                .and(predicate::str::contains("heavy")),
        );
}

#[test]
fn unreadable_file_and_unknown_model_are_exit_2() {
    bpm()
        .args(["validate", "--isometric", "/nonexistent/iso.csv"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("/nonexistent/iso.csv"));
    bpm()
        .args(["validate", "--model", "gaylord"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("valid models"));
}

#[test]
fn jamming_angles_agree_with_the_measured_ones_of_table_4_2() {
    // The preset's band coverage N·w is chosen so that (4-10) gives the *calculated* angles of
    // Table 4-2 (12°, 13.5°), so checking those would be circular. The independent check is
    // the *measured* jamming angles of the same table (14°/76°, 15°/75°). (4-10) assumes flat
    // fibres laid parallel and touching (Ko et al.'s jamming state, 4-6, 4-7); real fibres
    // cannot (thesis 4.3: "unable to lay parallel and touching each other … not flat as
    // assumed"), so a real braid jams earlier on both sides: the stretched angle above the
    // computed one, the contracted angle below it, by what the thesis calls a slight discrepancy
    // (its own computed values differ from the measured by 2° and 1.5°). The model's angles
    // must lie on that side of each measured angle and within 2.5° of it.
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/jamming_angles.csv"
    ))
    .unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (rel, con) = (
        col("measured_relaxation_deg"),
        col("measured_contraction_deg"),
    );
    for line in text.lines().skip(1) {
        let c: Vec<&str> = line.split(',').collect();
        let (n, d_o): (f64, f64) = (
            c[col("n")].parse().unwrap(),
            c[col("d_o_cm")].parse().unwrap(),
        );
        let (rel, con): (f64, f64) = (c[rel].parse().unwrap(), c[con].parse().unwrap());
        let m =
            bpm_design::model::Muscle::doumit_pet(n, d_o / 100.0, 0.5 * d_o / 100.0, d_o / 100.0)
                .unwrap();
        let (js, jc) = bpm_design::model::geometry::jamming_angles(&m.braid).unwrap();
        let (js, jc) = (js.to_degrees(), jc.to_degrees());
        assert!(rel - js > 0.0 && rel - js <= 2.5, "{line}: stretched {js}°");
        assert!(
            jc - con > 0.0 && jc - con <= 2.5,
            "{line}: contracted {jc}°"
        );
    }
}

#[test]
fn stiffness_matches_the_eccentric_test_of_fig_3_23() {
    // n2_D1.9 charged to 96 kPa at 26.5 cm and sealed, then stretched: measured 5 → 26 kN/m, the
    // model departing after about 5 cm (thesis 5.7). Isothermal gas (a slow stretch).
    use bpm_design::model::force::Motion;
    use bpm_design::model::geometry::{frustum_angle_at_length, frustum_shape};
    use bpm_design::model::stiffness::stiffness_full;
    use bpm_design::model::{ATMOSPHERE_PA, GaugePressure, Muscle};
    let m = Muscle::doumit_pet(2.0, 0.019, 0.013, 0.020).unwrap();
    let s0 = frustum_shape(&m, frustum_angle_at_length(&m, 0.265).unwrap()).unwrap();
    let k_at = |dl: f64| {
        let t = frustum_angle_at_length(&m, 0.265 + dl).unwrap();
        let s = frustum_shape(&m, t).unwrap();
        let p = (96e3 + ATMOSPHERE_PA) * s0.gas_volume_m3 / s.gas_volume_m3 - ATMOSPHERE_PA;
        stiffness_full(&m, t, GaugePressure(p), 1.0, Motion::Stretching).unwrap()
    };
    let start = k_at(0.0);
    assert!((4e3..6.5e3).contains(&start), "start {start}");
    // Reaches the measured 26 kN/m within the 5 cm over which the thesis trusts the test.
    let reach = (0..=50)
        .map(|i| i as f64 * 1e-3)
        .find(|&dl| k_at(dl) >= 26e3);
    assert!(reach.is_some_and(|dl| dl > 0.03 && dl <= 0.05), "{reach:?}");
}

#[test]
fn per_prototype_figures_with_the_thesis_figure_beside_them() {
    let v = validate_json(&["--model", "force-based"]);
    let list = v["per_prototype"]["force-based"].as_array().unwrap();
    let get = |key: &str| {
        list.iter()
            .find(|p| p["prototype"] == key)
            .unwrap_or_else(|| panic!("{key} missing in {list:?}"))
    };
    let n2 = get("n2_D1.9_E2.5_B2");
    // The thesis's ramp RMS over the n2 rows (14.2 … 39.3 N per test) is 30.1 N; × √3 = 52.2 N.
    let ramp = n2["thesis_ramp_rms_n"].as_f64().unwrap();
    assert!((ramp - 30.12).abs() < 0.01, "{n2}");
    let end = n2["thesis_end_point_rms_n"].as_f64().unwrap();
    assert!((end - 30.123 * 3f64.sqrt()).abs() < 0.01, "{n2}");
    // The RMS in N and as % of the largest force (693 N) agree with each other.
    let rms = n2["force_rms_n"].as_f64().unwrap();
    let pct = n2["force_rms_pct_of_max"].as_f64().unwrap();
    assert!((rms / 693.0 * 100.0 - pct).abs() < 0.01, "{n2}");
    assert_eq!(n2["better_than_thesis"], (rms < end));
    // Concentric-only prototypes carry a contraction bias and no force figures.
    let small = get("n3_D0.9_E1.3_B2");
    assert!(small["contraction_bias_cm"].as_f64().is_some(), "{small}");
    assert!(small["force_rms_n"].is_null());
    // The table and the CSV carry the same figures.
    let table = bpm()
        .args(["validate", "--model", "force-based"])
        .output()
        .unwrap();
    let text = String::from_utf8(table.stdout).unwrap();
    assert!(text.contains("Per prototype"), "{text}");
    assert!(text.contains(&format!("{:.1}/{:.1}", ramp, end)), "{text}");
    let csv = bpm()
        .args(["validate", "--model", "force-based", "--format", "csv"])
        .output()
        .unwrap();
    let csv = String::from_utf8(csv.stdout).unwrap();
    assert!(
        csv.contains("\nprototype,model,isometric_rows,force_rms_n"),
        "{csv}"
    );
    assert!(
        csv.contains(&format!("n2_D1.9_E2.5_B2,force-based,6,{rms:.3}")),
        "{csv}"
    );
}

#[test]
fn a_calibrated_cone_predicts_the_same_in_validate_as_in_predict() {
    // Issue 10 #7: `validate --muscle` rebuilt the cone from the family and dropped a calibrated
    // end geometry.
    let rows: String = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/isometric_force.csv"
    ))
    .unwrap()
    .lines()
    .enumerate()
    .filter(|(i, l)| *i == 0 || l.starts_with("2,1.9,2.5,"))
    .map(|(_, l)| format!("{l}\n"))
    .collect();
    let (dir, data) = temp_csv("cone", &rows);
    let muscle = dir.0.join("cal.toml");
    bpm()
        .args(["calibrate", "--quiet", "--fit", "cone", "--data"])
        .arg(&data)
        .arg("--out")
        .arg(&muscle)
        .assert()
        .success();
    let text = std::fs::read_to_string(&muscle).unwrap();
    let cone: f64 = text
        .lines()
        .find_map(|l| l.strip_prefix("cone_generator_m = "))
        .unwrap()
        .parse()
        .unwrap();
    let preset = bpm_design::model::Muscle::doumit_pet(2.0, 0.019, 0.025, 0.020).unwrap();
    assert!(
        (cone / preset.cone_generator_m - 1.0).abs() > 0.05,
        "the fit did not move the cone ({cone}), so this test shows nothing"
    );
    let predicted = bpm()
        .args(["predict", "--muscle"])
        .arg(&muscle)
        .arg("--data")
        .arg(&data)
        .output()
        .unwrap();
    let predicted = String::from_utf8(predicted.stdout).unwrap();
    let v = validate_json(&[
        "--muscle",
        muscle.to_str().unwrap(),
        "--isometric",
        data.to_str().unwrap(),
        "--model",
        "force-based",
    ]);
    let header: Vec<&str> = predicted.lines().next().unwrap().split(',').collect();
    let col = header
        .iter()
        .position(|h| *h == "predicted_force_n")
        .unwrap();
    for (line, row) in predicted
        .lines()
        .skip(1)
        .zip(v["isometric"].as_array().unwrap())
    {
        let p: f64 = line.split(',').nth(col).unwrap().parse().unwrap();
        let q = row["predicted"]["force-based"].as_f64().unwrap();
        assert!((p - q).abs() < 0.01, "predict {p} N, validate {q} N");
    }
}

/// Concentric rows of a group of several builds use the turns their deflated lengths give
/// (`model::as_built`); a build alone in its group (n2_D1.9_E1.6) and every isometric row keep the
/// code's n. n1_D1.9_E1.3 under 2.3 kg: 16.5 cm against the group's mean L₀/L_y 0.93047 gives
/// 1.0161 turns (hand-worked in `src/model/as_built.rs`).
#[test]
fn concentric_rows_say_which_turns_they_used() {
    let v = validate_json(&["--model", "force-based"]);
    assert!(
        v["isometric"]
            .as_array()
            .unwrap()
            .iter()
            .all(|r| r.get("as_built_turns").is_none())
    );
    let con = v["concentric"].as_array().unwrap();
    let row = |n: f64, end: f64, mass: f64| {
        con.iter()
            .find(|r| r["n"] == n && r["end_cm"] == end && r["mass_kg"] == mass)
            .unwrap()
    };
    let n1 = row(1.0, 1.3, 2.3)["as_built_turns"].as_f64().unwrap();
    assert!((n1 - 1.0161).abs() < 1e-4, "{n1}");
    assert!(row(2.0, 1.6, 2.3).get("as_built_turns").is_none());
}
