//! Issue 9, "answers a designer can trust": each numbered case of `bpm design`, `merge`, `chart`,
//! `calibrate`, `predict` and `simulate` that gave a wrong answer without a word, lost a result
//! or ran without bound. Each test failed before the change it names.

use bpm_design::spec;
use bpm_design::sweep::{self, Shard};
mod common;

use common::{TempDir, bpm};
use predicates::prelude::*;
use std::path::{Path, PathBuf};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn spec_text(name: &str) -> String {
    std::fs::read_to_string(Path::new(ROOT).join("specs").join(name)).unwrap()
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// A robot-elbow requirement: 300 N over 5 cm within 40 cm, ranked by length (full-stroke).
fn elbow(stroke: &str) -> String {
    format!(
        r#"name = "Robot elbow"
mode = "concentric"
[requirement]
force = "300 N"
stroke = "{stroke}"
[design]
criterion = "full-stroke"
[limits]
max_length = "40 cm"
[sweep]
d_o = {{ from = "1 cm", to = "3 cm", steps = 81 }}
n = {{ from = 1, to = 6 }}
pressure = {{ from = "100 kPa", to = "300 kPa", steps = 11 }}
fixture_ratio = {{ from = 0.6, to = 1.4, steps = 9 }}
[rank]
objective = "length"
"#
    )
}

/// `bpm simulate --quiet` of the thesis prototype for `duration` into `out`.
fn simulate(duration: &str, out: &Path) -> assert_cmd::Command {
    let mut c = bpm();
    c.args([
        "simulate",
        "--quiet",
        "--prototype",
        "n2_D1.9_E1.3_B2.0",
        "--supply",
        "207kPa",
        "--inlet-area",
        "0.00258cm2",
        "--duration",
        duration,
        "--out",
    ])
    .arg(out);
    c
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

// 1. Feasibility no longer hinges on float noise.
#[test]
fn case_01_stroke_met_to_round_off_is_feasible() {
    let at = |stroke: &str| {
        let s = spec::parse("elbow.toml", &elbow(stroke), Path::new(ROOT)).unwrap();
        sweep::run(&s, Shard::ALL, &|_| {})
    };
    let (exact, below) = (at("5 cm"), at("4.9999 cm"));
    // Before: 405 feasible at 5 cm against 1227 at 4.9999 cm, and another rank 1.
    assert_eq!(exact.feasible, below.feasible);
    assert_eq!(exact.top.items[0].index, below.top.items[0].index);
    // No nearest miss is "short" by round-off.
    let s = spec::parse(
        "arm.toml",
        &spec_text("arm-prosthesis.toml"),
        Path::new(ROOT),
    )
    .unwrap();
    let st = sweep::run(&s, Shard::ALL, &|_| {});
    for c in &st.misses.items {
        for x in c.misses.values() {
            assert!(x == 0.0 || x > 1e-12, "a miss of {x} is round-off: {c:?}");
        }
    }
}

#[test]
fn case_01_non_finite_judged_quantities_are_never_feasible() {
    let s = spec::parse("elbow.toml", &elbow("5 cm"), Path::new(ROOT)).unwrap();
    let st = sweep::run(&s, Shard::ALL, &|_| {});
    let mut c = st.top.items[0].clone();
    assert!(c.feasible());
    for poison in [f64::NAN, f64::INFINITY] {
        c.force_n = poison;
        sweep::eval::finish(&s, &mut c);
        assert!(!c.feasible(), "force {poison} judged feasible");
        c.force_n = 400.0;
        c.stroke_m = Some(f64::NAN);
        sweep::eval::finish(&s, &mut c);
        assert!(!c.feasible(), "stroke NaN judged feasible");
        c.stroke_m = Some(0.06);
    }
}

// 2. The speed search goes on down the static ranking.
#[test]
fn case_02_speed_search_goes_past_the_short_list() {
    let dir = TempDir::new("trust-speed");
    let text = spec_text("arm-prosthesis.toml")
        .replace("objective = \"air_per_stroke\"", "objective = \"pressure\"")
        .replace("shortlist = 40", "shortlist = 20");
    let spec = write(&dir.0, "press.toml", &text);
    // Before: the 20 lowest-pressure candidates were all too slow and nothing was ranked.
    bpm()
        .arg("design")
        .arg(&spec)
        .arg("--out")
        .arg(dir.0.join("o"))
        .assert()
        .success()
        .stdout(predicate::str::contains("best: n = "))
        .stderr(predicate::str::contains("speed: simulated 20 of"));
    let s = summary(&dir.0.join("o"));
    assert!(s["speed_simulated"].as_u64().unwrap() > 20, "{s}");
    assert!(s["feasible"].as_u64().unwrap() >= 20, "{s}");
    assert!(!s["best"].is_null());
    let csv = std::fs::read_to_string(dir.0.join("o/candidates.csv")).unwrap();
    assert_eq!(csv.lines().count(), 21);
    let report = std::fs::read_to_string(dir.0.join("o/report.md")).unwrap();
    assert!(report.contains("candidates simulated, best first down the static ranking"));
}

// 6. Every spec of a batch keeps its own result.
#[test]
fn case_06_same_names_in_a_batch_get_their_own_folders() {
    let dir = TempDir::new("trust-batch");
    let base = spec_text("thesis-concentric.toml");
    let a = write(&dir.0, "a.toml", &base);
    let b = write(
        &dir.0,
        "b.toml",
        &base.replace("force = \"225 N\"", "force = \"150 N\""),
    );
    let greek = write(
        &dir.0,
        "greek.toml",
        &base.replace(
            "name = \"Thesis concentric example (Fig. 6-1)\"",
            "name = \"Δ μ\"",
        ),
    );
    let marks = write(
        &dir.0,
        "only-marks.toml",
        &base.replace(
            "name = \"Thesis concentric example (Fig. 6-1)\"",
            "name = \"!!!\"",
        ),
    );
    let out = dir.0.join("out");
    bpm()
        .args(["design", "--quiet"])
        .args([&a, &b, &greek, &marks])
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let r1 = std::fs::read_to_string(out.join("thesis-concentric-example-fig-6-1/report.md"));
    let r2 = std::fs::read_to_string(out.join("thesis-concentric-example-fig-6-1-2/report.md"));
    assert!(r1.unwrap().contains("force = \"225 N\""));
    assert!(r2.unwrap().contains("force = \"150 N\""));
    assert!(out.join("δ-μ/summary.json").exists());
    assert!(out.join("only-marks/summary.json").exists());
}

// 7. Shards get their own folders and say they are partial.
#[test]
fn case_07_a_shard_never_lands_on_the_unsharded_result() {
    let dir = TempDir::new("trust-shard");
    let spec = write(&dir.0, "c.toml", &spec_text("thesis-concentric.toml"));
    bpm()
        .current_dir(&dir.0)
        .args(["design", "c.toml", "--quiet"])
        .assert()
        .success();
    let whole = dir.0.join("bpm-out/thesis-concentric-example-fig-6-1");
    let before = std::fs::read(whole.join("candidates.csv")).unwrap();
    bpm()
        .current_dir(&dir.0)
        .args(["design", "c.toml", "--quiet", "--shard", "1/3"])
        .assert()
        .success()
        .stdout(predicate::str::contains("partial result (shard 1/3)"));
    assert_eq!(std::fs::read(whole.join("candidates.csv")).unwrap(), before);
    let shard = dir
        .0
        .join("bpm-out/thesis-concentric-example-fig-6-1-shard-1-of-3");
    let report = std::fs::read_to_string(shard.join("report.md")).unwrap();
    assert!(report.contains("Partial result: shard 1/3"), "{report}");
    assert!(!report.contains("No feasible design"));
    assert_eq!(summary(&shard)["partial"], "shard 1/3");
    drop(spec);
}

// 8. An output that is one of the command's inputs is refused.
#[test]
fn case_08_outputs_never_replace_inputs() {
    let dir = TempDir::new("trust-inputs");
    let data = Path::new(ROOT).join("tests/data/calibration/commercial_force_map.csv");
    let meas = dir.0.join("meas.csv");
    std::fs::copy(&data, &meas).unwrap();
    let original = std::fs::read(&meas).unwrap();
    let two = dir.0.join("two.csv");
    std::fs::copy(
        Path::new(ROOT).join("tests/data/calibration/commercial_two_lengths.csv"),
        &two,
    )
    .unwrap();
    let two_original = std::fs::read(&two).unwrap();
    // calibrate --out onto the data, by another spelling of its path.
    bpm()
        .current_dir(&dir.0)
        .args([
            "calibrate",
            "--data",
            "two.csv",
            "--out",
            "./two.csv",
            "--fit",
            "friction",
        ])
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "is the same file as the input two.csv (--data)",
        ));
    bpm()
        .current_dir(&dir.0)
        .args([
            "calibrate",
            "--data",
            "two.csv",
            "--out",
            "m.toml",
            "--residuals",
            "two.csv",
            "--fit",
            "friction",
        ])
        .assert()
        .code(2);
    assert_eq!(std::fs::read(&two).unwrap(), two_original);
    assert!(
        !dir.0.join("m.toml").exists(),
        "a refused run wrote part of its result"
    );
    // predict --out onto its --data.
    let pts = write(
        &dir.0,
        "pts.csv",
        "n,d_o_cm,end_cm,bladder_cm,length_cm,pressure_kpa\n2,1.9,1.3,2.0,30,200\n",
    );
    let pts_original = std::fs::read(&pts).unwrap();
    bpm()
        .args(["predict", "--data"])
        .arg(&pts)
        .arg("--out")
        .arg(&pts)
        .assert()
        .code(2);
    assert_eq!(std::fs::read(&pts).unwrap(), pts_original);
    assert_eq!(std::fs::read(&meas).unwrap(), original);
}

