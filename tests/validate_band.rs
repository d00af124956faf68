//! `bpm validate --band`: every row's prediction band and how often it holds, in sample and held
//! out (each prototype's band fitted without its rows).

mod common;
use common::bpm;
use serde_json::Value;

fn json(args: &[&str]) -> Value {
    let args: Vec<&str> = ["validate"]
        .iter()
        .chain(args)
        .chain(&["--format", "json"])
        .copied()
        .collect();
    common::bpm_json(&args)
}

/// Issue 24's target: on each built-in table, the 90 % band fitted without a prototype holds on
/// that prototype's rows between 85 % and 95 % of the time.
#[test]
fn held_out_coverage_of_the_90_percent_band_is_between_85_and_95_percent() {
    let v = json(&[
        "--band",
        "90 %",
        "--cv",
        "prototype",
        "--model",
        "force-based",
    ]);
    let band = &v["summary"]["force-based"]["band"];
    assert_eq!(band["level_pct"], 90.0);
    for table in ["isometric_held_out", "concentric_held_out"] {
        let c = band[table]["coverage_pct"].as_f64().unwrap();
        assert!((85.0..=95.0).contains(&c), "{table}: {c} %");
    }
    assert_eq!(band["isometric_held_out"]["rows"], 24);
    assert_eq!(band["concentric_held_out"]["rows"], 48);
}

/// Each row carries its band round its own prediction, and the in-sample coverage counts the
/// rows whose measurement lies inside it.
#[test]
fn every_row_has_a_band_round_its_prediction() {
    let v = json(&["--band", "90%", "--model", "force-based"]);
    for (table, measured) in [
        ("isometric", "max_force_n"),
        ("concentric", "contraction_cm"),
    ] {
        let rows = v[table].as_array().unwrap();
        let mut inside = 0;
        for r in rows {
            let p = r["predicted"]["force-based"].as_f64().unwrap();
            let b = r["band"]["force-based"].as_array().unwrap();
            let (lo, hi) = (b[0].as_f64().unwrap(), b[1].as_f64().unwrap());
            assert!(lo <= p && p <= hi && lo < hi, "{r}");
            let m = r[measured].as_f64().unwrap();
            inside += usize::from(lo <= m && m <= hi);
        }
        let cov = &v["summary"]["force-based"]["band"][table];
        assert_eq!(cov["inside"].as_u64().unwrap() as usize, inside, "{table}");
        assert_eq!(cov["rows"].as_u64().unwrap() as usize, rows.len());
    }
    // A wider level gives wider bands.
    let w = json(&["--band", "99 %", "--model", "force-based"]);
    let half = |v: &Value| {
        v["summary"]["force-based"]["band"]["isometric"]["median_half_width"]
            .as_f64()
            .unwrap()
    };
    assert!(half(&w) > half(&v));
    // Without --band nothing changes.
    let plain = json(&["--model", "force-based"]);
    assert!(plain["isometric"][0].get("band").is_none());
    assert!(plain["summary"]["force-based"].get("band").is_none());
}

#[test]
fn a_level_outside_0_to_100_percent_is_refused() {
    for bad in ["100 %", "0 %", "1.5", "90 kPa", "ninety"] {
        let out = bpm().args(["validate", "--band", bad]).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{bad}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("--band"), "{bad}: {err}");
    }
}

/// `bpm predict --band` puts the same band round a force as `bpm validate --band` puts round
/// the same row: both are the force-based model's law fitted to the built-in isometric table.
#[test]
fn predict_band_is_the_validated_band() {
    let v = json(&["--band", "90 %", "--model", "force-based"]);
    let out = bpm()
        .args([
            "predict",
            "--data",
            "tests/data/isometric_force.csv",
            "--band",
            "90 %",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (p, lo, hi) = (
        col("predicted_force_n"),
        col("force_lo_n"),
        col("force_hi_n"),
    );
    let rows = v["isometric"].as_array().unwrap();
    let mut n = 0;
    for (line, row) in lines.zip(rows) {
        let cells: Vec<f64> = line
            .split(',')
            .map(|c| c.parse().unwrap_or(f64::NAN))
            .collect();
        let b = row["band"]["force-based"].as_array().unwrap();
        assert!(cells[lo] < cells[p] && cells[p] < cells[hi], "{line}");
        assert!(
            (cells[lo] - b[0].as_f64().unwrap()).abs() < 0.01,
            "{line} vs {b:?}"
        );
        assert!(
            (cells[hi] - b[1].as_f64().unwrap()).abs() < 0.01,
            "{line} vs {b:?}"
        );
        n += 1;
    }
    assert_eq!(n, 24);
    // Without --band the columns are not there.
    let plain = common::bpm_stdout(&["predict", "--data", "tests/data/isometric_force.csv"]);
    assert!(!plain.lines().next().unwrap().contains("force_lo_n"));
}
