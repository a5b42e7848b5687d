//! Progress on the command line, on stderr so that a command's own output stays clean: on a
//! terminal an `indicatif` bar (`label [#####.....] 52% 1.3 s step`); into a log or a pipe,
//! plain lines — one as each step begins, one at each quarter of the way, one when it is done
//! — so a log carries no frames.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::Instant;

/// Progress through a sequence of named steps.
pub struct Bar {
    label: String,
    start: Instant,
    total: usize,
    /// The bar, where stderr is a terminal.
    bar: Option<ProgressBar>,
    /// The step and the quarter of the way last written as a line, where it is not.
    last: Mutex<(String, usize)>,
}

impl Bar {
    pub fn new(label: &str, total: usize) -> Bar {
        Bar::to(label, total, std::io::stderr().is_terminal())
    }

    /// A bar drawn on a terminal when `terminal`, else written as lines.
    fn to(label: &str, total: usize, terminal: bool) -> Bar {
        let total = total.max(1);
        let bar = terminal.then(|| {
            let style = ProgressStyle::with_template(
                "{prefix} [{bar:30}] {percent:>3}% {elapsed:>5} {wide_msg}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("#>.");
            ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::stderr())
                .with_style(style)
                .with_prefix(label.to_owned())
        });
        Bar {
            label: label.to_owned(),
            start: Instant::now(),
            total,
            bar,
            last: Mutex::new((String::new(), 0)),
        }
    }

    /// After `done` of the steps, naming the current one: the bar redrawn, or a line when
    /// the step is a new one.
    pub fn step(&self, done: usize, what: &str) {
        match &self.bar {
            Some(bar) => {
                bar.set_position(done.min(self.total) as u64);
                bar.set_message(what.to_owned());
            }
            None => {
                for line in self.lines_for(done, what) {
                    eprintln!("{line}");
                }
            }
        }
    }

    /// The lines to write after `done` steps in step `what`: the step's name where it is not
    /// the one last written, and the quarter of the way reached where it is a new one.
    fn lines_for(&self, done: usize, what: &str) -> Vec<String> {
        let mut last = self.last.lock().unwrap_or_else(|e| e.into_inner());
        let mut lines = Vec::new();
        if last.0 != what {
            last.0 = what.to_owned();
            lines.push(format!("{}: {what}", self.label));
        }
        let quarter = (done.min(self.total) * 4 / self.total).min(3);
        if quarter > last.1 {
            last.1 = quarter;
            lines.push(format!("{}: {}%", self.label, quarter * 25));
        }
        lines
    }

    /// Ends the bar (or writes the closing line); returns the elapsed seconds.
    pub fn finish(&self) -> f32 {
        let seconds = self.start.elapsed().as_secs_f32();
        match &self.bar {
            Some(bar) => {
                bar.set_position(self.total as u64);
                bar.finish_with_message("done");
            }
            None => eprintln!("{}: done in {seconds:.1} s", self.label),
        }
        seconds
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn into_a_log_each_step_is_one_line_and_no_frame() {
        let bar = Bar::to("bake", 100, false);
        assert!(bar.bar.is_none());
        assert_eq!(bar.lines_for(0, "texels"), ["bake: texels"]);
        // The same step again, as the bar would redraw it ten times a second: no line.
        assert!(bar.lines_for(10, "texels").is_empty());
        assert_eq!(bar.lines_for(30, "rays"), ["bake: rays", "bake: 25%"]);
        assert!(bar.lines_for(40, "rays").is_empty());
        assert_eq!(bar.lines_for(99, "rays"), ["bake: 75%"]);
        assert!(Bar::to("bake", 10, true).bar.is_some());
    }
}
