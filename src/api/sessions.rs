//! The `/v1/sessions` routes of SPEC 4.

use axum::extract::{Path, State};
use axum::http::{header, HeaderMap, HeaderValue, StatusCode, Uri};
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde::Deserialize;

use super::error::ApiError;
use super::extract::JsonBytes;
use super::wait::{requested_wait, Wait};
use crate::app::{restore_planner, AppState, SharedPlanner};
use crate::blocking::run_blocking;
use crate::planning::{Planner, Step};
use crate::request::{from_json, parse_session_request};
use crate::session::{
    candidate_questions, now_rfc3339, options_view, rfc3339_of_millis, step_view, Answer,
    CandidateQuestion, SessionBody, SessionRecord, Status, StepView,
};
use crate::store::{AnswerRow, IdempotencyKey, Inserted, NewSession, RecordedAnswer, SessionRow};
use crate::stored::analysis_to_json;
use crate::warnings::warning_text;

/// Longest accepted session id.
const MAX_ID_LEN: usize = 64;

/// The body of `POST /v1/sessions/{id}/answers`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct AnswerInput {
    state: String,
    is_subgoal: bool,
}

/// Rejects ids that cannot name a session (400); unknown ones are 404 later.
fn check_id(id: &str) -> Result<(), ApiError> {
    let well_formed = !id.is_empty()
        && id.len() <= MAX_ID_LEN
        && id
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_');
    if well_formed {
        Ok(())
    } else {
        Err(ApiError::bad_request(format!(
            "a session id has 1 to {MAX_ID_LEN} characters from [A-Za-z0-9_-]"
        )))
    }
}

async fn load(state: &AppState, id: &str) -> Result<(SessionRow, Vec<AnswerRow>), ApiError> {
    check_id(id)?;
    state
        .store
        .get(id)
        .await?
        .ok_or_else(|| ApiError::not_found(format!("no session {id:?}")))
}

fn body_of(state: &AppState, row: &SessionRow, answers: &[AnswerRow]) -> SessionBody {
    let progress = state
        .live
        .progress(&row.id)
        .or_else(|| row.stored_progress());
    let record = SessionRecord {
        id: row.id.clone(),
        status: row.status,
        created_at: row.created_at.clone(),
        progress,
        options: row.options.0.clone(),
        answers: answers
            .iter()
            .map(|a| Answer {
                state: a.state.clone(),
                is_subgoal: a.is_subgoal,
            })
            .collect(),
        failure: row.failure.clone(),
        warnings: row.warnings.0.clone(),
        expires_at: row.expires_at.map(rfc3339_of_millis),
    };
    let results = row.results.as_ref().map(|r| r.0.clone());
    let step = row.step.as_ref().map(|s| s.0.clone());
    SessionBody::assemble(record, results, step)
}

fn location(id: &str) -> HeaderValue {
    HeaderValue::from_str(&format!("/v1/sessions/{id}")).expect("ids are header-safe")
}

/// The `Idempotency-Key` of a request: 1 to 255 visible ASCII characters.
fn idempotency_key(headers: &HeaderMap) -> Result<Option<&str>, ApiError> {
    let Some(value) = headers.get("idempotency-key") else {
        return Ok(None);
    };
    let key = value.to_str().unwrap_or("");
    let visible = (1..=255).contains(&key.len()) && key.bytes().all(|b| b.is_ascii_graphic());
    if visible {
        Ok(Some(key))
    } else {
        Err(ApiError::bad_request(
            "Idempotency-Key must be 1 to 255 visible ASCII characters",
        ))
    }
}

