//! Answering a question: the answer is committed with the step it leads
//! to, one at a time per session, across processes.

use super::body::body_of;
use super::ids::SessionId;
use super::load::load;
use super::planners::planner_of;
use super::refusals::{refuse, Needs};
use super::words::asking;
use crate::blocking::run_blocking;
use crate::clock::now_millis;
use crate::conditions::DEFAULT_CONDITION;
use crate::entity_tags::{entity_tag, matches};
use crate::live::{KeptSession, SessionPlanner};
use crate::problem::Problem;
use crate::request::{AnswerChange, AnswerInput};
use crate::state::AppState;
use crate::store::analysis::analysis_to_json;
use crate::store::records::{AnswerRow, Recorded, RecordedAnswer, SessionRow, TallyKey};
use crate::store::steps::StepRecord;
use crate::views::body::SessionBody;
use crate::views::lexicon::Lexicon;
use crate::views::status::Status;
use crate::views::warnings::warning_text;
use implicit_goals_core::strategy::knowledge::Answer;
use implicit_goals_core::{FieldError, PlanError, Planner};
use tokio::sync::OwnedMutexGuard;

/// Commits an answer and takes the next step; the session after it.
/// Answers to one session are applied one at a time, whichever face
/// brought them; repeating an answer is a no-op.
///
/// An answer is a pipeline: what it needs is loaded once
/// ([`AnswerContext`]), [`decide`]d on without the store (a repeat, a
/// refusal or a new answer), stepped by the planner into the session's
/// [`RecordedAnswer`] transition, committed, then published (the kept row,
/// the change, a refit).
///
/// In this process a lock per session serializes answers. Across processes
/// (PostgreSQL), an answer is committed only at the position it was
/// decided for, under the session's row lock; when another process
/// answered first, the session is read again and the answer decided again
/// (a repeat, a conflict or the next step), as if it had come later.
pub async fn answer(
    state: &AppState,
    id: &SessionId,
    input: AnswerInput,
) -> Result<SessionBody, Problem> {
    // The guard is owned so that the commit below can keep it if this
    // request is dropped.
    let mut guard = state.live.locks.of(id.as_str()).lock_owned().await;
    let mut stale_read_at = None;
    loop {
        match answer_once(state, id, &input, guard).await? {
            Attempt::Answered(body) => return Ok(*body),
            Attempt::Again { held, read_at } => {
                // Read from the store after a stale commit, the session has
                // moved on, unless the store disagrees with itself.
                if read_at.is_some() && read_at == stale_read_at {
                    return Err(Problem::internal(format!(
                        "session {:?} is stored with another number of answers than it holds",
                        id.as_str()
                    )));
                }
                stale_read_at = read_at;
                guard = held;
            }
        }
    }
}

/// What one try at an answer came to.
enum Attempt {
    Answered(Box<SessionBody>),
    /// Another process answered meanwhile: the session lock, to try again.
    Again {
        held: OwnedMutexGuard<()>,
        /// The position tried, when the session was read from the store.
        read_at: Option<usize>,
    },
}

/// What an answer needs, loaded once: the session as this process kept it
/// or as the store has it, and, once computed, its planner and words.
struct AnswerContext {
    row: SessionRow,
    answers: Vec<AnswerRow>,
    planner: Option<SessionPlanner>,
    /// Read from the store (not kept here).
    read: bool,
}

impl AnswerContext {
    async fn load(state: &AppState, id: &SessionId) -> Result<Self, Problem> {
        let (row, answers, planner, read) = match kept_session(state, id.as_str()).await? {
            Some((row, answers, planner)) => (row, answers, Some(planner), false),
            None => {
                let (row, answers) = load(state, id).await?;
                (row, answers, None, true)
            }
        };
        let computed = row.step.is_some();
        let planner = match planner {
            None if computed => Some(planner_of(state, &row).await?),
            kept => kept,
        };
        Ok(AnswerContext {
            row,
            answers,
            planner,
            read,
        })
    }

    fn words(&self) -> Option<&Lexicon> {
        self.planner.as_ref().map(|p| &*p.words)
    }
}

/// What an answer to a session comes to, before any planning.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Decided {
    /// The same answer again: nothing changes.
    Repeat,
    /// A new answer; `asked`: to the open question (not volunteered).
    New { asked: bool },
}

