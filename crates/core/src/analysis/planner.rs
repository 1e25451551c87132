//! A session's planner: the analysis of a task and, for any set of
//! answers, the next question or the outcome with its checked policy; the
//! one rule for a session's tier ([`TierChoice::of`]).

use std::sync::Arc;

use rustc_hash::FxHashMap;

use super::errors::PlanError;
use super::outcome::{Outcome, PolicyFor, Step};
use super::progress::{Phase, Stopped};
use super::record::{Analysis, MaximalSet};
use super::warnings::{LookaheadReason, OptionMap, Warning};
use crate::achievability::Oracle;
use crate::bottlenecks::{candidates, model_groups, Candidate};
use crate::budget::Budget;
use crate::input::StrategyKind;
use crate::learning::Mixture;
use crate::maximal::maximal_sets;
use crate::sets::{CandidateIndex, CandidateSet, MAX_CANDIDATES};
use crate::strategy::knowledge::{Answer, Knowledge};
use crate::strategy::left_out::Kept;
use crate::strategy::queries::{QueryModel, TIE};
use crate::strategy::{priced, Decision, QuerySolver, Tier};
use crate::validate::options::Prior;
use crate::validate::task::Task;

/// The full (tie-exact) strategy search gets this fraction of the
/// knowledge-state budget before the `B0`-first reduction takes over.
const FULL_SEARCH_SHARE: usize = 10;

/// The knowledge states of the full search at analysis time.
fn full_search_budget(budget: Budget) -> usize {
    (budget.knowledge_states / FULL_SEARCH_SHARE).max(1)
}

/// What moves a session's strategy search to a tier.
#[derive(Debug, Clone, Copy)]
enum TierEvent {
    /// The analysis starts its search, with `open` candidates to branch on.
    Start { open: usize },
    /// A search at this tier grew past its budget.
    TooLarge(Tier),
}

/// A tier with the knowledge states its search may hold, and the warning
/// that declares it where it is not the exact one.
#[derive(Debug, Clone)]
struct TierChoice {
    tier: Tier,
    limit: usize,
    warning: Option<Warning>,
}

impl TierChoice {
    /// The one rule for a session's tier: the exact search (with a share
    /// of the budget, so that the reduction has room) unless too many
    /// candidates are open; then down a tier each time a search is too
    /// large: exact, reduced, lookahead. With a price on questions
    /// (`priced`) there is no reduced tier, and the exact search takes on
    /// fewer candidates.
    fn of(event: TierEvent, budget: Budget, priced: bool) -> TierChoice {
        let limit = budget.knowledge_states;
        let lookahead = |reason| TierChoice {
            tier: Tier::Lookahead,
            limit,
            warning: Some(if priced {
                Warning::ApproximatePricedStrategy {
                    candidates: priced::MOST_CANDIDATES.min(budget.exact_candidates),
                    knowledge_states: priced::MOST_STATES.min(limit),
                    values: priced::MOST_VALUES,
                }
            } else {
                Warning::ApproximateStrategy(reason)
            }),
        };
        let allowed = if priced {
            priced::MOST_CANDIDATES.min(budget.exact_candidates)
        } else {
            budget.exact_candidates
        };
        match event {
            TierEvent::Start { open } if open > allowed => {
                lookahead(LookaheadReason::Candidates { open, allowed })
            }
            TierEvent::Start { .. } => TierChoice {
                tier: Tier::Exact,
                limit: if priced {
                    limit
                } else {
                    full_search_budget(budget)
                },
                warning: None,
            },
            TierEvent::TooLarge(Tier::Exact) if !priced => TierChoice {
                tier: Tier::Reduced,
                limit,
                warning: Some(Warning::ReducedStrategy {
                    knowledge_states: full_search_budget(budget),
                }),
            },
            TierEvent::TooLarge(_) => lookahead(LookaheadReason::Budget {
                knowledge_states: limit,
            }),
        }
    }
}

/// A session's planner: the task, its analysis and the caches that make
/// later steps cheap.
pub struct Planner {
    budget: Budget,
    /// Shared, so that what renders a session's words keeps it without
    /// the planner's lock.
    task: Arc<Task>,
    analysis: Analysis,
    oracle: Oracle,
    queries: QueryModel,
    /// What the strategy believes of the person: the declared prior, or a
    /// learned mixture ([`Planner::use_prior`]).
    prior: Mixture,
    solver: QuerySolver,
    values: FxHashMap<CandidateSet, f64>,
}

