//! The fit of a [`Mixture`] to finished sessions: MAP
//! expectation–maximisation on partial answer vectors, `C` from 1 to 4 by
//! BIC.
//!
//! A session is its final knowledge state `(K, N)`: the candidates it
//! confirmed and denied, the others unanswered. The strategy picks what to
//! ask from earlier answers only, so unanswered candidates are missing at
//! random and the likelihood of the observed answers is the objective:
//! `L = Σ_i ln Σ_c π[c] Π_{k∈K_i} θ[c][k] Π_{n∈N_i} (1 − θ[c][n])`.
//!
//! - **Priors.** Each `θ[c][q]` has a Beta(`a_q`, `b_q`) prior with
//!   `a_q = α·p0(q)`, `b_q = α·(1 − p0(q))`, `p0` the declared prior with
//!   `p0` clamped to `[ε, 1 − ε]` (`ε` = [`EDGE`]) so both parameters stay
//!   positive and the prior proper; `π` has Dirichlet(1, …, 1), a constant.
//!   The log posterior maximised is `L + Σ_{c,q} (a_q − 1) ln θ[c][q] +
//!   (b_q − 1) ln(1 − θ[c][q])` (its constants left out).
//! - **The box.** Where `a_q < 1` the Beta density is unbounded at 0, so a
//!   MAP on `[0, 1]` need not exist; `θ` is kept in `[ε, 1 − ε]` and the
//!   M-step is the exact maximiser over that box of `A ln θ + B ln(1 − θ)`
//!   (`A`, `B` the expected yes and no counts plus `a − 1`, `b − 1`): the
//!   stationary point `A / (A + B)` where both are positive, else an end,
//!   and the clamped `p0` where the objective is flat (`A = B = 0`: never
//!   answered under a uniform prior). Each step being exact, the log
//!   posterior never falls between iterations. A candidate nobody answered
//!   keeps the prior's MAP on the box.
//! - **Start.** Deterministic and data-driven, to break the classes'
//!   symmetry: the first seed is the first session (in the given order)
//!   with the most answers; each next seed the session farthest from the
//!   seeds so far (the most answers contradicting its nearest seed, ties to
//!   the earliest). Class `c` starts at `θ` = 3/4 where seed `c` said yes,
//!   1/4 where it said no and the clamped `p0` elsewhere, with equal
//!   weights; ten rounds of hard assignment (each session wholly to its
//!   most likely class, ties to the first, then the M-step) pull the
//!   classes apart, and EM begins with the E-step from there. A class
//!   that a round leaves without sessions keeps weight 0 (EM cannot revive
//!   it): BIC counts the parameters it does not use, so it never prefers
//!   that fit to an equally good one with fewer classes.
//! - **Stop.** When the log posterior rises by less than 1e-9 of its
//!   magnitude, or after [`MAX_ITERATIONS`] M-steps.
//! - **Choice of `C`.** The lowest `BIC = −2 L + (C·|H| + C − 1) ln n`
//!   over `C` = 1..=4, ties to the smaller `C`; with no sessions, the
//!   declared prior itself.
//!
//! Identical sessions are counted once with their multiplicity, in order of
//! first appearance, so a refit costs O(iterations · P · C · |H|) for the
//! `P` distinct answer patterns, and the same sessions in the same order
//! give a bit-identical fit.

use rustc_hash::FxHashMap;

use super::mixture::Mixture;
use crate::sets::CandidateSet;

/// How far inside (0, 1) the clamped `p0` and the fitted `θ` stay.
pub const EDGE: f64 = 1e-6;

/// The most M-steps of one fit.
pub const MAX_ITERATIONS: usize = 500;

/// Rounds of hard assignment before EM (see the module doc).
const HARD_ROUNDS: usize = 10;

/// The largest number of classes tried.
pub const MAX_CLASSES: usize = 4;

/// The chosen fit.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// The fitted mixture.
    pub mixture: Mixture,
    /// `L` of the sessions under it (0 with no sessions).
    pub log_likelihood: f64,
    /// Its BIC (0 with no sessions).
    pub bic: f64,
}

/// The fit with a fixed number of classes.
#[derive(Debug, Clone, PartialEq)]
pub struct ClassFit {
    /// The fitted mixture.
    pub mixture: Mixture,
    /// `L` at the end.
    pub log_likelihood: f64,
    /// The log posterior after each M-step, in order.
    pub log_posterior: Vec<f64>,
}

