//! Reading the bodies a client posts (a session request, an answer) from
//! JSON bytes, with errors that point at the offending field (RFC 6901)
//! rather than at a line and column.

use serde::de::DeserializeOwned;
use serde::{Deserialize, Deserializer};

use implicit_goals_core::fields::pointer_join;
use implicit_goals_core::shapes::ObjectOnly;
use implicit_goals_core::SizeLimits;
use implicit_goals_core::{FieldError, SessionRequest, Task};

/// An answer to one candidate: the body of `POST …/answers`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnswerInput {
    /// The candidate's state id.
    pub state: String,
    /// Whether the user wants the route to pass through it.
    pub is_subgoal: bool,
}

/// Why a body is not a valid request.
#[derive(Debug, Clone, PartialEq)]
pub enum RequestError {
    /// Not JSON at all (HTTP 400).
    Syntax(String),
    /// JSON of the wrong shape, or a model that fails validation (HTTP 422).
    Invalid(Vec<FieldError>),
}

/// Deserializes `bytes` as `T`, mapping a shape error to the pointer of the
/// field where it happened.
pub fn from_json<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, RequestError> {
    let mut deserializer = serde_json::Deserializer::from_slice(bytes);
    let result: Result<T, _> = serde_path_to_error::deserialize(&mut deserializer);
    let value = result.map_err(|e| {
        let pointer = path_to_pointer(e.path());
        let inner = e.into_inner();
        // A shape error can come before a syntax error further on: a body
        // that is not JSON at all is a 400 whatever its shape.
        let well_formed = serde_json::from_slice::<serde::de::IgnoredAny>(bytes).is_ok();
        if inner.is_data() && well_formed {
            RequestError::Invalid(vec![FieldError::new(pointer, strip_position(&inner))])
        } else if well_formed {
            RequestError::Syntax(inner.to_string())
        } else {
            let syntax = serde_json::from_slice::<serde::de::IgnoredAny>(bytes)
                .expect_err("not well-formed");
            RequestError::Syntax(syntax.to_string())
        }
    })?;
    deserializer
        .end()
        .map_err(|e| RequestError::Syntax(e.to_string()))?;
    Ok(value)
}

/// Parses and validates a whole session request within `limits`.
pub fn parse_session_request(
    bytes: &[u8],
    limits: &SizeLimits,
) -> Result<(SessionRequest, Task), RequestError> {
    let WholeRequest(request) = from_json(bytes)?;
    let task = Task::from_request(&request, limits).map_err(RequestError::Invalid)?;
    Ok((request, task))
}

/// Parses and validates a request the store holds: it was accepted once, so
/// no size limit applies (limits lowered later never reject it).
pub fn parse_stored_request(text: &str) -> Result<(SessionRequest, Task), RequestError> {
    parse_session_request(text.as_bytes(), &SizeLimits::NONE)
}

/// A session request that is a JSON object: serde's derived structs also
/// take an array, which would make `[…]` a message about its first element.
struct WholeRequest(SessionRequest);

impl<'de> Deserialize<'de> for WholeRequest {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer
            .deserialize_any(ObjectOnly::new(
                "a session request (an object with `robot`, `humans` and optional `options`)",
            ))
            .map(WholeRequest)
    }
}

fn path_to_pointer(path: &serde_path_to_error::Path) -> String {
    use serde_path_to_error::Segment;
    let mut pointer = String::new();
    for segment in path.iter() {
        pointer = match segment {
            Segment::Seq { index } => pointer_join(&pointer, index),
            Segment::Map { key } => pointer_join(&pointer, key),
            Segment::Enum { variant } => pointer_join(&pointer, variant),
            Segment::Unknown => pointer,
        };
    }
    pointer
}

/// serde_json appends " at line L column C"; the pointer says where.
fn strip_position(error: &serde_json::Error) -> String {
    let text = error.to_string();
    match text.rfind(" at line ") {
        Some(at) => text[..at].to_owned(),
        None => text,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shape_errors_point_at_the_field() {
        let body = br#"{"robot": {"states": ["a"], "start": 3}, "humans": []}"#;
        match from_json::<SessionRequest>(body) {
            Err(RequestError::Invalid(errors)) => assert_eq!(errors[0].pointer, "/robot/start"),
            other => panic!("unexpected {other:?}"),
        }
    }

    #[test]
    fn unknown_fields_point_at_the_field() {
        let body =
            br#"{"robot": {"grid": {"rows": ["SG"]}}, "humans": [], "options": {"colour": 1}}"#;
        match from_json::<SessionRequest>(body) {
            Err(RequestError::Invalid(errors)) => {
                assert!(errors[0].pointer.starts_with("/options"), "{errors:?}");
                assert!(errors[0].message.contains("colour"));
            }
            other => panic!("unexpected {other:?}"),
        }
    }

    #[test]
    fn syntax_errors_are_not_field_errors() {
        assert!(matches!(
            from_json::<SessionRequest>(b"{\"robot\": "),
            Err(RequestError::Syntax(_))
        ));
        assert!(matches!(
            from_json::<SessionRequest>(b"{} trailing"),
            Err(RequestError::Syntax(_))
        ));
        // A type error before the truncation is still a syntax error.
        assert!(matches!(
            from_json::<SessionRequest>(b"{\"robot\": 1"),
            Err(RequestError::Syntax(_))
        ));
    }
}
