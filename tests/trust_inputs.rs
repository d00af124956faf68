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

fn fixture(name: &str) -> String {
    format!("{ROOT}/tests/data/calibration/{name}")
}

fn calibrate(out: &Path, extra: &[&str]) -> assert_cmd::assert::Assert {
    bpm()
        .args([
            "calibrate",
            "--data",
            &fixture("commercial_two_lengths.csv"),
        ])
        .arg("--out")
        .arg(out)
        .args(extra)
        .assert()
}

fn export(to: &str, out: &Path, extra: &[&str]) -> assert_cmd::assert::Assert {
    bpm()
        .args(["export", "--prototype", "n2_D1.9_E1.3_B2.0", "--to", to])
        .arg("--out")
        .arg(out)
        .args(extra)
        .assert()
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Point 3: `calibrate --out fit.toml --residuals fit.toml` replaced the fitted muscle with the
/// residual CSV, and `--residuals fit.html` the page beside it, with exit 0. Two outputs on one
/// path are refused before anything is written.
#[test]
fn two_outputs_of_one_calibration_never_share_a_path() {
    let dir = TempDir::new("trust-same-output");
    let out = dir.0.join("fit.toml");
    for (residuals, first) in [
        ("fit.toml", "--out (the fitted muscle)"),
        ("fit.html", "the page fit.html beside --out"),
        ("fit-residuals.svg", "the residual chart fit-residuals.svg"),
    ] {
        let r = dir.0.join(residuals);
        calibrate(&out, &["--residuals", r.to_str().unwrap()])
            .code(2)
            .stderr(predicate::str::contains(residuals))
            .stderr(predicate::str::contains(first))
            .stderr(predicate::str::contains("--residuals"));
        assert!(names(&dir.0).is_empty(), "{:?}", names(&dir.0));
    }
    calibrate(
        &out,
        &["--residuals", dir.0.join("res.csv").to_str().unwrap()],
    )
    .success();
    assert!(
        std::fs::read_to_string(&out)
            .unwrap()
            .contains("fibre_length")
    );
}

/// Point 3: `export --to mujoco --out m.xml` then `--to opensim --out m.osim` replaced the
/// MuJoCo export's `m.fit.json` with exit 0. It is refused unless --force; the same format again
/// replaces its own.
#[test]
fn an_export_never_replaces_another_formats_fit_file() {
    let dir = TempDir::new("trust-fit-json");
    let fit = dir.0.join("m.fit.json");
    export("mujoco", &dir.0.join("m.xml"), &[]).success();
    let mujoco = std::fs::read(&fit).unwrap();
    export("opensim", &dir.0.join("m.osim"), &[])
        .code(2)
        .stderr(predicate::str::contains("m.fit.json"))
        .stderr(predicate::str::contains("m.xml"))
        .stderr(predicate::str::contains("--force"));
    assert_eq!(std::fs::read(&fit).unwrap(), mujoco);
    assert!(!dir.0.join("m.osim").exists());
    export("mujoco", &dir.0.join("m.xml"), &[]).success();
    export("opensim", &dir.0.join("m.osim"), &["--force"]).success();
    assert_ne!(std::fs::read(&fit).unwrap(), mujoco);
}

/// Point 4: `calibrate --out x.toml` with a folder at x.html, and `export` with a folder at
/// e.fit.json, failed (exit 2) after the other files were written. Every output path is checked
/// before any is written.
#[test]
fn an_unwritable_output_path_is_refused_before_anything_is_written() {
    let dir = TempDir::new("trust-half-written");
    std::fs::create_dir(dir.0.join("x.html")).unwrap();
    calibrate(&dir.0.join("x.toml"), &[])
        .code(2)
        .stderr(predicate::str::contains("x.html"))
        .stderr(predicate::str::contains("is a folder"));
    std::fs::create_dir(dir.0.join("e.fit.json")).unwrap();
    export("mujoco", &dir.0.join("e.xml"), &[])
        .code(2)
        .stderr(predicate::str::contains("e.fit.json"))
        .stderr(predicate::str::contains("is a folder"));
    assert_eq!(names(&dir.0), ["e.fit.json", "x.html"]);
    // A file where a folder on the way should be.
    write(&dir.0, "plain", "x");
    calibrate(&dir.0.join("plain/x.toml"), &[])
        .code(2)
        .stderr(predicate::str::contains("plain is a file"));
}

/// Point 4: a legal 245-character spec name gave exit 1 "File name too long": the temporary
/// sibling's name was longer than the folder's. The temporary's name is shortened.
#[test]
fn a_long_legal_result_name_is_written() {
    let dir = TempDir::new("trust-long-name");
    let name = "a".repeat(245);
    let spec = std::fs::read_to_string(Path::new(ROOT).join("specs/arm-prosthesis.toml"))
        .unwrap()
        .replacen("name = \"", &format!("name = \"{name}\" # "), 1);
    let spec = write(&dir.0, "long.toml", &spec);
    let out = dir.0.join(&name);
    bpm()
        .arg("design")
        .arg(&spec)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    assert!(out.join("summary.json").exists());
    // The longest muscle name whose chart name (`-residuals.svg`) is still legal.
    let cal = dir.0.join(format!("{}.toml", "c".repeat(241)));
    calibrate(&cal, &[]).success();
    assert!(cal.exists());
    assert_eq!(names(&dir.0).len(), 6, "{:?}", names(&dir.0));
    // One longer is refused up front as bad input, naming the file name's length.
    let cal = dir.0.join(format!("{}.toml", "c".repeat(242)));
    calibrate(&cal, &[])
        .code(2)
        .stderr(predicate::str::contains("256 bytes"));
    assert_eq!(names(&dir.0).len(), 6, "{:?}", names(&dir.0));
}

/// Point 4: Ctrl-C or SIGTERM during a write left hidden `.NAME.bpm-tmp-PID` folders (and
/// `.NAME.tmp-PID` files) that nothing removed. A later run removes its own stale temporaries,
/// those of processes no longer running (PIDs above the system's limit here), and moves back an
/// earlier result a stopped run had moved aside.
#[test]
fn a_later_run_removes_the_temporaries_of_a_stopped_one() {
    let dir = TempDir::new("trust-stale");
    let dead = "4294967290";
    std::fs::create_dir_all(dir.0.join(format!(".sim.bpm-tmp-{dead}/sub"))).unwrap();
    write(&dir.0, &format!(".fit.toml.tmp-{dead}"), "half");
    write(&dir.0, &format!(".other.toml.tmp-{dead}"), "not ours");
    let sim = |out: &Path| {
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
            .arg("--out")
            .arg(out)
            .assert()
    };
    sim(&dir.0.join("sim")).success();
    calibrate(&dir.0.join("fit.toml"), &[]).success();
    let left = names(&dir.0);
    assert!(
        !left
            .iter()
            .any(|n| n.starts_with(".sim.") || n.starts_with(".fit.")),
        "{left:?}"
    );
    assert!(left.contains(&format!(".other.toml.tmp-{dead}")));
    // A run stopped between moving the earlier result aside and moving the new one in: the
    // earlier result is moved back, so another command's result is still refused, not lost.
    let sim_dir = dir.0.join("sim");
    let aside = dir.0.join(format!(".sim.bpm-old-{dead}"));
    std::fs::rename(&sim_dir, &aside).unwrap();
    bpm()
        .arg("design")
        .arg(Path::new(ROOT).join("specs/arm-prosthesis.toml"))
        .arg("--out")
        .arg(&sim_dir)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("bpm simulate"));
    assert!(sim_dir.join("summary.json").exists() && !aside.exists());
}

