//! The `/v1/sessions` routes (docs/api.md): HTTP's way into the operations of
//! [`crate::operations`] (headers, status codes, waits, entity tags).

use axum::extract::{Path, State};
use axum::http::{header, HeaderMap, HeaderValue, StatusCode, Uri};
use axum::response::{IntoResponse, Response};
use axum::Extension;
use axum::Json;

use super::extract::{JsonBytes, Models};
use super::wait::{requested_wait, Wait};
use crate::entity_tags::{if_match, none_match};
use crate::operations::{self, hold, is_computing, Access, NextQueryOr, SessionId};
use crate::problem::Problem;
use crate::request::{read_answer, read_change, AnswerChange, AnswerInput};
use crate::state::AppState;
use crate::views::body::SessionBody;
use crate::views::question::CandidateQuestion;

fn location(id: &str) -> HeaderValue {
    HeaderValue::from_str(&format!("/v1/sessions/{id}")).expect("ids are header-safe")
}

/// The `Idempotency-Key` of a request: 1 to 255 visible ASCII characters.
pub(super) fn idempotency_key(headers: &HeaderMap) -> Result<Option<&str>, Problem> {
    let Some(value) = headers.get("idempotency-key") else {
        return Ok(None);
    };
    let bytes = value.as_bytes();
    let got = if bytes.is_empty() {
        "an empty value".to_owned()
    } else if bytes.len() > 255 {
        format!("{} characters", bytes.len())
    } else if let Some(b) = bytes.iter().find(|b| !b.is_ascii_graphic()) {
        format!("a value with byte {b:#04x} in it")
    } else {
        return Ok(value.to_str().ok());
    };
    Err(Problem::bad_request(format!(
        "Idempotency-Key must be 1 to 255 visible ASCII characters, got {got}"
    )))
}

/// A `202` with the session: it tells a polling client when to look again
/// (docs/api.md, Creating a session), and where the session lives.
fn accepted(body: SessionBody) -> Response {
    let mut headers = HeaderMap::new();
    headers.insert(header::LOCATION, location(&body.id));
    headers.insert(header::RETRY_AFTER, HeaderValue::from_static("1"));
    (StatusCode::ACCEPTED, headers, Json(body)).into_response()
}

/// `POST /v1/sessions`: validate, store, queue; `202` with the session (a
/// session of a computed scenario: `201`, ready at once; a participant's
/// again: `200`). A repeat with the same `Idempotency-Key` and body gets
/// the same session.
pub async fn create(
    State(state): State<AppState>,
    Extension(access): Extension<Access>,
    request_headers: HeaderMap,
    JsonBytes(bytes): JsonBytes,
) -> Result<Response, Problem> {
    let key = idempotency_key(&request_headers)?;
    let created = operations::create(&state, bytes.to_vec(), key, &access).await?;
    let body = created.body;
    if created.rejoined {
        // The participant's session from before: nothing was created.
        let mut headers = HeaderMap::new();
        headers.insert(header::LOCATION, location(&body.id));
        return Ok((StatusCode::OK, headers, Json(body)).into_response());
    }
    if body.scenario.is_some() && !is_computing(body.status) {
        // A session of a computed scenario is complete at once.
        let mut headers = HeaderMap::new();
        headers.insert(header::LOCATION, location(&body.id));
        return Ok((StatusCode::CREATED, headers, Json(body)).into_response());
    }
    Ok(accepted(body))
}

/// `GET /v1/sessions/{id}`, with an `ETag` that changes exactly when the
/// body does; `If-None-Match` with the current tag is a `304`. With a
/// wait, held while computing, or with `If-None-Match` until the body
/// changes (docs/api.md, Conditional requests).
pub async fn get(
    State(state): State<AppState>,
    Path(id): Path<String>,
    uri: Uri,
    request_headers: HeaderMap,
) -> Result<Response, Problem> {
    let id = SessionId::parse(&id)?;
    let wait = requested_wait(uri.query(), &request_headers)?;
    let conditional = request_headers.contains_key(header::IF_NONE_MATCH);
    let now = hold(&state, &id, wait.duration, |now| {
        if conditional {
            !none_match(&request_headers, &now.tag)
        } else {
            !is_computing(now.body.status)
        }
    })
    .await?;
    Ok(tagged(&wait, &request_headers, &now.tag, now.bytes))
}