/// Decides on `input` from the session alone: a refusal when the session
/// takes no answer or (to a new answer) already has the other one, a
/// repeat, or a new answer or change. A change may reopen a finished
/// session; a new answer may not.
fn decide(
    row: &SessionRow,
    answers: &[AnswerRow],
    words: Option<&Lexicon>,
    input: &AnswerInput,
) -> Result<Decided, Problem> {
    refuse(Needs::Answers, row.status, row.failure.as_deref())?;
    let (Some(words), Some(step)) = (words, &row.step) else {
        return Err(Problem::internal(format!("session {} has no step", row.id)));
    };
    if !words.candidate_ids().any(|c| c == input.state) {
        let not_one = format!("{:?} is not a candidate of this session", input.state);
        return Err(match input.change {
            AnswerChange::Add(_) => Problem::invalid(vec![FieldError::new("/state", not_one)]),
            _ => Problem::not_found(not_one),
        });
    }
    let previous = answers.iter().find(|a| a.state == input.state);
    let asked = || asking(&step.0, words).is_some_and(|state| state == input.state);
    match (input.change, previous) {
        (AnswerChange::Add(answer), Some(previous)) if previous.answer == answer => {
            Ok(Decided::Repeat)
        }
        (AnswerChange::Add(_), Some(previous)) => Err(Problem::conflict(format!(
            "{:?} was already answered {}; to change the answer, PUT /v1/sessions/{}/answers/{}",
            input.state,
            answer_words(previous.answer),
            row.id,
            input.state
        ))),
        (AnswerChange::Add(_), None) => {
            refuse(Needs::NewAnswer, row.status, row.failure.as_deref())?;
            Ok(Decided::New { asked: asked() })
        }
        (AnswerChange::Set(answer), Some(previous)) if previous.answer == answer => {
            Ok(Decided::Repeat)
        }
        (AnswerChange::Withdraw, None) => Ok(Decided::Repeat),
        (AnswerChange::Set(_), None) => Ok(Decided::New { asked: asked() }),
        (AnswerChange::Set(_) | AnswerChange::Withdraw, Some(_)) => {
            Ok(Decided::New { asked: false })
        }
    }
}

/// The `412` of a change made against a session as it no longer is.
async fn check_tag(
    state: &AppState,
    context: &AnswerContext,
    expected: &str,
) -> Result<(), Problem> {
    let words = context.planner.as_ref().map(|p| p.words.clone());
    let body = body_of(state, &context.row, &context.answers, words).await?;
    let tag = entity_tag(&serde_json::to_vec(&body).expect("the body serializes"));
    if matches(expected, &tag) {
        return Ok(());
    }
    Err(Problem::precondition_failed(format!(
        "the session changed since {expected} (If-Match): it is {tag} now; read it again and \
         decide on what it is now"
    )))
}

/// An answer as the field that gave it: `with is_subgoal = true`, or
/// `not sure`.
fn answer_words(answer: Answer) -> String {
    match answer.is_subgoal() {
        Some(yes) => format!("with is_subgoal = {yes}"),
        None => "not sure".to_owned(),
    }
}

async fn answer_once(
    state: &AppState,
    id: &SessionId,
    input: &AnswerInput,
    guard: OwnedMutexGuard<()>,
) -> Result<Attempt, Problem> {
    let context = AnswerContext::load(state, id).await?;
    if let Some(expected) = &input.if_match {
        check_tag(state, &context, expected).await?;
    }
    let asked = match decide(&context.row, &context.answers, context.words(), input)? {
        Decided::Repeat => {
            let words = context.planner.as_ref().map(|p| p.words.clone());
            let body = body_of(state, &context.row, &context.answers, words).await?;
            keep_session(state, context.row, context.answers);
            return Ok(Attempt::Answered(Box::new(body)));
        }
        Decided::New { asked } => asked,
    };
    let transition = transition(state, &context, input, asked).await?;
    let guard = match commit(state, &transition, guard).await? {
        (Recorded::Stored, guard) => guard,
        (Recorded::Stale, held) => {
            let read_at = context.read.then_some(context.row.answer_count as usize);
            return Ok(Attempt::Again { held, read_at });
        }
        (Recorded::Gone, _) => {
            return Err(Problem::not_found(format!("no session {:?}", id.as_str())))
        }
    };
    publish(state, context, transition, guard)
        .await
        .map(|body| Attempt::Answered(Box::new(body)))
}

