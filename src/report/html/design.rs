//! The page of a design run (`bpm design`, `bpm merge`) and of `bpm chart`: the verdict, the
//! candidate table (ranked, Pareto front, nearest misses), the charts with any row marked on
//! them, the Pareto scatter, the miss counts, the speed results, the spec and the run.

use super::{Column, HtmlReport, Page, PageChart, RowSet, Table, facts_section, num};
use crate::chart::{InlineChart, marks};
use crate::design::{RunInfo, Verdict};
use crate::model::Muscle;
use crate::report::design_md::{q, requirement};
use crate::spec::{Criterion, DesignSpec};
use crate::sweep::speed::SpeedOutcome;
use crate::sweep::{Candidate, MISS_KINDS, Shard, SweepState};
use crate::units::Dimension;
use serde_json::{Value, json};

/// The columns of `candidates.csv`, in its order, with its decimals.
pub const COLUMNS: [Column; 21] = [
    col(
        "rank",
        "rank",
        "",
        Some(0),
        Some(0),
        "rank in the spec's ranking (1 = best)",
    ),
    col(
        "d_o_cm",
        "D_o",
        "cm",
        Some(3),
        Some(4),
        "original braid diameter",
    ),
    col("n", "n", "", None, None, "fibre turns"),
    col(
        "pressure_kpa",
        "p",
        "kPa",
        Some(1),
        Some(2),
        "gauge pressure (charge pressure for isometric)",
    ),
    col(
        "fixture_ratio",
        "d/D_o",
        "",
        Some(2),
        Some(4),
        "end-fixture ratio",
    ),
    col(
        "end_diameter_cm",
        "d",
        "cm",
        Some(3),
        Some(4),
        "end-fixture diameter",
    ),
    col(
        "rest_length_cm",
        "rest L",
        "cm",
        Some(2),
        Some(3),
        "rest length",
    ),
    col(
        "contracted_length_cm",
        "contracted L",
        "cm",
        Some(2),
        Some(3),
        "length at the end of the stroke",
    ),
    col(
        "operating_length_cm",
        "operating L",
        "cm",
        Some(2),
        Some(3),
        "operating length (isometric)",
    ),
    col(
        "stroke_cm",
        "stroke",
        "cm",
        Some(2),
        Some(3),
        "stroke as the criterion judges it",
    ),
    col("force_n", "force", "N", Some(1), Some(2), "judged force"),
    col(
        "force_min_n",
        "force min",
        "N",
        Some(1),
        Some(2),
        "smallest force over the stroke",
    ),
    col(
        "force_max_n",
        "force max",
        "N",
        Some(1),
        Some(2),
        "largest force over the stroke",
    ),
    col(
        "stiffness_kn_per_m",
        "stiffness",
        "kN/m",
        Some(3),
        Some(4),
        "stiffness at constant gas mass",
    ),
    col(
        "max_diameter_cm",
        "max D",
        "cm",
        Some(3),
        Some(4),
        "largest diameter",
    ),
    col(
        "air_per_stroke_l",
        "air/stroke",
        "L",
        Some(3),
        Some(5),
        "free air per stroke",
    ),
    col(
        "score",
        "score",
        "",
        Some(-1),
        Some(-1),
        "the objective's score (lower is better)",
    ),
    col(
        "operating_pressure_kpa",
        "op. p",
        "kPa",
        Some(1),
        Some(2),
        "gauge pressure at the operating point",
    ),
    col(
        "force_margin_pct",
        "margin",
        "%",
        Some(1),
        Some(2),
        "force over the requirement",
    ),
    col(
        "sim_peak_velocity_cm_per_s",
        "peak v (sim)",
        "cm/s",
        Some(2),
        Some(3),
        "simulated peak velocity",
    ),
    col(
        "sim_stroke_time_s",
        "stroke time (sim)",
        "s",
        Some(2),
        Some(3),
        "simulated stroke time",
    ),
];

