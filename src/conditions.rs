//! A scenario's conditions (docs/api.md, Conditions): the variants of its
//! strategy that one study compares, each a name, the options it sets and
//! whether it learns; and the permuted blocks that assign each join to one.
//! A scenario without conditions has one, [`DEFAULT_CONDITION`].

use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha20Rng;
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

use implicit_goals_core::fields::{pointer_join, FieldWarning};
use implicit_goals_core::FieldError;

use crate::keys;

/// The one condition of a scenario that names none.
pub const DEFAULT_CONDITION: &str = "default";

/// The fields of a scenario request that [`Conditions`] reads.
pub const FIELDS: [&str; 2] = ["conditions", "replace_abandoned"];

/// The options a condition may set: the rest are the scenario's, since
/// the analysis all conditions share depends on them.
pub const CONDITION_OPTIONS: [&str; 7] = [
    "strategy",
    "prior",
    "priors",
    "cost",
    "costs",
    "not_sure_rate",
    "question_price",
];

/// The options only a scenario sets.
const SCENARIO_OPTIONS: [&str; 2] = ["achievement", "discount"];

/// The fewest and most conditions a scenario names.
const CONDITIONS_RANGE: std::ops::RangeInclusive<usize> = 2..=8;

/// One condition as its scenario's request names it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Condition {
    /// Its name, unique in the scenario.
    pub name: String,
    /// The options it sets over the scenario's.
    #[serde(default, skip_serializing_if = "Map::is_empty")]
    pub options: Map<String, Value>,
    /// Whether it learns its prior; absent, as the scenario does.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub learn: Option<bool>,
}

/// A scenario's conditions as its request gave them.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Conditions {
    /// The conditions named; none: the one default condition.
    #[serde(default, rename = "conditions")]
    pub named: Vec<Condition>,
    /// Whether a join after an abandoned session goes to that session's
    /// condition first.
    #[serde(default)]
    pub replace_abandoned: bool,
}

impl Conditions {
    /// Reads `field` (one of [`FIELDS`]) of a scenario request.
    pub fn read(&mut self, field: &str, value: &Value, errors: &mut Vec<FieldError>) {
        match (field, value) {
            ("replace_abandoned", Value::Bool(replace)) => self.replace_abandoned = *replace,
            ("replace_abandoned", _) => errors.push(FieldError::new(
                "/replace_abandoned",
                "replace_abandoned is true or false",
            )),
            _ => {
                if let Some(named) = read_conditions(value, errors) {
                    self.named = named;
                }
            }
        }
    }

    /// How many conditions sessions are assigned to.
    pub fn count(&self) -> usize {
        self.named.len().max(1)
    }

    /// The conditions' names, in the scenario's order.
    pub fn names(&self) -> Vec<String> {
        match self.named.is_empty() {
            true => vec![DEFAULT_CONDITION.to_owned()],
            false => self.named.iter().map(|c| c.name.clone()).collect(),
        }
    }

    /// The position of condition `name`, if the scenario has it.
    pub fn position(&self, name: &str) -> Option<usize> {
        self.names().iter().position(|n| n == name)
    }

    /// Condition `index`'s options over the scenario's, none for the
    /// default condition.
    pub fn condition(&self, index: usize) -> Option<&Condition> {
        self.named.get(index)
    }

    /// Conditions that set the same options and learn alike, in a scenario
    /// that learns or not: each after the first of its kind, at its
    /// pointer. Their sessions are asked alike, so they differ by chance.
    pub fn alike(&self, scenario_learns: bool) -> Vec<FieldWarning> {
        let mut warnings = Vec::new();
        for (i, condition) in self.named.iter().enumerate() {
            let same = |other: &(usize, &Condition)| {
                other.1.options == condition.options
                    && self.learns(other.0, scenario_learns) == self.learns(i, scenario_learns)
            };
            if let Some((_, first)) = self.named.iter().enumerate().take(i).find(same) {
                warnings.push(FieldWarning::new(
                    format!("/conditions/{i}"),
                    format!(
                        "conditions {:?} and {:?} set the same options and learn alike: their \
                         sessions are asked alike, so the study would compare them by chance \
                         alone",
                        first.name, condition.name
                    ),
                ));
            }
        }
        warnings
    }

