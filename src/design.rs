//! A design run from a validated spec to its output files, and the merge of sharded runs.
//!
//! Everything is rendered in memory first; the caller then writes the folder whole with
//! [`crate::output::write_result`], so a run leaves its complete result or nothing.
//!
//! The outputs are byte-identical for the same spec on any thread count, except `elapsed_s` and
//! `threads` in `summary.json` and in the run block of `report.html` (`<script id="bpm-run">`),
//! which report the run itself.

use crate::report::{design_csv, design_json, design_md};
use crate::spec::DesignSpec;
use crate::sweep::{self, Candidate, Shard, SweepState, eval};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

pub use design_json::RunInfo;

/// The name of the machine-readable state a run leaves for `bpm merge`.
pub const STATE_FILE: &str = "sweep-state.json";

/// Where a spec came from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SpecSource {
    /// The file as the user named it (for messages and reports).
    pub file: String,
    /// What identifies it for the output-folder rules: its canonical path, or `built-in …`.
    pub id: String,
    /// Folder that the spec's relative paths resolve against.
    pub base: PathBuf,
}

impl SpecSource {
    /// The owner of a result folder of this spec (`shard` when partial).
    pub fn owner(id: &str, shard: Shard) -> crate::output::Owner {
        let result = if shard == Shard::ALL {
            format!("spec {id}")
        } else {
            format!("spec {id}, shard {}/{}", shard.index, shard.count)
        };
        crate::output::Owner::new("design", result)
    }
}

impl SpecSource {
    /// The source of a spec file `path`: named as given, identified by its canonical path, its
    /// relative paths resolved against its folder.
    pub fn of_path(path: &std::path::Path) -> SpecSource {
        let base = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        SpecSource {
            file: path.display().to_string(),
            id: crate::output::canonical(path).display().to_string(),
            base,
        }
    }
}

/// A spec read and validated, with where it came from and the files it reads.
#[derive(Clone, Debug)]
pub struct LoadedSpec {
    /// The validated spec (its family replaced by the override muscle, if one was given).
    pub spec: DesignSpec,
    /// Where it came from.
    pub source: SpecSource,
    /// The files it reads: the spec file, its muscle file, the override muscle (for the rule
    /// that no output is an input).
    pub inputs: Vec<PathBuf>,
}

/// Why a spec could not be loaded: its own error (file, line, column) or its muscle file's.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The spec does not parse or validate.
    #[error(transparent)]
    Spec(#[from] crate::spec::SpecError),
    /// The override muscle file cannot be used.
    #[error(transparent)]
    Muscle(#[from] crate::muscle_file::MuscleFileError),
}

/// Parse and validate spec `text` from `source` (read from the file `path`, if any); with
/// `muscle`, a muscle TOML whose family replaces the spec's `design.muscle` (`bpm design
/// --muscle`).
pub fn load_spec(
    text: &str,
    source: SpecSource,
    path: Option<&std::path::Path>,
    muscle: Option<&std::path::Path>,
) -> Result<LoadedSpec, LoadError> {
    let mut spec = crate::spec::parse(&source.file, text, &source.base)?;
    let mut inputs: Vec<PathBuf> = path.into_iter().map(PathBuf::from).collect();
    if let Some(p) = muscle {
        let m = crate::muscle_file::load(p)?;
        spec.family = crate::spec::MuscleFamily::from_muscle(p.display().to_string(), m);
        inputs.push(p.to_path_buf());
    } else if spec.family.source != "doumit-pet" {
        inputs.push(PathBuf::from(&spec.family.source));
    }
    Ok(LoadedSpec {
        spec,
        source,
        inputs,
    })
}

/// A sweep refused up front: its estimated run time is beyond [`sweep::MAX_RUN_SECONDS`].
#[derive(Debug, thiserror::Error)]
#[error(
    "{file}: the sweep of {candidates} candidates would take about {} on {threads} threads (measured on {sampled_cells} of its cells); \
     the limit of one run is {}. Split it with --shard K/{shards} (and `bpm merge`), or coarsen [sweep]",
    crate::units::format_si(*.seconds, crate::units::Dimension::Time),
    crate::units::format_si(*.limit_s, crate::units::Dimension::Time)
)]
pub struct TooLong {
    /// The spec file.
    pub file: String,
    /// Candidates of the run.
    pub candidates: u64,
    /// Estimated wall time, s.
    pub seconds: f64,
    /// Threads of the pool it was estimated on.
    pub threads: usize,
    /// Cells timed for the estimate.
    pub sampled_cells: u64,
    /// The limit of one run, s.
    pub limit_s: f64,
    /// Shards that would bring each run within the limit (at least 2).
    pub shards: f64,
}