const fn col(
    key: &'static str,
    label: &'static str,
    unit: &'static str,
    digits: Option<i32>,
    csv: Option<i32>,
    title: &'static str,
) -> Column {
    Column {
        key,
        label,
        unit,
        digits,
        csv,
        title,
    }
}

/// A candidate's row in the units of `candidates.csv` (full precision; the page rounds).
pub fn row(rank: usize, c: &Candidate) -> Vec<Value> {
    let o = |x: Option<f64>, k: f64| x.map_or(Value::Null, |v| num(v * k));
    vec![
        json!(rank),
        num(c.d_o_m * 100.0),
        num(c.turns),
        num(c.pressure_pa / 1e3),
        num(c.fixture_ratio),
        num(c.end_diameter_m * 100.0),
        num(c.rest_length_m * 100.0),
        o(c.contracted_length_m, 100.0),
        o(c.operating_length_m, 100.0),
        o(c.stroke_m, 100.0),
        num(c.force_n),
        o(c.force_min_n, 1.0),
        o(c.force_max_n, 1.0),
        o(c.stiffness_n_per_m, 1e-3),
        num(c.max_diameter_m * 100.0),
        num(c.air_m3 * 1e3),
        num(c.score),
        o(c.operating_pressure_pa, 1e-3),
        num(c.force_margin * 100.0),
        o(c.sim_velocity_m_s, 100.0),
        o(c.sim_stroke_time_s, 1.0),
    ]
}

/// The row sets of the candidate table: ranked (as `candidates.csv`), the Pareto front (as
/// `pareto.csv`) and, when nothing is feasible, the nearest misses.
pub fn candidate_sets<'a>(
    ranked: &'a [Candidate],
    pareto: &'a [Candidate],
    misses: &'a [Candidate],
) -> Vec<(&'static str, &'static str, &'a [Candidate])> {
    let mut sets = vec![
        ("ranked", "ranked candidates", ranked),
        ("pareto", "Pareto front", pareto),
    ];
    if ranked.is_empty() && !misses.is_empty() {
        sets.push(("misses", "nearest misses", misses));
    }
    sets
}

/// The candidate table section.
pub fn candidate_table(sets: &[(&'static str, &'static str, &[Candidate])]) -> Value {
    Table {
        id: "candidates",
        title: "Candidates",
        note: "Click a row to mark it on every chart (Esc clears); click a header to sort; hover a cell for its full value. \
               The download has the columns and decimals of candidates.csv.",
        columns: &COLUMNS,
        sets: sets
            .iter()
            .map(|(name, label, cands)| RowSet {
                name,
                label: (*label).to_string(),
                rows: cands
                    .iter()
                    .enumerate()
                    .map(|(i, c)| row(i + 1, c))
                    .collect(),
            })
            .collect(),
        filters: &[
            ("n", "choice"),
            ("pressure_kpa", "range"),
            ("rest_length_cm", "range"),
        ],
        csv_name: "candidates.csv",
        describe: &[
            "n",
            "d_o_cm",
            "end_diameter_cm",
            "pressure_kpa",
            "rest_length_cm",
            "stroke_cm",
            "operating_length_cm",
            "force_n",
            "air_per_stroke_l",
        ],
    }
    .json()
}

/// The muscle of every row of every set (built once for all charts).
pub fn set_muscles(
    spec: &DesignSpec,
    sets: &[(&'static str, &'static str, &[Candidate])],
) -> Vec<Vec<Option<Muscle>>> {
    sets.iter()
        .map(|(_, _, cands)| cands.iter().map(|c| marks::muscle_of(spec, c)).collect())
        .collect()
}

