//! The design sweep: stream the grid in parallel, keep the top K, the nearest misses and the
//! Pareto front, never every candidate.
//!
//! A shard `K/N` takes the contiguous cells `⌊(K−1)·C/N⌋ … ⌊K·C/N⌋ − 1` of the grid's C cells, so
//! the shards' work differs by at most one cell whatever the grid. Within a shard the cells are
//! cut into fixed chunks whose size depends only on the grid, so a chunk's result is the same on
//! any thread count. Chunks run on rayon (the only parallelism in the crate) and their partial
//! results are merged with orderings that end in the grid index, which makes the merge
//! independent of grouping: the outputs are byte-identical for any `RAYON_NUM_THREADS`, and
//! merging all shards' [`SweepState`]s gives exactly the unsharded state.
//!
//! Each cell is evaluated by [`eval`] (the fast path) against a [`plan::Plan`] computed once per
//! sweep; [`reference`](mod@reference) is the direct evaluation it replaces, kept as the fallback for the cells
//! the fast path does not cover and as the oracle the tests compare it with.

pub mod candidate;
pub mod eval;
pub mod plan;
pub mod rank;
pub mod reference;
pub mod speed;
pub mod thesis;

use crate::spec::DesignSpec;
pub use candidate::{Candidate, Misses};
pub use plan::Plan;
use rank::{MissKey, Pareto, RankKey, TopK, miss_order, rank_cmp, rank_order};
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

/// The most shards a sweep may be split into. Each shard is one run and one folder that `bpm merge`
/// reads back; 10 000 is far more machines than a sweep is ever spread over, and keeps a merge's
/// list of folders (and the shard numbers in folder names) bounded.
pub const MAX_SHARDS: u64 = 10_000;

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
    /// With a speed requirement on the whole grid: the best [`speed::MAX_SIMULATED`] feasible
    /// candidates of the static ranking, which the speed search walks down without sweeping the
    /// grid again. Not part of a state file (a shard's speed search runs on the merge).
    #[serde(skip)]
    pub pool: Option<RankPool>,
}

/// A bounded list of the best feasible candidates under [`rank_order`], as a heap (worst on top):
/// O(log k) per offer, so it can hold the speed search's whole reach.
#[derive(Clone, Debug, Default)]
pub struct RankPool {
    k: usize,
    heap: std::collections::BinaryHeap<Ranked>,
}

/// A candidate ordered by [`rank_order`] (a total order: ties are broken by grid index).
#[derive(Clone, Debug)]
struct Ranked(Candidate);

impl PartialEq for Ranked {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other).is_eq()
    }
}
impl Eq for Ranked {}
impl PartialOrd for Ranked {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Ranked {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        rank_order(&self.0, &other.0)
    }
}

impl RankPool {
    /// An empty pool of capacity `k`.
    pub fn new(k: usize) -> RankPool {
        RankPool {
            k,
            heap: std::collections::BinaryHeap::new(),
        }
    }

    /// Would a candidate with key `c` enter the pool?
    #[inline]
    fn admits(&self, c: &RankKey) -> bool {
        self.heap.len() < self.k
            || self
                .heap
                .peek()
                .is_some_and(|w| rank_cmp(c, &RankKey::of(&w.0)).is_lt())
    }

    /// A score above which no candidate enters the pool now (∞ while it has room).
    #[inline]
    fn threshold(&self) -> f64 {
        if self.heap.len() < self.k {
            f64::INFINITY
        } else {
            self.heap.peek().map_or(f64::NEG_INFINITY, |w| w.0.score)
        }
    }

    /// Offer a candidate.
    fn offer(&mut self, c: Candidate) {
        if self.admits(&RankKey::of(&c)) {
            self.heap.push(Ranked(c));
            if self.heap.len() > self.k {
                self.heap.pop();
            }
        }
    }

    /// Merge another pool into this one.
    fn merge(&mut self, other: RankPool) {
        self.k = self.k.max(other.k);
        for c in other.heap {
            self.offer(c.0);
        }
    }

    /// The candidates, best first.
    pub fn sorted(&self) -> Vec<Candidate> {
        self.heap
            .clone()
            .into_sorted_vec()
            .into_iter()
            .map(|r| r.0)
            .collect()
    }

