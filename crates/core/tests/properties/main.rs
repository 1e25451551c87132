//! The planning core against slow, obviously-correct implementations on
//! random small models (`brute`), long horizons (`horizons`) and long
//! corridors with chokepoints (`corridors`). Request parsing and validation
//! errors are tested with the service (`tests/input`). The random models and
//! the properties over the planner that use them share this file; each
//! slow implementation with machinery of its own has a module.

mod bottleneck_pass;
mod brute;
mod corridors;
mod horizons;
mod learning;
mod petgraph_bottlenecks;

use std::collections::HashMap;

use implicit_goals_core::achievability::Oracle;
use implicit_goals_core::analysis::warnings::{LookaheadReason, Warning};
use implicit_goals_core::input::{ModelInput, OptionsInput, Outcomes, StateInput, TransitionInput};
use implicit_goals_core::product::{Memory, Rule};
use implicit_goals_core::sets::CandidateSet;
use implicit_goals_core::strategy::knowledge::{Answer, Knowledge};
use implicit_goals_core::strategy::{no_values, Tier};
use implicit_goals_core::{
    Achievement, Budget, Outcome, Planner, SessionRequest, Step, StrategyKind, Task,
};

fn bits(mask: u64) -> CandidateSet {
    CandidateSet::from_bits(mask)
}
use proptest::prelude::*;

use brute::{
    exhaustive, ordered_policy_behaviour, ordered_policy_value, policy_behaviour, policy_value,
    BruteBehaviour, BruteStrategy, Tiny,
};

fn tiny_model(n: usize, goal: Vec<bool>) -> impl Strategy<Value = Tiny> {
    // Outcome weights; a weight of 1e-9 makes a tiny probability.
    let weight = prop_oneof![4 => 1.0f64..4.0, 1 => Just(1e-9)];
    let action = prop::collection::vec((0..n, weight), 1..3);
    prop::collection::vec(prop::collection::vec(action, 0..3), n).prop_map(move |raw| {
        let actions = raw
            .into_iter()
            .enumerate()
            .map(|(s, acts)| {
                if goal[s] {
                    return Vec::new();
                }
                acts.into_iter()
                    .map(|outs| {
                        let mut merged: Vec<(usize, f64)> = Vec::new();
                        for (t, w) in outs {
                            match merged.iter_mut().find(|(x, _)| *x == t) {
                                Some((_, mw)) => *mw += w,
                                None => merged.push((t, w)),
                            }
                        }
                        let total: f64 = merged.iter().map(|(_, w)| w).sum();
                        merged.into_iter().map(|(t, w)| (t, w / total)).collect()
                    })
                    .collect()
            })
            .collect();
        Tiny {
            n,
            start: 0,
            goal: goal.clone(),
            actions,
        }
    })
}

/// A robot model and 1..=3 human models over 3..=6 states, every model
/// reaching a goal.
fn instance() -> impl Strategy<Value = (Tiny, Vec<Tiny>)> {
    (3usize..=6, any::<bool>())
        .prop_flat_map(|(n, two_goals)| {
            let mut goal = vec![false; n];
            goal[n - 1] = true;
            if two_goals && n > 3 {
                goal[n - 2] = true;
            }
            (
                tiny_model(n, goal.clone()),
                prop::collection::vec(tiny_model(n, goal), 1..=3),
            )
        })
        .prop_filter("every model reaches a goal", |(robot, humans)| {
            robot.goal_reachable_avoiding(None)
                && humans.iter().all(|h| h.goal_reachable_avoiding(None))
        })
}

/// A robot model over 5..=6 states and 1..=3 human models that are each
/// one path from the start to the goal through a few of the states between:
/// every state a path passes is a bottleneck of it, so there are several
/// candidates, which the robot may or may not pass together.
fn chain_instance() -> impl Strategy<Value = (Tiny, Vec<Tiny>)> {
    (5usize..=6)
        .prop_flat_map(|n| {
            let mut goal = vec![false; n];
            goal[n - 1] = true;
            let path = prop::collection::vec(1..n - 1, 1..4);
            (
                tiny_model(n, goal.clone()),
                prop::collection::vec(path, 1..=3),
                Just(goal),
            )
        })
        .prop_map(|(robot, paths, goal)| {
            let humans = paths.iter().map(|path| chain(&goal, path)).collect();
            (robot, humans)
        })
        .prop_filter("the robot reaches the goal", |(robot, _)| {
            robot.goal_reachable_avoiding(None)
        })
}

/// The model that walks from the start through `visits` (first visits, in
/// order) to the goal, the last state.
fn chain(goal: &[bool], visits: &[usize]) -> Tiny {
    let n = goal.len();
    let mut order = vec![0];
    for &v in visits {
        if !order.contains(&v) {
            order.push(v);
        }
    }
    order.push(n - 1);
    let mut actions = vec![Vec::new(); n];
    for step in order.windows(2) {
        actions[step[0]] = vec![vec![(step[1], 1.0)]];
    }
    Tiny {
        n,
        start: 0,
        goal: goal.to_vec(),
        actions,
    }
}

fn id(s: usize) -> String {
    format!("s{s}")
}

fn transitions(model: &Tiny) -> Vec<TransitionInput> {
    let mut result = Vec::new();
    for s in 0..model.n {
        for (a, outs) in model.actions[s].iter().enumerate() {
            result.push(TransitionInput {
                from: id(s),
                action: format!("a{a}"),
                outcomes: Outcomes(outs.iter().map(|&(t, p)| (id(t), p)).collect()),
            });
        }
    }
    result
}

fn request(robot: &Tiny, humans: &[Tiny], options: OptionsInput) -> SessionRequest {
    SessionRequest {
        robot: ModelInput {
            states: Some((0..robot.n).map(|s| StateInput::Id(id(s))).collect()),
            start: Some(id(robot.start)),
            goals: Some((0..robot.n).filter(|&s| robot.goal[s]).map(id).collect()),
            transitions: Some(transitions(robot)),
            ..ModelInput::default()
        },
        humans: humans
            .iter()
            .map(|h| ModelInput {
                transitions: Some(transitions(h)),
                ..ModelInput::default()
            })
            .collect(),
        options: Some(options),
    }
}

