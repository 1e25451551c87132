//! The stored form of a session's step: what the planning core computed
//! (the candidate asked, or the outcome with its policies), as candidate,
//! state and action indices and numbers, never words. The words are
//! rendered when the session is read ([`crate::views::lexicon`]), so a
//! change to a question's wording or to a response field reaches stored
//! sessions and changes no stored row. Rows written before records were
//! stored hold the rendered step; they read back as they were.

use serde::{Deserialize, Serialize};

use implicit_goals_core::analysis::outcome::{Outcome, PolicyFor};
use implicit_goals_core::behaviour::Behaviour;
use implicit_goals_core::product::{Memory, Rule};
use implicit_goals_core::Step;

use crate::views::step::StepView;

/// A step as a row holds it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum StoredStep {
    /// What the core computed (every row this release writes).
    Record(StepRecord),
    /// The step in words, as rows written before records hold it.
    View(StepView),
}

/// A step as the core computed it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "step", rename_all = "snake_case")]
pub enum StepRecord {
    /// Ask about a candidate.
    Ask {
        /// Its index among the candidates.
        candidate: usize,
        /// `Q(K, N)`.
        expected_remaining_cost: f64,
        /// The answers it comes after.
        asked_so_far: usize,
        /// Asked for its price: the expected steps a "no" saves.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        steps_a_no_saves: Option<f64>,
    },
    /// Finished: a policy honours `K ∪ U ∪ S`, or what is kept of it.
    Achievable {
        /// The policy.
        plan: PlanRecord,
        /// The "not sure" candidates it leaves out (states).
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        left_out: Vec<u32>,
        /// The chance that none of them is wanted.
        #[serde(default = "certain")]
        honour_probability: f64,
    },
    /// Finished: what the user confirmed is not achievable.
    Infeasible {
        /// `K` (states).
        confirmed: Vec<u32>,
        /// A minimal unachievable subset of `K` (states).
        unachievable_core: Vec<u32>,
        /// The best policy among the maximal achievable subsets of `K`.
        best_effort: Option<PlanRecord>,
    },
}

/// The honour probability of a record stored before there was one.
fn certain() -> f64 {
    1.0
}

/// A policy with what it honours and how it behaves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanRecord {
    /// Its subgoals (states, in state order).
    subgoals: Vec<u32>,
    /// Its value.
    value: f64,
    /// Its rules as `[state, memory, action]`: the memory is the visited
    /// set's bits, or with an order the progress along it.
    rules: Vec<(u32, u64, u32)>,
    /// An ordered policy's visiting order (states).
    order: Option<Vec<u32>>,
    /// Its chance of reaching the goal with every subgoal.
    reach_probability: f64,
    /// Its expected steps to the goal, given that it is reached.
    expected_steps: Option<f64>,
    /// Its most probable route (states).
    route: Vec<u32>,
}

impl StepRecord {
    /// The record of `step` after `asked_so_far` answers.
    pub fn of(step: &Step, asked_so_far: usize) -> StepRecord {
        match step {
            Step::Ask {
                candidate,
                expected_remaining_cost,
                steps_a_no_saves,
            } => StepRecord::Ask {
                candidate: *candidate,
                expected_remaining_cost: *expected_remaining_cost,
                asked_so_far,
                steps_a_no_saves: *steps_a_no_saves,
            },
            Step::Finished(Outcome::Achievable {
                plan,
                left_out,
                honour_probability,
            }) => StepRecord::Achievable {
                plan: PlanRecord::of(plan),
                left_out: left_out.clone(),
                honour_probability: *honour_probability,
            },
            Step::Finished(Outcome::Infeasible {
                confirmed,
                unachievable_core,
                best_effort,
            }) => StepRecord::Infeasible {
                confirmed: confirmed.clone(),
                unachievable_core: unachievable_core.clone(),
                best_effort: best_effort.as_ref().map(PlanRecord::of),
            },
        }
    }

    /// The step it records, with the answers it comes after.
    pub fn step(&self) -> (Step, usize) {
        match self {
            StepRecord::Ask {
                candidate,
                expected_remaining_cost,
                asked_so_far,
                steps_a_no_saves,
            } => (
                Step::Ask {
                    candidate: *candidate,
                    expected_remaining_cost: *expected_remaining_cost,
                    steps_a_no_saves: *steps_a_no_saves,
                },
                *asked_so_far,
            ),
            StepRecord::Achievable {
                plan,
                left_out,
                honour_probability,
            } => (
                Step::Finished(Outcome::Achievable {
                    plan: plan.policy(),
                    left_out: left_out.clone(),
                    honour_probability: *honour_probability,
                }),
                0,
            ),
            StepRecord::Infeasible {
                confirmed,
                unachievable_core,
                best_effort,
            } => (
                Step::Finished(Outcome::Infeasible {
                    confirmed: confirmed.clone(),
                    unachievable_core: unachievable_core.clone(),
                    best_effort: best_effort.as_ref().map(PlanRecord::policy),
                }),
                0,
            ),
        }
    }

