//! A terminal progress bar for the command line: `label [#####.....] 52% 1.3 s`.
//!
//! Long jobs report through [`Progress`], a shared counter that the app's background tasks
//! also read to draw their own progress and that carries the cancel flag.

use std::io::Write;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::time::Instant;

/// Progress of a job in thousandths, and a request to cancel it. Cheap to clone and share.
#[derive(Clone, Debug, Default)]
pub struct Progress {
    permille: Arc<AtomicU32>,
    cancelled: Arc<AtomicBool>,
}

impl Progress {
    pub fn set(&self, fraction: f32) {
        self.permille.store(
            (fraction.clamp(0.0, 1.0) * 1000.0) as u32,
            Ordering::Relaxed,
        );
    }

    pub fn fraction(&self) -> f32 {
        self.permille.load(Ordering::Relaxed) as f32 / 1000.0
    }

    pub fn cancel(&self) {
        self.cancelled.store(true, Ordering::Relaxed);
    }

    pub fn is_cancelled(&self) -> bool {
        self.cancelled.load(Ordering::Relaxed)
    }
}

/// Draws a bar on stderr for a sequence of named steps.
pub struct Bar {
    label: String,
    start: Instant,
    total: usize,
}

impl Bar {
    pub fn new(label: &str, total: usize) -> Bar {
        Bar {
            label: label.to_owned(),
            start: Instant::now(),
            total: total.max(1),
        }
    }

    /// Redraws the bar after `done` of the steps, naming the current one.
    pub fn step(&self, done: usize, what: &str) {
        let f = done as f32 / self.total as f32;
        let filled = (f * 30.0).round() as usize;
        let mut err = std::io::stderr().lock();
        let _ = write!(
            err,
            "\r{} [{}{}] {:3.0}% {:6.1} s  {:<32}",
            self.label,
            "#".repeat(filled),
            ".".repeat(30 - filled.min(30)),
            f * 100.0,
            self.start.elapsed().as_secs_f32(),
            what
        );
        let _ = err.flush();
    }

    /// Ends the bar's line; returns the elapsed seconds.
    pub fn finish(&self) -> f32 {
        self.step(self.total, "done");
        eprintln!();
        self.start.elapsed().as_secs_f32()
    }
}
