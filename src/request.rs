//! Reading the bodies a client posts (a session request, an answer) from
//! JSON bytes, with errors that point at the offending field (RFC 6901)
//! rather than at a line and column.

use serde::de::DeserializeOwned;
use serde::{Deserialize, Deserializer, Serialize};

use implicit_goals_core::fields::pointer_join;
use implicit_goals_core::shapes::{present, ObjectOnly};
use implicit_goals_core::strategy::knowledge::Answer;
use implicit_goals_core::SizeLimits;
use implicit_goals_core::{FieldError, SessionRequest, Task};

use crate::conditions::{self, Conditions};
use crate::participation::{self, Participation};

/// What an answer does to the answers about its candidate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AnswerChange {
    /// The first answer about it (`POST …/answers`).
    Add(Answer),
    /// The answer about it, replacing any before (`PUT …/answers/{state}`).
    Set(Answer),
    /// Withdraws the answer about it (`DELETE …/answers/{state}`).
    Withdraw,
}

impl AnswerChange {
    /// The answer it gives, unless it withdraws one.
    pub fn given(self) -> Option<Answer> {
        match self {
            AnswerChange::Add(answer) | AnswerChange::Set(answer) => Some(answer),
            AnswerChange::Withdraw => None,
        }
    }
}

/// An answer to one candidate, or a change to one: the body of `POST
/// …/answers` ([`read_answer`]) or of `PUT …/answers/{state}`
/// ([`read_change`]), or a `DELETE` of that path.
#[derive(Debug, Clone)]
pub struct AnswerInput {
    /// The candidate's state id.
    pub state: String,
    /// What it does.
    pub change: AnswerChange,
    /// The person's time from seeing the question to answering it, in
    /// milliseconds, as the client measured it: 0..=86,400,000.
    pub response_ms: Option<i64>,
    /// The entity tag a change was made against (`If-Match`).
    pub if_match: Option<String>,
}

/// The body of `POST …/answers` as posted.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct AnswerBody {
    state: String,
    #[serde(default, deserialize_with = "present")]
    is_subgoal: Option<bool>,
    #[serde(default, deserialize_with = "present")]
    not_sure: Option<bool>,
    #[serde(default, deserialize_with = "response_time")]
    response_ms: Option<i64>,
}

/// The body of `PUT …/answers/{state}`: an answer without its candidate,
/// which the path names.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ChangeBody {
    #[serde(default, deserialize_with = "present")]
    is_subgoal: Option<bool>,
    #[serde(default, deserialize_with = "present")]
    not_sure: Option<bool>,
    #[serde(default, deserialize_with = "response_time")]
    response_ms: Option<i64>,
}

/// Reads the body of `POST …/answers`.
pub fn read_answer(bytes: &[u8]) -> Result<AnswerInput, RequestError> {
    let body: AnswerBody = from_json(bytes)?;
    let answer = answer_of(body.is_subgoal, body.not_sure).map_err(invalid)?;
    Ok(AnswerInput {
        state: body.state,
        change: AnswerChange::Add(answer),
        response_ms: body.response_ms,
        if_match: None,
    })
}

/// Reads the body of `PUT …/answers/{state}`.
pub fn read_change(state: &str, bytes: &[u8]) -> Result<AnswerInput, RequestError> {
    let body: ChangeBody = from_json(bytes)?;
    let answer = answer_of(body.is_subgoal, body.not_sure).map_err(invalid)?;
    Ok(AnswerInput {
        state: state.to_owned(),
        change: AnswerChange::Set(answer),
        response_ms: body.response_ms,
        if_match: None,
    })
}

fn invalid(error: FieldError) -> RequestError {
    RequestError::Invalid(vec![error])
}

/// The answer that `is_subgoal` or `not_sure` gives: exactly one of them,
/// and `not_sure` only ever `true`.
pub fn answer_of(is_subgoal: Option<bool>, not_sure: Option<bool>) -> Result<Answer, FieldError> {
    match (is_subgoal, not_sure) {
        (Some(yes), None) => Ok(Answer::from(yes)),
        (None, Some(true)) => Ok(Answer::NotSure),
        (None, Some(false)) => Err(FieldError::new(
            "/not_sure",
            "not_sure is only ever true; a sure answer is is_subgoal: true or false",
        )),
        (Some(_), Some(_)) => Err(FieldError::new(
            "/not_sure",
            "an answer is is_subgoal or not_sure: true, not both",
        )),
        (None, None) => Err(FieldError::new(
            "/is_subgoal",
            "an answer needs is_subgoal (true or false) or not_sure: true",
        )),
    }
}

