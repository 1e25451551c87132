//! The background computation pool: claims queued sessions from the store,
//! runs the planning core on blocking threads (at most `workers` at once),
//! and stores the results. A computation that errs or exceeds its time
//! budget leaves its session `failed` with a reason; one interrupted by
//! shutdown goes back to `queued` and is computed again at the next start.

use std::sync::Arc;
use std::time::{Duration, Instant};

use tokio::sync::Semaphore;
use tokio::task::JoinSet;
use tracing::{error, info, warn, Instrument};

use crate::app::AppState;
use crate::blocking::run_blocking;
use crate::planning::{Budget, PlanError, Planner, Step, Stopped};
use crate::request::parse_session_request;
use crate::session::{results_view, step_view, Progress, Status};
use crate::store::{Computed, Job};
use crate::stored::analysis_to_json;
use crate::warnings::session_warnings;

/// How often the worker looks for queued sessions without being woken.
const POLL_INTERVAL: Duration = Duration::from_secs(2);

/// What one [`run_once`] did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RunOnce {
    /// Computed this session (its result, or its failure, is stored).
    Computed(String),
    /// No session was queued.
    NothingQueued,
}

/// Claims one queued session and computes it, here and now: the step the
/// background loop repeats, for tests and tools that want a computation
/// finished before they go on.
pub async fn run_once(state: &AppState) -> Result<RunOnce, sqlx::Error> {
    Ok(match state.store.claim().await? {
        Some(job) => {
            let id = job.id.clone();
            compute(state, job)
                .instrument(tracing::info_span!("compute", session = %id))
                .await;
            RunOnce::Computed(id)
        }
        None => RunOnce::NothingQueued,
    })
}

/// Runs until shutdown, then waits for the computations in flight to store
/// their state.
pub async fn run(state: AppState) {
    let permits = Arc::new(Semaphore::new(state.settings.workers.max(1)));
    let mut running = JoinSet::new();
    loop {
        while let Ok(permit) = permits.clone().try_acquire_owned() {
            match state.store.claim().await {
                Ok(Some(job)) => {
                    let state = state.clone();
                    let span = tracing::info_span!("compute", session = %job.id);
                    running.spawn(
                        async move {
                            compute(&state, job).await;
                            drop(permit);
                            state.wake.notify_one();
                        }
                        .instrument(span),
                    );
                }
                Ok(None) => break,
                Err(e) => {
                    error!(error = %e, "cannot claim a queued session");
                    break;
                }
            }
        }
        while running.try_join_next().is_some() {}
        tokio::select! {
            _ = state.shutdown.cancelled() => break,
            _ = state.wake.notified() => {}
            _ = tokio::time::sleep(POLL_INTERVAL) => {}
        }
    }
    while running.join_next().await.is_some() {}
}

/// Computes a claimed session and stores what came of it.
async fn compute(state: &AppState, job: Job) {
    let started = Instant::now();
    let worker_state = state.clone();
    let id = job.id.clone();
    state.live.computation_started(&id);
    let outcome = run_blocking(move || analyse(&worker_state, &job.id, &job.request)).await;
    let progress = state.live.progress(&id);
    let mut kept = None;
    let stored = match outcome {
        Ok(Ok((planner, computed))) => {
            let result = state.store.complete(&id, &computed).await;
            if result.is_ok() {
                kept = Some(planner);
            }
            info!(
                elapsed_ms = started.elapsed().as_millis() as u64,
                status = computed.status.as_str(),
                "computed"
            );
            result
        }
        Ok(Err(PlanError::Stopped(_))) if state.shutdown.is_cancelled() => {
            info!("interrupted by shutdown; queued again");
            state.store.requeue(&id).await
        }
        Ok(Err(e)) => {
            warn!(error = %e, "computation failed");
            state.store.fail(&id, &e.to_string(), progress).await
        }
        Err(join_error) => {
            error!(error = %join_error, "computation panicked");
            state
                .store
                .fail(&id, "internal error during the computation", progress)
                .await
        }
    };
    if let Err(e) = stored {
        error!(error = %e, "cannot store the computation's result");
    }
    state.live.computation_ended(&id, kept);
}

/// The blocking part: validate the stored request again, analyse, take the
/// first step, render.
fn analyse(state: &AppState, id: &str, request: &str) -> Result<(Planner, Computed), PlanError> {
    let (_, problem) = parse_session_request(request.as_bytes(), &crate::planning::Limits::NONE)
        .map_err(|e| PlanError::Internal(format!("the stored request does not validate: {e:?}")))?;
    let deadline = Instant::now() + state.settings.computation_timeout;
    let budget_secs = state.settings.computation_timeout.as_secs_f64();
    let mut monitor = |phase, done, total| {
        state.live.set_progress(id, Progress { phase, done, total });
        if state.shutdown.is_cancelled() {
            return Err(Stopped("the service is shutting down".into()));
        }
        if state.live.is_deleted(id) {
            return Err(Stopped("the session was deleted".into()));
        }
        if Instant::now() > deadline {
            return Err(Stopped(format!(
                "the computation exceeded its time budget of {budget_secs} s"
            )));
        }
        Ok(())
    };
    let validation_warnings = problem.warnings.clone();
    let budget = Budget {
        deadline: Some(deadline),
        ..state.settings.budget
    };
    let mut planner = Planner::analyze(problem, budget, &mut monitor)?;
    let step = planner.step(&[], Some(deadline))?;
    let warnings = session_warnings(&validation_warnings, &planner.analysis().warnings);
    let status = match step {
        Step::Ask { .. } => Status::AwaitingAnswer,
        Step::Finished(_) => Status::Finished,
    };
    let progress = state.live.progress(id);
    let computed = Computed {
        status,
        progress,
        analysis: analysis_to_json(planner.analysis()),
        results: results_view(&planner),
        step: step_view(&planner, &step, 0),
        warnings,
    };
    Ok((planner, computed))
}