impl Planner {
    /// Runs the analysis. `monitor(phase, done, total)` sees progress and may stop it.
    ///
    /// # Complexity
    /// One dominator pass per distinct human model, |H| singleton tests,
    /// the maximal-set search, then the strategy recursions from `({}, {})`.
    pub fn analyze(
        task: Task,
        budget: Budget,
        monitor: &mut dyn FnMut(Phase, usize, usize) -> Result<(), Stopped>,
    ) -> Result<Planner, PlanError> {
        let humans = task.humans.len();
        monitor(Phase::Bottlenecks, 0, humans)?;
        let mut stop: Option<Stopped> = None;
        let groups = model_groups(&task.humans);
        let found: Vec<Candidate> = candidates(&task.humans, &groups, |done| {
            if stop.is_none() {
                stop = monitor(Phase::Bottlenecks, done, humans).err();
            }
        })
        .map_err(PlanError::HumanUnreachable)?;
        if let Some(stop) = stop {
            return Err(stop.into());
        }
        if found.len() > MAX_CANDIDATES {
            return Err(PlanError::TooManyCandidates(found.len()));
        }
        let states: Vec<u32> = found.iter().map(|c| c.state).collect();
        let options = &task.options;
        let mut oracle = Oracle::new(
            &task.robot,
            &states,
            options.achievement,
            options.discount,
            budget.product_states,
        );
        oracle.set_deadline(budget.deadline);
        oracle.set_memory_limit(budget.chain_states);
        if !oracle.achievable(CandidateSet::EMPTY)? {
            return Err(PlanError::RobotUnachievable);
        }
        let n = states.len();
        let mut unachievable = CandidateSet::EMPTY;
        for i in 0..n {
            monitor(Phase::Achievability, i, n + 1)?;
            if !oracle.achievable(CandidateSet::single(i))? {
                unachievable.insert(i);
            }
        }
        let universe = CandidateSet::full(n).difference(unachievable);
        let mut tick = || monitor(Phase::Achievability, n, n + 1).map_err(PlanError::from);
        let sets = maximal_sets(&mut oracle, universe, &mut tick)?;
        let mut maximal = Vec::with_capacity(sets.len());
        for members in sets {
            let solution = oracle
                .solve(members)?
                .ok_or_else(|| PlanError::Internal("a maximal set has no policy".into()))?;
            maximal.push(MaximalSet {
                members,
                value: solution.value,
                value_exact: solution.order.is_none(),
            });
        }
        monitor(Phase::Achievability, n + 1, n + 1)?;

        let mut warnings = Vec::new();
        let maps = [
            (OptionMap::Priors, &options.priors),
            (OptionMap::Costs, &options.costs),
        ];
        for (map, entries) in maps {
            for (id, state, _) in entries {
                if !states.contains(state) {
                    let id = id.clone();
                    warnings.push(Warning::UnusedEntry { map, id });
                }
            }
        }
        let analysis = Analysis {
            bottleneck_in: found.iter().map(|c| c.bottleneck_in.clone()).collect(),
            frequency: found.iter().map(|c| c.frequency).collect(),
            human_groups: groups,
            candidates: states,
            unachievable,
            maximal_sets: maximal,
            expected_cost_strategy: 0.0,
            expected_cost_query_all: 0.0,
            expected_value: None,
            warnings,
            tier: Tier::Exact,
        };
        let mut planner = Planner::restore_with(task, analysis, oracle, budget);
        monitor(Phase::Strategy, 0, 2)?;
        let query_all_cost = planner.query_all_cost()?;
        monitor(Phase::Strategy, 1, 2)?;
        if planner.task.options.strategy == StrategyKind::Optimal {
            let open = planner.open_candidates();
            let priced = planner.task.options.question_price.is_some();
            planner.move_to(TierChoice::of(TierEvent::Start { open }, budget, priced));
        }
        let (strategy_cost, expected_value) = planner.strategy_expectations()?;
        monitor(Phase::Strategy, 2, 2)?;
        planner.analysis.expected_cost_query_all = query_all_cost;
        planner.analysis.expected_cost_strategy = strategy_cost;
        planner.analysis.expected_value = expected_value;
        // The deadline was the analysis's; each step brings its own.
        planner.oracle.set_deadline(None);
        Ok(planner)
    }

