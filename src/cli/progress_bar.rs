//! A terminal progress bar for the command line: `label [#####.....] 52% 1.3 s`, drawn on
//! stderr so that a command's own output stays clean.

use std::io::Write;
use std::time::Instant;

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
