//! What ends a scenario's data, and only that: the operator's deletion of a
//! session or of the scenario with its sessions, and the scenario's own
//! `expires_at`; answers after either are refused.

use std::collections::HashMap;
use std::time::Duration;

use axum::http::StatusCode;
use implicit_goals::settings::Settings;
use implicit_goals_testkit::fixtures::museum;
use serde_json::{json, Value};

use crate::harness::{on_both_stores, spawn_app, spawn_app_with, Store, TestResponse};

use crate::scenario_support::*;

on_both_stores!(
    deleting_a_session_removes_it_from_the_study,
    deleting_a_scenario_deletes_its_sessions,
    a_scenario_expires_only_when_it_says,
    answers_after_a_deletion_or_expiry_are_refused,
);

async fn deleting_a_session_removes_it_from_the_study(store: Store) {
    let app = spawn_app(store).await;
    let (id, read) = computed_scenario(&app, &museum()).await;
    let candidates = candidate_ids(&read);
    let mut sent = HashMap::new();
    let mut order = Vec::new();
    for pattern in [all_yes as Pattern, all_no, alternating, all_no] {
        let started = start(&app, &id).await;
        let sid = id_of(&started);
        sent.insert(sid.clone(), drive(&app, &sid, &pattern).await);
        order.push(sid);
    }
    let gone = order.remove(1);
    let response = delete(&app, &format!("/v1/sessions/{gone}")).await;
    assert_eq!(response.status, StatusCode::NO_CONTENT, "{}", response.text);
    sent.remove(&gone);
    let rows = study(&app, &id, 1000).await;
    let ids: Vec<String> = rows.iter().map(id_of).collect();
    assert_eq!(ids, order);
    let stats = scenario(&app, &id).await["stats"].clone();
    assert_eq!(stats["sessions"], 3, "{stats}");
    assert_eq!(stats["finished"], 3, "{stats}");
    let expected = recount(&rows, &candidates, &sent);
    assert_eq!(stats["candidates"], expected["candidates"], "{stats}");
    assert_eq!(stats["outcomes"], expected["outcomes"], "{stats}");
    assert_eq!(stats["questions"]["counts"], expected["counts"], "{stats}");

    // A learning scenario does not fit on a deleted session.
    let mut body = museum();
    body["learn"] = json!(true);
    body["refit_every"] = json!(2);
    let (learning, _) = computed_scenario(&app, &body).await;
    let first = start(&app, &learning).await;
    drive(&app, &id_of(&first), &all_yes).await;
    assert_eq!(
        delete(&app, &format!("/v1/sessions/{}", id_of(&first)))
            .await
            .status,
        StatusCode::NO_CONTENT
    );
    let second = start(&app, &learning).await;
    drive(&app, &id_of(&second), &all_no).await;
    for _ in 0..25 {
        let prior = get(&app, &format!("/v1/scenarios/{learning}/prior"))
            .await
            .json()
            .clone();
        assert_eq!(
            prior["version"], 0,
            "fitted with a deleted session: {prior}"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let third = start(&app, &learning).await;
    drive(&app, &id_of(&third), &alternating).await;
    let prior = prior_reaching(&app, &learning, 1).await;
    assert_eq!(prior["version"], 1, "{prior}");
    assert_eq!(prior["sessions_used"], 2, "{prior}");
}

async fn deleting_a_scenario_deletes_its_sessions(store: Store) {
    let app = spawn_app(store).await;
    let (id, _) = computed_scenario(&app, &museum()).await;
    let open = start(&app, &id).await;
    let done = start(&app, &id).await;
    drive(&app, &id_of(&done), &all_yes).await;
    let fresh = fresh_session(&app, &museum()).await;
    let response = delete(&app, &format!("/v1/scenarios/{id}")).await;
    assert_eq!(response.status, StatusCode::NO_CONTENT, "{}", response.text);
    assert!(response.body.is_empty());
    for path in [
        format!("/v1/scenarios/{id}"),
        format!("/v1/scenarios/{id}/sessions"),
        format!("/v1/scenarios/{id}/prior"),
        format!("/v1/sessions/{}", id_of(&open)),
        format!("/v1/sessions/{}", id_of(&done)),
        format!("/v1/sessions/{}/query", id_of(&open)),
    ] {
        let response = get(&app, &path).await;
        assert_eq!(
            response.status,
            StatusCode::NOT_FOUND,
            "{path}: {}",
            response.text
        );
        assert!(
            response
                .content_type
                .starts_with("application/problem+json"),
            "{path}"
        );
    }
    assert_eq!(
        delete(&app, &format!("/v1/scenarios/{id}")).await.status,
        StatusCode::NOT_FOUND
    );
    let new = post(&app, "/v1/sessions", &json!({"scenario": id})).await;
    assert_eq!(new.status, StatusCode::NOT_FOUND, "{}", new.text);
    // Other sessions stay.
    assert_eq!(
        session(&app, &id_of(&fresh)).await["status"],
        "awaiting_answer"
    );
    assert_eq!(app.count_rows("sessions").await, 1);
    // A scenario is not deleted as a session.
    let (other, _) = computed_scenario(&app, &museum()).await;
    assert_eq!(
        delete(&app, &format!("/v1/sessions/{other}")).await.status,
        StatusCode::NOT_FOUND
    );
    scenario(&app, &other).await;
}

/// Study data outlives `--session-ttl`: a scenario and its sessions,
/// finished or not, never expire with it. A scenario expires only at the
/// `expires_at` it sets, and its sessions go with it.
async fn a_scenario_expires_only_when_it_says(store: Store) {
    let settings = Settings {
        session_ttl: Some(Duration::from_millis(1000)),
        ..Settings::default()
    };
    let app = spawn_app_with(store, settings, false).await;
    let (kept, read) = computed_scenario(&app, &museum()).await;
    assert!(read["expires_at"].is_null(), "{read}");
    let mut finished = start(&app, &kept).await;
    assert!(finished["expires_at"].is_null(), "{finished}");
    while finished["status"] == "awaiting_answer" {
        let state = next_state(&finished);
        finished = answer(&app, &id_of(&finished), &state, true).await;
    }
    assert!(finished["expires_at"].is_null(), "{finished}");
    let unfinished = start(&app, &kept).await;
    let own = app.create(&museum()).await;
    let at = time::OffsetDateTime::now_utc() + time::Duration::milliseconds(1500);
    let mut expiring = museum();
    expiring["expires_at"] = json!(at
        .format(&time::format_description::well_known::Rfc3339)
        .unwrap());
    let (id, read) = computed_scenario(&app, &expiring).await;
    let expires = time::OffsetDateTime::parse(
        read["expires_at"].as_str().expect("an expiry"),
        &time::format_description::well_known::Rfc3339,
    )
    .unwrap();
    assert!(
        (expires - at).abs() < time::Duration::milliseconds(1),
        "{read}"
    );
    let doomed = start(&app, &id).await;
    tokio::time::sleep(Duration::from_millis(2200)).await;
    app.state.store.evict_expired().await.unwrap();
    let gone = get(&app, &format!("/v1/scenarios/{id}")).await;
    assert_eq!(gone.status, StatusCode::NOT_FOUND, "{}", gone.text);
    let new = post(&app, "/v1/sessions", &json!({"scenario": id})).await;
    assert_eq!(new.status, StatusCode::NOT_FOUND, "{}", new.text);
    let doomed = get(&app, &format!("/v1/sessions/{}", id_of(&doomed))).await;
    assert_eq!(doomed.status, StatusCode::NOT_FOUND, "{}", doomed.text);
    // Past the session lifetime, the plain session is gone and the study's stay.
    let own = get(&app, &format!("/v1/sessions/{own}")).await;
    assert_eq!(own.status, StatusCode::NOT_FOUND, "{}", own.text);
    assert_eq!(scenario(&app, &kept).await["stats"]["finished"], 1);
    for session in [&finished, &unfinished] {
        let read = get(&app, &format!("/v1/sessions/{}", id_of(session))).await;
        assert_eq!(read.status, StatusCode::OK, "{}", read.text);
    }
}

/// A session answered again after its scenario or itself was deleted, or
/// after it expired, is a 404, however recently this process answered it;
/// while it lives, each answer's body is the stored session's.
async fn answers_after_a_deletion_or_expiry_are_refused(store: Store) {
    let settings = Settings {
        session_ttl: Some(Duration::from_millis(3000)),
        ..Settings::default()
    };
    let app = spawn_app_with(store, settings, false).await;
    let models = one_question_each(4);
    let refused = |response: TestResponse, what: &str| {
        assert_eq!(
            response.status,
            StatusCode::NOT_FOUND,
            "{what}: {}",
            response.text
        );
        assert!(
            response
                .content_type
                .starts_with("application/problem+json"),
            "{what}"
        );
        let detail = response.json()["detail"].as_str().unwrap_or_default();
        assert!(detail.starts_with("no session"), "{what}: {detail}");
    };
    let answer_next = |body: Value| {
        let app = &app;
        async move {
            let (id, state) = (id_of(&body), next_state(&body));
            post(
                app,
                &format!("/v1/sessions/{id}/answers"),
                &json!({"state": state, "is_subgoal": false}),
            )
            .await
        }
    };

    // Each answer's body is what a read of the session gives.
    let (scenario_id, _) = computed_scenario(&app, &models).await;
    let mut body = start(&app, &scenario_id).await;
    for _ in 0..2 {
        let answered = answer_next(body).await;
        assert_eq!(answered.status, StatusCode::OK, "{}", answered.text);
        body = answered.json().clone();
        assert_eq!(body, session(&app, &id_of(&body)).await);
    }

    // Finished, it takes repeats and refuses new answers.
    let (finished_id, _) = computed_scenario(&app, &models).await;
    let mut done = start(&app, &finished_id).await;
    let mut last = String::new();
    while done["status"] == "awaiting_answer" {
        last = next_state(&done);
        done = answer(&app, &id_of(&done), &last, false).await;
    }
    let repeat = answer(&app, &id_of(&done), &last, false).await;
    assert_eq!(repeat, done);
    let other = post(
        &app,
        &format!("/v1/sessions/{}/answers", id_of(&done)),
        &json!({"state": last, "is_subgoal": true}),
    )
    .await;
    assert_eq!(other.status, StatusCode::CONFLICT, "{}", other.text);

    // Its scenario deleted.
    assert_eq!(
        delete(&app, &format!("/v1/scenarios/{scenario_id}"))
            .await
            .status,
        StatusCode::NO_CONTENT
    );
    refused(answer_next(body).await, "scenario deleted");

    // Itself deleted.
    let (scenario_id, _) = computed_scenario(&app, &models).await;
    let first = start(&app, &scenario_id).await;
    let answered = answer_next(first).await.json().clone();
    assert_eq!(
        delete(&app, &format!("/v1/sessions/{}", id_of(&answered)))
            .await
            .status,
        StatusCode::NO_CONTENT
    );
    refused(answer_next(answered).await, "session deleted");

    // Its scenario expired: at the time the scenario set, with its sessions.
    let mut expiring = models.clone();
    let at = time::OffsetDateTime::now_utc() + time::Duration::milliseconds(2500);
    expiring["expires_at"] = json!(at
        .format(&time::format_description::well_known::Rfc3339)
        .unwrap());
    let (scenario_id, _) = computed_scenario(&app, &expiring).await;
    let first = start(&app, &scenario_id).await;
    let answered = answer_next(first).await.json().clone();
    tokio::time::sleep(Duration::from_millis(3000)).await;
    refused(answer_next(answered).await, "scenario expired");
}
