//! RFC 9457 problem details for every 4xx and 5xx the service sends,
//! including the ones axum and tower-http produce on their own.

use axum::body::Body;
use axum::http::{header, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use serde::Serialize;

pub use crate::problem::Problem;
use implicit_goals_core::FieldError;

/// The media type of problem bodies.
pub const PROBLEM_JSON: &str = "application/problem+json";

#[derive(Serialize)]
struct ProblemBody<'a> {
    #[serde(rename = "type")]
    kind: String,
    title: &'a str,
    status: u16,
    detail: &'a str,
    #[serde(skip_serializing_if = "<[FieldError]>::is_empty")]
    errors: &'a [FieldError],
}

/// The problem type URI for a status: one per kind of failure.
fn problem_type(status: StatusCode) -> String {
    let slug = match status {
        StatusCode::BAD_REQUEST => "malformed-request",
        StatusCode::UNAUTHORIZED => "unauthorized",
        StatusCode::NOT_FOUND => "not-found",
        StatusCode::METHOD_NOT_ALLOWED => "method-not-allowed",
        StatusCode::REQUEST_TIMEOUT => "request-timeout",
        StatusCode::CONFLICT => "conflict",
        StatusCode::PAYLOAD_TOO_LARGE => "payload-too-large",
        StatusCode::UNSUPPORTED_MEDIA_TYPE => "unsupported-media-type",
        StatusCode::UNPROCESSABLE_ENTITY => "validation-error",
        StatusCode::SERVICE_UNAVAILABLE => "unavailable",
        _ if status.is_server_error() => "internal-error",
        _ => "error",
    };
    format!("urn:implicit-goals:problem:{slug}")
}

/// A problem response for `status`.
pub fn problem_response(status: StatusCode, detail: &str, errors: &[FieldError]) -> Response {
    let body = ProblemBody {
        kind: problem_type(status),
        title: status.canonical_reason().unwrap_or("Error"),
        status: status.as_u16(),
        detail,
        errors,
    };
    let bytes = serde_json::to_vec(&body).expect("a problem serializes");
    let mut response = Response::new(Body::from(bytes));
    *response.status_mut() = status;
    response
        .headers_mut()
        .insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
    if status == StatusCode::SERVICE_UNAVAILABLE {
        // Every 503 is worth a retry: say when.
        response
            .headers_mut()
            .insert(header::RETRY_AFTER, HeaderValue::from_static("1"));
    }
    response
}

impl IntoResponse for Problem {
    fn into_response(self) -> Response {
        problem_response(self.status(), self.detail(), self.errors())
    }
}

/// The detail of a 400 that an extractor answered with plain text.
fn rejection_detail(text: &str) -> String {
    // The one path parameter of the API is the session id.
    if text.contains("Invalid UTF-8 in `id`") {
        return crate::operations::bad_id("bytes that are not UTF-8 once percent-decoded")
            .detail()
            .to_owned();
    }
    match text.trim() {
        "" => "the request cannot be read".to_owned(),
        text => format!("the request cannot be read: {text}"),
    }
}

/// Final response layer: any error response that is not a problem body yet
/// (axum's 405, tower-http's timeout or body limit) becomes one.
pub async fn ensure_problem(response: Response) -> Response {
    let status = response.status();
    if !(status.is_client_error() || status.is_server_error()) {
        return response;
    }
    let is_problem = response
        .headers()
        .get(header::CONTENT_TYPE)
        .is_some_and(|v| v.as_bytes().starts_with(PROBLEM_JSON.as_bytes()));
    if is_problem {
        return response;
    }
    let (parts, body) = response.into_parts();
    let detail = match status {
        StatusCode::METHOD_NOT_ALLOWED => "this method is not allowed on this resource".to_owned(),
        StatusCode::REQUEST_TIMEOUT => "the request took too long".to_owned(),
        StatusCode::PAYLOAD_TOO_LARGE => "the request body is too large".to_owned(),
        // An extractor's rejection (a path segment that is not UTF-8 once
        // decoded, say): its text says what is wrong, the reason alone not.
        StatusCode::BAD_REQUEST => match axum::body::to_bytes(body, 4096).await {
            Ok(text) => rejection_detail(&String::from_utf8_lossy(&text)),
            Err(_) => rejection_detail(""),
        },
        _ => status.canonical_reason().unwrap_or("error").to_owned(),
    };
    let mut problem = problem_response(status, &detail, &[]);
    // Keep headers such as `Allow` on a 405.
    for (name, value) in &parts.headers {
        if name != header::CONTENT_TYPE && name != header::CONTENT_LENGTH {
            problem.headers_mut().insert(name.clone(), value.clone());
        }
    }
    problem
}
