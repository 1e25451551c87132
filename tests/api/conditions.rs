//! A scenario's conditions: joins assigned in permuted blocks (equal
//! counts after every multiple of k), each condition planning as a session
//! of the scenario's models under its options would, a returning
//! participant kept in their condition, an abandoned session's place given
//! to the next join, learning per condition over every condition's
//! sessions, and the figures of each condition recomputed with scipy from
//! the CSV export.

use std::collections::BTreeMap;
use std::time::Duration;

use axum::http::{Method, StatusCode};
use implicit_goals_testkit::fixtures::{grid, museum};
use implicit_goals_testkit::scipy;
use serde_json::{json, Value};

use crate::events::Events;
use crate::harness::{on_both_stores, spawn_app, Store};

use crate::scenario_support::*;

on_both_stores!(
    joins_are_assigned_in_permuted_blocks,
    a_condition_plans_as_its_options_say,
    a_returning_participant_keeps_their_condition,
    an_abandoned_place_goes_to_the_next_join,
    each_learning_condition_fits_on_every_conditions_sessions,
    the_figures_are_recomputed_from_the_export,
    a_condition_is_checked_at_its_pointer,
    the_scenarios_events_carry_each_conditions_figures,
);

/// Museum with three conditions: the declared prior, asking everything,
/// and a prior sure of the bridge.
fn three_conditions() -> Value {
    let mut body = museum();
    body["conditions"] = json!([
        {"name": "declared"},
        {"name": "asks_all", "options": {"strategy": "query_all"}},
        {"name": "sure", "options": {"priors": {"bridge": 0.95}}},
    ]);
    body
}

fn condition_of(body: &Value) -> String {
    body["condition"].as_str().unwrap().to_owned()
}

fn names(scenario: &Value) -> Vec<String> {
    (scenario["conditions"].as_array().unwrap().iter())
        .map(|c| c["name"].as_str().unwrap().to_owned())
        .collect()
}

async fn joins_are_assigned_in_permuted_blocks(store: Store) {
    let app = spawn_app(store).await;
    let (id, read) = computed_scenario(&app, &three_conditions()).await;
    assert_eq!(names(&read), ["declared", "asks_all", "sure"]);
    let k = 3;
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    let mut blocks = Vec::new();
    for block in 0..8 {
        let mut these = Vec::new();
        for _ in 0..k {
            let started = start(&app, &id).await;
            let condition = condition_of(&started);
            assert_eq!(
                session(&app, &id_of(&started)).await["condition"],
                condition.as_str()
            );
            *counts.entry(condition.clone()).or_default() += 1;
            these.push(condition);
        }
        let mut sorted = these.clone();
        sorted.sort();
        assert_eq!(sorted, ["asks_all", "declared", "sure"], "block {block}");
        assert!(
            counts.values().all(|&n| n == block + 1),
            "after {} joins: {counts:?}",
            (block + 1) * k
        );
        blocks.push(these);
    }
    // The order is drawn anew for each block: eight draws of six orders
    // are all the same with probability 6^-7.
    assert!(blocks.iter().any(|b| *b != blocks[0]), "{blocks:?}");
    let stats = &scenario(&app, &id).await["stats"];
    for (i, name) in ["declared", "asks_all", "sure"].iter().enumerate() {
        assert_eq!(stats["conditions"][i]["name"], *name, "{stats}");
        assert_eq!(stats["conditions"][i]["sessions"], 8, "{stats}");
    }
    assert_eq!(stats["sessions"], 24);
    let comparison = stats["comparison"].as_array().unwrap();
    assert_eq!(comparison.len(), 2, "{stats}");
    assert_eq!(comparison[0]["condition"], "asks_all");
    assert_eq!(comparison[0]["against"], "declared");
}

