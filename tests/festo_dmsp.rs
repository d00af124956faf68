//! The commercial muscle of issue 10 #6: the Festo DMSP-10-250 force map of Martens & Boblan
//! (2017), calibrated with the `tube` family (fibres embedded in a thick Mooney–Rivlin wall,
//! `model/wall.rs`) by the binary, and the two figures of the issue checked:
//!
//! - calibrated on the whole map, the largest error is at most 4.4 % of the largest force
//!   (542.5 N), Martens & Boblan's own bound;
//! - calibrated on the 25.0 and 21.9 cm lengths, the other three lengths are predicted by
//!   `bpm predict` at an RMS of at most 4 % of the largest force.
//!
//! and that the calibrated muscle predicts the same in `bpm predict` as in the calibration, and
//! feeds `validate --muscle` and `design --muscle`.

mod common;

use common::{TempDir, bpm};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");
/// Largest measured force of the map (650 kPa at 25 cm), N.
const LARGEST_N: f64 = 542.5;

/// The README, whose table quotes the figures these tests measure.
fn readme() -> String {
    std::fs::read_to_string(format!("{ROOT}/README.md")).unwrap()
}

fn data(name: &str) -> String {
    format!("{ROOT}/tests/data/{name}")
}

/// `bpm calibrate --family tube` on `file` into `dir/name.toml`; returns (muscle path, residuals).
fn calibrate(
    dir: &TempDir,
    file: &str,
    name: &str,
    extra: &[&str],
) -> (std::path::PathBuf, String) {
    calibrate_path(dir, &data(file), name, extra)
}

/// [`calibrate`] of the table at `path`.
fn calibrate_path(
    dir: &TempDir,
    path: &str,
    name: &str,
    extra: &[&str],
) -> (std::path::PathBuf, String) {
    let toml = dir.0.join(format!("{name}.toml"));
    let res = dir.0.join(format!("{name}-residuals.csv"));
    let out = bpm()
        .args(["calibrate", "--family", "tube", "--data", path, "--out"])
        .arg(&toml)
        .arg("--residuals")
        .arg(&res)
        .args(extra)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    (toml, std::fs::read_to_string(&res).unwrap())
}

/// Column `name` of a CSV text, parsed.
fn column(text: &str, name: &str) -> Vec<f64> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let i = header.iter().position(|h| *h == name).unwrap();
    lines
        .map(|l| l.split(',').nth(i).unwrap().parse().unwrap())
        .collect()
}

fn predict(muscle: &std::path::Path, file: &str) -> String {
    predict_path(muscle, &data(file))
}

