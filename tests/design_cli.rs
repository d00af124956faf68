//! `bpm design` and `bpm merge` end to end: the thesis examples, determinism, sharding, and a
//! dozen broken specs.

use bpm_design::spec;
use bpm_design::sweep::{self, Shard};
mod common;

use common::{TempDir, bpm};
use predicates::prelude::*;
use std::collections::BTreeMap;
use std::path::Path;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn spec_text(name: &str) -> String {
    std::fs::read_to_string(Path::new(ROOT).join("specs").join(name)).unwrap()
}

/// Every output file under `dir` (bytes), with the run-dependent fields of summary.json and
/// report.html removed.
fn outputs(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().display().to_string();
                let mut bytes = std::fs::read(&p).unwrap();
                if rel == "summary.json" {
                    let text = String::from_utf8(bytes).unwrap();
                    bytes = text
                        .lines()
                        .filter(|l| !l.contains("\"elapsed_s\"") && !l.contains("\"threads\""))
                        .collect::<Vec<_>>()
                        .join("\n")
                        .into_bytes();
                }
                if rel == "report.html" {
                    // The page's run block (elapsed time, threads) is its only run-dependent part.
                    bytes =
                        common::without_run_block(&String::from_utf8(bytes).unwrap()).into_bytes();
                }
                out.insert(rel, bytes);
            }
        }
    }
    out
}

#[test]
fn thesis_concentric_example_smallest_d_o_at_n3_200kpa() {
    // Among feasible candidates with n = 3 at 200 kPa, the smallest D_o (thesis: 1.42 cm).
    let text = spec_text("thesis-concentric.toml")
        .replace("n = { from = 1, to = 6 }", "n = 3")
        .replace(
            "pressure = { from = \"80 kPa\", to = \"280 kPa\", steps = 21 }",
            "pressure = \"200 kPa\"",
        )
        .replace("objective = \"air_per_stroke\"", "objective = \"diameter\"");
    let s = spec::parse("thesis-concentric.toml", &text, Path::new(ROOT)).unwrap();
    let st = sweep::run(&s, Shard::ALL, &|_| {});
    assert!(st.feasible > 0);
    let smallest = st
        .top
        .items
        .iter()
        .map(|c| c.d_o_m)
        .fold(f64::INFINITY, f64::min);
    assert!(
        (smallest - 0.0142).abs() / 0.0142 <= 0.15,
        "smallest D_o = {smallest}"
    );
    // And the unconstrained spec's best is that design too (n = 3 at 200 kPa near 1.42 cm).
    let s = spec::parse(
        "thesis-concentric.toml",
        &spec_text("thesis-concentric.toml"),
        Path::new(ROOT),
    )
    .unwrap();
    let best = sweep::run(&s, Shard::ALL, &|_| {}).top.items[0].clone();
    assert_eq!((best.turns, best.pressure_pa), (3.0, 200e3));
    assert!((best.d_o_m - 0.0142).abs() / 0.0142 <= 0.15, "{best:?}");
}

#[test]
fn thesis_isometric_example_and_physics_note() {
    let dir = TempDir::new("iso");
    bpm()
        .args([
            "design",
            &format!("{ROOT}/specs/thesis-isometric.toml"),
            "--out",
        ])
        .arg(&dir.0)
        .assert()
        .success();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.0.join("summary.json")).unwrap())
            .unwrap();
    let best = &summary["best"];
    let d_o = best["d_o_cm"].as_f64().unwrap();
    let l = best["operating_length_cm"].as_f64().unwrap();
    assert!((d_o - 1.68).abs() / 1.68 <= 0.20, "D_o = {d_o}");
    assert!((l - 28.0).abs() / 28.0 <= 0.15, "L = {l}");
    assert!(best["force_n"].as_f64().unwrap() >= 425.0);
    let k = best["stiffness_kn_per_m"].as_f64().unwrap();
    assert!((k - 17.0).abs() <= 1.7, "K = {k}");
    let report = std::fs::read_to_string(dir.0.join("report.md")).unwrap();
    assert!(
        report.contains("Where this physics differs from the thesis") && report.contains(" %)"),
        "{report}"
    );
}

