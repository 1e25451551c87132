//! The figures of each condition of a scenario, side by side, and each
//! condition against the first (docs/api.md, Conditions): what a
//! researcher reports, from the tallies of the finished sessions.

use serde::{Deserialize, Serialize};

use super::tallies::{ConditionTally, Tallies};
use crate::intervals::{summary, welch, Moments};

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

/// The questions of a condition's finished sessions, as moments.
fn questions_of(tally: &ConditionTally) -> Moments {
    Moments::of_sums(
        tally.finished.max(0) as u64,
        tally.questions,
        tally.question_squares,
    )
}

/// The figures of conditions `names` from the scenario's `tallies`, and
/// each condition after the first against it.
pub fn conditions_of(
    names: &[String],
    tallies: &Tallies,
) -> (Vec<ConditionStats>, Vec<Comparison>) {
    let tally_of = |name: &str| -> ConditionTally {
        (tallies.conditions.iter())
            .find(|t| t.condition == name)
            .cloned()
            .unwrap_or_default()
    };
    let stats = (names.iter())
        .map(|name| condition_stats(name, &tally_of(name), tallies))
        .collect();
    let Some(first) = names.first() else {
        return (stats, Vec::new());
    };
    let baseline = questions_of(&tally_of(first));
    let comparison = (names.iter().skip(1))
        .map(|name| {
            let these = questions_of(&tally_of(name));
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

fn condition_stats(name: &str, tally: &ConditionTally, tallies: &Tallies) -> ConditionStats {
    let figures = summary(&questions_of(tally));
    let median = (tallies.medians.iter())
        .find(|(condition, _)| condition == name)
        .map(|(_, median)| *median);
    ConditionStats {
        name: name.to_owned(),
        sessions: tally.sessions,
        finished: tally.finished,
        abandoned: tally.abandoned,
        questions: QuestionFigures {
            mean: figures.mean,
            sd: figures.sd,
            ci95: figures.ci95,
        },
        response_ms: ResponseFigures { median },
        outcomes: OutcomeCounts {
            achievable: tally.achievable,
            infeasible: tally.infeasible,
        },
    }
}
