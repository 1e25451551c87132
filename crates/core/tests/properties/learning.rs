//! The strategy under a learned mixture against a plain recursion over
//! `(K, N)` with the posterior predictive, the one-class mixture against
//! today's strategy, and the fit of the mixture: deterministic, monotone,
//! recovering planted classes, and choosing one class where there is one.
//! One file: the mixture's generators serve every property here.

use implicit_goals_core::learning::{fit, fit_classes, Mixture};
use implicit_goals_core::sets::CandidateSet;
use implicit_goals_core::strategy::knowledge::{Answer, Knowledge};
use implicit_goals_core::strategy::queries::{QueryModel, StrategyTooLarge};
use implicit_goals_core::strategy::{no_values, Decision, QuerySolver, Tier};
use implicit_goals_core::StrategyKind;
use proptest::prelude::*;

use super::{bits, set_family};

/// `p(q | K, N)` from plain products; a state every class contradicts
/// keeps the classes with the fewest zero factors.
fn brute_predictive(mixture: &Mixture, q: usize, known: &[bool], denied: &[bool]) -> f64 {
    let classes = mixture.weights.len();
    let mut terms = Vec::new();
    for c in 0..classes {
        let (mut zeros, mut product) = (0, mixture.weights[c]);
        for i in 0..known.len() {
            let f = if known[i] {
                mixture.theta[c][i]
            } else if denied[i] {
                1.0 - mixture.theta[c][i]
            } else {
                continue;
            };
            if f == 0.0 {
                zeros += 1;
            } else {
                product *= f;
            }
        }
        terms.push((zeros, product));
    }
    let fewest = (0..classes)
        .filter(|&c| mixture.weights[c] > 0.0)
        .map(|c| terms[c].0)
        .min()
        .unwrap();
    let total: f64 = terms.iter().filter(|t| t.0 == fewest).map(|t| t.1).sum();
    (0..classes)
        .filter(|&c| terms[c].0 == fewest)
        .map(|c| terms[c].1 / total * mixture.theta[c][q])
        .sum()
}

/// `Q(K, N)` by plain recursion over every unknown candidate (or, with
/// `in_order`, the first only).
fn brute_cost(
    model: &QueryModel,
    mixture: &Mixture,
    known: &mut [bool],
    denied: &mut [bool],
    in_order: bool,
) -> f64 {
    let n = model.num_candidates;
    let set = |v: &[bool]| bits((0..n).filter(|&i| v[i]).fold(0, |m, i| m | 1 << i));
    let (k, d) = (set(known), set(denied));
    if model.achievable(model.all().difference(d)) || !model.achievable(k) {
        return 0.0;
    }
    let mut best = f64::INFINITY;
    let unknown: Vec<usize> = (0..n).filter(|&i| !known[i] && !denied[i]).collect();
    for q in unknown {
        let p = brute_predictive(mixture, q, known, denied);
        known[q] = true;
        let yes = brute_cost(model, mixture, known, denied, in_order);
        known[q] = false;
        denied[q] = true;
        let no = brute_cost(model, mixture, known, denied, in_order);
        denied[q] = false;
        best = best.min(model.cost[q] + p * yes + (1.0 - p) * no);
        if in_order {
            break;
        }
    }
    best
}

fn probability() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => 0.02f64..0.98,
        1 => Just(0.0),
        1 => Just(1.0),
        1 => 1e-9f64..1e-6,
        1 => (1.0 - 1e-6)..(1.0 - 1e-9),
    ]
}

/// A mixture of 1..=4 classes over `n` candidates: weights tiny to large,
/// `θ` at and near 0 and 1.
fn mixture(n: usize) -> impl Strategy<Value = Mixture> {
    (1usize..=4).prop_flat_map(move |classes| {
        (
            prop::collection::vec(prop_oneof![3 => 0.1f64..1.0, 1 => 1e-12f64..1e-6], classes),
            prop::collection::vec(prop::collection::vec(probability(), n), classes),
        )
            .prop_map(|(raw, theta)| {
                let total: f64 = raw.iter().sum();
                Mixture {
                    weights: raw.iter().map(|w| w / total).collect(),
                    theta,
                }
            })
    })
}

