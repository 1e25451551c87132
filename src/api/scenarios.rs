//! The `/v1/scenarios` routes (docs/api.md, Scenarios): HTTP's way into the
//! scenario operations of [`crate::operations`] (headers, status codes,
//! waits, entity tags, the study data as NDJSON or CSV).

use axum::extract::{Path, State};
use axum::http::{header, HeaderMap, HeaderValue, StatusCode, Uri};
use axum::response::{IntoResponse, Response};
use axum::Json;

use super::extract::{query_param, JsonBytes, Models};
use super::sessions::{idempotency_key, tagged};
use super::wait::requested_wait;
use crate::entity_tags::none_match;
use crate::operations::Participants;
use crate::operations::{self, is_computing, SessionId, MAX_PAGE};
use crate::problem::Problem;
use crate::state::AppState;
use crate::store::records::StudyStatuses;
use crate::views::scenario::{JoinView, PriorView, ScenarioBody};
use crate::views::study::{
    answer_csv_fields, answer_csv_header, answer_rows, session_csv_fields, session_csv_header,
};

fn location(id: &str) -> HeaderValue {
    HeaderValue::from_str(&format!("/v1/scenarios/{id}")).expect("ids are header-safe")
}

/// `POST /v1/scenarios`: validate, store, queue; `202` with the scenario.
pub async fn create(
    State(state): State<AppState>,
    request_headers: HeaderMap,
    JsonBytes(bytes): JsonBytes,
) -> Result<Response, Problem> {
    let key = idempotency_key(&request_headers)?;
    let body: ScenarioBody = operations::create_scenario(&state, bytes.to_vec(), key).await?;
    let mut headers = HeaderMap::new();
    headers.insert(header::LOCATION, location(&body.id));
    headers.insert(header::RETRY_AFTER, HeaderValue::from_static("1"));
    Ok((StatusCode::ACCEPTED, headers, Json(body)).into_response())
}

/// `GET /v1/scenarios/{id}`, with an `ETag`; with a wait, held while
/// computing, or with `If-None-Match` until the body changes.
pub async fn get(
    State(state): State<AppState>,
    Path(id): Path<String>,
    uri: Uri,
    request_headers: HeaderMap,
) -> Result<Response, Problem> {
    let id = SessionId::parse(&id)?;
    let wait = requested_wait(uri.query(), &request_headers)?;
    let conditional = request_headers.contains_key(header::IF_NONE_MATCH);
    let now = operations::scenario(&state, &id, wait.duration, |now| {
        if conditional {
            !none_match(&request_headers, &now.tag)
        } else {
            !is_computing(now.body.status)
        }
    })
    .await?;
    Ok(tagged(&wait, &request_headers, &now.tag, now.bytes))
}