    /// Candidates held.
    pub fn len(&self) -> usize {
        self.heap.len()
    }

    /// True when it holds none.
    pub fn is_empty(&self) -> bool {
        self.heap.is_empty()
    }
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
        if c.feasible() {
            self.offer_feasible(&RankKey::of(c), true, || c.clone());
        } else {
            self.offer_infeasible(&MissKey::of(c), || c.clone());
        }
    }

    /// Count a feasible candidate (all judged quantities finite) from its key; `make` builds the
    /// candidate only if a list keeps it.
    #[inline]
    fn offer_feasible(&mut self, k: &RankKey, pareto: bool, make: impl FnOnce() -> Candidate) {
        self.evaluated += 1;
        self.feasible += 1;
        self.keep_feasible(k, pareto, make);
    }

    /// The lists' part of [`SweepState::offer_feasible`] (`pareto = false`: a member of the front
    /// is known to dominate it).
    #[inline]
    fn keep_feasible(&mut self, k: &RankKey, pareto: bool, make: impl FnOnce() -> Candidate) {
        let pareto = pareto && self.pareto.admits_key(k);
        let top = self.top.admits_rank(k);
        let pool = self.pool.as_ref().is_some_and(|p| p.admits(k));
        if pareto || top || pool {
            let c = make();
            if pareto {
                self.pareto.offer(c.clone());
            }
            if let Some(p) = self.pool.as_mut().filter(|_| pool) {
                p.offer(c.clone());
            }
            if top {
                self.top.offer(c, rank_order);
            }
        }
    }

    /// Count an infeasible candidate whose judged quantities are all finite, from its key.
    #[inline]
    fn offer_infeasible(&mut self, k: &MissKey, make: impl FnOnce() -> Candidate) {
        self.evaluated += 1;
        for (count, x) in self.miss_counts.iter_mut().zip(k.missed) {
            *count += u64::from(x > 0.0);
        }
        self.keep_infeasible(k, make);
    }

    /// The list's part of [`SweepState::offer_infeasible`].
    #[inline]
    fn keep_infeasible(&mut self, k: &MissKey, make: impl FnOnce() -> Candidate) {
        if self.misses.admits_miss(k) {
            self.misses.offer(make(), miss_order);
        }
    }

    /// A score above which no candidate enters the top list now (∞ while it is not full): a
    /// pre-filter in front of the exact test of [`TopK::admits_rank`].
    #[inline]
    fn top_threshold(&self) -> f64 {
        let top = threshold(&self.top, |c| c.score);
        self.pool.as_ref().map_or(top, |p| top.max(p.threshold()))
    }

    /// A shortfall above which no candidate enters the nearest misses now.
    #[inline]
    fn miss_threshold(&self) -> f64 {
        threshold(&self.misses, |c| c.shortfall)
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
        self.pool = match (self.pool, other.pool) {
            (Some(mut a), Some(b)) => {
                a.merge(b);
                Some(a)
            }
            (a, b) => a.or(b),
        };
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

/// Where the candidates of one cell go: a sweep's state, or the filtered top list of
/// [`ranked_after`].
pub trait Sink {
    /// A feasible candidate (every judged quantity finite), described by its key; `make` builds
    /// it (called only if the candidate is kept). `pareto = false` says the caller has proven that
    /// a member of the Pareto front dominates it (so the front need not be searched).
    fn feasible(&mut self, key: &RankKey, pareto: bool, make: impl FnOnce() -> Candidate);
    /// An infeasible candidate whose judged quantities are all finite.
    fn infeasible(&mut self, key: &MissKey, make: impl FnOnce() -> Candidate);
    /// A built candidate, of any kind.
    fn candidate(&mut self, c: &Candidate, cell: u64);
    /// A block of candidates (`make(k)` builds the block's `k`-th). By default, one by one.
    fn block(&mut self, b: &Block, make: &dyn Fn(usize) -> Candidate) {
        let mut search_first = b.pareto == ParetoSearch::First;
        for k in 0..b.len() {
            if b.feasible[k] {
                let search = match b.pareto {
                    ParetoSearch::All => true,
                    ParetoSearch::First => std::mem::take(&mut search_first),
                    ParetoSearch::None => false,
                };
                self.feasible(&b.rank_key(k), search, || make(k));
            } else {
                self.infeasible(&b.miss_key(k), || make(k));
            }
        }
    }
}

/// The candidates of one block of pressures of a concentric cell, as arrays: every judged
/// quantity finite, the cell's length, diameter and stroke misses shared.
pub struct Block<'a> {
    /// Grid index of the first candidate.
    pub first_index: u64,
    /// Feasible?
    pub feasible: &'a [bool],
    /// Ranking scores (read for feasible candidates).
    pub score: &'a [f64],
    /// Relative force margins (feasible candidates).
    pub force_margin: &'a [f64],
    /// Pressures, Pa.
    pub pressure_pa: &'a [f64],
    /// Free air, m³ (feasible candidates).
    pub air_m3: &'a [f64],
    /// The cell's rest length, m.
    pub rest_length_m: f64,
    /// Largest relative shortfalls (infeasible candidates).
    pub shortfall: &'a [f64],
    /// Force misses, N.
    pub force_miss: &'a [f64],
    /// Pressure-limit misses, Pa.
    pub pressure_miss: &'a [f64],
    /// The cell's misses (stroke, length, diameter; force and pressure 0).
    pub cell_misses: Misses,
    /// Infeasible candidates with a force miss, and with a pressure miss (counted by the caller
    /// as it computes them).
    pub missed_counts: (u64, u64),
    /// Which feasible candidates the Pareto front is searched for.
    pub pareto: ParetoSearch,
}