/// `POST /v1/sessions`: validate, store, queue; `202` with the session. A
/// repeat with the same `Idempotency-Key` and body gets the same session.
pub async fn create(
    State(state): State<AppState>,
    request_headers: HeaderMap,
    JsonBytes(bytes): JsonBytes,
) -> Result<Response, ApiError> {
    let text = std::str::from_utf8(&bytes)
        .map_err(|_| ApiError::bad_request("the body is not UTF-8"))?
        .to_owned();
    let limits = state.settings.limits;
    let key = idempotency_key(&request_headers)?;
    let body_hash = entity_tag(&bytes);
    let (request, problem) = run_blocking(move || parse_session_request(&bytes, &limits))
        .await
        .map_err(ApiError::internal)??;
    let mut id = uuid::Uuid::new_v4().to_string();
    let options = options_view(&problem.options, request.options.as_ref());
    let new = NewSession {
        id: &id,
        created_at: &now_rfc3339(),
        request: &text,
        options: &options,
        warnings: &problem.warnings,
        expires_at: state.settings.expiry_from_now(),
    };
    let key = key.map(|key| IdempotencyKey {
        key,
        body_hash: &body_hash,
    });
    let inserted = state
        .store
        .insert(&new, state.settings.max_sessions, key.as_ref())
        .await?;
    match inserted {
        Inserted::New => state.wake.notify_one(),
        Inserted::Repeat(existing) => id = existing,
        Inserted::KeyReused => {
            // The pointer "" is the whole body: it is what differs.
            return Err(ApiError::invalid(vec![crate::planning::FieldError::new(
                "",
                "this Idempotency-Key was used with another body in the last 24 hours; use a \
                 new key for a new session",
            )]));
        }
        Inserted::Full => {
            return Err(ApiError::new(
                StatusCode::SERVICE_UNAVAILABLE,
                format!(
                    "the service holds its maximum of {} sessions; delete finished ones or try \
                     again once older ones expire",
                    state.settings.max_sessions
                ),
            ))
        }
    }
    let (row, answers) = state
        .store
        .get_just_created(&id)
        .await?
        .ok_or_else(|| ApiError::internal(format!("session {id} vanished after its insert")))?;
    let body = body_of(&state, &row, &answers);
    let mut headers = HeaderMap::new();
    headers.insert(header::LOCATION, location(&id));
    // Every 202 tells a polling client when to look again (SPEC 4.1).
    headers.insert(header::RETRY_AFTER, HeaderValue::from_static("1"));
    Ok((StatusCode::ACCEPTED, headers, Json(body)).into_response())
}

/// A session body as sent, with its entity tag.
pub(super) struct Snapshot {
    pub(super) body: SessionBody,
    pub(super) bytes: Vec<u8>,
    pub(super) tag: String,
}

/// The session now.
pub(super) async fn snapshot(state: &AppState, id: &str) -> Result<Snapshot, ApiError> {
    let (row, answers) = load(state, id).await?;
    let body = body_of(state, &row, &answers);
    let bytes = serde_json::to_vec(&body).expect("the body serializes");
    let tag = entity_tag(&bytes);
    Ok(Snapshot { body, bytes, tag })
}

/// The session once `settled` holds for it, or once `wait` is over (or the
/// service shuts down). Woken by the session's changes, never by polling.
async fn hold(
    state: &AppState,
    id: &str,
    wait: &Wait,
    settled: impl Fn(&Snapshot) -> bool,
) -> Result<Snapshot, ApiError> {
    if wait.duration.is_zero() {
        return snapshot(state, id).await;
    }
    let deadline = tokio::time::Instant::now() + wait.duration;
    loop {
        // Subscribed before reading, so a change in between still wakes.
        let mut changes = state.live.watch(id);
        let now = snapshot(state, id).await?;
        if settled(&now) || tokio::time::Instant::now() >= deadline {
            return Ok(now);
        }
        // Nothing of the session is kept while held: thousands may wait.
        drop(now);
        tokio::select! {
            _ = changes.changed() => {}
            _ = tokio::time::sleep_until(deadline) => {}
            _ = state.shutdown.cancelled() => return snapshot(state, id).await,
        }
    }
}

fn is_computing(status: Status) -> bool {
    matches!(status, Status::Queued | Status::Computing)
}