/// The validated task; `None` only where almost-sure mode rejects the
/// robot model (no goal reached with probability 1), which the tests skip.
fn task(robot: &Tiny, humans: &[Tiny], mode: Achievement) -> Option<Task> {
    let options = OptionsInput {
        achievement: Some(mode),
        ..OptionsInput::default()
    };
    match Task::from_request(
        &request(robot, humans, options),
        &implicit_goals_core::SizeLimits::default(),
    ) {
        Ok(task) => Some(task),
        Err(errors) => {
            assert_eq!(mode, Achievement::AlmostSure, "{errors:?}");
            assert_eq!(errors[0].pointer, "/robot");
            None
        }
    }
}

macro_rules! valid_task {
    ($robot:expr, $humans:expr, $mode:expr) => {{
        let task = task($robot, $humans, $mode);
        prop_assume!(task.is_some());
        task.unwrap()
    }};
}

/// Discounts across (0, 1), their edges included.
fn discount_strategy() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => Just(0.95),
        1 => Just(1e-6),
        1 => Just(0.999999),
        2 => 0.001f64..0.999,
    ]
}

/// How close values must be: docs/method.md promises 1e-9; the reference's own linear
/// solve loses a little at discounts near 1.
const VALUE_TOLERANCE: f64 = 1e-8;

fn mode_strategy() -> impl Strategy<Value = Achievement> {
    prop_oneof![Just(Achievement::Possible), Just(Achievement::AlmostSure)]
}

fn members(mask: u64, candidates: &[u32]) -> Vec<usize> {
    (0..candidates.len())
        .filter(|&i| mask & (1 << i) != 0)
        .map(|i| candidates[i] as usize)
        .collect()
}

/// The visited set of an exact policy's rule, as a mask.
fn visited_bits(rule: &Rule) -> u64 {
    match rule.memory {
        Memory::Visited(set) => set.bits(),
        Memory::Progress(_) => panic!("an exact policy's rule remembers a visited set"),
    }
}

/// The progress of an ordered policy's rule.
fn progress(rule: &Rule) -> usize {
    match rule.memory {
        Memory::Progress(i) => i as usize,
        Memory::Visited(_) => panic!("an ordered policy's rule remembers its progress"),
    }
}

const MAX_POLICIES: u64 = 20_000;

