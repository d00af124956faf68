//! The fast sweep of issue 11 against the direct evaluation it replaced (`sweep::reference`,
//! the old per-cell code: range scan and Brent's method in every full-stroke cell, a range scan
//! in every isometric stiffness): the same results, and shards of equal size.
//!
//! - Thesis criterion and isometric mode: the same numbers, bit for bit (the whole sweep state:
//!   counts, miss counts, top list, nearest misses, Pareto front, every field at full precision).
//! - Full-stroke criterion: the end angle comes from Newton's method instead of Brent's (whose
//!   tolerance is 10⁻¹³ rad), so the numbers may differ in the last bits. The counts and the
//!   members of every list must be the same, every float field of every kept candidate within the
//!   tolerance of its unit ([`tolerance`]: lengths 10⁻¹² m, forces 10⁻⁹ N, air 10⁻¹⁵ m³, pressures
//!   10⁻⁶ Pa, relative margins and shortfalls 10⁻¹¹), and candidates.csv byte for byte.

mod common;

use bpm_design::report::design_csv;
use bpm_design::spec::{self, DesignSpec};
use bpm_design::sweep::{self, Candidate, Shard, SweepState, reference};
use std::path::Path;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The tolerance of the full-stroke comparison for a field (named as in the candidate's JSON),
/// absolute, SI. The end angles agree to Brent's 10⁻¹³ rad; through dL/dθ and dF/dθ that moves
/// lengths by about 10⁻¹⁴ m and forces by about 10⁻¹⁰ N (observed at most 4·10⁻¹⁶ m and 2·10⁻¹¹ N).
fn tolerance(field: &str, value: f64) -> f64 {
    let name = field.rsplit('.').next().unwrap();
    if name.ends_with("_m3") {
        1e-15
    } else if name.ends_with("_m") {
        1e-12
    } else if name.ends_with("_n") || name == "force_n" {
        1e-9
    } else if name.ends_with("_pa") {
        1e-6
    } else if name == "score" {
        // Air (m³) for the benchmark's objective; relative otherwise.
        1e-15_f64.max(1e-11 * value.abs())
    } else {
        // Margins, shortfalls and other ratios.
        1e-11
    }
}

fn spec_file(name: &str) -> String {
    std::fs::read_to_string(Path::new(ROOT).join(name)).unwrap()
}

fn parse(text: &str) -> DesignSpec {
    spec::parse("test.toml", text, Path::new(ROOT)).unwrap()
}

fn state_json(st: &SweepState) -> String {
    serde_json::to_string(st).unwrap()
}

/// Replace the `[sweep]` line starting with `key` in a spec.
fn with(text: &str, key: &str, line: &str) -> String {
    let mut out: Vec<String> = text
        .lines()
        .filter(|l| !l.starts_with(&format!("{key} ")))
        .map(String::from)
        .collect();
    let at = out.iter().position(|l| l.trim() == "[sweep]").unwrap() + 1;
    out.insert(at, line.to_string());
    out.join("\n")
}

fn assert_bit_identical(text: &str, what: &str) {
    let s = parse(text);
    let fast = sweep::run(&s, Shard::ALL, &|_| {});
    let direct = reference::run(&s, Shard::ALL);
    assert!(
        fast.evaluated + fast.invalid > 0,
        "{what}: the grid is empty"
    );
    assert_eq!(state_json(&fast), state_json(&direct), "{what}");
}

#[test]
fn thesis_criterion_is_bit_identical_to_the_direct_evaluation() {
    let base = spec_file("specs/thesis-concentric.toml");
    assert_bit_identical(&base, "thesis-concentric.toml");
    // Every objective, limits that bind, and fixtures from well inside to far outside the braid.
    let limited = base.replace(
        "max_pressure = \"280 kPa\"",
        "max_pressure = \"200 kPa\"\nmax_length = \"35 cm\"\nmax_diameter = \"3 cm\"",
    );
    for objective in ["\"pressure\"", "\"length\"", "\"diameter\"", "\"margin\""] {
        let t = limited.replace("\"air_per_stroke\"", objective);
        assert_bit_identical(&t, objective);
    }
    let weights = limited.replace(
        "objective = \"air_per_stroke\"",
        "weights = { air_per_stroke = 1.0, pressure = 0.5, margin = 2.0 }",
    );
    assert_bit_identical(&weights, "weights");
    let wide = with(
        &base,
        "fixture_ratio",
        "fixture_ratio = { from = 0.2, to = 3.0, steps = 15 }",
    );
    assert_bit_identical(&wide, "fixture ratios 0.2…3.0");
    // A pressure axis that is not ascending (the Pareto shortcut does not apply).
    let listed = with(
        &base,
        "pressure",
        "pressure = [\"250 kPa\", \"1 kPa\", \"120 kPa\", \"80 kPa\", \"200 kPa\"]",
    );
    assert_bit_identical(&listed, "listed pressures");
}

#[test]
fn isometric_sweep_is_bit_identical_to_the_direct_evaluation() {
    let base = spec_file("specs/thesis-isometric.toml");
    assert_bit_identical(&base, "thesis-isometric.toml");
    let wide = with(&base, "n", "n = { from = 1, to = 3 }");
    let wide = with(
        &wide,
        "pressure",
        "pressure = { from = \"60 kPa\", to = \"200 kPa\", steps = 4 }",
    );
    let wide = with(
        &wide,
        "d_o",
        "d_o = { from = \"0.5 cm\", to = \"3 cm\", steps = 11 }",
    );
    let wide = with(
        &wide,
        "fixture_ratio",
        "fixture_ratio = { from = 0.3, to = 2.5, steps = 7 }",
    );
    // Operating angles out to the edges of the reachable range (the direct evaluation's own
    // range decides those cells) and a polytropic gas.
    let wide = with(
        &wide,
        "operating_angle",
        "operating_angle = [\"12.0001 deg\", \"20 deg\", \"35 deg\", \"77.9999 deg\"]",
    )
    .replace("polytropic_index = 1.0", "polytropic_index = 1.3");
    assert_bit_identical(&wide, "wide isometric grid");
}

/// Every float of two candidates within the tolerance; the indices equal.
fn close(a: &Candidate, b: &Candidate) -> Result<(), String> {
    let (x, y) = (
        serde_json::to_value(a).unwrap(),
        serde_json::to_value(b).unwrap(),
    );
    fn walk(path: &str, x: &serde_json::Value, y: &serde_json::Value) -> Result<(), String> {
        use serde_json::Value::*;
        match (x, y) {
            (Object(p), Object(q)) => {
                for (k, v) in p {
                    walk(&format!("{path}.{k}"), v, &q[k])?;
                }
                Ok(())
            }
            (Number(p), Number(q)) if p.is_f64() || q.is_f64() => {
                let (p, q) = (p.as_f64().unwrap(), q.as_f64().unwrap());
                if (p - q).abs() <= tolerance(path, q) {
                    Ok(())
                } else {
                    Err(format!("{path}: {p} against {q}"))
                }
            }
            _ if x == y => Ok(()),
            _ => Err(format!("{path}: {x} against {y}")),
        }
    }
    walk(&format!("candidate {}", b.index), &x, &y)
}

fn assert_close_states(fast: &SweepState, direct: &SweepState, what: &str) {
    assert_eq!(
        (
            fast.evaluated,
            fast.invalid,
            fast.feasible,
            fast.miss_counts
        ),
        (
            direct.evaluated,
            direct.invalid,
            direct.feasible,
            direct.miss_counts
        ),
        "{what}: counts"
    );
    assert_eq!(
        fast.invalid_reason, direct.invalid_reason,
        "{what}: invalid reason"
    );
    for (list, a, b) in [
        ("top", &fast.top.items, &direct.top.items),
        ("misses", &fast.misses.items, &direct.misses.items),
        ("pareto", &fast.pareto.items, &direct.pareto.items),
    ] {
        let ia: Vec<u64> = a.iter().map(|c| c.index).collect();
        let ib: Vec<u64> = b.iter().map(|c| c.index).collect();
        assert_eq!(ia, ib, "{what}: {list} members");
        for (x, y) in a.iter().zip(b) {
            if let Err(e) = close(x, y) {
                panic!("{what}: {list}: {e}");
            }
        }
    }
    assert_eq!(
        design_csv::render(&fast.top.items),
        design_csv::render(&direct.top.items),
        "{what}: candidates.csv"
    );
}

#[test]
fn full_stroke_agrees_with_the_direct_evaluation_within_the_tolerance() {
    let arm = spec_file("specs/arm-prosthesis.toml");
    let bench = spec_file("benches/specs/full-stroke-6.6m.toml");
    let small = with(
        &bench,
        "d_o",
        "d_o = { from = \"0.5 cm\", to = \"2.5 cm\", steps = 41 }",
    );
    let small = with(
        &small,
        "pressure",
        "pressure = { from = \"80 kPa\", to = \"280 kPa\", steps = 11 }",
    );
    // Strokes the short braids cannot give (their stroke ends at the shortest reachable length),
    // wide fixtures, another rest angle.
    let long = small.replace("stroke = \"7 cm\"", "stroke = \"15 cm\"");
    let wide = with(
        &small,
        "fixture_ratio",
        "fixture_ratio = { from = 0.2, to = 3.0, steps = 15 }",
    );
    let rest = small.replace(
        "criterion = \"full-stroke\"",
        "criterion = \"full-stroke\"\nrest_angle = \"24 deg\"",
    );
    for (what, text) in [
        ("arm-prosthesis.toml", arm),
        ("bench grid, smaller", small),
        ("15 cm stroke", long),
        ("fixture ratios 0.2…3.0", wide),
        ("rest at 24°", rest),
    ] {
        let s = parse(&text);
        let fast = sweep::run(&s, Shard::ALL, &|_| {});
        let direct = reference::run(&s, Shard::ALL);
        assert!(fast.feasible > 0 || what == "15 cm stroke", "{what}");
        assert_close_states(&fast, &direct, what);
    }
}

#[test]
fn the_full_stroke_comparison_can_fail() {
    // The comparison itself: a difference above the tolerance is caught, one below it is not.
    let s = parse(&spec_file("specs/arm-prosthesis.toml"));
    let st = reference::run(&s, Shard::ALL);
    let c = st.top.items[0].clone();
    let mut d = c.clone();
    d.contracted_length_m = d.contracted_length_m.map(|l| l + 1e-9);
    assert!(close(&d, &c).is_err());
    let mut e = c.clone();
    e.force_n += 1e-10;
    assert!(close(&e, &c).is_ok());
    let mut other = st.clone();
    other.top.items.swap(0, 1);
    let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        assert_close_states(&other, &st, "swapped")
    }));
    assert!(caught.is_err());
}

