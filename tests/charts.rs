//! The design charts: every chart kind for every example spec renders with the bundled font only,
//! the SVG carries the axis titles and one curve per series asked for, the PNG has the right size
//! and is not blank, the thesis figures are pinned by snapshots, and the concentric chart shows
//! the thesis's worked example.

use bpm_design::chart::{
    self, Chart, ChartError, ChartKind, OutputFormat, SERIES_WIDTH, SIZE, charts_for_spec,
    render_one, render_spec, thesis_charts,
};
use bpm_design::spec::{self, DesignSpec};
use bpm_design::sweep::{self, Shard, SweepState};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};
use std::time::Instant;

fn example_specs() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> =
        std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("specs"))
            .expect("specs/")
            .map(|e| e.expect("entry").path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .collect();
    v.sort();
    assert!(v.len() >= 3, "{v:?}");
    v
}

/// Every example spec with its sweep, computed once for all tests (`SweepState` is `Send`, not
/// `Sync`, so it is kept behind a mutex and cloned out).
fn swept() -> Vec<(String, DesignSpec, SweepState)> {
    static CELL: OnceLock<Mutex<Vec<(String, DesignSpec, SweepState)>>> = OnceLock::new();
    let cell = CELL.get_or_init(|| {
        let all = example_specs()
            .into_iter()
            .map(|p| {
                let s = spec::load(&p).expect("example spec is valid");
                let st = sweep::run(&s, Shard::ALL, &|_| {});
                let name = p.file_stem().unwrap().to_string_lossy().into_owned();
                (name, s, st)
            })
            .collect();
        Mutex::new(all)
    });
    cell.lock().expect("not poisoned").clone()
}

fn thesis() -> &'static [Chart] {
    static CELL: OnceLock<Vec<Chart>> = OnceLock::new();
    CELL.get_or_init(|| thesis_charts().expect("thesis figures"))
}

/// The curves of an SVG: polylines of the series stroke width.
fn curve_count(svg: &str) -> usize {
    let marker = format!("stroke-width=\"{SERIES_WIDTH}\"");
    svg.match_indices("<polyline")
        .filter(|(i, _)| {
            let tag = &svg[*i..];
            let end = tag.find('>').unwrap_or(tag.len());
            tag[..end].contains(&marker)
        })
        .count()
}

/// Width and height from a PNG's signature and IHDR chunk.
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert!(bytes.len() > 33, "PNG too short: {} bytes", bytes.len());
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&bytes[12..16], b"IHDR", "first chunk is IHDR");
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    (be(&bytes[16..20]), be(&bytes[20..24]))
}

/// Share of pixels that are not white.
fn ink(rgb: &[u8]) -> f64 {
    let px = rgb
        .chunks_exact(3)
        .filter(|p| p.iter().any(|&c| c < 250))
        .count();
    px as f64 / (rgb.len() / 3) as f64
}

/// The SVG checks every chart must pass.
fn check_svg(c: &Chart, svg: &str) {
    assert!(svg.starts_with("<svg"), "{}: not an SVG", c.name());
    assert!(
        svg.contains(&format!("width=\"{}\"", SIZE.0)),
        "{}",
        c.name()
    );
    assert!(svg.contains("font-family=\"sans-serif\""), "{}", c.name());
    assert!(svg.contains(c.title()), "{}: title missing", c.name());
    for t in c.axis_titles() {
        assert!(
            svg.contains(&format!(">\n{t}\n<")) || svg.contains(&t),
            "{}: axis title {t:?} missing",
            c.name()
        );
    }
    for l in c.series_labels() {
        assert!(svg.contains(&l), "{}: legend entry {l:?} missing", c.name());
    }
    assert!(c.series_count() > 0, "{}: no curves", c.name());
    assert_eq!(
        curve_count(svg),
        c.series_count(),
        "{}: one polyline per curve ({:?})",
        c.name(),
        c.series_labels()
    );
}

