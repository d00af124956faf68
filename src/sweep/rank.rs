//! Scores, top-K, nearest misses and the Pareto front: bounded memory whatever the grid size.
//!
//! Every ordering ends in the candidate's grid index, so the result of merging partial results is
//! the same in any grouping and on any thread count.
//!
//! ## Scores (lower ranks first)
//! | objective | score |
//! |---|---|
//! | `air_per_stroke` (concentric default) | free air per stroke, m³ |
//! | `pressure` | operating gauge pressure, Pa |
//! | `length` | rest length, m |
//! | `diameter` (isometric default) | largest diameter, m |
//! | `margin` | −(smallest relative margin over the requirements) |
//! | `weights` | Σ wᵢ · metricᵢ / scaleᵢ with scales 1 L, 100 kPa, 10 cm, 1 cm, 1 (margin) |
//!
//! Ties are broken by the larger force margin, then by grid index.

use super::candidate::Candidate;
use crate::spec::Objective;
use serde::{Deserialize, Serialize};
use std::cmp::Ordering;

/// The score of a candidate under an objective.
pub fn score(c: &Candidate, objective: &Objective) -> f64 {
    match objective {
        Objective::AirPerStroke => c.air_m3,
        Objective::Pressure => c.pressure_pa,
        Objective::Length => c.rest_length_m,
        Objective::Diameter => c.max_diameter_m,
        Objective::Margin => -c.margin,
        Objective::Weights(ws) => ws
            .iter()
            .map(|(o, w)| {
                let scale = match o {
                    Objective::AirPerStroke => 1e-3,
                    Objective::Pressure => 1e5,
                    Objective::Length => 0.1,
                    Objective::Diameter => 0.01,
                    _ => 1.0,
                };
                w * score(c, o) / scale
            })
            .sum(),
    }
}

/// Ranking order: score, then larger force margin, then index.
pub fn rank_order(a: &Candidate, b: &Candidate) -> Ordering {
    a.score
        .total_cmp(&b.score)
        .then(b.force_margin.total_cmp(&a.force_margin))
        .then(a.index.cmp(&b.index))
}

/// Nearest-miss order: smaller shortfall, then index.
pub fn miss_order(a: &Candidate, b: &Candidate) -> Ordering {
    a.shortfall
        .total_cmp(&b.shortfall)
        .then(a.index.cmp(&b.index))
}

/// The best `k` candidates under an ordering, kept sorted.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct TopK {
    /// Capacity.
    pub k: usize,
    /// Members, best first.
    pub items: Vec<Candidate>,
}

impl TopK {
    /// An empty list of capacity `k`.
    pub fn new(k: usize) -> TopK {
        TopK {
            k,
            items: Vec::with_capacity(k + 1),
        }
    }

    /// Would `c` enter the list? (cheap pre-check before building a full candidate)
    pub fn admits(&self, c: &Candidate, order: fn(&Candidate, &Candidate) -> Ordering) -> bool {
        self.items.len() < self.k
            || self
                .items
                .last()
                .is_some_and(|w| order(c, w) == Ordering::Less)
    }

    /// Offer a candidate.
    pub fn offer(&mut self, c: Candidate, order: fn(&Candidate, &Candidate) -> Ordering) {
        if !self.admits(&c, order) {
            return;
        }
        let pos = self
            .items
            .partition_point(|x| order(x, &c) == Ordering::Less);
        self.items.insert(pos, c);
        self.items.truncate(self.k);
    }

    /// Merge another list into this one.
    pub fn merge(&mut self, other: TopK, order: fn(&Candidate, &Candidate) -> Ordering) {
        for c in other.items {
            self.offer(c, order);
        }
    }
}

/// The three quantities the Pareto front minimises: pressure, rest length, air.
fn objectives(c: &Candidate) -> [f64; 3] {
    [c.pressure_pa, c.rest_length_m, c.air_m3]
}

/// Does `a` dominate `b`? (no worse in all, better in one; equal in all → lower index wins)
fn dominates(a: &Candidate, b: &Candidate) -> bool {
    let (x, y) = (objectives(a), objectives(b));
    let no_worse = x.iter().zip(&y).all(|(p, q)| p <= q);
    let better = x.iter().zip(&y).any(|(p, q)| p < q);
    no_worse && (better || a.index < b.index)
}

/// The Pareto front of feasible candidates over (pressure, rest length, air per stroke).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Pareto {
    /// Members, in index order.
    pub items: Vec<Candidate>,
    /// The member that last rejected a candidate: neighbouring candidates of the grid are usually
    /// dominated by the same member, so it is tried first (a cache only; not part of the state).
    #[serde(skip)]
    last_dominator: std::cell::Cell<usize>,
}

impl Pareto {
    /// Would `c` be on the front (not dominated by a member)?
    pub fn admits(&self, c: &Candidate) -> bool {
        let hint = self.last_dominator.get();
        if self.items.get(hint).is_some_and(|m| dominates(m, c)) {
            return false;
        }
        match self.items.iter().position(|m| dominates(m, c)) {
            Some(i) => {
                self.last_dominator.set(i);
                false
            }
            None => true,
        }
    }

    /// Offer a candidate.
    pub fn offer(&mut self, c: Candidate) {
        if !self.admits(&c) {
            return;
        }
        self.items.retain(|m| !dominates(&c, m));
        let pos = self.items.partition_point(|m| m.index < c.index);
        self.items.insert(pos, c);
    }

    /// Merge another front.
    pub fn merge(&mut self, other: Pareto) {
        for c in other.items {
            self.offer(c);
        }
    }
}
