//! The strategy with a price on questions against the priced recursion
//! written from its definition ([`super::brute::BrutePriced`]): at every
//! query state of random families, and along whole sessions on the values
//! of the exhaustive product search.

use implicit_goals_core::sets::CandidateSet;
use implicit_goals_core::strategy::knowledge::{Answer, Knowledge};
use implicit_goals_core::strategy::queries::{QueryModel, StrategyTooLarge};
use implicit_goals_core::strategy::{Decision, QuerySolver, Tier};
use implicit_goals_core::{Achievement, Budget, Outcome, Planner, Step, StrategyKind};
use proptest::prelude::*;

use super::brute::{BrutePriced, BruteStep, BruteUnsure, PricedStep, Said};
use super::{bits, chain_instance, not_sure_rate, product_truth, set_family, task};

/// Prices at their edges: nothing, tiny, middling, and so large that no
/// question beyond the rule is worth it.
fn question_price() -> impl Strategy<Value = f64> {
    prop_oneof![2 => Just(0.0), 1 => 1e-12f64..1e-6, 3 => 0.001f64..0.5, 1 => 1.0f64..1e6]
}

/// Every `(K, N, S)` over `n` candidates, with what was said of each.
fn every_state(n: usize) -> impl Iterator<Item = (Vec<Said>, Knowledge)> {
    (0..4usize.pow(n as u32)).map(move |code| {
        let (mut said, mut knowledge, mut c) = (vec![Said::Nothing; n], Knowledge::NONE, code);
        for (i, s) in said.iter_mut().enumerate() {
            if c % 4 != 0 {
                knowledge =
                    knowledge.with(i, [Answer::Yes, Answer::No, Answer::NotSure][c % 4 - 1]);
                *s = [Said::Yes, Said::No, Said::NotSure][c % 4 - 1];
            }
            c /= 4;
        }
        (said, knowledge)
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    /// At every query state, with any price and rate of "not sure", the
    /// priced strategy decides as `W` from its definition does: stop (with
    /// the rule's outcome) or the same question, ties included; its
    /// expected cost and expected final value are the recursion's, and
    /// `value − λ·cost` is `W`. One candidate and every candidate
    /// unachievable alone are among the families.
    #[test]
    fn priced_decisions_match_the_recursion((n, maximal, values, cost, prior) in set_family(), rate in not_sure_rate(), price in question_price(), none_alone in prop::bool::weighted(0.1)) {
        // Every candidate unachievable alone: only the empty set is.
        let maximal = if none_alone { vec![0] } else { maximal };
        let model = QueryModel { num_candidates: n, cost: cost.clone(), prior: prior.clone(), maximal: maximal.iter().map(|&m| bits(m)).collect() };
        let to_mask = |set: &[usize]| set.iter().fold(0u64, |m, &i| m | (1 << i));
        let achievable = |set: &[usize]| { let m = to_mask(set); maximal.iter().any(|&x| m & !x == 0) };
        let value = |set: &[usize]| values[to_mask(set) as usize];
        let rule = BruteUnsure { n, cost, prior, rate, achievable: &achievable, value: &value, query_all: false, memo: Default::default() };
        let brute = BrutePriced { rule, price, memo: Default::default() };
        let mut value_of = |set: CandidateSet| -> Result<f64, StrategyTooLarge> { Ok(values[set.bits() as usize]) };
        for tier in [Tier::Exact, Tier::Reduced] {
            let mut solver = QuerySolver::independent(StrategyKind::Optimal, tier, 1_000_000, &model)
                .with_not_sure_rate(rate)
                .with_question_price(Some(price));
            for (said, knowledge) in every_state(n) {
                let (utility, expected_value, expected_cost, step) = brute.solve(&said);
                let as_set = |v: &[usize]| bits(to_mask(v));
                match (solver.decide(&model, knowledge, &mut value_of).unwrap(), step) {
                    (Decision::Ask { candidate, expected_cost: cost, beyond }, PricedStep::Ask(q)) => {
                        prop_assert_eq!(candidate, q, "at {:?}", said);
                        prop_assert!((cost - expected_cost).abs() < 1e-9, "cost {} vs {} at {:?}", cost, expected_cost, said);
                        let finished = !matches!(brute.rule.solve(&said).2, BruteStep::Ask(_));
                        prop_assert_eq!(beyond.is_some(), finished);
                    }
                    (Decision::Achievable(set), PricedStep::Stop(BruteStep::Achievable(brute))) => prop_assert_eq!(set, as_set(&brute)),
                    (Decision::Infeasible, PricedStep::Stop(BruteStep::Infeasible)) => {}
                    (Decision::LeftOut(kept), PricedStep::Stop(BruteStep::LeftOut { kept: brute, honour })) => {
                        prop_assert_eq!(kept.set, as_set(&brute));
                        prop_assert!((kept.honour_probability - honour).abs() < 1e-12);
                    }
                    (decided, brute) => prop_assert!(false, "{:?} where the recursion gives {:?} at {:?}", decided, brute, said),
                }
                let value = solver.expected_value(&model, knowledge, &mut value_of).unwrap().unwrap();
                let cost = solver.expected_cost(&model, knowledge, &mut value_of).unwrap();
                prop_assert!((value - expected_value).abs() < 1e-9, "value {} vs {} at {:?}", value, expected_value, said);
                prop_assert!((cost - expected_cost).abs() < 1e-9);
                prop_assert!((value - price * cost - utility).abs() < 1e-9 * (1.0 + price * cost));
            }
        }
    }

    /// The price and the rule: free questions never lose value against
    /// the rule (but for the tie given to stopping, once per question); a
    /// price too high for any question beyond the rule asks
    /// what the rule asks, as much; and the rule's own expected final value
    /// is its recursion's.
    #[test]
    fn prices_relate_to_the_rule((n, maximal, values, cost, prior) in set_family(), rate in not_sure_rate()) {
        let model = QueryModel { num_candidates: n, cost: cost.clone(), prior: prior.clone(), maximal: maximal.iter().map(|&m| bits(m)).collect() };
        let to_mask = |set: &[usize]| set.iter().fold(0u64, |m, &i| m | (1 << i));
        let achievable = |set: &[usize]| { let m = to_mask(set); maximal.iter().any(|&x| m & !x == 0) };
        let value = |set: &[usize]| values[to_mask(set) as usize];
        let rule = BruteUnsure { n, cost: cost.clone(), prior, rate, achievable: &achievable, value: &value, query_all: false, memo: Default::default() };
        let mut value_of = |set: CandidateSet| -> Result<f64, StrategyTooLarge> { Ok(values[set.bits() as usize]) };
        let solver = |price| QuerySolver::independent(StrategyKind::Optimal, Tier::Exact, 1_000_000, &model)
            .with_not_sure_rate(rate)
            .with_question_price(price);
        let (mut plain, mut free) = (solver(None), solver(Some(0.0)));
        let cheapest = cost.iter().copied().fold(f64::INFINITY, f64::min);
        let mut dear = solver(Some(1e10 / cheapest));
        for (said, knowledge) in every_state(n) {
            let (rule_cost, rule_value, _) = rule.solve(&said);
            let by_rule = plain.expected_value(&model, knowledge, &mut value_of).unwrap().unwrap();
            prop_assert!((by_rule - rule_value).abs() < 1e-9, "value {} vs {} at {:?}", by_rule, rule_value, said);
            let free_value = free.expected_value(&model, knowledge, &mut value_of).unwrap().unwrap();
            prop_assert!(free_value >= rule_value - 1e-9 * n as f64, "free {} rule {} at {:?}", free_value, rule_value, said);
            let dear_cost = dear.expected_cost(&model, knowledge, &mut value_of).unwrap();
            prop_assert!((dear_cost - rule_cost).abs() < 1e-8 * (1.0 + rule_cost), "cost {} vs {} at {:?}", dear_cost, rule_cost, said);
            if let Decision::Ask { beyond, .. } = dear.decide(&model, knowledge, &mut value_of).unwrap() {
                prop_assert!(beyond.is_none());
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// Whole priced sessions: at every answer list the planner's step is
    /// `W`'s on the values of the exhaustive product search, a question
    /// beyond the rule says what a "no" saves, and the analysis's expected
    /// cost and value are the recursion's from the start.
    #[test]
    fn priced_sessions_follow_the_recursion_on_the_product((robot, humans) in chain_instance(), rate in not_sure_rate(), price in question_price()) {
        let Some(mut task) = task(&robot, &humans, Achievement::Possible) else { return Ok(()) };
        task.options.not_sure_rate = rate;
        task.options.question_price = Some(price);
        let mut planner = Planner::analyze(task, Budget::default(), &mut |_, _, _| Ok(())).unwrap();
        let analysis = planner.analysis().clone();
        let cands: Vec<usize> = analysis.candidates.iter().map(|&s| s as usize).collect();
        let n = cands.len();
        let Some(truth) = product_truth(&robot, &cands) else { return Ok(()) };
        let to_mask = |set: &[usize]| set.iter().fold(0u64, |m, &i| m | (1 << i));
        let achievable = |set: &[usize]| truth[&to_mask(set)].0;
        let value = |set: &[usize]| truth[&to_mask(set)].1;
        let rule = BruteUnsure { n, cost: vec![1.0; n], prior: vec![0.5; n], rate, achievable: &achievable, value: &value, query_all: false, memo: Default::default() };
        let brute = BrutePriced { rule, price, memo: Default::default() };
        let (_, start_value, start_cost, _) = brute.solve(&vec![Said::Nothing; n]);
        prop_assert!((analysis.expected_cost_strategy - start_cost).abs() < 1e-6);
        prop_assert!((analysis.expected_value.unwrap() - start_value).abs() < 1e-6);
        for (said, knowledge) in every_state(n) {
            let answers: Vec<(usize, Answer)> = (0..n)
                .filter_map(|i| [(knowledge.known, Answer::Yes), (knowledge.denied, Answer::No), (knowledge.unsure, Answer::NotSure)]
                    .into_iter().find(|(set, _)| set.contains(i)).map(|(_, a)| (i, a)))
                .collect();
            let (_, _, cost, expected) = brute.solve(&said);
            let states = |members: &[usize]| members.iter().map(|&i| cands[i] as u32).collect::<Vec<u32>>();
            match (planner.step(&answers, None).unwrap(), expected) {
                (Step::Ask { candidate, expected_remaining_cost, steps_a_no_saves }, PricedStep::Ask(q)) => {
                    prop_assert_eq!(candidate, q, "at {:?}", said);
                    prop_assert!((expected_remaining_cost - cost).abs() < 1e-6);
                    let finished = !matches!(brute.rule.solve(&said).2, BruteStep::Ask(_));
                    prop_assert_eq!(steps_a_no_saves.is_some(), finished);
                }
                (Step::Finished(Outcome::Achievable { plan, .. }), PricedStep::Stop(BruteStep::Achievable(set) | BruteStep::LeftOut { kept: set, .. })) => {
                    prop_assert_eq!(plan.subgoals, states(&set));
                }
                (Step::Finished(Outcome::Infeasible { .. }), PricedStep::Stop(BruteStep::Infeasible)) => {}
                (step, expected) => prop_assert!(false, "{:?} where the recursion gives {:?} at {:?}", step, expected, said),
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    /// Past the exact budgets: where the rule is finished with `X`, the
    /// question with the best `p_no·(V(X \ q) − V(X)) − λ·c(q)` while that
    /// is above 0 (the first of equals), else the rule's outcome; where the
    /// rule asks, the unpriced lookahead's question.
    #[test]
    fn the_declared_approximation_asks_while_a_no_is_worth_its_price((n, maximal, values, cost, prior) in set_family(), rate in not_sure_rate(), price in question_price()) {
        let model = QueryModel { num_candidates: n, cost: cost.clone(), prior: prior.clone(), maximal: maximal.iter().map(|&m| bits(m)).collect() };
        let to_mask = |set: &[usize]| set.iter().fold(0u64, |m, &i| m | (1 << i));
        let achievable = |set: &[usize]| { let m = to_mask(set); maximal.iter().any(|&x| m & !x == 0) };
        let value = |set: &[usize]| values[to_mask(set) as usize];
        let rule = BruteUnsure { n, cost: cost.clone(), prior: prior.clone(), rate, achievable: &achievable, value: &value, query_all: false, memo: Default::default() };
        let mut value_of = |set: CandidateSet| -> Result<f64, StrategyTooLarge> { Ok(values[set.bits() as usize]) };
        let solver = |price| QuerySolver::independent(StrategyKind::Optimal, Tier::Lookahead, 1_000_000, &model)
            .with_not_sure_rate(rate)
            .with_question_price(price);
        let (mut priced, mut lookahead) = (solver(Some(price)), solver(None));
        for (said, knowledge) in every_state(n) {
            let decided = priced.decide(&model, knowledge, &mut value_of).unwrap();
            match rule.solve(&said).2 {
                BruteStep::Achievable(set) => {
                    let mut best: Option<(usize, f64)> = None;
                    for q in (0..n).filter(|&i| said[i] == Said::Nothing) {
                        let without: Vec<usize> = set.iter().copied().filter(|&i| i != q).collect();
                        let gain = (1.0 - rate) * (1.0 - prior[q]) * (value(&without) - value(&set)) - price * cost[q];
                        if gain > 1e-9 && best.is_none_or(|(_, g)| gain > g + 1e-9) {
                            best = Some((q, gain));
                        }
                    }
                    match (decided, best) {
                        (Decision::Ask { candidate, beyond, .. }, Some((q, _))) => {
                            prop_assert_eq!(candidate, q);
                            prop_assert_eq!(beyond, Some(bits(to_mask(&set))));
                        }
                        (Decision::Achievable(x), None) => prop_assert_eq!(x, bits(to_mask(&set))),
                        (decided, best) => prop_assert!(false, "{:?} where the rule gives {:?} at {:?}", decided, best, said),
                    }
                }
                BruteStep::Ask(_) => {
                    prop_assert_eq!(decided, lookahead.decide(&model, knowledge, &mut value_of).unwrap());
                }
                _ => { let asks = matches!(decided, Decision::Ask { .. }); prop_assert!(!asks); }
            }
        }
    }
}
