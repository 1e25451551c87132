//! The figures of each condition of a scenario, side by side, and each
//! condition against the first (docs/api.md, Conditions): what a
//! researcher reports, from the finished sessions.

use serde::{Deserialize, Serialize};

use super::study::StudyRow;
use crate::intervals::{median, summary, welch};

/// One condition's figures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConditionStats {
    /// Its name.
    pub name: String,
    /// Its sessions, finished or not.
    pub sessions: i64,
    /// Its finished sessions.
    pub finished: i64,
    /// Its abandoned sessions.
    pub abandoned: i64,
    /// The questions asked per finished session.
    pub questions: QuestionFigures,
    /// The person's time to answer a question.
    pub response_ms: ResponseFigures,
    /// Its finished sessions by outcome kind.
    pub outcomes: OutcomeCounts,
}

/// Questions per finished session: `null` until there are enough.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct QuestionFigures {
    /// Their mean (one session on).
    pub mean: Option<f64>,
    /// Their standard deviation, dividing by n − 1 (two sessions on).
    pub sd: Option<f64>,
    /// The 95% interval of the mean, Student's t on n − 1 degrees of
    /// freedom (two sessions on).
    pub ci95: Option<[f64; 2]>,
}

/// Times to answer the questions asked, as the people's clients measured
/// them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ResponseFigures {
    /// Their median (`null` before the first).
    pub median: Option<f64>,
}

/// A condition against the first.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    /// The condition.
    pub condition: String,
    /// The first condition's name.
    pub against: String,
    /// Its mean questions minus the first's (one session each on).
    pub difference: Option<f64>,
    /// Welch's 95% interval of the difference (two sessions each on).
    pub ci95: Option<[f64; 2]>,
    /// Its Welch–Satterthwaite degrees of freedom (two sessions each on,
    /// and `null` while neither condition varies).
    pub df: Option<f64>,
}

/// Finished sessions by outcome kind.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct OutcomeCounts {
    /// With a policy for every true implicit subgoal.
    pub achievable: i64,
    /// With no such policy.
    pub infeasible: i64,
}

/// The outcomes of finished sessions `rows`.
pub fn outcomes_of<'a>(rows: impl IntoIterator<Item = &'a StudyRow>) -> OutcomeCounts {
    let mut outcomes = OutcomeCounts::default();
    for row in rows {
        match row.outcome_kind.as_deref() {
            Some("achievable") => outcomes.achievable += 1,
            Some("infeasible") => outcomes.infeasible += 1,
            _ => {}
        }
    }
    outcomes
}

/// How many sessions a condition has.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ConditionCounts {
    /// All of them.
    pub sessions: i64,
    /// The abandoned ones.
    pub abandoned: i64,
}

/// The figures of conditions `names` (with their counts) over the finished
/// sessions `rows`, and each condition after the first against it.
pub fn conditions_of(
    names: &[(String, ConditionCounts)],
    rows: &[StudyRow],
) -> (Vec<ConditionStats>, Vec<Comparison>) {
    let questions_of = |name: &str| -> Vec<f64> {
        (rows.iter())
            .filter(|r| r.condition == name)
            .map(|r| r.questions as f64)
            .collect()
    };
    let stats = (names.iter())
        .map(|(name, counts)| condition_stats(name, *counts, rows))
        .collect();
    let Some((first, _)) = names.first() else {
        return (stats, Vec::new());
    };
    let baseline = questions_of(first);
    let comparison = (names.iter().skip(1))
        .map(|(name, _)| {
            let these = questions_of(name);
            let (a, b) = (summary(&baseline).mean, summary(&these).mean);
            let welch = welch(&baseline, &these);
            Comparison {
                condition: name.clone(),
                against: first.clone(),
                difference: a.zip(b).map(|(a, b)| b - a),
                ci95: welch.map(|w| w.ci95),
                df: welch.and_then(|w| w.df),
            }
        })
        .collect();
    (stats, comparison)
}

fn condition_stats(name: &str, counts: ConditionCounts, rows: &[StudyRow]) -> ConditionStats {
    let finished: Vec<&StudyRow> = rows.iter().filter(|r| r.condition == name).collect();
    let questions: Vec<f64> = finished.iter().map(|r| r.questions as f64).collect();
    let mut times: Vec<f64> = (finished.iter())
        .flat_map(|r| r.answers.iter())
        .filter(|a| a.asked)
        .filter_map(|a| a.response_ms.map(|ms| ms as f64))
        .collect();
    let outcomes = outcomes_of(finished.iter().copied());
    let figures = summary(&questions);
    ConditionStats {
        name: name.to_owned(),
        sessions: counts.sessions,
        finished: finished.len() as i64,
        abandoned: counts.abandoned,
        questions: QuestionFigures {
            mean: figures.mean,
            sd: figures.sd,
            ci95: figures.ci95,
        },
        response_ms: ResponseFigures {
            median: median(&mut times),
        },
        outcomes,
    }
}