fn design(spec: &Path, out: &Path, extra: &[&str]) -> assert_cmd::assert::Assert {
    bpm()
        .args(["design", "--quiet"])
        .arg(spec)
        .arg("--out")
        .arg(out)
        .args(extra)
        .assert()
}

/// Point 5: a result written into a subfolder of another result (`simulate --out ra/mysim` into
/// the design folder `ra`, `merge --out s1/merged` into a shard folder) was deleted without a
/// word when the outer command ran again, and so was a user's own `ra/notes.txt`. The nested
/// write is refused; a re-run keeps what is not the earlier result's own, and drops only that.
#[test]
fn a_rerun_keeps_what_is_not_its_own_and_results_do_not_nest() {
    let dir = TempDir::new("trust-nested");
    let spec = Path::new(ROOT).join("specs/arm-prosthesis.toml");
    let ra = dir.0.join("ra");
    design(&spec, &ra, &[]).success();
    let nested = ra.join("mysim");
    bpm()
        .args([
            "simulate",
            "--supply",
            "207kPa",
            "--inlet-area",
            "0.00258cm2",
        ])
        .arg("--muscle")
        .arg(ra.join("muscles/rank-1.toml"))
        .arg("--out")
        .arg(&nested)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("lies inside"))
        .stderr(predicate::str::contains("bpm design"));
    assert!(!nested.exists());
    for shard in ["1/2", "2/2"] {
        let s = dir.0.join(format!("s{}", &shard[..1]));
        design(&spec, &s, &["--shard", shard]).success();
    }
    bpm()
        .arg("merge")
        .arg(dir.0.join("s1"))
        .arg(dir.0.join("s2"))
        .arg("--out")
        .arg(dir.0.join("s1/merged"))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("lies inside"));
    // A user's files beside and inside the result's folders survive a re-run.
    write(&ra, "notes.txt", "mine");
    std::fs::create_dir(ra.join("mine")).unwrap();
    write(&ra, "mine/data.csv", "x");
    write(&ra, "muscles/rank-1.notes", "tested");
    design(&spec, &ra, &[]).success();
    assert_eq!(
        std::fs::read_to_string(ra.join("notes.txt")).unwrap(),
        "mine"
    );
    assert_eq!(
        std::fs::read_to_string(ra.join("mine/data.csv")).unwrap(),
        "x"
    );
    assert!(ra.join("muscles/rank-1.notes").exists());
    // What the earlier result wrote and the new one does not is still dropped.
    assert!(ra.join("muscles/rank-20.toml").exists());
    let top3 = write(
        &dir.0,
        "top3.toml",
        &std::fs::read_to_string(&spec)
            .unwrap()
            .replacen("top = 20", "top = 3", 1),
    );
    design(&top3, &ra, &["--force"]).success();
    assert!(!ra.join("muscles/rank-20.toml").exists());
    assert!(ra.join("notes.txt").exists() && ra.join("muscles/rank-1.notes").exists());
    // A user's file where the new result puts one of its own is refused, and kept.
    design(&top3, &ra, &[]).success();
    write(&ra, "muscles/rank-5.toml", "my own");
    design(&spec, &ra, &["--force"])
        .code(2)
        .stderr(predicate::str::contains("rank-5.toml"))
        .stderr(predicate::str::contains("did not write"));
    assert_eq!(
        std::fs::read_to_string(ra.join("muscles/rank-5.toml")).unwrap(),
        "my own"
    );
}

