//! Achievability of candidate sets in the robot model, memoized, with a
//! cheap necessary pre-test on the support graph before the product model,
//! and values and policies: exact from the product where it fits the
//! budget, from the chain of an ordered policy where it does not. The
//! search for the maximal achievable sets built on it is [`crate::maximal`].

use rustc_hash::FxHashMap;

use super::behaviour::{behaviour, Behaviour};
use super::budget::BudgetExceeded;
use super::input::Achievement;
use super::mdp::Mdp;
use super::ordering::{distances_from, leg, nearest_neighbour_order, short_tour, Distances};
use super::policy_check::{check_policy, PolicyError};
use super::product::{pending_masks, values_tie, Product, Pruning, Solution, Tracking};
use super::regions::goal_avoiding_region;
use super::sets::CandidateSet;

/// A failure inside the achievability machinery.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AchievabilityError {
    /// A product model outgrew its budget.
    #[error(transparent)]
    TooLarge(#[from] BudgetExceeded),
    /// A computed policy failed its independent check (a bug, never input).
    #[error("internal check failed: {0}")]
    PolicyCheck(#[from] PolicyError),
    /// The product is past its budget and no visiting order that was tried
    /// makes the set achievable as a chain.
    #[error(
        "the product model of a set of {members} subgoals exceeds {limit} states, and no \
         visiting order that was tried makes the set achievable in order"
    )]
    NoOrder {
        /// Members of the set.
        members: usize,
        /// The product budget.
        limit: usize,
    },
}

/// Below this much work (searches × (states + outcomes)) the distance
/// searches run on one thread.
const PARALLEL_DISTANCES: usize = 1 << 20;

/// Chains that may have fewer states than this are solved one after the
/// other: a thread costs more than they take.
const PARALLEL_CHAIN_STATES: usize = 1 << 15;

/// Distances from one state to every state: along goal-free actions, and
/// along any action.
type DistancesFrom = (Vec<f64>, Vec<f64>);

/// Answers "is this set of candidates achievable?" for one robot model.
///
/// Sets are [`CandidateSet`]s (member `i` is the `i`-th candidate in state
/// order), so at most 64 candidates.
pub struct Oracle {
    mdp: Mdp,
    mode: Achievement,
    discount: f64,
    bit_of_state: Vec<u64>,
    /// `reaches[i]`: candidates reachable from candidate `i` in `D(robot)`.
    reaches: Vec<CandidateSet>,
    from_start: CandidateSet,
    to_goal: CandidateSet,
    /// Set when the chain test on goal-free actions is exact (see
    /// [`Oracle::new`]): `(reaches, from_start)` along those actions.
    goal_free: Option<(Vec<CandidateSet>, CandidateSet)>,
    cache: FxHashMap<CandidateSet, bool>,
    deadline: Option<std::time::Instant>,
    /// The last solved set: a finished session asks again for the policy of
    /// the set whose value it just computed.
    last_solution: std::cell::RefCell<Option<(CandidateSet, Solution)>>,
    pruning: Pruning,
    product_limit: usize,
    /// Candidate states in state order.
    candidates: Vec<u32>,
    /// States an ordered policy's chain, or a product that decides
    /// achievability, may have: the memory bound (achievability is never
    /// approximated, so it does not stop at the speed budget of values).
    memory_limit: usize,
    /// Support-graph distances from states, computed when an order is
    /// chosen.
    distances: std::cell::RefCell<FxHashMap<u32, DistancesFrom>>,
    /// The actions whose whole support keeps to the goal-avoiding region,
    /// for the distances (one pass over the model, not one per member).
    goal_free_actions: std::cell::OnceCell<Vec<bool>>,
}

