//! Background jobs: a job that panics or fails is reported, and the app lives on.

use bevy::prelude::*;
use cupola::tasks::{Job, JobPanicked};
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
    use cupola::dome::DomeStatus;
    use cupola::dome::development::{DevelopmentPlugin, Developments, RunDevelopment};
    let (mut app, _, _) = super::dome_plugin::app_with(None);
    app.add_plugins(DevelopmentPlugin);
    super::dome_plugin::request(&mut app);
    super::dome_plugin::run_until_finished(&mut app);
    // Inject a fault: the segmentation now names a mesh it was not made of.
    {
        let mut analysis = app.world_mut().resource_mut::<cupola::dome::DomeAnalysis>();
        let old = analysis.result.clone().unwrap();
        let mut mesh = (*old.mesh).clone();
        mesh.indices.truncate(mesh.indices.len() / 2);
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
        w.resource::<Developments>().is_running()
    });
    let developments = app.world().resource::<Developments>();
    match &developments.status {
        DomeStatus::Failed(e) => assert!(e.contains("triangles"), "{e}"),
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