/// Shard sizes in candidates (evaluated + invalid) and their merge.
fn shards(text: &str, count: u64) -> (Vec<u64>, SweepState) {
    let s = parse(text);
    let parts: Vec<SweepState> = (1..=count)
        .map(|index| sweep::run(&s, Shard { index, count }, &|_| {}))
        .collect();
    let sizes = parts.iter().map(|p| p.evaluated + p.invalid).collect();
    let merged = parts.into_iter().reduce(SweepState::merge).unwrap();
    (sizes, merged)
}

#[test]
fn shards_are_equal_to_one_cell_and_merge_to_the_whole() {
    let conc = spec_file("specs/thesis-concentric.toml");
    // The grid of the issue: 95 904 candidates = 2 × 1 332 × 36, a little more than one block of
    // 65 536, so block-wise shards gave 65 536, 30 368 and 0.
    let issue = with(
        &conc,
        "d_o",
        "d_o = { from = \"0.5 cm\", to = \"2.5 cm\", steps = 1332 }",
    );
    let issue = with(&issue, "n", "n = { from = 2, to = 3 }");
    let issue = with(
        &issue,
        "pressure",
        "pressure = { from = \"80 kPa\", to = \"280 kPa\", steps = 36 }",
    );
    let issue = with(&issue, "fixture_ratio", "fixture_ratio = 0.6");
    let iso = spec_file("specs/thesis-isometric.toml");
    let arm = spec_file("specs/arm-prosthesis.toml");
    for (what, text) in [
        ("95 904 candidates", issue.as_str()),
        ("thesis-concentric.toml", conc.as_str()),
        ("thesis-isometric.toml", iso.as_str()),
        ("arm-prosthesis.toml", arm.as_str()),
    ] {
        let s = parse(text);
        let per_cell = s.grid.pressure_pa.len() as u64;
        if what.starts_with("95") {
            assert_eq!(s.grid.candidates(), 95_904);
        }
        let whole = sweep::run(&s, Shard::ALL, &|_| {});
        for count in [2, 3, 7] {
            let (sizes, merged) = shards(text, count);
            let (lo, hi) = (sizes.iter().min().unwrap(), sizes.iter().max().unwrap());
            assert!(
                hi - lo <= per_cell,
                "{what}, {count} shards: {sizes:?} differ by more than one cell ({per_cell})"
            );
            assert_eq!(sizes.iter().sum::<u64>(), s.grid.candidates(), "{what}");
            assert_eq!(
                state_json(&merged),
                state_json(&whole),
                "{what}, {count} shards"
            );
        }
    }
}

