//! Changing an answer: `PUT` and `DELETE` of `…/answers/{state}`, a
//! finished session reopened, `If-Match`, the `409` that names the `PUT`,
//! and the history kept in the study data.

use axum::http::{Method, StatusCode};
use implicit_goals_testkit::fixtures::museum;
use serde_json::{json, Value};

use crate::harness::{on_both_stores, spawn_app, Store, TestApp, TestResponse};
use crate::scenario_support::{call, computed_scenario, get, id_of, start, study};

on_both_stores!(
    a_change_reopens_a_finished_session,
    if_match_guards_a_change,
    a_changed_answer_stays_in_the_study_data,
);

async fn put(app: &TestApp, id: &str, state: &str, body: &Value) -> TestResponse {
    let bytes = serde_json::to_vec(body).unwrap();
    let path = format!("/v1/sessions/{id}/answers/{state}");
    app.send(Method::PUT, &path, Some("application/json"), bytes)
        .await
}

async fn withdraw(app: &TestApp, id: &str, state: &str) -> TestResponse {
    app.delete(&format!("/v1/sessions/{id}/answers/{state}"))
        .await
}

async fn computed_museum(app: &TestApp) -> String {
    let id = app.create(&museum()).await;
    app.wait_computed(&id).await;
    id
}

async fn a_change_reopens_a_finished_session(store: Store) {
    let app = spawn_app(store).await;
    let id = computed_museum(&app).await;
    app.answer(&id, "bridge", true).await;
    let finished = app.answer(&id, "centre", false).await.json().clone();
    assert_eq!(finished["status"], "finished", "{finished}");
    assert_eq!(
        finished["outcome"]["subgoals"],
        json!(["street", "bridge", "square"])
    );

    // A contradicting POST is still a conflict, and says how to change it.
    let conflict = app.answer(&id, "centre", true).await;
    assert_eq!(conflict.status, StatusCode::CONFLICT);
    let detail = conflict.json()["detail"].as_str().unwrap();
    assert!(
        detail.contains(&format!("PUT /v1/sessions/{id}/answers/centre")),
        "{detail}"
    );

    // Both routes confirmed: still finished, now infeasible.
    let changed = put(&app, &id, "centre", &json!({"is_subgoal": true})).await;
    assert_eq!(changed.status, StatusCode::OK, "{}", changed.text);
    let changed = changed.json();
    assert_eq!(changed["status"], "finished");
    assert_eq!(changed["outcome"]["kind"], "infeasible");
    assert_eq!(
        changed["answers"],
        json!([{"state": "bridge", "is_subgoal": true}, {"state": "centre", "is_subgoal": true}])
    );
    // Setting the answer it has changes nothing.
    let same = put(&app, &id, "centre", &json!({"is_subgoal": true})).await;
    assert_eq!(same.json(), changed);

    // Unsure of the bridge: the centre's route is open, and questions
    // remain about the street and the square.
    let reopened = put(&app, &id, "bridge", &json!({"not_sure": true})).await;
    let reopened = reopened.json();
    assert_eq!(reopened["status"], "awaiting_answer", "{reopened}");
    assert_eq!(reopened["outcome"], Value::Null);
    let asked = reopened["next_query"]["state"].as_str().unwrap();
    assert!(["street", "square"].contains(&asked), "{asked}");
    assert_eq!(
        reopened["answers"],
        json!([{"state": "centre", "is_subgoal": true}, {"state": "bridge", "not_sure": true}])
    );
    let query = app.get(&format!("/v1/sessions/{id}/query")).await;
    assert_eq!(query.status, StatusCode::OK);

    // Withdrawn: unknown again, and askable.
    let withdrawn = withdraw(&app, &id, "centre").await;
    assert_eq!(withdrawn.status, StatusCode::OK, "{}", withdrawn.text);
    assert_eq!(
        withdrawn.json()["answers"],
        json!([{"state": "bridge", "not_sure": true}])
    );
    assert_eq!(withdrawn.json()["next_query"]["asked_so_far"], 1);
    // Withdrawing what is not there changes nothing.
    let again = withdraw(&app, &id, "centre").await;
    assert_eq!(again.status, StatusCode::OK);
    assert_eq!(again.json(), withdrawn.json());

    // Every answer taken back: none left.
    let none = withdraw(&app, &id, "bridge").await;
    assert_eq!(none.json()["answers"], json!([]));
    assert_eq!(
        app.get(&format!("/v1/sessions/{id}")).await.json(),
        none.json()
    );
    put(&app, &id, "bridge", &json!({"not_sure": true})).await;

    // Not a candidate: no such answer to change.
    let nowhere = put(&app, &id, "hotel", &json!({"is_subgoal": true})).await;
    assert_eq!(nowhere.status, StatusCode::NOT_FOUND);
    assert_eq!(
        withdraw(&app, &id, "hotel").await.status,
        StatusCode::NOT_FOUND
    );
    let invalid = put(
        &app,
        &id,
        "centre",
        &json!({"is_subgoal": true, "not_sure": true}),
    )
    .await;
    assert_eq!(invalid.status, StatusCode::UNPROCESSABLE_ENTITY);
    assert_eq!(invalid.json()["errors"][0]["pointer"], "/not_sure");
    let stray = put(
        &app,
        &id,
        "centre",
        &json!({"state": "centre", "is_subgoal": true}),
    )
    .await;
    assert_eq!(stray.status, StatusCode::UNPROCESSABLE_ENTITY);

    // A session that is still computing takes no change.
    let queued = app.create(&museum()).await;
    let early = put(&app, &queued, "bridge", &json!({"is_subgoal": true})).await;
    assert_eq!(early.status, StatusCode::CONFLICT);
}