/// The longest response time an answer may report: a day.
pub const MAX_RESPONSE_MS: u64 = 86_400_000;

/// Reads `response_ms`: an integer from 0 to [`MAX_RESPONSE_MS`].
pub fn response_time<'de, D: Deserializer<'de>>(deserializer: D) -> Result<Option<i64>, D::Error> {
    let value = u64::deserialize(deserializer).map_err(|_| {
        serde::de::Error::custom(format!(
            "response_ms is an integer number of milliseconds from 0 to {MAX_RESPONSE_MS}"
        ))
    })?;
    if value > MAX_RESPONSE_MS {
        return Err(serde::de::Error::custom(format!(
            "response_ms is at most {MAX_RESPONSE_MS} (a day), got {value}"
        )));
    }
    Ok(Some(value as i64))
}

/// Why a body is not a valid request.
#[derive(Debug, Clone, PartialEq)]
pub enum RequestError {
    /// Not JSON at all (HTTP 400).
    Syntax(String),
    /// JSON of the wrong shape, or a model that fails validation (HTTP 422).
    Invalid(Vec<FieldError>),
}

/// Deserializes `bytes` as `T`, mapping a shape error to the pointer of the
/// field where it happened.
pub fn from_json<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, RequestError> {
    let mut deserializer = serde_json::Deserializer::from_slice(bytes);
    let result: Result<T, _> = serde_path_to_error::deserialize(&mut deserializer);
    let value = result.map_err(|e| {
        let pointer = path_to_pointer(e.path());
        let inner = e.into_inner();
        // A shape error can come before a syntax error further on: a body
        // that is not JSON at all is a 400 whatever its shape.
        let well_formed = serde_json::from_slice::<serde::de::IgnoredAny>(bytes).is_ok();
        if inner.is_data() && well_formed {
            RequestError::Invalid(vec![FieldError::new(pointer, strip_position(&inner))])
        } else if well_formed {
            RequestError::Syntax(inner.to_string())
        } else {
            let syntax = serde_json::from_slice::<serde::de::IgnoredAny>(bytes)
                .expect_err("not well-formed");
            RequestError::Syntax(syntax.to_string())
        }
    })?;
    deserializer
        .end()
        .map_err(|e| RequestError::Syntax(e.to_string()))?;
    Ok(value)
}

/// Parses and validates a whole session request within `limits`.
pub fn parse_session_request(
    bytes: &[u8],
    limits: &SizeLimits,
) -> Result<(SessionRequest, Task), RequestError> {
    let WholeRequest(request) = from_json(bytes)?;
    let task = Task::from_request(&request, limits).map_err(RequestError::Invalid)?;
    Ok((request, task))
}

/// Parses and validates a request the store holds (a session's, or with
/// `scenario` a scenario's): it was accepted once, so no size limit applies
/// (limits lowered later never reject it).
pub fn parse_stored_request(
    text: &str,
    scenario: bool,
) -> Result<(SessionRequest, Task), RequestError> {
    if scenario {
        parse_scenario_request(text.as_bytes(), &SizeLimits::NONE)
            .map(|(_, request, task)| (request, task))
    } else {
        parse_session_request(text.as_bytes(), &SizeLimits::NONE)
    }
}

/// What a scenario adds to a session request.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScenarioSettings {
    /// Its name, 1..128 characters.
    pub name: Option<String>,
    /// Whether it learns a prior from its people's answers.
    pub learn: bool,
    /// Finished sessions between two fits, 1..=10,000.
    pub refit_every: u32,
    /// `α`, the weight of the declared prior in a fit: finite, > 0.
    pub prior_strength: f64,
    /// How people take part in it.
    pub participation: Participation,
    /// The conditions its sessions are assigned to.
    pub conditions: Conditions,
}

/// The fields of [`ScenarioSettings`] but its [`Participation`] and
/// [`Conditions`], as a scenario request names them.
const SCENARIO_FIELDS: [&str; 4] = ["name", "learn", "refit_every", "prior_strength"];

/// Finished sessions between two fits unless a scenario says otherwise.
pub const DEFAULT_REFIT_EVERY: u32 = 10;

/// `α` unless a scenario says otherwise.
pub const DEFAULT_PRIOR_STRENGTH: f64 = 2.0;