#[test]
fn outputs_are_identical_on_one_and_two_threads_and_sharded() {
    let spec = format!("{ROOT}/specs/thesis-concentric.toml");
    let dir = TempDir::new("det");
    let run = |threads: &str, out: &str, shard: Option<&str>| {
        let mut c = bpm();
        c.env("RAYON_NUM_THREADS", threads)
            .args(["design", &spec, "--quiet", "--out"])
            .arg(dir.0.join(out));
        if let Some(s) = shard {
            c.args(["--shard", s]);
        }
        c.assert().success();
    };
    run("1", "one", None);
    run("2", "two", None);
    let one = outputs(&dir.0.join("one"));
    for f in [
        "candidates.csv",
        "muscles/rank-1.toml",
        "charts/concentric.svg",
        "charts/concentric.png",
    ] {
        assert!(one.contains_key(f), "{f} missing");
    }
    let same = |a: &BTreeMap<String, Vec<u8>>, b: &BTreeMap<String, Vec<u8>>| {
        assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
        for (k, v) in a {
            assert!(v == &b[k], "{k} differs");
        }
    };
    same(&one, &outputs(&dir.0.join("two")));
    for k in 1..=3 {
        run(
            if k == 2 { "1" } else { "2" },
            &format!("s{k}"),
            Some(&format!("{k}/3")),
        );
    }
    bpm()
        .args(["merge"])
        .args((1..=3).map(|k| dir.0.join(format!("s{k}"))))
        .arg("--out")
        .arg(dir.0.join("merged"))
        .assert()
        .success();
    same(&one, &outputs(&dir.0.join("merged")));
    // A missing shard is refused.
    bpm()
        .args(["merge"])
        .arg(dir.0.join("s1"))
        .arg("--out")
        .arg(dir.0.join("bad"))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("exactly once"));
    assert!(!dir.0.join("bad").exists());
}

