//! A scenario's study data: its finished sessions, each once, in pages,
//! as NDJSON or CSV; volunteered answers told apart from questions; and
//! its stats, a recount of the data.

use std::collections::{BTreeSet, HashMap};

use axum::http::{Method, StatusCode};
use implicit_goals_testkit::fixtures::{grid, museum};
use serde_json::{json, Value};

use crate::harness::{on_both_stores, spawn_app, Store};

use crate::scenario_support::*;

on_both_stores!(
    the_study_data_pages_through_every_finished_session_once,
    the_study_data_as_csv,
    volunteered_answers_are_not_questions,
    the_stats_are_a_recount_of_the_study_data,
);

async fn the_study_data_pages_through_every_finished_session_once(store: Store) {
    let app = spawn_app(store).await;
    let (id, _) = computed_scenario(&app, &museum()).await;
    let unfinished = start(&app, &id).await;
    let mut finished = Vec::new();
    let patterns: [Pattern; 5] = [all_yes, all_no, alternating, all_no, all_yes];
    for pattern in patterns {
        let started = start(&app, &id).await;
        drive(&app, &id_of(&started), &pattern).await;
        finished.push(id_of(&started));
    }
    // One question answered: not finished, not in the study data.
    let first = unfinished["next_query"]["state"]
        .as_str()
        .unwrap()
        .to_owned();
    answer(&app, &id_of(&unfinished), &first, true).await;
    assert_ne!(
        session(&app, &id_of(&unfinished)).await["status"],
        "finished"
    );

    let whole = study(&app, &id, 1000).await;
    let ids: Vec<String> = whole.iter().map(id_of).collect();
    assert_eq!(ids, finished, "oldest first, finished only");
    for limit in [1, 2, 3, 5] {
        let paged = study(&app, &id, limit).await;
        assert_eq!(paged, whole, "pages of {limit}");
    }
    // A session finished between two pages comes on a later one.
    let page = get(&app, &format!("/v1/scenarios/{id}/sessions?limit=2")).await;
    let first_page: Vec<Value> = page
        .text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(first_page, whole[..2].to_vec());
    let next = page.headers["link"].to_str().unwrap().to_owned();
    let late = start(&app, &id).await;
    drive(&app, &id_of(&late), &all_yes).await;
    finished.push(id_of(&late));
    let mut path = next[1..next.find('>').unwrap()].to_owned();
    let mut rest = Vec::new();
    loop {
        let page = get(&app, &path).await;
        assert_eq!(page.status, StatusCode::OK, "{}", page.text);
        rest.extend(
            page.text
                .lines()
                .map(|l| id_of(&serde_json::from_str(l).unwrap())),
        );
        match page.headers.get("link") {
            Some(link) => {
                let link = link.to_str().unwrap();
                path = link[1..link.find('>').unwrap()].to_owned();
            }
            None => break,
        }
    }
    assert_eq!(rest, finished[2..].to_vec(), "the pages after the first");
    let whole = study(&app, &id, 1000).await;

    // A full last page has a next, which is empty.
    let page = get(&app, &format!("/v1/scenarios/{id}/sessions?limit=6")).await;
    assert_eq!(page.status, StatusCode::OK);
    assert_eq!(page.text.lines().count(), 6);
    let link = page.headers.get("link").expect("a full page has a next");
    let next = link.to_str().unwrap();
    let target = &next[1..next.find('>').unwrap()];
    let rest = get(&app, target).await;
    assert_eq!(rest.status, StatusCode::OK, "{}", rest.text);
    assert!(rest.text.trim().is_empty(), "{}", rest.text);
    assert!(rest.headers.get("link").is_none());

    // Each row as the session says.
    for row in &whole {
        let id = id_of(row);
        let body = session(&app, &id).await;
        assert_eq!(row["created_at"], body["created_at"], "{row}");
        assert!(row["finished_at"].is_string(), "{row}");
        assert_eq!(row["prior_version"], 0, "{row}");
        let answers: Vec<Value> = row["answers"]
            .as_array()
            .unwrap()
            .iter()
            .map(|a| json!({"state": a["state"], "is_subgoal": a["is_subgoal"]}))
            .collect();
        assert_eq!(json!(answers), body["answers"], "{row}");
        for a in row["answers"].as_array().unwrap() {
            let at = a["answered_at"].as_str().expect("answered_at");
            time::OffsetDateTime::parse(at, &time::format_description::well_known::Rfc3339)
                .unwrap_or_else(|e| panic!("{at}: {e}"));
        }
        // Every answer here was asked.
        assert_eq!(row["questions"], answers.len(), "{row}");
        let outcome = &body["outcome"];
        assert_eq!(row["outcome_kind"], outcome["kind"], "{row}");
        let subgoals = if outcome["kind"] == "achievable" {
            outcome["subgoals"].clone()
        } else {
            outcome["best_effort"]["subgoals"].clone()
        };
        let as_set = |v: &Value| -> BTreeSet<String> {
            v.as_array()
                .map(|a| a.iter().map(|s| s.as_str().unwrap().to_owned()).collect())
                .unwrap_or_default()
        };
        assert_eq!(
            as_set(&row["subgoals"]),
            as_set(&subgoals),
            "{row} vs {outcome}"
        );
    }
    // Finished times do not go backwards.
    let times: Vec<&str> = whole
        .iter()
        .map(|r| r["finished_at"].as_str().unwrap())
        .collect();
    let mut sorted = times.clone();
    sorted.sort();
    assert_eq!(times, sorted);

    // Bad page sizes.
    for bad in ["0", "1001", "-1", "two"] {
        let response = get(&app, &format!("/v1/scenarios/{id}/sessions?limit={bad}")).await;
        assert_eq!(
            response.status,
            StatusCode::BAD_REQUEST,
            "limit={bad}: {}",
            response.text
        );
        assert!(response
            .content_type
            .starts_with("application/problem+json"));
    }
    let most = get(&app, &format!("/v1/scenarios/{id}/sessions?limit=1000")).await;
    assert_eq!(most.status, StatusCode::OK);
    let unknown = get(
        &app,
        "/v1/scenarios/0123456789abcdef0123456789abcdef/sessions",
    )
    .await;
    assert_eq!(unknown.status, StatusCode::NOT_FOUND, "{}", unknown.text);
}