async fn a_condition_plans_as_its_options_say(store: Store) {
    let app = spawn_app(store).await;
    let mut body = grid();
    body["conditions"] = json!([
        {"name": "declared"},
        {"name": "asks_all", "options": {"strategy": "query_all"}},
        {"name": "priced", "options": {"cost": 0.25, "prior": 0.8}},
        {"name": "worth_asking", "options": {"question_price": 0.01}},
    ]);
    let (id, read) = computed_scenario(&app, &body).await;
    let conditions = read["conditions"].as_array().unwrap();
    assert_eq!(conditions[1]["options"]["strategy"], "query_all", "{read}");
    assert_eq!(read["options"]["strategy"], "optimal", "{read}");
    assert_eq!(read["expected_cost"], conditions[0]["expected_cost"]);
    let mut seen = BTreeMap::new();
    for _ in 0..4 {
        let started = start(&app, &id).await;
        seen.insert(condition_of(&started), id_of(&started));
    }
    for (i, condition) in conditions.iter().enumerate() {
        let name = condition["name"].as_str().unwrap();
        let mut alone = grid();
        let options = body["conditions"][i].get("options").cloned();
        alone["options"] = options.unwrap_or_else(|| json!({}));
        let fresh = fresh_session(&app, &alone).await;
        let of_scenario = session(&app, &seen[name]).await;
        assert_eq!(condition["options"], fresh["options"], "{name}");
        assert_eq!(condition["expected_cost"], fresh["expected_cost"], "{name}");
        assert_same_session(&of_scenario, &fresh, &format!("{name}, at the start"));
        let pattern = seeded(i as u64);
        drive(&app, &seen[name], &pattern).await;
        drive(&app, &id_of(&fresh), &pattern).await;
        let (a, b) = (
            session(&app, &seen[name]).await,
            session(&app, &id_of(&fresh)).await,
        );
        assert_same_session(&a, &b, &format!("{name}, finished"));
    }
}

async fn a_returning_participant_keeps_their_condition(store: Store) {
    let app = spawn_app(store).await;
    let (id, _) = computed_scenario(&app, &three_conditions()).await;
    let join = |who: &str| json!({"scenario": id, "participant": who});
    let mut first = BTreeMap::new();
    for who in ["p1", "p2", "p3", "p4"] {
        let response = post(&app, "/v1/sessions", &join(who)).await;
        assert_eq!(response.status, StatusCode::CREATED, "{}", response.text);
        first.insert(who, response.json().clone());
    }
    for (who, before) in &first {
        let again = post(&app, "/v1/sessions", &join(who)).await;
        assert_eq!(again.status, StatusCode::OK, "{}", again.text);
        assert_eq!(again.json()["id"], before["id"]);
        assert_eq!(again.json()["condition"], before["condition"]);
    }
    // Returns take no place: the next two joins complete the second block.
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    for body in first.values() {
        *counts.entry(condition_of(body)).or_default() += 1;
    }
    for _ in 0..2 {
        *counts
            .entry(condition_of(&start(&app, &id).await))
            .or_default() += 1;
    }
    assert_eq!(
        counts.values().collect::<Vec<_>>(),
        [&2, &2, &2],
        "{counts:?}"
    );
}

async fn an_abandoned_place_goes_to_the_next_join(store: Store) {
    let app = spawn_app(store).await;
    let mut body = three_conditions();
    body["replace_abandoned"] = json!(true);
    body["abandon_after"] = json!(1);
    let (id, read) = computed_scenario(&app, &body).await;
    assert_eq!(read["replace_abandoned"], true);
    let mut sessions = Vec::new();
    for _ in 0..3 {
        sessions.push(start(&app, &id).await);
    }
    // The first two finish; the third is left to be abandoned.
    for started in &sessions[..2] {
        drive(&app, &id_of(started), &all_yes).await;
    }
    let left = condition_of(&sessions[2]);
    tokio::time::sleep(Duration::from_millis(1100)).await;
    assert_eq!(
        session(&app, &id_of(&sessions[2])).await["status"],
        "abandoned"
    );
    let replacement = start(&app, &id).await;
    assert_eq!(
        condition_of(&replacement),
        left,
        "the abandoned place first"
    );
    // A place is given once: the next three joins are a block of their own.
    drive(&app, &id_of(&replacement), &all_yes).await;
    let mut next: Vec<String> = Vec::new();
    for _ in 0..3 {
        let started = start(&app, &id).await;
        next.push(condition_of(&started));
        drive(&app, &id_of(&started), &all_yes).await;
    }
    next.sort();
    assert_eq!(next, ["asks_all", "declared", "sure"]);
    let stats = &scenario(&app, &id).await["stats"];
    let abandoned: i64 = (stats["conditions"].as_array().unwrap().iter())
        .map(|c| c["abandoned"].as_i64().unwrap())
        .sum();
    assert_eq!(abandoned, 1, "{stats}");
}

