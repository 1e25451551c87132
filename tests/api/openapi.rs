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
