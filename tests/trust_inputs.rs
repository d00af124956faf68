//! Issue 25, "Trust, second round": the inputs a user names are bounded and checked, and the
//! outputs of one run never replace each other or another run's result. Each test runs the
//! binary and failed before the change it names.

mod common;

use common::{TempDir, bpm};
use predicates::prelude::*;
use std::path::{Path, PathBuf};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Point 2: a JSON plant had no degree limit (degree 100 000 grew to 23 GB), where the text form
/// stops at 20.
#[test]
fn a_json_plant_above_degree_20_is_refused() {
    let dir = TempDir::new("trust-plant-degree");
    let den = vec!["1.0"; 100_000].join(",");
    let plant = write(
        &dir.0,
        "plant.json",
        &format!(r#"{{"transfer_function": {{"numerator": [1.0], "denominator": [{den}]}}}}"#),
    );
    bpm()
        .args(["control", "design", "--natural-frequency", "1 rad/s"])
        .arg("--plant")
        .arg(&plant)
        .timeout(std::time::Duration::from_secs(20))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("plant.json"))
        .stderr(predicate::str::contains("transfer_function.denominator"))
        .stderr(predicate::str::contains("degree 99999"))
        .stderr(predicate::str::contains("limit of degree 20"));
}

/// Point 2: every input file was read whole with no cap; `/dev/zero` as a muscle, a spec, a
/// spec's `design.muscle` or a gains file took all memory. Each is refused, naming the file and
/// the limit, and nothing is written.
#[cfg(unix)]
#[test]
fn an_endless_input_file_is_refused_with_the_limit() {
    let dir = TempDir::new("trust-dev-zero");
    let out = dir.0.join("out");
    let spec = std::fs::read_to_string(Path::new(ROOT).join("specs/arm-prosthesis.toml"))
        .unwrap()
        .replace("muscle = \"doumit-pet\"", "muscle = \"/dev/zero\"");
    assert!(spec.contains("/dev/zero"));
    let spec = write(&dir.0, "zero-muscle.toml", &spec);
    let zero = "/dev/zero";
    let runs: Vec<(Vec<&str>, &str)> = vec![
        (
            vec![
                "simulate",
                "--muscle",
                zero,
                "--supply",
                "207kPa",
                "--inlet-area",
                "0.00258cm2",
            ],
            "1 MiB for a muscle file",
        ),
        (vec!["design", zero], "1 MiB for a TOML spec"),
        (
            vec!["design", spec.to_str().unwrap()],
            "1 MiB for a muscle file",
        ),
        (
            vec![
                "control",
                "simulate",
                "--prototype",
                "n2_D1.9_E1.3_B2.0",
                "--supply",
                "207kPa",
                "--mass",
                "4.6kg",
                "--inlet-area",
                "0.00258cm2",
                "--setpoints",
                "0s:2cm",
                "--duration",
                "1s",
                "--gains",
                zero,
            ],
            "1 MiB for a JSON input",
        ),
        (vec!["calibrate", "--data", zero], "64 MiB for a CSV file"),
    ];
    for (args, limit) in runs {
        bpm()
            .args(&args)
            .arg("--out")
            .arg(&out)
            .timeout(std::time::Duration::from_secs(20))
            .assert()
            .code(2)
            .stderr(predicate::str::contains("/dev/zero"))
            .stderr(predicate::str::contains(limit));
        assert!(!out.exists(), "{args:?} wrote a result");
    }
}

/// Point 2: a regular file over the limit is refused from its size, before it is read, and the
/// message gives the size.
#[test]
fn an_oversized_csv_is_refused_with_its_size() {
    let dir = TempDir::new("trust-big-csv");
    let data = dir.0.join("huge.csv");
    let f = std::fs::File::create(&data).unwrap();
    f.set_len((64 << 20) + (8 << 20)).unwrap();
    bpm()
        .args(["calibrate", "--data"])
        .arg(&data)
        .arg("--out")
        .arg(dir.0.join("fit.toml"))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("huge.csv"))
        .stderr(predicate::str::contains("it holds 72 MiB"))
        .stderr(predicate::str::contains("limit of 64 MiB"));
    assert!(!dir.0.join("fit.toml").exists());
}