/// Point 6: `simulate --muscle specA/muscles/rank-1.toml` and then `--muscle
/// specB/muscles/rank-1.toml` both default to `bpm-out/simulate-rank-1`, and the marker said only
/// "a simulation", so the second replaced the first; the same for `control simulate`. The marker
/// names the input, and another input's result is refused; the same input's is replaced.
#[test]
fn a_default_folder_never_replaces_another_inputs_result() {
    let dir = TempDir::new("trust-sim-owner");
    let m = bpm_design::model::Muscle::doumit_pet(2.0, 0.019, 0.013, 0.020).unwrap();
    let text = bpm_design::muscle_file::to_toml(&m, "n2_D1.9_E1.3_B2.0");
    for spec in ["specA", "specB"] {
        std::fs::create_dir_all(dir.0.join(spec).join("muscles")).unwrap();
        write(&dir.0.join(spec), "muscles/rank-1.toml", &text);
    }
    let sim = |spec: &str, supply: &str| {
        bpm()
            .current_dir(&dir.0)
            .args(["simulate", "--inlet-area", "0.00258cm2", "--supply", supply])
            .args(["--muscle", &format!("{spec}/muscles/rank-1.toml")])
            .assert()
    };
    let control = |spec: &str| {
        bpm()
            .current_dir(&dir.0)
            .args(["control", "simulate", "--inlet-area", "0.00258cm2"])
            .args([
                "--supply",
                "207kPa",
                "--mass",
                "4.6kg",
                "--area-basis",
                "gauge",
            ])
            .args([
                "--setpoints",
                "0s:2cm",
                "--tune",
                "auto",
                "--duration",
                "5s",
            ])
            .args(["--muscle", &format!("{spec}/muscles/rank-1.toml")])
            .assert()
    };
    let summary = dir.0.join("bpm-out/simulate-rank-1/summary.json");
    sim("specA", "207kPa").success();
    sim("specA", "300kPa").success();
    let a = std::fs::read(&summary).unwrap();
    sim("specB", "207kPa")
        .code(2)
        .stderr(predicate::str::contains("specA/muscles/rank-1.toml"))
        .stderr(predicate::str::contains("specB/muscles/rank-1.toml"))
        .stderr(predicate::str::contains("--force"));
    assert_eq!(std::fs::read(&summary).unwrap(), a);
    let csummary = dir.0.join("bpm-out/control-rank-1/summary.json");
    control("specA").success();
    let a = std::fs::read(&csummary).unwrap();
    control("specB")
        .code(2)
        .stderr(predicate::str::contains("specA/muscles/rank-1.toml"));
    assert_eq!(std::fs::read(&csummary).unwrap(), a);
    control("specA").success();
}

