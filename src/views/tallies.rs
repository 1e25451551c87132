//! A scenario's tallies, by condition, as the store reads them: what the
//! stats of its body are made of (docs/decisions.md, How the stats are
//! kept).

/// One condition's tallies as stored.
#[derive(Debug, Clone, Default, PartialEq, Eq, sqlx::FromRow)]
pub struct ConditionTally {
    /// The condition.
    pub condition: String,
    /// Its sessions.
    pub sessions: i64,
    /// Its finished sessions.
    pub finished: i64,
    /// Its abandoned sessions (with those past their time the sweep has
    /// not counted yet, once read).
    pub abandoned: i64,
    /// The sum of the questions of its finished sessions.
    pub questions: i64,
    /// The sum of their squares.
    pub question_squares: i64,
    /// Its finished sessions with a policy for every true subgoal.
    pub achievable: i64,
    /// Its finished sessions with none.
    pub infeasible: i64,
    /// How many response times its finished sessions have.
    pub response_times: i64,
}

/// One candidate's answers in one condition's finished sessions.
#[derive(Debug, Clone, PartialEq, Eq, sqlx::FromRow)]
pub struct CandidateTally {
    /// The condition.
    pub condition: String,
    /// The candidate.
    pub state: String,
    /// Asked.
    pub asked: i64,
    /// Answered yes.
    pub confirmed: i64,
    /// Answered no.
    pub denied: i64,
}

/// How many of a condition's finished sessions were asked some number of
/// questions.
#[derive(Debug, Clone, PartialEq, Eq, sqlx::FromRow)]
pub struct QuestionTally {
    /// The condition.
    pub condition: String,
    /// The number of questions.
    pub questions: i64,
    /// How many sessions.
    pub sessions: i64,
}

/// A scenario's tallies, read in one snapshot.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Tallies {
    /// Each condition's that has had a session, with the sessions past
    /// their time that are not yet marked abandoned counted in.
    pub conditions: Vec<ConditionTally>,
    /// By condition and number of questions.
    pub questions: Vec<QuestionTally>,
    /// By condition and candidate.
    pub candidates: Vec<CandidateTally>,
    /// Each condition's median response time, by name.
    pub medians: Vec<(String, f64)>,
}
