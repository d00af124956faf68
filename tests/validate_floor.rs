//! `bpm validate --floor` (issue 10): the error the shipped rows leave to any model of the
//! state, run as a user runs it.

mod common;

use common::{TempDir, bpm_json, bpm_stdout};

fn floor_json(extra: &[&str]) -> serde_json::Value {
    let mut args = vec![
        "validate",
        "--floor",
        "--model",
        "force-based",
        "--format",
        "json",
    ];
    args.extend_from_slice(extra);
    bpm_json(&args)["floor"].clone()
}

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[test]
fn isometric_replicates_of_the_thesis_tables() {
    let iso = floor_json(&[])["isometric"].clone();
    // n1 at 15.5/15.0/13.0 cm, n2 at 31.0/30.0/26.0 cm and n3 at 45.0/39.0 cm are three states.
    assert_eq!(iso["groups"], 3);
    assert_eq!(iso["rows"], 24);
    let per = iso["per_prototype"].as_array().unwrap();
    let replicates: Vec<u64> = per
        .iter()
        .map(|p| p["replicate_rows"].as_u64().unwrap())
        .collect();
    assert_eq!(replicates, [3, 3, 2, 0]);
    // n1 alone is above 6 % at the least-squares split; at best every prototype is at 5.36 %
    // (a grid search over the three group values gives 5.365 %).
    assert!((f(&per[0]["rms_pct_of_max"]) - 6.7).abs() < 0.05, "{per:?}");
    assert!(
        (f(&iso["minimax_rms_pct_of_max"]) - 5.365).abs() < 0.01,
        "{iso}"
    );
    assert!((f(&iso["mape_floor_pct"]) - 4.7).abs() < 0.05, "{iso}");
}

#[test]
fn concentric_bias_target_is_out_of_reach_of_a_model_of_the_state() {
    let con = floor_json(&[])["concentric"].clone();
    assert_eq!(con["groups"], 18);
    // n1_D1.9_E1.3 against n2/n3_D1.9_E1.3 under the same loads: ±0.62 cm at best.
    assert!(
        (f(&con["minimax_abs_bias_cm"]) - 0.617).abs() < 0.005,
        "{con}"
    );
    let per = con["per_prototype"].as_array().unwrap();
    let n1 = per
        .iter()
        .find(|p| p["prototype"] == "n1_D1.9_E1.3_B2")
        .unwrap();
    assert!((f(&n1["bias_cm"]) - 0.75).abs() < 0.005, "{n1}");
}

#[test]
fn recorded_state_flags_the_two_longest_n1_rows() {
    let checks = floor_json(&[])["recorded_state"].clone();
    let checks = checks.as_array().unwrap();
    assert_eq!(checks.len(), 24);
    for c in checks {
        let (row, ratio) = (c["row"].as_u64().unwrap(), f(&c["ratio"]));
        if row <= 2 {
            assert!(ratio < 0.5, "{c}");
        } else {
            assert!((0.85..=1.6).contains(&ratio), "{c}");
        }
    }
}

#[test]
fn own_rows_without_replicates_have_no_floor_and_the_csv_carries_it() {
    let dir = TempDir::new("floor");
    let path = dir.0.join("iso.csv");
    std::fs::write(
        &path,
        "n,d_o_cm,end_cm,pressure_kpa,length_cm,max_force_n\n2,1.9,2.5,207,31.0,561\n",
    )
    .unwrap();
    let fl = floor_json(&["--isometric", path.to_str().unwrap()]);
    assert!(fl["isometric"].is_null(), "{fl}");
    assert!(fl["recorded_state"].as_array().unwrap().is_empty());
    let text = bpm_stdout(&["validate", "--floor", "--format", "csv"]);
    assert!(
        text.contains("\nfloor_prototype,table,rows,replicate_rows,"),
        "{text}"
    );
    assert!(
        text.contains("\nn1_D1.9_E1.3_B2,concentric,6,6,,,0.746,"),
        "{text}"
    );
}

#[test]
fn end_offsets_ask_for_ends_of_opposite_sign_on_the_same_muscles() {
    let ends = floor_json(&[])["ends"].clone();
    let ends = ends.as_array().unwrap();
    let lines = |test: &str, muscle: &str| -> Vec<serde_json::Value> {
        ends.iter()
            .filter(|l| l["test"] == test && l["muscle"] == muscle)
            .cloned()
            .collect()
    };
    // Tables under 9.1 kg at 207 kPa: final lengths 16.8 − 4.01, 33.2 − 9.19, 49.0 − 13.64
    // cm on n = 1, 2, 3; the least-squares intercept by hand is 1.483 cm.
    let e13 = lines("concentric", "D1.9_E1.3_B2");
    assert_eq!(e13.len(), 6);
    let heavy = e13
        .iter()
        .find(|l| l["pressure_kpa"] == 207.0 && l["mass_kg"] == 9.1)
        .unwrap();
    assert!(
        (f(&heavy["measured_b_cm"]) - 1.483).abs() < 0.001,
        "{heavy}"
    );
    // The rows ask for ends that keep length out of the stroke; the model's cones do the opposite.
    for l in &e13 {
        assert!(f(&l["measured_b_cm"]) > 0.2, "{l}");
        assert!(f(&l["force_based_b_cm"]) < 0.0, "{l}");
    }
    // The same prototypes of D1.9_E2.5_B2: b < 0 held and inflated, b > 0 under a load.
    let iso = lines("isometric", "D1.9_E2.5_B2");
    assert_eq!(iso.len(), 8);
    assert!(iso.iter().all(|l| f(&l["measured_b_cm"]) < -0.2), "{iso:?}");
    let con = lines("concentric", "D1.9_E2.5_B2");
    assert_eq!(con.len(), 6);
    assert!(con.iter().all(|l| f(&l["measured_b_cm"]) > 0.0), "{con:?}");
    let text = bpm_stdout(&["validate", "--floor", "--format", "csv"]);
    assert!(
        text.contains(
            "\nends_test,muscle,pressure_kpa,force_n,mass_kg,turns,measured_b_cm,force_based_b_cm\n"
        ),
        "{text}"
    );
    assert!(
        text.contains("\nconcentric,D1.9_E1.3_B2,207,,9.1,1;2;3,1.483,"),
        "{text}"
    );
}