#[test]
fn shard_cells_cover_the_grid_once() {
    let s = parse(&spec_file("specs/thesis-concentric.toml"));
    let cells = s.grid.cells();
    for count in [1, 2, 3, 5, 8, cells - 1, cells, cells + 3] {
        let mut next = 0;
        for index in 1..=count {
            let r = sweep::shard_cells(&s, Shard { index, count });
            assert_eq!(
                r.start, next,
                "{count} shards: gap or overlap at shard {index}"
            );
            assert!(r.end - r.start <= cells.div_ceil(count));
            next = r.end;
        }
        assert_eq!(next, cells, "{count} shards");
    }
}

#[test]
fn a_familys_range_is_every_cells_own() {
    // The plan finds the reachable braid angles once per (n, d/D_o); every cell's own range
    // (frustum_angle_range, the scan of the direct evaluation) starts at the family's within
    // the margin the fast path relies on, and ends at the cell's upper edge exactly.
    use bpm_design::model::geometry::{Frustum, frustum_angle_range, jamming_angles};
    let text = with(
        &spec_file("benches/specs/full-stroke-6.6m.toml"),
        "d_o",
        "d_o = { from = \"0.5 cm\", to = \"2.5 cm\", steps = 23 }",
    );
    let text = with(
        &text,
        "fixture_ratio",
        "fixture_ratio = { from = 0.2, to = 3.0, steps = 15 }",
    );
    let s = parse(&text);
    let plan = sweep::Plan::new(&s);
    let mut checked = 0;
    for cell in 0..s.grid.cells() {
        let (n, d_o, r) = s.grid.cell(cell);
        let Ok(m) = s.family.build(n, d_o, r * d_o) else {
            continue;
        };
        let (Some(fam), Ok((lo, hi))) = (plan.family(cell), frustum_angle_range(&m)) else {
            continue;
        };
        assert!(
            (fam.lo - lo).abs() < sweep::plan::EDGE_MARGIN,
            "cell {cell}: lo"
        );
        assert!(
            (fam.hi - hi).abs() < sweep::plan::EDGE_MARGIN,
            "cell {cell}: hi"
        );
        let jam = jamming_angles(&m.braid).unwrap();
        let edge = sweep::Plan::cell_upper_edge(fam, &Frustum::new(&m), jam);
        assert_eq!(edge, Some(hi), "cell {cell}: upper edge");
        checked += 1;
    }
    assert!(checked > 1000, "{checked} cells checked");
}

