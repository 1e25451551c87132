//! A scenario that learns: its prior refitted from its finished sessions
//! into new versions that new sessions ask under; without `learn`, the
//! declared prior stays.

use std::collections::{BTreeSet, HashMap};
use std::time::Duration;

use axum::http::StatusCode;
use implicit_goals_testkit::fixtures::museum;
use serde_json::{json, Value};

use crate::harness::{on_both_stores, spawn_app, Store};

use crate::scenario_support::*;

on_both_stores!(
    a_learning_scenario_fits_a_new_prior_version,
    without_learning_the_prior_stays_declared,
);

async fn a_learning_scenario_fits_a_new_prior_version(store: Store) {
    let app = spawn_app(store).await;
    let mut body = museum();
    body["learn"] = json!(true);
    body["refit_every"] = json!(2);
    let (id, read) = computed_scenario(&app, &body).await;
    assert_eq!(read["learn"], true);
    let candidates = candidate_ids(&read);
    assert_declared_prior(&read["prior"], &candidates, &HashMap::new());
    let before = start(&app, &id).await;
    for pattern in [all_yes as Pattern, all_no] {
        let started = start(&app, &id).await;
        assert_eq!(started["prior_version"], 0);
        drive(&app, &id_of(&started), &pattern).await;
    }
    let prior = prior_reaching(&app, &id, 1).await;
    assert_eq!(
        prior["version"], 1,
        "no version 1 after two finished sessions: {prior}"
    );
    assert_eq!(prior["sessions_used"], 2, "{prior}");
    let classes = prior["classes"].as_array().unwrap();
    assert!(!classes.is_empty(), "{prior}");
    let weights: f64 = classes.iter().map(|c| c["weight"].as_f64().unwrap()).sum();
    assert!(
        (weights - 1.0).abs() < 1e-9,
        "weights sum to {weights}: {prior}"
    );
    for class in classes {
        let p = class["p"].as_object().unwrap();
        let keys: BTreeSet<&str> = p.keys().map(String::as_str).collect();
        assert_eq!(
            keys,
            candidates
                .iter()
                .map(String::as_str)
                .collect::<BTreeSet<&str>>(),
            "{prior}"
        );
        for (state, value) in p {
            let value = value.as_f64().unwrap();
            assert!(value > 0.0 && value < 1.0, "p[{state}] = {value}");
        }
    }
    assert!(prior["log_likelihood"].as_f64().is_some(), "{prior}");
    assert!(prior["bic"].as_f64().is_some(), "{prior}");
    // The scenario shows its current version.
    assert_eq!(scenario(&app, &id).await["prior"], prior);
    // Sessions from now on are asked under it; the one before keeps its own.
    let after = start(&app, &id).await;
    assert_eq!(after["prior_version"], 1, "{after}");
    assert_eq!(session(&app, &id_of(&before)).await["prior_version"], 0);
    drive(&app, &id_of(&before), &all_yes).await;
    assert_eq!(session(&app, &id_of(&before)).await["prior_version"], 0);
    let rows = study(&app, &id, 1000).await;
    let row = rows.iter().find(|r| r["id"] == before["id"]).unwrap();
    assert_eq!(row["prior_version"], 0, "{row}");
    // Versions by number.
    let declared = get(&app, &format!("/v1/scenarios/{id}/prior?version=0")).await;
    assert_eq!(declared.status, StatusCode::OK, "{}", declared.text);
    assert_declared_prior(declared.json(), &candidates, &HashMap::new());
    let one = get(&app, &format!("/v1/scenarios/{id}/prior?version=1")).await;
    assert_eq!(one.status, StatusCode::OK, "{}", one.text);
    assert_eq!(one.json(), &prior);
    let missing = get(&app, &format!("/v1/scenarios/{id}/prior?version=99")).await;
    assert_eq!(missing.status, StatusCode::NOT_FOUND, "{}", missing.text);
    assert!(missing.content_type.starts_with("application/problem+json"));
    let unknown = get(&app, "/v1/scenarios/0123456789abcdef0123456789abcdef/prior").await;
    assert_eq!(unknown.status, StatusCode::NOT_FOUND, "{}", unknown.text);

    // A declared prior other than one half shows in version 0.
    let mut body = museum();
    body["learn"] = json!(true);
    body["options"] = json!({"priors": {"bridge": 0.8, "centre": 0.3}});
    let (other, read) = computed_scenario(&app, &body).await;
    let declared = HashMap::from([("bridge", 0.8), ("centre", 0.3)]);
    assert_declared_prior(&read["prior"], &candidate_ids(&read), &declared);
    let version_0 = get(&app, &format!("/v1/scenarios/{other}/prior?version=0")).await;
    assert_declared_prior(version_0.json(), &candidate_ids(&read), &declared);
}

async fn without_learning_the_prior_stays_declared(store: Store) {
    let app = spawn_app(store).await;
    let mut body = museum();
    body["refit_every"] = json!(1);
    let (id, read) = computed_scenario(&app, &body).await;
    assert_eq!(read["learn"], false);
    let patterns = [
        all_yes as Pattern,
        all_no,
        alternating,
        all_yes,
        all_no,
        alternating,
    ];
    for pattern in patterns {
        let started = start(&app, &id).await;
        drive(&app, &id_of(&started), &pattern).await;
    }
    // Give a background fit, if one were (wrongly) started, time to land.
    let mut prior = Value::Null;
    for _ in 0..25 {
        prior = get(&app, &format!("/v1/scenarios/{id}/prior"))
            .await
            .json()
            .clone();
        assert_eq!(
            prior["version"], 0,
            "a scenario that does not learn fitted {prior}"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    assert_declared_prior(&prior, &candidate_ids(&read), &HashMap::new());
    assert_eq!(
        get(&app, &format!("/v1/scenarios/{id}/prior?version=1"))
            .await
            .status,
        StatusCode::NOT_FOUND
    );
    assert_eq!(start(&app, &id).await["prior_version"], 0);
    assert_eq!(scenario(&app, &id).await["stats"]["finished"], 6);
}
