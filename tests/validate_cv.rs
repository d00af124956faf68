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