async fn if_match_guards_a_change(store: Store) {
    let app = spawn_app(store).await;
    let id = computed_museum(&app).await;
    app.answer(&id, "bridge", true).await;
    let read = app.get(&format!("/v1/sessions/{id}")).await;
    let tag = read.headers["etag"].to_str().unwrap().to_owned();
    let path = format!("/v1/sessions/{id}/answers/bridge");
    let send = |tag: String, body: Value| {
        let app = &app;
        let path = path.clone();
        async move {
            let headers = [
                ("content-type", "application/json"),
                ("if-match", tag.as_str()),
            ];
            app.send_with(
                Method::PUT,
                &path,
                &headers,
                serde_json::to_vec(&body).unwrap(),
            )
            .await
        }
    };
    let changed = send(tag.clone(), json!({"is_subgoal": false})).await;
    assert_eq!(changed.status, StatusCode::OK, "{}", changed.text);
    // The tag read before the change is stale now.
    let stale = send(tag.clone(), json!({"is_subgoal": true})).await;
    assert_eq!(
        stale.status,
        StatusCode::PRECONDITION_FAILED,
        "{}",
        stale.text
    );
    assert_eq!(stale.content_type, "application/problem+json");
    let weak = send(format!("W/{tag}"), json!({"is_subgoal": true})).await;
    assert_eq!(weak.status, StatusCode::PRECONDITION_FAILED);
    let now = app.get(&format!("/v1/sessions/{id}")).await;
    assert_eq!(
        now.json()["answers"],
        json!([{"state": "bridge", "is_subgoal": false}])
    );
    let fresh = now.headers["etag"].to_str().unwrap().to_owned();
    let headers = [("if-match", fresh.as_str())];
    let withdrawn = app
        .send_with(Method::DELETE, &path, &headers, Vec::new())
        .await;
    assert_eq!(withdrawn.status, StatusCode::OK, "{}", withdrawn.text);
    let any = send("*".into(), json!({"is_subgoal": true})).await;
    assert_eq!(any.status, StatusCode::OK);
}

async fn a_changed_answer_stays_in_the_study_data(store: Store) {
    let app = spawn_app(store).await;
    let (scenario, _) = computed_scenario(&app, &museum()).await;
    let id = id_of(&start(&app, &scenario).await);
    app.answer(&id, "bridge", true).await;
    app.answer(&id, "centre", false).await;
    let before = get(&app, &format!("/v1/scenarios/{scenario}"))
        .await
        .json()
        .clone();
    assert_eq!(before["stats"]["finished"], 1, "{before}");
    put(&app, &id, "centre", &json!({"not_sure": true})).await;
    withdraw(&app, &id, "bridge").await;
    // Reopened: no longer counted as finished.
    let after = get(&app, &format!("/v1/scenarios/{scenario}"))
        .await
        .json()
        .clone();
    assert_eq!(after["stats"]["finished"], 0, "{after}");

    let rows = study(&app, &scenario, 10).await;
    assert!(
        rows.is_empty(),
        "a reopened session is not finished: {rows:?}"
    );
    let all = get(
        &app,
        &format!("/v1/scenarios/{scenario}/sessions?status=all"),
    )
    .await;
    let row: Value = serde_json::from_str(all.text.lines().next().unwrap()).unwrap();
    let answers = row["answers"].as_array().unwrap();
    let given: Vec<(Value, Value, Value, bool)> = answers
        .iter()
        .map(|a| {
            (
                a["state"].clone(),
                a["is_subgoal"].clone(),
                a["not_sure"].clone(),
                a["replaced_at"].is_string(),
            )
        })
        .collect();
    assert_eq!(
        given,
        vec![
            (json!("bridge"), json!(true), Value::Null, true),
            (json!("centre"), json!(false), Value::Null, true),
            (json!("centre"), Value::Null, json!(true), false),
        ],
        "{row}"
    );
    // The replacement answers the question the first one did.
    assert_eq!(answers[2]["asked"], answers[1]["asked"]);
    assert_eq!(answers[2]["asked_at"], answers[1]["asked_at"]);
    assert_eq!(row["questions"], 1, "only the current asked answers count");

    let path = format!("/v1/scenarios/{scenario}/sessions?status=all&shape=answers");
    let tidy = call(&app, Method::GET, &path, &[("accept", "text/csv")], None).await;
    let lines: Vec<&str> = tidy.text.lines().collect();
    assert_eq!(lines.len(), 4, "{}", tidy.text);
    assert!(lines[3].contains(",not_sure,"), "{}", lines[3]);
    assert!(
        lines[3].ends_with(','),
        "the current answer has no replaced_at: {}",
        lines[3]
    );
    assert!(
        !lines[1].ends_with(','),
        "the replaced answer has one: {}",
        lines[1]
    );

    // Answered to the end again: counted once more.
    let mut body = get(&app, &format!("/v1/sessions/{id}"))
        .await
        .json()
        .clone();
    while body["status"] == "awaiting_answer" {
        let asked = body["next_query"]["state"].as_str().unwrap().to_owned();
        body = app.answer(&id, &asked, true).await.json().clone();
    }
    let done = get(&app, &format!("/v1/scenarios/{scenario}"))
        .await
        .json()
        .clone();
    assert_eq!(done["stats"]["finished"], 1, "{done}");
}
