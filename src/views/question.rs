//! A candidate in the words a person is asked about it: the question and
//! why it is asked (docs/api.md, Questions).

use serde::{Deserialize, Serialize};

use super::lexicon::Lexicon;

/// A candidate in the words a person is asked about it (docs/api.md, Questions).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CandidateQuestion {
    /// State id.
    pub state: String,
    /// Its label.
    pub label: String,
    /// `Do you want the route to pass through {label}?`
    pub question: String,
    /// Why it is asked.
    pub explanation: String,
}

/// The question and explanation of candidate `candidate`: the same words
/// as in `next_query` when it is asked.
pub fn candidate_question(words: &Lexicon, candidate: usize) -> CandidateQuestion {
    let (task, analysis) = (words.task(), words.analysis());
    let state = analysis.candidates[candidate] as usize;
    let label = task.states[state].display_label();
    let models = &analysis.bottleneck_in[candidate];
    CandidateQuestion {
        state: task.states[state].id.clone(),
        label: label.to_owned(),
        question: format!("Do you want the route to pass through {label}?"),
        explanation: explanation(label, models, &task.human_names, &analysis.human_groups),
    }
}

/// Every candidate's question and explanation, in candidate order; the one
/// asked now for its price (`priced`: the candidate and the steps a "no"
/// saves) says so, as when it is asked.
pub fn candidate_questions(
    words: &Lexicon,
    priced: Option<(usize, f64)>,
) -> Vec<CandidateQuestion> {
    (0..words.analysis().candidates.len())
        .map(|i| {
            let mut question = candidate_question(words, i);
            if let Some((_, steps)) = priced.filter(|&(asked, _)| asked == i) {
                question.explanation = with_priced_reason(&question.explanation, steps);
            }
            question
        })
        .collect()
}

/// The explanation of a question the rule would not ask, worth its price:
/// what a "no" saves in expected steps, or, where it saves less than a
/// tenth of one, that the route can then be surer.
pub fn with_priced_reason(explanation: &str, steps: f64) -> String {
    if steps >= 0.05 {
        format!("{explanation} If you say no, the route can be about {steps:.1} steps shorter on average.")
    } else {
        format!("{explanation} If you say no, the route can be surer to reach the goal.")
    }
}

/// Why a candidate is asked, in the words of docs/api.md: the names of the ways of
/// seeing the task in which it is a bottleneck when all of them have one,
/// else how many of the distinct ways (models with the same support graph
/// count once) it is one in.
fn explanation(
    label: &str,
    models: &[usize],
    names: &[Option<String>],
    groups: &[usize],
) -> String {
    let named: Option<Vec<&str>> = models
        .iter()
        .map(|&i| names.get(i).and_then(|n| n.as_deref()))
        .collect();
    if let Some(named) = named.filter(|n| !n.is_empty()) {
        let mut once: Vec<&str> = Vec::new();
        for name in named {
            if !once.contains(&name) {
                once.push(name);
            }
        }
        return format!(
            "Every route to the goal passes {label} if the task is seen as: {}.",
            once.join("; ")
        );
    }
    let mut seen: Vec<usize> = models.iter().map(|&i| groups[i]).collect();
    seen.sort_unstable();
    seen.dedup();
    let all = groups.iter().max().map_or(0, |&g| g + 1);
    if seen.len() == all {
        format!("In every way you might see the task, every route to the goal passes {label}.")
    } else {
        format!(
            "In {} of the {all} ways you might see the task, every route to the goal passes {label}.",
            seen.len()
        )
    }
}

#[cfg(test)]
mod tests {
    use super::explanation;

    const BRIDGE: &str = "the river bridge";

    #[test]
    fn explanations_count_distinct_ways_of_seeing_the_task() {
        // Models 0 and 2 share a support graph: three models, two ways.
        let groups = [0, 1, 0];
        let unnamed = [None, None, None];
        assert_eq!(
            explanation(BRIDGE, &[0, 2], &unnamed, &groups),
            "In 1 of the 2 ways you might see the task, every route to the goal passes the river bridge."
        );
        assert_eq!(
            explanation(BRIDGE, &[0, 1, 2], &unnamed, &groups),
            "In every way you might see the task, every route to the goal passes the river bridge."
        );
    }

    #[test]
    fn explanations_list_names_once_in_index_order_when_all_are_named() {
        let groups = [0, 1, 2];
        let name = |n: &str| Some(n.to_owned());
        let names = [
            name("over the bridge"),
            name("by metro"),
            name("over the bridge"),
        ];
        assert_eq!(
            explanation(BRIDGE, &[0, 1, 2], &names, &groups),
            "Every route to the goal passes the river bridge if the task is seen as: over the bridge; by metro."
        );
        // One model in `bottleneck_in` without a name: the counting sentence.
        let partly = [name("over the bridge"), None, name("by metro")];
        assert_eq!(
            explanation(BRIDGE, &[0, 1], &partly, &groups),
            "In 2 of the 3 ways you might see the task, every route to the goal passes the river bridge."
        );
        // Names of models outside `bottleneck_in` do not matter.
        assert_eq!(
            explanation(BRIDGE, &[0, 2], &partly, &groups),
            "Every route to the goal passes the river bridge if the task is seen as: over the bridge; by metro."
        );
    }
}