/// `GET /v1/scenarios/{id}/join`: what a participant sees before joining.
pub async fn join_view(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<JoinView>, Problem> {
    let id = SessionId::parse(&id)?;
    Ok(Json(operations::join_view(&state, &id).await?))
}

/// `POST /v1/scenarios/{id}/join-key`: a new join key (the old one stops
/// working); the scenario with it.
pub async fn replace_join_key(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, Problem> {
    let id = SessionId::parse(&id)?;
    Ok(scenario_response(
        operations::replace_join_key(&state, &id).await?,
    ))
}

/// `POST /v1/scenarios/{id}/close`: no more joins; the scenario.
pub async fn close(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, Problem> {
    let id = SessionId::parse(&id)?;
    Ok(scenario_response(
        operations::close_scenario(&state, &id).await?,
    ))
}

/// A `200` with a scenario body and its `ETag`.
fn scenario_response(now: operations::ScenarioSnapshot) -> Response {
    let mut headers = HeaderMap::new();
    headers.insert(
        header::ETAG,
        HeaderValue::from_str(&now.tag).expect("a hex tag is a header value"),
    );
    headers.insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("application/json"),
    );
    (StatusCode::OK, headers, now.bytes).into_response()
}

/// `DELETE /v1/scenarios/{id}`: the scenario and all its sessions.
pub async fn delete(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<StatusCode, Problem> {
    let id = SessionId::parse(&id)?;
    operations::delete_scenario(&state, &id).await?;
    Ok(StatusCode::NO_CONTENT)
}

/// `GET /v1/scenarios/{id}/prior?version=n&condition=name`: a version of
/// a condition's prior (by default the current version of the first).
pub async fn prior(
    State(state): State<AppState>,
    Path(id): Path<String>,
    uri: Uri,
) -> Result<Json<PriorView>, Problem> {
    let id = SessionId::parse(&id)?;
    let version = match query_param(&uri, "version")? {
        None => None,
        Some(text) => Some(
            text.parse::<i64>()
                .ok()
                .filter(|v| *v >= 0 && text.bytes().all(|b| b.is_ascii_digit()))
                .ok_or_else(|| {
                    Problem::bad_request(format!(
                        "version must be a version number (0, 1, …), got {text:?}"
                    ))
                })?,
        ),
    };
    let condition = query_param(&uri, "condition")?;
    Ok(Json(
        operations::prior(&state, &id, condition.as_deref(), version).await?,
    ))
}

/// `GET /v1/scenarios/{id}/request`: the scenario's models and options as
/// posted (`?models=tabular`: imported models in tabular form).
pub async fn request(
    State(state): State<AppState>,
    Path(id): Path<String>,
    Models(forms): Models,
) -> Result<Response, Problem> {
    let id = SessionId::parse(&id)?;
    let text = operations::scenario_request(&state, &id, forms).await?;
    Ok((
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("application/json"),
        )],
        text,
    )
        .into_response())
}

/// Whether a request asks for CSV rather than NDJSON.
fn wants_csv(headers: &HeaderMap) -> bool {
    (headers.get_all(header::ACCEPT).iter())
        .filter_map(|value| value.to_str().ok())
        .flat_map(|value| value.split(','))
        .any(|media| {
            let media = media.split(';').next().unwrap_or("").trim();
            media.eq_ignore_ascii_case("text/csv")
        })
}

/// Rows as NDJSON: one JSON object a line.
fn ndjson<T: serde::Serialize>(rows: &[T]) -> Vec<u8> {
    let mut bytes = Vec::new();
    for row in rows {
        serde_json::to_writer(&mut bytes, row).expect("a row serializes");
        bytes.push(b'\n');
    }
    bytes
}

/// A query string parameter that takes one of `choices` (absent: the first).
fn choice<T: Copy>(uri: &Uri, name: &str, choices: &[(&str, T)]) -> Result<T, Problem> {
    let Some(given) = query_param(uri, name)? else {
        return Ok(choices[0].1);
    };
    (choices.iter().find(|(word, _)| *word == given))
        .map(|(_, value)| *value)
        .ok_or_else(|| {
            let words: Vec<String> = choices[1..].iter().map(|(w, _)| format!("{w:?}")).collect();
            Problem::bad_request(format!(
                "{name} must be {} (or absent), got {given:?}",
                words.join(" or ")
            ))
        })
}

/// `GET /v1/scenarios/{id}/sessions`: the study data, oldest first, as
/// NDJSON (or CSV with `Accept: text/csv`), by session or by answer
/// (`?shape=answers`), of the finished and abandoned sessions (or all,
/// `?status=all`), with participant ids as given, pseudonymised or left
/// out (`?participants=`), in pages of `limit` (at most 1,000) after the
/// cursor `after`, the next page in `Link`.
pub async fn sessions(
    State(state): State<AppState>,
    Path(id): Path<String>,
    uri: Uri,
    request_headers: HeaderMap,
) -> Result<Response, Problem> {
    let id = SessionId::parse(&id)?;
    let limit = match query_param(&uri, "limit")? {
        None => MAX_PAGE,
        Some(text) => (text.parse::<i64>().ok())
            .filter(|n| (1..=MAX_PAGE).contains(n) && text.bytes().all(|b| b.is_ascii_digit()))
            .ok_or_else(|| {
                Problem::bad_request(format!(
                    "limit must be an integer from 1 to {MAX_PAGE}, got {text:?}"
                ))
            })?,
    };
    let statuses = choice(
        &uri,
        "status",
        &[
            ("", StudyStatuses::Ended),
            ("all", StudyStatuses::All),
            ("finished", StudyStatuses::Finished),
        ],
    )?;
    let participants = choice(
        &uri,
        "participants",
        &[
            ("", Participants::AsGiven),
            ("as_given", Participants::AsGiven),
            ("pseudonymised", Participants::Pseudonymised),
            ("omit", Participants::Omit),
        ],
    )?;
    let by_answer = choice(
        &uri,
        "shape",
        &[("", false), ("sessions", false), ("answers", true)],
    )?;
    let after = query_param(&uri, "after")?;
    let page = operations::study_page(&state, &id, after.as_deref(), limit, statuses, participants)
        .await?;
    let with_participant = participants != Participants::Omit;
    let label = |state: &str| {
        (page.labels.iter())
            .find(|(id, _)| id == state)
            .map_or_else(|| state.to_owned(), |(_, label)| label.clone())
    };
    let answers: Vec<_> = if by_answer {
        page.rows
            .iter()
            .flat_map(|row| answer_rows(row, label))
            .collect()
    } else {
        Vec::new()
    };
    let csv = wants_csv(&request_headers);
    let (content_type, body) = if csv {
        let mut writer = csv::Writer::from_writer(Vec::new());
        let write = |writer: &mut csv::Writer<Vec<u8>>| -> Result<(), csv::Error> {
            if by_answer {
                writer.write_record(answer_csv_header(with_participant))?;
                for row in &answers {
                    writer.write_record(answer_csv_fields(row))?;
                }
            } else {
                writer.write_record(session_csv_header(with_participant))?;
                for row in &page.rows {
                    writer.write_record(session_csv_fields(row))?;
                }
            }
            writer.flush()?;
            Ok(())
        };
        write(&mut writer).map_err(Problem::internal)?;
        let bytes = writer.into_inner().map_err(Problem::internal)?;
        ("text/csv; charset=utf-8", bytes)
    } else {
        let bytes = if by_answer {
            ndjson(&answers)
        } else {
            ndjson(&page.rows)
        };
        ("application/x-ndjson", bytes)
    };
    let mut headers = HeaderMap::new();
    headers.insert(header::CONTENT_TYPE, HeaderValue::from_static(content_type));
    headers.insert(header::VARY, HeaderValue::from_static("accept"));
    if let Some(next) = page.next {
        // The next page keeps this one's choices.
        let mut query: Vec<String> = vec![format!("after={next}"), format!("limit={limit}")];
        for name in ["status", "participants", "shape"] {
            if let Some(value) = query_param(&uri, name)? {
                query.push(format!("{name}={value}"));
            }
        }
        let link = format!(
            "</v1/scenarios/{}/sessions?{}>; rel=\"next\"",
            id.as_str(),
            query.join("&")
        );
        headers.insert(
            header::LINK,
            HeaderValue::from_str(&link).expect("ids, cursors and the choices are header-safe"),
        );
    }
    Ok((StatusCode::OK, headers, body).into_response())
}
