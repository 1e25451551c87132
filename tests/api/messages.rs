//! What a client is told when its request is wrong: every 400 names the
//! parameter or header at fault, what it takes and what came; a model of the
//! wrong shape names the shape that was expected.

use axum::http::{Method, StatusCode};
use implicit_goals_testkit::fixtures::museum;
use serde_json::{json, Value};

use crate::harness::{spawn_app, Store, TestApp, TestResponse};

/// The response is a 400 problem whose detail has every one of `words`.
fn assert_bad_request(response: &TestResponse, words: &[&str]) {
    assert_eq!(
        response.status,
        StatusCode::BAD_REQUEST,
        "{}",
        response.text
    );
    assert!(
        response
            .content_type
            .starts_with("application/problem+json"),
        "{}",
        response.content_type
    );
    let detail = response.json()["detail"].as_str().unwrap();
    assert_ne!(detail, "Bad Request");
    for word in words {
        assert!(detail.contains(word), "{word:?} is not in {detail:?}");
    }
}

async fn session(app: &TestApp) -> String {
    let id = app.create(&museum()).await;
    app.wait_computed(&id).await;
    id
}

#[tokio::test]
async fn a_bad_models_parameter_says_which_forms_there_are() {
    let app = spawn_app(Store::Sqlite).await;
    let id = session(&app).await;
    let response = app
        .get(&format!("/v1/sessions/{id}/request?models=bogus"))
        .await;
    assert_bad_request(
        &response,
        &["models", "\"tabular\"", "\"as_posted\"", "\"bogus\""],
    );
    assert_eq!(
        response.json()["detail"],
        r#"models must be "tabular" or "as_posted" (or absent), got "bogus""#
    );
    let empty = app.get(&format!("/v1/sessions/{id}/request?models=")).await;
    assert_bad_request(&empty, &["models", "got \"\""]);
    let twice = app
        .get(&format!(
            "/v1/sessions/{id}/request?models=tabular&models=as_posted"
        ))
        .await;
    assert_bad_request(&twice, &["models may be given once", "2 times"]);
    // The good forms and other parameters still answer.
    for query in ["", "?models=tabular", "?models=as_posted", "?other=1"] {
        let response = app.get(&format!("/v1/sessions/{id}/request{query}")).await;
        assert_eq!(
            response.status,
            StatusCode::OK,
            "{query}: {}",
            response.text
        );
    }
}

#[tokio::test]
async fn a_bad_wait_says_what_it_takes() {
    let app = spawn_app(Store::Sqlite).await;
    let id = session(&app).await;
    for route in ["", "/query"] {
        for bad in ["abc", "99", "-1"] {
            let response = app
                .get(&format!("/v1/sessions/{id}{route}?wait={bad}"))
                .await;
            assert_bad_request(&response, &["wait", "0 to 25", &format!("{bad:?}")]);
        }
    }
}

#[tokio::test]
async fn a_bad_session_id_says_what_an_id_is() {
    let app = spawn_app(Store::Sqlite).await;
    let long = "a".repeat(100);
    let cases = [
        ("bad%20id".to_owned(), "got \"bad id\""),
        ("%C3%A9t%C3%A9".to_owned(), "got \"été\""),
        (long, "got 100 characters"),
    ];
    for (id, got) in &cases {
        for route in ["", "/query", "/policy", "/request", "/questions"] {
            let response = app.get(&format!("/v1/sessions/{id}{route}")).await;
            assert_bad_request(&response, &["session id", "[A-Za-z0-9_-]", got]);
        }
    }
    // Not UTF-8 once decoded: still a sentence, not the bare reason.
    let response = app.get("/v1/sessions/%FF").await;
    assert_bad_request(&response, &["session id", "not UTF-8"]);
}

#[tokio::test]
async fn a_bad_idempotency_key_says_what_a_key_is() {
    let app = spawn_app(Store::Sqlite).await;
    let body = serde_json::to_vec(&museum()).unwrap();
    let long = "k".repeat(300);
    for (key, got) in [
        ("", "got an empty value"),
        ("two words", "got a value with byte 0x20 in it"),
        (long.as_str(), "got 300 characters"),
    ] {
        let response = app
            .send_with(
                Method::POST,
                "/v1/sessions",
                &[
                    ("content-type", "application/json"),
                    ("idempotency-key", key),
                ],
                body.clone(),
            )
            .await;
        assert_bad_request(&response, &["Idempotency-Key", "1 to 255", got]);
    }
}

/// The first error of a 422 answer to `body`: its pointer and message.
async fn first_error(app: &TestApp, body: &Value) -> (String, String) {
    let response = app.post("/v1/sessions", body).await;
    assert_eq!(
        response.status,
        StatusCode::UNPROCESSABLE_ENTITY,
        "{}",
        response.text
    );
    assert!(response
        .content_type
        .starts_with("application/problem+json"));
    let error = &response.json()["errors"][0];
    let (pointer, message) = (
        error["pointer"].as_str().unwrap().to_owned(),
        error["message"].as_str().unwrap().to_owned(),
    );
    let detail = response.json()["detail"].as_str().unwrap();
    assert!(
        detail.contains(&pointer) && detail.contains(&message),
        "{detail}"
    );
    (pointer, message)
}

#[tokio::test]
async fn models_of_the_wrong_shape_say_which_shape_was_expected() {
    let app = spawn_app(Store::Sqlite).await;
    let good = museum();
    // The two files swapped: the humans' array in the robot's place.
    let swapped = json!({"robot": good["humans"], "humans": good["robot"]});
    let (pointer, message) = first_error(&app, &swapped).await;
    assert_eq!(pointer, "/robot");
    assert!(
        message.starts_with("expected a model (an object with `states`"),
        "{message}"
    );
    assert!(
        message.contains("`grid`, `gymnasium`, `drn` or `prism`"),
        "{message}"
    );
    assert!(message.ends_with("got an array"), "{message}");

    let one_human = json!({"robot": good["robot"], "humans": good["humans"][0]});
    let (pointer, message) = first_error(&app, &one_human).await;
    assert_eq!(pointer, "/humans");
    assert_eq!(message, "expected an array of models, got an object");

    let nested = json!({"robot": good["robot"], "humans": [good["humans"][0], [1]]});
    let (pointer, message) = first_error(&app, &nested).await;
    assert_eq!(pointer, "/humans/1");
    assert!(message.ends_with("got an array"), "{message}");

    for (value, got) in [
        (json!("robot.json"), "got a string"),
        (json!(3), "got a number"),
        (json!(null), "got null"),
        (json!(true), "got true or false"),
    ] {
        let body = json!({"robot": value, "humans": good["humans"]});
        let (pointer, message) = first_error(&app, &body).await;
        assert_eq!(pointer, "/robot");
        assert!(message.ends_with(got), "{message}");
    }

    let (pointer, message) = first_error(&app, &json!([good["robot"], good["humans"]])).await;
    assert_eq!(pointer, "");
    assert!(
        message.starts_with("expected a session request (an object with `robot`"),
        "{message}"
    );
    assert!(message.ends_with("got an array"), "{message}");

    // Errors inside a model of the right shape still point into it.
    let mut bad_start = good.clone();
    bad_start["robot"]["start"] = json!(3);
    let (pointer, _) = first_error(&app, &bad_start).await;
    assert_eq!(pointer, "/robot/start");
}