/// [`predict`] of the table at `path`.
fn predict_path(muscle: &std::path::Path, path: &str) -> String {
    let out = bpm()
        .args(["predict", "--muscle"])
        .arg(muscle)
        .args(["--data", path])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn whole_map_calibration_is_within_martens_and_boblan_bound() {
    let dir = TempDir::new("festo-whole");
    let (toml, res) = calibrate(&dir, "festo_dmsp10_250.csv", "whole", &[]);
    let residual = column(&res, "residual_n");
    assert_eq!(residual.len(), 85);
    let max = residual.iter().fold(0.0f64, |m, r| m.max(r.abs()));
    let pct = 100.0 * max / LARGEST_N;
    eprintln!("whole map, tube family: largest error {max:.2} N = {pct:.2} % of {LARGEST_N} N");
    assert!(pct <= 4.4, "largest error {pct:.2} % of the largest force");
    let row = format!("**{max:.1} N = {pct:.2} %**");
    assert!(readme().contains(&row), "the README's table lacks {row}");
    // `bpm predict` with the written muscle gives the calibration's own predictions (to the
    // 3 decimals of both CSVs).
    let pred = column(&predict(&toml, "festo_dmsp10_250.csv"), "predicted_force_n");
    for (p, c) in pred.iter().zip(column(&res, "predicted_n")) {
        assert!((p - c).abs() <= 1.5e-3, "predict {p} against calibrate {c}");
    }
    // The same map with the braid-over-bladder family's default fit, for comparison: the
    // figure the issue starts from (10.8 %), far outside the bound; the test fails if the two
    // families stop differing.
    let (_, braid) = {
        let toml = dir.0.join("braid.toml");
        let res = dir.0.join("braid-residuals.csv");
        bpm()
            .args([
                "calibrate",
                "--data",
                &data("festo_dmsp10_250.csv"),
                "--out",
            ])
            .arg(&toml)
            .arg("--residuals")
            .arg(&res)
            .assert()
            .success();
        (toml, std::fs::read_to_string(&res).unwrap())
    };
    let braid_max = column(&braid, "residual_n")
        .iter()
        .fold(0.0f64, |m, r| m.max(r.abs()));
    eprintln!(
        "whole map, braid family: largest error {:.2} %",
        100.0 * braid_max / LARGEST_N
    );
    assert!(100.0 * braid_max / LARGEST_N > 8.0);
    let row = format!("{braid_max:.1} N = {:.2} %", 100.0 * braid_max / LARGEST_N);
    assert!(readme().contains(&row), "the README's table lacks {row}");
}

#[test]
fn two_length_calibration_predicts_the_other_lengths() {
    let dir = TempDir::new("festo-two");
    let (toml, _) = calibrate(&dir, "festo_dmsp10_250_two_lengths.csv", "two", &[]);
    let text = predict(&toml, "festo_dmsp10_250_other_lengths.csv");
    let (pred, meas) = (column(&text, "predicted_force_n"), column(&text, "force_n"));
    assert_eq!(pred.len(), 51);
    let rms = (pred
        .iter()
        .zip(&meas)
        .map(|(p, m)| (p - m).powi(2))
        .sum::<f64>()
        / pred.len() as f64)
        .sqrt();
    let pct = 100.0 * rms / LARGEST_N;
    eprintln!("23.4, 20.4, 19.8 cm predicted from 25.0 and 21.9 cm: RMS {rms:.2} N = {pct:.2} %");
    assert!(pct <= 4.0, "hold-out RMS {pct:.2} % of the largest force");
    let row = format!("**{rms:.1} N = {pct:.2} %**");
    assert!(readme().contains(&row), "the README's table lacks {row}");
    // The muscle has its thick wall in the TOML, and the other commands take it.
    let text = std::fs::read_to_string(&toml).unwrap();
    assert!(text.contains("[wall]") && text.contains("c01_pa"), "{text}");
    bpm()
        .args(["validate", "--format", "json", "--muscle"])
        .arg(&toml)
        .assert()
        .success();
    let spec = dir.0.join("spec.toml");
    std::fs::write(
        &spec,
        "name = \"with a calibrated tube\"\n[requirement]\nforce = \"100 N\"\nstroke = \"1 cm\"\n\
         [sweep]\nd_o = { from = \"0.8 cm\", to = \"1.6 cm\", steps = 9 }\nn = [2, 3]\npressure = \"500 kPa\"\n",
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
}

/// A pre-stretched commercial muscle (issue 24 #4). Festo mounts its muscles pre-tensioned (up
/// to 5 % of the nominal length, *Fluidic Muscle DMSP/MAS* catalogue), and a force map then has
/// rows beyond the nominal length and a zero-pressure row, the passive force of the stretched
/// rubber. The measured DMSP-10-250 map has neither, so the test builds them: the shipped map
/// plus rows at 1.05 × the nominal length (26.25 cm) at its 17 pressures and 0 kPa rows at all
/// six lengths, their forces those of the thick-wall model (`model/wall.rs`) that the shipped map
/// calibrates to, evaluated by `bpm predict` (beyond the wall's rest length at 0 kPa: the wall's
/// elastic tension; below it a slack muscle, 0 N). The tube start's fibre net is chosen from
/// the longest row (`commercial_tube_start_reaching`); with the net fixed by the nominal length
/// the start refused 26.25 cm ("outside the reachable range 5.16..25.86 cm"). The calibration
/// must run, find the same muscle again, and keep the whole-map largest error within 2 % of the
/// measured map's largest force.
#[test]
fn a_pre_stretched_map_with_passive_rows_is_calibrated() {
    let dir = TempDir::new("festo-stretched");
    let (fitted, _) = calibrate(&dir, "festo_dmsp10_250.csv", "measured", &[]);
    let measured = std::fs::read_to_string(data("festo_dmsp10_250.csv")).unwrap();
    let pressures: Vec<String> = {
        let mut p: Vec<String> = measured
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(1).unwrap().to_string())
            .collect();
        p.dedup();
        p
    };
    assert_eq!(pressures.len(), 17);
    let stretched = 1.05 * 0.25;
    let mut extra = String::from("length_m,pressure_kpa,nominal_length_m,inner_diameter_mm\n");
    for p in &pressures {
        extra.push_str(&format!("{stretched},{p},0.25,10\n"));
    }
    for l in [0.198, 0.204, 0.219, 0.234, 0.25, stretched] {
        extra.push_str(&format!("{l},0,0.25,10\n"));
    }
    let extra_path = dir.0.join("extra.csv");
    std::fs::write(&extra_path, extra).unwrap();
    let text = predict_path(&fitted, extra_path.to_str().unwrap());
    let forces = column(&text, "predicted_force_n");
    // The passive rows: no force at or below the nominal length (the wall's rest length is
    // 25.19 cm), the stretched wall's tension at 26.25 cm.
    let passive = &forces[17..];
    assert!(passive[..5].iter().all(|f| *f == 0.0), "{passive:?}");
    assert!(
        passive[5] > 100.0,
        "passive force at 26.25 cm: {} N",
        passive[5]
    );
    let row = format!("0 N at 25 cm and below and {:.0} N at 26.25 cm", passive[5]);
    assert!(readme().contains(&row), "the README lacks {row}");
    let mut map = measured.clone();
    for (line, f) in text.lines().skip(1).zip(&forces) {
        let c: Vec<&str> = line.split(',').collect();
        map.push_str(&format!("{},{},{f},{},{}\n", c[0], c[1], c[2], c[3]));
    }
    let map_path = dir.0.join("stretched.csv");
    std::fs::write(&map_path, map).unwrap();
    let (toml, res) = calibrate_path(&dir, map_path.to_str().unwrap(), "stretched", &[]);
    let residual = column(&res, "residual_n");
    assert_eq!(residual.len(), 85 + 23);
    let max = residual.iter().fold(0.0f64, |m, r| m.max(r.abs()));
    let pct = 100.0 * max / LARGEST_N;
    eprintln!("pre-stretched map: largest error {max:.2} N = {pct:.2} % of {LARGEST_N} N");
    assert!(
        pct <= 2.0,
        "largest error {pct:.2} % of the largest measured force"
    );
    // The added rows are the model's own forces: matched almost exactly.
    let added = residual[85..].iter().fold(0.0f64, |m, r| m.max(r.abs()));
    assert!(added <= 0.02, "added rows: largest error {added} N");
    // The same muscle as from the measured map alone: the fibre net and the rest length.
    let value = |toml: &std::path::Path, key: &str| -> f64 {
        let t = std::fs::read_to_string(toml).unwrap();
        let line = t.lines().find(|l| l.starts_with(key)).unwrap();
        line.split('=').nth(1).unwrap().trim().parse().unwrap()
    };
    for key in ["fibre_length_m", "turns", "rest_length_m"] {
        let (a, b) = (value(&fitted, key), value(&toml, key));
        assert!(
            (a - b).abs() <= 1e-3 * a,
            "{key}: {a} from the measured map, {b} stretched"
        );
    }
    let row = format!("{max:.1} N = {pct:.2} % of");
    assert!(readme().contains(&row), "the README lacks {row}");
}

#[test]
fn wall_constants_need_a_wall() {
    let dir = TempDir::new("festo-nowall");
    let out = bpm()
        .args([
            "calibrate",
            "--data",
            &data("festo_dmsp10_250.csv"),
            "--fit",
            "turns,wall_c10",
            "--out",
        ])
        .arg(dir.0.join("x.toml"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("wall_c10") && e.contains("--family tube"), "{e}");
    let out = bpm()
        .args([
            "calibrate",
            "--family",
            "sleeve",
            "--data",
            &data("festo_dmsp10_250.csv"),
            "--out",
        ])
        .arg(dir.0.join("y.toml"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("tube"));
}
