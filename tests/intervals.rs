//! The figures a researcher reports (means, standard deviations, Student's
//! t and Welch intervals) against scipy's, recomputed from the same
//! samples by `tests/stats/check.py` in its pinned venv: samples of 0 to
//! 200 values, n = 2, unequal variances, samples that do not vary, and
//! values from 1e-9 to 1e6; whole-number samples from their exact sums, as
//! the store keeps questions per session.

use implicit_goals::intervals::{summary, welch, Moments, Summary};
use implicit_goals_testkit::scipy;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{json, Value};

fn figures(summary: Summary) -> Value {
    json!({"mean": summary.mean, "sd": summary.sd, "ci95": summary.ci95})
}

/// A sample of `n` values around `centre`, spread by `spread`.
fn sample(rng: &mut ChaCha8Rng, n: usize, centre: f64, spread: f64) -> Vec<f64> {
    (0..n)
        .map(|_| centre + spread * (rng.gen::<f64>() - 0.5))
        .collect()
}

/// The moments of `values`: from their exact sums when they are whole
/// numbers (as the store keeps questions per session), else in two passes.
fn moments(values: &[f64]) -> Moments {
    if values.iter().all(|v| v.fract() == 0.0 && v.abs() < 1e6) {
        let sum = values.iter().map(|&v| v as i64).sum();
        let squares = values.iter().map(|&v| (v as i64) * (v as i64)).sum();
        return Moments::of_sums(values.len() as u64, sum, squares);
    }
    Moments::of(values)
}

fn cases() -> Vec<(Vec<f64>, Vec<f64>)> {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut cases = vec![
        (vec![], vec![]),
        (vec![3.0], vec![4.0]),
        (vec![1.0, 2.0], vec![5.0, 9.0]),
        (vec![2.0, 2.0], vec![2.0, 2.0]),
        (vec![1.0, 1.0, 1.0], vec![4.0, 4.0]),
        (vec![1.0, 1.0, 1.0], vec![0.0, 4.0, 9.0]),
    ];
    for n in [2, 3, 5, 30, 200] {
        for (spread_a, spread_b) in [(0.1, 4.0), (1.0, 1.0), (1e-9, 1e-6), (1e6, 1.0)] {
            let m = 2 + (n * 3) % 7;
            cases.push((
                sample(&mut rng, n, 3.0, spread_a),
                sample(&mut rng, m, 5.0, spread_b),
            ));
        }
        // Questions per session: small integers.
        let questions = |rng: &mut ChaCha8Rng, n: usize, most: u32| -> Vec<f64> {
            (0..n).map(|_| f64::from(rng.gen_range(0..=most))).collect()
        };
        let (a, b) = (questions(&mut rng, n, 3), questions(&mut rng, n + 1, 8));
        cases.push((a, b));
    }
    cases
}

#[test]
fn the_figures_are_scipys() {
    let cases: Vec<Value> = cases()
        .into_iter()
        .map(|(first, second)| {
            let (a, b) = (moments(&first), moments(&second));
            let difference = welch(&a, &b)
                .map(|w| json!({"difference": w.difference, "ci95": w.ci95, "df": w.df}));
            json!({
                "first": first,
                "second": second,
                "figures": {
                    "first": figures(summary(&a)),
                    "second": figures(summary(&b)),
                    "welch": difference,
                },
            })
        })
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("figures.json");
    std::fs::write(&file, serde_json::to_vec(&cases).unwrap()).unwrap();
    scipy::check("check.py", &[&file]);
}
