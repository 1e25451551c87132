//! The experiment's baseline, the paper's method, finds the same candidates and
//! the same expected number of questions as the fast path, on small
//! instances of every benchmark domain.

use implicit_goals::experiment::baseline;
use implicit_goals::experiment::domains::{instance, Domain};
use implicit_goals_core::{Achievement, Budget, Planner, SessionRequest, SizeLimits, Task};
use proptest::prelude::*;

fn domain_strategy() -> impl Strategy<Value = Domain> {
    prop_oneof![
        Just(Domain::Maze),
        Just(Domain::FourRooms),
        Just(Domain::Puddle),
        Just(Domain::Rocks),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 60, ..ProptestConfig::default() })]

    #[test]
    fn the_baseline_agrees_with_the_fast_path(
        domain in domain_strategy(),
        size in 3usize..=5,
        humans in 1usize..=3,
        density in prop_oneof![Just(0.0), 0.05f64..0.3],
        seed in any::<u64>(),
        almost_sure in any::<bool>(),
    ) {
        let drawn = instance(domain, size, humans, density, seed);
        let request = SessionRequest { robot: drawn.robot, humans: drawn.humans, options: None };
        let mut problem = Task::from_request(&request, &SizeLimits::default()).expect("a valid instance");
        if almost_sure {
            problem.options.achievement = Achievement::AlmostSure;
        }
        let planner = Planner::analyze(problem.clone(), Budget::default(), &mut |_, _, _| Ok(()));
        let planner = planner.expect("small instances are analysed");
        // The baseline is exponential in the candidates: keep it to a handful.
        prop_assume!(planner.analysis().candidates.len() <= 6);
        let slow = baseline::run(&problem).unwrap();
        prop_assert_eq!(&slow.candidates, &planner.analysis().candidates);
        prop_assert!((slow.expected_cost - planner.analysis().expected_cost_strategy).abs() < 1e-9);
    }
}