    /// A planner for a stored analysis: no bottleneck or achievability
    /// search is repeated.
    pub fn restore(task: Task, analysis: Analysis, budget: Budget) -> Planner {
        let mut oracle = Oracle::new(
            &task.robot,
            &analysis.candidates,
            task.options.achievement,
            task.options.discount,
            budget.product_states,
        );
        oracle.set_memory_limit(budget.chain_states);
        Planner::restore_with(task, analysis, oracle, budget)
    }

    fn restore_with(task: Task, mut analysis: Analysis, oracle: Oracle, budget: Budget) -> Self {
        if analysis.human_groups.len() != task.humans.len() {
            analysis.human_groups = model_groups(&task.humans);
        }
        let n = analysis.candidates.len();
        let options = &task.options;
        let default_prior = |i: usize| match options.prior {
            Prior::Fixed(p) => p,
            Prior::Frequency => analysis.frequency[i],
        };
        let lookup = |entries: &[(String, u32, f64)], state: u32| {
            entries.iter().find(|(_, s, _)| *s == state).map(|e| e.2)
        };
        let queries = QueryModel {
            num_candidates: n,
            cost: (0..n)
                .map(|i| lookup(&options.costs, analysis.candidates[i]).unwrap_or(options.cost))
                .collect(),
            prior: (0..n)
                .map(|i| {
                    lookup(&options.priors, analysis.candidates[i]).unwrap_or(default_prior(i))
                })
                .collect(),
            maximal: analysis.maximal_sets.iter().map(|m| m.members).collect(),
        };
        let mut values = FxHashMap::default();
        for m in &analysis.maximal_sets {
            values.insert(m.members, m.value);
        }
        let prior = Mixture::independent(&queries.prior);
        let solver = QuerySolver::new(
            options.strategy,
            analysis.tier,
            budget.knowledge_states,
            prior.clone(),
        )
        .with_not_sure_rate(options.not_sure_rate)
        .with_question_price(options.question_price);
        Planner {
            prior,
            solver,
            budget,
            task: Arc::new(task),
            analysis,
            oracle,
            queries,
            values,
        }
    }

    /// Candidates the exact search would branch on: outside `B0` and
    /// outside the part common to every maximal set.
    fn open_candidates(&self) -> usize {
        let maximal = &self.queries.maximal;
        let common = maximal
            .iter()
            .fold(CandidateSet::full(MAX_CANDIDATES), |c, &m| {
                c.intersection(m)
            });
        let covered = maximal.iter().fold(CandidateSet::EMPTY, |c, &m| c.union(m));
        covered.difference(common).len()
    }

    /// `Q({}, {}, {})` of `query_all` under the prior the strategy uses.
    fn query_all_cost(&mut self) -> Result<f64, PlanError> {
        let limit = self.budget.knowledge_states;
        let mut solver = self.solver(StrategyKind::QueryAll, Tier::Exact, limit);
        let (oracle, values) = (&self.oracle, &mut self.values);
        let mut value_of = |set| set_value(oracle, values, set);
        solver.expected_cost(&self.queries, Knowledge::NONE, &mut value_of)
    }

    /// The expected cost of the questions and the expected final value
    /// from the start under the current solver, moving down a tier while a
    /// search is too large.
    fn strategy_expectations(&mut self) -> Result<(f64, Option<f64>), PlanError> {
        loop {
            let (oracle, values) = (&self.oracle, &mut self.values);
            let mut value_of = |set| set_value(oracle, values, set);
            let (queries, start) = (&self.queries, Knowledge::NONE);
            let expectations =
                (self.solver.expected_cost(queries, start, &mut value_of)).and_then(|cost| {
                    Ok((
                        cost,
                        self.solver.expected_value(queries, start, &mut value_of)?,
                    ))
                });
            match expectations {
                Err(PlanError::StrategyTooLarge(_)) if self.solver.tier() != Tier::Lookahead => {
                    self.escalate()
                }
                other => return other,
            }
        }
    }

    /// The next tier after a search grew past its budget.
    fn escalate(&mut self) {
        let event = TierEvent::TooLarge(self.solver.tier());
        self.move_to(TierChoice::of(event, self.budget, self.solver.priced()));
    }

    /// Searches at the tier chosen; a session that moves down a tier does
    /// so for good (later steps and restored planners too), with the
    /// warning that says so.
    fn move_to(&mut self, choice: TierChoice) {
        let TierChoice {
            tier,
            limit,
            warning,
        } = choice;
        self.solver = self.solver(StrategyKind::Optimal, tier, limit);
        if self.analysis.tier >= tier {
            return;
        }
        self.analysis.tier = tier;
        self.analysis.warnings.extend(warning);
    }

