//! What a scenario shows (docs/api.md, Scenarios): its body, its join
//! view, the versions of its prior and the stats of its finished sessions.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::conditions::{conditions_of, Comparison, ConditionStats, OutcomeCounts};
use super::results::{CandidateView, ExpectedCost, MaximalSetView};
use super::status::{Progress, Status};
use super::tallies::{ConditionTally, Tallies};
use crate::intervals::Moments;
use implicit_goals_core::learning::Mixture;

/// The scenario body, every field always present (`null` until known).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScenarioBody {
    /// Scenario id.
    pub id: String,
    /// The name it was given.
    pub name: Option<String>,
    /// Status, as a session's.
    pub status: Status,
    /// Progress of the computation.
    pub progress: Option<Progress>,
    /// Resolved options.
    pub options: Value,
    /// `candidates`.
    pub candidates: Option<Vec<CandidateView>>,
    /// `unachievable`.
    pub unachievable: Option<Vec<String>>,
    /// `maximal_sets`.
    pub maximal_sets: Option<Vec<MaximalSetView>>,
    /// `expected_cost` under the current version of the prior.
    pub expected_cost: Option<ExpectedCost>,
    /// Whether it learns from its people.
    pub learn: bool,
    /// The current version of its prior, once computed.
    pub prior: Option<PriorView>,
    /// Its sessions so far.
    pub stats: StatsView,
    /// Its conditions, in its order: one, `default`, unless it names them.
    pub conditions: Vec<ConditionView>,
    /// Whether a join after an abandoned session takes its condition first.
    pub replace_abandoned: bool,
    /// RFC 3339.
    pub created_at: String,
    /// RFC 3339: when it will be deleted unless a session of it is started.
    pub expires_at: Option<String>,
    /// Why the computation failed.
    pub failure: Option<String>,
    /// Validation and analysis warnings.
    pub warnings: Vec<String>,
    /// The key that lets participants join (`null` for a scenario stored
    /// before scenarios had one: replace it to get one).
    pub join_key: Option<String>,
    /// The page's address for participants: `/#/join/{id}/{join_key}`.
    pub join_path: Option<String>,
    /// RFC 3339: when it closed to joins (the operator's close, or its
    /// `closes_at` once passed).
    pub closed_at: Option<String>,
}

/// One condition of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConditionView {
    /// Its name.
    pub name: String,
    /// Whether it learns its prior.
    pub learn: bool,
    /// Its options, the scenario's with its own over them (once computed).
    pub options: Option<Value>,
    /// The version of its prior a session joining now takes (once
    /// computed).
    pub prior_version: Option<i64>,
    /// Its expected costs under that version (once computed).
    pub expected_cost: Option<ExpectedCost>,
}

/// What a participant may see of a scenario before joining it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JoinView {
    /// Scenario id.
    pub id: String,
    /// The name it was given.
    pub name: Option<String>,
    /// Status, as a session's.
    pub status: Status,
    /// What a participant reads first.
    pub intro: Option<String>,
    /// What a participant consents to by joining.
    pub consent: Option<String>,
    /// Whether a join would be taken now.
    pub accepting: bool,
}

/// The page's address at which a participant joins scenario `id`.
pub fn join_path(id: &str, join_key: &str) -> String {
    format!("/#/join/{id}/{join_key}")
}

/// One version of a scenario's prior.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PriorView {
    /// 0: the declared prior; then one per fit.
    pub version: i64,
    /// The finished sessions it was fitted on.
    pub sessions_used: i64,
    /// Its classes.
    pub classes: Vec<ClassView>,
    /// The log-likelihood of those sessions' answers (`null` for version 0).
    pub log_likelihood: Option<f64>,
    /// Its BIC (`null` for version 0).
    pub bic: Option<f64>,
}

/// One class of a prior.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClassView {
    /// `π[c]`.
    pub weight: f64,
    /// `θ[c][q]` by candidate id, in candidate order.
    pub p: serde_json::Map<String, Value>,
}

/// What a fitted version stores: a [`PriorView`] but its version and count.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StoredPrior {
    /// Its classes.
    pub classes: Vec<ClassView>,
    /// The log-likelihood.
    pub log_likelihood: f64,
    /// Its BIC.
    pub bic: f64,
}

