//! `bpm validate --cv prototype` (issue 10, honesty rules): leave-one-prototype-out refits of the
//! shared constants, run as a user runs it.

mod common;

use common::{bpm, bpm_json, bpm_stdout};
use predicates::prelude::*;

fn cv_json(extra: &[&str]) -> serde_json::Value {
    let mut args = vec!["validate", "--cv", "prototype", "--format", "json"];
    args.extend_from_slice(extra);
    bpm_json(&args)["cross_validation"].clone()
}

#[test]
fn each_prototype_is_predicted_by_a_fit_that_never_saw_it() {
    let cv = cv_json(&[]);
    let folds = cv["folds"].as_array().unwrap();
    // 4 isometric prototypes (6 rows each) and 6 that only the concentric table has.
    assert_eq!(folds.len(), 10);
    let iso_rows: u64 = folds
        .iter()
        .map(|f| f["held_out"]["isometric_rows"].as_u64().unwrap())
        .sum();
    assert_eq!(iso_rows, 24);
    for f in folds {
        let own = f["held_out"]["isometric_rows"].as_u64().unwrap();
        assert_eq!(f["training_rows"].as_u64().unwrap(), 24 - own, "{f}");
        // The fold's constants differ from the preset's start values: it was really refitted.
        for p in f["values"].as_array().unwrap() {
            assert_ne!(p["value"], p["start"], "{f}");
        }
    }
    // Folds holding out different isometric prototypes train on different rows, so they fit
    // different constants.
    assert_ne!(folds[0]["values"], folds[1]["values"]);
    // The held-out summary covers every row the default covers.
    assert_eq!(
        cv["held_out"]["isometric_rows"],
        cv["default"]["isometric_rows"]
    );
    assert_eq!(
        cv["held_out"]["concentric_rows"],
        cv["default"]["concentric_rows"]
    );
}

#[test]
fn the_fit_list_is_the_users_and_geometry_is_refused() {
    let cv = cv_json(&["--fit", "friction"]);
    assert_eq!(cv["fitted"], serde_json::json!(["friction"]));
    bpm()
        .args(["validate", "--cv", "prototype", "--fit", "turns"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("shared constants only"));
    bpm()
        .args(["validate", "--cv", "row"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("use --cv prototype"));
}

#[test]
fn the_table_and_csv_carry_the_folds() {
    let text = bpm_stdout(&["validate", "--cv", "prototype"]);
    assert!(text.contains("Leave one prototype out"), "{text}");
    assert!(text.contains("held out, all rows: iso MAPE"), "{text}");
    let csv = bpm_stdout(&["validate", "--cv", "prototype", "--format", "csv"]);
    let table = csv.split("\n\n").nth(2).unwrap();
    assert!(table.starts_with("held_out,fitted,"), "{table}");
    assert_eq!(table.lines().count(), 11);
}

/// Counting training rows cannot tell which prototype a fold left out (any six rows out of 24
/// give 18). Changing one prototype's measured forces does: its own fold must fit exactly the
/// same constants (it never saw those rows), while every other isometric fold, which trains on
/// them, must fit different ones, and the held-out prototype's own error must move.
#[test]
fn changing_the_held_out_prototype_leaves_its_own_fold_unchanged() {
    let dir = common::TempDir::new("cv-perturbed");
    let shipped = format!(
        "{}/tests/data/isometric_force.csv",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&shipped).unwrap();
    let base = cv_json(&["--isometric", &shipped]);
    let base_folds = base["folds"].as_array().unwrap().clone();
    let iso_folds: Vec<&serde_json::Value> = base_folds
        .iter()
        .filter(|f| f["held_out"]["isometric_rows"].as_u64().unwrap() > 0)
        .collect();
    assert_eq!(iso_folds.len(), 4);
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (n, d_o, end, force) = (col("n"), col("d_o_cm"), col("end_cm"), col("max_force_n"));
    for held in &iso_folds {
        let key = held["prototype"].as_str().unwrap();
        // The rows of that prototype (the key is n…_D…_E…_B2: the table has no bladder column),
        // their measured forces × 1.3.
        let mut changed = 0;
        let mut out = String::new();
        for (i, line) in text.lines().enumerate() {
            let mut c: Vec<String> = line.split(',').map(str::to_string).collect();
            if i > 0 && key == format!("n{}_D{}_E{}_B2", c[n], c[d_o], c[end]) {
                let f: f64 = c[force].parse().unwrap();
                c[force] = format!("{}", 1.3 * f);
                changed += 1;
            }
            out.push_str(&c.join(","));
            out.push('\n');
        }
        assert_eq!(changed, 6, "{key}");
        let path = dir.0.join(format!("{key}.csv"));
        std::fs::write(&path, out).unwrap();
        let cv = cv_json(&["--isometric", path.to_str().unwrap()]);
        for (f, b) in cv["folds"].as_array().unwrap().iter().zip(&base_folds) {
            assert_eq!(f["prototype"], b["prototype"]);
            if f["prototype"] == held["prototype"] {
                assert_eq!(f["values"], b["values"], "{key}'s own fold saw its rows");
                assert_eq!(f["training_rms_n"], b["training_rms_n"], "{key}");
                assert_ne!(
                    f["held_out"]["force_rms_n"], b["held_out"]["force_rms_n"],
                    "{key}: its changed rows are not the ones it predicts"
                );
            } else if b["held_out"]["isometric_rows"].as_u64().unwrap() > 0 {
                assert_ne!(
                    f["values"], b["values"],
                    "{}'s fold did not train on {key}'s rows",
                    b["prototype"]
                );
            }
        }
    }
}