    /// Whether condition `index` learns, in a scenario that does or not.
    pub fn learns(&self, index: usize, scenario_learns: bool) -> bool {
        (self.named.get(index))
            .and_then(|c| c.learn)
            .unwrap_or(scenario_learns)
    }
}

fn read_conditions(value: &Value, errors: &mut Vec<FieldError>) -> Option<Vec<Condition>> {
    let Value::Array(items) = value else {
        errors.push(FieldError::new(
            "/conditions",
            "conditions is a list of 2 to 8 conditions, each {\"name\", \"options\"?, \"learn\"?}",
        ));
        return None;
    };
    if !CONDITIONS_RANGE.contains(&items.len()) {
        errors.push(FieldError::new(
            "/conditions",
            format!("a scenario has 2 to 8 conditions, got {}", items.len()),
        ));
        return None;
    }
    let before = errors.len();
    let mut named: Vec<Condition> = Vec::with_capacity(items.len());
    for (i, item) in items.iter().enumerate() {
        if let Some(condition) = read_condition(&format!("/conditions/{i}"), item, errors) {
            if named.iter().any(|c| c.name == condition.name) {
                errors.push(FieldError::new(
                    format!("/conditions/{i}/name"),
                    format!("another condition is named {:?}", condition.name),
                ));
            }
            named.push(condition);
        }
    }
    (errors.len() == before).then_some(named)
}

fn read_condition(at: &str, value: &Value, errors: &mut Vec<FieldError>) -> Option<Condition> {
    let Value::Object(object) = value else {
        errors.push(FieldError::new(
            at,
            "a condition is an object {\"name\", \"options\"?, \"learn\"?}",
        ));
        return None;
    };
    let before = errors.len();
    let name = match object.get("name") {
        Some(Value::String(name)) if (1..=64).contains(&name.chars().count()) => name.clone(),
        _ => {
            errors.push(FieldError::new(
                format!("{at}/name"),
                "a condition's name is a string of 1 to 64 characters",
            ));
            String::new()
        }
    };
    let learn = match object.get("learn") {
        None => None,
        Some(Value::Bool(learn)) => Some(*learn),
        Some(_) => {
            errors.push(FieldError::new(
                format!("{at}/learn"),
                "learn is true or false",
            ));
            None
        }
    };
    let options = match object.get("options") {
        None => Map::new(),
        Some(Value::Object(options)) => {
            for key in options.keys() {
                if CONDITION_OPTIONS.contains(&key.as_str()) {
                    continue;
                }
                let message = if SCENARIO_OPTIONS.contains(&key.as_str()) {
                    format!(
                        "a condition sets only strategy, prior, priors, cost, costs, \
                         not_sure_rate and question_price; {key} is the scenario's, the same for every condition: set it in \
                         the scenario's options"
                    )
                } else {
                    format!(
                        "unknown option `{key}`: a condition sets only strategy, prior, \
                         priors, cost, costs, not_sure_rate and question_price"
                    )
                };
                errors.push(FieldError::new(
                    pointer_join(&format!("{at}/options"), key),
                    message,
                ));
            }
            options.clone()
        }
        Some(_) => {
            errors.push(FieldError::new(
                format!("{at}/options"),
                "a condition's options are an object",
            ));
            Map::new()
        }
    };
    for key in object.keys() {
        if !["name", "options", "learn"].contains(&key.as_str()) {
            errors.push(FieldError::new(
                pointer_join(at, key),
                format!("unknown field `{key}`, expected `name`, `options` or `learn`"),
            ));
        }
    }
    (errors.len() == before).then_some(Condition {
        name,
        options,
        learn,
    })
}

/// A session request's JSON object with `condition`'s options set over its
/// own.
pub fn with_condition(
    mut request: Map<String, Value>,
    condition: &Condition,
) -> Map<String, Value> {
    let options = request
        .entry("options")
        .or_insert_with(|| Value::Object(Map::new()));
    if let Value::Object(options) = options {
        for (key, value) in &condition.options {
            options.insert(key.clone(), value.clone());
        }
    }
    request
}

/// Which condition each join of a scenario goes to: the joins, in the
/// order they commit, cut into blocks of `k`, each block assigning every
/// condition once in an order drawn for that block from the scenario's
/// secret (so every process draws the same order, and no one without the
/// secret can foresee it).
#[derive(Clone)]
pub struct BlockOrder {
    secret: String,
    conditions: usize,
}

