//! The figures a researcher reports of a study: a sample's mean, its
//! standard deviation (dividing by n − 1) and its 95% interval from
//! Student's t with n − 1 degrees of freedom; and the difference of two
//! samples' means with Welch's 95% interval, on the Welch–Satterthwaite
//! degrees of freedom. The t quantiles are `statrs`'s.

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

/// The summary of `values`.
pub fn summary(values: &[f64]) -> Summary {
    let n = values.len() as f64;
    let mean = (!values.is_empty()).then(|| values.iter().sum::<f64>() / n);
    let variance = mean
        .filter(|_| values.len() >= 2)
        .map(|m| values.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0));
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
pub fn welch(first: &[f64], second: &[f64]) -> Option<Difference> {
    let (a, b) = (summary(first), summary(second));
    let (mean_a, sd_a, mean_b, sd_b) = (a.mean?, a.sd?, b.mean?, b.sd?);
    let (n_a, n_b) = (first.len() as f64, second.len() as f64);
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

/// The median of `values` (the mean of the middle two of an even number).
pub fn median(values: &mut [f64]) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    values.sort_by(f64::total_cmp);
    let middle = values.len() / 2;
    Some(match values.len() % 2 {
        1 => values[middle],
        _ => (values[middle - 1] + values[middle]) / 2.0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn figures_wait_for_the_values_they_need() {
        assert_eq!(
            summary(&[]),
            Summary {
                mean: None,
                sd: None,
                ci95: None
            }
        );
        let one = summary(&[3.0]);
        assert_eq!((one.mean, one.sd, one.ci95), (Some(3.0), None, None));
        assert!(welch(&[1.0, 2.0], &[3.0]).is_none());
        assert_eq!(median(&mut []), None);
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), Some(2.5));
    }

    #[test]
    fn samples_that_do_not_vary_have_a_point_for_an_interval() {
        let same = summary(&[2.0, 2.0, 2.0]);
        assert_eq!(same.ci95, Some([2.0, 2.0]));
        let flat = welch(&[1.0, 1.0], &[3.0, 3.0]).unwrap();
        assert_eq!(
            (flat.difference, flat.ci95, flat.df),
            (2.0, [2.0, 2.0], None)
        );
    }
}