#[test]
fn candidates_csv_has_the_documented_columns() {
    let dir = TempDir::new("cols");
    bpm()
        .args([
            "design",
            &format!("{ROOT}/specs/thesis-concentric.toml"),
            "--quiet",
            "--out",
        ])
        .arg(&dir.0)
        .assert()
        .success();
    let csv = std::fs::read_to_string(dir.0.join("candidates.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    for col in "rank,d_o_cm,n,pressure_kpa,fixture_ratio,end_diameter_cm,rest_length_cm,contracted_length_cm,operating_length_cm,stroke_cm,force_n,force_min_n,force_max_n,stiffness_kn_per_m,max_diameter_cm,air_per_stroke_l,score".split(',') {
        assert!(header.split(',').any(|h| h == col), "{col} missing");
    }
    assert_eq!(csv.lines().count(), 21);
    let pareto = std::fs::read_to_string(dir.0.join("pareto.csv")).unwrap();
    assert!(pareto.lines().count() > 2);
    // The exported muscle is a valid muscle file.
    let m = bpm_design::muscle_file::load(&dir.0.join("muscles/rank-1.toml")).unwrap();
    assert_eq!(m.braid.turns, 3.0);
}

#[test]
fn impossible_requirement_reports_the_nearest_miss() {
    let dir = TempDir::new("impossible");
    let text =
        spec_text("thesis-concentric.toml").replace("stroke = \"7 cm\"", "stroke = \"30 cm\"");
    let spec = dir.0.join("impossible.toml");
    std::fs::write(&spec, text).unwrap();
    bpm()
        .args(["design", "--quiet"])
        .arg(&spec)
        .arg("--out")
        .arg(dir.0.join("o"))
        .assert()
        .code(3)
        .stdout(predicate::str::contains(
            "no feasible design: no candidate reaches 30 cm",
        ));
    let report = std::fs::read_to_string(dir.0.join("o/report.md")).unwrap();
    assert!(
        report.contains("**No feasible design:** no candidate reaches 30 cm"),
        "{report}"
    );
    assert!(report.contains("the closest reaches"), "{report}");
    let summary = std::fs::read_to_string(dir.0.join("o/summary.json")).unwrap();
    assert!(
        summary.contains("\"feasible\": 0")
            && summary.contains("\"verdict\": \"no feasible design: no candidate")
    );
}

const BASE: &str = r#"name = "broken"
mode = "concentric"
[requirement]
force = "225 N"
stroke = "7 cm"
[sweep]
d_o = { from = "0.5 cm", to = "2.5 cm", steps = 11 }
n = { from = 1, to = 3 }
pressure = "200 kPa"
"#;

#[test]
fn broken_specs_give_located_messages_and_leave_nothing() {
    let cases: &[(&str, String, &str)] = &[
        (
            "bare number",
            BASE.replace("force = \"225 N\"", "force = 225"),
            "4:9: requirement.force: 225 has no unit; write a force as a string with its unit, e.g. force = \"225 N\"",
        ),
        (
            "unknown unit",
            BASE.replace("225 N", "225 Nm"),
            "unknown unit \"Nm\" for a force; did you mean \"N\"?",
        ),
        (
            "unknown key",
            BASE.replace("stroke = ", "stroek = "),
            "5:1: unknown key \"stroek\"; did you mean \"stroke\"?",
        ),
        (
            "negative range",
            BASE.replace("from = \"0.5 cm\"", "from = \"-0.5 cm\""),
            "sweep.d_o: every value must be greater than zero (found -0.5 cm)",
        ),
        (
            "empty sweep",
            BASE.replace("pressure = \"200 kPa\"", "pressure = []"),
            "9:12: sweep.pressure: the list is empty",
        ),
        (
            "from > to",
            BASE.replace("to = \"2.5 cm\"", "to = \"0.2 cm\""),
            "from (0.5 cm) is larger than to (0.2 cm)",
        ),
        (
            "zero steps",
            BASE.replace("steps = 11", "steps = 0"),
            "sweep.d_o.steps: must be a whole number",
        ),
        (
            "wrong mode key",
            BASE.replace(
                "stroke = \"7 cm\"",
                "stroke = \"7 cm\"\nstiffness = \"17 kN/m\"",
            ),
            "stiffness does not apply to concentric mode",
        ),
        (
            "unknown mode",
            BASE.replace("\"concentric\"", "\"concentrc\""),
            "did you mean \"concentric\"?",
        ),
        (
            "missing value",
            BASE.replace("force = \"225 N\"", "force = "),
            "a key needs a value",
        ),
        (
            "missing requirement",
            BASE.replace("force = \"225 N\"\n", ""),
            "[requirement] force is required in concentric mode",
        ),
        (
            "unreadable muscle",
            format!("{BASE}[design]\nmuscle = \"nope.toml\"\n"),
            "design.muscle:",
        ),
        (
            "unknown objective",
            format!("{BASE}[rank]\nobjective = \"air\"\n"),
            "rank.objective: \"air\" is not an objective",
        ),
        (
            "isometric without stiffness",
            BASE.replace("\"concentric\"", "\"isometric\"")
                .replace("stroke = \"7 cm\"\n", ""),
            "[requirement] stiffness is required in isometric mode",
        ),
        (
            "angle in concentric",
            format!("{BASE}operating_angle = \"30 deg\"\n"),
            "operating_angle applies to isometric mode only",
        ),
    ];
    let dir = TempDir::new("broken");
    for (what, text, expect) in cases {
        let path = dir.0.join("spec.toml");
        std::fs::write(&path, text).unwrap();
        let out = dir.0.join("out");
        let res = bpm()
            .args(["design", "--quiet"])
            .arg(&path)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&res.stderr);
        assert_eq!(res.status.code(), Some(2), "{what}: {err}");
        assert!(err.contains(expect), "{what}: expected {expect:?} in {err}");
        assert!(
            err.contains("spec.toml:"),
            "{what}: no file location in {err}"
        );
        assert!(!out.exists(), "{what}: output left behind");
    }
    let res = bpm()
        .args(["design", "/nonexistent/spec.toml"])
        .output()
        .unwrap();
    assert_eq!(res.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&res.stderr).contains("/nonexistent/spec.toml: cannot read"));
    bpm()
        .args(["design", "--shard", "4/3"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--shard"));
}

#[test]
fn batch_runs_the_good_specs_and_exits_2_for_the_broken_one() {
    let dir = TempDir::new("batch");
    let good = dir.0.join("good.toml");
    let bad = dir.0.join("bad.toml");
    std::fs::write(&good, BASE.replace("\"broken\"", "\"Good one\"")).unwrap();
    std::fs::write(&bad, BASE.replace("225 N", "225")).unwrap();
    bpm()
        .args(["design", "--quiet"])
        .arg(&bad)
        .arg(&good)
        .arg("--out")
        .arg(dir.0.join("out"))
        .assert()
        .code(2)
        .stderr(
            predicate::str::contains("bad.toml:4:9")
                .and(predicate::str::contains("1 of 2 specs failed")),
        );
    assert!(dir.0.join("out/good-one/report.md").exists());
    assert_eq!(std::fs::read_dir(dir.0.join("out")).unwrap().count(), 1);
}

#[test]
fn design_without_a_spec_runs_the_builtin_example() {
    let dir = TempDir::new("builtin");
    bpm()
        .current_dir(&dir.0)
        .args(["design", "--quiet"])
        .assert()
        .success();
    let out = dir.0.join("bpm-out/arm-prosthesis-thesis-chapter-1");
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(
        summary.contains("\"feasible\"") && !summary.contains("\"feasible\": 0"),
        "{summary}"
    );
}

#[test]
fn speed_requirement_simulates_the_short_list() {
    let dir = TempDir::new("speed");
    bpm()
        .args([
            "design",
            &format!("{ROOT}/specs/arm-prosthesis.toml"),
            "--quiet",
            "--out",
        ])
        .arg(dir.0.join("ok"))
        .assert()
        .success();
    let csv = std::fs::read_to_string(dir.0.join("ok/candidates.csv")).unwrap();
    let row: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
    let v: f64 = row[19].parse().unwrap();
    assert!(v >= 4.0, "simulated velocity {v}");
    assert!(row[20].parse::<f64>().unwrap() > 0.0);
    let report = std::fs::read_to_string(dir.0.join("ok/report.md")).unwrap();
    assert!(report.contains("## Speed on the valve"), "{report}");
    // The thesis's small valve cannot move a 1000 N muscle at 4 cm/s: nothing passes although
    // every statically feasible candidate is simulated, the run exits 3, and the report says
    // how fast the fastest gets.
    let slow = spec_text("arm-prosthesis.toml")
        .replace("inlet_area = \"0.02 cm2\"", "inlet_area = \"0.00258 cm2\"");
    let spec = dir.0.join("slow.toml");
    std::fs::write(&spec, slow).unwrap();
    bpm()
        .args(["design", "--quiet"])
        .arg(&spec)
        .arg("--out")
        .arg(dir.0.join("slow"))
        .assert()
        .code(3);
    let report = std::fs::read_to_string(dir.0.join("slow/report.md")).unwrap();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.0.join("slow/summary.json")).unwrap())
            .unwrap();
    let all = summary["feasible_static"].as_u64().unwrap();
    assert!(all > 1000, "{summary}");
    assert_eq!(summary["speed_simulated"].as_u64(), Some(all), "{summary}");
    assert!(
        report.contains(&format!(
            "none meets the speed requirement (all {all} statically feasible candidates were simulated)"
        )),
        "{report}"
    );
    assert_eq!(summary["feasible"], 0);
    assert!(summary["best"].is_null());
    assert_eq!(
        std::fs::read_to_string(dir.0.join("slow/candidates.csv"))
            .unwrap()
            .lines()
            .count(),
        1
    );
}

