//! The session body (docs/api.md, The session body) and the pieces it is made of, rendered from
//! the planning core's results. Shared by the HTTP service and the CLI.

use serde::{Deserialize, Serialize};

use serde_json::{Map, Value};

use implicit_goals_core::analysis::{Outcome, PolicyFor};
use implicit_goals_core::input::OptionsInput;
use implicit_goals_core::options::{Options, Prior};
use implicit_goals_core::product::Memory;
use implicit_goals_core::sets::CandidateSet;
use implicit_goals_core::{Phase, Planner, Step, Task};

/// Where a session is in its life (stored under the same names).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Stored, waiting for a worker.
    Queued,
    /// A worker is computing it.
    Computing,
    /// A question is waiting for its answer.
    AwaitingAnswer,
    /// An outcome is known.
    Finished,
    /// The computation failed; see `failure`.
    Failed,
}

impl Status {
    /// The stored name.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Queued => "queued",
            Status::Computing => "computing",
            Status::AwaitingAnswer => "awaiting_answer",
            Status::Finished => "finished",
            Status::Failed => "failed",
        }
    }

    /// The status of a computed session whose next step is `step`.
    pub fn after(step: &Step) -> Status {
        match step {
            Step::Ask { .. } => Status::AwaitingAnswer,
            Step::Finished(_) => Status::Finished,
        }
    }

    /// The status of a stored name.
    pub fn from_name(name: &str) -> Option<Status> {
        [
            Status::Queued,
            Status::Computing,
            Status::AwaitingAnswer,
            Status::Finished,
            Status::Failed,
        ]
        .into_iter()
        .find(|status| status.as_str() == name)
    }
}

/// The session's `options` (docs/api.md, Options): the three every session shows, with
/// defaults filled in, and `prior`, `priors`, `cost`, `costs` only where the
/// request gave them.
pub fn options_view(options: &Options, given: Option<&OptionsInput>) -> Value {
    fn by_id(entries: &[(String, u32, f64)]) -> Value {
        Value::Object(
            entries
                .iter()
                .map(|(id, _, value)| (id.clone(), Value::from(*value)))
                .collect(),
        )
    }
    let mut view = Map::new();
    let achievement = serde_json::to_value(options.achievement).expect("a name serializes");
    let strategy = serde_json::to_value(options.strategy).expect("a name serializes");
    view.insert("achievement".into(), achievement);
    view.insert("discount".into(), Value::from(options.discount));
    view.insert("strategy".into(), strategy);
    let gave = |field: fn(&OptionsInput) -> bool| given.is_some_and(field);
    if gave(|o| o.prior.is_some()) {
        let prior = match options.prior {
            Prior::Fixed(p) => Value::from(p),
            Prior::Frequency => Value::from("frequency"),
        };
        view.insert("prior".into(), prior);
    }
    if gave(|o| o.priors.is_some()) {
        view.insert("priors".into(), by_id(&options.priors));
    }
    if gave(|o| o.cost.is_some()) {
        view.insert("cost".into(), Value::from(options.cost));
    }
    if gave(|o| o.costs.is_some()) {
        view.insert("costs".into(), by_id(&options.costs));
    }
    Value::Object(view)
}

/// `progress`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Progress {
    /// Current phase.
    pub phase: Phase,
    /// Steps done in it.
    pub done: usize,
    /// Steps in it.
    pub total: usize,
}

/// One entry of `candidates`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CandidateView {
    /// State id.
    pub state: String,
    /// What to show a person.
    pub label: String,
    /// Human models in which it is a bottleneck.
    pub bottleneck_in: Vec<usize>,
}

/// One entry of `maximal_sets`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MaximalSetView {
    /// Member ids in state order.
    pub states: Vec<String>,
    /// Its value.
    pub value: f64,
    /// Whether `value` is the optimal value (`false`: an ordered policy's).
    #[serde(default = "exact")]
    pub value_exact: bool,
}

/// Rows stored before ordered policies existed hold exact values.
fn exact() -> bool {
    true
}

/// `expected_cost`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ExpectedCost {
    /// `Q({}, {})` of the session's strategy.
    pub strategy: f64,
    /// `Q({}, {})` of `query_all`.
    pub query_all: f64,
}

