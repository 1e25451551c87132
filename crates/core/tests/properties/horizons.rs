//! Long horizons, tiny probabilities and discounts near 1 (docs/method.md,
//! Policies): closed forms against whole sessions, at the edges of what is
//! valid.

use implicit_goals_core::analysis::outcome::PolicyFor;
use implicit_goals_core::strategy::knowledge::Answer;
use implicit_goals_core::{
    Budget, Outcome, PlanError, Planner, SessionRequest, SizeLimits, Step, Task,
};
use proptest::prelude::*;
use serde_json::{json, Value};

/// Runs a session whose true subgoals are every candidate (answered yes),
/// and returns its final policy's value.
fn session_value(request: Value) -> Result<f64, PlanError> {
    session_plan(request).map(|plan| plan.value)
}

/// Runs a session whose true subgoals are every candidate (answered yes),
/// and returns its final policy.
fn session_plan(request: Value) -> Result<PolicyFor, PlanError> {
    let request: SessionRequest = serde_json::from_value(request).expect("a request");
    let task = Task::from_request(&request, &SizeLimits::default()).expect("valid");
    let mut planner = Planner::analyze(task, Budget::default(), &mut |_, _, _| Ok(()))?;
    let mut answers = Vec::new();
    loop {
        match planner.step(&answers, None)? {
            Step::Ask { candidate, .. } => answers.push((candidate, Answer::Yes)),
            Step::Finished(Outcome::Achievable { plan, .. }) => return Ok(plan),
            Step::Finished(other) => panic!("not achievable: {other:?}"),
        }
    }
}

/// A corridor `s0 … s{len}` with the goal at its end: each state can stay,
/// step back or step on (listed in that order, so a first-action tie-break
/// would stay forever).
fn corridor(len: usize, discount: f64) -> Value {
    let id = |i: usize| format!("s{i}");
    let mut transitions = Vec::new();
    for i in 0..len {
        transitions.push(json!({"from": id(i), "action": "stay", "outcomes": {id(i): 1.0}}));
        if i > 0 {
            transitions
                .push(json!({"from": id(i), "action": "back", "outcomes": {id(i - 1): 1.0}}));
        }
        transitions.push(json!({"from": id(i), "action": "on", "outcomes": {id(i + 1): 1.0}}));
    }
    let robot = json!({
        "states": (0..=len).map(id).collect::<Vec<_>>(),
        "start": id(0),
        "goals": [id(len)],
        "transitions": transitions,
    });
    // The human believes in a shortcut, so there are no candidates.
    let shortcut = json!([{"from": id(0), "action": "on", "outcomes": {id(len): 1.0}}]);
    json!({"robot": robot, "humans": [{"transitions": shortcut}], "options": {"discount": discount}})
}

fn discount() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(0.95),
        Just(0.999999),
        Just(1e-6),
        0.5f64..0.9999,
        (1.0 - 1e-6)..(1.0 - 1e-9),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// A goal `len` steps away is worth `γ^len` and is reached, even where
    /// that value underflows to nothing.
    #[test]
    fn long_corridors_are_walked_to_the_goal(len in prop_oneof![1usize..50, 400usize..600, Just(20_000)], discount in discount()) {
        let plan = session_plan(corridor(len, discount)).unwrap();
        let value = plan.value;
        // It walks straight on: surely, in `len` steps, along every state.
        prop_assert_eq!(plan.behaviour.reach_probability, 1.0);
        prop_assert_eq!(plan.behaviour.expected_steps, Some(len as f64));
        prop_assert_eq!(plan.behaviour.route, (0..=len as u32).collect::<Vec<_>>());
        let exact = discount.powi(len as i32);
        prop_assert!((value - exact).abs() <= 1e-9 * exact.max(1e-300) || (value - exact).abs() < 1e-300,
            "len {} discount {}: {} vs {}", len, discount, value, exact);
    }

    /// One state that tries for the goal with probability `p` and otherwise
    /// stays: `V = γp / (1 − γ(1 − p))`, right to 1e-9 for any discount.
    #[test]
    fn self_loops_with_tiny_chances_have_their_closed_form(p in prop_oneof![Just(1e-6), 1e-12f64..1e-3, 0.001f64..1.0], discount in discount()) {
        let robot = json!({
            "states": ["s", "g"], "start": "s", "goals": ["g"],
            "transitions": [{"from": "s", "action": "try", "outcomes": {"g": p, "s": 1.0 - p}}],
        });
        let human = json!({"transitions": [{"from": "s", "action": "try", "outcomes": {"g": 1.0}}]});
        let plan = session_plan(json!({"robot": robot, "humans": [human], "options": {"discount": discount}})).unwrap();
        let value = plan.value;
        // Tries until it succeeds: surely, in 1/p tries on average, and
        // the most probable path succeeds at once (the loop is one stop).
        prop_assert_eq!(plan.behaviour.reach_probability, 1.0);
        let steps = plan.behaviour.expected_steps.unwrap();
        prop_assert!((steps - 1.0 / p).abs() <= 1e-9 / p, "p {}: {} steps", p, steps);
        prop_assert_eq!(plan.behaviour.route, vec![0, 1]);
        let exact = discount * p / ((1.0 - discount) + discount * p);
        prop_assert!((value - exact).abs() < 1e-9, "p {} discount {}: {} vs {}", p, discount, value, exact);
    }
}