/// The speed search refused up front: its simulations would take beyond
/// [`sweep::MAX_RUN_SECONDS`].
#[derive(Debug, thiserror::Error)]
#[error(
    "{file}: the speed search could simulate up to {} candidates (the short-list of {}, then batches twice as large until `top` pass), \
     at about {} each (about {:.0} integration steps: the [speed] lift lasts {}, with the valve's inlet_area of {}), \
     so about {} on {threads} threads with the sweep (the short-list alone about {}); the limit of one run is {}. \
     Bring it down with a larger [speed] inlet_area (e.g. \"0.02 cm2\"), a shorter max_stroke_time, or a coarser [sweep]",
    .speed.simulations,
    .speed.shortlist,
    crate::units::format_si(.speed.per_simulation_s, crate::units::Dimension::Time),
    .speed.steps,
    crate::units::format_si(*.lift_s, crate::units::Dimension::Time),
    crate::units::format_si(*.inlet_area_m2, crate::units::Dimension::Area),
    crate::units::format_si(*.seconds, crate::units::Dimension::Time),
    crate::units::format_si(.speed.shortlist_s, crate::units::Dimension::Time),
    crate::units::format_si(*.limit_s, crate::units::Dimension::Time)
)]
pub struct SpeedTooLong {
    /// The spec file.
    pub file: String,
    /// The estimate of the search.
    pub speed: sweep::speed::SpeedEstimate,
    /// How long each simulated lift lasts, s.
    pub lift_s: f64,
    /// The valve's inlet area, m² (physical).
    pub inlet_area_m2: f64,
    /// Threads of the pool it was estimated on.
    pub threads: usize,
    /// Estimated wall time of the sweep and the search, s.
    pub seconds: f64,
    /// The limit of one run, s.
    pub limit_s: f64,
}

/// The run-time estimate of a sweep with `plan`, or [`TooLong`] when it is beyond
/// [`sweep::MAX_RUN_SECONDS`] on the current thread pool (the speed search is checked after the
/// sweep, by [`check_speed_time`]).
pub fn check_run_time(
    plan: &sweep::Plan,
    shard: Shard,
    file: &str,
) -> Result<sweep::Estimate, TooLong> {
    let est = sweep::estimate_with(plan, shard);
    let limit = sweep::MAX_RUN_SECONDS;
    if est.seconds > limit {
        return Err(TooLong {
            file: file.to_string(),
            candidates: est.candidates,
            seconds: est.seconds,
            threads: rayon::current_num_threads(),
            sampled_cells: est.sampled_cells,
            limit_s: limit,
            shards: (est.seconds / limit).ceil().max(2.0),
        });
    }
    Ok(est)
}

