//! Waiting instead of polling (docs/api.md): `?wait=S` and `Prefer: wait=S`
//! on the session and its query, and the request deadline that leaves room
//! for a legal wait (and none for an event stream).

use std::time::Duration;

use axum::extract::{Request, State};
use axum::http::{header, HeaderMap, HeaderName, HeaderValue, Method};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use crate::operations::MAX_WAIT_SECS;
use crate::problem::Problem;
use crate::state::AppState;

/// `Preference-Applied` (RFC 7240).
pub static PREFERENCE_APPLIED: HeaderName = HeaderName::from_static("preference-applied");

/// How long a request asked to be held.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Wait {
    /// The wait; zero for none.
    pub duration: Duration,
    /// `Preference-Applied` to send, when the wait came from `Prefer`.
    pub applied: Option<HeaderValue>,
}

impl Wait {
    /// Adds `Preference-Applied` to a response when `Prefer` asked.
    pub fn mark(&self, mut response: Response) -> Response {
        if let Some(applied) = &self.applied {
            response
                .headers_mut()
                .insert(PREFERENCE_APPLIED.clone(), applied.clone());
        }
        response
    }
}

/// A finite, non-negative number of seconds (JSON number syntax, so
/// `5e-324` too).
fn seconds(text: &str) -> Option<f64> {
    let number_like = text
        .bytes()
        .all(|b| b.is_ascii_digit() || matches!(b, b'.' | b'e' | b'E' | b'+' | b'-'));
    let secs: f64 = text.parse().ok().filter(|_| number_like)?;
    (secs.is_finite() && secs >= 0.0).then_some(secs.max(0.0))
}

/// The `wait` value of a query string, if any.
fn query_wait(query: Option<&str>) -> Option<&str> {
    query?
        .split('&')
        .filter_map(|pair| pair.split_once('=').or(Some((pair, ""))))
        .find(|(name, _)| *name == "wait")
        .map(|(_, value)| value)
}

/// The `wait` preference of `Prefer` headers (RFC 7240), if any.
fn preferred_wait(headers: &HeaderMap) -> Option<String> {
    headers
        .get_all(header::HeaderName::from_static("prefer"))
        .iter()
        .filter_map(|value| value.to_str().ok())
        .flat_map(|value| value.split(','))
        .map(|preference| preference.split(';').next().unwrap_or("").trim())
        .filter_map(|preference| preference.split_once('='))
        .find(|(name, _)| name.trim().eq_ignore_ascii_case("wait"))
        .map(|(_, value)| value.trim().trim_matches('"').to_owned())
}

/// The wait a request asks for: `?wait=S` (0..=25, else a 400), or else
/// `Prefer: wait=S` (a preference: beyond 25 it is cut to 25, unreadable it
/// is ignored).
pub fn requested_wait(query: Option<&str>, headers: &HeaderMap) -> Result<Wait, Problem> {
    if let Some(text) = query_wait(query) {
        return match seconds(text) {
            Some(secs) if secs <= MAX_WAIT_SECS => Ok(Wait {
                duration: Duration::from_secs_f64(secs),
                applied: None,
            }),
            _ => Err(Problem::bad_request(format!(
                "wait must be a number of seconds from 0 to 25, got {text:?}"
            ))),
        };
    }
    let Some(secs) = preferred_wait(headers).and_then(|text| seconds(&text)) else {
        return Ok(Wait::default());
    };
    let secs = secs.min(MAX_WAIT_SECS);
    let applied = format!("wait={secs}");
    Ok(Wait {
        duration: Duration::from_secs_f64(secs),
        applied: Some(HeaderValue::from_str(&applied).expect("a number is a header value")),
    })
}

/// The request deadline: the configured timeout plus whatever legal wait
/// the request asks for, and none for an event stream. Past it the answer
/// is a 503 problem.
pub async fn deadline(State(state): State<AppState>, request: Request, next: Next) -> Response {
    let streaming = request.method() == Method::GET && request.uri().path().ends_with("/events");
    if streaming {
        return next.run(request).await;
    }
    // An MCP tool call carries its wait in its arguments: allow the most.
    let held = if request.uri().path() == "/mcp" {
        Duration::from_secs_f64(MAX_WAIT_SECS)
    } else {
        requested_wait(request.uri().query(), request.headers())
            .map(|wait| wait.duration)
            .unwrap_or_default()
    };
    let limit = state.settings.request_timeout + held;
    match tokio::time::timeout(limit, next.run(request)).await {
        Ok(response) => response,
        Err(_) => Problem::unavailable(format!(
            "the request took longer than the {} s it may take",
            limit.as_secs_f64()
        ))
        .into_response(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn prefer(value: &str) -> HeaderMap {
        let mut headers = HeaderMap::new();
        headers.insert("prefer", HeaderValue::from_str(value).unwrap());
        headers
    }

    #[test]
    fn waits_are_read_from_the_query_first() {
        let none = HeaderMap::new();
        assert_eq!(requested_wait(None, &none).unwrap(), Wait::default());
        let wait = requested_wait(Some("x=1&wait=2.5"), &prefer("wait=9")).unwrap();
        assert_eq!(wait.duration, Duration::from_millis(2500));
        assert_eq!(wait.applied, None);
        for bad in ["26", "-1", "abc", "", "3e1", "inf", "NaN", "25.5"] {
            assert!(
                requested_wait(Some(&format!("wait={bad}")), &none).is_err(),
                "{bad}"
            );
        }
        assert!(requested_wait(Some("wait=25"), &none).is_ok());
        assert!(requested_wait(Some("wait=5e-324"), &none).is_ok());
    }

    #[test]
    fn a_wait_preference_is_applied_within_the_limit() {
        let wait = requested_wait(None, &prefer("respond-async, wait=10")).unwrap();
        assert_eq!(wait.duration, Duration::from_secs(10));
        assert_eq!(wait.applied.unwrap(), "wait=10");
        let wait = requested_wait(None, &prefer("wait=100")).unwrap();
        assert_eq!(wait.duration, Duration::from_secs(25));
        assert_eq!(wait.applied.unwrap(), "wait=25");
        assert_eq!(
            requested_wait(None, &prefer("wait=soon")).unwrap(),
            Wait::default()
        );
    }
}