/// What is known once the computation is done, before any answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResultsView {
    /// `candidates`.
    pub candidates: Vec<CandidateView>,
    /// `unachievable` (B0) ids.
    pub unachievable: Vec<String>,
    /// `maximal_sets`.
    pub maximal_sets: Vec<MaximalSetView>,
    /// `expected_cost`.
    pub expected_cost: ExpectedCost,
}

/// One entry of `answers`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Answer {
    /// Candidate id.
    pub state: String,
    /// The user's answer.
    pub is_subgoal: bool,
}

/// `next_query`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NextQuery {
    /// Candidate id.
    pub state: String,
    /// What to show a person.
    pub label: String,
    /// Human models in which it is a bottleneck.
    pub bottleneck_in: Vec<usize>,
    /// `Q(K, N)` under the session's strategy.
    pub expected_remaining_cost: f64,
    /// Answers so far.
    pub asked_so_far: usize,
    /// The question to put to a person (docs/api.md, Questions).
    #[serde(default)]
    pub question: String,
    /// Why it is asked (docs/api.md, Questions).
    #[serde(default)]
    pub explanation: String,
}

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
    },
}

/// The session's next query or outcome.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepView {
    /// Set while a question is open.
    pub next_query: Option<NextQuery>,
    /// Set once finished.
    pub outcome: Option<OutcomeView>,
}

/// The session body, every field always present.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SessionBody {
    /// Session id.
    pub id: String,
    /// Status.
    pub status: Status,
    /// RFC 3339.
    pub created_at: String,
    /// Progress of the computation.
    pub progress: Option<Progress>,
    /// Resolved options.
    pub options: serde_json::Value,
    /// `candidates`.
    pub candidates: Option<Vec<CandidateView>>,
    /// `unachievable`.
    pub unachievable: Option<Vec<String>>,
    /// `maximal_sets`.
    pub maximal_sets: Option<Vec<MaximalSetView>>,
    /// `expected_cost`.
    pub expected_cost: Option<ExpectedCost>,
    /// Answers in the order received.
    pub answers: Vec<Answer>,
    /// The open question.
    pub next_query: Option<NextQuery>,
    /// The outcome.
    pub outcome: Option<OutcomeView>,
    /// Why the computation failed.
    pub failure: Option<String>,
    /// Validation and analysis warnings.
    pub warnings: Vec<String>,
    /// RFC 3339: when the session will be deleted unless answered again;
    /// `null`: never.
    pub expires_at: Option<String>,
}

/// What a session body holds besides its computed results and step.
#[derive(Debug, Clone)]
pub struct SessionRecord {
    /// Session id.
    pub id: String,
    /// Status.
    pub status: Status,
    /// RFC 3339.
    pub created_at: String,
    /// Progress of the computation.
    pub progress: Option<Progress>,
    /// The options echo ([`options_view`]).
    pub options: Value,
    /// Answers in the order received.
    pub answers: Vec<Answer>,
    /// Why the computation failed.
    pub failure: Option<String>,
    /// Validation and analysis warnings, in words.
    pub warnings: Vec<String>,
    /// RFC 3339 expiry.
    pub expires_at: Option<String>,
}

impl SessionBody {
    /// The one place a body is put together, for the API and the CLI.
    pub fn assemble(
        record: SessionRecord,
        results: Option<ResultsView>,
        step: Option<StepView>,
    ) -> SessionBody {
        let (next_query, outcome) = step.map_or((None, None), |s| (s.next_query, s.outcome));
        let (candidates, unachievable, maximal_sets, expected_cost) = match results {
            Some(r) => (
                Some(r.candidates),
                Some(r.unachievable),
                Some(r.maximal_sets),
                Some(r.expected_cost),
            ),
            None => (None, None, None, None),
        };
        SessionBody {
            id: record.id,
            status: record.status,
            created_at: record.created_at,
            progress: record.progress,
            options: record.options,
            candidates,
            unachievable,
            maximal_sets,
            expected_cost,
            answers: record.answers,
            next_query,
            outcome,
            failure: record.failure,
            warnings: record.warnings,
            expires_at: record.expires_at,
        }
    }
}