    /// A solver of `kind` at `tier` under the prior the strategy uses, with
    /// a budget of `limit` knowledge states.
    fn solver(&self, kind: StrategyKind, tier: Tier, limit: usize) -> QuerySolver {
        QuerySolver::new(kind, tier, limit, self.prior.clone())
            .with_not_sure_rate(self.task.options.not_sure_rate)
            .with_question_price(self.task.options.question_price)
    }

    /// The task.
    pub fn task(&self) -> &Task {
        &self.task
    }

    /// The task, shared.
    pub fn shared_task(&self) -> Arc<Task> {
        Arc::clone(&self.task)
    }

    /// The analysis.
    pub fn analysis(&self) -> &Analysis {
        &self.analysis
    }

    /// The declared prior `p0(q)` of each candidate, in candidate order.
    pub fn declared_prior(&self) -> &[f64] {
        &self.queries.prior
    }

    /// The prior the strategy uses.
    pub fn prior(&self) -> &Mixture {
        &self.prior
    }

    /// Replaces the declared prior with `mixture` (one class per row of
    /// `θ`, over the candidates in order): later steps minimise expected
    /// cost under its posterior predictive, and the analysis's expected
    /// costs are recomputed under it. No bottleneck, achievability or value
    /// computation is repeated. With the declared prior as one class this
    /// changes nothing.
    pub fn use_prior(&mut self, mixture: Mixture) -> Result<(), PlanError> {
        if mixture.num_candidates() != self.analysis.candidates.len() {
            return Err(PlanError::Internal(format!(
                "a prior over {} candidates for a task with {}",
                mixture.num_candidates(),
                self.analysis.candidates.len()
            )));
        }
        let limit = self.budget.knowledge_states;
        self.prior = mixture;
        let (kind, tier) = (self.task.options.strategy, self.analysis.tier);
        self.solver = self.solver(kind, tier, limit);
        let query_all = self.query_all_cost()?;
        let (strategy, value) = self.strategy_expectations()?;
        self.analysis.expected_cost_query_all = query_all;
        self.analysis.expected_cost_strategy = strategy;
        self.analysis.expected_value = value;
        Ok(())
    }

    /// How many questions `kind` asks a user whose true implicit subgoals
    /// are `truth`, asking until finished. Builds no policy.
    pub fn count_queries(
        &mut self,
        kind: StrategyKind,
        truth: CandidateSet,
    ) -> Result<usize, PlanError> {
        let limit = self.budget.knowledge_states;
        let mut solver = if kind == self.task.options.strategy {
            let placeholder = QuerySolver::new(
                StrategyKind::QueryAll,
                Tier::Exact,
                limit,
                Mixture::independent(&[]),
            );
            std::mem::replace(&mut self.solver, placeholder)
        } else {
            self.solver(kind, Tier::Exact, limit)
        };
        let (mut known, mut denied, mut asked) = (CandidateSet::EMPTY, CandidateSet::EMPTY, 0);
        let result = loop {
            let (oracle, values) = (&self.oracle, &mut self.values);
            let mut value_of = |set| set_value(oracle, values, set);
            let knowledge = Knowledge::of(known, denied);
            match solver.decide(&self.queries, knowledge, &mut value_of) {
                Ok(Decision::Ask { candidate, .. }) => {
                    asked += 1;
                    if truth.contains(candidate) {
                        known.insert(candidate);
                    } else {
                        denied.insert(candidate);
                    }
                }
                Ok(_) => break Ok(asked),
                Err(e) => break Err(e),
            }
        };
        if kind == self.task.options.strategy {
            self.solver = solver;
        }
        result
    }

    /// The candidate index of a state, if it is a candidate.
    pub fn candidate_index(&self, state: u32) -> Option<CandidateIndex> {
        self.analysis.candidates.iter().position(|&s| s == state)
    }

    /// The next step after `answers` (candidate index, answer), in any
    /// order. Finished outcomes come with checked policies. Product
    /// computations of this step fail after `deadline`.
    pub fn step(
        &mut self,
        answers: &[(CandidateIndex, Answer)],
        deadline: Option<std::time::Instant>,
    ) -> Result<Step, PlanError> {
        self.oracle.set_deadline(deadline);
        let step = self.step_within_deadline(answers);
        self.oracle.set_deadline(None);
        step
    }