impl Oracle {
    /// Prepares the oracle: one search of `D(robot)` per candidate.
    ///
    /// In mode `possible`, when every non-goal state reachable from the
    /// start lies in the region `Z` from which the goals can be avoided
    /// forever, `Safe` is exactly `Z × 2^X` plus `Good`, so the allowed
    /// actions are those without a goal outcome until every member of `X`
    /// is visited, and any action after. `X` is then achievable iff its
    /// members are all reachable from the start along goal-free actions,
    /// pairwise ordered by that reachability, and the last one reaches a
    /// goal: an O(|X|) test, with no product model at all.
    ///
    /// # Complexity
    /// O(|H| · (V + E)).
    pub fn new(
        mdp: &Mdp,
        candidate_states: &[u32],
        mode: Achievement,
        discount: f64,
        product_limit: usize,
    ) -> Self {
        assert!(candidate_states.len() <= 64, "at most 64 candidates");
        let mut bit_of_state = vec![0u64; mdp.num_states];
        for (i, &s) in candidate_states.iter().enumerate() {
            bit_of_state[s as usize] = 1 << i;
        }
        // Candidates reachable from `from` along the actions in `usable`,
        // and whether a goal is.
        let reach_mask = |from: u32, usable: &[bool]| -> (CandidateSet, bool) {
            let mut seen = vec![false; mdp.num_states];
            let mut stack = vec![from];
            seen[from as usize] = true;
            let (mut mask, mut goal) = (0u64, false);
            while let Some(s) = stack.pop() {
                goal |= mdp.is_goal[s as usize];
                for a in mdp.actions(s).filter(|&a| usable[a]) {
                    for o in mdp.outcomes(a) {
                        let t = mdp.outcome_target[o];
                        if !seen[t as usize] {
                            seen[t as usize] = true;
                            mask |= bit_of_state[t as usize];
                            stack.push(t);
                        }
                    }
                }
            }
            (CandidateSet::from_bits(mask), goal)
        };
        let all_actions = vec![true; mdp.num_actions()];
        let (from_start, _) = reach_mask(mdp.start, &all_actions);
        let mut reaches = Vec::with_capacity(candidate_states.len());
        let mut to_goal = CandidateSet::EMPTY;
        for (i, &s) in candidate_states.iter().enumerate() {
            let (mask, goal) = reach_mask(s, &all_actions);
            reaches.push(mask);
            if goal {
                to_goal.insert(i);
            }
        }
        let goal_free = (mode == Achievement::Possible)
            .then(|| goal_avoiding_region(mdp))
            .filter(|region| {
                let reachable = mdp.reachable_from_start();
                (0..mdp.num_states).all(|s| !reachable[s] || mdp.is_goal[s] || region[s])
            })
            .map(|region| {
                let goal_free: Vec<bool> = (0..mdp.num_actions())
                    .map(|a| {
                        mdp.outcomes(a)
                            .all(|o| region[mdp.outcome_target[o] as usize])
                    })
                    .collect();
                let (start_mask, _) = reach_mask(mdp.start, &goal_free);
                let masks = candidate_states
                    .iter()
                    .map(|&s| reach_mask(s, &goal_free).0)
                    .collect();
                (masks, start_mask)
            });
        let pruning = Pruning::new(mdp, &bit_of_state);
        Oracle {
            mdp: mdp.clone(),
            mode,
            discount,
            bit_of_state,
            reaches,
            from_start,
            to_goal,
            goal_free,
            pruning,
            deadline: None,
            last_solution: std::cell::RefCell::new(None),
            cache: FxHashMap::default(),
            product_limit,
            candidates: candidate_states.to_vec(),
            memory_limit: product_limit,
            distances: Default::default(),
            goal_free_actions: Default::default(),
        }
    }

    /// A necessary condition for achievability in either mode: some path of
    /// `D(robot)` from the start visits every member of `set` and then a
    /// goal. Because reachability is transitive, that holds iff every member
    /// is reachable from the start, reaches a goal, and every two members
    /// are ordered by reachability. O(|set|).
    pub fn path_pretest(&self, set: CandidateSet) -> bool {
        chain_test(&self.reaches, self.from_start, self.to_goal, set)
    }

    /// Whether [`Oracle::achievable`] answers by the exact chain test on
    /// goal-free actions instead of building product models.
    pub fn uses_chain_test(&self) -> bool {
        self.goal_free.is_some()
    }

    /// Achievability by the product model alone, without the chain test,
    /// and with or without pruning (for checking both).
    pub fn product_achievable(
        &self,
        set: CandidateSet,
        pruned: bool,
    ) -> Result<bool, AchievabilityError> {
        let pruning = pruned.then_some(&self.pruning);
        Ok(Product::build(
            &self.mdp,
            &self.bit_of_state,
            set.bits(),
            self.memory_limit,
            pruning,
            self.deadline,
        )?
        .achievable(self.mode))
    }

