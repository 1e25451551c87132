//! What a price on questions buys, outside the test suite:
//! `cargo run --release --example question_prices [trials]`.
//! For the bundled examples and for instances of the bench domains (4 x 4
//! and 6 x 6, 5 human models, seeds as `implicit-goals bench` draws them), the
//! expected questions (`expected_cost.strategy`) and the expected final
//! value (`expected_cost.value`) under the rule that stops once every
//! possible subgoal can be honoured, and under prices 0.001, 0.01 and 0.1.

use implicit_goals::experiment::domains::{instance, Domain};
use implicit_goals_core::{Budget, Planner, SessionRequest, SizeLimits, Task};

const PRICES: [Option<f64>; 4] = [None, Some(0.001), Some(0.01), Some(0.1)];

/// The expected questions and value of one analysis.
type Expectation = (f64, Option<f64>);

/// The expected questions and value of `request` under each of [`PRICES`];
/// `None` where the analysis fails.
fn expectations(request: &SessionRequest) -> Option<Vec<Expectation>> {
    let mut all = Vec::new();
    for price in PRICES {
        let mut task = Task::from_request(request, &SizeLimits::default()).ok()?;
        task.options.question_price = price;
        let started = std::time::Instant::now();
        let planner = Planner::analyze(task, Budget::default(), &mut |_, _, _| Ok(())).ok()?;
        if std::env::var_os("SHOW_TIMES").is_some() {
            eprintln!(
                "{price:?}: {:.3} s, {} candidates",
                started.elapsed().as_secs_f64(),
                planner.analysis().candidates.len()
            );
        }
        let analysis = planner.analysis();
        all.push((analysis.expected_cost_strategy, analysis.expected_value));
    }
    Some(all)
}

fn row(name: &str, rows: &[Vec<Expectation>]) {
    let mut line = format!("{name:<14} {:>3}", rows.len());
    for i in 0..PRICES.len() {
        let mean = |f: &dyn Fn(&Expectation) -> Option<f64>| {
            let values: Vec<f64> = rows.iter().filter_map(|r| f(&r[i])).collect();
            (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64)
        };
        let questions = mean(&|e| Some(e.0)).unwrap_or(f64::NAN);
        match mean(&|e| e.1) {
            Some(value) => line += &format!("  {questions:>6.2} {value:>7.4}"),
            None => line += &format!("  {questions:>6.2} {:>7}", "-"),
        }
    }
    println!("{line}");
}

fn read_example(dir: &str) -> SessionRequest {
    let read = |file: &str| {
        let path = format!("{}/examples/{dir}/{file}", env!("CARGO_MANIFEST_DIR"));
        std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
    };
    let body = format!(
        r#"{{"robot": {}, "humans": {}}}"#,
        read("robot.json"),
        read("humans.json")
    );
    serde_json::from_str(&body).expect("the example parses")
}

fn main() {
    let trials: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(10);
    let mut header = format!("{:<14} {:>3}", "instances", "n");
    for price in PRICES {
        let name = price.map_or("rule".to_owned(), |p| format!("λ = {p}"));
        header += &format!("  {name:>14}");
    }
    println!("{header}");
    println!("{:<18}{}", "", "  questions value".repeat(PRICES.len()));
    for dir in ["museum", "grid", "frozenlake", "drn"] {
        let rows: Vec<_> = expectations(&read_example(dir)).into_iter().collect();
        row(dir, &rows);
    }
    for (domain, size) in [
        Domain::Maze,
        Domain::FourRooms,
        Domain::Puddle,
        Domain::Rocks,
    ]
    .into_iter()
    .flat_map(|d| [(d, 4), (d, 6)])
    {
        let rows: Vec<_> = (0..trials)
            .filter_map(|t| {
                let drawn = instance(domain, size, 5, 0.1, 1 + 1_000_003 * t as u64);
                let request = SessionRequest {
                    robot: drawn.robot,
                    humans: drawn.humans,
                    options: None,
                };
                expectations(&request)
            })
            .collect();
        row(&format!("{} {size}x{size}", domain.name()), &rows);
    }
}
