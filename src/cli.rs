//! `implicit-goals analyze` and `implicit-goals solve`: the pipeline in one
//! process, without a server.

use std::collections::HashSet;
use std::io::{BufRead, IsTerminal, Write};
use std::path::{Path, PathBuf};

use serde::Serialize;
use serde_json::{json, Value};

use crate::clock::now_rfc3339;
use crate::request::{parse_session_request, RequestError};
use crate::views::body::{Answer as AnswerView, SessionBody, SessionRecord};
use crate::views::lexicon::Lexicon;
use crate::views::options::options_view;
use crate::views::question::candidate_question;
use crate::views::status::{Progress, Status};
use crate::views::step::step_view;
use crate::views::warnings::session_warnings;
use implicit_goals_core::strategy::knowledge::Answer;
use implicit_goals_core::{Budget, PlanError, Planner, Step};

/// A CLI failure, printed to stderr with exit code 2.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// A file could not be read.
    #[error("cannot read {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A file is not JSON.
    #[error("{path} is not JSON: {source}")]
    NotJson {
        /// The file.
        path: PathBuf,
        /// Why.
        source: serde_json::Error,
    },
    /// The request is invalid.
    #[error("invalid input:\n{0}")]
    Invalid(String),
    /// The computation failed.
    #[error("planning failed: {0}")]
    Plan(#[from] implicit_goals_core::PlanError),
    /// Questions need a person or `--subgoals`.
    #[error("standard input is not a terminal: pass --subgoals to answer for the user")]
    NoTerminal,
    /// Terminal I/O failed.
    #[error("terminal: {0}")]
    Io(#[from] std::io::Error),
}

fn read_json(path: &Path) -> Result<Value, CliError> {
    let text = std::fs::read(path).map_err(|source| CliError::Read {
        path: path.to_owned(),
        source,
    })?;
    serde_json::from_slice(&text).map_err(|source| CliError::NotJson {
        path: path.to_owned(),
        source,
    })
}

/// A session's planner with its options echo.
struct Loaded {
    planner: Planner,
    options: Value,
    progress: Option<Progress>,
}

/// Reads the three files into a planner, validated exactly as the API does
/// (pointers are relative to the API body: `/robot/...`, `/humans/2/...`).
fn load(
    robot: &Path,
    humans: &Path,
    options: Option<&Path>,
    budget: Budget,
) -> Result<Loaded, CliError> {
    let mut body = json!({"robot": read_json(robot)?, "humans": read_json(humans)?});
    if let Some(options) = options {
        body["options"] = read_json(options)?;
    }
    let hint = shape_hint(&body["robot"], &body["humans"]);
    let bytes = serde_json::to_vec(&body).expect("a JSON value serializes");
    let (request, task) =
        parse_session_request(&bytes, &implicit_goals_core::SizeLimits::default()).map_err(
            |e| match e {
                RequestError::Syntax(message) => CliError::Invalid(message),
                RequestError::Invalid(errors) => CliError::Invalid(
                    errors
                        .iter()
                        .map(|e| format!("  {}: {}", e.pointer, e.message))
                        .chain(hint.map(|hint| format!("  ({hint})")))
                        .collect::<Vec<_>>()
                        .join("\n"),
                ),
            },
        )?;
    let options = options_view(&task.options, request.options.as_ref());
    // The last progress reported, as the service's body shows it once
    // computed.
    let mut progress = None;
    let planner = Planner::analyze(task, budget, &mut |phase, done, total| {
        progress = Some(Progress { phase, done, total });
        Ok(())
    })?;
    Ok(Loaded {
        planner,
        options,
        progress,
    })
}

/// What to do about files of the wrong shape, in the terms of the command
/// line (the messages themselves name the API body's fields).
fn shape_hint(robot: &Value, humans: &Value) -> Option<&'static str> {
    match (robot, humans) {
        (Value::Array(_), Value::Object(_)) => Some(
            "ROBOT and HUMANS look swapped: the robot's model (an object) comes first, \
             then the file of human models (an array)",
        ),
        (_, Value::Object(_)) => {
            Some("HUMANS must be a JSON array of models, even for one model: [{...}]")
        }
        (Value::Array(_), _) => Some("ROBOT must be one model, a JSON object"),
        _ => None,
    }
}