/// Which feasible candidates of a [`Block`] could enter the Pareto front.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParetoSearch {
    /// Every one.
    All,
    /// Only the first: the caller has proven that it dominates the later ones.
    First,
    /// None: a candidate before the block dominates them all.
    None,
}

impl Block<'_> {
    /// Candidates in the block.
    pub fn len(&self) -> usize {
        self.feasible.len()
    }

    /// True for an empty block.
    pub fn is_empty(&self) -> bool {
        self.feasible.is_empty()
    }

    /// The ranking key of (feasible) candidate `k`.
    #[inline]
    pub fn rank_key(&self, k: usize) -> RankKey {
        RankKey {
            index: self.first_index + k as u64,
            score: self.score[k],
            force_margin: self.force_margin[k],
            objectives: [self.pressure_pa[k], self.rest_length_m, self.air_m3[k]],
        }
    }

    /// The miss key of (infeasible) candidate `k`.
    #[inline]
    pub fn miss_key(&self, k: usize) -> MissKey {
        let m = Misses {
            force_n: self.force_miss[k],
            pressure_pa: self.pressure_miss[k],
            ..self.cell_misses
        };
        MissKey {
            index: self.first_index + k as u64,
            shortfall: self.shortfall[k],
            missed: m.values(),
        }
    }
}

/// `x` is not above `t` (true for a NaN, so that the exact test sees it).
#[inline(always)]
fn not_above(x: f64, t: f64) -> bool {
    !matches!(x.partial_cmp(&t), Some(std::cmp::Ordering::Greater))
}

/// The last (worst) member's `field` of a full list, ∞ while it has room (−∞ for a list of
/// capacity 0).
#[inline]
fn threshold(list: &TopK, field: impl Fn(&Candidate) -> f64) -> f64 {
    if list.items.len() < list.k {
        f64::INFINITY
    } else {
        list.items.last().map_or(f64::NEG_INFINITY, field)
    }
}

