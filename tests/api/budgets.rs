//! The computation budgets: past them a session fails with its reason, or
//! a reduced or approximate strategy or an ordered policy answers, declared
//! as such and the same after a restart; exact policies have no order.

use std::time::Duration;

use axum::http::StatusCode;
use implicit_goals::settings::Settings;
use implicit_goals_core::Budget;
use implicit_goals_testkit::fixtures::{grid, museum};
use serde_json::Value;

use crate::harness::{on_both_stores, reopen_app, spawn_app, spawn_app_with, Store};

on_both_stores!(
    budgets_fail_sessions_with_a_reason,
    the_reduced_strategy_is_declared_and_survives_a_restart,
    the_approximate_strategy_is_declared_and_survives_a_restart,
    past_the_product_budget_an_ordered_policy_answers,
    exact_policies_say_they_have_no_order,
);

/// Default settings but for the computation budget.
fn with_budget(budget: Budget) -> Settings {
    Settings {
        budget,
        ..Settings::default()
    }
}

async fn budgets_fail_sessions_with_a_reason(store: Store) {
    // Past the product budget an ordered policy answers; past the memory
    // bound on its chain too, the session fails and says why.
    let mut settings = Settings::default();
    settings.budget.product_states = 2;
    settings.budget.chain_states = 2;
    let app = spawn_app_with(store, settings, true).await;
    let id = app.create(&museum()).await;
    let session = app.wait_computed(&id).await;
    assert_eq!(session["status"], "failed");
    assert!(
        session["failure"]
            .as_str()
            .unwrap()
            .contains("product model exceeds"),
        "{session}"
    );
    assert_eq!(
        app.get(&format!("/v1/sessions/{id}/query")).await.status,
        StatusCode::CONFLICT
    );
    assert_eq!(
        app.answer(&id, "bridge", true).await.status,
        StatusCode::CONFLICT
    );

    let settings = Settings {
        computation_timeout: Duration::ZERO,
        ..Settings::default()
    };
    let app = spawn_app_with(store, settings, true).await;
    let id = app.create(&grid()).await;
    let session = app.wait_computed(&id).await;
    assert_eq!(session["status"], "failed");
    assert!(
        session["failure"].as_str().unwrap().contains("time budget"),
        "{session}"
    );
}

/// Runs the grid example with a knowledge-state budget that forces a
/// strategy tier, checks the declaration, and resumes it across a restart.
/// Returns the session and the same session under the default budget.
async fn strategy_tier_survives_a_restart(
    store: Store,
    knowledge_states: usize,
    declared: &str,
) -> (Value, Value) {
    let tight = || {
        with_budget(Budget {
            knowledge_states,
            ..Budget::default()
        })
    };
    let mut app = spawn_app_with(store, tight(), true).await;
    let database = app.database.clone();
    let id = app.create(&grid()).await;
    let session = app.wait_computed(&id).await;
    assert_eq!(session["status"], "awaiting_answer", "{session}");
    let warnings = session["warnings"].as_array().unwrap();
    assert!(
        warnings
            .iter()
            .any(|w| w.as_str().unwrap().contains(declared)),
        "{warnings:?}"
    );
    let full = spawn_app(store).await;
    let full_id = full.create(&grid()).await;
    let full_session = full.wait_computed(&full_id).await;
    // One answer, a restart, and the planner resumes in the same tier.
    let first = session["next_query"]["state"].as_str().unwrap().to_owned();
    let after = app.answer(&id, &first, false).await.json().clone();
    let _dir = app.take_dir();
    drop(app);
    let restarted = reopen_app(tight(), &database).await;
    let resumed = restarted
        .get(&format!("/v1/sessions/{id}"))
        .await
        .json()
        .clone();
    assert_eq!(resumed["next_query"], after["next_query"]);
    assert_eq!(resumed["warnings"], after["warnings"]);
    // Answer "no" to everything: the session finishes.
    let mut current = resumed;
    while current["status"] == "awaiting_answer" {
        let state = current["next_query"]["state"].as_str().unwrap().to_owned();
        let next = restarted.answer(&id, &state, false).await;
        assert_eq!(next.status, StatusCode::OK, "{}", next.text);
        current = next.json().clone();
    }
    assert_eq!(current["status"], "finished", "{current}");
    (session, full_session)
}

async fn the_reduced_strategy_is_declared_and_survives_a_restart(store: Store) {
    // A tenth of this (the full search's share) is too little for the grid
    // example; the reduced search fits and keeps expected costs exact.
    let (session, full) =
        strategy_tier_survives_a_restart(store, 200, "exceeded 20 knowledge states").await;
    let (cost, full_cost) = (&session["expected_cost"], &full["expected_cost"]);
    assert_eq!(cost["strategy"], full_cost["strategy"]);
    assert_eq!(cost["query_all"], full_cost["query_all"]);
    // The walk for the expected value has the same budget: within it the
    // value is the full search's; past it, unknown.
    assert!(cost["value"].is_null() || cost["value"] == full_cost["value"]);
}

