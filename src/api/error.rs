//! The last layer of the router: every 4xx and 5xx that is not a problem
//! body yet (axum's and tower-http's own) becomes one.

use axum::http::{header, StatusCode};
use axum::response::Response;

use crate::operations::bad_id;
use crate::problem::{problem_response, PROBLEM_JSON};

/// The detail of a 400 that an extractor answered with plain text.
fn rejection_detail(text: &str) -> String {
    // The one path parameter of the API is the session id.
    if text.contains("Invalid UTF-8 in `id`") {
        return bad_id("bytes that are not UTF-8 once percent-decoded")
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
