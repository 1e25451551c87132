//! What the service counts for its operator, in Prometheus's text format
//! through `metrics` and `metrics-exporter-prometheus`: every metric's name
//! and meaning here, recorded where it happens, rendered by `GET /metrics`.
//! One recorder serves the process (the `metrics` macros record into the
//! global one); it is installed on first use.

use std::sync::OnceLock;
use std::time::Duration;

use metrics::{counter, describe_counter, describe_gauge, describe_histogram, gauge, histogram};
use metrics_exporter_prometheus::{PrometheusBuilder, PrometheusHandle};

/// Requests answered, by method, route template and status.
pub const REQUESTS: &str = "http_requests_total";
/// Seconds to answer a request, by method and route template.
pub const REQUEST_SECONDS: &str = "http_request_duration_seconds";
/// Sessions and scenarios stored, by status (set at each scrape).
pub const SESSIONS: &str = "implicit_goals_sessions";
/// Computations running in this process.
pub const COMPUTATIONS: &str = "implicit_goals_computations_running";
/// Seconds a computation spent in each phase.
pub const PHASE_SECONDS: &str = "implicit_goals_computation_phase_seconds";
/// Answers committed.
pub const ANSWERS: &str = "implicit_goals_answers_committed_total";
/// Writes committed together, by what they are.
pub const BATCH: &str = "implicit_goals_commit_batch_size";
/// Planner lookups of sessions, by whether the cache had it.
pub const PLANNERS: &str = "implicit_goals_planner_cache_total";
/// Fits of scenarios' priors.
pub const REFITS: &str = "implicit_goals_refits_total";
/// Failed store operations, by whether they were transient.
pub const STORE_ERRORS: &str = "implicit_goals_store_errors_total";

/// The label of a request whose path no route matches: one, so that a
/// scanner cannot create series.
pub const UNMATCHED: &str = "unmatched";

/// The process's recorder, installed (and its metrics described) once.
pub fn handle() -> &'static PrometheusHandle {
    static HANDLE: OnceLock<PrometheusHandle> = OnceLock::new();
    HANDLE.get_or_init(|| {
        let handle = PrometheusBuilder::new()
            .set_buckets(&[0.001, 0.005, 0.01, 0.05, 0.1, 0.5, 1.0, 5.0, 25.0])
            .expect("fixed buckets")
            .install_recorder()
            .expect("the only metrics recorder of the process");
        describe();
        handle
    })
}

fn describe() {
    describe_counter!(
        REQUESTS,
        "Requests answered, by method, route template and status."
    );
    describe_histogram!(
        REQUEST_SECONDS,
        metrics::Unit::Seconds,
        "Time to answer a request."
    );
    describe_gauge!(SESSIONS, "Sessions and scenarios stored, by status.");
    describe_gauge!(COMPUTATIONS, "Computations running in this process.");
    describe_histogram!(
        PHASE_SECONDS,
        metrics::Unit::Seconds,
        "Time a computation spent in a phase."
    );
    describe_counter!(ANSWERS, "Answers committed.");
    describe_histogram!(BATCH, "Writes committed in one transaction.");
    describe_counter!(
        PLANNERS,
        "Planner lookups, by whether the cache held the planner."
    );
    describe_counter!(REFITS, "Fits of a scenario's learned prior.");
    describe_counter!(
        STORE_ERRORS,
        "Failed store operations, by whether they were transient."
    );
}

/// A request answered.
pub fn request(method: &str, route: &str, status: u16, took: Duration) {
    let (method, route) = (method.to_owned(), route.to_owned());
    counter!(REQUESTS, "method" => method.clone(), "route" => route.clone(), "status" => status.to_string())
        .increment(1);
    histogram!(REQUEST_SECONDS, "method" => method, "route" => route).record(took.as_secs_f64());
}

/// An answer committed.
pub fn answer_committed() {
    counter!(ANSWERS).increment(1);
}

/// `size` writes of kind `what` committed together.
pub fn batch(what: &'static str, size: usize) {
    histogram!(BATCH, "what" => what).record(size as f64);
}

/// A session's planner looked up: `hit` when the cache held it.
pub fn planner_lookup(hit: bool) {
    counter!(PLANNERS, "result" => if hit { "hit" } else { "miss" }).increment(1);
}

/// A scenario's prior fitted.
pub fn refit() {
    counter!(REFITS).increment(1);
}

/// A store operation failed.
pub fn store_error(transient: bool) {
    counter!(STORE_ERRORS, "transient" => transient.to_string()).increment(1);
}

/// The computations running here now.
pub fn computations_running(running: usize) {
    gauge!(COMPUTATIONS).set(running as f64);
}

/// A computation spent `took` in `phase`.
pub fn phase(phase: &'static str, took: Duration) {
    histogram!(PHASE_SECONDS, "phase" => phase).record(took.as_secs_f64());
}

/// The stored rows by status, as counted at a scrape.
pub fn sessions_by_status(counts: &[(&'static str, i64)]) {
    for (status, count) in counts {
        gauge!(SESSIONS, "status" => *status).set(*count as f64);
    }
}
