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
use crate::planning::{Budget, PlanError, Planner, Step, Stopped};
use crate::request::parse_session_request;
use crate::session::{results_view, step_view, Progress, Status};
use crate::store::{Computed, Job};

/// How often the worker looks for queued sessions without being woken.
const POLL_INTERVAL: Duration = Duration::from_secs(2);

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

async fn compute(state: &AppState, job: Job) {
    let started = Instant::now();
    let worker_state = state.clone();
    let id = job.id.clone();
    let span = tracing::Span::current();
    let outcome = tokio::task::spawn_blocking(move || {
        span.in_scope(|| analyse(&worker_state, &job.id, &job.request))
    })
    .await;
    let progress = state
        .live
        .progress(&id)
        .map(|p| serde_json::to_string(&p).expect("progress serializes"));
    let stored = match outcome {
        Ok(Ok((planner, computed))) => {
            let result = state.store.complete(&id, &computed).await;
            if result.is_ok() && !state.live.is_deleted(&id) {
                state
                    .live
                    .keep_planner(&id, planner, state.settings.planner_cache);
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
            state
                .store
                .fail(&id, &e.to_string(), progress.as_deref())
                .await
        }
        Err(join_error) => {
            error!(error = %join_error, "computation panicked");
            state
                .store
                .fail(
                    &id,
                    "internal error during the computation",
                    progress.as_deref(),
                )
                .await
        }
    };
    if let Err(e) = stored {
        error!(error = %e, "cannot store the computation's result");
    }
    state.live.clear_progress(&id);
    state.live.clear_deleted(&id);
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
    let mut warnings = problem.warnings.clone();
    let budget = Budget {
        deadline: Some(deadline),
        ..state.settings.budget
    };
    let mut planner = Planner::analyze(problem, budget, &mut monitor)?;
    planner.set_deadline(Some(deadline));
    let step = planner.step(&[])?;
    planner.set_deadline(None);
    warnings.extend(planner.analysis().warnings.iter().cloned());
    let status = match step {
        Step::Ask { .. } => Status::AwaitingAnswer,
        Step::Finished(_) => Status::Finished,
    };
    let progress = state.live.progress(id);
    let computed = Computed {
        status,
        progress: serde_json::to_string(&progress).expect("progress serializes"),
        analysis: serde_json::to_string(planner.analysis()).expect("analysis serializes"),
        results: serde_json::to_string(&results_view(&planner)).expect("results serialize"),
        step: serde_json::to_string(&step_view(&planner, &step, 0)).expect("step serializes"),
        warnings: serde_json::to_string(&warnings).expect("warnings serialize"),
    };
    Ok((planner, computed))
}
