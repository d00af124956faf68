//! A design run from a validated spec to its output files, and the merge of sharded runs.
//!
//! Everything is rendered in memory first; only then are the files written, each to a temporary
//! name in the target folder and renamed into place. A failure before the writes leaves nothing;
//! a rename is atomic, so no file is ever half-written.
//!
//! The outputs are byte-identical for the same spec on any thread count, except `elapsed_s` and
//! `threads` in `summary.json`, which report the run itself.

use crate::report::{design_csv, design_json, design_md};
use crate::spec::DesignSpec;
use crate::sweep::{self, Shard, SweepState, eval};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

pub use design_json::RunInfo;

/// The name of the machine-readable state a run leaves for `bpm merge`.
pub const STATE_FILE: &str = "sweep-state.json";

/// What a (sharded) run leaves for the merge: the spec and the full-precision sweep state.
#[derive(Debug, Serialize, Deserialize)]
pub struct StateFile {
    /// Spec file (as given).
    pub spec_file: String,
    /// Folder that the spec's relative paths resolve against.
    pub spec_base: PathBuf,
    /// The spec text.
    pub spec_text: String,
    /// Which slice this is.
    pub shard: Shard,
    /// The muscle family the candidates were built from (a `--muscle` may override the spec's).
    pub family_source: String,
    /// Its template muscle.
    pub family: crate::model::Muscle,
    /// The state.
    pub state: SweepState,
}

/// Render every output file of a run: (relative path, contents). Charts go to `charts/`.
pub fn render(
    spec: &DesignSpec,
    info: RunInfo,
    state_file: &StateFile,
) -> Result<Vec<(String, Vec<u8>)>, crate::chart::ChartError> {
    let st = &state_file.state;
    let achievable = st
        .misses
        .items
        .first()
        .and_then(|c| eval::achievable_stroke(spec, c));
    let nearest = design_md::nearest_sentence(spec, st, achievable);
    let speed = sweep::speed::apply(spec, &st.top.items);
    let ranked = &speed.ranked;
    let mut files = vec![
        ("candidates.csv".to_string(), design_csv::render(ranked)),
        (
            "pareto.csv".to_string(),
            design_csv::render(&st.pareto.items),
        ),
        (
            "report.md".to_string(),
            design_md::render(spec, st, &speed, nearest.as_deref()),
        ),
        (
            "summary.json".to_string(),
            design_json::summary(spec, st, ranked, info, nearest.as_deref()),
        ),
        (
            STATE_FILE.to_string(),
            serde_json::to_string(state_file).expect("state serialises") + "\n",
        ),
    ];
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
        files.push((
            format!("muscles/rank-{}.toml", i + 1),
            crate::muscle_file::to_toml(&m, &header),
        ));
    }
    let mut files: Vec<(String, Vec<u8>)> = files
        .into_iter()
        .map(|(p, t)| (p, t.into_bytes()))
        .collect();
    // The charts show the same ranking as candidates.csv (after any speed filter).
    let mut shown = st.clone();
    shown.top.items = ranked.clone();
    files.extend(crate::chart::render_spec(
        spec,
        &shown,
        crate::chart::OutputFormat::Both,
    )?);
    Ok(files)
}

/// Write `files` under `dir`, each atomically (temporary file, then rename).
pub fn write_all(dir: &Path, files: &[(String, Vec<u8>)]) -> std::io::Result<()> {
    for (rel, text) in files {
        let path = dir.join(rel);
        let parent = path.parent().unwrap_or(dir);
        std::fs::create_dir_all(parent)?;
        let tmp = parent.join(format!(
            ".{}.tmp-{}",
            path.file_name().and_then(|f| f.to_str()).unwrap_or("out"),
            std::process::id()
        ));
        let result = (|| {
            let mut f = std::fs::File::create(&tmp)?;
            f.write_all(text)?;
            f.sync_all()?;
            std::fs::rename(&tmp, &path)
        })();
        if result.is_err() {
            let _ = std::fs::remove_file(&tmp);
        }
        result?;
    }
    Ok(())
}

/// Run a spec's sweep (or one shard of it) and render its outputs.
pub fn run(
    spec: &DesignSpec,
    spec_file: &str,
    spec_base: &Path,
    shard: Shard,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Vec<(String, Vec<u8>)>, crate::chart::ChartError> {
    let t0 = std::time::Instant::now();
    let st = sweep::run(spec, shard, progress);
    let info = RunInfo {
        elapsed_s: t0.elapsed().as_secs_f64(),
        threads: rayon::current_num_threads(),
    };
    let state_file = StateFile {
        spec_file: spec_file.to_string(),
        spec_base: spec_base.to_path_buf(),
        spec_text: spec.text.clone(),
        shard,
        family_source: spec.family.source.clone(),
        family: spec.family.template().clone(),
        state: st,
    };
    render(spec, info, &state_file)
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
pub fn merge(dirs: &[PathBuf]) -> Result<Vec<(String, Vec<u8>)>, MergeError> {
    let mut parts: Vec<StateFile> = Vec::new();
    for d in dirs {
        let path = d.join(STATE_FILE);
        let text = std::fs::read_to_string(&path).map_err(|e| MergeError::Unreadable {
            dir: d.display().to_string(),
            reason: e.to_string(),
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
                first.spec_file, p.spec_file, first.family_source, p.family_source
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
    spec.family =
        crate::spec::MuscleFamily::from_muscle(first.family_source.clone(), first.family.clone());
    let (spec_file, spec_base) = (first.spec_file.clone(), first.spec_base.clone());
    let t0 = std::time::Instant::now();
    let mut parts = parts.into_iter();
    let mut state = parts.next().map(|p| p.state).unwrap_or_default();
    for p in parts {
        state = state.merge(p.state);
    }
    let sf = StateFile {
        spec_file,
        spec_base,
        spec_text: spec.text.clone(),
        shard: Shard::ALL,
        family_source: spec.family.source.clone(),
        family: spec.family.template().clone(),
        state,
    };
    let info = RunInfo {
        elapsed_s: t0.elapsed().as_secs_f64(),
        threads: rayon::current_num_threads(),
    };
    Ok(render(&spec, info, &sf)?)
}
