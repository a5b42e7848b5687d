//! Background jobs: work run on Bevy's [`AsyncComputeTaskPool`] beside the frames, with the
//! [`Progress`] (fraction done and cancel flag) the UI shows and a panic contained.
//!
//! [`Job::spawn`] takes plain synchronous work (the core's functions are); [`Job::poll`]
//! gives its outcome once it is done. Work that panics does not take the app down: its
//! outcome is [`JobPanicked`] with the panic's message, which the feature reports in its
//! window as a failed run. The scene's collision world and the dome's segmentation and
//! development run as jobs; exports, which nobody waits on, run through
//! [`export_in_background`], which contains a panic the same way.

use bevy::tasks::{AsyncComputeTaskPool, Task, futures::check_ready};
use cupola_core::progress::Progress;

/// A job that panicked, with what it said.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct JobPanicked(pub String);

impl std::fmt::Display for JobPanicked {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "the background task stopped unexpectedly: {}", self.0)
    }
}

/// Runs `work`, its panic caught and returned with its message.
fn contained<T>(work: impl FnOnce() -> T) -> Result<T, JobPanicked> {
    // The work owns everything it touches and is dropped whole if it panics: no state it
    // shares with the app is left half-updated (progress and status are behind atomics and a
    // mutex).
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(work)).map_err(|e| {
        JobPanicked(
            e.downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| e.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "no message".into()),
        )
    })
}

/// Writes files into `dir` in the background, nobody waiting on it: `status` says "writing…",
/// then what `write` wrote or why it could not (a panic included).
pub fn export_in_background(
    dir: std::path::PathBuf,
    status: std::sync::Arc<std::sync::Mutex<String>>,
    write: impl FnOnce(&std::path::Path) -> Result<Vec<std::path::PathBuf>, String> + Send + 'static,
) {
    let say = move |s: String| {
        if let Ok(mut status) = status.lock() {
            *status = s;
        }
    };
    say(format!("writing {}…", dir.display()));
    AsyncComputeTaskPool::get()
        .spawn(async move {
            say(match contained(|| write(&dir)) {
                Ok(Ok(files)) => format!("wrote {} files to {}", files.len(), dir.display()),
                Ok(Err(e)) => format!("could not export: {e}"),
                Err(panicked) => format!("could not export: {panicked}"),
            });
        })
        .detach();
}

/// Where a background run stands, as a window shows it.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum RunStatus {
    #[default]
    Idle,
    Running,
    Done,
    Cancelled,
    Failed(String),
}

/// A run on the [`AsyncComputeTaskPool`]: its progress (which carries the cancel flag) and
/// its task.
pub struct Job<T> {
    pub progress: Progress,
    task: Task<Result<T, JobPanicked>>,
}

impl<T: Send + 'static> Job<T> {
    /// Starts `work` in the background; `progress` is what it reports through.
    pub fn spawn(progress: Progress, work: impl FnOnce() -> T + Send + 'static) -> Self {
        let task = AsyncComputeTaskPool::get().spawn(async move { contained(work) });
        Job { progress, task }
    }

    /// The outcome of the job in `slot` once it is done; the slot is then empty.
    pub fn poll(slot: &mut Option<Job<T>>) -> Option<Result<T, JobPanicked>> {
        let outcome = check_ready(&mut slot.as_mut()?.task)?;
        *slot = None;
        Some(outcome)
    }
}
