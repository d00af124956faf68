//! `bpm control`: the thesis's chapter 9 cases run through the binary (designs on (9-2), (9-3),
//! the thesis's own gains analysed, the successive 2 cm steps of Fig. 9-6 and the 4.6 kg
//! disturbance of Figs. 9-4, 9-7 on the nonlinear model), bad input, and a property test of the
//! design on random stable plants.

mod common;

use bpm_design::control::pid::{self, characteristic};
use bpm_design::control::poly::{self, Complex};
use bpm_design::control::tf::Plant;
use common::{TempDir, bpm};
use predicates::prelude::*;
use proptest::prelude::*;
use serde_json::Value;

const PLANT_9_2: &str = "14998.601/(s^2+1.499s+0.5)";
const PLANT_9_3: &str = "-7748.590/(s^3+2.2000s^2+1.5375s+0.3375)";

fn json_of(args: &[&str]) -> Value {
    let out = bpm().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn poles(v: &Value) -> Vec<(f64, f64)> {
    v["closed_loop_poles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (p["re"].as_f64().unwrap(), p["im"].as_f64().unwrap()))
        .collect()
}

/// The designed loop of `plant` has a pole within 2 % of `want` (and its conjugate), and every
/// other pole is further left.
fn check_design(plant: &str, wn: &str, want: (f64, f64)) {
    let v = json_of(&[
        "control",
        "design",
        "--plant",
        plant,
        "--damping",
        "0.9",
        "--natural-frequency",
        wn,
        "--format",
        "json",
    ]);
    let p = poles(&v);
    let dist = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).hypot(a.1 - b.1);
    let size = want.0.hypot(want.1);
    let up = p.iter().filter(|z| dist(**z, want) <= 0.02 * size).count();
    let down = p
        .iter()
        .filter(|z| dist(**z, (want.0, -want.1)) <= 0.02 * size)
        .count();
    assert_eq!((up, down), (1, 1), "{p:?}");
    for z in p
        .iter()
        .filter(|z| dist(**z, want).min(dist(**z, (want.0, -want.1))) > 0.02 * size)
    {
        assert!(z.0 < want.0, "pole {z:?} is not faster than {want:?}");
    }
    let d = &v["dominant"];
    assert!((d["re"].as_f64().unwrap() - want.0).abs() < 0.02 * size);
    assert!(v["settling_time_s"].as_f64().unwrap() > 0.0);
    for k in ["kp", "ki", "kd"] {
        assert!(v[k].as_f64().unwrap().is_finite());
    }
}

#[test]
fn design_on_the_thesis_plants_places_the_table_9_1_poles() {
    // (9-5): −0.54 ± 0.26j; (9-6): −0.225 ± 0.108j.
    check_design(PLANT_9_2, "0.6 rad/s", (-0.54, 0.26));
    check_design(PLANT_9_3, "0.25 rad/s", (-0.225, 0.108));
}

#[test]
fn analyze_reports_where_the_thesis_gains_put_the_poles() {
    // (9-7) on (9-2): the dominant pair lands at −0.545 ± 0.139j (ζ 0.97, ω_n 0.56 rad/s), not
    // at the −0.54 ± 0.26j asked for.
    let v = json_of(&[
        "control",
        "analyze",
        "--plant",
        PLANT_9_2,
        "--gains",
        "7.217e-5,2.45e-5,5.015e-5",
        "--format",
        "json",
    ]);
    assert_eq!(v["stable"], true);
    let (re, im) = (
        v["dominant"]["re"].as_f64().unwrap(),
        v["dominant"]["im"].as_f64().unwrap(),
    );
    assert!(
        (re + 0.5454).abs() < 1e-3 && (im - 0.1385).abs() < 1e-3,
        "{re} {im}"
    );
    // (9-8) as printed on the negative plant (9-3) is unstable; with the sign of the plant
    // (negative gains) it places −0.227 ± 0.114j, within 5 % of (9-6).
    let v = json_of(&[
        "control",
        "analyze",
        "--plant",
        PLANT_9_3,
        "--gains",
        "1.492e-5,6.247e-6,8.911e-6",
        "--format",
        "json",
    ]);
    assert_eq!(v["stable"], false);
    let v = json_of(&[
        "control",
        "analyze",
        "--plant",
        PLANT_9_3,
        "--gains=-1.492e-5,-6.247e-6,-8.911e-6",
        "--format",
        "json",
    ]);
    assert_eq!(v["stable"], true);
    let (re, im) = (
        v["dominant"]["re"].as_f64().unwrap(),
        v["dominant"]["im"].as_f64().unwrap(),
    );
    assert!(
        (re + 0.225).abs() < 0.05 * 0.25 && (im - 0.108).abs() < 0.05 * 0.25,
        "{re} {im}"
    );
}

#[test]
fn bad_input_exits_2_with_the_reason() {
    let cases: &[(&[&str], &str)] = &[
        (
            &[
                "control",
                "design",
                "--plant",
                "1/(s^2-1)",
                "--natural-frequency",
                "1",
            ],
            "not stable",
        ),
        (
            &[
                "control",
                "design",
                "--plant",
                "s^2/(s+1)",
                "--natural-frequency",
                "1",
            ],
            "strictly proper",
        ),
        (
            &[
                "control",
                "design",
                "--plant",
                PLANT_9_2,
                "--damping",
                "1.5",
                "--natural-frequency",
                "0.6",
            ],
            "outside (0, 1]",
        ),
        (
            &[
                "control",
                "design",
                "--plant",
                PLANT_9_2,
                "--damping",
                "0",
                "--natural-frequency",
                "0.6",
            ],
            "outside (0, 1]",
        ),
        (
            &[
                "control",
                "design",
                "--plant",
                "1/(s^3+3s^2+3s+1)",
                "--natural-frequency",
                "10 rad/s",
            ],
            "no PID places",
        ),
        (
            &[
                "control",
                "design",
                "--plant",
                "1/(s+1",
                "--natural-frequency",
                "1",
            ],
            "parentheses",
        ),
        (
            &["control", "analyze", "--plant", PLANT_9_2, "--gains", "1,2"],
            "three numbers",
        ),
    ];
    for (args, msg) in cases {
        bpm()
            .args(*args)
            .assert()
            .code(2)
            .stderr(predicate::str::contains(*msg));
    }
}

#[test]
fn design_reads_the_plant_that_bpm_identify_writes() {
    let dir = TempDir::new("control-identify");
    let sim = dir.0.join("sim");
    bpm()
        .args([
            "-q",
            "simulate",
            "--prototype",
            "n2_D1.9_E1.3_B2.0",
            "--supply",
            "207kPa",
            "--inlet-area",
            "0.00258cm2",
            "--area-basis",
            "gauge",
            "--schedule",
            "inflate@50%:10s,exhaust@50%:10s,inflate@30%:10s,exhaust@70%:10s",
            "--out",
            sim.to_str().unwrap(),
        ])
        .assert()
        .success();
    let out = bpm()
        .args([
            "identify",
            "--data",
            sim.join("timeseries.csv").to_str().unwrap(),
            "--input",
            "pressure_kpa",
            "--output",
            "contraction_cm",
            "--decimate",
            "10",
            "--format",
            "json",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let model = dir.0.join("model.json");
    std::fs::write(&model, &out.stdout).unwrap();
    let v = json_of(&[
        "control",
        "design",
        "--plant",
        model.to_str().unwrap(),
        "--natural-frequency",
        "0.6",
        "--format",
        "json",
    ]);
    let d = &v["dominant"];
    assert!((d["re"].as_f64().unwrap() + 0.54).abs() < 1e-6);
    assert!(v["separation"].as_f64().unwrap() > 1.0);
    bpm()
        .args([
            "control",
            "design",
            "--plant",
            "missing.json",
            "--natural-frequency",
            "1",
        ])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("no such file"));
}

fn simulate_args<'a>(out: &'a str, setpoints: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec![
        "control",
        "simulate",
        "--prototype",
        "n2_D1.9_E1.3_B2.0",
        "--supply",
        "207 kPa",
        "--mass",
        "4.6 kg",
        "--inlet-area",
        "0.00258 cm2",
        "--area-basis",
        "gauge",
        "--setpoints",
        setpoints,
        "--out",
        out,
    ];
    v.extend_from_slice(extra);
    v
}

#[test]
fn simulate_refuses_what_cannot_run() {
    let dir = TempDir::new("control-bad");
    let out = dir.0.join("o");
    let out = out.to_str().unwrap();
    let cases: &[(&str, &[&str], &str)] = &[
        (
            "0s:2cm,10s:30cm",
            &["--tune", "auto", "--duration", "20 s"],
            "beyond reach",
        ),
        (
            "0s:2cm,10s:4cm,5s:6cm",
            &["--tune", "auto", "--duration", "20 s"],
            "times must increase",
        ),
        (
            "0s:2cm",
            &["--tune", "auto", "--duration", "1e6 s"],
            "controller periods",
        ),
        (
            "0s:2cm",
            &[
                "--tune",
                "auto",
                "--duration",
                "10 s",
                "--sample-time",
                "1 us",
            ],
            "sample-time",
        ),
        (
            "0s:2cm",
            &["--tune", "auto", "--duration", "10 s", "--damping", "2"],
            "outside (0, 1]",
        ),
        (
            "0s:2cm",
            &[
                "--tune",
                "auto",
                "--duration",
                "10 s",
                "--disturbance",
                "5s:-5kg",
            ],
            "above zero",
        ),
        (
            "0s:2cm",
            &["--tune", "fast", "--duration", "10 s"],
            "--tune auto",
        ),
    ];
    for (sp, extra, msg) in cases {
        bpm()
            .args(simulate_args(out, sp, extra))
            .assert()
            .code(2)
            .stderr(predicate::str::contains(*msg));
    }
    assert!(!dir.0.join("o").exists());
}

/// Issue 25, point 1: a run shorter than one controller period (with either gain source) was an
/// index out of bounds (exit 101); `--duration 0s` was "over the limit". Both are bad input that
/// says the valid range.
#[test]
fn trust_a_run_shorter_than_one_period_is_refused_with_the_range() {
    let dir = TempDir::new("control-short");
    let out = dir.0.join("o");
    let out = out.to_str().unwrap();
    let gains = dir.0.join("gains.json");
    std::fs::write(
        &gains,
        r#"{"contraction": {"kp": 15.4, "ki": 6.5, "kd": 0.0123},
            "relaxation": {"kp": -20.5, "ki": -3.31, "kd": 0.0416}}"#,
    )
    .unwrap();
    let gains = gains.to_str().unwrap();
    for duration in ["1e-12s", "0s", "9ms"] {
        for source in [&["--tune", "auto"][..], &["--gains", gains][..]] {
            let mut extra = source.to_vec();
            extra.extend(["--duration", duration]);
            bpm()
                .args(simulate_args(out, "0s:2cm", &extra))
                .assert()
                .code(2)
                .stderr(predicate::str::contains("at least one controller period"))
                .stderr(predicate::str::contains("0.01 s"))
                .stderr(predicate::str::contains("2000 s"));
        }
    }
    assert!(!dir.0.join("o").exists());
    // One period exactly is a run.
    bpm()
        .args(simulate_args(
            out,
            "0s:2cm",
            &["--gains", gains, "--duration", "10ms"],
        ))
        .assert()
        .success();
}

