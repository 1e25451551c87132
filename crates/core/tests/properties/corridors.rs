//! Long corridors with chokepoints: a 3-row grid whose human model walls
//! off the top and bottom rows at two columns, so the middle cells around
//! them are candidates and the policy is an ordered one over a chain of
//! seven layers of the whole corridor. Closed forms at 20,000 and 100,000
//! columns.

use implicit_goals_core::analysis::outcome::PolicyFor;
use implicit_goals_core::strategy::knowledge::Answer;
use implicit_goals_core::{Budget, Outcome, Planner, SessionRequest, SizeLimits, Step, Task};
use serde_json::{json, Value};

/// A discount that leaves a value far from underflow 100,000 steps away.
const DISCOUNT: f64 = 0.9999;

/// Rows of a 3-row corridor, start and goal at the ends of the middle row,
/// walls above and below the middle row at `chokepoints` (columns).
fn rows(columns: usize, chokepoints: &[usize]) -> Vec<String> {
    let mut rows = vec![vec!['.'; columns]; 3];
    rows[1][0] = 'S';
    rows[1][columns - 1] = 'G';
    for &c in chokepoints {
        rows[0][c] = '#';
        rows[2][c] = '#';
    }
    rows.into_iter().map(String::from_iter).collect()
}

/// The chokepoints: at a third and two thirds of the way.
fn chokepoints(columns: usize) -> [usize; 2] {
    [columns / 3, 2 * columns / 3]
}

/// The robot's open corridor with `slip`, and one human model with the two
/// chokepoints (or none).
fn corridor(columns: usize, slip: f64, with_chokepoints: bool) -> Value {
    let walls: &[usize] = if with_chokepoints {
        &chokepoints(columns)
    } else {
        &[]
    };
    json!({
        "robot": {"grid": {"rows": rows(columns, &[]), "slip": slip}},
        "humans": [{"grid": {"rows": rows(columns, walls)}}],
        "options": {"discount": DISCOUNT},
    })
}

/// The analysis's candidates and the policy of a user who wants them all.
fn plan(request: Value) -> (Vec<u32>, PolicyFor) {
    let request: SessionRequest = serde_json::from_value(request).expect("a request");
    let task = Task::from_request(&request, &SizeLimits::default()).expect("valid");
    let mut planner = Planner::analyze(task, Budget::default(), &mut |_, _, _| Ok(())).unwrap();
    let candidates = planner.analysis().candidates.clone();
    let mut answers = Vec::new();
    loop {
        match planner.step(&answers, None).unwrap() {
            Step::Ask { candidate, .. } => answers.push((candidate, Answer::Yes)),
            Step::Finished(Outcome::Achievable { plan, .. }) => return (candidates, plan),
            Step::Finished(other) => panic!("not achievable: {other:?}"),
        }
    }
}

/// The middle row's state (row-major ids).
fn middle(columns: usize, column: usize) -> u32 {
    (columns + column) as u32
}

/// The cells just before, on and just after each chokepoint.
fn expected_candidates(columns: usize) -> Vec<u32> {
    chokepoints(columns)
        .iter()
        .flat_map(|&c| [c - 1, c, c + 1])
        .map(|c| middle(columns, c))
        .collect()
}

/// Without slip the policy walks the middle row: `γ^(columns − 1)`, surely,
/// in `columns − 1` steps, through every candidate in column order.
fn walks_straight(columns: usize) {
    let (candidates, plan) = plan(corridor(columns, 0.0, true));
    assert_eq!(candidates, expected_candidates(columns));
    assert_eq!(plan.subgoals, candidates);
    if let Some(order) = &plan.order {
        assert_eq!(order, &candidates);
    }
    let steps = columns - 1;
    assert_eq!(plan.behaviour.reach_probability, 1.0);
    assert_eq!(plan.behaviour.expected_steps, Some(steps as f64));
    let route: Vec<u32> = (0..columns).map(|c| middle(columns, c)).collect();
    assert_eq!(plan.behaviour.route, route);
    let exact = DISCOUNT.powi(steps as i32);
    assert!(
        (plan.value - exact).abs() <= 1e-9 * exact,
        "{columns} columns: {} vs {exact}",
        plan.value
    );
}

#[test]
fn a_corridor_of_20000_columns_is_walked_straight() {
    walks_straight(20_000);
}

#[test]
fn a_corridor_of_100000_columns_is_walked_straight() {
    walks_straight(100_000);
}

/// With slip, at the default discount (values underflow far from the
/// goal, as they do on every long corridor), a policy that must pass the
/// chokepoints' middle cells is worth at most the open corridor's best, and
/// both still reach the goal surely, taking longer than the straight walk.
#[test]
fn slip_in_a_corridor_of_20000_columns_still_reaches_the_goal() {
    let columns = 20_000;
    let slipping = |with_chokepoints| {
        let mut request = corridor(columns, 0.1, with_chokepoints);
        request["options"] = json!({});
        plan(request)
    };
    let (candidates, with) = slipping(true);
    assert_eq!(candidates, expected_candidates(columns));
    assert_eq!(with.order.as_ref(), Some(&candidates));
    let (none, open) = slipping(false);
    assert!(none.is_empty());
    assert!(with.value <= open.value, "{} vs {}", with.value, open.value);
    for plan in [&with, &open] {
        assert_eq!(plan.behaviour.reach_probability, 1.0);
        let steps = plan.behaviour.expected_steps.unwrap();
        assert!(steps > (columns - 1) as f64, "{steps}");
        assert_eq!(plan.behaviour.route.first(), Some(&middle(columns, 0)));
        assert_eq!(
            plan.behaviour.route.last(),
            Some(&middle(columns, columns - 1))
        );
    }
}

/// A fair random walk on `s0 … s{len}`, the goal at `s0`, the start at the
/// reflecting end `s{len}` (which stays with probability ½): the expected
/// steps to the goal are `len · (len + 1)`, in one component of `len`
/// states whose solve must not stop short of it.
#[test]
fn a_random_walk_of_20000_states_takes_its_closed_form_steps() {
    let len = 20_000usize;
    let id = |i: usize| format!("s{i}");
    let transitions: Vec<Value> = (1..=len)
        .map(|i| {
            let right = id((i + 1).min(len));
            json!({"from": id(i), "action": "walk", "outcomes": {id(i - 1): 0.5, right: 0.5}})
        })
        .collect();
    let robot = json!({
        "states": (0..=len).map(id).collect::<Vec<_>>(),
        "start": id(len),
        "goals": [id(0)],
        "transitions": transitions,
    });
    // The human believes in a shortcut, so there are no candidates.
    let shortcut = json!([{"from": id(len), "action": "walk", "outcomes": {id(0): 1.0}}]);
    let (candidates, plan) = plan(json!({"robot": robot, "humans": [{"transitions": shortcut}]}));
    assert!(candidates.is_empty());
    assert_eq!(plan.behaviour.reach_probability, 1.0);
    let exact = (len * (len + 1)) as f64;
    let steps = plan.behaviour.expected_steps.unwrap();
    assert!((steps - exact).abs() <= 1e-6 * exact, "{steps} vs {exact}");
}