/// The mixture that best explains `sessions` (each `(confirmed, denied)`)
/// by BIC, for candidates with declared prior `prior` and a Beta prior of
/// strength `strength` (> 0) around it.
pub fn fit(sessions: &[(CandidateSet, CandidateSet)], prior: &[f64], strength: f64) -> Fit {
    if sessions.is_empty() {
        return Fit {
            mixture: Mixture::independent(prior),
            log_likelihood: 0.0,
            bic: 0.0,
        };
    }
    let data = Data::new(sessions, prior, strength);
    let ln_n = (sessions.len() as f64).ln();
    let mut best: Option<Fit> = None;
    for classes in 1..=MAX_CLASSES {
        let fitted = data.em(classes);
        let parameters = (classes * prior.len() + classes - 1) as f64;
        let bic = -2.0 * fitted.log_likelihood + parameters * ln_n;
        if best.as_ref().is_none_or(|b| bic < b.bic) {
            best = Some(Fit {
                mixture: fitted.mixture,
                log_likelihood: fitted.log_likelihood,
                bic,
            });
        }
    }
    best.expect("at least one class count")
}

/// The MAP fit with exactly `classes` (≥ 1) classes, as [`fit`] runs it.
pub fn fit_classes(
    sessions: &[(CandidateSet, CandidateSet)],
    prior: &[f64],
    strength: f64,
    classes: usize,
) -> ClassFit {
    Data::new(sessions, prior, strength).em(classes.max(1))
}

/// The sessions as distinct patterns, and the prior's parameters.
struct Data {
    /// `(confirmed, denied, how many sessions)`, in order of first appearance.
    patterns: Vec<(CandidateSet, CandidateSet, f64)>,
    sessions: f64,
    /// Clamped `p0`.
    p0: Vec<f64>,
    /// `a − 1`, `b − 1` per candidate.
    shape: Vec<(f64, f64)>,
}

impl Data {
    fn new(sessions: &[(CandidateSet, CandidateSet)], prior: &[f64], strength: f64) -> Data {
        let mut index: FxHashMap<(CandidateSet, CandidateSet), usize> = FxHashMap::default();
        let mut patterns: Vec<(CandidateSet, CandidateSet, f64)> = Vec::new();
        let all = CandidateSet::full(prior.len());
        for &(known, denied) in sessions {
            let (known, denied) = (known.intersection(all), denied.intersection(all));
            let at = *index.entry((known, denied)).or_insert_with(|| {
                patterns.push((known, denied, 0.0));
                patterns.len() - 1
            });
            patterns[at].2 += 1.0;
        }
        let p0: Vec<f64> = prior.iter().map(|&p| clamp(p)).collect();
        let shape = p0
            .iter()
            .map(|&p| (strength * p - 1.0, strength * (1.0 - p) - 1.0))
            .collect();
        Data {
            patterns,
            sessions: sessions.len() as f64,
            p0,
            shape,
        }
    }

    fn width(&self) -> usize {
        self.p0.len()
    }

    /// EM from the deterministic start.
    fn em(&self, classes: usize) -> ClassFit {
        let mut mixture = self.start(classes);
        let mut responsibilities = vec![0.0; self.patterns.len() * classes];
        for _ in 0..HARD_ROUNDS {
            self.e_step(&mixture, &mut responsibilities);
            harden(&mut responsibilities, classes);
            mixture = self.m_step(classes, &responsibilities);
        }
        self.e_step(&mixture, &mut responsibilities);
        let mut log_posterior = Vec::new();
        let mut log_likelihood;
        loop {
            mixture = self.m_step(classes, &responsibilities);
            log_likelihood = self.e_step(&mixture, &mut responsibilities);
            let current = log_likelihood + self.log_prior(&mixture);
            let previous = log_posterior.last().copied();
            log_posterior.push(current);
            let converged = previous.is_some_and(|p: f64| current - p < 1e-9 * p.abs());
            if converged || log_posterior.len() >= MAX_ITERATIONS {
                break;
            }
        }
        ClassFit {
            mixture,
            log_likelihood,
            log_posterior,
        }
    }

    /// The seeded mixture of the module doc.
    fn start(&self, classes: usize) -> Mixture {
        let mut seeds: Vec<usize> = Vec::with_capacity(classes);
        if let Some(first) = (0..self.patterns.len())
            .rev()
            .max_by_key(|&i| self.patterns[i].0.len() + self.patterns[i].1.len())
        {
            seeds.push(first);
        }
        let disagreements = |i: usize, j: usize| {
            let (a, b) = (&self.patterns[i], &self.patterns[j]);
            a.0.intersection(b.1).len() + a.1.intersection(b.0).len()
        };
        while seeds.len() < classes && !seeds.is_empty() {
            let mut best = (0, 0usize);
            for i in 0..self.patterns.len() {
                let nearest = seeds
                    .iter()
                    .map(|&s| disagreements(i, s))
                    .min()
                    .unwrap_or(0);
                if nearest > best.1 {
                    best = (i, nearest);
                }
            }
            seeds.push(best.0);
        }
        let theta = (0..classes)
            .map(|c| {
                let seed = seeds.get(c).map(|&s| self.patterns[s]);
                (0..self.width())
                    .map(|q| match seed {
                        Some((known, _, _)) if known.contains(q) => 0.75,
                        Some((_, denied, _)) if denied.contains(q) => 0.25,
                        _ => self.p0[q],
                    })
                    .collect()
            })
            .collect();
        Mixture {
            weights: vec![1.0 / classes as f64; classes],
            theta,
        }
    }