/// The core's behaviour of a policy against the brute-force one.
fn assert_behaves(
    ours: &implicit_goals_core::behaviour::Behaviour,
    truth: &BruteBehaviour,
    mode: Achievement,
) -> Result<(), TestCaseError> {
    // Both are linear solves: a cycle left with chance 1e-9 costs either
    // up to 1e-7 of its digits.
    prop_assert!(
        (ours.reach_probability - truth.reach).abs() < 1e-6,
        "reach {} vs {}",
        ours.reach_probability,
        truth.reach
    );
    prop_assert!(
        ours.reach_probability > 0.0,
        "a checked policy reaches Good"
    );
    if mode == Achievement::AlmostSure {
        prop_assert_eq!(ours.reach_probability, 1.0);
    }
    let (Some(steps), Some(expected)) = (ours.expected_steps, truth.steps) else {
        return Err(TestCaseError::fail(format!(
            "steps {:?} vs {:?}",
            ours.expected_steps, truth.steps
        )));
    };
    // Past 1e12 expected steps a cycle is left with a chance below what a
    // double resolves next to 1, and no linear solve keeps its digits.
    if !(expected.is_finite() && expected > 0.0 && expected < 1e12) {
        return Ok(());
    }
    prop_assert!(
        (steps - expected).abs() <= 1e-5 * expected.max(1.0),
        "steps {} vs {}",
        steps,
        expected
    );
    let route: Vec<usize> = ours.route.iter().map(|&s| s as usize).collect();
    prop_assert_eq!(route, truth.route.clone());
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    /// Candidates are exactly the states whose removal disconnects the start
    /// from every goal in some human model, minus start and goals, with the
    /// right `bottleneck_in`.
    #[test]
    fn candidates_are_the_brute_force_bottlenecks((robot, humans) in instance()) {
        let mut planner = Planner::analyze(valid_task!(&robot, &humans, Achievement::Possible), Budget::default(), &mut |_, _, _| Ok(())).unwrap();
        let _ = planner.step(&[], None).unwrap();
        let analysis = planner.analysis();
        let mut expected: HashMap<usize, Vec<usize>> = HashMap::new();
        for (i, h) in humans.iter().enumerate() {
            for b in h.bottlenecks() {
                if b != h.start && !h.goal[b] {
                    expected.entry(b).or_default().push(i);
                }
            }
        }
        let mut expected: Vec<(usize, Vec<usize>)> = expected.into_iter().collect();
        expected.sort();
        let got: Vec<(usize, Vec<usize>)> = analysis
            .candidates
            .iter()
            .zip(&analysis.bottleneck_in)
            .map(|(&s, m)| (s as usize, m.clone()))
            .collect();
        prop_assert_eq!(got, expected);
    }

    /// Achievability and values agree with an exhaustive search over every
    /// memoryless policy of the product, and returned policies are valid and
    /// worth what they claim.
    #[test]
    fn achievability_matches_exhaustive_search((robot, humans) in instance(), mode in mode_strategy(), discount in discount_strategy()) {
        let task = valid_task!(&robot, &humans, mode);
        let states: Vec<u32> = (0..robot.n as u32).filter(|&s| s != 0 && !robot.goal[s as usize]).collect();
        let mut oracle = Oracle::new(&task.robot, &states, mode, discount, 1_000_000);
        for mask in 0u64..(1 << states.len()) {
            let set = members(mask, &states);
            let Some(truth) = exhaustive(&robot, &set, mode == Achievement::AlmostSure, discount, MAX_POLICIES) else { continue };
            prop_assert_eq!(oracle.achievable(bits(mask)).unwrap(), truth.achievable, "set {:?}", set);
            prop_assert_eq!(oracle.product_achievable(bits(mask), false).unwrap(), truth.achievable);
            prop_assert_eq!(oracle.product_achievable(bits(mask), true).unwrap(), truth.achievable);
            if let Some(unpruned) = oracle.unpruned_value(bits(mask)).unwrap() {
                prop_assert!((unpruned - truth.value).abs() < VALUE_TOLERANCE);
            }
            let solution = oracle.solve(bits(mask)).unwrap();
            prop_assert_eq!(solution.is_some(), truth.achievable);
            if let Some(solution) = solution {
                prop_assert!((solution.value - truth.value).abs() < VALUE_TOLERANCE, "value {} vs {}", solution.value, truth.value);
                let rules: HashMap<(usize, Vec<usize>), usize> = solution.rules.iter().map(|r| {
                    let visited = members(visited_bits(r), &states);
                    let first = task.robot.actions(r.state).start;
                    ((r.state as usize, visited), r.action as usize - first)
                }).collect();
                let achieved = policy_value(&robot, &set, &rules, discount);
                prop_assert!((achieved - solution.value).abs() < VALUE_TOLERANCE, "policy worth {} claims {}", achieved, solution.value);
            }
        }
    }

    /// Ordered policies (past the product budget, docs/method.md): an order found only for
    /// achievable sets, always found under the chain test, never worth more
    /// than the optimum, worth what it claims on its own chain, and passing
    /// the independent check.
    #[test]
    fn ordered_policies_are_checked_lower_bounds((robot, humans) in instance(), mode in mode_strategy(), discount in discount_strategy()) {
        use implicit_goals_core::policy_check::check_policy;
        let task = valid_task!(&robot, &humans, mode);
        let states: Vec<u32> = (0..robot.n as u32).filter(|&s| s != 0 && !robot.goal[s as usize]).collect();
        let oracle = Oracle::new(&task.robot, &states, mode, discount, 1_000_000);
        let mut bit_of_state = vec![0u64; robot.n];
        for (i, &s) in states.iter().enumerate() {
            bit_of_state[s as usize] = 1 << i;
        }
        for mask in 0u64..(1 << states.len()) {
            let set = members(mask, &states);
            let Some(truth) = exhaustive(&robot, &set, mode == Achievement::AlmostSure, discount, MAX_POLICIES) else { continue };
            let ordered = oracle.solve_ordered(bits(mask)).unwrap();
            if !truth.achievable {
                prop_assert!(ordered.is_none(), "an order for the unachievable {:?}", set);
                continue;
            }
            if mode == Achievement::Possible && oracle.uses_chain_test() {
                prop_assert!(ordered.is_some(), "no order for {:?} under the chain test", set);
            }
            let Some(solution) = ordered else { continue };
            let order = solution.order.clone().expect("an ordered policy names its order");
            let mut sorted = order.clone();
            sorted.sort_unstable();
            prop_assert_eq!(sorted.iter().map(|&s| s as usize).collect::<Vec<_>>(), set.clone());
            prop_assert!(solution.value <= truth.value + VALUE_TOLERANCE, "ordered {} above optimal {}", solution.value, truth.value);
            check_policy(&task.robot, &bit_of_state, mask, Some(&order), mode, &solution.rules).unwrap();
            let rules: HashMap<(usize, usize), usize> = solution.rules.iter().map(|r| {
                let first = task.robot.actions(r.state).start;
                ((r.state as usize, progress(r)), r.action as usize - first)
            }).collect();
            let order: Vec<usize> = order.iter().map(|&s| s as usize).collect();
            let achieved = ordered_policy_value(&robot, &order, &rules, discount).expect("a complete ordered policy");
            prop_assert!((achieved - solution.value).abs() < VALUE_TOLERANCE, "ordered policy worth {} claims {}", achieved, solution.value);
        }
    }

    /// Every returned policy, exact or ordered, behaves as its own chain
    /// says: the chance of reaching `Good`, the expected steps given that,
    /// and the most probable route, against a dense solve and an
    /// enumeration of simple paths.
    #[test]
    fn policies_behave_as_their_chains_say((robot, humans) in instance(), mode in mode_strategy(), discount in discount_strategy()) {
        let task = valid_task!(&robot, &humans, mode);
        let states: Vec<u32> = (0..robot.n as u32).filter(|&s| s != 0 && !robot.goal[s as usize]).collect();
        let oracle = Oracle::new(&task.robot, &states, mode, discount, 1_000_000);
        let local = |r: &Rule| r.action as usize - task.robot.actions(r.state).start;
        for mask in 0u64..(1 << states.len()) {
            let set = members(mask, &states);
            if let Some(solution) = oracle.solve(bits(mask)).unwrap() {
                let rules: HashMap<(usize, Vec<usize>), usize> = solution.rules.iter()
                    .map(|r| ((r.state as usize, members(visited_bits(r), &states)), local(r)))
                    .collect();
                let truth = policy_behaviour(&robot, &set, &rules);
                assert_behaves(&oracle.behaviour(bits(mask), &solution), &truth, mode)?;
            }
            if let Some(solution) = oracle.solve_ordered(bits(mask)).unwrap() {
                let order: Vec<usize> = solution.order.iter().flatten().map(|&s| s as usize).collect();
                let rules: HashMap<(usize, usize), usize> = solution.rules.iter()
                    .map(|r| ((r.state as usize, progress(r)), local(r)))
                    .collect();
                let truth = ordered_policy_behaviour(&robot, &order, &rules);
                assert_behaves(&oracle.behaviour(bits(mask), &solution), &truth, mode)?;
            }
        }
    }

    /// Validation's almost-sure test on the model itself agrees with the
    /// product model's for the empty set and with the exhaustive search.
    #[test]
    fn the_almost_sure_region_agrees_with_the_product((robot, humans) in instance()) {
        use implicit_goals_core::regions::reaches_goal_almost_surely;
        let task = valid_task!(&robot, &humans, Achievement::Possible);
        let mut oracle = Oracle::new(&task.robot, &[], Achievement::AlmostSure, 0.95, 1_000_000);
        let by_product = oracle.achievable(CandidateSet::EMPTY).unwrap();
        prop_assert_eq!(reaches_goal_almost_surely(&task.robot), by_product);
        if let Some(truth) = exhaustive(&robot, &[], true, 0.95, MAX_POLICIES) {
            prop_assert_eq!(by_product, truth.achievable);
        }
    }

    /// Achievability is closed under subsets.
    #[test]
    fn achievability_is_closed_under_subsets((robot, humans) in instance(), mode in mode_strategy()) {
        let task = valid_task!(&robot, &humans, mode);
        let states: Vec<u32> = (0..robot.n as u32).filter(|&s| s != 0 && !robot.goal[s as usize]).collect();
        let mut oracle = Oracle::new(&task.robot, &states, mode, 0.95, 1_000_000);
        for mask in 0u64..(1 << states.len()) {
            if oracle.achievable(bits(mask)).unwrap() {
                let mut sub = mask;
                while sub != 0 {
                    sub = (sub - 1) & mask;
                    prop_assert!(oracle.achievable(bits(sub)).unwrap());
                }
            }
        }
    }

    /// B0 and the maximal sets equal those found by enumerating every subset
    /// with the exhaustive search; expected costs equal a plain recursion
    /// without memo or pruning, and optimal <= query_all.
    #[test]
    fn maximal_sets_and_costs_match_enumeration((robot, humans) in instance(), mode in mode_strategy(), query_all in any::<bool>()) {
        let mut task = valid_task!(&robot, &humans, mode);
        if query_all {
            task.options.strategy = implicit_goals_core::StrategyKind::QueryAll;
        }
        let mut planner = Planner::analyze(task, Budget::default(), &mut |_, _, _| Ok(())).unwrap();
        let analysis = planner.analysis().clone();
        let cands: Vec<usize> = analysis.candidates.iter().map(|&s| s as usize).collect();
        let n = cands.len();
        let mut truth: HashMap<u64, (bool, f64)> = HashMap::new();
        for mask in 0u64..(1 << n) {
            let set: Vec<usize> = (0..n).filter(|&i| mask & (1 << i) != 0).map(|i| cands[i]).collect();
            let Some(e) = exhaustive(&robot, &set, mode == Achievement::AlmostSure, 0.95, MAX_POLICIES) else {
                return Ok(());
            };
            truth.insert(mask, (e.achievable, e.value));
        }
        let b0: u64 = (0..n).filter(|&i| !truth[&(1 << i)].0).fold(0, |m, i| m | (1 << i));
        prop_assert_eq!(analysis.unachievable.bits(), b0);
        let mut maximal: Vec<u64> = truth.iter()
            .filter(|(&m, &(ok, _))| ok && m & b0 == 0)
            .map(|(&m, _)| m)
            .filter(|&m| !(0..n).any(|i| m & (1 << i) == 0 && b0 & (1 << i) == 0 && truth[&(m | (1 << i))].0))
            .collect();
        maximal.sort_by_key(|&m| (0..n).filter(|&i| m & (1 << i) != 0).collect::<Vec<_>>());
        let got: Vec<u64> = analysis.maximal_sets.iter().map(|m| m.members.bits()).collect();
        prop_assert_eq!(&got, &maximal);
        for m in &analysis.maximal_sets {
            prop_assert!((m.value - truth[&m.members.bits()].1).abs() < 1e-6);
        }
        let to_mask = |set: &[usize]| set.iter().fold(0u64, |m, &i| m | (1 << i));
        let achievable = |set: &[usize]| truth[&to_mask(set)].0;
        let value = |set: &[usize]| truth[&to_mask(set)].1;
        let brute = |query_all: bool| BruteStrategy {
            n, cost: vec![1.0; n], prior: vec![0.5; n],
            achievable: &achievable, value: &value, query_all,
        }.solve(&vec![false; n], &vec![false; n]);
        let (optimal_cost, _, optimal_choice) = brute(false);
        let (all_cost, _, all_choice) = brute(true);
        prop_assert!((analysis.expected_cost_query_all - all_cost).abs() < 1e-9);
        prop_assert!(optimal_cost <= all_cost + 1e-9);
        let (strategy_cost, strategy_choice) = if query_all { (all_cost, all_choice) } else { (optimal_cost, optimal_choice) };
        prop_assert!((analysis.expected_cost_strategy - strategy_cost).abs() < 1e-9);
        match planner.step(&[], None).unwrap() {
            Step::Ask { candidate, expected_remaining_cost, .. } => {
                prop_assert_eq!(Some(candidate), strategy_choice);
                prop_assert!((expected_remaining_cost - strategy_cost).abs() < 1e-9);
            }
            Step::Finished(_) => prop_assert_eq!(strategy_choice, None),
        }
    }

    /// Driving a session for any true subgoal set ends in an outcome that
    /// honours it: achievable outcomes contain every true candidate, and
    /// infeasible ones only when the true set is unachievable.
    #[test]
    fn sessions_honour_the_true_subgoals((robot, humans) in instance(), mode in mode_strategy(), truth_bits in any::<u64>(), shuffle in any::<bool>()) {
        let mut planner = Planner::analyze(valid_task!(&robot, &humans, mode), Budget::default(), &mut |_, _, _| Ok(())).unwrap();
        let n = planner.analysis().candidates.len();
        let truth = |i: usize| truth_bits & (1 << i) != 0;
        let mut answers: Vec<(usize, Answer)> = Vec::new();
        if shuffle && n > 0 {
            // Answer the last candidate first, out of the asked order.
            answers.push((n - 1, truth(n - 1).into()));
        }
        let outcome = loop {
            match planner.step(&answers, None).unwrap() {
                Step::Ask { candidate, .. } => {
                    prop_assert!(!answers.iter().any(|(c, _)| *c == candidate), "asked twice");
                    answers.push((candidate, truth(candidate).into()));
                }
                Step::Finished(outcome) => break outcome,
            }
        };
        let true_states: Vec<u32> = (0..n).filter(|&i| truth(i)).map(|i| planner.analysis().candidates[i]).collect();
        match outcome {
            Outcome::Achievable { plan, .. } => {
                for s in &true_states {
                    prop_assert!(plan.subgoals.contains(s));
                }
            }
            Outcome::Infeasible { confirmed, unachievable_core, best_effort } => {
                prop_assert!(unachievable_core.iter().all(|s| confirmed.contains(s)));
                prop_assert!(confirmed.iter().all(|s| true_states.contains(s)));
                prop_assert!(!unachievable_core.is_empty());
                prop_assert!(best_effort.is_some());
            }
        }
    }
}