/// Parses and validates a scenario request: a session request plus the
/// fields of [`ScenarioSettings`], each checked at its pointer.
pub fn parse_scenario_request(
    bytes: &[u8],
    limits: &SizeLimits,
) -> Result<(ScenarioSettings, SessionRequest, Task), RequestError> {
    let mut object = match from_json::<serde_json::Value>(bytes)? {
        serde_json::Value::Object(object) => object,
        _ => {
            // The session request's own message for a body of another shape.
            let (request, task) = parse_session_request(bytes, limits)?;
            return Ok((default_settings(), request, task));
        }
    };
    let mut errors = Vec::new();
    let mut settings = default_settings();
    let extras: Vec<(&str, serde_json::Value)> = (SCENARIO_FIELDS.iter())
        .chain(participation::FIELDS.iter())
        .chain(conditions::FIELDS.iter())
        .filter_map(|&field| object.remove(field).map(|value| (field, value)))
        .collect();
    for (field, value) in extras {
        let pointer = format!("/{field}");
        match (field, &value) {
            ("name", serde_json::Value::String(name))
                if (1..=128).contains(&name.chars().count()) =>
            {
                settings.name = Some(name.clone())
            }
            ("name", _) => errors.push(FieldError::new(
                pointer,
                "a name is a string of 1 to 128 characters",
            )),
            (field, value) if participation::FIELDS.contains(&field) => {
                settings.participation.read(field, value, &mut errors)
            }
            (field, value) if conditions::FIELDS.contains(&field) => {
                settings.conditions.read(field, value, &mut errors)
            }
            ("learn", serde_json::Value::Bool(learn)) => settings.learn = *learn,
            ("learn", _) => errors.push(FieldError::new(pointer, "learn is true or false")),
            ("refit_every", value) => match value.as_u64() {
                Some(n @ 1..=10_000) => settings.refit_every = n as u32,
                _ => errors.push(FieldError::new(
                    pointer,
                    "refit_every is an integer from 1 to 10000",
                )),
            },
            (_, value) => match value.as_f64() {
                Some(alpha) if value.is_number() && alpha.is_finite() && alpha > 0.0 => {
                    settings.prior_strength = alpha
                }
                _ => errors.push(FieldError::new(
                    pointer,
                    "prior_strength is a finite number greater than 0",
                )),
            },
        }
    }
    let rest = serde_json::to_vec(&object).expect("a JSON object serializes");
    let parsed = parse_session_request(&rest, limits);
    if parsed.is_ok() {
        check_conditions(&object, &settings.conditions, limits, &mut errors);
    }
    match parsed {
        Ok((request, task)) if errors.is_empty() => Ok((settings, request, task)),
        Ok(_) => Err(RequestError::Invalid(errors)),
        Err(RequestError::Invalid(more)) => {
            errors.extend(more);
            Err(RequestError::Invalid(errors))
        }
        Err(syntax) => Err(syntax),
    }
}

/// Checks each condition's options as the scenario's models take them
/// (priors and costs name their states), with errors at the condition.
fn check_conditions(
    request: &serde_json::Map<String, serde_json::Value>,
    conditions: &Conditions,
    limits: &SizeLimits,
    errors: &mut Vec<FieldError>,
) {
    for (i, condition) in conditions.named.iter().enumerate() {
        let merged = conditions::with_condition(request.clone(), condition);
        let bytes = serde_json::to_vec(&merged).expect("a JSON object serializes");
        if let Err(RequestError::Invalid(found)) = parse_session_request(&bytes, limits) {
            // Only the condition's own options can be wrong here: the rest
            // passed as the scenario's.
            let own = found.into_iter().filter(|e| {
                let field = e.pointer.strip_prefix("/options/").unwrap_or("");
                let name = field.split('/').next().unwrap_or("");
                condition.options.contains_key(name)
            });
            errors.extend(
                own.map(|e| FieldError::new(format!("/conditions/{i}{}", e.pointer), e.message)),
            );
        }
    }
}

/// The session request of condition `index` of a stored scenario request:
/// its models, with the condition's options over the scenario's.
pub fn condition_request(text: &str, conditions: &Conditions, index: usize) -> String {
    let models = models_of_request(text);
    let Some(condition) = conditions.condition(index) else {
        return models;
    };
    match serde_json::from_str::<serde_json::Value>(&models) {
        Ok(serde_json::Value::Object(object)) => {
            let merged = conditions::with_condition(object, condition);
            serde_json::to_string(&merged).expect("a JSON object serializes")
        }
        _ => models,
    }
}