    /// Fills the responsibilities (per pattern, per class) and returns `L`.
    fn e_step(&self, mixture: &Mixture, responsibilities: &mut [f64]) -> f64 {
        let classes = mixture.classes();
        let logs: Vec<(f64, Vec<f64>, Vec<f64>)> = mixture
            .weights
            .iter()
            .zip(&mixture.theta)
            .map(|(&pi, theta)| {
                (
                    pi.ln(),
                    theta.iter().map(|t| t.ln()).collect(),
                    theta.iter().map(|t| (1.0 - t).ln()).collect(),
                )
            })
            .collect();
        let mut total = 0.0;
        let mut log = vec![0.0; classes];
        for (i, &(known, denied, count)) in self.patterns.iter().enumerate() {
            for (c, (log_pi, yes, no)) in logs.iter().enumerate() {
                let mut l = *log_pi;
                for k in known {
                    l += yes[k];
                }
                for n in denied {
                    l += no[n];
                }
                log[c] = l;
            }
            let top = log.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let row = &mut responsibilities[i * classes..(i + 1) * classes];
            let mut sum = 0.0;
            for (r, &l) in row.iter_mut().zip(&log) {
                *r = (l - top).exp();
                sum += *r;
            }
            for r in row.iter_mut() {
                *r /= sum;
            }
            total += count * (top + sum.ln());
        }
        total
    }

    /// The exact maximiser of the expected complete log posterior.
    fn m_step(&self, classes: usize, responsibilities: &[f64]) -> Mixture {
        let width = self.width();
        let mut mass = vec![0.0; classes];
        let mut yes = vec![vec![0.0; width]; classes];
        let mut no = vec![vec![0.0; width]; classes];
        for (i, &(known, denied, count)) in self.patterns.iter().enumerate() {
            for c in 0..classes {
                let r = count * responsibilities[i * classes + c];
                mass[c] += r;
                for k in known {
                    yes[c][k] += r;
                }
                for n in denied {
                    no[c][n] += r;
                }
            }
        }
        let weights = mass.iter().map(|m| m / self.sessions).collect();
        let theta = (0..classes)
            .map(|c| {
                (0..width)
                    .map(|q| {
                        let (a, b) = self.shape[q];
                        box_maximiser(yes[c][q] + a, no[c][q] + b, self.p0[q])
                    })
                    .collect()
            })
            .collect();
        Mixture { weights, theta }
    }

    fn log_prior(&self, mixture: &Mixture) -> f64 {
        mixture
            .theta
            .iter()
            .flat_map(|theta| theta.iter().zip(&self.shape))
            .map(|(&t, &(a, b))| a * t.ln() + b * (1.0 - t).ln())
            .sum()
    }
}

/// Each row's whole responsibility to its most likely class, ties to the
/// first.
fn harden(responsibilities: &mut [f64], classes: usize) {
    for row in responsibilities.chunks_mut(classes) {
        let mut best = 0;
        for c in 1..classes {
            if row[c] > row[best] {
                best = c;
            }
        }
        for (c, r) in row.iter_mut().enumerate() {
            *r = if c == best { 1.0 } else { 0.0 };
        }
    }
}

fn clamp(p: f64) -> f64 {
    if p.is_nan() {
        0.5
    } else {
        p.clamp(EDGE, 1.0 - EDGE)
    }
}

/// The `θ` in `[EDGE, 1 − EDGE]` maximising `A ln θ + B ln(1 − θ)`; among
/// equal values the first of: `p0`, the stationary point, the lower end,
/// the upper end.
fn box_maximiser(a: f64, b: f64, p0: f64) -> f64 {
    let f = |t: f64| a * t.ln() + b * (1.0 - t).ln();
    let mut points = vec![p0];
    if a > 0.0 && b > 0.0 {
        points.push(clamp(a / (a + b)));
    }
    points.extend([EDGE, 1.0 - EDGE]);
    let mut best = (points[0], f(points[0]));
    for &t in &points[1..] {
        let v = f(t);
        if v > best.1 {
            best = (t, v);
        }
    }
    best.0
}
