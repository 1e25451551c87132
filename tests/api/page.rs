//! The web page and its assets: served with their content security policy
//! and entity tags, without the API token.

use axum::http::{Method, StatusCode};
use implicit_goals::settings::Settings;
use implicit_goals_testkit::fixtures::{grid, museum};

use crate::harness::{on_both_stores, spawn_app_with, Store};

on_both_stores!(the_page_is_served_with_its_policy_and_tags,);

/// The page and its assets: cacheable, with a policy that allows nothing
/// from elsewhere, reachable without the API token.
async fn the_page_is_served_with_its_policy_and_tags(store: Store) {
    let settings = Settings {
        api_token: Some("s3cret".into()),
        ..Settings::default()
    };
    let app = spawn_app_with(store, settings, false).await;
    // Every script and style sheet of the page, and each named where
    // openapi.yaml describes `/assets/{name}`.
    let openapi =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/openapi.yaml")).unwrap();
    let described = openapi
        .lines()
        .find(|line| line.contains("`examples.json`"))
        .expect("the description of /assets/{name}");
    let mut paths = vec!["/".to_owned(), "/assets/examples.json".to_owned()];
    for entry in std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/src/web/assets")).unwrap()
    {
        let name = entry.unwrap().file_name().into_string().unwrap();
        if name.ends_with(".js") || name.ends_with(".css") {
            assert!(
                described.contains(&format!("`{name}`")),
                "openapi.yaml leaves out {name}"
            );
            paths.push(format!("/assets/{name}"));
        }
    }
    assert!(paths.len() > 8, "{paths:?}");
    for path in &paths {
        let path = path.as_str();
        let response = app.get(path).await;
        assert_eq!(response.status, StatusCode::OK, "{path}");
        let policy = response.headers["content-security-policy"]
            .to_str()
            .unwrap();
        assert!(policy.contains("default-src 'none'") && policy.contains("script-src 'self'"));
        let tag = response.headers["etag"].to_str().unwrap().to_owned();
        let again = app
            .send_with(Method::GET, path, &[("if-none-match", &tag)], Vec::new())
            .await;
        assert_eq!(again.status, StatusCode::NOT_MODIFIED, "{path}");
    }
    let examples = app.get("/assets/examples.json").await;
    assert_eq!(examples.json()["museum"], museum());
    assert_eq!(examples.json()["grid"], grid());
    assert_eq!(
        app.get("/assets/index.html").await.status,
        StatusCode::NOT_FOUND
    );
    assert_eq!(
        app.get("/assets/nothing.js").await.status,
        StatusCode::NOT_FOUND
    );
}
