//! Hot paths of the planning core, one bench each: bottlenecks per model,
//! achievability, the maximal-set search, the query strategy, and a whole
//! analysis (request to first query), on the paper's domains and on long
//! corridors. `cargo bench --bench planning`.

use divan::Bencher;
use implicit_goals::experiment::domains::{conflict_family, instance, Domain};
use implicit_goals_core::achievability::Oracle;
use implicit_goals_core::bottlenecks::{bottlenecks, candidates, model_groups};
use implicit_goals_core::maximal::maximal_sets;
use implicit_goals_core::sets::CandidateSet;
use implicit_goals_core::strategy::knowledge::Knowledge;
use implicit_goals_core::strategy::queries::StrategyTooLarge;
use implicit_goals_core::strategy::{no_values, QuerySolver, Tier};
use implicit_goals_core::{
    Achievement, Budget, Planner, SessionRequest, SizeLimits, StrategyKind, Task,
};

fn main() {
    divan::main();
}

fn problem(domain: Domain, size: usize, humans: usize) -> Task {
    // Seed 2: seed 1's four-rooms 8x8 draw with 20 models is one whose
    // product exceeds the default budget.
    let drawn = instance(domain, size, humans, 0.1, 2);
    let request = SessionRequest {
        robot: drawn.robot,
        humans: drawn.humans,
        options: None,
    };
    Task::from_request(&request, &SizeLimits::default()).expect("a valid instance")
}

/// Dominators of one human model's goal, by grid side.
#[divan::bench(args = [8, 16, 32, 64])]
fn bottlenecks_of_one_model(bencher: Bencher, size: usize) {
    let problem = problem(Domain::Maze, size, 1);
    bencher.bench(|| bottlenecks(divan::black_box(&problem.humans[0])));
}

/// Candidates of 20 human models (one pass per distinct model).
#[divan::bench(args = [8, 16, 32])]
fn candidates_of_20_models(bencher: Bencher, size: usize) {
    let problem = problem(Domain::Maze, size, 20);
    bencher.bench(|| {
        candidates(
            divan::black_box(&problem.humans),
            &model_groups(&problem.humans),
            |_| {},
        )
    });
}

/// A maze with 100 human models, drawn once per side.
fn maze_of_100_models(size: usize) -> &'static Task {
    static MAZES: std::sync::OnceLock<std::sync::Mutex<Vec<(usize, &'static Task)>>> =
        std::sync::OnceLock::new();
    let mut mazes = MAZES.get_or_init(Default::default).lock().unwrap();
    if let Some(&(_, task)) = mazes.iter().find(|(side, _)| *side == size) {
        return task;
    }
    let task: &'static Task = Box::leak(Box::new(problem(Domain::Maze, size, 100)));
    mazes.push((size, task));
    task
}

/// The bottleneck phase (groups, then candidates) of a maze with 100
/// human models, by grid side: the core's pass.
#[divan::bench(args = [64, 128], sample_count = 5, sample_size = 1)]
fn bottleneck_phase_of_100_models(bencher: Bencher, size: usize) {
    let humans = &maze_of_100_models(size).humans;
    bencher.bench(|| {
        let humans = divan::black_box(humans);
        candidates(humans, &model_groups(humans), |_| {}).expect("goals are reachable")
    });
}

/// One breadth-first search from the start of each of the same models,
/// over the same edges, one thread: the floor for any pass that reads them.
#[divan::bench(args = [64, 128], sample_count = 5, sample_size = 1)]
fn bottleneck_phase_of_100_models_bfs_floor(bencher: Bencher, size: usize) {
    let humans = &maze_of_100_models(size).humans;
    bencher.bench(|| {
        let humans = divan::black_box(humans);
        let n = humans[0].num_states;
        let (mut seen, mut queue) = (vec![false; n], Vec::with_capacity(n));
        let mut reached = 0;
        for human in humans {
            seen.fill(false);
            queue.clear();
            seen[human.start as usize] = true;
            queue.push(human.start);
            let mut head = 0;
            while let Some(&s) = queue.get(head) {
                head += 1;
                for a in human.actions(s) {
                    for o in human.outcomes(a) {
                        let t = human.outcome_target[o];
                        if !seen[t as usize] {
                            seen[t as usize] = true;
                            queue.push(t);
                        }
                    }
                }
            }
            reached += queue.len();
        }
        reached
    });
}

/// The candidates of an instance and an oracle over them.
fn oracle_for(problem: &Task, mode: Achievement) -> (Oracle, CandidateSet) {
    let states: Vec<u32> = candidates(&problem.humans, &model_groups(&problem.humans), |_| {})
        .expect("goals are reachable")
        .iter()
        .map(|c| c.state)
        .take(64)
        .collect();
    let all = CandidateSet::full(states.len());
    (
        Oracle::new(&problem.robot, &states, mode, 0.95, 20_000_000),
        all,
    )
}