/// `GET /v1/sessions/{id}`, with an `ETag` that changes exactly when the
/// body does; `If-None-Match` with the current tag is a `304`. With a
/// wait, held while computing, or with `If-None-Match` until the body
/// changes (SPEC 4.1).
pub async fn get(
    State(state): State<AppState>,
    Path(id): Path<String>,
    uri: Uri,
    request_headers: HeaderMap,
) -> Result<Response, ApiError> {
    check_id(&id)?;
    let wait = requested_wait(uri.query(), &request_headers)?;
    let conditional = request_headers.contains_key(header::IF_NONE_MATCH);
    let now = hold(&state, &id, &wait, |now| {
        if conditional {
            !none_match(&request_headers, &now.tag)
        } else {
            !is_computing(now.body.status)
        }
    })
    .await?;
    let mut headers = HeaderMap::new();
    headers.insert(
        header::ETAG,
        HeaderValue::from_str(&now.tag).expect("a hex tag is a header value"),
    );
    if none_match(&request_headers, &now.tag) {
        return Ok(wait.mark((StatusCode::NOT_MODIFIED, headers).into_response()));
    }
    headers.insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("application/json"),
    );
    Ok(wait.mark((StatusCode::OK, headers, now.bytes).into_response()))
}

/// A strong entity tag of a body: its 64-bit hash by `DefaultHasher::new()`
/// (fixed keys, so the same body gets the same tag in every process of one
/// build), quoted.
pub fn entity_tag(body: &[u8]) -> String {
    use std::hash::{Hash, Hasher};
    let mut hasher = std::hash::DefaultHasher::new();
    body.hash(&mut hasher);
    format!("\"{:016x}\"", hasher.finish())
}

/// Whether `If-None-Match` names `tag` (or is `*`): RFC 9110's weak
/// comparison, so `W/"…"` matches too.
pub fn none_match(headers: &HeaderMap, tag: &str) -> bool {
    headers
        .get_all(header::IF_NONE_MATCH)
        .iter()
        .filter_map(|value| value.to_str().ok())
        .flat_map(|value| value.split(','))
        .map(|candidate| candidate.trim())
        .any(|candidate| candidate == "*" || candidate.trim_start_matches("W/") == tag)
}

/// `GET /v1/sessions/{id}/query`: `200` the next query, `202` while
/// computing; with a wait, held while computing.
pub async fn query(
    State(state): State<AppState>,
    Path(id): Path<String>,
    uri: Uri,
    request_headers: HeaderMap,
) -> Result<Response, ApiError> {
    check_id(&id)?;
    let wait = requested_wait(uri.query(), &request_headers)?;
    let now = hold(&state, &id, &wait, |now| !is_computing(now.body.status)).await;
    Ok(wait.mark(match now {
        Ok(now) => query_response(&id, now.body),
        Err(e) => e.into_response(),
    }))
}

fn query_response(id: &str, body: SessionBody) -> Response {
    let answer: Result<Response, ApiError> = match body.status {
        Status::Queued | Status::Computing => {
            let mut headers = HeaderMap::new();
            headers.insert(header::RETRY_AFTER, HeaderValue::from_static("1"));
            Ok((StatusCode::ACCEPTED, headers, Json(body)).into_response())
        }
        Status::AwaitingAnswer => match body.next_query {
            Some(q) => Ok(Json(q).into_response()),
            None => Err(ApiError::internal(format!(
                "session {id} awaits an answer without a query"
            ))),
        },
        Status::Finished => Err(ApiError::conflict(
            "the session is finished: no query remains; GET its policy",
        )),
        Status::Failed => Err(ApiError::conflict(format!(
            "the session failed: {}",
            body.failure.unwrap_or_default()
        ))),
    };
    answer.unwrap_or_else(IntoResponse::into_response)
}

/// The session's planner: the cached one, or one restored from the store.
async fn planner_of(state: &AppState, row: &SessionRow) -> Result<SharedPlanner, ApiError> {
    if let Some(planner) = state.live.planner(&row.id) {
        return Ok(planner);
    }
    let (stored, budget) = (row.clone(), state.settings.budget);
    let planner = run_blocking(move || restore_planner(&stored, budget))
        .await
        .map_err(ApiError::internal)?
        .map_err(ApiError::internal)?;
    Ok(state.live.keep_planner(&row.id, planner))
}