async fn each_learning_condition_fits_on_every_conditions_sessions(store: Store) {
    let app = spawn_app(store).await;
    let mut body = museum();
    body["refit_every"] = json!(4);
    body["conditions"] = json!([
        {"name": "declared", "learn": false},
        {"name": "learned", "learn": true},
        {"name": "learned_sure", "learn": true, "options": {"priors": {"bridge": 0.9}}},
    ]);
    let (id, read) = computed_scenario(&app, &body).await;
    let learns: Vec<&Value> = (read["conditions"].as_array().unwrap().iter())
        .map(|c| &c["learn"])
        .collect();
    assert_eq!(learns, [&json!(false), &json!(true), &json!(true)]);
    // Four finished sessions, of every condition.
    for i in 0..4 {
        let started = start(&app, &id).await;
        drive(&app, &id_of(&started), &seeded(i)).await;
    }
    for condition in ["learned", "learned_sure"] {
        let path = format!("/v1/scenarios/{id}/prior?condition={condition}");
        let mut prior = Value::Null;
        for _ in 0..200 {
            prior = get(&app, &path).await.json().clone();
            if prior["version"] == 1 {
                break;
            }
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        assert_eq!(prior["version"], 1, "{condition}: {prior}");
        assert_eq!(prior["sessions_used"], 4, "{condition}: {prior}");
    }
    let declared = get(
        &app,
        &format!("/v1/scenarios/{id}/prior?condition=declared"),
    )
    .await;
    assert_eq!(declared.json()["version"], 0, "{}", declared.text);
    // The two learned priors start from different declared ones.
    let of = |c: &str| format!("/v1/scenarios/{id}/prior?condition={c}&version=1");
    let (a, b) = (
        get(&app, &of("learned")).await,
        get(&app, &of("learned_sure")).await,
    );
    assert_ne!(a.json()["classes"], b.json()["classes"]);
    let missing = get(&app, &format!("/v1/scenarios/{id}/prior?condition=other")).await;
    assert_eq!(missing.status, StatusCode::NOT_FOUND, "{}", missing.text);
    // New sessions of the learning conditions ask under version 1.
    let read = scenario(&app, &id).await;
    let versions: Vec<&Value> = (read["conditions"].as_array().unwrap().iter())
        .map(|c| &c["prior_version"])
        .collect();
    assert_eq!(versions, [&json!(0), &json!(1), &json!(1)], "{read}");
    for _ in 0..3 {
        let started = start(&app, &id).await;
        let expected = if started["condition"] == "declared" {
            0
        } else {
            1
        };
        assert_eq!(started["prior_version"], expected, "{started}");
    }
}

async fn the_figures_are_recomputed_from_the_export(store: Store) {
    let app = spawn_app(store).await;
    let (id, _) = computed_scenario(&app, &three_conditions()).await;
    // Eighteen people: some finish (with times), one of each block leaves.
    for i in 0..18u64 {
        let started = start(&app, &id).await;
        if i % 6 == 5 {
            continue;
        }
        let session_id = id_of(&started);
        for q in 0..100 {
            let now = session(&app, &session_id).await;
            if now["status"] == "finished" {
                break;
            }
            let state = now["next_query"]["state"].as_str().unwrap().to_owned();
            let yes = seeded(i)(q, &state);
            let timed = json!({"state": state, "is_subgoal": yes, "response_ms": 300 + 97 * i + 13 * q as u64});
            let path = format!("/v1/sessions/{session_id}/answers");
            let answered = post(&app, &path, &timed).await;
            assert_eq!(answered.status, StatusCode::OK, "{}", answered.text);
        }
    }
    let export = call(
        &app,
        Method::GET,
        &format!("/v1/scenarios/{id}/sessions?status=all"),
        &[("accept", "text/csv")],
        None,
    )
    .await;
    assert_eq!(export.status, StatusCode::OK, "{}", export.text);
    let answers = call(
        &app,
        Method::GET,
        &format!("/v1/scenarios/{id}/sessions?shape=answers"),
        &[("accept", "text/csv")],
        None,
    )
    .await;
    assert_eq!(answers.status, StatusCode::OK, "{}", answers.text);
    let read = scenario(&app, &id).await;
    let dir = tempfile::tempdir().unwrap();
    let (sessions, by_answer, body) = (
        dir.path().join("sessions.csv"),
        dir.path().join("answers.csv"),
        dir.path().join("scenario.json"),
    );
    std::fs::write(&sessions, &export.body).unwrap();
    std::fs::write(&by_answer, &answers.body).unwrap();
    std::fs::write(&body, serde_json::to_vec(&read).unwrap()).unwrap();
    scipy::check("check_export.py", &[&sessions, &by_answer, &body]);
}

async fn a_condition_is_checked_at_its_pointer(store: Store) {
    let app = spawn_app(store).await;
    let long = "n".repeat(65);
    let nine: Vec<Value> = (0..9).map(|i| json!({"name": format!("c{i}")})).collect();
    let cases = [
        (json!([{"name": "only"}]), "/conditions"),
        (json!(nine), "/conditions"),
        (json!({"name": "a"}), "/conditions"),
        (json!([{"name": "a"}, {"name": "a"}]), "/conditions/1/name"),
        (json!([{"name": ""}, {"name": "b"}]), "/conditions/0/name"),
        (json!([{"name": long}, {"name": "b"}]), "/conditions/0/name"),
        (json!([{"name": "a"}, 3]), "/conditions/1"),
        (
            json!([{"name": "a", "options": {"discount": 0.5}}, {"name": "b"}]),
            "/conditions/0/options/discount",
        ),
        (
            json!([{"name": "a"}, {"name": "b", "options": {"strategy": "sometimes"}}]),
            "/conditions/1/options/strategy",
        ),
        (
            json!([{"name": "a"}, {"name": "b", "options": {"priors": {"bridge": 1.5}}}]),
            "/conditions/1/options/priors/bridge",
        ),
        (
            json!([{"name": "a", "learn": "yes"}, {"name": "b"}]),
            "/conditions/0/learn",
        ),
        (
            json!([{"name": "a", "colour": 1}, {"name": "b"}]),
            "/conditions/0/colour",
        ),
    ];
    for (conditions, pointer) in cases {
        let mut body = museum();
        body["conditions"] = conditions.clone();
        let response = post(&app, "/v1/scenarios", &body).await;
        assert_eq!(
            response.status,
            StatusCode::UNPROCESSABLE_ENTITY,
            "{conditions}: {}",
            response.text
        );
        assert!(response
            .content_type
            .starts_with("application/problem+json"));
        let pointers: Vec<&str> = (response.json()["errors"].as_array().unwrap().iter())
            .map(|e| e["pointer"].as_str().unwrap())
            .collect();
        assert_eq!(pointers, [pointer], "{conditions}: {}", response.text);
    }
    let mut body = museum();
    body["replace_abandoned"] = json!(1);
    let response = post(&app, "/v1/scenarios", &body).await;
    assert_eq!(response.status, StatusCode::UNPROCESSABLE_ENTITY);
    assert_eq!(
        response.json()["errors"][0]["pointer"],
        "/replace_abandoned"
    );
    // Conditions that would be asked alike are taken, with a warning.
    let mut body = museum();
    body["conditions"] = json!([{"name": "a"}, {"name": "b", "options": {}}]);
    let id = create_scenario(&app, &body).await;
    let warnings = scenario(&app, &id).await["warnings"].clone();
    assert!(
        (warnings.as_array().unwrap().iter()).any(|w| w
            .as_str()
            .unwrap()
            .starts_with("/conditions/1: conditions \"a\" and \"b\"")),
        "{warnings}"
    );
    // A session of its own models is in no condition.
    let fresh = fresh_session(&app, &museum()).await;
    assert_eq!(fresh["condition"], Value::Null);
}

async fn the_scenarios_events_carry_each_conditions_figures(store: Store) {
    let app = spawn_app(store).await;
    let (id, _) = computed_scenario(&app, &three_conditions()).await;
    let mut events = Events::at(&app, &format!("/v1/scenarios/{id}/events"), None).await;
    let (name, _, first) = events.next().await.expect("an event");
    assert_eq!(name, "scenario");
    let sessions = |body: &Value| -> Vec<i64> {
        (body["stats"]["conditions"].as_array().unwrap().iter())
            .map(|c| c["sessions"].as_i64().unwrap())
            .collect()
    };
    assert_eq!(sessions(&first), [0, 0, 0]);
    let joined = start(&app, &id).await;
    let position = names(&first)
        .iter()
        .position(|n| *n == condition_of(&joined));
    let (name, _, next) = events.next().await.expect("an event after a join");
    assert_eq!(name, "scenario");
    let mut expected = vec![0, 0, 0];
    expected[position.unwrap()] = 1;
    assert_eq!(sessions(&next), expected, "{next}");
}