/// One achievability test of the largest achievable set (the first
/// maximal set), from a fresh oracle: the test every other one is cheaper
/// than.
#[divan::bench(args = [Achievement::Possible, Achievement::AlmostSure], sample_count = 10)]
fn achievability_of_a_maximal_set(bencher: Bencher, mode: Achievement) {
    let problem = problem(Domain::Maze, 8, 10);
    let (mut oracle, all) = oracle_for(&problem, mode);
    let maximal = maximal_sets::<implicit_goals_core::achievability::AchievabilityError>(
        &mut oracle,
        all,
        &mut || Ok(()),
    )
    .expect("within budget")[0];
    bencher
        .with_inputs(|| oracle_for(&problem, mode).0)
        .bench_local_values(|mut oracle| oracle.achievable(maximal).expect("within budget"));
}

/// The maximal achievable sets, from a fresh oracle.
#[divan::bench(args = [Domain::Maze, Domain::FourRooms, Domain::Rocks], sample_count = 10)]
fn maximal_sets_of_8x8_with_10_models(bencher: Bencher, domain: Domain) {
    let problem = problem(domain, 8, 10);
    bencher
        .with_inputs(|| oracle_for(&problem, Achievement::Possible))
        .bench_local_values(|(mut oracle, all)| {
            maximal_sets::<implicit_goals_core::achievability::AchievabilityError>(
                &mut oracle,
                all,
                &mut || Ok(()),
            )
            .expect("within budget")
        });
}

/// `Q({}, {})` of the exact optimal strategy, from a fresh solver.
#[divan::bench(args = [10, 14, 17], sample_count = 10)]
fn optimal_strategy(bencher: Bencher, n: usize) {
    let model = conflict_family(n, 0.3, 7);
    bencher.bench(|| {
        QuerySolver::independent(StrategyKind::Optimal, Tier::Exact, usize::MAX, &model)
            .expected_cost(
                &model,
                Knowledge::of(CandidateSet::EMPTY, CandidateSet::EMPTY),
                &mut no_values,
            )
            .expect("unbounded")
    });
}

/// The expected cost and value of the exact strategy from a fresh solver,
/// by the rule and with a price on questions, on the same families (the
/// value of a set shrinks with its size): what the priced search costs
/// against the rule's, in one run.
#[divan::bench(args = [(6, None), (6, Some(0.01)), (8, None), (8, Some(0.01)), (10, None), (10, Some(0.01))], sample_count = 10)]
fn strategy_by_price(bencher: Bencher, (n, price): (usize, Option<f64>)) {
    let model = conflict_family(n, 0.3, 7);
    let mut value_of =
        |set: CandidateSet| Ok::<_, StrategyTooLarge>(0.95f64.powi(set.len() as i32));
    bencher.bench_local(|| {
        let mut solver =
            QuerySolver::independent(StrategyKind::Optimal, Tier::Exact, usize::MAX, &model)
                .with_question_price(price);
        let cost = solver.expected_cost(&model, Knowledge::NONE, &mut value_of);
        (
            cost,
            solver.expected_value(&model, Knowledge::NONE, &mut value_of),
        )
    });
}

/// The whole analysis (docs/method.md) up to the first query.
#[divan::bench(args = [Domain::Maze, Domain::FourRooms, Domain::Puddle, Domain::Rocks], sample_count = 5)]
fn analysis_of_8x8_with_20_models(bencher: Bencher, domain: Domain) {
    let problem = problem(domain, 8, 20);
    bencher.bench(|| {
        let mut planner =
            Planner::analyze(problem.clone(), Budget::default(), &mut |_, _, _| Ok(()))
                .expect("within budget");
        planner.step(&[], None).expect("a first step")
    });
}

/// A 3-row corridor, `columns` cells a row, from one end of the middle row
/// to the other, the robot slipping 0.1. With `chokepoints`, the one human
/// model walls off the top and bottom rows at a third and two thirds of the
/// way: six candidates, and an ordered policy over a chain of seven copies
/// of the corridor. Without, it is the open corridor: nothing to ask, the
/// exact product, the baseline.
fn corridor(columns: usize, chokepoints: bool) -> Task {
    let rows = |walls: &[usize]| {
        let mut rows = vec![vec!['.'; columns]; 3];
        rows[1][0] = 'S';
        rows[1][columns - 1] = 'G';
        for &c in walls {
            rows[0][c] = '#';
            rows[2][c] = '#';
        }
        rows.into_iter().map(String::from_iter).collect::<Vec<_>>()
    };
    let walls = if chokepoints {
        vec![columns / 3, 2 * columns / 3]
    } else {
        Vec::new()
    };
    let body = serde_json::json!({
        "robot": {"grid": {"rows": rows(&[]), "slip": 0.1}},
        "humans": [{"grid": {"rows": rows(&walls)}}],
    });
    let request: SessionRequest = serde_json::from_value(body).expect("a request");
    Task::from_request(&request, &SizeLimits::default()).expect("a valid corridor")
}

