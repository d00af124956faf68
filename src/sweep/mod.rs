//! The design sweep: stream the grid in parallel, keep the top K, the nearest misses and the
//! Pareto front, never every candidate.
//!
//! The grid is cut into fixed chunks of geometry cells whose size depends only on the grid, so a
//! chunk's result is the same on any thread count. Chunks run on rayon (the only parallelism in
//! the crate) and their partial results are merged with orderings that end in the grid index,
//! which makes the merge independent of grouping: the outputs are byte-identical for any
//! `RAYON_NUM_THREADS`. A shard `K/N` evaluates the chunks with `chunk % N == K − 1`; merging all
//! shards' [`SweepState`]s gives exactly the unsharded state.

pub mod candidate;
pub mod eval;
pub mod rank;
pub mod speed;

use crate::spec::DesignSpec;
pub use candidate::{Candidate, Misses};
use rank::{Pareto, TopK, miss_order, rank_order};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// How many nearest misses are kept.
pub const MISSES_KEPT: usize = 5;

/// Target number of candidates per chunk.
const CHUNK_CANDIDATES: u64 = 1 << 16;

/// A slice `index/count` of the grid (1-based index).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// Which slice, 1…count.
    pub index: u64,
    /// Number of slices.
    pub count: u64,
}

impl Shard {
    /// The whole grid.
    pub const ALL: Shard = Shard { index: 1, count: 1 };
}

/// The mergeable state of a (partial) sweep. Counts are exact integers; lists are bounded.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct SweepState {
    /// Candidates evaluated (valid geometry).
    pub evaluated: u64,
    /// Candidates whose geometry is impossible (e.g. a fixture wider than the braid can open).
    pub invalid: u64,
    /// One reason for invalid geometry, from the lowest cell index.
    pub invalid_reason: Option<(u64, String)>,
    /// Feasible candidates.
    pub feasible: u64,
    /// Best feasible candidates.
    pub top: TopK,
    /// Nearest infeasible candidates.
    pub misses: TopK,
    /// Pareto front of the feasible candidates.
    pub pareto: Pareto,
    /// Infeasible candidates missing each requirement or limit, in the order of [`MISS_KINDS`].
    pub miss_counts: [u64; 6],
}

/// The requirements and limits a candidate can miss, in the order of `SweepState::miss_counts`.
pub const MISS_KINDS: [&str; 6] = [
    "force",
    "stroke",
    "stiffness",
    "pressure limit",
    "length limit",
    "diameter limit",
];

impl SweepState {
    fn new(top: usize) -> SweepState {
        SweepState {
            top: TopK::new(top),
            misses: TopK::new(MISSES_KEPT),
            ..SweepState::default()
        }
    }

    /// Count a candidate and keep a copy only if it enters a list (most do not).
    fn offer(&mut self, c: &Candidate, cell: u64) {
        if !c.judged_finite() {
            // No answer is not a miss: it is counted with the impossible geometries, and never
            // kept (a NaN has no place in an ordering or in the JSON state).
            self.invalid += 1;
            if self.invalid_reason.is_none() {
                let why = format!(
                    "n = {}, D_o = {:.3} cm, d/D_o = {:.3}, {:.1} kPa: the model gave a non-finite force, stroke or stiffness",
                    c.turns,
                    c.d_o_m * 100.0,
                    c.fixture_ratio,
                    c.pressure_pa / 1e3
                );
                self.invalid_reason = Some((cell, why));
            }
            return;
        }
        self.evaluated += 1;
        if c.feasible() {
            self.feasible += 1;
            if self.pareto.admits(c) {
                self.pareto.offer(c.clone());
            }
            if self.top.admits(c, rank_order) {
                self.top.offer(c.clone(), rank_order);
            }
        } else {
            let missed = c.misses.values();
            for (count, x) in self.miss_counts.iter_mut().zip(missed) {
                *count += u64::from(x > 0.0);
            }
            if self.misses.admits(c, miss_order) {
                self.misses.offer(c.clone(), miss_order);
            }
        }
    }

    /// Merge another partial state (from another chunk or shard).
    pub fn merge(mut self, other: SweepState) -> SweepState {
        self.evaluated += other.evaluated;
        self.invalid += other.invalid;
        self.feasible += other.feasible;
        for (a, b) in self.miss_counts.iter_mut().zip(other.miss_counts) {
            *a += b;
        }
        self.invalid_reason = match (self.invalid_reason, other.invalid_reason) {
            (Some(a), Some(b)) => Some(if a.0 <= b.0 { a } else { b }),
            (a, b) => a.or(b),
        };
        self.top.k = self.top.k.max(other.top.k);
        self.top.merge(other.top, rank_order);
        self.misses.k = self.misses.k.max(other.misses.k);
        self.misses.merge(other.misses, miss_order);
        self.pareto.merge(other.pareto);
        self
    }
}

