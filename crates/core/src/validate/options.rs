//! Session options (docs/api.md, Options) with their defaults, validated against the
//! state space.

use std::collections::HashMap;

use crate::fields::{pointer_join, FieldError};
use crate::input::{Achievement, IdMap, OptionsInput, PriorInput, StrategyKind};

/// Default discount.
pub const DEFAULT_DISCOUNT: f64 = 0.95;
/// Default probability that a candidate is a true subgoal.
pub const DEFAULT_PRIOR: f64 = 0.5;
/// Default cost of one question.
pub const DEFAULT_COST: f64 = 1.0;

/// Where `p(q)` comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Prior {
    /// The same probability for every candidate.
    Fixed(f64),
    /// The share of distinct human models in which the candidate is a bottleneck.
    Frequency,
}

/// Resolved options, every default filled in.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Achievability mode.
    pub achievement: Achievement,
    /// Discount in (0, 1).
    pub discount: f64,
    /// Query strategy.
    pub strategy: StrategyKind,
    /// Default prior.
    pub prior: Prior,
    /// Per-state priors: (id, state index, probability), in request order.
    pub priors: Vec<(String, u32, f64)>,
    /// Default question cost.
    pub cost: f64,
    /// Per-state costs: (id, state index, cost), in request order.
    pub costs: Vec<(String, u32, f64)>,
    /// The chance that a person answers "not sure", in [0, 1).
    pub not_sure_rate: f64,
    /// The price of a unit of question cost in units of value, `λ ≥ 0`;
    /// `None`: the rule that stops once every possible subgoal can be
    /// honoured.
    pub question_price: Option<f64>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            achievement: Achievement::Possible,
            discount: DEFAULT_DISCOUNT,
            strategy: StrategyKind::Optimal,
            prior: Prior::Fixed(DEFAULT_PRIOR),
            priors: Vec::new(),
            cost: DEFAULT_COST,
            costs: Vec::new(),
            not_sure_rate: 0.0,
            question_price: None,
        }
    }
}

fn open_unit(value: f64) -> bool {
    value > 0.0 && value < 1.0
}

fn positive(value: f64) -> bool {
    value > 0.0 && value.is_finite()
}

/// Resolves options against the state space; errors point under `/options`.
pub fn resolve_options(
    input: Option<&OptionsInput>,
    index: &HashMap<String, u32>,
    errors: &mut Vec<FieldError>,
) -> Option<Options> {
    let before = errors.len();
    let mut options = Options::default();
    let Some(input) = input else {
        return Some(options);
    };
    if let Some(a) = input.achievement {
        options.achievement = a;
    }
    if let Some(s) = input.strategy {
        options.strategy = s;
    }
    if let Some(d) = input.discount {
        if open_unit(d) {
            options.discount = d;
        } else {
            errors.push(FieldError::new(
                "/options/discount",
                format!("the discount must be in (0, 1), got {d}"),
            ));
        }
    }
    match &input.prior {
        None => {}
        Some(PriorInput::Probability(p)) if open_unit(*p) => options.prior = Prior::Fixed(*p),
        Some(PriorInput::Probability(p)) => errors.push(FieldError::new(
            "/options/prior",
            format!("the prior must be a probability in (0, 1) or \"frequency\", got {p}"),
        )),
        Some(PriorInput::Named(name)) if name == "frequency" => options.prior = Prior::Frequency,
        Some(PriorInput::Named(name)) => errors.push(FieldError::new(
            "/options/prior",
            format!("the prior must be a probability in (0, 1) or \"frequency\", got {name:?}"),
        )),
    }
    if let Some(c) = input.cost {
        if positive(c) {
            options.cost = c;
        } else {
            errors.push(FieldError::new(
                "/options/cost",
                format!("the cost must be > 0, got {c}"),
            ));
        }
    }
    if let Some(r) = input.not_sure_rate {
        if (0.0..1.0).contains(&r) {
            options.not_sure_rate = r;
        } else {
            errors.push(FieldError::new(
                "/options/not_sure_rate",
                format!("the rate of \"not sure\" answers must be in [0, 1), got {r}"),
            ));
        }
    }
    if let Some(price) = input.question_price {
        if price >= 0.0 && price.is_finite() {
            options.question_price = Some(price);
        } else {
            errors.push(FieldError::new(
                "/options/question_price",
                format!("the price of a question must be a number >= 0 or null, got {price}"),
            ));
        }
    }
    options.priors = resolve_id_map(
        input.priors.as_ref(),
        index,
        "/options/priors",
        open_unit,
        "a probability in (0, 1)",
        errors,
    );
    options.costs = resolve_id_map(
        input.costs.as_ref(),
        index,
        "/options/costs",
        positive,
        "a cost > 0",
        errors,
    );
    (errors.len() == before).then_some(options)
}

fn resolve_id_map(
    map: Option<&IdMap>,
    index: &HashMap<String, u32>,
    at: &str,
    valid: fn(f64) -> bool,
    what: &str,
    errors: &mut Vec<FieldError>,
) -> Vec<(String, u32, f64)> {
    let mut result = Vec::new();
    for (id, value) in map.map(|m| m.0.as_slice()).unwrap_or_default() {
        let entry_at = pointer_join(at, id);
        match index.get(id) {
            None => errors.push(FieldError::new(entry_at, format!("unknown state {id:?}"))),
            Some(_) if !valid(*value) => errors.push(FieldError::new(
                entry_at,
                format!("must be {what}, got {value}"),
            )),
            Some(&s) => result.push((id.clone(), s, *value)),
        }
    }
    result
}
