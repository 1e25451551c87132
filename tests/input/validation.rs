//! One test per validation error: each names the pointer of the offending
//! field. Bodies go through the same parser as the HTTP API.

use implicit_goals::request::{parse_session_request, RequestError};
use serde_json::{json, Value};

fn museum() -> Value {
    json!({
        "robot": {
            "states": ["lobby", {"id": "bridge", "label": "the river bridge"}, "museum"],
            "start": "lobby",
            "goals": ["museum"],
            "transitions": [
                {"from": "lobby", "action": "walk", "outcomes": {"bridge": 0.9, "lobby": 0.1}},
                {"from": "bridge", "action": "walk", "outcomes": {"museum": 1.0}},
                {"from": "lobby", "action": "metro", "outcomes": {"museum": 1.0}}
            ]
        },
        "humans": [{"transitions": [
            {"from": "lobby", "action": "walk", "outcomes": {"bridge": 1.0}},
            {"from": "bridge", "action": "walk", "outcomes": {"museum": 1.0}}
        ]}]
    })
}

fn errors_of(body: Value) -> Vec<(String, String)> {
    match parse_session_request(
        &serde_json::to_vec(&body).unwrap(),
        &implicit_goals_core::SizeLimits::default(),
    ) {
        Err(RequestError::Invalid(errors)) => {
            errors.into_iter().map(|e| (e.pointer, e.message)).collect()
        }
        Err(RequestError::Syntax(message)) => panic!("syntax error {message}"),
        Ok(_) => panic!("accepted an invalid body"),
    }
}

fn assert_error(body: Value, pointer: &str, fragment: &str) {
    let errors = errors_of(body);
    assert!(
        errors
            .iter()
            .any(|(p, m)| p == pointer && m.contains(fragment)),
        "expected {pointer} ~ {fragment:?}, got {errors:?}"
    );
}

#[test]
fn the_museum_is_valid() {
    let (_, problem) = parse_session_request(
        &serde_json::to_vec(&museum()).unwrap(),
        &implicit_goals_core::SizeLimits::default(),
    )
    .unwrap();
    assert_eq!(problem.states.len(), 3);
    assert_eq!(problem.states[1].display_label(), "the river bridge");
    assert_eq!(problem.humans.len(), 1);
}

#[test]
fn unknown_outcome_state() {
    let mut body = museum();
    body["robot"]["transitions"][1]["outcomes"] = json!({"musem": 1.0});
    assert_error(body, "/robot/transitions/1/outcomes/musem", "unknown state");
}

#[test]
fn unknown_from_state() {
    let mut body = museum();
    body["humans"][0]["transitions"][0]["from"] = json!("lobbby");
    assert_error(body, "/humans/0/transitions/0/from", "unknown state");
}

#[test]
fn probability_outside_the_unit_interval() {
    for bad in [0.0, -0.5, 1.5] {
        let mut body = museum();
        body["robot"]["transitions"][0]["outcomes"] = json!({"bridge": bad, "lobby": 1.0 - bad});
        assert_error(body, "/robot/transitions/0/outcomes/bridge", "(0, 1]");
    }
}

#[test]
fn probabilities_not_summing_to_one() {
    let mut body = museum();
    body["robot"]["transitions"][0]["outcomes"] = json!({"bridge": 0.9, "lobby": 0.2});
    assert_error(body, "/robot/transitions/0/outcomes", "sum to 1");
    // Within 1e-6 is accepted.
    let mut body = museum();
    body["robot"]["transitions"][0]["outcomes"] = json!({"bridge": 0.9, "lobby": 0.1000005});
    assert!(parse_session_request(
        &serde_json::to_vec(&body).unwrap(),
        &implicit_goals_core::SizeLimits::default()
    )
    .is_ok());
}

#[test]
fn duplicate_from_action() {
    let mut body = museum();
    body["robot"]["transitions"][2]["action"] = json!("walk");
    assert_error(body, "/robot/transitions/2", "duplicate transition");
}

