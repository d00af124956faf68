//! `candidates.csv` and `pareto.csv`: one row per candidate in display units, fixed decimals so
//! that the files are byte-identical across runs. Empty cells where a column does not apply.

use crate::sweep::Candidate;
use std::fmt::Write;

/// The header line (without newline).
pub const HEADER: &str = "rank,d_o_cm,n,pressure_kpa,fixture_ratio,end_diameter_cm,rest_length_cm,\
contracted_length_cm,operating_length_cm,stroke_cm,force_n,force_min_n,force_max_n,\
stiffness_kn_per_m,max_diameter_cm,air_per_stroke_l,score,operating_pressure_kpa,force_margin_pct,\
sim_peak_velocity_cm_per_s,sim_stroke_time_s";

fn opt(x: Option<f64>, scale: f64, digits: usize) -> String {
    x.map_or_else(String::new, |v| format!("{:.digits$}", v * scale))
}

/// The columns a design with `[requirement] confidence` adds after [`HEADER`]: the band's
/// pessimistic force and stroke, which the candidates were judged by.
pub const CONFIDENCE_COLUMNS: &str = ",force_lo_n,stroke_lo_cm";

/// Candidates as CSV, ranked from 1 (with [`CONFIDENCE_COLUMNS`] when they were judged at a
/// confidence).
pub fn render(cands: &[Candidate]) -> String {
    let confident = cands.iter().any(|c| c.force_lo_n.is_some());
    let mut out = String::from(HEADER);
    if confident {
        out.push_str(CONFIDENCE_COLUMNS);
    }
    out.push('\n');
    for (i, c) in cands.iter().enumerate() {
        let _ = writeln!(
            out,
            "{},{:.4},{},{:.2},{:.4},{:.4},{:.3},{},{},{},{:.2},{},{},{},{:.4},{:.5},{:.6e},{},{:.2},{},{}",
            i + 1,
            c.d_o_m * 100.0,
            c.turns,
            c.pressure_pa / 1e3,
            c.fixture_ratio,
            c.end_diameter_m * 100.0,
            c.rest_length_m * 100.0,
            opt(c.contracted_length_m, 100.0, 3),
            opt(c.operating_length_m, 100.0, 3),
            opt(c.stroke_m, 100.0, 3),
            c.force_n,
            opt(c.force_min_n, 1.0, 2),
            opt(c.force_max_n, 1.0, 2),
            opt(c.stiffness_n_per_m, 1e-3, 4),
            c.max_diameter_m * 100.0,
            c.air_m3 * 1e3,
            c.score,
            opt(c.operating_pressure_pa, 1e-3, 2),
            c.force_margin * 100.0,
            opt(c.sim_velocity_m_s, 100.0, 3),
            opt(c.sim_stroke_time_s, 1.0, 3),
        );
        if confident {
            out.pop();
            let _ = writeln!(
                out,
                ",{},{}",
                opt(c.force_lo_n, 1.0, 2),
                opt(c.stroke_lo_m, 100.0, 3)
            );
        }
    }
    out
}
