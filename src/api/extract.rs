//! Extractors whose rejections say what was expected: the JSON body
//! (content type 415, body limit 413, then the raw bytes for the handler to
//! parse with field pointers, 400 / 422) and query string parameters (a 400
//! that names the parameter, what it takes and what came).

use axum::body::Bytes;
use axum::extract::{FromRequest, FromRequestParts, Query, Request};
use axum::http::request::Parts;
use axum::http::{header, StatusCode, Uri};

use crate::operations::ModelForms;
use crate::problem::Problem;

/// A request body declared as JSON, not yet parsed.
pub struct JsonBytes(pub Bytes);

fn is_json(content_type: &str) -> bool {
    let essence = content_type
        .split(';')
        .next()
        .unwrap_or("")
        .trim()
        .to_ascii_lowercase();
    essence == "application/json"
        || (essence.starts_with("application/") && essence.ends_with("+json"))
}

impl<S: Send + Sync> FromRequest<S> for JsonBytes {
    type Rejection = Problem;

    async fn from_request(req: Request, state: &S) -> Result<Self, Self::Rejection> {
        let content_type = req
            .headers()
            .get(header::CONTENT_TYPE)
            .and_then(|v| v.to_str().ok())
            .unwrap_or("");
        if !is_json(content_type) {
            return Err(Problem::new(
                StatusCode::UNSUPPORTED_MEDIA_TYPE,
                "the body must be JSON, sent with `Content-Type: application/json`",
            ));
        }
        let bytes = Bytes::from_request(req, state).await.map_err(|rejection| {
            if rejection.status() == StatusCode::PAYLOAD_TOO_LARGE {
                Problem::new(
                    StatusCode::PAYLOAD_TOO_LARGE,
                    "the request body is larger than the configured limit",
                )
            } else {
                Problem::bad_request(format!("cannot read the request body: {rejection}"))
            }
        })?;
        Ok(JsonBytes(bytes))
    }
}

/// The value of the query string parameter `name` of `uri`, decoded;
/// `None` when it is absent, a 400 when it is given more than once.
pub fn query_param(uri: &Uri, name: &str) -> Result<Option<String>, Problem> {
    let Query(pairs) = Query::<Vec<(String, String)>>::try_from_uri(uri).map_err(|rejection| {
        Problem::bad_request(format!("the query string cannot be read: {rejection}"))
    })?;
    let mut values = pairs.into_iter().filter(|(key, _)| key == name);
    let first = values.next().map(|(_, value)| value);
    match values.count() {
        0 => Ok(first),
        more => Err(Problem::bad_request(format!(
            "{name} may be given once, got it {} times",
            more + 1
        ))),
    }
}

/// `?models=` of `GET …/request`: `as_posted` (the default) or `tabular`.
pub struct Models(pub ModelForms);

impl<S: Send + Sync> FromRequestParts<S> for Models {
    type Rejection = Problem;

    async fn from_request_parts(parts: &mut Parts, _: &S) -> Result<Self, Self::Rejection> {
        let forms = match query_param(&parts.uri, "models")?.as_deref() {
            None | Some("as_posted") => ModelForms::AsPosted,
            Some("tabular") => ModelForms::Tabular,
            Some(other) => {
                return Err(Problem::bad_request(format!(
                    "models must be \"tabular\" or \"as_posted\" (or absent), got {other:?}"
                )))
            }
        };
        Ok(Models(forms))
    }
}

#[cfg(test)]
mod tests {
    use super::{is_json, query_param};

    #[test]
    fn query_parameters_are_decoded_and_given_once() {
        let param = |uri: &str| query_param(&uri.parse().unwrap(), "models");
        assert_eq!(param("/x").unwrap(), None);
        assert_eq!(param("/x?wait=1").unwrap(), None);
        assert_eq!(
            param("/x?wait=1&models=a%20b").unwrap().as_deref(),
            Some("a b")
        );
        let twice = param("/x?models=a&models=b").unwrap_err();
        assert!(twice.detail().contains("models may be given once"));
    }

    #[test]
    fn json_media_types() {
        assert!(is_json("application/json"));
        assert!(is_json("Application/JSON; charset=utf-8"));
        assert!(is_json("application/merge-patch+json"));
        assert!(!is_json("text/plain"));
        assert!(!is_json(""));
        assert!(!is_json("application/jsonx"));
    }
}
