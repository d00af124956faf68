//! `--format table`: measured against every model per row, with errors, then the summary;
//! in the spirit of the thesis's Table A-5.

use super::{ValidationFormat, error_pct};
use crate::validate::{RowResult, Validation};
use std::fmt::Write;

/// Text-table renderer.
pub struct TableFormat;

fn cell_of<'a>(r: &'a RowResult, name: &str) -> &'a str {
    r.row
        .cells
        .iter()
        .find(|(k, _)| k == name)
        .map_or("", |(_, v)| v.as_str())
}

fn section(
    out: &mut String,
    title: &str,
    rows: &[RowResult],
    conds: &[(&str, &str)],
    unit: &str,
    digits: usize,
) {
    let Some(first) = rows.first() else { return };
    let _ = writeln!(out, "{title}");
    let mut head = format!("{:>4}  {:<22}", "row", "prototype");
    for (label, _) in conds {
        let _ = write!(head, " {label:>9}");
    }
    // Which turns the row's muscle used: as built from its deflated length, or the code's.
    let built = rows.iter().any(|r| r.as_built_turns.is_some());
    if built {
        let _ = write!(head, " {:>8}", "n built");
    }
    let _ = write!(head, " {:>10}", format!("meas. {unit}"));
    for (id, _) in &first.predictions {
        let _ = write!(head, " {:>21}", id.as_str());
    }
    let _ = writeln!(out, "{head}");
    for r in rows {
        let mut line = format!("{:>4}  {:<22}", r.row.row, r.prototype);
        for (_, col) in conds {
            let _ = write!(line, " {:>9}", cell_of(r, col));
        }
        let meas = r
            .measured
            .map(|m| format!("{m:.digits$}"))
            .unwrap_or_else(|| "-".into());
        if built {
            let n = r
                .as_built_turns
                .map_or_else(|| "nominal".into(), |n| format!("{n:.3}"));
            let _ = write!(line, " {n:>8}");
        }
        let _ = write!(line, " {meas:>10}");
        for (_, p) in &r.predictions {
            let s = match p {
                Ok(x) => match r.measured.and_then(|m| error_pct(*x, m)) {
                    Some(e) => format!("{x:.digits$} ({e:+.0}%)"),
                    None => format!("{x:.digits$}"),
                },
                Err(_) => "n/a".into(),
            };
            let _ = write!(line, " {s:>21}");
        }
        let _ = writeln!(out, "{line}");
        for (id, p) in &r.predictions {
            if let Err(e) = p {
                let _ = writeln!(out, "      {id}: {e}");
            }
        }
    }
    let _ = writeln!(out);
}

fn opt(x: Option<f64>, digits: usize) -> String {
    x.map_or_else(|| "-".into(), |x| format!("{x:.digits$}"))
}

impl ValidationFormat for TableFormat {
    fn render(&self, v: &Validation) -> String {
        let mut out = String::new();
        if let Some(src) = &v.isometric_source {
            let title = format!("Isometric force, N ({src})");
            section(
                &mut out,
                &title,
                &v.isometric,
                &[("L cm", "length_cm"), ("P kPa", "pressure_kpa")],
                "N",
                1,
            );
        }
        if let Some(src) = &v.concentric_source {
            let title = format!("Contraction under a hanging mass, cm ({src})");
            let conds = [
                ("L0 cm", "deflated_length_cm"),
                ("P kPa", "supply_kpa"),
                ("m kg", "mass_kg"),
            ];
            section(&mut out, &title, &v.concentric, &conds, "cm", 2);
        }
        summary(v, &mut out);
        if let Some(b) = &v.band {
            band(b, &mut out);
        }
        per_prototype(v, &mut out);
        if let Some(cv) = &v.cross_validation {
            cross_validation(cv, &mut out);
        }
        if let Some(f) = &v.floor {
            floor(f, &mut out);
        }
        out
    }
}

