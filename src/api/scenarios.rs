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
use crate::operations::{self, check_id, is_computing, MAX_PAGE};
use crate::problem::Problem;
use crate::state::AppState;
use crate::views::scenario::{
    study_csv_fields, JoinView, PriorView, ScenarioBody, STUDY_CSV_HEADER,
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
    check_id(&id)?;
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
    check_id(&id)?;
    Ok(Json(operations::join_view(&state, &id).await?))
}

/// `POST /v1/scenarios/{id}/join-key`: a new join key (the old one stops
/// working); the scenario with it.
pub async fn replace_join_key(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, Problem> {
    check_id(&id)?;
    let now = operations::replace_join_key(&state, &id).await?;
    let mut headers = HeaderMap::new();
    headers.insert(
        header::ETAG,
        HeaderValue::from_str(&now.tag).expect("a hex tag is a header value"),
    );
    headers.insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("application/json"),
    );
    Ok((StatusCode::OK, headers, now.bytes).into_response())
}

/// `DELETE /v1/scenarios/{id}`: the scenario and all its sessions.
pub async fn delete(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<StatusCode, Problem> {
    operations::delete_scenario(&state, &id).await?;
    Ok(StatusCode::NO_CONTENT)
}

/// `GET /v1/scenarios/{id}/prior?version=n`: a version of its prior (by
/// default the current one).
pub async fn prior(
    State(state): State<AppState>,
    Path(id): Path<String>,
    uri: Uri,
) -> Result<Json<PriorView>, Problem> {
    check_id(&id)?;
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
    Ok(Json(operations::prior(&state, &id, version).await?))
}

/// `GET /v1/scenarios/{id}/request`: the scenario's models and options as
/// posted (`?models=tabular`: imported models in tabular form).
pub async fn request(
    State(state): State<AppState>,
    Path(id): Path<String>,
    Models(forms): Models,
) -> Result<Response, Problem> {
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

/// `GET /v1/scenarios/{id}/sessions`: the finished sessions, oldest first,
/// as NDJSON (or CSV with `Accept: text/csv`), in pages of `limit` (at most
/// 1,000) after the cursor `after`, the next page in `Link`.
pub async fn sessions(
    State(state): State<AppState>,
    Path(id): Path<String>,
    uri: Uri,
    request_headers: HeaderMap,
) -> Result<Response, Problem> {
    check_id(&id)?;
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
    let after = query_param(&uri, "after")?;
    let page = operations::study_page(&state, &id, after.as_deref(), limit).await?;
    let csv = wants_csv(&request_headers);
    let (content_type, body) = if csv {
        let mut writer = csv::Writer::from_writer(Vec::new());
        let write = |writer: &mut csv::Writer<Vec<u8>>| -> Result<(), csv::Error> {
            writer.write_record(STUDY_CSV_HEADER)?;
            for row in &page.rows {
                writer.write_record(study_csv_fields(row))?;
            }
            writer.flush()?;
            Ok(())
        };
        write(&mut writer).map_err(Problem::internal)?;
        let bytes = writer.into_inner().map_err(Problem::internal)?;
        ("text/csv; charset=utf-8", bytes)
    } else {
        let mut bytes = Vec::new();
        for row in &page.rows {
            serde_json::to_writer(&mut bytes, row).expect("a row serializes");
            bytes.push(b'\n');
        }
        ("application/x-ndjson", bytes)
    };
    let mut headers = HeaderMap::new();
    headers.insert(header::CONTENT_TYPE, HeaderValue::from_static(content_type));
    headers.insert(header::VARY, HeaderValue::from_static("accept"));
    if let Some(next) = page.next {
        let link =
            format!("</v1/scenarios/{id}/sessions?after={next}&limit={limit}>; rel=\"next\"");
        headers.insert(
            header::LINK,
            HeaderValue::from_str(&link).expect("ids and cursors are header-safe"),
        );
    }
    Ok((StatusCode::OK, headers, body).into_response())
}