#[test]
fn every_chart_kind_renders_for_every_example_spec() {
    for (name, s, st) in &swept() {
        let charts = charts_for_spec(s, st).unwrap_or_else(|e| panic!("{name}: {e}"));
        let kinds: Vec<ChartKind> = charts.iter().map(|c| c.kind()).collect();
        let design = match s.mode {
            spec::Mode::Concentric { .. } => ChartKind::Concentric,
            spec::Mode::Isometric { .. } => ChartKind::Isometric,
        };
        assert_eq!(
            kinds,
            vec![
                design,
                ChartKind::BraidAngle,
                ChartKind::EndFixture,
                ChartKind::Candidate
            ],
            "{name}"
        );
        for c in &charts {
            let svg = c
                .svg()
                .unwrap_or_else(|e| panic!("{name}/{}: {e}", c.name()));
            check_svg(c, &svg);
            let rgb = c.rgb().unwrap();
            assert_eq!(rgb.len(), (SIZE.0 * SIZE.1 * 3) as usize);
            let share = ink(&rgb);
            assert!(
                share > 0.02 && share < 0.6,
                "{name}/{}: {share:.3} of the pixels inked",
                c.name()
            );
        }
    }
}

#[test]
fn render_spec_returns_svg_and_png_files() {
    let all = swept();
    let (name, s, st) = &all[0];
    let files = render_spec(s, st, OutputFormat::Both).unwrap();
    let paths: Vec<&str> = files.iter().map(|(p, _)| p.as_str()).collect();
    assert_eq!(paths.len(), 8, "{name}: {paths:?}");
    for (p, bytes) in &files {
        assert!(p.starts_with("charts/"), "{p}");
        if p.ends_with(".png") {
            assert_eq!(png_size(bytes), SIZE, "{p}");
            assert!(SIZE.0 >= 1600 && SIZE.1 >= 1000);
        } else {
            assert!(p.ends_with(".svg"), "{p}");
            assert!(bytes.starts_with(b"<svg"), "{p}");
        }
    }
    let svg_only = render_spec(s, st, OutputFormat::Svg).unwrap();
    assert!(svg_only.iter().all(|(p, _)| p.ends_with(".svg")) && svg_only.len() == 4);
    let one = render_one(ChartKind::EndFixture, s, st, OutputFormat::Png).unwrap();
    assert_eq!(one.len(), 1);
    assert_eq!(one[0].0, "charts/end-fixture.png");
    assert_eq!(png_size(&one[0].1), SIZE);
}

#[test]
fn a_chart_of_the_other_mode_is_an_error() {
    for (name, s, st) in &swept() {
        let other = match s.mode {
            spec::Mode::Concentric { .. } => ChartKind::Isometric,
            spec::Mode::Isometric { .. } => ChartKind::Concentric,
        };
        let err = render_one(other, s, st, OutputFormat::Svg).unwrap_err();
        assert!(
            matches!(err, ChartError::NotApplicable { .. }),
            "{name}: {err}"
        );
        assert!(err.to_string().contains("needs"), "{err}");
    }
    assert_eq!(ChartKind::parse("braid-angle"), Ok(ChartKind::BraidAngle));
    assert!(
        ChartKind::parse("pie")
            .unwrap_err()
            .contains("valid charts: concentric")
    );
}

