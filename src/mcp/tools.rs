//! The five tools (README, "From an assistant"): their names, their descriptions (written for a
//! language model that talks with the user), their schemas, and the
//! operation each one calls. Nothing here computes: every tool goes
//! through [`crate::operations`], the code path of the HTTP routes.

use std::time::Duration;

use axum::http::StatusCode;
use rmcp::model::{CallToolResult, ContentBlock, Tool};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use serde_json::{json, Map, Value};

use super::schemas::{component, object, one_of, session_id, with_definitions};
use crate::examples::{example, EXAMPLES};
use crate::operations::{self, NextQueryOr, MAX_WAIT_SECS};
use crate::problem::Problem;
use crate::request::{
    from_json, read_answer, read_change, AnswerChange, AnswerInput, MAX_RESPONSE_MS,
};
use crate::state::AppState;
use implicit_goals_core::FieldError;

const CREATE_SESSION: &str = "Start finding out what the user wants but has not said. Give \
`robot`, the agent's own model of the task (an MDP: tabular with states, start, goals and \
transitions, or a grid), and `humans`, one model per way the user might picture the task; or \
give `example` (\"museum\" or \"grid\") to try the service on a bundled task; or give \
`scenario`, the id of a scenario (a task computed once for many people), to start this user's \
session of it: it needs no computation and comes back \"awaiting_answer\" at once. `options` is \
optional (achievement, discount, strategy, priors, costs). The models are checked at once: an \
invalid one is an error whose text names the field and what is wrong. The session then \
computes in the background and comes back with `status` \"queued\" or \"computing\"; keep its \
`id` and call `next_question` with `wait` to get the first question. Nothing needs to be said \
to the user yet.";

const NEXT_QUESTION: &str = "The next yes/no question to put to the user in this session, \
chosen so that as few questions as possible are asked in expectation. It has `question`, a \
sentence to ask the user as it is, `explanation`, why the question comes up (offer it when the \
user asks why), `state`, the place the question is about, and `expected_remaining_cost`, how \
many more questions to expect. Ask the question, then call `answer` with the user's yes or \
no. Give `wait` (seconds, 0 to 25) to be held until the computation is done instead of \
calling again and again. When there is no question, the session itself comes back: `status` \
\"queued\" or \"computing\" (call again with `wait`), \"finished\" (call `get_policy`), or \
\"failed\" (`failure` says why; tell the user).";

const CHANGE_ANSWER: &str = "Change the user's answer about `state` when they misspoke or \
changed their mind: `is_subgoal` or `not_sure` for the new answer, or `withdraw` true to take it \
back (the state can be asked about again). A finished session may be reopened by the change: its \
`status` is then \"awaiting_answer\" and `next_query` the next question. The replaced answer \
stays in the session's history. Returns the updated session.";

const ANSWER: &str = "Record the user's answer to the question about `state` (a candidate of \
the session, normally the `state` of the question `next_question` gave): `is_subgoal` true if \
the user wants the route to pass through it, false if not; or `not_sure` true, instead, if the \
user does not know (that question is not asked again). Returns the updated session: its \
`next_query` is the next question to ask, or `status` is \"finished\" and `outcome` holds the \
plan. Giving the same answer again changes nothing; a different answer to a state already \
answered is an error, as is a state that is not a candidate.";

const GET_SESSION: &str = "The whole session as it stands: `status`, `progress` while it \
computes, the `candidates` (places the user may want the route to pass, each with the ways \
of seeing the task in which every route passes it), those the agent cannot honour \
(`unachievable`), the `answers` so far, and then `next_query` or `outcome`. Use it to pick up \
a session again after an interruption, or to tell the user what is known so far.";