/// `GET /v1/sessions/{id}/questions`: every candidate with the question and
/// explanation a person would be asked (SPEC 4.1's words), for front ends
/// that show them all; `409` until computed.
pub async fn questions(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<Vec<CandidateQuestion>>, ApiError> {
    let (row, _) = load(&state, &id).await?;
    match row.status {
        Status::Queued | Status::Computing => {
            return Err(ApiError::conflict("the session is still computing"))
        }
        Status::Failed => {
            return Err(ApiError::conflict(
                "the session failed; it has no candidates",
            ))
        }
        Status::AwaitingAnswer | Status::Finished => {}
    }
    let planner = planner_of(&state, &row).await?;
    let words = run_blocking(move || {
        let planner = planner
            .lock()
            .map_err(|_| ApiError::internal("a planner lock was poisoned"))?;
        Ok::<_, ApiError>(candidate_questions(&planner))
    })
    .await
    .map_err(ApiError::internal)??;
    Ok(Json(words))
}

/// `GET /v1/sessions/{id}/request`: the request body as it was posted, so
/// that another client (the web page in another tab, say) can draw the
/// models of a session it did not create.
pub async fn request(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let (row, _) = load(&state, &id).await?;
    Ok((
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("application/json"),
        )],
        row.request,
    )
        .into_response())
}

/// `GET /v1/sessions/{id}/policy`: the outcome once finished.
pub async fn policy(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let (row, answers) = load(&state, &id).await?;
    let body = body_of(&state, &row, &answers);
    match (body.status, body.outcome) {
        (Status::Finished, Some(outcome)) => Ok(Json(outcome).into_response()),
        (Status::Queued | Status::Computing, _) => {
            Err(ApiError::conflict("the session is still computing"))
        }
        (Status::Failed, _) => Err(ApiError::conflict(format!(
            "the session failed: {}",
            body.failure.unwrap_or_default()
        ))),
        _ => Err(ApiError::conflict(
            "questions remain: answer the next query first",
        )),
    }
}