/// The classes of `mixture` over candidates `ids` (in candidate order).
pub fn class_views(mixture: &Mixture, ids: &[String]) -> Vec<ClassView> {
    (mixture.weights.iter().zip(&mixture.theta))
        .map(|(&weight, theta)| ClassView {
            weight,
            p: ids
                .iter()
                .zip(theta)
                .map(|(id, &p)| (id.clone(), Value::from(p)))
                .collect(),
        })
        .collect()
}

/// The mixture of `classes` over candidates `ids`, or why it does not fit
/// them (a stored version of other candidates).
pub fn mixture_of(classes: &[ClassView], ids: &[String]) -> Result<Mixture, String> {
    let mut theta = Vec::with_capacity(classes.len());
    for class in classes {
        let row = ids
            .iter()
            .map(|id| {
                (class.p.get(id).and_then(Value::as_f64))
                    .ok_or_else(|| format!("the stored prior has no probability for {id:?}"))
            })
            .collect::<Result<Vec<f64>, String>>()?;
        theta.push(row);
    }
    Ok(Mixture {
        weights: classes.iter().map(|c| c.weight).collect(),
        theta,
    })
}

/// The stats of a scenario's sessions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StatsView {
    /// Its sessions, finished or not.
    pub sessions: i64,
    /// Its finished sessions (the rest count from here on).
    pub finished: i64,
    /// Questions asked per finished session.
    pub questions: QuestionStats,
    /// Per candidate, in candidate order: how often it was asked, confirmed
    /// and denied (answers volunteered count as confirmed or denied only).
    pub candidates: Vec<CandidateStats>,
    /// Finished sessions by outcome kind.
    pub outcomes: OutcomeCounts,
    /// Each condition's figures, in the scenario's order.
    pub conditions: Vec<ConditionStats>,
    /// Each condition after the first against the first.
    pub comparison: Vec<Comparison>,
}

/// Questions per finished session.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QuestionStats {
    /// Their mean (`null` before the first finished session).
    pub mean: Option<f64>,
    /// Their standard deviation over the finished sessions (population,
    /// dividing by their number; `null` before the first).
    pub sd: Option<f64>,
    /// How many sessions were asked each number of questions, by that
    /// number.
    pub counts: BTreeMap<usize, i64>,
}

/// One candidate's answers.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct CandidateStats {
    /// Candidate id.
    pub state: String,
    /// Asked (not volunteered).
    pub asked: i64,
    /// Answered yes.
    pub confirmed: i64,
    /// Answered no.
    pub denied: i64,
}

/// The stats of a scenario with conditions `names` from its `tallies`,
/// over candidates `ids`.
pub fn stats_of(names: &[String], tallies: &Tallies, ids: &[String]) -> StatsView {
    let kept = &tallies.conditions;
    let total = |f: fn(&ConditionTally) -> i64| kept.iter().map(f).sum::<i64>();
    let finished = total(|t| t.finished);
    let mut counts = BTreeMap::new();
    for tally in &tallies.questions {
        *counts.entry(tally.questions.max(0) as usize).or_insert(0) += tally.sessions;
    }
    let candidates = (ids.iter())
        .map(|state| {
            let of = tallies.candidates.iter().filter(|c| c.state == *state);
            let mut stats = CandidateStats {
                state: state.clone(),
                asked: 0,
                confirmed: 0,
                denied: 0,
            };
            for tally in of {
                stats.asked += tally.asked;
                stats.confirmed += tally.confirmed;
                stats.denied += tally.denied;
            }
            stats
        })
        .collect();
    // Over every finished session, dividing by their number.
    let all = Moments::of_sums(
        finished.max(0) as u64,
        total(|t| t.questions),
        total(|t| t.question_squares),
    );
    let (mean, sd) = match all.n {
        0 => (None, None),
        n => (
            Some(all.mean),
            Some((all.squared_deviations / n as f64).sqrt()),
        ),
    };
    let (conditions, comparison) = conditions_of(names, tallies);
    StatsView {
        sessions: total(|t| t.sessions),
        finished,
        questions: QuestionStats { mean, sd, counts },
        candidates,
        outcomes: OutcomeCounts {
            achievable: total(|t| t.achievable),
            infeasible: total(|t| t.infeasible),
        },
        conditions,
        comparison,
    }
}