const GET_POLICY: &str = "The plan of a finished session. `kind` \"achievable\": `subgoals` \
are the places the user wants passed, and `policy` honours every one of them (each rule: in \
this state, having visited these subgoals, take this action). Tell the user the plan in the \
words of its `route` (the places of its most probable path, in order, by `label`), \
`reach_probability` (its chance of reaching the goal with every subgoal) and `expected_steps` \
(how many steps it takes on average when it does). `kind` \"infeasible\": no plan can pass every place the user confirmed; \
`unachievable_core` names the ones that cannot all be honoured, which is what to tell the \
user, and `best_effort` is the best plan for the rest, if any, with its own `route`. An error while \
questions remain.";

/// The tools, as `tools/list` describes them: built once, as the schemas
/// they carry never change while the process runs.
pub fn list() -> &'static [Tool] {
    static TOOLS: std::sync::OnceLock<Vec<Tool>> = std::sync::OnceLock::new();
    TOOLS.get_or_init(build)
}

fn build() -> Vec<Tool> {
    let session_output =
        || with_definitions(json!({"type": "object", "allOf": [component("Session")]}));
    let example_names: Vec<&str> = EXAMPLES.iter().map(|e| e.name).collect();
    vec![
        Tool::new(
            "create_session",
            CREATE_SESSION,
            with_definitions(object(
                json!({
                    "robot": component("Model"),
                    "humans": {"type": "array", "minItems": 1, "items": component("Model")},
                    "options": component("Options"),
                    "example": {
                        "type": "string",
                        "enum": example_names,
                        "description": "A bundled task instead of `robot` and `humans`.",
                    },
                    "scenario": {
                        "type": "string",
                        "description": "A scenario's id instead of models, example and options.",
                    },
                    "participant": {
                        "type": "string",
                        "minLength": 1,
                        "maxLength": 128,
                        "description": "With `scenario`: the user's id in it; the same id comes \
                                        back to the same session.",
                    },
                    "attributes": {
                        "type": "object",
                        "maxProperties": 16,
                        "additionalProperties": {"type": "string", "minLength": 1, "maxLength": 256},
                        "description": "With `scenario`: what to keep with the user's session \
                                        (a recruitment platform's study id, say).",
                    },
                    "consent": {
                        "type": "boolean",
                        "description": "With `scenario`: that the user agreed to its consent \
                                        text (needed when it has one).",
                    },
                }),
                &[],
            )),
        )
        .with_raw_output_schema(session_output()),
        Tool::new(
            "next_question",
            NEXT_QUESTION,
            with_definitions(object(
                json!({
                    "session_id": session_id(),
                    "wait": {
                        "type": "number",
                        "minimum": 0,
                        "maximum": MAX_WAIT_SECS,
                        "description": "Seconds to hold while the session computes (default 0).",
                    },
                }),
                &["session_id"],
            )),
        )
        .with_raw_output_schema(with_definitions(json!({
            "type": "object",
            "anyOf": [component("NextQuery"), component("Session")],
        }))),
        Tool::new(
            "answer",
            ANSWER,
            with_definitions(one_of(object(
                json!({
                    "session_id": session_id(),
                    "state": {"type": "string", "description": "The candidate's state id."},
                    "is_subgoal": {
                        "type": "boolean",
                        "description": "Whether the user wants the route to pass through it (leave out for not sure).",
                    },
                    "not_sure": {
                        "type": "boolean",
                        "const": true,
                        "description": "true when the user does not know (instead of is_subgoal).",
                    },
                    "response_ms": {
                        "type": "integer",
                        "minimum": 0,
                        "maximum": MAX_RESPONSE_MS,
                        "description": "The user's time to answer, in milliseconds, if measured.",
                    },
                }),
                &["session_id", "state"],
            ), &["is_subgoal", "not_sure"])),
        )
        .with_raw_output_schema(session_output()),
        Tool::new(
            "change_answer",
            CHANGE_ANSWER,
            with_definitions(one_of(object(
                json!({
                    "session_id": session_id(),
                    "state": {"type": "string", "description": "The candidate's state id."},
                    "is_subgoal": {
                        "type": "boolean",
                        "description": "The user's new answer: whether the route should pass through it.",
                    },
                    "not_sure": {
                        "type": "boolean",
                        "const": true,
                        "description": "true when the user now says they do not know.",
                    },
                    "withdraw": {
                        "type": "boolean",
                        "const": true,
                        "description": "true to take the answer back: the state is unknown again.",
                    },
                }),
                &["session_id", "state"],
            ), &["is_subgoal", "not_sure", "withdraw"])),
        )
        .with_raw_output_schema(session_output()),
        Tool::new(
            "get_session",
            GET_SESSION,
            with_definitions(object(json!({"session_id": session_id()}), &["session_id"])),
        )
        .with_raw_output_schema(session_output()),
        Tool::new(
            "get_policy",
            GET_POLICY,
            with_definitions(object(json!({"session_id": session_id()}), &["session_id"])),
        )
        .with_raw_output_schema(with_definitions(
            json!({"type": "object", "allOf": [component("Outcome")]}),
        )),
    ]
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SessionArgs {
    session_id: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct NextQuestionArgs {
    session_id: String,
    #[serde(default)]
    wait: Option<f64>,
}

/// The session a call names, and its other arguments.
fn session_and_rest(
    arguments_given: &Map<String, Value>,
) -> Result<(operations::SessionId, Map<String, Value>), Problem> {
    let mut rest = arguments_given.clone();
    let session = Map::from_iter(rest.remove_entry("session_id"));
    let a: SessionArgs = arguments(&session)?;
    Ok((operations::SessionId::parse(&a.session_id)?, rest))
}

/// The arguments of a call as `T`, with errors that point at the argument.
fn arguments<T: DeserializeOwned>(arguments: &Map<String, Value>) -> Result<T, Problem> {
    let bytes = serde_json::to_vec(arguments).expect("a JSON object serializes");
    Ok(from_json(&bytes)?)
}

/// The request body `create_session` stands for: the models given, or an
/// example's, with the options given.
fn session_request(arguments: &Map<String, Value>, body_limit: usize) -> Result<Vec<u8>, Problem> {
    let mut request = Map::new();
    match arguments.get("example") {
        Some(_) if arguments.contains_key("scenario") => {
            return Err(Problem::invalid(vec![FieldError::new(
                "/scenario",
                "give either `scenario` or `example`, not both",
            )]));
        }
        Some(name) => {
            if let Some(both) = ["robot", "humans"]
                .iter()
                .find(|k| arguments.contains_key(**k))
            {
                return Err(Problem::invalid(vec![FieldError::new(
                    format!("/{both}"),
                    "give either `example` or `robot` and `humans`, not both",
                )]));
            }
            let names: Vec<&str> = EXAMPLES.iter().map(|e| e.name).collect();
            let chosen = name.as_str().and_then(example).ok_or_else(|| {
                Problem::invalid(vec![FieldError::new(
                    "/example",
                    format!("expected one of {}", names.join(", ")),
                )])
            })?;
            let parse = |text: &str| serde_json::from_str::<Value>(text).expect("examples parse");
            request.insert("robot".into(), parse(chosen.robot));
            request.insert("humans".into(), parse(chosen.humans));
        }
        None => {
            for (key, value) in arguments {
                if key != "options" {
                    request.insert(key.clone(), value.clone());
                }
            }
        }
    }
    if let Some(options) = arguments.get("options") {
        request.insert("options".into(), options.clone());
    }
    let bytes = serde_json::to_vec(&request).expect("a JSON object serializes");
    // `/mcp` has the body limit of every route; over standard input and
    // output the request itself is held to it.
    if bytes.len() > body_limit {
        return Err(Problem::new(
            StatusCode::PAYLOAD_TOO_LARGE,
            format!(
                "the models take {} bytes, more than the configured limit of {body_limit}",
                bytes.len()
            ),
        ));
    }
    Ok(bytes)
}

/// A wait in seconds, as `?wait=` takes it.
fn wait_of(seconds: Option<f64>) -> Result<Duration, Problem> {
    match seconds {
        None => Ok(Duration::ZERO),
        Some(s) if s.is_finite() && (0.0..=MAX_WAIT_SECS).contains(&s) => {
            Ok(Duration::from_secs_f64(s))
        }
        Some(_) => Err(Problem::invalid(vec![FieldError::new(
            "/wait",
            format!("expected a number of seconds from 0 to {MAX_WAIT_SECS}"),
        )])),
    }
}

fn success(value: &impl Serialize) -> CallToolResult {
    CallToolResult::structured(serde_json::to_value(value).expect("bodies serialize"))
}

/// Calls the tool `name`: its result, or a tool error whose text is the
/// problem's detail.
pub async fn call(state: &AppState, name: &str, args: &Map<String, Value>) -> CallToolResult {
    dispatch(state, name, args).await.unwrap_or_else(|problem| {
        CallToolResult::error(vec![ContentBlock::text(problem.detail().to_owned())])
    })
}

async fn dispatch(
    state: &AppState,
    name: &str,
    args: &Map<String, Value>,
) -> Result<CallToolResult, Problem> {
    match name {
        "create_session" => {
            let bytes = session_request(args, state.settings.body_limit)?;
            Ok(success(
                &operations::create(state, bytes, None, &operations::Access::Operator)
                    .await?
                    .body,
            ))
        }
        "next_question" => {
            let a: NextQuestionArgs = arguments(args)?;
            let wait = wait_of(a.wait)?;
            Ok(
                match operations::next_query(
                    state,
                    &operations::SessionId::parse(&a.session_id)?,
                    wait,
                )
                .await?
                {
                    NextQueryOr::Query(query) => success(&query),
                    NextQueryOr::Session(body) => success(&body),
                },
            )
        }
        "answer" => {
            // The arguments besides the session are the answer's body.
            let (id, body) = session_and_rest(args)?;
            let bytes = serde_json::to_vec(&body).expect("a JSON object serializes");
            let input = read_answer(&bytes)?;
            Ok(success(&operations::answer(state, &id, input).await?))
        }
        "change_answer" => {
            // The arguments besides the session and the state are the
            // `PUT`'s body, or `withdraw` for the `DELETE`.
            let (id, mut body) = session_and_rest(args)?;
            let Some(Value::String(candidate)) = body.remove("state") else {
                return Err(Problem::invalid(vec![FieldError::new(
                    "/state",
                    "state is the candidate's id, a string",
                )]));
            };
            let input = match body.remove("withdraw") {
                None => read_change(&candidate, &serde_json::to_vec(&body).expect("JSON"))?,
                Some(Value::Bool(true)) if body.is_empty() => AnswerInput {
                    state: candidate,
                    change: AnswerChange::Withdraw,
                    response_ms: None,
                    if_match: None,
                },
                Some(_) => {
                    return Err(Problem::invalid(vec![FieldError::new(
                        "/withdraw",
                        "withdraw is only ever true, and given alone",
                    )]))
                }
            };
            Ok(success(&operations::answer(state, &id, input).await?))
        }
        "get_session" => {
            let a: SessionArgs = arguments(args)?;
            Ok(success(
                &operations::session(
                    state,
                    &operations::SessionId::parse(&a.session_id)?,
                    Duration::ZERO,
                )
                .await?,
            ))
        }
        "get_policy" => {
            let a: SessionArgs = arguments(args)?;
            let id = operations::SessionId::parse(&a.session_id)?;
            Ok(success(&operations::policy(state, &id).await?))
        }
        other => Err(Problem::not_found(format!(
            "no tool {other:?}; the tools are create_session, next_question, answer, \
             get_session and get_policy"
        ))),
    }
}
