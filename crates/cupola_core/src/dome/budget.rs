//! A development within the drawing's budget: segmentation and development as one loop.
//!
//! The segmentation sizes each fuse by the study's prediction (eq. 3, band by band); the
//! development then measures what each zone really keeps. [`develop_within`] checks every
//! zone against the [`Budget`] — the largest error on any of its four sides
//! ([`super::development::Lengths::worst_side`]), the largest stretch of an edge at the
//! drawing's resolution ([`super::development::Distortion`]), and no triangle turned over
//! nor boundary crossing itself — and where a zone misses it, asks the segmentation for more
//! fuses in that zone's sector × tier cell ([`super::CellFuses`]), as many more as what it
//! missed by asks for ([`division`]), and develops again, until every zone meets it. A
//! summit cap that misses is developed in gores in the next round: it is one piece, and what it misses by is Gauss's (its ∫K dA), which no projection
//! of one piece can give back. A cell that misses with [`super::SegmentOptions::max_fuses`]
//! fuses already ends the loop: the error names each zone that missed, by how much and why,
//! so the caller writes nothing.
//!
//! The budget is the drawing's graphic tolerance at its scale (0.2 mm on paper is 20 mm on
//! the monument at 1:100: [`super::SegmentOptions::tolerance_m`]) on the sides and
//! [`MAX_DISTORTION`] on the edges unless the user sets them.
//!
//! The mesh is welded and its curvature, contours, sectors and tiers are read once for all
//! rounds; each round develops only the zones of the cells the last one divided, and takes
//! the others back as they were developed ([`super::development::LastRound`]: where they are
//! cut from the same triangles with every vertex cut from the same place, so the result is
//! the one a fresh development of the last segmentation gives).
//!
//! Limits: a cell is divided evenly (every fuse of it narrower), not only where it missed, and
//! by powers of the width measured on one dome, not on each; the shear that distortion
//! measures builds up with a zone's height, but cells are divided across, not up; the zones
//! are not taken back where there is a summit cap.

pub use super::development::Budget;
use super::development::{
    DevelopError, DevelopOptions, Developed, Development, LastRound, develop_welded,
};
use super::zones::{
    CellFuses, SegmentError, SegmentOptions, Segmentation, analyse, segment_analysed,
};
use crate::geometry::mesh::Mesh;
use crate::progress::Progress;

/// The most rounds [`develop_within`] runs: each gives a failing cell a quarter more fuses at
/// least ([`LEAST_DIVISION`]) and four times at most.
pub const MAX_ROUNDS: usize = 8;

/// The largest stretch of an edge a development within a budget allows unless the user
/// sets another: 10 %, the target the dome corpus holds every zone to (README).
pub const MAX_DISTORTION: f64 = 0.10;

/// A zone that misses the budget.
#[derive(Clone, Debug, PartialEq)]
pub struct Miss {
    /// The zone's name (or `CAP`).
    pub zone: String,
    /// Its largest error over its four sides, metres.
    pub error_m: f64,
    /// Its edges' largest stretch, a fraction.
    pub distortion: f64,
    /// Triangles the development turned over, and boundary crossings.
    pub faults: usize,
}