/// Where every row of every set reads on `chart` (`muscles` from [`set_muscles`]).
pub fn chart_points(
    chart: &InlineChart,
    spec: &DesignSpec,
    sets: &[(&'static str, &'static str, &[Candidate])],
    muscles: &[Vec<Option<Muscle>>],
) -> Value {
    let mut by_set = serde_json::Map::new();
    for ((name, _, cands), ms) in sets.iter().zip(muscles) {
        let rows: Vec<Value> = cands
            .iter()
            .zip(ms)
            .map(|(c, m)| {
                Value::Array(
                    marks::candidate_points(&chart.chart, spec, c, m.as_ref())
                        .into_iter()
                        .map(|p| p.map_or(Value::Null, |(x, y)| json!([x, y])))
                        .collect(),
                )
            })
            .collect();
        by_set.insert((*name).to_string(), Value::Array(rows));
    }
    json!({ "candidates": by_set })
}

/// The spec's facts: requirement, limits, family and the physics choices.
pub fn spec_facts(spec: &DesignSpec) -> Value {
    let lim = &spec.limits;
    let g = &spec.grid;
    let criterion = match spec.criterion {
        Criterion::Thesis => "thesis (force at 30°, stroke 20°–40°, 6.1)".to_string(),
        Criterion::FullStroke { rest_angle } => format!(
            "full stroke from a rest angle of {:.1}°",
            rest_angle.to_degrees()
        ),
    };
    facts_section(
        "spec",
        "Spec, muscle family and physics",
        vec![
            (
                "Requirement",
                vec![
                    ("spec".into(), spec.name.clone()),
                    ("mode".into(), spec.mode.name().into()),
                    ("requirement".into(), requirement(spec)),
                    ("criterion".into(), criterion),
                    (
                        "pressure limit".into(),
                        q(lim.max_pressure_pa, Dimension::Pressure),
                    ),
                    (
                        "length limit".into(),
                        q(lim.max_length_m, Dimension::Length),
                    ),
                    (
                        "diameter limit".into(),
                        q(lim.max_diameter_m, Dimension::Length),
                    ),
                    (
                        "ranking".into(),
                        format!(
                            "{} (lower first; ties by force margin)",
                            spec.objective.name()
                        ),
                    ),
                ],
            ),
            (
                "Muscle family and physics",
                vec![
                    ("muscle family".into(), spec.family.source.clone()),
                    (
                        "force model".into(),
                        "force-based model on the frustum geometry (thesis ch. 5)".into(),
                    ),
                    ("friction".into(), format!("{:?}", spec.force_motion)),
                    (
                        "gas".into(),
                        format!("P_abs·V^n = const, n = {}", spec.polytropic_index),
                    ),
                    (
                        "grid".into(),
                        format!(
                            "{} D_o × {} n × {} pressures × {} d/D_o = {} candidates",
                            g.d_o_m.len(),
                            g.turns.len(),
                            g.pressure_pa.len(),
                            g.fixture_ratio.len(),
                            g.candidates()
                        ),
                    ),
                ],
            ),
        ],
    )
}

