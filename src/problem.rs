//! What went wrong with a request, as RFC 9457 describes it: a status, a
//! sentence for the client and the fields at fault. Every face shows the
//! same problem its own way: over HTTP the `application/problem+json` body
//! written here, over MCP a tool error's text.

use axum::body::Body;
use axum::http::{header, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use serde::Serialize;

use crate::request::RequestError;
use crate::store::StoreError;
use implicit_goals_core::FieldError;

/// An error of one operation, for the client.
#[derive(Debug, Clone)]
pub struct Problem {
    status: StatusCode,
    /// The end of the `type` URI, where it is more than the status says.
    kind: Option<&'static str>,
    /// Seconds to wait before trying again (`Retry-After`).
    retry_after: Option<u64>,
    detail: String,
    errors: Vec<FieldError>,
}

impl Problem {
    /// An error with a status and a detail for the client.
    pub fn new(status: StatusCode, detail: impl Into<String>) -> Self {
        Problem {
            status,
            kind: None,
            retry_after: None,
            detail: detail.into(),
            errors: Vec::new(),
        }
    }

    /// An error of a kind of its own: its `type` ends in `kind`.
    pub fn of_kind(status: StatusCode, kind: &'static str, detail: impl Into<String>) -> Self {
        Problem {
            kind: Some(kind),
            ..Self::new(status, detail)
        }
    }

    /// 400.
    pub fn bad_request(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::BAD_REQUEST, detail)
    }

    /// 401: no key where one is needed, or one that opens nothing.
    pub fn unauthorized(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::UNAUTHORIZED, detail)
    }

    /// 403: a key used for what it does not open.
    pub fn forbidden(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::FORBIDDEN, detail)
    }

    /// 429: over a rate; try again after `wait` (rounded up to a second).
    pub fn too_many_requests(detail: impl Into<String>, wait: std::time::Duration) -> Self {
        let seconds = wait.as_secs() + u64::from(wait.subsec_nanos() > 0);
        Problem {
            retry_after: Some(seconds.max(1)),
            ..Self::new(StatusCode::TOO_MANY_REQUESTS, detail)
        }
    }

    /// 404.
    pub fn not_found(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::NOT_FOUND, detail)
    }

    /// 412.
    pub fn precondition_failed(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::PRECONDITION_FAILED, detail)
    }

    /// 409.
    pub fn conflict(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::CONFLICT, detail)
    }

    /// 503.
    pub fn unavailable(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::SERVICE_UNAVAILABLE, detail)
    }

    /// 422 with the fields at fault.
    pub fn invalid(errors: Vec<FieldError>) -> Self {
        // The detail alone must be enough to act on (an MCP tool error is
        // nothing but the detail): the first few fields, with their pointers.
        const SHOWN: usize = 3;
        let located = |e: &FieldError| match e.pointer.as_str() {
            "" => e.message.clone(),
            pointer => format!("{pointer}: {}", e.message),
        };
        let detail = match errors.as_slice() {
            [one] => located(one),
            many => {
                let shown: Vec<String> = many.iter().take(SHOWN).map(located).collect();
                let more = match many.len().saturating_sub(SHOWN) {
                    0 => String::new(),
                    rest => format!("; and {rest} more"),
                };
                format!(
                    "the request has {} invalid fields: {}{more}",
                    many.len(),
                    shown.join("; ")
                )
            }
        };
        Problem {
            status: StatusCode::UNPROCESSABLE_ENTITY,
            kind: None,
            retry_after: None,
            detail,
            errors,
        }
    }

    /// This problem, pointing at the field `pointer` of the request.
    pub fn at(mut self, pointer: &str, message: impl Into<String>) -> Self {
        self.errors.push(FieldError::new(pointer, message));
        self
    }

    /// 500: the cause goes to the log, never to the client.
    pub fn internal(cause: impl std::fmt::Display) -> Self {
        tracing::error!(error = %cause, "internal error");
        Self::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            "the service failed to handle this request; it has been logged",
        )
    }

    /// The status.
    pub fn status(&self) -> StatusCode {
        self.status
    }

    /// The sentence for the client.
    pub fn detail(&self) -> &str {
        &self.detail
    }

    /// The end of its `type` URI.
    pub fn kind(&self) -> &'static str {
        self.kind.unwrap_or_else(|| type_slug(self.status))
    }

    /// The fields at fault (validation only).
    pub fn errors(&self) -> &[FieldError] {
        &self.errors
    }
}