/// Every model's aggregate figures, a line each.
fn summary(v: &Validation, out: &mut String) {
    let _ = writeln!(out, "Summary");
    let _ = writeln!(
        out,
        "{:<21} {:>9} {:>13} {:>16} {:>14} {:>7}",
        "model", "iso MAPE%", "iso range%", "better than CH%", "conc. MAE cm", "failed"
    );
    for (id, s) in &v.summary {
        let _ = writeln!(
            out,
            "{:<21} {:>9} {:>13} {:>16} {:>14} {:>7}",
            id.as_str(),
            opt(s.isometric_mape_pct, 1),
            opt(s.isometric_range_pct, 1),
            opt(s.isometric_better_than_chou_hannaford_pct, 0),
            opt(s.concentric_mae_cm, 2),
            s.failed_rows
        );
    }
}

/// The `--band` coverage of every model, in sample and held out, beside the error figures.
fn band(b: &crate::validate::band::BandReport, out: &mut String) {
    let cov = |c: &Option<crate::validate::band::Coverage>, unit: &str| {
        c.as_ref().map_or_else(
            || "-".to_string(),
            |c| {
                let pct = c
                    .median_half_width_pct
                    .map_or(String::new(), |p| format!(" ({p:.1} %)"));
                format!(
                    "{:.1} % of {} (median ±{:.2} {unit}{pct})",
                    c.coverage_pct, c.rows, c.median_half_width
                )
            },
        )
    };
    let _ = writeln!(
        out,
        "\nBand {:.0} %: share of rows whose measurement lies inside its band (in sample: the law \
         fitted to every row; held out: fitted without the row's prototype, with --cv prototype)",
        100.0 * b.level
    );
    for (id, iso, con) in &b.models {
        let _ = writeln!(
            out,
            "{:<21} isometric  in sample {}",
            id.as_str(),
            cov(&iso.coverage, "N")
        );
        if iso.held_out.is_some() {
            let _ = writeln!(
                out,
                "{:<21} isometric  held out  {}",
                "",
                cov(&iso.held_out, "N")
            );
        }
        let _ = writeln!(
            out,
            "{:<21} concentric in sample {}",
            "",
            cov(&con.coverage, "cm")
        );
        if con.held_out.is_some() {
            let _ = writeln!(
                out,
                "{:<21} concentric held out  {}",
                "",
                cov(&con.held_out, "cm")
            );
        }
    }
}

/// Every model's figures per prototype, next to the thesis's own.
fn per_prototype(v: &Validation, out: &mut String) {
    let _ = writeln!(
        out,
        "\nPer prototype (thesis: its model's ramp RMS over 0–207 kPa × √3, the end-point equivalent \
         of an error that grows with pressure)"
    );
    let _ = writeln!(
        out,
        "{:<21} {:<22} {:>8} {:>9} {:>14} {:>7} {:>12} {:>11}",
        "model",
        "prototype",
        "RMS N",
        "% of max",
        "thesis ramp/end",
        "better",
        "conc. bias cm",
        "conc. MAE"
    );
    for (id, list) in &v.per_prototype {
        for p in list {
            let thesis = match (p.thesis_ramp_rms_n, p.thesis_end_point_rms_n) {
                (Some(a), Some(b)) => format!("{a:.1}/{b:.1}"),
                _ => "-".into(),
            };
            let better = p
                .better_than_thesis
                .map_or("-", |b| if b { "yes" } else { "no" });
            let _ = writeln!(
                out,
                "{:<21} {:<22} {:>8} {:>9} {:>14} {:>7} {:>12} {:>11}",
                id.as_str(),
                p.prototype,
                opt(p.force_rms_n, 1),
                opt(p.force_rms_pct_of_max, 1),
                thesis,
                better,
                opt(p.contraction_bias_cm, 2),
                opt(p.contraction_mae_cm, 2)
            );
        }
    }
}

