//! Wire types: the JSON shapes of a request, its models in every form
//! (tabular, grid and the forms other tools write) and its `options`
//! object (docs/api.md), exactly as clients send them. Nothing here is
//! validated beyond its JSON type. They serialize back to the same shapes,
//! absent fields left out, so a request built here can be posted again.

use std::fmt;

use serde::de::{self, MapAccess, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::shapes::{present, reject_other_shapes, wrong_shape, ObjectOnly};

/// The body of `POST /v1/sessions`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a session request: an object with `robot`, `humans` and optional `options`"
)]
pub struct SessionRequest {
    /// The robot's model.
    #[serde(deserialize_with = "model")]
    pub robot: ModelInput,
    /// The possible human models, in order; `bottleneck_in` indexes them.
    #[serde(deserialize_with = "models")]
    pub humans: Vec<ModelInput>,
    /// Options; every field has a default.
    #[serde(
        default,
        deserialize_with = "present",
        skip_serializing_if = "Option::is_none"
    )]
    pub options: Option<OptionsInput>,
}

impl SessionRequest {
    /// Every model with its pointer: the robot (`/robot`), then the humans
    /// (`/humans/0`, …).
    pub fn models(&self) -> impl Iterator<Item = (String, &ModelInput)> {
        std::iter::once(("/robot".to_owned(), &self.robot)).chain(
            self.humans
                .iter()
                .enumerate()
                .map(|(i, h)| (format!("/humans/{i}"), h)),
        )
    }
}

/// What a model is, for messages about a value that is not one.
const A_MODEL: &str = "a model (an object with `states`, `start`, `goals` and `transitions`, \
                       or with `grid`, `gymnasium`, `drn` or `prism`)";

/// The robot's model: an object.
fn model<'de, D: Deserializer<'de>>(deserializer: D) -> Result<ModelInput, D::Error> {
    deserializer.deserialize_any(ObjectOnly::new(A_MODEL))
}

/// One model of an array, an object.
struct ModelSeed;

impl<'de> de::DeserializeSeed<'de> for ModelSeed {
    type Value = ModelInput;

    fn deserialize<D: Deserializer<'de>>(self, deserializer: D) -> Result<ModelInput, D::Error> {
        model(deserializer)
    }
}

/// The human models: an array of objects.
fn models<'de, D: Deserializer<'de>>(deserializer: D) -> Result<Vec<ModelInput>, D::Error> {
    struct Models;
    const MODELS: &str = "an array of models";
    impl Models {
        fn shape(&self) -> &'static str {
            MODELS
        }
    }
    impl<'de> Visitor<'de> for Models {
        type Value = Vec<ModelInput>;

        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str(MODELS)
        }

        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
            let mut models = Vec::with_capacity(seq.size_hint().unwrap_or(0).min(1024));
            while let Some(model) = seq.next_element_seed(ModelSeed)? {
                models.push(model);
            }
            Ok(models)
        }

        fn visit_map<A: MapAccess<'de>>(self, _: A) -> Result<Self::Value, A::Error> {
            Err(wrong_shape(MODELS, "an object"))
        }

        reject_other_shapes!();
    }
    deserializer.deserialize_any(Models)
}

/// A model in either the tabular or the grid form.
///
/// One struct rather than an untagged enum so that a wrong field is
/// reported where it is, not as "matches no variant".
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a model: an object with `states`, `start`, `goals` and `transitions`, or with `grid`, `gymnasium`, `drn` or `prism`"
)]
pub struct ModelInput {
    /// Tabular: the state list (humans may omit it).
    #[serde(
        default,
        deserialize_with = "present",
        skip_serializing_if = "Option::is_none"
    )]
    pub states: Option<Vec<StateInput>>,
    /// Tabular: the start state id (humans may omit it).
    #[serde(
        default,
        deserialize_with = "present",
        skip_serializing_if = "Option::is_none"
    )]
    pub start: Option<String>,
    /// Tabular: the goal state ids (humans may omit them).
    #[serde(
        default,
        deserialize_with = "present",
        skip_serializing_if = "Option::is_none"
    )]
    pub goals: Option<Vec<String>>,
    /// Tabular: the transitions.
    #[serde(
        default,
        deserialize_with = "present",
        skip_serializing_if = "Option::is_none"
    )]
    pub transitions: Option<Vec<TransitionInput>>,
    /// Grid form.
    #[serde(
        default,
        deserialize_with = "present",
        skip_serializing_if = "Option::is_none"
    )]
    pub grid: Option<GridInput>,
    /// gymnasium's `P` table (docs/api.md, Models).
    #[serde(
        default,
        deserialize_with = "present",
        skip_serializing_if = "Option::is_none"
    )]
    pub gymnasium: Option<GymnasiumInput>,
    /// Storm's DRN export, the whole file (docs/api.md, Models).
    #[serde(
        default,
        deserialize_with = "present",
        skip_serializing_if = "Option::is_none"
    )]
    pub drn: Option<String>,
    /// PRISM's explicit export (docs/api.md, Models).
    #[serde(
        default,
        deserialize_with = "present",
        skip_serializing_if = "Option::is_none"
    )]
    pub prism: Option<PrismInput>,
    /// The label of goal states in `drn` and `prism` (default `goal`).
    #[serde(
        default,
        deserialize_with = "present",
        skip_serializing_if = "Option::is_none"
    )]
    pub goal_label: Option<String>,
    /// A name for a person ("walks over the bridge"), 1..128 characters;
    /// it changes nothing in the computation.
    #[serde(
        default,
        deserialize_with = "present",
        skip_serializing_if = "Option::is_none"
    )]
    pub name: Option<String>,
}

