//! The background computation pool: claims queued sessions from the store,
//! runs the planning core on blocking threads (at most `workers` at once),
//! and stores the results. A computation that errs or exceeds its time
//! budget leaves its session `failed` with a reason; one interrupted by
//! shutdown goes back to `queued` and is computed again at the next start.
//! On a store with leases (PostgreSQL), a heartbeat renews the computation's
//! lease and stores its progress while it runs; a computation whose lease
//! is lost (deleted, or taken over after a stall) stops and stores nothing.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use tokio::sync::Semaphore;
use tokio::task::JoinSet;
use tracing::{error, info, warn, Instrument};

use crate::blocking::run_blocking;
use crate::request::parse_stored_request;
use crate::state::AppState;
use crate::store::analysis::analysis_to_json;
use crate::store::records::{Computed, Job, RowKind};
use crate::store::steps::StepRecord;
use crate::store::StoreError;
use crate::views::status::{Progress, Status};
use crate::views::warnings::session_warnings;
use implicit_goals_core::{Budget, Phase, PlanError, Planner, Stopped};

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
pub async fn run_once(state: &AppState) -> Result<RunOnce, StoreError> {
    Ok(match state.store.claim().await? {
        Some(job) => {
            let id = job.id.clone();
            let span = span_of(&job);
            compute(state, job).instrument(span).await;
            RunOnce::Computed(id)
        }
        None => RunOnce::NothingQueued,
    })
}