#[test]
fn duplicate_outcome_key_is_rejected_by_the_parser() {
    let text = serde_json::to_string(&museum()).unwrap().replace(
        r#"{"museum":1.0}}]},"humans""#,
        r#"{"museum":0.5,"museum":0.5}}]},"humans""#,
    );
    let text = text.replacen(
        r#""outcomes":{"museum":1.0}"#,
        r#""outcomes":{"museum":0.5,"museum":0.5}"#,
        1,
    );
    match parse_session_request(text.as_bytes(), &implicit_goals_core::SizeLimits::default()) {
        Err(RequestError::Invalid(errors)) => {
            assert_eq!(errors[0].pointer, "/robot/transitions/1/outcomes");
            assert!(errors[0].message.contains("duplicate"));
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn state_ids_unique_and_bounded() {
    let mut body = museum();
    body["robot"]["states"] = json!(["lobby", "lobby", "museum", "bridge"]);
    assert_error(body, "/robot/states/1", "duplicate state id");
    let mut body = museum();
    body["robot"]["states"][0] = json!({"id": "x".repeat(129)});
    assert_error(body, "/robot/states/0/id", "1 to 128");
    let mut body = museum();
    body["robot"]["states"][2] = json!("");
    assert_error(body, "/robot/states/2", "1 to 128");
}

#[test]
fn start_and_goals_must_be_states() {
    let mut body = museum();
    body["robot"]["start"] = json!("nowhere");
    assert_error(body, "/robot/start", "unknown state");
    let mut body = museum();
    body["robot"]["goals"] = json!([]);
    assert_error(body, "/robot/goals", "at least one goal");
    let mut body = museum();
    body["robot"]["goals"] = json!(["museum", "museum"]);
    assert_error(body, "/robot/goals/1", "duplicate goal");
}

#[test]
fn human_start_goals_and_states_must_match_the_robot() {
    let mut body = museum();
    body["humans"][0]["start"] = json!("bridge");
    assert_error(body, "/humans/0/start", "robot model's start");
    let mut body = museum();
    body["humans"][0]["goals"] = json!(["bridge"]);
    assert_error(body, "/humans/0/goals", "robot model's goals");
    let mut body = museum();
    body["humans"][0]["states"] = json!(["lobby", "museum"]);
    assert_error(body, "/humans/0/states", "robot model's states");
    // Giving the same ones, in another order, is fine.
    let mut body = museum();
    body["humans"][0]["states"] = json!(["museum", "bridge", "lobby"]);
    body["humans"][0]["goals"] = json!(["museum"]);
    body["humans"][0]["start"] = json!("lobby");
    assert!(parse_session_request(
        &serde_json::to_vec(&body).unwrap(),
        &implicit_goals_core::SizeLimits::default()
    )
    .is_ok());
}

#[test]
fn goal_unreachable_in_a_human_model_names_it() {
    let mut body = museum();
    body["humans"] = json!([
        {"transitions": [{"from": "lobby", "action": "walk", "outcomes": {"bridge": 1.0}},
                          {"from": "bridge", "action": "walk", "outcomes": {"museum": 1.0}}]},
        {"transitions": [{"from": "lobby", "action": "walk", "outcomes": {"bridge": 1.0}}]}
    ]);
    assert_error(body, "/humans/1", "human model 1");
}

#[test]
fn no_goal_reachable_in_the_robot_model() {
    let mut body = museum();
    body["robot"]["transitions"] =
        json!([{"from": "lobby", "action": "wait", "outcomes": {"lobby": 1.0}}]);
    assert_error(body, "/robot", "no goal is reachable");
}

#[test]
fn almost_sure_needs_a_goal_reached_with_probability_one() {
    let mut body = museum();
    body["robot"]["transitions"] = json!([
        {"from": "lobby", "action": "gamble", "outcomes": {"museum": 0.5, "bridge": 0.5}}
    ]);
    assert!(parse_session_request(
        &serde_json::to_vec(&body).unwrap(),
        &implicit_goals_core::SizeLimits::default()
    )
    .is_ok());
    body["options"] = json!({"achievement": "almost_sure"});
    assert_error(body, "/robot", "probability 1");
}

#[test]
fn grid_errors() {
    let grid = |rows: Value| json!({"robot": {"grid": {"rows": rows}}, "humans": [{"grid": {"rows": ["S.", ".G"]}}]});
    assert_error(grid(json!(["..", ".G"])), "/robot/grid/rows", "no start");
    assert_error(grid(json!(["SS", ".G"])), "/robot/grid/rows", "2 start");
    assert_error(grid(json!(["S.", ".."])), "/robot/grid/rows", "no goal");
    assert_error(grid(json!(["S.", ".G."])), "/robot/grid/rows/1", "cells");
    assert_error(
        grid(json!(["S?", ".G"])),
        "/robot/grid/rows/0",
        "unknown cell",
    );
    let body = json!({"robot": {"grid": {"rows": ["S.", ".G"], "slip": 1.5}}, "humans": [{"grid": {"rows": ["S.", ".G"]}}]});
    assert_error(body, "/robot/grid/slip", "[0, 1]");
}

#[test]
fn grids_of_different_sizes_or_cells() {
    let body = json!({"robot": {"grid": {"rows": ["S.", ".G"]}}, "humans": [{"grid": {"rows": ["S..", "..G"]}}]});
    assert_error(body, "/humans/0/grid/rows", "2x2");
    let body = json!({"robot": {"grid": {"rows": ["S.", ".G"]}}, "humans": [{"grid": {"rows": [".S", ".G"]}}]});
    assert_error(body, "/humans/0/grid/rows", "`S` and `G`");
    let body = json!({"robot": {"grid": {"rows": ["S.", ".G"], "start": "r0c0"}}, "humans": []});
    let errors = errors_of(body);
    assert!(errors[0].0.starts_with("/robot/grid"), "{errors:?}");
}

#[test]
fn a_tabular_human_inherits_a_grid_robot_s_states() {
    let body = json!({"robot": {"grid": {"rows": ["S.", ".G"]}}, "humans": [{"transitions": [
        {"from": "r0c0", "action": "E", "outcomes": {"r0c1": 1.0}},
        {"from": "r0c1", "action": "S", "outcomes": {"r1c1": 1.0}}
    ]}]});
    let (_, problem) = parse_session_request(
        &serde_json::to_vec(&body).unwrap(),
        &implicit_goals_core::SizeLimits::default(),
    )
    .unwrap();
    assert_eq!(problem.states[1].id, "r0c1");
    assert_eq!(problem.states[1].display_label(), "row 0, column 1");
}

#[test]
fn at_least_one_human_model() {
    let mut body = museum();
    body["humans"] = json!([]);
    assert_error(body, "/humans", "at least one");
}

#[test]
fn option_errors() {
    let with = |options: Value| {
        let mut body = museum();
        body["options"] = options;
        body
    };
    assert_error(
        with(json!({"discount": 1.0})),
        "/options/discount",
        "(0, 1)",
    );
    assert_error(with(json!({"prior": 0.0})), "/options/prior", "(0, 1)");
    assert_error(
        with(json!({"prior": "often"})),
        "/options/prior",
        "frequency",
    );
    assert_error(
        with(json!({"priors": {"atlantis": 0.5}})),
        "/options/priors/atlantis",
        "unknown state",
    );
    assert_error(
        with(json!({"priors": {"bridge": 1.0}})),
        "/options/priors/bridge",
        "(0, 1)",
    );
    assert_error(with(json!({"cost": 0})), "/options/cost", "> 0");
    assert_error(
        with(json!({"costs": {"bridge": -1}})),
        "/options/costs/bridge",
        "> 0",
    );
    assert_error(
        with(json!({"strategy": "greedy"})),
        "/options/strategy",
        "unknown variant",
    );
    let errors = errors_of(with(json!({"colour": "blue"})));
    assert!(
        errors[0].0.starts_with("/options") && errors[0].1.contains("colour"),
        "{errors:?}"
    );
}

#[test]
fn transitions_out_of_goals_are_ignored_with_a_warning() {
    let mut body = museum();
    body["robot"]["transitions"]
        .as_array_mut()
        .unwrap()
        .push(json!({"from": "museum", "action": "leave", "outcomes": {"lobby": 1.0}}));
    let (_, problem) = parse_session_request(
        &serde_json::to_vec(&body).unwrap(),
        &implicit_goals_core::SizeLimits::default(),
    )
    .unwrap();
    assert!(
        problem
            .warnings
            .iter()
            .any(|w| w.pointer.starts_with("/robot/transitions/3")),
        "{:?}",
        problem.warnings
    );
    assert!(problem.robot.actions(2).is_empty());
}

#[test]
fn models_too_large_are_rejected_before_any_work() {
    let wide = ".".repeat(1001);
    let mut rows = vec![wide.clone(); 1000];
    rows[0] = format!("S{}", &wide[1..]);
    rows[999] = format!("{}G", &wide[1..]);
    let body =
        json!({"robot": {"grid": {"rows": rows}}, "humans": [{"grid": {"rows": ["S.", ".G"]}}]});
    assert_error(body, "/robot/grid/rows", "at most 1000000 cells");
    let states: Vec<String> = (0..1_000_001).map(|i| format!("s{i}")).collect();
    let mut body = museum();
    body["robot"]["states"] = json!(states);
    assert_error(body, "/robot/states", "at most 1000000 states");
}

#[test]
fn each_configured_limit_points_at_its_field() {
    use implicit_goals_core::SizeLimits;
    let check = |limits: SizeLimits, body: Value, pointer: &str, fragment: &str| {
        match parse_session_request(&serde_json::to_vec(&body).unwrap(), &limits) {
            Err(RequestError::Invalid(errors)) => assert!(
                errors
                    .iter()
                    .any(|e| e.pointer == pointer && e.message.contains(fragment)),
                "expected {pointer} ~ {fragment:?}, got {errors:?}"
            ),
            other => panic!("expected a limit error, got {:?}", other.map(|_| ())),
        }
        // The same body is valid without the limit.
        assert!(
            parse_session_request(&serde_json::to_vec(&body).unwrap(), &SizeLimits::default())
                .is_ok()
        );
    };
    let defaults = SizeLimits::default();
    check(
        SizeLimits {
            states: 2,
            ..defaults
        },
        museum(),
        "/robot/states",
        "at most 2 states, got 3",
    );
    check(
        SizeLimits {
            transitions: 2,
            ..defaults
        },
        museum(),
        "/robot/transitions",
        "at most 2 transitions, got 3",
    );
    let mut split = museum();
    split["robot"]["transitions"][0]["outcomes"] = json!({"bridge": 0.5, "museum": 0.5});
    check(
        SizeLimits {
            outcomes: 1,
            ..defaults
        },
        split,
        "/robot/transitions/0/outcomes",
        "at most 1 outcomes, got 2",
    );
    let mut two = museum();
    let human = two["humans"][0].clone();
    two["humans"].as_array_mut().unwrap().push(human);
    check(
        SizeLimits {
            humans: 1,
            ..defaults
        },
        two.clone(),
        "/humans",
        "at most 1 human models, got 2",
    );
    let mut longer = two;
    longer["humans"][1]["transitions"]
        .as_array_mut()
        .unwrap()
        .push(json!({"from": "lobby", "action": "metro", "outcomes": {"museum": 1.0}}));
    check(
        SizeLimits {
            transitions: 2,
            ..defaults
        },
        longer,
        "/humans/1/transitions",
        "at most 2 transitions, got 3",
    );
}

#[test]
fn models_of_the_wrong_shape_name_the_shape_expected() {
    let good = museum();
    let model = "expected a model (an object with `states`, `start`, `goals` and `transitions`, \
                 or with `grid`, `gymnasium`, `drn` or `prism`), got";
    // The humans' array where the robot's model goes: one message at
    // `/robot`, not a type error inside its first element.
    let swapped = json!({"robot": good["humans"], "humans": good["robot"]});
    assert_eq!(
        errors_of(swapped),
        vec![("/robot".to_owned(), format!("{model} an array"))]
    );
    let one_human = json!({"robot": good["robot"], "humans": good["humans"][0]});
    assert_eq!(
        errors_of(one_human),
        vec![(
            "/humans".to_owned(),
            "expected an array of models, got an object".to_owned()
        )]
    );
    for (value, got) in [
        (json!("robot.json"), "a string"),
        (json!(1.5), "a number"),
        (json!(null), "null"),
        (json!(false), "true or false"),
        (json!([]), "an array"),
    ] {
        let mut body = good.clone();
        body["humans"][0] = value.clone();
        assert_error(body, "/humans/0", &format!("{model} {got}"));
        let mut body = good.clone();
        body["robot"] = value;
        assert_error(body, "/robot", &format!("{model} {got}"));
    }
    assert_error(
        json!({"robot": good["robot"], "humans": "humans.json"}),
        "/humans",
        "expected an array of models, got a string",
    );
    assert_error(
        json!([good["robot"], good["humans"]]),
        "",
        "expected a session request (an object with `robot`, `humans` and optional `options`), got an array",
    );
    // Inside a model of the right shape, errors still point at the field.
    let mut body = good.clone();
    body["humans"][0]["transitions"][1]["outcomes"] = json!([1]);
    assert_error(
        body,
        "/humans/0/transitions/1/outcomes",
        "an object mapping state ids",
    );
}

/// `null` is no way of leaving a field out: every optional field given as
/// `null` is an error at its own pointer, never its default.
#[test]
fn null_where_a_value_is_expected_is_an_error_at_its_field() {
    let null_at = |path: &[&str]| {
        let mut body = museum();
        let mut place = &mut body;
        for key in &path[..path.len() - 1] {
            place = match key.parse::<usize>() {
                Ok(i) => &mut place[i],
                Err(_) => place
                    .as_object_mut()
                    .unwrap()
                    .entry(*key)
                    .or_insert(json!({})),
            };
        }
        place[path[path.len() - 1]] = Value::Null;
        body
    };
    let fields: &[&[&str]] = &[
        &["options"],
        &["options", "achievement"],
        &["options", "discount"],
        &["options", "strategy"],
        &["options", "prior"],
        &["options", "priors"],
        &["options", "cost"],
        &["options", "costs"],
        &["robot", "name"],
        &["robot", "goal_label"],
        &["robot", "states", "1", "label"],
        &["robot", "states", "1", "description"],
        &["humans", "0", "states"],
        &["humans", "0", "start"],
        &["humans", "0", "goals"],
        &["humans", "0", "grid"],
        &["humans", "0", "drn"],
        &["humans", "0", "prism"],
        &["humans", "0", "gymnasium"],
    ];
    for path in fields {
        let pointer = format!("/{}", path.join("/"));
        assert_error(null_at(path), &pointer, "expected a value, got null");
    }
    let grid = json!({
        "robot": {"grid": {"rows": ["S.G"], "slip": null}},
        "humans": [{"grid": {"rows": ["S.G"], "puddle_slip": null}}],
    });
    let errors = errors_of(grid);
    assert!(
        errors.iter().any(|(p, _)| p == "/robot/grid/slip"),
        "{errors:?}"
    );
}
