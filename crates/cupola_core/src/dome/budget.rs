//! A development within the drawing's budget: segmentation and development as one loop.
//!
//! The segmentation sizes each fuse by the study's prediction (eq. 3, band by band); the
//! development then measures what each zone really keeps. [`develop_within`] checks every
//! zone against the budget — the largest error on any of its four sides
//! ([`super::development::Lengths::worst_side`]), and no triangle turned over nor boundary
//! crossing itself — and where a zone misses it, asks the segmentation for twice the fuses in
//! that zone's sector × tier cell ([`super::CellFuses`]) and develops again, until every zone
//! meets it. A cell that misses with [`super::SegmentOptions::max_fuses`] fuses already, or
//! a summit cap that misses (it is one piece), ends the loop: the error names each zone that
//! missed, by how much and why, so the caller writes nothing.
//!
//! The budget is the drawing's graphic tolerance at its scale (0.2 mm on paper is 20 mm on
//! the monument at 1:100: [`super::SegmentOptions::tolerance_m`]) unless the user sets it.
//!
//! Limits: each round segments the whole dome again, curvature included; a cell is divided
//! evenly (every fuse of it narrower), not only where it missed.

use super::development::{DevelopError, DevelopOptions, Development, develop};
use super::zones::{CellFuses, SegmentError, SegmentOptions, Segmentation, segment_dome};
use crate::geometry::mesh::Mesh;
use crate::progress::Progress;

/// The most rounds [`develop_within`] runs: each at least doubles a failing cell's fuses, so
/// this allows a cell 2⁸ times the fuses the prediction chose.
pub const MAX_ROUNDS: usize = 8;

/// A zone that misses the budget.
#[derive(Clone, Debug, PartialEq)]
pub struct Miss {
    /// The zone's name (or `CAP`).
    pub zone: String,
    /// Its largest error over its four sides, metres.
    pub error_m: f64,
    /// Triangles the development turned over, and boundary crossings.
    pub faults: usize,
}

impl Miss {
    /// Why, in the user's words, against a budget of `budget_m`.
    pub fn why(&self, budget_m: f64) -> String {
        let mut parts = Vec::new();
        if self.error_m > budget_m {
            parts.push(format!(
                "a side off by {} (budget {})",
                mm(self.error_m),
                mm(budget_m)
            ));
        }
        if self.faults > 0 {
            parts.push(format!(
                "{} overlap faults (triangles turned over or boundary crossings)",
                self.faults
            ));
        }
        format!("{}: {}", self.zone, parts.join(" and "))
    }
}

/// One round of the loop: the zones it made and those that missed.
#[derive(Clone, Debug, PartialEq)]
pub struct Round {
    pub zones: usize,
    /// The largest error over the four sides of every zone, metres.
    pub worst_m: f64,
    pub misses: Vec<Miss>,
}

/// A development every zone of which meets the budget, with the segmentation it was made
/// from and the rounds it took.
#[derive(Clone, Debug)]
pub struct WithinBudget {
    pub segmentation: Segmentation,
    pub development: Development,
    pub budget_m: f64,
    pub rounds: Vec<Round>,
}

