//! The router and `openapi.yaml` have the same routes, and the router
//! serves each of them.

use axum::http::{Method, StatusCode};
use implicit_goals::api::ROUTES;

use crate::conformance::{spec, template_of};
use crate::harness::{on_both_stores, spawn_app, Store};

on_both_stores!(the_router_and_openapi_yaml_have_the_same_routes,);

async fn the_router_and_openapi_yaml_have_the_same_routes(store: Store) {
    let mut documented: Vec<(String, String)> = Vec::new();
    for (path, item) in spec()["paths"].as_object().unwrap() {
        for method in ["get", "post", "put", "patch", "delete"] {
            if item.get(method).is_some() {
                documented.push((method.to_owned(), path.clone()));
            }
        }
    }
    let mut routed: Vec<(String, String)> = ROUTES
        .iter()
        .map(|(m, p)| (m.to_string(), p.to_string()))
        .collect();
    documented.sort();
    routed.sort();
    assert_eq!(documented, routed);
    // And the router really serves each of them (no fallback 404 or 405).
    let app = spawn_app(store).await;
    for (method, path) in ROUTES {
        let concrete = path
            .replace("{id}", "00000000-0000-0000-0000-000000000000")
            .replace("{name}", "app.js");
        assert_eq!(template_of(&concrete), Some(*path));
        let method: Method = method.to_uppercase().parse().unwrap();
        let body = if method == Method::POST {
            b"{}".to_vec()
        } else {
            Vec::new()
        };
        let response = app
            .send(method.clone(), &concrete, Some("application/json"), body)
            .await;
        assert_ne!(
            response.status,
            StatusCode::METHOD_NOT_ALLOWED,
            "{method} {path}"
        );
        if response.status == StatusCode::NOT_FOUND {
            let detail = response.json()["detail"].as_str().unwrap().to_owned();
            assert!(
                detail.starts_with("no session") || detail.starts_with("no scenario"),
                "{method} {path} is not routed: {detail}"
            );
        }
    }
}

/// A model has one form in `openapi.yaml` as in the service: a robot in
/// one form is valid to both, and one that mixes two is invalid to both
/// (the service's `422` points at the field of the second form).
#[tokio::test]
async fn a_model_has_one_form_in_the_description_as_in_the_service() {
    use implicit_goals_testkit::fixtures::{grid, museum};
    use serde_json::json;

    let app = spawn_app(Store::Sqlite).await;
    let tabular = museum();
    let gridded = grid();
    let drn = json!("@type: MDP\n");
    let mixed = [
        (
            "grid",
            json!({"grid": gridded["robot"]["grid"], "states": tabular["robot"]["states"]}),
        ),
        (
            "transitions",
            json!({"transitions": tabular["robot"]["transitions"], "grid": gridded["robot"]["grid"]}),
        ),
        (
            "drn",
            json!({"drn": drn, "transitions": tabular["robot"]["transitions"]}),
        ),
        (
            "goal_label",
            json!({"grid": gridded["robot"]["grid"], "goal_label": "goal"}),
        ),
    ];
    for (body, valid) in [(&tabular, true), (&gridded, true)] {
        assert_eq!(
            crate::conformance::validate("#/components/schemas/Model", &body["robot"]).is_ok(),
            valid
        );
    }
    for (what, robot) in mixed {
        assert!(
            crate::conformance::validate("#/components/schemas/Model", &robot).is_err(),
            "the description lets a model with {what} have two forms: {robot}"
        );
        let body = json!({"robot": robot, "humans": tabular["humans"]});
        let refused = app.post("/v1/sessions", &body).await;
        assert_eq!(
            refused.status,
            StatusCode::UNPROCESSABLE_ENTITY,
            "{what}: {}",
            refused.text
        );
    }
}

/// Every operation says what it is for, at a glance and in full, and under
/// which tag (what generated clients and rendered documents group by).
#[test]
fn every_operation_has_a_summary_a_description_and_a_tag() {
    let tags: Vec<&str> = (spec()["tags"].as_array().unwrap().iter())
        .map(|t| t["name"].as_str().unwrap())
        .collect();
    for (path, item) in spec()["paths"].as_object().unwrap() {
        let operations = (item.as_object().unwrap().iter())
            .filter(|(key, _)| ["get", "post", "put", "patch", "delete"].contains(&key.as_str()));
        for (method, operation) in operations {
            let what = format!("{method} {path}");
            for field in ["summary", "description"] {
                let text = operation[field].as_str().unwrap_or_default();
                assert!(!text.trim().is_empty(), "{what} has no {field}");
            }
            let tagged = operation["tags"].as_array().map_or(0, Vec::len);
            assert_eq!(tagged, 1, "{what} has {tagged} tags");
            let tag = operation["tags"][0].as_str().unwrap();
            assert!(tags.contains(&tag), "{what}: tag {tag} is not declared");
        }
    }
}