    fn step_within_deadline(
        &mut self,
        answers: &[(CandidateIndex, Answer)],
    ) -> Result<Step, PlanError> {
        let knowledge = Knowledge::after(answers);
        let decision = loop {
            let (oracle, values) = (&self.oracle, &mut self.values);
            let mut value_of = |set| set_value(oracle, values, set);
            match self.solver.decide(&self.queries, knowledge, &mut value_of) {
                Err(PlanError::StrategyTooLarge(_)) if self.solver.tier() != Tier::Lookahead => {
                    self.escalate();
                }
                other => break other?,
            }
        };
        Ok(match decision {
            Decision::Ask {
                candidate,
                expected_cost,
                beyond,
            } => Step::Ask {
                candidate,
                expected_remaining_cost: expected_cost,
                steps_a_no_saves: match beyond {
                    Some(set) => self.steps_saved(set, candidate)?,
                    None => None,
                },
            },
            Decision::Achievable(set) => Step::Finished(Outcome::Achievable {
                plan: self.policy_for(set)?,
                left_out: Vec::new(),
                honour_probability: 1.0,
            }),
            Decision::LeftOut(Kept {
                set,
                honour_probability,
                ..
            }) => Step::Finished(Outcome::Achievable {
                plan: self.policy_for(set)?,
                left_out: self.states_of(knowledge.unsure.difference(set)),
                honour_probability,
            }),
            Decision::Infeasible => Step::Finished(self.infeasible(knowledge.known)?),
        })
    }

    /// How many fewer expected steps the policy for `set` without `q` takes
    /// than the one for `set`; `None` where either never reaches the goal.
    fn steps_saved(&self, set: CandidateSet, q: CandidateIndex) -> Result<Option<f64>, PlanError> {
        let with = self.policy_for(set)?.behaviour.expected_steps;
        let without = self.policy_for(set.without(q))?.behaviour.expected_steps;
        Ok(with.zip(without).map(|(with, without)| with - without))
    }

    fn states_of(&self, set: CandidateSet) -> Vec<u32> {
        set.iter().map(|i| self.analysis.candidates[i]).collect()
    }

    fn policy_for(&self, set: CandidateSet) -> Result<PolicyFor, PlanError> {
        let solution = self
            .oracle
            .solve(set)?
            .ok_or_else(|| PlanError::Internal("an achievable set has no policy".into()))?;
        Ok(PolicyFor {
            subgoals: self.states_of(set),
            value: solution.value,
            behaviour: self.oracle.behaviour(set, &solution),
            rules: solution.rules,
            order: solution.order,
        })
    }

    fn infeasible(&mut self, known: CandidateSet) -> Result<Outcome, PlanError> {
        // Drop members from the last in state order while the rest stays
        // unachievable: what is left is minimal.
        let mut core = known;
        for i in (0..self.analysis.candidates.len()).rev() {
            if core.contains(i) && !self.queries.achievable(core.without(i)) {
                core.remove(i);
            }
        }
        // Maximal achievable subsets of K are the maximal K ∩ M.
        let mut subsets: Vec<CandidateSet> = (self.queries.maximal.iter())
            .map(|&m| m.intersection(known))
            .collect();
        subsets.sort_unstable();
        subsets.dedup();
        let maximal: Vec<CandidateSet> = subsets
            .iter()
            .copied()
            .filter(|&s| !subsets.iter().any(|&t| t != s && s.is_subset(t)))
            .collect();
        let mut best: Option<(CandidateSet, f64)> = None;
        let mut ordered = maximal;
        ordered.sort_by_key(|&s| self.states_of(s));
        for set in ordered {
            let value = set_value(&self.oracle, &mut self.values, set)?;
            if best.is_none_or(|(_, v)| value > v + TIE) {
                best = Some((set, value));
            }
        }
        let best_effort = match best {
            Some((set, _)) => Some(self.policy_for(set)?),
            None => None,
        };
        Ok(Outcome::Infeasible {
            confirmed: self.states_of(known),
            unachievable_core: self.states_of(core),
            best_effort,
        })
    }
}

fn set_value(
    oracle: &Oracle,
    values: &mut FxHashMap<CandidateSet, f64>,
    set: CandidateSet,
) -> Result<f64, PlanError> {
    if let Some(&v) = values.get(&set) {
        return Ok(v);
    }
    let v = oracle
        .solve(set)?
        .ok_or_else(|| PlanError::Internal("an achievable set has no value".into()))?
        .value;
    values.insert(set, v);
    Ok(v)
}