#[test]
fn thesis_concentric_chart_shows_the_worked_example() {
    let fig = &thesis()[0];
    assert_eq!(fig.kind(), ChartKind::Concentric);
    // n = 1…6 on the left, 80…280 kPa every 40 kPa on the right.
    assert_eq!(fig.series_count(), 12, "{:?}", fig.series_labels());
    let svg = fig.svg().unwrap();
    check_svg(fig, &svg);
    for t in ["D_o [cm]", "contraction (stroke) [cm]", "force [N]"] {
        assert!(svg.contains(t), "{t}");
    }
    assert!(svg.contains("required stroke 7 cm"));
    assert!(svg.contains("required force 225 N"));
    // The candidate line: n = 3 at 200 kPa near D_o = 1.42 cm.
    let label = svg
        .lines()
        .find(|l| l.contains("n = 3") && l.contains("200 kPa") && l.contains("D_o = "))
        .expect("a candidate label with n = 3 and 200 kPa");
    let d: f64 = label
        .split("D_o = ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|x| x.parse().ok())
        .unwrap_or_else(|| panic!("no D_o in {label:?}"));
    assert!((1.2..=1.65).contains(&d), "D_o = {d} cm in {label:?}");
    println!("Fig. 6-1 candidate: {label}");
}

#[test]
fn thesis_figures_cover_figs_6_1_to_6_5() {
    let names: Vec<&str> = thesis().iter().map(|c| c.name()).collect();
    assert_eq!(
        names,
        [
            "fig-6-1-concentric",
            "fig-6-2-braid-angle-d1.44",
            "fig-6-3-braid-angle-d1.91",
            "fig-6-4-end-fixture",
            "fig-6-5-isometric"
        ]
    );
    for c in thesis() {
        let svg = c.svg().unwrap();
        check_svg(c, &svg);
        let png = c.png().unwrap();
        assert_eq!(png_size(&png), SIZE, "{}", c.name());
        assert!(ink(&c.rgb().unwrap()) > 0.02, "{}", c.name());
    }
    // Figs. 6-2/6-3: five pressures and six n; Fig. 6-4: five pressures and the stroke;
    // Fig. 6-5: force and stiffness for the same set of D_o, which includes the ranked
    // candidate's.
    let counts: Vec<usize> = thesis().iter().map(|c| c.series_count()).collect();
    assert_eq!(&counts[1..4], &[11, 11, 6]);
    assert!(counts[4] >= 12 && counts[4].is_multiple_of(2), "{counts:?}");
    let iso = thesis()[4].svg().unwrap();
    for t in [
        "stiffness [kN/m]",
        "length [cm]",
        "force [N]",
        "required 17 kN/m",
        "required force 425 N",
    ] {
        assert!(iso.contains(t), "{t}");
    }
    let files = chart::thesis_figures(OutputFormat::Svg).unwrap();
    assert_eq!(files[0].0, "charts/fig-6-1-concentric.svg");
}

#[test]
fn thesis_figure_snapshots() {
    for c in thesis() {
        insta::assert_snapshot!(c.name().replace('.', "_"), c.svg().unwrap());
    }
}

#[test]
fn all_charts_of_one_spec_render_quickly() {
    for (name, s, st) in &swept() {
        let t = Instant::now();
        let files = render_spec(s, st, OutputFormat::Both).unwrap();
        let dt = t.elapsed().as_secs_f64();
        println!(
            "{name}: {} files (SVG + PNG, models included) in {dt:.3} s",
            files.len()
        );
        assert!(dt < 5.0, "{name}: {dt:.2} s");
    }
}

/// Writes the thesis figures and every example spec's charts as PNG into /tmp/thesis-charts for
/// looking at them: `cargo test --release --test charts -- --ignored`.
#[test]
#[ignore]
fn write_pngs_for_review() {
    let dir = Path::new("/tmp/thesis-charts");
    std::fs::create_dir_all(dir).unwrap();
    for c in thesis() {
        std::fs::write(dir.join(format!("{}.png", c.name())), c.png().unwrap()).unwrap();
        std::fs::write(dir.join(format!("{}.svg", c.name())), c.svg().unwrap()).unwrap();
    }
    for (name, s, st) in &swept() {
        for c in charts_for_spec(s, st).unwrap() {
            std::fs::write(
                dir.join(format!("{name}-{}.png", c.name())),
                c.png().unwrap(),
            )
            .unwrap();
        }
    }
}