/// The verdict section.
fn verdict_section(
    spec: &DesignSpec,
    verdict: &Verdict,
    st: &SweepState,
    speed: &SpeedOutcome,
) -> Value {
    match verdict {
        Verdict::Best(c) => {
            let mut figures = vec![
                ("n", crate::chart::turns(c.turns).replace("n = ", "")),
                ("D_o", q(c.d_o_m, Dimension::Length)),
                ("d (fixture)", q(c.end_diameter_m, Dimension::Length)),
                ("pressure (gauge)", q(c.pressure_pa, Dimension::Pressure)),
                ("rest length", q(c.rest_length_m, Dimension::Length)),
            ];
            if let Some(s) = c.stroke_m {
                figures.push(("stroke", q(s, Dimension::Length)));
            }
            if let Some(l) = c.operating_length_m {
                figures.push(("operating length", q(l, Dimension::Length)));
            }
            figures.push(("force", q(c.force_n, Dimension::Force)));
            if let Some(k) = c.stiffness_n_per_m {
                figures.push(("stiffness", q(k, Dimension::Stiffness)));
            }
            // Judged at a confidence: the band's pessimistic force and stroke, and the margin
            // is theirs.
            if let (Some(level), Some(lo)) = (spec.confidence, c.force_lo_n) {
                let at = format!(" at {:.0} % confidence", level * 100.0);
                figures.push((
                    "force, pessimistic",
                    format!("{}{at}", q(lo, Dimension::Force)),
                ));
                if let Some(s) = c.stroke_lo_m {
                    figures.push((
                        "stroke, pessimistic",
                        format!("{}{at}", q(s, Dimension::Length)),
                    ));
                }
            }
            figures.push(("margin", format!("{:+.1} %", c.force_margin * 100.0)));
            figures.push(("air per stroke", format!("{:.3} L", c.air_m3 * 1e3)));
            figures.push(("largest diameter", q(c.max_diameter_m, Dimension::Length)));
            if let Some(v) = c.sim_velocity_m_s {
                figures.push(("peak velocity (sim)", format!("{:.2} cm/s", v * 100.0)));
            }
            json!({
                "type": "verdict",
                "ok": true,
                "headline": headline(spec, st, speed),
                "figures": figures.into_iter().map(|(k, v)| json!([k, v])).collect::<Vec<_>>(),
                "notes": [verdict.line()],
            })
        }
        v => {
            let notes: Vec<String> = st
                .misses
                .items
                .iter()
                .take(5)
                .map(|c| {
                    format!(
                        "nearest miss: n = {}, D_o = {}, d/D_o = {:.2}, {}: {}",
                        crate::chart::trim(c.turns, 2),
                        q(c.d_o_m, Dimension::Length),
                        c.fixture_ratio,
                        q(c.pressure_pa, Dimension::Pressure),
                        miss_text(c)
                    )
                })
                .collect();
            json!({
                "type": "verdict",
                "ok": false,
                "headline": v.line(),
                "figures": [],
                "notes": notes,
            })
        }
    }
}

fn headline(spec: &DesignSpec, st: &SweepState, speed: &SpeedOutcome) -> String {
    match spec.speed {
        Some(_) => format!(
            "Best of {} feasible candidates ({} of {} simulated on the valve pass the speed requirement): rank 1 of the table",
            speed.feasible_static,
            speed.simulated - speed.misses.len(),
            speed.simulated
        ),
        None => format!(
            "Best of {} feasible candidates: rank 1 of the table",
            st.feasible
        ),
    }
}

/// What a miss falls short of, in the order of [`MISS_KINDS`].
fn miss_text(c: &Candidate) -> String {
    let dims = [
        Dimension::Force,
        Dimension::Length,
        Dimension::Stiffness,
        Dimension::Pressure,
        Dimension::Length,
        Dimension::Length,
    ];
    c.misses
        .values()
        .iter()
        .zip(MISS_KINDS.iter().zip(dims))
        .filter(|(x, _)| **x > 0.0)
        .map(|(x, (kind, d))| format!("{kind} off by {}", q(*x, d)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Everything the page of a design run shows.
pub struct DesignPage<'a> {
    /// The spec.
    pub spec: &'a DesignSpec,
    /// The sweep's state.
    pub state: &'a SweepState,
    /// The ranking after any speed requirement.
    pub speed: &'a SpeedOutcome,
    /// The verdict.
    pub verdict: &'a Verdict,
    /// Run figures (the only values that differ between runs).
    pub info: RunInfo,
    /// The shard, when partial.
    pub partial: Option<Shard>,
    /// The charts as drawn.
    pub charts: &'a [InlineChart],
    /// Charts left out, with the reason.
    pub skipped: &'a [String],
    /// The text of `report.md`.
    pub report_md: &'a str,
}

impl HtmlReport for DesignPage<'_> {
    fn page(&self) -> Page<'_> {
        let (spec, st) = (self.spec, self.state);
        let sets = candidate_sets(&self.speed.ranked, &st.pareto.items, &st.misses.items);
        let mut sections = vec![
            verdict_section(spec, self.verdict, st, self.speed),
            candidate_table(&sets),
            json!({
                "type": "charts",
                "title": "Design charts",
                "note": "Rings: the candidates each chart was drawn for. A selected row is marked in magenta where it reads on each panel; hover a chart to see the nearest row.",
                "skipped": self.skipped,
            }),
            pareto_section(),
            misses_section(st),
        ];
        if let (Some(_), None) = (&spec.speed, self.partial) {
            sections.push(speed_facts(self.speed));
        }
        sections.push(spec_facts(spec));
        sections.push(json!({
            "type": "markdown",
            "id": "report-md",
            "title": "The written report (report.md)",
            "text": self.report_md,
            "open": false,
        }));
        sections.push(json!({
            "type": "code",
            "title": "The spec (TOML)",
            "text": spec.text,
            "open": false,
        }));
        sections.push(run_section(spec, st, self.partial));
        let muscles = set_muscles(spec, &sets);
        let charts = self
            .charts
            .iter()
            .map(|c| PageChart {
                inline: c,
                points: chart_points(c, spec, &sets, &muscles),
                file: Some(format!(
                    "{}/{}.svg",
                    crate::chart::CHART_DIR,
                    c.chart.name()
                )),
            })
            .collect();
        Page {
            kind: "design",
            title: format!("Design report: {}", spec.name),
            subtitle: format!("{} — {}", spec.mode.name(), requirement(spec)),
            sections,
            charts,
            run_rows: run_rows(self.info),
        }
    }
}