/// Renders the analysis part of the body.
pub fn results_view(planner: &Planner) -> ResultsView {
    let problem = planner.task();
    let analysis = planner.analysis();
    let candidates = analysis
        .candidates
        .iter()
        .zip(&analysis.bottleneck_in)
        .map(|(&s, models)| CandidateView {
            state: problem.states[s as usize].id.clone(),
            label: problem.states[s as usize].display_label().to_owned(),
            bottleneck_in: models.clone(),
        })
        .collect();
    let ids_of = |set: CandidateSet| -> Vec<String> {
        set.iter()
            .map(|i| problem.states[analysis.candidates[i] as usize].id.clone())
            .collect()
    };
    ResultsView {
        candidates,
        unachievable: ids_of(analysis.unachievable),
        maximal_sets: analysis
            .maximal_sets
            .iter()
            .map(|m| MaximalSetView {
                states: ids_of(m.members),
                value: m.value,
                value_exact: m.value_exact,
            })
            .collect(),
        expected_cost: ExpectedCost {
            strategy: analysis.expected_cost_strategy,
            query_all: analysis.expected_cost_query_all,
        },
    }
}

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
pub fn candidate_question(planner: &Planner, candidate: usize) -> CandidateQuestion {
    let (problem, analysis) = (planner.task(), planner.analysis());
    let state = analysis.candidates[candidate] as usize;
    let label = problem.states[state].display_label();
    let models = &analysis.bottleneck_in[candidate];
    CandidateQuestion {
        state: problem.states[state].id.clone(),
        label: label.to_owned(),
        question: format!("Do you want the route to pass through {label}?"),
        explanation: explanation(label, models, &problem.human_names, &analysis.human_groups),
    }
}

/// Every candidate's question and explanation, in candidate order.
pub fn candidate_questions(planner: &Planner) -> Vec<CandidateQuestion> {
    (0..planner.analysis().candidates.len())
        .map(|i| candidate_question(planner, i))
        .collect()
}

/// Renders a step after `asked_so_far` answers.
pub fn step_view(planner: &Planner, step: &Step, asked_so_far: usize) -> StepView {
    match step {
        Step::Ask {
            candidate,
            expected_remaining_cost,
        } => {
            let words = candidate_question(planner, *candidate);
            StepView {
                next_query: Some(NextQuery {
                    state: words.state,
                    label: words.label,
                    bottleneck_in: planner.analysis().bottleneck_in[*candidate].clone(),
                    expected_remaining_cost: *expected_remaining_cost,
                    asked_so_far,
                    question: words.question,
                    explanation: words.explanation,
                }),
                outcome: None,
            }
        }
        Step::Finished(outcome) => StepView {
            next_query: None,
            outcome: Some(outcome_view(planner, outcome)),
        },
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

fn ids(problem: &Task, states: &[u32]) -> Vec<String> {
    states
        .iter()
        .map(|&s| problem.states[s as usize].id.clone())
        .collect()
}

fn plan_view(planner: &Planner, plan: &PolicyFor) -> PlanView {
    let problem = planner.task();
    let candidates = &planner.analysis().candidates;
    let id = |s: u32| problem.states[s as usize].id.clone();
    let rules = plan
        .rules
        .iter()
        .map(|rule| {
            let state = id(rule.state);
            let action = problem.robot.action_label(rule.action as usize).to_owned();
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
        subgoals: ids(problem, &plan.subgoals),
        value: plan.value,
        value_exact: plan.order.is_none(),
        reach_probability: plan.behaviour.reach_probability,
        expected_steps: plan.behaviour.expected_steps,
        route: (plan.behaviour.route.iter())
            .map(|&s| RouteStop {
                state: id(s),
                label: problem.states[s as usize].display_label().to_owned(),
            })
            .collect(),
        policy: PolicyView {
            order: plan.order.as_ref().map(|order| ids(problem, order)),
            rules,
        },
    }
}

fn outcome_view(planner: &Planner, outcome: &Outcome) -> OutcomeView {
    let problem = planner.task();
    match outcome {
        Outcome::Achievable(plan) => {
            let plan = plan_view(planner, plan);
            OutcomeView::Achievable {
                subgoals: plan.subgoals,
                value: plan.value,
                value_exact: plan.value_exact,
                reach_probability: plan.reach_probability,
                expected_steps: plan.expected_steps,
                route: plan.route,
                policy: plan.policy,
            }
        }
        Outcome::Infeasible {
            confirmed,
            unachievable_core,
            best_effort,
        } => OutcomeView::Infeasible {
            confirmed: ids(problem, confirmed),
            unachievable_core: ids(problem, unachievable_core),
            best_effort: best_effort.as_ref().map(|p| plan_view(planner, p)),
        },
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