/// The settings of a stored scenario request (accepted once, so valid);
/// the models are skipped, not validated.
pub fn stored_scenario_settings(text: &str) -> ScenarioSettings {
    #[derive(Deserialize)]
    struct Stored {
        name: Option<String>,
        #[serde(default)]
        learn: bool,
        refit_every: Option<u32>,
        prior_strength: Option<f64>,
        #[serde(flatten)]
        participation: Participation,
        #[serde(flatten)]
        conditions: Conditions,
    }
    let defaults = default_settings();
    match serde_json::from_str::<Stored>(text) {
        Ok(stored) => ScenarioSettings {
            name: stored.name,
            learn: stored.learn,
            refit_every: stored.refit_every.unwrap_or(defaults.refit_every),
            prior_strength: stored.prior_strength.unwrap_or(defaults.prior_strength),
            participation: stored.participation,
            conditions: stored.conditions,
        },
        Err(_) => defaults,
    }
}

/// A stored request without a scenario's own fields: the models and
/// options, as a session request.
pub fn models_of_request(text: &str) -> String {
    match serde_json::from_str::<serde_json::Value>(text) {
        Ok(serde_json::Value::Object(mut object)) => {
            let fields = (SCENARIO_FIELDS.iter())
                .chain(&participation::FIELDS)
                .chain(&conditions::FIELDS);
            for field in fields {
                object.remove(*field);
            }
            serde_json::to_string(&object).expect("a JSON object serializes")
        }
        _ => text.to_owned(),
    }
}

fn default_settings() -> ScenarioSettings {
    ScenarioSettings {
        name: None,
        learn: false,
        refit_every: DEFAULT_REFIT_EVERY,
        prior_strength: DEFAULT_PRIOR_STRENGTH,
        participation: Participation::default(),
        conditions: Conditions::default(),
    }
}

/// The body of `POST /v1/sessions` that starts a session of a scenario.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SessionOf {
    /// The scenario's id.
    pub scenario: String,
    /// The session's name.
    pub name: Option<String>,
    /// The participant's id, unique in the scenario.
    pub participant: Option<String>,
    /// What the recruitment platform passed on: at most 16 strings by name.
    pub attributes: Option<serde_json::Map<String, serde_json::Value>>,
    /// Whether the participant consented to the scenario's consent text.
    pub consent: bool,
    /// The recruitment platform's parameters as the page found them in its
    /// address: the service keeps the platform's own and the scenario's
    /// `record_parameters` in the attributes.
    pub parameters: Option<serde_json::Map<String, serde_json::Value>>,
}

/// The fields a session of a scenario takes.
const SESSION_OF_FIELDS: [&str; 6] = [
    "scenario",
    "name",
    "participant",
    "attributes",
    "consent",
    "parameters",
];

/// Most parameters a join passes on from its address.
const MAX_PARAMETERS: usize = 64;

/// Most attributes a participant brings.
pub const MAX_ATTRIBUTES: usize = 16;

/// A string of `min..=max` characters at `pointer`, or the error that says so.
fn text_field(
    value: &serde_json::Value,
    pointer: &str,
    what: &str,
    max: usize,
    errors: &mut Vec<FieldError>,
) -> Option<String> {
    match value {
        serde_json::Value::String(text) if (1..=max).contains(&text.chars().count()) => {
            Some(text.clone())
        }
        _ => {
            errors.push(FieldError::new(
                pointer,
                format!("{what} is a string of 1 to {max} characters"),
            ));
            None
        }
    }
}

/// `attributes` (at most 16) or `parameters` (at most 64): names of 1 to
/// 64 characters, each with a string of 1 to 256.
fn strings_field(
    field: &str,
    most: usize,
    value: &serde_json::Value,
    errors: &mut Vec<FieldError>,
) -> Option<serde_json::Map<String, serde_json::Value>> {
    let at = format!("/{field}");
    let serde_json::Value::Object(map) = value else {
        errors.push(FieldError::new(
            at,
            format!("{field} is an object of strings by name"),
        ));
        return None;
    };
    if map.len() > most {
        errors.push(FieldError::new(
            at,
            format!("{field} has at most {most} names, got {}", map.len()),
        ));
        return None;
    }
    let before = errors.len();
    for (name, value) in map {
        let pointer = pointer_join(&at, name);
        if !(1..=64).contains(&name.chars().count()) {
            errors.push(FieldError::new(
                pointer.clone(),
                "a name has 1 to 64 characters",
            ));
        }
        text_field(value, &pointer, "a value", 256, errors);
    }
    (errors.len() == before).then(|| map.clone())
}