/// Point 8: `--mass 1e-300kg` stopped at "step size underflow at t = …", naming no flag; a mass
/// below 1 g is refused up front, naming --mass and the range, in `simulate` and `control
/// simulate` alike.
#[test]
fn an_absurd_mass_is_refused_naming_the_flag() {
    let dir = TempDir::new("trust-mass");
    let out = dir.0.join("o");
    for mass in ["1e-300kg", "0.5g"] {
        bpm()
            .args(["simulate", "--prototype", "n2_D1.9_E1.3_B2.0"])
            .args(["--supply", "207kPa", "--inlet-area", "0.00258cm2"])
            .args(["--mass", mass])
            .arg("--out")
            .arg(&out)
            .assert()
            .code(2)
            .stderr(predicate::str::contains("--mass"))
            .stderr(predicate::str::contains("1 g"));
        bpm()
            .args(["control", "simulate", "--prototype", "n2_D1.9_E1.3_B2.0"])
            .args(["--supply", "207kPa", "--inlet-area", "0.00258cm2"])
            .args(["--mass", mass, "--setpoints", "0s:1cm", "--tune", "auto"])
            .args(["--duration", "5s"])
            .arg("--out")
            .arg(&out)
            .assert()
            .code(2)
            .stderr(predicate::str::contains("--mass"))
            .stderr(predicate::str::contains("1 g"));
    }
    assert!(!out.exists());
}

