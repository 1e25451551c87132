//! The HTTP API: the router, its layers and the small routes.

pub mod auth;
pub mod error;
pub mod events;
pub mod extract;
pub mod metrics;
pub mod scenarios;
pub mod sessions;
pub mod wait;

use axum::extract::{DefaultBodyLimit, State};
use axum::http::{header, HeaderName, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post, put};
use axum::{middleware, Json, Router};
use serde_json::json;
use tower_http::request_id::{MakeRequestUuid, PropagateRequestIdLayer, SetRequestIdLayer};
use tower_http::trace::TraceLayer;

use crate::problem::Problem;
use crate::state::AppState;

/// The OpenAPI description served at `/openapi.yaml`.
pub const OPENAPI_YAML: &str = include_str!("../../openapi.yaml");

/// Every route, as (method, OpenAPI path); the OpenAPI test checks both ways.
pub const ROUTES: &[(&str, &str)] = &[
    ("post", "/v1/sessions"),
    ("get", "/v1/sessions/{id}"),
    ("delete", "/v1/sessions/{id}"),
    ("get", "/v1/sessions/{id}/query"),
    ("post", "/v1/sessions/{id}/answers"),
    ("put", "/v1/sessions/{id}/answers/{state}"),
    ("delete", "/v1/sessions/{id}/answers/{state}"),
    ("get", "/v1/sessions/{id}/policy"),
    ("get", "/v1/sessions/{id}/events"),
    ("get", "/v1/sessions/{id}/request"),
    ("get", "/v1/sessions/{id}/questions"),
    ("post", "/v1/scenarios"),
    ("get", "/v1/scenarios/{id}"),
    ("delete", "/v1/scenarios/{id}"),
    ("get", "/v1/scenarios/{id}/sessions"),
    ("get", "/v1/scenarios/{id}/prior"),
    ("get", "/v1/scenarios/{id}/request"),
    ("get", "/v1/scenarios/{id}/events"),
    ("get", "/v1/scenarios/{id}/join"),
    ("post", "/v1/scenarios/{id}/join-key"),
    ("post", "/v1/scenarios/{id}/close"),
    ("get", "/healthz"),
    ("get", "/readyz"),
    ("get", "/metrics"),
    ("get", "/openapi.yaml"),
    ("get", "/"),
    ("get", "/assets/{name}"),
];

/// Routes that `openapi.yaml` names but does not describe, with the reason.
pub const OUTSIDE_OPENAPI: &[(&str, &str, &str)] = &[(
    "post",
    "/mcp",
    "the Model Context Protocol (streamable HTTP, JSON-RPC bodies) is described by its own \
     specification and by `tools/list`, not by OpenAPI",
)];

/// The application router with all its layers.
pub fn router(state: AppState) -> Router {
    // Counting starts with the service, not at the first scrape.
    crate::measures::handle();
    let request_id = HeaderName::from_static("x-request-id");
    let trace = TraceLayer::new_for_http().make_span_with(|request: &axum::http::Request<_>| {
        let id = request
            .headers()
            .get("x-request-id")
            .and_then(|v| v.to_str().ok())
            .unwrap_or("");
        tracing::info_span!("request", method = %request.method(), path = %request.uri().path(), request_id = %id)
    });
    let v1 = Router::new()
        .route("/v1/sessions", post(sessions::create))
        .route(
            "/v1/sessions/{id}",
            get(sessions::get).delete(sessions::delete),
        )
        .route("/v1/sessions/{id}/query", get(sessions::query))
        .route("/v1/sessions/{id}/answers", post(sessions::answer))
        .route(
            "/v1/sessions/{id}/answers/{state}",
            put(sessions::change_answer).delete(sessions::withdraw_answer),
        )
        .route("/v1/sessions/{id}/policy", get(sessions::policy))
        .route("/v1/sessions/{id}/events", get(events::events))
        .route("/v1/sessions/{id}/request", get(sessions::session_request))
        .route("/v1/sessions/{id}/questions", get(sessions::questions))
        .route("/v1/scenarios", post(scenarios::create))
        .route(
            "/v1/scenarios/{id}",
            get(scenarios::get).delete(scenarios::delete),
        )
        .route("/v1/scenarios/{id}/sessions", get(scenarios::sessions))
        .route("/v1/scenarios/{id}/prior", get(scenarios::prior))
        .route("/v1/scenarios/{id}/request", get(scenarios::request))
        .route("/v1/scenarios/{id}/events", get(events::scenario_events))
        .route("/v1/scenarios/{id}/join", get(scenarios::join_view))
        .route(
            "/v1/scenarios/{id}/join-key",
            post(scenarios::replace_join_key),
        )
        .route("/v1/scenarios/{id}/close", post(scenarios::close))
        .route("/metrics", get(metrics::metrics))
        .route_layer(middleware::from_fn_with_state(
            state.clone(),
            auth::require_key,
        ))
        .layer(middleware::map_response(revalidate));
    let cors = auth::cors(&state.settings.cors_origins);
    let api = Router::new()
        .merge(v1)
        .route("/healthz", get(healthz))
        .route("/readyz", get(readyz))
        .route("/openapi.yaml", get(openapi))
        .route("/", get(crate::web::page))
        .route("/assets/{name}", get(crate::web::assets))
        .fallback(not_found)
        .layer(middleware::from_fn(metrics::record))
        .layer(DefaultBodyLimit::max(state.settings.body_limit))
        .layer(middleware::from_fn_with_state(
            state.clone(),
            wait::deadline,
        ))
        .layer(middleware::map_response(error::ensure_problem));
    // MCP answers protocol errors in its own JSON-RPC bodies, so its route
    // stays outside the layer that makes every error a problem body; it
    // has the same token, body limit (the service's own) and deadline.
    let mcp = Router::new()
        .route_service("/mcp", crate::mcp::http_service(&state))
        .route_layer(middleware::from_fn_with_state(
            state.clone(),
            auth::require_operator,
        ))
        .layer(middleware::from_fn_with_state(
            state.clone(),
            wait::deadline,
        ));
    Router::new()
        .merge(api)
        .merge(mcp)
        .layer(PropagateRequestIdLayer::new(request_id.clone()))
        .layer(trace)
        .layer(SetRequestIdLayer::new(request_id, MakeRequestUuid))
        .layer(cors)
        .with_state(state)
}

/// Sessions change under the same URL, so a browser must ask again before
/// it reuses what it has: `Cache-Control: no-cache` on every `/v1`
/// response that does not say otherwise.
async fn revalidate(mut response: Response) -> Response {
    response
        .headers_mut()
        .entry(header::CACHE_CONTROL)
        .or_insert(HeaderValue::from_static("no-cache"));
    response
}

async fn healthz() -> Json<serde_json::Value> {
    Json(json!({"status": "ok"}))
}

async fn readyz(State(state): State<AppState>) -> Result<Json<serde_json::Value>, Problem> {
    match state.store.ping().await {
        Ok(()) => Ok(Json(json!({"status": "ready"}))),
        Err(e) => {
            tracing::error!(error = %e, "database not ready");
            Err(Problem::new(
                StatusCode::SERVICE_UNAVAILABLE,
                "the database does not answer",
            ))
        }
    }
}

async fn openapi() -> impl IntoResponse {
    ([(header::CONTENT_TYPE, "application/yaml")], OPENAPI_YAML)
}

async fn not_found() -> Problem {
    Problem::not_found("no such route")
}