/// The session's transition on a new answer: the planner's next step, with
/// the session's new times.
async fn transition(
    state: &AppState,
    context: &AnswerContext,
    input: &AnswerInput,
    asked: bool,
) -> Result<RecordedAnswer, Problem> {
    let row = &context.row;
    let planner = (context.planner.as_ref())
        .map(|p| p.planner.clone())
        .ok_or_else(|| Problem::internal(format!("session {} has no planner", row.id)))?;
    let mut all: Vec<(String, Answer)> = (context.answers.iter())
        .filter(|a| a.state != input.state)
        .map(|a| (a.state.clone(), a.answer))
        .collect();
    all.extend(input.change.given().map(|a| (input.state.clone(), a)));
    let deadline = std::time::Instant::now() + state.settings.request_timeout;
    let stepped = run_blocking(move || {
        let mut planner = planner
            .lock()
            .map_err(|_| Problem::internal("a planner lock was poisoned"))?;
        next_step(&mut planner, &all, deadline)
    })
    .await
    .map_err(Problem::internal)??;
    let warnings = (!stepped.new_warnings.is_empty()).then(|| {
        let mut all = row.warnings.0.clone();
        all.extend(stepped.new_warnings);
        all
    });
    // A session of a scenario is study data: it does not expire with
    // `--session-ttl`, and is abandoned only after its scenario's time
    // without an answer; it goes at its scenario's expiry, if the scenario
    // set one.
    let (expires_at, abandons_at) = match row.abandon_after {
        _ if row.scenario_id.is_none() => (state.settings.expiry_from_now(), None),
        after => (
            row.expires_at,
            after.map(|after| now_millis().saturating_add(after)),
        ),
    };
    Ok(RecordedAnswer {
        session: row.id.clone(),
        position: row.answer_count as usize,
        state: input.state.clone(),
        change: input.change,
        asked,
        status: stepped.status,
        step: stepped.step,
        // A scenario's sessions share their version's planner, whose tier
        // the scenario's analysis does not record: a restored one reaches
        // it again.
        analysis: stepped.analysis.filter(|_| row.scenario_id.is_none()),
        warnings,
        expires_at,
        abandons_at,
        response_ms: input.response_ms,
        tallied_in: row.scenario_id.as_ref().map(|scenario| TallyKey {
            scenario: scenario.clone(),
            condition: (row.condition.clone()).unwrap_or_else(|| DEFAULT_CONDITION.to_owned()),
        }),
    })
}

/// Commits the transition; what the store did, and the session lock back.
///
/// The commit runs in its own task that holds the session's lock: if this
/// request is dropped (timeout, client gone) while the answer waits in the
/// commit queue, the answer is still committed before any retry reads the
/// session, so the retry is a repeat (a no-op), never a second insert at
/// the same position. The task drops the kept row, now older than the
/// store's, before it lets go of the lock: this request keeps the new one
/// only if it is still there.
async fn commit(
    state: &AppState,
    transition: &RecordedAnswer,
    guard: OwnedMutexGuard<()>,
) -> Result<(Recorded, OwnedMutexGuard<()>), Problem> {
    let (store, live, recorded) = (state.store.clone(), state.live.clone(), transition.clone());
    let (guard, stored) = tokio::spawn(async move {
        let stored = store.record_answer(recorded.clone()).await;
        live.kept.forget(&recorded.session);
        (guard, stored)
    })
    .await
    .map_err(Problem::internal)?;
    Ok((stored?, guard))
}