/// The `--floor` section: what the rows leave to any model of the state.
fn floor(f: &crate::validate::floor::Floor, out: &mut String) {
    let _ = writeln!(
        out,
        "\nFloor: the error no model of the state can go below (rows of one braid, fixture, bladder and pressure at the same L/L_y, or under the same load, measured differently)"
    );
    match &f.isometric {
        None => out.push_str("isometric: no two rows share a state\n"),
        Some(iso) => isometric_floor(iso, out),
    }
    match &f.concentric {
        None => out.push_str("concentric: no two rows share a load case\n"),
        Some(con) => concentric_floor(con, out),
    }
    if !f.recorded_state.is_empty() {
        recorded_state(&f.recorded_state, out);
    }
    if !f.ends.is_empty() {
        end_offsets(&f.ends, out);
    }
}

/// What the rows ask of an end effect: one line per force level or load case, then the range per
/// test and muscle.
fn end_offsets(lines: &[crate::validate::ends::EndOffset], out: &mut String) {
    let _ = writeln!(
        out,
        "ends: L = a·n + b fitted over prototypes that differ only in n, at one force (isometric) or under one load (concentric); a model of the state has b = 0"
    );
    let _ = writeln!(
        out,
        "{:<11} {:<14} {:>6} {:>8}  {:<7} {:>11} {:>17}",
        "test", "muscle", "P kPa", "load", "turns", "b meas. cm", "b force-based cm"
    );
    let cm = |b: Option<f64>| b.map_or("-".to_string(), |b| format!("{b:+.2}"));
    for l in lines {
        let load = match (l.force_n, l.mass_kg) {
            (Some(f), _) => format!("{f:.0} N"),
            (None, Some(m)) => format!("{m} kg"),
            (None, None) => String::new(),
        };
        let turns: Vec<String> = l.turns.iter().map(|n| n.to_string()).collect();
        let _ = writeln!(
            out,
            "{:<11} {:<14} {:>6} {:>8}  {:<7} {:>11} {:>17}",
            l.test,
            l.muscle,
            l.pressure_kpa,
            load,
            turns.join(","),
            cm(Some(l.measured_b_cm)),
            cm(l.force_based_b_cm)
        );
    }
    for (test, muscle, (lo, hi), model) in crate::validate::ends::ranges(lines) {
        let model = model.map_or(String::new(), |(a, b)| {
            format!(" (force-based {a:+.2} … {b:+.2} cm)")
        });
        let _ = writeln!(out, "{test} {muscle}: b {lo:+.2} … {hi:+.2} cm{model}");
    }
}

fn isometric_floor(iso: &crate::validate::floor::IsometricFloor, out: &mut String) {
    let rows = iso.per_prototype.iter().map(|p| {
        let figures = format!("{:>9.1} {:>9.1}", p.rms_n, p.rms_pct_of_max);
        (p.prototype.as_str(), p.rows, p.replicate_rows, figures)
    });
    floor_table(
        out,
        &format!(
            "isometric: {} groups of replicate rows; at the least-squares split (every other row fitted exactly):",
            iso.groups
        ),
        ["RMS N", "% of max"],
        rows,
    );
    let _ = writeln!(
        out,
        "isometric MAPE at least {:.1} % over {} rows; every prototype's RMS within {:.1} % of its largest force at best",
        iso.mape_floor_pct, iso.rows, iso.minimax_rms_pct_of_max
    );
}

fn concentric_floor(con: &crate::validate::floor::ConcentricFloor, out: &mut String) {
    let rows = con.per_prototype.iter().map(|p| {
        let figures = format!("{:>+9.2} {:>9.2}", p.bias_cm, p.mae_cm);
        (p.prototype.as_str(), p.rows, p.replicate_rows, figures)
    });
    floor_table(
        out,
        &format!(
            "concentric: {} load cases with more than one prototype; at the least-squares split:",
            con.groups
        ),
        ["bias cm", "MAE cm"],
        rows,
    );
    let _ = writeln!(
        out,
        "contraction MAE at least {:.2} cm over {} rows; every prototype's mean bias within ±{:.2} cm at best",
        con.mae_floor_cm, con.rows, con.minimax_abs_bias_cm
    );
}