/// A random downward-closed family of achievable sets over `n` candidates,
/// given by its maximal sets, with a value per set and per-candidate costs
/// and priors (uniform half of the time, where ties abound).
fn set_family() -> impl Strategy<Value = (usize, Vec<u64>, Vec<f64>, Vec<f64>, Vec<f64>)> {
    (1usize..=6).prop_flat_map(|n| {
        let sets = prop::collection::vec(0u64..(1 << n), 1..10);
        let values = prop::collection::vec(0.1f64..1.0, 1 << n);
        let uniform = any::<bool>();
        // Costs within the tie of nothing and priors near 0 and 1 are where
        // tie-breaks and rounding bite.
        let costs = prop::collection::vec(
            prop_oneof![4 => Just(1.0), 2 => Just(2.0), 4 => 0.5f64..3.0, 1 => Just(1e-10), 1 => 1e-12f64..1e-6],
            n,
        );
        let priors = prop::collection::vec(
            prop_oneof![4 => Just(0.5), 4 => 0.05f64..0.95, 1 => 1e-9f64..1e-6, 1 => (1.0 - 1e-6)..(1.0 - 1e-9)],
            n,
        );
        (Just(n), sets, values, uniform, costs, priors).prop_map(
            |(n, sets, values, uniform, costs, priors)| {
                // Keep the inclusion-maximal ones.
                let mut maximal: Vec<u64> = sets.clone();
                maximal.sort_unstable();
                maximal.dedup();
                let maximal: Vec<u64> = maximal
                    .iter()
                    .copied()
                    .filter(|&s| !maximal.iter().any(|&t| t != s && s & !t == 0))
                    .collect();
                if uniform {
                    (n, maximal, values, vec![costs[0]; n], vec![priors[0]; n])
                } else {
                    (n, maximal, values, costs, priors)
                }
            },
        )
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 500, ..ProptestConfig::default() })]

    /// At every knowledge state, both strategies decide as the plain
    /// recursion does: same expected cost, same query (tie-breaks included).
    #[test]
    fn strategy_decisions_match_the_plain_recursion((n, maximal, values, cost, prior) in set_family(), query_all in any::<bool>()) {
        use implicit_goals_core::strategy::queries::{QueryModel, StrategyTooLarge};
        use implicit_goals_core::strategy::{Decision, QuerySolver};
        use implicit_goals_core::StrategyKind;
        let model = QueryModel { num_candidates: n, cost: cost.clone(), prior: prior.clone(), maximal: maximal.iter().map(|&m| bits(m)).collect() };
        let to_mask = |set: &[usize]| set.iter().fold(0u64, |m, &i| m | (1 << i));
        let achievable = |set: &[usize]| { let m = to_mask(set); maximal.iter().any(|&x| m & !x == 0) };
        let value = |set: &[usize]| values[to_mask(set) as usize];
        let brute = BruteStrategy { n, cost, prior, achievable: &achievable, value: &value, query_all };
        let kind = if query_all { StrategyKind::QueryAll } else { StrategyKind::Optimal };
        let mut solver = QuerySolver::independent(kind, Tier::Exact, 1_000_000, &model);
        let mut reduced = QuerySolver::independent(kind, Tier::Reduced, 1_000_000, &model);
        let mut value_of = |set: CandidateSet| -> Result<f64, StrategyTooLarge> { Ok(values[set.bits() as usize]) };
        // Every (K, N) with K and N disjoint.
        for code in 0..3usize.pow(n as u32) {
            let (mut known, mut denied, mut c) = (vec![false; n], vec![false; n], code);
            for i in 0..n {
                match c % 3 { 1 => known[i] = true, 2 => denied[i] = true, _ => {} }
                c /= 3;
            }
            let (cost, _, choice) = brute.solve(&known, &denied);
            let k = (0..n).filter(|&i| known[i]).fold(0u64, |m, i| m | (1 << i));
            let d = (0..n).filter(|&i| denied[i]).fold(0u64, |m, i| m | (1 << i));
            let (k, d) = (bits(k), bits(d));
            match solver.decide(&model, Knowledge::of(k, d), &mut value_of).unwrap() {
                Decision::Ask { candidate, expected_cost, .. } => {
                    prop_assert!((expected_cost - cost).abs() < 1e-9, "cost {} vs {}", expected_cost, cost);
                    prop_assert_eq!(Some(candidate), choice, "at K={:?} N={:?}", k, d);
                    // The reduced search: the same cost, and an optimal question.
                    match reduced.decide(&model, Knowledge::of(k, d), &mut value_of).unwrap() {
                        Decision::Ask { candidate, expected_cost, .. } => {
                            prop_assert!((expected_cost - cost).abs() < 1e-9);
                            let q = candidate;
                            let (mut yes, mut no) = (known.clone(), denied.clone());
                            yes[q] = true;
                            no[q] = true;
                            let p = brute.prior[q];
                            let asked = brute.cost[q] + p * brute.solve(&yes, &denied).0 + (1.0 - p) * brute.solve(&known, &no).0;
                            prop_assert!(asked <= cost + 1e-9, "the reduced search asks a worse question");
                        }
                        other => prop_assert!(false, "reduced decided {:?}", other),
                    }
                }
                Decision::Achievable(set) => {
                    prop_assert_eq!(choice, None);
                    prop_assert_eq!(set, model.all().difference(d));
                    prop_assert!(model.achievable(set));
                }
                Decision::Infeasible => {
                    prop_assert_eq!(choice, None);
                    prop_assert!(!model.achievable(k));
                }
                Decision::LeftOut(kept) => prop_assert!(false, "nothing is left out without \"not sure\": {:?}", kept),
            }
        }
    }
}

