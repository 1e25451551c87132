//! `GET /metrics` (the operator's), and the record of every request it
//! counts: by method, the route template it matched (one label for every
//! path that matched none) and status, with its duration.

use std::time::Instant;

use axum::extract::{MatchedPath, Request, State};
use axum::http::header;
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use crate::measures;
use crate::problem::Problem;
use crate::state::AppState;

/// Records a request once answered.
pub async fn record(request: Request, next: Next) -> Response {
    let started = Instant::now();
    let method = request.method().to_string();
    let route = (request.extensions().get::<MatchedPath>())
        .map_or(measures::UNMATCHED.to_owned(), |p| p.as_str().to_owned());
    let response = next.run(request).await;
    measures::request(
        &method,
        &route,
        response.status().as_u16(),
        started.elapsed(),
    );
    response
}

/// `GET /metrics`: Prometheus's text format, with the stored rows by
/// status and the computations running here counted now.
pub async fn metrics(State(state): State<AppState>) -> Result<Response, Problem> {
    let handle = measures::handle();
    let counts = state.store.status_counts().await?;
    let named: Vec<(&'static str, i64)> = counts.iter().map(|(s, n)| (s.as_str(), *n)).collect();
    measures::sessions_by_status(&named);
    measures::computations_running(state.live.computations.count());
    Ok((
        [(
            header::CONTENT_TYPE,
            "text/plain; version=0.0.4; charset=utf-8",
        )],
        handle.render(),
    )
        .into_response())
}