async fn the_study_data_as_csv(store: Store) {
    let app = spawn_app(store).await;
    let (id, _) = computed_scenario(&app, &museum()).await;
    let mut finished = Vec::new();
    for pattern in [all_yes as Pattern, all_no, alternating] {
        let started = start(&app, &id).await;
        drive(&app, &id_of(&started), &pattern).await;
        finished.push(id_of(&started));
    }
    let response = call(
        &app,
        Method::GET,
        &format!("/v1/scenarios/{id}/sessions"),
        &[("accept", "text/csv")],
        None,
    )
    .await;
    assert_eq!(response.status, StatusCode::OK, "{}", response.text);
    assert!(
        response.content_type.starts_with("text/csv"),
        "{}",
        response.content_type
    );
    let mut reader = csv::Reader::from_reader(response.body.as_slice());
    let header: Vec<String> = reader
        .headers()
        .unwrap()
        .iter()
        .map(str::to_owned)
        .collect();
    assert_eq!(
        header,
        [
            "id",
            "created_at",
            "finished_at",
            "prior_version",
            "answers",
            "questions",
            "outcome_kind",
            "subgoals",
            "participant",
            "attributes",
            "condition",
            "status",
            "consented_at",
            "completion_code",
        ]
    );
    let records: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    let ids: Vec<&str> = records.iter().map(|r| &r[0]).collect();
    assert_eq!(ids, finished);
    let rows = study(&app, &id, 1000).await;
    for (record, row) in records.iter().zip(&rows) {
        assert_eq!(&record[1], row["created_at"].as_str().unwrap());
        assert_eq!(&record[2], row["finished_at"].as_str().unwrap());
        assert_eq!(&record[3], "0");
        assert_eq!(&record[5], row["questions"].to_string());
        assert_eq!(&record[6], row["outcome_kind"].as_str().unwrap());
        for a in row["answers"].as_array().unwrap() {
            assert!(
                record[4].contains(a["state"].as_str().unwrap()),
                "{record:?}"
            );
        }
        for s in row["subgoals"].as_array().unwrap() {
            assert!(record[7].contains(s.as_str().unwrap()), "{record:?}");
        }
    }
    // Paged in CSV too.
    let page = call(
        &app,
        Method::GET,
        &format!("/v1/scenarios/{id}/sessions?limit=2"),
        &[("accept", "text/csv")],
        None,
    )
    .await;
    assert!(page.content_type.starts_with("text/csv"));
    let mut reader = csv::Reader::from_reader(page.body.as_slice());
    assert_eq!(reader.records().count(), 2);
    assert!(page.headers.get("link").is_some());
}

