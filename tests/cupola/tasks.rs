//! Background jobs: a job that panics or fails is reported, and the app lives on.

use bevy::prelude::*;
use cupola::tasks::{Job, JobPanicked, Run, RunStatus};
use cupola_core::progress::Progress;

/// Updates `app` until the job in `slot` is done; its outcome.
fn finish<T: Send + 'static>(app: &mut App, slot: &mut Option<Job<T>>) -> Result<T, JobPanicked> {
    for _ in 0..20_000 {
        app.update();
        if let Some(outcome) = Job::poll(slot) {
            return outcome;
        }
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    panic!("the job never finished");
}

#[test]
fn a_job_that_panics_is_reported_with_its_message_and_the_app_lives_on() {
    let mut app = App::new();
    app.add_plugins(MinimalPlugins);
    app.update();
    let mut slot = Some(Job::spawn(Progress::default(), || -> u32 {
        panic!("injected fault")
    }));
    let outcome = finish(&mut app, &mut slot);
    assert_eq!(outcome, Err(JobPanicked("injected fault".into())));
    assert!(slot.is_none(), "the slot is free for the next run");
    assert!(
        outcome
            .unwrap_err()
            .to_string()
            .contains("stopped unexpectedly")
    );
    // The pool and the app go on: the next job runs and reports its value.
    let mut slot = Some(Job::spawn(Progress::default(), || 6 * 7));
    assert_eq!(finish(&mut app, &mut slot), Ok(42));
    app.update();
}

#[test]
fn a_development_that_fails_is_reported_in_its_window_and_keeps_nothing() {
    use cupola::dome::development::{DevelopmentPlugin, Developments, RunDevelopment};
    let (mut app, _, _) = super::dome_plugin::app_with(None);
    app.add_plugins(DevelopmentPlugin);
    super::dome_plugin::request(&mut app);
    super::dome_plugin::run_until_finished(&mut app);
    // Inject a fault: the segmented surface now has a vertex nowhere.
    {
        let mut analysis = app.world_mut().resource_mut::<cupola::dome::DomeAnalysis>();
        let old = analysis.result.clone().unwrap();
        let mut mesh = (*old.mesh).clone();
        mesh.positions[7] = Vec3::NAN;
        analysis.result = Some(std::sync::Arc::new(cupola::dome::DomeResult {
            entity: old.entity,
            name: old.name.clone(),
            segmentation: old.segmentation.clone(),
            gaussian_scale: old.gaussian_scale,
            mean_scale: old.mean_scale,
            seconds: old.seconds,
            mesh: std::sync::Arc::new(mesh),
        }));
    }
    app.world_mut().write_message(RunDevelopment);
    app.update();
    super::dome_plugin::update_while(&mut app, "the development", |w| {
        w.resource::<Developments>().run.is_running()
    });
    let developments = app.world().resource::<Developments>();
    match &developments.run.status {
        RunStatus::Failed(e) => assert!(e.contains("vertex 7 has a non-finite position"), "{e}"),
        other => panic!("{other:?}"),
    }
    assert!(developments.result.is_none());
    app.update();
}