/// Refuse the speed search of a swept state before its first batch when its simulations
/// ([`sweep::speed::estimate`]) with the sweep's `sweep_s` would take beyond
/// [`sweep::MAX_RUN_SECONDS`].
pub fn check_speed_time(
    spec: &DesignSpec,
    state: &sweep::SweepState,
    sweep_s: f64,
    file: &str,
) -> Result<Option<sweep::speed::SpeedEstimate>, SpeedTooLong> {
    let (Some(speed), Some(sp)) = (sweep::speed::estimate(spec, state), &spec.speed) else {
        return Ok(None);
    };
    let limit = sweep::MAX_RUN_SECONDS;
    let total = sweep_s + speed.seconds;
    if total > limit {
        return Err(SpeedTooLong {
            file: file.to_string(),
            speed,
            lift_s: sp.max_stroke_time_s.map_or(10.0, |t| (3.0 * t).max(2.0)),
            inlet_area_m2: sp.inlet_area_m2,
            threads: rayon::current_num_threads(),
            seconds: total,
            limit_s: limit,
        });
    }
    Ok(Some(speed))
}

/// Why a run gave no result.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// Its speed search was refused before the first batch (bad input: exit 2).
    #[error(transparent)]
    SpeedTooLong(#[from] SpeedTooLong),
    /// Drawing the charts failed.
    #[error(transparent)]
    Chart(#[from] crate::chart::ChartError),
}

/// What a (sharded) run leaves for the merge: the spec and the full-precision sweep state.
#[derive(Debug, Serialize, Deserialize)]
pub struct StateFile {
    /// Spec file (as given).
    pub spec_file: String,
    /// What identifies the spec for the output-folder rules (its canonical path, or
    /// `built-in …`).
    #[serde(default)]
    pub spec_id: String,
    /// Folder that the spec's relative paths resolve against.
    pub spec_base: PathBuf,
    /// The spec text.
    pub spec_text: String,
    /// Which slice this is.
    pub shard: Shard,
    /// The muscle family the candidates were built from (a `--muscle` may override the spec's),
    /// whole: a merge builds exactly the muscles the shards built.
    pub family: crate::model::family::MuscleFamily,
    /// The state.
    pub state: SweepState,
}

/// What a run found: the one line `bpm design` prints, and whether its exit code says so.
#[derive(Clone, Debug, PartialEq)]
pub enum Verdict {
    /// The best candidate (after any speed requirement).
    Best(Box<Candidate>),
    /// Nothing meets every requirement and limit: the reason, with the nearest miss.
    Infeasible(String),
    /// A shard of the grid: how many feasible candidates it holds. The verdict comes with
    /// `bpm merge`.
    Partial {
        /// Which slice.
        shard: Shard,
        /// Feasible candidates in it.
        feasible: u64,
    },
}

impl Verdict {
    /// One line for a terminal or a batch log: the best design's figures or the verdict.
    pub fn line(&self) -> String {
        match self {
            Verdict::Best(c) => format!(
                "best: n = {}, D_o = {:.3} cm, d = {:.3} cm, {:.1} kPa, rest length {:.2} cm, force {:.1} N{}, score {:.6e}",
                c.turns,
                c.d_o_m * 100.0,
                c.end_diameter_m * 100.0,
                c.pressure_pa / 1e3,
                c.rest_length_m * 100.0,
                c.force_n,
                // Judged at a confidence: the band's pessimistic force and stroke.
                c.force_lo_n
                    .zip(c.stroke_lo_m)
                    .map_or(String::new(), |(f, s)| format!(
                        " (pessimistic {f:.1} N over {:.2} cm)",
                        s * 100.0
                    )),
                c.score
            ),
            Verdict::Infeasible(why) => format!("no feasible design: {why}"),
            Verdict::Partial { shard, feasible } => format!(
                "partial result (shard {}/{}): {feasible} feasible candidates in this slice; merge all {} shards with `bpm merge` for the verdict",
                shard.index, shard.count, shard.count
            ),
        }
    }
}

/// The rendered files of a run and its verdict.
#[derive(Debug)]
pub struct Rendered {
    /// (path relative to the output folder, contents). Charts go to `charts/`.
    pub files: Vec<(String, Vec<u8>)>,
    /// What the run found.
    pub verdict: Verdict,
    /// The ranked candidates of `candidates.csv` (after any speed requirement), full precision.
    pub candidates: Vec<Candidate>,
    /// The Pareto front of `pareto.csv`, full precision.
    pub pareto: Vec<Candidate>,
    /// The nearest infeasible candidates (the report's "nearest misses"), full precision.
    pub misses: Vec<Candidate>,
}

/// Render every output file of a run. A shard's outputs say they are partial, and the speed
/// requirement (which needs the merged ranking) is judged only on a whole grid; `progress`
/// receives a line per batch of the speed search.
pub fn render(
    spec: &DesignSpec,
    info: RunInfo,
    state_file: &StateFile,
    progress: &dyn Fn(&str),
) -> Result<Rendered, crate::chart::ChartError> {
    let st = &state_file.state;
    let partial = (state_file.shard != Shard::ALL).then_some(state_file.shard);
    let (nearest, speed) = match partial {
        Some(_) => (None, sweep::speed::static_ranking(spec, st)),
        None => (
            nearest_miss(spec, st),
            sweep::speed::search(spec, st, progress),
        ),
    };
    let ranked = &speed.ranked;
    let verdict = verdict_of(partial, st, &speed, nearest.as_deref());
    let verdict_text = match &verdict {
        Verdict::Best(_) => None,
        v => Some(v.line()),
    };
    // The charts show the same ranking as candidates.csv (after any speed filter).
    let mut shown = st.clone();
    shown.top.items = ranked.clone();
    // The page and the reports are rendered here while the pool draws the PNGs.
    let (charts, _, _, (report_md, html)) = crate::chart::render_spec_alongside(
        spec,
        &shown,
        crate::chart::OutputFormat::Both,
        |inline, skipped| {
            let report_md =
                design_md::render(spec, st, &speed, nearest.as_deref(), partial, skipped);
            let html = crate::report::html::render(&crate::report::html::design::DesignPage {
                spec,
                state: st,
                speed: &speed,
                verdict: &verdict,
                info,
                partial,
                charts: inline,
                skipped,
                report_md: &report_md,
            });
            (report_md, html)
        },
    )?;
    let mut files = vec![
        ("candidates.csv".to_string(), design_csv::render(ranked)),
        (
            "pareto.csv".to_string(),
            design_csv::render(&st.pareto.items),
        ),
        ("report.md".to_string(), report_md),
        (crate::report::html::FILE.to_string(), html),
        (
            "summary.json".to_string(),
            design_json::summary(spec, st, &speed, info, verdict_text.as_deref(), partial),
        ),
        (
            STATE_FILE.to_string(),
            serde_json::to_string(state_file).expect("state serialises") + "\n",
        ),
    ];
    files.extend(muscle_files(spec, ranked));
    let mut files: Vec<(String, Vec<u8>)> = files
        .into_iter()
        .map(|(p, t)| (p, t.into_bytes()))
        .collect();
    files.extend(charts);
    Ok(Rendered {
        files,
        verdict,
        candidates: speed.ranked.clone(),
        pareto: st.pareto.items.clone(),
        misses: st.misses.items.clone(),
    })
}

/// The one-sentence verdict of a whole grid with nothing feasible: its nearest miss (with, for a
/// full-stroke spec, the stroke over which it still delivers the force); `None` when a candidate
/// is feasible.
fn nearest_miss(spec: &DesignSpec, st: &SweepState) -> Option<String> {
    let achievable = st
        .misses
        .items
        .first()
        .and_then(|c| eval::achievable_stroke(spec, c));
    design_md::nearest_sentence(spec, st, achievable)
}

/// A run's verdict: partial for a shard, else its best candidate, else why nothing is feasible
/// (the nearest miss's sentence, else the speed requirement's).
fn verdict_of(
    partial: Option<Shard>,
    st: &SweepState,
    speed: &sweep::speed::SpeedOutcome,
    nearest: Option<&str>,
) -> Verdict {
    match (partial, speed.ranked.first()) {
        (Some(shard), _) => Verdict::Partial {
            shard,
            feasible: st.feasible,
        },
        (None, Some(best)) => Verdict::Best(Box::new(best.clone())),
        (None, None) => Verdict::Infeasible(
            nearest
                .map(str::to_string)
                .or_else(|| design_md::speed_verdict(speed))
                .unwrap_or_else(|| "no candidate meets every requirement".into()),
        ),
    }
}

/// The `muscles/` files of a run: each ranked candidate as a muscle TOML (`rank-K.toml`), and
/// with `[output] export` its simulator models and `exports.txt` (their fit errors).
fn muscle_files(spec: &DesignSpec, ranked: &[Candidate]) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut export_lines: Vec<String> = Vec::new();
    for (i, c) in ranked.iter().enumerate() {
        let Ok(m) = spec.family.build(c.turns, c.d_o_m, c.end_diameter_m) else {
            continue;
        };
        let header = format!(
            "bpm-design candidate rank {} for \"{}\"\nn = {}, D_o = {:.4} cm, d = {:.4} cm, operating pressure {:.2} kPa (gauge)\nSI values; the unit is in each key's name.",
            i + 1,
            spec.name,
            c.turns,
            c.d_o_m * 100.0,
            c.end_diameter_m * 100.0,
            c.pressure_pa / 1e3
        );
        out.push((
            format!("muscles/rank-{}.toml", i + 1),
            crate::muscle_file::to_toml(&m, &header),
        ));
        if !spec.export.is_empty() {
            // The candidate's simulator models (`[output] export`), up to the spec's pressure
            // limit (the thesis's when the spec sets none).
            let limit = if spec.limits.max_pressure_pa.is_finite() {
                spec.limits.max_pressure_pa
            } else {
                crate::export::THESIS_PRESSURE_LIMIT_PA
            };
            let (exported, lines) = crate::export::for_candidate(
                &m,
                &format!("rank-{}", i + 1),
                &spec.export,
                limit,
                spec.force_motion,
            );
            for (suffix, bytes) in exported {
                out.push((
                    format!("muscles/rank-{}{suffix}", i + 1),
                    String::from_utf8(bytes).expect("exports are text"),
                ));
            }
            export_lines.extend(lines);
        }
    }
    if !spec.export.is_empty() {
        out.push((
            "muscles/exports.txt".to_string(),
            export_lines.join("\n") + "\n",
        ));
    }
    out
}