#[test]
fn broken_speed_sections() {
    let dir = TempDir::new("speed-broken");
    let cases = [
        (
            format!("{BASE}[speed]\nmin_velocity = \"4 cm/s\"\n"),
            "[speed] needs inlet_area",
        ),
        (
            format!("{BASE}[speed]\ninlet_area = \"0.02 cm2\"\n"),
            "needs min_velocity or max_stroke_time",
        ),
        (
            format!("{BASE}[speed]\nmin_velocity = 4\ninlet_area = \"0.02 cm2\"\n"),
            "speed.min_velocity: 4 has no unit",
        ),
    ];
    for (text, expect) in cases {
        let path = dir.0.join("s.toml");
        std::fs::write(&path, text).unwrap();
        bpm()
            .args(["design", "--quiet"])
            .arg(&path)
            .arg("--out")
            .arg(dir.0.join("o"))
            .assert()
            .code(2)
            .stderr(predicate::str::contains(expect));
    }
}

/// Rank 1 of a design as (header, first row) of its candidates.csv.
fn rank_1(dir: &Path) -> (Vec<String>, Vec<String>) {
    let csv = std::fs::read_to_string(dir.join("candidates.csv")).unwrap();
    let mut lines = csv
        .lines()
        .map(|l| l.split(',').map(String::from).collect::<Vec<_>>());
    (lines.next().unwrap(), lines.next().unwrap())
}

