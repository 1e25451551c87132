//! How far an ordered policy's value falls below the exact value, and how
//! much faster it is, on the benchmark domains (docs/method.md) outside the test
//! suite: `cargo run --release --example ordered_vs_exact -- [instances]`.
//! For every maximal set with 6 to 14 members whose exact product fits in
//! 5,000,000 states, both are computed in the same run.

use std::time::Instant;

use implicit_goals::experiment::domains::{instance, Domain};
use implicit_goals_core::achievability::Oracle;
use implicit_goals_core::{Budget, Planner, SessionRequest, SizeLimits, Task};

fn main() {
    let instances: u64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(20);
    // Per bucket of members: (sets, sum of ratios, worst ratio, exact ms, ordered ms).
    let buckets = [(6, 8), (9, 11), (12, 14)];
    let mut stats = vec![(0usize, 0.0f64, f64::INFINITY, 0.0f64, 0.0f64); buckets.len()];
    let big = Budget {
        product_states: 5_000_000,
        ..Budget::default()
    };
    for domain in [
        Domain::Maze,
        Domain::FourRooms,
        Domain::Puddle,
        Domain::Rocks,
    ] {
        for (size, humans) in [(6, 10), (8, 10), (8, 20)] {
            for t in 0..instances {
                let drawn = instance(domain, size, humans, 0.1, 7 + 1_000_003 * t);
                let request = SessionRequest {
                    robot: drawn.robot,
                    humans: drawn.humans,
                    options: None,
                };
                let problem = Task::from_request(&request, &SizeLimits::default()).expect("valid");
                let Ok(planner) = Planner::analyze(problem.clone(), big, &mut |_, _, _| Ok(()))
                else {
                    continue;
                };
                let analysis = planner.analysis();
                let options = &problem.options;
                for set in analysis.maximal_sets.iter().filter(|m| m.value_exact) {
                    let members = set.members.len();
                    let Some(b) = buckets
                        .iter()
                        .position(|&(lo, hi)| (lo..=hi).contains(&members))
                    else {
                        continue;
                    };
                    let oracle = || {
                        Oracle::new(
                            &problem.robot,
                            &analysis.candidates,
                            options.achievement,
                            options.discount,
                            big.product_states,
                        )
                    };
                    let (exact_oracle, ordered_oracle) = (oracle(), oracle());
                    let started = Instant::now();
                    let exact = exact_oracle.solve(set.members).unwrap().unwrap();
                    let exact_ms = started.elapsed().as_secs_f64() * 1e3;
                    let started = Instant::now();
                    let Some(ordered) = ordered_oracle.solve_ordered(set.members).unwrap() else {
                        continue;
                    };
                    let ordered_ms = started.elapsed().as_secs_f64() * 1e3;
                    let ratio = ordered.value / exact.value;
                    if ratio < 0.6 {
                        eprintln!("{:?} {size} {humans} t{t} members {members} ratio {ratio:.3} order {:?}", domain, ordered.order.as_ref().map(|o| o.iter().map(|&s| problem.states[s as usize].id.clone()).collect::<Vec<_>>()));
                    }
                    let entry = &mut stats[b];
                    entry.0 += 1;
                    entry.1 += ratio;
                    entry.2 = entry.2.min(ratio);
                    entry.3 += exact_ms;
                    entry.4 += ordered_ms;
                }
            }
        }
    }
    println!("members  sets  ordered/exact mean  worst   exact ms  ordered ms  speedup");
    for ((lo, hi), (n, sum, worst, exact_ms, ordered_ms)) in buckets.iter().zip(stats) {
        if n == 0 {
            println!("{lo:>2}-{hi:<2}   {n:>5}");
            continue;
        }
        let n_f = n as f64;
        println!(
            "{lo:>2}-{hi:<2}   {n:>5}  {:>18.4}  {worst:>6.4}  {:>8.2}  {:>10.2}  {:>6.1}x",
            sum / n_f,
            exact_ms / n_f,
            ordered_ms / n_f,
            exact_ms / ordered_ms.max(1e-9)
        );
    }
}