/// Rates of "not sure" answers at the edges: none, tiny, middling, and
/// nearly every answer.
fn not_sure_rate() -> impl Strategy<Value = f64> {
    prop_oneof![2 => Just(0.0), 1 => 1e-12f64..1e-6, 2 => 0.05f64..0.6, 1 => 0.9f64..0.999_999]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    /// At every query state `(K, N, S)`, with any rate of "not sure"
    /// answers, every strategy decides as the plain recursion over every
    /// answer does: the same expected cost, the same question (tie-breaks
    /// included), and at a state with nothing left to ask the same kept set
    /// and honour probability.
    #[test]
    fn not_sure_decisions_match_the_plain_recursion((n, maximal, values, cost, prior) in set_family(), rate in not_sure_rate(), query_all in any::<bool>()) {
        use brute::{BruteStep, BruteUnsure, Said};
        use implicit_goals_core::strategy::queries::{QueryModel, StrategyTooLarge};
        use implicit_goals_core::strategy::{Decision, QuerySolver};
        use implicit_goals_core::StrategyKind;
        let model = QueryModel { num_candidates: n, cost: cost.clone(), prior: prior.clone(), maximal: maximal.iter().map(|&m| bits(m)).collect() };
        let to_mask = |set: &[usize]| set.iter().fold(0u64, |m, &i| m | (1 << i));
        let achievable = |set: &[usize]| { let m = to_mask(set); maximal.iter().any(|&x| m & !x == 0) };
        let value = |set: &[usize]| values[to_mask(set) as usize];
        let brute = BruteUnsure { n, cost, prior, rate, achievable: &achievable, value: &value, query_all, memo: Default::default() };
        let kind = if query_all { StrategyKind::QueryAll } else { StrategyKind::Optimal };
        let solvers = [Tier::Exact, Tier::Reduced].map(|tier| QuerySolver::independent(kind, tier, 1_000_000, &model).with_not_sure_rate(rate));
        let mut value_of = |set: CandidateSet| -> Result<f64, StrategyTooLarge> { Ok(values[set.bits() as usize]) };
        for (mut solver, tier) in solvers.into_iter().zip([Tier::Exact, Tier::Reduced]) {
            for code in 0..4usize.pow(n as u32) {
                let (mut said, mut knowledge, mut c) = (vec![Said::Nothing; n], Knowledge::NONE, code);
                for (i, s) in said.iter_mut().enumerate() {
                    let answer = match c % 4 { 1 => Some(Answer::Yes), 2 => Some(Answer::No), 3 => Some(Answer::NotSure), _ => None };
                    if let Some(answer) = answer {
                        knowledge = knowledge.with(i, answer);
                        *s = [Said::Yes, Said::No, Said::NotSure][c % 4 - 1];
                    }
                    c /= 4;
                }
                let (cost, _, step) = brute.solve(&said);
                let decided = solver.decide(&model, knowledge, &mut value_of).unwrap();
                let as_set = |v: &[usize]| bits(to_mask(v));
                match (decided, step) {
                    (Decision::Ask { candidate, expected_cost, .. }, BruteStep::Ask(q)) => {
                        prop_assert!((expected_cost - cost).abs() < 1e-9, "cost {} vs {} at {:?}", expected_cost, cost, said);
                        // The reduced tier's ties may fall otherwise where it
                        // runs, without "not sure" answers possible or given.
                        let reduced = tier == Tier::Reduced && rate == 0.0 && knowledge.unsure.is_empty();
                        if !reduced || query_all {
                            prop_assert_eq!(candidate, q, "at {:?}", said);
                        }
                    }
                    (Decision::Achievable(set), BruteStep::Achievable(brute)) => prop_assert_eq!(set, as_set(&brute)),
                    (Decision::Infeasible, BruteStep::Infeasible) => {}
                    (Decision::LeftOut(kept), BruteStep::LeftOut { kept: brute, honour }) => {
                        prop_assert_eq!(kept.set, as_set(&brute), "at {:?}", said);
                        prop_assert!((kept.honour_probability - honour).abs() < 1e-12);
                    }
                    (decided, brute) => prop_assert!(false, "{:?} where the recursion gives {:?} at {:?}", decided, brute, said),
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// Whole sessions with "not sure" planned for and given: at every
    /// answer list, the planner's step is the recursion over every answer
    /// on the values of the exhaustive product search (the question and
    /// its expected cost; the outcome, its kept set and its honour
    /// probability), and the analysis's expected costs are its costs.
    #[test]
    fn sessions_with_not_sure_answers_follow_the_recursion_on_the_product((robot, humans) in chain_instance(), rate in not_sure_rate()) {
        use brute::{BruteStep, BruteUnsure, Said};
        let mut task = valid_task!(&robot, &humans, Achievement::Possible);
        task.options.not_sure_rate = rate;
        let mut planner = Planner::analyze(task, Budget::default(), &mut |_, _, _| Ok(())).unwrap();
        let analysis = planner.analysis().clone();
        let cands: Vec<usize> = analysis.candidates.iter().map(|&s| s as usize).collect();
        let n = cands.len();
        let Some(truth) = product_truth(&robot, &cands) else { return Ok(()) };
        let to_mask = |set: &[usize]| set.iter().fold(0u64, |m, &i| m | (1 << i));
        let achievable = |set: &[usize]| truth[&to_mask(set)].0;
        let value = |set: &[usize]| truth[&to_mask(set)].1;
        let brute = |query_all| BruteUnsure {
            n, cost: vec![1.0; n], prior: vec![0.5; n], rate,
            achievable: &achievable, value: &value, query_all, memo: Default::default(),
        };
        let (optimal, all) = (brute(false), brute(true));
        let start = vec![Said::Nothing; n];
        prop_assert!((analysis.expected_cost_strategy - optimal.solve(&start).0).abs() < 1e-9);
        prop_assert!((analysis.expected_cost_query_all - all.solve(&start).0).abs() < 1e-9);
        for code in 0..4usize.pow(n as u32) {
            let (mut said, mut answers, mut c) = (vec![Said::Nothing; n], Vec::new(), code);
            for (i, s) in said.iter_mut().enumerate() {
                if c % 4 != 0 {
                    answers.push((i, [Answer::Yes, Answer::No, Answer::NotSure][c % 4 - 1]));
                    *s = [Said::Yes, Said::No, Said::NotSure][c % 4 - 1];
                }
                c /= 4;
            }
            let (cost, _, expected) = optimal.solve(&said);
            let states = |members: &[usize]| members.iter().map(|&i| cands[i] as u32).collect::<Vec<u32>>();
            match (planner.step(&answers, None).unwrap(), expected) {
                (Step::Ask { candidate, expected_remaining_cost, .. }, BruteStep::Ask(q)) => {
                    prop_assert_eq!(candidate, q, "at {:?}", said);
                    prop_assert!((expected_remaining_cost - cost).abs() < 1e-9);
                }
                (Step::Finished(Outcome::Achievable { plan, left_out, honour_probability }), BruteStep::Achievable(set)) => {
                    prop_assert_eq!(plan.subgoals, states(&set));
                    prop_assert!(left_out.is_empty() && honour_probability == 1.0);
                }
                (Step::Finished(Outcome::Achievable { plan, left_out, honour_probability }), BruteStep::LeftOut { kept, honour }) => {
                    prop_assert_eq!(&plan.subgoals, &states(&kept), "at {:?}", said);
                    let unsure: Vec<usize> = (0..n).filter(|&i| said[i] == Said::NotSure && !kept.contains(&i)).collect();
                    prop_assert_eq!(left_out, states(&unsure));
                    prop_assert!((honour_probability - honour).abs() < 1e-12);
                    prop_assert!((plan.value - value(&kept)).abs() < 1e-6);
                }
                (Step::Finished(Outcome::Infeasible { .. }), BruteStep::Infeasible) => {}
                (step, expected) => prop_assert!(false, "{:?} where the recursion gives {:?} at {:?}", step, expected, said),
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    /// Where the chain test replaces the product model, it agrees with the
    /// product on every candidate subset.
    #[test]
    fn the_chain_test_agrees_with_the_product((robot, humans) in instance()) {
        let task = valid_task!(&robot, &humans, Achievement::Possible);
        let states: Vec<u32> = (0..robot.n as u32).filter(|&s| s != 0 && !robot.goal[s as usize]).collect();
        let mut oracle = Oracle::new(&task.robot, &states, Achievement::Possible, 0.95, 1_000_000);
        if oracle.uses_chain_test() {
            for mask in 0u64..(1 << states.len()) {
                prop_assert_eq!(oracle.achievable(bits(mask)).unwrap(), oracle.product_achievable(bits(mask), true).unwrap(), "mask {:b}", mask);
            }
        }
    }
}

/// Random grids with slip, doors and puddles: the chain test applies (no
/// door forces the goal) and agrees with the product on every subset of up
/// to 10 candidates.
#[test]
fn the_chain_test_agrees_with_the_product_on_grids() {
    use implicit_goals_core::input::GridInput;
    use proptest::strategy::ValueTree;
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let cells = prop::sample::select(vec!['.', '.', '.', '.', '#', '~', '>', 'v', '<', '^']);
    let grid = prop::collection::vec(cells, 16);
    let mut exercised = 0;
    for _ in 0..200 {
        let tree = grid.new_tree(&mut runner).unwrap();
        let mut cells = tree.current();
        cells[0] = 'S';
        cells[15] = 'G';
        let rows: Vec<String> = cells.chunks(4).map(|r| r.iter().collect()).collect();
        let model = ModelInput {
            grid: Some(GridInput {
                rows,
                slip: Some(0.2),
                puddle_slip: None,
            }),
            ..ModelInput::default()
        };
        let request = SessionRequest {
            robot: model.clone(),
            humans: vec![model],
            options: None,
        };
        let Ok(task) = Task::from_request(&request, &implicit_goals_core::SizeLimits::default())
        else {
            continue;
        };
        let states: Vec<u32> = (1..15)
            .filter(|&s| !task.robot.actions(s).is_empty())
            .take(10)
            .collect();
        let mut oracle = Oracle::new(
            &task.robot,
            &states,
            Achievement::Possible,
            0.95,
            10_000_000,
        );
        if !oracle.uses_chain_test() {
            continue;
        }
        exercised += 1;
        for mask in 0u64..(1 << states.len()) {
            assert_eq!(
                oracle.achievable(bits(mask)).unwrap(),
                oracle.product_achievable(bits(mask), true).unwrap(),
                "{:?} mask {mask:b}",
                request.robot.grid.as_ref().unwrap().rows
            );
        }
    }
    assert!(
        exercised > 50,
        "only {exercised} grids exercised the chain test"
    );
}

/// The task of `examples/grid`.
fn grid_example() -> implicit_goals_core::Task {
    let robot: serde_json::Value =
        serde_json::from_str(include_str!("../../../../examples/grid/robot.json")).unwrap();
    let humans: serde_json::Value =
        serde_json::from_str(include_str!("../../../../examples/grid/humans.json")).unwrap();
    let request: SessionRequest =
        serde_json::from_value(serde_json::json!({"robot": robot, "humans": humans})).unwrap();
    Task::from_request(&request, &implicit_goals_core::SizeLimits::default()).unwrap()
}

/// A deadline in the past stops the first product computation with a
/// time-budget error instead of running on.
#[test]
fn a_passed_deadline_stops_product_computations() {
    use implicit_goals_core::PlanError;
    let task = grid_example();
    let past = std::time::Instant::now();
    std::thread::sleep(std::time::Duration::from_millis(2));
    let budget = Budget {
        deadline: Some(past),
        ..Budget::default()
    };
    match Planner::analyze(task.clone(), budget, &mut |_, _, _| Ok(())) {
        Err(PlanError::Stopped(stopped)) => assert!(stopped.0.contains("time budget"), "{stopped}"),
        Err(other) => panic!("unexpected error {other}"),
        Ok(_) => panic!("the analysis ignored its deadline"),
    }
    // Without a deadline the same task is analysed.
    assert!(Planner::analyze(task, Budget::default(), &mut |_, _, _| Ok(())).is_ok());
}

/// `Q(K, N)` straight from its definition, memoized on `(K, N)` itself.
fn plain_cost(
    model: &implicit_goals_core::strategy::queries::QueryModel,
    known: u64,
    denied: u64,
    memo: &mut std::collections::HashMap<(u64, u64), f64>,
) -> f64 {
    let rest = model.all().bits() & !denied;
    if model.achievable(bits(rest)) || !model.achievable(bits(known)) {
        return 0.0;
    }
    if let Some(&q) = memo.get(&(known, denied)) {
        return q;
    }
    let unknown = model.all().bits() & !(known | denied);
    let best = (0..model.num_candidates)
        .filter(|&q| unknown >> q & 1 == 1)
        .map(|q| {
            let p = model.prior[q];
            model.cost[q]
                + p * plain_cost(model, known | 1 << q, denied, memo)
                + (1.0 - p) * plain_cost(model, known, denied | 1 << q, memo)
        })
        .fold(f64::INFINITY, f64::min);
    memo.insert((known, denied), best);
    best
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    /// With more maximal sets than one machine word holds (65–128) or two
    /// (more than 128), the optimal strategy's expected costs are those of
    /// the plain recursion, at the root and at random knowledge states.
    #[test]
    fn many_maximal_sets_give_the_plain_costs(
        sets in prop::collection::btree_set(prop::sample::subsequence((0..10u64).collect::<Vec<_>>(), 5), 40..200),
        uniform in any::<bool>(),
        costs in prop::collection::vec(prop_oneof![Just(1.0), Just(2.0)], 10),
        states in prop::collection::vec((0u64..1024, 0u64..1024), 8),
    ) {
        use implicit_goals_core::strategy::queries::QueryModel;
        use implicit_goals_core::strategy::QuerySolver;
        use implicit_goals_core::StrategyKind;
        // Sets of one size form an antichain, so all of them are maximal.
        let maximal: Vec<u64> = sets.iter().map(|s| s.iter().fold(0u64, |m, &i| m | 1 << i)).collect();
        let cost = if uniform { vec![1.0; 10] } else { costs };
        let maximal = maximal.into_iter().map(bits).collect();
        let model = QueryModel { num_candidates: 10, cost, prior: vec![0.5; 10], maximal };
        let mut memo = std::collections::HashMap::new();
        let mut solver = QuerySolver::independent(StrategyKind::Optimal, Tier::Exact, 10_000_000, &model);
        let mut reduced = QuerySolver::independent(StrategyKind::Optimal, Tier::Reduced, 10_000_000, &model);
        for (known, denied) in std::iter::once((0, 0)).chain(states.into_iter().map(|(k, d)| (k, d & !k))) {
            let plain = plain_cost(&model, known, denied, &mut memo);
            let fast = solver.expected_cost(&model, Knowledge::of(bits(known), bits(denied)), &mut no_values).unwrap();
            prop_assert!((fast - plain).abs() < 1e-9, "{} sets, K={:b} N={:b}: {} vs {}", model.maximal.len(), known, denied, fast, plain);
            let fast = reduced.expected_cost(&model, Knowledge::of(bits(known), bits(denied)), &mut no_values).unwrap();
            prop_assert!((fast - plain).abs() < 1e-9, "reduced, {} sets: {} vs {}", model.maximal.len(), fast, plain);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    /// The approximate lookahead at every knowledge state: optimal ≤ its
    /// true expected cost ≤ its reported estimate ≤ `query_all`'s.
    #[test]
    fn the_lookahead_is_bounded_by_the_optimum_and_query_all((n, maximal, _values, cost, prior) in set_family()) {
        use implicit_goals_core::strategy::queries::{QueryModel, StrategyTooLarge};
        use implicit_goals_core::strategy::query_all::query_all_cost;
        use implicit_goals_core::strategy::{Decision, QuerySolver};
        use implicit_goals_core::StrategyKind;
        let maximal = maximal.into_iter().map(bits).collect();
        let model = QueryModel { num_candidates: n, cost, prior, maximal };
        fn true_cost(solver: &mut QuerySolver, model: &QueryModel, known: CandidateSet, denied: CandidateSet) -> f64 {
            let mut no_values = |_| -> Result<f64, StrategyTooLarge> { Ok(0.0) };
            match solver.decide(model, Knowledge::of(known, denied), &mut no_values).unwrap() {
                Decision::Ask { candidate: q, .. } => {
                    let p = model.prior[q];
                    model.cost[q] + p * true_cost(solver, model, known.with(q), denied) + (1.0 - p) * true_cost(solver, model, known, denied.with(q))
                }
                _ => 0.0,
            }
        }
        let mut lookahead = QuerySolver::independent(StrategyKind::Optimal, Tier::Lookahead, 0, &model);
        let mut optimal = QuerySolver::independent(StrategyKind::Optimal, Tier::Exact, 1_000_000, &model);
        for code in 0..3usize.pow(n as u32) {
            let (mut known, mut denied, mut c) = (CandidateSet::EMPTY, CandidateSet::EMPTY, code);
            for i in 0..n {
                match c % 3 { 1 => known.insert(i), 2 => denied.insert(i), _ => {} }
                c /= 3;
            }
            let best = optimal.expected_cost(&model, Knowledge::of(known, denied), &mut no_values).unwrap();
            let actual = true_cost(&mut lookahead, &model, known, denied);
            let estimate = lookahead.expected_cost(&model, Knowledge::of(known, denied), &mut no_values).unwrap();
            let baseline = query_all_cost(&model, known, denied);
            prop_assert!(best <= actual + 1e-9, "below the optimum: {} < {}", actual, best);
            prop_assert!(actual <= estimate + 1e-9, "estimate {} under the true cost {}", estimate, actual);
            prop_assert!(estimate <= baseline + 1e-9, "estimate {} over query_all's {}", estimate, baseline);
        }
    }
}

/// Past the candidate limit for exact search the lookahead answers, and
/// says so; within it the exact search does.
#[test]
fn the_candidate_limit_for_exact_search_is_declared() {
    let task = grid_example();
    let analyze = |exact_candidates: usize| {
        let budget = Budget {
            exact_candidates,
            ..Budget::default()
        };
        Planner::analyze(task.clone(), budget, &mut |_, _, _| Ok(())).unwrap()
    };
    let limited = analyze(0);
    assert_eq!(limited.analysis().tier, Tier::Lookahead);
    assert!(
        limited.analysis().warnings.iter().any(|w| matches!(
            w,
            Warning::ApproximateStrategy(LookaheadReason::Candidates { allowed: 0, .. })
        )),
        "{:?}",
        limited.analysis().warnings
    );
    let exact = analyze(64);
    assert_eq!(exact.analysis().tier, Tier::Exact);
    assert!(
        exact.analysis().warnings.is_empty(),
        "{:?}",
        exact.analysis().warnings
    );
    assert!(limited.analysis().expected_cost_strategy >= exact.analysis().expected_cost_strategy);
}

/// Forty interchangeable unachievable candidates: the tie-break between
/// them needs no search over their orders (which would be 2^40 states).
#[test]
fn ties_between_interchangeable_unachievable_candidates_stay_small() {
    use implicit_goals_core::strategy::queries::{QueryModel, StrategyTooLarge};
    use implicit_goals_core::strategy::{Decision, QuerySolver};
    let model = QueryModel {
        num_candidates: 40,
        cost: vec![1.0; 40],
        prior: vec![0.5; 40],
        maximal: vec![CandidateSet::EMPTY],
    };
    let mut solver = QuerySolver::independent(StrategyKind::Optimal, Tier::Exact, 10_000, &model);
    let mut value_of = |_| -> Result<f64, StrategyTooLarge> { Ok(0.5) };
    let none = CandidateSet::EMPTY;
    let decision = solver
        .decide(&model, Knowledge::of(none, none), &mut value_of)
        .unwrap();
    // Each question ends the session with probability 1/2 ("yes" makes it infeasible).
    let expected = (0..40).map(|k| 0.5f64.powi(k)).sum::<f64>();
    match decision {
        Decision::Ask {
            candidate,
            expected_cost,
            ..
        } => {
            assert_eq!(candidate, 0);
            assert!(
                (expected_cost - expected).abs() < 1e-9,
                "{expected_cost} vs {expected}"
            );
        }
        other => panic!("{other:?}"),
    }
    let decision =
        (solver.decide(&model, Knowledge::of(none, bits(0b1011)), &mut value_of)).unwrap();
    assert!(
        matches!(decision, Decision::Ask { candidate: 2, .. }),
        "{decision:?}"
    );
}

/// Whether each subset of the candidate states `cands` (by mask) is
/// achievable, and its value, by the exhaustive product search; `None`
/// where that search is too large.
fn product_truth(robot: &Tiny, cands: &[usize]) -> Option<HashMap<u64, (bool, f64)>> {
    let n = cands.len();
    let mut truth = HashMap::new();
    for mask in 0u64..(1 << n) {
        let set: Vec<usize> = (0..n)
            .filter(|&i| mask & (1 << i) != 0)
            .map(|i| cands[i])
            .collect();
        let e = exhaustive(robot, &set, false, 0.95, MAX_POLICIES)?;
        truth.insert(mask, (e.achievable, e.value));
    }
    Some(truth)
}

// Last, so that it sees the macros and generators above.
mod priced;