/// A state: a bare id or an object with a label and description.
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum StateInput {
    /// `"lobby"`
    Id(String),
    /// `{"id": "bridge", "label": "the river bridge"}`
    Object(StateObject),
}

/// By hand rather than untagged, so that an error inside a state object
/// (a `null` label, an unknown field) points at its field.
impl<'de> Deserialize<'de> for StateInput {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct StateVisitor;
        impl<'de> Visitor<'de> for StateVisitor {
            type Value = StateInput;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a state: an id string or an object with `id`")
            }
            fn visit_str<E: de::Error>(self, id: &str) -> Result<StateInput, E> {
                Ok(StateInput::Id(id.to_owned()))
            }
            fn visit_string<E: de::Error>(self, id: String) -> Result<StateInput, E> {
                Ok(StateInput::Id(id))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<StateInput, A::Error> {
                StateObject::deserialize(de::value::MapAccessDeserializer::new(map))
                    .map(StateInput::Object)
            }
        }
        deserializer.deserialize_any(StateVisitor)
    }
}

/// The object form of a state.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a state object with `id` and optional `label` and `description`"
)]
pub struct StateObject {
    /// Unique id, 1..128 characters.
    pub id: String,
    /// What a front end shows a person.
    #[serde(
        default,
        deserialize_with = "present",
        skip_serializing_if = "Option::is_none"
    )]
    pub label: Option<String>,
    /// Longer text for a person.
    #[serde(
        default,
        deserialize_with = "present",
        skip_serializing_if = "Option::is_none"
    )]
    pub description: Option<String>,
}

/// One `(from, action)` entry with its outcome distribution.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a transition: an object with `from`, `action` and `outcomes`"
)]
pub struct TransitionInput {
    /// Source state id.
    pub from: String,
    /// Action name.
    pub action: String,
    /// Next state id to probability, in the order given.
    pub outcomes: Outcomes,
}

/// An outcome map kept in its JSON order, with duplicate keys rejected
/// (serde's maps would keep only the last one silently).
#[derive(Debug, Clone, Default)]
pub struct Outcomes(pub Vec<(String, f64)>);

impl<'de> Deserialize<'de> for Outcomes {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct OutcomesVisitor;
        impl<'de> Visitor<'de> for OutcomesVisitor {
            type Value = Outcomes;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("an object mapping state ids to probabilities")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Outcomes, A::Error> {
                let mut entries: Vec<(String, f64)> = Vec::new();
                while let Some(key) = map.next_key::<String>()? {
                    if entries.iter().any(|(k, _)| *k == key) {
                        return Err(de::Error::custom(format!("duplicate outcome `{key}`")));
                    }
                    let probability: f64 = map.next_value()?;
                    entries.push((key, probability));
                }
                Ok(Outcomes(entries))
            }
        }
        deserializer.deserialize_map(OutcomesVisitor)
    }
}

impl Serialize for Outcomes {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_map(self.0.iter().map(|(id, p)| (id, p)))
    }
}

/// The grid form (docs/api.md, Models).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a grid: an object with `rows` and optional `slip` and `puddle_slip`"
)]
pub struct GridInput {
    /// One string per row; see [`crate::grid`] for the cells.
    pub rows: Vec<String>,
    /// Slip probability on ordinary cells (default 0).
    #[serde(
        default,
        deserialize_with = "present",
        skip_serializing_if = "Option::is_none"
    )]
    pub slip: Option<f64>,
    /// Slip probability on puddle cells (default 0.5).
    #[serde(
        default,
        deserialize_with = "present",
        skip_serializing_if = "Option::is_none"
    )]
    pub puddle_slip: Option<f64>,
}