    /// The value of `set` from the unpruned product (for checking the pruning).
    pub fn unpruned_value(&self, set: CandidateSet) -> Result<Option<f64>, AchievabilityError> {
        let product = Product::build(
            &self.mdp,
            &self.bit_of_state,
            set.bits(),
            self.product_limit,
            None,
            self.deadline,
        )?;
        Ok(product.solve(self.mode, self.discount)?.map(|s| s.value))
    }

    /// Whether `set` is achievable; memoized. O(1) on a hit, else the cost
    /// of [`Product::build`] and [`Product::achievable`].
    pub fn achievable(&mut self, set: CandidateSet) -> Result<bool, AchievabilityError> {
        if let Some(&known) = self.cache.get(&set) {
            return Ok(known);
        }
        let result = match &self.goal_free {
            Some((reaches, from_start)) => chain_test(reaches, *from_start, self.to_goal, set),
            None if !self.path_pretest(set) => false,
            // Past the budget, a chain that is achievable proves the set is
            // (its policy is one for the set); achievability is never
            // guessed, so without such a chain the computation fails.
            None => match self.product_achievable(set, true) {
                Err(AchievabilityError::TooLarge(BudgetExceeded::States(limit))) => {
                    self.solve_ordered(set)?.is_some() || Err(self.no_order(set, limit))?
                }
                other => other?,
            },
        };
        self.cache.insert(set, result);
        Ok(result)
    }

    /// The value and checked optimal policy of `set`, `None` if it is not
    /// achievable: exact where the product fits the budget, else an ordered
    /// policy (`order` set) whose value is exact for that policy.
    pub fn solve(&self, set: CandidateSet) -> Result<Option<Solution>, AchievabilityError> {
        if !self.path_pretest(set) {
            return Ok(None);
        }
        if let Some((cached, solution)) = &*self.last_solution.borrow() {
            if *cached == set {
                return Ok(Some(solution.clone()));
            }
        }
        let solution = match Product::build(
            &self.mdp,
            &self.bit_of_state,
            set.bits(),
            self.product_limit,
            Some(&self.pruning),
            self.deadline,
        ) {
            Ok(product) => product.solve(self.mode, self.discount)?,
            Err(BudgetExceeded::States(limit)) => match self.solve_ordered(set)? {
                Some(solution) => Some(solution),
                None if self.uses_chain_test() => None,
                // The set may be achievable in an order that was not tried.
                None => return Err(self.no_order(set, limit)),
            },
            Err(e) => return Err(e.into()),
        };
        let Some(solution) = solution else {
            return Ok(None);
        };
        check_policy(
            &self.mdp,
            &self.bit_of_state,
            set.bits(),
            solution.order.as_deref(),
            self.mode,
            &solution.rules,
        )?;
        *self.last_solution.borrow_mut() = Some((set, solution.clone()));
        Ok(Some(solution))
    }

    /// How `solution`, a policy for `set`, behaves on its own chain.
    pub fn behaviour(&self, set: CandidateSet, solution: &Solution) -> Behaviour {
        behaviour(
            &self.mdp,
            &self.bit_of_state,
            set.bits(),
            solution.order.as_deref(),
            &solution.rules,
        )
    }

    fn no_order(&self, set: CandidateSet, limit: usize) -> AchievabilityError {
        AchievabilityError::NoOrder {
            members: set.len(),
            limit,
        }
    }