/// The Pareto scatter: the front and the ranked candidates, axes chosen in the page.
fn pareto_section() -> Value {
    json!({
        "type": "scatter",
        "id": "pareto",
        "title": "Pareto front",
        "note": "The feasible candidates no other beats on pressure, rest length and air per stroke at once (blue), and the ranked ones (grey). Choose the axes; click a point to select it.",
        "table": "candidates",
        "sets": ["pareto", "ranked"],
        "axes": ["pressure_kpa", "rest_length_cm", "air_per_stroke_l", "force_n", "d_o_cm", "max_diameter_cm", "stroke_cm", "score"],
        "x": "pressure_kpa",
        "y": "air_per_stroke_l",
    })
}

/// The infeasible candidates by the requirement or limit they miss.
fn misses_section(st: &SweepState) -> Value {
    json!({
        "type": "bars",
        "id": "misses",
        "title": "What fell short",
        "note": format!(
            "Of {} evaluated candidates, {} feasible; the infeasible ones by the requirement or limit they miss (one candidate can miss several).",
            st.evaluated, st.feasible
        ),
        "bars": MISS_KINDS.iter().zip(st.miss_counts).map(|(k, n)| json!([k, n])).collect::<Vec<_>>(),
    })
}

/// The speed check's counts and rank 1's simulated velocity and stroke time.
fn speed_facts(sp: &SpeedOutcome) -> Value {
    let mut rows = vec![
        (
            "feasible before the speed check".to_string(),
            sp.feasible_static.to_string(),
        ),
        ("simulated".into(), sp.simulated.to_string()),
        (
            "passed".into(),
            (sp.simulated - sp.misses.len()).to_string(),
        ),
        ("missed".into(), sp.misses.len().to_string()),
        (
            "stopped at the simulation limit".into(),
            sp.stopped_at_limit.to_string(),
        ),
    ];
    if let Some(c) = sp.ranked.first() {
        if let Some(v) = c.sim_velocity_m_s {
            rows.push((
                "rank 1 peak velocity".into(),
                format!("{:.2} cm/s", v * 100.0),
            ));
        }
        if let Some(t) = c.sim_stroke_time_s {
            rows.push(("rank 1 stroke time".into(), format!("{t:.3} s")));
        }
    }
    facts_section("speed", "Speed on the valve", vec![("", rows)])
}

