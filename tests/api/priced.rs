//! The price of a question: one more question where a "no" buys a shorter
//! route, the explanation that says so, the expected value beside the
//! expected cost, and the option's bounds.

use axum::http::StatusCode;
use implicit_goals_testkit::fixtures::{grid, museum};
use serde_json::{json, Value};

use crate::harness::{on_both_stores, spawn_app, Store, TestApp};

on_both_stores!(
    a_price_asks_about_the_detour_on_the_grid,
    the_price_is_a_number_from_0_or_null,
);

/// The grid with `options`, answered as a person who wants only the top
/// route's middle cell: the finished session and the queries asked, each
/// with its explanation.
async fn top_route(app: &TestApp, options: Value) -> (Value, Vec<(String, String)>) {
    let mut request = grid();
    request["options"] = options;
    let id = app.create(&request).await;
    app.wait_computed(&id).await;
    let mut body = app.get(&format!("/v1/sessions/{id}")).await.json().clone();
    let mut asked = Vec::new();
    while body["status"] == "awaiting_answer" {
        let query = &body["next_query"];
        let state = query["state"].as_str().unwrap().to_owned();
        asked.push((
            state.clone(),
            query["explanation"].as_str().unwrap().to_owned(),
        ));
        // `/questions` words the asked one as `next_query` does.
        let listed = app.get(&format!("/v1/sessions/{id}/questions")).await;
        let listed = listed.json().as_array().unwrap().clone();
        let entry = listed.iter().find(|q| q["state"] == state.as_str());
        assert_eq!(
            entry.unwrap()["explanation"],
            query["explanation"],
            "{state}"
        );
        body = app
            .answer(&id, &state, state == "r0c2")
            .await
            .json()
            .clone();
    }
    (body, asked)
}

async fn a_price_asks_about_the_detour_on_the_grid(store: Store) {
    let app = spawn_app(store).await;
    let (by_rule, rule_asked) = top_route(&app, json!({})).await;
    let (priced, priced_asked) = top_route(&app, json!({"question_price": 0.01})).await;
    assert_eq!(priced["options"]["question_price"], 0.01);
    assert!(by_rule["options"].get("question_price").is_none());

    // The rule keeps row 1, column 0, never asked; the price asks about it
    // last, and the "no" drops the detour.
    let rule_route = &by_rule["outcome"]["subgoals"];
    assert!(rule_route.as_array().unwrap().contains(&json!("r1c0")));
    assert!(!rule_asked.iter().any(|(state, _)| state == "r1c0"));
    assert_eq!(priced_asked[..rule_asked.len()], rule_asked[..]);
    let (last, explanation) = priced_asked.last().unwrap();
    assert_eq!(last, "r1c0");
    assert_eq!(priced_asked.len(), rule_asked.len() + 1);
    let outcome = &priced["outcome"];
    assert!(!outcome["subgoals"]
        .as_array()
        .unwrap()
        .contains(&json!("r1c0")));

    // What a "no" saves, in the outcomes' own expected steps.
    let steps = |body: &Value| body["outcome"]["expected_steps"].as_f64().unwrap();
    let saved = steps(&by_rule) - steps(&priced);
    assert!(saved > 1.0, "{saved}");
    let plain =
        "In 1 of the 2 ways you might see the task, every route to the goal passes row 1, column 0.";
    assert!(explanation.starts_with(plain), "{explanation}");
    assert!(
        explanation.ends_with(&format!(
            " If you say no, the route can be about {saved:.1} steps shorter on average."
        )),
        "{explanation}"
    );
    // Questions the rule asks too are explained as the rule explains them.
    for (state, explanation) in &priced_asked[..rule_asked.len()] {
        assert!(
            !explanation.contains("If you say no"),
            "{state}: {explanation}"
        );
    }

    // Both rules report their expected value: the price pays for more
    // questions with a better one.
    let (rule_cost, priced_cost) = (&by_rule["expected_cost"], &priced["expected_cost"]);
    let value = |cost: &Value| cost["value"].as_f64().unwrap();
    assert!(value(priced_cost) > value(rule_cost));
    assert!(priced_cost["strategy"].as_f64() > rule_cost["strategy"].as_f64());
    assert_eq!(priced_cost["query_all"], rule_cost["query_all"]);
}

async fn the_price_is_a_number_from_0_or_null(store: Store) {
    let app = spawn_app(store).await;
    for price in [json!(-0.5), json!(-1e-300), json!("cheap"), json!(true)] {
        let mut request = museum();
        request["options"] = json!({"question_price": price});
        let response = app.post("/v1/sessions", &request).await;
        assert_eq!(response.status, StatusCode::UNPROCESSABLE_ENTITY, "{price}");
        let problem = response.json();
        let pointer = problem["errors"][0]["pointer"].as_str().unwrap();
        assert_eq!(pointer, "/options/question_price", "{price}: {problem}");
    }
    for (price, echo) in [
        (json!(null), None),
        (json!(0), Some(0.0)),
        (json!(1e6), Some(1e6)),
    ] {
        let mut request = museum();
        request["options"] = json!({"question_price": price});
        let id = app.create(&request).await;
        let body = app.wait_computed(&id).await;
        assert_eq!(body["options"]["question_price"].as_f64(), echo, "{price}");
        assert!(body["expected_cost"]["value"].as_f64().unwrap() > 0.0);
    }
}
