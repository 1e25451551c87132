//! Requests the API refuses: problem bodies for malformed requests, and
//! 422s that point at the field, configured size limits included.

use axum::http::{Method, StatusCode};
use implicit_goals::settings::Settings;
use implicit_goals_testkit::fixtures::museum;
use serde_json::json;

use crate::harness::{on_both_stores, spawn_app, spawn_app_with, Store};

on_both_stores!(
    validation_errors_point_at_the_field,
    malformed_requests_get_problem_bodies,
    configured_request_limits_are_422s_at_the_field,
    names_out_of_range_point_at_their_field,
);

async fn validation_errors_point_at_the_field(store: Store) {
    let app = spawn_app(store).await;
    let mut body = museum();
    body["humans"][1]["transitions"][2]["outcomes"] = json!({"square": 0.5});
    let response = app.post("/v1/sessions", &body).await;
    assert_eq!(response.status, StatusCode::UNPROCESSABLE_ENTITY);
    assert_eq!(
        response.json()["errors"][0]["pointer"],
        "/humans/1/transitions/2/outcomes"
    );
    let mut body = museum();
    body["options"] = json!({"discount": 2});
    let response = app.post("/v1/sessions", &body).await;
    assert_eq!(response.json()["errors"][0]["pointer"], "/options/discount");
    let mut body = museum();
    body["robot"]["colour"] = json!("red");
    let response = app.post("/v1/sessions", &body).await;
    assert_eq!(response.status, StatusCode::UNPROCESSABLE_ENTITY);
    assert!(response.json()["errors"][0]["message"]
        .as_str()
        .unwrap()
        .contains("colour"));
    let mut body = museum();
    body["humans"] = json!("everyone");
    let response = app.post("/v1/sessions", &body).await;
    assert_eq!(response.status, StatusCode::UNPROCESSABLE_ENTITY);
    assert_eq!(response.json()["errors"][0]["pointer"], "/humans");
    let mut body = museum();
    body["options"] = json!({"priors": {"square": 0.9, "hotel": 0.2}, "costs": {"museum": 2}});
    let id = app.create(&body).await;
    let session = app.wait_computed(&id).await;
    let warnings = session["warnings"].as_array().unwrap();
    assert_eq!(warnings.len(), 2, "{warnings:?}");
    assert_eq!(
        session["options"]["priors"],
        json!({"square": 0.9, "hotel": 0.2})
    );
}