/// The spec at `path` with its muscle replaced by a file of the n3_D0.9_E1.3_B2.0 prototype,
/// whose 2.0 cm bladder is wider than its 0.9 cm braid (folded at every state), written into a
/// temporary folder (kept alive by the returned guard).
fn with_folded_muscle(path: &str, tag: &str) -> (common::TempDir, String) {
    let dir = common::TempDir::new(tag);
    let template = bpm_design::model::Muscle::doumit_pet(3.0, 0.009, 0.013, 0.020).unwrap();
    let file = dir.0.join("d09.toml");
    let toml = bpm_design::muscle_file::to_toml(&template, "n3_D0.9_E1.3_B2.0");
    std::fs::write(&file, toml).unwrap();
    let text = spec_file(path).replace(
        "muscle = \"doumit-pet\"",
        &format!("muscle = {:?}", file.to_str().unwrap()),
    );
    (dir, text)
}

/// A family whose bladder is wider than its braid (the thesis's 2.0 cm bladder in the 0.9 cm
/// braid, B = 2.2 D_o) is compressed over the stroke (`model::bladder::Inflation`): the fast path
/// carries that compression as the direct evaluation does, bit for bit with the thesis criterion
/// and within the tolerance at full stroke, and a kept candidate's force is the muscle's force
/// after inflation at rest, below its isometric force at the same shape.
#[test]
fn a_folded_bladder_is_compressed_alike_in_both_evaluations() {
    use bpm_design::model::bladder::Inflation;
    use bpm_design::model::force::ForceBased;
    use bpm_design::model::geometry;
    let (_dir, thesis) = with_folded_muscle("specs/thesis-concentric.toml", "folded-family");
    let thesis = thesis
        .replace("force = \"225 N\"", "force = \"40 N\"")
        .replace("stroke = \"7 cm\"", "stroke = \"3 cm\"");
    assert_bit_identical(&thesis, "folded bladder, thesis criterion");
    let s = parse(&thesis);
    let fast = sweep::run(&s, Shard::ALL, &|_| {});
    let c = fast.top.items.first().expect("a feasible design");
    let m = s
        .family
        .build(c.turns, c.d_o_m, c.fixture_ratio * c.d_o_m)
        .unwrap();
    let rest = geometry::frustum_shape(&m, 20f64.to_radians()).unwrap();
    let mid = geometry::frustum_shape(&m, 30f64.to_radians()).unwrap();
    let after = ForceBased::prepare_after(&m, mid, &Inflation::new(&m, rest.length_m));
    let motion = s.force_motion;
    assert_eq!(c.force_n, after.force(c.pressure_pa, motion));
    let isometric = ForceBased::prepare(&m, mid).force(c.pressure_pa, motion);
    assert!(isometric - c.force_n > 1.0, "{} vs {isometric}", c.force_n);
    let full = thesis.replace("criterion = \"thesis\"", "criterion = \"full-stroke\"");
    let s = parse(&full);
    let fast = sweep::run(&s, Shard::ALL, &|_| {});
    let direct = reference::run(&s, Shard::ALL);
    assert!(fast.feasible > 0, "full stroke: nothing feasible");
    assert_close_states(&fast, &direct, "folded bladder, full stroke");
}