/// Point 8: `validate` with a table of which no model evaluates a single row exited 0 with a
/// report of blanks. It is bad input, naming the file and the first row's reason.
#[test]
fn validate_with_no_row_it_can_evaluate_is_bad_input() {
    let dir = TempDir::new("trust-validate-none");
    let t = write(
        &dir.0,
        "metres.csv",
        "n,d_o_cm,end_cm,pressure_kpa,length_cm,max_force_n\n\
         1,1.9,2.5,207,500,688\n1,1.9,2.5,207,400,600\n",
    );
    bpm()
        .arg("validate")
        .arg("--isometric")
        .arg(&t)
        .assert()
        .code(2)
        .stdout("")
        .stderr(predicate::str::contains("metres.csv"))
        .stderr(predicate::str::contains("any of its 2 rows"))
        .stderr(predicate::str::contains("500.00 cm is outside"));
    // One row it can evaluate is a validation.
    let t = write(
        &dir.0,
        "one.csv",
        "n,d_o_cm,end_cm,pressure_kpa,length_cm,max_force_n\n\
         1,1.9,2.5,207,500,688\n1,1.9,2.5,207,15.5,688\n",
    );
    bpm()
        .arg("validate")
        .arg("--isometric")
        .arg(&t)
        .assert()
        .success();
}

/// Point 7: absurd input that was read without a word is bad input (exit 2), with the valid
/// range or the right form: a CSV with both `length_cm` and `length_m` or a column twice, a
/// pressure of 5·10⁵ kPa (predicted 0 N), a prototype code with a part twice (the last won),
/// `--shard 1/99999999999`, `export --max-pressure 1e300 kPa` (a map of zeros).
#[test]
fn absurd_input_is_refused_with_the_valid_range() {
    let dir = TempDir::new("trust-absurd");
    let out = dir.0.join("out");
    let csv = |name: &str, text: &str| write(&dir.0, name, text).to_str().unwrap().to_string();
    let both = csv(
        "both.csv",
        "length_cm,length_m,pressure_kpa,force_n\n15,0.15,207,300\n",
    );
    let twice = csv(
        "twice.csv",
        "length_cm,pressure_kpa,force_n,force_n\n15,207,300,3\n",
    );
    let pa = csv(
        "pascal.csv",
        "n,d_o_cm,end_cm,length_cm,pressure_kpa,force_n\n2,1.9,1.3,15,500000,300\n",
    );
    let o = out.to_str().unwrap();
    let spec = format!("{ROOT}/specs/arm-prosthesis.toml");
    let xml = format!("{o}.xml");
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (
            vec!["calibrate", "--data", &both, "--out", o],
            vec!["both.csv", "line 1", "\"length_cm\" and \"length_m\""],
        ),
        (
            vec!["calibrate", "--data", &twice, "--out", o],
            vec!["twice.csv", "\"force_n\" appears twice", "columns 3 and 4"],
        ),
        (
            vec!["predict", "--data", &pa, "--out", o],
            vec!["pascal.csv", "row 1", "pressure_kpa", "at most 10 000 kPa"],
        ),
        (
            vec![
                "simulate",
                "--prototype",
                "n2_D1.9_E1.3_B2.0_B3.0",
                "--supply",
                "207kPa",
                "--inlet-area",
                "0.00258cm2",
                "--out",
                o,
            ],
            vec![
                "--prototype",
                "the part B is given twice",
                "n2_D1.9_E1.3_B2.0",
            ],
        ),
        (
            vec!["design", "--shard", "1/99999999999", &spec, "--out", o],
            vec!["--shard", "10000"],
        ),
        (
            vec![
                "export",
                "--prototype",
                "n2_D1.9_E1.3_B2.0",
                "--to",
                "mujoco",
                "--max-pressure",
                "1e300 kPa",
                "--out",
                &xml,
            ],
            vec!["--max-pressure", "10 MPa", "250 kPa"],
        ),
        (
            vec![
                "simulate",
                "--prototype",
                "n2_D1.9_E1.3_B2.0",
                "--supply",
                "5e5kPa",
                "--inlet-area",
                "0.00258cm2",
                "--out",
                o,
            ],
            vec!["--supply 5e5kPa", "10 MPa"],
        ),
    ];
    for (args, says) in cases {
        let mut a = bpm().args(&args).assert().code(2);
        for s in says {
            a = a.stderr(predicate::str::contains(s));
        }
    }
    assert_eq!(names(&dir.0), ["both.csv", "pascal.csv", "twice.csv"]);
}

