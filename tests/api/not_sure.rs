//! "Not sure": the answer's two forms, a candidate never asked again, and
//! the outcome that leaves out the "not sure" candidates least likely to be
//! wanted.

use axum::http::StatusCode;
use implicit_goals_testkit::fixtures::museum;
use serde_json::{json, Value};

use crate::harness::{on_both_stores, spawn_app, Store, TestApp};

on_both_stores!(
    not_sure_candidates_are_left_out_by_their_chance,
    an_answer_is_yes_no_or_not_sure,
);

fn not_sure(state: &str) -> Value {
    json!({"state": state, "not_sure": true})
}

/// The museum with `options`, computed.
async fn museum_session(app: &TestApp, options: Value) -> String {
    let mut request = museum();
    request["options"] = options;
    let id = app.create(&request).await;
    app.wait_computed(&id).await;
    id
}

/// Answers "not sure" about the museum's two exclusive candidates, then yes
/// to whatever else is asked; the finished session.
async fn unsure_of_both_routes(app: &TestApp, id: &str) -> Value {
    let path = format!("/v1/sessions/{id}/answers");
    for (i, state) in ["bridge", "centre"].into_iter().enumerate() {
        let body = app.post(&path, &not_sure(state)).await;
        assert_eq!(body.status, StatusCode::OK, "{}", body.text);
        // Never asked again.
        let asked = &body.json()["next_query"]["state"];
        assert!(
            !["bridge", "centre"][..=i].contains(&asked.as_str().unwrap()),
            "asked {asked}"
        );
    }
    let mut body = app.get(&format!("/v1/sessions/{id}")).await.json().clone();
    while body["status"] == "awaiting_answer" {
        let asked = body["next_query"]["state"].as_str().unwrap().to_owned();
        body = app.answer(id, &asked, true).await.json().clone();
    }
    body
}

async fn not_sure_candidates_are_left_out_by_their_chance(store: Store) {
    let app = spawn_app(store).await;
    // Leaving out the bridge keeps 1 − 0.3 of the chance that nothing left
    // out is wanted; leaving out the centre, 1 − 0.6.
    let id = museum_session(&app, json!({"priors": {"bridge": 0.3, "centre": 0.6}})).await;
    let body = unsure_of_both_routes(&app, &id).await;
    let outcome = &body["outcome"];
    assert_eq!(outcome["kind"], "achievable", "{body}");
    assert_eq!(outcome["subgoals"], json!(["street", "centre", "square"]));
    assert_eq!(outcome["left_out"], json!(["bridge"]));
    assert!((outcome["honour_probability"].as_f64().unwrap() - 0.7).abs() < 1e-12);
    let answers = body["answers"].as_array().unwrap();
    assert_eq!(answers[0], not_sure("bridge"));
    assert_eq!(answers[1], not_sure("centre"));
    assert_eq!(answers.len(), 4);
    assert_eq!(
        app.get(&format!("/v1/sessions/{id}/policy")).await.json(),
        outcome
    );

    // With equal chances the set with the higher value is kept: the
    // bridge's route (0.81 against the centre's 0.80).
    let id = museum_session(&app, json!({})).await;
    let body = unsure_of_both_routes(&app, &id).await;
    let outcome = &body["outcome"];
    let maximal = &body["maximal_sets"];
    assert_eq!(maximal[0]["states"], json!(["street", "bridge", "square"]));
    assert!(maximal[0]["value"].as_f64() > maximal[1]["value"].as_f64());
    assert_eq!(outcome["subgoals"], maximal[0]["states"]);
    assert_eq!(outcome["left_out"], json!(["centre"]));
    assert_eq!(outcome["honour_probability"], 0.5);
    assert_eq!(outcome["value"], maximal[0]["value"]);

    // Every other outcome leaves nothing out.
    let id = museum_session(&app, json!({})).await;
    let mut body = app.answer(&id, "bridge", true).await.json().clone();
    while body["status"] == "awaiting_answer" {
        let asked = body["next_query"]["state"].as_str().unwrap().to_owned();
        body = app.answer(&id, &asked, true).await.json().clone();
    }
    assert_eq!(body["outcome"]["left_out"], json!([]));
    let certain = if body["outcome"]["kind"] == "achievable" {
        1.0
    } else {
        0.0
    };
    assert_eq!(body["outcome"]["honour_probability"], certain);
    let id = museum_session(&app, json!({})).await;
    app.answer(&id, "bridge", true).await;
    let infeasible = app.answer(&id, "centre", true).await.json().clone();
    assert_eq!(infeasible["outcome"]["kind"], "infeasible");
    assert_eq!(infeasible["outcome"]["left_out"], json!([]));
    assert_eq!(infeasible["outcome"]["honour_probability"], 0.0);
}

async fn an_answer_is_yes_no_or_not_sure(store: Store) {
    let app = spawn_app(store).await;
    let id = museum_session(&app, json!({"not_sure_rate": 0.25})).await;
    let session = app.get(&format!("/v1/sessions/{id}")).await.json().clone();
    assert_eq!(session["options"]["not_sure_rate"], 0.25);
    let path = format!("/v1/sessions/{id}/answers");
    let refused = [
        (json!({"state": "bridge"}), "/is_subgoal"),
        (
            json!({"state": "bridge", "is_subgoal": null}),
            "/is_subgoal",
        ),
        (json!({"state": "bridge", "not_sure": false}), "/not_sure"),
        (json!({"state": "bridge", "not_sure": null}), "/not_sure"),
        (
            json!({"state": "bridge", "is_subgoal": true, "not_sure": true}),
            "/not_sure",
        ),
        (json!({"state": "bridge", "not_sure": "yes"}), "/not_sure"),
    ];
    for (body, pointer) in refused {
        let response = app.post(&path, &body).await;
        assert_eq!(
            response.status,
            StatusCode::UNPROCESSABLE_ENTITY,
            "{body}: {}",
            response.text
        );
        assert_eq!(response.json()["errors"][0]["pointer"], pointer, "{body}");
    }
    assert_eq!(
        app.post(&path, &not_sure("bridge")).await.status,
        StatusCode::OK
    );
    // The same answer again changes nothing; another one is a conflict.
    let again = app.post(&path, &not_sure("bridge")).await;
    assert_eq!(again.status, StatusCode::OK);
    assert_eq!(again.json()["answers"], json!([not_sure("bridge")]));
    let other = app.answer(&id, "bridge", true).await;
    assert_eq!(other.status, StatusCode::CONFLICT);
    assert!(
        other.json()["detail"]
            .as_str()
            .unwrap()
            .contains("not sure"),
        "{}",
        other.text
    );

    for rate in [json!(1.0), json!(-0.1), json!(null), json!("often")] {
        let mut request = museum();
        request["options"] = json!({"not_sure_rate": rate});
        let response = app.post("/v1/sessions", &request).await;
        assert_eq!(response.status, StatusCode::UNPROCESSABLE_ENTITY, "{rate}");
        assert_eq!(
            response.json()["errors"][0]["pointer"],
            "/options/not_sure_rate"
        );
    }
}
