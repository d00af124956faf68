//! Fuzz-style tests (issue 9): arbitrary bytes, and well-formed but absurd specs, muscle files and
//! CSVs, thrown at the parsers and at the commands. Nothing may panic or hang; a command exits
//! 0 (ok), 2 (bad input) or 3 (no feasible design), never 1 (internal) or 101 (panic).

use proptest::prelude::*;
use std::path::Path;
mod common;

use common::{TempDir, bpm};

/// Text that looks like the inputs (keys, units, numbers, punctuation) more often than random
/// bytes would, so that the parsers get past their first line.
fn texty() -> impl Strategy<Value = String> {
    let atoms = prop::sample::select(vec![
        "name = ",
        "mode = ",
        "\"concentric\"",
        "\"isometric\"",
        "[requirement]\n",
        "[sweep]\n",
        "[limits]\n",
        "[design]\n",
        "[speed]\n",
        "[rank]\n",
        "[output]\n",
        "force = ",
        "stroke = ",
        "stiffness = ",
        "d_o = ",
        "n = ",
        "pressure = ",
        "fixture_ratio = ",
        "{ from = ",
        ", to = ",
        ", steps = ",
        " }",
        "\"7 cm\"",
        "\"225 N\"",
        "\"-3 kPa\"",
        "\"1e308 m\"",
        "\"NaN N\"",
        "\"inf kPa\"",
        "\"0 cm\"",
        "1e400",
        "-0",
        "0",
        "3",
        "\n",
        ",",
        "\"",
        "=",
        "[",
        "]",
        "#",
        "é",
        "\u{0}",
        "length_cm",
        "pressure_kpa",
        "force_n",
        "t_s",
        "1.5",
        "nan",
        "",
    ]);
    prop::collection::vec(atoms, 0..40).prop_map(|v| v.concat())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, .. ProptestConfig::default() })]

    #[test]
    fn parsers_never_panic_on_arbitrary_bytes(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        let text = String::from_utf8_lossy(&bytes);
        let _ = bpm_design::spec::parse("fuzz.toml", &text, Path::new("."));
        let _ = bpm_design::muscle_file::parse("fuzz.toml", &text);
        let _ = bpm_design::calibrate::CalibrationData::parse("fuzz.csv", &text);
        let _ = bpm_design::calibrate::identify::parse_series("fuzz.csv", &text, "u", "y", None);
        let _ = bpm_design::data::parse_table(
            "fuzz.csv",
            &text,
            &bpm_design::validate::ISOMETRIC_COLUMNS,
        );
    }

    #[test]
    fn parsers_never_panic_on_input_like_text(text in texty()) {
        let _ = bpm_design::spec::parse("fuzz.toml", &text, Path::new("."));
        let _ = bpm_design::muscle_file::parse("fuzz.toml", &text);
        let _ = bpm_design::calibrate::CalibrationData::parse("fuzz.csv", &text);
        let _ = bpm_design::calibrate::identify::parse_series(
            "fuzz.csv", &text, "pressure_kpa", "force_n", None,
        );
    }
}

/// A number with a unit: usually in `lo..hi` (so the run gets past validation and into the
/// models), sometimes absurd (zero, negative, tiny, huge).
fn quantity(unit: &'static str, lo: f64, hi: f64) -> impl Strategy<Value = String> {
    prop_oneof![
        6 => lo..hi,
        1 => prop::sample::select(vec![0.0, -1.0, 1e-300, 1e300, f64::MAX, 1e-3 * lo, 1e3 * hi]),
    ]
    .prop_map(move |x| format!("\"{x:e} {unit}\""))
}

fn absurd_spec() -> impl Strategy<Value = String> {
    (
        prop::bool::weighted(0.3),
        quantity("N", 10.0, 2000.0),
        quantity("cm", 0.5, 15.0),
        quantity("kN/m", 1.0, 40.0),
        (quantity("cm", 0.3, 2.0), quantity("cm", 2.0, 5.0), 1u32..4),
        (prop_oneof![4 => 1i64..4, 1 => 0i64..40], 3i64..8),
        (quantity("kPa", 20.0, 150.0), quantity("kPa", 150.0, 400.0), 1u32..4),
        (quantity("kPa", 100.0, 600.0), quantity("cm", 5.0, 100.0)),
        prop::option::of((quantity("cm/s", 0.1, 10.0), quantity("cm2", 1e-4, 0.1))),
    )
        .prop_map(
            |(iso, force, stroke, k, (d0, d1, ds), (n0, n1), (p0, p1, ps), (maxp, maxl), speed)| {
                let mut s = String::from("name = \"fuzz\"\n");
                if iso {
                    s += &format!("mode = \"isometric\"\n[requirement]\nforce = {force}\nstiffness = {k}\n");
                } else {
                    s += &format!("mode = \"concentric\"\n[requirement]\nforce = {force}\nstroke = {stroke}\n");
                }
                s += &format!("[limits]\nmax_pressure = {maxp}\nmax_length = {maxl}\n");
                s += &format!(
                    "[sweep]\nd_o = {{ from = {d0}, to = {d1}, steps = {ds} }}\nn = {{ from = {n0}, to = {n1} }}\npressure = {{ from = {p0}, to = {p1}, steps = {ps} }}\n"
                );
                if let (Some((v, a)), false) = (speed, iso) {
                    s += &format!("[speed]\nmin_velocity = {v}\ninlet_area = {a}\nshortlist = 3\n");
                }
                s
            },
        )
}