/// A floor table: its heading, then one line per prototype (name, rows, replicate rows and the
/// two figures, already formatted to 9 + 1 + 9 characters) under `figures`' two headers.
fn floor_table<'a>(
    out: &mut String,
    heading: &str,
    figures: [&str; 2],
    rows: impl Iterator<Item = (&'a str, usize, usize, String)>,
) {
    let _ = writeln!(out, "{heading}");
    let _ = writeln!(
        out,
        "{:<22} {:>5} {:>11} {:>9} {:>9}",
        "prototype", "rows", "replicates", figures[0], figures[1]
    );
    for (name, n, replicates, values) in rows {
        let _ = writeln!(out, "{name:<22} {n:>5} {replicates:>11} {values}");
    }
}

fn recorded_state(checks: &[crate::validate::floor::StateCheck], out: &mut String) {
    let _ = writeln!(
        out,
        "recorded state: Chou–Hannaford (no parameter) at the row's L, end-point error over the thesis's CH ramp RMS"
    );
    let _ = writeln!(
        out,
        "{:>4}  {:<22} {:>7} {:>10} {:>10} {:>7}",
        "row", "prototype", "L cm", "CH err N", "thesis N", "ratio"
    );
    for s in checks {
        let _ = writeln!(
            out,
            "{:>4}  {:<22} {:>7.1} {:>10.1} {:>10.1} {:>7.2}",
            s.row,
            s.prototype,
            s.length_cm,
            s.chou_hannaford_error_n,
            s.thesis_chou_hannaford_rms_n,
            s.ratio
        );
    }
}

fn cross_validation(cv: &crate::validate::cv::CrossValidation, out: &mut String) {
    let names: Vec<&str> = cv.fitted.iter().map(|p| p.name()).collect();
    let _ = writeln!(
        out,
        "\nLeave one prototype out (force-based; {} fitted by calibrate on the other prototypes' isometric rows, then the held-out one predicted)",
        names.join(", ")
    );
    let _ = writeln!(
        out,
        "{:<22} {:<34} {:>9} {:>9} {:>12} {:>11}   {:>9} {:>12}",
        "held out",
        "fitted without it",
        "RMS N",
        "% of max",
        "conc. bias cm",
        "conc. MAE",
        "default %",
        "default bias"
    );
    for fold in &cv.folds {
        let fitted: Vec<String> = fold
            .values
            .iter()
            .map(|p| format!("{}={}", p.param, p.param.display(p.value)))
            .collect();
        let (h, d) = (&fold.held_out, &fold.default);
        let _ = writeln!(
            out,
            "{:<22} {:<34} {:>9} {:>9} {:>12} {:>11}   {:>9} {:>12}",
            fold.prototype,
            fitted.join(", "),
            opt(h.force_rms_n, 1),
            opt(h.force_rms_pct_of_max, 1),
            opt(h.contraction_bias_cm, 2),
            opt(h.contraction_mae_cm, 2),
            opt(d.force_rms_pct_of_max, 1),
            opt(d.contraction_bias_cm, 2)
        );
    }
    let _ = writeln!(
        out,
        "held out, all rows: iso MAPE {} % (default {} %), iso range {} % ({} %), conc. MAE {} cm ({} cm)",
        opt(cv.held_out.isometric_mape_pct, 1),
        opt(cv.default.isometric_mape_pct, 1),
        opt(cv.held_out.isometric_range_pct, 1),
        opt(cv.default.isometric_range_pct, 1),
        opt(cv.held_out.concentric_mae_cm, 2),
        opt(cv.default.concentric_mae_cm, 2)
    );
}