/// Issue 24: the arm prosthesis designed at 90 % confidence. Its rank 1 meets 1000 N over 10 cm
/// on the band's pessimistic side (force_lo_n, stroke_lo_cm), and the report says so; the same
/// spec without `confidence` is judged on the central prediction (no such columns, and the margin
/// is the central force's).
#[test]
fn a_confidence_design_is_judged_on_the_pessimistic_side() {
    let dir = TempDir::new("confidence");
    let text = spec_text("arm-prosthesis.toml").replace(
        "stroke = \"10 cm\"",
        "stroke = \"10 cm\"\nconfidence = \"90 %\"",
    );
    let spec = dir.0.join("arm90.toml");
    std::fs::write(&spec, text).unwrap();
    for (file, out) in [
        (spec.clone(), "conf"),
        (
            format!("{ROOT}/specs/arm-prosthesis.toml").into(),
            "central",
        ),
    ] {
        bpm()
            .args(["design", "--quiet", "--out"])
            .arg(dir.0.join(out))
            .arg(&file)
            .assert()
            .success();
    }
    let f = |row: &[String], header: &[String], col: &str| -> f64 {
        let i = header
            .iter()
            .position(|h| h == col)
            .unwrap_or_else(|| panic!("{col}"));
        row[i].parse().unwrap()
    };
    let (h, r) = rank_1(&dir.0.join("conf"));
    let (lo, stroke_lo, force) = (
        f(&r, &h, "force_lo_n"),
        f(&r, &h, "stroke_lo_cm"),
        f(&r, &h, "force_n"),
    );
    assert!(
        lo >= 1000.0 * (1.0 - 1e-9) && stroke_lo >= 10.0 - 1e-6,
        "{lo} N, {stroke_lo} cm"
    );
    assert!(
        force > 1.1 * lo,
        "the band is not empty: {force} N vs {lo} N"
    );
    assert!(
        f(&r, &h, "stroke_cm") > 10.2,
        "the judged stroke lies beyond the required one"
    );
    // The margin is the pessimistic force's.
    let margin = f(&r, &h, "force_margin_pct");
    assert!((margin - (lo - 1000.0) / 10.0).abs() < 0.01, "{margin} %");
    let md = std::fs::read_to_string(dir.0.join("conf/report.md")).unwrap();
    assert!(
        md.contains("judged at 90 % confidence") && md.contains("At 90 % confidence"),
        "{md}"
    );
    let html = std::fs::read_to_string(dir.0.join("conf/report.html")).unwrap();
    assert!(html.contains("at 90 % confidence"));
    // Without a confidence: the central prediction judges, and the columns are not there.
    let (h0, r0) = rank_1(&dir.0.join("central"));
    assert!(!h0.iter().any(|c| c == "force_lo_n" || c == "stroke_lo_cm"));
    let m0 = f(&r0, &h0, "force_margin_pct");
    assert!(
        (m0 - (f(&r0, &h0, "force_n") - 1000.0) / 10.0).abs() < 0.01,
        "{m0} %"
    );
}

#[test]
fn a_confidence_outside_0_to_100_percent_or_on_an_isometric_design_is_refused() {
    let dir = TempDir::new("confidence-bad");
    for (name, base, line) in [
        (
            "over.toml",
            "thesis-concentric.toml",
            "confidence = \"100 %\"",
        ),
        (
            "unit.toml",
            "thesis-concentric.toml",
            "confidence = \"90 N\"",
        ),
        ("iso.toml", "thesis-isometric.toml", "confidence = \"90 %\""),
    ] {
        let text = spec_text(base).replace("[requirement]", &format!("[requirement]\n{line}"));
        let path = dir.0.join(name);
        std::fs::write(&path, text).unwrap();
        let out = bpm()
            .args(["design", "--quiet", "--out"])
            .arg(dir.0.join("o"))
            .arg(&path)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{name}");
        let err = String::from_utf8_lossy(&out.stderr);
        // file:line:col of the key's value (the line after [requirement]).
        let line = 1
            + spec_text(base)
                .lines()
                .position(|l| l == "[requirement]")
                .unwrap()
            + 1;
        assert!(
            err.contains(&format!("{name}:{line}:")) && err.contains("requirement.confidence"),
            "{name}: {err}"
        );
        assert!(!dir.0.join("o").exists(), "{name}");
    }
}