/// The log span of a computation, named by what it computes.
fn span_of(job: &Job) -> tracing::Span {
    if job.kind == RowKind::Scenario {
        tracing::info_span!("compute", scenario = %job.id)
    } else {
        tracing::info_span!("compute", session = %job.id)
    }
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
                    let span = span_of(&job);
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
    let lease_lost = Arc::new(AtomicBool::new(false));
    let heartbeat = state
        .store
        .leases()
        .then(|| tokio::spawn(renew_lease(state.clone(), id.clone(), lease_lost.clone())));
    let lost = lease_lost.clone();
    let outcome = run_blocking(move || analyse(&worker_state, &job, &lost)).await;
    if let Some(heartbeat) = heartbeat {
        heartbeat.abort();
    }
    let progress = state.live.computations.progress(&id);
    let mut kept = None;
    let stored = match outcome {
        _ if lease_lost.load(Ordering::Relaxed) => {
            info!("the lease was lost (the session was deleted or taken over); nothing stored");
            Ok(false)
        }
        Ok(Ok((planner, computed))) => {
            let result = persist(state, || state.store.complete(&id, &computed)).await;
            if matches!(result, Ok(true)) {
                kept = Some((planner, computed.warnings.len()));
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
            state.store.requeue(&id).await.map(|()| true)
        }
        Ok(Err(e)) => {
            warn!(error = %e, "computation failed");
            let reason = e.to_string();
            persist(state, || state.store.fail(&id, &reason, progress)).await
        }
        Err(join_error) => {
            error!(error = %join_error, "computation panicked");
            let reason = "internal error during the computation";
            persist(state, || state.store.fail(&id, reason, progress)).await
        }
    };
    match stored {
        Err(e) => error!(error = %e, "cannot store the computation's result"),
        Ok(false) if !lease_lost.load(Ordering::Relaxed) => {
            warn!("the computation's result was not stored: another process holds it now")
        }
        Ok(_) => {}
    }
    state.live.computation_ended(&id, kept);
}

/// Stores a result, riding out a moment's unavailability of the database
/// (a restart, a dropped connection) for up to one lease: what took long
/// to compute is not thrown away for a blip.
async fn persist<F, Fut>(state: &AppState, write: F) -> Result<bool, StoreError>
where
    F: Fn() -> Fut,
    Fut: std::future::Future<Output = Result<bool, StoreError>>,
{
    let give_up = Instant::now() + state.settings.lease;
    loop {
        match write().await {
            Err(e) if e.is_transient() && Instant::now() < give_up => {
                warn!(error = %e, "the database is unavailable; storing the result again shortly");
                tokio::time::sleep(Duration::from_millis(250)).await;
            }
            other => return other,
        }
    }
}

/// The heartbeat of a leased computation: renews the lease every third of
/// it, and stores progress (which other processes show) at most once a
/// second, until aborted or the lease is lost.
async fn renew_lease(state: AppState, id: String, lost: Arc<AtomicBool>) {
    let renew_every = state.settings.lease / 3;
    let tick = renew_every.min(Duration::from_secs(1));
    let mut renewed = Instant::now();
    let mut stored_progress = None;
    loop {
        tokio::time::sleep(tick).await;
        let progress = state.live.computations.progress(&id);
        let moved = progress != stored_progress;
        if !moved && renewed.elapsed() < renew_every {
            continue;
        }
        match state.store.renew(&id, progress.filter(|_| moved)).await {
            Ok(true) => {
                renewed = Instant::now();
                stored_progress = progress;
            }
            Ok(false) => {
                lost.store(true, Ordering::Relaxed);
                return;
            }
            // Tried again at the next tick; the lease outlasts a blip.
            Err(e) => warn!(error = %e, "cannot renew the lease"),
        }
    }
}

/// The blocking part: validate the stored request again, analyse, take the
/// first step, render.
fn analyse(
    state: &AppState,
    job: &Job,
    lease_lost: &AtomicBool,
) -> Result<(Planner, Computed), PlanError> {
    let id = job.id.as_str();
    let (_, task) = parse_stored_request(&job.request, job.kind == RowKind::Scenario)
        .map_err(|e| PlanError::Internal(format!("the stored request does not validate: {e:?}")))?;
    let deadline = Instant::now() + state.settings.computation_timeout;
    let budget_secs = state.settings.computation_timeout.as_secs_f64();
    let mut phases = PhaseClock::default();
    let mut monitor = |phase, done, total| {
        phases.reached(phase);
        state.live.set_progress(id, Progress { phase, done, total });
        if state.shutdown.is_cancelled() {
            return Err(Stopped("the service is shutting down".into()));
        }
        if state.live.computations.is_deleted(id) {
            return Err(Stopped("the session was deleted".into()));
        }
        if lease_lost.load(Ordering::Relaxed) {
            return Err(Stopped("the computation's lease was lost".into()));
        }
        if Instant::now() > deadline {
            return Err(Stopped(format!(
                "the computation exceeded its time budget of {budget_secs} s"
            )));
        }
        Ok(())
    };
    let validation_warnings = task.warnings.clone();
    let budget = Budget {
        deadline: Some(deadline),
        ..state.settings.budget
    };
    let analysed = Planner::analyze(task, budget, &mut monitor);
    phases.ended();
    let mut planner = analysed?;
    let step = planner.step(&[], Some(deadline))?;
    let warnings = session_warnings(&validation_warnings, &planner.analysis().warnings);
    let status = Status::after(&step);
    let progress = state.live.computations.progress(id);
    let computed = Computed {
        status,
        progress,
        analysis: analysis_to_json(planner.analysis()),
        step: StepRecord::of(&step, 0),
        warnings,
    };
    Ok((planner, computed))
}

/// The time a computation spends in each phase, for the operator's metrics.
#[derive(Default)]
struct PhaseClock {
    current: Option<(Phase, Instant)>,
}

impl PhaseClock {
    /// The computation reports `phase`: the previous one, if another, ended.
    fn reached(&mut self, phase: Phase) {
        if self.current.is_some_and(|(now, _)| now == phase) {
            return;
        }
        self.ended();
        self.current = Some((phase, Instant::now()));
    }

    /// The phase it was in ended.
    fn ended(&mut self) {
        if let Some((phase, since)) = self.current.take() {
            crate::measures::phase(phase_name(phase), since.elapsed());
        }
    }
}

fn phase_name(phase: Phase) -> &'static str {
    match phase {
        Phase::Bottlenecks => "bottlenecks",
        Phase::Achievability => "achievability",
        Phase::Strategy => "strategy",
    }
}
