//! A query state: what the person has said about each candidate.

use crate::sets::{CandidateIndex, CandidateSet};

/// One answer about a candidate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Answer {
    /// It is a subgoal.
    Yes,
    /// It is not.
    No,
    /// The person does not know: never asked again, and unknown for the
    /// outcome.
    NotSure,
}

/// The query state `(K, N, S)`: candidates confirmed, denied and answered
/// "not sure"; the rest, `U`, are unknown.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct Knowledge {
    /// `K`.
    pub known: CandidateSet,
    /// `N`.
    pub denied: CandidateSet,
    /// `S`.
    pub unsure: CandidateSet,
}

impl Knowledge {
    /// No answer yet.
    pub const NONE: Knowledge = Knowledge {
        known: CandidateSet::EMPTY,
        denied: CandidateSet::EMPTY,
        unsure: CandidateSet::EMPTY,
    };

    /// `(K, N)` without "not sure" answers.
    pub fn of(known: CandidateSet, denied: CandidateSet) -> Knowledge {
        Knowledge {
            known,
            denied,
            unsure: CandidateSet::EMPTY,
        }
    }

    /// The state after `answers`, in any order (a later answer about the
    /// same candidate replaces an earlier one).
    pub fn after(answers: &[(CandidateIndex, Answer)]) -> Knowledge {
        (answers.iter()).fold(Knowledge::NONE, |k, &(q, answer)| k.with(q, answer))
    }

    /// The state with `answer` about `q`.
    pub fn with(self, q: CandidateIndex, answer: Answer) -> Knowledge {
        let mut next = Knowledge {
            known: self.known.without(q),
            denied: self.denied.without(q),
            unsure: self.unsure.without(q),
        };
        match answer {
            Answer::Yes => next.known.insert(q),
            Answer::No => next.denied.insert(q),
            Answer::NotSure => next.unsure.insert(q),
        }
        next
    }

    /// The states an answer about `q` leads to, with their chances: yes
    /// and no share `1 − rate` by `p`; "not sure" only where `rate` is
    /// above 0.
    pub fn branches(self, q: CandidateIndex, p: f64, rate: f64) -> Vec<(Knowledge, f64)> {
        let sure = 1.0 - rate;
        let mut next = vec![
            (self.with(q, Answer::Yes), sure * p),
            (self.with(q, Answer::No), sure * (1.0 - p)),
        ];
        if rate > 0.0 {
            next.push((self.with(q, Answer::NotSure), rate));
        }
        next
    }

    /// `U` among `all`.
    pub fn unknown(&self, all: CandidateSet) -> CandidateSet {
        all.difference(self.known.union(self.denied).union(self.unsure))
    }
}

impl From<bool> for Answer {
    /// `is_subgoal` as an answer.
    fn from(is_subgoal: bool) -> Answer {
        if is_subgoal {
            Answer::Yes
        } else {
            Answer::No
        }
    }
}

impl Answer {
    /// `is_subgoal` of a sure answer; `None` for "not sure".
    pub fn is_subgoal(self) -> Option<bool> {
        match self {
            Answer::Yes => Some(true),
            Answer::No => Some(false),
            Answer::NotSure => None,
        }
    }

    /// The answer whose [`Answer::is_subgoal`] this is.
    pub fn of_is_subgoal(is_subgoal: Option<bool>) -> Answer {
        is_subgoal.map_or(Answer::NotSure, Answer::from)
    }
}
