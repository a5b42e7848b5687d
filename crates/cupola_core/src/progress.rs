//! Progress and cancellation of long jobs (segmentation, generation, reports).
//!
//! A job reports through [`Progress`], a shared counter that the app's background tasks read
//! to draw their progress bar and the command line reads to draw its own; the same handle
//! carries the cancel flag, which the job checks between its phases. A job made of phases
//! hands each phase a [`Progress::child`]: the phase reports from 0 to 1 as if it were the
//! whole job, and the bar moves over the phase's share of it.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::time::Instant;

/// Seconds each phase of a job took, in order: what the CLI prints after a run.
#[derive(Clone, Debug)]
pub struct Laps {
    clock: Instant,
    pub timings: Vec<(String, f64)>,
}

impl Default for Laps {
    fn default() -> Laps {
        Laps {
            clock: Instant::now(),
            timings: Vec::new(),
        }
    }
}

impl Laps {
    /// Ends the phase `what`, started by the last lap (or the start), and starts the next.
    pub fn lap(&mut self, what: &str) {
        self.timings
            .push((what.to_owned(), self.clock.elapsed().as_secs_f64()));
        self.clock = Instant::now();
    }
}

/// Progress of a job in thousandths, and a request to cancel it. Cheap to clone and share.
///
/// A handle made by [`Progress::child`] is a view of the same counter: its fractions map
/// into a sub-range of its parent's, and it shares its parent's cancel flag.
#[derive(Clone, Debug)]
pub struct Progress {
    permille: Arc<AtomicU32>,
    cancelled: Arc<AtomicBool>,
    /// Where this handle's 0 and 1 fall on the shared counter: `start + span × fraction`.
    start: f32,
    span: f32,
}

impl Default for Progress {
    fn default() -> Progress {
        Progress {
            permille: Arc::default(),
            cancelled: Arc::default(),
            start: 0.0,
            span: 1.0,
        }
    }
}

impl Progress {
    /// Reports `fraction` (clamped to 0..1) of this handle's range done.
    pub fn set(&self, fraction: f32) {
        let whole = self.start + self.span * fraction.clamp(0.0, 1.0);
        let permille = (whole.clamp(0.0, 1.0) * 1000.0) as u32;
        self.permille.store(permille, Ordering::Relaxed);
    }

    /// How much of this handle's range is done, 0..1. A child reads it back from the shared
    /// counter, so to its parent's thousandths.
    pub fn fraction(&self) -> f32 {
        let whole = self.permille.load(Ordering::Relaxed) as f32 / 1000.0;
        if self.span <= 0.0 {
            return if whole >= self.start { 1.0 } else { 0.0 };
        }
        ((whole - self.start) / self.span).clamp(0.0, 1.0)
    }

    /// A handle for a part of this job that runs from `start` to `start + span` of this
    /// handle's range (cut to it; NaN reads as 0): the part's fractions 0..1 are written
    /// there. It shares the cancel flag: a cancel of the job is seen by the part, and a part
    /// that cancels cancels the job. Children of children compose.
    pub fn child(&self, start: f32, span: f32) -> Progress {
        let unit = |x: f32| if x.is_nan() { 0.0 } else { x.clamp(0.0, 1.0) };
        let start = unit(start);
        let span = unit(span).min(1.0 - start);
        Progress {
            permille: self.permille.clone(),
            cancelled: self.cancelled.clone(),
            start: self.start + self.span * start,
            span: self.span * span,
        }
    }

    pub fn cancel(&self) {
        self.cancelled.store(true, Ordering::Relaxed);
    }

    pub fn is_cancelled(&self) -> bool {
        self.cancelled.load(Ordering::Relaxed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // Eighths throughout: exact in an `f32` and in thousandths.

    #[test]
    fn a_childs_fractions_land_in_its_parents_range() {
        let job = Progress::default();
        let part = job.child(0.25, 0.5);
        part.set(0.0);
        assert_eq!(job.fraction(), 0.25);
        part.set(0.5);
        assert_eq!(job.fraction(), 0.5);
        assert_eq!(part.fraction(), 0.5);
        part.set(1.0);
        assert_eq!(job.fraction(), 0.75);
        assert_eq!(part.fraction(), 1.0);
        // Out of range, the child stays in its share.
        part.set(3.0);
        assert_eq!(job.fraction(), 0.75);
        part.set(-1.0);
        assert_eq!(job.fraction(), 0.25);
        assert_eq!(part.fraction(), 0.0);
        // The parent is still the whole job, and the child reads where it stands.
        job.set(0.875);
        assert_eq!(job.fraction(), 0.875);
        assert_eq!(part.fraction(), 1.0);
        job.set(0.375);
        assert_eq!(part.fraction(), 0.25);
    }

    #[test]
    fn children_of_children_compose() {
        let job = Progress::default();
        // The second half of the job, and the second half of that: 0.75 to 1.
        let inner = job.child(0.5, 0.5).child(0.5, 0.5);
        inner.set(0.0);
        assert_eq!(job.fraction(), 0.75);
        inner.set(0.5);
        assert_eq!(job.fraction(), 0.875);
        assert_eq!(inner.fraction(), 0.5);
        inner.set(1.0);
        assert_eq!(job.fraction(), 1.0);
        // A range past the parent's end is cut at it.
        let past = job.child(0.75, 0.5);
        past.set(1.0);
        assert_eq!(job.fraction(), 1.0);
        past.set(0.5);
        assert_eq!(job.fraction(), 0.875);
        // An empty range reports its one place.
        let empty = job.child(0.5, 0.0);
        empty.set(0.5);
        assert_eq!(job.fraction(), 0.5);
        assert_eq!(empty.fraction(), 1.0);
    }

    #[test]
    fn a_cancel_reaches_every_child() {
        let job = Progress::default();
        let part = job.child(0.0, 0.5);
        let inner = part.child(0.5, 0.5);
        assert!(!part.is_cancelled() && !inner.is_cancelled());
        job.cancel();
        assert!(part.is_cancelled() && inner.is_cancelled());
        // And a child's cancel is the job's.
        let other = Progress::default();
        other.child(0.25, 0.25).cancel();
        assert!(other.is_cancelled());
    }

    #[test]
    fn phases_in_turn_move_the_bar_on_never_back() {
        // Each phase from 0 to 1 in its own quarter: the job's fraction only grows.
        let job = Progress::default();
        let mut last = 0.0;
        for k in 0..4 {
            let phase = job.child(k as f32 / 4.0, 0.25);
            for step in 0..=10 {
                phase.set(step as f32 / 10.0);
                assert!(job.fraction() >= last, "phase {k}, step {step}");
                last = job.fraction();
            }
        }
        assert_eq!(job.fraction(), 1.0);
    }
}
