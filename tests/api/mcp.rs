//! `/mcp` through the real router: the tools' schemas are the API's (a
//! request the API takes is one `create_session` takes, a body the API
//! gives is one the tools' output schemas accept), and openapi.yaml says
//! where the route is described. Whole sessions over both transports run
//! against the Python SDK in `tests/mcp/`.

use axum::body::Body;
use axum::http::{Request, StatusCode};
use http_body_util::BodyExt;
use implicit_goals::api::OUTSIDE_OPENAPI;
use serde_json::{json, Value};
use tower::ServiceExt;

use implicit_goals_testkit::fixtures::{grid, museum};

use crate::conformance::spec;
use crate::harness::{on_both_stores, spawn_app, Store, TestApp};

on_both_stores!(
    the_tools_take_and_give_what_the_api_does,
    openapi_yaml_names_the_routes_it_leaves_to_other_specifications,
);

/// One JSON-RPC call to `/mcp`: the `result` object.
async fn rpc(app: &TestApp, method: &str, params: Value) -> Value {
    let body = json!({"jsonrpc": "2.0", "id": 1, "method": method, "params": params});
    let request = Request::post("/mcp")
        .header("content-type", "application/json")
        .header("accept", "application/json, text/event-stream")
        .header("mcp-protocol-version", "2025-06-18")
        .header("host", "localhost")
        .body(Body::from(body.to_string()))
        .unwrap();
    let response = app.router.clone().oneshot(request).await.unwrap();
    assert_eq!(response.status(), StatusCode::OK);
    let bytes = response.into_body().collect().await.unwrap().to_bytes();
    let answer: Value = serde_json::from_slice(&bytes).unwrap();
    answer["result"].clone()
}

fn compile(schema: &Value) -> jsonschema::Validator {
    jsonschema::validator_for(schema).unwrap_or_else(|e| panic!("not a JSON Schema: {e}"))
}

async fn the_tools_take_and_give_what_the_api_does(store: Store) {
    let app = spawn_app(store).await;
    let info = rpc(
        &app,
        "initialize",
        json!({"protocolVersion": "2025-06-18", "capabilities": {},
               "clientInfo": {"name": "test", "version": "0"}}),
    )
    .await;
    assert_eq!(info["serverInfo"]["name"], "implicit-goals");
    assert!(info["capabilities"]["tools"].is_object());

    let tools = rpc(&app, "tools/list", json!({})).await["tools"].clone();
    let tool = |name: &str| {
        tools
            .as_array()
            .unwrap()
            .iter()
            .find(|t| t["name"] == name)
            .unwrap_or_else(|| panic!("no tool {name}"))
            .clone()
    };
    let create = compile(&tool("create_session")["inputSchema"]);
    for request in [museum(), grid(), json!({"example": "museum"})] {
        assert!(create.is_valid(&request), "{request}");
    }
    let mut unknown = museum();
    unknown["colour"] = json!("blue");
    assert!(!create.is_valid(&unknown));
    let mut bad_model = museum();
    bad_model["robot"]["transitions"] = json!("none");
    assert!(!create.is_valid(&bad_model));

    // A session made over MCP, computed, then read back through each tool:
    // every result fits its tool's output schema.
    let created = rpc(
        &app,
        "tools/call",
        json!({"name": "create_session", "arguments": {"example": "grid"}}),
    )
    .await;
    assert_eq!(created["isError"], false);
    let id = created["structuredContent"]["id"]
        .as_str()
        .unwrap()
        .to_owned();
    assert!(
        compile(&tool("create_session")["outputSchema"]).is_valid(&created["structuredContent"])
    );
    // Still queued (the test app has no worker): the query tool gives the
    // session, and the tools that need results are tool errors in words.
    let queued = rpc(
        &app,
        "tools/call",
        json!({"name": "next_question", "arguments": {"session_id": id}}),
    )
    .await;
    assert_eq!(queued["isError"], false);
    assert_eq!(queued["structuredContent"]["status"], "queued");
    for (name, arguments, text) in [
        (
            "answer",
            json!({"session_id": id, "state": "r0c1", "is_subgoal": true}),
            "the session is still computing; retry when it awaits an answer",
        ),
        (
            "get_policy",
            json!({"session_id": id}),
            "the session is still computing",
        ),
    ] {
        let result = rpc(
            &app,
            "tools/call",
            json!({"name": name, "arguments": arguments}),
        )
        .await;
        assert_eq!(result["isError"], true, "{name}");
        assert_eq!(result["content"][0]["text"], text, "{name}");
    }
    app.wait_computed(&id).await;
    for (name, arguments) in [
        ("next_question", json!({"session_id": id, "wait": 0})),
        ("get_session", json!({"session_id": id})),
    ] {
        let result = rpc(
            &app,
            "tools/call",
            json!({"name": name, "arguments": arguments}),
        )
        .await;
        assert_eq!(result["isError"], false, "{name}: {result}");
        let output = compile(&tool(name)["outputSchema"]);
        assert!(output.is_valid(&result["structuredContent"]), "{name}");
        // The same body the HTTP route gives.
        let http = if name == "next_question" {
            app.get(&format!("/v1/sessions/{id}/query")).await
        } else {
            app.get(&format!("/v1/sessions/{id}")).await
        };
        assert_eq!(http.json(), &result["structuredContent"], "{name}");
    }
    let answer = compile(&tool("answer")["inputSchema"]);
    assert!(answer.is_valid(&json!({"session_id": id, "state": "r0c1", "is_subgoal": true})));
    assert!(!answer.is_valid(&json!({"session_id": id, "state": "r0c1"})));
    assert!(answer.is_valid(&json!({"session_id": id, "state": "r0c1", "not_sure": true})));
    let change = compile(&tool("change_answer")["inputSchema"]);
    assert!(change.is_valid(&json!({"session_id": id, "state": "r0c1", "withdraw": true})));
    let both = json!({"session_id": id, "state": "r0c1", "withdraw": true, "is_subgoal": true});
    assert!(!change.is_valid(&both));

    // An unknown tool is a tool error too, in words.
    let unknown = rpc(&app, "tools/call", json!({"name": "fly", "arguments": {}})).await;
    assert_eq!(unknown["isError"], true);
    assert!(unknown["content"][0]["text"]
        .as_str()
        .unwrap()
        .starts_with("no tool \"fly\""));
}

async fn openapi_yaml_names_the_routes_it_leaves_to_other_specifications(store: Store) {
    let description = spec()["info"]["description"].as_str().unwrap();
    for (method, path, why) in OUTSIDE_OPENAPI {
        assert!(
            spec()["paths"].get(*path).is_none(),
            "{path} is described elsewhere"
        );
        assert!(
            description.contains(&format!("`{path}`")),
            "openapi.yaml names {path}"
        );
        assert!(!why.is_empty());
        // And the router serves it.
        let app = spawn_app(store).await;
        let request = Request::builder()
            .method(method.to_uppercase().as_str())
            .uri(*path)
            .header("content-type", "application/json")
            .body(Body::from("{}"))
            .unwrap();
        let response = app.router.clone().oneshot(request).await.unwrap();
        assert_ne!(response.status(), StatusCode::NOT_FOUND, "{method} {path}");
        assert_ne!(
            response.status(),
            StatusCode::METHOD_NOT_ALLOWED,
            "{method} {path}"
        );
    }
}
