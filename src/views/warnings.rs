//! The words of the core's analysis warnings, as the session body's
//! `warnings` lists them.

use implicit_goals_core::analysis::warnings::{LookaheadReason, OptionMap, Warning};
use implicit_goals_core::fields::{pointer_join, FieldWarning};

/// One warning as a sentence, starting with the field it is about where
/// there is one.
pub fn warning_text(warning: &Warning) -> String {
    match warning {
        Warning::UnusedEntry { map, id } => {
            let field = match map {
                OptionMap::Priors => "/options/priors",
                OptionMap::Costs => "/options/costs",
            };
            format!(
                "{}: {id:?} is not a candidate; this entry is unused",
                pointer_join(field, id)
            )
        }
        Warning::ReducedStrategy { knowledge_states } => format!(
            "the full search for the optimal strategy exceeded {knowledge_states} knowledge \
             states, so every candidate that no maximal set compatible with the confirmed ones \
             contains is asked first (optimal by the paper's theorem for uniform costs and \
             priors): expected costs stay exact, ties between equally good questions may fall \
             differently"
        ),
        Warning::ApproximatePricedStrategy {
            candidates,
            knowledge_states,
            values,
        } => format!(
            "approximate strategy: the exact search with a price on questions takes at most \
             {candidates} open candidates, {knowledge_states} knowledge states and the values of \
             {values} sets, and this task needs more, so where every possible subgoal can be \
             honoured the next question is the one whose \"no\" gains the most value over its \
             price, while that is above 0, and elsewhere the best one assuming later questions \
             follow query_all's order (skipping those that cannot matter); expected costs are \
             estimates"
        ),
        Warning::ApproximateStrategy(reason) => {
            let why = match reason {
                LookaheadReason::Candidates { open, allowed } => format!(
                    "{open} candidates are open, more than the {allowed} allowed for the exact \
                     search"
                ),
                LookaheadReason::Budget { knowledge_states } => format!(
                    "the exact search for the optimal strategy exceeded {knowledge_states} \
                     knowledge states"
                ),
            };
            format!(
                "approximate strategy: {why}, so each question is the best one assuming later \
                 questions follow query_all's order (skipping those that cannot matter); \
                 expected costs are that estimate, an upper bound on the true expected cost and \
                 never above query_all's"
            )
        }
    }
}

/// Validation's warnings as sentences, each starting with its field.
pub fn validation_warnings(validation: &[FieldWarning]) -> Vec<String> {
    validation
        .iter()
        .map(|w| format!("{}: {}", w.pointer, w.message))
        .collect()
}

/// Every warning of a session so far: validation's, then the analysis's.
pub fn session_warnings(validation: &[FieldWarning], analysis: &[Warning]) -> Vec<String> {
    let mut all = validation_warnings(validation);
    all.extend(analysis.iter().map(warning_text));
    all
}