    /// The candidate it asks about, while it asks.
    pub fn asking(&self) -> Option<usize> {
        match self {
            StepRecord::Ask { candidate, .. } => Some(*candidate),
            _ => None,
        }
    }

    /// How it ended (`achievable` or `infeasible`) and the subgoals (states)
    /// its policy honours, once finished.
    pub fn ending(&self) -> Option<(&'static str, &[u32])> {
        match self {
            StepRecord::Ask { .. } => None,
            StepRecord::Achievable { plan, .. } => Some(("achievable", &plan.subgoals)),
            StepRecord::Infeasible { best_effort, .. } => Some((
                "infeasible",
                best_effort.as_ref().map_or(&[][..], |p| &p.subgoals),
            )),
        }
    }
}

impl PlanRecord {
    fn of(plan: &PolicyFor) -> PlanRecord {
        let memory = |m: Memory| match m {
            Memory::Visited(set) => set.bits(),
            Memory::Progress(progress) => progress.into(),
        };
        PlanRecord {
            subgoals: plan.subgoals.clone(),
            value: plan.value,
            rules: (plan.rules.iter())
                .map(|r| (r.state, memory(r.memory), r.action))
                .collect(),
            order: plan.order.clone(),
            reach_probability: plan.behaviour.reach_probability,
            expected_steps: plan.behaviour.expected_steps,
            route: plan.behaviour.route.clone(),
        }
    }

    fn policy(&self) -> PolicyFor {
        let ordered = self.order.is_some();
        PolicyFor {
            subgoals: self.subgoals.clone(),
            value: self.value,
            rules: (self.rules.iter())
                .map(|&(state, memory, action)| Rule {
                    state,
                    memory: Memory::of(memory, ordered),
                    action,
                })
                .collect(),
            order: self.order.clone(),
            behaviour: Behaviour {
                reach_probability: self.reach_probability,
                expected_steps: self.expected_steps,
                route: self.route.clone(),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::examples::{example_planner, EXAMPLES};
    use implicit_goals_core::sets::CandidateSet;
    use implicit_goals_core::Budget;

    /// Every step of example `name` for every truth over its candidates.
    fn every_step(name: &str, budget: Budget) -> Vec<(Step, usize)> {
        let mut planner = example_planner(name, budget);
        let n = planner.analysis().candidates.len();
        let mut steps = Vec::new();
        for truth in 0..1u64 << n {
            let truth = CandidateSet::from_bits(truth);
            let mut answers = Vec::new();
            loop {
                let step = planner.step(&answers, None).unwrap();
                steps.push((step.clone(), answers.len()));
                let Step::Ask { candidate, .. } = step else {
                    break;
                };
                answers.push((candidate, truth.contains(candidate).into()));
            }
        }
        steps
    }

    #[test]
    fn every_step_of_the_examples_reads_back_from_its_record() {
        let (mut asked, mut exact, mut ordered, mut infeasible) = (0, 0, 0, 0);
        let ordered_budget = Budget {
            product_states: 30,
            ..Budget::default()
        };
        for budget in [Budget::default(), ordered_budget] {
            for example in EXAMPLES {
                for (step, answers) in every_step(example.name, budget) {
                    let record = StepRecord::of(&step, answers);
                    let text = serde_json::to_string(&StoredStep::Record(record)).unwrap();
                    let StoredStep::Record(read) = serde_json::from_str(&text).unwrap() else {
                        panic!("{text} reads as words");
                    };
                    let (again, at) = read.step();
                    assert_eq!(again, step, "{text}");
                    match &step {
                        Step::Ask { .. } => {
                            assert_eq!(at, answers);
                            asked += 1;
                        }
                        Step::Finished(Outcome::Achievable { plan, .. })
                            if plan.order.is_some() =>
                        {
                            ordered += 1
                        }
                        Step::Finished(Outcome::Achievable { .. }) => exact += 1,
                        Step::Finished(Outcome::Infeasible { .. }) => infeasible += 1,
                    }
                }
            }
        }
        assert!(
            asked > 0 && exact > 0 && ordered > 0 && infeasible > 0,
            "{asked} asked, {exact} exact, {ordered} ordered, {infeasible} infeasible"
        );
    }

    #[test]
    fn a_step_in_words_reads_as_words() {
        let text = r#"{"next_query": null, "outcome": {"kind": "infeasible",
            "confirmed": ["a"], "unachievable_core": ["a"], "best_effort": null}}"#;
        let stored: StoredStep = serde_json::from_str(text).unwrap();
        assert!(matches!(stored, StoredStep::View(_)), "{stored:?}");
    }
}
