//! Background jobs: work run on Bevy's [`AsyncComputeTaskPool`] beside the frames, with the
//! [`Progress`] (fraction done and cancel flag) the UI shows and a panic contained.
//!
//! [`Job::spawn`] takes plain synchronous work (the core's functions are); [`Job::poll`]
//! gives its outcome once it is done. Work that panics does not take the app down: its
//! outcome is [`JobPanicked`] with the panic's message, which the feature reports in its
//! window as a failed run. The scene's collision world is a bare job.
//!
//! A feature's run that the user starts and cancels is a [`Run`]: the job in flight and the
//! [`RunStatus`] of the last one, with one lifecycle for every feature (the dome's
//! segmentation and development, the survey's reconstruction, a proposal's deviation map,
//! the bake): a new start cancels the run in flight, Cancel ends it at once (the work stops
//! at its next check of the flag), and a finished run gives its result once. Exports, which
//! nobody waits on, run through [`export_in_background`], which contains a panic the same way.
//!
//! Every feature's run also shows in one place, the status bar: a feature lists its resource
//! with [`list_on_job_board`], the [`JobBoard`] holds what is running each frame (name and
//! progress) and [`CancelJob`] with a job's name cancels it, as the feature's own Cancel does.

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

/// A feature's background run: the job in flight, if any, and how the last one stands.
pub struct Run<T, E = String> {
    pub status: RunStatus,
    job: Option<Job<Result<T, E>>>,
}

impl<T, E> Default for Run<T, E> {
    fn default() -> Self {
        Run {
            status: RunStatus::Idle,
            job: None,
        }
    }
}

impl<T: Send + 'static, E: std::fmt::Display + Send + 'static> Run<T, E> {
    /// Starts `work`, reporting through `progress`; a run in flight is cancelled first.
    pub fn start(
        &mut self,
        progress: Progress,
        work: impl FnOnce() -> Result<T, E> + Send + 'static,
    ) {
        self.stop();
        self.job = Some(Job::spawn(progress, work));
        self.status = RunStatus::Running;
    }

    /// A run that cannot start, and why; a run in flight is cancelled.
    pub fn fail(&mut self, why: impl Into<String>) {
        self.stop();
        self.status = RunStatus::Failed(why.into());
    }

    /// Cancels the run in flight, if any: it ends now as cancelled, and nothing of it is kept.
    pub fn cancel(&mut self) {
        if self.stop() {
            self.status = RunStatus::Cancelled;
        }
    }

    /// Cancels the run in flight, if any, and forgets how the last one ended (another scene).
    pub fn reset(&mut self) {
        self.stop();
        self.status = RunStatus::Idle;
    }

    /// Signals the job in flight to stop and lets it go; whether there was one.
    fn stop(&mut self) -> bool {
        let job = self.job.take();
        if let Some(job) = &job {
            job.progress.cancel();
        }
        job.is_some()
    }

    pub fn is_running(&self) -> bool {
        self.job.is_some()
    }

    /// The fraction done of the run in flight.
    pub fn progress(&self) -> Option<f32> {
        self.job.as_ref().map(|j| j.progress.fraction())
    }

    /// The result of the run once it has finished, given once; the status says how it ended
    /// (work that returned an error after its progress was cancelled counts as cancelled).
    pub fn finish(&mut self) -> Option<T> {
        let cancelled = self.job.as_ref()?.progress.clone();
        match Job::poll(&mut self.job)? {
            Ok(Ok(result)) => {
                self.status = RunStatus::Done;
                Some(result)
            }
            Ok(Err(_)) if cancelled.is_cancelled() => {
                self.status = RunStatus::Cancelled;
                None
            }
            Ok(Err(e)) => {
                self.status = RunStatus::Failed(e.to_string());
                None
            }
            Err(panicked) => {
                self.status = RunStatus::Failed(panicked.to_string());
                None
            }
        }
    }
}

/// What is running in the background this frame, for the status bar: each job's name and
/// fraction done, in the order the features listed themselves.
#[derive(bevy::prelude::Resource, Default, Clone, Debug, PartialEq)]
pub struct JobBoard {
    pub running: Vec<(&'static str, f32)>,
}

/// Cancel the running job of this name (a [`JobBoard`] entry's).
#[derive(bevy::prelude::Message, Clone, Copy, Debug, PartialEq, Eq)]
pub struct CancelJob(pub &'static str);

/// A feature's resource whose run shows on the [`JobBoard`].
pub trait BoardRun:
    bevy::prelude::Resource + bevy::prelude::Component<Mutability = bevy::ecs::component::Mutable>
{
    /// The job's name in the user's words ("Segmentation", "Bake").
    const JOB: &'static str;
    fn progress(&self) -> Option<f32>;
    fn cancel(&mut self);
}

/// Implements [`BoardRun`] for a feature's resource whose run is its field `run`, under the
/// job name given.
macro_rules! board_run {
    ($resource:ty, $job:literal) => {
        impl $crate::tasks::BoardRun for $resource {
            const JOB: &'static str = $job;
            fn progress(&self) -> Option<f32> {
                self.run.progress()
            }
            fn cancel(&mut self) {
                self.run.cancel();
            }
        }
    };
}
pub(crate) use board_run;

/// Lists the run of resource `R` on the [`JobBoard`] and lets [`CancelJob`] stop it.
pub fn list_on_job_board<R: BoardRun>(app: &mut bevy::prelude::App) {
    use bevy::prelude::*;
    if !app.world().contains_resource::<JobBoard>() {
        app.init_resource::<JobBoard>()
            .add_systems(First, clear_job_board);
    }
    app.add_message::<CancelJob>()
        .add_systems(Last, (cancel_listed::<R>, list_running::<R>).chain());
}

fn clear_job_board(mut board: bevy::prelude::ResMut<JobBoard>) {
    board.running.clear();
}

fn list_running<R: BoardRun>(
    run: Option<bevy::prelude::Res<R>>,
    mut board: bevy::prelude::ResMut<JobBoard>,
) {
    if let Some(f) = run.and_then(|r| r.progress()) {
        board.running.push((R::JOB, f));
    }
}

fn cancel_listed<R: BoardRun>(
    mut requests: bevy::prelude::MessageReader<CancelJob>,
    run: Option<bevy::prelude::ResMut<R>>,
) {
    let asked = requests.read().any(|c| c.0 == R::JOB);
    if asked && let Some(mut run) = run {
        run.cancel();
    }
}