async fn malformed_requests_get_problem_bodies(store: Store) {
    let settings = Settings {
        body_limit: 64 * 1024,
        ..Settings::default()
    };
    let app = spawn_app_with(store, settings, true).await;
    type Case<'a> = (Method, &'a str, Option<&'a str>, Vec<u8>, StatusCode);
    #[rustfmt::skip]
    let cases: Vec<Case> = vec![
        (Method::POST, "/v1/sessions", Some("application/json"), b"{\"robot\": ".to_vec(), StatusCode::BAD_REQUEST),
        (Method::POST, "/v1/sessions", Some("application/json"), b"{\"robot\": 1".to_vec(), StatusCode::BAD_REQUEST),
        (Method::POST, "/v1/sessions", Some("application/json"), Vec::new(), StatusCode::BAD_REQUEST),
        (Method::POST, "/v1/sessions", Some("text/plain"), b"{}".to_vec(), StatusCode::UNSUPPORTED_MEDIA_TYPE),
        (Method::POST, "/v1/sessions", None, b"{}".to_vec(), StatusCode::UNSUPPORTED_MEDIA_TYPE),
        (Method::POST, "/v1/sessions", Some("application/json"), b"{}".to_vec(), StatusCode::UNPROCESSABLE_ENTITY),
        (Method::POST, "/v1/sessions", Some("application/json"), b"[1, 2]".to_vec(), StatusCode::UNPROCESSABLE_ENTITY),
        (Method::POST, "/v1/sessions", Some("application/json"), vec![b' '; 100 * 1024], StatusCode::PAYLOAD_TOO_LARGE),
        (Method::POST, "/v1/sessions", Some("application/json"), vec![0xff, 0xfe], StatusCode::BAD_REQUEST),
        (Method::GET, "/v1/nothing", None, Vec::new(), StatusCode::NOT_FOUND),
        (Method::GET, "/v1/sessions/no-such-session", None, Vec::new(), StatusCode::NOT_FOUND),
        (Method::GET, "/v1/sessions/bad%20id", None, Vec::new(), StatusCode::BAD_REQUEST),
        (Method::GET, "/v1/sessions/aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa", None, Vec::new(), StatusCode::BAD_REQUEST),
        (Method::PUT, "/v1/sessions", Some("application/json"), b"{}".to_vec(), StatusCode::METHOD_NOT_ALLOWED),
        (Method::PATCH, "/healthz", None, Vec::new(), StatusCode::METHOD_NOT_ALLOWED),
        (Method::DELETE, "/v1/sessions/unknown", None, Vec::new(), StatusCode::NOT_FOUND),
        (Method::GET, "/v1/sessions/unknown/query", None, Vec::new(), StatusCode::NOT_FOUND),
        (Method::GET, "/v1/sessions/unknown/policy", None, Vec::new(), StatusCode::NOT_FOUND),
        (Method::POST, "/v1/sessions/unknown/answers", Some("application/json"), br#"{"state": "a", "is_subgoal": true}"#.to_vec(), StatusCode::NOT_FOUND),
        (Method::POST, "/v1/sessions/unknown/answers", Some("application/json"), br#"{"state": "a"}"#.to_vec(), StatusCode::UNPROCESSABLE_ENTITY),
        (Method::POST, "/v1/sessions/unknown/answers", Some("application/json"), br#"{"state": "a", "is_subgoal": "yes"}"#.to_vec(), StatusCode::UNPROCESSABLE_ENTITY),
        (Method::POST, "/v1/sessions/unknown/answers", Some("text/csv"), b"a,1".to_vec(), StatusCode::UNSUPPORTED_MEDIA_TYPE),
    ];
    for (method, path, content_type, body, expected) in cases {
        let response = app.send(method.clone(), path, content_type, body).await;
        assert_eq!(
            response.status, expected,
            "{method} {path}: {}",
            response.text
        );
        assert!(response
            .content_type
            .starts_with("application/problem+json"));
    }
}

async fn configured_request_limits_are_422s_at_the_field(store: Store) {
    let settings = Settings {
        limits: implicit_goals_core::SizeLimits {
            transitions: 2,
            ..Default::default()
        },
        ..Settings::default()
    };
    let app = spawn_app_with(store, settings, false).await;
    let response = app.post("/v1/sessions", &museum()).await;
    assert_eq!(
        response.status,
        StatusCode::UNPROCESSABLE_ENTITY,
        "{}",
        response.text
    );
    assert_eq!(
        response.json()["errors"][0]["pointer"],
        "/robot/transitions"
    );
}

/// A model's name has 1 to 128 characters; otherwise a 422 at its field.
async fn names_out_of_range_point_at_their_field(store: Store) {
    let app = spawn_app(store).await;
    for (name, pointer) in [
        ("", "/humans/1/name"),
        (&"x".repeat(129)[..], "/humans/1/name"),
    ] {
        let mut body = museum();
        body["humans"][1]["name"] = json!(name);
        let response = app.post("/v1/sessions", &body).await;
        assert_eq!(
            response.status,
            StatusCode::UNPROCESSABLE_ENTITY,
            "{}",
            response.text
        );
        let errors = response.json()["errors"].as_array().unwrap().clone();
        assert!(errors.iter().any(|e| e["pointer"] == pointer), "{errors:?}");
    }
    let mut body = museum();
    body["robot"]["name"] = json!("é".repeat(128));
    assert_eq!(
        app.post("/v1/sessions", &body).await.status,
        StatusCode::ACCEPTED
    );
}
