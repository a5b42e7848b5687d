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

/// Runs `job` on its own thread while a bar named `label` follows `progress` (a fraction of
/// 1), naming the step `what`; returns the job's result and the seconds it took. A job that
/// panics is reported as an error, not passed on.
pub fn run_with_bar<T: Send>(
    label: &str,
    what: &str,
    progress: &cupola_core::progress::Progress,
    job: impl FnOnce() -> T + Send,
) -> Result<(T, f32), String> {
    let bar = Bar::new(label, 1000);
    let out = std::thread::scope(|s| {
        let handle = s.spawn(job);
        // Checked often, so that the time printed is the job's; redrawn ten times a second.
        let mut polls = 0u32;
        while !handle.is_finished() {
            if polls.is_multiple_of(10) {
                bar.step((progress.fraction() * 1000.0) as usize, what);
            }
            polls += 1;
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
        handle
            .join()
            .map_err(|_| format!("{label}: the job stopped unexpectedly"))
    })?;
    Ok((out, bar.finish()))
}
