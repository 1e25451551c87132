//! The exact optimal strategy at scale, outside the test suite:
//! `cargo run --release --example strategy_scale -- <candidates> <conflict density>`.
//! The maximal sets are the maximal independent sets of a random conflict
//! graph over the candidates (seed 7), costs and priors uniform.

use std::time::Instant;

use implicit_goals::planning::strategy::{QueryModel, QuerySolver};
use implicit_goals::planning::StrategyKind;
use rand::{Rng, SeedableRng};

fn maximal_independent_sets(n: usize, conflict: &[u64]) -> Vec<u64> {
    fn extend(chosen: u64, open: u64, excluded: u64, conflict: &[u64], out: &mut Vec<u64>) {
        if open == 0 && excluded == 0 {
            out.push(chosen);
            return;
        }
        let (mut open, mut excluded) = (open, excluded);
        while open != 0 {
            let v = open.trailing_zeros() as usize;
            let compatible = !conflict[v] & !(1u64 << v);
            extend(
                chosen | 1 << v,
                open & compatible,
                excluded & compatible,
                conflict,
                out,
            );
            open &= !(1 << v);
            excluded |= 1 << v;
        }
    }
    let mut out = Vec::new();
    extend(0, (1u64 << n) - 1, 0, conflict, &mut out);
    out
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (Some(n), Some(density)) = (
        args.get(1).and_then(|a| a.parse::<usize>().ok()),
        args.get(2).and_then(|a| a.parse::<f64>().ok()),
    ) else {
        eprintln!("usage: strategy_scale <candidates, at most 63> <conflict density in [0, 1]>");
        std::process::exit(2);
    };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut conflict = vec![0u64; n];
    for i in 0..n {
        for j in i + 1..n {
            if rng.gen_bool(density) {
                conflict[i] |= 1 << j;
                conflict[j] |= 1 << i;
            }
        }
    }
    let model = QueryModel {
        num_candidates: n,
        cost: vec![1.0; n],
        prior: vec![0.5; n],
        maximal: maximal_independent_sets(n, &conflict),
    };
    let started = Instant::now();
    let mut solver = QuerySolver::new(StrategyKind::Optimal, usize::MAX);
    let cost = solver.expected_cost(&model, 0, 0).expect("no budget");
    println!(
        "candidates {n}, density {density}: {} maximal sets, expected cost {cost:.6}, {} memo entries, {:.3} s",
        model.maximal.len(),
        solver.memo_len(),
        started.elapsed().as_secs_f64()
    );
}