fn readme() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap()
}

fn num(v: &Value) -> String {
    v.as_f64().map_or("-".into(), |x| format!("{x}"))
}

/// The README row of a step, as the README's tables print it.
fn step_row(st: &Value) -> String {
    format!(
        "| {} s | {} cm | {} s | {:.2} % | {} s | {:.2} mm |",
        num(&st["at_s"]),
        num(&st["target_cm"]),
        num(&st["rise_time_s"]),
        st["overshoot_pct"].as_f64().unwrap(),
        num(&st["settling_time_s"]),
        st["steady_error_cm"].as_f64().unwrap() * 10.0
    )
}

fn summary(dir: &std::path::Path) -> Value {
    serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn fig_9_6_successive_2_cm_steps_settle_within_1_mm() {
    let dir = TempDir::new("control-steps");
    let out = dir.0.join("steps");
    let sp = "0s:2cm,25s:4cm,50s:6cm,75s:8cm,100s:6cm,125s:4cm,150s:2cm,175s:0cm";
    bpm()
        .args(simulate_args(
            out.to_str().unwrap(),
            sp,
            &["--tune", "auto", "--duration", "200 s"],
        ))
        .assert()
        .success();
    let s = summary(&out);
    let steps = s["steps"].as_array().unwrap();
    assert_eq!(steps.len(), 8);
    for st in steps {
        let over = st["overshoot_pct"].as_f64().unwrap();
        let err = st["steady_error_cm"].as_f64().unwrap();
        assert!(over <= 10.0, "{st}");
        assert!(err <= 0.1, "{st}");
        // Fig. 9-6: each 2 cm step settles, within 2–8 s on the rig.
        let ts = st["settling_time_s"].as_f64().expect("settles");
        assert!(ts < 20.0, "{st}");
    }
    // The README's table of Fig. 9-6 is this run.
    let text = readme();
    for st in steps {
        let row = step_row(st);
        assert!(text.contains(&row), "README lacks the row\n{row}");
    }
    for f in [
        "timeseries.csv",
        "summary.json",
        "gains.json",
        "chart.svg",
        "chart.png",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    assert!(csv.starts_with(
        "t_s,setpoint_cm,contraction_cm,pressure_kpa,inlet_opening,exhaust_opening,mass_kg\n"
    ));
    // One valve at a time, openings within [0, 1].
    for line in csv.lines().skip(1) {
        let c: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        assert!((0.0..=1.0).contains(&c[4]) && (0.0..=1.0).contains(&c[5]));
        assert!(c[4] == 0.0 || c[5] == 0.0, "{line}");
    }
    // The gains file it wrote runs the same loop again, byte for byte.
    let again = dir.0.join("again");
    let gains = out.join("gains.json");
    bpm()
        .args(simulate_args(
            again.to_str().unwrap(),
            sp,
            &["--gains", gains.to_str().unwrap(), "--duration", "200 s"],
        ))
        .assert()
        .success();
    assert_eq!(
        std::fs::read(out.join("timeseries.csv")).unwrap(),
        std::fs::read(again.join("timeseries.csv")).unwrap()
    );
}

#[test]
fn fig_9_7_a_4_6_kg_mass_is_rejected_within_1_mm() {
    let dir = TempDir::new("control-mass");
    let out = dir.0.join("mass");
    let dist = "30s:+4.6kg,45s:-4.6kg,60s:+4.6kg,75s:-4.6kg,90s:+4.6kg,105s:-4.6kg";
    bpm()
        .args(simulate_args(
            out.to_str().unwrap(),
            "0s:2cm,10s:4cm,20s:5cm",
            &[
                "--tune",
                "auto",
                "--duration",
                "120 s",
                "--disturbance",
                dist,
            ],
        ))
        .assert()
        .success();
    let s = summary(&out);
    let d = s["disturbances"].as_array().unwrap();
    assert_eq!(d.len(), 6);
    for e in d {
        // Rejected back into ±1 mm before the next change (15 s later).
        let rec = e["recovery_time_s"].as_f64().expect("recovers");
        assert!(rec < 15.0, "{e}");
        // The mass moves the muscle visibly first (Fig. 9-7: about 1 cm).
        assert!(e["peak_deviation_cm"].as_f64().unwrap() > 0.2, "{e}");
        // The README's table of Fig. 9-7 is this run.
        let row = format!(
            "| {} s | {}{} kg | {:.1} mm | {} s |",
            num(&e["at_s"]),
            if e["mass_change_kg"].as_f64().unwrap() > 0.0 {
                "+"
            } else {
                ""
            },
            num(&e["mass_change_kg"]),
            e["peak_deviation_cm"].as_f64().unwrap() * 10.0,
            num(&e["recovery_time_s"])
        );
        assert!(readme().contains(&row), "README lacks the row\n{row}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, .. ProptestConfig::default() })]
    /// On random stable second- and third-order plants, a design either meets the angle and
    /// magnitude conditions with the requested pair among the closed-loop poles and all others
    /// further left, or is refused as unreachable.
    #[test]
    fn designs_satisfy_the_root_locus_conditions(
        p1 in 0.1f64..5.0, p2 in 0.1f64..5.0, p3 in 0.1f64..5.0, third in any::<bool>(),
        gain in prop_oneof![-1e4f64..-1e-3, 1e-3f64..1e4],
        zeta in 0.3f64..=1.0, wn in 0.05f64..3.0,
    ) {
        let mut roots = vec![Complex::real(-p1), Complex::real(-p2)];
        if third { roots.push(Complex::real(-p3)); }
        let g = Plant::new(&[gain], &poly::from_roots(&roots)).unwrap();
        match pid::design(&g, zeta, wn) {
            Ok(d) => {
                prop_assert!(d.angle_error_deg.abs() < 1e-5, "{}", d.angle_error_deg);
                prop_assert!(d.magnitude_error.abs() < 1e-6, "{}", d.magnitude_error);
                let s1 = pid::dominant_pole(zeta, wn);
                let ch = characteristic(&g, &d.pid);
                let scale = ch.iter().map(|c| c.abs()).fold(0.0, f64::max);
                prop_assert!(poly::eval(&ch, s1).abs() <= 1e-8 * scale * (1.0 + s1.abs()).powi(ch.len() as i32));
                prop_assert!(d.separation > 1.0);
                prop_assert!(d.poles.iter().all(|p| p.re < 0.0));
            }
            Err(e) => prop_assert!(matches!(e, pid::DesignError::Unreachable { .. }), "{e}"),
        }
    }
}