/// A JSON body with its `ETag`, or a `304` when `If-None-Match` names it.
pub(super) fn tagged(
    wait: &Wait,
    request_headers: &HeaderMap,
    tag: &str,
    bytes: Vec<u8>,
) -> Response {
    let mut headers = HeaderMap::new();
    headers.insert(
        header::ETAG,
        HeaderValue::from_str(tag).expect("a hex tag is a header value"),
    );
    if none_match(request_headers, tag) {
        return wait.mark((StatusCode::NOT_MODIFIED, headers).into_response());
    }
    headers.insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("application/json"),
    );
    wait.mark((StatusCode::OK, headers, bytes).into_response())
}

/// `GET /v1/sessions/{id}/query`: `200` the next query, `202` while
/// computing, `409` once finished or failed; with a wait, held while
/// computing.
pub async fn query(
    State(state): State<AppState>,
    Path(id): Path<String>,
    uri: Uri,
    request_headers: HeaderMap,
) -> Result<Response, Problem> {
    let id = SessionId::parse(&id)?;
    let wait = requested_wait(uri.query(), &request_headers)?;
    let response = match operations::next_query(&state, &id, wait.duration).await {
        Ok(NextQueryOr::Query(query)) => Json(query).into_response(),
        Ok(NextQueryOr::Session(body)) if is_computing(body.status) => accepted(*body),
        Ok(NextQueryOr::Session(body)) => operations::no_query(&body).into_response(),
        Err(problem) => problem.into_response(),
    };
    Ok(wait.mark(response))
}

/// `GET /v1/sessions/{id}/questions`: every candidate with the question and
/// explanation a person would be asked (docs/api.md, Questions), for front ends
/// that show them all; `409` until computed.
pub async fn questions(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<Vec<CandidateQuestion>>, Problem> {
    let id = SessionId::parse(&id)?;
    Ok(Json(operations::questions(&state, &id).await?))
}

/// `GET /v1/sessions/{id}/request`: the request body as it was posted, so
/// that another client (the web page in another tab, say) can draw the
/// models of a session it did not create; with `?models=tabular`, models
/// posted in another tool's form come in the tabular form they were read
/// into.
pub async fn session_request(
    State(state): State<AppState>,
    Path(id): Path<String>,
    Models(forms): Models,
    Extension(access): Extension<Access>,
) -> Result<Response, Problem> {
    let id = SessionId::parse(&id)?;
    let text = operations::session_request(&state, &access, &id, forms).await?;
    Ok((
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("application/json"),
        )],
        text,
    )
        .into_response())
}

/// `GET /v1/sessions/{id}/policy`: the outcome once finished.
pub async fn policy(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, Problem> {
    let id = SessionId::parse(&id)?;
    Ok(Json(operations::policy(&state, &id).await?).into_response())
}

/// `DELETE /v1/sessions/{id}`.
pub async fn delete(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<StatusCode, Problem> {
    let id = SessionId::parse(&id)?;
    operations::delete(&state, &id).await?;
    Ok(StatusCode::NO_CONTENT)
}

/// `POST /v1/sessions/{id}/answers`: store an answer, return the session.
pub async fn answer(
    State(state): State<AppState>,
    Path(id): Path<String>,
    JsonBytes(bytes): JsonBytes,
) -> Result<Json<SessionBody>, Problem> {
    let id = SessionId::parse(&id)?;
    let input = read_answer(&bytes)?;
    Ok(Json(operations::answer(&state, &id, input).await?))
}

/// `PUT /v1/sessions/{id}/answers/{state}`: set the answer about a
/// candidate, replacing any before; `If-Match` honoured.
pub async fn change_answer(
    State(state): State<AppState>,
    Path((id, candidate)): Path<(String, String)>,
    headers: HeaderMap,
    JsonBytes(bytes): JsonBytes,
) -> Result<Json<SessionBody>, Problem> {
    let id = SessionId::parse(&id)?;
    let input = AnswerInput {
        if_match: if_match(&headers),
        ..read_change(&candidate, &bytes)?
    };
    Ok(Json(operations::answer(&state, &id, input).await?))
}

/// `DELETE /v1/sessions/{id}/answers/{state}`: withdraw the answer about a
/// candidate (unknown again); `If-Match` honoured.
pub async fn withdraw_answer(
    State(state): State<AppState>,
    Path((id, candidate)): Path<(String, String)>,
    headers: HeaderMap,
) -> Result<Json<SessionBody>, Problem> {
    let id = SessionId::parse(&id)?;
    let input = AnswerInput {
        state: candidate,
        change: AnswerChange::Withdraw,
        response_ms: None,
        if_match: if_match(&headers),
    };
    Ok(Json(operations::answer(&state, &id, input).await?))
}