/// Run a spec's sweep (or one shard of it) and render its outputs.
pub fn run(
    spec: &DesignSpec,
    source: &SpecSource,
    shard: Shard,
    progress: &(dyn Fn(u64) + Sync),
    speed_progress: &dyn Fn(&str),
) -> Result<Rendered, RunError> {
    run_with_plan(
        &sweep::Plan::new(spec),
        source,
        shard,
        progress,
        speed_progress,
    )
}

/// [`run`] with the sweep's plan already built (for the run-time estimate).
pub fn run_with_plan(
    plan: &sweep::Plan,
    source: &SpecSource,
    shard: Shard,
    progress: &(dyn Fn(u64) + Sync),
    speed_progress: &dyn Fn(&str),
) -> Result<Rendered, RunError> {
    let spec = plan.spec();
    let t0 = std::time::Instant::now();
    let st = sweep::run_plan(plan, shard, progress);
    let info = RunInfo {
        // The sweep with its plan.
        elapsed_s: plan.build_seconds + t0.elapsed().as_secs_f64(),
        threads: rayon::current_num_threads(),
    };
    if shard == Shard::ALL
        && let Some(est) = check_speed_time(spec, &st, info.elapsed_s, &source.file)?
        && est.seconds > 10.0
    {
        speed_progress(&format!(
            "the speed search may simulate up to {} candidates, about {} at most",
            est.simulations,
            crate::units::format_si(est.seconds, crate::units::Dimension::Time)
        ));
    }
    let state_file = StateFile {
        spec_file: source.file.clone(),
        spec_id: source.id.clone(),
        spec_base: source.base.clone(),
        spec_text: spec.text.clone(),
        shard,
        family: spec.family.clone(),
        state: st,
    };
    Ok(render(spec, info, &state_file, speed_progress)?)
}

