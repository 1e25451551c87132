//! What a session's words are rendered from: its task (state ids, labels,
//! action names, the names of the ways of seeing it) and its analysis,
//! taken from its planner once and shared without the planner's lock, so
//! that reading a session never waits for another's step. The results,
//! the same on every read, are rendered once here.

use std::sync::Arc;

use implicit_goals_core::analysis::outcome::{Outcome, PolicyFor};
use implicit_goals_core::product::Memory;
use implicit_goals_core::{Analysis, Planner, Step, Task};

use super::results::{results_view, ResultsView};

/// A session's task and analysis, for its words.
#[derive(Debug)]
pub struct Lexicon {
    task: Arc<Task>,
    analysis: Analysis,
    results: ResultsView,
}

impl Lexicon {
    /// The words of `planner`'s session as its analysis now stands.
    pub fn of(planner: &Planner) -> Lexicon {
        let (task, analysis) = (planner.shared_task(), planner.analysis().clone());
        let results = results_view(&task, &analysis);
        Lexicon {
            task,
            analysis,
            results,
        }
    }

    /// The task.
    pub fn task(&self) -> &Task {
        &self.task
    }

    /// The analysis.
    pub fn analysis(&self) -> &Analysis {
        &self.analysis
    }

    /// The results, before any answer.
    pub fn results(&self) -> &ResultsView {
        &self.results
    }

    /// The candidates' state ids, in candidate order.
    pub fn candidate_ids(&self) -> impl Iterator<Item = &str> {
        (self.analysis.candidates.iter()).map(|&s| self.task.states[s as usize].id.as_str())
    }

    /// The state id of candidate `candidate`, if there is one.
    pub fn candidate_id(&self, candidate: usize) -> Option<&str> {
        let state = *self.analysis.candidates.get(candidate)?;
        Some(self.task.states[state as usize].id.as_str())
    }

    /// The state id of state `state`, if there is one.
    pub fn state_id(&self, state: u32) -> Option<&str> {
        Some(self.task.states.get(state as usize)?.id.as_str())
    }

    /// Whether `step` names only candidates, states and actions this
    /// session has (a stored step read back may not).
    pub fn fits(&self, step: &Step) -> bool {
        let states = self.task.states.len();
        let state = |s: &u32| (*s as usize) < states;
        let actions = self.task.robot.num_actions();
        let candidates = self.analysis.candidates.len();
        let plan = |p: &PolicyFor| {
            p.subgoals.iter().all(state)
                && p.behaviour.route.iter().all(state)
                && p.order.iter().flatten().all(state)
                && (p.rules.iter()).all(|r| state(&r.state) && (r.action as usize) < actions)
                && (p.rules.iter()).all(|r| match r.memory {
                    Memory::Visited(set) => set.iter().all(|i| i < candidates),
                    Memory::Progress(_) => true,
                })
        };
        match step {
            Step::Ask { candidate, .. } => *candidate < candidates,
            Step::Finished(Outcome::Achievable {
                plan: p, left_out, ..
            }) => plan(p) && left_out.iter().all(state),
            Step::Finished(Outcome::Infeasible {
                confirmed,
                unachievable_core,
                best_effort,
            }) => {
                confirmed.iter().all(state)
                    && unachievable_core.iter().all(state)
                    && best_effort.iter().all(plan)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::views::step::step_view;

    #[test]
    fn a_step_naming_what_the_session_lacks_has_no_words() {
        let words = Lexicon::of(&crate::examples::example_planner(
            "museum",
            Default::default(),
        ));
        let n = words.analysis().candidates.len();
        let ask = |candidate| Step::Ask {
            candidate,
            expected_remaining_cost: 1.0,
            steps_a_no_saves: None,
        };
        assert!(step_view(&words, &ask(n - 1), 0).is_some());
        assert!(step_view(&words, &ask(n), 0).is_none());
        let beyond = words.task().states.len() as u32;
        let infeasible = Step::Finished(Outcome::Infeasible {
            confirmed: vec![beyond],
            unachievable_core: vec![],
            best_effort: None,
        });
        assert!(step_view(&words, &infeasible, 0).is_none());
    }
}