    /// An ordered policy for `set`: the better of a short tour through its
    /// members by support-graph distances and the nearest-neighbour order
    /// that keeps the rest reachable (see [`crate::ordering`]);
    /// `None` if neither order's chain is achievable.
    pub fn solve_ordered(&self, set: CandidateSet) -> Result<Option<Solution>, AchievabilityError> {
        let members: Vec<usize> = set.iter().collect();
        let distances = self.member_distances(&members);
        let tour: Vec<usize> = short_tour(&distances)
            .into_iter()
            .map(|j| members[j])
            .collect();
        let penalty = self.risk_penalty();
        let mut distance = |from: u32, to: u32| self.leg(from, to, penalty);
        // Under the chain test, an order that keeps every later member
        // reachable along goal-free actions always has an achievable chain.
        let reaches = self
            .goal_free
            .as_ref()
            .map_or(&self.reaches, |(reaches, _)| reaches);
        let greedy = nearest_neighbour_order(
            self.mdp.start,
            &self.candidates,
            reaches,
            set,
            &mut distance,
        );
        if greedy == tour {
            return self.chain(&tour).solve();
        }
        let (tour_chain, greedy_chain) = (self.chain(&tour), self.chain(&greedy));
        // The two chains are independent: on two cores at once where both
        // fit in half the memory bound of one chain together (the rest of
        // the task shares that memory).
        let sizes = [tour_chain.most_states(), greedy_chain.most_states()];
        let parallel = cores() > 1
            && sizes[0].min(sizes[1]) >= PARALLEL_CHAIN_STATES
            && sizes[0].saturating_add(sizes[1]) <= self.memory_limit / 2;
        let (on_tour, on_greedy) = if parallel {
            std::thread::scope(|scope| {
                let greedy = scope.spawn(|| greedy_chain.solve());
                let tour = tour_chain.solve();
                (tour, greedy.join().expect("solving a chain does not panic"))
            })
        } else {
            (tour_chain.solve(), greedy_chain.solve())
        };
        let (on_tour, on_greedy) = (on_tour?, on_greedy?);
        // The better of the two; ties to the tour.
        Ok(match (on_tour, on_greedy) {
            (Some(a), Some(b)) if b.value > a.value && !values_tie(a.value, b.value) => Some(b),
            (Some(a), _) => Some(a),
            (None, b) => b,
        })
    }

    /// Support-graph distances from `from` to every state, along
    /// goal-free actions and along any, cached.
    fn distances_from(&self, from: u32) -> std::cell::RefMut<'_, DistancesFrom> {
        std::cell::RefMut::map(self.distances.borrow_mut(), |cache| {
            cache
                .entry(from)
                .or_insert_with(|| self.compute_distances(from))
        })
    }

    fn compute_distances(&self, from: u32) -> DistancesFrom {
        both_distances(&self.mdp, from, self.goal_free_actions())
    }

    fn goal_free_actions(&self) -> &[bool] {
        self.goal_free_actions.get_or_init(|| {
            let region = &self.pruning.goal_avoiding;
            (0..self.mdp.num_actions())
                .map(|a| {
                    self.mdp
                        .outcomes(a)
                        .all(|o| region[self.mdp.outcome_target[o] as usize])
                })
                .collect()
        })
    }

    /// Fills the distance cache for every state of `from`, on as many
    /// threads as there are cores where the model is large: each search
    /// is independent, and an order needs one per member.
    fn prefetch_distances(&self, from: &[u32]) {
        let mut missing: Vec<u32> = {
            let cache = self.distances.borrow();
            from.iter()
                .copied()
                .filter(|s| !cache.contains_key(s))
                .collect()
        };
        missing.sort_unstable();
        missing.dedup();
        let work = self.mdp.num_states + self.mdp.outcome_target.len();
        let threads = cores().min(missing.len());
        if threads < 2 || missing.len().saturating_mul(work) < PARALLEL_DISTANCES {
            return;
        }
        let (mdp, goal_free) = (&self.mdp, self.goal_free_actions());
        let (next, missing) = (&std::sync::atomic::AtomicUsize::new(0), &missing);
        let found: Vec<(u32, DistancesFrom)> = std::thread::scope(|scope| {
            let workers: Vec<_> = (0..threads)
                .map(|_| {
                    scope.spawn(move || {
                        let mut found = Vec::new();
                        loop {
                            let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                            let Some(&s) = missing.get(i) else {
                                return found;
                            };
                            found.push((s, both_distances(mdp, s, goal_free)));
                        }
                    })
                })
                .collect();
            workers
                .into_iter()
                .flat_map(|w| w.join().expect("a distance search does not panic"))
                .collect()
        });
        self.distances.borrow_mut().extend(found);
    }

    /// The length of a leg from `from` to `to` between members.
    fn leg(&self, from: u32, to: u32, penalty: f64) -> f64 {
        let d = self.distances_from(from);
        leg(d.0[to as usize], d.1[to as usize], penalty)
    }

    /// More than any goal-free leg can be: every step costs at most the
    /// inverse of the smallest probability.
    fn risk_penalty(&self) -> f64 {
        let smallest = self.mdp.outcome_prob.iter().copied().fold(1.0, f64::min);
        self.mdp.num_states as f64 / smallest
    }

    /// Distances among the start, `members` (candidate indices) and the
    /// goals.
    fn member_distances(&self, members: &[usize]) -> Distances {
        let states: Vec<u32> = members.iter().map(|&i| self.candidates[i]).collect();
        let sources: Vec<u32> = std::iter::once(self.mdp.start)
            .chain(states.iter().copied())
            .collect();
        self.prefetch_distances(&sources);
        let penalty = self.risk_penalty();
        let from_start = states
            .iter()
            .map(|&t| self.leg(self.mdp.start, t, penalty))
            .collect();
        let mut between = Vec::with_capacity(states.len());
        let mut to_goal = Vec::with_capacity(states.len());
        for &s in &states {
            between.push(states.iter().map(|&t| self.leg(s, t, penalty)).collect());
            let d = self.distances_from(s);
            to_goal.push(
                (0..self.mdp.num_states)
                    .filter(|&g| self.mdp.is_goal[g])
                    .map(|g| d.1[g])
                    .fold(f64::INFINITY, f64::min),
            );
        }
        Distances {
            from_start,
            between,
            to_goal,
        }
    }

    /// The chain product of `order` (candidate indices), to be solved.
    fn chain(&self, order: &[usize]) -> Chain<'_> {
        let states: Vec<u32> = order.iter().map(|&i| self.candidates[i]).collect();
        Chain {
            pending: pending_masks(&states, &self.bit_of_state),
            states,
            mdp: &self.mdp,
            pruning: &self.pruning,
            limit: self.memory_limit,
            deadline: self.deadline,
            mode: self.mode,
            discount: self.discount,
        }
    }

    /// Ordered policies' chains and the products that decide achievability
    /// may have up to `limit` states (by default the product budget).
    pub fn set_memory_limit(&mut self, limit: usize) {
        self.memory_limit = limit.max(self.product_limit);
    }

    /// Product computations after `deadline` fail with
    /// [`BudgetExceeded::Deadline`].
    pub fn set_deadline(&mut self, deadline: Option<std::time::Instant>) {
        self.deadline = deadline;
    }
}