async fn volunteered_answers_are_not_questions(store: Store) {
    let app = spawn_app(store).await;
    let (id, read) = computed_scenario(&app, &museum()).await;
    let candidates = candidate_ids(&read);
    let started = start(&app, &id).await;
    let sid = id_of(&started);
    let asked_first = started["next_query"]["state"].as_str().unwrap().to_owned();
    // Volunteer a yes for a candidate that is not the one asked.
    let volunteered = candidates
        .iter()
        .find(|c| **c != asked_first && c.as_str() != "street")
        .unwrap()
        .clone();
    answer(&app, &sid, &volunteered, true).await;
    let mut sent = Sent {
        answers: vec![(volunteered.clone(), true, false)],
    };
    let rest = drive(&app, &sid, &all_no).await;
    sent.answers.extend(rest.answers);
    assert_eq!(session(&app, &sid).await["status"], "finished");
    let rows = study(&app, &id, 1000).await;
    assert_eq!(rows.len(), 1);
    let row = &rows[0];
    let asked = sent.answers.iter().filter(|a| a.2).count();
    assert_eq!(
        row["questions"], asked,
        "volunteered answers are not questions: {row}"
    );
    assert_eq!(row["answers"].as_array().unwrap().len(), sent.answers.len());
    assert_eq!(row["answers"][0]["state"], json!(volunteered));
    let stats = scenario(&app, &id).await["stats"].clone();
    let tally = stats["candidates"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["state"] == json!(volunteered))
        .unwrap()
        .clone();
    let asked_it = sent
        .answers
        .iter()
        .filter(|a| a.0 == volunteered && a.2)
        .count();
    assert_eq!(
        tally,
        json!({"state": volunteered, "asked": asked_it, "confirmed": 1, "denied": 0}),
        "{stats}"
    );
    assert_eq!(
        stats["questions"]["mean"].as_f64(),
        Some(asked as f64),
        "{stats}"
    );
}