impl Sink for SweepState {
    /// The block's counts at once; only the candidates whose score or shortfall reaches the worst
    /// member of a list (or that the Pareto front must be searched for) go to the exact tests.
    fn block(&mut self, b: &Block, make: &dyn Fn(usize) -> Candidate) {
        // One length for every slice: no bounds checks in the loop.
        let n = b.len();
        let (fe, sc, sh) = (&b.feasible[..n], &b.score[..n], &b.shortfall[..n]);
        // The Pareto front is searched for every feasible candidate, the first, or none.
        let all = b.pareto == ParetoSearch::All;
        let mut first = b.pareto == ParetoSearch::First;
        let (force_missed, pressure_missed) = b.missed_counts;
        let mut feasible = 0u64;
        let (mut top_worst, mut miss_worst) = (self.top_threshold(), self.miss_threshold());
        for k in 0..n {
            if fe[k] {
                feasible += 1;
                let search = all || std::mem::take(&mut first);
                // A score above the worst kept one cannot enter the top list (the exact test
                // decides the rest; a NaN goes to it too).
                if search || not_above(sc[k], top_worst) {
                    self.keep_feasible(&b.rank_key(k), search, || make(k));
                    top_worst = self.top_threshold();
                }
            } else if not_above(sh[k], miss_worst) {
                self.keep_infeasible(&b.miss_key(k), || make(k));
                miss_worst = self.miss_threshold();
            }
        }
        let infeasible = n as u64 - feasible;
        self.evaluated += n as u64;
        self.feasible += feasible;
        // Each infeasible candidate misses [force, stroke, stiffness, pressure, length, diameter]
        // = [its force, the cell's, the cell's, its pressure, the cell's, the cell's].
        let cell = b.cell_misses.values();
        let per_kind = [
            force_missed,
            infeasible * u64::from(cell[1] > 0.0),
            infeasible * u64::from(cell[2] > 0.0),
            pressure_missed,
            infeasible * u64::from(cell[4] > 0.0),
            infeasible * u64::from(cell[5] > 0.0),
        ];
        for (count, x) in self.miss_counts.iter_mut().zip(per_kind) {
            *count += x;
        }
    }

    fn feasible(&mut self, key: &RankKey, pareto: bool, make: impl FnOnce() -> Candidate) {
        self.offer_feasible(key, pareto, make);
    }
    #[inline]
    fn infeasible(&mut self, key: &MissKey, make: impl FnOnce() -> Candidate) {
        self.offer_infeasible(key, make);
    }
    fn candidate(&mut self, c: &Candidate, cell: u64) {
        self.offer(c, cell);
    }
}

/// Estimate the wall time of `run(spec, shard, …)` by timing a sample of cells spread evenly over
/// the grid (one thread), scaled to the shard's cells and the pool's threads. It costs at most
/// [`ESTIMATE_CELLS`] cell evaluations after the sweep's [`Plan`], and nothing for grids that
/// small.
pub fn estimate(spec: &DesignSpec, shard: Shard) -> Estimate {
    let (cells, count) = (spec.grid.cells(), shard.count.max(1));
    if cells.div_ceil(count) <= ESTIMATE_CELLS {
        return Estimate {
            candidates: spec.grid.candidates().div_ceil(count),
            sampled_cells: 0,
            seconds: 0.0,
        };
    }
    estimate_with(&Plan::new(spec), shard)
}

/// [`estimate`] with the sweep's plan already built (`bpm design` builds it once for the
/// estimate and the sweep).
pub fn estimate_with(plan: &Plan, shard: Shard) -> Estimate {
    let spec = plan.spec();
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
    // Only the cells are timed: the plan's cost is per (n, d/D_o) pair, and it is the cells that
    // grow with the grid.
    let t0 = std::time::Instant::now();
    let mut sink = SweepState::new(MISSES_KEPT);
    for i in 0..sample {
        let cell = (i as u128 * cells as u128 / sample as u128) as u64;
        let _ = eval::eval_cell(plan, cell, &mut sink);
    }
    std::hint::black_box(&sink);
    let per_cell = t0.elapsed().as_secs_f64() / sample as f64;
    Estimate {
        candidates,
        sampled_cells: sample,
        seconds: per_cell * mine as f64 / rayon::current_num_threads() as f64,
    }
}

/// The cells of shard `shard`: `⌊(K−1)·C/N⌋ .. ⌊K·C/N⌋` of the grid's C cells, so the shards'
/// sizes differ by at most one cell.
pub fn shard_cells(spec: &DesignSpec, shard: Shard) -> std::ops::Range<u64> {
    let cells = spec.grid.cells() as u128;
    let n = shard.count.max(1) as u128;
    let k = (shard.index.clamp(1, shard.count.max(1))) as u128;
    ((cells * (k - 1) / n) as u64)..((cells * k / n) as u64)
}

/// Cells per chunk for a spec's grid (about 65 536 candidates, counting each operating angle of
/// an isometric candidate): depends only on the grid, never on the thread count.
pub fn cells_per_chunk(spec: &DesignSpec) -> u64 {
    let per_cell = spec.grid.pressure_pa.len() as u64 * spec.grid.operating_angle.len() as u64;
    (CHUNK_CANDIDATES / per_cell.max(1)).max(1)
}