/// What solving one chain needs, apart from the oracle's caches (so that
/// two can be solved on two threads).
struct Chain<'a> {
    states: Vec<u32>,
    pending: Vec<u64>,
    mdp: &'a Mdp,
    pruning: &'a Pruning,
    limit: usize,
    deadline: Option<std::time::Instant>,
    mode: Achievement,
    discount: f64,
}

impl Chain<'_> {
    /// The most states the chain can have: every state at every progress.
    fn most_states(&self) -> usize {
        self.mdp.num_states.saturating_mul(self.states.len() + 1)
    }

    /// The chain product, solved.
    fn solve(&self) -> Result<Option<Solution>, AchievabilityError> {
        let tracking = Tracking::Progress {
            order: &self.states,
            pending: &self.pending,
        };
        let product = Product::build_with(
            self.mdp,
            tracking,
            self.limit,
            Some(self.pruning),
            self.deadline,
        )?;
        Ok(product.solve(self.mode, self.discount)?)
    }
}

/// The cores this process may use.
fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
}

/// Distances from `from` along goal-free actions and along any.
fn both_distances(mdp: &Mdp, from: u32, goal_free: &[bool]) -> DistancesFrom {
    (
        distances_from(mdp, from, Some(goal_free)),
        distances_from(mdp, from, None),
    )
}

/// Whether some walk from the start visits every member of `set` and then
/// reaches a goal, where `reaches[i]` is what candidate `i` reaches,
/// `from_start` what the start reaches and `to_goal` the candidates that
/// reach a goal. Reachability is transitive, so that holds iff every member
/// is reached from the start and reaches a goal, and every two members are
/// ordered by reachability. O(|set|²) bit operations.
fn chain_test(
    reaches: &[CandidateSet],
    from_start: CandidateSet,
    to_goal: CandidateSet,
    set: CandidateSet,
) -> bool {
    if !set.is_subset(from_start.intersection(to_goal)) {
        return false;
    }
    // Every other member either is reached from i or reaches i.
    set.iter().all(|i| {
        set.difference(reaches[i].with(i))
            .iter()
            .all(|j| reaches[j].contains(i))
    })
}