/// The analysis and its first step on a corridor with two chokepoints,
/// by columns: time per column stays flat.
#[divan::bench(args = [5_000, 10_000, 20_000, 100_000], sample_count = 3, sample_size = 1)]
fn corridor_to_first_question(bencher: Bencher, columns: usize) {
    first_step_of(bencher, corridor(columns, true));
}

/// The same on the open corridor: the baseline for the chokepoints' cost.
#[divan::bench(args = [5_000, 10_000, 20_000, 100_000], sample_count = 3, sample_size = 1)]
fn open_corridor_to_first_question(bencher: Bencher, columns: usize) {
    first_step_of(bencher, corridor(columns, false));
}

fn first_step_of(bencher: Bencher, task: Task) {
    bencher.with_inputs(|| task.clone()).bench_values(|task| {
        let mut planner = Planner::analyze(task, Budget::default(), &mut |_, _, _| Ok(()))
            .expect("within budget");
        planner.step(&[], None).expect("a first step")
    });
}

/// Reading (parsing and validating) one 40,000-state model with three
/// actions a state, written as our tabular JSON and as Storm's DRN: the
/// import's cost against the native form's.
#[divan::bench(args = ["tabular", "drn"], sample_count = 10)]
fn reading_a_40000_state_model(bencher: Bencher, form: &str) {
    use std::fmt::Write;
    let n = 40_000;
    let next = |s: usize, k: usize| (s * 7 + k * 13 + 1) % n;
    let body = if form == "tabular" {
        let mut transitions = Vec::new();
        for s in 0..n - 1 {
            for a in 0..3 {
                let outcomes = if next(s, a) == s + 1 {
                    serde_json::json!({ (s + 1).to_string(): 1.0 })
                } else {
                    serde_json::json!({ (s + 1).to_string(): 0.5, next(s, a).to_string(): 0.5 })
                };
                transitions.push(serde_json::json!({"from": s.to_string(), "action": a.to_string(), "outcomes": outcomes}));
            }
        }
        let model = serde_json::json!({
            "states": (0..n).map(|s| s.to_string()).collect::<Vec<_>>(),
            "start": "0", "goals": [(n - 1).to_string()], "transitions": transitions,
        });
        serde_json::json!({"robot": model, "humans": [{"transitions": model["transitions"]}]})
    } else {
        let mut text = format!("@type: MDP\n@value_type: double\n@nr_states\n{n}\n@model\n");
        for s in 0..n {
            let labels = match s {
                0 => " init",
                _ if s == n - 1 => " goal",
                _ => "",
            };
            writeln!(text, "state {s}{labels}\n//[{s}]").unwrap();
            for a in 0..3.min((n - 1 - s) * 3) {
                writeln!(text, "\taction {a}").unwrap();
                if next(s, a) == s + 1 {
                    writeln!(text, "\t\t{} : 1", s + 1).unwrap();
                } else {
                    writeln!(text, "\t\t{} : 0.5\n\t\t{} : 0.5", s + 1, next(s, a)).unwrap();
                }
            }
        }
        serde_json::json!({"robot": {"drn": text}, "humans": [{"drn": text}]})
    };
    let bytes = serde_json::to_vec(&body).unwrap();
    bencher.bench(|| {
        implicit_goals::request::parse_session_request(
            divan::black_box(&bytes),
            &SizeLimits::default(),
        )
        .expect("a valid model")
    });
}

/// A refit of the learned prior: 10,000 finished sessions over 12
/// candidates from two classes, each answering a different part of them.
#[divan::bench(sample_count = 10)]
fn refit_of_10000_sessions(bencher: Bencher) {
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let sessions: Vec<(CandidateSet, CandidateSet)> = (0..10_000)
        .map(|_| {
            let class = usize::from(next() < 0.4);
            let (mut known, mut denied) = (CandidateSet::EMPTY, CandidateSet::EMPTY);
            for q in 0..12 {
                if next() < 0.4 {
                    continue;
                }
                let wanted = if (q % 2 == 0) == (class == 0) {
                    0.85
                } else {
                    0.15
                };
                if next() < wanted {
                    known.insert(q);
                } else {
                    denied.insert(q);
                }
            }
            (known, denied)
        })
        .collect();
    bencher
        .bench(|| implicit_goals_core::learning::fit(divan::black_box(&sessions), &[0.5; 12], 2.0));
}