/// Evaluate cells `cells` into `sink`; a cell with impossible geometry counts all its pressures
/// as invalid, with the reason.
fn eval_cells(plan: &Plan, cells: std::ops::Range<u64>, st: &mut SweepState) {
    let spec = plan.spec();
    let np = spec.grid.pressure_pa.len() as u64;
    for cell in cells {
        if let Err(e) = eval::eval_cell(plan, cell, st) {
            st.invalid += np;
            if st.invalid_reason.is_none() {
                let (n, d_o, r) = spec.grid.cell(cell);
                let why = format!("n = {n}, D_o = {:.3} cm, d/D_o = {r:.3}: {e}", d_o * 100.0);
                st.invalid_reason = Some((cell, why));
            }
        }
    }
}

/// The fixed chunks of a range of cells.
fn chunks(
    range: std::ops::Range<u64>,
    per_chunk: u64,
) -> impl ParallelIterator<Item = std::ops::Range<u64>> {
    let n = (range.end - range.start).div_ceil(per_chunk);
    (0..n).into_par_iter().map(move |i| {
        let first = range.start + i * per_chunk;
        first..(first + per_chunk).min(range.end)
    })
}

/// Run the sweep over `shard` of the grid. `progress` is called after each chunk with the number
/// of candidates it covered.
pub fn run(spec: &DesignSpec, shard: Shard, progress: &(dyn Fn(u64) + Sync)) -> SweepState {
    run_plan(&Plan::new(spec), shard, progress)
}

/// [`run`] with the sweep's plan already built.
pub fn run_plan(plan: &Plan, shard: Shard, progress: &(dyn Fn(u64) + Sync)) -> SweepState {
    let spec = plan.spec();
    // With a speed requirement, keep enough statically ranked candidates for the short-list.
    let keep = spec.top.max(spec.speed.as_ref().map_or(0, |s| s.shortlist));
    // On the whole grid, also keep what the speed search may walk down to, so that it never
    // sweeps the grid again.
    let pool = (spec.speed.is_some() && shard == Shard::ALL).then_some(speed::MAX_SIMULATED);
    let fresh = || SweepState {
        pool: pool.map(RankPool::new),
        ..SweepState::new(keep)
    };
    let np = spec.grid.pressure_pa.len() as u64;
    chunks(shard_cells(spec, shard), cells_per_chunk(spec))
        .map(|cells| {
            let mut st = fresh();
            let n = cells.end - cells.start;
            eval_cells(plan, cells, &mut st);
            progress(n * np);
            st
        })
        .reduce(fresh, SweepState::merge)
}

/// The filtered top list of [`ranked_after`].
struct RankedAfter {
    top: TopK,
    after: RankKey,
}

impl Sink for RankedAfter {
    #[inline]
    fn feasible(&mut self, key: &RankKey, _: bool, make: impl FnOnce() -> Candidate) {
        if rank_cmp(key, &self.after).is_gt() && self.top.admits_rank(key) {
            self.top.offer(make(), rank_order);
        }
    }
    #[inline]
    fn infeasible(&mut self, _: &MissKey, _: impl FnOnce() -> Candidate) {}
    fn candidate(&mut self, c: &Candidate, _cell: u64) {
        if c.feasible() && c.judged_finite() {
            self.feasible(&RankKey::of(c), true, || c.clone());
        }
    }
}

/// The best `k` feasible candidates that rank strictly after `after` (the static ranking of
/// [`rank_order`]), over the whole grid. The speed search uses it to go on down the ranking
/// without keeping every feasible candidate: memory stays at `k` candidates per chunk.
pub fn ranked_after(spec: &DesignSpec, after: &Candidate, k: usize) -> Vec<Candidate> {
    let plan = Plan::new(spec);
    let after = RankKey::of(after);
    chunks(shard_cells(spec, Shard::ALL), cells_per_chunk(spec))
        .map(|cells| {
            let mut s = RankedAfter {
                top: TopK::new(k),
                after,
            };
            for cell in cells {
                // A cell with impossible geometry has no candidates to offer.
                let _ = eval::eval_cell(&plan, cell, &mut s);
            }
            s.top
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