/// `DELETE /v1/sessions/{id}`.
pub async fn delete(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<StatusCode, ApiError> {
    check_id(&id)?;
    let lock = state.live.session_lock(&id);
    let _guard = lock.lock().await;
    if !state.store.delete(&id).await? {
        return Err(ApiError::not_found(format!("no session {id:?}")));
    }
    state.live.forget(&id);
    Ok(StatusCode::NO_CONTENT)
}

/// `POST /v1/sessions/{id}/answers`: store an answer, return the session.
pub async fn answer(
    State(state): State<AppState>,
    Path(id): Path<String>,
    JsonBytes(bytes): JsonBytes,
) -> Result<Json<SessionBody>, ApiError> {
    check_id(&id)?;
    let input: AnswerInput = from_json(&bytes)?;
    // Answers to one session are applied one at a time. The guard is owned
    // so that the commit below can keep it if this request is dropped.
    let guard = state.live.session_lock(&id).lock_owned().await;
    let (row, answers) = load(&state, &id).await?;
    match row.status {
        Status::Queued | Status::Computing => {
            return Err(ApiError::conflict(
                "the session is still computing; retry when it awaits an answer",
            ))
        }
        Status::Failed => {
            return Err(ApiError::conflict(
                "the session failed; it takes no answers",
            ))
        }
        Status::AwaitingAnswer | Status::Finished => {}
    }
    let results = (row.results.as_ref())
        .ok_or_else(|| ApiError::internal(format!("session {id} has no results")))?;
    if !results.candidates.iter().any(|c| c.state == input.state) {
        return Err(ApiError::invalid(vec![crate::planning::FieldError::new(
            "/state",
            format!("{:?} is not a candidate of this session", input.state),
        )]));
    }
    if let Some(previous) = answers.iter().find(|a| a.state == input.state) {
        if previous.is_subgoal == input.is_subgoal {
            return Ok(Json(body_of(&state, &row, &answers)));
        }
        return Err(ApiError::conflict(format!(
            "{:?} was already answered with is_subgoal = {}",
            input.state, previous.is_subgoal
        )));
    }
    if row.status == Status::Finished {
        return Err(ApiError::conflict(
            "the session is finished; it takes no more answers",
        ));
    }
    let planner = planner_of(&state, &row).await?;
    let mut all: Vec<(String, bool)> = answers
        .iter()
        .map(|a| (a.state.clone(), a.is_subgoal))
        .collect();
    all.push((input.state.clone(), input.is_subgoal));
    let deadline = std::time::Instant::now() + state.settings.request_timeout;
    let stepped = run_blocking(move || {
        let mut planner = planner
            .lock()
            .map_err(|_| ApiError::internal("a planner lock was poisoned"))?;
        next_step(&mut planner, &all, deadline)
    })
    .await
    .map_err(ApiError::internal)??;
    let Stepped {
        status,
        step,
        analysis,
        new_warnings,
    } = stepped;
    let warnings = (!new_warnings.is_empty()).then(|| {
        let mut all = row.warnings.0.clone();
        all.extend(new_warnings);
        all
    });
    let expires_at = state.settings.expiry_from_now();
    let recorded = RecordedAnswer {
        session: id.clone(),
        position: answers.len(),
        state: input.state.clone(),
        is_subgoal: input.is_subgoal,
        status,
        step: step.clone(),
        analysis: analysis.clone(),
        warnings: warnings.clone(),
        expires_at,
    };
    // The commit runs in its own task that holds the session's lock: if
    // this request is dropped (timeout, client gone) while the answer waits
    // in the commit queue, the answer is still committed before any retry
    // reads the session, so the retry is a repeat (a 200 no-op), never a
    // second insert at the same position.
    let store = state.store.clone();
    tokio::spawn(async move {
        let _guard = guard;
        store.record_answer(recorded).await
    })
    .await
    .map_err(ApiError::internal)??;
    state.live.changed(&id);
    // The session lock is held, so the stored session is this one.
    let mut row = row;
    let mut answers = answers;
    row.status = status;
    row.step = Some(sqlx::types::Json(step));
    row.expires_at = expires_at;
    if analysis.is_some() {
        row.analysis = analysis;
    }
    if let Some(warnings) = warnings {
        row.warnings = sqlx::types::Json(warnings);
    }
    answers.push(AnswerRow {
        state: input.state,
        is_subgoal: input.is_subgoal,
    });
    Ok(Json(body_of(&state, &row, &answers)))
}

/// What answering leads to.
struct Stepped {
    status: Status,
    step: StepView,
    /// The analysis to store when taking the step moved the planner to
    /// another strategy tier (so a restart resumes the same way).
    analysis: Option<String>,
    /// The words of the warnings that taking the step added.
    new_warnings: Vec<String>,
}

/// The step after `answers`.
fn next_step(
    planner: &mut Planner,
    answers: &[(String, bool)],
    deadline: std::time::Instant,
) -> Result<Stepped, ApiError> {
    let (tier_before, warnings_before) =
        (planner.analysis().tier, planner.analysis().warnings.len());
    let mut indexed = Vec::with_capacity(answers.len());
    for (state, is_subgoal) in answers {
        let candidate = planner
            .problem()
            .index
            .get(state)
            .and_then(|&s| planner.candidate_index(s))
            .ok_or_else(|| {
                ApiError::internal(format!("stored answer for non-candidate {state:?}"))
            })?;
        indexed.push((candidate, *is_subgoal));
    }
    let step = planner
        .step(&indexed, Some(deadline))
        .map_err(|e| match e {
            crate::planning::PlanError::StrategyTooLarge(_)
            | crate::planning::PlanError::ProductTooLarge(_)
            | crate::planning::PlanError::Stopped(_) => {
                ApiError::new(StatusCode::SERVICE_UNAVAILABLE, e.to_string())
            }
            other => ApiError::internal(other),
        })?;
    let status = match step {
        Step::Ask { .. } => Status::AwaitingAnswer,
        Step::Finished(_) => Status::Finished,
    };
    let analysis =
        (planner.analysis().tier != tier_before).then(|| analysis_to_json(planner.analysis()));
    let new_warnings = planner.analysis().warnings[warnings_before..]
        .iter()
        .map(warning_text)
        .collect();
    Ok(Stepped {
        status,
        step: step_view(planner, &step, answers.len()),
        analysis,
        new_warnings,
    })
}
