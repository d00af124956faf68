//! The README's figures come from commands a reader can run (issue 9 #15): this test runs those
//! commands and checks that the figures printed in README.md are what they give today, so a
//! change of the physics that moves a figure fails here until the README says the new one.

mod common;

use common::{TempDir, bpm};
use serde_json::Value;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn readme() -> String {
    std::fs::read_to_string(format!("{ROOT}/README.md")).unwrap()
}

/// A figure as the README writes a signed one: `+0.24`, `−0.03` (a true minus sign), from the
/// hyphen-minus of a formatted number.
fn minus(s: &str) -> String {
    s.replace('-', "−")
}

/// `x` with its sign and two decimals, as the README prints it.
fn signed(x: f64) -> String {
    minus(&format!("{x:+.2}"))
}

fn validate() -> Value {
    let out = bpm()
        .args(["validate", "--format", "json"])
        .output()
        .unwrap();
    assert!(out.status.success());
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn validate_summary_table_matches_bpm_validate() {
    let v = validate();
    let text = readme();
    for (id, label) in [
        ("chou-hannaford", "`chou-hannaford` (2-14)"),
        ("tsagarakis-caldwell", "`tsagarakis-caldwell` (2-20/21)"),
        ("tondu-lopez", "`tondu-lopez` (2-25, k from the 48° limit)"),
        ("force-based", "`force-based` (5-2…5-27)"),
    ] {
        let s = &v["summary"][id];
        let f = |k: &str| s[k].as_f64().unwrap();
        let better = s["isometric_better_than_chou_hannaford_pct"]
            .as_f64()
            .map_or("–".to_string(), |b| {
                if id == "tsagarakis-caldwell" {
                    format!("{b:.0} % of rows")
                } else {
                    format!("{b:.0} %")
                }
            });
        let row = format!(
            "| {label} | {:.1} % | {:.1} % | {better} | {:.2} cm |",
            f("isometric_mape_pct"),
            f("isometric_range_pct"),
            f("concentric_mae_cm")
        );
        assert!(text.contains(&row), "README lacks the row\n{row}");
    }
}

#[test]
fn per_prototype_table_matches_bpm_validate() {
    let v = validate();
    let text = readme();
    for p in v["per_prototype"]["force-based"].as_array().unwrap() {
        let key = p["prototype"].as_str().unwrap();
        let short = key.trim_end_matches("_B2");
        // The contraction bias as the README prints it: "+0.24 cm", "−0.03 cm" or "–".
        let bias = p["contraction_bias_cm"]
            .as_f64()
            .map_or("–".to_string(), |b| format!("{} cm", signed(b)));
        let row = match p["force_rms_n"].as_f64() {
            Some(rms) => format!(
                "| {short} | {rms:.1} N | {:.1} % | {:.1} → {:.1} N | {bias} |",
                p["force_rms_pct_of_max"].as_f64().unwrap(),
                p["thesis_ramp_rms_n"].as_f64().unwrap(),
                p["thesis_end_point_rms_n"].as_f64().unwrap()
            ),
            None => format!("| {short} (contraction only) | – | – | – | {bias} |"),
        };
        assert!(text.contains(&row), "README lacks\n{row}");
    }
}

#[test]
fn design_line_and_thesis_examples_match_bpm_design() {
    let dir = TempDir::new("readme-design");
    let out = bpm()
        .current_dir(&dir.0)
        .args(["design", "--quiet"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let line = String::from_utf8(out.stdout).unwrap();
    assert!(
        readme().contains(line.trim_end()),
        "README lacks the line bpm design prints:\n{line}"
    );
}

#[test]
fn fig_3_8_velocities_match_bpm_simulate() {
    let dir = TempDir::new("readme-sim");
    let text = readme();
    for (supply, basis, cell) in [
        ("207kPa", "gauge", 1),
        ("207kPa", "absolute", 2),
        ("138kPa", "gauge", 1),
        ("138kPa", "absolute", 2),
    ] {
        let out = dir.0.join(format!("{supply}-{basis}"));
        bpm()
            .args([
                "simulate",
                "--quiet",
                "--prototype",
                "n2_D1.9_E1.3_B2.0",
                "--supply",
                supply,
                "--mass",
                "4.6kg",
                "--inlet-area",
                "0.00258cm2",
                "--area-basis",
                basis,
                "--deflated-length",
                "32.3cm",
                "--out",
            ])
            .arg(&out)
            .assert()
            .success();
        let s: Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        let v = s["peak_velocity_cm_per_s"].as_f64().unwrap();
        let kpa = supply.trim_end_matches("kPa");
        let row = text
            .lines()
            .find(|l| l.starts_with(&format!("| {kpa} kPa | ")))
            .unwrap_or_else(|| panic!("no Fig. 3-8 row for {kpa} kPa"));
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        assert_eq!(cells[2 + cell], format!("{v:.2} cm/s"), "{row}");
    }
}

/// "73.6 N, 8.6 % (27.9 N)" from one fit of a `.fit.json`.
fn fit_cell(fit: &Value) -> String {
    let e = &fit["error"];
    let f = |k: &str| e[k].as_f64().unwrap();
    format!(
        "{:.1} N, {:.1} % ({:.1} N)",
        f("max_abs_n"),
        f("max_pct_of_max_force"),
        f("rms_n")
    )
}

#[test]
fn export_fit_errors_match_bpm_export() {
    let dir = TempDir::new("readme-export");
    let text = readme();
    for code in [
        "n2_D1.9_E1.3_B2.0",
        "n2_D1.9_E2.5_B2.0",
        "n1_D1.9_E2.5_B2.0",
    ] {
        let mut cells = Vec::new();
        // One stem per format: each export's m-FORMAT.fit.json is its own (bpm export refuses to
        // replace another format's fit file beside the same stem).
        for (to, file, fit_file) in [
            ("opensim", "m-opensim.osim", "m-opensim.fit.json"),
            ("mujoco", "m-mujoco.xml", "m-mujoco.fit.json"),
        ] {
            bpm()
                .args([
                    "export",
                    "--quiet",
                    "--prototype",
                    code,
                    "--to",
                    to,
                    "--out",
                ])
                .arg(dir.0.join(file))
                .assert()
                .success();
            let fit: Value =
                serde_json::from_str(&std::fs::read_to_string(dir.0.join(fit_file)).unwrap())
                    .unwrap();
            for f in fit["fits"].as_array().unwrap() {
                cells.push(fit_cell(f));
            }
        }
        let row = format!("| {} | {} | {} |", cells[0], cells[1], cells[2]);
        assert!(
            text.lines()
                .any(|l| l.starts_with(&format!("| {code} (")) && l.ends_with(&row)),
            "README lacks the row of {code} ending\n{row}"
        );
    }
}

#[test]
fn floor_table_matches_bpm_validate_floor() {
    let v = common::bpm_json(&[
        "validate",
        "--floor",
        "--model",
        "force-based",
        "--format",
        "json",
    ]);
    let text = readme();
    let fl = &v["floor"];
    let find = |list: &Value, key: &str| -> Value {
        list.as_array()
            .unwrap()
            .iter()
            .find(|p| p["prototype"] == key)
            .unwrap()
            .clone()
    };
    let iso = &fl["isometric"]["per_prototype"];
    let per = &v["per_prototype"]["force-based"];
    for key in ["n1_D1.9_E2.5_B2", "n2_D1.9_E2.5_B2", "n3_D1.9_E2.5_B2"] {
        let (p, m) = (find(iso, key), find(per, key));
        let f = |v: &Value, k: &str| v[k].as_f64().unwrap();
        let lead = if key.starts_with("n1") {
            " of its largest force"
        } else {
            ""
        };
        let row = format!(
            "| {} (isometric) | {} of 6 | {:.1} N, {:.1} %{lead} | {:.1} N, {:.1} % |",
            key.trim_end_matches("_B2"),
            p["replicate_rows"],
            f(&p, "rms_n"),
            f(&p, "rms_pct_of_max"),
            f(&m, "force_rms_n"),
            f(&m, "force_rms_pct_of_max")
        );
        assert!(text.contains(&row), "README lacks\n{row}");
    }
    let con = &fl["concentric"]["per_prototype"];
    for key in ["n1_D1.9_E1.3_B2", "n3_D1.9_E1.3_B2"] {
        let (p, m) = (find(con, key), find(per, key));
        let row = format!(
            "| {} (contraction) | 6 of 6 | bias {} cm | {} cm |",
            key.trim_end_matches("_B2"),
            signed(p["bias_cm"].as_f64().unwrap()),
            signed(m["contraction_bias_cm"].as_f64().unwrap())
        );
        assert!(text.contains(&row), "README lacks\n{row}");
    }
    let iso = &fl["isometric"];
    let con = &fl["concentric"];
    for phrase in [
        format!(
            "MAPE of at least {:.1} %",
            iso["mape_floor_pct"].as_f64().unwrap()
        ),
        format!(
            "within {:.1} % of its largest force",
            iso["minimax_rms_pct_of_max"].as_f64().unwrap()
        ),
        format!(
            "within ±{:.2} cm at best",
            con["minimax_abs_bias_cm"].as_f64().unwrap()
        ),
    ] {
        assert!(text.contains(&phrase), "README lacks \"{phrase}\"");
    }
}

/// The leave-one-prototype-out summary line and the D0.9 biases of the cross-validation table.
#[test]
fn cross_validation_figures_match_bpm_validate() {
    let out = bpm()
        .args(["validate", "--cv", "prototype", "--format", "json"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let cv = &v["cross_validation"];
    let f = |s: &Value, k: &str| s[k].as_f64().unwrap();
    let line = format!(
        "Held out, all rows: isometric MAPE {:.1} % (default {:.1} %), contraction MAE {:.2} cm ({:.2} cm).",
        f(&cv["held_out"], "isometric_mape_pct"),
        f(&cv["default"], "isometric_mape_pct"),
        f(&cv["held_out"], "concentric_mae_cm"),
        f(&cv["default"], "concentric_mae_cm"),
    );
    let text = readme();
    assert!(text.contains(&line), "README lacks\n{line}");
    for fold in cv["folds"].as_array().unwrap() {
        let key = fold["prototype"].as_str().unwrap();
        if !key.contains("D0.9_E1.3") || fold["held_out"]["isometric_rows"].as_u64() != Some(0) {
            continue;
        }
        let short = key.split('_').take(2).collect::<Vec<_>>().join("_");
        let cell = format!(
            "{short} {} ({})",
            signed(f(&fold["held_out"], "contraction_bias_cm")),
            signed(f(&fold["default"], "contraction_bias_cm"))
        );
        assert!(text.contains(&cell), "README lacks\n{cell}");
    }
}

/// The end-offset table of the floor section: its ranges are the ones `bpm validate --floor`
/// prints.
#[test]
fn end_offset_ranges_match_bpm_validate_floor() {
    let out = common::bpm_stdout(&["validate", "--floor", "--model", "force-based"]);
    let text = readme();
    for (muscle, prototypes, test, what) in [
        (
            "D1.9_E2.5_B2",
            "n1, n2, n3",
            "isometric",
            "isometric, 8 force levels",
        ),
        (
            "D1.9_E2.5_B2",
            "n1, n2",
            "concentric",
            "concentric, 6 loads",
        ),
        (
            "D1.9_E1.3_B2",
            "n1, n2, n3",
            "concentric",
            "concentric, 6 loads",
        ),
    ] {
        // e.g. "isometric D1.9_E2.5_B2: b -1.12 … -0.24 cm (force-based -0.05 … +0.00 cm)"
        let line = out
            .lines()
            .find(|l| l.starts_with(&format!("{test} {muscle}: b ")))
            .unwrap_or_else(|| panic!("no range line for {test} {muscle}:\n{out}"));
        let (rows, model) = line
            .split_once(": b ")
            .unwrap()
            .1
            .split_once(" (force-based ")
            .unwrap();
        let row = format!(
            "| {muscle} ({prototypes}) | {what} | {} | {} |",
            minus(rows),
            minus(model.trim_end_matches(')'))
        );
        assert!(text.contains(&row), "README lacks\n{row}");
    }
}

/// The README's μ_s paragraph: the figures of `bpm validate --muscle` with a muscle file whose
/// friction is set to the high end (0.3) and the low end (0.2) of the thesis's PET range, the
/// file written by `bpm calibrate --fit friction` on the isometric table, as the README says.
#[test]
fn friction_range_figures_match_bpm_validate_muscle() {
    let dir = TempDir::new("readme-mu");
    let base = dir.0.join("mu.toml");
    bpm()
        .args([
            "calibrate",
            "--quiet",
            "--data",
            &format!("{ROOT}/tests/data/isometric_force.csv"),
            "--fit",
            "friction",
            "--out",
        ])
        .arg(&base)
        .assert()
        .success();
    let text = std::fs::read_to_string(&base).unwrap();
    let readme = readme();
    for mu in ["0.3", "0.2"] {
        let edited: String = text
            .lines()
            .map(|l| {
                if l.starts_with("friction_static =") || l.starts_with("friction_dynamic =") {
                    format!("{} = {mu}\n", l.split(" =").next().unwrap())
                } else {
                    format!("{l}\n")
                }
            })
            .collect();
        assert_eq!(edited.matches(&format!("= {mu}\n")).count(), 2, "{edited}");
        let path = dir.0.join(format!("mu-{mu}.toml"));
        std::fs::write(&path, edited).unwrap();
        let out = bpm()
            .args([
                "validate",
                "--format",
                "json",
                "--model",
                "force-based",
                "--muscle",
            ])
            .arg(&path)
            .output()
            .unwrap();
        assert!(out.status.success());
        let v: Value = serde_json::from_slice(&out.stdout).unwrap();
        let s = &v["summary"]["force-based"];
        let f = |k: &str| s[k].as_f64().unwrap();
        let figures = if mu == "0.3" {
            format!(
                "MAPE of {:.1} %, {:.1} % of the largest force and a contraction MAE of {:.2} cm",
                f("isometric_mape_pct"),
                f("isometric_range_pct"),
                f("concentric_mae_cm")
            )
        } else {
            format!(
                "at 0.2: {:.1} %, {:.1} %, {:.2} cm",
                f("isometric_mape_pct"),
                f("isometric_range_pct"),
                f("concentric_mae_cm")
            )
        };
        assert!(readme.contains(&figures), "the README lacks {figures}");
    }
}

/// The prediction-band table of the validate section: coverage and median half-widths as
/// `bpm validate --band "90 %" --cv prototype --model force-based` gives them.
#[test]
fn band_table_matches_bpm_validate_band() {
    let out = bpm()
        .args([
            "validate",
            "--band",
            "90 %",
            "--cv",
            "prototype",
            "--model",
            "force-based",
        ])
        .args(["--format", "json"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let b = &v["summary"]["force-based"]["band"];
    let cov = |k: &str| {
        format!(
            "{:.1} % of {} rows",
            b[k]["coverage_pct"].as_f64().unwrap(),
            b[k]["rows"]
        )
    };
    let iso = format!(
        "| isometric force | {} | {} | ±{:.1} N, {:.1} % of the force |",
        cov("isometric"),
        cov("isometric_held_out"),
        b["isometric_held_out"]["median_half_width"]
            .as_f64()
            .unwrap(),
        b["isometric_held_out"]["median_half_width_pct"]
            .as_f64()
            .unwrap()
    );
    let con = format!(
        "| contraction | {} | {} | ±{:.2} cm |",
        cov("concentric"),
        cov("concentric_held_out"),
        b["concentric_held_out"]["median_half_width"]
            .as_f64()
            .unwrap()
    );
    let text = readme();
    for line in [iso, con] {
        assert!(text.contains(&line), "README lacks\n{line}");
    }
}

/// The arm prosthesis at 90 % confidence: the README's command gives the README's line.
#[test]
fn confidence_design_line_matches_bpm_design() {
    let dir = TempDir::new("readme-arm90");
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/specs/arm-prosthesis.toml"
    ))
    .unwrap()
    .replace(
        "stroke = \"10 cm\"",
        "stroke = \"10 cm\"\nconfidence = \"90 %\"",
    );
    std::fs::write(dir.0.join("arm90.toml"), text).unwrap();
    let out = bpm()
        .current_dir(&dir.0)
        .args(["design", "arm90.toml", "--out", "arm90", "--quiet"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let line = String::from_utf8(out.stdout).unwrap();
    let line = line.trim_end();
    assert!(line.contains("(pessimistic "), "{line}");
    assert!(readme().contains(line), "README lacks\n{line}");
}