/// A valid muscle (thesis n2_D1.9_E1.3: L_y = π n D_o / sin 20°, L_z from D_max − d) with each value sometimes scaled to an absurd one.
fn absurd_muscle() -> impl Strategy<Value = String> {
    let f = || {
        prop_oneof![
            24 => Just(1.0),
            1 => prop::sample::select(vec![0.5, 2.0, 0.1, 10.0, 0.0, -1.0, 1e-9, 1e9]),
        ]
    };
    (prop::collection::vec(f(), 10), prop_oneof![3 => Just(2.0), 1 => 0.5f64..6.0]).prop_map(|(k, turns)| {
        format!(
            "end_diameter_m = {:e}\ncone_generator_m = {:e}\n[braid]\nfibre_length_m = {:e}\nturns = {turns:e}\nband_count = {:e}\nband_width_m = {:e}\nthickness_m = {:e}\nfibre_modulus_pa = 3e9\npoisson_ratio = 0.4\nfriction_static = {:e}\nfriction_dynamic = 0.2\n[bladder]\ndiameter_m = {:e}\nthickness_m = {:e}\nlength_m = {:e}\n[bladder.law]\ncoefficients_kpa = [-3.5, -408.0, 13175.0, -46824.0, 75592.0, -58131.0, 17331.0]\nfit_max_strain = 1.0\n",
            0.013 * k[0],
            0.0207 * k[1],
            0.349 * k[2],
            180.0 * k[3],
            0.00096 * k[4],
            0.000508 * k[5],
            0.2 * k[6],
            0.02 * k[7],
            0.001 * k[8],
            0.33 * k[9],
        )
    })
}

fn absurd_csv() -> impl Strategy<Value = String> {
    let row = (22.0f64..33.0, 0.0f64..300.0, 0.0f64..600.0);
    let poison = prop::option::of((
        0usize..40,
        0usize..3,
        prop::sample::select(vec!["0", "-5", "1e300", "NaN", "", "x", "inf"]),
    ));
    (prop::collection::vec(row, 0..40), poison).prop_map(|(rows, poison)| {
        let mut s = String::from("t_s,length_cm,pressure_kpa,force_n,n,d_o_cm,end_cm\n");
        for (i, (l, p, f)) in rows.into_iter().enumerate() {
            let mut cells = [format!("{l:.3}"), format!("{p:.3}"), format!("{f:.3}")];
            if let Some((r, c, v)) = poison
                && r == i
            {
                cells[c] = v.to_string();
            }
            s += &format!("{},{},2,1.9,1.3\n", i as f64 * 0.1, cells.join(","));
        }
        s
    })
}

/// Run `bpm` with a time bound and return its exit code.
fn code(args: &[&std::ffi::OsStr]) -> i32 {
    let out = bpm()
        .args(args)
        .timeout(std::time::Duration::from_secs(120))
        .output()
        .unwrap();
    out.status.code().unwrap_or_else(|| {
        panic!(
            "bpm {args:?} was killed (a hang or a crash); stderr: {}",
            String::from_utf8_lossy(&out.stderr)
        )
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, .. ProptestConfig::default() })]

    #[test]
    fn commands_answer_absurd_inputs_with_0_2_or_3(
        spec in absurd_spec(),
        muscle in absurd_muscle(),
        csv in absurd_csv(),
    ) {
        let dir = TempDir::new("fuzz");
        let p = |n: &str| dir.0.join(n);
        std::fs::write(p("s.toml"), &spec).unwrap();
        std::fs::write(p("m.toml"), &muscle).unwrap();
        std::fs::write(p("d.csv"), &csv).unwrap();
        let os = |s: &str| std::ffi::OsString::from(s);
        let path = |n: &str| p(n).into_os_string();
        let runs: Vec<Vec<std::ffi::OsString>> = vec![
            vec![os("design"), os("--quiet"), path("s.toml"), os("--out"), path("o1")],
            vec![os("design"), os("--quiet"), path("s.toml"), os("--muscle"), path("m.toml"), os("--out"), path("o2")],
            vec![os("simulate"), os("--quiet"), os("--muscle"), path("m.toml"), os("--supply"), os("200 kPa"), os("--inlet-area"), os("0.01 cm2"), os("--duration"), os("0.5 s"), os("--out"), path("o3")],
            vec![os("validate"), os("--muscle"), path("m.toml"), os("--format"), os("json")],
            vec![os("calibrate"), os("--quiet"), os("--data"), path("d.csv"), os("--fit"), os("friction"), os("--out"), path("c.toml")],
            vec![os("predict"), os("--data"), path("d.csv")],
            vec![os("identify"), os("--data"), path("d.csv"), os("--input"), os("pressure_kpa"), os("--output"), os("force_n"), os("--dt"), os("0.1 s")],
        ];
        for args in &runs {
            let refs: Vec<&std::ffi::OsStr> = args.iter().map(|a| a.as_os_str()).collect();
            let c = code(&refs);
            prop_assert!(
                [0, 2, 3].contains(&c),
                "exit {c} for {args:?}\nspec:\n{spec}\nmuscle:\n{muscle}\ncsv:\n{csv}"
            );
        }
    }
}
