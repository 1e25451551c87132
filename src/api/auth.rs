//! Who may call which route (docs/api.md, Keys): the key a request carries
//! (`Authorization: Bearer`) is resolved to an [`Access`], which the route's
//! needs are checked against before the handler runs; handlers that check
//! more (a join names its scenario in the body) find it in the request's
//! extensions. CORS for browser front ends. Health, readiness, the OpenAPI
//! document and the page stay open.

use axum::extract::{MatchedPath, Request, State};
use axum::http::{header, HeaderValue, Method};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use tower_http::cors::{AllowOrigin, CorsLayer};

use crate::operations::{permit, resolve, Access, Needs};
use crate::problem::Problem;
use crate::state::AppState;

/// The key of a request's `Authorization: Bearer <key>`; `Err` for a
/// header of another form.
fn bearer(request: &Request) -> Result<Option<&str>, Problem> {
    let Some(value) = request.headers().get(header::AUTHORIZATION) else {
        return Ok(None);
    };
    (value.to_str().ok())
        .and_then(|v| v.strip_prefix("Bearer "))
        .map(|key| Some(key.trim()))
        .ok_or_else(|| {
            Problem::unauthorized("the Authorization header takes the form `Bearer <key>`")
        })
}

/// What the route a request matched needs of who sends it.
fn needs<'a>(method: &Method, template: &str, path: &'a str) -> Needs<'a> {
    // `/v1/{sessions|scenarios}/{id}/…`: the id is the fourth segment.
    let id = path.split('/').nth(3).unwrap_or("");
    let reading = method == Method::GET;
    match template {
        "/v1/sessions" if method == Method::POST => Needs::Join,
        "/v1/sessions/{id}"
        | "/v1/sessions/{id}/query"
        | "/v1/sessions/{id}/questions"
        | "/v1/sessions/{id}/policy"
        | "/v1/sessions/{id}/events"
            if reading =>
        {
            Needs::Session(id)
        }
        "/v1/sessions/{id}/answers" if method == Method::POST => Needs::Session(id),
        "/v1/sessions/{id}/answers/{state}"
            if method == Method::PUT || method == Method::DELETE =>
        {
            Needs::Session(id)
        }
        "/v1/sessions/{id}/request" if reading => Needs::Drawing(id),
        "/v1/scenarios/{id}/join" if reading => Needs::JoinView(id),
        _ => Needs::Operator,
    }
}

/// Resolves the request's key and lets it through to its route only if
/// the key opens it: `401` without a key where one is needed or with one
/// that opens nothing, `403` with a key for something else.
pub async fn require_key(
    State(state): State<AppState>,
    mut request: Request,
    next: Next,
) -> Response {
    let access = match bearer(&request) {
        Ok(key) => resolve(&state, key).await,
        Err(problem) => Err(problem),
    };
    let template = (request.extensions().get::<MatchedPath>()).map_or("", MatchedPath::as_str);
    let checked = access.and_then(|access| {
        permit(
            &access,
            needs(request.method(), template, request.uri().path()),
        )?;
        Ok(access)
    });
    match checked {
        Ok(access) => {
            request.extensions_mut().insert(access);
            next.run(request).await
        }
        Err(problem) => problem.into_response(),
    }
}

/// Lets only the operator through (`/mcp`).
pub async fn require_operator(
    State(state): State<AppState>,
    request: Request,
    next: Next,
) -> Response {
    let access = match bearer(&request) {
        Ok(key) => resolve(&state, key).await,
        Err(problem) => Err(problem),
    };
    match access.and_then(|access| permit(&access, Needs::Operator)) {
        Ok(()) => next.run(request).await,
        Err(problem) => problem.into_response(),
    }
}

/// The access [`require_key`] found, for a handler that checks more.
pub fn access_of(extensions: &axum::http::Extensions) -> Access {
    // Every `/v1` route runs behind `require_key`, which inserts it.
    extensions
        .get::<Access>()
        .cloned()
        .unwrap_or(Access::Operator)
}

/// CORS for the configured origins (none: no CORS headers at all).
pub fn cors(origins: &[String]) -> CorsLayer {
    let origins: Vec<HeaderValue> = origins
        .iter()
        .filter_map(|o| HeaderValue::from_str(o.trim()).ok())
        .collect();
    CorsLayer::new()
        .allow_origin(AllowOrigin::list(origins))
        .allow_methods([Method::GET, Method::POST, Method::DELETE])
        .allow_headers([header::CONTENT_TYPE, header::AUTHORIZATION])
        .expose_headers([
            header::LOCATION,
            header::RETRY_AFTER,
            header::LINK,
            header::ETAG,
        ])
}

#[cfg(test)]
mod tests {
    use super::needs;
    use crate::operations::Needs;
    use axum::http::Method;

    #[test]
    fn a_routes_needs_name_its_id() {
        let path = "/v1/sessions/abc/query";
        assert!(matches!(
            needs(&Method::GET, "/v1/sessions/{id}/query", path),
            Needs::Session("abc")
        ));
        assert!(matches!(
            needs(&Method::DELETE, "/v1/sessions/{id}", "/v1/sessions/abc"),
            Needs::Operator
        ));
        assert!(matches!(
            needs(
                &Method::GET,
                "/v1/scenarios/{id}/join",
                "/v1/scenarios/s1/join"
            ),
            Needs::JoinView("s1")
        ));
        assert!(matches!(
            needs(&Method::GET, "/v1/scenarios/{id}", "/v1/scenarios/s1"),
            Needs::Operator
        ));
    }
}