// 9. A command refuses another command's or another spec's result folder, unless --force.
#[test]
fn case_09_result_folders_of_others_are_refused() {
    let dir = TempDir::new("trust-owner");
    let spec = write(&dir.0, "c.toml", &spec_text("thesis-concentric.toml"));
    let d = dir.0.join("design");
    bpm()
        .args(["design", "--quiet"])
        .arg(&spec)
        .arg("--out")
        .arg(&d)
        .assert()
        .success();
    let summary_before = std::fs::read(d.join("summary.json")).unwrap();
    let sim = |force: bool| {
        let mut c = simulate("2 s", &d);
        if force {
            c.arg("--force");
        }
        c.assert()
    };
    sim(false)
        .code(2)
        .stderr(predicate::str::contains("holds the result of `bpm design`"));
    assert_eq!(
        std::fs::read(d.join("summary.json")).unwrap(),
        summary_before
    );
    // Another spec into the same folder is refused too.
    let other = write(
        &dir.0,
        "other.toml",
        &spec_text("thesis-concentric.toml").replace("225 N", "200 N"),
    );
    bpm()
        .args(["design", "--quiet"])
        .arg(&other)
        .arg("--out")
        .arg(&d)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--force"));
    // The same spec again replaces its own result.
    bpm()
        .args(["design", "--quiet"])
        .arg(&spec)
        .arg("--out")
        .arg(&d)
        .assert()
        .success();
    // merge m1 m2 --out m1 would destroy shard 1.
    let (m1, m2) = (dir.0.join("m1"), dir.0.join("m2"));
    for (k, m) in [(1, &m1), (2, &m2)] {
        bpm()
            .args(["design", "--quiet"])
            .arg(&spec)
            .args(["--shard", &format!("{k}/2"), "--out"])
            .arg(m)
            .assert()
            .success();
    }
    let state = std::fs::read(m1.join("sweep-state.json")).unwrap();
    bpm()
        .args(["merge", "--quiet"])
        .args([&m1, &m2])
        .arg("--out")
        .arg(&m1)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("is the same folder as the input"));
    assert_eq!(std::fs::read(m1.join("sweep-state.json")).unwrap(), state);
    // --force replaces another command's result, whole.
    sim(true).success();
    assert!(d.join("timeseries.csv").exists());
    assert!(!d.join("candidates.csv").exists());
}

