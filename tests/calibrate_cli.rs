//! `bpm calibrate`, `bpm predict` and `bpm identify` end to end, and a calibrated muscle used by
//! the other commands.

mod common;

use common::{TempDir, bpm};
use predicates::prelude::*;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn fixture(name: &str) -> String {
    format!("{ROOT}/tests/data/calibration/{name}")
}

#[test]
fn commercial_muscle_calibrates_predicts_and_feeds_the_other_commands() {
    let dir = TempDir::new("commercial");
    let toml = dir.0.join("commercial.toml");
    bpm()
        .args([
            "calibrate",
            "--data",
            &fixture("commercial_two_lengths.csv"),
            "--out",
        ])
        .arg(&toml)
        .assert()
        .success()
        .stdout(
            predicate::str::contains("fibre_length").and(predicate::str::contains("std error")),
        );
    assert!(
        dir.0.join("commercial-residuals.svg").exists()
            && dir.0.join("commercial-residuals.png").exists()
    );
    // Predict the whole force map (six lengths) with the muscle fitted on two of them.
    let out = bpm()
        .args(["predict", "--muscle"])
        .arg(&toml)
        .args(["--data", &fixture("commercial_force_map.csv")])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let mut lines = text.lines();
    // The map's pressures run beyond the thesis tables' 138…207 kPa: the rows outside the
    // validity envelope say so in an `envelope` column, and one warning line on stderr.
    assert_eq!(
        lines.next().unwrap(),
        "length_cm,pressure_kpa,force_n,predicted_force_n,error_pct,envelope"
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("outside the envelope") && err.contains("pressure"),
        "{err}"
    );
    let (mut sq, mut n, mut lo, mut hi) = (0.0, 0.0, f64::INFINITY, f64::NEG_INFINITY);
    for l in lines {
        let c: Vec<f64> = l.split(',').take(4).map(|x| x.parse().unwrap()).collect();
        assert!(c[3].is_finite());
        sq += (c[3] - c[2]).powi(2);
        n += 1.0;
        lo = f64::min(lo, c[2]);
        hi = f64::max(hi, c[2]);
    }
    let nrms = (sq / n).sqrt() / (hi - lo) * 100.0;
    assert!(nrms <= 10.0, "force-map NRMS {nrms} %");
    // The calibrated muscle is a muscle file the other commands take.
    bpm()
        .args(["simulate", "--muscle"])
        .arg(&toml)
        .args([
            "--supply",
            "400kPa",
            "--mass",
            "5kg",
            "--inlet-area",
            "0.005cm2",
            "--duration",
            "3s",
            "--out",
        ])
        .arg(dir.0.join("sim"))
        .assert()
        .success();
    bpm()
        .args(["validate", "--format", "json", "--muscle"])
        .arg(&toml)
        .assert()
        .success()
        .stdout(predicate::str::contains("\"summary\""));
    let spec = dir.0.join("spec.toml");
    std::fs::write(
        &spec,
        "name = \"with a calibrated braid\"\n[requirement]\nforce = \"100 N\"\nstroke = \"2 cm\"\n\
         [sweep]\nd_o = { from = \"0.8 cm\", to = \"1.4 cm\", steps = 7 }\nn = [1, 2]\npressure = \"400 kPa\"\n",
    )
    .unwrap();
    bpm()
        .args(["design", "--quiet", "--muscle"])
        .arg(&toml)
        .arg(&spec)
        .arg("--out")
        .arg(dir.0.join("design"))
        .assert()
        .success();
    let report = std::fs::read_to_string(dir.0.join("design/report.md")).unwrap();
    assert!(
        report.contains("commercial.toml"),
        "the report names the muscle family"
    );
}

#[test]
fn identify_recovers_eq_8_16_and_runs_on_a_simulation() {
    bpm()
        .args([
            "identify",
            "--data",
            &fixture("arx_8_16.csv"),
            "--input",
            "pressure_kpa",
            "--output",
            "contraction_cm",
        ])
        .assert()
        .success()
        .stdout(
            predicate::str::contains("a1               1.8716").and(predicate::str::contains(
                "(0.67001 s + 0.16277) / (s^2 + 0.65339 s + 0.15743)",
            )),
        );
    let dir = TempDir::new("identify");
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
        .args([
            "--schedule",
            "inflate:3s,exhaust:4s,inflate@60%:3s,exhaust:4s,inflate:2s,exhaust:4s",
            "--out",
        ])
        .arg(&dir.0)
        .assert()
        .success();
    bpm()
        .args(["identify", "--data"])
        .arg(dir.0.join("timeseries.csv"))
        .args([
            "--input",
            "pressure_kpa",
            "--output",
            "contraction_cm",
            "--decimate",
            "10",
        ])
        .assert()
        .success()
        .stdout(
            predicate::str::contains("held-out tail").and(predicate::str::contains("NaN").not()),
        );
}

#[test]
fn bad_calibration_data_gets_a_clear_message() {
    let dir = TempDir::new("bad");
    let cases = [
        (
            "length_cm,pressure_kpa,force_n,n,d_o_cm,end_cm\n30,207,400,2,1.9,1.3\n",
            "give at least 2 rows",
        ),
        (
            "length_cm,pressure_kpa,force_n,n,d_o_cm,end_cm\n30,0,0,2,1.9,1.3\n30,100,0,2,1.9,1.3\n31,200,0,2,1.9,1.3\n",
            "every measured force is zero",
        ),
        (
            "length_cm,pressure_kpa,force_n,n,d_o_cm,end_cm\n30,abc,400,2,1.9,1.3\n",
            "\"pressure_kpa\"",
        ),
        ("length_cm,force_n\n30,400\n", "pressure_kpa"),
    ];
    for (text, expect) in cases {
        let data = dir.0.join("data.csv");
        std::fs::write(&data, text).unwrap();
        let out = dir.0.join("m.toml");
        bpm()
            .args(["calibrate", "--data"])
            .arg(&data)
            .arg("--out")
            .arg(&out)
            .assert()
            .code(2)
            .stderr(predicate::str::contains(expect).and(predicate::str::contains("data.csv")));
        assert!(!out.exists(), "{expect}: output written");
    }
    bpm()
        .args([
            "calibrate",
            "--data",
            &fixture("commercial_two_lengths.csv"),
            "--fit",
            "frobnicate",
            "--out",
        ])
        .arg(dir.0.join("x.toml"))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("frobnicate"));
}

/// A row the starting muscle cannot reach is refused with its row and the model's reason, said
/// once: the message already carries its cause, so no `caused by` line repeats it.
#[test]
fn an_unreachable_row_is_named_once() {
    let dir = TempDir::new("unreachable");
    let data = dir.0.join("far.csv");
    std::fs::write(
        &data,
        "n,d_o_cm,end_cm,length_cm,pressure_kpa,force_n\n1,1.9,2.5,15.5,207,688\n1,1.9,2.5,80,207,100\n",
    )
    .unwrap();
    let out = bpm()
        .args(["calibrate", "--data"])
        .arg(&data)
        .arg("--out")
        .arg(dir.0.join("m.toml"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("far.csv: row 2:"), "{err}");
    assert_eq!(
        err.matches("outside the reachable range").count(),
        1,
        "{err}"
    );
    assert!(!err.contains("caused by"), "{err}");
}