async fn the_approximate_strategy_is_declared_and_survives_a_restart(store: Store) {
    let (session, full) = strategy_tier_survives_a_restart(store, 10, "approximate strategy").await;
    let cost = |s: &Value, k: &str| s["expected_cost"][k].as_f64().unwrap();
    assert_eq!(cost(&session, "query_all"), cost(&full, "query_all"));
    assert!(cost(&session, "strategy") >= cost(&full, "strategy"));
    assert!(cost(&session, "strategy") <= cost(&session, "query_all"));
}

/// Past the product budget (docs/method.md), an ordered policy answers: declared in
/// `maximal_sets` and the outcome, never worth more than the exact value,
/// its rules by progress along its order, and the same after a restart.
async fn past_the_product_budget_an_ordered_policy_answers(store: Store) {
    let tight = || {
        with_budget(Budget {
            product_states: 30,
            ..Budget::default()
        })
    };
    let mut app = spawn_app_with(store, tight(), true).await;
    let database = app.database.clone();
    let id = app.create(&grid()).await;
    let session = app.wait_computed(&id).await;
    assert_eq!(session["status"], "awaiting_answer", "{session}");
    let exact_app = spawn_app(store).await;
    let exact_id = exact_app.create(&grid()).await;
    let exact = exact_app.wait_computed(&exact_id).await;
    let sets = session["maximal_sets"].as_array().unwrap();
    let exact_sets = exact["maximal_sets"].as_array().unwrap();
    assert_eq!(sets.len(), exact_sets.len());
    let mut ordered = None;
    for (set, best) in sets.iter().zip(exact_sets) {
        assert_eq!(set["states"], best["states"]);
        assert_eq!(best["value_exact"], true, "{best}");
        let (value, optimum) = (
            set["value"].as_f64().unwrap(),
            best["value"].as_f64().unwrap(),
        );
        assert!(value > 0.0 && value <= optimum + 1e-12, "{set} vs {best}");
        if set["value_exact"] == false {
            ordered = Some(set.clone());
        } else {
            assert_eq!(value, optimum);
        }
    }
    let ordered = ordered.expect("a set past a budget of 30 product states");
    // The user wants exactly that set: answer every question accordingly.
    let wanted: Vec<&str> = ordered["states"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap())
        .collect();
    let mut current = session.clone();
    while current["status"] == "awaiting_answer" {
        let state = current["next_query"]["state"].as_str().unwrap().to_owned();
        let yes = wanted.contains(&state.as_str());
        current = app.answer(&id, &state, yes).await.json().clone();
    }
    let outcome = &current["outcome"];
    assert_eq!(outcome["kind"], "achievable", "{current}");
    assert_eq!(outcome["subgoals"], ordered["states"]);
    assert_eq!(outcome["value_exact"], false);
    assert_eq!(outcome["value"], ordered["value"]);
    let mut order: Vec<&str> = outcome["policy"]["order"]
        .as_array()
        .expect("an ordered policy names its order")
        .iter()
        .map(|s| s.as_str().unwrap())
        .collect();
    order.sort_unstable();
    let mut members = wanted.clone();
    members.sort_unstable();
    assert_eq!(order, members);
    let rules = outcome["policy"]["rules"].as_array().unwrap();
    assert!(!rules.is_empty());
    for rule in rules {
        let progress = rule["progress"].as_u64().expect("rules by progress");
        assert!(progress <= members.len() as u64, "{rule}");
        assert!(rule.get("visited").is_none(), "{rule}");
    }
    let _dir = app.take_dir();
    drop(app);
    let restarted = reopen_app(tight(), &database).await;
    let policy = restarted.get(&format!("/v1/sessions/{id}/policy")).await;
    assert_eq!(policy.status, StatusCode::OK, "{}", policy.text);
    assert_eq!(policy.json(), outcome);
}

/// An exact outcome's policy has `"order": null` and rules by visited set.
async fn exact_policies_say_they_have_no_order(store: Store) {
    let app = spawn_app(store).await;
    let id = app.create(&museum()).await;
    let mut current = app.wait_computed(&id).await;
    while current["status"] == "awaiting_answer" {
        let state = current["next_query"]["state"].as_str().unwrap().to_owned();
        current = app.answer(&id, &state, false).await.json().clone();
    }
    let outcome = &current["outcome"];
    assert_eq!(outcome["value_exact"], true, "{current}");
    assert_eq!(outcome["policy"]["order"], Value::Null);
    for rule in outcome["policy"]["rules"].as_array().unwrap() {
        assert!(rule["visited"].is_array(), "{rule}");
    }
}