fn body(loaded: &Loaded, answers: &[AnswerView], step: &Step) -> Result<SessionBody, CliError> {
    let planner = &loaded.planner;
    let status = Status::after(step);
    let words = Lexicon::of(planner);
    let step = step_view(&words, step, answers.len())
        .ok_or_else(|| PlanError::Internal("a step names what its task lacks".into()))?;
    let task = planner.task();
    let record = SessionRecord {
        id: uuid::Uuid::new_v4().to_string(),
        status,
        created_at: now_rfc3339(),
        progress: loaded.progress,
        options: loaded.options.clone(),
        answers: answers.to_vec(),
        failure: None,
        warnings: session_warnings(&task.warnings, &planner.analysis().warnings),
        expires_at: None,
        scenario: None,
        prior_version: None,
        condition: None,
        completion: None,
        show_drawing: false,
    };
    Ok(SessionBody::assemble(
        record,
        Some(words.results().clone()),
        Some(step),
    ))
}

/// `analyze`: the session body before the first answer.
pub fn analyze(
    robot: &Path,
    humans: &Path,
    options: Option<&Path>,
    budget: Budget,
) -> Result<SessionBody, CliError> {
    let mut loaded = load(robot, humans, options, budget)?;
    let step = loaded.planner.step(&[], None)?;
    body(&loaded, &[], &step)
}

/// What `solve` prints: the finished session's body and the states asked
/// about, in order.
#[derive(Debug, Serialize)]
pub struct Solved {
    /// The session body once finished.
    #[serde(flatten)]
    pub body: SessionBody,
    /// The candidates asked about, in the order asked.
    pub queries: Vec<String>,
}

/// `solve`: asks until finished, answering for `subgoals` when given and
/// otherwise asking a person on the terminal.
pub fn solve(
    robot: &Path,
    humans: &Path,
    options: Option<&Path>,
    subgoals: Option<&str>,
    budget: Budget,
) -> Result<Solved, CliError> {
    let mut loaded = load(robot, humans, options, budget)?;
    let truth: Option<HashSet<String>> = subgoals.map(|s| {
        s.split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(str::to_owned)
            .collect()
    });
    if let Some(truth) = &truth {
        if let Some(unknown) = truth
            .iter()
            .find(|id| !loaded.planner.task().index.contains_key(*id))
        {
            return Err(CliError::Invalid(format!(
                "  --subgoals: unknown state {unknown:?}"
            )));
        }
    } else if !std::io::stdin().is_terminal() {
        return Err(CliError::NoTerminal);
    }
    let mut answers: Vec<(usize, Answer)> = Vec::new();
    let mut answer_views = Vec::new();
    let mut queries = Vec::new();
    loop {
        let step = loaded.planner.step(&answers, None)?;
        let Step::Ask { candidate, .. } = step else {
            return Ok(Solved {
                body: body(&loaded, &answer_views, &step)?,
                queries,
            });
        };
        let planner = &loaded.planner;
        let state = planner.analysis().candidates[candidate] as usize;
        let info = planner.task().states[state].clone();
        let answer = match &truth {
            Some(truth) => Answer::from(truth.contains(&info.id)),
            None => {
                // The words of `next_query`, a priced question's reason too.
                let words = Lexicon::of(planner);
                let asked = step_view(&words, &step, answers.len()).and_then(|v| v.next_query);
                match asked {
                    Some(query) => ask_person(&query.question, &query.explanation)?,
                    None => {
                        let words = candidate_question(&words, candidate);
                        ask_person(&words.question, &words.explanation)?
                    }
                }
            }
        };
        queries.push(info.id.clone());
        answers.push((candidate, answer));
        answer_views.push(AnswerView::of(&info.id, answer));
    }
}

fn ask_person(question: &str, explanation: &str) -> Result<Answer, CliError> {
    let stdin = std::io::stdin();
    let mut stderr = std::io::stderr();
    loop {
        write!(stderr, "{explanation}\n{question} [y/n/?] ")?;
        stderr.flush()?;
        let mut line = String::new();
        if stdin.lock().read_line(&mut line)? == 0 {
            return Err(CliError::NoTerminal);
        }
        match line.trim().to_ascii_lowercase().as_str() {
            "y" | "yes" => return Ok(Answer::Yes),
            "n" | "no" => return Ok(Answer::No),
            "?" | "not sure" => return Ok(Answer::NotSure),
            _ => writeln!(stderr, "Please answer y, n, or ? when you are not sure.")?,
        }
    }
}