/// A session request that names a scenario, or none when the body names
/// no scenario (it is then a session request with models). A body with
/// both a scenario and models is refused at `/scenario`.
pub fn session_of_scenario(bytes: &[u8]) -> Option<Result<SessionOf, RequestError>> {
    let Ok(serde_json::Value::Object(object)) = serde_json::from_slice(bytes) else {
        return None;
    };
    let scenario = object.get("scenario")?;
    let mut errors = Vec::new();
    let models: Vec<&str> = ["robot", "humans", "options"]
        .into_iter()
        .filter(|field| object.contains_key(*field))
        .collect();
    if !models.is_empty() {
        errors.push(FieldError::new(
            "/scenario",
            format!(
                "a session of a scenario takes its models and options from the scenario; \
                 leave out {} or leave out scenario",
                models.join(", ")
            ),
        ));
    }
    let scenario = match scenario {
        serde_json::Value::String(id) => id.clone(),
        _ => {
            errors.push(FieldError::new("/scenario", "scenario is a scenario's id"));
            String::new()
        }
    };
    let name =
        (object.get("name")).and_then(|v| text_field(v, "/name", "a name", 128, &mut errors));
    let participant = (object.get("participant"))
        .and_then(|v| text_field(v, "/participant", "a participant id", 128, &mut errors));
    let attributes = (object.get("attributes"))
        .and_then(|v| strings_field("attributes", MAX_ATTRIBUTES, v, &mut errors));
    let parameters = (object.get("parameters"))
        .and_then(|v| strings_field("parameters", MAX_PARAMETERS, v, &mut errors));
    let consent = match object.get("consent") {
        None => false,
        Some(serde_json::Value::Bool(given)) => *given,
        Some(_) => {
            errors.push(FieldError::new("/consent", "consent is true or false"));
            false
        }
    };
    for key in object.keys() {
        let known = SESSION_OF_FIELDS.contains(&key.as_str())
            || ["robot", "humans", "options"].contains(&key.as_str());
        if !known {
            errors.push(FieldError::new(
                pointer_join("", key),
                format!(
                    "unknown field `{key}`, expected `scenario`, `name`, `participant`, \
                     `attributes`, `consent` or `parameters`"
                ),
            ));
        }
    }
    Some(if errors.is_empty() {
        Ok(SessionOf {
            scenario,
            name,
            participant,
            attributes,
            consent,
            parameters,
        })
    } else {
        Err(RequestError::Invalid(errors))
    })
}

/// A session request that is a JSON object: serde's derived structs also
/// take an array, which would make `[…]` a message about its first element.
struct WholeRequest(SessionRequest);

impl<'de> Deserialize<'de> for WholeRequest {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer
            .deserialize_any(ObjectOnly::new(
                "a session request (an object with `robot`, `humans` and optional `options`)",
            ))
            .map(WholeRequest)
    }
}

fn path_to_pointer(path: &serde_path_to_error::Path) -> String {
    use serde_path_to_error::Segment;
    let mut pointer = String::new();
    for segment in path.iter() {
        pointer = match segment {
            Segment::Seq { index } => pointer_join(&pointer, index),
            Segment::Map { key } => pointer_join(&pointer, key),
            Segment::Enum { variant } => pointer_join(&pointer, variant),
            Segment::Unknown => pointer,
        };
    }
    pointer
}

/// serde_json appends " at line L column C"; the pointer says where.
fn strip_position(error: &serde_json::Error) -> String {
    let text = error.to_string();
    match text.rfind(" at line ") {
        Some(at) => text[..at].to_owned(),
        None => text,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shape_errors_point_at_the_field() {
        let body = br#"{"robot": {"states": ["a"], "start": 3}, "humans": []}"#;
        match from_json::<SessionRequest>(body) {
            Err(RequestError::Invalid(errors)) => assert_eq!(errors[0].pointer, "/robot/start"),
            other => panic!("unexpected {other:?}"),
        }
    }

    #[test]
    fn unknown_fields_point_at_the_field() {
        let body =
            br#"{"robot": {"grid": {"rows": ["SG"]}}, "humans": [], "options": {"colour": 1}}"#;
        match from_json::<SessionRequest>(body) {
            Err(RequestError::Invalid(errors)) => {
                assert!(errors[0].pointer.starts_with("/options"), "{errors:?}");
                assert!(errors[0].message.contains("colour"));
            }
            other => panic!("unexpected {other:?}"),
        }
    }

    #[test]
    fn syntax_errors_are_not_field_errors() {
        assert!(matches!(
            from_json::<SessionRequest>(b"{\"robot\": "),
            Err(RequestError::Syntax(_))
        ));
        assert!(matches!(
            from_json::<SessionRequest>(b"{} trailing"),
            Err(RequestError::Syntax(_))
        ));
        // A type error before the truncation is still a syntax error.
        assert!(matches!(
            from_json::<SessionRequest>(b"{\"robot\": 1"),
            Err(RequestError::Syntax(_))
        ));
    }
}