async fn the_stats_are_a_recount_of_the_study_data(store: Store) {
    let app = spawn_app(store).await;
    for body in [museum(), grid()] {
        let (id, read) = computed_scenario(&app, &body).await;
        let candidates = candidate_ids(&read);
        let mut sent = HashMap::new();
        let seeds: Vec<_> = (10..16).map(seeded).collect();
        for (i, pattern) in seeds.iter().enumerate() {
            let started = start(&app, &id).await;
            let sid = id_of(&started);
            let mut these = Sent::default();
            if i % 3 == 1 {
                // Volunteer a no first, for the last candidate unless asked.
                let asked = started["next_query"]["state"].as_str().unwrap();
                let last = candidates.last().unwrap();
                if last != asked {
                    answer(&app, &sid, last, false).await;
                    these.answers.push((last.clone(), false, false));
                }
            }
            these
                .answers
                .extend(drive(&app, &sid, pattern).await.answers);
            sent.insert(sid, these);
        }
        for pattern in [all_yes as Pattern, all_no] {
            let started = start(&app, &id).await;
            let sid = id_of(&started);
            sent.insert(sid.clone(), drive(&app, &sid, &pattern).await);
        }
        // Started and answered once, unfinished: counted as a session only
        // (if one answer finished it, it is study data, and one more is
        // started and left unanswered).
        let open = start(&app, &id).await;
        let first = open["next_query"]["state"].as_str().unwrap().to_owned();
        answer(&app, &id_of(&open), &first, true).await;
        if session(&app, &id_of(&open)).await["status"] == "finished" {
            let answers = vec![(first, true, true)];
            sent.insert(id_of(&open), Sent { answers });
            start(&app, &id).await;
        }

        let volunteered = sent
            .values()
            .flat_map(|s| &s.answers)
            .filter(|a| !a.2)
            .count();
        assert!(volunteered > 0, "no volunteered answer was sent");
        let rows = study(&app, &id, 1000).await;
        assert_eq!(rows.len(), sent.len());
        for row in &rows {
            let mine = &sent[&id_of(row)];
            assert_eq!(
                row["questions"],
                mine.answers.iter().filter(|a| a.2).count(),
                "{row}"
            );
        }
        let stats = scenario(&app, &id).await["stats"].clone();
        assert_eq!(stats["sessions"], sent.len() + 1, "{stats}");
        assert_eq!(stats["finished"], sent.len(), "{stats}");
        let expected = recount(&rows, &candidates, &sent);
        let close = |a: &Value, b: &Value| (a.as_f64().unwrap() - b.as_f64().unwrap()).abs() < 1e-9;
        assert!(
            close(&stats["questions"]["mean"], &expected["mean"]),
            "{stats} vs {expected}"
        );
        assert!(
            close(&stats["questions"]["sd"], &expected["sd"]),
            "{stats} vs {expected}"
        );
        assert_eq!(stats["questions"]["counts"], expected["counts"], "{stats}");
        assert_eq!(stats["candidates"], expected["candidates"], "{stats}");
        assert_eq!(stats["outcomes"], expected["outcomes"], "{stats}");
        assert_one_condition_reported(&stats, &expected, sent.len());
    }
}

/// A scenario without conditions reports one, `default`: its figures are
/// the whole study's, with the sample standard deviation and Student's t
/// interval (whose quantile `tests/intervals.rs` holds to scipy's), and
/// nothing to compare.
fn assert_one_condition_reported(stats: &Value, expected: &Value, finished: usize) {
    let conditions = stats["conditions"].as_array().unwrap();
    assert_eq!(conditions.len(), 1, "{stats}");
    let default = &conditions[0];
    assert_eq!(default["name"], "default");
    assert_eq!(default["sessions"], stats["sessions"]);
    assert_eq!(
        (default["finished"].as_u64(), default["abandoned"].as_u64()),
        (Some(finished as u64), Some(0))
    );
    assert_eq!(default["outcomes"], expected["outcomes"]);
    assert_eq!(
        default["response_ms"]["median"],
        Value::Null,
        "no client sent a time"
    );
    let n = finished as f64;
    let (mean, population_sd) = (
        expected["mean"].as_f64().unwrap(),
        expected["sd"].as_f64().unwrap(),
    );
    let sd = population_sd * (n / (n - 1.0)).sqrt();
    let figures = &default["questions"];
    assert!(
        (figures["mean"].as_f64().unwrap() - mean).abs() < 1e-9,
        "{figures}"
    );
    assert!(
        (figures["sd"].as_f64().unwrap() - sd).abs() < 1e-9,
        "{figures}"
    );
    let (low, high) = (
        figures["ci95"][0].as_f64().unwrap(),
        figures["ci95"][1].as_f64().unwrap(),
    );
    assert!(((low + high) / 2.0 - mean).abs() < 1e-9, "{figures}");
    // t(0.975) lies between the normal's 1.96 and one degree's 12.71.
    let t = (high - mean) / (sd / n.sqrt());
    assert!((1.959..12.71).contains(&t), "{figures}: t = {t}");
    assert_eq!(stats["comparison"], serde_json::json!([]));
}