#[derive(Debug, thiserror::Error)]
pub enum BudgetError {
    #[error(transparent)]
    Segment(#[from] SegmentError),
    #[error(transparent)]
    Develop(#[from] DevelopError),
    /// Zones that still miss the budget when no cell can be divided further.
    #[error("{}", unmet(.budget_m, .misses, .reason))]
    Unmet {
        budget_m: f64,
        misses: Vec<Miss>,
        reason: String,
        rounds: Vec<Round>,
    },
}

/// The zones that miss, the worst first, eight at most.
fn unmet(budget_m: &f64, misses: &[Miss], reason: &str) -> String {
    let mut worst: Vec<&Miss> = misses.iter().collect();
    worst.sort_by(|a, b| {
        (b.faults, b.error_m)
            .partial_cmp(&(a.faults, a.error_m))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let mut list: Vec<String> = worst.iter().take(8).map(|m| m.why(*budget_m)).collect();
    if worst.len() > 8 {
        list.push(format!("and {} more", worst.len() - 8));
    }
    format!(
        "{} zone(s) miss the budget of {} ({reason}): {}",
        misses.len(),
        mm(*budget_m),
        list.join("; ")
    )
}

/// Metres as millimetres, to a tenth, or to a micrometre below one.
fn mm(m: f64) -> String {
    if m >= 1e-3 {
        format!("{:.1} mm", m * 1e3)
    } else {
        format!("{:.3} mm", m * 1e3)
    }
}

/// The zones (and the cap) of `dev` that miss a budget of `budget_m` metres on any side, or
/// whose development folds.
pub fn misses(dev: &Development, budget_m: f64) -> Vec<Miss> {
    dev.islands
        .iter()
        .map(|i| Miss {
            zone: i.name.clone(),
            error_m: i.lengths.worst_side(),
            faults: i.check.inverted + i.check.crossings,
        })
        .filter(|m| m.error_m > budget_m || m.faults > 0)
        .collect()
}

/// The budget asked for (metres), else the drawing's graphic tolerance at its scale; an
/// error unless it is a positive number.
pub(crate) fn budget_of(
    segment: &SegmentOptions,
    budget_m: Option<f64>,
) -> Result<f64, BudgetError> {
    let budget_m = budget_m.unwrap_or_else(|| segment.tolerance_m());
    if budget_m.is_finite() && budget_m > 0.0 {
        Ok(budget_m)
    } else {
        Err(SegmentError::Options(format!(
            "the error budget must be a positive number of millimetres, not {}",
            budget_m * 1e3
        ))
        .into())
    }
}

/// Segments `mesh` and develops it, dividing the cells of the zones that miss `budget_m`
/// (metres on the monument; the segmentation's tolerance when `None`) until none does.
/// `on_round` hears of each round as it ends. Progress runs from 0 to 1 over the first
/// round, then again over each further one.
pub fn develop_within(
    mesh: &Mesh,
    segment: &SegmentOptions,
    options: &DevelopOptions,
    budget_m: Option<f64>,
    progress: &Progress,
    mut on_round: impl FnMut(&Round),
) -> Result<WithinBudget, BudgetError> {
    let budget_m = budget_of(segment, budget_m)?;
    let mut segment = segment.clone();
    let mut rounds = Vec::new();
    loop {
        let seg = segment_dome(mesh, &segment, &progress.child(0.0, 0.4))?;
        let dev = develop(mesh, &seg, options, &progress.child(0.4, 0.6))?;
        let round = Round {
            zones: seg.zones.len(),
            worst_m: dev.worst_side_error(),
            misses: misses(&dev, budget_m),
        };
        on_round(&round);
        let missed = round.misses.clone();
        rounds.push(round);
        if missed.is_empty() {
            return Ok(WithinBudget {
                segmentation: seg,
                development: Development {
                    budget_m: Some(budget_m),
                    ..dev
                },
                budget_m,
                rounds,
            });
        }
        let stop = |reason: String, rounds: Vec<Round>| BudgetError::Unmet {
            budget_m,
            misses: missed.clone(),
            reason,
            rounds,
        };
        if missed
            .iter()
            .any(|m| seg.zones.iter().all(|z| z.name != m.zone))
        {
            return Err(stop("the summit cap is one piece".into(), rounds));
        }
        if rounds.len() >= MAX_ROUNDS {
            return Err(stop(format!("after {MAX_ROUNDS} rounds"), rounds));
        }
        match divided(&seg, &segment, &missed) {
            Some(more) => segment.fuses_at_least = more,
            None => {
                return Err(stop(
                    format!(
                        "their cells have the most fuses allowed, {}, already",
                        segment.max_fuses
                    ),
                    rounds,
                ));
            }
        }
        progress.set(0.0);
    }
}

/// The cells to divide further for the zones `missed` of `seg`: twice the fuses each has, or
/// the most allowed. `None` when one has the most allowed already.
fn divided(
    seg: &Segmentation,
    options: &SegmentOptions,
    missed: &[Miss],
) -> Option<Vec<CellFuses>> {
    let mut cells = options.fuses_at_least.clone();
    for m in missed {
        let zone = seg.zones.iter().find(|z| z.name == m.zone)?;
        let (sector, tier) = (zone.sector, zone.tier);
        let now = seg
            .zones
            .iter()
            .filter(|z| (z.sector, z.tier) == (sector, tier))
            .map(|z| z.fuse + 1)
            .max()
            .unwrap_or(1);
        if now >= options.max_fuses {
            return None;
        }
        let fuses = (2 * now).min(options.max_fuses);
        match cells
            .iter_mut()
            .find(|c| (c.sector, c.tier) == (sector, tier))
        {
            Some(c) => c.fuses = c.fuses.max(fuses),
            None => cells.push(CellFuses {
                sector,
                tier,
                fuses,
            }),
        }
    }
    Some(cells)
}