// 10. A failed write leaves nothing new; stale files of an earlier run do not survive.
#[test]
fn case_10_results_are_complete_or_absent() {
    let dir = TempDir::new("trust-atomic");
    let text = spec_text("thesis-concentric.toml");
    let spec = write(&dir.0, "c.toml", &text);
    let o = dir.0.join("o");
    bpm()
        .args(["design", "--quiet"])
        .arg(&spec)
        .arg("--out")
        .arg(&o)
        .assert()
        .success();
    assert!(o.join("muscles/rank-15.toml").exists());
    std::fs::write(&spec, text.replace("top = 20", "top = 3")).unwrap();
    bpm()
        .args(["design", "--quiet"])
        .arg(&spec)
        .arg("--out")
        .arg(&o)
        .assert()
        .success();
    assert!(o.join("muscles/rank-3.toml").exists());
    assert!(
        !o.join("muscles/rank-15.toml").exists(),
        "stale result survived"
    );
    // A folder that bpm did not write, holding a file named `charts`: refused, nothing written.
    let foreign = dir.0.join("foreign");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::write(foreign.join("charts"), "mine").unwrap();
    bpm()
        .args(["design", "--quiet"])
        .arg(&spec)
        .arg("--out")
        .arg(&foreign)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("holds no bpm result"));
    let names: Vec<_> = std::fs::read_dir(&foreign).unwrap().collect();
    assert_eq!(names.len(), 1);
    // A write that fails names the path and leaves nothing.
    let file = write(&dir.0, "plain-file", "x");
    bpm()
        .args(["design", "--quiet"])
        .arg(&spec)
        .arg("--out")
        .arg(file.join("sub"))
        .assert()
        .code(1)
        .stderr(predicate::str::contains("plain-file"));
    let left: Vec<String> = std::fs::read_dir(&dir.0)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|n| n.contains("bpm-tmp") || n.contains("bpm-old"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

// 11. Grids beyond 64 bits or beyond the run-time bound are refused up front.
#[test]
fn case_11_unbounded_grids_are_refused_with_an_estimate() {
    let dir = TempDir::new("trust-grid");
    let huge = spec_text("thesis-concentric.toml")
        .replace(
            "d_o = { from = \"0.5 cm\", to = \"2.5 cm\", steps = 201 }",
            "d_o = { from = \"0.5 cm\", to = \"2.5 cm\", steps = 8388608 }",
        )
        .replace(
            "pressure = { from = \"80 kPa\", to = \"280 kPa\", steps = 21 }",
            "pressure = { from = \"80 kPa\", to = \"280 kPa\", steps = 8388608 }",
        )
        .replace(
            "fixture_ratio = { from = 0.6, to = 1.4, steps = 9 }",
            "fixture_ratio = { from = 0.6, to = 1.4, steps = 262144 }",
        );
    assert!(huge.contains("steps = 262144"), "the test spec changed");
    let p = write(&dir.0, "huge.toml", &huge);
    bpm()
        .args(["design", "--quiet"])
        .arg(&p)
        .arg("--out")
        .arg(dir.0.join("o"))
        .timeout(std::time::Duration::from_secs(60))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("candidates").and(predicate::str::contains("10^12")));
    // Under 10^12 candidates but far beyond the run-time bound: refused with the estimate.
    // (9·10^10 isometric candidates: some 25 hours at the 1 M/s of the fast sweep, issue 11.)
    let slow = spec_text("thesis-isometric.toml");
    let slow = slow
        .lines()
        .map(|l| {
            if l.starts_with("d_o") {
                "d_o = { from = \"1 cm\", to = \"3 cm\", steps = 1000000 }".to_string()
            } else if l.starts_with("pressure") {
                "pressure = { from = \"100 kPa\", to = \"200 kPa\", steps = 1000 }".to_string()
            } else if l.starts_with("n =") {
                "n = { from = 1, to = 10 }".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let p = write(&dir.0, "slow.toml", &slow);
    bpm()
        .args(["design", "--quiet"])
        .arg(&p)
        .arg("--out")
        .arg(dir.0.join("o"))
        .timeout(std::time::Duration::from_secs(120))
        .assert()
        .code(2)
        .stderr(
            predicate::str::contains("would take about").and(predicate::str::contains("--shard")),
        );
    assert!(!dir.0.join("o").exists());
}

// 13. The answer is printed, and "no feasible design" has its own exit code.
#[test]
fn case_13_verdict_on_stdout_and_exit_3() {
    let dir = TempDir::new("trust-verdict");
    let ok = write(&dir.0, "ok.toml", &elbow("5 cm"));
    let none = write(
        &dir.0,
        "none.toml",
        &elbow("5 cm")
            .replace("Robot elbow", "Impossible elbow")
            .replace("300 N", "30 kN"),
    );
    bpm()
        .args(["design", "--quiet"])
        .args([&ok, &none])
        .arg("--out")
        .arg(dir.0.join("o"))
        .assert()
        .code(3)
        .stdout(
            predicate::str::contains("Robot elbow: best: n = 1, D_o = ")
                .and(predicate::str::contains(
                    "Impossible elbow: no feasible design: no candidate gives 30000 N",
                ))
                .and(predicate::str::contains("(in ")),
        );
    // Both results were written.
    assert!(dir.0.join("o/robot-elbow/summary.json").exists());
    assert!(dir.0.join("o/impossible-elbow/summary.json").exists());
}

// 14. One behaviour across subcommands.
#[test]
fn case_14_quiet_threads_and_names_are_consistent() {
    let dir = TempDir::new("trust-cli");
    let spec = write(&dir.0, "c.toml", &spec_text("thesis-concentric.toml"));
    // --quiet silences `wrote …` on every writing command.
    bpm()
        .args(["design", "--quiet", "--threads", "1"])
        .arg(&spec)
        .arg("--out")
        .arg(dir.0.join("d"))
        .assert()
        .success()
        .stderr(predicate::str::is_empty());
    bpm()
        .args(["--quiet", "chart", "candidate", "--spec"])
        .arg(&spec)
        .arg("--out")
        .arg(dir.0.join("ch"))
        .assert()
        .success()
        .stderr(predicate::str::is_empty());
    assert!(dir.0.join("ch/candidate.svg").exists());
    assert!(dir.0.join("d/charts/candidate.svg").exists());
    bpm()
        .args(["chart", "candidates", "--spec"])
        .arg(&spec)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("candidate"));
    simulate("1 s", &dir.0.join("s"))
        .assert()
        .success()
        .stderr(predicate::str::is_empty());
    // Without --quiet the same commands say what they wrote.
    bpm()
        .args(["design"])
        .arg(&spec)
        .arg("--out")
        .arg(dir.0.join("d"))
        .assert()
        .success()
        .stderr(predicate::str::contains("wrote"));
    bpm()
        .args(["design", "--threads", "0"])
        .arg(&spec)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--threads"));
    // The simulate error names every way to say what to simulate.
    bpm()
        .args([
            "simulate",
            "--supply",
            "207kPa",
            "--inlet-area",
            "0.00258cm2",
        ])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--muscle").and(predicate::str::contains("--prototype")));
}

// The thread count does not change any result (determinism with --threads).
#[test]
fn threads_do_not_change_results() {
    let dir = TempDir::new("trust-threads");
    let spec = write(&dir.0, "a.toml", &spec_text("arm-prosthesis.toml"));
    for t in ["1", "2"] {
        bpm()
            .args(["design", "--quiet", "--threads", t])
            .arg(&spec)
            .arg("--out")
            .arg(dir.0.join(t))
            .assert()
            .success();
    }
    for f in [
        "candidates.csv",
        "report.md",
        "sweep-state.json",
        ".bpm-result.json",
    ] {
        assert_eq!(
            std::fs::read(dir.0.join("1").join(f)).unwrap(),
            std::fs::read(dir.0.join("2").join(f)).unwrap(),
            "{f}"
        );
    }
}

/// Issue 25 point 1: a speed search whose lifts each spend their whole step budget (a valve of
/// 1e-8 cm² over a 3e5 s stroke) is refused before its first batch, with the estimate and how to
/// bring it down (exit 2, nothing written), instead of running for hours after a sub-second
/// sweep.
#[test]
fn speed_search_over_the_limit_is_refused_with_its_estimate() {
    let dir = TempDir::new("speed-too-long");
    let text = spec_text("arm-prosthesis.toml").replace(
        "inlet_area = \"0.02 cm2\"",
        "inlet_area = \"1e-8 cm2\"\nmax_stroke_time = \"3e5 s\"",
    );
    assert!(text.contains("3e5 s"));
    let spec = write(&dir.0, "slow.toml", &text);
    let out = dir.0.join("out");
    let t0 = std::time::Instant::now();
    bpm()
        .args(["design", "-q"])
        .arg(&spec)
        .arg("--out")
        .arg(&out)
        .assert()
        .code(2)
        .stderr(
            predicate::str::contains("slow.toml: the speed search could simulate up to")
                .and(predicate::str::contains("integration steps"))
                .and(predicate::str::contains("the limit of one run is"))
                .and(predicate::str::contains("larger [speed] inlet_area")),
        );
    assert!(t0.elapsed().as_secs() < 60, "refused up front");
    assert!(!out.exists(), "nothing written");
}