/// The folded bladder of an isometric design, charged at 35° and moved sealed to operating
/// angles beyond it, is compressed from the charge length in both evaluations alike, and a kept
/// candidate's force is below the force of the same muscle inflated where it is held.
#[test]
fn a_sealed_folded_bladder_is_compressed_alike_in_both_evaluations() {
    use bpm_design::model::bladder::Inflation;
    use bpm_design::model::force::ForceBased;
    use bpm_design::model::geometry;
    let (_dir, text) = with_folded_muscle("specs/thesis-isometric.toml", "folded-sealed");
    let text = text
        .replace("force = \"425 N\"", "force = \"20 N\"")
        .replace("stiffness = \"17 kN/m\"", "stiffness = \"3 kN/m\"")
        .replace(
            "stiffness_tolerance = \"10 %\"",
            "stiffness_tolerance = \"90 %\"",
        );
    let text = with(
        &text,
        "operating_angle",
        "operating_angle = { from = \"36 deg\", to = \"44 deg\", steps = 9 }",
    );
    let text = with(
        &text,
        "pressure",
        "pressure = [\"100 kPa\", \"150 kPa\", \"200 kPa\"]",
    );
    let text = with(&text, "n", "n = 3");
    assert_bit_identical(&text, "folded bladder, sealed");
    let s = parse(&text);
    let fast = sweep::run(&s, Shard::ALL, &|_| {});
    let c = fast
        .top
        .items
        .first()
        .or(fast.misses.items.first())
        .expect("a candidate");
    let m = s
        .family
        .build(c.turns, c.d_o_m, c.fixture_ratio * c.d_o_m)
        .unwrap();
    let charge = geometry::frustum_shape(&m, 35f64.to_radians()).unwrap();
    let l = c.operating_length_m.unwrap();
    let op =
        geometry::frustum_shape(&m, geometry::frustum_angle_at_length(&m, l).unwrap()).unwrap();
    let p = c.operating_pressure_pa.unwrap();
    let after = ForceBased::prepare_after(&m, op, &Inflation::new(&m, charge.length_m));
    let f = after.force(p, s.force_motion);
    let held = ForceBased::prepare(&m, op).force(p, s.force_motion);
    assert!(
        (f - c.force_n).abs() <= 1e-6 * c.force_n.abs(),
        "{f} vs {}",
        c.force_n
    );
    assert!(held - c.force_n > 0.1, "{} vs {held}", c.force_n);
}

/// `[requirement] confidence` judges force and stroke on the band's pessimistic side in both
/// evaluations alike: the thesis criterion bit for bit, the full-stroke criterion (whose judged
/// end lies the stroke band's width beyond the required end) within the tolerance.
#[test]
fn a_confident_design_is_judged_alike_in_both_evaluations() {
    let confident =
        |text: &str| text.replace("[requirement]", "[requirement]\nconfidence = \"90 %\"");
    let thesis = confident(&spec_file("specs/thesis-concentric.toml"));
    assert_bit_identical(&thesis, "thesis-concentric.toml at 90 %");
    let arm = confident(&spec_file("specs/arm-prosthesis.toml"));
    let s = parse(&arm);
    let fast = sweep::run(&s, Shard::ALL, &|_| {});
    let direct = reference::run(&s, Shard::ALL);
    assert!(fast.feasible > 0);
    assert_close_states(&fast, &direct, "arm-prosthesis.toml at 90 %");
    // Fewer candidates meet the requirement on the pessimistic side than on the central one.
    let central = sweep::run(
        &parse(&spec_file("specs/arm-prosthesis.toml")),
        Shard::ALL,
        &|_| {},
    );
    assert!(
        fast.feasible < central.feasible,
        "{} vs {}",
        fast.feasible,
        central.feasible
    );
}