/// After the commit: the session as it now is, kept for its next answer;
/// then, with the lock released, whoever waits is told, and a finished
/// session of a scenario may refit its prior.
async fn publish(
    state: &AppState,
    context: AnswerContext,
    transition: RecordedAnswer,
    guard: OwnedMutexGuard<()>,
) -> Result<SessionBody, Problem> {
    let AnswerContext {
        mut row,
        mut answers,
        planner,
        ..
    } = context;
    let id = row.id.clone();
    crate::measures::answer_committed();
    // The session lock is held, so the stored session is this one.
    transition.apply(&mut row, &mut answers);
    state.live.planner_in_step(&id, row.warnings.0.len());
    let scenario = row.scenario_id.clone();
    let body = body_of(state, &row, &answers, planner.map(|p| p.words)).await?;
    keep_session(state, row, answers);
    drop(guard);
    state.live.changes.changed(&id);
    if let (Some(scenario), Status::Finished) = (&scenario, transition.status) {
        super::refit::refit_soon(state, scenario);
        state.live.changes.changed(scenario);
    }
    Ok(body)
}

/// A session as this process's last answer or read left it, unless
/// expired. The session lock is held, and every write to such a session in
/// this process (an answer, a deletion of it or its scenario) goes through
/// it or drops what is kept. Another process (PostgreSQL) may have answered
/// it since: then the answer's commit finds the session at another
/// position, what was kept is dropped, and the answer is decided again on
/// the stored session.
///
/// A session of a scenario takes its version's planner. Any other comes
/// with its cached planner; once that is no longer cached, the session is
/// read from the store (what was kept cannot restore one).
async fn kept_session(
    state: &AppState,
    id: &str,
) -> Result<Option<(SessionRow, Vec<AnswerRow>, SessionPlanner)>, Problem> {
    let Some(KeptSession { mut row, answers }) = state.live.kept.get(id, now_millis()) else {
        return Ok(None);
    };
    super::load::settle(&mut row, now_millis());
    if row.scenario_id.is_some() {
        let planner = planner_of(state, &row).await?;
        return Ok(Some((row, answers, planner)));
    }
    match state.live.planner(id, row.warnings.0.len()) {
        Some(planner) => Ok(Some((row, answers, planner))),
        None => {
            state.live.kept.forget(id);
            Ok(None)
        }
    }
}

/// Keeps a session that awaits an answer for its next one (see
/// [`kept_session`]), without what is kept elsewhere: without its
/// request and analysis (its planner's), so that kept rows are small.
fn keep_session(state: &AppState, mut row: SessionRow, answers: Vec<AnswerRow>) {
    if row.status != Status::AwaitingAnswer {
        // A finished session is read from the store, never from an older
        // kept row.
        state.live.kept.forget(&row.id);
        return;
    }
    row.request = String::new();
    row.analysis = None;
    row.results = None;
    state.live.kept.keep(KeptSession { row, answers });
}

/// What answering leads to.
struct Stepped {
    status: Status,
    step: StepRecord,
    /// The analysis to store when taking the step moved the planner to
    /// another strategy tier (so a restart resumes the same way).
    analysis: Option<String>,
    /// The words of the warnings that taking the step added.
    new_warnings: Vec<String>,
}

