//! A stored step in words: a record rendered through its session's
//! lexicon, or the words a row written before records holds, as they
//! were.

use crate::problem::Problem;
use crate::store::steps::StoredStep;
use crate::views::lexicon::Lexicon;
use crate::views::step::{step_view, StepView};
use crate::views::study::outcome_summary;

/// The step in words; a record needs its session's `words`.
pub(super) fn step_in_words(
    stored: &StoredStep,
    words: Option<&Lexicon>,
) -> Result<StepView, Problem> {
    match stored {
        StoredStep::View(view) => Ok(view.clone()),
        StoredStep::Record(record) => {
            let words =
                words.ok_or_else(|| Problem::internal("a stored step without its words"))?;
            let (step, asked_so_far) = record.step();
            step_view(words, &step, asked_so_far)
                .ok_or_else(|| Problem::internal("a stored step names what its session lacks"))
        }
    }
}

/// The state id of the candidate the step asks about, while it asks.
pub(super) fn asking(stored: &StoredStep, words: &Lexicon) -> Option<String> {
    match stored {
        StoredStep::View(view) => view.next_query.as_ref().map(|q| q.state.clone()),
        StoredStep::Record(record) => Some(words.candidate_id(record.asking()?)?.to_owned()),
    }
}

/// How the session ended (`achievable` or `infeasible`) and the subgoals
/// its policy honours; none while it asks.
pub(super) fn ending(
    stored: Option<&StoredStep>,
    words: Option<&Lexicon>,
) -> Result<(Option<String>, Vec<String>), Problem> {
    let record = match stored {
        None => return Ok((None, Vec::new())),
        Some(StoredStep::View(view)) => return Ok(outcome_summary(Some(view))),
        Some(StoredStep::Record(record)) => record,
    };
    let Some((kind, subgoals)) = record.ending() else {
        return Ok((None, Vec::new()));
    };
    let words = words.ok_or_else(|| Problem::internal("a stored outcome without its words"))?;
    let ids = (subgoals.iter())
        .map(|&s| words.state_id(s).map(str::to_owned))
        .collect::<Option<Vec<_>>>()
        .ok_or_else(|| Problem::internal("a stored outcome names what its session lacks"))?;
    Ok((Some(kind.to_owned()), ids))
}