/// A grid whose goal is 489 cells away along a one-row corridor.
#[test]
fn a_far_goal_on_a_grid_gets_a_policy() {
    let width = 490;
    let top = format!("S{}G", ".".repeat(width - 2));
    let request = json!({
        "robot": {"grid": {"rows": [top, "#".repeat(width)]}},
        "humans": [{"grid": {"rows": [top, ".".repeat(width)]}}],
    });
    let plan = session_plan(request).unwrap();
    let value = plan.value;
    assert_eq!(plan.behaviour.reach_probability, 1.0);
    assert_eq!(plan.behaviour.expected_steps, Some(width as f64 - 1.0));
    // Row-major ids: the top row is states 0..width.
    assert_eq!(plan.behaviour.route, (0..width as u32).collect::<Vec<_>>());
    let exact = 0.95f64.powi(width as i32 - 1);
    assert!((value - exact).abs() < 1e-9 * exact, "{value} vs {exact}");
}

/// A 1e-13 chance of the goal next to a self-loop: both values
/// are below an absolute tie, yet only trying ever reaches the goal.
#[test]
fn a_tiny_chance_beats_a_loop() {
    let robot = json!({
        "states": ["s", "g", "d"], "start": "s", "goals": ["g"],
        "transitions": [
            {"from": "s", "action": "loop", "outcomes": {"s": 1.0}},
            {"from": "s", "action": "try", "outcomes": {"g": 1e-13, "d": 0.9999999999999}},
        ],
    });
    let human = json!({"transitions": [{"from": "s", "action": "try", "outcomes": {"g": 1.0}}]});
    let plan = session_plan(json!({"robot": robot, "humans": [human]})).unwrap();
    assert!((plan.value - 0.95e-13).abs() < 1e-22, "{}", plan.value);
    // A tiny chance of success, in one step when it comes.
    assert!((plan.behaviour.reach_probability - 1e-13).abs() < 1e-25);
    assert_eq!(plan.behaviour.expected_steps, Some(1.0));
    assert_eq!(plan.behaviour.route, vec![0, 1]);
}

/// A discount of 0.999999 and a one-in-a-million chance per try.
#[test]
fn a_discount_near_one_is_not_cut_short() {
    let robot = json!({
        "states": ["s", "g"], "start": "s", "goals": ["g"],
        "transitions": [{"from": "s", "action": "try", "outcomes": {"g": 1e-6, "s": 0.999999}}],
    });
    let human = json!({"transitions": [{"from": "s", "action": "try", "outcomes": {"g": 1.0}}]});
    let value = session_value(
        json!({"robot": robot, "humans": [human], "options": {"discount": 0.999999}}),
    )
    .unwrap();
    assert!((value - 0.49999975).abs() < 1e-9, "{value}");
}
