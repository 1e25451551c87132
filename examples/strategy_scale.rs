//! The exact optimal strategy at scale, outside the test suite:
//! `cargo run --release --example strategy_scale -- <candidates> <conflict density>`.
//! The maximal sets are the maximal independent sets of a random conflict
//! graph over the candidates (seed 7), costs and priors uniform.

use std::time::Instant;

use implicit_goals::experiment::domains::conflict_family;
use implicit_goals_core::strategy::knowledge::Knowledge;
use implicit_goals_core::strategy::{no_values, QuerySolver, Tier};
use implicit_goals_core::StrategyKind;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (Some(n), Some(density)) = (
        args.get(1).and_then(|a| a.parse::<usize>().ok()),
        args.get(2).and_then(|a| a.parse::<f64>().ok()),
    ) else {
        eprintln!("usage: strategy_scale <candidates, at most 63> <conflict density in [0, 1]>");
        std::process::exit(2);
    };
    let model = conflict_family(n, density, 7);
    let started = Instant::now();
    let mut solver =
        QuerySolver::independent(StrategyKind::Optimal, Tier::Exact, usize::MAX, &model);
    let cost = solver
        .expected_cost(&model, Knowledge::NONE, &mut no_values)
        .expect("no budget");
    println!(
        "candidates {n}, density {density}: {} maximal sets, expected cost {cost:.6}, {} memo entries, {:.3} s",
        model.maximal.len(),
        solver.memo_len(),
        started.elapsed().as_secs_f64()
    );
}
