//! The mixture over candidates: class `c` has weight `π[c]` and wants
//! candidate `q` independently with probability `θ[c][q]`.
//!
//! Given a knowledge state `(K, N)` (confirmed, denied) the class weights
//! are `w_c ∝ π[c] · Π_{k∈K} θ[c][k] · Π_{n∈N} (1 − θ[c][n])` and the
//! posterior predictive is `p(q | K, N) = Σ_c w_c θ[c][q]`. The products
//! are summed as logarithms and rescaled by the largest before `exp`, so
//! long answer lists with small factors neither underflow nor lose the
//! ratio between classes.
//!
//! A factor can be exactly 0 (`θ` of 0 or 1 contradicted by an answer).
//! A state that every class of positive weight contradicts has no
//! posterior; its weights are then defined as the limit of moving every
//! `θ` a distance `ε` inside (0, 1) as `ε → 0`: only the classes with the
//! fewest zero factors keep weight, in proportion to their other factors.
//! So a person who contradicts the model still gets a strategy (the model,
//! not the person, is wrong there), the recursion never meets `0 / 0`,
//! and with one class the predictive is `θ` itself whatever the answers.

use crate::sets::{CandidateIndex, CandidateSet};

/// A mixture of independent classes over the candidates `0..|H|`.
#[derive(Debug, Clone, PartialEq)]
pub struct Mixture {
    /// `π[c]`: nonnegative, summing to 1.
    pub weights: Vec<f64>,
    /// `θ[c][q]`: each in `[0, 1]`, one row of `|H|` per class.
    pub theta: Vec<Vec<f64>>,
}

impl Mixture {
    /// One class wanting candidate `q` with probability `p[q]`: the
    /// declared prior.
    pub fn independent(p: &[f64]) -> Mixture {
        Mixture {
            weights: vec![1.0],
            theta: vec![p.to_vec()],
        }
    }

    /// `C`, the number of classes.
    pub fn classes(&self) -> usize {
        self.weights.len()
    }

    /// `|H|`.
    pub fn num_candidates(&self) -> usize {
        self.theta.first().map_or(0, Vec::len)
    }

    /// The class weights `w_c` at `(known, denied)`, summing to 1 (see the
    /// module doc for a state that every class contradicts). O(C · |K ∪ N|).
    pub fn class_weights(&self, known: CandidateSet, denied: CandidateSet) -> Vec<f64> {
        if self.classes() == 1 {
            return vec![1.0];
        }
        // Per class: the number of zero factors and the log of the others.
        let terms: Vec<(usize, f64)> = self
            .weights
            .iter()
            .zip(&self.theta)
            .map(|(&pi, theta)| {
                let (mut zeros, mut log) = (0usize, pi.ln());
                let mut factor = |f: f64| {
                    if f > 0.0 {
                        log += f.ln();
                    } else {
                        zeros += 1;
                    }
                };
                for k in known {
                    factor(theta[k]);
                }
                for n in denied {
                    factor(1.0 - theta[n]);
                }
                (zeros, log)
            })
            .collect();
        let fewest = terms
            .iter()
            .zip(&self.weights)
            .filter(|(_, &pi)| pi > 0.0)
            .map(|((zeros, _), _)| *zeros)
            .min()
            .unwrap_or(0);
        let top = terms
            .iter()
            .filter(|(zeros, log)| *zeros == fewest && *log > f64::NEG_INFINITY)
            .map(|(_, log)| *log)
            .fold(f64::NEG_INFINITY, f64::max);
        let mut weights: Vec<f64> = terms
            .iter()
            .map(|&(zeros, log)| {
                if zeros == fewest && log > f64::NEG_INFINITY {
                    (log - top).exp()
                } else {
                    0.0
                }
            })
            .collect();
        let total: f64 = weights.iter().sum();
        if total > 0.0 {
            for w in &mut weights {
                *w /= total;
            }
        }
        weights
    }

    /// `Σ_c w_c θ[c][q]` for class weights `w` from [`Mixture::class_weights`].
    pub fn predictive_with(&self, weights: &[f64], q: CandidateIndex) -> f64 {
        if self.classes() == 1 {
            return self.theta[0][q];
        }
        let p: f64 = weights.iter().zip(&self.theta).map(|(w, t)| w * t[q]).sum();
        p.clamp(0.0, 1.0)
    }

    /// `p(q | K, N)`, the posterior predictive. O(C · |K ∪ N|).
    pub fn predictive(&self, q: CandidateIndex, known: CandidateSet, denied: CandidateSet) -> f64 {
        self.predictive_with(&self.class_weights(known, denied), q)
    }

    /// Whether `a` and `b` have the same `θ` in every class.
    pub fn same_theta(&self, a: CandidateIndex, b: CandidateIndex) -> bool {
        self.theta.iter().all(|t| t[a] == t[b])
    }
}
