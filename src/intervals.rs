//! The figures a researcher reports of a study: a sample's mean, its
//! standard deviation (dividing by n − 1) and its 95% interval from
//! Student's t with n − 1 degrees of freedom; and the difference of two
//! samples' means with Welch's 95% interval, on the Welch–Satterthwaite
//! degrees of freedom. The t quantiles are `statrs`'s.
//!
//! A sample enters as its [`Moments`]: its size, mean and sum of squared
//! deviations. The study's samples are questions per session, whole
//! numbers, so the store keeps their exact sums and sums of squares and
//! the moments come from them without rounding on the way
//! ([`Moments::of_sums`]); any other sample takes two passes over its
//! values ([`Moments::of`]).

use statrs::distribution::{ContinuousCDF, StudentsT};

/// The two-sided 95% quantile of Student's t with `df` degrees of freedom.
fn t_975(df: f64) -> Option<f64> {
    let t = StudentsT::new(0.0, 1.0, df).ok()?;
    Some(t.inverse_cdf(0.975))
}

/// A sample's mean, standard deviation and 95% interval; each `None` until
/// the sample has what it needs (a mean one value, the others two).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    /// Its mean.
    pub mean: Option<f64>,
    /// Its standard deviation, dividing by n − 1.
    pub sd: Option<f64>,
    /// The 95% interval of its mean, from Student's t.
    pub ci95: Option<[f64; 2]>,
}

/// A sample's size, mean and sum of squared deviations from the mean.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Moments {
    /// How many values.
    pub n: u64,
    /// Their mean (0 for none).
    pub mean: f64,
    /// The sum of their squared deviations from it.
    pub squared_deviations: f64,
}

impl Moments {
    /// The moments of `values`, in two passes.
    pub fn of(values: &[f64]) -> Moments {
        let n = values.len();
        let mean = match n {
            0 => 0.0,
            _ => values.iter().sum::<f64>() / n as f64,
        };
        Moments {
            n: n as u64,
            mean,
            squared_deviations: values.iter().map(|x| (x - mean).powi(2)).sum(),
        }
    }

    /// The moments of `n` whole numbers whose sum is `sum` and whose
    /// squares sum to `squares`: the sum of squared deviations is
    /// `(n·squares − sum²) / n`, whose numerator is computed exactly.
    pub fn of_sums(n: u64, sum: i64, squares: i64) -> Moments {
        if n == 0 {
            return Moments {
                n,
                mean: 0.0,
                squared_deviations: 0.0,
            };
        }
        let numerator = i128::from(n) * i128::from(squares) - i128::from(sum) * i128::from(sum);
        Moments {
            n,
            mean: sum as f64 / n as f64,
            squared_deviations: numerator.max(0) as f64 / n as f64,
        }
    }
}

/// The summary of a sample with moments `m`.
pub fn summary(m: &Moments) -> Summary {
    let n = m.n as f64;
    let mean = (m.n > 0).then_some(m.mean);
    let variance = mean
        .filter(|_| m.n >= 2)
        .map(|_| m.squared_deviations / (n - 1.0));
    let sd = variance.map(f64::sqrt);
    let ci95 = match (mean, sd) {
        (Some(mean), Some(sd)) => t_975(n - 1.0).map(|t| {
            let half = t * sd / n.sqrt();
            [mean - half, mean + half]
        }),
        _ => None,
    };
    Summary { mean, sd, ci95 }
}

/// The difference of two samples' means, with Welch's 95% interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Difference {
    /// The second sample's mean minus the first's.
    pub difference: f64,
    /// Welch's 95% interval of it.
    pub ci95: [f64; 2],
    /// The Welch–Satterthwaite degrees of freedom; `None` when neither
    /// sample varies (the interval is then the difference alone).
    pub df: Option<f64>,
}

/// `second`'s mean minus `first`'s, once each has two values.
pub fn welch(first: &Moments, second: &Moments) -> Option<Difference> {
    let (a, b) = (summary(first), summary(second));
    let (mean_a, sd_a, mean_b, sd_b) = (a.mean?, a.sd?, b.mean?, b.sd?);
    let (n_a, n_b) = (first.n as f64, second.n as f64);
    let (v_a, v_b) = (sd_a * sd_a / n_a, sd_b * sd_b / n_b);
    let difference = mean_b - mean_a;
    let spread = v_a + v_b;
    if spread == 0.0 {
        return Some(Difference {
            difference,
            ci95: [difference, difference],
            df: None,
        });
    }
    let df = spread * spread / (v_a * v_a / (n_a - 1.0) + v_b * v_b / (n_b - 1.0));
    let half = t_975(df)? * spread.sqrt();
    Some(Difference {
        difference,
        ci95: [difference - half, difference + half],
        df: Some(df),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary_of(values: &[f64]) -> Summary {
        summary(&Moments::of(values))
    }

    #[test]
    fn figures_wait_for_the_values_they_need() {
        assert_eq!(
            summary_of(&[]),
            Summary {
                mean: None,
                sd: None,
                ci95: None
            }
        );
        let one = summary_of(&[3.0]);
        assert_eq!((one.mean, one.sd, one.ci95), (Some(3.0), None, None));
        assert!(welch(&Moments::of(&[1.0, 2.0]), &Moments::of(&[3.0])).is_none());
    }

    #[test]
    fn the_moments_of_whole_numbers_from_their_sums_are_those_of_their_values() {
        let mut seed = 17u64;
        for n in [0usize, 1, 2, 3, 10, 1000, 100_000] {
            let values: Vec<i64> = (0..n)
                .map(|_| {
                    seed = seed
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    (seed >> 59) as i64
                })
                .collect();
            let (sum, squares) = (values.iter().sum(), values.iter().map(|v| v * v).sum());
            let exact = Moments::of_sums(n as u64, sum, squares);
            let floats: Vec<f64> = values.iter().map(|&v| v as f64).collect();
            let passes = Moments::of(&floats);
            assert_eq!(exact.n, passes.n);
            assert!((exact.mean - passes.mean).abs() <= 1e-12 * passes.mean.abs().max(1.0));
            let scale = passes.squared_deviations.max(1.0);
            assert!(
                (exact.squared_deviations - passes.squared_deviations).abs() <= 1e-9 * scale,
                "n {n}: {exact:?} against {passes:?}"
            );
        }
    }

    #[test]
    fn samples_that_do_not_vary_have_a_point_for_an_interval() {
        let same = summary_of(&[2.0, 2.0, 2.0]);
        assert_eq!(same.ci95, Some([2.0, 2.0]));
        assert_eq!(summary(&Moments::of_sums(3, 6, 12)).ci95, Some([2.0, 2.0]));
        let flat = welch(&Moments::of(&[1.0, 1.0]), &Moments::of(&[3.0, 3.0])).unwrap();
        assert_eq!(
            (flat.difference, flat.ci95, flat.df),
            (2.0, [2.0, 2.0], None)
        );
    }
}