fn states(n: usize) -> impl Iterator<Item = (Vec<bool>, Vec<bool>)> {
    (0..3usize.pow(n as u32)).map(move |code| {
        let (mut known, mut denied, mut c) = (vec![false; n], vec![false; n], code);
        for i in 0..n {
            match c % 3 {
                1 => known[i] = true,
                2 => denied[i] = true,
                _ => {}
            }
            c /= 3;
        }
        (known, denied)
    })
}

fn mask(v: &[bool]) -> CandidateSet {
    bits((0..v.len()).filter(|&i| v[i]).fold(0, |m, i| m | 1 << i))
}

type Family = (usize, Vec<u64>, Vec<f64>, Vec<f64>, Vec<f64>);

fn family_and_mixture() -> impl Strategy<Value = (Family, Mixture)> {
    set_family().prop_flat_map(|family| {
        let n = family.0;
        (Just(family), mixture(n))
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    /// At every knowledge state the search under the mixture, full and
    /// reduced, has the plain recursion's expected cost, asks one of its
    /// optimal questions, and `query_all` under the mixture has the plain
    /// in-order expectation.
    #[test]
    fn the_strategy_under_a_mixture_matches_the_plain_recursion(((n, maximal, values, cost, prior), mixture) in family_and_mixture()) {
        let model = QueryModel { num_candidates: n, cost, prior, maximal: maximal.iter().map(|&m| bits(m)).collect() };
        let mut value_of = |set: CandidateSet| -> Result<f64, StrategyTooLarge> { Ok(values[set.bits() as usize]) };
        let mut exact = QuerySolver::new(StrategyKind::Optimal, Tier::Exact, 1_000_000, mixture.clone());
        let mut reduced = QuerySolver::new(StrategyKind::Optimal, Tier::Reduced, 1_000_000, mixture.clone());
        let mut query_all = QuerySolver::new(StrategyKind::QueryAll, Tier::Exact, 1_000_000, mixture.clone());
        for (mut known, mut denied) in states(n) {
            let (k, d) = (mask(&known), mask(&denied));
            let brute = brute_cost(&model, &mixture, &mut known, &mut denied, false);
            let in_order = brute_cost(&model, &mixture, &mut known, &mut denied, true);
            let tolerance = 1e-9 * brute.abs().max(1.0);
            for solver in [&mut exact, &mut reduced] {
                match solver.decide(&model, Knowledge::of(k, d), &mut value_of).unwrap() {
                    Decision::Ask { candidate, expected_cost, .. } => {
                        prop_assert!((expected_cost - brute).abs() <= tolerance, "cost {} vs {}", expected_cost, brute);
                        let q = candidate;
                        prop_assert!(!known[q] && !denied[q]);
                        let p = brute_predictive(&mixture, q, &known, &denied);
                        known[q] = true;
                        let yes = brute_cost(&model, &mixture, &mut known, &mut denied, false);
                        known[q] = false;
                        denied[q] = true;
                        let no = brute_cost(&model, &mixture, &mut known, &mut denied, false);
                        denied[q] = false;
                        let asked = model.cost[q] + p * yes + (1.0 - p) * no;
                        prop_assert!(asked <= brute + 1e-9 + tolerance, "asks {} at {} for {}", q, asked, brute);
                    }
                    _ => prop_assert_eq!(brute, 0.0),
                }
            }
            let all = query_all.expected_cost(&model, Knowledge::of(k, d), &mut no_values).unwrap();
            prop_assert!((all - in_order).abs() <= 1e-9 * in_order.abs().max(1.0), "query_all {} vs {}", all, in_order);
        }
    }

    /// With one class, every tier decides exactly as today's strategy on
    /// the model with that class's prior.
    #[test]
    fn one_class_is_the_independent_strategy((n, maximal, values, cost, prior) in set_family(), kind in 0..4usize) {
        let model = QueryModel { num_candidates: n, cost, prior: prior.clone(), maximal: maximal.iter().map(|&m| bits(m)).collect() };
        let (kind, tier) = [
            (StrategyKind::Optimal, Tier::Exact),
            (StrategyKind::Optimal, Tier::Reduced),
            (StrategyKind::Optimal, Tier::Lookahead),
            (StrategyKind::QueryAll, Tier::Exact),
        ][kind];
        let mut value_of = |set: CandidateSet| -> Result<f64, StrategyTooLarge> { Ok(values[set.bits() as usize]) };
        let mut today = QuerySolver::independent(kind, tier, 1_000_000, &model);
        let mut mixed = QuerySolver::new(kind, tier, 1_000_000, Mixture::independent(&prior));
        // The model's own prior is ignored: the mixture's is used.
        let other = QueryModel { prior: vec![0.5; n], ..model.clone() };
        for (known, denied) in states(n) {
            let (k, d) = (mask(&known), mask(&denied));
            let a = today.decide(&model, Knowledge::of(k, d), &mut value_of).unwrap();
            let b = mixed.decide(&other, Knowledge::of(k, d), &mut value_of).unwrap();
            match (a, b) {
                (Decision::Ask { candidate: qa, expected_cost: ca, .. }, Decision::Ask { candidate: qb, expected_cost: cb, .. }) => {
                    prop_assert_eq!(qa, qb);
                    prop_assert_eq!(ca.to_bits(), cb.to_bits());
                }
                (a, b) => prop_assert_eq!(a, b),
            }
            prop_assert_eq!(today.expected_cost(&model, Knowledge::of(k, d), &mut no_values).unwrap().to_bits(), mixed.expected_cost(&other, Knowledge::of(k, d), &mut no_values).unwrap().to_bits());
        }
        prop_assert_eq!(today.tier(), mixed.tier());
    }

    /// Classes that all agree are the independent prior: the search under
    /// them (without the independent search's shortcuts) has today's
    /// expected cost.
    #[test]
    fn agreeing_classes_cost_what_one_class_costs((n, maximal, _values, cost, prior) in set_family(), classes in 2..=4usize) {
        let model = QueryModel { num_candidates: n, cost, prior: prior.clone(), maximal: maximal.iter().map(|&m| bits(m)).collect() };
        let mixture = Mixture { weights: vec![1.0 / classes as f64; classes], theta: vec![prior; classes] };
        let mut today = QuerySolver::independent(StrategyKind::Optimal, Tier::Exact, 1_000_000, &model);
        let mut mixed = QuerySolver::new(StrategyKind::Optimal, Tier::Exact, 1_000_000, mixture);
        for (known, denied) in states(n) {
            let (k, d) = (mask(&known), mask(&denied));
            let a = today.expected_cost(&model, Knowledge::of(k, d), &mut no_values).unwrap();
            let b = mixed.expected_cost(&model, Knowledge::of(k, d), &mut no_values).unwrap();
            prop_assert!((a - b).abs() <= 1e-9 * a.abs().max(1.0), "{} vs {}", a, b);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    /// The lookahead under a mixture is declared as an estimate between
    /// the optimal expected cost and `query_all`'s, and asks an unknown
    /// candidate.
    #[test]
    fn the_lookahead_under_a_mixture_is_bounded(((n, maximal, values, cost, prior), mixture) in family_and_mixture()) {
        let model = QueryModel { num_candidates: n, cost, prior, maximal: maximal.iter().map(|&m| bits(m)).collect() };
        let mut value_of = |set: CandidateSet| -> Result<f64, StrategyTooLarge> { Ok(values[set.bits() as usize]) };
        let mut lookahead = QuerySolver::new(StrategyKind::Optimal, Tier::Lookahead, 0, mixture.clone());
        let mut exact = QuerySolver::new(StrategyKind::Optimal, Tier::Exact, 1_000_000, mixture.clone());
        let mut query_all = QuerySolver::new(StrategyKind::QueryAll, Tier::Exact, 0, mixture.clone());
        prop_assert_eq!(lookahead.tier(), Tier::Lookahead);
        for (known, denied) in states(n) {
            let (k, d) = (mask(&known), mask(&denied));
            let best = exact.expected_cost(&model, Knowledge::of(k, d), &mut no_values).unwrap();
            let all = query_all.expected_cost(&model, Knowledge::of(k, d), &mut no_values).unwrap();
            let tolerance = 1e-9 * all.abs().max(1.0);
            match lookahead.decide(&model, Knowledge::of(k, d), &mut value_of).unwrap() {
                Decision::Ask { candidate, expected_cost, .. } => {
                    prop_assert!(!known[candidate] && !denied[candidate]);
                    prop_assert!(best <= expected_cost + tolerance, "{} below the optimum {}", expected_cost, best);
                    prop_assert!(expected_cost <= all + tolerance, "{} above query_all {}", expected_cost, all);
                }
                other => prop_assert_eq!(other, exact.decide(&model, Knowledge::of(k, d), &mut value_of).unwrap()),
            }
        }
    }
}

/// The class weights at a state every class contradicts are those of the
/// classes contradicting the fewest answers.
#[test]
fn a_contradicted_state_keeps_the_least_contradicted_classes() {
    let mixture = Mixture {
        weights: vec![0.5, 0.3, 0.2],
        theta: vec![vec![1.0, 1.0], vec![1.0, 0.5], vec![0.0, 0.5]],
    };
    // Candidate 0 denied: classes 0 and 1 contradict it, class 2 does not.
    assert_eq!(
        mixture.class_weights(bits(0), bits(0b01)),
        vec![0.0, 0.0, 1.0]
    );
    // Candidate 0 confirmed and 1 denied: classes 0 and 2 contradict one
    // answer each, class 1 none.
    assert_eq!(
        mixture.class_weights(bits(0b01), bits(0b10)),
        vec![0.0, 1.0, 0.0]
    );
    let every = Mixture {
        weights: vec![0.5, 0.5],
        theta: vec![vec![1.0, 1.0], vec![1.0, 0.5]],
    };
    // Both denied: every class contradicts them, class 0 twice, class 1
    // once.
    let w = every.class_weights(bits(0), bits(0b11));
    assert!(
        (w[0] - 0.0).abs() < 1e-15 && (w[1] - 1.0).abs() < 1e-15,
        "{w:?}"
    );
    // Candidate 0 denied: both contradict it once, and keep their weights.
    let w = every.class_weights(bits(0), bits(0b01));
    assert_eq!(w, vec![0.5, 0.5]);
    // One class: `θ` itself, whatever the answers.
    assert_eq!(
        Mixture::independent(&[0.0, 1.0]).predictive(1, bits(0), bits(0b11)),
        1.0
    );
}

/// A small deterministic generator, so the simulated people are the same
/// on every run.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// `people` sessions of a population `truth`, each answering the questions
/// the optimal strategy under `asked_under` asks until it finishes, and
/// each person's class.
fn simulate(
    model: &QueryModel,
    truth: &Mixture,
    asked_under: &Mixture,
    people: usize,
    seed: u64,
) -> (Vec<(CandidateSet, CandidateSet)>, Vec<usize>) {
    let mut rng = Rng(seed);
    let mut solver = QuerySolver::new(
        StrategyKind::Optimal,
        Tier::Exact,
        10_000_000,
        asked_under.clone(),
    );
    let mut value_of =
        |set: CandidateSet| -> Result<f64, StrategyTooLarge> { Ok(set.len() as f64) };
    (0..people)
        .map(|_| {
            let mut u = rng.next();
            let class = (0..truth.weights.len())
                .find(|&c| {
                    u -= truth.weights[c];
                    u < 0.0
                })
                .unwrap_or(truth.weights.len() - 1);
            let wants: Vec<bool> = (0..model.num_candidates)
                .map(|q| rng.next() < truth.theta[class][q])
                .collect();
            let (mut known, mut denied) = (CandidateSet::EMPTY, CandidateSet::EMPTY);
            while let Decision::Ask { candidate, .. } = solver
                .decide(model, Knowledge::of(known, denied), &mut value_of)
                .unwrap()
            {
                if wants[candidate] {
                    known.insert(candidate);
                } else {
                    denied.insert(candidate);
                }
            }
            ((known, denied), class)
        })
        .unzip()
}

/// Eight candidates, every one in some maximal set and none in all, so
/// people answer most but not all of them.
fn eight() -> QueryModel {
    QueryModel {
        num_candidates: 8,
        cost: vec![1.0; 8],
        prior: vec![0.5; 8],
        maximal: [
            0b0000_1111u64,
            0b1111_0000,
            0b0011_1100,
            0b1100_0011,
            0b0101_0101,
            0b1010_1010,
        ]
        .iter()
        .map(|&m| bits(m))
        .collect(),
    }
}

fn planted(classes: usize) -> Mixture {
    let theta = match classes {
        2 => vec![
            vec![0.9, 0.85, 0.9, 0.8, 0.1, 0.15, 0.1, 0.2],
            vec![0.1, 0.15, 0.2, 0.1, 0.9, 0.8, 0.85, 0.9],
        ],
        _ => vec![
            vec![0.9, 0.9, 0.9, 0.1, 0.1, 0.1, 0.1, 0.9],
            vec![0.1, 0.1, 0.9, 0.9, 0.9, 0.1, 0.1, 0.1],
            vec![0.1, 0.9, 0.1, 0.1, 0.9, 0.9, 0.9, 0.1],
        ],
    };
    let weights = match classes {
        2 => vec![0.6, 0.4],
        _ => vec![0.4, 0.35, 0.25],
    };
    Mixture { weights, theta }
}

/// Planted populations are recovered from partial answers: the right
/// number of classes, and each planted class matched by a fitted one.
#[test]
fn the_fit_recovers_planted_classes() {
    let model = eight();
    for classes in [2, 3] {
        let truth = planted(classes);
        let (sessions, people) = simulate(
            &model,
            &truth,
            &Mixture::independent(&model.prior),
            4000,
            7 + classes as u64,
        );
        assert!(
            sessions.iter().any(|(k, d)| k.union(*d).len() < 8),
            "some answers are missing"
        );
        let fitted = fit(&sessions, &model.prior, 2.0);
        let m = &fitted.mixture;
        assert_eq!(
            m.weights.len(),
            classes,
            "BIC chooses {} classes, bic {}",
            m.weights.len(),
            fitted.bic
        );
        for c in 0..classes {
            // Only what the answers show can be recovered: the candidates
            // that at least a third of the class's people were asked about.
            let members: Vec<usize> = (0..sessions.len()).filter(|&i| people[i] == c).collect();
            let shown: Vec<usize> = (0..8)
                .filter(|&q| {
                    let asked = members
                        .iter()
                        .filter(|&&i| sessions[i].0.union(sessions[i].1).contains(q))
                        .count();
                    3 * asked >= members.len()
                })
                .collect();
            assert!(shown.len() >= 3, "class {c} shows {shown:?}");
            let (best, distance) = (0..classes)
                .map(|f| {
                    let d = shown
                        .iter()
                        .map(|&q| (m.theta[f][q] - truth.theta[c][q]).abs())
                        .fold(0.0, f64::max);
                    (f, d)
                })
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap();
            assert!(distance < 0.15, "class {c} off by {distance}: {m:?}");
            assert!(
                (m.weights[best] - truth.weights[c]).abs() < 0.1,
                "weight of class {c}: {m:?}"
            );
        }
    }
}

/// An independent population is one class, by BIC.
#[test]
fn an_independent_population_is_one_class() {
    let model = eight();
    let truth = Mixture::independent(&[0.3, 0.7, 0.5, 0.6, 0.2, 0.8, 0.4, 0.5]);
    let (sessions, _) = simulate(
        &model,
        &truth,
        &Mixture::independent(&model.prior),
        3000,
        11,
    );
    let fitted = fit(&sessions, &model.prior, 2.0);
    assert_eq!(fitted.mixture.weights.len(), 1, "{fitted:?}");
    for q in 0..8 {
        assert!((fitted.mixture.theta[0][q] - truth.theta[0][q]).abs() < 0.06);
    }
}

/// Sessions asked under a learned mixture still give a fit, and the same
/// sessions give the same fit, bit for bit; the log posterior never falls.
#[test]
fn the_fit_is_deterministic_and_monotone() {
    let model = eight();
    let truth = planted(3);
    let (sessions, _) = simulate(&model, &truth, &planted(2), 1500, 5);
    let a = fit(&sessions, &model.prior, 2.0);
    let b = fit(&sessions, &model.prior, 2.0);
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
    assert!(a.log_likelihood.is_finite() && a.bic.is_finite());
    for classes in 1..=4 {
        for strength in [1e-9, 0.5, 2.0, 1e9] {
            let f = fit_classes(&sessions, &model.prior, strength, classes);
            assert!(f.log_posterior.len() <= 500);
            for w in f.log_posterior.windows(2) {
                assert!(
                    w[1] >= w[0] - 1e-12 * w[0].abs(),
                    "{classes} classes, α {strength}: {} then {}",
                    w[0],
                    w[1]
                );
            }
            let total: f64 = f.mixture.weights.iter().sum();
            assert!((total - 1.0).abs() < 1e-12);
            assert!(f
                .mixture
                .theta
                .iter()
                .flatten()
                .all(|t| (0.0..=1.0).contains(t)));
            assert_eq!(f, fit_classes(&sessions, &model.prior, strength, classes));
        }
    }
}

/// The edges: no sessions is the declared prior; sessions without answers
/// and candidates nobody answered keep the prior's MAP; priors of 0 and 1
/// and strengths tiny and huge still give finite fits.
#[test]
fn the_fit_handles_its_edges() {
    let prior = [0.0, 1.0, 0.5, 0.3];
    let none = fit(&[], &prior, 2.0);
    assert_eq!(none.mixture, Mixture::independent(&prior));
    assert_eq!((none.log_likelihood, none.bic), (0.0, 0.0));
    let empty = vec![(CandidateSet::EMPTY, CandidateSet::EMPTY); 5];
    let f = fit(&empty, &prior, 2.0);
    assert_eq!(f.mixture.weights.len(), 1);
    assert_eq!(f.log_likelihood, 0.0);
    // Beta(1, 1) is flat: the declared prior stays.
    assert_eq!(f.mixture.theta[0][2], 0.5);
    let answered: Vec<_> = (0..40)
        .map(|i| {
            if i % 4 == 0 {
                (bits(0b01), bits(0b10))
            } else {
                (bits(0), bits(0b11))
            }
        })
        .collect();
    for strength in [1e-12, 2.0, 1e12] {
        let f = fit(&answered, &prior, strength);
        assert!(f.log_likelihood.is_finite() && f.bic.is_finite(), "{f:?}");
        for theta in &f.mixture.theta {
            assert!(theta.iter().all(|t| *t > 0.0 && *t < 1.0), "{theta:?}");
        }
    }
    // A huge strength keeps θ at the (clamped) prior; candidate 3 was
    // never answered and sits at its prior's MAP.
    let f = fit(&answered, &prior, 1e12);
    assert!((f.mixture.theta[0][3] - 0.3).abs() < 1e-9);
    assert!((f.mixture.theta[0][2] - 0.5).abs() < 1e-9);
    // With the flat prior a candidate is fitted to its answers.
    let f = fit(&answered, &[0.5; 4], 2.0);
    let c = f.mixture.weights.len();
    let p0: f64 = (0..c)
        .map(|k| f.mixture.weights[k] * f.mixture.theta[k][0])
        .sum();
    assert!((p0 - 0.25).abs() < 1e-6, "{f:?}");
}

/// The museum task's planner.
fn museum_planner() -> implicit_goals_core::Planner {
    use implicit_goals_core::{Budget, Planner, SessionRequest, SizeLimits, Task};
    let text = format!(
        r#"{{"robot": {}, "humans": {}}}"#,
        include_str!("../../../../examples/museum/robot.json"),
        include_str!("../../../../examples/museum/humans.json")
    );
    let request: SessionRequest = serde_json::from_str(&text).expect("a request");
    let task = Task::from_request(&request, &SizeLimits::default()).expect("valid");
    Planner::analyze(task, Budget::default(), &mut |_, _, _| Ok(())).expect("analysed")
}

/// Every answer list over `n` candidates, each candidate unanswered, yes or
/// no, in index order.
fn answer_lists(n: usize) -> Vec<Vec<(usize, Answer)>> {
    (0..3usize.pow(n as u32))
        .map(|code| {
            let mut code = code;
            let mut answers = Vec::new();
            for q in 0..n {
                match code % 3 {
                    1 => answers.push((q, Answer::Yes)),
                    2 => answers.push((q, Answer::No)),
                    _ => {}
                }
                code /= 3;
            }
            answers
        })
        .collect()
}

/// A planner given its own declared prior as a one-class mixture decides
/// every step as it did, and reports the same expected costs.
#[test]
fn a_planner_under_its_declared_prior_is_unchanged() {
    let mut plain = museum_planner();
    let mut declared = museum_planner();
    let prior = Mixture::independent(declared.declared_prior());
    declared.use_prior(prior).unwrap();
    let (a, b) = (plain.analysis().clone(), declared.analysis().clone());
    assert_eq!(a.expected_cost_strategy, b.expected_cost_strategy);
    assert_eq!(a.expected_cost_query_all, b.expected_cost_query_all);
    for answers in answer_lists(a.candidates.len()) {
        assert_eq!(
            plain.step(&answers, None).unwrap(),
            declared.step(&answers, None).unwrap(),
            "{answers:?}"
        );
    }
}

/// Under a learned two-class mixture the planner's expected costs are the
/// plain recursion's over `(K, N)` with the posterior predictive, and every
/// question it asks is one of the recursion's optimal ones.
#[test]
fn a_planner_under_a_mixture_has_the_recursions_costs() {
    let mut planner = museum_planner();
    let n = planner.analysis().candidates.len();
    let mixture = Mixture {
        weights: vec![0.7, 0.3],
        theta: vec![
            (0..n).map(|q| [0.9, 0.2, 0.05, 0.6][q % 4]).collect(),
            (0..n).map(|q| [0.1, 0.8, 0.95, 0.3][q % 4]).collect(),
        ],
    };
    planner.use_prior(mixture.clone()).unwrap();
    let model = QueryModel {
        num_candidates: n,
        cost: vec![1.0; n],
        prior: planner.declared_prior().to_vec(),
        maximal: planner
            .analysis()
            .maximal_sets
            .iter()
            .map(|m| m.members)
            .collect(),
    };
    let (mut known, mut denied) = (vec![false; n], vec![false; n]);
    let optimal = brute_cost(&model, &mixture, &mut known, &mut denied, false);
    let in_order = brute_cost(&model, &mixture, &mut known, &mut denied, true);
    let analysis = planner.analysis();
    assert!(
        (analysis.expected_cost_strategy - optimal).abs() < 1e-12,
        "{optimal}"
    );
    assert!(
        (analysis.expected_cost_query_all - in_order).abs() < 1e-12,
        "{in_order}"
    );
    for answers in answer_lists(n) {
        let (mut known, mut denied) = (vec![false; n], vec![false; n]);
        for &(q, answer) in &answers {
            if answer == Answer::Yes {
                known[q] = true;
            } else {
                denied[q] = true;
            }
        }
        let best = brute_cost(&model, &mixture, &mut known, &mut denied, false);
        match planner.step(&answers, None).unwrap() {
            implicit_goals_core::Step::Ask {
                candidate,
                expected_remaining_cost,
                ..
            } => {
                assert!(
                    (expected_remaining_cost - best).abs() < 1e-12,
                    "{answers:?}"
                );
                let p = brute_predictive(&mixture, candidate, &known, &denied);
                known[candidate] = true;
                let yes = brute_cost(&model, &mixture, &mut known, &mut denied, false);
                known[candidate] = false;
                denied[candidate] = true;
                let no = brute_cost(&model, &mixture, &mut known, &mut denied, false);
                assert!(1.0 + p * yes + (1.0 - p) * no <= best + 1e-9, "{answers:?}");
            }
            implicit_goals_core::Step::Finished(_) => assert_eq!(best, 0.0, "{answers:?}"),
        }
    }
}