/// Why shard outputs cannot be merged.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// A folder has no readable state file.
    #[error(
        "{dir}: no readable {STATE_FILE} ({reason}); merge takes the output folders of `bpm design --shard`"
    )]
    Unreadable {
        /// Folder.
        dir: String,
        /// Reason.
        reason: String,
    },
    /// The shards do not belong together.
    #[error("{0}")]
    Mismatch(String),
    /// The stored spec no longer validates.
    #[error(transparent)]
    Spec(#[from] crate::spec::SpecError),
    /// Drawing the charts failed.
    #[error(transparent)]
    Chart(#[from] crate::chart::ChartError),
}

/// Merge the state files of shard folders into the outputs of one unsharded run.
pub fn merge(dirs: &[PathBuf], progress: &dyn Fn(&str)) -> Result<Merged, MergeError> {
    let mut parts: Vec<StateFile> = Vec::new();
    for d in dirs {
        let path = d.join(STATE_FILE);
        let text = crate::input::read_text(&path, crate::input::Kind::State).map_err(|e| {
            MergeError::Unreadable {
                dir: d.display().to_string(),
                reason: e,
            }
        })?;
        let sf: StateFile = serde_json::from_str(&text).map_err(|e| MergeError::Unreadable {
            dir: d.display().to_string(),
            reason: e.to_string(),
        })?;
        parts.push(sf);
    }
    let Some(first) = parts.first() else {
        return Err(MergeError::Mismatch("no folders to merge".into()));
    };
    let count = first.shard.count;
    for p in &parts {
        if p.spec_text != first.spec_text {
            return Err(MergeError::Mismatch(format!(
                "{} and {} come from different specs",
                first.spec_file, p.spec_file
            )));
        }
        if p.family != first.family {
            return Err(MergeError::Mismatch(format!(
                "{} and {} were built from different muscles ({} and {})",
                first.spec_file, p.spec_file, first.family.source, p.family.source
            )));
        }
        if p.shard.count != count {
            return Err(MergeError::Mismatch(format!(
                "shards of {} and {} slices cannot be merged",
                count, p.shard.count
            )));
        }
    }
    let mut seen: Vec<u64> = parts.iter().map(|p| p.shard.index).collect();
    seen.sort_unstable();
    let expected: Vec<u64> = (1..=count).collect();
    if seen != expected {
        return Err(MergeError::Mismatch(format!(
            "need each of the shards 1..={count} exactly once, got {seen:?}"
        )));
    }
    let mut spec = crate::spec::parse(&first.spec_file, &first.spec_text, &first.spec_base)?;
    spec.family = first.family.clone();
    let (spec_file, spec_base, spec_id) = (
        first.spec_file.clone(),
        first.spec_base.clone(),
        first.spec_id.clone(),
    );
    let t0 = std::time::Instant::now();
    let mut parts = parts.into_iter();
    let mut state = parts.next().map(|p| p.state).unwrap_or_default();
    for p in parts {
        state = state.merge(p.state);
    }
    let sf = StateFile {
        spec_file,
        spec_id: spec_id.clone(),
        spec_base,
        spec_text: spec.text.clone(),
        shard: Shard::ALL,
        family: spec.family.clone(),
        state,
    };
    let info = RunInfo {
        elapsed_s: t0.elapsed().as_secs_f64(),
        threads: rayon::current_num_threads(),
    };
    Ok(Merged {
        rendered: render(&spec, info, &sf, progress)?,
        owner: SpecSource::owner(&spec_id, Shard::ALL),
        spec_name: spec.name.clone(),
    })
}

/// The merged outputs, and whose result they are (the same as an unsharded run of the spec).
#[derive(Debug)]
pub struct Merged {
    /// Files and verdict.
    pub rendered: Rendered,
    /// The owner for the output folder.
    pub owner: crate::output::Owner,
    /// The spec's name.
    pub spec_name: String,
}