impl Miss {
    /// Why, in the user's words, against `budget`.
    pub fn why(&self, budget: &Budget) -> String {
        let mut parts = Vec::new();
        if self.error_m > budget.side_m {
            parts.push(format!(
                "a side off by {} (budget {})",
                mm(self.error_m),
                mm(budget.side_m)
            ));
        }
        if self.distortion > budget.distortion {
            parts.push(format!(
                "edges stretched by {:.1} % (budget {:.1} %)",
                self.distortion * 100.0,
                budget.distortion * 100.0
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
    /// The largest stretch of an edge of any zone or the cap, a fraction.
    pub distortion: f64,
    pub misses: Vec<Miss>,
    /// How many of its zones were the last round's, taken as they were developed there.
    pub taken: usize,
    /// What the round took, seconds: its segmentation (the first round's reading of the mesh
    /// included) and its development.
    pub seconds: f64,
}

/// A development every zone of which meets the budget, with the segmentation it was made
/// from and the rounds it took.
#[derive(Clone, Debug)]
pub struct WithinBudget {
    pub segmentation: Segmentation,
    pub development: Development,
    pub budget: Budget,
    pub rounds: Vec<Round>,
    /// The summit cap asked for, developed in gores instead because in one piece it missed
    /// the budget: what it missed by.
    pub cap_in_gores: Option<Miss>,
}

#[derive(Debug, thiserror::Error)]
pub enum BudgetError {
    #[error(transparent)]
    Segment(#[from] SegmentError),
    #[error(transparent)]
    Develop(#[from] DevelopError),
    /// Zones that still miss the budget when no cell can be divided further.
    #[error("{}", unmet(.budget, .misses, .reason))]
    Unmet {
        budget: Budget,
        misses: Vec<Miss>,
        reason: String,
        rounds: Vec<Round>,
    },
}

/// The zones that miss, the worst first, eight at most.
fn unmet(budget: &Budget, misses: &[Miss], reason: &str) -> String {
    let mut worst: Vec<&Miss> = misses.iter().collect();
    worst.sort_by(|a, b| {
        (b.faults, b.error_m / budget.side_m, b.distortion)
            .partial_cmp(&(a.faults, a.error_m / budget.side_m, a.distortion))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let mut list: Vec<String> = worst.iter().take(8).map(|m| m.why(budget)).collect();
    if worst.len() > 8 {
        list.push(format!("and {} more", worst.len() - 8));
    }
    format!(
        "{} zone(s) miss the budget of {} on a side and {:.1} % on an edge ({reason}): {}",
        misses.len(),
        mm(budget.side_m),
        budget.distortion * 100.0,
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

/// The zones (and the cap) of `dev` that miss `budget`.
pub fn misses(dev: &Development, budget: &Budget) -> Vec<Miss> {
    dev.islands
        .iter()
        .filter(|i| budget.missed_by(i))
        .map(|i| Miss {
            zone: i.name.clone(),
            error_m: i.lengths.worst_side(),
            distortion: i.distortion.max_linear,
            faults: i.check.inverted + i.check.crossings,
        })
        .collect()
}

/// The budget asked for: `side_m` metres on every side (the drawing's graphic tolerance at
/// its scale when `None`) and `distortion` on every edge ([`MAX_DISTORTION`] when `None`);
/// an error unless both are positive numbers.
pub fn budget(
    segment: &SegmentOptions,
    side_m: Option<f64>,
    distortion: Option<f64>,
) -> Result<Budget, BudgetError> {
    let side_m = side_m.unwrap_or_else(|| segment.tolerance_m());
    let distortion = distortion.unwrap_or(MAX_DISTORTION);
    let refuse = |what: String| Err(SegmentError::Options(what).into());
    if !(side_m.is_finite() && side_m > 0.0) {
        return refuse(format!(
            "the error budget must be a positive number of millimetres, not {}",
            side_m * 1e3
        ));
    }
    if !(distortion.is_finite() && distortion > 0.0) {
        return refuse(format!(
            "the distortion budget must be a positive percentage, not {}",
            distortion * 100.0
        ));
    }
    Ok(Budget { side_m, distortion })
}

/// The round's figures from its development.
pub(crate) fn round_of(
    dev: &Development,
    zones: usize,
    budget: &Budget,
    started: std::time::Instant,
) -> Round {
    Round {
        taken: 0,
        seconds: started.elapsed().as_secs_f64(),
        zones,
        worst_m: dev.worst_side_error(),
        distortion: dev
            .islands
            .iter()
            .map(|i| i.distortion.max_linear)
            .fold(0.0, f64::max),
        misses: misses(dev, budget),
    }
}

/// Segments `mesh` and develops it, dividing the cells of the zones that miss `budget`
/// ([`budget`]) until none does; a summit cap that misses is developed in gores from the
/// next round on. `on_round` hears of each round as it ends. Progress runs from 0 to 1 over
/// the first round, then again over each further one.
pub fn develop_within(
    mesh: &Mesh,
    segment: &SegmentOptions,
    options: &DevelopOptions,
    budget: &Budget,
    progress: &Progress,
    mut on_round: impl FnMut(&Round),
) -> Result<WithinBudget, BudgetError> {
    let mut segment = segment.clone();
    let mut options = options.clone();
    let mut cap_in_gores = None;
    let mut rounds = Vec::new();
    // What the segmentation reads from the mesh is the same every round: read once.
    let mut started = std::time::Instant::now();
    let analysis = analyse(mesh, &segment, &progress.child(0.0, 0.4))?;
    // The zones a round leaves as they were are taken from the last, not developed again.
    let mut last: Option<LastRound> = None;
    loop {
        let seg = segment_analysed(&analysis, &segment, &progress.child(0.0, 0.4))?;
        let Developed {
            development: dev,
            cutout,
            taken,
        } = develop_welded(
            analysis.welded(),
            &seg,
            &options,
            last.take(),
            &progress.child(0.4, 0.6),
        )?;
        let round = Round {
            taken,
            ..round_of(&dev, seg.zones.len(), budget, started)
        };
        started = std::time::Instant::now();
        on_round(&round);
        let missed = round.misses.clone();
        rounds.push(round);
        if missed.is_empty() {
            return Ok(WithinBudget {
                segmentation: seg,
                development: Development {
                    budget: Some(*budget),
                    cap_in_gores: cap_in_gores.as_ref().map(|m: &Miss| {
                        format!(
                            "The summit cap asked for is developed in gores with the zones below: \
                             in one piece it missed the budget ({}), and no flattening of one \
                             piece gives back what its curvature takes.",
                            m.why(budget)
                        )
                    }),
                    ..dev
                },
                budget: *budget,
                rounds,
                cap_in_gores,
            });
        }
        let stop = |reason: String, rounds: Vec<Round>| BudgetError::Unmet {
            budget: *budget,
            misses: missed.clone(),
            reason,
            rounds,
        };
        if rounds.len() >= MAX_ROUNDS {
            return Err(stop(format!("after {MAX_ROUNDS} rounds"), rounds));
        }
        let (cap, zones): (Vec<&Miss>, Vec<&Miss>) = missed
            .iter()
            .partition(|m| seg.zones.iter().all(|z| z.name != m.zone));
        if let Some(cap) = cap.first() {
            cap_in_gores = Some((*cap).clone());
            options.cap = None;
        }
        // The cells divided; the zones of the others may be taken back next round.
        let changed: Vec<(usize, usize)> = zones
            .iter()
            .filter_map(|m| seg.zones.iter().find(|z| z.name == m.zone))
            .map(|z| (z.sector, z.tier))
            .collect();
        if !zones.is_empty() {
            let zones: Vec<Miss> = zones.into_iter().cloned().collect();
            match divided(&seg, &segment, budget, &zones) {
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
        }
        last = cutout.and_then(|c| {
            LastRound::keep(&seg, dev, c, |z| !changed.contains(&(z.sector, z.tier)))
        });
        progress.set(0.0);
    }
}

/// How much narrower a miss asks its cell's fuses to be: each measure's ratio to its budget
/// under the power it falls with the fuse's width, the larger, with a tenth to spare, between
/// [`LEAST_DIVISION`] and [`MOST_DIVISION`]; a fold, or a figure that is no number, asks for
/// twice the fuses.
///
/// The powers are below what was measured, so a division errs on the side of one more fuse: a
/// side's error (the study's Δ = R·sin α·(1 − cos α), about R·α³/2 for a fuse of angle α)
/// falls as the width squared here ([`SIDE_POWER`]); the stretch, the shear that builds up
/// across a true-length band, fell faster than the width to [`STRETCH_POWER`] when the
/// README's 8 M semi-ellipsoid had its fuses halved.
fn division(miss: &Miss, budget: &Budget) -> f64 {
    if miss.faults > 0 || !(miss.error_m.is_finite() && miss.distortion.is_finite()) {
        return 2.0;
    }
    let side = (miss.error_m / budget.side_m)
        .max(0.0)
        .powf(1.0 / SIDE_POWER);
    let stretch = (miss.distortion / budget.distortion)
        .max(0.0)
        .powf(1.0 / STRETCH_POWER);
    (1.1 * side.max(stretch)).clamp(LEAST_DIVISION, MOST_DIVISION)
}

/// The power of a fuse's width a side's error falls with, taken for dividing cells
/// ([`division`]).
const SIDE_POWER: f64 = 2.0;
/// The power of a fuse's width the stretch falls with, taken for dividing cells.
const STRETCH_POWER: f64 = 1.25;
/// The least and the most a division narrows a cell's fuses by in one round: a quarter more
/// (and a fuse more, see [`divided`]) at least, so a zone just over does not take round
/// after round, and four times the fuses at most, so one badly measured zone does not shred
/// its cell.
const LEAST_DIVISION: f64 = 1.25;
const MOST_DIVISION: f64 = 4.0;

/// The cells to divide further for the zones `missed` of `seg`: each cell's fuses times the
/// largest [`division`] its zones ask for, one more at least, and no more than the most
/// allowed. `None` when one has the most allowed already.
fn divided(
    seg: &Segmentation,
    options: &SegmentOptions,
    budget: &Budget,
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
        let wanted = (now as f64 * division(m, budget)).ceil() as usize;
        let fuses = wanted.max(now + 1).min(options.max_fuses);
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

#[cfg(test)]
mod tests {
    use super::*;

    fn miss(error_m: f64, distortion: f64, faults: usize) -> Miss {
        Miss {
            zone: "S1-A1".into(),
            error_m,
            distortion,
            faults,
        }
    }

    #[test]
    fn a_cell_is_divided_by_what_its_zone_missed_by() {
        let budget = Budget {
            side_m: 0.02,
            distortion: 0.10,
        };
        // The semi-ellipsoid's first round: 27.4 % where 10 % is allowed.
        let d = division(&miss(0.001, 0.274, 0), &budget);
        assert!((d - 1.1 * 2.74f64.powf(0.8)).abs() < 1e-12, "{d}");
        // A side twice its budget: the width's square root of 2, with a tenth to spare.
        let d = division(&miss(0.04, 0.05, 0), &budget);
        assert!((d - 1.1 * 2f64.sqrt()).abs() < 1e-12, "{d}");
        // Just over: a quarter more fuses at least; far over: four times at most.
        assert_eq!(division(&miss(0.0201, 0.05, 0), &budget), LEAST_DIVISION);
        assert_eq!(division(&miss(0.001, 5.0, 0), &budget), MOST_DIVISION);
        // A fold, or figures that are no numbers: twice.
        assert_eq!(division(&miss(0.001, 0.05, 3), &budget), 2.0);
        assert_eq!(division(&miss(f64::NAN, 0.05, 0), &budget), 2.0);
        assert_eq!(division(&miss(f64::INFINITY, 0.05, 0), &budget), 2.0);
    }
}
