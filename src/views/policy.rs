//! The outcome and its policies: the rules by state and memory, the
//! route and the chances a person reads (docs/api.md, Outcomes and
//! policies).

use serde::{Deserialize, Serialize};

use implicit_goals_core::analysis::outcome::{Outcome, PolicyFor};
use implicit_goals_core::product::Memory;
use implicit_goals_core::Task;

use super::lexicon::Lexicon;

use super::results::exact;

/// One policy rule.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum RuleView {
    /// A rule of the exact policy, by visited set.
    Visited {
        /// State id.
        state: String,
        /// Subgoals visited so far, in state order.
        visited: Vec<String>,
        /// Action name.
        action: String,
    },
    /// A rule of an ordered policy, by progress along its order.
    Progress {
        /// State id.
        state: String,
        /// Members of the order entered in order so far.
        progress: u64,
        /// Action name.
        action: String,
    },
}

/// A policy.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct PolicyView {
    /// The visiting order of an ordered policy; `null` for the exact one.
    #[serde(default)]
    pub order: Option<Vec<String>>,
    /// Every non-absorbing product (or chain) state the policy reaches.
    pub rules: Vec<RuleView>,
}

/// A policy with the set it honours.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanView {
    /// The subgoals it visits, in state order.
    pub subgoals: Vec<String>,
    /// Its value.
    pub value: f64,
    /// Whether `value` is the optimal value (`false`: an ordered policy's).
    #[serde(default = "exact")]
    pub value_exact: bool,
    /// The probability that the policy reaches the goal with every subgoal.
    pub reach_probability: f64,
    /// The expected steps to the goal given that it is reached.
    pub expected_steps: Option<f64>,
    /// The states of its most probable path from the start to the goal.
    pub route: Vec<RouteStop>,
    /// The policy.
    pub policy: PolicyView,
}

/// A state of a route, with what a person reads for it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RouteStop {
    /// State id.
    pub state: String,
    /// Its label (the id where it has none).
    pub label: String,
}

/// `outcome`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum OutcomeView {
    /// A policy honours every true implicit subgoal.
    Achievable {
        /// `K ∪ U`.
        subgoals: Vec<String>,
        /// Its value.
        value: f64,
        /// Whether `value` is the optimal value (`false`: an ordered
        /// policy's).
        #[serde(default = "exact")]
        value_exact: bool,
        /// The probability that the policy reaches the goal with every
        /// subgoal.
        reach_probability: f64,
        /// The expected steps to the goal given that it is reached.
        expected_steps: Option<f64>,
        /// The states of its most probable path from the start to the goal.
        route: Vec<RouteStop>,
        /// The "not sure" candidates it leaves out, in state order.
        #[serde(default)]
        left_out: Vec<String>,
        /// The chance that none of them is wanted.
        #[serde(default = "certain")]
        honour_probability: f64,
        /// Its policy.
        policy: PolicyView,
    },
    /// No policy honours what the user confirmed.
    Infeasible {
        /// `K`.
        confirmed: Vec<String>,
        /// A minimal unachievable subset of `K`.
        unachievable_core: Vec<String>,
        /// Best effort among maximal achievable subsets of `K`.
        best_effort: Option<PlanView>,
        /// Always empty.
        #[serde(default)]
        left_out: Vec<String>,
        /// Always 0: nothing honours what the user confirmed.
        #[serde(default)]
        honour_probability: f64,
    },
}

/// The honour probability of an outcome stored before there was one.
fn certain() -> f64 {
    1.0
}

fn ids(task: &Task, states: &[u32]) -> Vec<String> {
    states
        .iter()
        .map(|&s| task.states[s as usize].id.clone())
        .collect()
}

fn plan_view(words: &Lexicon, plan: &PolicyFor) -> PlanView {
    let task = words.task();
    let candidates = &words.analysis().candidates;
    let id = |s: u32| task.states[s as usize].id.clone();
    let rules = plan
        .rules
        .iter()
        .map(|rule| {
            let state = id(rule.state);
            let action = task.robot.action_label(rule.action as usize).to_owned();
            match rule.memory {
                Memory::Progress(progress) => RuleView::Progress {
                    state,
                    progress: progress.into(),
                    action,
                },
                Memory::Visited(set) => RuleView::Visited {
                    state,
                    visited: set.iter().map(|i| id(candidates[i])).collect(),
                    action,
                },
            }
        })
        .collect();
    PlanView {
        subgoals: ids(task, &plan.subgoals),
        value: plan.value,
        value_exact: plan.order.is_none(),
        reach_probability: plan.behaviour.reach_probability,
        expected_steps: plan.behaviour.expected_steps,
        route: (plan.behaviour.route.iter())
            .map(|&s| RouteStop {
                state: id(s),
                label: task.states[s as usize].display_label().to_owned(),
            })
            .collect(),
        policy: PolicyView {
            order: plan.order.as_ref().map(|order| ids(task, order)),
            rules,
        },
    }
}

/// The outcome as the body shows it.
pub(super) fn outcome_view(words: &Lexicon, outcome: &Outcome) -> OutcomeView {
    let task = words.task();
    match outcome {
        Outcome::Achievable {
            plan,
            left_out,
            honour_probability,
        } => {
            let plan = plan_view(words, plan);
            OutcomeView::Achievable {
                subgoals: plan.subgoals,
                value: plan.value,
                value_exact: plan.value_exact,
                reach_probability: plan.reach_probability,
                expected_steps: plan.expected_steps,
                route: plan.route,
                left_out: ids(task, left_out),
                honour_probability: *honour_probability,
                policy: plan.policy,
            }
        }
        Outcome::Infeasible {
            confirmed,
            unachievable_core,
            best_effort,
        } => OutcomeView::Infeasible {
            confirmed: ids(task, confirmed),
            unachievable_core: ids(task, unachievable_core),
            best_effort: best_effort.as_ref().map(|p| plan_view(words, p)),
            left_out: Vec::new(),
            honour_probability: 0.0,
        },
    }
}