/// The step after `answers`.
fn next_step(
    planner: &mut Planner,
    answers: &[(String, Answer)],
    deadline: std::time::Instant,
) -> Result<Stepped, Problem> {
    let (tier_before, warnings_before) =
        (planner.analysis().tier, planner.analysis().warnings.len());
    let mut indexed = Vec::with_capacity(answers.len());
    for (state, answer) in answers {
        let candidate = planner
            .task()
            .index
            .get(state)
            .and_then(|&s| planner.candidate_index(s))
            .ok_or_else(|| {
                Problem::internal(format!("stored answer for non-candidate {state:?}"))
            })?;
        indexed.push((candidate, *answer));
    }
    let step = planner
        .step(&indexed, Some(deadline))
        .map_err(|e| match e {
            PlanError::StrategyTooLarge(_)
            | PlanError::ProductTooLarge(_)
            | PlanError::Stopped(_) => Problem::unavailable(e.to_string()),
            other => Problem::internal(other),
        })?;
    let status = Status::after(&step);
    let analysis =
        (planner.analysis().tier != tier_before).then(|| analysis_to_json(planner.analysis()));
    let new_warnings = planner.analysis().warnings[warnings_before..]
        .iter()
        .map(warning_text)
        .collect();
    Ok(Stepped {
        status,
        step: StepRecord::of(&step, answers.len()),
        analysis,
        new_warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::store::steps::StoredStep;
    use sqlx::types::Json;

    /// The museum's words and the ids of its first two candidates.
    fn museum() -> (Lexicon, String, String) {
        let words = Lexicon::of(&crate::examples::example_planner(
            "museum",
            Default::default(),
        ));
        let ids: Vec<String> = words.candidate_ids().map(str::to_owned).collect();
        assert!(ids.len() >= 2, "the museum has two candidates to ask about");
        (words, ids[0].clone(), ids[1].clone())
    }

    /// A museum session asking about its first candidate, with `answers`.
    fn session(status: Status, answers: &[(&str, bool)]) -> (SessionRow, Vec<AnswerRow>) {
        let asking = StepRecord::Ask {
            candidate: 0,
            expected_remaining_cost: 1.0,
            asked_so_far: answers.len(),
            steps_a_no_saves: None,
        };
        let row = SessionRow {
            status,
            step: Some(Json(StoredStep::Record(asking))),
            ..SessionRow::blank("s")
        };
        let answers = (answers.iter())
            .map(|&(state, is_subgoal)| AnswerRow {
                state: state.into(),
                answer: Answer::from(is_subgoal),
            })
            .collect();
        (row, answers)
    }

    fn input(state: &str, is_subgoal: bool) -> AnswerInput {
        AnswerInput {
            state: state.into(),
            change: AnswerChange::Add(Answer::from(is_subgoal)),
            response_ms: None,
            if_match: None,
        }
    }

    #[test]
    fn an_answer_is_decided_from_the_session_alone() {
        let (words, a, b) = museum();
        let (row, answers) = session(Status::AwaitingAnswer, &[]);
        let decided = |i: &AnswerInput| decide(&row, &answers, Some(&words), i);
        assert_eq!(
            decided(&input(&a, true)).unwrap(),
            Decided::New { asked: true }
        );
        assert_eq!(
            decided(&input(&b, false)).unwrap(),
            Decided::New { asked: false }
        );
        let not_one = decided(&input("no such state", true)).unwrap_err();
        assert_eq!(not_one.status().as_u16(), 422);

        let (row, answers) = session(Status::AwaitingAnswer, &[(&b, true)]);
        let decided = |i: &AnswerInput| decide(&row, &answers, Some(&words), i);
        assert_eq!(decided(&input(&b, true)).unwrap(), Decided::Repeat);
        let changed = decided(&input(&b, false)).unwrap_err();
        assert_eq!(changed.status().as_u16(), 409);

        // A finished session repeats what it has and takes nothing new.
        let (row, answers) = session(Status::Finished, &[(&a, true)]);
        let decided = |i: &AnswerInput| decide(&row, &answers, Some(&words), i);
        assert_eq!(decided(&input(&a, true)).unwrap(), Decided::Repeat);
        let late = decided(&input(&b, true)).unwrap_err();
        assert_eq!(late.status().as_u16(), 409);
    }

    #[test]
    fn a_transition_applied_in_memory_is_the_stored_session() {
        let (mut row, mut answers) = session(Status::AwaitingAnswer, &[]);
        let step = StepRecord::Infeasible {
            confirmed: vec![1],
            unachievable_core: vec![1],
            best_effort: None,
        };
        let transition = RecordedAnswer {
            session: "s".into(),
            position: 0,
            state: "a".into(),
            change: AnswerChange::Add(Answer::Yes),
            asked: true,
            status: Status::Finished,
            step: step.clone(),
            analysis: Some("{}".into()),
            warnings: Some(vec!["a warning".into()]),
            expires_at: Some(7),
            abandons_at: Some(9),
            response_ms: Some(1200),
            tallied_in: None,
        };
        transition.apply(&mut row, &mut answers);
        assert_eq!(row.status, Status::Finished);
        assert_eq!(
            row.step.as_ref().map(|s| &s.0),
            Some(&StoredStep::Record(step))
        );
        assert_eq!((row.expires_at, row.abandons_at), (Some(7), Some(9)));
        assert_eq!(row.analysis.as_deref(), Some("{}"));
        assert_eq!(row.warnings.0, ["a warning"]);
        assert_eq!(answers.len(), 1);
        assert!(answers[0].state == "a" && answers[0].answer == Answer::Yes);
    }
}