#[test]
fn an_export_that_panics_says_so_and_one_that_works_counts_its_files() {
    let mut app = App::new();
    app.add_plugins(MinimalPlugins);
    app.update();
    let dir = super::temp_dir("export-in-background");
    let wait = |status: &std::sync::Arc<std::sync::Mutex<String>>| {
        for _ in 0..5000 {
            let s = status.lock().unwrap().clone();
            if !s.starts_with("writing") {
                return s;
            }
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
        panic!("the export never ended");
    };
    let status = std::sync::Arc::new(std::sync::Mutex::new(String::new()));
    cupola::tasks::export_in_background(dir.path().to_owned(), status.clone(), |_| {
        panic!("injected fault")
    });
    let said = wait(&status);
    assert!(
        said.contains("could not export") && said.contains("injected fault"),
        "{said}"
    );
    let status = std::sync::Arc::new(std::sync::Mutex::new(String::new()));
    cupola::tasks::export_in_background(dir.path().to_owned(), status.clone(), |d| {
        let file = d.join("one.txt");
        std::fs::write(&file, "1").map_err(|e| e.to_string())?;
        Ok(vec![file])
    });
    assert_eq!(
        wait(&status),
        format!("wrote 1 files to {}", dir.path().display())
    );
    app.update();
}

/// Updates `app` until `run` has finished; what it gave.
fn finish_run<T: Send + 'static>(app: &mut App, run: &mut Run<T>) -> Option<T> {
    for _ in 0..20_000 {
        app.update();
        let result = run.finish();
        if !run.is_running() {
            return result;
        }
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    panic!("the run never finished");
}

#[test]
fn a_run_starts_cancels_fails_and_finishes_the_same_way_for_every_feature() {
    let mut app = App::new();
    app.add_plugins(MinimalPlugins);
    app.update();
    let mut run: Run<u32> = Run::default();
    assert_eq!(run.status, RunStatus::Idle);
    assert_eq!(run.finish(), None, "nothing to finish before a start");

    // A finished run gives its result once.
    run.start(Progress::default(), || Ok(42));
    assert_eq!(run.status, RunStatus::Running);
    assert!(run.progress().is_some());
    assert_eq!(finish_run(&mut app, &mut run), Some(42));
    assert_eq!(run.status, RunStatus::Done);
    assert_eq!(run.finish(), None);
    assert_eq!(run.progress(), None);

    // Cancel ends a run at once, and its work sees the flag.
    let (release, wait) = std::sync::mpsc::channel::<()>();
    let progress = Progress::default();
    let seen = progress.clone();
    run.start(progress, move || {
        wait.recv().ok();
        if seen.is_cancelled() {
            Err("cancelled".into())
        } else {
            Ok(1)
        }
    });
    run.cancel();
    assert_eq!(run.status, RunStatus::Cancelled);
    assert!(!run.is_running());
    release.send(()).ok();

    // A new start cancels the run in flight; the new one's result is the one given.
    let first = Progress::default();
    let first_seen = first.clone();
    run.start(first, || {
        std::thread::sleep(std::time::Duration::from_millis(50));
        Ok(1)
    });
    run.start(Progress::default(), || Ok(2));
    assert!(first_seen.is_cancelled());
    assert_eq!(finish_run(&mut app, &mut run), Some(2));

    // Work that returns an error fails with its message, unless it was cancelled; a panic
    // fails too, with what it said; a run that cannot start says why.
    run.start(Progress::default(), || Err("no surface".into()));
    assert_eq!(finish_run(&mut app, &mut run), None);
    assert_eq!(run.status, RunStatus::Failed("no surface".into()));
    let progress = Progress::default();
    let inside = progress.clone();
    run.start(progress, move || {
        inside.cancel();
        Err("stopped".into())
    });
    assert_eq!(finish_run(&mut app, &mut run), None);
    assert_eq!(run.status, RunStatus::Cancelled);
    run.start(Progress::default(), || panic!("injected fault"));
    assert_eq!(finish_run(&mut app, &mut run), None);
    assert!(
        matches!(&run.status, RunStatus::Failed(e) if e.contains("injected fault")),
        "{:?}",
        run.status
    );
    run.fail("segment the dome first");
    assert_eq!(
        run.status,
        RunStatus::Failed("segment the dome first".into())
    );
    run.reset();
    assert_eq!(run.status, RunStatus::Idle);
}

#[test]
fn every_feature_s_job_shows_on_the_job_board_and_cancels_from_it() {
    use cupola::dome::{DomeAnalysis, DomePlugin, RunSegmentation};
    use cupola::tasks::{CancelJob, JobBoard};
    let (mut app, _, _) = super::dome_plugin::app_with(None);
    let _ = DomePlugin;
    assert!(app.world().resource::<JobBoard>().running.is_empty());
    app.update();
    app.world_mut().write_message(RunSegmentation);
    app.update();
    let board = app.world().resource::<JobBoard>().clone();
    assert_eq!(board.running.len(), 1, "{board:?}");
    assert_eq!(board.running[0].0, "Segmentation");
    // Cancel from the status bar: the feature's run ends as its own Cancel would end it.
    app.world_mut().write_message(CancelJob("Segmentation"));
    app.update();
    let analysis = app.world().resource::<DomeAnalysis>();
    assert!(!analysis.run.is_running());
    assert_eq!(analysis.run.status, cupola::tasks::RunStatus::Cancelled);
    app.update();
    assert!(app.world().resource::<JobBoard>().running.is_empty());
}
