//! The validity envelope (issue 25): a prediction outside the ranges of the thesis tables says
//! which variable is out and how far, in an `envelope` column or field and one warning line on
//! stderr; inside, nothing changes.

mod common;
use common::{TempDir, bpm};

const OUTSIDE: &str = "n,d_o_cm,end_cm,pressure_kpa,length_cm,max_force_n\n\
2,1.9,2.5,207,30.0,467\n\
2,1.9,2.5,300,30.0,700\n\
2,5.0,5.0,207,80.0,3000\n";

#[test]
fn predict_names_what_lies_outside_and_warns_once() {
    let dir = TempDir::new("envelope-predict");
    let data = dir.0.join("rows.csv");
    std::fs::write(&data, OUTSIDE).unwrap();
    let out = bpm()
        .args(["predict", "--data"])
        .arg(&data)
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let mut rdr = csv::Reader::from_reader(text.as_bytes());
    let header = rdr.headers().unwrap().clone();
    let col = header
        .iter()
        .position(|h| h == "envelope")
        .expect("an envelope column");
    let rows: Vec<csv::StringRecord> = rdr.records().map(Result::unwrap).collect();
    assert_eq!(&rows[0][col], "");
    assert_eq!(
        &rows[1][col],
        "pressure 300 kPa outside 138…207 kPa (+93 kPa, +45 %)"
    );
    assert!(
        rows[2][col].contains("D_o 5.00 cm outside 0.90…1.90 cm"),
        "{:?}",
        &rows[2]
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        err.lines().filter(|l| l.starts_with("warning:")).count(),
        1,
        "{err}"
    );
    assert!(
        err.contains("2 row(s) outside the envelope") && err.contains("row 2:"),
        "{err}"
    );
}

#[test]
fn inside_the_envelope_nothing_changes() {
    let out = bpm()
        .args(["predict", "--data", "tests/data/isometric_force.csv"])
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(
        !String::from_utf8_lossy(&out.stdout)
            .lines()
            .next()
            .unwrap()
            .contains("envelope")
    );
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = common::bpm_json(&["validate", "--format", "json"]);
    for t in ["isometric", "concentric"] {
        assert!(
            v[t].as_array()
                .unwrap()
                .iter()
                .all(|r| r.get("envelope").is_none()),
            "{t}"
        );
    }
}

#[test]
fn validate_marks_the_rows_outside() {
    let dir = TempDir::new("envelope-validate");
    let data = dir.0.join("rows.csv");
    std::fs::write(&data, OUTSIDE).unwrap();
    let out = bpm()
        .args([
            "validate",
            "--format",
            "json",
            "--model",
            "force-based",
            "--isometric",
        ])
        .arg(&data)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = v["isometric"].as_array().unwrap();
    assert!(rows[0].get("envelope").is_none());
    assert!(
        rows[1]["envelope"]
            .as_str()
            .unwrap()
            .starts_with("pressure 300 kPa")
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("2 row(s) outside the envelope"));
}