/// Longest run `bpm design` starts, s (30 minutes per run or shard). A longer sweep is refused up
/// front with its estimate and the number of shards that would bring it under the limit.
pub const MAX_RUN_SECONDS: f64 = 1800.0;

/// Cells timed for an estimate.
const ESTIMATE_CELLS: u64 = 48;

/// A measured estimate of a sweep's cost.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// Candidates the run evaluates (its shard's share).
    pub candidates: u64,
    /// Cells timed.
    pub sampled_cells: u64,
    /// Estimated wall time on the current thread pool, s.
    pub seconds: f64,
}

/// Estimate the wall time of `run(spec, shard, …)` by timing a sample of cells spread evenly over
/// the grid (one thread), scaled to the shard's cells and the pool's threads. It costs at most
/// [`ESTIMATE_CELLS`] cell evaluations, and nothing for grids that small.
pub fn estimate(spec: &DesignSpec, shard: Shard) -> Estimate {
    let cells = spec.grid.cells();
    let mine = cells.div_ceil(shard.count.max(1));
    let candidates = spec.grid.candidates().div_ceil(shard.count.max(1));
    let sample = ESTIMATE_CELLS.min(cells);
    if mine <= ESTIMATE_CELLS {
        return Estimate {
            candidates,
            sampled_cells: 0,
            seconds: 0.0,
        };
    }
    let t0 = std::time::Instant::now();
    let mut sink = 0u64;
    for i in 0..sample {
        let cell = (i as u128 * cells as u128 / sample as u128) as u64;
        let _ = eval::eval_cell(spec, cell, &mut |c| sink += u64::from(c.feasible()));
    }
    std::hint::black_box(sink);
    let per_cell = t0.elapsed().as_secs_f64() / sample as f64;
    Estimate {
        candidates,
        sampled_cells: sample,
        seconds: per_cell * mine as f64 / rayon::current_num_threads() as f64,
    }
}

/// Number of chunks and cells per chunk for a spec's grid.
pub fn chunking(spec: &DesignSpec) -> (u64, u64) {
    let per_cell = spec.grid.pressure_pa.len() as u64 * spec.grid.operating_angle.len() as u64;
    let cells_per_chunk = (CHUNK_CANDIDATES / per_cell.max(1)).max(1);
    let cells = spec.grid.cells();
    (cells.div_ceil(cells_per_chunk), cells_per_chunk)
}

/// Run the sweep over `shard` of the grid. `progress` is called after each chunk with the number
/// of candidates it covered.
pub fn run(spec: &DesignSpec, shard: Shard, progress: &(dyn Fn(u64) + Sync)) -> SweepState {
    // With a speed requirement, keep enough statically ranked candidates for the short-list.
    let keep = spec.top.max(spec.speed.as_ref().map_or(0, |s| s.shortlist));
    let (chunks, per_chunk) = chunking(spec);
    let cells = spec.grid.cells();
    let np = spec.grid.pressure_pa.len() as u64;
    (0..chunks)
        .into_par_iter()
        .filter(|c| c % shard.count == shard.index - 1)
        .map(|chunk| {
            let mut st = SweepState::new(keep);
            let first = chunk * per_chunk;
            for cell in first..(first + per_chunk).min(cells) {
                if let Err(e) = eval::eval_cell(spec, cell, &mut |c| st.offer(c, cell)) {
                    st.invalid += np;
                    if st.invalid_reason.is_none() {
                        let (n, d_o, r) = spec.grid.cell(cell);
                        let why =
                            format!("n = {n}, D_o = {:.3} cm, d/D_o = {r:.3}: {e}", d_o * 100.0);
                        st.invalid_reason = Some((cell, why));
                    }
                }
            }
            progress(((first + per_chunk).min(cells) - first) * np);
            st
        })
        .reduce(|| SweepState::new(keep), SweepState::merge)
}

/// The best `k` feasible candidates that rank strictly after `after` (the static ranking of
/// [`rank_order`]), over the whole grid. The speed search uses it to go on down the ranking
/// without keeping every feasible candidate: memory stays at `k` candidates per chunk.
pub fn ranked_after(spec: &DesignSpec, after: &Candidate, k: usize) -> Vec<Candidate> {
    let (chunks, per_chunk) = chunking(spec);
    let cells = spec.grid.cells();
    (0..chunks)
        .into_par_iter()
        .map(|chunk| {
            let mut top = TopK::new(k);
            let first = chunk * per_chunk;
            for cell in first..(first + per_chunk).min(cells) {
                // A cell with impossible geometry has no candidates to offer.
                let _ = eval::eval_cell(spec, cell, &mut |c| {
                    if c.feasible()
                        && c.judged_finite()
                        && rank_order(c, after).is_gt()
                        && top.admits(c, rank_order)
                    {
                        top.offer(c.clone(), rank_order);
                    }
                });
            }
            top
        })
        .reduce(
            || TopK::new(k),
            |mut a, b| {
                a.merge(b, rank_order);
                a
            },
        )
        .items
}