/// The `options` object of a session request.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields, expecting = "an options object")]
pub struct OptionsInput {
    /// `possible` (default) or `almost_sure`.
    #[serde(
        default,
        deserialize_with = "present",
        skip_serializing_if = "Option::is_none"
    )]
    pub achievement: Option<Achievement>,
    /// Discount in (0, 1), default 0.95.
    #[serde(
        default,
        deserialize_with = "present",
        skip_serializing_if = "Option::is_none"
    )]
    pub discount: Option<f64>,
    /// `optimal` (default) or `query_all`.
    #[serde(
        default,
        deserialize_with = "present",
        skip_serializing_if = "Option::is_none"
    )]
    pub strategy: Option<StrategyKind>,
    /// A probability in (0, 1) or `"frequency"`.
    #[serde(
        default,
        deserialize_with = "present",
        skip_serializing_if = "Option::is_none"
    )]
    pub prior: Option<PriorInput>,
    /// Per candidate id.
    #[serde(
        default,
        deserialize_with = "present",
        skip_serializing_if = "Option::is_none"
    )]
    pub priors: Option<IdMap>,
    /// Cost of a question, > 0, default 1.
    #[serde(
        default,
        deserialize_with = "present",
        skip_serializing_if = "Option::is_none"
    )]
    pub cost: Option<f64>,
    /// Per candidate id.
    #[serde(
        default,
        deserialize_with = "present",
        skip_serializing_if = "Option::is_none"
    )]
    pub costs: Option<IdMap>,
    /// The chance that a person answers "not sure", in [0, 1), default 0.
    #[serde(
        default,
        deserialize_with = "present",
        skip_serializing_if = "Option::is_none"
    )]
    pub not_sure_rate: Option<f64>,
    /// The price of a unit of question cost in units of value, `>= 0`;
    /// absent or `null`: the rule that stops once every possible subgoal
    /// can be honoured.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub question_price: Option<f64>,
}

/// A JSON object from state ids to numbers, in its JSON order.
#[derive(Debug, Clone, Default)]
pub struct IdMap(pub Vec<(String, f64)>);

impl<'de> Deserialize<'de> for IdMap {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        Outcomes::deserialize(deserializer).map(|o| IdMap(o.0))
    }
}

impl Serialize for IdMap {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_map(self.0.iter().map(|(id, x)| (id, x)))
    }
}

/// Which achievability notion the robot must guarantee.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Achievement {
    /// Never reach `Bad`, reach `Good` with positive probability.
    Possible,
    /// Reach `Good` with probability 1.
    AlmostSure,
}

/// How the next question is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StrategyKind {
    /// Minimum expected cost (docs/method.md, The query strategy).
    Optimal,
    /// Every unknown candidate in state order (the paper's baseline).
    QueryAll,
}

/// The `prior` option: a number or the word `frequency`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(untagged, expecting = "a probability in (0, 1) or \"frequency\"")]
pub enum PriorInput {
    /// A fixed probability.
    Probability(f64),
    /// Should be `"frequency"`; anything else is rejected in validation.
    Named(String),
}

/// The `gymnasium` form of a model.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a gymnasium model: an object with `P`, `start` and optional `goals` and `states`"
)]
pub struct GymnasiumInput {
    /// `P[state][action]`: the entries, keys in JSON order.
    #[serde(rename = "P")]
    pub p: OrderedMap<OrderedMap<Vec<GymnasiumEntry>>>,
    /// The start state's number.
    pub start: u64,
    /// Goal state numbers (default: every state entered by a transition
    /// that terminates with a reward > 0).
    #[serde(
        default,
        deserialize_with = "present",
        skip_serializing_if = "Option::is_none"
    )]
    pub goals: Option<Vec<u64>>,
    /// Ids (or `{"id", "label"}` objects) in state order.
    #[serde(
        default,
        deserialize_with = "present",
        skip_serializing_if = "Option::is_none"
    )]
    pub states: Option<Vec<StateInput>>,
}

/// `[probability, next_state, reward, terminated]`.
#[derive(Debug, Clone, Copy, Deserialize, Serialize)]
pub struct GymnasiumEntry(pub f64, pub u64, pub f64, pub bool);

/// A JSON object kept in its order, with duplicate keys rejected.
#[derive(Debug, Clone)]
pub struct OrderedMap<V>(pub Vec<(String, V)>);

impl<'de, V: Deserialize<'de>> Deserialize<'de> for OrderedMap<V> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct MapVisitor<V>(std::marker::PhantomData<V>);
        impl<'de, V: Deserialize<'de>> Visitor<'de> for MapVisitor<V> {
            type Value = OrderedMap<V>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("an object keyed by decimal numbers")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<OrderedMap<V>, A::Error> {
                let mut entries: Vec<(String, V)> = Vec::new();
                while let Some(key) = map.next_key::<String>()? {
                    if entries.iter().any(|(k, _)| *k == key) {
                        return Err(de::Error::custom(format!("duplicate key `{key}`")));
                    }
                    entries.push((key, map.next_value()?));
                }
                Ok(OrderedMap(entries))
            }
        }
        deserializer.deserialize_map(MapVisitor(std::marker::PhantomData))
    }
}

impl<V: Serialize> Serialize for OrderedMap<V> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_map(self.0.iter().map(|(k, v)| (k, v)))
    }
}

/// The `prism` form of a model: the texts of the exported files.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a PRISM explicit model: an object with `tra`, `lab` and optional `sta`"
)]
pub struct PrismInput {
    /// The `.tra` file.
    pub tra: String,
    /// The `.lab` file.
    pub lab: String,
    /// The `.sta` file.
    #[serde(
        default,
        deserialize_with = "present",
        skip_serializing_if = "Option::is_none"
    )]
    pub sta: Option<String>,
}