impl From<StoreError> for Problem {
    /// A database that cannot be reached for a moment (no connection in
    /// time, a dropped or closed connection, a server restarting) is a 503
    /// to retry; anything else is a 500.
    fn from(e: StoreError) -> Self {
        crate::measures::store_error(e.is_transient());
        if e.is_transient() {
            tracing::warn!(error = %e, "the database is unavailable");
            Problem::unavailable("the database is unavailable for a moment; retry shortly")
        } else {
            Problem::internal(format!("database: {e}"))
        }
    }
}

/// A request that failed to parse (400) or validate (422).
impl From<RequestError> for Problem {
    fn from(e: RequestError) -> Self {
        match e {
            RequestError::Syntax(message) => {
                Problem::bad_request(format!("the body is not valid JSON: {message}"))
            }
            RequestError::Invalid(errors) => Problem::invalid(errors),
        }
    }
}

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

/// The end of the problem type URI for a status: one per kind of failure.
fn type_slug(status: StatusCode) -> &'static str {
    match status {
        StatusCode::BAD_REQUEST => "malformed-request",
        StatusCode::UNAUTHORIZED => "unauthorized",
        StatusCode::FORBIDDEN => "forbidden",
        StatusCode::NOT_FOUND => "not-found",
        StatusCode::METHOD_NOT_ALLOWED => "method-not-allowed",
        StatusCode::REQUEST_TIMEOUT => "request-timeout",
        StatusCode::CONFLICT => "conflict",
        StatusCode::PAYLOAD_TOO_LARGE => "payload-too-large",
        StatusCode::UNSUPPORTED_MEDIA_TYPE => "unsupported-media-type",
        StatusCode::UNPROCESSABLE_ENTITY => "validation-error",
        StatusCode::TOO_MANY_REQUESTS => "too-many-requests",
        StatusCode::SERVICE_UNAVAILABLE => "unavailable",
        _ if status.is_server_error() => "internal-error",
        _ => "error",
    }
}

/// A problem response for `status`.
pub fn problem_response(status: StatusCode, detail: &str, errors: &[FieldError]) -> Response {
    typed_response(status, type_slug(status), detail, errors)
}

/// A problem response for `status` whose `type` ends in `kind`.
fn typed_response(status: StatusCode, kind: &str, detail: &str, errors: &[FieldError]) -> Response {
    let body = ProblemBody {
        kind: format!("urn:implicit-goals:problem:{kind}"),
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
    if status == StatusCode::UNAUTHORIZED {
        response
            .headers_mut()
            .insert(header::WWW_AUTHENTICATE, HeaderValue::from_static("Bearer"));
    }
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
        let mut response = typed_response(self.status(), self.kind(), self.detail(), self.errors());
        if let Some(seconds) = self.retry_after {
            response
                .headers_mut()
                .insert(header::RETRY_AFTER, HeaderValue::from(seconds));
        }
        response
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_unreachable_database_is_a_503_and_other_failures_a_500() {
        for transient in [
            sqlx::Error::PoolTimedOut,
            sqlx::Error::PoolClosed,
            sqlx::Error::Io(std::io::Error::from(std::io::ErrorKind::ConnectionReset)),
        ] {
            assert_eq!(
                Problem::from(StoreError::from(transient)).status(),
                StatusCode::SERVICE_UNAVAILABLE
            );
        }
        for fault in [
            StoreError::from(sqlx::Error::RowNotFound),
            StoreError::Miscounted("a commit answered for another number of writes"),
            StoreError::Abandoned("an answer"),
        ] {
            assert_eq!(
                Problem::from(fault).status(),
                StatusCode::INTERNAL_SERVER_ERROR
            );
        }
    }
}