/// The run's counts (the same on every run of the spec; timings are in the run block).
fn run_section(spec: &DesignSpec, st: &SweepState, partial: Option<Shard>) -> Value {
    let mut run = vec![
        (
            "grid candidates".to_string(),
            spec.grid.candidates().to_string(),
        ),
        ("candidates evaluated".into(), st.evaluated.to_string()),
        ("impossible geometry".into(), st.invalid.to_string()),
        ("feasible".into(), st.feasible.to_string()),
        (
            "bpm-design version".into(),
            env!("CARGO_PKG_VERSION").into(),
        ),
    ];
    if let Some(sh) = partial {
        run.push(("shard".into(), format!("{}/{}", sh.index, sh.count)));
    }
    json!({
        "type": "run",
        "title": "Run",
        "rows": run.into_iter().map(|(k, v)| json!([k, v])).collect::<Vec<_>>(),
    })
}

/// The run figures that differ between runs: elapsed time and threads.
pub fn run_rows(info: RunInfo) -> Vec<(String, String)> {
    vec![
        ("elapsed (sweep)".into(), format!("{:.3} s", info.elapsed_s)),
        ("threads".into(), info.threads.to_string()),
    ]
}

/// The page of `bpm chart KIND --spec FILE`: the chart, the candidates it is drawn from, the spec.
pub struct ChartPage<'a> {
    /// The spec.
    pub spec: &'a DesignSpec,
    /// The sweep's state.
    pub state: &'a SweepState,
    /// The chart as drawn.
    pub chart: &'a InlineChart,
    /// The chart's file name in the output folder, if written as SVG.
    pub file: Option<String>,
    /// Run figures.
    pub info: RunInfo,
}

impl HtmlReport for ChartPage<'_> {
    fn page(&self) -> Page<'_> {
        let st = self.state;
        let sets = candidate_sets(&st.top.items, &st.pareto.items, &st.misses.items);
        let sections = vec![
            json!({
                "type": "charts",
                "title": "Chart",
                "note": "A selected row of the table is marked in magenta where it reads on each panel; hover the chart to see the nearest row.",
                "skipped": [],
            }),
            candidate_table(&sets),
            spec_facts(self.spec),
            json!({"type": "code", "title": "The spec (TOML)", "text": self.spec.text, "open": false}),
            json!({
                "type": "run",
                "title": "Run",
                "rows": [
                    ["candidates evaluated", st.evaluated.to_string()],
                    ["feasible", st.feasible.to_string()],
                    ["bpm-design version", env!("CARGO_PKG_VERSION")],
                ],
            }),
        ];
        Page {
            kind: "chart",
            title: self.chart.chart.title().to_string(),
            subtitle: format!(
                "{} chart of {} ({})",
                self.chart.chart.kind().name(),
                self.spec.name,
                requirement(self.spec)
            ),
            sections,
            charts: vec![PageChart {
                inline: self.chart,
                points: chart_points(self.chart, self.spec, &sets, &set_muscles(self.spec, &sets)),
                file: self.file.clone(),
            }],
            run_rows: run_rows(self.info),
        }
    }
}

/// The page of `bpm chart thesis`: the thesis's Figs. 6-1 to 6-5 redrawn.
pub struct FiguresPage<'a> {
    /// The charts as drawn.
    pub charts: &'a [InlineChart],
    /// Whether the SVG files are written beside the page.
    pub svg_files: bool,
}

impl HtmlReport for FiguresPage<'_> {
    fn page(&self) -> Page<'_> {
        Page {
            kind: "chart",
            title: "Thesis Figs. 6-1 to 6-5 redrawn from the models".into(),
            subtitle: "bpm chart thesis: the design charts of thesis chapter 6 with the thesis's own parameters".into(),
            sections: vec![
                json!({"type": "charts", "title": "Figures", "note": "", "skipped": []}),
                json!({
                    "type": "run",
                    "title": "Run",
                    "rows": [["bpm-design version", env!("CARGO_PKG_VERSION")]],
                }),
            ],
            charts: self
                .charts
                .iter()
                .map(|c| PageChart {
                    inline: c,
                    points: json!({}),
                    file: self
                        .svg_files
                        .then(|| format!("{}.svg", c.chart.name())),
                })
                .collect(),
            run_rows: Vec::new(),
        }
    }
}