impl std::fmt::Debug for BlockOrder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // The secret is never printed.
        (f.debug_struct("BlockOrder"))
            .field("conditions", &self.conditions)
            .finish_non_exhaustive()
    }
}

impl BlockOrder {
    /// The order of a scenario with `secret` and `conditions` conditions.
    pub fn new(secret: &str, conditions: usize) -> Self {
        BlockOrder {
            secret: secret.to_owned(),
            conditions: conditions.max(1),
        }
    }

    /// The condition of join `join` (0 for the first).
    pub fn condition_of(&self, join: u64) -> usize {
        let k = self.conditions as u64;
        self.block(join / k)[(join % k) as usize]
    }

    /// Block `block`'s order of the conditions.
    pub fn block(&self, block: u64) -> Vec<usize> {
        let mut order: Vec<usize> = (0..self.conditions).collect();
        let mut random = ChaCha20Rng::from_seed(keys::block_seed(&self.secret, block));
        order.shuffle(&mut random);
        order
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_block_assigns_each_condition_once() {
        for k in 1..=8 {
            let order = BlockOrder::new("a secret", k);
            for block in 0..50u64 {
                let mut seen: Vec<usize> = (0..k as u64)
                    .map(|j| order.condition_of(block * k as u64 + j))
                    .collect();
                seen.sort_unstable();
                assert_eq!(seen, (0..k).collect::<Vec<_>>(), "k {k}, block {block}");
            }
        }
    }

    #[test]
    fn the_blocks_differ_and_depend_on_the_secret() {
        let (a, b) = (BlockOrder::new("one", 3), BlockOrder::new("two", 3));
        let orders = |o: &BlockOrder| (0..30).map(|n| o.block(n)).collect::<Vec<_>>();
        let distinct: std::collections::HashSet<_> = orders(&a).into_iter().collect();
        // Thirty draws of six orders come out the same every time with
        // probability 6^-29.
        assert!(distinct.len() > 1);
        assert_ne!(orders(&a), orders(&b));
        assert_eq!(orders(&a), orders(&BlockOrder::new("one", 3)));
    }

    #[test]
    fn a_condition_sets_only_its_options() {
        let mut errors = Vec::new();
        let value = serde_json::json!([
            {"name": "a", "options": {"discount": 0.5}},
            {"name": "a", "colour": 1},
        ]);
        assert!(read_conditions(&value, &mut errors).is_none());
        let pointers: Vec<&str> = errors.iter().map(|e| e.pointer.as_str()).collect();
        assert_eq!(
            pointers,
            ["/conditions/0/options/discount", "/conditions/1/colour"]
        );
        errors.clear();
        let value = serde_json::json!([{"name": "a"}, {"name": "a"}]);
        read_conditions(&value, &mut errors);
        assert_eq!(errors[0].pointer, "/conditions/1/name");
        errors.clear();
        read_conditions(&serde_json::json!([{"name": "a"}]), &mut errors);
        assert_eq!(errors[0].pointer, "/conditions");
        errors.clear();
        let value = serde_json::json!([{"name": "a", "options": {"strategey": "query_all"}}, {"name": "b"}]);
        read_conditions(&value, &mut errors);
        assert!(
            errors[0].message.starts_with("unknown option `strategey`"),
            "{errors:?}"
        );
    }

    #[test]
    fn conditions_alike_are_told() {
        let mut errors = Vec::new();
        let value = serde_json::json!([
            {"name": "a"},
            {"name": "b", "learn": true},
            {"name": "c", "options": {"prior": 0.3}},
            {"name": "d", "learn": false},
            {"name": "e", "options": {"prior": 0.3}, "learn": true},
        ]);
        let conditions = Conditions {
            named: read_conditions(&value, &mut errors).unwrap(),
            replace_abandoned: false,
        };
        let pointers = |learns| -> Vec<String> {
            conditions
                .alike(learns)
                .into_iter()
                .map(|w| w.pointer)
                .collect()
        };
        // d is a; in a scenario that learns, b is a and e is c.
        assert_eq!(pointers(false), ["/conditions/3"]);
        assert_eq!(pointers(true), ["/conditions/1", "/conditions/4"]);
    }
}
