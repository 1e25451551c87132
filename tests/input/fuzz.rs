//! Arbitrary bytes and arbitrary JSON, shaped from the API's own field
//! names and values, through parsing, validation and (when valid) the whole
//! analysis and a few steps: errors are fine, panics are not.

use implicit_goals::request::{parse_session_request, RequestError};
use implicit_goals_core::strategy::knowledge::Answer;
use implicit_goals_core::{Budget, Planner};
use proptest::prelude::*;
use serde_json::{Map, Value};

const KEYS: &[&str] = &[
    "robot",
    "humans",
    "options",
    "states",
    "start",
    "goals",
    "transitions",
    "grid",
    "rows",
    "slip",
    "puddle_slip",
    "from",
    "action",
    "outcomes",
    "id",
    "label",
    "description",
    "achievement",
    "discount",
    "strategy",
    "prior",
    "priors",
    "cost",
    "costs",
    "not_sure_rate",
    "question_price",
    "a",
    "b",
    "S",
];
const STRINGS: &[&str] = &[
    "a",
    "b",
    "c",
    "S",
    "G",
    "SG",
    "S.G",
    "S#G",
    "S>G",
    "Sv\n.G",
    "S.\n.G",
    "possible",
    "almost_sure",
    "optimal",
    "query_all",
    "frequency",
    "",
    "r0c0",
    "r0c1",
    "r1c1",
];

fn json() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        prop_oneof![
            Just(0.0),
            Just(0.5),
            Just(1.0),
            Just(-1.0),
            Just(2.0),
            Just(1e300),
            -3.0f64..3.0
        ]
        .prop_map(|f| serde_json::json!(f)),
        (0usize..STRINGS.len()).prop_map(|i| Value::String(STRINGS[i].into())),
    ];
    leaf.prop_recursive(5, 64, 6, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..5).prop_map(Value::Array),
            prop::collection::vec(((0usize..KEYS.len()), inner), 0..6).prop_map(|entries| {
                let mut map = Map::new();
                for (k, v) in entries {
                    map.insert(KEYS[k].into(), v);
                }
                Value::Object(map)
            }),
        ]
    })
}

/// A body that is mostly right: the museum-like skeleton with fuzzed parts.
fn near_valid() -> impl Strategy<Value = Value> {
    (json(), json(), json(), 0usize..4).prop_map(|(a, b, c, which)| {
        let mut body = serde_json::json!({
            "robot": {"states": ["a", "b", "c"], "start": "a", "goals": ["c"],
                      "transitions": [{"from": "a", "action": "x", "outcomes": {"b": 1.0}},
                                      {"from": "b", "action": "x", "outcomes": {"c": 0.5, "b": 0.5}}]},
            "humans": [{"transitions": [{"from": "a", "action": "x", "outcomes": {"b": 1.0}},
                                        {"from": "b", "action": "x", "outcomes": {"c": 1.0}}]}]
        });
        match which {
            0 => body["robot"]["transitions"][1] = a,
            1 => body["humans"][0] = a,
            2 => body["options"] = a,
            _ => {
                body["robot"] = serde_json::json!({"grid": {"rows": ["S..", ".#.", "..G"], "slip": b}});
                body["humans"] = serde_json::json!([{"grid": c}]);
            }
        }
        body
    })
}

/// Random small grids and option combinations: mostly valid requests.
fn realistic() -> impl Strategy<Value = Value> {
    let cells = prop::sample::select(vec![
        '.', '.', '.', '.', '.', '.', '.', '#', '~', '>', 'v', '<', '^',
    ]);
    let grid = (3usize..=4).prop_flat_map(move |n| {
        prop::collection::vec(cells.clone(), n * n).prop_map(move |mut c| {
            c[0] = 'S';
            c[n * n - 1] = 'G';
            c.chunks(n)
                .map(|r| r.iter().collect::<String>())
                .collect::<Vec<String>>()
        })
    });
    let options = (
        prop::option::of(prop::sample::select(vec!["possible", "almost_sure"])),
        prop::option::of(prop::sample::select(vec![0.5, 0.9, 0.99])),
        prop::option::of(prop::sample::select(vec!["optimal", "query_all"])),
        prop::option::of(prop_oneof![
            Just(serde_json::json!("frequency")),
            Just(serde_json::json!(0.3))
        ]),
        prop::option::of(Just(serde_json::json!({"r0c1": 0.2, "r1c0": 0.9}))),
        prop::option::of(Just(serde_json::json!({"r1c1": 3.0}))),
        prop::option::of(prop::sample::select(vec![0.0, 1e-9, 0.3, 0.99])),
        prop::option::of(prop::sample::select(vec![0.0, 1e-12, 0.01, 1e9])),
    );
    (grid.clone(), prop::collection::vec(grid, 1..4), 0.0f64..0.4, options).prop_map(
        |(robot, humans, slip, (achievement, discount, strategy, prior, priors, costs, unsure, price))| {
            let mut options = Map::new();
            let mut put = |k: &str, v: Option<Value>| {
                if let Some(v) = v {
                    options.insert(k.into(), v);
                }
            };
            put("achievement", achievement.map(|a| serde_json::json!(a)));
            put("discount", discount.map(|d| serde_json::json!(d)));
            put("strategy", strategy.map(|s| serde_json::json!(s)));
            put("prior", prior);
            put("priors", priors);
            put("costs", costs);
            put("not_sure_rate", unsure.map(|r| serde_json::json!(r)));
            put("question_price", price.map(|p| serde_json::json!(p)));
            serde_json::json!({
                "robot": {"grid": {"rows": robot, "slip": slip}},
                "humans": humans.into_iter().map(|rows| serde_json::json!({"grid": {"rows": rows}})).collect::<Vec<_>>(),
                "options": options,
            })
        },
    )
}

fn exercise(bytes: &[u8]) {
    match parse_session_request(bytes, &implicit_goals_core::SizeLimits::default()) {
        Err(RequestError::Syntax(_)) | Err(RequestError::Invalid(_)) => {}
        Ok((_, problem)) => {
            let budget = Budget {
                product_states: 100_000,
                knowledge_states: 100_000,
                ..Budget::default()
            };
            if let Ok(mut planner) = Planner::analyze(problem, budget, &mut |_, _, _| Ok(())) {
                let mut answers = Vec::new();
                for _ in 0..4 {
                    match planner.step(&answers, None) {
                        Ok(implicit_goals_core::Step::Ask { candidate, .. }) => {
                            let answer =
                                [Answer::Yes, Answer::No, Answer::NotSure][answers.len() % 3];
                            answers.push((candidate, answer))
                        }
                        _ => break,
                    }
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..200)) {
        exercise(&bytes);
    }

    #[test]
    fn arbitrary_json_never_panics(value in json()) {
        exercise(&serde_json::to_vec(&value).unwrap());
    }

    #[test]
    fn nearly_valid_bodies_never_panic(value in near_valid()) {
        exercise(&serde_json::to_vec(&value).unwrap());
    }

    #[test]
    fn random_grids_and_options_never_panic(value in realistic()) {
        exercise(&serde_json::to_vec(&value).unwrap());
    }
}