/// Point 7: muscle files were checked only as "finite and positive": a 1 µm bladder gave
/// 2.8·10⁷ N, a fibre modulus of 1 Pa 0 N, and a 1 km bladder was accepted. Each is refused,
/// naming the file, the key and the range with its reason; the thesis prototype still loads.
#[test]
fn a_muscle_file_outside_the_physical_ranges_is_refused() {
    let dir = TempDir::new("trust-muscle-ranges");
    let m = bpm_design::model::Muscle::doumit_pet(2.0, 0.019, 0.013, 0.020).unwrap();
    let text = bpm_design::muscle_file::to_toml(&m, "n2_D1.9_E1.3_B2.0");
    let set = |key: &str, value: &str| -> String {
        let mut section = "";
        text.lines()
            .map(|l| {
                if l.starts_with('[') {
                    section = l;
                }
                let (sec, k) = key.split_once('.').unwrap_or(("", key));
                let here = sec.is_empty() || section == format!("[{sec}]");
                if here && l.starts_with(&format!("{k} =")) {
                    format!("{k} = {value}")
                } else {
                    l.to_string()
                }
            })
            .collect::<Vec<_>>()
            .join("\n")
    };
    let cases = [
        (
            set("bladder.diameter_m", "1e-6").replace("thickness_m = 0.001", "thickness_m = 1e-7"),
            "bladder.diameter_m",
            "1 mm to 50 cm",
        ),
        (
            set("braid.fibre_modulus_pa", "1.0"),
            "braid.fibre_modulus_pa",
            "100 MPa to 1 TPa",
        ),
        (
            set("bladder.length_m", "1000.0"),
            "bladder.length_m",
            "20 m",
        ),
    ];
    let ok = write(&dir.0, "ok.toml", &text);
    let sim = |muscle: &Path| {
        bpm()
            .args([
                "simulate",
                "--supply",
                "207kPa",
                "--inlet-area",
                "0.00258cm2",
            ])
            .arg("--muscle")
            .arg(muscle)
            .arg("--out")
            .arg(dir.0.join("out"))
            .assert()
    };
    for (i, (body, key, range)) in cases.iter().enumerate() {
        assert_ne!(body, &text, "{key} not replaced");
        let f = write(&dir.0, &format!("bad-{i}.toml"), body);
        sim(&f)
            .code(2)
            .stderr(predicate::str::contains(format!("bad-{i}.toml")))
            .stderr(predicate::str::contains(*key))
            .stderr(predicate::str::contains(*range));
        assert!(!dir.0.join("out").exists());
    }
    sim(&ok).success();
}

/// Point 7: rank weights of 1e308 made every score infinite. A weight above the largest
/// (1e6; weights are relative) is refused at its line in the spec.
#[test]
fn rank_weights_that_overflow_the_score_are_refused() {
    let dir = TempDir::new("trust-weights");
    let spec = std::fs::read_to_string(Path::new(ROOT).join("specs/arm-prosthesis.toml")).unwrap();
    assert!(spec.contains("objective = \"air_per_stroke\""));
    let huge = write(
        &dir.0,
        "huge.toml",
        &spec.replace(
            "objective = \"air_per_stroke\"",
            "weights = { air_per_stroke = 1e308, length = 1e308 }",
        ),
    );
    design(&huge, &dir.0.join("out"), &[])
        .code(2)
        .stderr(predicate::str::contains("huge.toml:28"))
        .stderr(predicate::str::contains(
            "rank.weights.air_per_stroke: 1e308",
        ))
        .stderr(predicate::str::contains("relative"));
    assert!(!dir.0.join("out").exists());
}
